# Two agents with a weak bearing gain: besides the desired shape the closed loop has
# two moving formations (B exactly behind A, the bearing reversed, B chasing A at
# speed 2 k_B d); both unstable.  They exist iff k_B / k_A < 1 / (6 sqrt 3) ~ 0.0962
# (docs/theory.md, "Moving formations of the two-agent pair").
hetform: 1
name: two-agents-moving
agents:
  A: {sensing: distance, position: [0.0, 0.0]}
  B: {sensing: bearing, position: [4.0, 0.0]}
edges:
  - {from: A, to: B, distance: 4.0, gain: 1.0}
  - {from: B, to: A, bearing: [-1.0, 0.0], gain: 0.05}
