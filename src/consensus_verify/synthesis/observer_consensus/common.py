"""Shared constants and small helpers of the observer-consensus synthesis (Arsal et al. (2024)): margins, forms, the PBH observability test."""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from ..._validation import (
    FloatArray,
    as_matrix,
    as_square_matrix,
)

#: Margin imposed inside the solver: every strict LMI ``M < 0`` is posed as
#: ``M <= -LMI_MARGIN I`` (and ``X > 0`` as ``X >= LMI_MARGIN I``).  It is 10x the
#: certificate's DEFAULT_MARGIN, so an interior-point solution that meets the
#: solver's own tolerance (~1e-8 for Clarabel) still re-checks with a margin.
LMI_MARGIN = 1e-6

#: Relative threshold on the smallest singular value in the PBH test
#: ``rank [lambda I - A; C] = n``: eigenvalues of a Jordan chain are computed with
#: an error ~ sqrt(machine eps) ~ 1.5e-8 (relative), which is what an unobservable
#: mode's singular value is then perturbed to; 1e-6 sits well above that and far
#: below the singular values of the (well-conditioned) observable test plants.
PBH_RTOL = 1e-6

Form = Literal["printed", "congruence"]
_FORMS = ("printed", "congruence")

def _sym(M: FloatArray) -> FloatArray:
    return np.asarray((M + M.T) / 2.0, dtype=float)


def _check_form(form: str) -> Form:
    if form not in _FORMS:
        raise ValueError(f"form must be one of {_FORMS}, got {form!r}")
    return form  # type: ignore[return-value]


def _plant_AHC(
    A: ArrayLike, H: ArrayLike, C: ArrayLike | None = None, B: ArrayLike | None = None
) -> tuple[FloatArray, FloatArray, FloatArray | None, FloatArray | None]:
    A_ = as_square_matrix(A, "A")
    n = A_.shape[0]
    H_ = as_matrix(H, "H", rows=n)
    C_ = None if C is None else as_matrix(C, "C", cols=n)
    B_ = None if B is None else as_matrix(B, "B", rows=n)
    return A_, H_, C_, B_


def check_observable(A: ArrayLike, C: ArrayLike) -> None:
    """Raise ``ValueError`` unless ``(A, C)`` is observable (Arsal et al. (2024), Assumption 1).

    Popov-Belevitch-Hautus test: for every eigenvalue ``lambda`` of ``A`` the matrix
    ``[lambda I - A; C]`` must have full column rank; numerically its smallest
    singular value must exceed ``PBH_RTOL * max(1, ||[A; C]||)``.  The message names
    the unobservable eigenvalue and the singular value found.
    """
    A_ = as_square_matrix(A, "A")
    n = A_.shape[0]
    C_ = as_matrix(C, "C", cols=n)
    scale = max(1.0, float(np.linalg.norm(np.vstack([A_, C_]), 2)))
    for lam in np.linalg.eigvals(A_):
        M = np.vstack([lam * np.eye(n) - A_, C_.astype(complex)])
        smin = float(np.linalg.svd(M, compute_uv=False)[-1])
        if smin <= PBH_RTOL * scale:
            raise ValueError(
                f"(A, C) is not observable (PBH test): eigenvalue {lam:.6g} of A has "
                f"sigma_min([lambda I - A; C]) = {smin:.2e} <= {PBH_RTOL:.0e} * {scale:.3g}; "
                "Arsal et al. (2024) Assumption 1 fails"
            )
