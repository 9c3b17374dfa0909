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

import time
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
def batches(
    draw: st.DrawFn,
) -> tuple[list[EventTriggeredNetwork], list[DynamicTrigger], np.ndarray, np.ndarray]:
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
        rules.append(
            _rule(
                rng.uniform(0.5, 2.0),
                rng.uniform(0.3, 1.0),
                rng.uniform(0.2, 0.8),
                rng.uniform(0.5, 2.0),
            )
        )
    x0 = np.concatenate(
        [rng.uniform(-3, 3, (bsz, n, 1)), rng.uniform(-0.5, 0.5, (bsz, n, 1))], axis=2
    )
    xh0 = np.concatenate([x0[:, :, :1], np.zeros((bsz, n, 1))], axis=2)
    return nets, rules, x0, xh0


@pytest.mark.parametrize("kernel", ["numpy", "numba"])
@given(data=batches())
def test_batched_and_single_network_give_the_same_events(
    kernel: str,
    data: tuple[list[EventTriggeredNetwork], list[DynamicTrigger], np.ndarray, np.ndarray],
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
    return EventTriggeredNetwork(
        A_AUV, B_AUV, C_AUV, K_AUV, LOB_AUV, A_STAR, H=H_AUV, phi=drag, **kw
    )  # type: ignore[arg-type]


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
    # cost: one round per event instant (one network); 5 right-hand sides per step (RK4 and f at
    # the quartic's node), 6 per round (f after the reset and the fired agents' new RK4 segment)
    assert loc.stats["n_steps"] == 1.5 / 2e-3  # the local engine's grid does not restart at events
    assert loc.stats["n_rounds_batch"] == np.unique(loc.event_time[trig]).size
    assert loc.stats["n_rhs"] == 5 * loc.stats["n_steps"] + 6 * loc.stats["n_rounds_batch"]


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
        EventTriggeredNetwork(
            A_AUV, B_AUV, C_AUV, K_AUV, LOB_AUV, A_STAR, H=H_AUV, phi=cubic, link_failures=failures
        ),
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
    with pytest.raises(
        ValueError,
        match=r"^kernel='numba' needs numba installed and phi None or a CubicDrag \(consensus_verify\.nonlinear\); use kernel='numpy'$",
    ):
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
    assert np.isnan(
        _vector_roots((to_bern @ np.r_[-1e-9, np.zeros(6)])[None], np.array([1e-12]))[0]
    )


def test_bad_batches_are_refused() -> None:
    x0, xh0 = _auv_init()
    rule = _rule(1.0, 0.6, 0.5, 1.0, bhat_norm_from_gain(K_AUV, MU_AUV))
    net = _auv_net()
    with pytest.raises(ValueError, match="^simulate_batch needs at least one network$"):
        simulate_batch([], rule, x0, xh0, 1.0)
    other = EventTriggeredNetwork(
        A_AUV, B_AUV, C_AUV, 2 * K_AUV, LOB_AUV, A_STAR, H=H_AUV, phi=drag
    )
    with pytest.raises(ValueError, match="another plant"):
        simulate_batch([net, other], rule, x0, xh0, 1.0)
    small = EventTriggeredNetwork(
        A_AUV, B_AUV, C_AUV, K_AUV, LOB_AUV, A_STAR[:5, :5], H=H_AUV, phi=drag
    )
    with pytest.raises(ValueError, match="agents"):
        simulate_batch([net, small], rule, x0, xh0, 1.0)
    with pytest.raises(ValueError, match="rules"):
        simulate_batch([net, net], [rule] * 3, x0, xh0, 1.0)
    with pytest.raises(
        ValueError,
        match=r"^simulate_batch needs DynamicTrigger or StaticTrigger rules \(periodic samplers: use simulate\), got PeriodicSampler$",
    ):
        simulate_batch([net], PeriodicSampler(0.1), x0, xh0, 1.0)
    with pytest.raises(ValueError, match="shape"):
        simulate_batch([net, net], rule, np.zeros((3, 6, 6)), np.zeros((3, 6, 6)), 1.0)
    with pytest.raises(ValueError, match="engine"):
        simulate(net, rule, x0, xh0, 1.0, engine="fast")
    with pytest.raises(
        ValueError,
        match=r"^engine='local' supports dynamic and static triggers with event_state='quartic' and no lyapunov; use engine='global'$",
    ):
        simulate(net, PeriodicSampler(0.1), x0, xh0, 1.0, engine="local")


@pytest.mark.parametrize("kernel", ["numpy", "numba"])
def test_max_events_is_per_network_and_exact_at_its_boundary(kernel: str) -> None:
    from consensus_verify.sim.event_triggered import TooManyEventsError

    x0, xh0 = _auv_init()
    rule = _rule(1.0, 0.6, 0.5, 1.0, bhat_norm_from_gain(K_AUV, MU_AUV))
    net = EventTriggeredNetwork(A_AUV, B_AUV, C_AUV, K_AUV, LOB_AUV, A_STAR)  # linear: both kernels
    # two copies of the same network over 0.5 s: the three runs differ only in max_events
    batch = ([net, net], rule, np.stack([x0, x0]), np.stack([xh0, xh0]), 0.5)
    full = simulate_batch(*batch, kernel=kernel)
    count = int(full[0].event_time.size)  # initial events included
    # the documented defaults: 501 grid points, dt = 5 ms, xtol = 1e-10
    assert full[0].t.size == 501 and full[0].stats["dt"] == 5e-3 and full[0].xtol == 1e-10
    ok = simulate_batch(*batch, kernel=kernel, max_events=count)
    assert ok[1].event_time.size == count  # the bound is per network, not for the batch
    with pytest.raises(
        TooManyEventsError,
        match=r"^network 0: more than max_events = \d+ events .*\(near-Zeno triggering\?\); raise max_events if this is expected$",
    ):
        simulate_batch(*batch, kernel=kernel, max_events=count - 1)


# ---------------------------------------------------------------------------
# helpers of the vectorised path, against direct evaluation
# ---------------------------------------------------------------------------


def _bernstein(b: np.ndarray, x: np.ndarray) -> np.ndarray:
    from math import comb

    return sum(b[k] * comb(6, k) * x**k * (1 - x) ** (6 - k) for k in range(7))


def test_subdivision_matrix_gives_each_parts_coefficients() -> None:
    """_SUB: coefficients on [j/16, (j+1)/16] whose polynomial is the original there."""
    from consensus_verify.sim.batched import _SUB, _bern_basis, _subdivision_matrix

    b = np.random.default_rng(0).standard_normal(7)
    x = np.linspace(0.0, 1.0, 5)
    np.testing.assert_allclose(_bern_basis(x) @ b, _bernstein(b, x), rtol=0, atol=1e-14)
    for n in (_NSUB, 3):  # a fresh matrix (the module's _SUB is built at import)
        sub = _subdivision_matrix(n)
        assert sub.shape == (7, 7 * n)
        parts = (b @ sub).reshape(n, 7)
        for j in (0, n // 2, n - 1):
            np.testing.assert_allclose(
                _bernstein(parts[j], x), _bernstein(b, (j + x) / n), rtol=0, atol=1e-12
            )
    np.testing.assert_array_equal(_SUB, _subdivision_matrix(_NSUB))


def test_quartic_values_reproduce_a_quartic_and_handle_empty_segments() -> None:
    """_quartic_values: value and derivative of a quartic from end data and f at c = 1/4; ell = 0 gives F0."""
    from consensus_verify.sim.batched import _hermite_rows, _quartic_values

    rng = np.random.default_rng(1)
    q = [np.polynomial.Polynomial(rng.standard_normal(5)) for _ in range(2)]  # two state components
    ell = np.array([0.3, 0.3, 0.0])
    th = np.array([0.0, 0.7, 0.5])

    def col(f: object, at: np.ndarray) -> np.ndarray:
        return np.stack([qq(at) if f == "v" else qq.deriv()(at) for qq in q], axis=1)

    z = np.zeros(3)
    W0, F0 = col("v", z), col("d", z)
    W1, F1, Fc = col("v", ell), col("d", ell), col("d", 0.25 * ell)
    val, der = _quartic_values(W0, F0, W1, F1, Fc, ell, th)
    np.testing.assert_allclose(val[:2], col("v", th * ell)[:2], rtol=0, atol=1e-12)
    np.testing.assert_allclose(der[:2], col("d", th * ell)[:2], rtol=0, atol=1e-11)
    np.testing.assert_array_equal(der[2], F0[2])  # an empty segment: the derivative at its start
    np.testing.assert_allclose(val[2], W0[2], rtol=0, atol=1e-15)
    cub = np.polynomial.Polynomial(rng.standard_normal(4))
    hb = _hermite_rows(np.array([0.0, 0.4, 1.0]), np.full(3, 0.3))
    data = np.array([cub(0.0), cub.deriv()(0.0), cub(0.3), cub.deriv()(0.3)])
    np.testing.assert_allclose(hb @ data, cub(np.array([0.0, 0.12, 0.3])), rtol=0, atol=1e-13)


def test_sparse_row_operations() -> None:
    """_RowsOp: (L X)[rows], an empty row set, and out-neighbours (agents receiving from the given ones)."""
    import scipy.sparse as sps

    from consensus_verify.sim.batched import _batch_laplacian, _RowsOp

    adj = np.array(
        [[0.0, 2.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.5, 0.0]]
    )  # agent 1 receives from nobody
    net = EventTriggeredNetwork(A1, B1, C1, K1, L1, np.ones((3, 3)) - np.eye(3))
    L = _batch_laplacian([net, EventTriggeredNetwork(A1, B1, C1, K1, L1, adj)], [0.0, 0.0])
    dense = sps.block_diag(
        [np.full((3, 3), -1.0) + 3 * np.eye(3), np.diag(adj.sum(axis=1)) - adj]
    ).toarray()
    np.testing.assert_array_equal(L.toarray(), dense)
    assert np.all(
        np.diff(L.indptr) > 0
    )  # every row stores at least its diagonal (also agent 1's 0)
    op = _RowsOp(L)
    X = np.random.default_rng(2).standard_normal((6, 2))
    rows = np.array([4, 0, 5])
    np.testing.assert_allclose(op.matvec_rows(rows, X), (dense @ X)[rows], rtol=1e-14, atol=1e-15)
    assert op.matvec_rows(np.array([], dtype=int), X).shape == (0, 2)
    np.testing.assert_array_equal(
        op.out_neighbours(np.array([4])), [3, 4, 5]
    )  # 3 and 5 receive from 4
    np.testing.assert_array_equal(op.out_neighbours(np.array([3])), [3, 5])
    np.testing.assert_array_equal(op.out_neighbours(np.array([5])), [5])  # nobody receives from 5


# ---------------------------------------------------------------------------
# batches with link failures, per-network rules, refusals
# ---------------------------------------------------------------------------


def _ring(n: int, w: float = 1.0) -> np.ndarray:
    adj = np.zeros((n, n))
    for i in range(n):
        adj[(i + 1) % n, i] = w
        adj[i, (i + 1) % n] = 0.5 * w
    return adj


@pytest.mark.parametrize("kernel", ["numpy", "numba"])
def test_batch_with_different_link_failures_and_rules_equals_each_network_alone(
    kernel: str,
) -> None:
    """Networks with their own switch times (a different number of stops) and rules with different
    ||Bhat||, nu: each gives in the batch what it gives alone, and what the reference gives."""
    nets = [
        EventTriggeredNetwork(A1, B1, C1, K1, L1, _ring(3), link_failures=[(0.2, 0.5, [(1, 0), (0, 1)])]),
        EventTriggeredNetwork(A1, B1, C1, K1, L1, _ring(3, 2.0)),
        EventTriggeredNetwork(A1, B1, C1, K1, L1, _ring(3), link_failures=[(0.1, 0.3, [(2, 1)]), (0.35, 0.6, [(1, 0)])]),
    ]  # fmt: skip
    rules = [
        _rule(1.0, 0.6, 0.5, 0.3),
        _rule(0.7, 0.4, 0.2, 0.5, 2 * BN1),
        StaticTrigger(BN1, pi=1.0, h0=0.05),
    ]
    rng = np.random.default_rng(3)
    x0 = np.concatenate([rng.uniform(-3, 3, (3, 3, 1)), rng.uniform(-0.5, 0.5, (3, 3, 1))], axis=2)
    xh0 = x0.copy()
    xh0[..., 1] = 0.0
    t0 = time.perf_counter()
    batch = simulate_batch(nets, rules, x0, xh0, 0.7, n_eval=15, dt=2e-3, kernel=kernel)
    elapsed = time.perf_counter() - t0
    # each network's own step grid: ceil(gap / dt) steps between consecutive stops
    steps = [
        float(np.sum(np.ceil(np.diff([0.0, *n.switch_times(0.7), 0.7]) / 2e-3 - 1e-9)))
        for n in nets
    ]
    for b in range(3):
        assert 0.0 < batch[b].stats["wall_time"] <= elapsed and batch[b].stats["dt"] == 2e-3
        if kernel == "numpy":
            assert batch[b].stats["n_steps"] == steps[b]
        else:
            assert batch[b].stats["n_steps_batch"] == sum(steps)
    for b in range(3):
        alone = simulate_batch(
            [nets[b]], rules[b], x0[b], xh0[b], 0.7, n_eval=15, dt=2e-3, kernel=kernel
        )[0]
        assert np.array_equal(alone.event_agent, batch[b].event_agent)
        assert np.array_equal(alone.event_cause, batch[b].event_cause)
        assert np.abs(alone.event_time - batch[b].event_time).max() <= SAME_TOL
        assert np.array_equal(alone.stop_times, batch[b].stop_times)
        for name in ("x", "xhat", "u", "h", "g"):
            assert np.abs(getattr(alone, name) - getattr(batch[b], name)).max() <= SAME_TOL, name
        assert batch[b].stats["batch_size"] == 3.0 and alone.stats["batch_size"] == 1.0
        np.testing.assert_array_equal(batch[b].switch_times, nets[b].switch_times(0.7))
        np.testing.assert_array_equal(batch[b].stop_times, [*nets[b].switch_times(0.7), 0.7])
        ref = simulate_reference(nets[b], rules[b], x0[b], xh0[b], 0.7, n_eval=15, max_step=2e-3)
        assert _max_event_gap(batch[b], ref) <= REF_TOL
        assert np.array_equal(batch[b].event_cause, ref.event_cause)
        # h and g at the events: the reference's to the integration error (g ~ 0 at a trigger event)
        assert np.abs(batch[b].event_h - ref.event_h).max() <= 1e-7
        assert np.abs(batch[b].event_g - ref.event_g).max() <= 1e-6
        for name in ("x", "xhat", "u", "h", "g"):
            assert np.abs(getattr(ref, name) - getattr(batch[b], name)).max() <= 1e-7, name


@pytest.mark.parametrize("kernel", ["numpy", "numba"])
def test_too_many_events_names_the_network(kernel: str) -> None:
    """max_events is per network: the busy network (index 1) is the one named."""
    from consensus_verify.sim.event_triggered import TooManyEventsError

    net = EventTriggeredNetwork(A1, B1, C1, K1, L1, _ring(3))
    calm, busy = StaticTrigger(BN1, pi=1.0, h0=1.0), StaticTrigger(BN1, pi=1.0, h0=0.01)
    x0 = np.array([[1.0, 0.0], [-1.0, 0.2], [0.5, -0.3]])
    xh0 = x0.copy()
    n_calm = simulate_batch([net], calm, x0, xh0, 0.5, kernel=kernel)[0].event_time.size
    n_busy = simulate_batch([net], busy, x0, xh0, 0.5, kernel=kernel)[0].event_time.size
    assert n_busy > n_calm + 2
    with pytest.raises(
        TooManyEventsError,
        match=rf"^network 1: more than max_events = {n_calm} events .*\(near-Zeno triggering\?\); raise max_events if this is expected$",
    ):
        simulate_batch([net, net], [calm, busy], x0, xh0, 0.5, kernel=kernel, max_events=n_calm)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # the overflow itself
@pytest.mark.parametrize("kernel", ["numpy", "numba"])
def test_a_diverging_network_is_named(kernel: str) -> None:
    """x' = -1000 x with dt = 0.1 (RK4 unstable): FloatingPointError naming the network."""
    good = EventTriggeredNetwork([[-1.0]], [[1.0]], [[1.0]], [[0.1]], [[0.0]], [[0, 1], [1, 0]])
    bad = EventTriggeredNetwork([[-1000.0]], [[1.0]], [[1.0]], [[0.1]], [[0.0]], [[0, 1], [1, 0]])
    x0 = np.array([[1.0], [-1.0]])
    rule = StaticTrigger(1.0, pi=1.0, h0=1e300)
    simulate_batch([good], rule, x0, x0, 10.0, dt=0.1, kernel=kernel)  # the stable plant runs
    with pytest.raises(
        FloatingPointError,
        match=r"^network 0: the state became non-finite.* \(unstable loop or dt too large\)$",
    ):
        simulate_batch([bad], rule, x0, x0, 10.0, dt=0.1, kernel=kernel)
    # network 0 at rest stays finite; in network 1 only agent 0 diverges (agent 1 receives from nobody)
    one_way = EventTriggeredNetwork(
        [[-1000.0]], [[1.0]], [[1.0]], [[0.1]], [[0.0]], [[0, 1], [0, 0]]
    )
    x0s = np.stack([np.zeros((2, 1)), np.array([[1.0], [0.0]])])
    with pytest.raises(FloatingPointError, match="^network 1: the state became non-finite"):
        simulate_batch([one_way, one_way], rule, x0s, x0s, 10.0, dt=0.1, kernel=kernel)


def test_the_event_buffer_of_the_kernel_grows() -> None:
    """More events than the kernel's first buffer (1024): it is enlarged and every event is kept."""
    net = EventTriggeredNetwork(A1, B1, C1, K1, L1, _ring(3))
    rule = StaticTrigger(BN1, pi=1.0, h0=1e-4)
    x0 = np.array([[1.0, 0.0], [-1.0, 0.2], [0.5, -0.3]])
    fast = simulate_batch([net], rule, x0, x0, 1.0, kernel="numba", n_eval=11)[0]
    assert fast.event_time.size > 1024
    slow = simulate_batch([net], rule, x0, x0, 1.0, kernel="numpy", n_eval=11)[0]
    assert _max_event_gap(fast, slow) <= KERNEL_TOL
    assert np.abs(fast.x - slow.x).max() <= 1e-9


def test_equal_cubic_drags_form_one_plant_and_other_drags_do_not() -> None:
    from consensus_verify.nonlinear import CubicDrag

    x0, xh0 = _auv_init()
    rule = _rule(1.0, 0.6, 0.5, 1.0, bhat_norm_from_gain(K_AUV, MU_AUV))

    def net(drag: object) -> EventTriggeredNetwork:
        return EventTriggeredNetwork(A_AUV, B_AUV, C_AUV, K_AUV, LOB_AUV, A_STAR, H=H_AUV, phi=drag)  # type: ignore[arg-type]

    a = CubicDrag(K_DRAG, 10.0, state_dim=6, indices=(3, 4, 5))
    b = CubicDrag(K_DRAG, 10.0, state_dim=6, indices=(3, 4, 5))
    res = simulate_batch([net(a), net(b)], rule, x0, xh0, 0.05, n_eval=3)
    assert res[0].method == "rk4-local-numba"  # a CubicDrag plant goes to the kernel
    for other in (
        CubicDrag(2 * K_DRAG, 10.0, state_dim=6, indices=(3, 4, 5)),
        CubicDrag(K_DRAG, 10.0, state_dim=6, indices=(3, 4, 2)),
        drag,
    ):
        with pytest.raises(ValueError, match="another plant"):
            simulate_batch([net(a), net(other)], rule, x0, xh0, 0.05)
    # a CubicDrag on another state dimension cannot go to the kernel: numpy path
    wide = CubicDrag(K_DRAG, 10.0, state_dim=3, indices=(0, 1, 2))
    n3 = EventTriggeredNetwork(A_AUV, B_AUV, C_AUV, K_AUV, LOB_AUV, A_STAR, H=H_AUV,
                               phi=lambda X: wide(X[:, 3:6]))  # fmt: skip
    assert simulate_batch([n3], rule, x0, xh0, 0.05, n_eval=3)[0].method == "rk4-local-batch"


def test_more_bad_batches_are_refused() -> None:
    x0, xh0 = _auv_init()
    rule = _rule(1.0, 0.6, 0.5, 1.0, bhat_norm_from_gain(K_AUV, MU_AUV))
    net = _auv_net()
    with pytest.raises(ValueError, match="networks must be EventTriggeredNetwork, got str"):
        simulate_batch(["net"], rule, x0, xh0, 1.0)  # type: ignore[list-item]
    with pytest.raises(ValueError, match="network 1 is a str, not an EventTriggeredNetwork"):
        simulate_batch([net, "net"], rule, x0, xh0, 1.0)  # type: ignore[list-item]
    with pytest.raises(ValueError, match="network 1 has 5 agents, network 0 has 6"):
        small = EventTriggeredNetwork(
            A_AUV, B_AUV, C_AUV, K_AUV, LOB_AUV, A_STAR[:5, :5], H=H_AUV, phi=drag
        )
        simulate_batch([net, small], rule, x0, xh0, 1.0)
    with pytest.raises(ValueError, match=r"shape \(2, 6, 6\) or \(6, 6\)"):
        simulate_batch([net, net], rule, x0, np.zeros((6, 5)), 1.0)
    with pytest.raises(ValueError, match="xtol = 0.002 must be smaller than dt = 0.002"):
        simulate_batch([net], rule, x0, xh0, 1.0, dt=2e-3, xtol=2e-3)
    with pytest.raises(ValueError, match="dt must be > 0"):
        simulate_batch([net], rule, x0, xh0, 1.0, dt=0.0)
    with pytest.raises(ValueError, match="got 1 rules for 2 networks"):
        simulate_batch([net, net], [rule], x0, xh0, 1.0)
    with pytest.raises(ValueError, match="^t_final must be > 0"):
        simulate_batch([net], rule, x0, xh0, -1.0)
