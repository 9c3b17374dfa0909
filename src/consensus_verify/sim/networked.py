"""Exact sampled simulation of a consensus network with random delay, packet loss and noise.

``N`` identical agents ``x_i' = A x_i + B u_i + G xi_i`` run the delayed protocol
(Fan et al., eq. (3))

.. math::

    u_i = K \\sum_j a_{ij} (x_j - x_i) \\quad (= -(L \\otimes K) x),

computed at the sampling instants ``kT`` and applied through a zero-order hold
after a network delay; a lost packet leaves the actuator holding its last input.
The simulation is *exact at the samples* for the drawn delays (no ODE solver):

.. math::

    x_i(k+1) = A_d x_i(k) + B_T h_i(k) + B_0(\\tau') s_i(k) (a_i(k) - h_i(k)) + w_i(k),
    \\qquad h_i(k+1) = h_i(k) + s_i(k) (a_i(k) - h_i(k)),

with ``h_i`` the held input, ``a_i(k)`` the packet that arrives in
``[kT, (k+1)T)`` (``u_i(k)`` for a short delay, ``u_i(k-(m-1))`` for case
``m``), ``s_i(k) in {0, 1}`` its reception and :math:`B_0(\\tau')` from
:func:`consensus_verify.sampled.discretize_delayed` (eqs. (8), (9), (12); this is
``A_d x + B_0 a + B_1 h`` on reception and ``A_d x + B_T h`` on a loss).

Events
------
* ``events="common"`` (Fan et al.'s theory, notes C): one delay ``tau_k`` and
  one reception ``s(k)`` per sample for the whole network (the network acts as
  one switch);
* ``events="independent"``: every agent's actuator draws its own delay and
  reception (what a per-node network simulator such as TrueTime does); the
  reduction to ``N - 1`` decoupled subsystems then no longer holds.

Delays are i.i.d. per sample, uniform on the range by default.  **Delay
tabulation** (the choice made for speed, ``delay_levels``, default 1024): the
range is split into ``delay_levels`` equal cells and the delay is drawn uniformly
among the cell midpoints (strictly inside the range, so open ends are respected);
``B_0`` is precomputed for each level, and the dynamics are exact for the drawn
delay.  ``delay_levels=None`` draws continuous delays and computes ``B_0(tau)``
per sample with a batched Van Loan exponential (exact, much slower: use it for
few runs).

Noise
-----
``noise_intensity = Q`` (a ``q x q`` PSD matrix, or a scalar meaning ``Q I``) is
continuous white noise, ``E xi(t) xi(s)^T = Q delta(t - s)``, independent across
agents.  Its exact discrete effect over one period is
``w_i(k) ~ N(0, W_d)``, ``W_d = int_0^T e^{As} G Q G^T e^{A^T s} ds`` (Van Loan,
1978), i.i.d. over agents and samples.  ``noise=`` passes explicit increments
``w`` of shape ``(steps, runs, N, n)`` instead (used to compare models on the
same realisation).

Performance
-----------
Everything is vectorised over the Monte Carlo runs (arrays ``(runs, N, n)``).
Only the time loop is Python; the Gaussian increments are drawn a chunk of
samples at a time into one buffer (``standard_normal(out=...)``) and mapped
through the noise factor in one batched product.  The run is limited by those
draws (bench_monte_carlo.py measures the fraction of that limit reached; a
compiled loop was tried and gained only ~1.0-1.3x, below the project's 3x bar).  Statistics (spread,
settling times, final states) are accumulated as the run goes; only
``store="all"`` keeps trajectories.  Randomness comes from ``numpy`` Generators
seeded from ``seed``, with separate child streams for events and noise, so
:func:`sample_events` with the same seed reproduces the events of a run.

Convergence time (defined)
--------------------------
For each run and state coordinate ``c``, the disagreement is
``spread_c(k) = max_i x_ic(k) - min_i x_ic(k)``; the settling time is
``T (k* + 1)`` with ``k*`` the last sample at which
``spread_c(k) > settle_fraction * spread_c(0)`` (default 2 %): the time after
which the agents' disagreement in that coordinate stays below 2 % of its
initial value for the rest of the horizon.  It is ``0`` if ``spread_c(0) = 0``
and ``inf`` if the final sample still exceeds the threshold.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Literal

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from .._validation import (
    FloatArray,
    as_matrix,
    as_square_matrix,
    check_positive,
    check_probability,
)
from ..closed_loop import delay_case_of_range
from ..graphs import has_spanning_tree, laplacian, reduction_matrix
from ..sampled import delay_case, discretize_delayed

__all__ = [
    "NetworkEvents",
    "NetworkedSimResult",
    "sample_events",
    "discrete_noise_covariance",
    "simulate_network",
    "simulate_reduced",
    "simulate_decoupled",
    "reduce_state",
    "settling_times",
]

EventKind = Literal["common", "independent"]
Store = Literal["all", "spread", "final"]

#: Steps of events drawn at once (chunking does not change the random streams' use).
_CHUNK = 256
#: samples of Gaussian increments drawn at once (a buffer of
#: ``_NOISE_CHUNK x rank x N x block`` doubles that stays in cache)
_NOISE_CHUNK = 16


# =============================================================================================
# events
# =============================================================================================


@dataclass(frozen=True, eq=False)
class NetworkEvents:
    """Delays and receptions of a simulation (shape ``(steps, runs)`` common, ``(steps, runs, N)`` independent).

    ``tau`` are total delays (seconds) in ``tau_range``; ``received`` booleans;
    ``level`` the delay-table indices (``None`` for continuous delays) into
    ``levels``; ``kind`` is ``"common"`` or ``"independent"``.
    """

    tau: FloatArray
    received: NDArray[np.bool_]
    kind: str
    tau_range: tuple[float, float]
    T: float
    level: NDArray[np.intp] | None = None
    levels: FloatArray | None = None

    @property
    def steps(self) -> int:
        return int(self.tau.shape[0])

    @property
    def runs(self) -> int:
        return int(self.tau.shape[1])


def _delay_levels(tau_range: tuple[float, float], n_levels: int) -> FloatArray:
    lo, hi = tau_range
    if lo == hi:  # a fixed delay: one level
        return np.array([lo], dtype=float)
    edges = np.linspace(lo, hi, n_levels + 1)
    return np.asarray(0.5 * (edges[:-1] + edges[1:]), dtype=float)


class _EventSource:
    """Draws events chunk by chunk from a Generator (or replays given ones)."""

    def __init__(
        self,
        rng: np.random.Generator | None,
        events: NetworkEvents | None,
        steps: int,
        runs: int,
        n_agents: int,
        kind: str,
        tau_range: tuple[float, float],
        eta: float,
        levels: FloatArray | None,
    ) -> None:
        self.rng, self.events = rng, events
        self.steps, self.runs, self.N = steps, runs, n_agents
        self.kind, self.eta, self.levels = kind, eta, levels
        self.lo, self.hi = tau_range
        self._buf: tuple[NDArray[np.intp] | None, FloatArray, NDArray[np.bool_]] | None = None
        self._start = 0

    def _shape(self, k: int) -> tuple[int, ...]:
        # internal layout: runs last (common (k, R), independent (k, N, R))
        return (k, self.runs) if self.kind == "common" else (k, self.N, self.runs)

    def _draw(self, k0: int) -> None:
        assert self.rng is not None
        k = min(_CHUNK, self.steps - k0)
        shp = self._shape(k)
        if self.levels is not None and self.levels.shape[0] == 1:  # a fixed delay: nothing to draw
            lev = np.zeros(shp, dtype=np.intp)
            tau = np.full(shp, self.levels[0])
        elif self.levels is not None:
            lev = self.rng.integers(0, self.levels.shape[0], size=shp)
            tau = self.levels[lev]
        else:
            lev = None
            tau = (
                np.full(shp, self.lo) if self.lo == self.hi else self.rng.uniform(self.lo, self.hi, size=shp)
            )
            # a continuous uniform draw may hit a closed end only; keep open ends open
            tau = np.clip(tau, self.lo, self.hi)
        if self.eta == 1.0:  # loss-free: every packet arrives (no draw)
            rec = np.ones(shp, dtype=bool)
        else:
            rec = self.rng.random(size=shp) < self.eta
        self._buf = (lev, tau, rec)
        self._start = k0

    def get(self, k: int) -> tuple[NDArray[np.intp] | None, FloatArray, NDArray[np.bool_]]:
        if self.events is not None:
            ev = self.events
            lev_k = None if ev.level is None else ev.level[k]
            tau_k, rec_k = ev.tau[k], ev.received[k]
            if ev.kind != "common":  # public layout (steps, runs, N) -> internal (N, R)
                lev_k = None if lev_k is None else lev_k.T
                tau_k, rec_k = tau_k.T, rec_k.T
            return lev_k, tau_k, rec_k
        if self._buf is None or not self._start <= k < self._start + self._buf[1].shape[0]:
            self._draw(k)
        assert self._buf is not None
        i = k - self._start
        lev, tau, rec = self._buf
        return (None if lev is None else lev[i]), tau[i], rec[i]


def sample_events(
    steps: int,
    runs: int,
    n_agents: int,
    T: float,
    tau_range: Sequence[float] | float,
    eta: float,
    *,
    kind: EventKind = "common",
    delay_levels: int | None = 1024,
    seed: int | None = None,
    block: int = 2048,
) -> NetworkEvents:
    """Draw the events of a simulation: i.i.d. uniform delays and Bernoulli(``eta``) receptions.

    Uses the same random streams as :func:`simulate_network` with the same
    ``seed`` and ``block`` (events and noise have separate child streams per
    block of runs), so a run can be replayed through the reduced or decoupled models.
    """
    steps_i, runs_i, N = _check_counts(steps, runs, n_agents)
    TT = check_positive(T, "T")
    rng_tau = _check_tau_range(tau_range, TT)
    et = _check_eta(eta)
    if kind not in ("common", "independent"):
        raise ValueError(f"kind must be 'common' or 'independent', got {kind!r}")
    levels = None if delay_levels is None else _delay_levels(rng_tau, _check_levels(delay_levels))
    blk = _check_block(block)
    shp_pub = (steps_i, runs_i) if kind == "common" else (steps_i, runs_i, N)
    tau = np.empty(shp_pub)
    rec = np.empty(shp_pub, dtype=bool)
    lev = None if levels is None else np.empty(shp_pub, dtype=np.intp)
    for r0, r1, ev_rng, _ in _block_streams(seed, runs_i, blk):
        src = _EventSource(ev_rng, None, steps_i, r1 - r0, N, kind, rng_tau, et, levels)
        for k0 in range(0, steps_i, _CHUNK):
            src._draw(k0)
            assert src._buf is not None
            lv, tk, rk = src._buf
            n = tk.shape[0]
            if kind != "common":  # internal (k, N, R) -> public (k, R, N)
                tk, rk = np.swapaxes(tk, 1, 2), np.swapaxes(rk, 1, 2)
                lv = None if lv is None else np.swapaxes(lv, 1, 2)
            tau[k0 : k0 + n, r0:r1] = tk
            rec[k0 : k0 + n, r0:r1] = rk
            if lev is not None and lv is not None:
                lev[k0 : k0 + n, r0:r1] = lv
    return NetworkEvents(tau, rec, kind, rng_tau, TT, lev, levels)


#: Runs per block: each block has its own random streams (spawned from the seed, so
#: results depend on ``seed`` and ``block`` only, not on the number of worker threads)
#: and small enough arrays to stay in cache.
DEFAULT_BLOCK = 2048


def _check_block(block: int) -> int:
    if not isinstance(block, int | np.integer) or int(block) < 1:
        raise ValueError(f"block must be a positive integer, got {block!r}")
    return int(block)


def _block_streams(
    seed: int | None, runs: int, block: int
) -> list[tuple[int, int, np.random.Generator, np.random.Generator]]:
    """``(r0, r1, event_rng, noise_rng)`` per block of runs, from ``SeedSequence(seed)``."""
    nb = (runs + block - 1) // block
    out = []
    for b, ss in enumerate(np.random.SeedSequence(seed).spawn(nb)):
        ev_ss, nz_ss = ss.spawn(2)
        out.append(
            (b * block, min(runs, (b + 1) * block), np.random.default_rng(ev_ss), np.random.default_rng(nz_ss))
        )
    return out


def _check_counts(steps: int, runs: int, n_agents: int) -> tuple[int, int, int]:
    for name, v, lo in (("steps", steps, 1), ("runs", runs, 1), ("n_agents", n_agents, 1)):
        if not isinstance(v, int | np.integer) or int(v) < lo:
            raise ValueError(f"{name} must be an integer >= {lo}, got {v!r}")
    return int(steps), int(runs), int(n_agents)


def _check_levels(n: int) -> int:
    if not isinstance(n, int | np.integer) or int(n) < 1:
        raise ValueError(f"delay_levels must be a positive integer or None, got {n!r}")
    return int(n)


def _check_tau_range(tau_range: Sequence[float] | float, T: float) -> tuple[float, float]:
    """``(tau_min, tau_max)`` of one delay case; a scalar or ``(tau, tau)`` is a fixed delay."""
    if np.ndim(tau_range) == 0:
        tau = check_positive(tau_range, "tau (fixed delay)", allow_zero=True)  # type: ignore[arg-type]
        rng = (tau, tau)
    else:
        seq = tuple(tau_range)  # type: ignore[arg-type]
        if len(seq) != 2:
            raise ValueError(f"tau_range must be a pair (tau_min, tau_max) or one delay, got {tau_range!r}")
        rng = (float(seq[0]), float(seq[1]))
    _delay_case(rng, T)  # validates: one delay case, tau_min <= tau_max
    return rng


def _delay_case(tau_range: tuple[float, float], T: float) -> int:
    """Delay case ``m`` of a range (:func:`consensus_verify.closed_loop.delay_case_of_range`).

    A degenerate range ``tau_min == tau_max`` is a fixed delay: its case is
    :func:`consensus_verify.sampled.delay_case` of that delay (``tau = 0``, no
    delay, is case 1).
    """
    lo, hi = tau_range
    if lo == hi:
        tau = check_positive(lo, "tau (fixed delay)", allow_zero=True)
        return delay_case(tau, T)[0]
    return delay_case_of_range(tau_range, T)[0]


def _check_eta(eta: float) -> float:
    """The reception rate ``eta`` in ``(0, 1]``; ``eta = 1`` is a loss-free network."""
    if isinstance(eta, int | float | np.integer | np.floating) and eta == 1:
        return 1.0
    return check_probability(eta, "eta (reception rate, in (0, 1]; 1 = no loss)")


# =============================================================================================
# noise
# =============================================================================================


def discrete_noise_covariance(A: ArrayLike, G: ArrayLike, Q: ArrayLike | float, T: float) -> FloatArray:
    """``W_d = int_0^T e^{As} G Q G^T e^{A^T s} ds`` by Van Loan's block exponential.

    The covariance of ``int_0^T e^{A(T-s)} G dbeta(s)`` for white noise of
    intensity ``Q`` (``E xi xi^T = Q delta``): with
    ``expm(T [[-A, G Q G^T], [0, A^T]]) = [[., F12], [0, F22]]``, ``W_d = F22^T F12``.
    """
    Am = as_square_matrix(A, "A")
    n = Am.shape[0]
    Gm = as_matrix(G, "G", rows=n)
    q = Gm.shape[1]
    Qm = _as_intensity(Q, q)
    TT = check_positive(T, "T")
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -Am
    M[:n, n:] = Gm @ Qm @ Gm.T
    M[n:, n:] = Am.T
    E = scipy.linalg.expm(M * TT)
    W = E[n:, n:].T @ E[:n, n:]
    return np.asarray(0.5 * (W + W.T), dtype=float)


def _as_intensity(Q: ArrayLike | float, q: int) -> FloatArray:
    Qa = np.asarray(Q, dtype=float)
    if Qa.ndim == 0:
        Qm = float(check_positive(float(Qa), "noise_intensity", allow_zero=True)) * np.eye(q)
    else:
        Qm = as_square_matrix(Qa, "noise_intensity", size=q)
        if np.max(np.abs(Qm - Qm.T)) > 1e-12 * max(1.0, float(np.abs(Qm).max())):
            raise ValueError("noise_intensity must be symmetric")
        if np.linalg.eigvalsh(0.5 * (Qm + Qm.T))[0] < -1e-12 * max(1.0, float(np.abs(Qm).max())):
            raise ValueError("noise_intensity must be positive semidefinite")
    return Qm


def _noise_factor(W: FloatArray) -> FloatArray:
    """``F`` with ``F F^T = W`` and as few columns as the numerical rank (eigen-factor)."""
    w, V = np.linalg.eigh(W)
    keep = w > 1e-14 * max(float(w[-1]), np.finfo(float).tiny)
    return np.asarray(V[:, keep] * np.sqrt(w[keep])[None, :], dtype=float)


# =============================================================================================
# results
# =============================================================================================


@dataclass(frozen=True, eq=False)
class NetworkedSimResult:
    """Output of a networked simulation.

    ``t``: saved sample times (every ``decimate``-th sample, ``0`` and the final
    time included); ``x``: states ``(runs, len(t), N, n)`` if ``store="all"``;
    ``spread``: disagreement ``max_i x_ic - min_i x_ic``, ``(runs, len(t), n)``
    (``store`` in ``("all", "spread")``); ``final``: ``(runs, N, n)`` at the last
    sample; ``held``: the held inputs at the end ``(runs, N, p)``;
    ``settling_time``: ``(runs, n)`` seconds (module docstring); ``events``: the
    events if they were given or requested (``keep_events=True``).
    """

    t: FloatArray
    x: FloatArray | None
    spread: FloatArray | None
    final: FloatArray
    held: FloatArray
    settling_time: FloatArray
    settle_fraction: float
    events: NetworkEvents | None
    T: float

    def consensus_value(self) -> FloatArray:
        """Mean over agents of the final states, ``(runs, n)``."""
        return np.asarray(self.final.mean(axis=1), dtype=float)


def settling_times(spread: ArrayLike, T: float, fraction: float = 0.02) -> FloatArray:
    """Settling times from a disagreement history ``spread`` ``(runs, steps + 1, n)`` sampled every ``T``.

    The module's definition: ``T (k* + 1)`` with ``k*`` the last sample with
    ``spread(k) > fraction * spread(0)``; ``0`` if ``spread(0) = 0``, ``inf`` if the
    final sample exceeds.
    """
    S = np.asarray(spread, dtype=float)
    if S.ndim != 3:
        raise ValueError(f"spread must have shape (runs, steps + 1, n), got {S.shape}")
    thr = fraction * S[:, :1, :]
    above = S > thr
    K = S.shape[1]
    idx = np.where(above.any(axis=1), K - 1 - np.argmax(above[:, ::-1, :], axis=1), -1)
    out = (idx + 1) * float(T)
    out = np.where(idx == K - 1, np.inf, out)
    return np.asarray(np.where(S[:, 0, :] == 0, 0.0, out), dtype=float)


# =============================================================================================
# the simulator core
# =============================================================================================


def _tables(
    A: FloatArray, B: FloatArray, T: float, levels: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, int]:
    """``Ad``, ``BT`` (from :func:`discretize_delayed`), ``B0`` per delay level ``(n, p, L)``, case ``m``.

    The table is one batched Van Loan exponential (:func:`_b0_exact`), the same
    formula as :func:`consensus_verify.sampled.discretize_delayed` (the tests
    compare them to round-off).
    """
    d0 = discretize_delayed(A, B, T, float(levels[0]))
    m = d0.m
    if discretize_delayed(A, B, T, float(levels[-1])).m != m:  # pragma: no cover - range check
        raise ValueError("delay levels lie in different delay cases")
    return d0.Ad, d0.BT, _b0_exact(A, B, T, m, levels), m


def _b0_exact(A: FloatArray, B: FloatArray, T: float, m: int, tau: FloatArray) -> FloatArray:
    """``B0(tau') = int_0^{T - tau'} e^{As} ds B`` for an array of delays: ``(n, p) + tau.shape`` (batched Van Loan)."""
    n, p = B.shape
    frac = np.clip(tau - (m - 1) * T, 0.0, T)
    h = (T - frac).ravel()
    M = np.zeros((h.shape[0], n + p, n + p))
    M[:, :n, :n] = A[None] * h[:, None, None]
    M[:, :n, n:] = B[None] * h[:, None, None]
    E = scipy.linalg.expm(M)[:, :n, n:]  # (count, n, p)
    out = np.moveaxis(E, 0, -1).reshape((n, p) + tau.shape)
    return np.ascontiguousarray(out, dtype=float)


def _run_block(
    A: FloatArray,
    B: FloatArray,
    K: FloatArray,
    coupling: FloatArray,
    x0: FloatArray,
    T: float,
    steps: int,
    tau_range: tuple[float, float],
    eta: float,
    kind: str,
    events: NetworkEvents | None,
    ev_rng: np.random.Generator | None,
    noise_rng: np.random.Generator | None,
    levels: FloatArray | None,
    tables: tuple[FloatArray, FloatArray, FloatArray] | None,
    noise_factor: FloatArray | None,
    noise: FloatArray | None,
    h0: str | FloatArray,
    store: str,
    decimate: int,
    settle_fraction: float,
    keep_events: bool,
) -> NetworkedSimResult:
    """The time loop for one block of runs.  Internal layout: runs LAST (``(N*n, R)``), so that every
    operation is one BLAS product or one contiguous elementwise pass over the runs."""
    R, N, n = x0.shape
    p = B.shape[1]
    m = _delay_case(tau_range, T)
    if tables is not None:
        Ad, BT, tabT = tables
    else:
        d0 = discretize_delayed(A, B, T, (m - 1) * T + 0.5 * T)
        Ad, BT, tabT = d0.Ad, d0.BT, None
    src = _EventSource(ev_rng if events is None else None, events, steps, R, N, kind, tau_range, eta, levels)
    # Layout: state S = [x; h] of shape (n + p, N, R) -- coordinates first, runs last.
    # Ad/BT act on the leading axis (one BLAS product for all agents and runs), the
    # coupling on the agent axis (a batched product), everything else is elementwise
    # on contiguous runs.
    AB = np.hstack([Ad, BT])  # (n, n + p)
    S = np.empty((n + p, N, R))
    S[:n] = x0.transpose(2, 1, 0)
    if isinstance(h0, np.ndarray):
        S[n:] = np.broadcast_to(h0, (R, N, p)).transpose(2, 1, 0)
    elif h0 == "zero":
        S[n:] = 0.0
    else:
        S[n:] = (K @ np.matmul(coupling, S[:n]).reshape(n, N * R)).reshape(p, N, R)
    reg = [S[n:].copy() for _ in range(m - 1)]  # in-flight register, newest first
    save_idx = list(range(0, steps + 1, decimate))
    if save_idx[-1] != steps:
        save_idx.append(steps)
    nsave = len(save_idx)
    xs_store = np.empty((nsave, n, N, R)) if store == "all" else None
    sp_store = np.empty((nsave, n, R)) if store in ("all", "spread") else None
    spread = np.empty((n, R))
    lo_buf = np.empty((n, R))

    def spread_of(St: FloatArray) -> FloatArray:
        np.maximum.reduce(St[:n], axis=1, out=spread)
        np.minimum.reduce(St[:n], axis=1, out=lo_buf)
        spread[...] -= lo_buf
        return spread

    spread0 = spread_of(S).copy()
    thr = settle_fraction * spread0
    # k* (module docstring): the last sample with spread > threshold; sample 0 counts
    last_above = np.where(spread0 > thr, 0, -1).astype(np.int64)
    above = np.empty((n, R), dtype=bool)
    si = 0

    def record(k: int, St: FloatArray, sp: FloatArray) -> None:
        nonlocal si
        if si < nsave and save_idx[si] == k:
            if xs_store is not None:
                xs_store[si] = St[:n]
            if sp_store is not None:
                sp_store[si] = sp
            si += 1

    record(0, S, spread0)
    ev_shape = (steps, R) if kind == "common" else (steps, N, R)
    rec_tau = np.empty(ev_shape) if keep_events else None
    rec_rec = np.empty(ev_shape, dtype=bool) if keep_events else None
    rec_lev = np.empty(ev_shape, dtype=np.intp) if (keep_events and levels is not None) else None
    S2 = np.empty_like(S)  # double buffer
    tmp = np.empty((n, N, R))
    MX = np.empty((n, N, R))
    U = np.empty((p, N, R))
    F = noise_factor
    wbuf = None
    inc = None
    if F is not None:
        assert noise_rng is not None
        # Gaussian increments drawn _NOISE_CHUNK samples at a time into one buffer (the same
        # numbers, in the same order, as one draw per sample) and mapped through F in one
        # batched product per chunk
        wbuf = np.empty((min(_NOISE_CHUNK, steps), F.shape[1], N * R))
        inc = np.empty((min(_NOISE_CHUNK, steps), n, N * R))
    for k in range(steps):
        lev, tau, received = src.get(k)
        if rec_tau is not None and rec_rec is not None:
            rec_tau[k] = tau
            rec_rec[k] = received
            if rec_lev is not None and lev is not None:
                rec_lev[k] = lev
        X, H = S[:n], S[n:]
        # u(k) = K sum_j M_ij x_j(k)
        np.matmul(coupling, X, out=MX)
        np.matmul(K, MX.reshape(n, N * R), out=U.reshape(p, N * R))
        if m == 1:
            arriving = U
        else:
            arriving = reg[-1]
            reg = [U.copy()] + reg[:-1]
        # x(k+1) = Ad x + BT h + B0(tau') D,  D = s (arriving - h),  h(k+1) = h + D
        Xn, Hn = S2[:n], S2[n:]
        np.matmul(AB, S.reshape(n + p, N * R), out=Xn.reshape(n, N * R))
        np.subtract(arriving, H, out=Hn)
        Hn *= received  # broadcasts (R,) common / (N, R) independent
        if tabT is not None:
            assert lev is not None
            B0 = np.take(tabT, lev, axis=2)  # (n, p, R) common, (n, p, N, R) independent
        else:
            B0 = _b0_exact(A, B, T, m, np.asarray(tau, dtype=float))
        for j in range(p):
            if kind == "common":
                np.multiply(B0[:, j, None, :], Hn[j], out=tmp)
            else:
                np.multiply(B0[:, j], Hn[j], out=tmp)
            Xn += tmp
        if noise is not None:
            Xn += noise[k]
        elif F is not None and wbuf is not None and inc is not None:
            j = k % _NOISE_CHUNK
            if j == 0:
                kc = min(_NOISE_CHUNK, steps - k)
                assert noise_rng is not None
                noise_rng.standard_normal(out=wbuf[:kc])
                np.matmul(F, wbuf[:kc], out=inc[:kc])
            Xn += inc[j].reshape(n, N, R)
        Hn += H
        S, S2 = S2, S
        sp = spread_of(S)
        np.greater(sp, thr, out=above)
        np.copyto(last_above, k + 1, where=above)
        record(k + 1, S, sp)
    settle = (last_above + 1) * T
    settle = np.where(last_above == steps, np.inf, settle)
    settle = np.where(spread0 == 0, 0.0, settle).T  # (R, n)
    ev_out = events
    if rec_tau is not None and rec_rec is not None and events is None:
        if kind != "common":
            rec_tau = np.ascontiguousarray(np.swapaxes(rec_tau, 1, 2))
            rec_rec = np.ascontiguousarray(np.swapaxes(rec_rec, 1, 2))
            rec_lev = None if rec_lev is None else np.ascontiguousarray(np.swapaxes(rec_lev, 1, 2))
        ev_out = NetworkEvents(rec_tau, rec_rec, kind, tau_range, T, rec_lev, levels)
    return NetworkedSimResult(
        t=np.asarray(save_idx, dtype=float) * T,
        x=None if xs_store is None else np.ascontiguousarray(xs_store.transpose(3, 0, 2, 1)),
        spread=None if sp_store is None else np.ascontiguousarray(sp_store.transpose(2, 0, 1)),
        final=np.ascontiguousarray(S[:n].transpose(2, 1, 0)),
        held=np.ascontiguousarray(S[n:].transpose(2, 1, 0)),
        settling_time=np.asarray(settle, dtype=np.float64),
        settle_fraction=settle_fraction,
        events=ev_out,
        T=T,
    )


def _slice_events(ev: NetworkEvents, r0: int, r1: int) -> NetworkEvents:
    return NetworkEvents(
        ev.tau[:, r0:r1], ev.received[:, r0:r1], ev.kind, ev.tau_range, ev.T,
        None if ev.level is None else ev.level[:, r0:r1], ev.levels,
    )


def _concat_events(parts: list[NetworkEvents | None]) -> NetworkEvents | None:
    if any(e is None for e in parts):
        return None
    ps = [e for e in parts if e is not None]
    e0 = ps[0]
    lev = None if e0.level is None else np.concatenate([e.level for e in ps if e.level is not None], axis=1)
    return NetworkEvents(
        np.concatenate([e.tau for e in ps], axis=1), np.concatenate([e.received for e in ps], axis=1),
        e0.kind, e0.tau_range, e0.T, lev, e0.levels,
    )


def _core(
    A: FloatArray,
    B: FloatArray,
    K: FloatArray,
    coupling: FloatArray,
    x0: FloatArray,
    T: float,
    steps: int,
    tau_range: tuple[float, float],
    eta: float,
    kind: str,
    events: NetworkEvents | None,
    seed: int | None,
    delay_levels: int | None,
    noise_factor: FloatArray | None,
    noise: FloatArray | None,
    h0: str | FloatArray,
    store: str,
    decimate: int,
    settle_fraction: float,
    keep_events: bool,
    block: int = DEFAULT_BLOCK,
    workers: int | None = None,
) -> NetworkedSimResult:
    """Split the runs into blocks (own random streams each) and run them, threaded if ``workers > 1``."""
    R = x0.shape[0]
    if events is not None:
        levels = events.levels if events.level is not None else None
    else:
        levels = None if delay_levels is None else _delay_levels(tau_range, delay_levels)
    streams = _block_streams(seed, R, block)
    tables = None
    if levels is not None:
        Ad, BT, tabT, _ = _tables(A, B, T, levels)
        tables = (Ad, BT, tabT)

    def job(item: tuple[int, int, np.random.Generator, np.random.Generator]) -> NetworkedSimResult:
        r0, r1, ev_rng, nz_rng = item
        h0b = h0[r0:r1] if isinstance(h0, np.ndarray) and h0.ndim == 3 else h0
        return _run_block(
            A, B, K, coupling, x0[r0:r1], T, steps, tau_range, eta, kind,
            None if events is None else _slice_events(events, r0, r1),
            ev_rng, nz_rng, levels, tables, noise_factor,
            None if noise is None else noise[..., r0:r1],
            h0b, store, decimate, settle_fraction, keep_events,
        )

    nw = min(len(streams), os.cpu_count() or 1) if workers is None else max(1, int(workers))
    if nw > 1 and len(streams) > 1:
        with ThreadPoolExecutor(max_workers=nw) as pool:
            parts = list(pool.map(job, streams))
    else:
        parts = [job(it) for it in streams]
    if len(parts) == 1:
        return parts[0]

    def cat(name: str) -> FloatArray | None:
        vals = [getattr(pt, name) for pt in parts]
        return None if vals[0] is None else np.concatenate(vals, axis=0)

    final, held, settle = cat("final"), cat("held"), cat("settling_time")
    assert final is not None and held is not None and settle is not None
    return NetworkedSimResult(
        t=parts[0].t, x=cat("x"), spread=cat("spread"), final=final, held=held,
        settling_time=settle, settle_fraction=settle_fraction,
        events=events if events is not None else _concat_events([pt.events for pt in parts]),
        T=T,
    )


# =============================================================================================
# public simulators
# =============================================================================================


def _common_checks(
    A: ArrayLike,
    B: ArrayLike,
    K: ArrayLike,
    T: float,
    steps: int | None,
    horizon: float | None,
    eta: float,
    store: str,
    decimate: int,
    settle_fraction: float,
    h0: str,
) -> tuple[FloatArray, FloatArray, FloatArray, float, int, float]:
    Am = as_square_matrix(A, "A")
    n = Am.shape[0]
    Bm = as_matrix(B, "B", rows=n)
    Km = as_matrix(K, "K", rows=Bm.shape[1], cols=n)
    TT = check_positive(T, "T")
    if (steps is None) == (horizon is None):
        raise ValueError("give exactly one of steps and horizon")
    if steps is None:
        hz = check_positive(horizon, "horizon")
        nsteps = int(round(hz / TT))
        if nsteps < 1:
            raise ValueError(f"horizon = {hz} is shorter than one sampling period T = {TT}")
    else:
        if not isinstance(steps, int | np.integer) or int(steps) < 1:
            raise ValueError(f"steps must be an integer >= 1, got {steps!r}")
        nsteps = int(steps)
    et = _check_eta(eta)
    if store not in ("all", "spread", "final"):
        raise ValueError(f"store must be 'all', 'spread' or 'final', got {store!r}")
    if not isinstance(decimate, int | np.integer) or int(decimate) < 1:
        raise ValueError(f"decimate must be an integer >= 1, got {decimate!r}")
    sf = check_positive(settle_fraction, "settle_fraction")
    if h0 not in ("zero", "initial"):
        raise ValueError(f"h0 must be 'zero' or 'initial', got {h0!r}")
    del sf
    return Am, Bm, Km, TT, nsteps, et


def _initial(x0: ArrayLike, runs: int, N: int, n: int, name: str) -> FloatArray:
    X = np.asarray(x0, dtype=float)
    if not np.all(np.isfinite(X)):
        raise ValueError(f"{name} contains NaN or inf")
    if X.shape == (N, n):
        return np.broadcast_to(X, (runs, N, n)).copy()
    if X.shape == (runs, N, n):
        return X.copy()
    raise ValueError(f"{name} must have shape ({N}, {n}) or ({runs}, {N}, {n}), got {X.shape}")


def _check_events(ev: NetworkEvents, steps: int, runs: int, N: int, T: float, tau_range: tuple[float, float]) -> None:
    if not isinstance(ev, NetworkEvents):
        raise ValueError(f"events must be 'common', 'independent' or NetworkEvents, got {type(ev).__name__}")
    exp = (steps, runs) if ev.kind == "common" else (steps, runs, N)
    if ev.tau.shape != exp or ev.received.shape != exp:
        raise ValueError(f"events have shape {ev.tau.shape}, expected {exp} ({ev.kind} events)")
    if not np.isclose(ev.T, T, rtol=1e-12, atol=0):
        raise ValueError(f"events were drawn for T = {ev.T}, not T = {T}")
    lo, hi = tau_range
    if np.any(ev.tau < lo) or np.any(ev.tau > hi) or not np.all(np.isfinite(ev.tau)):
        bad = ev.tau[(ev.tau < lo) | (ev.tau > hi) | ~np.isfinite(ev.tau)]
        raise ValueError(
            f"event delays {np.unique(bad)[:5].tolist()} lie outside the case's delay range [{lo}, {hi}]"
        )


def _noise_setup(
    A: FloatArray,
    G: ArrayLike | None,
    noise_intensity: ArrayLike | float | None,
    noise: ArrayLike | None,
    T: float,
    steps: int,
    runs: int,
    N: int,
) -> tuple[FloatArray | None, FloatArray | None]:
    n = A.shape[0]
    if noise is not None and noise_intensity is not None:
        raise ValueError("give noise_intensity or explicit noise, not both")
    if noise is not None:
        W = np.asarray(noise, dtype=float)
        if W.shape != (steps, runs, N, n):
            raise ValueError(f"noise must have shape {(steps, runs, N, n)}, got {W.shape}")
        if not np.all(np.isfinite(W)):
            raise ValueError("noise contains NaN or inf")
        # internal layout (steps, n, N, R)
        return None, np.ascontiguousarray(W.transpose(0, 3, 2, 1))
    if noise_intensity is None:
        return None, None
    if G is None:
        raise ValueError("noise_intensity needs the noise input matrix G")
    Gm = as_matrix(G, "G", rows=n)
    Wd = discrete_noise_covariance(A, Gm, noise_intensity, T)
    F = _noise_factor(Wd)
    return (F if F.shape[1] > 0 else None), None


def simulate_network(
    A: ArrayLike,
    B: ArrayLike,
    K: ArrayLike,
    adjacency: ArrayLike,
    x0: ArrayLike,
    *,
    T: float,
    tau_range: Sequence[float] | float,
    eta: float,
    steps: int | None = None,
    horizon: float | None = None,
    runs: int = 1,
    events: EventKind | NetworkEvents = "common",
    G: ArrayLike | None = None,
    noise_intensity: ArrayLike | float | None = None,
    noise: ArrayLike | None = None,
    seed: int | None = None,
    delay_levels: int | None = 1024,
    h0: Literal["zero", "initial"] = "zero",
    store: Store = "spread",
    decimate: int = 1,
    settle_fraction: float = 0.02,
    keep_events: bool = False,
    block: int = DEFAULT_BLOCK,
    workers: int | None = None,
) -> NetworkedSimResult:
    """Simulate ``N`` agents under the delayed protocol (Fan et al., eq. (3)), exactly at the samples.

    Parameters
    ----------
    A, B, K : the agent and the protocol gain (``u_i = K sum_j a_ij (x_j - x_i)``)
    adjacency : ``N x N``, ``a_ij > 0`` if agent ``i`` receives from ``j``
    x0 : initial states ``(N, n)`` (all runs) or ``(runs, N, n)``
    T, tau_range, eta : sampling period, delay range (one delay case), reception rate.
        A fixed delay is ``tau_range=(tau, tau)`` or ``tau_range=tau`` (``0`` = no delay);
        ``eta = 1`` is a loss-free network (no reception is drawn)
    steps / horizon : number of samples, or the horizon in seconds (exactly one)
    runs : Monte Carlo runs (vectorised)
    events : ``"common"``, ``"independent"`` or a :class:`NetworkEvents` to replay
    G, noise_intensity : continuous white noise (module docstring); or ``noise``,
        explicit increments ``(steps, runs, N, n)``
    seed : seeds the event and noise streams
    delay_levels : delay tabulation (module docstring); ``None`` = continuous delays
    h0 : initial held input (and in-flight register): ``"zero"`` or ``"initial"``
        (``u(x0)``, as if a packet with ``x0`` had been applied)
    store : ``"all"`` (states + spread), ``"spread"`` or ``"final"``
    decimate : save every ``decimate``-th sample
    settle_fraction : threshold of the settling time (module docstring)
    keep_events : return the drawn events (memory ``steps x runs [x N]``)
    block : runs per block; each block has its own random streams (results depend
        on ``seed`` and ``block``, not on ``workers``)
    workers : threads running blocks in parallel (default: one per CPU, at most one per block)

    Raises ``ValueError`` for mis-shaped or non-finite data, a delay range that is
    not inside one delay case, ``eta`` outside ``(0, 1]``, a graph without a
    spanning tree, or replayed events whose delays lie outside ``tau_range``.
    """
    Am, Bm, Km, TT, nsteps, et = _common_checks(
        A, B, K, T, steps, horizon, eta, store, decimate, settle_fraction, h0
    )
    rng_tau = _check_tau_range(tau_range, TT)
    Lg = np.asarray(laplacian(adjacency), dtype=float)
    N = Lg.shape[0]
    if not has_spanning_tree(adjacency):
        raise ValueError("the communication graph has no directed spanning tree: consensus is impossible")
    if not isinstance(runs, int | np.integer) or int(runs) < 1:
        raise ValueError(f"runs must be an integer >= 1, got {runs!r}")
    R = int(runs)
    X0 = _initial(x0, R, N, Am.shape[0], "x0")
    ev, kind = _events_arg(events, nsteps, R, N, TT, rng_tau)
    if delay_levels is not None:
        _check_levels(delay_levels)
    F, W = _noise_setup(Am, G, noise_intensity, noise, TT, nsteps, R, N)
    return _core(
        Am, Bm, Km, -Lg, X0, TT, nsteps, rng_tau, et, kind, ev, seed, delay_levels, F, W,
        h0, store, int(decimate), float(settle_fraction), keep_events,
        block=_check_block(block), workers=workers,
    )


def _events_arg(
    events: EventKind | NetworkEvents, steps: int, runs: int, N: int, T: float, tau_range: tuple[float, float]
) -> tuple[NetworkEvents | None, str]:
    if isinstance(events, str):
        if events not in ("common", "independent"):
            raise ValueError(f"events must be 'common', 'independent' or NetworkEvents, got {events!r}")
        return None, events
    _check_events(events, steps, runs, N, T, tau_range)
    return events, events.kind


def reduce_state(x: ArrayLike) -> FloatArray:
    """``z_i = x_i - x_1`` (``i = 2..N``): ``(..., N, n) -> (..., N-1, n)`` (Fan et al., Sec. 2, ``z = (M (x) I) x``)."""
    X = np.asarray(x, dtype=float)
    if X.ndim < 2 or X.shape[-2] < 2:
        raise ValueError(f"x must have shape (..., N, n) with N >= 2, got {X.shape}")
    M = reduction_matrix(X.shape[-2])
    return np.asarray(np.matmul(M, X), dtype=float)


def simulate_reduced(
    A: ArrayLike,
    B: ArrayLike,
    K: ArrayLike,
    Lbar: ArrayLike,
    z0: ArrayLike,
    *,
    T: float,
    tau_range: Sequence[float],
    eta: float,
    events: NetworkEvents,
    noise: ArrayLike | None = None,
    h0: ArrayLike | None = None,
    store: Store = "all",
    decimate: int = 1,
    settle_fraction: float = 0.02,
) -> NetworkedSimResult:
    """The reduced model ``z(k+1)`` of Fan et al., eq. (5), sampled, driven by given *common* events.

    ``z = (M (x) I) x`` obeys the network recursion with coupling ``-Lbar``
    (``Lbar`` from :func:`consensus_verify.graphs.reduced_laplacian`) because
    ``u_i - u_1 = -K sum_{j>=2} Lbar_ij z_j`` and all agents share the event;
    ``noise`` are the reduced increments ``(M (x) I) w``.  ``h0`` is the initial
    held-input difference ``(N-1, p)`` (default zero); for case ``m >= 2`` the
    in-flight register starts at the same value.  Independent events do not
    reduce: ``ValueError``.
    """
    Lb = as_square_matrix(Lbar, "Lbar")
    return _replay(A, B, K, -Lb, z0, T, tau_range, eta, events, noise, h0, store, decimate, settle_fraction, "z0")


def simulate_decoupled(
    A: ArrayLike,
    B: ArrayLike,
    K: ArrayLike,
    eigenvalues: ArrayLike,
    zt0: ArrayLike,
    *,
    T: float,
    tau_range: Sequence[float],
    eta: float,
    events: NetworkEvents,
    noise: ArrayLike | None = None,
    h0: ArrayLike | None = None,
    store: Store = "all",
    decimate: int = 1,
    settle_fraction: float = 0.02,
) -> NetworkedSimResult:
    """The ``N - 1`` decoupled subsystems (Fan et al., eqs. (6), (7)) under given common events.

    With ``Lbar = U diag(lambda) U^{-1}`` (real, diagonalisable) and
    ``zt = (U^{-1} (x) I) z``, subsystem ``i`` is the network recursion with coupling
    ``-lambda_i`` (i.e. input matrix ``B_lambda = -lambda_i B`` and ``u = K zt_i``).
    """
    lam = np.asarray(eigenvalues)
    if np.iscomplexobj(lam) and np.any(np.abs(lam.imag) > 0):
        raise ValueError("eigenvalues must be real (complex ones need 2x2-block subsystems)")
    lv = np.asarray(lam.real if np.iscomplexobj(lam) else lam, dtype=float).ravel()
    if not np.all(np.isfinite(lv)):
        raise ValueError("eigenvalues contain NaN or inf")
    return _replay(
        A, B, K, -np.diag(lv), zt0, T, tau_range, eta, events, noise, h0, store, decimate, settle_fraction, "zt0"
    )


def _replay(
    A: ArrayLike,
    B: ArrayLike,
    K: ArrayLike,
    coupling: FloatArray,
    z0: ArrayLike,
    T: float,
    tau_range: Sequence[float],
    eta: float,
    events: NetworkEvents,
    noise: ArrayLike | None,
    h0: ArrayLike | None,
    store: str,
    decimate: int,
    settle_fraction: float,
    name: str,
) -> NetworkedSimResult:
    if not isinstance(events, NetworkEvents):
        raise ValueError("the reduced/decoupled models replay given NetworkEvents (from sample_events or keep_events)")
    if events.kind != "common":
        raise ValueError(
            "independent per-agent events do not reduce to the N-1 subsystems "
            "(each agent has its own delay and loss); use simulate_network"
        )
    Am, Bm, Km, TT, nsteps, et = _common_checks(
        A, B, K, T, events.steps, None, eta, store, decimate, settle_fraction, "zero"
    )
    rng_tau = _check_tau_range(tau_range, TT)
    Nr = coupling.shape[0]
    R = events.runs
    Z0 = _initial(z0, R, Nr, Am.shape[0], name)
    _check_events(events, nsteps, R, Nr, TT, rng_tau)
    _, W = _noise_setup(Am, None, None, noise, TT, nsteps, R, Nr)
    p = Bm.shape[1]
    H0: str | FloatArray = "zero"
    if h0 is not None:
        H0 = np.asarray(h0, dtype=float)
        if H0.shape not in ((Nr, p), (R, Nr, p)) or not np.all(np.isfinite(H0)):
            raise ValueError(f"h0 must be finite with shape ({Nr}, {p}) or ({R}, {Nr}, {p}), got {H0.shape}")
    return _core(
        Am, Bm, Km, coupling, Z0, TT, nsteps, rng_tau, et, "common", events, None, None, None, W,
        H0, store, int(decimate), float(settle_fraction), False,
    )

