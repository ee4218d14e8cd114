# Source: PyRigi (github.com/PyRigi/PyRigi): pyrigi/frameworkDB.py realizations asserted in
#   test/framework/rigidity/test_infinitesimal.py (test_is_inf_rigid, test_is_inf_flexible,
#   test_is_min_inf_rigid, test_inf_flexes)
# Where: frameworkDB.Complete(4, dim=2) (vertices of a regular polygon); test_is_inf_rigid,
#   test_is_not_min_inf_rigid
# Stated: K4 on the four vertices of a square inscribed in the unit circle is infinitesimally rigid but
#   not minimally (one redundant edge).
# Encoding: redundant rigid
# Expected properties (checked by tests/integration/test_literature.py): {"class": "distance-only", "generically_rigid": true, "infinitesimally_rigid": true, "minimal": false}
hetform: 1
name: pyrigi-k4-circular
description: >-
  [pyrigi] frameworkDB.Complete(4, dim=2) (vertices of a regular polygon); test_is_inf_rigid,
  test_is_not_min_inf_rigid. Stated: K4 on the four vertices of a square inscribed in the unit
  circle is infinitesimally rigid but not minimally (one redundant edge).
agents:
  V0: {sensing: distance, position: [1.0, 0.0]}
  V1: {sensing: distance, position: [0.0, 1.0]}
  V2: {sensing: distance, position: [-1.0, 0.0]}
  V3: {sensing: distance, position: [0.0, -1.0]}
edges:
  - {from: V0, to: V1}
  - {from: V0, to: V2}
  - {from: V0, to: V3}
  - {from: V1, to: V2}
  - {from: V1, to: V3}
  - {from: V2, to: V3}
