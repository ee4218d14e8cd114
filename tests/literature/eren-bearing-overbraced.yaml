# Source: T. Eren, 'Formation shape control based on bearing rigidity', Int. J. Control 85(9):1361-1379,
#   2012
# Where: Sec. 3 (Laman condition on every subgraph for bearing rigidity)
# Stated: Seven = 2n-3 bearing constraints on five agents, but six of them on the four agents A-D (K4, >
#   2*4-3 = 5) and E attached by one: NOT bearing rigid.
# Encoding: right total count, over-braced subgraph
# Expected properties (checked by tests/integration/test_literature.py): {"class": "bearing-only", "generically_rigid": false, "infinitesimally_rigid": false, "minimal": false}
hetform: 1
name: eren-bearing-overbraced
description: >-
  [eren] Sec. 3 (Laman condition on every subgraph for bearing rigidity). Stated: Seven = 2n-3
  bearing constraints on five agents, but six of them on the four agents A-D (K4, > 2*4-3 = 5) and
  E attached by one: NOT bearing rigid.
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
  - {from: D, to: A}
  - {from: D, to: B}
  - {from: D, to: C}
  - {from: E, to: D}
