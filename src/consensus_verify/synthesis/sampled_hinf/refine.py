"""Less conservative rates: fix the gain and optimise the Lyapunov matrix (and alternate).

:class:`~consensus_verify.synthesis.sampled_hinf.SampledHinfSynthesis` linearises (E.1) with a
structured slack ``G = [[G11, 0], [G21, G22]]`` and ``L = K G11``; the zero block is what makes
``K`` enter linearly, and it is also what makes the dilated LMI *sufficient only*: a pair
``(K, P)`` accepted by :func:`~consensus_verify.synthesis.sampled_hinf.certify` need not make
it feasible (the slack ``G = P^{-1}`` is not of that structure in general). For a **fixed**
gain no slack is needed: the Schur form of (E.1) is linear in ``P``, and Petersen's lemma
(Fan et al., Lemma 1) for the delay uncertainty ``Psi_1(F) = Psi_1 + Dbar F Ebar(K)`` stays
linear with ``delta = 1/epsilon``::

    [[-(a P - s Ct^T Ct) + delta Eb^T Eb, 0,          Psi^T P, 0       ],
     [0,                                  -s g2 I,    Gt^T P,  0       ],
     [P Psi,                              P Gt,       -P,      P Dbar  ],
     [0,                                  0,          Dbar^T P, -delta I]]  < 0        (R.1)

(``Schur complement of -delta I`` gives ``M0 + delta V^T V + U U^T / delta``, Petersen's bound
with ``epsilon = 1/delta``). For a **fixed** ``P`` the same inequality with the multiplier on
the other side, ``[[M0(K) + epsilon U U^T, V(K)^T], [V(K), -epsilon I]] < 0``, is linear in
``K`` (R.2). ``a = alpha^-2`` multiplies ``P``, so the largest rate is found by bisection on
``log alpha_1`` (a generalised-eigenvalue problem). Alternating (R.1) and (R.2) never lowers
the certified rate (each step starts from the previous feasible point).

Normalisation: (E.1) with supply scale ``s`` and ``P`` is (E.1) with ``c s`` and ``c P`` (any
``c > 0``), so here ``P <= I`` and ``s`` is a variable in ``[S_MIN_FRACTION T, T]``; the
result is certified by :func:`~consensus_verify.synthesis.sampled_hinf.certify` with that
``supply_scale``. The T-scaling congruence of the dilated builder is applied as well
(``row_zeta <- (row_zeta + sum_i w_i row_Psi_i) / sqrt(T)``), an exact congruence.

What this is: a *sufficient* condition, solved exactly for the given ``K`` (R.1) or ``P``
(R.2). An infeasible (R.1) says that no ``P`` certifies *this gain* at these rates by (E.1)
with Petersen's bound -- not that no gain exists.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..._validation import FloatArray, as_matrix, as_square_matrix, check_positive
from ...certificate import (
    DEFAULT_MARGIN,
    Certificate,
    InfeasibleError,
    SynthesisError,
    solve_checked,
)
from .certification import certify
from .inequalities import _sym
from .problem import Mode, SampledConsensusProblem, input_normalisation

__all__ = [
    "FixedGainLMI",
    "FixedLyapunovLMI",
    "FixedGainPoint",
    "RefinedGain",
    "best_rate_fixed_gain",
    "fixed_gain_point",
    "max_alpha1_fixed_gain",
    "refine_gain",
]

#: Smallest supply scale, as a fraction of ``T`` (with ``P <= I``: ``||P|| <= 1 / S_MIN_FRACTION``
#: in the builder's normalisation ``s = T``). The dilated solutions of the Fan robot
#: (``T = 0.01``) have ``||P|| ~ 1e8`` in that normalisation and need ``s / T`` near 1e-7;
#: at 1e-8 Clarabel already returns inaccurate statuses there (counted as infeasible).
S_MIN_FRACTION = 1e-7

#: Margin floor of (R.1)/(R.2): with ``P <= I`` and the T-scaling, the margin ``t`` is on the
#: scale of :func:`certify`'s margins (which divide by ``T ||P||``), so the floor is twice the
#: certificate's tolerance ``DEFAULT_MARGIN``: a point above it has room to pass the
#: certificate, a point below would fail it anyway.
REFINE_MARGIN = 2 * DEFAULT_MARGIN

#: How far inside the boundary (relative, in ``log alpha_1``) the alternation takes its
#: interior point: a boundary point has no margin left for the other half-step.
INTERIOR_STEP = 0.02


def _val(v: Any) -> float:
    """The value of a scalar cvxpy variable after a solve (``nan`` if it has none)."""
    return float("nan") if v.value is None else float(np.asarray(v.value))


def _rate(eta: float, a1: float, a2: float | None) -> float:
    return a1 if a2 is None else a1**eta * a2 ** (1 - eta)


class _Schur:
    """Shared data of (R.1)/(R.2) in input-normalised coordinates (as :func:`certify` uses)."""

    def __init__(self, problem: SampledConsensusProblem, mode: Mode) -> None:
        if mode not in ("ADS", "MS"):
            raise ValueError(f"mode must be 'ADS' or 'MS', got {mode!r}")
        self.problem = problem
        self.mode: Mode = mode
        su, Wc = input_normalisation(problem)
        self.su, self.Wc = su, Wc
        self.Wi = np.diag(1.0 / np.diag(Wc))
        self.ucl = problem.uncertain_loop(su)
        assert self.ucl.Gtil is not None and self.ucl.Ctil is not None
        self.Gt = np.asarray(self.ucl.Gtil, dtype=float)
        self.Ct = np.asarray(self.ucl.Ctil, dtype=float)
        self.N = self.ucl.dim
        self.n, self.p = problem.n_states, problem.n_inputs

    def k_hat(self, K: FloatArray) -> FloatArray:
        return np.asarray(self.su[:, None] * K, dtype=float)

    def k_orig(self, Kh: FloatArray) -> FloatArray:
        return np.asarray(Kh / self.su[:, None], dtype=float)

    def p_orig(self, Ph: FloatArray) -> FloatArray:
        return _sym(self.Wc.T @ Ph @ self.Wc)

    def branches(self, psi1: Any, psi2: Any) -> list[tuple[float, Any, bool]]:
        """``(weight, Psi, uncertain)`` per block: ADS gives two LMIs, MS one with two blocks."""
        if self.mode == "MS":
            eta = self.problem.eta
            return [(math.sqrt(eta), psi1, True), (math.sqrt(1 - eta), psi2, False)]
        return [(1.0, psi1, True)]

    def assemble(
        self,
        P: Any,
        a: Any,
        s: Any,
        h: Any,
        blocks: list[tuple[float, Any, bool]],
        unc: tuple[str, Any, Any] | None,
    ) -> Any:
        """The scaled Schur form (``< 0``) of (E.1) with ``blocks``; ``unc`` = ("R1", delta, Eb) or ("R2", eps, Eb(K))."""
        import cvxpy as cp

        N, Gt, Ct = self.N, self.Gt, self.Ct
        q, nb = Gt.shape[1], len(blocks)
        Db = self.ucl.Dbar
        nd = Db.shape[1]
        Z = np.zeros
        top = -(a * P - s * (Ct.T @ Ct))
        rows: list[list[Any]] = []
        r0: list[Any] = [top, Z((N, q))]
        r1: list[Any] = [Z((q, N)), -h * np.eye(q)]
        for w, Psi, _ in blocks:
            r0.append(w * (Psi.T @ P))
            r1.append(w * (Gt.T @ P))
        ry: list[list[Any]] = []
        for i, (w, Psi, _) in enumerate(blocks):
            row: list[Any] = [w * (P @ Psi), w * (P @ Gt)]
            for j in range(nb):
                row.append(-P if i == j else Z((N, N)))
            ry.append(row)
        if unc is not None:
            kind, mult, Eb = unc
            r = Eb.shape[0]
            wu = next(w for w, _, u in blocks if u)
            iu = next(i for i, (_, _, u) in enumerate(blocks) if u)
            if kind == "R1":  # Schur complement of -delta I: M0 + delta V^T V + U U^T / delta
                r0[0] = top + mult * (Eb.T @ Eb)
                extra = nd
                r0.append(Z((N, extra)))
                r1.append(Z((q, extra)))
                for i in range(nb):
                    ry[i].append(wu * (P @ Db) if i == iu else Z((N, extra)))
                last: list[Any] = [Z((extra, N)), Z((extra, q))]
                for i in range(nb):
                    last.append(wu * (Db.T @ P) if i == iu else Z((extra, N)))
                last.append(-mult * np.eye(extra))
            else:  # R2: M0 + eps U U^T + V^T V / eps, Schur on V
                UUt = (wu**2) * (P @ Db @ Db.T @ P)
                ry[iu][2 + iu] = -P + mult * UUt
                extra = r
                r0.append(Eb.T)
                r1.append(Z((q, extra)))
                for i in range(nb):
                    ry[i].append(Z((N, extra)))
                last = [Eb, Z((extra, q))] + [Z((extra, N)) for _ in range(nb)] + [-mult * np.eye(extra)]
            rows = [r0, r1, *ry, last]
        else:
            rows = [r0, r1, *ry]
        M = cp.bmat(rows)
        dim = M.shape[0]
        T = self.problem.T
        W = np.eye(dim)
        W[:N, :] = 0.0
        W[:N, :N] = np.eye(N) / math.sqrt(T)
        for i, (w, _, _) in enumerate(blocks):
            o = N + q + i * N
            W[:N, o : o + N] = w * np.eye(N) / math.sqrt(T)
        M = W @ M @ W.T
        return 0.5 * (M + M.T)


class FixedGainLMI:
    """(R.1): for a fixed gain ``K``, the largest margin over ``P <= I``, ``delta``, ``s``, ``g2``.

    Built once (rates and the ``gamma`` cap are cvxpy Parameters); :meth:`margin_at` solves.
    An ``optimal_inaccurate`` status is accepted in the search (these problems are badly
    scaled for the robot's ``T = 0.01``); nothing is trusted without :func:`certify`, which
    :func:`refine_gain` and :func:`fixed_gain_point` apply to the point they return.
    Strict feasibility is ``margin > margin_floor`` (default :data:`REFINE_MARGIN`).
    """

    def __init__(
        self,
        problem: SampledConsensusProblem,
        K: ArrayLike,
        *,
        mode: Mode = "ADS",
        gamma_cap: float = 1e4,
        solver: str = "CLARABEL",
        margin_floor: float = REFINE_MARGIN,
    ) -> None:
        import cvxpy as cp

        self.sc = _Schur(problem, mode)
        sc = self.sc
        self.K = as_matrix(K, "K", rows=sc.p, cols=sc.n)
        self.solver = solver
        self.mu = check_positive(margin_floor, "margin_floor")
        Kh = sc.k_hat(self.K)
        ucl = sc.ucl
        psi1 = ucl.psi1_nominal(Kh)
        psi2 = ucl.psi2(Kh)
        Eb = ucl.Ebar_of(Kh)
        N = sc.N
        self.a1 = cp.Parameter(nonneg=True, value=1.0)
        self.a2 = cp.Parameter(nonneg=True, value=1.0)
        self.g2cap = cp.Parameter(nonneg=True, value=float(gamma_cap) ** 2)
        self.P = cp.Variable((N, N), symmetric=True)
        self.delta = cp.Variable(nonneg=True)
        self.s = cp.Variable(nonneg=True)
        self.h = cp.Variable(nonneg=True)  # = s gamma^2
        self.t = cp.Variable()
        T = problem.T
        lmis = [sc.assemble(self.P, self.a1, self.s, self.h, sc.branches(psi1, psi2), ("R1", self.delta, Eb))]
        if mode == "ADS":
            lmis.append(sc.assemble(self.P, self.a2, self.s, self.h, [(1.0, psi2, False)], None))
        cons = [M << -self.t * np.eye(M.shape[0]) for M in lmis]
        cons += [self.P << np.eye(N), self.t <= 1.0, self.s <= T, self.s >= S_MIN_FRACTION * T,
                 self.h <= self.g2cap * self.s]
        self._prob = cp.Problem(cp.Maximize(self.t), cons)

    def margin_at(self, alpha_1: float, alpha_2: float | None = None, gamma: float | None = None) -> float:
        """The largest margin ``t`` at the rates (``gamma`` capped at its value, or at ``gamma_cap``)."""
        self.a1.value = check_positive(alpha_1, "alpha_1") ** -2
        if self.sc.mode == "ADS":
            if alpha_2 is None:
                raise ValueError("alpha_2 is required for mode='ADS'")
            self.a2.value = check_positive(alpha_2, "alpha_2") ** -2
        if gamma is not None:
            self.g2cap.value = check_positive(gamma, "gamma") ** 2
        solve_checked(self._prob, solver=self.solver, what="fixed-gain LMI (R.1)", accept_inaccurate=True)
        return _val(self.t)

    def feasible(self, alpha_1: float, alpha_2: float | None = None) -> bool:
        """Strictly feasible (margin above the floor); a solver failure counts as not feasible."""
        try:
            return self.margin_at(alpha_1, alpha_2) > self.mu
        except SynthesisError:
            return False

    def point(self) -> tuple[FloatArray, float, float]:
        """``(P, supply_scale, gamma)`` of the last solve, ``P`` in the original coordinates."""
        Ph = _sym(np.asarray(self.P.value, dtype=float))
        s = _val(self.s)
        gamma = math.sqrt(max(_val(self.h), 0.0) / s)
        return self.sc.p_orig(Ph), s, gamma


class FixedLyapunovLMI:
    """(R.2): for a fixed ``P`` (original coordinates), the largest margin over ``K``, ``epsilon``, ``s``, ``g2``."""

    def __init__(
        self,
        problem: SampledConsensusProblem,
        P: ArrayLike,
        *,
        mode: Mode = "ADS",
        gamma_cap: float = 1e4,
        solver: str = "CLARABEL",
        margin_floor: float = REFINE_MARGIN,
        gain_bound: float = 1e4,
    ) -> None:
        import cvxpy as cp

        self.sc = _Schur(problem, mode)
        sc = self.sc
        Pm = as_square_matrix(P, "P", size=sc.N)
        Ph = _sym(sc.Wi.T @ _sym(Pm) @ sc.Wi)
        Ph = Ph / float(np.linalg.norm(Ph, 2))  # the normalisation P <= I of (R.1)
        self.solver = solver
        self.mu = check_positive(margin_floor, "margin_floor")
        ucl = sc.ucl
        self.Kh = cp.Variable((sc.p, sc.n))
        KS = self.Kh @ ucl.S
        psi1 = ucl.H1 + ucl.B1bar @ KS
        psi2 = ucl.H2 + ucl.B2bar @ KS
        Eb = ucl.Ebar + ucl.EK @ KS
        self.a1 = cp.Parameter(nonneg=True, value=1.0)
        self.a2 = cp.Parameter(nonneg=True, value=1.0)
        self.g2cap = cp.Parameter(nonneg=True, value=float(gamma_cap) ** 2)
        self.eps = cp.Variable(nonneg=True)
        self.s = cp.Variable(nonneg=True)
        self.h = cp.Variable(nonneg=True)
        self.t = cp.Variable()
        T = problem.T
        lmis = [sc.assemble(Ph, self.a1, self.s, self.h, sc.branches(psi1, psi2), ("R2", self.eps, Eb))]
        if mode == "ADS":
            lmis.append(sc.assemble(Ph, self.a2, self.s, self.h, [(1.0, psi2, False)], None))
        cons = [M << -self.t * np.eye(M.shape[0]) for M in lmis]
        cons += [self.t <= 1.0, self.s <= T, self.s >= S_MIN_FRACTION * T, self.h <= self.g2cap * self.s,
                 cp.norm(self.Kh, "fro") <= gain_bound]
        self._prob = cp.Problem(cp.Maximize(self.t), cons)

    def margin_at(self, alpha_1: float, alpha_2: float | None = None) -> float:
        self.a1.value = check_positive(alpha_1, "alpha_1") ** -2
        if self.sc.mode == "ADS":
            if alpha_2 is None:
                raise ValueError("alpha_2 is required for mode='ADS'")
            self.a2.value = check_positive(alpha_2, "alpha_2") ** -2
        solve_checked(self._prob, solver=self.solver, what="fixed-Lyapunov LMI (R.2)", accept_inaccurate=True)
        return _val(self.t)

    def feasible(self, alpha_1: float, alpha_2: float | None = None) -> bool:
        try:
            return self.margin_at(alpha_1, alpha_2) > self.mu
        except SynthesisError:
            return False

    def gain(self) -> FloatArray:
        """``K`` of the last solve (original coordinates)."""
        return self.sc.k_orig(np.asarray(self.Kh.value, dtype=float))


def _bisect_log(feasible: Any, lo: float, hi: float, rtol: float) -> float:
    """Largest ``x`` in ``[lo, hi]`` (log scale) with ``feasible(x)``, given ``feasible(lo)``."""
    llo, lhi = math.log(lo), math.log(hi)
    while lhi - llo > rtol * max(abs(lhi), 1e-3):
        mid = 0.5 * (llo + lhi)
        if feasible(math.exp(mid)):
            llo = mid
        else:
            lhi = mid
    return math.exp(llo)


def _max_alpha1(lmi: Any, alpha_2: float | None, start: float, rtol: float) -> float:
    """Largest feasible ``alpha_1`` of ``lmi`` (``nan`` if not even ``start`` is feasible)."""
    if not lmi.feasible(start, alpha_2):
        lo = start
        for _ in range(8):
            lo = math.exp(math.log(lo) - 0.5 * abs(math.log(start)) - 0.05)
            if lmi.feasible(lo, alpha_2):
                return _bisect_log(lambda a: lmi.feasible(a, alpha_2), lo, start, rtol)
        return float("nan")
    hi = start
    step = max(0.05, abs(math.log(start)))
    for _ in range(30):
        hi = math.exp(math.log(hi) + step)
        if not lmi.feasible(hi, alpha_2):
            break
        start = hi
        step *= 2
    else:
        return hi
    return _bisect_log(lambda a: lmi.feasible(a, alpha_2), start, hi, rtol)


def max_alpha1_fixed_gain(
    problem: SampledConsensusProblem,
    K: ArrayLike,
    alpha_2: float | None = None,
    *,
    mode: Mode = "ADS",
    start: float = 1.0,
    rtol: float = 1e-4,
    **kw: Any,
) -> float:
    """Largest ``alpha_1`` (or ``alpha_ms``) at which (R.1) is strictly feasible for the gain ``K``.

    Bisection in ``log alpha_1`` (solver feasibility, not yet certified; ``nan`` if none).
    """
    return _max_alpha1(FixedGainLMI(problem, K, mode=mode, **kw), alpha_2, start, rtol)


@dataclass
class RefinedGain:
    """Result of :func:`refine_gain`: the gain, its Lyapunov matrix and the certified rates.

    ``alpha_1`` is certified (with ``alpha_2``) by ``certificate`` (:func:`certify` with
    ``supply_scale``, ``gamma``): every matrix inequality passes; whether the rate meets
    eq. (16) (``rate > 1``) is the caller's question (the certificate records it as its scalar
    condition); ``history`` lists ``(step, alpha_1)`` of the alternation
    (``"K"``: a new gain by (R.2), ``"P"``: a new ``P`` by (R.1)).
    """

    K: FloatArray
    P: FloatArray
    gamma: float
    supply_scale: float
    alpha_1: float
    alpha_2: float | None
    rate: float
    certificate: Certificate
    history: list[tuple[str, float]] = field(default_factory=list)


def refine_gain(
    problem: SampledConsensusProblem,
    K0: ArrayLike,
    alpha_2: float | None = None,
    *,
    mode: Mode = "ADS",
    iterations: int = 3,
    rtol: float = 1e-4,
    n_grid: int = 101,
    back_off: float = 0.999,
    solver: str = "CLARABEL",
    gamma_cap: float = 1e4,
) -> RefinedGain:
    """Alternate (R.1) (best ``P`` for the gain) and (R.2) (best gain for that ``P``) at fixed ``alpha_2``.

    Starts from ``K0`` (e.g. the dilated LMI's gain), maximises ``alpha_1`` over ``P``, then over
    ``K`` for that ``P``, ``iterations`` times or until ``alpha_1`` grows by less than ``rtol``
    (relative, in ``log``). The final point (rates backed off by ``back_off`` in ``log alpha_1``)
    is re-solved for the largest margin and certified by :func:`certify`; a certificate that
    fails is reported as :class:`InfeasibleError`. Raises :class:`InfeasibleError` if (R.1)
    is infeasible for ``K0`` at every ``alpha_1`` tried: *this sufficient LMI* is infeasible for
    that gain, which does not mean that no gain exists.
    """
    K = as_matrix(K0, "K0", rows=problem.n_inputs, cols=problem.n_states)
    if not isinstance(iterations, int) or iterations < 0:
        raise ValueError(f"iterations must be a non-negative integer, got {iterations!r}")
    history: list[tuple[str, float]] = []
    fg = FixedGainLMI(problem, K, mode=mode, solver=solver, gamma_cap=gamma_cap)
    a1 = _max_alpha1(fg, alpha_2, 1.0, rtol)
    if not np.isfinite(a1):
        raise InfeasibleError(
            "fixed-gain LMI (R.1)",
            reason="this sufficient LMI is infeasible for the given gain at every alpha_1 tried "
            f"(alpha_2 = {alpha_2}); it does not show that no gain exists",
        )
    history.append(("P", a1))
    best = (a1, K)
    for _ in range(iterations):
        a_cur, K_cur = best
        # an interior Lyapunov matrix: the max-margin P of (R.1) slightly inside the boundary
        a_mid = math.exp(math.log(a_cur) - INTERIOR_STEP * max(abs(math.log(a_cur)), 1e-2))
        fg = FixedGainLMI(problem, K_cur, mode=mode, solver=solver, gamma_cap=gamma_cap)
        if not fg.feasible(a_mid, alpha_2):
            break
        P_cur, _, _ = fg.point()
        fl = FixedLyapunovLMI(problem, P_cur, mode=mode, solver=solver, gamma_cap=gamma_cap)
        a_k = _max_alpha1(fl, alpha_2, a_mid, rtol)
        if not np.isfinite(a_k):
            break
        a_kmid = math.exp(math.log(a_k) - INTERIOR_STEP * max(abs(math.log(a_k)), 1e-2))
        if not fl.feasible(a_kmid, alpha_2):
            break
        K_new = fl.gain()  # the max-margin gain for this P, inside its own boundary
        history.append(("K", a_k))
        fg2 = FixedGainLMI(problem, K_new, mode=mode, solver=solver, gamma_cap=gamma_cap)
        a_p = _max_alpha1(fg2, alpha_2, a_kmid, rtol)
        if not np.isfinite(a_p):
            break
        history.append(("P", a_p))
        gain = math.log(a_p) - math.log(a_cur)
        if a_p > a_cur:
            best = (a_p, K_new)
        if gain <= 10 * rtol * max(abs(math.log(a_cur)), 1e-3):
            break
    a_best, K_best = best
    fg = FixedGainLMI(problem, K_best, mode=mode, solver=solver, gamma_cap=gamma_cap)
    why = "no back-off tried"
    for bo in (back_off, 0.99, 0.95, 0.9):  # further inside if the boundary point fails
        a_final = math.exp(math.log(a_best) * bo) if a_best > 1 else a_best * bo
        try:
            t = fg.margin_at(a_final, alpha_2)
        except SynthesisError as exc:
            why = str(exc)
            continue
        if t <= fg.mu:
            why = f"no margin at the backed-off rate ({t:.3e})"
            continue
        P, s, gamma = fg.point()
        cert = certify(problem, K_best, P, gamma * 1.001, a_final, alpha_2, mode=mode, supply_scale=s,
                       n_grid=n_grid)
        if all(c.passed for c in cert.checks):  # the rate condition (16) is reported by `rate`
            break
        why = f"the solver point failed the certificate: {cert.failures()[:3]}"
    else:
        raise InfeasibleError("fixed-gain LMI (R.1)", reason=why)
    return RefinedGain(
        K=K_best, P=P, gamma=gamma * 1.001, supply_scale=s, alpha_1=a_final, alpha_2=alpha_2,
        rate=_rate(problem.eta, a_final, alpha_2), certificate=cert, history=history,
    )


@dataclass
class FixedGainPoint:
    """A certified point of (R.1) for a fixed gain at given rates, ``P`` in the builder's normalisation.

    ``P`` is scaled to the supply scale ``T`` (the default of :func:`certify`), so
    ``certify(problem, K, P, gamma, alpha_1, alpha_2)`` re-checks it as it stands; ``gamma_min``
    the smallest ``gamma`` (bisection, relative ``1e-3``) at which (R.1) has a margin,
    ``gamma = gamma_backoff * gamma_min``; ``margin`` the margin of the final solve; ``epsilon``
    Petersen's multiplier ``1 / delta``.
    """

    K: FloatArray
    P: FloatArray
    gamma: float
    gamma_min: float
    margin: float
    epsilon: float
    alpha_1: float
    alpha_2: float | None
    certificate: Certificate


def fixed_gain_point(
    problem: SampledConsensusProblem,
    K: ArrayLike,
    alpha_1: float,
    alpha_2: float | None = None,
    *,
    mode: Mode = "ADS",
    gamma_backoff: float = 1.05,
    gamma_cap: float = 1e4,
    n_grid: int = 101,
    solver: str = "CLARABEL",
) -> FixedGainPoint:
    """Minimise ``gamma`` of (R.1) for the gain ``K`` at the rates, re-solve at ``gamma_backoff * gamma_min``
    for the largest margin, and certify the point (:func:`certify`, supply scale ``T``).

    Raises :class:`InfeasibleError` if (R.1) -- a sufficient condition for this gain -- has no
    margin at the rates, or if the point fails the certificate.
    """
    fg = FixedGainLMI(problem, K, mode=mode, solver=solver, gamma_cap=gamma_cap)

    def ok(g: float) -> bool:
        try:
            return fg.margin_at(alpha_1, alpha_2, gamma=g) > fg.mu
        except SynthesisError:
            return False

    if not ok(gamma_cap):
        raise InfeasibleError(
            "fixed-gain LMI (R.1)",
            reason=f"this sufficient LMI has no margin for the gain at alpha = ({alpha_1:.6g}, {alpha_2}) "
            f"with gamma <= {gamma_cap:g}",
        )
    lo, hi = math.log(1e-6), math.log(gamma_cap)
    while hi - lo > 1e-3:
        mid = 0.5 * (lo + hi)
        if ok(math.exp(mid)):
            hi = mid
        else:
            lo = mid
    g_min = math.exp(hi)
    gamma = min(g_min * check_positive(gamma_backoff, "gamma_backoff"), gamma_cap)
    t = fg.margin_at(alpha_1, alpha_2, gamma=gamma)
    P, s, _ = fg.point()
    P_T = _sym(P * (problem.T / s))  # (c P, c s) is the same inequality
    cert = certify(problem, fg.K, P_T, gamma, alpha_1, alpha_2, mode=mode, n_grid=n_grid)
    if not cert.valid:
        raise InfeasibleError(
            "fixed-gain LMI (R.1)", reason=f"the solver point failed the certificate: {cert.failures()[:3]}"
        )
    dv = _val(fg.delta)
    return FixedGainPoint(
        K=fg.K, P=P_T, gamma=gamma, gamma_min=g_min, margin=t, epsilon=1.0 / dv if dv > 0 else float("inf"),
        alpha_1=alpha_1, alpha_2=alpha_2, certificate=cert,
    )


def best_rate_fixed_gain(
    problem: SampledConsensusProblem,
    K: ArrayLike,
    alpha2_grid: Sequence[float],
    *,
    golden_steps: int = 4,
    rtol: float = 1e-4,
    solver: str = "CLARABEL",
    gamma_cap: float = 1e4,
) -> tuple[float, float, float]:
    """``(rate, alpha_1, alpha_2)`` maximising ``alpha_1^eta alpha_2^(1-eta)`` of (R.1) for the gain ``K`` (ADS).

    ``alpha_1`` by bisection at every ``alpha_2`` of the grid, then ``golden_steps``
    golden-section steps in ``log alpha_2`` between the neighbours of the best grid point
    (solver feasibility; the caller certifies the point it keeps). ``rate = 0`` if nothing is
    feasible.
    """
    fg = FixedGainLMI(problem, K, mode="ADS", solver=solver, gamma_cap=gamma_cap)
    eta = problem.eta
    seen: dict[float, tuple[float, float]] = {}

    def rate_at(a2: float) -> float:
        if a2 not in seen:
            a1 = _max_alpha1(fg, a2, 1.0, rtol)
            seen[a2] = (_rate(eta, a1, a2) if np.isfinite(a1) else 0.0, a1)
        return seen[a2][0]

    grid = sorted(float(check_positive(g, "alpha_2")) for g in alpha2_grid)
    if not grid:
        raise ValueError("alpha2_grid is empty")
    rates = [rate_at(g) for g in grid]
    ib = int(np.argmax(rates))
    if golden_steps and len(grid) >= 2:
        lo_g, hi_g = math.log(grid[max(ib - 1, 0)]), math.log(grid[min(ib + 1, len(grid) - 1)])
        invphi = (math.sqrt(5) - 1) / 2
        for _ in range(golden_steps):
            c = hi_g - invphi * (hi_g - lo_g)
            d = lo_g + invphi * (hi_g - lo_g)
            if rate_at(math.exp(c)) > rate_at(math.exp(d)):
                hi_g = d
            else:
                lo_g = c
    a2b = max(seen, key=lambda g: seen[g][0])
    return seen[a2b][0], seen[a2b][1], a2b
