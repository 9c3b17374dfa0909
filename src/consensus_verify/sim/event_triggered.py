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

Two simulators return the same :class:`EventTriggeredResult`:

:func:`simulate` (the fast path)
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

Index convention: agents and links are 0-based; ``(i, j)`` is the link on
which agent ``i`` receives from agent ``j`` (``a_ij``).
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from math import comb

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import solve_ivp

from consensus_verify._validation import (
    FloatArray,
    as_matrix,
    as_square_matrix,
    as_vector,
    check_positive,
)
from consensus_verify.triggering import (
    DynamicTrigger,
    PeriodicSampler,
    StaticTrigger,
    TriggerCoefficients,
    ZeroThresholdTrigger,
    lyapunov_value,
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

#: Names of the event causes recorded in :attr:`EventTriggeredResult.event_cause`.
CAUSES: tuple[str, ...] = ("initial", "trigger", "switch", "periodic")
_INITIAL, _TRIGGER, _SWITCH, _PERIODIC = range(4)

Nonlinearity = Callable[[FloatArray], ArrayLike]


class TooManyEventsError(RuntimeError):
    """The simulation exceeded ``max_events`` (a sign of (near-)Zeno behaviour)."""


# ---------------------------------------------------------------------------
# Network description
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class LinkFailure:
    """Links ``(i, j)`` (agent ``i`` receives from ``j``) with ``a_ij = 0`` on ``[t_start, t_end)``."""

    t_start: float
    t_end: float
    links: tuple[tuple[int, int], ...]

    @classmethod
    def coerce(cls, item: LinkFailure | Sequence[object], n_agents: int) -> LinkFailure:
        """Validate a :class:`LinkFailure` or a ``(t_start, t_end, [(i, j), ...])`` tuple."""
        raw: Sequence[object]
        if isinstance(item, LinkFailure):
            raw = (item.t_start, item.t_end, item.links)
        else:
            raw = item
        try:
            r0, r1, links = raw
        except (TypeError, ValueError) as exc:
            raise ValueError(
                f"a link failure must be (t_start, t_end, [(i, j), ...]), got {item!r}"
            ) from exc
        t0 = check_positive(r0, "link failure t_start", allow_zero=True)
        t1 = check_positive(r1, "link failure t_end")
        if not t1 > t0:
            raise ValueError(f"link failure interval must have t_end > t_start, got [{t0}, {t1})")
        out = []
        if not isinstance(links, Sequence | np.ndarray) or isinstance(links, str):
            raise ValueError(f"failed links must be a sequence of pairs (i, j), got {links!r}")
        for link in links:
            try:
                i, j = (int(v) for v in link)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"a failed link must be a pair (i, j), got {link!r}") from exc
            if not (0 <= i < n_agents and 0 <= j < n_agents):
                raise ValueError(
                    f"failed link {(i, j)} out of range for {n_agents} agents (0-based)"
                )
            if i == j:
                raise ValueError(f"failed link {(i, j)} is a self-loop")
            out.append((i, j))
        if not out:
            raise ValueError(f"link failure on [{t0}, {t1}) lists no links")
        return cls(float(t0), float(t1), tuple(out))


class EventTriggeredNetwork:
    """The agents, observers, gains and (time-varying) graph of the closed loop.

    Parameters
    ----------
    A, B, C:
        The linear part of each agent (``p x p``, ``p x q``, ``r x p``).
    K:
        Consensus gain (``q x p``): ``u_i = K s_i(t_k^i)``.
    L_ob:
        Observer gain (``p x r``).
    adjacency:
        ``N x N`` non-negative weights, ``a_ij > 0`` when ``i`` receives from ``j``
        (validated by :func:`consensus_verify.graphs.validate_adjacency`).
    H, phi:
        Optional nonlinearity ``H phi(x)`` (``p x m`` and a callable).  ``phi`` must
        be vectorised over leading axes: given an array of shape ``(k, p)`` it
        returns shape ``(k, m)`` (e.g. a :class:`consensus_verify.nonlinear.CubicDrag`).
        ``phi = None`` gives linear agents.
    link_failures:
        :class:`LinkFailure` objects or ``(t_start, t_end, [(i, j), ...])`` tuples;
        a failed link has ``a_ij = 0`` on ``[t_start, t_end)``.  Failing a link
        that is already absent is allowed (it changes nothing).

    Raises ``ValueError`` on shape mismatches, NaN/inf, a bad adjacency or a
    ``phi`` that returns the wrong shape.
    """

    def __init__(
        self,
        A: ArrayLike,
        B: ArrayLike,
        C: ArrayLike,
        K: ArrayLike,
        L_ob: ArrayLike,
        adjacency: ArrayLike,
        *,
        H: ArrayLike | None = None,
        phi: Nonlinearity | None = None,
        link_failures: Sequence[LinkFailure | Sequence[object]] = (),
    ) -> None:
        from consensus_verify.graphs import validate_adjacency

        self.A = as_square_matrix(A, "A")
        p = self.A.shape[0]
        self.B = as_matrix(B, "B", rows=p)
        self.C = as_matrix(C, "C", cols=p)
        self.K = as_matrix(K, "K", rows=self.B.shape[1], cols=p)
        self.L_ob = as_matrix(L_ob, "L_ob", rows=p, cols=self.C.shape[0])
        checked = validate_adjacency(adjacency)
        # sparse in -> dense here: the simulator's matrices are dense (small networks)
        dense = checked.toarray() if hasattr(checked, "toarray") else checked
        self.adjacency = as_square_matrix(dense, "adjacency")
        N = self.adjacency.shape[0]
        if N < 1:
            raise ValueError("the network needs at least one agent")
        if (H is None) != (phi is None):
            raise ValueError("H and phi must be given together (H phi(x) is the nonlinear term)")
        self.phi = phi
        if H is not None and phi is not None:
            self.H = as_matrix(H, "H", rows=p)
            probe = np.asarray(phi(np.zeros((2, p))), dtype=float)
            if probe.shape != (2, self.H.shape[1]):
                raise ValueError(
                    f"phi must map an array of shape (k, p) = (2, {p}) to (k, m) = (2, {self.H.shape[1]}) "
                    f"(vectorised over rows, m = columns of H), got shape {probe.shape}"
                )
        else:
            self.H = np.zeros((p, 0))
        self.link_failures = tuple(LinkFailure.coerce(f, N) for f in link_failures)

    @property
    def n_agents(self) -> int:
        return int(self.adjacency.shape[0])

    @property
    def n_states(self) -> int:
        return int(self.A.shape[0])

    @property
    def n_inputs(self) -> int:
        return int(self.B.shape[1])

    def switch_times(self, t_final: float = math.inf) -> FloatArray:
        """Sorted distinct times in ``(0, t_final)`` at which the adjacency changes."""
        ts = {f.t_start for f in self.link_failures} | {f.t_end for f in self.link_failures}
        return np.array(sorted(t for t in ts if 0.0 < t < t_final), dtype=float)

    def adjacency_at(self, t: float) -> FloatArray:
        """The adjacency in force at time ``t`` (failures are half-open ``[t_start, t_end)``)."""
        adj = self.adjacency.copy()
        for f in self.link_failures:
            if f.t_start <= t < f.t_end:
                for i, j in f.links:
                    adj[i, j] = 0.0
        return adj

    def laplacian_at(self, t: float) -> FloatArray:
        """``L(t) = D(t) - A(t)`` (row sums on the diagonal)."""
        adj = self.adjacency_at(t)
        return np.diag(adj.sum(axis=1)) - adj


@dataclass(frozen=True)
class LyapunovSpec:
    """``P``, ``Gamma`` (``p x p``, positive definite) and ``zeta`` (length ``N``) for ``W(t)``.

    ``W = x~^T (I (x) Gamma) x~ + s^T (diag(zeta) (x) P) s + sum_i h_i`` (Arsal et al.
    (2024), proof of Theorem 1; :func:`consensus_verify.triggering.lyapunov_value`).
    """

    P: FloatArray
    Gamma: FloatArray
    zeta: FloatArray


@dataclass(frozen=True)
class EventTriggeredResult:
    """Trajectories on the output grid and the event record of one simulation.

    Arrays on the grid ``t`` (length ``T``): ``x``, ``xhat`` (``T x N x p``), ``u``
    (``T x N x q``, the held inputs, right-continuous), ``h`` and ``g`` (``T x N``:
    internal variables and trigger functions; zeros for a periodic sampler),
    ``W`` (``T``, only when a :class:`LyapunovSpec` was given).

    Events: ``event_time``, ``event_agent``, ``event_cause`` (index into
    :data:`CAUSES`), ``event_g`` (the trigger function just before the reset;
    ``~0`` for a ``"trigger"`` event) and ``event_h`` (``h_i`` at the event), all
    in chronological order.  Every agent has an ``"initial"`` event at ``t = 0``.

    ``stop_times``: every time the integrator was made to land on exactly
    (link switches, periodic samples, ``t_final``), in order.
    """

    t: FloatArray
    x: FloatArray
    xhat: FloatArray
    u: FloatArray
    h: FloatArray
    g: FloatArray
    W: FloatArray | None
    event_time: FloatArray
    event_agent: np.ndarray
    event_cause: np.ndarray
    event_g: FloatArray
    event_h: FloatArray
    stop_times: FloatArray
    switch_times: FloatArray
    n_agents: int
    method: str
    xtol: float
    stats: dict[str, float] = field(default_factory=dict)

    def event_times(self, causes: Sequence[str] | None = None) -> tuple[FloatArray, ...]:
        """Per-agent event times (optionally only the given causes)."""
        keep = np.ones(self.event_time.shape, dtype=bool)
        if causes is not None:
            bad = set(causes) - set(CAUSES)
            if bad:
                raise ValueError(f"unknown causes {sorted(bad)}; known: {CAUSES}")
            keep = np.isin(self.event_cause, [CAUSES.index(c) for c in causes])
        return tuple(self.event_time[keep & (self.event_agent == i)] for i in range(self.n_agents))

    def inter_event_times(self) -> tuple[FloatArray, ...]:
        """Per-agent ``t_{k+1}^i - t_k^i``."""
        return tuple(np.diff(t) for t in self.event_times())

    def events_per_agent(
        self, causes: Sequence[str] | None = ("trigger", "switch", "periodic")
    ) -> np.ndarray:
        """Number of events of each agent (by default excluding the initial one)."""
        return np.array([t.size for t in self.event_times(causes)], dtype=int)

    def forced_mask(self) -> tuple[np.ndarray, ...]:
        """Per agent, aligned with :meth:`event_times`: ``True`` for events not caused by ``g = 0``."""
        return tuple(
            self.event_cause[self.event_agent == i] != _TRIGGER for i in range(self.n_agents)
        )


# ---------------------------------------------------------------------------
# Shared preparation
# ---------------------------------------------------------------------------


@dataclass
class _Setup:
    net: EventTriggeredNetwork
    coeffs: TriggerCoefficients | None  # None for a periodic sampler
    periods: FloatArray | None
    x0: FloatArray
    xhat0: FloatArray
    t_final: float
    grid: FloatArray
    switches: FloatArray
    lyap: LyapunovSpec | None
    max_events: int


def _prepare(
    network: EventTriggeredNetwork,
    rule: object,
    x0: ArrayLike,
    xhat0: ArrayLike,
    t_final: float,
    t_eval: ArrayLike | None,
    n_eval: int,
    lyapunov: LyapunovSpec | None,
    max_events: int,
) -> _Setup:
    if not isinstance(network, EventTriggeredNetwork):
        raise ValueError(f"network must be an EventTriggeredNetwork, got {type(network).__name__}")
    N, p = network.n_agents, network.n_states
    if isinstance(rule, ZeroThresholdTrigger):
        rule.check_simulable()
    coeffs: TriggerCoefficients | None = None
    periods: FloatArray | None = None
    if isinstance(rule, DynamicTrigger | StaticTrigger):
        coeffs = rule.coefficients(N)
    elif isinstance(rule, PeriodicSampler):
        periods = rule.periods(N)
    else:
        raise ValueError(
            "rule must be a DynamicTrigger, StaticTrigger or PeriodicSampler "
            f"(consensus_verify.triggering), got {type(rule).__name__}"
        )
    X0 = as_matrix(x0, "x0", rows=N, cols=p)
    Xh0 = as_matrix(xhat0, "xhat0", rows=N, cols=p)
    T = check_positive(t_final, "t_final")
    if t_eval is None:
        if int(n_eval) != n_eval or n_eval < 2:
            raise ValueError(f"n_eval must be an integer >= 2, got {n_eval!r}")
        grid = np.linspace(0.0, T, int(n_eval))
    else:
        grid = as_vector(t_eval, "t_eval")
        if grid.size == 0:
            raise ValueError("t_eval must not be empty")
        if np.any(np.diff(grid) <= 0):
            raise ValueError("t_eval must be strictly increasing")
        if grid[0] < 0 or grid[-1] > T:
            raise ValueError(f"t_eval must lie in [0, t_final] = [0, {T}]")
    if lyapunov is not None:
        lyapunov = LyapunovSpec(
            P=as_square_matrix(lyapunov.P, "P", size=p),
            Gamma=as_square_matrix(lyapunov.Gamma, "Gamma", size=p),
            zeta=as_vector(lyapunov.zeta, "zeta", size=N),
        )
    if int(max_events) != max_events or max_events < 1:
        raise ValueError(f"max_events must be a positive integer, got {max_events!r}")
    return _Setup(
        net=network,
        coeffs=coeffs,
        periods=periods,
        x0=X0,
        xhat0=Xh0,
        t_final=T,
        grid=grid,
        switches=network.switch_times(T),
        lyap=lyapunov,
        max_events=int(max_events),
    )


class _Recorder:
    """Output-grid storage and event log shared by both simulators."""

    def __init__(self, setup: _Setup) -> None:
        net = setup.net
        n_t, N, p, q = setup.grid.size, net.n_agents, net.n_states, net.n_inputs
        self.setup = setup
        self.grid = setup.grid
        self.idx = 0  # next grid point to fill
        self.x = np.empty((n_t, N, p))
        self.xhat = np.empty((n_t, N, p))
        self.u = np.empty((n_t, N, q))
        self.h = np.empty((n_t, N))
        self.g = np.zeros((n_t, N))
        self.W = np.empty(n_t) if setup.lyap is not None else None
        self.ev_t: list[float] = []
        self.ev_i: list[int] = []
        self.ev_c: list[int] = []
        self.ev_g: list[float] = []
        self.ev_h: list[float] = []
        self.stops: list[float] = []

    def points_before(self, t_end: float, inclusive: bool = False) -> np.ndarray:
        """Indices of the unfilled grid points ``< t_end`` (``<=`` if inclusive)."""
        j = int(np.searchsorted(self.grid, t_end, side="right" if inclusive else "left"))
        out = np.arange(self.idx, max(j, self.idx))
        return out

    def store(
        self,
        idx: np.ndarray,
        X: FloatArray,
        Xh: FloatArray,
        h: FloatArray,
        S_held: FloatArray,
        L: FloatArray,
    ) -> None:
        """Store states ``X, Xh`` (``k x N x p``), ``h`` (``k x N``) at grid indices ``idx``."""
        if idx.size == 0:
            return
        s = self.setup
        K = s.net.K
        self.x[idx] = X
        self.xhat[idx] = Xh
        self.h[idx] = h
        self.u[idx] = S_held @ K.T
        S = -np.einsum("ij,kjp->kip", L, Xh)
        if s.coeffs is not None:
            E = (S_held[None] if S_held.ndim == 2 else S_held) - S
            self.g[idx] = s.coeffs.bhat_norm * np.einsum("kip,kip->ki", E, E) - s.coeffs.pi * h
        if self.W is not None and s.lyap is not None:
            xt = X - Xh
            G, P, z = s.lyap.Gamma, s.lyap.P, s.lyap.zeta
            self.W[idx] = (
                np.einsum("kip,pq,kiq->k", xt, G, xt)
                + np.einsum("i,kip,pq,kiq->k", z, S, P, S)
                + h.sum(axis=1)
            )
        self.idx = max(self.idx, int(idx[-1]) + 1)

    def event(self, t: float, i: int, cause: int, g: float, h: float) -> None:
        self.ev_t.append(t)
        self.ev_i.append(i)
        self.ev_c.append(cause)
        self.ev_g.append(g)
        self.ev_h.append(h)
        if len(self.ev_t) > self.setup.max_events:
            raise TooManyEventsError(
                f"more than max_events = {self.setup.max_events} events by t = {t:.6g} "
                "(near-Zeno triggering?); raise max_events if this is expected"
            )

    def result(self, method: str, xtol: float, stats: dict[str, float]) -> EventTriggeredResult:
        s = self.setup
        if self.idx != self.grid.size:  # pragma: no cover - guarded by the loops
            raise RuntimeError(f"internal error: filled {self.idx} of {self.grid.size} grid points")
        order = np.argsort(np.asarray(self.ev_t), kind="stable")
        return EventTriggeredResult(
            t=self.grid.copy(),
            x=self.x,
            xhat=self.xhat,
            u=self.u,
            h=self.h,
            g=self.g,
            W=self.W,
            event_time=np.asarray(self.ev_t, dtype=float)[order],
            event_agent=np.asarray(self.ev_i, dtype=int)[order],
            event_cause=np.asarray(self.ev_c, dtype=int)[order],
            event_g=np.asarray(self.ev_g, dtype=float)[order],
            event_h=np.asarray(self.ev_h, dtype=float)[order],
            stop_times=np.asarray(self.stops, dtype=float),
            switch_times=s.switches.copy(),
            n_agents=s.net.n_agents,
            method=method,
            xtol=xtol,
            stats=stats,
        )


def _initial_W(setup: _Setup, h0: FloatArray) -> float | None:
    if setup.lyap is None:
        return None
    lp = setup.lyap
    return lyapunov_value(
        setup.x0, setup.xhat0, h0, setup.net.adjacency_at(0.0), lp.P, lp.Gamma, lp.zeta
    )


# ---------------------------------------------------------------------------
# Polynomial machinery of the fast path
# ---------------------------------------------------------------------------

# |e(theta)|^2 for a cubic Bezier curve e with control points P_0..P_3 is a
# degree-6 Bernstein polynomial with coefficients
#   b_k = sum_{i+j=k} C(3,i) C(3,j) / C(6,k) <P_i, P_j>,
# and a cubic with Bezier ordinates H_0..H_3 elevates to degree 6 by
#   b_k = sum_i C(3,i) C(3,k-i) / C(6,k) H_i.
_GRAM_TO_BERN = np.zeros((7, 16))
_ELEVATE_3_6 = np.zeros((7, 4))
for _i in range(4):
    for _j in range(4):
        _GRAM_TO_BERN[_i + _j, 4 * _i + _j] = comb(3, _i) * comb(3, _j) / comb(6, _i + _j)
        _ELEVATE_3_6[_i + _j, _i] = comb(3, _i) * comb(3, _j) / comb(6, _i + _j)
# Bernstein (degree 6) -> power basis: B_k^6(t) = C(6,k) t^k (1-t)^(6-k).
_BERN_TO_POW = np.zeros((7, 7))
for _k in range(7):
    for _m in range(_k, 7):
        _BERN_TO_POW[_m, _k] = comb(6, _k) * comb(6 - _k, _m - _k) * (-1) ** (_m - _k)


_BERN_TO_POW_T = _BERN_TO_POW.T.copy()


def _split(b: list[float]) -> tuple[list[float], list[float]]:
    """de Casteljau subdivision of Bernstein coefficients at the midpoint."""
    left = [b[0]]
    right = [b[-1]]
    w = list(b)
    for _ in range(len(b) - 1):
        w = [0.5 * (w[k] + w[k + 1]) for k in range(len(w) - 1)]
        left.append(w[0])
        right.append(w[-1])
    right.reverse()
    return left, right


# ---------------------------------------------------------------------------
# Fast simulator
# ---------------------------------------------------------------------------

# Gauss-Legendre nodes/weights on [0, 1] for the exponential quadrature of h:
# 8 nodes integrate polynomials of degree 15 exactly; the integrand is a
# degree-6 polynomial times exp(-a (1 - theta)) with a = beta dt << 1, so the
# quadrature error (~a^10 / 10!) is far below the O(dt^5) local error of RK4.
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_GL_X = 0.5 * (_GL_X + 1.0)
_GL_W = 0.5 * _GL_W
_BERN_AT_GL = np.array([[comb(6, k) * x**k * (1 - x) ** (6 - k) for k in range(7)] for x in _GL_X])
# Event state: the quartic q on [0, 1] with q(0), q(1), q'(0), q'(1) and q'(c).
# (c = 1/2 is singular: Simpson's rule integrates the cubic q' exactly, so the
# four derivative data and q(1) - q(0) are dependent; c = 1/4 gives cond ~ 1e2.)
# With exact data the interpolation error is O(h^5); the derivative at c is
# f evaluated on the cubic Hermite state there (error O(h^4)), which enters the
# value multiplied by h, so the event state keeps an O(h^5) local error.
_QUARTIC_C = 0.25
_QUARTIC_VINV = np.linalg.inv(
    np.array(
        [
            [1, 0, 0, 0, 0],
            [1, 1, 1, 1, 1],
            [0, 1, 0, 0, 0],
            [0, 1, 2, 3, 4],
            [0, 1, 2 * _QUARTIC_C, 3 * _QUARTIC_C**2, 4 * _QUARTIC_C**3],
        ],
        dtype=float,
    )
)
# cubic Hermite basis [h00, h10, h01, h11] at c (multiply h10, h11 by the step)
_HERMITE_AT_C = np.array(
    [
        2 * _QUARTIC_C**3 - 3 * _QUARTIC_C**2 + 1,
        _QUARTIC_C**3 - 2 * _QUARTIC_C**2 + _QUARTIC_C,
        3 * _QUARTIC_C**2 - 2 * _QUARTIC_C**3,
        _QUARTIC_C**3 - _QUARTIC_C**2,
    ]
)


def _quartic_row_maps(hs: float) -> tuple[FloatArray, FloatArray]:
    """Maps from ``[1, theta, .., theta^4]`` (and its derivative) to weights of stored rows.

    ``VQ[0]``: value weights of the RK rows ``[w0, f0, f(c), k3, k4, w1, f1]``;
    ``VQ[1]``: derivative weights divided by ``hs`` (the state derivative);
    ``VE``: value weights of ``[eta0, eta0', eta1, eta1', eta'(c)]``.  The quartic's
    data are ``[y0, y1, hs y0', hs y1', hs y'(c)]`` (see :data:`_QUARTIC_VINV`).
    """
    Mv = np.zeros((5, 7))
    Mv[0, 0], Mv[2, 1], Mv[4, 2], Mv[1, 5], Mv[3, 6] = 1.0, hs, hs, 1.0, hs
    Md = np.zeros((5, 7))
    Md[0, 0], Md[2, 1], Md[4, 2], Md[1, 5], Md[3, 6] = 1.0 / hs, 1.0, 1.0, 1.0 / hs, 1.0
    Me = np.zeros((5, 5))
    Me[0, 0], Me[2, 1], Me[1, 2], Me[3, 3], Me[4, 4] = 1.0, hs, 1.0, hs, hs
    VQ = np.stack([_QUARTIC_VINV @ Mv, _QUARTIC_VINV @ Md])
    return VQ, _QUARTIC_VINV @ Me


class _StepConstants:
    """Matrices of one step length ``hs`` (cached for the regular step ``dt``).

    ``T`` maps the per-agent Gram matrix of the rows ``[S_held, S0, S0', S1, S1']``
    (flattened, 25 entries) to the 7 Bernstein coefficients of ``||e_i(theta)||^2``
    on the cubic Hermite interpolant; when all agents share ``beta`` and
    ``nu pi`` an 8th column gives the exponential-quadrature term of ``eta``
    directly (``uniform``), otherwise ``Wq`` (one row per agent) is used.
    """

    __slots__ = ("hs", "T", "GhT", "Wq", "decay", "uniform")

    def __init__(self, hs: float, beta: FloatArray, rate: FloatArray, dynamic: bool) -> None:
        c = hs / 3.0
        self.hs = hs
        # Bezier control points of e = S_held - S(theta) from [S_held, S0, S0', S1, S1']
        Ce = np.array(
            [[1, -1, 0, 0, 0], [1, -1, -c, 0, 0], [1, 0, 0, -1, c], [1, 0, 0, -1, 0]], dtype=float
        )
        # ||e||^2 Bernstein = sum_ab G2B[k, ab] <P_a, P_b>, P_a = sum_r Ce[a, r] Sb_r
        T = np.einsum("kab,ar,bs->rsk", _GRAM_TO_BERN.reshape(7, 4, 4), Ce, Ce).reshape(25, 7)
        # Bezier ordinates of eta(theta) from [eta0, eta0', eta1, eta1'], elevated to degree 6
        Hc = np.array([[1, 0, 0, 0], [1, c, 0, 0], [0, 0, 1, -c], [0, 0, 1, 0]], dtype=float)
        self.GhT = (_ELEVATE_3_6 @ Hc).T.copy()
        self.uniform = bool(np.all(beta == beta[0]) and np.all(rate == rate[0]))
        if dynamic:
            a = beta * hs
            # Wq[i, k] = rate_i hs int_0^1 exp(-a_i (1 - theta)) B_k^6(theta) d theta
            self.Wq = (rate * hs)[:, None] * (
                (np.exp(-np.outer(a, 1.0 - _GL_X)) * _GL_W) @ _BERN_AT_GL
            )
            self.decay = np.exp(-a)
            if self.uniform:
                T = np.hstack([T, (T @ self.Wq[0])[:, None]])
        else:
            self.Wq = np.zeros((beta.size, 7))
            self.decay = np.ones(beta.size)
        self.T = T


def _hermite_basis(theta: FloatArray, hs: FloatArray | float) -> FloatArray:
    """Rows ``[h00, hs h10, h01, hs h11]`` of the cubic Hermite basis at ``theta``.

    Multiplying with the stacked data ``[y0, y0', y1, y1']`` gives the cubic that
    matches values and derivatives at both ends of a step of length ``hs``.
    """
    t2 = theta * theta
    t3 = t2 * theta
    return np.stack(
        [2 * t3 - 3 * t2 + 1, hs * (t3 - 2 * t2 + theta), 3 * t2 - 2 * t3, hs * (t3 - t2)], axis=-1
    )


def _polish(rc: list[float], lo: float, hi: float, flo: float, fhi: float, tol: float) -> float:
    """The root in ``(lo, hi)`` of a polynomial with ``p(lo) = flo < 0 < fhi = p(hi)``.

    ``rc`` are the power-basis coefficients, highest degree first.  Safeguarded
    Newton iteration from the regula-falsi point (bisection whenever a Newton
    step leaves the bracket); returns once the step or the bracket is below ``tol``.
    """
    x = lo - flo * (hi - lo) / (fhi - flo)
    for _ in range(200):
        f = 0.0
        d = 0.0
        for a in rc:
            d = d * x + f
            f = f * x + a
        if f < 0.0:
            lo = x
        else:
            hi = x
        xn = x - f / d if d > 0.0 else lo - 1.0
        if not lo < xn < hi:
            xn = 0.5 * (lo + hi)
        if abs(xn - x) <= 0.5 * tol or hi - lo <= tol:
            return xn
        x = xn
    return x  # pragma: no cover - the bracket halves at least every other iteration


def _earliest_root(bern: list[float], tol: float, power: list[float] | None = None) -> float | None:
    """Earliest ``theta`` in ``(0, 1]`` where the polynomial reaches 0, or ``None``.

    ``bern`` are the Bernstein coefficients on ``[0, 1]`` with ``bern[0] < 0``
    (``power``, optional, the same polynomial in the power basis).
    Sub-intervals whose coefficients are all negative are discarded (the
    polynomial is below their maximum); an interval whose coefficients change
    sign once, from negative to positive, contains exactly one root (Descartes'
    rule of signs in the Bernstein basis), located to ``tol``; otherwise the
    interval is halved (left half first).  An interval narrower than ``tol``
    that cannot be excluded is reported as a root at its left end (a tangency
    within ``tol``).
    """
    if power is None:
        power = (_BERN_TO_POW @ np.asarray(bern, dtype=float)).tolist()
    rc = power[::-1]
    stack: list[tuple[list[float], float, float]] = [(bern, 0.0, 1.0)]
    while stack:
        b, lo, hi = stack.pop()
        if max(b) < 0.0:
            continue
        if b[0] >= 0.0:
            return lo
        if b[-1] > 0.0:
            changes = 0
            prev = False  # b[0] < 0
            for v in b:
                cur = v >= 0.0
                if cur != prev:
                    changes += 1
                    prev = cur
            if changes == 1:
                # The power-basis values at the ends must agree in sign with the
                # Bernstein end coefficients (they can differ by round-off near 0).
                flo = 0.0
                fhi = 0.0
                for a in rc:
                    flo = flo * lo + a
                    fhi = fhi * hi + a
                if flo < 0.0 < fhi:
                    return _polish(rc, lo, hi, flo, fhi, tol)
        if hi - lo <= tol:
            return lo
        left, right = _split(b)
        mid = 0.5 * (lo + hi)
        stack.append((right, mid, hi))
        stack.append((left, lo, mid))
    return None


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
        """The trigger functions exactly as solve_ivp evaluates them (its event functions)."""
        if events is None:
            return np.full(N, -np.inf)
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


def __getattr__(name: str) -> object:
    """``simulate_batch`` lives in :mod:`consensus_verify.sim.batched` (imported on first use)."""
    if name == "simulate_batch":
        from consensus_verify.sim.batched import simulate_batch

        return simulate_batch
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
