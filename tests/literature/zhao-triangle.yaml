# Source: S. Zhao, D. Zelazo, 'Bearing rigidity and almost global bearing-only formation stabilization',
#   IEEE TAC 61(5):1255-1268, 2016
# Where: Sec. III (infinitesimal bearing rigidity, rank(R_B) = dn - d - 1) ; Theorem 8 (in R^2
#   infinitesimal bearing rigidity <=> infinitesimal distance rigidity)
# Stated: A non-degenerate triangle with bearing constraints on its three edges is infinitesimally
#   bearing rigid (rank 3 = 2n-3).
# Encoding: generic triangle
# Expected properties (checked by tests/integration/test_literature.py): {"class": "bearing-only", "generically_rigid": true, "infinitesimally_rigid": true, "minimal": true}
hetform: 1
name: zhao-triangle
description: >-
  [zhao] Sec. III (infinitesimal bearing rigidity, rank(R_B) = dn - d - 1) ; Theorem 8 (in R^2
  infinitesimal bearing rigidity <=> infinitesimal distance rigidity). Stated: A non-degenerate
  triangle with bearing constraints on its three edges is infinitesimally bearing rigid (rank 3 =
  2n-3).
agents:
  A: {sensing: bearing, position: [0.0, 0.0]}
  B: {sensing: bearing, position: [4.1, 0.3]}
  C: {sensing: bearing, position: [1.6, 2.7]}
edges:
  - {from: B, to: A}
  - {from: C, to: A}
  - {from: C, to: B}
