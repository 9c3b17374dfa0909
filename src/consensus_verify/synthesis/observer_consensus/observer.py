"""Observer synthesis by LMI (44) of Arsal et al. (2024), Theorem 2, and the analysis of published observer gains."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike

from ..._validation import (
    FloatArray,
    as_matrix,
    check_positive,
)
from ...certificate import (
    DEFAULT_MARGIN,
    Certificate,
    InfeasibleError,
    SolveReport,
    SynthesisError,
    solve_checked,
)
from .common import LMI_MARGIN, _plant_AHC, _sym, check_observable
from .conditions import check_condition14, condition14_matrix
from .hinf import hinf_norm_peak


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
