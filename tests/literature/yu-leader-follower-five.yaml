# Source: C. Yu, B. D. O. Anderson, S. Dasgupta, B. Fidan, 'Control of minimally persistent formations
#   in the plane', SIAM J. Control Optim. 48(1):206-233, 2009; T. H. Summers, C. Yu, S. Dasgupta,
#   B. D. O. Anderson, 'Control of minimally persistent leader-remote-follower and coleader
#   formations in the plane', IEEE TAC 56(12):2778-2792, 2011
# Where: Yu et al. 2009, Sec. 2 (Theorem 2.3 DOF allocation; leader-follower structure)
# Stated: Minimally persistent five-agent formation with DOF {2, 1, 0, 0, 0} whose 1-DOF agent F
#   measures the leader L: leader-follower.
# Encoding: acyclic Henneberg (vertex-addition) construction from the leader-follower seed
# Expected properties (checked by tests/integration/test_literature.py): {"class": "distance-only", "dof": {"F": 1, "L": 2, "Q": 0, "X": 0, "Z": 0}, "generically_rigid": true, "infinitesimally_rigid": true, "minimal": true, "persistent": true, "structure": "leader-first-follower"}
hetform: 1
name: yu-leader-follower-five
description: >-
  [yu] Yu et al. 2009, Sec. 2 (Theorem 2.3 DOF allocation; leader-follower structure). Stated:
  Minimally persistent five-agent formation with DOF {2, 1, 0, 0, 0} whose 1-DOF agent F measures
  the leader L: leader-follower.
agents:
  L: {sensing: distance, position: [0.0, 0.0]}
  F: {sensing: distance, position: [3.0, 0.4]}
  X: {sensing: distance, position: [1.1, 2.7]}
  Q: {sensing: distance, position: [4.2, 2.9]}
  Z: {sensing: distance, position: [2.4, 5.1]}
edges:
  - {from: F, to: L}
  - {from: X, to: L}
  - {from: X, to: F}
  - {from: Q, to: F}
  - {from: Q, to: X}
  - {from: Z, to: X}
  - {from: Z, to: Q}
