"""Tests of consensus_verify.sim.networked: exact sampled networks with delay, loss and noise.

The vectorised simulator is checked against an independent per-agent loop written
from the protocol (Fan et al., eq. (3)) and the timing alone, with
:func:`consensus_verify.sampled.discretize_delayed`; the reduced and decoupled
models against the full N-agent model (common events); and the paper's invariant
(the mean of a balanced network follows the open loop) in both directions.
"""

from __future__ import annotations

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad_vec

from consensus_verify.ads import ms_spectral_radius
from consensus_verify.closed_loop import case_a_modes, discretize_subsystem, iterate_modes
from consensus_verify.graphs import laplacian, reduced_laplacian, reduction_matrix
from consensus_verify.sampled import discretize_delayed
from consensus_verify.sim.networked import (
    _tables,
    discrete_noise_covariance,
    reduce_state,
    sample_events,
    settling_times,
    simulate_decoupled,
    simulate_network,
    simulate_reduced,
)
from consensus_verify.testing.strategies import delay_cases, digraphs, plants

T = 0.05
STEPS = 40
# Round-off tolerance (relative to the size of the trajectory): STEPS products of
# matrices of norm <= ~3 accumulate ~1e-14 relative error; the model transformations
# (M, U^{-1}) multiply it by cond(U) (bounded below).  1e-9 leaves a wide margin while
# any modelling error is O(1).
RTOL = 1e-9


def _gain(seed: int, p: int, n: int) -> np.ndarray:
    return 0.2 * np.random.default_rng(seed).standard_normal((p, n))


def _direct(
    A: np.ndarray, B: np.ndarray, K: np.ndarray, adj: np.ndarray, x0: np.ndarray,
    tau: np.ndarray, rec: np.ndarray, kind: str, noise: np.ndarray | None = None,
) -> np.ndarray:
    """Per-agent loop from the protocol and the timing (one run): packet u_i(j) sent at jT.

    In period k agent i's actuator receives u_i(k-(m-1)) at kT + tau' (if received) and
    otherwise holds; x_i(k+1) from discretize_delayed at that agent's delay.
    """
    N, n = x0.shape
    p = B.shape[1]
    x = x0.copy()
    h = np.zeros((N, p))
    sent: dict[tuple[int, int], np.ndarray] = {}
    out = [x.copy()]
    for k in range(tau.shape[0]):
        u = np.array([K @ sum(adj[i, j] * (x[j] - x[i]) for j in range(N)) for i in range(N)])
        xn = np.empty_like(x)
        for i in range(N):
            tk = tau[k] if kind == "common" else tau[k, i]
            sk = rec[k] if kind == "common" else rec[k, i]
            d = discretize_delayed(A, B, T, float(tk))
            sent[(i, k)] = u[i]
            arriving = sent.get((i, k - (d.m - 1)), np.zeros(p))
            if sk:
                xn[i] = d.Ad @ x[i] + d.B0 @ arriving + d.B1 @ h[i]
                h[i] = arriving
            else:
                xn[i] = d.Ad @ x[i] + d.BT @ h[i]
        if noise is not None:
            xn += noise[k]
        x = xn
        out.append(x.copy())
    return np.asarray(out)


@pytest.mark.properties
@pytest.mark.paper("fan")
@settings(max_examples=max(4, settings().max_examples // 4))
@given(
    plant=plants(min_states=1, max_states=2, max_inputs=2),
    adj=st.one_of(
        digraphs(min_nodes=2, max_nodes=4, kind="rooted"),
        digraphs(min_nodes=2, max_nodes=4, kind="strongly_connected", weighted=True),
    ),
    case=delay_cases(T, max_m=4),
    kind=st.sampled_from(["common", "independent"]),
    seed=st.integers(0, 2**32 - 1),
)
def test_vectorised_simulator_is_the_per_agent_loop(
    plant: tuple, adj: np.ndarray, case: tuple, kind: str, seed: int
) -> None:
    """The vectorised simulation (continuous delays) equals a per-agent loop of the delayed protocol, eq. (3).

    Delay cases m = 1..4 (tau up to 4 T: the held input comes from up to 3 periods back, every
    register of the delay line is used) and random delay ranges inside each case."""
    A, B, _ = plant
    N, n, p = adj.shape[0], A.shape[0], B.shape[1]
    m, rng_tau = case
    K = _gain(seed, p, n)
    x0 = np.random.default_rng(seed + 1).standard_normal((N, n))
    steps = 12
    ev = sample_events(steps, 1, N, T, rng_tau, 0.7, kind=kind, delay_levels=None, seed=seed)  # type: ignore[arg-type]
    res = simulate_network(A, B, K, adj, x0, T=T, tau_range=rng_tau, eta=0.7, steps=steps,
                           events=ev, delay_levels=None, store="all")
    assert np.all((ev.tau >= (m - 1) * T) & (ev.tau <= m * T))  # the drawn case is what runs
    ref = _direct(A, B, K, adj, x0, ev.tau[:, 0], ev.received[:, 0], kind)
    assert res.x is not None
    assert np.abs(res.x[0] - ref).max() <= RTOL * max(1.0, float(np.abs(ref).max()))


def test_delay_table_matches_discretize_delayed() -> None:
    """The batched delay table (one Van Loan exponential) equals discretize_delayed's B0 at every level."""
    A = np.array([[-1.6, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -16 / 15]])
    B = np.array([[1.667, 1.667], [0.0, 0.0], [-4.444, 4.444]])
    for rng_ in [(0.0, 0.01), (0.01, 0.02), (0.02, 0.03)]:
        levels = np.linspace(rng_[0] + 1e-4, rng_[1], 17)
        Ad, BT, tab, m = _tables(A, B, 0.01, levels)
        for i, tau in enumerate(levels):
            d = discretize_delayed(A, B, 0.01, float(tau))
            assert d.m == m
            assert np.abs(tab[:, :, i] - d.B0).max() <= 1e-15 * 100 * max(1.0, np.abs(d.B0).max())
        assert np.array_equal(Ad, d.Ad) and np.array_equal(BT, d.BT)


@pytest.mark.properties
@pytest.mark.paper("fan")
@settings(max_examples=max(5, settings().max_examples // 2))
@given(
    plant=plants(min_states=1, max_states=3, max_inputs=2),
    adj=digraphs(min_nodes=2, max_nodes=5, kind="strongly_connected", weighted=True),
    case=delay_cases(T, max_m=4),
    seed=st.integers(0, 2**32 - 1),
)
def test_reduced_model_reproduces_the_full_network(plant: tuple, adj: np.ndarray, case: tuple, seed: int) -> None:
    """With common events, z = x_i - x_1 of the N-agent simulation follows the reduced model with Lbar (eq. (5))."""
    A, B, _ = plant
    N, n, p = adj.shape[0], A.shape[0], B.shape[1]
    K = _gain(seed, p, n)
    rng = np.random.default_rng(seed)
    x0 = rng.standard_normal((2, N, n))
    w = 1e-2 * rng.standard_normal((STEPS, 2, N, n))
    full = simulate_network(A, B, K, adj, x0, T=T, tau_range=case[1], eta=0.8, steps=STEPS, runs=2,
                            seed=seed, noise=w, store="all", keep_events=True, delay_levels=64)
    assert full.events is not None and full.x is not None
    Lbar = reduced_laplacian(laplacian(adj))
    red = simulate_reduced(A, B, K, Lbar, reduce_state(x0), T=T, tau_range=case[1], eta=0.8,
                           events=full.events, noise=np.matmul(reduction_matrix(N), w))
    assert red.x is not None
    z_full = reduce_state(full.x)
    assert np.abs(z_full - red.x).max() <= RTOL * max(1.0, float(np.abs(z_full).max()))


@pytest.mark.properties
@pytest.mark.paper("fan")
@settings(max_examples=max(5, settings().max_examples // 2))
@given(
    plant=plants(min_states=1, max_states=3, max_inputs=2),
    adj=st.one_of(
        digraphs(min_nodes=2, max_nodes=5, kind="undirected", weighted=True),
        digraphs(min_nodes=2, max_nodes=5, kind="complete"),
    ),
    seed=st.integers(0, 2**32 - 1),
)
def test_decoupled_subsystems_reproduce_the_reduced_model(plant: tuple, adj: np.ndarray, seed: int) -> None:
    """With real diagonalisable Lbar = U diag(lambda) U^-1 the N-1 subsystems (eqs. (6), (7)) reproduce z; each is Psi_s."""
    A, B, _ = plant
    N, n, p = adj.shape[0], A.shape[0], B.shape[1]
    Lbar = reduced_laplacian(laplacian(adj))
    lam, U = np.linalg.eig(Lbar)
    assert np.all(np.abs(lam.imag) < 1e-9)  # undirected: similar to a symmetric matrix
    lam, U = lam.real, U.real
    condU = float(np.linalg.cond(U))
    K = _gain(seed, p, n)
    z0 = np.random.default_rng(seed).standard_normal((N - 1, n))
    ev = sample_events(STEPS, 1, N - 1, T, (0.0, T), 0.8, seed=seed, delay_levels=64)
    red = simulate_reduced(A, B, K, Lbar, z0, T=T, tau_range=(0.0, T), eta=0.8, events=ev)
    zt0 = np.linalg.solve(U, z0)
    dec = simulate_decoupled(A, B, K, lam, zt0, T=T, tau_range=(0.0, T), eta=0.8, events=ev)
    assert red.x is not None and dec.x is not None
    sc = max(1.0, float(np.abs(red.x).max()))
    assert np.abs(np.matmul(U, dec.x) - red.x).max() <= RTOL * condU * sc
    # subsystem i is the closed loop Psi_s of closed_loop with B_lambda = -lambda_i B, u = K z
    i = int(np.argmax(lam))
    modes = [case_a_modes(discretize_subsystem(A, B, lam[i], T, float(t)), K) for t in ev.tau[:, 0]]
    evs = [1 if r else 2 for r in ev.received[:, 0]]
    traj = iterate_modes(modes, evs, np.concatenate([zt0[i], np.zeros(p)]))
    assert np.abs(traj[:, :n] - dec.x[0, :, i]).max() <= RTOL * max(1.0, float(np.abs(traj).max()))


@pytest.mark.properties
@pytest.mark.paper("fan")
@settings(max_examples=max(5, settings().max_examples // 2))
@given(
    plant=plants(min_states=1, max_states=3, max_inputs=2),
    adj=digraphs(min_nodes=2, max_nodes=5, kind="undirected", weighted=True),
    case=delay_cases(T, max_m=4),
    seed=st.integers(0, 2**32 - 1),
)
def test_mean_follows_the_open_loop_on_balanced_graphs(plant: tuple, adj: np.ndarray, case: tuple, seed: int) -> None:
    """Balanced graph + common events: sum_i u_i = 0, so mean(x(k)) = A_d^k mean(x(0)) exactly (notes G)."""
    A, B, _ = plant
    N, n, p = adj.shape[0], A.shape[0], B.shape[1]
    K = _gain(seed, p, n)
    x0 = np.random.default_rng(seed).standard_normal((N, n))
    res = simulate_network(A, B, K, adj, x0, T=T, tau_range=case[1], eta=0.8, steps=STEPS, seed=seed,
                           store="all", delay_levels=64)
    assert res.x is not None
    Ad = discretize_delayed(A, B, T, 0.0).Ad
    mean = [x0.mean(axis=0)]
    for _ in range(STEPS):
        mean.append(Ad @ mean[-1])
    pred = np.asarray(mean)
    assert np.abs(res.x[0].mean(axis=1) - pred).max() <= RTOL * max(1.0, float(np.abs(res.x).max()))


# ---------------------------------------------------------------------------------------------
# the robot-like example: theta_inf = mean(theta0) + mean(omega0)/b
# ---------------------------------------------------------------------------------------------

_a, _b = 1.6, 16 / 15
ROBOT_A = np.array([[-_a, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -_b]])
ROBOT_B = np.array([[1.667, 1.667], [0.0, 0.0], [-4.444, 4.444]])
ROBOT_X0 = np.array([[1, 3, 2, 0, 5], [0, -2, 3, 1, 2], [0, 4, -1, 2, 3]], dtype=float).T  # rows: agents
COMPLETE5 = np.ones((5, 5)) - np.eye(5)


@pytest.fixture(scope="module")
def robot_gain() -> np.ndarray:
    """A stabilising test gain: discrete LQR of the lambda = 5 subsystem (delay-free), checked in MS below."""
    d = discretize_subsystem(ROBOT_A, ROBOT_B, 5.0, 0.01, 0.0)
    K_lqr, _, _ = control.dlqr(d.Ad, d.BT, np.eye(3), 100.0 * np.eye(2))
    K = -np.asarray(K_lqr)
    mds = [case_a_modes(discretize_subsystem(ROBOT_A, ROBOT_B, 5.0, 0.01, t), K) for t in np.linspace(0, 0.01, 11)]
    assert ms_spectral_radius([md.psi1 for md in mds], mds[0].psi2, 0.9) < 1.0
    return K


@pytest.mark.paper("fan")
def test_robot_consensus_azimuth_is_mean_theta_plus_mean_omega_over_b(robot_gain: np.ndarray) -> None:
    """Common events: theta -> mean(theta0) + mean(omega0)/b (the invariant of sum_i u_i = 0), v, omega -> 0."""
    res = simulate_network(ROBOT_A, ROBOT_B, robot_gain, COMPLETE5, ROBOT_X0, T=0.01, tau_range=(0.0, 0.01),
                           eta=0.9, horizon=40.0, runs=2, seed=3)
    theta_inf = ROBOT_X0[:, 1].mean() + ROBOT_X0[:, 2].mean() / _b
    final = res.final
    # the invariant theta_bar + omega_bar/b is exact (round-off ~1e-13 over 4000 steps) ...
    inv = final[:, :, 1].mean(axis=1) + final[:, :, 2].mean(axis=1) / _b
    assert np.abs(inv - theta_inf).max() <= 1e-10
    # ... and after 40 s the agents agree and v, omega have decayed (exponential rates ~1/s)
    assert np.abs(final[:, :, 1] - theta_inf).max() <= 1e-6
    assert np.abs(final[:, :, [0, 2]]).max() <= 1e-6


@pytest.mark.paper("fan")
def test_independent_losses_break_the_invariant(robot_gain: np.ndarray) -> None:
    """Per-agent losses/delays (a per-node network) break sum_i u_i = 0: the consensus azimuth moves off the invariant."""
    res = simulate_network(ROBOT_A, ROBOT_B, robot_gain, COMPLETE5, ROBOT_X0, T=0.01, tau_range=(0.0, 0.01),
                           eta=0.9, horizon=40.0, runs=4, seed=3, events="independent")
    theta_inf = ROBOT_X0[:, 1].mean() + ROBOT_X0[:, 2].mean() / _b
    inv = res.final[:, :, 1].mean(axis=1) + res.final[:, :, 2].mean(axis=1) / _b
    assert np.abs(inv - theta_inf).max() > 1e-6  # far above the 1e-10 round-off of the common case


# ---------------------------------------------------------------------------------------------
# outputs, randomness, noise
# ---------------------------------------------------------------------------------------------


def test_settling_time_follows_its_definition(robot_gain: np.ndarray) -> None:
    """Online settling times equal the definition applied to the stored disagreement history."""
    res = simulate_network(ROBOT_A, ROBOT_B, robot_gain, COMPLETE5, ROBOT_X0, T=0.01, tau_range=(0.0, 0.01),
                           eta=0.9, horizon=8.0, runs=3, seed=5, store="spread")
    assert res.spread is not None
    off = settling_times(res.spread, 0.01, 0.02)
    assert np.array_equal(off, res.settling_time)
    assert np.all(np.isfinite(res.settling_time)) and np.all(res.settling_time > 0)
    short = simulate_network(ROBOT_A, ROBOT_B, robot_gain, COMPLETE5, ROBOT_X0, T=0.01, tau_range=(0.0, 0.01),
                             eta=0.9, steps=3, runs=1, seed=5)
    assert np.all(np.isinf(short.settling_time))  # not settled within the horizon


def test_seeded_runs_are_reproducible_and_independent_of_threads(robot_gain: np.ndarray) -> None:
    """Same seed -> same result; 1 or 2 worker threads -> same result; sample_events replays the events."""
    kw = dict(T=0.01, tau_range=(0.0, 0.01), eta=0.9, steps=50, runs=7, seed=11, block=3,
              G=np.eye(3)[:, [0, 2]], noise_intensity=1e-3, keep_events=True)
    r1 = simulate_network(ROBOT_A, ROBOT_B, robot_gain, COMPLETE5, ROBOT_X0, workers=1, **kw)  # type: ignore[arg-type]
    r2 = simulate_network(ROBOT_A, ROBOT_B, robot_gain, COMPLETE5, ROBOT_X0, workers=2, **kw)  # type: ignore[arg-type]
    assert np.array_equal(r1.final, r2.final)
    ev = sample_events(50, 7, 5, 0.01, (0.0, 0.01), 0.9, seed=11, block=3)
    assert r1.events is not None
    assert np.array_equal(ev.tau, r1.events.tau) and np.array_equal(ev.received, r1.events.received)
    r3 = simulate_network(ROBOT_A, ROBOT_B, robot_gain, COMPLETE5, ROBOT_X0, workers=1,  # type: ignore[arg-type]
                          **{**kw, "seed": 12})
    assert not np.array_equal(r1.final, r3.final)


def test_discrete_noise_covariance_is_the_integral() -> None:
    """Van Loan's W_d equals int_0^T e^{As} G Q G^T e^{A^T s} ds (adaptive quadrature, rtol 1e-12)."""
    from scipy.linalg import expm

    G = np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
    Q = np.array([[2.0, 0.3], [0.3, 0.5]])
    W = discrete_noise_covariance(ROBOT_A, G, Q, 0.1)
    ref, _ = quad_vec(lambda s: expm(ROBOT_A * s) @ G @ Q @ G.T @ expm(ROBOT_A.T * s), 0.0, 0.1, epsrel=1e-12)
    assert np.abs(W - ref).max() <= 1e-12 * np.abs(ref).max()


def test_simulated_noise_has_the_discrete_covariance() -> None:
    """One step from rest with K = 0: x(1) = w, whose sample covariance matches W_d (2e5 samples)."""
    G = np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
    W = discrete_noise_covariance(ROBOT_A, G, 0.4, 0.1)
    res = simulate_network(ROBOT_A, ROBOT_B, np.zeros((2, 3)), COMPLETE5, np.zeros((5, 3)), T=0.1,
                           tau_range=(0.0, 0.1), eta=0.9, steps=1, runs=40000, seed=1, G=G, noise_intensity=0.4)
    S = res.final.reshape(-1, 3)
    C = S.T @ S / S.shape[0]
    # 2e5 Gaussian samples: the relative standard error of a (co)variance is <= sqrt(2/2e5) ~ 0.3 %;
    # 2 % (normalised by sqrt(W_ii W_jj)) is > 6 standard errors
    d = np.sqrt(np.diag(W))
    assert np.abs((C - W) / np.outer(d, d)).max() <= 0.02


# ---------------------------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------------------------


def _sim(**over: object) -> object:
    A = over.pop("A", ROBOT_A)
    x0 = over.pop("x0", ROBOT_X0)
    adj = over.pop("adj", COMPLETE5)
    kw: dict[str, object] = dict(T=0.01, tau_range=(0.0, 0.01), eta=0.9, steps=5)
    kw.update(over)
    return simulate_network(A, ROBOT_B, np.zeros((2, 3)), adj, x0, **kw)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "over, match",
    [
        (dict(eta=1.5), "eta"),  # eta = 1 (loss-free) is allowed
        (dict(eta=0.0), "eta"),
        (dict(tau_range=(0.005, 0.015)), "spans two delay cases"),
        (dict(x0=np.zeros((4, 3))), "x0 must have shape"),
        (dict(x0=np.full((5, 3), np.nan)), "x0 contains NaN"),
        (dict(A=np.full((3, 3), np.inf)), "A contains inf"),
        (dict(adj=np.array([[0.0, 0.0], [0.0, 0.0]])), "spanning tree"),
        (dict(steps=5, horizon=1.0), "exactly one of steps and horizon"),
        (dict(store="everything"), "store must be"),
        (dict(events="sometimes"), "events must be"),
    ],
)
def test_bad_input(over: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        _sim(**over)


def test_replayed_delay_outside_the_case_range() -> None:
    ev = sample_events(5, 1, 5, 0.01, (0.01, 0.02), 0.9, seed=0)  # case B delays
    with pytest.raises(ValueError, match="outside the case's delay range"):
        _sim(events=ev)  # simulated as case A (0, 0.01]


def test_reduced_model_refuses_independent_events() -> None:
    ev = sample_events(5, 1, 4, 0.01, (0.0, 0.01), 0.9, kind="independent", seed=0)
    with pytest.raises(ValueError, match="do not reduce"):
        simulate_reduced(ROBOT_A, ROBOT_B, np.zeros((2, 3)), 5 * np.eye(4), np.zeros((4, 3)), T=0.01,
                         tau_range=(0.0, 0.01), eta=0.9, events=ev)


def test_complex_eigenvalues_refused_by_the_decoupled_model() -> None:
    ev = sample_events(5, 1, 2, 0.01, (0.0, 0.01), 0.9, seed=0)
    with pytest.raises(ValueError, match="eigenvalues must be real"):
        simulate_decoupled(ROBOT_A, ROBOT_B, np.zeros((2, 3)), [1 + 1j, 1 - 1j], np.zeros((2, 3)), T=0.01,
                           tau_range=(0.0, 0.01), eta=0.9, events=ev)
