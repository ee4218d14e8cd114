"""The one-eigendecomposition path of large interconnection steps, against independent answers.

Synthetic pencils with known stabilizing sets (hidden by a random similarity), the
eigenvector certificate against the Lyapunov solver, the anchor reduction against the
orthonormal one, and whole syntheses with the fast path against the dense level set.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import networkx as nx
import numpy as np
import pytest

import hetform.synthesis as syn
from hetform.analyses.generate import grow
from hetform.dynamics import check_certificate, eigenvector_certificate, lyapunov_certificate
from hetform.geometry.structure import merge_order
from tests.synthesis.pencils import hidden_pencil

LO, HI = 1e-3, 1e3
_hidden = hidden_pencil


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


# ------------------------------------------------------------ known stabilizing sets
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


def test_crossing_evidence_direction_and_residual():
    B0 = np.array([[0.0, 1.0], [-5.0, 1.0]])
    B1 = np.array([[0.0, 0.0], [1.0, -1.0]])
    A0, A1 = _hidden(B0, B1, seed=3)
    pe = syn.pencil.ModalPencil.make(A0, A1, 2.0)
    cr = sorted(pe.crossings(0.0, LO, HI))
    assert [round(k, 9) for k, _ in cr] == [1.0, 5.0]
    (k1, w1), (k5, w5) = cr
    assert w1 == pytest.approx(2.0, rel=1e-9) and w5 == 0.0
    d1, r1 = pe.crossing_evidence(k1, w1, 0.0)
    d5, r5 = pe.crossing_evidence(k5, w5, 0.0)
    # at k = 1: s = (-(k-1) +- sqrt(...)) / 2, so d Re s / dk = -1/2 (the pair enters the LHP)
    assert d1.real == pytest.approx(-0.5, rel=1e-6)
    # at k = 5: the real root s = c / b... ds/dk = 1 / (k - 1) = 1/4 (leaves the LHP)
    assert d5.real == pytest.approx(0.25, rel=1e-6)
    assert r1 < 1e-12 and r5 < 1e-12


# ------------------------------------------------------------ certificates and reductions
@pytest.mark.parametrize("seed", range(5))
def test_eigenvector_certificate_agrees_with_lyapunov(seed):
    rng = np.random.default_rng(seed)
    n = 40
    A = rng.normal(size=(n, n)) / math.sqrt(n) - (0.6 + 0.3 * seed) * np.eye(n)
    alpha = float(np.max(np.linalg.eigvals(A).real))
    e = eigenvector_certificate(A, *np.linalg.eig(A))
    lyap = lyapunov_certificate(A)
    assert e.valid == lyap.valid == (alpha < 0)
    if e.valid:
        assert check_certificate(A, e.P).ok
        assert e.margin == pytest.approx(-alpha, rel=1e-9)
        # the certified rate of the generalized eigenproblem equals -alpha for this P
        L = A.T @ e.P + e.P @ A
        import scipy.linalg

        gamma = -0.5 * float(scipy.linalg.eigh(0.5 * (L + L.T), e.P, eigvals_only=True)[-1])
        assert gamma == pytest.approx(-alpha, rel=1e-6)


def test_eigenvector_certificate_rejects_unstable_and_defective():
    A = np.diag([-1.0, 0.5])
    assert not eigenvector_certificate(A, *np.linalg.eig(A)).valid
    J = np.array([[-1.0, 1.0], [0.0, -1.0]])  # a Jordan block: V is singular
    assert not eigenvector_certificate(J, *np.linalg.eig(J)).valid


@pytest.mark.parametrize("cls", ["heterogeneous", "distance-only", "bearing-only"])
def test_householder_reduction_is_the_orthonormal_one(cls):
    # the same basis as numpy's complete QR of the trivial motions, so the same matrix
    from hetform.geometry.rigidity import trivial_basis

    rng = np.random.default_rng(5)
    p = rng.normal(size=(70, 2)) * 10
    T = trivial_basis(p, cls)
    Q = np.linalg.qr(T, mode="complete")[0][:, T.shape[1] :]
    A = rng.normal(size=(140, 140))
    np.testing.assert_allclose(syn.spectra.householder_reduce(A, T), Q.T @ A @ Q, atol=1e-12)


# ------------------------------------------------------------ whole syntheses
def assert_same_steps(steps_a, steps_b, gain_rtol=1e-9, end_rtol=1e-7):
    """Two syntheses' steps agree: statuses, certificates, gains and every interval end."""
    for a, b in zip(steps_a, steps_b, strict=True):
        assert a.min_gain_status == b.min_gain_status, a.index
        assert a.certified == b.certified, a.index
        assert a.gain == pytest.approx(b.gain, rel=gain_rtol), a.index
        assert len(a.stabilizing_intervals) == len(b.stabilizing_intervals), a.index
        for x, y in zip(a.stabilizing_intervals, b.stabilizing_intervals, strict=True):
            for u, v in ((x.low, y.low), (x.high, y.high)):
                assert (u is None) == (v is None), a.index
                if u is not None:
                    assert u == pytest.approx(v, rel=end_rtol), a.index


def _without_fast_path(monkeypatch):
    monkeypatch.setattr(syn.settings, "FAST_BLOCK", 10**9)


@pytest.mark.slow
def test_synthesis_fast_path_matches_dense(monkeypatch):
    # sinks of more than FAST_BLOCK coordinates: every step's status, minimal gain,
    # intervals and certificate as the dense level set gives them
    f = grow(150, seed=4, interconnection_share=0.6)
    p = f.sketch()
    mo = merge_order(f)
    fast = syn.synthesize(f, p, mo, margins=False)
    big = [s for s in fast.steps if s.block_size > syn.settings.FAST_BLOCK]
    assert len(big) >= 10
    assert sum(s.method == "crossings" for s in big) >= 10
    assert all(
        s.method != "crossings" for s in fast.steps if s.block_size <= syn.settings.FAST_BLOCK
    )
    _without_fast_path(monkeypatch)
    dense = syn.synthesize(f, p, mo, margins=False)
    assert all(s.method in ("level-set", "scale-invariant", "none") for s in dense.steps)
    assert_same_steps(fast.steps, dense.steps)
    for a, b in zip(fast.steps, dense.steps, strict=True):
        if a.spectral_abscissa is not None:
            assert a.spectral_abscissa == pytest.approx(b.spectral_abscissa, rel=1e-6, abs=1e-12)
    assert fast.final is not None and fast.final.certified == dense.final.certified


def _kato_fast_and_svd(monkeypatch, f, pencil_type):
    """(pencil's Kato test, SVD Kato test) on every step of ``f``'s synthesis whose pencil is a
    ``pencil_type``, the undecided fast ones left out."""
    seen = []
    orig = syn.system.StepSystem.stable_below

    def spy(sysm, lo):
        pe = sysm.pencil
        if isinstance(pe, pencil_type):
            fast = pe.first_order_at_zero()
            sysm.pencil = None
            slow = sysm.stable_as_k_to_zero()
            sysm.pencil = pe
            seen.append((fast, slow))
        return orig(sysm, lo)

    monkeypatch.setattr(syn.system.StepSystem, "stable_below", spy)
    syn.synthesize(f, f.sketch(), merge_order(f), margins=False)
    return [(a, b) for a, b in seen if a is not None]


def test_first_order_at_zero_matches_svd_path(monkeypatch):
    # the pencil's Kato test against the SVD one on every large interconnection step
    decided = _kato_fast_and_svd(
        monkeypatch, grow(120, seed=1, interconnection_share=0.8), syn.pencil.ModalPencil
    )
    assert len(decided) >= 5
    assert all(a == b for a, b in decided), decided


# ------------------------------------------------------------ the generator's sink
def _sink_and_c2(f):
    g = nx.DiGraph([(e.tail, e.head) for e in f.edges])
    sink = max(nx.strongly_connected_components(g), key=len)
    # v joined by interconnection iff an earlier agent measures it (edge a -> v, a < v)
    inter = {v for v in range(2, f.n) if any(e.head == v and e.tail < v for e in f.edges)}
    return sink, inter


@pytest.mark.parametrize("seed", range(3))
def test_generator_c2_joins_the_two_coleaders(seed):
    f = grow(80, seed=seed, interconnection_share=0.4, certify=False)
    sink, inter = _sink_and_c2(f)
    assert inter and sink == {0, 1} | inter
    # the paper's Proposition 1: a -> v -> b with a and b the two co-leaders (the agents
    # with one constraint) of the formation before v joined
    out = [0] * f.n
    out[0] = out[1] = 1
    for v in range(2, f.n):
        heads = [e.head for e in f.edges if e.tail == v and e.head < v]
        tails = [e.tail for e in f.edges if e.head == v and e.tail < v]
        coleaders = {a for a in range(v) if out[a] == 1}
        if v in inter:
            assert len(coleaders) == 2 and {tails[0], heads[0]} == coleaders
            out[tails[0]] += 1
        out[v] = len(heads)


def test_generator_second_neighbour_options():
    sizes = {}
    for mode in ("coleader", "sink", "any"):
        f = grow(80, seed=1, interconnection_share=0.4, certify=False, c2_second=mode)
        sink, inter = _sink_and_c2(f)
        sizes[mode] = len(sink)
        if mode != "any":
            assert sink == {0, 1} | inter
    assert sizes["any"] > sizes["sink"]
    with pytest.raises(ValueError, match="c2_second"):
        grow(5, c2_second="leader")


def test_gains_json_reports_block_size_and_method(tmp_path):
    # the evidence of each step says how large the analysed block was and how its
    # intervals were found
    import json

    from typer.testing import CliRunner

    from hetform.cli import app
    from hetform.io.writespec import formation_yaml

    f = grow(70, seed=2, interconnection_share=0.9, gains=1.0)
    spec = tmp_path / "g.yaml"
    spec.write_text(formation_yaml(f, comment="test"))
    r = CliRunner().invoke(app, ["gains", str(spec), "--format", "json"])
    assert r.exit_code in (0, 1), r.output
    steps = json.loads(r.stdout)["files"][0]["steps"]
    # the core step: both edges new, no gain-independent part (every gain or none)
    assert steps[0]["interval_method"] == "scale-invariant"
    sizes = [s["block_size"] for s in steps]
    assert all(isinstance(b, int) and b >= 0 for b in sizes)
    big = [s for s in steps if s["block_size"] > syn.settings.FAST_BLOCK]
    assert big and any(s["interval_method"] == "crossings" for s in big)
    assert all(
        s["interval_method"] != "crossings"
        for s in steps
        if s["block_size"] <= syn.settings.FAST_BLOCK
    )


# ------------------------------------------------ Schur form (ill-conditioned blocks)
def test_schur_pencil_transfer_function_matches_modal_and_direct_solves():
    # three evaluations of G(s) = W (s I - A(k_r))^-1 U on a well-conditioned block: the
    # Schur form's batched back substitution (many frequencies) and its single solves,
    # the modal form's sum over eigenvalues, and a dense solve of the full system
    rng = np.random.default_rng(3)
    n = 40
    A0 = rng.normal(size=(n, n)) / math.sqrt(n) - 2.0 * np.eye(n)
    A1 = np.zeros((n, n))
    A1[:2] = rng.normal(size=(2, n))
    k_r = 0.7
    modal = syn.pencil.ModalPencil.make(A0, A1, k_r)
    schur = syn.pencil.SchurPencil.make(A0, A1, k_r)
    assert modal is not None and schur is not None and schur.q == modal.q == 2
    s = -0.1 + 1j * np.geomspace(1e-3, 1e2, 50)
    gs, gm = schur.G(s), modal.G(s)
    A = A0 + k_r * A1
    direct = np.stack([schur.W @ np.linalg.solve(x * np.eye(n) - A, schur.U) for x in s])
    np.testing.assert_allclose(gs, direct, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(gm, direct, rtol=1e-8, atol=1e-11)
    np.testing.assert_allclose(schur.G(s[:3]), direct[:3], rtol=1e-9, atol=1e-12)  # single solves
    np.testing.assert_allclose(schur.dG(s[7]), modal.dG(s[7]), rtol=1e-7, atol=1e-10)
    c = np.array([1.0, -0.5j])
    x = schur.resolvent_u(s[5], c)
    np.testing.assert_allclose((s[5] * np.eye(n) - A) @ x, schur.U @ c, atol=1e-10)
    assert sorted(np.round(schur.lam, 8), key=lambda z: (z.real, z.imag)) == sorted(
        np.round(modal.lam, 8), key=lambda z: (z.real, z.imag)
    )
    # the crossings, found from either form, are the same gains
    ks = sorted(k for k, _ in schur.crossings(0.0, 1e-3, 1e3))
    km = sorted(k for k, _ in modal.crossings(0.0, 1e-3, 1e3))
    assert len(ks) == len(km)
    np.testing.assert_allclose(ks, km, rtol=1e-8)


@pytest.mark.slow
def test_synthesis_schur_path_matches_dense(monkeypatch):
    # every eigendecomposition treated as ill-conditioned (limit 1): the big sinks' steps take
    # the Schur form's crossings; every step's status, intervals, gain and certificate are
    # the dense level set's (the grid with Brent's method on the spectral abscissa)
    f = grow(80, seed=4, interconnection_share=0.6)
    p = f.sketch()
    mo = merge_order(f)
    monkeypatch.setattr(syn.settings, "FAST_COND_LIMIT", 1.0)
    monkeypatch.setattr(
        syn.settings, "FAST_BLOCK", 40
    )  # smaller sinks take the path too (faster test)
    schur = syn.synthesize(f, p, mo, margins=False)
    big = [s for s in schur.steps if s.block_size > syn.settings.FAST_BLOCK]
    assert sum(s.method == "crossings-schur" for s in big) >= 10
    assert not any(s.method == "crossings" for s in schur.steps)
    monkeypatch.setattr(syn.settings, "SCHUR_PENCIL", False)
    grid = syn.synthesize(f, p, mo, margins=False)
    assert not any(s.method.startswith("crossings") for s in grid.steps)
    assert_same_steps(schur.steps, grid.steps)
    for a, b in zip(schur.steps, grid.steps, strict=True):
        if a.spectral_abscissa is not None:
            assert a.spectral_abscissa == pytest.approx(b.spectral_abscissa, rel=1e-6, abs=1e-12)
    assert schur.final is not None and schur.final.certified == grid.final.certified


def test_shifted_back_substitution_matches_one_solve_per_shift():
    # the recursive blocked substitution against LAPACK's triangular solve, shift by shift,
    # on sizes below, at and across the leaf size (and not a power of two)
    import scipy.linalg

    rng = np.random.default_rng(11)
    s = 0.3 + 1j * np.geomspace(1e-2, 1e2, 17)
    for n in (1, 5, syn.settings.SHIFTED_SOLVE_LEAF, syn.settings.SHIFTED_SOLVE_LEAF + 1, 97, 150):
        T = np.triu(rng.normal(size=(n, n)) + 1j * rng.normal(size=(n, n))) / math.sqrt(n)
        T[np.diag_indices(n)] -= 2.0
        B = rng.normal(size=(n, 2)) + 1j * rng.normal(size=(n, 2))
        X = syn.pencil.shifted_back_substitution(T, B, s)
        assert X.shape == (n, len(s), 2)
        for f, x in enumerate(s):
            ref = scipy.linalg.solve_triangular(x * np.eye(n) - T, B)
            np.testing.assert_allclose(X[:, f, :], ref, rtol=1e-10, atol=1e-12)


def test_shifted_back_substitution_on_a_real_quasi_triangular_form():
    # a real Schur form's 2 x 2 blocks where a halving or a leaf would cut them: the same
    # solutions as a dense complex solve per shift
    rng = np.random.default_rng(14)
    s = -0.2 + 1j * np.geomspace(1e-2, 1e2, 13)
    leaf = syn.settings.SHIFTED_SOLVE_LEAF
    for n in (2, 7, leaf + 1, 150):
        pairs = sorted({p for p in (0, n // 2 - 1, leaf - 1, 3 * n // 4 - 1, n - 2) if p >= 0})
        pairs = [p for i, p in enumerate(pairs) if p + 1 < n and (i == 0 or p > pairs[i - 1] + 1)]
        T = _quasi_triangular(rng, n, pairs)
        assert np.count_nonzero(np.diag(T, -1)) == len(pairs) > 0
        B = rng.normal(size=(n, 2))
        X = syn.pencil.shifted_back_substitution(T, B, s)
        for f, x in enumerate(s):
            ref = np.linalg.solve(x * np.eye(n) - T, B)
            np.testing.assert_allclose(X[:, f, :], ref, rtol=1e-10, atol=1e-12 * np.abs(ref).max())


def test_lyapunov_on_a_given_schur_form_matches_the_solver():
    # P from dtrsyl on the caller's real Schur form = scipy's solver's P (non-normal A, with
    # and without a shift and a right-hand side); a Schur form of another matrix gives a P
    # that the independent re-check against A rejects
    import scipy.linalg

    rng = np.random.default_rng(5)
    n = 60
    A = rng.normal(size=(n, n)) / math.sqrt(n) + np.diag(rng.uniform(-4.0, -2.0, n))
    A[np.triu_indices(n, 1)] *= 3.0  # non-normal
    T, Z = scipy.linalg.schur(A)
    Q = np.diag(rng.uniform(0.5, 2.0, n))
    for kw in ({}, {"shift": 0.2}, {"Q": Q}):
        ref = lyapunov_certificate(A, **kw)
        got = lyapunov_certificate(A, schur=(T, Z), **kw)
        assert ref.valid and got.valid
        assert "dtrsyl" in got.method
        np.testing.assert_allclose(got.P, ref.P, rtol=1e-8, atol=1e-10 * np.abs(ref.P).max())
    other = A.copy()
    other[0, 0] = 5.0  # unstable
    To, Zo = scipy.linalg.schur(other)
    bad = lyapunov_certificate(A, schur=(To, Zo))
    assert not bad.valid
    mismatch = lyapunov_certificate(A, schur=(T[:5, :5], Z[:5, :5]))
    assert not mismatch.valid and any("Lyapunov solver failed" in r for r in mismatch.check.reasons)


def _quasi_triangular(rng: np.random.Generator, n: int, pairs: Sequence[int]) -> np.ndarray:
    """An upper quasi-triangular, stable ``T`` with 2 x 2 blocks (complex pairs) at rows ``pairs``."""
    T = np.triu(rng.normal(size=(n, n)) / math.sqrt(n), 1) * 3.0
    T[np.diag_indices(n)] = rng.uniform(-4.0, -0.5, n)
    for i in pairs:
        a, w = -rng.uniform(0.5, 3.0), rng.uniform(0.5, 5.0)
        T[i : i + 2, i : i + 2] = [[a, w], [-w * rng.uniform(0.3, 2.0), a]]
    return T


@pytest.mark.parametrize("leaf", [3, 64])
def test_recursive_lyapunov_solve_matches_an_independent_solve(monkeypatch, leaf):
    # T^T Y + Y T = C by the recursive Bartels-Stewart (dynamics.certificates._trlyap) = the Kronecker
    # form (I (x) T^T + T^T (x) I) vec Y = vec C solved densely (small n), and = one dtrsyl
    # call on the whole equation (n = 200); 2 x 2 blocks sit exactly where a plain halving
    # would split them, so the split must move
    import scipy.linalg

    from hetform.dynamics import certificates as dyn
    from hetform.dynamics import settings as dyn_settings

    monkeypatch.setattr(dyn_settings, "TRLYAP_LEAF", leaf)
    rng = np.random.default_rng(11)
    n = 24 if leaf == 3 else 200
    mids = {n // 2 - 1, n // 4 - 1, (n // 2 + n) // 2 - 1, 3, 8}
    T = _quasi_triangular(rng, n, sorted(mids))
    C = rng.normal(size=(n, n))
    C = C + C.T
    Y = C.copy()
    dyn._trlyap(T, Y, 0, n)
    if n <= 30:
        K = np.kron(np.eye(n), T.T) + np.kron(T.T, np.eye(n))
        ref = np.linalg.solve(K, C.reshape(-1, order="F")).reshape((n, n), order="F")
    else:
        ref, scale, info = scipy.linalg.lapack.dtrsyl(T, T, C, trana="T", tranb="N")
        assert scale == 1.0 and info == 0
    np.testing.assert_allclose(Y, ref, rtol=1e-9, atol=1e-11 * np.abs(ref).max())
    assert np.abs(T.T @ Y + Y @ T - C).max() <= 1e-11 * np.abs(C).max() * n
    # through the certificate: same P as scipy's own solver
    Z = scipy.linalg.qr(rng.normal(size=(n, n)))[0]
    A = Z @ T @ Z.T
    got = lyapunov_certificate(A, schur=(T, Z))
    own = lyapunov_certificate(A)
    assert got.valid and own.valid
    np.testing.assert_allclose(got.P, own.P, rtol=1e-8, atol=1e-10 * np.abs(own.P).max())


def test_recursive_lyapunov_falls_back_to_one_call_when_a_block_is_scaled(monkeypatch):
    # a block that needs dtrsyl's overflow scaling (simulated) sends the whole equation to one
    # dtrsyl call, which scales consistently: the same P
    import scipy.linalg

    from hetform.dynamics import certificates as dyn

    rng = np.random.default_rng(12)
    n = 150
    T = _quasi_triangular(rng, n, [10, 74, 100])
    Z = scipy.linalg.qr(rng.normal(size=(n, n)))[0]
    ref = dyn._lyapunov_on_schur((T, Z), 0.0, np.eye(n))
    calls = []

    def scaled(A, B, D):
        calls.append(A.shape)
        raise dyn._ScaledSolve

    monkeypatch.setattr(dyn, "_trsyl_block", scaled)
    got = dyn._lyapunov_on_schur((T, Z), 0.0, np.eye(n))
    assert calls  # the recursion was entered and gave way
    np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max())


def test_certificate_without_margin_keeps_the_verdict_and_the_evidence():
    rng = np.random.default_rng(13)
    n = 40
    A = rng.normal(size=(n, n)) / math.sqrt(n) - 2.0 * np.eye(n)
    full, bare = lyapunov_certificate(A), lyapunov_certificate(A, margin=False)
    assert full.valid and bare.valid and math.isfinite(full.margin) and math.isnan(bare.margin)
    assert bare.check == full.check
    unstable = A + 3.0 * np.eye(n)
    assert not lyapunov_certificate(unstable, margin=False).valid


def _two_schur_pencils():
    """Two Schur pencils (at k_r = 2) of the hidden pencil of
    :func:`test_crossing_evidence_direction_and_residual`: crossings at k = 1 (a complex
    pair enters the left half-plane) and k = 5 (a real eigenvalue leaves it)."""
    A0, A1 = _hidden(
        np.array([[0.0, 1.0], [-5.0, 1.0]]), np.array([[0.0, 0.0], [1.0, -1.0]]), seed=3
    )
    pe = syn.pencil.SchurPencil.make(A0, A1, 2.0)
    other = syn.pencil.SchurPencil.make(A0, A1, 2.0)
    assert pe is not None and other is not None
    return A0, A1, pe, other


def test_sweep_is_shared_between_ranges(monkeypatch):
    # crossings on a subrange, from the pencil's kept sweep, are those of a fresh pencil on
    # that subrange; the sweep runs once per margin
    A0, A1, pe, fresh = _two_schur_pencils()
    calls = []
    orig = syn.pencil.SchurPencil._sweep

    def spy(self, r):
        calls.append(r)
        return orig(self, r)

    monkeypatch.setattr(syn.pencil.SchurPencil, "_sweep", spy)
    full = pe.crossings(0.0, 1e-6, 1e6)
    part = pe.crossings(0.0, 2.0, 10.0)
    assert calls == [0.0]
    assert [round(k, 9) for k, _ in sorted(full)] == [1.0, 5.0]
    assert part == [c for c in full if 2.0 < c[0] < 10.0] and len(part) == 1
    assert sorted(part) == sorted(fresh.crossings(0.0, 2.0, 10.0))


def test_schur_first_order_at_zero_matches_svd_path(monkeypatch):
    # the Kato test with null spaces from the Schur form's triangular solves against the SVD one
    monkeypatch.setattr(syn.settings, "FAST_COND_LIMIT", 1.0)
    monkeypatch.setattr(syn.settings, "FAST_BLOCK", 40)
    decided = _kato_fast_and_svd(
        monkeypatch, grow(90, seed=1, interconnection_share=0.8), syn.pencil.SchurPencil
    )
    assert len(decided) >= 5
    assert all(a == b for a, b in decided), decided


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


def test_threaded_alphas_equal_serial_ones(monkeypatch):
    # the re-checks' eigenvalue problems on several threads: the same spectral abscissae as
    # one call per gain on a fresh pencil
    monkeypatch.setattr(syn.settings, "RECHECK_THREADS", 2)
    monkeypatch.setattr(syn.settings, "RECHECK_THREADS_MIN", 10)
    A0, A1, pe, serial = _two_schur_pencils()
    ks = [1e-3, 0.5, 2.0, 3.0, 7.0, 1e3]
    pe.alphas(ks + [0.5])
    assert sorted(pe._alphas) == ks
    for k in ks:
        assert pe._alphas[k] == serial.alpha(k) == syn.spectra.spectral_abscissa(A0 + k * A1)
    # crossings at 1 and 5: stable exactly between them
    assert [pe._alphas[k] < 0 for k in ks] == [False, False, True, True, False, False]


def test_generator_skips_eigenvectors_of_sinks_grown_from_a_failed_one(monkeypatch):
    # once a sink's eigenvector certificate fails, the sinks grown from it go straight to the
    # Lyapunov certificate: fewer eigendecompositions, the same formation as without the skip
    monkeypatch.setattr(syn.settings, "FAST_BLOCK", 30)
    calls = []
    orig = np.linalg.eig

    def eig(a):
        calls.append(a.shape[0])
        return orig(a)

    monkeypatch.setattr(np.linalg, "eig", eig)
    fast = grow(70, seed=2, interconnection_share=0.9)
    n_fast = len(calls)
    calls.clear()
    monkeypatch.setattr(syn.system.StepSystem, "mark_cert_ill", lambda self, key: None)
    ref = grow(70, seed=2, interconnection_share=0.9)
    assert n_fast < len(calls)
    assert [(e.tail, e.head, e.kind) for e in fast.edges] == [
        (e.tail, e.head, e.kind) for e in ref.edges
    ]
    assert [a.position for a in fast.agents] == [a.position for a in ref.agents]


def test_prefetched_eigenvalues_and_lyapunov_solve_are_the_ones_computed_later(monkeypatch):
    # the Schur path's work started ahead (stacked eigenvalues on a worker, the Lyapunov
    # solve right after the form) gives the bits that computing it when asked gives, and is
    # used: the prefetched gains are not computed again
    monkeypatch.setattr(syn.settings, "RECHECK_THREADS", 2)
    monkeypatch.setattr(syn.settings, "RECHECK_THREADS_MIN", 10)
    A0, A1, _, plain = _two_schur_pencils()
    ahead = ((1e-3, 1e3), (1e-6, math.sqrt(1e-6 * 1e-3)))
    pe = syn.pencil.SchurPencil.make(A0, A1, 2.0, ahead=ahead)
    assert pe is not None and plain.lyapunov is None and pe.lyapunov is not None
    assert sorted(pe._pending) == sorted(k for group in ahead for k in group)
    assert pe._spectrum0 is not None
    computed: list[float] = []
    orig = syn.pencil.pencil_abscissa

    def spy(A0_, A1_, k):
        computed.append(k)
        return orig(A0_, A1_, k)

    monkeypatch.setattr(syn.pencil, "pencil_abscissa", spy)
    for fu, _ in list(pe._pending.values()):
        fu.result()  # the worker has done them (a group it has not started is done here)
    ks = [1e-6, 1e-3, 0.5, 3.0, 1e3]
    pe.alphas(ks)
    assert sorted(computed) == [0.5, 3.0]  # only the gains nobody started
    assert list(pe._pending) == [math.sqrt(1e-6 * 1e-3)]  # the one not asked for yet
    for k in ks:
        assert pe._alphas[k] == syn.spectra.spectral_abscissa(A0 + k * A1)
    mid = math.sqrt(1e-6 * 1e-3)
    pe.alphas([mid])  # a prefetched gain asked for alone
    assert not pe._pending and sorted(computed) == [0.5, 3.0]
    assert pe._alphas[mid] == syn.spectra.spectral_abscissa(A0 + mid * A1)
    assert np.array_equal(pe._spectrum0[0].result()[-1], np.linalg.eigvals(A0))
    A = pe.matrix
    ahead_cert = lyapunov_certificate(A, schur=pe.real_schur, solved=pe.lyapunov)
    own = lyapunov_certificate(A, schur=plain.real_schur)
    assert np.array_equal(ahead_cert.P, own.P) and ahead_cert.valid == own.valid
    # a solution that is not one is rejected by the same re-check
    wrong = lyapunov_certificate(A, schur=pe.real_schur, solved=-pe.lyapunov)
    assert not wrong.valid


def test_prefetch_the_worker_has_not_started_is_computed_by_the_caller(monkeypatch):
    # the worker busy elsewhere: a prefetched group and A0's spectrum that it has not come to
    # are cancelled and computed on the calling thread (the same call, so the same bits)
    # instead of waited for; the worker then does nothing more for this pencil
    import threading

    monkeypatch.setattr(syn.settings, "RECHECK_THREADS", 2)
    monkeypatch.setattr(syn.settings, "RECHECK_THREADS_MIN", 10)
    syn.spectra.forget_workers()
    A0, A1, _, plain = _two_schur_pencils()
    gate = threading.Event()
    pool = syn.spectra.workers()
    assert pool is not None
    busy = pool.submit(gate.wait, 30.0)
    try:
        pe = syn.pencil.SchurPencil.make(A0, A1, 2.0, ahead=((1e-3, 1e3), (1e-6,)))
        assert pe is not None
        futures = {id(fu): fu for fu, _ in pe._pending.values()}
        assert len(futures) == 2 and isinstance(pe._spectrum0, tuple)
        pe.alphas([1e-6])  # the second group: not started, so cancelled and done here
        assert 1e-6 in pe._alphas and list(pe._pending) == [1e-3, 1e3]
        w = pe._spectrum0_value()
        assert isinstance(pe._spectrum0, np.ndarray) and pe._spectrum0_value() is w
        assert np.array_equal(w, np.linalg.eigvals(A0))
        assert (
            pe._alphas[1e-6] == plain.alpha(1e-6) == syn.spectra.spectral_abscissa(A0 + 1e-6 * A1)
        )
        pe.alphas([1e-3, 1e3])  # the first group, cancelled as well
        assert all(fu.cancelled() for fu in futures.values())
        for k in (1e-3, 1e3):
            assert pe._alphas[k] == syn.spectra.spectral_abscissa(A0 + k * A1)
    finally:
        gate.set()
        busy.result()
    assert not busy.cancelled()


def test_schur_certificate_of_a_constant_block_matches_eigenvalues_and_the_solver(monkeypatch):
    # certify_steps at the synthesized gains with the sinks' eigendecompositions skipped
    # (as for ill-conditioned ones): a constant block's abscissa from one real Schur form
    # (its diagonal) and its certificate on that form = eigenvalues and the Lyapunov
    # solver's own form, step by step; and it is the path taken
    import scipy.linalg

    f = grow(80, seed=3, interconnection_share=0.7)
    p, mo = f.sketch(), merge_order(f)
    gains = [float(g) for g in syn.synthesize(f, p, mo, margins=False).gains]
    monkeypatch.setattr(syn.settings, "FAST_BLOCK", 30)
    monkeypatch.setattr(syn.system.StepSystem, "skip_eig", lambda self, key: True)
    calls: list[int] = []
    orig = scipy.linalg.schur

    def spy(a, *args, **kw):
        calls.append(np.shape(a)[0])
        return orig(a, *args, **kw)

    monkeypatch.setattr(scipy.linalg, "schur", spy)
    new = syn.certify_steps(f, p, mo, gains)
    assert any(n > 30 for n in calls)
    monkeypatch.setattr(syn.settings, "SCHUR_CERTIFICATE", False)
    old = syn.certify_steps(f, p, mo, gains)
    assert sum(s.certified for s in new) >= 20
    for a, b in zip(new, old):
        assert a.certified == b.certified
        assert a.spectral_abscissa == pytest.approx(b.spectral_abscissa, rel=1e-8, abs=1e-12)
    # the diagonal of the standardized real Schur form: the eigenvalues' real parts
    rng = np.random.default_rng(15)
    A = rng.normal(size=(60, 60))
    T, _ = orig(A, output="real")
    assert np.count_nonzero(np.diag(T, -1)) > 5
    assert float(np.max(np.diag(T))) == pytest.approx(
        float(np.max(np.linalg.eigvals(A).real)), rel=1e-12
    )


def test_synthesis_with_workers_equals_serial_synthesis(monkeypatch):
    # the whole Schur path (every eigendecomposition treated as ill-conditioned) with a worker
    # thread and without: the same steps, bit for bit
    f = grow(70, seed=4, interconnection_share=0.6)
    p, mo = f.sketch(), merge_order(f)
    monkeypatch.setattr(syn.settings, "FAST_COND_LIMIT", 1.0)
    monkeypatch.setattr(syn.settings, "FAST_BLOCK", 40)
    monkeypatch.setattr(syn.settings, "RECHECK_THREADS_MIN", 40)
    monkeypatch.setattr(syn.settings, "RECHECK_THREADS", 2)
    used: list[bool] = []
    orig = syn.pencil.Pencil.prefetch

    def spy(self, ks, spectrum0=False):
        used.append(orig(self, ks, spectrum0))
        return used[-1]

    monkeypatch.setattr(syn.pencil.Pencil, "prefetch", spy)
    threaded = syn.synthesize(f, p, mo, margins=False)
    assert sum(used) >= 10  # the prefetch ran on most Schur steps
    monkeypatch.setattr(syn.settings, "RECHECK_THREADS", 1)
    used.clear()
    serial = syn.synthesize(f, p, mo, margins=False)
    assert not any(used)
    assert sum(s.method == "crossings-schur" for s in serial.steps) >= 5
    assert [
        (s.min_gain_status, s.gain, s.stabilizing_intervals, s.certified, s.spectral_abscissa)
        for s in threaded.steps
    ] == [
        (s.min_gain_status, s.gain, s.stabilizing_intervals, s.certified, s.spectral_abscissa)
        for s in serial.steps
    ]


def _in_forked_child(args):
    """Run in a forked process: the inherited pool is forgotten, and a prefetch there runs."""
    A0, A1 = args
    forgot = syn.spectra._POOL is None
    pe = syn.pencil.SchurPencil.make(A0, A1, 2.0, ahead=((1e-3, 1e3),))
    assert pe is not None
    pe.alphas([1e-3, 1e3, 0.5, 3.0])
    return forgot, [pe._alphas[k] for k in (1e-3, 1e3, 0.5, 3.0)]


def test_a_forked_child_does_not_queue_work_to_the_parents_threads(monkeypatch):
    # `check --jobs` forks: the parent's worker threads are not in the child, so a task
    # queued to the inherited pool would wait forever (the child makes its own pool)
    import multiprocessing

    monkeypatch.setattr(syn.settings, "RECHECK_THREADS", 2)
    monkeypatch.setattr(syn.settings, "RECHECK_THREADS_MIN", 10)
    A0, A1, pe, _ = _two_schur_pencils()
    assert syn.spectra.workers() is not None  # the parent has its pool
    with multiprocessing.get_context("fork").Pool(1) as pool:
        forgot, vals = pool.apply_async(_in_forked_child, ((A0, A1),)).get(timeout=120)
    assert forgot
    assert vals == [syn.spectra.spectral_abscissa(A0 + k * A1) for k in (1e-3, 1e3, 0.5, 3.0)]
