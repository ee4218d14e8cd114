# specs/no-stabilizing-gain.yaml with the gains `hetform gains --write-spec` gives it
# (its step-1 has no stabilizing gain, so the target is unstable for every gain vector).
# Besides the undesired static equilibria, `hetform equilibria` finds an attractive
# moving formation: the three agents translate together at speed ~0.0013 in a wrong
# shape (A-C and C-B distances off by ~8 %), stable in the co-moving frame.
hetform: 1
name: three-agents-moving
agents:
  A: {sensing: distance, position: [0.0, 0.0]}
  B: {sensing: bearing, position: [10.0, 0.0]}
  C: {sensing: distance, position: [15.137, 13.521]}
edges:
  - {from: A, to: B, gain: 1.0}
  - {from: B, to: A, gain: 1.0}
  - {from: A, to: C, gain: 0.001}
  - {from: C, to: B, gain: 0.001}
merge:
  - [A, B]
  - [C]
