"""Rigorous (rounding-aware) verification of the certificates' matrix inequalities (issue 13).

* :mod:`.intervals` -- scalar intervals :class:`Iv`, midpoint-radius matrices
  :class:`IMat` with rigorous rounding bounds, enclosures of ``e^M``, ``ln``, ``phi``;
* :mod:`.definite` -- verified positive definiteness (Rump's floating-point Cholesky
  criterion), "proved not" by a rigorous Rayleigh quotient, the exact rational oracle;
* :mod:`.checks` -- from enclosures to :class:`~consensus_verify.certificate.Verification` s;
* :mod:`.sampled` -- Fan et al.'s sampled-data certificate (discretisation, grid, S2,
  Petersen for all delays with the decomposition residual, eq. (16));
* :mod:`.assembly` -- Arsal et al. (2024) (14), (15), (45) and Fan et al.'s Lemma 2.

The certify functions use these to report, for every inequality, a rigorous margin
next to the float one (:class:`consensus_verify.certificate.Verification`).
"""

from .definite import (
    DefiniteResult,
    exact_is_positive_definite,
    exact_ldl_pivots,
    float_cholesky,
    verify_negative_definite,
    verify_positive_definite,
)
from .intervals import IMat, Iv, expm_enclosure, iv_exp, iv_log, iv_phi

__all__ = [
    "DefiniteResult",
    "IMat",
    "Iv",
    "exact_is_positive_definite",
    "exact_ldl_pivots",
    "expm_enclosure",
    "float_cholesky",
    "iv_exp",
    "iv_log",
    "iv_phi",
    "verify_negative_definite",
    "verify_positive_definite",
]
