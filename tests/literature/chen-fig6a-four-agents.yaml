# Source: J. Chen, B. Jayawardhana, H. Garcia de Marina, 'Scaling up the formation of agents with
#   heterogeneous sensing: mixed distance and bearing-only' (seed paper,
#   ../shared/paper/heterogeneous-sensing-formation.tex)
# Where: Section V, Fig. 6(a): first merging case (R3 and R4 join the two-agent core)
# Stated: After the first merging case the four-agent formation is minimally heterogeneous persistent;
#   R4 joins through R3, which has two DOF at that point (Prop. 2); R3 and R4 then keep one
#   constraint each.
# Encoding: intermediate formation of the worked example, constraints as printed
# Expected properties (checked by tests/integration/test_literature.py): {"class": "heterogeneous", "dof": {"R1": 0, "R2": 0, "R3": 1, "R4": 1}, "generically_rigid": true, "infinitesimally_rigid": true, "merge_cases": {"R4": "interconnection-leader"}, "minimal": true, "persistent": true, "structure": "two-coleaders"}
hetform: 1
name: chen-fig6a-four-agents
description: >-
  [chen] Section V, Fig. 6(a): first merging case (R3 and R4 join the two-agent core). Stated:
  After the first merging case the four-agent formation is minimally heterogeneous persistent; R4
  joins through R3, which has two DOF at that point (Prop. 2); R3 and R4 then keep one constraint
  each.
agents:
  R1: {sensing: distance, position: [5.0, 0.0]}
  R2: {sensing: bearing, position: [0.0, 0.0]}
  R3: {sensing: bearing, position: [0.0, -5.0]}
  R4: {sensing: distance, position: [-5.0, 0.0]}
edges:
  - {from: R1, to: R2, distance: 5.0}
  - {from: R2, to: R1, bearing: [1.0, 0.0]}
  - {from: R1, to: R3, distance: 7.0710678118654755}
  - {from: R2, to: R3, bearing: [0.0, -1.0]}
  - {from: R3, to: R4, bearing: [-0.7071067811865476, 0.7071067811865476]}
  - {from: R4, to: R2, distance: 5.0}
merge:
  - [R1, R2]
  - [R3]
  - [R4]
