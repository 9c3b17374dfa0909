"""Rigorous enclosures in IEEE binary64 arithmetic: scalar intervals, midpoint-radius matrices.

Everything here assumes **IEEE 754 binary64 with rounding to nearest** (what numpy
and CPython use; checked once on import by :func:`check_rounding_mode`).  No
directed rounding is needed:

* a single correctly rounded operation ``y = fl(x op z)`` is followed by
  ``np.nextafter(y, +inf)`` (or ``-inf``) where an upper (lower) bound is needed.
  If ``fl`` rounded down, the exact value lies between ``y`` and its successor; so
  the successor is an upper bound in every case (also in the subnormal range);
* a float matrix product ``fl(X Y)`` (BLAS, any order of summation, with or
  without fused multiply-add) with inner dimension ``k`` satisfies, entry by entry,

  .. math::  |fl(XY) - XY| \\le \\gamma_k |X||Y| + k\\,\\eta,
     \\qquad \\gamma_k = \\frac{k u}{1 - k u},\\; u = 2^{-53},\\; \\eta = 2^{-1074}

  (the classical inner-product bound, Higham, *Accuracy and Stability of
  Numerical Algorithms*, Lemma 3.1 and eq. (3.5); ``k eta`` covers underflow of
  the ``k`` products).  For non-negative ``X, Y`` it gives the *upper bound*
  ``XY <= (fl(XY) + k eta) / (1 - gamma_k)``, which :func:`mm_up` evaluates
  with one successor step after each operation.  Strassen-like algorithms (which
  BLAS libraries do not use for ``dgemm``) would break the bound.

:class:`IMat` is a midpoint-radius enclosure ``{A : |A - mid| <= rad}`` (entrywise)
of a stack of matrices (any leading dimensions, numpy broadcasting); its sum and
product enclose every sum/product of members.  :class:`Iv` is a closed scalar
interval with outward rounding.  :func:`expm_enclosure` encloses ``e^M`` for every
``M`` in an :class:`IMat` (Taylor series with a rigorous remainder, scaling and
squaring, all in :class:`IMat` arithmetic).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "U",
    "ETA",
    "Iv",
    "IMat",
    "gamma",
    "up",
    "down",
    "float_up",
    "mm_up",
    "sum_up",
    "norm2_up",
    "expm_enclosure",
    "iv_exp",
    "iv_log",
    "iv_phi",
    "check_rounding_mode",
]

#: Unit roundoff of binary64 with rounding to nearest.
U = 2.0**-53
#: Smallest positive subnormal of binary64.
ETA = 2.0**-1074

_INF = math.inf


def check_rounding_mode() -> None:
    """Refuse to run unless binary64 arithmetic rounds to nearest (the standing assumption).

    ``1 + u`` must round to ``1`` (ties to even) and ``1 + 1.5u`` to ``1 + 2u``; under
    directed rounding one of them fails.
    """
    one = np.float64(1.0)
    if not (one + np.float64(U) == one and one + np.float64(1.5 * U) == one + np.float64(2 * U)):
        raise RuntimeError("floating-point arithmetic does not round to nearest; the verified bounds assume it")
    if not (-one - np.float64(U) == -one):
        raise RuntimeError("floating-point arithmetic does not round to nearest; the verified bounds assume it")


check_rounding_mode()


def float_up(x: Fraction) -> float:
    """The smallest float ``>= x`` (``x`` exact rational)."""
    f = float(x)  # correctly rounded to nearest
    if Fraction(f) < x:
        f = math.nextafter(f, _INF)
    return f


def float_down(x: Fraction) -> float:
    """The largest float ``<= x``."""
    f = float(x)
    if Fraction(f) > x:
        f = math.nextafter(f, -_INF)
    return f


@functools.lru_cache(maxsize=4096)
def gamma(k: int) -> float:
    """A float upper bound of ``gamma_k = k u / (1 - k u)`` (requires ``k u < 1/2``)."""
    if k < 0 or k * U >= 0.5:
        raise ValueError(f"gamma_k needs 0 <= k u < 1/2, got k = {k}")
    ku = Fraction(k) * Fraction(U)
    return float_up(ku / (1 - ku))


@functools.lru_cache(maxsize=4096)
def _inv_one_minus_gamma(k: int) -> float:
    g = Fraction(k) * Fraction(U) / (1 - Fraction(k) * Fraction(U))
    return float_up(1 / (1 - g))


def up(x: ArrayLike) -> np.ndarray:
    """The successor of each entry (an upper bound of the exact result of ONE rounded operation)."""
    return np.nextafter(x, _INF)  # type: ignore[no-any-return]


def down(x: ArrayLike) -> np.ndarray:
    """The predecessor of each entry (a lower bound of the exact result of one rounded operation)."""
    return np.nextafter(x, -_INF)  # type: ignore[no-any-return]


def mm_up(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """Entrywise upper bound of the exact product ``X @ Y`` of NON-NEGATIVE float matrices (stacks allowed)."""
    k = X.shape[-1]
    f = X @ Y
    return up(up(f + k * ETA) * _inv_one_minus_gamma(k))


def sum_up(X: np.ndarray, axis: int) -> np.ndarray:
    """Upper bound of the exact sum of NON-NEGATIVE entries along ``axis`` (any order of summation)."""
    k = X.shape[axis]
    f = np.sum(X, axis=axis)
    return up(f * _inv_one_minus_gamma(max(k - 1, 0)))


def _add_up(*terms: np.ndarray | float) -> np.ndarray:
    out = np.asarray(terms[0], dtype=float)
    for t in terms[1:]:
        out = up(out + t)
    return out


def norm2_up(absA: np.ndarray) -> np.ndarray:
    """Upper bound of the spectral norm of every matrix ``|A| <= absA`` (stacks: one per matrix).

    ``||A||_2 <= || |A| ||_2 <= sqrt(||absA||_1 ||absA||_inf)`` and ``<= ||absA||_F``; the
    smaller of the two, each evaluated with upward steps.
    """
    r = np.max(sum_up(absA, axis=-1), axis=-1)
    c = np.max(sum_up(absA, axis=-2), axis=-1)
    b1 = up(np.sqrt(up(r * c)))
    fro = up(np.sqrt(sum_up(sum_up(up(absA * absA), axis=-1), axis=-1)))
    return np.minimum(b1, fro)


# =============================================================================================
# scalar intervals
# =============================================================================================


@dataclass(frozen=True)
class Iv:
    """A closed interval ``[lo, hi]`` of reals with outward-rounded arithmetic (binary64)."""

    lo: float
    hi: float

    def __post_init__(self) -> None:
        if not (self.lo <= self.hi):
            raise ValueError(f"empty or NaN interval [{self.lo}, {self.hi}]")

    @staticmethod
    def point(x: float) -> Iv:
        return Iv(float(x), float(x))

    @staticmethod
    def of(x: Iv | float) -> Iv:
        return x if isinstance(x, Iv) else Iv.point(float(x))

    @property
    def mid(self) -> float:
        m = 0.5 * self.lo + 0.5 * self.hi
        return min(max(m, self.lo), self.hi)

    @property
    def rad(self) -> float:
        m = self.mid
        return float(max(up(self.hi - m), up(m - self.lo)))

    def __add__(self, o: Iv | float) -> Iv:
        b = Iv.of(o)
        if b.lo == 0.0 and b.hi == 0.0:
            return self
        if self.lo == 0.0 and self.hi == 0.0:
            return b
        return Iv(math.nextafter(self.lo + b.lo, -_INF), math.nextafter(self.hi + b.hi, _INF))

    __radd__ = __add__

    def __neg__(self) -> Iv:
        return Iv(-self.hi, -self.lo)

    def __sub__(self, o: Iv | float) -> Iv:
        return self + (-Iv.of(o))

    def __rsub__(self, o: float) -> Iv:
        return Iv.of(o) - self

    def __mul__(self, o: Iv | float) -> Iv:
        b = Iv.of(o)
        ps = [self.lo * b.lo, self.lo * b.hi, self.hi * b.lo, self.hi * b.hi]
        return Iv(math.nextafter(min(ps), -_INF), math.nextafter(max(ps), _INF))

    __rmul__ = __mul__

    def inv(self) -> Iv:
        if self.lo <= 0.0 <= self.hi:
            raise ZeroDivisionError(f"interval [{self.lo}, {self.hi}] contains 0")
        return Iv(math.nextafter(1.0 / self.hi, -_INF), math.nextafter(1.0 / self.lo, _INF))

    def __truediv__(self, o: Iv | float) -> Iv:
        return self * Iv.of(o).inv()

    def __rtruediv__(self, o: float) -> Iv:
        return Iv.of(o) * self.inv()

    def sqrt(self) -> Iv:
        if self.lo < 0:
            raise ValueError("sqrt of an interval with negative part")
        lo = math.nextafter(math.sqrt(self.lo), -_INF) if self.lo > 0 else 0.0
        return Iv(max(lo, 0.0), math.nextafter(math.sqrt(self.hi), _INF))

    def abs_max(self) -> float:
        return max(abs(self.lo), abs(self.hi))


def _fact_inv_up(k: int) -> float:
    return float_up(Fraction(1, math.factorial(k)))


def _tail_small(tail: float, s: Iv) -> bool:
    """Stop a series once its rigorous tail is far below the rounding of the partial sum."""
    return tail <= 2.0**-62 * max(abs(s.lo), abs(s.hi))


def iv_phi(lam: Iv | float, x: Iv | float, terms: int = 40) -> Iv:
    """Enclosure of ``phi(lam, x) = (e^{lam x} - 1) / lam = x sum_{k>=0} (lam x)^k / (k+1)!`` (``x`` at ``lam = 0``).

    The series is used for ``|lam x| <= 1/2`` (no cancellation), stopped after ``K``
    terms (at most ``terms``) with the tail bound
    ``sum_{k >= K} |z|^k / (k+1)! <= |z|^K / (K+1)! / (1 - |z|) <= 2 |z|^K / (K+1)!``;
    otherwise ``(e^{lam x} - 1)/lam`` from :func:`iv_exp`.
    """
    L, X = Iv.of(lam), Iv.of(x)
    z = L * X
    za = z.abs_max()
    if za > 0.5:
        return (iv_exp(z) - 1.0) / L
    s = Iv.point(1.0)  # k = 0 term
    p = Iv.point(1.0)
    pw = 1.0  # upper bound of |z|^k
    tail = 0.0
    for k in range(1, terms + 1):
        pw = float(up(pw * za))
        tail = float(up(up(pw * 2.0) * _fact_inv_up(k + 1)))
        if za == 0.0 or _tail_small(tail, s):
            break
        p = p * z
        s = s + p * Iv(float_down(Fraction(1, math.factorial(k + 1))), _fact_inv_up(k + 1))
        tail = 0.0 if k == terms else tail
    if za > 0.0:
        # tail after the last added term k_last: bound 2 |z|^{k_last+1} / (k_last+2)!, which is `tail`
        # computed at the exit (or recomputed below when the loop ran out)
        if tail == 0.0:
            pw2 = 1.0
            for _ in range(terms + 1):
                pw2 = float(up(pw2 * za))
            tail = float(up(up(pw2 * 2.0) * _fact_inv_up(terms + 2)))
        s = s + Iv(-tail, tail)
    return X * s


def iv_exp(x: Iv | float, terms: int = 30) -> Iv:
    """Enclosure of ``e^x``: ``e^x = (e^{x/2^s})^{2^s}`` with a Taylor core.

    ``y = x / 2^s`` has ``|y| <= 1/4``; the Taylor sum ``sum_{k<K} y^k/k!`` (``K`` at
    most ``terms``, stopped early when the tail is negligible) has the tail bound
    ``|y|^K / K! / (1 - |y|/(K+1)) <= 2 |y|^K / K!``; then ``s`` squarings in interval arithmetic.
    """
    X = Iv.of(x)
    a = X.abs_max()
    s = 0
    while a > 0.25:
        a /= 2.0
        s += 1
    y = X * (2.0**-s)
    ya = y.abs_max()
    t = Iv.point(1.0)
    p = Iv.point(1.0)
    pw = 1.0
    tail = 0.0
    for k in range(1, terms + 1):
        pw = float(up(pw * ya))
        tail = float(up(up(pw * 2.0) * _fact_inv_up(k)))  # bound of the terms from k on
        if ya == 0.0 or _tail_small(tail, t) or k == terms:
            break
        p = p * y
        t = t + p * Iv(float_down(Fraction(1, math.factorial(k))), _fact_inv_up(k))
    if ya > 0.0:
        t = t + Iv(-tail, tail)
    for _ in range(s):
        t = t * t
    if t.lo < 0:
        t = Iv(0.0, t.hi)
    return t


def iv_log(x: Iv | float, terms: int = 60) -> Iv:
    """Enclosure of ``ln x`` for ``x > 0``: ``ln x = j ln 2 + 2 atanh(z)``, ``z = (y-1)/(y+1)``, ``|z| <= 1/5``.

    ``y = x / 2^j`` in ``[2/3, 4/3)``; the atanh series ``sum z^{2k+1}/(2k+1)`` has the tail
    bound ``|z|^{2K+1} / (2K+1) / (1 - z^2) <= (4/3) |z|^{2K+1}``.  ``ln 2`` is enclosed by
    ``ln 2 = 2 atanh(1/7) + 2 atanh(1/5)`` (``2 = (4/3)(3/2)``).
    """
    X = Iv.of(x)
    if X.lo <= 0:
        raise ValueError(f"log of an interval reaching {X.lo} <= 0")

    def atanh2(z: Iv) -> Iv:
        za = z.abs_max()
        if za >= 0.5:
            raise ValueError("atanh series needs |z| < 1/2")
        if za == 0.0:
            return Iv.point(0.0)
        z2 = z * z
        s = Iv.point(0.0)
        p = z
        pw = za  # upper bound of |z|^{2k+1}
        tail = 0.0
        for k in range(terms + 1):
            tail = float(up(pw * (4.0 / 3.0 + 1e-15)))
            if (k > 0 and _tail_small(tail, s)) or k == terms:
                break
            s = s + p / float(2 * k + 1)
            p = p * z2
            pw = float(up(up(pw * za) * za))
        return (s + Iv(-tail, tail)) * 2.0

    ln2 = atanh2(Iv.point(1.0) / 7.0) + atanh2(Iv.point(1.0) / 5.0)
    out: list[float] = []
    for v, side in ((X.lo, 0), (X.hi, 1)):
        m, e = math.frexp(v)  # v = m 2^e, m in [1/2, 1)
        if m < 2.0 / 3.0:
            m, e = m * 2.0, e - 1  # m in [2/3, 4/3)
        y = Iv.point(m)
        z = (y - 1.0) / (y + 1.0) if m != 1.0 else Iv.point(0.0)
        r = atanh2(z) + (ln2 * float(e) if e != 0 else Iv.point(0.0))
        out.append(r.lo if side == 0 else r.hi)
    return Iv(out[0], out[1])


# =============================================================================================
# midpoint-radius matrices
# =============================================================================================


class IMat:
    """Midpoint-radius enclosure ``{A : |A - mid| <= rad}`` of a (stack of) real matrices.

    ``mid`` and ``rad`` are float arrays of the same shape (``rad >= 0``).  The
    arithmetic encloses every result of members (the enclosure property); the bounds
    are in the module docstring.
    """

    __slots__ = ("mid", "rad")

    def __init__(self, mid: ArrayLike, rad: ArrayLike | None = None) -> None:
        m = np.array(mid, dtype=float)
        if not np.isfinite(m).all():
            raise ValueError("enclosure with NaN or inf")
        if rad is None:
            r = np.zeros_like(m)
        else:
            r = np.array(np.broadcast_to(rad, m.shape), dtype=float)
            if not np.isfinite(r).all() or (r < 0).any():
                raise ValueError("enclosure radius with NaN, inf or a negative entry")
        self.mid = m
        self.rad = r

    @classmethod
    def _mk(cls, mid: np.ndarray, rad: np.ndarray) -> IMat:
        """Internal constructor without the checks (arguments already float arrays, ``rad >= 0``)."""
        obj = cls.__new__(cls)
        obj.mid = mid
        obj.rad = rad
        return obj

    # ---------------------------------------------------------------- helpers
    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(self.mid.shape)

    @property
    def T(self) -> IMat:
        return IMat._mk(np.swapaxes(self.mid, -1, -2), np.swapaxes(self.rad, -1, -2))

    def abs_up(self) -> np.ndarray:
        """Upper bound of ``|A|`` over the enclosure."""
        return _add_up(np.abs(self.mid), self.rad)

    def norm2_up(self) -> np.ndarray:
        """Upper bound of ``||A||_2`` over the enclosure (one per stacked matrix)."""
        return norm2_up(self.abs_up())

    def __getitem__(self, key: object) -> IMat:
        return IMat._mk(self.mid[key], self.rad[key])  # type: ignore[index,call-overload,unused-ignore]

    def __neg__(self) -> IMat:
        return IMat._mk(-self.mid, self.rad)

    def __add__(self, o: IMat | ArrayLike) -> IMat:
        b = o if isinstance(o, IMat) else IMat(o)
        m = self.mid + b.mid
        # |fl(a + b) - (a + b)| <= u |fl(a + b)| (rounding to nearest; exact if subnormal)
        r = _add_up(up(self.rad + b.rad), up(U * np.abs(m)))
        return IMat._mk(m, r)

    __radd__ = __add__

    def __sub__(self, o: IMat | ArrayLike) -> IMat:
        b = o if isinstance(o, IMat) else IMat(o)
        return self + (-b)

    def __rsub__(self, o: ArrayLike) -> IMat:
        return IMat(o) - self

    def scale(self, s: Iv | float) -> IMat:
        """``s A`` for every ``s`` in the interval and ``A`` in the enclosure."""
        S = Iv.of(s)
        sm, sr = S.mid, S.rad
        m = sm * self.mid
        am = np.abs(self.mid)
        r = _add_up(
            up(abs(sm) * self.rad),
            up(sr * _add_up(am, self.rad)),
            up(U * np.abs(m)),
            ETA,
        )
        return IMat._mk(m, r)

    def scale_each(self, lo: ArrayLike, hi: ArrayLike) -> IMat:
        """``s_k A_k`` for a stack: ``s_k`` in ``[lo_k, hi_k]`` (arrays over the leading dimensions)."""
        lo_, hi_ = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        if np.any(lo_ > hi_):
            raise ValueError("empty scalar interval")
        sm = np.clip(0.5 * lo_ + 0.5 * hi_, lo_, hi_)
        sr = np.maximum(up(hi_ - sm), up(sm - lo_))
        sm_, sr_ = sm[..., None, None], sr[..., None, None]
        m = sm_ * self.mid
        r = _add_up(
            up(np.abs(sm_) * self.rad),
            up(sr_ * _add_up(np.abs(self.mid), self.rad)),
            up(U * np.abs(m)),
            ETA,
        )
        return IMat._mk(m, r)

    def emul(self, o: IMat | ArrayLike) -> IMat:
        """Entrywise product (every ``a_ij b_ij`` of members)."""
        b = o if isinstance(o, IMat) else IMat(o)
        m = self.mid * b.mid
        r = _add_up(
            up(np.abs(self.mid) * b.rad),
            up(self.rad * _add_up(np.abs(b.mid), b.rad)),
            up(U * np.abs(m)),
            ETA,
        )
        return IMat._mk(m, r)

    def __matmul__(self, o: IMat | ArrayLike) -> IMat:
        b = o if isinstance(o, IMat) else IMat(o)
        k = self.mid.shape[-1]
        m = self.mid @ b.mid
        am = np.abs(self.mid)
        bm = np.abs(b.mid)
        g = gamma(k)
        # |members - fl(mA mB)| <= |mA|(gamma_k |mB| + rB) + rA(|mB| + rB) + k eta
        right = _add_up(up(g * bm), b.rad)
        r = mm_up(am, right)
        if np.any(self.rad):
            r = _add_up(r, mm_up(self.rad, _add_up(bm, b.rad)))
        r = _add_up(r, k * ETA)
        return IMat._mk(m, r)

    def __rmatmul__(self, o: ArrayLike) -> IMat:
        return IMat(o) @ self

    def sym(self) -> IMat:
        """Enclosure of ``(A + A^T)/2`` (the symmetric part: the quadratic form of ``A``)."""
        return (self + self.T).scale(0.5)

    @staticmethod
    def block(rows: Sequence[Sequence[IMat | np.ndarray]]) -> IMat:
        """``np.block`` of enclosures (plain arrays are exact)."""
        mids = [[x.mid if isinstance(x, IMat) else np.asarray(x, dtype=float) for x in row] for row in rows]
        rads = [[x.rad if isinstance(x, IMat) else np.zeros(np.shape(x)) for x in row] for row in rows]
        return IMat(np.block(mids), np.block(rads))

    @staticmethod
    def eye(n: int) -> IMat:
        return IMat(np.eye(n))

    def width(self) -> float:
        return float(np.max(self.rad)) if self.rad.size else 0.0

    def contains(self, A: ArrayLike) -> bool:
        """Float membership test (for tests): ``|A - mid| <= rad`` evaluated with a successor step."""
        return bool(np.all(down(np.abs(np.asarray(A, dtype=float) - self.mid)) <= self.rad))


#: Taylor degree and scaling threshold of :func:`expm_enclosure`: ``||X||_inf <= 1/8``.
_EXPM_DEGREE = 13
_EXPM_THETA = Fraction(1, 8)


def _expm_tail() -> float:
    th = _EXPM_THETA
    K = _EXPM_DEGREE
    # sum_{k > K} th^k / k! <= th^{K+1} / (K+1)! / (1 - th/(K+2))
    return float_up(th ** (K + 1) / math.factorial(K + 1) / (1 - th / (K + 2)))


_TAIL = _expm_tail()


def expm_enclosure(M: IMat) -> IMat:
    """Enclosure of ``e^A`` for every ``A`` in ``M`` (a stack of square enclosures).

    Method: ``s`` with ``||M||_inf 2^-s <= 1/8`` (one ``s`` for the whole stack);
    ``X = 2^-s M``; ``e^X = T_K(X) + R`` with the Taylor polynomial ``T_K`` of degree
    ``K = 13`` evaluated by Horner's rule in :class:`IMat` arithmetic (the
    coefficients ``1/j`` as intervals) and ``||R||_inf <= (1/8)^{14}/14! / (1 - 1/(8*15))``
    (< 1e-23), added to every entry's radius (an entry is bounded by the
    inf-norm); then ``e^M = (e^X)^(2^s)`` by ``s`` interval squarings.
    """
    n = M.shape[-1]
    nrm = float(np.max(np.max(sum_up(M.abs_up(), axis=-1), axis=-1)))
    s = 0
    th = float(_EXPM_THETA)
    while nrm > th:
        nrm = float(up(nrm * 0.5))
        s += 1
    f = 2.0**-s
    X = IMat(M.mid * f, _add_up(up(M.rad * f), ETA))
    X = IMat(X.mid, _add_up(X.rad, up(U * np.abs(X.mid))))  # covers rounding of the scaling if subnormal
    I = np.broadcast_to(np.eye(n), M.shape)
    Y = IMat(I)
    for j in range(_EXPM_DEGREE, 0, -1):
        inv_j = Iv(float(down(1.0 / j)), float(up(1.0 / j)))
        Y = (X @ Y).scale(inv_j) + I
    Y = IMat(Y.mid, _add_up(Y.rad, _TAIL))
    for _ in range(s):
        Y = Y @ Y
    return Y
