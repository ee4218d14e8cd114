hetform: 1
name: t
agents:
  A: {sensing: distance, position: [-1.0e+308, 0.0]}
  B: {sensing: distance, position: [1.0e+308, 0.0]}
edges:
  - {from: A, to: B}
