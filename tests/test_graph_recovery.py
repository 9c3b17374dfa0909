"""Recovering 0/1 digraphs from a published left null vector (graphs_with_left_null_vector).

The enumeration (meet in the middle) is checked against two independent methods:
brute force over all 2^(n(n-1)) digraphs for n = 4, 5, and a dynamic program over
the edges with range pruning for n = 5, 6. The published zeta and a(L) of Arsal et
al. (2024) are read from reproductions/arsal2024/published.toml.
"""

from __future__ import annotations

import math
import tomllib
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from consensus_verify import graphs

PUBLISHED = tomllib.loads(
    (Path(__file__).resolve().parents[1] / "reproductions/arsal2024/published.toml").read_text()
)
CLAIMS = {c["id"]: c for c in PUBLISHED["claims"]}
ZETA_PUBLISHED = np.array(CLAIMS["left-null-vector"]["published"]["value"], dtype=float)
A_PUBLISHED = float(CLAIMS["general-algebraic-connectivity"]["published"]["value"])
CANDIDATE = np.array(PUBLISHED["inputs"]["candidate_graph"]["adjacency"], dtype=np.int8)


def _pairs(n: int) -> list[tuple[int, int]]:
    return [(i, j) for i in range(n) for j in range(n) if i != j]


def _residuals(w: np.ndarray, bits: np.ndarray) -> np.ndarray:
    """w^T L for every 0/1 digraph given by rows of ``bits`` (edge order of _pairs)."""
    n = len(w)
    contrib = np.zeros((n * (n - 1), n), dtype=np.int64)
    for e, (i, j) in enumerate(_pairs(n)):
        contrib[e, i] += w[i]
        contrib[e, j] -= w[i]
    return bits.astype(np.int64) @ contrib


def brute_force(w: list[int]) -> set[bytes]:
    """All 0/1 digraphs with w^T L = 0, by trying every one of the 2^(n(n-1))."""
    n = len(w)
    m = n * (n - 1)
    found: set[bytes] = set()
    pairs = _pairs(n)
    rows = np.array([p[0] for p in pairs])
    cols = np.array([p[1] for p in pairs])
    for start in range(0, 2**m, 2**16):
        idx = np.arange(start, min(start + 2**16, 2**m))
        bits = ((idx[:, None] >> np.arange(m)) & 1).astype(np.int8)
        hit = np.all(_residuals(np.asarray(w), bits) == 0, axis=1)
        for b in bits[hit]:
            a = np.zeros((n, n), dtype=np.int8)
            a[rows, cols] = b
            found.add(a.tobytes())
    return found


def dp_count(w: list[int]) -> int:
    """Number of 0/1 digraphs with w^T L = 0 by dynamic programming over the edges.

    States are partial residual vectors with multiplicities; a state is dropped as
    soon as the remaining edges can no longer bring some component back to 0.
    """
    wa = np.asarray(w, dtype=np.int64)
    n = len(w)
    contrib = np.zeros((n * (n - 1), n), dtype=np.int64)
    for e, (i, j) in enumerate(_pairs(n)):
        contrib[e, i] += wa[i]
        contrib[e, j] -= wa[i]
    pos = np.vstack([np.cumsum(np.clip(contrib, 0, None)[::-1], 0)[::-1], np.zeros((1, n), int)])
    neg = np.vstack([np.cumsum(np.clip(contrib, None, 0)[::-1], 0)[::-1], np.zeros((1, n), int)])
    states = np.zeros((1, n), dtype=np.int64)
    counts = np.ones(1, dtype=np.int64)
    for e in range(len(contrib)):
        cand = np.concatenate([states, states + contrib[e]])
        cnt = np.concatenate([counts, counts])
        ok = np.all((cand + pos[e + 1] >= 0) & (cand + neg[e + 1] <= 0), axis=1)
        states, inv = np.unique(cand[ok], axis=0, return_inverse=True)
        counts = np.bincount(inv.ravel(), weights=cnt[ok], minlength=len(states)).astype(np.int64)
    return int(counts[np.all(states == 0, axis=1)].sum())


weights4 = st.lists(st.integers(1, 4), min_size=4, max_size=4)


# ------------------------------------------------------------------------------------------
# integer direction
# ------------------------------------------------------------------------------------------


def test_published_zeta_direction() -> None:
    """The published zeta (4 decimals) is fitted by an integer direction; nothing with a smaller minimum fits.

    The expected weights are not taken from the paper: they are checked against the input
    (every entry within half a unit of the 4th decimal at one common scale) and minimality."""
    d = graphs.integer_direction(ZETA_PUBLISHED)
    w = np.array(d.weights)
    lo, hi = d.scale_interval
    assert lo <= hi
    c = 0.5 * (lo + hi)
    assert np.all(np.abs(c * w - ZETA_PUBLISHED) <= 0.5e-4 + 1e-15)
    assert np.all(w == np.rint(w)) and w.min() >= 1
    # minimality: every integer vector with a smaller minimum entry violates some entry
    ratios = ZETA_PUBLISHED / ZETA_PUBLISHED.min()
    for q in range(1, int(w.min())):
        cand = np.rint(q * ratios)
        assert np.max((ZETA_PUBLISHED - 0.5e-4) / cand) > np.min((ZETA_PUBLISHED + 0.5e-4) / cand)
    # as_fractions: w / ||w||_2 when that norm is rational, else w / sum(w) -- exactly
    sq = int(np.sum(w.astype(np.int64) ** 2))
    norm2 = math.isqrt(sq)
    denom = norm2 if norm2 * norm2 == sq else int(w.sum())
    assert d.as_fractions == tuple(Fraction(int(k), denom) for k in w)


@pytest.mark.properties
@given(st.lists(st.integers(1, 9), min_size=2, max_size=6), st.sampled_from(["l2", "sum", "max"]))
@example([7, 3, 3, 6, 5, 4], "l2")
def test_integer_direction_recovers_rounded_vectors(w: list[int], norm: str) -> None:
    """round(w / scale, 4) gives back a direction that fits at least as well as w itself."""
    wa = np.array(w, dtype=float)
    scale = {"l2": np.linalg.norm(wa), "sum": wa.sum(), "max": wa.max()}[norm]
    zeta = np.round(wa / scale, 4)
    if np.any(zeta <= 0):
        return  # a weight rounded to 0: no positive published vector to start from
    d = graphs.integer_direction(zeta, tol=0.5e-4)
    got = np.array(d.weights)
    lo, hi = d.scale_interval
    assert lo <= hi and np.all(np.abs(0.5 * (lo + hi) * got - zeta) <= 0.5e-4 + 1e-12)
    g = math.gcd(*w)
    assert got.min() <= min(w) // g  # the search returns the smallest-minimum fit


def test_integer_direction_errors() -> None:
    with pytest.raises(ValueError, match="strictly positive"):
        graphs.integer_direction([0.5, 0.0, 0.5])
    with pytest.raises(ValueError, match="no integer direction"):
        graphs.integer_direction([1.0, np.sqrt(2)], tol=1e-15, max_weight=50)


# ------------------------------------------------------------------------------------------
# the enumeration for the published zeta
# ------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def published_all() -> graphs.LeftNullGraphs:
    return graphs.graphs_with_left_null_vector(ZETA_PUBLISHED, strongly_connected=False)


@pytest.fixture(scope="module")
def published_strong() -> graphs.LeftNullGraphs:
    return graphs.graphs_with_left_null_vector(ZETA_PUBLISHED)


@pytest.mark.paper("arsal2024")
def test_every_solution_solves_the_integer_equations(published_all: graphs.LeftNullGraphs) -> None:
    """Every returned 0/1 graph has w^T L = 0 exactly in integers, and they are distinct."""
    w = np.array(published_all.weights, dtype=np.int64)
    assert len(published_all) == published_all.n_solutions
    seen = set()
    for a in published_all:
        assert set(np.unique(a)) <= {0, 1} and np.all(np.diag(a) == 0)
        L = np.diag(a.sum(axis=1).astype(np.int64)) - a.astype(np.int64)
        assert np.array_equal(w @ L, np.zeros(len(w), dtype=np.int64))
        seen.add(a.tobytes())
    assert len(seen) == len(published_all)
    assert np.zeros((6, 6), dtype=np.int8).tobytes() in seen  # A = 0 is a (trivial) solution


@pytest.mark.paper("arsal2024")
def test_count_agrees_with_dynamic_programme(published_all: graphs.LeftNullGraphs) -> None:
    """Meet in the middle and an edge-by-edge dynamic programme count the same solutions."""
    assert published_all.n_solutions == dp_count(list(published_all.weights))


@pytest.mark.paper("arsal2024")
def test_strong_filter(
    published_all: graphs.LeftNullGraphs, published_strong: graphs.LeftNullGraphs
) -> None:
    """The strongly connected subset is exactly what is_strongly_connected accepts; each has zeta."""
    strong = {a.tobytes() for a in published_all if graphs.is_strongly_connected(a)}
    assert {a.tobytes() for a in published_strong} == strong
    assert published_strong.n_strongly_connected == len(strong) == len(published_strong)
    w = np.array(published_strong.weights, dtype=float)
    for a in published_strong.graphs[:: max(1, len(published_strong) // 25)]:
        zeta = graphs.left_null_vector(graphs.laplacian(a), "l2")
        np.testing.assert_allclose(zeta, w / np.linalg.norm(w), rtol=1e-12)
        assert np.allclose(np.round(zeta, 4), ZETA_PUBLISHED, atol=1e-12)


@pytest.mark.paper("arsal2024")
def test_counts_claimed_in_notes(
    published_all: graphs.LeftNullGraphs, published_strong: graphs.LeftNullGraphs
) -> None:
    """Check of the reconstruction notes (section b): 352 solutions incl. A = 0, 272 strong."""
    assert published_all.n_solutions == 352
    assert published_strong.n_strongly_connected == 272


@pytest.mark.paper("arsal2024")
def test_mirror_symmetry(published_all: graphs.LeftNullGraphs) -> None:
    """Swapping the two nodes of equal weight (3 and 3) maps the solution set onto itself."""
    w = published_all.weights
    i, j = [k for k in range(len(w)) if w.count(w[k]) > 1][:2]
    perm = np.arange(len(w))
    perm[[i, j]] = perm[[j, i]]
    P = np.eye(len(w), dtype=np.int8)[perm]
    sols = {a.tobytes() for a in published_all}
    assert {(P @ a @ P.T).astype(np.int8).tobytes() for a in published_all} == sols
    fixed = sum((P @ a @ P.T).astype(np.int8).tobytes() == a.tobytes() for a in published_all)
    assert (len(sols) - fixed) % 2 == 0  # non-symmetric solutions come in mirror pairs


@pytest.mark.paper("arsal2024")
def test_candidate_graph_identification(published_strong: graphs.LeftNullGraphs) -> None:
    """Which graphs give the published a(L)? Yu's a(L): none; Wu's a_1: G* and its mirror only."""
    table = graphs.connectivity_table(published_strong)
    matches = graphs.matching_rows(table, A_PUBLISHED, decimals=4)
    by_def: dict[str, list[int]] = {}
    for idx, col, _ in matches:
        by_def.setdefault(col, []).append(idx)
    assert "yu2010" not in by_def and "wu2005_a3" not in by_def
    hits = by_def.get("wu2005_a1", [])
    hit_graphs = {published_strong[k].tobytes() for k in hits}
    assert CANDIDATE.tobytes() in hit_graphs
    mirror = CANDIDATE[[0, 2, 1, 3, 4, 5]][:, [0, 2, 1, 3, 4, 5]]
    assert hit_graphs == {CANDIDATE.tobytes(), mirror.tobytes()}
    yu = np.array([row["yu2010"] for row in table])
    assert np.all(yu > 0)
    assert table[hits[0]]["n_edges"] == int(CANDIDATE.sum())


# ------------------------------------------------------------------------------------------
# completeness against brute force on small cases
# ------------------------------------------------------------------------------------------


@pytest.mark.properties
@settings(max_examples=max(5, settings().max_examples // 4))
@given(weights4)
@example([1, 1, 1, 1])
@example([3, 1, 2, 2])
def test_complete_against_brute_force_n4(w: list[int]) -> None:
    """n = 4: the enumeration returns exactly the 0/1 digraphs (of 2^12) with w^T L = 0."""
    g = math.gcd(*w)
    w = [x // g for x in w]
    res = graphs.graphs_with_left_null_vector(np.array(w, dtype=float), strongly_connected=False)
    assert res.weights == tuple(w)
    truth = brute_force(w)
    assert {a.tobytes() for a in res} == truth
    assert res.n_solutions == len(truth)
    strong = graphs.graphs_with_left_null_vector(np.array(w, dtype=float))
    want = {
        t
        for t in truth
        if graphs.is_strongly_connected(np.frombuffer(t, dtype=np.int8).reshape(4, 4))
    }
    assert {a.tobytes() for a in strong} == want


@pytest.mark.parametrize("w", [[2, 1, 1, 3, 1], [1, 1, 1, 1, 1]])
def test_complete_against_brute_force_n5(w: list[int]) -> None:
    """n = 5: the enumeration returns exactly the 0/1 digraphs (of 2^20) with w^T L = 0."""
    res = graphs.graphs_with_left_null_vector(np.array(w, dtype=float), strongly_connected=False)
    assert {a.tobytes() for a in res} == brute_force(w)


@pytest.mark.properties
@settings(max_examples=max(3, settings().max_examples // 5))
@given(st.lists(st.integers(1, 6), min_size=5, max_size=6))
def test_count_agrees_with_dp(w: list[int]) -> None:
    """n = 5, 6: meet-in-the-middle count = dynamic-programming count for random weights."""
    g = math.gcd(*w)
    w = [x // g for x in w]
    res = graphs.graphs_with_left_null_vector(np.array(w, dtype=float), strongly_connected=False)
    assert res.weights == tuple(w)
    assert res.n_solutions == dp_count(w)


def test_enumeration_size_errors() -> None:
    with pytest.raises(ValueError, match="2 <= n <= 7"):
        graphs.graphs_with_left_null_vector(np.ones(8))
    with pytest.raises(ValueError, match="2 <= n <= 7"):
        graphs.graphs_with_left_null_vector(np.ones(1))
