# Source: S. Zhao, D. Zelazo, 'Bearing rigidity and almost global bearing-only formation stabilization',
#   IEEE TAC 61(5):1255-1268, 2016
# Where: Sec. III examples (a quadrilateral without a diagonal is not bearing rigid) ; Theorem 8
# Stated: Bearing-only 4-cycle on a square: every rectangle has the same bearings, so NOT bearing rigid
#   (4 < 2n-3 = 5 constraints).
# Encoding: bearing counterpart of PyRigi's Square
# Expected properties (checked by tests/integration/test_literature.py): {"class": "bearing-only", "generically_rigid": false, "infinitesimally_rigid": false}
hetform: 1
name: zhao-square-bearing
description: >-
  [zhao] Sec. III examples (a quadrilateral without a diagonal is not bearing rigid) ; Theorem 8.
  Stated: Bearing-only 4-cycle on a square: every rectangle has the same bearings, so NOT bearing
  rigid (4 < 2n-3 = 5 constraints).
agents:
  V0: {sensing: bearing, position: [0.0, 0.0]}
  V1: {sensing: bearing, position: [1.0, 0.0]}
  V2: {sensing: bearing, position: [1.0, 1.0]}
  V3: {sensing: bearing, position: [0.0, 1.0]}
edges:
  - {from: V0, to: V1}
  - {from: V1, to: V2}
  - {from: V2, to: V3}
  - {from: V3, to: V0}
