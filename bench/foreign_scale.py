"""``hetform check`` at scale on formations hetform did not generate (``tests/families.py``).

Run ``python bench/foreign_scale.py`` (``--quick``: 2,000 and 5,000 agents only;
``--sizes 5000,10000``; ``--skip-over N`` to leave out larger sizes).  Prints a
Markdown table on stdout.  Measurements, not tests.

Each case runs :func:`hetform.analyses.check.check_formation` in its own Python process
(``--worker``), so a crash, an internal error or a hang is recorded as such and the
peak resident memory (``ru_maxrss``) is the case's own.  Cases:

* ``unilateral_chain(n, seed=1)`` (the paper's unilateral merges only) at 5,000, 10,000,
  20,000 and 50,000 agents: gains all 1 up to 10,000 agents (so ``check`` certifies
  stability), no gains above (structural verdicts only);
* ``merge_cases(n, seed=1, geometry=...)``, ``uniform`` and ``chain``, at 5,000 agents
  (2,000 with ``--quick``), gains all 1 (35 % interconnection steps: large strongly
  connected components).

Recorded per case, against references computed here (none of them is hetform output):

* ``exit``: the worker's exit status (0, or the exception's type: an internal error);
* ``realized``: a realization was found (``shape.positions`` not None).  The sketch
  satisfies every constraint by construction (families docstring), so one must be;
* ``rank``: the rank at the target against the required rank ``2n - 2``
  (``unilateral_chain`` is infinitesimally rigid by construction, so they must be equal);
* ``stability``: hetform's final verdict against a block-by-block dense reference:
  the strongly connected components of the sensing digraph
  (``scipy.sparse.csgraph``), the linearization assembled here edge by edge
  (distance ``k g g^T``, bearing ``k (I - g g^T)``), each component's diagonal block
  (the sink reduced by its own translations, an orthonormal complement from an SVD)
  and its dense eigenvalues; stable iff the largest real part is below
  ``-1e-6 |block|_F`` (a reference inside that band is reported as ``marginal``).
  For ``unilateral_chain`` the per-step verdicts are compared too: a unilateral step
  only adds the joining agent's own block, so step ``s`` is stable iff every block
  placed by then is (a running maximum);
* wall time of ``check_formation`` and the process's peak resident memory.

Timings on a shared machine are upper bounds.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
BAND_RTOL = 1e-6
#: Reference blocks larger than this many coordinates are not decomposed (dense O(b^3)).
REF_BLOCK_LIMIT = 2400


def _mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _formation(family: str, n: int, gains: bool):  # type: ignore[no-untyped-def]
    sys.path.insert(0, str(ROOT))
    from tests import families as fam

    if family == "unilateral_chain":
        f = fam.unilateral_chain(n, 1)
    elif family.startswith("merge_cases-"):
        f = fam.merge_cases(n, 1, geometry=family.split("-", 1)[1])
    else:
        raise SystemExit(f"unknown family {family!r}")
    g = 1.0 if gains else None
    return replace(f, edges=tuple(replace(e, gain=g) for e in f.edges))


def reference_blocks(f, p: np.ndarray, k: np.ndarray) -> dict[str, Any]:  # type: ignore[no-untyped-def]
    """Per-SCC dense spectra of the linearization at ``p`` (assembled here)."""
    import scipy.linalg
    import scipy.sparse
    import scipy.sparse.csgraph

    n = f.n
    tails = np.array([e.tail for e in f.edges])
    heads = np.array([e.head for e in f.edges])
    adj = scipy.sparse.coo_array((np.ones(len(tails)), (tails, heads)), shape=(n, n)).tocsr()
    nc, lab = scipy.sparse.csgraph.connected_components(adj, directed=True, connection="strong")
    is_sink = np.ones(nc, bool)
    is_sink[lab[tails[lab[tails] != lab[heads]]]] = False
    members: list[list[int]] = [[] for _ in range(nc)]
    for a in range(n):
        members[lab[a]].append(a)
    rows: list[list[int]] = [[] for _ in range(n)]
    for i, e in enumerate(f.edges):
        rows[e.tail].append(i)
    alpha_of = np.full(nc, -np.inf)
    worst_norm = 0.0
    biggest = max(len(c) for c in members)
    if 2 * biggest > REF_BLOCK_LIMIT:
        return {
            "components": int(nc),
            "sinks": int(is_sink.sum()),
            "largest": biggest,
            "alpha": None,
            "verdict": "not computed (block too large)",
        }
    for c in range(nc):
        ag = members[c]
        where = {a: i for i, a in enumerate(ag)}
        B = np.zeros((2 * len(ag), 2 * len(ag)))
        for a in ag:
            for i in rows[a]:
                e = f.edges[i]
                z = p[e.head] - p[e.tail]
                g = z / np.linalg.norm(z)
                M = k[i] * (np.outer(g, g) if e.kind == "distance" else np.eye(2) - np.outer(g, g))
                r = 2 * where[a]
                B[r : r + 2, r : r + 2] -= M
                h = where.get(e.head)
                if h is not None:
                    B[r : r + 2, 2 * h : 2 * h + 2] += M
        if is_sink[c]:
            T = np.column_stack([np.tile([1.0, 0.0], len(ag)), np.tile([0.0, 1.0], len(ag))])
            Q = scipy.linalg.null_space(T.T)
            B = Q.T @ B @ Q
        if B.size:
            alpha_of[c] = float(np.linalg.eigvals(B).real.max())
            worst_norm = max(worst_norm, float(np.linalg.norm(B)))
    alpha = float(alpha_of.max())
    if int(is_sink.sum()) != 1:
        verdict = "unstable (several sinks)"
    elif alpha < -BAND_RTOL * worst_norm:
        verdict = "stable"
    elif alpha > BAND_RTOL * worst_norm:
        verdict = "unstable"
    else:
        verdict = "marginal"
    return {
        "components": int(nc),
        "sinks": int(is_sink.sum()),
        "largest": biggest,
        "alpha": alpha,
        "verdict": verdict,
        "lab": lab,
        "alpha_of": alpha_of,
    }


def worker(family: str, n: int, gains: bool) -> dict[str, Any]:
    from hetform.analyses.check import check_formation

    f = _formation(family, n, gains)
    setup = _mib()
    out: dict[str, Any] = {"setup_MiB": setup}
    t = time.perf_counter()
    try:
        rep = check_formation(f)
    except Exception as exc:  # an internal error: recorded, not raised
        out.update(
            seconds=time.perf_counter() - t,
            peak_MiB=_mib(),
            error=f"{type(exc).__name__}: {exc}"[:200],
        )
        return out
    dt = time.perf_counter() - t
    out.update(seconds=dt, peak_MiB=_mib(), status=rep.status)
    sh = rep.shape
    out["realized"] = bool(sh is not None and sh.positions is not None)
    out["shape_method"] = None if sh is None else sh.method
    inf = rep.infinitesimal
    out["rank"] = None if inf is None else int(inf.rank)
    out["required_rank"] = int(f.required_rank)
    out["errors"] = sorted({x.rule for x in rep.findings if x.severity == "error"})
    out["warnings"] = sorted({x.rule for x in rep.findings if x.severity == "warning"})
    st = rep.stability
    out["hetform_stability"] = (
        None
        if st is None
        else ("certified" if st.certified else ("stable" if st.stable else "not stable"))
    )
    out["hetform_abscissa"] = None if st is None else float(st.spectral_abscissa)
    if st is not None and sh is not None and sh.positions is not None:
        k = np.array([e.gain for e in f.edges], float)
        ref = reference_blocks(f, sh.positions, k)
        out["ref"] = {a: b for a, b in ref.items() if a not in ("lab", "alpha_of")}
        # per-step verdicts for unilateral formations: running maximum over placed blocks
        if family == "unilateral_chain" and rep.step_stability and ref["alpha"] is not None:
            lab, aof = ref["lab"], ref["alpha_of"]
            placed_max = -np.inf
            bad = 0
            seen: set[int] = set()
            for mstep, s in zip(rep.merge.steps, rep.step_stability):
                for a in mstep.agents:
                    if lab[a] not in seen:
                        seen.add(int(lab[a]))
                        placed_max = max(placed_max, aof[lab[a]])
                want = placed_max < 0  # the band is not an issue here: |sin| > 0.3 blocks
                bad += int(bool(s.certified) != bool(want))
            out["step_disagreements"] = bad
            out["steps"] = len(rep.step_stability)
    return out


def run_case(family: str, n: int, gains: bool, timeout: float) -> dict[str, Any]:
    cmd = [
        sys.executable,
        str(Path(__file__).resolve()),
        "--worker",
        family,
        str(n),
        str(int(gains)),
    ]
    row: dict[str, Any] = {"family": family, "agents": n, "gains": gains}
    t = time.perf_counter()
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {**row, "exit": f"timeout ({timeout:g} s)", "wall": time.perf_counter() - t}
    row["wall"] = time.perf_counter() - t
    row["exit"] = p.returncode
    if p.returncode != 0:
        row["error"] = (p.stderr.strip().splitlines() or ["?"])[-1][:200]
        return row
    row.update(json.loads(p.stdout.strip().splitlines()[-1]))
    return row


def _fmt(r: dict[str, Any]) -> str:
    def cell(x: Any) -> str:
        return "-" if x is None else str(x)

    exit_ = cell(r.get("exit"))
    internal = r.get("error", "-")
    rank = "-" if r.get("rank") is None else f"{r['rank']}/{r['required_rank']}"
    if r.get("rank") is not None:
        rank += " ok" if r["rank"] <= r["required_rank"] else " **ABOVE**"
    ref = r.get("ref") or {}
    hv, rv = r.get("hetform_stability"), ref.get("verdict")
    agree = "-"
    if hv is not None and rv is not None and not str(rv).startswith("not computed"):
        agree = "yes" if (hv == "certified") == (rv == "stable") else "**NO**"
    steps = "-"
    if "step_disagreements" in r:
        steps = f"{r['step_disagreements']} of {r['steps']}"
    ab = r.get("hetform_abscissa")
    ra = ref.get("alpha")
    absc = "-" if ab is None else f"{ab:.4g}" + ("" if ra is None else f" / {ra:.4g}")
    errs = ", ".join(r.get("errors", []) or []) or "-"
    warns = ", ".join(r.get("warnings", []) or [])
    if warns:
        errs += f" (warnings: {warns})"
    if hv is None and "stability-unchecked" in warns:
        hv = "unchecked"
    return (
        f"| {r['family']} | {r['agents']} | {'1' if r['gains'] else 'none'} | {exit_} | {internal} | "
        f"{cell(r.get('status'))} | {cell(r.get('realized'))} | {rank} | {cell(hv)} | "
        f"{cell(rv)} | {agree} | {steps} | {absc} | {errs} | "
        f"{r.get('seconds', float('nan')):.1f} | {r.get('peak_MiB', float('nan')):.0f} |"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="2,000 and 5,000 agents only")
    ap.add_argument("--sizes", type=lambda v: [int(x) for x in v.split(",")])
    ap.add_argument("--skip-over", type=int, default=None, help="leave out sizes above this")
    ap.add_argument("--no-other", action="store_true", help="only unilateral_chain")
    ap.add_argument("--timeout", type=float, default=1200.0, help="per case, seconds")
    ap.add_argument("--json", type=Path, default=None, help="also write the rows here")
    ap.add_argument("--worker", nargs=3, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        fam_, n, g = args.worker
        print(json.dumps(worker(fam_, int(n), bool(int(g)))))
        return
    sizes = args.sizes or ([2000, 5000] if args.quick else [5000, 10_000, 20_000, 50_000])
    if args.skip_over is not None:
        sizes = [n for n in sizes if n <= args.skip_over]
    cases = [("unilateral_chain", n, n <= 10_000) for n in sizes]
    if not args.no_other:
        for geo in ("uniform", "chain"):
            cases.append((f"merge_cases-{geo}", 2000 if args.quick else 5000, True))
    print(
        "| family | agents | gains | exit | internal error | status | realized | rank / required | "
        "hetform stability | reference | agree | step verdicts differing | "
        "abscissa hetform / ref | error findings | check s | peak MiB |"
    )
    print("|" + "---|" * 16)
    rows = []
    for fam_, n, g in cases:
        r = run_case(fam_, n, g, args.timeout)
        rows.append(r)
        print(_fmt(r), flush=True)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2, default=str) + "\n")


if __name__ == "__main__":
    main()
