# Source: E. D. Bolker, B. Roth, 'When is a bipartite graph a rigid framework?', Pacific J. Math.
#   90(1):27-44, 1980
# Where: Bolker & Roth 1980: K3,3 in the plane is infinitesimally flexible iff its six points lie on a
#   conic
# Stated: K3,3 (distance) with its six points on an ellipse: NOT infinitesimally rigid.
# Encoding: x = 0.4 + 2.3 cos t, y = -0.3 + 1.1 sin t
# Expected properties (checked by tests/integration/test_literature.py): {"class": "distance-only", "generically_rigid": true, "infinitesimally_rigid": false, "minimal": true, "nontrivial_motions": 1}
hetform: 1
name: bolker-k33-ellipse
description: >-
  [bolker] Bolker & Roth 1980: K3,3 in the plane is infinitesimally flexible iff its six points
  lie on a conic. Stated: K3,3 (distance) with its six points on an ellipse: NOT infinitesimally
  rigid.
agents:
  U0: {sensing: distance, position: [2.590367210737141, 0.035564500087788]}
  W0: {sensing: distance, position: [0.858734358294418, 0.777898867538476]}
  U1: {sensing: distance, position: [-0.953552569687295, 0.589346044201549]}
  W1: {sensing: distance, position: [-1.890359146439841, -0.199388893544319]}
  U2: {sensing: distance, position: [-0.922095077026519, -1.200104822170851]}
  W2: {sensing: distance, position: [1.67506097321207, -1.215494186446291]}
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
