# Source: S. Zhao, D. Zelazo, 'Bearing rigidity and almost global bearing-only formation stabilization',
#   IEEE TAC 61(5):1255-1268, 2016
# Where: Theorem 8 (R^2 equivalence of infinitesimal bearing and distance rigidity) with Bolker & Roth
#   1980 (K3,3 on a conic)
# Stated: K3,3 with its six points on an ellipse, bearing-only: generically bearing rigid graph, but NOT
#   infinitesimally bearing rigid at this position; since infinitesimal bearing rigidity is
#   equivalent to bearing rigidity (bearing equations are linear in the positions), other shapes
#   with the same bearings exist arbitrarily close: a continuum of realizations.
# Encoding: special position: x = 0.4 + 2.3 cos t, y = -0.3 + 1.1 sin t
# Expected properties (checked by tests/integration/test_literature.py): {"class": "bearing-only", "generically_rigid": true, "infinitesimally_rigid": false, "minimal": true, "nontrivial_motions": 1, "realization_continuum": true}
hetform: 1
name: zhao-k33-ellipse-bearing
description: >-
  [zhao] Theorem 8 (R^2 equivalence of infinitesimal bearing and distance rigidity) with Bolker &
  Roth 1980 (K3,3 on a conic). Stated: K3,3 with its six points on an ellipse, bearing-only:
  generically bearing rigid graph, but NOT infinitesimally bearing rigid at this position; since
  infinitesimal bearing rigidity is equivalent to bearing rigidity (bearing equations are linear
  in the positions), other shapes with the same bearings exist arbitrarily close: a continuum of
  realizations.
agents:
  U0: {sensing: bearing, position: [2.590367210737141, 0.035564500087788]}
  W0: {sensing: bearing, position: [0.858734358294418, 0.777898867538476]}
  U1: {sensing: bearing, position: [-0.953552569687295, 0.589346044201549]}
  W1: {sensing: bearing, position: [-1.890359146439841, -0.199388893544319]}
  U2: {sensing: bearing, position: [-0.922095077026519, -1.200104822170851]}
  W2: {sensing: bearing, position: [1.67506097321207, -1.215494186446291]}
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
