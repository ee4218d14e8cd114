"""The reports of ``hetform design`` (:mod:`hetform.render.design`) on a real design: the JSON
document and its text agree, non-finite numbers become null, the text and Markdown reports
hold the summary line and both tables."""

from __future__ import annotations

import io
import json
from dataclasses import replace
from pathlib import Path

import pytest
from rich.console import Console

from hetform import __version__
from hetform.analyses.design import DesignResult, design_path
from hetform.render.design import (
    EVIDENCE_COLUMNS,
    STEP_COLUMNS,
    design_document,
    design_json,
    design_markdown,
    finite_number,
    md_row,
    render_design_text,
    summary_line,
)

ROOT = Path(__file__).resolve().parents[2]
SIX = ROOT / "examples" / "design" / "six-agents.yaml"


@pytest.fixture(scope="module")
def res() -> DesignResult:
    return design_path(str(SIX))


def test_json_text_is_the_document(res):
    text = design_json(res)
    assert text.endswith("}\n")
    doc = json.loads(text)
    assert doc == json.loads(json.dumps(design_document(res)))
    assert (doc["tool"], doc["version"], doc["command"]) == ("hetform", __version__, "design")
    assert len(doc["steps"]) == len(res.steps) and doc["status"] == res.status


def test_non_finite_numbers_are_null(res):
    s0 = replace(res.steps[0], margin=float("inf"), sin=float("nan"))
    bad = replace(res, steps=(s0, *res.steps[1:]))
    doc = json.loads(design_json(bad))  # allow_nan=False: would raise on inf / nan
    assert doc["steps"][0]["margin"] is None and doc["steps"][0]["sin"] is None


def test_finite_number_and_md_row():
    assert finite_number(None) is None and finite_number(float("-inf")) is None
    assert finite_number(2) == 2.0 and isinstance(finite_number(2), float)
    assert md_row(["a|b", 1]) == "| a\\|b | 1 |"


def test_text_report(res):
    buf = io.StringIO()
    render_design_text(res, Console(file=buf, width=200, color_system=None, soft_wrap=True))
    out = buf.getvalue()
    assert out.splitlines()[0] == summary_line(res)
    assert "merge steps, each chosen for the largest margin" in out
    assert "evidence per step" in out and "settings:" in out


def test_markdown_report(res):
    md = design_markdown(res)
    assert md.startswith(f"# Design of {res.name}\n\n{summary_line(res)}\n")
    assert md_row(STEP_COLUMNS) in md and md_row(EVIDENCE_COLUMNS) in md
    assert "## Details" in md and "## Findings" not in md
