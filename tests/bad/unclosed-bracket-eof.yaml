hetform: 1
name: t
agents:
  A: {sensing: distance}
edges: [{from: A, to: B, distance: 1.0}
