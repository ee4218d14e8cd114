"""The results of ``hetform robustness`` (:mod:`hetform.analyses.robustness`): one
assignment's verdicts, the pairs, the search over assignments and its running
:class:`Tally` (merged in evaluation order, so that the result does not depend on where
the assignments were evaluated), the merge steps in either mode."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from hetform.core.model import Formation

SAFE_DEFINITION = (
    "safe = generically rigid and rigid at the shape and persistent and certified stable "
    "(Lyapunov certificate re-checked) at the target shape with the same gains"
)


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
    identity first) when ``records_kept``, else only the first
    :data:`SAFE_RECORDS` safe ones; ``stable`` counts the safe ones,
    ``unsafe`` the unsafe ones by their first failing condition
    (:data:`UNSAFE_REASONS`), ``safe_by_size[k]`` the safe ones with ``k``
    agents switched, ``best`` is the safe one with the largest rate.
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
    records_kept: bool = True
    unsafe: dict[str, int] = field(default_factory=dict)
    safe_by_size: tuple[int, ...] = ()
    best: Assignment | None = None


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


#: Every evaluated assignment's record is kept (and written to JSON) up to this many
#: evaluated assignments (2^12), or when asked (``records=True``); beyond it only the
#: :class:`Tally` (counts, safe ones by size, the best) and the safe records up to
#: :data:`SAFE_RECORDS` are kept: memory stays bounded.
RECORDS_LIMIT = 4096
#: Safe assignments' records kept when the records are not all kept.
SAFE_RECORDS = 64
#: Why an assignment is not safe: the first failing condition, in this order.
UNSAFE_REASONS = (
    "not generically rigid",
    "not rigid at the shape",
    "not persistent",
    "not certified stable",
)


def unsafe_reason(a: Assignment) -> str | None:
    """The first of :data:`UNSAFE_REASONS` that holds for ``a`` (None when it is safe)."""
    if a.safe:
        return None
    if not a.generically_rigid:
        return UNSAFE_REASONS[0]
    if not a.rigid:
        return UNSAFE_REASONS[1]
    if a.persistent is not True:
        return UNSAFE_REASONS[2]
    return UNSAFE_REASONS[3]


@dataclass(frozen=True)
class Tally:
    """The reduction of evaluated assignments, merged in evaluation order (:meth:`merged`).

    Attributes
    ----------
    evaluated, safe, skipped_stability : int
        Assignments evaluated, safe, and not generically rigid (stability not evaluated).
    unsafe : tuple of int
        Per :data:`UNSAFE_REASONS`: how many unsafe assignments fail first there.
    safe_by_size : tuple of int
        ``safe_by_size[k]``: safe assignments with ``k`` agents switched (``k = 0..n``).
    best : Assignment or None
        The safe assignment with the largest rate (the first evaluated among equals).
    records : tuple of Assignment or None
        Every evaluated assignment in order (None: not kept).
    safe_records : tuple of Assignment
        The first :data:`SAFE_RECORDS` safe assignments in order (when ``records`` is None).
    """

    evaluated: int
    safe: int
    skipped_stability: int
    unsafe: tuple[int, ...]
    safe_by_size: tuple[int, ...]
    best: Assignment | None
    records: tuple[Assignment, ...] | None
    safe_records: tuple[Assignment, ...] = ()

    @staticmethod
    def of(items: Sequence[Assignment], n: int, keep: bool) -> Tally:
        """The tally of ``items`` (in order); ``keep``: with every record."""
        unsafe = [0] * len(UNSAFE_REASONS)
        by_size = [0] * (n + 1)
        best: Assignment | None = None
        for a in items:
            why = unsafe_reason(a)
            if why is None:
                by_size[len(a.switched)] += 1
                if best is None or (a.rate or 0.0) > (best.rate or 0.0):
                    best = a
            else:
                unsafe[UNSAFE_REASONS.index(why)] += 1
        safe = [a for a in items if a.safe]
        return Tally(
            evaluated=len(items),
            safe=len(safe),
            skipped_stability=sum(1 for a in items if a.certified is None),
            unsafe=tuple(unsafe),
            safe_by_size=tuple(by_size),
            best=best,
            records=tuple(items) if keep else None,
            safe_records=() if keep else tuple(safe[:SAFE_RECORDS]),
        )

    def merged(self, later: Tally) -> Tally:
        """This tally followed by ``later`` (assignments evaluated after these)."""
        best = self.best
        if later.best is not None and (
            best is None or (later.best.rate or 0.0) > (best.rate or 0.0)
        ):
            best = later.best
        keep = self.records is not None and later.records is not None
        return Tally(
            evaluated=self.evaluated + later.evaluated,
            safe=self.safe + later.safe,
            skipped_stability=self.skipped_stability + later.skipped_stability,
            unsafe=tuple(a + b for a, b in zip(self.unsafe, later.unsafe)),
            safe_by_size=tuple(a + b for a, b in zip(self.safe_by_size, later.safe_by_size)),
            best=best,
            records=(self.records or ()) + (later.records or ()) if keep else None,
            safe_records=() if keep else (self.safe_records + later.safe_records)[:SAFE_RECORDS],
        )
