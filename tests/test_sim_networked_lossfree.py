"""simulate_network with a loss-free network (eta = 1) and a fixed delay (issue 11).

The reference is written independently of the simulator: the continuous-time
agents ``x' = A x + B u`` with a zero-order hold and a fixed delay ``tau``
propagated exactly over the two pieces of each sampling period (the packet
``u(k - (m - 1))`` computed at ``(k - (m - 1)) T`` takes effect at
``kT + tau - (m - 1) T``), with the matrix exponential of the augmented
matrix ``[[A, B], [0, 0]]`` (Van Loan).  Fan et al., eq. (3) with ``eta = 1``.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from consensus_verify.sim.networked import sample_events, simulate_network

A = np.array([[0.0, 1.0], [-0.5, -0.3]])
B = np.array([[0.0], [1.0]])
K = np.array([[0.4, 0.3]])
ADJ = np.array([[0, 1, 0, 1], [1, 0, 1, 0], [0, 1, 0, 0], [1, 0, 1, 0]], dtype=float)
X0 = np.array([[1.0, 0.0], [-2.0, 0.5], [0.5, -1.0], [3.0, 0.2]])
T = 0.1
STEPS = 60
#: round-off of the two exact recursions over 60 samples (both use expm; ~1e-15 per step)
TOL = 1e-11


def _phi_gamma(s: float) -> tuple[np.ndarray, np.ndarray]:
    """``e^{A s}`` and ``int_0^s e^{A r} dr B`` from one augmented exponential."""
    n, p = B.shape
    M = np.zeros((n + p, n + p))
    M[:n, :n], M[:n, n:] = A * s, B * s
    E = scipy.linalg.expm(M)
    return E[:n, :n], E[:n, n:]


def _reference(tau: float, steps: int, held0: np.ndarray | None = None) -> np.ndarray:
    """States at the samples, ``(steps + 1, N, n)``; the held input and every packet in flight
    start at ``held0`` (default zero)."""
    m = 1 if tau <= T else int(np.ceil(tau / T - 1e-12))
    frac = tau - (m - 1) * T
    L = np.diag(ADJ.sum(axis=1)) - ADJ
    Pa, Ga = _phi_gamma(frac)  # old input on [kT, kT + frac)
    Pb, Gb = _phi_gamma(T - frac)  # the arriving packet on [kT + frac, (k+1)T)
    N, n = X0.shape
    x = X0.copy()
    held = np.zeros((N, 1)) if held0 is None else held0
    sent: list[np.ndarray] = [held] * (m - 1)  # packets in flight, oldest first
    out = [x.copy()]
    for _ in range(steps):
        u = -(L @ x) @ K.T  # u_i = K sum_j a_ij (x_j - x_i)
        sent.append(u)
        arriving = sent.pop(0)
        mid = x @ Pa.T + held @ Ga.T
        x = mid @ Pb.T + arriving @ Gb.T
        held = arriving
        out.append(x.copy())
    return np.array(out)


@pytest.mark.parametrize("tau", [0.0, 0.03, T, 0.17, 0.2])
def test_loss_free_fixed_delay_matches_the_exact_recursion(tau: float) -> None:
    res = simulate_network(
        A,
        B,
        K,
        ADJ,
        X0,
        T=T,
        tau_range=(tau, tau),
        eta=1.0,
        steps=STEPS,
        runs=2,
        seed=4,
        store="all",
    )
    ref = _reference(tau, STEPS)
    assert res.x is not None
    for r in range(2):
        assert np.abs(res.x[r] - ref).max() <= TOL


@pytest.mark.parametrize("tau", [0.03, T, 0.17])
def test_initial_held_input_is_the_protocol_at_x0(tau: float) -> None:
    """h0="initial": the actuators hold u(x0) and the packets in flight carry it (delay cases 1 and 2)."""
    L = np.diag(ADJ.sum(axis=1)) - ADJ
    u0 = -(L @ X0) @ K.T  # u_i(x0) = K sum_j a_ij (x_j - x_i)
    res = simulate_network(
        A, B, K, ADJ, X0, T=T, tau_range=tau, eta=1.0, steps=STEPS, h0="initial", store="all"
    )
    ref = _reference(tau, STEPS, held0=u0)
    assert res.x is not None
    assert np.abs(res.x[0] - ref).max() <= TOL
    zero = _reference(tau, STEPS)
    assert np.abs(ref - zero).max() > 1e-3  # the initial held input matters at this delay
    # case 2 (tau > T): after one step the actuator still holds u(x0) (the packet in flight)
    one = simulate_network(A, B, K, ADJ, X0, T=T, tau_range=tau, eta=1.0, steps=1, h0="initial")
    if tau > T:
        np.testing.assert_allclose(one.held[0], u0, rtol=1e-14, atol=1e-15)


def test_scalar_tau_range_is_a_fixed_delay_and_continuous_draws_agree() -> None:
    kw = dict(T=T, eta=1.0, steps=STEPS, runs=1, store="all")
    a = simulate_network(A, B, K, ADJ, X0, tau_range=0.05, seed=1, **kw)  # type: ignore[arg-type]
    b = simulate_network(A, B, K, ADJ, X0, tau_range=(0.05, 0.05), seed=2, delay_levels=None, **kw)  # type: ignore[arg-type]
    assert a.x is not None and b.x is not None
    assert np.abs(a.x - b.x).max() <= TOL


def test_loss_free_random_delay_receives_every_packet() -> None:
    # both runs: random delays in (0, T], 40 steps of 3 runs, seed 7, events kept
    kw = dict(T=T, tau_range=(0.0, T), steps=40, runs=3, seed=7, keep_events=True)
    res = simulate_network(A, B, K, ADJ, X0, eta=1.0, events="independent", **kw)  # type: ignore[arg-type]
    assert res.events is not None and res.events.received.all()
    assert res.events.received.dtype == bool  # receptions are booleans (NetworkEvents)
    ev = sample_events(40, 3, 4, T, (0.0, T), 1.0, kind="independent", seed=7)
    assert np.array_equal(ev.tau, res.events.tau)
    # a lossy network with the same seed does lose packets (the eta = 1 path is not a no-op)
    lossy = simulate_network(A, B, K, ADJ, X0, eta=0.7, **kw)  # type: ignore[arg-type]
    assert lossy.events is not None and not lossy.events.received.all()


def test_eta_just_above_one_and_zero_are_refused() -> None:
    kw = dict(T=T, tau_range=(0.0, T), steps=5)
    for bad in (1.0 + 1e-12, 0.0, -0.1, float("nan")):
        with pytest.raises(
            ValueError, match=r"^eta \(reception rate, in \(0, 1\]; 1 = no loss\) must"
        ):
            simulate_network(A, B, K, ADJ, X0, eta=bad, **kw)  # type: ignore[arg-type]
    simulate_network(A, B, K, ADJ, X0, eta=1.0, **kw)  # type: ignore[arg-type]  # the boundary holds


def test_bad_fixed_delays_are_refused() -> None:
    kw = dict(T=T, eta=1.0, steps=5)
    for bad in (-0.01, (-0.01, -0.01)):  # a scalar and a degenerate pair
        with pytest.raises(ValueError, match=r"^tau \(fixed delay\) must be >= 0"):
            simulate_network(A, B, K, ADJ, X0, tau_range=bad, **kw)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="tau_min < tau_max"):
        simulate_network(A, B, K, ADJ, X0, tau_range=(0.05, 0.04), **kw)  # type: ignore[arg-type]
    with pytest.raises(
        ValueError, match=r"^tau_range must be a pair \(tau_min, tau_max\) or one delay"
    ):
        simulate_network(A, B, K, ADJ, X0, tau_range=(0.0, 0.05, 0.1), **kw)  # type: ignore[arg-type]
