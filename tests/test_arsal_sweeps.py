"""The arsal2024 robustness sweep: its batch function gives the point function's rows.

``run_sweep(..., batch=robust_batch)`` requires ``robust_batch(params_list, seeds)`` to give
the same rows as ``robust_point`` point by point (the batched simulator gives a network the
same events alone or in any batch); the rows must also be JSON-ready for the sweep cache.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from consensus_verify.runner import import_paper_module

pytestmark = [pytest.mark.paper("arsal2024")]

SW = import_paper_module(Path(__file__).resolve().parents[1] / "reproductions" / "arsal2024", "sweeps")


def _point(**kw: object) -> dict[str, object]:
    base: dict[str, object] = dict(
        adjacency=SW.G_STAR.astype(int).tolist(), pi=1.0, beta=0.6, nu=0.5, h0=1.0, sigma=0.5,
        static_threshold=1.0, pos_range=2.0, vel_range=0.3, window=1.0, period=0.2, max_events=20000,
        horizon=2.0,
    )
    base.update(kw)
    return base


def test_batch_rows_equal_point_rows() -> None:
    """robust_batch over two points = robust_point on each (byte-identical JSON rows)."""
    pts = [_point(), _point(pi=0.5, beta=0.3, sigma=0.2)]
    rows = SW.robust_batch(pts, [5, 6])
    for p, s, r in zip(pts, [5, 6], rows, strict=True):
        assert json.dumps(r, sort_keys=True) == json.dumps(SW.robust_point(p, s), sort_keys=True)
    assert {"dyn_err_end", "mix_err_end", "rel_err_end", "cst_err_end", "per_events_per_agent", "fail_rate"} <= set(rows[0])


def test_batch_refuses_mixed_horizons() -> None:
    """Points of one batch must share the horizon and the window."""
    with pytest.raises(ValueError, match="one horizon"):
        SW.robust_batch([_point(), _point(horizon=3.0)], [1, 2])
