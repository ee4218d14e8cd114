# Source: B. Servatius, W. Whiteley, 'Constraining plane configurations in computer-aided design:
#   combinatorics of directions and lengths', SIAM J. Discrete Math. 12(1):136-153, 1999
# Where: Theorem (direction-length count): 2|V|-2 edges, each subgraph <= 2|V'|-2, pure-length /
#   pure-direction subgraphs <= 2|V'|-3
# Stated: A triangle with its three lengths and one direction: 4 = 2n-2 edges, the pure-length part is a
#   Laman triangle (3 = 2*3-3): generically (minimally) direction-length rigid; the direction
#   removes the rotation.
# Encoding: lengths A->B, A->C, B->C from distance agents, the direction C->A from bearing agent C
# Expected properties (checked by tests/integration/test_literature.py): {"class": "heterogeneous", "generically_rigid": true, "infinitesimally_rigid": true, "minimal": true}
hetform: 1
name: sw-triangle-three-lengths-one-direction
description: >-
  [sw] Theorem (direction-length count): 2|V|-2 edges, each subgraph <= 2|V'|-2, pure-length /
  pure-direction subgraphs <= 2|V'|-3. Stated: A triangle with its three lengths and one
  direction: 4 = 2n-2 edges, the pure-length part is a Laman triangle (3 = 2*3-3): generically
  (minimally) direction-length rigid; the direction removes the rotation.
agents:
  A: {sensing: distance, position: [0.0, 0.0]}
  B: {sensing: distance, position: [3.7, 0.4]}
  C: {sensing: bearing, position: [1.3, 2.9]}
edges:
  - {from: A, to: B}
  - {from: A, to: C}
  - {from: B, to: C}
  - {from: C, to: A}
