# Source: PyRigi (github.com/PyRigi/PyRigi): pyrigi/frameworkDB.py realizations asserted in
#   test/framework/rigidity/test_infinitesimal.py (test_is_inf_rigid, test_is_inf_flexible,
#   test_is_min_inf_rigid, test_inf_flexes)
# Where: frameworkDB.Square; test_inf_flexes: len(Square().inf_flexes(include_trivial=False)) == 1
# Stated: The 4-cycle on the unit square has exactly one non-trivial infinitesimal flex (not rigid).
# Encoding: flexible 4-bar linkage
# Expected properties (checked by tests/integration/test_literature.py): {"class": "distance-only", "generically_rigid": false, "infinitesimally_rigid": false, "nontrivial_motions": 1, "realization_continuum": true}
hetform: 1
name: pyrigi-square
description: >-
  [pyrigi] frameworkDB.Square; test_inf_flexes: len(Square().inf_flexes(include_trivial=False)) ==
  1. Stated: The 4-cycle on the unit square has exactly one non-trivial infinitesimal flex (not
  rigid).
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
