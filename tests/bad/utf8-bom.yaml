hetform: 1
name: t
agents:
  A: {sensing: distance, position: [0.0, 0.0]}
  B: {sensing: distance, position: [3.0, 0.0]}
edges:
  - {from: A, to: B, distance: 3.0}
