"""Verdicts do not depend on how a formation is written down.

Relabelling and reordering the agents, reordering the edges and translating the
sketch are not changes of the formation: every verdict (ranks, persistence,
leaders, number of realizations, spectral abscissa) must be the same.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from hetform.analyses.check import check_formation
from hetform.analyses.generate import grow
from hetform.core.model import make_formation
from hetform.dynamics import stability


def _rewrite(f, perm, edge_perm, shift):
    """The same formation with agents renamed X<k> in order ``perm``, edges reordered, moved."""
    new_id = {f.ids[old]: f"X{k}" for k, old in enumerate(perm)}
    agents = [
        (
            new_id[f.ids[old]],
            f.agents[old].sensing,
            (f.agents[old].position[0] + shift[0], f.agents[old].position[1] + shift[1]),
        )
        for old in perm
    ]
    edges = []
    for k in edge_perm:
        e = f.edges[k]
        value = e.distance if e.kind == "distance" else e.bearing
        edges.append((new_id[f.ids[e.tail]], new_id[f.ids[e.head]], value, e.gain))
    return make_formation(agents, edges, name=f.name), new_id


@settings(max_examples=25, deadline=None)
@given(
    n=st.integers(min_value=3, max_value=9),
    seed=st.integers(min_value=0, max_value=10_000),
    data=st.data(),
)
def test_check_is_invariant_under_relabelling_reordering_and_translation(n, seed, data):
    f = grow(n, seed=seed, interconnection_share=0.5, gains=1.0, certify=False)
    perm = data.draw(st.permutations(range(n)))
    edge_perm = data.draw(st.permutations(range(f.m)))
    shift = (data.draw(st.floats(-50, 50)), data.draw(st.floats(-50, 50)))
    g, new_id = _rewrite(f, perm, edge_perm, shift)
    a, b = check_formation(f), check_formation(g)
    assert a.generic.rank == b.generic.rank and a.generic.rigid == b.generic.rigid
    assert a.infinitesimal.rank == b.infinitesimal.rank
    assert a.persistence.persistent == b.persistence.persistent
    assert a.persistence.structure == b.persistence.structure
    assert sorted(new_id[f.ids[i]] for i in a.persistence.leaders) == sorted(
        g.ids[i] for i in b.persistence.leaders
    )
    assert a.shape.count == b.shape.count
    # the selected shape is the same up to the translation
    pa = {new_id[f.ids[i]]: a.shape.positions[i] for i in range(n)}
    pb = {g.ids[i]: b.shape.positions[i] for i in range(n)}
    for k in pa:
        assert np.allclose(pa[k] + np.array(shift), pb[k], atol=1e-6 * (1 + math.hypot(*shift)))
    sa = stability(f, a.shape.positions, [1.0] * f.m, certify=False)
    sb = stability(g, b.shape.positions, [1.0] * g.m, certify=False)
    assert math.isclose(sa.spectral_abscissa, sb.spectral_abscissa, rel_tol=1e-7, abs_tol=1e-10)
