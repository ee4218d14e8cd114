# Source: PyRigi (github.com/PyRigi/PyRigi): pyrigi/frameworkDB.py realizations asserted in
#   test/framework/rigidity/test_infinitesimal.py (test_is_inf_rigid, test_is_inf_flexible,
#   test_is_min_inf_rigid, test_inf_flexes)
# Where: frameworkDB.CompleteBipartite(3, 3, 'dixonI'); test_is_inf_flexible; continuous flexibility:
#   Dixon 1899
# Stated: K3,3 with one part on the y axis and the other on the x axis (Dixon I, a degenerate conic) is
#   infinitesimally flexible; this is Dixon's first mechanism, continuously deformable (Dixon
#   1899), so its constraints have a continuum of realizations.
# Encoding: special position: the two axes form a conic
# Expected properties (checked by tests/integration/test_literature.py): {"class": "distance-only", "generically_rigid": true, "infinitesimally_rigid": false, "minimal": true, "realization_continuum": true}
hetform: 1
name: pyrigi-k33-dixon1
description: >-
  [pyrigi] frameworkDB.CompleteBipartite(3, 3, 'dixonI'); test_is_inf_flexible; continuous
  flexibility: Dixon 1899. Stated: K3,3 with one part on the y axis and the other on the x axis
  (Dixon I, a degenerate conic) is infinitesimally flexible; this is Dixon's first mechanism,
  continuously deformable (Dixon 1899), so its constraints have a continuum of realizations.
agents:
  V0: {sensing: distance, position: [0.0, 1.0]}
  V1: {sensing: distance, position: [0.0, -2.0]}
  V2: {sensing: distance, position: [0.0, 3.0]}
  V3: {sensing: distance, position: [-1.0, 0.0]}
  V4: {sensing: distance, position: [2.0, 0.0]}
  V5: {sensing: distance, position: [-3.0, 0.0]}
edges:
  - {from: V0, to: V3}
  - {from: V0, to: V4}
  - {from: V0, to: V5}
  - {from: V1, to: V3}
  - {from: V1, to: V4}
  - {from: V1, to: V5}
  - {from: V2, to: V3}
  - {from: V2, to: V4}
  - {from: V2, to: V5}
