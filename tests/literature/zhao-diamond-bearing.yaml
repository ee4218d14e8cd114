# Source: S. Zhao, D. Zelazo, 'Bearing rigidity and almost global bearing-only formation stabilization',
#   IEEE TAC 61(5):1255-1268, 2016
# Where: Theorem 8 (R^2: infinitesimally bearing rigid iff infinitesimally distance rigid) applied to
#   PyRigi's Diamond
# Stated: Square with one diagonal (K4 minus an edge), bearing-only: infinitesimally bearing rigid.
# Encoding: bearing counterpart of PyRigi's Diamond
# Expected properties (checked by tests/integration/test_literature.py): {"class": "bearing-only", "generically_rigid": true, "infinitesimally_rigid": true, "minimal": true}
hetform: 1
name: zhao-diamond-bearing
description: >-
  [zhao] Theorem 8 (R^2: infinitesimally bearing rigid iff infinitesimally distance rigid) applied
  to PyRigi's Diamond. Stated: Square with one diagonal (K4 minus an edge), bearing-only:
  infinitesimally bearing rigid.
agents:
  V0: {sensing: bearing, position: [0.0, 0.0]}
  V1: {sensing: bearing, position: [1.0, 0.0]}
  V2: {sensing: bearing, position: [1.0, 1.0]}
  V3: {sensing: bearing, position: [0.0, 1.0]}
edges:
  - {from: V1, to: V0}
  - {from: V2, to: V1}
  - {from: V3, to: V2}
  - {from: V3, to: V0}
  - {from: V2, to: V0}
