"""Hypothesis strategy for balanced digraphs (in-degree = out-degree at every agent).

Construction, not rejection (as in :mod:`consensus_verify.testing.strategies`): a weighted
digraph is balanced iff it is a non-negative sum of directed cycles (every cycle adds the
same weight to the in- and the out-degree of each node on it; the converse is the cycle
decomposition of a circulation). The strategy draws a Hamiltonian cycle through a random
ordering of the agents (so the digraph is strongly connected and its mirror graph is
connected) and adds a few more cycles on random subsets. It shrinks towards the unweighted
directed ring ``1 -> 2 -> ... -> n -> 1``.

Convention: ``a_ij > 0`` when agent ``i`` receives from ``j``, as in
:mod:`consensus_verify.graphs`.

    from hypothesis import given
    from consensus_verify.testing.balanced import balanced_digraphs

    @given(balanced_digraphs(max_nodes=5, weighted=True))
    def test_rate(adjacency): ...
"""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st
from hypothesis.strategies import DrawFn, SearchStrategy
from numpy.typing import NDArray

__all__ = ["balanced_digraphs"]

FloatArray = NDArray[np.float64]

#: Cycle weights: small and simple, the first (1.0) is what a failing example shrinks to.
_WEIGHTS = (1.0, 2.0, 0.5, 3.0, 0.25)


@st.composite
def _balanced(draw: DrawFn, min_nodes: int, max_nodes: int, weighted: bool, max_extra: int) -> FloatArray:
    n = draw(st.integers(min_nodes, max_nodes))
    order = draw(st.permutations(range(n)))
    adj = np.zeros((n, n))
    weight = st.sampled_from(_WEIGHTS) if weighted else st.just(1.0)

    def add_cycle(nodes: list[int], w: float) -> None:
        for k, sender in enumerate(nodes):
            receiver = nodes[(k + 1) % len(nodes)]
            adj[receiver, sender] += w  # edge sender -> receiver: receiver receives from sender

    add_cycle(list(order), draw(weight))
    for _ in range(draw(st.integers(0, max_extra))):
        size = draw(st.integers(2, n))
        nodes = draw(st.permutations(range(n)))[:size]
        add_cycle(list(nodes), draw(weight))
    return adj


def balanced_digraphs(
    min_nodes: int = 2, max_nodes: int = 6, *, weighted: bool = False, max_extra_cycles: int = 3
) -> SearchStrategy[FloatArray]:
    """Strongly connected balanced digraphs with ``min_nodes..max_nodes`` agents (adjacency).

    A sum of directed cycles: one through all agents plus up to ``max_extra_cycles`` on
    random subsets (a 2-cycle is an undirected edge). ``weighted`` draws cycle weights
    from a short list (1, 2, 0.5, 3, 0.25); otherwise every cycle has weight 1 (entries
    are then small integers, overlapping cycles add up).
    """
    if not (isinstance(min_nodes, int) and isinstance(max_nodes, int)) or not 2 <= min_nodes <= max_nodes:
        raise ValueError(f"need integers 2 <= min_nodes <= max_nodes, got {min_nodes}, {max_nodes}")
    if not isinstance(max_extra_cycles, int) or max_extra_cycles < 0:
        raise ValueError(f"max_extra_cycles must be a non-negative integer, got {max_extra_cycles!r}")
    return _balanced(min_nodes, max_nodes, weighted, max_extra_cycles)
