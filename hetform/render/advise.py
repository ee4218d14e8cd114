"""The reports of ``hetform advise``: text (rich), Markdown and the JSON document of an
:class:`~hetform.analyses.advise.AdviceResult`.

The text and the Markdown share their cells and lines (:func:`headline`,
:func:`problem_line`, :func:`alternative_rows`, :func:`detail_lines`, :func:`footer`);
the JSON output (:func:`advice_json`) is the versioned envelope
``{"tool": "hetform", "version", "files": [advice_document(result)]}`` of ``hetform check``
and ``hetform gains`` (schema: docs/spec.md), with non-finite numbers as ``null``.
"""

from __future__ import annotations

import json
from collections.abc import Sequence

from rich.console import Console
from rich.table import Table

from hetform import __version__
from hetform.analyses.advise import AdviceResult, Alternative, StepHealth, StepProblem
from hetform.analyses.verbosity import list_limit
from hetform.core.model import Formation
from hetform.render.design import md_row
from hetform.render.json import document, finite_number
from hetform.synthesis import format_intervals


# ------------------------------------------------------------------ cells (text and Markdown)
def _ids(f: Formation, agents: Sequence[int]) -> str:
    return ", ".join(f.agents[a].id for a in agents)


def _num(x: float | None) -> str:
    return "-" if x is None else f"{x:.4g}"


def headline(res: AdviceResult) -> str:
    """The first line of the report."""
    if not res.problems:
        return f"{res.path}: nothing to advise — no merge step has a problem"
    advised = [p for p in res.problems if p.advised]
    parts = [f"{len(res.problems)} problem step(s)"]
    for p in advised:
        fixing = sum(a.fixes_step for a in p.alternatives)
        every = sum(a.fixes_all for a in p.alternatives)
        parts.append(
            f"step {p.step}: {len(p.alternatives)} alternative(s) evaluated, {fixing} fix it, "
            f"{every} also leave every step and the final formation certified"
        )
    return f"{res.path}: " + "; ".join(parts)


def problem_line(res: AdviceResult, p: StepProblem) -> str:
    """``step s (agents, case): what is wrong``."""
    lo, hi = res.search_range
    msgs = [m.replace("in the search range", f"in [{lo:g}, {hi:g}]") for m in p.health.messages]
    return f"step {p.step} ({_ids(res.formation, p.agents)}, {p.case}): " + "; ".join(msgs)


def _fixes(a: Alternative) -> str:
    """``all`` (the step, every later step and the final formation), ``step``, or ``no``."""
    if a.fixes_all:
        return "all"
    if a.fixes_step:
        first = a.evidence.first_uncertified
        return "step" if first is None else f"step (not {first})"
    return "no"


def change_cell(a: Alternative) -> str:
    """The change in a few words (the description says it in full)."""
    c = a.change
    if c.moved is not None and a.move is not None:
        return f"{c.moved[0]} by {a.move.distance:.4g}"
    if c.sensing is not None:
        return f"{c.sensing[0]}: {c.sensing[2]}"
    if c.added:
        return ", ".join(c.added) + (" for " + ", ".join(c.removed) if c.removed else "")
    return "gains " + ", ".join(c.rechosen) if c.rechosen else a.kind


#: The columns of the alternatives table: rank, kind, the change, the step's exact stabilizing
#: set, the gain chosen, the rate after the step at it, the best rate over the range, the final
#: formation's rate, what it fixes.
COLUMNS = ["#", "kind", "change", "stabilizing k", "gain", "rate", "best", "final", "fixes"]


def alternative_rows(res: AdviceResult, p: StepProblem) -> list[list[str]]:
    """One row per ranked alternative (:data:`COLUMNS`)."""
    lo, hi = res.search_range
    rows = []
    for a in p.alternatives:
        h = a.evidence.step
        rows.append(
            [
                str(a.rank),
                a.kind,
                change_cell(a),
                format_intervals(h.intervals, lo, hi),
                _num(h.gain),
                _num(h.rate),
                _num(h.best_rate),
                _num(a.evidence.final_rate),
                _fixes(a),
            ]
        )
    return rows


def detail_lines(p: StepProblem, limit: int | None = None) -> list[str]:
    """What the table cannot hold: each alternative's description and what it leaves, the move
    search's statement, the rejected candidates (the first ``limit`` of them)."""
    out = []
    for a in p.alternatives:
        out.append(f"#{a.rank} {a.description}" + _remaining(a))
        if a.move is not None:
            out.append(f"   move search: {a.move.statement}")
    shown = p.rejected if limit is None else p.rejected[:limit]
    out += [f"rejected {r.kind}: {r.description}: {r.reason}" for r in shown]
    if len(shown) < len(p.rejected):
        out.append(
            f"... and {len(p.rejected) - len(shown)} more rejected (--format json lists them)"
        )
    return out


def _remaining(a: Alternative) -> str:
    ev = a.evidence
    if not a.fixes_step:
        return " — does not fix the step: " + "; ".join(ev.step.messages or ("not certified",))
    if not a.fixes_all:
        what = (
            f"step {ev.first_uncertified}"
            if ev.first_uncertified is not None
            else "the final formation"
        )
        return f" — {what} is then not certified"
    return ""


def footer(res: AdviceResult) -> str:
    """The tests, the gain range, the ranking and the time, as one line."""
    t = res.thresholds
    lo, hi = res.search_range
    return (
        f"tests: small margin = best decay rate below {t['small_margin_ratio']:g} x the rate "
        f"before the step; near-degenerate = singular value ratio below "
        f"{t['near_degenerate_rtol']:g} after the step; gain range [{lo:g}, {hi:g}]; ranked by "
        f"fixes all, fixes the step, final decay rate ({int(t['rate_digits'])} digits), change "
        f"size; {res.seconds:.3g} s"
    )


def apply_hint(res: AdviceResult) -> str:
    """The command that applies an alternative of the first advised step ("" when none)."""
    first = next((p for p in res.problems if p.advised and p.alternatives), None)
    if first is None:
        return ""
    return (
        f"apply one: hetform advise {res.path} --write-spec OUT.yaml --step {first.step} --apply N"
    )


# ------------------------------------------------------------------ text and Markdown
#: Rejected candidates named per step in the text report (all of them in Markdown and JSON,
#: and in the text with ``--verbose``).
REJECTED_LINES = 3


def render_advice_text(res: AdviceResult, console: Console) -> None:
    """The text report (rich tables)."""

    def say(line: str, style: str | None = None) -> None:
        console.print(line, style=style, highlight=False, markup=False)

    say(headline(res), "yellow" if res.problems else "green")
    for p in res.problems:
        say(problem_line(res, p))
        if not p.advised:
            say(f"  not advised: {p.reason}")
            continue
        t = Table(title=f"ranked alternatives for step {p.step}", title_justify="left")
        keep = [i for i, c in enumerate(COLUMNS) if c != "change"]  # (each #N line below)
        for i in keep:
            t.add_column(COLUMNS[i], no_wrap=True)
        for row in alternative_rows(res, p):
            t.add_row(*[row[i] for i in keep])
        console.print(t)
        for line in detail_lines(p, list_limit(REJECTED_LINES)):
            say(line)
    for n in res.notes:
        say(f"note: {n}")
    if res.problems:
        hint = apply_hint(res)
        if hint:
            say(hint)
    say(footer(res))


def advice_markdown(res: AdviceResult) -> str:
    """A standalone Markdown report."""
    out = [f"# Advice: {res.formation.name}\n", f"Spec: `{res.path}` — hetform {__version__}\n"]
    out.append(headline(res) + "\n")
    for p in res.problems:
        out.append(f"## Step {p.step}\n")
        out.append(problem_line(res, p) + "\n")
        if not p.advised:
            out.append(f"Not advised: {p.reason}\n")
            continue
        out.append(md_row(COLUMNS))
        out.append("|" + "---|" * len(COLUMNS))
        out += [md_row(row) for row in alternative_rows(res, p)]
        out.append("")
        out += [f"- {line}" for line in detail_lines(p)]
        out.append("")
    out += [f"Note: {n}\n" for n in res.notes]
    out.append(footer(res) + "\n")
    return "\n".join(out)


# ------------------------------------------------------------------ the JSON document
def _health_document(h: StepHealth) -> dict[str, object]:
    return {
        "problems": list(h.problems),
        "messages": list(h.messages),
        "stabilizing_intervals": [document(iv) for iv in h.intervals],
        "min_gain_status": h.min_gain_status,
        "exact_min_gain": finite_number(h.exact_min_gain),
        "gain": finite_number(h.gain),
        "gain_source": h.gain_source,
        "rate": finite_number(h.rate),
        "certified": h.certified,
        "best_rate": finite_number(h.best_rate),
        "best_rate_gain": finite_number(h.best_rate_gain),
        "previous_rate": finite_number(h.previous_rate),
        "shape_ratio": finite_number(h.shape_ratio),
        "previous_shape_ratio": finite_number(h.previous_shape_ratio),
    }


def _alternative_document(a: Alternative, f: Formation) -> dict[str, object]:
    c, ev, ms = a.change, a.evidence, a.move
    alt_f = a.formation if a.formation is not None else f
    return {
        "rank": a.rank,
        "kind": a.kind,
        "description": a.description,
        "fixes_step": a.fixes_step,
        "fixes_all": a.fixes_all,
        "change": {
            "removed": list(c.removed),
            "added": list(c.added),
            "sensing": None
            if c.sensing is None
            else {"agent": c.sensing[0], "from": c.sensing[1], "to": c.sensing[2]},
            "moved": None
            if c.moved is None
            else {"agent": c.moved[0], "from": list(c.moved[1]), "to": list(c.moved[2])},
            "rechosen": list(c.rechosen),
            "size": c.size,
        },
        "evidence": {
            "case": ev.case,
            "step": _health_document(ev.step),
            "steps_certified": ev.steps_certified,
            "steps": ev.steps,
            "first_uncertified": ev.first_uncertified,
            "final_rate": finite_number(ev.final_rate),
            "final_certified": ev.final_certified,
            "gains": {
                alt_f.edge_key(e): finite_number(g)
                for e, g in zip(alt_f.edges, ev.gains, strict=False)
            },
        },
        "move": None
        if ms is None
        else {
            "distance": ms.distance,
            "relative": ms.relative,
            "scale": ms.scale,
            "direction": list(ms.direction),
            "infeasible": ms.infeasible,
            "grid_distance": ms.grid_distance,
            "directions": ms.directions,
            "radii": list(ms.radii),
            "rtol": ms.rtol,
            "evaluations": ms.evaluations,
            "statement": ms.statement,
        },
    }


def _problem_document(p: StepProblem, f: Formation) -> dict[str, object]:
    return {
        "step": p.step,
        "agents": [f.agents[a].id for a in p.agents],
        "case": p.case,
        **_health_document(p.health),
        "advised": p.advised,
        "reason": p.reason,
        "alternatives": [_alternative_document(a, f) for a in p.alternatives],
        "rejected": [
            {"kind": r.kind, "description": r.description, "reason": r.reason} for r in p.rejected
        ],
        "seconds": p.seconds,
    }


def advice_document(res: AdviceResult) -> dict[str, object]:
    """The document of one advised file (an item of the output's ``files``): plain Python
    data (docs/spec.md)."""
    f = res.formation
    return {
        "path": res.path,
        "name": f.name,
        "advice_given": res.advice_given,
        "search_range": list(res.search_range),
        "thresholds": dict(res.thresholds),
        "problems": [_problem_document(p, f) for p in res.problems],
        "notes": list(res.notes),
        "seconds": res.seconds,
    }


def advice_json(res: AdviceResult) -> str:
    """The JSON output of ``hetform advise``: ``{"tool", "version", "files": [document]}``."""
    doc = {"tool": "hetform", "version": __version__, "files": [advice_document(res)]}
    return json.dumps(doc, indent=2, allow_nan=False) + "\n"
