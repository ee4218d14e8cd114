# Source: PyRigi (github.com/PyRigi/PyRigi): pyrigi/frameworkDB.py realizations asserted in
#   test/framework/rigidity/test_infinitesimal.py (test_is_inf_rigid, test_is_inf_flexible,
#   test_is_min_inf_rigid, test_inf_flexes)
# Where: Framework.Collinear(graphs.Complete(3), dim=2); test_is_inf_flexible
# Stated: A triangle with its three vertices on a line is infinitesimally flexible (generically rigid
#   graph at a special position).
# Encoding: collinear special position
# Expected properties (checked by tests/integration/test_literature.py): {"class": "distance-only", "generically_rigid": true, "infinitesimally_rigid": false, "minimal": true, "nontrivial_motions": 1}
hetform: 1
name: pyrigi-collinear-triangle
description: >-
  [pyrigi] Framework.Collinear(graphs.Complete(3), dim=2); test_is_inf_flexible. Stated: A
  triangle with its three vertices on a line is infinitesimally flexible (generically rigid graph
  at a special position).
agents:
  V0: {sensing: distance, position: [0.0, 0.0]}
  V1: {sensing: distance, position: [1.0, 0.0]}
  V2: {sensing: distance, position: [2.0, 0.0]}
edges:
  - {from: V1, to: V0}
  - {from: V2, to: V0}
  - {from: V2, to: V1}
