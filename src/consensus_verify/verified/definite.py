"""Verified positive definiteness of a symmetric enclosure (Rump's floating-point Cholesky criterion).

Statement used (derived here in the project's words; the idea is Rump,
"Verification of positive definiteness", BIT 46 (2006) 433-452, and the backward
error of Cholesky is Demmel's, see Higham, *Accuracy and Stability*, Thm 10.3)
----------------------------------------------------------------------------------
Assumptions: IEEE binary64, rounding to nearest (checked on import of
:mod:`.intervals`), ``u = 2^-53``, dimension ``n`` with ``(n + 1) u < 1/2``, and
**no underflow or overflow** in the factorisation (checked: every nonzero entry
of the shifted matrix, of the factor and of every numerator lies in
``[2^-500, 2^500]`` in magnitude, so every product and quotient is a normal
number; sums whose result is subnormal are exact).

Let ``A`` be any real symmetric matrix with ``|A - mid| <= rad`` entrywise
(``mid`` symmetric float, ``rad >= 0`` symmetric).  Pick a shift ``c`` and let
``At = fl(mid - c I)`` (only the diagonal is rounded).  Run the textbook
Cholesky factorisation ``At ~ R^T R`` (``R`` upper triangular) in floating point
(:func:`float_cholesky`: row ``j`` of ``R`` after rows ``< j``,
``r_jj = sqrt(a_jj - sum_{k<j} r_kj^2)`` and ``r_ji = (a_ji - sum_{k<j} r_kj r_ki) / r_jj``
for ``i > j``; each sum in any order, one division, one square root).  If it runs
to completion (every computed radicand ``> 0``) with factor ``R``, then

1. (Demmel) ``R^T R = At + dA`` with ``|dA| <= gamma_{n+1} |R^T| |R|``,
   ``gamma_k = k u / (1 - k u)``;
2. by Cauchy-Schwarz ``(|R^T||R|)_ij <= ||r_i|| ||r_j||`` (columns ``r_j`` of ``R``),
   so ``||dA||_2 <= gamma_{n+1} sum_j ||r_j||^2 = gamma_{n+1} ||R||_F^2``;
3. ``R`` has a positive diagonal, so ``R^T R`` is positive definite and
   ``lambda_min(At) > -||dA||_2``;
4. ``A = At + Dg + (A - mid)`` with the diagonal ``Dg = diag(mid - At)`` (``~ c``) and
   ``||A - mid||_2 <= || rad ||_2 <= ||rad||_inf`` (``rad`` symmetric, non-negative).

Hence, for every ``A`` of the enclosure,

.. math::  \\lambda_{\\min}(A) > L := \\min_i (mid_{ii} - At_{ii})
           - \\gamma_{n+1}\\,\\|R\\|_F^2 - \\|rad\\|_\\infty ,

and every term is evaluated with a rounding step in the safe direction
(:mod:`.intervals`).  ``L >= 0`` proves ``A`` positive definite, with the
rigorous lower bound ``L`` of its smallest eigenvalue.  (Rump's test fixes the
shift from the dimension and the diagonal -- of the order of ``gamma_{n+1} tr(mid)``
-- and only decides definiteness; choosing ``c`` just below a float estimate of
``lambda_min(mid)`` instead, as here, also returns a useful lower bound: ``c = lambda_est - 2 gamma_{n+1} tr|mid|`` first, then ``8`` and ``64`` times that
distance; ``lambda_est`` only chooses ``c``, the bound does not depend on it.)

"Proved not": with ``x`` a float eigenvector of ``lambda_min(mid)``, an upper bound
of ``x^T A x`` over the whole enclosure is ``x^T mid x + |x|^T rad |x|``, evaluated
in :class:`~.intervals.IMat` arithmetic; if it is negative, no member is
positive semidefinite (and ``lambda_min(A) <= x^T A x / x^T x``, also rigorously
bounded above).  Otherwise the result is "undecided".
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from .intervals import IMat, down, gamma, sum_up, up

__all__ = [
    "DefiniteResult",
    "float_cholesky",
    "verify_positive_definite",
    "verify_negative_definite",
    "exact_is_positive_definite",
    "exact_ldl_pivots",
]

Status = Literal["proved", "disproved", "undecided"]

_LO = 2.0**-500
_HI = 2.0**500


@dataclass(frozen=True)
class DefiniteResult:
    """Outcome of a verified definiteness test.

    ``status``: ``"proved"`` (every member is positive definite, ``lower`` is a
    rigorous lower bound ``> 0`` -- or ``>= 0``, strictness is in the statement -- of
    ``lambda_min``), ``"disproved"`` (no member is positive semidefinite; ``upper``
    is a rigorous upper bound ``< 0`` of ``lambda_min``), ``"undecided"``.
    ``lower`` is ``nan`` when no Cholesky attempt succeeded; ``upper`` is ``nan``
    unless it was computed.  ``reason`` says why a test is undecided.
    """

    status: Status
    lower: float
    upper: float = float("nan")
    shift: float = float("nan")
    reason: str = ""

    @property
    def proved(self) -> bool:
        return self.status == "proved"


def float_cholesky(At: np.ndarray) -> tuple[np.ndarray | None, bool]:
    """Textbook Cholesky ``At = R^T R`` in floating point for a stack ``(..., n, n)``.

    Returns ``(R, range_ok)``; ``R`` has NaN in the stack members whose factorisation
    broke down (a radicand ``<= 0``).  ``range_ok`` is false if a nonzero entry of
    ``At``, ``R`` or a numerator left ``[2^-500, 2^500]`` (the no-underflow check).
    """
    A = np.asarray(At, dtype=float)
    n = A.shape[-1]
    if A.ndim == 2 or (A.ndim == 3 and A.shape[0] == 1 and n <= 32):
        return _scalar_cholesky(A)
    R = np.zeros_like(A)
    NUM = np.zeros_like(A)  # every radicand and numerator, checked for range at the end
    ok = np.ones(A.shape[:-2], dtype=bool)
    for j in range(n):
        col = R[..., :j, j]
        s = A[..., j, j] - np.einsum("...k,...k->...", col, col)
        NUM[..., j, j] = s
        good = s > 0
        ok &= good
        rjj = np.sqrt(np.where(good, s, 1.0))
        R[..., j, j] = rjj
        if j + 1 < n:
            num = A[..., j, j + 1 :] - np.einsum("...k,...ki->...i", col, R[..., :j, j + 1 :])
            NUM[..., j, j + 1 :] = num
            R[..., j, j + 1 :] = num / rjj[..., None]
    allv = np.abs(np.concatenate([A.ravel(), R.ravel(), NUM.ravel()]))
    allv = allv[(allv != 0) & np.isfinite(allv)]
    range_ok = bool(allv.size == 0 or (allv.min() >= _LO and allv.max() <= _HI))
    R[~ok] = np.nan
    return R, range_ok


def _scalar_cholesky(At: np.ndarray) -> tuple[np.ndarray, bool]:
    """The same algorithm as :func:`float_cholesky` for one matrix, in Python floats (binary64).

    (Faster than array operations for the small matrices of a certificate; Python floats
    round to nearest like numpy's.)
    """
    single = At.ndim == 2
    A = At if single else At[0]
    n = A.shape[0]
    a = A.tolist()
    R = [[0.0] * n for _ in range(n)]
    vals: list[float] = []
    ok = True
    for j in range(n):
        colj = [R[k][j] for k in range(j)]
        acc = 0.0
        for x in colj:
            acc += x * x
        s = a[j][j] - acc
        vals.append(s)
        if not s > 0:
            ok = False
            break
        rjj = math.sqrt(s)
        R[j][j] = rjj
        for i in range(j + 1, n):
            acc = 0.0
            for k in range(j):
                acc += colj[k] * R[k][i]
            num = a[j][i] - acc
            vals.append(num)
            R[j][i] = num / rjj
    Ra = np.array(R, dtype=float)
    if not ok:
        Ra[:] = np.nan
    allv = np.abs(np.concatenate([A.ravel(), np.array(vals, dtype=float), Ra.ravel()]))
    allv = allv[(allv != 0) & np.isfinite(allv)]
    range_ok = bool(allv.size == 0 or (allv.min() >= _LO and allv.max() <= _HI))
    return (Ra if single else Ra[None]), range_ok


def _lower_bounds(mid: np.ndarray, rad: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, bool]:
    """``L`` of the module docstring for the shifts ``c`` (one per stack member); NaN where Cholesky fails."""
    n = mid.shape[-1]
    idx = np.arange(n)
    At = mid.copy()
    At[..., idx, idx] = mid[..., idx, idx] - c[..., None]
    R, range_ok = float_cholesky(At)
    assert R is not None
    dg = down(mid[..., idx, idx] - At[..., idx, idx])  # exact mid_ii - At_ii >= this
    min_dg = np.min(dg, axis=-1)
    fro2 = sum_up(sum_up(up(np.where(np.isnan(R), 0.0, R) ** 2), axis=-1), axis=-1)
    t1 = up(gamma(n + 1) * fro2)
    t2 = np.max(sum_up(rad, axis=-1), axis=-1) if rad.size else np.zeros(mid.shape[:-2])
    L = down(down(min_dg - t1) - t2)
    failed = np.any(np.isnan(R), axis=(-1, -2))
    L = np.where(failed, np.nan, L)
    return L, range_ok


def _check_enclosure(A: IMat | ArrayLike) -> IMat:
    E = A if isinstance(A, IMat) else IMat(A)
    if E.mid.ndim < 2 or E.mid.shape[-1] != E.mid.shape[-2]:
        raise ValueError(f"a definiteness test needs square matrices, got shape {E.mid.shape}")
    n = E.mid.shape[-1]
    if (n + 1) * 2.0**-53 >= 0.5:
        raise ValueError(f"dimension {n} too large for the gamma_(n+1) bound")
    if not np.array_equal(E.mid, np.swapaxes(E.mid, -1, -2)) or not np.array_equal(
        E.rad, np.swapaxes(E.rad, -1, -2)
    ):
        raise ValueError("the enclosure must be symmetric (mid and rad); symmetrise it with IMat.sym()")
    return E


def _disprove(E: IMat, vecs: np.ndarray) -> np.ndarray:
    """Rigorous upper bounds of ``x^T A x / x^T x`` over the enclosure for the given vectors ``x`` (one per member)."""
    x = IMat(vecs[..., :, None])
    q = x.T @ E @ x  # (..., 1, 1)
    xx = x.T @ x
    qu = up(q.mid[..., 0, 0] + q.rad[..., 0, 0])
    xl = down(xx.mid[..., 0, 0] - xx.rad[..., 0, 0])
    # q_up / xx_lo if q_up < 0 would be too small in magnitude the wrong way: for a negative
    # numerator an upper bound of q/xx is q_up / xx_up
    xu = up(xx.mid[..., 0, 0] + xx.rad[..., 0, 0])
    return np.where(qu < 0, up(qu / xu), up(qu / np.maximum(xl, 1e-300)))


def verify_positive_definite(A: IMat | ArrayLike, *, estimate: ArrayLike | None = None) -> list[DefiniteResult]:
    """Verified test ``A > 0`` for every member of a symmetric enclosure (stack ``(..., n, n)``; flat list returned).

    ``estimate``: float estimates of ``lambda_min(mid)`` (one per member) if already
    known; computed with ``eigvalsh`` otherwise.  See the module docstring for the
    statement and its assumptions.
    """
    E = _check_enclosure(A)
    mid = E.mid.reshape((-1,) + E.mid.shape[-2:])
    rad = E.rad.reshape(mid.shape)
    n = mid.shape[-1]
    k = mid.shape[0]
    if estimate is None:
        w, V = np.linalg.eigh(mid)
        est = w[:, 0]
    else:
        est = np.asarray(estimate, dtype=float).reshape(k)
        V = None
    idx = np.arange(n)
    tr = np.sum(np.abs(mid[:, idx, idx]), axis=-1)
    # the Cholesky of mid - c I must succeed: leave it lambda_min ~ factor * gamma_{n+1} tr|mid|
    # (the radius does not enter the factorisation; it is subtracted in L)
    budget = gamma(n + 1) * tr + 1e-300
    best = np.full(k, np.nan)
    shift = np.full(k, np.nan)
    range_fail = np.zeros(k, dtype=bool)
    todo = np.ones(k, dtype=bool)
    for factor in (2.0, 8.0, 64.0):
        if not np.any(todo):
            break
        c = est - factor * budget
        L, rok = _lower_bounds(mid[todo], rad[todo], c[todo])
        sel = np.flatnonzero(todo)
        if not rok:
            range_fail[sel] = True
        better = ~np.isnan(L) & ~(L <= best[sel])
        best[sel[better]] = L[better]
        shift[sel[better]] = c[todo][better]
        todo[sel[~np.isnan(L) & (L >= 0)]] = False
    out: list[DefiniteResult] = []
    need_disproof = [i for i in range(k) if not (best[i] >= 0 and not range_fail[i])]
    uppers = np.full(k, np.nan)
    if need_disproof:
        if V is None:
            _, V = np.linalg.eigh(mid[need_disproof])
            vecs = V[:, :, 0]
        else:
            vecs = V[need_disproof][:, :, 0]
        uppers[need_disproof] = _disprove(IMat(mid[need_disproof], rad[need_disproof]), vecs)
    for i in range(k):
        if range_fail[i]:
            reason = "an entry of the Cholesky factorisation left [2^-500, 2^500] (underflow/overflow check)"
            if uppers[i] < 0:
                out.append(DefiniteResult("disproved", float("nan"), float(uppers[i]), reason=""))
            else:
                out.append(DefiniteResult("undecided", float("nan"), float(uppers[i]), reason=reason))
        elif best[i] >= 0:
            out.append(DefiniteResult("proved", float(best[i]), shift=float(shift[i])))
        elif uppers[i] < 0:
            out.append(DefiniteResult("disproved", float(best[i]), float(uppers[i]), float(shift[i])))
        else:
            out.append(
                DefiniteResult(
                    "undecided", float(best[i]), float(uppers[i]), float(shift[i]),
                    reason="the rigorous lower bound of lambda_min is not positive and the "
                    "eigenvector of the midpoint does not prove indefiniteness "
                    "(the enclosure is too wide, or the matrix is within rounding of singular)",
                )
            )
    return out


def verify_negative_definite(A: IMat | ArrayLike, **kw: object) -> list[DefiniteResult]:
    """``A < 0`` for every member: :func:`verify_positive_definite` of ``-A`` (bounds refer to ``-A``)."""
    E = A if isinstance(A, IMat) else IMat(A)
    est = kw.get("estimate")
    return verify_positive_definite(-E, estimate=None if est is None else -np.asarray(est))  # type: ignore[arg-type]


# =============================================================================================
# the exact oracle (tests)
# =============================================================================================


def exact_ldl_pivots(A: ArrayLike) -> list[Fraction]:
    """Pivots of the exact symmetric Gaussian elimination of ``A`` (float entries read exactly as rationals).

    Stops at the first pivot ``<= 0`` (returned as the last entry).  ``A`` is positive
    definite iff all ``n`` pivots are returned and are positive (Sylvester's criterion:
    the pivots are ratios of consecutive leading principal minors).
    """
    M = np.asarray(A, dtype=float)
    n = M.shape[0]
    if M.shape != (n, n) or not np.array_equal(M, M.T):
        raise ValueError("exact_ldl_pivots needs a symmetric square float matrix")
    a = [[Fraction(float(M[i, j])) for j in range(n)] for i in range(n)]
    piv: list[Fraction] = []
    for k in range(n):
        p = a[k][k]
        piv.append(p)
        if p <= 0:
            break
        for i in range(k + 1, n):
            f = a[i][k] / p
            if f == 0:
                continue
            for j in range(k + 1, i + 1):
                a[i][j] -= f * a[k][j]
                a[j][i] = a[i][j]
    return piv


def exact_is_positive_definite(A: ArrayLike) -> bool:
    """Exact decision (rational arithmetic) whether the float matrix ``A`` is positive definite."""
    piv = exact_ldl_pivots(A)
    return len(piv) == np.asarray(A).shape[0] and all(p > 0 for p in piv)

