"""Tests of hetform.synthesis.maximize: gains that maximize the final decay rate.

The rates are recomputed with ``hetform.dynamics.stability``, not read from synthesis.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from hetform.dynamics import stability
from tests.synthesis.helpers import HI, LO, _certified_grown, _run


@pytest.mark.parametrize("which", range(2))
def test_maximize_rate_in_a_narrow_range(which):
    f, _ = _certified_grown(5, 2)[which]
    p = f.sketch()
    rng = (0.2, 5.0)
    base = _run(f, gain_range=rng)
    best = _run(f, gain_range=rng, maximize_rate=True)
    r0 = stability(f, p, np.array(base.gains)).rate
    st = stability(f, p, np.array(best.gains))  # recomputed, not read from synthesis
    r1 = st.rate
    assert r1 >= r0 * (1 - 1e-9)
    # the reported optimum is the rate of the final formation at the returned gains
    assert best.maximize["rate"] == best.final.rate == r1
    # The search's own objective (another evaluation path) agrees to the accuracy the
    # abscissa has at an optimum: there the rightmost eigenvalues coalesce, and a p-fold
    # cluster moves by about (eps ||A||)^(1/p) ||A||^(1 - 1/p) under rounding; p counted
    # from the recomputed spectrum (eigenvalues within 1e-3 of the abscissa, relative).
    lam = np.array(st.eigenvalues)
    scale = float(np.max(np.abs(lam)))
    p_fold = int(np.sum(np.abs(lam.real - st.spectral_abscissa) <= 1e-3 * scale))
    tol = 10 * (np.finfo(float).eps * scale) ** (1 / p_fold) * scale ** (1 - 1 / p_fold)
    assert abs(best.maximize["objective"] - r1) <= tol
    assert all(rng[0] * (1 - 1e-12) <= g <= rng[1] * (1 + 1e-12) for g in best.gains)
    assert best.final.certified


def test_maximize_rate_keeps_spec_gains():
    f, _ = _certified_grown(5, 1)[0]
    f = replace(f, edges=tuple(replace(e, gain=2.0) if k < 2 else e for k, e in enumerate(f.edges)))
    base = _run(f)
    best = _run(f, maximize_rate=True)
    assert best.gains[:2] == (2.0, 2.0)
    r0 = stability(f, f.sketch(), np.array(base.gains)).rate
    r1 = stability(f, f.sketch(), np.array(best.gains)).rate
    assert r1 >= r0 * (1 - 1e-9)
    assert best.spec_rate == pytest.approx(r0, rel=1e-9)
    assert all(LO * (1 - 1e-12) <= g <= HI * (1 + 1e-12) for g in best.gains)
