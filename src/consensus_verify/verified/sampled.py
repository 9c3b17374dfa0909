"""Rigorous verification of Fan et al.'s sampled-data certificate (:func:`~consensus_verify.synthesis.sampled_hinf.certify`).

Every inequality of the float certificate is re-assembled in enclosure arithmetic
(:class:`~.intervals.IMat`) from the *problem data* -- ``A``, ``B``, ``lambda``,
``C``, ``G``, ``T``, the delays, and the given ``K``, ``P``, ``gamma``, ``alpha_s`` -- and
tested with the verified Cholesky criterion (:mod:`.definite`):

* **discretisation** (Fan et al., eqs. (8), (9), (12)): ``A_d = e^{AT}``,
  ``B_T``, ``G_d`` from one Van Loan block exponential, ``B_0(tau') = Gamma(T - tau')``,
  ``B_1(tau') = e^{A(T - tau')} Gamma(tau')``, each exponential enclosed by
  :func:`~.intervals.expm_enclosure` (Taylor degree 13 with a rigorous remainder,
  scaling and squaring; the step lengths ``T - tau'`` as intervals);
  ``B_lambda = -lambda B`` with its rounding;
* **coordinates**: the float certificate works in input-normalised coordinates
  ``zeta_hat = W_c zeta``; here the congruence is written with the float diagonal
  ``T_w = W_i`` and the *exact* inverse ``T_w^{-1}`` (an interval diagonal), so the
  verified inequality is exactly congruent to the one in the paper's coordinates;
  dividing by ``scale = T ||P||`` is an interval factor ``1/scale`` on ``P`` and the
  supply scale;
* **(E.1) on the delay grid, (E.1) for S2, mean-square form**: enclosures of
  ``[Psi, G]^T P [Psi, G] - diag(a P - s C^T C, s gamma^2 I)`` with ``a = alpha^-2``
  an interval; ``P > 0`` likewise;
* **Petersen (all delays)**: the float certificate uses the decomposition
  ``B_0(tau) = B0bar + D F(tau) E`` built in floating point.  The proof needs it for
  the exact ``B_0(tau)`` and *every* ``tau`` of the range.  For the ``"centred"``
  form this module bounds, uniformly in ``tau``, the residual
  ``rho >= sup_tau ||B_0(tau) - B0bar - D F(tau) E||_2`` with ``F(tau) = diag(f_i(tau))``
  the exact centred functions of the *computed* eigenvalues ``lambda~`` (so
  ``|f_i| <= 1`` holds exactly by monotonicity): with ``A~ = S~ diag(lambda~) S~^{-1}``
  (exact inverse, enclosed via ``X ~ S~^{-1}``, ``||I - X S~|| <= theta < 1``),

  ``rho <= ||B|| ||A - A~|| (T^2/2) e^{(||A|| + ||A - A~||) T}``  (exponentials of ``A`` vs ``A~``)
  ``+ T e^{||A|| T} ||B_true - B_float||``
  ``+ ||S~ diag(c) S~^{-1} B - B0bar|| + ||S~ diag(d) - D|| ||S~^{-1} B|| + ||D|| ||S~^{-1} B - E||``

  with ``c_i, d_i`` the exact centred midpoint/half-range (enclosed by interval
  ``exp``/``phi``).  The residual moves ``Psi_1`` by at most ``||dPsi||`` (also
  counting the float rounding of ``H1 + B1bar K S`` and ``Ebar(K)``), which moves the
  Schur form by at most ``||P|| ||dPsi||``; that is subtracted from the rigorous
  bound of the Petersen matrix.  Other forms: the Petersen item is reported not
  enclosed, with that reason.
* **scalars**: ``alpha_1^eta alpha_2^(1-eta) > 1`` as ``eta ln alpha_1 + (1-eta) ln alpha_2 > 0``
  with interval logarithms (a rigorous lower bound of ``rate - 1``, as ``e^x - 1 >= x``);
  ``||F(tau)|| <= 1`` is replaced by the exact statement above (margin 0, non-strict,
  which is what Petersen's lemma needs).

The grid inequalities are proofs *at the listed delays*; the statement for all
delays rests on the Petersen item.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..certificate import Certificate, Verification
from .checks import find_check, find_scalar, scalar_lower_verification, verify_matrix_items
from .intervals import IMat, Iv, expm_enclosure, iv_exp, iv_log, iv_phi, norm2_up, up

__all__ = ["sampled_certificate_verifier", "discretisation_enclosure", "centred_residual_bound"]

_METHOD = (
    "enclosed from the problem data: Van Loan discretisation (interval Taylor expm with remainder, "
    "scaling and squaring), midpoint-radius assembly (gamma_n product bounds), verified Cholesky "
    "(Rump's criterion, binary64 round-to-nearest)"
)

def _iv_of(x: float) -> Iv:
    return Iv.point(float(x))


def _b_lambda(B: np.ndarray, lam: float) -> IMat:
    """``-lam B`` (exact product enclosed: one rounding per entry)."""
    return IMat(B).scale(Iv.point(-float(lam)))


def _van_loan(A: IMat, Bm: IMat, lo: np.ndarray, hi: np.ndarray) -> IMat:
    """Enclosures of ``exp(h [[A, B], [0, 0]])`` for ``h_k`` in ``[lo_k, hi_k]`` (a stack)."""
    n, p = A.shape[-1], Bm.shape[-1]
    top = IMat.block([[A, Bm]])
    M = IMat(np.zeros((n + p, n + p)))
    M.mid[:n] = top.mid
    M.rad[:n] = top.rad
    k = lo.shape[0]
    stack = IMat(np.broadcast_to(M.mid, (k, n + p, n + p)), np.broadcast_to(M.rad, (k, n + p, n + p)))
    return expm_enclosure(stack.scale_each(lo, hi))


def discretisation_enclosure(
    A: np.ndarray, Bl: IMat, G: np.ndarray | None, T: float, taus: np.ndarray
) -> dict[str, IMat]:
    """``Ad, BT, Gd`` (shape ``(n, .)``) and the stacks ``B0, B1`` over ``taus`` (Fan et al., eqs. (8)-(9))."""
    n, p = A.shape[0], Bl.shape[-1]
    Ai = IMat(A)
    BG = Bl if G is None else IMat.block([[Bl, IMat(G)]])
    ET = _van_loan(Ai, BG, np.array([T]), np.array([T]))[0]
    out: dict[str, IMat] = {"Ad": ET[:n, :n], "BT": ET[:n, n : n + p]}
    out["Gd"] = ET[:n, n + p :] if G is not None else IMat(np.zeros((n, 0)))
    # step lengths: T - tau is one rounded subtraction (enclosed by its neighbours), tau is exact
    d = T - taus
    lo0 = np.maximum(np.nextafter(d, -np.inf), 0.0)
    hi0 = np.nextafter(d, np.inf)
    k = taus.shape[0]
    E = _van_loan(Ai, Bl, np.concatenate([lo0, taus]), np.concatenate([hi0, taus]))
    E0, E1 = E[:k], E[k:]
    out["B0"] = E0[:, :n, n:]
    out["B1"] = E0[:, :n, :n] @ E1[:, :n, n:]
    return out


def _psi_stack(disc: dict[str, IMat], K: np.ndarray, m: int, k: int, which: int) -> IMat:
    """``Psi_1`` (stack over the delays) or ``Psi_2`` (``k = 1``) in minimal coordinates.

    Case A (``m = 1``): ``Psi_1 = [[Ad + B0 K, B1], [K, 0]]``, ``Psi_2 = [[Ad, BT], [0, I]]``
    (Fan et al., eqs. (10)-(11)); case B: the register form of eq. (14)
    (:func:`consensus_verify.closed_loop.case_b_modes`).
    """
    n, p = K.shape[1], K.shape[0]
    dim = n + m * p
    mid = np.zeros((k, dim, dim))
    rad = np.zeros((k, dim, dim))

    def put(r0: int, c0: int, X: IMat | np.ndarray) -> None:
        Xi = X if isinstance(X, IMat) else IMat(X)
        rr, cc = Xi.mid.shape[-2:]
        mid[:, r0 : r0 + rr, c0 : c0 + cc] = Xi.mid
        rad[:, r0 : r0 + rr, c0 : c0 + cc] = Xi.rad

    Ad = disc["Ad"]
    if m == 1:
        if which == 1:
            put(0, 0, Ad + disc["B0"] @ K)
            put(0, n, disc["B1"])
            put(n, 0, K)
        else:
            put(0, 0, Ad)
            put(0, n, disc["BT"])
            put(n, n, np.eye(p))
        return IMat(mid, rad)
    r = [n + (j - 1) * p for j in range(1, m)]
    h = n + (m - 1) * p
    last = r[-1]
    put(0, 0, Ad)
    put(r[0], 0, K)
    for j in range(1, m - 1):
        put(r[j], r[j - 1], np.eye(p))
    if which == 1:
        put(0, last, disc["B0"])
        put(0, h, disc["B1"])
        put(h, last, np.eye(p))
    else:
        put(0, h, disc["BT"])
        put(h, h, np.eye(p))
    return IMat(mid, rad)


def _pform(Psi: IMat, Gt: IMat, Ct: np.ndarray, P: IMat, a: Iv, g2: Iv, s: Iv) -> IMat:
    """Enclosure of (E.1): ``[Psi, Gt]^T P [Psi, Gt] - diag(a P - s Ct^T Ct, s g^2 I)`` (stacked)."""
    k, N = Psi.mid.shape[0], Psi.mid.shape[-1]
    q = Gt.shape[-1]
    Gs = IMat(np.broadcast_to(Gt.mid, (k, N, q)), np.broadcast_to(Gt.rad, (k, N, q)))
    M = IMat(np.concatenate([Psi.mid, Gs.mid], axis=-1), np.concatenate([Psi.rad, Gs.rad], axis=-1))
    out = M.T @ (P @ M)
    sub = IMat(np.zeros((N + q, N + q)))
    tl = P.scale(a) - (IMat(Ct.T) @ Ct).scale(s)
    br = IMat(np.eye(q)).scale(s * g2)
    sub.mid[:N, :N], sub.rad[:N, :N] = tl.mid, tl.rad
    sub.mid[N:, N:], sub.rad[N:, N:] = br.mid, br.rad
    return (out - sub).sym()


def _ms_pform(Psi1: IMat, Psi2: IMat, eta: float, Gt: IMat, Ct: np.ndarray, P: IMat, a: Iv, g2: Iv, s: Iv) -> IMat:
    """Enclosure of the mean-square form ``eta [Psi1,G]^T P [..] + (1-eta) [Psi2,G]^T P [..] - diag(..)``."""
    k, N = Psi1.mid.shape[0], Psi1.mid.shape[-1]
    q = Gt.shape[-1]

    def cat(Ps: IMat) -> IMat:
        Gs = IMat(np.broadcast_to(Gt.mid, (k, N, q)), np.broadcast_to(Gt.rad, (k, N, q)))
        Pk = IMat(np.broadcast_to(Ps.mid, (k, N, N)), np.broadcast_to(Ps.rad, (k, N, N)))
        return IMat(np.concatenate([Pk.mid, Gs.mid], axis=-1), np.concatenate([Pk.rad, Gs.rad], axis=-1))

    M1, M2 = cat(Psi1), cat(Psi2)
    e = _iv_of(eta)
    out = (M1.T @ (P @ M1)).scale(e) + (M2.T @ (P @ M2)).scale(1.0 - e)
    sub = IMat(np.zeros((N + q, N + q)))
    tl = P.scale(a) - (IMat(Ct.T) @ Ct).scale(s)
    br = IMat(np.eye(q)).scale(s * g2)
    sub.mid[:N, :N], sub.rad[:N, :N] = tl.mid, tl.rad
    sub.mid[N:, N:], sub.rad[N:, N:] = br.mid, br.rad
    return (out - sub).sym()


def _diag_iv(lo: np.ndarray, hi: np.ndarray) -> IMat:
    m = np.clip(0.5 * lo + 0.5 * hi, lo, hi)
    r = np.maximum(up(hi - m), up(m - lo))
    return IMat(np.diag(m), np.diag(r))


def _nrm(X: IMat | np.ndarray) -> float:
    Xi = X if isinstance(X, IMat) else IMat(X)
    return float(Xi.norm2_up())


def centred_residual_bound(unc: Any, B_true: IMat) -> tuple[float | None, str]:
    """``rho >= sup_tau ||B_0^true(tau) - B0bar - D F(tau) E||_2`` for a ``"centred"`` decomposition (module doc).

    ``B_true`` encloses the exact input matrix the decomposition stands for (``unc.B``
    is its float value).  Returns ``(rho, "")`` or ``(None, reason)``.
    """
    if getattr(unc, "form", None) != "centred" or unc.S is None or unc.eigenvalues is None:
        return None, (
            f"the uniform decomposition residual is bounded for the 'centred' form only "
            f"(this problem uses {getattr(unc, 'form', '?')!r})"
        )
    lam = np.asarray(unc.eigenvalues)
    if np.iscomplexobj(lam):
        return None, "complex eigenvalues: the centred residual bound needs real ones"
    lam = lam.astype(float)
    S = np.asarray(unc.S, dtype=float)
    A = np.asarray(unc.A, dtype=float)
    Bf = np.asarray(unc.B, dtype=float)
    n = A.shape[0]
    T = float(unc.T)
    lo, hi = (float(x) for x in unc.tau_range)
    X = np.linalg.inv(S)
    Rr = IMat(np.eye(n)) - IMat(X) @ S
    theta = _nrm(Rr)
    if not theta < 0.5:
        return None, f"the eigenvector matrix is too ill-conditioned to enclose its inverse (||I - X S|| <= {theta:.2e})"
    nX = _nrm(X)
    th = Iv.point(theta)
    zx = (Iv.point(nX) * th / (1.0 - th)).hi  # ||Z - X||
    nZ = (Iv.point(nX) / (1.0 - th)).hi
    dA = (Iv.point(_nrm(IMat(A) @ S - IMat(S) @ np.diag(lam))) * nZ).hi  # ||A - A~||
    nB = _nrm(Bf)
    nA = _nrm(A)
    Ti = Iv.point(T)
    mu = Iv.point(nA) + dA
    r1 = (Iv.point(nB) * dA * (Ti * Ti * 0.5) * iv_exp(mu * Ti)).hi
    dB = float(norm2_up(np.asarray(up(np.abs(B_true.mid - Bf) + B_true.rad))))
    rB = (Ti * iv_exp(Iv.point(nA) * Ti) * dB).hi
    # exact centred constants of the computed eigenvalues
    T_hi = Iv.point(T) - hi
    w = Iv.point(hi) - lo
    c_lo, c_hi, d_lo, d_hi = (np.zeros(n) for _ in range(4))
    for i, li in enumerate(lam):
        d = iv_exp(Iv.point(li) * T_hi) * iv_phi(li, w) * 0.5
        c = iv_phi(li, T_hi) + d
        c_lo[i], c_hi[i], d_lo[i], d_hi[i] = c.lo, c.hi, d.lo, d.hi
    Cd, Dd = _diag_iv(c_lo, c_hi), _diag_iv(d_lo, d_hi)
    SC = IMat(S) @ Cd
    rc = (Iv.point(_nrm(SC @ (IMat(X) @ Bf) - unc.B0bar)) + Iv.point(_nrm(SC)) * zx * nB).hi
    XB = IMat(X) @ Bf
    nZB = (Iv.point(_nrm(XB)) + Iv.point(zx) * nB).hi
    nZBE = (Iv.point(_nrm(XB - unc.E)) + Iv.point(zx) * nB).hi
    rd = (Iv.point(_nrm(IMat(S) @ Dd - unc.D)) * nZB + Iv.point(_nrm(unc.D)) * nZBE).hi
    rho = (Iv.point(r1) + rB + rc + rd).hi
    return float(rho), ""


def sampled_certificate_verifier(
    problem: Any,
    K: np.ndarray,
    P: np.ndarray,
    gamma: float,
    alpha_1: float,
    alpha_2: float | None,
    *,
    mode: str,
    supply_scale: float,
    taus: np.ndarray,
    epsilon: float,
    input_scale: np.ndarray,
    Wc: np.ndarray,
    pnorm: float,
    scale: float,
    ucl: Any,
) -> Any:
    """The verifier that :func:`~consensus_verify.synthesis.sampled_hinf.certify` attaches (module doc).

    Items are matched by the names ``certify`` gives them; an item it does not find
    stays not enclosed.
    """

    def run(cert: Certificate) -> None:
        _verify_sampled(
            cert, problem, K, P, gamma, alpha_1, alpha_2, mode=mode, s=supply_scale, taus=taus,
            eps=epsilon, su=input_scale, Wc=Wc, pnorm=pnorm, scale=scale, ucl=ucl,
        )

    return run


def _verify_sampled(
    cert: Certificate, problem: Any, K: np.ndarray, P: np.ndarray, g: float, a1: float, a2: float | None, *,
    mode: str, s: float, taus: np.ndarray, eps: float, su: np.ndarray, Wc: np.ndarray, pnorm: float,
    scale: float, ucl: Any,
) -> None:
    n, p, m = problem.n_states, problem.n_inputs, problem.m
    dim = n + m * p
    Km = np.asarray(K, dtype=float)
    Bl = _b_lambda(np.asarray(problem.B, dtype=float), problem.lam)
    disc = discretisation_enclosure(np.asarray(problem.A, dtype=float), Bl, problem.G, problem.T, taus)
    # congruence: T_w = W_i (float diagonal), its exact inverse as intervals
    t = 1.0 / np.diag(Wc)  # the float W_i of certify
    inv = 1.0 / t  # one rounded division: the exact 1/t lies between its neighbours (exact for t = 1)
    tinv_lo = np.where(t == 1.0, 1.0, np.nextafter(inv, -np.inf))
    tinv_hi = np.where(t == 1.0, 1.0, np.nextafter(inv, np.inf))
    Tinv = _diag_iv(tinv_lo, tinv_hi)
    Tw = IMat(np.diag(t))
    col_t = IMat(t[None, :])
    W = IMat(np.diag(Tinv.mid)[:, None], np.diag(Tinv.rad)[:, None]) @ col_t  # W_ij = tinv_i t_j

    def hat(Psi: IMat) -> IMat:
        Wk = IMat(np.broadcast_to(W.mid, Psi.mid.shape), np.broadcast_to(W.rad, Psi.mid.shape))
        return Psi.emul(Wk)

    Gt_full = IMat(np.zeros((dim, disc["Gd"].shape[-1])))
    Gt_full.mid[:n], Gt_full.rad[:n] = disc["Gd"].mid, disc["Gd"].rad
    Gt = Tinv @ Gt_full
    C = np.asarray(problem.C, dtype=float)
    Ct = np.zeros((C.shape[0], dim))
    Ct[:, :n] = C
    Ct = Ct @ np.diag(t)  # the z-columns have t = 1: exact
    Psym = IMat(np.asarray(P, dtype=float)).sym()
    Ph = Tw.T @ Psym @ Tw
    inv_scale = Iv.point(1.0) / float(scale)
    Pn = Ph.scale(inv_scale)
    sn = Iv.point(float(s)) * inv_scale
    a_1 = Iv.point(1.0) / (Iv.point(a1) * Iv.point(a1))
    g2 = Iv.point(g) * Iv.point(g)
    items: list[tuple[int, IMat, Any]] = []
    # P > 0
    ip = find_check(cert, lambda nm: nm == "P > 0")
    if ip:
        items.append((ip[0], Ph.scale(Iv.point(1.0) / float(pnorm)), "pos"))
    k = taus.shape[0]
    psi1 = hat(_psi_stack(disc, Km, m, k, 1))
    psi2 = hat(_psi_stack(disc, Km, m, 1, 2))
    if mode == "ADS":
        grid_idx = find_check(cert, "S1 dissipation (E.1), tau'=")
        if len(grid_idx) == k:
            Mg = _pform(psi1, Gt, Ct, Pn, a_1, g2, sn)
            items += [(i, Mg[j], "neg") for j, i in enumerate(grid_idx)]
        i2 = find_check(cert, lambda nm: nm == "S2 dissipation (E.1)")
        if i2 and a2 is not None:
            a_2 = Iv.point(1.0) / (Iv.point(a2) * Iv.point(a2))
            items.append((i2[0], _pform(psi2, Gt, Ct, Pn, a_2, g2, sn)[0], "neg"))
    else:
        grid_idx = find_check(cert, "mean-square dissipation, tau'=")
        if len(grid_idx) == k:
            P2 = IMat(np.broadcast_to(psi2.mid[0], psi1.mid.shape), np.broadcast_to(psi2.rad[0], psi1.mid.shape))
            Mg = _ms_pform(psi1, P2, problem.eta, Gt, Ct, Pn, a_1, g2, sn)
            items += [(i, Mg[j], "neg") for j, i in enumerate(grid_idx)]
    # Petersen (every delay)
    penalties: dict[int, float] = {}
    caveats: dict[int, str] = {}
    ipet = find_check(cert, lambda nm: "Petersen" in nm)
    pet_reason = ""
    if ipet:
        rho, why = centred_residual_bound(ucl.unc, Bl.emul(IMat(np.broadcast_to(t[n : n + p][None, :], Bl.shape))))
        if rho is None:
            pet_reason = why
        else:
            dpsi1, dpsi2 = _psi_residual(ucl, disc, Km, su, t, Tinv, n, p, m, rho, mode)
            nP = float(Pn.norm2_up())
            penalties[ipet[0]] = float((Iv.point(nP) * (Iv.point(dpsi1) + (dpsi2 if mode == "MS" else 0.0))).hi)
            caveats[ipet[0]] = (
                f"all delays: decomposition residual rho <= {rho:.2e}, ||dPsi|| <= {dpsi1:.2e}, "
                f"subtracted ||P|| ||dPsi|| = {penalties[ipet[0]]:.2e}"
            )
            items.append((ipet[0], _petersen(ucl, Km, su, Gt, Ct, Pn, a_1, g2, sn, eps, mode, problem.eta), "neg"))
    for i in grid_idx if len(grid_idx) == k else []:
        caveats[i] = (
            "proved at this delay (the grid is sampled); every delay of the range rests on the Petersen item"
        )
    verify_matrix_items(cert, items, method=_METHOD, penalties=penalties, caveats=caveats)
    if ipet and pet_reason:
        cert.set_check_verification(ipet[0], Verification("not-enclosed", None, "", pet_reason))
    for i in find_check(cert, lambda nm: True):
        if i not in cert.check_verifications:
            cert.set_check_verification(
                i, Verification("not-enclosed", None, "", "no enclosure built for this item (name not recognised)")
            )
    # scalars
    for i in find_scalar(cert, "max ||F(tau)|| on the grid"):
        if pet_reason:
            cert.set_scalar_verification(i, Verification("not-enclosed", None, "", pet_reason))
        else:
            cert.set_scalar_verification(
                i,
                Verification(
                    "proved", 0.0, "analytic",
                    "replaced by the exact statement |f_i(tau)| <= 1 for every tau of the range (centred "
                    "functions of the computed eigenvalues are monotone); the float F's rounding is in rho",
                ),
            )
    for i in find_scalar(cert, lambda nm: "eq. (16)" in nm):
        if a2 is not None:
            eta = Iv.point(problem.eta)
            x = eta * iv_log(a1) + (1.0 - eta) * iv_log(a2)
            cert.set_scalar_verification(
                i, scalar_lower_verification(x.lo, "interval logarithms: eta ln a1 + (1-eta) ln a2 <= rate - 1")
            )
    for i in find_scalar(cert, "mean-square rate alpha_ms"):
        cert.set_scalar_verification(i, scalar_lower_verification(float(np.nextafter(a1 - 1.0, -np.inf)), "exact"))


def _psi_residual(
    ucl: Any, disc: dict[str, IMat], K: np.ndarray, su: np.ndarray, t: np.ndarray, Tinv: IMat,
    n: int, p: int, m: int, rho: float, mode: str,
) -> tuple[float, float]:
    """Upper bounds of ``||Psi_s^true(tau) - representation||`` (``s = 1`` all delays, ``s = 2``) in hat coordinates."""
    unc = ucl.unc
    Kh = su[:, None] * K
    # exact hat gain diag(1/t) K and its distance to the float Kh
    tinv = IMat(np.diag(Tinv.mid)[n : n + p, None], np.diag(Tinv.rad)[n : n + p, None])
    Khat = IMat(K).emul(IMat(np.broadcast_to(tinv.mid, K.shape), np.broadcast_to(tinv.rad, K.shape)))
    dK = _nrm(Khat - Kh)
    nKh = _nrm(Khat)
    dAd = _nrm(disc["Ad"] - ucl.H1[:n, :n])
    BT_hat = disc["BT"].emul(IMat(np.broadcast_to(t[n : n + p][None, :], disc["BT"].shape)))
    dBT = _nrm(BT_hat - (IMat(unc.B0bar) + unc.B1bar))
    nB0 = _nrm(unc.B0bar)
    nDE = (Iv.point(_nrm(unc.D)) * _nrm(unc.E)).hi
    # float rounding of nom = H1 + B1bar K S and of Ebar(K) = Ebar + EK K S
    nom_f = ucl.psi1_nominal(Kh)
    nom_e = IMat(ucl.H1) + IMat(ucl.B1bar) @ (IMat(Kh) @ ucl.S)
    d_nom = _nrm(nom_e - nom_f)
    Eb_e = IMat(ucl.Ebar) + IMat(ucl.EK) @ (IMat(Kh) @ ucl.S)
    d_Eb = (Iv.point(_nrm(ucl.Dbar)) * _nrm(Eb_e - ucl.Ebar_of(Kh))).hi
    d1 = (
        Iv.point(dAd) + dBT + Iv.point(rho) * (1.0 + max(1.0, nKh)) + Iv.point(dK) * (1.0 + nB0 + nDE)
        + d_nom + d_Eb
    ).hi
    d2 = 0.0
    if mode == "MS":
        psi2_f = ucl.psi2(Kh)
        psi2_e = IMat(ucl.H2) + IMat(ucl.B2bar) @ (IMat(Kh) @ ucl.S)
        hs = n + (m - 1) * p
        dBT2 = _nrm(BT_hat - ucl.H2[:n, hs : hs + p])  # Psi_2 holds the float B_T of the loop itself
        d2 = (Iv.point(dAd) + dBT2 + dK + _nrm(psi2_e - psi2_f)).hi
    return float(d1), float(d2)


def _petersen(
    ucl: Any, K: np.ndarray, su: np.ndarray, Gt: IMat, Ct: np.ndarray, Pn: IMat, a: Iv, g2: Iv, s: Iv,
    eps: float, mode: str, eta: float,
) -> IMat:
    """Enclosure of :func:`~consensus_verify.synthesis.sampled_hinf.petersen_pform` (float representation data)."""
    Kh = su[:, None] * K
    nom = ucl.psi1_nominal(Kh)
    Eb = ucl.Ebar_of(Kh)
    Db = ucl.Dbar
    N, q = nom.shape[0], Gt.shape[-1]
    if mode == "MS":
        w1 = Iv.point(eta).sqrt()
        w2 = (1.0 - Iv.point(eta)).sqrt()
        branches = [IMat.block([[IMat(nom), Gt]]).scale(w1), IMat.block([[IMat(ucl.psi2(Kh)), Gt]]).scale(w2)]
    else:
        w1 = Iv.point(1.0)
        branches = [IMat.block([[IMat(nom), Gt]])]
    nb = len(branches)
    dimM = N + q + nb * N
    mid = np.zeros((dimM, dimM))
    rad = np.zeros((dimM, dimM))

    def put(r0: int, c0: int, X: IMat) -> None:
        rr, cc = X.mid.shape
        mid[r0 : r0 + rr, c0 : c0 + cc] = X.mid
        rad[r0 : r0 + rr, c0 : c0 + cc] = X.rad

    tl = -(Pn.scale(a) - (IMat(Ct.T) @ Ct).scale(s))
    put(0, 0, tl)
    put(N, N, -IMat(np.eye(q)).scale(s * g2))
    for i, Br in enumerate(branches):
        o = N + q + i * N
        PB = Pn @ Br
        put(o, 0, PB)
        put(0, o, PB.T)
        put(o, o, -Pn)
    M0 = IMat(mid, rad)
    U = IMat(np.zeros((dimM, Db.shape[1])))
    PD = (Pn @ Db).scale(w1)
    U.mid[N + q : 2 * N + q], U.rad[N + q : 2 * N + q] = PD.mid, PD.rad
    V = np.zeros((Eb.shape[0], dimM))
    V[:, :N] = Eb
    e = Iv.point(float(eps))
    return (M0 + (U @ U.T).scale(e) + (IMat(V.T) @ V).scale(1.0 / e)).sym()
