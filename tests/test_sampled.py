"""Tests of consensus_verify.sampled: exact ZOH discretisation with input delay.

The discrete model is checked against two independent computations:

* a direct numerical integration of the continuous delayed, zero-order-held
  system with :func:`scipy.integrate.solve_ivp` (the input switches exactly at
  ``kT + tau'``; each constant-input piece is integrated separately);
* python-control's ``sample_system(..., method="zoh")`` at ``tau = 0``.
"""

from __future__ import annotations

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from consensus_verify.sampled import (
    DelayedDiscretization,
    delay_case,
    discretize,
    discretize_delayed,
    zoh_integral,
)
from consensus_verify.testing.strategies import delays, plants

# ---------------------------------------------------------------------------------------------
# fixed example plants: real, zero, repeated (Jordan), complex and unstable eigenvalues
# ---------------------------------------------------------------------------------------------

EXAMPLE_PLANTS = {
    "stable_real": (np.array([[-1.0, 0.5], [0.0, -3.0]]), np.array([[0.0], [1.0]])),
    "robot_like_zero": (
        # v, theta, omega with a zero eigenvalue (theta' = omega); only an example plant
        np.array([[-1.6, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -16 / 15]]),
        -5.0 * np.array([[1.667, 1.667], [0.0, 0.0], [-4.444, 4.444]]),
    ),
    "double_integrator_jordan": (np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]])),
    "complex_pair_unstable": (
        np.array([[-0.5, 2.0, 0.0], [-2.0, -0.5, 0.0], [0.0, 0.0, 0.3]]),
        np.array([[1.0, 0.0], [0.5, 1.0], [0.0, 2.0]]),
    ),
}


def _simulate_ivp(
    A: np.ndarray,
    B: np.ndarray,
    T: float,
    tau: float,
    x0: np.ndarray,
    u_of: dict[int, np.ndarray],
    n_periods: int,
    G: np.ndarray | None = None,
    w_seq: np.ndarray | None = None,
) -> np.ndarray:
    """Integrate x' = A x + B u_act(t) + G w(t) where u_act(t) = u(j), j = max{j: jT + tau <= t}.

    w(t) = w(k) on [kT, (k+1)T).  Each piece with a constant input is integrated
    separately, so the integrator never sees a discontinuity (DOP853, rtol = atol = 1e-12).
    """
    xs = [np.asarray(x0, dtype=float)]
    x = xs[0]
    for k in range(n_periods):
        t0 = k * T
        # break points: arrivals jT + tau inside (kT, (k+1)T)
        cuts = [t0]
        for j in range(k - int(np.ceil(tau / T)) - 2, k + 2):
            arr = j * T + tau
            if t0 < arr < t0 + T:
                cuts.append(arr)
        cuts.append(t0 + T)
        for a, b in zip(cuts[:-1], cuts[1:], strict=True):
            mid = 0.5 * (a + b)
            j_act = int(np.floor((mid - tau) / T))
            u = u_of[j_act]
            w = None if G is None or w_seq is None else w_seq[k]

            def rhs(_t: float, y: np.ndarray, u: np.ndarray = u, w: np.ndarray | None = w):
                dy = A @ y + B @ u
                if w is not None and G is not None:
                    dy = dy + G @ w
                return dy

            sol = solve_ivp(rhs, (a, b), x, method="DOP853", rtol=1e-12, atol=1e-12)
            x = sol.y[:, -1]
        xs.append(x)
    return np.array(xs)


def _recursion(
    d: DelayedDiscretization,
    x0: np.ndarray,
    u_of: dict[int, np.ndarray],
    n_periods: int,
    w_seq: np.ndarray | None = None,
) -> np.ndarray:
    xs = [np.asarray(x0, dtype=float)]
    for k in range(n_periods):
        w = None if w_seq is None else w_seq[k]
        xs.append(d.step(xs[-1], u_of[k - (d.m - 1)], u_of[k - d.m], w))
    return np.array(xs)


def _random_inputs(
    rng: np.random.Generator, n_inputs: int, lo: int, hi: int
) -> dict[int, np.ndarray]:
    return {j: rng.normal(size=n_inputs) for j in range(lo, hi)}


# Tolerance of the solve_ivp comparison: DOP853 with rtol = atol = 1e-12 per piece, at most
# ~3 pieces per period and <= 8 periods, ||A|| T <= ~2: the global integration error is
# below ~1e-10 relative to the trajectory size; expm round-off is ~1e-15.  1e-8 leaves a
# 100x margin for the accumulation without hiding a modelling error (a wrong B0/B1 split,
# or an input applied one period off, changes the state by O(||B|| T) ~ 1e-2 .. 1).
IVP_RTOL = 1e-8


@pytest.mark.properties
@pytest.mark.paper("fan")
@pytest.mark.parametrize("name", sorted(EXAMPLE_PLANTS))
@pytest.mark.parametrize("tau_over_T", [0.0, 0.3, 1.0, 1.4, 2.0, 2.75])
def test_discretisation_matches_solve_ivp_over_several_periods(
    name: str, tau_over_T: float
) -> None:
    """Fan et al. eqs. (8), (9), (12): the delayed ZOH recursion equals direct integration of the continuous system."""
    A, B = EXAMPLE_PLANTS[name]
    n, m_in = B.shape
    T = 0.4
    tau = tau_over_T * T
    rng = np.random.default_rng(12345)
    G = rng.normal(size=(n, 1))
    w_seq = rng.normal(size=(8, 1))
    u_of = _random_inputs(rng, m_in, -5, 9)
    x0 = rng.normal(size=n)
    d = discretize_delayed(A, B, T, tau, G=G)
    ref = _simulate_ivp(A, B, T, tau, x0, u_of, 8, G, w_seq)
    rec = _recursion(d, x0, u_of, 8, w_seq)
    scale = max(1.0, float(np.max(np.abs(ref))))
    assert np.max(np.abs(rec - ref)) <= IVP_RTOL * scale


@pytest.mark.properties
@pytest.mark.paper("fan")
@settings(max_examples=max(5, settings().max_examples // 2))
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 4),
    m_in=st.integers(1, 2),
    tau_over_T=st.floats(0.0, 3.0),
)
def test_random_plant_matches_solve_ivp_one_and_several_periods(
    seed: int, n: int, m_in: int, tau_over_T: float
) -> None:
    """Fan et al. eqs. (8)-(9), (12): one-period and multi-period recursion equal solve_ivp for random plants and delays."""
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    B = rng.normal(size=(n, m_in))
    T = 0.25
    tau = tau_over_T * T
    u_of = _random_inputs(rng, m_in, -6, 6)
    x0 = rng.normal(size=n)
    d = discretize_delayed(A, B, T, tau)
    for periods in (1, 4):
        ref = _simulate_ivp(A, B, T, tau, x0, u_of, periods)
        rec = _recursion(d, x0, u_of, periods)
        scale = max(1.0, float(np.max(np.abs(ref))))
        assert np.max(np.abs(rec - ref)) <= IVP_RTOL * scale


@pytest.mark.properties
@pytest.mark.paper("fan")
@settings(max_examples=max(5, settings().max_examples // 2))
@given(
    plant=plants(max_states=4, max_inputs=2, stability="any", eigenvalues="any"),
    repeated=plants(min_states=2, max_states=4, eigenvalues="repeated", stability="critical"),
    tau_over_T=delays(0.0, 2.5),
    seed=st.integers(0, 2**32 - 1),
)
def test_strategy_plants_match_solve_ivp(plant, repeated, tau_over_T: float, seed: int) -> None:  # type: ignore[no-untyped-def]
    """Fan et al. eqs. (8)-(9), (12) on plants with real, zero, repeated (Jordan) and complex eigenvalues: recursion = solve_ivp."""
    rng = np.random.default_rng(seed)
    T = 0.3
    for A, B, _ in (plant, repeated):
        u_of = _random_inputs(rng, B.shape[1], -5, 5)
        x0 = rng.normal(size=A.shape[0])
        d = discretize_delayed(A, B, T, tau_over_T * T)
        ref = _simulate_ivp(A, B, T, tau_over_T * T, x0, u_of, 3)
        scale = max(1.0, float(np.max(np.abs(ref))))
        assert np.max(np.abs(_recursion(d, x0, u_of, 3) - ref)) <= IVP_RTOL * scale
        assert np.max(np.abs(d.B0 + d.B1 - d.BT)) <= 1e-13 * max(1.0, float(np.max(np.abs(d.BT))))


@pytest.mark.properties
@pytest.mark.paper("fan")
@settings(max_examples=max(10, settings().max_examples))
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 5),
    m_in=st.integers(1, 3),
    tau_over_T=st.floats(0.0, 4.0),
    T=st.floats(1e-3, 2.0),
)
def test_B0_plus_B1_equals_BT(seed: int, n: int, m_in: int, tau_over_T: float, T: float) -> None:
    """Fan et al. eq. (9): B0(tau) + B1(tau) = B_T, independent of the delay."""
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    B = rng.normal(size=(n, m_in))
    d = discretize_delayed(A, B, T, tau_over_T * T)
    # each of B0, B1, BT comes from an expm of norm <= e^{||A|| T} ||B|| T; round-off ~1e-14
    # relative to that scale
    scale = max(1.0, float(np.exp(np.linalg.norm(A, 2) * T) * np.linalg.norm(B, 2) * T))
    assert np.max(np.abs(d.B0 + d.B1 - d.BT)) <= 1e-13 * scale
    assert 0.0 <= d.tau_frac <= T
    assert (d.m == 1 and d.tau <= T) or ((d.m - 1) * T < d.tau <= d.m * T * (1 + 1e-15))


@pytest.mark.properties
@pytest.mark.paper("fan")
@pytest.mark.parametrize("name", sorted(EXAMPLE_PLANTS))
def test_tau_zero_matches_python_control_zoh(name: str) -> None:
    """Fan et al. eq. (9) at tau = 0: (A_d, B_T) equals python-control's sample_system(method='zoh')."""
    A, B = EXAMPLE_PLANTS[name]
    T = 0.01
    sys_c = control.ss(A, B, np.eye(A.shape[0]), np.zeros((A.shape[0], B.shape[1])))
    sys_d = control.sample_system(sys_c, T, method="zoh")
    d = discretize_delayed(A, B, T, 0.0)
    Ad, BT, Gd = discretize(A, B, T)
    # both compute the same matrix exponential (scipy expm); agreement to 1e-13 relative
    assert np.allclose(d.Ad, sys_d.A, rtol=1e-13, atol=1e-15)
    assert np.allclose(d.BT, sys_d.B, rtol=1e-13, atol=1e-15)
    assert np.allclose(d.B0, sys_d.B, rtol=1e-13, atol=1e-15)
    assert np.all(d.B1 == 0.0)
    assert np.array_equal(Ad, d.Ad) and np.allclose(BT, d.BT, rtol=1e-14, atol=0) and Gd is None


def test_scalar_closed_form() -> None:
    """Fan et al. eq. (8) for a scalar plant: B0 = (e^{a(T-tau)} - 1)/a b, B1 = e^{a(T-tau)}(e^{a tau} - 1)/a b."""
    a, b, T, tau = -2.0, 3.0, 0.5, 0.2
    d = discretize_delayed([[a]], [[b]], T, tau)
    assert d.Ad[0, 0] == pytest.approx(np.exp(a * T), rel=1e-15)
    assert d.B0[0, 0] == pytest.approx(np.expm1(a * (T - tau)) / a * b, rel=1e-14)
    assert d.B1[0, 0] == pytest.approx(np.exp(a * (T - tau)) * np.expm1(a * tau) / a * b, rel=1e-14)


def test_B1_keeps_relative_accuracy_for_tiny_delay() -> None:
    """B1(tau) ~ tau e^{AT} B for tau -> 0 is computed without cancellation against B_T."""
    A, B = EXAMPLE_PLANTS["complex_pair_unstable"]
    T, tau = 0.5, 1e-12
    d = discretize_delayed(A, B, T, tau)
    approx = tau * discretize_delayed(A, B, T, 0.0).Ad @ B
    # B1 = int_{T-tau}^T e^{As} ds B = tau e^{AT} B (1 + O(tau ||A||)); 1e-9 relative is
    # far above O(1e-12) but far below what B_T - B0 would give (~1e-16/1e-12 = 1e-4)
    assert np.allclose(d.B1, approx, rtol=1e-9, atol=0)


def test_double_integrator_exact() -> None:
    """Jordan block (non-diagonalisable A): B0 = [(T-tau)^2/2, T-tau], B_T = [T^2/2, T]."""
    d = discretize_delayed([[0, 1], [0, 0]], [[0], [1]], T=0.3, tau=0.1)
    assert np.allclose(d.B0.ravel(), [0.2**2 / 2, 0.2], rtol=1e-14)
    assert np.allclose(d.BT.ravel(), [0.3**2 / 2, 0.3], rtol=1e-14)
    assert np.allclose(d.Ad, [[1, 0.3], [0, 1]], rtol=1e-15)


@pytest.mark.parametrize(
    ("tau", "T", "m", "frac"),
    [
        (0.0, 0.01, 1, 0.0),
        (0.004, 0.01, 1, 0.004),
        (0.01, 0.01, 1, 0.01),
        (0.015, 0.01, 2, 0.005),
        (0.02, 0.01, 2, 0.01),
        (0.07, 0.01, 7, 0.01),  # 0.07/0.01 = 7.000000000000001 in floating point: snapped
        (0.03, 0.01, 3, 0.01),  # 0.03/0.01 = 2.9999999999999996: snapped
        (0.0305, 0.01, 4, 0.0005),
    ],
)
def test_delay_case_boundaries(tau: float, T: float, m: int, frac: float) -> None:
    """Case boundaries: m = 1 on [0, T], case m on ((m-1)T, mT]; near-integer tau/T is snapped."""
    mm, ff = delay_case(tau, T)
    assert mm == m
    assert ff == pytest.approx(frac, rel=1e-9, abs=1e-18)


def test_boundary_tau_equals_mT_is_the_same_trajectory_as_next_case() -> None:
    """At tau = mT, model m with tau' = T (B0 = 0) and model m+1 with tau' = 0 give x(k+1) = Ad x + B_T u(k-m)."""
    A, B = EXAMPLE_PLANTS["robot_like_zero"]
    T = 0.01
    d = discretize_delayed(A, B, T, 2 * T)
    assert d.m == 2 and d.tau_frac == T
    assert np.max(np.abs(d.B0)) == 0.0  # expm of the zero matrix is exactly I
    assert np.allclose(d.B1, d.BT, rtol=1e-13, atol=0)
    # the solve_ivp reference at tau = 2T (input switches exactly at the sampling instants)
    rng = np.random.default_rng(7)
    u_of = _random_inputs(rng, 2, -4, 8)
    x0 = rng.normal(size=3)
    ref = _simulate_ivp(A, B, T, 2 * T, x0, u_of, 6)
    assert np.allclose(_recursion(d, x0, u_of, 6), ref, rtol=0, atol=IVP_RTOL * np.max(np.abs(ref)))


def test_zoh_integral_block_exponential() -> None:
    """Van Loan: expm([[A, B], [0, 0]] h) gives (e^{Ah}, int_0^h e^{As} ds B)."""
    A = np.array([[0.0, 1.0], [-4.0, 0.0]])  # rotation-like, eigenvalues +-2i
    B = np.array([[0.0], [1.0]])
    h = 0.7
    Phi, Gam = zoh_integral(A, B, h)
    # int_0^h e^{As} ds B for x'' = -4x driven by a unit input: [(1-cos 2h)/4, sin(2h)/2]
    assert np.allclose(Gam.ravel(), [(1 - np.cos(2 * h)) / 4, np.sin(2 * h) / 2], rtol=1e-14)
    assert np.allclose(
        Phi, [[np.cos(2 * h), np.sin(2 * h) / 2], [-2 * np.sin(2 * h), np.cos(2 * h)]]
    )


def test_result_is_read_only() -> None:
    """The frozen dataclass also freezes its arrays, so a cached discretisation cannot be mutated."""
    d = discretize_delayed([[-1.0]], [[1.0]], 1.0, 0.5)
    with pytest.raises(ValueError):
        d.B0[0, 0] = 1.0


# ---------------------------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(T=0.0, tau=0.0), "T must be > 0"),
        (dict(T=-1.0, tau=0.0), "T must be > 0"),
        (dict(T=float("nan"), tau=0.0), "T must be finite"),
        (dict(T=1.0, tau=-0.1), "tau must be >= 0"),
        (dict(T=1.0, tau=float("inf")), "tau must be finite"),
    ],
)
def test_bad_period_or_delay(kwargs: dict[str, float], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        discretize_delayed([[-1.0]], [[1.0]], **kwargs)


def test_bad_matrices() -> None:
    with pytest.raises(ValueError, match="A must be square"):
        discretize_delayed(np.ones((2, 3)), np.ones((2, 1)), 1.0, 0.0)
    with pytest.raises(ValueError, match="B must have 2 rows"):
        discretize_delayed(np.eye(2), np.ones((3, 1)), 1.0, 0.0)
    with pytest.raises(ValueError, match="G must have 2 rows"):
        discretize_delayed(np.eye(2), np.ones((2, 1)), 1.0, 0.0, G=np.ones((1, 1)))
    with pytest.raises(ValueError, match="A contains NaN"):
        discretize_delayed([[np.nan]], [[1.0]], 1.0, 0.0)
    with pytest.raises(ValueError, match="B contains inf"):
        discretize([[0.0]], [[np.inf]], 1.0)
    with pytest.raises(ValueError, match="B must be a 2-D matrix"):
        discretize(np.eye(2), np.ones(2), 1.0)
    with pytest.raises(ValueError, match="h must be >= 0"):
        zoh_integral([[0.0]], [[1.0]], -1.0)
    with pytest.raises(ValueError, match="without G"):
        discretize_delayed([[-1.0]], [[1.0]], 1.0, 0.5).step([1.0], [0.0], [0.0], w=[1.0])


# ---------------------------------------------------------------------------------------------
# the noise input G, one step by hand, argument messages
# ---------------------------------------------------------------------------------------------


def test_noise_input_closed_form_scalar() -> None:
    """Scalar plant a = -2, b = 3, g = 0.5, T = 0.5: Gd = (e^{aT} - 1)/a g and BT = (e^{aT} - 1)/a b,
    from discretize and from discretize_delayed (any delay: Gd does not depend on it)."""
    a, b, g, T = -2.0, 3.0, 0.5, 0.5
    phi = np.expm1(a * T) / a
    Ad, BT, Gd = discretize([[a]], [[b]], T, G=[[g]])
    assert Gd is not None
    assert Ad[0, 0] == pytest.approx(np.exp(a * T), rel=1e-15)
    assert BT[0, 0] == pytest.approx(phi * b, rel=1e-14)
    assert Gd[0, 0] == pytest.approx(phi * g, rel=1e-14)
    for tau in (0.0, 0.2, 0.7):
        d = discretize_delayed([[a]], [[b]], T, tau, G=[[g]])
        assert (d.T, d.tau, d.m) == (T, tau, 1 if tau <= T else 2)
        assert d.tau_frac == pytest.approx(tau if tau <= T else tau - T, rel=1e-15)
        assert d.Gd is not None and d.Gd[0, 0] == pytest.approx(phi * g, rel=1e-14)
        assert d.BT[0, 0] == pytest.approx(phi * b, rel=1e-14)
    # two noise channels and two inputs: the split of the stacked [B, G] integral by columns
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    G2 = np.array([[1.0, 0.0], [0.0, 2.0]])
    _, BT2, Gd2 = discretize(A, B, 0.3, G=G2)
    # double integrator: int_0^T e^{As} ds = [[T, T^2/2], [0, T]]
    Phi = np.array([[0.3, 0.045], [0.0, 0.3]])
    np.testing.assert_allclose(BT2, Phi @ B, rtol=1e-14)
    np.testing.assert_allclose(Gd2, Phi @ G2, rtol=1e-14)
    with pytest.raises(ValueError, match="^G must have 2 rows"):
        discretize(A, B, 0.3, G=np.ones((3, 1)))
    with pytest.raises(ValueError, match="^T must be > 0, got 0.0"):
        discretize(A, B, 0.0)


def test_step_by_hand_and_its_messages() -> None:
    """step(x, u_new, u_old, w) = Ad x + B0 u_new + B1 u_old + Gd w; each vector is named when
    it has the wrong length or a NaN, and lists of integers are accepted."""
    d = discretize_delayed([[-2.0]], [[3.0]], 0.5, 0.2, G=[[0.5]])
    x, un, uo, w = 2.0, -1.0, 4.0, 3.0
    exp = d.Ad[0, 0] * x + d.B0[0, 0] * un + d.B1[0, 0] * uo + d.Gd[0, 0] * w  # type: ignore[index]
    out = d.step([2], [-1], [4], [3])
    assert out.dtype == np.float64 and out.shape == (1,)
    assert out[0] == pytest.approx(exp, rel=1e-15)
    assert d.step([x], [un], [uo])[0] == pytest.approx(exp - d.Gd[0, 0] * w, rel=1e-15)  # type: ignore[index]
    for kw, name in (
        (dict(x=[1.0, 2.0]), "x"),
        (dict(u_new=[1.0, 2.0]), "u_new"),
        (dict(u_old=[1.0, 2.0]), "u_old"),
        (dict(w=[1.0, 2.0]), "w"),
    ):
        args = dict(x=[x], u_new=[un], u_old=[uo], w=[w]) | kw
        with pytest.raises(ValueError, match=f"^{name} must have length 1, got length 2"):
            d.step(**args)
    with pytest.raises(ValueError, match="^x contains NaN"):
        d.step([np.nan], [un], [uo])
    with pytest.raises(ValueError, match="^w given but the discretisation was built without G"):
        discretize_delayed([[-1.0]], [[1.0]], 1.0, 0.5).step([1.0], [0.0], [0.0], w=[1.0])


def test_delay_case_snapping_tolerance_is_16_eps() -> None:
    """tau/T within 16 eps (relative) of an integer is snapped to it; just outside it is not.

    T = 1 and q = 7 + k ulp (ulp = 4 eps on [4, 8)): 16 eps q = 112 eps = 28 ulps, so k = 28 is
    snapped (case 7, tau' = T) and k = 29 is case 8 with tau' = 29 ulps (exact arithmetic)."""
    eps = np.finfo(float).eps
    assert delay_case(7.0 + 28 * 4 * eps, 1.0) == (7, 1.0)
    m, frac = delay_case(7.0 + 29 * 4 * eps, 1.0)
    assert m == 8 and frac == 29 * 4 * eps
    # from below: q = 3 - k ulp (ulp = 2 eps on [2, 4)), 16 eps q is just under 48 eps = 24 ulps
    # (q < 3): k = 23 is snapped up (case 3 with tau' = T), k = 24 is not (case 3 with
    # tau' = q - 2 = 1 - 48 eps, exact)
    assert delay_case(3.0 - 23 * 2 * eps, 1.0) == (3, 1.0)
    assert delay_case(3.0 - 24 * 2 * eps, 1.0) == (3, 1.0 - 24 * 2 * eps)
    # the first multiple is snapped too: tau/T = 1 + 4 eps (<= 16 eps) is case 1 with tau' = T,
    # not case 2 with tau' = 4 eps; 1 + 40 eps is case 2 (ulp = eps on [1, 2): exact)
    assert delay_case(1.0 + 4 * eps, 1.0) == (1, 1.0)
    assert delay_case(1.0 + 40 * eps, 1.0) == (2, 40 * eps)
    # a fractional delay of exactly 1.0 (T = 2, tau = 3: case 2 with tau' = 1) is kept as it is
    assert delay_case(3.0, 2.0) == (2, 1.0)
