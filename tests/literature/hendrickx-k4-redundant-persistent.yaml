# Source: J. M. Hendrickx, B. D. O. Anderson, J.-C. Delvenne, V. D. Blondel, 'Directed graphs for the
#   analysis of rigidity and persistence in autonomous agent systems', Int. J. Robust Nonlinear
#   Control 17(10-11):960-981, 2007
# Where: Persistence criterion for graphs with redundant edges (Theorem: persistent iff every subgraph
#   obtained by removing out-edges of vertices with out-degree > 2 down to 2 is rigid)
# Stated: K4 with D -> A, B, C and the cycle A -> B -> C -> A: rigid with one redundant edge; every
#   choice of two of D's three edges leaves a rigid graph, so it is persistent although D has
#   out-degree 3.
# Encoding: as tests/catalogue.k4_distance_redundant, other positions
# Expected properties (checked by tests/integration/test_literature.py): {"class": "distance-only", "constraint_consistent": true, "generically_rigid": true, "infinitesimally_rigid": true, "minimal": false, "persistent": true}
hetform: 1
name: hendrickx-k4-redundant-persistent
description: >-
  [hendrickx] Persistence criterion for graphs with redundant edges (Theorem: persistent iff every
  subgraph obtained by removing out-edges of vertices with out-degree > 2 down to 2 is rigid).
  Stated: K4 with D -> A, B, C and the cycle A -> B -> C -> A: rigid with one redundant edge;
  every choice of two of D's three edges leaves a rigid graph, so it is persistent although D has
  out-degree 3.
agents:
  A: {sensing: distance, position: [0.0, 0.0]}
  B: {sensing: distance, position: [4.2, 0.3]}
  C: {sensing: distance, position: [1.7, 3.1]}
  D: {sensing: distance, position: [2.1, 1.3]}
edges:
  - {from: A, to: B}
  - {from: B, to: C}
  - {from: C, to: A}
  - {from: D, to: A}
  - {from: D, to: B}
  - {from: D, to: C}
