# Source: J. M. Hendrickx, B. D. O. Anderson, J.-C. Delvenne, V. D. Blondel, 'Directed graphs for the
#   analysis of rigidity and persistence in autonomous agent systems', Int. J. Robust Nonlinear
#   Control 17(10-11):960-981, 2007
# Where: Theorem 3 (a minimally rigid graph is persistent iff no vertex has out-degree > 2) and the DOF
#   count of minimally persistent graphs (Sec. 5)
# Stated: K4 minus an edge oriented with out-degrees 0, 1, 2, 2: minimally rigid and persistent; the DOF
#   {2, 1, 0, 0} sum to 3 (the leader A and first follower B, which measures A).
# Encoding: acyclic orientation B -> A, C -> A, C -> B, D -> B, D -> C
# Expected properties (checked by tests/integration/test_literature.py): {"class": "distance-only", "constraint_consistent": true, "dof": {"A": 2, "B": 1, "C": 0, "D": 0}, "generically_rigid": true, "infinitesimally_rigid": true, "minimal": true, "persistent": true, "structure": "leader-first-follower"}
hetform: 1
name: hendrickx-minimally-rigid-outdeg2
description: >-
  [hendrickx] Theorem 3 (a minimally rigid graph is persistent iff no vertex has out-degree > 2)
  and the DOF count of minimally persistent graphs (Sec. 5). Stated: K4 minus an edge oriented
  with out-degrees 0, 1, 2, 2: minimally rigid and persistent; the DOF {2, 1, 0, 0} sum to 3 (the
  leader A and first follower B, which measures A).
agents:
  A: {sensing: distance, position: [0.0, 0.0]}
  B: {sensing: distance, position: [3.1, 0.3]}
  C: {sensing: distance, position: [1.2, 2.4]}
  D: {sensing: distance, position: [3.8, 2.9]}
edges:
  - {from: B, to: A}
  - {from: C, to: A}
  - {from: C, to: B}
  - {from: D, to: B}
  - {from: D, to: C}
