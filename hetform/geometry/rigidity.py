"""Infinitesimal rigidity of a formation at a given shape (Section III-A of the paper).

A shape is ``positions``, an ``(n, 2)`` array (row ``i`` = ``p_i``).  For edge
``i -> j``, ``z_ij = p_j - p_i`` and ``g_ij = z_ij / |z_ij|``.

Rigidity matrix
    One row per edge, ``m x 2n``.  A distance edge constrains ``|z_ij|``, whose
    differential is ``g_ij^T (dp_j - dp_i)``.  A bearing edge constrains
    ``g_ij``, whose differential is ``(I - g g^T) / |z| (dp_j - dp_i)``; in the
    plane ``I - g g^T = gbar gbar^T`` with ``gbar = J g`` (``g`` turned by +90
    degrees), a rank-one matrix, so the single row ``gbar^T (dp_j - dp_i)`` has
    the same kernel.  Rows are built from unit vectors (the ``1/|z|`` factor
    is dropped; every row has norm ``sqrt(2)``), so the rank and the singular
    values do not depend on the scale of the shape.

    The paper's ``R(p) = dF_DB/dp`` has ``(d + 1) m`` rows: one length row and
    ``d`` bearing rows per edge, of which an edge uses the length row if it is
    a distance edge and the ``d`` bearing rows if it is a bearing edge (the
    others are zero; read literally, with every edge contributing both, every
    edge would fix its whole vector ``z_ij`` and a spanning tree would be
    rigid).  Its non-zero rows are our rows up to the factor ``1/|z|`` plus, for
    bearing edges, a second copy of the same row times ``gbar``, so both
    matrices have the same rank and kernel; ``tests/geometry/test_rigidity.py`` checks
    this against a finite-difference Jacobian of ``F_DB``.

Trivial motions (always in the kernel)
    translations; plus the rotation ``p -> J p`` for distance-only formations;
    plus the scaling ``p -> p - centroid`` for bearing-only ones.  A shape is
    infinitesimally rigid iff ``rank R == model.required_rank``: ``2n - 2``
    (heterogeneous) or ``2n - 3`` (pure).

References
----------
.. [ZZ16] S. Zhao and D. Zelazo, "Bearing rigidity and almost global bearing-only
   formation stabilization", IEEE TAC 61 (2016) 1255-1268.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import scipy.sparse as sp

from hetform.core.errors import HetformError
from hetform.core.model import BEARING, BEARING_ONLY, DISTANCE, DISTANCE_ONLY, Formation
from hetform.geometry.pebble import GenericRigidity, generic_rigidity

__all__ = [
    "ConstructionOrderError",
    "ConstructionRank",
    "DegenerateAgent",
    "InfinitesimalRigidity",
    "Motion",
    "ShapeError",
    "construction_rank",
    "describe_motion",
    "infinitesimal_rigidity",
    "local_degeneracies",
    "rigidity_matrix",
    "SparseSingularValues",
    "sparse_rigidity_matrix",
    "sparse_singular_values",
    "trivial_basis",
    "trivial_generators",
    "trivial_motions",
]

#: Default relative rank tolerance: singular value ``s`` counts iff ``s > RANK_TOL * s_max``.
RANK_TOL = 1e-9
#: Default relative speed below which an agent counts as fixed in a motion description.
MOTION_TOL = 1e-6
#: Two candidate descriptions of a motion whose total agent speeds (fastest = 1) differ by
#: at most this much per agent are a tie, broken by spec order (:func:`describe_motion`).
SPEED_TIE_TOL = 1e-9
#: Largest formation whose rank by the construction falls back to a dense SVD when the sparse
#: estimate of the smallest singular values fails or is only a bound (about 2 s at 1,000
#: agents); above it the bound's verdict ("at least one short") stands.
SVD_FALLBACK_AGENTS = 1000
#: Largest formation whose rank is computed by a dense SVD (cost O(m n^2)).
MAX_DENSE_AGENTS = 2500
#: Relative accuracy required of a sparse singular-value estimate: the Lanczos
#: value ``s`` is kept only if its vector ``y`` re-checks, ``| |R y| / |y| - s | <= SPARSE_SV_RTOL * s``.
SPARSE_SV_RTOL = 1e-6
#: Largest entry of ``(M^T M)^-1 x`` for a standard normal ``x`` with which the sparse
#: singular values are still estimated: beyond it their squares are below ~1e-200 of the
#: largest (far below any rank tolerance) and the Lanczos iteration overflows.
SPARSE_SV_OVERFLOW = 1e200
#: Threshold partial pivoting of the sparse LU in :func:`sparse_singular_values`:
#: the diagonal pivot of the construction order is kept unless smaller than this
#: fraction of its column's largest entry (0 would be no pivoting; 1 full partial pivoting,
#: whose fill-in is quadratic on grown formations).
LU_PIVOT_THRESH = 0.01
#: Seed of the start vectors of the Lanczos iterations in :func:`sparse_singular_values`
#: (ARPACK's own are random per process; a fixed one gives the same bytes every run).
ARPACK_SEED = 20261214

_J = np.array([[0.0, -1.0], [1.0, 0.0]])  # rotation by +90 degrees


class ShapeError(HetformError, ValueError):
    """A shape cannot be analysed: wrong array shape, non-finite entries or a zero-length edge."""


class ConstructionOrderError(HetformError, ValueError):
    """A construction order is not a permutation or does not add two edges per agent."""


# --------------------------------------------------------------------------- helpers
def _positions(formation: Formation, positions: np.ndarray | None) -> np.ndarray:
    if formation.dimension != 2:
        raise ShapeError(
            f"only planar formations are supported, got dimension {formation.dimension}"
        )
    if positions is None:
        positions = formation.sketch()
        if positions is None:
            raise ShapeError(
                "no positions given and the spec has no sketch positions for every agent"
            )
    p = np.asarray(positions, dtype=float)
    if p.shape != (formation.n, 2):
        raise ShapeError(f"positions must have shape ({formation.n}, 2), got {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ShapeError("positions contain NaN or infinite entries")
    return p


def _fmt(v: Sequence[float] | np.ndarray) -> str:
    # "+ 0.0" turns -0.00 into 0.00
    return f"({round(float(v[0]), 2) + 0.0:.2f}, {round(float(v[1]), 2) + 0.0:.2f})"


def _id_list(formation: Formation, agents: Sequence[int], limit: int = 8) -> str:
    names = [formation.agents[i].id for i in agents[:limit]]
    if len(agents) > limit:
        names.append(f"{len(agents) - limit} more")
    if len(names) <= 1:
        return "".join(names)
    return ", ".join(names[:-1]) + " and " + names[-1] if len(agents) > limit else ", ".join(names)


def _edge_rows(formation: Formation, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Tails, heads and the unit vector ``v`` of each edge's row (``-v`` at tail, ``+v`` at head).

    Raises ShapeError for a zero-length edge.
    """
    m = formation.m
    tails = np.array([e.tail for e in formation.edges], dtype=int).reshape(m)
    heads = np.array([e.head for e in formation.edges], dtype=int).reshape(m)
    z = p[heads] - p[tails]
    length = np.hypot(z[:, 0], z[:, 1])
    bad = np.flatnonzero(~(length > 0))
    if bad.size:
        e = formation.edges[int(bad[0])]
        raise ShapeError(
            f"edge {formation.edge_key(e)} has zero length at this shape: "
            "its direction is undefined"
        )
    v = z / length[:, None]
    bearing = np.array([e.kind == BEARING for e in formation.edges], dtype=bool).reshape(m)
    v[bearing] = v[bearing] @ _J.T
    return tails, heads, v


# --------------------------------------------------------------------------- matrices
def rigidity_matrix(formation: Formation, positions: np.ndarray | None = None) -> np.ndarray:
    """The ``m x 2n`` heterogeneous rigidity matrix at ``positions``, one row per edge.

    Parameters
    ----------
    formation : Formation
    positions : (n, 2) array, optional
        The shape; the spec's sketch positions when omitted.

    Returns
    -------
    numpy.ndarray, shape (m, 2n)
        Row ``k`` for edge ``i -> j``: ``-v`` in columns ``2i, 2i+1`` and ``+v``
        in columns ``2j, 2j+1``, with ``v = g_ij`` for a distance edge and
        ``v = J g_ij`` (``g_ij`` turned by +90 degrees) for a bearing edge.

    Raises
    ------
    ShapeError
        Bad ``positions`` or an edge whose endpoints coincide (no direction).

    Notes
    -----
    See the module docstring for why one row per bearing edge suffices in the
    plane and how this relates to the paper's ``(d + 1) m``-row Jacobian of
    ``F_DB``.  Cost ``O(m n)`` (dense storage).

    Examples
    --------
    >>> from hetform.core.model import make_formation
    >>> f = make_formation([("A", "distance", (0, 0)), ("B", "bearing", (2, 0))],
    ...                    [("A", "B"), ("B", "A")])
    >>> (rigidity_matrix(f) + 0.0).tolist()
    [[-1.0, 0.0, 1.0, 0.0], [0.0, -1.0, 0.0, 1.0]]
    """
    p = _positions(formation, positions)
    n, m = formation.n, formation.m
    R = np.zeros((m, 2 * n))
    if m == 0:
        return R
    tails, heads, v = _edge_rows(formation, p)
    rows = np.arange(m)
    R[rows, 2 * tails] = -v[:, 0]
    R[rows, 2 * tails + 1] = -v[:, 1]
    R[rows, 2 * heads] = v[:, 0]
    R[rows, 2 * heads + 1] = v[:, 1]
    return R


def _orthonormal_columns(A: np.ndarray, tol: float) -> np.ndarray:
    """Orthonormal basis of the column space of ``A`` (relative size <= tol dropped)."""
    if A.size == 0:
        return A.reshape(A.shape[0], 0)
    U, s, _ = np.linalg.svd(A, full_matrices=False)
    if s.size == 0 or s[0] == 0:
        return A[:, :0]
    return U[:, s > tol * s[0]]


def trivial_motions(formation: Formation, positions: np.ndarray | None = None) -> np.ndarray:
    """Orthonormal basis (``2n x t``) of the trivial infinitesimal motions of the class.

    Translations (2 columns) always; plus the rotation ``p_i -> J (p_i - c)``
    for distance-only formations; plus the scaling ``p_i -> p_i - c`` for
    bearing-only ones (``c`` = centroid).  A rotation or scaling that vanishes
    (``n == 1`` or all agents at one point) is dropped.

    Examples
    --------
    >>> from hetform.core.model import make_formation
    >>> f = make_formation([("A", "distance", (0, 0)), ("B", "distance", (1, 0))], [("A", "B")])
    >>> T = trivial_motions(f)
    >>> T.shape, bool(np.allclose(rigidity_matrix(f) @ T, 0))
    ((4, 3), True)
    """
    return trivial_basis(_positions(formation, positions), formation.formation_class)


def trivial_basis(p: np.ndarray, formation_class: str) -> np.ndarray:
    """Orthonormal basis (``2n x t``) of a class's trivial motions at positions ``p`` (n x 2).

    The one place the trivial motions are built (:func:`trivial_motions`, the reduction of
    :mod:`hetform.dynamics.reduction` and the synthesis' sink blocks use it).
    """
    if len(p) == 0:
        return np.zeros((0, 0))
    return _orthonormal_columns(trivial_generators(p, p.mean(axis=0), formation_class), 1e-12)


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


# --------------------------------------------------------------------------- results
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


@dataclass(frozen=True)
class DegenerateAgent:
    """An agent whose constraints, restricted to its own two coordinates, are parallel rows.

    Attributes
    ----------
    agent : int
    edges : tuple of int
        The edges examined (all give parallel rows in the agent's columns).
    scope : str
        ``"own"``: the agent's out-edges, the constraints it maintains itself;
        it cannot fix its position from its own measurements (a local
        diagnosis: other agents' edges may still make the shape rigid).
        ``"incident"``: every edge at the agent; the shape is then certainly
        not infinitesimally rigid, as the agent alone can move along
        ``direction`` (a non-trivial motion: it fixes every other agent; not
        reported for two-agent pure formations, where it is a rotation or
        scaling).
        ``"construction"``: its edges to earlier agents of a construction order
        (see :func:`construction_rank`); also certain flexibility.
    direction : (float, float)
        Unit vector orthogonal to the rows: the motion those rows do not see.
    message : str
    """

    agent: int
    edges: tuple[int, ...]
    scope: Literal["own", "incident", "construction"]
    direction: tuple[float, float]
    message: str


@dataclass(frozen=True)
class ConstructionRank:
    """Rank of the rigidity matrix from a construction order (see :func:`construction_rank`).

    Attributes
    ----------
    order : tuple of int
        The agents in construction order.
    rank, required_rank : int
    rigid : bool
    singular_steps : tuple of int
        Agents whose block (rows of their edges to earlier agents, their own
        two columns) is singular.
    min_block_ratio : float
        Smallest ``s_2 / s_1`` over the 2x2 blocks (1 = perpendicular rows,
        0 = parallel); ``inf`` when there is none.
    kernel : numpy.ndarray, shape (2n, q)
        Orthonormal basis of the kernel of the rigidity matrix (trivial motions
        included).
    """

    order: tuple[int, ...]
    rank: int
    required_rank: int
    rigid: bool
    singular_steps: tuple[int, ...]
    min_block_ratio: float
    kernel: np.ndarray


@dataclass(frozen=True)
class InfinitesimalRigidity:
    """Infinitesimal rigidity verdict at a shape, with the numbers it rests on.

    Attributes
    ----------
    formation_class : str
    rank : int
        Numerical rank of :func:`rigidity_matrix` at the shape.
    required_rank : int
        ``2n - 2`` (heterogeneous) or ``2n - 3`` (pure).
    generic_rank : int
        Rank for generic positions (pebble game, :mod:`hetform.geometry.pebble`).
    rigid : bool
        ``rank == required_rank``.
    method : str
        ``"svd"`` or ``"construction"``.
    rank_tol : float
        Relative tolerance: singular value ``s_i`` counts iff ``s_i > rank_tol * sigma_max``.
    singular_values : tuple of float
        All ``min(m, 2n)`` singular values, descending (the other
        ``2n - min(m, 2n)`` are exactly 0).  Empty for ``method="construction"``.
    sigma_max, smallest_nonzero, largest_zero : float or None
        ``s_1``; the smallest counted ``s_rank``; the largest not counted
        ``s_{rank+1}`` (0.0 when all ``min(m, 2n)`` count).  None for
        ``method="construction"``.
    gap : float or None
        ``smallest_nonzero / largest_zero`` (``inf`` if that is 0): how clearly
        the rank is determined; a gap near 1 means the verdict hangs on the
        tolerance.
    motions : tuple of Motion
        Basis of the non-trivial infinitesimal motions (empty iff rigid).
    degenerate_agents : tuple of DegenerateAgent
        Cheap local diagnosis of parallel rows at single agents.
    shape_dependent_edges : tuple of int
        Edges whose row is in the span of the rows of earlier edges at this
        shape though generically it is not (computed only when
        ``rank < generic_rank``, by the SVD method).
    kernel_residual : float
        ``max |R v|`` over the motions' vectors and the trivial motions: re-check
        that all of them are in the kernel.
    smallest_singular_values : tuple of float
        The (up to three) smallest non-zero singular values, descending: the
        tail of ``singular_values`` for ``method="svd"``; for
        ``method="construction"`` the sparse shift-invert estimate of
        :func:`sparse_singular_values` (only for rigid, minimally rigid shapes;
        empty when not computed).
    singular_value_method : str
        ``"dense-svd"``, ``"sparse-shift-invert"`` (Lanczos estimates, re-checked
        by ``|R y| / |y|``, relative accuracy :data:`SPARSE_SV_RTOL`),
        ``"sparse-shift-invert-global-tolerance"`` (every 2x2 block of the
        construction passed its own test but some estimated singular values are
        below ``rank_tol * sigma_max``, the dense method's test, so they count as
        zero and their vectors as motions: both methods give one verdict) or
        ``"none"`` (not computed: the formation is not rigid at the shape or
        has redundant edges; ``sigma_max`` and ``smallest_nonzero`` are then None).
    softest_motion : numpy.ndarray or None
        Unit right singular vector (length ``2n``) of the smallest non-zero
        singular value, orthogonal to the trivial motions, when the sparse
        estimate computed it.
    """

    formation_class: str
    rank: int
    required_rank: int
    generic_rank: int
    rigid: bool
    method: str
    rank_tol: float
    singular_values: tuple[float, ...]
    sigma_max: float | None
    smallest_nonzero: float | None
    largest_zero: float | None
    gap: float | None
    motions: tuple[Motion, ...]
    degenerate_agents: tuple[DegenerateAgent, ...]
    shape_dependent_edges: tuple[int, ...]
    kernel_residual: float
    smallest_singular_values: tuple[float, ...] = ()
    singular_value_method: str = "dense-svd"
    softest_motion: np.ndarray | None = None

    @property
    def dof(self) -> int:
        """Number of non-trivial infinitesimal motions, ``required_rank - rank``."""
        return self.required_rank - self.rank


# --------------------------------------------------------------------------- diagnosis
def _edges_phrase(formation: Formation, idxs: Sequence[int]) -> str:
    es = [formation.edges[k] for k in idxs]
    dist = [formation.edge_key(e) for e in es if e.kind == DISTANCE]
    bear = [formation.edge_key(e) for e in es if e.kind == BEARING]
    if dist and bear:
        d = ("distance edge " if len(dist) == 1 else "distance edges ") + " and ".join(dist)
        b = ("bearing edge " if len(bear) == 1 else "bearing edges ") + " and ".join(bear)
        verb = "is" if len(dist) == 1 else "are"
        if len(dist) == 1 and len(bear) == 1:
            return f"{d} and {b} are perpendicular"
        return f"{d} {verb} perpendicular to {b}"
    names = dist or bear
    kind = "distance" if dist else "bearing"
    return f"{kind} edges {' and '.join(names)} lie along one line"


def _local_block(
    formation: Formation, vrow: np.ndarray, edges: Sequence[int], i: int
) -> np.ndarray:
    """Rows of ``edges`` restricted to the two columns of agent ``i``."""
    return np.array([-vrow[k] if formation.edges[k].tail == i else vrow[k] for k in edges])


def _block_null(block: np.ndarray, tol: float) -> np.ndarray | None:
    """Unit null direction of an ``r x 2`` block of rank < 2 (relative tol), else None.

    The sign is fixed by :func:`_signed`.
    """
    _, s, vt = np.linalg.svd(block)
    if s.size < 2 or s[1] <= tol * s[0]:
        return _signed(vt[-1] / np.linalg.norm(vt[-1]))
    return None


def _signed(v: np.ndarray, ref: np.ndarray | None = None) -> np.ndarray:
    """``v`` or ``-v``: the first entry of ``ref`` (default ``v``) above half its max made positive.

    A deterministic sign that ignores rounding noise between equal-size entries.
    """
    r = v if ref is None else ref
    a = np.abs(r)
    if a.size == 0 or a.max() == 0:
        return v
    k = int(np.flatnonzero(a > 0.5 * a.max())[0])
    return -v if r[k] < 0 else v


def local_degeneracies(
    formation: Formation, positions: np.ndarray | None = None, *, rank_tol: float = RANK_TOL
) -> tuple[DegenerateAgent, ...]:
    """Agents whose own constraint rows are parallel at this shape (a cheap local diagnosis).

    For each agent ``i``, the rows of its out-edges (``scope="own"``) and of
    all its edges (``scope="incident"``), restricted to ``i``'s two columns,
    are tested for rank < 2 (``s_2 <= rank_tol * s_1``) when there are at least
    two of them.  Parallel rows come from two distance (or two bearing) edges
    along one line, or a distance edge perpendicular to a bearing edge.  An
    ``incident`` degeneracy is reported instead of an ``own`` one on the same
    edges.  Cost ``O(m)``.

    Examples
    --------
    >>> from hetform.core.model import make_formation
    >>> f = make_formation(
    ...     [("A", "distance", (0, 0)), ("B", "bearing", (2, 0)), ("C", "distance", (1, 0))],
    ...     [("A", "B"), ("B", "A"), ("C", "A"), ("C", "B")])
    >>> print(local_degeneracies(f)[0].message)
    C: distance edges C->A and C->B lie along one line at the target shape, so their rows \
are parallel: C can move along (0.00, 1.00) without changing any constraint
    """
    p = _positions(formation, positions)
    _, _, vrow = _edge_rows(formation, p)
    out: list[list[int]] = [[] for _ in range(formation.n)]
    inc: list[list[int]] = [[] for _ in range(formation.n)]
    for k, e in enumerate(formation.edges):
        out[e.tail].append(k)
        inc[e.tail].append(k)
        if e.head != e.tail:
            inc[e.head].append(k)
    pure = formation.formation_class in (DISTANCE_ONLY, BEARING_ONLY)
    found: list[DegenerateAgent] = []
    for i in range(formation.n):
        name = formation.agents[i].id
        for scope, edges in (("incident", inc[i]), ("own", out[i])):
            if len(edges) < 2 or (scope == "incident" and pure and formation.n <= 2):
                continue  # (two agents of a pure class: moving one alone is a rotation/scaling)
            if scope == "own" and edges == inc[i] and found and found[-1].agent == i:
                continue  # already reported as incident on the same edges
            null = _block_null(_local_block(formation, vrow, edges, i), rank_tol)
            if null is None:
                continue
            consequence = (
                f"{name} can move along {_fmt(null)} without changing any constraint"
                if scope == "incident"
                else f"{name} cannot fix its position along {_fmt(null)} from its own measurements"
            )
            found.append(
                DegenerateAgent(
                    agent=i,
                    edges=tuple(edges),
                    scope=scope,  # type: ignore[arg-type]
                    direction=(float(null[0]), float(null[1])),
                    message=f"{name}: {_edges_phrase(formation, edges)} at the target shape, "
                    f"so their rows are parallel: {consequence}",
                )
            )
    return tuple(found)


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
    p = _positions(formation, positions)
    n = formation.n
    u = np.asarray(vector, dtype=float).ravel()
    V = u.reshape(n, 2)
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
        a = int(a)
        base = V - V[a]
        trials = [base]
        if cls in (DISTANCE_ONLY, BEARING_ONLY):
            trials = []
            for b in dict.fromkeys(nbrs[a]).keys():
                d = p[b] - p[a]
                dd = float(d @ d)
                if dd == 0:
                    continue
                shape = (p - p[a]) @ _J.T if cls == DISTANCE_ONLY else p - p[a]
                coef = float(shape[b] @ base[b]) / dd
                trials.append(base - coef * shape)
                if len(trials) == 3:
                    break
            trials = trials or [base]
        for W in trials:
            sc = score(W)
            if better(sc, best):
                best_W, best = W, sc
    W = best_W
    speed = np.hypot(W[:, 0], W[:, 1])
    top = float(speed.max()) if n else 0.0
    if top > 0:
        W = W / top
        speed = speed / top
    moving = tuple(int(i) for i in np.flatnonzero(speed > motion_tol))
    if moving:
        W = _signed(W, W[moving[0]])
    fixed = tuple(int(i) for i in np.flatnonzero(speed <= motion_tol))
    ids = formation.ids
    if len(moving) == 1:
        what = f"{ids[moving[0]]} can move along {_fmt(W[moving[0]])}"
    else:
        parts = [f"{ids[i]} {_fmt(W[i])}" for i in moving[:8]]
        if len(moving) > 8:
            parts.append(f"{len(moving) - 8} more")
        what = ", ".join(parts) + " can move together"
    text = (
        f"{what} relative to {_id_list(formation, fixed)}" if fixed else f"all agents move: {what}"
    )
    return Motion(
        vector=tuple(float(x) for x in u),
        velocities=tuple((float(x), float(y)) for x, y in W),
        moving=moving,
        fixed=fixed,
        description=text,
    )


def _motion(formation: Formation, p: np.ndarray, vector: np.ndarray, motion_tol: float) -> Motion:
    """:func:`describe_motion`, or the bare vector with a note on numerical trouble.

    A description never turns a verdict into an internal error: the rank and the
    kernel stand without it.
    """
    try:
        with np.errstate(all="ignore"):
            return describe_motion(formation, p, vector, motion_tol=motion_tol)
    except (np.linalg.LinAlgError, FloatingPointError, ValueError, ZeroDivisionError):
        v = np.asarray(vector, dtype=float).ravel()
        return Motion(
            vector=tuple(float(x) for x in v),
            velocities=tuple((float(x), float(y)) for x, y in v.reshape(-1, 2)),
            moving=(),
            fixed=(),
            description="a non-trivial motion (not described: numerical trouble in its description)",
        )


# --------------------------------------------------------------------------- construction
def construction_rank(
    formation: Formation,
    positions: np.ndarray | None,
    order: Sequence[int],
    *,
    rank_tol: float = RANK_TOL,
) -> ConstructionRank:
    """Rank of the rigidity matrix from a construction order, without a dense factorization.

    Parameters
    ----------
    formation : Formation
    positions : (n, 2) array or None
    order : sequence of int
        All agents, each once.  Agent ``order[k]`` (``k >= 1``) must share at
        least two edges (either direction, either kind) with the agents before
        it, except ``order[1]`` of a pure formation, which needs one.  With
        exactly two (one) everywhere, ``m == required_rank``: a minimally
        rigid formation built by 0-extensions (a merge order); extra edges
        (redundant formations) are handled exactly, as compatibility conditions.
    rank_tol : float
        A step's block ``D_k`` (its rows restricted to the columns of
        ``order[k]``) has rank 2 iff ``s_2 > rank_tol * s_1``.

    Returns
    -------
    ConstructionRank

    Raises
    ------
    ConstructionOrderError
        ``order`` is not a permutation or a step shares too few edges with the
        agents before it.

    Notes
    -----
    Order the rows by the step of the later endpoint and the columns by
    ``order``.  Rows of step ``k`` touch only agents ``order[0..k]``, so ``R``
    is block lower triangular with diagonal blocks ``D_k`` (``r_k x 2``).

    *Theorem.* With two rows per step, ``rank R = required_rank`` iff every
    2x2 ``D_k`` is nonsingular (``D_1`` of a pure formation is a unit row,
    never zero).

    *Proof.* Solve ``R dp = 0`` step by step.  ``dp_{order[0]}`` is free (2
    parameters); a pure formation's ``D_1`` leaves one more free parameter.
    For a nonsingular ``D_k``, ``dp_{order[k]}`` is determined by the earlier
    ones.  Hence if all ``D_k`` are nonsingular the kernel has dimension at
    most ``t`` = the number of trivial motions, which it contains, so
    ``rank R = 2n - t = required_rank``.  Conversely, let ``D_k`` be the
    *last* singular block and ``w`` its null vector: ``dp = w`` at
    ``order[k]``, 0 at earlier agents, and later agents solved through their
    nonsingular blocks, is a kernel vector vanishing on ``order[0]`` and
    ``order[1]``; no trivial motion other than 0 does that (translations,
    rotation and scaling about ``p_{order[0]}`` all move ``p_{order[1]}`` when
    ``p_{order[1]} != p_{order[0]}``), so the kernel exceeds the trivial
    motions. QED.

    The exact rank, in every case, is computed by the same forward
    substitution: a block of rank 1 adds a free parameter (its null
    direction); the rows of a block beyond its rank add compatibility
    conditions (the least-squares residual of the block's equations, linear
    in the parameters); ``dim ker R`` = parameters minus the rank of the
    conditions (relative tolerance ``rank_tol``, at least absolute
    ``rank_tol``).  Cost ``O(m + n p)`` with ``p`` = parameters (2 or 3 plus
    the number of rank-1 blocks); 2x2 blocks are solved in closed form
    (``s_1 s_2 = |det D_k|``), larger ones by a 2-column SVD.  The
    substitution multiplies by ``D_k^{-1}``, so errors grow with
    ``1 / min_block_ratio``.

    Measured once (2 cores shared with other jobs): 0.1 s for 1,000 agents,
    1 s for 10,000.
    """
    p = _positions(formation, positions)
    n = formation.n
    order = tuple(int(v) for v in order)
    if sorted(order) != list(range(n)):
        raise ConstructionOrderError("order must list every agent exactly once")
    step = [0] * n
    for k, v in enumerate(order):
        step[v] = k
    cls = formation.formation_class
    pure = cls in (DISTANCE_ONLY, BEARING_ONLY)
    rows_of: list[list[int]] = [[] for _ in range(n)]
    for idx, e in enumerate(formation.edges):
        if e.tail == e.head:
            raise ConstructionOrderError(f"edge {formation.edge_key(e)} is a loop")
        rows_of[order[max(step[e.tail], step[e.head])]].append(idx)
    for k, v in enumerate(order[1:], start=1):
        need = 1 if (pure and k == 1) else 2
        if len(rows_of[v]) < need:
            raise ConstructionOrderError(
                f"agent {formation.agents[v].id} (step {k} of the order) shares "
                f"{len(rows_of[v])} edges with earlier agents; the construction order needs "
                f"{need}"
            )
    _, _, vrow = _edge_rows(formation, p)
    tails = [e.tail for e in formation.edges]
    heads = [e.head for e in formation.edges]

    # pass 1: classify blocks -> (kind, data); kind "inv": nonsingular 2x2, data = inverse;
    # "svd": any other block, data = (U, s, Vt) with its numerical rank
    blocks: dict[int, tuple[str, object, int]] = {}
    singular: list[int] = []
    min_ratio = np.inf
    n_rank1 = 0
    for k, v in enumerate(order[1:], start=1):
        idxs = rows_of[v]
        D = np.array([-vrow[i] if tails[i] == v else vrow[i] for i in idxs])
        if len(idxs) == 2:
            det = D[0, 0] * D[1, 1] - D[0, 1] * D[1, 0]
            s1 = float(
                np.sqrt(
                    0.5 * (np.sum(D * D) + np.sqrt(max(np.sum(D * D) ** 2 - 4 * det * det, 0.0)))
                )
            )
            ratio = abs(det) / (s1 * s1) if s1 > 0 else 0.0
            min_ratio = min(min_ratio, ratio)
            if ratio > rank_tol:
                inv = np.array([[D[1, 1], -D[0, 1]], [-D[1, 0], D[0, 0]]]) / det
                blocks[v] = ("inv", inv, 2)
                continue
        U, s, Vt = np.linalg.svd(D)
        rk = 2 if s.size >= 2 and s[1] > rank_tol * s[0] else 1
        if s.size >= 2 and len(idxs) > 2:
            min_ratio = min(min_ratio, float(s[1] / s[0]))
        blocks[v] = ("svd", (U, s, Vt), rk)
        if rk == 1:
            n_rank1 += 1
            if not (pure and k == 1):
                singular.append(v)
    # The gauge: dp at order[0] is 0 (no translation), and a pure formation's rotation or
    # scaling about it is the null direction of D_1 (left out: order[1] gets no parameter
    # there).  Only non-trivial motions flow through the substitution; the trivial ones are
    # added in closed form at the end.  Carrying the translations through it instead lets
    # rounding, amplified by ||D_k^-1|| at every step of a long order, destroy them: the
    # computed kernel lost a translation at 7,000 agents (rank 2n - 1 > 2n - 2).
    n_gauge = 1 if pure and n > 1 and blocks[order[1]][2] == 1 else 0
    n_params = n_rank1 - n_gauge
    A = np.zeros((n, 2, n_params))  # dp_v = A[v] @ theta (gauge-fixed)
    conditions: list[np.ndarray] = []
    nxt = 0
    for k, v in enumerate(order[1:], start=1):
        idxs = rows_of[v]
        rhs = np.empty((len(idxs), n_params))  # D dp_v = rhs @ theta
        for r, idx in enumerate(idxs):
            if tails[idx] == v:
                rhs[r] = -(vrow[idx] @ A[heads[idx]])  # row: -v at v, +v at the head
            else:
                rhs[r] = vrow[idx] @ A[tails[idx]]  # row: -v at the tail, +v at v
        kind, data, rk = blocks[v]
        if kind == "inv":
            A[v] = data @ rhs  # type: ignore[operator]
            continue
        U, s, Vt = data  # type: ignore[misc]
        if rk == 2:
            A[v] = Vt.T @ ((U[:, :2].T @ rhs) / s[:2, None])
            if len(idxs) > 2:
                conditions.append(U[:, 2:].T @ rhs)
        else:
            # minimum-norm particular solution plus a free multiple of the null direction
            # (none for the gauge: a pure formation's first step)
            A[v] = np.outer(Vt[0], U[:, 0] @ rhs / s[0])
            if not (pure and k == 1):
                A[v][:, nxt] += Vt[1]
                nxt += 1
            if len(idxs) > 1:
                conditions.append(U[:, 1:].T @ rhs)
    if conditions and n_params:
        C = np.vstack(conditions)
        _, sc, vct = np.linalg.svd(C, full_matrices=True)
        rc = int(np.sum(sc > rank_tol * max(sc[0], 1.0))) if sc.size else 0
        theta = vct[rc:].T
    else:
        theta = np.eye(n_params)
    T = trivial_basis(p, cls)
    G = A.reshape(2 * n, n_params) @ theta
    norms = np.linalg.norm(G, axis=0)
    G = G[:, norms > 0] / norms[norms > 0]  # unit columns: T's must not look small beside them
    K = _orthonormal_columns(np.hstack([T, G]), 1e-10)
    rank = 2 * n - K.shape[1]
    req = formation.required_rank
    return ConstructionRank(
        order=order,
        rank=rank,
        required_rank=req,
        rigid=rank == req,
        singular_steps=tuple(singular),
        min_block_ratio=float(min_ratio),
        kernel=K,
    )


@dataclass(frozen=True)
class SparseSingularValues:
    """Extreme singular values of the rigidity matrix from a sparse factorization.

    Attributes
    ----------
    sigma_max : float
        Largest singular value (Lanczos on ``R^T R``).
    smallest : tuple of float
        The ``k`` smallest singular values of ``R`` on the complement of the
        trivial motions, descending (the smallest non-zero ones when rigid).
    softest : numpy.ndarray
        Unit vector ``y`` (length ``2n``, orthogonal to the trivial motions)
        of the smallest one.
    recheck : float
        ``| |R y| - s_min | / s_min``: the independent re-check of the estimate.
    vectors : numpy.ndarray
        ``(2n, k)``: orthonormal vectors of ``smallest``, in the same order
        (orthogonal to the trivial motions; the last column is ``softest``).
    bound : bool
        ``smallest`` is one number, an upper bound of the smallest singular value from
        one solve with the gauge-fixed factor, and there are no vectors: Lanczos gave no
        estimate (it failed, or the factor's inverse overflows, :data:`SPARSE_SV_OVERFLOW`).
    """

    sigma_max: float
    smallest: tuple[float, ...]
    softest: np.ndarray
    recheck: float
    vectors: np.ndarray
    bound: bool = False


def sparse_rigidity_matrix(formation: Formation, positions: np.ndarray | None = None):  # type: ignore[no-untyped-def]
    """:func:`rigidity_matrix` as a ``scipy.sparse.csr_matrix`` (4 non-zeros per row, ``O(m)``)."""
    p = _positions(formation, positions)
    n, m = formation.n, formation.m
    if m == 0:
        return sp.csr_matrix((0, 2 * n))
    tails, heads, v = _edge_rows(formation, p)
    rows = np.repeat(np.arange(m), 4)
    cols = np.stack([2 * tails, 2 * tails + 1, 2 * heads, 2 * heads + 1], axis=1).ravel()
    vals = np.stack([-v[:, 0], -v[:, 1], v[:, 0], v[:, 1]], axis=1).ravel()
    return sp.csr_matrix((vals, (rows, cols)), shape=(m, 2 * n))


def sparse_singular_values(
    formation: Formation,
    positions: np.ndarray | None,
    order: Sequence[int],
    *,
    k: int = 3,
) -> SparseSingularValues | None:
    """Largest and ``k`` smallest non-trivial singular values of ``R`` without a dense SVD.

    For a minimally rigid formation with a construction order (each agent
    after the first shares exactly two edges with the agents before it; one
    for ``order[1]`` of a pure formation).  Returns None when the order does
    not fit or the gauge-fixed matrix is exactly singular (not rigid); when ARPACK
    does not converge, the estimate fails its re-check or the factor's inverse
    overflows, only an upper bound of the smallest singular value
    (:func:`_probe_bound`, ``bound=True``), or None if even that says nothing.

    Notes
    -----
    Deleting the columns of the ``t`` coordinates a trivial motion cannot keep
    still (both of ``order[0]``; for pure classes also the coordinate of
    ``order[1]`` its rotation / scaling about ``order[0]`` moves most) leaves a
    square matrix ``M = R P``; with rows sorted by construction step it is
    block lower triangular, so its sparse LU in that order
    (``permc_spec="NATURAL"``, pivot threshold :data:`LU_PIVOT_THRESH`) has
    no fill-in: ``O(m)``.  With ``W = P^T T`` (``T`` the orthonormal trivial
    motions), ``y = (I - T T^T) P x`` maps ``R^{2n-t}`` onto the complement of
    the trivial motions and ``|R y|^2 / |y|^2 = x^T M^T M x / x^T (I - W W^T) x``,
    so the squared singular values of ``R`` on that complement are the
    eigenvalues of the pencil ``(M^T M, I - W W^T)``; the ``k`` smallest come
    from ARPACK in shift-invert mode about 0 (``(M^T M)^{-1} = M^{-1} M^{-T}``,
    two triangular solves per iteration).  ``s_max`` is Lanczos on ``R^T R``.
    The smallest is re-checked as ``|R y| / |y|`` for its own vector and
    dropped unless within :data:`SPARSE_SV_RTOL`.
    """
    from scipy.sparse.linalg import ArpackError, LinearOperator, eigsh, splu

    p = _positions(formation, positions)
    n, m = formation.n, formation.m
    pure = formation.formation_class in (DISTANCE_ONLY, BEARING_ONLY)
    t = 3 if pure else 2
    dim = 2 * n - t
    if n < 3 or m != dim or len(order) != n:
        return None
    order = [int(v) for v in order]
    step = np.empty(n, dtype=int)
    step[order] = np.arange(n)
    R = sparse_rigidity_matrix(formation, p).tocsc()
    tails, heads, _ = _edge_rows(formation, p)
    later = np.where(step[tails] > step[heads], tails, heads)
    counts = np.bincount(step[later], minlength=n)
    need = np.full(n, 2)
    need[0] = 0
    if pure:
        need[1] = 1
    if not np.array_equal(counts, need):
        return None
    a0, a1 = order[0], order[1]
    pinned = [2 * a0, 2 * a0 + 1]
    if pure:
        d = p[a1] - p[a0]
        move = d @ _J.T if formation.formation_class == DISTANCE_ONLY else d
        pinned.append(2 * a1 + int(abs(move[1]) > abs(move[0])))
    colseq = (2 * np.repeat(order, 2) + np.tile([0, 1], n)).astype(int)
    colseq = colseq[~np.isin(colseq, pinned)]
    rowseq = np.argsort(step[later], kind="stable")
    M = R[rowseq][:, colseq].tocsr()
    # within each two-row step, put the row with the larger diagonal product first
    first = 1 if pure else 0  # rows of order[1] of a pure class: one row, one column
    perm = np.arange(m)
    r0 = np.arange(first, m - 1, 2)
    if r0.size:
        c0 = r0
        a = np.asarray(M[r0, c0]).ravel() * np.asarray(M[r0 + 1, c0 + 1]).ravel()
        b = np.asarray(M[r0, c0 + 1]).ravel() * np.asarray(M[r0 + 1, c0]).ravel()
        swap = r0[np.abs(b) > np.abs(a)]
        perm[swap], perm[swap + 1] = swap + 1, swap
    M = M[perm].tocsc()
    try:
        lu = splu(M, permc_spec="NATURAL", diag_pivot_thresh=LU_PIVOT_THRESH)
    except RuntimeError:  # exactly singular: not rigid
        return None
    T = trivial_basis(p, formation.formation_class)
    W = T[colseq]
    Mt = M.T.tocsc()
    Aop = LinearOperator((dim, dim), matvec=lambda x: Mt @ (M @ x), dtype=float)
    Bop = LinearOperator((dim, dim), matvec=lambda x: x - W @ (W.T @ x), dtype=float)
    Ainv = LinearOperator(
        (dim, dim), matvec=lambda x: lu.solve(lu.solve(x, trans="T")), dtype=float
    )
    k = max(1, min(k, dim - 2))
    # ARPACK's own start vector is random per process (the last digits of the values
    # differed between runs): a seeded one makes the output the same bytes every run
    start = np.random.default_rng(ARPACK_SEED)
    v0 = start.standard_normal(dim)
    # A long construction order can make M^-1 overflow (its norm grows with the product
    # of the steps' ||D_k^-1||): then Lanczos has no estimate, but the probe bounds s_min
    with np.errstate(all="ignore"):
        probe = Ainv.matvec(v0)
    size = float(np.linalg.norm(probe)) if np.all(np.isfinite(probe)) else np.inf
    x_norm = float(np.linalg.norm(v0))
    if size > SPARSE_SV_OVERFLOW:
        return _probe_bound(R, W, n, x_norm, SPARSE_SV_OVERFLOW, start)
    try:
        with np.errstate(all="ignore"):  # overflow mid-iteration: caught as non-finite below
            lam, X = eigsh(Aop, k=k, M=Bop, sigma=0.0, OPinv=Ainv, which="LM", v0=v0)
        sigma_max = _sigma_max(R, n, start)
    except (ArpackError, ValueError, RuntimeError):
        return _probe_bound(R, W, n, x_norm, size, start)
    idx = np.argsort(lam)
    lam, X = lam[idx], X[:, idx]
    if not np.all(np.isfinite(lam)) or lam[0] <= 0:
        return _probe_bound(R, W, n, x_norm, size, start)
    s = np.sqrt(lam)
    Y = np.zeros((2 * n, X.shape[1]))
    Y[colseq] = X
    Y -= T @ (T.T @ Y)
    Y, _ = np.linalg.qr(Y)  # B-orthogonal X -> orthonormal Y (triangular mixing only)
    y = Y[:, 0]
    ny = float(np.linalg.norm(y))
    if ny == 0:
        return None
    y = y / ny
    rs = float(np.linalg.norm(R @ y))
    recheck = abs(rs - s[0]) / s[0]
    if recheck > SPARSE_SV_RTOL:
        return _probe_bound(R, W, n, x_norm, size, start)
    return SparseSingularValues(
        sigma_max=sigma_max,
        smallest=tuple(float(x) for x in s[::-1]),
        softest=y,
        recheck=recheck,
        vectors=Y[:, ::-1],
    )


def _sigma_max(R: sp.spmatrix, n: int, start: np.random.Generator) -> float:
    """Largest singular value of ``R`` by Lanczos on ``R^T R`` (seeded start vector)."""
    from scipy.sparse.linalg import LinearOperator, eigsh

    RtR = LinearOperator((2 * n, 2 * n), matvec=lambda x: R.T @ (R @ x), dtype=float)
    top = eigsh(RtR, k=1, which="LA", return_eigenvectors=False, v0=start.standard_normal(2 * n))
    return float(np.sqrt(max(float(top[0]), 0.0)))


def _probe_bound(
    R: sp.spmatrix,
    W: np.ndarray,
    n: int,
    x_norm: float,
    y_norm: float,
    start: np.random.Generator,
) -> SparseSingularValues | None:
    """An upper bound of ``s_min`` from one solve ``y = (M^T M)^-1 x`` (no Lanczos estimate).

    ``lambda_min(M^T M) <= |x| / |y|``, and the pencil's smallest eigenvalue
    ``s_min^2 <= lambda_min(M^T M) / b`` with ``b = 1 - ||W||^2`` the smallest eigenvalue of
    ``I - W W^T`` (take the pencil's Rayleigh quotient at ``M^T M``'s lowest eigenvector).
    Used when Lanczos has no estimate (it fails, or the inverse overflows: ``y_norm`` is then
    :data:`SPARSE_SV_OVERFLOW`, a lower bound of ``|y|``).  None when ``b`` is not positive.
    """
    from scipy.sparse.linalg import ArpackError

    b = 1.0 - float(np.linalg.norm(W, 2)) ** 2 if W.size else 1.0
    if b <= 0.0:
        return None
    try:
        sigma_max = _sigma_max(R, n, start)
    except (ArpackError, ValueError, RuntimeError):
        return None
    bound = float(np.sqrt(x_norm / (y_norm * b))) if y_norm > 0 else np.inf
    return SparseSingularValues(
        sigma_max=sigma_max,
        smallest=(bound,),
        softest=np.zeros(2 * n),
        recheck=0.0,
        vectors=np.zeros((2 * n, 0)),
        bound=True,
    )


# --------------------------------------------------------------------------- verdict
def _nontrivial(K: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Orthonormal basis of the part of span(K) orthogonal to span(T) (T inside span(K))."""
    if K.shape[1] == 0:
        return K
    Kp = K - T @ (T.T @ K)
    U, s, _ = np.linalg.svd(Kp, full_matrices=False)
    return U[:, s > 0.5]


def _shape_dependent(R: np.ndarray, tol: float, block: int = 64) -> list[int]:
    """Greedy pass over the rows in order: indices of rows in the span of earlier rows.

    Block Gram-Schmidt with re-orthogonalization; ``tol`` is an absolute
    distance to the span (rows have norm ``sqrt(2)``).  Cost ``O(m r n)`` flops.
    """
    m, N = R.shape
    Q = np.zeros((N, 0))
    dependent: list[int] = []
    for start in range(0, m, block):
        B = R[start : start + block].copy()
        for _ in range(2):
            B -= (B @ Q) @ Q.T
        new: list[np.ndarray] = []
        for r in range(B.shape[0]):
            x = B[r]
            for _ in range(2):
                for q in new:
                    x = x - (q @ x) * q
            nx = float(np.linalg.norm(x))
            if nx <= tol:
                dependent.append(start + r)
            else:
                new.append(x / nx)
        if new:
            Q = np.hstack([Q, np.array(new).T])
    return dependent


def infinitesimal_rigidity(
    formation: Formation,
    positions: np.ndarray | None = None,
    *,
    rank_tol: float = RANK_TOL,
    motion_tol: float = MOTION_TOL,
    method: Literal["auto", "svd", "construction"] = "auto",
    order: Sequence[int] | None = None,
    max_dense_agents: int = MAX_DENSE_AGENTS,
    generic: GenericRigidity | None = None,
    singular_values: bool = True,
) -> InfinitesimalRigidity:
    """Is the formation infinitesimally rigid at ``positions``?  With motions and diagnosis.

    Parameters
    ----------
    formation : Formation
    positions : (n, 2) array, optional
        The shape; the spec's sketch positions when omitted.
    rank_tol : float
        Relative rank tolerance (default 1e-9): singular value ``s_i`` counts
        iff ``s_i > rank_tol * s_max``.  Every row has norm ``sqrt(2)``, so
        ``sqrt(2) <= s_max <= sqrt(2 * max degree)``.
    motion_tol : float
        Relative speed below which an agent is "fixed" in motion descriptions.
    method : {"auto", "svd", "construction"}
        ``"svd"``: dense singular values of the ``m x 2n`` matrix, ``O(m n^2)``
        time and ``O(m n)`` memory.  ``"construction"``: :func:`construction_rank`
        with ``order`` (each agent sharing at least two edges with the agents
        before it; exact, also with redundant edges), ``O(m)``, plus, for a
        rigid, minimally rigid shape, the sparse estimates of
        :func:`sparse_singular_values` (``O(m)`` per iteration), to which the
        dense method's global test ``s <= rank_tol * s_max`` is applied as
        well, so both methods give one verdict.  ``"auto"``: ``"svd"`` up to
        ``max_dense_agents`` agents, else ``"construction"``.
    order : sequence of int, optional
        Construction order for ``method="construction"``.
    max_dense_agents : int
        Largest ``n`` for which ``"auto"`` uses the SVD (default 2500).
    generic : GenericRigidity, optional
        The formation's :func:`hetform.geometry.pebble.generic_rigidity` when already
        computed (it is not recomputed).
    singular_values : bool
        For ``method="construction"``: also estimate the largest and the three
        smallest non-zero singular values by :func:`sparse_singular_values`
        (rigid, minimally rigid shapes only; ``O(m)`` per Lanczos iteration).

    Returns
    -------
    InfinitesimalRigidity

    Raises
    ------
    ShapeError
        Bad positions, a zero-length edge, or ``n > max_dense_agents`` with no
        ``order`` under ``method="auto"``.

    Notes
    -----
    The SVD verdict recomputes nothing from the generic count, which is
    reported alongside (``generic_rank``) for comparison: ``rank <
    generic_rank`` means the shape is degenerate (non-generic).  The motions
    come from the full SVD's right singular vectors (only computed when the
    shape is not rigid) with the trivial motions projected out.

    Measured once (Python 3.11, numpy 2.4 / OpenBLAS, 2 cores, otherwise idle):
    1,000-agent minimally rigid heterogeneous formation, ``"svd"`` 1.5 s when
    rigid (singular values only) and 2.4 s with one edge removed (full SVD for
    the kernel); ``"construction"`` 0.05 s (0.6 s for 10,000 agents).  On an
    oversubscribed machine the dense SVD can be several times slower.

    Examples
    --------
    >>> from hetform.core.model import make_formation
    >>> f = make_formation([("A", "distance", (0, 0)), ("B", "bearing", (1, 0)),
    ...                     ("C", "bearing", (0, 1))],
    ...                    [("A", "B"), ("B", "A"), ("C", "A")])
    >>> r = infinitesimal_rigidity(f)
    >>> r.rigid, r.rank, r.required_rank
    (False, 3, 4)
    >>> print(r.motions[0].description)
    C can move along (0.00, 1.00) relative to A, B
    """
    p = _positions(formation, positions)
    n = formation.n
    gen = generic if generic is not None else generic_rigidity(formation)
    req = gen.required_rank
    if method == "auto":
        method = "svd" if n <= max_dense_agents else "construction"
        if method == "construction" and order is None:
            raise ShapeError(
                f"{n} agents is above the dense limit of {max_dense_agents} agents: pass a "
                "construction order (order=...) or raise max_dense_agents (SVD cost O(m n^2))"
            )
    if method not in ("svd", "construction"):
        raise ValueError(f"method must be 'auto', 'svd' or 'construction', got {method!r}")
    degenerate = list(local_degeneracies(formation, p, rank_tol=rank_tol))
    T = trivial_motions(formation, p)
    R = None
    singular_values_: tuple[float, ...] = ()
    sigma_max = smallest_nonzero = largest_zero = gap = None
    shape_dependent: tuple[int, ...] = ()
    smallest: tuple[float, ...] = ()
    sv_method = "dense-svd"
    softest: np.ndarray | None = None
    if method == "svd":
        R = rigidity_matrix(formation, p)
        Vt = None
        if not min(R.shape):
            s = np.zeros(0)
        elif gen.rank < req:
            # certainly not rigid (rank <= generic rank): one full SVD gives s and the kernel
            _, s, Vt = np.linalg.svd(R, full_matrices=True)
        else:
            s = np.linalg.svd(R, compute_uv=False)
        sigma_max = float(s[0]) if s.size else 0.0
        rank = int(np.sum(s > rank_tol * sigma_max)) if s.size else 0
        singular_values_ = tuple(float(x) for x in s)
        smallest_nonzero = float(s[rank - 1]) if rank else 0.0
        largest_zero = float(s[rank]) if rank < s.size else 0.0
        gap = smallest_nonzero / largest_zero if largest_zero > 0 else float("inf")
        if rank < req:
            if Vt is None:
                _, _, Vt = np.linalg.svd(R, full_matrices=True)
            K = Vt[rank:].T
        else:
            K = np.zeros((2 * n, 0))
        if rank < gen.rank:
            dep = _shape_dependent(R, rank_tol * max(sigma_max, 1.0))
            redundant = set(gen.redundant)
            shape_dependent = tuple(k for k in dep if k not in redundant)
    else:
        if order is None:
            raise ShapeError("method='construction' needs a construction order (order=...)")
        cr = construction_rank(formation, p, order, rank_tol=rank_tol)
        rank, K = cr.rank, cr.kernel
        if rank < req:
            seen = {(d.agent, d.edges) for d in degenerate}
            for v in cr.singular_steps:
                d = _construction_degeneracy(formation, p, cr.order, v, rank_tol)
                if (d.agent, d.edges) not in seen:
                    degenerate.append(d)
        sv_method = "none"
        est = (
            sparse_singular_values(formation, p, cr.order)
            if singular_values and rank == req and formation.m == req
            else None
        )
        if (
            singular_values
            and rank == req
            and (est is None or est.bound)
            and n <= min(max_dense_agents, SVD_FALLBACK_AGENTS)
        ):
            # Full rank by the blocks, but no Lanczos estimate to apply the global tolerance
            # with (or only a bound: "at least one short"): within the dense limit the SVD
            # gives the exact verdict (the blocks pass one by one while their product can
            # leave s_min at 1e-16 of s_max on long orders)
            return infinitesimal_rigidity(
                formation, p, rank_tol=rank_tol, motion_tol=motion_tol, method="svd", generic=gen
            )
        if est is not None and est.bound and est.smallest[0] <= rank_tol * est.sigma_max:
            # no estimate in double precision, only a bound far below the tolerance: the
            # same verdict the dense SVD gives, by at least one (the motion is unknown)
            sv_method = "sparse-overflow-bound"
            sigma_max = est.sigma_max
            rank = req - 1
            K = T
            smallest = ()
            smallest_nonzero = None
            largest_zero = est.smallest[0]
            gap = None
            softest = None
        elif est is not None and est.bound:
            sv_method = "none"
        elif est is not None:
            sv_method = "sparse-shift-invert"
            sigma_max = est.sigma_max
            smallest = est.smallest
            smallest_nonzero = est.smallest[-1]
            softest = est.softest
            # The blocks are tested one by one (relative to each block); the dense SVD
            # tests sigma_min against rank_tol * sigma_max.  Apply that global test too, so
            # that both methods give one verdict: singular values below it are dropped
            # and their vectors are the (numerical) non-trivial motions.
            low = [i for i, x in enumerate(est.smallest) if x <= rank_tol * est.sigma_max]
            if low and (len(low) < len(est.smallest) or n > max_dense_agents):
                # (with every estimate below the tolerance above the dense limit, the
                # deficiency is at least len(low): reported as such)
                rank = req - len(low)
                K = np.hstack([T, est.vectors[:, low]])
                smallest = tuple(x for x in est.smallest if x > rank_tol * est.sigma_max)
                smallest_nonzero = smallest[-1] if smallest else None
                largest_zero = est.smallest[low[0]]
                gap = smallest_nonzero / largest_zero if smallest_nonzero else None
                softest = None
                sv_method = "sparse-shift-invert-global-tolerance"
            elif low:  # all estimated ones below: the count is unknown, use the dense SVD
                return infinitesimal_rigidity(
                    formation,
                    p,
                    rank_tol=rank_tol,
                    motion_tol=motion_tol,
                    method="svd",
                    generic=gen,
                )
    N = _nontrivial(K, T) if rank < req else np.zeros((2 * n, 0))
    motions = tuple(_motion(formation, p, N[:, c], motion_tol) for c in range(N.shape[1]))
    check = np.hstack([T, N])
    if R is not None:
        residual = float(np.abs(R @ check).max()) if check.size and R.size else 0.0
    else:
        residual = _sparse_residual(formation, p, check)
    return InfinitesimalRigidity(
        formation_class=formation.formation_class,
        rank=rank,
        required_rank=req,
        generic_rank=gen.rank,
        rigid=rank == req,
        method=method,
        rank_tol=rank_tol,
        singular_values=singular_values_,
        sigma_max=sigma_max,
        smallest_nonzero=smallest_nonzero,
        largest_zero=largest_zero,
        gap=gap,
        motions=motions,
        degenerate_agents=tuple(degenerate),
        shape_dependent_edges=shape_dependent,
        kernel_residual=residual,
        smallest_singular_values=smallest
        if method != "svd"
        else tuple(singular_values_[max(rank - 3, 0) : rank]),
        singular_value_method=sv_method,
        softest_motion=softest,
    )


def _sparse_residual(formation: Formation, p: np.ndarray, X: np.ndarray) -> float:
    """``max |R X|`` without forming R (one row per edge, ``O(m)`` per column)."""
    if formation.m == 0 or X.size == 0:
        return 0.0
    tails, heads, v = _edge_rows(formation, p)
    Xr = X.reshape(formation.n, 2, -1)
    dz = Xr[heads] - Xr[tails]  # (m, 2, c)
    return float(np.abs(np.einsum("mk,mkc->mc", v, dz)).max())


def _construction_degeneracy(
    formation: Formation, p: np.ndarray, order: Sequence[int], v: int, rank_tol: float
) -> DegenerateAgent:
    pos = {a: k for k, a in enumerate(order)}
    edges = tuple(
        k
        for k, e in enumerate(formation.edges)
        if v in (e.tail, e.head) and pos[e.head if e.tail == v else e.tail] < pos[v]
    )
    _, _, vrow = _edge_rows(formation, p)
    null = _block_null(_local_block(formation, vrow, edges, v), rank_tol)
    null = np.array([1.0, 0.0]) if null is None else null
    name = formation.agents[v].id
    return DegenerateAgent(
        agent=v,
        edges=edges,
        scope="construction",
        direction=(float(null[0]), float(null[1])),
        message=f"{name}: {_edges_phrase(formation, edges)} at the target shape, so their rows "
        f"are parallel: {name} is not fixed along {_fmt(null)} by its edges to the agents "
        "before it in the construction order",
    )
