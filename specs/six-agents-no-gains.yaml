# The six-agent formation of Section V of Chen, Jayawardhana & Garcia de Marina,
# "Scaling up the formation of agents with heterogeneous sensing", WITHOUT gains:
# `hetform gains` chooses them.  The k1..k10 comments name the paper's gains.
# Constraints exactly as the paper states them; positions sketch the
# shape (the paper's figures are not available: this sketch picks the
# realization with R5 and R6 above the x axis, R5 nearly above R4).
hetform: 1
name: six-agents-no-gains
description: >-
  Paper Section V: a distance/bearing core R1-R2, then R3 and R4 join, then R5 and R6.
agents:
  R1: {sensing: distance, position: [5.0, 0.0]}
  R2: {sensing: bearing, position: [0.0, 0.0]}
  R3: {sensing: bearing, position: [0.0, -5.0]}
  R4: {sensing: distance, position: [-5.0, 0.0]}
  R5: {sensing: bearing, position: [-4.82, 7.66]}
  R6: {sensing: distance, position: [4.82, 7.66]}
edges:
  - {from: R1, to: R2, distance: 5.0}                # k1
  - {from: R2, to: R1, bearing: [1.0, 0.0]}          # k3
  - {from: R1, to: R3, distance: 7.0710678118654755} # k2 = 5 sqrt(2)
  - {from: R2, to: R3, bearing: [0.0, -1.0]}         # k4
  - {from: R3, to: R4, bearing: [-0.7071067811865476, 0.7071067811865476]}  # k5
  - {from: R4, to: R2, distance: 5.0}                # k6
  - {from: R4, to: R5, distance: 7.66}               # k7
  - {from: R5, to: R6, bearing: [1.0, 0.0]}          # k8
  - {from: R6, to: R1, distance: 7.66}               # k9
  - {from: R6, to: R2, distance: 9.05}               # k10
merge:
  - [R1, R2]
  - [R3, R4]
  - [R5, R6]
