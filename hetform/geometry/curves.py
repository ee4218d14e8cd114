"""The curves a constraint restricts an agent to, and where two of them meet.

With the other end of an edge placed, the edge restricts the new agent to a circle (a
distance constraint, whichever agent controls it) or an open ray (a bearing constraint).
Two curves meet in 0, 1 or 2 points (:func:`intersect`), or -- two overlapping parallel
rays -- in a whole piece of line (:class:`Continuum`).
"""

from __future__ import annotations

import numpy as np

from hetform.core.model import DISTANCE, Edge
from hetform.geometry.constraints import CONSTRAINT_TOL, EPS

__all__ = ["DOUBLE_ROOT_ULPS", "Continuum", "edge_curve", "intersect"]

#: Two roots of an intersection closer than this (relative to the scale of the problem,
#: squared: a discriminant within ``DOUBLE_ROOT_ULPS * eps * scale^2`` of 0) are one double
#: root (a tangency): the discriminant of an exact tangency is rounding noise, and its
#: square root (~1e-8 scale) must not split one point into two.
DOUBLE_ROOT_ULPS = 64.0


def edge_curve(e: Edge, new: int, p: np.ndarray) -> tuple[str, np.ndarray, np.ndarray | float]:
    """The curve that edge ``e`` restricts agent ``new`` to, given the other end placed.

    Returns ``("circle", centre, radius)`` or ``("ray", origin, direction)``
    where the ray is open (``t > 0``).
    """
    other = e.head if e.tail == new else e.tail
    c = p[other]
    if e.kind == DISTANCE:
        assert e.distance is not None
        return ("circle", c, float(e.distance))
    assert e.bearing is not None
    g = np.asarray(e.bearing, dtype=float)
    # tail -> head bearing g: p_head - p_tail = t g.  new is the head: p_new = c + t g;
    # new is the tail: p_new = c - t g.
    return ("ray", c, g if e.head == new else -g)


class Continuum:
    """A whole piece of line that satisfies two constraints: overlapping parallel bearing rays.

    The points ``origin + t direction`` for ``0 < t < length`` (``length`` may be inf).
    """

    __slots__ = ("direction", "length", "origin")

    def __init__(self, origin: np.ndarray, direction: np.ndarray, length: float) -> None:
        self.origin, self.direction, self.length = origin, direction, length

    def point_near(self, q: np.ndarray | None, scale: float) -> np.ndarray:
        """The point of the open piece nearest ``q`` (its middle, or ``scale`` along it, if none)."""
        if q is not None:
            t = float((q - self.origin) @ self.direction)
        else:
            t = 0.5 * self.length if np.isfinite(self.length) else scale
        lo = 1e-6 * (self.length if np.isfinite(self.length) else scale)
        hi = self.length - lo if np.isfinite(self.length) else np.inf
        return self.origin + min(max(t, lo), hi) * self.direction


def intersect(a: tuple, b: tuple, scale: float) -> list[np.ndarray] | Continuum:
    """Points on both curves (circle/circle, circle/ray, ray/ray); [] if none or degenerate.

    A tangency gives its one double root: a discriminant within ``DOUBLE_ROOT_ULPS * eps``
    of the squared scale of its terms is zero, the tolerance widened by
    ``1 + |p| / scale`` for shapes far from the origin (their inputs are known to
    ``eps |p|``); so are two rays within that of parallel.  Two overlapping parallel rays give a
    :class:`Continuum`.
    """
    eps = 1e-12 * scale
    if a[0] == "ray" and b[0] == "circle":
        a, b = b, a
    if a[0] == "circle" and b[0] == "circle":
        c1, r1 = a[1], a[2]
        c2, r2 = b[1], b[2]
        dvec = c2 - c1
        dd = float(np.hypot(*dvec))
        if dd <= eps:
            return []  # concentric: no point or a whole circle
        x = (dd * dd + r1 * r1 - r2 * r2) / (2 * dd)
        h2 = r1 * r1 - x * x
        u = dvec / dd
        perp = np.array([-u[1], u[0]])
        if h2 < -((CONSTRAINT_TOL * max(r1, r2)) ** 2) * 4:
            return []
        # rounding of h2: that of x (eps (dd^2 + r1^2 + r2^2) / dd) times 2 x, plus r1^2's;
        # far from the origin every input is known only to eps |p| (``far``)
        far = 1.0 + float(max(np.hypot(*c1), np.hypot(*c2))) / scale
        noise = DOUBLE_ROOT_ULPS * EPS * far * (dd * dd + r1 * r1 + r2 * r2) * (1.0 + abs(x) / dd)
        base = c1 + x * u
        if h2 <= noise:
            return [base]
        h = float(np.sqrt(h2))
        return [base + h * perp, base - h * perp]
    if a[0] == "circle" and b[0] == "ray":
        c, r = a[1], a[2]
        o, g = b[1], b[2]
        # |o + t g - c|^2 = r^2, |g| = 1:  t^2 + 2 t g.(o-c) + |o-c|^2 - r^2 = 0
        w = o - c
        bq = float(g @ w)
        ww = float(w @ w)
        cq = ww - r * r
        disc = bq * bq - cq
        if disc < -((CONSTRAINT_TOL * r) ** 2) * 4:
            return []
        # disc's rounding: eps (|w|^2 + r^2), times ``far`` (a bearing derived from positions
        # far from the origin is known to eps |p| / |z|)
        far = 1.0 + float(max(np.hypot(*o), np.hypot(*c))) / scale
        noise = DOUBLE_ROOT_ULPS * EPS * far * (ww + r * r)
        ts = [-bq] if disc <= noise else [-bq - float(np.sqrt(disc)), -bq + float(np.sqrt(disc))]
        return [o + t * g for t in ts if t > eps]
    # ray / ray
    o1, g1 = a[1], a[2]
    o2, g2 = b[1], b[2]
    den = g1[0] * (-g2[1]) - g1[1] * (-g2[0])
    rhs = o2 - o1
    # directions derived from positions far from the origin are known to eps |p| / |z|
    tol = DOUBLE_ROOT_ULPS * EPS * (1.0 + float(max(np.hypot(*o1), np.hypot(*o2))) / scale)
    if abs(den) <= tol:
        # parallel rays: none, or (on one line) a common piece -- a continuum of points
        dist = float(np.hypot(*rhs))
        if abs(g1[0] * rhs[1] - g1[1] * rhs[0]) > tol * (dist + scale):
            return []
        t2 = float(g1 @ rhs)  # o2 = o1 + t2 g1 on the line
        if float(g1 @ g2) > 0:  # same direction: the ray from the origin further along
            return Continuum(o2, g1, np.inf) if t2 >= 0 else Continuum(o1, g1, np.inf)
        if t2 > eps:  # opposite directions, facing each other: the open segment between
            return Continuum(o1, g1, t2)
        return []
    t1 = (rhs[0] * (-g2[1]) - rhs[1] * (-g2[0])) / den
    t2 = (g1[0] * rhs[1] - g1[1] * rhs[0]) / den
    if t1 <= eps or t2 <= eps:
        return []
    return [o1 + t1 * g1]
