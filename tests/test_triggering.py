"""Tests for consensus_verify.triggering: rules, parameter checks, Lyapunov function, Zeno bound.

The AUV-like data (A, B, C, K, L_ob, graph A*, trigger parameters) are the
project notes' reconstruction / guesses for Arsal et al. (2024) and live here,
in the tests only.
"""

from __future__ import annotations

import math
import re
import warnings

import numpy as np
import pytest
from auv_example import (  # shared test data: tests/auv_example.py
    A_AUV,
    A_STAR,
    B_AUV,
    C_AUV,
    K_AUV,
    LOB_AUV,
    MU_AUV,
    P_AUV,
)
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import sparse

from consensus_verify.graphs import laplacian, left_null_vector
from consensus_verify.testing.strategies import digraphs
from consensus_verify.triggering import (
    DynamicTrigger,
    PeriodicSampler,
    StaticTrigger,
    TriggerNotSimulableError,
    UnstatedConditionWarning,
    ZenoBound,
    ZeroThresholdTrigger,
    bhat_norm,
    bhat_norm_from_gain,
    disagreement_gain,
    lyapunov_value,
    zeno_bound,
    zeno_W0,
)

_SIM_EXAMPLES = max(5, settings().max_examples // 4)


def _random_spd(rng: np.random.Generator, n: int) -> np.ndarray:
    M = rng.standard_normal((n, n))
    return M @ M.T + 0.5 * np.eye(n)


# ---------------------------------------------------------------------------
# rule objects and parameter validation
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("nu", [0.0, 1.0, -0.2, 1.5, float("nan"), float("inf")])
def test_dynamic_rule_rejects_nu_outside_open_unit_interval(nu: float) -> None:
    with pytest.raises(ValueError, match="nu"):
        DynamicTrigger(bhat_norm=1.0, pi=1.0, beta=0.6, nu=nu, h0=1.0)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("pi", -1.0),
        ("pi", 0.0),
        ("beta", -0.1),
        ("beta", 0.0),
        ("h0", 0.0),
        ("h0", -1.0),
        ("pi", [1.0, float("nan")]),
        ("bhat_norm", 0.0),
        ("bhat_norm", float("inf")),
    ],
)
def test_dynamic_rule_rejects_bad_parameters(field: str, value: object) -> None:
    kwargs: dict[str, object] = dict(bhat_norm=1.0, pi=1.0, beta=0.6, nu=0.5, h0=1.0)
    kwargs[field] = value
    with pytest.raises(ValueError, match=field):
        DynamicTrigger(**kwargs)  # type: ignore[arg-type]


def test_dynamic_rule_rejects_inconsistent_and_2d_per_agent_parameters() -> None:
    with pytest.raises(ValueError, match="inconsistent lengths"):
        DynamicTrigger(1.0, pi=[1.0, 1.0], beta=[0.6, 0.6, 0.6], nu=0.5, h0=1.0)
    with pytest.raises(ValueError, match="1-D"):
        DynamicTrigger(1.0, pi=np.ones((2, 2)), beta=0.6, nu=0.5, h0=1.0)
    rule = DynamicTrigger(1.0, pi=[1.0, 1.1], beta=0.6, nu=0.5, h0=1.0)
    with pytest.raises(ValueError, match="3 agents"):
        rule.coefficients(3)


def test_unstated_decay_condition_is_flagged_not_rejected() -> None:
    """beta_i > (1 - nu) pi_i (Arsal et al., Theorem 1; reproductions/arsal2024/derivations.md) is reported by a warning, not an error."""
    with pytest.warns(UnstatedConditionWarning, match=r"beta_i > \(1 - nu\) pi_i"):
        weak = DynamicTrigger(1.0, pi=2.0, beta=0.5, nu=0.5, h0=1.0)  # 0.5 <= 0.5 * 2
    assert not weak.satisfies_decay_condition
    assert float(weak.decay_condition()) == pytest.approx(-0.5)
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnstatedConditionWarning)
        ok = DynamicTrigger(1.0, pi=1.0, beta=0.6, nu=0.5, h0=1.0)  # notes' guesses
    assert ok.satisfies_decay_condition


def test_static_rule_needs_positive_threshold_and_freezes_h() -> None:
    with pytest.raises(ValueError, match="ZeroThresholdTrigger"):
        StaticTrigger(1.0, pi=1.0, h0=0.0)
    with pytest.raises(ValueError, match="pi"):
        StaticTrigger(1.0, pi=-1.0, h0=1.0)
    rule = StaticTrigger(bhat_norm=4.0, pi=[1.0, 2.0], h0=[0.5, 1.0])
    c = rule.coefficients(2)
    assert np.all(c.beta == 0) and c.nu == 0.0
    assert np.all(c.h_rate(e_sq=[3.0, 7.0], h=[0.5, 1.0]) == 0.0)
    np.testing.assert_allclose(rule.threshold(2), [0.125, 0.5])


def test_zero_threshold_rule_fires_continuously_and_refuses_to_simulate() -> None:
    """The literal static rule (h = 0 in (16)) is never below its threshold, so it cannot run."""
    rule = ZeroThresholdTrigger(bhat_norm=37.79)
    e_sq = np.array([0.0, 1e-30, 2.5])  # including the value right after a reset
    assert np.all(rule.trigger_function(e_sq) >= 0.0)
    with pytest.raises(TriggerNotSimulableError, match="continuously"):
        rule.check_simulable()


@pytest.mark.parametrize("period", [0.0, -1e-3, float("nan"), [0.1, 0.0]])
def test_periodic_sampler_rejects_bad_periods(period: object) -> None:
    with pytest.raises(ValueError, match="period"):
        PeriodicSampler(period)  # type: ignore[arg-type]


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@given(
    t=st.floats(0.0, 50.0),
    pi=st.floats(0.1, 5.0),
    beta=st.floats(0.05, 3.0),
    nu=st.floats(0.01, 0.99),
)
def test_h_lower_bound_is_eq18_decay(t: float, pi: float, beta: float, nu: float) -> None:
    """(18): the lower bound of h_i is h_i(0) exp(-(beta_i + nu pi_i) t), positive for all t."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnstatedConditionWarning)
        rule = DynamicTrigger(1.0, pi=pi, beta=beta, nu=nu, h0=2.0)
    lb = rule.h_lower_bound(t, 3)
    assert lb.shape == (3,)
    np.testing.assert_allclose(lb, 2.0 * math.exp(-(beta + nu * pi) * t), rtol=1e-14)
    # (17): on the boundary ||Bhat|| ||e||^2 = pi h the rate is exactly -(beta + nu pi) h
    c = rule.coefficients(3)
    h = np.array([1.0, 0.3, 2.0])
    np.testing.assert_allclose(c.h_rate(pi * h, h), -(beta + nu * pi) * h, rtol=1e-13)


# ---------------------------------------------------------------------------
# B-hat, Lyapunov function, W_0 and sigma*
# ---------------------------------------------------------------------------


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 5),
    q=st.integers(1, 3),
    mu=st.floats(0.01, 2.0),
)
def test_bhat_norm_equals_gain_norm_over_mu(seed: int, n: int, q: int, mu: float) -> None:
    """||Bhat|| = ||P B B^T P|| = ||K||^2 / mu^2 for K = mu B^T P (Theorem 1, eq. (16))."""
    rng = np.random.default_rng(seed)
    P = _random_spd(rng, n)
    B = rng.standard_normal((n, q))
    K = mu * B.T @ P
    direct = float(np.linalg.norm(P @ B @ B.T @ P, 2))
    # both are 2-norms of the same matrix family: agreement to 1e-10 relative
    # covers the SVD round-off (~1e-15 * cond) of these small matrices
    assert bhat_norm(P, B) == pytest.approx(direct, rel=1e-10)
    assert bhat_norm_from_gain(K, mu) == pytest.approx(direct, rel=1e-10)


def test_bhat_norm_of_auv_gain() -> None:
    """||Bhat|| = ||K||^2/mu^2 = (0.21^2 + 0.491^2)/mu^2 for the diagonal AUV gain K = [k1 I, k2 I]."""
    by_hand = (0.21**2 + 0.491**2) / MU_AUV**2  # K K^T = (k1^2 + k2^2) I
    assert bhat_norm_from_gain(K_AUV, MU_AUV) == pytest.approx(by_hand, rel=1e-12)
    assert bhat_norm(P_AUV, B_AUV) == pytest.approx(bhat_norm_from_gain(K_AUV, MU_AUV), rel=1e-12)


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@settings(max_examples=max(5, settings().max_examples // 2))
@given(adj=digraphs(2, 6, "strongly_connected", weighted=True), seed=st.integers(0, 2**32 - 1))
def test_lyapunov_value_and_W0_bound_s(adj: np.ndarray, seed: int) -> None:
    """(46): ||s||^2 <= V_s / (zeta_m lambda_min(P)) <= W / (zeta_m lambda_min(P)) = W_0^2."""
    rng = np.random.default_rng(seed)
    N, p = adj.shape[0], 3
    L = laplacian(adj)
    zeta = left_null_vector(L, "l2")
    P, G = _random_spd(rng, p), _random_spd(rng, p)
    x, xh = rng.standard_normal((N, p)), rng.standard_normal((N, p))
    h = rng.uniform(0.1, 2.0, N)
    W = lyapunov_value(x, xh, h, adj, P, G, zeta)
    # the Kronecker form of W, assembled independently
    xt = (x - xh).ravel()
    s = -np.kron(L, np.eye(p)) @ xh.ravel()
    W_kron = xt @ np.kron(np.eye(N), G) @ xt + s @ np.kron(np.diag(zeta), P) @ s + h.sum()
    assert W == pytest.approx(W_kron, rel=1e-10)  # same sums in another order
    W0 = zeno_W0(W, zeta, P)
    assert float(np.linalg.norm(s)) <= W0 * (1 + 1e-12)


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@given(adj=digraphs(2, 6, "rooted", weighted=True), seed=st.integers(0, 2**32 - 1))
def test_disagreement_gain_bounds_pairwise_differences(adj: np.ndarray, seed: int) -> None:
    """Corrected Theorem 3: ||xhat_j - xhat_i|| <= 2 ||s|| / sigma* (graphs with a spanning tree)."""
    rng = np.random.default_rng(seed)
    N, p = adj.shape[0], 2
    sig = disagreement_gain(adj)
    xh = rng.standard_normal((N, p))
    s = -(laplacian(adj) @ xh)
    worst = max(np.linalg.norm(xh[i] - xh[j]) for i in range(N) for j in range(N))
    assert worst <= 2 * np.linalg.norm(s) / sig * (1 + 1e-10)


def test_disagreement_gain_rejects_graph_without_spanning_tree() -> None:
    two_islands = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [0, 0, 0, 1], [0, 0, 1, 0]], dtype=float)
    with pytest.raises(ValueError, match="spanning tree"):
        disagreement_gain(two_islands)


# ---------------------------------------------------------------------------
# The Zeno bound (46)-(49)
# ---------------------------------------------------------------------------


def _auv_rule() -> DynamicTrigger:
    return DynamicTrigger(bhat_norm(P_AUV, B_AUV), pi=1.0, beta=0.6, nu=0.5, h0=1.0)


def _zeno_kwargs(**over: object) -> dict[str, object]:
    kw: dict[str, object] = dict(
        W_initial=10.0,
        zeta=left_null_vector(laplacian(A_STAR), "l2"),
        P=P_AUV,
        Gamma=np.eye(6),
        A=A_AUV,
        B=B_AUV,
        C=C_AUV,
        K=K_AUV,
        L_ob=LOB_AUV,
        adjacency=A_STAR,
        U=0.4,
        H=B_AUV,
    )
    kw.update(over)
    return kw


def test_zeno_bound_rejects_bad_input() -> None:
    rule = _auv_rule()
    with pytest.raises(ValueError, match="DynamicTrigger"):
        zeno_bound(StaticTrigger(1.0, 1.0, 1.0), **_zeno_kwargs())  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="form"):
        zeno_bound(rule, form="printed", **_zeno_kwargs())  # type: ignore[arg-type]
    rooted = A_STAR.copy()
    rooted[2, 3] = 0.0  # a34 = 0: agent 3 hears nobody, the graph is only rooted (notes, b)
    with pytest.raises(ValueError, match="strongly connected"):
        zeno_bound(rule, **_zeno_kwargs(adjacency=rooted))
    with pytest.raises(ValueError, match="left null vector"):
        zeno_bound(rule, **_zeno_kwargs(zeta=np.ones(6)))
    with pytest.raises(ValueError, match="positive"):
        zeno_bound(rule, **_zeno_kwargs(zeta=-left_null_vector(laplacian(A_STAR), "l2")))
    with pytest.raises(ValueError, match="positive definite"):
        zeno_bound(rule, **_zeno_kwargs(Gamma=-np.eye(6)))
    with pytest.raises(ValueError, match="W_initial"):
        zeno_bound(rule, **_zeno_kwargs(W_initial=float("nan")))
    with pytest.raises(ValueError, match="K"):
        zeno_bound(rule, **_zeno_kwargs(K=np.ones((2, 6))))


def test_zeno_bound_constants_follow_eq_46_to_49() -> None:
    """(46)-(49): W_0, X_0, the per-agent What_0 (paper and corrected) and the (49) amplitude."""
    rule = _auv_rule()
    zeta = left_null_vector(laplacian(A_STAR), "l2")
    Gamma = np.diag([2.0, 2.0, 2.0, 3.0, 3.0, 3.0])
    kw = _zeno_kwargs(Gamma=Gamma, zeta=zeta)
    zc = zeno_bound(rule, form="corrected", **kw)
    zp = zeno_bound(rule, form="paper", **kw)
    lam_P = float(np.linalg.eigvalsh(P_AUV)[0])
    W0 = math.sqrt(10.0 / (zeta.min() * lam_P))
    X0 = math.sqrt(10.0 / 2.0)
    assert zc.W0 == pytest.approx(W0, rel=1e-12) and zp.W0 == zc.W0
    assert zc.X0 == pytest.approx(X0, rel=1e-12)
    d = A_STAR.sum(axis=1)
    nBK = np.linalg.norm(B_AUV @ K_AUV, 2)
    nLC = np.linalg.norm(LOB_AUV @ C_AUV, 2)
    nL = np.linalg.norm(laplacian(A_STAR), 2)
    paper = W0 * (1.0 + nBK * d + nLC * nL * math.sqrt(6) / math.sqrt(2.0) + 0.4)  # ||A|| = 1
    sig = disagreement_gain(A_STAR)
    corrected = W0 + 2 * d * nBK * W0 + 2 * d * nLC * X0 + 2 * d * 0.4 * W0 / sig
    np.testing.assert_allclose(zp.What0, paper, rtol=1e-12)
    np.testing.assert_allclose(zc.What0, corrected, rtol=1e-12)
    amp = math.sqrt(1.0 * 1.0 / rule.bhat_norm) / corrected
    np.testing.assert_allclose(zc.amplitude, amp, rtol=1e-12)
    np.testing.assert_allclose(zc.rate, (0.6 + 0.5 * 1.0) / 2.0)
    np.testing.assert_allclose(zc(2.0), amp * math.exp(-0.55 * 2.0), rtol=1e-12)


def test_zeno_ratios_on_a_hand_made_event_sequence() -> None:
    """ratios() divides each inter-event time by the (49) bound at the interval's end."""
    zb = _hand_bound(rate=(0.5, 0.0))
    times = [np.array([0.0, 0.5, 2.0]), np.array([0.0, 0.1])]
    r = zb.ratios(times)
    np.testing.assert_allclose(r[0], [0.5 / (0.1 * math.exp(-0.25)), 1.5 / (0.1 * math.exp(-1.0))])
    np.testing.assert_allclose(r[1], [0.1 / 0.2])
    assert zb.min_ratio(times) == pytest.approx(0.5)
    masked = zb.ratios(times, exclude=[np.array([False, False, True]), np.array([False, True])])
    assert masked[0].size == 1 and masked[1].size == 0
    with pytest.raises(ValueError, match="non-decreasing"):
        zb.ratios([np.array([0.0, 1.0, 0.5]), np.array([0.0])])
    with pytest.raises(ValueError, match="agents"):
        zb.ratios([np.array([0.0])])
    with pytest.raises(ValueError, match="shape"):
        zb.ratios(times, exclude=[np.array([False]), np.array([False, True])])


def _cubic_drag(X: np.ndarray) -> np.ndarray:
    return -0.15 * X[..., 3:6] ** 3


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@settings(max_examples=_SIM_EXAMPLES)
@given(adj=digraphs(2, 6, "strongly_connected"), seed=st.integers(0, 2**32 - 1))
def test_corrected_What0_bounds_the_rate_of_s(adj: np.ndarray, seed: int) -> None:
    """Corrected (47): ||s_i'|| <= What_0,i whenever ||s||, ||s(t_k)|| <= W_0, ||x~|| <= X_0, U holds."""
    rng = np.random.default_rng(seed)
    N, p = adj.shape[0], 6
    L = laplacian(adj)
    zeta = left_null_vector(L, "l2")
    Gamma = _random_spd(rng, p)
    rule = _auv_rule()
    x = rng.uniform(-1, 1, (N, p))
    xh = rng.uniform(-1, 1, (N, p))
    xh_old = rng.uniform(-1, 1, (N, p))  # observer states at the agents' last events
    h = rng.uniform(0.1, 1.0, N)
    S_held = -(L @ xh_old)
    # W_initial: an upper bound of W at both the current and the sampled states
    W = max(
        lyapunov_value(x, xh, h, adj, P_AUV, Gamma, zeta),
        lyapunov_value(x - xh + xh_old, xh_old, h, adj, P_AUV, Gamma, zeta),
    )
    vmax = float(np.abs(xh[:, 3:6]).max())
    U = 3 * 0.15 * vmax**2  # slope bound of -k v^3 on |v| <= vmax (Assumption 3)
    zb = zeno_bound(
        rule,
        form="corrected",
        **_zeno_kwargs(W_initial=W, zeta=zeta, Gamma=Gamma, adjacency=adj, U=U),
    )
    # s_i' from the closed loop (10)-(11), term by term as in Theorem 3
    u = S_held @ K_AUV.T
    xt = x - xh
    xh_dot = xh @ A_AUV.T + _cubic_drag(xh) @ B_AUV.T + u @ B_AUV.T + (xt @ C_AUV.T) @ LOB_AUV.T
    s_dot = -(L @ xh_dot)
    rate = np.linalg.norm(s_dot, axis=1)
    assert np.all(rate <= zb.What0 * (1 + 1e-12))


# ---------------------------------------------------------------------------
# Input checks of B-hat, W_0, the Lyapunov function and sigma*: messages and boundaries
# ---------------------------------------------------------------------------


def _starts(message: str) -> str:
    """A regex matching ``message`` literally at the start of the error text."""
    return "^" + re.escape(message)


def test_bhat_norm_input_checks_name_the_argument() -> None:
    with pytest.raises(ValueError, match=_starts("P must be square, got shape (2, 3)")):
        bhat_norm(np.ones((2, 3)), np.ones((2, 1)))
    with pytest.raises(ValueError, match=_starts("B must have 2 rows, got shape (3, 1)")):
        bhat_norm(np.eye(2), np.ones((3, 1)))
    with pytest.raises(ValueError, match=_starts("mu must be > 0, got 0.0")):
        bhat_norm_from_gain(np.ones((1, 2)), 0.0)
    with pytest.raises(ValueError, match=_starts("K must be a 2-D matrix")):
        bhat_norm_from_gain(np.ones(2), 1.0)
    # by hand: B^T P = [3, 4] has 2-norm 5, so ||Bhat|| = 25; ||K|| = 5, mu = 2: 25 / 4
    assert bhat_norm(np.diag([3.0, 4.0]), np.ones((2, 1))) == pytest.approx(25.0, rel=1e-14)
    assert bhat_norm_from_gain(np.array([[3.0, 4.0]]), 2.0) == pytest.approx(6.25, rel=1e-14)


def test_zeno_W0_by_hand_and_input_checks() -> None:
    """(46) W_0 = sqrt(W(0) / (zeta_m lambda_min(P))): sqrt(8 / (0.5 * 0.5)) = sqrt(32)."""
    P = np.diag([0.5, 9.0])  # lambda_min = 0.5 < 1 is positive definite
    assert zeno_W0(8.0, [0.5, 2.0], P) == pytest.approx(math.sqrt(32.0), rel=1e-14)
    with pytest.raises(ValueError, match=_starts("W_initial must be > 0, got 0.0")):
        zeno_W0(0.0, [0.5, 2.0], P)
    with pytest.raises(ValueError, match=_starts("zeta must be a 1-D vector")):
        zeno_W0(8.0, [[0.5, 2.0]], P)
    with pytest.raises(
        ValueError, match=_starts("zeta must be entrywise positive, got [0.0, 2.0]") + "$"
    ):
        zeno_W0(8.0, [0.0, 2.0], P)
    with pytest.raises(ValueError, match=_starts("P must be square")):
        zeno_W0(8.0, [0.5, 2.0], np.ones((2, 3)))
    # the smallest eigenvalue decides, also when the others are positive
    with pytest.raises(
        ValueError, match=_starts("P must be positive definite, smallest eigenvalue -1") + "$"
    ):
        zeno_W0(8.0, [0.5, 2.0], np.diag([-1.0, 2.0]))
    with pytest.raises(
        ValueError, match=_starts("P must be positive definite, smallest eigenvalue 0") + "$"
    ):
        zeno_W0(8.0, [0.5, 2.0], np.diag([0.0, 2.0]))  # semidefinite is not enough


@pytest.mark.parametrize("scale", [1.0, 10.0])
def test_symmetry_check_of_P_is_relative_to_its_largest_entry(scale: float) -> None:
    """P is symmetric within 1e-12 * max(1, max|P_ij|): accepted at half that, refused at 1.5x."""
    tol = 1e-12 * max(1.0, scale)

    def P(asym: float) -> np.ndarray:
        return scale * np.array([[1.0, 0.5], [0.5, 1.0]]) + np.array([[0.0, asym], [0.0, 0.0]])

    zeno_W0(1.0, [1.0, 1.0], P(0.5 * tol))  # within round-off of symmetric: accepted
    with pytest.raises(ValueError, match=_starts("P must be symmetric") + "$"):
        zeno_W0(1.0, [1.0, 1.0], P(1.5 * tol))


def test_lyapunov_value_by_hand() -> None:
    """W = x~^T (I (x) Gamma) x~ + s^T (Upsilon (x) P) s + sum h on a 2-agent, 1-state case.

    a_12 = 2, a_21 = 1: L = [[2, -2], [-1, 1]]; xhat = [0, 1]: s = -L xhat = [2, -1];
    x~ = [1, 1], Gamma = 3: V_o = 6; zeta = [0.25, 0.75], P = 2: V_s = 0.25*2*4 + 0.75*2*1 = 3.5;
    h = [0.1, 0.2]: W = 9.8.
    """
    adj = np.array([[0.0, 2.0], [1.0, 0.0]])
    W = lyapunov_value(
        [[1.0], [2.0]], [[0.0], [1.0]], [0.1, 0.2], adj, [[2.0]], [[3.0]], [0.25, 0.75]
    )
    assert W == pytest.approx(9.8, rel=1e-14)
    # a sparse adjacency gives the same value
    W_sparse = lyapunov_value(
        [[1.0], [2.0]],
        [[0.0], [1.0]],
        [0.1, 0.2],
        sparse.csr_matrix(adj),
        [[2.0]],
        [[3.0]],
        [0.25, 0.75],
    )
    assert W_sparse == pytest.approx(9.8, rel=1e-14)


@pytest.mark.parametrize(
    ("over", "message"),
    [
        ({"x": np.ones(4)}, "x must be a 2-D matrix, got an array of shape (4,)"),
        ({"xhat": np.ones((3, 2))}, "xhat must have 4 rows, got shape (3, 2)"),
        ({"xhat": np.ones((4, 3))}, "xhat must have 2 columns, got shape (4, 3)"),
        ({"h": np.ones(3)}, "h must have length 4, got length 3"),
        ({"adjacency": np.ones((3, 3)) - np.eye(3)}, "adjacency is 3x3 but x has 4 agents"),
        ({"P": np.eye(3)}, "P must be 2x2, got shape (3, 3)"),
        ({"Gamma": np.eye(3)}, "Gamma must be 2x2, got shape (3, 3)"),
        ({"zeta": np.ones(3)}, "zeta must have length 4, got length 3"),
    ],
)
def test_lyapunov_value_input_checks_name_the_argument(
    over: dict[str, object], message: str
) -> None:
    ring = np.roll(np.eye(4), 1, axis=1)
    kw: dict[str, object] = dict(
        x=np.ones((4, 2)),
        xhat=np.zeros((4, 2)),
        h=np.ones(4),
        adjacency=ring,
        P=np.eye(2),
        Gamma=np.eye(2),
        zeta=np.ones(4),
    )
    kw.update(over)
    with pytest.raises(ValueError, match=_starts(message) + "$"):
        lyapunov_value(**kw)  # type: ignore[arg-type]


def test_disagreement_gain_needs_two_agents() -> None:
    with pytest.raises(ValueError, match=_starts("the network needs at least 2 agents") + "$"):
        disagreement_gain(np.zeros((1, 1)))
    # two agents, agent 1 hears agent 2 with weight w: L = [[w, -w], [0, 0]], Q = [1, -1]/sqrt(2),
    # so sigma* = ||L Q|| = sqrt(2) w; computed without any warning (e.g. a numpy deprecation,
    # which a later numpy turns into an error)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sig = disagreement_gain(np.array([[0.0, 0.5], [0.0, 0.0]]))
    assert sig == pytest.approx(math.sqrt(2) * 0.5, rel=1e-14)


def test_disagreement_gain_rank_floor_boundary() -> None:
    """sigma* is refused as zero below 1e3 N eps max(1, ||L||): accepted at 1.5x, refused at 0.5x.

    The 2-agent graph of the previous test has sigma* = sqrt(2) w and ||L|| = sqrt(2) w < 1, so
    the floor is 2e3 eps; w is chosen to put sigma* at a given multiple of it.
    """
    floor = 1e3 * 2 * np.finfo(float).eps
    # 1.5x / 0.5x, and a tight pair 1.0005x / 0.9995x (sigma* is exact to ~1e-15 relative here)
    for factor in (1.5, 0.5, 1.0005, 0.9995):
        w = factor * floor / math.sqrt(2)
        adj = np.array([[0.0, w], [0.0, 0.0]])
        if factor > 1:
            # the 2x1 product L Q is formed to round-off, so sigma* = sqrt(2) w to ~1e-15
            assert disagreement_gain(adj) == pytest.approx(factor * floor, rel=1e-12)
        else:
            with pytest.raises(
                ValueError,
                match=_starts("the graph has no spanning tree (L has rank < N - 1): sigma* = 0"),
            ):
                disagreement_gain(adj)


def test_disagreement_gain_floor_scales_with_the_spectral_norm_of_L() -> None:
    """With ||L||_2 = 20 the floor is 1e3 N eps * 20 (the spectral norm, not the Frobenius norm).

    Two pairs 1 <-> 2 and 3 <-> 4 with weight 10 (||L||_2 = 20, ||L||_F = 20 sqrt(2)) joined by
    agent 3 hearing agent 1 with a tiny weight w: sigma* is proportional to w for small w (the
    slope is measured at w = 1e-6, where the O(w^2) correction is ~1e-7 relative).
    """

    def graph(w: float) -> np.ndarray:
        adj = np.zeros((4, 4))
        adj[0, 1] = adj[1, 0] = adj[2, 3] = adj[3, 2] = 10.0
        adj[2, 0] = w
        return adj

    slope = disagreement_gain(graph(1e-6)) / 1e-6
    floor = 1e3 * 4 * np.finfo(float).eps * 20.0
    assert float(np.linalg.norm(laplacian(graph(0.0)), 2)) == pytest.approx(20.0, rel=1e-12)
    # 1.2x the floor: accepted (the Frobenius floor would be 1.41x and refuse it)
    assert disagreement_gain(graph(1.2 * floor / slope)) == pytest.approx(1.2 * floor, rel=1e-3)
    with pytest.raises(ValueError, match="no spanning tree"):
        disagreement_gain(graph(0.8 * floor / slope))


# ---------------------------------------------------------------------------
# zeno_bound: input checks, defaults, the zeta residual boundary
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("over", "message"),
    [
        ({"A": np.ones((6, 5))}, "A must be square, got shape (6, 5)"),
        ({"B": np.ones((5, 3))}, "B must have 6 rows, got shape (5, 3)"),
        ({"C": np.ones((3, 5))}, "C must have 6 columns, got shape (3, 5)"),
        ({"K": np.ones((2, 6))}, "K must have 3 rows, got shape (2, 6)"),
        ({"K": np.ones((3, 5))}, "K must have 6 columns, got shape (3, 5)"),
        ({"L_ob": np.ones((5, 3))}, "L_ob must have 6 rows, got shape (5, 3)"),
        ({"L_ob": np.ones((6, 2))}, "L_ob must have 3 columns, got shape (6, 2)"),
        ({"H": np.ones((5, 3))}, "H must have 6 rows, got shape (5, 3)"),
        ({"P": np.eye(5)}, "P must be 6x6, got shape (5, 5)"),
        ({"Gamma": np.eye(5)}, "Gamma must be 6x6, got shape (5, 5)"),
        (
            {"Gamma": np.diag([1.0, 1, 1, 1, 1, -2])},
            "Gamma must be positive definite, smallest eigenvalue -2",
        ),
        ({"Gamma": np.eye(6) + np.triu(np.ones((6, 6)), 1)}, "Gamma must be symmetric"),
        ({"U": -0.5}, "U must be >= 0, got -0.5"),
        ({"W_initial": 0.0}, "W_initial must be > 0, got 0.0"),
        ({"zeta": np.ones(5)}, "zeta must have length 6, got length 5"),
        (
            {"zeta": np.array([1.0, 1, 1, 1, 1, 0])},
            "zeta must be entrywise positive (Lemma 1 needs a strongly connected graph), got [1.0, 1.0, 1.0, 1.0, 1.0, 0.0]",
        ),
    ],
)
def test_zeno_bound_input_checks_name_the_argument(over: dict[str, object], message: str) -> None:
    with pytest.raises(ValueError, match=_starts(message) + "$"):
        zeno_bound(_auv_rule(), **_zeno_kwargs(**over))


def test_zeno_bound_refusals_state_the_reason() -> None:
    rule = _auv_rule()
    with pytest.raises(
        ValueError,
        match=_starts("the Zeno bound (49) is for DynamicTrigger, got StaticTrigger") + "$",
    ):
        zeno_bound(StaticTrigger(1.0, 1.0, 1.0), **_zeno_kwargs())  # type: ignore[arg-type]
    with pytest.raises(
        ValueError, match=_starts("form must be 'paper' or 'corrected', got 'printed'") + "$"
    ):
        zeno_bound(rule, form="printed", **_zeno_kwargs())  # type: ignore[arg-type]
    rooted = A_STAR.copy()
    rooted[2, 3] = 0.0
    msg = "the graph is not strongly connected (Assumption 2 of Arsal et al. (2024))"
    with pytest.raises(ValueError, match=_starts(msg) + "$"):
        zeno_bound(rule, **_zeno_kwargs(adjacency=rooted))


def test_zeno_bound_defaults_and_the_nonlinearity_gain() -> None:
    """form defaults to "corrected" and H to B; U = 0 is allowed; H enters the corrected What_0 as ||H||."""
    rule = _auv_rule()
    default = zeno_bound(rule, **_zeno_kwargs(H=None))
    assert default.form == "corrected"
    corrected = zeno_bound(rule, form="corrected", **_zeno_kwargs())
    np.testing.assert_allclose(default.What0, corrected.What0, rtol=1e-15)
    assert zeno_bound(rule, form="paper", **_zeno_kwargs()).form == "paper"
    # the corrected What_0 is affine in ||H|| U with slope 2 d_i W_0 / sigma*: doubling H (||2B|| = 2)
    sig = disagreement_gain(A_STAR)
    d = A_STAR.sum(axis=1)
    doubled = zeno_bound(rule, **_zeno_kwargs(H=2 * B_AUV))
    np.testing.assert_allclose(
        doubled.What0 - corrected.What0, 2 * d * 1.0 * 0.4 * corrected.W0 / sig, rtol=1e-10
    )
    no_slope = zeno_bound(rule, **_zeno_kwargs(U=0.0))
    np.testing.assert_allclose(
        corrected.What0 - no_slope.What0, 2 * d * 0.4 * corrected.W0 / sig, rtol=1e-10
    )
    # (49): the amplitude is sqrt(pi_i h_i(0) / ||Bhat||) / What_0,i: h_i(0) = 4 doubles it, and
    # per-agent h_i(0) = [1, 4, 9, ...] scales agent i by sqrt(h_i(0))
    h0 = np.array([1.0, 4.0, 9.0, 16.0, 25.0, 36.0])
    per_agent = zeno_bound(
        DynamicTrigger(rule.bhat_norm, pi=1.0, beta=0.6, nu=0.5, h0=h0), **_zeno_kwargs()
    )
    np.testing.assert_allclose(per_agent.amplitude, np.sqrt(h0) * corrected.amplitude, rtol=1e-14)
    np.testing.assert_allclose(
        per_agent.What0, corrected.What0, rtol=1e-15
    )  # What_0 does not depend on h0
    # shapes: one value per agent, the bound at one time is a vector of N, at T times (T, N)
    assert corrected.What0.shape == corrected.amplitude.shape == corrected.rate.shape == (6,)
    assert corrected(1.0).shape == (6,)
    assert corrected(np.array([0.0, 1.0, 2.0])).shape == (3, 6)
    np.testing.assert_allclose(corrected(0.5, agent=2), corrected(0.5)[2], rtol=1e-15)


@pytest.mark.parametrize("weight", [1.0, 0.1])  # ||L||_2 = 5.08 and 0.508 (below the floor 1)
def test_zeta_residual_boundary(weight: float) -> None:
    """zeta^T L = 0 is checked to 1e-8 ||zeta|| max(||L||_2, 1): accepted at 0.8x, refused at 1.2x.

    zeta = zeta_0 + t v moves the residual linearly (zeta_0^T L ~ 1e-16); t is chosen to put
    ||zeta^T L|| at the wanted multiple of the tolerance.  (||L||_F = 1.36 ||L||_2 here, so a
    Frobenius scale would accept the 1.2x case.)
    """
    adj = weight * A_STAR
    L = laplacian(adj)
    z0 = left_null_vector(L, "l2")
    v = np.array([1.0, -1.0, 0.5, 0.0, 0.0, 0.0])
    scale = max(float(np.linalg.norm(L, 2)), 1.0)  # ||zeta|| = 1 to ~1e-8
    rule = _auv_rule()
    for factor in (0.8, 1.2):
        t = factor * 1e-8 * scale / float(np.linalg.norm(v @ L))
        zeta = z0 + t * v
        kw = _zeno_kwargs(adjacency=adj, zeta=zeta)
        if factor < 1:
            zeno_bound(rule, **kw)
        else:
            msg = r"^zeta is not a left null vector of the Laplacian: \|\|zeta\^T L\|\| = \S+ \(relative 1\.2e-08\)$"
            with pytest.raises(ValueError, match=msg):
                zeno_bound(rule, **kw)


# ---------------------------------------------------------------------------
# ZenoBound: evaluation, ratios and their masks
# ---------------------------------------------------------------------------


def _hand_bound(rate: tuple[float, float] = (0.5, 0.25)) -> ZenoBound:
    """A two-agent corrected bound with amplitudes 0.1, 0.2 and the given decay rates."""
    return ZenoBound(
        form="corrected",
        W0=1.0,
        X0=1.0,
        What0=np.ones(2),
        amplitude=np.array([0.1, 0.2]),
        rate=np.array(rate),
    )


def test_zeno_bound_evaluation_by_hand() -> None:
    """bound(t) = amplitude_i exp(-rate_i t): [0.1 e^-1, 0.2 e^-0.5] at t = 2."""
    zb = _hand_bound()
    at2 = np.array([0.1 * math.exp(-1.0), 0.2 * math.exp(-0.5)])
    np.testing.assert_allclose(zb(2.0), at2, rtol=1e-15)
    np.testing.assert_allclose(zb([0.0, 2.0]), [[0.1, 0.2], at2], rtol=1e-15)
    assert zb(2.0, agent=1) == pytest.approx(at2[1], rel=1e-15)
    np.testing.assert_allclose(zb([0.0, 2.0], agent=0), [0.1, at2[0]], rtol=1e-15)


def test_zeno_ratios_accept_repeated_times_and_integer_masks() -> None:
    """Equal consecutive event times (tau = 0) are allowed; a 0/1 mask works like a boolean one."""
    zb = _hand_bound()
    times = [np.array([0.0, 1.0, 1.0, 3.0]), np.array([0.0, 2.0])]
    r = zb.ratios(times)
    # agent 0: tau = [1, 0, 2] over 0.1 exp(-0.5 t) at t = [1, 1, 3]
    np.testing.assert_allclose(
        r[0], [1.0 / (0.1 * math.exp(-0.5)), 0.0, 2.0 / (0.1 * math.exp(-1.5))], rtol=1e-14
    )
    np.testing.assert_allclose(r[1], [2.0 / (0.2 * math.exp(-0.5))], rtol=1e-14)
    assert zb.min_ratio(times) == 0.0
    masked = zb.ratios(
        times, exclude=[[0, 0, 1, 0], [0, 0]]
    )  # drop the interval ending at t = 1 (2nd)
    np.testing.assert_allclose(masked[0], r[0][[0, 2]], rtol=1e-15)
    np.testing.assert_allclose(masked[1], r[1], rtol=1e-15)
    # min_ratio honours the mask: without the zero-length interval the smallest ratio is agent 0's first
    assert zb.min_ratio(times, exclude=[[0, 0, 1, 0], [0, 0]]) == pytest.approx(
        min(r[0][0], r[0][2], r[1][0]), rel=1e-14
    )
    assert zb.min_ratio([np.array([0.0]), np.array([])]) == math.inf  # no interval at all


def test_zeno_ratios_errors_name_the_agent() -> None:
    zb = _hand_bound()
    with pytest.raises(
        ValueError, match=_starts("event_times has 1 agents, the bound has 2") + "$"
    ):
        zb.ratios([np.array([0.0])])
    with pytest.raises(ValueError, match=_starts("event_times[1] must be non-decreasing") + "$"):
        zb.ratios([np.array([0.0, 1.0]), np.array([0.0, 2.0, 1.0])])
    with pytest.raises(ValueError, match=_starts("event_times[1] must be a 1-D vector")):
        zb.ratios([np.array([0.0, 1.0]), np.zeros((2, 2))])
    with pytest.raises(
        ValueError, match=_starts("exclude[0] must have the shape of event_times[0]") + "$"
    ):
        zb.ratios([np.array([0.0, 1.0]), np.array([0.0])], exclude=[[False], [False]])
