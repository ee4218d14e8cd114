"""Fixtures shared by the synthesis tests: the paper's six-agent example, synthesized."""

from __future__ import annotations

import pytest

from hetform.geometry.shape import realize
from hetform.geometry.structure import merge_order
from hetform.synthesis import synthesize
from tests.catalogue import six_agents
from tests.synthesis.helpers import K2_PAPER, K7_PAPER


@pytest.fixture(scope="module")
def six():
    f = six_agents()
    p = realize(f).positions
    res = synthesize(f, p, merge_order(f), quoted={"R1->R3": K2_PAPER, "R4->R5": K7_PAPER})
    return f, p, res
