"""Asynchronous dynamical systems: switching linear modes driven by events with rates.

An asynchronous dynamical system (ADS; Hassibi, Boyd & How 1999) is

.. math::

    x(k+1) = \\Psi_{s(k)} x(k), \\qquad s(k) \\in \\{1, \\dots, N\\},

where event ``s`` occurs with rate ``r_s`` (long-run frequency, ``sum r_s = 1``).
In Fan et al. the events are S1 "packet received" (rate ``eta``) and S2 "packet
lost" (rate ``1 - eta``); ``Psi_1`` also depends on the random delay ``tau``.

What this module provides
-------------------------
* **Lemma 2** (Fan et al., after Hassibi, Boyd & How): if a Lyapunov function
  ``V`` and scalars ``alpha_s > 0`` satisfy ``V(x(k+1)) <= alpha_s^-2 V(x(k))``
  whenever event ``s`` occurs and ``alpha_1^{r_1} ... alpha_N^{r_N} > alpha > 1``
  (eq. (16) for two events: ``alpha_1^eta alpha_2^{1-eta} > alpha > 1``), then the
  system is exponentially stable with rate ``alpha``.  For quadratic
  ``V = x^T P x`` and linear modes the event condition is
  ``Psi_s^T P Psi_s <= alpha_s^-2 P``; :func:`best_alphas` computes the largest
  such ``alpha_s`` and :func:`lemma2_rate` the product.

  *What the rate means* (this is a statement about long-run frequencies, not a
  worst case over all switching sequences): along any sequence,
  ``V(N) <= prod_k alpha_{s(k)}^-2 V(0) = (prod_s alpha_s^{N_s/N})^{-2N} V(0)``
  exactly (:func:`lemma2_log_bound_along`), where ``N_s`` counts the events ``s``.
  For i.i.d. events with probabilities ``r_s``, ``N_s/N -> r_s`` almost surely,
  so ``V(N) <~ alpha^{-2N} V(0)`` holds almost surely and asymptotically; for a
  finite horizon the empirical frequencies fluctuate (binomially for two events)
  and the empirical rate :func:`empirical_rate` is the exact per-sequence rate.
  ``alpha_s < 1`` is allowed (V may grow during a loss).

* **Corollary** (Fan et al., admissible packet-loss probability): with
  ``rho_s`` the spectral radii (``rho_1`` the maximum over the delay),
  case (i) "open loop stable, including critically stable" -> the paper claims
  robust exponential stability for every ``p < 1``; case (ii) -> ``p < ln rho_1 /
  (ln rho_1 - ln rho_2)``; and for chosen ``alpha_s`` the paper's example uses
  ``p < ln alpha_1/(ln alpha_1 - ln alpha_2)``.  :func:`corollary_loss_bound`
  implements the paper's statement, clearly labelled, together with the
  condition that really follows from Lemma 4 (``alpha_s < 1/rho_s`` is
  *necessary* for a common quadratic ``V``, so the Corollary bounds what Lemma 2
  could at best certify; it is not a stability guarantee).

* **Exact mean-square stability** for i.i.d. Bernoulli events (arrival
  probability ``eta``) and i.i.d. delays independent of the events:
  ``E[x x^T]`` obeys ``vec X(k+1) = M vec X(k)`` with
  ``M = eta E_tau[Psi_1 (x) Psi_1] + (1 - eta) Psi_2 (x) Psi_2``, so the loop is
  mean-square stable iff ``rho(M) < 1`` (:func:`ms_spectral_radius`); the
  threshold loss rate comes from :func:`ms_loss_threshold`.

* A seeded event sampler and propagation of ``x`` and ``V`` along a sequence,
  for property tests of Lemma 2.

Modes may be given as one ``(n, n)`` matrix or as a *family* (an ``(k, n, n)``
array or a list of matrices), e.g. ``Psi_1(tau)`` on a delay grid; where a
function needs one number per mode it takes the worst member.  A family on a
grid certifies only its grid points; for a guarantee over a continuous delay
range use the norm-bounded model of :mod:`consensus_verify.uncertainty`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ._validation import (
    FloatArray,
    as_square_matrix,
    as_vector,
    check_finite_scalar,
    check_probability,
)
from .certificate import DEFAULT_MARGIN, Certificate, check_definite
from .verified.assembly import lemma2_rate_verification, lemma2_verifier

__all__ = [
    "CorollaryBound",
    "ConvergenceRate",
    "MSThreshold",
    "as_mode_family",
    "best_alphas",
    "certified_rate",
    "check_rates",
    "corollary_loss_bound",
    "corollary_loss_bound_alpha",
    "empirical_rate",
    "lemma2_certificate",
    "lemma2_holds",
    "lemma2_log_bound_along",
    "lemma2_rate",
    "lyapunov_along",
    "ms_operator",
    "ms_loss_threshold",
    "ms_spectral_radius",
    "propagate",
    "sample_events",
    "spectral_radius",
]

ModeLike = ArrayLike | Sequence[ArrayLike]

#: Tolerance on ``sum(rates) == 1`` (and on ``sum(weights) == 1``).
RATE_SUM_TOL = 1e-9


# -------------------------------------------------------------------------------------------
# validation
# -------------------------------------------------------------------------------------------


def as_mode_family(mode: ModeLike, name: str = "mode", size: int | None = None) -> FloatArray:
    """Return a mode as a ``(k, n, n)`` family (``k = 1`` for a single matrix).

    Accepts an ``(n, n)`` matrix, an ``(k, n, n)`` array or a non-empty list of
    ``(n, n)`` matrices.  Raises ``ValueError`` for non-square, empty, ragged or
    non-finite input, or a size other than ``size``.
    """
    try:
        arr = np.asarray(mode, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a square matrix or a family of them ({exc})") from exc
    if arr.ndim == 2:
        arr = arr[None, :, :]
    if arr.ndim != 3 or arr.shape[0] == 0:
        raise ValueError(
            f"{name} must be an (n, n) matrix or a (k, n, n) family, got shape {arr.shape}"
        )
    if arr.shape[1] != arr.shape[2]:
        raise ValueError(f"{name} must be square, got matrices of shape {arr.shape[1:]}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or inf")
    if size is not None and arr.shape[1] != size:
        raise ValueError(f"{name} must be {size}x{size}, got {arr.shape[1]}x{arr.shape[2]}")
    return arr


def _as_modes(modes: Sequence[ModeLike]) -> list[FloatArray]:
    if isinstance(modes, np.ndarray) and modes.ndim == 2:
        raise ValueError("modes must be a sequence of modes (a list), not a single matrix")
    if len(modes) == 0:
        raise ValueError("modes must contain at least one mode")
    fams = [as_mode_family(modes[0], "modes[0]")]
    n = fams[0].shape[1]
    for s in range(1, len(modes)):
        fams.append(as_mode_family(modes[s], f"modes[{s}]", size=n))
    return fams


def check_rates(rates: ArrayLike, n_modes: int | None = None, name: str = "rates") -> FloatArray:
    """Validate event rates: non-negative, summing to 1 (to ``RATE_SUM_TOL``), one per mode."""
    r = as_vector(rates, name)
    if n_modes is not None and r.size != n_modes:
        raise ValueError(f"{name} must have one entry per mode ({n_modes}), got {r.size}")
    if np.any(r < 0):
        raise ValueError(f"{name} must be non-negative, got {r.tolist()}")
    if abs(float(r.sum()) - 1.0) > RATE_SUM_TOL:
        raise ValueError(f"{name} must sum to 1, got sum {float(r.sum())!r}")
    return r


def _check_alphas(alphas: ArrayLike, n_modes: int | None = None) -> FloatArray:
    """Positive ``alpha_s`` (``inf`` allowed: a mode that maps everything to zero)."""
    try:
        a = np.atleast_1d(np.asarray(alphas, dtype=float))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"alphas must be a numeric vector ({exc})") from exc
    if a.ndim != 1:
        raise ValueError(f"alphas must be a 1-D vector, got shape {a.shape}")
    if np.any(np.isnan(a)):
        raise ValueError("alphas contains NaN")
    if np.any(a <= 0):
        raise ValueError(f"alphas must be > 0, got {a.tolist()}")
    if n_modes is not None and a.size != n_modes:
        raise ValueError(f"alphas must have one entry per mode ({n_modes}), got {a.size}")
    return a


def _check_spd(P: ArrayLike, n: int | None = None) -> tuple[FloatArray, FloatArray]:
    """Return ``(P, L)`` with ``P = L L^T``; ``ValueError`` if ``P`` is not symmetric positive definite."""
    Pm = as_square_matrix(P, "P", size=n)
    scale = max(float(np.max(np.abs(Pm))), np.finfo(float).tiny)
    if float(np.max(np.abs(Pm - Pm.T))) > 1e-10 * scale:
        raise ValueError("P must be symmetric (P != P^T beyond 1e-10 relative)")
    Ps = 0.5 * (Pm + Pm.T)
    try:
        L = np.asarray(np.linalg.cholesky(Ps), dtype=float)
    except np.linalg.LinAlgError as exc:
        raise ValueError("P must be positive definite (Cholesky factorisation failed)") from exc
    return Ps, L


# -------------------------------------------------------------------------------------------
# Lemma 2
# -------------------------------------------------------------------------------------------


def lemma2_rate(alphas: ArrayLike, rates: ArrayLike) -> float:
    """``prod_s alpha_s^{r_s}``: the convergence rate certified by Lemma 2 (Fan et al., eq. (16)).

    Computed as ``exp(sum r_s ln alpha_s)``; ``alpha_s = inf`` (a mode that maps
    everything to 0) with ``r_s > 0`` gives ``inf``.

    Examples
    --------
    >>> round(lemma2_rate([1.02, 0.97], [0.9, 0.1]), 6)
    1.014886
    """
    a = _check_alphas(alphas)
    r = check_rates(rates, a.size)
    with np.errstate(divide="ignore", invalid="ignore"):
        logs = np.where(r > 0, r * np.log(a), 0.0)
    return float(np.exp(np.sum(logs)))


def lemma2_holds(alphas: ArrayLike, rates: ArrayLike, alpha: float | None = None) -> bool:
    """The scalar condition of Lemma 2 / eq. (16): ``prod alpha_s^{r_s} > alpha > 1``.

    With ``alpha=None`` it checks that some ``alpha > 1`` fits, i.e. the product is ``> 1``.
    """
    rate = lemma2_rate(alphas, rates)
    if alpha is None:
        return bool(rate > 1.0)
    a = check_finite_scalar(alpha, "alpha")
    return bool(rate > a > 1.0)


def best_alphas(modes: Sequence[ModeLike], P: ArrayLike) -> FloatArray:
    """Largest ``alpha_s`` with ``Psi_s^T P Psi_s <= alpha_s^-2 P`` (Fan et al., Lemma 2 for quadratic V).

    ``alpha_s^-2 = lambda_max(P^{-1/2} Psi_s^T P Psi_s P^{-1/2}) = ||L^T Psi_s L^{-T}||_2^2``
    with ``P = L L^T`` (Cholesky), i.e. ``alpha_s`` is the reciprocal of the
    ``P``-induced norm of ``Psi_s``.  For a family (a mode over a delay grid) the
    worst member is taken.  A zero mode gives ``alpha_s = inf``.

    Raises ``ValueError`` for non-square or mismatched modes and a ``P`` that is
    not symmetric positive definite.

    Examples
    --------
    >>> best_alphas([np.array([[0.5]]), np.array([[2.0]])], np.eye(1)).tolist()
    [2.0, 0.5]
    """
    fams = _as_modes(modes)
    n = fams[0].shape[1]
    _, L = _check_spd(P, n)
    out = np.empty(len(fams))
    for s, fam in enumerate(fams):
        # L^T Psi L^{-T} = (L^{-1} (L^T Psi)^T)^T ; norms via batched SVD
        LtPsi = np.einsum("ji,kjl->kil", L, fam)  # L^T @ Psi_k
        X = np.linalg.solve(L[None, :, :], np.transpose(LtPsi, (0, 2, 1)))  # L^{-1} (L^T Psi)^T
        norms = np.linalg.norm(X, ord=2, axis=(1, 2))
        worst = float(np.max(norms))
        out[s] = np.inf if worst == 0.0 else 1.0 / worst
    return out


@dataclass(frozen=True)
class ConvergenceRate:
    """Lemma 2 applied with the best ``alpha_s`` for a given quadratic ``V = x^T P x``.

    ``rate = prod alpha_s^{r_s}``; ``holds`` is ``rate > 1`` (then any ``alpha`` in
    ``(1, rate)`` satisfies eq. (16)).  Interpretation: ``V(k) <~ rate^{-2k} V(0)``
    almost surely and asymptotically for i.i.d. events with probabilities ``rates``
    (long-run frequencies), not for every switching sequence.
    """

    alphas: FloatArray
    rates: FloatArray
    rate: float
    holds: bool


def certified_rate(modes: Sequence[ModeLike], P: ArrayLike, rates: ArrayLike) -> ConvergenceRate:
    """The convergence rate Lemma 2 certifies for ``V = x^T P x`` (Fan et al., Lemma 2, eq. (16))."""
    alphas = best_alphas(modes, P)
    r = check_rates(rates, alphas.size)
    rate = lemma2_rate(alphas, r)
    return ConvergenceRate(alphas=alphas, rates=r, rate=rate, holds=bool(rate > 1.0))


def lemma2_certificate(
    modes: Sequence[ModeLike],
    P: ArrayLike,
    alphas: ArrayLike,
    rates: ArrayLike,
    alpha: float | None = None,
    *,
    tol: float = DEFAULT_MARGIN,
) -> Certificate:
    """Re-check Lemma 2 (Fan et al.) for given ``P, alpha_s, rates`` without a solver.

    Matrix checks (one per mode and family member):
    ``(Psi^T P Psi - alpha_s^-2 P) / lambda_max(P) < 0`` with margin ``tol``
    (relative to ``||P||``; a strict margin so that round-off is never taken for
    the inequality).  Scalar checks: ``prod alpha_s^{r_s} > alpha`` and
    ``alpha > 1`` (with ``alpha=None``: ``prod alpha_s^{r_s} > 1``).
    """
    fams = _as_modes(modes)
    n = fams[0].shape[1]
    Ps, _ = _check_spd(P, n)
    a = _check_alphas(alphas, len(fams))
    r = check_rates(rates, len(fams))
    pscale = float(np.linalg.eigvalsh(Ps)[-1])
    cert = Certificate()
    for s, fam in enumerate(fams):
        for k, Psi in enumerate(fam):
            M = (Psi.T @ Ps @ Psi - a[s] ** -2 * Ps) / pscale
            label = f"mode {s + 1}" + (f" member {k}" if fam.shape[0] > 1 else "")
            cert.add(
                check_definite(0.5 * (M + M.T), f"Psi^T P Psi - alpha^-2 P ({label})", tol=tol,
                               verifier=lemma2_verifier(Psi, Ps, float(a[s]), pscale))
            )
    rate = lemma2_rate(a, r)
    if alpha is None:
        cert.add_scalar("prod alpha_s^r_s > 1", rate, 1.0, verification=lambda: lemma2_rate_verification(a, r, None))
    else:
        al = check_finite_scalar(alpha, "alpha")
        cert.add_scalar("prod alpha_s^r_s > alpha", rate, al, verification=lambda: lemma2_rate_verification(a, r, al))
        cert.add_scalar("alpha > 1", al, 1.0, exact=True)
    return cert


# -------------------------------------------------------------------------------------------
# Corollary
# -------------------------------------------------------------------------------------------


def spectral_radius(mode: ModeLike) -> float:
    """``max |lambda(Psi)|``; for a family the maximum over its members."""
    fam = as_mode_family(mode, "mode")
    return float(max(np.max(np.abs(np.linalg.eigvals(M))) for M in fam))


@dataclass(frozen=True)
class CorollaryBound:
    """Fan et al., Corollary (admissible packet-loss probability), as stated and as it follows.

    Attributes
    ----------
    rho_1, rho_2 : spectral radii of ``Psi_1`` (max over the delay family) and ``Psi_2``
    case : ``"i"`` if ``rho_2 <= 1 + tol`` (open loop stable or critically stable), else ``"ii"``
    paper_p_max : **the paper's statement**: case (i) -> 1.0 ("robustly exponentially
        stable for 0 <= p < 1"); case (ii) -> ``ln rho_1/(ln rho_1 - ln rho_2)``
    necessary_interval : the loss rates ``p in [0, 1)`` for which Lemma 4's necessary
        condition ``alpha_s < 1/rho_s`` still allows eq. (16):
        ``(1-p) ln(1/rho_1) + p ln(1/rho_2) > 0``, as ``(lo, hi)`` (open at the
        computed ends; ``None`` if empty).  Outside it no common quadratic ``V``
        can certify Lemma 2; inside it nothing is guaranteed.
    precondition_holds : ``rho_1 < 1`` -- the Corollary presumes a received-event mode that
        is Schur stable (a stabilising gain: eq. (16) needs ``alpha_1 > 1``, and Lemma 4's
        ``alpha_1 < 1/rho_1`` then needs ``rho_1 < 1``). If it fails, ``paper_p_max`` is
        ``nan``: the formula would give a "probability" outside ``[0, 1]`` (e.g. 2.41 for
        ``rho = (2, 1.5)``, -1.41 for ``(1.5, 2)``) and no loss rate is admissible by it.
    """

    rho_1: float
    rho_2: float
    case: str
    paper_p_max: float
    necessary_interval: tuple[float, float] | None
    precondition_holds: bool = True


def _affine_interval(g0: float, g1: float) -> tuple[float, float] | None:
    """``{p in [0, 1): (1-p) g0 + p g1 > 0}`` as ``(lo, hi)`` or ``None`` if empty."""
    if g0 > 0 and g1 >= 0:
        return (0.0, 1.0)
    if g0 > 0 > g1:
        return (0.0, g0 / (g0 - g1))
    if g0 <= 0 < g1:
        return (g0 / (g0 - g1), 1.0)
    return None


def corollary_loss_bound(
    psi1: ModeLike, psi2: ArrayLike, *, critical_tol: float = 1e-9, strict: bool = False
) -> CorollaryBound:
    """Fan et al., Corollary: admissible loss probability from the spectral radii of the modes.

    ``psi1`` may be a family over the delay grid (``rho_1`` = its maximum, as the
    paper says "for Psi_1: max over tau").  ``critical_tol`` decides
    ``rho_2 <= 1`` (case (i), "stable including critically stable").

    The paper's case (ii) formula follows from Lemma 4 (``alpha_s < 1/rho_s``) and
    eq. (16) when ``rho_1 < 1 < rho_2``; it is then the upper end of
    ``necessary_interval``.  Case (i) is the paper's claim "for all p < 1"; with
    ``rho_2 = 1`` the necessary condition gives the same interval, but it is not
    a sufficient condition (compare :func:`ms_loss_threshold`).

    Precondition ``rho_1 < 1`` (the received-event mode Schur stable; ``rho_1 >= 1 - critical_tol``
    fails it): otherwise ``paper_p_max`` is ``nan`` and ``precondition_holds`` is ``False``
    (``strict=True`` raises ``ValueError`` instead). ``necessary_interval`` is computed either way.
    """
    fam1 = as_mode_family(psi1, "psi1")
    fam2 = as_mode_family(psi2, "psi2", size=fam1.shape[1])
    if fam2.shape[0] != 1:
        raise ValueError("psi2 must be a single matrix (the loss mode does not depend on tau)")
    rho1 = spectral_radius(fam1)
    rho2 = spectral_radius(fam2)
    tiny = np.finfo(float).tiny
    g0 = -float(np.log(max(rho1, tiny)))
    g1 = -float(np.log(max(rho2, tiny)))
    case = "i" if rho2 <= 1.0 + critical_tol else "ii"
    holds = rho1 < 1.0 - critical_tol
    if not holds:
        if strict:
            raise ValueError(
                f"the Corollary needs a Schur-stable received-event mode, rho(Psi_1) < 1; got "
                f"rho_1 = {rho1:.6g} (its formula would give {g0 / (g0 - g1) if g0 != g1 else float('nan'):.6g}, "
                "not a probability)"
            )
        paper = float("nan")
    elif case == "i":
        paper = 1.0
    else:
        # ln rho_1/(ln rho_1 - ln rho_2) = g0/(g0 - g1), in (0, 1) since g0 > 0 > g1
        paper = g0 / (g0 - g1)
    return CorollaryBound(
        rho_1=rho1,
        rho_2=rho2,
        case=case,
        paper_p_max=float(paper),
        necessary_interval=_affine_interval(g0, g1),
        precondition_holds=holds,
    )


def corollary_loss_bound_alpha(alpha_1: float, alpha_2: float) -> float:
    """``p < ln alpha_1/(ln alpha_1 - ln alpha_2)``: the loss rates for which chosen ``alpha_s`` satisfy eq. (16).

    Fan et al., Corollary (the form used in the example): eq. (16) with
    ``eta = 1 - p`` reads ``(1 - p) ln alpha_1 + p ln alpha_2 > 0``.  Requires
    ``alpha_1 > 1`` (otherwise no ``p`` near 0 works; ``ValueError``).  Returns
    1.0 if ``alpha_2 >= 1`` (every ``p < 1``).

    Examples
    --------
    >>> round(corollary_loss_bound_alpha(1.02, 0.97), 4)
    0.394
    """
    a1 = check_finite_scalar(alpha_1, "alpha_1")
    a2 = check_finite_scalar(alpha_2, "alpha_2")
    if a1 <= 0 or a2 <= 0:
        raise ValueError(f"alpha_1 and alpha_2 must be > 0, got {a1}, {a2}")
    if a1 <= 1.0:
        raise ValueError(
            f"alpha_1 = {a1} <= 1: eq. (16) alpha_1^(1-p) alpha_2^p > 1 fails for small p; "
            "the Corollary's alpha form needs alpha_1 > 1"
        )
    if a2 >= 1.0:
        return 1.0
    l1, l2 = np.log(a1), np.log(a2)
    return float(l1 / (l1 - l2))


# -------------------------------------------------------------------------------------------
# exact mean-square stability
# -------------------------------------------------------------------------------------------


def _weights(w: ArrayLike | None, k: int) -> FloatArray:
    if w is None:
        return np.full(k, 1.0 / k)
    return check_rates(w, k, name="weights")


def ms_operator(
    psi1_samples: ModeLike, psi2: ArrayLike, eta: float, weights: ArrayLike | None = None
) -> FloatArray:
    """``M = eta sum_j w_j Psi_1(tau_j) (x) Psi_1(tau_j) + (1 - eta) Psi_2 (x) Psi_2``.

    The second-moment operator of the ADS with i.i.d. Bernoulli events (arrival
    probability ``eta``) and i.i.d. delays ``tau_j`` with probabilities ``w_j``
    (uniform by default; quadrature weights for a continuous distribution):
    ``vec E[x(k+1) x(k+1)^T] = M vec E[x(k) x(k)^T]`` (the exact mean-square test;
    ``reproductions/fan/derivations.md``, "The Corollary").
    """
    fam1 = as_mode_family(psi1_samples, "psi1_samples")
    fam2 = as_mode_family(psi2, "psi2", size=fam1.shape[1])
    if fam2.shape[0] != 1:
        raise ValueError("psi2 must be a single matrix")
    e = check_probability(eta, "eta")
    w = _weights(weights, fam1.shape[0])
    return _ms_matrix(fam1, fam2[0], e, w)


def _ms_matrix(fam1: FloatArray, psi2: FloatArray, eta: float, w: FloatArray) -> FloatArray:
    n = psi2.shape[0]
    K1 = np.zeros((n * n, n * n))
    for wj, P1 in zip(w, fam1, strict=True):
        K1 += wj * np.kron(P1, P1)
    return np.asarray(eta * K1 + (1.0 - eta) * np.kron(psi2, psi2), dtype=float)


def ms_spectral_radius(
    psi1_samples: ModeLike, psi2: ArrayLike, eta: float, weights: ArrayLike | None = None
) -> float:
    """``rho(eta E_tau[Psi_1 (x) Psi_1] + (1 - eta) Psi_2 (x) Psi_2)``; ``< 1`` iff mean-square stable.

    Exact for i.i.d. Bernoulli events (arrival probability ``eta`` in (0, 1)) and
    i.i.d. delays independent of the events, with the expectation over the given
    delay samples and ``weights``.  (Fan et al. certify stability via Lemma 2
    instead; this exact test is what the reproduction compares it with:
    ``reproductions/fan/derivations.md``, "The Corollary".)

    Examples
    --------
    >>> round(ms_spectral_radius([[[0.5]]], [[1.2]], eta=0.5), 6)   # 0.5*0.25 + 0.5*1.44
    0.845
    """
    M = ms_operator(psi1_samples, psi2, eta, weights)
    return float(np.max(np.abs(np.linalg.eigvals(M))))


@dataclass(frozen=True)
class MSThreshold:
    """Mean-square stability threshold of the loss rate ``p = 1 - eta``.

    ``p_star``: every scanned loss rate below it is MS stable and the first
    unstable one is at ``p_star`` (to ``tol``; 1.0 if none was found below 1);
    ``rho_no_loss`` = ``rho(E[Psi_1 (x) Psi_1])`` (p = 0), ``rho_all_loss`` =
    ``rho(Psi_2)^2`` (p = 1).  ``monotone_on_scan``: the radius was nondecreasing in
    ``p`` on the scan grid; ``restabilises``: some scanned ``p > p_star`` is stable
    again (then the stable set is not an interval and ``p_star`` is only its first end).
    """

    p_star: float
    rho_no_loss: float
    rho_all_loss: float
    monotone_on_scan: bool
    restabilises: bool
    scan_p: FloatArray
    scan_rho: FloatArray


def ms_loss_threshold(
    psi1_samples: ModeLike,
    psi2: ArrayLike,
    weights: ArrayLike | None = None,
    *,
    n_scan: int = 65,
    tol: float = 1e-8,
) -> MSThreshold:
    """Loss rate ``p*`` at which the loop stops being mean-square stable (bisection).

    ``rho(p) = rho((1 - p) E[Psi_1 (x) Psi_1] + p Psi_2 (x) Psi_2)`` is evaluated
    on ``n_scan`` equally spaced ``p in [0, 1]``; the first bracket where it
    crosses 1 is refined by bisection to ``tol`` (or, for a ``tol`` below the float spacing
    at ``p*``, until the bracket's ends are adjacent floats).

    Monotonicity caveat: ``rho(p)`` need not be monotone (the spectral radius of
    a convex combination of two cone-preserving maps is not convex in general),
    so the stable set of loss rates need not be an interval, and a narrow
    unstable window between two scan points can be missed.  The result reports
    whether the scan was monotone and whether stability returns after ``p*``;
    refine ``n_scan`` if in doubt.
    """
    fam1 = as_mode_family(psi1_samples, "psi1_samples")
    fam2 = as_mode_family(psi2, "psi2", size=fam1.shape[1])
    if fam2.shape[0] != 1:
        raise ValueError("psi2 must be a single matrix")
    if n_scan < 2:
        raise ValueError(f"n_scan must be >= 2, got {n_scan}")
    t = check_finite_scalar(tol, "tol")
    if t <= 0:
        raise ValueError(f"tol must be > 0, got {t}")
    w = _weights(weights, fam1.shape[0])
    # The second-moment operator is affine in p: build its two Kronecker parts once
    # (they dominate the cost for a fine delay grid), then combine per loss rate.
    K1 = _ms_matrix(fam1, fam2[0], 1.0, w)  # E[Psi_1 (x) Psi_1]
    K2 = np.kron(fam2[0], fam2[0])

    def rho(p: float) -> float:
        M = (1.0 - p) * K1 + p * K2
        return float(np.max(np.abs(np.linalg.eigvals(M))))

    ps = np.linspace(0.0, 1.0, n_scan)
    rhos = np.array([rho(float(p)) for p in ps])
    unstable = rhos >= 1.0
    monotone = bool(np.all(np.diff(rhos) >= -1e-12))
    if not unstable.any():
        return MSThreshold(1.0, rhos[0], rhos[-1], monotone, False, ps, rhos)
    j = int(np.argmax(unstable))
    if j == 0:
        p_star = 0.0
    else:
        lo, hi = float(ps[j - 1]), float(ps[j])
        while hi - lo > t:
            mid = 0.5 * (lo + hi)
            if not lo < mid < hi:  # a tol below the float spacing at p*: the bracket is final
                break
            if rho(mid) < 1.0:
                lo = mid
            else:
                hi = mid
        p_star = hi
    restab = bool(np.any(~unstable[j:]))
    return MSThreshold(p_star, rhos[0], rhos[-1], monotone, restab, ps, rhos)


# -------------------------------------------------------------------------------------------
# sampling and propagation (for Lemma 2 property tests)
# -------------------------------------------------------------------------------------------


def sample_events(rates: ArrayLike, n_steps: int, seed: int | np.random.Generator) -> np.ndarray:
    """``n_steps`` i.i.d. events ``s(k) in {0, ..., N-1}`` with ``P(s = i) = rates[i]`` (seeded).

    ``seed`` is an integer or a ``numpy.random.Generator``.  Event ``i`` (0-based)
    is mode ``modes[i]``.
    """
    r = check_rates(rates)
    if not isinstance(n_steps, int | np.integer) or n_steps < 0:
        raise ValueError(f"n_steps must be a non-negative integer, got {n_steps!r}")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    return np.asarray(rng.choice(r.size, size=int(n_steps), p=r / r.sum()), dtype=int)


def _check_sequence(
    fams: list[FloatArray], events: ArrayLike, members: ArrayLike | None
) -> tuple[np.ndarray, np.ndarray]:
    ev = np.asarray(events)
    if ev.ndim != 1 or (ev.size and not np.issubdtype(ev.dtype, np.integer)):
        raise ValueError("events must be a 1-D integer array")
    if ev.size and (ev.min() < 0 or ev.max() >= len(fams)):
        raise ValueError(f"events must lie in 0..{len(fams) - 1}")
    if members is None:
        mem = np.zeros(ev.size, dtype=int)
    else:
        mem = np.asarray(members)
        if mem.shape != ev.shape or (mem.size and not np.issubdtype(mem.dtype, np.integer)):
            raise ValueError("members must be an integer array of the same length as events")
    sizes = np.array([f.shape[0] for f in fams])
    if ev.size and (np.any(mem < 0) or np.any(mem >= sizes[ev])):
        raise ValueError("members[k] must index the family of mode events[k]")
    return ev.astype(int), mem.astype(int)


def propagate(
    modes: Sequence[ModeLike], x0: ArrayLike, events: ArrayLike, members: ArrayLike | None = None
) -> FloatArray:
    """States ``x(0..N)`` of ``x(k+1) = Psi_{s(k)}[member k] x(k)`` (an ``(N+1, n)`` array)."""
    fams = _as_modes(modes)
    n = fams[0].shape[1]
    x = as_vector(x0, "x0", size=n)
    ev, mem = _check_sequence(fams, events, members)
    out = np.empty((ev.size + 1, n))
    out[0] = x
    for k in range(ev.size):
        out[k + 1] = fams[ev[k]][mem[k]] @ out[k]
    return out


def lyapunov_along(
    modes: Sequence[ModeLike],
    P: ArrayLike,
    x0: ArrayLike,
    events: ArrayLike,
    members: ArrayLike | None = None,
    *,
    log: bool = False,
) -> FloatArray:
    """``V(x(k)) = x(k)^T P x(k)`` along a sequence, ``k = 0..N`` (``log=True``: ``ln V``).

    ``log=True`` renormalises the state every step and accumulates the logarithm,
    so long horizons neither underflow nor overflow.
    """
    fams = _as_modes(modes)
    n = fams[0].shape[1]
    Ps, _ = _check_spd(P, n)
    x = as_vector(x0, "x0", size=n)
    ev, mem = _check_sequence(fams, events, members)
    if not np.any(x):
        raise ValueError("x0 must be nonzero")
    out = np.empty(ev.size + 1)
    acc = 0.0
    nrm = float(np.linalg.norm(x))
    y = x / nrm
    acc = 2.0 * np.log(nrm)
    out[0] = acc + np.log(float(y @ Ps @ y))
    for k in range(ev.size):
        y = fams[ev[k]][mem[k]] @ y
        nrm = float(np.linalg.norm(y))
        if nrm == 0.0:
            out[k + 1 :] = -np.inf
            break
        y = y / nrm
        acc += 2.0 * np.log(nrm)
        out[k + 1] = acc + np.log(float(y @ Ps @ y))
    return out if log else np.exp(out)


def lemma2_log_bound_along(alphas: ArrayLike, events: ArrayLike) -> FloatArray:
    """``ln prod_{j<k} alpha_{s(j)}^-2`` for ``k = 0..N``: Lemma 2's per-sequence bound on ``ln V(k)/V(0)``.

    If every mode satisfies ``Psi_s^T P Psi_s <= alpha_s^-2 P`` then
    ``V(k) <= exp(bound[k]) V(0)`` exactly along the sequence (Fan et al., Lemma 2 proof).
    """
    a = _check_alphas(alphas)
    ev = np.asarray(events)
    if ev.ndim != 1 or (ev.size and (ev.min() < 0 or ev.max() >= a.size)):
        raise ValueError(f"events must be a 1-D array with entries in 0..{a.size - 1}")
    steps = -2.0 * np.log(a)[ev.astype(int)]
    return np.concatenate([[0.0], np.cumsum(steps)])


def empirical_rate(alphas: ArrayLike, events: ArrayLike) -> float:
    """``prod_s alpha_s^{N_s/N}`` with the observed event frequencies ``N_s/N`` of ``events``.

    Along that sequence ``V(N) <= empirical_rate^{-2N} V(0)`` exactly (Lemma 2).
    """
    a = _check_alphas(alphas)
    ev = np.asarray(events)
    if ev.ndim != 1 or ev.size == 0 or ev.min() < 0 or ev.max() >= a.size:
        raise ValueError(f"events must be a non-empty 1-D array with entries in 0..{a.size - 1}")
    freq = np.bincount(ev.astype(int), minlength=a.size) / ev.size
    return lemma2_rate(a, freq)
