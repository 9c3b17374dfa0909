"""Enclosures of the matrix inequalities of Arsal et al. (2024) and of Fan et al.'s Lemma 2.

Each function re-assembles, in :class:`~.intervals.IMat` arithmetic, the *exact*
matrix that the corresponding float function builds from the same float data (the
data are exact; every product and sum carries its rounding bound), so that the
verified Cholesky test decides the inequality for the data as given:

* :func:`condition14_enclosure` -- Arsal et al. (2024), eq. (14)
  (:func:`~consensus_verify.synthesis.observer_consensus.condition14_matrix`);
* :func:`condition15_enclosure` -- eq. (15), ``LHS + theta I``
  (:func:`~consensus_verify.synthesis.observer_consensus.condition15_matrix`);
* :func:`lmi45_enclosure` -- LMI (45), both forms
  (:func:`~consensus_verify.synthesis.observer_consensus.lmi45_matrix`);
* :func:`sym_enclosure` -- ``(X + X^T)/2 - c I`` (``Gamma > 0``, ``Q > I``, ``P > 0``...);
* :func:`lemma2_enclosure` -- Fan et al., Lemma 2: ``(Psi^T P Psi - alpha^-2 P) / p``.

The scalars ``kappa``, ``zeta_M``, ``zeta_m``, ``Lambda``, ``U``, ``eps``, ``theta``
are taken as the given floats (the inequality is proved for those values).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

from ..certificate import Verification
from .intervals import IMat, Iv, iv_log

__all__ = [
    "condition14_enclosure",
    "condition15_enclosure",
    "lemma2_enclosure",
    "lemma2_rate_verification",
    "lemma2_verifier",
    "lmi45_enclosure",
    "sym_enclosure",
]


def _f(x: ArrayLike) -> np.ndarray:
    return np.asarray(x, dtype=float)


def sym_enclosure(X: ArrayLike, shift: float = 0.0) -> IMat:
    """Enclosure of ``(X + X^T)/2 - shift I`` (exact data ``X``, ``shift``)."""
    Xm = _f(X)
    out = IMat(Xm).sym()
    if shift:
        out = out - IMat(np.eye(Xm.shape[0])).scale(Iv.point(shift))
    return out


def condition14_enclosure(
    A: ArrayLike, C: ArrayLike, H: ArrayLike, L_ob: ArrayLike, Gamma: ArrayLike, Q: ArrayLike, eps: float, U: float
) -> IMat:
    """Arsal et al. (2024), eq. (14): ``[[Gamma A_c + A_c^T Gamma + eps U^2 I + Q, Gamma H], [*, -eps I]]``."""
    A_, C_, H_, G = _f(A), _f(C), _f(H), _f(Gamma)
    n, m = A_.shape[0], H_.shape[1]
    Ac = IMat(A_) - IMat(_f(L_ob)) @ C_
    GA = IMat(G) @ Ac
    e = Iv.point(float(eps))
    u = Iv.point(float(U))
    top = GA + Ac.T @ G + IMat(np.eye(n)).scale(e * (u * u)) + IMat(_f(Q))  # Gamma need not be symmetric
    GH = IMat(G) @ H_
    HG = IMat(H_.T) @ G
    return IMat.block([[top, GH], [HG, IMat(np.eye(m)).scale(-e)]])


def condition15_enclosure(
    A: ArrayLike, B: ArrayLike, H: ArrayLike, P: ArrayLike, theta: float,
    kappa: float, zeta_max: float, zeta_min: float, Lambda: float, U: float,
) -> IMat:
    """Arsal et al. (2024), eq. (15) plus ``theta I``:
    ``A^T P + P A - kappa P B B^T P + zeta_M Lambda P^2 + zeta_M P H H^T P + U^2/zeta_m I + theta I``."""
    A_, B_, H_, P_ = _f(A), _f(B), _f(H), _f(P)
    n = A_.shape[0]
    Pi = IMat(P_)
    PB = Pi @ B_
    PH = Pi @ H_
    k, zM, zm, La, u, th = (Iv.point(float(x)) for x in (kappa, zeta_max, zeta_min, Lambda, U, theta))
    I = IMat(np.eye(n))
    M = (
        IMat(A_.T) @ P_
        + Pi @ A_
        - (PB @ (IMat(B_.T) @ P_)).scale(k)
        + (Pi @ P_).scale(zM * La)
        + (PH @ (IMat(H_.T) @ P_)).scale(zM)
        + I.scale(u * u / zm + th)
    )
    return M.sym()


def lmi45_enclosure(
    A: ArrayLike, B: ArrayLike, H: ArrayLike, S: ArrayLike, theta_bar: float,
    kappa: float, zeta_max: float, zeta_min: float, Lambda: float, U: float, form: str = "congruence",
) -> IMat:
    """Arsal et al. (2024), LMI (45), ``"printed"`` or ``"congruence"`` form (see ``lmi45_matrix``)."""
    A_, B_, H_, S_ = _f(A), _f(B), _f(H), _f(S)
    n, m = A_.shape[0], H_.shape[1]
    k, zM, zm, La, u, tb = (Iv.point(float(x)) for x in (kappa, zeta_max, zeta_min, Lambda, U, theta_bar))
    I = IMat(np.eye(n))
    Si = IMat(S_)
    Phi = Si @ A_.T + IMat(A_) @ S_ - (IMat(B_) @ B_.T).scale(k) + I.scale(zM * La)
    if form == "printed":
        c13, c22 = I.scale(u), -IMat(np.eye(m))
    elif form == "congruence":
        c13, c22 = Si.scale(u), IMat(np.eye(m)).scale(-zM)
    else:
        raise ValueError(f"form must be 'printed' or 'congruence', got {form!r}")
    zH = IMat(H_).scale(zM)
    Z = np.zeros
    return IMat.block(
        [
            [Phi, zH, c13, Si],
            [zH.T, c22, Z((m, n)), Z((m, n))],
            [c13.T, Z((n, m)), I.scale(-zm), Z((n, n))],
            [Si.T, Z((n, m)), Z((n, n)), I.scale(-tb)],
        ]
    )


def lemma2_enclosure(Psi: ArrayLike, P: ArrayLike, alpha: float, pscale: float) -> IMat:
    """Fan et al., Lemma 2: ``(Psi^T P Psi - alpha^-2 P) / pscale`` with ``alpha^-2`` and ``1/pscale`` enclosed."""
    Ps, Pm = _f(Psi), _f(P)
    a = Iv.point(1.0) / (Iv.point(float(alpha)) * Iv.point(float(alpha)))
    M = IMat(Ps.T) @ (IMat(Pm) @ Ps) - IMat(Pm).scale(a)
    return M.scale(Iv.point(1.0) / float(pscale)).sym()


def lemma2_verifier(Psi: ArrayLike, P: ArrayLike, alpha: float, pscale: float) -> Callable[[], Verification]:
    """Verification of one Lemma-2 inequality ``Psi^T P Psi - alpha^-2 P < 0`` that also proves ``P > 0``.

    Lemma 2 (Fan et al.) needs ``P > 0``; the float certificate checks it with a
    float Cholesky factorisation only, so the rigorous item is proved only if the
    verified test proves ``P > 0`` as well (its bound is named in the reason).
    """
    Ps, Pm = np.array(Psi, dtype=float), np.array(P, dtype=float)

    def run() -> Verification:
        from .checks import definite_verification
        from .definite import verify_positive_definite

        pres = verify_positive_definite(sym_enclosure(Pm))[0]
        if not pres.proved:
            return Verification("undecided", None, "", f"P > 0 is not proved ({pres.status}: {pres.reason})")
        res = verify_positive_definite(-lemma2_enclosure(Ps, Pm, alpha, pscale))[0]
        v = definite_verification(res)
        return Verification(v.status, v.margin, v.method,
                            (v.reason + "; " if v.reason else "") + f"P > 0 proved (lambda_min >= {pres.lower:.3e})")

    return run


def lemma2_rate_verification(alphas: ArrayLike, rates: ArrayLike, alpha: float | None) -> Verification:
    """``prod alpha_s^{r_s} > alpha`` (``> 1`` if ``alpha`` is ``None``) via interval logarithms.

    With ``x = sum r_s ln alpha_s - ln alpha`` enclosed, ``rate - alpha = alpha (e^x - 1) >= alpha x``,
    so ``alpha * lower(x)`` (``lower(x)`` when ``alpha`` is ``None``) is a rigorous lower bound of the
    float margin ``rate - alpha``.
    """
    a = np.asarray(alphas, dtype=float).ravel()
    r = np.asarray(rates, dtype=float).ravel()
    x = Iv.point(0.0)
    for ai, ri in zip(a, r, strict=True):
        x = x + iv_log(float(ai)) * float(ri)
    al = 1.0 if alpha is None else float(alpha)
    if al <= 0:
        return Verification("undecided", None, "", "alpha <= 0")
    x = x - iv_log(al)
    lower = float(np.nextafter(x.lo * al, -np.inf))
    method = "interval logarithms: alpha (sum r_s ln alpha_s - ln alpha) <= rate - alpha"
    if lower > 0:
        return Verification("proved", lower, method)
    return Verification("undecided", lower, method, "the rigorous lower bound of the log-rate is not positive")
