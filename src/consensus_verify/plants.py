"""Agent models built from their physics: linear plants of the papers' examples, as functions.

A *plant* here is the LTI agent ``x' = A x + B u + G xi, y = C x`` of a consensus
example (Fan et al., eq. (1)), or the Lur'e agent ``x' = A x + H phi(x) + B u,
y = C x`` (Arsal et al. (2024), eq. (1)).  The builders take the *physical*
parameters and derive the matrices, so that a reproduction states which
parameter values it chose (and why) instead of hard-coding matrices; the numbers
themselves are data of the reproduction, never of this module.

What is here
------------
* :func:`differential_drive_robot` -- the two-wheeled differential-drive robot
  of Fan et al., eqs. (32)-(33) (after Liu et al., 2009), from its Newton-Euler
  equations: state ``[v, theta, omega]`` (linear velocity, azimuth, angular
  velocity), inputs ``[u_l, u_r]`` (left/right wheel drive);
  :func:`differential_drive_coefficients` gives the four lumped coefficients
  and :func:`friction_for_yaw_damping` inverts the yaw damping for the
  friction factor ``c``.
* :func:`auv_double_integrator` -- the linear part of the AUV of Arsal et al.
  (2024), eq. (1) with the matrices of their Sec. 4: a ``dim``-dimensional
  double integrator (position, velocity), drag entering like the input
  (``H = B``), position output.
* :func:`open_loop_limit` / :func:`steady_state_projector` -- where ``e^{At} x``
  goes when every nonzero eigenvalue of ``A`` is stable and ``0`` is
  semisimple.  For a *balanced* graph with a common sampling/loss event the
  network mean follows the open loop (``1^T L = 0``), so this is the consensus
  value of such a network (Fan et al.'s "consensus azimuth 2.3", see
  :func:`differential_drive_robot`).

Derivation of the robot (Fan et al., eqs. (32), (33))
----------------------------------------------------
Wheels (rotation angles ``phi_l, phi_r``, drive gain ``k``, viscous friction
``c``, ground reaction forces ``F_l, F_r`` at radius ``r``)::

    I_w phi_l'' = k u_l - c phi_l' - r F_l,      I_w phi_r'' = k u_r - c phi_r' - r F_r;

body (mass ``M``, yaw inertia ``I_v``, half track ``l``)::

    M v' = F_l + F_r,                            I_v omega' = l (F_r - F_l);

rolling without slipping::

    v = r (phi_r' + phi_l') / 2,                 omega = r (phi_r' - phi_l') / (2 l),
    theta' = omega.

Adding the wheel equations and eliminating ``F_l + F_r = M v'`` gives
``(M r^2 + 2 I_w) v' = k r (u_l + u_r) - 2 c v``; subtracting them and
eliminating ``F_r - F_l = I_v omega' / l`` gives
``(I_v r^2 + 2 I_w l^2) omega' = k r l (u_r - u_l) - 2 c l^2 omega``.  Hence

.. math::

    A = \\begin{bmatrix} -a & 0 & 0 \\\\ 0 & 0 & 1 \\\\ 0 & 0 & -b \\end{bmatrix},\\quad
    B = \\begin{bmatrix} \\beta_v & \\beta_v \\\\ 0 & 0 \\\\ -\\beta_\\omega & \\beta_\\omega \\end{bmatrix},
    \\quad C = I_3,

with :math:`a = 2c/(M r^2 + 2 I_w)`, :math:`b = 2 c l^2/(I_v r^2 + 2 I_w l^2)`,
:math:`\\beta_v = k r/(M r^2 + 2 I_w)`, :math:`\\beta_\\omega = k r l/(I_v r^2 + 2 I_w l^2)`.
The sign convention (``omega > 0`` when the right wheel is faster) and the input
order are choices; the structure is what the OCR of eqs. (32)-(33) shows (the
groups ``M r^2 + 2 I_w``, ``I_v r^2 + 2 I_w l^2``, ``2c``, ``2 c l^2``).

``A`` has the eigenvalues ``-a, 0, -b``; ``w = (0, 1, 1/b)`` is a left null
vector (``w^T A = 0``), so ``theta + omega / b`` is conserved by the open loop
and :func:`open_loop_limit` of ``(v, theta, omega)`` is
``(0, theta + omega/b, 0)`` for ``a, b > 0``.

Examples
--------
>>> robot = differential_drive_robot(M=5.0, I_v=0.5, I_w=0.005, r=0.1, l=0.25, k=1.0, c=0.048)
>>> [round(float(x), 4) for x in (-robot.A[0, 0], -robot.A[2, 2], robot.B[0, 0], robot.B[2, 1])]
[1.6, 1.0667, 1.6667, 4.4444]
>>> [round(float(x), 4) for x in open_loop_limit(robot.A, [2.2, 0.8, 1.6])]
[0.0, 2.3, 0.0]
"""

from __future__ import annotations

from typing import Literal, NamedTuple

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from ._validation import FloatArray, as_square_matrix, as_vector, check_positive

__all__ = [
    "LinearPlant",
    "LurePlant",
    "DifferentialDriveCoefficients",
    "differential_drive_coefficients",
    "differential_drive_robot",
    "friction_for_yaw_damping",
    "auv_double_integrator",
    "steady_state_projector",
    "open_loop_limit",
]

#: Relative tolerance (w.r.t. ``max(1, ||A||)``) below which an eigenvalue counts as zero in
#: :func:`steady_state_projector`.  ``A`` built from physical data has round-off
#: ~1e-16 ||A|| in its eigenvalues; 1e-10 separates those from a genuinely slow mode.
ZERO_EIG_RTOL = 1e-10


class LinearPlant(NamedTuple):
    """``x' = A x + B u + G xi``, ``y = C x`` (Fan et al., eq. (1)); unpacks as ``A, B, C, G``."""

    A: FloatArray
    B: FloatArray
    C: FloatArray
    G: FloatArray


class LurePlant(NamedTuple):
    """``x' = A x + H phi(x) + B u``, ``y = C x`` (Arsal et al. (2024), eq. (1)); unpacks as ``A, B, C, H``."""

    A: FloatArray
    B: FloatArray
    C: FloatArray
    H: FloatArray


class DifferentialDriveCoefficients(NamedTuple):
    """The lumped coefficients of the robot: ``v' = -a v + beta_v (u_l + u_r)``,
    ``omega' = -b omega + beta_omega (u_r - u_l)`` (Fan et al., eq. (33))."""

    a: float
    b: float
    beta_v: float
    beta_omega: float


def _robot_params(
    M: float, I_v: float, I_w: float, r: float, l: float
) -> tuple[float, float, float, float, float]:
    return (
        check_positive(M, "M (robot mass)"),
        check_positive(I_v, "I_v (yaw moment of inertia)"),
        check_positive(I_w, "I_w (wheel moment of inertia)", allow_zero=True),
        check_positive(r, "r (wheel radius)"),
        check_positive(l, "l (half track: wheel to centre distance)"),
    )


def differential_drive_coefficients(
    M: float, I_v: float, I_w: float, r: float, l: float, k: float, c: float
) -> DifferentialDriveCoefficients:
    """``(a, b, beta_v, beta_omega)`` of the differential-drive robot (Fan et al., eqs. (32)-(33)).

    ``a = 2c/(M r^2 + 2 I_w)``, ``b = 2 c l^2/(I_v r^2 + 2 I_w l^2)``,
    ``beta_v = k r/(M r^2 + 2 I_w)``, ``beta_omega = k r l/(I_v r^2 + 2 I_w l^2)``
    (derivation in the module docstring).  ``M, I_v, r, l, k > 0``;
    ``I_w >= 0`` (massless wheels allowed) and ``c >= 0`` (no friction: ``a = b = 0``).
    Raises ``ValueError`` naming a non-positive, NaN or infinite parameter.
    """
    Mm, Iv, Iw, rr, ll = _robot_params(M, I_v, I_w, r, l)
    kk = check_positive(k, "k (drive gain)")
    cc = check_positive(c, "c (viscous friction factor)", allow_zero=True)
    m_v = Mm * rr**2 + 2.0 * Iw
    m_w = Iv * rr**2 + 2.0 * Iw * ll**2
    return DifferentialDriveCoefficients(
        a=2.0 * cc / m_v,
        b=2.0 * cc * ll**2 / m_w,
        beta_v=kk * rr / m_v,
        beta_omega=kk * rr * ll / m_w,
    )


def friction_for_yaw_damping(b: float, M: float, I_v: float, I_w: float, r: float, l: float) -> float:
    """The friction factor ``c`` for which the yaw damping of the robot is ``b``.

    Inverts ``b = 2 c l^2/(I_v r^2 + 2 I_w l^2)`` (Fan et al., eq. (33)):
    ``c = b (I_v r^2 + 2 I_w l^2)/(2 l^2)``.  ``M`` is validated but does not
    enter (it only scales the linear-velocity channel).

    >>> round(friction_for_yaw_damping(16 / 15, M=5, I_v=0.5, I_w=0.005, r=0.1, l=0.25), 6)
    0.048
    """
    bb = check_positive(b, "b (yaw damping)", allow_zero=True)
    _, Iv, Iw, rr, ll = _robot_params(M, I_v, I_w, r, l)
    return float(bb * (Iv * rr**2 + 2.0 * Iw * ll**2) / (2.0 * ll**2))


def differential_drive_robot(
    M: float,
    I_v: float,
    I_w: float,
    r: float,
    l: float,
    k: float,
    c: float,
    *,
    disturbance: Literal["acceleration", "body"] = "acceleration",
) -> LinearPlant:
    """The differential-drive robot (Fan et al., eqs. (32)-(33)) as ``(A, B, C, G)``.

    State ``x = [v, theta, omega]``, input ``u = [u_l, u_r]``, output ``y = x``
    (``C = I_3``); ``A``, ``B`` from the Newton-Euler derivation of the module
    docstring.  ``G`` maps the two noise channels into the state:

    * ``disturbance="acceleration"`` (default): ``xi`` are disturbance
      accelerations of ``v`` and ``omega``, ``G = [[1, 0], [0, 0], [0, 1]]``;
    * ``disturbance="body"``: ``xi = [force, torque]`` acting on the body
      (``M v' = F_l + F_r + xi_1``, ``I_v omega' = l (F_r - F_l) + xi_2``), which
      the same elimination maps to ``G = diag-like(r^2/(M r^2 + 2 I_w),
      r^2/(I_v r^2 + 2 I_w l^2))``.

    The paper's ``G`` is unreadable; both are physical readings of "environmental
    noise" acting on the motion.  Parameters as in
    :func:`differential_drive_coefficients`.
    """
    co = differential_drive_coefficients(M, I_v, I_w, r, l, k, c)
    A = np.array([[-co.a, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -co.b]])
    B = np.array([[co.beta_v, co.beta_v], [0.0, 0.0], [-co.beta_omega, co.beta_omega]])
    if disturbance == "acceleration":
        gv = gw = 1.0
    elif disturbance == "body":
        Mm, Iv, Iw, rr, ll = _robot_params(M, I_v, I_w, r, l)
        gv = rr**2 / (Mm * rr**2 + 2.0 * Iw)
        gw = rr**2 / (Iv * rr**2 + 2.0 * Iw * ll**2)
    else:
        raise ValueError(f"disturbance must be 'acceleration' or 'body', got {disturbance!r}")
    G = np.array([[gv, 0.0], [0.0, 0.0], [0.0, gw]])
    return LinearPlant(A, B, np.eye(3), G)


def auv_double_integrator(dim: int = 3) -> LurePlant:
    """The linear part of the AUV of Arsal et al. (2024), eq. (1) (matrices of their Sec. 4).

    A point mass in ``dim`` dimensions: ``x = [d; v]`` (positions, velocities),
    ``A = [[0, I], [0, 0]]``, ``B = H = [0; I]`` (input and drag act on the
    accelerations), ``C = [I, 0]`` (positions measured only).  The paper's
    drag is ``phi(x) = -k v^3`` componentwise (cubic; see
    :mod:`consensus_verify.nonlinear`); ``dim = 3`` is their example.

    >>> p = auv_double_integrator(1)
    >>> p.A.tolist(), p.B.tolist(), p.C.tolist()
    ([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]])
    """
    if isinstance(dim, bool) or not isinstance(dim, int | np.integer) or int(dim) < 1:
        raise ValueError(f"dim must be an integer >= 1, got {dim!r}")
    d = int(dim)
    eye, zero = np.eye(d), np.zeros((d, d))
    A = np.block([[zero, eye], [zero, zero]])
    B = np.vstack([zero, eye])
    C = np.hstack([eye, zero])
    return LurePlant(A, B, C, B.copy())


def steady_state_projector(A: ArrayLike) -> FloatArray:
    """The projector ``Pi = lim_{t -> inf} e^{At}`` (spectral projector onto ``ker A`` along ``range A``).

    Exists iff every nonzero eigenvalue of ``A`` has negative real part and the
    eigenvalue ``0`` (if any) is semisimple.  With ``V`` a basis of ``ker A`` and
    ``W`` one of the left null space, ``Pi = V (W^T V)^{-1} W^T`` (``W^T V`` is
    invertible exactly when ``0`` is semisimple).  ``Pi = 0`` for a Hurwitz ``A``.

    Raises ``ValueError`` if the limit does not exist: an eigenvalue with
    ``Re >= 0`` other than ``0`` (named), or a Jordan block at ``0`` (``e^{At}``
    grows polynomially).  Zero means ``|lambda| <= ZERO_EIG_RTOL max(1, ||A||)``.
    """
    Am = as_square_matrix(A, "A")
    n = Am.shape[0]
    scale = max(1.0, float(np.linalg.norm(Am, 2)))
    tol = ZERO_EIG_RTOL * scale
    eig = np.linalg.eigvals(Am)
    zero = np.abs(eig) <= tol
    bad = eig[(~zero) & (eig.real >= -tol)]
    if bad.size:
        raise ValueError(
            f"e^(At) has no limit: A has the eigenvalue(s) {np.round(bad, 8).tolist()} with "
            "Re >= 0 other than 0"
        )
    nz = int(np.count_nonzero(zero))
    if nz == 0:
        return np.zeros((n, n))
    V = scipy.linalg.null_space(Am, rcond=tol / scale)
    W = scipy.linalg.null_space(Am.T, rcond=tol / scale)
    if V.shape[1] != nz or W.shape[1] != nz:
        raise ValueError(
            f"e^(At) has no limit: the eigenvalue 0 has algebraic multiplicity {nz} but "
            f"geometric multiplicity {V.shape[1]} (a Jordan block: e^(At) grows like t)"
        )
    WV = W.T @ V
    if np.linalg.cond(WV) > 1e8:
        raise ValueError("e^(At) has no limit: the eigenvalue 0 is (numerically) defective")
    return np.asarray(V @ np.linalg.solve(WV, W.T), dtype=float)


def open_loop_limit(A: ArrayLike, x0: ArrayLike) -> FloatArray:
    """``lim_{t -> inf} e^{At} x0`` (:func:`steady_state_projector` applied to ``x0``).

    For consensus over a balanced digraph (``1^T L = 0``) with every agent using the
    same sampling, delay and loss event, ``sum_i u_i = 0``, so the agents' mean
    follows the open loop exactly, also in the sampled model
    (``mean x(k+1) = e^{AT} mean x(k)``); if the agents reach consensus, their
    common limit is ``open_loop_limit(A, mean_i x_i(0))``.  For the robot of
    Fan et al. this is ``(0, mean theta0 + mean omega0 / b, 0)``.
    """
    Pi = steady_state_projector(A)
    x = as_vector(x0, "x0", size=Pi.shape[0])
    return np.asarray(Pi @ x, dtype=float)
