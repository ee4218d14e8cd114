"""Builders shared by the dynamics tests (and the synthesis tests' quasi-triangular matrices).

Random minimally rigid formations realized at their sketch, the two-agent core, the
hand-derived 2 x 2 blocks of the Jacobian, spectrum matching, and stable upper
quasi-triangular matrices with 2 x 2 blocks where a solver would cut them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy.optimize import linear_sum_assignment

from hetform.core.model import BEARING_ONLY, DISTANCE_ONLY, HETEROGENEOUS, make_formation

CLASSES = [HETEROGENEOUS, DISTANCE_ONLY, BEARING_ONLY]

# Relative tolerance when matching two computed spectra (semisimple eigenvalues
# of moderately non-normal matrices).
SPEC_RTOL = 1e-7


def _well_placed(rng, placed, a, b, lo=0.35):
    """A random point seeing ``placed[a]``, ``placed[b]`` at angles with |sin| >= lo."""
    while True:
        q = rng.uniform(-6, 6, size=2)
        u, v = placed[a] - q, placed[b] - q
        ru, rv = np.linalg.norm(u), np.linalg.norm(v)
        if min(ru, rv) < 1.0:
            continue
        if abs(u[0] * v[1] - u[1] * v[0]) / (ru * rv) >= lo:
            if all(np.linalg.norm(q - p) > 1.0 for p in placed):
                return q


def random_rigid(rng, n, cls=HETEROGENEOUS, *, drop_edge=False, extra_edges=0):
    """Random minimally rigid formation of class ``cls``, realized at its sketch.

    Core: heterogeneous A(distance)->B, B(bearing)->A; pure classes A->B only.
    Then every new agent gets two out-edges to distinct earlier agents (directed
    Henneberg vertex addition).  Constraints are derived from the positions, so
    the sketch is an equilibrium.  ``drop_edge`` removes one out-edge of the last
    agent (non-rigid); ``extra_edges`` adds random redundant edges (cycles).
    """
    if cls == HETEROGENEOUS:
        kinds = ["distance", "bearing"]
    elif cls == DISTANCE_ONLY:
        kinds = ["distance", "distance"]
    else:
        kinds = ["bearing", "bearing"]
    pos = [np.zeros(2), rng.uniform(2, 4) * np.array([np.cos(t := rng.uniform(0, 6.3)), np.sin(t)])]
    edges = [(0, 1)]
    if cls == HETEROGENEOUS:
        edges.append((1, 0))
    for c in range(2, n):
        a, b = rng.choice(c, size=2, replace=False)
        pos.append(_well_placed(rng, pos, a, b))
        if cls == HETEROGENEOUS:
            kinds.append(str(rng.choice(["distance", "bearing"])))
        else:
            kinds.append(kinds[0])
        edges += [(c, int(a)), (c, int(b))]
    if drop_edge:
        edges.pop()
    have = set(edges)
    tries = 0
    while extra_edges and tries < 1000:
        tries += 1
        i, j = (int(x) for x in rng.choice(n, size=2, replace=False))
        if (i, j) not in have:
            have.add((i, j))
            edges.append((i, j))
            extra_edges -= 1
    names = [f"a{i}" for i in range(n)]
    gains = rng.uniform(0.5, 3.0, size=len(edges))
    f = make_formation(
        [(names[i], kinds[i], tuple(pos[i])) for i in range(n)],
        [(names[i], names[j], None, float(k)) for (i, j), k in zip(edges, gains, strict=True)],
    )
    assert f.formation_class == cls
    return f


def spectral_distance(a, b):
    """Largest distance in the best one-to-one matching of two spectra."""
    a, b = np.asarray(a, complex), np.asarray(b, complex)
    assert a.shape == b.shape
    if a.size == 0:
        return 0.0
    cost = np.abs(a[:, None] - b[None, :])
    r, c = linear_sum_assignment(cost)
    return float(cost[r, c].max())


def block(kind, k, g):
    """d u_i / d z at the target, by hand: k g g^T (distance), k (I - g g^T) (bearing)."""
    g = np.asarray(g, float) / np.linalg.norm(g)
    gg = np.outer(g, g)
    return k * gg if kind == "distance" else k * (np.eye(2) - gg)


def two_agent_core(d=2.0, theta=0.7, k1=1.3, k2=2.9):
    pB = d * np.array([np.cos(theta), np.sin(theta)])
    return make_formation(
        [("A", "distance", (0.0, 0.0)), ("B", "bearing", tuple(pB))],
        [("A", "B", None, k1), ("B", "A", None, k2)],
    )


def _quasi_triangular(rng: np.random.Generator, n: int, pairs: Sequence[int]) -> np.ndarray:
    """An upper quasi-triangular, stable ``T`` with 2 x 2 blocks (complex pairs) at rows ``pairs``."""
    T = np.triu(rng.normal(size=(n, n)) / math.sqrt(n), 1) * 3.0
    T[np.diag_indices(n)] = rng.uniform(-4.0, -0.5, n)
    for i in pairs:
        a, w = -rng.uniform(0.5, 3.0), rng.uniform(0.5, 5.0)
        T[i : i + 2, i : i + 2] = [[a, w], [-w * rng.uniform(0.3, 2.0), a]]
    return T
