"""Tests for ``consensus-verify sweep`` (consensus_verify.cli) and the papers' ``sweeps.py`` files.

A throw-away repository with a demo paper whose ``sweeps.py`` has a tiny
``SWEEPS`` dict exercises the command: listing, the tidy CSV/JSON output,
resuming from the cache after a failed point, ``--limit``, the Dask backend on a
``LocalCluster`` (``processes=False``) and the usage errors.  The real sweeps of
``reproductions/fan`` and ``reproductions/arsal2024`` are checked for their shape
and run on one point each.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from consensus_verify.cli import load_sweeps, main

REPO = Path(__file__).resolve().parents[1]

DEMO_TOML = """
[paper]
id = "demo"
title = "A demo paper"
authors = "A. Author"
source = "demo.txt"
"""

DEMO_SWEEPS = '''
import os

import numpy as np


def square(params, seed):
    """Squares x; draws one number from the task seed."""
    if os.environ.get("CV_DEMO_FAIL_AT") == str(params["x"]):
        raise RuntimeError(f"demo failure at x = {params['x']}")
    return {"y": params["x"] ** 2, "draw": float(np.random.default_rng(seed).standard_normal())}


SWEEPS = {"squares": (square, [{"x": x} for x in range(5)])}
'''


@pytest.fixture
def demo_root(tmp_path: Path) -> Path:
    paper = tmp_path / "reproductions" / "demo"
    paper.mkdir(parents=True)
    (paper / "published.toml").write_text(DEMO_TOML, encoding="utf-8")
    (paper / "sweeps.py").write_text(DEMO_SWEEPS, encoding="utf-8")
    return tmp_path


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _run(root: Path, *args: str) -> int:
    return main(["sweep", "demo", *args, "--root", str(root), "--out", str(root / "out"), "-q"])


def test_lists_the_sweeps_without_a_name(demo_root: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sweep", "demo", "--root", str(demo_root)]) == 0
    assert "squares: 5 points -- Squares x; draws one number from the task seed." in capsys.readouterr().out


def test_runs_in_process_and_writes_the_tidy_table(demo_root: Path) -> None:
    assert _run(demo_root, "squares", "--jobs", "1", "--seed", "3") == 0
    rows = _rows(demo_root / "out" / "demo-squares.csv")
    assert [int(r["x"]) for r in rows] == list(range(5))
    assert [int(r["y"]) for r in rows] == [x * x for x in range(5)]
    data = json.loads((demo_root / "out" / "demo-squares.json").read_text())
    assert data["meta"]["seed"] == 3 and data["meta"]["computed"] == 5 and data["meta"]["cached"] == 0
    assert data["meta"]["backend"] == "serial"
    assert [r["y"] for r in data["rows"]] == [x * x for x in range(5)]
    # a rerun reads every point from the cache (default <out>/.cache) and gives the same table
    assert _run(demo_root, "squares", "--jobs", "1", "--seed", "3") == 0
    again = json.loads((demo_root / "out" / "demo-squares.json").read_text())
    assert (again["meta"]["computed"], again["meta"]["cached"]) == (0, 5)
    assert again["rows"] == data["rows"]


def test_failed_point_exits_1_and_the_rerun_resumes(
    demo_root: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setenv("CV_DEMO_FAIL_AT", "3")
    assert _run(demo_root, "squares", "--jobs", "1") == 1
    err = capsys.readouterr().err
    assert "demo failure at x = 3" in err and "rerun to resume" in err
    assert len(list((demo_root / "out" / ".cache").glob("*.json"))) == 3  # x = 0, 1, 2 were kept
    monkeypatch.delenv("CV_DEMO_FAIL_AT")
    assert _run(demo_root, "squares", "--jobs", "1") == 0
    meta = json.loads((demo_root / "out" / "demo-squares.json").read_text())["meta"]
    assert (meta["computed"], meta["cached"]) == (2, 3)


def test_no_cache_and_limit(demo_root: Path) -> None:
    assert _run(demo_root, "squares", "--jobs", "1", "--no-cache", "--limit", "2") == 0
    assert [int(r["x"]) for r in _rows(demo_root / "out" / "demo-squares.csv")] == [0, 1]
    assert not (demo_root / "out" / ".cache").exists()


def test_local_processes_give_the_same_table_as_in_process(demo_root: Path) -> None:
    """joblib workers import nothing of the demo file: its functions travel by value."""
    assert _run(demo_root, "squares", "--jobs", "1", "--no-cache") == 0
    serial = _rows(demo_root / "out" / "demo-squares.csv")
    assert _run(demo_root, "squares", "--jobs", "2", "--no-cache") == 0
    assert _rows(demo_root / "out" / "demo-squares.csv") == serial


def test_dask_local_cluster_gives_the_same_table(demo_root: Path) -> None:
    distributed = pytest.importorskip("distributed")
    assert _run(demo_root, "squares", "--jobs", "1", "--no-cache") == 0
    serial = _rows(demo_root / "out" / "demo-squares.csv")
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
    ) as cluster:
        assert _run(demo_root, "squares", "--scheduler", cluster.scheduler_address,
                    "--cache", str(demo_root / "dask-cache")) == 0
    assert _rows(demo_root / "out" / "demo-squares.csv") == serial
    meta = json.loads((demo_root / "out" / "demo-squares.json").read_text())["meta"]
    assert meta["backend"] == "dask"
    assert len(list((demo_root / "dask-cache").glob("*.json"))) == 5


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["sweep", "nopaper", "x"], "unknown paper(s) 'nopaper'; known papers: demo"),
        (["sweep", "demo", "nope"], "paper 'demo' has no sweep 'nope'; its sweeps: squares"),
        (["sweep", "demo", "squares", "--jobs", "0"], "--jobs must be -1 (all cores) or a positive"),
        (["sweep", "demo", "squares", "--limit", "0"], "--limit must be >= 1"),
    ],
)
def test_usage_errors_exit_2(
    demo_root: Path, argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main([*argv, "--root", str(demo_root), "--out", str(demo_root / "out")]) == 2
    assert message in capsys.readouterr().err


def test_paper_without_sweeps_or_with_a_bad_sweeps_file(demo_root: Path) -> None:
    (demo_root / "reproductions" / "demo" / "sweeps.py").unlink()
    with pytest.raises(ValueError, match="paper 'demo' has no sweeps"):
        load_sweeps(demo_root, "demo")
    (demo_root / "reproductions" / "demo" / "sweeps.py").write_text("SWEEPS = {'a': (1, [])}\n")
    with pytest.raises(ValueError, match=r"SWEEPS\['a'\] must be \(function, \[dict, ...\]\)"):
        load_sweeps(demo_root, "demo")
    (demo_root / "reproductions" / "demo" / "sweeps.py").write_text("X = 1\n")
    with pytest.raises(ValueError, match="must define SWEEPS"):
        load_sweeps(demo_root, "demo")


# -- the papers' own sweeps ---------------------------------------------------------------------


@pytest.mark.parametrize("paper", ["fan", "arsal2024"])
def test_paper_sweeps_are_well_formed(paper: str) -> None:
    sweeps = load_sweeps(REPO, paper)
    for points in (pts for _, pts in sweeps.values()):
        assert points and len({json.dumps(p, sort_keys=True) for p in points}) == len(points)


@pytest.mark.parametrize(("paper", "name"), [("fan", "delay-loss"), ("arsal2024", "random-graphs")])
def test_paper_sweep_runs_one_point(paper: str, name: str, tmp_path: Path) -> None:
    assert main(["sweep", paper, name, "--root", str(REPO), "--out", str(tmp_path), "--jobs", "1",
                 "--limit", "1", "--no-cache", "-q"]) == 0
    (row,) = json.loads((tmp_path / f"{paper}-{name}.json").read_text())["rows"]
    if paper == "fan":  # the sweep's FIXED_GAIN is mean-square stable at 5 % loss, delays <= T/2
        assert row["ms_radius_fixed_gain"] < 1 and row["p_star_fixed_gain"] > row["loss"]
        assert isinstance(row["certified"], bool)
    else:
        assert row["n_agents"] == 6 and len(row["events_per_agent"]) == 6
        assert row["min_inter_event_s"] > 0 and row["linear_consensus_margin"] < 0
