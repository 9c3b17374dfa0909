"""Computations of the Fan et al. reproduction that the library does not (yet) offer.

* :func:`mean_trajectory_settling` -- convergence times of the *expected*
  disagreement, exact and cheap: with i.i.d. events and delays independent of the
  state, ``E zeta(k+1) = (eta E_tau[Psi_1] + (1 - eta) Psi_2) E zeta(k)``.  Used to
  find the gain scale the paper's times imply (:func:`implied_gain_scale`) without
  300-second Monte Carlo runs; validated against the Monte Carlo medians in the
  report.
* :func:`lyapunov_exponent` -- the top Lyapunov exponent of the random product
  ``Psi_{s(k)}(tau_k)`` (almost-sure growth rate per step), estimated over independent
  chains with renormalisation.
(Fan et al.'s Theorem 2 structure for case B is in the library:
:func:`consensus_verify.synthesis.sampled_hinf.paper_theorem2_lmi`.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg

from consensus_verify.synthesis.sampled_hinf import SampledConsensusProblem


def round_evidence(x: Any, d: int = 6) -> Any:
    """Round floats (and arrays) to ``d`` significant digits for the evidence tables."""
    if isinstance(x, dict):
        return {k: round_evidence(v, d) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [round_evidence(v, d) for v in x]
    if isinstance(x, np.ndarray):
        return round_evidence(x.tolist(), d)
    if isinstance(x, float | np.floating):
        xf = float(x)
        if not math.isfinite(xf) or xf == 0.0:
            return xf
        return float(f"{xf:.{d}g}")
    return x


def delay_levels(problem: SampledConsensusProblem, n_levels: int) -> np.ndarray:
    """Cell midpoints of the fractional delay range (the simulator's tabulation, uniform delays)."""
    lo, hi = problem.frac_range
    return lo + (np.arange(n_levels) + 0.5) * (hi - lo) / n_levels


def averaged_mode(problem: SampledConsensusProblem, K: np.ndarray, eta: float, n_levels: int = 64,
                  delays: str = "uniform") -> np.ndarray:
    """``eta E_tau[Psi_1(tau)] + (1 - eta) Psi_2`` (minimal coordinates).

    ``delays``: ``"uniform"`` on the fractional range (cell midpoints), or ``"ends"`` (half
    the packets at each end of the range: the two-point reading of 'random delay').
    """
    if delays == "uniform":
        taus = delay_levels(problem, n_levels)
    elif delays == "ends":
        taus = np.array(problem.frac_range, dtype=float)
    else:
        raise ValueError(f"delays must be 'uniform' or 'ends', got {delays!r}")
    modes = [problem.modes(K, float(t)) for t in taus]
    psi1 = np.mean([md.psi1 for md in modes], axis=0)
    return np.asarray(eta * psi1 + (1.0 - eta) * modes[0].psi2, dtype=float)


def _block_powers(M: np.ndarray, rows: int, block: int) -> tuple[np.ndarray, np.ndarray]:
    """``(stack, M^block)`` with ``stack[j] = (M^(j+1))[:rows]`` for ``j = 0..block-1``."""
    d = M.shape[0]
    stack = np.empty((block, rows, d))
    P = np.eye(d)
    for j in range(block):
        P = M @ P
        stack[j] = P[:rows]
    return stack, P


def mean_trajectory_settling(
    problem: SampledConsensusProblem,
    K: np.ndarray,
    eta: float,
    x0: np.ndarray,
    horizon: float,
    fraction: float = 0.02,
    n_levels: int = 64,
    block: int = 256,
    *,
    h0: str = "zero",
    delays: str = "uniform",
) -> np.ndarray:
    """Settling times ``(n,)`` of the expected agents' disagreement (the simulator's definition).

    Reduced coordinates ``z_i = x_i - x_1`` (``i = 2..N``; ``Lbar = lambda I`` so each
    ``z_i`` is one subsystem of ``problem``), held input and register initially zero
    (the simulator's ``h0="zero"``; ``h0="initial"``: the held input and the in-flight
    register start at ``K z(0)``, as if a packet with the initial state had been applied;
    ``delays`` as in :func:`averaged_mode`).  The spread of coordinate ``c`` is
    ``max(0, max_i z_ic) - min(0, min_i z_ic)`` (``z_1 = 0``); the settling time is
    ``T (k* + 1)`` with ``k*`` the last sample whose spread exceeds ``fraction`` times
    the initial one (``inf`` if the last sample does, ``0`` if the initial spread is 0),
    as in :func:`consensus_verify.sim.networked.settling_times`.  The trajectory is
    propagated in blocks: ``zeta(k0 + j) = M^j zeta(k0)`` for ``j <= block`` from a
    precomputed stack of powers (real arithmetic, memory ``O(block)``).
    """
    N, n = x0.shape
    d = problem.n_states + problem.m * problem.n_inputs
    Z = np.zeros((d, N - 1))
    Z[:n] = (x0[1:] - x0[0]).T
    if h0 == "initial":
        for j in range(problem.m):
            o = n + j * problem.n_inputs
            Z[o : o + problem.n_inputs] = K @ Z[:n]
    elif h0 != "zero":
        raise ValueError(f"h0 must be 'zero' or 'initial', got {h0!r}")
    steps = int(round(horizon / problem.T))
    M = averaged_mode(problem, K, eta, n_levels, delays)
    stack, Mb = _block_powers(M, n, block)

    def spread(zz: np.ndarray) -> np.ndarray:  # zz (..., n, N-1)
        return np.maximum(zz.max(axis=-1), 0.0) - np.minimum(zz.min(axis=-1), 0.0)

    s0 = spread(Z[:n])
    thr = fraction * s0
    last = np.where(s0 > thr, 0, -1).astype(np.int64)
    k0 = 0
    while k0 < steps:
        nb = min(block, steps - k0)
        sp = spread(np.matmul(stack[:nb], Z))  # (nb, n): samples k0+1 .. k0+nb
        above = sp > thr[None, :]
        has = above.any(axis=0)
        idx = nb - 1 - np.argmax(above[::-1], axis=0)
        last = np.where(has, k0 + 1 + idx, last)
        Z = Mb @ Z if nb == block else Z
        k0 += nb
    out = (last + 1) * problem.T
    out = np.where(last == steps, np.inf, out)
    return np.asarray(np.where(s0 == 0, 0.0, out), dtype=float)


@dataclass
class ImpliedScale:
    """The scalar ``s`` with ``settle_c(s K) = target`` (bisection in ``log s``)."""

    scale: float
    times: np.ndarray  # settling times (v, theta, omega) at s K
    target: float
    coordinate: int
    iterations: int


def implied_gain_scale(
    problem: SampledConsensusProblem,
    K: np.ndarray,
    eta: float,
    x0: np.ndarray,
    target: float,
    *,
    coordinate: int = 1,
    rtol: float = 2e-3,
    fraction: float = 0.02,
    max_iter: int = 30,
) -> ImpliedScale:
    """Gain scale ``s`` at which the expected disagreement in ``coordinate`` settles at ``target`` s.

    Root of ``log t(s) - log target`` in ``log s`` by the Illinois (modified regula
    falsi) method, starting from ``s = 1`` and ``s = t(1)/target`` (the settling
    time of a slow loop scales like ``1/s``); the bracket is widened by that
    ratio until it encloses the target.  Stops when ``|t(s)/target - 1| <= rtol``
    (times are multiples of ``T``).  ``ValueError`` if no bracket is found.
    """
    it = 0

    def f(ls: float) -> tuple[float, np.ndarray]:
        nonlocal it
        it += 1
        s = math.exp(ls)
        horizon = 3.0 * target  # a time above it counts as 10 horizons (bracketing only)
        t = mean_trajectory_settling(problem, s * K, eta, x0, horizon, fraction)
        tc = t[coordinate] if math.isfinite(t[coordinate]) else 10.0 * horizon
        return math.log(max(tc, problem.T) / target), t

    a, (fa, ta) = 0.0, f(0.0)
    if abs(fa) <= rtol:
        return ImpliedScale(1.0, ta, target, coordinate, it)
    b = a + fa  # slope -1 in log-log: t(s) ~ t(1)/s
    fb, tb = f(b)
    while fa * fb > 0:
        if it > max_iter:
            raise ValueError(f"target {target} s not bracketed (last log s = {b:.3g})")
        a, fa, ta = b, fb, tb
        b = b + fb + math.copysign(0.1, fb)
        fb, tb = f(b)
    side = 0
    while it <= max_iter:
        c = b - fb * (b - a) / (fb - fa)
        fc, tc_ = f(c)
        if abs(math.expm1(fc)) <= rtol:
            return ImpliedScale(math.exp(c), tc_, target, coordinate, it)
        if fc * fb < 0:
            a, fa = b, fb
            side = 0
        else:
            if side == 1:
                fa *= 0.5
            side = 1
        b, fb = c, fc
    raise ValueError(f"implied_gain_scale did not converge in {max_iter} evaluations")


@dataclass
class LyapunovEstimate:
    """Top Lyapunov exponent per step: mean over chains and its standard error."""

    p: float
    mean: float
    stderr: float
    chains: int
    steps: int


def lyapunov_exponent(
    psi1_family: np.ndarray, psi2: np.ndarray, p: float, *, steps: int, chains: int, seed: int,
    renorm: int = 16,
) -> LyapunovEstimate:
    """``lim (1/k) log ||Psi_{s(k-1)} ... Psi_{s(0)} x||`` for loss rate ``p`` (i.i.d. events, delays uniform over the family).

    ``chains`` independent chains (vectorised), each from a random unit vector,
    renormalised every ``renorm`` steps; the estimate is the mean over chains with
    the standard error of that mean (chains are independent).
    """
    rng = np.random.default_rng(seed)
    fam = np.asarray(psi1_family, dtype=float)
    mats = np.concatenate([fam, psi2[None]], axis=0)  # index len(fam) = loss
    d = psi2.shape[0]
    x = rng.standard_normal((chains, d))
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    logs = np.zeros(chains)
    for k0 in range(0, steps, renorm):
        kk = min(renorm, steps - k0)
        lost = rng.random((kk, chains)) < p
        lev = rng.integers(0, fam.shape[0], size=(kk, chains))
        idx = np.where(lost, fam.shape[0], lev)
        for j in range(kk):
            x = np.einsum("cij,cj->ci", mats[idx[j]], x)
        nr = np.linalg.norm(x, axis=1)
        logs += np.log(nr)
        x /= nr[:, None]
    per = logs / steps
    return LyapunovEstimate(p, float(per.mean()), float(per.std(ddof=1) / math.sqrt(chains)), chains, steps)


def invariant_increment_variance(w: np.ndarray, Wd: np.ndarray, n_agents: int) -> float:
    """Variance per sample of ``w^T mean_i x_i`` under independent agent noises of covariance ``Wd``.

    The mean follows the open loop and ``w^T A = 0`` (``w^T A_d = w^T``), so
    ``w^T xbar(k) = w^T xbar(0) + sum_j w^T wbar(j)`` -- a random walk with this
    increment variance ``w^T Wd w / N`` (exact, any gain).
    """
    return float(w @ Wd @ w) / n_agents


def psi2_growth(psi2: np.ndarray, ks: tuple[int, ...] = (10, 100, 1000, 10000)) -> dict[str, float]:
    """``||Psi_2^k||_2`` for a few ``k`` (linear growth = a Jordan block at 1: not power bounded)."""
    return {f"k={k}": float(np.linalg.norm(np.linalg.matrix_power(psi2, k), 2)) for k in ks}


def jordan_block_at_one(M: np.ndarray, tol: float = 1e-8) -> tuple[int, int]:
    """(algebraic, geometric) multiplicity of the eigenvalue 1 of ``M``."""
    lam = np.linalg.eigvals(M)
    alg = int(np.sum(np.abs(lam - 1.0) <= 1e-6))
    geo = int(scipy.linalg.null_space(M - np.eye(M.shape[0]), rcond=tol).shape[1])
    return alg, geo


# ---------------------------------------------------------------------------------------------
# the H-infinity claim (Fan et al., eqs. (19)-(20)): energy along one loss sequence
# ---------------------------------------------------------------------------------------------


@dataclass
class BurstEnergy:
    """Output and input energy of one pulse response along a given event sequence.

    ``ratio = sum_k |y(k)|^2 / sum_k |w(k)|^2`` (zero initial state, ``w`` a unit pulse
    at ``k = 0``); ``share`` the fraction of received events in the sequence;
    ``weighted_ratio`` the same ratio with the weights ``1/pi_{k+1}``,
    ``pi_k = prod_{j<k} alpha_{s(j)}^-2``: the per-event inequalities do imply
    ``weighted_ratio <= gamma^2`` (derivations.md, "What the per-event inequalities prove").
    """

    ratio: float
    share: float
    weighted_ratio: float
    steps: int


def burst_energy(
    problem: SampledConsensusProblem,
    K: np.ndarray,
    *,
    channel: int,
    pre: int,
    losses: int,
    total: int,
    tau_frac: float,
    alphas: tuple[float, float],
) -> BurstEnergy:
    """Pulse on noise ``channel`` at ``k = 0``, ``pre`` receptions, ``losses`` losses, receptions up to ``total``.

    The received/lost maps are the exact minimal-coordinate modes at the fixed fractional
    delay ``tau_frac`` (Fan et al., eqs. (10)-(11) reconstructed); ``y = Ctil zeta`` (the
    H-infinity output of (19)).  ``ValueError`` if the sequence does not fit in ``total``.
    """
    if not (pre >= 0 and losses >= 0 and pre + losses <= total):
        raise ValueError(f"pre = {pre} receptions and {losses} losses do not fit in {total} steps")
    md = problem.modes(K, tau_frac)
    Gt, Ct = md.Gtil, md.Ctil
    if Gt is None or Ct is None:
        raise ValueError("the problem needs G and C (noise input and output)")
    if not 0 <= channel < Gt.shape[1]:
        raise ValueError(f"channel must lie in 0..{Gt.shape[1] - 1}, got {channel}")
    events = np.ones(total, dtype=int)
    events[pre : pre + losses] = 2
    la = -2.0 * np.log(np.array([alphas[0], alphas[1]]))  # log alpha_s^-2
    log_pi_next = np.cumsum(la[events - 1])  # log pi_{k+1}
    logw = -log_pi_next
    shift = float(np.max(logw))  # a common positive factor exp(-shift): no overflow
    z = Gt[:, channel].copy()  # zeta(1) = Psi_s(0) zeta(0) + Gtil w(0) with zeta(0) = 0, so y(0) = 0
    num = 0.0
    wnum = 0.0
    for k in range(1, total):
        y = Ct @ z
        e = float(y @ y)
        num += e
        wnum += e * math.exp(logw[k] - shift)
        z = (md.psi1 if events[k] == 1 else md.psi2) @ z
    y = Ct @ z
    num += float(y @ y)
    wnum += float(y @ y) * math.exp(logw[-1] - shift)  # the last sample, weighted like the last event
    # sum_k |y(k)|^2 / pi_{k+1} divided by |w(0)|^2 / pi_1, in logarithms (no under/overflow)
    wratio = math.exp(math.log(wnum) - (logw[0] - shift)) if wnum > 0 else 0.0
    return BurstEnergy(num, float(np.mean(events == 1)), wratio, total)


# ---------------------------------------------------------------------------------------------
# directed graphs (Sec. 6): complex subsystem eigenvalues, one common gain
# ---------------------------------------------------------------------------------------------


def _realify(M: np.ndarray) -> np.ndarray:
    """The real ``2n x 2n`` form ``[[Re M, -Im M], [Im M, Re M]]`` of a complex matrix."""
    return np.block([[M.real, -M.imag], [M.imag, M.real]])


def complex_subsystem_modes(
    A: np.ndarray, B: np.ndarray, lam: complex, T: float, tau_frac: float, K: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Received/lost maps of the subsystem ``z' = A z - lam B K z(t - tau)`` for a complex ``lam`` (case A).

    Fan et al.'s eq. (6) with a complex eigenvalue of the reduced Laplacian: the
    discretisation is linear in ``B_lambda = -lam B``, so ``B_0, B_1, B_T`` are ``lam``
    times those of ``-B``; the minimal coordinates ``[z; h]`` of the real case, written
    in the real form of :func:`_realify` (the decoupled complex subsystem as a real one).
    """
    from consensus_verify.sampled import discretize_delayed

    d = discretize_delayed(A, -B, T, tau_frac)
    n, p = B.shape
    Kc = K.astype(complex)
    psi1 = np.block([[d.Ad + lam * d.B0 @ Kc, lam * d.B1], [Kc, np.zeros((p, p))]])
    psi2 = np.block([[d.Ad.astype(complex), lam * d.BT], [np.zeros((p, n)), np.eye(p)]])
    return _realify(psi1), _realify(psi2)


def subsystem_ms_radius(
    A: np.ndarray, B: np.ndarray, lam: complex, T: float, frac_range: tuple[float, float], K: np.ndarray,
    eta: float, n_levels: int = 8,
) -> float:
    """Mean-square spectral radius of one (possibly complex) subsystem with common i.i.d. events."""
    from consensus_verify.ads import ms_spectral_radius

    lo, hi = frac_range
    taus = lo + (np.arange(n_levels) + 0.5) * (hi - lo) / n_levels
    ms = [complex_subsystem_modes(A, B, complex(lam), T, float(t), K) for t in taus]
    return float(ms_spectral_radius([m[0] for m in ms], ms[0][1], eta))


# ---------------------------------------------------------------------------------------------
# the modelling and proof steps, checked on the example's own data (one number per step group)
# ---------------------------------------------------------------------------------------------


def reduction_errors(
    A: np.ndarray, B: np.ndarray, K: np.ndarray, adjacency: np.ndarray, x0: np.ndarray, *,
    T: float, tau_range: tuple[float, float], eta: float, steps: int, seed: int,
) -> dict[str, float]:
    """Relative errors of Fan et al.'s reduction steps (eqs. (4)-(7), (10)-(15)) on one network.

    * ``ML_minus_LbarM``: ``max |M L - Lbar M|`` (``M = [-1, I]``, eq. (4-1));
    * ``Lbar_entries``: ``max |Lbar_ij - (l_ij - l_1j)|``;
    * ``full_vs_reduced``: the ``N``-agent simulation (common events, eq. (3)) against the
      reduced model (5) driven by the same events;
    * ``reduced_vs_decoupled``: the reduced model against the decoupled subsystems (6)/(7)
      (real diagonalisable ``Lbar``);
    * ``decoupled_vs_modes``: one decoupled subsystem against the asynchronous system
      ``zeta(k+1) = Psi_s(k) zeta(k)`` of the minimal-coordinate event maps (case A: (10)-(11),
      case B: (14)-(15) reconstructed), the same events -- with losses.
    Errors are relative to ``max(1, max |x|)``.
    """
    from consensus_verify.closed_loop import case_a_modes, case_b_modes, iterate_modes
    from consensus_verify.graphs import laplacian, reduced_laplacian, reduction_matrix
    from consensus_verify.sampled import discretize_delayed
    from consensus_verify.sim.networked import (
        reduce_state,
        simulate_decoupled,
        simulate_network,
        simulate_reduced,
    )

    L = np.asarray(laplacian(adjacency), dtype=float)
    N = L.shape[0]
    M = reduction_matrix(N)
    Lbar = reduced_laplacian(L)
    out = {"ML_minus_LbarM": float(np.max(np.abs(M @ L - Lbar @ M))),
           "Lbar_entries": float(np.max(np.abs(Lbar - (L[1:, 1:] - L[0:1, 1:]))))}
    full = simulate_network(A, B, K, adjacency, x0, T=T, tau_range=tau_range, eta=eta, steps=steps, runs=1,
                            seed=seed, store="all", keep_events=True, delay_levels=64)
    assert full.x is not None and full.events is not None
    z_full = reduce_state(full.x)
    red = simulate_reduced(A, B, K, Lbar, reduce_state(x0), T=T, tau_range=tau_range, eta=eta, events=full.events)
    assert red.x is not None
    sc = max(1.0, float(np.abs(z_full).max()))
    out["full_vs_reduced"] = float(np.abs(z_full - red.x).max() / sc)
    lam, U = np.linalg.eig(Lbar)
    if np.max(np.abs(lam.imag)) > 1e-9:
        raise ValueError("reduction_errors needs a real diagonalisable reduced Laplacian")
    lam, U = lam.real, U.real
    zt0 = np.linalg.solve(U, reduce_state(x0))
    dec = simulate_decoupled(A, B, K, lam, zt0, T=T, tau_range=tau_range, eta=eta, events=full.events)
    assert dec.x is not None
    out["reduced_vs_decoupled"] = float(np.abs(np.matmul(U, dec.x) - red.x).max() / sc)
    i = 0
    n, p = B.shape
    m = 1 if tau_range[1] <= T + 1e-15 else 2
    ev = full.events
    modes = []
    for tau in ev.tau[:, 0]:
        d = discretize_delayed(A, -lam[i] * B, T, float(tau))
        modes.append(case_a_modes(d, K) if m == 1 else case_b_modes(d, K))
    evs = [1 if r else 2 for r in ev.received[:, 0]]
    traj = iterate_modes(modes, evs, np.concatenate([zt0[i], np.zeros(m * p)]))
    out["decoupled_vs_modes"] = float(np.abs(traj[:, :n] - dec.x[0, :, i]).max() / max(1.0, float(np.abs(traj).max())))
    out["losses_in_the_sequence"] = float(np.sum(~np.asarray(ev.received[:, 0], dtype=bool)))
    return out


def discretisation_errors(A: np.ndarray, B: np.ndarray, T: float, seed: int, n_delays: int = 5) -> dict[str, float]:
    """Fan et al.'s sampled models (8), (9), (12), (13) against a numerical integration (solve_ivp).

    For fractional delays ``tau'`` spread over ``[0, T]`` and random inputs: one period with
    ``u_old`` on ``[0, tau')`` and ``u_new`` after must give ``A_d x + B_0 u_new + B_1 u_old``
    (case A: ``u_new = u(k)``, ``u_old = u(k-1)``; case B, m = 2: ``u(k-1)``, ``u(k-2)``, the
    same matrices of ``tau' = tau - T``); a loss period applies the held input:
    ``A_d x + B_T u_held``.  Also ``max |B_0 + B_1 - B_T|`` over the delays and the number of
    periods of a random case-B delay sequence with not exactly one arrival.
    """
    from scipy.integrate import solve_ivp

    from consensus_verify.sampled import discretize_delayed

    rng = np.random.default_rng(seed)
    n, p = B.shape
    worst = 0.0
    sum_err = 0.0
    for t in np.linspace(0.0, T, n_delays):
        d = discretize_delayed(A, B, T, float(t))
        x0, u_old, u_new = rng.standard_normal(n), rng.standard_normal(p), rng.standard_normal(p)

        def f(tt: float, x: np.ndarray, u_old: np.ndarray = u_old, u_new: np.ndarray = u_new, t: float = t) -> np.ndarray:
            return A @ x + B @ (u_old if tt < t else u_new)

        sol = solve_ivp(f, (0.0, T), x0, rtol=1e-11, atol=1e-13, max_step=T / 200, t_eval=[T])
        pred = d.Ad @ x0 + d.B0 @ u_new + d.B1 @ u_old
        worst = max(worst, float(np.abs(sol.y[:, -1] - pred).max() / max(1.0, float(np.abs(pred).max()))))
        hold = solve_ivp(lambda tt, x, u=u_old: A @ x + B @ u, (0.0, T), x0, rtol=1e-11, atol=1e-13, t_eval=[T])
        pred_h = d.Ad @ x0 + d.BT @ u_old
        worst = max(worst, float(np.abs(hold.y[:, -1] - pred_h).max() / max(1.0, float(np.abs(pred_h).max()))))
        sum_err = max(sum_err, float(np.abs(d.B0 + d.B1 - d.BT).max()))
    # case B: delays in (T, 2T): packet k arrives at k T + tau_k, inside period k + 1
    taus = T + T * rng.uniform(1e-6, 1 - 1e-6, size=1000)
    arrivals = np.floor((np.arange(taus.size) * T + taus) / T).astype(int)
    counts = np.bincount(arrivals)[2:-1]
    # the case-B model uses the same matrices for the same fractional delay (Sec. 5: 'independent of the size')
    same = max(float(np.abs(discretize_delayed(A, B, T, T + t).B0 - discretize_delayed(A, B, T, t).B0).max())
               for t in np.linspace(1e-4 * T, T, n_delays))
    return {"sampled_vs_ode": worst, "B0_plus_B1_minus_BT": sum_err,
            "case_b_periods_without_exactly_one_arrival": float(np.sum(counts != 1)),
            "case_b_vs_case_a_matrices": same}


def uncertainty_errors(A: np.ndarray, Bl: np.ndarray, T: float, frac_range: tuple[float, float],
                       n_grid: int = 201) -> dict[str, float]:
    """``max ||F(tau)||`` and ``max |B0bar + D F E - B0(tau)|`` of the paper's decomposition (Sec. 3, after (7)).

    The printed form divides by the eigenvalues of ``A``; at the robot's zero eigenvalue the
    affine limit is used there (``zero_eigenvalues="centred"``), the paper's form with its
    admissible ``a_i`` on the nonzero ones.
    """
    from consensus_verify.uncertainty import delay_uncertainty

    unc = delay_uncertainty(A, Bl, T, frac_range, form="paper", zero_eigenvalues="centred")
    taus = np.linspace(frac_range[0], frac_range[1], n_grid)
    return {"max_F_norm": float(unc.max_F_norm(taus)), "reconstruction_error": float(unc.reconstruction_error(taus))}


def lemma_checks(problem: SampledConsensusProblem, K: np.ndarray, P: np.ndarray, alphas: tuple[float, float],
                 gamma: float, seed: int, n_grid: int = 21, steps: int = 2000) -> dict[str, float]:
    """Lemmas 1-4 and the proof steps of Theorems 1-2 on one certified loop (each entry >= 0 means it holds).

    * ``lemma1_petersen``: the largest eigenvalue of the per-event inequality (E.1) over a
      delay grid is negative (what Petersen's robust form certifies for every delay): ``-max``;
    * ``lemma2_sequence``: along random event sequences (rate ``eta``, random delays) the
      Lyapunov function obeys ``ln V(k) - ln V(0) <= ln prod alpha_s^-2``: the smallest slack;
    * ``lemma2_rate``: the rate of the best ``alpha_s`` for this ``P`` minus the certified one
      (the certified rate is at most the best one: Lemma 2's 'largest alpha');
    * ``schur``: 1 if the quadratic form (E.1) and the Schur form (E.2) have the same sign on the grid, else -1;
    * ``lemma3_w0``: the ``w = 0`` part (stability inequality, a principal submatrix) is negative;
    * ``lemma4``: ``1/alpha_s - rho(Psi_s)`` (smallest over the events and delays).
    """
    from consensus_verify.ads import best_alphas, lemma2_log_bound_along, lyapunov_along
    from consensus_verify.synthesis.sampled_hinf import pform_inequality, xform_inequality

    a1, a2 = alphas
    s = problem.T
    taus = problem.tau_grid(n_grid)
    mds = [problem.modes(K, float(t)) for t in taus]
    Gt, Ct = mds[0].Gtil, mds[0].Ctil
    assert Gt is not None and Ct is not None
    Pn = P / np.linalg.norm(P, 2)
    sn = s / np.linalg.norm(P, 2)
    worst_e1, schur_ok, w0 = -np.inf, True, -np.inf
    X = np.linalg.inv(Pn)
    for md in mds:
        for psi, a in ((md.psi1, a1**-2), (md.psi2, a2**-2)):
            Mp = pform_inequality(psi, Gt, Ct, Pn, a, gamma, sn)
            Mx = xform_inequality(psi, Gt, Ct, X, a, gamma, sn)
            ep, ex = float(np.linalg.eigvalsh(Mp)[-1]), float(np.linalg.eigvalsh(Mx)[-1])
            worst_e1 = max(worst_e1, ep)
            schur_ok = schur_ok and ((ep < 0) == (ex < 0))
            d = psi.shape[0]
            w0 = max(w0, float(np.linalg.eigvalsh(psi.T @ Pn @ psi - a * Pn)[-1]) if d else -np.inf)
    rng = np.random.default_rng(seed)
    fam = np.array([md.psi1 for md in mds])
    lemma2 = np.inf
    for _ in range(4):
        ev = (rng.random(steps) >= problem.eta).astype(int)  # 0 received, 1 lost
        mem = rng.integers(0, fam.shape[0], size=steps)
        members = np.where(ev == 0, mem, 0)
        lv = lyapunov_along([fam, mds[0].psi2[None]], Pn, rng.standard_normal(fam.shape[1]), ev, members, log=True)
        bound = lemma2_log_bound_along([a1, a2], ev)
        lemma2 = min(lemma2, float(np.min(bound[1:] - (lv[1:] - lv[0]))))
    ba = best_alphas([fam, mds[0].psi2], Pn)
    eta = problem.eta
    rate_best = float(ba[0] ** eta * ba[1] ** (1 - eta))
    rho1 = max(float(np.max(np.abs(np.linalg.eigvals(p1)))) for p1 in fam)
    rho2 = float(np.max(np.abs(np.linalg.eigvals(mds[0].psi2))))
    return {"lemma1_petersen": -worst_e1, "lemma2_sequence": lemma2,
            "lemma2_rate": rate_best - (a1**eta * a2 ** (1 - eta)), "schur": 1.0 if schur_ok else -1.0,
            "lemma3_w0": -w0, "lemma4": min(1 / a1 - rho1, 1 / a2 - rho2)}


def diag_pq_margin(psi1_family: list[np.ndarray], psi2: np.ndarray, n: int, alpha_1: float, alpha_2: float,
                   cap: float = 1e4) -> float:
    """Best margin of Theorem 1's stability conditions with ``V = diag(P, Q)`` and the gain fixed (Fan et al., Theorem 1 proof).

    The paper's Lyapunov function ``V = z'Pz + zbar'Q zbar`` in the paper's coordinates
    ``Z = [z; zbar]`` of (10)/(11), with the gain fixed, makes the ``w = 0`` parts of the
    per-event conditions, ``Psi_s' V Psi_s - alpha_s^-2 V < 0`` (every delay of the family for
    ``s = 1``), linear in ``(P, Q)``: this is the convex test.  Returns
    ``max t`` subject to ``P >= I``, ``Q >= I``, ``tr P + tr Q <= cap`` and every condition
    ``<= -t I`` (Clarabel).  ``t > 0`` iff some ``(P, Q)`` of condition number below about
    ``cap`` satisfies the strict conditions; ``t <= 0``: no such ``(P, Q)`` (the H-infinity
    conditions contain these, Lemma 3, so they fail too).
    """
    import cvxpy as cp

    if n <= 0 or psi2.shape != (2 * n, 2 * n):
        raise ValueError(f"psi2 must be ({2 * n}, {2 * n}) in the paper's coordinates, got {psi2.shape}")
    if not (alpha_1 > 0 and alpha_2 > 0):
        raise ValueError(f"alpha_1, alpha_2 must be > 0, got {alpha_1}, {alpha_2}")
    P = cp.Variable((n, n), symmetric=True)
    Q = cp.Variable((n, n), symmetric=True)
    t = cp.Variable()
    Z = np.zeros((n, n))
    V = cp.bmat([[P, Z], [Z, Q]])
    eye = np.eye(2 * n)
    cons = [P >> np.eye(n), Q >> np.eye(n), cp.trace(P) + cp.trace(Q) <= cap]
    for M, a in [*((m, alpha_1) for m in psi1_family), (psi2, alpha_2)]:
        E = M.T @ V @ M - a**-2 * V
        cons.append((E + E.T) / 2 << -t * eye)
    prob = cp.Problem(cp.Maximize(t), cons)
    try:
        prob.solve(solver="CLARABEL")
    except cp.error.SolverError:  # a numerically hard instance: the second solver decides
        prob.solve(solver="SCS", eps=1e-9)
    if prob.status not in ("optimal", "optimal_inaccurate") or prob.value is None:
        raise RuntimeError(f"diag(P, Q) test: solver status {prob.status}")
    return float(prob.value)


def diag_pq_cover(psi1_family: list[np.ndarray], psi2: np.ndarray, n: int, eta: float, n_pairs: int,
                  cap: float = 1e4) -> dict[str, Any]:
    """The ``diag(P, Q)`` test at rate pairs that cover every pair with eq. (16) (Fan et al., eqs. (16)-(18)).

    Feasibility is monotone: a pair feasible at ``(alpha_1, alpha_2)`` is feasible at every
    smaller ``alpha_1`` and ``alpha_2``.  Lemma 4 gives ``alpha_1 < 1/rho_1`` (``rho_1`` the
    largest spectral radius of the family), so (16) needs ``alpha_2 > a_0 = rho_1^(eta/(1-eta))``;
    and ``alpha_2 < 1`` (``Psi_2`` fixes ``[0; zbar]`` with ``K zbar = 0``).  On a geometric
    grid ``a_0 < a_1 < ... < a_N = 1``, the pair ``(a_{j+1}^(-(1-eta)/eta), a_j)`` lies below
    every (16) pair with ``alpha_2`` in ``[a_j, a_{j+1}]``; if all ``N`` of them are infeasible,
    so is every pair with (16).  Returns the pairs, their margins and the largest.
    """
    rho1 = max(float(np.max(np.abs(np.linalg.eigvals(m)))) for m in psi1_family)
    a0 = rho1 ** (eta / (1 - eta))
    grid = np.geomspace(a0, 1.0, n_pairs + 1)
    pairs, margins = [], []
    for j in range(n_pairs):
        a2 = float(grid[j])
        a1 = float(grid[j + 1] ** (-(1 - eta) / eta))
        pairs.append((a1, a2))
        margins.append(diag_pq_margin(psi1_family, psi2, n, a1, a2, cap))
    return {"rho_1": rho1, "a0": a0, "pairs": pairs, "margins": margins, "largest": max(margins)}
