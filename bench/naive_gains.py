"""The naive baseline of ``hetform gains``: dense full Jacobian and dense eigenvalues at every step.

At every merge step the merged sub-formation's full Jacobian is formed densely
(:func:`hetform.dynamics.reduced_matrix` of the sub-formation: ``2n x 2n`` with a
complete QR of the trivial motions), and its spectral abscissa ``alpha(k)`` is
evaluated with dense eigenvalues on a log grid of
:data:`hetform.synthesis.settings.GRID_POINTS` gains over the search range; each change of
sign of ``alpha(k) + eps`` is refined by Brent's method.  The gain is then chosen
by the same default rule as :func:`hetform.synthesis.synthesize`.  No structure
(components, caching, exact crossing points) is used.

``naive_gains(formation, budget=...)`` stops after ``budget`` seconds and
extrapolates the remaining steps' cost as ``t_last * (N_j / N_last)^3`` (dense
eigenvalues are cubic); the result then says ``"extrapolated": True``.
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.optimize import brentq

from hetform.core.model import Formation, make_formation
from hetform.dynamics import reduced_matrix, stability_threshold
from hetform.geometry.structure import merge_order
from hetform.synthesis import Interval, default_gain
from hetform.synthesis.settings import GRID_POINTS, ROOT_RTOL, SEARCH_RANGE


def _sub(
    formation: Formation, agents: list[int], gains: list[float | None], free: set[int], k: float
):
    keep = set(agents)
    ags = [
        (formation.agents[a].id, formation.agents[a].sensing, formation.agents[a].position)
        for a in agents
    ]
    es = []
    for i, e in enumerate(formation.edges):
        if e.tail in keep and e.head in keep:
            g = k if i in free else gains[i]
            es.append((formation.agents[e.tail].id, formation.agents[e.head].id, None, g))
    return make_formation(ags, es)


def naive_gains(formation: Formation, budget: float | None = None) -> dict[str, object]:
    """Synthesize a gain per merge step naively; ``{"seconds", "gains", "extrapolated", ...}``."""
    t0 = time.perf_counter()
    lo, hi = SEARCH_RANGE
    merge = merge_order(formation)
    gains: list[float | None] = [e.gain for e in formation.edges]
    placed: list[int] = []
    chosen: list[float | None] = []
    last = (0.0, 1)
    steps = list(merge.steps)
    done = 0
    for st in steps:
        ts = time.perf_counter()
        placed = placed + list(st.agents)
        free = {k for k in st.edges if gains[k] is None}
        if not free:
            chosen.append(None)
            done += 1
            continue

        def f(k: float, free: set[int] = free, placed: list[int] = placed) -> float:
            sub = _sub(formation, placed, gains, free, k)
            A = reduced_matrix(sub, sub.sketch(), None).A
            if A.size == 0:
                return -1.0
            return float(np.max(np.linalg.eigvals(A).real)) + stability_threshold(A)

        xs = np.geomspace(lo, hi, GRID_POINTS)
        vals = [f(float(x)) for x in xs]
        ivs: list[Interval] = []
        start: float | None = None
        inside = False
        for i, (x, v) in enumerate(zip(xs, vals)):
            if v < 0 and not inside:
                inside = True
                start = (
                    None
                    if i == 0
                    else math.exp(
                        brentq(
                            lambda t: f(math.exp(t)),
                            math.log(xs[i - 1]),
                            math.log(x),
                            rtol=ROOT_RTOL,
                        )
                    )
                )
            elif v >= 0 and inside:
                inside = False
                end = math.exp(
                    brentq(
                        lambda t: f(math.exp(t)), math.log(xs[i - 1]), math.log(x), rtol=ROOT_RTOL
                    )
                )
                ivs.append(Interval(start, end))
        if inside:
            ivs.append(Interval(start, None))
        g = default_gain(ivs, 1.0, lo, hi)
        chosen.append(g)
        for k in free:
            gains[k] = g if g is not None else 1.0
        done += 1
        last = (time.perf_counter() - ts, len(placed))
        if budget is not None and time.perf_counter() - t0 > budget:
            break
    elapsed = time.perf_counter() - t0
    extrapolated = done < len(steps)
    if extrapolated:
        n_now = len(placed)
        rest = 0.0
        for st in steps[done:]:
            n_now += len(st.agents)
            if st.edges:
                rest += last[0] * (n_now / last[1]) ** 3
        elapsed += rest
    return {
        "seconds": elapsed,
        "gains": chosen,
        "extrapolated": extrapolated,
        "steps_done": done,
        "steps": len(steps),
    }
