"""The analytic infeasibility certificate of LMI (45) / condition (15) (Arsal et al. (2024))."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike

from ..._validation import (
    FloatArray,
)
from .common import Form, _check_form, _plant_AHC
from .conditions import ControllerLMIData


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
