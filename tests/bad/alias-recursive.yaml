hetform: 1
name: t
agents: &ag
  A: {sensing: distance, position: [0.0, 0.0]}
  B: *ag
edges:
  - {from: A, to: B, distance: 3.0}
