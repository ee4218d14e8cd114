"""Tests of hetform.dynamics.certificates: Lyapunov and eigenvector certificates.

Every certificate is re-checked here with plain numpy/scipy; the Lyapunov solve on a
given (quasi-triangular) Schur form against the solver and an independent solve.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from hetform.dynamics import (
    check_certificate,
    eigenvector_certificate,
    lyapunov_certificate,
    reduced_matrix,
    stability,
)
from tests.dynamics.helpers import CLASSES, _quasi_triangular, random_rigid


def test_scipy_lyapunov_convention():
    # solve_continuous_lyapunov(a, q) solves a X + X a^H = q.  For A^T P + P A = -I we
    # must pass a = A^T.  On a non-normal A the two choices differ, so this can fail.
    A = np.array([[-1.0, 10.0], [0.0, -2.0]])
    X = scipy.linalg.solve_continuous_lyapunov(A.T, -np.eye(2))
    np.testing.assert_allclose(A.T @ X + X @ A, -np.eye(2), atol=1e-12)
    wrong = scipy.linalg.solve_continuous_lyapunov(A, -np.eye(2))
    assert np.abs(A.T @ wrong + wrong @ A + np.eye(2)).max() > 1.0
    cert = lyapunov_certificate(A)
    np.testing.assert_allclose(A.T @ cert.P + cert.P @ A, -np.eye(2), atol=1e-12)


@pytest.mark.parametrize("cls", CLASSES)
def test_certificates_recheck_with_numpy(cls):
    rng = np.random.default_rng(51)
    for _ in range(8):
        f = random_rigid(rng, int(rng.integers(2, 10)), cls)
        s = stability(f, f.sketch())
        assert s.certified
        A = reduced_matrix(f, f.sketch(), None).A
        P = s.certificate.P
        assert np.array_equal(P, P.T)
        assert np.linalg.eigvalsh(P).min() > 0
        L = A.T @ P + P @ A
        assert np.linalg.eigvalsh(0.5 * (L + L.T)).max() < 0
        np.testing.assert_allclose(L, -np.eye(A.shape[0]), atol=1e-8 * np.abs(P).max())
        assert s.certificate.min_eig_P == pytest.approx(np.linalg.eigvalsh(P).min())
        # margin is a valid (conservative) rate: never above the true rate
        assert 0 < s.certificate.margin <= s.rate * (1 + 1e-9)


def test_normal_matrix_margin_is_exact():
    A = np.diag([-1.0, -4.0])
    cert = lyapunov_certificate(A)
    assert cert.valid and cert.margin == pytest.approx(1.0)


def test_unstable_matrix_is_not_certified():
    A = np.array([[0.5, 1.0], [0.0, -1.0]])
    cert = lyapunov_certificate(A)
    assert not cert.valid
    assert any(
        "not positive definite" in r or "not negative definite" in r for r in cert.check.reasons
    )
    assert np.isnan(cert.margin)


def test_singular_matrix_is_not_certified():
    cert = lyapunov_certificate(np.diag([0.0, -1.0]))
    assert not cert.valid and cert.check.reasons


def test_check_certificate_rejects_bad_matrices():
    A = np.array([[-1.0, 5.0], [0.0, -2.0]])
    good = lyapunov_certificate(A).P
    assert check_certificate(A, good).ok
    assert check_certificate(A, good, Q=np.eye(2)).ok
    r = check_certificate(A, np.eye(2))  # PD but A^T + A is indefinite
    assert not r.ok and "not negative definite" in r.reasons[0]
    r = check_certificate(A, -good)
    assert not r.ok and any("Cholesky" in x for x in r.reasons)
    skew = good + np.array([[0.0, 1.0], [-1.0, 0.0]])
    r = check_certificate(A, skew)
    assert not r.ok and any("not symmetric" in x for x in r.reasons)
    r = check_certificate(A, 2.0 * good, Q=np.eye(2))  # valid Lyapunov matrix, wrong equation
    assert not r.ok and any("residual" in x for x in r.reasons)
    # Cholesky alone would accept this; the relative test rejects a numerically singular P
    r = check_certificate(np.diag([-1.0, -1.0]), np.diag([1.0, 1e-14]))
    assert not r.ok and r.cholesky_ok and "safely positive definite" in r.reasons[0]
    r = check_certificate(A, np.full((2, 2), np.nan))
    assert not r.ok and "non-finite" in r.reasons[0]


def test_shifted_certificate_proves_decay_rate():
    A = np.array([[-1.0, 5.0], [0.0, -2.0]])
    c = lyapunov_certificate(A, shift=0.9)
    assert c.valid and c.margin >= 0.9
    L = A.T @ c.P + c.P @ A
    assert np.linalg.eigvalsh(L + 2 * 0.9 * c.P).max() < 0
    assert not lyapunov_certificate(A, shift=1.1).valid  # beyond the true rate 1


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
