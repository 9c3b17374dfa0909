"""Glue between enclosures and :class:`~consensus_verify.certificate.Certificate` items.

* :func:`definite_verification` turns a :class:`~.definite.DefiniteResult` into a
  :class:`~consensus_verify.certificate.Verification` in the units of the float margin;
* :func:`verify_matrix_items` runs the verified test on a list of enclosures (grouped
  by shape, so a delay grid is one stacked factorisation) and records them;
* :func:`scalar_lower_verification`: a scalar condition from a rigorous lower bound of
  its margin.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from typing import Literal

import numpy as np

from ..certificate import Certificate, Verification
from .definite import DefiniteResult, verify_positive_definite
from .intervals import IMat

__all__ = [
    "METHOD_DEFINITE",
    "definite_verification",
    "find_check",
    "find_scalar",
    "scalar_lower_verification",
    "verify_matrix_items",
]

#: What a matrix item's verification consists of (named in every record).
METHOD_DEFINITE = (
    "midpoint-radius enclosure of the assembled matrix (gamma_n product bounds), "
    "verified Cholesky (Rump's criterion, binary64 round-to-nearest)"
)


def definite_verification(res: DefiniteResult, *, method: str = METHOD_DEFINITE, penalty: float = 0.0,
                          caveat: str = "") -> Verification:
    """``Verification`` of ``X > 0`` (``X = M`` for ``"pos"``, ``-M`` for ``"neg"``) from the test result.

    ``penalty >= 0`` is subtracted from the rigorous bound (e.g. a residual that the
    enclosure does not contain); the item is proved iff the result is.
    """
    if res.status == "proved":
        lower = float(np.nextafter(res.lower - penalty, -np.inf)) if penalty else res.lower
        if lower >= 0:
            return Verification("proved", lower, method, caveat)
        return Verification(
            "undecided", lower, method,
            f"the rigorous lambda bound {res.lower:.3e} does not absorb the residual term {penalty:.3e}",
        )
    if res.status == "disproved":
        return Verification(
            "disproved", float(res.upper), method,
            f"proved violated: a vector with rigorous x^T X x / x^T x <= {res.upper:.3e} < 0",
        )
    return Verification("undecided", None if np.isnan(res.lower) else res.lower, method, res.reason)


def verify_matrix_items(
    cert: Certificate,
    items: Sequence[tuple[int, IMat, Literal["pos", "neg"]]],
    *,
    method: str = METHOD_DEFINITE,
    penalties: dict[int, float] | None = None,
    caveats: dict[int, str] | None = None,
) -> dict[int, DefiniteResult]:
    """Verify every ``(check index, enclosure, sense)``; enclosures of one shape in one stacked call."""
    groups: dict[tuple[int, ...], list[tuple[int, IMat, str]]] = defaultdict(list)
    for idx, enc, sense in items:
        E = enc.sym() if not np.array_equal(enc.mid, np.swapaxes(enc.mid, -1, -2)) else enc
        E = -E if sense == "neg" else E
        if E.mid.ndim == 2:
            E = IMat(E.mid[None], E.rad[None])
        for k in range(E.mid.shape[0]):
            groups[E.mid.shape[1:]].append((idx, E[k], sense))
    out: dict[int, DefiniteResult] = {}
    pens = penalties or {}
    cav = caveats or {}
    for _, group in groups.items():
        mid = np.stack([g[1].mid for g in group])
        rad = np.stack([g[1].rad for g in group])
        rad = np.maximum(rad, np.swapaxes(rad, -1, -2))
        results = verify_positive_definite(IMat(mid, rad))
        for (idx, _, _), res in zip(group, results, strict=True):
            out[idx] = res
            cert.set_check_verification(
                idx, definite_verification(res, method=method, penalty=pens.get(idx, 0.0), caveat=cav.get(idx, ""))
            )
    return out


def scalar_lower_verification(lower: float, method: str, reason: str = "", *, strict: bool = True) -> Verification:
    """A scalar condition ``margin > 0`` (``>= 0`` if not ``strict``) from a rigorous lower bound of its margin."""
    ok = lower > 0 if strict else lower >= 0
    if ok:
        return Verification("proved", float(lower), method, reason)
    return Verification("undecided", float(lower), method, reason or "the rigorous lower bound is not positive")


def find_check(cert: Certificate, pred: object) -> list[int]:
    """Indices of the matrix checks whose name satisfies ``pred`` (a callable or a prefix string)."""
    f = pred if callable(pred) else (lambda nm: nm.startswith(str(pred)))
    return [i for i, c in enumerate(cert.checks) if f(c.name)]


def find_scalar(cert: Certificate, pred: object) -> list[int]:
    """Indices of the scalar conditions whose name satisfies ``pred`` (callable or prefix)."""
    f = pred if callable(pred) else (lambda nm: nm.startswith(str(pred)))
    return [i for i, s in enumerate(cert.scalars) if f(s[0])]
