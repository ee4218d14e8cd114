"""Lyapunov and eigenvector certificates of stability, and their independent re-check."""

from __future__ import annotations

import warnings

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from hetform.dynamics import settings
from hetform.dynamics.results import Certificate, CertificateCheck


def stability_threshold(A: np.ndarray, tol: float = settings.STABILITY_RTOL) -> float:
    """``tol * sqrt(|A|_1 |A|_inf)``: the absolute margin a spectral abscissa must clear.

    ``sqrt(|A|_1 |A|_inf)`` bounds ``|A|_2`` from above and costs O(N^2), so
    every module (this one, :mod:`hetform.synthesis`) can apply the same test to
    every matrix it evaluates: stable iff ``spectral abscissa < -threshold``.
    """
    if A.size == 0:
        return 0.0
    a = np.abs(A)
    return float(tol * np.sqrt(a.sum(axis=0).max() * a.sum(axis=1).max()))


def norm2_bound(A: np.ndarray) -> float:
    """``|A|_2`` (an SVD) up to :data:`NORM2_EXACT_LIMIT` rows, above it the upper bound
    ``min(|A|_F, sqrt(|A|_1 |A|_inf))`` (O(k^2); it only makes the re-check stricter)."""
    if A.shape[0] <= settings.NORM2_EXACT_LIMIT:
        return float(np.linalg.norm(A, 2))
    return min(float(np.linalg.norm(A)), stability_threshold(A, 1.0))


def check_certificate(
    A: np.ndarray,
    P: np.ndarray,
    *,
    Q: np.ndarray | None = None,
    shift: float = 0.0,
    pd_rtol: float = settings.PD_RTOL,
    lyap_rtol: float = settings.LYAP_RTOL,
    residual_rtol: float = settings.RESIDUAL_RTOL,
    symmetry_rtol: float = settings.SYMMETRY_RTOL,
) -> CertificateCheck:
    """Re-check, independently of any solver, that ``V = y^T P y`` proves ``y' = A y`` stable.

    Checks: ``P`` finite and (nearly) symmetric; Cholesky of ``P_s = (P + P^T)/2``
    succeeds and ``lambda_min(P_s) > pd_rtol * lambda_max(P_s)``;
    ``lambda_max(A^T P_s + P_s A) < -lyap_rtol * 2 |A|_2 |P_s|_2`` (``|A|_2`` bounded from
    above beyond :data:`NORM2_EXACT_LIMIT` rows); and, when
    ``Q`` is given, the relative residual of ``A_s^T P_s + P_s A_s = -Q``
    (``A_s = A + shift I``) is at most ``residual_rtol``.

    Parameters
    ----------
    A : ndarray (k, k)
    P : ndarray (k, k)
    Q : ndarray (k, k), optional
        Right-hand side the certificate claims to solve.
    shift : float
        The ``alpha`` of the shifted equation (only for the residual).
    pd_rtol, lyap_rtol, residual_rtol, symmetry_rtol : float
        See the module constants of the same names.

    Returns
    -------
    CertificateCheck
        ``ok`` False with ``reasons`` when any check fails; never raises for a
        bad certificate.

    Examples
    --------
    >>> A = np.array([[-1.0, 5.0], [0.0, -2.0]])
    >>> check_certificate(A, np.eye(2)).ok   # I is not a Lyapunov matrix for this A
    False
    """
    A = np.asarray(A, dtype=float)
    P = np.asarray(P, dtype=float)
    tol = {
        "pd_rtol": float(pd_rtol),
        "lyap_rtol": float(lyap_rtol),
        "residual_rtol": float(residual_rtol),
        "symmetry_rtol": float(symmetry_rtol),
    }
    nan = float("nan")
    k = A.shape[0] if A.ndim == 2 else -1
    if A.ndim != 2 or A.shape != (k, k) or P.shape != (k, k):
        return CertificateCheck(
            False,
            (f"shape mismatch: A {A.shape}, P {P.shape}",),
            nan,
            False,
            nan,
            nan,
            nan,
            nan,
            tol,
        )
    if k == 0:
        return CertificateCheck(True, (), 0.0, True, nan, nan, nan, nan, tol)
    if not (np.isfinite(P).all() and np.isfinite(A).all()):
        return CertificateCheck(
            False, ("P or A has non-finite entries",), nan, False, nan, nan, nan, nan, tol
        )
    reasons: list[str] = []
    normP = float(np.linalg.norm(P))
    sym_err = float(np.linalg.norm(P - P.T) / normP) if normP > 0 else 0.0
    if normP == 0:
        reasons.append("P is zero")
    if sym_err > symmetry_rtol:
        reasons.append(f"P is not symmetric (relative asymmetry {sym_err:.2e} > {symmetry_rtol:g})")
    Ps = 0.5 * (P + P.T)
    try:
        np.linalg.cholesky(Ps)
        chol = True
    except np.linalg.LinAlgError:
        chol = False
        reasons.append("Cholesky factorization of P failed: P is not positive definite")
    eP = np.linalg.eigvalsh(Ps)
    min_p, max_p = float(eP[0]), float(eP[-1])
    if chol and not min_p > pd_rtol * abs(max_p):
        reasons.append(
            f"P is not safely positive definite: lambda_min = {min_p:.3e}, "
            f"lambda_max = {max_p:.3e} (need ratio > {pd_rtol:g})"
        )
    PA = Ps @ A
    L = PA + PA.T  # A^T P_s + P_s A, symmetric by construction (P_s is)
    max_l = float(np.linalg.eigvalsh(L)[-1])
    lyap_scale = 2.0 * norm2_bound(A) * float(np.abs(eP).max())
    if not max_l < -lyap_rtol * lyap_scale:
        reasons.append(
            f"A^T P + P A is not negative definite: lambda_max = {max_l:.3e} "
            f"(need < {-lyap_rtol * lyap_scale:.3e})"
        )
    residual = nan
    if Q is not None:
        Qm = np.asarray(Q, dtype=float)
        As = A + shift * np.eye(k)
        R = L + (2.0 * shift) * Ps + Qm  # A_s^T P_s + P_s A_s + Q
        denom = 2.0 * float(np.linalg.norm(As)) * float(np.linalg.norm(Ps)) + float(
            np.linalg.norm(Qm)
        )
        residual = float(np.linalg.norm(R) / denom) if denom > 0 else float(np.linalg.norm(R))
        if not residual <= residual_rtol:
            reasons.append(f"Lyapunov equation residual {residual:.2e} exceeds {residual_rtol:g}")
    return CertificateCheck(
        not reasons, tuple(reasons), sym_err, chol, min_p, max_p, max_l, residual, tol
    )


def lyapunov_certificate(
    A_reduced: np.ndarray,
    *,
    shift: float = 0.0,
    Q: np.ndarray | None = None,
    pd_rtol: float = settings.PD_RTOL,
    lyap_rtol: float = settings.LYAP_RTOL,
    residual_rtol: float = settings.RESIDUAL_RTOL,
    symmetry_rtol: float = settings.SYMMETRY_RTOL,
    schur: tuple[np.ndarray, np.ndarray] | None = None,
    solved: np.ndarray | None = None,
    margin: bool = True,
) -> Certificate:
    """Solve ``A_s^T P + P A_s = -Q`` (``A_s = A + shift I``, ``Q = I`` by default) and re-check it.

    Parameters
    ----------
    A_reduced : ndarray (k, k)
        The reduced matrix (:attr:`ReducedSystem.A`).
    shift : float
        Decay rate ``alpha >= 0`` to certify: the solution then satisfies
        ``A^T P + P A = -Q - 2 alpha P``, i.e. ``V' <= -2 alpha V``.  It
        exists iff ``alpha`` is below the rate (``-spectral abscissa``).
    Q : ndarray, optional
        Symmetric positive definite right-hand side (default identity).
    pd_rtol, lyap_rtol, residual_rtol, symmetry_rtol : float
        Re-check tolerances (:func:`check_certificate`).
    schur : (T, Z), optional
        A real Schur form ``A = Z T Z^T`` that the caller already has (``Z``
        orthogonal, ``T`` quasi-triangular; of ``A`` to within rounding): the
        equation is then solved on it, ``T_s^T Y + Y T_s = -Z^T Q Z`` by a recursive
        Bartels-Stewart substitution (:func:`_trlyap`: matrix products, with LAPACK
        ``dtrsyl`` on blocks of at most :data:`TRLYAP_LEAF` rows) and ``P = Z Y Z^T``,
        without the solver's own Schur decomposition (the dominant O(k^3) cost).  The
        re-check is the same, against ``A`` itself.
    solved : ndarray, optional
        :func:`lyapunov_on_schur` of ``schur``, already computed by the caller (for
        ``shift = 0`` and ``Q = I``; ignored otherwise): used instead of solving
        again.  The re-check is the same, against ``A``.
    margin : bool
        Compute :attr:`Certificate.margin` (a generalized symmetric eigenproblem, about
        as costly as the solve itself); False leaves it NaN, for a caller that needs
        only the verdict.

    Returns
    -------
    Certificate
        Always returned; ``valid`` (= ``check.ok``) is False, with reasons, when
        ``A`` is not Hurwitz, the solver fails, or the re-check fails.

    Notes
    -----
    ``scipy.linalg.solve_continuous_lyapunov(a, q)`` solves ``a X + X a^H = q``;
    it is called with ``a = A_s^T`` and ``q = -Q`` to get ``A_s^T X + X A_s = -Q``
    (tests/dynamics/test_certificates.py checks this convention on a non-normal matrix).
    Bartels-Stewart: O(k^3).  The solver's answer is never trusted: see
    :func:`check_certificate`.

    Examples
    --------
    >>> cert = lyapunov_certificate(np.array([[-1.0, 5.0], [0.0, -2.0]]))
    >>> cert.valid, round(cert.min_eig_P, 4) > 0
    (True, True)
    """
    A = np.asarray(A_reduced, dtype=float)
    k = A.shape[0]
    Qm = np.eye(k) if Q is None else np.asarray(Q, dtype=float)
    As = A + shift * np.eye(k)
    method = "scipy.linalg.solve_continuous_lyapunov(A^T, -I)"
    if shift:
        method = f"scipy.linalg.solve_continuous_lyapunov((A + {shift:g} I)^T, -Q)"
    elif Q is not None:
        method = "scipy.linalg.solve_continuous_lyapunov(A^T, -Q)"
    kw = dict(
        pd_rtol=pd_rtol,
        lyap_rtol=lyap_rtol,
        residual_rtol=residual_rtol,
        symmetry_rtol=symmetry_rtol,
    )
    solver_error = None
    if schur is not None:
        method = (
            "recursive Bartels-Stewart (LAPACK dtrsyl blocks) on the given real Schur form of A"
            + (f" (shift {shift:g}, right-hand side -Q)" if shift or Q is not None else "")
        )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            X: np.ndarray
            with np.errstate(all="ignore"):
                if not k:
                    X = np.zeros((0, 0))
                elif schur is not None and solved is not None and not shift and Q is None:
                    X = np.asarray(solved, dtype=float)
                elif schur is not None:
                    X = _lyapunov_on_schur(schur, shift, Qm)
                else:
                    X = scipy.linalg.solve_continuous_lyapunov(As.T, -Qm)
        except (np.linalg.LinAlgError, ValueError, scipy.linalg.LinAlgError) as exc:
            X = np.full((k, k), np.nan)
            solver_error = f"Lyapunov solver failed: {exc}"
    if caught:
        # e.g. "eigenvalue pair whose sum is very close to zero": the re-check decides
        method += f" [solver warned: {caught[0].message}]"
    X = np.real_if_close(np.asarray(X))
    if np.iscomplexobj(X):
        X = np.full((k, k), np.nan)
    chk = check_certificate(A, X, Q=Qm, shift=shift, **kw)  # type: ignore[arg-type]
    if solver_error is not None:
        chk = CertificateCheck(
            False,
            (solver_error, *chk.reasons),
            chk.symmetry_error,
            chk.cholesky_ok,
            chk.min_eig_P,
            chk.max_eig_P,
            chk.max_eig_lyap,
            chk.residual,
            chk.tolerances,
        )
    P = 0.5 * (X + X.T)
    rate = float("nan")
    if chk.ok and k and margin:
        # largest gamma with A^T P + P A <= -2 gamma P  (generalized eigenproblem)
        L = A.T @ P + P @ A
        rate = -0.5 * float(scipy.linalg.eigh(0.5 * (L + L.T), P, eigvals_only=True)[-1])
    return Certificate(P, chk.min_eig_P, chk.max_eig_lyap, rate, method, float(shift), chk)


def lyapunov_on_schur(schur: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """``X`` with ``A^T X + X A = -I`` from a real Schur form ``A = Z T Z^T``, not re-checked.

    The solve of :func:`lyapunov_certificate` with ``schur=`` (floating-point warnings
    off, as there), for a caller that solves it ahead; hand it to that function as
    ``solved``.
    """
    with np.errstate(all="ignore"):
        return _lyapunov_on_schur(schur, 0.0, np.eye(np.shape(schur[0])[0]))


def _lyapunov_on_schur(
    schur: tuple[np.ndarray, np.ndarray], shift: float, Q: np.ndarray
) -> np.ndarray:
    """``X`` with ``A_s^T X + X A_s = -Q`` from a real Schur form ``A = Z T Z^T`` (Bartels-Stewart)."""
    T, Z = (np.asarray(m, dtype=float) for m in schur)
    k = T.shape[0]
    if T.shape != (k, k) or Z.shape != (k, k) or Q.shape != (k, k):
        raise ValueError(f"Schur form of shape {T.shape}, {Z.shape} for a {Q.shape} equation")
    Ts = T + shift * np.eye(k)
    C = -(Z.T @ Q @ Z)
    C = 0.5 * (C + C.T)  # Q is symmetric; its transformation is, to rounding
    Y = C.copy()
    try:
        _trlyap(Ts, Y, 0, k)
    except _ScaledSolve:  # a block needed dtrsyl's overflow scaling: the whole equation in one call
        (trsyl,) = scipy.linalg.get_lapack_funcs(("trsyl",), (Ts,))
        Y, scale, info = trsyl(Ts, Ts, C, trana="T", tranb="N", isgn=1)
        if info < 0:
            raise ValueError(f"dtrsyl: illegal argument {-info}") from None
        Y = Y / scale
    # dtrsyl's info = 1 (eigenvalues of T_s and -T_s close: A_s near marginal) gives a
    # perturbed solution, left to the re-check like the solver's warning
    return Z @ Y @ Z.T


class _ScaledSolve(Exception):
    """A ``dtrsyl`` block scaled its solution down to avoid overflow (``scale < 1``)."""


def _trsyl_block(A: np.ndarray, B: np.ndarray, D: np.ndarray) -> None:
    """``A^T Y + Y B = D`` for upper quasi-triangular ``A``, ``B`` by ``dtrsyl``, into ``D``."""
    (trsyl,) = scipy.linalg.get_lapack_funcs(("trsyl",), (A,))
    Y, scale, info = trsyl(A, B, D, trana="T", tranb="N", isgn=1)
    if info < 0:
        raise ValueError(f"dtrsyl: illegal argument {-info}")
    if scale != 1.0:
        raise _ScaledSolve
    D[...] = Y


def quasi_triangular_split(T: np.ndarray, a: int, b: int) -> int:
    """A split point of rows ``a:b`` (``b - a >= 3``) of the quasi-triangular ``T`` that keeps
    its 2 x 2 blocks whole: the middle, or one row below it when a block straddles it (also
    used by :func:`hetform.synthesis._shifted_back_substitution`)."""
    m = (a + b) // 2
    return m + 1 if T[m, m - 1] != 0.0 else m


def _trsyl(A: np.ndarray, B: np.ndarray, D: np.ndarray, a0: int, a1: int, b0: int, b1: int) -> None:
    """``A_aa^T Y + Y B_bb = D`` (``A_aa = A[a0:a1, a0:a1]``, ``B_bb = B[b0:b1, b0:b1]``, upper
    quasi-triangular), in place of ``D``: the larger side split in two, the half solved
    first folded into the other half's right-hand side by one matrix product."""
    if a1 - a0 <= settings.TRLYAP_LEAF and b1 - b0 <= settings.TRLYAP_LEAF:
        _trsyl_block(A[a0:a1, a0:a1], B[b0:b1, b0:b1], D)
    elif b1 - b0 >= a1 - a0:
        m = quasi_triangular_split(B, b0, b1)
        D1, D2 = D[:, : m - b0], D[:, m - b0 :]
        _trsyl(A, B, D1, a0, a1, b0, m)
        D2 -= D1 @ B[b0:m, m:b1]
        _trsyl(A, B, D2, a0, a1, m, b1)
    else:
        m = quasi_triangular_split(A, a0, a1)
        D1, D2 = D[: m - a0], D[m - a0 :]
        _trsyl(A, B, D1, a0, m, b0, b1)
        D2 -= A[a0:m, m:a1].T @ D1
        _trsyl(A, B, D2, m, a1, b0, b1)


def _trlyap(T: np.ndarray, C: np.ndarray, a: int, b: int) -> None:
    """``T_aa^T Y + Y T_aa = C`` (``T_aa = T[a:b, a:b]`` upper quasi-triangular, ``C``
    symmetric), in place of ``C``.

    Recursive Bartels-Stewart: with ``T_aa = [[T1, T12], [0, T2]]`` (split between 2 x 2
    blocks), ``T1^T Y1 + Y1 T1 = C1``, then ``T1^T Y12 + Y12 T2 = C12 - Y1 T12`` (a Sylvester
    equation, :func:`_trsyl`), ``Y21 = Y12^T``, then ``T2^T Y2 + Y2 T2 = C2 - T12^T Y12 -
    Y21 T12``; blocks of at most :data:`TRLYAP_LEAF` rows go to ``dtrsyl``.  The same
    substitution as one ``dtrsyl`` call on the whole equation, ordered so that nearly all
    of the O(k^3) work is matrix products (BLAS level 3, and numpy releases the GIL for
    them): about 4x faster at 600 rows (docs/theory.md 15.7).  Raises :class:`_ScaledSolve`
    when a block needs ``dtrsyl``'s overflow scaling (the caller then solves the whole
    equation in one call, which scales consistently).
    """
    if b - a <= settings.TRLYAP_LEAF:
        _trsyl_block(T[a:b, a:b], T[a:b, a:b], C)
        return
    m = quasi_triangular_split(T, a, b)
    j = m - a
    C1, C12, C21, C2 = C[:j, :j], C[:j, j:], C[j:, :j], C[j:, j:]
    _trlyap(T, C1, a, m)
    T12 = T[a:m, m:b]
    C12 -= C1 @ T12
    _trsyl(T, T, C12, a, m, m, b)
    C21[...] = C12.T
    S = T12.T @ C12
    C2 -= S + S.T
    _trlyap(T, C2, m, b)


def eigenvector_certificate(
    A_reduced: np.ndarray,
    lam: np.ndarray,
    V: np.ndarray,
    *,
    pd_rtol: float = settings.PD_RTOL,
    lyap_rtol: float = settings.LYAP_RTOL,
    symmetry_rtol: float = settings.SYMMETRY_RTOL,
) -> Certificate:
    """``P = (Re V V^H)^-1`` from an eigendecomposition ``A = V diag(lam) V^-1``, re-checked.

    For diagonalizable ``A``, ``A^T P + P A = V^-H (2 Re diag(lam)) V^-1`` (exactly:
    ``V V^H`` is real because the eigenvectors of a real matrix come in conjugate
    pairs), which is negative definite iff every ``Re lam < 0``; its certified rate is
    then ``-max Re lam``, the true rate.  O(k^3) in matrix products and one Cholesky
    factorization, several times cheaper than the Bartels-Stewart solve of
    :func:`lyapunov_certificate`; ``cond(P) = cond(V)^2``, so with ill-conditioned
    eigenvectors the re-check (:func:`check_certificate`) fails and the caller falls
    back to the solver.

    Parameters
    ----------
    A_reduced : ndarray (k, k)
    lam, V : ndarray
        Eigenvalues and eigenvectors of ``A_reduced`` (e.g. :func:`numpy.linalg.eig`).
    pd_rtol, lyap_rtol, symmetry_rtol : float
        Re-check tolerances (:func:`check_certificate`).

    Examples
    --------
    >>> A = np.array([[-1.0, 5.0], [0.0, -2.0]])
    >>> cert = eigenvector_certificate(A, *np.linalg.eig(A))
    >>> cert.valid, round(cert.margin, 6)
    (True, 1.0)
    """
    A = np.asarray(A_reduced, dtype=float)
    k = A.shape[0]
    method = "eigenvectors: P = (Re V V^H)^-1 with A = V diag(lambda) V^-1 (numpy.linalg.eig)"
    kw = dict(pd_rtol=pd_rtol, lyap_rtol=lyap_rtol, symmetry_rtol=symmetry_rtol)
    try:
        with np.errstate(all="ignore"):
            Gm = (V @ V.conj().T).real
            c = scipy.linalg.cho_factor(0.5 * (Gm + Gm.T))
            P = scipy.linalg.cho_solve(c, np.eye(k))
    except (np.linalg.LinAlgError, ValueError, scipy.linalg.LinAlgError) as exc:
        P = np.full((k, k), np.nan)
        method += f" [failed: {exc}]"
    P = 0.5 * (P + P.T)
    chk = check_certificate(A, P, **kw)  # type: ignore[arg-type]
    margin = -float(np.max(np.real(lam))) if chk.ok and k else float("nan")
    return Certificate(P, chk.min_eig_P, chk.max_eig_lyap, margin, method, 0.0, chk)
