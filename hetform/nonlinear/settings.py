"""Tolerances and limits of the nonlinear simulation: every constant of :mod:`hetform.nonlinear.simulate`, defined once.

:mod:`hetform.nonlinear.simulate` re-exports them (``simulate.RTOL`` and so on); the
integration engine (:mod:`hetform.nonlinear.engine`) reads them from here.
"""

from __future__ import annotations

#: Converged: every constraint error (relative for distances, absolute for unit
#: bearings; ``constraints.constraint_errors``) at most this.
CONVERGE_TOL = 1e-3
#: A run is retired as converged once every error is below ``RETIRE_FACTOR * tol``
#: and the realization it approaches is linearly stable (it stays: Sec. 4 of the theory).
RETIRE_FACTOR = 0.1
#: The shape is still when ``max_i |u_i - mean_j u_j| <= STILL_RTOL * vscale``.  Above the
#: noise floor of the explicit integrator at an equilibrium (about ``|lambda_max| * atol``,
#: ~3e-7 relative for the six-agent example at the default tolerances); a still run is
#: only classified after root finding confirms an equilibrium within ``SNAP_RTOL``.
STILL_RTOL = 1e-5
#: A still run is explained by the equilibrium found by root finding from it when that
#: equilibrium is within ``SNAP_RTOL * diameter`` of the final positions.
SNAP_RTOL = 1e-3
#: Blow-up: the configuration's diameter exceeds this many times the target's.
BLOWUP_FACTOR = 1e3
#: Integration tolerances of one run: ``rtol`` and ``atol = ATOL_REL * diameter``.
RTOL = 1e-7
ATOL_REL = 1e-9
#: Integrator for non-stiff problems (explicit steps are far cheaper on stacked systems;
#: the paper's six-agent example has stiffness ratio ~500 and |lambda_max| t_end ~ 1e4).
METHOD = "RK45"
#: Integrator for stiff problems, with the analytic sparse block-diagonal Jacobian.
STIFF_METHOD = "BDF"
#: Automatic choice: the stiff integrator when ``|lambda_max(J)| * t_end`` at the target
#: (about the number of steps an explicit method needs for stability) exceeds this.
STIFF_STEPS = 3e4
#: Default horizon: ``HORIZON_RATES / rate`` (certified decay rate of the target),
#: capped at ``HORIZON_CAP / min gain``; ``HORIZON_CAP / min gain`` when not stable.
HORIZON_RATES = 20.0
HORIZON_CAP = 1e4
#: The horizon is integrated in this many chunks (retirement checks between them),
#: each sampled at ``SAMPLES`` points (errors; trajectories when recorded).
CHUNKS = 40
SAMPLES = 10
#: The chunk boundaries are geometric from ``FIRST_CHUNK * t_end`` to ``t_end`` (after 0),
#: so the sample spacing (time-to-converge resolution) is about 2 % of the time itself.
FIRST_CHUNK = 1e-3
#: A run stops as a collision when a bearing edge gets shorter than this fraction of its
#: target length (a terminal event of the integrator; near it the bearing law chatters).
COLLISION_EVENT = 1e-3
#: Field evaluations allowed in one ``solve_ivp`` call before the runs are split up and
#: a run that alone exceeds it is reported as unsettled (integration failed).
NFEV_BUDGET = 200_000
#: A vectorised ensemble is integrated in batches of at most this many unknowns (runs x 2n):
#: stacking removes Python overhead per step, but every run of a batch takes the steps its
#: hardest run needs, and the solver's work arrays grow with the batch; batching bounds both
#: (40 runs per batch at 100 agents, 682 at six).  Measured, 200 runs of a 100-agent
#: formation: batches of 40 0.083 s per run, one stack of 200 0.085 s, one run at a time 0.20 s.
BATCH_STATE = 8192
#: Default ``--sweep`` perturbation sizes (relative to the target's diameter).
DEFAULT_SIGMAS = (0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0)
