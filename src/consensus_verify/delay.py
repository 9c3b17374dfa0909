"""Delay margins and characteristic roots of continuous-time consensus with a uniform delay.

The network ``x_i' = A x_i + B K sum_j a_ij (x_j(t - tau) - x_i(t - tau))`` reads
``x' = (I (x) A) x - (L (x) B K) x(t - tau)``. A (complex) Schur or eigen basis of the
Laplacian ``L`` decouples it into the consensus mode (``lambda = 0``: ``x' = A x``, the
agreement dynamics) and one disagreement mode per non-zero eigenvalue ``lambda`` of ``L``
(Fax & Murray 2004, Thm. 3, for the delay-free case; the delay is uniform, so it commutes
with the change of basis)::

    xi' = A xi - lambda B K xi(t - tau),                                    (D.1)

with the characteristic function ``Delta(s) = det(s I - A + lambda B K e^{-s tau})``. The
network reaches consensus iff every mode (D.1) is exponentially stable (all roots of
``Delta`` in ``Re s < 0``). For single integrators on an undirected graph
(``A = 0``, ``B K = 1``) this gives the classical bound ``tau < pi / (2 lambda_max)``
(Olfati-Saber & Murray 2004, Thm. 10).

What is here
------------
* :func:`delay_margin`: the smallest uniform delay at which some mode loses stability
  (``inf`` if none does), by an exact frequency criterion -- no grid in ``tau`` or ``omega``
  (see :func:`mode_crossings` for the method).
* :func:`mode_crossings`: every imaginary-axis crossing ``s = j omega`` of a mode, with the
  smallest delay at which it occurs, its period in ``tau`` and the crossing direction.
* :func:`characteristic_roots`: the rightmost roots of ``Delta`` at a given delay (Lambert W
  for scalar modes, a Chebyshev discretisation with Newton refinement otherwise).
* :func:`network_delay_margin`: :func:`delay_margin` with the eigenvalues of a graph.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.special
from numpy.typing import ArrayLike, NDArray

from ._validation import FloatArray, as_matrix, as_square_matrix, check_positive
from .graphs import laplacian_eigenvalues

__all__ = [
    "Crossing",
    "mode_matrices",
    "mode_crossings",
    "mode_delay_margin",
    "delay_margin",
    "network_delay_margin",
    "characteristic_roots",
    "spectral_abscissa",
]

ComplexArray = NDArray[np.complex128]

#: A quadratic-eigenvalue candidate ``z`` is examined if ``||z| - 1| <= CIRCLE_TOL``. The
#: eigenvalues on the unit circle come in (near-)double pairs (``v (x) w`` and its swap), whose
#: computed values are accurate to ~ sqrt(eps) ~ 1e-8 relative; 1e-5 keeps them with room, and
#: every candidate is then refined by Newton's method on the original equation and kept only
#: if its residual is at rounding level (:data:`RESIDUAL_TOL`), so a loose filter cannot add a
#: spurious crossing.
CIRCLE_TOL = 1e-5

#: A refined crossing or root is accepted if ``sigma_min(T) <= RESIDUAL_TOL * scale`` with
#: ``scale = 1 + ||A|| + ||lambda B K|| + |s|`` (a normwise backward error: Newton converges
#: quadratically to ~ 1e-15; 1e-9 leaves room for ill-conditioned (near-double) roots).
RESIDUAL_TOL = 1e-9

#: The delay-free mode counts as exponentially stable only if its spectral abscissa is below
#: ``-STABILITY_RTOL * scale``: eigenvalues are computed with an absolute error ~ eps * scale, so
#: a root on the imaginary axis (critical stability, e.g. a directed ring with a marginal gain)
#: shows up with |Re| ~ 1e-16 scale of either sign; 1e-10 puts every such root on the unstable
#: side with a wide margin and no exponentially stable mode of the test plants near it.
STABILITY_RTOL = 1e-10

#: Crossings with ``|omega| < OMEGA_RTOL * scale`` are not crossings of the delay-dependent kind:
#: they are the limit ``tau -> inf`` of roots that approach ``s = 0`` when ``A + M`` is singular
#: (``e^{-j omega tau} -> -1``), found at delays ~ 1 / (OMEGA_RTOL * scale) or beyond. Such
#: delays are not resolved (documented in :func:`mode_crossings`).
OMEGA_RTOL = 1e-7

#: A crossing with ``|Re ds/dtau| <= DIRECTION_RTOL * scale^2`` is reported as tangential by
#: :meth:`Crossing.tangential` (``ds/dtau`` has units 1/time^2): a touch by a double root computes
#: to ~ sqrt(eps) * scale^2 ~ 1e-8 scale^2 of either sign; 1e-6 leaves room above that.
DIRECTION_RTOL = 1e-6


@dataclass(frozen=True)
class Crossing:
    """One family of imaginary-axis crossings of the mode ``lambda``: ``s = j omega`` at
    ``tau = tau0 + k * period`` (``k = 0, 1, ...``).

    ``direction`` is ``Re ds/dtau`` at the crossing (> 0: the root moves into the right
    half-plane as ``tau`` grows; the sign is the same for every ``k``, Cooke & van den
    Driessche 1986; ``~0``: a tangential touch, :attr:`tangential`); ``residual`` the backward
    error of the refined crossing; ``scale = 1 + ||A|| + ||lam B K||``.
    """

    lam: complex
    omega: float
    tau0: float
    period: float
    direction: float
    residual: float
    scale: float = 1.0

    @property
    def tangential(self) -> bool:
        """``|Re ds/dtau| <= DIRECTION_RTOL * scale^2``: a touch of the axis, not a crossing."""
        return abs(self.direction) <= DIRECTION_RTOL * self.scale**2


def mode_matrices(A: ArrayLike, B: ArrayLike, K: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Validate the agent ``(A, B)`` and the gain ``K`` and return ``(A, B K)``.

    ``A`` is ``n x n``, ``B`` is ``n x p``, ``K`` is ``p x n``; all finite (``ValueError``
    naming the argument otherwise).
    """
    Am = as_square_matrix(A, "A")
    n = Am.shape[0]
    if n == 0:
        raise ValueError("A must have at least one state")
    Bm = as_matrix(B, "B", rows=n)
    Km = as_matrix(K, "K", rows=Bm.shape[1], cols=n)
    return Am, Bm @ Km


def _check_lambda(lam: complex | float, name: str = "lambda") -> complex:
    try:
        z = complex(lam)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a (complex) number, got {lam!r}") from exc
    if not (math.isfinite(z.real) and math.isfinite(z.imag)):
        raise ValueError(f"{name} must be finite, got {z}")
    if z.real <= 0:
        raise ValueError(
            f"{name} = {z} is not a non-zero Laplacian eigenvalue: those have Re lambda > 0 on a "
            "graph with a spanning tree (leave out the eigenvalue 0, the agreement mode)"
        )
    return z


def _check_lambdas(lambdas: ArrayLike | complex) -> ComplexArray:
    arr = np.atleast_1d(np.asarray(lambdas))
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"lambdas must be a non-empty 1-D sequence, got shape {arr.shape}")
    if arr.dtype.kind not in "biufc":
        raise ValueError(f"lambdas must be numbers, got dtype {arr.dtype}")
    return np.array([_check_lambda(x, f"lambdas[{i}]") for i, x in enumerate(arr)], dtype=np.complex128)


def _scale(A: FloatArray, M: ComplexArray, s: complex = 0.0) -> float:
    return 1.0 + float(np.linalg.norm(A, 2)) + float(np.linalg.norm(M, 2)) + abs(s)


def _sigma_min_vectors(T: ComplexArray) -> tuple[float, ComplexArray, ComplexArray]:
    U, sv, Vh = np.linalg.svd(T)
    return float(sv[-1]), U[:, -1], Vh[-1].conj()


def _refine_crossing(A: FloatArray, M: ComplexArray, omega: float, phi: float) -> tuple[float, float, float]:
    """Newton's method on ``mu(omega, phi) = 0``, ``mu`` the eigenvalue of
    ``T = j omega I - A + e^{-j phi} M`` nearest 0 (2 real unknowns, 1 complex equation)."""
    n = A.shape[0]
    eye = np.eye(n)
    for _ in range(50):
        T = 1j * omega * eye - A + np.exp(-1j * phi) * M
        w, vl, vr = sla.eig(T, left=True, right=True)
        i = int(np.argmin(np.abs(w)))
        mu, u, v = w[i], vl[:, i], vr[:, i]
        uv = np.vdot(u, v)
        if abs(uv) < 1e-14:  # a defective eigenvalue: no Newton step, keep the estimate
            break
        d_om = np.vdot(u, 1j * v) / uv
        d_ph = np.vdot(u, -1j * np.exp(-1j * phi) * (M @ v)) / uv
        J = np.array([[d_om.real, d_ph.real], [d_om.imag, d_ph.imag]])
        try:
            step = np.linalg.solve(J, [-mu.real, -mu.imag])
        except np.linalg.LinAlgError:
            break
        omega += float(step[0])
        phi += float(step[1])
        if abs(step[0]) <= 1e-15 * (1 + abs(omega)) and abs(step[1]) <= 1e-15 * (1 + abs(phi)):
            break
    T = 1j * omega * eye - A + np.exp(-1j * phi) * M
    res = _sigma_min_vectors(T)[0] / _scale(A, M, 1j * omega)
    return omega, phi, res


def _direction(A: FloatArray, M: ComplexArray, omega: float, tau: float) -> float:
    """``Re ds/dtau`` at the root ``s = j omega`` (implicit differentiation of ``det T(s, tau)``,
    ``T = s I - A + e^{-s tau} M``: ``ds/dtau = -u^* T_tau v / u^* T_s v`` with the singular
    vectors ``u, v`` of the null direction)."""
    s = 1j * omega
    e = np.exp(-s * tau)
    T = s * np.eye(A.shape[0]) - A + e * M
    _, u, v = _sigma_min_vectors(T)
    num = np.vdot(u, -s * e * (M @ v))
    den = np.vdot(u, v - tau * e * (M @ v))
    return float((-num / den).real)


def _tau_family(omega: float, phi: float) -> tuple[float, float]:
    """Smallest ``tau > 0`` with ``omega tau = phi (mod 2 pi)``, and the period ``2 pi / |omega|``."""
    ph = phi % (2 * math.pi)
    period = 2 * math.pi / abs(omega)
    if omega > 0:
        tau0 = ph / omega
    else:
        tau0 = (ph - 2 * math.pi) / omega
    if tau0 <= 1e-14 * period:
        tau0 += period
    return tau0, period


def _scalar_crossings(a: float, m: complex) -> list[tuple[float, float]]:
    """Closed form for ``n = 1``: ``j omega = a - m e^{-j phi}`` needs ``|j omega - a| = |m|``."""
    d = abs(m) ** 2 - a * a
    if d <= 0:
        return []
    out = []
    for omega in (math.sqrt(d), -math.sqrt(d)):
        z = (a - 1j * omega) / m  # = e^{-j phi}
        out.append((omega, -math.atan2(z.imag, z.real)))
    return out


def _qep_crossings(A: FloatArray, M: ComplexArray) -> list[tuple[float, float]]:
    """Candidates ``(omega, phi)`` from the Kronecker-sum quadratic eigenvalue problem.

    With ``z = e^{-j phi}`` on the unit circle, ``det(j omega I - A + z M) = 0`` and its complex
    conjugate ``det(-j omega I - A + z^{-1} conj(M)) = 0`` hold together; adding the two
    (Kronecker sum) eliminates ``omega``::

        [z^2 (M (x) I) - z (A (x) I + I (x) A) + I (x) conj(M)] (v (x) w) = 0     (D.2)

    (Chen, Gu & Nett 1995; Louisell 2001). Every crossing gives an eigenvalue ``z`` of (D.2) on
    the unit circle; ``omega`` is then the imaginary part of an imaginary-axis eigenvalue of
    ``A - z M``. (D.2) is solved through its companion linearisation (QZ, size ``2 n^2``).
    """
    n = A.shape[0]
    eye = np.eye(n)
    Q2 = np.kron(M, eye)
    Q1 = -(np.kron(A, eye) + np.kron(eye, A))
    Q0 = np.kron(eye, M.conj())
    N = n * n
    Z = np.zeros((N, N))
    I_N = np.eye(N)
    L0 = np.block([[Z, I_N], [-Q0, -Q1]])
    L1 = np.block([[I_N, Z], [Z, Q2]])
    w, _ = sla.eig(L0, L1, homogeneous_eigvals=True)
    alpha, beta = w
    cands: list[tuple[float, float]] = []
    scale = _scale(A, M)
    for al, be in zip(alpha, beta, strict=True):
        if abs(be) < 1e-300 or not np.isfinite(al):
            continue
        z = al / be
        if not np.isfinite(z) or abs(abs(z) - 1.0) > CIRCLE_TOL:
            continue
        z = z / abs(z)
        for mu in np.linalg.eigvals(A - z * M):
            if abs(mu.real) <= 1e-6 * scale and abs(mu.imag) > 1e-12 * scale:
                cands.append((float(mu.imag), float(-np.angle(z))))
    return cands


def mode_crossings(A: ArrayLike, B: ArrayLike, K: ArrayLike, lam: complex | float) -> list[Crossing]:
    """All imaginary-axis crossings of the delayed mode ``xi' = A xi - lam B K xi(t - tau)`` (D.1).

    Method (exact frequency criterion, no sweep): a root ``s = j omega`` (``omega != 0``) at
    delay ``tau`` means ``det(j omega I - A + z M) = 0`` with ``M = lam B K`` and
    ``z = e^{-j omega tau}`` on the unit circle. For a scalar mode the crossing frequencies are
    closed-form (``omega^2 = |M|^2 - A^2``); otherwise they are the unit-circle eigenvalues of
    the ``tau``-free quadratic eigenvalue problem (D.2), see :func:`_qep_crossings`. Each
    candidate is refined by Newton's method on the original equation in ``(omega, omega tau)``
    and accepted only with a backward error below :data:`RESIDUAL_TOL`. ``omega = 0`` is no
    crossing of a delay-dependent kind: ``s = 0`` is a root for one delay iff for all (then
    ``A - M`` is singular and the delay-free mode is already not Hurwitz).

    Not resolved: crossings at ``|omega| < OMEGA_RTOL * scale`` (roots creeping to ``s = 0`` as
    ``tau -> inf``; they would need delays beyond ~ ``1e7 / scale``).

    Returns one :class:`Crossing` per frequency (both signs for a complex ``lam``; for a real
    ``lam`` the ``omega < 0`` twins are dropped), sorted by ``tau0``.
    """
    Am, BK = mode_matrices(A, B, K)
    z = _check_lambda(lam)
    M = np.asarray(z * BK, dtype=np.complex128)
    n = Am.shape[0]
    if n == 1:
        cands = _scalar_crossings(float(Am[0, 0]), complex(M[0, 0]))
    else:
        cands = _qep_crossings(Am, M)
    found: list[Crossing] = []
    for omega, phi in cands:
        om, ph, res = _refine_crossing(Am, M, omega, phi)
        if res > RESIDUAL_TOL or abs(om) < OMEGA_RTOL * _scale(Am, M):
            continue
        if z.imag == 0 and om < 0:
            continue  # the conjugate of a crossing at +|omega|, same delays
        tau0, period = _tau_family(om, ph)
        if any(abs(c.omega - om) <= 1e-9 * (1 + abs(om)) and abs(c.tau0 - tau0) <= 1e-9 * (1 + tau0) for c in found):
            continue
        found.append(Crossing(z, om, tau0, period, _direction(Am, M, om, tau0), res, _scale(Am, M)))
    return sorted(found, key=lambda c: c.tau0)


def _delay_free_abscissa(A: FloatArray, M: ComplexArray) -> float:
    return float(np.max(np.linalg.eigvals(A - M).real))


def mode_delay_margin(A: ArrayLike, B: ArrayLike, K: ArrayLike, lam: complex | float) -> float:
    """The delay margin of the mode (D.1): the largest ``tau*`` with exponential stability on ``[0, tau*)``.

    ``0.0`` if the delay-free mode ``A - lam B K`` is not Hurwitz (a root within
    :data:`STABILITY_RTOL` of the imaginary axis counts as not Hurwitz: critical stability is
    not exponential stability, and rounding cannot decide it). Otherwise the smallest ``tau0``
    of the crossings of :func:`mode_crossings` -- the first delay at which a root reaches the
    imaginary axis; ``inf`` if no root ever does (stable for every delay, e.g.
    ``|lam B K| < |A|`` for a scalar mode with ``A < 0``). The first crossing of a stable mode
    moves a root into the right half-plane (``direction > 0``, generically) or touches the axis
    tangentially (``direction ~ 0``, a double root; the mode is then stable again just past
    ``tau*`` but not at it): either way ``tau*`` ends the interval of exponential stability.
    """
    Am, BK = mode_matrices(A, B, K)
    z = _check_lambda(lam)
    M = np.asarray(z * BK, dtype=np.complex128)
    if _delay_free_abscissa(Am, M) >= -STABILITY_RTOL * _scale(Am, M):
        return 0.0
    taus = [c.tau0 for c in mode_crossings(Am, np.eye(Am.shape[0]), BK, z)]
    return min(taus) if taus else math.inf


def delay_margin(A: ArrayLike, B: ArrayLike, K: ArrayLike, lambdas: ArrayLike | complex) -> float:
    """The smallest destabilising uniform delay of the network (``inf`` if none).

    ``min`` over the non-zero Laplacian eigenvalues ``lambdas`` of :func:`mode_delay_margin`:
    the network ``x_i' = A x_i + B K sum_j a_ij (x_j(t - tau) - x_i(t - tau))`` reaches
    consensus for every ``0 <= tau < delay_margin`` and not at it (the decoupling (D.1)). Exact
    frequency criterion (:func:`mode_crossings`), no grid. Single integrators on an undirected
    graph: ``pi / (2 lambda_max)`` (Olfati-Saber & Murray 2004, Thm. 10).

    ``lambdas``: the eigenvalues of ``L`` other than the simple eigenvalue 0 (e.g.
    :func:`consensus_verify.graphs.laplacian_eigenvalues`); each needs ``Re lambda > 0``
    (``ValueError`` otherwise, as for NaN or a shape mismatch of ``A, B, K``).
    """
    Am, BK = mode_matrices(A, B, K)
    lams = _check_lambdas(lambdas)
    eye = np.eye(Am.shape[0])
    # a conjugate pair of eigenvalues gives conjugate modes with the same roots up to conjugation
    seen: list[complex] = []
    best = math.inf
    for lam in lams:
        if any(abs(lam - np.conj(s)) <= 1e-12 * abs(lam) or abs(lam - s) <= 1e-12 * abs(lam) for s in seen):
            continue
        seen.append(complex(lam))
        best = min(best, mode_delay_margin(Am, eye, BK, lam))
        if best == 0.0:
            break
    return best


def network_delay_margin(A: ArrayLike, B: ArrayLike, K: ArrayLike, adjacency: ArrayLike) -> float:
    """:func:`delay_margin` over the non-zero Laplacian eigenvalues of the graph ``adjacency``.

    ``ValueError`` if the graph has no directed spanning tree (no consensus at any delay).
    """
    return delay_margin(A, B, K, laplacian_eigenvalues(adjacency))


# ------------------------------------------------------------------------------------------
# characteristic roots
# ------------------------------------------------------------------------------------------


def _cheb(N: int) -> tuple[FloatArray, FloatArray]:
    """Chebyshev differentiation matrix and points ``x_k = cos(k pi / N)`` (Trefethen 2000, cheb)."""
    x = np.cos(np.pi * np.arange(N + 1) / N)
    c = np.ones(N + 1)
    c[0] = c[-1] = 2.0
    c *= (-1.0) ** np.arange(N + 1)
    X = np.tile(x, (N + 1, 1)).T
    dX = X - X.T
    D = np.outer(c, 1.0 / c) / (dX + np.eye(N + 1))
    D -= np.diag(D.sum(axis=1))
    return D, x


def _newton_root(A: FloatArray, M: ComplexArray, tau: float, s: complex) -> tuple[complex, float]:
    """Newton's method for ``det T(s) = 0``, ``T = s I - A + e^{-s tau} M``:
    ``s <- s - 1 / tr(T(s)^{-1} T'(s))`` (Lancaster 1966), ``T' = I - tau e^{-s tau} M``."""
    n = A.shape[0]
    eye = np.eye(n)
    for _ in range(60):
        e = np.exp(-s * tau)
        T = s * eye - A + e * M
        try:
            tr = np.trace(np.linalg.solve(T, eye - tau * e * M))
        except np.linalg.LinAlgError:
            break  # exactly singular: s is a root
        if tr == 0 or not np.isfinite(tr):
            break
        step = 1.0 / tr
        s = s - step
        if not np.isfinite(s):
            return complex(s), math.inf
        if abs(step) <= 1e-15 * (1 + abs(s)):
            break
    T = s * eye - A + np.exp(-s * tau) * M
    return complex(s), _sigma_min_vectors(T)[0] / _scale(A, M, s)


def characteristic_roots(
    A: ArrayLike,
    B: ArrayLike,
    K: ArrayLike,
    lam: complex | float,
    tau: float,
    *,
    n_roots: int = 8,
    n_nodes: int | None = None,
) -> ComplexArray:
    """The ``n_roots`` rightmost roots of ``det(s I - A + lam B K e^{-s tau}) = 0`` (mode (D.1)).

    Sorted by decreasing real part (a conjugate pair, for real data, as two entries).

    * ``tau = 0``: the eigenvalues of ``A - lam B K`` (exact up to LAPACK rounding); ``B K = 0``:
      those of ``A`` (no delayed term).
    * Scalar mode (``n = 1``): ``s_k = a + W_k(-m tau e^{-a tau}) / tau`` with ``m = lam b k``,
      ``W_k`` the branches of the Lambert W function (Asl & Ulsoy 2003): every root is one
      branch; branches ``-n_roots..n_roots`` are evaluated, polished by Newton's method and
      the rightmost ``n_roots`` returned. Accurate to rounding.
    * General mode: the rightmost eigenvalues of a Chebyshev collocation of the
      infinitesimal generator of the delay equation on ``[-tau, 0]`` with ``n_nodes + 1``
      points (Breda, Maset & Vermiglio 2005; spectral accuracy for the roots of moderate
      modulus), each refined by Newton's method on ``det T(s) = 0`` and kept only if its
      backward error ``sigma_min(T(s)) / scale`` is below :data:`RESIDUAL_TOL` (so every
      returned value is a root to ~1e-12 relative). Honest limits: the discretisation
      approximates the roots with ``|s| tau`` up to about ``n_nodes``; a root it misses is
      not returned, so completeness of the *rightmost* set is as good as the discretisation
      (the default ``n_nodes = max(24, 4 n_roots)`` resolves the rightmost roots of the test
      plants with margin; the delay margin never depends on this function).

    Raises ``ValueError`` for a negative or non-finite ``tau`` and for bad matrices.
    """
    Am, BK = mode_matrices(A, B, K)
    z = _check_lambda(lam)
    t = check_positive(tau, "tau", allow_zero=True)
    if not isinstance(n_roots, int) or n_roots < 1:
        raise ValueError(f"n_roots must be a positive integer, got {n_roots!r}")
    M = np.asarray(z * BK, dtype=np.complex128)
    n = Am.shape[0]
    if t == 0.0 or not np.any(M):  # no delayed term: the roots are eigenvalues
        ev0 = np.asarray(np.linalg.eigvals(Am - M if t == 0.0 else Am), dtype=np.complex128)
        return ev0[np.argsort(-ev0.real, kind="stable")][:n_roots]
    cands: list[complex] = []
    if n == 1:
        a, m = float(Am[0, 0]), complex(M[0, 0])
        arg = -m * t * np.exp(-a * t)
        for k in range(-n_roots - 1, n_roots + 2):
            cands.append(complex(a + scipy.special.lambertw(arg, k) / t))
    else:
        N = n_nodes if n_nodes is not None else max(24, 4 * n_roots)
        if not isinstance(N, int) or N < 4:
            raise ValueError(f"n_nodes must be an integer >= 4, got {n_nodes!r}")
        D, _ = _cheb(N)
        D = D * (2.0 / t)  # nodes theta_k = tau (x_k - 1)/2 in [-tau, 0], theta_0 = 0
        G = np.kron(D, np.eye(n)).astype(np.complex128)
        # row block 0: the equation at theta = 0, xi' = A xi(0) - M xi(-tau)
        G[:n, :] = 0.0
        G[:n, :n] = Am
        G[:n, N * n :] = -M
        ev = np.linalg.eigvals(G)
        ev = ev[np.isfinite(ev)]
        ev = ev[np.argsort(-ev.real)][: 3 * n_roots + 2 * n]
        cands = [complex(x) for x in ev]
    roots: list[complex] = []
    for c in cands:
        if not np.isfinite(c):
            continue
        s, res = _newton_root(Am, M, t, c)
        if res > RESIDUAL_TOL or not np.isfinite(s):
            continue
        if any(abs(s - r) <= 1e-8 * (1 + abs(s)) for r in roots):
            continue
        roots.append(s)
    out = np.array(roots, dtype=np.complex128)
    return out[np.argsort(-out.real, kind="stable")][:n_roots]


def spectral_abscissa(
    A: ArrayLike, B: ArrayLike, K: ArrayLike, lambdas: ArrayLike | complex, tau: float
) -> float:
    """``max Re s`` over the rightmost characteristic roots of every mode (D.1) at delay ``tau``.

    The exponential rate of the network's disagreement is ``-spectral_abscissa`` (< 0: it
    grows). Uses :func:`characteristic_roots` (see its accuracy statement).
    """
    Am, BK = mode_matrices(A, B, K)
    lams = _check_lambdas(lambdas)
    eye = np.eye(Am.shape[0])
    best = -math.inf
    for lam in lams:
        r = characteristic_roots(Am, eye, BK, complex(lam), tau, n_roots=2)
        if r.size:
            best = max(best, float(r[0].real))
    return best

