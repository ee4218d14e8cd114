"""The reports of ``hetform design``: text (rich), Markdown and the JSON document of a
:class:`~hetform.analyses.design.DesignResult`.

The text and the Markdown share their cells and lines (:func:`summary_line`,
:func:`step_rows`, :func:`evidence_rows`, :func:`detail_lines`); the JSON document
(:func:`design_document`, schema: docs/spec.md) is plain Python data written by
:func:`design_json` the way :mod:`hetform.render.json` writes its documents: versioned
(``"tool"``, ``"version"``, ``"command"``), ``indent=2``, non-finite numbers as ``null``.
"""

from __future__ import annotations

import json
from collections.abc import Iterable

from rich.console import Console
from rich.table import Table

from hetform import __version__
from hetform.analyses.design import STATUS_DESIGNED, DesignResult, DesignStep
from hetform.render.cells import short_number, yes_no
from hetform.render.json import document, finite_number
from hetform.render.text import print_findings
from hetform.synthesis import format_intervals

# ------------------------------------------------------------------ shared helpers


def md_row(cells: Iterable[object]) -> str:
    """One Markdown table row; ``|`` in a cell is escaped."""
    return "| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |"


# ------------------------------------------------------------------ cells and lines
def _edges(s: DesignStep) -> str:
    return ", ".join(e.key + (" (fixed)" if e.fixed else "") for e in s.edges)


def _gain(s: DesignStep) -> str:
    if s.gain is None:
        return "-"
    return f"{s.gain:.4g}" + ("" if s.gain_source == "default" else f" ({s.gain_source})")


def summary_line(res: DesignResult) -> str:
    """One line: what was designed and the verdict."""
    head = f"{res.path}: {res.status}"
    f = res.formation
    if f is None:
        return f"{head} — nothing designed ({len(res.unjoined)} agent(s) not joined)"
    cases: dict[str, int] = {}
    for s in res.steps:
        cases[s.case] = cases.get(s.case, 0) + 1
    parts = ", ".join(f"{n} {c}" for c, n in cases.items())
    worst = min(res.steps, key=lambda s: s.margin)
    line = (
        f"{head} — {f.n} agents, {f.m} edges, {len(res.steps)} merge "
        f"step{'' if len(res.steps) == 1 else 's'} ({parts}); "
        f"final decay rate {short_number(res.rate)}"
    )
    if res.final is not None:
        line += f" ({'certified' if res.final.certified else 'NOT certified'})"
    line += f"; worst step margin {worst.margin:.4g} (step {worst.index})"
    if res.unjoined:
        line += f"; {len(res.unjoined)} agent(s) NOT joined"
    return line


#: The steps table and the evidence table (text and Markdown).
STEP_COLUMNS = ("step", "joining", "case", "new edges", "via", "gain", "margin", "rate after")
EVIDENCE_COLUMNS = (
    "step",
    "stabilizing k",
    "certified",
    "|sin|",
    "candidates",
    "next best (margin)",
)


def step_rows(res: DesignResult) -> list[list[str]]:
    """The cells of the steps table."""
    return [
        [
            str(s.index),
            ", ".join(s.agents),
            s.case,
            _edges(s),
            ", ".join(s.via) or "-",
            _gain(s),
            f"{s.margin:.4g}",
            f"{s.rate:.4g}",
        ]
        for s in res.steps
    ]


def evidence_rows(res: DesignResult) -> list[list[str]]:
    """The cells of the evidence table: the stabilizing set the gain lies in, the certificate,
    the rows' conditioning, the candidates evaluated (usable / all) and the best of the others."""
    assert res.settings is not None
    lo, hi = res.settings.gain_range
    out = []
    for s in res.steps:
        r = s.runner_up
        nxt = (
            "-"
            if r is None
            else f"{r.case}{' via ' + ', '.join(r.via) if r.via else ''} {', '.join(r.edges)} "
            f"({short_number(r.margin)})"
        )
        out.append(
            [
                str(s.index),
                format_intervals(s.intervals, lo, hi),
                yes_no(s.certified),
                f"{s.sin:.3g}",
                f"{s.usable}/{s.candidates}",
                nxt,
            ]
        )
    return out


#: (title, columns, rows) of the report's tables, in order.
TABLES = (
    ("merge steps, each chosen for the largest margin", STEP_COLUMNS, step_rows),
    ("evidence per step", EVIDENCE_COLUMNS, evidence_rows),
)


def detail_lines(res: DesignResult) -> list[str]:
    """Agents not joined, dropped edges, the re-check and the settings, as lines."""
    out = [f"not joined: {u.agent}: {u.reason}" for u in res.unjoined]
    if res.dropped_edges:
        out.append("fixed edges not kept (an end did not join): " + ", ".join(res.dropped_edges))
    if res.final is not None:
        bad = [s.index for s in res.recheck if not s.certified]
        out.append(
            "re-check: merge order classified again: "
            + ("same cases" if res.cases_agree else "DIFFERENT cases")
            + "; every step certified again over the designed formation: "
            + ("yes" if not bad else f"NO (steps {bad})")
            + f"; final formation: spectral abscissa {res.final.spectral_abscissa:.6g}, "
            + ("certified (certificate re-checked)" if res.final.certified else "NOT certified")
        )
    st = res.settings
    if st is not None:
        lo, hi = st.gain_range
        out.append(
            f"settings: the {st.neighbours} nearest placed agents are candidate neighbours, the "
            f"best step of the {st.frontier} unplaced agents nearest to them is taken; gain "
            f"range [{lo:g}, {hi:g}], reference gain {st.ref_gain:g}, "
            + (f"required rate {st.min_rate:g}" if st.min_rate is not None else "no required rate")
            + f"; {res.seconds:.3g} s"
        )
    return out


# ------------------------------------------------------------------ text and Markdown
def render_design_text(res: DesignResult, console: Console) -> None:
    """The text report (rich tables)."""
    style = "bold green" if res.status == STATUS_DESIGNED else "bold red"
    console.print(summary_line(res), style=style, highlight=False, markup=False)
    for title, columns, rows in TABLES if res.steps else ():
        t = Table(title=title, title_justify="left")
        for c in columns:
            t.add_column(c)
        for row in rows(res):
            t.add_row(*row)
        console.print(t)
    for line in detail_lines(res):
        console.print(line, highlight=False, markup=False)
    print_findings(console, res.path, res.findings)


def design_markdown(res: DesignResult) -> str:
    """A standalone Markdown report of the design."""
    out = [f"# Design of {res.name or res.path}", "", summary_line(res), ""]
    for title, columns, rows in TABLES if res.steps else ():
        out += [
            f"## {title[0].upper()}{title[1:]}",
            "",
            md_row(columns),
            "|" + "---|" * len(columns),
        ]
        out += [md_row(row) for row in rows(res)] + [""]
    details = detail_lines(res)
    if details:
        out += ["## Details", ""] + [f"- {line}" for line in details] + [""]
    if res.findings:
        out += ["## Findings", ""]
        out += [f"- {f.severity}: {f.message} [`{f.rule}`]" for f in res.findings] + [""]
    return "\n".join(out)


# ------------------------------------------------------------------ the JSON document
def _step_document(s: DesignStep) -> dict[str, object]:
    r = s.runner_up
    return {
        "index": s.index,
        "agents": list(s.agents),
        "case": s.case,
        "via": list(s.via),
        "edges": [
            {
                "from": e.tail,
                "to": e.head,
                "kind": e.kind,
                "distance": finite_number(e.distance),
                "bearing": None if e.bearing is None else list(e.bearing),
                "gain": finite_number(e.gain),
                "fixed": e.fixed,
            }
            for e in s.edges
        ],
        "gain": finite_number(s.gain),
        "gain_source": s.gain_source,
        "stabilizing_intervals": [document(i) for i in s.intervals],
        "rate_intervals": [document(i) for i in s.rate_intervals],
        "margin": finite_number(s.margin),
        "rate": finite_number(s.rate),
        "sin": finite_number(s.sin),
        "method": s.method,
        "certified": s.certified,
        "candidates": s.candidates,
        "usable": s.usable,
        "runner_up": None
        if r is None
        else {
            "case": r.case,
            "via": list(r.via),
            "edges": list(r.edges),
            "gain": finite_number(r.gain),
            "margin": finite_number(r.margin),
            "sin": finite_number(r.sin),
            "reaches_min_rate": r.reaches_min_rate,
        },
    }


def _recheck_document(res: DesignResult) -> dict[str, object] | None:
    fin = res.final
    if fin is None:
        return None
    return {
        "cases_agree": res.cases_agree,
        "steps": [
            {
                "index": s.index,
                "spectral_abscissa": finite_number(s.spectral_abscissa),
                "certified": s.certified,
            }
            for s in res.recheck
        ],
        "final": {
            "spectral_abscissa": finite_number(fin.spectral_abscissa),
            "rate": finite_number(fin.rate),
            "certified": bool(fin.certified),
            "reasons": list(fin.reasons),
        },
    }


def design_document(res: DesignResult) -> dict[str, object]:
    """The versioned JSON document of ``hetform design`` (docs/spec.md): plain Python data,
    ``{"tool": "hetform", "version", "command": "design", "path", ...}``."""
    st = res.settings
    return {
        "tool": "hetform",
        "version": __version__,
        "command": "design",
        "path": res.path,
        "name": res.name,
        "status": res.status,
        "settings": None
        if st is None
        else {
            "neighbours": st.neighbours,
            "frontier": st.frontier,
            "gain_range": list(st.gain_range),
            "min_rate": st.min_rate,
            "ref_gain": st.ref_gain,
        },
        "agents": None if res.formation is None else res.formation.n,
        "edges": None if res.formation is None else res.formation.m,
        "rate": finite_number(res.rate),
        "worst_margin": finite_number(res.worst_margin),
        "steps": [_step_document(s) for s in res.steps],
        "unjoined": [{"agent": u.agent, "reason": u.reason} for u in res.unjoined],
        "dropped_edges": list(res.dropped_edges),
        "recheck": _recheck_document(res),
        "findings": [document(f) for f in res.findings],
        "seconds": res.seconds,
    }


def design_json(res: DesignResult) -> str:
    """The JSON output of ``hetform design``."""
    return json.dumps(design_document(res), indent=2, allow_nan=False) + "\n"
