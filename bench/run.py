"""Timings of ``hetform check`` and ``hetform gains`` on generated formations.

Run ``python bench/run.py`` (add ``--quick`` for the small sizes only).  It prints
a table and writes ``bench/results.json``.  Formations come from
:func:`hetform.generate.grow` (seed 1, 30 % interconnection steps), so every run
measures the same inputs.  These are measurements, not tests: no timing is
asserted anywhere in the test suite.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
import tracemalloc
from pathlib import Path

from hetform.check import check_formation, gains_formation
from hetform.generate import grow


def measure(fn, *args):  # type: ignore[no-untyped-def]
    tracemalloc.start()
    t = time.perf_counter()
    out = fn(*args)
    dt = time.perf_counter() - t
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return out, dt, peak / 2**20


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="small sizes only")
    args = ap.parse_args()
    rows = []
    check_sizes = (100, 1000) if args.quick else (100, 1000, 2000)
    gains_sizes = (50,) if args.quick else (50, 200)
    for n in check_sizes:
        f = grow(n, seed=1, interconnection_share=0.3)
        rep, dt, mem = measure(check_formation, f)
        rows.append(
            {"command": "check", "agents": n, "seconds": dt, "peak_MiB": mem, "status": rep.status}
        )
    for n in gains_sizes:
        f = grow(n, seed=1, interconnection_share=0.3)
        rep, dt, mem = measure(gains_formation, f)
        rows.append(
            {"command": "gains", "agents": n, "seconds": dt, "peak_MiB": mem, "status": rep.status}
        )
    print(f"{'command':8} {'agents':>7} {'seconds':>9} {'peak MiB':>9}  status")
    for r in rows:
        print(
            f"{r['command']:8} {r['agents']:7d} {r['seconds']:9.2f} {r['peak_MiB']:9.1f}  "
            f"{r['status']}"
        )
    out = Path(__file__).with_name("results.json")
    out.write_text(
        json.dumps(
            {"machine": platform.platform(), "python": platform.python_version(), "rows": rows},
            indent=2,
        )
        + "\n"
    )
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
