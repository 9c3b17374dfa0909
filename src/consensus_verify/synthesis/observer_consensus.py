"""Observer-based consensus of slope-bounded nonlinear agents (Arsal et al. (2024), Thms 1-2).

The agents are ``x_i' = A x_i + H phi(x_i) + B u_i``, ``y_i = C x_i`` with the
Luenberger observer of eq. (3), ``x^_i' = A x^_i + H phi(x^_i) + B u_i + L_ob (y_i - C x^_i)``,
and the consensus gain ``K = mu B^T P``.  ``phi`` satisfies Assumption 3 with
constant ``U`` (see :mod:`consensus_verify.nonlinear`).

This module gives, for the two conditions of Theorem 1,

* **checks** of given matrices, returning :class:`~consensus_verify.certificate.Certificate`
  objects (:func:`check_condition14`, :func:`check_condition15`, :func:`check_theorem1`),
  including the requirement ``Q > I`` that the proof needs in step (40) but the
  theorem does not state;
* **synthesis** by the LMIs of Theorem 2: the observer LMI (44)
  (:func:`synthesize_observer`, ``Y = Gamma L_ob``, an exact congruence of (14)) and
  the controller LMI (45) (:func:`synthesize_controller`) both *as printed* and in the
  form that is the exact congruence of (15) -- the two differ, see :func:`lmi45_matrix`;
* an **analytic infeasibility certificate** for (45)/(15) (:func:`controller_lmi_obstruction`):
  a direction in which the LMI does not depend on ``S`` at all;
* analysis of **published gains**: is ``A - L_ob C`` Hurwitz, for which ``U`` does it satisfy
  (14) (bounded-real lemma, :func:`analyze_observer_gain`, :func:`hinf_norm`), and is a
  given ``K`` of the form ``mu B^T P`` with ``P > 0`` (:func:`factor_consensus_gain`).

Conventions.  ``zeta`` is the positive left null vector of the Laplacian
(``zeta^T L = 0``), normalised as the caller chooses (the paper: ``||zeta||_2 = 1``);
``zeta_M = max zeta_i``, ``zeta_m = min zeta_i``, ``a(L)`` the general algebraic
connectivity (Yu et al. 2010), ``kappa = 2 mu a(L) - mu^2 zeta_M ||L||^2`` and
``Lambda = ||L||^2 ||L_ob C||^2`` (spectral norms).  Every check uses
:func:`~consensus_verify.certificate.check_definite`: an inequality passes
only with an eigenvalue margin above ``tol``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike

from consensus_verify._validation import (
    FloatArray,
    as_matrix,
    as_square_matrix,
    check_finite_scalar,
    check_interval,
    check_positive,
)
from consensus_verify.certificate import (
    DEFAULT_MARGIN,
    Certificate,
    InequalityCheck,
    InfeasibleError,
    SolveReport,
    SynthesisError,
    check_definite,
    solve_checked,
)

__all__ = [
    "LMI_MARGIN",
    "check_observable",
    "hinf_norm",
    "hinf_norm_peak",
    "Theorem1Constants",
    "theorem1_constants",
    "ControllerLMIData",
    "condition14_matrix",
    "check_condition14",
    "check_q_above_identity",
    "condition15_matrix",
    "check_condition15",
    "check_theorem1",
    "lmi44_matrix",
    "lmi45_matrix",
    "lmi45_schur_complement",
    "ObserverDesign",
    "synthesize_observer",
    "certify_observer_gain",
    "bounded_real_certificate",
    "ObserverGainAnalysis",
    "analyze_observer_gain",
    "ControllerDesign",
    "synthesize_controller",
    "Obstruction",
    "controller_lmi_obstruction",
    "GainFactorisation",
    "factor_consensus_gain",
    "consensus_spectral_abscissa",
]

#: Margin imposed inside the solver: every strict LMI ``M < 0`` is posed as
#: ``M <= -LMI_MARGIN I`` (and ``X > 0`` as ``X >= LMI_MARGIN I``).  It is 10x the
#: certificate's DEFAULT_MARGIN, so an interior-point solution that meets the
#: solver's own tolerance (~1e-8 for Clarabel) still re-checks with a margin.
LMI_MARGIN = 1e-6

#: Relative threshold on the smallest singular value in the PBH test
#: ``rank [lambda I - A; C] = n``: eigenvalues of a Jordan chain are computed with
#: an error ~ sqrt(machine eps) ~ 1.5e-8 (relative), which is what an unobservable
#: mode's singular value is then perturbed to; 1e-6 sits well above that and far
#: below the singular values of the (well-conditioned) observable test plants.
PBH_RTOL = 1e-6

Form = Literal["printed", "congruence"]
_FORMS = ("printed", "congruence")


# ---------------------------------------------------------------------------
# small helpers
# ---------------------------------------------------------------------------


def _sym(M: FloatArray) -> FloatArray:
    return np.asarray((M + M.T) / 2.0, dtype=float)


def _check_form(form: str) -> Form:
    if form not in _FORMS:
        raise ValueError(f"form must be one of {_FORMS}, got {form!r}")
    return form  # type: ignore[return-value]


def _plant_AHC(
    A: ArrayLike, H: ArrayLike, C: ArrayLike | None = None, B: ArrayLike | None = None
) -> tuple[FloatArray, FloatArray, FloatArray | None, FloatArray | None]:
    A_ = as_square_matrix(A, "A")
    n = A_.shape[0]
    H_ = as_matrix(H, "H", rows=n)
    C_ = None if C is None else as_matrix(C, "C", cols=n)
    B_ = None if B is None else as_matrix(B, "B", rows=n)
    return A_, H_, C_, B_


def check_observable(A: ArrayLike, C: ArrayLike) -> None:
    """Raise ``ValueError`` unless ``(A, C)`` is observable (Arsal et al. (2024), Assumption 1).

    Popov-Belevitch-Hautus test: for every eigenvalue ``lambda`` of ``A`` the matrix
    ``[lambda I - A; C]`` must have full column rank; numerically its smallest
    singular value must exceed ``PBH_RTOL * max(1, ||[A; C]||)``.  The message names
    the unobservable eigenvalue and the singular value found.
    """
    A_ = as_square_matrix(A, "A")
    n = A_.shape[0]
    C_ = as_matrix(C, "C", cols=n)
    scale = max(1.0, float(np.linalg.norm(np.vstack([A_, C_]), 2)))
    for lam in np.linalg.eigvals(A_):
        M = np.vstack([lam * np.eye(n) - A_, C_.astype(complex)])
        smin = float(np.linalg.svd(M, compute_uv=False)[-1])
        if smin <= PBH_RTOL * scale:
            raise ValueError(
                f"(A, C) is not observable (PBH test): eigenvalue {lam:.6g} of A has "
                f"sigma_min([lambda I - A; C]) = {smin:.2e} <= {PBH_RTOL:.0e} * {scale:.3g}; "
                "Arsal et al. (2024) Assumption 1 fails"
            )


# ---------------------------------------------------------------------------
# H-infinity norm (Boyd-Balakrishnan / Bruinsma-Steinbuch)
# ---------------------------------------------------------------------------


def _sigma_max(A: FloatArray, B: FloatArray, C: FloatArray, w: float) -> float:
    n = A.shape[0]
    G = C @ np.linalg.solve(1j * w * np.eye(n) - A, B)
    return float(np.linalg.svd(G, compute_uv=False)[0])


def hinf_norm_peak(
    A: ArrayLike, B: ArrayLike, C: ArrayLike, *, rtol: float = 1e-10
) -> tuple[float, float]:
    """``(||C (sI - A)^-1 B||_inf, peak frequency)`` for Hurwitz ``A`` (strictly proper).

    Bruinsma-Steinbuch (1990) two-step algorithm: ``gamma`` is a singular value of
    ``G(j omega)`` iff ``j omega`` is an eigenvalue of the Hamiltonian
    ``[[A, B B^T / gamma], [-C^T C / gamma, -A^T]]``.  Starting from a lower bound
    (``sigma_max(G(j omega))`` at 0 and at the pole magnitudes), each step tests
    ``gamma = (1 + 2 rtol) gamma_lb``: no imaginary eigenvalue means ``gamma`` is an
    upper bound and the loop stops; otherwise ``gamma_lb`` is raised to the largest
    ``sigma_max`` at the midpoints of the imaginary eigenvalues (quadratic
    convergence).  The returned value is a lower bound attained at the returned
    frequency, within relative ``2 rtol`` of the norm.

    (python-control's ``norm(sys, "inf")`` without slycot fails for non-square
    systems in control 0.10.2 -- it sizes the identity by the outputs -- and detects
    imaginary eigenvalues with ``numpy.isclose``'s absolute tolerance; this routine
    is cross-checked against it on square systems and against frequency sweeps.)

    Returns ``(0, 0)`` when ``G`` vanishes identically (all Markov parameters
    ``C A^j B`` below 1e-14 relative).  Raises ``ValueError`` if ``A`` is not Hurwitz
    (the norm is then infinite or the system unstable) or on shape mismatch.
    """
    A_ = as_square_matrix(A, "A")
    n = A_.shape[0]
    B_ = as_matrix(B, "B", rows=n)
    C_ = as_matrix(C, "C", cols=n)
    poles = np.linalg.eigvals(A_)
    if np.max(poles.real) >= 0:
        raise ValueError(
            f"A must be Hurwitz for the H-infinity norm; max Re eig(A) = {np.max(poles.real):.6g}"
        )
    if not np.any(B_) or not np.any(C_):
        return 0.0, 0.0
    # G == 0 iff all Markov parameters C A^j B (j < n) vanish (no mode both controllable
    # and observable); relative to ||C|| ||A||^j ||B|| a value below 1e-14 is round-off.
    scale = max(1.0, float(np.linalg.norm(A_, 2)))
    Mk, markov = B_.copy(), 0.0
    for j in range(n):
        markov = max(markov, float(np.linalg.norm(C_ @ Mk, 2)) / scale**j)
        Mk = A_ @ Mk
    if markov <= 1e-14 * float(np.linalg.norm(B_, 2) * np.linalg.norm(C_, 2)):
        return 0.0, 0.0
    cands = [0.0] + sorted({float(abs(p)) for p in poles})
    vals = [_sigma_max(A_, B_, C_, w) for w in cands]
    k = int(np.argmax(vals))
    gam_lb, w_peak = vals[k], cands[k]
    if gam_lb <= 1e-300:
        # G != 0 but vanishes at the candidate frequencies by coincidence: a frequency
        # grid gives a positive lower bound.
        grid = np.logspace(-4, 4, 81) * scale
        vals_g = [_sigma_max(A_, B_, C_, float(w)) for w in grid]
        k = int(np.argmax(vals_g))
        gam_lb, w_peak = vals_g[k], float(grid[k])
    BBt, CtC = B_ @ B_.T, C_.T @ C_
    for _ in range(200):
        gam = (1.0 + 2.0 * rtol) * gam_lb
        Ham = np.block([[A_, BBt / gam], [-CtC / gam, -A_.T]])
        ev = np.linalg.eigvals(Ham)
        # imaginary-axis eigenvalues: |Re| tiny relative to the Hamiltonian's scale
        # (round-off moves them off the axis by ~ eps ||Ham||); false positives only
        # add midpoints to test and never lower gam_lb, which stays a true sigma value.
        tol_im = 1e-8 * max(1.0, float(np.linalg.norm(Ham, 1)))
        ws = np.sort(np.abs(ev[np.abs(ev.real) < tol_im].imag))
        ws = np.unique(ws[ws >= 0])
        if ws.size == 0:
            return float(gam_lb), float(w_peak)
        mids = (ws[:-1] + ws[1:]) / 2.0 if ws.size > 1 else ws
        for w in np.concatenate([mids, ws]):
            s = _sigma_max(A_, B_, C_, float(w))
            if s > gam_lb:
                gam_lb, w_peak = s, float(w)
        if gam_lb < gam / (1.0 + 2.0 * rtol) * (1 + 1e-15):
            # no progress although imaginary eigenvalues were reported: they are
            # round-off artefacts at the optimum; gam_lb is accurate to rtol.
            return float(gam_lb), float(w_peak)
    raise RuntimeError("H-infinity norm iteration did not converge")  # pragma: no cover


def hinf_norm(A: ArrayLike, B: ArrayLike, C: ArrayLike, *, rtol: float = 1e-10) -> float:
    """``||C (sI - A)^-1 B||_inf`` for Hurwitz ``A``; see :func:`hinf_norm_peak`."""
    return hinf_norm_peak(A, B, C, rtol=rtol)[0]


# ---------------------------------------------------------------------------
# Theorem 1 constants
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class ControllerLMIData:
    """The scalars entering (15)/(45): ``kappa``, ``zeta_M``, ``zeta_m``, ``Lambda``, ``U``."""

    kappa: float
    zeta_max: float
    zeta_min: float
    Lambda: float
    U: float

    def __post_init__(self) -> None:
        check_finite_scalar(self.kappa, "kappa")
        check_positive(self.zeta_max, "zeta_max")
        check_positive(self.zeta_min, "zeta_min")
        if self.zeta_min > self.zeta_max:
            raise ValueError(f"zeta_min = {self.zeta_min} > zeta_max = {self.zeta_max}")
        check_positive(self.Lambda, "Lambda", allow_zero=True)
        check_positive(self.U, "U", allow_zero=True)


@dataclass(frozen=True)
class Theorem1Constants:
    """Graph constants of Arsal et al. (2024), Theorem 1, for one ``zeta`` normalisation.

    ``mu_bound = 2 a(L) / (zeta_M ||L||^2)``, ``kappa = 2 mu a - mu^2 zeta_M ||L||^2``
    (positive exactly for ``0 < mu < mu_bound``), ``kappa_opt = a^2 / (zeta_M ||L||^2)``
    at ``mu* = a / (zeta_M ||L||^2)``, ``Lambda = ||L||^2 ||L_ob C||^2``.
    """

    zeta: FloatArray
    zeta_max: float
    zeta_min: float
    a: float
    norm_L: float
    mu: float
    mu_bound: float
    kappa: float
    kappa_opt: float
    norm_LobC: float
    Lambda: float
    a_source: str = "computed (Yu et al. 2010)"

    def lmi_data(self, U: float) -> ControllerLMIData:
        """The scalars for :func:`condition15_matrix` / :func:`lmi45_matrix` at slope bound ``U``."""
        return ControllerLMIData(self.kappa, self.zeta_max, self.zeta_min, self.Lambda, U)


def _laplacian_strongly_connected(laplacian: ArrayLike) -> FloatArray:
    L = as_square_matrix(laplacian, "laplacian")
    off = L - np.diag(np.diag(L))
    if np.any(off > 0):
        raise ValueError("laplacian must have nonpositive off-diagonal entries (L = D - A)")
    if not np.allclose(L.sum(axis=1), 0.0, atol=1e-12 * max(1.0, float(np.abs(L).max()))):
        raise ValueError("laplacian must have zero row sums (L = D - A)")
    import consensus_verify.graphs as graphs

    if not graphs.is_strongly_connected(-off):
        raise ValueError(
            "the graph is not strongly connected: Arsal et al. (2024) Theorem 1 needs "
            "Assumption 2 (a positive left null vector zeta of L)"
        )
    return L


def theorem1_constants(
    laplacian: ArrayLike,
    mu: float,
    L_ob: ArrayLike,
    C: ArrayLike,
    *,
    normalization: Literal["sum", "max", "l2"] = "l2",
    a: float | None = None,
) -> Theorem1Constants:
    """The constants ``zeta_M, zeta_m, a(L), kappa, Lambda`` of Arsal et al. (2024), Theorem 1.

    Parameters
    ----------
    laplacian:
        ``L = D - A`` of a strongly connected digraph (row ``i``: in-neighbours of ``i``).
    mu:
        Gain scale, must lie in ``(0, 2 a(L) / (zeta_M ||L||^2))``.
    L_ob, C:
        Observer gain and output matrix, for ``Lambda = ||L||^2 ||L_ob C||^2``.
    normalization:
        Normalisation of ``zeta`` passed to :func:`consensus_verify.graphs.left_null_vector`
        (the paper's is ``"l2"``).  ``zeta_M``, ``zeta_m``, the mu bound and ``kappa``
        depend on it (they scale as ``c, c, 1/c, 1/c`` under ``zeta -> c zeta``).
    a:
        Use this value of ``a(L)`` (e.g. a published one) instead of computing it.

    Raises ``ValueError`` for a graph that is not strongly connected or ``mu``
    outside the interval (both named in the message).
    """
    import consensus_verify.graphs as graphs

    L = _laplacian_strongly_connected(laplacian)
    if normalization not in ("sum", "max", "l2"):
        raise ValueError(f"normalization must be 'sum', 'max' or 'l2', got {normalization!r}")
    zeta: FloatArray = np.asarray(
        graphs.left_null_vector(L, normalization=normalization),
        dtype=np.float64,
    )
    if a is None:
        a_val = float(graphs.algebraic_connectivity(L, zeta))
        src = "computed (Yu et al. 2010)"
    else:
        a_val = check_positive(a, "a")
        src = "given"
    zM, zm = float(np.max(zeta)), float(np.min(zeta))
    nL = float(np.linalg.norm(L, 2))
    bound = 2.0 * a_val / (zM * nL**2)
    mu_f = check_interval(
        mu,
        "mu",
        0.0,
        bound,
        closed_lo=False,
        closed_hi=False,
        context="(Arsal et al. (2024) Thm 1 needs 0 < mu < 2 a(L) / (zeta_M ||L||^2))",
    )
    n = as_matrix(C, "C").shape[1]
    Lob = as_matrix(L_ob, "L_ob", rows=n)
    C_ = as_matrix(C, "C", rows=Lob.shape[1])
    nLC = float(np.linalg.norm(Lob @ C_, 2))
    return Theorem1Constants(
        zeta=zeta,
        zeta_max=zM,
        zeta_min=zm,
        a=a_val,
        norm_L=nL,
        mu=mu_f,
        mu_bound=bound,
        kappa=2.0 * mu_f * a_val - mu_f**2 * zM * nL**2,
        kappa_opt=a_val**2 / (zM * nL**2),
        norm_LobC=nLC,
        Lambda=nL**2 * nLC**2,
        a_source=src,
    )


# ---------------------------------------------------------------------------
# Condition (14) and LMI (44)
# ---------------------------------------------------------------------------


def condition14_matrix(
    A: ArrayLike,
    C: ArrayLike,
    H: ArrayLike,
    L_ob: ArrayLike,
    Gamma: ArrayLike,
    Q: ArrayLike,
    eps: float,
    U: float,
) -> FloatArray:
    """Arsal et al. (2024), eq. (14): ``[[Gamma A_c + A_c^T Gamma + eps U^2 I + Q, Gamma H], [*, -eps I]]``.

    ``A_c = A - L_ob C``.  Theorem 1 requires this matrix to be negative definite.
    """
    A_, H_, C_, _ = _plant_AHC(A, H, C)
    assert C_ is not None
    n, m = A_.shape[0], H_.shape[1]
    Lob = as_matrix(L_ob, "L_ob", rows=n, cols=C_.shape[0])
    G = as_square_matrix(Gamma, "Gamma", size=n)
    Q_ = as_square_matrix(Q, "Q", size=n)
    e = check_finite_scalar(eps, "eps")
    u = check_positive(U, "U", allow_zero=True)
    Ac = A_ - Lob @ C_
    top = G @ Ac + Ac.T @ G + e * u**2 * np.eye(n) + Q_
    return np.block([[top, G @ H_], [H_.T @ G, -e * np.eye(m)]])


def lmi44_matrix(
    A: ArrayLike,
    C: ArrayLike,
    H: ArrayLike,
    Gamma: ArrayLike,
    Y: ArrayLike,
    Q: ArrayLike,
    eps: float,
    U: float,
) -> FloatArray:
    """Arsal et al. (2024), eq. (44): (14) with ``Y = Gamma L_ob``, linear in ``(Gamma, Y, Q, eps)``.

    ``[[Gamma A + A^T Gamma - Y C - C^T Y^T + eps U^2 I + Q, Gamma H], [*, -eps I]]``.
    It equals :func:`condition14_matrix` at ``L_ob = Gamma^-1 Y`` entry by entry.
    """
    A_, H_, C_, _ = _plant_AHC(A, H, C)
    assert C_ is not None
    n, m = A_.shape[0], H_.shape[1]
    G = as_square_matrix(Gamma, "Gamma", size=n)
    Y_ = as_matrix(Y, "Y", rows=n, cols=C_.shape[0])
    Q_ = as_square_matrix(Q, "Q", size=n)
    e = check_finite_scalar(eps, "eps")
    u = check_positive(U, "U", allow_zero=True)
    top = G @ A_ + A_.T @ G - Y_ @ C_ - C_.T @ Y_.T + e * u**2 * np.eye(n) + Q_
    return np.block([[top, G @ H_], [H_.T @ G, -e * np.eye(m)]])


def check_q_above_identity(Q: ArrayLike, *, tol: float = DEFAULT_MARGIN) -> InequalityCheck:
    """``Q - I > 0``: not stated in Theorem 1 but needed in step (40) of its proof.

    The proof bounds ``V' <= ... - sum_i x~_i^T (Q - I) x~_i``: the Young step (32)
    produced ``+ x~^T x~``, which only ``Q > I`` absorbs.
    """
    Q_ = as_square_matrix(Q, "Q")
    return check_definite(
        _sym(Q_) - np.eye(Q_.shape[0]),
        "Q - I > 0 (unstated in Thm 1; needed by proof step (40))",
        sense="pos",
        tol=tol,
    )


def check_condition14(
    A: ArrayLike,
    C: ArrayLike,
    H: ArrayLike,
    L_ob: ArrayLike,
    Gamma: ArrayLike,
    Q: ArrayLike,
    eps: float,
    U: float,
    *,
    require_q_above_identity: bool = True,
    tol: float = DEFAULT_MARGIN,
) -> Certificate:
    """Check Arsal et al. (2024), eq. (14), for given ``(L_ob, Gamma, Q, eps)`` without a solver.

    Checks: (14) ``< 0``, ``Gamma > 0``, ``Q > 0``, ``eps > 0``; and, flagged by its
    name, ``Q > I`` (the unstated requirement of proof step (40)), unless
    ``require_q_above_identity=False``.  Each matrix check needs an eigenvalue margin
    above ``tol``.
    """
    M = condition14_matrix(A, C, H, L_ob, Gamma, Q, eps, U)
    cert = Certificate()
    cert.add(check_definite(M, "(14)", sense="neg", tol=tol))
    cert.add(check_definite(_sym(np.asarray(Gamma, dtype=float)), "Gamma > 0", sense="pos", tol=tol))
    cert.add(check_definite(_sym(np.asarray(Q, dtype=float)), "Q > 0", sense="pos", tol=tol))
    cert.add_scalar("eps > 0", float(eps), 0.0)
    if require_q_above_identity:
        cert.add(check_q_above_identity(Q, tol=tol))
    return cert


# ---------------------------------------------------------------------------
# Condition (15) and LMI (45)
# ---------------------------------------------------------------------------


def condition15_matrix(
    A: ArrayLike, B: ArrayLike, H: ArrayLike, P: ArrayLike, data: ControllerLMIData
) -> FloatArray:
    """Left side of Arsal et al. (2024), eq. (15) (reconstructed signs, notes e):

    ``A^T P + P A - kappa P B B^T P + zeta_M Lambda P^2 + zeta_M P H H^T P + U^2 zeta_m^-1 I``,

    which Theorem 1 requires to be ``<= -theta I``.
    """
    A_, H_, _, B_ = _plant_AHC(A, H, None, B)
    assert B_ is not None
    n = A_.shape[0]
    P_ = as_square_matrix(P, "P", size=n)
    d = data
    M = (
        A_.T @ P_
        + P_ @ A_
        - d.kappa * P_ @ B_ @ B_.T @ P_
        + d.zeta_max * d.Lambda * P_ @ P_
        + d.zeta_max * P_ @ H_ @ H_.T @ P_
        + d.U**2 / d.zeta_min * np.eye(n)
    )
    return _sym(M)


def check_condition15(
    A: ArrayLike,
    B: ArrayLike,
    H: ArrayLike,
    P: ArrayLike,
    theta: float,
    data: ControllerLMIData,
    *,
    tol: float = DEFAULT_MARGIN,
) -> Certificate:
    """Check Arsal et al. (2024), eq. (15), ``LHS <= -theta I``, for given ``(P, theta)``.

    Checked as ``LHS + theta I < 0`` with margin ``tol`` (conservative: the
    non-strict (15) is implied), plus ``P > 0`` and ``theta > 0``.
    """
    M = condition15_matrix(A, B, H, P, data)
    th = check_finite_scalar(theta, "theta")
    cert = Certificate()
    cert.add(check_definite(M + th * np.eye(M.shape[0]), "(15) LHS + theta I", sense="neg", tol=tol))
    cert.add(check_definite(_sym(np.asarray(P, dtype=float)), "P > 0", sense="pos", tol=tol))
    cert.add_scalar("theta > 0", th, 0.0)
    return cert


def lmi45_matrix(
    A: ArrayLike,
    B: ArrayLike,
    H: ArrayLike,
    S: ArrayLike,
    theta_bar: float,
    data: ControllerLMIData,
    *,
    form: Form = "congruence",
) -> FloatArray:
    """Arsal et al. (2024), eq. (45), ``Phi = S A^T + A S - kappa B B^T + zeta_M Lambda I``.

    * ``form="printed"`` -- the layout parsed from the paper (notes e):
      ``[[Phi, zeta_M H, U I, S], [*, -I, 0, 0], [*, *, -zeta_m I, 0], [*, *, *, -thetabar I]]``,
      Schur complement ``Phi + zeta_M^2 H H^T + U^2 zeta_m^-1 I + theta S^2``;
    * ``form="congruence"`` -- the exact congruence of (15) by ``S = P^-1``:
      ``[[Phi, zeta_M H, U S, S], [*, -zeta_M I, 0, 0], [*, *, -zeta_m I, 0], [*, *, *, -thetabar I]]``,
      Schur complement ``Phi + zeta_M H H^T + U^2 zeta_m^-1 S^2 + theta S^2 = S (LHS(15) + theta I) S``.

    The printed form differs in two blocks (``-I`` for ``-zeta_M I``, ``U I`` for ``U S``)
    and is not equivalent to (15).
    """
    _check_form(form)
    A_, H_, _, B_ = _plant_AHC(A, H, None, B)
    assert B_ is not None
    n, m = A_.shape[0], H_.shape[1]
    S_ = as_square_matrix(S, "S", size=n)
    tb = check_finite_scalar(theta_bar, "theta_bar")
    d = data
    I, Z = np.eye(n), np.zeros
    Phi = S_ @ A_.T + A_ @ S_ - d.kappa * B_ @ B_.T + d.zeta_max * d.Lambda * I
    if form == "printed":
        c13, c22 = d.U * I, -np.eye(m)
    else:
        c13, c22 = d.U * S_, -d.zeta_max * np.eye(m)
    M = np.block(
        [
            [Phi, d.zeta_max * H_, c13, S_],
            [d.zeta_max * H_.T, c22, Z((m, n)), Z((m, n))],
            [c13.T, Z((n, m)), -d.zeta_min * I, Z((n, n))],
            [S_.T, Z((n, m)), Z((n, n)), -tb * I],
        ]
    )
    return M


def lmi45_schur_complement(
    A: ArrayLike,
    B: ArrayLike,
    H: ArrayLike,
    S: ArrayLike,
    theta_bar: float,
    data: ControllerLMIData,
    *,
    form: Form = "congruence",
) -> FloatArray:
    """The Schur complement of (45) w.r.t. its three negative diagonal blocks (see :func:`lmi45_matrix`)."""
    _check_form(form)
    A_, H_, _, B_ = _plant_AHC(A, H, None, B)
    assert B_ is not None
    n = A_.shape[0]
    S_ = as_square_matrix(S, "S", size=n)
    tb = check_positive(theta_bar, "theta_bar")
    d = data
    Phi = S_ @ A_.T + A_ @ S_ - d.kappa * B_ @ B_.T + d.zeta_max * d.Lambda * np.eye(n)
    if form == "printed":
        extra = d.zeta_max**2 * H_ @ H_.T + d.U**2 / d.zeta_min * np.eye(n)
    else:
        extra = d.zeta_max * H_ @ H_.T + d.U**2 / d.zeta_min * S_ @ S_
    return _sym(Phi + extra + S_ @ S_ / tb)


def check_theorem1(
    A: ArrayLike,
    B: ArrayLike,
    C: ArrayLike,
    H: ArrayLike,
    *,
    laplacian: ArrayLike,
    mu: float,
    U: float,
    L_ob: ArrayLike,
    Gamma: ArrayLike,
    Q: ArrayLike,
    eps: float,
    P: ArrayLike,
    theta: float,
    normalization: Literal["sum", "max", "l2"] = "l2",
    a: float | None = None,
    tol: float = DEFAULT_MARGIN,
) -> Certificate:
    """All conditions of Arsal et al. (2024), Theorem 1, for given matrices: (14), (15), mu range, Q > I.

    Raises ``ValueError`` for a graph that is not strongly connected, ``mu`` outside
    ``(0, mu_bound)`` or a non-observable ``(A, C)`` (Assumptions 1-2).
    """
    check_observable(A, C)
    const = theorem1_constants(laplacian, mu, L_ob, C, normalization=normalization, a=a)
    cert = check_condition14(A, C, H, L_ob, Gamma, Q, eps, U, tol=tol)
    c15 = check_condition15(A, B, H, P, theta, const.lmi_data(U), tol=tol)
    cert.extend(c15.checks)
    cert.scalars.extend(c15.scalars)
    cert.add_scalar("kappa > 0", const.kappa, 0.0)
    return cert


# ---------------------------------------------------------------------------
# Observer synthesis (44) and published observer gains
# ---------------------------------------------------------------------------


@dataclass
class ObserverDesign:
    """Result of the observer LMI: ``L_ob = Gamma^-1 Y`` and its certificate in the (14) form."""

    L_ob: FloatArray
    Gamma: FloatArray
    Y: FloatArray
    Q: FloatArray
    eps: float
    U: float
    certificate: Certificate
    report: SolveReport | None = None


def _observer_problem(
    A: FloatArray,
    C: FloatArray,
    H: FloatArray,
    U: float,
    *,
    L_ob: FloatArray | None,
    q_lower: float,
    gamma_lower: float | None,
    objective: str,
    margin: float,
    y_bound: float | None = None,
) -> tuple[Any, dict[str, Any]]:
    import cvxpy as cp

    n, m, r = A.shape[0], H.shape[1], C.shape[0]
    G = cp.Variable((n, n), symmetric=True, name="Gamma")
    Q = cp.Variable((n, n), symmetric=True, name="Q")
    e = cp.Variable(name="eps")
    Y = cp.Variable((n, r), name="Y") if L_ob is None else None
    In, Im = np.eye(n), np.eye(m)
    GLC = (Y @ C) if Y is not None else (G @ L_ob @ C)
    top = G @ A + A.T @ G - GLC - GLC.T + (U**2) * e * In + Q
    M = cp.bmat([[top, G @ H], [H.T @ G, -e * Im]])
    Ms = (M + M.T) / 2
    cons = [
        Ms << -margin * np.eye(n + m),
        Q >> q_lower * In,
        G >> (margin if gamma_lower is None else gamma_lower) * In,
        e >= margin,
    ]
    if y_bound is not None and Y is not None:
        cons.append(cp.norm(Y, "fro") <= y_bound)
    if objective == "min_Y" and Y is not None:
        obj = cp.Minimize(cp.norm(Y, "fro"))
    elif objective == "feasibility" or Y is None:
        obj = cp.Minimize(0)
    else:
        raise ValueError(f"objective must be 'min_Y' or 'feasibility', got {objective!r}")
    return cp.Problem(obj, cons), {"Gamma": G, "Q": Q, "eps": e, "Y": Y}


def synthesize_observer(
    A: ArrayLike,
    C: ArrayLike,
    H: ArrayLike,
    U: float,
    *,
    q_lower: float = 1.001,
    gamma_lower: float | None = 1.0,
    objective: Literal["min_Y", "feasibility"] = "min_Y",
    backoff: float = 0.05,
    margin: float = LMI_MARGIN,
    tol: float = DEFAULT_MARGIN,
    solver: str = "CLARABEL",
) -> ObserverDesign:
    """Solve the observer LMI, Arsal et al. (2024), eq. (44), and return a certified ``L_ob``.

    Variables ``Gamma = Gamma^T``, ``Y``, ``Q = Q^T``, ``eps``; the strict LMI (44) is
    posed with margin ``margin``.  (44) is homogeneous in ``(Gamma, Y, Q, eps)``, so a
    normalisation is needed: ``Q >= q_lower I`` (the default 1.001 also meets the
    unstated ``Q > I``; pass e.g. ``1e-3`` to ask only ``Q > 0``) and optionally
    ``Gamma >= gamma_lower I``.  ``objective="min_Y"`` looks for a small, well-scaled
    gain in two stages: the minimum ``f*`` of ``||Y||_F``, then a feasible point with
    ``||Y||_F <= (1 + backoff) f*`` (the minimiser itself lies on the LMI's boundary,
    where the solver's round-off decides the sign of the margin); ``"feasibility"``
    takes any feasible point.

    ``L_ob = Gamma^-1 Y`` is then re-checked in the (14) form with plain numpy
    (:func:`check_condition14`), with the ``Q > I`` check if ``q_lower > 1``.

    Raises ``ValueError`` for non-observable ``(A, C)`` (PBH), :class:`InfeasibleError`
    (reason: no ``L_ob`` achieves ``||(sI - A + L_ob C)^-1 H||_inf < 1/U``, the
    bounded-real form of (44)) and :class:`SynthesisError` for an inaccurate solve or a
    failed certificate.
    """
    A_, H_, C_, _ = _plant_AHC(A, H, C)
    assert C_ is not None
    check_observable(A_, C_)
    u = check_positive(U, "U", allow_zero=True)
    q_lower = check_positive(q_lower, "q_lower")
    if gamma_lower is not None:
        gamma_lower = check_positive(gamma_lower, "gamma_lower")
    if objective not in ("min_Y", "feasibility"):
        raise ValueError(f"objective must be 'min_Y' or 'feasibility', got {objective!r}")
    backoff = check_positive(backoff, "backoff")
    reason = (
        f"equivalently (bounded-real lemma) no L_ob gives A - L_ob C Hurwitz with "
        f"||(sI - A + L_ob C)^-1 H||_inf < 1/U = {1 / u if u > 0 else np.inf:.6g}"
    )
    y_bound: float | None = None
    if objective == "min_Y":
        # stage 1: the smallest ||Y||_F.  Its optimum sits on the boundary of the LMI
        # (margin exactly `margin`, up to solver accuracy), so it is not certified itself.
        prob1, var1 = _observer_problem(
            A_, C_, H_, u, L_ob=None, q_lower=q_lower, gamma_lower=gamma_lower,
            objective="min_Y", margin=margin,
        )  # fmt: skip
        try:
            rep1 = solve_checked(
                prob1, solver=solver, what="observer LMI (44), min ||Y||", accept_inaccurate=True
            )
        except InfeasibleError as exc:
            raise InfeasibleError(str(exc), reason=reason) from exc
        f_star = float(rep1.value if rep1.value is not None else np.linalg.norm(var1["Y"].value))
        y_bound = (1.0 + backoff) * f_star + backoff * margin
    # stage 2 (or the only stage): a feasible point, with ||Y||_F <= (1 + backoff) f*
    # after stage 1 -- the interior-point iterate of a feasibility problem stays
    # inside the LMI, away from its boundary.
    prob, var = _observer_problem(
        A_, C_, H_, u, L_ob=None, q_lower=q_lower, gamma_lower=gamma_lower,
        objective="feasibility", margin=margin, y_bound=y_bound,
    )  # fmt: skip
    try:
        rep = solve_checked(prob, solver=solver, what="observer LMI (44)")
    except InfeasibleError as exc:
        raise InfeasibleError(str(exc), reason=reason) from exc
    G = _sym(np.asarray(var["Gamma"].value))
    Y = np.asarray(var["Y"].value)
    Qv = _sym(np.asarray(var["Q"].value))
    eps = float(np.asarray(var["eps"].value))
    Lob = np.linalg.solve(G, Y)
    cert = check_condition14(
        A_, C_, H_, Lob, G, Qv, eps, u, require_q_above_identity=q_lower > 1.0, tol=tol
    )
    if not cert.valid:
        raise SynthesisError(f"observer LMI (44) solution fails its certificate: {cert.failures()}")
    return ObserverDesign(Lob, G, Y, Qv, eps, u, cert, rep)


@dataclass(frozen=True)
class ObserverGainAnalysis:
    """A given observer gain: spectrum of ``A_c = A - L_ob C`` and the ``U`` it tolerates.

    (14) holds for some ``Gamma, Q > 0, eps > 0`` iff ``A_c`` is Hurwitz and
    ``U ||(sI - A_c)^-1 H||_inf < 1`` (bounded-real lemma), i.e. iff ``U < U_sup``.
    """

    eigenvalues: np.ndarray
    hurwitz: bool
    spectral_abscissa: float
    hinf: float
    peak_frequency: float
    U_sup: float


def _require_bounded_real(an: ObserverGainAnalysis, u: float) -> None:
    """Raise :class:`InfeasibleError` when (14) cannot hold for the fixed L_ob analysed in ``an``.

    (14) with L_ob fixed is feasible iff ``A - L_ob C`` is Hurwitz and
    ``U ||(sI - A_c)^-1 H||_inf < 1`` (bounded-real lemma).
    """
    if not an.hurwitz:
        raise InfeasibleError(
            "(14) is infeasible for this L_ob",
            reason=f"A - L_ob C is not Hurwitz (max Re eig = {an.spectral_abscissa:.6g})",
        )
    if u * an.hinf >= 1.0:
        raise InfeasibleError(
            "(14) is infeasible for this L_ob",
            reason=(
                f"U ||(sI - A_c)^-1 H||_inf = {u:.6g} * {an.hinf:.6g} = {u * an.hinf:.6g} >= 1 "
                f"(bounded-real lemma; U must be < {an.U_sup:.6g})"
            ),
        )


def analyze_observer_gain(
    A: ArrayLike, C: ArrayLike, H: ArrayLike, L_ob: ArrayLike
) -> ObserverGainAnalysis:
    """For a given ``L_ob``: is ``A - L_ob C`` Hurwitz, and the largest ``U`` for (14).

    Arsal et al. (2024), eq. (14) with ``L_ob`` fixed reads, after dividing by ``eps``
    (``X = Gamma / eps``), ``[[X A_c + A_c^T X + U^2 I + Q/eps, X H], [*, -I]] < 0``.
    ``Q/eps > 0`` can be taken arbitrarily small, so by the bounded-real lemma for
    ``G(s) = U (sI - A_c)^-1 H`` it is feasible iff ``A_c`` is Hurwitz and
    ``U ||(sI - A_c)^-1 H||_inf < 1``; ``Q > I`` is then reached by scaling
    ``(Gamma, Q, eps)``.  Hence ``U_sup = 1 / ||(sI - A_c)^-1 H||_inf``
    (0 if ``A_c`` is not Hurwitz).
    """
    A_, H_, C_, _ = _plant_AHC(A, H, C)
    assert C_ is not None
    Lob = as_matrix(L_ob, "L_ob", rows=A_.shape[0], cols=C_.shape[0])
    Ac = A_ - Lob @ C_
    ev = np.linalg.eigvals(Ac)
    absc = float(np.max(ev.real))
    if absc >= 0:
        return ObserverGainAnalysis(ev, False, absc, np.inf, np.nan, 0.0)
    g, w = hinf_norm_peak(Ac, H_, np.eye(A_.shape[0]))
    return ObserverGainAnalysis(ev, True, absc, g, w, np.inf if g == 0 else 1.0 / g)


def bounded_real_certificate(
    A: ArrayLike,
    C: ArrayLike,
    H: ArrayLike,
    L_ob: ArrayLike,
    U: float,
    *,
    q_lower: float = 1.001,
    tol: float = DEFAULT_MARGIN,
) -> ObserverDesign:
    """Solver-free ``(Gamma, Q, eps)`` for a given ``L_ob`` in (14), from a Riccati equation.

    Constructive half of the bounded-real lemma behind :func:`analyze_observer_gain`:
    if ``A_c = A - L_ob C`` is Hurwitz and ``U gamma < 1`` (``gamma = ||(sI - A_c)^-1 H||_inf``),
    put ``delta = (1/gamma^2 - U^2) / 2`` and let ``X > 0`` be the stabilising solution of

        A_c^T X + X A_c + X H H^T X + (U^2 + delta) I = 0

    (``scipy.linalg.solve_continuous_are`` with ``R = -I``; it exists because
    ``sqrt(U^2 + delta) gamma < 1``).  Then ``Gamma = X``, ``eps = 1``, ``Q = delta/2 I``
    make the Schur complement of (14) equal ``-delta/2 I``; scaling all three by
    ``c >= 2 q_lower / delta`` gives ``Q >= q_lower I`` (so ``Q > I``), and ``c`` is
    raised further if needed for an eigenvalue margin of at least 1e-3.  The result is
    re-checked by :func:`check_condition14`.

    Raises :class:`InfeasibleError` (with the numbers) if ``A_c`` is not Hurwitz or
    ``U gamma >= 1`` -- then (14) is infeasible, see :func:`analyze_observer_gain` --
    and :class:`SynthesisError` if the Riccati solution fails its certificate
    (``U gamma`` too close to 1 for double precision).
    """
    A_, H_, C_, _ = _plant_AHC(A, H, C)
    assert C_ is not None
    n, m = A_.shape[0], H_.shape[1]
    Lob = as_matrix(L_ob, "L_ob", rows=n, cols=C_.shape[0])
    u = check_positive(U, "U", allow_zero=True)
    q_lower = check_positive(q_lower, "q_lower")
    an = analyze_observer_gain(A_, C_, H_, Lob)
    _require_bounded_real(an, u)
    Ac = A_ - Lob @ C_
    delta = (1.0 / an.hinf**2 - u**2) / 2.0 if an.hinf > 0 else 1.0
    try:
        X = sla.solve_continuous_are(Ac, H_, (u**2 + delta) * np.eye(n), -np.eye(m))
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise SynthesisError(f"bounded-real Riccati equation not solvable: {exc}") from exc
    X = _sym(X)
    M1 = condition14_matrix(A_, C_, H_, Lob, X, delta / 2.0 * np.eye(n), 1.0, u)
    lam1 = float(np.linalg.eigvalsh(M1)[-1])
    if not lam1 < 0:
        raise SynthesisError(
            f"bounded-real Riccati solution does not satisfy (14) (lambda_max = {lam1:.3e}); "
            f"U gamma = {u * an.hinf:.12g} is too close to 1 for double precision"
        )
    # (14) is homogeneous in (Gamma, Q, eps): scale so that Q >= q_lower I and the
    # eigenvalue margin is >= 1e-3 (an absolute margin, like the certificate's tol).
    c = max(2.0 * q_lower / delta, 1e-3 / -lam1)
    G, Qv, eps = c * X, c * delta / 2.0 * np.eye(n), c
    cert = check_condition14(
        A_, C_, H_, Lob, G, Qv, eps, u, require_q_above_identity=q_lower > 1.0, tol=tol
    )
    if not cert.valid:
        raise SynthesisError(f"Riccati certificate for (14) fails its check: {cert.failures()}")
    return ObserverDesign(Lob, G, G @ Lob, Qv, eps, u, cert, None)


def certify_observer_gain(
    A: ArrayLike,
    C: ArrayLike,
    H: ArrayLike,
    L_ob: ArrayLike,
    U: float,
    *,
    q_lower: float = 1.001,
    precheck: bool = True,
    margin: float = LMI_MARGIN,
    tol: float = DEFAULT_MARGIN,
    solver: str = "CLARABEL",
) -> ObserverDesign:
    """Find ``Gamma, Q, eps`` for which a *given* ``L_ob`` satisfies (14) (Arsal et al. (2024)).

    With ``precheck`` the bounded-real criterion of :func:`analyze_observer_gain` is
    evaluated first and a violation raises :class:`InfeasibleError` with the numbers
    (no solve); without it the LMI solver decides (used to cross-check the criterion).
    """
    A_, H_, C_, _ = _plant_AHC(A, H, C)
    assert C_ is not None
    Lob = as_matrix(L_ob, "L_ob", rows=A_.shape[0], cols=C_.shape[0])
    u = check_positive(U, "U", allow_zero=True)
    if precheck:
        _require_bounded_real(analyze_observer_gain(A_, C_, H_, Lob), u)
    prob, var = _observer_problem(
        A_, C_, H_, u, L_ob=Lob, q_lower=q_lower, gamma_lower=None,
        objective="feasibility", margin=margin,
    )  # fmt: skip
    rep = solve_checked(prob, solver=solver, what="condition (14) with L_ob fixed")
    G = _sym(np.asarray(var["Gamma"].value))
    Qv = _sym(np.asarray(var["Q"].value))
    eps = float(np.asarray(var["eps"].value))
    cert = check_condition14(
        A_, C_, H_, Lob, G, Qv, eps, u, require_q_above_identity=q_lower > 1.0, tol=tol
    )
    if not cert.valid:
        raise SynthesisError(f"(14) solution fails its certificate: {cert.failures()}")
    return ObserverDesign(Lob, G, G @ Lob, Qv, eps, u, cert, rep)


# ---------------------------------------------------------------------------
# The analytic obstruction for (45) / (15)
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Obstruction:
    """An analytic certificate that (45) (hence (15)) is infeasible for *every* ``S > 0``.

    ``value`` is ``lambda_max(W^* M0 W)`` over the worst critical eigenvalue ``lam``
    of ``A`` (``W``: orthonormal basis of ``ker(A^T - lam I)``, ``M0`` the
    ``S``-independent part, see :func:`controller_lmi_obstruction`); ``obstructed``
    is ``value >= 0``; ``w`` the witness direction; ``terms`` the three numbers
    ``w^* (zeta_M Lambda I) w``, ``w^* (nonlinearity term) w``, ``kappa ||B^T w||^2``.
    """

    obstructed: bool
    form: str
    value: float
    eigenvalue: complex | None
    w: np.ndarray | None
    terms: dict[str, float] = field(default_factory=dict)
    reason: str = ""


def _critical_eigenspaces(A: FloatArray) -> list[tuple[complex, FloatArray | np.ndarray]]:
    """``(lam, W)`` for each eigenvalue of ``A`` with ``Re lam >= 0``: W spans ker(A^T - lam I)."""
    n = A.shape[0]
    scale = max(1.0, float(np.linalg.norm(A, 2)))
    ev = np.linalg.eigvals(A)
    # cluster eigenvalues: a Jordan chain's eigenvalues are computed with an error
    # ~ eps^(1/k); 1e-6 relative groups them without merging distinct grid values.
    clusters: list[list[complex]] = []
    for lam in ev:
        for cl in clusters:
            if abs(cl[0] - lam) < 1e-6 * scale:
                cl.append(lam)
                break
        else:
            clusters.append([lam])
    out: list[tuple[complex, FloatArray | np.ndarray]] = []
    for cl in clusters:
        lam = complex(np.mean(cl))
        if lam.real < -1e-9 * scale:
            continue
        if abs(lam.imag) < 1e-9 * scale:
            lam = complex(lam.real, 0.0)
        if lam.imag < 0:
            continue  # the conjugate pair gives the conjugate subspace, same Hermitian bound
        M = A.T - lam * np.eye(n)
        W = sla.null_space(M, rcond=1e-8)
        if W.size:
            out.append((lam, W if lam.imag != 0 else np.real(W)))
    return out


def controller_lmi_obstruction(
    A: ArrayLike,
    B: ArrayLike,
    H: ArrayLike,
    data: ControllerLMIData,
    *,
    form: Form = "congruence",
) -> Obstruction:
    """Analytic infeasibility test for Arsal et al. (2024), eqs. (45)/(15), valid for every ``S``.

    **Statement.**  Let ``lam`` be an eigenvalue of ``A`` with ``Re lam >= 0`` and
    ``w != 0`` with ``A^T w = lam w``.  Then for every ``S > 0`` and ``theta > 0``

        w^* (S A^T + A S) w = 2 Re(lam) w^* S w >= 0,

    and the Schur complement ``Sc(S)`` of (45) (:func:`lmi45_schur_complement`) satisfies
    ``w^* Sc(S) w >= w^* M0 w`` with the ``S``-independent

    * congruence form: ``M0 = zeta_M Lambda I + zeta_M H H^T - kappa B B^T``
      (the dropped terms ``(U^2/zeta_m + theta) S^2`` are PSD);
    * printed form: ``M0 = zeta_M Lambda I + zeta_M^2 H H^T + U^2 zeta_m^-1 I - kappa B B^T``.

    (45) ``< 0`` implies ``Sc(S) < 0``, so it **requires** ``W^* M0 W < 0`` on every such
    eigenspace ``W = ker(A^T - lam I)``; if ``lambda_max(W^* M0 W) >= 0`` the LMI is
    infeasible for all ``S``, and (15) for all ``P`` (congruence form; (15) is
    congruent to it).  The unstable and critical modes of ``A`` must be dominated by
    the consensus term ``kappa B B^T`` alone.  (Only *necessary*: passing the test
    does not make (45) feasible.)

    For ``A = [[0, I], [0, 0]]``, ``B = H = [0; I]`` (double integrator): ``lam = 0``,
    ``ker A^T`` = velocity directions, ``B^T w = H^T w = w``, and the condition is
    ``kappa > zeta_M (Lambda + 1)`` (congruence) or
    ``kappa > zeta_M Lambda + zeta_M^2 + U^2 / zeta_m`` (printed).

    Returns an :class:`Obstruction` (``obstructed=False`` with a reason if ``A`` has no
    eigenvalue with ``Re >= 0``, or if the test passes).
    """
    _check_form(form)
    A_, H_, _, B_ = _plant_AHC(A, H, None, B)
    assert B_ is not None
    n = A_.shape[0]
    d = data
    lam_I = d.zeta_max * d.Lambda * np.eye(n)
    if form == "congruence":
        nl = d.zeta_max * H_ @ H_.T
        nl_name = "zeta_M H H^T"
    else:
        nl = d.zeta_max**2 * H_ @ H_.T + d.U**2 / d.zeta_min * np.eye(n)
        nl_name = "zeta_M^2 H H^T + U^2/zeta_m I"
    kb = d.kappa * B_ @ B_.T
    M0 = lam_I + nl - kb
    spaces = _critical_eigenspaces(A_)
    if not spaces:
        return Obstruction(
            False, form, -np.inf, None, None, {},
            "A has no eigenvalue with Re >= 0: every direction of (45) depends on S",
        )  # fmt: skip
    best: tuple[float, complex, np.ndarray] | None = None
    for lam, W in spaces:
        Mw = W.conj().T @ M0 @ W
        vals, vecs = np.linalg.eigh((Mw + Mw.conj().T) / 2)
        v = float(vals[-1])
        if best is None or v > best[0]:
            best = (v, lam, W @ vecs[:, -1])
    assert best is not None
    value, lam, w = best
    terms = {
        "zeta_M Lambda ||w||^2": float(np.real(w.conj() @ lam_I @ w)),
        f"w^* ({nl_name}) w": float(np.real(w.conj() @ nl @ w)),
        "kappa ||B^T w||^2": float(np.real(w.conj() @ kb @ w)),
    }
    obstructed = value >= 0.0
    lam_txt = f"{lam.real:.4g}" if lam.imag == 0 else f"{lam:.4g}"
    if obstructed:
        reason = (
            f"(45, {form} form) is infeasible for every S > 0: for A^T w = {lam_txt} w "
            f"(||w|| = 1) the S-independent part w^* M0 w = {value:.6g} >= 0, i.e. "
            f"kappa ||B^T w||^2 = {terms['kappa ||B^T w||^2']:.6g} does not exceed "
            f"zeta_M Lambda + w^*({nl_name})w = "
            f"{terms['zeta_M Lambda ||w||^2'] + terms[f'w^* ({nl_name}) w']:.6g}"
        )
    else:
        reason = (
            f"no obstruction: on every eigenspace of A^T with Re lam >= 0 the S-independent "
            f"part is negative (worst {value:.6g} at lam = {lam_txt})"
        )
    return Obstruction(obstructed, form, value, lam, w, terms, reason)


# ---------------------------------------------------------------------------
# Controller synthesis (45)
# ---------------------------------------------------------------------------


@dataclass
class ControllerDesign:
    """Result of the controller LMI: ``S``, ``P = S^-1``, ``K = mu B^T P``, ``theta = 1/thetabar``.

    ``certificate`` holds the (45) check in the solved form, ``S > 0``, and the (15)
    check at ``P = S^-1`` -- which for the printed form can fail even when (45) holds
    (then ``theorem1_holds`` is False and ``certificate.valid`` too).
    """

    S: FloatArray
    P: FloatArray
    K: FloatArray
    theta_bar: float
    theta: float
    form: str
    certificate: Certificate
    theorem1_holds: bool
    report: SolveReport | None = None


def synthesize_controller(
    A: ArrayLike,
    B: ArrayLike,
    H: ArrayLike,
    data: ControllerLMIData,
    mu: float,
    *,
    form: Form = "congruence",
    objective: Literal["feasibility", "min_theta_bar"] = "feasibility",
    backoff: float = 0.05,
    check_obstruction: bool = True,
    margin: float = LMI_MARGIN,
    tol: float = DEFAULT_MARGIN,
    solver: str = "CLARABEL",
) -> ControllerDesign:
    """Solve Arsal et al. (2024), eq. (45), for ``S > 0, thetabar > 0``; ``K = mu B^T S^-1``.

    ``form`` chooses the printed LMI or the exact congruence of (15) (see
    :func:`lmi45_matrix`).  With ``check_obstruction`` the analytic test
    :func:`controller_lmi_obstruction` runs first and, if it proves infeasibility,
    :class:`InfeasibleError` is raised with its reason (no solve).  A solver verdict
    "infeasible" is re-raised with the obstruction test's outcome as the reason.
    ``objective="min_theta_bar"`` (largest ``theta``) solves in two stages, the minimum
    ``tb*`` and then a feasible point with ``thetabar <= (1 + backoff) tb*``, so the
    certified point is interior rather than on the LMI's boundary.

    The solution is certified without the solver: (45) in the solved form, ``S > 0``,
    and (15) at ``P = S^-1``, ``theta = 1/thetabar``.  A printed-form solution that
    fails (15) is returned with ``theorem1_holds=False`` (not raised): it is the
    evidence that the printed LMI is not sufficient.
    """
    import cvxpy as cp

    _check_form(form)
    A_, H_, _, B_ = _plant_AHC(A, H, None, B)
    assert B_ is not None
    mu_f = check_positive(mu, "mu")
    backoff = check_positive(backoff, "backoff")
    n, m = A_.shape[0], H_.shape[1]
    obs = controller_lmi_obstruction(A_, B_, H_, data, form=form)
    if check_obstruction and obs.obstructed:
        raise InfeasibleError(f"controller LMI (45, {form} form) is infeasible", reason=obs.reason)
    d = data
    S = cp.Variable((n, n), symmetric=True, name="S")
    tb = cp.Variable(name="theta_bar")
    I = np.eye(n)
    Phi = S @ A_.T + A_ @ S - d.kappa * B_ @ B_.T + d.zeta_max * d.Lambda * I
    if form == "printed":
        c13: Any = d.U * I
        c22 = -np.eye(m)
    else:
        c13 = d.U * S
        c22 = -d.zeta_max * np.eye(m)
    M = cp.bmat(
        [
            [Phi, d.zeta_max * H_, c13, S],
            [d.zeta_max * H_.T, c22, np.zeros((m, n)), np.zeros((m, n))],
            [c13.T, np.zeros((n, m)), -d.zeta_min * I, np.zeros((n, n))],
            [S, np.zeros((n, m)), np.zeros((n, n)), -tb * I],
        ]
    )
    Ms = (M + M.T) / 2
    cons = [Ms << -margin * np.eye(3 * n + m), S >> margin * I, tb >= margin]
    if objective not in ("feasibility", "min_theta_bar"):
        raise ValueError(f"objective must be 'feasibility' or 'min_theta_bar', got {objective!r}")
    what = f"controller LMI (45, {form} form)"
    try:
        if objective == "min_theta_bar":
            # stage 1: the smallest thetabar (largest theta); its optimum lies on the LMI
            # boundary, so stage 2 takes a feasible point with thetabar <= (1 + backoff) tb*
            rep1 = solve_checked(
                cp.Problem(cp.Minimize(tb), cons), solver=solver, what=what, accept_inaccurate=True
            )
            assert rep1.value is not None
            cons = cons + [tb <= (1.0 + backoff) * rep1.value + backoff * margin]
        rep = solve_checked(cp.Problem(cp.Minimize(0), cons), solver=solver, what=what)
    except InfeasibleError as exc:
        why = obs.reason if obs.obstructed else f"no analytic reason found ({obs.reason})"
        raise InfeasibleError(str(exc), reason=why) from exc
    Sv = _sym(np.asarray(S.value))
    tbv = float(np.asarray(tb.value))
    cert = Certificate()
    cert.add(
        check_definite(lmi45_matrix(A_, B_, H_, Sv, tbv, d, form=form), f"(45) {form}", tol=tol)
    )
    cert.add(check_definite(Sv, "S > 0", sense="pos", tol=tol))
    cert.add_scalar("theta_bar > 0", tbv, 0.0)
    P = _sym(np.asarray(np.linalg.inv(Sv), dtype=float))
    # (15) is checked at its own scale: (45) bounds S (LHS + theta I) S, so the margin
    # of LHS + theta I is ~ margin / ||S||^2 and tol is scaled accordingly -- but never
    # below 1e-12 x the size of the terms of (15), the round-off of assembling them.
    lhs_scale = max(1.0, float(np.linalg.norm(condition15_matrix(A_, B_, H_, P, d), 2)))
    tol15 = max(tol / max(1.0, float(np.linalg.norm(Sv, 2)) ** 2), 1e-12 * lhs_scale)
    c15 = check_condition15(A_, B_, H_, P, 1.0 / tbv, d, tol=tol15)
    cert.extend(c15.checks)
    holds = all(c.passed for c in c15.checks)
    if not cert.checks[0].passed or not cert.checks[1].passed:
        raise SynthesisError(f"(45) solution fails its certificate: {cert.failures()}")
    return ControllerDesign(
        Sv, P, mu_f * B_.T @ P, tbv, 1.0 / tbv, form, cert, holds, rep
    )


# ---------------------------------------------------------------------------
# Published consensus gains
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class GainFactorisation:
    """Is ``K = mu B^T P`` for a symmetric ``P > 0``?  The determined and the free part of ``P``.

    With ``B = U1 R`` (QR) and ``U2`` an orthonormal basis of ``range(B)^perp``, in the
    coordinates ``T = [U1, U2]`` the equation fixes ``P~11 = U1^T P U1`` and
    ``P~12 = U1^T P U2`` and leaves ``P~22 = U2^T P U2`` free.  A symmetric ``P > 0``
    exists iff ``P~11`` is symmetric and positive definite (then any
    ``P~22 > P~21 P~11^-1 P~12`` completes it).

    ``asymmetry`` is ``||P~11 - P~11^T|| / ||P~11||`` (0 for an exact factorisation;
    a published, rounded ``K`` gives ~1e-4); ``residual`` the relative
    ``||mu B^T P - K||_F / ||K||_F`` of the closest factorisation (symmetrised ``P~11``).
    """

    factorisable: bool
    asymmetry: float
    residual: float
    P11_tilde: FloatArray
    P12_tilde: FloatArray
    P22_min: FloatArray
    U1: FloatArray
    U2: FloatArray
    lambda_min_P11: float

    def completion(self, P22_tilde: ArrayLike | None = None) -> FloatArray:
        """A full ``P``: ``P~22`` given, or ``2 P22_min + I`` (comfortably inside the cone)."""
        k = self.U2.shape[1]
        P22 = (
            2.0 * self.P22_min + np.eye(k)
            if P22_tilde is None
            else as_square_matrix(P22_tilde, "P22_tilde", size=k)
        )
        T = np.hstack([self.U1, self.U2])
        Pt = np.block([[self.P11_tilde, self.P12_tilde], [self.P12_tilde.T, P22]])
        return _sym(T @ Pt @ T.T)


def factor_consensus_gain(
    K: ArrayLike, B: ArrayLike, mu: float, *, asymmetry_tol: float = 1e-3
) -> GainFactorisation:
    """Decide whether a given ``K`` equals ``mu B^T P`` with ``P = P^T > 0`` (Arsal et al. (2024), Thm 1).

    ``asymmetry_tol`` is the relative asymmetry of the determined block accepted as
    rounding of published digits (1e-3: published gains carry 3-4 significant digits).

    Raises ``ValueError`` if ``B`` does not have full column rank, shapes mismatch, or
    ``mu <= 0``.
    """
    B_ = as_matrix(B, "B")
    n, q = B_.shape
    K_ = as_matrix(K, "K", rows=q, cols=n)
    mu_f = check_positive(mu, "mu")
    U1, R = np.linalg.qr(B_)
    if np.min(np.abs(np.diag(R))) <= 1e-12 * max(1.0, float(np.abs(R).max())):
        raise ValueError("B must have full column rank to factor K = mu B^T P")
    U2 = sla.null_space(B_.T)
    G = np.linalg.solve(R.T, K_ / mu_f)  # = U1^T P
    P11 = G @ U1
    P12 = G @ U2
    asym = float(np.linalg.norm(P11 - P11.T)) / max(float(np.linalg.norm(P11)), 1e-300)
    P11s = _sym(P11)
    lmin = float(np.linalg.eigvalsh(P11s)[0])
    P22_min = _sym(P12.T @ np.linalg.solve(P11s, P12)) if lmin > 0 else np.full((U2.shape[1],) * 2, np.nan)
    Krec = mu_f * R.T @ np.hstack([P11s, P12]) @ np.hstack([U1, U2]).T
    resid = float(np.linalg.norm(Krec - K_)) / max(float(np.linalg.norm(K_)), 1e-300)
    return GainFactorisation(
        factorisable=bool(asym <= asymmetry_tol and lmin > 0),
        asymmetry=asym,
        residual=resid,
        P11_tilde=P11s,
        P12_tilde=P12,
        P22_min=P22_min,
        U1=U1,
        U2=U2,
        lambda_min_P11=lmin,
    )


def consensus_spectral_abscissa(
    A: ArrayLike, B: ArrayLike, K: ArrayLike, laplacian: ArrayLike
) -> float:
    """``max_k max Re eig(A - lambda_k B K)`` over the nonzero Laplacian eigenvalues.

    The linear part of the closed loop with ``u_i = K sum_j a_ij (x_j - x_i)`` is
    ``I (x) A - L (x) B K``; consensus of the linear agents holds iff this is
    negative (for a graph with a spanning tree, the zero eigenvalue being simple).
    """
    A_ = as_square_matrix(A, "A")
    n = A_.shape[0]
    B_ = as_matrix(B, "B", rows=n)
    K_ = as_matrix(K, "K", rows=B_.shape[1], cols=n)
    L = as_square_matrix(laplacian, "laplacian")
    lam = np.linalg.eigvals(L)
    scale = max(1.0, float(np.abs(lam).max()))
    nz = lam[np.abs(lam) > 1e-9 * scale]
    if nz.size != lam.size - 1:
        raise ValueError(
            f"the Laplacian has {lam.size - nz.size} zero eigenvalues; consensus needs exactly one "
            "(a spanning tree)"
        )
    return float(max(np.max(np.linalg.eigvals(A_ - lk * B_ @ K_).real) for lk in nz))
