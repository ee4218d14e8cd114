hetform: 1
name: t
agents:
  A: {sensing: distance, position: [0.0, 0.0]}
  2024-01-01: {sensing: distance}
edges: []
