"""hetform against the literature: each spec in tests/literature/ is a formation from a
published paper, with the property the paper states (tests/literature_cases.py).

Every stated property is compared exactly (booleans, labels, integers: no floating-point
comparison). A case hetform gets wrong is marked ``xfail(strict=True)`` with the reason, so
a fix turns it into an XPASS failure and the mark must be removed.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from hetform.analyses.check import check_path
from hetform.render.json import document
from tests.literature_cases import CASES, CITATIONS

HERE = Path(__file__).resolve().parents[1] / "literature"

# Cases hetform got wrong when the corpus was written (fixed since; each is asserted normally
# now): the leader-remote-follower label, and continua found by least squares.
KNOWN_BUGS: dict[str, str] = {}


def _observed(rep: dict, key: str):  # type: ignore[no-untyped-def]
    rig = rep["rigidity"]
    per = rep["persistence"]
    if key in ("class", "generically_rigid", "infinitesimally_rigid", "minimal"):
        return rig[key]
    if key == "nontrivial_motions":
        return rig["required_rank"] - rig["rank"]
    if key in ("persistent", "constraint_consistent", "structure", "dof"):
        return per[key]
    if key == "realization_continuum":
        return rep["realization"]["continuum"]
    if key == "merge_cases":
        return {
            step["agents"][0]: step["case"]
            for step in rep["merge"]["steps"][1:]
            if len(step["agents"]) == 1
        }
    raise KeyError(key)


def _params():  # type: ignore[no-untyped-def]
    for case in CASES:
        cid = str(case["file"]).removesuffix(".yaml")
        marks = []
        if cid in KNOWN_BUGS:
            marks.append(pytest.mark.xfail(strict=True, reason=f"hetform bug: {KNOWN_BUGS[cid]}"))
        yield pytest.param(case, id=cid, marks=marks)


def test_corpus_is_complete() -> None:
    files = {p.name for p in HERE.glob("*.yaml")}
    listed = [str(c["file"]) for c in CASES]
    assert len(listed) == len(set(listed))
    assert files == set(listed)
    assert len(listed) >= 30
    for case in CASES:
        assert case["source"] in CITATIONS
        assert case["properties"], case["file"]


@pytest.mark.parametrize("case", list(_params()))
def test_literature_case(case: dict) -> None:
    path = HERE / str(case["file"])
    rep = document(check_path(path))
    assert rep["status"] != "error", rep["findings"]
    assert rep["rigidity"] is not None and rep["persistence"] is not None
    expected = case["properties"]
    assert isinstance(expected, dict)
    got = {key: _observed(rep, key) for key in expected}
    if "merge_cases" in expected:
        got["merge_cases"] = {a: got["merge_cases"].get(a) for a in expected["merge_cases"]}
    mismatches = {k: (expected[k], got[k]) for k in expected if got[k] != expected[k]}
    assert not mismatches, (
        f"{case['file']} ({CITATIONS[str(case['source'])][:60]}..., {case['where']}): "
        f"(expected, hetform) = {mismatches}"
    )
