"""The structure-exploiting paths of ``check`` agree with the dense / global methods.

Every fast path is compared with an independent slow one on formations small
enough for the slow one: the construction-order rank with the dense SVD rank
(including shapes made degenerate on purpose), the sparse shift-invert
singular values with the dense singular values, the local merge-order
certificate of generic rigidity with the global pebble game, the local merge
step ranks with an incremental pebble game over the same edges, and the fast
realization de-duplication with the pairwise aligned comparison.  No timing is
asserted (the benchmark is bench/run.py).
"""

from __future__ import annotations

import numpy as np
import pytest

import hetform.analyses.check as check_mod
import hetform.analyses.check_stability as check_stability
from hetform.analyses.check import check_formation
from hetform.analyses.generate import grow
from hetform.core.model import BEARING, DISTANCE, make_formation
from hetform.geometry.enumeration import dedupe_realizations
from hetform.geometry.pebble import generic_rigidity, merge_independent, prefix_ranks
from hetform.geometry.rigidity import (
    construction_rank,
    infinitesimal_rigidity,
    rigidity_matrix,
    sparse_singular_values,
)
from hetform.geometry.shape import ENUMERATION_WORK, enumeration_cap, realize
from hetform.geometry.structure import merge_order
from hetform.render.json import document


def rebuild(f, positions=None, sensing=None, extra=(), merge=True):
    """``f`` with other positions / sensing / extra edges, constraints taken from the positions.

    With one ``sensing`` for all (a pure formation) the core's second edge is dropped, so the
    result stays minimally rigid (a pure pair needs one edge).
    """
    pos = f.sketch() if positions is None else positions
    agents = [
        (a.id, sensing or a.sensing, (float(pos[i, 0]), float(pos[i, 1])))
        for i, a in enumerate(f.agents)
    ]
    ids = f.ids
    kept = [e for k, e in enumerate(f.edges) if not (sensing and k == 1)]
    assert sensing is None or {f.edges[0].tail, f.edges[0].head} == {
        f.edges[1].tail,
        f.edges[1].head,
    }
    edges = [(ids[e.tail], ids[e.head]) for e in kept] + [(ids[i], ids[j]) for i, j in extra]
    mg = [[ids[v] for v in g] for g in f.merge] if merge and f.merge else None
    return make_formation(agents, edges, name=f.name, merge=mg)


def order_of(f):
    return [v for g in f.merge for v in g]


def dense_rank(f, pos, tol=1e-9):
    s = np.linalg.svd(rigidity_matrix(f, pos), compute_uv=False)
    return int(np.sum(s > tol * s[0]))


def degenerate(f, rng, count, realizable=False):
    """Positions where ``count`` agents have their two back-edge rows parallel.

    Same-kind pair: the agent on the line through its two neighbours (both
    rows along it for distance, both perpendicular for bearing); mixed pair:
    on the circle over the segment between them (Thales: the two directions
    perpendicular, so the distance row g and the bearing row J g' are parallel).
    Returns the positions and the agents moved.  ``realizable``: skip agents with two
    bearing edges (on one line they leave the agent a whole ray of positions, so the
    construction cannot place it).
    """
    pos = f.sketch().copy()
    order = order_of(f)
    step = {v: k for k, v in enumerate(order)}
    back = {v: [] for v in order}
    for e in f.edges:
        later = e.tail if step[e.tail] > step[e.head] else e.head
        back[later].append(e)
    moved = []
    for v in rng.choice(order[2:], size=count, replace=False):
        v = int(v)
        a, b = back[v]
        u = a.head if a.tail == v else a.tail
        w = b.head if b.tail == v else b.tail
        if u == w or (realizable and a.kind == b.kind == BEARING):
            continue
        if a.kind == b.kind:
            pos[v] = pos[u] + 2.5 * (pos[w] - pos[u])  # beyond w, on the line
        else:
            c, r = (pos[u] + pos[w]) / 2, np.hypot(*(pos[w] - pos[u])) / 2
            ang = rng.uniform(0.3, 2.8)
            d = (pos[w] - pos[u]) / (2 * r)
            pos[v] = c + r * (np.cos(ang) * d + np.sin(ang) * np.array([-d[1], d[0]]))
        moved.append(v)
    return pos, moved


# ----------------------------------------------------------- construction rank
@pytest.mark.parametrize("seed", [1, 2])
@pytest.mark.parametrize("bad", [0, 1, 3])
def test_construction_rank_equals_dense_rank_on_grown_formations(seed, bad):
    f = grow(80, seed=seed, certify=False)
    pos, moved = degenerate(f, np.random.default_rng(seed), bad)
    g = rebuild(f, pos)
    fast = infinitesimal_rigidity(g, pos, method="construction", order=order_of(g))
    slow = infinitesimal_rigidity(g, pos, method="svd")
    assert fast.rank == slow.rank == dense_rank(g, pos)
    assert fast.rigid == slow.rigid == (not moved)
    assert len(fast.motions) == len(slow.motions) == fast.required_rank - fast.rank
    assert fast.kernel_residual < 1e-8
    # each moved agent is named (scope "incident" when those are its only edges, else
    # "construction"), and no other agent is said to block the construction
    named = {d.agent for d in fast.degenerate_agents}
    assert set(moved) <= named
    assert {d.agent for d in fast.degenerate_agents if d.scope == "construction"} <= set(moved)


def test_construction_rank_with_redundant_edges_equals_dense_rank():
    rng = np.random.default_rng(7)
    f = grow(80, seed=4, certify=False)
    extra = [tuple(int(x) for x in rng.choice(80, 2, replace=False)) for _ in range(25)]
    for bad in (0, 4):
        pos, _ = degenerate(f, rng, bad)
        g = rebuild(f, pos, extra=extra, merge=False)
        sh = realize(g)
        order = list(sh.order)
        assert len(order) == g.n
        cr = construction_rank(g, pos, order)
        assert cr.rank == dense_rank(g, pos)
        assert np.abs(rigidity_matrix(g, pos) @ cr.kernel).max() < 1e-8


def test_parallel_bearing_edges_drop_the_rank():
    # bearing-only formation: agent D's two bearing edges along one line (a bearing edge
    # parallel to another): the construction rank drops by one, as the SVD says
    f = make_formation(
        [
            ("A", "bearing", (0, 0)),
            ("B", "bearing", (4, 0)),
            ("C", "bearing", (1, 3)),
            ("D", "bearing", (2, 6)),
        ],
        [("A", "B"), ("C", "A"), ("C", "B"), ("D", "A"), ("D", "C")],
        merge=[["A", "B"], ["C"], ["D"]],
    )
    pos = f.sketch()
    cr = construction_rank(f, pos, [0, 1, 2, 3])
    assert cr.rank == dense_rank(f, pos) == 4 and cr.required_rank == 5
    assert cr.singular_steps == (3,)


# ------------------------------------------------------- sparse singular values
@pytest.mark.parametrize("sensing", [None, DISTANCE, BEARING])
def test_sparse_singular_values_equal_dense_ones(sensing):
    f = rebuild(grow(100, seed=5, certify=False), sensing=sensing)
    pos = f.sketch()
    est = sparse_singular_values(f, pos, order_of(f))
    assert est is not None
    s = np.linalg.svd(rigidity_matrix(f, pos), compute_uv=False)
    # minimally rigid: all m singular values are the non-zero ones
    assert f.m == f.required_rank == s.size
    np.testing.assert_allclose(est.smallest, s[-3:], rtol=1e-7)
    np.testing.assert_allclose(est.sigma_max, s[0], rtol=1e-9)
    y = est.softest
    assert abs(np.linalg.norm(y) - 1) < 1e-12
    assert abs(np.linalg.norm(rigidity_matrix(f, pos) @ y) - s[-1]) < 1e-7 * s[-1]


def test_sparse_singular_values_are_the_same_bytes_every_call():
    """ARPACK's own start vectors are random: the seeded ones make repeated runs agree exactly
    (without them the last digits differed between runs of ``check``)."""
    f = grow(400, seed=2, certify=False)
    pos = f.sketch()
    a, b = (sparse_singular_values(f, pos, order_of(f)) for _ in range(2))
    assert a is not None and b is not None
    assert a.smallest == b.smallest  # floats compared exactly
    assert a.sigma_max == b.sigma_max and a.softest.tobytes() == b.softest.tobytes()


def test_sparse_singular_values_refuse_flexible_shapes():
    f = grow(60, seed=2, certify=False)
    pos, moved = degenerate(f, np.random.default_rng(0), 1)
    assert moved
    est = sparse_singular_values(rebuild(f, pos), pos, order_of(f))
    # no estimate -- or only the bound that says "below the rank tolerance" (the inverse of
    # the exactly singular factor overflows): never a non-zero smallest singular value
    assert est is None or (est.bound and est.smallest[0] <= 1e-9 * est.sigma_max)


def test_check_verdicts_equal_with_and_without_the_dense_svd(monkeypatch):
    for seed, bad in ((1, 0), (2, 3)):
        f = grow(60, seed=seed, certify=False)
        pos, moved = degenerate(f, np.random.default_rng(seed), bad, realizable=True)
        assert bool(moved) == bool(bad)
        g = rebuild(f, pos)
        dense = document(check_formation(g))
        assert dense["realization"]["method"] == "construction"
        monkeypatch.setattr(check_mod, "DENSE_RANK_AGENTS", 0)
        fast = document(check_formation(g))
        monkeypatch.undo()
        assert dense["rigidity"]["rank_method"] == "svd"
        assert fast["rigidity"]["rank_method"] == "construction"
        for key in ("infinitesimally_rigid", "rank", "required_rank", "generically_rigid"):
            assert fast["rigidity"][key] == dense["rigidity"][key]
        assert fast["status"] == dense["status"]
        assert sorted(x["rule"] for x in fast["findings"]) == sorted(
            x["rule"] for x in dense["findings"]
        )
        if bad == 0:
            np.testing.assert_allclose(
                sorted(fast["rigidity"]["smallest_singular_values"]),
                sorted(dense["rigidity"]["smallest_singular_values"]),
                rtol=1e-7,
            )


# ------------------------------------------------------------- generic rigidity
def test_merge_certificate_agrees_with_the_global_game():
    for seed in range(4):
        f = grow(200, seed=seed, certify=False)
        assert merge_independent(f)
        local = generic_rigidity(f)
        glob = generic_rigidity(rebuild(f, merge=False))
        assert local == glob  # same rank, verdicts, independent and redundant edges


def test_merge_certificate_falls_back_on_parallel_copies():
    # C joins with two distance edges to A: parallel copies of one constraint (rank + 1)
    f = make_formation(
        [("A", "distance", (0, 0)), ("B", "bearing", (2, 0)), ("C", "distance", (1, 1))],
        [("A", "B"), ("B", "A"), ("C", "A"), ("A", "C")],
        merge=[["A", "B"], ["C"]],
    )
    assert not merge_independent(f)
    r = generic_rigidity(f)
    assert (r.rank, r.rigid, r.redundant) == (3, False, (3,))


def test_local_merge_step_ranks_equal_the_incremental_game():
    f = grow(150, seed=3, certify=False)
    mer = merge_order(f)
    edges = [
        (f.edges[k].tail, f.edges[k].head, f.edges[k].kind) for s in mer.steps for k in s.edges
    ]
    ranks = prefix_ranks(f.n, edges)
    ends = np.cumsum([len(s.edges) for s in mer.steps]) - 1
    assert [s.rank for s in mer.steps] == [ranks[i] for i in ends]
    assert mer.valid and all(s.rigid for s in mer.steps)


# ------------------------------------------------------------------------ shape
def test_enumeration_cap_is_linear_work():
    assert enumeration_cap(100) == 256
    assert enumeration_cap(10_000) == ENUMERATION_WORK // 10_000 == 100
    assert enumeration_cap(10**7) == 2


@pytest.mark.parametrize("seed", [6, 7])
def test_fast_dedupe_equals_pairwise_dedupe(seed):
    # heterogeneous (bearing-only shapes are unique: two rays meet once)
    f = grow(14, seed=seed, certify=False)
    sh = realize(f, max_realizations=64)
    reals = list(sh.realizations)
    assert len(reals) > 3
    doubled = reals + [r.copy() for r in reals[::2]]  # exact duplicates to drop
    cls = f.formation_class
    fast = dedupe_realizations(cls, doubled, fixed_core=True)
    slow = dedupe_realizations(cls, doubled, fixed_core=False)
    assert len(fast) == len(slow) == len(reals)


def test_check_says_when_the_shape_rank_is_not_computed(monkeypatch):
    # K4 with one edge per pair and alternating sensing: no pair carries both a distance
    # and a bearing edge, so there is no construction core and the shape comes from least
    # squares; with the dense limits at 0 the rank at the shape is not computed, and said so
    f = make_formation(
        [
            ("A", "distance", (0, 0)),
            ("B", "bearing", (2.1, 0.3)),
            ("C", "distance", (0.7, 1.9)),
            ("D", "bearing", (2.6, 2.2)),
        ],
        [("A", "B"), ("B", "C"), ("C", "D"), ("D", "A"), ("A", "C"), ("B", "D")],
    )
    monkeypatch.setattr(check_mod, "DENSE_RANK_AGENTS", 0)
    monkeypatch.setattr(check_mod, "MAX_DENSE_AGENTS", 0)
    d = document(check_formation(f))
    assert d["realization"]["method"] == "least-squares"
    assert d["rigidity"]["infinitesimally_rigid"] is None
    (w,) = [x for x in d["findings"] if x["rule"] == "rigidity-shape-unchecked"]
    assert w["severity"] == "warning"
    assert "above the dense limit of 0 and the formation has no construction order" in w["message"]


def test_check_does_not_certify_gains_on_a_huge_component():
    # 700 agents, every one after the core joining by interconnection: the sink has 700
    # agents (1,400 coordinates > STABILITY_BLOCK_LIMIT); check says so instead of
    # spending hours, and does not claim the gains are certified
    from hetform.analyses.check import STABILITY_BLOCK_LIMIT, check_formation
    from hetform.analyses.generate import grow

    f = grow(700, seed=1, interconnection_share=1.0, gains=1.0, certify=False)
    rep = check_formation(f)
    rules = {x.rule: x for x in rep.findings}
    assert "stability-unchecked" in rules and rules["stability-unchecked"].severity == "warning"
    assert "1400 coordinates" in rules["stability-unchecked"].message
    assert 1400 > STABILITY_BLOCK_LIMIT
    assert rep.stability is None and rep.step_stability == ()
    assert "stability-final" not in rules


def test_check_says_when_other_realizations_are_not_analysed():
    from hetform.analyses.check import REALIZATION_STABILITY_AGENTS, check_formation
    from hetform.analyses.generate import grow

    n = REALIZATION_STABILITY_AGENTS + 20
    f = grow(n, seed=2, interconnection_share=0.05, gains=1.0)
    rep = check_formation(f)
    rules = {x.rule: x for x in rep.findings}
    assert rep.shape is not None and rep.shape.count > 1
    assert rules["stability-realizations-unchecked"].severity == "info"
    assert rep.realization_stability == ()


def test_other_realizations_block_verdicts_equal_dense(monkeypatch):
    # the other realizations of a grown formation: block-triangular verdicts (used above
    # REALIZATION_BLOCKS_AGENTS) against the dense reduced matrix, realization by realization
    f = grow(40, seed=1, interconnection_share=0.2, gains=1.0)
    monkeypatch.setattr(check_stability, "REALIZATION_BLOCKS_AGENTS", 10**9)
    dense = check_formation(f).realization_stability
    monkeypatch.setattr(check_stability, "REALIZATION_BLOCKS_AGENTS", 0)
    blocks = check_formation(f).realization_stability
    assert len(dense) == len(blocks) >= 16
    assert any(not s.stable for s in dense) and any(s.stable for s in dense)
    for a, b in zip(dense, blocks, strict=True):
        assert a.stable == b.stable
        assert a.spectral_abscissa == pytest.approx(b.spectral_abscissa, rel=1e-8, abs=1e-12)
