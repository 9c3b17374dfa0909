"""The batched, event-local event-triggered simulator (consensus_verify.sim.batched).

* A network gives the same events alone and inside any batch (hypothesis: random
  digraphs, trigger parameters and initial states; event times to 1e-12 s -- in
  fact bitwise, every row is computed the same way whatever the batch).
* The event-local engine agrees with the solve_ivp reference and with the
  global-restart fast path to the integration error (same event sequence).
* The compiled kernel (numba) and the pure-numpy path give the same events
  (times within 1e-10 s: round-off amplified over hundreds of events; observed ~1e-13).
* The vectorised root isolation finds the same earliest root as the recursive
  Bernstein search, also for a tangency and for two close roots.

Plant: the six-AUV example of Arsal et al. (2024), Sec. 4 (tests/auv_example.py)
and its one-axis version for the property test.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from auv_example import A_AUV, A_STAR, B_AUV, C_AUV, H_AUV, K_AUV, K_DRAG, LOB_AUV, MU_AUV
from hypothesis import given
from hypothesis import strategies as st

from consensus_verify.sim.batched import _NSUB, _vector_roots, simulate_batch
from consensus_verify.sim.event_triggered import (
    EventTriggeredNetwork,
    _earliest_root,
    simulate,
    simulate_reference,
)
from consensus_verify.triggering import (
    DynamicTrigger,
    PeriodicSampler,
    StaticTrigger,
    bhat_norm_from_gain,
)

# one axis of the AUV: position/velocity, the printed gains (x-y couplings dropped)
A1 = np.array([[0.0, 1.0], [0.0, 0.0]])
B1 = np.array([[0.0], [1.0]])
C1 = np.array([[1.0, 0.0]])
K1 = np.array([[0.21, 0.491]])
L1 = np.array([[0.9631], [1.3280]])
BN1 = bhat_norm_from_gain(K1, MU_AUV)
#: batched vs alone: the same arithmetic row by row (the issue's 1e-12 s; observed 0)
SAME_TOL = 1e-12


def drag(X: np.ndarray) -> np.ndarray:
    """phi(x) = -k v^3 on the velocities (Arsal et al. (2024), Sec. 4)."""
    v = X[:, 3:6]
    return -K_DRAG * v * v * v


def _rule(pi: float, beta: float, nu: float, h0: float, bn: float = BN1) -> DynamicTrigger:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the decay condition is irrelevant to the simulator
        return DynamicTrigger(bn, pi=pi, beta=beta, nu=nu, h0=h0)


@st.composite
def batches(draw: st.DrawFn) -> tuple[list[EventTriggeredNetwork], list[DynamicTrigger], np.ndarray, np.ndarray]:
    n = draw(st.integers(3, 5))
    bsz = draw(st.integers(2, 4))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    nets, rules = [], []
    for _ in range(bsz):
        adj = np.zeros((n, n))
        for i in range(n):  # a directed cycle (strongly connected) plus random weighted edges
            adj[(i + 1) % n, i] = rng.uniform(0.5, 1.5)
        extra = rng.random((n, n)) < 0.3
        np.fill_diagonal(extra, False)
        adj[extra] = rng.uniform(0.2, 1.0, extra.sum())
        nets.append(EventTriggeredNetwork(A1, B1, C1, K1, L1, adj))
        rules.append(_rule(rng.uniform(0.5, 2.0), rng.uniform(0.3, 1.0), rng.uniform(0.2, 0.8),
                           rng.uniform(0.5, 2.0)))
    x0 = np.concatenate([rng.uniform(-3, 3, (bsz, n, 1)), rng.uniform(-0.5, 0.5, (bsz, n, 1))], axis=2)
    xh0 = np.concatenate([x0[:, :, :1], np.zeros((bsz, n, 1))], axis=2)
    return nets, rules, x0, xh0


@pytest.mark.parametrize("kernel", ["numpy", "numba"])
@given(data=batches())
def test_batched_and_single_network_give_the_same_events(
    kernel: str, data: tuple[list[EventTriggeredNetwork], list[DynamicTrigger], np.ndarray, np.ndarray],
) -> None:
    nets, rules, x0, xh0 = data
    batch = simulate_batch(nets, rules, x0, xh0, 1.0, n_eval=11, kernel=kernel)
    for b, net in enumerate(nets):
        alone = simulate_batch([net], [rules[b]], x0[b], xh0[b], 1.0, n_eval=11, kernel=kernel)[0]
        assert np.array_equal(alone.event_agent, batch[b].event_agent)
        assert np.array_equal(alone.event_cause, batch[b].event_cause)
        assert np.abs(alone.event_time - batch[b].event_time).max() <= SAME_TOL
        assert np.abs(alone.x - batch[b].x).max() <= SAME_TOL


def _auv_net(**kw: object) -> EventTriggeredNetwork:
    return EventTriggeredNetwork(A_AUV, B_AUV, C_AUV, K_AUV, LOB_AUV, A_STAR, H=H_AUV, phi=drag, **kw)  # type: ignore[arg-type]


def _auv_init() -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(1882)
    x0 = np.hstack([rng.uniform(-3, 3, (6, 3)), rng.uniform(-0.5, 0.5, (6, 3))])
    return x0, np.hstack([x0[:, :3], np.zeros((6, 3))])


def _max_event_gap(a: object, b: object) -> float:
    ta, tb = a.event_time, b.event_time  # type: ignore[attr-defined]
    assert ta.size == tb.size, f"{ta.size} vs {tb.size} events"
    assert np.array_equal(a.event_agent, b.event_agent)  # type: ignore[attr-defined]
    return float(np.abs(ta - tb).max())


#: local engine vs the reference at dt = 2 ms: RK4's O(dt^4) error in the event times
#: (the global engine reaches ~5e-9 s on this example; the local one 1e-10 s over 1.5 s)
REF_TOL = 1e-8


def test_local_engine_matches_the_reference_and_the_global_engine() -> None:
    x0, xh0 = _auv_init()
    rule = _rule(1.0, 0.6, 0.5, 1.0, bhat_norm_from_gain(K_AUV, MU_AUV))
    net = _auv_net()
    ref = simulate_reference(net, rule, x0, xh0, 1.5, n_eval=31)
    loc = simulate(net, rule, x0, xh0, 1.5, dt=2e-3, n_eval=31, engine="local")
    glob = simulate(net, rule, x0, xh0, 1.5, dt=2e-3, n_eval=31)
    assert loc.method == "rk4-local-batch"
    assert _max_event_gap(loc, ref) <= REF_TOL
    assert _max_event_gap(loc, glob) <= REF_TOL
    # trajectories, inputs, internal variables and trigger functions on the grid
    assert np.abs(loc.x - ref.x).max() <= 1e-7
    assert np.abs(loc.h - ref.h).max() <= 1e-7
    assert np.abs(loc.u - ref.u).max() <= 1e-7
    assert np.abs(loc.g - glob.g).max() <= 1e-6
    # every trigger event sits on g = 0 (the located root; g is O(xtol * |g'|) there)
    trig = loc.event_cause == 1
    assert np.abs(loc.event_g[trig]).max() <= 1e-6


def test_local_engine_with_link_failures_and_a_static_rule() -> None:
    x0, xh0 = _auv_init()
    bn = bhat_norm_from_gain(K_AUV, MU_AUV)
    net = _auv_net(link_failures=[(0.3, 0.7, [(1, 0), (5, 0)]), (0.5, 0.9, [(0, 5)])])
    for rule in (_rule(1.0, 0.6, 0.5, 1.0, bn), StaticTrigger(bn, pi=1.0, h0=0.05)):
        ref = simulate_reference(net, rule, x0, xh0, 1.0, n_eval=21, max_step=2e-3)
        loc = simulate(net, rule, x0, xh0, 1.0, dt=2e-3, n_eval=21, engine="local")
        assert _max_event_gap(loc, ref) <= REF_TOL
        assert np.array_equal(loc.stop_times, ref.stop_times)
        assert np.array_equal(loc.event_cause, ref.event_cause)


#: numba vs numpy: the same algorithm with another order of the floating-point operations
KERNEL_TOL = 1e-10


def test_compiled_kernel_matches_the_numpy_path() -> None:
    from consensus_verify.nonlinear import CubicDrag

    x0, xh0 = _auv_init()
    cubic = CubicDrag(K_DRAG, 10.0, state_dim=6, indices=(3, 4, 5))
    failures = [(0.3, 0.7, [(1, 0), (5, 0)]), (0.5, 0.9, [(0, 5)])]
    nets = [
        EventTriggeredNetwork(A_AUV, B_AUV, C_AUV, K_AUV, LOB_AUV, A_STAR, H=H_AUV, phi=cubic),
        EventTriggeredNetwork(A_AUV, B_AUV, C_AUV, K_AUV, LOB_AUV, A_STAR, H=H_AUV, phi=cubic,
                              link_failures=failures),
    ]
    bn = bhat_norm_from_gain(K_AUV, MU_AUV)
    rules = [_rule(1.0, 0.6, 0.5, 1.0, bn), _rule(1.5, 0.4, 0.3, 0.7, bn)]
    x0s, xh0s = np.stack([x0, 0.5 * x0]), np.stack([xh0, 0.5 * xh0])
    fast = simulate_batch(nets, rules, x0s, xh0s, 1.5, n_eval=31, kernel="numba")
    slow = simulate_batch(nets, rules, x0s, xh0s, 1.5, n_eval=31, kernel="numpy")
    for f, s in zip(fast, slow, strict=True):
        assert f.method == "rk4-local-numba" and s.method == "rk4-local-batch"
        assert _max_event_gap(f, s) <= KERNEL_TOL
        assert np.array_equal(f.event_cause, s.event_cause)
        assert np.array_equal(f.stop_times, s.stop_times)
        for name in ("x", "xhat", "u", "h", "g"):
            assert np.abs(getattr(f, name) - getattr(s, name)).max() <= 1e-9, name
    # the CubicDrag and the plain function give the same closed loop (numpy path both)
    plain = simulate_batch([_auv_net()], rules[0], x0, xh0, 1.5, n_eval=31)[0]
    assert plain.method == "rk4-local-batch"  # a Python phi cannot go to the kernel
    assert _max_event_gap(plain, fast[0]) <= KERNEL_TOL
    with pytest.raises(ValueError, match="kernel='numba' needs"):
        simulate_batch([_auv_net()], rules[0], x0, xh0, 0.1, kernel="numba")
    with pytest.raises(ValueError, match="kernel must be"):
        simulate_batch([_auv_net()], rules[0], x0, xh0, 0.1, kernel="C")


def test_vector_roots_agree_with_the_recursive_search() -> None:
    rng = np.random.default_rng(5)
    bern = rng.uniform(-1, 0.3, (400, 7))
    bern[:, 0] = -rng.uniform(0.01, 1, 400)  # g < 0 at the start of the segment
    tol = np.full(400, 1e-12)
    got = _vector_roots(bern, tol)
    for k in range(400):
        want = _earliest_root(bern[k].tolist(), 1e-12)
        if want is None:
            assert np.isnan(got[k])
        else:
            assert abs(got[k] - want) <= 2e-12
    # a tangency and two roots inside one of the 16 sub-intervals go to the recursive search
    r0 = 0.3 + 0.2 / _NSUB
    tangent = -(np.poly1d([1.0, -r0]) ** 2)  # -(x - r0)^2 <= 0, touching 0 at r0
    twin = np.poly1d([1.0, -0.30]) * np.poly1d([1.0, -0.301]) * -1.0  # > 0 between the roots
    from consensus_verify.sim.event_triggered import _BERN_TO_POW

    to_bern = np.linalg.inv(_BERN_TO_POW)
    for poly, expect in ((tangent - 1e-30, r0), (twin, 0.30)):
        pw = np.zeros(7)
        pw[: poly.order + 1] = poly.coeffs[::-1]
        b = to_bern @ pw
        got1 = _vector_roots(b[None, :], np.array([1e-12]))[0]
        want1 = _earliest_root(b.tolist(), 1e-12)
        assert want1 is not None and abs(got1 - want1) <= 1e-9 and abs(got1 - expect) <= 1e-6
    # just past the boundary: a polynomial below zero everywhere has no root
    assert np.isnan(_vector_roots((to_bern @ np.r_[-1e-9, np.zeros(6)])[None], np.array([1e-12]))[0])


def test_bad_batches_are_refused() -> None:
    x0, xh0 = _auv_init()
    rule = _rule(1.0, 0.6, 0.5, 1.0, bhat_norm_from_gain(K_AUV, MU_AUV))
    net = _auv_net()
    with pytest.raises(ValueError, match="at least one network"):
        simulate_batch([], rule, x0, xh0, 1.0)
    other = EventTriggeredNetwork(A_AUV, B_AUV, C_AUV, 2 * K_AUV, LOB_AUV, A_STAR, H=H_AUV, phi=drag)
    with pytest.raises(ValueError, match="another plant"):
        simulate_batch([net, other], rule, x0, xh0, 1.0)
    small = EventTriggeredNetwork(A_AUV, B_AUV, C_AUV, K_AUV, LOB_AUV, A_STAR[:5, :5], H=H_AUV, phi=drag)
    with pytest.raises(ValueError, match="agents"):
        simulate_batch([net, small], rule, x0, xh0, 1.0)
    with pytest.raises(ValueError, match="rules"):
        simulate_batch([net, net], [rule] * 3, x0, xh0, 1.0)
    with pytest.raises(ValueError, match="periodic"):
        simulate_batch([net], PeriodicSampler(0.1), x0, xh0, 1.0)
    with pytest.raises(ValueError, match="shape"):
        simulate_batch([net, net], rule, np.zeros((3, 6, 6)), np.zeros((3, 6, 6)), 1.0)
    with pytest.raises(ValueError, match="engine"):
        simulate(net, rule, x0, xh0, 1.0, engine="fast")
    with pytest.raises(ValueError, match="engine='global'"):
        simulate(net, PeriodicSampler(0.1), x0, xh0, 1.0, engine="local")


@pytest.mark.parametrize("kernel", ["numpy", "numba"])
def test_max_events_is_per_network_and_exact_at_its_boundary(kernel: str) -> None:
    from consensus_verify.sim.event_triggered import TooManyEventsError

    x0, xh0 = _auv_init()
    rule = _rule(1.0, 0.6, 0.5, 1.0, bhat_norm_from_gain(K_AUV, MU_AUV))
    net = EventTriggeredNetwork(A_AUV, B_AUV, C_AUV, K_AUV, LOB_AUV, A_STAR)  # linear: both kernels
    full = simulate_batch([net, net], rule, np.stack([x0, x0]), np.stack([xh0, xh0]), 0.5, kernel=kernel)
    count = int(full[0].event_time.size)  # initial events included
    ok = simulate_batch([net, net], rule, np.stack([x0, x0]), np.stack([xh0, xh0]), 0.5, kernel=kernel,
                        max_events=count)
    assert ok[1].event_time.size == count  # the bound is per network, not for the batch
    with pytest.raises(TooManyEventsError, match="max_events"):
        simulate_batch([net, net], rule, np.stack([x0, x0]), np.stack([xh0, xh0]), 0.5, kernel=kernel,
                       max_events=count - 1)
