"""Tests of consensus_verify.delay: exact delay margins and characteristic roots of (D.1).

Oracles: the closed form ``tau* = pi / (2 lambda_max)`` for single integrators on undirected
graphs (Olfati-Saber & Murray 2004, Thm. 10), the closed form of a scalar mode (embedded in a
larger mode so that the general Kronecker-sum path has to find it), and the characteristic
roots on both sides of the margin.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from consensus_verify import delay, graphs
from consensus_verify.testing.balanced import balanced_digraphs
from consensus_verify.testing.strategies import digraphs, plants

# Relative agreement of two exact computations of the same margin: both end in a Newton
# refinement to ~1e-15; 1e-9 leaves room for the conditioning of the crossing.
MARGIN_RTOL = 1e-9
# Distance from the margin at which the roots are examined: the rightmost root crosses with a
# speed Re ds/dtau of order 1 (checked > 0), so 1e-3 tau* moves it by ~1e-3 tau* off the axis,
# far above the root-finder's accuracy (~1e-12).
STEP = 1e-3

DOUBLE_A = np.array([[0.0, 1.0], [0.0, 0.0]])
DOUBLE_B = np.array([[0.0], [1.0]])


def _lmax(adjacency: np.ndarray) -> float:
    return float(np.max(np.linalg.eigvalsh(np.asarray(graphs.laplacian(adjacency)))))


@pytest.mark.properties
@given(digraphs(min_nodes=2, max_nodes=6, kind="undirected", weighted=True), st.sampled_from([1.0, 0.5, 2.0]))
def test_single_integrators_undirected_pi_over_2_lambda_max(adjacency, k):
    """Single integrators on an undirected graph: tau* = pi / (2 k lambda_max) (Olfati-Saber & Murray 2004, Thm. 10)."""
    lams = graphs.laplacian_eigenvalues(adjacency)
    expected = math.pi / (2 * k * _lmax(adjacency))
    got = delay.delay_margin([[0.0]], [[1.0]], [[k]], lams)
    assert got == pytest.approx(expected, rel=MARGIN_RTOL)
    # vector single integrators (n = 2): the general quadratic-eigenvalue path, same answer
    got2 = delay.delay_margin(np.zeros((2, 2)), np.eye(2), k * np.eye(2), lams)
    assert got2 == pytest.approx(expected, rel=MARGIN_RTOL)


@pytest.mark.properties
@given(
    st.sampled_from([-1.0, -0.5, 0.0, 0.5]),
    st.floats(0.6, 3.0),
    st.floats(-1.0, 1.0),
)
def test_scalar_closed_form_equals_kronecker_path(a, m_re, m_im):
    """A scalar mode x' = a x - m x(t - tau) has the same margin alone (closed form) and embedded in a 2-state mode (D.2)."""
    m = complex(m_re, m_im)
    assume(a - m.real < -0.05)  # delay-free mode stable
    alone = delay.mode_delay_margin([[a]], [[1.0]], [[1.0]], m)
    A2 = np.diag([a, -2.0])
    K2 = np.diag([1.0, 0.0]) + np.array([[0.0, 0.0], [0.3, 0.0]])  # a stable, driven second state
    embedded = delay.mode_delay_margin(A2, np.eye(2), K2, m)
    if math.isinf(alone):
        assert math.isinf(embedded)
    else:
        assert embedded == pytest.approx(alone, rel=MARGIN_RTOL)


def _roots_cross(A, B, K, lam, tau_star):
    below = delay.characteristic_roots(A, B, K, lam, tau_star * (1 - STEP), n_roots=3)
    above = delay.characteristic_roots(A, B, K, lam, tau_star * (1 + STEP), n_roots=3)
    return float(below[0].real), float(above[0].real)


@pytest.mark.properties
@given(
    balanced_digraphs(min_nodes=2, max_nodes=5, weighted=True),
    st.sampled_from([0.5, 1.0, 2.0]),
    st.sampled_from([1.0, 2.0, 3.0]),
)
def test_margin_separates_stable_from_unstable_roots(adjacency, k1, k2):
    """Double integrators, K = [k1, k2], balanced digraph: every root is left of the axis just below tau*, one is right of it just above."""
    K = np.array([[k1, k2]])
    lams = graphs.laplacian_eigenvalues(adjacency)
    tau_star = delay.delay_margin(DOUBLE_A, DOUBLE_B, K, lams)
    # a digraph's complex eigenvalues can make a weak gain unstable (or critically stable) at tau = 0
    assume(tau_star > 0)
    assert tau_star < math.inf  # a double integrator always loses stability at some delay
    worst_below = max(_roots_cross(DOUBLE_A, DOUBLE_B, K, lam, tau_star)[0] for lam in lams)
    worst_above = max(_roots_cross(DOUBLE_A, DOUBLE_B, K, lam, tau_star)[1] for lam in lams)
    assert worst_below < 0 < worst_above


def test_crossing_direction_and_frequency_of_a_known_mode():
    """Double integrator, K = [1, 2], lambda = 1: crossing with Re ds/dtau > 0 where the roots say so."""
    K = np.array([[1.0, 2.0]])
    (c,) = delay.mode_crossings(DOUBLE_A, DOUBLE_B, K, 1.0)
    assert c.direction > 0
    # at the crossing, j omega is a characteristic root (residual of det at rounding level)
    T = 1j * c.omega * np.eye(2) - DOUBLE_A + np.exp(-1j * c.omega * c.tau0) * (DOUBLE_B @ K)
    assert abs(np.linalg.det(T)) < 1e-12
    roots = delay.characteristic_roots(DOUBLE_A, DOUBLE_B, K, 1.0, c.tau0, n_roots=2)
    assert abs(roots[0].real) < 1e-9 and abs(abs(roots[0].imag) - c.omega) < 1e-9


def test_delay_independent_stability_is_inf():
    """x' = -2 x - x(t - tau) is stable for every delay (|m| < |a|): the margin is inf, the roots stay left."""
    assert delay.mode_delay_margin([[-2.0]], [[1.0]], [[1.0]], 1.0) == math.inf
    for tau in (0.5, 5.0, 50.0):
        assert delay.characteristic_roots([[-2.0]], [[1.0]], [[1.0]], 1.0, tau)[0].real < 0
    # just past the boundary |m| = |a|: |m| = 2.01 has a finite margin
    assert delay.mode_delay_margin([[-2.0]], [[1.0]], [[1.0]], 2.01) < math.inf


def test_unstable_without_delay_has_margin_zero():
    """A mode that is not Hurwitz at tau = 0 has margin 0 (no delay is admissible)."""
    assert delay.mode_delay_margin([[1.0]], [[1.0]], [[0.5]], 1.0) == 0.0
    assert delay.delay_margin([[1.0]], [[1.0]], [[2.0]], [1.0]) > 0  # 1 - 2 < 0: stable at 0


def test_lambert_w_roots_agree_with_chebyshev_roots():
    """Scalar mode: Lambert-W roots equal the Chebyshev + Newton roots of the same mode embedded in 2 states."""
    a, m, tau = -0.3, 1.7, 0.8
    lw = delay.characteristic_roots([[a]], [[1.0]], [[1.0]], m, tau, n_roots=4)
    A2 = np.diag([a, -5.0])
    K2 = np.diag([1.0, 0.0])
    ch = delay.characteristic_roots(A2, np.eye(2), K2, m, tau, n_roots=4)
    for r in lw:
        assert np.min(np.abs(ch - r)) < 1e-9 * (1 + abs(r))
    # each returned value solves s = a - m e^{-s tau}
    assert np.max(np.abs(lw - a + m * np.exp(-lw * tau))) < 1e-10


def test_spectral_abscissa_at_zero_delay_is_eigenvalue_abscissa():
    lams = np.array([1.0, 3.0])
    K = np.array([[1.0, 2.0]])
    sa = delay.spectral_abscissa(DOUBLE_A, DOUBLE_B, K, lams, 0.0)
    ev = [np.linalg.eigvals(DOUBLE_A - lam * DOUBLE_B @ K).real.max() for lam in lams]
    assert sa == pytest.approx(max(ev), abs=1e-12)


@settings(max_examples=max(5, settings().max_examples // 4))
@given(balanced_digraphs(min_nodes=3, max_nodes=4))
def test_network_delay_margin_uses_the_graph_eigenvalues(adjacency):
    K = np.array([[1.0, 1.5]])
    assert delay.network_delay_margin(DOUBLE_A, DOUBLE_B, K, adjacency) == pytest.approx(
        delay.delay_margin(DOUBLE_A, DOUBLE_B, K, graphs.laplacian_eigenvalues(adjacency)), rel=1e-12
    )


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (([[0.0, 1.0]], [[1.0]], [[1.0]], [1.0]), "square"),
        (([[np.nan]], [[1.0]], [[1.0]], [1.0]), "NaN"),
        (([[0.0]], [[1.0, 0.0]], [[1.0]], [1.0]), "K must have 2 rows"),
        (([[0.0]], [[1.0]], [[1.0]], [0.0]), "leave out the eigenvalue 0"),
        (([[0.0]], [[1.0]], [[1.0]], [np.nan]), "finite"),
        (([[0.0]], [[1.0]], [[1.0]], []), "non-empty"),
    ],
)
def test_bad_input_is_named(args, match):
    with pytest.raises(ValueError, match=match):
        delay.delay_margin(*args)


def test_negative_delay_and_graph_without_spanning_tree_are_rejected():
    with pytest.raises(ValueError, match="tau must be >= 0"):
        delay.characteristic_roots([[0.0]], [[1.0]], [[1.0]], 1.0, -0.1)
    two_roots = np.array([[0, 0, 0], [1, 0, 0], [0, 0, 0.0]])  # agents 1 and 3 hear nobody
    with pytest.raises(ValueError, match="spanning tree"):
        delay.network_delay_margin([[0.0]], [[1.0]], [[1.0]], two_roots)


@pytest.mark.properties
@settings(max_examples=max(10, settings().max_examples // 2))
@given(
    plants(min_states=1, max_states=3, max_inputs=2, max_outputs=1, stability="stable"),
    st.data(),
    st.sampled_from([1.0, 2.5, complex(1.0, 1.0)]),
)
def test_margin_agrees_with_roots_on_random_plants(plant, data, lam):
    """Random stable agents and gains (rank-deficient B K included): stable roots just below tau*, unstable just above unless the first crossing is a tangential touch (or stable for every delay when tau* = inf)."""
    A, B, _ = plant
    n, p = A.shape[0], B.shape[1]
    K = np.array(data.draw(st.lists(st.sampled_from([0.0, 0.5, 1.0, 2.0, -0.5, 3.0]), min_size=n * p, max_size=n * p))).reshape(p, n)
    M = lam * (B @ K)
    assume(np.max(np.linalg.eigvals(A - M).real) < -1e-3)  # delay-free mode stable, with room
    tau_star = delay.mode_delay_margin(A, B, K, lam)
    if math.isinf(tau_star):
        for tau in (0.5, 5.0):
            assert delay.characteristic_roots(A, B, K, lam, tau, n_roots=2)[0].real < 0
        return
    below, above = _roots_cross(A, B, K, lam, tau_star)
    assert below < 0
    first = delay.mode_crossings(A, B, K, lam)[0]
    if first.tangential:  # a double root touches the axis and returns: stable again just past it
        assert above < 1e-6
    else:
        assert above > 0


def test_critically_stable_delay_free_mode_has_margin_zero():
    """Directed 4-ring (weights 1/4), K = [0.5, 1]: a root sits on the imaginary axis at tau = 0, so tau* = 0 for both orientations."""
    K = np.array([[0.5, 1.0]])
    ring_a = np.array([[0, 0, 0, 0.25], [0, 0, 0.25, 0], [0.25, 0, 0, 0], [0, 0.25, 0, 0]])
    ring_b = np.array([[0, 0, 0, 0.25], [0.25, 0, 0, 0], [0, 0.25, 0, 0], [0, 0, 0.25, 0]])
    for ring in (ring_a, ring_b):
        assert delay.network_delay_margin(DOUBLE_A, DOUBLE_B, K, ring) == 0.0
    # a slightly stronger damping gain makes it exponentially stable: a positive margin
    assert delay.network_delay_margin(DOUBLE_A, DOUBLE_B, np.array([[0.5, 1.01]]), ring_a) > 0


def test_tangential_touch_ends_the_stability_interval():
    """(s + 1/2)^2 + 1 = e^{-s tau}: a double root touches the axis at tau* and returns; tau* is still the margin."""
    A = np.array([[-0.5, 1.0], [-1.0, -0.5]])
    B = np.array([[1.0], [0.0]])
    K = np.array([[0.0, 1.0]])
    tau_star = delay.mode_delay_margin(A, B, K, 1.0)
    c = delay.mode_crossings(A, B, K, 1.0)[0]
    assert c.tangential and tau_star == c.tau0
    roots = delay.characteristic_roots(A, B, K, 1.0, tau_star, n_roots=2)
    assert abs(roots[0].real) < 1e-9  # on the axis at tau*
