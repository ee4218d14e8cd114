"""Per-step work of ``gains`` that does not grow with the formation (issue 6).

* :class:`hetform.synthesis.components.Aggregate` keeps the untouched components' largest
  abscissa and their certification incrementally; it must give, at every merge
  step, what looking every component up gives (the plain-dict scan) and what the
  generic path gives (components rebuilt with networkx, no structure at all).
* A unilateral step's changed block is ``k A1`` with no gain-independent part: its
  stabilizing set is all of ``k > 0`` or nothing (:meth:`_System.scale_invariant`),
  which must equal the dense level set's answer.
"""

from __future__ import annotations

import numpy as np
import pytest

import hetform.synthesis as syn
from hetform.analyses.generate import grow
from hetform.core.model import BEARING, DISTANCE, make_formation
from hetform.dynamics import edge_blocks
from hetform.geometry.structure import merge_order
from tests.synthesis.test_fast_path import assert_same_steps


def _per_step(f, gains, mode):
    """``(alpha_const, const_ok)`` of every merged formation, as ``certify_steps`` builds them."""
    p = f.sketch()
    unit = edge_blocks(f, p, np.ones(f.m))
    cache = syn.components.BlockCache() if mode == "aggregate" else {}
    struct = syn.components.ComponentTracker(f)
    placed: list[int] = []
    out = []
    for st in merge_order(f).steps:
        placed = placed + list(st.agents)
        active = struct.add(st.agents)
        dirty = frozenset(st.agents) | {f.edges[k].tail for k in st.edges}
        dirty = dirty | {f.edges[k].tail for k in active}
        fixed = {k: float(gains[k]) for k in struct.active}
        sysm = syn.system.StepSystem(
            f,
            p,
            placed,
            fixed,
            {},
            unit,
            cache,
            dirty,
            True,
            structure=None if mode == "generic" else struct,
        )
        out.append((sysm.alpha_const, sysm.const_ok))
    return out, struct, cache


@pytest.mark.parametrize("seed", [3, 8])
def test_aggregate_equals_scan_and_generic_path(seed):
    # uncertified interconnection steps at unit gains: some merged formations are
    # unstable (the aggregate's "bad" set) and components merge (its invalidation)
    f = grow(60, seed=seed, interconnection_share=0.4, certify=False, gains=1.0)
    gains = [1.0] * f.m
    agg, _, _ = _per_step(f, gains, "aggregate")
    scan, _, _ = _per_step(f, gains, "scan")
    gen, _, _ = _per_step(f, gains, "generic")
    assert any(not ok for _, ok in scan) and any(ok for _, ok in scan)
    for i, ((a1, o1), (a2, o2), (a3, o3)) in enumerate(zip(agg, scan, gen, strict=True)):
        assert o1 == o2 == o3, i
        assert a1 == pytest.approx(a2, rel=1e-12, abs=1e-14), i
        assert a1 == pytest.approx(a3, rel=1e-9, abs=1e-12), i


def test_aggregate_sees_writes_that_bypass_it():
    f = grow(30, seed=1, interconnection_share=0.3, certify=False, gains=1.0)
    gains = [1.0] * f.m
    _, struct, cache = _per_step(f, gains, "aggregate")
    p = f.sketch()
    unit = edge_blocks(f, p, np.ones(f.m))
    fixed = {k: 1.0 for k in struct.active}
    everyone = list(range(f.n))
    before = syn.system.StepSystem(
        f, p, everyone, fixed, {}, unit, cache, frozenset(), True, structure=struct
    )
    # someone else (the generic path, a caller) overwrites one component's value
    key = next(iter(struct.key.values()))
    cache[key] = (before.alpha_const + 5.0, False)
    after = syn.system.StepSystem(
        f, p, everyone, fixed, {}, unit, cache, frozenset(), True, structure=struct
    )
    assert after.alpha_const == pytest.approx(before.alpha_const + 5.0)
    assert not after.const_ok


def _three(pos3, sensing):
    agents = [("R1", DISTANCE, (0.0, 0.0)), ("R2", BEARING, (4.0, 0.0)), ("R3", sensing, pos3)]
    edges = [("R1", "R2"), ("R2", "R1"), ("R3", "R1"), ("R3", "R2")]
    return make_formation(agents, edges, merge=[["R1", "R2"], ["R3"]])


@pytest.mark.parametrize("sensing", [DISTANCE, BEARING])
def test_unilateral_step_is_every_gain_or_none(monkeypatch, sensing):
    # R3 measures R1 and R2.  Off their line its block -k (M_31 + M_32) is the negative
    # of a sum of two rank-one projections onto different directions: negative
    # definite, so stable for every k > 0.  On their line both projections are the same
    # (distance: the line's direction; bearing: its normal): the block is singular, a
    # zero eigenvalue for every k, so no gain stabilizes.
    for pos3, expect in (((1.0, 3.0), (syn.Interval(None, None),)), ((9.0, 0.0), ())):
        f = _three(pos3, sensing)
        res = syn.synthesize(f, f.sketch(), merge_order(f), margins=False)
        step = res.steps[1]
        assert step.method == "scale-invariant"
        assert step.stabilizing_intervals == expect
        assert step.min_gain_status == ("zero" if expect else "none")


def test_scale_invariant_equals_dense_level_set(monkeypatch):
    f = grow(40, seed=2, interconnection_share=0.3)
    p, mo = f.sketch(), merge_order(f)
    fast = syn.synthesize(f, p, mo, margins=False)
    assert sum(s.method == "scale-invariant" for s in fast.steps) >= 20
    monkeypatch.setattr(syn.system.StepSystem, "scale_invariant", lambda self: None)
    dense = syn.synthesize(f, p, mo, margins=False)
    assert not any(s.method == "scale-invariant" for s in dense.steps)
    for a, b in zip(fast.steps, dense.steps, strict=True):
        assert a.min_gain_status == b.min_gain_status, a.index
        assert a.stabilizing_intervals == b.stabilizing_intervals, a.index
        assert a.gain == b.gain and a.certified == b.certified, a.index


def test_skipping_ill_conditioned_eigendecompositions_changes_no_answer(monkeypatch):
    # small thresholds so that the sink's eigenvectors count as too ill-conditioned early
    monkeypatch.setattr(syn.settings, "FAST_BLOCK", 16)
    monkeypatch.setattr(syn.settings, "FAST_COND_LIMIT", 1e3)
    f = grow(60, seed=5, interconnection_share=0.8)
    p, mo = f.sketch(), merge_order(f)
    skipped = []
    orig = syn.system.StepSystem.skip_eig

    def spy(self, key):
        out = orig(self, key)
        skipped.append(out)
        return out

    monkeypatch.setattr(syn.system.StepSystem, "skip_eig", spy)
    fast = syn.synthesize(f, p, mo, margins=False)
    assert sum(skipped) >= 5
    monkeypatch.setattr(syn.system.StepSystem, "skip_eig", lambda self, key: False)
    full = syn.synthesize(f, p, mo, margins=False)
    # interval ends (and gains chosen from them) to the root-finding's precision: the
    # unskipped run may also get the Nyquist candidates, so a different grid
    assert_same_steps(fast.steps, full.steps)
