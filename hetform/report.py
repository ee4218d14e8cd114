"""Rendering of results: human text (rich), JSON.

Only this module and :mod:`hetform.cli` import rich.
"""

from __future__ import annotations

import json
from collections.abc import Sequence

from rich.console import Console
from rich.table import Table

from hetform import __version__
from hetform.check import STATUS_CERTIFIED, STATUS_FAILED, FileReport, GainsReport
from hetform.model import Finding
from hetform.structure import CASE_DESCRIPTIONS
from hetform.synthesis import format_intervals

_STATUS_STYLE = {STATUS_CERTIFIED: "bold green", STATUS_FAILED: "bold red", "error": "bold red"}
_SEV_STYLE = {"error": "red", "warning": "yellow", "info": "cyan"}


def json_document(reports: Sequence[FileReport]) -> dict[str, object]:
    """The versioned JSON document of ``hetform check`` (schema: docs/spec.md, Output)."""
    return {"tool": "hetform", "version": __version__, "files": [r.to_dict() for r in reports]}


def render_json(reports: Sequence[FileReport]) -> str:
    return json.dumps(json_document(reports), indent=2, allow_nan=False) + "\n"


def finding_line(path: str, f: Finding) -> str:
    """``path:line:col: severity: message [rule]`` (line/col omitted when unknown)."""
    where = path
    if f.line is not None:
        where += f":{f.line}"
        if f.column is not None:
            where += f":{f.column}"
    return f"{where}: {f.severity}: {f.message} [{f.rule}]"


def print_findings(console: Console, path: str, findings: Sequence[Finding]) -> None:
    """One ``path:line:col: severity: message [rule]`` line per finding, coloured by severity."""
    for f in findings:
        console.print(
            finding_line(path, f), style=_SEV_STYLE.get(f.severity), highlight=False, markup=False
        )


def verdict_line(rep: FileReport) -> str:
    """One line that says what the file is and whether it passed."""
    head = f"{rep.path}: {rep.status}"
    f = rep.formation
    if f is None or rep.generic is None or rep.persistence is None or rep.shape is None:
        errs = sum(1 for x in rep.findings if x.severity == "error")
        return f"{head} ({errs} error(s) in the spec)"
    g, p, s = rep.generic, rep.persistence, rep.shape
    inf = rep.infinitesimal
    rank = inf.rank if inf is not None else g.rank
    parts = [
        f"{f.n} agents, {f.m} edges, {f.formation_class}",
        ("rigid" if g.rigid and (inf is None or inf.rigid) else "NOT rigid")
        + f" (rank {rank}/{g.required_rank})",
        {True: "persistent", False: "NOT persistent", None: "persistence undecided"}[p.persistent],
        f"{p.structure}" + (f" [{', '.join(f.ids[i] for i in p.leaders)}]" if p.leaders else ""),
        (
            f"{s.count}{'+' if s.capped else ''} realization(s)"
            if g.rigid
            else "a continuum of realizations"
        ),
    ]
    if rep.merge is not None and rep.merge.steps:
        parts.append(
            ("derived" if rep.merge.derived else "given") + f" merge order of "
            f"{len(rep.merge.steps)} step{'s' if len(rep.merge.steps) != 1 else ''}"
        )
    return f"{head} — " + ", ".join(parts)


def render_text(reports: Sequence[FileReport], console: Console, *, details: bool = True) -> None:
    """Verdict line per file, then (with ``details``) tables, then the findings."""
    for rep in reports:
        console.print(
            verdict_line(rep), style=_STATUS_STYLE.get(rep.status), highlight=False, markup=False
        )
        if details and rep.formation is not None:
            _tables(rep, console)
        print_findings(console, rep.path, rep.findings)
        if details and len(reports) > 1:
            console.print()
    if len(reports) > 1:
        n_ok = sum(r.status == STATUS_CERTIFIED for r in reports)
        console.print(f"{n_ok} of {len(reports)} file(s) certified", highlight=False)


def _tables(rep: FileReport, console: Console) -> None:
    f = rep.formation
    assert f is not None and rep.persistence is not None and rep.shape is not None
    per, shp = rep.persistence, rep.shape
    if f.n <= 60:
        t = Table(title="agents", title_justify="left")
        for c in ("agent", "sensing", "out-degree", "DOF", "position (selected realization)"):
            t.add_column(c)
        pos = shp.positions
        tiny = 1e-9 * (float(abs(pos).max()) if pos is not None and pos.size else 1.0)
        for i, a in enumerate(f.agents):
            p = (
                "-"
                if pos is None
                else "(" + ", ".join(f"{(0.0 if abs(x) < tiny else x):.4g}" for x in pos[i]) + ")"
            )
            t.add_row(a.id, a.sensing, str(per.out_degree[i]), str(per.dof[i]), p)
        console.print(t)
    if rep.merge is not None and rep.merge.steps and len(rep.merge.steps) <= 60:
        t = Table(
            title="merge order" + (" (derived)" if rep.merge.derived else ""), title_justify="left"
        )
        for c in ("step", "agents", "case", "new edges", "via", "rank"):
            t.add_column(c)
        for k, s in enumerate(rep.merge.steps):
            t.add_row(
                str(k),
                ", ".join(f.ids[i] for i in s.agents),
                s.case,
                ", ".join(f.edge_key(f.edges[e]) for e in s.edges),
                ", ".join(f.ids[i] for i in s.via) or "-",
                f"{s.rank}/{s.required_rank}" + ("" if s.rigid else " NOT rigid"),
            )
        console.print(t)
    inf = rep.infinitesimal
    if inf is not None:
        sv = ", ".join(f"{x:.3g}" for x in inf.singular_values[-3:])
        console.print(
            f"rank at the target shape: {inf.rank}/{inf.required_rank} (smallest singular "
            f"values {sv}; tolerance {inf.rank_tol:g} x largest)",
            highlight=False,
            markup=False,
        )
    if shp.count:
        dev = (
            ""
            if shp.sketch_deviation is None
            else (f", sketch deviation {shp.sketch_deviation:.3g} of the diameter")
        )
        console.print(
            f"realizations: {shp.count}{'+' if shp.capped else ''} by {shp.method}, selected "
            f"#{shp.selected}, residual {shp.residual:.2g}{dev}",
            highlight=False,
            markup=False,
        )


def case_legend() -> str:
    """Text explaining each merge case name."""
    return "\n".join(f"{k}: {v}" for k, v in CASE_DESCRIPTIONS.items())


# ------------------------------------------------------------------ gains
def _g(x: float | None, none: str = "-") -> str:
    return none if x is None else f"{x:.4g}"


def _kstar(s: object) -> str:
    st = s.min_gain_status  # type: ignore[attr-defined]
    if st == "zero":
        return "0"
    if st == "boundary":
        return _g(s.exact_min_gain)  # type: ignore[attr-defined]
    if st == "below-range":
        return "< range"
    if st == "none":
        return "NO GAIN"
    return "-"


def _paper(s: object, lo: float, hi: float) -> str:
    p = s.paper  # type: ignore[attr-defined]
    if not p.applicable:
        return "n/a"
    return "certifies " + format_intervals(p.intervals, lo, hi)


def gains_rows(g: GainsReport) -> list[list[str]]:
    """One row per merge step: the columns of :data:`GAINS_COLUMNS`."""
    res, f = g.result, g.check.formation
    assert res is not None and f is not None
    lo, hi = res.search_range
    rows = []
    for s in res.steps:
        rows.append(
            [
                str(s.index),
                ", ".join(f.ids[a] for a in s.agents),
                s.case,
                ", ".join(f.edge_key(f.edges[k]) for k in s.edges),
                _kstar(s),
                format_intervals(s.stabilizing_intervals, lo, hi),
                _paper(s, lo, hi),
                _g(s.paper.quoted),
                f"{_g(s.gain)} ({s.gain_source})",
                _g(s.rate),
                "yes" if s.certified else "NO",
            ]
        )
    return rows


GAINS_COLUMNS = [
    "step",
    "joining",
    "case",
    "new edges",
    "exact k*",
    "stabilizing k",
    "Lemma 4 (paper)",
    "paper quoted",
    "gain",
    "rate after",
    "certified",
]
#: The text output splits the columns over two tables to fit a terminal.
_TABLE_A = (0, 1, 2, 3, 8, 9, 10)
_TABLE_B = (0, 4, 5, 6, 7)


def render_gains_text(reports: Sequence[GainsReport], console: Console) -> None:
    for g in reports:
        res, f = g.result, g.check.formation
        head = f"{g.path}: {g.status}"
        if res is not None and res.final is not None:
            head += (
                f" — final decay rate {res.final.rate:.4g} "
                f"({'certified' if res.final.certified else 'NOT certified'})"
            )
        console.print(head, style=_STATUS_STYLE.get(g.status), highlight=False, markup=False)
        if res is not None and f is not None:
            rows = gains_rows(g)
            for title, cols in (
                ("merge steps and the gains used", _TABLE_A),
                (
                    "exact gain analysis per step (earlier gains fixed, new edges "
                    "share k) beside the paper's",
                    _TABLE_B,
                ),
            ):
                t = Table(title=title, title_justify="left")
                for c in cols:
                    t.add_column(GAINS_COLUMNS[c])
                for row in rows:
                    t.add_row(*[row[c] for c in cols])
                console.print(t)
            if res.final is not None:
                _final_text(g, console)
        print_findings(console, g.path, g.findings)


def _final_text(g: GainsReport, console: Console) -> None:
    res, f = g.result, g.check.formation
    assert res is not None and f is not None and res.final is not None
    fin = res.final
    cert = fin.certificate
    line = (
        f"final formation: spectral abscissa {fin.spectral_abscissa:.6g}, decay rate {fin.rate:.6g}"
    )
    if cert is not None:
        line += (
            f"; Lyapunov certificate: lambda_min(P) = {cert.min_eig_P:.3g}, "
            f"lambda_max(A^T P + P A) = {cert.max_eig_lyap:.3g}, "
            f"{'re-checked' if cert.valid else 'FAILED re-check'}"
        )
    console.print(line, highlight=False, markup=False)
    if fin.slowest_modes:
        console.print(
            "slowest mode: " + fin.slowest_modes[0].description, highlight=False, markup=False
        )
    if res.maximize is not None:
        console.print(
            f"maximize-rate: rate {res.maximize.get('rate', 0):.6g} (the spec's/default "
            f"gains give {_g(res.spec_rate)}); {res.maximize.get('method')}; "
            f"{res.maximize.get('note', '')}",
            highlight=False,
            markup=False,
        )
    if res.margins and len(res.margins) <= 80:
        lo, hi = res.search_range
        t = Table(title="gain margins of the final formation (others fixed)", title_justify="left")
        for c in ("edge(s)", "gain", "stable for", "at its own step", "note"):
            t.add_column(c)
        for mg in res.margins:
            t.add_row(
                ", ".join(f.edge_key(f.edges[k]) for k in mg.edges),
                _g(mg.value),
                format_intervals([mg.final], lo, hi),
                "-" if mg.at_step is None else format_intervals([mg.at_step], lo, hi),
                "narrower than at its step: a later step closed a cycle through it"
                if mg.critical_later
                else "",
            )
        console.print(t)


def render_gains_json(reports: Sequence[GainsReport]) -> str:
    doc = {"tool": "hetform", "version": __version__, "files": [g.to_dict() for g in reports]}
    return json.dumps(doc, indent=2, allow_nan=False) + "\n"


def gains_markdown(g: GainsReport) -> str:
    """A stability report a person can read and attach to a design review."""
    res, f = g.result, g.check.formation
    out: list[str] = []
    name = g.check.name or g.path
    out.append(f"# Stability report: {name}\n")
    out.append(f"Spec: `{g.path}` — hetform {__version__} — verdict: **{g.status}**\n")
    if res is None or f is None:
        out.append("No synthesis was possible:\n")
        out += [f"- {finding_line(g.path, x)}" for x in g.findings]
        return "\n".join(out) + "\n"
    lo, hi = res.search_range
    rep = g.check
    assert rep.generic is not None and rep.persistence is not None and rep.shape is not None
    out.append("## Formation\n")
    out.append(
        f"- {f.n} agents, {f.m} edges, class {f.formation_class}; generic rank "
        f"{rep.generic.rank}/{rep.generic.required_rank}"
        + (f", rank at the target shape {rep.infinitesimal.rank}" if rep.infinitesimal else "")
    )
    out.append(
        f"- persistent: {rep.persistence.persistent}; structure "
        f"{rep.persistence.structure} ("
        + ", ".join(f.ids[i] for i in rep.persistence.leaders)
        + ")"
    )
    out.append(
        f"- target shape: realization #{rep.shape.selected} of {rep.shape.count} "
        f"({rep.shape.method}); constraint residual {rep.shape.residual:.2g}\n"
    )
    out.append("| agent | sensing | x | y |\n|---|---|---|---|")
    pos = rep.shape.positions
    assert pos is not None
    for i, a in enumerate(f.agents):
        out.append(f"| {a.id} | {a.sensing} | {pos[i, 0]:.6g} | {pos[i, 1]:.6g} |")
    out.append("\n## Merge steps\n")
    out.append(
        "Each step adds agents to the formation so far; the gains of earlier steps are "
        "fixed and the step's new edges share one gain k (scaled by the spec's ratios "
        f"when the spec gives them). Search range [{lo:g}, {hi:g}].\n"
    )
    out.append("| " + " | ".join(GAINS_COLUMNS) + " |")
    out.append("|" + "---|" * len(GAINS_COLUMNS))
    for row in gains_rows(g):
        out.append("| " + " | ".join(row) + " |")
    out.append(
        """
- **exact k\\***: the infimum of the gains k that make the merged formation locally
  exponentially stable, from root-finding on the spectral abscissa (interval ends refined to
  relative precision {rtol:g}). "0" means stable at the bottom of the range and, to
  first order, as k -> 0.
- **Lemma 4 (paper)**: the gains for which the paper's sufficient condition
  2 lambda_min(A+A^T) > |B+C^T|^2 lambda_max(D^-1) holds on the actual blocks (coordinates
  relative to the anchor agent); "n/a" when its hypothesis (A+A^T > 0, D > 0) fails.
- **paper quoted**: the number printed in the paper for this step, when known. It is a
  sufficient bound derived with algebraic slips (docs/theory.md); the exact columns are what
  is true of the model.
""".format(rtol=res.tolerances.get("root_rtol", 0))
    )
    for s in res.steps:
        if s.notes:
            out += [f"- step {s.index}: {n}" for n in s.notes]
    fin = res.final
    if fin is not None:
        out.append("## Final formation\n")
        out.append(
            f"- spectral abscissa {fin.spectral_abscissa:.6g}, decay rate {fin.rate:.6g}, "
            f"certified: **{'yes' if fin.certified else 'NO'}**"
        )
        if fin.certificate is not None:
            c = fin.certificate
            out.append(
                f"- Lyapunov certificate on the reduced coordinates: lambda_min(P) = "
                f"{c.min_eig_P:.4g} > 0, lambda_max(A^T P + P A) = {c.max_eig_lyap:.4g} < 0, "
                f"certified decay rate {c.margin:.4g}; re-checked independently: "
                f"{'passed' if c.valid else 'FAILED'}"
            )
        if fin.eigenvalues:
            ev = ", ".join(f"{z.real:.4g}{z.imag:+.3g}j" for z in fin.eigenvalues[:6])
            out.append(f"- slowest eigenvalues: {ev}")
        for mode in fin.slowest_modes[:2]:
            out.append(f"- mode: {mode.description}")
        if res.maximize is not None:
            out.append(
                f"- maximize-rate: rate {res.maximize.get('rate', 0):.6g} "
                f"(before: {_g(res.spec_rate)}); {res.maximize.get('method')}"
            )
        out.append("\n### Gain margins (each gain varied alone, the others fixed)\n")
        out.append("| edge(s) | gain | final formation stable for | at its own step | |")
        out.append("|---|---|---|---|---|")
        for mg in res.margins:
            out.append(
                "| "
                + ", ".join(f.edge_key(f.edges[k]) for k in mg.edges)
                + f" | {_g(mg.value)} | {format_intervals([mg.final], lo, hi)} | "
                + ("-" if mg.at_step is None else format_intervals([mg.at_step], lo, hi))
                + " | "
                + ("**critical later**" if mg.critical_later else "")
                + " |"
            )
    out.append("\n## Gains to use\n")
    out.append("| edge | gain |\n|---|---|")
    for k, e in enumerate(f.edges):
        out.append(f"| {f.edge_key(e)} | {_g(res.gains[k])} |")
    if g.findings:
        out.append("\n## Findings\n")
        out += [f"- {x.severity}: {x.message} [{x.rule}]" for x in g.findings]
    tol = ", ".join(f"{k} = {v:g}" for k, v in res.tolerances.items())
    out.append(f"\nTolerances: {tol}.\n")
    return "\n".join(out) + "\n"
