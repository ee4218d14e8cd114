# Source: B. Servatius, W. Whiteley, 'Constraining plane configurations in computer-aided design:
#   combinatorics of directions and lengths', SIAM J. Discrete Math. 12(1):136-153, 1999
# Where: Theorem (direction-length count): every subgraph must satisfy |E'| <= 2|V'|-2
# Stated: Six = 2n-2 constraints on four points, but the three points A, B, C carry five (> 2*3-2 = 4):
#   the count fails, so the framework is generically flexible (D hangs by one edge) although the
#   total count is right.
# Encoding: A <-> B length + direction, C -> A, C -> B, A -> C lengths (dependent), D -> A one length
# Expected properties (checked by tests/integration/test_literature.py): {"class": "heterogeneous", "generically_rigid": false, "infinitesimally_rigid": false, "minimal": false}
hetform: 1
name: sw-overbraced-mixed-subgraph
description: >-
  [sw] Theorem (direction-length count): every subgraph must satisfy |E'| <= 2|V'|-2. Stated: Six
  = 2n-2 constraints on four points, but the three points A, B, C carry five (> 2*3-2 = 4): the
  count fails, so the framework is generically flexible (D hangs by one edge) although the total
  count is right.
agents:
  A: {sensing: distance, position: [0.0, 0.0]}
  B: {sensing: bearing, position: [3.6, 0.5]}
  C: {sensing: distance, position: [1.4, 2.8]}
  D: {sensing: distance, position: [4.1, 3.3]}
edges:
  - {from: A, to: B}
  - {from: B, to: A}
  - {from: C, to: A}
  - {from: C, to: B}
  - {from: A, to: C}
  - {from: D, to: A}
