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
    A, B, C = draw(plants(min_states=2, max_states=4, max_inputs=2, max_outputs=2, stability="stable"))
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
    ev_lb = rule.h_lower_bound(res.event_time, N)[
        np.arange(res.event_time.size), res.event_agent
    ]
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
    with pytest.raises(TooManyEventsError, match="max_events"):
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
        (dict(adjacency=-A_STAR), "negative"),
        (dict(adjacency=np.ones((6, 5))), "square"),
        (dict(adjacency=np.where(A_STAR > 0, np.nan, 0.0)), "NaN"),
        (dict(K=np.ones((2, 6))), "K"),
        (dict(L_ob=np.ones((6, 2))), "L_ob"),
        (dict(C=np.ones((3, 5))), "C"),
        (dict(phi=None), "together"),
        (dict(phi=lambda X: X), "shape"),
        (dict(link_failures=[(1.0, 0.5, [(1, 0)])]), "t_end > t_start"),
        (dict(link_failures=[(0.0, 1.0, [(1, 6)])]), "out of range"),
        (dict(link_failures=[(0.0, 1.0, [(2, 2)])]), "self-loop"),
        (dict(link_failures=[(0.0, 1.0, [])]), "no links"),
        (dict(link_failures=[(0.0, 1.0)]), "t_start, t_end"),
        (dict(link_failures=[(float("nan"), 1.0, [(1, 0)])]), "t_start"),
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
        (dict(x0=np.zeros((5, 6))), "x0"),
        (dict(x0=np.full((6, 6), np.nan)), "x0"),
        (dict(xhat0=np.zeros((6, 5))), "xhat0"),
        (dict(t_final=0.0), "t_final"),
        (dict(t_final=-1.0), "t_final"),
        (dict(dt=0.0), "dt"),
        (dict(xtol=1e-2), "xtol"),
        (dict(t_eval=[0.0, 0.5, 0.4]), "increasing"),
        (dict(t_eval=[0.0, 2.0]), "t_final"),
        (dict(n_eval=1), "n_eval"),
        (dict(event_state="cubic"), "event_state"),
        (dict(rule="dynamic"), "rule"),
        (dict(rule=DynamicTrigger(BHAT, pi=[1.0, 1.0], beta=0.6, nu=0.5, h0=1.0)), "6 agents"),
        (dict(lyapunov=LyapunovSpec(np.eye(5), np.eye(6), np.ones(6))), "P"),
        (dict(max_events=0), "max_events"),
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
    with pytest.raises(ValueError, match="rtol"):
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
