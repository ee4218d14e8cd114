"""``hetform robustness``: may an agent switch between distance and bearing sensing?

The paper's introduction asks two design questions: may a merging agent use
bearing sensing while far and distance sensing when close (is the formation
stable in both modes), and may an agent whose sensor fails switch mechanism
alone, or must its neighbours switch too?  This module answers them on the
target shape of a spec.

Method (docs/theory.md, "Sensing-mode robustness"):

* The target shape ``p*`` is the selected realization of the spec
  (:func:`hetform.geometry.shape.realize`, as ``hetform check`` selects it).  It gives
  every edge both constraint kinds: ``d* = |z*|`` and ``g* = z*/|z*|``.
* An *assignment* is the set ``S`` of agents switched to the other mode.
  Switching agent ``i`` flips the kind of all its out-edges (the kind of an
  edge is the sensing of its tail).  Edges whose kind is unchanged keep the
  spec's value; flipped edges take the value of ``p*``; the gains are those
  of the spec (or the ones ``hetform gains`` would choose, said so).
* ``p*`` satisfies the switched constraints, but they may have other
  realizations, and the switched class may have other trivial motions.  The
  switched formation is realized again with ``p*`` as the sketch; the nearest
  realization is used and is *checked* to be ``p*`` up to the switched class's
  trivial motions (:data:`MATCH_TOL`); if it is not, ``p*`` itself is used,
  after checking that it satisfies every switched constraint.
* Verdicts are those of ``hetform check`` (the same functions with the same
  tolerances): generic rigidity (pebble game), rank at the shape,
  persistence, and stability of the final formation with a re-checked
  Lyapunov certificate.  **safe** = rigid (generically and at the shape) and
  persistent and certified stable.  The expensive steps are skipped when the
  switched formation is not generically rigid (as ``check`` does).

Complexity: one assignment costs one ``check`` of the switched formation
(without the per-realization and per-step stability); all ``2^n`` assignments
are evaluated for ``n <= EXHAUSTIVE_LIMIT``, else a documented subset.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from hetform.analyses.check import rank_at_shape, target_shape
from hetform.core.errors import HetformError
from hetform.core.model import (
    BEARING,
    BEARING_ONLY,
    DISTANCE,
    DISTANCE_ONLY,
    Agent,
    Edge,
    Formation,
    Sensing,
)
from hetform.core.threads import one_blas_thread
from hetform.dynamics import stability
from hetform.geometry.pebble import generic_rigidity
from hetform.geometry.rigidity import RANK_TOL
from hetform.geometry.shape import CONSTRAINT_TOL, MAX_REALIZATIONS, deviation, max_error
from hetform.geometry.structure import MergeResult, merge_order, persistence
from hetform.synthesis import certify_steps, synthesize

#: Largest number of agents for which every one of the ``2^n`` sensing
#: assignments is evaluated (12 -> 4096 assignments).
EXHAUSTIVE_LIMIT = 12
#: Random assignments drawn (seeded) beyond the singles and neighbouring pairs
#: when ``n > EXHAUSTIVE_LIMIT``.
DEFAULT_SAMPLES = 200
#: The realization of the switched constraints nearest the target must be the
#: target up to the switched class's trivial motions: largest per-agent
#: distance after alignment, relative to the shape's diameter.
MATCH_TOL = 1e-6
#: Realizations enumerated per switched formation (the spec itself: all, as
#: ``check``).  The target is a realization of every switched formation, so the
#: nearest one is the target whatever the cap; the cap only bounds the count
#: reported (``realizations_capped``) and the cost (deduplication is quadratic).
SWITCH_MAX_REALIZATIONS = 8

#: Pair categories (docs: "Pairs of neighbours").
PAIR_EITHER = "either-alone"  # each alone is safe, and both together
PAIR_NOT_TOGETHER = "not-together"  # each alone is safe, both together is not
PAIR_NEEDS_PARTNER = "needs-partner"  # one alone is safe; the other only with it
PAIR_ONLY_ONE = "only-one"  # one alone is safe; the other not, not even together
PAIR_TOGETHER = "must-switch-together"  # neither alone is safe, both together is
PAIR_UNSAFE = "unsafe"  # neither alone nor together

SAFE_DEFINITION = (
    "safe = generically rigid and rigid at the shape and persistent and certified stable "
    "(Lyapunov certificate re-checked) at the target shape with the same gains"
)


class RobustnessError(HetformError, ValueError):
    """The spec cannot be analysed (no target shape)."""


def other_mode(mode: str) -> Sensing:
    """``bearing`` for ``distance`` and vice versa."""
    return BEARING if mode == DISTANCE else DISTANCE


@dataclass(frozen=True)
class Assignment:
    """Verdicts of the formation with the agents ``switched`` in the other mode.

    Attributes
    ----------
    switched : tuple of int
        Agents in the other mode than the spec's (empty: the spec itself).
    modes : tuple of str
        Sensing of every agent under this assignment.
    formation_class : str
        Class of the switched formation; ``class_changed`` when it differs from
        the spec's (different trivial motions: rotation for distance-only,
        scaling for bearing-only).
    generic_rank, required_rank, redundant : int
        Pebble-game rank, rank needed, number of redundant edges.
    generically_rigid : bool
    rank : int or None
        Rank of the rigidity matrix at the shape (None when skipped).
    rigid : bool
        Generically rigid and rigid at the shape.
    persistent : bool or None
        :func:`hetform.geometry.structure.persistence` (None: undecided).
    realizations : int or None
        Realizations of the switched constraints (None when skipped); at least
        this many when ``realizations_capped`` (:data:`SWITCH_MAX_REALIZATIONS`).
    deviation : float or None
        Distance of the analysed shape from the target after the best trivial
        motion of the switched class, relative to the diameter.
    target_source : str
        ``"nearest realization"`` (the realization nearest the target, checked
        to be the target) or ``"target"`` (the target itself, checked to satisfy
        every switched constraint) or ``"skipped"``.
    stable, certified : bool or None
        :func:`hetform.dynamics.stability` (None when skipped: not rigid).
    rate, spectral_abscissa : float or None
    safe : bool
        See :data:`SAFE_DEFINITION`.
    reasons : tuple of str
        Why ``safe`` is False, and any note (class change).
    positions : ndarray or None
        The analysed shape (not in JSON).
    """

    switched: tuple[int, ...]
    modes: tuple[str, ...]
    formation_class: str
    class_changed: bool
    generic_rank: int
    required_rank: int
    redundant: int
    generically_rigid: bool
    rank: int | None
    rigid: bool
    persistent: bool | None
    realizations: int | None
    deviation: float | None
    target_source: str
    stable: bool | None
    certified: bool | None
    rate: float | None
    spectral_abscissa: float | None
    safe: bool
    reasons: tuple[str, ...] = ()
    realizations_capped: bool = False
    positions: np.ndarray | None = field(default=None, compare=False, repr=False)


@dataclass(frozen=True)
class PairVerdict:
    """Two neighbours (joined by at least one edge) switched together.

    ``category`` is one of the ``PAIR_*`` constants, from ``alone`` (whether
    each alone is safe, in the order ``(i, j)``) and ``together.safe``.
    """

    i: int
    j: int
    edges: tuple[int, ...]
    alone: tuple[bool, bool]
    together: Assignment
    category: str


@dataclass(frozen=True)
class AssignmentSearch:
    """Which sensing assignments were evaluated and which are safe.

    ``total`` = ``2^n``; ``evaluated`` counts distinct assignments actually
    evaluated; ``exhaustive`` iff ``evaluated == total``.  ``strategy`` says
    what was evaluated.  ``records`` holds every evaluated assignment (the
    identity first), ``stable`` how many of them are safe.
    """

    total: int
    evaluated: int
    exhaustive: bool
    strategy: str
    seed: int | None
    samples: int | None
    stable: int
    records: tuple[Assignment, ...]
    skipped_stability: int = 0


@dataclass(frozen=True)
class StepMode:
    """One merge step with its joining agent in one sensing mode."""

    mode: str
    spec_mode: bool
    rigid: bool
    certified: bool
    spectral_abscissa: float | None


@dataclass(frozen=True)
class MergeSwitch:
    """Merge step ``index``: may its joining agent ``agent`` use either mode?

    The formation so far keeps the spec's modes and gains; the shape is the
    target (for the switched mode, the single switch's checked realization).
    ``both`` is True when the step is certified in both modes.
    """

    index: int
    agent: int
    case: str
    distance: StepMode
    bearing: StepMode

    @property
    def both(self) -> bool:
        return self.distance.certified and self.bearing.certified


@dataclass(frozen=True)
class RobustnessResult:
    """Everything ``hetform robustness`` reports on one spec."""

    formation: Formation
    target: np.ndarray
    gains: tuple[float, ...]
    gains_source: str
    identity: Assignment
    single: tuple[Assignment, ...]
    pairs: tuple[PairVerdict, ...]
    assignments: AssignmentSearch
    merge: tuple[MergeSwitch, ...]
    notes: tuple[str, ...] = ()
    tolerances: dict[str, float] = field(default_factory=dict)

    def partners(self, agent: int) -> tuple[int, ...]:
        """Neighbours with which ``agent`` may switch safely (the pair switched together)."""
        return tuple(
            p.j if p.i == agent else p.i
            for p in self.pairs
            if agent in (p.i, p.j) and p.together.safe
        )

    @property
    def all_single_safe(self) -> bool:
        """Every agent may switch alone safely."""
        return all(s.safe for s in self.single)


# ----------------------------------------------------------------- switching
def switch_formation(
    formation: Formation, target: np.ndarray, switched: Sequence[int]
) -> Formation:
    """The formation with the agents ``switched`` in the other sensing mode.

    Every out-edge of a switched agent changes kind and takes its value from
    ``target`` (``d* = |z*|`` or ``g* = z*/|z*|``, marked ``derived``); every
    other edge, the gains, the merge order and the spec's locations are kept.
    The agents' positions become ``target``, so that realizing the switched
    formation selects the realization nearest the target.  With nothing
    switched the formation is returned unchanged.

    Examples
    --------
    >>> from hetform.core.model import make_formation
    >>> f = make_formation([("A", "distance", (0, 0)), ("B", "bearing", (3, 4))],
    ...                    [("A", "B", None, 1.0), ("B", "A", None, 1.0)])
    >>> s = switch_formation(f, f.sketch(), [0])
    >>> s.agents[0].sensing, s.edges[0].kind, s.edges[0].bearing
    ('bearing', 'bearing', (0.6, 0.8))
    """
    sw = set(switched)
    if not sw:
        return formation
    p = np.asarray(target, dtype=float)
    agents = tuple(
        replace(
            a,
            sensing=other_mode(a.sensing) if i in sw else a.sensing,
            position=(float(p[i, 0]), float(p[i, 1])),
        )
        for i, a in enumerate(formation.agents)
    )
    edges: list[Edge] = []
    for e in formation.edges:
        if e.tail not in sw:
            edges.append(e)
            continue
        z = p[e.head] - p[e.tail]
        kind = agents[e.tail].sensing
        if kind == DISTANCE:
            new = replace(
                e, kind=DISTANCE, distance=float(np.hypot(*z)), bearing=None, derived=True
            )
        else:
            r = float(np.hypot(*z))
            new = replace(
                e, kind=BEARING, distance=None, bearing=(z[0] / r, z[1] / r), derived=True
            )
        edges.append(new)
    return replace(formation, agents=agents, edges=tuple(edges))


def _as_agents(agents: tuple[Agent, ...]) -> tuple[str, ...]:
    return tuple(a.sensing for a in agents)


@dataclass(frozen=True)
class Baseline:
    """The spec analysed once: target shape, gains and merge order."""

    formation: Formation
    target: np.ndarray
    gains: tuple[float, ...]
    gains_source: str
    merge: MergeResult
    notes: tuple[str, ...] = ()


def baseline(formation: Formation) -> Baseline:
    """Target shape (as ``check`` selects it), gains and merge order of the spec.

    Raises
    ------
    RobustnessError
        No realization, or no gains given and none can be synthesized.
    """
    gen = generic_rigidity(formation)
    shape = target_shape(formation, gen)
    if shape.positions is None:
        raise RobustnessError(
            f"{formation.path}: no shape satisfies the spec's constraints, so there is no target "
            "shape to switch on; run `hetform check` and fix the constraints first"
        )
    mer = merge_order(formation)
    notes: list[str] = []
    if all(e.gain is not None for e in formation.edges):
        gains = tuple(float(e.gain) for e in formation.edges)  # type: ignore[arg-type]
        source = "spec"
    else:
        if not (gen.rigid and mer.valid and mer.steps):
            raise RobustnessError(
                f"{formation.path}: some edges have no gain and none can be synthesized (needs a "
                "rigid formation with a valid merge order); give every edge a `gain:`"
            )
        res = synthesize(formation, shape.positions, mer, margins=False)
        if any(g is None for g in res.gains):
            raise RobustnessError(
                f"{formation.path}: some edges have no gain and `hetform gains` finds no "
                "stabilizing gain for them; give every edge a `gain:`"
            )
        gains = tuple(float(g) for g in res.gains)  # type: ignore[arg-type]
        source = "synthesized"
        notes.append(
            "the spec gives no gain on some edges: the gains `hetform gains` chooses are used "
            "(spec gains kept where given)"
            + ("" if res.certified else "; `hetform gains` does not certify them")
        )
    return Baseline(formation, shape.positions, gains, source, mer, tuple(notes))


def evaluate(
    base: Baseline, switched: Sequence[int], *, max_realizations: int = SWITCH_MAX_REALIZATIONS
) -> Assignment:
    """Verdicts of one assignment (the spec itself when ``switched`` is empty).

    Uses the steps and tolerances of :func:`hetform.analyses.check.check_formation`
    (generic rigidity, :func:`~hetform.analyses.check.target_shape`,
    :func:`~hetform.analyses.check.rank_at_shape`, persistence, stability at the spec's
    gains); stability is skipped when the switched formation is
    not generically rigid, as ``check`` does.
    """
    f0 = base.formation
    sw = tuple(sorted(set(switched)))
    f = switch_formation(f0, base.target, sw)
    cls = f.formation_class
    changed = cls != f0.formation_class
    reasons: list[str] = []
    if changed:
        motion = {DISTANCE_ONLY: "rotation", BEARING_ONLY: "scaling"}.get(cls)
        reasons.append(
            f"now {cls}" + (f": shape kept up to {motion} too" if motion else ": translations only")
        )
    gen = generic_rigidity(f)
    per = persistence(f, generic=gen)
    common = dict(
        switched=sw,
        modes=_as_agents(f.agents),
        formation_class=cls,
        class_changed=changed,
        generic_rank=gen.rank,
        required_rank=gen.required_rank,
        redundant=len(gen.redundant),
        generically_rigid=gen.rigid,
        persistent=per.persistent,
    )
    if not gen.rigid:
        reasons.insert(
            0, f"not rigid: generic rank {gen.rank}/{gen.required_rank} (stability not evaluated)"
        )
        return Assignment(
            **common,  # type: ignore[arg-type]
            rank=None,
            rigid=False,
            realizations=None,
            deviation=None,
            target_source="skipped",
            stable=None,
            certified=None,
            rate=None,
            spectral_abscissa=None,
            safe=False,
            reasons=tuple(reasons),
        )
    shape = target_shape(f, gen, max_realizations=MAX_REALIZATIONS if not sw else max_realizations)
    pos, source, dev = _checked_target(f, shape, base.target, sw)
    if pos is None:
        reasons.insert(0, "no realization of the switched constraints near the target")
        return Assignment(
            **common,  # type: ignore[arg-type]
            rank=None,
            rigid=False,
            realizations=shape.count,
            realizations_capped=bool(shape.capped),
            deviation=dev,
            target_source="none",
            stable=None,
            certified=None,
            rate=None,
            spectral_abscissa=None,
            safe=False,
            reasons=tuple(reasons),
        )
    inf, unchecked = rank_at_shape(f, gen, pos, shape.order)
    st = stability(f, pos, list(base.gains), n_modes=0)  # modes only describe; not needed
    rigid = bool(gen.rigid and inf is not None and inf.rigid)
    if inf is None:
        reasons.insert(0, unchecked[0].message)
    elif not inf.rigid:
        reasons.insert(0, f"degenerate at the target shape: rank {inf.rank} of {inf.required_rank}")
    if per.persistent is not True:
        reasons.insert(
            0, "not persistent: " + per.reason if per.persistent is False else per.reason
        )
    if not st.certified:
        reasons.append("; ".join(st.reasons) if st.reasons else "not certified stable")
    safe = bool(rigid and per.persistent is True and st.certified)
    return Assignment(
        **common,  # type: ignore[arg-type]
        rank=None if inf is None else inf.rank,
        rigid=rigid,
        realizations=shape.count,
        realizations_capped=bool(shape.capped),
        deviation=dev,
        target_source=source,
        stable=bool(st.stable),
        certified=bool(st.certified),
        rate=float(st.rate),
        spectral_abscissa=float(st.spectral_abscissa),
        safe=safe,
        reasons=tuple(reasons),
        positions=pos,
    )


def _checked_target(
    f: Formation,
    shape,
    target: np.ndarray,
    sw: tuple[int, ...],  # type: ignore[no-untyped-def]
) -> tuple[np.ndarray | None, str, float | None]:
    """The shape to analyse: the nearest realization if it is the target, else the target."""
    if not sw:  # the spec itself: exactly the shape `check` analyses
        return shape.positions, "nearest realization", 0.0
    cls = f.formation_class
    if shape.positions is not None:
        dev = deviation(cls, shape.positions, target)
        if dev <= MATCH_TOL:
            return shape.positions, "nearest realization", dev
    # The realization search did not return the target (least squares elsewhere):
    # the target satisfies the switched constraints by construction; verify it.
    if max_error(f, target) <= CONSTRAINT_TOL:
        return target, "target", 0.0
    return None, "none", None


# --------------------------------------------------------------- combinations
def neighbour_pairs(formation: Formation) -> list[tuple[int, int, tuple[int, ...]]]:
    """Unordered pairs ``(i, j)``, ``i < j``, joined by at least one edge, with those edges."""
    pairs: dict[tuple[int, int], list[int]] = {}
    for k, e in enumerate(formation.edges):
        key = (min(e.tail, e.head), max(e.tail, e.head))
        pairs.setdefault(key, []).append(k)
    return [(i, j, tuple(ks)) for (i, j), ks in sorted(pairs.items())]


def pair_category(alone_i: bool, alone_j: bool, together: bool) -> str:
    """The ``PAIR_*`` category of a pair from its three verdicts."""
    if alone_i and alone_j:
        return PAIR_EITHER if together else PAIR_NOT_TOGETHER
    if alone_i or alone_j:
        return PAIR_NEEDS_PARTNER if together else PAIR_ONLY_ONE
    return PAIR_TOGETHER if together else PAIR_UNSAFE


@one_blas_thread
def robustness(
    formation: Formation,
    *,
    exhaustive_limit: int = EXHAUSTIVE_LIMIT,
    samples: int = DEFAULT_SAMPLES,
    seed: int = 0,
    progress: Callable[[int, int], None] | None = None,
) -> RobustnessResult:
    """Single switches, neighbouring pairs, all (or many) assignments and merge steps.

    Parameters
    ----------
    formation : Formation
    exhaustive_limit : int
        Evaluate all ``2^n`` assignments when ``n <= exhaustive_limit``.
    samples : int
        Beyond the limit: seeded random assignments evaluated besides the
        identity, the ``n`` single and the neighbouring-pair switches.
    seed : int
        Seed of :func:`numpy.random.default_rng` for the sample.
    progress : callable, optional
        ``progress(done, total)`` after each evaluated assignment.

    Returns
    -------
    RobustnessResult

    Raises
    ------
    RobustnessError
        The spec has no target shape, or no gains.
    """
    base = baseline(formation)
    n = formation.n
    cache: dict[tuple[int, ...], Assignment] = {}

    plan: list[tuple[int, ...]] = [()]
    plan += [(i,) for i in range(n)]
    pairs = neighbour_pairs(formation)
    plan += [(i, j) for i, j, _ in pairs]
    exhaustive = n <= exhaustive_limit
    if exhaustive:
        plan += [tuple(i for i in range(n) if mask >> i & 1) for mask in range(1 << n)]
        strategy = f"exhaustive: all 2^{n} = {1 << n} assignments (n <= {exhaustive_limit})"
    else:
        rng = np.random.default_rng(seed)
        drawn: list[tuple[int, ...]] = []
        seen = set(plan)
        tries = 0
        while len(drawn) < samples and tries < 20 * max(samples, 1):
            tries += 1
            bits = rng.integers(0, 2, size=n)
            a = tuple(int(i) for i in np.flatnonzero(bits))
            if a not in seen:
                seen.add(a)
                drawn.append(a)
        plan += drawn
        strategy = (
            f"n = {n} > {exhaustive_limit}: the spec, the {n} single switches, the "
            f"{len(pairs)} neighbouring-pair switches and {len(drawn)} distinct random "
            f"assignments (seed {seed}, each agent switched with probability 1/2)"
        )
    unique = list(dict.fromkeys(plan))
    for done, a in enumerate(unique, 1):
        cache[a] = evaluate(base, a)
        if progress is not None:
            progress(done, len(unique))

    single = tuple(cache[(i,)] for i in range(n))
    pv = tuple(
        PairVerdict(
            i,
            j,
            ks,
            (single[i].safe, single[j].safe),
            cache[(i, j)],
            pair_category(single[i].safe, single[j].safe, cache[(i, j)].safe),
        )
        for i, j, ks in pairs
    )
    records = tuple(cache[a] for a in unique)
    search = AssignmentSearch(
        total=1 << n,
        evaluated=len(records),
        exhaustive=len(records) == 1 << n,
        strategy=strategy,
        seed=None if exhaustive else seed,
        samples=None if exhaustive else samples,
        stable=sum(1 for r in records if r.safe),
        records=records,
        skipped_stability=sum(1 for r in records if r.certified is None),
    )
    merge = merge_switches(base, single)
    notes = list(base.notes)
    if not cache[()].safe:
        notes.append(
            "the spec itself is not safe (see `hetform check`): each switch is judged on its own"
        )
    if not base.merge.valid or not base.merge.steps:
        notes.append("no valid merge order: switching during a merge is not evaluated")
    tol = {
        "match_tol": MATCH_TOL,
        "constraint_tol": CONSTRAINT_TOL,
        "rank_tol": RANK_TOL,
    }
    return RobustnessResult(
        formation=formation,
        target=base.target,
        gains=base.gains,
        gains_source=base.gains_source,
        identity=cache[()],
        single=single,
        pairs=pv,
        assignments=search,
        merge=merge,
        notes=tuple(notes),
        tolerances=tol,
    )


def merge_switches(base: Baseline, single: Sequence[Assignment]) -> tuple[MergeSwitch, ...]:
    """Each merge step certified with its joining agent in distance and in bearing mode.

    The formation so far keeps the spec's modes; earlier gains and the step's
    gains are the spec's (:func:`hetform.synthesis.certify_steps` on the
    formation up to that step).  The shape is the target for the spec's mode
    and the single switch's checked shape for the other mode.
    """
    mer = base.merge
    if not mer.valid or not mer.steps:
        return ()
    f0 = base.formation
    out: list[MergeSwitch] = []
    for si, st in enumerate(mer.steps):
        if si == 0:
            continue  # the core: no agent joins
        placed = [a for s in mer.steps[: si + 1] for a in s.agents]
        upto = replace(mer, steps=mer.steps[: si + 1])
        for a in st.agents:
            modes: dict[str, StepMode] = {}
            for mode in (DISTANCE, BEARING):
                spec_mode = f0.agents[a].sensing == mode
                if spec_mode:
                    f, pos = f0, base.target
                else:
                    f = switch_formation(f0, base.target, [a])
                    sp = single[a].positions
                    pos = sp if sp is not None else base.target
                sub, _ = f.sub(placed)
                rigid = generic_rigidity(sub).rigid
                cert = certify_steps(f, pos, upto, list(base.gains))[si]
                modes[mode] = StepMode(
                    mode,
                    spec_mode,
                    bool(rigid),
                    bool(cert.certified and rigid),
                    float(cert.spectral_abscissa),
                )
            out.append(MergeSwitch(si, a, st.case, modes[DISTANCE], modes[BEARING]))
    return tuple(out)
