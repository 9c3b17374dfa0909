"""Balanced digraphs, the mirror graph and edge-list inputs (consensus_verify.graphs, runner.load_inputs).

Olfati-Saber & Murray (2004): a digraph is balanced iff ``1^T L = 0``; then ``(L + L^T)/2`` is
the Laplacian of its mirror graph and ``lambda_2`` of it bounds the consensus rate.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import given
from hypothesis import strategies as st

from consensus_verify import graphs, runner
from consensus_verify.testing.balanced import balanced_digraphs
from consensus_verify.testing.strategies import digraphs


@pytest.mark.properties
@given(balanced_digraphs(min_nodes=2, max_nodes=7, weighted=True))
def test_strategy_gives_strongly_connected_balanced_digraphs(adjacency):
    assert graphs.is_balanced(adjacency)
    assert graphs.is_strongly_connected(adjacency)
    L = np.asarray(graphs.laplacian(adjacency))
    assert np.allclose(np.ones(len(L)) @ L, 0.0, atol=1e-12)


@pytest.mark.properties
@given(balanced_digraphs(min_nodes=2, max_nodes=6, weighted=True), st.data())
def test_is_balanced_fails_just_past_its_tolerance(adjacency, data):
    """Moving weight off one edge unbalances the digraph: detected above the tolerance, not below it."""
    i, j = data.draw(st.sampled_from([tuple(e) for e in np.argwhere(adjacency > 0)]))
    scale = max(1.0, float(adjacency.sum(axis=1).max()))
    tol = graphs.LAPLACIAN_RTOL * scale
    bumped = adjacency.copy()
    bumped[i, j] += 10 * tol
    assert not graphs.is_balanced(bumped)
    bumped[i, j] = adjacency[i, j] + 0.1 * tol
    assert graphs.is_balanced(bumped)


@pytest.mark.properties
@given(balanced_digraphs(min_nodes=2, max_nodes=6, weighted=True))
def test_mirror_laplacian_is_the_symmetric_part_and_a_laplacian(adjacency):
    """Balanced digraph: (L + L^T)/2 is the Laplacian of the mirror graph (weights (a_ij + a_ji)/2) (Olfati-Saber & Murray 2004)."""
    L = np.asarray(graphs.laplacian(adjacency))
    Ls = graphs.mirror_laplacian(adjacency)
    assert np.allclose(Ls, 0.5 * (L + L.T), atol=1e-12)
    graphs.check_laplacian(Ls)
    assert np.allclose(Ls, graphs.laplacian(0.5 * (adjacency + adjacency.T)), atol=1e-12)


@pytest.mark.properties
@given(balanced_digraphs(min_nodes=2, max_nodes=6, weighted=True))
def test_mirror_lambda2_bounds_every_real_part(adjacency):
    """Balanced digraph: lambda_2(L_s) <= Re lambda for every non-zero Laplacian eigenvalue (Bendixson on 1-perp)."""
    lam2 = graphs.mirror_lambda2(adjacency)
    assert lam2 > 0  # the mirror graph of a strongly connected digraph is connected
    lams = graphs.laplacian_eigenvalues(adjacency)
    assert np.min(lams.real) >= lam2 - 1e-10 * (1 + lam2)
    assert graphs.real_lambda2(np.asarray(graphs.laplacian(adjacency))) >= lam2 - 1e-10


@pytest.mark.properties
@given(balanced_digraphs(min_nodes=2, max_nodes=6, weighted=True), st.integers(0, 2**31 - 1))
def test_disagreement_decays_at_least_at_mirror_lambda2(adjacency, seed):
    """x' = -L x on a balanced digraph: |delta(t)| <= exp(-lambda_2(L_s) t) |delta(0)| (Olfati-Saber & Murray 2004)."""
    L = np.asarray(graphs.laplacian(adjacency))
    lam2 = graphs.mirror_lambda2(adjacency)
    x0 = np.random.default_rng(seed).normal(size=len(L))
    d0 = np.linalg.norm(x0 - x0.mean())
    for t in np.linspace(0.0, 4.0 / lam2, 9):
        x = sla.expm(-L * t) @ x0
        assert np.linalg.norm(x - x.mean()) <= np.exp(-lam2 * t) * d0 * (1 + 1e-10) + 1e-14


def test_mirror_laplacian_rejects_an_unbalanced_digraph():
    path = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0.0]])
    assert not graphs.is_balanced(path)
    with pytest.raises(ValueError, match="not balanced"):
        graphs.mirror_laplacian(path)
    with pytest.raises(ValueError, match="not balanced"):
        graphs.mirror_lambda2(path)
    # the mirror graph still exists; its Laplacian is not (L + L^T)/2 then
    Lm = graphs.mirror_laplacian(path, require_balanced=False)
    L = np.asarray(graphs.laplacian(path))
    assert not np.allclose(Lm, 0.5 * (L + L.T))
    graphs.check_laplacian(Lm)


@pytest.mark.properties
@given(digraphs(min_nodes=2, max_nodes=6, kind="any"))
def test_edge_list_round_trip(adjacency):
    """adjacency_from_edges(edge_list(A), direction="receives-from") == A; "sends-to" reads the pairs the other way."""
    n = adjacency.shape[0]
    edges = graphs.edge_list(adjacency)
    back = graphs.adjacency_from_edges(edges, direction="receives-from", n=n)
    assert np.array_equal(back, (adjacency > 0).astype(float))
    swapped = graphs.adjacency_from_edges(edges, direction="sends-to", n=n)
    assert np.array_equal(swapped, back.T)


def test_edge_list_conventions_and_weights():
    # 1 -> 2 -> 3 as (sender, receiver) pairs: agent 2 receives from 1, agent 3 from 2
    A = graphs.adjacency_from_edges([(1, 2), (2, 3, 0.5)], direction="sends-to")
    assert A[1, 0] == 1.0 and A[2, 1] == 0.5 and A.sum() == 1.5
    U = graphs.adjacency_from_edges([(0, 1, 2.0)], direction="undirected", n=3, base=0)
    assert U[0, 1] == U[1, 0] == 2.0 and U.shape == (3, 3)


@pytest.mark.parametrize(
    ("edges", "kwargs", "match"),
    [
        ([(1, 2)], {"direction": "from"}, "direction must be"),
        ([(1, 1)], {"direction": "sends-to"}, "self-loop"),
        ([(1, 4)], {"direction": "sends-to", "n": 3}, "outside 1..3"),
        ([(1, 2, -1.0)], {"direction": "sends-to"}, "weight must be finite and > 0"),
        ([(1, 2), (1, 2)], {"direction": "sends-to"}, "listed twice"),
        ([(1, 2), (2, 1)], {"direction": "undirected"}, "listed twice"),
        ([(1, 2.5)], {"direction": "sends-to"}, "integers"),
        ([(1,)], {"direction": "sends-to"}, r"\(i, j\)"),
        ([], {"direction": "sends-to"}, "needs n"),
    ],
)
def test_edge_list_errors(edges, kwargs, match):
    with pytest.raises(ValueError, match=match):
        graphs.adjacency_from_edges(edges, **kwargs)


def test_laplacian_eigenvalues_needs_a_spanning_tree():
    with pytest.raises(ValueError, match="spanning tree"):
        graphs.laplacian_eigenvalues(np.zeros((3, 3)))
    ring = np.roll(np.eye(4), 1, axis=1)
    ev = graphs.laplacian_eigenvalues(ring)
    assert len(ev) == 3 and np.all(ev.real > 0)


def _paper(tmp_path, inputs: str) -> SimpleNamespace:
    folder = tmp_path / "edgepaper"
    folder.mkdir()
    (folder / "published.toml").write_text(
        '[paper]\nid = "edgepaper"\ntitle = "t"\nauthors = "a"\n\n[inputs]\n' + inputs, encoding="utf-8"
    )
    return SimpleNamespace(id="edgepaper", directory=folder)  # load_inputs reads .directory only


def test_load_inputs_turns_edge_tables_into_adjacency(tmp_path):
    spec = _paper(
        tmp_path,
        'dense = [[0, 1], [1, 0]]\n\n[inputs.ring]\nedges = [[1, 2], [2, 3], [3, 1, 2.0]]\n'
        'direction = "sends-to"\n\n[inputs.plant]\ngain = 1.5\n',
    )
    inputs = runner.load_inputs(spec)
    assert inputs["dense"] == [[0, 1], [1, 0]]
    assert inputs["plant"] == {"gain": 1.5}
    assert inputs["ring"] == [[0.0, 0.0, 2.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]


def test_load_inputs_requires_the_edge_direction(tmp_path):
    spec = _paper(tmp_path, "[inputs.g]\nedges = [[1, 2]]\n")
    with pytest.raises(ValueError, match="direction"):
        runner.load_inputs(spec)
