"""Benchmark of ``hetform design`` against the obvious construction, on random agent sets.

Run ``python bench/design.py`` (``--sets N`` sets per size, default 100; ``--sizes 20,100,1000``).
Prints a table and writes ``bench/results-design.json`` (gitignored).  These are measurements,
not tests: the suite never imports this file.  Every set runs in this one process (no memory
is measured, unlike ``bench/run.py``); run it with ``OPENBLAS_NUM_THREADS=1`` as ``run.py``.

Agent sets: ``n`` agents with positions uniform in a square of side ``10 sqrt(n)`` (about 10
between neighbours) and sensing distance or bearing with probability 1/2 each (at least one of
each), drawn by ``numpy.random.default_rng([n, seed])`` for seeds ``0 .. sets - 1``.

``hetform design`` (:func:`hetform.analyses.design.design`, default options: the 6 nearest
placed agents as candidates, the best step of the 4 nearest unplaced agents, reference gain
1) against the **obvious construction**, written here on its own: the same core (the agent
nearest the centroid and its nearest agent of the other sensing), then the agent nearest to
the placed ones joins its two nearest placed agents by a unilateral merge (C1, Proposition 3:
stable for every gain); when those two are collinear with it (``|sin| < 1e-6``) the next
pair of its 6 nearest placed agents in order (1st+3rd, 2nd+3rd, 1st+4th, ...); an agent
with no such pair is left out.  Every gain is 1 in both.

Per set and method: the **final decay rate** (``-`` spectral abscissa of the designed
formation by :func:`hetform.dynamics.stability`, the dense / block-triangular verdict,
independent of the construction), the **worst step's margin** (the smallest over the steps of
the decay rate of the blocks a step changes at its gain: ``hetform design`` reports it; for the
obvious construction the core's is 1 and a unilateral step's is ``1 - |cos|`` of its
constraint directions, computed here by ``numpy.linalg.eigvalsh`` of the agent's 2 x 2 block)
and the **time** (wall clock of the call; for the obvious construction its construction plus
the final verdict, which ``hetform design`` also computes in its re-check).  Reported: the
median over the sets and, for the time, the maximum; the worst margin's minimum over the sets;
how many sets each method joined completely and how many it certified (the obvious
construction's formation is not certified when its slowest block's rate is below the
stability threshold ``1e-8 |A|``: its rate is still reported), and how often ``hetform design``
converges at least as fast (rate) as the obvious construction.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np

from hetform.analyses.design import design
from hetform.core.model import BEARING, DISTANCE, Formation, make_formation
from hetform.dynamics import stability

HERE = Path(__file__).resolve().parent
SIZES = (20, 100, 1000)
#: Candidate pairs of the obvious construction: among this many nearest placed agents.
NEAREST = 6
DEGENERATE_SIN = 1e-6


def agent_set(n: int, seed: int) -> Formation:
    """The random agent set ``(n, seed)`` (module docstring), without edges."""
    rng = np.random.default_rng([n, seed])
    pos = rng.uniform(0.0, 10.0 * np.sqrt(n), size=(n, 2))
    bearing = rng.random(n) < 0.5
    if bearing.all() or not bearing.any():
        bearing[0] = not bearing[0]
    agents = [
        (f"A{i}", BEARING if bearing[i] else DISTANCE, (float(pos[i, 0]), float(pos[i, 1])))
        for i in range(n)
    ]
    return make_formation(agents, [], name=f"agents-{n}-{seed}")


def _row(pos: np.ndarray, sensing: list[str], tail: int, head: int) -> np.ndarray:
    z = pos[head] - pos[tail]
    g = z / np.hypot(*z)
    return g if sensing[tail] == DISTANCE else np.array([-g[1], g[0]])


def obvious(f: Formation) -> dict[str, Any]:
    """The obvious construction of ``f``'s agents: its formation's rate, worst margin, time."""
    t0 = time.perf_counter()
    pos = f.sketch()
    assert pos is not None
    n = f.n
    sensing = [a.sensing for a in f.agents]
    centre = pos.mean(axis=0)
    a = int(np.argmin(np.hypot(*(pos - centre).T)))
    others = [j for j in range(n) if sensing[j] != sensing[a]]
    b = min(others, key=lambda j: (float(np.hypot(*(pos[j] - pos[a]))), j))
    d_, b_ = (a, b) if sensing[a] == DISTANCE else (b, a)
    edges = [(d_, b_), (b_, d_)]
    placed = [d_, b_]
    merge = [[d_, b_]]
    margins = [1.0]  # the core's eigenvalues are -k1, -k2
    dmin = np.minimum(np.hypot(*(pos - pos[d_]).T), np.hypot(*(pos - pos[b_]).T))
    left = set(range(n)) - set(placed)
    skipped = 0
    while left:
        v = min(left, key=lambda i: (float(dmin[i]), i))
        left.discard(v)
        d = np.hypot(*(pos[placed] - pos[v]).T)
        near = [placed[i] for i in np.argsort(d, kind="stable")[:NEAREST]]
        pairs = sorted(
            ((i, j) for j in range(len(near)) for i in range(j)), key=lambda p: (p[1], p[0])
        )
        for i, j in pairs:
            r1, r2 = _row(pos, sensing, v, near[i]), _row(pos, sensing, v, near[j])
            if abs(r1[0] * r2[1] - r1[1] * r2[0]) >= DEGENERATE_SIN:
                edges += [(v, near[i]), (v, near[j])]
                margins.append(float(np.linalg.eigvalsh(np.outer(r1, r1) + np.outer(r2, r2))[0]))
                placed.append(v)
                merge.append([v])
                dmin = np.minimum(dmin, np.hypot(*(pos - pos[v]).T))
                break
        else:
            skipped += 1
    ids = f.ids
    keep = sorted(placed)
    g = make_formation(
        [(ids[i], sensing[i], tuple(pos[i])) for i in keep],
        [(ids[t], ids[h], None, 1.0) for t, h in edges],
        merge=[[ids[i] for i in step] for step in merge],
    )
    st = stability(g, pos[keep], [1.0] * g.m)
    return {
        "rate": float(st.rate),
        "certified": bool(st.certified),
        "worst_margin": min(margins),
        "seconds": time.perf_counter() - t0,
        "joined": len(placed),
    }


def hetform_design(f: Formation) -> dict[str, Any]:
    t0 = time.perf_counter()
    r = design(f)
    dt = time.perf_counter() - t0
    cases: dict[str, int] = {}
    for s in r.steps:
        cases[s.case] = cases.get(s.case, 0) + 1
    return {
        "rate": r.rate,
        "certified": r.final is not None and bool(r.final.certified),
        "worst_margin": r.worst_margin,
        "seconds": dt,
        "joined": 0 if r.formation is None else r.formation.n,
        "status": r.status,
        "cases": cases,
    }


def _median(xs: list[float | None]) -> float | None:
    ys = [x for x in xs if x is not None]
    return statistics.median(ys) if ys else None


def summarize(n: int, runs: list[dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {"agents": n, "sets": len(runs)}
    for m in ("design", "obvious"):
        rs = [r[m] for r in runs]
        out[m] = {
            "median_rate": _median([r["rate"] for r in rs]),
            "median_worst_margin": _median([r["worst_margin"] for r in rs]),
            "min_worst_margin": min(r["worst_margin"] for r in rs),
            "median_seconds": _median([r["seconds"] for r in rs]),
            "max_seconds": max(r["seconds"] for r in rs),
            "complete": sum(1 for r in rs if r["joined"] == n),
            "uncertified": sum(1 for r in rs if not r["certified"]),
        }
    out["design_rate_at_least_obvious"] = sum(
        1
        for r in runs
        if r["design"]["rate"] is not None
        and (r["obvious"]["rate"] is None or r["design"]["rate"] >= r["obvious"]["rate"])
    )
    cases: dict[str, int] = {}
    for r in runs:
        for c, k in r["design"]["cases"].items():
            cases[c] = cases.get(c, 0) + k
    out["design_cases"] = cases
    return out


def _fmt(x: float | None, spec: str = ".4g") -> str:
    return "-" if x is None else format(x, spec)


def table(rows: list[dict[str, Any]]) -> str:
    head = (
        "| agents | sets | method | median final rate | median worst step margin "
        "(min) | time median / max | complete | certified |"
    )
    lines = [head, "|---|---|---|---|---|---|---|---|"]
    for row in rows:
        for m, label in (("design", "hetform design"), ("obvious", "obvious construction")):
            s = row[m]
            lines.append(
                f"| {row['agents']:,} | {row['sets']} | {label} | {_fmt(s['median_rate'])} | "
                f"{_fmt(s['median_worst_margin'])} ({_fmt(s['min_worst_margin'])}) | "
                f"{_fmt(s['median_seconds'], '.3g')} s / {_fmt(s['max_seconds'], '.3g')} s | "
                f"{s['complete']}/{row['sets']} | {row['sets'] - s['uncertified']}/{row['sets']} |"
            )
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sets", type=int, default=100, help="random agent sets per size")
    ap.add_argument(
        "--sizes", default=",".join(map(str, SIZES)), help="comma-separated agent counts"
    )
    ap.add_argument(
        "--sets-at",
        default="",
        help="per-size set counts overriding --sets, e.g. 1000:20",
    )
    ap.add_argument("--out", type=Path, default=HERE / "results-design.json")
    args = ap.parse_args()
    override = dict(tuple(map(int, x.split(":"))) for x in args.sets_at.split(",") if x)
    rows = []
    for n in (int(x) for x in args.sizes.split(",")):
        runs = []
        for seed in range(override.get(n, args.sets)):
            f = agent_set(n, seed)
            runs.append({"seed": seed, "design": hetform_design(f), "obvious": obvious(f)})
            print(
                f"n={n} seed={seed}: design rate {_fmt(runs[-1]['design']['rate'])} "
                f"({runs[-1]['design']['seconds']:.2f} s), obvious "
                f"{_fmt(runs[-1]['obvious']['rate'])}",
                flush=True,
            )
        rows.append(summarize(n, runs))
        rows[-1]["runs"] = runs
    print(table(rows))
    meta = {"python": platform.python_version(), "machine": platform.machine()}
    args.out.write_text(json.dumps({"meta": meta, "rows": rows}, indent=2) + "\n")


if __name__ == "__main__":
    main()
