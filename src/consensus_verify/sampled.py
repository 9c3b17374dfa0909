"""Exact zero-order-hold discretisation of a linear plant with an input delay.

The plant is

.. math::

    \\dot x(t) = A x(t) + B u(t - \\tau) + G w(t),

sampled with period ``T``; the controller output ``u(k)`` is computed at ``kT``
and held (zero-order hold) until the next sample reaches the actuator.  With a
constant (or per-period) delay ``tau`` the state at the sampling instants obeys
an exact difference equation (no approximation, no quadrature):

* **short delay** ``0 <= tau <= T`` (Fan et al., eqs. (8)-(9)): on
  ``[kT, kT + tau)`` the actuator still applies ``u(k-1)``, on
  ``[kT + tau, (k+1)T)`` it applies ``u(k)``, so

  .. math::

      x(k+1) = A_d x(k) + B_0(\\tau) u(k) + B_1(\\tau) u(k-1) + G_d w(k),

  with :math:`A_d = e^{AT}`, :math:`B_0(\\tau) = \\int_0^{T-\\tau} e^{As} ds\\, B`,
  :math:`B_1(\\tau) = \\int_{T-\\tau}^{T} e^{As} ds\\, B`,
  :math:`G_d = \\int_0^T e^{As} ds\\, G` and :math:`B_0 + B_1 = B_T = \\int_0^T e^{As} ds\\, B`.

* **long delay** ``(m-1)T < tau <= mT``, ``m >= 2`` (Fan et al., eq. (12)): with
  the fractional delay ``tau' = tau - (m-1)T``

  .. math::

      x(k+1) = A_d x(k) + B_0(\\tau') u(k-(m-1)) + B_1(\\tau') u(k-m) + G_d w(k).

Case boundaries (a decision of this module, documented here)
------------------------------------------------------------
The cases partition ``[0, inf)``: ``m = 1`` is the closed interval ``[0, T]``
and ``m >= 2`` is ``((m-1)T, mT]``.  Fan et al. state case B with the *open*
interval ``(m-1)T < tau < mT``; the right end ``tau = mT`` is included here
because both neighbouring models then describe the same trajectory: model ``m``
with ``tau' = T`` has ``B_0 = 0, B_1 = B_T`` (``x(k+1) = A_d x + B_T u(k-m)``),
and model ``m+1`` with ``tau' = 0`` has ``B_0 = B_T, B_1 = 0`` (the same
equation).  So ``tau = T`` is the short-delay case with ``B_0 = 0``, ``tau = 2T``
is case ``m = 2`` with ``tau' = T``, and so on.  A ``tau`` whose ratio ``tau/T``
is within ``16 eps`` (relative) of an integer ``q >= 1`` is snapped to ``q T``, so
that e.g. ``tau = 0.07, T = 0.01`` (``0.07/0.01 = 7.000000000000001`` in floating
point) is case ``m = 7`` with ``tau' = T``, not case 8 with ``tau' ~ 1e-18``.

Numerics
--------
All integrals come from one block matrix exponential each (Van Loan, 1978):

.. math::

    \\exp\\left(h \\begin{bmatrix} A & B \\\\ 0 & 0 \\end{bmatrix}\\right)
    = \\begin{bmatrix} e^{Ah} & \\int_0^h e^{As} ds\\, B \\\\ 0 & I \\end{bmatrix},

computed with :func:`scipy.linalg.expm`.  ``B_1`` is computed as
``e^{A(T-tau)} int_0^tau e^{As} ds B`` (not as ``B_T - B_0``) so that it keeps
its relative accuracy when ``tau`` is small; ``B_0 + B_1 = B_T`` then holds to
round-off, which the tests check.

Examples
--------
>>> import numpy as np
>>> d = discretize_delayed([[0.0]], [[1.0]], T=1.0, tau=0.25)
>>> float(d.B0[0, 0]), float(d.B1[0, 0]), d.m
(0.75, 0.25, 1)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from ._validation import FloatArray, as_matrix, as_square_matrix, as_vector, check_positive

__all__ = [
    "DelayedDiscretization",
    "delay_case",
    "discretize",
    "discretize_delayed",
    "zoh_integral",
]

#: Relative tolerance (in units of machine epsilon) for snapping ``tau/T`` to an integer.
_SNAP_EPS = 16.0


def _freeze(arr: FloatArray | None) -> FloatArray | None:
    if arr is None:
        return None
    out = np.array(arr, dtype=float, copy=True)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class DelayedDiscretization:
    """Exact sampled model of a delayed, zero-order-held plant (Fan et al., eqs. (8), (9), (12)).

    ``x(k+1) = Ad x(k) + B0 u(k-(m-1)) + B1 u(k-m) + Gd w(k)``; for ``m = 1`` this
    is ``Ad x + B0 u(k) + B1 u(k-1) + Gd w``.  The arrays are read-only.

    Attributes
    ----------
    Ad : e^{AT}
    B0 : int_0^{T - tau_frac} e^{As} ds B  (weight of the newer input)
    B1 : int_{T - tau_frac}^{T} e^{As} ds B  (weight of the older input)
    BT : int_0^T e^{As} ds B = B0 + B1
    Gd : int_0^T e^{As} ds G, or ``None`` if no ``G`` was given
    T : sampling period
    tau : the total delay as given (after snapping to an integer multiple of T, see module doc)
    m : the delay case, ``(m-1)T < tau <= mT`` (``m = 1`` for ``0 <= tau <= T``)
    tau_frac : ``tau - (m-1)T`` in ``[0, T]`` (``(0, T]`` for ``m >= 2``)
    """

    Ad: FloatArray
    B0: FloatArray
    B1: FloatArray
    BT: FloatArray
    Gd: FloatArray | None
    T: float
    tau: float
    m: int
    tau_frac: float

    @property
    def n_states(self) -> int:
        return int(self.Ad.shape[0])

    @property
    def n_inputs(self) -> int:
        return int(self.B0.shape[1])

    def step(
        self,
        x: ArrayLike,
        u_new: ArrayLike,
        u_old: ArrayLike,
        w: ArrayLike | None = None,
    ) -> FloatArray:
        """One step ``Ad x + B0 u_new + B1 u_old (+ Gd w)``.

        ``u_new`` is ``u(k-(m-1))`` and ``u_old`` is ``u(k-m)`` (for ``m = 1``:
        ``u(k)`` and ``u(k-1)``).  Vectors are 1-D and finite (``ValueError`` naming the
        argument otherwise).
        """
        n, p = self.n_states, self.n_inputs
        out = self.Ad @ as_vector(x, "x", size=n) + self.B0 @ as_vector(u_new, "u_new", size=p)
        out = out + self.B1 @ as_vector(u_old, "u_old", size=p)
        if w is not None:
            if self.Gd is None:
                raise ValueError("w given but the discretisation was built without G")
            out = out + self.Gd @ as_vector(w, "w", size=self.Gd.shape[1])
        return out


def _check_plant(A: ArrayLike, B: ArrayLike) -> tuple[FloatArray, FloatArray]:
    Am = as_square_matrix(A, "A")
    Bm = as_matrix(B, "B", rows=Am.shape[0])
    return Am, Bm


def zoh_integral(A: ArrayLike, B: ArrayLike, h: float) -> tuple[FloatArray, FloatArray]:
    """Return ``(e^{Ah}, int_0^h e^{As} ds B)`` from one block exponential (Van Loan).

    This is the building block of every formula in this module (Fan et al.,
    eq. (8): ``A_k = e^{AT}``, ``int_0^h e^{As} ds B``).  ``h >= 0``.

    Examples
    --------
    >>> Phi, Gam = zoh_integral([[-1.0]], [[1.0]], 2.0)
    >>> bool(abs(Gam[0, 0] - (1 - np.exp(-2.0))) < 1e-15)
    True
    """
    Am, Bm = _check_plant(A, B)
    hh = check_positive(h, "h", allow_zero=True)
    return _zoh(Am, Bm, hh)


def _zoh(A: FloatArray, B: FloatArray, h: float) -> tuple[FloatArray, FloatArray]:
    n, m = A.shape[0], B.shape[1]
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A * h
    M[:n, n:] = B * h
    E = scipy.linalg.expm(M)
    return np.asarray(E[:n, :n]), np.asarray(E[:n, n:])


def delay_case(tau: float, T: float) -> tuple[int, float]:
    """Return ``(m, tau_frac)`` for a total delay ``tau`` and period ``T``.

    ``m = 1`` for ``0 <= tau <= T`` (short delay, Fan et al. case A) and
    ``(m-1)T < tau <= mT`` for ``m >= 2`` (long delay, case B, eq. (12));
    ``tau_frac = tau - (m-1)T``.  See the module docstring for why ``tau = mT``
    belongs to case ``m`` and for the snapping of near-integer ``tau/T``.

    Raises ``ValueError`` for ``T <= 0``, ``tau < 0`` or non-finite values.

    Examples
    --------
    >>> delay_case(0.005, 0.01)
    (1, 0.005)
    >>> delay_case(0.02, 0.01)
    (2, 0.01)
    """
    TT = check_positive(T, "T")
    tt = check_positive(tau, "tau", allow_zero=True)
    q = tt / TT
    qi = round(q)
    if qi >= 1 and abs(q - qi) <= _SNAP_EPS * np.finfo(float).eps * q:
        m = int(qi)
        return m, TT
    if q <= 1.0:
        return 1, tt
    m = int(math.ceil(q))
    frac = tt - (m - 1) * TT
    # guard against round-off putting frac a hair outside (0, T]
    frac = min(max(frac, 0.0), TT)
    if frac == 0.0:  # pragma: no cover - excluded by the snapping above
        m -= 1
        frac = TT
    return m, frac


def discretize_delayed(
    A: ArrayLike,
    B: ArrayLike,
    T: float,
    tau: float,
    G: ArrayLike | None = None,
) -> DelayedDiscretization:
    """Exact ZOH discretisation with input delay ``tau`` (Fan et al., eqs. (8), (9), (12)).

    Parameters
    ----------
    A : (n, n) array
    B : (n, m) array
    T : sampling period, ``> 0``
    tau : total input delay, ``>= 0``; the case ``m`` is chosen by :func:`delay_case`
    G : optional (n, q) disturbance input matrix; ``Gd = int_0^T e^{As} ds G``
        (the noise ``w`` is held constant over a period)

    Returns
    -------
    DelayedDiscretization
        with ``Ad, B0, B1, BT, Gd, T, tau, m, tau_frac``.

    Raises
    ------
    ValueError
        if ``T <= 0``, ``tau < 0``, a matrix is not 2-D, ``A`` is not square,
        ``B`` or ``G`` has a row count different from ``A``, or any entry is NaN/inf.

    Examples
    --------
    A double integrator with a delay of a quarter period:

    >>> d = discretize_delayed([[0, 1], [0, 0]], [[0], [1]], T=1.0, tau=0.25)
    >>> np.allclose(d.B0 + d.B1, d.BT)
    True
    >>> np.round(d.B0.ravel(), 6).tolist()   # [(T-tau)^2/2, T-tau]
    [0.28125, 0.75]
    """
    Am, Bm = _check_plant(A, B)
    Gm = None if G is None else as_matrix(G, "G", rows=Am.shape[0])
    m, frac = delay_case(tau, T)
    TT = float(T)
    tau_total = (m - 1) * TT + frac
    if Gm is None:
        Ad, BT = _zoh(Am, Bm, TT)
        Gd = None
    else:
        Ad, BGT = _zoh(Am, np.hstack([Bm, Gm]), TT)
        BT, Gd = BGT[:, : Bm.shape[1]], BGT[:, Bm.shape[1] :]
    Phi_rest, B0 = _zoh(Am, Bm, TT - frac)
    _, Gam_frac = _zoh(Am, Bm, frac)
    B1 = Phi_rest @ Gam_frac
    return DelayedDiscretization(
        Ad=_freeze(Ad),  # type: ignore[arg-type]
        B0=_freeze(B0),  # type: ignore[arg-type]
        B1=_freeze(B1),  # type: ignore[arg-type]
        BT=_freeze(BT),  # type: ignore[arg-type]
        Gd=_freeze(Gd),
        T=TT,
        tau=float(tau_total),
        m=m,
        tau_frac=float(frac),
    )


def discretize(
    A: ArrayLike, B: ArrayLike, T: float, G: ArrayLike | None = None
) -> tuple[FloatArray, FloatArray, FloatArray | None]:
    """Delay-free ZOH discretisation: ``(Ad, BT, Gd)`` with ``Ad = e^{AT}`` (Fan et al., eq. (9)).

    ``BT = int_0^T e^{As} ds B`` and ``Gd = int_0^T e^{As} ds G`` (``None`` if ``G``
    is not given).  Same checks as :func:`discretize_delayed`.

    Examples
    --------
    >>> Ad, BT, Gd = discretize([[-1.0]], [[1.0]], 1.0)
    >>> bool(abs(BT[0, 0] - (1 - np.exp(-1.0))) < 1e-15), Gd is None
    (True, True)
    """
    Am, Bm = _check_plant(A, B)
    TT = check_positive(T, "T")
    if G is None:
        Ad, BT = _zoh(Am, Bm, TT)
        return Ad, BT, None
    Gm = as_matrix(G, "G", rows=Am.shape[0])
    Ad, BGT = _zoh(Am, np.hstack([Bm, Gm]), TT)
    return Ad, BGT[:, : Bm.shape[1]], BGT[:, Bm.shape[1] :]
