"""Certified sampled-data H-infinity consensus gains under random delay and packet loss (Fan et al.).

One consensus error subsystem (eigenvalue ``lambda`` of the reduced Laplacian,
:mod:`consensus_verify.closed_loop`) switches between the received event ``S1``
(rate ``eta``) and the lost event ``S2``.  Fan et al. ask for a quadratic
``V(zeta) = zeta^T P zeta`` and rates ``alpha_1, alpha_2`` with

.. math::

    \\Phi_s = [\\Psi_s, \\tilde G]^T P [\\Psi_s, \\tilde G]
    - \\operatorname{diag}(\\alpha_s^{-2} P - s\\,\\tilde C^T \\tilde C,\\; s\\gamma^2 I) < 0
    \\quad (s = 1 \\text{ for every admissible delay}),   \\qquad (E.1)

and :math:`\\alpha_1^{\\eta}\\alpha_2^{1-\\eta} > 1` (eq. (16), Lemma 2 of
Hassibi-Boyd-How).  ``s`` is the *supply scale* (default ``T``): multiplying the
supply rate ``|y|^2 - gamma^2 |w|^2`` by ``T`` is the same condition with ``P``
divided by ``T`` (same ``gamma``) and keeps ``P`` of order one.

What is here
------------
* :func:`paper_theorem_lmi`: the paper's Theorem 1 structure as reconstructed
  (``fan_reconstruction.md`` E1, (17R)/(18R): coordinates ``[z; zbar]``, one
  Lyapunov block ``X`` for both, ``Xtil = diag(X, X)``, ``Y = K X``), solved.
* :func:`paper_structure_obstruction`: Gap 2 as a checkable statement -- for
  *any* ``P = Q`` the received event forces ``alpha_1 <= 1`` and the lost event
  ``alpha_2 <= 1``, so (16) fails; returns the witness vectors and the computed
  ``V`` ratios.
* :class:`SampledHinfSynthesis`: the sound synthesis (E1 T1R for case A, E2 T2R
  for case B): full Lyapunov matrix ``X = P^{-1}``, slack
  ``G = [[G11, 0], [G21, G22]]``, ``L = K G11``, Petersen's lemma (Fan et al.,
  Lemma 1) with a multiplier ``epsilon`` for the delay uncertainty ``F(tau)``,
  ``gamma^2`` minimised as a variable, the rates as cvxpy ``Parameter`` s (the
  problems are built once, :meth:`SampledHinfSynthesis.solve` re-solves).
  ``mode="MS"`` is the mean-square variant.
* :func:`certify`: the solver-free certificate of ANY given ``(K, P)``.
* :func:`synthesize_case_a`, :func:`synthesize_case_b`: search the rates, minimise
  ``gamma``, certify; :func:`max_certifiable_alpha1`.

Numerics (exact transformations only)
-------------------------------------
* **T-scaling.**  In the Schur form the ``zeta`` and ``zeta'`` rows are nearly
  equal (``Psi ~ I + O(T)``, ``alpha ~ 1 + O(T)``), which makes the LMI nearly
  singular.  The congruence ``row_zeta <- (row_zeta - row_zeta') / sqrt(T)`` (for
  the MS form with the weights ``sqrt(eta), sqrt(1-eta)``) removes that; it does
  not change the feasible set.  This is what made Clarabel reliable near the
  boundary (notes J; measured in the tests' regressions).
* **Input scaling.**  The inputs are rescaled so that ``B_lambda`` has unit
  columns (``u = S_u^{-1} u_hat``); ``K``, ``P``, ``X``, ``G`` are mapped back.
* **Margins.**  Strict LMIs are imposed as ``M >= mu I`` in the scaled form; the
  returned solution comes from a *maximum-margin* re-solve at
  ``gamma = gamma_backoff * gamma_min`` (never the boundary point of the
  minimisation), and is then certified by :func:`certify` in the original
  coordinates with the true delay dependence.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import scipy.linalg
import scipy.optimize
from numpy.typing import ArrayLike

from .._validation import (
    FloatArray,
    as_matrix,
    as_square_matrix,
    check_finite_scalar,
    check_positive,
    check_probability,
)
from ..ads import ms_spectral_radius
from ..certificate import (
    DEFAULT_MARGIN,
    Certificate,
    InfeasibleError,
    SolveReport,
    SynthesisError,
    check_definite,
    solve_checked,
)
from ..closed_loop import (
    AugmentedModes,
    UncertainClosedLoop,
    case_a_modes,
    closed_loop_modes,
    delay_case_of_range,
    subsystem_input_matrix,
    uncertain_closed_loop,
)
from ..sampled import DelayedDiscretization, discretize_delayed
from ..uncertainty import delay_uncertainty

__all__ = [
    "SampledConsensusProblem",
    "LMISolution",
    "SynthesisResult",
    "PaperTheoremResult",
    "ObstructionResult",
    "SampledHinfSynthesis",
    "check_stabilisable",
    "delay_case_of_range",
    "pform_inequality",
    "xform_inequality",
    "dilated_inequality",
    "ms_pform_inequality",
    "petersen_pform",
    "certify",
    "input_normalisation",
    "paper_theorem_lmi",
    "paper_structure_obstruction",
    "max_certifiable_alpha1",
    "synthesize",
    "synthesize_case_a",
    "synthesize_case_b",
]

Mode = Literal["ADS", "MS"]

#: Lower bound of the LMI margin (scaled form) below which a max-margin solve counts
#: as infeasible.  The scaled LMIs have unit blocks (output rows), so this is ~1e-6
#: relative; Clarabel's feasibility tolerance is 1e-8.
DEFAULT_SOLVER_MARGIN = 1e-6


# =============================================================================================
# problem data
# =============================================================================================


def check_stabilisable(A: ArrayLike, B: ArrayLike, T: float | None = None) -> None:
    """PBH test: raise ``ValueError`` if ``(A, B)`` (and, given ``T``, its sampled pair) is not stabilisable.

    Continuous time: ``rank [A - s I, B] = n`` for every eigenvalue with
    ``Re s >= 0``.  Sampled (``T`` given): ``rank [A_d - z I, B_T] = n`` for every
    eigenvalue with ``|z| >= 1`` (fails for pathological sampling periods).  The
    rank uses the SVD with tolerance ``1e-9 * max(1, ||[A, B]||)``.
    """
    Am = as_square_matrix(A, "A")
    Bm = as_matrix(B, "B", rows=Am.shape[0])
    n = Am.shape[0]

    def bad_modes(M: FloatArray, Bx: FloatArray, unstable: Any) -> list[complex]:
        out = []
        tol = 1e-9 * max(1.0, float(np.linalg.norm(np.hstack([M, Bx]), 2)))
        for s in np.linalg.eigvals(M):
            if not unstable(s):
                continue
            pbh = np.hstack([M - s * np.eye(n), Bx.astype(complex)])
            sv = np.linalg.svd(pbh, compute_uv=False)
            if sv[-1] <= tol:
                out.append(complex(s))
        return out

    bad = bad_modes(Am, Bm, lambda s: s.real >= -1e-12)
    if bad:
        raise ValueError(
            "the plant (A, B) is not stabilisable (PBH test): uncontrollable modes "
            f"{np.round(bad, 6).tolist()} with Re >= 0; no gain can achieve consensus"
        )
    if T is not None:
        Ad, BT, _ = _discretize(Am, Bm, float(T))
        badd = bad_modes(Ad, BT, lambda z: abs(z) >= 1 - 1e-12)
        if badd:
            raise ValueError(
                f"the sampled pair (A_d, B_T) at T = {T} is not stabilisable (PBH test): "
                f"modes {np.round(badd, 6).tolist()} with |z| >= 1 (pathological sampling)"
            )


def _discretize(A: FloatArray, B: FloatArray, T: float) -> tuple[FloatArray, FloatArray, None]:
    d = discretize_delayed(A, B, T, 0.0)
    return d.Ad, d.BT, None


@dataclass(frozen=True, eq=False)
class SampledConsensusProblem:
    """Data of one sampled consensus subsystem (Fan et al., eqs. (1), (7)-(9), (12)).

    ``A, B, C, G``: the agent (``x' = A x + B u + G xi``, ``y = C x``); ``lam``:
    eigenvalue of the reduced Laplacian (``B_lambda = -lam B``); ``T``: sampling
    period; ``tau_range``: the delay range (case A inside ``[0, T]``, case B inside
    ``[(m-1)T, mT]``); ``eta``: rate of the received event ``S1``; ``form``: the
    ``F(tau)`` decomposition (:func:`consensus_verify.uncertainty.delay_uncertainty`).
    Use :meth:`create` (validates everything).
    """

    A: FloatArray
    B: FloatArray
    C: FloatArray
    G: FloatArray
    lam: float
    T: float
    tau_range: tuple[float, float]
    eta: float
    m: int
    frac_range: tuple[float, float]
    form: str = "centred"
    form_options: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def create(
        cls,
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
        case: Literal["A", "B"] | None = None,
        form_options: dict[str, Any] | None = None,
    ) -> SampledConsensusProblem:
        """Validate and build; ``case="A"``/``"B"`` additionally checks the delay case.

        ``form_options`` are passed to :func:`consensus_verify.uncertainty.delay_uncertainty`
        (e.g. ``{"zero_eigenvalues": "centred"}`` for the paper's form on a plant with an
        integrator, or ``{"a": ...}``).
        """
        Am = as_square_matrix(A, "A")
        n = Am.shape[0]
        Bm = as_matrix(B, "B", rows=n)
        Cm = as_matrix(C, "C", cols=n)
        Gm = as_matrix(G, "G", rows=n)
        lv = check_finite_scalar(lam, "lam")
        subsystem_input_matrix(Bm, lv)  # lam > 0 check
        TT = check_positive(T, "T")
        et = check_probability(eta, "eta")
        m, frac = delay_case_of_range(tau_range, TT)
        lo, hi = float(tau_range[0]), float(tau_range[1])
        if case == "A" and m != 1:
            raise ValueError(
                f"case A needs 0 <= tau <= T = {TT}; tau_range = ({lo}, {hi}) is a long delay (m = {m})"
            )
        if case == "B" and m < 2:
            raise ValueError(
                f"case B needs (m-1)T < tau < mT with m >= 2; tau_range = ({lo}, {hi}) lies in [0, T = {TT}]"
            )
        opts = dict(form_options or {})
        # build the decomposition once now, so that a form that does not apply fails early
        delay_uncertainty(Am, -lv * Bm, TT, frac, form=form, **opts)  # type: ignore[arg-type]
        return cls(Am, Bm, Cm, Gm, lv, TT, (lo, hi), et, m, frac, form, opts)

    @property
    def n_states(self) -> int:
        return int(self.A.shape[0])

    @property
    def n_inputs(self) -> int:
        return int(self.B.shape[1])

    @property
    def B_lambda(self) -> FloatArray:
        return subsystem_input_matrix(self.B, self.lam)

    def discretization(self, tau_frac: float) -> DelayedDiscretization:
        """Exact sampled subsystem at fractional delay ``tau_frac`` in the closed fractional range.

        For case B the returned object has ``m`` of the problem and total delay
        ``(m-1)T + tau_frac`` (``B_0, B_1`` depend on the fractional delay only;
        at the closure ends this is the limit of the open range).
        """
        t = check_finite_scalar(tau_frac, "tau_frac")
        lo, hi = self.frac_range
        if not lo - 1e-12 * self.T <= t <= hi + 1e-12 * self.T:
            raise ValueError(f"tau_frac = {t} lies outside the fractional range [{lo}, {hi}]")
        t = min(max(t, 0.0), self.T)
        d = discretize_delayed(self.A, self.B_lambda, self.T, t, self.G)
        if self.m == 1:
            return d
        return dataclasses.replace(d, m=self.m, tau=(self.m - 1) * self.T + t, tau_frac=t)

    def modes(self, K: ArrayLike, tau_frac: float) -> AugmentedModes:
        """Exact minimal-coordinate event maps at ``tau_frac`` (:func:`closed_loop_modes`)."""
        return closed_loop_modes(self.discretization(tau_frac), K, self.C)

    def uncertain_loop(self, input_scale: FloatArray | None = None) -> UncertainClosedLoop:
        """The uncertain closed loop (Fan et al., eq. (14)) for this problem's decomposition ``form``.

        ``input_scale`` (length ``p``) rescales the inputs: the loop is built for
        ``B_lambda diag(input_scale)^{-1}``.
        """
        Bl = self.B_lambda
        if input_scale is not None:
            Bl = Bl / input_scale[None, :]
        # scaling the columns of B changes only E (and B0bar, B1bar), not D or F(tau)
        opts = dict(self.form_options)
        unc = delay_uncertainty(self.A, Bl, self.T, self.frac_range, form=self.form, **opts)  # type: ignore[arg-type]
        return uncertain_closed_loop(unc, self.m, G=self.G, C=self.C)

    def tau_grid(self, n_grid: int) -> FloatArray:
        """``n_grid`` fractional delays spanning the closed fractional range (ends included)."""
        if n_grid < 2:
            raise ValueError(f"n_grid must be >= 2, got {n_grid}")
        lo, hi = self.frac_range
        return np.linspace(lo, hi, int(n_grid))


# =============================================================================================
# numeric assembly of the inequalities (numpy; used by the certificate and the tests)
# =============================================================================================


def _sym(M: FloatArray) -> FloatArray:
    return np.asarray(0.5 * (M + M.T), dtype=float)


def pform_inequality(
    psi: ArrayLike,
    Gtil: ArrayLike,
    Ctil: ArrayLike,
    P: ArrayLike,
    a: float,
    gamma: float,
    s: float = 1.0,
) -> FloatArray:
    """``Phi = [Psi, Gtil]^T P [Psi, Gtil] - diag(a P - s Ctil^T Ctil, s gamma^2 I)`` (must be ``< 0``).

    The per-event H-infinity dissipation inequality (E.1) behind Fan et al.'s
    (21)-(24): ``V(k+1) - a V(k) + s|y|^2 - s gamma^2 |w|^2 < 0`` with ``a = alpha_s^-2``.
    """
    Ps, Gt, Ct, Pm = (np.asarray(x, dtype=float) for x in (psi, Gtil, Ctil, P))
    q = Gt.shape[1]
    M = np.hstack([Ps, Gt])
    out = M.T @ Pm @ M
    out[: Ps.shape[0], : Ps.shape[0]] -= a * Pm - s * Ct.T @ Ct
    out[Ps.shape[0] :, Ps.shape[0] :] -= s * gamma**2 * np.eye(q)
    return _sym(out)


def xform_inequality(
    psi: ArrayLike,
    Gtil: ArrayLike,
    Ctil: ArrayLike,
    X: ArrayLike,
    a: float,
    gamma: float,
    s: float = 1.0,
) -> FloatArray:
    """The Schur/congruence form (E.2) of :func:`pform_inequality` with ``X = P^{-1}`` (must be ``< 0``).

    ``[[-a X, 0, X Psi^T, sqrt(s) X Ctil^T], [0, -s gamma^2 I, Gtil^T, 0],
    [Psi X, Gtil, -X, 0], [sqrt(s) Ctil X, 0, 0, -I]]`` -- Fan et al.'s (17)/(18)
    pattern (Schur complement lemma, congruence with ``diag(P^{-1}, I, ...)``).
    """
    Ps, Gt, Ct, Xm = (np.asarray(x, dtype=float) for x in (psi, Gtil, Ctil, X))
    N, q, r = Ps.shape[0], Gt.shape[1], Ct.shape[0]
    rs = math.sqrt(s)
    Z = np.zeros
    M = np.block(
        [
            [-a * Xm, Z((N, q)), Xm @ Ps.T, rs * Xm @ Ct.T],
            [Z((q, N)), -s * gamma**2 * np.eye(q), Gt.T, Z((q, r))],
            [Ps @ Xm, Gt, -Xm, Z((N, r))],
            [rs * Ct @ Xm, Z((r, q)), Z((r, N)), -np.eye(r)],
        ]
    )
    return _sym(M)


def dilated_inequality(
    psi: ArrayLike,
    Gtil: ArrayLike,
    Ctil: ArrayLike,
    X: ArrayLike,
    Gs: ArrayLike,
    a: float,
    gamma: float,
    s: float = 1.0,
) -> FloatArray:
    """The dilated form (notes E1, T1R without uncertainty) -- must be ``> 0``.

    ``[[a (G + G^T - X), 0, (Psi G)^T, sqrt(s) (Ctil G)^T], [0, s gamma^2 I, Gtil^T, 0],
    [Psi G, Gtil, X, 0], [sqrt(s) Ctil G, 0, 0, I]] > 0`` implies (E.1) with
    ``P = X^{-1}`` because ``G + G^T - X <= G^T X^{-1} G`` (congruence with
    ``diag(G^{-1}, I, I, I)``).
    """
    Ps, Gt, Ct, Xm, Gm = (np.asarray(x, dtype=float) for x in (psi, Gtil, Ctil, X, Gs))
    N, q, r = Ps.shape[0], Gt.shape[1], Ct.shape[0]
    rs = math.sqrt(s)
    Z = np.zeros
    PG = Ps @ Gm
    CG = Ct @ Gm
    M = np.block(
        [
            [a * (Gm + Gm.T - Xm), Z((N, q)), PG.T, rs * CG.T],
            [Z((q, N)), s * gamma**2 * np.eye(q), Gt.T, Z((q, r))],
            [PG, Gt, Xm, Z((N, r))],
            [rs * CG, Z((r, q)), Z((r, N)), np.eye(r)],
        ]
    )
    return _sym(M)


def ms_pform_inequality(
    psi1: ArrayLike,
    psi2: ArrayLike,
    eta: float,
    Gtil: ArrayLike,
    Ctil: ArrayLike,
    P: ArrayLike,
    a: float,
    gamma: float,
    s: float = 1.0,
) -> FloatArray:
    """Mean-square inequality (notes E1, "MS variant") -- must be ``< 0``.

    ``eta [Psi1, Gt]^T P [Psi1, Gt] + (1 - eta) [Psi2, Gt]^T P [Psi2, Gt]
    - diag(a P - s Ct^T Ct, s gamma^2 I)``: ``E V(k+1) - a V(k) + s|y|^2 - s gamma^2|w|^2 < 0``
    for i.i.d. Bernoulli events.
    """
    Gt = np.asarray(Gtil, dtype=float)
    Pm = np.asarray(P, dtype=float)
    M1 = np.hstack([np.asarray(psi1, dtype=float), Gt])
    M2 = np.hstack([np.asarray(psi2, dtype=float), Gt])
    N = M1.shape[0]
    q = Gt.shape[1]
    Ct = np.asarray(Ctil, dtype=float)
    out = eta * M1.T @ Pm @ M1 + (1 - eta) * M2.T @ Pm @ M2
    out[:N, :N] -= a * Pm - s * Ct.T @ Ct
    out[N:, N:] -= s * gamma**2 * np.eye(q)
    return _sym(out)


def petersen_pform(
    psi1_nominal: ArrayLike,
    Dbar: ArrayLike,
    Ebar: ArrayLike,
    Gtil: ArrayLike,
    Ctil: ArrayLike,
    P: ArrayLike,
    a: float,
    gamma: float,
    s: float,
    epsilon: float,
    *,
    psi2: ArrayLike | None = None,
    eta: float | None = None,
) -> FloatArray:
    """Petersen's lemma (Fan et al., Lemma 1) applied to the P-form -- must be ``< 0``.

    With ``Psi1(F) = Psi1_nominal + Dbar F Ebar``, the Schur form of (E.1),
    ``M(F) = [[-diag(a P - s Ct^T Ct, s gamma^2 I), [Psi1, Gt]^T P], [P [Psi1, Gt], -P]]``,
    is ``M0 + U F V + (U F V)^T`` with ``U = [0; 0; P Dbar]``, ``V = [Ebar, 0, 0]``;
    ``M0 + eps U U^T + V^T V / eps < 0`` implies ``M(F) < 0`` -- i.e. (E.1) -- for
    every ``F^T F <= I``.  With ``psi2`` and ``eta`` the mean-square form
    (:func:`ms_pform_inequality`) is used instead (blocks weighted ``sqrt(eta)``,
    ``sqrt(1 - eta)``).
    """
    P1, Db, Eb, Gt, Ct, Pm = (
        np.asarray(x, dtype=float) for x in (psi1_nominal, Dbar, Ebar, Gtil, Ctil, P)
    )
    eps = check_positive(epsilon, "epsilon")
    N, q = P1.shape[0], Gt.shape[1]
    top = np.zeros((N + q, N + q))
    top[:N, :N] = -(a * Pm - s * Ct.T @ Ct)
    top[N:, N:] = -s * gamma**2 * np.eye(q)
    if psi2 is None:
        w1 = 1.0
        branches = [np.hstack([P1, Gt])]
    else:
        if eta is None:
            raise ValueError("eta is required with psi2 (mean-square form)")
        w1 = math.sqrt(eta)
        branches = [w1 * np.hstack([P1, Gt]), math.sqrt(1 - eta) * np.hstack([np.asarray(psi2), Gt])]
    nb = len(branches)
    dim = N + q + nb * N
    M0 = np.zeros((dim, dim))
    M0[: N + q, : N + q] = top
    for i, Br in enumerate(branches):
        o = N + q + i * N
        M0[o : o + N, : N + q] = Pm @ Br
        M0[: N + q, o : o + N] = (Pm @ Br).T
        M0[o : o + N, o : o + N] = -Pm
    U = np.zeros((dim, Db.shape[1]))
    U[N + q : 2 * N + q] = w1 * Pm @ Db
    V = np.zeros((Eb.shape[0], dim))
    V[:, :N] = Eb
    return _sym(M0 + eps * U @ U.T + V.T @ V / eps)


# =============================================================================================
# certificate
# =============================================================================================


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
    return cert


def input_normalisation(problem: SampledConsensusProblem) -> tuple[FloatArray, FloatArray]:
    """``(s_u, W_c)``: column norms of ``B_lambda`` and ``W_c = blkdiag(I_n, diag(s_u), ...)``.

    ``zeta_hat = W_c zeta`` are the coordinates with inputs scaled so that
    ``B_lambda`` has unit columns (used by the synthesis and by :func:`certify`).
    """
    norms = np.linalg.norm(problem.B_lambda, axis=0)
    if np.any(norms == 0):
        raise ValueError("B has a zero column; an input that does not act cannot be scaled")
    w = np.ones(problem.n_states + problem.m * problem.n_inputs)
    for j in range(problem.m):
        o = problem.n_states + j * problem.n_inputs
        w[o : o + problem.n_inputs] = norms
    return norms, np.diag(w)


# =============================================================================================
# the sound synthesis (dilated LMIs, built once)
# =============================================================================================


@dataclass
class LMISolution:
    """One solve of :class:`SampledHinfSynthesis` (original coordinates).

    ``gamma`` is the attenuation the solution satisfies (``gamma_backoff *
    gamma_min``); ``margin`` the smallest eigenvalue of the scaled LMIs at it.
    """

    K: FloatArray
    P: FloatArray
    X: FloatArray
    G: FloatArray
    epsilon: float
    gamma: float
    gamma_min: float
    margin: float
    alpha_1: float
    alpha_2: float | None
    reports: list[SolveReport] = field(default_factory=list)
    gamma_method: str = "direct"


class _Vars:
    """The decision variables and LMI expressions of one cvxpy problem."""

    def __init__(self, owner: SampledHinfSynthesis, g2: Any, t: Any) -> None:
        import cvxpy as cp

        o = owner
        N, n, p = o.dim, o.n, o.p
        self.X = cp.Variable((N, N), symmetric=True)
        self.G11 = cp.Variable((n, n))
        self.G21 = cp.Variable((N - n, n))
        self.G22 = cp.Variable((N - n, N - n))
        self.L = cp.Variable((p, n))
        self.eps = cp.Variable(nonneg=True)
        self.g2 = g2
        self.G = cp.bmat([[self.G11, np.zeros((n, N - n))], [self.G21, self.G22]])
        LS = cp.hstack([self.L, np.zeros((p, N - n))])  # = K S G
        self.lmis: list[Any] = []
        for spec in o._lmi_specs():
            self.lmis.append(o._assemble(spec, self, LS))
        self.t = t


class SampledHinfSynthesis:
    """Certified H-infinity consensus synthesis for one subsystem, built once, re-solved per rate.

    The LMIs (notes E1 "T1R" for case A, E2 "T2R" for case B; ``> 0`` form), in
    minimal coordinates with ``X = P^{-1}`` full, ``G = [[G11, 0], [G21, G22]]``,
    ``L = K G11`` (so ``K S G = [L, 0]``):

    * ``S1`` (every ``F^T F <= I``, Petersen multiplier ``eps``)::

        [[a1 (G + G^T - X), 0, (Psi1bar G)^T, sqrt(s) (Ct G)^T, N_G^T],
         [0, s g2 I, Gt^T, 0, 0],
         [Psi1bar G, Gt, X - eps Dbar Dbar^T, 0, 0],
         [sqrt(s) Ct G, 0, 0, I, 0],
         [N_G, 0, 0, 0, eps I]] > 0,     Psi1bar G = H1 G + B1bar [L, 0],
                                         N_G = Ebar G + EK [L, 0];

    * ``S2``: case A (no ``K`` in ``Psi_2``): the X-form ``[[a2 X, 0, X Psi2^T, ...]]``;
      case B (the register update ``u(k) = K z(k)`` is in ``Psi_2`` too): dilated
      with the same ``(G, L)``;
    * ``mode="MS"``: one LMI with the two event blocks weighted ``sqrt(eta)``,
      ``sqrt(1 - eta)`` and ``a = alpha_ms^-2``.

    ``a_s = alpha_s^-2`` are cvxpy Parameters (DPP), as are ``gamma^2`` in the
    fixed-gamma problem and its cap in the free one.  Three problems are built once:
    minimise ``gamma^2`` (``LMIs >= mu I``); maximise the margin ``t`` at a given
    ``gamma`` (``LMIs >= t I``, ``t <= 1``); maximise ``t`` with ``gamma`` free
    (feasibility of the rates).  All LMIs are T-scaled and input-scaled (module doc).

    Parameters
    ----------
    problem : SampledConsensusProblem
    mode : ``"ADS"`` (Lemma 2 rates ``alpha_1, alpha_2``) or ``"MS"`` (mean square)
    supply_scale : multiplies the supply rate (default ``T``); see module doc
    solver : ``"CLARABEL"`` (default) or ``"SCS"``
    margin : ``mu``, the strictness margin in the scaled LMIs
    gamma_backoff : the returned solution satisfies ``gamma = gamma_backoff * gamma_min``
    scale_inputs, t_scale : the exact rescalings of the module doc (for benchmarking)
    """

    def __init__(
        self,
        problem: SampledConsensusProblem,
        *,
        mode: Mode = "ADS",
        supply_scale: float | None = None,
        solver: str = "CLARABEL",
        margin: float = DEFAULT_SOLVER_MARGIN,
        gamma_backoff: float = 1.05,
        gamma_cap: float = 1e4,
        scale_inputs: bool = True,
        t_scale: bool = True,
        check_plant: bool = True,
    ) -> None:
        import cvxpy as cp

        if not isinstance(problem, SampledConsensusProblem):
            raise ValueError(f"problem must be a SampledConsensusProblem, got {type(problem).__name__}")
        if mode not in ("ADS", "MS"):
            raise ValueError(f"mode must be 'ADS' or 'MS', got {mode!r}")
        if check_plant:
            check_stabilisable(problem.A, problem.B_lambda, problem.T)
        t0 = time.perf_counter()
        self.problem = problem
        self.mode: Mode = mode
        self.solver = solver
        self.s = problem.T if supply_scale is None else check_positive(supply_scale, "supply_scale")
        self.mu = check_positive(margin, "margin")
        self.gamma_backoff = check_positive(gamma_backoff, "gamma_backoff")
        if self.gamma_backoff < 1:
            raise ValueError(f"gamma_backoff must be >= 1, got {gamma_backoff}")
        self.t_scale = bool(t_scale)
        self.n, self.p, self.m = problem.n_states, problem.n_inputs, problem.m
        self.dim = self.n + self.m * self.p
        norms, Wc = input_normalisation(problem)
        if scale_inputs:
            self.input_scale, self.Wc = norms, Wc
        else:
            self.input_scale, self.Wc = np.ones(self.p), np.eye(self.dim)
        self.ucl = problem.uncertain_loop(self.input_scale)
        # parameters
        self.a1 = cp.Parameter(nonneg=True, value=1.0)
        self.a2 = cp.Parameter(nonneg=True, value=1.0)
        self.g2_par = cp.Parameter(nonneg=True, value=1.0)
        self.g2_cap = cp.Parameter(nonneg=True, value=float(gamma_cap) ** 2)
        # problem 1: minimise gamma^2
        g2v = cp.Variable(nonneg=True)
        v1 = _Vars(self, g2v, None)
        cons1 = [M >> self.mu * np.eye(M.shape[0]) for M in v1.lmis]
        self._p_gamma = cp.Problem(cp.Minimize(g2v), cons1)
        self._v_gamma = v1
        # problem 2: maximise margin at fixed gamma^2
        t2 = cp.Variable()
        v2 = _Vars(self, self.g2_par, t2)
        cons2 = [M >> t2 * np.eye(M.shape[0]) for M in v2.lmis] + [t2 <= 1.0]
        self._p_margin = cp.Problem(cp.Maximize(t2), cons2)
        self._v_margin = v2
        # problem 3: maximise margin, gamma free (capped)
        t3 = cp.Variable()
        g3 = cp.Variable(nonneg=True)
        v3 = _Vars(self, g3, t3)
        cons3 = [M >> t3 * np.eye(M.shape[0]) for M in v3.lmis] + [t3 <= 1.0, g3 <= self.g2_cap]
        self._p_free = cp.Problem(cp.Maximize(t3), cons3)
        self._v_free = v3
        for pr in (self._p_gamma, self._p_margin, self._p_free):
            if not pr.is_dpp():  # pragma: no cover - construction guarantees it
                raise RuntimeError("internal error: the synthesis problem is not DPP")
        self.build_time = time.perf_counter() - t0

    # ------------------------------------------------------------------ LMI assembly
    def _lmi_specs(self) -> list[dict[str, Any]]:
        u = self.ucl
        b1 = dict(H=u.H1, B=u.B1bar, D=u.Dbar, E=u.Ebar, EK=u.EK)
        b2 = dict(H=u.H2, B=u.B2bar, D=None, E=None, EK=None)
        if self.mode == "MS":
            et = self.problem.eta
            return [dict(a="a1", branches=[(math.sqrt(et), b1), (math.sqrt(1 - et), b2)], dilate=True)]
        k_in_psi2 = bool(np.any(u.B2bar != 0))
        return [
            dict(a="a1", branches=[(1.0, b1)], dilate=True),
            dict(a="a2", branches=[(1.0, b2)], dilate=k_in_psi2),
        ]

    def _assemble(self, spec: dict[str, Any], v: _Vars, LS: Any) -> Any:
        import cvxpy as cp

        N = self.dim
        u = self.ucl
        Gt, Ct = u.Gtil, u.Ctil
        assert Gt is not None and Ct is not None
        q, ny = Gt.shape[1], Ct.shape[0]
        a = self.a1 if spec["a"] == "a1" else self.a2
        rs = math.sqrt(self.s)
        dilate = spec["dilate"]
        Gv = v.G if dilate else v.X
        first = a * (v.G + v.G.T - v.X) if dilate else a * v.X
        branches = spec["branches"]
        unc = [(w, b) for w, b in branches if b["D"] is not None]
        nr = unc[0][1]["E"].shape[0] if unc else 0
        nd = unc[0][1]["D"].shape[1] if unc else 0
        rows = N + q + len(branches) * N + ny + nr
        blocks: list[list[Any]] = []
        Z = np.zeros
        col_psi = []
        for w, b in branches:
            PG = b["H"] @ Gv + (b["B"] @ LS if dilate else 0)
            col_psi.append(w * PG)
        CG = rs * (Ct @ Gv)
        if unc:
            w, b = unc[0]
            NG = w * (b["E"] @ Gv + (b["EK"] @ LS if dilate else 0))
        # row 0 (zeta)
        r0 = [first, Z((N, q))] + [P.T for P in col_psi] + [CG.T]
        if unc:
            r0.append(NG.T)
        blocks.append(r0)
        r1 = [Z((q, N)), v.g2 * self.s * np.eye(q)] + [w * Gt.T for w, _ in branches] + [Z((q, ny))]
        if unc:
            r1.append(Z((q, nr)))
        blocks.append(r1)
        for i, (w, b) in enumerate(branches):
            ri: list[Any] = [col_psi[i], w * Gt]
            for j in range(len(branches)):
                if i == j:
                    if b["D"] is not None:
                        ri.append(v.X - v.eps * (b["D"] @ b["D"].T))
                    else:
                        ri.append(v.X)
                else:
                    ri.append(Z((N, N)))
            ri.append(Z((N, ny)))
            if unc:
                ri.append(Z((N, nr)))
            blocks.append(ri)
        ry = [CG, Z((ny, q))] + [Z((ny, N)) for _ in branches] + [np.eye(ny)]
        if unc:
            ry.append(Z((ny, nr)))
        blocks.append(ry)
        if unc:
            rn = [NG, Z((nr, q))] + [Z((nr, N)) for _ in branches] + [Z((nr, ny)), v.eps * np.eye(nr)]
            blocks.append(rn)
        M = cp.bmat(blocks)
        del nd
        if self.t_scale:
            W = np.eye(rows)
            T = self.problem.T
            W[:N, :] = 0.0
            W[:N, :N] = np.eye(N) / math.sqrt(T)
            for i, (w, _) in enumerate(branches):
                o = N + q + i * N
                W[:N, o : o + N] = -w * np.eye(N) / math.sqrt(T)
            M = W @ M @ W.T
        return 0.5 * (M + M.T)

    # ------------------------------------------------------------------ solving
    def _set_alphas(self, alpha_1: float, alpha_2: float | None) -> tuple[float, float | None]:
        a1 = check_positive(alpha_1, "alpha_1")
        self.a1.value = a1**-2
        if self.mode == "ADS":
            if alpha_2 is None:
                raise ValueError("alpha_2 is required for mode='ADS'")
            a2 = check_positive(alpha_2, "alpha_2")
            self.a2.value = a2**-2
            return a1, a2
        if alpha_2 is not None:
            raise ValueError("mode='MS' has one rate alpha_ms; pass alpha_2=None")
        return a1, None

    def _solve(self, prob: Any, what: str, solver: str | None = None) -> SolveReport:
        return solve_checked(prob, solver=solver or self.solver, what=what)

    def margin_at(self, alpha_1: float, alpha_2: float | None = None, gamma: float | None = None) -> float:
        """Largest margin ``t`` of the scaled LMIs at the rates (and ``gamma``; free if ``None``).

        ``t > margin`` means feasible.  Raises :class:`SynthesisError` if the
        solver does not return ``optimal``.
        """
        self._set_alphas(alpha_1, alpha_2)
        if gamma is None:
            self._solve(self._p_free, "rate feasibility (max margin, gamma free)")
            return float(self._v_free.t.value)
        self.g2_par.value = check_positive(gamma, "gamma") ** 2
        self._solve(self._p_margin, "max-margin LMI at fixed gamma")
        return float(self._v_margin.t.value)

    def feasible(self, alpha_1: float, alpha_2: float | None = None) -> bool:
        """Whether the LMIs are (strictly, with margin ``mu``) feasible at these rates, gamma free.

        A solver failure (inaccurate status) counts as *not feasible* -- conservative.
        """
        try:
            return self.margin_at(alpha_1, alpha_2) > self.mu
        except SynthesisError:
            return False

    def minimal_gamma(self, alpha_1: float, alpha_2: float | None = None) -> tuple[float, str, list[SolveReport]]:
        """``gamma_min`` at the rates: direct minimisation of ``gamma^2``; bisection if that is inaccurate."""
        self._set_alphas(alpha_1, alpha_2)
        reports: list[SolveReport] = []
        try:
            rep = self._solve(self._p_gamma, "minimise gamma^2")
            reports.append(rep)
            return math.sqrt(max(float(self._v_gamma.g2.value), 0.0)), "direct", reports
        except InfeasibleError:
            raise
        except SynthesisError:
            pass
        # fallback: bisection on gamma with the always-feasible max-margin problem
        t_free = self.margin_at(alpha_1, alpha_2)
        if t_free <= self.mu:
            raise InfeasibleError(
                "sampled H-infinity LMIs", reason=f"no margin at these rates (t* = {t_free:.3e})"
            )
        g_hi = math.sqrt(max(float(self._v_free.g2.value), 1e-12)) * 1.01
        while self.margin_at(alpha_1, alpha_2, g_hi) <= self.mu:
            g_hi *= 2.0
            if g_hi > 1e8:
                raise SynthesisError("gamma bisection: no feasible gamma below 1e8")
        g_lo = 0.0
        for _ in range(40):
            mid = 0.5 * (g_lo + g_hi)
            if mid <= 0:
                break
            ok = False
            try:
                ok = self.margin_at(alpha_1, alpha_2, mid) > self.mu
            except SynthesisError:
                ok = False
            if ok:
                g_hi = mid
            else:
                g_lo = mid
            if g_hi - g_lo <= 1e-4 * g_hi:
                break
        return g_hi, "bisection", reports

    def solve(self, alpha_1: float, alpha_2: float | None = None) -> LMISolution:
        """Minimise ``gamma`` at the rates, re-solve for a maximum-margin point at ``backoff * gamma_min``.

        Returns the solution in the original coordinates (``K = L G11^{-1}`` mapped
        back through the input scaling).  Raises :class:`InfeasibleError` (with a
        reason) if the LMIs are infeasible and :class:`SynthesisError` if the solver
        cannot solve them accurately.  The solution is *not* yet certified: see
        :func:`certify` / :meth:`certify`.
        """
        a1, a2 = self._set_alphas(alpha_1, alpha_2)
        g_min, how, reports = self.minimal_gamma(a1, a2)
        gamma = max(g_min, 1e-6) * self.gamma_backoff
        self._set_alphas(a1, a2)
        self.g2_par.value = gamma**2
        rep = self._solve(self._p_margin, "max-margin LMI at fixed gamma")
        reports.append(rep)
        v = self._v_margin
        t = float(v.t.value)
        if t <= self.mu:
            raise InfeasibleError(
                "sampled H-infinity LMIs",
                reason=f"margin {t:.3e} <= {self.mu:.1e} at gamma = {gamma:.6g} (backoff {self.gamma_backoff})",
            )
        return self._extract(v, gamma, g_min, t, a1, a2, reports, how)

    def _extract(
        self, v: _Vars, gamma: float, g_min: float, t: float, a1: float, a2: float | None,
        reports: list[SolveReport], how: str,
    ) -> LMISolution:
        Xh = np.asarray(v.X.value, dtype=float)
        Gh = np.asarray(v.G.value, dtype=float)
        G11 = np.asarray(v.G11.value, dtype=float)
        Lh = np.asarray(v.L.value, dtype=float)
        Kh = np.linalg.solve(G11.T, Lh.T).T  # L G11^{-1}
        K = Kh / self.input_scale[:, None]
        Wi = np.diag(1.0 / np.diag(self.Wc))
        X = Wi @ Xh @ Wi.T
        G = Wi @ Gh
        P = np.asarray(np.linalg.inv(_sym(X)), dtype=float)
        eps = float(v.eps.value) if v.eps.value is not None else float("nan")
        return LMISolution(
            K=K, P=_sym(P), X=_sym(X), G=G, epsilon=eps, gamma=gamma, gamma_min=g_min,
            margin=t, alpha_1=a1, alpha_2=a2, reports=reports, gamma_method=how,
        )

    def certify(self, sol: LMISolution, *, n_grid: int = 101, tol: float = DEFAULT_MARGIN) -> Certificate:
        """:func:`certify` the solution (original coordinates, true delay dependence)."""
        return certify(
            self.problem, sol.K, sol.P, sol.gamma, sol.alpha_1, sol.alpha_2,
            mode=self.mode, supply_scale=self.s, n_grid=n_grid, tol=tol,
        )

    def cross_check(self, alpha_1: float, alpha_2: float | None, gamma: float, solver: str = "SCS") -> SolveReport:
        """Solve the max-margin problem at ``gamma`` with another solver; report its status (never raises).

        The returned :class:`SolveReport` carries the status the second solver
        gave (``value`` = its margin ``t``); its solution is not used.
        """
        self._set_alphas(alpha_1, alpha_2)
        self.g2_par.value = gamma**2
        try:
            rep = solve_checked(self._p_margin, solver=solver, what=f"cross-check ({solver})")
            return rep
        except SynthesisError:
            pr = self._p_margin
            stats = pr.solver_stats
            return SolveReport(
                status=str(pr.status), solver=solver,
                solve_time=getattr(stats, "solve_time", None) if stats is not None else None,
                value=None if pr.value is None else float(pr.value),
            )


# =============================================================================================
# search over the rates, results
# =============================================================================================


@dataclass
class SynthesisResult:
    """A certified gain (Fan et al., Theorems 1/2 corrected; notes E1 T1R / E2 T2R).

    ``alpha = alpha_1^eta alpha_2^(1-eta)`` (ADS) or the mean-square rate (MS);
    ``certificate`` is from :func:`certify`; ``solve_reports`` every solver call
    of the final point (Clarabel) and ``cross_check`` the second solver's status
    (``None`` if not requested); ``search`` the rate pairs tried as
    ``(alpha_1, alpha_2, feasible, gamma_or_nan)``; ``synthesis_time`` seconds.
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

    def summary(self) -> str:
        a2 = "-" if self.alpha_2 is None else f"{self.alpha_2:.6g}"
        return (
            f"{self.mode} m={self.m}: alpha_1={self.alpha_1:.6g} alpha_2={a2} alpha={self.alpha:.6g} "
            f"gamma={self.gamma:.4g} (min {self.gamma_min:.4g}); {self.certificate.summary()}"
        )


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
    **builder_kw: Any,
) -> SynthesisResult:
    """Search the rates, minimise ``gamma``, certify (Fan et al., Theorems 1/2 as corrected).

    ``alphas``:

    * a pair ``(alpha_1, alpha_2)`` (ADS) or a number ``alpha_ms`` (MS): solve there;
    * a sequence of those: solve each, keep the certified one with the smallest ``gamma``;
    * ``None`` (automatic): for each ``alpha_2`` of ``alpha2_grid`` (default
      ``exp(-sigma T)``, ``sigma in {1, 2, 5, 10, 20, 40}``) find the largest feasible
      ``alpha_1`` (:func:`max_certifiable_alpha1`), keep the ``alpha_2`` with the
      best rate ``alpha_1^eta alpha_2^(1-eta)`` (refined by ``refine`` golden-section
      steps in ``log alpha_2`` between its grid neighbours), then back off to the ``alpha_1``
      whose log-rate is ``rate_fraction`` of the best (a rate margin buys a
      smaller ``gamma``) and minimise ``gamma`` there.  MS: the same on ``alpha_ms``.

    Raises :class:`InfeasibleError` (with the reason) if no candidate is feasible
    and certified, ``ValueError`` for bad input (before any solve).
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
            if not np.isfinite(a_max) or a_max <= 1:
                raise InfeasibleError(
                    "mean-square synthesis", reason=f"no mean-square rate > 1 is feasible (max {a_max:.6g})"
                )
            cands = [(a_max**rate_fraction, None)]
            search.append((a_max, None, True, float("nan")))
        else:
            grid = (
                list(alpha2_grid)
                if alpha2_grid is not None
                else [math.exp(-sg * T) for sg in (1.0, 2.0, 5.0, 10.0, 20.0, 40.0)]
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
            if best is None or best[0] <= 1:
                raise InfeasibleError(
                    "sampled H-infinity synthesis",
                    reason="no rate pair with alpha_1^eta alpha_2^(1-eta) > 1 is feasible on the alpha_2 grid "
                    f"{[round(float(a), 6) for a in grid]} (best {None if best is None else round(best[0], 8)})",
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
    """Case A (short delay ``0 <= tau <= T``): certified gain (notes E1 T1R; Fan et al., Theorem 1 corrected).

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
    """Case B (long delay ``(m-1)T < tau < mT``, ``m >= 2``): certified gain (notes E2 T2R; Theorem 2 corrected)."""
    prob = SampledConsensusProblem.create(
        A, B, C, G, lam, T, tau_range, eta, form=form, case="B", form_options=form_options
    )
    return synthesize(prob, alphas=alphas, mode=mode, **kw)


# =============================================================================================
# the paper's structure: (17R)/(18R) and the Gap-2 obstruction
# =============================================================================================


@dataclass
class PaperTheoremResult:
    """Outcome of the paper's Theorem 1 structure (notes E1 (17R)/(18R)) at one rate pair.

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
    """Solve Fan et al.'s Theorem 1 structure as reconstructed (notes E1, (17R)/(18R)); case A only.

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
class ObstructionResult:
    """Gap 2 of the paper's structure, evaluated for one ``P = Q`` and gain ``K`` (notes E1).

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
