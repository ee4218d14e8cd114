# Source: J. Chen, B. Jayawardhana, H. Garcia de Marina, 'Scaling up the formation of agents with
#   heterogeneous sensing: mixed distance and bearing-only' (seed paper,
#   ../shared/paper/heterogeneous-sensing-formation.tex)
# Where: Section III-B (one-leader definition) and Section IV-C (original formation of Fig. 4)
# Stated: The original formation of the one-leader merge: the leader R1 has two DOF and every other
#   agent zero (one-leader minimally heterogeneous persistent).
# Encoding: n = 3 original formation of the Fig. 4 instance
# Expected properties (checked by tests/integration/test_literature.py): {"class": "heterogeneous", "dof": {"R1": 2, "R2": 0, "R3": 0}, "generically_rigid": true, "infinitesimally_rigid": true, "minimal": true, "persistent": true, "structure": "one-leader"}
hetform: 1
name: chen-fig4-original-one-leader
description: >-
  [chen] Section III-B (one-leader definition) and Section IV-C (original formation of Fig. 4).
  Stated: The original formation of the one-leader merge: the leader R1 has two DOF and every
  other agent zero (one-leader minimally heterogeneous persistent).
agents:
  R1: {sensing: distance, position: [0.0, 0.0]}
  R2: {sensing: distance, position: [3.2, 0.6]}
  R3: {sensing: bearing, position: [1.1, 2.7]}
edges:
  - {from: R2, to: R1}
  - {from: R2, to: R3}
  - {from: R3, to: R1}
  - {from: R3, to: R2}
