"""The parts of ``hetform advise`` that measure one merge step: thresholds, result types,
the run's context, the problem tests (:func:`step_health`) and the shape ratio.

:mod:`hetform.analyses.advise` builds and ranks the alternatives on top of them; its
docstring states every test and rule.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from hetform.analyses.advise_move import MOVE_DIRECTIONS, MoveSearch
from hetform.analyses.check import NEAR_DEGENERATE_RTOL, rank_at_shape
from hetform.core.errors import HetformError
from hetform.core.model import Formation
from hetform.dynamics import edge_blocks
from hetform.geometry.pebble import generic_rigidity
from hetform.geometry.structure import MergeResult
from hetform.synthesis import GainsResult, Interval, StepGains, StepSystem

#: Small margin: the step's best decay rate below this fraction of the rate before it.
SMALL_MARGIN_RATIO = 0.1
#: Candidate neighbours of the joining agent: this many nearest placed agents (by distance
#: at the target shape, ties by spec order), besides its current neighbours.
NEIGHBOURS = 4
#: The merge cases of the paper an alternative's step may have (besides the step's own).
PAPER_CASES = ("unilateral", "interconnection-leader", "interconnection-coleader")
#: Final decay rates are ranked to this many significant digits (then the change size).
RATE_DIGITS = 3
#: Alternatives are computed for at most this many problem steps (the first ones).
ADVISED_STEPS = 5
#: The problem kinds, in report order, with what each means.
PROBLEM_KINDS = {
    "no-stabilizing-gain": "no gain in the search range stabilizes the merged formation",
    "given-gain": "the spec's gains do not stabilize the step, other gains do",
    "not-certified": "the chosen gain stabilizes the step but its certificate fails the re-check",
    "small-margin": "the best decay rate of the step is below "
    f"{SMALL_MARGIN_RATIO:g} x the rate before it",
    "near-degenerate": "the shape after the step is (close to) degenerate",
}
#: The alternative kinds, in the order they are built (the last tie-break of the ranking).
ALTERNATIVE_KINDS = ("gain", "sensing", "orientation", "unilateral", "neighbours", "move")


class AdviseError(HetformError):
    """The formation cannot be advised on: it has no realization, is not generically rigid or
    has no valid merge order (``hetform check`` says why)."""


@dataclass(frozen=True)
class AdviseOptions:
    """What a caller asks of :func:`advise` (the ``hetform advise`` options).

    ``gain_range`` overrides the spec's ``design.gain_range`` (as for ``hetform gains``);
    ``move`` False skips the move search; the thresholds default to the module's constants.
    """

    gain_range: tuple[float, float] | None = None
    neighbours: int = NEIGHBOURS
    move: bool = True
    directions: int = MOVE_DIRECTIONS
    small_margin_ratio: float = SMALL_MARGIN_RATIO
    near_degenerate_rtol: float = NEAR_DEGENERATE_RTOL
    advised_steps: int = ADVISED_STEPS

    def __post_init__(self) -> None:
        if self.neighbours < 2 or self.directions < 1 or self.advised_steps < 0:
            raise ValueError("neighbours >= 2, directions >= 1 and advised_steps >= 0 are needed")
        if self.gain_range is not None and not 0 < self.gain_range[0] < self.gain_range[1]:
            raise ValueError("gain_range must be (lo, hi) with 0 < lo < hi")


@dataclass(frozen=True)
class StepHealth:
    """The numbers the problem tests read for one merge step, and the problems found.

    ``intervals`` .. ``certified`` are the synthesis' (:class:`hetform.synthesis.StepGains`);
    ``best_rate`` (at ``best_rate_gain``) the best decay rate of the merged formation over the
    gain range; ``previous_rate`` the decay rate after the step before; ``shape_ratio`` the
    smallest non-zero over the largest singular value of the rigidity matrix after the step
    (0 when rank deficient, None when not computed), ``previous_shape_ratio`` before it.
    """

    intervals: tuple[Interval, ...]
    min_gain_status: str
    exact_min_gain: float | None
    gain: float | None
    gain_source: str
    rate: float | None
    certified: bool
    best_rate: float | None
    best_rate_gain: float | None
    previous_rate: float | None
    shape_ratio: float | None
    previous_shape_ratio: float | None
    problems: tuple[str, ...]
    messages: tuple[str, ...]


@dataclass(frozen=True)
class Change:
    """What an alternative changes in the spec.

    ``removed`` / ``added``: edge keys (``FROM->TO``); ``sensing``: ``(agent, old, new)``;
    ``moved``: ``(agent, old position, new position)``; ``rechosen``: edges of the
    alternative that keep their place but whose gain is chosen anew; ``size``: the ranking's
    measure (see the module docstring).
    """

    removed: tuple[str, ...] = ()
    added: tuple[str, ...] = ()
    sensing: tuple[str, str, str] | None = None
    moved: tuple[str, tuple[float, float], tuple[float, float]] | None = None
    rechosen: tuple[str, ...] = ()
    size: float = 0.0


@dataclass(frozen=True)
class Evidence:
    """The exact re-evaluation of an alternative: its step's health and the whole formation's.

    ``steps_certified`` of ``steps`` merge steps are certified at the gains the synthesis chose
    (the spec's where given); ``first_uncertified`` is the first that is not (None: all are);
    ``final_rate`` / ``final_certified``: the final formation (``dynamics.stability``, with a
    re-checked certificate).
    """

    case: str
    step: StepHealth
    steps_certified: int
    steps: int
    first_uncertified: int | None
    final_rate: float | None
    final_certified: bool
    gains: tuple[float | None, ...] = field(default=(), repr=False)


@dataclass(frozen=True)
class Alternative:
    """One evaluated alternative for a problem step (``rank`` is 1-based, after ranking)."""

    kind: str
    description: str
    change: Change
    evidence: Evidence
    fixes_step: bool
    fixes_all: bool
    move: MoveSearch | None = None
    rank: int = 0
    formation: Formation | None = field(default=None, compare=False, repr=False)
    target: np.ndarray | None = field(default=None, compare=False, repr=False)


@dataclass(frozen=True)
class Rejected:
    """A candidate that was not evaluated (structure broken) or not found (no move)."""

    kind: str
    description: str
    reason: str


@dataclass(frozen=True)
class StepProblem:
    """A merge step with a problem and, when ``advised``, its ranked alternatives."""

    step: int
    agents: tuple[int, ...]
    case: str
    health: StepHealth
    advised: bool
    reason: str
    alternatives: tuple[Alternative, ...] = ()
    rejected: tuple[Rejected, ...] = ()
    seconds: float = 0.0


@dataclass(frozen=True)
class AdviceResult:
    """Everything ``hetform advise`` reports on one formation.

    ``gains`` is the synthesis of the formation as given; ``problems`` its problem steps in
    merge order; ``thresholds`` the constants the tests used.
    """

    path: str
    formation: Formation
    merge: MergeResult
    gains: GainsResult
    problems: tuple[StepProblem, ...]
    search_range: tuple[float, float]
    thresholds: dict[str, float]
    notes: tuple[str, ...] = ()
    seconds: float = 0.0
    target: np.ndarray | None = field(default=None, compare=False, repr=False)

    @property
    def advice_given(self) -> bool:
        """Some step has a problem (``hetform advise`` exits 1)."""
        return bool(self.problems)

    def problem(self, step: int) -> StepProblem:
        """The problem of merge step ``step`` (KeyError when it has none)."""
        for p in self.problems:
            if p.step == step:
                return p
        raise KeyError(step)


# ------------------------------------------------------------------ the context of one run
@dataclass
class RunContext:
    """The formation as given, analysed once: what every alternative is compared with."""

    f: Formation
    T: np.ndarray
    mer: MergeResult
    res: GainsResult
    opts: AdviseOptions
    persistent: bool
    prefix: list[list[int]]  # agents placed after each step, in merge order
    ratios: list[float | None]  # shape ratio after each step
    ref: float  # the reference gain of the fast paths (median of the spec's gains, else 1)

    @property
    def lo(self) -> float:
        return self.res.search_range[0]

    @property
    def hi(self) -> float:
        return self.res.search_range[1]


# ------------------------------------------------------------------ measuring a step
def shape_ratio(formation: Formation, target: np.ndarray, agents: Sequence[int]) -> float | None:
    """``sigma_min / sigma_max`` (non-zero singular values) of the rigidity matrix of the
    sub-formation on ``agents`` at ``target``; 0 when rank deficient; None when not computed.

    The rank and singular values are ``hetform check``'s (:func:`rank_at_shape`, with
    ``agents`` in the given order as the construction order).
    """
    sub, keep = formation.sub(agents)
    new_of = {old: k for k, old in enumerate(keep)}
    gen = generic_rigidity(sub)
    if not gen.rigid:
        return None
    try:
        inf, _ = rank_at_shape(sub, gen, target[keep], tuple(new_of[a] for a in agents))
    except (HetformError, ValueError):
        return 0.0
    if inf is None:
        return None
    if not inf.rigid:
        return 0.0
    if inf.smallest_nonzero is None or not inf.sigma_max:
        return None
    return float(inf.smallest_nonzero / inf.sigma_max)


def step_system(
    formation: Formation,
    target: np.ndarray,
    agents: Sequence[int],
    free: dict[int, float],
    gains: Sequence[float | None],
) -> StepSystem | None:
    """The pencil ``A(k)`` of the merged formation on ``agents``: ``free`` edges share ``k``
    (with their weights), every other edge among ``agents`` at ``gains`` (None: a gain is
    missing)."""
    inside = set(agents)
    fixed: dict[int, float] = {}
    for k, e in enumerate(formation.edges):
        if e.tail in inside and e.head in inside and k not in free:
            g = gains[k]
            if g is None:
                return None
            fixed[k] = float(g)
    unit_blocks = edge_blocks(formation, target, np.ones(formation.m))
    return StepSystem(formation, target, list(agents), fixed, dict(free), unit_blocks)


def step_health(
    base: RunContext,
    f: Formation,
    T: np.ndarray,
    mer: MergeResult,
    res: GainsResult,
    s: int,
    ratio: float | None = None,
    fresh: bool = False,
) -> StepHealth:
    """Step ``s`` of a synthesis ``res`` measured and diagnosed (``fresh``: its shape ratio is
    ``ratio``, else the base's; the ratio before it is always the base's: earlier steps are
    never changed)."""
    st = res.steps[s]
    prev = res.steps[s - 1].rate if s else None
    best_k = best = None
    if s and st.free_edges:
        sysm = step_system(f, T, base.prefix[s], dict(zip(st.free_edges, st.weights)), res.gains)
        if sysm is not None:
            best_k, best = sysm.best_rate(base.lo, base.hi)
    ratio = ratio if fresh else base.ratios[s]
    before = base.ratios[s - 1] if s else None
    kinds, msgs = problem_tests(base.opts, st.stabilizing_intervals, st, best, prev, ratio, before)
    return StepHealth(
        intervals=st.stabilizing_intervals,
        min_gain_status=st.min_gain_status,
        exact_min_gain=st.exact_min_gain,
        gain=st.gain,
        gain_source=st.gain_source,
        rate=st.rate,
        certified=st.certified,
        best_rate=best,
        best_rate_gain=best_k,
        previous_rate=prev,
        shape_ratio=ratio,
        previous_shape_ratio=before,
        problems=kinds,
        messages=msgs,
    )


def problem_tests(
    opts: AdviseOptions,
    intervals: Sequence[Interval],
    st: StepGains | None,  # None: the move search (no gain chosen yet)
    best: float | None,
    prev: float | None,
    ratio: float | None,
    before: float | None,
) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The problem kinds of a step and one message per kind (the module docstring's tests)."""
    kinds: list[str] = []
    msgs: list[str] = []
    if not intervals:
        kinds.append("no-stabilizing-gain")
        msgs.append("no gain in the search range stabilizes the merged formation")
    elif st is not None and not st.certified and st.gain_source != "fixed":
        inside = st.gain is not None and any(iv.contains(st.gain) for iv in intervals)
        if st.gain_source == "spec" and not inside:
            kinds.append("given-gain")
            msgs.append(f"the spec's gain {st.gain:g} is outside the stabilizing set")
        else:
            kinds.append("not-certified")
            msgs.append("the chosen gain's certificate fails its re-check")
    if (
        intervals
        and best is not None
        and prev is not None
        and prev > 0
        and best < opts.small_margin_ratio * prev
    ):
        kinds.append("small-margin")
        msgs.append(
            f"the best decay rate over the gain range, {best:.4g}, is below "
            f"{opts.small_margin_ratio:g} x {prev:.4g}, the rate before the step"
        )
    if (
        ratio is not None
        and ratio < opts.near_degenerate_rtol
        and (before is None or ratio < before)
    ):
        kinds.append("near-degenerate")
        msgs.append(
            "the shape after the step is degenerate (rank deficient)"
            if ratio == 0
            else f"the shape after the step is close to degenerate: singular value ratio "
            f"{ratio:.3g} < {opts.near_degenerate_rtol:g}"
            + ("" if before is None else f" (before the step {before:.3g})")
        )
    return tuple(kinds), tuple(msgs)
