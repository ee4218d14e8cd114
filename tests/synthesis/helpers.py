"""Helpers shared by the synthesis tests: hand formulas, independent verdicts, known cases.

Hand-assembled Jacobians and the signed Gram matrix ``G`` (below), verdicts from
``hetform.dynamics.stability`` on ``Formation.sub(...)``, formations written out from an
old generator, the random co-leader and leader cases of the paper's propositions, and
two Schur pencils with known crossings.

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

import numpy as np
import pytest

import hetform.synthesis as syn
from hetform.analyses.generate import grow
from hetform.core.model import make_formation
from hetform.dynamics import stability
from hetform.geometry.structure import merge_order
from hetform.synthesis import GainsOptions, synthesize
from tests.synthesis.pencils import hidden_pencil as _hidden

I2 = np.eye(2)
LO, HI = 1e-3, 1e3  # synthesis' default search range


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


K2_PAPER = 12 * math.sqrt(3) / 23  # ~0.9037, quoted for k2 = k4 (R1->R3, R2->R3)
K7_PAPER = 3.695  # quoted for k7 = k8 (R4->R5, R5->R6)


def assert_same_steps(steps_a, steps_b, gain_rtol=1e-9, end_rtol=1e-7):
    """Two syntheses' steps agree: statuses, certificates, gains and every interval end."""
    for a, b in zip(steps_a, steps_b, strict=True):
        assert a.min_gain_status == b.min_gain_status, a.index
        assert a.certified == b.certified, a.index
        assert a.gain == pytest.approx(b.gain, rel=gain_rtol), a.index
        assert len(a.stabilizing_intervals) == len(b.stabilizing_intervals), a.index
        for x, y in zip(a.stabilizing_intervals, b.stabilizing_intervals, strict=True):
            for u, v in ((x.low, y.low), (x.high, y.high)):
                assert (u is None) == (v is None), a.index
                if u is not None:
                    assert u == pytest.approx(v, rel=end_rtol), a.index


def _two_schur_pencils():
    """Two Schur pencils (at k_r = 2) of the hidden pencil of
    :func:`test_crossing_evidence_direction_and_residual`: crossings at k = 1 (a complex
    pair enters the left half-plane) and k = 5 (a real eigenvalue leaves it)."""
    A0, A1 = _hidden(
        np.array([[0.0, 1.0], [-5.0, 1.0]]), np.array([[0.0, 0.0], [1.0, -1.0]]), seed=3
    )
    pe = syn.pencil.SchurPencil.make(A0, A1, 2.0)
    other = syn.pencil.SchurPencil.make(A0, A1, 2.0)
    assert pe is not None and other is not None
    return A0, A1, pe, other


def merged_rate(f, target, merge, step, gains):
    """Decay rate of the formation merged after ``step`` (the agents of steps 0..step and the
    edges among them) at ``gains`` (one per edge of ``f``): :meth:`Formation.sub` and
    :func:`hetform.dynamics.stability`, not the synthesis code."""
    sub, keep = f.sub(a for s in merge.steps[: step + 1] for a in s.agents)
    inside = set(keep)
    idx = [k for k, e in enumerate(f.edges) if e.tail in inside and e.head in inside]
    g = np.asarray(gains, dtype=float)[idx]
    return float(stability(sub, np.asarray(target)[keep], g, certify=False, n_modes=0).rate)
