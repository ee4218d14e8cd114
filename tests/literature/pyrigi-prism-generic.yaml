# Source: PyRigi (github.com/PyRigi/PyRigi): pyrigi/frameworkDB.py realizations asserted in
#   test/framework/rigidity/test_infinitesimal.py (test_is_inf_rigid, test_is_inf_flexible,
#   test_is_min_inf_rigid, test_inf_flexes)
# Where: frameworkDB.ThreePrism() (general realization); test_is_inf_rigid, test_is_min_inf_rigid
# Stated: The triangular prism at PyRigi's general realization is minimally infinitesimally rigid.
# Encoding: lines 0-3, 1-4, 2-5 not concurrent
# Expected properties (checked by tests/integration/test_literature.py): {"class": "distance-only", "generically_rigid": true, "infinitesimally_rigid": true, "minimal": true}
hetform: 1
name: pyrigi-prism-generic
description: >-
  [pyrigi] frameworkDB.ThreePrism() (general realization); test_is_inf_rigid,
  test_is_min_inf_rigid. Stated: The triangular prism at PyRigi's general realization is minimally
  infinitesimally rigid.
agents:
  V0: {sensing: distance, position: [0.0, 0.0]}
  V1: {sensing: distance, position: [3.0, 0.0]}
  V2: {sensing: distance, position: [2.0, 1.0]}
  V3: {sensing: distance, position: [0.0, 4.0]}
  V4: {sensing: distance, position: [2.0, 4.0]}
  V5: {sensing: distance, position: [1.0, 3.0]}
edges:
  - {from: V0, to: V1}
  - {from: V1, to: V2}
  - {from: V0, to: V2}
  - {from: V3, to: V4}
  - {from: V4, to: V5}
  - {from: V3, to: V5}
  - {from: V0, to: V3}
  - {from: V1, to: V4}
  - {from: V2, to: V5}
