# Source: C. Yu, B. D. O. Anderson, S. Dasgupta, B. Fidan, 'Control of minimally persistent formations
#   in the plane', SIAM J. Control Optim. 48(1):206-233, 2009; T. H. Summers, C. Yu, S. Dasgupta,
#   B. D. O. Anderson, 'Control of minimally persistent leader-remote-follower and coleader
#   formations in the plane', IEEE TAC 56(12):2778-2792, 2011
# Where: Summers et al. 2011, Sec. II (leader-remote-follower: DOF {2, 1, 0, ...}, the 1-DOF agent not
#   a neighbour of the leader)
# Stated: Minimally persistent with DOF {2, 1, 0, 0} where the 1-DOF agent F is not adjacent to the
#   leader L (F -> A, A -> B, B -> F is a cycle): leader-remote-follower.
# Encoding: two triangles L-A-B and A-B-F sharing A-B; L and F not adjacent
# Expected properties (checked by tests/integration/test_literature.py): {"class": "distance-only", "dof": {"A": 0, "B": 0, "F": 1, "L": 2}, "generically_rigid": true, "infinitesimally_rigid": true, "minimal": true, "persistent": true, "structure": "leader-remote-follower"}
hetform: 1
name: summers-leader-remote-follower
description: >-
  [yu] Summers et al. 2011, Sec. II (leader-remote-follower: DOF {2, 1, 0, ...}, the 1-DOF agent
  not a neighbour of the leader). Stated: Minimally persistent with DOF {2, 1, 0, 0} where the
  1-DOF agent F is not adjacent to the leader L (F -> A, A -> B, B -> F is a cycle):
  leader-remote-follower.
agents:
  L: {sensing: distance, position: [0.0, 0.0]}
  A: {sensing: distance, position: [2.9, 0.6]}
  B: {sensing: distance, position: [1.0, 2.5]}
  F: {sensing: distance, position: [3.6, 3.2]}
edges:
  - {from: A, to: L}
  - {from: A, to: B}
  - {from: B, to: L}
  - {from: B, to: F}
  - {from: F, to: A}
