"""Tests of hetform.io.edges: bearings normalised, constraints derived from the positions."""

from __future__ import annotations

import pytest

from tests.io.helpers import load, only


def test_bearing_is_normalised_and_constraints_derived_from_positions():
    r = load(
        """\
        agents:
          A: {sensing: distance, position: [0.0, 0.0]}
          B: {sensing: bearing, position: [3.0, 4.0]}
        edges:
          - {from: A, to: B}
          - {from: B, to: A}
          - {from: B, to: A, bearing: [30, 40]}
        """
    )
    # the third edge duplicates B->A: check the first two alone, then normalisation separately
    assert only(r, "spec-duplicate-edge").line == 9
    r = load(
        """\
        agents:
          A: {sensing: distance, position: [0.0, 0.0]}
          B: {sensing: bearing, position: [3.0, 4.0]}
          C: {sensing: bearing}
        edges:
          - {from: A, to: B}
          - {from: B, to: A}
          - {from: C, to: A, bearing: [30, 40]}
        """
    )
    assert r.ok, r.findings
    ab, ba, ca = r.formation.edges
    assert ab.derived and ab.kind == "distance" and ab.distance == 5.0 and ab.bearing is None
    assert ba.derived and ba.bearing == pytest.approx((-0.6, -0.8), abs=1e-15)
    assert not ca.derived and ca.bearing == pytest.approx((0.6, 0.8), abs=1e-15)
    assert r.formation.merge is None and r.formation.design == {}
    assert r.formation.description == "" and r.formation.dimension == 2
