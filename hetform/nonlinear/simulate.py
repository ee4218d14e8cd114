"""Nonlinear simulation of the closed loop: ensembles of runs, outcomes, basin sweeps.

The closed loop ``p_i' = u_i(p)`` (docs/theory.md, "Model"; the vectorised field
:class:`hetform.nonlinear.equilibria.Field`, equal to :func:`hetform.dynamics.velocity`) is
integrated with ``scipy.integrate.solve_ivp`` from many initial configurations.
All runs of an ensemble are stacked into one ODE system of size ``R * 2n`` and
integrated together in chunks of time; after each chunk the runs that settled are
retired, so the system shrinks as runs finish.

Per-component accuracy in a stacked system.  ``solve_ivp`` controls the RMS of the
scaled local error over the whole state; with ``R`` runs stacked the tolerances
are divided by ``sqrt(R)``, which bounds every component's local error by what a
single run would get at the stated ``rtol``/``atol``.

Outcome of a run (classification shared with ``hetform equilibria``,
:func:`hetform.nonlinear.equilibria.classify`):

* ``desired`` -- every constraint error ``<= tol`` and the nearest realization
  (after the class's trivial motions) is the selected target;
* ``realization`` -- every constraint error ``<= tol``, nearest to another
  realization (e.g. a flip);
* ``undesired`` -- the shape stopped changing (shape speed
  ``max_i |u_i - mean u| <= STILL_RTOL * vscale``), common velocity ~ 0, some
  constraint violated; refined by root finding to the equilibrium it sits on;
* ``moving`` -- the shape stopped changing with a nonzero common velocity;
* ``unsettled`` -- none of these by the horizon; ``reason`` says whether it was
  still moving, collided (two agents of a bearing edge met) or blew up.

A run is retired early when (a) every constraint error is below
``RETIRE_FACTOR * tol`` and the realization it approaches is locally stable, or
(b) its shape is still.  The time to converge is the first sample time after
which every constraint error stays ``<= tol`` (samples at geometric chunk
boundaries, ``SAMPLES`` per chunk: a resolution of about 2 % of the time itself).
"""

from __future__ import annotations

import time as _time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.integrate

from hetform.core.errors import SpecError
from hetform.core.model import Formation
from hetform.dynamics import jacobian, stability
from hetform.geometry.shape import ShapeResult, diameter, shape_and_target
from hetform.io import strict_yaml as _yaml
from hetform.nonlinear.equilibria import (
    KIND_DESIRED,
    KIND_REALIZATION,
    Classification,
    Field,
    classify,
    local_stability,
    refine,
)

__all__ = [
    "OUTCOMES",
    "RunResult",
    "SimulationResult",
    "SweepResult",
    "choose_method",
    "default_horizon",
    "load_initial",
    "perturbed_starts",
    "simulate",
    "sweep",
]

# ----------------------------------------------------------------- tolerances
#: Converged: every constraint error (relative for distances, absolute for unit
#: bearings; ``shape.constraint_errors``) at most this.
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

OUTCOMES = ("desired", "realization", "undesired", "moving", "unsettled")


# ------------------------------------------------------------------ results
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


# ----------------------------------------------------------------- set-up
def default_horizon(formation: Formation, target: np.ndarray, fld: Field) -> float:
    """``HORIZON_RATES / rate`` capped at ``HORIZON_CAP / min gain`` (see the constants)."""
    kmin = float(np.min(np.abs(fld.gains))) if fld.m else 1.0
    cap = HORIZON_CAP / max(kmin, 1e-12)
    st = stability(formation, target, fld.gains, certify=False)
    if st.stable and st.rate > 0:
        return float(min(HORIZON_RATES / st.rate, cap))
    return float(cap)


def perturbed_starts(target: np.ndarray, sigma: float, runs: int, seed: int) -> np.ndarray:
    """``target + sigma * diameter * N(0, 1)`` per coordinate, shape ``(runs, n, 2)``.

    ``sigma`` is relative to the target's diameter (largest extent).  The normal draws
    depend only on ``(seed, runs, n)``, so a sweep over ``sigma`` with one seed scales
    the same perturbations (common random numbers).
    """
    rng = np.random.default_rng(seed)
    noise = rng.standard_normal((runs,) + target.shape)
    return target[None] + sigma * diameter(target) * noise


def load_initial(path: str, text: str, formation: Formation) -> np.ndarray:
    """Initial positions from a YAML or JSON mapping ``agent id -> [x, y]``, shape (n, 2).

    Read with the spec's strict YAML reader (JSON is YAML).  Every agent must be
    given exactly once.

    Raises
    ------
    SpecError
        With the file, line and column and what to write instead.
    """
    findings: list = []
    root = _yaml.compose(text, findings)

    def fail(msg: str, node: _yaml.Node | None = None, rule: str = "initial-invalid") -> SpecError:
        return SpecError(
            msg,
            path=path,
            line=None if node is None else node.line,
            column=None if node is None else node.column,
            rule=rule,
        )

    if findings:
        f0 = findings[0]
        raise SpecError(f0.message, path=path, line=f0.line, column=f0.column, rule=f0.rule)
    example = "write a mapping `agent id: [x, y]`, e.g. `" + (
        f"{formation.ids[0]}: [0.0, 0.0]`" if formation.n else "A: [0.0, 0.0]`"
    )
    if root is None:
        raise fail(f"the file is empty; {example}")
    if not isinstance(root, _yaml.Map):
        raise fail(
            f"expected a mapping of agent positions, got {_yaml.describe(root)}; {example}", root
        )
    out = np.full((formation.n, 2), np.nan)
    known = set(formation.ids)
    for key, knode, vnode in root.entries:
        if key not in known:
            hint = ", ".join(formation.ids[:10])
            raise fail(f"unknown agent {_yaml.quoted(str(key))}; the agents are {hint}", knode)
        if not isinstance(vnode, _yaml.Seq) or len(vnode.items) != 2:
            raise fail(
                f"the position of {key} must be a list of two numbers [x, y], got "
                f"{_yaml.describe(vnode)}",
                vnode,
            )
        xy = []
        for item in vnode.items:
            val, problem = _yaml.as_number(item, f"a coordinate of {key}")
            if problem is not None or val is None:
                msg = problem.message if problem is not None else "not a number"
                raise fail(msg, item)
            xy.append(float(val))
        out[formation.index(key)] = xy
    missing = [formation.ids[i] for i in range(formation.n) if not np.isfinite(out[i]).all()]
    if missing:
        raise fail(f"no position for {', '.join(missing[:10])}; every agent needs one", root)
    return out


def choose_method(formation: Formation, target: np.ndarray, fld: Field, t_end: float) -> str:
    """``STIFF_METHOD`` when ``|lambda_max(J(target))| * t_end > STIFF_STEPS``, else ``METHOD``."""
    J = np.asarray(jacobian(formation, target, fld.gains))
    if J.shape[0] <= 400:
        lam = float(np.abs(np.linalg.eigvals(J)).max()) if J.size else 0.0
    else:
        lam = float(np.abs(J).sum(axis=0).max())  # |J|_1 >= spectral radius
    return STIFF_METHOD if lam * t_end > STIFF_STEPS else METHOD


# ------------------------------------------------------------- integration
@dataclass
class _Run:
    t: list[float]
    err: list[float]
    traj: list[np.ndarray]
    done: RunResult | None = None


def _settle_time(ts: Sequence[float], errs: Sequence[float], tol: float) -> float | None:
    e = np.asarray(errs)
    if not e.size or e[-1] > tol:
        return None
    above = np.flatnonzero(e > tol)
    return float(ts[0]) if not above.size else float(ts[above[-1] + 1])


class _Engine:
    def __init__(
        self,
        formation: Formation,
        fld: Field,
        shape: ShapeResult,
        tol: float,
        rtol: float,
        atol: float,
        method: str = METHOD,
    ) -> None:
        self.formation, self.fld, self.shape = formation, fld, shape
        self.tol, self.rtol, self.atol = tol, rtol, atol
        self.method = method
        self.n = formation.n
        self.d = diameter(fld.target)
        self._stable_real: dict[int, bool] = {}

    def _real_stable(self, k: int | None) -> bool:
        if k is None:
            return True
        if k not in self._stable_real:
            q = self.shape.realizations[k]
            self._stable_real[k] = local_stability(self.formation, self.fld, q)[0]
        return self._stable_real[k]

    def _finish(self, X: np.ndarray, t: float, run: _Run, horizon: bool) -> RunResult | None:
        """The outcome of a run at state ``X`` and time ``t``, or None to keep going."""
        fld = self.fld
        err = fld.errors(X)
        emax = float(err.max()) if err.size else 0.0
        u = fld(X)
        v = u.mean(axis=0)
        shape_speed = float(np.abs(u - v).max()) / fld.vscale
        settle = _settle_time(run.t, run.err, self.tol)
        if bool(fld.collided(X)):
            return RunResult(
                "unsettled",
                None,
                emax,
                t,
                X,
                v,
                "collision: two agents of a bearing edge met (bearing undefined)",
            )
        if not np.isfinite(X).all() or diameter(X) > BLOWUP_FACTOR * self.d:
            return RunResult(
                "unsettled",
                None,
                emax,
                t,
                X,
                v,
                f"blow-up: the diameter exceeded {BLOWUP_FACTOR:g} x the target's",
            )
        if emax <= (self.tol if horizon else RETIRE_FACTOR * self.tol):
            c = classify(self.formation, fld, X, v, self.shape, tol=self.tol)
            st = self._real_stable(c.realization)
            if st or horizon:
                return RunResult(
                    c.kind,
                    settle,
                    emax,
                    t,
                    X,
                    v,
                    f"every constraint error <= {self.tol:g}"
                    + (
                        ""
                        if c.kind == KIND_DESIRED or c.realization is None
                        else f" (realization #{c.realization})"
                    ),
                    c,
                    st,
                )
        if shape_speed <= STILL_RTOL and emax <= self.tol:
            # still, within the tolerance of a realization that is linearly stable: converged
            # (no root finding needed; the realization's stability is computed once and cached)
            c = classify(self.formation, fld, X, v, self.shape, tol=self.tol)
            if c.kind in (KIND_DESIRED, KIND_REALIZATION) and self._real_stable(c.realization):
                return RunResult(
                    c.kind,
                    settle,
                    emax,
                    t,
                    X,
                    v,
                    f"every constraint error <= {self.tol:g} and the shape is still (speed "
                    f"{shape_speed:.1e} x vscale) near a stable realization"
                    + (
                        ""
                        if c.kind == KIND_DESIRED or c.realization is None
                        else f" (realization #{c.realization})"
                    ),
                    c,
                    True,
                )
        if shape_speed <= STILL_RTOL or horizon:
            p, ve, res, ok = refine(fld, X, v)
            if ok and float(np.max(np.hypot(*(p - p[0] - (X - X[0])).T))) <= SNAP_RTOL * self.d:
                c = classify(self.formation, fld, p, ve, self.shape)
                st, alpha, _ = local_stability(self.formation, fld, p)
                kind = (
                    c.kind
                    if c.kind in (KIND_DESIRED, KIND_REALIZATION)
                    else ("moving" if c.moving else "undesired")
                )
                why = (
                    f"the shape is {'still' if shape_speed <= STILL_RTOL else 'nearly still'} "
                    f"(speed {shape_speed:.1e} x vscale) at a relative equilibrium "
                    f"(residual {res:.1e}, spectral abscissa {alpha:.4g})"
                )
                if st or horizon:
                    return RunResult(
                        kind,
                        settle if kind in (KIND_DESIRED, KIND_REALIZATION) else None,
                        emax,
                        t,
                        X,
                        ve,
                        why,
                        c,
                        st,
                    )
        if horizon:
            return RunResult(
                "unsettled",
                None,
                emax,
                t,
                X,
                v,
                f"not settled by t = {t:.4g} (largest constraint error {emax:.3g}, "
                f"shape speed {shape_speed:.2e} x vscale)",
            )
        return None

    def _ratio(self, X: np.ndarray) -> np.ndarray:
        """Smallest bearing-edge length over its target length, per run (inf: no bearing)."""
        b = ~self.fld.is_dist
        if not b.any():
            return np.full(X.shape[0], np.inf)
        return (self.fld.edge_lengths(X)[..., b] / self.fld.zstar[b]).min(axis=-1)

    def _solve(self, X: np.ndarray, t0: float, t1: float, ts: np.ndarray):  # type: ignore[no-untyped-def]
        """One solve_ivp call on the stacked runs ``X``; stops at the first collision event."""
        fld, n = self.fld, self.n
        Rb = X.shape[0]
        scale = np.sqrt(Rb)
        count = [0]

        def fun(_t: float, y: np.ndarray) -> np.ndarray:
            count[0] += 1
            if count[0] > NFEV_BUDGET:
                raise _Budget
            return fld(y.reshape(Rb, n, 2)).ravel()

        def ev(_t: float, y: np.ndarray) -> float:
            return float(self._ratio(y.reshape(Rb, n, 2)).min()) - COLLISION_EVENT

        ev.terminal = True  # type: ignore[attr-defined]
        ev.direction = -1  # type: ignore[attr-defined]
        events = ev if (~fld.is_dist).any() else None
        extra: dict[str, object] = {}
        if self.method != METHOD:
            extra["jac"] = lambda _t, y: fld.jacobian_stacked(y.reshape(Rb, n, 2))
        with np.errstate(all="ignore"):
            return scipy.integrate.solve_ivp(
                fun,
                (t0, t1),
                X.ravel(),
                method=self.method,
                t_eval=ts,
                events=events,
                rtol=self.rtol / scale,
                atol=self.atol / scale,
                **extra,
            )

    def _advance(
        self, X: np.ndarray, t0: float, t1: float, ts: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, list[str]]:
        """Integrate the stacked runs ``X`` (Ra, n, 2) from ``t0`` to ``t1``, sampled at ``ts``.

        Returns ``(Y, hit, why)``: samples ``(S, Ra, n, 2)`` (the last row is the state at
        ``t1``, or at the stop for a run that stopped), the stop time per run (nan: reached
        ``t1``) and why it stopped.  A run stops at a collision (a bearing edge shorter than
        ``COLLISION_EVENT`` of its target length: a terminal event, the other runs go on)
        or when it alone exhausts the step budget.
        """
        n = self.n
        Ra = X.shape[0]
        Y = np.full((ts.size, Ra, n, 2), np.nan)
        hit = np.full(Ra, np.nan)
        why = [""] * Ra
        cur = X.astype(float).copy()
        alive = np.arange(Ra)
        tcur = t0
        pre = self._ratio(cur) <= COLLISION_EVENT
        for a in np.flatnonzero(pre):
            hit[a], why[a] = t0, self._collision_text(cur[a], t0)
        alive = alive[~pre]
        while alive.size and tcur < t1:
            sel = ts > tcur
            try:
                sol = self._solve(cur[alive], tcur, t1, ts[sel])
            except _Budget:
                sol = None
            if sol is None or sol.status == -1:
                if alive.size == 1:
                    a0 = int(alive[0])
                    msg = (
                        "too many steps (stiff, or the field chatters)"
                        if sol is None
                        else sol.message
                    )
                    hit[a0], why[a0] = tcur, f"integration failed at t = {tcur:.4g}: {msg}"
                    Y[-1, a0] = cur[a0]
                    break
                # one bad run must not stop the others: integrate them one at a time
                for a in alive:
                    Ys, hs, ws = self._advance(cur[a : a + 1], tcur, t1, ts[sel])
                    Y[np.flatnonzero(sel), a] = Ys[:, 0]
                    hit[a], why[a] = hs[0], ws[0]
                    if np.isfinite(hs[0]):
                        Y[-1, a] = Ys[-1, 0]
                break
            t_got = np.asarray(sol.t, dtype=float).reshape(-1)
            idx = np.flatnonzero(sel)[: t_got.size]
            if t_got.size:
                y_got = np.asarray(sol.y, dtype=float).reshape(-1, t_got.size)
                Y[idx[:, None], alive[None, :]] = y_got.T.reshape(t_got.size, alive.size, n, 2)
            if sol.status == 1:
                te = float(sol.t_events[0][0])
                ye = sol.y_events[0][0].reshape(alive.size, n, 2)
                r = self._ratio(ye)
                stopped = r <= max(COLLISION_EVENT * (1 + 1e-6), float(r.min()))
                cur[alive] = ye
                for a in alive[stopped]:
                    hit[a], why[a] = te, self._collision_text(cur[a], te)
                    Y[-1, a] = cur[a]
                alive = alive[~stopped]
                tcur = te
            else:
                cur[alive] = np.asarray(sol.y)[:, -1].reshape(alive.size, n, 2)
                break
        return Y, hit, why

    def _collision_text(self, X: np.ndarray, t: float) -> str:
        fld, f = self.fld, self.formation
        b = np.flatnonzero(~fld.is_dist)
        k = int(b[np.argmin(fld.edge_lengths(X)[b] / fld.zstar[b])])
        return (
            f"collision at t = {t:.4g}: the agents of bearing edge {f.edge_key(f.edges[k])} "
            f"came within {COLLISION_EVENT:g} of its target length (bearing undefined)"
        )

    def run(
        self,
        X0: np.ndarray,
        t_end: float,
        *,
        record: int = 0,
        progress: Callable[[float, float], None] | None = None,
    ) -> tuple[list[RunResult], list[np.ndarray], list[np.ndarray]]:
        R = X0.shape[0]
        fld = self.fld
        runs = [
            _Run(
                [0.0],
                [float(fld.errors(X0[r]).max(initial=0.0))],
                [X0[r].copy()] if r < record else [],
            )
            for r in range(R)
        ]
        state = X0.astype(float).copy()
        active = np.arange(R)
        # geometric chunks: fine sampling of the fast transient, coarse of the slow tail
        edges = np.concatenate([[0.0], np.geomspace(t_end * FIRST_CHUNK, t_end, CHUNKS)])
        for c in range(CHUNKS):
            if not active.size:
                break
            t0, t1 = float(edges[c]), float(edges[c + 1])
            ts = np.linspace(t0, t1, SAMPLES + 1)[1:]
            Y, hit, why = self._advance(state[active], t0, t1, ts)
            for a, r in enumerate(active):
                if np.isfinite(hit[a]):
                    last = Y[-1, a].copy()
                    Y[:, a][ts >= hit[a]] = np.nan
                    runs[r].done = RunResult(
                        "unsettled",
                        None,
                        float(fld.errors(last).max(initial=0.0)),
                        float(hit[a]),
                        last,
                        fld(last).mean(axis=0),
                        why[a],
                    )
            E = fld.errors(Y).max(axis=-1, initial=0.0)  # (S, Ra)
            keep = []
            for a, r in enumerate(active):
                run = runs[r]
                if run.done is not None:
                    ok_s = np.isfinite(E[:, a])
                    run.t.extend(float(x) for x in ts[ok_s])
                    run.err.extend(float(x) for x in E[ok_s, a])
                    if r < record:
                        run.traj.extend(Y[ok_s, a].copy())
                        run.traj.append(run.done.final.copy())
                        run.t.append(run.done.t_final)
                    continue
                run.t.extend(float(x) for x in ts)
                run.err.extend(float(x) for x in E[:, a])
                if r < record:
                    run.traj.extend(Y[:, a].copy())
                state[r] = Y[-1, a]
                run.done = self._finish(state[r], t1, run, c == CHUNKS - 1)
                if run.done is None:
                    keep.append(r)
            active = np.array(keep, dtype=int)
            if progress is not None:
                progress((R - active.size) * t_end + active.size * t1, R * t_end)
        out = [run.done for run in runs]
        assert all(o is not None for o in out)
        trajs = [np.array(runs[r].traj) for r in range(min(record, R))]
        times = [np.array(runs[r].t[: len(runs[r].traj)]) for r in range(min(record, R))]
        return [o for o in out if o is not None], trajs, times


class _Budget(Exception):
    """The integrator exceeded NFEV_BUDGET field evaluations in one call."""


def _summary(runs: Sequence[RunResult]) -> dict[str, float]:
    total = max(len(runs), 1)
    return {o: sum(1 for r in runs if r.outcome == o) / total for o in OUTCOMES}


def simulate(
    formation: Formation,
    initial: np.ndarray,
    *,
    target: np.ndarray | None = None,
    gains: Sequence[float] | np.ndarray | None = None,
    shape: ShapeResult | None = None,
    t_end: float | None = None,
    tol: float = CONVERGE_TOL,
    rtol: float = RTOL,
    atol_rel: float = ATOL_REL,
    vectorized: bool = True,
    method: str | None = None,
    record: int = 0,
    sigma: float | None = None,
    seed: int | None = None,
    progress: Callable[[float, float], None] | None = None,
) -> SimulationResult:
    """Integrate the nonlinear closed loop from each initial configuration and classify the runs.

    Parameters
    ----------
    formation : Formation
    initial : ndarray, shape (R, n, 2) or (n, 2)
        Initial positions of the runs, agents in formation order.
    target : ndarray, optional
        Target shape (default: the realization ``shape.realize`` selects).
    gains : sequence of float or None
        See :func:`hetform.dynamics.resolve_gains`.
    shape : ShapeResult, optional
    t_end : float, optional
        Horizon (default :func:`default_horizon`).
    tol : float
        Convergence tolerance on every constraint error (:data:`CONVERGE_TOL`).
    rtol, atol_rel : float
        Integration tolerances of one run (``atol = atol_rel * diameter``).
    vectorized : bool
        Stack all runs into one ODE system (default) or loop over runs.
    method : str, optional
        ``solve_ivp`` method; default :func:`choose_method` (RK45, or BDF with the
        analytic sparse Jacobian when stiff).
    record : int
        Keep the sampled trajectories of the first ``record`` runs (for plots).
    sigma, seed : optional
        Recorded in the result (how ``initial`` was drawn).
    progress : callable, optional
        ``progress(done, total)`` in run-time units after each chunk.

    Returns
    -------
    SimulationResult
    """
    shape, target = shape_and_target(formation, shape, target)
    X0 = np.asarray(initial, dtype=float)
    if X0.ndim == 2:
        X0 = X0[None]
    if X0.shape[1:] != (formation.n, 2) or not np.isfinite(X0).all():
        raise ValueError(f"initial positions must be finite with shape (R, {formation.n}, 2)")
    fld = Field(formation, target, gains)
    if t_end is None:
        t_end = default_horizon(formation, target, fld)
    if method is None:
        method = choose_method(formation, target, fld, t_end)
    eng = _Engine(formation, fld, shape, tol, rtol, atol_rel * diameter(target), method)
    start = _time.perf_counter()
    if vectorized:
        # stacked in batches: one solve_ivp call per batch of at most BATCH_STATE unknowns
        R = X0.shape[0]
        size = max(1, min(R, BATCH_STATE // (2 * formation.n)))
        runs, trajs, times = [], [], []
        for b0 in range(0, R, size):
            b1 = min(R, b0 + size)

            def in_batch(done: float, total: float, b0: int = b0, b1: int = b1) -> None:
                if progress is not None:
                    progress((b0 + done / total * (b1 - b0)) * t_end, R * t_end)

            o, tr, tm = eng.run(X0[b0:b1], t_end, record=max(0, record - b0), progress=in_batch)
            runs.extend(o)
            trajs.extend(tr)
            times.extend(tm)
    else:
        runs, trajs, times = [], [], []
        R = X0.shape[0]
        for r in range(R):

            def sub(done: float, total: float, r: int = r) -> None:
                if progress is not None:
                    progress(r * t_end + done, R * t_end)

            o, tr, tm = eng.run(X0[r : r + 1], t_end, record=1 if r < record else 0, progress=sub)
            runs.extend(o)
            trajs.extend(tr)
            times.extend(tm)
    wall = _time.perf_counter() - start
    tols = {
        "tol": float(tol),
        "retire_factor": RETIRE_FACTOR,
        "still_rtol": STILL_RTOL,
        "snap_rtol": SNAP_RTOL,
        "blowup_factor": BLOWUP_FACTOR,
        "rtol": float(rtol),
        "atol": float(atol_rel * diameter(target)),
    }
    return SimulationResult(
        tuple(runs),
        _summary(runs),
        sigma,
        seed,
        float(t_end),
        float(tol),
        wall,
        vectorized,
        method,
        tuple(trajs),
        tuple(times),
        tols,
    )


def largest_certain(sigmas: Sequence[float], results: Sequence[SimulationResult]) -> float | None:
    """The largest sigma up to which every run (at it and every smaller sigma) was ``desired``."""
    best = None
    for s, r in sorted(zip(sigmas, results, strict=True), key=lambda x: x[0]):
        if r.summary["desired"] < 1.0:
            break
        best = float(s)
    return best


def sweep(
    formation: Formation,
    sigmas: Sequence[float],
    *,
    runs: int,
    seed: int,
    target: np.ndarray | None = None,
    shape: ShapeResult | None = None,
    progress: Callable[[float, float], None] | None = None,
    **options: object,
) -> SweepResult:
    """Basin estimate: an ensemble of ``runs`` perturbed starts per ``sigma``.

    Every sigma scales the same normal draws (:func:`perturbed_starts`).  The
    ``largest_certain`` sigma is the largest one up to which all runs converged to
    the desired shape.
    """
    shape, target = shape_and_target(formation, shape, target)
    results = []
    k = len(sigmas)
    for i, s in enumerate(sigmas):

        def sub(done: float, total: float, i: int = i) -> None:
            if progress is not None:
                progress(i + done / total, float(k))

        X0 = perturbed_starts(target, float(s), runs, seed)
        results.append(
            simulate(
                formation,
                X0,
                target=target,
                shape=shape,
                sigma=float(s),
                seed=seed,
                progress=sub,
                **options,  # type: ignore[arg-type]
            )
        )
    return SweepResult(
        tuple(float(s) for s in sigmas), tuple(results), largest_certain(sigmas, results)
    )


def outcome_fractions(result: SimulationResult) -> Mapping[str, float]:
    """``{outcome: fraction}`` (every outcome present)."""
    return dict(result.summary)
