# Source: B. Servatius, W. Whiteley, 'Constraining plane configurations in computer-aided design:
#   combinatorics of directions and lengths', SIAM J. Discrete Math. 12(1):136-153, 1999
# Where: Theorem (direction-length count)
# Stated: The same direction-length graph as sw-rectangle-opposite-lengths at a generic quadrilateral
#   (no two sides parallel): rigid and infinitesimally rigid.
# Encoding: generic counterpart of the rectangle special position
# Expected properties (checked by tests/integration/test_literature.py): {"class": "heterogeneous", "generically_rigid": true, "infinitesimally_rigid": true, "minimal": true}
hetform: 1
name: sw-quadrilateral-opposite-lengths-generic
description: >-
  [sw] Theorem (direction-length count). Stated: The same direction-length graph as
  sw-rectangle-opposite-lengths at a generic quadrilateral (no two sides parallel): rigid and
  infinitesimally rigid.
agents:
  P1: {sensing: distance, position: [0.0, 0.0]}
  P2: {sensing: bearing, position: [4.0, 0.0]}
  P3: {sensing: distance, position: [3.4, 2.7]}
  P4: {sensing: bearing, position: [0.6, 2.2]}
edges:
  - {from: P1, to: P2}
  - {from: P2, to: P1}
  - {from: P3, to: P4}
  - {from: P4, to: P3}
  - {from: P2, to: P3}
  - {from: P4, to: P1}
