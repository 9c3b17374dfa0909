"""Continuous-time consensus with a uniform communication delay, simulated exactly.

The network (Olfati-Saber & Murray 2004, eq. (12) for single integrators; the linear-agent
form of :mod:`consensus_verify.delay`)::

    x_i'(t) = A x_i(t) + B K sum_j a_ij (x_j(t - tau) - x_i(t - tau)),          (S.1)

i.e. ``X' = F X + G X(t - tau)`` with ``F = I_N (x) A`` and ``G = -(L (x) B K)`` for the
stacked state ``X = [x_1; ...; x_N]``.

Method of steps, exact for LTI agents. On the grid ``t_i = i h`` with ``h = tau / M``, the chain
``Z(t) = [X(t), X(t - tau), ..., X(t - J tau)]`` obeys the LTI system
``Z' = F_J Z`` with ``F`` on the block diagonal and ``G`` on the block super-diagonal (each
element is driven by the next one, one delay further back); an element that lies in the
initial history over the step is constant (``history="constant"``: ``x(t) = x(0)`` for
``t <= 0``) or contributes nothing (``history="zero-input"``: the delayed differences are 0
before ``t = tau``). One matrix exponential of the block-bidiagonal (Toeplitz) matrix gives
every coefficient (Van Loan 1978)::

    X(t + h) = sum_{j < k} E_j(h) X(t - j tau) + C_k(h) X(0),                    (S.2)

``E_j(h)`` the ``(0, j)`` block of ``exp(F_J h)``, ``C_k(h) = int_0^h E_{k-1}(s) ds G`` and
``k = floor(t / tau) + 1`` the number of chain elements past ``t = 0``. This is the exact
solution on the grid: the only approximation is dropping the terms ``j > J`` with
``||E_j(h)|| <= e^{||F|| h} (||G|| h)^j / j! < 1e-17 e^{-||F|| h}`` (below rounding relative to
``||E_0(h)||``; ``h`` is chosen with ``||G|| h <= 1/2`` so ``J`` stays small). ``tau = 0`` is the
plain LTI system ``X' = (F + G) X``, stepped with ``exp((F + G) h)``.

Trajectory metrics: :func:`fitted_decay_rate` (least-squares slope of the log disagreement on
its upper envelope) and :func:`oscillation_frequency` (from zero-crossing intervals).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike

from .._validation import FloatArray, as_matrix, check_positive
from ..delay import mode_matrices
from ..graphs import has_spanning_tree, laplacian, validate_adjacency

__all__ = [
    "DelayedSimulation",
    "simulate",
    "fitted_decay_rate",
    "oscillation_frequency",
]

History = Literal["constant", "zero-input"]

#: Relative size below which the chain terms ``E_j(h)`` of (S.2) are dropped (< eps / 10).
TRUNCATION_RTOL = 1e-17


@dataclass(frozen=True)
class DelayedSimulation:
    """Result of :func:`simulate`: ``t`` (``T``,), ``x`` (``T, N, n``: agent ``i`` at ``x[:, i]``)."""

    t: FloatArray
    x: FloatArray
    tau: float
    step: float
    chain_terms: int

    def disagreement(self) -> FloatArray:
        """``x_i - (1/N) sum_j x_j`` (``T, N, n``); zero iff the agents agree.

        On a balanced digraph the average is invariant, so it is the consensus value (for the
        delayed protocol too: ``1^T L = 0``).
        """
        return np.asarray(self.x - self.x.mean(axis=1, keepdims=True), dtype=float)

    def disagreement_norm(self) -> FloatArray:
        """Euclidean norm of :meth:`disagreement` at every time (``T``,)."""
        d = self.disagreement()
        return np.asarray(np.sqrt(np.sum(d * d, axis=(1, 2))), dtype=float)


def _chain_coefficients(F: FloatArray, G: FloatArray, h: float, J: int) -> tuple[list[FloatArray], list[FloatArray]]:
    """``E_0..E_J`` and ``C_1..C_{J+1}`` of (S.2) from one exponential (size ``N (J + 2)``)."""
    N = F.shape[0]
    size = N * (J + 2)
    big = np.zeros((size, size))
    for i in range(J + 1):
        big[i * N : (i + 1) * N, i * N : (i + 1) * N] = F
        big[i * N : (i + 1) * N, (i + 1) * N : (i + 2) * N] = G
    ex = sla.expm(big * h)
    E = [ex[:N, j * N : (j + 1) * N].copy() for j in range(J + 1)]
    last = (J + 1) * N
    C = [ex[(J + 1 - k) * N : (J + 2 - k) * N, last : last + N].copy() for k in range(1, J + 2)]
    return E, C


def _chain_length(F: FloatArray, G: FloatArray, h: float, cap: int) -> int:
    nf = float(np.linalg.norm(F, 2)) * h
    g = float(np.linalg.norm(G, 2)) * h
    J = 0
    term = math.exp(nf)
    target = TRUNCATION_RTOL * math.exp(-nf)
    while J < cap:
        term *= g / (J + 1)
        if term < target:
            break
        J += 1
    return J


def simulate(
    A: ArrayLike,
    B: ArrayLike,
    K: ArrayLike,
    adjacency: ArrayLike,
    x0: ArrayLike,
    tau: float,
    horizon: float,
    *,
    history: History = "constant",
    steps_per_delay: int = 20,
    max_step: float | None = None,
    require_spanning_tree: bool = True,
) -> DelayedSimulation:
    """Simulate (S.1) exactly on a uniform grid (method of steps, (S.2)).

    ``x0``: initial states, ``(N, n)`` or stacked ``(N n,)``; the history before ``t = 0`` is
    ``x0`` (``history="constant"``) or the protocol is silent for ``t < tau``
    (``"zero-input"``). The grid step is ``h = tau / M`` with
    ``M = max(steps_per_delay, ceil(tau / max_step), ceil(2 ||G|| tau))``; for ``tau = 0``,
    ``h = max_step`` (default ``horizon / 1000``). The grid runs to the first point at or past
    ``horizon``.

    ``ValueError`` for: shapes that do not fit (``A`` ``n x n``, ``B`` ``n x p``, ``K`` ``p x n``,
    ``x0``), NaN/inf, a negative delay, a non-positive horizon, and (unless
    ``require_spanning_tree=False``) a graph without a directed spanning tree, on which no
    protocol (S.1) can reach consensus.
    """
    Am, BK = mode_matrices(A, B, K)
    n = Am.shape[0]
    adj = np.asarray(validate_adjacency(adjacency), dtype=float)
    N = adj.shape[0]
    if require_spanning_tree and not has_spanning_tree(adj):
        raise ValueError(
            "the graph has no directed spanning tree: the agents cannot reach consensus under "
            "(S.1) for any gain or delay (pass require_spanning_tree=False to simulate anyway)"
        )
    x0a = np.asarray(x0, dtype=float)  # never written to: a view of the caller's array is fine
    if x0a.shape == (N * n,):
        x0a = x0a.reshape(N, n)
    x0m = as_matrix(x0a, "x0", rows=N, cols=n)
    t_d = check_positive(tau, "tau", allow_zero=True)
    T_end = check_positive(horizon, "horizon")
    if history not in ("constant", "zero-input"):
        raise ValueError(f"history must be 'constant' or 'zero-input', got {history!r}")
    if not isinstance(steps_per_delay, int) or steps_per_delay < 1:
        raise ValueError(f"steps_per_delay must be a positive integer, got {steps_per_delay!r}")
    if max_step is not None:
        check_positive(max_step, "max_step")
    L = np.asarray(laplacian(adj), dtype=float)
    F: FloatArray = np.asarray(np.kron(np.eye(N), Am), dtype=np.float64)
    G: FloatArray = np.asarray(-np.kron(L, BK), dtype=np.float64)
    X0 = x0m.reshape(-1)
    if t_d == 0.0:
        h = float(max_step) if max_step is not None else T_end / 1000.0
        S = int(math.ceil(T_end / h - 1e-9))
        Phi = sla.expm((F + G) * h)
        X = np.empty((S + 1, N * n))
        X[0] = X0
        for i in range(S):
            X[i + 1] = Phi @ X[i]
        t: FloatArray = h * np.arange(S + 1, dtype=np.float64)
        return DelayedSimulation(t, X.reshape(S + 1, N, n), 0.0, h, 0)
    gnorm = float(np.linalg.norm(G, 2))
    M = max(steps_per_delay, int(math.ceil(2.0 * gnorm * t_d)))
    if max_step is not None:
        M = max(M, int(math.ceil(t_d / float(max_step))))
    h = t_d / M
    S = int(math.ceil(T_end / h - 1e-9))
    intervals = S // M + 1
    J = _chain_length(F, G, h, intervals)
    E, C = _chain_coefficients(F, G, h, J)
    X = np.empty((S + 1, N * n))
    X[0] = X0
    E_all = np.hstack(E)  # [E_0, E_1, ..., E_J]: one product per step
    NN = N * n
    for i in range(S):
        k = i // M + 1  # chain elements j = 0..k-1 lie at t - j tau >= 0
        jm = min(k - 1, J)
        past = X[i - M * np.arange(jm + 1)].reshape(-1)  # X(t), X(t - tau), ..., X(t - jm tau)
        acc = E_all[:, : (jm + 1) * NN] @ past
        if history == "constant" and k <= J + 1:
            acc = acc + C[k - 1] @ X0
        X[i + 1] = acc
    t = h * np.arange(S + 1, dtype=np.float64)
    return DelayedSimulation(t, X.reshape(S + 1, N, n), t_d, h, J)


def _norms(y: ArrayLike) -> FloatArray:
    arr = np.asarray(y, dtype=float)
    if arr.ndim == 1:
        return np.abs(arr)
    return np.asarray(np.sqrt(np.sum(arr.reshape(arr.shape[0], -1) ** 2, axis=1)), dtype=float)


def _window(t: FloatArray, t_start: float | None, t_end: float | None) -> np.ndarray:
    lo = t[0] if t_start is None else t_start
    hi = t[-1] if t_end is None else t_end
    return (t >= lo) & (t <= hi)


def fitted_decay_rate(
    t: ArrayLike, y: ArrayLike, *, t_start: float | None = None, t_end: float | None = None
) -> float:
    """Exponential decay rate ``r`` of ``|y(t)| ~ c e^{-r t}`` on ``[t_start, t_end]`` (< 0: growth).

    ``y`` is ``(T,)`` or ``(T, ...)`` (the Euclidean norm over the other axes is used). The rate
    is minus the least-squares slope of ``log |y|`` against ``t``, fitted on the local maxima
    of ``|y|`` when there are at least three (an oscillating signal: its upper envelope, which
    for ``e^{-r t} cos(omega t + p)`` lies on ``e^{-r t}`` exactly), else on every point.
    ``ValueError`` if fewer than 2 points with ``|y| > 0`` lie in the window.
    """
    ta = np.asarray(t, dtype=float)
    v = _norms(y)
    if ta.ndim != 1 or v.shape[0] != ta.shape[0]:
        raise ValueError(f"t and y must have the same length, got {ta.shape} and {np.shape(y)}")
    mask = _window(ta, t_start, t_end) & (v > 0) & np.isfinite(v)
    tw, vw = ta[mask], v[mask]
    if tw.size < 2:
        raise ValueError("fitted_decay_rate needs at least 2 points with |y| > 0 in the window")
    lv = np.log(vw)
    peaks = np.flatnonzero((lv[1:-1] >= lv[:-2]) & (lv[1:-1] > lv[2:])) + 1
    if peaks.size >= 3:
        tw, lv = tw[peaks], lv[peaks]
    slope = np.polyfit(tw, lv, 1)[0]
    return float(-slope)


def oscillation_frequency(
    t: ArrayLike, y: ArrayLike, *, t_start: float | None = None, t_end: float | None = None
) -> float:
    """Angular frequency (rad per unit time) of the oscillation of ``y`` from its zero crossings.

    ``y`` is ``(T,)``, or ``(T, ...)``: then the component with the largest variance in the
    window is used. Crossing times are linearly interpolated; for ``e^{-r t} cos(omega t + p)``
    consecutive crossings are exactly ``pi / omega`` apart, so ``omega = pi / mean spacing``.
    ``nan`` if there are fewer than 3 crossings (no oscillation seen in the window).
    """
    ta = np.asarray(t, dtype=float)
    arr = np.asarray(y, dtype=float)
    if arr.shape[0] != ta.shape[0]:
        raise ValueError(f"t and y must have the same length, got {ta.shape} and {arr.shape}")
    mask = _window(ta, t_start, t_end)
    tw = ta[mask]
    yw = arr[mask].reshape(int(mask.sum()), -1)
    if yw.shape[0] < 3:
        return math.nan
    comp = yw[:, int(np.argmax(yw.var(axis=0)))]
    s = np.sign(comp)
    idx = np.flatnonzero((s[:-1] * s[1:]) < 0)
    if idx.size < 3:
        return math.nan
    t0, t1, y0, y1 = tw[idx], tw[idx + 1], comp[idx], comp[idx + 1]
    cross = t0 - y0 * (t1 - t0) / (y1 - y0)
    return float(math.pi / np.mean(np.diff(cross)))
