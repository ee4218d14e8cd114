"""Closed-loop dynamics: velocity field, linearization, reduction, Lyapunov certificates.

The model (docs/theory.md, Sec. "Model"; paper eq. (agent_dynamics),
(gradient_control), (bearing_gradient_control) with the closed-loop sign of
Sec. V): single integrators ``p_i' = u_i`` in the plane and, for every
directed edge ``i -> j`` (agent ``i`` alone acts, ``z_ij = p_j - p_i``),

* distance edge (gain ``k``, desired distance ``d*``)::

      u_i += k * e * z_ij / (2 d*^2),     e = |z_ij|^2 - d*^2

* bearing edge (gain ``k``, desired unit bearing ``g*``)::

      u_i += k * |z*_ij| * (g_ij - g*_ij),   g_ij = z_ij / |z_ij|

  where ``|z*_ij|`` is the length of the edge in the *target* shape (a
  constant of the controller).

The analysis pipeline is::

    jacobian  ->  trivial_motions  ->  reduced_matrix  ->  eigenvalues
              ->  lyapunov_certificate  ->  check_certificate (independent re-check)

and :func:`stability` runs all of it and returns a frozen :class:`Stability`.

Complexity: :func:`velocity` and :func:`jacobian` cost O(n + m); the
reduction (a complete QR of the trivial motions), the eigen-decomposition and
the Lyapunov solve are dense and cost O(n^3) time and O(n^2) memory.  Dense
linear algebra is used for ``2n <= DENSE_LIMIT``; beyond that it still works
but warns.  The Jacobian is block triangular over the strongly connected
components of the sensing graph (agent ``i``'s row only involves ``i`` and the
heads of its out-edges): :func:`block_stability` (``stability(...,
structure="blocks")``, the default above :data:`BLOCK_AUTO_LIMIT` coordinates)
analyses the diagonal blocks separately from the sparse Jacobian, O(sum of
b_i^3) for blocks of b_i coordinates, with one re-checked certificate per block.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from hetform.core.errors import HetformWarning
from hetform.core.model import DISTANCE, Formation
from hetform.geometry.rigidity import trivial_basis

__all__ = [
    "Certificate",
    "CertificateCheck",
    "Mode",
    "ReducedSystem",
    "Stability",
    "check_certificate",
    "edge_blocks",
    "jacobian",
    "block_stability",
    "lyapunov_certificate",
    "reduced_matrix",
    "resolve_gains",
    "stability",
    "trivial_motions",
    "velocity",
]

# ----------------------------------------------------------------- tolerances
#: Stability: the nontrivial spectral abscissa must be below ``-STABILITY_RTOL * |A_red|_2``
#: (relative, so the verdict does not change when every gain is scaled).
STABILITY_RTOL = 1e-8
#: The target is an equilibrium when ``max_i |u_i(target)| <= EQUILIBRIUM_RTOL * max_e |k_e| L_e``
#: (``L_e`` = ``d*`` or ``|z*|``); matches ``hetform.geometry.shape.CONSTRAINT_TOL`` to first order.
EQUILIBRIUM_RTOL = 1e-6
#: The trivial motions are in the kernel of J when ``|J T|_F <= ZERO_EIG_RTOL * |J|_F``.
ZERO_EIG_RTOL = 1e-8
#: Certificate re-check: ``P`` is positive definite when Cholesky succeeds and
#: ``lambda_min(P) > PD_RTOL * lambda_max(P)``.
PD_RTOL = 1e-12
#: Certificate re-check: ``lambda_max(A^T P + P A) < -LYAP_RTOL * 2 |A|_2 |P|_2``
#: (a margin well above the rounding error of forming ``A^T P + P A``).
LYAP_RTOL = 1e-10
#: Certificate re-check: relative residual of the Lyapunov equation,
#: ``|A_s^T P + P A_s + Q|_F / (2 |A_s|_F |P|_F + |Q|_F) <= RESIDUAL_RTOL``.
RESIDUAL_RTOL = 1e-8
#: Certificate re-check: ``|P - P^T|_F <= SYMMETRY_RTOL * |P|_F`` for the solver's raw output.
SYMMETRY_RTOL = 1e-8
#: Certificate re-check: ``|A|_2`` is computed exactly (an SVD) up to this many rows, and
#: bounded from above (:func:`_norm2_bound`, a stricter test) beyond.
NORM2_EXACT_LIMIT = 400
#: Largest ``2n`` analysed densely without a warning.
DENSE_LIMIT = 2000
#: ``stability(..., structure="auto")`` uses the block-triangular path above this many
#: coordinates ``2n`` (the dense path below it).
BLOCK_AUTO_LIMIT = 1000
#: The block path also composes (and re-checks densely) one Lyapunov matrix of the whole
#: block-triangular reduced matrix up to this many reduced coordinates.
COMPOSE_LIMIT = 400
#: How many slowest modes :func:`stability` describes.
N_SLOWEST_MODES = 3
#: An agent is listed in a mode's description when its displacement is at least
#: this fraction of the largest one in that mode.
MODE_AGENT_SHARE = 0.5

_EYE2 = np.eye(2)


# ------------------------------------------------------------------- results
@dataclass(frozen=True)
class ReducedSystem:
    """The Jacobian and its restriction to the complement of the trivial motions.

    With ``T`` (2n x t) an orthonormal basis of the trivial motions and ``Q``
    (2n x (2n - t)) one of its orthogonal complement, ``J T = 0`` makes
    ``[T Q]^T J [T Q] = [[0, T^T J Q], [0, Q^T J Q]]`` block upper triangular,
    so ``spec(J) = {0 (x t)} U spec(A)`` with ``A = Q^T J Q`` (docs/theory.md).

    Attributes
    ----------
    A : ndarray, shape (2n - t, 2n - t)
        The reduced matrix ``Q^T J Q``: the linearized dynamics of the shape
        coordinates ``y = Q^T (p - p*)``.
    Q : ndarray, shape (2n, 2n - t)
        Orthonormal basis of the orthogonal complement of the trivial motions.
    T : ndarray, shape (2n, t)
        Orthonormal basis of the trivial motions (:func:`trivial_motions`).
    J : ndarray, shape (2n, 2n)
        The full analytic Jacobian at the target.
    coupling : ndarray, shape (t, 2n - t)
        ``T^T J Q``: how the shape error drives the trivial (drift) coordinates.
    trivial_dim : int
        ``t``.
    invariance_residual : float
        ``|J T|_F``; zero (up to rounding) exactly when the reduction is valid.
    """

    A: np.ndarray
    Q: np.ndarray
    T: np.ndarray
    J: np.ndarray
    coupling: np.ndarray
    trivial_dim: int
    invariance_residual: float


@dataclass(frozen=True)
class CertificateCheck:
    """Independent re-check of a claimed Lyapunov matrix ``P`` for ``y' = A y``.

    Attributes
    ----------
    ok : bool
        Every check below passed.
    reasons : tuple of str
        Why ``ok`` is False (empty when it is True).
    symmetry_error : float
        ``|P - P^T|_F / |P|_F`` of the matrix as given (before symmetrizing).
    cholesky_ok : bool
        Cholesky factorization of the symmetrized ``P`` succeeded.
    min_eig_P, max_eig_P : float
        Extreme eigenvalues of the symmetrized ``P``.
    max_eig_lyap : float
        ``lambda_max(A^T P + P A)`` (must be < 0).
    residual : float
        Relative residual of the Lyapunov equation that ``P`` claims to solve
        (NaN when no right-hand side was given).
    tolerances : dict
        The tolerances used, by name.
    """

    ok: bool
    reasons: tuple[str, ...]
    symmetry_error: float
    cholesky_ok: bool
    min_eig_P: float
    max_eig_P: float
    max_eig_lyap: float
    residual: float
    tolerances: Mapping[str, float] = field(default_factory=dict)

    def to_dict(self) -> dict[str, object]:
        return {
            "ok": bool(self.ok),
            "reasons": list(self.reasons),
            "symmetry_error": _f(self.symmetry_error),
            "cholesky_ok": bool(self.cholesky_ok),
            "min_eig_P": _f(self.min_eig_P),
            "max_eig_P": _f(self.max_eig_P),
            "max_eig_lyap": _f(self.max_eig_lyap),
            "residual": _f(self.residual),
            "tolerances": {k: _f(v) for k, v in self.tolerances.items()},
        }


@dataclass(frozen=True)
class Certificate:
    """A quadratic Lyapunov function ``V(y) = y^T P y`` for the reduced linearization ``y' = A y``.

    Attributes
    ----------
    P : ndarray
        Symmetric reduced Lyapunov matrix.
    min_eig_P : float
        ``lambda_min(P)`` (> 0 for a valid certificate).
    max_eig_lyap : float
        ``lambda_max(A^T P + P A)`` (< 0 for a valid certificate).
    margin : float
        Certified exponential rate ``gamma`` of the linearization: the largest
        ``gamma`` with ``A^T P + P A <= -2 gamma P`` (``-lambda_max`` of the pencil
        ``(A^T P + P A, P)``, halved); then ``V' <= -2 gamma V`` and
        ``|y(t)| <= sqrt(cond(P)) exp(-gamma t) |y(0)|``.  Never above the true
        rate; equal to it for normal ``A``.  NaN when invalid or not asked for
        (:func:`lyapunov_certificate` with ``margin=False``).
    method : str
        How ``P`` was obtained.
    shift : float
        The decay-rate shift ``alpha`` used in the solve (0 for the plain equation).
    check : CertificateCheck
        The independent re-check; ``valid`` is ``check.ok``.
    """

    P: np.ndarray
    min_eig_P: float
    max_eig_lyap: float
    margin: float
    method: str
    shift: float
    check: CertificateCheck

    @property
    def valid(self) -> bool:
        return self.check.ok

    def to_dict(self) -> dict[str, object]:
        return {
            "P": [[float(x) for x in row] for row in np.asarray(self.P)],
            "min_eig_P": _f(self.min_eig_P),
            "max_eig_lyap": _f(self.max_eig_lyap),
            "margin": _f(self.margin),
            "method": self.method,
            "shift": _f(self.shift),
            "valid": bool(self.valid),
            "check": self.check.to_dict(),
        }


@dataclass(frozen=True)
class Mode:
    """A slow mode of the reduced linearization.

    Attributes
    ----------
    eigenvalue : complex
    agents : tuple of str
        Ids of the agents that move most in this mode (displacement at least
        ``MODE_AGENT_SHARE`` of the largest), largest first.
    weights : tuple of float
        Their displacement relative to the largest one (the first is 1.0).
    description : str
        Human-readable summary, e.g. ``"-0.5: mostly C (1.00), D (0.62)"``.
    """

    eigenvalue: complex
    agents: tuple[str, ...]
    weights: tuple[float, ...]
    description: str

    def to_dict(self) -> dict[str, object]:
        return {
            "eigenvalue": _c(self.eigenvalue),
            "agents": list(self.agents),
            "weights": [float(w) for w in self.weights],
            "description": self.description,
        }


@dataclass(frozen=True)
class Stability:
    """Local exponential stability verdict of the target shape, with its evidence.

    What is certified (docs/theory.md, "What is certified"): local exponential
    stability of the set of translated (plus rotated for distance-only, plus
    scaled for bearing-only formations) copies of the target shape; every
    trajectory starting near it converges exponentially to one such copy.

    Attributes
    ----------
    spectral_abscissa : float
        Largest real part of the nontrivial eigenvalues (``-inf`` when there are
        none, i.e. a single agent).
    rate : float
        ``-spectral_abscissa``: the asymptotic exponential rate of the shape error.
    stable : bool
        ``spectral_abscissa < -threshold`` AND the target is an equilibrium AND
        the trivial motions are in the kernel of J (else the linearization says
        nothing about the target; see ``reasons``).
    eigenvalues : tuple of complex
        Nontrivial eigenvalues (spectrum of ``A_red``), real part descending.
    slowest_modes : tuple of Mode
        The first few eigenvalues (one per conjugate pair) and the agents
        that move most in each (relative to the others: the mode's
        displacement is taken modulo the trivial motion that leaves the most
        agents at rest).
    trivial_dim : int
        Number of trivial motions ``t`` removed (2, or 3 for pure classes).
    zero_eigs_check : float
        ``|J T|_F``: how far the t trivial directions are from being exact
        zero modes of the full J (0 up to rounding).
    certificate : Certificate or None
        Lyapunov certificate of the reduced system (None when not stable).
    certified : bool
        ``stable`` AND the certificate passed its independent re-check.
    tol : float
        Relative stability tolerance used.
    threshold : float
        Absolute threshold the abscissa is compared with:
        :func:`stability_threshold` of ``A_red``.
    equilibrium_residual : float
        ``max_i |u_i(target)| / max_e |k_e| L_e``.
    reasons : tuple of str
        Why ``stable`` or ``certified`` is False (empty when certified).
    tolerances : dict
        Every tolerance used, by name.
    """

    spectral_abscissa: float
    rate: float
    stable: bool
    eigenvalues: tuple[complex, ...]
    slowest_modes: tuple[Mode, ...]
    trivial_dim: int
    zero_eigs_check: float
    certificate: Certificate | None
    certified: bool
    tol: float
    threshold: float
    equilibrium_residual: float
    reasons: tuple[str, ...] = ()
    tolerances: Mapping[str, float] = field(default_factory=dict)
    #: ``dense`` (one certificate of the whole reduced matrix), ``blocks`` (a re-checked
    #: certificate per diagonal block of the block-triangular reduced matrix; with
    #: ``certificate`` not None also a composed one of the whole, re-checked).
    evidence: str = "dense"
    #: Block path: the diagonal blocks' certificates, in ``block_agents`` order.
    block_certificates: tuple[Certificate, ...] = ()
    #: Block path: the agents (indices) of each strongly connected component, upstream
    #: first, the sink last.
    block_agents: tuple[tuple[int, ...], ...] = ()

    def to_dict(self) -> dict[str, object]:
        """Plain-Python (JSON-ready) view; complex numbers become ``{"re", "im"}``."""
        return {
            "spectral_abscissa": _f(self.spectral_abscissa),
            "rate": _f(self.rate),
            "stable": bool(self.stable),
            "eigenvalues": [_c(z) for z in self.eigenvalues],
            "slowest_modes": [m.to_dict() for m in self.slowest_modes],
            "trivial_dim": int(self.trivial_dim),
            "zero_eigs_check": _f(self.zero_eigs_check),
            "certificate": None if self.certificate is None else self.certificate.to_dict(),
            "certified": bool(self.certified),
            "tol": _f(self.tol),
            "threshold": _f(self.threshold),
            "equilibrium_residual": _f(self.equilibrium_residual),
            "reasons": list(self.reasons),
            "tolerances": {k: _f(v) for k, v in self.tolerances.items()},
            "evidence": self.evidence,
            "blocks": [
                {
                    "agents": len(a),
                    "certificate_valid": bool(c.valid),
                    "min_eig_P": _f(c.min_eig_P),
                    "max_eig_lyap": _f(c.max_eig_lyap),
                    "margin": _f(c.margin),
                }
                for a, c in zip(self.block_agents, self.block_certificates)
                if len(a) > 1 or not c.valid
            ],
        }


def _f(x: float) -> float | None:
    """A float for JSON: non-finite values become None."""
    x = float(x)
    return x if np.isfinite(x) else None


def _c(z: complex) -> dict[str, float]:
    return {"re": float(z.real), "im": float(z.imag)}


# --------------------------------------------------------------- edge data
@dataclass(frozen=True)
class _EdgeArrays:
    tails: np.ndarray  # (m,) int
    heads: np.ndarray  # (m,) int
    is_dist: np.ndarray  # (m,) bool
    dstar: np.ndarray  # (m,) desired distance (nan on bearing edges)
    gstar: np.ndarray  # (m, 2) desired bearing (nan on distance edges)
    gains: np.ndarray  # (m,)
    zstar: np.ndarray  # (m,) |z*| in the target (used by bearing edges)


def resolve_gains(formation: Formation, gains: Sequence[float] | np.ndarray | None) -> np.ndarray:
    """The gain of every edge, in edge order, as a float array of length m.

    Parameters
    ----------
    formation : Formation
    gains : sequence of float or None
        Explicit gains (length m, edge order); they override ``Edge.gain``.
        When None, every edge must carry ``Edge.gain``.

    Raises
    ------
    ValueError
        A gain is missing, the vector has the wrong length, or a gain is not finite.

    Examples
    --------
    >>> from hetform.core.model import make_formation
    >>> f = make_formation([("A", "distance", (0, 0)), ("B", "bearing", (1, 0))],
    ...                    [("A", "B", None, 2.0), ("B", "A")])
    >>> resolve_gains(f, [1.0, 3.0]).tolist()
    [1.0, 3.0]
    >>> resolve_gains(f, None)
    Traceback (most recent call last):
    ...
    ValueError: edge B->A has no gain: set its gain in the spec or pass a gains vector of length 2
    """
    m = formation.m
    if gains is None:
        out = np.empty(m)
        for k, e in enumerate(formation.edges):
            if e.gain is None:
                raise ValueError(
                    f"edge {formation.edge_key(e)} has no gain: set its gain in the spec "
                    f"or pass a gains vector of length {m}"
                )
            out[k] = e.gain
    else:
        out = np.asarray(gains, dtype=float).reshape(-1)
        if out.shape != (m,):
            raise ValueError(
                f"gains vector has length {out.size}, expected {m} (one per edge, in edge order)"
            )
    bad = ~np.isfinite(out)
    if bad.any():
        e = formation.edges[int(np.flatnonzero(bad)[0])]
        raise ValueError(f"gain of edge {formation.edge_key(e)} is not finite")
    return out


def _as_positions(formation: Formation, p: np.ndarray | Sequence, what: str) -> np.ndarray:
    arr = np.asarray(p, dtype=float)
    if arr.shape == (2 * formation.n,):
        arr = arr.reshape(formation.n, 2)
    if arr.shape != (formation.n, 2):
        raise ValueError(f"{what} must have shape ({formation.n}, 2), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{what} contains non-finite values")
    return arr


def _edge_arrays(formation: Formation, gains, target) -> _EdgeArrays:
    m = formation.m
    tails = np.array([e.tail for e in formation.edges], dtype=int)
    heads = np.array([e.head for e in formation.edges], dtype=int)
    is_dist = np.array([e.kind == DISTANCE for e in formation.edges], dtype=bool)
    dstar = np.full(m, np.nan)
    gstar = np.full((m, 2), np.nan)
    for k, e in enumerate(formation.edges):
        if e.kind == DISTANCE:
            dstar[k] = e.distance
        else:
            gstar[k] = e.bearing
    k_arr = resolve_gains(formation, gains)
    tgt = _as_positions(formation, target, "target")
    zs = np.linalg.norm(tgt[heads] - tgt[tails], axis=1) if m else np.zeros(0)
    bad = (~is_dist) & ~(zs > 0)
    if bad.any():
        e = formation.edges[int(np.flatnonzero(bad)[0])]
        raise ValueError(
            f"bearing edge {formation.edge_key(e)} has zero length in the target shape "
            "(its controller gain scale |z*| is undefined)"
        )
    return _EdgeArrays(tails, heads, is_dist, dstar, gstar, k_arr, zs)


def _zero_length_check(formation: Formation, ea: _EdgeArrays, r: np.ndarray) -> None:
    bad = (~ea.is_dist) & ~(r > 0)
    if bad.any():
        e = formation.edges[int(np.flatnonzero(bad)[0])]
        raise ValueError(f"bearing edge {formation.edge_key(e)} has zero length: bearing undefined")


# ------------------------------------------------------------------ velocity
def velocity(
    formation: Formation,
    positions: np.ndarray | Sequence,
    gains: Sequence[float] | np.ndarray | None,
    target: np.ndarray | Sequence,
) -> np.ndarray:
    """Closed-loop velocity field ``u(p)``, shape (n, 2).

    Parameters
    ----------
    formation : Formation
    positions : array_like, shape (n, 2) (or flat 2n)
        Where to evaluate.
    gains : sequence of float or None
        Per-edge gains overriding ``Edge.gain`` (see :func:`resolve_gains`).
    target : array_like, shape (n, 2)
        Target shape; only its edge lengths ``|z*_ij|`` are used (bearing law scale).

    Returns
    -------
    ndarray, shape (n, 2)

    Raises
    ------
    ValueError
        Missing gain, bad shapes, or a bearing edge of zero length.

    Notes
    -----
    Implements paper eq. (gradient_control) and (bearing_gradient_control)
    with the sign of the closed loop of Sec. V and ``z_ij = p_j - p_i``:
    ``u_i = sum_{i->j distance} k e z_ij / (2 d*^2) + sum_{i->j bearing} k |z*_ij| (g_ij - g*_ij)``.
    Cost O(n + m).

    Examples
    --------
    >>> from hetform.core.model import make_formation
    >>> f = make_formation([("A", "distance", (0, 0)), ("B", "bearing", (2, 0))],
    ...                    [("A", "B", 1.0, 1.0), ("B", "A", None, 1.0)])
    >>> velocity(f, [[0, 0], [2, 0]], None, [[0, 0], [2, 0]]).round(3).tolist()
    [[3.0, 0.0], [0.0, 0.0]]
    """
    ea = _edge_arrays(formation, gains, target)
    p = _as_positions(formation, positions, "positions")
    u = np.zeros((formation.n, 2))
    if formation.m == 0:
        return u
    z = p[ea.heads] - p[ea.tails]
    r = np.linalg.norm(z, axis=1)
    contrib = np.zeros_like(z)
    d = ea.is_dist
    if d.any():
        e = r[d] ** 2 - ea.dstar[d] ** 2
        contrib[d] = (ea.gains[d] * e / (2.0 * ea.dstar[d] ** 2))[:, None] * z[d]
    b = ~d
    if b.any():
        _zero_length_check(formation, ea, r)
        g = z[b] / r[b][:, None]
        contrib[b] = (ea.gains[b] * ea.zstar[b])[:, None] * (g - ea.gstar[b])
    np.add.at(u, ea.tails, contrib)
    return u


# ------------------------------------------------------------------ Jacobian
def edge_blocks(
    formation: Formation,
    target: np.ndarray | Sequence,
    gains: Sequence[float] | np.ndarray | None,
    *,
    at: np.ndarray | Sequence | None = None,
) -> np.ndarray:
    """``M_e = d u_i / d z_ij`` for every edge ``e = i -> j``, shape (m, 2, 2).

    Distance edge: ``k / (2 d*^2) (2 z z^T + e I)`` (``= k g g^T`` when ``e = 0``);
    bearing edge: ``k |z*| / |z| (I - g g^T)`` (``= k (I - g g^T)`` at the target).
    Evaluated at ``at`` (default: the target).  The Jacobian has
    ``J[i, j] += M_e`` and ``J[i, i] -= M_e`` (2 x 2 blocks).
    """
    ea = _edge_arrays(formation, gains, target)
    p = _as_positions(formation, target if at is None else at, "positions")
    m = formation.m
    blocks = np.zeros((m, 2, 2))
    if m == 0:
        return blocks
    z = p[ea.heads] - p[ea.tails]
    r = np.linalg.norm(z, axis=1)
    zzT = z[:, :, None] * z[:, None, :]
    d = ea.is_dist
    if d.any():
        e = r[d] ** 2 - ea.dstar[d] ** 2
        c = ea.gains[d] / (2.0 * ea.dstar[d] ** 2)
        blocks[d] = c[:, None, None] * (2.0 * zzT[d] + e[:, None, None] * _EYE2)
    b = ~d
    if b.any():
        _zero_length_check(formation, ea, r)
        rb = r[b]
        proj = _EYE2 - zzT[b] / (rb**2)[:, None, None]
        blocks[b] = (ea.gains[b] * ea.zstar[b] / rb)[:, None, None] * proj
    return blocks


def jacobian(
    formation: Formation,
    target: np.ndarray | Sequence,
    gains: Sequence[float] | np.ndarray | None,
    *,
    at: np.ndarray | Sequence | None = None,
    sparse: bool = False,
) -> np.ndarray | scipy.sparse.csr_array:
    """Analytic Jacobian of :func:`velocity`, shape (2n, 2n), coordinates ``[x1, y1, x2, y2, ...]``.

    Parameters
    ----------
    formation : Formation
    target : array_like, shape (n, 2)
        Target shape: the linearization point (unless ``at`` is given) and the
        source of the bearing scales ``|z*_ij|``.
    gains : sequence of float or None
        See :func:`resolve_gains`.
    at : array_like, optional
        Evaluate at these positions instead of the target (for tests and
        for linearizing along a trajectory).
    sparse : bool
        Return a ``scipy.sparse.csr_array`` (8 m nonzeros at most) instead of a
        dense array.

    Returns
    -------
    ndarray or csr_array

    Notes
    -----
    See :func:`edge_blocks` for the per-edge blocks; docs/theory.md,
    "Linearization", for the derivation.  Cost O(n + m) (plus O(n^2) to
    allocate the dense array).
    """
    blocks = edge_blocks(formation, target, gains, at=at)
    n2 = 2 * formation.n
    tails = np.array([e.tail for e in formation.edges], dtype=int)
    heads = np.array([e.head for e in formation.edges], dtype=int)
    a = np.arange(2)
    shape = (formation.m, 2, 2)
    # blocks[e, a, b] = d u_{tail, a} / d z_b  ->  +M at (tail, head), -M at (tail, tail)
    rows = np.broadcast_to(2 * tails[:, None, None] + a[None, :, None], shape).ravel()
    cols_h = np.broadcast_to(2 * heads[:, None, None] + a[None, None, :], shape).ravel()
    cols_t = np.broadcast_to(2 * tails[:, None, None] + a[None, None, :], shape).ravel()
    r = np.concatenate([rows, rows])
    c = np.concatenate([cols_h, cols_t])
    v = np.concatenate([blocks.ravel(), -blocks.ravel()])
    if sparse:
        return scipy.sparse.coo_array((v, (r, c)), shape=(n2, n2)).tocsr()
    J = np.zeros((n2, n2))
    np.add.at(J, (r, c), v)
    return J


# ----------------------------------------------------------- trivial motions
def trivial_motions(formation: Formation, target: np.ndarray | Sequence) -> np.ndarray:
    """Orthonormal basis (2n x t) of the trivial motions of the class at the target.

    Translations always (x, then y); plus the infinitesimal rotation about the
    centroid for distance-only formations; plus the scaling about the
    centroid for bearing-only formations (``formation.formation_class``).

    A generator that vanishes (all agents at one point) is dropped, so ``t``
    can be smaller than expected on degenerate targets.

    Examples
    --------
    >>> from hetform.core.model import make_formation
    >>> f = make_formation([("A", "distance", (0, 0)), ("B", "distance", (1, 0))], [("A", "B")])
    >>> trivial_motions(f, f.sketch()).shape
    (4, 3)
    """
    n = formation.n
    if n == 0:
        raise ValueError("a formation with no agents has no trivial motions")
    p = _as_positions(formation, target, "target")
    return trivial_basis(p, formation.formation_class)


def reduced_matrix(
    formation: Formation,
    target: np.ndarray | Sequence,
    gains: Sequence[float] | np.ndarray | None,
) -> ReducedSystem:
    """Jacobian at the target restricted to the complement of the trivial motions.

    Returns ``A = Q^T J Q`` where ``Q`` is an orthonormal basis of ``T^perp``.
    Because ``J T = 0`` at an equilibrium (translations always; rotations for
    distance-only, scalings for bearing-only formations), in the basis
    ``[T Q]`` the Jacobian is ``[[0, T^T J Q], [0, A]]``: block upper
    triangular, so ``spec(J) = {0 (x t)} U spec(A)`` even though J is not
    normal.  ``invariance_residual = |J T|_F`` reports how well ``J T = 0``
    holds (it fails when the target is not an equilibrium).

    Complexity: O(n^3) (complete QR of T).
    """
    n2 = 2 * formation.n
    if n2 > DENSE_LIMIT:
        warnings.warn(
            f"dense O(n^3) analysis of a {n2}-dimensional system (DENSE_LIMIT={DENSE_LIMIT}); "
            "stability(..., structure='blocks') uses the block-triangular (strongly "
            "connected component) decomposition instead",
            HetformWarning,
            stacklevel=2,
        )
    J = np.asarray(jacobian(formation, target, gains))
    T = trivial_motions(formation, target)
    t = T.shape[1]
    full, _ = np.linalg.qr(T, mode="complete")
    Q = full[:, t:]
    JQ = J @ Q
    A = Q.T @ JQ
    coupling = T.T @ JQ
    inv = float(np.linalg.norm(J @ T))
    return ReducedSystem(A, Q, T, J, coupling, t, inv)


# -------------------------------------------------------------- certificates
def _norm2_bound(A: np.ndarray) -> float:
    """``|A|_2`` (an SVD) up to :data:`NORM2_EXACT_LIMIT` rows, above it the upper bound
    ``min(|A|_F, sqrt(|A|_1 |A|_inf))`` (O(k^2); it only makes the re-check stricter)."""
    if A.shape[0] <= NORM2_EXACT_LIMIT:
        return float(np.linalg.norm(A, 2))
    return min(float(np.linalg.norm(A)), stability_threshold(A, 1.0))


def check_certificate(
    A: np.ndarray,
    P: np.ndarray,
    *,
    Q: np.ndarray | None = None,
    shift: float = 0.0,
    pd_rtol: float = PD_RTOL,
    lyap_rtol: float = LYAP_RTOL,
    residual_rtol: float = RESIDUAL_RTOL,
    symmetry_rtol: float = SYMMETRY_RTOL,
) -> CertificateCheck:
    """Re-check, independently of any solver, that ``V = y^T P y`` proves ``y' = A y`` stable.

    Checks: ``P`` finite and (nearly) symmetric; Cholesky of ``P_s = (P + P^T)/2``
    succeeds and ``lambda_min(P_s) > pd_rtol * lambda_max(P_s)``;
    ``lambda_max(A^T P_s + P_s A) < -lyap_rtol * 2 |A|_2 |P_s|_2`` (``|A|_2`` bounded from
    above beyond :data:`NORM2_EXACT_LIMIT` rows); and, when
    ``Q`` is given, the relative residual of ``A_s^T P_s + P_s A_s = -Q``
    (``A_s = A + shift I``) is at most ``residual_rtol``.

    Parameters
    ----------
    A : ndarray (k, k)
    P : ndarray (k, k)
    Q : ndarray (k, k), optional
        Right-hand side the certificate claims to solve.
    shift : float
        The ``alpha`` of the shifted equation (only for the residual).
    pd_rtol, lyap_rtol, residual_rtol, symmetry_rtol : float
        See the module constants of the same names.

    Returns
    -------
    CertificateCheck
        ``ok`` False with ``reasons`` when any check fails; never raises for a
        bad certificate.

    Examples
    --------
    >>> A = np.array([[-1.0, 5.0], [0.0, -2.0]])
    >>> check_certificate(A, np.eye(2)).ok   # I is not a Lyapunov matrix for this A
    False
    """
    A = np.asarray(A, dtype=float)
    P = np.asarray(P, dtype=float)
    tol = {
        "pd_rtol": float(pd_rtol),
        "lyap_rtol": float(lyap_rtol),
        "residual_rtol": float(residual_rtol),
        "symmetry_rtol": float(symmetry_rtol),
    }
    nan = float("nan")
    k = A.shape[0] if A.ndim == 2 else -1
    if A.ndim != 2 or A.shape != (k, k) or P.shape != (k, k):
        return CertificateCheck(
            False,
            (f"shape mismatch: A {A.shape}, P {P.shape}",),
            nan,
            False,
            nan,
            nan,
            nan,
            nan,
            tol,
        )
    if k == 0:
        return CertificateCheck(True, (), 0.0, True, nan, nan, nan, nan, tol)
    if not (np.isfinite(P).all() and np.isfinite(A).all()):
        return CertificateCheck(
            False, ("P or A has non-finite entries",), nan, False, nan, nan, nan, nan, tol
        )
    reasons: list[str] = []
    normP = float(np.linalg.norm(P))
    sym_err = float(np.linalg.norm(P - P.T) / normP) if normP > 0 else 0.0
    if normP == 0:
        reasons.append("P is zero")
    if sym_err > symmetry_rtol:
        reasons.append(f"P is not symmetric (relative asymmetry {sym_err:.2e} > {symmetry_rtol:g})")
    Ps = 0.5 * (P + P.T)
    try:
        np.linalg.cholesky(Ps)
        chol = True
    except np.linalg.LinAlgError:
        chol = False
        reasons.append("Cholesky factorization of P failed: P is not positive definite")
    eP = np.linalg.eigvalsh(Ps)
    min_p, max_p = float(eP[0]), float(eP[-1])
    if chol and not min_p > pd_rtol * abs(max_p):
        reasons.append(
            f"P is not safely positive definite: lambda_min = {min_p:.3e}, "
            f"lambda_max = {max_p:.3e} (need ratio > {pd_rtol:g})"
        )
    PA = Ps @ A
    L = PA + PA.T  # A^T P_s + P_s A, symmetric by construction (P_s is)
    max_l = float(np.linalg.eigvalsh(L)[-1])
    lyap_scale = 2.0 * _norm2_bound(A) * float(np.abs(eP).max())
    if not max_l < -lyap_rtol * lyap_scale:
        reasons.append(
            f"A^T P + P A is not negative definite: lambda_max = {max_l:.3e} "
            f"(need < {-lyap_rtol * lyap_scale:.3e})"
        )
    residual = nan
    if Q is not None:
        Qm = np.asarray(Q, dtype=float)
        As = A + shift * np.eye(k)
        R = L + (2.0 * shift) * Ps + Qm  # A_s^T P_s + P_s A_s + Q
        denom = 2.0 * float(np.linalg.norm(As)) * float(np.linalg.norm(Ps)) + float(
            np.linalg.norm(Qm)
        )
        residual = float(np.linalg.norm(R) / denom) if denom > 0 else float(np.linalg.norm(R))
        if not residual <= residual_rtol:
            reasons.append(f"Lyapunov equation residual {residual:.2e} exceeds {residual_rtol:g}")
    return CertificateCheck(
        not reasons, tuple(reasons), sym_err, chol, min_p, max_p, max_l, residual, tol
    )


def lyapunov_certificate(
    A_reduced: np.ndarray,
    *,
    shift: float = 0.0,
    Q: np.ndarray | None = None,
    pd_rtol: float = PD_RTOL,
    lyap_rtol: float = LYAP_RTOL,
    residual_rtol: float = RESIDUAL_RTOL,
    symmetry_rtol: float = SYMMETRY_RTOL,
    schur: tuple[np.ndarray, np.ndarray] | None = None,
    solved: np.ndarray | None = None,
    margin: bool = True,
) -> Certificate:
    """Solve ``A_s^T P + P A_s = -Q`` (``A_s = A + shift I``, ``Q = I`` by default) and re-check it.

    Parameters
    ----------
    A_reduced : ndarray (k, k)
        The reduced matrix (:attr:`ReducedSystem.A`).
    shift : float
        Decay rate ``alpha >= 0`` to certify: the solution then satisfies
        ``A^T P + P A = -Q - 2 alpha P``, i.e. ``V' <= -2 alpha V``.  It
        exists iff ``alpha`` is below the rate (``-spectral abscissa``).
    Q : ndarray, optional
        Symmetric positive definite right-hand side (default identity).
    pd_rtol, lyap_rtol, residual_rtol, symmetry_rtol : float
        Re-check tolerances (:func:`check_certificate`).
    schur : (T, Z), optional
        A real Schur form ``A = Z T Z^T`` that the caller already has (``Z``
        orthogonal, ``T`` quasi-triangular; of ``A`` to within rounding): the
        equation is then solved on it, ``T_s^T Y + Y T_s = -Z^T Q Z`` by a recursive
        Bartels-Stewart substitution (:func:`_trlyap`: matrix products, with LAPACK
        ``dtrsyl`` on blocks of at most :data:`TRLYAP_LEAF` rows) and ``P = Z Y Z^T``,
        without the solver's own Schur decomposition (the dominant O(k^3) cost).  The
        re-check is the same, against ``A`` itself.
    solved : ndarray, optional
        :func:`lyapunov_on_schur` of ``schur``, already computed by the caller (for
        ``shift = 0`` and ``Q = I``; ignored otherwise): used instead of solving
        again.  The re-check is the same, against ``A``.
    margin : bool
        Compute :attr:`Certificate.margin` (a generalized symmetric eigenproblem, about
        as costly as the solve itself); False leaves it NaN, for a caller that needs
        only the verdict.

    Returns
    -------
    Certificate
        Always returned; ``valid`` (= ``check.ok``) is False, with reasons, when
        ``A`` is not Hurwitz, the solver fails, or the re-check fails.

    Notes
    -----
    ``scipy.linalg.solve_continuous_lyapunov(a, q)`` solves ``a X + X a^H = q``;
    it is called with ``a = A_s^T`` and ``q = -Q`` to get ``A_s^T X + X A_s = -Q``
    (tests/dynamics/test_dynamics.py checks this convention on a non-normal matrix).
    Bartels-Stewart: O(k^3).  The solver's answer is never trusted: see
    :func:`check_certificate`.

    Examples
    --------
    >>> cert = lyapunov_certificate(np.array([[-1.0, 5.0], [0.0, -2.0]]))
    >>> cert.valid, round(cert.min_eig_P, 4) > 0
    (True, True)
    """
    A = np.asarray(A_reduced, dtype=float)
    k = A.shape[0]
    Qm = np.eye(k) if Q is None else np.asarray(Q, dtype=float)
    As = A + shift * np.eye(k)
    method = "scipy.linalg.solve_continuous_lyapunov(A^T, -I)"
    if shift:
        method = f"scipy.linalg.solve_continuous_lyapunov((A + {shift:g} I)^T, -Q)"
    elif Q is not None:
        method = "scipy.linalg.solve_continuous_lyapunov(A^T, -Q)"
    kw = dict(
        pd_rtol=pd_rtol,
        lyap_rtol=lyap_rtol,
        residual_rtol=residual_rtol,
        symmetry_rtol=symmetry_rtol,
    )
    solver_error = None
    if schur is not None:
        method = (
            "recursive Bartels-Stewart (LAPACK dtrsyl blocks) on the given real Schur form of A"
            + (f" (shift {shift:g}, right-hand side -Q)" if shift or Q is not None else "")
        )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            X: np.ndarray
            with np.errstate(all="ignore"):
                if not k:
                    X = np.zeros((0, 0))
                elif schur is not None and solved is not None and not shift and Q is None:
                    X = np.asarray(solved, dtype=float)
                elif schur is not None:
                    X = _lyapunov_on_schur(schur, shift, Qm)
                else:
                    X = scipy.linalg.solve_continuous_lyapunov(As.T, -Qm)
        except (np.linalg.LinAlgError, ValueError, scipy.linalg.LinAlgError) as exc:
            X = np.full((k, k), np.nan)
            solver_error = f"Lyapunov solver failed: {exc}"
    if caught:
        # e.g. "eigenvalue pair whose sum is very close to zero": the re-check decides
        method += f" [solver warned: {caught[0].message}]"
    X = np.real_if_close(np.asarray(X))
    if np.iscomplexobj(X):
        X = np.full((k, k), np.nan)
    chk = check_certificate(A, X, Q=Qm, shift=shift, **kw)  # type: ignore[arg-type]
    if solver_error is not None:
        chk = CertificateCheck(
            False,
            (solver_error, *chk.reasons),
            chk.symmetry_error,
            chk.cholesky_ok,
            chk.min_eig_P,
            chk.max_eig_P,
            chk.max_eig_lyap,
            chk.residual,
            chk.tolerances,
        )
    P = 0.5 * (X + X.T)
    rate = float("nan")
    if chk.ok and k and margin:
        # largest gamma with A^T P + P A <= -2 gamma P  (generalized eigenproblem)
        L = A.T @ P + P @ A
        rate = -0.5 * float(scipy.linalg.eigh(0.5 * (L + L.T), P, eigvals_only=True)[-1])
    return Certificate(P, chk.min_eig_P, chk.max_eig_lyap, rate, method, float(shift), chk)


def lyapunov_on_schur(schur: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """``X`` with ``A^T X + X A = -I`` from a real Schur form ``A = Z T Z^T``, not re-checked.

    The solve of :func:`lyapunov_certificate` with ``schur=`` (floating-point warnings
    off, as there), for a caller that solves it ahead; hand it to that function as
    ``solved``.
    """
    with np.errstate(all="ignore"):
        return _lyapunov_on_schur(schur, 0.0, np.eye(np.shape(schur[0])[0]))


def _lyapunov_on_schur(
    schur: tuple[np.ndarray, np.ndarray], shift: float, Q: np.ndarray
) -> np.ndarray:
    """``X`` with ``A_s^T X + X A_s = -Q`` from a real Schur form ``A = Z T Z^T`` (Bartels-Stewart)."""
    T, Z = (np.asarray(m, dtype=float) for m in schur)
    k = T.shape[0]
    if T.shape != (k, k) or Z.shape != (k, k) or Q.shape != (k, k):
        raise ValueError(f"Schur form of shape {T.shape}, {Z.shape} for a {Q.shape} equation")
    Ts = T + shift * np.eye(k)
    C = -(Z.T @ Q @ Z)
    C = 0.5 * (C + C.T)  # Q is symmetric; its transformation is, to rounding
    Y = C.copy()
    try:
        _trlyap(Ts, Y, 0, k)
    except _ScaledSolve:  # a block needed dtrsyl's overflow scaling: the whole equation in one call
        (trsyl,) = scipy.linalg.get_lapack_funcs(("trsyl",), (Ts,))
        Y, scale, info = trsyl(Ts, Ts, C, trana="T", tranb="N", isgn=1)
        if info < 0:
            raise ValueError(f"dtrsyl: illegal argument {-info}") from None
        Y = Y / scale
    # dtrsyl's info = 1 (eigenvalues of T_s and -T_s close: A_s near marginal) gives a
    # perturbed solution, left to the re-check like the solver's warning
    return Z @ Y @ Z.T


#: :func:`_trlyap` solves blocks of at most this many rows and columns by one LAPACK
#: ``dtrsyl`` call each (the rest of its work is matrix products).
TRLYAP_LEAF = 64


class _ScaledSolve(Exception):
    """A ``dtrsyl`` block scaled its solution down to avoid overflow (``scale < 1``)."""


def _trsyl_block(A: np.ndarray, B: np.ndarray, D: np.ndarray) -> None:
    """``A^T Y + Y B = D`` for upper quasi-triangular ``A``, ``B`` by ``dtrsyl``, into ``D``."""
    (trsyl,) = scipy.linalg.get_lapack_funcs(("trsyl",), (A,))
    Y, scale, info = trsyl(A, B, D, trana="T", tranb="N", isgn=1)
    if info < 0:
        raise ValueError(f"dtrsyl: illegal argument {-info}")
    if scale != 1.0:
        raise _ScaledSolve
    D[...] = Y


def quasi_triangular_split(T: np.ndarray, a: int, b: int) -> int:
    """A split point of rows ``a:b`` (``b - a >= 3``) of the quasi-triangular ``T`` that keeps
    its 2 x 2 blocks whole: the middle, or one row below it when a block straddles it (also
    used by :func:`hetform.synthesis._shifted_back_substitution`)."""
    m = (a + b) // 2
    return m + 1 if T[m, m - 1] != 0.0 else m


def _trsyl(A: np.ndarray, B: np.ndarray, D: np.ndarray, a0: int, a1: int, b0: int, b1: int) -> None:
    """``A_aa^T Y + Y B_bb = D`` (``A_aa = A[a0:a1, a0:a1]``, ``B_bb = B[b0:b1, b0:b1]``, upper
    quasi-triangular), in place of ``D``: the larger side split in two, the half solved
    first folded into the other half's right-hand side by one matrix product."""
    if a1 - a0 <= TRLYAP_LEAF and b1 - b0 <= TRLYAP_LEAF:
        _trsyl_block(A[a0:a1, a0:a1], B[b0:b1, b0:b1], D)
    elif b1 - b0 >= a1 - a0:
        m = quasi_triangular_split(B, b0, b1)
        D1, D2 = D[:, : m - b0], D[:, m - b0 :]
        _trsyl(A, B, D1, a0, a1, b0, m)
        D2 -= D1 @ B[b0:m, m:b1]
        _trsyl(A, B, D2, a0, a1, m, b1)
    else:
        m = quasi_triangular_split(A, a0, a1)
        D1, D2 = D[: m - a0], D[m - a0 :]
        _trsyl(A, B, D1, a0, m, b0, b1)
        D2 -= A[a0:m, m:a1].T @ D1
        _trsyl(A, B, D2, m, a1, b0, b1)


def _trlyap(T: np.ndarray, C: np.ndarray, a: int, b: int) -> None:
    """``T_aa^T Y + Y T_aa = C`` (``T_aa = T[a:b, a:b]`` upper quasi-triangular, ``C``
    symmetric), in place of ``C``.

    Recursive Bartels-Stewart: with ``T_aa = [[T1, T12], [0, T2]]`` (split between 2 x 2
    blocks), ``T1^T Y1 + Y1 T1 = C1``, then ``T1^T Y12 + Y12 T2 = C12 - Y1 T12`` (a Sylvester
    equation, :func:`_trsyl`), ``Y21 = Y12^T``, then ``T2^T Y2 + Y2 T2 = C2 - T12^T Y12 -
    Y21 T12``; blocks of at most :data:`TRLYAP_LEAF` rows go to ``dtrsyl``.  The same
    substitution as one ``dtrsyl`` call on the whole equation, ordered so that nearly all
    of the O(k^3) work is matrix products (BLAS level 3, and numpy releases the GIL for
    them): about 4x faster at 600 rows (docs/theory.md 15.7).  Raises :class:`_ScaledSolve`
    when a block needs ``dtrsyl``'s overflow scaling (the caller then solves the whole
    equation in one call, which scales consistently).
    """
    if b - a <= TRLYAP_LEAF:
        _trsyl_block(T[a:b, a:b], T[a:b, a:b], C)
        return
    m = quasi_triangular_split(T, a, b)
    j = m - a
    C1, C12, C21, C2 = C[:j, :j], C[:j, j:], C[j:, :j], C[j:, j:]
    _trlyap(T, C1, a, m)
    T12 = T[a:m, m:b]
    C12 -= C1 @ T12
    _trsyl(T, T, C12, a, m, m, b)
    C21[...] = C12.T
    S = T12.T @ C12
    C2 -= S + S.T
    _trlyap(T, C2, m, b)


def eigenvector_certificate(
    A_reduced: np.ndarray,
    lam: np.ndarray,
    V: np.ndarray,
    *,
    pd_rtol: float = PD_RTOL,
    lyap_rtol: float = LYAP_RTOL,
    symmetry_rtol: float = SYMMETRY_RTOL,
) -> Certificate:
    """``P = (Re V V^H)^-1`` from an eigendecomposition ``A = V diag(lam) V^-1``, re-checked.

    For diagonalizable ``A``, ``A^T P + P A = V^-H (2 Re diag(lam)) V^-1`` (exactly:
    ``V V^H`` is real because the eigenvectors of a real matrix come in conjugate
    pairs), which is negative definite iff every ``Re lam < 0``; its certified rate is
    then ``-max Re lam``, the true rate.  O(k^3) in matrix products and one Cholesky
    factorization, several times cheaper than the Bartels-Stewart solve of
    :func:`lyapunov_certificate`; ``cond(P) = cond(V)^2``, so with ill-conditioned
    eigenvectors the re-check (:func:`check_certificate`) fails and the caller falls
    back to the solver.

    Parameters
    ----------
    A_reduced : ndarray (k, k)
    lam, V : ndarray
        Eigenvalues and eigenvectors of ``A_reduced`` (e.g. :func:`numpy.linalg.eig`).
    pd_rtol, lyap_rtol, symmetry_rtol : float
        Re-check tolerances (:func:`check_certificate`).

    Examples
    --------
    >>> A = np.array([[-1.0, 5.0], [0.0, -2.0]])
    >>> cert = eigenvector_certificate(A, *np.linalg.eig(A))
    >>> cert.valid, round(cert.margin, 6)
    (True, 1.0)
    """
    A = np.asarray(A_reduced, dtype=float)
    k = A.shape[0]
    method = "eigenvectors: P = (Re V V^H)^-1 with A = V diag(lambda) V^-1 (numpy.linalg.eig)"
    kw = dict(pd_rtol=pd_rtol, lyap_rtol=lyap_rtol, symmetry_rtol=symmetry_rtol)
    try:
        with np.errstate(all="ignore"):
            Gm = (V @ V.conj().T).real
            c = scipy.linalg.cho_factor(0.5 * (Gm + Gm.T))
            P = scipy.linalg.cho_solve(c, np.eye(k))
    except (np.linalg.LinAlgError, ValueError, scipy.linalg.LinAlgError) as exc:
        P = np.full((k, k), np.nan)
        method += f" [failed: {exc}]"
    P = 0.5 * (P + P.T)
    chk = check_certificate(A, P, **kw)  # type: ignore[arg-type]
    margin = -float(np.max(np.real(lam))) if chk.ok and k else float("nan")
    return Certificate(P, chk.min_eig_P, chk.max_eig_lyap, margin, method, 0.0, chk)


# ----------------------------------------------------------------- stability
def _describe(fn, *args):  # type: ignore[no-untyped-def]
    """``fn(*args)``, the slowest modes' description, or none on numerical trouble.

    A description never turns a verdict into an internal error: the eigenvalues and the
    certificate stand without it (a mode's vector can be too ill-scaled to describe).
    """
    try:
        with np.errstate(all="ignore"):
            return fn(*args)
    except (np.linalg.LinAlgError, FloatingPointError, ValueError, ZeroDivisionError):
        return ()


def _sort_eigs(w: np.ndarray) -> np.ndarray:
    return np.lexsort((-w.imag, -w.real))


def _l1_representative(x: np.ndarray, T: np.ndarray, n: int, iters: int = 100) -> np.ndarray:
    """``x - T a`` with ``a`` minimizing ``sum_i |(x - T a)_i|`` (per-agent 2-norms).

    Iteratively reweighted least squares (Weiszfeld for pure translations).  It
    picks the trivial motion that leaves as many agents as possible at rest, so
    a mode local to a few agents is reported on those agents only.
    """
    size = float(np.abs(x).max()) if x.size else 0.0
    if size == 0.0 or not np.isfinite(size):
        return x
    x = x / size  # a mode's entries can span hundreds of decades: weights must not overflow
    a = T.T @ x
    for _ in range(iters):
        r = np.sqrt((np.abs((x - T @ a).reshape(n, 2)) ** 2).sum(axis=1))
        top = float(r.max()) if r.size else 0.0
        if top == 0:
            break
        w = np.repeat(1.0 / np.maximum(r, 1e-9 * top), 2)
        try:
            a_new = np.linalg.solve(T.T @ (w[:, None] * T), T.T @ (w * x))
        except np.linalg.LinAlgError:  # keep the last representative: a description only
            break
        if not np.all(np.isfinite(a_new)):
            break
        done = float(np.linalg.norm(a_new - a)) <= 1e-12 * max(float(np.linalg.norm(a)), 1.0)
        a = a_new
        if done:
            break
    return (x - T @ a) * size


def _modes(formation: Formation, red: ReducedSystem, w: np.ndarray, V: np.ndarray, count: int):
    """Describe the first ``count`` modes by the agents that move most.

    A mode is a displacement ``Q v`` defined modulo trivial motions; it is shown
    with the trivial motion that leaves the most agents at rest (least sum of
    per-agent displacements), so "mostly C" means C moves relative to the others.
    """
    return _modes_full(formation, red.T, w, red.Q @ V[:, : 2 * count + 2], count)


def _modes_full(formation: Formation, T: np.ndarray, w: np.ndarray, X: np.ndarray, count: int):
    """:func:`_modes` from displacement vectors ``X`` (2n x k, column i for ``w[i]``)."""
    modes: list[Mode] = []
    ids = formation.ids
    for idx in range(min(len(w), X.shape[1])):
        if len(modes) >= count:
            break
        lam = complex(w[idx])
        if lam.imag < 0 and any(
            abs(m.eigenvalue - lam.conjugate()) <= 1e-9 * max(1, abs(lam)) for m in modes
        ):
            continue
        x = _l1_representative(X[:, idx], T, formation.n).reshape(formation.n, 2)
        mag = np.sqrt((np.abs(x) ** 2).sum(axis=1))
        top = float(mag.max()) if mag.size else 0.0
        if top == 0:
            continue
        rel = mag / top
        order = [i for i in np.argsort(-rel, kind="stable") if rel[i] >= MODE_AGENT_SHARE]
        agents = tuple(ids[i] for i in order)
        weights = tuple(float(rel[i]) for i in order)
        lam_s = f"{lam.real:.4g}" if lam.imag == 0 else f"{lam.real:.4g}{lam.imag:+.4g}j"
        desc = f"{lam_s}: mostly " + ", ".join(
            f"{a} ({wt:.2f})" for a, wt in zip(agents, weights, strict=True)
        )
        modes.append(Mode(lam, agents, weights, desc))
    return tuple(modes)


def _spectral_reason(abscissa: float, threshold: float) -> str:
    """Why a spectral abscissa at or above ``-threshold`` is not a stability verdict."""
    if abscissa <= threshold:
        return (
            f"a nontrivial eigenvalue has real part {abscissa:.3e}, numerically zero "
            f"(|Re| <= {threshold:.3e}): the formation is not rigid (an uncontrolled "
            "motion) or only marginally stable"
        )
    return f"an eigenvalue has positive real part (spectral abscissa {abscissa:.4g}): unstable"


def _tolerances(tol: float, equilibrium_rtol: float, zero_rtol: float) -> dict[str, float]:
    """Every tolerance a :class:`Stability` verdict used (reported with it)."""
    return {
        "tol": float(tol),
        "equilibrium_rtol": float(equilibrium_rtol),
        "zero_rtol": float(zero_rtol),
        "pd_rtol": PD_RTOL,
        "lyap_rtol": LYAP_RTOL,
        "residual_rtol": RESIDUAL_RTOL,
        "symmetry_rtol": SYMMETRY_RTOL,
    }


def stability_threshold(A: np.ndarray, tol: float = STABILITY_RTOL) -> float:
    """``tol * sqrt(|A|_1 |A|_inf)``: the absolute margin a spectral abscissa must clear.

    ``sqrt(|A|_1 |A|_inf)`` bounds ``|A|_2`` from above and costs O(N^2), so
    every module (this one, :mod:`hetform.synthesis`) can apply the same test to
    every matrix it evaluates: stable iff ``spectral abscissa < -threshold``.
    """
    if A.size == 0:
        return 0.0
    a = np.abs(A)
    return float(tol * np.sqrt(a.sum(axis=0).max() * a.sum(axis=1).max()))


def stability(
    formation: Formation,
    target: np.ndarray | Sequence,
    gains: Sequence[float] | np.ndarray | None = None,
    *,
    tol: float = STABILITY_RTOL,
    equilibrium_rtol: float = EQUILIBRIUM_RTOL,
    zero_rtol: float = ZERO_EIG_RTOL,
    certify: bool = True,
    shift: float = 0.0,
    n_modes: int = N_SLOWEST_MODES,
    structure: str = "auto",
) -> Stability:
    """Local exponential stability of the target shape, with eigenvalues and a checked certificate.

    Parameters
    ----------
    formation : Formation
    target : array_like, shape (n, 2)
        A realization of the constraints (e.g. from :mod:`hetform.geometry.shape`).
    gains : sequence of float or None
        See :func:`resolve_gains`.
    tol : float
        Relative stability margin: stable iff the nontrivial spectral abscissa
        is below ``-tol * |A_red|_2``.
    equilibrium_rtol : float
        Tolerance for the target to count as an equilibrium (see
        ``EQUILIBRIUM_RTOL``).
    zero_rtol : float
        Tolerance on ``|J T|_F / |J|_F`` (see ``ZERO_EIG_RTOL``).
    certify : bool
        Compute and re-check a Lyapunov certificate when stable.
    shift : float
        Decay-rate shift passed to :func:`lyapunov_certificate`.
    n_modes : int
        How many slowest modes to describe.
    structure : {"auto", "dense", "blocks"}
        ``dense``: the whole reduced matrix (eigenvalues, one Lyapunov certificate).
        ``blocks``: the block-triangular path (:func:`block_stability`; falls back to
        dense when the sensing digraph has several sinks, or the class is pure and the
        sink is one agent).  ``auto``: blocks when ``2n > BLOCK_AUTO_LIMIT``.

    Returns
    -------
    Stability

    Raises
    ------
    ValueError
        Missing gains or malformed target (not for an unstable formation:
        that is ``stable=False``).

    Notes
    -----
    Linearization of the closed loop (docs/theory.md): stable means every
    nontrivial eigenvalue of J has negative real part, which (J T = 0, a
    manifold of equilibria of dimension t through the target) gives local
    exponential stability of the set of trivially moved copies of the
    target.  Dense, O(n^3).

    Examples
    --------
    >>> from hetform.core.model import make_formation
    >>> f = make_formation([("A", "distance", (0, 0)), ("B", "bearing", (1, 0))],
    ...                    [("A", "B", None, 2.0), ("B", "A", None, 3.0)])
    >>> s = stability(f, f.sketch())
    >>> s.certified, [round(z.real, 6) for z in s.eigenvalues]
    (True, [-2.0, -3.0])
    """
    if structure not in ("auto", "dense", "blocks"):
        raise ValueError(f"structure must be auto, dense or blocks, not {structure!r}")

    def blocks() -> Stability | None:
        return block_stability(
            formation,
            target,
            gains,
            tol=tol,
            equilibrium_rtol=equilibrium_rtol,
            zero_rtol=zero_rtol,
            certify=certify,
            shift=shift,
            n_modes=n_modes,
        )

    if structure == "blocks" or (structure == "auto" and 2 * formation.n > BLOCK_AUTO_LIMIT):
        out = blocks()
        if out is not None:
            return out
    red = reduced_matrix(formation, target, gains)
    ea = _edge_arrays(formation, gains, target)
    tgt = _as_positions(formation, target, "target")
    reasons: list[str] = []

    u = velocity(formation, tgt, gains, tgt)
    lengths = np.where(ea.is_dist, ea.dstar, ea.zstar)
    vscale = float(np.max(np.abs(ea.gains) * lengths)) if formation.m else 0.0
    umax = float(np.abs(u).max()) if u.size else 0.0
    eq_res = umax / vscale if vscale > 0 else umax
    if not eq_res <= equilibrium_rtol:
        reasons.append(
            f"the target is not an equilibrium of the closed loop (relative velocity "
            f"{eq_res:.2e} > {equilibrium_rtol:g}): it does not satisfy the constraints"
        )
    normJ = float(np.linalg.norm(red.J))
    if not red.invariance_residual <= zero_rtol * max(normJ, np.finfo(float).tiny):
        if normJ > 0:
            reasons.append(
                "trivial motions are not in the kernel of J "
                f"(|J T| = {red.invariance_residual:.2e}, |J| = {normJ:.2e}): "
                "the reduction is invalid"
            )

    A = red.A
    k = A.shape[0]
    if k:
        w, V = np.linalg.eig(A)
        order = _sort_eigs(w)
        w, V = w[order], V[:, order]
        abscissa = float(w.real.max())
    else:
        w, V = np.zeros(0, complex), np.zeros((0, 0), complex)
        abscissa = float("-inf")
    threshold = stability_threshold(A, tol)
    spectral_ok = abscissa < -threshold
    if not spectral_ok:
        reasons.append(_spectral_reason(abscissa, threshold))
    stable = spectral_ok and not reasons

    cert = None
    if stable and certify:
        cert = lyapunov_certificate(A, shift=shift)
        if not cert.valid:
            reasons.extend(f"certificate re-check: {r}" for r in cert.check.reasons)
    elif stable and not certify:
        reasons.append("no certificate requested")
    certified = bool(stable and cert is not None and cert.valid)
    if structure == "auto" and stable and cert is not None and not cert.valid:
        # One Lyapunov matrix of a very non-normal A can fail its re-check (cond P ~ 1e12)
        # where the strongly connected blocks' own certificates, each re-checked, pass: the
        # block-triangular structure then certifies the same spectrum.
        blk = blocks()  # certify is True here (a certificate was computed)
        if blk is not None and blk.certified:
            return blk

    modes = _describe(_modes, formation, red, w, V, n_modes) if k else ()
    tolerances = _tolerances(tol, equilibrium_rtol, zero_rtol)
    return Stability(
        spectral_abscissa=abscissa,
        rate=-abscissa,
        stable=bool(stable),
        eigenvalues=tuple(complex(z) for z in w),
        slowest_modes=modes,
        trivial_dim=red.trivial_dim,
        zero_eigs_check=red.invariance_residual,
        certificate=cert,
        certified=certified,
        tol=float(tol),
        threshold=float(threshold),
        equilibrium_residual=float(eq_res),
        reasons=tuple(reasons),
        tolerances=tolerances,
    )


# ------------------------------------------------------- block-triangular path
def _equilibrium_residual(formation: Formation, tgt: np.ndarray, gains, ea: _EdgeArrays) -> float:
    u = velocity(formation, tgt, gains, tgt)
    lengths = np.where(ea.is_dist, ea.dstar, ea.zstar)
    vscale = float(np.max(np.abs(ea.gains) * lengths)) if formation.m else 0.0
    umax = float(np.abs(u).max()) if u.size else 0.0
    return umax / vscale if vscale > 0 else umax


def _components(formation: Formation) -> tuple[list[list[int]], list[set[int]]]:
    """SCCs of the sensing digraph in topological order (upstream first) and their successors."""
    import scipy.sparse.csgraph

    n = formation.n
    tails = np.array([e.tail for e in formation.edges], dtype=int)
    heads = np.array([e.head for e in formation.edges], dtype=int)
    adj = scipy.sparse.coo_array((np.ones(len(tails)), (tails, heads)), shape=(n, n)).tocsr()
    nc, lab = scipy.sparse.csgraph.connected_components(adj, directed=True, connection="strong")
    succ: list[set[int]] = [set() for _ in range(nc)]
    for t, h in zip(tails, heads):
        if lab[t] != lab[h]:
            succ[lab[t]].add(int(lab[h]))
    indeg = [0] * nc
    for c in range(nc):
        for d in succ[c]:
            indeg[d] += 1
    order = [c for c in range(nc) if indeg[c] == 0]
    i = 0
    while i < len(order):
        for d in sorted(succ[order[i]]):
            indeg[d] -= 1
            if indeg[d] == 0:
                order.append(d)
        i += 1
    members: list[list[int]] = [[] for _ in range(nc)]
    for a in range(n):
        members[lab[a]].append(a)
    pos = {c: j for j, c in enumerate(order)}
    return [members[c] for c in order], [{pos[d] for d in succ[c]} for c in order]


def largest_component(formation: Formation) -> int:
    """Agents in the largest strongly connected component of the sensing digraph (O(n + m))."""
    return max((len(b) for b in _components(formation)[0]), default=0)


def _generators(p: np.ndarray, center: np.ndarray, formation_class: str) -> np.ndarray:
    """Raw trivial-motion generators (2n x t) at positions ``p``, rotation/scaling about ``center``."""
    n = len(p)
    cols = [np.tile([1.0, 0.0], n), np.tile([0.0, 1.0], n)]
    c = p - center
    if formation_class == "distance-only":
        cols.append(np.column_stack([-c[:, 1], c[:, 0]]).ravel())
    elif formation_class == "bearing-only":
        cols.append(c.ravel())
    return np.column_stack(cols)


def _coords(blocks: list[list[int]]) -> np.ndarray:
    return np.array([2 * a + d for b in blocks for a in b for d in (0, 1)], dtype=int)


def block_stability(
    formation: Formation,
    target: np.ndarray | Sequence,
    gains: Sequence[float] | np.ndarray | None = None,
    *,
    tol: float = STABILITY_RTOL,
    equilibrium_rtol: float = EQUILIBRIUM_RTOL,
    zero_rtol: float = ZERO_EIG_RTOL,
    certify: bool = True,
    shift: float = 0.0,
    n_modes: int = N_SLOWEST_MODES,
) -> Stability | None:
    """:func:`stability` over the strongly connected components: O(sum of block sizes cubed).

    Agent ``i``'s rows of J involve only ``i`` and the agents it measures, so in an
    order of the SCCs with the upstream ones first and the sink last, J is block
    upper triangular.  With the sink's trivial part ``E x_S`` (the trivial motion
    with the parameters of the orthogonal projection of ``x_S`` on the sink's
    trivial motions, extended to every agent), the coordinates ``z_N = x_N - E_N x_S``
    (every non-sink agent) and ``y_S = Q_S^T x_S`` are coordinates of the quotient by
    the trivial motions, in which the reduced matrix is block upper triangular::

        A~ = [[J_NN, J_NS Q_S - E_N J_SS Q_S], [0, Q_S^T J_SS Q_S]]

    (``J E = 0`` at an equilibrium).  Its spectrum is the union of the diagonal
    blocks' spectra: each non-sink component's ``J_ii`` and the reduced sink block.
    Evidence: each diagonal block gets a Lyapunov certificate re-checked by
    :func:`check_certificate`; a block upper triangular matrix whose diagonal blocks
    are Hurwitz is Hurwitz, so this certifies the spectral verdict.  A block-diagonal
    ``P`` is not a certificate of the triangular whole in general; up to
    :data:`COMPOSE_LIMIT` reduced coordinates the function also composes
    ``P = blockdiag(c_i P_i)`` with weights from the downstream end (each new
    upstream block's ``c_i = mu / (2 |P_i A~_i,tail|^2)``, ``mu`` a lower bound of
    ``lambda_min(-(A~^T P + P A~))`` of the blocks already composed) and re-checks it
    on ``A~`` densely; it is reported as ``certificate`` only when it passes.

    The stability threshold is ``tol * sqrt(|J|_1 |J|_inf)`` of the full (sparse)
    Jacobian.  Returns None (use the dense path) when the sensing digraph has more
    than one sink component, or the class is pure and the sink is a single agent.
    """
    n = formation.n
    tgt = _as_positions(formation, target, "target")
    cls = formation.formation_class
    blocks, succ = _components(formation)
    sinks = [i for i, sc in enumerate(succ) if not sc]
    if n < 2 or len(sinks) != 1 or (cls != "heterogeneous" and len(blocks[-1]) == 1):
        return None
    ea = _edge_arrays(formation, gains, target)
    reasons: list[str] = []
    eq_res = _equilibrium_residual(formation, tgt, gains, ea)
    if not eq_res <= equilibrium_rtol:
        reasons.append(
            f"the target is not an equilibrium of the closed loop (relative velocity "
            f"{eq_res:.2e} > {equilibrium_rtol:g}): it does not satisfy the constraints"
        )
    J = scipy.sparse.csr_array(jacobian(formation, tgt, gains, sparse=True))
    T = trivial_basis(tgt, cls)
    inv = float(np.linalg.norm(J @ T))
    normJ = float(scipy.sparse.linalg.norm(J)) if J.nnz else 0.0
    if not inv <= zero_rtol * max(normJ, np.finfo(float).tiny) and normJ > 0:
        reasons.append(
            "trivial motions are not in the kernel of J "
            f"(|J T| = {inv:.2e}, |J| = {normJ:.2e}): the reduction is invalid"
        )
    absJ = abs(J)
    threshold = (
        float(tol * np.sqrt(float(absJ.sum(axis=0).max()) * float(absJ.sum(axis=1).max())))
        if J.nnz
        else 0.0
    )
    S = blocks[-1]
    cs = _coords([S])
    TS = trivial_basis(tgt[S], cls)
    full, _ = np.linalg.qr(TS, mode="complete")
    QS = full[:, TS.shape[1] :]
    diag: list[np.ndarray] = []
    for b in blocks[:-1]:
        c = _coords([b])
        diag.append(J[c][:, c].toarray())
    JSS = J[cs][:, cs].toarray()
    diag.append(QS.T @ JSS @ QS)
    eig: list[tuple[np.ndarray, np.ndarray]] = [np.linalg.eig(A) for A in diag]
    w_all = np.concatenate([w for w, _ in eig]) if eig else np.zeros(0, complex)
    order = _sort_eigs(w_all)
    w_sorted = w_all[order]
    abscissa = float(w_sorted.real.max()) if w_sorted.size else float("-inf")
    spectral_ok = abscissa < -threshold
    if not spectral_ok:
        reasons.append(_spectral_reason(abscissa, threshold))
    stable = spectral_ok and not reasons
    certs: tuple[Certificate, ...] = ()
    cert: Certificate | None = None
    if stable and certify:
        certs = tuple(lyapunov_certificate(A, shift=shift) for A in diag)
        bad = [i for i, c in enumerate(certs) if not c.valid]
        for i in bad[:3]:
            names = ", ".join(formation.agents[a].id for a in blocks[i][:5])
            reasons.extend(
                f"certificate re-check of the block of {names}: {r}" for r in certs[i].check.reasons
            )
        if not bad and sum(A.shape[0] for A in diag) <= COMPOSE_LIMIT:
            cert = _compose(formation, tgt, J, blocks, QS, TS, diag, certs, cls)
    elif stable and not certify:
        reasons.append("no certificate requested")
    certified = bool(stable and certs and all(c.valid for c in certs))
    modes = _describe(
        _block_modes, formation, J, T, blocks, QS, TS, eig, w_all, order, n_modes, tgt, cls
    )
    tolerances = _tolerances(tol, equilibrium_rtol, zero_rtol)
    return Stability(
        spectral_abscissa=abscissa,
        rate=-abscissa,
        stable=bool(stable),
        eigenvalues=tuple(complex(z) for z in w_sorted),
        slowest_modes=modes,
        trivial_dim=T.shape[1],
        zero_eigs_check=inv,
        certificate=cert,
        certified=certified,
        tol=float(tol),
        threshold=threshold,
        equilibrium_residual=float(eq_res),
        reasons=tuple(reasons),
        tolerances=tolerances,
        evidence="blocks",
        block_certificates=certs,
        block_agents=tuple(tuple(b) for b in blocks),
    )


def _triangular(
    J: scipy.sparse.csr_array,
    tgt: np.ndarray,
    blocks: list[list[int]],
    QS: np.ndarray,
    TS: np.ndarray,
    cls: str,
) -> np.ndarray:
    """The block upper triangular reduced matrix ``A~`` (dense) of :func:`block_stability`."""
    S = blocks[-1]
    cn, cs = _coords(blocks[:-1]), _coords([S])
    center = tgt[S].mean(axis=0)
    GS = _generators(tgt[S], center, cls)
    GN = _generators(tgt[[a for b in blocks[:-1] for a in b]], center, cls)
    EN = GN @ np.linalg.pinv(GS)
    JSS = J[cs][:, cs].toarray()
    top = np.hstack([J[cn][:, cn].toarray(), J[cn][:, cs].toarray() @ QS - EN @ JSS @ QS])
    bottom = np.hstack([np.zeros((QS.shape[1], len(cn))), QS.T @ JSS @ QS])
    return np.vstack([top, bottom])


def _compose(
    formation: Formation,
    tgt: np.ndarray,
    J: scipy.sparse.csr_array,
    blocks: list[list[int]],
    QS: np.ndarray,
    TS: np.ndarray,
    diag: list[np.ndarray],
    certs: tuple[Certificate, ...],
    cls: str,
) -> Certificate | None:
    """``P = blockdiag(c_i P_i)`` for the triangular ``A~``, re-checked; None if it fails."""
    At = _triangular(J, tgt, blocks, QS, TS, cls)
    sizes = [A.shape[0] for A in diag]
    starts = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
    c = np.ones(len(diag))
    # lambda_min(-L) of the last block alone: -L_BB = Q_B + 2 shift P_B >= I (Q = I)
    mu = 1.0
    for i in range(len(diag) - 2, -1, -1):
        a, b = starts[i], starts[i + 1]
        beta = float(np.linalg.norm(certs[i].P @ At[a:b, b:], 2))
        ci = mu if beta == 0 else mu / (2.0 * beta**2)
        c[i] = ci
        mu = 0.5 * ((ci + mu) - np.sqrt((ci - mu) ** 2 + 4.0 * ci**2 * beta**2))
        if not mu > 0:
            return None
    P = np.zeros_like(At)
    for i, cert in enumerate(certs):
        a, b = starts[i], starts[i + 1]
        P[a:b, a:b] = c[i] * cert.P
    chk = check_certificate(At, P)
    if not chk.ok:
        return None
    L = At.T @ P + P @ At
    margin = -0.5 * float(scipy.linalg.eigh(0.5 * (L + L.T), P, eigvals_only=True)[-1])
    return Certificate(
        P,
        chk.min_eig_P,
        chk.max_eig_lyap,
        margin,
        "blockdiag(c_i P_i) of the SCC blocks' certificates, in the block-triangular "
        "coordinates (z_N, y_S); re-checked on the whole",
        0.0,
        chk,
    )


def _block_modes(
    formation: Formation,
    J: scipy.sparse.csr_array,
    T: np.ndarray,
    blocks: list[list[int]],
    QS: np.ndarray,
    TS: np.ndarray,
    eig: list[tuple[np.ndarray, np.ndarray]],
    w_all: np.ndarray,
    order: np.ndarray,
    count: int,
    tgt: np.ndarray,
    cls: str,
) -> tuple[Mode, ...]:
    """The slowest modes as displacements of every agent (eigenvectors of the triangular J).

    For an eigenvalue of block ``i`` the eigenvector of J is zero downstream of ``i``,
    the block's own eigenvector on ``i`` (``Q_S v`` for the sink) and, upstream, the
    solution of ``(lambda I - J_UU) x_U = J_Ui x_i`` (sparse).
    """
    import scipy.sparse.linalg

    n = formation.n
    owner = np.concatenate([np.full(len(w), i) for i, (w, _) in enumerate(eig)])
    local = np.concatenate([np.arange(len(w)) for w, _ in eig])
    ws: list[complex] = []
    X: list[np.ndarray] = []
    for idx in order[: 2 * count + 2]:
        i, j = int(owner[idx]), int(local[idx])
        lam = complex(w_all[idx])
        v = eig[i][1][:, j]
        if i == len(blocks) - 1:
            # the eigenvector of J_SS: Q_S v plus the trivial part T_S g, g = T_S^T J_SS Q_S v / lam
            cs = _coords([blocks[i]])
            JQv = J[cs][:, cs] @ (QS @ v)
            v = QS @ v + (TS @ (TS.T @ JQv)) / lam if lam != 0 else QS @ v
        x = np.zeros(2 * n, complex)
        ci = _coords([blocks[i]])
        x[ci] = v
        up = _coords(blocks[:i])
        if up.size:
            Juu = J[up][:, up].astype(complex)
            rhs = J[up][:, ci] @ v
            M = (lam * scipy.sparse.identity(up.size, format="csc") - Juu).tocsc()
            try:
                # the blocks are in topological order, so M is block upper triangular as
                # it stands: the natural column order has no fill-in (O(nnz)); COLAMD's
                # reordering fills it in (seconds at 10,000 agents)
                x[up] = scipy.sparse.linalg.spsolve(M, rhs, permc_spec="NATURAL")
            except RuntimeError:  # singular: lambda also an eigenvalue upstream
                continue
        ws.append(lam)
        X.append(x)
    if not X:
        return ()
    Xm = np.column_stack(X)
    return _modes_full(formation, T, np.array(ws), Xm, count)
