# Source: S. Zhao, D. Zelazo, 'Bearing rigidity and almost global bearing-only formation stabilization',
#   IEEE TAC 61(5):1255-1268, 2016
# Where: Theorem 8 with Bolker & Roth 1980
# Stated: The same bearing-only K3,3 with one point moved off the ellipse (radially by 15%):
#   infinitesimally bearing rigid.
# Encoding: generic counterpart of zhao-k33-ellipse-bearing
# Expected properties (checked by tests/integration/test_literature.py): {"class": "bearing-only", "generically_rigid": true, "infinitesimally_rigid": true, "minimal": true}
hetform: 1
name: zhao-k33-offconic-bearing
description: >-
  [zhao] Theorem 8 with Bolker & Roth 1980. Stated: The same bearing-only K3,3 with one point
  moved off the ellipse (radially by 15%): infinitesimally bearing rigid.
agents:
  U0: {sensing: bearing, position: [2.590367210737141, 0.035564500087788]}
  W0: {sensing: bearing, position: [0.858734358294418, 0.777898867538476]}
  U1: {sensing: bearing, position: [-0.953552569687295, 0.589346044201549]}
  W1: {sensing: bearing, position: [-1.890359146439841, -0.199388893544319]}
  U2: {sensing: bearing, position: [-0.922095077026519, -1.200104822170851]}
  W2: {sensing: bearing, position: [1.86632011919388, -1.3528183144132344]}
edges:
  - {from: U0, to: W0}
  - {from: U0, to: W1}
  - {from: U0, to: W2}
  - {from: U1, to: W0}
  - {from: U1, to: W1}
  - {from: U1, to: W2}
  - {from: U2, to: W0}
  - {from: U2, to: W1}
  - {from: U2, to: W2}
