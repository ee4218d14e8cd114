# Distance-only, minimally rigid (Laman: 2n-3 = 5 edges on 4 agents): a
# leader L, a first follower F and two followers.
hetform: 1
name: laman-distance
agents:
  L: {sensing: distance, position: [0.0, 0.0]}
  F: {sensing: distance, position: [3.0, 0.0]}
  P: {sensing: distance, position: [1.0, 2.5]}
  Q: {sensing: distance, position: [3.5, 2.0]}
edges:
  - {from: F, to: L}
  - {from: P, to: L}
  - {from: P, to: F}
  - {from: Q, to: F}
  - {from: Q, to: P}
