# Source: J. Chen, B. Jayawardhana, H. Garcia de Marina, 'Scaling up the formation of agents with
#   heterogeneous sensing: mixed distance and bearing-only' (seed paper,
#   ../shared/paper/heterogeneous-sensing-formation.tex)
# Where: Section III-B, Fig. 2(a)
# Stated: Heterogeneous constraint consistent counterpart of Fig. 2(b): no agent keeps more than two
#   constraints, so the rigid formation is persistent.
# Encoding: figure not in the source; encoded as Fig. 2(b) with the A3-A4 edge reversed (A4 -> A3), which
#   removes the caption's conflict
# Expected properties (checked by tests/integration/test_literature.py): {"class": "heterogeneous", "constraint_consistent": true, "dof": {"A1": 1, "A2": 1, "A3": 0, "A4": 0}, "generically_rigid": true, "minimal": true, "persistent": true, "structure": "two-coleaders"}
hetform: 1
name: chen-fig2a-consistent
description: >-
  [chen] Section III-B, Fig. 2(a). Stated: Heterogeneous constraint consistent counterpart of Fig.
  2(b): no agent keeps more than two constraints, so the rigid formation is persistent.
agents:
  A1: {sensing: distance, position: [0.0, 0.0]}
  A2: {sensing: bearing, position: [4.0, 0.0]}
  A3: {sensing: distance, position: [2.0, 3.0]}
  A4: {sensing: distance, position: [5.0, 3.5]}
edges:
  - {from: A1, to: A2}
  - {from: A2, to: A1}
  - {from: A3, to: A1}
  - {from: A3, to: A2}
  - {from: A4, to: A3}
  - {from: A4, to: A2}
