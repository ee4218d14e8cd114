# Source: C. Yu, B. D. O. Anderson, S. Dasgupta, B. Fidan, 'Control of minimally persistent formations
#   in the plane', SIAM J. Control Optim. 48(1):206-233, 2009; T. H. Summers, C. Yu, S. Dasgupta,
#   B. D. O. Anderson, 'Control of minimally persistent leader-remote-follower and coleader
#   formations in the plane', IEEE TAC 56(12):2778-2792, 2011
# Where: Summers et al. 2011, Sec. II (coleader: DOF {1, 1, 1, 0, ...})
# Stated: Three co-leaders A, B, C in a cycle (one constraint each) and a follower D with two: minimally
#   persistent, coleader structure.
# Encoding: cyclic triangle plus a vertex addition
# Expected properties (checked by tests/integration/test_literature.py): {"class": "distance-only", "dof": {"A": 1, "B": 1, "C": 1, "D": 0}, "generically_rigid": true, "infinitesimally_rigid": true, "minimal": true, "persistent": true, "structure": "three-coleaders"}
hetform: 1
name: summers-coleader
description: >-
  [yu] Summers et al. 2011, Sec. II (coleader: DOF {1, 1, 1, 0, ...}). Stated: Three co-leaders A,
  B, C in a cycle (one constraint each) and a follower D with two: minimally persistent, coleader
  structure.
agents:
  A: {sensing: distance, position: [0.0, 0.0]}
  B: {sensing: distance, position: [3.4, 0.5]}
  C: {sensing: distance, position: [1.3, 2.8]}
  D: {sensing: distance, position: [4.4, 3.1]}
edges:
  - {from: A, to: B}
  - {from: B, to: C}
  - {from: C, to: A}
  - {from: D, to: B}
  - {from: D, to: C}
