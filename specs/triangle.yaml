# Three agents: the two-agent core and a distance agent C joining unilaterally
# (case C1): C measures both A and B, neither measures C.
hetform: 1
name: triangle
agents:
  A: {sensing: distance, position: [0.0, 0.0]}
  B: {sensing: bearing, position: [4.0, 0.0]}
  C: {sensing: distance, position: [2.0, 3.0]}
edges:
  - {from: A, to: B, distance: 4.0, gain: 1.0}
  - {from: B, to: A, bearing: [-1.0, 0.0], gain: 1.0}
  - {from: C, to: A, gain: 1.0}     # distance taken from the positions
  - {from: C, to: B, gain: 1.0}
merge:
  - [A, B]
  - [C]
