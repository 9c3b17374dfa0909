"""Polynomial machinery of the event-triggered fast paths (Bernstein bounds, event roots, quartic state).

On a step the trigger function on the cubic Hermite interpolant is a degree-6
polynomial in the step fraction; its Bernstein coefficients bound it (convex
hull), :func:`_earliest_root` isolates its earliest root by de Casteljau
subdivision and locates it by safeguarded Newton iteration, and the quartic
maps give the state at an event with an ``O(dt^5)`` local error.  Used by
:func:`consensus_verify.sim.event_triggered.simulate` and
:mod:`consensus_verify.sim.batched` (Arsal et al. (2024), trigger (16)).
"""

from __future__ import annotations

from math import comb

import numpy as np

from consensus_verify._validation import FloatArray

# ---------------------------------------------------------------------------
# Polynomial machinery of the fast path
# ---------------------------------------------------------------------------

# |e(theta)|^2 for a cubic Bezier curve e with control points P_0..P_3 is a
# degree-6 Bernstein polynomial with coefficients
#   b_k = sum_{i+j=k} C(3,i) C(3,j) / C(6,k) <P_i, P_j>,
# and a cubic with Bezier ordinates H_0..H_3 elevates to degree 6 by
#   b_k = sum_i C(3,i) C(3,k-i) / C(6,k) H_i.
_GRAM_TO_BERN = np.zeros((7, 16))
_ELEVATE_3_6 = np.zeros((7, 4))
for _i in range(4):
    for _j in range(4):
        _GRAM_TO_BERN[_i + _j, 4 * _i + _j] = comb(3, _i) * comb(3, _j) / comb(6, _i + _j)
        _ELEVATE_3_6[_i + _j, _i] = comb(3, _i) * comb(3, _j) / comb(6, _i + _j)
# Bernstein (degree 6) -> power basis: B_k^6(t) = C(6,k) t^k (1-t)^(6-k).
_BERN_TO_POW = np.zeros((7, 7))
for _k in range(7):
    for _m in range(_k, 7):
        _BERN_TO_POW[_m, _k] = comb(6, _k) * comb(6 - _k, _m - _k) * (-1) ** (_m - _k)


_BERN_TO_POW_T = _BERN_TO_POW.T.copy()


def _split(b: list[float]) -> tuple[list[float], list[float]]:
    """de Casteljau subdivision of Bernstein coefficients at the midpoint."""
    left = [b[0]]
    right = [b[-1]]
    w = list(b)
    for _ in range(len(b) - 1):
        w = [0.5 * (w[k] + w[k + 1]) for k in range(len(w) - 1)]
        left.append(w[0])
        right.append(w[-1])
    right.reverse()
    return left, right


# ---------------------------------------------------------------------------
# Fast simulator
# ---------------------------------------------------------------------------

# Gauss-Legendre nodes/weights on [0, 1] for the exponential quadrature of h:
# 8 nodes integrate polynomials of degree 15 exactly; the integrand is a
# degree-6 polynomial times exp(-a (1 - theta)) with a = beta dt << 1, so the
# quadrature error (~a^10 / 10!) is far below the O(dt^5) local error of RK4.
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_GL_X = 0.5 * (_GL_X + 1.0)
_GL_W = 0.5 * _GL_W
_BERN_AT_GL = np.array([[comb(6, k) * x**k * (1 - x) ** (6 - k) for k in range(7)] for x in _GL_X])
# Event state: the quartic q on [0, 1] with q(0), q(1), q'(0), q'(1) and q'(c).
# (c = 1/2 is singular: Simpson's rule integrates the cubic q' exactly, so the
# four derivative data and q(1) - q(0) are dependent; c = 1/4 gives cond ~ 1e2.)
# With exact data the interpolation error is O(h^5); the derivative at c is
# f evaluated on the cubic Hermite state there (error O(h^4)), which enters the
# value multiplied by h, so the event state keeps an O(h^5) local error.
_QUARTIC_C = 0.25
_QUARTIC_VINV = np.linalg.inv(
    np.array(
        [
            [1, 0, 0, 0, 0],
            [1, 1, 1, 1, 1],
            [0, 1, 0, 0, 0],
            [0, 1, 2, 3, 4],
            [0, 1, 2 * _QUARTIC_C, 3 * _QUARTIC_C**2, 4 * _QUARTIC_C**3],
        ],
        dtype=float,
    )
)
# cubic Hermite basis [h00, h10, h01, h11] at c (multiply h10, h11 by the step)
_HERMITE_AT_C = np.array(
    [
        2 * _QUARTIC_C**3 - 3 * _QUARTIC_C**2 + 1,
        _QUARTIC_C**3 - 2 * _QUARTIC_C**2 + _QUARTIC_C,
        3 * _QUARTIC_C**2 - 2 * _QUARTIC_C**3,
        _QUARTIC_C**3 - _QUARTIC_C**2,
    ]
)


def _quartic_row_maps(hs: float) -> tuple[FloatArray, FloatArray]:
    """Maps from ``[1, theta, .., theta^4]`` (and its derivative) to weights of stored rows.

    ``VQ[0]``: value weights of the RK rows ``[w0, f0, f(c), k3, k4, w1, f1]``;
    ``VQ[1]``: derivative weights divided by ``hs`` (the state derivative);
    ``VE``: value weights of ``[eta0, eta0', eta1, eta1', eta'(c)]``.  The quartic's
    data are ``[y0, y1, hs y0', hs y1', hs y'(c)]`` (see :data:`_QUARTIC_VINV`).
    """
    Mv = np.zeros((5, 7))
    Mv[0, 0], Mv[2, 1], Mv[4, 2], Mv[1, 5], Mv[3, 6] = 1.0, hs, hs, 1.0, hs
    Md = np.zeros((5, 7))
    Md[0, 0], Md[2, 1], Md[4, 2], Md[1, 5], Md[3, 6] = 1.0 / hs, 1.0, 1.0, 1.0 / hs, 1.0
    Me = np.zeros((5, 5))
    Me[0, 0], Me[2, 1], Me[1, 2], Me[3, 3], Me[4, 4] = 1.0, hs, 1.0, hs, hs
    VQ = np.stack([_QUARTIC_VINV @ Mv, _QUARTIC_VINV @ Md])
    return VQ, _QUARTIC_VINV @ Me


class _StepConstants:
    """Matrices of one step length ``hs`` (cached for the regular step ``dt``).

    ``T`` maps the per-agent Gram matrix of the rows ``[S_held, S0, S0', S1, S1']``
    (flattened, 25 entries) to the 7 Bernstein coefficients of ``||e_i(theta)||^2``
    on the cubic Hermite interpolant; when all agents share ``beta`` and
    ``nu pi`` an 8th column gives the exponential-quadrature term of ``eta``
    directly (``uniform``), otherwise ``Wq`` (one row per agent) is used.
    """

    __slots__ = ("hs", "T", "GhT", "Wq", "decay", "uniform")

    def __init__(self, hs: float, beta: FloatArray, rate: FloatArray, dynamic: bool) -> None:
        c = hs / 3.0
        self.hs = hs
        # Bezier control points of e = S_held - S(theta) from [S_held, S0, S0', S1, S1']
        Ce = np.array(
            [[1, -1, 0, 0, 0], [1, -1, -c, 0, 0], [1, 0, 0, -1, c], [1, 0, 0, -1, 0]], dtype=float
        )
        # ||e||^2 Bernstein = sum_ab G2B[k, ab] <P_a, P_b>, P_a = sum_r Ce[a, r] Sb_r
        T = np.einsum("kab,ar,bs->rsk", _GRAM_TO_BERN.reshape(7, 4, 4), Ce, Ce).reshape(25, 7)
        # Bezier ordinates of eta(theta) from [eta0, eta0', eta1, eta1'], elevated to degree 6
        Hc = np.array([[1, 0, 0, 0], [1, c, 0, 0], [0, 0, 1, -c], [0, 0, 1, 0]], dtype=float)
        self.GhT = (_ELEVATE_3_6 @ Hc).T.copy()
        self.uniform = bool(np.all(beta == beta[0]) and np.all(rate == rate[0]))
        if dynamic:
            a = beta * hs
            # Wq[i, k] = rate_i hs int_0^1 exp(-a_i (1 - theta)) B_k^6(theta) d theta
            self.Wq = (rate * hs)[:, None] * (
                (np.exp(-np.outer(a, 1.0 - _GL_X)) * _GL_W) @ _BERN_AT_GL
            )
            self.decay = np.exp(-a)
            if self.uniform:
                T = np.hstack([T, (T @ self.Wq[0])[:, None]])
        else:
            self.Wq = np.zeros((beta.size, 7))
            self.decay = np.ones(beta.size)
        self.T = T


def _hermite_basis(theta: FloatArray, hs: FloatArray | float) -> FloatArray:
    """Rows ``[h00, hs h10, h01, hs h11]`` of the cubic Hermite basis at ``theta``.

    Multiplying with the stacked data ``[y0, y0', y1, y1']`` gives the cubic that
    matches values and derivatives at both ends of a step of length ``hs``.
    """
    t2 = theta * theta
    t3 = t2 * theta
    return np.stack(
        [2 * t3 - 3 * t2 + 1, hs * (t3 - 2 * t2 + theta), 3 * t2 - 2 * t3, hs * (t3 - t2)], axis=-1
    )


def _polish(rc: list[float], lo: float, hi: float, flo: float, fhi: float, tol: float) -> float:
    """The root in ``(lo, hi)`` of a polynomial with ``p(lo) = flo < 0 < fhi = p(hi)``.

    ``rc`` are the power-basis coefficients, highest degree first.  Safeguarded
    Newton iteration from the regula-falsi point (bisection whenever a Newton
    step leaves the bracket); returns once the step or the bracket is below ``tol``.
    """
    x = lo - flo * (hi - lo) / (fhi - flo)
    for _ in range(200):
        f = 0.0
        d = 0.0
        for a in rc:
            d = d * x + f
            f = f * x + a
        if f < 0.0:
            lo = x
        else:
            hi = x
        xn = x - f / d if d > 0.0 else lo - 1.0
        if not lo < xn < hi:
            xn = 0.5 * (lo + hi)
        if abs(xn - x) <= 0.5 * tol or hi - lo <= tol:
            return xn
        x = xn
    return x  # pragma: no cover - the bracket halves at least every other iteration


def _earliest_root(bern: list[float], tol: float, power: list[float] | None = None) -> float | None:
    """Earliest ``theta`` in ``(0, 1]`` where the polynomial reaches 0, or ``None``.

    ``bern`` are the Bernstein coefficients on ``[0, 1]`` with ``bern[0] < 0``
    (``power``, optional, the same polynomial in the power basis).
    Sub-intervals whose coefficients are all negative are discarded (the
    polynomial is below their maximum); an interval whose coefficients change
    sign once, from negative to positive, contains exactly one root (Descartes'
    rule of signs in the Bernstein basis), located to ``tol``; otherwise the
    interval is halved (left half first).  An interval narrower than ``tol``
    that cannot be excluded is reported as a root at its left end (a tangency
    within ``tol``).
    """
    if power is None:
        power = (_BERN_TO_POW @ np.asarray(bern, dtype=float)).tolist()
    rc = power[::-1]
    stack: list[tuple[list[float], float, float]] = [(bern, 0.0, 1.0)]
    while stack:
        b, lo, hi = stack.pop()
        if max(b) < 0.0:
            continue
        if b[0] >= 0.0:
            return lo
        if b[-1] > 0.0:
            changes = 0
            prev = False  # b[0] < 0
            for v in b:
                cur = v >= 0.0
                if cur != prev:
                    changes += 1
                    prev = cur
            if changes == 1:
                # The power-basis values at the ends must agree in sign with the
                # Bernstein end coefficients (they can differ by round-off near 0).
                flo = 0.0
                fhi = 0.0
                for a in rc:
                    flo = flo * lo + a
                    fhi = fhi * hi + a
                if flo < 0.0 < fhi:
                    return _polish(rc, lo, hi, flo, fhi, tol)
        if hi - lo <= tol:
            return lo
        left, right = _split(b)
        mid = 0.5 * (lo + hi)
        stack.append((right, mid, hi))
        stack.append((left, lo, mid))
    return None

