"""Rendering of results: human text (rich), JSON.

Only this module and :mod:`hetform.cli` import rich.
"""

from __future__ import annotations

import json
from collections.abc import Sequence

from rich.console import Console
from rich.table import Table

from hetform import __version__
from hetform.check import STATUS_CERTIFIED, STATUS_FAILED, FileReport
from hetform.model import Finding
from hetform.structure import CASE_DESCRIPTIONS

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
        console.print(verdict_line(rep), style=_STATUS_STYLE.get(rep.status), highlight=False,
                      markup=False)
        if details and rep.formation is not None:
            _tables(rep, console)
        for f in rep.findings:
            console.print(finding_line(rep.path, f), style=_SEV_STYLE.get(f.severity),
                          highlight=False, markup=False)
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
        t = Table(title="merge order" + (" (derived)" if rep.merge.derived else ""),
                  title_justify="left")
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
            f"values {sv}; tolerance {inf.rank_tol:g} x largest)", highlight=False, markup=False)
    if shp.count:
        dev = "" if shp.sketch_deviation is None else (
            f", sketch deviation {shp.sketch_deviation:.3g} of the diameter")
        console.print(
            f"realizations: {shp.count}{'+' if shp.capped else ''} by {shp.method}, selected "
            f"#{shp.selected}, residual {shp.residual:.2g}{dev}", highlight=False, markup=False)


def case_legend() -> str:
    """Text explaining each merge case name."""
    return "\n".join(f"{k}: {v}" for k, v in CASE_DESCRIPTIONS.items())
