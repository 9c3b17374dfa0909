"""The proof steps of Arsal et al. (2024), Theorems 1 and 3, evaluated on the example's data.

Each function takes the :class:`_study.Study` and returns the slack of the inequalities (or
the residual of the identities) of one group of steps, evaluated at sampled states of a
simulated run (the paper's gains, the candidate graph G*).  The repaired Theorems 1-2 are
checked end to end on a feasible instance (:func:`repaired_instance`): rescaled zeta, small
U, the corrected coupling bound of (35), Q > I and beta > (1 - nu) pi
(``derivations.md``, "Corrected Theorems 1-2").

Notation: ``s = -(L (x) I) xhat`` (eq. (6)), ``x~ = x - xhat``, ``Ups = diag(zeta)``,
``Lhat = (Ups L + L^T Ups) / 2``, ``Bhat = P B B^T P``, ``K_P = mu B^T P``; the held
error enters only through ``K e = u - K s`` (``B^T P e = K e / mu``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.linalg import null_space

from consensus_verify.graphs import algebraic_connectivity, laplacian, left_null_vector
from consensus_verify.nonlinear import CubicDrag, cubic_drag_vmax
from consensus_verify.sim.event_triggered import EventTriggeredNetwork, LyapunovSpec, simulate
from consensus_verify.synthesis.observer_consensus import (
    ControllerLMIData,
    bounded_real_certificate,
    synthesize_controller,
)
from consensus_verify.triggering import DynamicTrigger, bhat_norm


def _rel(lhs: np.ndarray, rhs: np.ndarray) -> float:
    """Smallest ``(rhs - lhs) / scale`` over samples (>= 0: ``lhs <= rhs`` everywhere)."""
    scale = np.maximum(1e-300, np.maximum(np.abs(lhs), np.abs(rhs)))
    return float(np.min((rhs - lhs) / scale))


def _samples(res: Any, every: int = 10) -> np.ndarray:
    return np.arange(0, res.t.size, every)


def _derivatives(st: Any, X: np.ndarray, Xh: np.ndarray, U: np.ndarray, K: np.ndarray | None = None,
                 S_held: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(x', xhat')`` of (1), (3) at one sample with held inputs ``U`` (``N x q``)."""
    phi = st.drag
    Xd = X @ st.A.T + phi(X) @ st.H.T + U @ st.B.T
    Xhd = Xh @ st.A.T + phi(Xh) @ st.H.T + U @ st.B.T + (X - Xh) @ (st.L_ob @ st.C).T
    return Xd, Xhd


def closed_loop_identities(st: Any) -> dict[str, float]:
    """Residuals of (6), (zeta^T (x) I) s = 0, (11) and (30) along the normal run (relative)."""
    res = st.normal.result
    L, z, P, mu = st.L, st.zeta, st.P, st.mu
    KP = mu * st.B.T @ P
    N = res.x.shape[1]
    Ups, Lhat = np.diag(z), (np.diag(z) @ L + L.T @ np.diag(z)) / 2
    Ahat, Bhat = (P @ st.A + st.A.T @ P) / 2, P @ st.B @ st.B.T @ P
    r6 = r_orth = r11 = r30 = 0.0
    for k in _samples(res):
        X, Xh = res.x[k], res.xhat[k]
        S_direct = np.array([sum(st.adjacency[i, j] * (Xh[j] - Xh[i]) for j in range(N)) for i in range(N)])
        S = -(L @ Xh)
        r6 = max(r6, float(np.abs(S - S_direct).max() / max(1e-300, np.abs(S).max())))
        r_orth = max(r_orth, float(np.linalg.norm(z @ S) / max(1e-300, np.linalg.norm(S))))
        # the held e with K_P: K_P e = u - K_P s is not available; take e from the printed gain's
        # held input, e = S_held - S with K e = u - K s, projected: use the identity at the state
        # with a synthetic held error e = 0.1 S (the identity holds for every e)
        E = 0.1 * S
        U = (S + E) @ KP.T
        _, Xhd = _derivatives(st, X, Xh, U)
        Sd = -(L @ Xhd)
        psi = st.drag(Xh)
        Xt = X - Xh
        sd11 = (S @ st.A.T - (L @ S) @ (st.B @ KP).T - (L @ E) @ (st.B @ KP).T
                - (L @ Xt) @ (st.L_ob @ st.C).T - (L @ psi) @ st.H.T)
        r11 = max(r11, float(np.abs(sd11 - Sd).max() / max(1e-300, np.abs(Sd).max())))
        s, e, xt, ps = S.ravel(), E.ravel(), Xt.ravel(), psi.ravel()
        Vs_dot = 2 * s @ np.kron(Ups, P) @ Sd.ravel()
        eq30 = (s @ np.kron(Ups, 2 * Ahat) @ s - s @ np.kron(2 * Lhat, mu * Bhat) @ s
                - 2 * mu * s @ np.kron(Ups @ L, Bhat) @ e - 2 * s @ np.kron(Ups @ L, P @ st.L_ob @ st.C) @ xt
                - 2 * s @ np.kron(Ups @ L, P @ st.H) @ ps)
        r30 = max(r30, abs(eq30 - Vs_dot) / max(1e-300, abs(Vs_dot)))
    return {"(6) s = -(L (x) I) xhat": r6, "(zeta^T (x) I) s = 0": r_orth, "(11)": r11, "(30)": r30}


def observer_steps(st: Any) -> dict[str, float]:
    """Slacks of (19)-(24) and (28) along the normal run (relative; >= 0 holds)."""
    res = st.normal.result
    cert = st.observer_certificate
    G, Q = cert.Gamma, cert.Q
    Ac = st.A - st.L_ob @ st.C
    lhs24, rhs24, lhs28, rhs28 = [], [], [], []
    for k in _samples(res):
        X, Xh = res.x[k], res.xhat[k]
        Xt = X - Xh
        Pt = st.drag(X) - st.drag(Xh)
        lhs24.append(float((Pt * Pt).sum()))
        rhs24.append(st.U_design**2 * float((Xt * Xt).sum()))
        Xtd = Xt @ Ac.T + Pt @ st.H.T  # eq. (12)
        lhs28.append(float(2 * np.einsum("ip,pq,iq->", Xt, G, Xtd)))
        rhs28.append(float(-np.einsum("ip,pq,iq->", Xt, Q, Xt)))
    return {"(24) psi~'psi~ <= U^2 x~'x~": _rel(np.array(lhs24), np.array(rhs24)),
            "(28) V_o' <= -sum x~'Q x~": _rel(np.array(lhs28), np.array(rhs28))}


def young_and_bounds(st: Any) -> dict[str, float]:
    """Slacks of (31)-(34) and (36)-(38) along the normal run, with P from K (the free block guessed)."""
    res = st.normal.result
    L, z, P, mu = st.L, st.zeta, st.P, st.mu
    Ups = np.diag(z)
    Lhat = (Ups @ L + L.T @ Ups) / 2
    Bhat = P @ st.B @ st.B.T @ P
    a = float(algebraic_connectivity(L, z))
    nL2 = float(np.linalg.norm(L, 2) ** 2)
    zM = float(z.max())
    LC = st.L_ob @ st.C
    out: dict[str, list[tuple[float, float]]] = {k: [] for k in ("(31)", "(32)", "(33)", "(34)", "(36)", "(37)", "(38)")}
    for k in _samples(res):
        X, Xh, U = res.x[k], res.xhat[k], res.u[k]
        S = -(L @ Xh)
        s = S.ravel()
        # K e = u - K s with the printed K; B^T P e = K e / mu (K_P ~ K to the printed digits)
        BtPe = (U - S @ st.K.T) / mu
        xt = (X - Xh).ravel()
        psi = st.drag(Xh).ravel()
        UpsL = Ups @ L
        lhs31 = 2 * mu * float(np.einsum("ip,pq,iq->", UpsL @ S, P @ st.B, BtPe))
        t31 = float(s @ np.kron(UpsL @ UpsL.T, mu**2 * Bhat) @ s) + float((BtPe * BtPe).sum())
        lhs32 = 2 * float(s @ np.kron(UpsL, P @ LC) @ xt)
        t32 = float(s @ np.kron(UpsL @ UpsL.T, P @ LC @ LC.T @ P) @ s) + float(xt @ xt)
        lhs33 = 2 * float(s @ np.kron(UpsL, P @ st.H) @ psi)
        t33 = float(s @ np.kron(Ups @ Ups, P @ st.H @ st.H.T @ P) @ s) + float(psi @ np.kron(L.T @ L, np.eye(3)) @ psi)
        out["(31)"].append((lhs31, t31))
        out["(32)"].append((lhs32, t32))
        out["(33)"].append((lhs33, t33))
        out["(34)"].append((lhs31 + lhs32 + lhs33, t31 + t32 + t33))
        out["(36)"].append((a * float(s @ np.kron(Ups, Bhat) @ s), float(s @ np.kron(Lhat, Bhat) @ s)))
        out["(37)"].append((float(s @ np.kron(UpsL @ UpsL.T, Bhat) @ s), zM * nL2 * float(s @ np.kron(Ups, Bhat) @ s)))
        out["(38)"].append((float(s @ np.kron(Ups @ Ups, P @ st.H @ st.H.T @ P) @ s),
                            zM * float(s @ np.kron(Ups, P @ st.H @ st.H.T @ P) @ s)))
    return {k: _rel(np.array([a for a, _ in v]), np.array([b for _, b in v])) for k, v in out.items()}


def step_46(st: Any) -> dict[str, float]:
    """Slack of ||s||^2 <= V_s / (zeta_m lambda_min(P)) <= W(0) / (zeta_m lambda_min(P)) on the normal run."""
    n = st.normal.result
    P, z = st.P, st.zeta
    lam = float(np.linalg.eigvalsh(P)[0])
    W = n.W
    lhs, mid, rhs = [], [], []
    for k in range(n.t.size):
        S = -(st.L @ n.xhat[k])
        Vs = float(np.einsum("i,ip,pq,iq->", z, S, P, S))
        lhs.append(float((S * S).sum()))
        mid.append(Vs / (float(z.min()) * lam))
        rhs.append(float(W[0]) / (float(z.min()) * lam))
    return {"||s||^2 <= V_s / (zeta_m lambda_min P)": _rel(np.array(lhs), np.array(mid)),
            "V_s / (...) <= W(0) / (...)": _rel(np.array(mid), np.array(rhs))}


@dataclass
class Repaired:
    """A feasible instance of the corrected Theorems 1-2 and its simulated run."""

    c: float
    U: float
    v_max: float
    mu: float
    kappa: float
    U_eff: float
    c_psi: float
    design: Any
    Gamma: np.ndarray
    Q: np.ndarray
    rule: DynamicTrigger
    result: Any
    phi: float
    phi_terms: dict[str, float]
    w_slack: float
    w_rate: float
    step39_slack: float
    vmax_traj: float
    zeta: np.ndarray


def repaired_instance(st: Any, *, c: float, U: float, cert_scale: float, horizon: float, dt: float) -> Repaired:
    """Corrected Theorems 1-2 on G*: zeta -> c zeta, mu = mu*(c), (15) with U^2 c_psi, then simulate.

    ``c_psi = ||L||^2 / sigma_zeta^2`` with ``sigma_zeta = min{||L x|| : zeta^T x = 0, ||x|| = 1}``
    is the corrected constant of (35) (derivations.md, "Step (35)").  (14) is the published
    L_ob's solver-free certificate at ``U``, scaled by ``cert_scale`` (14 is homogeneous).
    """
    L = st.L
    z = c * np.asarray(left_null_vector(L, normalization="l2"))
    a = float(algebraic_connectivity(L, z))
    nL = float(np.linalg.norm(L, 2))
    sig = float(np.linalg.svd(L @ null_space(z[None, :]), compute_uv=False).min())
    c_psi = nL**2 / sig**2
    zM, zm = float(z.max()), float(z.min())
    mu = a / (zM * nL**2)
    kappa = a**2 / (zM * nL**2)
    Lam = nL**2 * float(np.linalg.norm(st.L_ob @ st.C, 2)) ** 2
    U_eff = U * math.sqrt(c_psi)
    design = synthesize_controller(st.A, st.B, st.H, ControllerLMIData(kappa, zM, zm, Lam, U_eff), mu,
                                   form="congruence", objective="min_theta_bar")
    obs = bounded_real_certificate(st.A, st.C, st.H, st.L_ob, U)
    G, Q = cert_scale * obs.Gamma, cert_scale * obs.Q
    v_max = cubic_drag_vmax(st.k_drag, U)
    drag = CubicDrag(st.k_drag, v_max, state_dim=6, indices=st.drag_idx)
    net = EventTriggeredNetwork(st.A, st.B, st.C, design.K, st.L_ob, st.adjacency, H=st.H, phi=drag)
    rng = st.ctx.rng("repaired-instance")
    N = st.adjacency.shape[0]
    x0 = np.hstack([rng.uniform(-0.01, 0.01, (N, 3)), rng.uniform(-0.005, 0.005, (N, 3))])
    xh0 = np.hstack([x0[:, :3], np.zeros((N, 3))])
    # h_i(0): a tenth of V(0) / N, so that W(0) is dominated by the consensus and estimation errors
    Xt = x0 - xh0
    S0 = -(L @ xh0)
    V0 = float(np.einsum("ip,pq,iq->", Xt, G, Xt) + np.einsum("i,ip,pq,iq->", z, S0, design.P, S0))
    pi, beta, nu = 1.0, 0.6, 0.5
    rule = DynamicTrigger(bhat_norm(design.P, st.B), pi, beta, nu, 0.1 * V0 / N)
    res = simulate(net, rule, x0, xh0, horizon, dt=dt, n_eval=int(round(horizon * 200)) + 1,
                   lyapunov=LyapunovSpec(design.P, G, z), max_events=200_000)
    terms = {
        "lambda_min(Q - I) / lambda_max(Gamma)": float(np.linalg.eigvalsh(Q - np.eye(6))[0] / np.linalg.eigvalsh(G)[-1]),
        "theta / lambda_max(P)": float(design.theta / np.linalg.eigvalsh(design.P)[-1]),
        "min_i beta_i - (1 - nu) pi_i": float(rule.decay_condition().min()),
    }
    phi = min(terms.values())
    W = np.asarray(res.W)
    bound = np.exp(-phi * res.t) * W[0]
    w_slack = float(np.min((bound - W) / bound))
    w_rate = float(-np.polyfit(res.t[1:], np.log(W[1:]), 1)[0])
    # (39) along the run: V_s' <= -theta sum zeta_i ||s_i||^2 + sum e_i' Bhat e_i + sum ||x~_i||^2
    P = design.P
    lhs, rhs = [], []
    for k in range(0, res.t.size, 2):
        X, Xh, Uk = res.x[k], res.xhat[k], res.u[k]
        S = -(L @ Xh)
        Xhd = Xh @ st.A.T + drag(Xh) @ st.H.T + Uk @ st.B.T + (X - Xh) @ (st.L_ob @ st.C).T
        Sd = -(L @ Xhd)
        lhs.append(2 * float(np.einsum("i,ip,pq,iq->", z, S, P, Sd)))
        BtPe = (Uk - S @ design.K.T) / mu
        rhs.append(-design.theta * float(np.einsum("i,ip,ip->", z, S, S)) + float((BtPe * BtPe).sum())
                   + float(((X - Xh) ** 2).sum()))
    step39 = _rel(np.array(lhs), np.array(rhs))
    vmax_traj = float(max(np.abs(res.x[..., 3:6]).max(), np.abs(res.xhat[..., 3:6]).max()))
    return Repaired(c, U, v_max, mu, kappa, U_eff, c_psi, design, G, Q, rule, res, phi, terms, w_slack,
                    w_rate, step39, vmax_traj, z)


def lemma1_on_family(family: Any, rng: np.random.Generator) -> dict[str, Any]:
    """Lemma 1 on every graph of ``family``: zeta > 0, zeta^T L = 0, a(L) > 0 and no zeta-orthogonal
    Rayleigh quotient below a(L) (200 random directions per graph)."""
    min_zeta, worst_resid, min_a, worst_rq = math.inf, 0.0, math.inf, math.inf
    for g in family:
        L = np.asarray(laplacian(np.asarray(g, dtype=float)), dtype=float)
        z = np.asarray(left_null_vector(L, normalization="l2"))
        min_zeta = min(min_zeta, float(z.min()))
        worst_resid = max(worst_resid, float(np.linalg.norm(z @ L)))
        a = float(algebraic_connectivity(L, z))
        min_a = min(min_a, a)
        Ups = np.diag(z)
        Lhat = (Ups @ L + L.T @ Ups) / 2
        Qb = null_space(z[None, :])
        Xs = Qb @ rng.standard_normal((Qb.shape[1], 200))
        rq = np.einsum("ik,ij,jk->k", Xs, Lhat, Xs) / np.einsum("ik,ij,jk->k", Xs, Ups, Xs)
        worst_rq = min(worst_rq, float((rq.min() - a) / a))
    return {"min zeta_i": min_zeta, "max ||zeta^T L||": worst_resid, "min a(L)": min_a,
            "min (Rayleigh quotient - a) / a": worst_rq}


@dataclass
class RepairedVariant:
    """One more run of the repaired instance: other trigger parameters and initial conditions."""

    pi: float
    beta: float
    nu: float
    phi: float
    min_avg_rate: float
    vmax_traj: float
    holds: bool


def repaired_variants(st: Any, rp: Repaired, n: int, seed: int) -> list[RepairedVariant]:
    """``n`` further runs of the feasible instance ``rp`` (same c, U, K, P, Gamma; the design fixes them).

    Trigger parameters are drawn with ``pi`` log-uniform in [0.2, 2], ``nu`` uniform in [0.25, 0.9]
    and ``beta = (1 - nu) pi + d`` with ``d`` log-uniform in [0.05, 1] (so ``beta > (1 - nu) pi``,
    the corrected Theorem 1's condition); initial conditions in the instance's region (positions
    within 1 cm, velocities within 5 mm/s).  All runs go through one
    :func:`consensus_verify.sim.batched.simulate_batch` call; W is evaluated on the output grid.
    Holds: W(t) <= exp(-phi t) W(0) for t > 0 with the variant's corrected phi, inside the region.
    """
    from consensus_verify.sim.batched import simulate_batch

    rng = np.random.default_rng(seed)
    N = st.adjacency.shape[0]
    L = st.L
    P, G, z = rp.design.P, rp.Gamma, rp.zeta
    drag = CubicDrag(st.k_drag, rp.v_max, state_dim=6, indices=st.drag_idx)
    net = EventTriggeredNetwork(st.A, st.B, st.C, rp.design.K, st.L_ob, st.adjacency, H=st.H, phi=drag)
    rules, X0, Xh0, params = [], [], [], []
    for _ in range(n):
        pi = float(np.exp(rng.uniform(math.log(0.2), math.log(2.0))))
        nu = float(rng.uniform(0.25, 0.9))
        beta = (1 - nu) * pi + float(np.exp(rng.uniform(math.log(0.05), 0.0)))
        x0 = np.hstack([rng.uniform(-0.01, 0.01, (N, 3)), rng.uniform(-0.005, 0.005, (N, 3))])
        xh0 = np.hstack([x0[:, :3], np.zeros((N, 3))])
        Xt, S0 = x0 - xh0, -(L @ xh0)
        V0 = float(np.einsum("ip,pq,iq->", Xt, G, Xt) + np.einsum("i,ip,pq,iq->", z, S0, P, S0))
        rules.append(DynamicTrigger(bhat_norm(P, st.B), pi, beta, nu, 0.1 * V0 / N))
        X0.append(x0)
        Xh0.append(xh0)
        params.append((pi, beta, nu))
    T = float(rp.result.t[-1])
    res = simulate_batch([net] * n, rules, np.stack(X0), np.stack(Xh0), T, dt=1e-3,
                         n_eval=int(round(T * 200)) + 1, max_events=400_000)
    base_terms = [v for k, v in rp.phi_terms.items() if not k.startswith("min_i beta_i")]
    out = []
    for (pi, beta, nu), rule, r in zip(params, rules, res, strict=True):
        Xt = r.x - r.xhat
        S = -np.einsum("ij,tjp->tip", L, r.xhat)
        W = (np.einsum("tip,pq,tiq->t", Xt, G, Xt) + np.einsum("i,tip,pq,tiq->t", z, S, P, S) + r.h.sum(axis=1))
        phi = min(*base_terms, float(rule.decay_condition().min()))
        avg = -np.log(W[1:] / W[0]) / r.t[1:]
        vmax = float(max(np.abs(r.x[..., 3:6]).max(), np.abs(r.xhat[..., 3:6]).max()))
        m = float(avg.min())
        out.append(RepairedVariant(pi, beta, nu, phi, m, vmax, bool(m >= phi and vmax <= rp.v_max)))
    return out
