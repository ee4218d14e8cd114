"""Tests of hetform.dynamics: velocity field, analytic Jacobian, reduction, certificates.

Every verdict is checked through its evidence: Jacobians against finite
differences, reduced spectra against the full spectrum, Lyapunov matrices
re-checked here with plain numpy.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linear_sum_assignment

from hetform.core.errors import HetformWarning
from hetform.core.model import (
    BEARING_ONLY,
    DISTANCE_ONLY,
    HETEROGENEOUS,
    make_formation,
)
from hetform.dynamics import (
    check_certificate,
    jacobian,
    lyapunov_certificate,
    reduced_matrix,
    resolve_gains,
    stability,
    velocity,
)
from hetform.geometry.rigidity import trivial_motions
from hetform.render.json import document

CLASSES = [HETEROGENEOUS, DISTANCE_ONLY, BEARING_ONLY]

# Relative tolerance of central finite differences (step H * scale): truncation
# O(H^2) ~ 1e-12 and rounding O(eps / H) ~ 1e-10, so 1e-6 leaves a wide margin
# while a wrong factor or sign (error O(1)) cannot pass.
FD_RTOL = 1e-6
H = 1e-6
# Relative tolerance when matching two computed spectra (semisimple eigenvalues
# of moderately non-normal matrices).
SPEC_RTOL = 1e-7


# ------------------------------------------------------------------ builders
def _well_placed(rng, placed, a, b, lo=0.35):
    """A random point seeing ``placed[a]``, ``placed[b]`` at angles with |sin| >= lo."""
    while True:
        q = rng.uniform(-6, 6, size=2)
        u, v = placed[a] - q, placed[b] - q
        ru, rv = np.linalg.norm(u), np.linalg.norm(v)
        if min(ru, rv) < 1.0:
            continue
        if abs(u[0] * v[1] - u[1] * v[0]) / (ru * rv) >= lo:
            if all(np.linalg.norm(q - p) > 1.0 for p in placed):
                return q


def random_rigid(rng, n, cls=HETEROGENEOUS, *, drop_edge=False, extra_edges=0):
    """Random minimally rigid formation of class ``cls``, realized at its sketch.

    Core: heterogeneous A(distance)->B, B(bearing)->A; pure classes A->B only.
    Then every new agent gets two out-edges to distinct earlier agents (directed
    Henneberg vertex addition).  Constraints are derived from the positions, so
    the sketch is an equilibrium.  ``drop_edge`` removes one out-edge of the last
    agent (non-rigid); ``extra_edges`` adds random redundant edges (cycles).
    """
    if cls == HETEROGENEOUS:
        kinds = ["distance", "bearing"]
    elif cls == DISTANCE_ONLY:
        kinds = ["distance", "distance"]
    else:
        kinds = ["bearing", "bearing"]
    pos = [np.zeros(2), rng.uniform(2, 4) * np.array([np.cos(t := rng.uniform(0, 6.3)), np.sin(t)])]
    edges = [(0, 1)]
    if cls == HETEROGENEOUS:
        edges.append((1, 0))
    for c in range(2, n):
        a, b = rng.choice(c, size=2, replace=False)
        pos.append(_well_placed(rng, pos, a, b))
        if cls == HETEROGENEOUS:
            kinds.append(str(rng.choice(["distance", "bearing"])))
        else:
            kinds.append(kinds[0])
        edges += [(c, int(a)), (c, int(b))]
    if drop_edge:
        edges.pop()
    have = set(edges)
    tries = 0
    while extra_edges and tries < 1000:
        tries += 1
        i, j = (int(x) for x in rng.choice(n, size=2, replace=False))
        if (i, j) not in have:
            have.add((i, j))
            edges.append((i, j))
            extra_edges -= 1
    names = [f"a{i}" for i in range(n)]
    gains = rng.uniform(0.5, 3.0, size=len(edges))
    f = make_formation(
        [(names[i], kinds[i], tuple(pos[i])) for i in range(n)],
        [(names[i], names[j], None, float(k)) for (i, j), k in zip(edges, gains, strict=True)],
    )
    assert f.formation_class == cls
    return f


def fd_jacobian(f, p, gains, target):
    """Central finite differences of velocity() w.r.t. the flat positions."""
    x0 = np.asarray(p, float).ravel()
    h = H * max(1.0, np.abs(x0).max())
    cols = []
    for k in range(x0.size):
        dx = np.zeros_like(x0)
        dx[k] = h
        up = velocity(f, (x0 + dx).reshape(-1, 2), gains, target).ravel()
        um = velocity(f, (x0 - dx).reshape(-1, 2), gains, target).ravel()
        cols.append((up - um) / (2 * h))
    return np.column_stack(cols)


def spectral_distance(a, b):
    """Largest distance in the best one-to-one matching of two spectra."""
    a, b = np.asarray(a, complex), np.asarray(b, complex)
    assert a.shape == b.shape
    if a.size == 0:
        return 0.0
    cost = np.abs(a[:, None] - b[None, :])
    r, c = linear_sum_assignment(cost)
    return float(cost[r, c].max())


def split_full_spectrum(J, t):
    """(t eigenvalues of J nearest 0, the rest)."""
    w = np.linalg.eigvals(J)
    idx = np.argsort(np.abs(w), kind="stable")
    return w[idx[:t]], w[idx[t:]]


def block(kind, k, g):
    """d u_i / d z at the target, by hand: k g g^T (distance), k (I - g g^T) (bearing)."""
    g = np.asarray(g, float) / np.linalg.norm(g)
    gg = np.outer(g, g)
    return k * gg if kind == "distance" else k * (np.eye(2) - gg)


def two_agent_core(d=2.0, theta=0.7, k1=1.3, k2=2.9):
    pB = d * np.array([np.cos(theta), np.sin(theta)])
    return make_formation(
        [("A", "distance", (0.0, 0.0)), ("B", "bearing", tuple(pB))],
        [("A", "B", None, k1), ("B", "A", None, k2)],
    )


# ------------------------------------------------------------------ velocity
def test_velocity_is_zero_at_target():
    rng = np.random.default_rng(1)
    for cls in CLASSES:
        for _ in range(5):
            f = random_rigid(rng, int(rng.integers(2, 9)), cls, extra_edges=2)
            p = f.sketch()
            u = velocity(f, p, None, p)
            assert np.abs(u).max() <= 1e-12 * (1 + np.abs(p).max())


def test_velocity_matches_hand_computation():
    # A distance -> B with d* = 1 at actual distance 2: e = 3, u_A = k e z / (2 d*^2) = 1.5 k z.
    # B bearing -> A with target length 2, desired bearing (-1, 0), actual (0, 1) direction:
    f = make_formation(
        [("A", "distance", (0, 0)), ("B", "bearing", (2, 0))],
        [("A", "B", 1.0, 2.0), ("B", "A", (-1.0, 0.0), 3.0)],
    )
    target = f.sketch()
    p = np.array([[0.0, 0.0], [0.0, -2.0]])  # z_AB = (0, -2), z_BA = (0, 2), g_BA = (0, 1)
    u = velocity(f, p, None, target)
    np.testing.assert_allclose(u[0], 2.0 * 3.0 * np.array([0, -2]) / 2.0)
    np.testing.assert_allclose(u[1], 3.0 * 2.0 * (np.array([0, 1]) - np.array([-1, 0])))


def test_velocity_moves_distance_agent_towards_neighbour_when_too_far():
    f = make_formation([("A", "distance"), ("B", "distance")], [("A", "B", 1.0, 1.0)])
    u = velocity(f, [[0, 0], [3, 0]], None, [[0, 0], [1, 0]])
    assert u[0, 0] > 0 and u[1].tolist() == [0.0, 0.0]


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    shift=st.tuples(st.floats(-50, 50), st.floats(-50, 50)),
)
def test_velocity_is_translation_invariant(seed, shift):
    rng = np.random.default_rng(seed)
    f = random_rigid(rng, 5, str(rng.choice(CLASSES)), extra_edges=1)
    target = f.sketch()
    p = target + rng.normal(scale=0.5, size=target.shape)
    u0 = velocity(f, p, None, target)
    u1 = velocity(f, p + np.array(shift), None, target)
    np.testing.assert_allclose(u1, u0, atol=1e-9 * (1 + np.abs(u0).max()))


def test_gains_override_and_missing_gain_error():
    f = make_formation(
        [("A", "distance", (0, 0)), ("B", "bearing", (1, 0))],
        [("A", "B", None, 2.0), ("B", "A")],
    )
    with pytest.raises(ValueError, match=r"edge B->A has no gain"):
        velocity(f, f.sketch(), None, f.sketch())
    with pytest.raises(ValueError, match=r"gains vector has length 3, expected 2"):
        jacobian(f, f.sketch(), [1.0, 2.0, 3.0])
    assert resolve_gains(f, [5.0, 7.0]).tolist() == [5.0, 7.0]
    # the override is really used: eigenvalues are -k1, -k2
    s = stability(f, f.sketch(), [5.0, 7.0])
    assert sorted(round(z.real, 9) for z in s.eigenvalues) == [-7.0, -5.0]


def test_zero_length_bearing_edge_is_an_error():
    f = make_formation(
        [("A", "bearing", (0, 0)), ("B", "bearing", (1, 0))], [("A", "B", None, 1.0)]
    )
    with pytest.raises(ValueError, match="zero length"):
        velocity(f, [[0, 0], [0, 0]], None, f.sketch())
    with pytest.raises(ValueError, match="zero length in the target"):
        jacobian(f, [[0, 0], [0, 0]], None)


# ------------------------------------------------------------------ Jacobian
@pytest.mark.parametrize("cls", CLASSES)
def test_jacobian_matches_finite_differences(cls):
    rng = np.random.default_rng(7)
    for _ in range(4):
        f = random_rigid(rng, int(rng.integers(2, 7)), cls, extra_edges=2)
        target = f.sketch()
        # at the target and at a generic (non-equilibrium) point
        for p in (target, target + rng.normal(scale=0.4, size=target.shape)):
            J = jacobian(f, target, None, at=p)
            Jfd = fd_jacobian(f, p, None, target)
            scale = np.abs(J).max()
            assert np.abs(J - Jfd).max() <= FD_RTOL * scale, (cls, np.abs(J - Jfd).max())


def test_jacobian_sparse_equals_dense():
    rng = np.random.default_rng(3)
    f = random_rigid(rng, 8, HETEROGENEOUS, extra_edges=3)
    Jd = jacobian(f, f.sketch(), None)
    Js = jacobian(f, f.sketch(), None, sparse=True)
    np.testing.assert_allclose(Js.toarray(), Jd, atol=0)
    assert Js.nnz <= 8 * f.m


def test_jacobian_at_target_has_the_closed_form_blocks():
    f = two_agent_core(d=2.0, theta=0.4, k1=1.5, k2=2.5)
    J = jacobian(f, f.sketch(), None)
    g = np.array([np.cos(0.4), np.sin(0.4)])
    MA, MB = block("distance", 1.5, g), block("bearing", 2.5, -g)
    np.testing.assert_allclose(J[0:2, 2:4], MA, atol=1e-14)
    np.testing.assert_allclose(J[0:2, 0:2], -MA, atol=1e-14)
    np.testing.assert_allclose(J[2:4, 0:2], MB, atol=1e-14)
    np.testing.assert_allclose(J[2:4, 2:4], -MB, atol=1e-14)


# ---------------------------------------------------------- two-agent core
@pytest.mark.parametrize("theta", [0.0, 0.7, 2.5, -1.9])
def test_two_agent_core_closed_form(theta):
    # Hand derivation.  z = p_B - p_A, |z*| = d*, g = z*/d*.
    #   u_A = k1 e z / (2 d*^2) with e = |z|^2 - d*^2; at the target de = 2 z^T dz,
    #     so du_A = k1 z z^T dz / d*^2 = k1 g g^T dz.
    #   u_B = k2 |z*| (g_BA - g*_BA), g_BA = -z/|z|; d(z/|z|) = (I - g g^T) dz / |z|,
    #     so du_B = -k2 (I - g g^T) dz.
    #   dz' = du_B - du_A = -(k1 g g^T + k2 (I - g g^T)) dz:
    #   eigenvalue -k1 along g (the edge), -k2 along g-perp.
    # With the hand basis Q = [(1,0,-1,0), (0,1,0,-1)] / sqrt(2) of translations^perp,
    # y = Q^T dp = -dz / sqrt(2), so A_red = -(k1 g g^T + k2 (I - g g^T)) exactly.
    k1, k2 = 1.3, 2.9
    f = two_agent_core(d=2.0, theta=theta, k1=k1, k2=k2)
    g = np.array([np.cos(theta), np.sin(theta)])
    expected = -(k1 * np.outer(g, g) + k2 * (np.eye(2) - np.outer(g, g)))
    J = jacobian(f, f.sketch(), None)
    Qh = np.array([[1, 0, -1, 0], [0, 1, 0, -1]], float).T / np.sqrt(2)
    np.testing.assert_allclose(Qh.T @ J @ Qh, expected, atol=1e-13)
    red = reduced_matrix(f, f.sketch(), None)
    assert red.trivial_dim == 2 and red.A.shape == (2, 2)
    s = stability(f, f.sketch())
    np.testing.assert_allclose(sorted(z.real for z in s.eigenvalues), [-k2, -k1], atol=1e-12)
    assert all(abs(z.imag) < 1e-12 for z in s.eigenvalues)
    assert s.stable and s.certified and s.rate == pytest.approx(k1)
    # the eigenvector of -k1 (the slowest here, since k1 < k2) moves along the edge
    w, V = np.linalg.eig(red.A)
    v = red.Q @ V[:, np.argmin(np.abs(w + k1))].real
    dz = v[2:4] - v[0:2]
    assert abs(abs(dz @ g) - np.linalg.norm(dz)) < 1e-10


# ------------------------------------------------- reduction and spectrum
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
def test_minimally_rigid_random_formations_are_stable_and_certified(cls):
    # triangular (acyclic after the core) constructions: stable for any positive gains
    rng = np.random.default_rng(5)
    for _ in range(10):
        f = random_rigid(rng, int(rng.integers(2, 10)), cls)
        s = stability(f, f.sketch())
        assert s.stable and s.certified, s.reasons
        assert s.trivial_dim == (2 if cls == HETEROGENEOUS else 3)
        assert len(s.eigenvalues) == 2 * f.n - s.trivial_dim
        assert s.reasons == ()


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


def test_spectrum_is_invariant_under_relabelling():
    rng = np.random.default_rng(41)
    for cls in CLASSES:
        f = random_rigid(rng, 7, cls, extra_edges=3)
        perm = rng.permutation(f.n)
        agents = [(f.agents[i].id, f.agents[i].sensing, f.agents[i].position) for i in perm]
        edges = [(f.ids[e.tail], f.ids[e.head], None, e.gain) for e in f.edges[::-1]]
        g = make_formation(agents, edges)
        s1, s2 = stability(f, f.sketch()), stability(g, g.sketch())
        scale = max(1.0, abs(s1.eigenvalues[-1]))
        assert spectral_distance(s1.eigenvalues, s2.eigenvalues) <= SPEC_RTOL * scale


def test_slowest_modes_name_the_moving_agents():
    # two-agent core plus a far, weakly controlled unilateral agent C: C's mode is slowest
    f = make_formation(
        [("A", "distance", (0, 0)), ("B", "bearing", (2, 0)), ("C", "distance", (1, 3))],
        [
            ("A", "B", None, 2.0),
            ("B", "A", None, 2.0),
            ("C", "A", None, 0.01),
            ("C", "B", None, 0.02),
        ],
    )
    s = stability(f, f.sketch())
    assert s.certified
    m = s.slowest_modes[0]
    assert m.eigenvalue == s.eigenvalues[0]
    assert m.agents == ("C",) and m.weights == (1.0,)
    assert m.description.startswith(f"{m.eigenvalue.real:.4g}: mostly C (1.00)")


# ------------------------------------------------------------ certificates
def test_scipy_lyapunov_convention():
    # solve_continuous_lyapunov(a, q) solves a X + X a^H = q.  For A^T P + P A = -I we
    # must pass a = A^T.  On a non-normal A the two choices differ, so this can fail.
    A = np.array([[-1.0, 10.0], [0.0, -2.0]])
    X = scipy.linalg.solve_continuous_lyapunov(A.T, -np.eye(2))
    np.testing.assert_allclose(A.T @ X + X @ A, -np.eye(2), atol=1e-12)
    wrong = scipy.linalg.solve_continuous_lyapunov(A, -np.eye(2))
    assert np.abs(A.T @ wrong + wrong @ A + np.eye(2)).max() > 1.0
    cert = lyapunov_certificate(A)
    np.testing.assert_allclose(A.T @ cert.P + cert.P @ A, -np.eye(2), atol=1e-12)


@pytest.mark.parametrize("cls", CLASSES)
def test_certificates_recheck_with_numpy(cls):
    rng = np.random.default_rng(51)
    for _ in range(8):
        f = random_rigid(rng, int(rng.integers(2, 10)), cls)
        s = stability(f, f.sketch())
        assert s.certified
        A = reduced_matrix(f, f.sketch(), None).A
        P = s.certificate.P
        assert np.array_equal(P, P.T)
        assert np.linalg.eigvalsh(P).min() > 0
        L = A.T @ P + P @ A
        assert np.linalg.eigvalsh(0.5 * (L + L.T)).max() < 0
        np.testing.assert_allclose(L, -np.eye(A.shape[0]), atol=1e-8 * np.abs(P).max())
        assert s.certificate.min_eig_P == pytest.approx(np.linalg.eigvalsh(P).min())
        # margin is a valid (conservative) rate: never above the true rate
        assert 0 < s.certificate.margin <= s.rate * (1 + 1e-9)


def test_normal_matrix_margin_is_exact():
    A = np.diag([-1.0, -4.0])
    cert = lyapunov_certificate(A)
    assert cert.valid and cert.margin == pytest.approx(1.0)


def test_unstable_matrix_is_not_certified():
    A = np.array([[0.5, 1.0], [0.0, -1.0]])
    cert = lyapunov_certificate(A)
    assert not cert.valid
    assert any(
        "not positive definite" in r or "not negative definite" in r for r in cert.check.reasons
    )
    assert np.isnan(cert.margin)


def test_singular_matrix_is_not_certified():
    cert = lyapunov_certificate(np.diag([0.0, -1.0]))
    assert not cert.valid and cert.check.reasons


def test_check_certificate_rejects_bad_matrices():
    A = np.array([[-1.0, 5.0], [0.0, -2.0]])
    good = lyapunov_certificate(A).P
    assert check_certificate(A, good).ok
    assert check_certificate(A, good, Q=np.eye(2)).ok
    r = check_certificate(A, np.eye(2))  # PD but A^T + A is indefinite
    assert not r.ok and "not negative definite" in r.reasons[0]
    r = check_certificate(A, -good)
    assert not r.ok and any("Cholesky" in x for x in r.reasons)
    skew = good + np.array([[0.0, 1.0], [-1.0, 0.0]])
    r = check_certificate(A, skew)
    assert not r.ok and any("not symmetric" in x for x in r.reasons)
    r = check_certificate(A, 2.0 * good, Q=np.eye(2))  # valid Lyapunov matrix, wrong equation
    assert not r.ok and any("residual" in x for x in r.reasons)
    # Cholesky alone would accept this; the relative test rejects a numerically singular P
    r = check_certificate(np.diag([-1.0, -1.0]), np.diag([1.0, 1e-14]))
    assert not r.ok and r.cholesky_ok and "safely positive definite" in r.reasons[0]
    r = check_certificate(A, np.full((2, 2), np.nan))
    assert not r.ok and "non-finite" in r.reasons[0]


def test_shifted_certificate_proves_decay_rate():
    A = np.array([[-1.0, 5.0], [0.0, -2.0]])
    c = lyapunov_certificate(A, shift=0.9)
    assert c.valid and c.margin >= 0.9
    L = A.T @ c.P + c.P @ A
    assert np.linalg.eigvalsh(L + 2 * 0.9 * c.P).max() < 0
    assert not lyapunov_certificate(A, shift=1.1).valid  # beyond the true rate 1


def test_negative_gain_is_unstable_and_uncertified():
    f = two_agent_core(k1=1.0, k2=-0.5)
    s = stability(f, f.sketch())
    assert not s.stable and not s.certified and s.certificate is None
    assert s.spectral_abscissa == pytest.approx(0.5)
    assert "positive real part" in s.reasons[0]


def test_target_that_is_not_an_equilibrium_is_not_stable():
    f = make_formation(
        [("A", "distance", (0, 0)), ("B", "bearing", (1, 0))],
        [("A", "B", 2.0, 1.0), ("B", "A", None, 1.0)],  # d* = 2 but the target has length 1
    )
    s = stability(f, f.sketch())
    assert not s.stable and not s.certified
    assert "not an equilibrium" in s.reasons[0]
    assert s.equilibrium_residual > 0.1


def test_stability_to_dict_is_plain_python():
    import json

    s = stability(two_agent_core(), two_agent_core().sketch())
    d = document(s)
    json.dumps(d)
    assert d["certified"] is True and d["eigenvalues"][0]["im"] == 0.0
    assert d["certificate"]["check"]["ok"] is True


# ----------------------------------------------- the paper's simulation example
def _paper_six_agents(mirror5=False):
    """Sec. V example: d12=5, g21=(1,0), d13=5*sqrt2, g23=(0,-1), g34=(-1,1)/sqrt2,
    d42=5, d45=7.66, g56=(1,0), d61=7.66, d62=9.05, with the gains of Sec. V."""
    p = {"1": (5.0, 0.0), "2": (0.0, 0.0), "3": (0.0, -5.0), "4": (-5.0, 0.0)}
    x6 = (9.05**2 - 7.66**2 + 25) / 10
    y = np.sqrt(9.05**2 - x6**2)
    p["6"] = (x6, y)
    p["5"] = (-5 + (-1 if mirror5 else 1) * np.sqrt(7.66**2 - y**2), y)
    kinds = dict(
        zip(
            "123456",
            ["distance", "bearing", "bearing", "distance", "bearing", "distance"],
            strict=True,
        )
    )
    edges = [
        ("1", "2", 5.0, 3),
        ("1", "3", 5 * np.sqrt(2), 3),
        ("2", "1", (1, 0), 3),
        ("2", "3", (0, -1), 3),
        ("3", "4", (-1, 1), 3),
        ("4", "2", 5.0, 3),
        ("4", "5", 7.66, 3.8),
        ("5", "6", (1, 0), 3.8),
        ("6", "1", 7.66, 3),
        ("6", "2", 9.05, 3),
    ]
    return make_formation([(a, kinds[a], p[a]) for a in "123456"], edges)


def test_paper_six_agent_example():
    f = _paper_six_agents()
    s = stability(f, f.sketch())
    assert s.equilibrium_residual < 1e-12
    assert s.certified
    # stable but slow: agent 5's horizontal position is seen only through the nearly
    # vertical distance edge 4->5
    assert -0.02 < s.spectral_abscissa < -0.005
    assert s.slowest_modes[0].agents[0] == "5"
    # the other realization of agent 5 (same constraints) is unstable
    g = _paper_six_agents(mirror5=True)
    s2 = stability(g, g.sketch())
    assert s2.equilibrium_residual < 1e-12 and not s2.stable


def test_single_agent_and_edgeless_formations():
    one = make_formation([("A", "bearing", (1.0, 2.0))], [])
    s = stability(one, one.sketch())
    assert s.eigenvalues == () and s.trivial_dim == 2 and s.stable
    two = make_formation([("A", "bearing", (0, 0)), ("B", "distance", (1, 0))], [])
    s = stability(two, two.sketch())
    assert not s.stable and len(s.eigenvalues) == 2 and s.spectral_abscissa == 0.0


def test_large_systems_warn(monkeypatch):
    import hetform.dynamics as dyn

    monkeypatch.setattr(dyn.settings, "DENSE_LIMIT", 4)
    f = random_rigid(np.random.default_rng(0), 3)
    with pytest.warns(HetformWarning, match="dense O"):
        dyn.reduced_matrix(f, f.sketch(), None)


# ------------------------------------------------ block-triangular path (SCC blocks)
@pytest.mark.parametrize("n, seed", [(5, 1), (12, 2), (30, 3)])
def test_block_stability_matches_dense(n, seed):
    from hetform.analyses.generate import grow
    from hetform.dynamics import block_stability

    f = grow(n, seed=seed, gains=1.0)
    p = f.sketch()
    d = stability(f, p, structure="dense")
    b = block_stability(f, p)
    assert b is not None and b.evidence == "blocks"
    # the spectrum of the triangular reduced matrix is the union of its blocks' spectra
    wd = np.sort_complex(np.array(d.eigenvalues))
    wb = np.sort_complex(np.array(b.eigenvalues))
    assert wd.shape == wb.shape
    assert np.allclose(wd, wb, rtol=1e-9, atol=1e-9 * np.abs(wd).max())
    assert (d.stable, d.certified) == (b.stable, b.certified) == (True, True)
    assert all(c.valid for c in b.block_certificates)
    assert [m.agents for m in d.slowest_modes] == [m.agents for m in b.slowest_modes]


def test_block_certificate_composed_is_a_certificate_of_the_whole():
    # the block-diagonal P of the blocks' certificates is not one of the triangular whole
    # in general: A = [[-1, 10], [0, -1]] has P_i = 1/2 per block, and P = I/2 fails
    import scipy.sparse

    from hetform.analyses.generate import grow
    from hetform.dynamics.components import strong_components as _components
    from hetform.dynamics.stability import _triangular, block_stability
    from hetform.geometry.rigidity import trivial_basis

    A = np.array([[-1.0, 10.0], [0.0, -1.0]])
    assert not check_certificate(A, 0.5 * np.eye(2)).ok
    f = grow(5, seed=1, gains=1.0)
    b = block_stability(f, f.sketch())
    assert b is not None and b.certificate is not None
    # re-check the composed P independently on the triangular matrix, and that the
    # triangular matrix has the dense reduced matrix's spectrum
    blocks, _ = _components(f)
    J = scipy.sparse.csr_array(jacobian(f, f.sketch(), None, sparse=True))
    S = blocks[-1]
    TS = trivial_basis(f.sketch()[S], f.formation_class)
    QS = np.linalg.qr(TS, mode="complete")[0][:, TS.shape[1] :]
    At = _triangular(J, f.sketch(), blocks, QS, TS, f.formation_class)
    assert check_certificate(At, b.certificate.P).ok
    L = At.T @ b.certificate.P + b.certificate.P @ At
    assert np.linalg.eigvalsh(0.5 * (L + L.T)).max() < 0
    dense = np.sort_complex(np.linalg.eigvals(reduced_matrix(f, f.sketch(), None).A))
    assert np.allclose(np.sort_complex(scipy.linalg.eigvals(At)), dense, atol=1e-10)
