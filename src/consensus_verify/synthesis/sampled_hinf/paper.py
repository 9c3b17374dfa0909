"""The paper's own Theorem 1 structure (17R)/(18R) solved, and the Gap-2 obstruction (Fan et al.)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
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
    Certificate,
    InfeasibleError,
    SolveReport,
    SynthesisError,
    check_definite,
    solve_checked,
)
from ...closed_loop import (
    case_a_modes,
)
from ...sampled import discretize_delayed
from ...uncertainty import delay_uncertainty
from .inequalities import _sym, pform_inequality
from .problem import DEFAULT_SOLVER_MARGIN, SampledConsensusProblem
from .search import _rate


@dataclass
class PaperTheoremResult:
    """Outcome of the paper's Theorem 1 structure ((17R)/(18R)) at one rate pair.

    ``status``: the solver status of the plain feasibility problem (as the paper
    would run it); ``max_margin``: the largest ``t`` with ``-(17R) >= t I`` and
    ``-(18R) >= t I`` (``<= 0`` means infeasible; from a separate always-feasible
    solve, ``nan`` if that failed); ``K``, ``X`` if the feasibility solve was
    ``optimal``; ``certificate`` the P-form check of that point in the paper's
    coordinates (``None`` otherwise); ``rate = alpha_1^eta alpha_2^(1-eta)``.
    """

    alpha_1: float
    alpha_2: float
    rate: float
    status: str
    max_margin: float
    K: FloatArray | None
    X: FloatArray | None
    certificate: Certificate | None
    reports: list[SolveReport]

    @property
    def feasible(self) -> bool:
        return self.status == "optimal" and self.certificate is not None and self.certificate.valid


def paper_theorem_lmi(
    problem: SampledConsensusProblem,
    alpha_1: float,
    alpha_2: float,
    *,
    gamma: float | None = None,
    supply_scale: float | None = None,
    solver: str = "CLARABEL",
    margin: float = DEFAULT_SOLVER_MARGIN,
) -> PaperTheoremResult:
    """Solve Fan et al.'s Theorem 1 structure as reconstructed ((17R)/(18R), ``reproductions/fan/derivations.md``); case A only.

    Coordinates ``[z; zbar]``, ``Xtil = diag(X, X)``, ``Y = K X``::

        Psi1bar Xtil = [[A_d X + B0bar Y, B1bar Y], [X, 0]],  Hhat = [D; 0],  Nhat = [E Y, -E Y]
        (17R) [[-a1 Xtil, 0, (Psi1bar Xtil)^T, sqrt(s) Xtil Ct^T, Nhat^T], [0, -s g2 I, Gt^T, 0, 0],
               [Psi1bar Xtil, Gt, -Xtil + eps Hhat Hhat^T, 0, 0], [sqrt(s) Ct Xtil, 0, 0, -I, 0],
               [Nhat, 0, 0, 0, -eps I]] < 0
        (18R) the same without eps, with Psi2 Xtil = [[A_d X, B_T Y], [0, X]].

    Strictness is ``<= -margin I`` (T-scaled as in :class:`SampledHinfSynthesis`).
    ``gamma=None`` leaves ``gamma^2`` free.  By :func:`paper_structure_obstruction`
    the LMIs are infeasible whenever ``alpha_1 >= 1`` or ``alpha_2 >= 1``, hence for
    every pair satisfying eq. (16).
    """
    import cvxpy as cp

    if problem.m != 1:
        raise ValueError("the paper's Theorem 1 structure is for case A (m = 1)")
    a1v = check_positive(alpha_1, "alpha_1")
    a2v = check_positive(alpha_2, "alpha_2")
    s = problem.T if supply_scale is None else check_positive(supply_scale, "supply_scale")
    n, p = problem.n_states, problem.n_inputs
    unc = delay_uncertainty(
        problem.A, problem.B_lambda, problem.T, problem.frac_range, form=problem.form,  # type: ignore[arg-type]
        **problem.form_options,
    )
    d0 = discretize_delayed(problem.A, problem.B_lambda, problem.T, 0.0, problem.G)
    Ad, BT, Gd = d0.Ad, d0.BT, d0.Gd
    assert Gd is not None
    Cm = problem.C
    q, ny, r = Gd.shape[1], Cm.shape[0], unc.E.shape[0]
    N = 2 * n
    Gt = np.vstack([Gd, np.zeros((n, q))])
    Ct = np.hstack([Cm, np.zeros((ny, n))])
    Hh = np.vstack([unc.D, np.zeros((n, unc.D.shape[1]))])
    rs = math.sqrt(s)
    Z = np.zeros

    def build(t_or_mu: Any, g2: Any) -> tuple[list[Any], dict[str, Any]]:
        X = cp.Variable((n, n), symmetric=True)
        Y = cp.Variable((p, n))
        eps = cp.Variable(nonneg=True)
        Xt = cp.bmat([[X, Z((n, n))], [Z((n, n)), X]])
        P1X = cp.bmat([[Ad @ X + unc.B0bar @ Y, unc.B1bar @ Y], [X, Z((n, n))]])
        P2X = cp.bmat([[Ad @ X, BT @ Y], [Z((n, n)), X]])
        Nh = cp.hstack([unc.E @ Y, -unc.E @ Y])
        M17 = cp.bmat(
            [
                [-(a1v**-2) * Xt, Z((N, q)), P1X.T, rs * Xt @ Ct.T, Nh.T],
                [Z((q, N)), -s * g2 * np.eye(q), Gt.T, Z((q, ny)), Z((q, r))],
                [P1X, Gt, -Xt + eps * (Hh @ Hh.T), Z((N, ny)), Z((N, r))],
                [rs * Ct @ Xt, Z((ny, q)), Z((ny, N)), -np.eye(ny), Z((ny, r))],
                [Nh, Z((r, q)), Z((r, N)), Z((r, ny)), -eps * np.eye(r)],
            ]
        )
        M18 = cp.bmat(
            [
                [-(a2v**-2) * Xt, Z((N, q)), P2X.T, rs * Xt @ Ct.T],
                [Z((q, N)), -s * g2 * np.eye(q), Gt.T, Z((q, ny))],
                [P2X, Gt, -Xt, Z((N, ny))],
                [rs * Ct @ Xt, Z((ny, q)), Z((ny, N)), -np.eye(ny)],
            ]
        )
        out = []
        for M in (M17, M18):
            dimM = M.shape[0]
            W = np.eye(dimM)
            W[:N, :] = 0.0
            W[:N, :N] = np.eye(N) / math.sqrt(problem.T)
            W[:N, N + q : 2 * N + q] = -np.eye(N) / math.sqrt(problem.T)
            Ms = W @ M @ W.T
            out.append(0.5 * (Ms + Ms.T))
        cons = [-M >> t_or_mu * np.eye(M.shape[0]) for M in out]
        return cons, dict(X=X, Y=Y, eps=eps)

    reports: list[SolveReport] = []
    g2v: Any = cp.Variable(nonneg=True) if gamma is None else check_positive(gamma, "gamma") ** 2
    cons, vars1 = build(margin, g2v)
    feas = cp.Problem(cp.Minimize(0), cons)
    status = "solver_error"
    K = Xv = None
    cert = None
    try:
        reports.append(solve_checked(feas, solver=solver, what="paper (17R)/(18R)"))
        status = "optimal"
    except InfeasibleError:
        status = str(feas.status)
    except SynthesisError as exc:
        status = str(feas.status) if feas.status is not None else f"solver_error: {exc}"
    if status == "optimal":
        Xv = np.asarray(vars1["X"].value, dtype=float)
        K = np.asarray(vars1["Y"].value, dtype=float) @ np.linalg.inv(Xv)
        P = np.linalg.inv(_sym(Xv))
        Pt = scipy.linalg.block_diag(P, P)
        cert = Certificate()
        gam = math.sqrt(float(g2v.value)) if gamma is None else float(gamma)
        for tt in problem.tau_grid(21):
            md = case_a_modes(problem.discretization(tt), K, problem.C, coords="paper")
            assert md.Gtil is not None and md.Ctil is not None
            Gp, Cp = md.Gtil, md.Ctil
            cert.add(check_definite(pform_inequality(md.psi1, Gp, Cp, Pt, a1v**-2, gam, s),
                                    f"paper S1 (E.1) tau'={tt:.4g}"))
        cert.add(check_definite(pform_inequality(md.psi2, Gp, Cp, Pt, a2v**-2, gam, s),
                                "paper S2 (E.1)"))
        cert.add_scalar("alpha_1^eta alpha_2^(1-eta)", _rate(problem.eta, a1v, a2v), 1.0)
    # quantitative: maximum margin (always feasible)
    tvar = cp.Variable()
    cons2, _ = build(tvar, cp.Variable(nonneg=True) if gamma is None else g2v)
    mm = cp.Problem(cp.Maximize(tvar), cons2 + [tvar <= 1.0])
    try:
        reports.append(solve_checked(mm, solver=solver, what="paper (17R)/(18R) max margin"))
        max_margin = float(np.asarray(tvar.value))
    except SynthesisError:
        max_margin = float("nan")
    return PaperTheoremResult(
        alpha_1=a1v, alpha_2=a2v, rate=_rate(problem.eta, a1v, a2v), status=status,
        max_margin=max_margin, K=K, X=Xv, certificate=cert, reports=reports,
    )


@dataclass
class PaperTheorem2Result:
    """Outcome of the paper's Theorem 2 structure at one rate pair (case B, minimal coordinates).

    ``status``: the solver status of the plain problem (``gamma^2`` minimised); ``max_margin``:
    the largest ``t`` with ``-(26R) >= t I`` and ``-(27R) >= t I`` (``<= 0``: infeasible);
    ``Kbar``, ``P`` if the solve was ``optimal``; ``certificate`` the P-form (E.1) check of
    that point on a delay grid; ``past_input_ratio = ||[K_u, K_h]|| / ||K_z||`` (how far
    the free reading strays from the protocol's gain ``[K, 0]``).
    """

    alpha_1: float
    alpha_2: float
    structured: bool
    status: str
    max_margin: float
    gamma: float | None
    Kbar: FloatArray | None
    P: FloatArray | None
    certificate: Certificate | None  # P-form (E.1) of the returned (Kbar, P) on a delay grid
    past_input_ratio: float | None  # ||[K_u, K_h]|| / ||K_z||


def paper_theorem2_lmi(
    problem: SampledConsensusProblem,
    alpha_1: float,
    alpha_2: float,
    *,
    structured: bool,
    margin: float = 1e-6,
    n_grid: int = 21,
) -> PaperTheorem2Result:
    """Fan et al., Theorem 2 (eqs. (25)-(27)) as far as it is readable, for case B.

    Minimal coordinates ``zeta = [z; u(k-1); h]`` (for loss-free sequences the paper's
    ``[z; u(k-1); u(k-2)]``); ``Psi_1(F) = H1 + B1 Kbar + Dbar F Ebar``,
    ``Psi_2 = H2 + B2 Kbar`` (library :class:`~consensus_verify.closed_loop.UncertainClosedLoop`,
    register update in both events), ``X = P^{-1}``, ``Y = Kbar X``::

        (26R) [[-a1 X, 0, (H1 X + B1 Y)^T, sqrt(s) X Ct^T, (Ebar X)^T], [0, -s g2 I, Gt^T, 0, 0],
               [H1 X + B1 Y, Gt, -X + eps Dbar Dbar^T, 0, 0], [sqrt(s) Ct X, 0, 0, -I, 0],
               [Ebar X, 0, 0, 0, -eps I]] <= -margin I
        (27R) the same without eps, with H2 X + B2 Y

    (``a_s = alpha_s^-2``, ``s = T``, T-scaled rows as in :func:`paper_theorem_lmi`).
    ``gamma^2`` is free (minimised).  The case-B twin of :func:`paper_theorem_lmi`.
    """
    import cvxpy as cp

    if problem.m < 2:
        raise ValueError("Theorem 2 concerns case B (m >= 2)")
    ucl = problem.uncertain_loop()
    Gt, Ct = ucl.Gtil, ucl.Ctil
    assert Gt is not None and Ct is not None
    N, n, p = ucl.dim, problem.n_states, problem.n_inputs
    q, ny, r = Gt.shape[1], Ct.shape[0], ucl.Ebar.shape[0]
    s = problem.T
    rs = math.sqrt(s)
    a1, a2 = alpha_1**-2, alpha_2**-2
    Z = np.zeros

    def build(t_or_mu: Any) -> tuple[list[Any], dict[str, Any]]:
        if structured:
            X11 = cp.Variable((n, n), symmetric=True)
            X22 = cp.Variable((N - n, N - n), symmetric=True)
            X = cp.bmat([[X11, Z((n, N - n))], [Z((N - n, n)), X22]])
            Y1 = cp.Variable((p, n))
            Y = cp.hstack([Y1, Z((p, N - n))])
        else:
            X = cp.Variable((N, N), symmetric=True)
            Y = cp.Variable((p, N))  # type: ignore[assignment]
        eps = cp.Variable(nonneg=True)
        g2 = cp.Variable(nonneg=True)
        P1 = ucl.H1 @ X + ucl.B1bar @ Y
        P2 = ucl.H2 @ X + ucl.B2bar @ Y
        NE = ucl.Ebar @ X
        M26 = cp.bmat([
            [-a1 * X, Z((N, q)), P1.T, rs * X @ Ct.T, NE.T],
            [Z((q, N)), -s * g2 * np.eye(q), Gt.T, Z((q, ny)), Z((q, r))],
            [P1, Gt, -X + eps * (ucl.Dbar @ ucl.Dbar.T), Z((N, ny)), Z((N, r))],
            [rs * Ct @ X, Z((ny, q)), Z((ny, N)), -np.eye(ny), Z((ny, r))],
            [NE, Z((r, q)), Z((r, N)), Z((r, ny)), -eps * np.eye(r)],
        ])
        M27 = cp.bmat([
            [-a2 * X, Z((N, q)), P2.T, rs * X @ Ct.T],
            [Z((q, N)), -s * g2 * np.eye(q), Gt.T, Z((q, ny))],
            [P2, Gt, -X, Z((N, ny))],
            [rs * Ct @ X, Z((ny, q)), Z((ny, N)), -np.eye(ny)],
        ])
        cons = []
        for M in (M26, M27):
            dim = M.shape[0]
            W = np.eye(dim)
            W[:N, :] = 0.0
            W[:N, :N] = np.eye(N) / math.sqrt(problem.T)
            W[:N, N + q : 2 * N + q] = -np.eye(N) / math.sqrt(problem.T)
            Ms = W @ M @ W.T
            cons.append(-0.5 * (Ms + Ms.T) >> t_or_mu * np.eye(dim))
        return cons, dict(X=X, Y=Y, g2=g2)

    cons, v = build(margin)
    prob = cp.Problem(cp.Minimize(v["g2"]), cons)
    status = "solver_error"
    Kbar = Pm = None
    gamma = None
    cert = None
    ratio = None
    try:
        solve_checked(prob, what="paper Theorem 2 structure")
        status = "optimal"
    except InfeasibleError:
        status = str(prob.status)
    except SynthesisError as exc:
        status = str(prob.status) if prob.status is not None else f"solver error ({exc})"
    if status == "optimal":
        Xv = np.asarray(v["X"].value, dtype=float)
        Xv = 0.5 * (Xv + Xv.T)
        Kbar = np.asarray(v["Y"].value, dtype=float) @ np.linalg.inv(Xv)
        Pm = np.linalg.inv(Xv)
        Pm = 0.5 * (Pm + Pm.T)
        gamma = math.sqrt(max(float(v["g2"].value), 0.0)) * 1.05
        cert = Certificate()
        taus = problem.tau_grid(n_grid)
        pn = float(np.linalg.norm(Pm, 2))
        for t in taus:
            psi1 = ucl.H1 + ucl.B1bar @ Kbar + ucl.Dbar @ ucl.unc.F(float(t)) @ ucl.Ebar
            M = pform_inequality(psi1, Gt, Ct, Pm / pn, a1, gamma, s / pn)
            cert.add(check_definite(M / problem.T, f"S1 (E.1) tau'={t:.4g}"))
        psi2 = ucl.H2 + ucl.B2bar @ Kbar
        M = pform_inequality(psi2, Gt, Ct, Pm / pn, a2, gamma, s / pn)
        cert.add(check_definite(M / problem.T, "S2 (E.1)"))
        cert.add_scalar("alpha_1^eta alpha_2^(1-eta)", alpha_1**problem.eta * alpha_2 ** (1 - problem.eta), 1.0)
        Kz = Kbar[:, :n]
        ratio = float(np.linalg.norm(Kbar[:, n:], 2)) / max(float(np.linalg.norm(Kz, 2)), 1e-300)
    tvar = cp.Variable()
    cons2, _ = build(tvar)
    mm = cp.Problem(cp.Maximize(tvar), cons2 + [tvar <= 1.0])
    try:
        solve_checked(mm, what="paper Theorem 2 structure (max margin)")
        max_margin = float(np.asarray(tvar.value))
    except SynthesisError:
        max_margin = float("nan")
    return PaperTheorem2Result(alpha_1, alpha_2, structured, status, max_margin, gamma, Kbar, Pm, cert, ratio)


@dataclass
class ObstructionResult:
    """Gap 2 of the paper's structure, evaluated for one ``P = Q`` and gain ``K`` (``reproductions/fan/derivations.md``, "Theorem 1 as printed is infeasible").

    For ``Ptil = diag(P, P)`` in the coordinates ``[z; zbar]``:

    * ``S1`` (second block row ``[I, 0]``): for ``zeta = [z; 0]``,
      ``V(Psi1 zeta) = |Psi11 z|_P^2 + |z|_P^2 >= V(zeta)``; ``ratio_1`` is
      ``V(Psi1 w1)/V(w1)`` at the witness ``w1`` (the maximiser), and
      ``min_ratio_1 = 1 + lambda_min(P^-1 Psi11^T P Psi11) >= 1`` holds for every ``z``;
    * ``S2``: for ``zeta = [0; zbar]``, ``V(Psi2 zeta) = |B_T K zbar|_P^2 + |zbar|_P^2 >= V(zeta)``;
      ``ratio_2`` at the witness ``w2``; if ``K`` has a null space, ``w2_null =
      [0; zbar]`` with ``K zbar = 0`` is a fixed point of ``Psi2`` (ratio 1 for
      *every* Lyapunov matrix);
    * ``alpha_s <= ratio_s^(-1/2) <= 1``, so ``rate_bound = alpha1_bound^eta
      alpha2_bound^(1-eta) <= 1``: eq. (16) fails.  ``best_alphas`` are the largest
      ``alpha_s`` with ``Psi_s^T Ptil Psi_s <= alpha_s^-2 Ptil`` (over the delays
      given), also ``<= 1``.
    """

    witness_1: FloatArray
    ratio_1: float
    min_ratio_1: float
    witness_2: FloatArray
    ratio_2: float
    witness_2_null: FloatArray | None
    ratio_2_null: float | None
    alpha1_bound: float
    alpha2_bound: float
    rate_bound: float
    best_alphas: tuple[float, float]
    holds: bool


def _gen_max(M: FloatArray, P: FloatArray) -> tuple[float, FloatArray]:
    w, V = scipy.linalg.eigh(_sym(M), _sym(P))
    return float(w[-1]), np.asarray(V[:, -1], dtype=float)


def paper_structure_obstruction(
    P: ArrayLike,
    K: ArrayLike,
    problem: SampledConsensusProblem,
    *,
    taus: Sequence[float] | None = None,
) -> ObstructionResult:
    """Gap 2 as a checkable statement: with ``P = Q`` the paper's conditions force ``alpha_s <= 1``.

    ``P`` (n x n, SPD) is the common Lyapunov block, ``K`` any gain.  The S1
    witness is evaluated at every delay of ``taus`` (default: the ends and the
    midpoint of the fractional range) and the worst (largest) ratio is kept.  See
    :class:`ObstructionResult` for what is returned; ``holds`` is
    ``rate_bound <= 1`` (computed, not assumed).
    """
    n, p = problem.n_states, problem.n_inputs
    Pm = as_square_matrix(P, "P", size=n)
    Km = as_matrix(K, "K", rows=p, cols=n)
    if np.linalg.eigvalsh(_sym(Pm))[0] <= 0:
        raise ValueError("P must be symmetric positive definite")
    if problem.m != 1:
        raise ValueError("the paper-structure obstruction concerns case A (eqs. (10), (11))")
    lo, hi = problem.frac_range
    tl = [lo, 0.5 * (lo + hi), hi] if taus is None else [float(t) for t in taus]
    Pt = scipy.linalg.block_diag(Pm, Pm)
    best1 = (-np.inf, np.zeros(2 * n), 0.0)
    best_a1 = np.inf
    for t in tl:
        md = case_a_modes(problem.discretization(t), Km, coords="paper")
        P11 = md.psi1[:n, :n]
        lam_max, z = _gen_max(P11.T @ Pm @ P11 + Pm, Pm)
        wmin = float(scipy.linalg.eigh(_sym(P11.T @ Pm @ P11), _sym(Pm), eigvals_only=True)[0])
        w1 = np.concatenate([z, np.zeros(n)])
        V0 = float(w1 @ Pt @ w1)
        r1 = float((md.psi1 @ w1) @ Pt @ (md.psi1 @ w1)) / V0
        if r1 > best1[0]:
            best1 = (r1, w1, 1.0 + wmin)
        lm, _ = _gen_max(md.psi1.T @ Pt @ md.psi1, Pt)
        best_a1 = min(best_a1, lm**-0.5)
        del lam_max
    psi2 = md.psi2
    BTK = psi2[:n, n:]
    _, zb = _gen_max(BTK.T @ Pm @ BTK + Pm, Pm)
    w2 = np.concatenate([np.zeros(n), zb])
    r2 = float((psi2 @ w2) @ Pt @ (psi2 @ w2)) / float(w2 @ Pt @ w2)
    ns = scipy.linalg.null_space(Km)
    w2n = r2n = None
    if ns.shape[1] > 0:
        w2n = np.concatenate([np.zeros(n), ns[:, 0]])
        r2n = float((psi2 @ w2n) @ Pt @ (psi2 @ w2n)) / float(w2n @ Pt @ w2n)
    lm2, _ = _gen_max(psi2.T @ Pt @ psi2, Pt)
    a1b = best1[0] ** -0.5
    a2b = r2**-0.5
    rb = _rate(problem.eta, a1b, a2b)
    return ObstructionResult(
        witness_1=best1[1], ratio_1=best1[0], min_ratio_1=best1[2], witness_2=w2, ratio_2=r2,
        witness_2_null=w2n, ratio_2_null=r2n, alpha1_bound=a1b, alpha2_bound=a2b, rate_bound=rb,
        best_alphas=(float(best_a1), float(lm2**-0.5)), holds=bool(rb <= 1.0),
    )
