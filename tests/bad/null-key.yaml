hetform: 1
name: t
agents:
  A: {sensing: distance, position: [0.0, 0.0]}
  ~: {sensing: distance}
edges: []
