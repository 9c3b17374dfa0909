"""Monte Carlo of the networked system: 10^4 runs of the five-robot example of Fan et al.

Each run is 300 s at ``T = 0.01`` (30 000 samples) of
:func:`consensus_verify.sim.networked.simulate_network`: random delays in
``(0, T]`` (case A, uniform, tabulated to 1024 levels), packet loss ``1 - eta =
0.1``, continuous white noise of intensity ``1e-5`` through ``G`` (exact Van Loan
increments), common events (Fan et al.'s model: one delay and one reception per
sample for the network) -- vectorised over the runs, blocks of runs on 2
threads, the Gaussian increments drawn a chunk of samples at a time.  Statistics
(settling times, final states) are accumulated as the run goes; no trajectory is
stored.

Target: the run reaches at least half of the machine's *random-number limit*,
measured in the same run: the Gaussian increments (``runs x steps x N x rank``
standard normals, numpy's PCG64 ``standard_normal(out=...)`` in the chunk shape
the simulator uses) and the event draws (one level and one reception per sample
and run), drawn alone on the same 2 threads, extrapolated from a slice.  The
ratio is ``t_rng / t_wall`` (1 = the simulation costs no more than drawing its
random numbers).  Also measured: the state update alone (the same loop without
noise, a slice extrapolated), one thread (thread speed-up), and the peak memory
(target <= 2 GiB).  (A compiled numba loop of the same recursion was tried: it
gained 1.0-1.3x on this benchmark, below the project's 3x bar, and was dropped.)

The gain is the notes' certified case-A gain ``K = [[0.107, -0.109, -0.061],
[0.107, 0.109, 0.061]]`` (section I); the setup checks that it is mean-square
stabilising for this loss rate and delay range by the exact test
(:func:`consensus_verify.ads.ms_spectral_radius` of the reduced subsystem,
``lambda = 5``) -- a correctness check, not a timing assertion.

A second row runs the same Monte Carlo as 2 processes of half the runs
(independent seeded streams; statistically the same experiment, not the same
draws).  ``--mc-runs`` / ``--mc-horizon`` shrink the run for a smoke test.
"""

from __future__ import annotations

import os
import resource
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
import pytest

from consensus_verify.ads import ms_spectral_radius
from consensus_verify.sim.networked import (
    _CHUNK,
    _NOISE_CHUNK,
    _noise_factor,
    discrete_noise_covariance,
    simulate_network,
)
from consensus_verify.synthesis.sampled_hinf import SampledConsensusProblem

TARGET_S = 60.0  # the processes row: wall seconds
TARGET_FRACTION = 0.5  # of the random-number limit
PEAK_MEMORY_GIB = 2.0
RNG_SLICE = 1 / 20  # fraction of the random numbers drawn alone to measure their rate
WORKERS = 2  # "on 2 cores"
BLOCK = 1250  # runs per block: 8 blocks of 10^4 runs share 2 threads evenly; a block's arrays stay in cache
SLICE_STEPS = 1024  # steps of the side-by-side slices (long enough that set-up costs do not dominate)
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


def _rng_limit_seconds(runs: int, steps: int, n_agents: int, rank: int, levels: int) -> tuple[float, float]:
    """Seconds to draw the Monte Carlo's random numbers alone on WORKERS threads (a slice, extrapolated).

    The same generator (PCG64 via ``default_rng``), calls and chunk shapes as the
    simulator: per block and chunk of samples, ``integers`` (delay levels) and
    ``random`` (receptions) of shape ``(chunk, block)`` and ``standard_normal(out=)``
    of shape ``(chunk, rank, N * block)``.  Returns ``(seconds, normals per second)``.
    """
    blocks = [min(BLOCK, runs - r0) for r0 in range(0, runs, BLOCK)]
    chunks = max(1, int(round(steps * RNG_SLICE / _CHUNK)))
    drawn_steps = chunks * _CHUNK

    def job(b: int) -> tuple[float, int]:
        rng = np.random.default_rng(SEED + b)
        R = blocks[b]
        buf = np.empty((_NOISE_CHUNK, rank, n_agents * R))
        t0 = time.perf_counter()
        for _ in range(chunks):
            rng.integers(0, levels, size=(_CHUNK, R))
            rng.random(size=(_CHUNK, R))
            for _ in range(_CHUNK // _NOISE_CHUNK):
                rng.standard_normal(out=buf)
        return time.perf_counter() - t0, buf.size * chunks * (_CHUNK // _NOISE_CHUNK)

    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=WORKERS) as pool:
        parts = list(pool.map(job, range(len(blocks))))
    wall = time.perf_counter() - t0
    normals = sum(n for _, n in parts)
    return wall * steps / drawn_steps, normals / wall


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
    rank = _noise_factor(discrete_noise_covariance(r["A"], r["G"], r["noise_intensity"], r["T"])).shape[1]
    N = r["adjacency"].shape[0]

    res = benchmark.pedantic(
        lambda: simulate_network(*args, horizon=horizon, runs=runs, seed=SEED, **kw),
        rounds=1, iterations=1, warmup_rounds=0,
    )
    wall = float(benchmark.stats.stats.mean)
    peak_gib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * (1 if sys.platform == "darwin" else 1024) / 2**30
    # side by side: the random numbers alone, and slices of the same simulation
    t_rng, normals_per_s = _rng_limit_seconds(runs, steps, N, rank, 1024)
    sl = min(SLICE_STEPS, steps)
    sl_runs = min(runs, BLOCK * WORKERS)
    scale = (runs * steps) / (sl_runs * sl)

    def timed(**over: Any) -> float:
        t0 = time.perf_counter()
        simulate_network(*args, steps=sl, runs=sl_runs, seed=SEED, **{**kw, **over})
        return time.perf_counter() - t0

    t_slice = timed() * scale
    t_update = timed(noise_intensity=None) * scale
    t_1thread = timed(workers=1) * scale
    settle = res.settling_time  # (runs, 3): v, theta, omega
    finite = np.isfinite(settle)
    theta_inf = res.consensus_value()[:, 1]
    record(
        t_rng / wall, TARGET_FRACTION, ">=",
        f"Monte Carlo, {runs} runs x {horizon:g} s at T = {r['T']:g} (five robots, random delay, "
        f"loss {1 - r['eta']:.2g}, noise) on {WORKERS} threads: fraction of the random-number limit "
        "(time to draw its random numbers alone / wall time)",
        runs=runs, steps=steps, horizon_s=horizon, block=BLOCK, workers=WORKERS, wall_s=wall,
        wall_target_s=TARGET_S, run_steps_per_s=runs * steps / wall,
        normals_needed=runs * steps * N * rank, normals_per_s_measured=normals_per_s,
        rng_limit_s=t_rng, state_update_alone_s=t_update,  # (the no-noise run still draws the events)
        state_update_run_steps_per_s=runs * steps / t_update,
        fraction_of_rng_plus_update_limit=(t_rng + t_update) / wall,
        slice_extrapolated_s=t_slice,
        thread_speedup_2_vs_1=t_1thread / t_slice,
        peak_memory_gib=peak_gib, peak_memory_target_gib=PEAK_MEMORY_GIB,
        peak_memory_met=bool(peak_gib <= PEAK_MEMORY_GIB),
        ms_spectral_radius=ms_radius,
        runs_settled_fraction=float(np.mean(np.all(finite, axis=1))),
        mean_settling_time_v_theta_omega_s=[
            float(np.mean(settle[finite[:, c], c])) if finite[:, c].any() else None for c in range(3)
        ],
        theta_consensus_mean_std=[float(np.mean(theta_inf)), float(np.std(theta_inf))],
        cpus=os.cpu_count(),
        limit="the Gaussian increments: N x rank standard normals per sample and run (PCG64 "
        "ziggurat); then the ~15 array passes per sample over (states, agents, runs)",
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
