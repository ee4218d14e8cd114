hetform: 1
name: t
agents:
  A: {sensing: distance, position: [0.0, 0.0]}
  "A": {sensing: distance}
edges: []
