"""Graph computations: zeta and a(L) on large sparse digraphs, dense a(L), the n = 6 enumeration.

Run alone with ``pytest benchmarks/bench_graphs.py --benchmark-json=out.json`` (or
``nox -s bench``). Nothing here asserts a time; each benchmark records, through the
``record`` fixture of ``benchmarks/conftest.py``, a ratio and its target, and puts the
seconds per edge into ``benchmark.extra_info``. Correctness *is* asserted: zeta's
residual, a(L) against a closed form or a Rayleigh-quotient bound, the enumeration's
integer equations -- a fast wrong answer is not a result.

Graphs:

* ``expander``: a random Hamiltonian cycle plus ``2n`` uniformly random extra edges
  (unit weights, seeded): large reverse-Cuthill-McKee envelope, well separated
  ``a(L)`` -- the Krylov paths (BiCGSTAB for zeta, deflated Lanczos for ``a(L)``).
* ``cycle``: the directed n-cycle, ``a(L) = 2 sin^2(pi/n)`` (tiny), thin envelope --
  the envelope-LU paths (direct solve for zeta, grounded shift-invert for ``a(L)``).

Targets: "near linear in edges" is read as: seconds per edge at ``10^5`` nodes at
most 4x that at ``10^4`` (Lanczos needs a few more iterations as the bottom of the
spectrum crowds); ``10^4`` nodes within 5 s; the n = 6 enumeration within 2 s.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
import scipy.sparse as sp

from consensus_verify import graphs

PUBLISHED_ZETA = [0.5833, 0.25, 0.25, 0.5, 0.4167, 0.3333]  # Arsal et al. (2024), Sec. 4


def expander(n: int, seed: int = 0) -> sp.csr_array:
    rng = np.random.default_rng(seed)
    perm = rng.permutation(n)
    r = np.r_[perm, rng.integers(0, n, 2 * n)]
    c = np.r_[np.roll(perm, 1), rng.integers(0, n, 2 * n)]
    keep = r != c
    adj = sp.csr_array((np.ones(int(keep.sum())), (r[keep], c[keep])), shape=(n, n))
    adj.sum_duplicates()
    adj.data[:] = 1.0
    return adj


def cycle(n: int) -> sp.csr_array:
    i = np.arange(n)
    return sp.csr_array((np.ones(n), (i, (i + 1) % n)), shape=(n, n))


def _zeta_and_a(L: Any) -> tuple[np.ndarray, float]:
    zeta = graphs.left_null_vector(L, "sum")
    return zeta, graphs.algebraic_connectivity(L, zeta)


def _check(L: Any, zeta: np.ndarray, a: float, exact: float | None) -> None:
    colsum = np.asarray(abs(L).sum(axis=0)).ravel().max()
    assert np.max(np.abs(L.T @ zeta)) <= 1e-9 * zeta.max() * colsum
    if exact is not None:
        assert a == pytest.approx(exact, abs=1e-12)
    else:  # a(L) is a constrained minimum: a random feasible direction cannot beat it
        x = np.random.default_rng(1).normal(size=L.shape[0])
        x -= zeta * (zeta @ x) / (zeta @ zeta)
        lhat = graphs.symmetrized_laplacian(L, zeta)
        assert 0 < a <= (x @ (lhat @ x)) / (x @ (zeta * x))


def _timed(fn: Callable[[], Any]) -> tuple[Any, float]:
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


@pytest.mark.parametrize("kind", ["expander", "cycle"])
def test_sparse_10k(benchmark: Any, record: Callable[..., None], kind: str) -> None:
    """zeta + a(L) of a 10^4-node strongly connected sparse digraph."""
    n = 10_000
    adj = expander(n) if kind == "expander" else cycle(n)
    L = graphs.laplacian(adj)
    zeta, a = benchmark.pedantic(_zeta_and_a, args=(L,), rounds=3, iterations=1)
    _check(L, zeta, a, 2 * np.sin(np.pi / n) ** 2 if kind == "cycle" else None)
    seconds = benchmark.stats.stats.min
    record(
        seconds,
        5.0,
        "<=",
        f"seconds for zeta + a(L) of a 10^4-node {kind} digraph ({adj.nnz} edges)",
        seconds_per_edge=seconds / adj.nnz,
        n_nodes=n,
        n_edges=int(adj.nnz),
        a_L=a,
    )


@pytest.mark.parametrize("kind", ["expander", "cycle"])
def test_sparse_100k(benchmark: Any, record: Callable[..., None], kind: str) -> None:
    """zeta + a(L) at 10^5 nodes; ratio = (seconds per edge at 10^5) / (at 10^4)."""
    small = expander(10_000) if kind == "expander" else cycle(10_000)
    (_, _), t_small = _timed(lambda: _zeta_and_a(graphs.laplacian(small)))
    n = 100_000
    adj = expander(n) if kind == "expander" else cycle(n)
    L = graphs.laplacian(adj)
    zeta, a = benchmark.pedantic(_zeta_and_a, args=(L,), rounds=1, iterations=1)
    _check(L, zeta, a, 2 * np.sin(np.pi / n) ** 2 if kind == "cycle" else None)
    seconds = benchmark.stats.stats.min
    per_edge, per_edge_small = seconds / adj.nnz, t_small / small.nnz
    record(
        per_edge / per_edge_small,
        4.0,
        "<=",
        f"seconds per edge, 10^5 vs 10^4 nodes ({kind}): near-linear cost",
        seconds=seconds,
        seconds_per_edge=per_edge,
        seconds_per_edge_10k=per_edge_small,
        n_nodes=n,
        n_edges=int(adj.nnz),
        a_L=a,
    )


def test_dense_small(benchmark: Any, record: Callable[..., None]) -> None:
    """Dense zeta + Yu a(L) on 6-node graphs (the size of the papers' examples)."""
    adj = np.array(
        [
            [0, 0, 0, 0, 0, 1],
            [1, 0, 1, 0, 0, 1],
            [0, 0, 0, 1, 0, 0],
            [0, 0, 0, 0, 1, 1],
            [0, 1, 0, 1, 0, 0],
            [1, 1, 0, 1, 1, 0],
        ],
        dtype=float,
    )
    L = graphs.laplacian(adj)
    zeta, a = benchmark(_zeta_and_a, L)
    assert a == pytest.approx(graphs.wu_a3(L), abs=1e-10)  # another route to the same number
    record(
        benchmark.stats.stats.mean * 1e6,
        None,
        "<=",
        "microseconds for dense zeta + a(L), 6 nodes (baseline)",
    )


def test_enumeration_n6(benchmark: Any, record: Callable[..., None]) -> None:
    """All 0/1 digraphs with the published zeta (2^30 candidates) by meet in the middle."""
    res = benchmark(graphs.graphs_with_left_null_vector, PUBLISHED_ZETA, strongly_connected=False)
    w = np.array(res.weights, dtype=np.int64)
    for g in res:
        L = np.diag(g.sum(axis=1).astype(np.int64)) - g.astype(np.int64)
        assert not np.any(w @ L)
    record(
        benchmark.stats.stats.mean,
        2.0,
        "<=",
        "seconds to enumerate the 0/1 digraphs on 6 nodes with a given zeta",
        n_solutions=res.n_solutions,
        n_strongly_connected=res.n_strongly_connected,
        candidates=2**30,
    )


def test_connectivity_table(benchmark: Any, record: Callable[..., None]) -> None:
    """Every a(L) definition on every strongly connected solution (the published-value search)."""
    res = graphs.graphs_with_left_null_vector(PUBLISHED_ZETA)
    table = benchmark.pedantic(graphs.connectivity_table, args=(res,), rounds=1, iterations=1)
    assert len(table) == len(res)
    record(
        benchmark.stats.stats.min,
        None,
        "<=",
        f"seconds for the connectivity table of {len(res)} graphs (baseline)",
        n_graphs=len(res),
        n_definitions=len(graphs.CONNECTIVITY_DEFINITIONS),
    )
