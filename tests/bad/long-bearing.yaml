hetform: 1
name: t
agents:
  A: {sensing: bearing, position: [0.0, 0.0]}
  B: {sensing: distance, position: [3.0, 0.0]}
edges:
  - {from: A, to: B, bearing: [1.0, 0.0, 0.0]}
