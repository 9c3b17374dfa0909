"""Augmented closed loops of one sampled consensus subsystem under delay and packet loss.

After the reduction of Fan et al. (eqs. (4)-(7)) every consensus error subsystem is

.. math::

    \\dot z = A z + B_\\lambda u(t - \\tau(t)) + G w, \\qquad B_\\lambda = -\\lambda B,
    \\qquad u = K z,

(:func:`subsystem_input_matrix`, Fan et al., eq. (7)), sampled with period ``T``
(:func:`consensus_verify.sampled.discretize_delayed`):

.. math::

    z(k+1) = A_d z(k) + B_0(\\tau') u(k-(m-1)) + B_1(\\tau') u(k-m) + G_d w(k).

A packet is received (event ``S1``, rate ``eta``) or lost (event ``S2``, rate
``1 - eta``); on a loss the actuator holds the last input it applied.  Each event
gives a linear map of an augmented state, :math:`\\zeta(k+1) = \\Psi_s \\zeta(k) +
\\tilde G w(k)`, :math:`\\tilde y = \\tilde C \\zeta`; this module builds those
maps.

Coordinates
-----------
``"minimal"`` (exact, the default).  ``zeta = [z; r_1; ...; r_{m-1}; h]`` where
``r_j = u(k-j)`` are the inputs still in flight and ``h`` is the input the
actuator currently holds (``n + m p`` states for ``p`` inputs).  In the period
``[kT, (k+1)T)`` the packet ``u(k-(m-1))`` (``= K z(k)`` for ``m = 1``) arrives
at ``kT + tau'``:

* ``S1`` (received): ``z+ = A_d z + B_0 u(k-(m-1)) + B_1 h``, ``h+ = u(k-(m-1))``;
* ``S2`` (lost):     ``z+ = A_d z + B_T h``,                    ``h+ = h``;

and in both events the register shifts, ``r_1+ = K z``.  For ``m = 1``
(Fan et al. case A) this is ``Psi_1 = [[A_d + B_0 K, B_1], [K, 0]]``,
``Psi_2 = [[A_d, B_T], [0, I]]``.

``"paper"``.  Case A in Fan et al.'s coordinates ``Z = [z(k); zbar(k-1)]`` with
``zbar`` the last *transmitted* state (the Zhang-Branicky-Phillips dropout model):
``Psi_1 = [[A_d + B_0 K, B_1 K], [I, 0]]`` (eq. (10)) and
``Psi_2 = [[A_d, B_T K], [0, I]]`` (eq. (11), second block row reconstructed,
``reproductions/fan/derivations.md``, "The lost-event map").  The map ``[z; zbar] -> [z; K zbar]``
(:func:`case_a_coordinate_map`) turns it into the minimal model exactly.  For
case B the paper's ``Z = [z; u(k-1); ...; u(k-m)]`` (eq. (14)) *is* the minimal
state along loss-free sequences (then ``h(k) = u(k-m)``), and ``Psi_1`` of
eq. (14) equals the minimal ``Psi_1``; after a loss ``h != u(k-m)`` and only the
minimal coordinates remain a correct model (eq. (15) cannot be read).

``"paper_literal"``.  Case A with ``Psi_2 = [[A_d, B_T K], [I, 0]]``, the literal
reading of the paper's "``Z = [z(k); z(k-1)]``": it makes the actuator apply
``K z(k-1)`` after a second consecutive loss although ``z(k-1)`` was never
transmitted, so it is *not* a hold.  Kept so that the suite can show this.

Uncertain form
--------------
With the delay decomposition ``B_0(tau') = B0bar + D F E``, ``B_1 = B1bar - D F E``
(:mod:`consensus_verify.uncertainty`), the received-event loop is
``Psi_1 = H + Dbar F Ebar(K) + Bbar K S`` (Fan et al., eq. (14); for case A the
analogous split of eq. (10)); see :class:`UncertainClosedLoop`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from ._validation import (
    FloatArray,
    as_matrix,
    as_square_matrix,
    as_vector,
    check_finite_scalar,
    check_positive,
)
from .sampled import DelayedDiscretization, delay_case, discretize_delayed
from .uncertainty import DelayUncertainty

__all__ = [
    "Coordinates",
    "AugmentedModes",
    "UncertainClosedLoop",
    "subsystem_input_matrix",
    "discretize_subsystem",
    "closed_loop_modes",
    "case_a_modes",
    "case_b_modes",
    "case_a_coordinate_map",
    "case_b_paper_psi1",
    "paper_state_from_history",
    "uncertain_closed_loop",
    "iterate_modes",
    "delay_case_of_range",
]

Coordinates = Literal["minimal", "paper", "paper_literal"]
_COORDS = ("minimal", "paper", "paper_literal")


def subsystem_input_matrix(B: ArrayLike, lam: float) -> FloatArray:
    """``B_lambda = -lambda B`` of the consensus subsystem for eigenvalue ``lambda`` (Fan et al., eq. (7)).

    ``lambda`` is an eigenvalue of the reduced Laplacian ``Lbar``; it must be real
    and ``> 0`` (a digraph with a spanning tree has ``Re lambda > 0``; complex
    eigenvalues need a 2x2-block subsystem, which this module does not build).

    Examples
    --------
    >>> subsystem_input_matrix([[1.0], [2.0]], 5.0).ravel().tolist()
    [-5.0, -10.0]
    """
    Bm = as_matrix(B, "B")
    if isinstance(lam, complex) or np.iscomplexobj(lam):
        raise ValueError(f"lam must be a real eigenvalue of the reduced Laplacian, got {lam!r}")
    lv = check_finite_scalar(lam, "lam")
    if lv <= 0:
        raise ValueError(
            f"lam = {lv} must be > 0 (an eigenvalue of the reduced Laplacian of a graph "
            "with a spanning tree)"
        )
    return np.asarray(-lv * Bm, dtype=float)


def discretize_subsystem(
    A: ArrayLike,
    B: ArrayLike,
    lam: float,
    T: float,
    tau: float,
    G: ArrayLike | None = None,
) -> DelayedDiscretization:
    """Exact sampled subsystem ``(A, B_lambda)`` with delay ``tau`` (Fan et al., eqs. (7)-(9), (12)).

    A thin wrapper: ``discretize_delayed(A, -lam * B, T, tau, G)``.
    """
    Am = as_square_matrix(A, "A")
    Bl = subsystem_input_matrix(as_matrix(B, "B", rows=Am.shape[0]), lam)
    return discretize_delayed(Am, Bl, T, tau, G)


@dataclass(frozen=True, eq=False)
class AugmentedModes:
    """The two event maps of one sampled subsystem (Fan et al., eqs. (10)-(11) / (14)-(15)).

    ``psi1`` is the received event ``S1``, ``psi2`` the lost event ``S2``;
    ``Gtil``/``Ctil`` the noise input and output maps (``None`` if ``G``/``C``
    were not given).  ``coords`` names the coordinates (module docstring),
    ``m`` the delay case, ``tau`` the delay the maps were built for.
    """

    psi1: FloatArray
    psi2: FloatArray
    Gtil: FloatArray | None
    Ctil: FloatArray | None
    coords: str
    m: int
    n_states: int
    n_inputs: int
    tau: float

    @property
    def dim(self) -> int:
        """Dimension of the augmented state."""
        return int(self.psi1.shape[0])

    def psi(self, event: int) -> FloatArray:
        """``Psi_1`` for ``event = 1`` (received), ``Psi_2`` for ``event = 2`` (lost)."""
        if event == 1:
            return self.psi1
        if event == 2:
            return self.psi2
        raise ValueError(f"event must be 1 (received) or 2 (lost), got {event!r}")


def _check_disc(disc: DelayedDiscretization, K: ArrayLike) -> tuple[int, int, FloatArray]:
    if not isinstance(disc, DelayedDiscretization):
        raise ValueError(
            f"disc must be a DelayedDiscretization (from discretize_delayed), got {type(disc).__name__}"
        )
    n, p = disc.n_states, disc.n_inputs
    Km = as_matrix(K, "K", rows=p, cols=n)
    return n, p, Km


def _tilde(
    disc: DelayedDiscretization, C: ArrayLike | None, dim: int
) -> tuple[FloatArray | None, FloatArray | None]:
    n = disc.n_states
    Gt = None
    if disc.Gd is not None:
        Gt = np.zeros((dim, disc.Gd.shape[1]))
        Gt[:n] = disc.Gd
    Ct = None
    if C is not None:
        Cm = as_matrix(C, "C", cols=n)
        Ct = np.zeros((Cm.shape[0], dim))
        Ct[:, :n] = Cm
    return Gt, Ct


def case_a_modes(
    disc: DelayedDiscretization,
    K: ArrayLike,
    C: ArrayLike | None = None,
    coords: Coordinates = "minimal",
) -> AugmentedModes:
    """Case A (short delay, ``0 <= tau <= T``) event maps (Fan et al., eqs. (10), (11)).

    * ``"minimal"``: ``zeta = [z; h]``,
      ``Psi_1 = [[A_d + B_0 K, B_1], [K, 0]]``, ``Psi_2 = [[A_d, B_T], [0, I_p]]``;
    * ``"paper"``: ``Z = [z; zbar]``, ``Psi_1 = [[A_d + B_0 K, B_1 K], [I, 0]]`` (eq. (10)),
      ``Psi_2 = [[A_d, B_T K], [0, I]]`` (eq. (11) as reconstructed);
    * ``"paper_literal"``: as ``"paper"`` but ``Psi_2 = [[A_d, B_T K], [I, 0]]`` (not a hold).

    ``Gtil = [G_d; 0]`` and ``Ctil = [C, 0]`` in all three.
    """
    n, p, Km = _check_disc(disc, K)
    if disc.m != 1:
        raise ValueError(
            f"case A needs 0 <= tau <= T; got tau = {disc.tau} (delay case m = {disc.m}); "
            "use case_b_modes"
        )
    if coords not in _COORDS:
        raise ValueError(f"coords must be one of {_COORDS}, got {coords!r}")
    Ad, B0, B1, BT = disc.Ad, disc.B0, disc.B1, disc.BT
    if coords == "minimal":
        psi1 = np.block([[Ad + B0 @ Km, B1], [Km, np.zeros((p, p))]])
        psi2 = np.block([[Ad, BT], [np.zeros((p, n)), np.eye(p)]])
        dim = n + p
    else:
        In, Zn = np.eye(n), np.zeros((n, n))
        psi1 = np.block([[Ad + B0 @ Km, B1 @ Km], [In, Zn]])
        second = [Zn, In] if coords == "paper" else [In, Zn]
        psi2 = np.block([[Ad, BT @ Km], second])
        dim = 2 * n
    Gt, Ct = _tilde(disc, C, dim)
    return AugmentedModes(psi1, psi2, Gt, Ct, coords, 1, n, p, disc.tau)


def case_a_coordinate_map(K: ArrayLike) -> FloatArray:
    """The map ``[z; zbar] -> [z; K zbar]`` from Fan et al.'s case-A coordinates to the minimal ones.

    With ``M = blkdiag(I_n, K)`` the models agree exactly:
    ``Psi_s^min M = M Psi_s^paper`` for ``s = 1, 2`` (eqs. (10), (11)), and
    ``Gtil^min = M Gtil^paper``, ``Ctil^min M = Ctil^paper``.  (The literal
    reading of eq. (11) violates ``Psi_2^min M = M Psi_2^literal``.)
    """
    Km = as_matrix(K, "K")
    p, n = Km.shape
    M = np.zeros((n + p, 2 * n))
    M[:n, :n] = np.eye(n)
    M[n:, n:] = Km
    return M


def case_b_modes(
    disc: DelayedDiscretization,
    K: ArrayLike,
    C: ArrayLike | None = None,
) -> AugmentedModes:
    """Case B (long delay, ``(m-1)T < tau <= mT``, ``m >= 2``) event maps, minimal coordinates.

    ``zeta = [z; r_1; ...; r_{m-1}; h]`` with ``r_j = u(k-j)`` in flight and ``h``
    held (``reproductions/fan/derivations.md``, "Case B", the exact reconstruction for m = 2,
    generalised to a register of ``m - 1`` inputs).  For ``m = 2``:

    * ``S1``: ``Psi_1 = [[A_d, B_0, B_1], [K, 0, 0], [0, I, 0]]`` (= Fan et al., eq. (14));
    * ``S2``: ``Psi_2 = [[A_d, 0, B_T], [K, 0, 0], [0, 0, I]]`` (replaces the unreadable eq. (15)).

    The new packet ``u(k) = K z(k)`` enters the register in both events.
    """
    n, p, Km = _check_disc(disc, K)
    m = disc.m
    if m < 2:
        raise ValueError(
            f"case B needs (m-1)T < tau <= mT with m >= 2; got tau = {disc.tau} <= T = {disc.T} "
            "(a short delay); use case_a_modes"
        )
    dim = n + m * p
    psi1 = np.zeros((dim, dim))
    psi2 = np.zeros((dim, dim))
    # block offsets: z at 0, r_j at n + (j-1)p for j = 1..m-1, h at n + (m-1)p
    r = [n + (j - 1) * p for j in range(1, m)]
    h = n + (m - 1) * p
    last = r[-1]
    for psi in (psi1, psi2):
        psi[:n, :n] = disc.Ad
        psi[r[0] : r[0] + p, :n] = Km
        for j in range(1, m - 1):
            psi[r[j] : r[j] + p, r[j - 1] : r[j - 1] + p] = np.eye(p)
    psi1[:n, last : last + p] = disc.B0
    psi1[:n, h : h + p] = disc.B1
    psi1[h : h + p, last : last + p] = np.eye(p)
    psi2[:n, h : h + p] = disc.BT
    psi2[h : h + p, h : h + p] = np.eye(p)
    Gt, Ct = _tilde(disc, C, dim)
    return AugmentedModes(psi1, psi2, Gt, Ct, "minimal", m, n, p, disc.tau)


def closed_loop_modes(
    disc: DelayedDiscretization,
    K: ArrayLike,
    C: ArrayLike | None = None,
    coords: Coordinates = "minimal",
) -> AugmentedModes:
    """Event maps for either case, chosen by ``disc.m`` (Fan et al., eqs. (10)-(11), (14)-(15)).

    ``coords`` other than ``"minimal"`` exist only for case A.
    """
    if isinstance(disc, DelayedDiscretization) and disc.m >= 2:
        if coords != "minimal":
            raise ValueError(
                f"coords={coords!r} exists only for case A; case B uses the minimal register "
                "coordinates (which equal the paper's along loss-free sequences)"
            )
        return case_b_modes(disc, K, C)
    return case_a_modes(disc, K, C, coords)


def case_b_paper_psi1(disc: DelayedDiscretization, K: ArrayLike) -> FloatArray:
    """``Psi_1 = Abar + Bbar Kbar`` built literally from Fan et al., eq. (14).

    ``Z = [z; u(k-1); ...; u(k-m)]``, ``Kbar = [K, 0, ..., 0]``,
    ``Abar = [[A_d, 0, ..., B_0(tau'), B_1(tau')], [0, ..., 0], [0, I, 0, ...], ..., [0, ..., I, 0]]``,
    ``Bbar = [0; I; 0; ...; 0]``.  Independent of :func:`case_b_modes`, so the
    suite can check that the two constructions coincide.
    """
    n, p, Km = _check_disc(disc, K)
    m = disc.m
    if m < 2:
        raise ValueError(f"eq. (14) is the long-delay model (m >= 2); got m = {m}")
    dim = n + m * p
    Abar = np.zeros((dim, dim))
    Abar[:n, :n] = disc.Ad
    slot = [n + j * p for j in range(m)]  # u(k-1-j) at slot[j]
    Abar[:n, slot[m - 2] : slot[m - 2] + p] = disc.B0
    Abar[:n, slot[m - 1] : slot[m - 1] + p] = disc.B1
    for j in range(1, m):
        Abar[slot[j] : slot[j] + p, slot[j - 1] : slot[j - 1] + p] = np.eye(p)
    Bbar = np.zeros((dim, p))
    Bbar[n : n + p] = np.eye(p)
    Kbar = np.zeros((p, dim))
    Kbar[:, :n] = Km
    return np.asarray(Abar + Bbar @ Kbar, dtype=float)


def paper_state_from_history(z: ArrayLike, u_history: Sequence[ArrayLike]) -> FloatArray:
    """Fan et al.'s case-B state ``Z(k) = [z(k); u(k-1); ...; u(k-m)]`` (eq. (14)).

    ``u_history = [u(k-1), ..., u(k-m)]``.  Equal to the minimal state
    ``[z; r_1..r_{m-1}; h]`` exactly when no packet was lost (then ``h = u(k-m)``).
    """
    zv = np.asarray(z, dtype=float).ravel()
    return np.concatenate([zv] + [np.asarray(u, dtype=float).ravel() for u in u_history])


@dataclass(frozen=True, eq=False)
class UncertainClosedLoop:
    """The received/lost maps with the delay uncertainty exposed (Fan et al., eq. (14)).

    For a gain ``K`` and ``S = [I_n, 0]`` (so that ``K S zeta = K z``)::

        Psi_1(F) = H1 + B1bar K S + Dbar F (Ebar + EK K S)
        Psi_2    = H2 + B2bar K S

    * case A (``m = 1``, ``zeta = [z; h]``): ``H1 = [[A_d, B1bar], [0, 0]]``,
      ``B1bar = [B0bar; I]``, ``Dbar = [D; 0]``, ``Ebar = [0, -E]``, ``EK = E``,
      ``H2 = [[A_d, B_T], [0, I]]``, ``B2bar = 0``;
    * case B (``m >= 2``): ``H1`` is the first row ``[A_d, 0, .., B0bar, B1bar]``
      plus the register shift, ``B1bar = B2bar = [0; I; 0; ...]``, ``Dbar = [D; 0; ...]``,
      ``Ebar = [0, ..., E, -E]`` (eq. (14)'s ``Dbar``, ``Ebar``), ``EK = 0``.

    ``Gtil``, ``Ctil`` as in :class:`AugmentedModes`.  ``unc`` is the
    decomposition used (fractional delay range).
    """

    H1: FloatArray
    B1bar: FloatArray
    Dbar: FloatArray
    Ebar: FloatArray
    EK: FloatArray
    H2: FloatArray
    B2bar: FloatArray
    S: FloatArray
    Gtil: FloatArray | None
    Ctil: FloatArray | None
    m: int
    n_states: int
    n_inputs: int
    unc: DelayUncertainty

    @property
    def dim(self) -> int:
        return int(self.H1.shape[0])

    def Ebar_of(self, K: ArrayLike) -> FloatArray:
        """``Ebar(K) = Ebar + EK K S`` (the right factor of the uncertainty term)."""
        Km = as_matrix(K, "K", rows=self.n_inputs, cols=self.n_states)
        return np.asarray(self.Ebar + self.EK @ Km @ self.S, dtype=float)

    def psi1_nominal(self, K: ArrayLike) -> FloatArray:
        """``H1 + B1bar K S`` (``Psi_1`` at ``F = 0``)."""
        Km = as_matrix(K, "K", rows=self.n_inputs, cols=self.n_states)
        return np.asarray(self.H1 + self.B1bar @ Km @ self.S, dtype=float)

    def psi1(self, K: ArrayLike, F: ArrayLike) -> FloatArray:
        """``Psi_1(F) = H1 + B1bar K S + Dbar F Ebar(K)``."""
        Fm = as_matrix(F, "F", rows=self.Dbar.shape[1], cols=self.Ebar.shape[0])
        return self.psi1_nominal(K) + self.Dbar @ Fm @ self.Ebar_of(K)

    def psi1_at(self, K: ArrayLike, tau_frac: float) -> FloatArray:
        """``Psi_1`` at the fractional delay ``tau_frac`` through the decomposition's ``F(tau)``."""
        return self.psi1(K, self.unc.F(tau_frac))

    def psi2(self, K: ArrayLike) -> FloatArray:
        """``Psi_2 = H2 + B2bar K S``."""
        Km = as_matrix(K, "K", rows=self.n_inputs, cols=self.n_states)
        return np.asarray(self.H2 + self.B2bar @ Km @ self.S, dtype=float)


def uncertain_closed_loop(
    unc: DelayUncertainty,
    m: int = 1,
    *,
    G: ArrayLike | None = None,
    C: ArrayLike | None = None,
) -> UncertainClosedLoop:
    """Build :class:`UncertainClosedLoop` from a decomposition of ``B_lambda``'s delay dependence.

    ``unc`` must be the decomposition of the *subsystem* input matrix
    (``delay_uncertainty(A, -lam * B, T, frac_range)``); ``m`` the delay case
    (1: case A, ``>= 2``: case B with ``tau' = tau - (m-1)T`` in ``unc.tau_range``).
    ``G`` (continuous noise input) gives ``Gtil = [G_d; 0]``.
    """
    if not isinstance(unc, DelayUncertainty):
        raise ValueError(f"unc must be a DelayUncertainty, got {type(unc).__name__}")
    if not isinstance(m, int | np.integer) or m < 1:
        raise ValueError(f"m must be an integer >= 1, got {m!r}")
    m = int(m)
    A, Bl, T = unc.A, unc.B, unc.T
    n, p = Bl.shape
    disc0 = discretize_delayed(A, Bl, T, 0.0, G)
    Ad, BT = disc0.Ad, disc0.BT
    q, r = unc.D.shape[1], unc.E.shape[0]
    dim = n + m * p
    H1 = np.zeros((dim, dim))
    H2 = np.zeros((dim, dim))
    Dbar = np.zeros((dim, q))
    Dbar[:n] = unc.D
    S = np.zeros((n, dim))
    S[:, :n] = np.eye(n)
    hs = n + (m - 1) * p  # held input offset
    H1[:n, :n] = Ad
    H2[:n, :n] = Ad
    H1[:n, hs : hs + p] = unc.B1bar
    H2[:n, hs : hs + p] = BT
    H2[hs : hs + p, hs : hs + p] = np.eye(p)
    Ebar = np.zeros((r, dim))
    Ebar[:, hs : hs + p] = -unc.E
    B1bar = np.zeros((dim, p))
    B2bar = np.zeros((dim, p))
    if m == 1:
        B1bar[:n] = unc.B0bar
        B1bar[n:] = np.eye(p)
        EK = np.asarray(unc.E, dtype=float).copy()
    else:
        last = n + (m - 2) * p  # r_{m-1}
        H1[:n, last : last + p] = unc.B0bar
        H1[hs : hs + p, last : last + p] = np.eye(p)
        for j in range(1, m - 1):
            a, b = n + j * p, n + (j - 1) * p
            H1[a : a + p, b : b + p] = np.eye(p)
            H2[a : a + p, b : b + p] = np.eye(p)
        B1bar[n : n + p] = np.eye(p)
        B2bar[n : n + p] = np.eye(p)
        Ebar[:, last : last + p] = unc.E
        EK = np.zeros((r, p))
    Gt = None
    if disc0.Gd is not None:
        Gt = np.zeros((dim, disc0.Gd.shape[1]))
        Gt[:n] = disc0.Gd
    Ct = None
    if C is not None:
        Cm = as_matrix(C, "C", cols=n)
        Ct = np.zeros((Cm.shape[0], dim))
        Ct[:, :n] = Cm
    return UncertainClosedLoop(H1, B1bar, Dbar, Ebar, EK, H2, B2bar, S, Gt, Ct, m, n, p, unc)


def iterate_modes(
    modes_seq: Sequence[AugmentedModes],
    events: Sequence[int],
    zeta0: ArrayLike,
    w: ArrayLike | None = None,
) -> FloatArray:
    """Iterate ``zeta(k+1) = Psi_{s(k)}(tau_k) zeta(k) + Gtil w(k)`` (Fan et al., the ADS form after eq. (11)).

    ``modes_seq[k]`` are the maps at the delay of step ``k`` and ``events[k]`` is
    1 (received) or 2 (lost).  ``zeta0`` is a 1-D vector of length ``dim``; ``w`` (steps, q)
    is the discrete noise sequence (``ValueError`` naming the argument otherwise).
    Returns the trajectory, shape ``(steps + 1, dim)``.
    """
    if len(modes_seq) != len(events):
        raise ValueError(
            f"modes_seq and events must have the same length, got {len(modes_seq)} and {len(events)}"
        )
    z = as_vector(zeta0, "zeta0", size=modes_seq[0].dim if modes_seq else None)
    wa = None if w is None else as_matrix(w, "w", rows=len(events))
    out = [z]
    for k, (md, s) in enumerate(zip(modes_seq, events, strict=True)):
        z = md.psi(int(s)) @ z
        if wa is not None:
            if md.Gtil is None:
                raise ValueError("w given but the modes were built without G")
            z = z + md.Gtil @ wa[k]
        out.append(z)
    return np.asarray(out)


def delay_case_of_range(tau_range: Sequence[float], T: float) -> tuple[int, tuple[float, float]]:
    """Delay case ``m`` and fractional range ``(tau_lo - (m-1)T, tau_hi - (m-1)T)`` of a delay range.

    ``m`` is the case of ``tau_hi`` (:func:`consensus_verify.sampled.delay_case`);
    ``tau_lo`` may sit on the case's lower end ``(m-1)T`` (an open end, as in Fan
    et al.'s case B ``T < tau < 2T``).  A range spanning two cases raises
    ``ValueError``.

    Examples
    --------
    >>> delay_case_of_range((0.01, 0.02), 0.01)
    (2, (0.0, 0.01))
    """
    TT = check_positive(T, "T")
    if len(tau_range) != 2:
        raise ValueError(f"tau_range must be a pair (tau_min, tau_max), got {tau_range!r}")
    lo = check_positive(tau_range[0], "tau_min", allow_zero=True)
    hi = check_positive(tau_range[1], "tau_max", allow_zero=True)
    if not lo < hi:
        raise ValueError(f"tau_range = ({lo}, {hi}) must have tau_min < tau_max")
    m, frac_hi = delay_case(hi, TT)
    base = (m - 1) * TT
    frac_lo = lo - base
    if frac_lo < -1e-12 * TT:
        raise ValueError(
            f"tau_range = ({lo}, {hi}) spans two delay cases: tau_max is in case m = {m} "
            f"({base} < tau <= {m * TT}) but tau_min = {lo} < {base}"
        )
    return m, (max(frac_lo, 0.0), frac_hi)
