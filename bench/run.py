"""Timings and peak memory of ``hetform check`` and ``hetform gains`` on generated formations.

Run ``python bench/run.py`` (``--quick`` for the small sizes only).  Each case runs in
its own Python process, so its peak resident memory (``ru_maxrss``) is its own; the
time is wall-clock for the library call alone (generation excluded).  Formations come
from :func:`hetform.generate.grow` (seed 1, 30 % interconnection steps; for ``gains``
with every interconnection step checked stabilizable at unit gains, for ``check`` without
that check, which only ``gains`` needs), so every run measures the same inputs.  Prints a table and writes ``bench/results.json``.  These are
measurements, not tests: no timing is asserted in the test suite.
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
from pathlib import Path

CASE = """
import json, resource, time
from hetform.check import check_formation, gains_formation
from hetform.generate import grow
f = grow({n}, seed=1, interconnection_share=0.3, certify={certify})
t = time.perf_counter()
rep = {fn}(f)
dt = time.perf_counter() - t
print(json.dumps({{"seconds": dt, "peak_MiB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                  "status": rep.status}}))
"""


def run(command: str, n: int) -> dict[str, object]:
    fn = {"check": "check_formation", "gains": "gains_formation"}[command]
    out = subprocess.run(
        [sys.executable, "-c", CASE.format(n=n, fn=fn, certify=command == "gains")],
        capture_output=True,
        text=True,
        check=True,
    )
    row = json.loads(out.stdout.strip().splitlines()[-1])
    return {"command": command, "agents": n, **row}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="small sizes only")
    args = ap.parse_args()
    cases = [("check", 100), ("check", 1000), ("gains", 50)]
    if not args.quick:
        cases += [("check", 2000), ("gains", 200)]
    rows = [run(c, n) for c, n in cases]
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
