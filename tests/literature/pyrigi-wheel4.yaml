# Source: PyRigi (github.com/PyRigi/PyRigi): pyrigi/frameworkDB.py realizations asserted in
#   test/framework/rigidity/test_infinitesimal.py (test_is_inf_rigid, test_is_inf_flexible,
#   test_is_min_inf_rigid, test_inf_flexes)
# Where: frameworkDB.Wheel(4); test_is_inf_rigid
# Stated: The wheel on a 4-cycle (rim on the unit circle, hub at the centre) is infinitesimally rigid (8
#   edges, one redundant).
# Encoding: redundantly braced
# Expected properties (checked by tests/integration/test_literature.py): {"class": "distance-only", "generically_rigid": true, "infinitesimally_rigid": true, "minimal": false}
hetform: 1
name: pyrigi-wheel4
description: >-
  [pyrigi] frameworkDB.Wheel(4); test_is_inf_rigid. Stated: The wheel on a 4-cycle (rim on the
  unit circle, hub at the centre) is infinitesimally rigid (8 edges, one redundant).
agents:
  V0: {sensing: distance, position: [1.0, 0.0]}
  V1: {sensing: distance, position: [0.0, 1.0]}
  V2: {sensing: distance, position: [-1.0, 0.0]}
  V3: {sensing: distance, position: [0.0, -1.0]}
  V4: {sensing: distance, position: [0.0, 0.0]}
edges:
  - {from: V0, to: V1}
  - {from: V1, to: V2}
  - {from: V2, to: V3}
  - {from: V3, to: V0}
  - {from: V4, to: V0}
  - {from: V4, to: V1}
  - {from: V4, to: V2}
  - {from: V4, to: V3}
