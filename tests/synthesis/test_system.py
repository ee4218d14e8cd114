"""Tests of hetform.synthesis.system: the interval method and certificate a step's system takes.

Whole syntheses with the fast (crossings), Schur and Schur-certificate paths against the
dense level set; and the generator's use of a step system (its sinks' eigenvectors
skipped once they failed; the sinks it grows for these paths).
"""

from __future__ import annotations

import numpy as np
import pytest

import hetform.synthesis as syn
from hetform.analyses.generate import grow
from hetform.geometry.structure import merge_order
from tests.synthesis.helpers import assert_same_steps


def _without_fast_path(monkeypatch):
    monkeypatch.setattr(syn.settings, "FAST_BLOCK", 10**9)


@pytest.mark.slow
def test_synthesis_fast_path_matches_dense(monkeypatch):
    # sinks of more than FAST_BLOCK coordinates: every step's status, minimal gain,
    # intervals and certificate as the dense level set gives them
    f = grow(150, seed=4, interconnection_share=0.6)
    p = f.sketch()
    mo = merge_order(f)
    fast = syn.synthesize(f, p, mo, margins=False)
    big = [s for s in fast.steps if s.block_size > syn.settings.FAST_BLOCK]
    assert len(big) >= 10
    assert sum(s.method == "crossings" for s in big) >= 10
    assert all(
        s.method != "crossings" for s in fast.steps if s.block_size <= syn.settings.FAST_BLOCK
    )
    _without_fast_path(monkeypatch)
    dense = syn.synthesize(f, p, mo, margins=False)
    assert all(s.method in ("level-set", "scale-invariant", "none") for s in dense.steps)
    assert_same_steps(fast.steps, dense.steps)
    for a, b in zip(fast.steps, dense.steps, strict=True):
        if a.spectral_abscissa is not None:
            assert a.spectral_abscissa == pytest.approx(b.spectral_abscissa, rel=1e-6, abs=1e-12)
    assert fast.final is not None and fast.final.certified == dense.final.certified


@pytest.mark.slow
def test_synthesis_schur_path_matches_dense(monkeypatch):
    # every eigendecomposition treated as ill-conditioned (limit 1): the big sinks' steps take
    # the Schur form's crossings; every step's status, intervals, gain and certificate are
    # the dense level set's (the grid with Brent's method on the spectral abscissa)
    f = grow(80, seed=4, interconnection_share=0.6)
    p = f.sketch()
    mo = merge_order(f)
    monkeypatch.setattr(syn.settings, "FAST_COND_LIMIT", 1.0)
    monkeypatch.setattr(
        syn.settings, "FAST_BLOCK", 40
    )  # smaller sinks take the path too (faster test)
    schur = syn.synthesize(f, p, mo, margins=False)
    big = [s for s in schur.steps if s.block_size > syn.settings.FAST_BLOCK]
    assert sum(s.method == "crossings-schur" for s in big) >= 10
    assert not any(s.method == "crossings" for s in schur.steps)
    monkeypatch.setattr(syn.settings, "SCHUR_PENCIL", False)
    grid = syn.synthesize(f, p, mo, margins=False)
    assert not any(s.method.startswith("crossings") for s in grid.steps)
    assert_same_steps(schur.steps, grid.steps)
    for a, b in zip(schur.steps, grid.steps, strict=True):
        if a.spectral_abscissa is not None:
            assert a.spectral_abscissa == pytest.approx(b.spectral_abscissa, rel=1e-6, abs=1e-12)
    assert schur.final is not None and schur.final.certified == grid.final.certified


def test_generator_skips_eigenvectors_of_sinks_grown_from_a_failed_one(monkeypatch):
    # once a sink's eigenvector certificate fails, the sinks grown from it go straight to the
    # Lyapunov certificate: fewer eigendecompositions, the same formation as without the skip
    monkeypatch.setattr(syn.settings, "FAST_BLOCK", 30)
    calls = []
    orig = np.linalg.eig

    def eig(a):
        calls.append(a.shape[0])
        return orig(a)

    monkeypatch.setattr(np.linalg, "eig", eig)
    fast = grow(70, seed=2, interconnection_share=0.9)
    n_fast = len(calls)
    calls.clear()
    monkeypatch.setattr(syn.system.StepSystem, "mark_cert_ill", lambda self, key: None)
    ref = grow(70, seed=2, interconnection_share=0.9)
    assert n_fast < len(calls)
    assert [(e.tail, e.head, e.kind) for e in fast.edges] == [
        (e.tail, e.head, e.kind) for e in ref.edges
    ]
    assert [a.position for a in fast.agents] == [a.position for a in ref.agents]


def test_schur_certificate_of_a_constant_block_matches_eigenvalues_and_the_solver(monkeypatch):
    # certify_steps at the synthesized gains with the sinks' eigendecompositions skipped
    # (as for ill-conditioned ones): a constant block's abscissa from one real Schur form
    # (its diagonal) and its certificate on that form = eigenvalues and the Lyapunov
    # solver's own form, step by step; and it is the path taken
    import scipy.linalg

    f = grow(80, seed=3, interconnection_share=0.7)
    p, mo = f.sketch(), merge_order(f)
    gains = [float(g) for g in syn.synthesize(f, p, mo, margins=False).gains]
    monkeypatch.setattr(syn.settings, "FAST_BLOCK", 30)
    monkeypatch.setattr(syn.system.StepSystem, "skip_eig", lambda self, key: True)
    calls: list[int] = []
    orig = scipy.linalg.schur

    def spy(a, *args, **kw):
        calls.append(np.shape(a)[0])
        return orig(a, *args, **kw)

    monkeypatch.setattr(scipy.linalg, "schur", spy)
    new = syn.certify_steps(f, p, mo, gains)
    assert any(n > 30 for n in calls)
    monkeypatch.setattr(syn.settings, "SCHUR_CERTIFICATE", False)
    old = syn.certify_steps(f, p, mo, gains)
    assert sum(s.certified for s in new) >= 20
    for a, b in zip(new, old):
        assert a.certified == b.certified
        assert a.spectral_abscissa == pytest.approx(b.spectral_abscissa, rel=1e-8, abs=1e-12)
    # the diagonal of the standardized real Schur form: the eigenvalues' real parts
    rng = np.random.default_rng(15)
    A = rng.normal(size=(60, 60))
    T, _ = orig(A, output="real")
    assert np.count_nonzero(np.diag(T, -1)) > 5
    assert float(np.max(np.diag(T))) == pytest.approx(
        float(np.max(np.linalg.eigvals(A).real)), rel=1e-12
    )
