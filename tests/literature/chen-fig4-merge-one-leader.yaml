# Source: J. Chen, B. Jayawardhana, H. Garcia de Marina, 'Scaling up the formation of agents with
#   heterogeneous sensing: mixed distance and bearing-only' (seed paper,
#   ../shared/paper/heterogeneous-sensing-formation.tex)
# Where: Section IV-C, Fig. 4, eq. (n+1_one_leader_distance_based) and Proposition 2
# Stated: R(n+1) merging by the leader's edge R1 -> R(n+1) and R(n+1) -> R2 into a one-leader minimally
#   heterogeneous persistent formation (R1, R2 distance agents, R2 -> R1) gives a minimally
#   heterogeneous persistent formation (interconnection via the leader).
# Encoding: n = 3 instance: R2 -> R1, R2 -> R3 (distance), R3 -> R1, R3 -> R2 (bearing) is one-leader
#   [R1]; R4 joins as in the figure
# Expected properties (checked by tests/integration/test_literature.py): {"class": "heterogeneous", "dof": {"R1": 1, "R2": 0, "R3": 0, "R4": 1}, "generically_rigid": true, "infinitesimally_rigid": true, "merge_cases": {"R4": "interconnection-leader"}, "minimal": true, "persistent": true, "structure": "two-coleaders"}
hetform: 1
name: chen-fig4-merge-one-leader
description: >-
  [chen] Section IV-C, Fig. 4, eq. (n+1_one_leader_distance_based) and Proposition 2. Stated:
  R(n+1) merging by the leader's edge R1 -> R(n+1) and R(n+1) -> R2 into a one-leader minimally
  heterogeneous persistent formation (R1, R2 distance agents, R2 -> R1) gives a minimally
  heterogeneous persistent formation (interconnection via the leader).
agents:
  R1: {sensing: distance, position: [0.0, 0.0]}
  R2: {sensing: distance, position: [3.2, 0.6]}
  R3: {sensing: bearing, position: [1.1, 2.7]}
  R4: {sensing: distance, position: [1.9, -2.3]}
edges:
  - {from: R2, to: R1}
  - {from: R2, to: R3}
  - {from: R3, to: R1}
  - {from: R3, to: R2}
  - {from: R1, to: R4}
  - {from: R4, to: R2}
merge:
  - [R1, R2, R3]
  - [R4]
