# The agents of the paper's Section V example (specs/six-agents.yaml): the same ids, sensing and
# positions, no edges. `hetform design specs/agents-six.yaml` chooses the edges, the merge order
# (by the paper's cases) and the gains; `--write-spec OUT.yaml` writes a spec `hetform check`
# certifies. `edges: []` keeps this file a valid spec for every other command too.
hetform: 1
name: agents-six
description: >-
  The six agents of the paper's Section V (sensing and positions of specs/six-agents.yaml),
  without edges: the input of `hetform design`.
agents:
  R1: {sensing: distance, position: [5.0, 0.0]}
  R2: {sensing: bearing, position: [0.0, 0.0]}
  R3: {sensing: bearing, position: [0.0, -5.0]}
  R4: {sensing: distance, position: [-5.0, 0.0]}
  R5: {sensing: bearing, position: [-4.82, 7.66]}
  R6: {sensing: distance, position: [4.82, 7.66]}
edges: []
