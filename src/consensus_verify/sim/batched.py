"""Batched, event-local simulation of event-triggered consensus with exactly located events.

The closed loop is that of :mod:`consensus_verify.sim.event_triggered` (Arsal et
al. (2024), eqs. (1), (3), (6), (7), (16)).  Its structure makes the work of an
event *local*: the agents (and observers) are decoupled except through the held
inputs, ``u_i = K s_i(t_k^i)`` changes only at agent ``i``'s own events, and the
trigger function ``g_j`` of agent ``j`` depends on ``xhat_k`` of its in-neighbours
``k`` only.  So an event of agent ``i`` changes the trajectory of agent ``i`` alone
and the trigger functions of ``i`` and of the agents that receive from ``i``.

:func:`simulate_batch` integrates ``B`` independent networks of the same size
(one plant, per-network graphs, trigger parameters and initial states) in one
vectorised pass:

* every network advances on its own fixed grid of RK4 steps of length ``dt``
  (shortened to land on its link switches and on ``t_final``) -- the grid of a
  network depends on its own data only, so a network gives the same events
  alone or in any batch;
* each agent's state on a step is a *segment*: the RK4 step with the cubic
  Hermite interpolant (what the trigger test uses) and the quartic that also
  matches the derivative at a quarter of the segment (the event state, local
  error ``O(dt^5)``, as in :func:`~consensus_verify.sim.event_triggered.simulate`);
* each agent's trigger function on the rest of the step is the degree-6
  polynomial ``||e_j||^2 - eta_j`` of the Hermite data of ``s_j`` (a sum of the
  in-neighbours' cubics restricted to the same interval, hence a cubic) and of
  ``eta_j``; its Bernstein coefficients bound it, sub-intervals whose
  coefficients are all negative provably hold no event, and the earliest root
  is isolated (16 uniform sub-intervals, then safeguarded Newton to ``xtol``
  seconds, with the recursive de Casteljau search of the single-network fast
  path as the fallback for tangencies and multiple roots);
* events are processed in time order *per network* (in rounds: each round takes
  the earliest pending event of every network at once); at an event of agent
  ``i`` only agent ``i``'s segment is recomputed (an RK4 sub-step to the end of
  the step, from the quartic state at the event) and only the trigger
  polynomials of ``i`` and of its out-neighbours are rebuilt -- sparse rows of
  the Laplacian, no ``N x N`` work;
* ``eta_j`` is advanced by exact variation of constants over the polynomial
  ``||e_j||^2`` (8-point Gauss--Legendre quadrature, error far below the RK4
  local error), also to the instant at which a neighbour's event re-segments it.

The events are exact in the same sense as the single-network fast path: roots
of the trigger function *on the interpolant* to ``xtol``; event times carry the
``O(dt^4)`` integration error.  The step grid differs from that fast path
(which restarts the whole network's step at every event), so the two agree to
the integration error, not bitwise.

Two implementations of the same algorithm: ``kernel="numba"``
(:mod:`consensus_verify.sim._kernel`, plain loops, the networks one after the
other; used by default when ``phi`` is ``None`` or a
:class:`~consensus_verify.nonlinear.CubicDrag`) and ``kernel="numpy"`` (the
networks in lockstep, events in rounds; any vectorised ``phi``).  Measured on the
six-AUV example (benchmarks/bench_event_triggered.py, shared machine): the kernel
is ~40x the numpy path and ~140x the solve_ivp reference at the same event-time
accuracy.

Not supported here (use :func:`~consensus_verify.sim.event_triggered.simulate`):
periodic samplers, Lyapunov recording, ``event_state="restep"``.
"""

from __future__ import annotations

import time as _time
from collections.abc import Sequence
from math import comb

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike

from consensus_verify._validation import FloatArray, check_positive
from consensus_verify.sim.event_triggered import (
    _BERN_TO_POW_T,
    _GRAM_TO_BERN,
    _INITIAL,
    _QUARTIC_C,
    _QUARTIC_VINV,
    _SWITCH,
    _TRIGGER,
    EventTriggeredNetwork,
    EventTriggeredResult,
    TooManyEventsError,
    _earliest_root,
    _prepare,
    _Setup,
)
from consensus_verify.triggering import DynamicTrigger, StaticTrigger

__all__ = ["simulate_batch"]

_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_GL_X = 0.5 * (_GL_X + 1.0)
_GL_W = 0.5 * _GL_W
_ELEV_T = np.zeros((4, 7))  # cubic Bezier ordinates -> degree-6 Bernstein (transposed)
for _i in range(4):
    for _j in range(4):
        _ELEV_T[_i, _i + _j] = comb(3, _i) * comb(3, _j) / comb(6, _i + _j)
_G2B_T = _GRAM_TO_BERN.T.copy()  # (16, 7)
_NSUB = 16  # uniform sub-intervals of the vectorised root isolation


def _rows(X: FloatArray, M: FloatArray) -> FloatArray:
    """``X @ M`` row by row with a result that does not depend on the number of rows.

    (BLAS ``gemm`` may round a row differently depending on where it falls in the
    kernel's tiles; ``einsum`` computes every row the same way, so a network gives
    the same events alone or in any batch.)
    """
    return np.einsum("ki,ij->kj", X, M)


def _bern_basis(x: FloatArray) -> FloatArray:
    """``B_k^6(x)`` for ``k = 0..6``, shape ``x.shape + (7,)``."""
    x = np.asarray(x, dtype=float)[..., None]
    k = np.arange(7)
    c = np.array([comb(6, int(v)) for v in k], dtype=float)
    return np.asarray(c * x**k * (1.0 - x) ** (6 - k), dtype=float)


def _subdivision_matrix(n: int) -> FloatArray:
    """``(7, n*7)``: degree-6 Bernstein coefficients on [0,1] -> on each of ``n`` equal parts."""
    # sample-and-solve: Bernstein coefficients on [a, b] interpolate the values at 7 nodes
    nodes = np.linspace(0.0, 1.0, 7)
    Vinv = np.linalg.inv(_bern_basis(nodes))  # values at nodes -> coefficients
    out = np.zeros((7, n * 7))
    for j in range(n):
        xs = (j + nodes) / n
        # coefficients on part j = Vinv @ (values at its nodes) = Vinv @ B(xs) @ b
        out[:, 7 * j : 7 * j + 7] = _bern_basis(xs).T @ Vinv.T
    return out


_SUB = _subdivision_matrix(_NSUB)
_BERN_GL = _bern_basis(_GL_X)  # (8, 7): B_k^6 at the Gauss-Legendre nodes


def _quartic_values(
    W0: FloatArray, F0: FloatArray, W1: FloatArray, F1: FloatArray, Fc: FloatArray,
    ell: FloatArray, theta: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Value and time derivative of the quartic segments at ``theta`` (one pass)."""
    L = ell[:, None]
    data = np.concatenate([W0, W1, L * F0, L * F1, L * Fc], axis=1).reshape(-1, 5, W0.shape[1])
    q = np.matmul(_QUARTIC_VINV, data)  # (k, 5, d) power coefficients
    t = theta[:, None]
    t2 = t * t
    one = np.ones_like(t)
    pw = np.concatenate([one, t, t2, t2 * t, t2 * t2, 0.0 * t, one, 2 * t, 3 * t2, 4 * t2 * t], axis=1)
    vd = np.matmul(pw.reshape(-1, 2, 5), q)  # (k, 2, d)
    safe = np.where(ell > 0, ell, 1.0)[:, None]
    deriv = vd[:, 1] / safe
    zero = ell <= 0
    if np.any(zero):
        deriv[zero] = F0[zero]
    return vd[:, 0], deriv


def _hermite_rows(theta: FloatArray, ell: FloatArray) -> FloatArray:
    """``[h00, ell h10, h01, ell h11]`` at ``theta`` (rows)."""
    t2 = theta * theta
    t3 = t2 * theta
    return np.stack(
        [2 * t3 - 3 * t2 + 1, ell * (t3 - 2 * t2 + theta), 3 * t2 - 2 * t3, ell * (t3 - t2)], axis=-1
    )


def _vector_roots(bern: FloatArray, tol: FloatArray) -> FloatArray:
    """Earliest ``theta`` in ``[0, 1]`` where each polynomial (rows of Bernstein coefficients) reaches 0.

    ``nan`` where there is none.  Rigorous exclusion of the sub-intervals whose
    coefficients are all negative; a sub-interval with one sign change from
    negative to positive holds exactly one root, located by vectorised
    safeguarded Newton iteration to ``tol``; anything else (tangency, several
    roots in one sub-interval) goes to the recursive search
    :func:`consensus_verify.sim.event_triggered._earliest_root`.
    """
    k = bern.shape[0]
    out = np.full(k, np.nan)
    if k == 0:
        return out
    sub = _rows(bern, _SUB).reshape(k, _NSUB, 7)
    keep = sub.max(axis=2) >= 0.0
    has = keep.any(axis=1)
    if not has.any():
        return out
    rows = np.flatnonzero(has)
    first = np.argmax(keep[rows], axis=1)
    b = sub[rows, first]
    lo = first / _NSUB
    hi = lo + 1.0 / _NSUB
    at_lo = b[:, 0] >= 0.0
    sgn = b >= 0.0
    changes = np.count_nonzero(sgn[:, 1:] != sgn[:, :-1], axis=1)
    bracket = (~at_lo) & (b[:, -1] > 0.0) & (changes == 1)
    out[rows[at_lo]] = lo[at_lo]
    if bracket.any():
        r = rows[bracket]
        pw = _rows(bern[r], _BERN_TO_POW_T)  # power coefficients, lowest first
        a, c = lo[bracket].copy(), hi[bracket].copy()

        def horner(x: FloatArray) -> tuple[FloatArray, FloatArray]:
            f = np.zeros_like(x)
            d = np.zeros_like(x)
            for j in range(6, -1, -1):
                d = d * x + f
                f = f * x + pw[:, j]
            return f, d

        fa, _ = horner(a)
        fc, _ = horner(c)
        ok = (fa < 0.0) & (fc > 0.0)
        tl = tol[r]
        x = a - fa * (c - a) / np.where(ok, fc - fa, 1.0)
        done = ~ok
        res = np.full(r.size, np.nan)
        for _ in range(200):
            f, d = horner(x)
            neg = f < 0.0
            a = np.where(neg & ~done, x, a)
            c = np.where(~neg & ~done, x, c)
            with np.errstate(divide="ignore", invalid="ignore"):
                xn = np.where(d > 0.0, x - f / d, a - 1.0)
            bad = ~((a < xn) & (xn < c))
            xn = np.where(bad, 0.5 * (a + c), xn)
            conv = (~done) & ((np.abs(xn - x) <= 0.5 * tl) | (c - a <= tl))
            res[conv] = xn[conv]
            done |= conv
            x = xn
            if done.all():
                break
        good = ok & np.isfinite(res)
        out[r[good]] = res[good]
        # bracket lost to round-off at the ends: the recursive search decides
        for j in np.flatnonzero(~good):
            root = _earliest_root(bern[r[j]].tolist(), float(tol[r[j]]))
            out[r[j]] = np.nan if root is None else root
    other = ~(at_lo | bracket)
    for j in np.flatnonzero(other):
        rr = rows[j]
        root = _earliest_root(bern[rr].tolist(), float(tol[rr]))
        out[rr] = np.nan if root is None else root
    return out


class _RowsOp:
    """Sparse row-subset products with a CSR Laplacian (only the rows asked for are touched)."""

    def __init__(self, L: sp.csr_matrix) -> None:
        self.L = L
        self.indptr = L.indptr
        self.indices = L.indices
        self.data = L.data
        self.LT = L.T.tocsr()  # out-neighbours: column structure

    def entries(self, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Entry positions of ``rows`` (concatenated), the row of each entry, the row starts."""
        return _entries(self.indptr, rows)

    def matvec_rows(self, rows: np.ndarray, X: FloatArray) -> FloatArray:
        """``(L X)[rows]`` touching only the entries of those rows."""
        pos, _, offs = self.entries(rows)
        if pos.size == 0:
            return np.zeros((rows.size, X.shape[1]))
        contrib = self.data[pos, None] * X[self.indices[pos]]
        return np.add.reduceat(contrib, offs, axis=0)

    def out_neighbours(self, agents: np.ndarray) -> np.ndarray:
        """Agents ``j`` with ``L[j, a] != 0`` for some ``a`` in ``agents`` (incl. ``a`` itself)."""
        pos, _, _ = _entries(self.LT.indptr, agents)
        return np.unique(np.concatenate([agents, self.LT.indices[pos]]))


def _entries(indptr: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """CSR entry positions of ``rows`` (concatenated), the row of each entry, the row starts."""
    starts = indptr[rows]
    counts = indptr[rows + 1] - starts
    total = int(counts.sum())
    offs = np.cumsum(counts) - counts
    pos = np.repeat(starts - offs, counts) + np.arange(total)
    return pos, np.repeat(np.arange(rows.size), counts), offs


def _batch_laplacian(nets: Sequence[EventTriggeredNetwork], times: Sequence[float]) -> sp.csr_matrix:
    """Block-diagonal sparse Laplacian of the networks at their own times.

    Every row stores its diagonal entry, also when it is 0 (an agent whose
    in-links have all failed), so that no row of the CSR structure is empty.
    """
    rows, cols, vals = [], [], []
    for b, (net, t) in enumerate(zip(nets, times, strict=True)):
        adj = net.adjacency_at(t) if net.link_failures else net.adjacency
        n = adj.shape[0]
        i, j = np.nonzero(adj)
        off = b * n
        rows += [i + off, np.arange(n) + off]
        cols += [j + off, np.arange(n) + off]
        vals += [-adj[i, j], adj.sum(axis=1)]
    r, c, v = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
    L = sp.csr_matrix((v, (r, c)), shape=(r.max() + 1, r.max() + 1))
    L.sort_indices()
    return L


def simulate_batch(
    networks: Sequence[EventTriggeredNetwork],
    rules: Sequence[DynamicTrigger | StaticTrigger] | DynamicTrigger | StaticTrigger,
    x0: ArrayLike,
    xhat0: ArrayLike,
    t_final: float,
    *,
    dt: float = 5e-3,
    xtol: float = 1e-10,
    t_eval: ArrayLike | None = None,
    n_eval: int = 501,
    max_events: int = 1_000_000,
    kernel: str = "auto",
) -> list[EventTriggeredResult]:
    """Simulate ``B`` independent event-triggered networks of one size in one vectorised pass.

    Arsal et al. (2024), eqs. (1), (3), (6), (7), (16), with exactly located
    events (module docstring).

    Parameters
    ----------
    networks:
        ``B`` :class:`~consensus_verify.sim.event_triggered.EventTriggeredNetwork` with
        the same ``N`` and the same plant (``A, B, C, K, L_ob, H`` equal, the same
        ``phi`` object or equal ``CubicDrag``); graphs and link failures may differ.
    rules:
        One rule for all networks or one per network
        (:class:`~consensus_verify.triggering.DynamicTrigger` or
        :class:`~consensus_verify.triggering.StaticTrigger`; per-agent
        ``pi, beta, h0`` and per-rule ``nu, bhat_norm`` may differ).
    x0, xhat0:
        Initial states ``(B, N, p)`` (or ``(N, p)``, shared by all networks).
    t_final, dt, xtol, t_eval, n_eval, max_events:
        As for :func:`~consensus_verify.sim.event_triggered.simulate`
        (``max_events`` per network).
    kernel:
        ``"numpy"``: the vectorised numpy path (networks in lockstep, events in
        rounds: the earliest pending event of every network at once).
        ``"numba"``: the same algorithm compiled (:mod:`consensus_verify.sim._kernel`;
        ``phi`` must be ``None`` or a :class:`consensus_verify.nonlinear.CubicDrag`).
        ``"auto"`` (default): numba when it is installed and ``phi`` allows it.
        The two paths give the same events (times to round-off; the tests compare them).

    Returns one :class:`~consensus_verify.sim.event_triggered.EventTriggeredResult`
    per network (``method = "rk4-local-batch"``, ``W = None``).
    """
    nets = list(networks)
    if not nets:
        raise ValueError("simulate_batch needs at least one network")
    Bn = len(nets)
    rule_list = list(rules) if isinstance(rules, Sequence) else [rules] * Bn
    if len(rule_list) != Bn:
        raise ValueError(f"got {len(rule_list)} rules for {Bn} networks (give one, or one per network)")
    for r in rule_list:
        if not isinstance(r, DynamicTrigger | StaticTrigger):
            raise ValueError(
                "simulate_batch needs DynamicTrigger or StaticTrigger rules "
                f"(periodic samplers: use simulate), got {type(r).__name__}"
            )
    base = nets[0]
    if not isinstance(base, EventTriggeredNetwork):
        raise ValueError(f"networks must be EventTriggeredNetwork, got {type(base).__name__}")
    N, p = base.n_agents, base.n_states
    for b, net in enumerate(nets):
        if not isinstance(net, EventTriggeredNetwork):
            raise ValueError(f"network {b} is a {type(net).__name__}, not an EventTriggeredNetwork")
        if net.n_agents != N:
            raise ValueError(f"network {b} has {net.n_agents} agents, network 0 has {N} (one size per batch)")
        same = all(
            np.array_equal(getattr(net, m), getattr(base, m)) for m in ("A", "B", "C", "K", "L_ob", "H")
        ) and _same_phi(net.phi, base.phi)
        if not same:
            raise ValueError(f"network {b} has another plant (A, B, C, K, L_ob, H, phi): one plant per batch")
    X0 = np.asarray(x0, dtype=float)
    Xh0 = np.asarray(xhat0, dtype=float)
    if X0.ndim == 2:
        X0 = np.broadcast_to(X0, (Bn, *X0.shape))
    if Xh0.ndim == 2:
        Xh0 = np.broadcast_to(Xh0, (Bn, *Xh0.shape))
    if X0.shape != (Bn, N, p) or Xh0.shape != (Bn, N, p):
        raise ValueError(f"x0 and xhat0 must have shape ({Bn}, {N}, {p}) or ({N}, {p}), got {X0.shape}, {Xh0.shape}")
    setups: list[_Setup] = [
        _prepare(net, rule, X0[b], Xh0[b], t_final, t_eval, n_eval, None, max_events)
        for b, (net, rule) in enumerate(zip(nets, rule_list, strict=True))
    ]
    dt = check_positive(dt, "dt")
    xtol = check_positive(xtol, "xtol")
    if xtol >= dt:
        raise ValueError(f"xtol = {xtol} must be smaller than dt = {dt}")
    if kernel not in ("auto", "numba", "numpy"):
        raise ValueError(f"kernel must be 'auto', 'numba' or 'numpy', got {kernel!r}")
    use_numba = kernel == "numba" or (kernel == "auto" and _numba_ok(base))
    if use_numba:
        if not _numba_ok(base):
            raise ValueError(
                "kernel='numba' needs numba installed and phi None or a CubicDrag "
                "(consensus_verify.nonlinear); use kernel='numpy'"
            )
        return _run_numba(nets, setups, dt, xtol)
    return _run(nets, setups, dt, xtol)


def _same_phi(a: object, b: object) -> bool:
    """The same nonlinearity: the same object, or two equal :class:`~consensus_verify.nonlinear.CubicDrag`."""
    if a is b:
        return True
    from consensus_verify.nonlinear import CubicDrag

    if type(a) is CubicDrag and type(b) is CubicDrag:
        return bool(a.k == b.k and a.state_dim == b.state_dim and tuple(a.indices) == tuple(b.indices))
    return False


def _numba_ok(net: EventTriggeredNetwork) -> bool:
    """Whether the compiled kernel can run this plant (numba importable, phi None or CubicDrag)."""
    try:
        import numba  # noqa: F401
    except ImportError:  # pragma: no cover - numba is a dependency
        return False
    from consensus_verify.nonlinear import CubicDrag

    return net.phi is None or (type(net.phi) is CubicDrag and net.phi.state_dim == net.n_states)


def _trigger_arrays(setups: Sequence[_Setup], N: int) -> tuple[np.ndarray, ...]:
    """Per-agent trigger coefficients of every network, stacked network by network.

    Returns ``(||bhat||, pi, beta, nu pi, pi h0 / ||bhat||)``, each of length ``B N``.
    """
    NB = len(setups) * N
    bn, pi, beta, rate, eta_init = (np.empty(NB) for _ in range(5))
    for b, s in enumerate(setups):
        c = s.coeffs
        assert c is not None
        sl = slice(b * N, (b + 1) * N)
        bn[sl], pi[sl], beta[sl] = c.bhat_norm, c.pi, c.beta
        rate[sl] = c.nu * c.pi
        eta_init[sl] = c.pi * c.h0 / c.bhat_norm
    return bn, pi, beta, rate, eta_init


def _run_numba(
    nets: list[EventTriggeredNetwork], setups: list[_Setup], dt: float, xtol: float
) -> list[EventTriggeredResult]:
    """Pack the batch into flat arrays and run :func:`consensus_verify.sim._kernel.run_networks`."""
    from consensus_verify.sim import _kernel

    wall0 = _time.perf_counter()
    base = nets[0]
    Bn, N, p = len(nets), base.n_agents, base.n_states
    NB = Bn * N
    d = 2 * p
    T = setups[0].t_final
    grid = setups[0].grid
    A, Bm, C, K, Lob, H = base.A, base.B, base.C, base.K, base.L_ob, base.H
    Mt = np.zeros((d, d))
    Mt[:p, :p] = A.T
    Mt[:p, p:] = (Lob @ C).T
    Mt[p:, p:] = (A - Lob @ C).T
    BKT = np.ascontiguousarray((Bm @ K).T)
    phi = base.phi
    if phi is None:
        has_phi, kd, idx, HT = False, 0.0, np.zeros(0, dtype=np.int64), np.zeros((0, p))
    else:
        has_phi = True
        kd = float(phi.k)  # type: ignore[attr-defined]
        idx = np.asarray(phi.indices, dtype=np.int64)  # type: ignore[attr-defined]
        HT = np.ascontiguousarray(H.T)
    bn, pi, beta, rate, eta_init = _trigger_arrays(setups, N)
    h_scale = bn / pi
    # graph segments: one CSR (with diagonal) and its transpose per network and switch interval
    seg_off = [0]
    seg_t: list[float] = []
    ips, tips, ixs, dats, tixs = [], [], [], [], []
    ix_off, tix_off = [0], [0]
    for net, s in zip(nets, setups, strict=True):
        for ts in [0.0, *s.switches.tolist()]:
            L = _batch_laplacian([net], [ts])
            LT = L.T.tocsr()
            LT.sort_indices()
            seg_t.append(ts)
            ips.append(L.indptr.astype(np.int64))
            tips.append(LT.indptr.astype(np.int64))
            ixs.append(L.indices.astype(np.int64))
            dats.append(L.data.astype(float))
            tixs.append(LT.indices.astype(np.int64))
            ix_off.append(ix_off[-1] + L.indices.size)
            tix_off.append(tix_off[-1] + LT.indices.size)
        seg_off.append(len(seg_t))
    W_init = np.concatenate([np.concatenate([s.x0, s.xhat0], axis=1) for s in setups], axis=0)
    max_ev = np.array([s.max_events for s in setups], dtype=np.int64)
    n_grid = grid.size
    out_x = np.zeros((n_grid, NB, d))
    out_S = np.zeros((n_grid, NB, p))
    out_h = np.zeros((n_grid, NB))
    n_stops = sum(len(s.switches) + 1 for s in setups)
    cap = max(1024, 64 * NB)
    while True:
        ev = [np.empty(cap), np.empty(cap, np.int64), np.empty(cap, np.int64), np.empty(cap),
              np.empty(cap), np.empty(cap, np.int64)]
        stop_t = np.empty(n_stops)
        stop_b = np.empty(n_stops, np.int64)
        counts = np.zeros(4, np.int64)
        status, info = _kernel.run_networks(  # type: ignore[call-arg]
            N, W_init, bn, beta, rate, eta_init, h_scale, max_ev,
            Mt, BKT, HT, has_phi, kd, idx,
            np.asarray(seg_off, np.int64), np.asarray(seg_t), np.stack(ips), np.asarray(ix_off, np.int64),
            np.concatenate(ixs), np.concatenate(dats), np.stack(tips), np.asarray(tix_off, np.int64),
            np.concatenate(tixs),
            T, dt, xtol, grid,
            _QUARTIC_VINV, _GRAM_TO_BERN.T.copy(), _ELEV_T, _GL_X, _GL_W, _BERN_GL, _SUB, _BERN_TO_POW_T,
            out_x, out_S, out_h, *ev, stop_t, stop_b, counts,
        )
        if status == 1:
            cap *= 4
            continue
        break
    if status == 2:
        raise TooManyEventsError(
            f"network {info}: more than max_events = {int(max_ev[info])} events "
            "(near-Zeno triggering?); raise max_events if this is expected"
        )
    if status == 3:
        raise FloatingPointError(f"network {info}: the state became non-finite (unstable loop or dt too large)")
    ne = int(counts[0])
    ev_t, ev_i, ev_c, ev_g, ev_h, ev_b = (np.asarray(a[:ne]) for a in ev)
    wall = _time.perf_counter() - wall0
    out_u = np.einsum("knp,qp->knq", out_S, K)
    results = []
    for b, (net, s) in enumerate(zip(nets, setups, strict=True)):
        sel = np.flatnonzero(ev_b == b)
        order = sel[np.argsort(ev_t[sel], kind="stable")]
        sl = slice(b * N, (b + 1) * N)
        results.append(
            _result(net, s, grid, out_x[:, sl], out_S[:, sl], out_u[:, sl], out_h[:, sl],
                    ev_t[order], ev_i[order], ev_c[order], ev_g[order], ev_h[order],
                    stop_t[stop_b == b], xtol, "rk4-local-numba",
                    {"wall_time": wall, "batch_size": float(Bn), "n_steps_batch": float(counts[2]), "dt": dt})
        )
    return results


def _result(
    net: EventTriggeredNetwork, s: _Setup, grid: FloatArray, Wg: FloatArray, Sg: FloatArray, Ug: FloatArray,
    Hg: FloatArray, ev_t: np.ndarray, ev_i: np.ndarray, ev_c: np.ndarray, ev_g: np.ndarray, ev_h: np.ndarray,
    stops: FloatArray, xtol: float, method: str, stats: dict[str, float],
) -> EventTriggeredResult:
    """One network's result; ``g`` on the grid from ``S = -L(t) xhat`` (the graph in force there)."""
    p = net.n_states
    N = net.n_agents
    Xh = Wg[:, :, p:]
    if net.link_failures:
        S_grid = np.stack([-(net.laplacian_at(float(t)) @ Xh[k]) for k, t in enumerate(grid)])
    else:  # sparse: no N x N work on the grid either
        Ls = _batch_laplacian([net], [0.0])
        k = grid.size
        S_grid = -(Ls @ Xh.transpose(1, 0, 2).reshape(N, k * p)).reshape(N, k, p).transpose(1, 0, 2)
    Eg = Sg - S_grid
    c = s.coeffs
    assert c is not None
    g_grid = c.bhat_norm * np.einsum("kip,kip->ki", Eg, Eg) - c.pi * Hg
    return EventTriggeredResult(
        t=grid.copy(), x=np.ascontiguousarray(Wg[:, :, :p]), xhat=np.ascontiguousarray(Xh),
        u=np.ascontiguousarray(Ug), h=np.ascontiguousarray(Hg), g=g_grid, W=None,
        event_time=np.asarray(ev_t, dtype=float), event_agent=np.asarray(ev_i, dtype=int), event_cause=np.asarray(ev_c, dtype=int),
        event_g=np.asarray(ev_g, dtype=float), event_h=np.asarray(ev_h, dtype=float),
        stop_times=np.asarray(stops, dtype=float),
        switch_times=s.switches.copy(), n_agents=N, method=method, xtol=xtol, stats=stats,
    )


def _run(nets: list[EventTriggeredNetwork], setups: list[_Setup], dt: float, xtol: float) -> list[EventTriggeredResult]:
    wall0 = _time.perf_counter()
    base = nets[0]
    Bn, N, p = len(nets), base.n_agents, base.n_states
    NB = Bn * N
    d = 2 * p
    T = setups[0].t_final
    grid = setups[0].grid
    n_grid = grid.size
    phi = base.phi
    A, Bm, C, K, Lob, H = base.A, base.B, base.C, base.K, base.L_ob, base.H
    Mt = np.zeros((d, d))
    Mt[:p, :p] = A.T
    Mt[:p, p:] = (Lob @ C).T
    Mt[p:, p:] = (A - Lob @ C).T
    BK_T = (Bm @ K).T  # c_i = S_i @ BK_T
    H_T = H.T.copy()

    # --- per-agent trigger coefficients ------------------------------------------------------
    bn, pi, beta, rate, eta_init = _trigger_arrays(setups, N)
    h_scale = bn / pi
    net_of = np.repeat(np.arange(Bn), N)
    max_events = np.array([s.max_events for s in setups])
    n_events = np.zeros(Bn, dtype=np.int64)

    def rhs(W: FloatArray, Cin: FloatArray) -> FloatArray:
        out = _rows(W, Mt)
        out[:, :p] += Cin
        out[:, p:] += Cin
        if phi is not None:
            ph = _rows(np.asarray(phi(W.reshape(-1, p)), dtype=float), H_T)
            out += ph.reshape(W.shape[0], d)
        return out

    def rk4(W0: FloatArray, F0: FloatArray, Cin: FloatArray, hs: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """RK4 step (rows with lengths ``hs``): end state, end derivative, derivative at c."""
        h = hs[:, None]
        k2 = rhs(W0 + 0.5 * h * F0, Cin)
        k3 = rhs(W0 + 0.5 * h * k2, Cin)
        k4 = rhs(W0 + h * k3, Cin)
        W1 = W0 + h * (F0 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0
        F1 = rhs(W1, Cin)
        hb = _hermite_rows(np.full(hs.shape, _QUARTIC_C), hs)
        Wc = hb[:, 0:1] * W0 + hb[:, 1:2] * F0 + hb[:, 2:3] * W1 + hb[:, 3:4] * F1
        Fc = rhs(Wc, Cin)
        return W1, F1, Fc

    def trigger_poly(
        Sh: FloatArray, S0: FloatArray, dS0: FloatArray, S1: FloatArray, dS1: FloatArray,
        ell: FloatArray, eta0: FloatArray, etad0: FloatArray, bt: FloatArray, rt: FloatArray,
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Bernstein coefficients of ``||e||^2`` and of ``||e||^2 - eta``; ``eta``, ``eta'`` at the end."""
        c = (ell / 3.0)[:, None]
        P0 = Sh - S0
        P3 = Sh - S1
        P = np.stack([P0, P0 - c * dS0, P3 + c * dS1, P3], axis=1)  # (k, 4, p)
        ebern = _rows(np.matmul(P, P.transpose(0, 2, 1)).reshape(-1, 16), _G2B_T)
        a = bt * ell
        wq = (rt * ell)[:, None] * _rows(np.exp(-np.outer(a, 1.0 - _GL_X)) * _GL_W, _BERN_GL)
        eta1 = np.exp(-a) * eta0 - np.einsum("kj,kj->k", wq, ebern)
        etad1 = -bt * eta1 - rt * ebern[:, 6]
        cc = ell / 3.0
        ords = np.stack([eta0, eta0 + cc * etad0, eta1 - cc * etad1, eta1], axis=1)
        return ebern, ebern - _rows(ords, _ELEV_T), eta1, etad1

    def eta_at(rows: np.ndarray, t_at: FloatArray) -> FloatArray:
        """``eta`` at ``t_at`` inside the current trigger segments (exact variation of constants)."""
        ell = seg_l[rows]
        u = np.where(ell > 0, (t_at - seg_s[rows]) / np.where(ell > 0, ell, 1.0), 0.0)
        lp = u * ell  # elapsed time
        a = beta[rows] * lp
        nodes = u[:, None] * _GL_X[None, :]  # (k, 8)
        vals = np.einsum("kgj,kj->kg", _bern_basis(nodes), ebern_s[rows])
        integ = lp * np.einsum("kg,g->k", np.exp(-np.outer(a, 1.0 - _GL_X)) * vals, _GL_W)
        return np.exp(-a) * eta_s0[rows] - rate[rows] * integ

    # --- state -------------------------------------------------------------------------------
    W0 = np.concatenate([np.concatenate([s.x0, s.xhat0], axis=1) for s in setups], axis=0)  # (NB, d)
    t_b = np.zeros(Bn)
    Lsp = _batch_laplacian(nets, [0.0] * Bn)
    ops = _RowsOp(Lsp)
    all_rows = np.arange(NB)
    S_init = -(Lsp @ W0[:, p:])
    Sh = S_init.copy()
    Cin = _rows(Sh, BK_T)
    F0 = rhs(W0, Cin)
    # the end data of the "previous step" (t = 0): w segment and trigger data at the step start
    W1, F1 = W0.copy(), F0.copy()
    S1 = S_init.copy()
    dS1 = -(Lsp @ F1[:, p:])
    eta1 = eta_init.copy()
    etad1 = -beta * eta1  # e = 0 after the initial event
    # event log (per round arrays)
    log_t: list[FloatArray] = []
    log_i: list[np.ndarray] = []
    log_c: list[np.ndarray] = []
    log_g: list[FloatArray] = []
    log_h: list[FloatArray] = []

    def log(agents: np.ndarray, t_ev: FloatArray, cause: int, g: FloatArray, h: FloatArray) -> None:
        log_t.append(np.asarray(t_ev, dtype=float))
        log_i.append(agents.copy())
        log_c.append(np.full(agents.size, cause, dtype=np.int64))
        log_g.append(np.asarray(g, dtype=float))
        log_h.append(np.asarray(h, dtype=float))
        np.add.at(n_events, net_of[agents], 1)
        over = n_events > max_events
        if over.any():
            b = int(np.flatnonzero(over)[0])
            raise TooManyEventsError(
                f"network {b}: more than max_events = {int(max_events[b])} events by "
                f"t = {float(np.max(t_ev)):.6g} (near-Zeno triggering?); raise max_events if this is expected"
            )

    log(all_rows, np.zeros(NB), _INITIAL, bn * (np.einsum("kp,kp->k", S_init, S_init) - eta_init), eta_init * h_scale)

    # --- output grid (x, xhat, u from the state segments; h from the trigger segments) --------
    out_x = np.empty((n_grid, NB, d))
    out_h = np.empty((n_grid, NB))
    out_S = np.empty((n_grid, NB, p))  # S_held at the grid points (for g)
    filled_w = np.zeros(NB, dtype=np.int64)  # next grid index per agent
    filled_h = np.zeros(NB, dtype=np.int64)

    def emit_w(rows: np.ndarray, t_to: FloatArray) -> None:
        """Grid points in [filled, t_to) of the agents' current state segments (cubic Hermite)."""
        j_end = np.searchsorted(grid, t_to, side="left")
        cnt = np.maximum(j_end - filled_w[rows], 0)
        if not cnt.any():
            return
        rr = np.repeat(rows, cnt)
        offs = np.cumsum(cnt) - cnt
        gi = np.repeat(filled_w[rows] - offs, cnt) + np.arange(int(cnt.sum()))
        ell = seg_wl[rr]
        th = np.where(ell > 0, (grid[gi] - seg_ws[rr]) / np.where(ell > 0, ell, 1.0), 0.0)
        hb = _hermite_rows(th, ell)
        out_x[gi, rr] = (
            hb[:, 0:1] * W0[rr] + hb[:, 1:2] * F0[rr] + hb[:, 2:3] * W1[rr] + hb[:, 3:4] * F1[rr]
        )
        out_S[gi, rr] = Sh[rr]
        filled_w[rows] = np.maximum(filled_w[rows], j_end)

    def emit_h(rows: np.ndarray, t_to: FloatArray) -> None:
        j_end = np.searchsorted(grid, t_to, side="left")
        cnt = np.maximum(j_end - filled_h[rows], 0)
        if not cnt.any():
            return
        rr = np.repeat(rows, cnt)
        offs = np.cumsum(cnt) - cnt
        gi = np.repeat(filled_h[rows] - offs, cnt) + np.arange(int(cnt.sum()))
        out_h[gi, rr] = eta_at(rr, grid[gi]) * h_scale[rr]
        filled_h[rows] = np.maximum(filled_h[rows], j_end)

    # segment bookkeeping: state segment start/length, trigger segment start/length
    seg_ws = np.zeros(NB)
    seg_wl = np.zeros(NB)
    seg_s = np.zeros(NB)
    seg_l = np.zeros(NB)
    Fc = F0.copy()
    S0s = S1.copy()
    dS0s = dS1.copy()
    eta_s0 = eta1.copy()
    etad_s0 = etad1.copy()
    ebern_s = np.zeros((NB, 7))
    pend = np.full(NB, np.inf)
    buf = np.zeros((NB, 4 * p))  # scatter buffer of a round: xhat, xhat' at the event; xhat, xhat' at the end

    stops = [list(s.switches) + [T] for s in setups]
    n_stop = max(len(st) for st in stops)
    stop_arr = np.array([st + [T] * (n_stop - len(st)) for st in stops])
    stop_len = np.array([len(st) for st in stops])
    bidx = np.arange(Bn)
    stop_ptr = np.zeros(Bn, dtype=np.int64)
    stop_log: list[list[float]] = [[] for _ in range(Bn)]
    n_steps = np.zeros(Bn, dtype=np.int64)
    n_rhs = 0
    n_rounds = 0
    done = np.zeros(Bn, dtype=bool)

    while not done.all():
        # ---------------- a new step for every network that is not finished -----------------
        next_stop = stop_arr[bidx, np.minimum(stop_ptr, stop_len - 1)]
        remaining = next_stop - t_b
        to_stop = remaining <= dt * (1 + 1e-12)
        hs_b = np.where(done, 0.0, np.where(to_stop, remaining, dt))
        te_b = np.where(to_stop, next_stop, t_b + hs_b)
        te_b[done] = t_b[done]
        n_steps += ~done
        hs = hs_b[net_of]
        # state segments restart at the step start from the end data
        W0, F0 = W1, F1
        seg_ws = t_b[net_of].copy()
        seg_wl = hs.copy()
        W1, F1, Fc = rk4(W0, F0, Cin, hs)
        n_rhs += 5
        # trigger segments restart too
        S0s, dS0s, eta_s0, etad_s0 = S1, dS1, eta1, etad1
        S1 = -(Lsp @ W1[:, p:])
        dS1 = -(Lsp @ F1[:, p:])
        seg_s = seg_ws.copy()
        seg_l = hs.copy()
        ebern_s, bern, eta1, etad1 = trigger_poly(Sh, S0s, dS0s, S1, dS1, seg_l, eta_s0, etad_s0, beta, rate)
        if not np.isfinite(bern).all():
            b = int(net_of[np.flatnonzero(~np.isfinite(bern).all(axis=1))[0]])
            raise FloatingPointError(
                f"network {b}: the state became non-finite near t = {t_b[b]:.6g} (unstable loop or dt too large)"
            )
        active = ~done[net_of]
        pend[:] = np.inf
        cand = np.flatnonzero(active & (bern.max(axis=1) >= 0.0))
        if cand.size:
            th = _vector_roots(bern[cand], xtol / np.maximum(seg_l[cand], 1e-300))
            ok = np.isfinite(th)
            pend[cand[ok]] = seg_s[cand[ok]] + th[ok] * seg_l[cand[ok]]
        # ---------------- events inside the step, in rounds (earliest per network) -----------
        while True:
            pmin = pend.reshape(Bn, N).min(axis=1)
            nets_ev = np.flatnonzero(np.isfinite(pmin))
            if nets_ev.size == 0:
                break
            n_rounds += 1
            blk = pend.reshape(Bn, N)[nets_ev]
            fire_mask = blk <= (pmin[nets_ev] + xtol)[:, None]
            fb, fa = np.nonzero(fire_mask)
            Fr = nets_ev[fb] * N + fa  # fired agents, ascending within each network
            t_ev_net = np.minimum(pmin, te_b)  # roots lie in the step
            tF = t_ev_net[net_of[Fr]]
            aff = ops.out_neighbours(Fr)
            t_aff = t_ev_net[net_of[aff]]
            # output up to the event from the old segments
            emit_w(Fr, tF)
            emit_h(aff, t_aff)
            # state of every agent whose xhat enters S of the affected agents, at the event (quartic)
            pos, _, offs = ops.entries(aff)
            cols = ops.indices[pos]
            need = np.unique(np.concatenate([Fr, cols]))
            lw = seg_wl[need]
            thn = np.where(lw > 0, (t_ev_net[net_of[need]] - seg_ws[need]) / np.where(lw > 0, lw, 1.0), 0.0)
            Wn, dWn = _quartic_values(W0[need], F0[need], W1[need], F1[need], Fc[need], lw, thn)
            buf[need, :p] = Wn[:, p:]
            # eta of the affected agents at the event, before anything changes
            eta_aff = eta_at(aff, t_aff)
            # S of the affected agents at the event (quartic states); the fired agents sample it
            coef = ops.data[pos, None]
            S0a = -np.add.reduceat(coef * buf[cols, :p], offs, axis=0)
            posF = np.searchsorted(aff, Fr)
            S_ev = S0a[posF]
            E = Sh[Fr] - S_ev
            g_ev = bn[Fr] * (np.einsum("kp,kp->k", E, E) - eta_aff[posF])
            log(Fr, tF, _TRIGGER, g_ev, eta_aff[posF] * h_scale[Fr])
            Sh[Fr] = S_ev
            CF = _rows(S_ev, BK_T)
            Cin[Fr] = CF
            # new state segments of the fired agents: from the event state to the step end
            posN = np.searchsorted(need, Fr)
            WF = Wn[posN]
            FF = rhs(WF, CF)
            hF = te_b[net_of[Fr]] - tF
            W1F, F1F, FcF = rk4(WF, FF, CF, hF)
            n_rhs += 6
            W0[Fr], F0[Fr], W1[Fr], F1[Fr], Fc[Fr] = WF, FF, W1F, F1F, FcF
            seg_ws[Fr], seg_wl[Fr] = tF, hF
            dWn[posN] = FF  # the fired agents' derivative after the reset (new input)
            # derivative of S at the event and S, S' at the step end, in one sparse pass
            buf[need, p : 2 * p] = dWn[:, p:]
            buf[Fr, 2 * p :] = np.concatenate([W1F[:, p:], F1F[:, p:]], axis=1)
            buf[need[np.isin(need, Fr, invert=True)], 2 * p :] = np.concatenate(
                [W1[need, p:], F1[need, p:]], axis=1
            )[np.isin(need, Fr, invert=True)]
            R3 = -np.add.reduceat(coef * buf[cols, p:], offs, axis=0)
            dS0a = R3[:, :p]
            S1[aff] = R3[:, p : 2 * p]
            dS1[aff] = R3[:, 2 * p :]
            Ea = Sh[aff] - S0a
            Ea[posF] = 0.0  # e_i = 0 right after agent i's reset
            la = te_b[net_of[aff]] - t_aff
            eda = -beta[aff] * eta_aff - rate[aff] * np.einsum("kp,kp->k", Ea, Ea)
            eb, bern_a, e1, ed1 = trigger_poly(
                Sh[aff], S0a, dS0a, S1[aff], dS1[aff], la, eta_aff, eda, beta[aff], rate[aff]
            )
            S0s[aff], dS0s[aff], eta_s0[aff], etad_s0[aff] = S0a, dS0a, eta_aff, eda
            ebern_s[aff], eta1[aff], etad1[aff] = eb, e1, ed1
            seg_s[aff], seg_l[aff] = t_aff, la
            pend[aff] = np.inf
            # an agent that just fired cannot be due again at the same instant unless g >= 0 there
            ca = np.flatnonzero(bern_a.max(axis=1) >= 0.0)
            if ca.size:
                th = _vector_roots(bern_a[ca], xtol / np.maximum(la[ca], 1e-300))
                ok = np.isfinite(th)
                rows_ok = aff[ca[ok]]
                pend[rows_ok] = seg_s[rows_ok] + th[ok] * seg_l[rows_ok]
        # ---------------- end of the step --------------------------------------------------
        live = np.flatnonzero(~done)
        rows_live = np.flatnonzero(~done[net_of])
        emit_w(rows_live, te_b[net_of[rows_live]])
        emit_h(rows_live, te_b[net_of[rows_live]])
        t_b = te_b.copy()
        at_stop = live[t_b[live] == next_stop[live]]
        switched: list[int] = []
        for b in at_stop.tolist():
            stop_log[b].append(float(t_b[b]))
            stop_ptr[b] += 1
            if t_b[b] >= T:
                done[b] = True
            else:
                switched.append(b)
        if switched:
            Lsp = _batch_laplacian(nets, [float(t) for t in t_b])
            ops = _RowsOp(Lsp)
            rows = np.concatenate([np.arange(b * N, (b + 1) * N) for b in switched])
            S1[rows] = -ops.matvec_rows(rows, W1[:, p:])
            dS1[rows] = -ops.matvec_rows(rows, F1[:, p:])
            E = Sh[rows] - S1[rows]
            g_now = bn[rows] * (np.einsum("kp,kp->k", E, E) - eta1[rows])
            jumped = rows[g_now >= 0.0]
            if jumped.size:
                log(jumped, t_b[net_of[jumped]], _SWITCH, g_now[g_now >= 0.0], eta1[jumped] * h_scale[jumped])
                Sh[jumped] = S1[jumped]
                Cin[jumped] = _rows(Sh[jumped], BK_T)
                F1[jumped] = rhs(W1[jumped], Cin[jumped])
                n_rhs += 1
                # their out-neighbours' S derivative changes with the new input
                aff = ops.out_neighbours(jumped)
                dS1[aff] = -ops.matvec_rows(aff, F1[:, p:])
            E = Sh[rows] - S1[rows]
            etad1[rows] = -beta[rows] * eta1[rows] - rate[rows] * np.einsum("kp,kp->k", E, E)

    # final grid point(s) at t_final
    last = np.flatnonzero(grid >= T)
    if last.size:
        for gi in last.tolist():
            out_x[gi] = W1
            out_S[gi] = Sh
            out_h[gi] = eta1 * h_scale
    out_u = np.einsum("knp,qp->knq", out_S, K)
    wall = _time.perf_counter() - wall0
    ev_t = np.concatenate(log_t)
    ev_i = np.concatenate(log_i)
    ev_c = np.concatenate(log_c)
    ev_g = np.concatenate(log_g)
    ev_h = np.concatenate(log_h)
    results: list[EventTriggeredResult] = []
    for b, (net, s) in enumerate(zip(nets, setups, strict=True)):
        sel = np.flatnonzero(net_of[ev_i] == b)
        order = sel[np.argsort(ev_t[sel], kind="stable")]
        sl = slice(b * N, (b + 1) * N)
        results.append(
            _result(net, s, grid, out_x[:, sl], out_S[:, sl], out_u[:, sl], out_h[:, sl],
                    ev_t[order], ev_i[order] - b * N, ev_c[order], ev_g[order], ev_h[order],
                    np.asarray(stop_log[b], dtype=float), xtol, "rk4-local-batch",
                    {"wall_time": wall, "batch_size": float(Bn), "n_steps": float(n_steps[b]),
                     "n_rhs": float(n_rhs), "n_rounds_batch": float(n_rounds), "dt": dt})
        )
    return results


