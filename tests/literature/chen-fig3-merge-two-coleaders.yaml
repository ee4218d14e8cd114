# Source: J. Chen, B. Jayawardhana, H. Garcia de Marina, 'Scaling up the formation of agents with
#   heterogeneous sensing: mixed distance and bearing-only' (seed paper,
#   ../shared/paper/heterogeneous-sensing-formation.tex)
# Where: Section IV-B, Fig. 3, eq. (Rn+1_distance_two_leaders) and Proposition 1
# Stated: A distance agent R(n+1) merging by R1 -> R(n+1) and R(n+1) -> R2 into a formation whose
#   co-leaders R1, R2 are linked gives an (n+1)-agent minimally heterogeneous persistent formation
#   (interconnection merging via a co-leader).
# Encoding: n = 3 instance of the figure's graph (R3 -> R1, R3 -> R2 complete the original formation); the
#   text says the link is R2 -> R1 but the equation has R1 -> R2, which is used
# Expected properties (checked by tests/integration/test_literature.py): {"class": "heterogeneous", "dof": {"R1": 0, "R2": 1, "R3": 0, "R4": 1}, "generically_rigid": true, "infinitesimally_rigid": true, "merge_cases": {"R4": "interconnection-coleader"}, "minimal": true, "persistent": true, "structure": "two-coleaders"}
hetform: 1
name: chen-fig3-merge-two-coleaders
description: >-
  [chen] Section IV-B, Fig. 3, eq. (Rn+1_distance_two_leaders) and Proposition 1. Stated: A
  distance agent R(n+1) merging by R1 -> R(n+1) and R(n+1) -> R2 into a formation whose co-leaders
  R1, R2 are linked gives an (n+1)-agent minimally heterogeneous persistent formation
  (interconnection merging via a co-leader).
agents:
  R1: {sensing: distance, position: [0.0, 0.0]}
  R2: {sensing: bearing, position: [3.5, 0.4]}
  R3: {sensing: distance, position: [1.6, 2.9]}
  R4: {sensing: distance, position: [2.2, -2.4]}
edges:
  - {from: R1, to: R2}
  - {from: R2, to: R3}
  - {from: R3, to: R1}
  - {from: R3, to: R2}
  - {from: R1, to: R4}
  - {from: R4, to: R2}
merge:
  - [R1, R2, R3]
  - [R4]
