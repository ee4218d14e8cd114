"""k* = 0 decided: the small-gain expansion of ``A0 + k A1`` (hetform.synthesis.small_gain).

Hand-derived pencils with closed-form eigenvalues, the basis independence of the expansion,
its predicted branches against ``eigvals`` on random pencils, and the merge steps it decides:
the paper's six-agent example (every step k* = 0, with its reason) and grown formations whose
small gains are unstable, or stable with an unstable window below the range — each re-checked
with :func:`hetform.dynamics.stability` on the merged formation, not with the synthesis code.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from hetform.analyses.check import check_formation
from hetform.analyses.generate import grow
from hetform.geometry.structure import merge_order
from hetform.io.spec import load_spec
from hetform.synthesis import GainsOptions, synthesize
from hetform.synthesis.small_gain import combine, small_gain
from tests.synthesis.helpers import merged_rate

SIX = Path(__file__).resolve().parents[2] / "specs" / "six-agents-no-gains.yaml"


# --- hand-derived pencils -------------------------------------------------------------


def test_second_order_unstable_pair_closed_form():
    # A(k) = [[0, k], [k, -1]]: lambda^2 + lambda - k^2 = 0, lambda_+ = (-1 + sqrt(1 + 4k^2))/2
    # = k^2 - k^4 + ...: first order gives 0 (A1's (0, 0) entry), second order +1 k^2
    A0, A1 = np.diag([0.0, -1.0]), np.array([[0.0, 1.0], [1.0, 0.0]])
    sg = small_gain(A0, A1)
    assert (sg.verdict, sg.order) == (False, 2)
    assert sg.leading == pytest.approx([1.0])
    k = 1e-3
    assert (-1 + math.sqrt(1 + 4 * k * k)) / 2 == pytest.approx(sg.predicted(k)[0].real, rel=1e-5)


def test_second_order_stable_pair_closed_form():
    # A(k) = [[0, k], [-k, -1]]: lambda^2 + lambda + k^2 = 0, lambda = (-1 + sqrt(1 - 4k^2))/2
    # = -k^2 - k^4 + ...: stable for small k, at second order
    A0, A1 = np.diag([0.0, -1.0]), np.array([[0.0, 1.0], [-1.0, 0.0]])
    sg = small_gain(A0, A1)
    assert (sg.verdict, sg.order) == (True, 2)
    assert sg.leading == pytest.approx([-1.0])
    k = 1e-3
    assert (-1 + math.sqrt(1 - 4 * k * k)) / 2 == pytest.approx(sg.predicted(k)[0].real, rel=1e-5)


def test_imaginary_first_order_pair_moves_right_at_second_order():
    # A0 = diag(0, 0, -1), A1 = [[0, 1, 0], [-1, 0, 1], [0, 1, 0]].  First order: the 2x2
    # block [[0, 1], [-1, 0]], mu = +-i (on the axis).  Second order: C1 = -a12 B^-1 a21 with
    # a12 = (0, 1)^T, a21 = (0, 1), B = -1: C1 = [[0, 0], [0, 1]]; x = y = (1, i) for mu = i,
    # d = y^H C1 x / y^H x = (-i * i) / 2 = 1/2 > 0: unstable, Re lambda = k^2 / 2 + O(k^3)
    A0 = np.diag([0.0, 0.0, -1.0])
    A1 = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    sg = small_gain(A0, A1)
    assert (sg.verdict, sg.order) == (False, 2)
    assert sorted(c.real for c in sg.leading) == pytest.approx([0.5, 0.5])
    assert sorted(c.imag for c in sg.first) == pytest.approx([-1.0, 1.0])
    k = 1e-3
    top = max(np.linalg.eigvals(A0 + k * A1).real)
    assert top == pytest.approx(0.5 * k * k, rel=1e-2)


def test_first_order_exact_branch():
    # A(k) = [[-2k, k], [0, -1]]: eigenvalues -2k and -1 exactly
    sg = small_gain(np.diag([0.0, -1.0]), np.array([[-2.0, 1.0], [0.0, 0.0]]))
    assert (sg.verdict, sg.order) == (True, 1)
    assert sg.leading == pytest.approx([-2.0])


def test_unstable_or_axis_spectrum_of_a0_and_defective_zero():
    # A(0) with an eigenvalue +0.5: unstable for every small k (order 0)
    assert small_gain(np.diag([0.0, 0.5]), -np.eye(2)).verdict is False
    # A(0) with +-i on the axis (not the zero group): not decided here
    rot = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    assert small_gain(rot, -np.eye(3)).verdict is None
    # a Jordan block at 0: Puiseux branches, said and not decided
    sg = small_gain(np.array([[0.0, 1.0], [0.0, 0.0]]), -np.eye(2))
    assert sg.verdict is None and "defective" in sg.reason
    # no zero eigenvalue: A(0) decides
    assert (small_gain(-np.eye(2), np.eye(2)).verdict, small_gain(-np.eye(2), np.eye(2)).order) == (
        True,
        0,
    )


def test_combine_takes_the_worst_block():
    good = small_gain(np.diag([0.0, -1.0]), np.array([[-2.0, 1.0], [0.0, 0.0]]))
    bad = small_gain(np.diag([0.0, -1.0]), np.array([[0.0, 1.0], [1.0, 0.0]]))
    undecided = small_gain(np.array([[0.0, 1.0], [0.0, 0.0]]), -np.eye(2))
    assert combine([good, bad, undecided]) is bad
    assert combine([good, undecided]) is undecided
    assert combine([good]).verdict is True and combine([]).verdict is True


# --- the expansion is a property of the pencil, not of its basis ------------------------


def _structured(rng, n, z, rank_deficient):
    """A pencil with a semisimple zero of multiplicity z in a random basis; with
    ``rank_deficient`` the first-order matrix has a zero eigenvalue (second order decides)."""
    # spectral radius of the random part about 0.3 sqrt(n - z) < 2: B is Hurwitz
    B = -2.0 * np.eye(n - z) + 0.3 * rng.standard_normal((n - z, n - z))
    A0 = np.zeros((n, n))
    A0[z:, z:] = B
    A1 = rng.standard_normal((n, n))
    a11 = -np.diag(rng.uniform(0.5, 2.0, z))
    if rank_deficient:
        a11[-1, -1] = 0.0
    A1[:z, :z] = a11
    V = np.eye(n) + 0.3 * rng.standard_normal((n, n))
    Vi = np.linalg.inv(V)
    return V @ A0 @ Vi, V @ A1 @ Vi, A0, A1


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("second", [False, True])
def test_expansion_is_basis_free_and_predicts_the_branches(seed, second):
    rng = np.random.default_rng(seed)
    M0, M1, A0, A1 = _structured(rng, 7, 2, second)
    a, b = small_gain(M0, M1), small_gain(A0, A1)
    assert (a.verdict, a.order) == (b.verdict, b.order) == (a.verdict, 2 if second else 1)
    assert np.sort_complex(np.array(a.leading)) == pytest.approx(
        np.sort_complex(np.array(b.leading)), rel=1e-6, abs=1e-9
    )
    # the predicted branch against the eigenvalue nearest to it, at a small gain
    k = 1e-4
    w = np.linalg.eigvals(M0 + k * M1)
    for c in a.predicted(k):
        got = w[np.argmin(np.abs(w - c))]
        assert got.real == pytest.approx(c.real, rel=0.02, abs=1e-14)


# --- merge steps -------------------------------------------------------------------------


def _six():
    f = load_spec(SIX).formation
    rep = check_formation(f, stability=False)
    target, merge = rep.shape.positions, rep.merge
    return f, target, merge, synthesize(f, target, merge, margins=False)


def test_every_step_of_the_six_agent_example_has_k_star_zero_with_its_reason():
    _, _, _, res = _six()
    assert [s.min_gain_status for s in res.steps] == ["zero"] * 5
    assert all(s.exact_min_gain == 0.0 and s.min_gain_reason for s in res.steps)
    # core and unilateral steps: scale invariance; the others: the first-order expansion
    assert [s.min_gain_order for s in res.steps] == [None, 1, 1, None, 1]


def test_six_agent_co_leader_step_branch_against_the_merged_formation():
    # step 4 (R5 joins the co-leaders): first order -0.01151 k and -2.011 k.  The merged
    # formation at small gains, analysed by dynamics.stability, decays at 0.01151 k
    f, target, merge, res = _six()
    s = res.steps[4]
    slow = max(c.real for c in s.min_gain_coefficients)
    for k in (1e-4, 1e-3):
        gains = np.array(res.gains, dtype=float)
        for e in s.free_edges:
            gains[e] = k
        rate = merged_rate(f, target, merge, 4, gains)
        assert rate == pytest.approx(-slow * k, rel=0.02)


def _grown_step(seed, index):
    f = grow(12, seed=seed, interconnection_share=0.7, certify=False, c2_second="sink")
    p = f.sketch()
    merge = merge_order(f)
    res = synthesize(f, p, merge, GainsOptions(), margins=False)
    return f, p, merge, res, res.steps[index]


def _rate_at(f, p, merge, res, s, k):
    """Decay rate of the formation merged at step ``s`` with its variable at ``k``."""
    gains = np.array(res.gains, dtype=float)
    for e, w in zip(s.free_edges, s.weights, strict=True):
        gains[e] = k * w
    return merged_rate(f, p, merge, s.index, gains)


def test_unstable_small_gains_report_the_positive_low_end():
    # a co-leader step after an unstable earlier one (certify=False): A(0) has +2.3e-5, and
    # the interval reaching the range's bottom 0.001 starts below it
    f, p, merge, res, s = _grown_step(9, 6)
    assert s.min_gain_status == "boundary" and s.min_gain_order == 0
    k = s.exact_min_gain
    assert 1e-9 < k < 1e-3
    assert _rate_at(f, p, merge, res, s, 0.99 * k) < 0 < _rate_at(f, p, merge, res, s, 1.01 * k)


def test_unstable_window_below_the_range_is_named():
    # stable for small k (first order) and at the range's bottom, but not in between: the
    # old samples at lo/10, lo/100, lo/1000 all fell outside the window
    f, p, merge, res, s = _grown_step(11, 8)
    assert s.min_gain_status == "zero" and s.min_gain_order == 1
    window = s.min_gain_reason.split("unstable on (")[1].split(")")[0]
    a, b = (float(x) for x in window.split(","))
    assert 1e-6 < a < b < 1e-3
    mid = math.sqrt(a * b)
    assert _rate_at(f, p, merge, res, s, mid) < 0
    assert _rate_at(f, p, merge, res, s, 0.9 * a) > 0 and _rate_at(f, p, merge, res, s, 1.1 * b) > 0
    assert _rate_at(f, p, merge, res, s, 1e-7) > 0  # small gains stabilize (slowly)
