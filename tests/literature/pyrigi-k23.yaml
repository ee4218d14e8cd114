# Source: PyRigi (github.com/PyRigi/PyRigi): pyrigi/frameworkDB.py realizations asserted in
#   test/framework/rigidity/test_infinitesimal.py (test_is_inf_rigid, test_is_inf_flexible,
#   test_is_min_inf_rigid, test_inf_flexes)
# Where: frameworkDB.CompleteBipartite(2, 3); test_is_inf_flexible
# Stated: K2,3 (6 < 2n-3 = 7 edges) is infinitesimally flexible.
# Encoding: too few edges
# Expected properties (checked by tests/integration/test_literature.py): {"class": "distance-only", "generically_rigid": false, "infinitesimally_rigid": false}
hetform: 1
name: pyrigi-k23
description: >-
  [pyrigi] frameworkDB.CompleteBipartite(2, 3); test_is_inf_flexible. Stated: K2,3 (6 < 2n-3 = 7
  edges) is infinitesimally flexible.
agents:
  V0: {sensing: distance, position: [1.0, 0.0]}
  V1: {sensing: distance, position: [-1.0, 0.0]}
  V2: {sensing: distance, position: [3.0, 3.0]}
  V3: {sensing: distance, position: [1.0, 5.0]}
  V4: {sensing: distance, position: [-1.0, 3.0]}
edges:
  - {from: V2, to: V0}
  - {from: V2, to: V1}
  - {from: V3, to: V0}
  - {from: V3, to: V1}
  - {from: V4, to: V0}
  - {from: V4, to: V1}
