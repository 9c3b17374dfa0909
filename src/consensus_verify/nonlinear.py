"""Slope-bounded nonlinearities (Arsal et al. (2024), Assumption 3) and their Lemma 2.

Arsal et al. consider agents ``x' = A x + H phi(x) + B u`` whose nonlinearity is a
vector of scalar functions, each acting on one state component,

    phi(x) = [f_1(x[k_1]), ..., f_m(x[k_m])],

with the slope (divided-difference) bounds of Assumption 3,

    U_l^m <= (f_l(p) - f_l(q)) / (p - q) <= U_l^M      for p != q in the region,

and the single constant ``U = max_l max(|U_l^M|, |U_l^m|)``.  Because the
selected components ``k_l`` are distinct, ``||phi(p) - phi(q)|| <= U ||p - q||``
for state vectors ``p, q`` whose selected components lie in the region.

The example of the paper is the cubic drag ``f(v) = -k v^3`` (:class:`CubicDrag`),
which is only *locally* Lipschitz: on ``|v| <= v_max`` its slope lies in
``[-3 k v_max^2, 0]``, so ``U = 3 k v_max^2``.  A bound ``U`` is therefore a
statement about a region, and a trajectory has to be checked to stay inside it
(:func:`check_region`).

Lemma 2 of the paper (quoted from its ref. [18]) claims

    || sum_j c_ij (phi(x_j) - phi(x_i)) || <= U || sum_j c_ij (x_j - x_i) ||,   c_ij >= 0.

This is **false** as soon as agent ``i`` has two neighbours and ``phi`` is not
linear: the right-hand side vanishes when the neighbours balance around ``x_i``,
the left-hand side does not (:func:`lemma2_counterexample`).  What does hold is
the triangle-inequality version ``<= U sum_j c_ij ||x_j - x_i||``
(:func:`lemma2_evaluate` returns both sides of both statements).

Examples
--------
>>> drag = CubicDrag(k=0.15, v_max=1.0, state_dim=6, indices=(3, 4, 5))
>>> round(drag.U, 6)
0.45
>>> w = lemma2_counterexample()
>>> w.evaluation.rhs, w.evaluation.lhs > 0
(0.0, True)
"""

from __future__ import annotations

import itertools
import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from consensus_verify._validation import (
    FloatArray,
    as_matrix,
    as_vector,
    check_finite_scalar,
    check_positive,
)

__all__ = [
    "SlopeBoundedNonlinearity",
    "CubicDrag",
    "SineNonlinearity",
    "cubic_drag_U",
    "cubic_drag_vmax",
    "RegionCheck",
    "check_region",
    "Lemma2Evaluation",
    "lemma2_evaluate",
    "Lemma2Counterexample",
    "lemma2_counterexample",
    "StackedCouplingBound",
    "stacked_coupling_bound",
]

#: Relative tolerance for comparing the two sides of Lemma 2: both sides are sums
#: of at most a few hundred products of O(1) numbers, so round-off is ~1e-15
#: relative; 1e-10 leaves five orders of magnitude for badly scaled inputs while
#: still separating a real violation (the witnesses violate by O(1) relative).
LEMMA2_RTOL = 1e-10


# ---------------------------------------------------------------------------
# The class of nonlinearities
# ---------------------------------------------------------------------------


class SlopeBoundedNonlinearity(ABC):
    """``phi(x) = [f_l(x[k_l])]_l`` with slope bounds on a box region (Assumption 3).

    Subclasses implement :meth:`component` (the scalar functions, vectorised) and
    :attr:`lower_slopes` / :attr:`upper_slopes` (the ``U_l^m``, ``U_l^M``), and set
    :attr:`region_bound`: the bounds hold for ``|x[k_l]| <= region_bound`` (``None``
    means globally).

    Parameters
    ----------
    state_dim:
        Dimension ``p`` of the state vector ``x``.
    indices:
        The distinct state components ``k_1, ..., k_m`` the ``m`` outputs act on.
    """

    def __init__(self, state_dim: int, indices: Sequence[int]) -> None:
        if int(state_dim) != state_dim or state_dim < 1:
            raise ValueError(f"state_dim must be a positive integer, got {state_dim!r}")
        idx = tuple(int(i) for i in indices)
        if not idx:
            raise ValueError("indices must name at least one state component")
        if len(set(idx)) != len(idx):
            raise ValueError(
                f"indices must be distinct (got {idx}); with a repeated component "
                "||phi(p) - phi(q)|| <= U ||p - q|| fails"
            )
        if min(idx) < 0 or max(idx) >= state_dim:
            raise ValueError(f"indices {idx} out of range for state_dim {state_dim}")
        self.state_dim = int(state_dim)
        self.indices = idx

    # -- to implement -------------------------------------------------------
    @abstractmethod
    def component(self, values: FloatArray) -> FloatArray:
        """Apply ``f_l`` to ``values[..., l]`` for every ``l`` (shape ``(..., m)``)."""

    @property
    @abstractmethod
    def lower_slopes(self) -> FloatArray:
        """``U_l^m`` for ``l = 1..m`` (valid on the region)."""

    @property
    @abstractmethod
    def upper_slopes(self) -> FloatArray:
        """``U_l^M`` for ``l = 1..m`` (valid on the region)."""

    @property
    @abstractmethod
    def region_bound(self) -> float | None:
        """Bound ``r`` on ``|x[k_l]|`` where the slope bounds hold; ``None``: everywhere."""

    # -- derived ------------------------------------------------------------
    @property
    def output_dim(self) -> int:
        """``m``, the number of scalar nonlinearities."""
        return len(self.indices)

    @property
    def U(self) -> float:
        """``U = max_l max(|U_l^M|, |U_l^m|)`` (Arsal et al. (2024), Assumption 3 / Lemma 2)."""
        return float(max(np.max(np.abs(self.lower_slopes)), np.max(np.abs(self.upper_slopes))))

    def H_columns(self) -> FloatArray:
        """The ``p x m`` selection matrix ``E`` with ``E[k_l, l] = 1`` (``x[k] = E^T x``)."""
        E = np.zeros((self.state_dim, self.output_dim))
        E[list(self.indices), range(self.output_dim)] = 1.0
        return E

    def selected(self, x: ArrayLike, name: str = "x") -> FloatArray:
        """The components ``x[..., k_l]`` (checked: finite, last axis of length ``p``)."""
        arr = np.asarray(x, dtype=float)
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} contains NaN or inf; all entries must be finite")
        if arr.ndim == 0 or arr.shape[-1] != self.state_dim:
            raise ValueError(
                f"{name} must have last axis of length state_dim = {self.state_dim}, "
                f"got shape {arr.shape}"
            )
        return arr[..., list(self.indices)]

    def __call__(self, x: ArrayLike) -> FloatArray:
        """``phi(x)`` for a state ``x`` of shape ``(p,)`` or a stack ``(..., p)``."""
        return self.component(self.selected(x))

    def in_region(self, x: ArrayLike) -> bool:
        """Whether every selected component of ``x`` (any shape ``(..., p)``) is in the region."""
        vals = self.selected(x)
        r = self.region_bound
        return True if r is None else bool(np.all(np.abs(vals) <= r))

    def divided_differences(self, p: ArrayLike, q: ArrayLike) -> FloatArray:
        """``(f_l(p_l) - f_l(q_l)) / (p_l - q_l)`` per component (``nan`` where ``p_l == q_l``)."""
        pv, qv = self.selected(p, "p"), self.selected(q, "q")
        num = self.component(pv) - self.component(qv)
        den = pv - qv
        with np.errstate(divide="ignore", invalid="ignore"):
            out = np.where(den != 0, num / np.where(den != 0, den, 1.0), np.nan)
        return np.asarray(out, dtype=float)


def _check_k(k: float) -> float:
    k = check_finite_scalar(k, "k")
    if k < 0:
        raise ValueError(
            f"k = {k} < 0: the drag phi(v) = -k v^3 needs k >= 0 (k < 0 is a cubic thrust, "
            "whose velocities escape in finite time; pass |k| if the sign convention was phi = +k v^3)"
        )
    return k


def cubic_drag_U(k: float, v_max: float) -> float:
    """``U = 3 k v_max^2``: slope bound of ``-k v^3`` on ``|v| <= v_max`` (Arsal et al. (2024), Assumption 3).

    The derivative ``-3 k v^2`` lies in ``[-3 k v_max^2, 0]`` there, and every divided
    difference ``-k (p^2 + p q + q^2)`` is a derivative value (mean-value theorem).
    """
    k = _check_k(k)
    v_max = check_positive(v_max, "v_max")
    return 3.0 * k * v_max**2


def cubic_drag_vmax(k: float, U: float) -> float:
    """The inverse of :func:`cubic_drag_U`: the largest ``v_max`` with ``3 k v_max^2 <= U``.

    Returns ``inf`` for ``k = 0`` (a zero drag is globally slope-bounded).
    """
    k = _check_k(k)
    U = check_positive(U, "U")
    return math.inf if k == 0 else math.sqrt(U / (3.0 * k))


class CubicDrag(SlopeBoundedNonlinearity):
    """The cubic drag ``f(v) = -k v^3`` on the components ``indices`` (Arsal et al. (2024), Sec. 4).

    Slope bounds on ``|v| <= v_max``: ``U^m = -3 k v_max^2``, ``U^M = 0``, hence
    ``U = 3 k v_max^2``.  Outside this box the bound does not hold: the cubic is
    not globally Lipschitz.

    Raises ``ValueError`` for ``k < 0`` (sign slip, see :func:`cubic_drag_U`),
    ``v_max <= 0`` and NaN/inf.
    """

    def __init__(
        self,
        k: float,
        v_max: float,
        *,
        state_dim: int = 1,
        indices: Sequence[int] | None = None,
    ) -> None:
        super().__init__(state_dim, tuple(range(state_dim)) if indices is None else indices)
        self.k = _check_k(k)
        self.v_max = check_positive(v_max, "v_max")

    def component(self, values: FloatArray) -> FloatArray:
        return np.asarray(-self.k * np.asarray(values, dtype=float) ** 3, dtype=float)

    @property
    def lower_slopes(self) -> FloatArray:
        return np.full(self.output_dim, -3.0 * self.k * self.v_max**2)

    @property
    def upper_slopes(self) -> FloatArray:
        return np.zeros(self.output_dim)

    @property
    def region_bound(self) -> float:
        return self.v_max

    @classmethod
    def from_U(
        cls, k: float, U: float, *, state_dim: int = 1, indices: Sequence[int] | None = None
    ) -> CubicDrag:
        """The drag whose region is the largest box with slope bound ``U`` (needs ``k > 0``)."""
        v_max = cubic_drag_vmax(k, U)
        if math.isinf(v_max):
            raise ValueError("k = 0: every v_max gives U = 0; choose v_max directly")
        return cls(k, v_max, state_dim=state_dim, indices=indices)

    def __repr__(self) -> str:
        return f"CubicDrag(k={self.k}, v_max={self.v_max}, indices={self.indices})"


class SineNonlinearity(SlopeBoundedNonlinearity):
    """``f(v) = a sin(v)``: globally slope-bounded with ``U^m = -|a|``, ``U^M = |a|``.

    A globally Lipschitz member of the class, showing that the failure of Lemma 2
    has nothing to do with the cubic being only locally Lipschitz.
    """

    def __init__(
        self, amplitude: float, *, state_dim: int = 1, indices: Sequence[int] | None = None
    ) -> None:
        super().__init__(state_dim, tuple(range(state_dim)) if indices is None else indices)
        self.amplitude = check_finite_scalar(amplitude, "amplitude")

    def component(self, values: FloatArray) -> FloatArray:
        return np.asarray(self.amplitude * np.sin(values), dtype=float)

    @property
    def lower_slopes(self) -> FloatArray:
        return np.full(self.output_dim, -abs(self.amplitude))

    @property
    def upper_slopes(self) -> FloatArray:
        return np.full(self.output_dim, abs(self.amplitude))

    @property
    def region_bound(self) -> None:
        return None

    def __repr__(self) -> str:
        return f"SineNonlinearity(amplitude={self.amplitude}, indices={self.indices})"


# ---------------------------------------------------------------------------
# Region check
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class RegionCheck:
    """Did a trajectory stay where the slope bound ``U`` holds?

    ``max_abs`` is the largest ``|x[k_l]|`` reached, ``bound`` the region's bound
    (``inf`` for a global nonlinearity), ``first_exit_index`` / ``first_exit_time``
    the first sample outside (``None`` if it never left).
    """

    inside: bool
    max_abs: float
    bound: float
    first_exit_index: int | None
    first_exit_time: float | None
    n_samples: int

    @property
    def margin(self) -> float:
        """``bound - max_abs`` (negative when the trajectory left the region)."""
        return self.bound - self.max_abs


def check_region(
    nonlinearity: SlopeBoundedNonlinearity,
    trajectory: ArrayLike,
    times: ArrayLike | None = None,
    *,
    strict: bool = False,
) -> RegionCheck:
    """Check that a trajectory stays inside the region where ``U`` holds.

    The proof of Arsal et al. (2024) applies Assumption 3 along the trajectories
    (eqs. (19)-(24) to ``x_i, x^_i``; eq. (35) to ``x^_j``), but the cubic drag is
    only slope-bounded on ``|v| <= v_max`` and the paper gives no invariance
    argument, so a simulation must check it.

    Parameters
    ----------
    trajectory:
        Samples with time along the first axis and the state along the last,
        e.g. shape ``(T, p)`` or ``(T, N, p)`` for ``N`` agents.  Check the true
        states and the observer states (stack them on a middle axis).
    times:
        Optional sample times (length ``T``) to report ``first_exit_time``.
    strict:
        Raise ``ValueError`` (with the exit time and the value reached) instead of
        returning a failed check.
    """
    arr = np.asarray(trajectory, dtype=float)
    if arr.ndim < 2:
        raise ValueError(f"trajectory must have a time axis and a state axis, got shape {arr.shape}")
    vals = np.abs(nonlinearity.selected(arr, "trajectory"))
    per_sample = vals.reshape(arr.shape[0], -1).max(axis=1)
    t_arr: FloatArray | None = None
    if times is not None:
        t_arr = as_vector(times, "times", size=arr.shape[0])
    r = nonlinearity.region_bound
    bound = math.inf if r is None else float(r)
    outside = np.flatnonzero(per_sample > bound)
    first = int(outside[0]) if outside.size else None
    first_t = None if (first is None or t_arr is None) else float(t_arr[first])
    result = RegionCheck(
        inside=first is None,
        max_abs=float(per_sample.max()),
        bound=bound,
        first_exit_index=first,
        first_exit_time=first_t,
        n_samples=int(arr.shape[0]),
    )
    if strict and not result.inside:
        when = f"time {first_t}" if first_t is not None else f"sample {first}"
        raise ValueError(
            f"trajectory leaves the region |x[k]| <= {bound} where U = {nonlinearity.U:.6g} holds "
            f"at {when}; max |x[k]| reached = {result.max_abs:.6g}"
        )
    return result


# ---------------------------------------------------------------------------
# Lemma 2
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Lemma2Evaluation:
    """Both sides of Lemma 2 as printed and of the weaker statement that holds.

    * ``lhs``      = ``|| sum_j c_j (phi(x_j) - phi(x_i)) ||``
    * ``rhs``      = ``U || sum_j c_j (x_j - x_i) ||``           (Lemma 2 as printed; false)
    * ``weak_rhs`` = ``U sum_j c_j || x_j - x_i ||``             (true, see :func:`lemma2_evaluate`)
    """

    lhs: float
    rhs: float
    weak_rhs: float
    U: float

    def _tol(self) -> float:
        return LEMMA2_RTOL * max(self.lhs, self.weak_rhs, 1e-300)

    @property
    def printed_holds(self) -> bool:
        """``lhs <= rhs`` up to round-off (:data:`LEMMA2_RTOL`)."""
        return self.lhs <= self.rhs + self._tol()

    @property
    def weak_holds(self) -> bool:
        """``lhs <= weak_rhs`` up to round-off (:data:`LEMMA2_RTOL`)."""
        return self.lhs <= self.weak_rhs + self._tol()

    @property
    def violation(self) -> float:
        """``lhs - rhs``: positive when the printed Lemma 2 fails."""
        return self.lhs - self.rhs


def lemma2_evaluate(
    nonlinearity: SlopeBoundedNonlinearity,
    x_i: ArrayLike,
    x_neighbours: ArrayLike,
    weights: ArrayLike,
    *,
    U: float | None = None,
) -> Lemma2Evaluation:
    """Evaluate both sides of Arsal et al. (2024), Lemma 2, and of its corrected form.

    Lemma 2 (as printed, from the paper's ref. [18]):
    ``||sum_j c_ij (phi(x_j) - phi(x_i))|| <= U ||sum_j c_ij (x_j - x_i)||``.
    It is false for two or more neighbours (see :func:`lemma2_counterexample`).

    The weaker statement returned as ``weak_rhs`` holds:

        ||sum_j c_ij (phi(x_j) - phi(x_i))|| <= U sum_j c_ij ||x_j - x_i||.

    *Proof sketch.*  (i) For states ``p, q`` whose selected components are in the
    region, ``|f_l(p_{k_l}) - f_l(q_{k_l})| <= U |p_{k_l} - q_{k_l}|`` by Assumption 3;
    squaring and summing over ``l`` (the ``k_l`` are distinct) gives
    ``||phi(p) - phi(q)|| <= U ||p - q||``.  (ii) The triangle inequality and
    ``c_ij >= 0`` give ``||sum_j c_ij (phi(x_j) - phi(x_i))|| <= sum_j c_ij
    ||phi(x_j) - phi(x_i)||``, and (i) finishes.  (By Cauchy-Schwarz the right side is
    also ``<= U sqrt(d_i) (sum_j c_ij ||x_j - x_i||^2)^(1/2)``, ``d_i = sum_j c_ij``.)
    The printed version would need the divided differences ``sigma_j`` in
    ``phi(x_j) - phi(x_i) = diag(sigma_j) (x_j - x_i)`` to be equal for all ``j``:
    true for a single neighbour or a linear ``phi``, false otherwise, because
    ``sum_j c_ij (x_j - x_i)`` can vanish while ``sum_j c_ij sigma_j (x_j - x_i)`` does not.

    Parameters
    ----------
    x_i:
        State of agent ``i``, shape ``(p,)``.
    x_neighbours:
        States ``x_j``, shape ``(n, p)``.
    weights:
        ``c_ij >= 0``, shape ``(n,)``.
    U:
        Slope bound; default ``nonlinearity.U``.

    Raises ``ValueError`` for shape mismatch, NaN/inf, negative weights, or points
    outside the region where the slope bound holds (there the lemma says nothing).
    """
    p = nonlinearity.state_dim
    xi = as_vector(x_i, "x_i", size=p)
    xj = as_matrix(x_neighbours, "x_neighbours", cols=p)
    c = as_vector(weights, "weights", size=xj.shape[0])
    if np.any(c < 0):
        raise ValueError(f"weights must be >= 0 (c_ij >= 0 in Lemma 2), got {c}")
    if not (nonlinearity.in_region(xi) and nonlinearity.in_region(xj)):
        raise ValueError(
            f"points outside the region |x[k]| <= {nonlinearity.region_bound} where the slope "
            "bound U holds; Lemma 2 says nothing there"
        )
    u = nonlinearity.U if U is None else check_positive(U, "U", allow_zero=True)
    dphi = nonlinearity(xj) - nonlinearity(xi)[None, :]
    dx = xj - xi[None, :]
    lhs = float(np.linalg.norm(c @ dphi))
    rhs = float(u * np.linalg.norm(c @ dx))
    weak = float(u * np.sum(c * np.linalg.norm(dx, axis=1)))
    return Lemma2Evaluation(lhs=lhs, rhs=rhs, weak_rhs=weak, U=float(u))


@dataclass(frozen=True)
class Lemma2Counterexample:
    """A checked witness against Lemma 2: the data and both sides evaluated."""

    nonlinearity: SlopeBoundedNonlinearity
    x_i: FloatArray
    x_neighbours: FloatArray
    weights: FloatArray
    evaluation: Lemma2Evaluation

    def describe(self) -> str:
        """A one-line readable statement of the witness."""
        e = self.evaluation
        comp = self.nonlinearity.indices[0]
        xs = ", ".join(f"{v:g}" for v in self.x_neighbours[:, comp])
        cs = ", ".join(f"{v:g}" for v in self.weights)
        return (
            f"{self.nonlinearity!r}: x_i = {self.x_i[comp]:g}, x_j = ({xs}), c = ({cs}): "
            f"||sum c (phi(x_j)-phi(x_i))|| = {e.lhs:.6g} > U ||sum c (x_j-x_i)|| = {e.rhs:.6g} "
            f"(U = {e.U:.6g}); weak bound U sum c ||x_j-x_i|| = {e.weak_rhs:.6g} holds"
        )


def lemma2_counterexample(
    nonlinearity: SlopeBoundedNonlinearity | None = None,
    *,
    levels: Sequence[float] = (-1.0, -0.5, 0.0, 0.5, 1.0),
    weights: Sequence[float] = (1.0, 2.0),
    n_neighbours: int = 2,
) -> Lemma2Counterexample:
    """Find a readable witness that Arsal et al. (2024), Lemma 2 is false.

    Deterministic exhaustive search over a small grid: the first selected component
    of ``x_i`` and of ``n_neighbours`` neighbours takes the values
    ``levels * region_bound`` (``levels`` as given for a global nonlinearity), all
    other components are 0, and the weights range over ``weights``.  Among the
    violations, those with the smallest total weight are preferred, then the
    largest ``lhs - rhs``, then grid order, so the result is reproducible and its
    numbers are short.  The witness is re-evaluated with :func:`lemma2_evaluate`.

    The default nonlinearity is ``CubicDrag(k=1, v_max=1)`` (scalar state),
    for which the witness is ``x_i = -0.5``, ``x_j = (-1, 0)``, ``c = (1, 1)``:
    ``sum c (x_j - x_i) = 0`` but ``sum c (phi(x_j) - phi(x_i)) = 0.75``.

    Raises ``LookupError`` if the grid contains no violation (e.g. a linear phi,
    for which the lemma is true).
    """
    phi = CubicDrag(1.0, 1.0) if nonlinearity is None else nonlinearity
    if n_neighbours < 1:
        raise ValueError(f"n_neighbours must be >= 1, got {n_neighbours}")
    scale = 1.0 if phi.region_bound is None else float(phi.region_bound)
    vals = [float(v) * scale for v in levels]
    if any(abs(v) > scale * (1 + 1e-12) for v in vals) and phi.region_bound is not None:
        raise ValueError("levels must lie in [-1, 1] (they are scaled by the region bound)")
    comp = phi.indices[0]
    p = phi.state_dim

    def state(v: float) -> FloatArray:
        x = np.zeros(p)
        x[comp] = v
        return x

    best: tuple[float, float, int] | None = None
    best_data: tuple[FloatArray, FloatArray, FloatArray] | None = None
    order = 0
    for cs in itertools.product(sorted(float(w) for w in weights), repeat=n_neighbours):
        for vi in vals:
            for vj in itertools.combinations_with_replacement(vals, n_neighbours):
                xi, xj, c = state(vi), np.array([state(v) for v in vj]), np.array(cs)
                ev = lemma2_evaluate(phi, xi, xj, c)
                order += 1
                if ev.printed_holds:
                    continue
                key = (float(np.sum(c)), -ev.violation, order)
                if best is None or key < best:
                    best, best_data = key, (xi, xj, c)
    if best_data is None:
        raise LookupError(f"no Lemma 2 violation on the grid for {phi!r} (is phi linear?)")
    xi, xj, c = best_data
    ev = lemma2_evaluate(phi, xi, xj, c)
    if ev.printed_holds or not ev.weak_holds:  # pragma: no cover - re-check of the search
        raise AssertionError("re-evaluated witness does not behave as found")
    return Lemma2Counterexample(phi, xi, xj, c, ev)


@dataclass(frozen=True)
class StackedCouplingBound:
    """The stacked form of Lemma 2 used in Arsal et al. (2024), eq. (35).

    * ``lhs``           = ``psi^T (L^T L (x) I) psi = sum_i ||sum_j c_ij (phi(x_j) - phi(x_i))||^2``
    * ``printed_rhs``   = ``U^2 sum_i ||s_i||^2``, ``s_i = sum_j c_ij (x_j - x_i)``  (eq. (35); false)
    * ``corrected_rhs`` = ``U^2 sum_i (sum_j c_ij ||x_j - x_i||)^2``                (true)
    """

    lhs: float
    printed_rhs: float
    corrected_rhs: float

    @property
    def printed_holds(self) -> bool:
        return self.lhs <= self.printed_rhs + LEMMA2_RTOL * max(self.lhs, self.corrected_rhs, 1e-300)

    @property
    def corrected_holds(self) -> bool:
        return self.lhs <= self.corrected_rhs + LEMMA2_RTOL * max(self.lhs, self.corrected_rhs, 1e-300)


def stacked_coupling_bound(
    nonlinearity: SlopeBoundedNonlinearity, adjacency: ArrayLike, states: ArrayLike
) -> StackedCouplingBound:
    """Evaluate Arsal et al. (2024), eq. (35), and its corrected form, for all agents.

    ``adjacency`` is ``c_ij = a_ij >= 0`` (``N x N``), ``states`` the ``x^_j``, shape
    ``(N, p)``.  Since ``(L psi)_i = -sum_j a_ij (phi(x_j) - phi(x_i))`` the left side
    is ``psi^T (L^T L (x) I) psi``.
    """
    p = nonlinearity.state_dim
    X = as_matrix(states, "states", cols=p)
    n = X.shape[0]
    Cw = as_matrix(adjacency, "adjacency", rows=n, cols=n)
    if np.any(Cw < 0):
        raise ValueError("adjacency must be entrywise >= 0")
    lhs = pr = cr = 0.0
    for i in range(n):
        ev = lemma2_evaluate(nonlinearity, X[i], X, Cw[i])
        lhs += ev.lhs**2
        pr += ev.rhs**2
        cr += ev.weak_rhs**2
    return StackedCouplingBound(lhs=lhs, printed_rhs=pr, corrected_rhs=cr)
