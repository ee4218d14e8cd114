# Not rigid: D keeps only one constraint, so it can slide along a circle round C.
hetform: 1
name: not-rigid
agents:
  A: {sensing: distance, position: [0.0, 0.0]}
  B: {sensing: bearing, position: [4.0, 0.0]}
  C: {sensing: distance, position: [2.0, 3.0]}
  D: {sensing: distance, position: [5.0, 4.0]}
edges:
  - {from: A, to: B, distance: 4.0}
  - {from: B, to: A, bearing: [-1.0, 0.0]}
  - {from: C, to: A}
  - {from: C, to: B}
  - {from: D, to: C}
