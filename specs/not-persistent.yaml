# Rigid but not persistent, as in the paper's Fig. 2(b): R3 must keep three
# distances (to R1, R2 and R4) while R4 only keeps its distance to R2, so R4
# can orbit R2 and R3 cannot satisfy all three constraints.
hetform: 1
name: not-persistent
agents:
  R1: {sensing: distance, position: [0.0, 0.0]}
  R2: {sensing: bearing, position: [4.0, 0.0]}
  R3: {sensing: distance, position: [2.0, 3.0]}
  R4: {sensing: distance, position: [5.0, 3.5]}
edges:
  - {from: R1, to: R2}
  - {from: R2, to: R1}
  - {from: R3, to: R1}
  - {from: R3, to: R2}
  - {from: R3, to: R4}
  - {from: R4, to: R2}
