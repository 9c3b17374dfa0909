"""Event-triggered output-feedback consensus of nonlinear agents, with exactly located events.

The network is the one of Arsal et al. (2024), eqs. (1), (3), (6), (7): ``N``
agents

.. math::

    \\dot x_i = A x_i + H\\varphi(x_i) + B u_i, \\qquad y_i = C x_i,

with Luenberger observers
``xhat_i' = A xhat_i + H phi(xhat_i) + B u_i + L_ob (y_i - C xhat_i)``, combined
measurements ``s_i = sum_j a_ij (xhat_j - xhat_i)`` (so ``s = -(L (x) I) xhat``)
and the held control ``u_i(t) = K s_i(t_k^i)`` on ``[t_k^i, t_{k+1}^i)``.  Each
agent's events come from a rule of :mod:`consensus_verify.triggering`: a
state-dependent rule (dynamic or static threshold, trigger function
``g_i = ||Bhat|| ||e_i||^2 - pi_i h_i`` with ``e_i = s_i(t_k^i) - s_i(t)`` and the
internal variable ``h_i`` integrated with the state) or a periodic sampler.
Links may fail on given time intervals (:class:`LinkFailure`).

These simulators return the same :class:`EventTriggeredResult`:

:func:`simulate` with ``engine="local"`` and :func:`consensus_verify.sim.batched.simulate_batch`
    The event-local engine: at an event only the triggering agent's segment and
    its out-neighbours' trigger polynomials are recomputed (sparse Laplacian
    rows), so the cost grows with the events and the edges they touch; a batch
    of networks of one size runs in one call (compiled with numba, or pure
    numpy).  The same exactness on the interpolant; see
    :mod:`consensus_verify.sim.batched`.

:func:`simulate` (the global-restart fast path, the default ``engine="global"``)
    A fixed-step classical Runge--Kutta method of order 4 on ``(x, xhat)``,
    vectorised over the agents (one dense matrix-vector product per stage), with
    the cubic Hermite interpolant of each step as dense output.  After every
    step the trigger functions of all agents *on the interpolant* are degree-6
    polynomials in the step fraction; their Bernstein coefficients bound them
    (convex-hull property), so a step in which no coefficient is ``>= 0``
    provably contains no event of the interpolant -- also none that starts and
    ends inside the step (a double crossing that a sign test at the step ends
    misses).  Otherwise the earliest root is isolated by de Casteljau
    subdivision and located by safeguarded Newton iteration to ``xtol``
    seconds.  The state at the event comes from a quartic interpolant (one
    extra right-hand side, local error ``O(dt^5)`` like the RK4 step itself),
    the agent samples ``s_i`` and the integration restarts there: events are
    never quantised to the step.  The internal variables ``h_i`` are advanced
    by exact variation of constants over the interpolated ``||e_i||^2``.
    State-independent times (link switches, periodic samples, the final time)
    shorten the step so that the integrator lands on them exactly.

:func:`simulate_reference` (the SLOW reference for tests and benchmarks)
    ``scipy.integrate.solve_ivp`` (DOP853 by default) with one terminal event
    function per agent, restarted at every event and at every switch.  It is
    written independently of the fast path (per-agent matrix products instead of
    Kronecker matrices, ``h`` as an ODE state) and exists to check it.

Accuracy of the fast path.  ``xtol`` is the tolerance of the root on the
interpolant; the event times carry in addition the integration error, which
is ``O(dt^4)``.  On the AUV example of the project notes (20 s, ~3000 events)
the event times agree with the reference (DOP853, ``rtol = atol = 1e-12``,
itself accurate to ~1e-11 s) to 5e-9 s at ``dt = 2 ms``, 2e-8 s at the default
``dt = 5 ms`` and 1e-6 s at ``dt = 10 ms``; over 2 s on random weighted
digraphs to ~3e-10 s at ``dt = 2 ms`` (see the tests).  Choose ``dt`` well below
the smallest time constant of the closed loop (RK4 is explicit and stable for
``dt |lambda| < 2.78``).

Layout: the network, result and shared checks are in
:mod:`consensus_verify.sim.et_model`, the polynomial machinery in
:mod:`consensus_verify.sim.et_polynomials`, the reference in
:mod:`consensus_verify.sim.et_reference`; every name is importable from here.

Index convention: agents and links are 0-based; ``(i, j)`` is the link on
which agent ``i`` receives from agent ``j`` (``a_ij``).
"""

from __future__ import annotations

import time as _time
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from consensus_verify._validation import (
    FloatArray,
    check_positive,
)

# re-exported (``from consensus_verify.sim.event_triggered import X`` keeps working for every name)
from consensus_verify.sim.et_model import (  # noqa: F401
    _INITIAL,
    _PERIODIC,
    _SWITCH,
    _TRIGGER,
    CAUSES,
    EventTriggeredNetwork,
    EventTriggeredResult,
    LinkFailure,
    LyapunovSpec,
    Nonlinearity,
    TooManyEventsError,
    _initial_W,
    _prepare,
    _Recorder,
    _Setup,
)
from consensus_verify.sim.et_polynomials import (  # noqa: F401
    _BERN_AT_GL,
    _BERN_TO_POW,
    _BERN_TO_POW_T,
    _ELEVATE_3_6,
    _GL_W,
    _GL_X,
    _GRAM_TO_BERN,
    _HERMITE_AT_C,
    _QUARTIC_C,
    _QUARTIC_VINV,
    _earliest_root,
    _hermite_basis,
    _polish,
    _quartic_row_maps,
    _split,
    _StepConstants,
)
from consensus_verify.sim.et_reference import _solution_arrays, simulate_reference  # noqa: F401
from consensus_verify.triggering import (
    DynamicTrigger,
    PeriodicSampler,
    StaticTrigger,
)

__all__ = [
    "CAUSES",
    "LinkFailure",
    "EventTriggeredNetwork",
    "LyapunovSpec",
    "EventTriggeredResult",
    "TooManyEventsError",
    "simulate",
    "simulate_reference",
]

def simulate(
    network: EventTriggeredNetwork,
    rule: DynamicTrigger | StaticTrigger | PeriodicSampler,
    x0: ArrayLike,
    xhat0: ArrayLike,
    t_final: float,
    *,
    dt: float = 5e-3,
    xtol: float = 1e-10,
    event_state: str = "quartic",
    t_eval: ArrayLike | None = None,
    n_eval: int = 501,
    lyapunov: LyapunovSpec | None = None,
    max_events: int = 1_000_000,
    engine: str = "global",
) -> EventTriggeredResult:
    """Simulate the event-triggered closed loop (Arsal et al. (2024), eqs. (1), (3), (6), (7), (16)).

    Fast path: vectorised fixed-step RK4 with cubic Hermite dense output,
    rigorous (Bernstein) detection of the trigger on the interpolant and
    safeguarded-Newton event location to ``xtol`` (see the module docstring).

    Parameters
    ----------
    network:
        The :class:`EventTriggeredNetwork`.
    rule:
        A :class:`~consensus_verify.triggering.DynamicTrigger`,
        :class:`~consensus_verify.triggering.StaticTrigger` or
        :class:`~consensus_verify.triggering.PeriodicSampler`.  A
        :class:`~consensus_verify.triggering.ZeroThresholdTrigger` raises
        :class:`~consensus_verify.triggering.TriggerNotSimulableError`.
    x0, xhat0:
        Initial agent and observer states, ``N x p``.
    t_final:
        Horizon (s).
    dt:
        RK4 step (s); steps are shortened to land on switch times, periodic
        samples and ``t_final``, and restart at every event.
    xtol:
        Absolute tolerance (s) of the event location on the interpolant.
    event_state:
        How the state at a located event is computed.  ``"quartic"``
        (default): from the quartic interpolant of the step that also matches
        the derivative at a quarter of the step (1 extra right-hand side;
        local error ``O(dt^5)``, like an RK4 step -- the cubic Hermite
        interpolant alone would inject an ``O(dt^4)`` error at every event).
        ``"restep"``: recompute the RK4 step from ``t`` to ``t_ev`` (4 extra
        right-hand sides; a cross-check of the former).
    t_eval, n_eval:
        Output grid (default: ``n_eval`` points on ``[0, t_final]``).
    lyapunov:
        Optional :class:`LyapunovSpec` to record ``W(t)``.
    max_events:
        Abort with :class:`TooManyEventsError` beyond this many events.
    engine:
        ``"global"`` (default): the whole network's step restarts at every event
        (described here).  ``"local"``: the event-local engine of
        :func:`consensus_verify.sim.batched.simulate_batch` (a batch of one):
        only the triggering agent's segment and its out-neighbours' trigger
        polynomials are recomputed at an event, so the cost grows with the
        events and the edges they touch, not with ``N`` per event; the same
        exactness on the interpolant, a different step grid (the two engines
        agree to the integration error).  It supports dynamic and static
        triggers with the ``"quartic"`` event state and no ``lyapunov``.

    Notes
    -----
    Only ``(x, xhat)`` are RK4 states.  Between events the internal variable
    obeys the linear ODE ``h_i' = -beta_i h_i - nu ||Bhat|| ||e_i||^2`` driven by
    ``||e_i||^2``, which on a step is the degree-6 polynomial of the Hermite
    interpolant (the same polynomial the trigger test uses), so ``h`` is
    advanced by exact variation of constants with Gauss--Legendre quadrature
    (local error ``O(dt^5)``, like RK4).  Internally ``eta_i = pi_i h_i / ||Bhat||``
    is integrated, so that ``g_i = ||Bhat|| (||e_i||^2 - eta_i)``.

    Every agent triggers at ``t = 0`` (``u_i(0) = K s_i(0)``).  Right after a link
    switch an agent whose ``g_i`` has jumped to ``>= 0`` triggers at the switch
    time (cause ``"switch"``).  Events of several agents within ``xtol`` of each
    other are applied together.
    """
    if engine not in ("global", "local"):
        raise ValueError(f"engine must be 'global' or 'local', got {engine!r}")
    if engine == "local":
        if lyapunov is not None or event_state != "quartic" or isinstance(rule, PeriodicSampler):
            raise ValueError(
                "engine='local' supports dynamic and static triggers with event_state='quartic' "
                "and no lyapunov; use engine='global'"
            )
        from consensus_verify.sim.batched import simulate_batch

        return simulate_batch(
            [network], rule, x0, xhat0, t_final, dt=dt, xtol=xtol, t_eval=t_eval, n_eval=n_eval,
            max_events=max_events,
        )[0]
    setup = _prepare(network, rule, x0, xhat0, t_final, t_eval, n_eval, lyapunov, max_events)
    dt = check_positive(dt, "dt")
    xtol = check_positive(xtol, "xtol")
    if xtol >= dt:
        raise ValueError(f"xtol = {xtol} must be smaller than dt = {dt}")
    if event_state not in ("quartic", "restep"):
        raise ValueError(f"event_state must be 'quartic' or 'restep', got {event_state!r}")
    restep = event_state == "restep"
    wall0 = _time.perf_counter()
    net = setup.net
    N, p = net.n_agents, net.n_states
    Np = N * p
    nw = 2 * Np
    phi = net.phi
    m = net.H.shape[1] if phi is not None else 0
    eyeN = np.eye(N)
    # rhs(w) = Maug @ [w; phi(w); 1] with Maug = [M, I (x) H, c] and c = [B u_i; B u_i]
    naug = nw + 2 * N * m + 1
    Maug = np.zeros((nw, naug))
    Maug[:Np, :Np] = np.kron(eyeN, net.A)
    Maug[Np:, :Np] = np.kron(eyeN, net.L_ob @ net.C)
    Maug[Np:, Np:nw] = np.kron(eyeN, net.A - net.L_ob @ net.C)
    if phi is not None:
        Maug[:, nw:-1] = np.kron(np.eye(2 * N), net.H)
    cvec = Maug[:, -1]  # a view: events write the held inputs into Maug
    aug = np.zeros(naug)
    aug[-1] = 1.0
    a_w = aug[:nw]
    a_w2 = a_w.reshape(2 * N, p)  # views: the stage input per (agent, observer) row
    a_phi2 = aug[nw:-1].reshape(2 * N, m)
    BK = net.B @ net.K
    coeffs = setup.coeffs
    state_rule = coeffs is not None
    if coeffs is not None:
        bn = coeffs.bhat_norm
        pi = coeffs.pi
        beta = coeffs.beta
        rate = coeffs.nu * coeffs.pi  # eta' = -beta eta - nu pi ||e||^2
        eta_init = coeffs.pi * coeffs.h0 / bn
        dynamic = bool(np.any(beta) or coeffs.nu)
    else:
        bn, pi, beta, rate = 1.0, np.ones(N), np.zeros(N), np.zeros(N)
        eta_init = np.zeros(N)
        dynamic = False
    negbeta = -beta
    h_scale = bn / pi  # h = eta * ||Bhat|| / pi

    rec = _Recorder(setup)
    grid = rec.grid
    n_grid = grid.size
    n_rhs = 0
    n_steps = 0
    n_cand = 0

    # --- state: one buffer, rows are views ------------------------------------
    # Rk rows: w0, f0, k2, k3, k4, w1, f1 (RK4 stages of the current step); the
    # Hermite data of a step are rows (0, 1, 5, 6).
    Rk = np.zeros((7, nw))
    w0, f0, k2, k3, k4, w1, f1 = Rk
    stages = Rk[1:5]
    ends = Rk[5:7]
    hermite_rows = [0, 1, 5, 6]
    w0[:Np] = setup.x0.ravel()
    w0[Np:] = setup.xhat0.ravel()
    Sb = np.zeros((5, Np))  # S_held, S0, S0', S1, S1'   (S = -(L (x) I) xhat)
    S_held, S0, dS0, S1, dS1 = Sb
    S_held2 = S_held.reshape(N, p)
    S_ends = Sb[3:5]
    Sb3 = Sb.reshape(5, N, p).transpose(1, 0, 2)  # agent-major views for the Gram matrices
    Sb3T = Sb3.transpose(0, 2, 1)
    Hq = np.zeros((5, N))  # eta0, eta0', eta1, eta1', and eta'(c) for the event quartic
    Hs = Hq[:4]  # the Hermite data of eta on a step
    eta0, etad0, eta1, etad1 = Hs
    E = np.zeros((N, p))
    E_flat = E.reshape(-1)
    Lmat = net.laplacian_at(0.0)
    LselT = np.zeros((nw, Np))  # S = w @ LselT = -(L (x) I) xhat
    LselT[Np:, :] = -np.kron(Lmat, np.eye(p)).T
    rk_weights = np.array([1.0, 2.0, 2.0, 1.0]) / 6.0

    if phi is not None:

        def rhs(out: FloatArray) -> None:
            """out = f(aug[:nw]) for the held inputs (the stage input is in aug[:nw])."""
            a_phi2[...] = phi(a_w2)  # shape (2N, m), checked when the network was built
            np.dot(Maug, aug, out=out)

    else:

        def rhs(out: FloatArray) -> None:
            np.dot(Maug, aug, out=out)

    def esq_of(S: FloatArray) -> FloatArray:
        np.subtract(S_held, S, out=E_flat)
        return np.einsum("ij,ij->i", E, E)

    def fire(agents: Sequence[int], t: float, cause: int, S: FloatArray, g: FloatArray) -> None:
        for i in agents:
            sl = slice(i * p, (i + 1) * p)
            S_held[sl] = S[sl]
            bu = BK @ S[sl]
            cvec[sl] = bu
            cvec[Np + i * p : Np + (i + 1) * p] = bu
            rec.event(t, int(i), cause, float(g[i]), float(eta0[i] * h_scale[i]))

    def restart() -> None:
        """Derivatives at the current state (after an event or a stop)."""
        a_w[:] = w0
        rhs(f0)
        np.dot(f0, LselT, out=dS0)
        np.subtract(negbeta * eta0, rate * esq_of(S0), out=etad0)

    def step(hs: float, cst: _StepConstants) -> FloatArray | None:
        """One RK4 step of length hs from (w0, f0) to (w1, f1); the trigger's Bernstein coefficients."""
        aw = a_w  # local alias: the in-place operators below rebind a local name
        half = 0.5 * hs
        np.multiply(f0, half, out=aw)
        aw += w0
        rhs(k2)
        np.multiply(k2, half, out=aw)
        aw += w0
        rhs(k3)
        np.multiply(k3, hs, out=aw)
        aw += w0
        rhs(k4)
        np.dot(rk_weights, stages, out=aw)
        aw *= hs
        aw += w0
        w1[:] = aw
        rhs(f1)
        if not state_rule:
            return None
        np.dot(ends, LselT, out=S_ends)
        # per-agent Gram matrices of [S_held, S0, S0', S1, S1'] -> Bernstein of ||e_i||^2
        ebern = np.matmul(Sb3, Sb3T).reshape(N, 25) @ cst.T
        if dynamic:
            if cst.uniform:  # column 7: the quadrature term of eta
                np.subtract(cst.decay * eta0, ebern[:, 7], out=eta1)
            else:
                np.subtract(cst.decay * eta0, np.einsum("nk,nk->n", cst.Wq, ebern), out=eta1)
            np.subtract(negbeta * eta1, rate * ebern[:, 6], out=etad1)
        else:
            eta1[:] = eta0
        bern = ebern[:, :7]
        bern -= Hs.T @ cst.GhT
        return bern

    def advance() -> None:
        """Make the end of the step the new start."""
        Rk[0:2] = ends
        if state_rule:
            Sb[1:3] = S_ends
            Hs[0:2] = Hs[2:4]

    # Output is deferred: a step that covers grid points leaves a copy of its
    # Hermite data; all points are evaluated at the end in one vectorised pass.
    chunks: list[tuple[int, int, float, float, FloatArray, FloatArray, FloatArray, int]] = []
    out_next = 0  # next grid point not yet assigned to a chunk
    segment = 0  # index into laplacians (changes at every switch)
    laplacians = [Lmat]

    def output(t_a: float, t_b: float, hs: float) -> None:
        """Assign the grid points in [t_a, t_b) to the current step's interpolant."""
        nonlocal out_next
        if out_next < n_grid and grid[out_next] < t_b:
            j = int(np.searchsorted(grid, t_b, side="left"))
            chunks.append(
                (out_next, j, t_a, hs, Rk[hermite_rows], Hs.copy(), S_held.copy(), segment)
            )
            out_next = j

    etad_c = Hq[4]
    W2 = np.empty((2, nw))  # quartic state and derivative at the event
    f_ev = W2[1]
    hc0, hc1, hc2, hc3 = _HERMITE_AT_C.tolist()
    hc7 = np.zeros(7)  # cubic Hermite at c as weights of the rows of Rk
    hc4 = np.zeros(4)  # ... of the rows of Hs
    wq = np.zeros((2, 7))  # quartic value / derivative weights of the rows of Rk
    wq3 = wq.reshape(2, 1, 7)
    VQ = np.zeros((2, 5, 7))  # powers of theta -> those weights (for the step length hc_for)
    VE = np.zeros((5, 5))  # powers of theta -> quartic weights of the rows of Hq
    hc_for = [-1.0]  # the step length hc7, hc4 were built for

    def event_state_quartic(theta: float, hs: float) -> None:
        """(w0, eta0) <- state at theta, f_ev <- f there (old inputs), from the quartic.

        The quartic matches the values and derivatives at both ends and the
        derivative at theta = 1/4, evaluated by one right-hand side on the cubic
        Hermite state there (see :data:`_QUARTIC_C`).  Its derivative at theta
        (error O(dt^4)) replaces a right-hand side at the event: as the first
        RK4 stage of the next step it contributes O(dt^5) to the local error.
        """
        if hc_for[0] != hs:
            hc7[0], hc7[1], hc7[5], hc7[6] = hc0, hs * hc1, hc2, hs * hc3
            hc4[:] = (hc0, hs * hc1, hc2, hs * hc3)
            VQ[:], VE[:] = _quartic_row_maps(hs)
            hc_for[0] = hs
        np.dot(hc7, Rk, out=a_w)
        rhs(k2)  # f at theta = c, old inputs
        t2 = theta * theta
        PW = np.array(
            [[1.0, theta, t2, t2 * theta, t2 * t2], [0.0, 1.0, 2 * theta, 3 * t2, 4 * t2 * theta]]
        )
        np.matmul(PW[:, None, :], VQ, out=wq3)  # value and derivative weights of Rk's rows
        if dynamic:
            # eta'(c) from the Hermite eta and e at c; rows of Hq: eta0, eta0', eta1, eta1', eta'(c)
            np.subtract(negbeta * (hc4 @ Hs), rate * esq_of(a_w @ LselT), out=etad_c)
            eta_new = (PW[0] @ VE) @ Hq
        np.dot(wq, Rk, out=W2)
        w0[:] = W2[0]
        if dynamic:
            eta0[:] = eta_new

    consts_dt = _StepConstants(dt, beta, rate, dynamic)
    T = setup.t_final
    switches = list(setup.switches)
    sw_ptr = 0
    periods = setup.periods
    if periods is not None:
        k_sample = np.ones(N)
        next_sample = periods.copy()
    t = 0.0
    eta0[:] = eta_init
    np.dot(w0, LselT, out=S0)
    g0 = bn * (esq_of(S0) - eta0)
    fire(range(N), 0.0, _INITIAL, S0, g0 if state_rule else np.zeros(N))
    restart()
    n_rhs += 1

    while True:
        t_stop = T
        if sw_ptr < len(switches):
            t_stop = min(t_stop, switches[sw_ptr])
        if periods is not None:
            t_stop = min(t_stop, float(next_sample.min()))
        while t < t_stop:
            remaining = t_stop - t
            to_stop = remaining <= dt * (1 + 1e-12)
            if to_stop:
                hs = remaining
                cst = _StepConstants(hs, beta, rate, dynamic) if state_rule else consts_dt
            else:
                hs = dt
                cst = consts_dt
            bern = step(hs, cst)
            n_rhs += 4
            n_steps += 1
            t_end = t_stop if to_stop else t + hs
            theta_ev = None
            if bern is not None:
                mx = bern.max()
                if not mx < 0.0:
                    if not np.isfinite(mx):
                        raise FloatingPointError(
                            f"the state became non-finite near t = {t:.6g} "
                            "(unstable loop or dt too large)"
                        )
                    cand = np.flatnonzero(bern.max(axis=1) >= 0.0)
                    n_cand += cand.size
                    tol_theta = xtol / hs
                    roots: dict[int, float] = {}
                    cb = bern[cand]
                    cpow = (cb @ _BERN_TO_POW_T).tolist()
                    for i, bl, pl in zip(cand.tolist(), cb.tolist(), cpow, strict=True):
                        r = _earliest_root(bl, tol_theta, pl)
                        if r is not None:
                            roots[i] = r
                    if roots:
                        theta_ev = min(roots.values())
                        agents = [i for i, r in roots.items() if r <= theta_ev + tol_theta]
            elif not np.isfinite(w1).all():
                raise FloatingPointError(
                    f"the state became non-finite near t = {t:.6g} (unstable loop or dt too large)"
                )
            if theta_ev is None:
                output(t, t_end, hs)
                advance()
                t = t_end
                continue
            # event inside the step at t_ev = t + theta hs: output from this
            # step's interpolant, then move the state to the event
            h_ev = theta_ev * hs
            t_ev = t + h_ev
            output(t, t_ev, hs)
            if h_ev > 0.0:
                if restep:
                    step(h_ev, _StepConstants(h_ev, beta, rate, dynamic))
                    n_rhs += 4
                    advance()
                else:
                    event_state_quartic(theta_ev, hs)
                    n_rhs += 1
            elif not restep:
                f_ev[:] = f0  # event at the step's start: f there is known
            np.dot(w0, LselT, out=S0)
            esq_ev = esq_of(S0)
            gev = bn * (esq_ev - eta0)
            due = set(agents)
            if gev.max() >= 0.0:
                due |= {int(j) for j in np.flatnonzero(gev >= 0.0)}
            fired = sorted(due)
            t = t_ev
            if restep:
                fire(fired, t_ev, _TRIGGER, S0, gev)
                restart()
                n_rhs += 1
            else:
                # f is affine in the held inputs: f_new = f_old + (c_new - c_old)
                np.subtract(f_ev, cvec, out=f0)
                fire(fired, t_ev, _TRIGGER, S0, gev)
                f0 += cvec
                np.dot(f0, LselT, out=dS0)
                esq_ev[fired] = 0.0  # e_i = 0 right after agent i's reset
                np.subtract(negbeta * eta0, rate * esq_ev, out=etad0)
        # --- at a stop time (exactly) ---
        t = t_stop
        rec.stops.append(t)
        if t >= T:
            break
        if sw_ptr < len(switches) and switches[sw_ptr] == t:
            Lmat = net.laplacian_at(t)
            LselT[Np:, :] = -np.kron(Lmat, np.eye(p)).T
            laplacians.append(Lmat)
            segment += 1
            sw_ptr += 1
        np.dot(w0, LselT, out=S0)
        if periods is not None:
            due_p = np.flatnonzero(next_sample == t)
            if due_p.size:
                fire(due_p.tolist(), t, _PERIODIC, S0, np.zeros(N))
                k_sample[due_p] += 1
                next_sample[due_p] = k_sample[due_p] * periods[due_p]
        if state_rule:
            g_now = bn * (esq_of(S0) - eta0)
            jumped = np.flatnonzero(g_now >= 0.0)
            if jumped.size:
                fire(jumped.tolist(), t, _SWITCH, S0, g_now)
        restart()
        n_rhs += 1

    # evaluate the deferred output, one pass per graph segment
    seg_of = np.array([c[7] for c in chunks], dtype=int)
    for sg in np.unique(seg_of):
        sel = [c for c in chunks if c[7] == sg]
        lens = np.array([c[1] - c[0] for c in sel])
        idx = np.concatenate([np.arange(c[0], c[1]) for c in sel])
        t_a = np.repeat([c[2] for c in sel], lens)
        hs_pt = np.repeat([c[3] for c in sel], lens)
        basis = _hermite_basis((grid[idx] - t_a) / hs_pt, hs_pt)
        Zp = np.repeat(np.stack([c[4] for c in sel]), lens, axis=0)
        Hp = np.repeat(np.stack([c[5] for c in sel]), lens, axis=0)
        Sp = np.repeat(np.stack([c[6] for c in sel]), lens, axis=0)
        W = np.einsum("kq,kqw->kw", basis, Zp)
        k = idx.size
        rec.store(
            idx,
            W[:, :Np].reshape(k, N, p),
            W[:, Np:].reshape(k, N, p),
            np.einsum("kq,kqn->kn", basis, Hp) * h_scale,
            Sp.reshape(k, N, p),
            laplacians[int(sg)],
        )
    # final grid point(s) at t_final
    rec.idx = out_next
    idx = rec.points_before(T, inclusive=True)
    if idx.size:
        k = idx.size
        rec.store(
            idx,
            np.broadcast_to(w0[:Np].reshape(N, p), (k, N, p)),
            np.broadcast_to(w0[Np:].reshape(N, p), (k, N, p)),
            np.broadcast_to(eta0 * h_scale, (k, N)),
            S_held2,
            Lmat,
        )
    stats: dict[str, float] = {
        "wall_time": _time.perf_counter() - wall0,
        "n_steps": float(n_steps),
        "n_rhs": float(n_rhs),
        "n_candidates": float(n_cand),
        "dt": dt,
    }
    h_init = eta_init * h_scale if state_rule else np.zeros(N)
    W0 = _initial_W(setup, h_init)
    if W0 is not None:
        stats["W_initial"] = W0
    return rec.result(f"rk4-hermite-{event_state}", xtol, stats)


def __getattr__(name: str) -> object:
    """``simulate_batch`` lives in :mod:`consensus_verify.sim.batched` (imported on first use)."""
    if name == "simulate_batch":
        from consensus_verify.sim.batched import simulate_batch

        return simulate_batch
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
