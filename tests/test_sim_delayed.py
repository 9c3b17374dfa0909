"""Tests of consensus_verify.sim.delayed: the exact method of steps for (S.1) and its metrics.

Oracles: the closed-form solution of ``x' = -c x(t - tau)`` with constant history, the
exact delay margin of :mod:`consensus_verify.delay` (computed by a different route: the
decoupled modes, not the network), the characteristic roots (rate and frequency), and the
mirror-graph rate of balanced digraphs (Olfati-Saber & Murray 2004).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from consensus_verify import delay, graphs
from consensus_verify.sim.delayed import fitted_decay_rate, oscillation_frequency, simulate
from consensus_verify.testing.balanced import balanced_digraphs
from consensus_verify.testing.strategies import digraphs

DOUBLE_A = np.array([[0.0, 1.0], [0.0, 0.0]])
DOUBLE_B = np.array([[0.0], [1.0]])
# Distance from the margin for the simulation: the rightmost root then sits ~ 5e-2 tau* |ds/dtau|
# off the axis, so over the horizon the disagreement changes by a factor >> its transient.
SIM_STEP = 0.05


# a valid call (two single integrators on a 2-cycle, gain 1, delay 0.1): the bad-input tests
# change one argument of it at a time
_GOOD_PAIR = {
    "A": [[0.0]],
    "B": [[1.0]],
    "K": [[1.0]],
    "adjacency": [[0, 1], [1, 0]],
    "x0": [[1.0], [0.0]],
    "tau": 0.1,
    "horizon": 1.0,
}


def _steps_solution(c: float, tau: float, t: np.ndarray) -> np.ndarray:
    """x' = -c x(t - tau), x = 1 on [-tau, 0]: x(t) = sum_{k=0}^{floor(t/tau)+1} (-c)^k (t-(k-1)tau)^k / k!."""
    out = np.zeros_like(t)
    for i, ti in enumerate(t):
        kmax = int(math.floor(ti / tau + 1e-12)) + 1
        out[i] = sum(
            (-c) ** k * (ti - (k - 1) * tau) ** k / math.factorial(k)
            for k in range(kmax + 1)
            if ti - (k - 1) * tau >= 0
        )
    return out


@pytest.mark.parametrize(("c", "tau"), [(2.0, 0.3), (1.0, 1.2), (3.0, 0.45)])
def test_exact_against_the_closed_form(c, tau):
    """Two agents, x1 - x2 obeys d' = -2 a d(t - tau): the simulation equals the piecewise-polynomial solution to rounding."""
    a = c / 2.0  # Laplacian eigenvalue of the 2-agent undirected graph with weight a is 2a
    res = simulate([[0.0]], [[1.0]], [[1.0]], [[0, a], [a, 0]], [[1.0], [0.0]], tau, 6 * tau)
    d = res.x[:, 0, 0] - res.x[:, 1, 0]
    exact = _steps_solution(c, tau, res.t)
    # the closed form sums terms up to (c t)^k / k!, cancelling: its own rounding ~ e^{c t} eps
    tol = 50 * np.finfo(float).eps * math.exp(c * res.t[-1])
    assert np.max(np.abs(d - exact)) <= tol


def test_zero_input_history_starts_the_protocol_at_tau():
    res = simulate(
        [[0.0]], [[1.0]], [[1.0]], [[0, 1], [1, 0]], [[1.0], [0.0]], 0.5, 1.0, history="zero-input"
    )
    before = res.t <= 0.5 + 1e-12
    assert np.allclose(res.x[before, 0, 0], 1.0) and np.allclose(res.x[before, 1, 0], 0.0)
    assert res.x[-1, 0, 0] < 1.0  # it acts after tau


@pytest.mark.properties
@settings(max_examples=max(5, settings().max_examples // 5))
@given(
    balanced_digraphs(min_nodes=2, max_nodes=4, weighted=True),
    st.sampled_from([(1.0, 2.0), (0.5, 1.0), (2.0, 3.0)]),
    st.integers(0, 2**31 - 1),
)
def test_margin_agrees_with_simulation_below_and_above(adjacency, gains, seed):
    """Double integrators on a balanced digraph: the simulated disagreement decays at 0.95 tau* and grows at 1.05 tau*."""
    K = np.array([gains])
    lams = graphs.laplacian_eigenvalues(adjacency)
    tau_star = delay.delay_margin(DOUBLE_A, DOUBLE_B, K, lams)
    x0 = np.random.default_rng(seed).normal(size=(adjacency.shape[0], 2))
    for factor, sign in ((1 - SIM_STEP, 1.0), (1 + SIM_STEP, -1.0)):
        tau = factor * tau_star
        sa = delay.spectral_abscissa(DOUBLE_A, DOUBLE_B, K, lams, tau)
        horizon = min(400.0, max(40 * tau, 12.0 / abs(sa)))  # >= 12 e-folds of the slowest mode
        res = simulate(DOUBLE_A, DOUBLE_B, K, adjacency, x0, tau, horizon)
        rate = fitted_decay_rate(res.t, res.disagreement(), t_start=horizon / 2)
        assert sign * rate > 0
        # and the fitted rate is the rightmost root's (the envelope of its oscillation)
        assert rate == pytest.approx(-sa, rel=0.05, abs=1e-3)


@pytest.mark.properties
@settings(max_examples=max(5, settings().max_examples // 3))
@given(digraphs(min_nodes=2, max_nodes=5, kind="undirected", weighted=True))
def test_undirected_single_integrators_lose_consensus_at_pi_over_2_lambda_max(adjacency):
    """Single integrators, undirected graph: consensus at 0.95 pi/(2 lambda_max), none at 1.05 pi/(2 lambda_max) (Olfati-Saber & Murray 2004, Thm. 10)."""
    lmax = float(np.max(np.linalg.eigvalsh(np.asarray(graphs.laplacian(adjacency)))))
    tau_star = math.pi / (2 * lmax)
    n = adjacency.shape[0]
    x0 = np.linspace(-1.0, 1.0, n)[:, None] + 0.1 * np.cos(np.arange(n))[:, None]
    for factor, sign in ((1 - SIM_STEP, 1.0), (1 + SIM_STEP, -1.0)):
        res = simulate([[0.0]], [[1.0]], [[1.0]], adjacency, x0, factor * tau_star, 120 * tau_star)
        rate = fitted_decay_rate(res.t, res.disagreement(), t_start=60 * tau_star)
        assert sign * rate > 0


@pytest.mark.properties
@given(balanced_digraphs(min_nodes=2, max_nodes=6, weighted=True), st.integers(0, 2**31 - 1))
def test_balanced_disagreement_decays_at_least_at_mirror_lambda2(adjacency, seed):
    """Balanced digraph, tau = 0: |delta(t)| <= exp(-lambda_2((L+L^T)/2) t) |delta(0)| (Olfati-Saber & Murray 2004, mirror graph)."""
    lam2 = graphs.mirror_lambda2(adjacency)
    x0 = np.random.default_rng(seed).normal(size=(adjacency.shape[0], 1))
    res = simulate([[0.0]], [[1.0]], [[1.0]], adjacency, x0, 0.0, 3.0 / lam2, max_step=0.01 / lam2)
    dn = res.disagreement_norm()
    bound = np.exp(-lam2 * res.t) * dn[0]
    # exp of a small matrix: relative error ~ 1e-14 per step, 300 steps
    assert np.all(dn <= bound * (1 + 1e-10) + 1e-13)
    # the average is invariant on a balanced digraph (1^T L = 0)
    assert np.allclose(res.x.mean(axis=1), x0.mean(), atol=1e-12)


def test_mirror_rate_is_tight_and_fails_just_above():
    """Undirected ring, delta(0) the Fiedler vector: the bound holds at lambda_2 and fails at 1.001 lambda_2."""
    ring = np.roll(np.eye(5), 1, axis=1) + np.roll(np.eye(5), -1, axis=1)
    Ls = graphs.mirror_laplacian(ring)
    w, V = np.linalg.eigh(Ls)
    lam2 = w[1]
    res = simulate([[0.0]], [[1.0]], [[1.0]], ring, V[:, 1:2], 0.0, 5.0, max_step=0.01)
    dn = res.disagreement_norm()
    assert np.all(dn <= np.exp(-lam2 * res.t) * dn[0] * (1 + 1e-10))
    assert dn[-1] > np.exp(-1.001 * lam2 * res.t[-1]) * dn[0]


def test_rate_and_frequency_match_the_rightmost_root():
    """Fitted rate = -Re s and oscillation frequency = Im s of the rightmost root (double integrators, directed ring)."""
    ring = np.roll(np.eye(3), 1, axis=1)
    K = np.array([[1.0, 2.0]])
    lams = graphs.laplacian_eigenvalues(ring)
    tau = 0.9 * delay.delay_margin(DOUBLE_A, DOUBLE_B, K, lams)  # the oscillatory root is rightmost
    roots = [
        delay.characteristic_roots(DOUBLE_A, DOUBLE_B, K, lam, tau, n_roots=1)[0] for lam in lams
    ]
    s = max(roots, key=lambda r: r.real)
    res = simulate(
        DOUBLE_A, DOUBLE_B, K, ring, [[1.0, 0.0], [0.0, 0.0], [-0.5, 0.3]], tau, 12.0 / -s.real
    )
    dis = res.disagreement()
    assert fitted_decay_rate(res.t, dis, t_start=res.t[-1] / 2) == pytest.approx(-s.real, rel=0.02)
    assert oscillation_frequency(res.t, dis, t_start=res.t[-1] / 2) == pytest.approx(
        abs(s.imag), rel=0.02
    )


def test_metrics_on_a_known_signal():
    t = np.linspace(0, 20, 4001)
    y = np.exp(-0.3 * t) * np.cos(2.0 * t + 0.4)
    assert fitted_decay_rate(t, y) == pytest.approx(0.3, rel=1e-3)
    assert oscillation_frequency(t, y) == pytest.approx(2.0, rel=1e-3)
    assert math.isnan(oscillation_frequency(t, np.exp(-t)))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"tau": -0.1}, "tau must be >= 0"),
        ({"x0": [[np.nan], [0.0]]}, "NaN"),
        ({"x0": [[1.0, 2.0], [0.0, 0.0]]}, "x0 must have 1 columns"),
        (
            {"adjacency": [[0, 0], [0, 0]]},
            r"^the graph has no directed spanning tree: the agents cannot reach consensus under \(S\.1\) for any gain or delay \(pass require_spanning_tree=False to simulate anyway\)$",
        ),
        ({"horizon": 0.0}, "horizon must be > 0"),
        ({"B": [[1.0], [0.0]]}, "B must have 1 rows"),
        ({"history": "linear"}, "history"),
    ],
)
def test_bad_input_is_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        simulate(**{**_GOOD_PAIR, **kwargs})


def test_zero_input_history_is_the_constant_history_solution_delayed_by_tau():
    """Zero-input history: d' = 0 on [0, tau), then d' = -c d(t - tau) with d = d0 on [0, tau]; so
    d(t) = d_const(t - tau) (the constant-history closed form, shifted by one delay)."""
    c, tau = 2.0, 0.3
    res = simulate(
        [[0.0]],
        [[1.0]],
        [[1.0]],
        [[0, c / 2], [c / 2, 0]],
        [[1.0], [0.0]],
        tau,
        5 * tau,
        history="zero-input",
    )
    d = res.x[:, 0, 0] - res.x[:, 1, 0]
    late = res.t >= tau
    exact = _steps_solution(c, tau, res.t[late] - tau)
    tol = 50 * np.finfo(float).eps * math.exp(c * res.t[-1])  # as for the constant history
    assert np.max(np.abs(d[late] - exact)) <= tol
    assert np.all(d[~late] == 1.0)


def test_grid_step_and_horizon():
    """h = tau / M with M = max(steps_per_delay, ceil(2 ||G|| tau), ceil(tau / max_step)); the grid
    ends at the first point at or past the horizon; tau = 0 steps with max_step (default horizon/1000)."""
    adj = [[0, 1], [1, 0]]  # G = -L, ||G|| = 2
    x0 = [[1.0], [0.0]]
    one = [[0.0]], [[1.0]], [[1.0]]
    assert simulate(*one, adj, x0, 0.5, 1.0).step == pytest.approx(0.5 / 20)  # steps_per_delay
    assert simulate(*one, adj, x0, 0.5, 1.0, steps_per_delay=3).step == pytest.approx(0.5 / 3)
    assert simulate(*one, adj, x0, 10.0, 12.0).step == pytest.approx(10.0 / 40)  # ceil(2 * 2 * 10)
    assert simulate(*one, adj, x0, 10.1, 12.0).step == pytest.approx(10.1 / 41)  # ceil(40.4)
    assert simulate(*one, adj, x0, 0.5, 1.0, max_step=0.01).step == pytest.approx(0.5 / 50)
    assert simulate(*one, adj, x0, 0.5, 1.0, max_step=0.1).step == pytest.approx(
        0.5 / 20
    )  # not coarser
    res = simulate(
        *one, adj, x0, 0.3, 1.0, steps_per_delay=7
    )  # h = 0.3/7: 1.0 / h = 23.33 -> 24 steps
    assert res.t.size == 25 and res.t[-1] >= 1.0 > res.t[-2]
    assert res.t[-1] == pytest.approx(24 * 0.3 / 7)
    exact = simulate(
        *one, adj, x0, 0.25, 1.0, steps_per_delay=4
    )  # 1.0 / h = 16 exactly: no extra point
    assert exact.t.size == 17 and exact.t[-1] == pytest.approx(1.0)
    free = simulate(*one, adj, x0, 0.0, 2.0)
    assert free.step == pytest.approx(2e-3) and free.t.size == 1001 and free.chain_terms == 0
    # tau = 0 is x' = -L x: d(t) = e^{-2 t} d(0)
    np.testing.assert_allclose(
        free.x[:, 0, 0] - free.x[:, 1, 0], np.exp(-2 * free.t), rtol=1e-12, atol=0
    )
    stepped = simulate(*one, adj, x0, 0.0, 2.0, max_step=0.3)  # 2 / 0.3 = 6.67 -> 7 steps
    assert stepped.step == 0.3 and stepped.t.size == 8


def _expected_chain(F_norm_h: float, G_norm_h: float, cap: int) -> int:
    """The smallest J with e^{|F| h} (|G| h)^{J+1} / (J+1)! < 1e-17 e^{-|F| h} (module docstring), at most cap."""
    for J in range(cap):
        if math.exp(F_norm_h) * G_norm_h ** (J + 1) / math.factorial(J + 1) < 1e-17 * math.exp(
            -F_norm_h
        ):
            return J
    return cap


@pytest.mark.parametrize(("a", "horizon"), [(0.0, 5.0), (0.0, 2.0), (-0.4, 5.0), (-40.0, 5.0)])
def test_chain_length_is_the_documented_truncation(a, horizon):
    """chain_terms J: the first neglected term E_{J+1} is below 1e-17 relative (or the chain covers the horizon).

    a = -40: ||F|| h = 1 makes the e^{+-||F|| h} factors count (J = 9; with ||F|| ignored it would be 8)."""
    tau = 0.5
    res = simulate([[a]], [[1.0]], [[1.0]], [[0, 1], [1, 0]], [[1.0], [0.0]], tau, horizon)
    h = res.step
    intervals = int(math.ceil(horizon / h - 1e-9)) // int(round(tau / h)) + 1
    assert res.chain_terms == _expected_chain(abs(a) * h, 2.0 * h, intervals)
    assert 1 <= res.chain_terms <= intervals


def test_stacked_x0_and_graphs_without_spanning_tree():
    """x0 may be stacked (N n,); require_spanning_tree=False simulates a graph that cannot agree."""
    K = np.array([[1.0, 2.0]])
    x0 = np.array([[1.0, 0.0], [0.0, 0.5], [-0.5, 0.3]])
    ring = np.roll(np.eye(3), 1, axis=1)
    a = simulate(DOUBLE_A, DOUBLE_B, K, ring, x0, 0.2, 1.0)
    b = simulate(DOUBLE_A, DOUBLE_B, K, ring, x0.ravel(), 0.2, 1.0)
    assert np.array_equal(a.x, b.x) and a.x.shape == (a.t.size, 3, 2)
    assert np.array_equal(
        x0, [[1.0, 0.0], [0.0, 0.5], [-0.5, 0.3]]
    )  # the caller's array is untouched
    split = [[0, 0], [0, 0]]  # two isolated agents: no spanning tree
    res = simulate(
        [[0.0]], [[1.0]], [[1.0]], split, [[1.0], [0.0]], 0.1, 1.0, require_spanning_tree=False
    )
    assert np.all(res.x[:, 0, 0] == 1.0) and np.all(
        res.x[:, 1, 0] == 0.0
    )  # no coupling: nothing moves


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"steps_per_delay": 0}, "steps_per_delay must be a positive integer"),
        ({"steps_per_delay": 2.0}, "steps_per_delay must be a positive integer"),
        ({"max_step": 0.0}, "max_step must be > 0"),
        ({"K": [[1.0, 1.0]]}, "K must have 1 columns"),
        ({"A": [[0.0, 1.0]]}, "A must be square"),
    ],
)
def test_more_bad_input_is_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        simulate(**{**_GOOD_PAIR, **kwargs})


def test_decay_rate_fit_windows_envelopes_and_refusals():
    """Monotone signals are fitted on every point, oscillating ones on their peaks; windows cut the data."""
    t = np.linspace(0.0, 10.0, 1001)
    two_rates = np.where(t < 5.0, np.exp(-1.0 * t), np.exp(-5.0) * np.exp(-3.0 * (t - 5.0)))
    assert fitted_decay_rate(t, two_rates, t_end=4.9) == pytest.approx(1.0, rel=1e-9)
    assert fitted_decay_rate(t, two_rates, t_start=5.1) == pytest.approx(3.0, rel=1e-9)
    assert fitted_decay_rate(t, np.exp(0.5 * t)) == pytest.approx(
        -0.5, rel=1e-9
    )  # growth: negative
    # the norm over the other axes: (T, 2) with both components e^{-t}: norm sqrt(2) e^{-t}
    assert fitted_decay_rate(t, np.stack([np.exp(-t), -np.exp(-t)], axis=1)) == pytest.approx(
        1.0, rel=1e-9
    )
    # an oscillation's upper envelope: |e^{-0.2 t} cos(3 t)| peaks lie on e^{-0.2 t} (within the grid)
    osc = np.exp(-0.2 * t) * np.cos(3.0 * t)
    assert fitted_decay_rate(t, osc) == pytest.approx(0.2, rel=2e-3)
    # exactly three peaks (t ~ 1.05, 2.09, 3.14 in [0, 3.2]) are an envelope; two (in [0, 2.2]) are not,
    # and every point is fitted (the zeros of cos pull log |y| down: 0.12 instead of 0.2)
    assert fitted_decay_rate(t, osc, t_end=3.2) == pytest.approx(0.2, rel=5e-3)
    m = t <= 2.2
    every = -np.polyfit(t[m], np.log(np.abs(osc[m])), 1)[0]
    assert every < 0.15
    assert fitted_decay_rate(t, osc, t_end=2.2) == pytest.approx(every, rel=1e-12)
    # a fit on every point of |cos| is 20x further off (the zeros pull log |y| down)
    lv = np.log(np.abs(osc))
    assert abs(-np.polyfit(t, lv, 1)[0] - 0.2) > 0.005
    with pytest.raises(
        ValueError,
        match=r"^fitted_decay_rate needs at least 2 points with \|y\| > 0 in the window$",
    ):
        fitted_decay_rate(t, np.zeros_like(t))
    with pytest.raises(
        ValueError,
        match=r"^fitted_decay_rate needs at least 2 points with \|y\| > 0 in the window$",
    ):
        fitted_decay_rate(t, np.exp(-t), t_start=4.999, t_end=5.001)  # one grid point in the window
    assert fitted_decay_rate(t, np.exp(-t), t_start=4.99, t_end=5.0) == pytest.approx(1.0, rel=1e-9)
    with pytest.raises(
        ValueError, match=r"^t and y must have the same length, got \(1001,\) and \(1000,\)$"
    ):
        fitted_decay_rate(t, np.exp(-t[:-1]))
    with pytest.raises(
        ValueError, match=r"^t and y must have the same length, got \(2, 1001\) and \(1001,\)$"
    ):
        fitted_decay_rate(np.stack([t, t]), np.exp(-t))


def test_oscillation_frequency_windows_components_and_refusals():
    t = np.linspace(0.0, 20.0, 4001)
    y = np.sin(2.0 * t)
    assert oscillation_frequency(t, y, t_start=5.0, t_end=10.0) == pytest.approx(2.0, rel=1e-4)
    # the component with the largest variance decides: (T, 2) with a small 5 rad/s and a large 2 rad/s one
    both = np.stack([0.01 * np.sin(5.0 * t), np.sin(2.0 * t + 0.3)], axis=1)
    assert oscillation_frequency(t, both) == pytest.approx(2.0, rel=1e-4)
    assert oscillation_frequency(t, both[:, ::-1]) == pytest.approx(2.0, rel=1e-4)
    # two crossings are not enough: nan; three are
    assert math.isnan(oscillation_frequency(t, np.sin(2.0 * t), t_end=2.0))  # one crossing (pi/2)
    assert oscillation_frequency(t, np.sin(2.0 * t + 0.1), t_end=4.8) == pytest.approx(
        2.0, rel=1e-3
    )
    assert math.isnan(oscillation_frequency(t[:2], y[:2]))  # fewer than 3 points
    with pytest.raises(
        ValueError, match=r"^t and y must have the same length, got \(4001,\) and \(4000,\)$"
    ):
        oscillation_frequency(t, y[:-1])


def test_the_envelope_fit_uses_exactly_the_peaks():
    """|y| = e^{-0.3 t} u(t) with u = 1 at every 10th sample and V-shaped dips of random depth in between:
    the local maxima are exactly those samples, which lie on e^{-0.3 t}, so the fitted rate is 0.3 to
    rounding (a fit shifted by one sample would see the random dips)."""
    t = np.round(np.arange(101) * 0.1, 12)
    depth = np.random.default_rng(4).uniform(0.3, 0.9, 10)
    k = np.arange(101)
    tri = 1.0 - np.abs((k % 10) - 5) / 5.0  # 0 at the peaks, 1 mid-way
    u = 1.0 - depth[np.minimum(k // 10, 9)] * tri
    y = np.exp(-0.3 * t) * u
    assert fitted_decay_rate(t, y) == pytest.approx(0.3, rel=1e-12)


def test_oscillation_window_start_and_exact_decimal_times():
    """t_start cuts the signal: 2 rad/s before t = 10, 5 rad/s after; times may be given as decimals."""
    from decimal import Decimal

    t = np.linspace(0.0, 20.0, 20001)
    y = np.where(t < 10.0, np.sin(2.0 * t), np.sin(5.0 * (t - 10.0)))
    assert oscillation_frequency(t, y, t_start=10.5) == pytest.approx(5.0, rel=1e-4)
    assert oscillation_frequency(t, y, t_end=9.5) == pytest.approx(2.0, rel=1e-4)
    # exact decimal time stamps (e.g. read from a file), 0 .. 8 s
    td = [Decimal(f"{v:.3f}") for v in t[:8001]]
    assert oscillation_frequency(td, np.sin(2.0 * t[:8001])) == pytest.approx(2.0, rel=1e-4)
    assert fitted_decay_rate(td, np.exp(-0.5 * t[:8001])) == pytest.approx(0.5, rel=1e-9)
