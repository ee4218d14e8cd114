"""Free motions told by agents and kinds of motion (hetform.geometry.motions).

The expected words and velocities are derived by hand from the edges (a distance edge to a
still agent allows only the velocity perpendicular to it, a bearing edge only the one along
it); the sparsest basis is cross-checked against a brute-force search over every set of
still agents (the minimum total number of moving agents of any basis, by the matroid greedy
over those sets); the descriptions do not change when the formation is rotated, scaled,
moved or its agents listed in another order.
"""

from __future__ import annotations

import itertools
import re

import numpy as np
import pytest

from hetform.core.model import make_formation
from hetform.geometry.matrix import ROT90, rigidity_matrix
from hetform.geometry.motions import (
    describe_motion,
    describe_motions,
    motion_kinds,
    trivial_basis,
)
from tests.families import transform

SENSE = {"d": "distance", "b": "bearing"}


def formation(spec: str, positions, edges: str, name: str = "f"):
    """Agents ``"L:b F1:d ..."`` (id:sensing letter) at ``positions``; edges ``"F1->L ..."``."""
    agents = [
        (tok.split(":")[0], SENSE[tok.split(":")[1]], tuple(p))
        for tok, p in zip(spec.split(), positions, strict=True)
    ]
    return make_formation(agents, [tuple(e.split("->")) for e in edges.split()], name=name)


def nontrivial_kernel(f) -> np.ndarray:
    """Orthonormal basis of the kernel of the rigidity matrix orthogonal to the trivial
    motions (what infinitesimal_rigidity hands to describe_motions), by a full SVD."""
    p = f.sketch()
    R = rigidity_matrix(f, p)
    _, s, Vt = np.linalg.svd(R, full_matrices=True)
    rank = int(np.sum(s > 1e-9 * s[0])) if s.size else 0
    K = Vt[rank:].T
    T = trivial_basis(p, f.formation_class)
    Kp = K - T @ (T.T @ K)
    U, sv, _ = np.linalg.svd(Kp, full_matrices=False)
    return U[:, sv > 0.5]


def motions_of(f):
    return describe_motions(f, f.sketch(), nontrivial_kernel(f))


def parallel(a, b) -> bool:
    a, b = np.ravel(a), np.ravel(b)
    return abs(abs(a @ b) - np.linalg.norm(a) * np.linalg.norm(b)) < 1e-9


# ------------------------------------------------------------------ the chains
#: A distance chain L <- F1 <- F2 <- F3 (each keeps its distance to the one before):
#: distance-only, so rotations are trivial too; 2n - 3 = 5 constraints needed, 3 given.
DISTANCE_CHAIN = formation(
    "L:d F1:d F2:d F3:d", [(0, 0), (2, 0.5), (3, 2.5), (5, 3)], "F1->L F2->F1 F3->F2"
)


def test_distance_chain_bends_at_its_joints():
    L, F1, F2, F3 = DISTANCE_CHAIN.sketch()
    ms = motions_of(DISTANCE_CHAIN)
    # two free motions, each bending one inner joint with one agent moving: with F1, F2
    # and F3 still (a rotation about F1 is trivial) L turns about F1; with L, F1, F2
    # still F3 turns about F2.  No motion moves one agent with its reference moving.
    assert [m.description for m in ms] == ["L swings about F1", "F3 swings about F2"]
    v = [np.array(m.velocities) for m in ms]
    assert parallel(v[0][0], ROT90 @ (L - F1)) and np.allclose(v[0][1:], 0)
    assert parallel(v[1][3], ROT90 @ (F3 - F2)) and np.allclose(v[1][:3], 0)


#: A heterogeneous chain (only translations trivial): F1 keeps its distance to L, F2 (a
#: bearing agent) its bearing to F1, F3 its distance to F2.
CHAIN = formation("L:d F1:d F2:b F3:d", [(0, 0), (2, 0.5), (3, 2.5), (5, 3)], "F1->L F2->F1 F3->F2")


def test_heterogeneous_chain_swings_and_slides_about_its_references():
    L, F1, F2, F3 = CHAIN.sketch()
    ms = motions_of(CHAIN)
    # 2n - 2 = 6 needed, 3 given: three motions, each moving as few agents as can be.
    # L keeps nothing itself: it can turn about F1 alone (F1->L keeps only the distance).
    # F3 alone turns about F2.  F2 cannot move alone (F3->F2 would stretch): it slides
    # along its bearing to F1 and F3 moves with it (no relative motion: the least).
    assert [m.description for m in ms] == [
        "L swings about F1",
        "F2 slides along its bearing to F1 and F3 moves with F2",
        "F3 swings about F2",
    ]
    assert [m.moving for m in ms] == [(0,), (2, 3), (3,)]
    v = [np.array(m.velocities) for m in ms]
    assert parallel(v[0][0], ROT90 @ (L - F1))
    assert parallel(v[1][2], F2 - F1) and np.allclose(v[1][3], v[1][2])
    assert parallel(v[2][3], ROT90 @ (F3 - F2))


#: The issue's example: F2 keeps a bearing to L, F1 and F3 distances to L and F2.
BEARING_CHAIN = formation(
    "L:d F1:d F2:b F3:d", [(0, 0), (2, 0.5), (0.5, 2.5), (2.5, 3.5)], "F1->L F2->L F3->F2"
)


def test_a_free_bearing_edge_slides():
    L, F1, F2, F3 = BEARING_CHAIN.sketch()
    ms = motions_of(BEARING_CHAIN)
    # F2 keeps its bearing to L: it can only slide along the line L F2, and F3 keeps its
    # distance to F2 by moving with it (moving alone along the bearing would stretch F3->F2)
    assert [m.description for m in ms] == [
        "F1 swings about L",
        "F2 slides along its bearing to L and F3 moves with F2",
        "F3 swings about F2",
    ]
    v = [np.array(m.velocities) for m in ms]
    assert parallel(v[0][1], ROT90 @ (F1 - L))
    assert parallel(v[1][2], F2 - L) and np.allclose(v[1][3], v[1][2])
    assert parallel(v[2][3], ROT90 @ (F3 - F2))


#: The core of the paper's merges: A keeps its distance to L, L its bearing to A.
CORE = "A:d L:b"
CORE_AT = [(-2.0, -1.0), (0.0, 0.0)]
CORE_EDGES = "A->L L->A"


def test_someone_elses_bearing_is_named():
    # L also keeps a bearing to F (L->F): F can only slide along L's bearing
    f = formation(f"{CORE} F:d", [*CORE_AT, (1, 2)], f"{CORE_EDGES} L->F")
    (m,) = motions_of(f)
    assert m.description == "F slides along L's bearing"
    assert parallel(m.velocities[2], (1, 2))


def test_a_rigid_body_hinged_at_an_agent_swings_together():
    # F1 and F2 keep their distances to L and to each other: a triangle hinged at L
    f = formation(
        f"{CORE} F1:d F2:d", [*CORE_AT, (2, 0.5), (1, 2)], f"{CORE_EDGES} F1->L F2->L F2->F1"
    )
    (m,) = motions_of(f)
    assert m.description == "F1 and F2 swing about L together"
    p = f.sketch()
    assert parallel(np.array(m.velocities)[2:], (p[2:] - p[1]) @ ROT90.T)


def test_a_bearing_triangle_hinged_at_an_agent_scales_together():
    # bearing followers keep their bearings to L and to each other: they scale about L
    f = formation(
        f"{CORE} F1:b F2:b", [*CORE_AT, (2, 0.5), (1, 2)], f"{CORE_EDGES} F1->L F2->L F2->F1"
    )
    (m,) = motions_of(f)
    assert m.description == "F1 and F2 scale about L together"
    p = f.sketch()
    assert parallel(np.array(m.velocities)[2:], p[2:] - p[1])


def test_three_equal_slides_of_a_bearing_star_are_two_motions():
    # bearing-only: scaling is trivial, so of the three slides along the bearings to H any
    # two are a basis; which two depends on the order of the agents (no invariance here)
    f = FLEXIBLE["star-bearing"]
    ms = motions_of(f)
    assert len(ms) == 2
    names = [m.description.split()[0] for m in ms]
    assert len(set(names)) == 2 and set(names) <= {"A", "B", "C"}
    assert all(m.description == f"{x} slides along its bearing to H" for x, m in zip(names, ms))


def test_an_agent_without_edges_moves_freely_along_x_then_y():
    f = formation("A:d B:b C:d", [(0, 0), (3, 0), (1, 1)], "A->B B->A")
    ms = motions_of(f)
    assert [m.description for m in ms] == [
        "C moves freely along (1.00, 0.00) (it has no edges)",
        "C moves freely along (0.00, 1.00) (it has no edges)",
    ]


def test_motion_kinds_declines_what_fits_no_kind():
    f = CHAIN
    p = f.sketch()
    W = np.zeros((4, 2))
    W[1] = (1.0, 0.0)  # F1 moving along (1, 0) stretches F1->L and F2->F1
    assert motion_kinds(f, p, W, (1,), (0, 2, 3)) is None
    assert motion_kinds(f, p, W, (1,), ()) is None  # nothing still: nothing to refer to
    # the old wording stays the fallback of describe_motion
    m = describe_motion(f, p, W.ravel())
    assert m.description == "F1 can move along (1.00, 0.00) relative to L, F2, F3"


# ------------------------------------------------------------------ the basis
def brute_force_weight(f) -> int:
    """Minimum total number of moving agents of a basis of the non-trivial motions: matroid
    greedy over still sets, fewest movers first, each adding the rank its motions gain."""
    p = f.sketch()
    n = f.n
    R = rigidity_matrix(f, p)
    T = trivial_basis(p, f.formation_class)
    span = T.copy()
    total = 0
    for movers in range(1, n + 1):
        for moving in itertools.combinations(range(n), movers):
            still = [i for i in range(n) if i not in moving]
            rows = [np.eye(2 * n)[[2 * i, 2 * i + 1]] for i in still]
            M = np.vstack([R, *rows]) if rows else R
            _, s, Vt = np.linalg.svd(M, full_matrices=True)
            r = int(np.sum(s > 1e-9 * s[0]))
            for x in Vt[r:]:
                before = np.linalg.matrix_rank(span, 1e-8)
                cand = np.column_stack([span, x])
                if np.linalg.matrix_rank(cand, 1e-8) > before:
                    span = cand
                    total += movers
    assert np.linalg.matrix_rank(span, 1e-8) == T.shape[1] + nontrivial_kernel(f).shape[1]
    return total


FLEXIBLE = {
    "distance-chain": DISTANCE_CHAIN,
    "chain": CHAIN,
    "bearing-chain": BEARING_CHAIN,
    "hinged-triangle": formation(
        "A:d L:b F1:d F2:d",
        [(-2.0, -1.0), (0.0, 0.0), (2, 0.5), (1, 2)],
        "A->L L->A F1->L F2->L F2->F1",
    ),
    "square-distance": formation(
        "A:d B:d C:d D:d", [(0, 0), (1, 0), (1, 1), (0, 1)], "A->B B->C C->D D->A"
    ),
    "path-distance-5": formation(
        "A:d B:d C:d D:d E:d",
        [(0, 0), (1, 0.2), (2, -0.1), (3, 0.4), (4, 0)],
        "A->B B->C C->D D->E",
    ),
    "mixed-5": formation(
        "A:d B:b C:d D:b E:d",
        [(0, 0), (2, 0.3), (1.1, 1.7), (3.2, 2.1), (0.4, 3.0)],
        "A->B B->A C->A D->C E->D E->C",
    ),
    "star-bearing": formation(
        "H:b A:b B:b C:b", [(0, 0), (2, 0.4), (-0.7, 1.8), (-1.2, -1.5)], "A->H B->H C->H"
    ),
}


@pytest.mark.parametrize("name", list(FLEXIBLE))
def test_the_basis_spans_the_motions_and_is_as_sparse_as_brute_force(name):
    f = FLEXIBLE[name]
    p = f.sketch()
    ms = motions_of(f)
    N = nontrivial_kernel(f)
    assert len(ms) == N.shape[1]
    R = rigidity_matrix(f, p)
    T = trivial_basis(p, f.formation_class)
    V = np.array([m.vector for m in ms]).T
    W = np.array([np.ravel(m.velocities) for m in ms]).T
    assert np.abs(R @ V).max() < 1e-9 and np.abs(R @ W).max() < 1e-9  # motions
    assert np.abs(T.T @ V).max() < 1e-9 and np.allclose(np.linalg.norm(V, axis=0), 1)
    assert np.linalg.svd(V, compute_uv=False).min() > 1e-6  # independent: a basis of N
    assert np.allclose(N @ (N.T @ V), V, atol=1e-9)
    assert sum(len(m.moving) for m in ms) == brute_force_weight(f)
    for m in ms:  # still agents really are still, the fastest has speed 1
        speed = np.hypot(*np.array(m.velocities).T)
        assert speed.max() == pytest.approx(1.0) and np.all(speed[list(m.fixed)] < 1e-6)


# ------------------------------------------------------------------ invariance
def clauses(description: str) -> list[str]:
    """The parts of a description, sorted: the order of the parts follows spec order."""
    return sorted(re.split(r", | and ", description))


@pytest.mark.parametrize("name", ["distance-chain", "chain", "bearing-chain", "mixed-5"])
@pytest.mark.parametrize(
    ("angle", "scale", "shift", "perm_seed"),
    [(0.7, 3.0, (5.0, -2.0), None), (-2.1, 0.01, (0.0, 100.0), 1), (3.0, 250.0, (-7, 7), 2)],
)
def test_descriptions_do_not_depend_on_pose_scale_or_agent_order(
    name, angle, scale, shift, perm_seed
):
    f = FLEXIBLE[name]
    perm = None
    if perm_seed is not None:
        perm = [int(k) for k in np.random.default_rng(perm_seed).permutation(f.n)]
    g = transform(f, angle=angle, scale=scale, shift=shift, perm=perm)
    before = sorted(clauses(m.description) for m in motions_of(f))
    after = sorted(clauses(m.description) for m in motions_of(g))
    assert after == before


def test_renamed_agents_are_renamed_in_the_words():
    g = formation(
        "R0:d R1:d R2:b R3:d", [(0, 0), (2, 0.5), (0.5, 2.5), (2.5, 3.5)], "R1->R0 R2->R0 R3->R2"
    )
    assert [m.description for m in motions_of(g)] == [
        "R1 swings about R0",
        "R2 slides along its bearing to R0 and R3 moves with R2",
        "R3 swings about R2",
    ]


def test_too_much_work_falls_back_to_one_description_per_vector():
    f = CHAIN
    N = nontrivial_kernel(f)
    alone = describe_motions(f, f.sketch(), N, max_work=0)
    assert [m.vector for m in alone] == [
        describe_motion(f, f.sketch(), N[:, c]).vector for c in range(N.shape[1])
    ]
    assert describe_motions(f, f.sketch(), np.zeros((8, 0))) == ()
