"""run_sweep(..., batch=...): batched sweeps give the point-by-point table (spec section 2)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from consensus_verify.sweep import grid, make_batches, make_tasks, run_sweep

CALLS: list[list[int]] = []  # sizes of the batches seen by batch_square (serial backend only)


def noisy_square(params: dict[str, Any], seed: int) -> dict[str, Any]:
    """Output depends on the parameters and the seed."""
    rng = np.random.default_rng(seed)
    return {"y": params["x"] ** 2, "n": params.get("n", 0), "draw": float(rng.standard_normal())}


def batch_square(params_list: list[dict[str, Any]], seeds: list[int]) -> list[dict[str, Any]]:
    """The same rows as noisy_square, one vectorised call (one shape per batch)."""
    shapes = {p.get("n", 0) for p in params_list}
    assert len(shapes) == 1, f"a batch mixes shapes {shapes}"
    CALLS.append([len(params_list)])
    x = np.array([p["x"] for p in params_list], dtype=float)
    draws = [float(np.random.default_rng(s).standard_normal()) for s in seeds]
    return [{"y": float(v), "n": p.get("n", 0), "draw": d} for v, p, d in zip(x**2, params_list, draws, strict=True)]


def wrong_length(params_list: list[dict[str, Any]], seeds: list[int]) -> list[dict[str, Any]]:
    return [{"y": 0.0}] * (len(params_list) - 1)


def _shape(p: dict[str, Any]) -> int:
    return int(p.get("n", 0))


def test_batched_sweep_gives_the_point_by_point_table() -> None:
    pts = grid(x=list(range(10)), n=[3, 5])
    ref = run_sweep(noisy_square, pts, seed=4, backend="serial", progress=False)
    CALLS.clear()
    res = run_sweep(noisy_square, pts, seed=4, backend="serial", progress=False,
                    batch=batch_square, batch_size=4, shape_key=_shape)
    assert res.rows == ref.rows  # same order, same seeds, same outputs
    assert sorted(c[0] for c in CALLS) == [2, 2, 4, 4, 4, 4]  # two shapes of 10 points, cut at 4
    assert res.meta["batch_size"] == 4
    jl = run_sweep(noisy_square, pts, seed=4, backend="joblib", n_jobs=1, progress=False,
                   batch=batch_square, batch_size=7, shape_key=_shape)
    assert jl.rows == ref.rows


def test_batches_group_by_shape_and_respect_the_size() -> None:
    tasks = make_tasks(grid(x=list(range(5)), n=[1, 2]), seed=0)
    groups = make_batches(tasks, 2, _shape)
    assert [len(g) for g in groups] == [2, 2, 1, 2, 2, 1]
    assert all(len({t.params["n"] for t in g}) == 1 for g in groups)
    assert [len(g) for g in make_batches(tasks, 10)] == [10]  # no shape key: one group
    with pytest.raises(ValueError, match="batch_size"):
        make_batches(tasks, 0)


def test_batched_and_unbatched_runs_share_the_cache(tmp_path: Path) -> None:
    pts = grid(x=list(range(6)))
    first = run_sweep(noisy_square, pts[:3], seed=1, cache_dir=tmp_path, backend="serial", progress=False)
    assert first.computed == 3
    res = run_sweep(noisy_square, pts, seed=1, cache_dir=tmp_path, backend="serial", progress=False,
                    batch=batch_square)
    # seeds are positional: points 0..2 have the same seeds in both sweeps, so they come from the cache
    assert res.cached == 3 and res.computed == 3
    again = run_sweep(noisy_square, pts, seed=1, cache_dir=tmp_path, backend="serial", progress=False)
    assert again.cached == 6 and again.rows == res.rows


def test_a_batch_function_with_the_wrong_number_of_rows_is_reported() -> None:
    with pytest.raises(ValueError, match="returned 2 rows for 3 points"):
        run_sweep(noisy_square, grid(x=[1, 2, 3]), seed=0, backend="serial", progress=False, batch=wrong_length)


def test_dask_runs_one_task_per_batch() -> None:
    distributed = pytest.importorskip("distributed")
    pts = grid(x=list(range(5)), n=[2, 3])
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster:
        res = run_sweep(noisy_square, pts, seed=2, scheduler=cluster.scheduler_address, progress=False,
                        batch=batch_square, batch_size=3, shape_key=_shape)
    assert res.backend == "dask"
    assert res.rows == run_sweep(noisy_square, pts, seed=2, backend="serial", progress=False).rows
