# Source: E. D. Bolker, B. Roth, 'When is a bipartite graph a rigid framework?', Pacific J. Math.
#   90(1):27-44, 1980
# Where: Bolker & Roth 1980: K3,3 in the plane is infinitesimally flexible iff its six points lie on a
#   conic
# Stated: K3,3 (distance) with one point moved off the ellipse: infinitesimally rigid.
# Encoding: x = 0.4 + 2.3 cos t, y = -0.3 + 1.1 sin t with W2 moved radially by 15%
# Expected properties (checked by tests/integration/test_literature.py): {"class": "distance-only", "generically_rigid": true, "infinitesimally_rigid": true, "minimal": true}
hetform: 1
name: bolker-k33-offconic
description: >-
  [bolker] Bolker & Roth 1980: K3,3 in the plane is infinitesimally flexible iff its six points
  lie on a conic. Stated: K3,3 (distance) with one point moved off the ellipse: infinitesimally
  rigid.
agents:
  U0: {sensing: distance, position: [2.590367210737141, 0.035564500087788]}
  W0: {sensing: distance, position: [0.858734358294418, 0.777898867538476]}
  U1: {sensing: distance, position: [-0.953552569687295, 0.589346044201549]}
  W1: {sensing: distance, position: [-1.890359146439841, -0.199388893544319]}
  U2: {sensing: distance, position: [-0.922095077026519, -1.200104822170851]}
  W2: {sensing: distance, position: [1.86632011919388, -1.3528183144132344]}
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
