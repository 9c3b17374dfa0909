"""The compiled Monte Carlo loop of simulate_network (kernel="numba") against the numpy loop.

Both draw the same events and Gaussian increments from the same streams in the same
order (Fan et al., eq. (3), sampled exactly), so the runs agree up to round-off:
1e-12 on states of order 1 after 300 samples (observed ~1e-14).
"""

from __future__ import annotations

import numpy as np
import pytest

from consensus_verify.sim.networked import simulate_network

A = np.array([[0.0, 1.0, 0.0], [0.0, -0.2, 1.0], [0.0, 0.0, -1.0]])
B = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 0.5]])
K = np.array([[0.05, 0.02, 0.01], [0.03, 0.04, 0.02]])
G = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
ADJ = np.array([[0, 1, 0, 1, 0], [1, 0, 1, 0, 0], [0, 1, 0, 0, 1], [0, 0, 1, 0, 1], [1, 0, 0, 1, 0]], dtype=float)
X0 = np.arange(15, dtype=float).reshape(5, 3) / 7.0 - 1.0
T = 0.01
#: round-off of two summation orders over 300 samples
TOL = 1e-12


@pytest.mark.parametrize("events", ["common", "independent"])
@pytest.mark.parametrize("tau_range", [(0.0, T), (T, 2 * T), (0.004, 0.004), (0.0, 3 * T)])
@pytest.mark.parametrize("eta", [0.8, 1.0])
def test_compiled_loop_matches_the_numpy_loop(events: str, tau_range: tuple[float, float] | float, eta: float) -> None:
    if tau_range == (0.0, 3 * T):  # spans three cases: refused by both
        with pytest.raises(ValueError, match="spans"):
            simulate_network(A, B, K, ADJ, X0, T=T, tau_range=tau_range, eta=eta, steps=5, kernel="numba")
        return
    kw = dict(T=T, tau_range=tau_range, eta=eta, G=G, noise_intensity=1e-3, events=events, store="spread",
              steps=300, runs=7, seed=3, block=3, keep_events=True, decimate=7)
    a = simulate_network(A, B, K, ADJ, X0, kernel="numpy", **kw)  # type: ignore[arg-type]
    b = simulate_network(A, B, K, ADJ, X0, kernel="numba", **kw)  # type: ignore[arg-type]
    assert a.events is not None and b.events is not None
    assert np.array_equal(a.events.tau, b.events.tau) and np.array_equal(a.events.received, b.events.received)
    assert np.abs(a.final - b.final).max() <= TOL
    assert np.abs(a.held - b.held).max() <= TOL
    assert a.spread is not None and b.spread is not None
    assert np.abs(a.spread - b.spread).max() <= TOL
    assert np.array_equal(a.settling_time, b.settling_time)
    # the noise matters (not a no-op), so the streams really were consumed alike
    quiet = simulate_network(A, B, K, ADJ, X0, kernel="numba", **{**kw, "noise_intensity": None})  # type: ignore[arg-type]
    assert np.abs(quiet.final - b.final).max() > 1e3 * TOL


def test_the_compiled_loop_refuses_what_it_does_not_do() -> None:
    kw = dict(T=T, tau_range=(0.0, T), eta=0.9, steps=5)
    with pytest.raises(ValueError, match="kernel='numba' needs"):
        simulate_network(A, B, K, ADJ, X0, store="all", kernel="numba", **kw)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="kernel='numba' needs"):
        simulate_network(A, B, K, ADJ, X0, delay_levels=None, kernel="numba", **kw)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="kernel must be"):
        simulate_network(A, B, K, ADJ, X0, kernel="fortran", **kw)  # type: ignore[arg-type]
    # "auto" falls back to the numpy loop there
    res = simulate_network(A, B, K, ADJ, X0, store="all", **kw)  # type: ignore[arg-type]
    assert res.x is not None
