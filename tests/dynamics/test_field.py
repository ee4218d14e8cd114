"""Tests of hetform.dynamics.field: the velocity field, gains, and its analytic Jacobian.

Jacobians are checked against central finite differences and the closed-form blocks
derived by hand.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hetform.core.model import HETEROGENEOUS, make_formation
from hetform.dynamics import jacobian, resolve_gains, stability, velocity
from tests.dynamics.helpers import CLASSES, block, random_rigid, two_agent_core

# Relative tolerance of central finite differences (step H * scale): truncation
# O(H^2) ~ 1e-12 and rounding O(eps / H) ~ 1e-10, so 1e-6 leaves a wide margin
# while a wrong factor or sign (error O(1)) cannot pass.
FD_RTOL = 1e-6
H = 1e-6


def fd_jacobian(f, p, gains, target):
    """Central finite differences of velocity() w.r.t. the flat positions."""
    x0 = np.asarray(p, float).ravel()
    h = H * max(1.0, np.abs(x0).max())
    cols = []
    for k in range(x0.size):
        dx = np.zeros_like(x0)
        dx[k] = h
        up = velocity(f, (x0 + dx).reshape(-1, 2), gains, target).ravel()
        um = velocity(f, (x0 - dx).reshape(-1, 2), gains, target).ravel()
        cols.append((up - um) / (2 * h))
    return np.column_stack(cols)


def test_velocity_is_zero_at_target():
    rng = np.random.default_rng(1)
    for cls in CLASSES:
        for _ in range(5):
            f = random_rigid(rng, int(rng.integers(2, 9)), cls, extra_edges=2)
            p = f.sketch()
            u = velocity(f, p, None, p)
            assert np.abs(u).max() <= 1e-12 * (1 + np.abs(p).max())


def test_velocity_matches_hand_computation():
    # A distance -> B with d* = 1 at actual distance 2: e = 3, u_A = k e z / (2 d*^2) = 1.5 k z.
    # B bearing -> A with target length 2, desired bearing (-1, 0), actual (0, 1) direction:
    f = make_formation(
        [("A", "distance", (0, 0)), ("B", "bearing", (2, 0))],
        [("A", "B", 1.0, 2.0), ("B", "A", (-1.0, 0.0), 3.0)],
    )
    target = f.sketch()
    p = np.array([[0.0, 0.0], [0.0, -2.0]])  # z_AB = (0, -2), z_BA = (0, 2), g_BA = (0, 1)
    u = velocity(f, p, None, target)
    np.testing.assert_allclose(u[0], 2.0 * 3.0 * np.array([0, -2]) / 2.0)
    np.testing.assert_allclose(u[1], 3.0 * 2.0 * (np.array([0, 1]) - np.array([-1, 0])))


def test_velocity_moves_distance_agent_towards_neighbour_when_too_far():
    f = make_formation([("A", "distance"), ("B", "distance")], [("A", "B", 1.0, 1.0)])
    u = velocity(f, [[0, 0], [3, 0]], None, [[0, 0], [1, 0]])
    assert u[0, 0] > 0 and u[1].tolist() == [0.0, 0.0]


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    shift=st.tuples(st.floats(-50, 50), st.floats(-50, 50)),
)
def test_velocity_is_translation_invariant(seed, shift):
    rng = np.random.default_rng(seed)
    f = random_rigid(rng, 5, str(rng.choice(CLASSES)), extra_edges=1)
    target = f.sketch()
    p = target + rng.normal(scale=0.5, size=target.shape)
    u0 = velocity(f, p, None, target)
    u1 = velocity(f, p + np.array(shift), None, target)
    np.testing.assert_allclose(u1, u0, atol=1e-9 * (1 + np.abs(u0).max()))


def test_gains_override_and_missing_gain_error():
    f = make_formation(
        [("A", "distance", (0, 0)), ("B", "bearing", (1, 0))],
        [("A", "B", None, 2.0), ("B", "A")],
    )
    with pytest.raises(ValueError, match=r"edge B->A has no gain"):
        velocity(f, f.sketch(), None, f.sketch())
    with pytest.raises(ValueError, match=r"gains vector has length 3, expected 2"):
        jacobian(f, f.sketch(), [1.0, 2.0, 3.0])
    assert resolve_gains(f, [5.0, 7.0]).tolist() == [5.0, 7.0]
    # the override is really used: eigenvalues are -k1, -k2
    s = stability(f, f.sketch(), [5.0, 7.0])
    assert sorted(round(z.real, 9) for z in s.eigenvalues) == [-7.0, -5.0]


def test_zero_length_bearing_edge_is_an_error():
    f = make_formation(
        [("A", "bearing", (0, 0)), ("B", "bearing", (1, 0))], [("A", "B", None, 1.0)]
    )
    with pytest.raises(ValueError, match="zero length"):
        velocity(f, [[0, 0], [0, 0]], None, f.sketch())
    with pytest.raises(ValueError, match="zero length in the target"):
        jacobian(f, [[0, 0], [0, 0]], None)


@pytest.mark.parametrize("cls", CLASSES)
def test_jacobian_matches_finite_differences(cls):
    rng = np.random.default_rng(7)
    for _ in range(4):
        f = random_rigid(rng, int(rng.integers(2, 7)), cls, extra_edges=2)
        target = f.sketch()
        # at the target and at a generic (non-equilibrium) point
        for p in (target, target + rng.normal(scale=0.4, size=target.shape)):
            J = jacobian(f, target, None, at=p)
            Jfd = fd_jacobian(f, p, None, target)
            scale = np.abs(J).max()
            assert np.abs(J - Jfd).max() <= FD_RTOL * scale, (cls, np.abs(J - Jfd).max())


def test_jacobian_sparse_equals_dense():
    rng = np.random.default_rng(3)
    f = random_rigid(rng, 8, HETEROGENEOUS, extra_edges=3)
    Jd = jacobian(f, f.sketch(), None)
    Js = jacobian(f, f.sketch(), None, sparse=True)
    np.testing.assert_allclose(Js.toarray(), Jd, atol=0)
    assert Js.nnz <= 8 * f.m


def test_jacobian_at_target_has_the_closed_form_blocks():
    f = two_agent_core(d=2.0, theta=0.4, k1=1.5, k2=2.5)
    J = jacobian(f, f.sketch(), None)
    g = np.array([np.cos(0.4), np.sin(0.4)])
    MA, MB = block("distance", 1.5, g), block("bearing", 2.5, -g)
    np.testing.assert_allclose(J[0:2, 2:4], MA, atol=1e-14)
    np.testing.assert_allclose(J[0:2, 0:2], -MA, atol=1e-14)
    np.testing.assert_allclose(J[2:4, 0:2], MB, atol=1e-14)
    np.testing.assert_allclose(J[2:4, 2:4], -MB, atol=1e-14)
