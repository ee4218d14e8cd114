# Source: J. M. Hendrickx, B. D. O. Anderson, J.-C. Delvenne, V. D. Blondel, 'Directed graphs for the
#   analysis of rigidity and persistence in autonomous agent systems', Int. J. Robust Nonlinear
#   Control 17(10-11):960-981, 2007
# Where: Theorem 3 (minimally rigid: persistent iff out-degrees <= 2)
# Stated: The same undirected graph oriented so that D keeps three distances (D -> A, B, C): rigid but
#   NOT persistent (not constraint consistent).
# Encoding: D has out-degree 3 in a minimally rigid graph
# Expected properties (checked by tests/integration/test_literature.py): {"class": "distance-only", "constraint_consistent": false, "generically_rigid": true, "minimal": true, "persistent": false}
hetform: 1
name: hendrickx-minimally-rigid-outdeg3
description: >-
  [hendrickx] Theorem 3 (minimally rigid: persistent iff out-degrees <= 2). Stated: The same
  undirected graph oriented so that D keeps three distances (D -> A, B, C): rigid but NOT
  persistent (not constraint consistent).
agents:
  A: {sensing: distance, position: [0.0, 0.0]}
  B: {sensing: distance, position: [3.1, 0.3]}
  C: {sensing: distance, position: [1.2, 2.4]}
  D: {sensing: distance, position: [2.2, 1.1]}
edges:
  - {from: B, to: A}
  - {from: C, to: B}
  - {from: D, to: A}
  - {from: D, to: B}
  - {from: D, to: C}
