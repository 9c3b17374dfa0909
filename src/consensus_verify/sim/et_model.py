"""The closed loop's data and results for the event-triggered simulators (Arsal et al. (2024)).

Network description (:class:`EventTriggeredNetwork`, :class:`LinkFailure`), the
optional Lyapunov recording (:class:`LyapunovSpec`), the result of a simulation
(:class:`EventTriggeredResult`) and the input checks and output recorder shared
by :func:`consensus_verify.sim.event_triggered.simulate`,
:func:`consensus_verify.sim.event_triggered.simulate_reference` and
:func:`consensus_verify.sim.batched.simulate_batch`.  Import these names from
:mod:`consensus_verify.sim.event_triggered` (they are re-exported there).

Index convention: agents and links are 0-based; ``(i, j)`` is the link on
which agent ``i`` receives from agent ``j`` (``a_ij``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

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
        N = self.adjacency.shape[0]  # >= 1: validate_adjacency refuses an empty graph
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

