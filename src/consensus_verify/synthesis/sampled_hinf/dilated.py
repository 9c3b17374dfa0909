"""The sound synthesis: the dilated LMIs with slack ``G`` (built once, rates as cvxpy parameters), :class:`SampledHinfSynthesis`."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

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
    solve_checked,
)
from .certification import certify
from .inequalities import _sym
from .problem import (
    DEFAULT_SOLVER_MARGIN,
    Mode,
    SampledConsensusProblem,
    check_stabilisable,
    input_normalisation,
)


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

    The LMIs (the corrected Theorems 1 (case A) and 2 (case B) of ``reproductions/fan/derivations.md``; ``> 0`` form), in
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
        """Whether THESE dilated LMIs are (strictly, with margin ``mu``) feasible at these rates, gamma free.

        A sufficient condition only: ``False`` means this LMI (slack ``G12 = 0``, ``L = K G11``)
        has no solution, not that no gain and Lyapunov matrix satisfy (E.1) -- a pair accepted
        by :func:`certify` can make it infeasible (the refinement of
        :mod:`~consensus_verify.synthesis.sampled_hinf.refine` finds such pairs). A solver
        failure (inaccurate status) counts as *not feasible* -- conservative.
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
                "the dilated sufficient LMIs (slack G12 = 0)",
                reason=f"no margin at these rates (t* = {t_free:.3e}); this does not show that no gain exists",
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
        reason) if these sufficient LMIs are infeasible (not a proof that no gain exists)
        and :class:`SynthesisError` if the solver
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
                "the dilated sufficient LMIs (slack G12 = 0)",
                reason=f"margin {t:.3e} <= {self.mu:.1e} at gamma = {gamma:.6g} (backoff {self.gamma_backoff}); "
                "this does not show that no gain exists",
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
