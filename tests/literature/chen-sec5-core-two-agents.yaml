# Source: J. Chen, B. Jayawardhana, H. Garcia de Marina, 'Scaling up the formation of agents with
#   heterogeneous sensing: mixed distance and bearing-only' (seed paper,
#   ../shared/paper/heterogeneous-sensing-formation.tex)
# Where: Section V (2-agent core R1-R2) and Sec. IV-B (co-leaders R1, R2 linked)
# Stated: A distance agent and a bearing agent measuring each other (d12 = 5, g21 = [1,0]) form a rigid
#   heterogeneous core, 2 = 2n-2 constraints, each agent with one DOF (two co-leaders).
# Encoding: smallest heterogeneous rigid formation
# Expected properties (checked by tests/integration/test_literature.py): {"class": "heterogeneous", "dof": {"R1": 1, "R2": 1}, "generically_rigid": true, "infinitesimally_rigid": true, "minimal": true, "persistent": true, "structure": "two-coleaders"}
hetform: 1
name: chen-sec5-core-two-agents
description: >-
  [chen] Section V (2-agent core R1-R2) and Sec. IV-B (co-leaders R1, R2 linked). Stated: A
  distance agent and a bearing agent measuring each other (d12 = 5, g21 = [1,0]) form a rigid
  heterogeneous core, 2 = 2n-2 constraints, each agent with one DOF (two co-leaders).
agents:
  R1: {sensing: distance, position: [5.0, 0.0]}
  R2: {sensing: bearing, position: [0.0, 0.0]}
edges:
  - {from: R1, to: R2, distance: 5.0}
  - {from: R2, to: R1, bearing: [1.0, 0.0]}
