# Source: J. Chen, B. Jayawardhana, H. Garcia de Marina, 'Scaling up the formation of agents with
#   heterogeneous sensing: mixed distance and bearing-only' (seed paper,
#   ../shared/paper/heterogeneous-sensing-formation.tex)
# Where: Section III-B, Fig. 2(b) and the paragraph before Definition (heterogeneous persistent)
# Stated: Heterogeneous constraint NON-consistent: A3 keeps three distances (to A1, A2, A4) while A4
#   only keeps its distance to A2 and can orbit around it, so A3 cannot fulfil all three: rigid
#   but not persistent.
# Encoding: the figure is not in the LaTeX source; the graph follows the caption (A3 -> A1, A2, A4; A4 ->
#   A2) on the core A1 <-> A2, as tests/catalogue.fig2b
# Expected properties (checked by tests/integration/test_literature.py): {"class": "heterogeneous", "constraint_consistent": false, "generically_rigid": true, "minimal": true, "persistent": false}
hetform: 1
name: chen-fig2b-not-consistent
description: >-
  [chen] Section III-B, Fig. 2(b) and the paragraph before Definition (heterogeneous persistent).
  Stated: Heterogeneous constraint NON-consistent: A3 keeps three distances (to A1, A2, A4) while
  A4 only keeps its distance to A2 and can orbit around it, so A3 cannot fulfil all three: rigid
  but not persistent.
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
  - {from: A3, to: A4}
  - {from: A4, to: A2}
