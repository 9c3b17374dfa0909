"""Input validation shared by every module.

Every public function of consensus_verify validates its array arguments through
these helpers, so that bad input fails early with a message that names the
argument and the problem (shape, NaN/inf, range) instead of producing a silent
wrong answer further down.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

__all__ = [
    "FloatArray",
    "as_matrix",
    "as_square_matrix",
    "as_vector",
    "check_probability",
    "check_interval",
    "check_positive",
    "check_finite_scalar",
]


def _as_float_array(value: ArrayLike, name: str) -> FloatArray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a numeric array, got {type(value).__name__}") from exc
    if not np.all(np.isfinite(arr)):
        bad = "NaN" if np.any(np.isnan(arr)) else "inf"
        raise ValueError(f"{name} contains {bad}; all entries must be finite")
    return arr


def as_matrix(
    value: ArrayLike,
    name: str,
    *,
    rows: int | None = None,
    cols: int | None = None,
) -> FloatArray:
    """Return ``value`` as a finite 2-D float array, checking its shape.

    Raises ``ValueError`` naming ``name`` if the array is not 2-D, has the wrong
    number of rows or columns, or contains NaN or inf.
    """
    arr = _as_float_array(value, name)
    if arr.ndim != 2:
        raise ValueError(f"{name} must be a 2-D matrix, got an array of shape {arr.shape}")
    if rows is not None and arr.shape[0] != rows:
        raise ValueError(f"{name} must have {rows} rows, got shape {arr.shape}")
    if cols is not None and arr.shape[1] != cols:
        raise ValueError(f"{name} must have {cols} columns, got shape {arr.shape}")
    return arr


def as_square_matrix(value: ArrayLike, name: str, *, size: int | None = None) -> FloatArray:
    """Return ``value`` as a finite square float matrix (optionally of a given size)."""
    arr = as_matrix(value, name)
    if arr.shape[0] != arr.shape[1]:
        raise ValueError(f"{name} must be square, got shape {arr.shape}")
    if size is not None and arr.shape[0] != size:
        raise ValueError(f"{name} must be {size}x{size}, got shape {arr.shape}")
    return arr


def as_vector(value: ArrayLike, name: str, *, size: int | None = None) -> FloatArray:
    """Return ``value`` as a finite 1-D float array (optionally of a given length)."""
    arr = _as_float_array(value, name)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be a 1-D vector, got an array of shape {arr.shape}")
    if size is not None and arr.shape[0] != size:
        raise ValueError(f"{name} must have length {size}, got length {arr.shape[0]}")
    return arr


def check_finite_scalar(value: Any, name: str) -> float:
    """Return ``value`` as a finite float, or raise ``ValueError`` naming it.

    A complex value is refused even when its imaginary part is zero: ``float()`` of a numpy
    complex would silently drop the imaginary part (a ComplexWarning, then a wrong answer).
    """
    if np.iscomplexobj(value):
        raise ValueError(f"{name} must be a real number, got the complex value {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a real number, got {value!r}") from exc
    if not np.isfinite(x):
        raise ValueError(f"{name} must be finite, got {x}")
    return x


def check_positive(value: Any, name: str, *, allow_zero: bool = False) -> float:
    """Return ``value`` as a float that is > 0 (or >= 0 with ``allow_zero``)."""
    x = check_finite_scalar(value, name)
    if x < 0 or (x == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} must be {bound}, got {x}")
    return x


def check_probability(value: Any, name: str) -> float:
    """Return ``value`` as a float strictly inside (0, 1) (a loss or arrival rate)."""
    x = check_finite_scalar(value, name)
    if not 0.0 < x < 1.0:
        raise ValueError(f"{name} must lie in the open interval (0, 1), got {x}")
    return x


def check_interval(
    value: Any,
    name: str,
    lo: float,
    hi: float,
    *,
    closed_lo: bool = True,
    closed_hi: bool = True,
    context: str = "",
) -> float:
    """Return ``value`` as a float inside the interval from ``lo`` to ``hi``.

    ``closed_lo``/``closed_hi`` choose whether the ends belong to the interval.
    ``context`` is appended to the message, e.g. ``"(case A needs 0 <= tau <= T)"``.
    """
    x = check_finite_scalar(value, name)
    ok_lo = x >= lo if closed_lo else x > lo
    ok_hi = x <= hi if closed_hi else x < hi
    if not (ok_lo and ok_hi):
        left = "[" if closed_lo else "("
        right = "]" if closed_hi else ")"
        suffix = f" {context}" if context else ""
        raise ValueError(f"{name} = {x} lies outside {left}{lo}, {hi}{right}{suffix}")
    return x
