"""Every analysis command's JSON on the shipped specs and grown formations is what was recorded.

The guard of the redesign (behaviour unchanged): ``tests/golden/cases.py`` says how the
outputs were recorded and how they are compared (numbers to 1e-6 relative, floor 1e-9).
"""

from __future__ import annotations

import json

import pytest

from tests.golden.cases import COMMANDS, differences, path_of, run, specs

CASES = [(c, s) for s in specs() for c in COMMANDS]


def test_the_golden_outputs_exist():
    assert len(specs()) >= 13
    missing = [str(path_of(c, s)) for c, s in CASES if not path_of(c, s).exists()]
    assert not missing, missing


@pytest.mark.slow
@pytest.mark.parametrize(("command", "spec"), CASES, ids=[f"{s.stem}-{c}" for c, s in CASES])
def test_output_is_the_recorded_one(command, spec):
    old = json.loads(path_of(command, spec).read_text())
    diffs = differences(old, run(command, spec))
    assert not diffs, "\n".join(diffs[:10])


def test_differences_see_a_changed_number_and_ignore_rounding():
    old = {"rate": 0.25, "msg": "abscissa -0.0115 at k = 3", "noise": 1e-16, "n": [1, 2]}
    assert differences(old, {**old, "noise": 3e-16, "rate": 0.25 * (1 + 1e-9)}) == []
    assert differences(old, {**old, "rate": 0.2501})
    assert differences(old, {**old, "msg": "abscissa -0.0116 at k = 3"})
    assert differences(old, {**old, "msg": "abscissa -0.0115 at k = 4 (changed)"})
    assert differences(old, {**old, "n": [1, 2, 3]})
