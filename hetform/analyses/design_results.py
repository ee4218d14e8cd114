"""What :func:`hetform.analyses.design.design` takes and returns, and its constants.

Options (:class:`DesignOptions`), the designed steps (:class:`DesignStep`, :class:`DesignedEdge`,
the runner-up :class:`Choice`), the agents not joined (:class:`Unjoined`) and the whole result
(:class:`DesignResult`): data only (frozen dataclasses); the construction is in
:mod:`hetform.analyses.design`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hetform.core.model import Finding, Formation
from hetform.dynamics import Stability
from hetform.synthesis import Interval, StepStability

#: Candidate neighbours of a joining agent: its this many nearest placed agents.
NEIGHBOURS = 6
#: The next step is the best one of the this many unplaced agents nearest to the placed ones.
FRONTIER = 4
#: Two candidates' margins within this relative difference count as equal (then the
#: conditioning decides): the margins of interconnection steps are computed eigenvalues.
MARGIN_RTOL = 1e-6
#: Two candidates' ``|sin|`` within this count as equal (then the shorter edges decide).
SIN_TIE = 1e-9
#: Two agents closer than this fraction of the set's diameter hold one position.
COINCIDENT_RTOL = 1e-9

STATUS_DESIGNED = "designed"
STATUS_INCOMPLETE = "incomplete"
STATUS_FAILED = "failed"
STATUS_ERROR = "error"


@dataclass(frozen=True)
class DesignOptions:
    """What a caller asks of :func:`design` beyond the agents file.

    ``neighbours``: candidate neighbours per joining agent (:data:`NEIGHBOURS`); ``frontier``:
    how many of the unplaced agents nearest to the placed ones compete for the next step
    (:data:`FRONTIER`; 1: strictly nearest first);
    ``gain_range`` and ``min_rate`` override the file's ``design:`` section (default range
    ``synthesis.settings.SEARCH_RANGE``; no rate required); ``recheck``: re-check the
    designed formation with other code at the end (module docstring, point 5).
    """

    neighbours: int = NEIGHBOURS
    frontier: int = FRONTIER
    gain_range: tuple[float, float] | None = None
    min_rate: float | None = None
    recheck: bool = True

    def __post_init__(self) -> None:
        if self.neighbours < 2:
            raise ValueError(f"neighbours must be at least 2, not {self.neighbours}")
        if self.frontier < 1:
            raise ValueError(f"frontier must be at least 1, not {self.frontier}")
        if self.gain_range is not None and not (0 < self.gain_range[0] < self.gain_range[1]):
            raise ValueError("gain_range must be (lo, hi) with 0 < lo < hi")
        if self.min_rate is not None and not self.min_rate > 0:
            raise ValueError("min_rate must be positive")


@dataclass(frozen=True)
class DesignedEdge:
    """An edge of the design: ``tail -> head`` (agent ids), its constraint and gain;
    ``fixed`` when the input gave it."""

    tail: str
    head: str
    kind: str
    distance: float | None
    bearing: tuple[float, float] | None
    gain: float
    fixed: bool = False

    @property
    def key(self) -> str:
        return f"{self.tail}->{self.head}"


@dataclass(frozen=True)
class Choice:
    """A candidate step and its score: the evidence beside the step chosen."""

    case: str
    via: tuple[str, ...]
    edges: tuple[str, ...]
    gain: float | None
    margin: float | None
    sin: float
    reaches_min_rate: bool
    problem: str = ""


@dataclass(frozen=True)
class DesignStep:
    """One merge step of the design.

    ``margin``: decay rate of the blocks the step changes at ``gain``; ``rate``: decay rate
    of the merged formation after the step (the smaller of ``margin`` and the untouched
    blocks' rates); ``intervals``: stabilizing gains of the step's shared gain in the search
    range; ``rate_intervals``: those reaching ``min_rate``; ``certified``: the gain lies
    inside an interval and the merged formation's certificate passed its re-check;
    ``candidates`` / ``usable``: how many candidate steps were evaluated and could be used;
    ``runner_up``: the best of the others.
    """

    index: int
    agents: tuple[str, ...]
    case: str
    via: tuple[str, ...]
    edges: tuple[DesignedEdge, ...]
    gain: float | None
    gain_source: str
    intervals: tuple[Interval, ...]
    rate_intervals: tuple[Interval, ...]
    margin: float
    rate: float
    sin: float
    method: str
    certified: bool
    candidates: int = 1
    usable: int = 1
    runner_up: Choice | None = None


@dataclass(frozen=True)
class Unjoined:
    """An agent no paper case could join, and why."""

    agent: str
    reason: str


@dataclass(frozen=True)
class Settings:
    """The options as used: candidate neighbours, frontier, gain range, required rate,
    reference gain."""

    neighbours: int
    frontier: int
    gain_range: tuple[float, float]
    min_rate: float | None
    ref_gain: float


@dataclass(frozen=True)
class DesignResult:
    """What :func:`design` returns.

    ``status``: ``designed`` (every agent joined, every check passed), ``incomplete`` (some
    agent could not join: :attr:`unjoined`; the others are designed), ``failed`` (a
    certificate or re-check failed: a finding says which) or ``error`` (the input is invalid:
    the findings, nothing designed).  ``formation`` is the designed formation (the joined
    agents, in input order; edges in step order, with gains and the merge order), ``target``
    its positions.  ``final``, ``recheck`` and ``cases_agree`` are the re-checks of the
    module docstring's point 5 (None / empty when not run).  ``dropped_edges``: fixed edges
    not kept because an end did not join.
    """

    path: str
    name: str
    status: str
    findings: tuple[Finding, ...]
    settings: Settings | None = None
    steps: tuple[DesignStep, ...] = ()
    unjoined: tuple[Unjoined, ...] = ()
    dropped_edges: tuple[str, ...] = ()
    formation: Formation | None = None
    target: np.ndarray | None = field(default=None, compare=False)
    final: Stability | None = None
    recheck: tuple[StepStability, ...] = ()
    cases_agree: bool | None = None
    seconds: float = 0.0

    @property
    def complete(self) -> bool:
        return self.status == STATUS_DESIGNED or (
            self.status == STATUS_FAILED and not self.unjoined and self.formation is not None
        )

    @property
    def worst_margin(self) -> float | None:
        """The smallest step margin (None without steps)."""
        return min((s.margin for s in self.steps), default=None)

    @property
    def rate(self) -> float | None:
        """The designed formation's decay rate (the re-check's when run, else the last step's)."""
        if self.final is not None and self.final.rate is not None:
            return float(self.final.rate)
        return self.steps[-1].rate if self.steps else None
