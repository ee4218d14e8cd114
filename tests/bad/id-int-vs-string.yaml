hetform: 1
name: t
agents:
  1: {sensing: distance}
  "1": {sensing: distance}
edges:
  - {from: "1", to: 1, distance: 1.0}
