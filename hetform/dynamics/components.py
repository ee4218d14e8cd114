"""Strongly connected components of the sensing digraph (scipy), the one non-incremental SCC code."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hetform.core.model import Formation


def strong_components(formation: Formation) -> tuple[list[list[int]], list[set[int]]]:
    """SCCs of the sensing digraph in topological order (upstream first) and their successors."""
    tails = [e.tail for e in formation.edges]
    heads = [e.head for e in formation.edges]
    return digraph_components(formation.n, tails, heads)


def digraph_components(
    n: int, tails: Sequence[int], heads: Sequence[int]
) -> tuple[list[list[int]], list[set[int]]]:
    """SCCs of the digraph on ``0..n-1`` with edges ``tails[i] -> heads[i]``: the components
    (agents ascending) in topological order (upstream first, ties by component label) and
    each one's successor components.  O(n + m) (scipy's ``connected_components``).

    The one strongly-connected-component code besides the incremental
    :class:`hetform.synthesis.components.ComponentTracker` (which keeps them as agents join);
    both are tested against networkx and against each other at every merge step
    (``tests/synthesis/test_components.py``).
    """
    import scipy.sparse.csgraph

    t = np.asarray(tails, dtype=int)
    h = np.asarray(heads, dtype=int)
    adj = scipy.sparse.coo_array((np.ones(len(t)), (t, h)), shape=(n, n)).tocsr()
    nc, lab = scipy.sparse.csgraph.connected_components(adj, directed=True, connection="strong")
    succ: list[set[int]] = [set() for _ in range(nc)]
    for a, b in zip(t, h):
        if lab[a] != lab[b]:
            succ[lab[a]].add(int(lab[b]))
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
    return max((len(b) for b in strong_components(formation)[0]), default=0)
