"""Input validation shared by every module (``consensus_verify._validation``)."""

from __future__ import annotations

import numpy as np
import pytest

from consensus_verify._validation import check_finite_scalar
from consensus_verify.synthesis.sampled_hinf import SampledConsensusProblem


def test_complex_scalar_refused_even_with_zero_imaginary_part() -> None:
    """float() of a numpy complex drops the imaginary part silently; the check refuses it."""
    with pytest.raises(ValueError, match="complex"):
        check_finite_scalar(np.complex128(1.0 + 0.0j), "lam")
    with pytest.raises(ValueError, match="complex"):
        check_finite_scalar(1.0 + 2.0j, "lam")
    assert check_finite_scalar(np.float64(2.0), "lam") == 2.0


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_scalar_refused(bad: float) -> None:
    with pytest.raises(ValueError, match="finite"):
        check_finite_scalar(bad, "T")


def test_problem_refuses_a_complex_laplacian_eigenvalue() -> None:
    """A directed graph's complex lambda_i is not a sampled-H-infinity subsystem of this form."""
    A, B = np.zeros((1, 1)), np.ones((1, 1))
    with pytest.raises(ValueError, match="complex"):
        SampledConsensusProblem.create(A, B, B, B, 1.0 + 0.5j, 0.5, (0.1, 0.45), 0.6)
