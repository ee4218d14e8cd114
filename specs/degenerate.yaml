# Generically rigid, but the drawn shape is degenerate: C's distance constraint
# to A is perpendicular to the bearing B keeps towards C (the angle at C is a
# right angle), so to first order C can slide along CA's normal without
# changing either constraint: the rigidity matrix loses rank at this shape.
hetform: 1
name: degenerate
agents:
  A: {sensing: distance, position: [0.0, 0.0]}
  B: {sensing: bearing, position: [4.0, 0.0]}
  C: {sensing: distance, position: [2.0, 2.0]}
edges:
  - {from: A, to: B, distance: 4.0}
  - {from: B, to: A, bearing: [-1.0, 0.0]}
  - {from: C, to: A}
  - {from: B, to: C}
