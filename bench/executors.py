"""Benchmarks of the executors (``--executor``): serial vs ``processes:2`` vs ``dask-local:2``.

Run ``OPENBLAS_NUM_THREADS=1 python bench/executors.py`` (``--only robustness16,ensemble,...``;
``--quick`` for small inputs; ``--repeat 3`` for three interleaved rounds of every row, the
median shown).  Needs ``pip install -e '.[distributed]'``.  Prints a table and
writes ``bench/executors.json`` (gitignored).  Measurements, not tests: nothing here is
asserted by the test suite.

Rows (inputs are :func:`hetform.analyses.generate.grow` formations, 30 % interconnection,
half bearing, gain 1 on every edge; generation is not timed):

``robustness16``
    ``robustness`` with every one of the 2^16 assignments of a 16-agent formation.
``robustness20``
    The same on 20 agents, measured on a slice: the first :data:`SLICE_CHUNKS` tasks of
    the exhaustive evaluation (``CHUNK`` assignments each), with the executor's start-up;
    the full 2^20 time is extrapolated linearly (tasks are alike; flagged ``slice``).
``ensemble``
    ``simulate``: 1,000 runs of a 100-agent formation (sigma 0.002 of the diameter).
``check1000``
    ``check`` of one 1,000-agent spec with gains: every merge step certified at the spec's
    gains (the part that runs on the executor) and the rest, which runs here.
``check300``
    ``check`` of one 300-agent spec with 10 % interconnection steps and gains: its 255
    realizations other than the target analysed (16 tasks) beside the merge steps.
``check-specs``
    ``check`` of 1,000 specs of 12 agents (up to 8 files per task).
``overhead``
    A task that does nothing, 2,000 times: the per-task cost of each executor.

Every executor's result, in every round, is compared with the serial one (JSON, timings
removed); a row whose results differ is flagged ``DIFFERENT`` (it never should be).  The time of each row
includes starting the executor (processes, a local cluster: the ``start s`` column alone).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
EXECUTORS = ("serial", "processes:2", "dask-local:2")
SLICE_CHUNKS = 48
#: Rounds of every row (``--repeat``); the table shows the median (this machine's timings
#: vary by about 10 % from run to run).
REPEAT = 1
TIMING_KEYS = ("wall_time", "cost_per_run")


def _strip(text: str) -> str:
    """JSON text without its timing fields (they differ from run to run)."""

    def clean(x: Any) -> Any:
        if isinstance(x, dict):
            return {k: clean(v) for k, v in x.items() if k not in TIMING_KEYS}
        if isinstance(x, list):
            return [clean(v) for v in x]
        return x

    return json.dumps(clean(json.loads(text)), sort_keys=True)


def _grow(n: int, seed: int = 1):  # type: ignore[no-untyped-def]
    from hetform.analyses.generate import grow

    return grow(n, seed=seed, interconnection_share=0.3, bearing_share=0.5, gains=1.0)


def _timed(
    name: str, run: Callable[[Any], str], executors: tuple[str, ...]
) -> list[dict[str, Any]]:
    """``run(executor) -> result text`` on each executor, :data:`REPEAT` rounds interleaved
    (serial, processes, dask, serial, ...): the median start-up and total seconds."""
    from hetform.core.executors import open_executor

    times: dict[str, list[tuple[float, float]]] = {ex: [] for ex in executors}
    same: dict[str, bool] = {}
    ref = None
    for _ in range(REPEAT):
        for ex_name in executors:
            t0 = time.perf_counter()
            with open_executor(ex_name) as ex:
                t1 = time.perf_counter()
                out = run(ex)
            t2 = time.perf_counter()
            ref = out if ref is None else ref
            same[ex_name] = same.get(ex_name, True) and out == ref
            times[ex_name].append((t1 - t0, t2 - t0))
            print(f"  {name:14} {ex_name:14} {t2 - t0:9.2f} s (start {t1 - t0:.2f} s)", flush=True)
    return [
        {"case": name, "executor": ex_name, "same": same[ex_name],
         "start_s": statistics.median(t[0] for t in ts),
         "total_s": statistics.median(t[1] for t in ts), "runs_s": [t[1] for t in ts]}
        for ex_name, ts in times.items()
    ]  # fmt: skip


def robustness_full(n: int, executors: tuple[str, ...]) -> list[dict[str, Any]]:
    from hetform.analyses.robustness import robustness
    from hetform.render.json import robustness_json

    f = _grow(n)
    return _timed(
        f"robustness{n}",
        lambda ex: _strip(robustness_json(robustness(f, exhaustive_limit=n, executor=ex))),
        executors,
    )


def robustness_slice(n: int, executors: tuple[str, ...]) -> list[dict[str, Any]]:
    """The first SLICE_CHUNKS exhaustive tasks of ``n`` agents (extrapolated to 2^n)."""
    from hetform.analyses import robustness as R
    from hetform.core.executors import chunks

    f = _grow(n)
    base = R.baseline(f)
    head = [(), *((i,) for i in range(n))] + [(i, j) for i, j, _ in R.neighbour_pairs(f)]
    skip = frozenset(sum(1 << i for i in a) for a in head)
    bulk = [("masks", ab) for ab in chunks(SLICE_CHUNKS * R.CHUNK, R.CHUNK)]

    def run(ex: Any) -> str:
        tallies = list(ex.map(R.evaluate_tally, bulk, shared=(base, False, skip)))
        t = tallies[0]
        for x in tallies[1:]:
            t = t.merged(x)
        return json.dumps([t.evaluated, t.safe, t.unsafe, t.safe_by_size])

    rows = _timed(f"robustness{n}", run, executors)
    for r in rows:
        r["slice"] = f"{SLICE_CHUNKS * R.CHUNK} of {1 << n}"
        r["extrapolated_s"] = (r["total_s"] - r["start_s"]) * (1 << n) / (SLICE_CHUNKS * R.CHUNK)
    return rows


def ensemble(executors: tuple[str, ...], runs: int = 1000, n: int = 100) -> list[dict[str, Any]]:
    from hetform.geometry.shape import realize
    from hetform.nonlinear.simulate import perturbed_starts, simulate
    from hetform.render.json import simulate_json

    f = _grow(n)
    shape = realize(f)
    X0 = perturbed_starts(shape.positions, 0.002, runs, 0)
    return _timed(
        "ensemble",
        lambda ex: _strip(
            simulate_json(
                simulate(
                    f, X0, target=shape.positions, shape=shape, sigma=0.002, seed=0, executor=ex
                ),
                f,
            )  # fmt: skip
        ),
        executors,
    )


def check_one(
    executors: tuple[str, ...], n: int = 1000, share: float = 0.3
) -> list[dict[str, Any]]:
    from hetform.analyses.check import check_text
    from hetform.analyses.generate import grow
    from hetform.io.writespec import formation_yaml
    from hetform.render.json import render_json

    f = grow(n, seed=1, interconnection_share=share, bearing_share=0.5, gains=1.0)
    text = formation_yaml(f)
    return _timed(
        f"check{n}", lambda ex: _strip(render_json([check_text(text, "big.yaml", executor=ex)])),
        executors,
    )  # fmt: skip


def check_specs(executors: tuple[str, ...], count: int = 1000, n: int = 12) -> list[dict[str, Any]]:
    from hetform.analyses.batch import check_sources, gather_sources
    from hetform.analyses.config import Config
    from hetform.io.writespec import formation_yaml
    from hetform.render.json import render_json

    folder = Path(tempfile.mkdtemp(prefix="hetform-bench-"))
    for i in range(count):
        (folder / f"g-{i:04d}.yaml").write_text(formation_yaml(_grow(n, seed=i)), "utf-8")
    sources = gather_sources([folder])
    return _timed(
        "check-specs",
        lambda ex: _strip(render_json(check_sources(sources, Config(), ex, "-", lambda: b""))),
        executors,
    )


def _nothing(shared: Any, item: int) -> int:
    return item


def overhead(executors: tuple[str, ...], tasks: int = 2000) -> list[dict[str, Any]]:
    rows = _timed(
        "overhead", lambda ex: json.dumps(list(ex.map(_nothing, range(tasks)))), executors
    )
    for r in rows:
        r["per_task_ms"] = (r["total_s"] - r["start_s"]) / tasks * 1e3
    return rows


CASES: dict[str, Callable[[tuple[str, ...], bool], list[dict[str, Any]]]] = {
    "robustness16": lambda ex, quick: robustness_full(12 if quick else 16, ex),
    "robustness20": lambda ex, quick: robustness_slice(14 if quick else 20, ex),
    "ensemble": lambda ex, quick: ensemble(ex, runs=100 if quick else 1000),
    "check1000": lambda ex, quick: check_one(ex, n=200 if quick else 1000),
    "check300": lambda ex, quick: check_one(ex, n=60 if quick else 300, share=0.1),
    "check-specs": lambda ex, quick: check_specs(ex, count=50 if quick else 1000),
    "overhead": lambda ex, quick: overhead(ex, tasks=200 if quick else 2000),
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--only", default=",".join(CASES), help="comma-separated rows")
    ap.add_argument("--quick", action="store_true", help="small inputs (a smoke run)")
    ap.add_argument("--executors", default=",".join(EXECUTORS))
    ap.add_argument("--repeat", type=int, default=1, help="rounds per row (median shown)")
    args = ap.parse_args()
    global REPEAT
    REPEAT = max(1, args.repeat)
    executors = tuple(args.executors.split(","))
    rows: list[dict[str, Any]] = []
    for name in args.only.split(","):
        print(name, flush=True)
        rows += CASES[name](executors, args.quick)
    print(f"\n{'case':14} {'executor':14} {'total s':>9} {'start s':>8} {'speed-up':>8}  note")
    serial = {r["case"]: r["total_s"] for r in rows if r["executor"] == "serial"}
    for r in rows:
        speed = serial.get(r["case"], float("nan")) / r["total_s"]
        note = []
        if len(r["runs_s"]) > 1:
            note.append("runs " + " ".join(f"{t:.1f}" for t in r["runs_s"]))
        if r.get("same") is False:
            note.append("DIFFERENT")
        if "slice" in r:
            note.append(f"slice {r['slice']}, full {r['extrapolated_s']:.0f} s extrapolated")
        if "per_task_ms" in r:
            note.append(f"{r['per_task_ms']:.3f} ms per task")
        print(
            f"{r['case']:14} {r['executor']:14} {r['total_s']:9.2f} {r['start_s']:8.2f} "
            f"{speed:8.2f}  {'; '.join(note)}"
        )
    meta = {"python": platform.python_version(), "cpus": os.cpu_count(), "repeat": REPEAT,
            "blas_threads": os.environ.get("OPENBLAS_NUM_THREADS")}  # fmt: skip
    (HERE / "executors.json").write_text(json.dumps({"meta": meta, "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
