"""Tests written for classes of holes of issue 9 that no existing test closed.

Each test here is named in ``tests/mutants_classes.toml`` as the test that fails on a realistic
edit of its class (``python tests/mutants_classes.py`` checks that it does).

* Class 6, "the event-triggered simulator ignoring pi": the recorded trigger function
  ``g = ||Bhat|| ||e||^2 - pi h`` was only ever checked with ``pi = 1`` (where ``pi h = h``),
  or by properties whose few examples need not draw ``pi != 1``.
* Class 7, "a register bug for delay case m = 3": the fixed-delay (exact) tests stopped at
  delay case 2, where the delay line holds one packet; only a slow property reached m = 3.
"""

from __future__ import annotations

import numpy as np
import pytest
from auv_example import A_AUV, A_STAR, B_AUV, C_AUV, K_AUV, LOB_AUV, MU_AUV

from consensus_verify.sim.event_triggered import CAUSES, EventTriggeredNetwork, simulate
from consensus_verify.triggering import DynamicTrigger, bhat_norm_from_gain

BHAT = bhat_norm_from_gain(K_AUV, MU_AUV)


def _auv_initial() -> tuple[np.ndarray, np.ndarray]:
    """Positions U(-3, 3), velocities U(-0.5, 0.5) (seed 1882); observers start at [y(0); 0]."""
    rng = np.random.default_rng(1882)
    x0 = np.hstack([rng.uniform(-3, 3, (6, 3)), rng.uniform(-0.5, 0.5, (6, 3))])
    return x0, np.hstack([x0[:, :3], np.zeros((6, 3))])


@pytest.mark.parametrize("pi", [0.5, 2.0])
def test_recorded_trigger_function_uses_pi(pi: float) -> None:
    """Between events the rule keeps ``0 <= ||Bhat|| ||e_i||^2 <= pi_i h_i``, so the recorded
    ``g_i / (pi_i h_i)`` lies in ``[-1, 0]``; it comes close to 0 before an event and close to
    -1 after a reset (``e_i = 0``), so both ends of the interval are reached.

    A recorder that subtracts ``h`` instead of ``pi h`` shifts the ratio by ``1 - 1/pi``: above 0
    for ``pi = 2`` (the ratio spans ``[-0.5, 0.5]``), below -1 for ``pi = 0.5`` (``[-3, -1]``);
    with ``pi = 1`` the two are identical, which is why ``pi != 1`` is used here."""
    x0, xh0 = _auv_initial()
    net = EventTriggeredNetwork(A_AUV, B_AUV, C_AUV, K_AUV, LOB_AUV, A_STAR)  # linear: no drag
    rule = DynamicTrigger(BHAT, pi=pi, beta=2.0, nu=0.5, h0=0.2)  # beta > (1 - nu) pi for both
    res = simulate(net, rule, x0, xh0, 1.0, n_eval=2001)
    assert int(np.sum(res.event_cause == CAUSES.index("trigger"))) >= 20  # events do happen
    ratio = res.g / (pi * res.h)
    # 1e-12: round-off of ||Bhat|| ||e||^2 - pi h relative to pi h (both O(1) here; the module
    # docstring of test_sim_event_triggered measures |g| / (pi h) <= 3e-9 only AT events, and
    # the grid never lands on one); a recorder without pi misses these ends by 1/2 or 1
    assert ratio.max() <= 1e-12 and ratio.min() >= -1.0 - 1e-12
    # not vacuous: the recorded ratio reaches within 0.2 of both ends (0.5 ms grid, events every
    # few ms per agent: the grid lands shortly before events and shortly after resets)
    assert ratio.max() > -0.2 and ratio.min() < -0.8


@pytest.mark.parametrize("tau", [0.25, 0.3, 0.37])
def test_loss_free_delay_cases_3_and_4_match_the_exact_recursion(tau: float) -> None:
    """Class 7, "a register bug for delay case m = 3": with a fixed delay in (2T, 3T] (m = 3) or
    (3T, 4T] (m = 4) two or three packets are in flight, and the network simulator's delay line
    must deliver ``u(k - (m - 1))``.  The loss-free tests of delay cases 1 and 2 cannot see the
    order of the register (one packet in flight: its newest is its oldest); the property test of
    all cases finds it only after many examples.  The reference is the exact piecewise recursion
    of tests/test_sim_networked_lossfree.py (matrix exponentials, independent of the simulator)."""
    from test_sim_networked_lossfree import ADJ, STEPS, TOL, X0, A, B, K, T, _reference

    from consensus_verify.sim.networked import simulate_network

    m = int(np.ceil(tau / T - 1e-12))
    assert m in (3, 4)  # the cases this test is about
    res = simulate_network(
        A, B, K, ADJ, X0, T=T, tau_range=(tau, tau), eta=1.0, steps=STEPS, store="all"
    )
    ref = _reference(tau, STEPS)
    assert res.x is not None
    # TOL = 1e-11: round-off of the two exact recursions over 60 samples (see that module)
    assert np.abs(res.x[0] - ref).max() <= TOL
    # not vacuous: a delay line one sample shorter gives a visibly different trajectory
    assert np.abs(_reference(tau - T, STEPS) - ref).max() > 1e-3
