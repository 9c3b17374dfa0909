"""Event-triggering rules and the Zeno bound of Arsal et al. (2024), Theorem 3.

An event-triggered consensus protocol holds agent ``i``'s control
``u_i = K s_i(t_k^i)`` between its events ``t_k^i`` and decides the next event
from the *measurement error*

.. math::

    e_i(t) = s_i(t_k^i) - s_i(t) \\qquad \\text{(Arsal et al. (2024), eq. (9))},

which is reset to zero at each event.  The rules of this module are small
frozen objects that a simulator (:mod:`consensus_verify.sim.event_triggered`)
queries; each is *linear* in the internal variable ``h_i`` and in
``||e_i||^2``, which is what lets the simulator locate events by polynomial root
isolation:

* :class:`DynamicTrigger` -- the adaptive (dynamic) rule of Arsal et al.
  (2024), eq. (16), as reconstructed in ``reproductions/arsal2024/derivations.md``: agent ``i`` triggers
  when ``g_i = ||Bhat|| ||e_i||^2 - pi_i h_i >= 0`` with
  ``h_i' = -beta_i h_i - nu ||Bhat|| ||e_i||^2``, ``h_i(0) > 0``;
* :class:`StaticTrigger` -- a constant threshold ``||Bhat|| ||e_i||^2 >= pi_i h_i(0)``
  (``h_i`` frozen), the reading of the "static" comparison of the paper's
  Sec. 4.3 used here;
* :class:`ZeroThresholdTrigger` -- the *literal* static rule obtained by
  deleting ``h_i`` from (16): ``||Bhat|| ||e_i||^2 >= 0`` holds at every instant,
  so the agent would trigger continuously (inter-event time 0).  It exists so
  that the claim can be stated and tested; simulating it raises
  :class:`TriggerNotSimulableError`;
* :class:`PeriodicSampler` -- time-triggered sampling with a fixed period (the
  energy comparison with a periodic scheme);
* :class:`MixedTrigger` -- the *mixed* reading of (16) to which the paper's own
  (42), (48) and its remark on static triggering point: trigger when
  ``||Bhat|| ||e_i||^2 >= sigma_i zeta_i ||s_i||^2 + pi_i h_i`` with
  ``h_i' = -beta_i h_i - nu (||Bhat|| ||e_i||^2 - sigma_i zeta_i ||s_i||^2)``;
* :class:`RelativeStaticTrigger` -- the mixed rule with ``h_i`` excluded (the
  paper: "excluding h_i reduces this scheme to a static ET mechanism"):
  ``||Bhat|| ||e_i||^2 >= sigma_i zeta_i ||s_i||^2``.

The last two depend on ``||s_i||^2`` as well, so they are not of the form
:class:`TriggerCoefficients` describes; they expose :meth:`MixedTrigger.trigger_function`
and :meth:`MixedTrigger.h_rate` of ``(||e_i||^2, ||s_i||^2, h_i)`` instead (the
derivations of the readings are in ``reproductions/arsal2024/derivations.md``).

The Zeno-exclusion bound of Theorem 3 (eqs. (46)-(49)) is evaluated by
:func:`zeno_bound` in two forms, the paper's printed constant ``What_0`` and a
corrected constant, and :meth:`ZenoBound.ratios` compares it with recorded
inter-event times.

Examples
--------
>>> rule = DynamicTrigger(bhat_norm=37.79, pi=1.0, beta=0.6, nu=0.5, h0=1.0)
>>> bool(rule.satisfies_decay_condition)      # beta > (1 - nu) pi, needed by the corrected (41)
True
>>> c = rule.coefficients(3)
>>> c.pi.shape, float(c.decay_rate[0])        # h_i >= h_i(0) exp(-(beta + nu pi) t)
((3,), 1.1)
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from consensus_verify._validation import (
    FloatArray,
    as_matrix,
    as_square_matrix,
    as_vector,
    check_positive,
    check_probability,
)

__all__ = [
    "UnstatedConditionWarning",
    "TriggerNotSimulableError",
    "TriggerCoefficients",
    "DynamicTrigger",
    "StaticTrigger",
    "ZeroThresholdTrigger",
    "PeriodicSampler",
    "MixedTrigger",
    "RelativeStaticTrigger",
    "TriggerRule",
    "bhat_norm",
    "bhat_norm_from_gain",
    "lyapunov_value",
    "zeno_W0",
    "disagreement_gain",
    "ZenoBound",
    "zeno_bound",
]


class UnstatedConditionWarning(UserWarning):
    """A parameter set violates a condition the proof needs but the paper does not state."""


class TriggerNotSimulableError(ValueError):
    """The rule cannot be simulated (it triggers continuously: inter-event time 0)."""


# ---------------------------------------------------------------------------
# Rules
# ---------------------------------------------------------------------------


def _per_agent(value: ArrayLike, name: str) -> FloatArray:
    """A scalar or a 1-D array of per-agent parameters, finite (shape checked later)."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim > 1:
        raise ValueError(
            f"{name} must be a scalar or a 1-D array (one value per agent), got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        bad = "NaN" if np.any(np.isnan(arr)) else "inf"
        raise ValueError(f"{name} contains {bad}; all entries must be finite")
    return arr


def _positive_per_agent(value: ArrayLike, name: str) -> FloatArray:
    arr = _per_agent(value, name)
    if np.any(arr <= 0):
        raise ValueError(f"{name} must be > 0 for every agent, got {arr.tolist()}")
    return arr


def _broadcast(arr: FloatArray, n_agents: int, name: str) -> FloatArray:
    if arr.ndim == 0:
        return np.full(n_agents, float(arr))
    if arr.shape[0] != n_agents:
        raise ValueError(f"{name} has {arr.shape[0]} entries but the network has {n_agents} agents")
    return arr.astype(float, copy=True)


def _agents_of(*arrays: FloatArray) -> int | None:
    sizes = {a.shape[0] for a in arrays if a.ndim == 1}
    if len(sizes) > 1:
        raise ValueError(f"per-agent parameters have inconsistent lengths {sorted(sizes)}")
    return sizes.pop() if sizes else None


@dataclass(frozen=True)
class TriggerCoefficients:
    """Per-agent coefficients of a rule that is linear in ``h_i`` and ``||e_i||^2``.

    The trigger function and the internal dynamics are

    .. math::

        g_i = w\\,||e_i||^2 - \\pi_i h_i, \\qquad
        \\dot h_i = -\\beta_i h_i - \\nu w\\,||e_i||^2,

    with ``w = bhat_norm``.  A static rule has ``beta = nu = 0`` (``h`` frozen).
    ``decay_rate = beta + nu pi`` is the rate in the lower bound (18).
    """

    bhat_norm: float
    pi: FloatArray
    beta: FloatArray
    nu: float
    h0: FloatArray

    @property
    def decay_rate(self) -> FloatArray:
        """``beta_i + nu pi_i`` (Arsal et al. (2024), eqs. (17)-(18))."""
        return np.asarray(self.beta + self.nu * self.pi, dtype=float)

    def trigger_function(self, e_sq: ArrayLike, h: ArrayLike) -> FloatArray:
        """``g_i = ||Bhat|| ||e_i||^2 - pi_i h_i`` (an event when it reaches 0)."""
        return np.asarray(self.bhat_norm * np.asarray(e_sq) - self.pi * np.asarray(h), dtype=float)

    def h_rate(self, e_sq: ArrayLike, h: ArrayLike) -> FloatArray:
        """``h_i' = -beta_i h_i - nu ||Bhat|| ||e_i||^2`` (Arsal et al. (2024), eq. (16))."""
        return np.asarray(
            -self.beta * np.asarray(h) - self.nu * self.bhat_norm * np.asarray(e_sq), dtype=float
        )


class DynamicTrigger:
    """The adaptive (dynamic) event-triggering rule of Arsal et al. (2024), eq. (16).

    Agent ``i`` triggers at

    .. math::

        t_{k+1}^i = \\inf\\{t > t_k^i : ||\\hat B||\\,||e_i(t)||^2 - \\pi_i h_i(t) \\ge 0\\},
        \\qquad \\dot h_i = -\\beta_i h_i - \\nu ||\\hat B||\\,||e_i||^2,

    with ``Bhat = P B B^T P`` (so ``||Bhat|| = ||K||^2 / mu^2`` when ``K = mu B^T P``,
    :func:`bhat_norm_from_gain`).  The signs are the reconstruction of
    ``reproductions/arsal2024/derivations.md`` (section "The readings of rule (16)"): it is the reading under which the paper's (17) and (18),
    ``h_i(t) >= h_i(0) exp(-(beta_i + nu pi_i) t) > 0``, follow.

    Parameters
    ----------
    bhat_norm:
        ``||Bhat||_2 > 0`` (:func:`bhat_norm`).
    pi, beta, h0:
        ``pi_i > 0``, ``beta_i > 0``, ``h_i(0) > 0``: scalars (all agents) or 1-D arrays.
    nu:
        ``0 < nu < 1``.

    Raises ``ValueError`` naming the parameter for ``nu`` outside ``(0, 1)``,
    non-positive ``pi``, ``beta``, ``h0`` or ``bhat_norm``, NaN/inf and
    inconsistent per-agent lengths.

    The proof of Theorem 1 drops the term ``(1 - nu) ||Bhat|| ||e_i||^2 >= 0`` in
    (41); that is legitimate only when ``beta_i > (1 - nu) pi_i`` (derivations.md, "Step (41)"), a
    condition the paper does not state.  It is reported by
    :attr:`satisfies_decay_condition` / :meth:`decay_condition` and, when it
    fails, by an :class:`UnstatedConditionWarning` at construction (not an error:
    the rule itself is well defined).
    """

    kind: Literal["dynamic"] = "dynamic"

    def __init__(
        self, bhat_norm: float, pi: ArrayLike, beta: ArrayLike, nu: float, h0: ArrayLike
    ) -> None:
        self.bhat_norm = check_positive(bhat_norm, "bhat_norm")
        self.nu = check_probability(nu, "nu")
        self.pi = _positive_per_agent(pi, "pi")
        self.beta = _positive_per_agent(beta, "beta")
        self.h0 = _positive_per_agent(h0, "h0 (h_i(0))")
        self.n_agents = _agents_of(self.pi, self.beta, self.h0)
        if not self.satisfies_decay_condition:
            warnings.warn(
                "beta_i > (1 - nu) pi_i fails for some agent: the decay rate of Theorem 1 "
                "(corrected eq. (41)-(42)) is then not guaranteed; the paper does not state "
                f"this condition (beta = {self.beta.tolist()}, nu = {self.nu}, pi = {self.pi.tolist()})",
                UnstatedConditionWarning,
                stacklevel=2,
            )

    def decay_condition(self) -> FloatArray:
        """``beta_i - (1 - nu) pi_i`` (positive when the unstated condition of (41) holds)."""
        return np.asarray(self.beta - (1.0 - self.nu) * self.pi, dtype=float)

    @property
    def satisfies_decay_condition(self) -> bool:
        """Whether ``beta_i > (1 - nu) pi_i`` for every agent (the corrected eq. (41))."""
        return bool(np.all(self.decay_condition() > 0))

    def coefficients(self, n_agents: int) -> TriggerCoefficients:
        """The per-agent coefficients for a network of ``n_agents`` agents."""
        return TriggerCoefficients(
            bhat_norm=self.bhat_norm,
            pi=_broadcast(self.pi, n_agents, "pi"),
            beta=_broadcast(self.beta, n_agents, "beta"),
            nu=self.nu,
            h0=_broadcast(self.h0, n_agents, "h0"),
        )

    def h_lower_bound(self, t: ArrayLike, n_agents: int) -> FloatArray:
        """``h_i(0) exp(-(beta_i + nu pi_i) t)``, Arsal et al. (2024), eq. (18).

        Returns shape ``(len(t), n_agents)`` (or ``(n_agents,)`` for scalar ``t``).
        """
        c = self.coefficients(n_agents)
        tt = np.asarray(t, dtype=float)
        return np.asarray(c.h0 * np.exp(-np.multiply.outer(tt, c.decay_rate)), dtype=float)

    def __repr__(self) -> str:
        return (
            f"DynamicTrigger(bhat_norm={self.bhat_norm}, pi={self.pi.tolist()}, "
            f"beta={self.beta.tolist()}, nu={self.nu}, h0={self.h0.tolist()})"
        )


class StaticTrigger:
    """A constant-threshold rule: trigger when ``||Bhat|| ||e_i||^2 >= pi_i h_i(0)``.

    This is the dynamic rule (16) with ``h_i`` frozen at ``h_i(0)`` (``beta = nu = 0``),
    the reading of the static comparison of Arsal et al. (2024), Sec. 4.3, used
    by the reproduction (a guess; derivations.md, "The readings of rule (16)").  The paper gives no threshold; deleting
    ``h_i`` literally gives :class:`ZeroThresholdTrigger`, which fires continuously.

    Raises ``ValueError`` for non-positive ``bhat_norm``, ``pi`` or ``h0``.
    """

    kind: Literal["static"] = "static"

    def __init__(self, bhat_norm: float, pi: ArrayLike, h0: ArrayLike) -> None:
        self.bhat_norm = check_positive(bhat_norm, "bhat_norm")
        self.pi = _positive_per_agent(pi, "pi")
        self.h0 = _positive_per_agent(
            h0,
            "h0 (the threshold pi_i h_i(0); h0 = 0 is ZeroThresholdTrigger, which fires continuously)",
        )
        self.n_agents = _agents_of(self.pi, self.h0)

    def coefficients(self, n_agents: int) -> TriggerCoefficients:
        """Per-agent coefficients (``beta = nu = 0``: ``h_i(t) = h_i(0)``)."""
        return TriggerCoefficients(
            bhat_norm=self.bhat_norm,
            pi=_broadcast(self.pi, n_agents, "pi"),
            beta=np.zeros(n_agents),
            nu=0.0,
            h0=_broadcast(self.h0, n_agents, "h0"),
        )

    def threshold(self, n_agents: int) -> FloatArray:
        """``pi_i h_i(0) / ||Bhat||``: the event fires when ``||e_i||^2`` reaches it."""
        c = self.coefficients(n_agents)
        return np.asarray(c.pi * c.h0 / c.bhat_norm, dtype=float)

    def __repr__(self) -> str:
        return f"StaticTrigger(bhat_norm={self.bhat_norm}, pi={self.pi.tolist()}, h0={self.h0.tolist()})"


class ZeroThresholdTrigger:
    """The literal "static" rule: (16) with ``h_i = 0``, i.e. ``||Bhat|| ||e_i||^2 >= 0``.

    The condition holds at every instant (also right after a reset, where
    ``e_i = 0``), so ``t_{k+1}^i = inf{t > t_k^i} = t_k^i``: the inter-event time is
    zero and the agent samples continuously (Zeno by construction).  This object
    states that fact; :meth:`check_simulable` raises :class:`TriggerNotSimulableError`,
    and so does every simulator given this rule.  Use :class:`StaticTrigger`
    (positive constant threshold) or :class:`PeriodicSampler` instead.
    """

    kind: Literal["zero_threshold"] = "zero_threshold"

    def __init__(self, bhat_norm: float) -> None:
        self.bhat_norm = check_positive(bhat_norm, "bhat_norm")
        self.n_agents: int | None = None

    def trigger_function(self, e_sq: ArrayLike) -> FloatArray:
        """``||Bhat|| ||e_i||^2``: non-negative everywhere, so the rule always fires."""
        return np.asarray(self.bhat_norm * np.asarray(e_sq, dtype=float), dtype=float)

    def check_simulable(self) -> None:
        """Always raises: the literal zero-threshold rule has inter-event time 0."""
        raise TriggerNotSimulableError(
            "ZeroThresholdTrigger (h_i = 0 in Arsal et al. (2024), eq. (16)) cannot be simulated: "
            "||Bhat|| ||e_i||^2 >= 0 holds at every instant, so every agent triggers "
            "continuously (inter-event time 0). Use StaticTrigger with a positive threshold "
            "pi_i h_i(0), or PeriodicSampler, for a static comparison."
        )


class PeriodicSampler:
    """Time-triggered sampling: agent ``i`` updates ``u_i`` at ``t = k T_i``, ``k = 0, 1, ...``.

    ``period`` is a scalar (synchronous sampling) or one period per agent.
    The sample times are state independent; simulators stop on them exactly.
    Raises ``ValueError`` for non-positive or non-finite periods.
    """

    kind: Literal["periodic"] = "periodic"

    def __init__(self, period: ArrayLike) -> None:
        self.period = _positive_per_agent(period, "period")
        self.n_agents = _agents_of(self.period)

    def periods(self, n_agents: int) -> FloatArray:
        """Per-agent periods for a network of ``n_agents`` agents."""
        return _broadcast(self.period, n_agents, "period")

    def __repr__(self) -> str:
        return f"PeriodicSampler(period={self.period.tolist()})"


class MixedTrigger:
    """The mixed (relative + dynamic) reading of Arsal et al. (2024), eq. (16).

    Agent ``i`` triggers at

    .. math::

        t_{k+1}^i = \\inf\\{t > t_k^i : ||\\hat B||\\,||e_i||^2 - \\sigma_i \\zeta_i ||s_i||^2
        - \\pi_i h_i \\ge 0\\},
        \\qquad \\dot h_i = -\\beta_i h_i - \\nu (||\\hat B||\\,||e_i||^2 - \\sigma_i \\zeta_i ||s_i||^2).

    This is the reading under which the sigma_i of the printed (42) (``1 - sigma_M``)
    and of (48) (``sigma_i zeta_i ||s_i||^2 + pi_i h_i``) are defined, and under which
    "excluding h_i" leaves a simulable static rule (:class:`RelativeStaticTrigger`).
    Between events ``||Bhat|| ||e_i||^2 - sigma_i zeta_i ||s_i||^2 <= pi_i h_i``, so the
    paper's (17) and (18) hold unchanged: ``h_i(t) >= h_i(0) exp(-(beta_i + nu pi_i) t)``
    (:meth:`h_lower_bound`).  ``sigma = 0`` is :class:`DynamicTrigger`.

    Parameters: ``bhat_norm > 0``; ``sigma`` in ``[0, 1)`` (``1 - sigma_M > 0`` in (42));
    ``zeta`` the positive left null vector used in ``W`` (length ``N``); ``pi, beta, h0 > 0``;
    ``0 < nu < 1``.  Raises ``ValueError`` naming the parameter.
    """

    kind: Literal["mixed"] = "mixed"

    def __init__(
        self,
        bhat_norm: float,
        sigma: ArrayLike,
        zeta: ArrayLike,
        pi: ArrayLike,
        beta: ArrayLike,
        nu: float,
        h0: ArrayLike,
    ) -> None:
        self.bhat_norm = check_positive(bhat_norm, "bhat_norm")
        self.sigma = _per_agent(sigma, "sigma")
        if np.any(self.sigma < 0) or np.any(self.sigma >= 1):
            raise ValueError(f"sigma must lie in [0, 1) for every agent (1 - sigma_M > 0 in (42)), got {self.sigma.tolist()}")
        self.zeta = _positive_per_agent(zeta, "zeta")
        if self.zeta.ndim != 1:
            raise ValueError("zeta must be a 1-D array with one entry per agent")
        self.nu = check_probability(nu, "nu")
        self.pi = _positive_per_agent(pi, "pi")
        self.beta = _positive_per_agent(beta, "beta")
        self.h0 = _positive_per_agent(h0, "h0 (h_i(0))")
        self.n_agents = _agents_of(self.zeta, self.sigma, self.pi, self.beta, self.h0)

    def _p(self, n_agents: int) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        if self.zeta.shape[0] != n_agents:
            raise ValueError(f"zeta has {self.zeta.shape[0]} entries but the network has {n_agents} agents")
        return (
            _broadcast(self.sigma, n_agents, "sigma") * self.zeta,
            _broadcast(self.pi, n_agents, "pi"),
            _broadcast(self.beta, n_agents, "beta"),
            _broadcast(self.h0, n_agents, "h0"),
        )

    def initial_h(self, n_agents: int) -> FloatArray:
        """``h_i(0)`` for every agent."""
        return self._p(n_agents)[3]

    def trigger_function(self, e_sq: ArrayLike, s_sq: ArrayLike, h: ArrayLike) -> FloatArray:
        """``g_i = ||Bhat|| ||e_i||^2 - sigma_i zeta_i ||s_i||^2 - pi_i h_i`` (an event when ``g_i >= 0``)."""
        e2 = np.asarray(e_sq, dtype=float)
        sz, pi, _, _ = self._p(e2.shape[-1])
        return np.asarray(self.bhat_norm * e2 - sz * np.asarray(s_sq) - pi * np.asarray(h), dtype=float)

    def h_rate(self, e_sq: ArrayLike, s_sq: ArrayLike, h: ArrayLike) -> FloatArray:
        """``h_i' = -beta_i h_i - nu (||Bhat|| ||e_i||^2 - sigma_i zeta_i ||s_i||^2)``."""
        e2 = np.asarray(e_sq, dtype=float)
        sz, _, beta, _ = self._p(e2.shape[-1])
        return np.asarray(
            -beta * np.asarray(h) - self.nu * (self.bhat_norm * e2 - sz * np.asarray(s_sq)), dtype=float
        )

    def decay_condition(self) -> FloatArray:
        """``beta_i - (1 - nu) pi_i``: the corrected (41) needs it positive (as for :class:`DynamicTrigger`)."""
        return np.asarray(self.beta - (1.0 - self.nu) * self.pi, dtype=float)

    def h_lower_bound(self, t: ArrayLike, n_agents: int) -> FloatArray:
        """``h_i(0) exp(-(beta_i + nu pi_i) t)``, eq. (18) (it holds under this reading too)."""
        _, pi, beta, h0 = self._p(n_agents)
        return np.asarray(h0 * np.exp(-np.multiply.outer(np.asarray(t, dtype=float), beta + self.nu * pi)), dtype=float)

    def __repr__(self) -> str:
        return (
            f"MixedTrigger(bhat_norm={self.bhat_norm}, sigma={self.sigma.tolist()}, pi={self.pi.tolist()}, "
            f"beta={self.beta.tolist()}, nu={self.nu}, h0={self.h0.tolist()})"
        )


class RelativeStaticTrigger:
    """A relative static rule: trigger when ``||Bhat|| ||e_i||^2 >= sigma_i zeta_i ||s_i||^2``.

    :class:`MixedTrigger` with ``h_i`` excluded (Arsal et al. (2024), Sec. 3: "Excluding
    h_i(t) reduces this scheme to a static ET mechanism"); unlike
    :class:`ZeroThresholdTrigger` (the same deletion in the sigma-free reading) right after
    an event ``g_i = -sigma_i zeta_i ||s_i||^2 < 0`` while ``s_i != 0``, so the rule
    is simulable; no positive inter-event time is guaranteed near consensus
    (``s_i -> 0``).  ``sigma`` in ``(0, 1)``; ``zeta > 0``, one entry per agent (a 1-D array).
    """

    kind: Literal["relative_static"] = "relative_static"

    def __init__(self, bhat_norm: float, sigma: ArrayLike, zeta: ArrayLike) -> None:
        self.bhat_norm = check_positive(bhat_norm, "bhat_norm")
        self.sigma = _positive_per_agent(sigma, "sigma")
        if np.any(self.sigma >= 1):
            raise ValueError(f"sigma must lie in (0, 1) for every agent, got {self.sigma.tolist()}")
        self.zeta = _positive_per_agent(zeta, "zeta")
        if self.zeta.ndim != 1:  # as in MixedTrigger: a scalar zeta would fail later, unnamed
            raise ValueError("zeta must be a 1-D array with one entry per agent")
        self.n_agents = _agents_of(self.zeta, self.sigma)

    def initial_h(self, n_agents: int) -> FloatArray:
        """No internal variable: zeros."""
        return np.zeros(n_agents)

    def trigger_function(self, e_sq: ArrayLike, s_sq: ArrayLike, h: ArrayLike) -> FloatArray:
        """``g_i = ||Bhat|| ||e_i||^2 - sigma_i zeta_i ||s_i||^2``."""
        e2 = np.asarray(e_sq, dtype=float)
        n = e2.shape[-1]
        if self.zeta.shape[0] != n:
            raise ValueError(f"zeta has {self.zeta.shape[0]} entries but the network has {n} agents")
        sz = _broadcast(self.sigma, n, "sigma") * self.zeta
        return np.asarray(self.bhat_norm * e2 - sz * np.asarray(s_sq), dtype=float)

    def h_rate(self, e_sq: ArrayLike, s_sq: ArrayLike, h: ArrayLike) -> FloatArray:
        """``0``: the static rule has no internal variable."""
        return np.zeros_like(np.asarray(h, dtype=float))

    def __repr__(self) -> str:
        return f"RelativeStaticTrigger(bhat_norm={self.bhat_norm}, sigma={self.sigma.tolist()})"


TriggerRule = DynamicTrigger | StaticTrigger | ZeroThresholdTrigger | PeriodicSampler


def bhat_norm(P: ArrayLike, B: ArrayLike) -> float:
    """``||Bhat||_2`` with ``Bhat = P B B^T P`` (Arsal et al. (2024), eq. (16)).

    Equals ``||B^T P||_2^2``.  Raises ``ValueError`` for non-square ``P``, a
    ``B`` whose row count differs, or NaN/inf.
    """
    Pm = as_square_matrix(P, "P")
    Bm = as_matrix(B, "B", rows=Pm.shape[0])
    return float(np.linalg.norm(Bm.T @ Pm, 2) ** 2)


def bhat_norm_from_gain(K: ArrayLike, mu: float) -> float:
    """``||Bhat|| = ||K||_2^2 / mu^2`` when ``K = mu B^T P`` (Arsal et al. (2024), Theorem 1)."""
    Km = as_matrix(K, "K")
    mu = check_positive(mu, "mu")
    return float(np.linalg.norm(Km, 2) ** 2 / mu**2)


# ---------------------------------------------------------------------------
# Lyapunov function and the Zeno bound (Theorem 3)
# ---------------------------------------------------------------------------


def _graph(adjacency: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Validated dense adjacency and its Laplacian ``L = D - A`` (consensus_verify.graphs)."""
    from consensus_verify.graphs import laplacian, validate_adjacency

    checked = validate_adjacency(adjacency)
    adj = np.asarray(checked.toarray() if hasattr(checked, "toarray") else checked, dtype=float)
    return adj, np.asarray(laplacian(adj), dtype=float)


def _check_zeta(zeta: ArrayLike, L: FloatArray) -> FloatArray:
    z = as_vector(zeta, "zeta", size=L.shape[0])
    if np.any(z <= 0):
        raise ValueError(
            f"zeta must be entrywise positive (Lemma 1 needs a strongly connected graph), got {z.tolist()}"
        )
    # zeta^T L = 0 up to round-off: entries of zeta^T L are sums of N products of
    # O(||L||) numbers, so 1e-8 relative to ||zeta|| ||L|| is ~1e6 x machine
    # precision and still rejects a vector from another graph (O(1) residual).
    resid = float(np.linalg.norm(z @ L))
    scale = float(np.linalg.norm(z)) * max(float(np.linalg.norm(L, 2)), 1.0)
    if resid > 1e-8 * scale:
        raise ValueError(
            f"zeta is not a left null vector of the Laplacian: ||zeta^T L|| = {resid:.3g} "
            f"(relative {resid / scale:.3g})"
        )
    return z


def lyapunov_value(
    x: ArrayLike,
    xhat: ArrayLike,
    h: ArrayLike,
    adjacency: ArrayLike,
    P: ArrayLike,
    Gamma: ArrayLike,
    zeta: ArrayLike,
) -> float:
    """The Lyapunov function of Arsal et al. (2024), proof of Theorem 1 (eq. (19) ff.).

    .. math::

        W = \\tilde x^T (I \\otimes \\Gamma) \\tilde x + s^T (\\Upsilon \\otimes P) s + \\sum_i h_i,

    with ``x~ = x - xhat``, ``s = -(L (x) I) xhat`` (eq. (6)) and ``Upsilon = diag(zeta)``.
    ``x``, ``xhat`` have shape ``(N, p)``; ``h`` has length ``N``.
    """
    X = as_matrix(x, "x")
    N, p = X.shape
    Xh = as_matrix(xhat, "xhat", rows=N, cols=p)
    hv = as_vector(h, "h", size=N)
    _, L = _graph(adjacency)
    if L.shape[0] != N:
        raise ValueError(f"adjacency is {L.shape[0]}x{L.shape[0]} but x has {N} agents")
    Pm = as_square_matrix(P, "P", size=p)
    G = as_square_matrix(Gamma, "Gamma", size=p)
    z = as_vector(zeta, "zeta", size=N)
    xt = X - Xh
    S = -(L @ Xh)
    Vo = float(np.einsum("ip,pq,iq->", xt, G, xt))
    Vs = float(np.einsum("i,ip,pq,iq->", z, S, Pm, S))
    return Vo + Vs + float(hv.sum())


def _check_pd(M: FloatArray, name: str) -> float:
    if not np.allclose(M, M.T, rtol=0, atol=1e-12 * max(1.0, float(np.abs(M).max()))):
        raise ValueError(f"{name} must be symmetric")
    lam = float(np.linalg.eigvalsh(M)[0])
    if lam <= 0:
        raise ValueError(f"{name} must be positive definite, smallest eigenvalue {lam:.3g}")
    return lam


def zeno_W0(W_initial: float, zeta: ArrayLike, P: ArrayLike) -> float:
    """``W_0 = sqrt(W(0) / (zeta_m lambda_min(P)))``, Arsal et al. (2024), eq. (46).

    Bounds ``||s(t)|| <= W_0`` as long as ``W(t) <= W(0)``: ``||s||^2 <= V_s /
    (zeta_m lambda_min(P))`` and ``V_s <= V <= W``.
    """
    W = check_positive(W_initial, "W_initial")
    z = as_vector(zeta, "zeta")
    if np.any(z <= 0):
        raise ValueError(f"zeta must be entrywise positive, got {z.tolist()}")
    lam = _check_pd(as_square_matrix(P, "P"), "P")
    return math.sqrt(W / (float(z.min()) * lam))


def disagreement_gain(adjacency: ArrayLike) -> float:
    """``sigma* = min_{x perp 1, ||x|| = 1} ||L x||`` (the corrected Theorem 3, derivations.md).

    For any stacked ``xhat`` and ``s = -(L (x) I) xhat``,
    ``||xhat_j - xhat_i|| <= 2 ||s|| / sigma*``.  It is positive iff the graph has
    a spanning tree (rank ``L = N - 1``); otherwise ``ValueError``.
    """
    _, L = _graph(adjacency)
    N = L.shape[0]
    if N < 2:
        raise ValueError("the network needs at least 2 agents")
    from scipy.linalg import null_space

    Q = null_space(np.ones((1, N)))
    sig = float(np.linalg.svd(L @ Q, compute_uv=False).min())
    # Relative round-off floor of the SVD: N eps ||L||; below it L has rank < N - 1.
    if sig <= 1e3 * N * np.finfo(float).eps * max(1.0, float(np.linalg.norm(L, 2))):
        raise ValueError("the graph has no spanning tree (L has rank < N - 1): sigma* = 0")
    return sig


@dataclass(frozen=True)
class ZenoBound:
    """The inter-event lower bound of Arsal et al. (2024), eq. (49), for every agent.

    .. math::

        \\tau_k^i = t_{k+1}^i - t_k^i \\;\\ge\\; \\frac{1}{\\hat W_{0,i}}
        \\sqrt{\\frac{\\pi_i h_i(0)}{||\\hat B||}}\\; e^{-(\\beta_i + \\nu\\pi_i)\\, t_{k+1}^i / 2}
        = \\text{amplitude}_i \\, e^{-\\text{rate}_i\\, t_{k+1}^i}.

    ``form`` is ``"paper"`` (the printed ``What_0`` of (47)) or ``"corrected"``;
    ``W0`` is (46), ``X0 = sqrt(W(0) / lambda_min(Gamma))`` bounds ``||x~||``.
    """

    form: str
    W0: float
    X0: float
    What0: FloatArray
    amplitude: FloatArray
    rate: FloatArray

    def __call__(self, t_next: ArrayLike, agent: int | None = None) -> FloatArray:
        """The bound for an event at ``t_next`` (all agents, or one ``agent``)."""
        t = np.asarray(t_next, dtype=float)
        if agent is None:
            return np.asarray(
                self.amplitude * np.exp(-np.multiply.outer(t, self.rate)), dtype=float
            )
        return np.asarray(self.amplitude[agent] * np.exp(-self.rate[agent] * t), dtype=float)

    def ratios(
        self, event_times: Sequence[ArrayLike], exclude: Sequence[ArrayLike] | None = None
    ) -> list[FloatArray]:
        """``tau_k^i / bound(t_{k+1}^i)`` for each agent's recorded event sequence.

        ``event_times[i]`` are agent ``i``'s event times in increasing order
        (the first one normally ``t_0^i = 0``).  A ratio below 1 refutes (49)
        for that interval.  ``exclude[i]`` (optional, boolean mask aligned with
        ``event_times[i]``) drops intervals *ending* in an event that the bound
        does not cover, e.g. one forced by a link switch (Theorem 3 assumes a
        fixed graph).
        """
        if len(event_times) != self.amplitude.shape[0]:
            raise ValueError(
                f"event_times has {len(event_times)} agents, the bound has {self.amplitude.shape[0]}"
            )
        out = []
        for i, times in enumerate(event_times):
            t = as_vector(times, f"event_times[{i}]")
            if t.size and np.any(np.diff(t) < 0):
                raise ValueError(f"event_times[{i}] must be non-decreasing")
            tau = np.diff(t)
            r = tau / self(t[1:], agent=i)
            if exclude is not None:
                mask = np.asarray(exclude[i], dtype=bool)
                if mask.shape != t.shape:
                    raise ValueError(f"exclude[{i}] must have the shape of event_times[{i}]")
                r = r[~mask[1:]]
            out.append(np.asarray(r, dtype=float))
        return out

    def min_ratio(
        self, event_times: Sequence[ArrayLike], exclude: Sequence[ArrayLike] | None = None
    ) -> float:
        """Smallest ratio over all agents and intervals (``inf`` if there are none)."""
        rs = [r for r in self.ratios(event_times, exclude) if r.size]
        return float(min(r.min() for r in rs)) if rs else math.inf


def zeno_bound(
    rule: DynamicTrigger,
    *,
    W_initial: float,
    zeta: ArrayLike,
    P: ArrayLike,
    Gamma: ArrayLike,
    A: ArrayLike,
    B: ArrayLike,
    C: ArrayLike,
    K: ArrayLike,
    L_ob: ArrayLike,
    adjacency: ArrayLike,
    U: float,
    H: ArrayLike | None = None,
    form: Literal["paper", "corrected"] = "corrected",
) -> ZenoBound:
    """The Zeno-exclusion bound of Arsal et al. (2024), Theorem 3, eqs. (46)-(49).

    Both forms share (46), ``W_0 = sqrt(W(0) / (zeta_m lambda_min(P)))``
    (:func:`zeno_W0`), and the threshold argument of (48): at an event
    ``||e_i|| = sqrt(pi_i h_i / ||Bhat||) >= sqrt(pi_i h_i(0) / ||Bhat||)
    exp(-(beta_i + nu pi_i) t / 2)`` (eq. (18)), while ``e_i`` grows from 0 no
    faster than ``D^+ ||e_i|| <= ||s_i'|| <= What_{0,i}`` (eq. (47)); hence (49)
    ``tau >= sqrt(pi_i h_i(0) / ||Bhat||) exp(-(beta_i + nu pi_i) t_{k+1} / 2) / What_{0,i}``.
    (The scraped (49) shows only ``pi_i h_i(0)``; the ``sqrt(. / ||Bhat||)`` is the
    placement from (47)-(48), derivations.md.)  They differ in ``What_0``:

    * ``form="paper"``, the printed (47):
      ``What_{0,i} = W_0 (||A|| + ||B K|| d_i + ||L_ob C|| ||L|| sqrt(N) / sqrt(lambda_min(Gamma)) + U)``
      with ``d_i = sum_j a_ij`` and ``||BK|| = mu ||B B^T P||``.  The factor
      printed as "(L N)" is unreadable in the source; ``||L|| sqrt(N)`` is the
      reading used here (``||L|| N`` is larger and only shrinks the bound).  The
      printed derivation multiplies the ``x~`` term by ``W_0`` (it should be
      ``sqrt(V_o / lambda_min(Gamma))``), treats the held ``s_j(t_k^j)`` as
      ``s_i(t)``, and bounds the nonlinear term by the false Lemma 2.
    * ``form="corrected"`` (derivations.md, "Theorem 3", from
      ``s_i' = A s_i + H sum_j a_ij (phi(xhat_j) - phi(xhat_i)) + B K sum_j a_ij
      (s_j(t_k^j) - s_i(t_k^i)) + L_ob C sum_j a_ij (x~_j - x~_i)``):
      ``What_{0,i} = ||A|| W_0 + 2 d_i ||B K|| W_0 + 2 d_i ||L_ob C|| X_0 + 2 d_i ||H|| U W_0 / sigma*``
      with ``X_0 = sqrt(W(0) / lambda_min(Gamma))`` and ``sigma*`` from
      :func:`disagreement_gain`.

    Validity: the corrected bound holds whenever ``W(t) <= W_initial`` on the
    horizon (Theorem 1 gives this with ``W_initial = W(0)``; if its LMIs are not
    certified, pass the measured ``sup_t W(t)``: the derivation only uses
    ``W(t) <= W_initial``), ``U`` bounds the slopes of ``phi`` on the region the
    observer states visit (Assumption 3), and the graph is fixed.

    Parameters
    ----------
    rule:
        The :class:`DynamicTrigger`.  Its ``bhat_norm`` is the one in the threshold
        argument (48); Theorem 1 (hence ``W(t) <= W(0)``) assumes it equals
        ``||P B B^T P||`` (:func:`bhat_norm`), which is not checked here so that a
        ``P`` rebuilt from rounded published gains can be used with a measured
        ``W_initial``.
    W_initial:
        ``W(0)`` (:func:`lyapunov_value`) or an upper bound of ``W`` on the horizon.
    zeta:
        The positive left null vector of ``L`` used in ``W`` (any normalisation).
    U:
        Slope bound of Assumption 3 (``>= 0``).
    """
    if not isinstance(rule, DynamicTrigger):
        raise ValueError(f"the Zeno bound (49) is for DynamicTrigger, got {type(rule).__name__}")
    if form not in ("paper", "corrected"):
        raise ValueError(f"form must be 'paper' or 'corrected', got {form!r}")
    Am = as_square_matrix(A, "A")
    p = Am.shape[0]
    Bm = as_matrix(B, "B", rows=p)
    Cm = as_matrix(C, "C", cols=p)
    Km = as_matrix(K, "K", rows=Bm.shape[1], cols=p)
    Lob = as_matrix(L_ob, "L_ob", rows=p, cols=Cm.shape[0])
    Hm = Bm if H is None else as_matrix(H, "H", rows=p)
    Pm = as_square_matrix(P, "P", size=p)
    Gm = as_square_matrix(Gamma, "Gamma", size=p)
    Uv = check_positive(U, "U", allow_zero=True)
    lamG = _check_pd(Gm, "Gamma")
    from consensus_verify.graphs import is_strongly_connected

    adj, L = _graph(adjacency)
    N = L.shape[0]
    if not is_strongly_connected(adj):
        raise ValueError(
            "the graph is not strongly connected (Assumption 2 of Arsal et al. (2024))"
        )
    z = _check_zeta(zeta, L)
    c = rule.coefficients(N)
    W0 = zeno_W0(W_initial, z, Pm)
    X0 = math.sqrt(float(W_initial) / lamG)
    d = np.diag(L).copy()
    nA = float(np.linalg.norm(Am, 2))
    nBK = float(np.linalg.norm(Bm @ Km, 2))
    nLC = float(np.linalg.norm(Lob @ Cm, 2))
    if form == "paper":
        nL = float(np.linalg.norm(L, 2))
        What0 = W0 * (nA + nBK * d + nLC * nL * math.sqrt(N) / math.sqrt(lamG) + Uv)
    else:
        sig = disagreement_gain(adj)
        nH = float(np.linalg.norm(Hm, 2))
        What0 = nA * W0 + 2 * d * nBK * W0 + 2 * d * nLC * X0 + 2 * d * nH * Uv * W0 / sig
    What0 = np.asarray(What0, dtype=float) * np.ones(N)
    amp = np.sqrt(c.pi * c.h0 / c.bhat_norm) / What0
    return ZenoBound(form=form, W0=W0, X0=X0, What0=What0, amplitude=amp, rate=c.decay_rate / 2.0)
