"""A small event-triggered simulator for the readings of Arsal et al. (2024), rule (16).

The library simulator (:func:`consensus_verify.sim.event_triggered.simulate`) handles rules
that are linear in ``h_i`` and ``||e_i||^2`` (the sigma-free reading of (16), the constant
static threshold, periodic sampling).  The *mixed* reading
(:class:`consensus_verify.triggering.MixedTrigger`, threshold ``sigma_i zeta_i ||s_i||^2 +
pi_i h_i``) and the *relative static* rule (:class:`~consensus_verify.triggering.RelativeStaticTrigger`)
also depend on ``||s_i||^2``; they are simulated here (see ``derivations.md``, section
"The readings of rule (16)").

Method: classical RK4 on ``(x, xhat, h)`` with a fixed step ``dt``, the held input
``u_i = K s_i(t_k^i)`` constant on each step.  After every step the trigger functions
are evaluated on the cubic Hermite interpolant of ``s`` (``s`` and ``s'`` at both ends)
and the linear interpolant of ``h`` at 8 points of the step; the first crossing is
bracketed and located by bisection (to ``1e-9`` of the step), the step is recomputed
from its start to the event (one RK4 sub-step) and the agent samples ``s_i``.  A
crossing that starts and ends between two of the 8 points can be missed (the library
simulator excludes that rigorously); with ``sigma = 0`` the event counts agree with the
library's to within a few per mille on the six-AUV example (``tests/test_arsal_triggering_readings.py``).
Output-grid times are hit exactly.  Optional measurement noise ``y_i + n_i`` (piecewise
constant per step, seeded) and output dropouts (``L_ob`` switched off on given intervals)
serve the observer-robustness claim.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from consensus_verify.graphs import laplacian
from consensus_verify.sim.event_triggered import CAUSES, EventTriggeredResult, TooManyEventsError
from consensus_verify.triggering import (
    DynamicTrigger,
    MixedTrigger,
    RelativeStaticTrigger,
    StaticTrigger,
)

_TRIG = CAUSES.index("trigger")
_INIT = CAUSES.index("initial")
_THETAS = np.linspace(0.0, 1.0, 9)[1:]
_TH3 = _THETAS[:, None, None]
_TH2 = _THETAS[:, None]


class LinearForm:
    """Every reading of (16) as ``g = w ||e||^2 - sz ||s||^2 - pi h``, ``h' = -beta h - nu (w ||e||^2 - sz ||s||^2)``.

    (sigma-free dynamic: ``sz = 0``; constant static: ``sz = beta = nu = 0``; mixed: ``sz =
    sigma zeta``; relative static: ``pi = beta = nu = 0``, ``h = 0``.)  The arrays are read
    from the library's rule objects; ``tests/test_arsal_triggering_readings.py`` checks that
    :meth:`g` and :meth:`hdot` equal the rules' own ``trigger_function`` / ``h_rate``.
    """

    def __init__(self, rule: Any, n: int) -> None:
        if isinstance(rule, MixedTrigger):
            self.w = rule.bhat_norm
            self.sz, self.pi, self.beta, self.h0 = rule._p(n)
            self.nu = rule.nu
        elif isinstance(rule, RelativeStaticTrigger):
            self.w = rule.bhat_norm
            self.sz = np.broadcast_to(rule.sigma, (n,)) * rule.zeta
            self.pi = self.beta = self.h0 = np.zeros(n)
            self.nu = 0.0
        elif isinstance(rule, DynamicTrigger | StaticTrigger):
            c = rule.coefficients(n)
            self.w, self.pi, self.beta, self.nu, self.h0 = c.bhat_norm, c.pi, c.beta, c.nu, c.h0
            self.sz = np.zeros(n)
        else:
            raise ValueError(f"unsupported rule {type(rule).__name__} (dynamic, static, mixed or relative static)")
        self.sz, self.pi, self.beta, self.h0 = (np.asarray(a, dtype=float) for a in (self.sz, self.pi, self.beta, self.h0))

    def g(self, e2: np.ndarray, s2: np.ndarray, h: np.ndarray) -> np.ndarray:
        return self.w * e2 - self.sz * s2 - self.pi * h

    def hdot(self, e2: np.ndarray, s2: np.ndarray, h: np.ndarray) -> np.ndarray:
        return -self.beta * h - self.nu * (self.w * e2 - self.sz * s2)


def _hermite(s0: np.ndarray, d0: np.ndarray, s1: np.ndarray, d1: np.ndarray, th: float, hs: float) -> np.ndarray:
    h00 = 2 * th**3 - 3 * th**2 + 1
    h10 = th**3 - 2 * th**2 + th
    h01 = -2 * th**3 + 3 * th**2
    h11 = th**3 - th**2
    return h00 * s0 + h10 * hs * d0 + h01 * s1 + h11 * hs * d1


def simulate_rule(
    A: np.ndarray,
    B: np.ndarray,
    C: np.ndarray,
    H: np.ndarray,
    K: np.ndarray,
    L_ob: np.ndarray,
    adjacency: np.ndarray,
    phi: Callable[[np.ndarray], np.ndarray],
    rule: Any,
    x0: np.ndarray,
    xh0: np.ndarray,
    t_final: float,
    *,
    dt: float = 5e-3,
    n_eval: int = 501,
    max_events: int = 200_000,
    noise: float = 0.0,
    noise_seed: int = 0,
    dropouts: Sequence[tuple[float, float]] = (),
    lyapunov: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> EventTriggeredResult:
    """Simulate the closed loop (1), (3), (6), (7) under ``rule`` (any reading of (16)).

    ``lyapunov = (P, Gamma, zeta)`` records ``W = x~'(I (x) Gamma) x~ + s'(Ups (x) P) s + sum h``.
    Raises :class:`TooManyEventsError` beyond ``max_events`` (dense, near-Zeno triggering).
    ``stats["min_threshold_margin"]`` is the smallest ``(||Bhat|| ||e_i||^2 - pi_i h_i) / (pi_i h_i)``
    over the trigger events (the threshold step of (48); ``inf`` for a rule without ``h``).
    """
    A, B, C, H, K, L_ob = (np.asarray(M, dtype=float) for M in (A, B, C, H, K, L_ob))
    adj = np.asarray(adjacency, dtype=float)
    N, p = np.asarray(x0).shape
    L = np.asarray(laplacian(adj), dtype=float)
    r = LinearForm(rule, N)
    At, Bt, Ht, LCt, Lt = A.T, B.T, H.T, (L_ob @ C).T, L_ob.T
    rng = np.random.default_rng(noise_seed)
    t_grid = np.linspace(0.0, t_final, n_eval)

    def f(X: np.ndarray, Xh: np.ndarray, U: np.ndarray, gain_on: float, n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        UB = U @ Bt
        Xd = X @ At + phi(X) @ Ht + UB
        Xhd = Xh @ At + phi(Xh) @ Ht + UB + gain_on * ((X - Xh) @ LCt + n @ Lt)
        return Xd, Xhd

    def s_of(Xh: np.ndarray) -> np.ndarray:
        return -(L @ Xh)

    def rhs(X: np.ndarray, Xh: np.ndarray, h: np.ndarray, S_held: np.ndarray, gain_on: float, n: np.ndarray):
        U = S_held @ K.T
        Xd, Xhd = f(X, Xh, U, gain_on, n)
        S = s_of(Xh)
        E = S_held - S
        hd = r.hdot((E * E).sum(1), (S * S).sum(1), h)
        return Xd, Xhd, hd

    def rk4(X, Xh, h, S_held, hs, gain_on, n, k1=None):
        if k1 is None:
            k1 = rhs(X, Xh, h, S_held, gain_on, n)
        k2 = rhs(X + 0.5 * hs * k1[0], Xh + 0.5 * hs * k1[1], h + 0.5 * hs * k1[2], S_held, gain_on, n)
        k3 = rhs(X + 0.5 * hs * k2[0], Xh + 0.5 * hs * k2[1], h + 0.5 * hs * k2[2], S_held, gain_on, n)
        k4 = rhs(X + hs * k3[0], Xh + hs * k3[1], h + hs * k3[2], S_held, gain_on, n)
        return (
            X + hs / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]),
            Xh + hs / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]),
            h + hs / 6 * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2]),
            k1,
        )

    def g_of(S: np.ndarray, S_held: np.ndarray, h: np.ndarray) -> np.ndarray:
        E = S_held - S
        return r.g((E * E).sum(-1), (S * S).sum(-1), h)

    X = np.array(x0, dtype=float)
    Xh = np.array(xh0, dtype=float)
    h = np.array(r.h0, dtype=float)
    S_held = s_of(Xh)
    ev_t: list[float] = [0.0] * N
    ev_a: list[int] = list(range(N))
    ev_c: list[int] = [_INIT] * N
    ev_g: list[float] = [0.0] * N
    ev_h: list[float] = [float(v) for v in h]
    out_x = np.zeros((n_eval, N, p))
    out_xh = np.zeros((n_eval, N, p))
    out_u = np.zeros((n_eval, N, K.shape[0]))
    out_h = np.zeros((n_eval, N))
    out_g = np.zeros((n_eval, N))
    out_W = np.zeros(n_eval) if lyapunov is not None else None

    def store(k: int) -> None:
        out_x[k], out_xh[k], out_u[k], out_h[k] = X, Xh, S_held @ K.T, h
        S = s_of(Xh)
        out_g[k] = g_of(S, S_held, h)
        if out_W is not None and lyapunov is not None:
            P, G, z = lyapunov
            Xt = X - Xh
            out_W[k] = float(np.einsum("ip,pq,iq->", Xt, G, Xt) + np.einsum("i,ip,pq,iq->", z, S, P, S) + h.sum())

    def gain(t: float) -> float:
        return 0.0 if any(a <= t < b for a, b in dropouts) else 1.0

    store(0)
    k_out = 1
    t = 0.0
    n_steps = 0
    n_events = 0
    n_cur = np.zeros((N, C.shape[0]))
    k_next: Any = None
    min_margin = math.inf
    while k_out < n_eval:
        t_next = float(t_grid[k_out])
        hs = min(dt, t_next - t)
        if hs <= 1e-15:
            store(k_out)
            k_out += 1
            continue
        go = gain(t)
        if dropouts:
            k_next = None
        if noise > 0:
            n_cur = noise * rng.standard_normal((N, C.shape[0]))
        X1, Xh1, h1, k1 = rk4(X, Xh, h, S_held, hs, go, n_cur, k_next if (k_next is not None and noise == 0) else None)
        n_steps += 1
        S0, S1 = s_of(Xh), s_of(Xh1)
        D0 = -(L @ k1[1])
        k_next = rhs(X1, Xh1, h1, S_held, go, n_cur)
        D1 = -(L @ k_next[1])
        S_th = _hermite(S0, D0, S1, D1, _TH3, hs)
        g_th = g_of(S_th, S_held, h + _TH2 * (h1 - h))
        crossed = np.flatnonzero((g_th >= 0).any(axis=1))
        hit = None if crossed.size == 0 else (0.0 if crossed[0] == 0 else float(_THETAS[crossed[0] - 1]), float(_THETAS[crossed[0]]))
        if hit is None:
            X, Xh, h, t = X1, Xh1, h1, t + hs
            if abs(t - t_next) <= 1e-12:
                t = t_next
                store(k_out)
                k_out += 1
            continue
        lo, hi = hit
        for _ in range(32):
            mid = 0.5 * (lo + hi)
            g = g_of(_hermite(S0, D0, S1, D1, mid, hs), S_held, h + mid * (h1 - h))
            if np.any(g >= 0):
                hi = mid
            else:
                lo = mid
        hs_ev = hi * hs
        X, Xh, h, _ = rk4(X, Xh, h, S_held, hs_ev, go, n_cur, k1)
        k_next = None
        n_steps += 1
        t = t + hs_ev
        S = s_of(Xh)
        g = g_of(S, S_held, h)
        scale = max(1e-300, float(np.max(np.abs(g))))
        fire = np.flatnonzero(g >= -1e-6 * scale)
        if fire.size == 0:
            fire = np.array([int(np.argmax(g))])
        E_ev = S_held - S
        marg = r.w * (E_ev * E_ev).sum(1) - r.pi * h  # ||Bhat|| ||e_i||^2 - pi_i h_i at the event, (48)
        for i in fire:
            if r.pi[i] * h[i] > 0:
                min_margin = min(min_margin, float(marg[i] / (r.pi[i] * h[i])))
            ev_t.append(t)
            ev_a.append(int(i))
            ev_c.append(_TRIG)
            ev_g.append(float(g[i]))
            ev_h.append(float(h[i]))
            S_held[i] = S[i]
        n_events += fire.size
        if n_events > max_events:
            raise TooManyEventsError(f"more than {max_events} events by t = {t:.6g} s (dense triggering)")
        if abs(t - t_next) <= 1e-12:
            t = t_next
            store(k_out)
            k_out += 1
    order = np.argsort(np.asarray(ev_t), kind="stable")
    return EventTriggeredResult(
        t=t_grid,
        x=out_x,
        xhat=out_xh,
        u=out_u,
        h=out_h,
        g=out_g,
        W=out_W,
        event_time=np.asarray(ev_t)[order],
        event_agent=np.asarray(ev_a)[order],
        event_cause=np.asarray(ev_c)[order],
        event_g=np.asarray(ev_g)[order],
        event_h=np.asarray(ev_h)[order],
        stop_times=t_grid.copy(),
        switch_times=np.zeros(0),
        n_agents=N,
        method="reproductions/arsal2024/_readings.simulate_rule (RK4, bisection on the Hermite interpolant)",
        xtol=1e-9 * dt,
        stats={"n_steps": float(n_steps), "n_events": float(n_events), "dt": dt, "wall_time": math.nan,
               "min_threshold_margin": min_margin},
    )


# -- metrics on trajectories (shared with _study.py and the sweeps) ----------------------------


def disagreement(X: np.ndarray) -> np.ndarray:
    """``max_{i,j} ||X_i(t) - X_j(t)||_2`` for a stack ``(T, N, d)``: the consensus error (2)."""
    D = X[:, :, None, :] - X[:, None, :, :]
    return np.asarray(np.sqrt((D**2).sum(axis=-1)).max(axis=(1, 2)), dtype=float)


def settling_time(t: np.ndarray, err: np.ndarray, eps: float) -> float:
    """First time after which ``err`` stays below ``eps`` up to the horizon (``inf`` if never)."""
    above = np.flatnonzero(err >= eps)
    if above.size == 0:
        return float(t[0])
    k = int(above[-1]) + 1
    return float(t[k]) if k < t.size else math.inf


def decay_rate(t: np.ndarray, y: np.ndarray, t0: float, t1: float) -> float:
    """Least-squares exponential rate ``r`` of ``y ~ c exp(-r t)`` on ``[t0, t1]``."""
    m = (t >= t0) & (t <= t1) & (y > 0)
    if m.sum() < 2:
        return math.nan
    slope = np.polyfit(t[m], np.log(y[m]), 1)[0]
    return float(-slope)


def window_counts(times: tuple[np.ndarray, ...], t_end: float, width: float) -> np.ndarray:
    """Events per agent per window ``[k w, (k+1) w)`` -> array ``(n_windows, N)``."""
    edges = np.arange(0.0, t_end + 1e-9, width)
    return np.array([np.histogram(ti, bins=edges)[0] for ti in times]).T


def window_mean_interval(
    times: tuple[np.ndarray, ...], t_end: float, width: float
) -> np.ndarray:
    """Mean inter-event time per agent per window (by the interval's end time); nan if none."""
    edges = np.arange(0.0, t_end + 1e-9, width)
    out = np.full((edges.size - 1, len(times)), np.nan)
    for i, ti in enumerate(times):
        tau = np.diff(ti)
        ends = ti[1:]
        for k in range(edges.size - 1):
            m = (ends >= edges[k]) & (ends < edges[k + 1])
            if m.any():
                out[k, i] = float(tau[m].mean())
    return out


def window_min_interval(times: tuple[np.ndarray, ...], t_end: float, width: float) -> np.ndarray:
    """Smallest inter-event time over all agents per window (by the interval's end)."""
    edges = np.arange(0.0, t_end + 1e-9, width)
    out = np.full(edges.size - 1, np.nan)
    for k in range(edges.size - 1):
        vals = []
        for ti in times:
            tau, ends = np.diff(ti), ti[1:]
            m = (ends >= edges[k]) & (ends < edges[k + 1])
            if m.any():
                vals.append(float(tau[m].min()))
        if vals:
            out[k] = min(vals)
    return out


def value_at(t: np.ndarray, y: np.ndarray, when: float) -> Any:
    """``y`` at the grid point nearest to ``when``."""
    return y[int(np.argmin(np.abs(t - when)))]


