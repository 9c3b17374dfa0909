"""The H-infinity norm of a stable transfer matrix (Boyd-Balakrishnan / Bruinsma-Steinbuch level-set iteration), used for the bounded-real form of condition (14)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..._validation import (
    FloatArray,
    as_matrix,
    as_square_matrix,
)


def _sigma_max(A: FloatArray, B: FloatArray, C: FloatArray, w: float) -> float:
    n = A.shape[0]
    G = C @ np.linalg.solve(1j * w * np.eye(n) - A, B)
    return float(np.linalg.svd(G, compute_uv=False)[0])


def hinf_norm_peak(
    A: ArrayLike, B: ArrayLike, C: ArrayLike, *, rtol: float = 1e-10
) -> tuple[float, float]:
    """``(||C (sI - A)^-1 B||_inf, peak frequency)`` for Hurwitz ``A`` (strictly proper).

    Bruinsma-Steinbuch (1990) two-step algorithm: ``gamma`` is a singular value of
    ``G(j omega)`` iff ``j omega`` is an eigenvalue of the Hamiltonian
    ``[[A, B B^T / gamma], [-C^T C / gamma, -A^T]]``.  Starting from a lower bound
    (``sigma_max(G(j omega))`` at 0 and at the pole magnitudes), each step tests
    ``gamma = (1 + 2 rtol) gamma_lb``: no imaginary eigenvalue means ``gamma`` is an
    upper bound and the loop stops; otherwise ``gamma_lb`` is raised to the largest
    ``sigma_max`` at the midpoints of the imaginary eigenvalues (quadratic
    convergence).  The returned value is a lower bound attained at the returned
    frequency, within relative ``2 rtol`` of the norm.

    (python-control's ``norm(sys, "inf")`` without slycot fails for non-square
    systems in control 0.10.2 -- it sizes the identity by the outputs -- and detects
    imaginary eigenvalues with ``numpy.isclose``'s absolute tolerance; this routine
    is cross-checked against it on square systems and against frequency sweeps.)

    Returns ``(0, 0)`` when ``G`` vanishes identically (all Markov parameters
    ``C A^j B`` below 1e-14 relative).  Raises ``ValueError`` if ``A`` is not Hurwitz
    (the norm is then infinite or the system unstable) or on shape mismatch.
    """
    A_ = as_square_matrix(A, "A")
    n = A_.shape[0]
    B_ = as_matrix(B, "B", rows=n)
    C_ = as_matrix(C, "C", cols=n)
    poles = np.linalg.eigvals(A_)
    if np.max(poles.real) >= 0:
        raise ValueError(
            f"A must be Hurwitz for the H-infinity norm; max Re eig(A) = {np.max(poles.real):.6g}"
        )
    if not np.any(B_) or not np.any(C_):
        return 0.0, 0.0
    # G == 0 iff all Markov parameters C A^j B (j < n) vanish (no mode both controllable
    # and observable); relative to ||C|| ||A||^j ||B|| a value below 1e-14 is round-off.
    scale = max(1.0, float(np.linalg.norm(A_, 2)))
    Mk, markov = B_.copy(), 0.0
    for j in range(n):
        markov = max(markov, float(np.linalg.norm(C_ @ Mk, 2)) / scale**j)
        Mk = A_ @ Mk
    if markov <= 1e-14 * float(np.linalg.norm(B_, 2) * np.linalg.norm(C_, 2)):
        return 0.0, 0.0
    cands = [0.0] + sorted({float(abs(p)) for p in poles})
    vals = [_sigma_max(A_, B_, C_, w) for w in cands]
    k = int(np.argmax(vals))
    gam_lb, w_peak = vals[k], cands[k]
    if gam_lb <= 1e-300:
        # G != 0 but vanishes at the candidate frequencies by coincidence: a frequency
        # grid gives a positive lower bound.
        grid = np.logspace(-4, 4, 81) * scale
        vals_g = [_sigma_max(A_, B_, C_, float(w)) for w in grid]
        k = int(np.argmax(vals_g))
        gam_lb, w_peak = vals_g[k], float(grid[k])
    BBt, CtC = B_ @ B_.T, C_.T @ C_
    for _ in range(200):
        gam = (1.0 + 2.0 * rtol) * gam_lb
        Ham = np.block([[A_, BBt / gam], [-CtC / gam, -A_.T]])
        ev = np.linalg.eigvals(Ham)
        # imaginary-axis eigenvalues: |Re| tiny relative to the Hamiltonian's scale
        # (round-off moves them off the axis by ~ eps ||Ham||); false positives only
        # add midpoints to test and never lower gam_lb, which stays a true sigma value.
        tol_im = 1e-8 * max(1.0, float(np.linalg.norm(Ham, 1)))
        ws = np.sort(np.abs(ev[np.abs(ev.real) < tol_im].imag))
        ws = np.unique(ws[ws >= 0])
        if ws.size == 0:
            return float(gam_lb), float(w_peak)
        mids = (ws[:-1] + ws[1:]) / 2.0 if ws.size > 1 else ws
        for w in np.concatenate([mids, ws]):
            s = _sigma_max(A_, B_, C_, float(w))
            if s > gam_lb:
                gam_lb, w_peak = s, float(w)
        if gam_lb < gam / (1.0 + 2.0 * rtol) * (1 + 1e-15):
            # no progress although imaginary eigenvalues were reported: they are
            # round-off artefacts at the optimum; gam_lb is accurate to rtol.
            return float(gam_lb), float(w_peak)
    raise RuntimeError("H-infinity norm iteration did not converge")  # pragma: no cover


def hinf_norm(A: ArrayLike, B: ArrayLike, C: ArrayLike, *, rtol: float = 1e-10) -> float:
    """``||C (sI - A)^-1 B||_inf`` for Hurwitz ``A``; see :func:`hinf_norm_peak`."""
    return hinf_norm_peak(A, B, C, rtol=rtol)[0]
