"""Tests for consensus_verify.nonlinear: slope bounds, the region check and Lemma 2."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, find, given, settings
from hypothesis import strategies as st

from consensus_verify.nonlinear import (
    CubicDrag,
    SineNonlinearity,
    check_region,
    cubic_drag_U,
    cubic_drag_vmax,
    lemma2_counterexample,
    lemma2_evaluate,
    stacked_coupling_bound,
)

# Slopes of the cubic are computed as -k (p^2 + p q + q^2) from a divided
# difference of O(1) numbers; cancellation in (f(p) - f(q)) / (p - q) costs up to
# eps / |p - q| relative, so pairs closer than 1e-6 are excluded and the bound is
# compared with an absolute slack of 1e-8 (>> 1e-16 / 1e-6 * O(1)).
SLOPE_SLACK = 1e-8
MIN_GAP = 1e-6

unit = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
weights = st.floats(0.0, 3.0, allow_nan=False, allow_infinity=False)


# --------------------------------------------------------------------------- U


def test_cubic_drag_U_value() -> None:
    """U = 3 k v_max^2 for the cubic drag (Arsal et al. (2024), Assumption 3)."""
    assert cubic_drag_U(0.15, 1.0) == pytest.approx(0.45, rel=1e-15)
    assert cubic_drag_U(0.15, 2.0) == pytest.approx(1.8, rel=1e-15)
    drag = CubicDrag(0.15, 1.0, state_dim=6, indices=(3, 4, 5))
    assert drag.U == pytest.approx(0.45, rel=1e-15)
    np.testing.assert_array_equal(drag.upper_slopes, np.zeros(3))
    np.testing.assert_allclose(drag.lower_slopes, -0.45 * np.ones(3), rtol=1e-15)


@pytest.mark.properties
@given(k=st.floats(1e-3, 10.0), v_max=st.floats(1e-3, 10.0))
def test_cubic_drag_vmax_inverts_U(k: float, v_max: float) -> None:
    """v_max(U(v_max)) = v_max for the cubic drag."""
    assert cubic_drag_vmax(k, cubic_drag_U(k, v_max)) == pytest.approx(v_max, rel=1e-12)
    assert CubicDrag.from_U(k, cubic_drag_U(k, v_max)).v_max == pytest.approx(v_max, rel=1e-12)


def test_cubic_drag_zero_k_is_global() -> None:
    """k = 0 is linear (U = 0): any v_max works, the inverse is infinite."""
    assert cubic_drag_U(0.0, 5.0) == 0.0
    assert math.isinf(cubic_drag_vmax(0.0, 1.0))
    with pytest.raises(ValueError, match="k = 0"):
        CubicDrag.from_U(0.0, 1.0)


def test_phi_acts_on_selected_components() -> None:
    """phi(x) = -k x[k_l]^3 on the chosen components only."""
    drag = CubicDrag(0.5, 2.0, state_dim=6, indices=(3, 4, 5))
    x = np.array([9.0, 9.0, 9.0, 1.0, -2.0, 0.5])
    np.testing.assert_allclose(drag(x), [-0.5, 4.0, -0.0625], rtol=1e-15)
    stack = np.stack([x, 2 * x])
    assert drag(stack).shape == (2, 3)
    E = drag.H_columns()
    np.testing.assert_array_equal(E.T @ x, x[3:])


@pytest.mark.properties
@given(k=st.floats(0.01, 5.0), v_max=st.floats(0.1, 5.0), p=unit, q=unit)
def test_slope_bounds_hold_inside_region(k: float, v_max: float, p: float, q: float) -> None:
    """U_l^m <= (phi(p) - phi(q)) / (p - q) <= U_l^M on |p|, |q| <= v_max (Assumption 3)."""
    if abs(p - q) < MIN_GAP:
        return
    drag = CubicDrag(k, v_max)
    sigma = drag.divided_differences([p * v_max], [q * v_max])[0]
    assert drag.lower_slopes[0] - SLOPE_SLACK * drag.U <= sigma <= SLOPE_SLACK * drag.U


@pytest.mark.properties
@given(
    k=st.floats(0.01, 5.0),
    v_max=st.floats(0.1, 5.0),
    p=st.floats(1.01, 3.0),
    q=st.floats(1.01, 3.0),
    sign=st.sampled_from([-1.0, 1.0]),
)
def test_slope_bound_fails_outside_region(
    k: float, v_max: float, p: float, q: float, sign: float
) -> None:
    """Outside |v| <= v_max (same-sign pairs beyond it) the lower slope bound is violated."""
    drag = CubicDrag(k, v_max)
    a, b = sign * p * v_max, sign * q * v_max
    if abs(a - b) < MIN_GAP * v_max:
        a = b + sign * v_max * 0.01
    sigma = drag.divided_differences([a], [b])[0]
    # p^2 + p q + q^2 >= 3 min(p,q)^2 > 3 (1.01)^2 v_max^2, a 2 % clearance
    assert sigma < drag.lower_slopes[0] * 1.02
    assert not drag.in_region(np.array([a]))


@pytest.mark.properties
@given(amp=st.floats(-3.0, 3.0), p=st.floats(-20, 20), q=st.floats(-20, 20))
def test_sine_slope_bounds_global(amp: float, p: float, q: float) -> None:
    """a sin has slopes in [-|a|, |a|] everywhere (globally slope-bounded)."""
    if abs(p - q) < MIN_GAP:
        return
    phi = SineNonlinearity(amp)
    sigma = phi.divided_differences([p], [q])[0]
    assert abs(sigma) <= abs(amp) + SLOPE_SLACK
    assert phi.in_region(np.array([1e6]))


# --------------------------------------------------------------------- region


def test_region_check_inside_and_exit() -> None:
    """The region check reports max |v|, the first exit time and a flag."""
    drag = CubicDrag(0.15, 1.0, state_dim=2, indices=(1,))
    t = np.linspace(0.0, 2.0, 21)
    traj = np.stack([np.zeros_like(t), 0.5 + 0.4 * t], axis=1)  # v = 0.5 .. 1.3
    res = check_region(drag, traj, t)
    assert not res.inside
    assert res.max_abs == pytest.approx(1.3)
    # first sample with 0.5 + 0.4 t > 1: t = 1.3 (index 13), since t = 1.2 gives 0.98
    assert res.first_exit_index == 13
    assert res.first_exit_time == pytest.approx(1.3)
    assert res.margin == pytest.approx(-0.3)
    ok = check_region(drag, traj[:10], t[:10])
    assert ok.inside and ok.first_exit_index is None and ok.margin > 0
    # positions (component 0) are not constrained
    assert check_region(drag, np.array([[100.0, 0.1]])).inside


def test_region_check_multi_agent_and_strict() -> None:
    """A (T, N, p) trajectory is checked over all agents; strict mode raises."""
    drag = CubicDrag(1.0, 1.0)
    traj = np.zeros((5, 3, 1))
    traj[3, 2, 0] = -1.5
    res = check_region(drag, traj)
    assert res.first_exit_index == 3 and res.first_exit_time is None
    with pytest.raises(ValueError, match="leaves the region"):
        check_region(drag, traj, strict=True)


@pytest.mark.parametrize(
    "traj, match",
    [
        (np.array([1.0]), "time axis"),
        (np.array([[np.nan]]), "NaN"),
        (np.zeros((3, 2)), "last axis"),
    ],
)
def test_region_check_bad_input(traj: np.ndarray, match: str) -> None:
    """Bad trajectories are refused with a message naming the problem."""
    with pytest.raises(ValueError, match=match):
        check_region(CubicDrag(1.0, 1.0), traj)


def test_region_check_times_length() -> None:
    """times must match the number of samples."""
    with pytest.raises(ValueError, match="times"):
        check_region(CubicDrag(1.0, 1.0), np.zeros((3, 1)), np.zeros(2))


# -------------------------------------------------------------------- Lemma 2

#: The witness hypothesis' shrinker returns for Lemma 2 with the cubic
#: f(v) = -v^3 on |v| <= 1 (U = 3), see test_lemma2_search_finds_counterexample:
#: sum c (x_j - x_i) = 2 * 0.5 + 1 * (-1) = 0, but
#: sum c (phi(x_j) - phi(x_i)) = 2 * (-0.125) + 1 * 1 = 0.75.
SHRUNK_WITNESS = dict(x_i=0.0, x_j=(0.5, -1.0), c=(2.0, 1.0))


def _eval(xi: float, x1: float, x2: float, c1: float, c2: float):
    return lemma2_evaluate(CubicDrag(1.0, 1.0), [xi], [[x1], [x2]], [c1, c2])


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
def test_lemma2_search_finds_counterexample() -> None:
    """Lemma 2 (||sum c (phi(x_j)-phi(x_i))|| <= U ||sum c (x_j-x_i)||) is false with 2 neighbours.

    Hypothesis searches two neighbours x_j around x_i; it must find a violation,
    and its shrunk witness is kept as SHRUNK_WITNESS.
    """
    found = find(
        st.tuples(unit, unit, unit, weights, weights),
        lambda t: not _eval(*t).printed_holds,
        settings=settings(database=None, max_examples=2000, derandomize=True),
    )
    ev = _eval(*found)
    assert not ev.printed_holds and ev.lhs > ev.rhs
    assert ev.weak_holds


@pytest.mark.paper("arsal2024")
def test_lemma2_shrunk_witness() -> None:
    """Lemma 2 fails at x_i = 0, x_j = (0.5, -1), c = (2, 1), phi = -v^3, U = 3."""
    w = SHRUNK_WITNESS
    ev = _eval(w["x_i"], *w["x_j"], *w["c"])
    assert ev.U == 3.0
    assert ev.rhs == 0.0
    assert ev.lhs == pytest.approx(0.75, rel=1e-15)
    assert not ev.printed_holds
    assert ev.weak_rhs == pytest.approx(6.0, rel=1e-15) and ev.weak_holds


@pytest.mark.paper("arsal2024")
def test_lemma2_counterexample_library_witness() -> None:
    """The library's deterministic grid search returns a checked, readable Lemma 2 witness."""
    w = lemma2_counterexample()
    np.testing.assert_array_equal(w.weights, [1.0, 1.0])
    assert w.x_i[0] == -0.5 and sorted(w.x_neighbours[:, 0]) == [-1.0, 0.0]
    assert w.evaluation.rhs == 0.0 and w.evaluation.lhs == pytest.approx(0.75, rel=1e-15)
    assert not w.evaluation.printed_holds and w.evaluation.weak_holds
    assert "0.75" in w.describe()
    # the same happens for a globally Lipschitz phi and for the AUV's 6-state drag
    assert not lemma2_counterexample(SineNonlinearity(1.0)).evaluation.printed_holds
    auv = CubicDrag(0.15, 1.0, state_dim=6, indices=(3, 4, 5))
    wa = lemma2_counterexample(auv)
    assert not wa.evaluation.printed_holds and wa.x_i.shape == (6,)


def test_lemma2_no_counterexample_for_linear_phi() -> None:
    """With a linear phi (k = 0) Lemma 2 is true and the search reports that."""
    with pytest.raises(LookupError, match="no Lemma 2 violation"):
        lemma2_counterexample(CubicDrag(0.0, 1.0))


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@given(xi=unit, xj=unit, c=weights)
def test_lemma2_true_for_one_neighbour(xi: float, xj: float, c: float) -> None:
    """Lemma 2 holds with a single neighbour (both sides are then U-scaled |x_j - x_i| terms)."""
    ev = lemma2_evaluate(CubicDrag(1.0, 1.0), [xi], [[xj]], [c])
    assert ev.printed_holds


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@example(xi=SHRUNK_WITNESS["x_i"], xs=list(SHRUNK_WITNESS["x_j"]), cs=list(SHRUNK_WITNESS["c"]), k=1.0, v_max=1.0)
@given(
    xi=unit,
    xs=st.lists(unit, min_size=1, max_size=6),
    cs=st.lists(weights, min_size=6, max_size=6),
    k=st.floats(0.0, 5.0),
    v_max=st.floats(0.1, 3.0),
)
def test_lemma2_weak_statement_holds(
    xi: float, xs: list[float], cs: list[float], k: float, v_max: float
) -> None:
    """||sum c (phi(x_j) - phi(x_i))|| <= U sum c ||x_j - x_i|| (the corrected Lemma 2)."""
    drag = CubicDrag(k, v_max)
    n = len(xs)
    ev = lemma2_evaluate(drag, [xi * v_max], [[x * v_max] for x in xs], cs[:n])
    assert ev.weak_holds


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@given(
    data=st.lists(st.lists(unit, min_size=6, max_size=6), min_size=3, max_size=3),
    adj=st.lists(st.lists(st.sampled_from([0.0, 1.0]), min_size=3, max_size=3), min_size=3, max_size=3),
)
def test_lemma2_weak_statement_vector_states(data: list[list[float]], adj: list[list[float]]) -> None:
    """The corrected Lemma 2 for 6-state AUV agents (drag on the velocities) and eq. (35) corrected."""
    drag = CubicDrag(0.15, 1.0, state_dim=6, indices=(3, 4, 5))
    X = np.array(data)
    A = np.array(adj)
    np.fill_diagonal(A, 0.0)
    for i in range(3):
        assert lemma2_evaluate(drag, X[i], X, A[i]).weak_holds
    assert stacked_coupling_bound(drag, A, X).corrected_holds


@pytest.mark.paper("arsal2024")
def test_stacked_eq35_fails_on_witness() -> None:
    """Eq. (35), psi^T (L^T L (x) I) psi <= U^2 sum ||s_i||^2, fails on a 3-agent path."""
    # agent 1 hears agents 2 and 3, placed as in SHRUNK_WITNESS; agents 2, 3 hear nobody
    drag = CubicDrag(1.0, 1.0)
    X = np.array([[0.0], [0.5], [-1.0]])
    A = np.array([[0.0, 2.0, 1.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    b = stacked_coupling_bound(drag, A, X)
    assert b.printed_rhs == 0.0 and b.lhs == pytest.approx(0.5625, rel=1e-15)
    assert not b.printed_holds and b.corrected_holds


# ---------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(k=-0.15, v_max=1.0), "k = -0.15 < 0"),
        (dict(k=0.15, v_max=0.0), "v_max must be > 0"),
        (dict(k=0.15, v_max=-1.0), "v_max must be > 0"),
        (dict(k=float("nan"), v_max=1.0), "k must be finite"),
        (dict(k=0.15, v_max=float("nan")), "v_max must be finite"),
        (dict(k=0.15, v_max=1.0, state_dim=2, indices=(1, 1)), "distinct"),
        (dict(k=0.15, v_max=1.0, state_dim=2, indices=(2,)), "out of range"),
        (dict(k=0.15, v_max=1.0, state_dim=0), "state_dim"),
    ],
)
def test_cubic_drag_bad_input(kwargs: dict, match: str) -> None:
    """Negative k (sign slip), non-positive v_max, NaN, bad indices raise ValueError."""
    with pytest.raises(ValueError, match=match):
        CubicDrag(**kwargs)


def test_U_functions_bad_input() -> None:
    """The U <-> v_max conversions refuse non-positive or NaN arguments."""
    with pytest.raises(ValueError, match="v_max"):
        cubic_drag_U(0.1, 0.0)
    with pytest.raises(ValueError, match="U must be > 0"):
        cubic_drag_vmax(0.1, 0.0)
    with pytest.raises(ValueError, match="k = -1"):
        cubic_drag_vmax(-1.0, 1.0)
    with pytest.raises(ValueError, match="U must be finite"):
        cubic_drag_vmax(1.0, float("inf"))


def test_lemma2_bad_input() -> None:
    """Lemma 2 evaluation refuses negative weights, shape mismatch, NaN and points outside the region."""
    phi = CubicDrag(1.0, 1.0)
    with pytest.raises(ValueError, match="weights must be >= 0"):
        lemma2_evaluate(phi, [0.0], [[0.5], [0.1]], [1.0, -1.0])
    with pytest.raises(ValueError, match="weights must have length 2"):
        lemma2_evaluate(phi, [0.0], [[0.5], [0.1]], [1.0])
    with pytest.raises(ValueError, match="x_neighbours"):
        lemma2_evaluate(phi, [0.0], [[0.5, 0.1]], [1.0])
    with pytest.raises(ValueError, match="NaN"):
        lemma2_evaluate(phi, [float("nan")], [[0.5]], [1.0])
    with pytest.raises(ValueError, match="outside the region"):
        lemma2_evaluate(phi, [0.0], [[1.5]], [1.0])
    with pytest.raises(ValueError, match="n_neighbours"):
        lemma2_counterexample(n_neighbours=0)
