"""Published consensus gains: is ``K = mu B^T P`` with ``P > 0``, and the consensus spectral abscissa (Arsal et al. (2024))."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike

from ..._validation import (
    FloatArray,
    as_matrix,
    as_square_matrix,
    check_positive,
)
from .common import _sym


@dataclass(frozen=True)
class GainFactorisation:
    """Is ``K = mu B^T P`` for a symmetric ``P > 0``?  The determined and the free part of ``P``.

    With ``B = U1 R`` (QR) and ``U2`` an orthonormal basis of ``range(B)^perp``, in the
    coordinates ``T = [U1, U2]`` the equation fixes ``P~11 = U1^T P U1`` and
    ``P~12 = U1^T P U2`` and leaves ``P~22 = U2^T P U2`` free.  A symmetric ``P > 0``
    exists iff ``P~11`` is symmetric and positive definite (then any
    ``P~22 > P~21 P~11^-1 P~12`` completes it).

    ``asymmetry`` is ``||P~11 - P~11^T|| / ||P~11||`` (0 for an exact factorisation;
    a published, rounded ``K`` gives ~1e-4); ``residual`` the relative
    ``||mu B^T P - K||_F / ||K||_F`` of the closest factorisation (symmetrised ``P~11``).
    """

    factorisable: bool
    asymmetry: float
    residual: float
    P11_tilde: FloatArray
    P12_tilde: FloatArray
    P22_min: FloatArray
    U1: FloatArray
    U2: FloatArray
    lambda_min_P11: float

    def completion(self, P22_tilde: ArrayLike | None = None) -> FloatArray:
        """A full ``P``: ``P~22`` given, or ``2 P22_min + I`` (comfortably inside the cone)."""
        k = self.U2.shape[1]
        P22 = (
            2.0 * self.P22_min + np.eye(k)
            if P22_tilde is None
            else as_square_matrix(P22_tilde, "P22_tilde", size=k)
        )
        T = np.hstack([self.U1, self.U2])
        Pt = np.block([[self.P11_tilde, self.P12_tilde], [self.P12_tilde.T, P22]])
        return _sym(T @ Pt @ T.T)


def factor_consensus_gain(
    K: ArrayLike, B: ArrayLike, mu: float, *, asymmetry_tol: float = 1e-3
) -> GainFactorisation:
    """Decide whether a given ``K`` equals ``mu B^T P`` with ``P = P^T > 0`` (Arsal et al. (2024), Thm 1).

    ``asymmetry_tol`` is the relative asymmetry of the determined block accepted as
    rounding of published digits (1e-3: published gains carry 3-4 significant digits).

    Raises ``ValueError`` if ``B`` does not have full column rank, shapes mismatch, or
    ``mu <= 0``.
    """
    B_ = as_matrix(B, "B")
    n, q = B_.shape
    K_ = as_matrix(K, "K", rows=q, cols=n)
    mu_f = check_positive(mu, "mu")
    U1, R = np.linalg.qr(B_)
    if np.min(np.abs(np.diag(R))) <= 1e-12 * max(1.0, float(np.abs(R).max())):
        raise ValueError("B must have full column rank to factor K = mu B^T P")
    U2 = sla.null_space(B_.T)
    G = np.linalg.solve(R.T, K_ / mu_f)  # = U1^T P
    P11 = G @ U1
    P12 = G @ U2
    asym = float(np.linalg.norm(P11 - P11.T)) / max(float(np.linalg.norm(P11)), 1e-300)
    P11s = _sym(P11)
    lmin = float(np.linalg.eigvalsh(P11s)[0])
    P22_min = _sym(P12.T @ np.linalg.solve(P11s, P12)) if lmin > 0 else np.full((U2.shape[1],) * 2, np.nan)
    Krec = mu_f * R.T @ np.hstack([P11s, P12]) @ np.hstack([U1, U2]).T
    resid = float(np.linalg.norm(Krec - K_)) / max(float(np.linalg.norm(K_)), 1e-300)
    return GainFactorisation(
        factorisable=bool(asym <= asymmetry_tol and lmin > 0),
        asymmetry=asym,
        residual=resid,
        P11_tilde=P11s,
        P12_tilde=P12,
        P22_min=P22_min,
        U1=U1,
        U2=U2,
        lambda_min_P11=lmin,
    )


def consensus_spectral_abscissa(
    A: ArrayLike, B: ArrayLike, K: ArrayLike, laplacian: ArrayLike
) -> float:
    """``max_k max Re eig(A - lambda_k B K)`` over the nonzero Laplacian eigenvalues.

    The linear part of the closed loop with ``u_i = K sum_j a_ij (x_j - x_i)`` is
    ``I (x) A - L (x) B K``; consensus of the linear agents holds iff this is
    negative (for a graph with a spanning tree, the zero eigenvalue being simple).
    """
    A_ = as_square_matrix(A, "A")
    n = A_.shape[0]
    B_ = as_matrix(B, "B", rows=n)
    K_ = as_matrix(K, "K", rows=B_.shape[1], cols=n)
    L = as_square_matrix(laplacian, "laplacian")
    lam = np.linalg.eigvals(L)
    scale = max(1.0, float(np.abs(lam).max()))
    nz = lam[np.abs(lam) > 1e-9 * scale]
    if nz.size != lam.size - 1:
        raise ValueError(
            f"the Laplacian has {lam.size - nz.size} zero eigenvalues; consensus needs exactly one "
            "(a spanning tree)"
        )
    return float(max(np.max(np.linalg.eigvals(A_ - lk * B_ @ K_).real) for lk in nz))
