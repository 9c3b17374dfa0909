"""The constants of Arsal et al. (2024), Theorem 1 and the checks of its conditions (14)/(15) and of the LMIs (44)/(45)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from ..._validation import (
    FloatArray,
    as_matrix,
    as_square_matrix,
    check_finite_scalar,
    check_interval,
    check_positive,
)
from ...certificate import (
    DEFAULT_MARGIN,
    Certificate,
    InequalityCheck,
    Verification,
    check_definite,
)
from ...verified.assembly import condition14_enclosure, condition15_enclosure, sym_enclosure
from .common import Form, _check_form, _plant_AHC, _sym, check_observable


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
        enclosure=lambda: sym_enclosure(Q_, 1.0),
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
    cert.add(check_definite(M, "(14)", sense="neg", tol=tol,
                            enclosure=lambda: condition14_enclosure(A, C, H, L_ob, Gamma, Q, eps, U)))
    cert.add(check_definite(_sym(np.asarray(Gamma, dtype=float)), "Gamma > 0", sense="pos", tol=tol,
                            enclosure=lambda: sym_enclosure(Gamma)))
    cert.add(check_definite(_sym(np.asarray(Q, dtype=float)), "Q > 0", sense="pos", tol=tol,
                            enclosure=lambda: sym_enclosure(Q)))
    cert.add_scalar("eps > 0", float(eps), 0.0, exact=True)
    if require_q_above_identity:
        cert.add(check_q_above_identity(Q, tol=tol))
    return cert


# ---------------------------------------------------------------------------
# Condition (15) and LMI (45)
# ---------------------------------------------------------------------------


def condition15_matrix(
    A: ArrayLike, B: ArrayLike, H: ArrayLike, P: ArrayLike, data: ControllerLMIData
) -> FloatArray:
    """Left side of Arsal et al. (2024), eq. (15) (reconstructed signs; ``reproductions/arsal2024/derivations.md``,
    "Corrected Theorem 1"):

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
    d = data
    cert.add(check_definite(
        M + th * np.eye(M.shape[0]), "(15) LHS + theta I", sense="neg", tol=tol,
        enclosure=lambda: condition15_enclosure(A, B, H, P, th, d.kappa, d.zeta_max, d.zeta_min, d.Lambda, d.U),
    ))
    cert.add(check_definite(_sym(np.asarray(P, dtype=float)), "P > 0", sense="pos", tol=tol,
                            enclosure=lambda: sym_enclosure(P)))
    cert.add_scalar("theta > 0", th, 0.0, exact=True)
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

    * ``form="printed"`` -- the layout parsed from the paper
      (``reproductions/arsal2024/derivations.md``, "Theorem 2 and the (45) obstruction"):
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
    cert.add_scalar("kappa > 0", const.kappa, 0.0, verification=Verification(
        "not-enclosed", None, "",
        "kappa = 2 mu a - mu^2 zeta_M ||L||^2 (and Lambda, zeta, used in (15)) are computed in floating "
        "point from the graph; no enclosure of a(L), ||L|| -- (15) is proved for the computed constants only",
    ))
    return cert
