"""The reports of ``hetform advise`` (:mod:`hetform.render.advise`) on the counter-example:
the JSON envelope of one file, non-finite numbers as null, the text and Markdown reports."""

from __future__ import annotations

import io
import json
from dataclasses import replace
from pathlib import Path

import pytest
from rich.console import Console

from hetform import __version__
from hetform.analyses.advise import AdviceResult, AdviseOptions, advise
from hetform.io.spec import load_spec
from hetform.render.advise import (
    COLUMNS,
    advice_document,
    advice_json,
    advice_markdown,
    apply_hint,
    footer,
    headline,
    render_advice_text,
)
from hetform.render.design import md_row

ROOT = Path(__file__).resolve().parents[2]
COUNTER = ROOT / "specs" / "no-stabilizing-gain.yaml"
TRIANGLE = ROOT / "specs" / "triangle.yaml"


def _advise(path: Path) -> AdviceResult:
    f = load_spec(str(path)).formation
    assert f is not None
    return advise(f, AdviseOptions(move=False), path=str(path))


@pytest.fixture(scope="module")
def res() -> AdviceResult:
    return _advise(COUNTER)


def test_json_is_the_versioned_envelope_of_one_file(res):
    doc = json.loads(advice_json(res))
    assert doc == {
        "tool": "hetform",
        "version": __version__,
        "files": [json.loads(json.dumps(advice_document(res)))],
    }
    (p,) = doc["files"][0]["problems"]
    assert p["step"] == 1 and p["agents"] == ["C"] and len(p["alternatives"]) == 3


def test_non_finite_numbers_are_null(res):
    p = res.problems[0]
    bad = replace(res, problems=(replace(p, health=replace(p.health, rate=float("nan"))),))
    (q,) = json.loads(advice_json(bad))["files"][0]["problems"]
    assert q["rate"] is None


def test_text_report(res):
    buf = io.StringIO()
    render_advice_text(res, Console(file=buf, width=200, color_system=None, soft_wrap=True))
    lines = buf.getvalue().splitlines()
    assert lines[0] == headline(res) and lines[-1] == footer(res)
    assert apply_hint(res) in lines and "ranked alternatives for step 1" in lines
    assert any(line.startswith("#1 ") for line in lines)


def test_markdown_report(res):
    md = advice_markdown(res)
    assert md.startswith(f"# Advice: {res.formation.name}\n")
    assert md_row(COLUMNS) in md and "## Step 1" in md and md.endswith(footer(res) + "\n")


def test_nothing_to_advise():
    ok = _advise(TRIANGLE)
    assert not ok.problems and apply_hint(ok) == ""
    assert headline(ok).endswith("nothing to advise — no merge step has a problem")
    assert json.loads(advice_json(ok))["files"][0]["problems"] == []
