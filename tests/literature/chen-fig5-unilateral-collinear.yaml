# Source: T.-S. Tay, W. Whiteley, 'Generating isostatic frameworks', Structural Topology 11:21-69, 1985
#   (vertex addition: the new vertex must not be collinear with its two neighbours)
# Where: Tay & Whiteley 1985 (vertex addition needs non-collinear neighbours); the seed paper's
#   Proposition 3 excludes it ('R1 and R2, which are not collinear')
# Stated: With R(n+1) exactly collinear with R1 and R2 its two distance constraints are parallel (the
#   two circles are tangent at R(n+1)): generically rigid graph, but NOT infinitesimally rigid at
#   this position.
# Encoding: special (collinear/tangency) position of chen-fig5-unilateral with exactly representable
#   coordinates
# Expected properties (checked by tests/integration/test_literature.py): {"class": "heterogeneous", "generically_rigid": true, "infinitesimally_rigid": false, "minimal": true}
hetform: 1
name: chen-fig5-unilateral-collinear
description: >-
  [tay] Tay & Whiteley 1985 (vertex addition needs non-collinear neighbours); the seed paper's
  Proposition 3 excludes it ('R1 and R2, which are not collinear'). Stated: With R(n+1) exactly
  collinear with R1 and R2 its two distance constraints are parallel (the two circles are tangent
  at R(n+1)): generically rigid graph, but NOT infinitesimally rigid at this position.
agents:
  R1: {sensing: distance, position: [0.0, 0.0]}
  R2: {sensing: distance, position: [1.25, 0.5]}
  R3: {sensing: bearing, position: [0.375, 1.875]}
  R4: {sensing: distance, position: [3.125, 1.25]}
edges:
  - {from: R2, to: R1}
  - {from: R2, to: R3}
  - {from: R3, to: R1}
  - {from: R3, to: R2}
  - {from: R4, to: R1}
  - {from: R4, to: R2}
