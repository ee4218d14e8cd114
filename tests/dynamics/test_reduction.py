"""Tests of hetform.dynamics.reduction: trivial motions and the reduced matrix.

Reduced spectra are checked against the full Jacobian's spectrum (less its trivial
zeros) and against the 2 x 2 blocks of unilateral additions derived by hand.
"""

from __future__ import annotations

import numpy as np
import pytest

from hetform.core.errors import HetformWarning
from hetform.core.model import BEARING_ONLY, DISTANCE_ONLY, HETEROGENEOUS, make_formation
from hetform.dynamics import jacobian, reduced_matrix, stability
from hetform.geometry.rigidity import trivial_motions
from tests.dynamics.helpers import (
    CLASSES,
    SPEC_RTOL,
    _well_placed,
    block,
    random_rigid,
    spectral_distance,
    two_agent_core,
)


def split_full_spectrum(J, t):
    """(t eigenvalues of J nearest 0, the rest)."""
    w = np.linalg.eigvals(J)
    idx = np.argsort(np.abs(w), kind="stable")
    return w[idx[:t]], w[idx[t:]]


def test_trivial_motions_are_orthonormal_and_in_kernel():
    rng = np.random.default_rng(11)
    for cls, t in [(HETEROGENEOUS, 2), (DISTANCE_ONLY, 3), (BEARING_ONLY, 3)]:
        f = random_rigid(rng, 6, cls, extra_edges=2)
        T = trivial_motions(f, f.sketch())
        assert T.shape == (12, t)
        np.testing.assert_allclose(T.T @ T, np.eye(t), atol=1e-12)
        J = jacobian(f, f.sketch(), None)
        assert np.linalg.norm(J @ T) <= 1e-12 * np.linalg.norm(J)


def test_rotation_is_not_trivial_for_heterogeneous():
    # a heterogeneous core: rotating it changes the bearing, so J * rotation != 0
    f = two_agent_core()
    p = f.sketch()
    c = p - p.mean(axis=0)
    rot = np.column_stack([-c[:, 1], c[:, 0]]).ravel()
    assert np.linalg.norm(jacobian(f, p, None) @ rot) > 0.1


@pytest.mark.parametrize("cls", CLASSES)
def test_reduced_spectrum_is_full_spectrum_minus_trivial_zeros(cls):
    rng = np.random.default_rng({HETEROGENEOUS: 21, DISTANCE_ONLY: 22, BEARING_ONLY: 23}[cls])
    for trial in range(25):
        n = int(rng.integers(2, 12))
        f = random_rigid(rng, n, cls, extra_edges=int(rng.integers(0, 4)))
        red = reduced_matrix(f, f.sketch(), None)
        zeros, rest = split_full_spectrum(red.J, red.trivial_dim)
        scale = np.linalg.norm(red.J, 2)
        assert np.abs(zeros).max() <= 1e-9 * scale, (trial, zeros)
        assert spectral_distance(rest, np.linalg.eigvals(red.A)) <= SPEC_RTOL * scale, trial
        # the block-triangular structure itself: [T Q]^T J [T Q] has a zero first block column
        B = np.hstack([red.T, red.Q]).T @ red.J @ np.hstack([red.T, red.Q])
        assert np.abs(B[:, : red.trivial_dim]).max() <= 1e-12 * scale


@pytest.mark.parametrize("cls", CLASSES)
def test_non_rigid_formations_have_extra_zero_eigenvalues(cls):
    rng = np.random.default_rng(9)
    for _ in range(5):
        f = random_rigid(rng, int(rng.integers(3, 8)), cls, drop_edge=True)
        red = reduced_matrix(f, f.sketch(), None)
        w = np.linalg.eigvals(red.A)
        scale = np.linalg.norm(red.J, 2)
        assert np.sum(np.abs(w) <= 1e-8 * scale) == 1  # exactly one uncontrolled motion
        full_zeros = np.sum(np.abs(np.linalg.eigvals(red.J)) <= 1e-8 * scale)
        assert full_zeros == red.trivial_dim + 1
        s = stability(f, f.sketch())
        assert not s.stable and not s.certified and s.certificate is None
        assert "numerically zero" in s.reasons[0]


def test_unilateral_addition_adds_its_own_block_eigenvalues():
    # Paper Prop. 3: a new agent with two out-edges to a stable formation leaves the
    # old spectrum intact and adds the eigenvalues of -(M_a + M_b), its own 2x2 block.
    rng = np.random.default_rng(31)
    for trial in range(30):
        cls = CLASSES[trial % 3]
        base = random_rigid(rng, int(rng.integers(2, 8)), cls, extra_edges=int(rng.integers(0, 3)))
        pos = [np.array(a.position) for a in base.agents]
        a, b = (int(x) for x in rng.choice(base.n, size=2, replace=False))
        q = _well_placed(rng, pos, a, b, lo=0.2)
        if cls == HETEROGENEOUS:
            kind = str(rng.choice(["distance", "bearing"]))
        else:
            kind = "distance" if cls == DISTANCE_ONLY else "bearing"
        ka, kb = rng.uniform(0.5, 3.0, size=2)
        agents = [(x.id, x.sensing, x.position) for x in base.agents] + [("new", kind, tuple(q))]
        edges = [(base.ids[e.tail], base.ids[e.head], None, e.gain) for e in base.edges]
        edges += [("new", base.ids[a], None, float(ka)), ("new", base.ids[b], None, float(kb))]
        f = make_formation(agents, edges)
        assert f.formation_class == cls
        D = block(kind, ka, pos[a] - q) + block(kind, kb, pos[b] - q)
        expected = np.concatenate(
            [np.linalg.eigvals(reduced_matrix(base, base.sketch(), None).A), -np.linalg.eigvals(D)]
        )
        got = np.linalg.eigvals(reduced_matrix(f, f.sketch(), None).A)
        scale = np.linalg.norm(jacobian(f, f.sketch(), None), 2)
        assert spectral_distance(got, expected) <= SPEC_RTOL * scale, trial


def test_large_systems_warn(monkeypatch):
    import hetform.dynamics as dyn

    monkeypatch.setattr(dyn.settings, "DENSE_LIMIT", 4)
    f = random_rigid(np.random.default_rng(0), 3)
    with pytest.warns(HetformWarning, match="dense O"):
        dyn.reduced_matrix(f, f.sketch(), None)
