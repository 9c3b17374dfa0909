"""Search over the rates, gamma minimisation and certification of the result: :func:`synthesize`, :func:`max_certifiable_alpha1`."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..._validation import (
    FloatArray,
    check_positive,
)
from ...ads import ms_spectral_radius
from ...certificate import (
    Certificate,
    InfeasibleError,
    SolveReport,
    SynthesisError,
)
from .dilated import LMISolution, SampledHinfSynthesis
from .problem import Mode, SampledConsensusProblem
from .refine import RefinedGain, best_rate_fixed_gain, fixed_gain_point, refine_gain


@dataclass
class SynthesisResult:
    """A certified gain (Fan et al., Theorems 1/2 corrected: ``reproductions/fan/derivations.md``, "The corrected Theorem 1/2").

    ``alpha = alpha_1^eta alpha_2^(1-eta)`` (ADS) or the mean-square rate (MS);
    ``certificate`` is from :func:`certify`; ``solve_reports`` every solver call
    of the final point (Clarabel) and ``cross_check`` the second solver's status
    (``None`` if not requested); ``search`` the rate pairs tried as
    ``(alpha_1, alpha_2, feasible, gamma_or_nan)``; ``synthesis_time`` seconds;
    ``method`` which sufficient LMI produced the point: ``"dilated"``
    (:class:`SampledHinfSynthesis`) or ``"fixed-gain"`` (the refinement (R.1)/(R.2) of
    :mod:`~consensus_verify.synthesis.sampled_hinf.refine`; then ``X = P^{-1}``, ``G = X``).
    """

    K: FloatArray
    P: FloatArray
    X: FloatArray
    G: FloatArray
    gamma: float
    gamma_min: float
    alpha_1: float
    alpha_2: float | None
    alpha: float
    epsilon: float
    mode: str
    m: int
    certificate: Certificate
    solve_reports: list[SolveReport]
    cross_check: SolveReport | None
    search: list[tuple[float, float | None, bool, float]]
    problem: SampledConsensusProblem
    margin: float
    synthesis_time: float
    ms_radius: float | None = None
    method: str = "dilated"

    def summary(self) -> str:
        a2 = "-" if self.alpha_2 is None else f"{self.alpha_2:.6g}"
        return (
            f"{self.mode} m={self.m}: alpha_1={self.alpha_1:.6g} alpha_2={a2} alpha={self.alpha:.6g} "
            f"gamma={self.gamma:.4g} (min {self.gamma_min:.4g}); {self.certificate.summary()}"
        )


#: Default decay exponents of the lost-event rate grid ``alpha_2 = exp(-sigma T)``. The values
#: below 1 matter for long sampling periods: with ``T = 1`` the best ``alpha_2`` of the
#: single-integrator reproducer lies near 0.7 (``sigma ~ 0.35``), outside ``sigma >= 1``.
DEFAULT_SIGMAS: tuple[float, ...] = (0.1, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 40.0)


def _rate(eta: float, a1: float, a2: float | None) -> float:
    return a1 if a2 is None else a1**eta * a2 ** (1 - eta)


def _ms_radius(problem: SampledConsensusProblem, K: FloatArray, n_grid: int = 21) -> float:
    taus = problem.tau_grid(n_grid)
    mds = [problem.modes(K, t) for t in taus]
    return float(ms_spectral_radius([md.psi1 for md in mds], mds[0].psi2, problem.eta))


def max_certifiable_alpha1(
    builder: SampledHinfSynthesis,
    alpha_2: float | None = None,
    *,
    hi: float | None = None,
    rtol: float = 1e-3,
    max_doublings: int = 12,
    certified: bool = False,
    n_grid: int = 101,
) -> float:
    """Largest ``alpha_1`` (or ``alpha_ms``) at which the builder's LMIs are feasible, by bisection in ``log``.

    The region this traces is where the *dilated* sufficient LMI is feasible -- an inner
    estimate of the certifiable rates, not their boundary (for a fixed gain,
    :func:`~consensus_verify.synthesis.sampled_hinf.refine.max_alpha1_fixed_gain` can go
    further).

    Starts from ``alpha_1 = 1`` (or the largest feasible below if ``alpha = 1``
    is infeasible, down to ``exp(-1)``) and doubles ``log alpha_1`` until
    infeasible.  Returns ``nan`` if even the lower end is infeasible.  Feasibility
    is the solver's (with margin).  With ``certified=True`` the returned rate is
    also backed by a valid :func:`certify` certificate (``n_grid`` delays) of the
    solution there: if the bisection's end point fails it, ``log alpha_1`` is
    reduced by 1 %, 2 %, 4 %, ... (up to 64 %) until one passes (``nan`` if none).
    (ADS mode: the certificate's eq. (16) condition is not required here.)
    """
    T = builder.problem.T
    lo_l = 0.0
    if not builder.feasible(1.0, alpha_2):
        lo_l = -1.0
        if not builder.feasible(math.exp(lo_l), alpha_2):
            return float("nan")
        hi_l = 0.0
    else:
        step = T if hi is None else math.log(check_positive(hi, "hi"))
        hi_l = step
        k = 0
        while builder.feasible(math.exp(hi_l), alpha_2):
            lo_l = hi_l
            hi_l *= 2.0
            k += 1
            if k > max_doublings:
                return math.exp(lo_l)
    while hi_l - lo_l > rtol * max(abs(hi_l), T * 1e-3):
        mid = 0.5 * (lo_l + hi_l)
        if builder.feasible(math.exp(mid), alpha_2):
            lo_l = mid
        else:
            hi_l = mid
    if not certified:
        return math.exp(lo_l)
    for j in range(-1, 7):
        cand = lo_l if j < 0 else lo_l * (1.0 - 0.01 * 2**j) if lo_l > 0 else lo_l * (1.0 + 0.01 * 2**j)
        try:
            sol = builder.solve(math.exp(cand), alpha_2)
        except SynthesisError:
            continue
        cert = builder.certify(sol, n_grid=n_grid)
        if all(c.passed for c in cert.checks):
            return math.exp(cand)
    return float("nan")


def _refined(
    problem: SampledConsensusProblem,
    builder: SampledHinfSynthesis,
    alpha_2: float | None,
    a1_dilated: float,
    mode: Mode,
    iterations: int,
    n_grid: int,
) -> RefinedGain | None:
    """The fixed-gain refinement started from the dilated gain at ``alpha_2`` (``None`` if it fails)."""
    if not np.isfinite(a1_dilated):
        return None
    # the dilated gain slightly inside its boundary (a boundary solve has no margin)
    la = math.log(a1_dilated)
    for back in (0.02, 0.1, 0.3):
        try:
            K0 = builder.solve(math.exp(la - back * max(abs(la), 1e-2)), alpha_2).K
            break
        except SynthesisError:
            continue
    else:
        return None
    try:
        return refine_gain(problem, K0, alpha_2, mode=mode, iterations=iterations, n_grid=n_grid)
    except SynthesisError:
        return None


def _fixed_gain_result(
    problem: SampledConsensusProblem,
    K: FloatArray,
    alpha_1: float,
    alpha_2: float | None,
    mode: Mode,
    n_grid: int,
    search: list[tuple[float, float | None, bool, float]],
    t0: float,
    *,
    cross_check: str | None,
    builder: SampledHinfSynthesis,
) -> SynthesisResult:
    """A :class:`SynthesisResult` from (R.1) for the fixed gain ``K`` at the rates (gamma minimised)."""
    pt = fixed_gain_point(problem, K, alpha_1, alpha_2, mode=mode, n_grid=n_grid,
                          gamma_backoff=builder.gamma_backoff)
    search.append((alpha_1, alpha_2, True, pt.gamma))
    X = np.asarray(np.linalg.inv(pt.P), dtype=float)
    X = 0.5 * (X + X.T)
    xc = None
    if cross_check is not None:  # the dilated problem at these rates, with the second solver
        xc = builder.cross_check(alpha_1, alpha_2, pt.gamma, solver=cross_check)
    return SynthesisResult(
        K=pt.K, P=pt.P, X=X, G=X, gamma=pt.gamma, gamma_min=pt.gamma_min, alpha_1=alpha_1,
        alpha_2=alpha_2, alpha=_rate(problem.eta, alpha_1, alpha_2), epsilon=pt.epsilon, mode=mode,
        m=problem.m, certificate=pt.certificate, solve_reports=[], cross_check=xc, search=search,
        problem=problem, margin=pt.margin, synthesis_time=time.perf_counter() - t0,
        ms_radius=_ms_radius(problem, pt.K), method="fixed-gain",
    )


def synthesize(
    problem: SampledConsensusProblem,
    *,
    alphas: Any = None,
    mode: Mode = "ADS",
    solver: str = "CLARABEL",
    cross_check: str | None = None,
    n_grid: int = 101,
    rate_fraction: float = 0.5,
    alpha2_grid: Sequence[float] | None = None,
    refine: int = 4,
    builder: SampledHinfSynthesis | None = None,
    gain_refinement: int = 2,
    **builder_kw: Any,
) -> SynthesisResult:
    """Search the rates, minimise ``gamma``, certify (Fan et al., Theorems 1/2 as corrected).

    ``alphas``:

    * a pair ``(alpha_1, alpha_2)`` (ADS) or a number ``alpha_ms`` (MS): solve there;
    * a sequence of those: solve each, keep the certified one with the smallest ``gamma``;
    * ``None`` (automatic): for each ``alpha_2`` of ``alpha2_grid`` (default
      ``exp(-sigma T)``, ``sigma in`` :data:`DEFAULT_SIGMAS`) find the largest feasible
      ``alpha_1`` (:func:`max_certifiable_alpha1`), keep the ``alpha_2`` with the
      best rate ``alpha_1^eta alpha_2^(1-eta)`` (refined by ``refine`` golden-section
      steps in ``log alpha_2`` between its grid neighbours), then back off to the ``alpha_1``
      whose log-rate is ``rate_fraction`` of the best (a rate margin buys a
      smaller ``gamma``) and minimise ``gamma`` there.  MS: the same on ``alpha_ms``.

    ``gain_refinement`` (automatic search only; ``-1`` disables it): the dilated LMI is
    sufficient only (its slack structure ``G12 = 0`` can reject a gain that :func:`certify`
    accepts). At the best ``alpha_2`` of the grid (MS: the one rate) the dilated gain is
    taken as a start and :func:`~consensus_verify.synthesis.sampled_hinf.refine.refine_gain`
    maximises ``alpha_1`` over ``P`` for that gain (R.1), alternating ``gain_refinement``
    times with the best gain for that ``P`` (R.2); the refined gain's own best ``alpha_2`` is
    then searched on the same grid (:func:`~consensus_verify.synthesis.sampled_hinf.refine.best_rate_fixed_gain`).
    If that certifies a better rate, the
    result is built from it (``method="fixed-gain"``): the same rate back-off, ``gamma``
    minimised for the fixed gain, certified by :func:`certify`.

    Raises :class:`InfeasibleError` (with the reason) if no candidate is feasible
    and certified -- i.e. *these sufficient LMIs* found no certificate on the rates
    searched, which does not mean that no gain exists -- and ``ValueError`` for bad input
    (before any solve).
    """
    t0 = time.perf_counter()
    if builder is None:
        builder = SampledHinfSynthesis(problem, mode=mode, solver=solver, **builder_kw)
    elif builder.problem is not problem or builder.mode != mode:
        raise ValueError("builder was built for another problem or mode")
    if not 0 < rate_fraction <= 1:
        raise ValueError(f"rate_fraction must lie in (0, 1], got {rate_fraction}")
    eta = problem.eta
    search: list[tuple[float, float | None, bool, float]] = []
    cands: list[tuple[float, float | None]]

    def as_pair(x: Any) -> tuple[float, float | None]:
        if mode == "MS":
            return check_positive(x, "alpha_ms"), None
        if not (isinstance(x, Sequence) and len(x) == 2):
            raise ValueError(f"an ADS rate candidate must be a pair (alpha_1, alpha_2), got {x!r}")
        return check_positive(x[0], "alpha_1"), check_positive(x[1], "alpha_2")

    if alphas is None:
        T = problem.T
        if mode == "MS":
            a_max = max_certifiable_alpha1(builder, None)
            if gain_refinement >= 0 and np.isfinite(a_max):
                rr = _refined(problem, builder, None, a_max, mode, gain_refinement, n_grid)
                if rr is not None and rr.alpha_1 > max(a_max, 1.0):
                    search.append((rr.alpha_1, None, True, float("nan")))
                    return _fixed_gain_result(
                        problem, rr.K, rr.alpha_1**rate_fraction, None, mode, n_grid, search, t0,
                        cross_check=cross_check, builder=builder,
                    )
            if not np.isfinite(a_max) or a_max <= 1:
                raise InfeasibleError(
                    "mean-square synthesis",
                    reason=f"this sufficient LMI certifies no mean-square rate > 1 (max {a_max:.6g}); "
                    "this does not show that no gain exists",
                )
            cands = [(a_max**rate_fraction, None)]
            search.append((a_max, None, True, float("nan")))
        else:
            grid = (
                list(alpha2_grid)
                if alpha2_grid is not None
                else [math.exp(-sg * T) for sg in DEFAULT_SIGMAS]
            )
            evaluated: dict[float, float] = {}

            def rate_at(a2g: float) -> float:
                if a2g not in evaluated:
                    a1m = max_certifiable_alpha1(builder, a2g)
                    ok = bool(np.isfinite(a1m))
                    search.append((a1m, a2g, ok, float("nan")))
                    evaluated[a2g] = _rate(eta, a1m, a2g) if ok else 0.0
                    best_a1[a2g] = a1m
                return evaluated[a2g]

            best_a1: dict[float, float] = {}
            grid = sorted(float(check_positive(g, "alpha_2")) for g in grid)
            rates = [rate_at(g) for g in grid]
            ib = int(np.argmax(rates))
            if refine and len(grid) >= 2:
                # golden-section refinement of log alpha_2 between the neighbours of the best
                lo_g = math.log(grid[max(ib - 1, 0)])
                hi_g = math.log(grid[min(ib + 1, len(grid) - 1)])
                invphi = (math.sqrt(5) - 1) / 2
                c = hi_g - invphi * (hi_g - lo_g)
                d = lo_g + invphi * (hi_g - lo_g)
                for _ in range(refine):
                    if rate_at(math.exp(c)) > rate_at(math.exp(d)):
                        hi_g = d
                    else:
                        lo_g = c
                    c = hi_g - invphi * (hi_g - lo_g)
                    d = lo_g + invphi * (hi_g - lo_g)
            a2b = max(evaluated, key=lambda g: evaluated[g])
            best = (evaluated[a2b], best_a1[a2b], a2b) if evaluated[a2b] > 0 else None
            if gain_refinement >= 0:
                ranked = sorted((g for g in evaluated if evaluated[g] > 0), key=lambda g: -evaluated[g])[:1]
                refined = [_refined(problem, builder, g, best_a1[g], mode, gain_refinement, n_grid)
                           for g in ranked]
                ok_ref = [r for r in refined if r is not None]
                for r in ok_ref:
                    search.append((r.alpha_1, r.alpha_2, True, float("nan")))
                if ok_ref:
                    rb = max(ok_ref, key=lambda r: r.rate)
                    # the refined gain's own best alpha_2 (its optimum need not be the dilated one's)
                    r_k, a1_k, a2_k = best_rate_fixed_gain(problem, rb.K, grid, golden_steps=min(refine, 3), rtol=1e-3)
                    search.append((a1_k, a2_k, r_k > 0, float("nan")))
                    if r_k < rb.rate:
                        r_k, a2_k = rb.rate, rb.alpha_2  # type: ignore[assignment]
                    if r_k > 1 and (best is None or r_k > best[0]):
                        log_a1 = (rate_fraction * math.log(r_k) - (1 - eta) * math.log(a2_k)) / eta
                        return _fixed_gain_result(
                            problem, rb.K, math.exp(log_a1), a2_k, mode, n_grid, search, t0,
                            cross_check=cross_check, builder=builder,
                        )
            if best is None or best[0] <= 1:
                raise InfeasibleError(
                    "sampled H-infinity synthesis",
                    reason="these sufficient LMIs (dilated, and the fixed-gain refinement unless disabled) "
                    "certify no rate pair with alpha_1^eta alpha_2^(1-eta) > 1 on the alpha_2 grid "
                    f"{[round(float(a), 6) for a in grid]} (best dilated {None if best is None else round(best[0], 8)}); "
                    "this does not show that no gain exists",
                )
            r_best, a1m, a2b = best
            log_a1 = (rate_fraction * math.log(r_best) - (1 - eta) * math.log(a2b)) / eta
            cands = [(math.exp(log_a1), a2b)]
    elif mode == "MS" and not isinstance(alphas, Sequence):
        cands = [as_pair(alphas)]
    elif mode == "ADS" and isinstance(alphas, Sequence) and len(alphas) == 2 and not isinstance(alphas[0], Sequence):
        cands = [as_pair(alphas)]
    else:
        cands = [as_pair(x) for x in alphas]
        if not cands:
            raise ValueError("alphas is an empty sequence")

    results: list[tuple[LMISolution, Certificate]] = []
    reasons: list[str] = []
    for a1, a2 in cands:
        rate = _rate(eta, a1, a2)
        if rate <= 1:
            reasons.append(f"({a1:.6g}, {a2}): rate {rate:.6g} <= 1 violates eq. (16)")
            search.append((a1, a2, False, float("nan")))
            continue
        try:
            sol = builder.solve(a1, a2)
        except SynthesisError as exc:
            reasons.append(f"({a1:.6g}, {a2}): {exc}")
            search.append((a1, a2, False, float("nan")))
            continue
        cert = builder.certify(sol, n_grid=n_grid)
        search.append((a1, a2, True, sol.gamma))
        if cert.valid:
            results.append((sol, cert))
        else:
            reasons.append(f"({a1:.6g}, {a2}): solver point failed the certificate: {cert.failures()[:3]}")
    if not results:
        raise InfeasibleError("sampled H-infinity synthesis", reason="; ".join(reasons) or "no candidates")
    sol, cert = min(results, key=lambda sc: sc[0].gamma)
    xc = None
    if cross_check is not None:
        xc = builder.cross_check(sol.alpha_1, sol.alpha_2, sol.gamma, solver=cross_check)
    return SynthesisResult(
        K=sol.K, P=sol.P, X=sol.X, G=sol.G, gamma=sol.gamma, gamma_min=sol.gamma_min,
        alpha_1=sol.alpha_1, alpha_2=sol.alpha_2, alpha=_rate(eta, sol.alpha_1, sol.alpha_2),
        epsilon=sol.epsilon, mode=mode, m=problem.m, certificate=cert, solve_reports=sol.reports,
        cross_check=xc, search=search, problem=problem, margin=sol.margin,
        synthesis_time=time.perf_counter() - t0, ms_radius=_ms_radius(problem, sol.K),
    )


def synthesize_case_a(
    A: ArrayLike,
    B: ArrayLike,
    C: ArrayLike,
    G: ArrayLike,
    lam: float,
    T: float,
    tau_range: Sequence[float],
    eta: float,
    *,
    form: str = "centred",
    form_options: dict[str, Any] | None = None,
    alphas: Any = None,
    mode: Mode = "ADS",
    **kw: Any,
) -> SynthesisResult:
    """Case A (short delay ``0 <= tau <= T``): certified gain (Fan et al., Theorem 1 corrected).

    See :func:`synthesize` for ``alphas``, ``mode`` and the other options.
    ``ValueError`` if ``tau_range`` is not inside ``[0, T]``, ``eta`` not in
    ``(0, 1)``, matrices mis-shaped/non-finite, or the plant not stabilisable.
    """
    prob = SampledConsensusProblem.create(
        A, B, C, G, lam, T, tau_range, eta, form=form, case="A", form_options=form_options
    )
    return synthesize(prob, alphas=alphas, mode=mode, **kw)


def synthesize_case_b(
    A: ArrayLike,
    B: ArrayLike,
    C: ArrayLike,
    G: ArrayLike,
    lam: float,
    T: float,
    tau_range: Sequence[float],
    eta: float,
    *,
    form: str = "centred",
    form_options: dict[str, Any] | None = None,
    alphas: Any = None,
    mode: Mode = "ADS",
    **kw: Any,
) -> SynthesisResult:
    """Case B (long delay ``(m-1)T < tau < mT``, ``m >= 2``): certified gain (Fan et al., Theorem 2 corrected)."""
    prob = SampledConsensusProblem.create(
        A, B, C, G, lam, T, tau_range, eta, form=form, case="B", form_options=form_options
    )
    return synthesize(prob, alphas=alphas, mode=mode, **kw)
