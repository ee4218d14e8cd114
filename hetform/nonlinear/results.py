"""What the nonlinear simulation returns: the outcomes, one run, an ensemble, a basin sweep.

Re-exported by :mod:`hetform.nonlinear.simulate` (where the outcomes are defined in prose).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hetform.nonlinear.equilibria import Classification

OUTCOMES = ("desired", "realization", "undesired", "moving", "unsettled")


@dataclass(frozen=True)
class RunResult:
    """One simulated run.

    Attributes
    ----------
    outcome : str
        One of :data:`OUTCOMES`.
    time : float or None
        Time to converge (first sample after which every error stays ``<= tol``);
        None when it did not converge.
    final_error : float
        Largest constraint error at the end.
    t_final : float
        Time the run was integrated to (retirement or horizon).
    final : ndarray, shape (n, 2)
        Final positions.
    velocity : ndarray, shape (2,)
        Mean agent velocity at the end.
    reason : str
        One line: why this outcome.
    classification : Classification or None
        Of the final state (or of the equilibrium it was snapped to).
    stable : bool or None
        Local stability of the equilibrium / realization reached (None: unsettled).
    """

    outcome: str
    time: float | None
    final_error: float
    t_final: float
    final: np.ndarray
    velocity: np.ndarray
    reason: str
    classification: Classification | None = None
    stable: bool | None = None

    @property
    def cause(self) -> str | None:
        """For ``unsettled`` runs: ``collision``, ``blow-up``, ``horizon`` or ``failed``."""
        if self.outcome != "unsettled":
            return None
        for word, cause in (
            ("collision", "collision"),
            ("blow-up", "blow-up"),
            ("integration failed", "failed"),
        ):
            if self.reason.startswith(word):
                return cause
        return "horizon"


@dataclass(frozen=True)
class SimulationResult:
    """An ensemble of runs and its summary."""

    runs: tuple[RunResult, ...]
    summary: dict[str, float]
    sigma: float | None
    seed: int | None
    t_end: float
    tol: float
    wall_time: float
    vectorized: bool
    method: str
    trajectories: tuple[np.ndarray, ...] = ()
    times: tuple[np.ndarray, ...] = ()
    tolerances: dict[str, float] = field(default_factory=dict)

    @property
    def cost_per_run(self) -> float:
        """Wall seconds per run."""
        return self.wall_time / max(len(self.runs), 1)


@dataclass(frozen=True)
class SweepResult:
    """Fraction of each outcome per perturbation size."""

    sigmas: tuple[float, ...]
    results: tuple[SimulationResult, ...]
    largest_certain: float | None

    @property
    def fractions(self) -> dict[str, list[float]]:
        return {o: [r.summary[o] for r in self.results] for o in OUTCOMES}
