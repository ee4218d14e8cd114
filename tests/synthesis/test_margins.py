"""Tests of hetform.synthesis.margins: each final gain's stabilizing interval, others fixed.

The ends are checked by ``hetform.dynamics.stability`` on either side; an unstable final
formation gets no margins and no "critical later" claims.
"""

from __future__ import annotations

import numpy as np
import pytest

from hetform.geometry.structure import merge_order
from hetform.synthesis import Interval, synthesize
from tests.synthesis.helpers import _gram, _known, _verdict


def test_six_agents_final_margin_of_R6_R1(six):
    # Final margin of R6->R1 (others as printed): (0.211, inf), narrower than its
    # unilateral step's (0, inf), hence "critical later".
    f, p, res = six
    k61 = next(i for i, e in enumerate(f.edges) if f.edge_key(e) == "R6->R1")
    mg = next(m for m in res.margins if m.edges == (k61,))
    assert mg.final.low == pytest.approx(0.2111, rel=1e-3) and mg.final.high is None
    assert mg.at_step == Interval(None, None) and mg.critical_later
    base = [e.gain for e in f.edges]

    def at(k):
        g = list(base)
        g[k61] = k
        return _verdict(f, p, g)

    assert at(0.15) is False and at(0.3) is True
    assert at(mg.final.low * 0.99) is False and at(mg.final.low * 1.01) is True


@pytest.mark.parametrize(("n", "seed"), [(4, 4), (5, 19)])
def test_margins_ends_by_stability(n, seed):
    f = _known(n, seed)
    p = f.sketch()
    res = synthesize(f, p, merge_order(f))
    assert res.final.certified
    finite = 0
    for mg in res.margins:
        (e,) = mg.edges
        assert mg.final.contains(mg.value)

        def at(k, e=e):
            g = list(res.gains)
            g[e] = k
            return _verdict(f, p, g)

        assert at(mg.value) is True
        for end, below in ((mg.final.low, False), (mg.final.high, True)):
            if end is None:
                continue
            finite += 1
            assert at(end * 0.99) is below
            assert at(end * 1.01) is (not below)
    assert finite >= 2


def test_margins_of_an_unstable_final_formation_are_not_intervals():
    # grow(4, seed=6): no gain works at step 1, so the final formation is unstable for
    # every gain of any single edge (det G < 0 for the whole formation as well).
    f = _known(4, 6)
    p = f.sketch()
    assert np.linalg.det(_gram(f, p)) < 0
    res = synthesize(f, p, merge_order(f))
    assert not res.final.stable
    for mg in res.margins:
        # reported as the degenerate interval (value, value): contains nothing
        assert not mg.final.contains(mg.value)


def test_at_step_of_a_step_without_stabilizing_gain():
    f = _known(4, 6)
    res = synthesize(f, f.sketch(), merge_order(f))
    assert res.steps[1].stabilizing_intervals == ()  # step 1: no gain works (see above)
    # the final formation is then unstable: no margins are claimed, and it is said why
    assert res.final is not None and not res.final.stable
    assert res.margins == ()
    assert any(x.rule == "gains-no-margins" for x in res.findings)
    msgs = [x.message for x in res.findings if x.rule == "gains-critical-later"]
    assert not any("range (0, inf)" in m for m in msgs)


def test_no_critical_later_claims_for_an_unstable_final_formation():
    f = _known(4, 6)
    res = synthesize(f, f.sketch(), merge_order(f))
    assert not res.final.stable
    msgs = [x.message for x in res.findings if x.rule == "gains-critical-later"]
    assert not any("keeps it stable" in m for m in msgs)
