# The smallest heterogeneous formation: a distance agent and a bearing agent
# keeping one constraint each on the same pair.
hetform: 1
name: two-agents
agents:
  A: {sensing: distance, position: [0.0, 0.0]}
  B: {sensing: bearing, position: [4.0, 0.0]}
edges:
  - {from: A, to: B, distance: 4.0, gain: 1.0}
  - {from: B, to: A, bearing: [-1.0, 0.0], gain: 1.0}
