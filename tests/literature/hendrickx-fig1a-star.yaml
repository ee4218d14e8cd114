# Source: J. M. Hendrickx, B. D. O. Anderson, J.-C. Delvenne, V. D. Blondel, 'Directed graphs for the
#   analysis of rigidity and persistence in autonomous agent systems', Int. J. Robust Nonlinear
#   Control 17(10-11):960-981, 2007
# Where: Fig. 1(a) caption ('agents 2, 3 and 4 try to maintain their respective distances toward agent
#   1 ... only (b) is persistent')
# Stated: Agents 2, 3, 4 each keep their distance to agent 1 only: 3 < 2n-3 = 5 constraints, not rigid,
#   hence NOT persistent.
# Encoding: the caption's constraints only (the figure itself is not available)
# Expected properties (checked by tests/integration/test_literature.py): {"class": "distance-only", "generically_rigid": false, "infinitesimally_rigid": false, "persistent": false}
hetform: 1
name: hendrickx-fig1a-star
description: >-
  [hendrickx] Fig. 1(a) caption ('agents 2, 3 and 4 try to maintain their respective distances
  toward agent 1 ... only (b) is persistent'). Stated: Agents 2, 3, 4 each keep their distance to
  agent 1 only: 3 < 2n-3 = 5 constraints, not rigid, hence NOT persistent.
agents:
  N1: {sensing: distance, position: [0.0, 0.0]}
  N2: {sensing: distance, position: [2.5, 0.4]}
  N3: {sensing: distance, position: [-0.9, 2.2]}
  N4: {sensing: distance, position: [-1.3, -1.8]}
edges:
  - {from: N2, to: N1}
  - {from: N3, to: N1}
  - {from: N4, to: N1}
