# Source: J. Chen, B. Jayawardhana, H. Garcia de Marina, 'Scaling up the formation of agents with
#   heterogeneous sensing: mixed distance and bearing-only' (seed paper,
#   ../shared/paper/heterogeneous-sensing-formation.tex)
# Where: Section IV-D, Fig. 5, eq. (n+1_unilateral_distance) and Proposition 3
# Stated: A distance agent R(n+1) establishing two links unilaterally to non-collinear R1, R2 keeps the
#   formation minimally heterogeneous persistent; the DOF of the old agents are unchanged (C1
#   unilateral merging).
# Encoding: Fig. 4's original one-leader formation plus R4 -> R1, R4 -> R2
# Expected properties (checked by tests/integration/test_literature.py): {"class": "heterogeneous", "dof": {"R1": 2, "R2": 0, "R3": 0, "R4": 0}, "generically_rigid": true, "infinitesimally_rigid": true, "merge_cases": {"R4": "unilateral"}, "minimal": true, "persistent": true, "structure": "one-leader"}
hetform: 1
name: chen-fig5-unilateral
description: >-
  [chen] Section IV-D, Fig. 5, eq. (n+1_unilateral_distance) and Proposition 3. Stated: A distance
  agent R(n+1) establishing two links unilaterally to non-collinear R1, R2 keeps the formation
  minimally heterogeneous persistent; the DOF of the old agents are unchanged (C1 unilateral
  merging).
agents:
  R1: {sensing: distance, position: [0.0, 0.0]}
  R2: {sensing: distance, position: [3.2, 0.6]}
  R3: {sensing: bearing, position: [1.1, 2.7]}
  R4: {sensing: distance, position: [-1.7, 2.2]}
edges:
  - {from: R2, to: R1}
  - {from: R2, to: R3}
  - {from: R3, to: R1}
  - {from: R3, to: R2}
  - {from: R4, to: R1}
  - {from: R4, to: R2}
merge:
  - [R1, R2, R3]
  - [R4]
