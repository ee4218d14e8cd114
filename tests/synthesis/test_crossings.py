"""Tests of hetform.synthesis.crossings: a stabilizing set from one pencil decomposition.

Synthetic pencils with known stabilizing sets (hidden by a random similarity), random
pencils against the dense level set, and the Schur path's re-checks.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import hetform.synthesis as syn
from tests.synthesis.helpers import HI, LO, _two_schur_pencils
from tests.synthesis.pencils import hidden_pencil as _hidden


def _fast(A0, A1, k_ref, r=0.0, lo=LO, hi=HI):
    pe = syn.pencil.ModalPencil.make(A0, A1, k_ref)
    assert pe is not None
    return syn.crossings.crossing_level_set(pe, -math.inf, r, lo, hi)


def _assert_intervals(got, want, rtol=1e-7):
    assert got is not None and len(got) == len(want), (got, want)
    for g, (a, b) in zip(got, want, strict=True):
        for x, y in ((g.low, a), (g.high, b)):
            assert (x is None) == (y is None), (got, want)
            if x is not None:
                assert x == pytest.approx(y, rel=rtol)


def test_real_crossing_rank1():
    # B(k) = diag(1 - k, -1): stable iff k > 1 (a real eigenvalue crosses 0 at k = 1)
    A0, A1 = _hidden(np.diag([1.0, -1.0]), np.diag([-1.0, 0.0]))
    for k_ref in (0.3, 4.0):
        _assert_intervals(_fast(A0, A1, k_ref), [(1.0, None)])


def test_complex_pair_and_real_crossing():
    # companion [[0, 1], [-(5 - k), -(k - 1)]]: stable iff 1 < k < 5; at k = 1 a pair
    # crosses at +-2i, at k = 5 a real eigenvalue crosses at 0 (Routh-Hurwitz)
    B0 = np.array([[0.0, 1.0], [-5.0, 1.0]])
    B1 = np.array([[0.0, 0.0], [1.0, -1.0]])
    A0, A1 = _hidden(B0, B1, seed=1)
    for k_ref in (0.1, 2.0, 30.0):
        _assert_intervals(_fast(A0, A1, k_ref), [(1.0, 5.0)])


def test_rank2_two_intervals():
    # diag(1 - k, k - 2): stable iff 1 < k < 2; for Re s < -r the ends move to 1 + r and
    # 2 - r (r = 0.2: 1.2 and 1.8; r = 0.5: both 1.5, an empty set)
    B0 = np.diag([1.0, -2.0])
    B1 = np.diag([-1.0, 1.0])
    A0, A1 = _hidden(B0, B1, seed=2)
    _assert_intervals(_fast(A0, A1, 1.4), [(1.0, 2.0)])
    assert _fast(A0, A1, 1.4, r=0.5) == ()
    _assert_intervals(_fast(A0, A1, 1.4, r=0.2), [(1.2, 1.8)])


def test_unstable_constant_part_gives_nothing():
    A0, A1 = _hidden(np.diag([1.0, -1.0]), np.diag([-1.0, 0.0]))
    pe = syn.pencil.ModalPencil.make(A0, A1, 2.0)
    assert syn.crossings.crossing_level_set(pe, 0.1, 0.0, LO, HI) == ()


@pytest.mark.parametrize("seed", range(6))
def test_random_pencils_match_dense_level_set(seed):
    # random stable A0 with a rank-2 A1: the dense level set (grid + Brent on the
    # spectral abscissa from eigvals) is the independent answer
    rng = np.random.default_rng(seed)
    n = 60
    A0 = rng.normal(size=(n, n)) / math.sqrt(n) - 1.2 * np.eye(n)
    A1 = np.outer(rng.normal(size=n), rng.normal(size=n)) + np.outer(
        rng.normal(size=n), rng.normal(size=n)
    )
    A1 /= np.abs(A1).max()
    pe = syn.pencil.ModalPencil.make(A0, A1, 1.0)
    assert pe is not None
    got = syn.crossings.crossing_level_set(pe, -math.inf, 0.0, LO, HI)

    def both(k):  # (classifying margin with the stability tolerance, exact abscissa)
        A = A0 + k * A1
        a = float(np.max(np.linalg.eigvals(A).real))
        return a + syn.spectra.stability_margin(A), a

    want = syn.level_set(syn.Criterion(both, has_exact=True), LO, HI, grid=401)
    assert got is not None
    assert len(got) == len(want), (got, want)
    for g, w in zip(got, want, strict=True):
        for x, y in ((g.low, w.low), (g.high, w.high)):
            assert (x is None) == (y is None)
            if x is not None:
                assert x == pytest.approx(y, rel=1e-6)


def test_schur_recheck_skips_only_segments_sampled_by_an_earlier_call(monkeypatch):
    # the range itself, then the test below it (as _stable_below does): the second call
    # evaluates eigenvalues only on the parts of its range outside the first one, and gives
    # the answer a fresh pencil (nothing sampled yet) gives
    A0, A1, pe, fresh = _two_schur_pencils()
    main = syn.crossings.crossing_level_set(pe, -1.0, 0.0, 0.5, 100.0)  # crossings at 1 and 5
    assert main is not None and len(main) == 1
    assert main[0].low == pytest.approx(1.0, rel=1e-9) and main[0].high == pytest.approx(
        5.0, rel=1e-9
    )
    seen: list[float] = []
    orig = syn.pencil.Pencil.alphas

    def spy(self, ks):  # every new eigenvalue problem goes through alphas
        seen.extend(sorted({k for k in ks if k not in self._alphas}))
        return orig(self, ks)

    monkeypatch.setattr(syn.pencil.Pencil, "alphas", spy)
    below = syn.crossings.crossing_level_set(pe, -1.0, 0.0, 0.5e-3, 4.0)
    # segments of the second range: (5e-4, 1), sampled on (0.5, 1) before: its new part
    # holds the new range end 5e-4, its sample; (1, 4) inside the first range: nothing
    assert seen == [0.5e-3]
    seen.clear()
    again = syn.crossings.crossing_level_set(fresh, -1.0, 0.0, 0.5e-3, 4.0)
    # a fresh pencil samples both ends, one in each segment
    assert sorted(seen) == pytest.approx([0.5e-3, 4.0], rel=1e-12)
    assert below == again
    assert below[0].low == pytest.approx(1.0, rel=1e-9) and below[0].high is None
    seen.clear()
    assert syn.crossings.crossing_level_set(pe, -1.0, 0.0, 0.5e-3, 4.0) == below and seen == []
    assert syn.crossings.uncovered(1.0, 10.0, [(2.0, 3.0), (0.5, 1.5), (9.0, 20.0)]) == [
        (1.5, 2.0),
        (3.0, 9.0),
    ]


@pytest.mark.parametrize("missed", [1.0, 5.0])
def test_schur_recheck_catches_a_crossing_the_sweep_missed(monkeypatch, missed):
    # crossings at 1 and 5 (stable between them, k_r = 2 inside): with either one taken out
    # of the sweep the counts carried from k_r go wrong beyond it, the range end on that
    # side disagrees with its dense eigenvalues, and the fast path gives way (None); the
    # first range also samples its middle segment (1, 5), which holds neither end
    A0, A1, pe, fresh = _two_schur_pencils()
    seen: list[float] = []
    orig = syn.pencil.Pencil.alphas

    def spy(self, ks):
        seen.extend(sorted({k for k in ks if k not in self._alphas}))
        return orig(self, ks)

    monkeypatch.setattr(syn.pencil.Pencil, "alphas", spy)
    assert syn.crossings.crossing_level_set(fresh, -1.0, 0.0, 0.5, 100.0) is not None
    assert sorted(seen) == pytest.approx([0.5, math.sqrt(5.0), 100.0], rel=1e-9)
    pe.crossings(0.0, 1e-9, 1e9)
    pe._sweeps[0.0] = [(k, w) for k, w in pe._sweeps[0.0] if abs(k - missed) > 1e-6]
    assert len(pe._sweeps[0.0]) == 1
    assert syn.crossings.crossing_level_set(pe, -1.0, 0.0, 0.5, 100.0) is None
