"""Tests for consensus_verify.sweep: seeds, resumption, and the three backends agree."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from consensus_verify.sweep import grid, make_tasks, random_points, run_sweep


def noisy_square(params: dict, seed: int) -> dict:
    """A sweep function whose output depends on its parameters and its seed."""
    rng = np.random.default_rng(seed)
    return {"y": params["x"] ** 2, "draw": float(rng.standard_normal())}


class FailAt:
    """Raises on one point, to interrupt a sweep half way."""

    def __init__(self, bad_x: int) -> None:
        self.bad_x = bad_x
        self.__qualname__ = "noisy_square"  # same cache key as noisy_square
        self.__module__ = noisy_square.__module__

    def __call__(self, params: dict, seed: int) -> dict:
        if params["x"] == self.bad_x:
            raise RuntimeError("interrupted")
        return noisy_square(params, seed)


def test_grid_is_cartesian_product_in_order():
    pts = grid(a=[1, 2], b=["u", "v"])
    assert pts == [{"a": 1, "b": "u"}, {"a": 1, "b": "v"}, {"a": 2, "b": "u"}, {"a": 2, "b": "v"}]


def test_grid_rejects_empty_axis():
    with pytest.raises(ValueError, match="axis 'a' is empty"):
        grid(a=[])


def test_seeds_depend_only_on_sweep_seed_and_position():
    a = make_tasks(grid(x=[1, 2, 3]), seed=7)
    b = make_tasks(grid(x=[1, 2, 3]), seed=7)
    c = make_tasks(grid(x=[1, 2, 3]), seed=8)
    assert [t.seed for t in a] == [t.seed for t in b]
    assert [t.seed for t in a] != [t.seed for t in c]
    assert len({t.seed for t in a}) == 3  # independent streams per task


def test_random_points_are_reproducible():
    def sampler(rng):
        return {"x": float(rng.uniform())}

    assert random_points(4, sampler, seed=3) == random_points(4, sampler, seed=3)


def test_serial_and_joblib_give_the_same_table():
    pts = grid(x=list(range(6)))
    serial = run_sweep(noisy_square, pts, seed=11, backend="serial", progress=False)
    par = run_sweep(noisy_square, pts, seed=11, backend="joblib", n_jobs=2, progress=False)
    assert serial.rows == par.rows  # row order is point order, whatever the completion order
    assert serial.column("y").tolist() == [x**2 for x in range(6)]


def test_interrupted_sweep_resumes_from_cache(tmp_path: Path):
    pts = grid(x=list(range(5)))
    with pytest.raises(RuntimeError, match="interrupted"):
        run_sweep(FailAt(3), pts, seed=5, backend="serial", cache_dir=tmp_path, progress=False)
    assert len(list(tmp_path.glob("*.json"))) == 3  # x = 0, 1, 2 finished and were kept
    res = run_sweep(noisy_square, pts, seed=5, backend="serial", cache_dir=tmp_path, progress=False)
    assert (res.cached, res.computed) == (3, 2)
    fresh = run_sweep(noisy_square, pts, seed=5, backend="serial", progress=False)
    assert res.rows == fresh.rows
    entry = json.loads(next(tmp_path.glob("*.json")).read_text())
    assert set(entry) == {"params", "seed", "out"}


def test_csv_export(tmp_path: Path):
    res = run_sweep(noisy_square, grid(x=[1, 2]), seed=1, backend="serial", progress=False)
    res.to_csv(tmp_path / "t.csv")
    lines = (tmp_path / "t.csv").read_text().splitlines()
    assert lines[0] == "x,seed,y,draw" and len(lines) == 3


def test_bad_return_type_is_reported():
    with pytest.raises(TypeError, match="must return a mapping"):
        run_sweep(lambda p, s: 1.0, grid(x=[1]), seed=0, backend="serial", progress=False)


def test_dask_local_cluster_matches_serial():
    distributed = pytest.importorskip("distributed")
    pts = grid(x=list(range(4)))
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster:
        res = run_sweep(noisy_square, pts, seed=2, scheduler=cluster.scheduler_address,
                        progress=False)
    assert res.backend == "dask"
    assert res.rows == run_sweep(noisy_square, pts, seed=2, backend="serial", progress=False).rows
