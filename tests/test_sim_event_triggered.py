"""Tests for consensus_verify.sim.event_triggered (fast simulator and solve_ivp reference).

The AUV-like data (A, B, C, H, cubic drag, K, L_ob, graph A*, trigger parameters
and initial conditions) are the project notes' reconstruction / guesses for
Arsal et al. (2024); they live in the tests only.

Tolerances used below (each justified where it is used):

* ``EVENT_TOL = 1e-8`` s: fast path (RK4, ``dt = 2 ms``) vs. reference (DOP853,
  ``rtol = atol = 1e-12``, event times accurate to ~1e-11 s).  RK4's global
  error is ``O(dt^4)``; on the AUV example and on random weighted digraphs the
  measured agreement over 2 s is 2e-11 .. 3e-10 s, so 1e-8 leaves a factor ~30.
  An event found one step late would be off by up to ``dt = 2e-3`` s.
* ``G_REL_TOL = 1e-7``: the trigger function at a located event, relative to
  its threshold ``pi_i h_i``.  The root is located to ``xtol = 1e-10`` s on the
  cubic Hermite interpolant and the event state is the (more accurate) quartic
  interpolant; they differ by the cubic's interpolation error (~1e-12 in the
  state), which ``g = ||Bhat|| ||e||^2 - pi h`` amplifies by ``2 ||Bhat|| ||e||``;
  measured ``|g| / (pi h) <= 3e-9``.  A one-step-late event has ``g / (pi h) ~ 1e-2``.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import scipy.linalg as sla
from auv_example import (  # shared test data: tests/auv_example.py
    A_AUV,
    A_STAR,
    B_AUV,
    C_AUV,
    H_AUV,
    K_AUV,
    K_DRAG,
    LOB_AUV,
    MU_AUV,
    P_AUV,
)
from hypothesis import given, settings
from hypothesis import strategies as st

from consensus_verify.graphs import laplacian, left_null_vector
from consensus_verify.nonlinear import CubicDrag
from consensus_verify.sim.event_triggered import (
    CAUSES,
    EventTriggeredNetwork,
    LinkFailure,
    LyapunovSpec,
    TooManyEventsError,
    _earliest_root,
    simulate,
    simulate_reference,
)
from consensus_verify.synthesis.observer_consensus import bounded_real_certificate
from consensus_verify.testing.strategies import (
    TriggerParameters,
    digraphs,
    plants,
    trigger_parameters,
)
from consensus_verify.triggering import (
    DynamicTrigger,
    PeriodicSampler,
    StaticTrigger,
    TriggerNotSimulableError,
    UnstatedConditionWarning,
    ZeroThresholdTrigger,
    bhat_norm_from_gain,
    lyapunov_value,
    zeno_bound,
)

BHAT = bhat_norm_from_gain(K_AUV, MU_AUV)

EVENT_TOL = 1e-8  # s, see the module docstring
G_REL_TOL = 1e-7  # relative to pi_i h_i, see the module docstring
DT = 2e-3  # RK4 step of the fast path in the comparisons
# Expensive properties (each example runs the fast path and the reference):
# 1/10 of the profile's examples, at least 3 (ci: 5, thorough: 50).
_SIM_EXAMPLES = max(3, settings().max_examples // 10)


def _drag(X: np.ndarray) -> np.ndarray:
    """phi(x) = -k v^3 on the velocities, vectorised over rows (Arsal et al. (2024), Sec. 4)."""
    v = X[:, 3:6]
    return -K_DRAG * v * v * v


def _rule() -> DynamicTrigger:
    return DynamicTrigger(BHAT, pi=1.0, beta=0.6, nu=0.5, h0=1.0)  # notes' guesses


@st.composite
def _et_setups(draw: st.DrawFn) -> tuple[EventTriggeredNetwork, np.ndarray, np.ndarray, float]:
    """Several plants for the simulator: the AUV example (with cubic drag) or a random stable
    linear plant (2..4 states, 1..2 inputs and outputs) with small gains on a random digraph.

    The random gains are scaled so that the loop stays stable: ``||L_ob|| <= 0.1`` (A has real
    parts <= -0.5), ``||K|| <= 0.1 / (1 + max in-degree)``; an unstable loop makes the trigger
    near-Zeno (the error grows ever faster), which is a property of the loop, not of the
    simulator, and only slows the example down."""
    adj = draw(digraphs(2, 5, "strongly_connected", weighted=True))
    seed = draw(st.integers(0, 2**32 - 1))
    if draw(st.booleans()):
        x0, xh0 = _initial(adj.shape[0], seed)
        return _network(adj), x0, xh0, BHAT
    A, B, C = draw(
        plants(min_states=2, max_states=4, max_inputs=2, max_outputs=2, stability="stable")
    )
    rng = np.random.default_rng(seed)
    n, p, r = A.shape[0], B.shape[1], C.shape[0]
    K = rng.standard_normal((p, n))
    K *= 0.1 / (1.0 + adj.sum(axis=1).max()) / np.linalg.norm(K, 2)
    Lob = rng.standard_normal((n, r))
    Lob *= 0.1 / np.linalg.norm(Lob, 2)
    net = EventTriggeredNetwork(A, B, C, K, Lob, adj)
    x0 = rng.uniform(-1.0, 1.0, (adj.shape[0], n))
    xh0 = x0 + 0.1 * rng.standard_normal(x0.shape)
    return net, x0, xh0, bhat_norm_from_gain(K, 1.0)


# pi in [0.1, 4] and h0 in [0.5, 3]: thresholds pi h0 >= 0.05 keep the event count (and the
# reference's per-event restarts) bounded over the 1.5 s horizons
_SIM_TRIGGERS = trigger_parameters(h0_range=(0.5, 3.0))


def _dyn(bhat: float, tp: TriggerParameters) -> DynamicTrigger:
    with warnings.catch_warnings():  # beta <= (1 - nu) pi is allowed here (simulation only)
        warnings.simplefilter("ignore", UnstatedConditionWarning)
        return DynamicTrigger(bhat, pi=tp.pi, beta=tp.beta, nu=tp.nu, h0=tp.h0)


def _network(adj: np.ndarray, **kw: object) -> EventTriggeredNetwork:
    return EventTriggeredNetwork(
        A_AUV,
        B_AUV,
        C_AUV,
        K_AUV,
        LOB_AUV,
        adj,
        H=H_AUV,
        phi=_drag,
        **kw,  # type: ignore[arg-type]
    )


def _initial(
    n: int, seed: int, pos: float = 1.0, vel: float = 0.3
) -> tuple[np.ndarray, np.ndarray]:
    """Random small initial states; observers start at [y(0); 0] (notes, section g)."""
    rng = np.random.default_rng(seed)
    x0 = np.hstack([rng.uniform(-pos, pos, (n, 3)), rng.uniform(-vel, vel, (n, 3))])
    xh0 = np.hstack([x0[:, :3], np.zeros((n, 3))])
    return x0, xh0


def _auv_initial() -> tuple[np.ndarray, np.ndarray]:
    """The notes' initial conditions: positions U(-3,3), velocities U(-0.5,0.5), seed 1882."""
    rng = np.random.default_rng(1882)
    x0 = np.hstack([rng.uniform(-3, 3, (6, 3)), rng.uniform(-0.5, 0.5, (6, 3))])
    return x0, np.hstack([x0[:, :3], np.zeros((6, 3))])


def _assert_same_events(fast: object, ref: object, tol: float) -> None:
    tf, tr = fast.event_times(), ref.event_times()  # type: ignore[attr-defined]
    for i, (a, b) in enumerate(zip(tf, tr, strict=True)):
        assert a.size == b.size, f"agent {i}: {a.size} events (fast) vs {b.size} (reference)"
        if a.size:
            assert np.max(np.abs(a - b)) <= tol, f"agent {i}: max |dt| = {np.max(np.abs(a - b))}"


def _threshold_at_events(res: object, rule: DynamicTrigger | StaticTrigger) -> np.ndarray:
    c = rule.coefficients(res.n_agents)  # type: ignore[attr-defined]
    return c.pi[res.event_agent] * res.event_h  # type: ignore[attr-defined]


# ---------------------------------------------------------------------------
# properties along simulated trajectories
# ---------------------------------------------------------------------------


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@settings(max_examples=_SIM_EXAMPLES)
@given(setup=_et_setups(), static=st.booleans(), tp=_SIM_TRIGGERS)
def test_event_times_agree_with_solve_ivp_reference(
    setup: tuple, static: bool, tp: TriggerParameters
) -> None:
    """Event times of the fast simulator equal solve_ivp's with terminal events (same sequence, |dt| <= 1e-8 s)."""
    net, x0, xh0, bhat = setup
    rule = StaticTrigger(bhat, pi=tp.pi, h0=0.05 * tp.h0) if static else _dyn(bhat, tp)
    fast = simulate(net, rule, x0, xh0, 1.5, dt=DT)
    ref = simulate_reference(net, rule, x0, xh0, 1.5)
    _assert_same_events(fast, ref, EVENT_TOL)
    # trajectories on the output grid agree too (state error ~1e-11, see EVENT_TOL)
    np.testing.assert_allclose(fast.x, ref.x, rtol=0, atol=1e-8)


def test_reference_keeps_simultaneous_static_events() -> None:
    """Regression (hypothesis witness): two agents triggering together both fire in the reference.

    The reference once checked "already due at the restart" with a differently rounded
    trigger function than solve_ivp's event function; one agent was left at +1e-16 for
    solve_ivp (no sign change ever) and -1e-16 for the check, and never fired again
    (148 events against 153, event times off by 3e-4 s).
    """
    adj = np.array([[0.0, 3.0], [3.0, 0.0]])
    net = _network(adj)
    x0, xh0 = _initial(2, 0)
    rule = StaticTrigger(BHAT, pi=1.0, h0=0.05)
    fast = simulate(net, rule, x0, xh0, 1.5, dt=DT)
    ref = simulate_reference(net, rule, x0, xh0, 1.5)
    _assert_same_events(fast, ref, EVENT_TOL)


def test_reference_keeps_simultaneous_dynamic_events() -> None:
    """Regression (hypothesis witness): on adj [[0, 5], [5, 0]] the reference's g stays <= 0 between events."""
    adj = np.array([[0.0, 5.0], [5.0, 0.0]])
    net = _network(adj)
    x0, xh0 = _initial(2, 0)
    rule = _rule()
    c = rule.coefficients(2)
    res = simulate_reference(net, rule, x0, xh0, 1.5, n_eval=1501)
    assert np.all(res.g <= 1e-12 * c.pi * res.h)


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@settings(max_examples=_SIM_EXAMPLES)
@given(setup=_et_setups(), tp=_SIM_TRIGGERS)
def test_trigger_function_nonpositive_between_events_and_zero_at_events(
    setup: tuple, tp: TriggerParameters
) -> None:
    """Rule (16): g_i = ||Bhat|| ||e_i||^2 - pi_i h_i <= 0 between events and = 0 at each event (no late event)."""
    net, x0, xh0, bhat = setup
    rule = _dyn(bhat, tp)
    c = rule.coefficients(x0.shape[0])
    for res in (
        simulate(net, rule, x0, xh0, 1.5, dt=DT, n_eval=1501),
        simulate_reference(net, rule, x0, xh0, 1.5, n_eval=1501),
    ):
        # between events (grid, 1 ms apart): strictly below the threshold up to round-off
        assert np.all(res.g <= 1e-12 * c.pi * res.h), res.method
        trig = res.event_cause == CAUSES.index("trigger")
        if not trig.any():  # a slowly moving example may not trigger: g < threshold throughout
            assert res.g.max() < 0, res.method
            continue
        rel = np.abs(res.event_g[trig]) / _threshold_at_events(res, rule)[trig]
        assert rel.max() <= G_REL_TOL, (res.method, rel.max())


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@settings(max_examples=_SIM_EXAMPLES)
@given(setup=_et_setups(), tp=_SIM_TRIGGERS)
def test_h_stays_above_eq18_lower_bound(setup: tuple, tp: TriggerParameters) -> None:
    """(18): along trajectories h_i(t) >= h_i(0) exp(-(beta_i + nu pi_i) t) > 0."""
    net, x0, xh0, bhat = setup
    N = x0.shape[0]
    rule = _dyn(bhat, tp)
    res = simulate(net, rule, x0, xh0, 3.0, n_eval=3001)
    # relative slack 1e-9: h is integrated with a local error ~1e-12 per step,
    # and the bound is tight only where ||Bhat|| ||e||^2 = pi h (at events)
    lb = rule.h_lower_bound(res.t, N)
    assert np.all(res.h >= lb * (1 - 1e-9))
    ev_lb = rule.h_lower_bound(res.event_time, N)[np.arange(res.event_time.size), res.event_agent]
    assert np.all(res.event_h >= ev_lb * (1 - 1e-9))
    assert np.all(res.h > 0)


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@settings(max_examples=_SIM_EXAMPLES)
@given(adj=digraphs(2, 5, "strongly_connected", weighted=True), seed=st.integers(0, 2**32 - 1))
def test_inter_event_times_exceed_corrected_zeno_bound(adj: np.ndarray, seed: int) -> None:
    """Theorem 3, corrected (49): every inter-event time is at least the Zeno bound."""
    N = adj.shape[0]
    net = _network(adj)
    x0, xh0 = _initial(N, seed)
    rule = _rule()
    zeta = left_null_vector(laplacian(adj), "l2")
    Gamma = np.eye(6)  # any Gamma > 0 works once W_initial bounds the measured W(t)
    res = simulate(net, rule, x0, xh0, 2.0, n_eval=2001, lyapunov=LyapunovSpec(P_AUV, Gamma, zeta))
    assert res.W is not None
    # The bound needs W(t) <= W_initial and the slope bound U on the visited
    # region.  Both are measured on a 1 ms grid; between grid points W and |v|
    # change by at most ~|f''| (1 ms)^2 / 8 relative ~1e-5; 1e-4 (10x that) covers them.
    W_sup = (1 + 1e-4) * float(res.W.max())
    vmax = (1 + 1e-4) * float(max(np.abs(res.x[..., 3:6]).max(), np.abs(res.xhat[..., 3:6]).max()))
    U = 3 * K_DRAG * vmax**2  # slope bound of -k v^3 on |v| <= vmax (Assumption 3)
    zb = zeno_bound(
        rule, W_initial=W_sup, zeta=zeta, P=P_AUV, Gamma=Gamma, A=A_AUV, B=B_AUV, C=C_AUV,
        K=K_AUV, L_ob=LOB_AUV, adjacency=adj, U=U, H=H_AUV, form="corrected",
    )  # fmt: skip
    assert zb.min_ratio(res.event_times(), exclude=res.forced_mask()) >= 1.0


@pytest.mark.paper("arsal2024")
def test_zeno_bounds_on_the_auv_example() -> None:
    """Theorem 3 on the AUV example: inter-event times exceed both (49) bounds (paper's What_0 and corrected)."""
    x0, xh0 = _auv_initial()
    rule = _rule()
    net = _network(A_STAR)
    first = simulate(net, rule, x0, xh0, 5.0, n_eval=5001)
    vmax = 1.05 * float(max(np.abs(first.x[..., 3:6]).max(), np.abs(first.xhat[..., 3:6]).max()))
    U = 3 * K_DRAG * vmax**2
    Gamma = bounded_real_certificate(A_AUV, C_AUV, H_AUV, LOB_AUV, U).Gamma  # (14) holds
    zeta = left_null_vector(laplacian(A_STAR), "l2")
    res = simulate(net, rule, x0, xh0, 5.0, n_eval=5001, lyapunov=LyapunovSpec(P_AUV, Gamma, zeta))
    assert res.W is not None
    W0 = res.stats["W_initial"]
    assert W0 == pytest.approx(lyapunov_value(x0, xh0, np.ones(6), A_STAR, P_AUV, Gamma, zeta))
    # Theorem 3 takes W(t) <= W(0) from Theorem 1, whose (15) is infeasible here
    # (notes, section f); it is observed on the run, so W(0) is a valid bound.
    assert res.W.max() <= W0 * (1 + 1e-9)
    for form in ("paper", "corrected"):
        zb = zeno_bound(
            rule, W_initial=W0, zeta=zeta, P=P_AUV, Gamma=Gamma, A=A_AUV, B=B_AUV, C=C_AUV,
            K=K_AUV, L_ob=LOB_AUV, adjacency=A_STAR, U=U, H=H_AUV, form=form,  # type: ignore[arg-type]
        )  # fmt: skip
        assert zb.min_ratio(res.event_times(), exclude=res.forced_mask()) >= 1.0, form


@pytest.mark.paper("arsal2024")
def test_paper_What0_does_not_bound_the_rate_of_s() -> None:
    """The printed What_0 of (47) is not a bound on ||s_i'|| (witness: xhat in consensus, x~ != 0, large P)."""
    N = 6
    zeta = left_null_vector(laplacian(A_STAR), "l2")
    P = 1e4 * P_AUV  # the printed bound scales like W_0 ~ lambda_min(P)^(-1/2); ||s_i'|| does not
    Gamma = np.eye(6)
    xh = np.zeros((N, 6))  # consensus of the observers: s = 0, held s = 0
    x = xh.copy()
    x[0, 0] = 1.0  # one position estimate is off by 1 m
    h = np.ones(N)
    W = lyapunov_value(x, xh, h, A_STAR, P, Gamma, zeta)
    rule = DynamicTrigger(BHAT, pi=1.0, beta=0.6, nu=0.5, h0=1.0)
    kw = dict(
        W_initial=W, zeta=zeta, P=P, Gamma=Gamma, A=A_AUV, B=B_AUV, C=C_AUV, K=K_AUV,
        L_ob=LOB_AUV, adjacency=A_STAR, U=0.0, H=H_AUV,
    )  # fmt: skip
    paper = zeno_bound(rule, form="paper", **kw)  # type: ignore[arg-type]
    corrected = zeno_bound(rule, form="corrected", **kw)  # type: ignore[arg-type]
    # s' = -(L (x) I) xhat' with xhat_i' = L_ob C x~_i (all other terms vanish here)
    xh_dot = (x - xh) @ C_AUV.T @ LOB_AUV.T
    rate = np.linalg.norm(-(laplacian(A_STAR) @ xh_dot), axis=1)
    assert np.any(rate > paper.What0)
    assert np.all(rate <= corrected.What0)


# ---------------------------------------------------------------------------
# link failures
# ---------------------------------------------------------------------------


def test_link_failure_switch_times_are_hit_exactly() -> None:
    """Link switches are state-independent events: the integrator lands on them exactly."""
    # the paper's failures a21 = a45 = 0, then a34 = a56 = 0 (0-based pairs), time-compressed
    fails = [(0.25, 0.5, [(1, 0), (3, 4)]), (0.75, 1.0625, [(2, 3), (4, 5)])]
    net = _network(A_STAR, link_failures=fails)
    x0, xh0 = _auv_initial()
    fast = simulate(net, _rule(), x0, xh0, 1.25, dt=DT)
    ref = simulate_reference(net, _rule(), x0, xh0, 1.25)
    for res in (fast, ref):
        np.testing.assert_array_equal(res.switch_times, [0.25, 0.5, 0.75, 1.0625])
        assert set(res.switch_times) <= set(res.stop_times.tolist())  # exact floats
        sw = res.event_cause == CAUSES.index("switch")
        assert set(res.event_time[sw].tolist()) <= set(res.switch_times.tolist())
    _assert_same_events(fast, ref, EVENT_TOL)


@pytest.mark.properties
@settings(max_examples=_SIM_EXAMPLES)
@given(adj=digraphs(3, 5, "strongly_connected"), seed=st.integers(0, 2**32 - 1), data=st.data())
def test_link_failure_over_horizon_equals_removed_link(
    adj: np.ndarray, seed: int, data: st.DataObject
) -> None:
    """A link failed on the whole horizon is the graph without it; before a switch nothing changes."""
    edges = [(int(i), int(j)) for i, j in zip(*np.nonzero(adj), strict=True)]
    i, j = data.draw(st.sampled_from(edges))
    x0, xh0 = _initial(adj.shape[0], seed)
    rule = _rule()
    T = 1.0
    cut = adj.copy()
    cut[i, j] = 0.0
    a = simulate(_network(adj, link_failures=[(0.0, 2 * T, [(i, j)])]), rule, x0, xh0, T)
    b = simulate(_network(cut), rule, x0, xh0, T)
    np.testing.assert_array_equal(a.event_time, b.event_time)
    np.testing.assert_array_equal(a.x, b.x)
    # failing the link from t_s on leaves [0, t_s - dt) untouched (same steps, same events)
    t_s = 0.6
    c = simulate(_network(adj, link_failures=[(t_s, 2 * T, [(i, j)])]), rule, x0, xh0, T)
    d = simulate(_network(adj), rule, x0, xh0, T)
    early = c.t < t_s - 5e-3  # before the step that is shortened to land on t_s
    np.testing.assert_array_equal(c.x[early], d.x[early])
    np.testing.assert_array_equal(
        c.event_time[c.event_time < t_s - 5e-3], d.event_time[d.event_time < t_s - 5e-3]
    )


# ---------------------------------------------------------------------------
# periodic sampling, linear agents
# ---------------------------------------------------------------------------


def _linear_network(adj: np.ndarray) -> EventTriggeredNetwork:
    return EventTriggeredNetwork(A_AUV, B_AUV, C_AUV, K_AUV, LOB_AUV, adj)


def _continuous_loop(adj: np.ndarray) -> np.ndarray:
    """z = [x; xhat] with u = K s(t) applied continuously: z' = Mc z."""
    N = adj.shape[0]
    L = laplacian(adj)
    IN = np.eye(N)
    BK = B_AUV @ K_AUV
    LC = LOB_AUV @ C_AUV
    return np.block(
        [
            [np.kron(IN, A_AUV), -np.kron(L, BK)],
            [np.kron(IN, LC), np.kron(IN, A_AUV - LC) - np.kron(L, BK)],
        ]
    )


def test_periodic_linear_agents_converge_to_continuous_closed_loop() -> None:
    """Linear agents, periodic sampling: as the period -> 0 the trajectory tends to the continuous loop (expm), at first order."""
    x0, xh0 = _auv_initial()
    Mc = _continuous_loop(A_STAR)
    t = np.linspace(0.0, 2.0, 41)
    z0 = np.concatenate([x0.ravel(), xh0.ravel()])
    exact = np.array([sla.expm(Mc * tk) @ z0 for tk in t])[:, :36].reshape(-1, 6, 6)
    errs = []
    for period in (2e-3, 1e-3):
        res = simulate(
            _linear_network(A_STAR), PeriodicSampler(period), x0, xh0, 2.0, dt=period, t_eval=t
        )
        errs.append(float(np.abs(res.x - exact).max()))
    # zero-order hold of u = K s lags by half a period on average: error ~ c T,
    # so halving T halves it (ratio 2 within 20%, the O(T^2) remainder)
    assert 1.6 <= errs[0] / errs[1] <= 2.4, errs
    assert errs[1] <= 1e-2 * float(np.abs(exact).max())


def test_periodic_linear_agents_match_exact_zero_order_hold() -> None:
    """Linear agents, periodic sampling: the simulation equals the exact ZOH discretisation (Van Loan expm)."""
    x0, xh0 = _auv_initial()
    N, p = 6, 6
    L = laplacian(A_STAR)
    period = 0.05
    IN = np.eye(N)
    M = np.block(
        [
            [np.kron(IN, A_AUV), np.zeros((N * p, N * p))],
            [np.kron(IN, LOB_AUV @ C_AUV), np.kron(IN, A_AUV - LOB_AUV @ C_AUV)],
        ]
    )
    G = np.vstack([np.kron(IN, B_AUV @ K_AUV), np.kron(IN, B_AUV @ K_AUV)])  # input: held s
    n, m = M.shape[0], G.shape[1]
    E = sla.expm(np.block([[M, G], [np.zeros((m, n + m))]]) * period)
    Phi, Gam = E[:n, :n], E[:n, n:]
    z = np.concatenate([x0.ravel(), xh0.ravel()])
    samples = [z]
    for _ in range(20):
        s_held = -np.kron(L, np.eye(p)) @ z[N * p :]
        z = Phi @ z + Gam @ s_held
        samples.append(z)
    t = period * np.arange(21)
    res = simulate(_linear_network(A_STAR), PeriodicSampler(period), x0, xh0, 1.0, dt=DT, t_eval=t)
    Zs = np.array(samples)
    # RK4 with dt = 2 ms on a linear system with |eig| <= ~5: global error ~1e-11
    np.testing.assert_allclose(res.x.reshape(21, -1), Zs[:, : N * p], rtol=0, atol=1e-8)
    np.testing.assert_allclose(res.xhat.reshape(21, -1), Zs[:, N * p :], rtol=0, atol=1e-8)
    k = np.arange(1, 20)  # a sample at t_final itself would act on nothing: not applied
    for i in range(N):
        ti = res.event_times(("periodic",))[i]
        np.testing.assert_array_equal(ti, k * period)  # k T exactly, no drift


# ---------------------------------------------------------------------------
# other behaviour
# ---------------------------------------------------------------------------


def test_static_rule_keeps_h_constant_and_quartic_matches_restep() -> None:
    """Static threshold: h_i(t) = h_i(0); the quartic event state agrees with an RK4 re-step."""
    x0, xh0 = _auv_initial()
    net = _network(A_STAR)
    rule = StaticTrigger(BHAT, pi=1.0, h0=1.0)
    res = simulate(net, rule, x0, xh0, 2.0)
    # h is integrated as eta = pi h / ||Bhat||; the two conversions cost <= 2 ulp
    np.testing.assert_allclose(res.h, 1.0, rtol=4.5e-16, atol=0)
    q = simulate(net, _rule(), x0, xh0, 2.0, dt=DT)
    r = simulate(net, _rule(), x0, xh0, 2.0, dt=DT, event_state="restep")
    _assert_same_events(q, r, EVENT_TOL)


@pytest.mark.properties
@given(seed=st.integers(0, 2**32 - 1), n_roots=st.integers(0, 3))
def test_earliest_root_isolation_matches_polynomial_roots(seed: int, n_roots: int) -> None:
    """The Bernstein root isolation returns the earliest root in (0, 1] of the trigger polynomial."""
    rng = np.random.default_rng(seed)
    roots = np.sort(rng.uniform(0.02, 0.98, n_roots))
    if n_roots > 1 and np.min(np.diff(roots)) < 1e-3:
        roots = roots[:1]  # keep roots separated (a double root is a tangency)
    others = rng.uniform(1.5, 3.0, 6 - roots.size) * rng.choice([-1, 1], 6 - roots.size)
    poly = np.polynomial.polynomial.polyfromroots(np.concatenate([roots, others]))
    if np.polynomial.polynomial.polyval(0.0, poly) > 0:
        poly = -poly  # g(0) < 0 as right after a reset
    # power -> Bernstein (degree 6) on [0, 1]
    from math import comb

    bern = [sum(comb(k, j) / comb(6, j) * poly[j] for j in range(k + 1)) for k in range(7)]
    got = _earliest_root(bern, 1e-12)
    if roots.size == 0:
        assert got is None
    else:
        assert got is not None and abs(got - roots[0]) <= 1e-9


def test_too_many_events_raises() -> None:
    x0, xh0 = _auv_initial()
    with pytest.raises(
        TooManyEventsError,
        match=r"^more than max_events = 20 events by t = .* \(near-Zeno triggering\?\); raise max_events if this is expected$",
    ):
        simulate(_network(A_STAR), _rule(), x0, xh0, 5.0, max_events=20)


def test_zero_threshold_rule_is_refused_by_both_simulators() -> None:
    """The literal static rule fires continuously (inter-event time 0): both simulators refuse it."""
    x0, xh0 = _auv_initial()
    for sim in (simulate, simulate_reference):
        with pytest.raises(TriggerNotSimulableError, match="continuously"):
            sim(_network(A_STAR), ZeroThresholdTrigger(BHAT), x0, xh0, 1.0)  # type: ignore[arg-type]


def test_unstated_condition_warning_does_not_block_simulation() -> None:
    x0, xh0 = _auv_initial()
    with pytest.warns(UnstatedConditionWarning):
        rule = DynamicTrigger(BHAT, pi=2.0, beta=0.5, nu=0.5, h0=1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = simulate(_network(A_STAR), rule, x0, xh0, 0.5)
    assert res.events_per_agent().sum() > 0


# ---------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(adjacency=-A_STAR), "^adjacency has negative weights"),
        (dict(adjacency=np.ones((6, 5))), "^adjacency must be square"),
        (dict(adjacency=np.where(A_STAR > 0, np.nan, 0.0)), "^adjacency contains NaN"),
        (dict(K=np.ones((2, 6))), "^K must have 3 rows"),
        (dict(L_ob=np.ones((6, 2))), "^L_ob must have 3 columns"),
        (dict(C=np.ones((3, 5))), "^C must have 6 columns"),
        (
            dict(phi=None),
            r"^H and phi must be given together \(H phi\(x\) is the nonlinear term\)$",
        ),
        (dict(B=np.ones((5, 3))), "^B must have 6 rows"),
        (dict(A=np.ones((6, 5))), "^A must be square"),
        (dict(H=np.ones((5, 3))), "^H must have 6 rows"),
        (
            dict(phi=lambda X: X),
            r"^phi must map an array of shape \(k, p\) = \(2, 6\) to \(k, m\) = \(2, 3\)",
        ),
        (dict(link_failures=[(1.0, 0.5, [(1, 0)])]), "t_end > t_start"),
        (dict(link_failures=[(0.0, 1.0, [(1, 6)])]), "out of range"),
        (dict(link_failures=[(0.0, 1.0, [(2, 2)])]), "self-loop"),
        (dict(link_failures=[(0.0, 1.0, [])]), "no links"),
        (dict(link_failures=[(0.0, 1.0)]), r"^a link failure must be \(t_start, t_end"),
        (
            dict(link_failures=[(float("nan"), 1.0, [(1, 0)])]),
            "^link failure t_start must be finite",
        ),
    ],
)
def test_network_rejects_bad_input(kwargs: dict[str, object], match: str) -> None:
    args: dict[str, object] = dict(
        A=A_AUV, B=B_AUV, C=C_AUV, K=K_AUV, L_ob=LOB_AUV, adjacency=A_STAR, H=H_AUV, phi=_drag
    )
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        EventTriggeredNetwork(**args)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(x0=np.zeros((5, 6))), "^x0 must have 6 rows"),
        (dict(x0=np.full((6, 6), np.nan)), "^x0 contains NaN"),
        (dict(x0=np.zeros((6, 5))), "^x0 must have 6 columns"),
        (dict(xhat0=np.zeros((6, 5))), "^xhat0 must have 6 columns"),
        (dict(t_final=0.0), "^t_final must be > 0"),
        (dict(t_final=-1.0), "^t_final must be > 0"),
        (dict(dt=0.0), "^dt must be > 0"),
        (dict(xtol=1e-2), "^xtol = 0.01 must be smaller than dt = 0.005"),
        (dict(xtol=0.0), "^xtol must be > 0"),
        (dict(t_eval=[0.0, 0.5, 0.4]), "^t_eval must be strictly increasing$"),
        (dict(t_eval=[0.0, 2.0]), r"^t_eval must lie in \[0, t_final\]"),
        (dict(n_eval=1), "^n_eval must be an integer >= 2"),
        (dict(event_state="cubic"), "^event_state must be 'quartic' or 'restep', got 'cubic'"),
        (
            dict(rule="dynamic"),
            r"^rule must be a DynamicTrigger, StaticTrigger or PeriodicSampler \(consensus_verify\.triggering\), got str$",
        ),
        (dict(rule=DynamicTrigger(BHAT, pi=[1.0, 1.0], beta=0.6, nu=0.5, h0=1.0)), "6 agents"),
        (dict(lyapunov=LyapunovSpec(np.eye(5), np.eye(6), np.ones(6))), "^P must be 6x6"),
        (dict(max_events=0), "^max_events must be a positive integer"),
    ],
)
def test_simulate_rejects_bad_input(kwargs: dict[str, object], match: str) -> None:
    x0, xh0 = _auv_initial()
    args: dict[str, object] = dict(rule=_rule(), x0=x0, xhat0=xh0, t_final=1.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        simulate(_network(A_STAR), **args)  # type: ignore[arg-type]


def test_reference_rejects_bad_tolerances() -> None:
    x0, xh0 = _auv_initial()
    with pytest.raises(ValueError, match="^rtol must be > 0"):
        simulate_reference(_network(A_STAR), _rule(), x0, xh0, 1.0, rtol=-1.0)


def test_link_failure_object_round_trip_and_cubic_drag_from_nonlinear() -> None:
    """LinkFailure objects are accepted as such; the project's CubicDrag works as phi."""
    drag = CubicDrag(K_DRAG, v_max=1.2, state_dim=6, indices=(3, 4, 5))
    f = LinkFailure(0.2, 0.4, ((1, 0),))
    net = EventTriggeredNetwork(
        A_AUV, B_AUV, C_AUV, K_AUV, LOB_AUV, A_STAR, H=H_AUV, phi=drag, link_failures=[f]
    )
    assert net.link_failures == (f,)
    import scipy.sparse as sp

    sparse_net = EventTriggeredNetwork(A_AUV, B_AUV, C_AUV, K_AUV, LOB_AUV, sp.csr_array(A_STAR))
    np.testing.assert_array_equal(sparse_net.adjacency, A_STAR)
    assert net.adjacency_at(0.3)[1, 0] == 0.0 and net.adjacency_at(0.4)[1, 0] == 1.0
    x0, xh0 = _auv_initial()
    a = simulate(net, _rule(), x0, xh0, 0.6)
    b = simulate(_network(A_STAR, link_failures=[(0.2, 0.4, [(1, 0)])]), _rule(), x0, xh0, 0.6)
    # same model; the two phi codes (v**3 vs v*v*v) differ by an ulp, which the
    # event sequence amplifies (an event moves by ~ulp / |g'|): compare at the
    # fast-vs-reference state tolerance
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-8)


# ---------------------------------------------------------------------------
# the polynomial machinery, checked against direct evaluation
# ---------------------------------------------------------------------------


def _bernstein(b: np.ndarray, x: np.ndarray) -> np.ndarray:
    """sum_k b_k C(n, k) x^k (1 - x)^(n - k), evaluated term by term."""
    from math import comb

    n = len(b) - 1
    return sum(b[k] * comb(n, k) * x**k * (1 - x) ** (n - k) for k in range(n + 1))


X01 = np.linspace(0.0, 1.0, 9)


def test_split_gives_the_halves_of_the_bernstein_polynomial() -> None:
    """de Casteljau at 1/2: the left (right) coefficients are the polynomial on [0, 1/2] ([1/2, 1])."""
    from consensus_verify.sim.et_polynomials import _split

    b = np.random.default_rng(0).standard_normal(7)
    left, right = _split(b.tolist())
    assert len(left) == len(right) == 7
    np.testing.assert_allclose(
        _bernstein(np.array(left), X01), _bernstein(b, X01 / 2), rtol=0, atol=1e-13
    )
    np.testing.assert_allclose(
        _bernstein(np.array(right), X01), _bernstein(b, (1 + X01) / 2), rtol=0, atol=1e-13
    )


def test_hermite_basis_and_quartic_maps_reproduce_polynomials() -> None:
    """The cubic Hermite basis reproduces a cubic, the quartic maps a quartic (values and derivatives),
    from the end values/derivatives and (quartic) the derivative at c = 1/4 of the step."""
    from consensus_verify.sim.et_polynomials import _hermite_basis, _quartic_row_maps

    rng = np.random.default_rng(1)
    hs = 0.37
    cubic = np.polynomial.Polynomial(rng.standard_normal(4))
    data = np.array([cubic(0.0), cubic.deriv()(0.0), cubic(hs), cubic.deriv()(hs)])
    np.testing.assert_allclose(_hermite_basis(X01, hs) @ data, cubic(X01 * hs), rtol=0, atol=1e-13)
    quart = np.polynomial.Polynomial(rng.standard_normal(5))
    dq = quart.deriv()
    # rows of the RK buffer: w0, f0, f(c), k3, k4, w1, f1 (k3, k4 must carry no weight)
    rows = np.array([quart(0.0), dq(0.0), dq(0.25 * hs), 1e3, -1e3, quart(hs), dq(hs)])
    VQ, VE = _quartic_row_maps(hs)
    for th in X01:
        pw = np.array([1.0, th, th**2, th**3, th**4])
        dpw = np.array([0.0, 1.0, 2 * th, 3 * th**2, 4 * th**3])
        assert pw @ VQ[0] @ rows == pytest.approx(quart(th * hs), abs=1e-12)
        assert dpw @ VQ[1] @ rows == pytest.approx(dq(th * hs), abs=1e-11)
        # eta rows: eta0, eta0', eta1, eta1', eta'(c)
        erows = np.array([quart(0.0), dq(0.0), quart(hs), dq(hs), dq(0.25 * hs)])
        assert pw @ VE @ erows == pytest.approx(quart(th * hs), abs=1e-12)


def test_step_constants_give_the_bernstein_form_of_the_trigger_and_eta() -> None:
    """_StepConstants: ||S_held - S(theta)||^2 on the cubic Hermite S, the cubic Hermite eta elevated to
    degree 6, and the exponential quadrature weights rate hs int_0^1 e^{-beta hs (1 - th)} B_k^6(th) dth."""
    from scipy.integrate import quad

    from consensus_verify.sim.et_polynomials import _hermite_basis, _StepConstants

    rng = np.random.default_rng(2)
    hs, p = 0.01, 3
    beta = np.array([0.6, 2.0])
    rate = np.array([0.5, 0.1])
    cst = _StepConstants(hs, beta, rate, True)
    assert not cst.uniform and cst.T.shape == (25, 7)
    Sb = rng.standard_normal((5, p))  # S_held, S0, S0', S1, S1'
    bern = (Sb @ Sb.T).reshape(25) @ cst.T
    S_theta = _hermite_basis(X01, hs) @ Sb[1:]
    e2 = np.sum((Sb[0] - S_theta) ** 2, axis=1)
    np.testing.assert_allclose(_bernstein(bern, X01), e2, rtol=1e-12, atol=1e-13)
    Hs = np.array([1.3, -0.4, 0.9, 0.2])  # eta0, eta0', eta1, eta1'
    np.testing.assert_allclose(
        _bernstein(Hs @ cst.GhT, X01), _hermite_basis(X01, hs) @ Hs, rtol=0, atol=1e-13
    )
    np.testing.assert_allclose(cst.decay, np.exp(-beta * hs), rtol=1e-15)
    from math import comb

    for i in range(2):
        for k in range(7):
            ref, _ = quad(
                lambda th, i=i, k=k: (
                    np.exp(-beta[i] * hs * (1 - th)) * comb(6, k) * th**k * (1 - th) ** (6 - k)
                ),
                0,
                1,
            )
            assert cst.Wq[i, k] == pytest.approx(rate[i] * hs * ref, rel=1e-12)
    # shared beta and rate: one extra column carries the quadrature term
    uni = _StepConstants(hs, np.full(2, 0.6), np.full(2, 0.5), True)
    assert uni.uniform and uni.T.shape == (25, 8)
    np.testing.assert_allclose(uni.T[:, 7], uni.T[:, :7] @ uni.Wq[0], rtol=1e-14)
    # a static rule: no decay, no quadrature
    st_ = _StepConstants(hs, np.zeros(2), np.zeros(2), False)
    assert np.all(st_.decay == 1.0) and np.all(st_.Wq == 0.0) and st_.T.shape == (25, 7)


def test_polish_and_earliest_root_on_a_known_polynomial() -> None:
    """(x - 0.3)(x - 0.8)(x + 2): earliest root 0.3 to the tolerance; the power basis is optional."""
    from consensus_verify.sim.et_polynomials import _BERN_TO_POW, _polish

    poly = -np.polynomial.Polynomial.fromroots(
        [0.3, 0.8, -2.0]
    )  # p(0) = -0.48 < 0, as after a reset
    rc = poly.coef[::-1].tolist()  # highest degree first
    r = _polish(rc, 0.0, 0.5, float(poly(0.0)), float(poly(0.5)), 1e-13)
    assert abs(r - 0.3) <= 1e-12
    pw = np.zeros(7)
    pw[: poly.coef.size] = poly.coef
    bern = np.linalg.solve(_BERN_TO_POW, pw)
    for power in (None, pw.tolist()):
        got = _earliest_root(bern.tolist(), 1e-12, power)
        assert got is not None and abs(got - 0.3) <= 1e-11
    # nonnegative at 0: the root is the start; all coefficients negative: none
    assert _earliest_root((-bern).tolist(), 1e-12) == 0.0
    assert _earliest_root([-1.0, -0.5, -2.0, -1e-3, -1.0, -3.0, -0.1], 1e-12) is None
    # two roots 2e-5 apart (0.5 -+ 1e-5, no single sign change on coarse intervals): the earlier one
    twin = np.linalg.solve(_BERN_TO_POW, np.r_[-(0.5**2) + 1e-10, 2 * 0.5, -1.0, np.zeros(4)])
    got = _earliest_root(twin.tolist(), 1e-9)
    assert got is not None and abs(got - (0.5 - 1e-5)) <= 1e-8


# ---------------------------------------------------------------------------
# the network description and the result's accessors
# ---------------------------------------------------------------------------


def test_switch_times_and_half_open_failures() -> None:
    """Switch times are the distinct failure ends inside (0, t_final); a failure holds on [t_start, t_end)."""
    fails = [(0.0, 0.5, [(1, 0)]), (0.25, 2.0, [(2, 3), (4, 5)]), (0.5, 0.75, [(0, 5)])]
    net = _network(A_STAR, link_failures=fails)
    np.testing.assert_array_equal(net.switch_times(1.0), [0.25, 0.5, 0.75])
    np.testing.assert_array_equal(net.switch_times(0.75), [0.25, 0.5])  # t_final itself excluded
    np.testing.assert_array_equal(net.switch_times(), [0.25, 0.5, 0.75, 2.0])
    assert net.n_agents == 6 and net.n_states == 6 and net.n_inputs == 3
    assert net.adjacency_at(0.0)[1, 0] == 0.0 and net.adjacency_at(0.5)[1, 0] == A_STAR[1, 0]
    assert net.adjacency_at(0.2499)[2, 3] == A_STAR[2, 3] and net.adjacency_at(0.25)[2, 3] == 0.0
    assert net.adjacency_at(0.5)[0, 5] == 0.0 and net.adjacency_at(0.75)[0, 5] == A_STAR[0, 5]
    L = net.laplacian_at(0.3)
    adj = net.adjacency_at(0.3)
    np.testing.assert_array_equal(L, np.diag(adj.sum(axis=1)) - adj)
    assert np.array_equal(net.adjacency, A_STAR)  # the failures do not change the stored graph


@pytest.mark.parametrize(
    ("failure", "match"),
    [
        ((0.0, 1.0, [(-1, 0)]), "out of range"),
        ((0.0, 1.0, [(6, 0)]), "out of range"),
        ((0.0, 1.0, [(0, -1)]), "out of range"),
        ((0.0, 1.0, "ab"), "sequence of pairs"),
        ((0.0, 1.0, 5), "sequence of pairs"),
        ((0.0, 1.0, [(1, 0, 2)]), "pair"),
        ((0.0, 1.0, [1]), "pair"),
        ((-0.1, 1.0, [(1, 0)]), "t_start must be >= 0"),
        ((0.5, 0.5, [(1, 0)]), "t_end > t_start"),
        ((0.0, 0.0, [(1, 0)]), "t_end must be > 0"),
        (5, "a link failure must be"),
    ],
)
def test_link_failure_refusals_name_the_problem(failure: object, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        LinkFailure.coerce(failure, 6)  # type: ignore[arg-type]


def test_link_failure_boundaries_are_accepted() -> None:
    """Agent indices 0 and N - 1, t_start = 0 and numpy pairs are valid."""
    f = LinkFailure.coerce((0, 1e-9, np.array([[5, 0], [0, 5]])), 6)
    assert f == LinkFailure(0.0, 1e-9, ((5, 0), (0, 5)))
    assert isinstance(f.t_start, float) and all(isinstance(v, int) for v in f.links[0])


def _hand_result() -> object:
    """A 2-agent result with a known event list (times, agents, causes)."""
    from consensus_verify.sim.event_triggered import EventTriggeredResult

    t = np.array([0.0, 0.1, 0.1, 0.2, 0.3, 0.35, 0.5])
    i = np.array([0, 1, 0, 0, 1, 0, 1])
    c = np.array(
        [0, 0, 1, 3, 2, 1, 1]
    )  # initial, initial, trigger, periodic, switch, trigger, trigger
    z = np.zeros((1, 2, 1))
    return EventTriggeredResult(
        t=np.zeros(1), x=z, xhat=z, u=z, h=np.zeros((1, 2)), g=np.zeros((1, 2)), W=None, event_time=t,
        event_agent=i, event_cause=c, event_g=np.zeros(7), event_h=np.zeros(7), stop_times=np.zeros(0),
        switch_times=np.zeros(0), n_agents=2, method="hand", xtol=0.0,
    )  # fmt: skip


def test_result_accessors_split_events_by_agent_and_cause() -> None:
    res = _hand_result()
    t0, t1 = res.event_times()  # type: ignore[attr-defined]
    np.testing.assert_array_equal(t0, [0.0, 0.1, 0.2, 0.35])
    np.testing.assert_array_equal(t1, [0.1, 0.3, 0.5])
    a, b = res.event_times(("trigger",))  # type: ignore[attr-defined]
    np.testing.assert_array_equal(a, [0.1, 0.35])
    np.testing.assert_array_equal(b, [0.5])
    np.testing.assert_array_equal(res.events_per_agent(), [3, 2])  # type: ignore[attr-defined]
    np.testing.assert_array_equal(res.events_per_agent(None), [4, 3])  # type: ignore[attr-defined]
    np.testing.assert_array_equal(res.events_per_agent(("switch", "periodic")), [1, 1])  # type: ignore[attr-defined]
    d0, d1 = res.inter_event_times()  # type: ignore[attr-defined]
    np.testing.assert_allclose(d0, [0.1, 0.1, 0.15], rtol=1e-12)
    np.testing.assert_allclose(d1, [0.2, 0.2], rtol=1e-12)
    f0, f1 = res.forced_mask()  # type: ignore[attr-defined]
    np.testing.assert_array_equal(f0, [True, False, True, False])
    np.testing.assert_array_equal(f1, [True, True, False])
    with pytest.raises(ValueError, match=r"unknown causes \['late'\]"):
        res.event_times(("trigger", "late"))  # type: ignore[attr-defined]


# ---------------------------------------------------------------------------
# recorded outputs, counts and refusals of the simulators
# ---------------------------------------------------------------------------


def test_recorded_W_u_and_g_follow_their_definitions() -> None:
    """On the grid: W = lyapunov_value of the stored x, xhat, h and the graph in force; u = K s_held
    (periodic sampler: s sampled at the grid's sample times); g = ||Bhat|| ||e||^2 - pi h <= 0."""
    fails = [(0.2, 0.4, [(1, 0)])]
    net = _network(A_STAR, link_failures=fails)
    x0, xh0 = _auv_initial()
    zeta = left_null_vector(laplacian(A_STAR), "l2")
    spec = LyapunovSpec(P_AUV, 2.0 * np.eye(6), zeta)
    rule = _rule()
    for res in (
        simulate(net, rule, x0, xh0, 0.5, dt=DT, n_eval=11, lyapunov=spec),
        simulate_reference(net, rule, x0, xh0, 0.5, n_eval=11, lyapunov=spec),
    ):
        assert res.W is not None
        for k, tk in enumerate(res.t):
            adj = net.adjacency_at(float(tk))
            want = lyapunov_value(
                res.x[k], res.xhat[k], res.h[k], adj, P_AUV, 2.0 * np.eye(6), zeta
            )
            assert res.W[k] == pytest.approx(want, rel=1e-12), (res.method, k)
        assert res.stats["W_initial"] == pytest.approx(
            lyapunov_value(x0, xh0, np.ones(6), A_STAR, P_AUV, 2.0 * np.eye(6), zeta), rel=1e-14
        )
        assert np.all(res.g <= 1e-12 * res.h)  # pi = 1
        assert res.g.min() < -1e-6  # and not identically zero
    period = 0.05
    t = period * np.arange(11)
    per = simulate(_linear_network(A_STAR), PeriodicSampler(period), x0, xh0, 0.5, dt=DT, t_eval=t)
    L = laplacian(A_STAR)
    for k in range(10):  # u(kT) = K s(kT), right-continuous; t_final applies no new sample
        np.testing.assert_allclose(per.u[k], -(L @ per.xhat[k]) @ K_AUV.T, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(per.u[10], per.u[9])  # still the sample taken at 9 T
    assert np.all(per.g == 0.0) and per.W is None


def test_reference_with_a_periodic_sampler_is_the_exact_zero_order_hold() -> None:
    """The solve_ivp reference samples at k T too: linear agents, 5 samples, against the fast path
    (itself checked against the exact ZOH recursion above) to the reference's accuracy."""
    x0, xh0 = _auv_initial()
    t = 0.05 * np.arange(6)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # and it runs without any warning
        ref = simulate_reference(
            _linear_network(A_STAR), PeriodicSampler(0.05), x0, xh0, 0.25, t_eval=t
        )
    fast = simulate(_linear_network(A_STAR), PeriodicSampler(0.05), x0, xh0, 0.25, dt=DT, t_eval=t)
    np.testing.assert_allclose(ref.x, fast.x, rtol=0, atol=1e-8)
    np.testing.assert_allclose(ref.u, fast.u, rtol=0, atol=1e-8)
    for i in range(6):
        np.testing.assert_array_equal(ref.event_times(("periodic",))[i], 0.05 * np.arange(1, 5))
    assert np.all(ref.g == 0.0) and np.all(ref.h == 0.0)


def test_periodic_sampling_counts_steps_and_lands_on_per_agent_periods() -> None:
    """Per-agent periods: agent i samples at k T_i exactly; RK4 steps are cut at every sample time."""
    x0, xh0 = _auv_initial()
    periods = [0.04, 0.04, 0.07, 0.04, 0.09, 0.04]  # no two sample times coincide before 0.22
    res = simulate(
        _linear_network(A_STAR), PeriodicSampler(periods), x0, xh0, 0.22, dt=0.02, n_eval=5
    )
    for i, Ti in enumerate(periods):
        k = np.arange(1, int(np.floor(0.22 / Ti - 1e-9)) + 1)
        np.testing.assert_array_equal(res.event_times(("periodic",))[i], k * Ti)
    stops = sorted({k * Ti for Ti in set(periods) for k in range(1, 8) if k * Ti < 0.22} | {0.22})
    np.testing.assert_allclose(res.stop_times, stops, rtol=0, atol=1e-15)
    # steps: each gap between stops is covered by ceil(gap / dt) steps of at most dt
    gaps = np.diff([0.0, *stops])
    assert res.stats["n_steps"] == float(np.sum(np.ceil(gaps / 0.02 - 1e-9)))
    # right-hand sides: 4 per step, plus one restart at t = 0 and at every stop before t_final
    assert res.stats["n_rhs"] == 4 * res.stats["n_steps"] + len(stops)
    assert res.stats["n_candidates"] == 0.0 and res.stats["dt"] == 0.02
    assert res.method == "rk4-hermite-quartic" and res.xtol == 1e-10


def test_per_agent_trigger_parameters_agree_with_the_reference() -> None:
    """Different pi_i, beta_i, h_i(0) per agent (the non-uniform quadrature path): same events as solve_ivp."""
    x0, xh0 = _initial(4, 3)
    adj = np.array([[0, 1, 0, 1], [1, 0, 1, 0], [0, 1, 0, 1], [1, 0, 1, 0]], dtype=float)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnstatedConditionWarning)
        rule = DynamicTrigger(
            BHAT,
            pi=[0.5, 1.0, 2.0, 1.5],
            beta=[0.3, 0.6, 1.2, 2.0],
            nu=0.4,
            h0=[0.2, 0.5, 0.3, 0.4],
        )
    fast = simulate(_network(adj), rule, x0, xh0, 0.6, dt=DT)
    ref = simulate_reference(_network(adj), rule, x0, xh0, 0.6)
    assert fast.events_per_agent().sum() >= 8  # the comparison is about triggered events
    _assert_same_events(fast, ref, EVENT_TOL)
    np.testing.assert_allclose(fast.h, ref.h, rtol=0, atol=1e-9)
    assert ref.method == "solve_ivp-DOP853" and ref.xtol == 4 * np.finfo(float).eps
    assert ref.stats["rtol"] == 1e-12 and ref.stats["atol"] == 1e-12


@pytest.mark.parametrize("simulator", ["fast", "reference"])
def test_max_events_is_exact_at_its_boundary(simulator: str) -> None:
    """max_events = the run's event count passes (initial events included); one less raises."""
    x0, xh0 = _auv_initial()
    sim = simulate if simulator == "fast" else simulate_reference
    full = sim(_network(A_STAR), _rule(), x0, xh0, 0.4)
    n = int(full.event_time.size)
    assert n > 6
    assert sim(_network(A_STAR), _rule(), x0, xh0, 0.4, max_events=n).event_time.size == n
    with pytest.raises(
        TooManyEventsError,
        match=rf"^more than max_events = {n - 1} events by t = .* \(near-Zeno triggering\?\); raise max_events if this is expected$",
    ):
        sim(_network(A_STAR), _rule(), x0, xh0, 0.4, max_events=n - 1)


def _unstable() -> tuple[EventTriggeredNetwork, np.ndarray, np.ndarray]:
    """x' = -1000 x with dt = 0.1: RK4's amplification |R(-100)| ~ 4e6 per step overflows in ~50 steps."""
    net = EventTriggeredNetwork([[-1000.0]], [[1.0]], [[1.0]], [[0.1]], [[0.0]], [[0, 1], [1, 0]])
    return net, np.array([[1.0], [-1.0]]), np.array([[1.0], [-1.0]])


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # the overflow itself
def test_a_diverging_integration_is_reported() -> None:
    """A non-finite state raises FloatingPointError naming the cause (state rule and periodic sampler)."""
    net, x0, xh0 = _unstable()
    msg = r"^the state became non-finite near t = .* \(unstable loop or dt too large\)$"
    with pytest.raises(FloatingPointError, match=msg):
        simulate(net, StaticTrigger(1.0, pi=1.0, h0=1e300), x0, xh0, 10.0, dt=0.1)
    with pytest.raises(FloatingPointError, match=msg):
        simulate(net, PeriodicSampler(5.0), x0, xh0, 10.0, dt=0.1)


def test_simulator_option_boundaries_and_refusals() -> None:
    """xtol must be below dt (equal is refused); engine='local' refuses a Lyapunov spec and restep."""
    x0, xh0 = _auv_initial()
    net = _network(A_STAR)
    with pytest.raises(ValueError, match="xtol = 0.005 must be smaller than dt = 0.005"):
        simulate(net, _rule(), x0, xh0, 0.1, xtol=5e-3)
    simulate(net, _rule(), x0, xh0, 0.1, xtol=4.9e-3, n_eval=2)  # just below: runs
    spec = LyapunovSpec(P_AUV, np.eye(6), np.ones(6))
    for kw in (dict(lyapunov=spec), dict(event_state="restep")):
        with pytest.raises(
            ValueError,
            match=r"^engine='local' supports dynamic and static triggers with event_state='quartic' and no lyapunov; use engine='global'$",
        ):
            simulate(net, _rule(), x0, xh0, 0.1, engine="local", **kw)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="max_step must be > 0"):
        simulate_reference(net, _rule(), x0, xh0, 0.1, max_step=0.0)
    with pytest.raises(ValueError, match="max_step must be > 0"):
        simulate_reference(net, _rule(), x0, xh0, 0.1, max_step=float("nan"))
    with pytest.raises(ValueError, match="^atol must be > 0"):
        simulate_reference(net, _rule(), x0, xh0, 0.1, atol=0.0)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(network="net"), "network must be an EventTriggeredNetwork, got str"),
        (dict(t_eval=[]), "^t_eval must not be empty$"),
        (dict(t_eval=[-0.1, 0.5]), r"t_eval must lie in \[0, t_final\]"),
        (dict(t_eval=[0.0, 0.5, 0.5]), "^t_eval must be strictly increasing$"),
        (dict(n_eval=2.5), "n_eval must be an integer >= 2"),
        (dict(max_events=1.5), "max_events must be a positive integer"),
        (dict(lyapunov=LyapunovSpec(P_AUV, np.eye(5), np.ones(6))), "^Gamma must be 6x6"),
        (dict(lyapunov=LyapunovSpec(P_AUV, np.eye(6), np.ones(5))), "zeta must have length 6"),
        (dict(rule=StaticTrigger(BHAT, pi=[1.0, 2.0], h0=1.0)), "6 agents"),
        (dict(rule=PeriodicSampler([0.1, 0.2])), "6 agents"),
    ],
)
def test_shared_input_checks_name_the_problem(kwargs: dict[str, object], match: str) -> None:
    """_prepare's checks, through both simulators."""
    x0, xh0 = _auv_initial()
    args: dict[str, object] = dict(
        network=_network(A_STAR), rule=_rule(), x0=x0, xhat0=xh0, t_final=1.0
    )
    args.update(kwargs)
    for sim in (simulate, simulate_reference):
        with pytest.raises(ValueError, match=match):
            sim(**args)  # type: ignore[arg-type]


def test_default_output_grid_is_501_points() -> None:
    """n_eval defaults to 501 points on [0, t_final] in both simulators."""
    x0, xh0 = _auv_initial()
    for sim in (simulate, simulate_reference):
        res = sim(_network(A_STAR), _rule(), x0, xh0, 0.05)
        np.testing.assert_array_equal(res.t, np.linspace(0.0, 0.05, 501))


def test_output_grid_boundaries() -> None:
    """t_eval may start at 0 and end at t_final (the final state); n_eval = 2 is [0, t_final]."""
    x0, xh0 = _auv_initial()
    net = _network(A_STAR)
    a = simulate(net, _rule(), x0, xh0, 0.3, t_eval=[0.0, 0.3])
    b = simulate(net, _rule(), x0, xh0, 0.3, n_eval=2)
    assert b.stats["dt"] == 5e-3 and b.xtol == 1e-10  # the documented defaults
    np.testing.assert_array_equal(a.t, [0.0, 0.3])
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.x[0], x0)
    np.testing.assert_array_equal(a.xhat[0], xh0)
    c = simulate(net, _rule(), x0, xh0, 0.3, t_eval=[0.1, 0.2])  # a grid inside the horizon
    d = simulate(net, _rule(), x0, xh0, 0.3, n_eval=4)
    np.testing.assert_allclose(c.x, d.x[1:3], rtol=0, atol=1e-12)


def test_simulate_batch_is_reachable_from_the_module() -> None:
    import consensus_verify.sim.event_triggered as et
    from consensus_verify.sim.batched import simulate_batch

    assert et.simulate_batch is simulate_batch
    with pytest.raises(AttributeError, match="no attribute 'simulate_bunch'"):
        et.simulate_bunch  # noqa: B018


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # the overflow itself
def test_a_finite_time_blow_up_is_reported_by_both_simulators() -> None:
    """x' = x^3 from x(0) = 2 blows up at t = 1/8: both simulators raise FloatingPointError."""
    net = EventTriggeredNetwork(
        [[0.0]], [[1.0]], [[1.0]], [[0.1]], [[0.0]], [[0, 1], [1, 0]], H=[[1.0]], phi=lambda X: X**3
    )
    x0 = np.array([[2.0], [2.0]])
    rule = StaticTrigger(1.0, pi=1.0, h0=1.0)
    with pytest.raises(FloatingPointError, match="solve_ivp failed"):
        simulate_reference(net, rule, x0, x0, 1.0)
    with pytest.raises(FloatingPointError, match="non-finite"):
        simulate(net, rule, x0, x0, 1.0, dt=1e-3)


def test_cost_counters_follow_the_documented_cost_per_event() -> None:
    """n_rhs = 1 (t = 0) + 4 per RK4 step + per trigger instant 1 (quartic: f at c) or 5 (restep:
    a re-step and a restart); wall_time lies inside the measured duration of the call."""
    import time

    x0, xh0 = _auv_initial()
    for es, per_event in (("quartic", 1), ("restep", 5)):
        t0 = time.perf_counter()
        res = simulate(_network(A_STAR), _rule(), x0, xh0, 0.5, dt=DT, event_state=es)
        elapsed = time.perf_counter() - t0
        trig = res.event_cause == CAUSES.index("trigger")
        instants = np.unique(res.event_time[trig]).size
        assert instants > 10
        assert res.stats["n_rhs"] == 1 + 4 * res.stats["n_steps"] + per_event * instants
        assert res.stats["n_steps"] >= 0.5 / DT  # at least the regular grid
        assert 0.0 < res.stats["wall_time"] <= elapsed
        assert res.method == f"rk4-hermite-{es}" and res.stats["dt"] == DT
    t0 = time.perf_counter()
    ref = simulate_reference(_network(A_STAR), _rule(), x0, xh0, 0.2)
    assert 0.0 < ref.stats["wall_time"] <= time.perf_counter() - t0
    # one solve per restart: the initial one and one after each trigger instant
    trig = ref.event_cause == CAUSES.index("trigger")
    assert ref.stats["n_solves"] == 1 + np.unique(ref.event_time[trig]).size
    assert ref.stats["n_rhs"] > 10 * ref.stats["n_solves"]
