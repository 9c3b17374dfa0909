"""Norm-bounded uncertainty models of the delay-dependent input matrices.

For the sampled plant of :mod:`consensus_verify.sampled` with a (fractional)
delay ``tau`` in a range ``[tau_min, tau_max]`` inside ``[0, T]``, the input
matrices

.. math::

    B_0(\\tau) = \\int_0^{T-\\tau} e^{As} ds\\, B, \\qquad
    B_1(\\tau) = \\int_{T-\\tau}^{T} e^{As} ds\\, B = B_T - B_0(\\tau)

are written as a constant part plus a norm-bounded perturbation,

.. math::

    B_0(\\tau) = \\bar B_0 + D F(\\tau) E, \\qquad
    B_1(\\tau) = \\bar B_1 - D F(\\tau) E, \\qquad F(\\tau)^T F(\\tau) \\le I,

so that Petersen's lemma (Fan et al., Lemma 1) turns "for every delay in the
range" into one LMI.  Four forms are implemented (derived in
``reproductions/fan/derivations.md``, section "The delay decomposition"):

``"paper"``
    Fan et al., after eq. (9) (from Zhang & Qiu 2007): ``A = S diag(lambda) S^-1``
    with real, nonzero eigenvalues; ``B0bar = S diag(-1/lambda) S^-1 B``,
    ``B1bar = S diag(e^{lambda T}/lambda) S^-1 B``, ``D = S diag(e^{lambda a}/lambda)``,
    ``F = diag(e^{lambda (T - tau - a)})``, ``E = S^-1 B``.  ``F^T F <= I`` needs
    ``a_i <= T - tau_max`` for ``lambda_i < 0`` and ``a_i >= T - tau_min`` for
    ``lambda_i > 0``; the default takes the admissible ``a_i`` with the smallest
    ``|D|`` (exactly those ends).  Refuses zero eigenvalues (the form divides by
    ``lambda``), complex eigenvalues and non-diagonalisable ``A``.  Its ``D`` is
    ``~1/|lambda|`` whatever the width of the delay range, hence conservative.
``"centred"``
    The same diagonalisation, but each scalar ``g_i(tau) = int_0^{T-tau} e^{lambda_i s} ds``
    (decreasing in ``tau``) is written as midpoint ``c_i`` plus half-range ``d_i``
    times ``f_i in [-1, 1]``.  Valid for zero eigenvalues and tight
    (``f_i = +1`` at ``tau_min``, ``-1`` at ``tau_max``).  Real eigenvalues only.
``"real_jordan"``
    Any diagonalisable (over C) ``A``: complex pairs ``sigma +- i omega`` get the
    real Jordan block ``J = [[sigma, omega], [-omega, sigma]]`` with
    ``int_0^h e^{Js} ds = -J^-1 + J^-1 e^{Ja} e^{J(h-a)}``, a 2x2 block
    ``F_j = e^{J(T - tau - a_j)}`` with ``F_j^T F_j = e^{2 sigma (T - tau - a_j)} I``
    (same sign rule on ``sigma`` as the paper's rule on ``lambda``); real
    eigenvalues (zero included) get the centred treatment.
``"generic"``
    Any ``A`` (also defective): ``D = delta I_n``, ``F(tau) = [B0(tau) - B0(tau_c)]/delta``
    (a full ``n x m`` block), ``E = I_m``, ``B0bar = B0(tau_c)`` with ``tau_c`` the
    midpoint.  ``delta`` is a *guaranteed* upper bound of
    ``max_tau ||B0(tau) - B0(tau_c)||_2`` (not a grid maximum): see
    :func:`generic_delta_bound`.

Eigenvalue order: the ``"paper"`` and ``"centred"`` forms sort the eigenvalues in
ascending order (``DelayUncertainty.eigenvalues``); a vector ``a`` refers to that
order.  For ``"real_jordan"``, ``a`` refers to the complex pairs sorted by
``(sigma, omega)``.  Eigenvectors are normalised to unit length (as LAPACK
returns them); because ``F`` is (block-)diagonal in these forms, ``D -> D Sigma``,
``E -> Sigma^-1 E`` with a positive diagonal ``Sigma`` commuting with ``F`` is an
equally valid decomposition, see :meth:`DelayUncertainty.balanced`.

Every constructed decomposition is self-checked against the exact
``B0(tau), B1(tau)`` of :func:`consensus_verify.sampled.discretize_delayed` at
nine delays of the range; a relative reconstruction error above
``RECONSTRUCTION_TOL`` raises ``ValueError`` (this is what stops a nearly
defective ``A`` or a nearly zero eigenvalue from producing a silent wrong answer).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from ._validation import (
    FloatArray,
    as_matrix,
    as_square_matrix,
    check_finite_scalar,
    check_positive,
)
from .sampled import _zoh

__all__ = [
    "DelayUncertainty",
    "FormComparison",
    "RECONSTRUCTION_TOL",
    "compare_forms",
    "delay_uncertainty",
    "generic_delta_bound",
]

Form = Literal["paper", "centred", "real_jordan", "generic"]
FORMS: tuple[str, ...] = ("paper", "centred", "real_jordan", "generic")

#: Relative reconstruction error (w.r.t. ``max(||B_T||_2, max_tau ||B0(tau)||_2)``) above
#: which a decomposition is refused.  Well-conditioned cases reconstruct to ~1e-15; 1e-9
#: flags an eigenvector matrix with ``cond(S) >~ 1e6`` or a near-cancellation ``-1/lambda``.
RECONSTRUCTION_TOL = 1e-9

#: ``cond(S)`` above which ``A`` is treated as not diagonalisable.
_COND_LIMIT = 1e8

#: Re-anchoring interval of the grid recurrence in :func:`generic_delta_bound`.
_ANCHOR = 32

#: Slack on the delay range accepted by ``F(tau)`` (relative to ``T``); ``F`` exceeds norm
#: 1 by at most ``~|lambda| T * 1e-12`` there.
_TAU_SLACK = 1e-12


@dataclass(frozen=True, eq=False)
class DelayUncertainty:
    """``B0(tau) = B0bar + D F(tau) E``, ``B1(tau) = B1bar - D F(tau) E``, ``F^T F <= I`` on ``tau_range``.

    Fan et al., eq. (9) and the decomposition after it (Zhang & Qiu 2007) for
    ``form="paper"``; the other forms are corrected generalisations (module doc).

    Attributes
    ----------
    B0bar, B1bar : (n, m) constant parts
    D : (n, p) left factor, E : (q, m) right factor, F(tau) : (p, q)
    form : one of ``"paper"``, ``"centred"``, ``"real_jordan"``, ``"generic"``
    T : sampling period
    tau_range : ``(tau_min, tau_max)``, the fractional delay range (inside ``[0, T]``)
    A, B : the plant the decomposition was built for (used for exact comparisons)
    eigenvalues : eigenvalues in the order the form uses (``None`` for ``"generic"``)
    S : the (real) similarity transform, ``A = S J S^-1`` (``None`` for ``"generic"``)
    a : the constants ``a_i`` of the exponential blocks (``None`` if there are none)
    """

    B0bar: FloatArray
    B1bar: FloatArray
    D: FloatArray
    E: FloatArray
    form: str
    T: float
    tau_range: tuple[float, float]
    A: FloatArray
    B: FloatArray
    eigenvalues: np.ndarray | None = None
    S: FloatArray | None = None
    a: FloatArray | None = None
    _F: Callable[[float], FloatArray] = field(repr=False, default=lambda t: np.zeros((0, 0)))
    _block_sizes: tuple[int, ...] | None = field(repr=False, default=None)

    # ---------------------------------------------------------------- evaluation
    def _check_tau(self, tau: float) -> float:
        t = check_finite_scalar(tau, "tau")
        lo, hi = self.tau_range
        slack = _TAU_SLACK * self.T
        if not lo - slack <= t <= hi + slack:
            raise ValueError(
                f"tau = {t} lies outside the decomposition's range [{lo}, {hi}]; "
                "F(tau)^T F(tau) <= I is only guaranteed inside it"
            )
        return t

    def F(self, tau: float) -> FloatArray:
        """The uncertainty ``F(tau)`` (``F^T F <= I`` for ``tau`` in ``tau_range``)."""
        return self._F(self._check_tau(tau))

    def B0(self, tau: float) -> FloatArray:
        """Reconstruction ``B0bar + D F(tau) E``."""
        return self.B0bar + self.D @ self.F(tau) @ self.E

    def B1(self, tau: float) -> FloatArray:
        """Reconstruction ``B1bar - D F(tau) E``."""
        return self.B1bar - self.D @ self.F(tau) @ self.E

    def exact(self, tau: float) -> tuple[FloatArray, FloatArray]:
        """The exact ``(B0(tau), B1(tau))`` from the block matrix exponential (no decomposition)."""
        t = self._check_tau(tau)
        return _exact_b0_b1(self.A, self.B, self.T, min(max(t, 0.0), self.T))

    def max_F_norm(self, taus: Iterable[float]) -> float:
        """``max ||F(tau)||_2`` over the given delays (should be ``<= 1`` up to round-off)."""
        return max(float(np.linalg.norm(self.F(t), 2)) for t in taus)

    def reconstruction_error(self, taus: Iterable[float]) -> float:
        """Max over ``taus`` of ``||B0(tau) - B0_exact|| + ... `` relative to the input scale.

        Returns ``max(||B0rec - B0||_2, ||B1rec - B1||_2) / scale`` with
        ``scale = max(||B_T||_2, max_tau ||B0(tau)||_2, tiny)``.
        """
        errs = []
        scales = [float(np.linalg.norm(self.B0bar + self.B1bar, 2))]
        for t in taus:
            b0, b1 = self.exact(t)
            errs.append(
                max(
                    float(np.linalg.norm(self.B0(t) - b0, 2)),
                    float(np.linalg.norm(self.B1(t) - b1, 2)),
                )
            )
            scales.append(float(np.linalg.norm(b0, 2)))
        scale = max(max(scales), np.finfo(float).tiny)
        return max(errs) / scale

    # ---------------------------------------------------------------- rescaling
    def balanced(self) -> DelayUncertainty:
        """Rescale ``D -> D Sigma``, ``E -> Sigma^-1 E`` so each block's columns/rows have equal norm.

        Valid only for the block-diagonal forms (``Sigma`` is a positive scalar per
        block of ``F`` and therefore commutes with ``F``); ``"generic"`` is returned
        unchanged (its ``F`` is a full block).  Balancing can reduce ``||D|| ||E||``
        and so the conservatism of Petersen's lemma with a single ``epsilon``.
        """
        if self._block_sizes is None:
            return self
        scales = []
        i = 0
        for size in self._block_sizes:
            dn = float(np.linalg.norm(self.D[:, i : i + size]))
            en = float(np.linalg.norm(self.E[i : i + size, :]))
            s = np.sqrt(en / dn) if dn > 0 and en > 0 else 1.0
            scales.extend([s] * size)
            i += size
        sig = np.array(scales)
        return DelayUncertainty(
            B0bar=self.B0bar,
            B1bar=self.B1bar,
            D=self.D * sig[None, :],
            E=self.E / sig[:, None],
            form=self.form,
            T=self.T,
            tau_range=self.tau_range,
            A=self.A,
            B=self.B,
            eigenvalues=self.eigenvalues,
            S=self.S,
            a=self.a,
            _F=self._F,
            _block_sizes=self._block_sizes,
        )


# -------------------------------------------------------------------------------------------
# helpers
# -------------------------------------------------------------------------------------------


def _exact_b0_b1(
    A: FloatArray, B: FloatArray, T: float, tau: float
) -> tuple[FloatArray, FloatArray]:
    Phi_rest, B0 = _zoh(A, B, T - tau)
    _, Gam = _zoh(A, B, tau)
    return B0, Phi_rest @ Gam


def _g(lam: np.ndarray, h: float) -> np.ndarray:
    """``int_0^h e^{lam s} ds`` elementwise for real ``lam`` (exact at ``lam = 0``)."""
    out = np.full(lam.shape, float(h))
    nz = lam != 0
    out[nz] = np.expm1(lam[nz] * h) / lam[nz]
    return out


def _phi(lam: np.ndarray, x: float) -> np.ndarray:
    """``(e^{lam x} - 1)/lam`` elementwise (``x`` at ``lam = 0``), without cancellation."""
    return _g(lam, x)


def _centred_cd(lam: np.ndarray, T: float, lo: float, hi: float) -> tuple[np.ndarray, np.ndarray]:
    """Midpoint ``c`` and half-range ``d`` of ``g(tau) = int_0^{T-tau} e^{lam s} ds`` on ``[lo, hi]``.

    ``2d = g(T-lo) - g(T-hi) = e^{lam (T-hi)} (e^{lam (hi-lo)} - 1)/lam`` is computed in
    that form (no cancellation, so a tiny range keeps its relative accuracy).
    """
    d = 0.5 * np.exp(lam * (T - hi)) * _phi(lam, hi - lo)
    c = _g(lam, T - hi) + d
    return c, d


def _centred_f(lam: np.ndarray, lo: float, hi: float, tau: float) -> np.ndarray:
    """``f = (g(tau) - c)/d = 2 phi(hi - tau)/phi(hi - lo) - 1`` in ``[-1, 1]`` (0 if ``hi = lo``).

    The common factor ``e^{lam (T - hi)}/lam`` cancels exactly, so ``|f| <= 1`` holds
    up to a few ulps whatever the width of the range.
    """
    den = _phi(lam, hi - lo)
    num = _phi(lam, hi - tau)
    ok = den != 0  # den == 0 only for hi == lo (or a width that underflows): no uncertainty
    f = np.zeros(lam.shape)
    f[ok] = 2.0 * num[ok] / den[ok] - 1.0
    return f


def _check_range(tau_range: Sequence[float], T: float) -> tuple[float, float]:
    if len(tau_range) != 2:
        raise ValueError(f"tau_range must be a pair (tau_min, tau_max), got {tau_range!r}")
    lo = check_finite_scalar(tau_range[0], "tau_min")
    hi = check_finite_scalar(tau_range[1], "tau_max")
    if not 0.0 <= lo <= hi <= T:
        raise ValueError(
            f"tau_range = ({lo}, {hi}) must satisfy 0 <= tau_min <= tau_max <= T = {T} "
            "(a fractional delay range; for a long delay pass tau' = tau - (m-1)T)"
        )
    return lo, hi


#: ``|Im lambda| <= _IMAG_TOL * max(1, ||A||)`` counts as a real eigenvalue (round-off can
#: split a repeated real eigenvalue of a non-normal A into a pair ``mu +- 1e-15 i``).
_IMAG_TOL = 1e-6
#: Real eigenvalues closer than ``_CLUSTER_TOL * max(1, ||A||)`` are treated as one repeated value.
_CLUSTER_TOL = 1e-6
#: A cluster of k eigenvalues at mu is semisimple if ``A - mu I`` has k singular values below this
#: (times ``max(1, ||A||)``); a Jordan chain has only one tiny singular value per chain.
_SEMISIMPLE_TOL = 1e-8


def _eigen_structure(
    A: FloatArray,
) -> tuple[np.ndarray, FloatArray, list[tuple[float, float, np.ndarray]]]:
    """Real eigenvalues (ascending) with a real eigenvector basis, and the complex pairs.

    Returns ``(lam_real, V_real, pairs)`` with ``pairs = [(sigma, omega, v), ...]``,
    ``omega > 0`` and ``v`` the eigenvector of ``sigma + i omega``, sorted by
    ``(sigma, omega)``.  Repeated real eigenvalues are handled as clusters: the
    eigenvectors of a cluster of size ``k`` at ``mu`` are the ``k`` right singular
    vectors of ``A - mu I`` with the smallest singular values, provided those are all
    round-off small (a semisimple eigenvalue); otherwise (Jordan chain, or distinct
    close eigenvalues) LAPACK's eigenvectors are kept and the caller's ``cond(S)``
    check decides.  This is what keeps a diagonalisable ``A`` with a repeated
    eigenvalue from being reported as complex or defective.
    """
    n = A.shape[0]
    scale = max(1.0, float(np.linalg.norm(A, 2)))
    lam, V = np.linalg.eig(A)
    is_real = np.abs(lam.imag) <= _IMAG_TOL * scale
    real_idx = [int(i) for i in np.argsort(lam.real) if is_real[i]]
    pairs = sorted(
        [
            (float(lam[i].real), float(lam[i].imag), V[:, i])
            for i in range(n)
            if lam[i].imag > 0 and not is_real[i]
        ],
        key=lambda t: (t[0], t[1]),
    )
    lam_out: list[float] = []
    cols: list[np.ndarray] = []
    k = 0
    while k < len(real_idx):
        cluster = [real_idx[k]]
        while k + len(cluster) < len(real_idx) and (
            lam[real_idx[k + len(cluster)]].real - lam[cluster[-1]].real <= _CLUSTER_TOL * scale
        ):
            cluster.append(real_idx[k + len(cluster)])
        size = len(cluster)
        mu = float(np.mean(lam[cluster].real))
        basis = None
        if size > 1:
            _, sv, Vh = np.linalg.svd(A - mu * np.eye(n))
            if sv[n - size] <= _SEMISIMPLE_TOL * scale:
                basis = Vh[n - size :].T
        if basis is None:
            for i in cluster:
                cols.append(V[:, i].real)
                lam_out.append(float(lam[i].real))
        else:
            # Rayleigh quotient of the (numerically invariant) eigenspace: its eigenvalue
            mu = float(np.trace(basis.T @ A @ basis)) / size
            cols.extend(basis.T)
            lam_out.extend([mu] * size)
        k += size
    V_real = np.column_stack(cols) if cols else np.zeros((n, 0))
    return np.array(lam_out, dtype=float), np.asarray(V_real, dtype=float), pairs


def _check_cond(S: FloatArray, form: str) -> None:
    cond = float(np.linalg.cond(S)) if S.size else 1.0
    if not np.isfinite(cond) or cond > _COND_LIMIT:
        raise ValueError(
            f"form={form!r} needs a diagonalisable A, but its eigenvector matrix has "
            f"cond(S) = {cond:.3e} (A is defective or nearly so, e.g. a Jordan block); "
            "use form='generic'"
        )


def _real_eigendecomposition(A: FloatArray, form: str) -> tuple[np.ndarray, FloatArray]:
    lam, S, pairs = _eigen_structure(A)
    if pairs:
        cplx = [complex(sg, w) for sg, w, _ in pairs]
        raise ValueError(
            f"form={form!r} needs real eigenvalues, but A has complex eigenvalues "
            f"{np.round(cplx, 6).tolist()} (and conjugates); use form='real_jordan' or form='generic'"
        )
    _check_cond(S, form)
    return lam, S


def _admissible_a(lam: np.ndarray, T: float, lo: float, hi: float) -> np.ndarray:
    """The best admissible constants (smallest ``|e^{lam a}/lam|`` with ``|e^{lam(T-tau-a)}| <= 1``)."""
    return np.where(lam < 0, T - hi, T - lo)


def _check_a(
    a: ArrayLike | None, rates: np.ndarray, T: float, lo: float, hi: float, what: str
) -> np.ndarray:
    best = _admissible_a(rates, T, lo, hi)
    if a is None:
        return best
    arr = np.asarray(a, dtype=float)
    if arr.ndim == 0:
        arr = np.full(rates.shape, float(arr))
    if arr.shape != rates.shape:
        raise ValueError(
            f"a must be a scalar or have length {rates.size} (one per {what}), got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise ValueError("a contains NaN or inf")
    slack = _TAU_SLACK * T
    for i, (r, ai) in enumerate(zip(rates, arr, strict=True)):
        if r < 0 and ai > T - hi + slack:
            raise ValueError(
                f"a[{i}] = {ai} breaks F^T F <= I for the {what} with real part {r:.6g} < 0: "
                f"need a_i <= T - tau_max = {T - hi}"
            )
        if r > 0 and ai < T - lo - slack:
            raise ValueError(
                f"a[{i}] = {ai} breaks F^T F <= I for the {what} with real part {r:.6g} > 0: "
                f"need a_i >= T - tau_min = {T - lo}"
            )
    return arr


def _rot_scale(J: FloatArray, t: float) -> FloatArray:
    """``e^{J t}`` for ``J = [[sigma, omega], [-omega, sigma]]``."""
    s, w = J[0, 0], J[0, 1]
    c, sn = np.cos(w * t), np.sin(w * t)
    return np.asarray(np.exp(s * t) * np.array([[c, sn], [-sn, c]]), dtype=float)


def _self_check(unc: DelayUncertainty) -> DelayUncertainty:
    lo, hi = unc.tau_range
    taus = np.linspace(lo, hi, 9)
    err = unc.reconstruction_error(taus)
    if not err <= RECONSTRUCTION_TOL:
        cond = "" if unc.S is None else f" (cond(S) = {np.linalg.cond(unc.S):.2e})"
        raise ValueError(
            f"form={unc.form!r} is numerically unreliable for this A: relative reconstruction "
            f"error {err:.2e} > {RECONSTRUCTION_TOL:.0e}{cond}; use form='generic' "
            "(or 'centred' for a nearly zero eigenvalue)"
        )
    nF = unc.max_F_norm(taus)
    if not nF <= 1.0 + 1e-9:  # pragma: no cover - guaranteed by construction
        raise ValueError(f"form={unc.form!r}: ||F(tau)|| = {nF} > 1 (internal error)")
    return unc


# -------------------------------------------------------------------------------------------
# the generic form's guaranteed bound
# -------------------------------------------------------------------------------------------


def generic_delta_bound(
    A: ArrayLike,
    B: ArrayLike,
    T: float,
    tau_range: Sequence[float],
    *,
    n_grid: int = 513,
) -> tuple[float, float]:
    """A guaranteed upper bound of ``max_{tau in range} ||B0(tau) - B0(tau_c)||_2``.

    Returns ``(delta, grid_max)``: the bound and the plain grid maximum
    (``delta >= grid_max``; the ratio shows how little the guarantee costs).

    Argument: on a grid cell ``[tau_k, tau_{k+1}]`` of width ``Delta`` write
    ``h = T - tau``.  Since ``dB0/dtau = -e^{A(T-tau)} B``,

        ``||B0(tau) - B0(tau_k)|| <= (tau - tau_k) M_k``,
        ``M_k = e^{||A||_2 Delta} ||e^{A (T - tau_{k+1})} B||_2 >= sup_cell ||e^{A h} B||``

    (because ``e^{Ah} B = e^{A(h - h_{k+1})} e^{A h_{k+1}} B`` and
    ``||e^{At}|| <= e^{||A|| t}``), and the same from the right end.  With
    ``L, R`` the values of ``||B0 - B0(tau_c)||`` at the cell ends, the minimum
    of the two linear bounds peaks at ``(L + R + Delta M_k)/2`` (and
    ``|L - R| <= Delta M_k`` covers the case where the peak is at an end).
    ``delta`` is the max of that over the cells, plus ``1e-12`` times the size
    of ``B0`` to cover the floating-point error of the exponentials, plus
    ``2 ulp(T)`` times the slope bound for the rounding of ``h = T - tau``.  The
    over-estimate is ``O(1/n_grid)`` relative to the true maximum.
    """
    Am = as_square_matrix(A, "A")
    Bm = as_matrix(B, "B", rows=Am.shape[0])
    TT = check_positive(T, "T")
    lo, hi = _check_range(tau_range, TT)
    if n_grid < 2:
        raise ValueError(f"n_grid must be >= 2, got {n_grid}")
    tc = 0.5 * (lo + hi)
    _, B0c = _zoh(Am, Bm, TT - tc)
    allowance = 1e-12 * max(float(np.linalg.norm(B0c, 2)), np.finfo(float).tiny)
    if hi - lo <= 1e-9 * TT:
        # a (nearly) constant delay: one cell, every tau within (hi - lo)/2 of tau_c
        w = hi - lo
        Phi_lo, _ = _zoh(Am, Bm, TT - hi)
        M0 = float(np.exp(np.linalg.norm(Am, 2) * w) * np.linalg.norm(Phi_lo @ Bm, 2))
        # the floating-point midpoint need not halve the range, and every evaluation of
        # B0 at h = T - tau rounds h by up to ulp(T)/2: both enter as extra delay distance
        reach = max(tc - lo, hi - tc) + 2.0 * float(np.spacing(TT))
        return reach * M0 + allowance, 0.0
    # B0 on the uniform grid h_j = (T - hi) + j*Delta (j = 0..n_grid-1, i.e. tau from hi down to
    # lo) by the exact semigroup recurrence Phi(h + Delta) = Phi(h) Phi(Delta),
    # Gam(h + Delta) = Gam(h) + Phi(h) Gam(Delta), re-anchored with a fresh expm every
    # _ANCHOR steps so round-off cannot accumulate beyond ~_ANCHOR ulps.
    width = (hi - lo) / (n_grid - 1)
    Phi_step, Gam_step = _zoh(Am, Bm, width)
    n = Am.shape[0]
    Phis = np.empty((n_grid, n, n))
    Gams = np.empty((n_grid, n, Bm.shape[1]))
    for j in range(n_grid):
        h = (TT - hi) + j * width if j < n_grid - 1 else TT - lo
        if j % _ANCHOR == 0 or j == n_grid - 1:
            Phis[j], Gams[j] = _zoh(Am, Bm, h)
        else:
            Gams[j] = Gams[j - 1] + Phis[j - 1] @ Gam_step
            Phis[j] = Phis[j - 1] @ Phi_step
    dist = np.linalg.norm(Gams - B0c[None, :, :], ord=2, axis=(1, 2))
    slope = np.linalg.norm(Phis @ Bm, ord=2, axis=(1, 2))  # ||e^{A h_j} B||
    size = float(np.max(np.linalg.norm(Gams, ord=2, axis=(1, 2))))
    growth = float(np.exp(np.linalg.norm(Am, 2) * width))
    # cell j = [h_j, h_{j+1}] (tau from tau_{j+1} to tau_j): its smallest h is h_j
    M = growth * slope[:-1]
    cell = 0.5 * (dist[:-1] + dist[1:] + width * M)
    # rounding of h = T - tau in each evaluation (<= ulp(T)/2, twice) times the slope bound
    rounding = 2.0 * float(np.spacing(TT)) * float(np.max(M))
    delta = float(np.max(cell)) + rounding + 1e-12 * max(size, np.finfo(float).tiny)
    return delta, float(np.max(dist))


# -------------------------------------------------------------------------------------------
# the four forms
# -------------------------------------------------------------------------------------------


def delay_uncertainty(
    A: ArrayLike,
    B: ArrayLike,
    T: float,
    tau_range: Sequence[float],
    form: Form = "centred",
    a: ArrayLike | None = None,
    *,
    n_grid: int = 513,
    zero_eigenvalues: Literal["raise", "centred"] = "raise",
) -> DelayUncertainty:
    """Norm-bounded decomposition of ``B0(tau), B1(tau)`` over a fractional delay range.

    Fan et al., eq. (9) and the decomposition after it (``form="paper"``,
    Zhang & Qiu 2007); ``"centred"``, ``"real_jordan"`` and ``"generic"`` are the
    corrected general forms of the module docstring.

    Parameters
    ----------
    A, B : the continuous plant (for Fan et al. pass ``B_lambda = -lambda B``)
    T : sampling period
    tau_range : ``(tau_min, tau_max)`` with ``0 <= tau_min <= tau_max <= T``
    form : ``"paper"``, ``"centred"``, ``"real_jordan"`` or ``"generic"``
    a : constants ``a_i`` of the exponential blocks (``"paper"``: one per eigenvalue,
        ascending order; ``"real_jordan"``: one per complex pair); default: the best
        admissible ones (``T - tau_max`` for a negative real part, ``T - tau_min``
        for a positive one).  Ignored (must be ``None``) for the other forms.
    n_grid : grid size of the guaranteed bound of the ``"generic"`` form
    zero_eigenvalues : ``"paper"`` form only.  ``"raise"`` (default, what the paper's
        formulas allow) refuses a zero eigenvalue; ``"centred"`` is a hybrid that
        keeps the paper's entries for the nonzero eigenvalues and uses the centred
        rule for the zero ones (its ``a_i`` entry is then unused), so the paper's
        conservatism can still be measured on a plant with an integrator.

    Raises
    ------
    ValueError
        bad shapes/NaN, a range outside ``[0, T]``, an unknown form; for
        ``"paper"``: a zero eigenvalue ("the paper's form divides by the
        eigenvalue"), complex eigenvalues, a defective ``A`` or inadmissible
        ``a_i``; for ``"centred"``: complex eigenvalues or a defective ``A``; for
        ``"real_jordan"``: a defective ``A``; any form whose self-check
        reconstruction error exceeds :data:`RECONSTRUCTION_TOL`.

    Examples
    --------
    >>> import numpy as np
    >>> unc = delay_uncertainty([[0.0]], [[1.0]], T=1.0, tau_range=(0.2, 0.6))
    >>> [round(float(x), 12) for x in (unc.B0bar[0, 0], unc.D[0, 0], unc.F(0.2)[0, 0])]
    [0.6, 0.2, 1.0]
    >>> delay_uncertainty([[0.0]], [[1.0]], 1.0, (0.2, 0.6), form="paper")
    Traceback (most recent call last):
    ...
    ValueError: the paper's form divides by the eigenvalue ...
    """
    Am = as_square_matrix(A, "A")
    Bm = as_matrix(B, "B", rows=Am.shape[0])
    TT = check_positive(T, "T")
    lo, hi = _check_range(tau_range, TT)
    if form not in FORMS:
        raise ValueError(f"form must be one of {FORMS}, got {form!r}")
    if a is not None and form in ("centred", "generic"):
        raise ValueError(f"form={form!r} has no constants a_i; pass a=None")
    _, BT = _zoh(Am, Bm, TT)
    common = dict(form=form, T=TT, tau_range=(lo, hi), A=Am, B=Bm)
    n = Am.shape[0]

    if form == "generic":
        delta, _ = generic_delta_bound(Am, Bm, TT, (lo, hi), n_grid=n_grid)
        tc = 0.5 * (lo + hi)
        _, B0c = _zoh(Am, Bm, TT - tc)

        def F_gen(tau: float) -> FloatArray:
            _, b0 = _zoh(Am, Bm, TT - tau)
            return np.asarray((b0 - B0c) / delta, dtype=float)

        unc = DelayUncertainty(
            B0bar=B0c,
            B1bar=BT - B0c,
            D=delta * np.eye(n),
            E=np.eye(Bm.shape[1]),
            _F=F_gen,
            **common,  # type: ignore[arg-type]
        )
        return _self_check(unc)

    if form in ("paper", "centred"):
        lam, S = _real_eigendecomposition(Am, form)
        Sinv = np.linalg.inv(S)
        E = Sinv @ Bm
        if form == "paper":
            scale = 64 * np.finfo(float).eps * max(1.0, float(np.linalg.norm(Am, 2)))
            zero = np.abs(lam) <= scale
            if zero_eigenvalues not in ("raise", "centred"):
                raise ValueError(
                    f"zero_eigenvalues must be 'raise' or 'centred', got {zero_eigenvalues!r}"
                )
            if np.any(zero) and zero_eigenvalues == "raise":
                raise ValueError(
                    "the paper's form divides by the eigenvalue (B0bar = S diag(-1/lambda) S^-1 B, "
                    f"D = S diag(e^(lambda a)/lambda)), but A has the eigenvalue(s) "
                    f"{lam[zero].tolist()} ~ 0; use form='centred' (or 'real_jordan'/'generic')"
                )
            aa = _check_a(a, np.where(zero, 0.0, lam), TT, lo, hi, "eigenvalue")
            aa = np.where(zero, np.nan, aa)  # unused on the (hybrid) zero entries
            lz = np.where(zero, 1.0, lam)  # placeholder divisor on the zero entries
            # zero entries (hybrid only): g = T - tau exactly, centred rule
            cz = TT - 0.5 * (lo + hi)
            dz = 0.5 * (hi - lo)
            c0 = np.where(zero, cz, -1.0 / lz)
            c1 = np.where(zero, TT - cz, np.exp(lam * TT) / lz)
            dd = np.where(zero, dz, np.exp(lam * aa) / lz)
            B0bar = S @ np.diag(c0) @ E
            B1bar = S @ np.diag(c1) @ E
            D = S @ np.diag(dd)
            mid = 0.5 * (lo + hi)

            def F_paper(tau: float) -> FloatArray:
                fz = (mid - tau) / dz if dz > 0 else 0.0
                return np.diag(np.where(zero, fz, np.exp(lam * (TT - tau - aa))))

            unc = DelayUncertainty(
                B0bar=B0bar,
                B1bar=B1bar,
                D=D,
                E=E,
                eigenvalues=lam,
                S=S,
                a=aa,
                _F=F_paper,
                _block_sizes=(1,) * n,
                **common,  # type: ignore[arg-type]
            )
            return _self_check(unc)
        c, d = _centred_cd(lam, TT, lo, hi)

        def F_centred(tau: float) -> FloatArray:
            return np.diag(_centred_f(lam, lo, hi, tau))

        B0bar = S @ np.diag(c) @ E
        unc = DelayUncertainty(
            B0bar=B0bar,
            B1bar=BT - B0bar,
            D=S @ np.diag(d),
            E=E,
            eigenvalues=lam,
            S=S,
            _F=F_centred,
            _block_sizes=(1,) * n,
            **common,  # type: ignore[arg-type]
        )
        return _self_check(unc)

    # ---- real_jordan
    lam_r, V_r, pairs = _eigen_structure(Am)
    cols = [V_r] + [np.column_stack([v.real, v.imag]) for _, _, v in pairs]
    S_r = np.hstack(cols)
    _check_cond(S_r, "real_jordan")
    Sinv = np.linalg.inv(S_r)
    E = Sinv @ Bm
    sig = np.array([p[0] for p in pairs])
    om = np.array([p[1] for p in pairs])
    aj = _check_a(a, sig, TT, lo, hi, "complex pair") if pairs else None
    if a is not None and not pairs:
        raise ValueError(
            "a was given but A has no complex eigenvalue pairs (real ones use the centred rule)"
        )
    nr = lam_r.size
    c, d = _centred_cd(lam_r, TT, lo, hi)
    Cbar = np.zeros((n, n))
    Dblk = np.zeros((n, n))
    Cbar[:nr, :nr] = np.diag(c)
    Dblk[:nr, :nr] = np.diag(d)
    Js: list[FloatArray] = []
    for j in range(len(pairs)):
        J = np.array([[sig[j], om[j]], [-om[j], sig[j]]])
        Jinv = np.linalg.inv(J)
        k = nr + 2 * j
        Cbar[k : k + 2, k : k + 2] = -Jinv
        assert aj is not None
        Dblk[k : k + 2, k : k + 2] = Jinv @ _rot_scale(J, float(aj[j]))
        Js.append(J)

    def F_rj(tau: float) -> FloatArray:
        out = np.zeros((n, n))
        out[:nr, :nr] = np.diag(_centred_f(lam_r, lo, hi, tau))
        for j, J in enumerate(Js):
            k = nr + 2 * j
            assert aj is not None
            out[k : k + 2, k : k + 2] = _rot_scale(J, TT - tau - float(aj[j]))
        return out

    B0bar = S_r @ Cbar @ E
    eig_order = np.concatenate(
        [lam_r.astype(complex), np.ravel(np.column_stack([sig + 1j * om, sig - 1j * om]))]
    )
    unc = DelayUncertainty(
        B0bar=B0bar,
        B1bar=BT - B0bar,
        D=S_r @ Dblk,
        E=E,
        eigenvalues=eig_order,
        S=S_r,
        a=aj,
        _F=F_rj,
        _block_sizes=(1,) * nr + (2,) * len(pairs),
        **common,  # type: ignore[arg-type]
    )
    return _self_check(unc)


# -------------------------------------------------------------------------------------------
# conservatism comparison
# -------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class FormComparison:
    """How conservative one decomposition is on a given plant and delay range.

    ``envelope = ||D||_2 ||E||_2`` bounds ``||D F E||`` for every admissible ``F``
    (what Petersen's lemma has to absorb); ``variation = max_tau ||B0(tau) - B0(tau_c)||``
    is what is really uncertain (grid maximum); ``center_distance =
    min_tau ||B0bar - B0(tau)||`` says how far the nominal ``B0bar`` is from every
    actual ``B0(tau)``; ``B0_size = max_tau ||B0(tau)||``.  ``error`` holds the
    ``ValueError`` message if the form does not apply (then the numbers are ``nan``).
    """

    form: str
    ok: bool
    error: str | None
    envelope: float
    envelope_balanced: float
    variation: float
    center_distance: float
    B0_size: float

    @property
    def envelope_ratio(self) -> float:
        """``envelope / variation`` (1 would be a perfectly tight envelope)."""
        return self.envelope / self.variation if self.variation > 0 else float("nan")


def compare_forms(
    A: ArrayLike,
    B: ArrayLike,
    T: float,
    tau_range: Sequence[float],
    forms: Sequence[str] = FORMS,
    *,
    n_grid: int = 201,
) -> dict[str, FormComparison]:
    """Compare the conservatism of the decomposition forms on one plant and delay range.

    For each form: ``||D|| ||E||`` (also after :meth:`DelayUncertainty.balanced`),
    the real variation of ``B0`` over the range, and the distance of ``B0bar`` from
    the set ``{B0(tau)}`` (all on an ``n_grid`` delay grid).  A form that does not
    apply (e.g. ``"paper"`` with a zero eigenvalue) is reported with ``ok=False``
    and its error message.
    """
    Am = as_square_matrix(A, "A")
    Bm = as_matrix(B, "B", rows=Am.shape[0])
    TT = check_positive(T, "T")
    lo, hi = _check_range(tau_range, TT)
    taus = np.linspace(lo, hi, n_grid)
    B0s = [_zoh(Am, Bm, TT - t)[1] for t in taus]
    _, B0c = _zoh(Am, Bm, TT - 0.5 * (lo + hi))
    variation = max(float(np.linalg.norm(b - B0c, 2)) for b in B0s)
    size = max(float(np.linalg.norm(b, 2)) for b in B0s)
    out: dict[str, FormComparison] = {}
    nan = float("nan")
    for form in forms:
        try:
            unc = delay_uncertainty(Am, Bm, TT, (lo, hi), form=form)  # type: ignore[arg-type]
        except ValueError as exc:
            out[form] = FormComparison(form, False, str(exc), nan, nan, variation, nan, size)
            continue
        bal = unc.balanced()
        out[form] = FormComparison(
            form=form,
            ok=True,
            error=None,
            envelope=float(np.linalg.norm(unc.D, 2) * np.linalg.norm(unc.E, 2)),
            envelope_balanced=float(np.linalg.norm(bal.D, 2) * np.linalg.norm(bal.E, 2)),
            variation=variation,
            center_distance=min(float(np.linalg.norm(unc.B0bar - b, 2)) for b in B0s),
            B0_size=size,
        )
    return out
