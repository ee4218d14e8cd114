# Source: J. M. Hendrickx, B. D. O. Anderson, J.-C. Delvenne, V. D. Blondel, 'Directed graphs for the
#   analysis of rigidity and persistence in autonomous agent systems', Int. J. Robust Nonlinear
#   Control 17(10-11):960-981, 2007
# Where: Theorem 3 and the DOF count (sum 3 over a minimally persistent graph); cyclic triangle = three
#   co-leaders (Yu et al. 2009)
# Stated: The cyclically oriented triangle A -> B -> C -> A is minimally persistent with DOF {1, 1, 1}
#   (three co-leaders).
# Encoding: smallest co-leader formation
# Expected properties (checked by tests/integration/test_literature.py): {"class": "distance-only", "dof": {"A": 1, "B": 1, "C": 1}, "generically_rigid": true, "infinitesimally_rigid": true, "minimal": true, "persistent": true, "structure": "three-coleaders"}
hetform: 1
name: hendrickx-triangle-cyclic
description: >-
  [hendrickx] Theorem 3 and the DOF count (sum 3 over a minimally persistent graph); cyclic
  triangle = three co-leaders (Yu et al. 2009). Stated: The cyclically oriented triangle A -> B ->
  C -> A is minimally persistent with DOF {1, 1, 1} (three co-leaders).
agents:
  A: {sensing: distance, position: [0.0, 0.0]}
  B: {sensing: distance, position: [3.3, 0.2]}
  C: {sensing: distance, position: [1.4, 2.6]}
edges:
  - {from: A, to: B}
  - {from: B, to: C}
  - {from: C, to: A}
