"""Tests of hetform.synthesis: exact stabilizing gain sets per merge step, Lemma 4, margins.

Every expected value comes from a derivation written here (closed forms in the
comments, Jacobians assembled by hand from the edge formulas) or from a
different computation path: ``hetform.dynamics.stability`` (full Jacobian,
orthonormal reduction, dense eigenvalues) on ``Formation.sub(...)`` over
dense gain grids, the gain-independent "signed Gram" matrix ``G`` below, or a
nonlinear simulation.  Nothing is copied from synthesis' own output.

Facts used throughout (docs/theory.md, "Gain synthesis"):

* At the target, edge ``e = i -> j`` contributes ``M_e = k_e c_e c_e^T`` with
  ``c_e = g`` (distance) or ``c_e = g^perp`` (bearing), ``g`` the unit vector
  ``i -> j``; ``J[i, j] += M_e``, ``J[i, i] -= M_e``.
* Hence ``J = U K R`` with ``R`` the (heterogeneous) rigidity matrix (row
  ``e``: ``(e_j - e_i)^T (x) c_e^T``), ``U`` (column ``e``: ``e_i (x) c_e``) and
  ``K = diag(k)``.  The nonzero eigenvalues of ``J`` are those of the
  ``m x m`` matrix ``K G`` with ``G = R U``,
  ``G[e, f] = ([tail f == head e] - [tail f == tail e]) c_e . c_f``.  For a
  minimally rigid heterogeneous formation ``m = 2n - 2``, so the reduced
  matrix is similar to ``K G`` and ``det A = prod(k) det G``: if
  ``det G < 0`` no positive gains at all stabilize (an even-dimensional
  Hurwitz matrix has a positive determinant).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.optimize import linear_sum_assignment

from hetform.analyses.generate import grow
from hetform.core.model import make_formation
from hetform.dynamics import jacobian, reduced_matrix, stability, velocity
from hetform.geometry.shape import max_error, realize
from hetform.geometry.structure import merge_order
from hetform.synthesis import GainsOptions, Interval, synthesize
from tests.catalogue import six_agents

I2 = np.eye(2)
LO, HI = 1e-3, 1e3  # synthesis' default search range


# ------------------------------------------------------------ hand formulas
def _unit(a, b):
    z = np.asarray(b, float) - np.asarray(a, float)
    return z / np.linalg.norm(z)


def _dist(k, g):
    """Distance block at the target: k g g^T (docs/theory.md sec. 2)."""
    return k * np.outer(g, g)


def _bear(k, g):
    """Bearing block at the target: k (I - g g^T)."""
    return k * (I2 - np.outer(g, g))


def _place(J, i, j, M):
    """Edge i -> j: J[i, j] += M, J[i, i] -= M (2 x 2 blocks)."""
    J[2 * i : 2 * i + 2, 2 * j : 2 * j + 2] += M
    J[2 * i : 2 * i + 2, 2 * i : 2 * i + 2] -= M


def _hand_jacobian(pos, edges):
    """``edges``: (i, j, kind, k); J assembled from the two formulas above."""
    n = len(pos)
    J = np.zeros((2 * n, 2 * n))
    for i, j, kind, k in edges:
        g = _unit(pos[i], pos[j])
        _place(J, i, j, _dist(k, g) if kind == "distance" else _bear(k, g))
    return J


def _relative(J):
    """Reduction of a translation-invariant J to xi_i = p_i - p_0 (i >= 1).

    ``xi' = E J Z xi`` with ``E`` the difference map and ``Z`` the lift with
    ``p_0 = 0``; exact because ``J`` kills translations (``J Z xi`` does not
    depend on which lift is taken).  Not orthogonal, so different from
    ``dynamics.reduced_matrix``'s ``Q^T J Q``, with the same spectrum.
    """
    n = J.shape[0] // 2
    E = np.zeros((2 * n - 2, 2 * n))
    Z = np.zeros((2 * n, 2 * n - 2))
    for i in range(1, n):
        r = 2 * (i - 1)
        E[r : r + 2, 2 * i : 2 * i + 2] = I2
        E[r : r + 2, 0:2] = -I2
        Z[2 * i : 2 * i + 2, r : r + 2] = I2
    return E @ J @ Z


def _gram(f, p):
    """The gain-independent signed Gram matrix G = R U (module docstring)."""
    c = []
    for e in f.edges:
        g = _unit(p[e.tail], p[e.head])
        c.append(g if e.kind == "distance" else np.array([-g[1], g[0]]))
    m = f.m
    G = np.zeros((m, m))
    for a, e in enumerate(f.edges):
        for b, h in enumerate(f.edges):
            G[a, b] = (float(h.tail == e.head) - float(h.tail == e.tail)) * (c[a] @ c[b])
    return G


def _abscissa(M):
    return float(np.linalg.eigvals(M).real.max())


def _assert_same_spectrum(a, b, rtol=1e-9):
    a = np.asarray(a, complex)
    b = np.asarray(b, complex)
    assert a.shape == b.shape
    scale = max(1.0, float(np.abs(a).max()))
    cost = np.abs(a[:, None] - b[None, :])
    r, c = linear_sum_assignment(cost)
    assert cost[r, c].max() <= rtol * scale, (np.sort_complex(a), np.sort_complex(b))


# --------------------------------------------------- independent verdicts
def _verdict(f, p, gains, rel=1e-9):
    """True/False from dynamics.stability's spectral abscissa; None when within
    ``rel * |A|_2`` of zero (too close to call by either tolerance)."""
    s = stability(f, p, gains, certify=False, n_modes=0)
    assert s.equilibrium_residual < 1e-9 and s.zero_eigs_check < 1e-8
    scale = s.threshold / s.tol
    if s.spectral_abscissa < -rel * scale:
        return True
    if s.spectral_abscissa > rel * scale:
        return False
    return None


def _run(f, p=None, *, gain_range=None, maximize_rate=False, **kw):
    p = f.sketch() if p is None else p
    kw.setdefault("margins", False)
    options = GainsOptions(gain_range=gain_range, maximize_rate=maximize_rate)
    return synthesize(f, p, merge_order(f), options, **kw)


def _step_systems(f, p, res):
    """(step, sub-formation, its target, global indices of its edges) per merge step."""
    placed: list[int] = []
    for stp in res.steps:
        placed = placed + list(stp.agents)
        sub, keep = f.sub(placed)
        ks = set(keep)
        eidx = [k for k, e in enumerate(f.edges) if e.tail in ks and e.head in ks]
        yield stp, sub, p[keep], eidx


def _gains_at(stp, eidx, res, k):
    """Gains of the step's sub-formation with the step variable at k (others as chosen)."""
    w = dict(zip(stp.free_edges, stp.weights, strict=True))
    return [k * w[e] if e in w else float(res.gains[e]) for e in eidx]


def _near(k, intervals, rtol=2e-3):
    return any(
        b is not None and abs(math.log(k / b)) < rtol for iv in intervals for b in (iv.low, iv.high)
    )


# Formations grown by hetform.analyses.generate.grow(n, seed=s, interconnection_share=1.0) as it was
# at commit e90228e (before grow learned to redraw unstable placements), written out so
# that these tests do not depend on the generator: ids, sensing, positions, edges.
_KNOWN = {
    (4, 6): (
        [
            ("R1", "distance", (0.0, 0.0)),
            ("R2", "bearing", (10.0, 0.0)),
            ("R3", "distance", (15.137194090532766, 13.521418253819913)),
            ("R4", "bearing", (7.89957591366348, 5.512671317684119)),
        ],
        ["R1R2", "R2R1", "R1R3", "R3R2", "R2R4", "R4R1"],
    ),
    (4, 4): (
        [
            ("R1", "distance", (0.0, 0.0)),
            ("R2", "bearing", (10.0, 0.0)),
            ("R3", "distance", (7.417718768768513, 2.3538091873745475)),
            ("R4", "distance", (12.758718474580595, -21.18060042185068)),
        ],
        ["R1R2", "R2R1", "R2R3", "R3R1", "R1R4", "R4R2"],
    ),
    (5, 26): (
        [
            ("R1", "distance", (0.0, 0.0)),
            ("R2", "bearing", (10.0, 0.0)),
            ("R3", "bearing", (2.0845303863747118, 13.68242680287551)),
            ("R4", "bearing", (13.123501476315658, 20.444273741212953)),
            ("R5", "bearing", (-12.854548669441773, 18.55047588204315)),
        ],
        ["R1R2", "R2R1", "R2R3", "R3R1", "R3R4", "R4R2", "R4R5", "R5R3"],
    ),
    (5, 19): (
        [
            ("R1", "distance", (0.0, 0.0)),
            ("R2", "bearing", (10.0, 0.0)),
            ("R3", "bearing", (-0.6182972354409539, 6.31453096950567)),
            ("R4", "distance", (24.70235693441118, 11.176864842617135)),
            ("R5", "bearing", (11.849629785500039, 4.12743664570353)),
        ],
        ["R1R2", "R2R1", "R1R3", "R3R2", "R2R4", "R4R3", "R3R5", "R5R1"],
    ),
    (5, 12): (
        [
            ("R1", "distance", (0.0, 0.0)),
            ("R2", "bearing", (10.0, 0.0)),
            ("R3", "bearing", (-7.055581426463288, -6.269554710763733)),
            ("R4", "distance", (-22.635477354998116, -1.6641356965985898)),
            ("R5", "bearing", (11.128622742800935, 6.578901620545004)),
        ],
        ["R1R2", "R2R1", "R2R3", "R3R1", "R3R4", "R4R1", "R1R5", "R5R2"],
    ),
}


def _known(n, seed):
    agents, edges = _KNOWN[(n, seed)]
    return make_formation(
        agents,
        [(e[:2], e[2:]) for e in edges],
        name=f"grown-{n}-{seed}",
        merge=[["R1", "R2"]] + [[a[0]] for a in agents[2:]],
    )


# ============================================================ 1. two agents
@pytest.mark.parametrize(("k1", "k2"), [(2.0, 5.0), (5.0, 2.0), (0.7, 0.7)])
def test_two_agent_core_closed_form(k1, k2):
    # A (distance) -> B, B (bearing) -> A, z = p_B - p_A, g = z*/|z*|:
    # dz' = du_B - du_A = -(k1 g g^T + k2 (I - g g^T)) dz   (docs/theory.md sec. 2),
    # eigenvalue -k1 along the edge, -k2 across it, whatever the direction of g.
    # The core step scales both gains together (k, k * k2/k1): every k > 0 stabilizes,
    # and at the spec gains the spectral abscissa is -min(k1, k2).
    pa, pb = (1.0, -2.0), (4.0, 2.0)
    f = make_formation(
        [("A", "distance", pa), ("B", "bearing", pb)], [("A", "B", None, k1), ("B", "A", None, k2)]
    )
    g = _unit(pa, pb)
    A_hand = -(k1 * np.outer(g, g) + k2 * (I2 - np.outer(g, g)))
    _assert_same_spectrum(
        np.linalg.eigvals(reduced_matrix(f, f.sketch(), None).A), np.linalg.eigvals(A_hand)
    )
    _assert_same_spectrum(np.linalg.eigvals(A_hand), [-k1, -k2])
    res = _run(f)
    (core,) = res.steps
    assert core.case == "core"
    assert core.min_gain_status == "zero" and core.exact_min_gain == 0.0
    assert core.stabilizing_intervals == (Interval(None, None),)
    assert core.gain == k1 and core.gain_source == "spec"
    assert core.spectral_abscissa == pytest.approx(-min(k1, k2), rel=1e-12)
    assert core.certified and res.final.certified


def test_two_agent_core_default_gain():
    # No gains given: the reference gain is 1 (no median to take), inside (0, inf),
    # so both edges get 1 and the eigenvalues are -1, -1.
    f = make_formation(
        [("A", "distance", (0, 0)), ("B", "bearing", (3, 1))], [("A", "B"), ("B", "A")]
    )
    res = _run(f)
    assert res.gains == (1.0, 1.0)
    assert res.steps[0].gain_source == "default"
    assert res.steps[0].spectral_abscissa == pytest.approx(-1.0, rel=1e-12)


# ================================================== 2. three-agent cases
# Core for all cases: A (distance) at (0, 0) -> B with k_AB = 2, B (bearing) at (4, 0)
# -> A with k_BA = 3.  g_AB = (1, 0): M_AB = 2 diag(1, 0), M_BA = 3 diag(0, 1).
PA, PB = (0.0, 0.0), (4.0, 0.0)
K_AB, K_BA = 2.0, 3.0


@pytest.mark.parametrize("kind_c", ["distance", "bearing"])
def test_three_agents_unilateral(kind_c):
    # C at (1, 3) measures A and B (gain k each).  g_CA = (-1, -3)/sqrt(10),
    # g_CB = (3, -3)/sqrt(18), cos(angle) = g_CA . g_CB = 6/sqrt(180) = 1/sqrt(5).
    # Nobody measures C, so (order A, B, C) J is block lower triangular; C's block is
    # -k (g1 g1^T + g2 g2^T) (distance: eigenvalues -k(1 +- cos)) or
    # -k (2I - g1 g1^T - g2 g2^T) (bearing: -k(2 - (1 -+ cos)), the same two numbers).
    # Reduced spectrum: {-2, -3} U {-k(1 - 1/sqrt5), -k(1 + 1/sqrt5)}.
    k = 1.5
    pc = (1.0, 3.0)
    f = make_formation(
        [("A", "distance", PA), ("B", "bearing", PB), ("C", kind_c, pc)],
        [("A", "B", None, K_AB), ("B", "A", None, K_BA), ("C", "A", None, k), ("C", "B", None, k)],
    )
    pos = [PA, PB, pc]
    blk = _dist if kind_c == "distance" else _bear
    J = np.zeros((6, 6))
    _place(J, 0, 1, _dist(K_AB, np.array([1.0, 0.0])))
    _place(J, 1, 0, _bear(K_BA, np.array([-1.0, 0.0])))
    _place(J, 2, 0, blk(k, np.array([-1.0, -3.0]) / math.sqrt(10)))
    _place(J, 2, 1, blk(k, np.array([3.0, -3.0]) / math.sqrt(18)))
    np.testing.assert_allclose(jacobian(f, f.sketch(), None), J, atol=1e-12)
    np.testing.assert_allclose(
        _hand_jacobian(
            pos,
            [
                (0, 1, "distance", K_AB),
                (1, 0, "bearing", K_BA),
                (2, 0, kind_c, k),
                (2, 1, kind_c, k),
            ],
        ),
        J,
        atol=1e-12,
    )
    s5 = 1 / math.sqrt(5)
    expected = [-K_AB, -K_BA, -k * (1 - s5), -k * (1 + s5)]
    _assert_same_spectrum(np.linalg.eigvals(_relative(J)), expected)
    res = _run(f)
    step = res.steps[1]
    assert step.case == "unilateral"
    assert step.min_gain_status == "zero"
    assert step.stabilizing_intervals == (Interval(None, None),)
    assert step.spectral_abscissa == pytest.approx(max(expected), rel=1e-10)


def _coleader_formation(kind_c, pc, k):
    return make_formation(
        [("A", "distance", PA), ("B", "bearing", PB), ("C", kind_c, pc)],
        [("A", "B", None, K_AB), ("B", "A", None, K_BA), ("A", "C", None, k), ("C", "B", None, k)],
    )


@pytest.mark.parametrize("kind_c", ["distance", "bearing"])
@pytest.mark.parametrize("pc", [(1.5, 2.5), (6.0, 3.0), (-2.0, 3.0)])
def test_three_agents_interconnection_coleader(kind_c, pc):
    # A (a co-leader of the core, out-degree 1) -> C (distance, A's kind) and C -> B.
    # Rows (hand): A: -(M_AB + M_AC) at A, M_AB at B, M_AC at C; B: M_BA at A, -M_BA at B;
    # C: M_CB at B, -M_CB at C.  Reduced 4x4 in xi = (p_B - p_A, p_C - p_A).
    k = 1.5
    f = _coleader_formation(kind_c, pc, k)
    blk = _dist if kind_c == "distance" else _bear
    J = np.zeros((6, 6))
    _place(J, 0, 1, _dist(K_AB, _unit(PA, PB)))
    _place(J, 1, 0, _bear(K_BA, _unit(PB, PA)))
    _place(J, 0, 2, _dist(k, _unit(PA, pc)))
    _place(J, 2, 1, blk(k, _unit(pc, PB)))
    np.testing.assert_allclose(jacobian(f, f.sketch(), None), J, atol=1e-12)
    A4 = _relative(J)
    lam = np.linalg.eigvals(A4)
    _assert_same_spectrum(np.linalg.eigvals(reduced_matrix(f, f.sketch(), None).A), lam)
    # and the Gram route: spec(A) = spec(K G)
    _assert_same_spectrum(
        np.linalg.eigvals(np.diag([K_AB, K_BA, k, k]) @ _gram(f, f.sketch())), lam
    )
    res = _run(f)
    step = res.steps[1]
    assert step.case == "interconnection-coleader"
    assert step.gain == k and step.gain_source == "spec"
    assert step.spectral_abscissa == pytest.approx(float(lam.real.max()), rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("kind_c", ["distance", "bearing"])
def test_three_agents_receive_only(kind_c):
    # A -> C (distance, gain k) and B -> C (bearing, gain k): C measures nobody, its rows
    # of J are zero; in the order (A, B, C) J = [[J_AB, *], [0, 0]], so the two zeros of
    # C's block are the translations and the nontrivial spectrum is that of the 4x4
    #   [[-(M_AB + M_AC), M_AB], [M_BA, -(M_BA + M_BC)]].
    # (C's own sensing is irrelevant: it has no out-edge.)
    k = 0.8
    pc = (1.0, 3.0)
    f = make_formation(
        [("A", "distance", PA), ("B", "bearing", PB), ("C", kind_c, pc)],
        [("A", "B", None, K_AB), ("B", "A", None, K_BA), ("A", "C", None, k), ("B", "C", None, k)],
    )
    M_AB, M_BA = _dist(K_AB, _unit(PA, PB)), _bear(K_BA, _unit(PB, PA))
    M_AC, M_BC = _dist(k, _unit(PA, pc)), _bear(k, _unit(PB, pc))
    J = np.zeros((6, 6))
    for i, j, M in [(0, 1, M_AB), (1, 0, M_BA), (0, 2, M_AC), (1, 2, M_BC)]:
        _place(J, i, j, M)
    np.testing.assert_allclose(jacobian(f, f.sketch(), None), J, atol=1e-12)
    B4 = np.block([[-(M_AB + M_AC), M_AB], [M_BA, -(M_BA + M_BC)]])
    _assert_same_spectrum(np.linalg.eigvals(_relative(J)), np.linalg.eigvals(B4))
    res = _run(f)
    step = res.steps[1]
    assert step.case == "receive-only"
    assert step.spectral_abscissa == pytest.approx(_abscissa(B4), rel=1e-10)


@pytest.mark.parametrize(
    ("kind_c", "kind_d", "x"),
    [
        ("distance", "bearing", 0),
        ("bearing", "distance", 1),
        ("distance", "distance", 1),
        ("bearing", "bearing", 0),
    ],
)
def test_interconnection_via_leader(kind_c, kind_d, x):
    # In a heterogeneous formation grown two edges at a time the only 2-DOF agent
    # (leader) is one that joined receive-only, so the smallest leader case has four
    # agents: core A, B; C receive-only (A -> C, B -> C); D joins by C -> D, D -> x.
    # (The three-agent leader case exists only in pure classes: see
    # test_pure_class_leader_first_follower_core, a known bug.)
    pos = [PA, PB, (2.0, 3.0), (5.0, 4.5)]
    kinds = ["distance", "bearing", kind_c, kind_d]
    gains = [K_AB, K_BA, 1.0, 1.0, 1.7, 1.7]
    idx = [(0, 1), (1, 0), (0, 2), (1, 2), (2, 3), (3, x)]
    names = "ABCD"
    f = make_formation(
        [(names[i], kinds[i], pos[i]) for i in range(4)],
        [(names[i], names[j], None, g) for (i, j), g in zip(idx, gains, strict=True)],
        merge=[["A", "B"], ["C"], ["D"]],
    )
    J = _hand_jacobian(pos, [(i, j, kinds[i], g) for (i, j), g in zip(idx, gains, strict=True)])
    np.testing.assert_allclose(jacobian(f, f.sketch(), None), J, atol=1e-12)
    lam = np.linalg.eigvals(_relative(J))
    res = _run(f)
    assert [s.case for s in res.steps] == ["core", "receive-only", "interconnection-leader"]
    assert res.steps[2].spectral_abscissa == pytest.approx(float(lam.real.max()), rel=1e-9)
    # the receive-only step, from the 3-agent sub-formation's hand Jacobian
    J3 = _hand_jacobian(
        pos[:3], [(i, j, kinds[i], g) for (i, j), g in zip(idx[:4], gains[:4], strict=True)]
    )
    assert res.steps[1].spectral_abscissa == pytest.approx(_abscissa(_relative(J3)), rel=1e-9)


@pytest.mark.parametrize("kind", ["distance", "bearing"])
def test_pure_class_leader_first_follower_core(kind):
    # A -> B only (distance-only, or bearing-only): 4 coordinates - 3 trivial motions = 1;
    # the remaining coordinate is the edge length (distance) or the transverse offset
    # (bearing) and obeys x' = -k x: stable for every k > 0.  Then C -> A, C -> B
    # (unilateral) adds C's 2x2 block, stable for every k > 0 (Prop. 3).
    f = make_formation(
        [("A", kind, (0, 0)), ("B", kind, (4, 0)), ("C", kind, (1, 3))],
        [("A", "B"), ("C", "A"), ("C", "B")],
    )
    s = stability(f, f.sketch(), [1.0, 1.0, 1.0])
    assert s.certified  # the independent path agrees the formation is fine
    res = _run(f)
    assert [st.min_gain_status for st in res.steps] == ["zero", "zero"]
    assert res.steps[0].spectral_abscissa == pytest.approx(-1.0)


# ========================================== 3. unilateral: every gain (Prop. 3)
@settings(max_examples=40, deadline=None)
@given(
    r=st.floats(1.0, 10.0),
    th=st.floats(0.0, 2 * math.pi),
    u=st.floats(-10.0, 10.0),
    v=st.floats(-10.0, 10.0),
    k1=st.floats(0.05, 20.0),
    k2=st.floats(0.05, 20.0),
    kind=st.sampled_from(["distance", "bearing"]),
)
def test_unilateral_every_gain_property(r, th, u, v, k1, k2, kind):
    pa, pb, pc = np.zeros(2), r * np.array([math.cos(th), math.sin(th)]), np.array([u, v])
    if min(np.linalg.norm(pc - pa), np.linalg.norm(pc - pb)) < 0.5:
        return
    g1, g2 = _unit(pc, pa), _unit(pc, pb)
    if abs(g1[0] * g2[1] - g1[1] * g2[0]) < 0.1:
        return  # (near-)collinear: Prop. 3 excludes it
    f = make_formation(
        [("A", "distance", tuple(pa)), ("B", "bearing", tuple(pb)), ("C", kind, tuple(pc))],
        [("A", "B", None, k1), ("B", "A", None, k2), ("C", "A"), ("C", "B")],
    )
    res = _run(f)
    step = res.steps[1]
    assert step.case == "unilateral"
    assert step.min_gain_status == "zero" and step.exact_min_gain == 0.0
    assert step.stabilizing_intervals == (Interval(None, None),)
    # spectrum {-k1, -k2} U {-k (1 +- |cos|)} (same for both kinds; see the 3-agent test)
    k = step.gain
    c = abs(float(g1 @ g2))
    assert step.spectral_abscissa == pytest.approx(max(-k1, -k2, -k * (1 - c)), rel=1e-9)


# ========================================= 4. intervals versus a dense grid
def _grid_crosscheck(formations, grid):
    checked = skipped = 0
    mismatches = []
    for f in formations:
        p = f.sketch()
        res = _run(f)
        for stp, sub, q, eidx in _step_systems(f, p, res):
            if not stp.free_edges:
                continue
            for k in grid:
                inside = any(iv.contains(k) for iv in stp.stabilizing_intervals)
                v = _verdict(sub, q, _gains_at(stp, eidx, res, k))
                if v is None or _near(k, stp.stabilizing_intervals):
                    skipped += 1
                    continue
                checked += 1
                if v != inside:
                    mismatches.append((f.name, stp.index, float(k), v, stp.stabilizing_intervals))
    return checked, skipped, mismatches


def test_intervals_match_dense_grid_fast():
    fs = [grow(n, seed=s, interconnection_share=1.0) for n in (4, 5) for s in range(6)]
    checked, skipped, bad = _grid_crosscheck(fs, np.geomspace(LO, HI, 31))
    assert not bad, bad[:5]
    assert checked > 1000 and skipped < 0.03 * checked


@pytest.mark.slow
def test_intervals_match_dense_grid_many():
    fs = [grow(n, seed=s, interconnection_share=1.0) for n in (4, 5, 6, 7) for s in range(25)]
    checked, skipped, bad = _grid_crosscheck(fs, np.geomspace(LO, HI, 61))
    assert not bad, bad[:5]
    assert skipped < 0.03 * checked


def test_zero_status_holds_below_the_range():
    # "zero" claims stability for every k in (0, lo) too (first-order perturbation);
    # check it at k = lo / 1000 with the independent path, on steps whose earlier steps
    # were all certified (so no slow eigenvalue left over from a failed step).
    n_checked = 0
    for s in range(12):
        f = grow(5, seed=s, interconnection_share=1.0)
        p = f.sketch()
        res = _run(f)
        ok_before = True
        for stp, sub, q, eidx in _step_systems(f, p, res):
            if ok_before and stp.min_gain_status == "zero" and stp.case != "core":
                for k in (LO * 1e-3, LO * 1e-1):
                    assert _verdict(sub, q, _gains_at(stp, eidx, res, k)) is True
                n_checked += 1
            ok_before = ok_before and stp.certified
    assert n_checked >= 10


# ============================================== 5. certificates, re-checked
def _certified_grown(n, count, **kw):
    """The first ``count`` grow(n, seed) formations whose synthesized final is certified."""
    out = []
    for seed in range(40):
        f = grow(n, seed=seed, **kw)
        res = _run(f, **{k: v for k, v in kw.items() if k in ("gain_range",)})
        if res.final is not None and res.final.certified:
            out.append((f, res))
        if len(out) == count:
            return out
    raise AssertionError("too few certified formations")


@pytest.mark.parametrize("which", range(4))
def test_final_certificate_rechecked(which):
    f, res = _certified_grown(6, 4)[which]
    p = f.sketch()
    P = np.asarray(res.final.certificate.P)
    A = reduced_matrix(f, p, np.array(res.gains)).A
    np.testing.assert_allclose(P, P.T, atol=1e-12 * np.abs(P).max())
    np.linalg.cholesky(P)  # raises if P is not positive definite
    L = A.T @ P + P @ A
    lam_max = float(np.linalg.eigvalsh(0.5 * (L + L.T)).max())
    assert lam_max < -1e-10 * np.linalg.norm(A, 2) * np.linalg.norm(P, 2)
    # the solver was asked for A^T P + P A = -I
    np.testing.assert_allclose(L, -np.eye(len(A)), atol=1e-8 * np.linalg.norm(P))
    # P certifies nothing for an unstable matrix: flip the sign and it must fail
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.cholesky(-(A.T @ P + P @ A) - 2.0 * np.eye(len(A)))


# ======================================================= 6. known instances
def test_seed6_step1_no_gain_works_in_either_realization():
    # grow(4, seed=6, interconnection_share=1) step 1: core R1 (distance) <-> R2 (bearing),
    # R3 joins by R1 -> R3 (distance) and R3 -> R2 (distance).
    f = _known(4, 6)
    res = _run(f)
    step = res.steps[1]
    assert [f.edge_key(f.edges[k]) for k in step.edges] == ["R1->R3", "R3->R2"]
    assert step.case == "interconnection-coleader"
    assert step.stabilizing_intervals == () and step.min_gain_status == "none"
    assert any(x.rule == "gains-none" for x in res.findings)
    sub, keep = f.sub([0, 1, 2])
    reals = realize(sub).realizations
    assert len(reals) == 2  # R3 and its mirror image in the line R1 R2
    for q in reals:
        # a proof for *every* positive gain vector: det A = prod(k) det G with det G < 0
        assert np.linalg.det(_gram(sub, q)) < -1e-3
        for k in np.geomspace(LO, HI, 25):
            assert _verdict(sub, q, [1.0, 1.0, k, k]) is False
        for kk in (1e5, 1e6):  # "large enough" does not help either
            assert _verdict(sub, q, [1.0, 1.0, kk, kk]) is False


def test_seed6_step1_nonlinear_simulation_diverges():
    # Nonlinear closed loop (dynamics.velocity), all gains 1, start 1e-5 off the target:
    # the constraint error grows at the rate of the positive real eigenvalue (~0.0424).
    f = _known(4, 6)
    sub, keep = f.sub([0, 1, 2])
    p = sub.sketch()
    gains = [1.0, 1.0, 1.0, 1.0]
    lam = max(z.real for z in stability(sub, p, gains, certify=False).eigenvalues)
    assert 0.03 < lam < 0.06
    x0 = (p + 1e-5 * np.random.default_rng(0).normal(size=p.shape)).ravel()
    sol = solve_ivp(
        lambda t, x: velocity(sub, x.reshape(-1, 2), gains, p).ravel(),
        (0.0, 150.0),
        x0,
        method="LSODA",
        rtol=1e-10,
        atol=1e-13,
        dense_output=True,
    )
    assert sol.success
    e = [max_error(sub, sol.sol(t).reshape(-1, 2)) for t in (30.0, 90.0, 150.0)]
    assert e[1] > 5 * e[0] and e[2] > 5 * e[1]
    rate = math.log(e[2] / e[1]) / 60.0
    assert rate == pytest.approx(lam, rel=0.1)


def test_seed4_step2_bounded_interval():
    # Step 1 of grow(4, seed=4) has no stabilizing gain (det G < 0); synthesis goes on with
    # the least unstable k = 1e-3.  With that, step 2 (R1 -> R4 distance, R4 -> R2
    # distance) is stable only on a bounded interval ~ (0.0039, 0.0146).
    f = _known(4, 4)
    res = _run(f)
    assert res.steps[1].min_gain_status == "none"
    assert res.gains[2:4] == (LO, LO)
    sub3, keep3 = f.sub([0, 1, 2])
    assert np.linalg.det(_gram(sub3, sub3.sketch())) < 0
    (iv,) = res.steps[2].stabilizing_intervals
    assert iv.low == pytest.approx(0.00392, rel=2e-3)
    assert iv.high == pytest.approx(0.01457, rel=2e-3)
    # independent bisection of the two ends on the sign of dynamics.stability's abscissa
    p = f.sketch()

    def ok(k):
        s = stability(f, p, [1.0, 1.0, LO, LO, k, k], certify=False, n_modes=0)
        return s.spectral_abscissa < 0

    def bisect(a, b):  # ok(a) != ok(b)
        fa = ok(a)
        for _ in range(50):
            c = math.sqrt(a * b)
            a, b = (c, b) if ok(c) == fa else (a, c)
        return math.sqrt(a * b)

    assert not ok(0.002) and ok(0.008) and not ok(0.03)
    # The eigenvalues here are ~1e-5 (earlier gains 1e-3) and synthesis' ends are the
    # roots of alpha(k) = -1e-9 |A|_inf, not of alpha(k) = 0: the shift is
    # eps / |alpha'(k)| ~ 1.7e-9 / 3.6e-3 ~ 5e-7, i.e. 1.2e-4 relative at the low end.
    assert bisect(0.002, 0.008) == pytest.approx(iv.low, rel=5e-4)
    assert bisect(0.008, 0.03) == pytest.approx(iv.high, rel=5e-4)
    # and the reported interval is on the stable side of both roots
    assert ok(iv.low * (1 + 1e-9)) and ok(iv.high * (1 - 1e-9))


def test_strictly_positive_exact_minimal_gain():
    # grow(5, seed=26, share 1) step 2: earlier steps certified, stable set (0.0747, inf).
    f = _known(5, 26)
    p = f.sketch()
    res = _run(f)
    assert [s.min_gain_status for s in res.steps[:2]] == ["zero", "zero"]
    assert all(s.certified for s in res.steps[:2])
    stp, sub, q, eidx = list(_step_systems(f, p, res))[2]
    assert stp.min_gain_status == "boundary"
    (iv,) = stp.stabilizing_intervals
    assert iv.high is None and iv.low == pytest.approx(0.07468, rel=1e-3)
    assert stp.exact_min_gain == iv.low
    for k, expect in [
        (iv.low * 0.98, False),
        (iv.low * 1.02, True),
        (0.01, False),
        (LO, False),
        (10.0, True),
        (HI, True),
    ]:
        assert _verdict(sub, q, _gains_at(stp, eidx, res, k)) is expect, k


# ================================================= 7. the paper's claims
def _well(rng, pts, a, b, lo=0.3):
    while True:
        q = rng.uniform(-10, 10, size=2)
        u, v = pts[a] - q, pts[b] - q
        ru, rv = np.linalg.norm(u), np.linalg.norm(v)
        if min(ru, rv) >= 2 and abs(u[0] * v[1] - u[1] * v[0]) / (ru * rv) >= lo:
            return q


def _leader_case(seed, prior=None):
    """Core A (distance), B (bearing); C receive-only (A -> C, B -> C); D joins via the
    leader C: C -> D, D -> x (x = A or B).  Random shape and kinds of C, D."""
    rng = np.random.default_rng(seed)
    t = rng.uniform(0, 2 * math.pi)
    pts = [np.zeros(2), rng.uniform(3, 8) * np.array([math.cos(t), math.sin(t)])]
    pts.append(_well(rng, pts, 0, 1))
    x = int(rng.integers(2))
    pts.append(_well(rng, pts, 2, x))
    kinds = ["distance", "bearing"] + [str(rng.choice(["distance", "bearing"])) for _ in "CD"]
    prior = [1.0] * 4 if prior is None else prior
    edges = [
        ("A", "B", None, prior[0]),
        ("B", "A", None, prior[1]),
        ("A", "C", None, prior[2]),
        ("B", "C", None, prior[3]),
        ("C", "D"),
        ("D", "AB"[x]),
    ]
    return make_formation(
        [("ABCD"[i], kinds[i], tuple(pts[i])) for i in range(4)],
        edges,
        merge=[["A", "B"], ["C"], ["D"]],
    )


PROBE = [1e-4, 1e-2, 1.0, 1e2, 1e4]


def test_prop3_unilateral_holds_on_200_shapes():
    # Prop. 3: a unilateral step into a stable formation is stable for every k > 0.
    # 200 random three-agent shapes (both kinds of joining agent, random core gains):
    # synthesis says (0, inf) with status "zero", and dynamics.stability agrees at
    # gains from 1e-4 to 1e4.
    rng = np.random.default_rng(3)
    held = 0
    for i in range(200):
        pts = [np.zeros(2), rng.uniform(2, 8) * _unit((0, 0), rng.normal(size=2))]
        pts.append(_well(rng, pts, 0, 1, lo=0.2))
        kind = ["distance", "bearing"][i % 2]
        k1, k2 = np.exp(rng.uniform(-2, 2, size=2))
        f = make_formation(
            [
                ("A", "distance", tuple(pts[0])),
                ("B", "bearing", tuple(pts[1])),
                ("C", kind, tuple(pts[2])),
            ],
            [("A", "B", None, k1), ("B", "A", None, k2), ("C", "A"), ("C", "B")],
        )
        stp = _run(f).steps[1]
        by_synthesis = stp.min_gain_status == "zero" and stp.stabilizing_intervals == (
            Interval(None, None),
        )
        by_dynamics = all(_verdict(f, f.sketch(), [k1, k2, k, k]) for k in PROBE)
        held += by_synthesis and by_dynamics
    assert held == 200


def test_prop3_unilateral_after_cycles():
    # Unilateral steps into larger stable formations with cycles (grown with share 0.5):
    # every one with a certified formation before it is stable for every gain.
    n_steps = 0
    for s in range(30):
        f = grow(6, seed=s, interconnection_share=0.5)
        p = f.sketch()
        res = _run(f)
        ok_before = True
        for stp, sub, q, eidx in _step_systems(f, p, res):
            if stp.case == "unilateral" and ok_before:
                n_steps += 1
                assert stp.stabilizing_intervals == (Interval(None, None),)
                assert stp.min_gain_status == "zero"
                for k in PROBE:
                    assert _verdict(sub, q, _gains_at(stp, eidx, res, k)) is True
            ok_before = ok_before and stp.certified
    assert n_steps >= 40


def _coleader_case(seed):
    """Core A (distance), B (bearing); C joins via a co-leader: a -> C, C -> b, {a, b} = {A, B}.
    Random shape (C's two constraint directions at least 0.3 from parallel in |sin|)."""
    rng = np.random.default_rng(seed)
    t = rng.uniform(0, 2 * math.pi)
    pts = [np.zeros(2), rng.uniform(3, 8) * np.array([math.cos(t), math.sin(t)])]
    kinds = ["distance", "bearing", str(rng.choice(["distance", "bearing"]))]
    a = int(rng.integers(2))
    b = 1 - a

    def direction(u, kind):
        g = u / np.linalg.norm(u)
        return g if kind == "distance" else np.array([-g[1], g[0]])

    while True:
        q = _well(rng, pts, 0, 1)
        d1, d2 = direction(q - pts[a], kinds[a]), direction(pts[b] - q, kinds[2])
        if abs(d1[0] * d2[1] - d1[1] * d2[0]) >= 0.3:
            break
    pts.append(q)
    return make_formation(
        [("ABC"[i], kinds[i], tuple(pts[i])) for i in range(3)],
        [("A", "B"), ("B", "A"), ("AB"[a], "C"), ("C", "AB"[b])],
    )


def test_prop1_coleader_counts_200_shapes():
    # Prop. 1: a co-leader interconnection is stable for every large enough k.
    # 200 random core + co-leader shapes.  What is true: either every k > 0 works, or
    # none does (not even k = 1e6), and which is decided by the sign of det G
    # (gain-independent), cross-checked on dynamics.stability.
    all_k = none_k = 0
    example = None
    for s in range(200):
        f = _coleader_case(s)
        p = f.sketch()
        stp = _run(f).steps[1]
        assert stp.case == "interconnection-coleader"
        d = np.linalg.det(_gram(f, p))
        verdicts = [_verdict(f, p, [1.0, 1.0, k, k]) for k in PROBE + [1e6]]
        if d > 0:
            assert stp.stabilizing_intervals == (Interval(None, None),)
            assert all(v is True for v in verdicts)
            all_k += 1
        else:
            assert stp.stabilizing_intervals == ()
            assert all(v is False for v in verdicts)
            none_k += 1
            example = s if example is None else example
    print(
        f"Prop 1, co-leader (3 agents): every k in {all_k}, no k in {none_k}; "
        f"first failing seed {example}"
    )
    assert all_k + none_k == 200
    assert none_k >= 10 and all_k >= 100  # Prop. 1 fails on a sizeable share of shapes
    # the known failing shape (literal above): R1 -> R3 and R3 -> R2 both distance
    f = _known(4, 6).sub([0, 1, 2])[0]
    assert np.linalg.det(_gram(f, f.sketch())) < 0


def test_prop2_leader_counts_200_shapes():
    # Prop. 2: interconnection via the leader is stable for every k_l = k_{l+1} > 0.
    # Its hypothesis (a stable formation before the step) is checked independently:
    # the receive-only step before it fails for some shapes, for every gain (det G < 0).
    holds = pre_unstable = 0
    for s in range(200):
        f = _leader_case(s)
        p = f.sketch()
        res = _run(f)
        assert [x.case for x in res.steps] == ["core", "receive-only", "interconnection-leader"]
        sub, keep = f.sub([0, 1, 2])
        if _verdict(sub, p[keep], [1.0] * 4) is not True:
            pre_unstable += 1
            assert np.linalg.det(_gram(sub, p[keep])) < 0
            assert res.steps[1].stabilizing_intervals == ()
            continue
        stp = res.steps[2]
        assert stp.stabilizing_intervals == (Interval(None, None),)
        assert all(_verdict(f, p, [1.0] * 4 + [k, k]) is True for k in PROBE)
        holds += 1
    assert holds + pre_unstable == 200 and pre_unstable > 0 and holds > 150


def test_prop2_fails_with_other_prior_gains():
    # A counterexample to Prop. 2: the formation before the step is stable with the
    # prior gains below, yet the leader step is stable only for k < ~2.04.
    prior = [0.607, 0.48, 2.15, 0.276]
    f = _leader_case(22, prior=prior)
    p = f.sketch()
    sub, keep = f.sub([0, 1, 2])
    assert _verdict(sub, p[keep], prior) is True
    for k, expect in [
        (0.1, True),
        (1.0, True),
        (1.9, True),
        (2.2, False),
        (10.0, False),
        (1e4, False),
    ]:
        assert _verdict(f, p, prior + [k, k]) is expect, k
    stp = _run(f).steps[2]
    assert stp.case == "interconnection-leader"
    (iv,) = stp.stabilizing_intervals
    assert iv.low is None and iv.high == pytest.approx(2.039, rel=1e-3)


@pytest.mark.slow
def test_prop2_counts_with_random_prior_gains():
    # Same shapes, prior gains log-uniform in [e^-2, e^2]: count where Prop. 2 holds.
    rng = np.random.default_rng(1)
    pre_stable = fails = 0
    for s in range(400):
        prior = [float(x) for x in np.round(np.exp(rng.uniform(-2, 2, size=4)), 3)]
        f = _leader_case(s, prior=prior)
        p = f.sketch()
        sub, keep = f.sub([0, 1, 2])
        if _verdict(sub, p[keep], prior) is not True:
            continue
        pre_stable += 1
        stp = _run(f).steps[2]
        if stp.stabilizing_intervals != (Interval(None, None),):
            fails += 1
            (iv,) = stp.stabilizing_intervals
            assert iv.low is None and iv.high is not None
            assert _verdict(f, p, prior + [2 * iv.high] * 2) is False
            assert _verdict(f, p, prior + [0.5 * iv.high] * 2) is True
        else:
            assert all(_verdict(f, p, prior + [k, k]) is True for k in PROBE)
    print(f"Prop 2, random prior gains: {pre_stable} stable before the step, {fails} fail")
    assert pre_stable > 300 and 1 <= fails <= 20


# ============================================== 8. the six-agent example
K2_PAPER = 12 * math.sqrt(3) / 23  # ~0.9037, quoted for k2 = k4 (R1->R3, R2->R3)
K7_PAPER = 3.695  # quoted for k7 = k8 (R4->R5, R5->R6)


@pytest.fixture(scope="module")
def six():
    f = six_agents()
    p = realize(f).positions
    res = synthesize(f, p, merge_order(f), quoted={"R1->R3": K2_PAPER, "R4->R5": K7_PAPER})
    return f, p, res


def test_six_agents_steps_and_exact_sets(six):
    f, p, res = six
    cases = [(s.case, [f.edge_key(f.edges[k]) for k in s.edges]) for s in res.steps]
    assert cases == [
        ("core", ["R1->R2", "R2->R1"]),
        ("receive-only", ["R1->R3", "R2->R3"]),
        ("interconnection-leader", ["R3->R4", "R4->R2"]),
        ("unilateral", ["R6->R1", "R6->R2"]),
        ("interconnection-coleader", ["R4->R5", "R5->R6"]),
    ]
    # hetform's exact sets: every step (0, inf), including the two with quoted bounds
    for s in res.steps:
        assert s.stabilizing_intervals == (Interval(None, None),)
    assert res.steps[1].paper.quoted == pytest.approx(K2_PAPER)
    assert res.steps[4].paper.quoted == pytest.approx(K7_PAPER)
    assert res.final.certified


def test_six_agents_gains_below_the_papers_bounds_work(six):
    # Independent: stability of the step's sub-formation with the step's two gains
    # set well below the paper's bounds (others as printed).
    f, p, res = six
    steps = list(_step_systems(f, p, res))
    stp, sub, q, eidx = steps[1]
    for k in (0.5 * K2_PAPER, 0.1, 1e-3):
        assert _verdict(sub, q, _gains_at(stp, eidx, res, k)) is True
    stp, sub, q, eidx = steps[4]  # the whole formation
    for k in (3.0, 1.0, 0.1, 0.01):
        assert k < K7_PAPER
        assert _verdict(sub, q, _gains_at(stp, eidx, res, k)) is True


def test_six_agents_final_margin_of_R6_R1(six):
    # Final margin of R6->R1 (others as printed): (0.211, inf), narrower than its
    # unilateral step's (0, inf), hence "critical later".
    f, p, res = six
    k61 = next(i for i, e in enumerate(f.edges) if f.edge_key(e) == "R6->R1")
    mg = next(m for m in res.margins if m.edges == (k61,))
    assert mg.final.low == pytest.approx(0.2111, rel=1e-3) and mg.final.high is None
    assert mg.at_step == Interval(None, None) and mg.critical_later
    base = [e.gain for e in f.edges]

    def at(k):
        g = list(base)
        g[k61] = k
        return _verdict(f, p, g)

    assert at(0.15) is False and at(0.3) is True
    assert at(mg.final.low * 0.99) is False and at(mg.final.low * 1.01) is True


def test_six_agents_lemma4_at_the_leader_step(six):
    # Lemma 4 in hetform's coordinates (docs/theory.md), recomputed here: anchor a = R3
    # (tail of the incoming edge), x = (p_i - p_a) for the old agents i != a, y = p_v - p_a,
    # v = R4.  The leader R3 has no old out-edge, so C (y-row, x-columns) and D are
    # proportional to k while A does not depend on k:
    #   cond(k) = 2 lmin(A + A^T) > |B + C^T|^2 lmax(D_s^-1) = k |B1 + C1^T|^2 / lmin(D1_s)
    # holds exactly for k < kbar = 2 lmin(A + A^T) lmin(D1_s) / |B1 + C1^T|^2.
    f, p, res = six
    placed = [0, 1, 2, 3]
    a, v = 2, 3
    old = [i for i in placed if i not in (a, v)]
    base = {f.edge_key(e): e.gain for e in f.edges}

    def blocks(k):
        es = [
            (
                e.tail,
                e.head,
                e.kind,
                k if f.edge_key(e) in ("R3->R4", "R4->R2") else base[f.edge_key(e)],
            )
            for e in f.edges
            if e.tail in placed and e.head in placed
        ]
        J = _hand_jacobian(p[:4], es)
        order = old + [v]
        rows = np.vstack([J[2 * i : 2 * i + 2] - J[2 * a : 2 * a + 2] for i in order])
        cols = [c for i in order for c in (2 * i, 2 * i + 1)]
        M = rows[:, cols]
        nx = 2 * len(old)
        return -M[:nx, :nx], M[:nx, nx:], M[nx:, :nx], -M[nx:, nx:]

    A0, B1, C1, D1 = blocks(1.0)
    A2, B2, C2, D2 = blocks(2.0)
    np.testing.assert_allclose(A2, A0, atol=1e-12)
    np.testing.assert_allclose(B2, 2 * B1, atol=1e-12)
    np.testing.assert_allclose(C2, 2 * C1, atol=1e-12)
    np.testing.assert_allclose(D2, 2 * D1, atol=1e-12)
    lam_s = float(np.linalg.eigvalsh(A0 + A0.T).min())
    d1 = float(np.linalg.eigvalsh(0.5 * (D1 + D1.T)).min())
    assert lam_s > 0 and d1 > 0
    kbar = 2 * lam_s * d1 / np.linalg.norm(B1 + C1.T, 2) ** 2
    paper = res.steps[2].paper
    assert paper.applicable and paper.anchor == "R3"
    (iv,) = paper.intervals
    assert iv.low is None and iv.high == pytest.approx(kbar, rel=1e-8)
    # Lemma 4 is sound: where it certifies, the step is stable (it is for every k here)
    stp, sub, q, eidx = list(_step_systems(f, p, res))[2]
    for k in (0.5 * kbar, 0.9 * kbar):
        assert _verdict(sub, q, _gains_at(stp, eidx, res, k)) is True
        A, B, C, D = blocks(k)
        N = np.block([[A + A.T, -(B + C.T)], [-(B + C.T).T, D + D.T]])
        assert np.linalg.eigvalsh(N).min() > 0  # V = |x|^2 + |y|^2 decreases


def _lemma4_blocks(f, p, new_edges, a, v, k, prior):
    """[[-A, B], [C, -D]] of xi = (x, y), x = (p_i - p_a)_{i old, i != a}, y = p_v - p_a,
    from the hand Jacobian; ``new_edges`` (edge indices) get gain k, others ``prior``."""
    es = [
        (e.tail, e.head, e.kind, k if i in new_edges else prior[i]) for i, e in enumerate(f.edges)
    ]
    J = _hand_jacobian(p, es)
    old = [i for i in range(f.n) if i not in (a, v)]
    order = old + [v]
    rows = np.vstack([J[2 * i : 2 * i + 2] - J[2 * a : 2 * a + 2] for i in order])
    cols = [c for i in order for c in (2 * i, 2 * i + 1)]
    M = rows[:, cols]
    nx = 2 * len(old)
    return -M[:nx, :nx], M[:nx, nx:], M[nx:, :nx], -M[nx:, nx:]


def _lemma4_holds(A, B, C, D):
    lam = float(np.linalg.eigvalsh(A + A.T).min())
    d = float(np.linalg.eigvalsh(0.5 * (D + D.T)).min())
    if lam <= 0 or d <= 0:
        return False
    return 2 * lam > np.linalg.norm(B + C.T, 2) ** 2 / d


@pytest.mark.parametrize("case", ["coleader", "leader"])
def test_lemma4_windows_are_bounded_and_sound(case):
    # In these coordinates A does not depend on k, B and D are proportional to k and
    # C = C0 + k C1 with C0 = -(the anchor's old row): so |B + C^T|^2 lmax(D_s^-1) grows
    # like k as k -> inf, and like |C0|^2 / k as k -> 0 when the anchor has an old
    # out-edge (co-leader).  Lemma 4 certifies a window bounded above (leader: (0, kbar))
    # or bounded on both sides (co-leader), never "every large enough k" (Props. 1-2).
    # Where it certifies, the step is indeed stable (dynamics.stability).
    grid = np.geomspace(1e-4, 1e4, 33)
    certified_somewhere = 0
    for s in range(40):
        if case == "coleader":
            f = _coleader_case(s)
            prior = [1.0] * 4
            new, v = [2, 3], 2
            a = f.edges[2].tail
        else:
            f = _leader_case(s)
            prior = [1.0] * 6
            new, v, a = [4, 5], 3, 2
        p = f.sketch()
        A1, B1, C1, D1 = _lemma4_blocks(f, p, new, a, v, 1.0, prior)
        A2, B2, C2, D2 = _lemma4_blocks(f, p, new, a, v, 2.0, prior)
        A0, B0, C0, D0 = _lemma4_blocks(f, p, new, a, v, 0.0, prior)
        np.testing.assert_allclose(A2, A1, atol=1e-12)
        np.testing.assert_allclose(B2, 2 * B1, atol=1e-12)
        np.testing.assert_allclose(D2, 2 * D1, atol=1e-12)
        np.testing.assert_allclose(C2 - C1, C1 - C0, atol=1e-12)
        assert (np.abs(C0).max() > 1e-9) == (case == "coleader")
        holds = [_lemma4_holds(*_lemma4_blocks(f, p, new, a, v, k, prior)) for k in grid]
        assert not holds[-1]  # large k: never
        if case == "coleader":
            assert not holds[0]  # small k: never either
        if any(holds):
            certified_somewhere += 1
        for k, h in zip(grid, holds, strict=True):
            if h:
                gains = [k if i in new else prior[i] for i in range(f.m)]
                assert _verdict(f, p, gains) is True
        # hetform's own evaluation never certifies a gain this one does not (it can miss
        # a narrow window: test_lemma4_narrow_window_is_found)
        paper = _run(f).steps[-1].paper
        for k, h in zip(grid, holds, strict=True):
            if LO < k < HI and not _near(k, paper.intervals, rtol=0.05):
                if any(iv.contains(k) for iv in paper.intervals):
                    assert h, (s, k)
        if paper.intervals:
            assert paper.intervals[-1].high is not None
            if case == "coleader":
                assert paper.intervals[0].low is not None
    assert certified_somewhere >= 10


def test_lemma4_narrow_window_is_found():
    f = _coleader_case(26)
    p = f.sketch()
    a = f.edges[2].tail
    # by hand (this file's blocks): the condition holds at k = 1.78 (rhs 3.69 < lhs 4)
    assert _lemma4_holds(*_lemma4_blocks(f, p, [2, 3], a, 2, 1.78, [1.0] * 4))
    assert not _lemma4_holds(*_lemma4_blocks(f, p, [2, 3], a, 2, 1.26, [1.0] * 4))
    assert not _lemma4_holds(*_lemma4_blocks(f, p, [2, 3], a, 2, 2.0, [1.0] * 4))
    paper = _run(f).steps[1].paper
    assert any(iv.contains(1.78) for iv in paper.intervals)


# ============================================================ 9. margins
@pytest.mark.parametrize(("n", "seed"), [(4, 4), (5, 19)])
def test_margins_ends_by_stability(n, seed):
    f = _known(n, seed)
    p = f.sketch()
    res = synthesize(f, p, merge_order(f))
    assert res.final.certified
    finite = 0
    for mg in res.margins:
        (e,) = mg.edges
        assert mg.final.contains(mg.value)

        def at(k, e=e):
            g = list(res.gains)
            g[e] = k
            return _verdict(f, p, g)

        assert at(mg.value) is True
        for end, below in ((mg.final.low, False), (mg.final.high, True)):
            if end is None:
                continue
            finite += 1
            assert at(end * 0.99) is below
            assert at(end * 1.01) is (not below)
    assert finite >= 2


def test_margins_of_an_unstable_final_formation_are_not_intervals():
    # grow(4, seed=6): no gain works at step 1, so the final formation is unstable for
    # every gain of any single edge (det G < 0 for the whole formation as well).
    f = _known(4, 6)
    p = f.sketch()
    assert np.linalg.det(_gram(f, p)) < 0
    res = synthesize(f, p, merge_order(f))
    assert not res.final.stable
    for mg in res.margins:
        # reported as the degenerate interval (value, value): contains nothing
        assert not mg.final.contains(mg.value)


def test_at_step_of_a_step_without_stabilizing_gain():
    f = _known(4, 6)
    res = synthesize(f, f.sketch(), merge_order(f))
    assert res.steps[1].stabilizing_intervals == ()  # step 1: no gain works (see above)
    # the final formation is then unstable: no margins are claimed, and it is said why
    assert res.final is not None and not res.final.stable
    assert res.margins == ()
    assert any(x.rule == "gains-no-margins" for x in res.findings)
    msgs = [x.message for x in res.findings if x.rule == "gains-critical-later"]
    assert not any("range (0, inf)" in m for m in msgs)


def test_no_critical_later_claims_for_an_unstable_final_formation():
    f = _known(4, 6)
    res = synthesize(f, f.sketch(), merge_order(f))
    assert not res.final.stable
    msgs = [x.message for x in res.findings if x.rule == "gains-critical-later"]
    assert not any("keeps it stable" in m for m in msgs)


def test_synthesis_and_stability_tolerances_agree():
    # Step 2 of this formation keeps a genuine slow mode (about -7.9e-6, left by gains 1e-3
    # at step 1).  Both modules use dynamics.stability_threshold (1e-8 sqrt(|A|_1 |A|_inf)),
    # so they must agree where that mode stops clearing the threshold as k grows.
    f = _known(5, 12)
    p = f.sketch()
    res = _run(f)
    stp, sub, q, eidx = list(_step_systems(f, p, res))[2]
    assert stp.case == "interconnection-coleader"
    (iv,) = stp.stabilizing_intervals
    assert iv.low is None and iv.high is not None
    below = stability(sub, q, _gains_at(stp, eidx, res, 0.9 * iv.high), certify=False)
    above = stability(sub, q, _gains_at(stp, eidx, res, 1.1 * iv.high), certify=False)
    assert below.stable and not above.stable
    assert -1e-5 < above.spectral_abscissa < 0  # still negative: "numerically zero", not unstable


# ====================================================== 10. maximize rate
@pytest.mark.parametrize("which", range(2))
def test_maximize_rate_in_a_narrow_range(which):
    f, _ = _certified_grown(5, 2)[which]
    p = f.sketch()
    rng = (0.2, 5.0)
    base = _run(f, gain_range=rng)
    best = _run(f, gain_range=rng, maximize_rate=True)
    r0 = stability(f, p, np.array(base.gains)).rate
    st = stability(f, p, np.array(best.gains))  # recomputed, not read from synthesis
    r1 = st.rate
    assert r1 >= r0 * (1 - 1e-9)
    # the reported optimum is the rate of the final formation at the returned gains
    assert best.maximize["rate"] == best.final.rate == r1
    # The search's own objective (another evaluation path) agrees to the accuracy the
    # abscissa has at an optimum: there the rightmost eigenvalues coalesce, and a p-fold
    # cluster moves by about (eps ||A||)^(1/p) ||A||^(1 - 1/p) under rounding; p counted
    # from the recomputed spectrum (eigenvalues within 1e-3 of the abscissa, relative).
    lam = np.array(st.eigenvalues)
    scale = float(np.max(np.abs(lam)))
    p_fold = int(np.sum(np.abs(lam.real - st.spectral_abscissa) <= 1e-3 * scale))
    tol = 10 * (np.finfo(float).eps * scale) ** (1 / p_fold) * scale ** (1 - 1 / p_fold)
    assert abs(best.maximize["objective"] - r1) <= tol
    assert all(rng[0] * (1 - 1e-12) <= g <= rng[1] * (1 + 1e-12) for g in best.gains)
    assert best.final.certified


def test_maximize_rate_keeps_spec_gains():
    f, _ = _certified_grown(5, 1)[0]
    f = replace(f, edges=tuple(replace(e, gain=2.0) if k < 2 else e for k, e in enumerate(f.edges)))
    base = _run(f)
    best = _run(f, maximize_rate=True)
    assert best.gains[:2] == (2.0, 2.0)
    r0 = stability(f, f.sketch(), np.array(base.gains)).rate
    r1 = stability(f, f.sketch(), np.array(best.gains)).rate
    assert r1 >= r0 * (1 - 1e-9)
    assert best.spec_rate == pytest.approx(r0, rel=1e-9)
    assert all(LO * (1 - 1e-12) <= g <= HI * (1 + 1e-12) for g in best.gains)


# ================================ paper slips (docs/theory.md), checked numerically
def _v(a):
    return np.array([math.cos(a), math.sin(a)])


def _vbar(a):
    return np.array([math.sin(a), -math.cos(a)])


def test_lemma2_inverse_needs_the_weights():
    ai, aj, ki, kj = 0.3, 1.4, 2.0, 5.0
    s2 = math.sin(ai - aj) ** 2
    D = ki * np.outer(_v(ai), _v(ai)) + kj * np.outer(_v(aj), _v(aj))
    # adj(D) = tr(D) I - D = k_i vbar_i vbar_i^T + k_j vbar_j vbar_j^T, det D = k_i k_j sin^2
    correct = (ki * np.outer(_vbar(ai), _vbar(ai)) + kj * np.outer(_vbar(aj), _vbar(aj))) / (
        ki * kj * s2
    )
    np.testing.assert_allclose(D @ correct, I2, atol=1e-12)
    printed = (np.outer(_vbar(ai), _vbar(ai)) + np.outer(_vbar(ai), _vbar(aj))) / (ki * kj * s2)
    typo_fixed = (np.outer(_vbar(ai), _vbar(ai)) + np.outer(_vbar(aj), _vbar(aj))) / (ki * kj * s2)
    assert np.abs(D @ printed - I2).max() > 0.1
    assert np.abs(D @ typo_fixed - I2).max() > 0.1
    # equal gains k: lmax(D^-1) = (1 + |cos|) / (k sin^2), i.e. ~ 1/k (the paper: 1/k^2)
    for k in (0.5, 3.0):
        Dk = k * (np.outer(_v(ai), _v(ai)) + np.outer(_v(aj), _v(aj)))
        lm = float(np.linalg.eigvalsh(np.linalg.inv(Dk)).max())
        assert lm == pytest.approx((1 + abs(math.cos(ai - aj))) / (k * s2), rel=1e-12)
        assert lm != pytest.approx((1 + abs(math.cos(ai - aj))) / (k * k * s2), rel=1e-3)


def test_lemma3_signed_weights_and_spectral_norm():
    rng = np.random.default_rng(0)
    for _ in range(50):
        al = rng.uniform(0, 2 * math.pi, size=3)
        k = rng.normal(size=3) * 3  # signed weights
        S = sum(k[i] * np.outer(_v(al[i]), _v(al[i])) for i in range(3))
        # det(sum k_i v_i v_i^T) = sum_{i<j} k_i k_j sin^2(a_i - a_j) (Cauchy-Binet):
        # Lemma 3's eigenvalue formula holds for signed weights too
        det = sum(
            k[i] * k[j] * math.sin(al[i] - al[j]) ** 2 for i in range(3) for j in range(i + 1, 3)
        )
        tr = k.sum()
        lam = tr / 2 + math.sqrt(max(tr * tr / 4 - det, 0.0))
        assert lam == pytest.approx(float(np.linalg.eigvalsh(S).max()), rel=1e-9, abs=1e-9)
    # ... but lmax is not the spectral norm Lemma 4 needs: Prop. 1's B + C with
    # k_l != k_{l+1} (trace k_{l+1} - k_l - k_1 > 0 makes the paper's formula, which is
    # lmax(-(B + C)), smaller than |B + C|_2)
    a1, al_, al1 = 0.2, 1.1, 2.5
    k1, kl, kl1 = 1.0, 1.0, 6.0
    BC = (
        -kl * np.outer(_v(al_), _v(al_))
        + kl1 * np.outer(_v(al1), _v(al1))
        - k1 * np.outer(_v(a1), _v(a1))
    )
    c = (k1 + kl - kl1) / 2
    paper = c + math.sqrt(
        c * c
        + kl * kl1 * math.sin(al_ - al1) ** 2
        + k1 * kl1 * math.sin(a1 - al1) ** 2
        - k1 * kl * math.sin(a1 - al_) ** 2
    )
    assert paper == pytest.approx(float(np.linalg.eigvalsh(-BC).max()), rel=1e-12)
    assert paper < 0.9 * np.linalg.norm(BC, 2)
    # with k_l = k_{l+1} the trace of -(B + C) is k_1 > 0 and the two coincide
    BC = BC + (kl1 - kl) * (-np.outer(_v(al1), _v(al1)))
    assert float(np.linalg.eigvalsh(-BC).max()) == pytest.approx(np.linalg.norm(BC, 2))


def test_f_limit_is_abs_sin():
    # f(mu) = mu/2 + sqrt(mu^2/4 + mu (s2^2 - s3^2) + s1^2): f(0) = |sin theta_1|
    t1, t2, t3 = 0.4, 1.3, 2.2

    def fmu(mu):
        return mu / 2 + math.sqrt(
            mu * mu / 4 + mu * (math.sin(t2) ** 2 - math.sin(t3) ** 2) + math.sin(t1) ** 2
        )

    assert fmu(1e-12) == pytest.approx(abs(math.sin(t1)), rel=1e-9)
    assert fmu(1e-12) != pytest.approx(math.sin(t1) ** 2, rel=1e-2)


# --------------------------------------- incremental components (the fast path)
@pytest.mark.parametrize("n, seed", [(20, 1), (45, 2)])
def test_incremental_components_and_fast_blocks_match_the_generic_path(n, seed):
    import networkx as nx

    from hetform.analyses.generate import grow
    from hetform.dynamics import edge_blocks
    from hetform.dynamics.components import digraph_components
    from hetform.geometry.structure import merge_order
    from hetform.synthesis.components import ComponentTracker as _Structure
    from hetform.synthesis.system import StepSystem as _System

    f = grow(n, seed=seed, interconnection_share=0.5, gains=1.0)
    target = f.sketch()
    merge = merge_order(f)
    unit = edge_blocks(f, target, np.ones(f.m))
    st = _Structure(f)
    placed: list[int] = []
    for step in merge.steps:
        placed += list(step.agents)
        st.add(step.agents)
        g = nx.DiGraph()
        g.add_nodes_from(placed)
        g.add_edges_from((e.tail, e.head) for e in f.edges if e.tail in placed and e.head in placed)
        expect = {frozenset(c) for c in nx.strongly_connected_components(g)}
        assert set(st.key.values()) == expect
        # the batch SCC code of dynamics, on the same sub-digraph
        loc = {a: i for i, a in enumerate(placed)}
        among = [e for e in f.edges if e.tail in loc and e.head in loc]
        comps, succ = digraph_components(
            len(placed), [loc[e.tail] for e in among], [loc[e.head] for e in among]
        )
        assert {frozenset(placed[i] for i in c) for c in comps} == expect
        assert sum(1 for s in succ if not s) == len(st.sinks)
        free = {k: 1.0 for k in step.edges}
        fixed = {k: 1.0 for k in st.active if k not in free}
        dirty = frozenset(step.agents)
        fast = _System(f, target, placed, fixed, free, unit, {}, dirty, structure=st)
        slow = _System(f, target, placed, fixed, free, unit, {}, dirty)
        for k in (1e-2, 1.0, 37.0):
            assert fast.alpha(k) == pytest.approx(slow.alpha(k), rel=1e-12, abs=1e-13)
        assert fast.n_sinks == slow.n_sinks == 1


@pytest.mark.parametrize(
    "n, seed, second, gains",
    [
        (14, 2, "coleader", None),
        # second neighbours anywhere: one edge merges several components at once
        (30, 3, "any", None),
        # the spec's gains, uncertified placements: some merged formations are unstable
        (30, 4, "any", 1.0),
    ],
)
def test_synthesize_fast_path_matches_the_generic_path(n, seed, second, gains):
    # the incremental-component path (cached blocks kept in a heap, _Aggregate) against
    # the rebuild-everything path: the same intervals (to 1e-9 relative: both refine to
    # ROOT_RTOL), gains, verdicts, margins
    from hetform.analyses.generate import grow
    from hetform.geometry.structure import merge_order

    f = grow(
        n,
        seed=seed,
        interconnection_share=0.5,
        c2_second=second,
        gains=gains,
        certify=gains is None,
    )
    p, mer = f.sketch(), merge_order(f)
    a = synthesize(f, p, mer)
    b = synthesize(f, p, mer, use_structure=False)
    assert a.certified == b.certified
    if gains is not None:
        assert any(not s.certified for s in a.steps)
    for sa, sb in zip(a.steps, b.steps, strict=True):
        assert (sa.certified, sa.min_gain_status, sa.gain_source) == (
            sb.certified,
            sb.min_gain_status,
            sb.gain_source,
        )
        assert len(sa.stabilizing_intervals) == len(sb.stabilizing_intervals)
        for ia, ib in zip(sa.stabilizing_intervals, sb.stabilizing_intervals, strict=True):
            for x, y in ((ia.low, ib.low), (ia.high, ib.high)):
                assert (x is None) == (y is None)
                if x is not None:
                    assert x == pytest.approx(y, rel=1e-9)
        assert sa.gain == pytest.approx(sb.gain, rel=1e-9)
    assert len(a.margins) == len(b.margins)
    for ma, mb in zip(a.margins, b.margins, strict=True):
        for x, y in ((ma.final.low, mb.final.low), (ma.final.high, mb.final.high)):
            assert (x is None) == (y is None)
            if x is not None:
                assert x == pytest.approx(y, rel=1e-6)


def test_progress_is_reported_per_merge_step_then_for_the_final_formation():
    f = grow(12, seed=2, certify=False)
    calls: list[tuple[float, float]] = []
    res = synthesize(
        f, realize(f).positions, merge_order(f), progress=lambda d, t: calls.append((d, t))
    )
    steps = len(res.steps)
    assert steps == len(merge_order(f).steps) == 11  # the core pair, then one agent per step
    assert calls == [(float(i), float(steps + 1)) for i in range(1, steps + 2)]


def test_gains_cli_output_has_no_progress_bar_when_piped():
    # piped (CliRunner): no bar, the output is the report alone
    from typer.testing import CliRunner

    from hetform.cli import app

    r = CliRunner().invoke(app, ["gains", "specs/six-agents.yaml"])
    assert r.exit_code == 0
    assert r.output.startswith("specs/six-agents.yaml: certified")
