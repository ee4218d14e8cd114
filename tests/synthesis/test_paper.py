"""Tests of hetform.synthesis.paper: the paper's Lemma 4 on a step's blocks, and its slips.

Lemma 4's blocks are recomputed by hand, its windows checked for soundness with
``hetform.dynamics.stability``; the paper's slips (docs/theory.md) are checked numerically.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.synthesis.helpers import (
    HI,
    I2,
    K2_PAPER,
    K7_PAPER,
    LO,
    _coleader_case,
    _gains_at,
    _hand_jacobian,
    _leader_case,
    _near,
    _run,
    _step_systems,
    _verdict,
)


def test_six_agents_gains_below_the_papers_bounds_work(six):
    # Independent: stability of the step's sub-formation with the step's two gains
    # set well below the paper's bounds (others as printed).
    f, p, res = six
    steps = list(_step_systems(f, p, res))
    stp, sub, q, eidx = steps[1]
    for k in (0.5 * K2_PAPER, 0.1, 1e-3):
        assert _verdict(sub, q, _gains_at(stp, eidx, res, k)) is True
    stp, sub, q, eidx = steps[4]  # the whole formation
    for k in (3.0, 1.0, 0.1, 0.01):
        assert k < K7_PAPER
        assert _verdict(sub, q, _gains_at(stp, eidx, res, k)) is True


def test_six_agents_lemma4_at_the_leader_step(six):
    # Lemma 4 in hetform's coordinates (docs/theory.md), recomputed here: anchor a = R3
    # (tail of the incoming edge), x = (p_i - p_a) for the old agents i != a, y = p_v - p_a,
    # v = R4.  The leader R3 has no old out-edge, so C (y-row, x-columns) and D are
    # proportional to k while A does not depend on k:
    #   cond(k) = 2 lmin(A + A^T) > |B + C^T|^2 lmax(D_s^-1) = k |B1 + C1^T|^2 / lmin(D1_s)
    # holds exactly for k < kbar = 2 lmin(A + A^T) lmin(D1_s) / |B1 + C1^T|^2.
    f, p, res = six
    placed = [0, 1, 2, 3]
    a, v = 2, 3
    old = [i for i in placed if i not in (a, v)]
    base = {f.edge_key(e): e.gain for e in f.edges}

    def blocks(k):
        es = [
            (
                e.tail,
                e.head,
                e.kind,
                k if f.edge_key(e) in ("R3->R4", "R4->R2") else base[f.edge_key(e)],
            )
            for e in f.edges
            if e.tail in placed and e.head in placed
        ]
        J = _hand_jacobian(p[:4], es)
        order = old + [v]
        rows = np.vstack([J[2 * i : 2 * i + 2] - J[2 * a : 2 * a + 2] for i in order])
        cols = [c for i in order for c in (2 * i, 2 * i + 1)]
        M = rows[:, cols]
        nx = 2 * len(old)
        return -M[:nx, :nx], M[:nx, nx:], M[nx:, :nx], -M[nx:, nx:]

    A0, B1, C1, D1 = blocks(1.0)
    A2, B2, C2, D2 = blocks(2.0)
    np.testing.assert_allclose(A2, A0, atol=1e-12)
    np.testing.assert_allclose(B2, 2 * B1, atol=1e-12)
    np.testing.assert_allclose(C2, 2 * C1, atol=1e-12)
    np.testing.assert_allclose(D2, 2 * D1, atol=1e-12)
    lam_s = float(np.linalg.eigvalsh(A0 + A0.T).min())
    d1 = float(np.linalg.eigvalsh(0.5 * (D1 + D1.T)).min())
    assert lam_s > 0 and d1 > 0
    kbar = 2 * lam_s * d1 / np.linalg.norm(B1 + C1.T, 2) ** 2
    paper = res.steps[2].paper
    assert paper.applicable and paper.anchor == "R3"
    (iv,) = paper.intervals
    assert iv.low is None and iv.high == pytest.approx(kbar, rel=1e-8)
    # Lemma 4 is sound: where it certifies, the step is stable (it is for every k here)
    stp, sub, q, eidx = list(_step_systems(f, p, res))[2]
    for k in (0.5 * kbar, 0.9 * kbar):
        assert _verdict(sub, q, _gains_at(stp, eidx, res, k)) is True
        A, B, C, D = blocks(k)
        N = np.block([[A + A.T, -(B + C.T)], [-(B + C.T).T, D + D.T]])
        assert np.linalg.eigvalsh(N).min() > 0  # V = |x|^2 + |y|^2 decreases


def _lemma4_blocks(f, p, new_edges, a, v, k, prior):
    """[[-A, B], [C, -D]] of xi = (x, y), x = (p_i - p_a)_{i old, i != a}, y = p_v - p_a,
    from the hand Jacobian; ``new_edges`` (edge indices) get gain k, others ``prior``."""
    es = [
        (e.tail, e.head, e.kind, k if i in new_edges else prior[i]) for i, e in enumerate(f.edges)
    ]
    J = _hand_jacobian(p, es)
    old = [i for i in range(f.n) if i not in (a, v)]
    order = old + [v]
    rows = np.vstack([J[2 * i : 2 * i + 2] - J[2 * a : 2 * a + 2] for i in order])
    cols = [c for i in order for c in (2 * i, 2 * i + 1)]
    M = rows[:, cols]
    nx = 2 * len(old)
    return -M[:nx, :nx], M[:nx, nx:], M[nx:, :nx], -M[nx:, nx:]


def _lemma4_holds(A, B, C, D):
    lam = float(np.linalg.eigvalsh(A + A.T).min())
    d = float(np.linalg.eigvalsh(0.5 * (D + D.T)).min())
    if lam <= 0 or d <= 0:
        return False
    return 2 * lam > np.linalg.norm(B + C.T, 2) ** 2 / d


@pytest.mark.parametrize("case", ["coleader", "leader"])
def test_lemma4_windows_are_bounded_and_sound(case):
    # In these coordinates A does not depend on k, B and D are proportional to k and
    # C = C0 + k C1 with C0 = -(the anchor's old row): so |B + C^T|^2 lmax(D_s^-1) grows
    # like k as k -> inf, and like |C0|^2 / k as k -> 0 when the anchor has an old
    # out-edge (co-leader).  Lemma 4 certifies a window bounded above (leader: (0, kbar))
    # or bounded on both sides (co-leader), never "every large enough k" (Props. 1-2).
    # Where it certifies, the step is indeed stable (dynamics.stability).
    grid = np.geomspace(1e-4, 1e4, 33)
    certified_somewhere = 0
    for s in range(40):
        if case == "coleader":
            f = _coleader_case(s)
            prior = [1.0] * 4
            new, v = [2, 3], 2
            a = f.edges[2].tail
        else:
            f = _leader_case(s)
            prior = [1.0] * 6
            new, v, a = [4, 5], 3, 2
        p = f.sketch()
        A1, B1, C1, D1 = _lemma4_blocks(f, p, new, a, v, 1.0, prior)
        A2, B2, C2, D2 = _lemma4_blocks(f, p, new, a, v, 2.0, prior)
        A0, B0, C0, D0 = _lemma4_blocks(f, p, new, a, v, 0.0, prior)
        np.testing.assert_allclose(A2, A1, atol=1e-12)
        np.testing.assert_allclose(B2, 2 * B1, atol=1e-12)
        np.testing.assert_allclose(D2, 2 * D1, atol=1e-12)
        np.testing.assert_allclose(C2 - C1, C1 - C0, atol=1e-12)
        assert (np.abs(C0).max() > 1e-9) == (case == "coleader")
        holds = [_lemma4_holds(*_lemma4_blocks(f, p, new, a, v, k, prior)) for k in grid]
        assert not holds[-1]  # large k: never
        if case == "coleader":
            assert not holds[0]  # small k: never either
        if any(holds):
            certified_somewhere += 1
        for k, h in zip(grid, holds, strict=True):
            if h:
                gains = [k if i in new else prior[i] for i in range(f.m)]
                assert _verdict(f, p, gains) is True
        # hetform's own evaluation never certifies a gain this one does not (it can miss
        # a narrow window: test_lemma4_narrow_window_is_found)
        paper = _run(f).steps[-1].paper
        for k, h in zip(grid, holds, strict=True):
            if LO < k < HI and not _near(k, paper.intervals, rtol=0.05):
                if any(iv.contains(k) for iv in paper.intervals):
                    assert h, (s, k)
        if paper.intervals:
            assert paper.intervals[-1].high is not None
            if case == "coleader":
                assert paper.intervals[0].low is not None
    assert certified_somewhere >= 10


def test_lemma4_narrow_window_is_found():
    f = _coleader_case(26)
    p = f.sketch()
    a = f.edges[2].tail
    # by hand (this file's blocks): the condition holds at k = 1.78 (rhs 3.69 < lhs 4)
    assert _lemma4_holds(*_lemma4_blocks(f, p, [2, 3], a, 2, 1.78, [1.0] * 4))
    assert not _lemma4_holds(*_lemma4_blocks(f, p, [2, 3], a, 2, 1.26, [1.0] * 4))
    assert not _lemma4_holds(*_lemma4_blocks(f, p, [2, 3], a, 2, 2.0, [1.0] * 4))
    paper = _run(f).steps[1].paper
    assert any(iv.contains(1.78) for iv in paper.intervals)


def _v(a):
    return np.array([math.cos(a), math.sin(a)])


def _vbar(a):
    return np.array([math.sin(a), -math.cos(a)])


def test_lemma2_inverse_needs_the_weights():
    ai, aj, ki, kj = 0.3, 1.4, 2.0, 5.0
    s2 = math.sin(ai - aj) ** 2
    D = ki * np.outer(_v(ai), _v(ai)) + kj * np.outer(_v(aj), _v(aj))
    # adj(D) = tr(D) I - D = k_i vbar_i vbar_i^T + k_j vbar_j vbar_j^T, det D = k_i k_j sin^2
    correct = (ki * np.outer(_vbar(ai), _vbar(ai)) + kj * np.outer(_vbar(aj), _vbar(aj))) / (
        ki * kj * s2
    )
    np.testing.assert_allclose(D @ correct, I2, atol=1e-12)
    printed = (np.outer(_vbar(ai), _vbar(ai)) + np.outer(_vbar(ai), _vbar(aj))) / (ki * kj * s2)
    typo_fixed = (np.outer(_vbar(ai), _vbar(ai)) + np.outer(_vbar(aj), _vbar(aj))) / (ki * kj * s2)
    assert np.abs(D @ printed - I2).max() > 0.1
    assert np.abs(D @ typo_fixed - I2).max() > 0.1
    # equal gains k: lmax(D^-1) = (1 + |cos|) / (k sin^2), i.e. ~ 1/k (the paper: 1/k^2)
    for k in (0.5, 3.0):
        Dk = k * (np.outer(_v(ai), _v(ai)) + np.outer(_v(aj), _v(aj)))
        lm = float(np.linalg.eigvalsh(np.linalg.inv(Dk)).max())
        assert lm == pytest.approx((1 + abs(math.cos(ai - aj))) / (k * s2), rel=1e-12)
        assert lm != pytest.approx((1 + abs(math.cos(ai - aj))) / (k * k * s2), rel=1e-3)


def test_lemma3_signed_weights_and_spectral_norm():
    rng = np.random.default_rng(0)
    for _ in range(50):
        al = rng.uniform(0, 2 * math.pi, size=3)
        k = rng.normal(size=3) * 3  # signed weights
        S = sum(k[i] * np.outer(_v(al[i]), _v(al[i])) for i in range(3))
        # det(sum k_i v_i v_i^T) = sum_{i<j} k_i k_j sin^2(a_i - a_j) (Cauchy-Binet):
        # Lemma 3's eigenvalue formula holds for signed weights too
        det = sum(
            k[i] * k[j] * math.sin(al[i] - al[j]) ** 2 for i in range(3) for j in range(i + 1, 3)
        )
        tr = k.sum()
        lam = tr / 2 + math.sqrt(max(tr * tr / 4 - det, 0.0))
        assert lam == pytest.approx(float(np.linalg.eigvalsh(S).max()), rel=1e-9, abs=1e-9)
    # ... but lmax is not the spectral norm Lemma 4 needs: Prop. 1's B + C with
    # k_l != k_{l+1} (trace k_{l+1} - k_l - k_1 > 0 makes the paper's formula, which is
    # lmax(-(B + C)), smaller than |B + C|_2)
    a1, al_, al1 = 0.2, 1.1, 2.5
    k1, kl, kl1 = 1.0, 1.0, 6.0
    BC = (
        -kl * np.outer(_v(al_), _v(al_))
        + kl1 * np.outer(_v(al1), _v(al1))
        - k1 * np.outer(_v(a1), _v(a1))
    )
    c = (k1 + kl - kl1) / 2
    paper = c + math.sqrt(
        c * c
        + kl * kl1 * math.sin(al_ - al1) ** 2
        + k1 * kl1 * math.sin(a1 - al1) ** 2
        - k1 * kl * math.sin(a1 - al_) ** 2
    )
    assert paper == pytest.approx(float(np.linalg.eigvalsh(-BC).max()), rel=1e-12)
    assert paper < 0.9 * np.linalg.norm(BC, 2)
    # with k_l = k_{l+1} the trace of -(B + C) is k_1 > 0 and the two coincide
    BC = BC + (kl1 - kl) * (-np.outer(_v(al1), _v(al1)))
    assert float(np.linalg.eigvalsh(-BC).max()) == pytest.approx(np.linalg.norm(BC, 2))


def test_f_limit_is_abs_sin():
    # f(mu) = mu/2 + sqrt(mu^2/4 + mu (s2^2 - s3^2) + s1^2): f(0) = |sin theta_1|
    t1, t2, t3 = 0.4, 1.3, 2.2

    def fmu(mu):
        return mu / 2 + math.sqrt(
            mu * mu / 4 + mu * (math.sin(t2) ** 2 - math.sin(t3) ** 2) + math.sin(t1) ** 2
        )

    assert fmu(1e-12) == pytest.approx(abs(math.sin(t1)), rel=1e-9)
    assert fmu(1e-12) != pytest.approx(math.sin(t1) ** 2, rel=1e-2)
