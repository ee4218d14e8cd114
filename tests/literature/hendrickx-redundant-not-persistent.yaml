# Source: J. M. Hendrickx, B. D. O. Anderson, J.-C. Delvenne, V. D. Blondel, 'Directed graphs for the
#   analysis of rigidity and persistence in autonomous agent systems', Int. J. Robust Nonlinear
#   Control 17(10-11):960-981, 2007
# Where: Persistence criterion for graphs with redundant edges
# Stated: K4 on A, B, C, D plus E attached by A -> E and D -> E is rigid (one redundant edge), but D
#   (out-degree 4) keeping only D -> A and D -> B leaves E held by one edge: a non-rigid subgraph,
#   so NOT persistent.
# Encoding: rigid graph with redundancy whose out-degree reduction can drop a needed edge
# Expected properties (checked by tests/integration/test_literature.py): {"class": "distance-only", "constraint_consistent": false, "generically_rigid": true, "minimal": false, "persistent": false}
hetform: 1
name: hendrickx-redundant-not-persistent
description: >-
  [hendrickx] Persistence criterion for graphs with redundant edges. Stated: K4 on A, B, C, D plus
  E attached by A -> E and D -> E is rigid (one redundant edge), but D (out-degree 4) keeping only
  D -> A and D -> B leaves E held by one edge: a non-rigid subgraph, so NOT persistent.
agents:
  A: {sensing: distance, position: [0.0, 0.0]}
  B: {sensing: distance, position: [4.2, 0.3]}
  C: {sensing: distance, position: [1.7, 3.1]}
  D: {sensing: distance, position: [2.1, 1.3]}
  E: {sensing: distance, position: [-1.4, 2.6]}
edges:
  - {from: A, to: B}
  - {from: B, to: C}
  - {from: C, to: A}
  - {from: D, to: A}
  - {from: D, to: B}
  - {from: D, to: C}
  - {from: A, to: E}
  - {from: D, to: E}
