"""Time ``synthesize`` (the library call behind ``hetform gains``) against the naive baseline.

Run ``python bench/gains_scale.py [N ...]`` (default 100 1000).  Formations come from
``grow(N, seed=1, interconnection_share=0.3, certify=True)`` (generation not timed).
The naive baseline (bench/naive_gains.py) is stopped after ``--budget`` seconds and
its remaining steps extrapolated (cubic cost per step); the table says so.
Timings on a shared machine are upper bounds.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from naive_gains import naive_gains  # noqa: E402

from hetform.analyses.generate import grow  # noqa: E402
from hetform.geometry.structure import merge_order  # noqa: E402
from hetform.synthesis import synthesize  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("sizes", nargs="*", type=int, default=[100, 1000])
    ap.add_argument("--budget", type=float, default=60.0, help="naive baseline budget (s)")
    args = ap.parse_args()
    print(
        f"{'agents':>6} {'grow s':>8} {'gains s':>8} {'naive s':>10} {'ratio':>7}  certified  naive",
        flush=True,
    )
    for n in args.sizes:
        t = time.perf_counter()
        f = grow(n, seed=1, interconnection_share=0.3, certify=True)
        tg = time.perf_counter() - t
        t = time.perf_counter()
        res = synthesize(f, f.sketch(), merge_order(f))
        tf = time.perf_counter() - t
        nv = naive_gains(f, budget=args.budget)
        ns = float(nv["seconds"])  # type: ignore[arg-type]
        how = (
            f"extrapolated after {nv['steps_done']}/{nv['steps']} steps"
            if nv["extrapolated"]
            else "measured"
        )
        print(
            f"{n:6d} {tg:8.2f} {tf:8.2f} {ns:10.1f} {ns / tf:7.1f}  {res.certified!s:9}  {how}",
            flush=True,
        )


if __name__ == "__main__":
    main()
