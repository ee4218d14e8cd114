"""Realizations: exact construction, enumeration, selection, inconsistency, fallback."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hetform.model import make_formation
from hetform.shape import (
    CONSTRAINT_TOL,
    align,
    constraint_errors,
    realize,
)
from tests.catalogue import laman_distance, no_mixed_pair, six_agents, two_agents


def _independent_errors(f, p):
    """Constraint errors recomputed here, without hetform.shape."""
    out = []
    for e in f.edges:
        z = p[e.head] - p[e.tail]
        r = math.hypot(*z)
        if e.kind == "distance":
            out.append(abs(r - e.distance) / e.distance)
        else:
            out.append(math.hypot(z[0] / r - e.bearing[0], z[1] / r - e.bearing[1]))
    return np.array(out)


def test_two_agent_core_is_exact():
    r = realize(two_agents(4.0))
    assert r.count == 1 and r.method == "construction"
    np.testing.assert_allclose(r.positions[1] - r.positions[0], [4.0, 0.0], atol=1e-12)


def test_six_agent_positions_match_hand_derivation():
    # By hand (p2 = origin): g21 = (1,0), d12 = 5 -> p1 = (5,0).  g23 = (0,-1) and
    # d13 = 5 sqrt2 -> p3 = (0,-5).  g34 = (-1,1)/sqrt2 from p3 and d42 = 5:
    # t^2 - 5 sqrt2 t = 0, t = 5 sqrt2 -> p4 = (-5, 0) (t = 0 would put R4 on R3).
    # R6 from d61 = 7.66, d62 = 9.05: x = (9.05^2 - 7.66^2 + 25)/10, y = +-sqrt(9.05^2 - x^2).
    # R5 from g56 = (1,0) (same y as R6, left of it) and d45 = 7.66 from p4:
    # x5 = -5 +- sqrt(7.66^2 - y^2).  So 2 x 2 = 4 realizations.
    x6 = (9.05**2 - 7.66**2 + 25.0) / 10.0
    y6 = math.sqrt(9.05**2 - x6**2)
    x5 = -5.0 + math.sqrt(7.66**2 - y6**2)
    expected = np.array([[5, 0], [0, 0], [0, -5], [-5, 0], [x5, y6], [x6, y6]], dtype=float)
    f = six_agents()
    r = realize(f)
    assert r.count == 4 and not r.capped and r.method == "construction"
    got = r.positions - r.positions[1]
    np.testing.assert_allclose(got, expected, atol=1e-9)
    for p in r.realizations:
        assert np.max(_independent_errors(f, p)) < 10 * CONSTRAINT_TOL


def test_six_agent_realizations_are_distinct_and_include_flips():
    r = realize(six_agents())
    ys = sorted(round(float(p[5, 1] - p[1, 1]), 6) for p in r.realizations)
    assert ys[0] < 0 < ys[-1]  # R6 below and above the R1-R2 line


def test_realization_without_positions_is_ambiguous():
    f = six_agents()
    bare = make_formation(
        [(a.id, a.sensing) for a in f.agents],
        [
            (f.ids[e.tail], f.ids[e.head], e.distance if e.kind == "distance" else e.bearing)
            for e in f.edges
        ],
    )
    r = realize(bare)
    assert r.count == 4 and r.ambiguous
    assert any(x.rule == "shape-ambiguous" and "no positions" in x.message for x in r.findings)


def test_inconsistent_constraints_give_residual_not_compromise():
    # C at distance 1 from both A and B, but |AB| = 4: the circles do not meet.
    f = make_formation(
        [("A", "distance", (0, 0)), ("B", "bearing", (4, 0)), ("C", "distance", (2, 1))],
        [("A", "B", 4.0), ("B", "A", (-1, 0)), ("C", "A", 1.0), ("C", "B", 1.0)],
    )
    r = realize(f)
    assert r.count == 0 and r.positions is None
    (bad,) = [x for x in r.findings if x.rule == "shape-inconsistent"]
    assert bad.severity == "error" and "C" in bad.message
    assert r.residual > 0.1  # the best compromise still misses by a lot


def test_redundant_constraint_is_checked_not_averaged():
    # a third constraint on C that the first two contradict
    f = make_formation(
        [("A", "distance", (0, 0)), ("B", "bearing", (4, 0)), ("C", "bearing", (2, 3))],
        [
            ("A", "B", 4.0),
            ("B", "A", (-1, 0)),
            ("C", "A", (-2, -3)),
            ("C", "B", (2, -3)),
            ("B", "C", (0, 1)),
        ],
    )
    r = realize(f)
    assert r.count == 0
    assert any(x.rule == "shape-inconsistent" for x in r.findings)


def test_sketch_far_from_shape_warns():
    f = make_formation(
        [("A", "distance", (0, 0)), ("B", "bearing", (4, 0)), ("C", "distance", (2, 6))],
        [("A", "B", 4.0), ("B", "A", (-1, 0)), ("C", "A", 3.0), ("C", "B", 3.0)],
    )
    r = realize(f)
    assert r.count == 2
    assert r.positions[2, 1] > r.positions[0, 1]  # the upper one is selected
    assert any(x.rule == "shape-sketch" for x in r.findings)


def test_distance_only_counts_up_to_reflection():
    # L, F, P: the triangle's mirror image is the same shape; Q has two
    # positions relative to F, P that are NOT mirror images of each other: 2.
    r = realize(laman_distance())
    assert r.count == 2


def test_least_squares_fallback_is_labelled():
    f = no_mixed_pair()
    r = realize(f)
    assert r.method == "least-squares"
    assert r.count >= 1
    assert np.max(_independent_errors(f, r.positions)) < 10 * CONSTRAINT_TOL
    assert any(x.rule == "shape-method" for x in r.findings)


@pytest.mark.parametrize("cls", ["heterogeneous", "distance-only", "bearing-only"])
def test_align_is_a_trivial_motion(cls):
    rng = np.random.default_rng(1)
    p = rng.normal(size=(5, 2))
    q = p + np.array([3.0, -1.0])
    if cls == "distance-only":
        c, s = math.cos(0.7), math.sin(0.7)
        q = q @ np.array([[c, -s], [s, c]]).T
    if cls == "bearing-only":
        q = 2.5 * q
    np.testing.assert_allclose(align(cls, p, q), q, atol=1e-10)


def test_constraint_errors_zero_at_realization():
    f = six_agents()
    r = realize(f)
    assert np.max(constraint_errors(f, r.positions)) < 1e-9
