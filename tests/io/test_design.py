"""Tests of hetform.io.design: the spec's ``design`` section read as typed design targets."""

from __future__ import annotations

from hetform.core.model import Design, make_formation
from tests.io.helpers import load


def test_design_targets_are_the_typed_design_section():
    r = load(
        """\
        agents:
          A: {sensing: distance, position: [0.0, 0.0]}
          B: {sensing: bearing, position: [3.0, 4.0]}
        edges:
          - {from: A, to: B}
          - {from: B, to: A}
        design:
          quoted_min_gains: {A->B: 2}
        """
    )
    assert r.ok, r.findings
    d = r.formation.design_targets
    assert d == Design(min_rate=None, gain_range=None, quoted_min_gains={"A->B": 2.0})
    assert isinstance(d.quoted_min_gains["A->B"], float)
    plain = make_formation([("A", "distance", (0, 0)), ("B", "distance", (1, 0))], [("A", "B")])
    assert plain.design_targets == Design()
