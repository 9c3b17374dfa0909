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

import numpy as np
import scipy.linalg

from consensus_verify.synthesis.sampled_hinf import SampledConsensusProblem


def delay_levels(problem: SampledConsensusProblem, n_levels: int) -> np.ndarray:
    """Cell midpoints of the fractional delay range (the simulator's tabulation, uniform delays)."""
    lo, hi = problem.frac_range
    return lo + (np.arange(n_levels) + 0.5) * (hi - lo) / n_levels


def averaged_mode(problem: SampledConsensusProblem, K: np.ndarray, eta: float, n_levels: int = 64) -> np.ndarray:
    """``eta E_tau[Psi_1(tau)] + (1 - eta) Psi_2`` (minimal coordinates, uniform delays)."""
    taus = delay_levels(problem, n_levels)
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
) -> np.ndarray:
    """Settling times ``(n,)`` of the expected agents' disagreement (the simulator's definition).

    Reduced coordinates ``z_i = x_i - x_1`` (``i = 2..N``; ``Lbar = lambda I`` so each
    ``z_i`` is one subsystem of ``problem``), held input and register initially zero
    (the simulator's ``h0="zero"``).  The spread of coordinate ``c`` is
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
    steps = int(round(horizon / problem.T))
    M = averaged_mode(problem, K, eta, n_levels)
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
