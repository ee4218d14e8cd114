"""hetform's fast paths against obviously-correct slow references, on tests/families.py.

References used here, none of them hetform code:

* generic rank = numerical rank of the rigidity matrix (built here, :func:`_rmatrix`, from the
  definition in docs/theory.md 0.2) at random Gaussian positions, by a dense numpy SVD;
* rank at a shape = numerical rank of that matrix at the shape, dense SVD;
* extreme singular values = dense ``numpy.linalg.svd``.

Rank tolerance.  A singular value ``s`` counts iff ``s > RANK_RTOL * s_max`` with
``RANK_RTOL = 1e-9`` (the relative tolerance hetform documents for its verdict).  The
reference is only *asserted* when no singular value lies in the window
``(AMBIG_LO, AMBIG_HI) * s_max = (1e-12, 1e-6) * s_max``: a structural zero of a
matrix with unit rows is ``O(eps * sqrt(m)) * s_max`` (about 1e-14 for m <= 1000),
three orders below the window, and a value above it is three orders above the
tolerance, so neither the reference nor a backward-stable fast path can flip the count
by rounding.  Cases in the window are skipped (counted in the skip reason), never
asserted on.

Known answers by construction (tests/families.py docstrings) are asserted too: they are
derived from the constructions, not copied from hetform's output.
"""

from __future__ import annotations

import functools
import math
from dataclasses import replace

import numpy as np
import pytest

from hetform.analyses.check import check_formation
from hetform.core.model import DISTANCE, required_rank
from hetform.geometry.pebble import generic_rigidity, prefix_ranks
from hetform.geometry.rigidity import (
    construction_rank,
    infinitesimal_rigidity,
    sparse_singular_values,
)
from hetform.geometry.structure import merge_order
from hetform.render.json import file_report_dict
from tests.families import (
    GEOMETRIES,
    SEEDS,
    henneberg2,
    merge_cases,
    random_geometric,
    transform,
    unilateral_chain,
)

RANK_RTOL = 1e-9
AMBIG_LO, AMBIG_HI = 1e-12, 1e-6
#: relative agreement of ARPACK estimates with dense singular values.  hetform re-checks its
#: smallest estimate to SPARSE_SV_RTOL = 1e-6 (|R y| / |y| against the value); the dense values
#: compared with are accurate to eps * s_max / s, at most 1e-10 relative for s >= 1e-6 s_max.
SV_RTOL = 1e-6


@pytest.fixture(autouse=True, scope="module")
def _one_blas_thread():
    """The dense references on one BLAS thread: the machine's cores are shared."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        yield


# --------------------------------------------------------------------------- references
def _rmatrix(f, p):
    """Rigidity matrix from the definition: distance row (-g, g), bearing row (-Jg, Jg)."""
    R = np.zeros((f.m, 2 * f.n))
    for k, e in enumerate(f.edges):
        z = p[e.head] - p[e.tail]
        g = z / math.hypot(z[0], z[1])
        v = g if e.kind == DISTANCE else np.array([-g[1], g[0]])
        R[k, 2 * e.tail : 2 * e.tail + 2] = -v
        R[k, 2 * e.head : 2 * e.head + 2] = v
    return R


def _svals(R):
    if R.size == 0:
        return np.zeros(0)
    return np.linalg.svd(R, compute_uv=False)


def _rank(s):
    """(rank, determinate) for singular values ``s``: see the module docstring."""
    if s.size == 0 or s[0] == 0:
        return 0, True
    r = s / s[0]
    ambiguous = bool(np.any((r > AMBIG_LO) & (r < AMBIG_HI)))
    return int(np.sum(r > RANK_RTOL)), not ambiguous


PRIME = 2_147_483_647  # 2^31 - 1: products of two residues fit in int64


def _int_matrix(f, p):
    """The rigidity matrix with rows scaled by |z| (same rank): integer for integer ``p``."""
    R = np.zeros((f.m, 2 * f.n), dtype=np.int64)
    for k, e in enumerate(f.edges):
        z = p[e.head] - p[e.tail]
        v = z if e.kind == DISTANCE else np.array([-z[1], z[0]])
        R[k, 2 * e.tail : 2 * e.tail + 2] = -v
        R[k, 2 * e.head : 2 * e.head + 2] = v
    return R


def _rank_mod_p(A):
    """Exact rank of an integer matrix modulo PRIME (row echelon form)."""
    A = np.array(A, dtype=np.int64) % PRIME
    rank = 0
    for c in range(A.shape[1]):
        if rank == A.shape[0]:
            break
        nz = np.flatnonzero(A[rank:, c]) + rank
        if nz.size == 0:
            continue
        r = nz[0]
        if r != rank:
            A[[rank, r]] = A[[r, rank]]
        A[rank] = A[rank] * pow(int(A[rank, c]), PRIME - 2, PRIME) % PRIME
        below = np.flatnonzero(A[rank + 1 :, c]) + rank + 1
        if below.size:
            A[below] = (A[below] - (A[below, c, None] * A[rank]) % PRIME) % PRIME
        rank += 1
    return rank


def _generic_rank_ref(f, seed=0):
    """Generic rank of ``f``'s graph, from two lower bounds that are each certain or exact.

    * Dense SVD at 2 random Gaussian position draws: the number of singular values above
      ``AMBIG_LO * s_max`` (1e-12) is a *certain* lower bound of the rank at that draw (rounding
      moves a singular value by ``O(eps sqrt(m)) s_max`` ~ 1e-14 s_max), hence of the generic
      rank.  A tolerance cannot give an upper bound: long chains of 0-extensions are
      exponentially ill-conditioned at any positions (values below 1e-12 s_max that are not
      zero), so when the SVD bound is below ``min(m, 2n - t)`` (t trivial motions, always in
      the kernel) the rank is decided by
    * the exact rank modulo the prime 2^31 - 1 of the matrix with rows scaled by |z| (same
      rank, integer entries) at random integer positions in [-1e6, 1e6]^2: a lower bound of the
      rank over Q there, which equals the generic rank unless the draw hits a polynomial's zero
      set (Schwartz-Zippel: probability < 2 min(m, 2n) / 1e6 + min(m, 2n) / 2^31 per draw).
    The maximum of the bounds is returned: equal to the generic rank with high probability,
    never above it.
    """
    rng = np.random.default_rng([seed, f.n, f.m, 7])
    top = min(f.m, f.required_rank)
    best = 0
    for _ in range(2):
        s = _svals(_rmatrix(f, rng.normal(size=(f.n, 2))))
        if s.size:
            best = max(best, int(np.sum(s > AMBIG_LO * s[0])))
    if best < top:
        for _ in range(3):
            p = rng.integers(-1_000_000, 1_000_001, size=(f.n, 2))
            if all(np.any(p[e.tail] != p[e.head]) for e in f.edges):
                best = max(best, _rank_mod_p(_int_matrix(f, p)))
                break
    return best


def _edges_rank_ref(f, edge_idx, seed=1):
    sub = replace(f, edges=tuple(f.edges[k] for k in edge_idx), merge=None)
    return _generic_rank_ref(sub, seed)


def test_reference_rank_mod_p_is_exact():
    # the exact reference against numpy's rank on small integer matrices of known rank r
    rng = np.random.default_rng(5)
    for _ in range(100):
        m, n = (int(x) for x in rng.integers(1, 12, 2))
        r = int(rng.integers(0, min(m, n) + 1))
        A = rng.integers(-9, 10, (m, r)) @ rng.integers(-9, 10, (r, n))
        assert _rank_mod_p(A) == np.linalg.matrix_rank(A)


# --------------------------------------------------------------------------- cases
FAMILIES = ("random_geometric", "merge_cases", "henneberg2", "unilateral_chain")
KINDS = ("mixed", "distance", "bearing")


@functools.lru_cache(maxsize=256)
def build(family, n, seed, opt):
    if family == "random_geometric":
        kind, density = opt.split(":")
        return random_geometric(n, seed, kind=kind, density=float(density))
    if family == "merge_cases":
        return merge_cases(n, seed, geometry=opt)
    if family == "henneberg2":
        return henneberg2(n, seed, kind=opt)
    if family == "unilateral_chain":
        return unilateral_chain(n, seed)
    raise ValueError(family)


def _cases(count, nmax, seed, families=FAMILIES):
    """``count`` (family, n, seed, option) tuples, n log-uniform in [3, nmax]."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(count):
        fam = families[k % len(families)]
        n = int(round(math.exp(rng.uniform(math.log(3), math.log(nmax)))))
        s = int(rng.integers(1_000_000))
        if fam == "random_geometric":
            opt = f"{KINDS[int(rng.integers(3))]}:{rng.choice([2.2, 3.0, 3.5, 4.5])}"
        elif fam == "merge_cases":
            opt = GEOMETRIES[int(rng.integers(len(GEOMETRIES)))]
        elif fam == "henneberg2":
            opt = KINDS[int(rng.integers(3))]
        else:
            opt = ""
        out.append((fam, n, s, opt))
    return out


def _params(cases, slow):
    marks = [pytest.mark.slow] if slow else []
    return [pytest.param(c, id="-".join(str(x) for x in c), marks=marks) for c in cases]


def _both(fast, slow, nfast, nslow, seed, families=FAMILIES):
    return _params(_cases(fast, nfast, seed, families), False) + _params(
        _cases(slow, nslow, seed + 1, families), True
    )


def _order(f):
    """A construction order when the formation has a merge order of single agents."""
    if f.merge is None:
        return None
    return [v for step in f.merge for v in step]


# --------------------------------------------------------------------------- (a) sanity
@pytest.mark.parametrize("seed", SEEDS["merge_cases"])
@pytest.mark.parametrize("geometry", GEOMETRIES)
def test_merge_cases_known_by_construction(geometry, seed):
    n = 12 + 3 * seed
    f = merge_cases(n, seed, geometry=geometry)
    assert f.n == n and f.m == 2 * n - 2 and f.formation_class == "heterogeneous"
    assert max(f.out_degree()) <= 2
    assert len(f.merge) == n - 1 and sorted(v for s in f.merge for v in s) == list(range(n))
    ref = _generic_rank_ref(f)
    assert ref == 2 * n - 2  # 0-extensions of a rigid core: generically minimally rigid
    s = _svals(_rmatrix(f, f.sketch()))
    if geometry == "special" and f.design["special_steps"]:
        # exact special positions: every special step loses one rank (to rounding, 1e-16)
        assert s[-1] / s[0] < AMBIG_LO


@pytest.mark.parametrize("seed", SEEDS["henneberg2"])
@pytest.mark.parametrize("kind", KINDS)
def test_henneberg2_known_by_construction(kind, seed):
    n = 5 + 4 * seed
    f = henneberg2(n, seed, kind=kind)
    assert f.n == n and f.m == 2 * n - 3 and max(f.out_degree()) <= 2
    ref = _generic_rank_ref(f)
    assert ref == 2 * n - 3  # Laman: independent in every class
    assert generic_rigidity(f).rigid == (kind != "mixed")


@pytest.mark.parametrize("seed", SEEDS["random_geometric"])
def test_random_geometric_sizes(seed):
    for kind in KINDS:
        n = 4 + 5 * seed
        f = random_geometric(n, seed, kind=kind)
        assert f.n == n and n <= f.m <= n * (n - 1)
        pairs = [(e.tail, e.head) for e in f.edges]
        assert len(set(pairs)) == len(pairs) and all(a != b for a, b in pairs)
        if kind != "mixed":
            assert {a.sensing for a in f.agents} == {kind}


def test_random_geometric_mixture_of_verdicts():
    # the family is meant to contain rigid, non-rigid and redundant formations
    res = [
        (_generic_rank_ref(f), f.required_rank, f.m)
        for s in SEEDS["random_geometric"]
        for f in [random_geometric(25, s, kind=KINDS[s % 3])]
    ]
    assert any(r == q for r, q, _ in res) and any(r < q for r, q, _ in res)
    assert any(m > r for r, _, m in res)


@pytest.mark.parametrize("seed", SEEDS["unilateral_chain"])
def test_unilateral_chain_known_by_construction(seed):
    n = 40 + 20 * seed
    f = unilateral_chain(n, seed)
    assert f.m == 2 * n - 2 and max(f.out_degree()) == 2 and f.out_degree()[:2] == [1, 1]
    assert all(e.gain == 1.0 for e in f.edges)
    p = f.sketch()
    for v in range(2, n):
        a, b = (e.head for e in f.edges[2 * v - 2 : 2 * v])
        assert v - 30 <= a < v and v - 30 <= b < v and a != b
        u, w = p[a] - p[v], p[b] - p[v]
        assert abs(u[0] * w[1] - u[1] * w[0]) / (np.hypot(*u) * np.hypot(*w)) > 0.3
    s = _svals(_rmatrix(f, p))
    rk, _ = _rank(s)
    assert rk == 2 * n - 2


def test_unilateral_chain_is_linear_time():
    import time

    t = time.perf_counter()
    f = unilateral_chain(50_000, 0)
    assert f.n == 50_000 and f.m == 99_998
    assert time.perf_counter() - t < 20.0  # about 1 s measured; generous for a shared machine


def test_transform_rederives_constraints():
    f = merge_cases(9, 3, geometry="uniform")
    perm = list(np.random.default_rng(0).permutation(9))
    g = transform(f, angle=0.7, scale=3.0, shift=(1.0, -2.0), perm=perm)
    ids = {a.id: k for k, a in enumerate(g.agents)}
    c, s = math.cos(0.7), math.sin(0.7)
    for e, h in zip(f.edges, g.edges, strict=True):
        assert (g.ids[h.tail], g.ids[h.head]) == (f.ids[e.tail], f.ids[e.head])
        if e.kind == DISTANCE:
            assert h.distance == pytest.approx(3.0 * e.distance, rel=1e-12)
        else:
            bx, by = e.bearing
            assert h.bearing == pytest.approx((c * bx - s * by, s * bx + c * by), abs=1e-12)
    assert [[g.ids[v] for v in st] for st in g.merge] == [[f.ids[v] for v in st] for st in f.merge]
    assert ids == {g.ids[k]: k for k in range(9)}


# --------------------------------------------------------------------------- (a) invariance
def _verdicts(f, stability=False):
    rep = check_formation(f, stability=stability)
    d = file_report_dict(rep)
    r, p = d["rigidity"], d["persistence"]
    return {
        "status": d["status"],
        "generically_rigid": r["generically_rigid"],
        "infinitesimally_rigid": r["infinitesimally_rigid"],
        "rank": r["rank"],
        "generic_rank": r["generic_rank"],
        "persistent": p["persistent"],
        "structure": p["structure"],
        "leaders": sorted(p["leaders"]),
        "errors": sorted({x["rule"] for x in d["findings"] if x["severity"] == "error"}),
        "stability": None if "stability" not in d else d["stability"]["certified"],
    }


INVARIANCE = [
    ("random_geometric", 9, 0, "mixed:3.0"),
    ("random_geometric", 14, 1, "distance:3.0"),
    ("random_geometric", 12, 2, "bearing:3.5"),
    ("random_geometric", 20, 5, "mixed:2.2"),
    ("henneberg2", 8, 0, "distance"),
    ("henneberg2", 9, 1, "bearing"),
    ("henneberg2", 10, 2, "mixed"),
    ("unilateral_chain", 15, 0, ""),
    ("unilateral_chain", 40, 1, ""),
] + [("merge_cases", 10 + s, s, g) for g in GEOMETRIES for s in (0, 1)]


@pytest.mark.parametrize("case", INVARIANCE, ids=lambda c: "-".join(map(str, c)))
def test_verdicts_invariant_under_similarity_and_relabelling(case):
    f = build(*case)
    base = _verdicts(f)
    rng = np.random.default_rng([case[1], case[2], 99])
    for _ in range(2):
        scale = 10.0 ** rng.uniform(-3, 3)
        g = transform(
            f,
            angle=rng.uniform(0, 2 * math.pi),
            scale=scale,
            shift=tuple(rng.uniform(-100, 100, 2) * scale),
            perm=list(rng.permutation(f.n)),
        )
        assert _verdicts(g) == base, (scale,)


def test_verdicts_invariant_with_stability():
    f = unilateral_chain(10, 2)
    base = _verdicts(f, stability=True)
    assert base["stability"] is True  # unilateral steps are stable at any positive gains
    g = transform(f, angle=2.0, scale=0.01, shift=(3.0, 4.0), perm=list(range(9, -1, -1)))
    assert _verdicts(g, stability=True) == base


# --------------------------------------------------------------------------- (b) generic rank
@pytest.mark.parametrize("case", _both(100, 400, 40, 300, 1))
def test_generic_rigidity_vs_rank_at_random_positions(case):
    f = build(*case)
    ref = _generic_rank_ref(f)
    for g in (f, replace(f, merge=None)):  # merge certificate / peel / global game
        gr = generic_rigidity(g)
        assert gr.rank == ref
        assert gr.rank <= gr.required_rank == required_rank(f.n, f.formation_class)
        assert gr.rigid == (ref == f.required_rank)
        assert len(gr.independent) == gr.rank and len(gr.redundant) == f.m - gr.rank
    # the greedy basis is really independent (at random positions)
    if f.m > gr.rank:
        assert _edges_rank_ref(f, gr.independent) == gr.rank


# --------------------------------------------------------------------------- (b) rank at shape
def _assert_rank_at(f, p, got_rank, what):
    rk, ok = _rank(_svals(_rmatrix(f, p)))
    assert got_rank <= f.required_rank, what
    if ok:
        assert got_rank == rk, what
    return ok


@pytest.mark.parametrize("case", _both(80, 280, 40, 300, 11))
def test_rank_at_sketch_vs_dense_svd(case):
    f = build(*case)
    p = f.sketch()
    gen = generic_rigidity(f)
    inf = infinitesimal_rigidity(f, p, method="svd", generic=gen)
    ok = _assert_rank_at(f, p, inf.rank, "svd")
    order = _order(f)
    if order is not None:
        cr = construction_rank(f, p, order)
        assert cr.rank <= f.required_rank  # the trivial motions are always in the kernel
        # construction_rank is the exact-arithmetic rank by its per-block test, the dense one
        # a global numerical rank: a chain of well-conditioned blocks can have a singular value
        # below 1e-12 s_max that is not zero, so the construction may exceed a deficient dense
        # rank; it may never be below a determinate dense rank, nor differ from a full one
        rk, det = _rank(_svals(_rmatrix(f, p)))
        if det:
            assert cr.rank >= rk, "construction_rank below the dense rank"
            if rk == f.required_rank:
                assert cr.rank == rk
            if cr.min_block_ratio < AMBIG_LO:  # an exactly singular block: not rigid
                assert cr.rank < f.required_rank
        ic = infinitesimal_rigidity(f, p, method="construction", order=order, generic=gen)
        _assert_rank_at(f, p, ic.rank, "infinitesimal_rigidity(method='construction')")
        assert ic.rigid == (ic.rank == f.required_rank)
    if not ok:
        pytest.skip("a singular value at the sketch is in the ambiguity window")


@functools.lru_cache(maxsize=64)
def _check(case):
    return check_formation(build(*case), stability=False)


#: exact special positions (collinear / tangency steps, see merge_cases) and small continua
SPECIAL_CASES = [
    ("merge_cases", n, s, "special") for n, s in [(4, 0), (5, 1), (6, 2), (8, 3), (12, 4)]
]
CONTINUA = [("random_geometric", n, s, "bearing:2.2") for n, s in [(6, 0), (8, 1), (10, 2)]] + [
    ("random_geometric", n, s, "mixed:2.2") for n, s in [(6, 3), (9, 4)]
]

CHECK_CASES = _params(_cases(24, 30, 21) + SPECIAL_CASES + CONTINUA, False) + _params(
    _cases(30, 120, 22)
    + [
        ("merge_cases", n, s, g)
        for n, s, g in [
            (210, 1, "uniform"),
            (240, 2, "clustered"),
            (260, 3, "wide-scale"),
            (290, 4, "chain"),
            (230, 5, "near-collinear"),
            (250, 6, "special"),
        ]
    ]
    + [("unilateral_chain", n, s, "") for n, s in [(205, 1), (260, 2), (300, 3)]],
    True,
)


@pytest.mark.parametrize("case", CHECK_CASES)
def test_check_rank_vs_dense_svd(case):
    """The JSON's rank at the realized shape (dense below 200 agents, the construction above)
    against a dense SVD at the same positions and, the sketch being an exact realization, at
    the sketch."""
    rep = _check(case)
    f = rep.formation
    d = file_report_dict(rep)["rigidity"]
    assert d["rank"] <= d["required_rank"]
    # the sketch satisfies every constraint (they are derived from it): a consistent spec,
    # rigid or a continuum
    assert "shape-inconsistent" not in {x.rule for x in rep.findings}
    if rep.shape.positions is None:
        pytest.skip("no realization")
    if f.n <= 200:
        # a rank at the shape is computed whenever there is a shape (dense up to 200 agents),
        # rigid or not
        assert rep.infinitesimal is not None and d["infinitesimally_rigid"] is not None
    if rep.infinitesimal is None:
        pytest.skip("no rank at the shape")
    assert d["infinitesimally_rigid"] == (d["rank"] == d["required_rank"])
    ok = _assert_rank_at(f, rep.shape.positions, d["rank"], "check at realized positions")
    if d["generically_rigid"] and rep.shape.sketch_deviation is not None:
        if rep.shape.sketch_deviation < 1e-9:
            ok = _assert_rank_at(f, f.sketch(), d["rank"], "check vs the sketch") and ok
    if not ok:
        pytest.skip("a singular value is in the ambiguity window")


# Minimised disagreements of the construction path with the dense SVD at the sketch (the
# documented verdict: singular values against 1e-9 s_max; infinitesimal_rigidity says that
# with method="construction" "both methods give one verdict").  All are long thin chains
# (merge_cases geometry "chain"), whose every 2x2 block is fine but whose smallest singular
# value is exponentially small (printed below); the dense rank is determinate (nothing in
# the window (1e-12, 1e-6) s_max).
CONSTRUCTION_VS_DENSE = [
    (70, 36),  # was: rank 138/138 ('none': the sparse estimate declined), dense 137
    (90, 3),  # was: rank 177 ('sparse-overflow-bound', only "at least 1 short"), dense 176
    (60, 5),  # a chain on which both always agreed
]


@pytest.mark.parametrize("n_seed", CONSTRUCTION_VS_DENSE, ids=lambda c: f"chain-{c[0]}-{c[1]}")
def test_construction_verdict_vs_dense_on_chains(n_seed):
    n, seed = n_seed
    f = merge_cases(n, seed, geometry="chain")
    p = f.sketch()
    rk, det = _rank(_svals(_rmatrix(f, p)))
    assert det
    ic = infinitesimal_rigidity(f, p, method="construction", order=_order(f))
    assert ic.rank == rk


@pytest.mark.slow
def test_check_rank_on_long_chain():
    # was: 557/558 ('sparse-overflow-bound': "at least 1 short") where the dense rank is 555;
    # within SVD_FALLBACK_AGENTS the construction path now falls back to the dense SVD
    rep = check_formation(merge_cases(280, 4, geometry="chain"), stability=False)
    rk, det = _rank(_svals(_rmatrix(rep.formation, rep.shape.positions)))
    assert det and rep.infinitesimal.rank == rk


# --------------------------------------------------------------------------- (b) sparse SVs
@pytest.mark.parametrize(
    "case", _both(25, 100, 60, 300, 31, families=("merge_cases", "unilateral_chain"))
)
def test_sparse_singular_values_vs_dense(case):
    f = build(*case)
    p = f.sketch()
    s = _svals(_rmatrix(f, p))  # m = 2n - 2 values, all non-trivial
    rk, _ = _rank(s)
    if rk < f.required_rank or s[-1] / s[0] < AMBIG_HI:
        pytest.skip("not rigid at the sketch or too ill-conditioned for a 1e-6 comparison")
    est = sparse_singular_values(f, p, _order(f), k=3)
    if s[-1] / s[0] > 1e-4:
        assert est is not None  # a well-conditioned minimally rigid shape must be estimated
    if est is None:
        pytest.skip("ARPACK declined")
    assert est.sigma_max == pytest.approx(s[0], rel=SV_RTOL)
    k = len(est.smallest)
    np.testing.assert_allclose(est.smallest, s[-k:], rtol=SV_RTOL)
    assert est.softest @ est.softest == pytest.approx(1.0, rel=1e-12)
    assert np.linalg.norm(_rmatrix(f, p) @ est.softest) == pytest.approx(s[-1], rel=SV_RTOL)


# --------------------------------------------------------------------------- (b) merge prefixes
def _prefix_edges(f, steps):
    agents: set[int] = set()
    out = []
    for st in steps:
        agents |= set(st.agents)
        out.append(
            (
                sorted(agents),
                [k for k, e in enumerate(f.edges) if e.tail in agents and e.head in agents],
            )
        )
    return out


@pytest.mark.parametrize("case", _both(40, 110, 30, 120, 41))
def test_merge_order_certificate_vs_prefix_ranks(case):
    f = build(*case)
    mer = merge_order(f)
    if not mer.steps:
        pytest.skip("no merge order (given or derived)")
    prefixes = _prefix_edges(f, mer.steps)
    # hetform's incremental prefix ranks, with the edges ordered by the step that adds them
    seq = [k for st in mer.steps for k in st.edges]
    assert sorted(seq) == list(range(f.m))
    pr = prefix_ranks(f.n, [(f.edges[k].tail, f.edges[k].head, f.edges[k].kind) for k in seq])
    ends = np.cumsum([len(st.edges) for st in mer.steps]) - 1
    # reference on every prefix for small formations, else on up to 12 spread prefixes
    idx = (
        range(len(prefixes))
        if len(prefixes) <= 25
        else np.unique(np.linspace(0, len(prefixes) - 1, 12).astype(int))
    )
    for k in idx:
        agents, edges = prefixes[k]
        st = mer.steps[k]
        assert sorted(set(edges)) == sorted(seq[: ends[k] + 1])
        sub, _ = f.sub(agents)
        req = required_rank(len(agents), sub.formation_class)
        assert st.required_rank == req and st.rank <= req
        assert st.rank == pr[ends[k]] == generic_rigidity(sub).rank
        ref = _generic_rank_ref(sub, seed=k)
        assert st.rank == ref, k
        assert st.rigid == (ref == req), k
    if f.merge is not None:
        # merge_cases / unilateral_chain: every prefix is rigid by construction
        assert mer.valid and all(st.rigid for st in mer.steps)


# --------------------------------------------------------------------------- large chains
def _chain_abscissa(f):
    """Spectral abscissa of unilateral_chain's closed loop at gains 1, by construction.

    In the order of the merge steps the Jacobian is block lower triangular (docs/theory.md
    sec. 2, paper Prop. 3): the core gives -1 (along its edge) and -1 (across it); agent v
    with edges to a and b gives the eigenvalues of -(g_a g_a^T + g_b g_b^T) (distance) or
    -((I - g_a g_a^T) + (I - g_b g_b^T)) (bearing), both -(1 +- |g_a . g_b|).
    """
    p = f.sketch()
    worst = -1.0
    for v in range(2, f.n):
        a, b = (e.head for e in f.edges[2 * v - 2 : 2 * v])
        ga, gb = p[a] - p[v], p[b] - p[v]
        c = abs(ga @ gb) / (np.hypot(*ga) * np.hypot(*gb))
        worst = max(worst, -(1.0 - c))
    return worst


def test_unilateral_chain_stability_vs_construction():
    f = unilateral_chain(40, 5)
    d = file_report_dict(check_formation(f))
    assert d["stability"]["final_certified"] is True
    # eigenvalues of 2x2 blocks: rounding ~1e-15 absolute, compared to 1e-9
    assert d["stability"]["spectral_abscissa"] == pytest.approx(_chain_abscissa(f), abs=1e-9)


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
def test_check_large_unilateral_chain():
    """6,000 agents (the size where check crashed in dynamics.stability._l1_representative)."""
    f = unilateral_chain(6000, 2)
    d = file_report_dict(check_formation(f))
    r, per = d["rigidity"], d["persistence"]
    assert r["generically_rigid"] and r["minimal"] and r["required_rank"] == 2 * f.n - 2
    assert r["rank"] <= r["required_rank"]
    # every 2x2 block has |sin| > 0.3, but the smallest singular value decays exponentially
    # along the chain (dense: 6e-4 s_max at 100 agents, 2e-13 at 800): numerically either
    # verdict is defensible here, so only the bound is asserted
    assert per["persistent"] and per["structure"] == "two-coleaders"
    assert sorted(per["leaders"]) == ["A0", "A1"]
    assert d["stability"]["final_certified"] is True
    assert d["stability"]["spectral_abscissa"] == pytest.approx(_chain_abscissa(f), abs=1e-9)
