"""Compiled (numba) kernel of the event-local simulator of :mod:`consensus_verify.sim.batched`.

The same algorithm as the pure-numpy path of :func:`consensus_verify.sim.batched.simulate_batch`
(one network after the other, events in time order, at an event only the
triggering agents' segments and their out-neighbours' trigger polynomials are
rebuilt), written as loops: the numpy path spends its time in the interpreter
(a few hundred small array calls per event), which a compiled loop does not.
The tests compare the two paths (same events, times to round-off
amplification); the benchmark measures the ratio.

Nonlinearity: none, or the cubic drag ``phi_l(x) = -k x_{idx_l}^3``
(:class:`consensus_verify.nonlinear.CubicDrag`, Arsal et al. (2024), Sec. 4);
any other ``phi`` is a Python callable and uses the numpy path.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# ---------------------------------------------------------------------------------------------
# small helpers (all scalar loops)
# ---------------------------------------------------------------------------------------------


@njit(cache=True)
def _rhs(w, c, Mt, HT, has_phi, kd, idx, out):  # type: ignore[no-untyped-def]
    """out = f(w) for one agent row ``w = [x, xhat]`` with the held input term ``c = B u``."""
    d = w.shape[0]
    p = d // 2
    for j in range(d):
        s = 0.0
        for i in range(d):
            s += w[i] * Mt[i, j]
        out[j] = s
    for j in range(p):
        out[j] += c[j]
        out[p + j] += c[j]
    if has_phi:
        m = idx.shape[0]
        for half in range(2):
            o = half * p
            for l in range(m):
                v = w[o + idx[l]]
                ph = -kd * v * v * v
                for j in range(p):
                    out[o + j] += ph * HT[l, j]


@njit(cache=True)
def _rk4(w0, f0, c, hs, Mt, HT, has_phi, kd, idx, w1, f1, fc, tmp, k2, k3, k4):  # type: ignore[no-untyped-def]
    d = w0.shape[0]
    for j in range(d):
        tmp[j] = w0[j] + 0.5 * hs * f0[j]
    _rhs(tmp, c, Mt, HT, has_phi, kd, idx, k2)
    for j in range(d):
        tmp[j] = w0[j] + 0.5 * hs * k2[j]
    _rhs(tmp, c, Mt, HT, has_phi, kd, idx, k3)
    for j in range(d):
        tmp[j] = w0[j] + hs * k3[j]
    _rhs(tmp, c, Mt, HT, has_phi, kd, idx, k4)
    for j in range(d):
        w1[j] = w0[j] + hs * (f0[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]) / 6.0
    _rhs(w1, c, Mt, HT, has_phi, kd, idx, f1)
    # f at the quartic's extra node c = 1/4 of the segment, on the cubic Hermite state there
    q = 0.25
    q2 = q * q
    q3 = q2 * q
    h00 = 2 * q3 - 3 * q2 + 1
    h10 = hs * (q3 - 2 * q2 + q)
    h01 = 3 * q2 - 2 * q3
    h11 = hs * (q3 - q2)
    for j in range(d):
        tmp[j] = h00 * w0[j] + h10 * f0[j] + h01 * w1[j] + h11 * f1[j]
    _rhs(tmp, c, Mt, HT, has_phi, kd, idx, fc)


@njit(cache=True)
def _quartic(w0, f0, w1, f1, fc, ell, theta, VINV, val, der):  # type: ignore[no-untyped-def]
    """Value and time derivative at ``theta`` of the quartic segment."""
    d = w0.shape[0]
    t2 = theta * theta
    pv0, pv1, pv2, pv3, pv4 = 1.0, theta, t2, t2 * theta, t2 * t2
    pd1, pd2, pd3, pd4 = 1.0, 2 * theta, 3 * t2, 4 * t2 * theta
    for j in range(d):
        y0, y1, g0, g1, gc = w0[j], w1[j], ell * f0[j], ell * f1[j], ell * fc[j]
        v = 0.0
        dd = 0.0
        for r in range(5):
            qr = VINV[r, 0] * y0 + VINV[r, 1] * y1 + VINV[r, 2] * g0 + VINV[r, 3] * g1 + VINV[r, 4] * gc
            if r == 0:
                v += pv0 * qr
            elif r == 1:
                v += pv1 * qr
                dd += pd1 * qr
            elif r == 2:
                v += pv2 * qr
                dd += pd2 * qr
            elif r == 3:
                v += pv3 * qr
                dd += pd3 * qr
            else:
                v += pv4 * qr
                dd += pd4 * qr
        val[j] = v
        der[j] = dd / ell if ell > 0.0 else f0[j]


@njit(cache=True)
def _trigger_poly(Sh, S0, dS0, S1, dS1, ell, eta0, etad0, bt, rt, G2B, ELEV, GLX, GLW, BGL, eb, bern):  # type: ignore[no-untyped-def]
    """Bernstein coefficients of ``||e||^2`` (eb) and ``||e||^2 - eta`` (bern); returns eta, eta' at the end."""
    p = Sh.shape[0]
    c = ell / 3.0
    P = np.empty((4, p))
    for j in range(p):
        a0 = Sh[j] - S0[j]
        a3 = Sh[j] - S1[j]
        P[0, j] = a0
        P[1, j] = a0 - c * dS0[j]
        P[2, j] = a3 + c * dS1[j]
        P[3, j] = a3
    for k in range(7):
        eb[k] = 0.0
    for a in range(4):
        for b in range(4):
            g = 0.0
            for j in range(p):
                g += P[a, j] * P[b, j]
            r = 4 * a + b
            for k in range(7):
                eb[k] += g * G2B[r, k]
    a = bt * ell
    integ = 0.0
    for gq in range(GLX.shape[0]):
        val = 0.0
        for k in range(7):
            val += BGL[gq, k] * eb[k]
        integ += GLW[gq] * np.exp(-a * (1.0 - GLX[gq])) * val
    eta1 = np.exp(-a) * eta0 - rt * ell * integ
    etad1 = -bt * eta1 - rt * eb[6]
    o0, o1, o2, o3 = eta0, eta0 + c * etad0, eta1 - c * etad1, eta1
    for k in range(7):
        bern[k] = eb[k] - (o0 * ELEV[0, k] + o1 * ELEV[1, k] + o2 * ELEV[2, k] + o3 * ELEV[3, k])
    return eta1, etad1


@njit(cache=True)
def _horner(pw, x):  # type: ignore[no-untyped-def]
    f = 0.0
    d = 0.0
    for j in range(6, -1, -1):
        d = d * x + f
        f = f * x + pw[j]
    return f, d


@njit(cache=True)
def _polish(pw, lo, hi, flo, fhi, tol):  # type: ignore[no-untyped-def]
    x = lo - flo * (hi - lo) / (fhi - flo)
    for _ in range(200):
        f, d = _horner(pw, x)
        if f < 0.0:
            lo = x
        else:
            hi = x
        xn = x - f / d if d > 0.0 else lo - 1.0
        if not (lo < xn < hi):
            xn = 0.5 * (lo + hi)
        if abs(xn - x) <= 0.5 * tol or hi - lo <= tol:
            return xn
        x = xn
    return x


@njit(cache=True)
def _recursive_root(bern, pw, tol):  # type: ignore[no-untyped-def]
    """The recursive Bernstein search of ``event_triggered._earliest_root`` (explicit stack)."""
    cap = 256
    stk = np.empty((cap, 7))
    slo = np.empty(cap)
    shi = np.empty(cap)
    n = 1
    stk[0, :] = bern
    slo[0] = 0.0
    shi[0] = 1.0
    w = np.empty(7)
    while n > 0:
        n -= 1
        b = stk[n].copy()
        lo = slo[n]
        hi = shi[n]
        mx = b[0]
        for k in range(1, 7):
            if b[k] > mx:
                mx = b[k]
        if mx < 0.0:
            continue
        if b[0] >= 0.0:
            return lo
        if b[6] > 0.0:
            changes = 0
            prev = False
            for k in range(7):
                cur = b[k] >= 0.0
                if cur != prev:
                    changes += 1
                    prev = cur
            if changes == 1:
                flo, _ = _horner(pw, lo)
                fhi, _ = _horner(pw, hi)
                if flo < 0.0 < fhi:
                    return _polish(pw, lo, hi, flo, fhi, tol)
        if hi - lo <= tol or n + 2 > cap:
            return lo
        # de Casteljau split at the midpoint: right half pushed first (left examined first)
        left = np.empty(7)
        right = np.empty(7)
        for k in range(7):
            w[k] = b[k]
        left[0] = w[0]
        right[6] = w[6]
        for r in range(1, 7):
            for k in range(7 - r):
                w[k] = 0.5 * (w[k] + w[k + 1])
            left[r] = w[0]
            right[6 - r] = w[6 - r]
        mid = 0.5 * (lo + hi)
        stk[n, :] = right
        slo[n] = mid
        shi[n] = hi
        n += 1
        stk[n, :] = left
        slo[n] = lo
        shi[n] = mid
        n += 1
    return -1.0


@njit(cache=True)
def _root(bern, tol, SUB, B2P):  # type: ignore[no-untyped-def]
    """Earliest root in [0, 1] (or -1): 16 sub-intervals, Newton in a bracket, recursive fallback."""
    mx = bern[0]
    for k in range(1, 7):
        if bern[k] > mx:
            mx = bern[k]
    if mx < 0.0:
        return -1.0
    nsub = SUB.shape[1] // 7
    pw = np.empty(7)
    for m in range(7):
        s = 0.0
        for k in range(7):
            s += bern[k] * B2P[k, m]
        pw[m] = s
    b = np.empty(7)
    for j in range(nsub):
        bmax = -np.inf
        for k in range(7):
            s = 0.0
            for r in range(7):
                s += bern[r] * SUB[r, 7 * j + k]
            b[k] = s
            if s > bmax:
                bmax = s
        if bmax < 0.0:
            continue
        lo = j / nsub
        hi = lo + 1.0 / nsub
        if b[0] >= 0.0:
            return lo
        if b[6] > 0.0:
            changes = 0
            for k in range(6):
                if (b[k] >= 0.0) != (b[k + 1] >= 0.0):
                    changes += 1
            if changes == 1:
                flo, _ = _horner(pw, lo)
                fhi, _ = _horner(pw, hi)
                if flo < 0.0 < fhi:
                    return _polish(pw, lo, hi, flo, fhi, tol)
        return _recursive_root(bern, pw, tol)
    return -1.0


# ---------------------------------------------------------------------------------------------
# the kernel
# ---------------------------------------------------------------------------------------------


@njit(cache=True)
def run_networks(  # type: ignore[no-untyped-def]  # noqa: C901, PLR0912, PLR0915
    N, W_init, bn, beta, rate, eta_init, h_scale, max_events,
    Mt, BKT, HT, has_phi, kd, idx,
    seg_off, seg_t, ip, ix_off, ix, dat, tip, tix_off, tix,
    T, dt, xtol, grid,
    VINV, G2B, ELEV, GLX, GLW, BGL, SUB, B2P,
    out_x, out_S, out_h,
    ev_t, ev_i, ev_c, ev_g, ev_h, ev_b, stop_t, stop_b, counts,
):
    """Simulate every network of the batch, one after the other.

    Returns ``(status, info)``: 0 ok; 1 event buffer full; 2 network ``info`` exceeded
    ``max_events``; 3 network ``info`` became non-finite.  ``counts`` = [events, stops,
    steps, ...] filled on return.
    """
    NB, d = W_init.shape
    p = d // 2
    Bn = NB // N
    n_grid = grid.shape[0]
    cap = ev_t.shape[0]
    ne = 0
    ns = 0
    n_steps = 0
    W0 = np.empty((NB, d))
    F0 = np.empty((NB, d))
    W1 = W_init.copy()
    F1 = np.empty((NB, d))
    Fc = np.empty((NB, d))
    Cin = np.empty((NB, p))
    Sh = np.empty((NB, p))
    S0s = np.empty((NB, p))
    dS0s = np.empty((NB, p))
    S1 = np.empty((NB, p))
    dS1 = np.empty((NB, p))
    eta1 = np.empty(NB)
    etad1 = np.empty(NB)
    eta_s0 = np.empty(NB)
    ebern = np.empty((NB, 7))
    pend = np.empty(NB)
    seg_ws = np.zeros(NB)
    seg_wl = np.zeros(NB)
    seg_s = np.zeros(NB)
    seg_l = np.zeros(NB)
    fill_w = np.zeros(NB, np.int64)
    fill_h = np.zeros(NB, np.int64)
    Xq = np.empty((NB, d))
    dXq = np.empty((NB, d))
    mark_aff = np.zeros(NB, np.bool_)
    mark_need = np.zeros(NB, np.bool_)
    aff = np.empty(NB, np.int64)
    need = np.empty(NB, np.int64)
    fired = np.empty(NB, np.int64)
    tmp = np.empty(d)
    k2 = np.empty(d)
    k3 = np.empty(d)
    k4 = np.empty(d)
    bern = np.empty(7)
    e = np.empty(p)
    S0a = np.empty(p)
    dS0a = np.empty(p)

    for b in range(Bn):
        base = b * N
        g0 = seg_off[b]
        g_end = seg_off[b + 1]
        g = g0
        n_ev_b = 0

        # S_i = -sum_j L_ij xhat_j over the CSR row of the current graph segment
        # (indices local to the network)
        t = 0.0
        for i in range(N):
            a = base + i
            for q in range(p):
                s = 0.0
                for r in range(ix_off[g] + ip[g, i], ix_off[g] + ip[g, i + 1]):
                    s -= dat[r] * W1[base + ix[r], p + q]
                Sh[a, q] = s
                S1[a, q] = s
        for i in range(N):
            a = base + i
            for q in range(p):
                s = 0.0
                for r in range(p):
                    s += Sh[a, r] * BKT[r, q]
                Cin[a, q] = s
            _rhs(W1[a], Cin[a], Mt, HT, has_phi, kd, idx, F1[a])
        for i in range(N):
            a = base + i
            for q in range(p):
                s = 0.0
                for r in range(ix_off[g] + ip[g, i], ix_off[g] + ip[g, i + 1]):
                    s -= dat[r] * F1[base + ix[r], p + q]
                dS1[a, q] = s
            eta1[a] = eta_init[a]
            etad1[a] = -beta[a] * eta1[a]
            sq = 0.0
            for q in range(p):
                sq += Sh[a, q] * Sh[a, q]
            if ne >= cap:
                return 1, b
            ev_t[ne] = 0.0
            ev_i[ne] = i
            ev_c[ne] = 0
            ev_g[ne] = bn[a] * (sq - eta1[a])
            ev_h[ne] = eta1[a] * h_scale[a]
            ev_b[ne] = b
            ne += 1
            n_ev_b += 1
        while True:
            stop = T
            if g + 1 < g_end:
                stop = min(stop, seg_t[g + 1])
            remaining = stop - t
            to_stop = remaining <= dt * (1 + 1e-12)
            hs = remaining if to_stop else dt
            te = stop if to_stop else t + hs
            n_steps += 1
            for i in range(N):
                a = base + i
                W0[a, :] = W1[a]
                F0[a, :] = F1[a]
                _rk4(W0[a], F0[a], Cin[a], hs, Mt, HT, has_phi, kd, idx, W1[a], F1[a], Fc[a], tmp, k2, k3, k4)
                seg_ws[a] = t
                seg_wl[a] = hs
            for i in range(N):
                a = base + i
                for q in range(p):
                    S0s[a, q] = S1[a, q]
                    dS0s[a, q] = dS1[a, q]
                    s = 0.0
                    s2 = 0.0
                    for r in range(ix_off[g] + ip[g, i], ix_off[g] + ip[g, i + 1]):
                        s -= dat[r] * W1[base + ix[r], p + q]
                        s2 -= dat[r] * F1[base + ix[r], p + q]
                    S1[a, q] = s
                    dS1[a, q] = s2
            for i in range(N):
                a = base + i
                eta_s0[a] = eta1[a]
                e1, ed1 = _trigger_poly(
                    Sh[a], S0s[a], dS0s[a], S1[a], dS1[a], hs, eta1[a], etad1[a], beta[a], rate[a],
                    G2B, ELEV, GLX, GLW, BGL, ebern[a], bern,
                )
                for k in range(7):
                    if not np.isfinite(bern[k]):
                        return 3, b
                eta1[a] = e1
                etad1[a] = ed1
                seg_s[a] = t
                seg_l[a] = hs
                r0 = _root(bern, xtol / hs if hs > 0 else 1.0, SUB, B2P)
                pend[a] = t + r0 * hs if r0 >= 0.0 else np.inf
            # ---- events inside the step, in time order
            while True:
                pmin = np.inf
                for i in range(N):
                    if pend[base + i] < pmin:
                        pmin = pend[base + i]
                if pmin == np.inf:
                    break
                tev = min(pmin, te)
                nf = 0
                for i in range(N):
                    if pend[base + i] <= pmin + xtol:
                        fired[nf] = base + i
                        nf += 1
                # affected: fired agents and their out-neighbours
                na = 0
                for f in range(nf):
                    a = fired[f]
                    if not mark_aff[a]:
                        mark_aff[a] = True
                        aff[na] = a
                        na += 1
                    il = a - base
                    for r in range(tix_off[g] + tip[g, il], tix_off[g] + tip[g, il + 1]):
                        j = base + tix[r]
                        if not mark_aff[j]:
                            mark_aff[j] = True
                            aff[na] = j
                            na += 1
                # output up to the event from the old segments
                for f in range(nf):
                    a = fired[f]
                    while fill_w[a] < n_grid and grid[fill_w[a]] < tev:
                        k = fill_w[a]
                        ell = seg_wl[a]
                        th = (grid[k] - seg_ws[a]) / ell if ell > 0 else 0.0
                        t2 = th * th
                        t3 = t2 * th
                        h00, h10, h01, h11 = 2 * t3 - 3 * t2 + 1, ell * (t3 - 2 * t2 + th), 3 * t2 - 2 * t3, ell * (t3 - t2)
                        for j in range(d):
                            out_x[k, a, j] = h00 * W0[a, j] + h10 * F0[a, j] + h01 * W1[a, j] + h11 * F1[a, j]
                        for j in range(p):
                            out_S[k, a, j] = Sh[a, j]
                        fill_w[a] += 1
                for m in range(na):
                    a = aff[m]
                    while fill_h[a] < n_grid and grid[fill_h[a]] < tev:
                        k = fill_h[a]
                        out_h[k, a] = _eta_at(a, grid[k], seg_s, seg_l, beta, rate, eta_s0, ebern, GLX, GLW) * h_scale[a]
                        fill_h[a] += 1
                # states at the event (quartic) of every agent whose xhat enters an affected S
                nn = 0
                for m in range(na):
                    a = aff[m]
                    il = a - base
                    for r in range(ix_off[g] + ip[g, il], ix_off[g] + ip[g, il + 1]):
                        j = base + ix[r]
                        if not mark_need[j]:
                            mark_need[j] = True
                            need[nn] = j
                            nn += 1
                for f in range(nf):
                    a = fired[f]
                    if not mark_need[a]:
                        mark_need[a] = True
                        need[nn] = a
                        nn += 1
                for m in range(nn):
                    a = need[m]
                    ell = seg_wl[a]
                    th = (tev - seg_ws[a]) / ell if ell > 0 else 0.0
                    _quartic(W0[a], F0[a], W1[a], F1[a], Fc[a], ell, th, VINV, Xq[a], dXq[a])
                # eta of the affected agents at the event (before anything changes)
                eta_aff = np.empty(na)
                for m in range(na):
                    eta_aff[m] = _eta_at(aff[m], tev, seg_s, seg_l, beta, rate, eta_s0, ebern, GLX, GLW)
                # the fired agents sample s_i and reset; their new state segments
                for f in range(nf):
                    a = fired[f]
                    il = a - base
                    sq = 0.0
                    for q in range(p):
                        s = 0.0
                        for r in range(ix_off[g] + ip[g, il], ix_off[g] + ip[g, il + 1]):
                            s -= dat[r] * Xq[base + ix[r], p + q]
                        S0a[q] = s
                        ee = Sh[a, q] - s
                        sq += ee * ee
                    ea = 0.0
                    for m in range(na):
                        if aff[m] == a:
                            ea = eta_aff[m]
                    if ne >= cap:
                        return 1, b
                    ev_t[ne] = tev
                    ev_i[ne] = il
                    ev_c[ne] = 1
                    ev_g[ne] = bn[a] * (sq - ea)
                    ev_h[ne] = ea * h_scale[a]
                    ev_b[ne] = b
                    ne += 1
                    n_ev_b += 1
                    if n_ev_b > max_events[b]:
                        return 2, b
                    for q in range(p):
                        Sh[a, q] = S0a[q]
                # (the inputs change only after every fired agent has sampled: simultaneous events)
                for f in range(nf):
                    a = fired[f]
                    for q in range(p):
                        s = 0.0
                        for r in range(p):
                            s += Sh[a, r] * BKT[r, q]
                        Cin[a, q] = s
                    W0[a, :] = Xq[a]
                    _rhs(W0[a], Cin[a], Mt, HT, has_phi, kd, idx, F0[a])
                    hF = te - tev
                    _rk4(W0[a], F0[a], Cin[a], hF, Mt, HT, has_phi, kd, idx, W1[a], F1[a], Fc[a], tmp, k2, k3, k4)
                    seg_ws[a] = tev
                    seg_wl[a] = hF
                    dXq[a, :] = F0[a]
                # new trigger segments of the affected agents
                for m in range(na):
                    a = aff[m]
                    il = a - base
                    sq = 0.0
                    for q in range(p):
                        s0 = 0.0
                        sd = 0.0
                        s1 = 0.0
                        s1d = 0.0
                        for r in range(ix_off[g] + ip[g, il], ix_off[g] + ip[g, il + 1]):
                            j = base + ix[r]
                            cf = dat[r]
                            s0 -= cf * Xq[j, p + q]
                            sd -= cf * dXq[j, p + q]
                            s1 -= cf * W1[j, p + q]
                            s1d -= cf * F1[j, p + q]
                        S0a[q] = s0
                        dS0a[q] = sd
                        S1[a, q] = s1
                        dS1[a, q] = s1d
                        e[q] = Sh[a, q] - s0
                    is_fired = False
                    for f in range(nf):
                        if fired[f] == a:
                            is_fired = True
                    if is_fired:
                        for q in range(p):
                            e[q] = 0.0  # e_i = 0 right after agent i's reset
                    for q in range(p):
                        sq += e[q] * e[q]
                    ea = eta_aff[m]
                    eda = -beta[a] * ea - rate[a] * sq
                    la = te - tev
                    e1, ed1 = _trigger_poly(
                        Sh[a], S0a, dS0a, S1[a], dS1[a], la, ea, eda, beta[a], rate[a],
                        G2B, ELEV, GLX, GLW, BGL, ebern[a], bern,
                    )
                    eta_s0[a] = ea
                    eta1[a] = e1
                    etad1[a] = ed1
                    seg_s[a] = tev
                    seg_l[a] = la
                    r0 = _root(bern, xtol / la if la > 0 else 1.0, SUB, B2P)
                    pend[a] = tev + r0 * la if r0 >= 0.0 else np.inf
                for m in range(na):
                    mark_aff[aff[m]] = False
                for m in range(nn):
                    mark_need[need[m]] = False
            # ---- end of the step
            for i in range(N):
                a = base + i
                while fill_w[a] < n_grid and grid[fill_w[a]] < te:
                    k = fill_w[a]
                    ell = seg_wl[a]
                    th = (grid[k] - seg_ws[a]) / ell if ell > 0 else 0.0
                    t2 = th * th
                    t3 = t2 * th
                    h00, h10, h01, h11 = 2 * t3 - 3 * t2 + 1, ell * (t3 - 2 * t2 + th), 3 * t2 - 2 * t3, ell * (t3 - t2)
                    for j in range(d):
                        out_x[k, a, j] = h00 * W0[a, j] + h10 * F0[a, j] + h01 * W1[a, j] + h11 * F1[a, j]
                    for j in range(p):
                        out_S[k, a, j] = Sh[a, j]
                    fill_w[a] += 1
                while fill_h[a] < n_grid and grid[fill_h[a]] < te:
                    k = fill_h[a]
                    out_h[k, a] = _eta_at(a, grid[k], seg_s, seg_l, beta, rate, eta_s0, ebern, GLX, GLW) * h_scale[a]
                    fill_h[a] += 1
            t = te
            if t == stop:
                stop_t[ns] = t
                stop_b[ns] = b
                ns += 1
                if t >= T:
                    break
                g += 1  # a link switch: the next graph segment
                for i in range(N):
                    a = base + i
                    for q in range(p):
                        s = 0.0
                        for r in range(ix_off[g] + ip[g, i], ix_off[g] + ip[g, i + 1]):
                            s -= dat[r] * W1[base + ix[r], p + q]
                        S1[a, q] = s
                for i in range(N):
                    a = base + i
                    sq = 0.0
                    for q in range(p):
                        ee = Sh[a, q] - S1[a, q]
                        sq += ee * ee
                    gn = bn[a] * (sq - eta1[a])
                    if gn >= 0.0:
                        if ne >= cap:
                            return 1, b
                        ev_t[ne] = t
                        ev_i[ne] = i
                        ev_c[ne] = 2
                        ev_g[ne] = gn
                        ev_h[ne] = eta1[a] * h_scale[a]
                        ev_b[ne] = b
                        ne += 1
                        n_ev_b += 1
                        if n_ev_b > max_events[b]:
                            return 2, b
                        for q in range(p):
                            Sh[a, q] = S1[a, q]
                        for q in range(p):
                            s = 0.0
                            for r in range(p):
                                s += Sh[a, r] * BKT[r, q]
                            Cin[a, q] = s
                        _rhs(W1[a], Cin[a], Mt, HT, has_phi, kd, idx, F1[a])
                for i in range(N):
                    a = base + i
                    sq = 0.0
                    for q in range(p):
                        s2 = 0.0
                        for r in range(ix_off[g] + ip[g, i], ix_off[g] + ip[g, i + 1]):
                            s2 -= dat[r] * F1[base + ix[r], p + q]
                        dS1[a, q] = s2
                        ee = Sh[a, q] - S1[a, q]
                        sq += ee * ee
                    etad1[a] = -beta[a] * eta1[a] - rate[a] * sq
        # final grid point(s)
        for k in range(n_grid):
            if grid[k] >= T:
                for i in range(N):
                    a = base + i
                    for j in range(d):
                        out_x[k, a, j] = W1[a, j]
                    for j in range(p):
                        out_S[k, a, j] = Sh[a, j]
                    out_h[k, a] = eta1[a] * h_scale[a]
    counts[0] = ne
    counts[1] = ns
    counts[2] = n_steps
    return 0, -1


@njit(cache=True)
def _eta_at(a, t_at, seg_s, seg_l, beta, rate, eta_s0, ebern, GLX, GLW):  # type: ignore[no-untyped-def]
    """``eta`` at ``t_at`` inside agent ``a``'s trigger segment (exact variation of constants)."""
    ell = seg_l[a]
    u = (t_at - seg_s[a]) / ell if ell > 0 else 0.0
    lp = u * ell
    aa = beta[a] * lp
    integ = 0.0
    for gq in range(GLX.shape[0]):
        x = u * GLX[gq]
        # Bernstein basis of degree 6 at x
        val = 0.0
        om = 1.0 - x
        for k in range(7):
            cb = 1.0
            for r in range(k):
                cb = cb * (6 - r) / (r + 1)
            val += cb * x**k * om ** (6 - k) * ebern[a, k]
        integ += GLW[gq] * np.exp(-aa * (1.0 - GLX[gq])) * val
    return np.exp(-aa) * eta_s0[a] - rate[a] * lp * integ
