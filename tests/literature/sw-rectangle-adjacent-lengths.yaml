# Source: B. Servatius, W. Whiteley, 'Constraining plane configurations in computer-aided design:
#   combinatorics of directions and lengths', SIAM J. Discrete Math. 12(1):136-153, 1999
# Where: Theorem (direction-length count); CAD rectangle: four side directions plus two side lengths
# Stated: A quadrilateral with the directions of its four sides and the lengths of two adjacent sides (6
#   = 2n-2, count satisfied): generically rigid, and infinitesimally rigid at the rectangle.
# Encoding: sides P1P2 and P2P3 carry a length and a direction (distance agent <-> bearing agent), P3P4
#   and P4P1 a direction from bearing agent P4
# Expected properties (checked by tests/integration/test_literature.py): {"class": "heterogeneous", "generically_rigid": true, "infinitesimally_rigid": true, "minimal": true}
hetform: 1
name: sw-rectangle-adjacent-lengths
description: >-
  [sw] Theorem (direction-length count); CAD rectangle: four side directions plus two side
  lengths. Stated: A quadrilateral with the directions of its four sides and the lengths of two
  adjacent sides (6 = 2n-2, count satisfied): generically rigid, and infinitesimally rigid at the
  rectangle.
agents:
  P1: {sensing: distance, position: [0.0, 0.0]}
  P2: {sensing: bearing, position: [4.0, 0.0]}
  P3: {sensing: distance, position: [4.0, 2.5]}
  P4: {sensing: bearing, position: [0.0, 2.5]}
edges:
  - {from: P1, to: P2}
  - {from: P2, to: P1}
  - {from: P2, to: P3}
  - {from: P3, to: P2}
  - {from: P4, to: P3}
  - {from: P4, to: P1}
