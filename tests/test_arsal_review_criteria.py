"""The arsal2024 criteria added after review: each fails just past its boundary.

``reproductions/arsal2024/reproduce.py``: the Fig. 8 shortening margin, the printed (48)
(Arsal et al., eq. (48)) margin under each reading of (16), the observer's filter and
data-loss criterion (Sec. 4.1), the per-window trend fit of the Zeno claim (an undecidable fit
is NaN, never a failing slack) and the per-reading verdict of the reading table.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from consensus_verify.runner import import_paper_module

pytestmark = [pytest.mark.paper("arsal2024")]

R = import_paper_module(Path(__file__).resolve().parents[1] / "reproductions" / "arsal2024", "reproduce")
EPS = 1e-9


@pytest.mark.guards("Arsal et al., Fig. 8", claims=["fig-8-intervals-shrink"])
def test_shortening_needs_more_than_the_margin() -> None:
    """A 10 % shortening is the boundary: just more holds, just less fails."""
    assert R._shortening_slack(1.0, 0.9 - EPS, 0.1) > 0
    assert R._shortening_slack(1.0, 0.9 + EPS, 0.1) < 0
    assert R._shortening_slack(0.0467, 0.0462, 0.1) < 0  # the 1 % change of the quick base run


@pytest.mark.guards("Arsal et al., eq. (48)", claims=["rule-16-readings"])
def test_printed_48_margin_per_reading() -> None:
    """Sigma-free events (g = 0) fail the printed (48) wherever s != 0; mixed events (g = sigma zeta s^2) hold."""
    sz = np.array([0.3, 1e-6])
    pih = np.array([0.5, 0.5])
    assert np.all(R._printed_48_margin(np.zeros(2), sz, pih) < 0)
    assert np.all(R._printed_48_margin(sz, sz, pih) == 0)
    assert np.all(R._printed_48_margin(sz - EPS, sz, pih) < 0)
    assert np.all(R._printed_48_margin(sz + EPS, sz, pih) > 0)


@pytest.mark.guards("Arsal et al., Sec. 4.1 (observer robustness)", claims=["observer-noise-robustness"])
def test_filter_and_recovery_boundaries() -> None:
    """Noise rms ratio 1 and a dropout excess that does not shrink are the two boundaries."""
    ok = [(0.1, 0.01)]
    assert R._filter_recovery_slack([1 - EPS], ok) > 0
    assert R._filter_recovery_slack([1 + EPS], ok) < 0
    assert R._filter_recovery_slack([0.1], [(0.1, 0.1 * (1 - EPS))]) > 0
    assert R._filter_recovery_slack([0.1], [(0.1, 0.1 * (1 + EPS))]) < 0


@pytest.mark.guards("Arsal et al., Sec. 5 (minimum inter-event time)", claims=["zeno-positive-dwell-time"])
def test_window_trend_fit_is_undecidable_not_failing() -> None:
    """Fewer than two windows in the second half give NaN (not-checked), never a slack."""
    assert math.isnan(R._window_decay([0.0138, 0.022], 5.0))  # the quick run: 2 windows, 1 in the second half
    falling = R._window_decay([0.02, 0.02, 0.01, 0.005], 5.0)
    rising = R._window_decay([0.02, 0.02, 0.005, 0.01], 5.0)
    assert falling > 0 > rising
    flat = R._window_decay([0.02, 0.02, 0.01, 0.01], 5.0)
    assert abs(flat) < 1e-12


@pytest.mark.guards("Arsal et al., eq. (16) (readings)", claims=["rule-16-reading-dependence"])
def test_per_reading_verdict_boundaries() -> None:
    """All points hold -> reproduced; one short -> consistent; none -> deviates; no point -> undecided."""
    assert R._fraction_verdict(3, 3) == "reproduced"
    assert R._fraction_verdict(2, 3) == "consistent"
    assert R._fraction_verdict(1, 3) == "consistent"
    assert R._fraction_verdict(0, 3) == "deviates"
    assert R._fraction_verdict(0, 0) == "undecided"
