# Source: PyRigi (github.com/PyRigi/PyRigi): pyrigi/frameworkDB.py realizations asserted in
#   test/framework/rigidity/test_infinitesimal.py (test_is_inf_rigid, test_is_inf_flexible,
#   test_is_min_inf_rigid, test_inf_flexes)
# Where: frameworkDB.Diamond; test_is_inf_rigid, test_is_min_inf_rigid
# Stated: K4 minus an edge on the unit square (diagonal 0-2) is minimally infinitesimally rigid.
# Encoding: Laman graph, generic enough
# Expected properties (checked by tests/integration/test_literature.py): {"class": "distance-only", "generically_rigid": true, "infinitesimally_rigid": true, "minimal": true}
hetform: 1
name: pyrigi-diamond
description: >-
  [pyrigi] frameworkDB.Diamond; test_is_inf_rigid, test_is_min_inf_rigid. Stated: K4 minus an edge
  on the unit square (diagonal 0-2) is minimally infinitesimally rigid.
agents:
  V0: {sensing: distance, position: [0.0, 0.0]}
  V1: {sensing: distance, position: [1.0, 0.0]}
  V2: {sensing: distance, position: [1.0, 1.0]}
  V3: {sensing: distance, position: [0.0, 1.0]}
edges:
  - {from: V0, to: V1}
  - {from: V1, to: V2}
  - {from: V2, to: V3}
  - {from: V3, to: V0}
  - {from: V0, to: V2}
