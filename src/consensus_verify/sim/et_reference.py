"""SLOW REFERENCE for the event-triggered closed loop: ``solve_ivp`` with terminal events.

Written independently of the fast paths (per-agent matrix products, ``h`` as an
ODE state) to check them; see :func:`simulate_reference` (re-exported by
:mod:`consensus_verify.sim.event_triggered`).  Arsal et al. (2024), eqs. (1),
(3), (6), (7), (16).
"""

from __future__ import annotations

import time as _time
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import solve_ivp

from consensus_verify._validation import (
    FloatArray,
    check_positive,
)
from consensus_verify.sim.et_model import (
    _INITIAL,
    _PERIODIC,
    _SWITCH,
    _TRIGGER,
    EventTriggeredNetwork,
    EventTriggeredResult,
    LyapunovSpec,
    _initial_W,
    _prepare,
    _Recorder,
)
from consensus_verify.triggering import (
    DynamicTrigger,
    PeriodicSampler,
    StaticTrigger,
)

# ---------------------------------------------------------------------------
# Slow reference (solve_ivp with terminal events) -- for tests and benchmarks
# ---------------------------------------------------------------------------


def _solution_arrays(sol: object, nz: int) -> tuple[FloatArray, FloatArray]:
    """``sol.t``, ``sol.y`` as arrays of shapes ``(k,)``, ``(nz, k)`` (also for ``k = 0``)."""
    st = np.asarray(sol.t, dtype=np.float64).reshape(-1)  # type: ignore[attr-defined]
    sy = np.asarray(sol.y, dtype=np.float64).reshape(nz, st.size)  # type: ignore[attr-defined]
    return st, sy


def simulate_reference(
    network: EventTriggeredNetwork,
    rule: DynamicTrigger | StaticTrigger | PeriodicSampler,
    x0: ArrayLike,
    xhat0: ArrayLike,
    t_final: float,
    *,
    method: str = "DOP853",
    rtol: float = 1e-12,
    atol: float = 1e-12,
    max_step: float = np.inf,
    t_eval: ArrayLike | None = None,
    n_eval: int = 501,
    lyapunov: LyapunovSpec | None = None,
    max_events: int = 1_000_000,
) -> EventTriggeredResult:
    """SLOW REFERENCE: the same closed loop with ``scipy.integrate.solve_ivp`` and terminal events.

    Used by the tests (to check :func:`simulate`) and by the benchmarks (the
    baseline the fast path is timed against); not meant for production runs.
    Each agent's trigger function is a terminal event function
    (``direction = +1``); solve_ivp locates it on its dense output by brentq
    (to ``4 eps``), so the event-time accuracy is that of the integration,
    set by ``rtol``/``atol``.  The solver is restarted from the event state after
    every event, at every link switch and at every periodic sample.  Events are
    detected by a sign change between steps, so an excursion of ``g_i`` above 0
    that begins and ends inside one step would be missed (the fast path does
    not have this blind spot); ``max_step`` bounds the step and so the width of that
    blind spot (tests use a step below the excursions they generate).
    """
    setup = _prepare(network, rule, x0, xhat0, t_final, t_eval, n_eval, lyapunov, max_events)
    if not (max_step > 0):  # inf (solve_ivp's default) is allowed
        raise ValueError(f"max_step must be > 0, got {max_step}")
    rtol = check_positive(rtol, "rtol")
    atol = check_positive(atol, "atol")
    wall0 = _time.perf_counter()
    net = setup.net
    N, p = net.n_agents, net.n_states
    Np = N * p
    A, B, C, K, Lob, H = net.A, net.B, net.C, net.K, net.L_ob, net.H
    phi = net.phi
    coeffs = setup.coeffs
    h_init = coeffs.h0.copy() if coeffs is not None else np.zeros(N)
    U = np.zeros((N, net.n_inputs))
    S_held = np.zeros((N, p))
    Lmat = net.laplacian_at(0.0)
    rec = _Recorder(setup)
    n_solves = 0
    n_fev = 0

    def split(zz: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        return zz[:Np].reshape(N, p), zz[Np : 2 * Np].reshape(N, p), zz[2 * Np :]

    def rhs(_t: float, zz: FloatArray) -> FloatArray:
        X, Xh, h = split(zz)
        dX = X @ A.T + U @ B.T
        dXh = Xh @ A.T + U @ B.T + (X @ C.T - Xh @ C.T) @ Lob.T
        if phi is not None:
            dX += np.asarray(phi(X)) @ H.T
            dXh += np.asarray(phi(Xh)) @ H.T
        if coeffs is not None:
            E = S_held + Lmat @ Xh
            dh = coeffs.h_rate(np.sum(E * E, axis=1), h)
        else:
            dh = np.zeros(N)
        return np.concatenate([dX.ravel(), dXh.ravel(), dh])

    def g_all(zz: FloatArray) -> FloatArray:
        _, Xh, h = split(zz)
        if coeffs is None:
            return np.zeros(N)
        E = S_held + Lmat @ Xh
        return coeffs.trigger_function(np.sum(E * E, axis=1), h)

    def make_event(i: int) -> Callable[[float, FloatArray], float]:
        def ev(_t: float, zz: FloatArray) -> float:
            Xh = zz[Np : 2 * Np].reshape(N, p)
            e = S_held[i] + Lmat[i] @ Xh
            assert coeffs is not None
            return float(coeffs.bhat_norm * (e @ e) - coeffs.pi[i] * zz[2 * Np + i])

        ev.terminal = True  # type: ignore[attr-defined]
        ev.direction = 1.0  # type: ignore[attr-defined]
        return ev

    events = [make_event(i) for i in range(N)] if coeffs is not None else None

    def g_events(t_now: float, zz: FloatArray) -> FloatArray:
        """The trigger functions exactly as solve_ivp evaluates them (its event functions);
        only called for a state-dependent rule (a periodic sampler has no event functions)."""
        assert events is not None
        return np.array([ev(t_now, zz) for ev in events])

    def fire(agents: Sequence[int], t: float, cause: int, zz: FloatArray) -> None:
        _, Xh, h = split(zz)
        S = -(Lmat @ Xh)
        g = g_all(zz)
        for i in agents:
            S_held[i] = S[i]
            U[i] = K @ S[i]
            rec.event(t, int(i), cause, float(g[i]), float(h[i]))

    def store_points(ts: FloatArray, ys: FloatArray) -> None:
        if ts.size == 0:
            return
        idx = np.searchsorted(rec.grid, ts)
        k = ts.size
        Y = ys.T
        rec.store(
            idx,
            Y[:, :Np].reshape(k, N, p),
            Y[:, Np : 2 * Np].reshape(k, N, p),
            Y[:, 2 * Np :],
            S_held,
            Lmat,
        )

    T = setup.t_final
    z = np.concatenate([setup.x0.ravel(), setup.xhat0.ravel(), h_init])
    fire(range(N), 0.0, _INITIAL, z)
    switches = list(setup.switches)
    sw_ptr = 0
    periods = setup.periods
    if periods is not None:
        k_sample = np.ones(N)
        next_sample = periods.copy()
    t = 0.0
    while True:
        t_stop = T
        if sw_ptr < len(switches):
            t_stop = min(t_stop, switches[sw_ptr])
        if periods is not None:
            t_stop = min(t_stop, float(next_sample.min()))
        while t < t_stop:
            pts = rec.grid[rec.idx :]
            pts = pts[(pts >= t) & (pts < t_stop)]
            sol = solve_ivp(
                rhs,
                (t, t_stop),
                z,
                method=method,
                rtol=rtol,
                atol=atol,
                max_step=max_step,
                events=events,
                t_eval=np.append(pts, t_stop),
                dense_output=False,
            )
            n_solves += 1
            n_fev += int(sol.nfev)
            if sol.status < 0:
                raise FloatingPointError(f"solve_ivp failed near t = {t:.6g}: {sol.message}")
            if sol.status == 1 and sol.t_events is not None:
                firsts = [(float(te[0]), i) for i, te in enumerate(sol.t_events) if te.size]
                t_ev = min(tt for tt, _ in firsts)
                i0 = min(firsts)[1]
                z_ev = np.asarray(sol.y_events[i0][0], dtype=float)  # type: ignore[index]
                st, sy = _solution_arrays(sol, z.size)
                keep = st < t_ev
                store_points(st[keep], sy[:, keep])
                agents = [i for tt, i in firsts if tt <= t_ev]
                z = z_ev
                # an agent whose event function is already >= 0 at the restart would show
                # no sign change to solve_ivp: it is due now.  Evaluate the very functions
                # solve_ivp sees (g_all rounds differently; two agents triggering together
                # then left one at +1e-16 for solve_ivp and -1e-16 here, and it never fired).
                agents = sorted(set(agents) | {int(j) for j in np.flatnonzero(g_events(t_ev, z) >= 0.0)})
                fire(agents, t_ev, _TRIGGER, z)
                t = t_ev
                if t_ev >= t_stop:
                    break
            else:
                st, sy = _solution_arrays(sol, z.size)
                keep = st < t_stop
                store_points(st[keep], sy[:, keep])
                z = sy[:, -1].copy()  # t_eval ends with t_stop
                t = t_stop
        t = t_stop
        rec.stops.append(t)
        if t >= T:
            break
        if sw_ptr < len(switches) and switches[sw_ptr] == t:
            Lmat = net.laplacian_at(t)
            sw_ptr += 1
        if periods is not None:
            due_p = np.flatnonzero(next_sample == t)
            if due_p.size:
                fire(due_p.tolist(), t, _PERIODIC, z)
                k_sample[due_p] += 1
                next_sample[due_p] = k_sample[due_p] * periods[due_p]
        if coeffs is not None:
            jumped = np.flatnonzero(g_events(t, z) >= 0.0)
            if jumped.size:
                fire(jumped.tolist(), t, _SWITCH, z)
    X, Xh, h = split(z)
    idx = rec.points_before(T, inclusive=True)
    if idx.size:
        k = idx.size
        rec.store(
            idx,
            np.broadcast_to(X, (k, N, p)),
            np.broadcast_to(Xh, (k, N, p)),
            np.broadcast_to(h, (k, N)),
            S_held,
            Lmat,
        )
    stats = {
        "wall_time": _time.perf_counter() - wall0,
        "n_solves": float(n_solves),
        "n_rhs": float(n_fev),
        "rtol": rtol,
        "atol": atol,
    }
    W0 = _initial_W(setup, h_init)
    if W0 is not None:
        stats["W_initial"] = W0
    return rec.result(f"solve_ivp-{method}", 4 * float(np.finfo(float).eps), stats)

