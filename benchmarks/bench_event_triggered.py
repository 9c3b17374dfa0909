"""Event-triggered simulation: the six-AUV run of Arsal et al. (2024), fast path vs solve_ivp reference.

Both simulators locate every event exactly (no quantisation to a step):

* :func:`consensus_verify.sim.event_triggered.simulate` -- vectorised RK4 with
  rigorous (Bernstein) event detection on the interpolant and Newton location;
* :func:`consensus_verify.sim.event_triggered.simulate_reference` --
  ``solve_ivp`` (DOP853) with one terminal event per agent, restarted at every
  event.

"At the same event-time accuracy": the accuracy asked for is ``EVENT_TOL =
1e-8`` s (the tests' tolerance).  The fast path runs at the largest step of
``DT_CANDIDATES`` whose event times are within ``EVENT_TOL`` of the truth
(measured in the setup, largest step first; its event times carry the RK4
error, ``O(dt^4)``) and the reference is timed twice, at ``rtol = atol = 1e-12`` (the
ground truth, event times to ~1e-11 s) and at ``rtol = atol = 1e-8`` (looser,
to give it every chance); the ratio uses the *faster* of the two reference
timings.  In the setup both are checked against the truth: the same event
sequence (agents and counts) and every event time within ``EVENT_TOL`` --
correctness checks, not timing assertions.

Data: the notes' reconstruction (published K, L_ob, drag k = 0.15, the
candidate graph G*, pi = 1, beta = 0.6, nu = 0.5, h_i(0) = 1, initial conditions
seeded 1882, horizon 20 s); ``--et-horizon`` shortens it for a smoke run.
"""

from __future__ import annotations

import inspect
import math
import time
from typing import Any

import numpy as np
import pytest

from consensus_verify.sim.event_triggered import (
    EventTriggeredNetwork,
    EventTriggeredResult,
    simulate,
    simulate_reference,
)
from consensus_verify.triggering import DynamicTrigger, bhat_norm_from_gain

TARGET = 10.0  # fast path >= 10x faster than the reference
EVENT_TOL = 1e-8  # s: the event-time accuracy both paths must reach (tests' EVENT_TOL)
#: RK4 steps tried, largest first; the benchmark times the largest that meets EVENT_TOL
DT_CANDIDATES = (5e-3, 4e-3, 3e-3, 2.5e-3, 2e-3, 1e-3)
ROUNDS = 3
DEFAULT_DT = float(inspect.signature(simulate).parameters["dt"].default)


def _max_event_error(a: EventTriggeredResult, b: EventTriggeredResult) -> float:
    """Max |t_a - t_b| over all events, after checking the event sequences agree (agents, counts)."""
    ta, tb = a.event_times(), b.event_times()
    counts_a, counts_b = [t.size for t in ta], [t.size for t in tb]
    assert counts_a == counts_b, f"different events per agent: {counts_a} vs {counts_b}"
    assert np.array_equal(a.event_agent, b.event_agent), "different order of the agents' events"
    return max((float(np.max(np.abs(x - y))) for x, y in zip(ta, tb, strict=True) if x.size), default=0.0)


@pytest.fixture(scope="module")
def auv_run(auv: dict[str, Any], request: pytest.FixtureRequest) -> dict[str, Any]:
    a = auv
    net = EventTriggeredNetwork(
        a["A"], a["B"], a["C"], a["K"], a["L_ob"], a["adjacency"], H=a["H"], phi=a["phi"]
    )
    rule = DynamicTrigger(
        bhat_norm_from_gain(a["K"], a["mu"]), pi=a["pi"], beta=a["beta"], nu=a["nu"], h0=a["h0"]
    )
    x0, xh0 = a["initial"]()
    horizon = float(request.config.getoption("--et-horizon"))
    return {"net": net, "rule": rule, "x0": x0, "xh0": xh0, "horizon": horizon}


def test_event_triggered_fast_vs_reference(
    benchmark: Any, auv_run: dict[str, Any], record: Any
) -> None:
    r = auv_run
    args = (r["net"], r["rule"], r["x0"], r["xh0"], r["horizon"])
    # the reference, side by side: ground truth and a looser tolerance
    t0 = time.perf_counter()
    truth = simulate_reference(*args)  # rtol = atol = 1e-12
    t_truth = time.perf_counter() - t0
    t0 = time.perf_counter()
    loose = simulate_reference(*args, rtol=1e-8, atol=1e-8)
    t_loose = time.perf_counter() - t0
    err_loose = _max_event_error(loose, truth)
    assert err_loose <= EVENT_TOL, f"reference at 1e-8: event times off by {err_loose:.3g} s"

    # the fast path at the largest step whose event times meet EVENT_TOL (measured, largest first)
    by_dt: dict[str, list[float]] = {}
    dt = None
    for cand in DT_CANDIDATES:
        t0 = time.perf_counter()
        trial = simulate(*args, dt=cand)
        wall = time.perf_counter() - t0
        err = _max_event_error(trial, truth)
        by_dt[f"{cand:g}"] = [err, wall]
        if err <= EVENT_TOL:
            dt = cand
            break
    assert dt is not None, f"no step of {DT_CANDIDATES} reaches {EVENT_TOL:g} s: {by_dt}"
    fast = benchmark.pedantic(
        lambda: simulate(*args, dt=dt), rounds=ROUNDS, iterations=1, warmup_rounds=0
    )
    err_fast = _max_event_error(fast, truth)
    assert err_fast <= EVENT_TOL, f"fast path at dt = {dt}: event times off by {err_fast:.3g} s"
    t_fast = float(benchmark.stats.stats.mean)
    t_ref = min(t_truth, t_loose)
    rhs_fast = float(fast.stats.get("n_rhs", math.nan))
    rhs_ref = float(truth.stats.get("n_rhs", math.nan))
    rps_fast, rps_ref = rhs_fast / t_fast, rhs_ref / t_truth
    record(
        t_ref / t_fast, TARGET, ">=",
        f"six-AUV event-triggered run ({r['horizon']:g} s, {truth.event_time.size} events): "
        f"solve_ivp reference time / fast simulator time, both with event times within "
        f"{EVENT_TOL:g} s of the truth",
        horizon_s=r["horizon"], events=int(truth.event_time.size),
        events_per_agent=truth.events_per_agent().tolist(),
        fast_dt_s=dt, fast_s=t_fast, fast_max_event_error_s=err_fast,
        fast_steps=fast.stats.get("n_steps"), fast_rhs=fast.stats.get("n_rhs"),
        fast_error_and_seconds_by_dt=by_dt, default_dt_s=DEFAULT_DT,
        reference_1e12_s=t_truth, reference_1e8_s=t_loose, reference_1e8_max_event_error_s=err_loose,
        reference_solve_ivp_calls=truth.stats.get("n_solves"), reference_rhs=truth.stats.get("n_rhs"),
        rhs_per_second_fast=rps_fast, rhs_per_second_reference=rps_ref,
        limit=f"the fast path makes {rhs_fast / rhs_ref:.2f}x the reference's right-hand-side "
        f"evaluations (its steps are cut at every event, one per "
        f"{1e3 * r['horizon'] / truth.event_time.size:.1f} ms on average) at "
        f"{rps_fast / rps_ref:.2f}x the rate; a step costs numpy calls on arrays of a few dozen "
        "entries (interpreter overhead, not arithmetic), per RK4 stage and per located event",
    )
