# Source: B. Servatius, W. Whiteley, 'Constraining plane configurations in computer-aided design:
#   combinatorics of directions and lengths', SIAM J. Discrete Math. 12(1):136-153, 1999
# Where: Theorem (direction-length count): a pure-direction subgraph must satisfy |E'| <= 2|V'|-3
# Stated: Two direction constraints on the same pair (B1 -> B2 and B2 -> B1 fix one line twice) plus two
#   lengths from D: 4 = 2n-2 edges but the pure-direction pair has 2 > 2*2-3 = 1: generically
#   flexible (the B1-B2 distance is free).
# Encoding: reciprocal bearing edges in a non-rigid formation
# Expected properties (checked by tests/integration/test_literature.py): {"class": "heterogeneous", "generically_rigid": false, "infinitesimally_rigid": false, "minimal": false, "realization_continuum": true}
hetform: 1
name: sw-overbraced-direction-pair
description: >-
  [sw] Theorem (direction-length count): a pure-direction subgraph must satisfy |E'| <= 2|V'|-3.
  Stated: Two direction constraints on the same pair (B1 -> B2 and B2 -> B1 fix one line twice)
  plus two lengths from D: 4 = 2n-2 edges but the pure-direction pair has 2 > 2*2-3 = 1:
  generically flexible (the B1-B2 distance is free).
agents:
  B1: {sensing: bearing, position: [0.0, 0.0]}
  B2: {sensing: bearing, position: [3.3, 1.1]}
  D: {sensing: distance, position: [1.2, 2.6]}
edges:
  - {from: B1, to: B2}
  - {from: B2, to: B1}
  - {from: D, to: B1}
  - {from: D, to: B2}
