# Source: J. M. Hendrickx, B. D. O. Anderson, J.-C. Delvenne, V. D. Blondel, 'Directed graphs for the
#   analysis of rigidity and persistence in autonomous agent systems', Int. J. Robust Nonlinear
#   Control 17(10-11):960-981, 2007
# Where: Sec. 6 (acyclic / cycle-free persistent graphs: leader, first follower, then vertices with
#   out-degree 2)
# Stated: The acyclic triangle B -> A, C -> A, C -> B is minimally persistent: leader A (2 DOF), first
#   follower B (1 DOF).
# Encoding: smallest leader-follower formation
# Expected properties (checked by tests/integration/test_literature.py): {"class": "distance-only", "dof": {"A": 2, "B": 1, "C": 0}, "generically_rigid": true, "infinitesimally_rigid": true, "minimal": true, "persistent": true, "structure": "leader-first-follower"}
hetform: 1
name: hendrickx-triangle-acyclic
description: >-
  [hendrickx] Sec. 6 (acyclic / cycle-free persistent graphs: leader, first follower, then
  vertices with out-degree 2). Stated: The acyclic triangle B -> A, C -> A, C -> B is minimally
  persistent: leader A (2 DOF), first follower B (1 DOF).
agents:
  A: {sensing: distance, position: [0.0, 0.0]}
  B: {sensing: distance, position: [3.3, 0.2]}
  C: {sensing: distance, position: [1.4, 2.6]}
edges:
  - {from: B, to: A}
  - {from: C, to: A}
  - {from: C, to: B}
