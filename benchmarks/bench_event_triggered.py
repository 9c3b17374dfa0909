"""Event-triggered simulation of Arsal et al. (2024): speed against the references, batching, scaling.

Every simulator here locates each event exactly (no quantisation to a step):

* :func:`consensus_verify.sim.event_triggered.simulate` -- the global-restart fast
  path (vectorised RK4, Bernstein event detection on the interpolant, Newton
  location; the whole network's step restarts at every event);
* ``simulate(..., engine="local")`` / :func:`consensus_verify.sim.batched.simulate_batch`
  -- the event-local engine (only the triggering agent's segment and its
  out-neighbours' trigger polynomials are rebuilt at an event), compiled with
  numba (``kernel="numba"``) or pure numpy (``kernel="numpy"``);
* :func:`consensus_verify.sim.event_triggered.simulate_reference` -- ``solve_ivp``
  (DOP853) with one terminal event per agent, restarted at every event.

Rows (ratios measured side by side in one process; the machine is shared, so the
absolute times are inflated and noisy, the ratios less so):

1. ``test_event_triggered_fast_vs_reference`` -- one six-AUV run (20 s): reference
   time / event-local time at the same event-time accuracy ``EVENT_TOL = 1e-8`` s
   (the step is the largest of ``DT_CANDIDATES`` that meets it, measured against
   the ``rtol = atol = 1e-12`` reference; the reference is timed at 1e-12 and at 1e-8,
   the faster counts).  Target 20.
2. ``test_event_triggered_batched_throughput`` -- ``B = 256`` six-AUV networks
   (random trigger parameters, initial states and 6-agent strongly connected
   graphs) in one ``simulate_batch`` call: time per network of the single-network
   fast path (global engine, timed on the first networks) / time per network of
   the batch.  Target 10.
3. ``test_numba_kernel_vs_numpy_batching`` -- the compiled kernel against the
   pure-numpy batched path on the same small batch (the kernel must earn >= 3x
   to be worth the dependency).  Target 3.
4. ``test_event_triggered_scaling`` -- random strongly connected digraphs (a
   directed cycle plus G(n, 2/n) edges) of N = 6 ... 1000 agents with the
   published-like gains, 5 s each: the fitted exponent of wall time against total
   events (least squares in log-log).  Target <= 1.2 (the global engine's is ~3.3;
   its times for the small N are in extra_info).

Data: the notes' reconstruction (K, L_ob without the x-y couplings, drag k = 0.15
as :class:`consensus_verify.nonlinear.CubicDrag`, the candidate graph G*, pi = 1,
beta = 0.6, nu = 0.5, h_i(0) = 1, initial conditions seeded 1882, horizon 20 s);
``--et-horizon``, ``--et-batch`` and ``--et-max-n`` shrink the runs for a smoke test.
"""

from __future__ import annotations

import inspect
import math
import time
import warnings
from typing import Any

import numpy as np
import pytest

from consensus_verify.nonlinear import CubicDrag
from consensus_verify.sim.batched import simulate_batch
from consensus_verify.sim.event_triggered import (
    EventTriggeredNetwork,
    EventTriggeredResult,
    simulate,
    simulate_reference,
)
from consensus_verify.triggering import DynamicTrigger, bhat_norm_from_gain

TARGET_REF = 20.0  # event-local single run >= 20x faster than the reference
TARGET_BATCH = 10.0  # batch throughput per network >= 10x the single-network fast path
TARGET_KERNEL = 3.0  # the numba kernel >= 3x the numpy batched path
TARGET_EXPONENT = 1.2  # wall time ~ events^a with a <= 1.2
EVENT_TOL = 1e-8  # s: the event-time accuracy both paths must reach (tests' EVENT_TOL)
#: RK4 steps tried, largest first; the benchmark times the largest that meets EVENT_TOL
DT_CANDIDATES = (5e-3, 4e-3, 3e-3, 2.5e-3, 2e-3, 1e-3)
ROUNDS = 3
DEFAULT_DT = float(inspect.signature(simulate).parameters["dt"].default)
SCALING_N = (6, 12, 25, 50, 100, 200, 500, 1000)
SCALING_HORIZON = 5.0
GLOBAL_SCALING_N = (6, 12, 25)  # the global engine, for comparison (it grows ~N^3.3)
SINGLE_FOR_BATCH = 3  # networks of the batch also run one by one on the global fast path


def _max_event_error(a: EventTriggeredResult, b: EventTriggeredResult) -> float:
    """Max |t_a - t_b| over all events, after checking the event sequences agree (agents, counts)."""
    ta, tb = a.event_times(), b.event_times()
    counts_a, counts_b = [t.size for t in ta], [t.size for t in tb]
    assert counts_a == counts_b, f"different events per agent: {counts_a} vs {counts_b}"
    assert np.array_equal(a.event_agent, b.event_agent), "different order of the agents' events"
    return max((float(np.max(np.abs(x - y))) for x, y in zip(ta, tb, strict=True) if x.size), default=0.0)


def _rule(a: dict[str, Any], **kw: float) -> DynamicTrigger:
    par = {"pi": a["pi"], "beta": a["beta"], "nu": a["nu"], "h0": a["h0"], **kw}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # beta > (1 - nu) pi may fail for random points: irrelevant here
        return DynamicTrigger(bhat_norm_from_gain(a["K"], a["mu"]), **par)


_DRAG: dict[float, CubicDrag] = {}


def _net(a: dict[str, Any], adjacency: np.ndarray) -> EventTriggeredNetwork:
    """The AUV network on ``adjacency``, with the drag as one shared CubicDrag (compiled kernel)."""
    drag = _DRAG.setdefault(a["drag"], CubicDrag(a["drag"], 10.0, state_dim=6, indices=(3, 4, 5)))
    return EventTriggeredNetwork(a["A"], a["B"], a["C"], a["K"], a["L_ob"], adjacency, H=a["H"], phi=drag)


def random_strongly_connected(n: int, rng: np.random.Generator) -> np.ndarray:
    """A directed cycle through a random order plus G(n, 2/n) edges (``a_ij = 1``: i receives from j)."""
    adj = (rng.random((n, n)) < min(1.0, 2.0 / n)).astype(float)
    order = rng.permutation(n)
    adj[order, np.roll(order, -1)] = 1.0
    np.fill_diagonal(adj, 0.0)
    return adj


@pytest.fixture(scope="module")
def auv_run(auv: dict[str, Any], request: pytest.FixtureRequest) -> dict[str, Any]:
    a = auv
    net = _net(a, a["adjacency"])
    x0, xh0 = a["initial"]()
    horizon = float(request.config.getoption("--et-horizon"))
    simulate(net, _rule(a), x0, xh0, 0.05, engine="local")  # compile (or load) the kernel: not timed
    return {"net": net, "rule": _rule(a), "x0": x0, "xh0": xh0, "horizon": horizon}


def test_event_triggered_fast_vs_reference(
    benchmark: Any, auv_run: dict[str, Any], record: Any
) -> None:
    r = auv_run
    args = (r["net"], r["rule"], r["x0"], r["xh0"], r["horizon"])
    t0 = time.perf_counter()
    truth = simulate_reference(*args)  # rtol = atol = 1e-12
    t_truth = time.perf_counter() - t0
    t0 = time.perf_counter()
    loose = simulate_reference(*args, rtol=1e-8, atol=1e-8)
    t_loose = time.perf_counter() - t0
    err_loose = _max_event_error(loose, truth)
    assert err_loose <= EVENT_TOL, f"reference at 1e-8: event times off by {err_loose:.3g} s"

    def pick(engine: str) -> tuple[float, dict[str, list[float]]]:
        by_dt: dict[str, list[float]] = {}
        for cand in DT_CANDIDATES:
            t0 = time.perf_counter()
            trial = simulate(*args, dt=cand, engine=engine)
            wall = time.perf_counter() - t0
            err = _max_event_error(trial, truth)
            by_dt[f"{cand:g}"] = [err, wall]
            if err <= EVENT_TOL:
                return cand, by_dt
        raise AssertionError(f"{engine}: no step of {DT_CANDIDATES} reaches {EVENT_TOL:g} s: {by_dt}")

    dt, by_dt = pick("local")
    fast = benchmark.pedantic(
        lambda: simulate(*args, dt=dt, engine="local"), rounds=ROUNDS, iterations=1, warmup_rounds=0
    )
    err_fast = _max_event_error(fast, truth)
    assert err_fast <= EVENT_TOL, f"event-local engine at dt = {dt}: event times off by {err_fast:.3g} s"
    t_fast = float(benchmark.stats.stats.mean)
    # the global-restart fast path at its own step, side by side (the 10.3x row)
    dt_g, by_dt_g = pick("global")
    t0 = time.perf_counter()
    simulate(*args, dt=dt_g)
    t_global = time.perf_counter() - t0
    t_ref = min(t_truth, t_loose)
    record(
        t_ref / t_fast, TARGET_REF, ">=",
        f"six-AUV event-triggered run ({r['horizon']:g} s, {truth.event_time.size} events): "
        f"solve_ivp reference time / event-local (numba) simulator time, both with event times "
        f"within {EVENT_TOL:g} s of the truth",
        horizon_s=r["horizon"], events=int(truth.event_time.size),
        events_per_agent=truth.events_per_agent().tolist(),
        fast_dt_s=dt, fast_s=t_fast, fast_max_event_error_s=err_fast, fast_method=fast.method,
        fast_error_and_seconds_by_dt=by_dt, default_dt_s=DEFAULT_DT,
        global_engine_dt_s=dt_g, global_engine_s=t_global, global_engine_ratio=t_ref / t_global,
        global_error_and_seconds_by_dt=by_dt_g,
        reference_1e12_s=t_truth, reference_1e8_s=t_loose, reference_1e8_max_event_error_s=err_loose,
        reference_solve_ivp_calls=truth.stats.get("n_solves"), reference_rhs=truth.stats.get("n_rhs"),
        limit="the event-local kernel's cost is one RK4 step per agent per dt plus, per event, "
        "the triggering agent's sub-step and its out-neighbours' trigger polynomials; the "
        "reference restarts solve_ivp at every event",
    )


def _batch_data(auv: dict[str, Any], B: int) -> tuple[list[EventTriggeredNetwork], list[DynamicTrigger], np.ndarray, np.ndarray]:
    rng = np.random.default_rng(20260114)
    nets, rules, xs, xhs = [], [], [], []
    for b in range(B):
        adj = auv["adjacency"] if b == 0 else random_strongly_connected(6, rng)
        nets.append(_net(auv, adj))
        rules.append(_rule(auv) if b == 0 else _rule(
            auv, pi=float(rng.uniform(0.5, 2)), beta=float(rng.uniform(0.3, 1)),
            nu=float(rng.uniform(0.2, 0.8)), h0=float(rng.uniform(0.5, 2)),
        ))
        x, xh = auv["initial"](6, int(auv["seed"]) + b)
        xs.append(x)
        xhs.append(xh)
    return nets, rules, np.array(xs), np.array(xhs)


def test_event_triggered_batched_throughput(
    benchmark: Any, auv: dict[str, Any], auv_run: dict[str, Any], request: pytest.FixtureRequest,
    record: Any,
) -> None:
    B = int(request.config.getoption("--et-batch"))
    horizon = float(request.config.getoption("--et-horizon"))
    nets, rules, X0, XH0 = _batch_data(auv, B)
    res = benchmark.pedantic(
        lambda: simulate_batch(nets, rules, X0, XH0, horizon), rounds=1, iterations=1, warmup_rounds=0
    )
    t_batch = float(benchmark.stats.stats.mean)
    k = min(SINGLE_FOR_BATCH, B)
    t_single = []
    gaps = []
    for b in range(k):
        t0 = time.perf_counter()
        one = simulate(nets[b], rules[b], X0[b], XH0[b], horizon)  # the global fast path
        t_single.append(time.perf_counter() - t0)
        # correctness: the batch member is the network alone (bitwise), and the global
        # engine sees the same events (times within the integration error at dt = 5 ms)
        alone = simulate_batch([nets[b]], [rules[b]], X0[b], XH0[b], horizon)[0]
        assert np.array_equal(alone.event_time, res[b].event_time), f"network {b}: batch != alone"
        try:
            gaps.append(_max_event_error(res[b], one))
        except AssertionError:  # a near-tangent event may fall on either side of the root
            gaps.append(math.inf)
    per_single = float(np.mean(t_single))
    per_batch = t_batch / B
    events = [int(r.event_time.size) for r in res]
    record(
        per_single / per_batch, TARGET_BATCH, ">=",
        f"{B} six-AUV networks ({horizon:g} s; random trigger parameters, initial states, graphs) "
        "in one simulate_batch call: time per network of the single-network fast path "
        "(global engine) / time per network of the batch",
        batch=B, horizon_s=horizon, batch_s=t_batch, per_network_batch_s=per_batch,
        per_network_single_s=per_single, single_networks_timed=k,
        events_total=int(sum(events)), events_per_network_mean=float(np.mean(events)),
        single_vs_batch_max_event_gap_s=gaps, kernel=res[0].method,
        limit="the batch runs the networks one after the other inside the compiled kernel; "
        "per network it costs what one network costs (no interpreter overhead per event)",
    )


def test_numba_kernel_vs_numpy_batching(benchmark: Any, auv: dict[str, Any], record: Any) -> None:
    B, horizon = 16, 2.0
    nets, rules, X0, XH0 = _batch_data(auv, B)
    simulate_batch(nets[:1], rules[:1], X0[:1], XH0[:1], 0.05, kernel="numba")  # compiled: not timed
    res = benchmark.pedantic(
        lambda: simulate_batch(nets, rules, X0, XH0, horizon, kernel="numba"),
        rounds=3, iterations=1, warmup_rounds=0,
    )
    t_numba = float(benchmark.stats.stats.mean)
    t0 = time.perf_counter()
    slow = simulate_batch(nets, rules, X0, XH0, horizon, kernel="numpy")
    t_numpy = time.perf_counter() - t0
    gap = max(_max_event_error(f, s) for f, s in zip(res, slow, strict=True))
    assert gap <= 1e-10, f"numba and numpy paths disagree by {gap:.3g} s"
    record(
        t_numpy / t_numba, TARGET_KERNEL, ">=",
        f"{B} six-AUV networks ({horizon:g} s) in one simulate_batch call: numpy batched path / "
        "compiled (numba) kernel, the same events",
        batch=B, horizon_s=horizon, numba_s=t_numba, numpy_s=t_numpy, max_event_gap_s=gap,
        events_total=int(sum(r.event_time.size for r in res)),
        limit="the numpy path spends its time in interpreter overhead (a few hundred small array "
        "calls per round of events); the kernel is plain loops",
    )


def test_event_triggered_scaling(
    benchmark: Any, auv: dict[str, Any], auv_run: dict[str, Any], request: pytest.FixtureRequest,
    record: Any,
) -> None:
    max_n = int(request.config.getoption("--et-max-n"))
    sizes = [n for n in SCALING_N if n <= max_n]
    rng = np.random.default_rng(20260115)
    cases = []
    for n in sizes:
        adj = random_strongly_connected(n, rng)
        x0, xh0 = auv["initial"](n, int(auv["seed"]) + n)
        cases.append((n, _net(auv, adj), x0, xh0))
    rule = _rule(auv)
    walls, events = [], []

    def run_all() -> None:
        walls.clear()
        events.clear()
        for _, net, x0, xh0 in cases:
            t0 = time.perf_counter()
            res = simulate(net, rule, x0, xh0, SCALING_HORIZON, n_eval=51, engine="local")
            walls.append(time.perf_counter() - t0)
            events.append(int(res.event_time.size))

    benchmark.pedantic(run_all, rounds=1, iterations=1, warmup_rounds=0)
    slope, _ = np.polyfit(np.log(events), np.log(walls), 1)
    glob = {}
    for n, net, x0, xh0 in cases:
        if n in GLOBAL_SCALING_N:
            t0 = time.perf_counter()
            simulate(net, rule, x0, xh0, SCALING_HORIZON, n_eval=51)
            glob[str(n)] = time.perf_counter() - t0
    record(
        float(slope), TARGET_EXPONENT, "<=",
        f"event-triggered scaling on random strongly connected digraphs (cycle + G(n, 2/n)), "
        f"N = {sizes[0]} ... {sizes[-1]}, {SCALING_HORIZON:g} s each: fitted exponent of the "
        "event-local engine's wall time against the total number of events",
        sizes=sizes, wall_s=walls, events=events,
        events_per_agent=[e / n for e, n in zip(events, sizes, strict=True)],
        seconds_per_event=[w / e for w, e in zip(walls, events, strict=True)],
        global_engine_wall_s_by_n=glob,
        limit="per step every agent's RK4 step and trigger polynomial (O(N + edges)); per event "
        "the triggering agent and its out-neighbours (O(degree)); no N x N work",
    )
