"""Tests of consensus_verify.plants: agent models from their physics.

* the differential-drive robot (Fan et al., eqs. (32)-(33)) against the Newton-Euler
  equations themselves, solved numerically as a linear system for the accelerations
  (wheel torques, ground forces, body motion, rolling constraints) -- an independent
  route to ``x' = A x + B u + G xi`` that does not use the closed-form coefficients;
* the left null vector ``w = (0, 1, 1/b)`` and the consensus azimuth it fixes;
* the AUV double integrator (Arsal et al. (2024), eq. (1), Sec. 4);
* the steady-state projector ``lim e^{At}`` on random plants, and every refusal.
"""

from __future__ import annotations

import control
import numpy as np
import pytest
import scipy.linalg
from hypothesis import given
from hypothesis import strategies as st

from consensus_verify.plants import (
    auv_double_integrator,
    differential_drive_coefficients,
    differential_drive_robot,
    friction_for_yaw_damping,
    open_loop_limit,
    steady_state_projector,
)

# Physical parameters of a wheeled robot, from toy to heavy (SI units).
PARAMS = st.fixed_dictionaries(
    {
        "M": st.floats(0.5, 50.0),
        "I_v": st.floats(0.01, 5.0),
        "I_w": st.floats(0.0, 0.1),
        "r": st.floats(0.02, 0.5),
        "l": st.floats(0.05, 1.0),
        "k": st.floats(0.1, 10.0),
        "c": st.floats(0.0, 2.0),
    }
)
FINITE = st.floats(-5.0, 5.0)


def _newton_euler_rates(p: dict[str, float], v: float, omega: float, u: np.ndarray, xi_body: np.ndarray) -> np.ndarray:
    """(v', theta', omega') from the wheel, body and rolling equations, solved as a 6x6 linear system.

    Unknowns y = [phi_l'', phi_r'', F_l, F_r, v', omega'];  body disturbances xi_body = [force, torque].
    """
    M, Iv, Iw, r, l, k, c = (p[n] for n in ("M", "I_v", "I_w", "r", "l", "k", "c"))
    dphi_r = (v + l * omega) / r  # rolling without slipping
    dphi_l = (v - l * omega) / r
    S = np.array(
        [
            [Iw, 0.0, r, 0.0, 0.0, 0.0],  # I_w phi_l'' = k u_l - c phi_l' - r F_l
            [0.0, Iw, 0.0, r, 0.0, 0.0],  # I_w phi_r'' = k u_r - c phi_r' - r F_r
            [0.0, 0.0, -1.0, -1.0, M, 0.0],  # M v' = F_l + F_r + xi_F
            [0.0, 0.0, l, -l, 0.0, Iv],  # I_v omega' = l (F_r - F_l) + xi_tau
            [-r / 2, -r / 2, 0.0, 0.0, 1.0, 0.0],  # v' = r (phi_r'' + phi_l'')/2
            [r / (2 * l), -r / (2 * l), 0.0, 0.0, 0.0, 1.0],  # omega' = r (phi_r'' - phi_l'')/(2l)
        ]
    )
    rhs = np.array([k * u[0] - c * dphi_l, k * u[1] - c * dphi_r, xi_body[0], xi_body[1], 0.0, 0.0])
    y = np.linalg.solve(S, rhs)
    return np.array([y[4], omega, y[5]])


@pytest.mark.properties
@pytest.mark.paper("fan")
@given(PARAMS, FINITE, FINITE, FINITE, FINITE, FINITE, FINITE, FINITE)
def test_robot_matrices_solve_the_newton_euler_equations(
    p: dict[str, float], v: float, theta: float, omega: float, ul: float, ur: float, xf: float, xt: float
) -> None:
    """Fan et al. (32)-(33): A x + B u + G xi equals the Newton-Euler accelerations (wheels, body, rolling)."""
    u = np.array([ul, ur])
    x = np.array([v, theta, omega])
    expected = _newton_euler_rates(p, v, omega, u, np.array([xf, xt]))
    body = differential_drive_robot(**p, disturbance="body")
    got = body.A @ x + body.B @ u + body.G @ np.array([xf, xt])
    # the 6x6 solve has condition number <= ~1e7 over these parameter ranges: relative error ~1e-9
    scale = max(1.0, float(np.abs(expected).max()))
    assert np.allclose(got, expected, rtol=0, atol=1e-8 * scale)
    # acceleration disturbances add to v' and omega' directly; A and B do not depend on the reading
    acc = differential_drive_robot(**p)
    assert np.array_equal(acc.A, body.A) and np.array_equal(acc.B, body.B)
    assert np.array_equal(acc.G, np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]]))
    assert np.array_equal(acc.C, np.eye(3))


@pytest.mark.properties
@pytest.mark.paper("fan")
@given(PARAMS.filter(lambda p: p["c"] > 1e-3), FINITE, FINITE, FINITE)
def test_robot_consensus_azimuth_is_theta_plus_omega_over_b(p: dict[str, float], v: float, theta: float, omega: float) -> None:
    """w = (0, 1, 1/b) is a left null vector of A, and lim e^{At} x = (0, theta + omega/b, 0) (the 2.3 invariant)."""
    plant = differential_drive_robot(**p)
    co = differential_drive_coefficients(**p)
    w = np.array([0.0, 1.0, 1.0 / co.b])
    assert np.allclose(w @ plant.A, 0.0, atol=1e-12 * max(1.0, float(np.abs(plant.A).max())))
    assert sorted(np.linalg.eigvals(plant.A).real) == pytest.approx(sorted([-co.a, 0.0, -co.b]), abs=1e-12)
    lim = open_loop_limit(plant.A, [v, theta, omega])
    assert lim == pytest.approx([0.0, theta + omega / co.b, 0.0], abs=1e-9 * (1 + abs(omega) / co.b))
    # independent check: the exponential itself at a time where e^{-min(a, b) t} < 1e-14
    t = 33.0 / min(co.a, co.b)
    assert scipy.linalg.expm(plant.A * t) @ [v, theta, omega] == pytest.approx(lim, abs=1e-9 * (1 + abs(omega) / co.b))


@given(PARAMS, st.floats(0.0, 5.0))
def test_friction_for_yaw_damping_inverts_b(p: dict[str, float], b: float) -> None:
    """c = friction_for_yaw_damping(b, ...) gives back exactly the yaw damping b."""
    geo = {k: p[k] for k in ("M", "I_v", "I_w", "r", "l")}
    c = friction_for_yaw_damping(b, **geo)
    assert differential_drive_coefficients(**geo, k=p["k"], c=c).b == pytest.approx(b, rel=1e-12, abs=1e-15)


def test_robot_placeholders_of_the_notes() -> None:
    """The notes' placeholders (section G) give a = 1.6, b = 16/15, beta_v = 5/3, beta_omega = 40/9."""
    co = differential_drive_coefficients(M=5.0, I_v=0.5, I_w=0.005, r=0.1, l=0.25, k=1.0, c=0.048)
    assert co == pytest.approx((1.6, 16 / 15, 5 / 3, 40 / 9), rel=1e-12)


def test_frictionless_robot_has_a_double_zero_and_no_limit() -> None:
    """c = 0: a = b = 0, theta'' = beta u is a Jordan block at 0 -> e^{At} has no limit (ValueError)."""
    plant = differential_drive_robot(M=5.0, I_v=0.5, I_w=0.005, r=0.1, l=0.25, k=1.0, c=0.0)
    assert np.all(np.linalg.eigvals(plant.A) == 0)
    with pytest.raises(ValueError, match="Jordan block"):
        open_loop_limit(plant.A, [1.0, 0.0, 1.0])


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(M=-1.0), "M \\(robot mass\\) must be > 0"),
        (dict(I_v=0.0), "I_v .* must be > 0"),
        (dict(I_w=-0.1), "I_w .* must be >= 0"),
        (dict(r=float("nan")), "r \\(wheel radius\\) must be finite"),
        (dict(l=float("inf")), "l .* must be finite"),
        (dict(k=0.0), "k \\(drive gain\\) must be > 0"),
        (dict(c=-0.01), "c \\(viscous friction factor\\) must be >= 0"),
        (dict(M="heavy"), "M \\(robot mass\\) must be a real number"),
    ],
)
def test_robot_bad_parameters(kwargs: dict[str, object], match: str) -> None:
    base: dict[str, object] = dict(M=5.0, I_v=0.5, I_w=0.005, r=0.1, l=0.25, k=1.0, c=0.048)
    base.update(kwargs)
    with pytest.raises(ValueError, match=match):
        differential_drive_robot(**base)  # type: ignore[arg-type]


def test_robot_bad_disturbance_and_damping() -> None:
    with pytest.raises(ValueError, match="disturbance must be 'acceleration' or 'body'"):
        differential_drive_robot(5.0, 0.5, 0.005, 0.1, 0.25, 1.0, 0.048, disturbance="wind")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="b \\(yaw damping\\) must be >= 0"):
        friction_for_yaw_damping(-1.0, 5.0, 0.5, 0.005, 0.1, 0.25)


# ---------------------------------------------------------------------------------------------
# the AUV
# ---------------------------------------------------------------------------------------------


@pytest.mark.paper("arsal2024")
@pytest.mark.parametrize("dim", [1, 2, 3, 4])
def test_auv_is_a_controllable_observable_double_integrator(dim: int) -> None:
    """Arsal et al. (2024), eq. (1) / Sec. 4: A = [[0, I], [0, 0]], B = H = [0; I], C = [I, 0]; (A,B) controllable, (A,C) observable."""
    p = auv_double_integrator(dim)
    n = 2 * dim
    assert p.A.shape == (n, n) and p.B.shape == (n, dim) and p.C.shape == (dim, n)
    assert np.array_equal(p.A @ p.A, np.zeros((n, n)))  # nilpotent of index 2: a double integrator
    assert np.array_equal(p.A[:dim, dim:], np.eye(dim)) and not np.any(p.A[dim:])
    assert np.array_equal(p.H, p.B) and p.H is not p.B  # drag enters like the input (separate copy)
    assert np.linalg.matrix_rank(control.ctrb(p.A, p.B)) == n
    assert np.linalg.matrix_rank(control.obsv(p.A, p.C)) == n
    # position measured: y = d, v = d'
    x = np.arange(1.0, n + 1.0)
    assert np.array_equal(p.C @ x, x[:dim]) and np.array_equal((p.A @ x)[:dim], x[dim:])


@pytest.mark.parametrize("dim", [0, -1, 2.5, True, "3"])
def test_auv_bad_dimension(dim: object) -> None:
    with pytest.raises(ValueError, match="dim must be an integer >= 1"):
        auv_double_integrator(dim)  # type: ignore[arg-type]


# ---------------------------------------------------------------------------------------------
# the steady-state projector
# ---------------------------------------------------------------------------------------------


@pytest.mark.properties
@given(
    n_zero=st.integers(0, 2),
    stable=st.lists(st.floats(0.2, 3.0), min_size=1, max_size=3),
    seed=st.integers(0, 2**32 - 1),
)
def test_projector_is_the_limit_of_the_exponential(n_zero: int, stable: list[float], seed: int) -> None:
    """Pi = lim e^{At}: idempotent, A Pi = Pi A = 0, rank = #zero eigenvalues, equal to e^{At} at large t."""
    rng = np.random.default_rng(seed)
    lam = np.array([0.0] * n_zero + [-s for s in stable])
    n = lam.size
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    S = Q @ np.diag(np.geomspace(1.0, 4.0, n))  # cond(S) = 4: well conditioned
    A = S @ np.diag(lam) @ np.linalg.inv(S)
    Pi = steady_state_projector(A)
    tol = 1e-9
    assert np.allclose(Pi @ Pi, Pi, atol=tol)
    assert np.allclose(A @ Pi, 0.0, atol=tol) and np.allclose(Pi @ A, 0.0, atol=tol)
    assert np.linalg.matrix_rank(Pi, tol=1e-6) == n_zero
    t = 40.0 / min(stable)  # e^{-40} ~ 4e-18 times cond(S)^2
    assert np.allclose(scipy.linalg.expm(A * t), Pi, atol=1e-8)


@pytest.mark.parametrize(
    "A, match",
    [
        (np.array([[0.0, 1.0], [-1.0, 0.0]]), "eigenvalue\\(s\\) .* Re >= 0 other than 0"),
        (np.array([[0.5, 0.0], [0.0, -1.0]]), "Re >= 0 other than 0"),
        (np.array([[0.0, 1.0], [0.0, 0.0]]), "Jordan block"),
        (np.array([[np.nan, 0.0], [0.0, -1.0]]), "A contains NaN"),
        (np.ones((2, 3)), "A must be square"),
    ],
)
def test_projector_refuses_when_no_limit_exists(A: np.ndarray, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        steady_state_projector(A)


def test_open_loop_limit_checks_the_vector() -> None:
    A = np.diag([0.0, -1.0])
    assert open_loop_limit(A, [2.0, 5.0]) == pytest.approx([2.0, 0.0])
    with pytest.raises(ValueError, match="x0 must have length 2"):
        open_loop_limit(A, [1.0, 2.0, 3.0])
    assert np.array_equal(steady_state_projector(-np.eye(3)), np.zeros((3, 3)))  # Hurwitz: Pi = 0
