"""Target shape: the configurations that satisfy every constraint (realizations).

A formation built by adding one agent with two constraints at a time has its
realizations computed exactly and cheaply: each added agent lies on the
intersection of two curves through already placed agents -- a circle
(distance constraint, whichever agent controls it) or an open ray (bearing
constraint) -- so it has 0, 1 or 2 candidate positions.  Every other
constraint between placed agents is checked, never averaged.  Realizations are
enumerated depth-first over the candidates, up to ``max_realizations``.  When
no such construction exists, a multi-start nonlinear least-squares search
(:func:`scipy.optimize.least_squares`) is used instead, and the result says so:
it finds realizations but cannot promise to find all of them.

Realizations are counted up to the class's trivial motions: translations,
plus rotation and reflection for distance-only formations, plus scaling for
bearing-only ones.  The one nearest to the sketch positions (after the best
trivial motion) is selected.

Complexity: the construction order is found in O(n + m); each enumerated
realization costs O(n + m) (agents that would coincide are found with a hash
grid, O(1) per candidate), and at most ``max(2, ENUMERATION_WORK // n)``
realizations are enumerated, so the enumeration is O(n + m) in all, and it stops
after :func:`placement_budget` placements (branches that fail late would otherwise
make it exponential: a formation with no realization); the
least-squares fallback (analytic Jacobian: dense up to 100 agents, sparse with
LSMR above) costs at most ``LSQ_MAX_NFEV`` iterations per start, each O(m n)
dense or O(m) per LSMR iteration sparse, with ``max(2, LSQ_WORK // n)`` starts
(at most 16).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from itertools import combinations

import numpy as np
import scipy.sparse
from scipy.optimize import least_squares

from hetform.core.model import (
    BEARING,
    BEARING_ONLY,
    DISTANCE,
    DISTANCE_ONLY,
    Edge,
    Finding,
    Formation,
    Loc,
    finding_at,
)

#: Relative tolerance on a realized constraint: a distance is met when
#: ``| |z| - d* | <= CONSTRAINT_TOL * d*``; a bearing when ``|g - g*| <= CONSTRAINT_TOL``.
CONSTRAINT_TOL = 1e-6
#: A sketch is *exact* when it satisfies every constraint to rounding: edge ``(i, j)``'s error
#: (relative for distances, absolute for unit bearings) at most
#: ``EXACT_ULPS * eps * (1 + (|p_i| + |p_j|) / |p_j - p_i|)`` -- the rounding of the positions
#: themselves, seen through the edge.  An exact sketch is a realization: the construction
#: snaps to it and it is the target shape (the rank is taken there, not at a recomputed
#: point a rounding error away: docs/theory.md, "Exact special positions").
EXACT_ULPS = 64.0
#: Two roots of an intersection closer than this (relative to the scale of the problem,
#: squared: a discriminant within ``DOUBLE_ROOT_ULPS * eps * scale^2`` of 0) are one double
#: root (a tangency): the discriminant of an exact tangency is rounding noise, and its
#: square root (~1e-8 scale) must not split one point into two.
DOUBLE_ROOT_ULPS = 64.0
#: Most realizations enumerated; more are reported as "at least this many".
MAX_REALIZATIONS = 256
#: Sketch deviation (max over agents, relative to the shape's diameter) above
#: which a warning says the drawn positions are far from the realized shape.
SKETCH_TOL = 0.05
#: Two realizations are "nearly equally close" to the sketch when the second
#: nearest is less than this many times as far from it as the nearest.
AMBIGUITY_RATIO = 2.0
#: Starts of the least-squares fallback (sketch first when given, then seeded random).
LSQ_STARTS = 16
#: Residual evaluations per least-squares start (each with one analytic Jacobian).
LSQ_MAX_NFEV = 200
#: Above this many agents the least-squares fallback uses a sparse Jacobian and LSMR
#: (``tr_solver="lsmr"``) instead of a dense one with its SVD at every iteration.
LSQ_SPARSE_AGENTS = 100
#: The starts are capped at ``max(2, LSQ_WORK // n)`` (16 up to 50 agents, 2 from 400):
#: random starts of a large formation almost never reach a realization.
LSQ_WORK = 800
#: Starts and residual evaluations of the least-squares search that only measures how
#: far an inconsistent formation (one whose construction fails) is from any shape.
LSQ_DIAGNOSTIC_STARTS = 2
LSQ_DIAGNOSTIC_NFEV = 100
#: LSMR iterations per step of that search (sparse Jacobian only): an inconsistent
#: system's steps can take thousands (10,000 agents: 42 s per start unbounded, 4 s so).
LSQ_DIAGNOSTIC_LSMR_ITER = 100
#: Most agent positions (realizations x agents) the enumeration stores: the cap on
#: realizations is lowered to ``max(2, ENUMERATION_WORK // n)`` for large formations,
#: so the enumeration stays linear in ``n`` (256 realizations up to 3,906 agents,
#: 100 at 10,000, 10 at 100,000).
ENUMERATION_WORK = 1_000_000
#: Agent placements one enumeration may try beyond ``2 n`` (:func:`placement_budget`;
#: about 10 us each): a formation with no realization can have an exponential tree.
PLACEMENT_WORK = 200_000


_EPS = float(np.finfo(float).eps)


def placement_budget(n: int) -> int:
    """Most agent placements (candidate computations) of one enumeration: ``PLACEMENT_WORK + 2 n``.

    ``2 n`` leaves room for the greedy first realization with some backtracking
    at any size; the enumeration stops there (``exhausted``) instead of searching
    an exponential tree.
    """
    return PLACEMENT_WORK + 2 * n


def enumeration_cap(n: int, max_realizations: int = MAX_REALIZATIONS) -> int:
    """Realizations enumerated for ``n`` agents: ``min(max_realizations, max(2, ENUMERATION_WORK // n))``."""
    return min(max_realizations, max(2, ENUMERATION_WORK // max(n, 1)))


@dataclass(frozen=True)
class ShapeResult:
    """Realizations of a formation's constraints.

    Attributes
    ----------
    realizations : tuple of ndarray
        Each ``(n, 2)``; distinct up to the class's trivial motions.  The
        selected one is aligned to the sketch (when there is one).
    count : int
        ``len(realizations)``; when ``capped`` the true number is larger.
    capped : bool
        The enumeration stopped at ``max_realizations``.
    selected : int or None
        Index of the realization nearest to the sketch (None when there is none).
    positions : ndarray or None
        The selected realization.
    residual : float
        Largest constraint error of the selected realization (relative for
        distances, absolute for unit bearings), or the smallest error the
        least-squares search reached when no realization exists.
    method : str
        ``"construction"`` (exact, exhaustive up to the cap) or
        ``"least-squares"`` (not exhaustive).
    order : tuple of int
        The placement order used by the construction (empty for least squares).
    sketch_deviation : float or None
        Largest distance from a sketch position to the selected realization
        after the best trivial motion, relative to the shape's diameter.
    deviations : tuple of float
        The same for every realization, in order.
    ambiguous : bool
        More than one realization and no sketch, or two nearly equally close.
    findings : tuple of Finding
    continua : tuple of int
        Agents the construction found on a whole piece of line (two of their
        constraints overlap: :class:`Continuum`): the constraints admit a continuum of
        shapes, of which ``positions`` is the one nearest the sketch.
    exact_sketch : bool
        The sketch satisfies every constraint to rounding (:func:`exact_sketch`) and is
        the selected realization, bit for bit.
    """

    realizations: tuple[np.ndarray, ...]
    count: int
    capped: bool
    selected: int | None
    positions: np.ndarray | None
    residual: float
    method: str
    order: tuple[int, ...] = ()
    sketch_deviation: float | None = None
    deviations: tuple[float, ...] = ()
    ambiguous: bool = False
    findings: tuple[Finding, ...] = field(default=())
    continua: tuple[int, ...] = ()
    exact_sketch: bool = False


def _pt(p: np.ndarray) -> str:
    """``(x, y)`` rounded to 4 decimals, for messages."""
    return f"({float(p[0]):.4f}, {float(p[1]):.4f})"


# --------------------------------------------------------------------- errors
def _targets(formation: Formation) -> tuple[np.ndarray, ...]:
    """Edge arrays ``(tails, heads, is_distance, d*, g*)`` for vectorized constraint errors."""
    m = formation.m
    tails = np.fromiter((e.tail for e in formation.edges), dtype=int, count=m)
    heads = np.fromiter((e.head for e in formation.edges), dtype=int, count=m)
    is_d = np.fromiter((e.kind == DISTANCE for e in formation.edges), dtype=bool, count=m)
    dist = np.fromiter(
        (e.distance if e.distance is not None else 1.0 for e in formation.edges),
        dtype=float,
        count=m,
    )
    g = np.array(
        [e.bearing if e.bearing is not None else (1.0, 0.0) for e in formation.edges], dtype=float
    ).reshape(m, 2)
    return tails, heads, is_d, dist, g


def _errors(targets: tuple[np.ndarray, ...], p: np.ndarray) -> np.ndarray:
    tails, heads, is_d, dist, g = targets
    z = p[heads] - p[tails]
    r = np.hypot(z[:, 0], z[:, 1])
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = z / r[:, None]
        err_b = np.hypot(unit[:, 0] - g[:, 0], unit[:, 1] - g[:, 1])
    err_b = np.where(r == 0.0, 2.0, err_b)
    return np.where(is_d, np.abs(r - dist) / dist, err_b)


def constraint_errors(formation: Formation, p: np.ndarray) -> np.ndarray:
    """Per-edge constraint error at ``p``: ``| |z| - d* | / d*`` or ``|g - g*|`` (2 at ``z = 0``).

    Vectorized, ``O(m)``.
    """
    if formation.m == 0:
        return np.empty(0)
    return _errors(_targets(formation), np.asarray(p, dtype=float))


def exact_sketch(formation: Formation, sketch: np.ndarray | None) -> bool:
    """Whether ``sketch`` satisfies every constraint to the rounding of its own coordinates.

    Edge ``(i, j)``'s error (:func:`constraint_errors`) must be at most
    ``EXACT_ULPS * eps * (1 + (|p_i| + |p_j|) / |p_j - p_i|)``: the positions are known to
    ``eps |p|`` each, which moves the edge vector by that much relative to its length.
    O(m).  False without a sketch, or with two agents at the same point.
    """
    if sketch is None or formation.m == 0:
        return sketch is not None
    tails, heads, *_ = targets = _targets(formation)
    z = sketch[heads] - sketch[tails]
    r = np.hypot(z[:, 0], z[:, 1])
    if np.any(r == 0.0):
        return False
    size = np.hypot(sketch[:, 0], sketch[:, 1])
    tol = EXACT_ULPS * _EPS * (1.0 + (size[tails] + size[heads]) / r)
    return bool(np.all(_errors(targets, sketch) <= tol))


def max_error(formation: Formation, p: np.ndarray) -> float:
    """Largest entry of :func:`constraint_errors` (0 for a formation without edges)."""
    if formation.m == 0:
        return 0.0
    return float(np.max(constraint_errors(formation, p)))


# ----------------------------------------------------------------- alignment
def align(formation_class: str, p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The image of ``p`` under the trivial motion that brings it closest to ``q``.

    Least squares over translations; plus rotations and reflections for
    distance-only formations (orthogonal Procrustes); plus positive scalings
    for bearing-only ones.
    """
    pc = p - p.mean(axis=0)
    qc = q - q.mean(axis=0)
    if formation_class == DISTANCE_ONLY:
        u, _, vt = np.linalg.svd(pc.T @ qc)
        pc = pc @ (u @ vt)
    elif formation_class == BEARING_ONLY:
        den = float(np.sum(pc * pc))
        s = float(np.sum(pc * qc)) / den if den > 0 else 1.0
        pc = pc * max(s, 0.0)
    return pc + q.mean(axis=0)


def diameter(p: np.ndarray) -> float:
    """Largest extent of a configuration (at least 1e-12, to divide by)."""
    if len(p) < 2:
        return 1.0
    return max(float(np.max(np.ptp(p, axis=0))), 1e-12)


def deviation(formation_class: str, p: np.ndarray, sketch: np.ndarray) -> float:
    """Largest per-agent distance of ``sketch`` from ``p`` aligned to it, over the diameter."""
    a = align(formation_class, p, sketch)
    return float(np.max(np.hypot(*(a - sketch).T))) / diameter(sketch)


# -------------------------------------------------------------- construction
def _curve(e: Edge, new: int, p: np.ndarray) -> tuple[str, np.ndarray, np.ndarray | float]:
    """The curve that edge ``e`` restricts agent ``new`` to, given the other end placed.

    Returns ``("circle", centre, radius)`` or ``("ray", origin, direction)``
    where the ray is open (``t > 0``).
    """
    other = e.head if e.tail == new else e.tail
    c = p[other]
    if e.kind == DISTANCE:
        assert e.distance is not None
        return ("circle", c, float(e.distance))
    assert e.bearing is not None
    g = np.asarray(e.bearing, dtype=float)
    # tail -> head bearing g: p_head - p_tail = t g.  new is the head: p_new = c + t g;
    # new is the tail: p_new = c - t g.
    return ("ray", c, g if e.head == new else -g)


class Continuum:
    """A whole piece of line that satisfies two constraints: overlapping parallel bearing rays.

    The points ``origin + t direction`` for ``0 < t < length`` (``length`` may be inf).
    """

    __slots__ = ("direction", "length", "origin")

    def __init__(self, origin: np.ndarray, direction: np.ndarray, length: float) -> None:
        self.origin, self.direction, self.length = origin, direction, length

    def point_near(self, q: np.ndarray | None, scale: float) -> np.ndarray:
        """The point of the open piece nearest ``q`` (its middle, or ``scale`` along it, if none)."""
        if q is not None:
            t = float((q - self.origin) @ self.direction)
        else:
            t = 0.5 * self.length if np.isfinite(self.length) else scale
        lo = 1e-6 * (self.length if np.isfinite(self.length) else scale)
        hi = self.length - lo if np.isfinite(self.length) else np.inf
        return self.origin + min(max(t, lo), hi) * self.direction


def _intersect(a: tuple, b: tuple, scale: float) -> list[np.ndarray] | Continuum:
    """Points on both curves (circle/circle, circle/ray, ray/ray); [] if none or degenerate.

    A tangency gives its one double root: a discriminant within ``DOUBLE_ROOT_ULPS * eps``
    of the squared scale of its terms is zero, the tolerance widened by
    ``1 + |p| / scale`` for shapes far from the origin (their inputs are known to
    ``eps |p|``); so are two rays within that of parallel.  Two overlapping parallel rays give a
    :class:`Continuum`.
    """
    eps = 1e-12 * scale
    if a[0] == "ray" and b[0] == "circle":
        a, b = b, a
    if a[0] == "circle" and b[0] == "circle":
        c1, r1 = a[1], a[2]
        c2, r2 = b[1], b[2]
        dvec = c2 - c1
        dd = float(np.hypot(*dvec))
        if dd <= eps:
            return []  # concentric: no point or a whole circle
        x = (dd * dd + r1 * r1 - r2 * r2) / (2 * dd)
        h2 = r1 * r1 - x * x
        u = dvec / dd
        perp = np.array([-u[1], u[0]])
        if h2 < -((CONSTRAINT_TOL * max(r1, r2)) ** 2) * 4:
            return []
        # rounding of h2: that of x (eps (dd^2 + r1^2 + r2^2) / dd) times 2 x, plus r1^2's;
        # far from the origin every input is known only to eps |p| (``far``)
        far = 1.0 + float(max(np.hypot(*c1), np.hypot(*c2))) / scale
        noise = DOUBLE_ROOT_ULPS * _EPS * far * (dd * dd + r1 * r1 + r2 * r2) * (1.0 + abs(x) / dd)
        base = c1 + x * u
        if h2 <= noise:
            return [base]
        h = float(np.sqrt(h2))
        return [base + h * perp, base - h * perp]
    if a[0] == "circle" and b[0] == "ray":
        c, r = a[1], a[2]
        o, g = b[1], b[2]
        # |o + t g - c|^2 = r^2, |g| = 1:  t^2 + 2 t g.(o-c) + |o-c|^2 - r^2 = 0
        w = o - c
        bq = float(g @ w)
        ww = float(w @ w)
        cq = ww - r * r
        disc = bq * bq - cq
        if disc < -((CONSTRAINT_TOL * r) ** 2) * 4:
            return []
        # disc's rounding: eps (|w|^2 + r^2), times ``far`` (a bearing derived from positions
        # far from the origin is known to eps |p| / |z|)
        far = 1.0 + float(max(np.hypot(*o), np.hypot(*c))) / scale
        noise = DOUBLE_ROOT_ULPS * _EPS * far * (ww + r * r)
        ts = [-bq] if disc <= noise else [-bq - float(np.sqrt(disc)), -bq + float(np.sqrt(disc))]
        return [o + t * g for t in ts if t > eps]
    # ray / ray
    o1, g1 = a[1], a[2]
    o2, g2 = b[1], b[2]
    den = g1[0] * (-g2[1]) - g1[1] * (-g2[0])
    rhs = o2 - o1
    # directions derived from positions far from the origin are known to eps |p| / |z|
    tol = DOUBLE_ROOT_ULPS * _EPS * (1.0 + float(max(np.hypot(*o1), np.hypot(*o2))) / scale)
    if abs(den) <= tol:
        # parallel rays: none, or (on one line) a common piece -- a continuum of points
        dist = float(np.hypot(*rhs))
        if abs(g1[0] * rhs[1] - g1[1] * rhs[0]) > tol * (dist + scale):
            return []
        t2 = float(g1 @ rhs)  # o2 = o1 + t2 g1 on the line
        if float(g1 @ g2) > 0:  # same direction: the ray from the origin further along
            return Continuum(o2, g1, np.inf) if t2 >= 0 else Continuum(o1, g1, np.inf)
        if t2 > eps:  # opposite directions, facing each other: the open segment between
            return Continuum(o1, g1, t2)
        return []
    t1 = (rhs[0] * (-g2[1]) - rhs[1] * (-g2[0])) / den
    t2 = (g1[0] * rhs[1] - g1[1] * rhs[0]) / den
    if t1 <= eps or t2 <= eps:
        return []
    return [o1 + t1 * g1]


def _core(formation: Formation, sketch: np.ndarray | None) -> tuple[int, int, np.ndarray] | None:
    """A pair of agents whose relative position the constraints fix (up to trivial motions).

    Heterogeneous: a pair joined by a distance and a bearing edge.  Distance-only:
    any distance edge (direction from the sketch, else the x axis).  Bearing-only:
    any bearing edge (length from the sketch, else 1).  Prefers the first pair
    of the spec's merge order.  Returns ``(a, b, z_ab)``.
    """
    cls = formation.formation_class
    by_pair: dict[tuple[int, int], list[Edge]] = {}
    for e in formation.edges:
        by_pair.setdefault((min(e.tail, e.head), max(e.tail, e.head)), []).append(e)
    pairs = list(by_pair)
    if formation.merge and len(formation.merge[0]) == 2:
        a0, b0 = formation.merge[0]
        key = (min(a0, b0), max(a0, b0))
        if key in by_pair:
            pairs.remove(key)
            pairs.insert(0, key)
    for a, b in pairs:
        es = by_pair[a, b]
        dist = [e for e in es if e.kind == DISTANCE]
        bear = [e for e in es if e.kind == BEARING]
        g: np.ndarray | None = None
        length: float | None = None
        if bear:
            eb = bear[0]
            assert eb.bearing is not None
            g = np.asarray(eb.bearing) * (1.0 if eb.tail == a else -1.0)
        if dist:
            assert dist[0].distance is not None
            length = float(dist[0].distance)
        if g is not None and length is not None:
            return a, b, length * g
        if cls == DISTANCE_ONLY and length is not None:
            if sketch is not None and np.hypot(*(sketch[b] - sketch[a])) > 0:
                v = sketch[b] - sketch[a]
                return a, b, length * v / np.hypot(*v)
            return a, b, np.array([length, 0.0])
        if cls == BEARING_ONLY and g is not None:
            if sketch is not None:
                length = float(np.hypot(*(sketch[b] - sketch[a]))) or 1.0
            return a, b, (length or 1.0) * g
    return None


def construction_order(formation: Formation, core: tuple[int, int]) -> list[int] | None:
    """Agents in an order where each one after the core has two constraints to earlier ones.

    A constraint is counted once per neighbour and kind: two distance edges between
    the same pair (``i -> j`` and ``j -> i``) are one circle, two bearing edges one
    line; a distance and a bearing edge to the same neighbour fix the agent alone.
    Greedy with a queue, O(n + m).  Returns None when some agent is never reached
    (the formation is not built by two-constraint additions from ``core``).
    """
    n = formation.n
    kinds: list[dict[int, set[str]]] = [{} for _ in range(n)]
    for e in formation.edges:
        kinds[e.tail].setdefault(e.head, set()).add(e.kind)
        kinds[e.head].setdefault(e.tail, set()).add(e.kind)
    placed = [False] * n
    count = [0] * n
    order: list[int] = []
    queue: list[int] = []

    def release(v: int) -> None:  # v is placed: its unplaced neighbours gain constraints
        for w, ks in kinds[v].items():
            if not placed[w]:
                before = count[w]
                count[w] += len(ks)
                if before < 2 <= count[w]:
                    queue.append(w)

    for v in core:
        placed[v] = True
        order.append(v)
    for v in core:
        release(v)
    head = 0
    while head < len(queue):
        v = queue[head]
        head += 1
        if not placed[v]:
            placed[v] = True
            order.append(v)
            release(v)
    return order if len(order) == n else None


def _enumerate(
    formation: Formation,
    order: list[int],
    p0: np.ndarray,
    sketch: np.ndarray | None,
    cap: int,
    budget: int | None = None,
    exact: bool = False,
    continua: dict[int, tuple[Edge, Edge]] | None = None,
) -> tuple[list[np.ndarray], bool, tuple[int, str, Loc | None] | None, bool]:
    """Depth-first enumeration of the construction's candidate tree.

    With ``exact`` (the sketch satisfies every constraint to rounding, :func:`exact_sketch`)
    a candidate within ``CONSTRAINT_TOL`` (relative to the scale) of the agent's sketch
    position, computed from parents that all sit at their sketch positions, *is* the
    sketch position: the branch that follows the sketch reproduces it bit for bit
    instead of drifting by rounding amplified along the order.  Where the two curves of
    an agent overlap in a piece of line (:class:`Continuum`) and no other pair of its
    constraints meets in points, the point of the piece nearest the sketch is used and
    the agent and its two edges are recorded in ``continua``.

    Children are visited nearest-to-sketch first, so the first leaf is the
    greedy nearest realization.  Returns (realizations, capped, first_failure,
    exhausted) where ``first_failure`` names an agent with no candidate on some
    branch (index, its constraints, where the first is in the spec) and
    ``exhausted`` says the search stopped at ``budget`` placements (default
    :func:`placement_budget`) with branches left: when no branch
    succeeds, the tree has up to ``2^n`` of them (every agent with two
    candidates, a conflict near the end), so proving that none does can take
    exponential time; ``capped`` is then True too (more realizations may exist).
    """
    if budget is None:
        budget = placement_budget(formation.n)
    n = formation.n
    pos_in_order = {v: k for k, v in enumerate(order)}
    # For each agent after the core: the edges to agents placed before it.
    back: dict[int, list[Edge]] = {v: [] for v in order}
    for e in formation.edges:
        a, b = e.tail, e.head
        later = a if pos_in_order[a] > pos_in_order[b] else b
        back[later].append(e)
    scale = (
        diameter(sketch)
        if sketch is not None
        else max([e.distance or 1.0 for e in formation.edges] + [1.0])
    )
    tol_abs = CONSTRAINT_TOL
    out: list[np.ndarray] = []
    failure: tuple[int, str, Loc | None] | None = None
    placed = 0  # candidates() calls, against the budget
    p = p0.copy()
    # Agents on a uniform grid of cell size ``cell`` (>= the coincidence distance ``close``):
    # a point can only coincide with agents in its own or the 8 neighbouring cells.  Agents
    # deeper in the order than the one being placed may sit in the grid from an abandoned
    # branch; they are skipped by their place in the order.
    close = 1e-9 * scale
    cell = 1e-6 * scale
    grid: dict[tuple[int, int], set[int]] = {}
    cell_of: dict[int, tuple[int, int]] = {}

    def _key(q: np.ndarray) -> tuple[int, int]:
        return (int(np.floor(q[0] / cell)), int(np.floor(q[1] / cell)))

    def _put(v: int) -> None:
        old_key = cell_of.get(v)
        if old_key is not None:
            grid[old_key].discard(v)
        key = _key(p[v])
        grid.setdefault(key, set()).add(v)
        cell_of[v] = key

    def _occupied(q: np.ndarray, k: int) -> bool:
        kx, ky = _key(q)
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for w in grid.get((kx + dx, ky + dy), ()):
                    if pos_in_order[w] < k and np.hypot(*(p[w] - q)) <= close:
                        return True
        return False

    for v in order[:2]:
        _put(v)
    at_sketch = np.zeros(n, dtype=bool)
    if exact and sketch is not None:
        at_sketch[order[:2]] = [bool(np.array_equal(p[v], sketch[v])) for v in order[:2]]
    snap = CONSTRAINT_TOL * scale
    parents = {v: [e.head if e.tail == v else e.tail for e in es] for v, es in back.items()}

    def candidates(k: int) -> list[np.ndarray]:
        nonlocal failure, placed
        placed += 1
        v = order[k]
        es = back[v]
        curves = [_curve(e, v, p) for e in es]
        pts: list[np.ndarray] = []
        cont: tuple[Continuum, int, int] | None = None
        for i1, i2 in combinations(range(len(curves)), 2):
            res = _intersect(curves[i1], curves[i2], scale)
            if isinstance(res, Continuum):
                cont = cont or (res, i1, i2)
                continue
            if res:
                pts = res
                break
        if not pts and cont is not None:
            pts = [cont[0].point_near(None if sketch is None else sketch[v], scale)]
            if continua is not None:
                continua.setdefault(v, (es[cont[1]], es[cont[2]]))
        if exact and sketch is not None and pts and all(at_sketch[w] for w in parents[v]):
            dists = [float(np.hypot(*(q - sketch[v]))) for q in pts]
            j = int(np.argmin(dists))
            if dists[j] <= snap:
                pts = list(pts)
                pts[j] = sketch[v].copy()
        good = []
        for q in pts:
            p[v] = q
            ok = True
            for e in es:
                z = p[e.head] - p[e.tail]
                r = float(np.hypot(*z))
                if r <= 1e-12 * scale:
                    ok = False
                    break
                if e.kind == DISTANCE:
                    assert e.distance is not None
                    if abs(r - e.distance) > tol_abs * e.distance * 10:
                        ok = False
                        break
                else:
                    assert e.bearing is not None
                    if np.hypot(z[0] / r - e.bearing[0], z[1] / r - e.bearing[1]) > tol_abs * 10:
                        ok = False
                        break
            # agents never coincide (grid lookup: O(1) instead of a scan of the placed agents)
            if ok:
                ok = not _occupied(q, k)
            if ok:
                good.append(q.copy())
        if not good and failure is None:
            names = ", ".join(formation.edge_key(e) for e in es)
            loc = next((e.loc for e in es if e.loc is not None), formation.agents[v].loc)
            failure = (v, names, loc)
        if sketch is not None and len(good) > 1:
            good.sort(key=lambda q: float(np.hypot(*(q - sketch[v]))))
        return good

    # iterative DFS: stack of (level, candidate list, next index)
    if n <= 2:
        return [p.copy()], False, None, False
    exhausted = False
    stack: list[tuple[int, list[np.ndarray], int]] = [(2, candidates(2), 0)]
    capped = False
    while stack:
        if placed >= budget:
            capped = exhausted = True
            break
        k, cands, i = stack.pop()
        if i >= len(cands):
            continue
        stack.append((k, cands, i + 1))
        p[order[k]] = cands[i]
        if exact and sketch is not None:
            at_sketch[order[k]] = bool(np.array_equal(cands[i], sketch[order[k]]))
        _put(order[k])
        if k + 1 == n:
            out.append(p.copy())
            if len(out) >= cap:
                capped = any(j < len(c) for (_, c, j) in stack)
                break
            continue
        stack.append((k + 1, candidates(k + 1), 0))
    return out, capped, failure, exhausted


def _dedupe(
    formation_class: str, reals: list[np.ndarray], fixed_core: bool = False
) -> list[np.ndarray]:
    """Drop realizations equal to an earlier one up to the class's trivial motions.

    Equal means :func:`deviation` at most 1e-7.  With ``fixed_core`` (the
    construction's realizations: the core pair sits at the same points in
    all of them, which fixes translation and scale, and rotation up to a
    mirror image) two heterogeneous or bearing-only realizations are equal up
    to a trivial motion iff they are equal pointwise, and they can differ only
    at the agents where some realization differs from the first one; those are
    compared first (a necessary condition) and the aligned deviation is
    computed only for the pairs that pass.  Cost ``O(R n + R^2 v)`` with ``v``
    the number of varying agents (the depth-first enumeration varies the last
    agents of the order first, so ``v`` is small); ``O(R^2 n)`` otherwise.
    """
    if len(reals) <= 1:
        return list(reals)
    stack = np.stack(reals)  # (R, n, 2)
    varying = np.flatnonzero(np.any(stack != stack[:1], axis=(0, 2)))
    kept: list[int] = []
    for i, r in enumerate(reals):
        tol = 1e-7 * diameter(r)
        dup = False
        if kept:
            if formation_class == DISTANCE_ONLY or not fixed_core:
                cands = kept  # a mirror image (or a moved copy) differs everywhere
            else:
                # equal core, equal scale: equal up to a trivial motion iff equal pointwise
                sub = stack[kept][:, varying] - r[varying]
                close = np.max(np.hypot(sub[..., 0], sub[..., 1]), axis=1, initial=0.0) <= tol
                cands = [kept[j] for j in np.flatnonzero(close)]
            dup = any(deviation(formation_class, reals[j], r) <= 1e-7 for j in cands)
        if not dup:
            kept.append(i)
    return [reals[i] for i in kept]


# ------------------------------------------------------------- least squares
class _Residuals:
    """Constraint residuals of a configuration and their analytic Jacobian, vectorized.

    Distance edge ``e = (i, j)``: ``(|z| - d*) / d*`` with ``z = p_j - p_i``, gradient
    ``+-z^T / (|z| d*)`` for ``p_j`` / ``p_i``.  Bearing edge: ``z / |z| - g*`` (two
    entries), Jacobian ``+-(I - u u^T) / |z|`` with ``u = z / |z|``.  ``|z|`` is floored
    at 1e-300 (coincident agents).  O(m) per evaluation; the Jacobian has four
    nonzeros per distance residual and four per bearing residual row.
    """

    def __init__(self, formation: Formation) -> None:
        tails, heads, is_d, dist, g = _targets(formation)
        self.n = formation.n
        self.td, self.hd, self.d = tails[is_d], heads[is_d], dist[is_d]
        self.tb, self.hb, self.g = tails[~is_d], heads[~is_d], g[~is_d]
        self.sparse = formation.n > LSQ_SPARSE_AGENTS

    def _geometry(self, p: np.ndarray, t: np.ndarray, h: np.ndarray):  # type: ignore[no-untyped-def]
        z = p[h] - p[t]
        r = np.hypot(z[:, 0], z[:, 1]) + 1e-300
        return z, r

    def __call__(self, x: np.ndarray) -> np.ndarray:
        p = x.reshape(-1, 2)
        zd, rd = self._geometry(p, self.td, self.hd)
        zb, rb = self._geometry(p, self.tb, self.hb)
        return np.concatenate([(rd - self.d) / self.d, (zb / rb[:, None] - self.g).ravel()])

    def jac(self, x: np.ndarray):  # type: ignore[no-untyped-def]
        p = x.reshape(-1, 2)
        md, mb = len(self.d), len(self.g)
        zd, rd = self._geometry(p, self.td, self.hd)
        zb, rb = self._geometry(p, self.tb, self.hb)
        gd = zd / (rd * self.d)[:, None]  # (md, 2): d res / d p_head
        u = zb / rb[:, None]
        pb = (np.eye(2)[None, :, :] - u[:, :, None] * u[:, None, :]) / rb[:, None, None]
        # rows: distance residual e; bearing residuals md + 2e + a (a = 0, 1)
        rows_d = np.repeat(np.arange(md), 2)
        rows_b = md + np.repeat(np.arange(2 * mb), 2)
        cols = []
        vals = []
        rows = []
        for sign, who_d, who_b in ((1.0, self.hd, self.hb), (-1.0, self.td, self.tb)):
            rows += [rows_d, rows_b]
            cols += [
                (2 * who_d[:, None] + np.arange(2)[None, :]).ravel(),
                (2 * np.repeat(who_b, 2)[:, None] + np.arange(2)[None, :]).ravel(),
            ]
            vals += [sign * gd.ravel(), sign * pb.reshape(-1, 2).ravel()]
        shape = (md + 2 * mb, 2 * self.n)
        J = scipy.sparse.coo_matrix(
            (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=shape
        )
        return J.tocsr() if self.sparse else J.toarray()


def lsq_starts_for(n: int, starts: int = LSQ_STARTS) -> int:
    """Starts of the least-squares fallback for ``n`` agents: ``min(starts, max(2, LSQ_WORK // n))``."""
    return min(starts, max(2, LSQ_WORK // max(n, 1)))


def _least_squares(
    formation: Formation,
    sketch: np.ndarray | None,
    starts: int,
    seed: int,
    max_nfev: int = LSQ_MAX_NFEV,
    lsmr_maxiter: int | None = None,
    framed: bool = False,
) -> tuple[list[np.ndarray], float]:
    """Multi-start least squares; returns the exact solutions found and the best residual.

    Trust-region reflective (:func:`scipy.optimize.least_squares`) with the analytic
    Jacobian of :class:`_Residuals`: dense with its SVD up to
    :data:`LSQ_SPARSE_AGENTS` agents, sparse with LSMR above.  At most ``max_nfev``
    residual evaluations per start (and ``lsmr_maxiter`` LSMR iterations per step, when
    given); the sketch is the first start when there is one.

    With a sketch the search runs in the sketch's own frame (:func:`_frame`): the
    first two agents by id at the origin and on the x axis, the diameter 1, the
    random starts drawn per agent in id order.  A rotated, scaled, moved or
    relabelled copy of the spec then makes the same search, so it finds the same
    shapes: the verdicts that depend on them are invariant.
    """
    if sketch is not None and formation.n >= 2 and not framed:
        frame = _frame(formation, sketch)
        if frame is not None:
            origin, rot, size = frame
            canon = _canonical(formation, rot, size)
            found, reached = _least_squares(
                canon,
                ((sketch - origin) @ rot) / size,
                starts,
                seed,
                max_nfev,
                lsmr_maxiter,
                framed=True,
            )
            return [origin + size * (q @ rot.T) for q in found], reached
    rng = np.random.default_rng(seed)
    scale = max([e.distance or 0.0 for e in formation.edges] + [1.0])
    x0s = []
    if sketch is not None:
        x0s.append(sketch.ravel())
    by_id = np.argsort(np.array(formation.ids, dtype=object), kind="stable")
    while len(x0s) < starts:
        z = np.empty((formation.n, 2))
        z[by_id] = rng.normal(scale=1.0 if framed else scale, size=(formation.n, 2))
        x0s.append(z.ravel())
    res = _Residuals(formation)
    sols: list[np.ndarray] = []
    best = np.inf
    for x0 in x0s:
        try:
            r = least_squares(
                res,
                x0,
                jac=res.jac,
                method="trf",
                tr_solver="lsmr" if res.sparse else "exact",
                tr_options={"maxiter": lsmr_maxiter} if res.sparse and lsmr_maxiter else {},
                xtol=1e-14,
                ftol=1e-14,
                gtol=1e-14,
                max_nfev=max_nfev,
            )
        except (ValueError, np.linalg.LinAlgError):  # pragma: no cover - defensive
            continue
        p = r.x.reshape(-1, 2)
        err = max_error(formation, p)
        best = min(best, err)
        if err <= CONSTRAINT_TOL:
            sols.append(p)
    return sols, float(best)


#: Step of the finite-flex probe (:func:`flexes_finitely`), relative to the shape's diameter.
FLEX_PROBE_STEP = 1e-3
#: The probe's projection must land more than this fraction of the step away from ``p``.
#: Measured on the literature corpus: isolated degenerate shapes (collinear triangles, a
#: prism with concurrent lines, K3,3 on an ellipse) return to below 5e-5 of the step; the
#: flexible ones (Dixon's K3,3, a flexible prism, a rectangle with lengths on opposite
#: sides, a bearing K3,3 on an ellipse) land 0.17 to 1.8 steps away.
FLEX_PROBE_RATIO = 1e-2


def flexes_finitely(formation: Formation, p: np.ndarray, motion: np.ndarray) -> bool:
    """Whether the infinitesimal ``motion`` at the realization ``p`` extends to a finite flex.

    Step ``h = FLEX_PROBE_STEP * diameter`` along ``motion`` (scaled so its fastest agent
    moves by ``h``), either way, and project back onto the constraints by least squares
    (one start, in the sketch's frame).  On a curve of realizations through ``p`` the
    step is ``O(h^2)`` off the curve, so the projection lands about ``h`` away from ``p``
    (modulo trivial motions; the projection is not orthogonal, so it can be a fraction
    of ``h``); at an isolated realization -- one that is only
    infinitesimally flexible, such as a prism with concurrent lines -- it returns to
    ``p``.  True when some projection has zero residual and lies more than
    ``FLEX_PROBE_RATIO * h`` from ``p``.  Cost: two least-squares runs.
    """
    n = formation.n
    v = np.asarray(motion, dtype=float).reshape(n, 2)
    top = float(np.max(np.hypot(v[:, 0], v[:, 1]))) if n else 0.0
    if top == 0.0:
        return False
    size = diameter(p)
    h = FLEX_PROBE_STEP * size
    cls = formation.formation_class
    for sign in (1.0, -1.0):
        start = p + sign * (h / top) * v
        sols, _ = _least_squares(formation, start, 1, 0)
        if sols and deviation(cls, sols[0], p) * diameter(p) > FLEX_PROBE_RATIO * h:
            return True
    return False


def _frame(formation: Formation, sketch: np.ndarray) -> tuple[np.ndarray, np.ndarray, float] | None:
    """``(origin, R, size)``: the sketch's own frame, ``p = origin + size * R q``.

    The origin at the agent with the smallest id, the x axis towards the next one, the
    size the sketch's diameter.  None when those two agents coincide.
    """
    a, b = np.argsort(np.array(formation.ids, dtype=object), kind="stable")[:2]
    d = sketch[b] - sketch[a]
    length = float(np.hypot(*d))
    if length == 0.0:
        return None
    u = d / length
    rot = np.array([[u[0], -u[1]], [u[1], u[0]]])
    return sketch[a].copy(), rot, diameter(sketch)


def _canonical(formation: Formation, rot: np.ndarray, size: float) -> Formation:
    """The formation's constraints in the frame ``(R, size)``: distances / size, bearings R^T g."""
    edges = []
    for e in formation.edges:
        if e.kind == DISTANCE:
            assert e.distance is not None
            edges.append(replace(e, distance=e.distance / size))
        else:
            assert e.bearing is not None
            g = rot.T @ np.asarray(e.bearing)
            edges.append(replace(e, bearing=(float(g[0]), float(g[1]))))
    return replace(formation, edges=tuple(edges))


# ------------------------------------------------------------------- driver
def realize(
    formation: Formation,
    *,
    max_realizations: int = MAX_REALIZATIONS,
    lsq_starts: int = LSQ_STARTS,
    seed: int = 0,
) -> ShapeResult:
    """Compute the realizations of ``formation``'s constraints and select the intended one.

    Parameters
    ----------
    formation : Formation
    max_realizations : int
        Enumeration cap (default :data:`MAX_REALIZATIONS`).
    lsq_starts : int
        Most starts of the least-squares fallback (:func:`lsq_starts_for` lowers it for
        large formations; 2 at most for the residual of an inconsistent one).
    seed : int
        Seed of the fallback's random starts (same seed, same result).

    Returns
    -------
    ShapeResult

    Notes
    -----
    The sketch positions only *select*: the explicit constraints are
    authoritative.  A warning (rule ``shape-sketch``) is given when the sketch
    is more than :data:`SKETCH_TOL` (relative to the diameter) from the selected
    realization, and one (``shape-ambiguous``) when the choice is ambiguous.
    Constraints that no shape satisfies give an error (``shape-inconsistent``)
    with the smallest residual the least-squares search reached.

    Examples
    --------
    >>> from hetform.core.model import make_formation
    >>> f = make_formation([("A", "distance"), ("B", "bearing")],
    ...                    [("A", "B", 2.0), ("B", "A", (1.0, 0.0))])
    >>> r = realize(f)
    >>> r.count, r.method, r.positions[0] - r.positions[1]
    (1, 'construction', array([2., 0.]))
    """
    sketch = formation.sketch()
    exact = exact_sketch(formation, sketch)
    cls = formation.formation_class
    findings: list[Finding] = []
    n = formation.n
    continua: dict[int, tuple[Edge, Edge]] = {}
    if n == 1:
        p = np.zeros((1, 2)) if sketch is None else sketch.copy()
        return ShapeResult((p,), 1, False, 0, p, 0.0, "construction", (0,), 0.0, (0.0,))

    reals: list[np.ndarray] = []
    capped = exhausted = False
    method = "construction"
    order: list[int] | None = None
    residual = 0.0
    core = _core(formation, sketch)
    if core is not None:
        a, b, zab = core
        order = construction_order(formation, (a, b))
    if core is not None and order is not None:
        p0 = np.zeros((n, 2))
        p0[a] = sketch[a] if sketch is not None else 0.0
        p0[b] = sketch[b] if exact else p0[a] + zab  # type: ignore[index]
        # the core pair's own extra edges are checked as part of the result
        cap = enumeration_cap(n, max_realizations)
        reals, capped, failure, exhausted = _enumerate(
            formation, order, p0, sketch, cap, exact=exact, continua=continua
        )
        targets = _targets(formation)
        reals = [r for r in reals if float(np.max(_errors(targets, r))) <= CONSTRAINT_TOL * 10]
        if not reals and exact:
            # the sketch is a realization; the construction missed it (its search limit)
            method = "sketch"
            reals = [sketch.copy()]  # type: ignore[union-attr]
            findings.append(
                Finding(
                    "shape-method",
                    "info",
                    "the construction found no shape"
                    + (f" within {placement_budget(n):,} agent placements" if exhausted else "")
                    + "; the sketch satisfies every constraint to rounding and is the target: "
                    "other realizations may exist",
                )
            )
            capped = exhausted = False
        if not reals:
            tries = min(lsq_starts, LSQ_DIAGNOSTIC_STARTS)
            sols, best = _least_squares(
                formation, sketch, tries, seed, LSQ_DIAGNOSTIC_NFEV, LSQ_DIAGNOSTIC_LSMR_ITER
            )
            if sols:
                # no branch of the construction gave a shape, but a shape exists: the search
                # limit stopped it, or the constraints meet in more than points somewhere
                method = "least-squares"
                reals = sols
                why = (
                    f"stopped after {placement_budget(n):,} agent placements (its search limit)"
                    if exhausted
                    else "found none"
                )
                capped = exhausted = False  # the info finding below says others may exist
                findings.append(
                    Finding(
                        "shape-method",
                        "info",
                        f"the construction {why} without a shape; least squares from {tries} "
                        f"starts found {len(sols)}: other realizations may exist",
                    )
                )
        if not reals:
            where = ""
            if failure is not None:
                where = (
                    f" no position of {formation.agents[failure[0]].id} satisfies {failure[1]}"
                    + (" on the branches tried;" if exhausted else ";")
                )
            head = (
                f"no shape found: the construction stopped after {placement_budget(n):,} agent "
                "placements (its search limit: a formation with no shape can have an exponential "
                "number of branches) and least squares found none either;"
                if exhausted
                else "no shape satisfies all constraints:"
            )
            findings.append(
                finding_at(
                    "shape-inconsistent",
                    "error",
                    f"{head}{where} the smallest constraint error "
                    f"reached by least squares is {best:.3g} (tolerance {CONSTRAINT_TOL:g}); "
                    "correct the distances/bearings or remove the conflicting edge",
                    failure[2] if failure is not None else None,
                )
            )
            return ShapeResult(
                (), 0, False, None, None, best, method, tuple(order), findings=tuple(findings)
            )
    else:
        method = "least-squares"
        order = []
        lsq_starts = lsq_starts_for(n, lsq_starts)
        sols, best = _least_squares(formation, sketch, lsq_starts, seed)
        reals = sols
        if not reals:
            findings.append(
                Finding(
                    "shape-inconsistent",
                    "error",
                    f"no shape satisfies all constraints: the smallest constraint error reached by "
                    f"least squares from {lsq_starts} starts is {best:.3g} (tolerance "
                    f"{CONSTRAINT_TOL:g}); correct the distances/bearings or remove the "
                    "conflicting edge",
                )
            )
            return ShapeResult((), 0, False, None, None, best, method, (), findings=tuple(findings))
        findings.append(
            Finding(
                "shape-method",
                "info",
                "the formation is not built by adding agents with two constraints each, so its "
                f"shape was found by least squares from {lsq_starts} starts: other realizations may "
                "exist",
            )
        )
    reals = _dedupe(cls, reals, fixed_core=method == "construction")
    devs: list[float] = []
    if sketch is not None:
        devs = [deviation(cls, r, sketch) for r in reals]
        sel = int(np.argmin(devs))
        # The construction already puts the core where the sketch has it (translation,
        # and direction or scale for pure classes); a distance-only shape may still be
        # the sketch's mirror image, and a least-squares one sits anywhere.
        if method != "construction" or cls == DISTANCE_ONLY:
            reals = [align(cls, r, sketch) if k == sel else r for k, r in enumerate(reals)]
    else:
        sel = 0
    if exact:
        # the sketch is a realization: it is the target, bit for bit (the nearest computed
        # one differs from it by rounding -- or is another shape, if the sketch's was not
        # enumerated)
        assert sketch is not None
        if devs[sel] <= CONSTRAINT_TOL:
            reals[sel] = sketch.copy()
            devs[sel] = 0.0
        else:
            reals.append(sketch.copy())
            devs.append(0.0)
            sel = len(reals) - 1
    pos = reals[sel]
    residual = max_error(formation, pos)
    if continua:
        findings.append(_continuum_finding(formation, continua, pos))
    ambiguous = False
    if len(reals) > 1 or capped:
        if sketch is None:
            ambiguous = True
            findings.append(
                Finding(
                    "shape-ambiguous",
                    "warning",
                    f"the constraints have {len(reals)}{'+' if capped else ''} realizations and the "
                    "spec gives no positions to choose between them; realization 0 was selected. "
                    "Add `position: [x, y]` to the agents to say which shape is meant",
                )
            )
        else:
            others = sorted(d for k, d in enumerate(devs) if k != sel)
            if others and others[0] < AMBIGUITY_RATIO * devs[sel]:
                ambiguous = True
                findings.append(
                    Finding(
                        "shape-ambiguous",
                        "warning",
                        f"two realizations are nearly equally close to the sketch (deviations "
                        f"{devs[sel]:.3g} and {others[0]:.3g} of the diameter, less than "
                        f"{AMBIGUITY_RATIO:g} times apart); move the positions nearer the shape you mean",
                    )
                )
    sketch_dev = devs[sel] if devs else None
    if sketch_dev is not None and sketch_dev > SKETCH_TOL:
        worst = int(np.argmax(np.hypot(*(pos - sketch).T))) if sketch is not None else 0
        findings.append(
            finding_at(
                "shape-sketch",
                "warning",
                f"the sketch positions are {sketch_dev:.3g} of the shape's diameter from the realized "
                f"shape (tolerance {SKETCH_TOL:g}); the constraints are authoritative. Largest "
                f"difference at {formation.agents[worst].id}: sketch "
                f"{_pt(sketch[worst])}, realized {_pt(pos[worst])}",  # type: ignore[index]
                formation.agents[worst].loc,
            )
        )
    if capped and exhausted:
        findings.append(
            Finding(
                "shape-capped",
                "info",
                f"enumeration stopped at its search limit of {placement_budget(n):,} agent "
                f"placements after {len(reals)} realizations; there may be more",
            )
        )
    elif capped:
        cap = enumeration_cap(n, max_realizations)
        why = (
            f" (the cap is {max_realizations}, lowered to {ENUMERATION_WORK:,} agent placements "
            f"/ {n} agents)"
            if cap < max_realizations
            else ""
        )
        findings.append(
            Finding(
                "shape-capped",
                "info",
                f"enumeration stopped at {cap} realizations{why}; there are more",
            )
        )
    return ShapeResult(
        realizations=tuple(reals),
        count=len(reals),
        capped=capped,
        selected=sel,
        positions=pos,
        residual=residual,
        method=method,
        order=tuple(order),
        sketch_deviation=sketch_dev,
        deviations=tuple(devs),
        ambiguous=ambiguous,
        findings=tuple(findings),
        continua=tuple(sorted(continua)),
        exact_sketch=exact,
    )


def _continuum_finding(
    formation: Formation, continua: dict[int, tuple[Edge, Edge]], pos: np.ndarray
) -> Finding:
    """The warning that the constraints admit a continuum of shapes, naming the free motion."""
    ids = formation.ids
    parts = []
    for v in sorted(continua)[:4]:
        e1, e2 = continua[v]
        z = pos[e1.head] - pos[e1.tail]
        d = z / float(np.hypot(*z))
        parts.append(
            f"{ids[v]} can slide along {_pt(d)} (its bearing constraints "
            f"{formation.edge_key(e1)} and {formation.edge_key(e2)} lie on one line, so a "
            "whole piece of it satisfies both)"
        )
    more = f"; and {len(continua) - 4} more agent(s)" if len(continua) > 4 else ""
    v0 = sorted(continua)[0]
    return finding_at(
        "shape-continuum",
        "warning",
        "the constraints admit a continuum of shapes: "
        + "; ".join(parts)
        + more
        + ". The shape nearest the sketch was used as the target; give the agent a constraint "
        "off that line (e.g. a distance) or move it off the line of its neighbours",
        continua[v0][0].loc or formation.agents[v0].loc,
    )


def shape_and_target(
    formation: Formation, shape: ShapeResult | None = None, target: np.ndarray | None = None
) -> tuple[ShapeResult, np.ndarray]:
    """The given shape and target, else the realization :func:`realize` selects.

    Raises ValueError when the constraints have no realization (no target shape).
    """
    if shape is None:
        shape = realize(formation)
    if target is None:
        target = shape.positions
    if target is None:
        raise ValueError("the constraints have no realization: there is no target shape")
    return shape, np.asarray(target, dtype=float)
