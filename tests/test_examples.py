"""The copyable example in examples/ runs and its results say what it prints (a user's first contact)."""

from __future__ import annotations

import runpy
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.mark.filterwarnings("ignore::UserWarning")  # cvxpy "solution may be inaccurate" during searches
def test_own_plant_and_graph_example_runs(capsys):
    """examples/own_plant_and_graph.py: balanced graph, delay margin on both sides, a certified sampled-data gain."""
    ns = runpy.run_path(str(EXAMPLES / "own_plant_and_graph.py"), run_name="example")
    res = ns["main"]()
    g, d, s = res["graph"], res["delayed"], res["sampled"]
    assert g["re_lambda2"] >= g["mirror_lambda2"] > 0
    assert 0 < d["tau_star"] < float("inf")
    # the exact simulation decays below the margin and grows above it
    assert d["rate_below"] > 0 > d["rate_above"]
    assert s["certified_at_lambda_min"] == 1.0 and s["alpha"] > 1
    assert 1 <= s["lambdas_certified"] <= s["lambdas_distinct"]
    assert "property over balanced digraphs: passed" in capsys.readouterr().out
