"""Infinitesimal motions of a shape: the trivial ones, and non-trivial ones described in words.

Trivial motions (always in the kernel of the rigidity matrix): translations; plus the
rotation ``p -> J p`` for distance-only formations; plus the scaling ``p -> p - centroid``
for bearing-only ones (:func:`trivial_basis`, :func:`trivial_generators`;
:func:`hetform.geometry.rigidity.trivial_motions` takes a formation).  A non-trivial
motion is described modulo them by :func:`describe_motion`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hetform.core.model import BEARING_ONLY, DISTANCE_ONLY, Formation
from hetform.geometry.matrix import ROT90, shape_positions

__all__ = [
    "MOTION_TOL",
    "SPEED_TIE_TOL",
    "Motion",
    "describe_motion",
    "format_vector",
    "orthonormal_columns",
    "signed",
    "trivial_basis",
    "trivial_generators",
]

#: Default relative speed below which an agent counts as fixed in a motion description.
MOTION_TOL = 1e-6
#: Two candidate descriptions of a motion whose total agent speeds (fastest = 1) differ by
#: at most this much per agent are a tie, broken by spec order (:func:`describe_motion`).
SPEED_TIE_TOL = 1e-9


@dataclass(frozen=True)
class Motion:
    """One non-trivial infinitesimal motion of a shape, and what it means.

    Attributes
    ----------
    vector : tuple of float
        Unit vector of length ``2n`` (``(dx_0, dy_0, dx_1, ...)``) in the kernel
        of the rigidity matrix, orthogonal to the trivial motions; the
        ``vector`` fields of all motions are an orthonormal basis.
    velocities : tuple of (float, float)
        ``vector`` plus the trivial motion that keeps as many agents still as
        the search found, scaled so the fastest agent has speed 1 and signed so
        that the first large component of the first moving agent is positive.
        Also in the kernel.
    moving, fixed : tuple of int
        Agents whose speed in ``velocities`` is above / at most the motion
        tolerance.
    description : str
        E.g. ``"R4 can move along (0.00, 1.00) relative to R1, R2, R3"``.
    """

    vector: tuple[float, ...]
    velocities: tuple[tuple[float, float], ...]
    moving: tuple[int, ...]
    fixed: tuple[int, ...]
    description: str


# --------------------------------------------------------------------------- helpers
def format_vector(v: Sequence[float] | np.ndarray) -> str:
    """``(x, y)`` rounded to 2 decimals, for messages (``-0.00`` printed as ``0.00``)."""
    # "+ 0.0" turns -0.00 into 0.00
    return f"({round(float(v[0]), 2) + 0.0:.2f}, {round(float(v[1]), 2) + 0.0:.2f})"


def _id_list(formation: Formation, agents: Sequence[int], limit: int = 8) -> str:
    names = [formation.agents[i].id for i in agents[:limit]]
    if len(agents) > limit:
        names.append(f"{len(agents) - limit} more")
    if len(names) <= 1:
        return "".join(names)
    return ", ".join(names[:-1]) + " and " + names[-1] if len(agents) > limit else ", ".join(names)


def signed(v: np.ndarray, ref: np.ndarray | None = None) -> np.ndarray:
    """``v`` or ``-v``: the first entry of ``ref`` (default ``v``) above half its max made positive.

    A deterministic sign that ignores rounding noise between equal-size entries.
    """
    r = v if ref is None else ref
    a = np.abs(r)
    if a.size == 0 or a.max() == 0:
        return v
    k = int(np.flatnonzero(a > 0.5 * a.max())[0])
    return -v if r[k] < 0 else v


def orthonormal_columns(A: np.ndarray, tol: float) -> np.ndarray:
    """Orthonormal basis of the column space of ``A`` (relative size <= tol dropped)."""
    if A.size == 0:
        return A.reshape(A.shape[0], 0)
    U, s, _ = np.linalg.svd(A, full_matrices=False)
    if s.size == 0 or s[0] == 0:
        return A[:, :0]
    return U[:, s > tol * s[0]]


# --------------------------------------------------------------------------- trivial motions
def trivial_basis(p: np.ndarray, formation_class: str) -> np.ndarray:
    """Orthonormal basis (``2n x t``) of a class's trivial motions at positions ``p`` (n x 2).

    The one place the trivial motions are built (:func:`trivial_motions`, the reduction of
    :mod:`hetform.dynamics.reduction` and the synthesis' sink blocks use it).
    """
    if len(p) == 0:
        return np.zeros((0, 0))
    return orthonormal_columns(trivial_generators(p, p.mean(axis=0), formation_class), 1e-12)


def trivial_generators(p: np.ndarray, center: np.ndarray, formation_class: str) -> np.ndarray:
    """The trivial motions' generators (``2n x t``, not orthonormal) at positions ``p``.

    Translations in x and y; plus the rotation ``p_i -> J (p_i - center)`` for
    distance-only formations; plus the scaling ``p_i -> p_i - center`` for bearing-only
    ones.  :func:`trivial_basis` orthonormalizes them about the centroid; the block path of
    :func:`hetform.dynamics.stability.block_stability` uses them about the sink's centre.
    """
    n = len(p)
    cols = [np.tile([1.0, 0.0], n), np.tile([0.0, 1.0], n)]
    c = p - center
    if formation_class == DISTANCE_ONLY:
        cols.append(np.column_stack([-c[:, 1], c[:, 0]]).ravel())
    elif formation_class == BEARING_ONLY:
        cols.append(c.ravel())
    return np.column_stack(cols)


# --------------------------------------------------------------------------- descriptions
def describe_motion(
    formation: Formation,
    positions: np.ndarray | None,
    vector: np.ndarray,
    *,
    motion_tol: float = MOTION_TOL,
    max_candidates: int = 64,
) -> Motion:
    """Describe an infinitesimal motion in words, modulo trivial motions.

    Adds to ``vector`` the trivial motion that keeps the most agents still,
    found among candidates: for a heterogeneous formation the translation
    that fixes agent ``a``; for a pure one the translation fixing ``a`` plus
    the rotation (distance-only) or scaling (bearing-only) about ``p_a`` that
    also fixes neighbour ``b`` along the line ``ab``; for up to
    ``max_candidates`` agents ``a`` (evenly spread over the spec order) and
    the first three neighbours ``b`` of each.  Agents whose speed exceeds
    ``motion_tol`` times the fastest one are "moving".

    Parameters
    ----------
    formation : Formation
    positions : (n, 2) array or None
    vector : (2n,) array
        A kernel vector of the rigidity matrix.
    motion_tol : float
        Relative speed below which an agent counts as fixed (default 1e-6).
    max_candidates : int
        Anchor agents tried (cost ``O(max_candidates * n)``).
    """
    p = shape_positions(formation, positions)
    n = formation.n
    u = np.asarray(vector, dtype=float).ravel()
    V = u.reshape(n, 2)
    W = _stillest(formation, p, V, motion_tol, max_candidates)
    speed = np.hypot(W[:, 0], W[:, 1])
    top = float(speed.max()) if n else 0.0
    if top > 0:
        W = W / top
        speed = speed / top
    moving = tuple(int(i) for i in np.flatnonzero(speed > motion_tol))
    if moving:
        W = signed(W, W[moving[0]])
    fixed = tuple(int(i) for i in np.flatnonzero(speed <= motion_tol))
    return Motion(
        vector=tuple(float(x) for x in u),
        velocities=tuple((float(x), float(y)) for x, y in W),
        moving=moving,
        fixed=fixed,
        description=_motion_text(formation, W, moving, fixed),
    )


def _stillest(
    formation: Formation, p: np.ndarray, V: np.ndarray, motion_tol: float, max_candidates: int
) -> np.ndarray:
    """``V`` plus the candidate trivial motion that keeps the most agents still (see
    :func:`describe_motion`): ``V`` itself unless a candidate scores better."""
    n = formation.n
    cls = formation.formation_class
    nbrs: list[list[int]] = [[] for _ in range(n)]
    for e in formation.edges:
        if e.head != e.tail:
            nbrs[e.tail].append(e.head)
            nbrs[e.head].append(e.tail)
    anchors = range(n) if n <= max_candidates else np.linspace(0, n - 1, max_candidates).astype(int)

    def score(W: np.ndarray) -> tuple[int, float, tuple[int, ...]]:
        speed = np.hypot(W[:, 0], W[:, 1])
        top = speed.max()
        if top == 0:
            return (n, 0.0, tuple(range(n)))
        still = speed <= motion_tol * top
        return (int(np.sum(still)), float(speed.sum() / top), tuple(np.flatnonzero(still)))

    def better(
        a: tuple[int, float, tuple[int, ...]], b: tuple[int, float, tuple[int, ...]]
    ) -> bool:
        # More agents still; then a smaller total speed, compared with a tolerance
        # (SPEED_TIE_TOL per agent: equal sums differ only by rounding); then, on a tie,
        # the still agents earliest in spec order: a stated rule, not rounding.
        if a[0] != b[0]:
            return a[0] > b[0]
        if abs(a[1] - b[1]) > SPEED_TIE_TOL * n:
            return a[1] < b[1]
        return a[2] < b[2]

    best_W, best = V, score(V)
    for a in anchors:
        for W in _trials(cls, p, V, nbrs, int(a)):
            sc = score(W)
            if better(sc, best):
                best_W, best = W, sc
    return best_W


def _trials(
    cls: str, p: np.ndarray, V: np.ndarray, nbrs: list[list[int]], a: int
) -> list[np.ndarray]:
    """The candidate motions anchored at agent ``a``: ``V`` minus the translation fixing ``a``,
    for a pure class also minus the rotation / scaling fixing up to three neighbours ``b``."""
    base = V - V[a]
    trials = [base]
    if cls in (DISTANCE_ONLY, BEARING_ONLY):
        trials = []
        for b in dict.fromkeys(nbrs[a]).keys():
            d = p[b] - p[a]
            dd = float(d @ d)
            if dd == 0:
                continue
            shape = (p - p[a]) @ ROT90.T if cls == DISTANCE_ONLY else p - p[a]
            coef = float(shape[b] @ base[b]) / dd
            trials.append(base - coef * shape)
            if len(trials) == 3:
                break
        trials = trials or [base]
    return trials


def _motion_text(
    formation: Formation, W: np.ndarray, moving: tuple[int, ...], fixed: tuple[int, ...]
) -> str:
    """The words of a :class:`Motion`: who moves along what, relative to whom."""
    ids = formation.ids
    if len(moving) == 1:
        what = f"{ids[moving[0]]} can move along {format_vector(W[moving[0]])}"
    else:
        parts = [f"{ids[i]} {format_vector(W[i])}" for i in moving[:8]]
        if len(moving) > 8:
            parts.append(f"{len(moving) - 8} more")
        what = ", ".join(parts) + " can move together"
    return (
        f"{what} relative to {_id_list(formation, fixed)}" if fixed else f"all agents move: {what}"
    )
