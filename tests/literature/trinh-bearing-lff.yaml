# Source: M. H. Trinh, S. Zhao, Z. Sun, D. Zelazo, B. D. O. Anderson, H.-S. Ahn, 'Bearing-based
#   formation control of a group of agents with leader-first follower structure', IEEE TAC
#   64(2):598-613, 2019
# Where: Sec. II (leader-first-follower graphs: leader without out-edges, first follower measuring only
#   the leader, every other agent two earlier agents)
# Stated: Bearing-only leader-first-follower formation on four agents: infinitesimally bearing rigid,
#   DOF {2, 1, 0, 0} with the first follower measuring the leader.
# Encoding: LFF graph
# Expected properties (checked by tests/integration/test_literature.py): {"class": "bearing-only", "dof": {"F": 1, "L": 2, "Q": 0, "X": 0}, "generically_rigid": true, "infinitesimally_rigid": true, "minimal": true, "persistent": true, "structure": "leader-first-follower"}
hetform: 1
name: trinh-bearing-lff
description: >-
  [lff] Sec. II (leader-first-follower graphs: leader without out-edges, first follower measuring
  only the leader, every other agent two earlier agents). Stated: Bearing-only
  leader-first-follower formation on four agents: infinitesimally bearing rigid, DOF {2, 1, 0, 0}
  with the first follower measuring the leader.
agents:
  L: {sensing: bearing, position: [0.0, 0.0]}
  F: {sensing: bearing, position: [3.4, -0.6]}
  X: {sensing: bearing, position: [1.5, 2.3]}
  Q: {sensing: bearing, position: [4.6, 2.8]}
edges:
  - {from: F, to: L}
  - {from: X, to: L}
  - {from: X, to: F}
  - {from: Q, to: F}
  - {from: Q, to: X}
