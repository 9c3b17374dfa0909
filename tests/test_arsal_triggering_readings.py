"""The readings of Arsal et al. (2024), rule (16): the mixed and relative static rules and their simulator.

``triggering.MixedTrigger`` (threshold ``sigma_i zeta_i ||s_i||^2 + pi_i h_i``) and
``triggering.RelativeStaticTrigger`` (the mixed rule with ``h_i`` excluded) are simulated by
``reproductions/arsal2024/_readings.py``; these tests check the rules against their
definitions, the simulator against the library's exact simulator on the sigma-free reading,
and that the checks fail just past their boundaries.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from consensus_verify.graphs import laplacian, left_null_vector
from consensus_verify.nonlinear import CubicDrag
from consensus_verify.plants import auv_double_integrator
from consensus_verify.runner import import_paper_module
from consensus_verify.sim.event_triggered import EventTriggeredNetwork, simulate
from consensus_verify.triggering import (
    DynamicTrigger,
    MixedTrigger,
    RelativeStaticTrigger,
    StaticTrigger,
    bhat_norm_from_gain,
)

pytestmark = [pytest.mark.paper("arsal2024")]

READINGS = import_paper_module(Path(__file__).resolve().parents[1] / "reproductions" / "arsal2024", "_readings")

A, B, C, H = auv_double_integrator(3)
ADJ = np.array(
    [[0, 0, 0, 0, 0, 1], [1, 0, 1, 0, 0, 1], [0, 0, 0, 1, 0, 0], [0, 0, 0, 0, 1, 1], [0, 1, 0, 1, 0, 0], [1, 1, 0, 1, 1, 0]],
    dtype=float,
)  # a test graph (strongly connected, 13 links)
ZETA = np.asarray(left_null_vector(laplacian(ADJ), normalization="l2"))
LOB = np.vstack([0.9631 * np.eye(3), 1.3280 * np.eye(3)])  # test gains of the paper's size
K = np.hstack([0.21 * np.eye(3), 0.491 * np.eye(3)])
MU = 0.0869
BHAT = bhat_norm_from_gain(K, MU)


def _fast_drag(X: np.ndarray) -> np.ndarray:
    return -0.15 * X[:, 3:6] ** 3


def _initial(seed: int = 3) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    x0 = np.hstack([rng.uniform(-2, 2, (6, 3)), rng.uniform(-0.3, 0.3, (6, 3))])
    return x0, np.hstack([x0[:, :3], np.zeros((6, 3))])


def test_mixed_rule_is_its_definition_and_reduces_to_dynamic_at_sigma_zero() -> None:
    """MixedTrigger: g = ||Bhat|| ||e||^2 - sigma zeta ||s||^2 - pi h, h' = -beta h - nu (||Bhat|| ||e||^2 - sigma zeta ||s||^2)."""
    rng = np.random.default_rng(0)
    e2, s2, h = rng.uniform(0, 1, 6), rng.uniform(0, 1, 6), rng.uniform(0.1, 1, 6)
    m = MixedTrigger(BHAT, 0.4, ZETA, 1.0, 0.6, 0.5, 1.0)
    np.testing.assert_allclose(m.trigger_function(e2, s2, h), BHAT * e2 - 0.4 * ZETA * s2 - h, rtol=1e-14)
    np.testing.assert_allclose(m.h_rate(e2, s2, h), -0.6 * h - 0.5 * (BHAT * e2 - 0.4 * ZETA * s2), rtol=1e-14)
    c = DynamicTrigger(BHAT, 1.0, 0.6, 0.5, 1.0).coefficients(6)
    m0 = MixedTrigger(BHAT, 0.0, ZETA, 1.0, 0.6, 0.5, 1.0)
    np.testing.assert_allclose(m0.trigger_function(e2, s2, h), c.trigger_function(e2, h), rtol=1e-14)
    np.testing.assert_allclose(m0.h_rate(e2, s2, h), c.h_rate(e2, h), rtol=1e-14)


def test_mixed_rule_keeps_eq18_between_events() -> None:
    """Under the mixed reading (17) holds: g <= 0 implies h' >= -(beta + nu pi) h; it fails once g > 0."""
    m = MixedTrigger(BHAT, 0.5, ZETA, 1.0, 0.6, 0.5, 1.0)
    s2, h = np.full(6, 0.3), np.full(6, 0.2)
    # ||Bhat|| e^2 exactly at the threshold (g = 0): equality in (17)
    e2 = (0.5 * ZETA * s2 + 1.0 * h) / BHAT
    assert np.allclose(m.h_rate(e2, s2, h), -(0.6 + 0.5 * 1.0) * h)
    # just past the boundary (g > 0) the bound fails
    assert np.all(m.h_rate(e2 * 1.01, s2, h) < -(0.6 + 0.5) * h)


def test_rules_refuse_bad_parameters() -> None:
    """sigma must lie in [0, 1) (mixed) or (0, 1) (relative); zeta must be positive."""
    with pytest.raises(ValueError, match="sigma"):
        MixedTrigger(BHAT, 1.0, ZETA, 1.0, 0.6, 0.5, 1.0)
    with pytest.raises(ValueError, match="sigma"):
        RelativeStaticTrigger(BHAT, 0.0, ZETA)
    with pytest.raises(ValueError, match="zeta"):
        RelativeStaticTrigger(BHAT, 0.5, -ZETA)


@pytest.mark.parametrize(
    "rule",
    [
        MixedTrigger(BHAT, 0.3, ZETA, 1.0, 0.6, 0.5, 1.0),
        RelativeStaticTrigger(BHAT, 0.3, ZETA),
        DynamicTrigger(BHAT, 1.0, 0.6, 0.5, 1.0),
        StaticTrigger(BHAT, 1.0, 1.0),
    ],
)
def test_linear_form_equals_the_rules(rule: object) -> None:
    """The simulator's LinearForm gives the rules' own trigger function and h' (sigma-free ones ignore ||s||^2)."""
    rng = np.random.default_rng(1)
    e2, s2, h = rng.uniform(0, 1, 6), rng.uniform(0, 1, 6), rng.uniform(0.1, 1, 6)
    lf = READINGS.LinearForm(rule, 6)
    if isinstance(rule, MixedTrigger | RelativeStaticTrigger):
        g, hd = rule.trigger_function(e2, s2, h), rule.h_rate(e2, s2, h)
    else:
        c = rule.coefficients(6)  # type: ignore[attr-defined]
        g, hd = c.trigger_function(e2, h), c.h_rate(e2, h)
    np.testing.assert_allclose(lf.g(e2, s2, h), g, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(lf.hdot(e2, s2, h), hd, rtol=1e-13, atol=1e-15)


def test_readings_simulator_matches_the_library_on_the_sigma_free_reading() -> None:
    """_readings.simulate_rule with the sigma-free rule gives the library simulator's events and states."""
    x0, xh0 = _initial()
    rule = DynamicTrigger(BHAT, 1.0, 0.6, 0.5, 1.0)
    drag = CubicDrag(0.15, 1.1, state_dim=6, indices=(3, 4, 5))
    ref = simulate(EventTriggeredNetwork(A, B, C, K, LOB, ADJ, H=H, phi=drag), rule, x0, xh0, 3.0, n_eval=301)
    mine = READINGS.simulate_rule(A, B, C, H, K, LOB, ADJ, _fast_drag, rule, x0, xh0, 3.0, n_eval=301)
    n_ref, n_mine = ref.events_per_agent(), mine.events_per_agent()
    # the same events up to a few per mille (the 8-point scan can miss a double crossing)
    assert np.all(np.abs(n_ref - n_mine) <= np.maximum(1, 0.005 * n_ref))
    # states agree to the integration error (RK4, dt = 5 ms, events to 1e-9 of a step): 1e-4 m
    assert float(np.abs(ref.x - mine.x).max()) < 1e-4


def test_mixed_events_satisfy_the_threshold_and_fire_less() -> None:
    """Under the mixed reading every event has ||Bhat|| ||e||^2 ~ sigma zeta ||s||^2 + pi h >= pi h, and g <= 0 in between."""
    x0, xh0 = _initial()
    m = MixedTrigger(BHAT, 0.5, ZETA, 1.0, 0.6, 0.5, 1.0)
    res = READINGS.simulate_rule(A, B, C, H, K, LOB, ADJ, _fast_drag, m, x0, xh0, 3.0, n_eval=301)
    assert np.all(res.g <= 1e-6 * np.abs(res.g).max())  # never above the threshold on the grid
    trig = res.event_cause == 1
    assert np.all(res.event_g[trig] >= -1e-3 * res.event_h[trig])  # located at g ~ 0
    # the threshold step of (48): ||Bhat|| ||e||^2 >= pi h at every event (sigma zeta ||s||^2 above it)
    assert res.stats["min_threshold_margin"] > 0
    dyn = READINGS.simulate_rule(A, B, C, H, K, LOB, ADJ, _fast_drag, DynamicTrigger(BHAT, 1.0, 0.6, 0.5, 1.0),
                                 x0, xh0, 3.0, n_eval=301)
    assert res.events_per_agent().sum() < dyn.events_per_agent().sum()
    # sigma-free: the margin is ~0 (events exactly at ||Bhat|| ||e||^2 = pi h), i.e. at its boundary
    assert abs(dyn.stats["min_threshold_margin"]) < 1e-3


def test_relative_static_rule_is_simulable_and_zero_threshold_is_not() -> None:
    """Excluding h_i: the relative rule has positive intervals; its boundary (sigma -> 0) is the refused h = 0 rule."""
    x0, xh0 = _initial()
    res = READINGS.simulate_rule(A, B, C, H, K, LOB, ADJ, _fast_drag, RelativeStaticTrigger(BHAT, 0.5, ZETA),
                                 x0, xh0, 2.0, n_eval=201)
    taus = np.concatenate([np.diff(t) for t in res.event_times()])
    assert taus.size > 0 and taus.min() > 0
    with pytest.raises(ValueError):
        RelativeStaticTrigger(BHAT, 0.0, ZETA)
