"""Whether ``A(k) = A0 + k A1`` is stable for every small ``k > 0``: :func:`small_gain`.

At ``k = 0`` a merge step's new edges are absent, so ``A0`` has zero eigenvalues (the
joining agent's coordinates).  Their branches leave zero as ``c k`` (first order) or, when a
first-order coefficient is zero, as ``c k^2`` (second order); the other eigenvalues of
``A0`` stay where they are.  The derivation (a Schur complement in the spectral basis of
``A0``) is docs/theory.md section 8.4.  The result names the order that decided and the
leading coefficients, which is the evidence a reader re-checks: the branches predicted at a
small gain against ``eigvals(A(k))`` (:meth:`SmallGain.predicted`).

Tolerances (relative to ``s = max(|A0|_max, |A1|_max)``): an eigenvalue of ``A0`` is zero when
``|w| <= 1e-10 s`` and stable when ``Re w < -1e-12 s``; a zero is semisimple when ``Y^T X``
(left and right null bases) has condition number at most ``1e8``; a first-order coefficient
is on the imaginary axis when ``|Re c| <= 1e-9 s``; a second-order one when
``|Re c| <= 1e-8 |A1| |S A1|`` (``S`` the group inverse of ``A0``, the natural size of the
second-order terms).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: An eigenvalue of A0 at most this (times the scale) in modulus is a zero eigenvalue.
ZERO_RTOL = 1e-10
#: The other eigenvalues of A0 must have real part below minus this (times the scale).
STABLE_RTOL = 1e-12
#: Condition number of ``Y^T X`` above which the zero eigenvalue counts as defective.
SEMISIMPLE_COND = 1e8
#: A first-order coefficient with ``|Re c|`` at most this (times the scale) is on the axis.
FIRST_RTOL = 1e-9
#: Same for a second-order coefficient, relative to ``|A1| |S A1|``.
SECOND_RTOL = 1e-8


@dataclass(frozen=True)
class SmallGain:
    """The small-gain behaviour of ``A0 + k A1`` (one block or a whole step).

    ``verdict``: True when ``A(k)`` is Hurwitz on some ``(0, k0)``, False when it is not
    Hurwitz for any small ``k > 0``, None when the analysis does not decide.  ``order``: 0
    decided by ``A0`` alone (no zero eigenvalue, or an unstable one), 1 by the first-order
    coefficients, 2 by the second-order ones.  ``leading``: the coefficients ``c`` of the
    branches ``c k^order`` that decided (all first-order ones at order 1; at order 2 the
    first-order ones off the axis are not repeated).  ``reason``: one sentence.
    """

    verdict: bool | None
    order: int
    leading: tuple[complex, ...]
    reason: str
    #: the first-order coefficients (all of them; empty when A0 had no zero eigenvalue)
    first: tuple[complex, ...] = ()

    def predicted(self, k: float) -> np.ndarray:
        """The leading branches ``c k^order`` at gain ``k`` (empty at order 0)."""
        if self.order == 0:
            return np.zeros(0, dtype=complex)
        return np.array(self.leading, dtype=complex) * k**self.order


def _null_bases(A: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Right and left null bases (orthonormal columns) of ``A``: singular values ``<= tol``."""
    u, sv, vt = np.linalg.svd(A)
    z = int(np.sum(sv <= tol))
    n = A.shape[0]
    return vt[n - z :].T, u[:, n - z :]


def format_complex(c: complex) -> str:
    """``-0.25`` or ``-0.25+1.5i``, four significant digits."""
    if abs(c.imag) <= 1e-12 * max(abs(c.real), 1e-300):
        return f"{c.real:.4g}"
    return f"{c.real:.4g}{c.imag:+.4g}i"


def small_gain(A0: np.ndarray, A1: np.ndarray) -> SmallGain:
    """Decide whether ``A0 + k A1`` is Hurwitz for every sufficiently small ``k > 0``.

    With ``0`` a semisimple eigenvalue of ``A0`` of multiplicity ``z`` (right/left null bases
    ``X``, ``Y``; ``Yh = (Y^T X)^-1 Y^T``) and the rest of ``spec A0`` stable, the ``z``
    eigenvalues near 0 are ``k mu + O(k^2)``, ``mu`` in ``spec(M1)``, ``M1 = Yh A1 X``.
    Where ``M1`` has a semisimple zero eigenvalue (null bases ``X'``, ``Y'`` in its
    ``z`` coordinates) those branches are ``k^2 nu + O(k^3)``, ``nu`` in
    ``spec((Y'^T X')^-1 Y'^T C1 X')`` with ``C1 = -Yh A1 S A1 X`` and ``S`` the group inverse of
    ``A0``; a simple ``mu = i w`` moves by ``k^2 (y^H C1 x)/(y^H x)``.  (docs/theory.md 8.4.)
    """
    n = A0.shape[0]
    if n == 0:
        return SmallGain(True, 0, (), "no coordinates")
    scale = max(float(np.abs(A0).max()), float(np.abs(A1).max()), 1e-300)
    w = np.linalg.eigvals(A0)
    zero = np.abs(w) <= ZERO_RTOL * scale
    rest = w[~zero]
    if np.any(rest.real > STABLE_RTOL * scale):
        top = rest[np.argmax(rest.real)]
        return SmallGain(
            False, 0, (complex(top),), f"A(0) has the eigenvalue {format_complex(top)}"
        )
    if np.any(rest.real >= -STABLE_RTOL * scale):
        top = rest[np.argmax(rest.real)]
        return SmallGain(
            None,
            0,
            (complex(top),),
            f"A(0) has the eigenvalue {format_complex(top)} on the imaginary axis",
        )
    z = int(np.sum(zero))
    if z == 0:
        return SmallGain(True, 0, (), "A(0) is already stable")
    X, Y = _null_bases(A0, ZERO_RTOL * scale * max(n, 1))
    if X.shape[1] != z or np.linalg.cond(Y.T @ X) > SEMISIMPLE_COND:
        return SmallGain(
            None, 1, (), f"the zero eigenvalue of A(0) is defective (multiplicity {z}, "
            f"{X.shape[1]} eigenvector(s)): its branches are Puiseux series in k^(1/m), not decided",
        )  # fmt: skip
    Yh = np.linalg.solve(Y.T @ X, Y.T)
    M1 = Yh @ A1 @ X
    mu = np.linalg.eigvals(M1)
    first = tuple(complex(m) for m in mu)
    tol1 = FIRST_RTOL * scale
    if np.any(mu.real > tol1):
        return SmallGain(False, 1, first, describe_branches("first", first, "k"), first)
    axis = np.abs(mu.real) <= tol1
    if not np.any(axis):
        return SmallGain(True, 1, first, describe_branches("first", first, "k"), first)
    return _second_order(A0, A1, X, Yh, M1, mu, axis, first, scale)


def describe_branches(order: str, cs: tuple[complex, ...], power: str) -> str:
    """``"first order: the zero eigenvalues of A(0) leave 0 as c1 k, c2 k"`` (the reason text)."""
    shown = ", ".join(f"{format_complex(c)} {power}" for c in cs)
    return f"{order} order: the zero eigenvalues of A(0) leave 0 as {shown}"


def _second_order(
    A0: np.ndarray,
    A1: np.ndarray,
    X: np.ndarray,
    Yh: np.ndarray,
    M1: np.ndarray,
    mu: np.ndarray,
    axis: np.ndarray,
    first: tuple[complex, ...],
    scale: float,
) -> SmallGain:
    """The branches whose first-order coefficient is on the imaginary axis, to second order."""
    P = X @ Yh
    S = np.linalg.inv(A0 + P) - P  # the group inverse of A0 (0 on its null space)
    SA1 = S @ A1
    C1 = -Yh @ A1 @ SA1 @ X
    tol2 = SECOND_RTOL * float(np.abs(A1).max()) * max(float(np.abs(SA1).max()), 1e-300)
    tol1 = FIRST_RTOL * scale
    nus: list[complex] = []
    zeros = axis & (np.abs(mu) <= tol1)
    if np.any(zeros):
        Xp, Yp = _null_bases(M1, tol1 * max(M1.shape[0], 1))
        if Xp.shape[1] != int(np.sum(zeros)) or np.linalg.cond(Yp.T @ Xp) > SEMISIMPLE_COND:
            return SmallGain(
                None, 2, first,
                "first order leaves a defective zero (a Jordan block of the first-order matrix): not decided",
            )  # fmt: skip
        nus.extend(np.linalg.eigvals(np.linalg.solve(Yp.T @ Xp, Yp.T @ C1 @ Xp)))
    imag = np.flatnonzero(axis & ~zeros)
    if imag.size:
        wr, vr = np.linalg.eig(M1)
        wl, vl = np.linalg.eig(M1.conj().T)
        for i in imag:
            near = np.abs(mu - mu[i]) <= tol1
            if int(np.sum(near)) > 1:
                return SmallGain(
                    None, 2, first, f"first order gives the repeated coefficient {format_complex(mu[i])} "
                    "on the imaginary axis: not decided",
                )  # fmt: skip
            x = vr[:, int(np.argmin(np.abs(wr - mu[i])))]
            y = vl[:, int(np.argmin(np.abs(wl - np.conj(mu[i]))))]
            nus.append(complex((y.conj() @ C1 @ x) / (y.conj() @ x)))
    lead = tuple(complex(c) for c in nus)
    text = (
        describe_branches("first", first, "k")
        + "; those on the imaginary axis move at second order as "
        + ", ".join(f"{format_complex(c)} k^2" for c in lead)
    )
    re = np.array([c.real for c in lead])
    if np.any(re > tol2):
        return SmallGain(False, 2, lead, text, first)
    if np.any(re >= -tol2):
        return SmallGain(None, 2, lead, text + " (a tie at second order: not decided)", first)
    return SmallGain(True, 2, lead, text, first)


def combine(parts: list[SmallGain]) -> SmallGain:
    """The verdict of several blocks (the union of their spectra): False if any block is
    unstable for small gains, else None if any is undecided, else True; the deciding block's
    evidence (the highest order among the stable ones)."""
    if not parts:
        return SmallGain(True, 0, (), "no gain-dependent block")
    for want in (False, None):
        for p in parts:
            if p.verdict is want:
                return p
    return max(parts, key=lambda p: p.order)
