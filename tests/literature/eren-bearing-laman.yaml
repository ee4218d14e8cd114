# Source: T. Eren, 'Formation shape control based on bearing rigidity', Int. J. Control 85(9):1361-1379,
#   2012
# Where: Sec. 3 (bearing / parallel rigidity in the plane: generically rigid iff the graph contains a
#   Laman spanning subgraph, 2n-3 edges)
# Stated: A bearing-only formation on a Laman graph (7 = 2n-3 edges, built by vertex additions) is
#   bearing rigid at generic positions.
# Encoding: Henneberg type-I construction, bearing-only
# Expected properties (checked by tests/integration/test_literature.py): {"class": "bearing-only", "generically_rigid": true, "infinitesimally_rigid": true, "minimal": true}
hetform: 1
name: eren-bearing-laman
description: >-
  [eren] Sec. 3 (bearing / parallel rigidity in the plane: generically rigid iff the graph
  contains a Laman spanning subgraph, 2n-3 edges). Stated: A bearing-only formation on a Laman
  graph (7 = 2n-3 edges, built by vertex additions) is bearing rigid at generic positions.
agents:
  A: {sensing: bearing, position: [0.0, 0.0]}
  B: {sensing: bearing, position: [3.2, 0.5]}
  C: {sensing: bearing, position: [1.0, 2.6]}
  D: {sensing: bearing, position: [4.3, 3.0]}
  E: {sensing: bearing, position: [2.1, 4.9]}
edges:
  - {from: B, to: A}
  - {from: C, to: A}
  - {from: C, to: B}
  - {from: D, to: B}
  - {from: D, to: C}
  - {from: E, to: C}
  - {from: E, to: D}
