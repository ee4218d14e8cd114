"""The rigidity matrix at a shape: the checks of a shape, its edge rows, dense and sparse.

One row per edge, built from unit vectors: ``g_ij`` for a distance edge, ``J g_ij``
(``g_ij`` turned by +90 degrees) for a bearing edge.  :mod:`hetform.geometry.rigidity`
explains the rows and how they relate to the paper's Jacobian of ``F_DB``.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from hetform.core.errors import HetformError
from hetform.core.model import BEARING, Formation

__all__ = [
    "RANK_TOL",
    "ROT90",
    "ShapeError",
    "edge_rows",
    "rigidity_matrix",
    "shape_positions",
    "sparse_rigidity_matrix",
]

#: Default relative rank tolerance: singular value ``s`` counts iff ``s > RANK_TOL * s_max``.
RANK_TOL = 1e-9

#: Rotation by +90 degrees (``J``): ``v @ ROT90.T`` turns the rows ``v`` of an array.
ROT90 = np.array([[0.0, -1.0], [1.0, 0.0]])


class ShapeError(HetformError, ValueError):
    """A shape cannot be analysed: wrong array shape, non-finite entries or a zero-length edge."""


def shape_positions(formation: Formation, positions: np.ndarray | None) -> np.ndarray:
    """``positions`` as a checked ``(n, 2)`` float array (the spec's sketch when None).

    Raises ShapeError for a non-planar formation, a missing sketch, a wrong shape or
    non-finite entries.
    """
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


def edge_rows(formation: Formation, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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
    v[bearing] = v[bearing] @ ROT90.T
    return tails, heads, v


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
    p = shape_positions(formation, positions)
    n, m = formation.n, formation.m
    R = np.zeros((m, 2 * n))
    if m == 0:
        return R
    tails, heads, v = edge_rows(formation, p)
    rows = np.arange(m)
    R[rows, 2 * tails] = -v[:, 0]
    R[rows, 2 * tails + 1] = -v[:, 1]
    R[rows, 2 * heads] = v[:, 0]
    R[rows, 2 * heads + 1] = v[:, 1]
    return R


def sparse_rigidity_matrix(formation: Formation, positions: np.ndarray | None = None):  # type: ignore[no-untyped-def]
    """:func:`rigidity_matrix` as a ``scipy.sparse.csr_matrix`` (4 non-zeros per row, ``O(m)``)."""
    p = shape_positions(formation, positions)
    n, m = formation.n, formation.m
    if m == 0:
        return sp.csr_matrix((0, 2 * n))
    tails, heads, v = edge_rows(formation, p)
    rows = np.repeat(np.arange(m), 4)
    cols = np.stack([2 * tails, 2 * tails + 1, 2 * heads, 2 * heads + 1], axis=1).ravel()
    vals = np.stack([-v[:, 0], -v[:, 1], v[:, 0], v[:, 1]], axis=1).ravel()
    return sp.csr_matrix((vals, (rows, cols)), shape=(m, 2 * n))
