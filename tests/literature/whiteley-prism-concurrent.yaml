# Source: W. Whiteley, 'Some matroids from discrete applied geometry', Contemp. Math. 197:171-311, 1996
#   (triangular prism: infinitesimally flexible iff the three lines joining the triangles are
#   concurrent, parallel included)
# Where: Prism: infinitesimally flexible iff the lines a_i b_i are concurrent (projective condition)
# Stated: Triangular prism whose three connecting bars lie on lines through one point O = (0.37, -0.58):
#   NOT infinitesimally rigid.
# Encoding: inner triangle b_i = O + t_i (a_i - O), t = (0.45, 0.6, 0.38)
# Expected properties (checked by tests/integration/test_literature.py): {"class": "distance-only", "generically_rigid": true, "infinitesimally_rigid": false, "minimal": true, "nontrivial_motions": 1}
hetform: 1
name: whiteley-prism-concurrent
description: >-
  [whiteley] Prism: infinitesimally flexible iff the lines a_i b_i are concurrent (projective
  condition). Stated: Triangular prism whose three connecting bars lie on lines through one point
  O = (0.37, -0.58): NOT infinitesimally rigid.
agents:
  V0: {sensing: distance, position: [-2.1, -1.3]}
  V1: {sensing: distance, position: [2.6, -0.9]}
  V2: {sensing: distance, position: [0.2, 2.7]}
  V3: {sensing: distance, position: [-0.7415, -0.904]}
  V4: {sensing: distance, position: [1.708, -0.772]}
  V5: {sensing: distance, position: [0.3054, 0.6664]}
edges:
  - {from: V0, to: V1}
  - {from: V1, to: V2}
  - {from: V0, to: V2}
  - {from: V3, to: V4}
  - {from: V4, to: V5}
  - {from: V3, to: V5}
  - {from: V0, to: V3}
  - {from: V1, to: V4}
  - {from: V2, to: V5}
