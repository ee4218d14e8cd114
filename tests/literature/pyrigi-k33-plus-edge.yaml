# Source: PyRigi (github.com/PyRigi/PyRigi): pyrigi/frameworkDB.py realizations asserted in
#   test/framework/rigidity/test_infinitesimal.py (test_is_inf_rigid, test_is_inf_flexible,
#   test_is_min_inf_rigid, test_inf_flexes)
# Where: frameworkDB.K33plusEdge (parts on the lines x = 0 and x = 1, extra edge 0-1);
#   test_is_inf_rigid, test_is_not_min_inf_rigid
# Stated: K3,3 plus the edge 0-1, parts on two parallel lines, is infinitesimally rigid (not minimally:
#   one redundant edge).
# Encoding: K3,3 alone is flexible here (two lines = a conic); the extra edge removes the flex
# Expected properties (checked by tests/integration/test_literature.py): {"class": "distance-only", "generically_rigid": true, "infinitesimally_rigid": true, "minimal": false}
hetform: 1
name: pyrigi-k33-plus-edge
description: >-
  [pyrigi] frameworkDB.K33plusEdge (parts on the lines x = 0 and x = 1, extra edge 0-1);
  test_is_inf_rigid, test_is_not_min_inf_rigid. Stated: K3,3 plus the edge 0-1, parts on two
  parallel lines, is infinitesimally rigid (not minimally: one redundant edge).
agents:
  V0: {sensing: distance, position: [0.0, 0.0]}
  V1: {sensing: distance, position: [0.0, 1.0]}
  V2: {sensing: distance, position: [0.0, 2.0]}
  V3: {sensing: distance, position: [1.0, 0.0]}
  V4: {sensing: distance, position: [1.0, 1.0]}
  V5: {sensing: distance, position: [1.0, 2.0]}
edges:
  - {from: V0, to: V3}
  - {from: V0, to: V4}
  - {from: V0, to: V5}
  - {from: V1, to: V3}
  - {from: V1, to: V4}
  - {from: V1, to: V5}
  - {from: V2, to: V3}
  - {from: V2, to: V4}
  - {from: V2, to: V5}
  - {from: V0, to: V1}
