# Source: J. Chen, B. Jayawardhana, H. Garcia de Marina, 'Scaling up the formation of agents with
#   heterogeneous sensing: mixed distance and bearing-only' (seed paper,
#   ../shared/paper/heterogeneous-sensing-formation.tex)
# Where: Section V (simulation setup, Fig. 6 graphs), constraints as printed
# Stated: The six-agent formation built by the merges of Section V is minimally heterogeneous persistent
#   (2n-2 = 10 edges, rigid); R3 and R5 keep one constraint each (one DOF: two co-leaders, Sec.
#   III-B); R4 joins via the leader R3 (Prop. 2), R6 unilaterally (Prop. 3), R5 via the co-leader
#   R4 (Prop. 1).
# Encoding: the paper's worked example; the first merge (R3) is computed with Prop. 1 in the paper but has
#   no edge out of R3, which hetform classifies receive-only (docs/theory.md 0.4), so it is not
#   asserted
# Expected properties (checked by tests/integration/test_literature.py): {"class": "heterogeneous", "dof": {"R1": 0, "R2": 0, "R3": 1, "R4": 0, "R5": 1, "R6": 0}, "generically_rigid": true, "infinitesimally_rigid": true, "merge_cases": {"R4": "interconnection-leader", "R5": "interconnection-coleader", "R6": "unilateral"}, "minimal": true, "persistent": true, "structure": "two-coleaders"}
hetform: 1
name: chen-sec5-six-agents
description: >-
  [chen] Section V (simulation setup, Fig. 6 graphs), constraints as printed. Stated: The
  six-agent formation built by the merges of Section V is minimally heterogeneous persistent (2n-2
  = 10 edges, rigid); R3 and R5 keep one constraint each (one DOF: two co-leaders, Sec. III-B); R4
  joins via the leader R3 (Prop. 2), R6 unilaterally (Prop. 3), R5 via the co-leader R4 (Prop. 1).
agents:
  R1: {sensing: distance, position: [5.0, 0.0]}
  R2: {sensing: bearing, position: [0.0, 0.0]}
  R3: {sensing: bearing, position: [0.0, -5.0]}
  R4: {sensing: distance, position: [-5.0, 0.0]}
  R5: {sensing: bearing, position: [-4.82, 7.66]}
  R6: {sensing: distance, position: [4.82, 7.66]}
edges:
  - {from: R1, to: R2, distance: 5.0}
  - {from: R2, to: R1, bearing: [1.0, 0.0]}
  - {from: R1, to: R3, distance: 7.0710678118654755}
  - {from: R2, to: R3, bearing: [0.0, -1.0]}
  - {from: R3, to: R4, bearing: [-0.7071067811865476, 0.7071067811865476]}
  - {from: R4, to: R2, distance: 5.0}
  - {from: R4, to: R5, distance: 7.66}
  - {from: R5, to: R6, bearing: [1.0, 0.0]}
  - {from: R6, to: R1, distance: 7.66}
  - {from: R6, to: R2, distance: 9.05}
merge:
  - [R1, R2]
  - [R3]
  - [R4]
  - [R6]
  - [R5]
