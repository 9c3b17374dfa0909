"""Numeric assembly of the sampled H-infinity inequalities (Fan et al., eq. (E.1) and its dilated / mean-square forms; numpy, used by the certificate and the tests)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from ..._validation import (
    FloatArray,
    check_positive,
)


def _sym(M: FloatArray) -> FloatArray:
    return np.asarray(0.5 * (M + M.T), dtype=float)


def pform_inequality(
    psi: ArrayLike,
    Gtil: ArrayLike,
    Ctil: ArrayLike,
    P: ArrayLike,
    a: float,
    gamma: float,
    s: float = 1.0,
) -> FloatArray:
    """``Phi = [Psi, Gtil]^T P [Psi, Gtil] - diag(a P - s Ctil^T Ctil, s gamma^2 I)`` (must be ``< 0``).

    The per-event H-infinity dissipation inequality (E.1) behind Fan et al.'s
    (21)-(24): ``V(k+1) - a V(k) + s|y|^2 - s gamma^2 |w|^2 < 0`` with ``a = alpha_s^-2``.
    """
    Ps, Gt, Ct, Pm = (np.asarray(x, dtype=float) for x in (psi, Gtil, Ctil, P))
    q = Gt.shape[1]
    M = np.hstack([Ps, Gt])
    out = M.T @ Pm @ M
    out[: Ps.shape[0], : Ps.shape[0]] -= a * Pm - s * Ct.T @ Ct
    out[Ps.shape[0] :, Ps.shape[0] :] -= s * gamma**2 * np.eye(q)
    return _sym(out)


def xform_inequality(
    psi: ArrayLike,
    Gtil: ArrayLike,
    Ctil: ArrayLike,
    X: ArrayLike,
    a: float,
    gamma: float,
    s: float = 1.0,
) -> FloatArray:
    """The Schur/congruence form (E.2) of :func:`pform_inequality` with ``X = P^{-1}`` (must be ``< 0``).

    ``[[-a X, 0, X Psi^T, sqrt(s) X Ctil^T], [0, -s gamma^2 I, Gtil^T, 0],
    [Psi X, Gtil, -X, 0], [sqrt(s) Ctil X, 0, 0, -I]]`` -- Fan et al.'s (17)/(18)
    pattern (Schur complement lemma, congruence with ``diag(P^{-1}, I, ...)``).
    """
    Ps, Gt, Ct, Xm = (np.asarray(x, dtype=float) for x in (psi, Gtil, Ctil, X))
    N, q, r = Ps.shape[0], Gt.shape[1], Ct.shape[0]
    rs = math.sqrt(s)
    Z = np.zeros
    M = np.block(
        [
            [-a * Xm, Z((N, q)), Xm @ Ps.T, rs * Xm @ Ct.T],
            [Z((q, N)), -s * gamma**2 * np.eye(q), Gt.T, Z((q, r))],
            [Ps @ Xm, Gt, -Xm, Z((N, r))],
            [rs * Ct @ Xm, Z((r, q)), Z((r, N)), -np.eye(r)],
        ]
    )
    return _sym(M)


def dilated_inequality(
    psi: ArrayLike,
    Gtil: ArrayLike,
    Ctil: ArrayLike,
    X: ArrayLike,
    Gs: ArrayLike,
    a: float,
    gamma: float,
    s: float = 1.0,
) -> FloatArray:
    """The dilated form (the corrected Theorem 1 without uncertainty, ``reproductions/fan/derivations.md``) -- must be ``> 0``.

    ``[[a (G + G^T - X), 0, (Psi G)^T, sqrt(s) (Ctil G)^T], [0, s gamma^2 I, Gtil^T, 0],
    [Psi G, Gtil, X, 0], [sqrt(s) Ctil G, 0, 0, I]] > 0`` implies (E.1) with
    ``P = X^{-1}`` because ``G + G^T - X <= G^T X^{-1} G`` (congruence with
    ``diag(G^{-1}, I, I, I)``).
    """
    Ps, Gt, Ct, Xm, Gm = (np.asarray(x, dtype=float) for x in (psi, Gtil, Ctil, X, Gs))
    N, q, r = Ps.shape[0], Gt.shape[1], Ct.shape[0]
    rs = math.sqrt(s)
    Z = np.zeros
    PG = Ps @ Gm
    CG = Ct @ Gm
    M = np.block(
        [
            [a * (Gm + Gm.T - Xm), Z((N, q)), PG.T, rs * CG.T],
            [Z((q, N)), s * gamma**2 * np.eye(q), Gt.T, Z((q, r))],
            [PG, Gt, Xm, Z((N, r))],
            [rs * CG, Z((r, q)), Z((r, N)), np.eye(r)],
        ]
    )
    return _sym(M)


def ms_pform_inequality(
    psi1: ArrayLike,
    psi2: ArrayLike,
    eta: float,
    Gtil: ArrayLike,
    Ctil: ArrayLike,
    P: ArrayLike,
    a: float,
    gamma: float,
    s: float = 1.0,
) -> FloatArray:
    """Mean-square inequality (the mean-square variant, ``reproductions/fan/derivations.md``, "What the per-event inequalities prove") -- must be ``< 0``.

    ``eta [Psi1, Gt]^T P [Psi1, Gt] + (1 - eta) [Psi2, Gt]^T P [Psi2, Gt]
    - diag(a P - s Ct^T Ct, s gamma^2 I)``: ``E V(k+1) - a V(k) + s|y|^2 - s gamma^2|w|^2 < 0``
    for i.i.d. Bernoulli events.
    """
    Gt = np.asarray(Gtil, dtype=float)
    Pm = np.asarray(P, dtype=float)
    M1 = np.hstack([np.asarray(psi1, dtype=float), Gt])
    M2 = np.hstack([np.asarray(psi2, dtype=float), Gt])
    N = M1.shape[0]
    q = Gt.shape[1]
    Ct = np.asarray(Ctil, dtype=float)
    out = eta * M1.T @ Pm @ M1 + (1 - eta) * M2.T @ Pm @ M2
    out[:N, :N] -= a * Pm - s * Ct.T @ Ct
    out[N:, N:] -= s * gamma**2 * np.eye(q)
    return _sym(out)


def petersen_pform(
    psi1_nominal: ArrayLike,
    Dbar: ArrayLike,
    Ebar: ArrayLike,
    Gtil: ArrayLike,
    Ctil: ArrayLike,
    P: ArrayLike,
    a: float,
    gamma: float,
    s: float,
    epsilon: float,
    *,
    psi2: ArrayLike | None = None,
    eta: float | None = None,
) -> FloatArray:
    """Petersen's lemma (Fan et al., Lemma 1) applied to the P-form -- must be ``< 0``.

    With ``Psi1(F) = Psi1_nominal + Dbar F Ebar``, the Schur form of (E.1),
    ``M(F) = [[-diag(a P - s Ct^T Ct, s gamma^2 I), [Psi1, Gt]^T P], [P [Psi1, Gt], -P]]``,
    is ``M0 + U F V + (U F V)^T`` with ``U = [0; 0; P Dbar]``, ``V = [Ebar, 0, 0]``;
    ``M0 + eps U U^T + V^T V / eps < 0`` implies ``M(F) < 0`` -- i.e. (E.1) -- for
    every ``F^T F <= I``.  With ``psi2`` and ``eta`` the mean-square form
    (:func:`ms_pform_inequality`) is used instead (blocks weighted ``sqrt(eta)``,
    ``sqrt(1 - eta)``).
    """
    P1, Db, Eb, Gt, Ct, Pm = (
        np.asarray(x, dtype=float) for x in (psi1_nominal, Dbar, Ebar, Gtil, Ctil, P)
    )
    eps = check_positive(epsilon, "epsilon")
    N, q = P1.shape[0], Gt.shape[1]
    top = np.zeros((N + q, N + q))
    top[:N, :N] = -(a * Pm - s * Ct.T @ Ct)
    top[N:, N:] = -s * gamma**2 * np.eye(q)
    if psi2 is None:
        w1 = 1.0
        branches = [np.hstack([P1, Gt])]
    else:
        if eta is None:
            raise ValueError("eta is required with psi2 (mean-square form)")
        w1 = math.sqrt(eta)
        branches = [w1 * np.hstack([P1, Gt]), math.sqrt(1 - eta) * np.hstack([np.asarray(psi2), Gt])]
    nb = len(branches)
    dim = N + q + nb * N
    M0 = np.zeros((dim, dim))
    M0[: N + q, : N + q] = top
    for i, Br in enumerate(branches):
        o = N + q + i * N
        M0[o : o + N, : N + q] = Pm @ Br
        M0[: N + q, o : o + N] = (Pm @ Br).T
        M0[o : o + N, o : o + N] = -Pm
    U = np.zeros((dim, Db.shape[1]))
    U[N + q : 2 * N + q] = w1 * Pm @ Db
    V = np.zeros((Eb.shape[0], dim))
    V[:, :N] = Eb
    return _sym(M0 + eps * U @ U.T + V.T @ V / eps)
