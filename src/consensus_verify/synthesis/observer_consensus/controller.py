"""Controller synthesis by LMI (45) of Arsal et al. (2024), Theorem 2."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from ..._validation import (
    FloatArray,
    check_positive,
)
from ...certificate import (
    DEFAULT_MARGIN,
    Certificate,
    InfeasibleError,
    SolveReport,
    SynthesisError,
    check_definite,
    solve_checked,
)
from ...verified.assembly import lmi45_enclosure, sym_enclosure
from .common import LMI_MARGIN, Form, _check_form, _plant_AHC, _sym
from .conditions import ControllerLMIData, check_condition15, condition15_matrix, lmi45_matrix
from .obstruction import controller_lmi_obstruction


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
        check_definite(
            lmi45_matrix(A_, B_, H_, Sv, tbv, d, form=form), f"(45) {form}", tol=tol,
            enclosure=lambda: lmi45_enclosure(
                A_, B_, H_, Sv, tbv, d.kappa, d.zeta_max, d.zeta_min, d.Lambda, d.U, form=form
            ),
        )
    )
    cert.add(check_definite(Sv, "S > 0", sense="pos", tol=tol, enclosure=lambda: sym_enclosure(Sv)))
    cert.add_scalar("theta_bar > 0", tbv, 0.0, exact=True)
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
