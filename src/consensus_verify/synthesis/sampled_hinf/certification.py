"""The solver-free certificate of a given ``(K, P)`` (Fan et al., Theorems 1/2 corrected): :func:`certify`."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import scipy.linalg
import scipy.optimize
from numpy.typing import ArrayLike

from ..._validation import (
    FloatArray,
    as_matrix,
    as_square_matrix,
    check_positive,
)
from ...certificate import (
    DEFAULT_MARGIN,
    Certificate,
    check_definite,
)
from ...verified.sampled import sampled_certificate_verifier
from .inequalities import _sym, ms_pform_inequality, petersen_pform, pform_inequality
from .problem import Mode, SampledConsensusProblem, input_normalisation


def _best_epsilon(build: Any) -> tuple[float, FloatArray]:
    """Minimise ``lambda_max(build(eps))`` over ``eps > 0`` (convex in ``eps``); no SDP solver."""

    def f(le: float) -> float:
        return float(np.linalg.eigvalsh(build(math.exp(le)))[-1])

    res = scipy.optimize.minimize_scalar(f, bounds=(-40.0, 40.0), method="bounded", options={"xatol": 1e-6})
    eps = math.exp(float(res.x))
    return eps, build(eps)


def certify(
    problem: SampledConsensusProblem,
    K: ArrayLike,
    P: ArrayLike,
    gamma: float,
    alpha_1: float,
    alpha_2: float | None = None,
    *,
    mode: Mode = "ADS",
    supply_scale: float | None = None,
    n_grid: int = 101,
    epsilon: float | None = None,
    tol: float = DEFAULT_MARGIN,
) -> Certificate:
    """Solver-free certificate of a gain ``K`` with Lyapunov matrix ``P`` (minimal coordinates).

    Checks (each by eigenvalues, :func:`~consensus_verify.certificate.check_definite`):

    * ``P > 0``;
    * ``mode="ADS"``: (E.1) for ``S1`` at ``n_grid`` fractional delays spanning the
      closed range (ends included) with the TRUE delay dependence
      (:func:`consensus_verify.sampled.discretize_delayed`), (E.1) for ``S2``, and
      ``alpha_1^eta alpha_2^(1-eta) > 1`` (Fan et al., eq. (16), Lemma 2);
      ``mode="MS"``: :func:`ms_pform_inequality` on the grid with ``alpha_1`` the
      mean-square rate, and ``alpha_1 > 1``;
    * Petersen's robust form (:func:`petersen_pform`, ``epsilon`` by a convex
      scalar search, or the given ``epsilon``) so that the inequality holds for
      *every* delay of the range, not only the grid (valid because
      ``||F(tau)|| <= 1``, also recorded as a scalar condition).

    Normalisation of the margins (definiteness is unaffected): the inequalities
    are evaluated in input-normalised coordinates (inputs scaled so that
    ``B_lambda`` has unit columns -- a fixed congruence computed from the plant,
    not from the solver) and divided by ``T ||P||_2``, because ``V`` changes by
    ``O(T ||P||)`` per sample.  Round-off in assembling ``Psi^T P Psi - a P`` is
    about ``10 eps ||Psi||^2 ||P|| ~ 1e-15 ||P||``, i.e. ``<= 1e-9`` of ``T ||P||``
    for any ``T >= 1e-6``: far below the default ``tol = 1e-7``.

    ``P`` is the Lyapunov matrix of the supply-scaled inequality (``supply_scale``,
    default ``T``).  Works for any given gain (e.g. a perturbed one, which may fail).
    """
    n, p = problem.n_states, problem.n_inputs
    Km = as_matrix(K, "K", rows=p, cols=n)
    dim = n + problem.m * p
    Pm = as_square_matrix(P, "P", size=dim)
    g = check_positive(gamma, "gamma")
    a1 = check_positive(alpha_1, "alpha_1")
    s = problem.T if supply_scale is None else check_positive(supply_scale, "supply_scale")
    if mode not in ("ADS", "MS"):
        raise ValueError(f"mode must be 'ADS' or 'MS', got {mode!r}")
    a2 = 1.0
    if mode == "ADS":
        if alpha_2 is None:
            raise ValueError("alpha_2 is required for mode='ADS'")
        a2 = check_positive(alpha_2, "alpha_2")
    elif alpha_2 is not None:
        raise ValueError("mode='MS' has one rate (alpha_1 = alpha_ms); pass alpha_2=None")
    su, Wc = input_normalisation(problem)
    Wi = np.diag(1.0 / np.diag(Wc))
    cert = Certificate()
    Ph = _sym(Wi.T @ _sym(Pm) @ Wi)
    pnorm = float(np.linalg.norm(Ph, 2))
    cert.add(check_definite(Ph / pnorm, "P > 0", sense="pos", tol=tol))
    scale = pnorm * problem.T
    Pn = Ph / scale
    sn = s / scale  # dividing the whole inequality by `scale`
    eta = problem.eta
    taus = problem.tau_grid(n_grid)
    modes = [problem.modes(Km, t) for t in taus]
    Gt, Ct = modes[0].Gtil, modes[0].Ctil
    assert Gt is not None and Ct is not None
    Gt, Ct = Wc @ Gt, Ct @ Wi

    def hat(M: FloatArray) -> FloatArray:
        return np.asarray(Wc @ M @ Wi, dtype=float)

    if mode == "ADS":
        for t, md in zip(taus, modes, strict=True):
            cert.add(
                check_definite(
                    pform_inequality(hat(md.psi1), Gt, Ct, Pn, a1**-2, g, sn),
                    f"S1 dissipation (E.1), tau'={t:.6g}",
                    tol=tol,
                )
            )
        cert.add(
            check_definite(
                pform_inequality(hat(modes[0].psi2), Gt, Ct, Pn, a2**-2, g, sn),
                "S2 dissipation (E.1)",
                tol=tol,
            )
        )
    else:
        for t, md in zip(taus, modes, strict=True):
            cert.add(
                check_definite(
                    ms_pform_inequality(hat(md.psi1), hat(md.psi2), eta, Gt, Ct, Pn, a1**-2, g, sn),
                    f"mean-square dissipation, tau'={t:.6g}",
                    tol=tol,
                )
            )
    # Petersen: every delay of the range (the loop in the same normalised coordinates)
    ucl = problem.uncertain_loop(su)
    Kh = su[:, None] * Km
    nF = ucl.unc.max_F_norm(taus)
    cert.add_scalar("max ||F(tau)|| on the grid", nF, 1.0 + 1e-9, greater=False)
    nom = ucl.psi1_nominal(Kh)
    Eb = ucl.Ebar_of(Kh)
    psi2 = ucl.psi2(Kh) if mode == "MS" else None

    def build(eps: float) -> FloatArray:
        return petersen_pform(
            nom, ucl.Dbar, Eb, Gt, Ct, Pn, a1**-2, g, sn, eps,
            psi2=psi2, eta=eta if mode == "MS" else None,
        )

    if epsilon is None:
        eps_best, Mrob = _best_epsilon(build)
    else:
        eps_best = check_positive(epsilon, "epsilon")
        Mrob = build(eps_best)
    cert.add(
        check_definite(
            Mrob,
            f"{'S1' if mode == 'ADS' else 'mean-square'} robust over all F^T F <= I "
            f"(Petersen, eps={eps_best:.3g})",
            tol=tol,
        )
    )
    if mode == "ADS":
        rate = a1**eta * a2 ** (1 - eta)
        cert.add_scalar("alpha_1^eta alpha_2^(1-eta) (eq. (16))", rate, 1.0)
    else:
        cert.add_scalar("mean-square rate alpha_ms", a1, 1.0)
    # rigorous margins on demand (cert.verify(), cert.proved, cert.as_record()): issue 13
    cert.set_verifier(
        sampled_certificate_verifier(
            problem, Km, Pm, g, a1, a2 if mode == "ADS" else None, mode=mode, supply_scale=s,
            taus=taus, epsilon=eps_best, input_scale=su, Wc=Wc, pnorm=pnorm, scale=scale, ucl=ucl,
        )
    )
    return cert
