"""Differential tests: every dynamics fast path against a slow, obviously-correct reference.

The formations come from ``tests/families.py`` (generators independent of
``hetform.analyses.generate``); gains are all 1 or log-uniform in [0.1, 10].  The reference is
written here from the model alone (docs/theory.md, sections 1-3) and shares no code
with hetform's linear algebra:

* ``_ref_jacobian``: the linearization at a realization, assembled edge by edge
  (distance edge ``M = k g g^T``, bearing edge ``M = k (I - g g^T)``;
  ``J[i, j] += M``, ``J[i, i] -= M``); itself checked against central finite
  differences of ``_ref_velocity``, the control law of docs/theory.md sec. 1.
* ``_ref_spectrum``: the trivial motions of the class (translations; plus the
  rotation for distance-only, the scaling for bearing-only), an orthonormal
  complement by SVD (``scipy.linalg.null_space``), ``A = Q^T J Q`` and
  ``numpy.linalg.eigvals(A)``: the full dense spectrum with the trivial zeros
  removed.  An extra exact invariant: the trivial motions are in the kernel of
  ``J`` and each edge block has trace ``k``, so the non-trivial eigenvalues sum
  to ``-sum(k)``.

Tolerances (all relative to a norm of the matrix compared; never the last bits):

* spectral abscissae agree within ``ABSCISSA_RTOL * |A|_F`` (1e-8), widened for
  ill-conditioned eigenvalues to ``+ 100 eps |A|_F max_i kappa_i`` (``kappa_i`` the
  eigenvalue condition numbers of the reference matrix: first-order perturbation
  bound for two backward-stable computations);
* a verdict is compared only outside the band ``|alpha_ref| <= BAND_RTOL * |A|_F``
  (1e-6): below ``-band`` hetform must certify, above ``-ZERO_RTOL * |A|_F``
  (1e-10: numerically zero or positive) it must not; in between the case is skipped
  and counted;
* stabilizing intervals: grid verdicts must agree with interval membership except
  within a relative band ``END_BAND`` (1e-3) of every finite interval end, and
  except at gains where ``|alpha_ref(k)| <= BAND_RTOL * |A(k)|_F``; each finite end
  must be a sign change of the reference between ``e (1 - END_BAND)`` and
  ``e (1 + END_BAND)``;
* Lyapunov certificates: ``P_s = (P + P^T) / 2`` by Cholesky, ``lambda_min(P_s) >
  PD_MARGIN lambda_max(P_s)`` (1e-13) and ``lambda_max(A^T P_s + P_s A) <
  -LYAP_MARGIN 2 |A|_2 |P_s|_2`` (1e-11), each ten times looser than hetform's own
  re-check so that rounding differences in forming ``A`` cannot decide.

Expected values are never copied from hetform's output.  Known hetform bugs found
by these comparisons are regression tests at the end of the file (each was a strict xfail
until fixed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import networkx as nx
import numpy as np
import pytest
import scipy.linalg

import hetform.synthesis as syn
from hetform.analyses.check import check_formation
from hetform.core.model import DISTANCE, Formation
from hetform.dynamics import (
    block_stability,
    eigenvector_certificate,
    lyapunov_certificate,
    reduced_matrix,
    stability,
)
from hetform.geometry.rigidity import trivial_basis
from hetform.geometry.structure import merge_order
from hetform.synthesis import certify_steps, synthesize
from tests import families as fam

EPS = np.finfo(float).eps
ABSCISSA_RTOL = 1e-8
BAND_RTOL = 1e-6
ZERO_RTOL = 1e-10
END_BAND = 1e-3
PD_MARGIN = 1e-13
LYAP_MARGIN = 1e-11
TRACE_RTOL = 1e-10


# =============================================================== the reference
def _gains(f: Formation, how: str, seed: int) -> np.ndarray:
    if how == "ones":
        return np.ones(f.m)
    rng = np.random.default_rng([seed, f.n, 7])
    return np.exp(rng.uniform(math.log(0.1), math.log(10.0), f.m))


def _cls(kinds) -> str:  # type: ignore[no-untyped-def]
    s = set(kinds)
    if s == {"distance"}:
        return "distance-only"
    if s == {"bearing"}:
        return "bearing-only"
    return "heterogeneous"


def _ref_velocity(f: Formation, p: np.ndarray, target: np.ndarray, k: np.ndarray) -> np.ndarray:
    """docs/theory.md sec. 1, written out: u_i = sum of one term per out-edge."""
    u = np.zeros_like(p)
    for e, ke in zip(f.edges, k):
        z = p[e.head] - p[e.tail]
        if e.kind == DISTANCE:
            d = e.distance
            u[e.tail] += ke * (z @ z - d * d) / (2 * d * d) * z
        else:
            zs = target[e.head] - target[e.tail]
            u[e.tail] += ke * np.linalg.norm(zs) * (z / np.linalg.norm(z) - np.array(e.bearing))
    return u


def _ref_jacobian(
    f: Formation, p: np.ndarray, k: np.ndarray, agents: list[int] | None = None
) -> np.ndarray:
    """Linearization at a realization ``p`` restricted to ``agents`` (induced edges)."""
    agents = list(range(f.n)) if agents is None else list(agents)
    loc = {a: i for i, a in enumerate(agents)}
    J = np.zeros((2 * len(agents), 2 * len(agents)))
    for e, ke in zip(f.edges, k):
        if e.tail not in loc or e.head not in loc:
            continue
        z = p[e.head] - p[e.tail]
        g = z / np.linalg.norm(z)
        M = ke * (np.outer(g, g) if e.kind == DISTANCE else np.eye(2) - np.outer(g, g))
        i, j = 2 * loc[e.tail], 2 * loc[e.head]
        J[i : i + 2, j : j + 2] += M
        J[i : i + 2, i : i + 2] -= M
    return J


def _ref_trivial(p: np.ndarray, cls: str) -> np.ndarray:
    n = len(p)
    c = p - p.mean(axis=0)
    cols = [np.tile([1.0, 0.0], n), np.tile([0.0, 1.0], n)]
    if cls == "distance-only":
        cols.append(np.column_stack([-c[:, 1], c[:, 0]]).ravel())
    elif cls == "bearing-only":
        cols.append(c.ravel())
    return np.column_stack(cols)


def _ref_complement(p: np.ndarray, cls: str) -> np.ndarray:
    return scipy.linalg.null_space(_ref_trivial(p, cls).T)


@dataclass
class Ref:
    A: np.ndarray
    w: np.ndarray
    alpha: float
    norm: float  # |A|_F
    trace: float  # -sum of the gains of the induced edges (exact)
    T: np.ndarray
    J: np.ndarray

    def kappa_max(self) -> float:
        w, vl, vr = scipy.linalg.eig(self.A, left=True, right=True)
        den = np.abs(np.einsum("ij,ij->j", vl.conj(), vr))
        with np.errstate(divide="ignore"):
            kap = np.linalg.norm(vl, axis=0) * np.linalg.norm(vr, axis=0) / den
        return float(np.max(kap)) if kap.size else 1.0

    def allowance(self) -> float:
        """How far a correct abscissa may be from ``alpha`` (stated in the module docstring)."""
        base = ABSCISSA_RTOL * self.norm
        return base + 100 * EPS * self.norm * self.kappa_max()

    def verdict(self) -> bool | None:
        """True (must certify), False (must not), None (inside the band: skipped)."""
        if self.alpha <= -BAND_RTOL * self.norm:
            return True
        if self.alpha >= -ZERO_RTOL * self.norm:
            return False
        return None


def _ref(f: Formation, p: np.ndarray, k: np.ndarray, agents: list[int] | None = None) -> Ref:
    agents = list(range(f.n)) if agents is None else list(agents)
    sa = set(agents)
    inner = [i for i, e in enumerate(f.edges) if e.tail in sa and e.head in sa]
    cls = _cls(f.edges[i].kind for i in inner)
    J = _ref_jacobian(f, p, k, agents)
    P = p[agents]
    T = _ref_trivial(P, cls)
    # the reference's own precondition: the target is an equilibrium, J T = 0
    assert np.linalg.norm(J @ T) <= 1e-9 * max(np.linalg.norm(J), 1e-300) * np.linalg.norm(T)
    Q = scipy.linalg.null_space(T.T)
    A = Q.T @ J @ Q
    w = np.linalg.eigvals(A) if A.size else np.zeros(0, complex)
    alpha = float(w.real.max()) if w.size else -math.inf
    return Ref(A, w, alpha, float(np.linalg.norm(A)), -float(np.sum(k[inner])), T, J)


def _sccs(f: Formation) -> tuple[list[set[int]], list[set[int]]]:
    g = nx.DiGraph()
    g.add_nodes_from(range(f.n))
    g.add_edges_from((e.tail, e.head) for e in f.edges)
    comps = [set(c) for c in nx.strongly_connected_components(g)]
    sinks = [c for c in comps if all(h in c for a in c for h in g.successors(a))]
    return comps, sinks


def _independent_check(A: np.ndarray, P: np.ndarray) -> tuple[bool, str]:
    """P symmetric positive definite (Cholesky) and A^T P + P A negative definite (eigvalsh)."""
    if not (np.isfinite(P).all() and np.isfinite(A).all()):
        return False, "non-finite"
    if A.shape[0] == 0:
        return True, ""
    if np.linalg.norm(P - P.T) > 1e-7 * np.linalg.norm(P):
        return False, "P not symmetric"
    Ps = 0.5 * (P + P.T)
    try:
        np.linalg.cholesky(Ps)
    except np.linalg.LinAlgError:
        return False, "Cholesky of P failed"
    eP = np.linalg.eigvalsh(Ps)
    if not eP[0] > PD_MARGIN * eP[-1]:
        return False, f"lambda_min(P) {eP[0]:.3e} vs lambda_max {eP[-1]:.3e}"
    L = A.T @ Ps + Ps @ A
    lmax = float(np.linalg.eigvalsh(0.5 * (L + L.T))[-1])
    scale = 2 * np.linalg.norm(A, 2) * eP[-1]
    if not lmax < -LYAP_MARGIN * scale:
        return False, f"lambda_max(A^T P + P A) = {lmax:.3e} (scale {scale:.3e})"
    return True, ""


def _with_gains(f: Formation, k: np.ndarray) -> Formation:
    return replace(f, edges=tuple(replace(e, gain=float(g)) for e, g in zip(f.edges, k)))


def _placed(mer) -> list[list[int]]:  # type: ignore[no-untyped-def]
    out, acc = [], []
    for st in mer.steps:
        acc = acc + list(st.agents)
        out.append(list(acc))
    return out


# ============================================================ the reference itself
@pytest.mark.parametrize("seed", range(6))
def test_reference_jacobian_is_the_derivative_of_the_control_law(seed):
    f = fam.random_geometric(7, seed, reciprocal=0.4)
    p = f.sketch()
    k = _gains(f, "random", seed)
    J = _ref_jacobian(f, p, k)
    h = 1e-6 * float(np.abs(p).max())
    num = np.zeros_like(J)
    for c in range(2 * f.n):
        dp = np.zeros(2 * f.n)
        dp[c] = h
        up = _ref_velocity(f, p + dp.reshape(-1, 2), p, k).ravel()
        um = _ref_velocity(f, p - dp.reshape(-1, 2), p, k).ravel()
        num[:, c] = (up - um) / (2 * h)
    np.testing.assert_allclose(J, num, atol=1e-6 * np.abs(J).max())
    # the sketch is a realization, so it is an equilibrium of the law
    assert np.abs(_ref_velocity(f, p, p, k)).max() <= 1e-9 * np.abs(p).max() * k.max()


# ============================================================ 1. block-by-block stability
def _block_cases(big: bool) -> list[tuple[str, Formation, str, int]]:
    """(label, formation, gains kind, seed).  Not slow: up to 40 agents; slow: up to 300."""
    out = []
    if not big:
        for n in (3, 5, 8, 12, 20, 30, 40):
            for seed in range(16):
                for kind in ("mixed", "distance", "bearing"):
                    f = fam.random_geometric(
                        n, seed, kind=kind, reciprocal=(0.1, 0.3, 0.6)[seed % 3]
                    )
                    out.append((f.name, f, "random" if seed % 2 else "ones", seed))
        for geo in fam.GEOMETRIES:
            for seed in range(14):
                n = 6 + 3 * seed
                f = fam.merge_cases(n, seed, geometry=geo)
                out.append((f.name, f, "ones" if seed % 2 else "random", seed))
        for kind in ("distance", "bearing", "mixed"):
            for seed in range(10):
                f = fam.henneberg2(5 + 3 * seed, seed, kind=kind)
                out.append((f.name, f, "random", seed))
        for seed in range(34):
            f = fam.unilateral_chain(10 + 2 * seed, seed)
            out.append((f.name, f, "ones", seed))
    else:
        for n in (60, 120, 300):
            for seed in range(4 if n < 300 else 2):
                for kind in ("mixed", "distance", "bearing"):
                    f = fam.random_geometric(n, seed, kind=kind, reciprocal=0.3)
                    out.append((f.name, f, "random", seed))
        for geo in fam.GEOMETRIES:
            for n in (80, 200, 300):
                f = fam.merge_cases(n, n, geometry=geo)
                out.append((f.name, f, "random" if n != 200 else "ones", n))
        for kind in ("distance", "bearing"):
            for n in (60, 150):
                f = fam.henneberg2(n, 1, kind=kind)
                out.append((f.name, f, "random", 1))
        for n in (100, 150, 200, 250, 300):
            for seed in (1, 2):
                f = fam.unilateral_chain(n, seed)
                out.append((f.name, f, "ones" if seed == 1 else "random", seed))
    return out


def _check_block_stability(f: Formation, k: np.ndarray, n_modes: int = 0) -> dict[str, int]:
    """Compare block_stability with the dense reference; returns counters.  ``n_modes``:
    slow-mode descriptions to ask for (not compared; 0 skips their cost in most cases)."""
    p = f.sketch()
    ref = _ref(f, p, k)
    stats = {"compared": 0, "band": 0, "none": 0, "certs": 0, "stable": 0, "unstable": 0}
    bs = block_stability(f, p, k, n_modes=n_modes)
    comps, sinks = _sccs(f)
    cls = f.formation_class
    if bs is None:
        # documented fall-back: several sinks, or a pure class whose sink is one agent
        assert len(sinks) != 1 or (cls != "heterogeneous" and len(sinks[0]) == 1), f.name
        stats["none"] = 1
        bs = stability(f, p, k, structure="dense", n_modes=n_modes)
    else:
        assert len(bs.eigenvalues) == ref.A.shape[0], f.name
        # the blocks are exactly the strongly connected components, sink last
        assert sorted(map(sorted, bs.block_agents)) == sorted(map(sorted, comps)), f.name
        assert set(bs.block_agents[-1]) == sinks[0], f.name
    w = np.array(bs.eigenvalues)
    # exact invariant: the non-trivial eigenvalues sum to -sum(k)
    assert abs(w.sum().real - ref.trace) <= TRACE_RTOL * (len(w) + 1) * (
        ref.norm + abs(ref.trace)
    ), (
        f.name,
        w.sum(),
        ref.trace,
    )
    d = abs(bs.spectral_abscissa - ref.alpha)
    if d > ABSCISSA_RTOL * ref.norm:
        assert d <= ref.allowance(), (f.name, bs.spectral_abscissa, ref.alpha, ref.allowance())
    v = ref.verdict()
    if v is None:
        stats["band"] = 1
        return stats
    stats["compared"] = 1
    stats["stable" if v else "unstable"] = 1
    assert bs.stable == v, (f.name, bs.stable, ref.alpha, ref.norm)
    if v:
        assert bs.certified, (f.name, bs.reasons)
    if bs.certified and bs.evidence == "blocks":
        # every diagonal block's certificate, re-checked on the reference's own block
        tgt = p
        for agents, cert in zip(bs.block_agents, bs.block_certificates):
            c = np.array([2 * a + d for a in agents for d in (0, 1)])
            Jcc = ref.J[np.ix_(c, c)]
            if agents is bs.block_agents[-1]:
                TS = trivial_basis(tgt[list(agents)], cls)
                QS = np.linalg.qr(TS, mode="complete")[0][:, TS.shape[1] :]
                # the basis is verified, not trusted: orthonormal, orthogonal to the
                # reference's trivial motions of the sink
                assert np.allclose(QS.T @ QS, np.eye(QS.shape[1]), atol=1e-10)
                TR = _ref_trivial(tgt[list(agents)], cls)
                assert np.abs(QS.T @ TR).max() <= 1e-9 * np.abs(TR).max()
                Jcc = QS.T @ Jcc @ QS
            ok, why = _independent_check(Jcc, cert.P)
            assert ok, (f.name, len(agents), why)
            stats["certs"] += 1
    if bs.certified and bs.certificate is not None and bs.evidence == "dense":
        red = reduced_matrix(f, p, k)
        Q = red.Q
        assert np.allclose(Q.T @ Q, np.eye(Q.shape[1]), atol=1e-10)
        assert np.abs(Q.T @ ref.T).max() <= 1e-9 * np.abs(ref.T).max()
        ok, why = _independent_check(Q.T @ ref.J @ Q, bs.certificate.P)
        assert ok, (f.name, why)
        stats["certs"] += 1
    return stats


def _run_block_cases(cases) -> dict[str, int]:  # type: ignore[no-untyped-def]
    tot = {"cases": 0, "compared": 0, "band": 0, "none": 0, "certs": 0, "stable": 0, "unstable": 0}
    for i, (_label, f, how, seed) in enumerate(cases):
        k = _gains(f, how, seed)
        s = _check_block_stability(f, k, n_modes=3 if i % 10 == 0 else 0)
        tot["cases"] += 1
        for key, v in s.items():
            tot[key] += v
    return tot


def test_block_stability_matches_dense_spectrum():
    cases = _block_cases(big=False)
    tot = _run_block_cases(cases)
    assert tot["cases"] >= 480
    # the comparison is not vacuous: most cases decided, both verdicts, certificates checked
    assert tot["compared"] >= 0.8 * tot["cases"], tot
    assert tot["stable"] >= 100 and tot["unstable"] >= 100, tot
    assert tot["certs"] >= 100, tot


@pytest.mark.slow
def test_block_stability_matches_dense_spectrum_large():
    tot = _run_block_cases(_block_cases(big=True))
    assert tot["cases"] >= 60
    assert tot["compared"] >= 0.6 * tot["cases"], tot
    assert tot["stable"] >= 8 and tot["unstable"] >= 20, tot


def test_block_stability_sees_both_verdicts():
    # on merge formations with unit gains some are stable, some (special geometry) not
    verdicts = set()
    for geo in ("uniform", "special"):
        for seed in range(8):
            f = fam.merge_cases(10, seed, geometry=geo)
            ref = _ref(f, f.sketch(), np.ones(f.m))
            verdicts.add(ref.verdict())
    assert {True, False} <= verdicts


# ============================================================ 2. check's per-step verdicts
def _step_cases(big: bool):  # type: ignore[no-untyped-def]
    out = []
    if not big:
        for geo in fam.GEOMETRIES:
            for seed in range(12):
                f = fam.merge_cases(8 + 2 * seed, seed, geometry=geo)
                out.append((f, "ones" if seed % 2 == 0 else "random", seed))
        for seed in fam.SEEDS["unilateral_chain"]:
            f = fam.unilateral_chain(12 + 4 * seed, seed)
            out.append((f, "ones", seed))
    else:
        for geo in fam.GEOMETRIES:
            for seed in range(8, 20):
                f = fam.merge_cases(20 + 5 * (seed % 6), seed, geometry=geo)
                out.append((f, "random" if seed % 2 else "ones", seed))
        for geo in ("uniform", "clustered", "chain"):
            f = fam.merge_cases(150, 3, geometry=geo)
            out.append((f, "ones", 3))
        f = fam.unilateral_chain(200, 5)
        out.append((f, "ones", 5))
    return out


def _compare_steps(f, p, k, steps, mer, max_steps=None):  # type: ignore[no-untyped-def]
    stats = {"steps": 0, "compared": 0, "band": 0, "stable": 0, "unstable": 0}
    placed = _placed(mer)
    idx = range(len(steps))
    if max_steps is not None and len(steps) > max_steps:
        idx = sorted(set(np.linspace(0, len(steps) - 1, max_steps).round().astype(int)))
    for i in idx:
        s = steps[i]
        ref = _ref(f, p, k, placed[i])
        stats["steps"] += 1
        v = ref.verdict()
        if v is None:
            stats["band"] += 1
            continue
        stats["compared"] += 1
        stats["stable" if v else "unstable"] += 1
        assert s.certified == v, (f.name, i, s.certified, s.spectral_abscissa, ref.alpha, ref.norm)
        if v:
            d = abs(s.spectral_abscissa - ref.alpha)
            if d > ABSCISSA_RTOL * ref.norm:
                assert d <= ref.allowance(), (f.name, i, s.spectral_abscissa, ref.alpha)
    return stats


def _run_step_cases(cases, max_steps=None):  # type: ignore[no-untyped-def]
    tot = {"cases": 0, "steps": 0, "compared": 0, "band": 0, "stable": 0, "unstable": 0}
    for f, how, seed in cases:
        k = _gains(f, how, seed)
        p = f.sketch()
        mer = merge_order(f)
        assert mer.valid, f.name  # known by construction (families docstring)
        steps = certify_steps(f, p, mer, list(k))
        assert len(steps) == len(mer.steps)
        s = _compare_steps(f, p, k, steps, mer, max_steps)
        tot["cases"] += 1
        for key, v in s.items():
            tot[key] += v
    return tot


def test_certify_steps_matches_dense_spectrum_of_each_step():
    tot = _run_step_cases(_step_cases(big=False))
    assert tot["cases"] >= 75
    assert tot["stable"] >= 200 and tot["unstable"] >= 20, tot


@pytest.mark.slow
def test_certify_steps_matches_dense_spectrum_of_each_step_large():
    tot = _run_step_cases(_step_cases(big=True), max_steps=40)
    assert tot["cases"] >= 70
    assert tot["stable"] >= 300 and tot["unstable"] >= 20, tot


def _target_is_realization(f: Formation, p: np.ndarray) -> bool:
    for e in f.edges:
        z = p[e.head] - p[e.tail]
        r = float(np.linalg.norm(z))
        if e.kind == DISTANCE:
            if abs(r - e.distance) > 1e-6 * e.distance:
                return False
        elif np.linalg.norm(z / r - np.array(e.bearing)) > 1e-6:
            return False
    return True


#: check's final verdict disagreeing with the reference (none left; the one found is a
#: regression test below).
KNOWN_FINAL_BUGS: dict[tuple[str, str], str] = {}


def _check_pipeline(f: Formation, how: str, seed: int) -> dict[str, int]:
    k = _gains(f, how, seed)
    rep = check_formation(_with_gains(f, k))
    stats = {"steps": 0, "compared": 0, "band": 0, "stable": 0, "unstable": 0, "final": 0}
    if rep.shape is None or rep.shape.positions is None or not rep.step_stability:
        return stats
    p = rep.shape.positions
    # hetform's selected realization is the reference's input: verified, not trusted
    assert _target_is_realization(f, p), f.name
    s = _compare_steps(f, p, k, rep.step_stability, rep.merge)
    for key, v in s.items():
        stats[key] += v
    ref = _ref(f, p, k)
    v = ref.verdict()
    if rep.stability is not None and v is not None:
        stats["final"] = 1
        if (f.name, how) in KNOWN_FINAL_BUGS:
            return stats
        assert rep.stability.certified == v, (f.name, rep.stability.spectral_abscissa, ref.alpha)
    return stats


def test_check_formation_step_verdicts_match_dense_spectrum():
    tot = {"cases": 0, "steps": 0, "compared": 0, "band": 0, "stable": 0, "unstable": 0, "final": 0}
    for geo in ("uniform", "clustered", "chain", "special"):
        for seed in range(4):
            f = fam.merge_cases(7 + 2 * seed, seed + 20, geometry=geo)
            s = _check_pipeline(f, "ones" if seed % 2 else "random", seed)
            tot["cases"] += 1
            for key, v in s.items():
                tot[key] += v
    assert tot["final"] >= 10 and tot["stable"] >= 50, tot


@pytest.mark.slow
def test_check_formation_step_verdicts_match_dense_spectrum_more():
    tot = {"cases": 0, "steps": 0, "compared": 0, "band": 0, "stable": 0, "unstable": 0, "final": 0}
    for geo in fam.GEOMETRIES:
        for seed in range(6):
            f = fam.merge_cases(8 + 2 * seed, seed + 40, geometry=geo)
            s = _check_pipeline(f, "ones" if seed % 2 else "random", seed)
            tot["cases"] += 1
            for key, v in s.items():
                tot[key] += v
    for seed in range(2):
        s = _check_pipeline(fam.unilateral_chain(40 + 20 * seed, seed), "ones", seed)
        tot["cases"] += 1
        for key, v in s.items():
            tot[key] += v
    assert tot["final"] >= 20 and tot["stable"] >= 150, tot


# ============================================================ 3. exact stabilizing intervals
def _set_path(monkeypatch, path: str) -> None:
    """Force an interval method: ``schur`` (every eigendecomposition treated as
    ill-conditioned: the Schur form's crossings, as tests/synthesis/test_system.py forces it),
    ``modal`` (the eigendecomposition's crossings) or ``grid`` (the level set only).
    The paper's Lemma 4 (not compared here, and most of synthesize's time on small
    formations) is switched off."""
    monkeypatch.setattr(syn.settings, "PAPER_LIMIT", 0)
    if path == "grid":
        monkeypatch.setattr(syn.settings, "FAST_BLOCK", 10**9)
        return
    monkeypatch.setattr(syn.settings, "FAST_BLOCK", 8)  # sinks of more than 4 agents take the path
    if path == "schur":
        monkeypatch.setattr(syn.settings, "FAST_COND_LIMIT", 1.0)


def _member(ivs, k: float) -> bool:  # type: ignore[no-untyped-def]
    return any(iv.contains(k) for iv in ivs)


def _near_end(ivs, k: float) -> bool:  # type: ignore[no-untyped-def]
    return any(
        e is not None and abs(math.log(k / e)) < END_BAND for iv in ivs for e in (iv.low, iv.high)
    )


class _Pencil:
    """The reference ``A(k) = Q^T (J0 + k J1) Q`` of one merge step (dense, whole sub-formation)."""

    def __init__(self, f, p, gains, placed, new, weights):  # type: ignore[no-untyped-def]
        k0 = np.array(gains, float)
        k1 = np.zeros(f.m)
        for e, w in zip(new, weights):
            k0[e] = 0.0
            k1[e] = w
        sa = set(placed)
        inner = [i for i, e in enumerate(f.edges) if e.tail in sa and e.head in sa]
        cls = _cls(f.edges[i].kind for i in inner)
        Q = _ref_complement(p[placed], cls)
        self.A0 = Q.T @ _ref_jacobian(f, p, k0, placed) @ Q
        self.A1 = Q.T @ _ref_jacobian(f, p, k1, placed) @ Q

    def verdict(self, k: float) -> bool | None:
        A = self.A0 + k * self.A1
        a = float(np.linalg.eigvals(A).real.max())
        nrm = float(np.linalg.norm(A))
        if abs(a) <= BAND_RTOL * nrm:
            return None
        return a < 0


def _check_intervals(f: Formation, res, rng, grid_pts: int, bad: list) -> dict[str, int]:  # type: ignore[no-untyped-def]
    """Compare every step's intervals with the reference; disagreements go to ``bad``."""
    p = f.sketch()
    mer = merge_order(f)
    placed = _placed(mer)
    lo, hi = res.search_range
    stats = {"steps": 0, "points": 0, "ends": 0, "skipped": 0, "zero": 0}
    for st, agents in zip(res.steps, placed):
        if not st.free_edges or st.min_gain_status == "fixed":
            continue
        stats["steps"] += 1
        pen = _Pencil(f, p, res.gains, agents, st.free_edges, st.weights)
        ivs = st.stabilizing_intervals
        where = (f.name, st.index, st.method)
        npts = grid_pts if st.case != "unilateral" else 4
        ks = np.exp(rng.uniform(math.log(lo), math.log(hi), npts))
        ks = np.concatenate([ks, [lo * 1.0001, hi / 1.0001]])
        for iv in ivs:  # every interval's log-midpoint
            a, b = iv.low or lo, iv.high or hi
            ks = np.append(ks, math.sqrt(a * b))
        for kk in ks:
            if _near_end(ivs, kk):
                stats["skipped"] += 1
                continue
            v = pen.verdict(float(kk))
            if v is None:
                stats["skipped"] += 1
                continue
            stats["points"] += 1
            if _member(ivs, kk) != v:
                bad.append((*where, "grid", float(kk), v, ivs))
                break
        for iv in ivs:
            for e in (iv.low, iv.high):
                if e is None or not lo < e < hi:
                    continue
                below = pen.verdict(e * (1 - END_BAND))
                above = pen.verdict(e * (1 + END_BAND))
                if below is None or above is None:
                    continue
                stats["ends"] += 1
                if below == above:
                    bad.append((*where, "end", e, below, ivs))
        if st.min_gain_status == "zero":  # stable for every k in (0, lo): sampled below
            for kk in (lo / 10, lo / 1000):
                v = pen.verdict(kk)
                if v is not None:
                    stats["zero"] += 1
                    if not v:
                        bad.append((*where, "zero", kk, v, ivs))
    return stats


def _interval_cases(big: bool):  # type: ignore[no-untyped-def]
    out = []
    geos = ("uniform", "clustered", "chain", "wide-scale")
    if not big:
        for geo in geos:
            for seed in range(3):
                out.append((fam.merge_cases(14 + 4 * seed, seed + 100, geometry=geo), seed))
    else:
        for geo in (*geos, "near-collinear"):
            for seed in range(10):
                out.append((fam.merge_cases(16 + 2 * seed, seed + 200, geometry=geo), seed))
    return out


#: Disagreements found by these comparisons (none left; those found are regression tests below):
#: (formation name, step, spec gains) -> the bug.  Left out of the loops (and counted).
KNOWN_INTERVAL_BUGS: dict[tuple[str, int, bool], str] = {}


def _run_interval_cases(monkeypatch, path: str, cases, with_spec_gains: bool, grid_pts: int):  # type: ignore[no-untyped-def]
    _set_path(monkeypatch, path)
    tot = {"cases": 0, "steps": 0, "points": 0, "ends": 0, "skipped": 0, "zero": 0, "known": 0}
    methods: dict[str, int] = {}
    bad: list = []
    for f, seed in cases:
        g = _with_gains(f, _gains(f, "random", seed)) if with_spec_gains else f
        res = synthesize(g, g.sketch(), merge_order(g), margins=False)
        found: list = []
        s = _check_intervals(g, res, np.random.default_rng([seed, f.n, 5]), grid_pts, found)
        for b in found:
            if (b[0], b[1], with_spec_gains) in KNOWN_INTERVAL_BUGS:
                tot["known"] += 1
            else:
                bad.append(b)
        for st in res.steps:
            methods[st.method] = methods.get(st.method, 0) + 1
        tot["cases"] += 1
        for key, v in s.items():
            tot[key] += v
    assert not bad, bad
    return tot, methods


_PATH_METHOD = {"schur": "crossings-schur", "modal": "crossings", "grid": "level-set"}


@pytest.mark.parametrize("path", ["schur", "modal", "grid"])
def test_stabilizing_intervals_match_dense_gain_grid(monkeypatch, path):
    tot, methods = _run_interval_cases(
        monkeypatch, path, _interval_cases(big=False), with_spec_gains=(path != "grid"), grid_pts=9
    )
    assert methods.get(_PATH_METHOD[path], 0) >= 10, methods
    assert tot["points"] >= 200, tot


@pytest.mark.slow
@pytest.mark.parametrize("path", ["schur", "modal"])
@pytest.mark.parametrize("spec_gains", [False, True])
def test_stabilizing_intervals_match_dense_gain_grid_large(monkeypatch, path, spec_gains):
    tot, methods = _run_interval_cases(
        monkeypatch, path, _interval_cases(big=True), with_spec_gains=spec_gains, grid_pts=15
    )
    assert methods.get(_PATH_METHOD[path], 0) >= 50, methods
    assert tot["points"] >= 1000, tot


# ============================================================ 4. Lyapunov certificates
def _random_hurwitz(rng, n: int, nonnormal: float) -> np.ndarray:  # type: ignore[no-untyped-def]
    D = -np.diag(rng.uniform(0.05, 3.0, n))
    N = np.triu(rng.normal(size=(n, n)), 1) * nonnormal / math.sqrt(n)
    S = np.eye(n) + 0.3 * rng.normal(size=(n, n)) / math.sqrt(n)
    return S @ (D + N) @ np.linalg.inv(S)


@pytest.mark.parametrize("seed", range(20))
def test_lyapunov_certificate_rechecked_independently(seed):
    rng = np.random.default_rng(seed)
    for n in (2, 5, 17, 60):
        for nonnormal in (0.0, 0.5, 2.0):
            A = _random_hurwitz(rng, n, nonnormal)
            alpha = float(np.linalg.eigvals(A).real.max())
            cert = lyapunov_certificate(A)
            mine, why = _independent_check(A, cert.P)
            if cert.valid:
                assert mine, (n, nonnormal, why)
                # the certified rate never exceeds the true one
                assert cert.margin <= -alpha * (1 + 1e-8) + 1e-12
            elif mine:
                # hetform may refuse a certificate that passes this (looser) check only
                # when it is within 100x of hetform's own margins (docs/theory.md sec. 6)
                Ps = 0.5 * (cert.P + cert.P.T)
                eP = np.linalg.eigvalsh(Ps)
                lmax = float(np.linalg.eigvalsh(A.T @ Ps + Ps @ A)[-1])
                clean = eP[0] > 1e-10 * eP[-1] and lmax < -1e-8 * 2 * np.linalg.norm(A, 2) * eP[-1]
                assert not clean, (n, nonnormal, cert.check.reasons)
            # an unstable matrix never gets a valid certificate
            B = A + (-alpha + rng.uniform(0.05, 0.5)) * np.eye(n)
            if float(np.linalg.eigvals(B).real.max()) > 0.01:
                assert not lyapunov_certificate(B).valid
                assert not _independent_check(B, cert.P)[0]


@pytest.mark.parametrize("seed", range(10))
def test_eigenvector_certificate_rechecked_independently(seed):
    rng = np.random.default_rng(seed + 100)
    valid = 0
    for n in (4, 30, 120):
        A = _random_hurwitz(rng, n, 0.5)
        lam, V = np.linalg.eig(A)
        cert = eigenvector_certificate(A, lam, V)
        if cert.valid:
            valid += 1
            ok, why = _independent_check(A, cert.P)
            assert ok, (n, why)
        # and never for an unstable matrix
        B = A + (0.05 - float(lam.real.max())) * np.eye(n)
        lb, VB = np.linalg.eig(B)
        assert not eigenvector_certificate(B, lb, VB).valid
    assert valid >= 2


def test_stability_certificates_of_family_formations_rechecked():
    n_checked = 0
    cases = [
        fam.merge_cases(5 + 2 * s, s + 300, geometry=g)
        for g in fam.GEOMETRIES[:4]
        for s in range(6)
    ]
    cases += [fam.unilateral_chain(8 + 4 * s, s + 300) for s in range(16)]
    for seed, f in enumerate(cases):
        p = f.sketch()
        k = _gains(f, "random", seed)
        s = stability(f, p, k, structure="dense")
        ref = _ref(f, p, k)
        if not s.certified:
            assert ref.verdict() is not True, (f.name, s.reasons)
            continue
        red = reduced_matrix(f, p, k)  # its basis is verified, not trusted
        assert np.allclose(red.Q.T @ red.Q, np.eye(red.Q.shape[1]), atol=1e-10)
        assert np.abs(red.Q.T @ ref.T).max() <= 1e-9 * np.abs(ref.T).max()
        ok, why = _independent_check(red.Q.T @ ref.J @ red.Q, s.certificate.P)
        assert ok, (f.name, why)
        n_checked += 1
    assert n_checked >= 20


# ====================================== regressions: bugs these comparisons found (fixed)
def _end_bug_margin(c: float, slope: float):  # type: ignore[no-untyped-def]
    """A criterion shaped like :meth:`hetform.synthesis.system.StepSystem.margin`'s: the exact
    abscissa ``1e-3 ln(c / k)`` crosses 0 at ``c`` and stays negative above it, while the
    classifying margin adds a threshold growing with ``k`` (as ``stability_margin(A0 + k A1)`` does),
    so the stable set is ``(c, K)`` with ``K`` set by the threshold, not by a crossing."""

    def exact(k: float) -> float:
        return 1e-3 * math.log(c / k)

    def both(k: float) -> tuple[float, float]:
        return exact(k) + slope * k, exact(k)

    return syn.Criterion(both, has_exact=True)


def test_level_set_keeps_an_interval_whose_high_end_is_the_threshold():
    # was a bug: when an interval's high end is set by the stability threshold (no exact
    # crossing near it), _end took the exact margin's root within six points, i.e. the
    # interval's own low end; with the 7-point coarse grid that collapsed (c, K) to (c, c),
    # dropped as a touch.  The exact root is now looked for only between neighbouring flips.
    import scipy.optimize

    c, slope = 0.0214, 2e-5
    f = _end_bug_margin(c, slope)
    K = scipy.optimize.brentq(f, 1.0, 1e3)  # the reference high end: f(K) = 0
    # the exact crossing candidate, off the root by rounding as an algebraic candidate is
    out = syn.level_set(f, 1e-3, 1e3, [c * (1 + 1e-10)], grid=syn.settings.COARSE_GRID)
    assert len(out) == 1, out  # hetform returns () here
    assert out[0].low == pytest.approx(c, rel=END_BAND)
    assert out[0].high == pytest.approx(K, rel=END_BAND)


def test_level_set_end_bug_needs_the_coarse_grid():
    # the same margin with the full 31-point grid: more than six points between the ends,
    # and the set is found (the reference is right: the bug above was hetform's)
    import scipy.optimize

    c, slope = 0.0214, 2e-5
    f = _end_bug_margin(c, slope)
    K = scipy.optimize.brentq(f, 1.0, 1e3)
    out = syn.level_set(f, 1e-3, 1e3, [c * (1 + 1e-10)], grid=syn.settings.GRID_POINTS)
    assert len(out) == 1 and out[0].low == pytest.approx(c, rel=END_BAND)
    assert out[0].high == pytest.approx(K, rel=END_BAND)


def _step_pencil(f: Formation, res, step: int) -> tuple[_Pencil, object]:  # type: ignore[no-untyped-def]
    st = res.steps[step]
    placed = _placed(merge_order(f))[step]
    return _Pencil(f, f.sketch(), res.gains, placed, st.free_edges, st.weights), st


def test_synthesis_step_stable_at_its_spec_gain_has_an_interval():
    # was a bug (the level_set/_end one above): synthesize reported no stabilizing gain for a
    # step stable from k = 0.0214 on and certified at its own spec gain 0.153
    f = fam.merge_cases(16, 200, geometry="uniform")
    g = _with_gains(f, _gains(f, "random", 0))
    res = synthesize(g, g.sketch(), merge_order(g), margins=False)
    pen, st = _step_pencil(g, res, 14)
    assert st.case == "interconnection-coleader"
    k0 = g.edges[st.edges[0]].gain
    # the reference: stable at the spec gain and on a whole range around it
    # (above k ~ 10 the reference abscissa is inside its undecided band: not asserted there)
    assert all(pen.verdict(k) for k in (0.05, k0, 1.0, 3.0))
    assert any(iv.contains(k0) for iv in st.stabilizing_intervals), st.stabilizing_intervals


def test_modal_path_does_not_call_an_unstable_gain_stabilizing(monkeypatch):
    _set_path(monkeypatch, "modal")
    f = fam.merge_cases(28, 206, geometry="near-collinear")
    g = _with_gains(f, _gains(f, "random", 6))
    res = synthesize(g, g.sketch(), merge_order(g), margins=False)
    pen, st = _step_pencil(g, res, 5)
    # was a bug: the modal sweep missed a complex pair's crossing and returned (0, 0.2448);
    # its classification is now re-checked by dense eigenvalues per segment (as the Schur
    # path's), which rejects it here, and the level set decides
    assert st.method == "level-set"
    for k in (0.001, 0.01, 0.05):
        assert pen.verdict(k) is False  # the reference: unstable, far outside the band
        assert not any(iv.contains(k) for iv in st.stabilizing_intervals), (
            k,
            st.stabilizing_intervals,
        )


def test_check_final_verdict_agrees_with_its_last_merge_step():
    # was a bug: the dense Lyapunov certificate of a stable, strongly non-normal formation
    # failed its re-check; stability(structure='auto') now falls back to the blocks' own
    f = fam.merge_cases(14, 43, geometry="clustered")
    k = np.ones(f.m)
    assert _ref(f, f.sketch(), k).verdict() is True  # the reference: stable
    rep = check_formation(_with_gains(f, k))
    assert rep.step_stability[-1].certified  # the final formation as the last merge step
    assert stability(f, rep.shape.positions, k, structure="blocks").certified
    assert rep.stability.certified, rep.stability.reasons


@pytest.mark.slow
def test_unilateral_chain_of_300_agents_is_certified():
    # was a bug: the dense Lyapunov certificate of a stable, strongly non-normal formation
    # failed its re-check; stability(structure='auto') now falls back to the blocks' own
    f = fam.unilateral_chain(300, 1)
    p, k = f.sketch(), np.ones(f.m)
    assert _ref(f, p, k).verdict() is True
    assert stability(f, p, k, structure="blocks").certified
    assert stability(f, p, k).certified
