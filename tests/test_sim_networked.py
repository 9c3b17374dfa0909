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
    NetworkedSimResult,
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
    A: np.ndarray,
    B: np.ndarray,
    K: np.ndarray,
    adj: np.ndarray,
    x0: np.ndarray,
    tau: np.ndarray,
    rec: np.ndarray,
    kind: str,
    noise: np.ndarray | None = None,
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
    res = simulate_network(
        A,
        B,
        K,
        adj,
        x0,
        T=T,
        tau_range=rng_tau,
        eta=0.7,
        steps=steps,
        events=ev,
        delay_levels=None,
        store="all",
    )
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
def test_reduced_model_reproduces_the_full_network(
    plant: tuple, adj: np.ndarray, case: tuple, seed: int
) -> None:
    """With common events, z = x_i - x_1 of the N-agent simulation follows the reduced model with Lbar (eq. (5))."""
    A, B, _ = plant
    N, n, p = adj.shape[0], A.shape[0], B.shape[1]
    K = _gain(seed, p, n)
    rng = np.random.default_rng(seed)
    x0 = rng.standard_normal((2, N, n))
    w = 1e-2 * rng.standard_normal((STEPS, 2, N, n))
    full = simulate_network(
        A,
        B,
        K,
        adj,
        x0,
        T=T,
        tau_range=case[1],
        eta=0.8,
        steps=STEPS,
        runs=2,
        seed=seed,
        noise=w,
        store="all",
        keep_events=True,
        delay_levels=64,
    )
    assert full.events is not None and full.x is not None
    Lbar = reduced_laplacian(laplacian(adj))
    red = simulate_reduced(
        A,
        B,
        K,
        Lbar,
        reduce_state(x0),
        T=T,
        tau_range=case[1],
        eta=0.8,
        events=full.events,
        noise=np.matmul(reduction_matrix(N), w),
    )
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
def test_decoupled_subsystems_reproduce_the_reduced_model(
    plant: tuple, adj: np.ndarray, seed: int
) -> None:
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
def test_mean_follows_the_open_loop_on_balanced_graphs(
    plant: tuple, adj: np.ndarray, case: tuple, seed: int
) -> None:
    """Balanced graph + common events: sum_i u_i = 0, so mean(x(k)) = A_d^k mean(x(0)) exactly (notes G)."""
    A, B, _ = plant
    N, n, p = adj.shape[0], A.shape[0], B.shape[1]
    K = _gain(seed, p, n)
    x0 = np.random.default_rng(seed).standard_normal((N, n))
    res = simulate_network(
        A,
        B,
        K,
        adj,
        x0,
        T=T,
        tau_range=case[1],
        eta=0.8,
        steps=STEPS,
        seed=seed,
        store="all",
        delay_levels=64,
    )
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
ROBOT_X0 = np.array(
    [[1, 3, 2, 0, 5], [0, -2, 3, 1, 2], [0, 4, -1, 2, 3]], dtype=float
).T  # rows: agents
COMPLETE5 = np.ones((5, 5)) - np.eye(5)


@pytest.fixture(scope="module")
def robot_gain() -> np.ndarray:
    """A stabilising test gain: discrete LQR of the lambda = 5 subsystem (delay-free), checked in MS below."""
    d = discretize_subsystem(ROBOT_A, ROBOT_B, 5.0, 0.01, 0.0)
    K_lqr, _, _ = control.dlqr(d.Ad, d.BT, np.eye(3), 100.0 * np.eye(2))
    K = -np.asarray(K_lqr)
    mds = [
        case_a_modes(discretize_subsystem(ROBOT_A, ROBOT_B, 5.0, 0.01, t), K)
        for t in np.linspace(0, 0.01, 11)
    ]
    assert ms_spectral_radius([md.psi1 for md in mds], mds[0].psi2, 0.9) < 1.0
    return K


def _robot_network(gain: np.ndarray, **overrides: object) -> NetworkedSimResult:
    """simulate_network of the robot example on COMPLETE5 from ROBOT_X0 with gain ``gain``.

    Shared defaults: T = 0.01, case-A delays tau in (0, 0.01], reception rate eta = 0.9; a call
    gives the rest (steps or horizon, runs, seed, store, events, ...) and may override these."""
    kw: dict[str, object] = dict(T=0.01, tau_range=(0.0, 0.01), eta=0.9)
    kw.update(overrides)
    return simulate_network(ROBOT_A, ROBOT_B, gain, COMPLETE5, ROBOT_X0, **kw)  # type: ignore[arg-type]


@pytest.mark.paper("fan")
def test_robot_consensus_azimuth_is_mean_theta_plus_mean_omega_over_b(
    robot_gain: np.ndarray,
) -> None:
    """Common events: theta -> mean(theta0) + mean(omega0)/b (the invariant of sum_i u_i = 0), v, omega -> 0."""
    res = _robot_network(
        robot_gain,
        horizon=40.0,
        runs=2,
        seed=3,
    )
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
    res = _robot_network(
        robot_gain,
        horizon=40.0,
        runs=4,
        seed=3,
        events="independent",
    )
    theta_inf = ROBOT_X0[:, 1].mean() + ROBOT_X0[:, 2].mean() / _b
    inv = res.final[:, :, 1].mean(axis=1) + res.final[:, :, 2].mean(axis=1) / _b
    assert np.abs(inv - theta_inf).max() > 1e-6  # far above the 1e-10 round-off of the common case


# ---------------------------------------------------------------------------------------------
# outputs, randomness, noise
# ---------------------------------------------------------------------------------------------


def test_settling_time_follows_its_definition(robot_gain: np.ndarray) -> None:
    """Online settling times equal the definition applied to the stored disagreement history."""
    res = _robot_network(
        robot_gain,
        horizon=8.0,
        runs=3,
        seed=5,
        store="spread",
    )
    assert res.spread is not None
    off = settling_times(res.spread, 0.01, 0.02)
    assert np.array_equal(off, res.settling_time)
    assert np.all(np.isfinite(res.settling_time)) and np.all(res.settling_time > 0)
    short = _robot_network(
        robot_gain,
        steps=3,
        runs=1,
        seed=5,
    )
    assert np.all(np.isinf(short.settling_time))  # not settled within the horizon


def test_seeded_runs_are_reproducible_and_independent_of_threads(robot_gain: np.ndarray) -> None:
    """Same seed -> same result; 1 or 2 worker threads -> same result; sample_events replays the events."""
    kw = dict(
        steps=50,
        runs=7,
        seed=11,
        block=3,
        G=np.eye(3)[:, [0, 2]],
        noise_intensity=1e-3,
        keep_events=True,
    )
    r1 = _robot_network(robot_gain, workers=1, **kw)
    r2 = _robot_network(robot_gain, workers=2, **kw)
    assert np.array_equal(r1.final, r2.final)
    ev = sample_events(50, 7, 5, 0.01, (0.0, 0.01), 0.9, seed=11, block=3)
    assert r1.events is not None
    assert np.array_equal(ev.tau, r1.events.tau) and np.array_equal(ev.received, r1.events.received)
    r3 = _robot_network(robot_gain, workers=1, **{**kw, "seed": 12})
    assert not np.array_equal(r1.final, r3.final)


def test_discrete_noise_covariance_is_the_integral() -> None:
    """Van Loan's W_d equals int_0^T e^{As} G Q G^T e^{A^T s} ds (adaptive quadrature, rtol 1e-12)."""
    from scipy.linalg import expm

    G = np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
    Q = np.array([[2.0, 0.3], [0.3, 0.5]])
    W = discrete_noise_covariance(ROBOT_A, G, Q, 0.1)
    ref, _ = quad_vec(
        lambda s: expm(ROBOT_A * s) @ G @ Q @ G.T @ expm(ROBOT_A.T * s), 0.0, 0.1, epsrel=1e-12
    )
    assert np.abs(W - ref).max() <= 1e-12 * np.abs(ref).max()


def _one_noisy_step_from_rest(
    A: np.ndarray, B: np.ndarray, adj: np.ndarray, G: np.ndarray, Q: float | np.ndarray, runs: int
) -> NetworkedSimResult:
    """One period T = 0.1 from x0 = 0 with K = 0 (tau in (0, 0.1], eta = 0.9, seed 1): the
    final state of every agent is its noise increment w alone, of covariance W_d(A, G, Q, 0.1)."""
    n, p = B.shape
    kw = dict(T=0.1, tau_range=(0.0, 0.1), eta=0.9, steps=1, runs=runs, seed=1)
    zero_x0 = np.zeros((adj.shape[0], n))
    return simulate_network(A, B, np.zeros((p, n)), adj, zero_x0, G=G, noise_intensity=Q, **kw)  # type: ignore[arg-type]


def test_simulated_noise_has_the_discrete_covariance() -> None:
    """One step from rest with K = 0: x(1) = w, whose sample covariance matches W_d (2e5 samples)."""
    G = np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
    W = discrete_noise_covariance(ROBOT_A, G, 0.4, 0.1)
    res = _one_noisy_step_from_rest(ROBOT_A, ROBOT_B, COMPLETE5, G, 0.4, runs=40000)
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
    B = over.pop("B", ROBOT_B)
    K = over.pop("K", np.zeros((2, 3)))
    kw: dict[str, object] = dict(T=0.01, tau_range=(0.0, 0.01), eta=0.9, steps=5)
    kw.update(over)
    return simulate_network(A, B, K, adj, x0, **kw)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "over, match",
    [
        (
            dict(eta=1.5),
            r"^eta \(reception rate, in \(0, 1\]; 1 = no loss\) must lie",
        ),  # eta = 1 (loss-free) is allowed
        (dict(eta=0.0), r"^eta \(reception rate"),
        (dict(tau_range=(0.005, 0.015)), r"^tau_range = \(0.005, 0.015\) spans two delay cases"),
        (dict(x0=np.zeros((4, 3))), "^x0 must have shape"),
        (dict(x0=np.full((5, 3), np.nan)), "^x0 contains NaN"),
        (dict(A=np.full((3, 3), np.inf)), "^A contains inf"),
        (
            dict(adj=np.array([[0.0, 0.0], [0.0, 0.0]])),
            "^the communication graph has no directed spanning tree: consensus is impossible$",
        ),
        (dict(steps=5, horizon=1.0), "^give exactly one of steps and horizon$"),
        (dict(store="everything"), "^store must be"),
        (dict(events="sometimes"), "^events must be"),
    ],
)
def test_bad_input(over: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        _sim(**over)


def test_replayed_delay_outside_the_case_range() -> None:
    ev = sample_events(5, 1, 5, 0.01, (0.01, 0.02), 0.9, seed=0)  # case B delays
    with pytest.raises(
        ValueError, match=r"^event delays \[.*\] lie outside the case's delay range \[0.0, 0.01\]$"
    ):
        _sim(events=ev)  # simulated as case A (0, 0.01]


def test_reduced_model_refuses_independent_events() -> None:
    ev = sample_events(5, 1, 4, 0.01, (0.0, 0.01), 0.9, kind="independent", seed=0)
    with pytest.raises(
        ValueError,
        match=r"^independent per-agent events do not reduce to the N-1 subsystems \(each agent has its own delay and loss\); use simulate_network$",
    ):
        simulate_reduced(
            ROBOT_A,
            ROBOT_B,
            np.zeros((2, 3)),
            5 * np.eye(4),
            np.zeros((4, 3)),
            T=0.01,
            tau_range=(0.0, 0.01),
            eta=0.9,
            events=ev,
        )


def test_complex_eigenvalues_refused_by_the_decoupled_model() -> None:
    ev = sample_events(5, 1, 2, 0.01, (0.0, 0.01), 0.9, seed=0)
    with pytest.raises(
        ValueError, match=r"^eigenvalues must be real \(complex ones need 2x2-block subsystems\)$"
    ):
        simulate_decoupled(
            ROBOT_A,
            ROBOT_B,
            np.zeros((2, 3)),
            [1 + 1j, 1 - 1j],
            np.zeros((2, 3)),
            T=0.01,
            tau_range=(0.0, 0.01),
            eta=0.9,
            events=ev,
        )


# ---------------------------------------------------------------------------------------------
# the random streams, the delay table, blocks and outputs
# ---------------------------------------------------------------------------------------------

# a scalar agent: W_d and its factor are scalars (no eigenvector-sign convention involved)
A1 = np.array([[-0.5]])
B1 = np.array([[1.0]])
K1 = np.array([[0.3]])
RING3 = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])


def test_delay_levels_are_the_cell_midpoints_and_all_are_drawn() -> None:
    """delay_levels = 4 on (0, 0.01): the levels are the midpoints 0.00125 + 0.0025 k, each drawn, tau = levels[level]."""
    ev = sample_events(
        500, 4, 2, 0.01, (0.0, 0.01), 0.5, kind="independent", delay_levels=4, seed=3
    )
    assert ev.levels is not None and ev.level is not None
    np.testing.assert_allclose(ev.levels, [0.00125, 0.00375, 0.00625, 0.00875], rtol=0, atol=1e-15)
    assert ev.tau.shape == ev.level.shape == ev.received.shape == (500, 4, 2)
    assert ev.steps == 500 and ev.runs == 4 and ev.kind == "independent"
    assert np.array_equal(ev.tau, ev.levels[ev.level])
    assert set(np.unique(ev.level).tolist()) == {0, 1, 2, 3}  # 4000 draws: each level ~1000 times
    # Bernoulli(0.5) receptions: 4000 draws, standard error 0.008; 0.05 is > 6 of them
    assert abs(ev.received.mean() - 0.5) <= 0.05


def test_continuous_delays_fill_the_range() -> None:
    """delay_levels=None: uniform delays inside (T, 2T] (case B), spread over the whole range."""
    ev = sample_events(400, 3, 2, 0.01, (0.01, 0.02), 0.9, delay_levels=None, seed=4)
    assert ev.level is None and ev.levels is None
    assert ev.tau.min() >= 0.01 and ev.tau.max() <= 0.02
    # 1200 uniform draws: the extremes lie within ~1e-5 of the ends with overwhelming probability
    assert ev.tau.min() < 0.0101 and ev.tau.max() > 0.0199
    assert np.unique(ev.tau).size == ev.tau.size  # continuous: no repeated value


def test_a_fixed_delay_consumes_no_randomness() -> None:
    """A fixed delay draws no delays: the tabulated and the continuous model give the same losses."""
    a = sample_events(300, 2, 3, 0.01, (0.005, 0.005), 0.6, delay_levels=1024, seed=8)
    b = sample_events(300, 2, 3, 0.01, 0.005, 0.6, delay_levels=None, seed=8)
    assert np.array_equal(a.received, b.received)
    assert np.all(a.tau == 0.005) and np.all(b.tau == 0.005)
    assert a.levels is not None and a.levels.tolist() == [0.005] and np.all(a.level == 0)
    assert not a.received.all() and a.received.any()


def test_events_longer_than_one_chunk_are_replayed_exactly() -> None:
    """300 steps (more than one chunk of drawn events): a run's kept events are those of sample_events."""
    x0 = np.array([[1.0], [0.0], [-1.0]])
    kw = dict(T=0.01, tau_range=(0.0, 0.01), eta=0.7, steps=300, runs=2)
    for kind in ("common", "independent"):
        res = simulate_network(
            A1, B1, K1, RING3, x0, seed=21, keep_events=True, events=kind, delay_levels=8, **kw
        )  # type: ignore[arg-type]
        ev = sample_events(300, 2, 3, 0.01, (0.0, 0.01), 0.7, kind=kind, delay_levels=8, seed=21)  # type: ignore[arg-type]
        assert res.events is not None and res.events.level is not None and ev.level is not None
        assert res.events.tau.shape == ev.tau.shape
        assert np.array_equal(res.events.tau, ev.tau)
        assert np.array_equal(res.events.received, ev.received)
        assert np.array_equal(res.events.level, ev.level)
        # replaying them gives the same run
        rep = simulate_network(A1, B1, K1, RING3, x0, events=ev, **kw)  # type: ignore[arg-type]
        assert np.array_equal(rep.final, res.final)


def test_multi_block_events_and_levels_concatenate_like_sample_events() -> None:
    """Runs split into blocks of 2 (3 blocks): kept events, levels and all outputs concatenate in run order."""
    x0 = np.random.default_rng(0).standard_normal((5, 3, 1))
    kw = dict(
        T=0.01,
        tau_range=(0.0, 0.01),
        eta=0.8,
        steps=20,
        runs=5,
        seed=2,
        delay_levels=16,
        store="all",
    )
    res = simulate_network(A1, B1, K1, RING3, x0, block=2, keep_events=True, workers=1, **kw)  # type: ignore[arg-type]
    ev = sample_events(20, 5, 3, 0.01, (0.0, 0.01), 0.8, delay_levels=16, seed=2, block=2)
    assert res.events is not None and res.events.level is not None and ev.level is not None
    assert np.array_equal(res.events.level, ev.level) and np.array_equal(res.events.tau, ev.tau)
    # the same events replayed in one block: identical trajectories (events fixed, no noise)
    one = simulate_network(A1, B1, K1, RING3, x0, **{**kw, "seed": None}, events=ev)  # type: ignore[arg-type]
    many = simulate_network(
        A1, B1, K1, RING3, x0, **{**kw, "seed": None}, events=ev, block=2, workers=2
    )  # type: ignore[arg-type]
    assert res.x is not None and one.x is not None and many.x is not None
    for name in ("x", "spread", "final", "held", "settling_time"):
        assert np.array_equal(getattr(one, name), getattr(res, name)), name
        assert np.array_equal(getattr(many, name), getattr(res, name)), name
    assert many.events is ev and one.t.tolist() == many.t.tolist()


def test_noise_increments_are_the_seeded_gaussians_times_the_factor() -> None:
    """noise_intensity on a scalar agent: w = sqrt(W_d) z with z the block's noise stream, drawn in sample order.

    W_d = Q (1 - e^{2 a T}) / (-2 a) for x' = a x + xi (closed form); 40 steps span three draw chunks,
    runs in blocks of 2 (each block its own child stream of SeedSequence(seed))."""
    a, Q, T_, steps, R, N = -0.5, 0.2, 0.05, 40, 3, 3
    Wd = Q * (1.0 - np.exp(2 * a * T_)) / (-2 * a)
    assert discrete_noise_covariance(A1, [[1.0]], Q, T_)[0, 0] == pytest.approx(Wd, rel=1e-13)
    x0 = np.array([[1.0], [0.0], [-1.0]])
    kw = dict(T=T_, tau_range=(0.0, T_), eta=0.8, steps=steps, runs=R, delay_levels=16, store="all")
    res = simulate_network(
        A1, B1, K1, RING3, x0, G=[[1.0]], noise_intensity=Q, seed=5, block=2, keep_events=True, **kw
    )  # type: ignore[arg-type]
    w = np.empty((steps, R, N, 1))
    for b, child in enumerate(np.random.SeedSequence(5).spawn(2)):
        z = np.random.default_rng(child.spawn(2)[1]).standard_normal(
            (steps, 1, N * min(2, R - 2 * b))
        )
        r = min(2, R - 2 * b)
        w[:, 2 * b : 2 * b + r, :, 0] = np.sqrt(Wd) * z.reshape(steps, N, r).transpose(0, 2, 1)
    assert res.events is not None
    ref = simulate_network(A1, B1, K1, RING3, x0, noise=w, events=res.events, **kw)  # type: ignore[arg-type]
    assert res.x is not None and ref.x is not None
    # the same numbers through two products: round-off ~1e-16 per step
    assert np.abs(res.x - ref.x).max() <= 1e-12
    assert np.abs(res.x[:, 1:] - res.x[:, :-1]).max() > 1e-3  # the noise is there
    # zero intensity is no noise at all
    quiet = simulate_network(A1, B1, K1, RING3, x0, G=[[1.0]], noise_intensity=0.0, seed=5, **kw)  # type: ignore[arg-type]
    plain = simulate_network(A1, B1, K1, RING3, x0, seed=5, **kw)  # type: ignore[arg-type]
    assert np.array_equal(quiet.final, plain.final)


def test_noise_factor_has_the_rank_of_the_covariance() -> None:
    """A = 0: W_d = T G Q G^T has rank 1 for one noise channel; the simulated increments live on G's column."""
    A0 = np.zeros((2, 2))
    Gm = np.array([[1.0], [0.0]])
    W = discrete_noise_covariance(A0, Gm, 3.0, 0.1)
    np.testing.assert_allclose(W, [[0.3, 0.0], [0.0, 0.0]], rtol=1e-14, atol=1e-16)
    res = _one_noisy_step_from_rest(A0, np.array([[0.0], [1.0]]), RING3, Gm, 3.0, runs=2000)
    assert np.all(res.final[..., 1] == 0.0)  # no noise on the second coordinate
    # 6000 samples of N(0, 0.3): the sample variance is within 10 % (> 5 standard errors)
    assert abs(np.var(res.final[..., 0]) / 0.3 - 1.0) <= 0.1


def test_consensus_value_is_the_agent_mean_of_the_final_state(robot_gain: np.ndarray) -> None:
    res = _robot_network(
        robot_gain,
        steps=10,
        runs=2,
        seed=1,
        store="final",
    )
    cv = res.consensus_value()
    assert cv.shape == (2, 3)
    np.testing.assert_allclose(cv, res.final.sum(axis=1) / 5, rtol=1e-15, atol=1e-15)
    assert res.x is None and res.spread is None  # store="final" keeps only the end


def test_decimate_saves_every_kth_sample_and_the_last() -> None:
    """decimate = 7 over 60 steps saves samples 0, 7, ..., 56 and 60, equal to the full run's."""
    x0 = np.array([[1.0], [0.0], [-1.0]])
    kw = dict(T=0.01, tau_range=(0.0, 0.01), eta=0.8, steps=60, seed=3, delay_levels=16)
    full = simulate_network(A1, B1, K1, RING3, x0, store="all", **kw)  # type: ignore[arg-type]
    dec = simulate_network(A1, B1, K1, RING3, x0, store="all", decimate=7, **kw)  # type: ignore[arg-type]
    idx = [0, 7, 14, 21, 28, 35, 42, 49, 56, 60]
    np.testing.assert_allclose(dec.t, 0.01 * np.array(idx), rtol=1e-15, atol=0)
    assert (
        full.x is not None
        and dec.x is not None
        and full.spread is not None
        and dec.spread is not None
    )
    assert np.array_equal(dec.x, full.x[:, idx]) and np.array_equal(dec.spread, full.spread[:, idx])
    assert np.array_equal(dec.settling_time, full.settling_time)  # online, from every sample
    sp = simulate_network(A1, B1, K1, RING3, x0, store="spread", decimate=7, **kw)  # type: ignore[arg-type]
    assert sp.x is None and sp.spread is not None and np.array_equal(sp.spread, dec.spread)
    # the spread is max_i x_i - min_i x_i of the stored states
    np.testing.assert_array_equal(
        dec.spread[..., 0], dec.x[..., 0].max(axis=2) - dec.x[..., 0].min(axis=2)
    )
    # a horizon of 0.6 s is 60 samples of T = 0.01 (rounded, not truncated: 0.6/0.01 = 59.999...)
    hz = simulate_network(
        A1,
        B1,
        K1,
        RING3,
        x0,
        T=0.01,
        tau_range=(0.0, 0.01),
        eta=0.8,
        horizon=0.6,
        seed=3,
        delay_levels=16,
    )
    assert hz.t[-1] == pytest.approx(0.6) and np.array_equal(hz.final, full.final)


def test_per_run_initial_states_and_an_agreeing_coordinate_settle_at_zero() -> None:
    """x0 of shape (runs, N, n) is used run by run; a coordinate already in agreement has settling time 0."""
    A2 = np.array([[-0.2, 1.0], [0.0, -0.3]])
    B2 = np.array([[0.0], [1.0]])
    K2 = np.array([[0.2, 0.1]])
    x0 = np.stack(
        [
            np.array([[1.0, 0.5], [0.0, 0.5], [-1.0, 0.5]]),
            np.array([[2.0, 0.5], [0.0, 0.5], [0.0, 0.5]]),
        ]
    )
    # a fixed delay and no loss: no randomness, so runs can be compared one by one
    kw = dict(T=0.05, tau_range=0.02, eta=1.0, steps=30, store="spread")
    both = simulate_network(A2, B2, K2, RING3, x0, runs=2, **kw)  # type: ignore[arg-type]
    for r in range(2):
        one = simulate_network(A2, B2, K2, RING3, x0[r], runs=1, **kw)  # type: ignore[arg-type]
        np.testing.assert_allclose(both.final[r], one.final[0], rtol=0, atol=1e-14)
    assert np.all(both.settling_time[:, 1] == 0.0)  # spread_1(0) = 0: 0 by definition
    assert both.spread is not None and np.all(
        both.spread[:, 1:, 1] > 0
    )  # even though it moves later
    assert np.array_equal(settling_times(both.spread, 0.05, 0.02), both.settling_time)


def test_settling_times_follow_the_definition_on_hand_made_histories() -> None:
    """k* = last sample with spread > 2 % of spread(0); T (k* + 1), 0 if spread(0) = 0, inf if the last exceeds."""
    S = np.array(
        [
            [
                [1.0, 0.0],
                [0.5, 1.0],
                [0.03, 1.0],
                [0.01, 1.0],
                [0.0, 1.0],
            ],  # k* = 2 ; spread(0) = 0
            [
                [1.0, 2.0],
                [0.5, 0.02],
                [0.3, 0.04],
                [0.2, 0.0],
                [0.1, 0.0],
            ],  # last exceeds ; k* = 2 (0.04 > 0.04? no) -> k* = 0
            [
                [1.0, 1.0],
                [0.02, 0.021],
                [0.0, 0.0],
                [0.0, 0.0],
                [0.0, 0.0],
            ],  # exactly at 2 %: not above ; just above
        ]
    )
    got = settling_times(S, 0.1, 0.02)
    np.testing.assert_allclose(got, [[0.3, 0.0], [np.inf, 0.1], [0.1, 0.2]], rtol=1e-15, atol=0)
    with pytest.raises(
        ValueError, match=r"^spread must have shape \(runs, steps \+ 1, n\), got \(5, 2\)$"
    ):
        settling_times(S[0], 0.1)
    # the same definition for any fraction: with 0, k* is the last sample with a positive spread,
    # as in the simulator's online count (it once returned 0 here: sample 0 was dropped for fraction 0)
    S0 = np.array([[[1.0], [0.0], [0.0]], [[1.0], [0.5], [0.0]]])
    np.testing.assert_allclose(settling_times(S0, 0.1, 0.0)[:, 0], [0.1, 0.2], rtol=1e-15, atol=0)
    # fraction 1: the spread never exceeds its initial value, k* = -1
    np.testing.assert_array_equal(settling_times(S0, 0.1, 1.0)[:, 0], [0.0, 0.0])


def test_reduced_model_with_an_initial_held_difference() -> None:
    """simulate_reduced's h0: the held-input difference at t = 0 enters as x(1) = Ad z0 + BT h0 on a lost first packet."""
    ev = sample_events(1, 1, 2, 0.05, (0.0, 0.05), 0.5, seed=0)
    ev = type(ev)(
        ev.tau, np.zeros_like(ev.received), ev.kind, ev.tau_range, ev.T, ev.level, ev.levels
    )
    z0 = np.array([[1.0], [-0.5]])
    h0 = np.array([[0.2], [0.7]])
    Lbar = np.array([[2.0, 1.0], [0.0, 1.0]])
    res = simulate_reduced(
        A1, B1, K1, Lbar, z0, T=0.05, tau_range=(0.0, 0.05), eta=0.5, events=ev, h0=h0
    )
    d = discretize_delayed(A1, B1, 0.05, 0.0)
    np.testing.assert_allclose(res.final[0], z0 @ d.Ad.T + h0 @ d.BT.T, rtol=1e-14, atol=1e-15)
    np.testing.assert_array_equal(res.held[0], h0)  # nothing arrived: the actuators hold h0
    with pytest.raises(
        ValueError, match=r"^h0 must be finite with shape \(2, 1\) or \(1, 2, 1\), got \(2,\)$"
    ):
        simulate_reduced(
            A1, B1, K1, Lbar, z0, T=0.05, tau_range=(0.0, 0.05), eta=0.5, events=ev, h0=np.ones(2)
        )


# ---------------------------------------------------------------------------------------------
# bad input (each error names the problem)
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "over, match",
    [
        (dict(steps=0), "^steps must be an integer >= 1"),
        (dict(steps=2.5), "^steps must be an integer >= 1"),
        (
            dict(steps=None, horizon=0.004),
            "^horizon = 0.004 is shorter than one sampling period T = 0.01",
        ),
        (dict(runs=0), "^runs must be an integer >= 1"),
        (dict(decimate=0), "^decimate must be an integer >= 1"),
        (dict(decimate=1.5), "^decimate must be an integer >= 1"),
        (dict(settle_fraction=0.0), "^settle_fraction must be > 0"),
        (dict(h0="last"), "^h0 must be 'zero' or 'initial'"),
        (dict(block=0), "^block must be a positive integer"),
        (dict(block=2.0), "^block must be a positive integer"),
        (dict(delay_levels=0), "^delay_levels must be a positive integer or None"),
        (dict(T=0.0), "^T must be > 0"),
        (dict(events=3), "^events must be 'common', 'independent' or NetworkEvents, got int"),
        (dict(noise_intensity=0.1), "^noise_intensity needs the noise input matrix G$"),
        (
            dict(noise=np.zeros((5, 1, 5, 3)), noise_intensity=0.1, G=np.eye(3)),
            "^give noise_intensity or explicit noise, not both$",
        ),
        (dict(noise=np.zeros((4, 1, 5, 3))), r"^noise must have shape \(5, 1, 5, 3\)"),
        (dict(noise=np.full((5, 1, 5, 3), np.nan)), "^noise contains NaN or inf$"),
        (dict(G=np.eye(3), noise_intensity=-1.0), "^noise_intensity must be >= 0"),
        (dict(G=np.eye(3)[:, :2], noise_intensity=np.ones((3, 3))), "^noise_intensity must be 2x2"),
        (
            dict(G=np.eye(3)[:, :2], noise_intensity=np.array([[1.0, 0.5], [0.0, 1.0]])),
            "^noise_intensity must be symmetric$",
        ),
        (
            dict(G=np.eye(3)[:, :2], noise_intensity=np.array([[1.0, 2.0], [2.0, 1.0]])),
            "^noise_intensity must be positive semidefinite$",
        ),
        (dict(G=np.eye(2), noise_intensity=0.1), "^G must have 3 rows"),
        (dict(x0=np.zeros((2, 5, 3)), runs=3), r"^x0 must have shape \(5, 3\) or \(3, 5, 3\)"),
        (dict(B=np.ones((2, 2))), "^B must have 3 rows"),
        (dict(K=np.ones((2, 2))), "^K must have 3 columns"),
        (dict(A=np.ones((3, 2))), "^A must be square"),
        (dict(steps=None, horizon=-1.0), "^horizon must be > 0"),
        (dict(steps=None, horizon=float("nan")), "^horizon must be finite"),
    ],
)
def test_bad_input_is_named(over: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        _sim(**over)


def test_a_boundary_psd_intensity_and_per_run_x0_are_accepted() -> None:
    """Just inside the checks: a singular PSD intensity and x0 of shape (runs, N, n) run."""
    res = _sim(
        G=np.eye(3)[:, :2],
        noise_intensity=np.array([[1.0, 1.0], [1.0, 1.0]]),
        seed=0,
        x0=np.zeros((3, 5, 3)),
        runs=3,
    )
    assert res.final.shape == (3, 5, 3)  # type: ignore[attr-defined]


def test_replayed_events_must_fit_the_run() -> None:
    """Replayed events of another shape, period or with non-finite delays are refused by name."""
    ev = sample_events(5, 1, 5, 0.01, (0.0, 0.01), 0.9, seed=0)
    with pytest.raises(ValueError, match=r"events have shape \(5, 1\), expected \(6, 1\)"):
        _sim(events=ev, steps=6)
    with pytest.raises(ValueError, match=r"expected \(5, 2\)"):
        _sim(events=ev, runs=2)
    with pytest.raises(ValueError, match="drawn for T = 0.01, not T = 0.011"):
        _sim(events=ev, T=0.011, tau_range=(0.0, 0.011))
    bad = type(ev)(
        np.where(np.arange(5)[:, None] == 2, np.nan, ev.tau),
        ev.received,
        ev.kind,
        ev.tau_range,
        ev.T,
    )
    with pytest.raises(ValueError, match="outside the case's delay range"):
        _sim(events=bad)
    ind = sample_events(5, 1, 5, 0.01, (0.0, 0.01), 0.9, kind="independent", seed=0)
    _sim(events=ind)  # (steps, runs, N) is the independent layout
    with pytest.raises(ValueError, match=r"expected \(5, 1, 4\)"):
        _sim(events=ind, adj=COMPLETE5[:4, :4], x0=ROBOT_X0[:4])


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: sample_events(0, 1, 2, 0.01, (0.0, 0.01), 0.9), "^steps must be an integer >= 1"),
        (lambda: sample_events(5, 0, 2, 0.01, (0.0, 0.01), 0.9), "^runs must be an integer >= 1"),
        (
            lambda: sample_events(5, 1, 0, 0.01, (0.0, 0.01), 0.9),
            "n_agents must be an integer >= 1",
        ),
        (
            lambda: sample_events(5, 1, 2, 0.01, (0.0, 0.01), 0.9, kind="shared"),
            "kind must be 'common' or 'independent'",
        ),
        (
            lambda: sample_events(5, 1, 2, 0.01, (0.0, 0.01), 0.9, delay_levels=0),
            "delay_levels must be a positive",
        ),
        (
            lambda: sample_events(5, 1, 2, 0.01, (0.0, 0.01), 0.9, block=0),
            "block must be a positive integer",
        ),
        (lambda: sample_events(5, 1, 2, 0.01, (0.0, 0.01), 1.01), r"^eta \(reception rate"),
        (
            lambda: reduce_state(np.zeros((1, 3))),
            r"^x must have shape \(\.\.\., N, n\) with N >= 2",
        ),
        (lambda: reduce_state(np.zeros(3)), r"^x must have shape \(\.\.\., N, n\) with N >= 2"),
    ],
)
def test_bad_event_and_reduction_input_is_named(call: object, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        call()  # type: ignore[operator]


def test_replay_models_refuse_bad_events_and_eigenvalues() -> None:
    ev = sample_events(5, 1, 2, 0.01, (0.0, 0.01), 0.9, seed=0)
    kw = dict(T=0.01, tau_range=(0.0, 0.01), eta=0.9)
    with pytest.raises(
        ValueError,
        match=r"^the reduced/decoupled models replay given NetworkEvents \(from sample_events or keep_events\)$",
    ):
        simulate_reduced(A1, B1, K1, np.eye(2), np.zeros((2, 1)), events="common", **kw)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="^eigenvalues contain NaN or inf$"):
        simulate_decoupled(A1, B1, K1, [1.0, np.nan], np.zeros((2, 1)), events=ev, **kw)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^zt0 must have shape \(2, 1\) or \(1, 2, 1\)"):
        simulate_decoupled(A1, B1, K1, [1.0, 2.0], np.zeros((3, 1)), events=ev, **kw)  # type: ignore[arg-type]
    # complex dtype with zero imaginary parts is real: accepted, equal to the real call
    a = simulate_decoupled(
        A1, B1, K1, np.array([1.0 + 0j, 2.0 + 0j]), np.ones((2, 1)), events=ev, **kw
    )  # type: ignore[arg-type]
    b = simulate_decoupled(A1, B1, K1, [1.0, 2.0], np.ones((2, 1)), events=ev, **kw)  # type: ignore[arg-type]
    assert np.array_equal(a.final, b.final)
    # the reduced model of a diagonal Lbar is the decoupled model with its diagonal
    c = simulate_reduced(A1, B1, K1, np.diag([1.0, 2.0]), np.ones((2, 1)), events=ev, **kw)  # type: ignore[arg-type]
    assert np.array_equal(c.final, b.final)


def test_online_settling_time_of_a_deadbeat_pair_is_one_period() -> None:
    """x_i' = u_i, u_i = K (x_j - x_i), no delay, T K = 1/2: the two agents meet after one sample, so
    k* = 0 (only sample 0 is above 2 %) and the settling time is T; the last-sample rule gives inf."""
    pair = np.array([[0.0, 1.0], [1.0, 0.0]])
    x0 = np.array([[1.0], [-1.0]])
    kw = dict(T=0.1, tau_range=0.0, eta=1.0, store="spread")
    res = simulate_network([[0.0]], [[1.0]], [[5.0]], pair, x0, steps=4, **kw)  # type: ignore[arg-type]
    assert res.spread is not None and res.spread[0, 1, 0] <= 1e-15  # d(1) = (1 - 2 T K) d(0) = 0
    assert res.settling_time[0, 0] == pytest.approx(0.1)
    # half the gain: d(k) = 0.5^k d(0) drops below 2 % after sample 5 (0.5^5 = 3.1 %, 0.5^6 = 1.6 %)
    slow = simulate_network([[0.0]], [[1.0]], [[2.5]], pair, x0, steps=8, **kw)  # type: ignore[arg-type]
    assert slow.settling_time[0, 0] == pytest.approx(0.6)
    short = simulate_network([[0.0]], [[1.0]], [[2.5]], pair, x0, steps=5, **kw)  # type: ignore[arg-type]
    assert np.isinf(short.settling_time[0, 0])  # sample 5 (the last) is still above


def test_more_named_refusals_of_the_replay_models_and_the_noise_covariance() -> None:
    """Names in the messages of simulate_reduced / discrete_noise_covariance; inconsistent replay levels."""
    ev = sample_events(5, 1, 2, 0.01, (0.0, 0.01), 0.9, seed=0)
    kw = dict(T=0.01, tau_range=(0.0, 0.01), eta=0.9, events=ev)
    with pytest.raises(ValueError, match=r"^z0 must have shape \(2, 1\) or \(1, 2, 1\)"):
        simulate_reduced(A1, B1, K1, np.eye(2), np.zeros((3, 1)), **kw)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="^Lbar must be square"):
        simulate_reduced(A1, B1, K1, np.ones((2, 3)), np.zeros((2, 1)), **kw)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="^G must have 1 rows"):
        discrete_noise_covariance(A1, np.ones((2, 1)), 1.0, 0.1)
    with pytest.raises(ValueError, match="^A must be square"):
        discrete_noise_covariance(np.ones((1, 2)), np.ones((1, 1)), 1.0, 0.1)
    with pytest.raises(ValueError, match="^T must be > 0"):
        discrete_noise_covariance(A1, np.ones((1, 1)), 1.0, 0.0)
    # events whose delay table spans two cases (hand-made: their delays alone look fine)
    bad = type(ev)(ev.tau, ev.received, "common", (0.0, 0.01), 0.01, np.zeros_like(ev.tau, dtype=np.intp),
                   np.array([0.005, 0.015]))  # fmt: skip
    with pytest.raises(ValueError, match="^delay levels lie in different delay cases$"):
        simulate_reduced(A1, B1, K1, np.eye(2), np.zeros((2, 1)), **{**kw, "events": bad})  # type: ignore[arg-type]


def test_noise_directions_down_to_1e_14_of_the_largest_are_kept() -> None:
    """The noise factor keeps eigen-directions of W_d above 1e-14 of the largest eigenvalue: with
    A = 0, W_d = T Q; Q = diag(1e-3, 1e-15) (ratio 1e-12) keeps the small direction, 1e-18 drops it."""
    A0 = np.zeros((2, 2))
    for small, kept in ((1e-15, True), (1e-18, False)):
        Q = np.diag([1e-3, small])
        res = _one_noisy_step_from_rest(A0, np.eye(2), RING3, np.eye(2), Q, runs=50)
        assert np.all(res.final[..., 0] != 0.0)
        second = res.final[..., 1]
        if kept:  # 150 samples of N(0, 1e-16): all of them within 6 sigma and not all zero
            assert np.all(second != 0.0) and np.abs(second).max() <= 6e-8
        else:
            assert np.all(second == 0.0)
