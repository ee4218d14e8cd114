"""Tests of hetform.synthesis.spectra: the Householder reduction and the worker threads."""

from __future__ import annotations

import numpy as np
import pytest

import hetform.synthesis as syn
from tests.synthesis.helpers import _two_schur_pencils


@pytest.mark.parametrize("cls", ["heterogeneous", "distance-only", "bearing-only"])
def test_householder_reduction_is_the_orthonormal_one(cls):
    # the same basis as numpy's complete QR of the trivial motions, so the same matrix
    from hetform.geometry.rigidity import trivial_basis

    rng = np.random.default_rng(5)
    p = rng.normal(size=(70, 2)) * 10
    T = trivial_basis(p, cls)
    Q = np.linalg.qr(T, mode="complete")[0][:, T.shape[1] :]
    A = rng.normal(size=(140, 140))
    np.testing.assert_allclose(syn.spectra.householder_reduce(A, T), Q.T @ A @ Q, atol=1e-12)


def _in_forked_child(args):
    """Run in a forked process: the inherited pool is forgotten, and a prefetch there runs."""
    A0, A1 = args
    forgot = syn.spectra._POOL is None
    pe = syn.pencil.SchurPencil.make(A0, A1, 2.0, ahead=((1e-3, 1e3),))
    assert pe is not None
    pe.alphas([1e-3, 1e3, 0.5, 3.0])
    return forgot, [pe._alphas[k] for k in (1e-3, 1e3, 0.5, 3.0)]


def test_a_forked_child_does_not_queue_work_to_the_parents_threads(monkeypatch):
    # `check --jobs` forks: the parent's worker threads are not in the child, so a task
    # queued to the inherited pool would wait forever (the child makes its own pool)
    import multiprocessing

    monkeypatch.setattr(syn.settings, "RECHECK_THREADS", 2)
    monkeypatch.setattr(syn.settings, "RECHECK_THREADS_MIN", 10)
    A0, A1, pe, _ = _two_schur_pencils()
    assert syn.spectra.workers() is not None  # the parent has its pool
    with multiprocessing.get_context("fork").Pool(1) as pool:
        forgot, vals = pool.apply_async(_in_forked_child, ((A0, A1),)).get(timeout=120)
    assert forgot
    assert vals == [syn.spectra.spectral_abscissa(A0 + k * A1) for k in (1e-3, 1e3, 0.5, 3.0)]
