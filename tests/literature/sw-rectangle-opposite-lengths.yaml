# Source: B. Servatius, W. Whiteley, 'Constraining plane configurations in computer-aided design:
#   combinatorics of directions and lengths', SIAM J. Discrete Math. 12(1):136-153, 1999
# Where: Theorem (direction-length count) for the graph; first-order theory of direction-length designs
#   (Whiteley, companion paper 'geometry of directions and lengths') for the special position
# Stated: Directions of the four sides plus the lengths of two OPPOSITE sides: the count holds
#   (generically rigid), but at a rectangle the two direction-only sides are parallel, so the
#   height can change to first order: NOT infinitesimally rigid (one non-trivial motion); in fact
#   every rectangle of the same width satisfies all six constraints, so the realizations form a
#   continuum.
# Encoding: special position: sides P2P3 and P4P1 (direction-only) are parallel
# Expected properties (checked by tests/integration/test_literature.py): {"class": "heterogeneous", "generically_rigid": true, "infinitesimally_rigid": false, "minimal": true, "nontrivial_motions": 1, "realization_continuum": true}
hetform: 1
name: sw-rectangle-opposite-lengths
description: >-
  [sw] Theorem (direction-length count) for the graph; first-order theory of direction-length
  designs (Whiteley, companion paper 'geometry of directions and lengths') for the special
  position. Stated: Directions of the four sides plus the lengths of two OPPOSITE sides: the count
  holds (generically rigid), but at a rectangle the two direction-only sides are parallel, so the
  height can change to first order: NOT infinitesimally rigid (one non-trivial motion); in fact
  every rectangle of the same width satisfies all six constraints, so the realizations form a
  continuum.
agents:
  P1: {sensing: distance, position: [0.0, 0.0]}
  P2: {sensing: bearing, position: [4.0, 0.0]}
  P3: {sensing: distance, position: [4.0, 2.5]}
  P4: {sensing: bearing, position: [0.0, 2.5]}
edges:
  - {from: P1, to: P2}
  - {from: P2, to: P1}
  - {from: P3, to: P4}
  - {from: P4, to: P3}
  - {from: P2, to: P3}
  - {from: P4, to: P1}
