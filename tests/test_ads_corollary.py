"""ads.corollary_loss_bound: the Corollary's precondition rho(Psi_1) < 1 (Fan et al., Corollary)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from consensus_verify.ads import corollary_loss_bound


@pytest.mark.parametrize(("r1", "r2"), [(2.0, 1.5), (1.5, 2.0), (1.0, 2.0), (1.2, 0.5)])
def test_unstable_received_mode_gives_nan_not_a_probability(r1, r2):
    """rho_1 >= 1: the formula would return 2.41 / -1.41 / ...; the bound is nan and the precondition is reported."""
    cb = corollary_loss_bound(np.array([[r1]]), np.array([[r2]]))
    assert not cb.precondition_holds and math.isnan(cb.paper_p_max)
    with pytest.raises(ValueError, match=r"rho\(Psi_1\) < 1"):
        corollary_loss_bound(np.array([[r1]]), np.array([[r2]]), strict=True)


@pytest.mark.properties
@given(st.floats(0.05, 0.999), st.floats(0.05, 5.0))
def test_admissible_loss_is_a_probability_under_the_precondition(r1, r2):
    """rho_1 < 1: paper_p_max lies in (0, 1] (1 in case (i), ln r1 / (ln r1 - ln r2) in case (ii))."""
    cb = corollary_loss_bound(np.array([[r1]]), np.array([[r2]]))
    assert cb.precondition_holds
    assert 0.0 < cb.paper_p_max <= 1.0


def test_precondition_boundary():
    """Just below rho_1 = 1 the bound is a probability; at rho_1 = 1 it is nan."""
    below = corollary_loss_bound(np.array([[1 - 1e-6]]), np.array([[2.0]]))
    at = corollary_loss_bound(np.array([[1.0]]), np.array([[2.0]]))
    assert below.precondition_holds and 0 < below.paper_p_max < 1
    assert not at.precondition_holds and math.isnan(at.paper_p_max)
