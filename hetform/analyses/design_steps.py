"""The formation ``hetform design`` grows, and the exact evaluation of one merge step.

:class:`Growth` keeps what the design has chosen so far -- edges, gains, the strongly
connected components of the sensing digraph (:class:`~hetform.synthesis.components.ComponentTracker`)
and the cache of the gain-independent blocks (:class:`~hetform.synthesis.components.BlockCache`),
as :mod:`hetform.analyses.generate` does -- and evaluates a candidate step on the components
it changes only, with :class:`~hetform.synthesis.system.StepSystem`: the code ``hetform gains``
runs on every merge step.

A step's new edges share one gain ``k`` (the paper's ``k_l = k_{l+1}``; an edge the input
gives a gain keeps it).  Its gain is the rule of ``hetform gains``
(:func:`hetform.synthesis.default_gain`: the reference gain when it sits safely inside a
stabilizing interval, else the nearest safe point), over the gains at which the merged
formation reaches ``min_rate`` when one is asked and some do.  Its *margin* is the decay
rate, at that gain, of the blocks the step changes (the joining agent's own ``2 x 2`` block
for a unilateral step; the merged component for an interconnection); the merged
formation's rate is the smaller of that and the untouched blocks' rate.

Unilateral steps are scored in closed form (the joining agent's block
``-(k_1 c_1 c_1^T + k_2 c_2 c_2^T)``, ``c`` the constraint directions, has the smaller
eigenvalue ``2 k_1 k_2 s^2 / (t + sqrt(t^2 - 4 k_1 k_2 s^2))``, ``t = k_1 + k_2``, ``s`` the
sine of their angle: stable for every gain when ``s != 0``, Proposition 3); the step chosen
is then committed through :class:`StepSystem` like every other, and the two rates must agree
(:data:`CROSS_CHECK_RTOL`).  An interconnection step is evaluated on a copy of the structure
and the cache (O(n + m) to copy, plus the dense work on the merged component); the copy of
the step chosen becomes the formation.
"""

from __future__ import annotations

import math
from collections import ChainMap
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from hetform.core.errors import HetformError
from hetform.core.model import DISTANCE
from hetform.synthesis import Interval, StepSystem, default_gain
from hetform.synthesis import settings as syn
from hetform.synthesis.components import (
    BlockCache,
    ComponentTracker,
    GrowingEdge,
    GrowingFormation,
    NoRegister,
)
from hetform.synthesis.spectra import spectral_abscissa

#: A unilateral step's closed-form margin and the margin :class:`StepSystem` computes when the
#: step is committed (at its gain) must agree to this (relative to ``max(1, margin)``), else
#: the design stops with an internal error: two independent computations of one number ...
CROSS_CHECK_RTOL = 1e-9
#: ... and the gains the rule picks from the closed form's exact interval ends and from
#: :class:`StepSystem`'s level set (whose ends sit about ``1e-9 |A| / |alpha'(k)|`` inside the
#: exact root, on the stable side) must agree to this, relative.
GAIN_CROSS_RTOL = 1e-6


@dataclass(frozen=True)
class NewEdge:
    """An edge a step adds: ``tail -> head`` (agent indices); ``gain`` given by the input
    (a fixed edge with a gain) or None (the step's shared gain)."""

    tail: int
    head: int
    gain: float | None = None
    fixed: bool = False


@dataclass(frozen=True)
class Evaluation:
    """One candidate step, evaluated exactly at the gain the rule picks.

    ``intervals``: the stabilizing gains of the step's shared gain in the search range;
    ``rate_intervals``: those at which the merged formation reaches ``min_rate`` (empty when
    none is asked, or none does); ``gain`` (None: no gain stabilizes), ``gain_source``
    (``default``, ``min-rate``, ``spec`` when the input gives every new gain, ``none``);
    ``margin``: decay rate of the blocks the step changes at ``gain``; ``method``:
    ``closed-form`` or the :class:`~hetform.synthesis.system.LevelSet` method;
    ``problem``: why the candidate cannot be used ("" when it can).
    """

    edges: tuple[NewEdge, ...]
    sin: float
    intervals: tuple[Interval, ...] = ()
    rate_intervals: tuple[Interval, ...] = ()
    gain: float | None = None
    gain_source: str = "none"
    margin: float | None = None
    method: str = ""
    problem: str = ""
    #: an interconnection trial's structure and cache (the commit installs them)
    state: object = field(default=None, compare=False, repr=False)

    @property
    def ok(self) -> bool:
        return not self.problem


@dataclass(frozen=True)
class Committed:
    """A step made part of the formation: its edges' indices, the evaluation re-done on the
    formation (or installed from the trial), the merged formation's rate and verdict."""

    edges: tuple[int, ...]
    evaluation: Evaluation
    rate: float
    certified: bool
    inside: bool  # the gain lies inside one of the stabilizing intervals


class Growth:
    """The designed formation so far, and the exact evaluation of a step on it.

    Parameters
    ----------
    pos : ndarray (n, 2)
        The agents' positions (the target shape).
    sensing : sequence of str
        Each agent's sensing.
    gain_range : (lo, hi)
        The search range of the gains.
    ref : float
        The reference gain of the gain rule.
    min_rate : float or None
        The decay rate every merged formation should reach.
    """

    def __init__(
        self,
        pos: np.ndarray,
        sensing: Sequence[str],
        gain_range: tuple[float, float],
        ref: float,
        min_rate: float | None,
    ) -> None:
        n = len(sensing)
        self.pos = pos
        self.sensing = list(sensing)
        self.lo, self.hi = gain_range
        self.ref = ref
        self.min_rate = min_rate
        self.form = GrowingFormation(n)
        self.tracker = ComponentTracker(self.form)  # type: ignore[arg-type]
        self.cache = BlockCache()
        self.unit: list[np.ndarray] = []
        self.gains: dict[int, float] = {}
        self.out = [0] * n
        self.placed: list[int] = []
        self.is_placed = [False] * n
        #: decay rate of the formation after the last step (inf before the core)
        self.rate = math.inf

    # ------------------------------------------------------------------ geometry
    def direction(self, tail: int, head: int) -> np.ndarray:
        """The constraint direction of edge ``tail -> head`` at the target: the edge's unit
        vector for a distance agent, its normal for a bearing agent (docs/theory.md 8.1)."""
        z = self.pos[head] - self.pos[tail]
        g = z / math.hypot(float(z[0]), float(z[1]))
        return g if self.sensing[tail] == DISTANCE else np.array([-g[1], g[0]])

    def sin(self, edges: Sequence[NewEdge]) -> float:
        """``|sin|`` of the angle between the two new rows' constraint directions (the
        conditioning of the rows at the joining agent's columns; 0: degenerate)."""
        return self.angle(edges)[0]

    def angle(self, edges: Sequence[NewEdge]) -> tuple[float, float]:
        """``(|sin|, |cos|)`` of the angle between the two new rows' constraint directions,
        each from its own product (cross and dot), so that neither loses digits near 0."""
        a = self.direction(edges[0].tail, edges[0].head)
        b = self.direction(edges[1].tail, edges[1].head)
        return abs(float(a[0] * b[1] - a[1] * b[0])), abs(float(a[0] * b[0] + a[1] * b[1]))

    # ---------------------------------------------------------------- evaluation
    def unilateral(self, edges: Sequence[NewEdge], gain: float | None = None) -> Evaluation:
        """A unilateral step ``v -> a``, ``v -> b``, in closed form (module docstring); at
        ``gain`` instead of the rule's when given (the cross-check of a commit)."""
        s, c = self.angle(edges)
        e = tuple(edges)
        if s < syn.DEGENERATE_SIN:
            return Evaluation(e, s, problem="degenerate")
        given = [x.gain for x in edges]
        every = (Interval(None, None),)
        rate_iv: tuple[Interval, ...] = ()
        if self.min_rate is not None and self.rate > self.min_rate:
            low = _least_gain(given, s, c, self.min_rate)
            if low is not None and low < self.hi:
                rate_iv = (Interval(low if low > self.lo else None, None),)
        if all(g is not None for g in given):
            k, source = float(given[0]), "spec"  # type: ignore[arg-type]
        else:
            k = default_gain(rate_iv or every, self.ref, self.lo, self.hi)  # type: ignore[assignment]
            source = "min-rate" if rate_iv else "default"
        if gain is not None:
            k = gain
        k1, k2 = (k if g is None else g for g in given)
        return Evaluation(e, s, every, rate_iv, k, source, _lambda_min(k1, k2, s, c), "closed-form")

    def interconnection(self, edges: Sequence[NewEdge]) -> Evaluation:
        """An interconnection step ``c -> v``, ``v -> b``, on copies of the structure and the
        cache (the formation is left as it was; the evaluation keeps the copies)."""
        s = self.sin(edges)
        e = tuple(edges)
        if s < syn.DEGENERATE_SIN:
            return Evaluation(e, s, problem="degenerate")
        v = edges[0].head
        st = self.tracker.copy()
        cache = self.cache.copy()
        ks = [self._push(x, st) for x in edges]
        try:
            dirty = st.place([v])
            ev, _ = self._evaluate(e, s, ks, st, cache, dirty, [*self.placed, v])
        finally:
            self._pop(len(ks))
        return replace(ev, state=(st, cache, dirty))

    def _evaluate(
        self,
        edges: tuple[NewEdge, ...],
        s: float,
        ks: list[int],
        st: ComponentTracker,
        cache: BlockCache,
        dirty: frozenset[int],
        agents: list[int],
    ) -> tuple[Evaluation, StepSystem]:
        """The step's stabilizing set, gain, rate target and margin by :class:`StepSystem`."""
        given = [x.gain for x in edges]
        if all(g is not None for g in given):
            g0 = float(given[0])  # type: ignore[arg-type]
            free = {k: float(g) / g0 for k, g in zip(ks, given)}  # type: ignore[arg-type]
            fixed: Mapping[int, float] = self.gains
        else:
            g0 = None
            free = {k: 1.0 for k, g in zip(ks, given) if g is None}
            fixed = ChainMap({k: float(g) for k, g in zip(ks, given) if g is not None}, self.gains)
        sysm = StepSystem(
            self.form,  # type: ignore[arg-type]
            self.pos,
            agents,
            fixed,
            free,
            self.unit,  # type: ignore[arg-type]
            cache,
            dirty,
            certify=False,
            structure=st,
        )
        k_ref = self.ref if g0 is None else g0
        found = sysm.stabilizing_set(0.0, self.lo, self.hi, k_ref)
        iv = tuple(found.intervals)
        rate_iv: tuple[Interval, ...] = ()
        if self.min_rate is not None:
            rate_iv = tuple(sysm.stabilizing_set(self.min_rate, self.lo, self.hi, k_ref).intervals)
        if g0 is not None:
            k: float | None = g0
            source = "spec"
            problem = (
                "" if any(i.contains(g0) for i in iv) else "the given gains do not stabilize it"
            )
        else:
            k = default_gain(rate_iv or iv, self.ref, self.lo, self.hi)
            source = "min-rate" if rate_iv else "default"
            problem = "" if k is not None else "no gain in the search range stabilizes it"
        if k is None:
            return Evaluation(
                edges, s, iv, rate_iv, None, "none", None, found.method, problem
            ), sysm
        margin = -_blocks_abscissa(sysm, k)
        ev = Evaluation(edges, s, iv, rate_iv, k, source, margin, found.method, problem)
        return ev, sysm

    # -------------------------------------------------------------------- commit
    def commit(self, agents: Sequence[int], ev: Evaluation) -> Committed:
        """Make the step ``ev`` (joining ``agents``) part of the formation and certify it.

        An interconnection trial's copies become the formation; a core or unilateral step is
        evaluated again on the formation by :class:`StepSystem` (its closed-form margin must
        agree).  Then the merged formation at the chosen gains is certified
        (``StepSystem(certify=True)``: every changed block's certificate re-checked
        independently; the others were when they were made).
        """
        edges = ev.edges
        if ev.state is not None:
            st, cache, dirty = ev.state  # type: ignore[misc]
            ks = [self._push(x, NoRegister()) for x in edges]  # as in the trial: same indices
            done, sysm = ev, None
        else:
            st, cache = self.tracker, self.cache
            ks = [self._push(x, st) for x in edges]
            dirty = st.place(list(agents))
            done, sysm = self._evaluate(
                edges, ev.sin, ks, st, cache, dirty, [*self.placed, *agents]
            )
            if ev.method == "closed-form":
                _cross_check(ev, done, self.unilateral(edges, done.gain))
        self.tracker, self.cache = st, cache
        k = done.gain
        if k is None:
            raise HetformError("internal: a step without a stabilizing gain was committed")
        for kk, x in zip(ks, edges):
            self.gains[kk] = float(k if x.gain is None else x.gain)
            self.out[x.tail] += 1
        for a in agents:
            self.placed.append(a)
            self.is_placed[a] = True
        cert = StepSystem(
            self.form,  # type: ignore[arg-type]
            self.pos,
            list(self.placed),
            self.gains,
            {},
            self.unit,  # type: ignore[arg-type]
            self.cache,
            dirty,
            certify=True,
            structure=self.tracker,
            eig_hint=None if sysm is None else sysm.pencil,
        )
        self.rate = -cert.alpha_const
        inside = any(i.contains(k) for i in done.intervals)
        return Committed(tuple(ks), done, self.rate, bool(cert.certified), inside)

    # ------------------------------------------------------------------ plumbing
    def _push(self, x: NewEdge, st: ComponentTracker | NoRegister) -> int:
        kind = self.sensing[x.tail]
        self.form.edges.append(GrowingEdge(x.tail, x.head, kind))
        z = self.pos[x.head] - self.pos[x.tail]
        g = z / math.hypot(float(z[0]), float(z[1]))
        gg = np.outer(g, g)
        self.unit.append(gg if kind == DISTANCE else np.eye(2) - gg)
        k = len(self.form.edges) - 1
        st.register(k)
        return k

    def _pop(self, count: int) -> None:
        for _ in range(count):
            self.form.edges.pop()
            self.unit.pop()


def _lambda_min(k1: float, k2: float, s: float, c: float) -> float:
    """Smaller eigenvalue of ``k1 c1 c1^T + k2 c2 c2^T`` (unit ``c1, c2`` at an angle with
    ``|sin| = s``, ``|cos| = c``): the roots of ``x^2 - t x + k1 k2 s^2``, ``t = k1 + k2``, whose
    discriminant is ``(k1 - k2)^2 + 4 k1 k2 c^2``; the smaller written without cancellation
    (for ``k1 = k2 = k`` it is ``k (1 - c)``)."""
    t = k1 + k2
    d = k1 * k2 * s * s
    return 2.0 * d / (t + math.sqrt((k1 - k2) ** 2 + 4.0 * k1 * k2 * c * c))


def _least_gain(given: Sequence[float | None], s: float, c: float, r: float) -> float | None:
    """The least shared gain ``k`` at which the unilateral block reaches decay rate ``r``
    (None: none does).  Its smaller eigenvalue increases with ``k``.  Both gains free:
    ``k (1 - |cos|) = r``.  One given gain ``g``: ``det(M - r I) = g k s^2 - r (g + k) + r^2``
    vanishes at ``k = r (g - r) / (g s^2 - r)``, reachable iff ``g s^2 > r`` (the limit of
    the smaller eigenvalue as ``k -> inf``).  Both given: 0 when the block reaches ``r``."""
    free = [g is None for g in given]
    if all(free):
        return r / (1.0 - c)
    if not any(free):
        return 0.0 if _lambda_min(given[0], given[1], s, c) > r else None  # type: ignore[arg-type]
    g = float(next(x for x in given if x is not None))
    if g * s * s <= r:
        return None
    return r * (g - r) / (g * s * s - r)


def _blocks_abscissa(sysm: StepSystem, k: float) -> float:
    """Spectral abscissa at gain ``k`` of the blocks the step changes (its pencils), reusing
    the fast path's decomposition where it has one."""
    a = -math.inf
    pe = sysm.pencil
    for b in sysm.blocks:
        if pe is not None and pe.A0 is b.A0 and pe.A1 is b.A1:
            a = max(a, pe.alpha(k))
        else:
            a = max(a, spectral_abscissa(b.A0 + k * b.A1))
    return a


def _cross_check(closed: Evaluation, system: Evaluation, there: Evaluation) -> None:
    """A unilateral step's closed form against :class:`StepSystem`: the gains the rule picks
    agree to :data:`GAIN_CROSS_RTOL` (a level-set end sits that far inside the exact root,
    docs/theory.md 8.2), and at :class:`StepSystem`'s gain the closed-form margin (``there``)
    agrees with its eigenvalues to :data:`CROSS_CHECK_RTOL`."""
    if there.margin is None or system.margin is None or system.gain is None:
        raise HetformError("internal: a unilateral step has no margin")
    scale = max(1.0, abs(there.margin))
    if abs(there.margin - system.margin) > CROSS_CHECK_RTOL * scale or not math.isclose(
        float(closed.gain or 0.0), system.gain, rel_tol=GAIN_CROSS_RTOL
    ):
        raise HetformError(
            f"internal: a unilateral step's gain {closed.gain!r} (closed form) and "
            f"{system.gain!r} (StepSystem), or its margins {there.margin!r} and "
            f"{system.margin!r} at the latter, disagree"
        )
