# Source: PyRigi (github.com/PyRigi/PyRigi): pyrigi/frameworkDB.py realizations asserted in
#   test/framework/rigidity/test_infinitesimal.py (test_is_inf_rigid, test_is_inf_flexible,
#   test_is_min_inf_rigid, test_inf_flexes)
# Where: frameworkDB.ThreePrism('parallel'); test_is_inf_flexible
# Stated: The triangular prism whose three connecting bars are parallel is infinitesimally flexible.
# Encoding: special position (bars meet at infinity)
# Expected properties (checked by tests/integration/test_literature.py): {"class": "distance-only", "generically_rigid": true, "infinitesimally_rigid": false, "minimal": true, "nontrivial_motions": 1}
hetform: 1
name: pyrigi-prism-parallel
description: >-
  [pyrigi] frameworkDB.ThreePrism('parallel'); test_is_inf_flexible. Stated: The triangular prism
  whose three connecting bars are parallel is infinitesimally flexible.
agents:
  V0: {sensing: distance, position: [0.0, 0.0]}
  V1: {sensing: distance, position: [2.0, 0.0]}
  V2: {sensing: distance, position: [1.0, 2.0]}
  V3: {sensing: distance, position: [0.0, 6.0]}
  V4: {sensing: distance, position: [2.0, 6.0]}
  V5: {sensing: distance, position: [1.0, 4.0]}
edges:
  - {from: V0, to: V1}
  - {from: V1, to: V2}
  - {from: V0, to: V2}
  - {from: V3, to: V4}
  - {from: V4, to: V5}
  - {from: V3, to: V5}
  - {from: V0, to: V3}
  - {from: V1, to: V4}
  - {from: V2, to: V5}
