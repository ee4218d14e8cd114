# Source: S. Zhao, D. Zelazo, 'Bearing rigidity and almost global bearing-only formation stabilization',
#   IEEE TAC 61(5):1255-1268, 2016
# Where: Sec. III (bearing rigidity <=> infinitesimal bearing rigidity; collinear frameworks)
# Stated: Three collinear points with all three bearings along the line: the bearings cannot fix where
#   the middle point sits on the line, so the framework is NOT (infinitesimally) bearing rigid,
#   although the graph is generically bearing rigid (the sliding is a finite motion: a continuum
#   of realizations).
# Encoding: special collinear position with exactly representable coordinates (C = 3 B); the bearing rays
#   overlap
# Expected properties (checked by tests/integration/test_literature.py): {"class": "bearing-only", "generically_rigid": true, "infinitesimally_rigid": false, "minimal": true, "nontrivial_motions": 1, "realization_continuum": true}
hetform: 1
name: zhao-collinear-triangle
description: >-
  [zhao] Sec. III (bearing rigidity <=> infinitesimal bearing rigidity; collinear frameworks).
  Stated: Three collinear points with all three bearings along the line: the bearings cannot fix
  where the middle point sits on the line, so the framework is NOT (infinitesimally) bearing
  rigid, although the graph is generically bearing rigid (the sliding is a finite motion: a
  continuum of realizations).
agents:
  A: {sensing: bearing, position: [0.0, 0.0]}
  B: {sensing: bearing, position: [1.25, 0.75]}
  C: {sensing: bearing, position: [3.75, 2.25]}
edges:
  - {from: B, to: A}
  - {from: C, to: A}
  - {from: C, to: B}
