"""The public hypothesis strategies produce what their docstrings promise."""

from __future__ import annotations

import itertools

import networkx as nx
import numpy as np
import pytest
from hypothesis import HealthCheck, find, given, settings
from hypothesis import strategies as st

from consensus_verify import graphs
from consensus_verify.testing import strategies as cvst
from consensus_verify.testing.strategies import (
    Plant,
    TriggerParameters,
    delay_cases,
    delay_ranges,
    delays,
    digraphs,
    loss_rates,
    plants,
    rotating_plants,
    trigger_parameters,
)

EPS = float(np.finfo(float).eps)
KINDS = ["strongly_connected", "rooted", "undirected", "complete", "any"]


def eig_tol(A: np.ndarray) -> float:
    """Error bound for computed eigenvalues of A (backward stability + Elsner's theorem).

    The plants have Jordan chains of length up to n, whose eigenvalues move by the
    n-th root of a perturbation; Elsner: (||A|| + ||A + E||)^(1-1/n) ||E||^(1/n) with
    ||E|| <= 4 n eps ||A||_F (Bhatia, Matrix Analysis, Thm VIII.1.5).
    """
    n = A.shape[0]
    delta = 4 * n * EPS * max(np.linalg.norm(A), 1.0)
    return float((2 * np.linalg.norm(A, 2) + delta) ** (1 - 1 / n) * delta ** (1 / n))


def grid_eigenvalues(A: np.ndarray) -> np.ndarray:
    """Eigenvalues snapped to the construction grid (multiples of 1/4), checked to be close."""
    lam = np.linalg.eigvals(A)
    snapped = np.round(lam.real * 4) / 4 + 1j * np.round(lam.imag * 4) / 4
    assert np.all(np.abs(lam - snapped) <= eig_tol(A))
    return snapped


def pbh_min_singular(A: np.ndarray, M: np.ndarray, *, inputs: bool) -> float:
    """min over the eigenvalues lam of sigma_min([A - lam I, B]) (or of [A - lam I; C])."""
    n = A.shape[0]
    worst = np.inf
    for lam in set(grid_eigenvalues(A).tolist()):
        K = A - lam * np.eye(n)
        stacked = np.hstack([K, M]) if inputs else np.vstack([K, M])
        worst = min(worst, np.linalg.svd(stacked, compute_uv=False)[n - 1])
    return float(worst)


# ------------------------------------------------------------------------------------------
# digraphs
# ------------------------------------------------------------------------------------------


@pytest.mark.properties
@given(st.data(), st.sampled_from(KINDS), st.booleans())
def test_digraphs_have_the_promised_kind(data: st.DataObject, kind: str, weighted: bool) -> None:
    """digraphs(kind=...) is strongly connected / rooted-not-strong / undirected / complete."""
    lo = 2
    adj = data.draw(digraphs(lo, 6, kind=kind, weighted=weighted))  # type: ignore[arg-type]
    n = adj.shape[0]
    assert lo <= n <= 6 and adj.shape == (n, n) and adj.dtype == float
    assert np.all(np.diag(adj) == 0)
    values = set(np.unique(adj[adj > 0]).tolist())
    assert values <= ({1.0, 2.0, 3.0, 4.0, 5.0} if weighted else {1.0})
    graphs.validate_adjacency(adj)
    if kind == "strongly_connected":
        assert graphs.is_strongly_connected(adj)
    elif kind == "rooted":
        assert graphs.has_spanning_tree(adj) and not graphs.is_strongly_connected(adj)
    elif kind == "undirected":
        assert np.array_equal(adj, adj.T)
        assert nx.is_connected(nx.from_numpy_array(adj))
    elif kind == "complete":
        assert np.all(adj[~np.eye(n, dtype=bool)] > 0)


def _all_digraphs(n: int) -> list[np.ndarray]:
    pairs = [(i, j) for i in range(n) for j in range(n) if i != j]
    out = []
    for bits in itertools.product((0.0, 1.0), repeat=len(pairs)):
        a = np.zeros((n, n))
        for (i, j), b in zip(pairs, bits, strict=True):
            a[i, j] = b
        out.append(a)
    return out


@pytest.mark.parametrize("kind", ["strongly_connected", "rooted"])
def test_digraphs_reach_every_graph_of_their_kind(kind: str) -> None:
    """Every 3-node strongly connected (18) / rooted-not-strong (33) digraph is generated.

    Derandomised so the check is deterministic; 700 examples suffice (measured).
    """
    everything = _all_digraphs(3)
    if kind == "strongly_connected":
        want = {a.tobytes() for a in everything if graphs.is_strongly_connected(a)}
    else:
        want = {
            a.tobytes()
            for a in everything
            if graphs.has_spanning_tree(a) and not graphs.is_strongly_connected(a)
        }
    seen: set[bytes] = set()

    @settings(
        max_examples=700,
        database=None,
        derandomize=True,
        suppress_health_check=list(HealthCheck),
    )
    @given(digraphs(3, 3, kind=kind))  # type: ignore[arg-type]
    def collect(adj: np.ndarray) -> None:
        seen.add(adj.tobytes())

    collect()
    assert seen <= want  # never the wrong kind
    assert seen == want  # and nothing of the kind is missed


@pytest.mark.parametrize(
    ("kind", "expected"),
    [
        ("strongly_connected", [[0, 1], [1, 0]]),
        ("rooted", [[0, 0], [1, 0]]),
        ("undirected", [[0, 1], [1, 0]]),
        ("any", [[0, 0], [0, 0]]),
    ],
)
def test_digraphs_shrink_to_small_examples(kind: str, expected: list[list[int]]) -> None:
    """The minimal example of each kind is the 2-node graph the docstring names."""
    got = find(digraphs(kind=kind), lambda a: True, settings=settings(database=None))  # type: ignore[arg-type]
    np.testing.assert_array_equal(got, expected)


def test_digraphs_shrink_to_star() -> None:
    """A failing 4-node strongly connected example shrinks to the bidirectional star at node 0."""
    got = find(
        digraphs(4, 4, kind="strongly_connected"), lambda a: True, settings=settings(database=None)
    )
    star = np.zeros((4, 4))
    star[0, 1:] = star[1:, 0] = 1
    np.testing.assert_array_equal(got, star)


def test_digraph_argument_errors() -> None:
    with pytest.raises(ValueError, match="kind"):
        digraphs(kind="tree")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="max_nodes"):
        digraphs(4, 3)
    with pytest.raises(ValueError, match="min_nodes must be >= 2"):
        digraphs(1, 3, kind="rooted")
    with pytest.raises(ValueError, match="integers"):
        digraphs(2.5, 3)  # type: ignore[arg-type]


# ------------------------------------------------------------------------------------------
# plants
# ------------------------------------------------------------------------------------------


@pytest.mark.properties
@given(
    st.data(),
    st.sampled_from(["stable", "critical", "unstable", "any"]),
    st.sampled_from(["real", "complex", "repeated", "any"]),
)
def test_plants_have_the_promised_spectrum(data: st.DataObject, stab: str, eig: str) -> None:
    """plants(stability, eigenvalues) has that stability class and eigenvalue type."""
    plant = data.draw(plants(stability=stab, eigenvalues=eig))  # type: ignore[arg-type]
    assert isinstance(plant, Plant)
    A, B, C = plant
    n = A.shape[0]
    assert 1 <= n <= 4 and A.shape == (n, n)
    assert B.shape[0] == n and 1 <= B.shape[1] <= 2
    assert C.shape[1] == n and 1 <= C.shape[0] <= 2
    lam = grid_eigenvalues(A)  # also asserts every eigenvalue is on the 1/4 grid
    top = lam.real.max()
    if stab == "stable":
        assert top <= -0.5
    elif stab == "critical":
        assert top == 0.0
    elif stab == "unstable":
        assert top >= 0.5
    if eig == "real":
        assert np.all(lam.imag == 0)
    elif eig == "complex":
        assert np.any(lam.imag != 0)
    elif eig == "repeated":
        assert len(set(lam.tolist())) < n


@pytest.mark.properties
@given(
    st.data(),
    st.sampled_from(["stable", "critical", "unstable", "any"]),
    st.sampled_from(["real", "complex", "repeated", "any"]),
    st.booleans(),
    st.booleans(),
)
def test_plants_controllable_observable_on_request(
    data: st.DataObject, stab: str, eig: str, ctrb: bool, obsv: bool
) -> None:
    """controllable=True / observable=True give PBH rank n at every eigenvalue.

    The Hautus matrices are integer-valued in Jordan coordinates, so their smallest
    singular value there is >= 1 / poly(n); S with cond(S) <= 15.6 (n <= 4) keeps it
    far above 1e-6, while a rank drop gives round-off ~ 1e-15.
    """
    A, B, C = data.draw(
        plants(stability=stab, eigenvalues=eig, controllable=ctrb, observable=obsv)  # type: ignore[arg-type]
    )
    if ctrb:
        assert pbh_min_singular(A, B, inputs=True) > 1e-6
    if obsv:
        assert pbh_min_singular(A, C, inputs=False) > 1e-6


def test_uncontrollable_plants_occur() -> None:
    """Without the flag, uncontrollable plants are generated too (B = 0 is the minimal one)."""
    got = find(
        plants(min_states=2),
        lambda p: pbh_min_singular(p.A, p.B, inputs=True) < 1e-9,
        settings=settings(database=None),
    )
    assert not np.any(got.B)


@pytest.mark.properties
@given(st.integers(1, 6).flatmap(lambda n: st.tuples(st.just(n), cvst._similarity(n))))
def test_similarity_conditioning_bound(drawn: tuple[int, tuple[np.ndarray, np.ndarray]]) -> None:
    """S S^{-1} = I exactly up to round-off and cond_2(S) <= similarity_condition_bound(n)."""
    n, (S, S_inv) = drawn
    np.testing.assert_allclose(S @ S_inv, np.eye(n), atol=1e-12)
    assert np.linalg.cond(S) <= cvst.similarity_condition_bound(n) * (1 + 1e-12)


def test_plants_shrink_to_minus_one() -> None:
    """The minimal plant is x' = -x (+ zero input and output maps)."""
    got = find(plants(), lambda p: True, settings=settings(database=None))
    np.testing.assert_array_equal(got.A, [[-1.0]])
    assert got.B.shape == (1, 1) and got.C.shape == (1, 1)


def test_plant_argument_errors() -> None:
    with pytest.raises(ValueError, match="stability"):
        plants(stability="marginal")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="eigenvalues"):
        plants(eigenvalues="imaginary")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="max_states >= 2"):
        plants(max_states=1, eigenvalues="complex")
    with pytest.raises(ValueError, match="min_inputs"):
        plants(min_inputs=0)


# ------------------------------------------------------------------------------------------
# delays and loss rates
# ------------------------------------------------------------------------------------------


@pytest.mark.properties
@given(
    st.data(),
    st.sampled_from([(0.0, 0.01), (0.01, 0.02), (0.5, 3.0)]),
    st.booleans(),
    st.booleans(),
)
def test_delays_inside_interval(
    data: st.DataObject, bounds: tuple[float, float], closed_lo: bool, closed_hi: bool
) -> None:
    """delays(lo, hi, closed_lo, closed_hi) stays inside the interval with those ends."""
    lo, hi = bounds
    tau = data.draw(delays(lo, hi, closed_lo, closed_hi))
    assert (tau >= lo if closed_lo else tau > lo) and (tau <= hi if closed_hi else tau < hi)


def test_delays_try_the_boundaries() -> None:
    """Closed ends are generated (they are where delay conditions break); open ends never."""
    assert find(delays(0.01, 0.02), lambda t: t == 0.02, settings=settings(database=None)) == 0.02
    assert find(delays(0.01, 0.02), lambda t: True, settings=settings(database=None)) == 0.01
    assert find(delays(0.0, 1.0, closed_lo=False), lambda t: True) == 0.5


@pytest.mark.properties
@given(st.data(), st.sampled_from([(0.0, 0.01, 0.0), (0.0, 0.01, 0.005), (1.0, 2.0, 1.0)]))
def test_delay_ranges_are_valid(data: st.DataObject, spec: tuple[float, float, float]) -> None:
    """delay_ranges gives lo <= a < b <= hi with b - a >= min_width."""
    lo, hi, width = spec
    a, b = data.draw(delay_ranges(lo, hi, min_width=width))
    assert lo <= a < b <= hi
    assert b - a >= width * (1 - 1e-12)


@pytest.mark.properties
@given(st.data(), st.sampled_from([(0.0, 1.0), (0.05, 0.2), (0.5, 1.0), (0.0, 0.1)]))
def test_loss_rates_strictly_inside(data: st.DataObject, bounds: tuple[float, float]) -> None:
    """loss_rates(lo, hi) lies in [lo, hi] and strictly inside (0, 1)."""
    lo, hi = bounds
    p = data.draw(loss_rates(lo, hi))
    assert 0.0 < p < 1.0 and lo <= p <= hi


def test_delay_and_rate_argument_errors() -> None:
    with pytest.raises(ValueError, match="must be <"):
        delays(0.02, 0.01)
    with pytest.raises(ValueError, match=">= 0"):
        delays(-0.1, 0.1)
    with pytest.raises(ValueError, match="min_width"):
        delay_ranges(0.0, 0.01, min_width=0.02)
    with pytest.raises(ValueError, match=r"\(0, 1\)"):
        loss_rates(0.0, 1.5)
    with pytest.raises(ValueError, match="finite"):
        loss_rates(0.0, float("nan"))



# ------------------------------------------------------------------------------------------
# delay cases, fast rotation, trigger parameters
# ------------------------------------------------------------------------------------------


@pytest.mark.properties
@given(T=st.sampled_from([0.01, 0.1, 1.0]), max_m=st.integers(1, 4), data=st.data())
def test_delay_cases_stay_inside_their_case(T: float, max_m: int, data: st.DataObject) -> None:
    """(m, (lo, hi)): 1 <= m <= max_m, (m-1) T <= lo < hi <= m T, hi > (m-1) T, width >= 0.05 T."""
    from consensus_verify.closed_loop import delay_case_of_range

    m, (lo, hi) = data.draw(delay_cases(T, max_m=max_m))
    assert 1 <= m <= max_m
    assert (m - 1) * T <= lo < hi <= m * T * (1 + 1e-15)
    assert hi - lo >= 0.05 * T * (1 - 1e-9)
    assert delay_case_of_range((lo, hi), T)[0] == m  # the library reads the same case


def test_delay_cases_reach_every_case_and_whole_ranges() -> None:
    for m in range(1, 5):
        find(delay_cases(0.1, max_m=4), lambda c, m=m: c[0] == m)  # type: ignore[misc]
    assert find(delay_cases(0.1, max_m=4, random_range=False), lambda c: True) == (1, (0.0, 0.1))
    with pytest.raises(ValueError, match="max_m"):
        delay_cases(0.1, max_m=0)
    with pytest.raises(ValueError, match="T must be > 0"):
        delay_cases(0.0)


@pytest.mark.properties
@given(span=st.sampled_from([0.01, 0.1, 0.5]), data=st.data())
def test_rotating_plants_turn_as_promised(span: float, data: st.DataObject) -> None:
    """The fast pair sigma +- i omega has omega * span in [2, 8] rad; B reaches the pair."""
    A, B, C = data.draw(rotating_plants(span, turns=(2.0, 8.0)))
    ev = np.linalg.eigvals(A)
    turn = float(np.abs(ev.imag).max()) * span
    assert 2.0 * (1 - 1e-9) <= turn <= 8.0 * (1 + 1e-9)
    assert C.shape == (A.shape[0], A.shape[0])
    ctrb = np.hstack([np.linalg.matrix_power(A, k) @ B for k in range(A.shape[0])])
    # the rotating pair is controllable: rank of the pair's part of the Krylov matrix
    w, V = np.linalg.eig(A.T)
    for k in np.flatnonzero(np.abs(w.imag) > 0):
        assert np.abs(V[:, k].conj() @ ctrb).max() > 1e-9


def test_rotating_plants_reach_both_ends_and_refuse_bad_input() -> None:
    find(rotating_plants(0.1), lambda p: abs(np.linalg.eigvals(p.A).imag).max() * 0.1 > 7.9)
    find(rotating_plants(0.1), lambda p: abs(np.linalg.eigvals(p.A).imag).max() * 0.1 < 2.1)
    with pytest.raises(ValueError, match="span"):
        rotating_plants(0.0)
    with pytest.raises(ValueError, match="turns"):
        rotating_plants(0.1, turns=(3.0, 2.0))


@pytest.mark.properties
@given(tp=trigger_parameters(), tps=trigger_parameters(stated_condition=True))
def test_trigger_parameters_ranges(tp: TriggerParameters, tps: TriggerParameters) -> None:
    """pi in [0.1, 4], 0 < nu < 1, beta, h0 > 0; stated_condition: beta > (1 - nu) pi."""
    for t in (tp, tps):
        assert 0.1 <= t.pi <= 4.0 and 0.05 <= t.nu <= 0.95 and t.beta > 0 and 0.01 <= t.h0 <= 5.0
    assert tps.beta > (1 - tps.nu) * tps.pi


def test_trigger_parameters_cover_pi_other_than_one() -> None:
    """The property that a simulator honours pi needs pi != 1 (the issue's surviving pi bug)."""
    find(trigger_parameters(), lambda t: abs(t.pi - 1.0) > 0.5)
    find(trigger_parameters(), lambda t: t.beta <= (1 - t.nu) * t.pi)  # the unstated-condition case
    tp = find(trigger_parameters(h0_range=(0.5, 3.0)), lambda t: True)
    assert 0.5 <= tp.h0 <= 3.0
    with pytest.raises(ValueError, match="h0_range"):
        trigger_parameters(h0_range=(0.0, 1.0))
