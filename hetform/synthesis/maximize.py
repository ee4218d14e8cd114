"""Gains that maximize the final formation's decay rate (derivative-free search in log gains)."""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import minimize, minimize_scalar

from hetform.core.model import Formation
from hetform.geometry.structure import MergeResult
from hetform.synthesis.margins import final_abscissa


def maximize_rate(
    formation: Formation,
    target: np.ndarray,
    unit: np.ndarray,
    merge: MergeResult,
    gains: list[float | None],
    lo: float,
    hi: float,
    per_edge: bool,
) -> tuple[dict[str, object], list[float | None]]:
    """Maximise the final decay rate over the free gains (log scale, within the range).

    The spectral abscissa is not smooth where eigenvalues collide, so no
    gradient is used: cyclic coordinate search (a global 1-D grid plus
    bounded Brent refinement per coordinate), then a Nelder-Mead polish;
    the best point seen is kept.  Gains given in the spec stay fixed.
    """
    spec = [e.gain for e in formation.edges]
    if per_edge:
        groups = [[k] for k in range(formation.m) if spec[k] is None]
    else:
        groups = [[k for k in s.edges if spec[k] is None] for s in merge.steps]
        groups = [g for g in groups if g]
    base = np.array(gains, dtype=float)
    if not groups:
        return {
            "groups": 0,
            "rate": -final_abscissa(formation, target, unit, base),
            "method": "nothing to choose: every gain is given",
        }, gains

    def expand(t: np.ndarray) -> np.ndarray:
        g = base.copy()
        for gi, grp in enumerate(groups):
            for k in grp:
                g[k] = math.exp(t[gi])
        return g

    def obj(t: np.ndarray) -> float:
        t = np.clip(t, math.log(lo), math.log(hi))
        return final_abscissa(formation, target, unit, expand(t))

    t = np.array([math.log(float(base[g[0]])) for g in groups])
    best = obj(t)
    evals = 1
    grid = np.linspace(math.log(lo), math.log(hi), 25)
    for _sweep in range(4):
        improved = False
        for i in range(len(groups)):

            def f1(x: float, i: int = i) -> float:
                tt = t.copy()
                tt[i] = x
                return obj(tt)

            vals = [f1(x) for x in grid]
            evals += len(grid)
            j = int(np.argmin(vals))
            a, b = grid[max(j - 1, 0)], grid[min(j + 1, len(grid) - 1)]
            r = minimize_scalar(f1, bounds=(a, b), method="bounded", options={"xatol": 1e-6})
            evals += int(r.nfev)
            x, fx = (r.x, r.fun) if r.fun < vals[j] else (grid[j], vals[j])
            if fx < best - 1e-12 * max(1.0, abs(best)):
                t[i], best, improved = x, fx, True
        if not improved:
            break
    if len(groups) > 1:
        r = minimize(
            obj,
            t,
            method="Nelder-Mead",
            options={"xatol": 1e-6, "fatol": 1e-10, "maxfev": 400 * len(groups)},
        )
        evals += int(r.nfev)
        if r.fun < best:
            t, best = np.clip(r.x, math.log(lo), math.log(hi)), float(r.fun)
    g = expand(t)
    return (
        {
            "groups": len(groups),
            "rate": -best,
            "evaluations": evals,
            "method": "coordinate search (grid + bounded Brent) then Nelder-Mead, log gains",
        },
        [float(x) for x in g],
    )
