"""Compiled (numba) time loop of the networked Monte Carlo (:func:`consensus_verify.sim.networked.simulate_network`).

The same recursion as the numpy loop of ``networked._run_block`` (Fan et al., eq. (3)
sampled exactly: ``x(k+1) = A_d x + B_T h + B_0(tau') s (a - h) + w``, ``h(k+1) = h + s (a - h)``)
for a chunk of samples, with the events and the Gaussian increments drawn
beforehand by numpy's generators (the same streams, in the same order, as the
numpy loop).  The numpy loop makes ~15 array calls per sample, each a pass
over ``(states, agents, runs)``; the compiled loop makes one pass, so the run is
limited by the random-number generation (measured in bench_monte_carlo.py).
The tests compare the two paths.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def run_chunk(  # type: ignore[no-untyped-def]  # noqa: PLR0913
    S, S2, reg, reg_ptr, k0, ksteps, coupling, K, AB, tabT, lev, received, independent,
    F, w, has_noise, thr, last_above, save_slot, sp_store, store_spread, MX, U,
):
    """Advance the state ``S = [x; h]`` (``(n + p, N, R)``) over ``ksteps`` samples from ``k0``.

    ``reg`` (``(m - 1, p, N, R)``, a circular buffer at ``reg_ptr``) holds the packets
    in flight for delay case ``m >= 2``; ``lev``/``received`` are the drawn events
    (``(k, R)`` common, ``(k, N, R)`` independent), ``w`` the standard normals
    ``(k, rank, N * R)`` (``F w`` is the increment).  Returns the new ``reg_ptr`` and
    whichever of ``S``/``S2`` holds the state.
    """
    nS, N, R = S.shape
    p = K.shape[0]
    n = nS - p
    m1 = reg.shape[0]
    rank = F.shape[1]
    cur = S
    nxt = S2
    dlt = np.empty(R)
    recf = np.empty(R)
    b0 = np.empty((n, p, R))
    hi = np.empty(R)
    lo = np.empty(R)
    # every inner loop runs over the runs (contiguous): the compiler vectorises it
    for kk in range(ksteps):
        k = k0 + kk
        # u(k) = K sum_j M_ij x_j(k)
        for c in range(n):
            for i in range(N):
                row = MX[c, i]
                row[:] = 0.0
                for j in range(N):
                    cf = coupling[i, j]
                    if cf != 0.0:
                        src = cur[c, j]
                        for r in range(R):
                            row[r] += cf * src[r]
        for q in range(p):
            for i in range(N):
                row = U[q, i]
                row[:] = 0.0
                for c in range(n):
                    cf = K[q, c]
                    src = MX[c, i]
                    for r in range(R):
                        row[r] += cf * src[r]
        if not independent:
            for c in range(n):
                for q in range(p):
                    for r in range(R):
                        b0[c, q, r] = tabT[c, q, lev[kk, 0, r]]
            for r in range(R):
                recf[r] = 1.0 if received[kk, 0, r] else 0.0
        for i in range(N):
            if independent:
                for c in range(n):
                    for q in range(p):
                        for r in range(R):
                            b0[c, q, r] = tabT[c, q, lev[kk, i, r]]
                for r in range(R):
                    recf[r] = 1.0 if received[kk, i, r] else 0.0
            for c in range(n):
                row = nxt[c, i]
                row[:] = 0.0
                for c2 in range(nS):
                    cf = AB[c, c2]
                    if cf != 0.0:
                        src = cur[c2, i]
                        for r in range(R):
                            row[r] += cf * src[r]
            for q in range(p):
                arr = U[q, i] if m1 == 0 else reg[reg_ptr, q, i]
                hrow = cur[n + q, i]
                out = nxt[n + q, i]
                for r in range(R):
                    dlt[r] = (arr[r] - hrow[r]) * recf[r]
                for r in range(R):
                    out[r] = hrow[r] + dlt[r]
                for c in range(n):
                    row = nxt[c, i]
                    for r in range(R):
                        row[r] += b0[c, q, r] * dlt[r]
            if has_noise:
                for c in range(n):
                    row = nxt[c, i]
                    for kq in range(rank):
                        cf = F[c, kq]
                        wr = w[kk, kq, i * R : (i + 1) * R]
                        for r in range(R):
                            row[r] += cf * wr[r]
        if m1 > 0:
            for q in range(p):
                for i in range(N):
                    reg[reg_ptr, q, i, :] = U[q, i]
            reg_ptr = (reg_ptr + 1) % m1
        # spread per coordinate: max_i x - min_i x; the settling bookkeeping
        slot = save_slot[k + 1]
        for c in range(n):
            hi[:] = nxt[c, 0]
            lo[:] = nxt[c, 0]
            for i in range(1, N):
                src = nxt[c, i]
                for r in range(R):
                    v = src[r]
                    hi[r] = max(hi[r], v)
                    lo[r] = min(lo[r], v)
            for r in range(R):
                sp = hi[r] - lo[r]
                if sp > thr[c, r]:
                    last_above[c, r] = k + 1
                if store_spread and slot >= 0:
                    sp_store[slot, c, r] = sp
        tmp = cur
        cur = nxt
        nxt = tmp
    return reg_ptr, cur
