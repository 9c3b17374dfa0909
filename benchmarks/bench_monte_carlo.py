"""Monte Carlo of the networked system: 10^4 runs of the five-robot example of Fan et al.

Each run is 300 s at ``T = 0.01`` (30 000 samples) of
:func:`consensus_verify.sim.networked.simulate_network`: random delays in
``(0, T]`` (case A, uniform, tabulated to 1024 levels), packet loss ``1 - eta =
0.1``, continuous white noise of intensity ``1e-5`` through ``G`` (exact Van Loan
increments), common events (Fan et al.'s model: one delay and one reception per
sample for the network) -- vectorised over the runs, blocks of runs on 2
threads.  Target: the whole Monte Carlo in under 60 s on 2 cores (the ratio is
the measured wall time in seconds).

The gain is the notes' certified case-A gain ``K = [[0.107, -0.109, -0.061],
[0.107, 0.109, 0.061]]`` (section I); the setup checks that it is mean-square
stabilising for this loss rate and delay range by the exact test
(:func:`consensus_verify.ads.ms_spectral_radius` of the reduced subsystem,
``lambda = 5``) -- a correctness check, not a timing assertion.

Side by side in the same run (short slices, extrapolated linearly in steps and
runs, which the simulator's cost is): the same runs one at a time (the
vectorisation speed-up), without noise (the share of the Gaussian draws) and on
one thread (the speed-up of the simulator's block threads).  A second row runs
the same Monte Carlo as 2 processes of half the runs (independent seeded
streams; statistically the same experiment, not the same draws).
``--mc-runs`` / ``--mc-horizon`` shrink the run for a smoke test.
"""

from __future__ import annotations

import os
import time
from typing import Any

import numpy as np
import pytest

from consensus_verify.ads import ms_spectral_radius
from consensus_verify.sim.networked import simulate_network
from consensus_verify.synthesis.sampled_hinf import SampledConsensusProblem

TARGET_S = 60.0
WORKERS = 2  # "on 2 cores"
BLOCK = 2500  # runs per block: 4 blocks of 10^4 runs share 2 threads evenly
SLICE_STEPS = 500  # steps of the side-by-side slices
SEED = 20260101
_MEASURED: dict[str, float] = {}  # the threads row's wall time, for the processes row


def _kwargs(robot: dict[str, Any]) -> dict[str, Any]:
    r = robot
    return dict(
        T=r["T"], tau_range=(0.0, r["T"]), eta=r["eta"], G=r["G"],
        noise_intensity=r["noise_intensity"], events="common", store="final",
        block=BLOCK, workers=WORKERS,
    )


@pytest.fixture(scope="module")
def ms_radius(robot: dict[str, Any]) -> float:
    r = robot
    prob = SampledConsensusProblem.create(
        r["A"], r["B"], r["C"], r["G"], r["lam"], r["T"], (0.0, r["T"]), r["eta"], case="A"
    )
    modes = [prob.modes(r["K"], t) for t in prob.tau_grid(21)]
    rho = ms_spectral_radius([m.psi1 for m in modes], modes[0].psi2, r["eta"])
    assert rho < 1.0, f"the benchmark's gain is not mean-square stabilising (radius {rho})"
    return rho


def test_monte_carlo_networked(
    benchmark: Any, robot: dict[str, Any], ms_radius: float, request: pytest.FixtureRequest,
    record: Any,
) -> None:
    r = robot
    runs = int(request.config.getoption("--mc-runs"))
    horizon = float(request.config.getoption("--mc-horizon"))
    kw = _kwargs(r)
    args = (r["A"], r["B"], r["K"], r["adjacency"], r["x0"])
    steps = int(round(horizon / r["T"]))

    res = benchmark.pedantic(
        lambda: simulate_network(*args, horizon=horizon, runs=runs, seed=SEED, **kw),
        rounds=1, iterations=1, warmup_rounds=0,
    )
    wall = float(benchmark.stats.stats.mean)
    # side by side: slices of the same simulation
    sl = min(SLICE_STEPS, steps)
    sl_runs = min(runs, BLOCK * WORKERS)
    t0 = time.perf_counter()
    simulate_network(*args, steps=sl, runs=sl_runs, seed=SEED, **kw)
    t_slice = time.perf_counter() - t0
    t0 = time.perf_counter()
    simulate_network(*args, steps=sl, runs=sl_runs, seed=SEED, **{**kw, "noise_intensity": None})
    t_slice_nn = time.perf_counter() - t0
    t0 = time.perf_counter()
    simulate_network(*args, steps=sl, runs=sl_runs, seed=SEED, **{**kw, "workers": 1})
    t_slice_1thread = time.perf_counter() - t0
    t0 = time.perf_counter()
    simulate_network(*args, steps=sl, runs=1, seed=SEED, **{**kw, "workers": 1})
    t_one = time.perf_counter() - t0
    loop_estimate = t_one * runs * steps / sl

    settle = res.settling_time  # (runs, 3): v, theta, omega
    finite = np.isfinite(settle)
    theta_inf = res.consensus_value()[:, 1]
    record(
        wall, TARGET_S, "<=",
        f"Monte Carlo, {runs} runs x {horizon:g} s at T = {r['T']:g} (five robots, random delay, "
        f"loss {1 - r['eta']:.2g}, noise): wall seconds on {WORKERS} threads",
        runs=runs, steps=steps, horizon_s=horizon, block=BLOCK, workers=WORKERS,
        run_steps_per_s=runs * steps / wall,
        ms_spectral_radius=ms_radius,
        vectorisation_speedup=loop_estimate / wall,
        noise_share_of_time=1.0 - t_slice_nn / t_slice,
        thread_speedup_2_vs_1=t_slice_1thread / t_slice,
        runs_settled_fraction=float(np.mean(np.all(finite, axis=1))),
        mean_settling_time_v_theta_omega_s=[
            float(np.mean(settle[finite[:, c], c])) if finite[:, c].any() else None for c in range(3)
        ],
        theta_consensus_mean_std=[float(np.mean(theta_inf)), float(np.std(theta_inf))],
        cpus=os.cpu_count(),
        limit="the block threads contend for the GIL (many short numpy calls per sample; "
        "thread speed-up of a slice above, and compare the 2-process row), then the Gaussian "
        "noise draws (share above) and the elementwise passes over (runs x agents x states) in "
        f"each of the {steps} samples",
    )
    _MEASURED["threads_wall_s"] = wall


def test_monte_carlo_networked_processes(
    benchmark: Any, robot: dict[str, Any], ms_radius: float, request: pytest.FixtureRequest,
    record: Any,
) -> None:
    """The same Monte Carlo as 2 processes of half the runs each (independent seeded streams)."""
    from joblib import Parallel, delayed

    r = robot
    runs = int(request.config.getoption("--mc-runs"))
    horizon = float(request.config.getoption("--mc-horizon"))
    kw = {**_kwargs(r), "workers": 1}
    args = (r["A"], r["B"], r["K"], r["adjacency"], r["x0"])
    seeds = [int(c.generate_state(1)[0]) for c in np.random.SeedSequence(SEED).spawn(WORKERS)]
    shares = [runs // WORKERS + (i < runs % WORKERS) for i in range(WORKERS)]

    def run() -> list[Any]:
        return list(
            Parallel(n_jobs=WORKERS)(
                delayed(simulate_network)(*args, horizon=horizon, runs=n, seed=sd, **kw)
                for n, sd in zip(shares, seeds, strict=True)
            )
        )

    parts = benchmark.pedantic(run, rounds=1, iterations=1, warmup_rounds=0)
    wall = float(benchmark.stats.stats.mean)
    settle = np.concatenate([p.settling_time for p in parts])
    assert settle.shape == (runs, 3)
    finite = np.isfinite(settle)
    theta_inf = np.concatenate([p.consensus_value()[:, 1] for p in parts])
    threads = _MEASURED.get("threads_wall_s")
    record(
        wall, TARGET_S, "<=",
        f"the same Monte Carlo ({runs} runs x {horizon:g} s) as {WORKERS} processes of "
        f"{shares[0]} runs (joblib; worker start-up included): wall seconds",
        runs=runs, processes=WORKERS, run_steps_per_s=runs * int(round(horizon / r["T"])) / wall,
        speedup_vs_threads_row=None if threads is None else threads / wall,
        ms_spectral_radius=ms_radius,
        runs_settled_fraction=float(np.mean(np.all(finite, axis=1))),
        theta_consensus_mean_std=[float(np.mean(theta_inf)), float(np.std(theta_inf))],
        limit="one core per process: the Gaussian noise draws and the elementwise passes per "
        "sample (see test_monte_carlo_networked)",
    )
