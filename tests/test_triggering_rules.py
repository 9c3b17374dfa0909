"""Unit tests of the rule objects of consensus_verify.triggering (parameters, formulas, shapes).

Every rule is checked against a small case worked by hand (the numbers in the comments), its
parameter checks just inside and just outside their boundaries with the error message matched
from its start (the message must name the parameter), and its per-agent broadcasting.  The
Lyapunov function and the Zeno bound are tested in tests/test_triggering.py.
"""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest

from consensus_verify.triggering import (
    DynamicTrigger,
    MixedTrigger,
    PeriodicSampler,
    RelativeStaticTrigger,
    StaticTrigger,
    TriggerCoefficients,
    TriggerNotSimulableError,
    UnstatedConditionWarning,
    ZeroThresholdTrigger,
)

# Hand-made two-agent parameters with distinct per-agent values, so that a swapped index or
# a lost per-agent entry changes the result.
SIGMA = [0.5, 0.25]
ZETA = [0.2, 0.6]  # sigma * zeta = [0.1, 0.15]
PI = [1.0, 3.0]
BETA = [0.6, 2.0]
NU = 0.5
H0 = [1.0, 2.0]
BHAT = 2.0


def _mixed(**over: object) -> MixedTrigger:
    kw: dict[str, object] = dict(
        bhat_norm=BHAT, sigma=SIGMA, zeta=ZETA, pi=PI, beta=BETA, nu=NU, h0=H0
    )
    kw.update(over)
    return MixedTrigger(**kw)  # type: ignore[arg-type]


def _dynamic(**over: object) -> DynamicTrigger:
    kw: dict[str, object] = dict(bhat_norm=1.0, pi=1.0, beta=0.6, nu=0.5, h0=1.0)
    kw.update(over)
    return DynamicTrigger(**kw)  # type: ignore[arg-type]


def _starts(message: str) -> str:
    """A regex matching ``message`` literally at the start of the error text."""
    return "^" + re.escape(message)


# ---------------------------------------------------------------------------
# per-agent parameter checks shared by all rules (_per_agent, _positive_per_agent, _agents_of)
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ([1.0, float("nan")], "pi contains NaN; all entries must be finite"),
        (
            [float("inf"), float("nan")],
            "pi contains NaN; all entries must be finite",
        ),  # NaN named first
        ([1.0, float("inf")], "pi contains inf; all entries must be finite"),
        ([1.0, -float("inf")], "pi contains inf; all entries must be finite"),
        (
            np.ones((2, 2)),
            "pi must be a scalar or a 1-D array (one value per agent), got shape (2, 2)",
        ),
        ([1.0, 0.0], "pi must be > 0 for every agent, got [1.0, 0.0]"),
        (-0.5, "pi must be > 0 for every agent, got -0.5"),
    ],
)
def test_per_agent_parameter_errors_name_the_parameter_and_the_problem(
    value: object, message: str
) -> None:
    """NaN, inf, 2-D and non-positive per-agent values are refused with a message naming them."""
    with pytest.raises(ValueError, match=_starts(message) + "$"):
        _dynamic(pi=value)


def test_small_positive_per_agent_values_are_accepted_and_stored_as_floats() -> None:
    """0 < value < 1 is valid (the check is > 0, not > 1); integer input is stored as float64."""
    with pytest.warns(UnstatedConditionWarning):  # beta = 0.5 > (1 - nu) pi fails: a warning only
        rule = _dynamic(pi=[1, 2], beta=0.5, h0=1e-3)
    assert rule.pi.dtype == np.float64 and rule.pi.tolist() == [1.0, 2.0]
    assert float(rule.h0) == 1e-3
    # the repr shows the float values (a lost float conversion would print [1, 2])
    assert repr(rule) == "DynamicTrigger(bhat_norm=1.0, pi=[1.0, 2.0], beta=0.5, nu=0.5, h0=0.001)"


@pytest.mark.parametrize("field", ["pi", "beta", "h0"])
def test_dynamic_rule_refuses_each_inconsistent_per_agent_length(field: str) -> None:
    """Every per-agent parameter takes part in the length check (3 values among 2-value ones)."""
    kw: dict[str, object] = {
        "pi": [1.0, 1.0],
        "beta": [0.6, 0.6],
        "h0": [1.0, 1.0],
        field: [1.0, 1.0, 1.0],
    }
    with pytest.raises(
        ValueError, match=_starts("per-agent parameters have inconsistent lengths [2, 3]")
    ):
        _dynamic(**kw)


def test_agent_count_is_the_common_length_or_none_for_scalars() -> None:
    assert _dynamic(pi=[1.0, 1.0, 1.0]).n_agents == 3
    assert _dynamic(beta=[0.7, 0.8]).n_agents == 2
    assert _dynamic().n_agents is None
    assert StaticTrigger(1.0, pi=[1.0, 2.0], h0=1.0).n_agents == 2
    assert StaticTrigger(1.0, pi=1.0, h0=[1.0, 2.0, 3.0]).n_agents == 3
    assert PeriodicSampler([0.1, 0.2]).n_agents == 2 and PeriodicSampler(0.1).n_agents is None
    assert ZeroThresholdTrigger(1.0).n_agents is None


# ---------------------------------------------------------------------------
# DynamicTrigger
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("bhat_norm", 0.0, "bhat_norm must be > 0, got 0.0"),
        ("nu", 1.0, "nu must lie in the open interval (0, 1), got 1.0"),
        ("pi", 0.0, "pi must be > 0 for every agent"),
        ("beta", 0.0, "beta must be > 0 for every agent"),
        ("beta", [0.6, float("nan")], "beta contains NaN"),
        ("h0", 0.0, "h0 (h_i(0)) must be > 0 for every agent"),
    ],
)
def test_dynamic_rule_errors_name_the_parameter(field: str, value: object, message: str) -> None:
    with pytest.raises(ValueError, match=_starts(message)):
        _dynamic(**{field: value})


def test_decay_condition_boundary_and_warning_text() -> None:
    """beta_i > (1 - nu) pi_i is strict: equality warns, just above does not; the warning names it all."""
    expected = (
        "beta_i > (1 - nu) pi_i fails for some agent: the decay rate of Theorem 1 "
        "(corrected eq. (41)-(42)) is then not guaranteed; the paper does not state "
        "this condition (beta = [0.5], nu = 0.5, pi = [1.0])"
    )
    with pytest.warns(UnstatedConditionWarning, match=_starts(expected) + "$") as record:
        on_boundary = DynamicTrigger(
            1.0, pi=[1.0], beta=[0.5], nu=0.5, h0=1.0
        )  # (1 - 0.5) * 1 = beta
    # stacklevel=2: the warning points at the caller, not at the warnings.warn line in the library
    # (the exact frame is not asserted: mutmut's trampoline adds one frame in between)
    assert not record[0].filename.endswith("triggering.py")
    assert float(on_boundary.decay_condition()[0]) == 0.0
    assert not on_boundary.satisfies_decay_condition
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnstatedConditionWarning)
        above = _dynamic(pi=1.0, beta=0.5 + 1e-9, nu=0.5)
    assert above.satisfies_decay_condition
    # beta - (1 - nu) pi by hand, per agent: 0.6 - 0.75 * 2 = -0.9 and 3 - 0.75 * 1 = 2.25
    with pytest.warns(UnstatedConditionWarning):
        mixed_ok = _dynamic(pi=[2.0, 1.0], beta=[0.6, 3.0], nu=0.25)
    np.testing.assert_allclose(mixed_ok.decay_condition(), [-0.9, 2.25], rtol=1e-15)
    assert not mixed_ok.satisfies_decay_condition  # one failing agent suffices


@pytest.mark.parametrize("field", ["pi", "beta", "h0"])
def test_dynamic_coefficients_name_a_per_agent_parameter_of_the_wrong_length(field: str) -> None:
    rule = _dynamic(**{field: [1.0, 1.1]})
    with pytest.raises(
        ValueError, match=_starts(f"{field} has 2 entries but the network has 3 agents") + "$"
    ):
        rule.coefficients(3)


def test_dynamic_coefficients_broadcast_copy_and_decay_rate() -> None:
    """coefficients(N): scalars broadcast to N agents, arrays copied, decay rate beta + nu pi (17)-(18)."""
    rule = _dynamic(bhat_norm=4.0, pi=[1.0, 2.0], beta=1.6, nu=0.25, h0=[3.0, 0.5])
    c = rule.coefficients(2)
    assert c.bhat_norm == 4.0 and c.nu == 0.25
    np.testing.assert_array_equal(c.pi, [1.0, 2.0])
    np.testing.assert_array_equal(c.beta, [1.6, 1.6])
    np.testing.assert_array_equal(c.h0, [3.0, 0.5])
    np.testing.assert_allclose(c.decay_rate, [1.6 + 0.25 * 1.0, 1.6 + 0.25 * 2.0], rtol=1e-15)
    # the coefficient arrays are copies: a simulator writing into them leaves the rule intact
    c.pi[0] = 99.0
    c.h0[1] = 99.0
    assert rule.pi.tolist() == [1.0, 2.0] and rule.h0.tolist() == [3.0, 0.5]


def test_dynamic_h_lower_bound_shapes_and_per_agent_rates() -> None:
    """(18) h_i(0) exp(-(beta_i + nu pi_i) t): (len(t), N) for a time vector, (N,) for a scalar."""
    rule = _dynamic(pi=[0.5, 1.0], beta=[0.75, 1.5], nu=0.5, h0=[2.0, 3.0])  # rates 1.0 and 2.0
    t = np.array([0.0, 0.5, 2.0])
    by_hand = np.array(
        [
            [2.0, 3.0],
            [2.0 * np.exp(-0.5), 3.0 * np.exp(-1.0)],
            [2.0 * np.exp(-2.0), 3.0 * np.exp(-4.0)],
        ]
    )
    np.testing.assert_allclose(rule.h_lower_bound(t, 2), by_hand, rtol=1e-14)
    np.testing.assert_allclose(rule.h_lower_bound(2, 2), by_hand[2], rtol=1e-14)  # integer t


# ---------------------------------------------------------------------------
# TriggerCoefficients
# ---------------------------------------------------------------------------


def test_trigger_coefficients_formulas_by_hand() -> None:
    """g = w e^2 - pi h, h' = -beta h - nu w e^2 for w = 2, pi = [1, 3], beta = [0.5, 2], nu = 0.25."""
    c = TriggerCoefficients(
        bhat_norm=2.0, pi=np.array([1.0, 3.0]), beta=np.array([0.5, 2.0]), nu=0.25, h0=np.ones(2)
    )
    e_sq, h = np.array([1.5, 0.5]), np.array([0.5, 2.0])
    # g = [3 - 0.5, 1 - 6] = [2.5, -5];  h' = [-0.25 - 0.75, -4 - 0.25] = [-1.0, -4.25]
    np.testing.assert_allclose(c.trigger_function(e_sq, h), [2.5, -5.0], rtol=1e-15)
    np.testing.assert_allclose(c.h_rate(e_sq, h), [-1.0, -4.25], rtol=1e-15)
    np.testing.assert_allclose(c.decay_rate, [0.5 + 0.25, 2.0 + 0.75], rtol=1e-15)


def test_trigger_coefficients_return_float64_for_integer_coefficients() -> None:
    """A hand-built TriggerCoefficients with integer arrays still evaluates in floating point."""
    c = TriggerCoefficients(
        bhat_norm=2, pi=np.array([1, 3]), beta=np.array([1, 2]), nu=0, h0=np.ones(2, int)
    )  # type: ignore[arg-type]
    g = c.trigger_function([1, 2], [1, 1])
    r = c.h_rate([1, 2], [1, 1])
    assert g.dtype == np.float64 and r.dtype == np.float64
    np.testing.assert_array_equal(g, [1.0, 1.0])
    np.testing.assert_array_equal(r, [-1.0, -2.0])


# ---------------------------------------------------------------------------
# StaticTrigger, ZeroThresholdTrigger, PeriodicSampler
# ---------------------------------------------------------------------------


def test_static_rule_errors_and_coefficients() -> None:
    with pytest.raises(ValueError, match=_starts("bhat_norm must be > 0")):
        StaticTrigger(-1.0, pi=1.0, h0=1.0)
    with pytest.raises(ValueError, match=_starts("pi must be > 0 for every agent")):
        StaticTrigger(1.0, pi=0.0, h0=1.0)
    msg = "h0 (the threshold pi_i h_i(0); h0 = 0 is ZeroThresholdTrigger, which fires continuously) must be > 0"
    with pytest.raises(ValueError, match=_starts(msg)):
        StaticTrigger(1.0, pi=1.0, h0=[1.0, 0.0])
    with pytest.raises(
        ValueError, match=_starts("per-agent parameters have inconsistent lengths [2, 3]")
    ):
        StaticTrigger(1.0, pi=[1.0, 1.0], h0=[1.0, 1.0, 1.0])
    rule = StaticTrigger(bhat_norm=4.0, pi=[1.0, 2.0], h0=0.5)
    for field in ("pi", "h0"):
        bad = StaticTrigger(4.0, **{"pi": 1.0, "h0": 1.0, field: [1.0, 2.0]})  # type: ignore[arg-type]
        with pytest.raises(
            ValueError, match=_starts(f"{field} has 2 entries but the network has 3 agents")
        ):
            bad.coefficients(3)
    c = rule.coefficients(2)
    assert c.bhat_norm == 4.0 and c.nu == 0.0
    np.testing.assert_array_equal(c.beta, [0.0, 0.0])
    np.testing.assert_array_equal(c.pi, [1.0, 2.0])
    np.testing.assert_array_equal(c.h0, [0.5, 0.5])
    # threshold pi h0 / ||Bhat|| = [0.5 / 4, 1 / 4]
    np.testing.assert_allclose(rule.threshold(2), [0.125, 0.25], rtol=1e-15)


def test_zero_threshold_rule_value_and_message() -> None:
    """||Bhat|| e^2 exactly (2 * [0, 1.5] = [0, 3]), and the refusal names the alternatives."""
    with pytest.raises(ValueError, match=_starts("bhat_norm must be > 0")):
        ZeroThresholdTrigger(0.0)
    rule = ZeroThresholdTrigger(2.0)
    np.testing.assert_array_equal(rule.trigger_function([0.0, 1.5]), [0.0, 3.0])
    expected = (
        "ZeroThresholdTrigger (h_i = 0 in Arsal et al. (2024), eq. (16)) cannot be simulated: "
        "||Bhat|| ||e_i||^2 >= 0 holds at every instant, so every agent triggers "
        "continuously (inter-event time 0). Use StaticTrigger with a positive threshold "
        "pi_i h_i(0), or PeriodicSampler, for a static comparison."
    )
    with pytest.raises(TriggerNotSimulableError, match=_starts(expected) + "$"):
        rule.check_simulable()


def test_periodic_sampler_periods_broadcast_and_length_error() -> None:
    with pytest.raises(ValueError, match=_starts("period must be > 0 for every agent")):
        PeriodicSampler([0.1, 0.0])
    np.testing.assert_array_equal(PeriodicSampler(0.25).periods(3), [0.25, 0.25, 0.25])
    np.testing.assert_array_equal(PeriodicSampler([0.1, 0.2]).periods(2), [0.1, 0.2])
    with pytest.raises(
        ValueError, match=_starts("period has 2 entries but the network has 3 agents") + "$"
    ):
        PeriodicSampler([0.1, 0.2]).periods(3)


# ---------------------------------------------------------------------------
# MixedTrigger
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("over", "message"),
    [
        ({"bhat_norm": 0.0}, "bhat_norm must be > 0"),
        (
            {"sigma": [-0.1, 0.5]},
            "sigma must lie in [0, 1) for every agent (1 - sigma_M > 0 in (42)), got [-0.1, 0.5]",
        ),
        (
            {"sigma": [0.5, 1.0]},
            "sigma must lie in [0, 1) for every agent (1 - sigma_M > 0 in (42)), got [0.5, 1.0]",
        ),
        ({"sigma": 1.5}, "sigma must lie in [0, 1) for every agent"),
        ({"sigma": float("nan")}, "sigma contains NaN"),
        ({"sigma": np.zeros((2, 1))}, "sigma must be a scalar or a 1-D array"),
        ({"zeta": [0.2, 0.0]}, "zeta must be > 0 for every agent"),
        ({"zeta": 0.5}, "zeta must be a 1-D array with one entry per agent"),
        ({"nu": 0.0}, "nu must lie in the open interval (0, 1)"),
        ({"pi": [1.0, -1.0]}, "pi must be > 0 for every agent"),
        ({"beta": 0.0}, "beta must be > 0 for every agent"),
        ({"h0": [0.0, 1.0]}, "h0 (h_i(0)) must be > 0 for every agent"),
    ],
)
def test_mixed_rule_errors_name_the_parameter(over: dict[str, object], message: str) -> None:
    with pytest.raises(ValueError, match=_starts(message)):
        _mixed(**over)


def test_mixed_rule_sigma_boundaries_are_inside_the_half_open_interval() -> None:
    """sigma = 0 (the dynamic rule) and sigma just below 1 are valid; a scalar sigma broadcasts."""
    assert _mixed(sigma=0.0).sigma.tolist() == 0.0
    assert _mixed(sigma=[0.0, 1.0 - 1e-12]).sigma.tolist() == [0.0, 1.0 - 1e-12]
    assert _mixed(sigma=0.5).n_agents == 2


@pytest.mark.parametrize("field", ["zeta", "sigma", "pi", "beta", "h0"])
def test_mixed_rule_refuses_each_inconsistent_per_agent_length(field: str) -> None:
    with pytest.raises(
        ValueError, match=_starts("per-agent parameters have inconsistent lengths [2, 3]")
    ):
        _mixed(**{field: [0.5, 0.5, 0.5]})


def test_mixed_rule_formulas_by_hand() -> None:
    """g = w e^2 - sigma zeta s^2 - pi h, h' = -beta h - nu (w e^2 - sigma zeta s^2) on a worked case.

    w = 2, sigma zeta = [0.1, 0.15], pi = [1, 3], beta = [0.6, 2], nu = 0.5;
    e^2 = [1.5, 0.5], s^2 = [4, 2], h = [0.5, 0.25]:
    g  = [3 - 0.4 - 0.5, 1 - 0.3 - 0.75] = [2.1, -0.05],
    h' = [-0.3 - 0.5 * 2.6, -0.5 - 0.5 * 0.7] = [-1.6, -0.85].
    """
    rule = _mixed()
    assert rule.n_agents == 2
    e_sq, s_sq, h = [1.5, 0.5], [4.0, 2.0], [0.5, 0.25]
    # tolerances: a few ulps of the O(1) terms
    np.testing.assert_allclose(
        rule.trigger_function(e_sq, s_sq, h), [2.1, -0.05], rtol=0, atol=1e-14
    )
    np.testing.assert_allclose(rule.h_rate(e_sq, s_sq, h), [-1.6, -0.85], rtol=0, atol=1e-14)
    np.testing.assert_array_equal(rule.initial_h(2), [1.0, 2.0])
    np.testing.assert_array_equal(_mixed(h0=0.7).initial_h(2), [0.7, 0.7])
    # beta - (1 - nu) pi = [0.6 - 0.5, 2 - 1.5]
    np.testing.assert_allclose(rule.decay_condition(), [0.1, 0.5], rtol=1e-14)


def test_mixed_rule_threshold_boundary() -> None:
    """The event fires at w e^2 = sigma zeta s^2 + pi h: g < 0 just below, g > 0 just above."""
    rule = _mixed()
    s_sq, h = np.array([4.0, 2.0]), np.array([0.5, 0.25])
    e_star = (np.array([0.1, 0.15]) * s_sq + np.array([1.0, 3.0]) * h) / BHAT  # = [0.45, 0.525]
    assert np.all(rule.trigger_function(e_star * (1 - 1e-9), s_sq, h) < 0)
    assert np.all(rule.trigger_function(e_star * (1 + 1e-9), s_sq, h) > 0)


def test_mixed_rule_at_sigma_zero_is_the_dynamic_rule() -> None:
    """sigma = 0: g and h' equal DynamicTrigger's TriggerCoefficients, whatever s is."""
    rng = np.random.default_rng(5)
    e_sq, s_sq, h = rng.uniform(0, 2, 2), rng.uniform(0, 2, 2), rng.uniform(0.1, 1, 2)
    mixed = _mixed(sigma=0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnstatedConditionWarning)
        c = DynamicTrigger(BHAT, pi=PI, beta=BETA, nu=NU, h0=H0).coefficients(2)
    np.testing.assert_allclose(
        mixed.trigger_function(e_sq, s_sq, h), c.trigger_function(e_sq, h), rtol=1e-14
    )
    np.testing.assert_allclose(mixed.h_rate(e_sq, s_sq, h), c.h_rate(e_sq, h), rtol=1e-14)


def test_mixed_rule_evaluates_time_series_row_by_row() -> None:
    """Inputs of shape (T, N) (a recorded trajectory) are evaluated agent-wise along the last axis."""
    rule = _mixed()
    e_sq = np.array([[1.5, 0.5], [0.0, 1.0], [2.0, 0.25]])
    s_sq = np.array([[4.0, 2.0], [1.0, 1.0], [0.0, 3.0]])
    h = np.array([[0.5, 0.25], [1.0, 0.5], [0.2, 0.1]])
    g = rule.trigger_function(e_sq, s_sq, h)
    r = rule.h_rate(e_sq, s_sq, h)
    assert g.shape == r.shape == (3, 2)
    for k in range(3):
        np.testing.assert_allclose(g[k], rule.trigger_function(e_sq[k], s_sq[k], h[k]), rtol=1e-15)
        np.testing.assert_allclose(r[k], rule.h_rate(e_sq[k], s_sq[k], h[k]), rtol=1e-15)


def test_mixed_rule_refuses_a_network_of_another_size() -> None:
    rule = _mixed()
    msg = _starts("zeta has 2 entries but the network has 3 agents") + "$"
    with pytest.raises(ValueError, match=msg):
        rule.trigger_function(np.ones(3), np.ones(3), np.ones(3))
    with pytest.raises(ValueError, match=msg):
        rule.h_rate(np.ones(3), np.ones(3), np.ones(3))
    with pytest.raises(ValueError, match=msg):
        rule.initial_h(3)
    with pytest.raises(ValueError, match=msg):
        rule.h_lower_bound(1.0, 3)


def test_mixed_rule_h_lower_bound_is_eq18() -> None:
    """(18) under the mixed reading: h_i(0) exp(-(beta_i + nu pi_i) t), rates [1.1, 3.5] here."""
    rule = _mixed()
    t = np.array([0.0, 1.0, 2.5])
    by_hand = np.array([1.0, 2.0]) * np.exp(-np.outer(t, [0.6 + 0.5 * 1.0, 2.0 + 0.5 * 3.0]))
    lb = rule.h_lower_bound(t, 2)
    assert lb.shape == (3, 2)
    np.testing.assert_allclose(lb, by_hand, rtol=1e-14)
    np.testing.assert_allclose(
        rule.h_lower_bound(1, 2), [np.exp(-1.1), 2.0 * np.exp(-3.5)], rtol=1e-14
    )


# ---------------------------------------------------------------------------
# RelativeStaticTrigger
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("bhat", "sigma", "zeta", "message"),
    [
        (0.0, 0.5, ZETA, "bhat_norm must be > 0"),
        (BHAT, 0.0, ZETA, "sigma must be > 0 for every agent"),
        (BHAT, [0.5, 1.0], ZETA, "sigma must lie in (0, 1) for every agent, got [0.5, 1.0]"),
        (BHAT, 1.5, ZETA, "sigma must lie in (0, 1) for every agent, got 1.5"),
        (BHAT, 0.5, [0.2, -0.6], "zeta must be > 0 for every agent"),
        (BHAT, [0.5, 0.5, 0.5], ZETA, "per-agent parameters have inconsistent lengths [2, 3]"),
    ],
)
def test_relative_static_rule_errors_name_the_parameter(
    bhat: float, sigma: object, zeta: object, message: str
) -> None:
    with pytest.raises(ValueError, match=_starts(message)):
        RelativeStaticTrigger(bhat, sigma, zeta)  # type: ignore[arg-type]


def test_relative_static_rule_refuses_a_scalar_zeta() -> None:
    """zeta is the left null vector of L (one entry per agent); a scalar used to be accepted and
    then failed at the first evaluation with an unnamed IndexError."""
    with pytest.raises(
        ValueError, match=_starts("zeta must be a 1-D array with one entry per agent") + "$"
    ):
        RelativeStaticTrigger(BHAT, 0.5, 0.5)


def test_relative_static_rule_formula_and_boundary() -> None:
    """g = w e^2 - sigma zeta s^2 (no h): with w = 2, sigma zeta = [0.1, 0.15], s^2 = [4, 2]:
    g(e^2 = [1.5, 0.5]) = [3 - 0.4, 1 - 0.3] = [2.6, 0.7]; the event fires at e^2 = [0.2, 0.15]."""
    rule = RelativeStaticTrigger(BHAT, SIGMA, ZETA)
    assert rule.n_agents == 2
    s_sq = np.array([4.0, 2.0])
    np.testing.assert_allclose(
        rule.trigger_function([1.5, 0.5], s_sq, [9.0, 9.0]), [2.6, 0.7], rtol=0, atol=1e-14
    )
    e_star = np.array([0.2, 0.15])
    assert np.all(rule.trigger_function(e_star * (1 - 1e-9), s_sq, np.zeros(2)) < 0)
    assert np.all(rule.trigger_function(e_star * (1 + 1e-9), s_sq, np.zeros(2)) > 0)
    # right after an event (e = 0) the rule is strictly below its threshold while s != 0
    assert np.all(rule.trigger_function(np.zeros(2), s_sq, np.zeros(2)) < 0)
    # a scalar sigma broadcasts; (T, N) inputs are evaluated along the last axis
    scalar = RelativeStaticTrigger(BHAT, 0.5, ZETA)
    g = scalar.trigger_function(np.ones((3, 2)), np.ones((3, 2)), np.zeros((3, 2)))
    np.testing.assert_allclose(g, np.tile([2.0 - 0.1, 2.0 - 0.3], (3, 1)), rtol=1e-15)


def test_relative_static_rule_has_no_internal_variable() -> None:
    rule = RelativeStaticTrigger(BHAT, SIGMA, ZETA)
    np.testing.assert_array_equal(rule.initial_h(2), [0.0, 0.0])
    rate = rule.h_rate([1.0, 2.0], [1.0, 1.0], [1, 2])  # integer h: the rate is still float
    assert rate.dtype == np.float64 and rate.shape == (2,) and np.all(rate == 0.0)


def test_relative_static_rule_refuses_a_network_of_another_size() -> None:
    rule = RelativeStaticTrigger(BHAT, SIGMA, ZETA)
    with pytest.raises(
        ValueError, match=_starts("zeta has 2 entries but the network has 3 agents") + "$"
    ):
        rule.trigger_function(np.ones(3), np.ones(3), np.zeros(3))


# ---------------------------------------------------------------------------
# precision: the trigger functions are evaluated in float64
# ---------------------------------------------------------------------------


def test_trigger_functions_promote_float32_inputs_before_the_products() -> None:
    """Near an event g = w e^2 - threshold cancels, so w e^2 must be formed in float64.

    A float32 e^2 from a mixed-precision caller has to give the float64 value of the formula
    (to round-off ~1e-16 relative), not float32 products (~6e-8 relative error).
    """
    e32 = np.array([0.1, 0.7], dtype=np.float32)
    e64 = e32.astype(np.float64)
    s_sq, h = np.array([1.0, 2.0]), np.array([0.3, 0.2])
    w = 1.0 / 3.0  # not representable: w * e^2 rounds differently in float32 and float64
    mixed = _mixed(bhat_norm=w)
    rel = RelativeStaticTrigger(w, SIGMA, ZETA)
    zero = ZeroThresholdTrigger(w)
    sz = np.array([0.1, 0.15])
    np.testing.assert_allclose(
        mixed.trigger_function(e32, s_sq, h), w * e64 - sz * s_sq - np.array(PI) * h, rtol=1e-14
    )
    np.testing.assert_allclose(
        mixed.h_rate(e32, s_sq, h), -np.array(BETA) * h - NU * (w * e64 - sz * s_sq), rtol=1e-14
    )
    np.testing.assert_allclose(rel.trigger_function(e32, s_sq, h), w * e64 - sz * s_sq, rtol=1e-14)
    np.testing.assert_allclose(zero.trigger_function(e32), w * e64, rtol=1e-14)
