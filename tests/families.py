"""Formation families for differential and invariance tests, independent of hetform.analyses.generate.

Every generator returns a :class:`hetform.core.model.Formation` built with
:func:`hetform.core.model.make_formation`, with positions for every agent; unless a
docstring says otherwise the constraints are derived from the positions (the
sketch satisfies every constraint exactly, up to rounding).  Nothing here calls
:mod:`hetform.analyses.generate` (``grow``): these formations are built from first
principles so that hetform's answers on them can be compared with references.

Agent ids are ``"A0", "A1", ...`` in creation order (``transform`` keeps ids
and reorders agents).  Each generator is deterministic in ``(n, seed, options)``.

What is known by construction (used by the tests as *independent* expectations):

* :func:`merge_cases` and :func:`unilateral_chain`: every step adds one agent
  with two edges to distinct placed agents (a 0-extension), on top of the
  core pair ``A0 -> A1`` (distance) + ``A1 -> A0`` (bearing).  Hence
  heterogeneous, ``m = 2n - 2``, generically minimally rigid, every
  out-degree <= 2 (persistent), the given ``merge`` order valid.
* :func:`henneberg2`: ``m = 2n - 3`` edges, Laman (every subset ``F`` spans
  ``|F| <= 2|V(F)| - 3``), out-degrees <= 2; pure classes are generically
  minimally rigid, a mixed one has exactly one generic DOF.
* :func:`random_geometric`: nothing beyond sizes; some are rigid, some not,
  some have redundant edges.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from hetform.core.model import BEARING, DISTANCE, Formation, make_formation

__all__ = [
    "SEEDS",
    "GEOMETRIES",
    "henneberg2",
    "merge_cases",
    "random_geometric",
    "transform",
    "unilateral_chain",
]

#: Geometries accepted by :func:`merge_cases`.
GEOMETRIES = ("uniform", "clustered", "chain", "wide-scale", "near-collinear", "special")

#: Fixed seeds per family used by the tests (``merge_cases`` seeds are used with every geometry).
SEEDS: dict[str, list[int]] = {
    "random_geometric": [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11],
    "merge_cases": [0, 1, 2, 3, 4, 5, 6, 7],
    "henneberg2": [0, 1, 2, 3, 4, 5, 6, 7],
    "unilateral_chain": [0, 1, 2, 3],
}


def _ids(n: int) -> list[str]:
    return [f"A{i}" for i in range(n)]


def _sensing(rng: np.random.Generator, kind: str, n: int) -> list[str]:
    if kind == "distance":
        return [DISTANCE] * n
    if kind == "bearing":
        return [BEARING] * n
    if kind == "mixed":
        return [DISTANCE if rng.random() < 0.5 else BEARING for _ in range(n)]
    raise ValueError(f"kind must be 'mixed', 'distance' or 'bearing', not {kind!r}")


def _build(
    name: str,
    sensing: Sequence[str],
    pos: np.ndarray,
    edges: Sequence[tuple[int, int]],
    *,
    merge: Sequence[Sequence[int]] | None = None,
    gain: float | None = None,
) -> Formation:
    ids = _ids(len(sensing))
    agents = [(ids[i], sensing[i], (float(pos[i, 0]), float(pos[i, 1]))) for i in range(len(ids))]
    es = [(ids[a], ids[b], None, gain) for a, b in edges]
    mg = None if merge is None else [[ids[v] for v in step] for step in merge]
    return make_formation(agents, es, name=name, merge=mg)


# ----------------------------------------------------------------- random geometric
def random_geometric(
    n: int,
    seed: int,
    *,
    kind: str = "mixed",
    density: float = 3.0,
    reciprocal: float = 0.2,
) -> Formation:
    """Random points with directed edges to near neighbours (not built by merges).

    ``n >= 2`` points uniform in a square of side ``sqrt(n) * 3`` (about one point
    per 9 unit areas).  Each agent ``i`` draws an out-degree ``1 + Poisson(density
    - 1)`` (capped at ``n - 1``; ``density`` is the mean out-degree before the
    reciprocal edges) and points its edges at that many of its ``deg + 2``
    nearest neighbours (chosen at random among them).  Then, for each edge
    ``i -> j`` with probability ``reciprocal``, the reverse edge ``j -> i`` is
    added (if not already present).  Duplicate directed edges never occur.
    ``kind``: ``"mixed"`` (each agent distance or bearing with probability
    1/2), ``"distance"`` or ``"bearing"`` (all agents alike).

    Known by construction: only the sizes (``m`` between ``n`` and
    ``n (n - 1)``); rigidity, redundancy and persistence vary: at the default
    density about as many edges as the required rank, so some are rigid, some
    not, and most have some redundant edges (a reciprocal pair of the same
    kind is always a redundant pair: both rows are the same line).
    Positions are generic with probability 1.
    """
    if n < 2:
        raise ValueError("n >= 2")
    rng = np.random.default_rng([seed, n, 101, ("mixed", "distance", "bearing").index(kind)])
    sensing = _sensing(rng, kind, n)
    side = math.sqrt(n) * 3.0
    pos = rng.uniform(0.0, side, size=(n, 2))
    d2 = ((pos[:, None, :] - pos[None, :, :]) ** 2).sum(-1)
    np.fill_diagonal(d2, np.inf)
    near = np.argsort(d2, axis=1)
    edges: list[tuple[int, int]] = []
    have: set[tuple[int, int]] = set()
    for i in range(n):
        deg = min(n - 1, 1 + int(rng.poisson(max(density - 1.0, 0.0))))
        pool = near[i, : min(n - 1, deg + 2)]
        for j in rng.choice(pool, size=deg, replace=False):
            e = (i, int(j))
            if e not in have:
                have.add(e)
                edges.append(e)
    for i, j in list(edges):
        if rng.random() < reciprocal and (j, i) not in have:
            have.add((j, i))
            edges.append((j, i))
    return _build(f"random-geometric-{kind}-{n}-{seed}", sensing, pos, edges)


# ----------------------------------------------------------------- merge cases
def _rot(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def merge_cases(n: int, seed: int, *, geometry: str = "uniform") -> Formation:
    """A heterogeneous formation grown by the paper's merge cases, with its ``merge`` order.

    Core: ``A0`` (distance) and ``A1`` (bearing), edges ``A0 -> A1`` and
    ``A1 -> A0``.  Then each agent ``v`` joins either *unilaterally* (two
    out-edges ``v -> a``, ``v -> b`` to distinct placed agents) or, with
    probability 0.35, by *interconnection* (one out-edge ``v -> a`` and one
    edge ``w -> v`` from a placed agent ``w != a`` with out-degree < 2, a leader
    or co-leader; one always exists since the DOF add up to 2).  Sensing is
    random per joining agent.  ``merge = [[A0, A1], [A2], [A3], ...]``.

    ``geometry``:

    * ``"uniform"``: every agent uniform in a square of side ``3 sqrt(n) + 5``.
    * ``"clustered"``: agents in a few tight Gaussian clusters (sigma 0.2)
      about centres 20 apart; neighbours from anywhere.
    * ``"chain"``: a long thin chain: ``x`` grows by about 1 per agent, ``|y| <= 0.5``;
      neighbours among the last 4 agents.
    * ``"wide-scale"``: coordinates of magnitude ``10**U(-3, 6)`` with random
      signs (edges from about 1e-3 to 1e6 long).
    * ``"near-collinear"``: otherwise uniform, but up to 3 joining agents (each step
      with probability 0.3) are placed near the line through their two
      neighbours (off it by ``10**U(-7, -3)`` of their distance), or near the
      circle where their two edges are perpendicular when the two kinds differ
      (a near tangency): that step's 2x2 block has ``s2/s1`` about that small
      (``design["special_steps"]`` lists them).
    * ``"special"``: with probability 1/2 per step the joining agent is put at
      an *exact* special position: collinear with its two neighbours when both
      of its edges have the same kind (two rows along one line), or, for an
      interconnection with edges of two kinds, at the point where its
      distance edge and bearing edge are perpendicular (tangency: a distance
      row ``g`` and a bearing row ``J g'`` are parallel).  The whole shape is
      then rotated by a random angle and shifted, so the coordinates are not
      round; "exact" means up to floating-point rounding (~1e-16 relative).
      Such a shape is *not* infinitesimally rigid (rank deficit >= 1 per
      special step) though generically rigid.

    Known by construction (every geometry): ``m = 2n - 2``, heterogeneous,
    generically minimally rigid, max out-degree 2 (persistent), the merge order
    valid (each prefix generically rigid).  Infinitesimally rigid at the
    sketch, in exact arithmetic, with probability 1 for ``uniform``/``clustered``/
    ``chain``/``wide-scale``/``near-collinear`` (numerically the smallest singular
    value can be tiny: ``chain`` decays exponentially with ``n``, below 1e-12 s_max
    from about 100 agents; ``wide-scale`` and ``near-collinear`` compound small blocks),
    and not at all for ``special`` when a special step occurred
    (``Formation.design["special_steps"]`` lists the agents placed specially).
    """
    if geometry not in GEOMETRIES:
        raise ValueError(f"geometry must be one of {GEOMETRIES}, not {geometry!r}")
    if n < 2:
        raise ValueError("n >= 2")
    rng = np.random.default_rng([seed, n, 202, GEOMETRIES.index(geometry)])
    sensing = [DISTANCE, BEARING] + _sensing(rng, "mixed", n - 2)
    pos = np.zeros((n, 2))
    side = 3.0 * math.sqrt(n) + 5.0
    centres = rng.uniform(0.0, 20.0 * max(1.0, math.sqrt(n / 10.0)), size=(max(2, n // 8), 2))

    def draw_point(v: int) -> np.ndarray:
        if geometry == "clustered":
            return centres[rng.integers(len(centres))] + rng.normal(0.0, 0.2, 2)
        if geometry == "chain":
            return np.array([v + rng.uniform(-0.3, 0.3), rng.uniform(-0.5, 0.5)])
        if geometry == "wide-scale":
            return rng.choice([-1.0, 1.0], 2) * 10.0 ** rng.uniform(-3.0, 6.0, 2)
        return rng.uniform(0.0, side, 2)

    pos[0] = draw_point(0)
    while True:
        pos[1] = draw_point(1)
        if np.hypot(*(pos[1] - pos[0])) > 0:
            break
    out = [1, 1] + [0] * (n - 2)
    edges: list[tuple[int, int]] = [(0, 1), (1, 0)]
    special: list[int] = []
    for v in range(2, n):
        pool = list(range(max(0, v - 4), v)) if geometry == "chain" else list(range(v))
        inter = rng.random() < 0.35
        a = int(rng.choice(pool))
        if inter:
            free = [w for w in range(v) if out[w] < 2 and w != a]
            if not free:
                inter = False
        if inter:
            w = int(rng.choice(free))
            other, new = w, [(v, a), (w, v)]
            kinds = (sensing[v], sensing[w])
        else:
            rest = [b for b in pool if b != a] or [b for b in range(v) if b != a]
            other = int(rng.choice(rest))
            new = [(v, a), (v, other)]
            kinds = (sensing[v], sensing[v])
        pa, pb = pos[a], pos[other]
        ab = pb - pa
        L = float(np.hypot(*ab))
        if geometry == "special" and rng.random() < 0.5 and L > 0:
            if kinds[0] == kinds[1]:
                # exactly collinear with a and b: on the line through them, beyond either end
                # or between them (never on an end point)
                t = float(
                    rng.choice(
                        [rng.uniform(-1.5, -0.2), rng.uniform(0.2, 0.8), rng.uniform(1.2, 2.5)]
                    )
                )
                p = pa + t * ab
            else:
                # angle at v between v->a and v->b exactly 90 degrees: Thales circle on ab
                phi = rng.uniform(0.3, math.pi - 0.3) * rng.choice([-1.0, 1.0])
                mid = (pa + pb) / 2
                p = mid + _rot(phi) @ (pa - mid)
            special.append(v)
        elif geometry == "near-collinear" and L > 0 and len(special) < 3 and rng.random() < 0.3:
            eps = 10.0 ** rng.uniform(-7.0, -3.0) * rng.choice([-1.0, 1.0])
            special.append(v)
            normal = np.array([-ab[1], ab[0]])
            if kinds[0] == kinds[1]:
                t = float(
                    rng.choice(
                        [rng.uniform(-1.5, -0.2), rng.uniform(0.2, 0.8), rng.uniform(1.2, 2.5)]
                    )
                )
                p = pa + t * ab + eps * normal
            else:
                phi = rng.uniform(0.3, math.pi - 0.3) * rng.choice([-1.0, 1.0])
                mid = (pa + pb) / 2
                p = mid + (1.0 + eps) * (_rot(phi) @ (pa - mid))
        else:
            for _ in range(100):
                p = draw_point(v)
                if min(np.hypot(*(p - pa)), np.hypot(*(p - pb))) > 0:
                    break
        pos[v] = p
        edges += new
        out[new[0][0]] += 1
        out[new[1][0]] += 1
    if geometry == "special":
        pos = pos @ _rot(rng.uniform(0.0, 2 * math.pi)).T + rng.uniform(-50.0, 50.0, 2)
    merge = [[0, 1]] + [[v] for v in range(2, n)]
    f = _build(f"merge-cases-{geometry}-{n}-{seed}", sensing, pos, edges, merge=merge)
    f.design["special_steps"] = [f"A{v}" for v in special]
    f.design["geometry"] = geometry
    return f


# ----------------------------------------------------------------- Henneberg II
def henneberg2(n: int, seed: int, *, kind: str = "distance") -> Formation:
    """Henneberg type-II (edge-split) construction from a directed triangle.

    Start: agents 0, 1, 2 with edges ``0 -> 1``, ``1 -> 2``, ``2 -> 0``.  Step
    (agent ``w``): pick an existing edge ``u -> v`` at random, remove it, and add
    ``u -> w``, ``w -> v`` and ``w -> x`` for a random third agent
    ``x`` not in ``{u, v}`` (so every out-degree stays as it was and ``w`` gets
    2: max out-degree <= 2).  Positions uniform in a square of side
    ``3 sqrt(n) + 5``; constraints derived from them.  ``kind``: ``"distance"``,
    ``"bearing"`` or ``"mixed"`` (random sensing per agent).

    Known by construction: ``m = 2n - 3`` and the graph is Laman (edge splits
    preserve Laman-ness).  Hence ``distance`` and ``bearing`` (the parallel
    drawing matroid has the same (2,3) count) are generically minimally
    rigid; ``mixed`` with both kinds present has generic rank exactly
    ``2n - 3``, one short of ``2n - 2``: not rigid, one DOF, no redundant edge.
    Most agents end with 3 or more edges, so peeling finds no 0-extension
    order and hetform's global pebble game is exercised.
    """
    if n < 3:
        raise ValueError("n >= 3")
    rng = np.random.default_rng([seed, n, 303])
    sensing = _sensing(rng, kind, n)
    if kind == "mixed" and len(set(sensing)) == 1:
        sensing[int(rng.integers(n))] = BEARING if sensing[0] == DISTANCE else DISTANCE
    side = 3.0 * math.sqrt(n) + 5.0
    pos = rng.uniform(0.0, side, size=(n, 2))
    edges: list[tuple[int, int]] = [(0, 1), (1, 2), (2, 0)]
    for w in range(3, n):
        k = int(rng.integers(len(edges)))
        u, v = edges[k]
        edges[k] = edges[-1]
        edges.pop()
        x = int(rng.choice([y for y in range(w) if y not in (u, v)]))
        edges += [(u, w), (w, v), (w, x)]
    return _build(f"henneberg2-{kind}-{n}-{seed}", sensing, pos, edges)


# ----------------------------------------------------------------- unilateral chain
MIN_SIN = 0.3
WINDOW = 30


def unilateral_chain(n: int, seed: int) -> Formation:
    """A formation grown strictly by unilateral merges (paper case C1), O(n).

    Core ``A0`` (distance) at the origin, ``A1`` (bearing) at distance 4 in a
    random direction; ``A0 -> A1``, ``A1 -> A0``.  Each next agent ``v``: an
    anchor among the last :data:`WINDOW` (30) agents, a random offset of length
    ``U(0.5, 6)`` from it, two out-edges to two distinct agents among the last
    30 (``v -> a``, ``v -> b``), redrawn until ``|sin|`` of the angle between
    ``p_a - p_v`` and ``p_b - p_v`` exceeds :data:`MIN_SIN` (0.3).  Sensing random
    (1/2), every gain 1.0, ``merge = [[A0, A1], [A2], ...]``.  Works up to 50,000
    agents in a few seconds (pure-Python scalar arithmetic, one pass).

    Known by construction: heterogeneous, ``m = 2n - 2``, generically minimally
    rigid, persistent (out-degree 2 except the core's 1 and 1: two co-leaders
    ``A0``, ``A1``), and infinitesimally rigid at the sketch *in exact
    arithmetic*: with rows sorted by step the rigidity matrix is block lower
    triangular and each 2x2 block has unit rows with ``|sin| > 0.3`` between
    them (``|det| > 0.3``, condition ``s2/s1 >= 0.3 / (1 + 0.954) > 0.15``).
    Numerically, though, the smallest singular value decays exponentially with
    the length of the chain (dense SVD, seed 0: 6e-4 s_max at 100 agents,
    7e-5 at 200, 9e-7 at 400, 2e-13 at 800, 1e-16 at 1,200), so above about
    600 agents a 1e-9 relative rank test calls the sketch degenerate.  The
    closed loop at gains 1 is block triangular too: spectral abscissa
    ``max(-1, max_v -(1 - |cos angle_v|)) <= -(1 - sqrt(0.91))``.  The sketch
    satisfies every constraint, and so is a realization.
    """
    if n < 2:
        raise ValueError("n >= 2")
    rng = np.random.default_rng([seed, n, 404])
    sensing = [DISTANCE, BEARING] + [
        DISTANCE if s else BEARING for s in (rng.random(max(0, n - 2)) < 0.5)
    ]
    xs = [0.0] * n
    ys = [0.0] * n
    th = float(rng.uniform(0.0, 2 * math.pi))
    xs[1], ys[1] = 4.0 * math.cos(th), 4.0 * math.sin(th)
    edges: list[tuple[int, int]] = [(0, 1), (1, 0)]
    batch = 4096
    buf = rng.random((batch, 5))
    used = 0
    for v in range(2, n):
        lo = max(0, v - WINDOW)
        span = v - lo
        while True:
            if used == batch:
                buf = rng.random((batch, 5))
                used = 0
            r0, r1, r2, r3, r4 = buf[used]
            used += 1
            anchor = lo + int(r0 * span)
            ang = 2 * math.pi * r1
            rad = 0.5 + 5.5 * r2
            px = xs[anchor] + rad * math.cos(ang)
            py = ys[anchor] + rad * math.sin(ang)
            a = lo + int(r3 * span)
            b = lo + int(r4 * (span - 1))
            if span < 2:
                continue
            if b >= a:
                b += 1
            ax, ay = xs[a] - px, ys[a] - py
            bx, by = xs[b] - px, ys[b] - py
            la, lb = math.hypot(ax, ay), math.hypot(bx, by)
            if la == 0.0 or lb == 0.0:
                continue
            if abs(ax * by - ay * bx) / (la * lb) > MIN_SIN:
                break
        xs[v], ys[v] = px, py
        edges.append((v, a))
        edges.append((v, b))
    pos = np.column_stack([xs, ys])
    merge = [[0, 1]] + [[v] for v in range(2, n)]
    return _build(f"unilateral-chain-{n}-{seed}", sensing, pos, edges, merge=merge, gain=1.0)


# ----------------------------------------------------------------- transform
def transform(
    f: Formation,
    *,
    angle: float,
    scale: float,
    shift: tuple[float, float],
    perm: list[int] | None,
) -> Formation:
    """A rotated (``angle``, radians), scaled (``scale > 0``), shifted and relabelled copy.

    New positions ``p' = scale * R(angle) p + shift``.  ``perm``: the agent at new
    index ``k`` is old agent ``perm[k]`` (None: the same order); ids, sensing, gains
    and edge order are kept, edges re-indexed, the merge order mapped by id.
    Derived constraints are re-derived from the new positions; explicit ones are
    transformed consistently (distance times ``scale``, bearing rotated by
    ``angle``), so every verdict of hetform must be invariant.
    """
    if not scale > 0:
        raise ValueError("scale must be positive")
    n = f.n
    perm = list(range(n)) if perm is None else [int(k) for k in perm]
    if sorted(perm) != list(range(n)):
        raise ValueError("perm must be a permutation of range(n)")
    sk = f.sketch()
    if sk is None:
        raise ValueError("transform needs positions")
    Rm = _rot(angle)
    newpos = scale * (sk @ Rm.T) + np.asarray(shift, dtype=float)
    agents = [(f.agents[o].id, f.agents[o].sensing, tuple(newpos[o])) for o in perm]
    edges = []
    for e in f.edges:
        a, b = f.agents[e.tail].id, f.agents[e.head].id
        if e.derived:
            value: object = None
        elif e.kind == DISTANCE:
            assert e.distance is not None
            value = e.distance * scale
        else:
            assert e.bearing is not None
            value = tuple(Rm @ np.asarray(e.bearing))
        edges.append((a, b, value, e.gain))
    merge = None
    if f.merge is not None:
        merge = [[f.agents[v].id for v in step] for step in f.merge]
    g = make_formation(agents, edges, name=f.name + "-transformed", merge=merge)
    g.design.update(f.design)
    return g
