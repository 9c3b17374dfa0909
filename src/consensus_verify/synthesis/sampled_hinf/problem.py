"""The sampled consensus subsystem (Fan et al., eqs. (1), (7)-(9), (12)): problem data and validation."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from ..._validation import (
    FloatArray,
    as_matrix,
    as_square_matrix,
    check_finite_scalar,
    check_positive,
    check_probability,
)
from ...closed_loop import (
    AugmentedModes,
    UncertainClosedLoop,
    closed_loop_modes,
    delay_case_of_range,
    subsystem_input_matrix,
    uncertain_closed_loop,
)
from ...sampled import DelayedDiscretization, discretize_delayed
from ...uncertainty import delay_uncertainty

Mode = Literal["ADS", "MS"]

#: Lower bound of the LMI margin (scaled form) below which a max-margin solve counts
#: as infeasible.  The scaled LMIs have unit blocks (output rows), so this is ~1e-6
#: relative; Clarabel's feasibility tolerance is 1e-8.
DEFAULT_SOLVER_MARGIN = 1e-6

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
