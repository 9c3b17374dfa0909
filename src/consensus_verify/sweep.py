"""Parameter sweeps that resume, on the local cores or on a Dask cluster.

A sweep maps a function over a list of *points* (dicts of parameters), each
with its own seed, and returns a tidy table: one row per point, the parameters
and the function's outputs as columns.

* **One seed per task.**  Seeds come from ``numpy.random.SeedSequence(seed)``
  spawned once per point, so a point's seed depends only on the sweep's seed
  and the point's position -- not on which worker ran it or in what order.
* **Resumable.**  With ``cache_dir`` every finished point is written to its own
  JSON file the moment it completes (keyed by a hash of the function name, the
  parameters and the seed); a rerun skips the points already on disk, so an
  interrupted sweep loses at most the points that were running.
* **Local or cluster with the same code.**  ``backend="joblib"`` (default)
  uses the local cores; ``scheduler="tcp://host:8786"`` (or a
  ``distributed.Client``) sends the same tasks to a Dask cluster;
  ``backend="serial"`` runs in-process (debugging, tiny sweeps).

The function must be importable by the workers (a module-level function) and
have the signature ``func(params: dict, seed: int) -> dict`` returning
JSON-serialisable scalars or lists.

* **Batches.**  ``batch=batch_func`` (with ``batch_size``, default 64) runs the
  points in groups: ``batch_func(params_list, seeds) -> list[dict]`` must give
  the same rows as ``func`` point by point (e.g. one vectorised simulation of
  many networks, :func:`consensus_verify.sim.batched.simulate_batch`).  Points
  are grouped by ``shape_key(params)`` (default: one group) so that a batch only
  holds points of one shape; each batch is one joblib or Dask task.  Seeds and
  cache entries are per point, exactly as without ``batch`` (``func``'s name
  keys the cache), so batched and unbatched runs share their cache.

>>> from consensus_verify.sweep import grid, run_sweep          # doctest: +SKIP
>>> res = run_sweep(my_func, grid(eta=[0.8, 0.9], tau_max=[0.005, 0.01]), seed=1)
>>> res.column("alpha")                                          # doctest: +SKIP
"""

from __future__ import annotations

import hashlib
import itertools
import json
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, TypeVar

import numpy as np

from .claims import to_jsonable

__all__ = ["Task", "SweepResult", "grid", "random_points", "make_tasks", "make_batches", "run_sweep"]

SweepFunc = Callable[[dict[str, Any], int], Mapping[str, Any]]
BatchFunc = Callable[[list[dict[str, Any]], list[int]], Sequence[Mapping[str, Any]]]


@dataclass(frozen=True)
class Task:
    """One point of a sweep: its position, parameters and seed."""

    index: int
    params: dict[str, Any]
    seed: int

    def key(self, func_name: str) -> str:
        """Cache key: a hash of the function name, the parameters and the seed."""
        blob = json.dumps(
            {"f": func_name, "p": to_jsonable(self.params), "s": self.seed}, sort_keys=True
        )
        return hashlib.sha256(blob.encode()).hexdigest()[:20]


@dataclass
class SweepResult:
    """A tidy table: ``rows[i]`` holds point i's parameters, seed and outputs."""

    rows: list[dict[str, Any]]
    computed: int = 0  # points computed in this call
    cached: int = 0  # points read from the cache
    wall_time: float = 0.0
    backend: str = "serial"
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def columns(self) -> list[str]:
        cols: dict[str, None] = {}
        for r in self.rows:
            cols.update(dict.fromkeys(r))
        return list(cols)

    def column(self, name: str) -> np.ndarray:
        """One column as an array (``nan`` where a row lacks it)."""
        if name not in self.columns:
            raise KeyError(f"no column {name!r}; columns are {self.columns}")
        return np.array([r.get(name, np.nan) for r in self.rows])

    def to_csv(self, path: str | Path) -> None:
        import csv

        with Path(path).open("w", newline="", encoding="utf-8") as fh:
            writer = csv.DictWriter(fh, fieldnames=self.columns)
            writer.writeheader()
            for r in self.rows:
                writer.writerow({k: json.dumps(v) if isinstance(v, list) else v for k, v in r.items()})


def grid(**axes: Sequence[Any]) -> list[dict[str, Any]]:
    """The Cartesian product of named axes, as a list of parameter dicts.

    >>> grid(a=[1, 2], b=["x"])
    [{'a': 1, 'b': 'x'}, {'a': 2, 'b': 'x'}]
    """
    if not axes:
        raise ValueError("grid() needs at least one axis")
    for name, values in axes.items():
        if len(values) == 0:
            raise ValueError(f"axis {name!r} is empty")
    names = list(axes)
    return [dict(zip(names, combo, strict=True)) for combo in itertools.product(*axes.values())]


def random_points(
    n: int, sampler: Callable[[np.random.Generator], dict[str, Any]], *, seed: int
) -> list[dict[str, Any]]:
    """``n`` parameter dicts drawn by ``sampler`` from one seeded generator."""
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    rng = np.random.default_rng(seed)
    return [sampler(rng) for _ in range(n)]


def make_tasks(points: Iterable[Mapping[str, Any]], *, seed: int) -> list[Task]:
    """Attach one independent seed to each point (``SeedSequence(seed).spawn``)."""
    pts = [dict(p) for p in points]
    if not pts:
        raise ValueError("a sweep needs at least one point")
    children = np.random.SeedSequence(seed).spawn(len(pts))
    return [
        Task(i, p, int(child.generate_state(1, dtype=np.uint32)[0]))
        for i, (p, child) in enumerate(zip(pts, children, strict=True))
    ]


def _func_name(func: Callable[..., Any]) -> str:
    return f"{getattr(func, '__module__', '?')}.{getattr(func, '__qualname__', repr(func))}"


def _run_task(func: SweepFunc, task: Task) -> tuple[int, dict[str, Any]]:
    out = func(dict(task.params), task.seed)
    if not isinstance(out, Mapping):
        raise TypeError(f"sweep function must return a mapping, got {type(out).__name__}")
    return task.index, to_jsonable(dict(out))


def _run_batch(batch: BatchFunc, tasks: list[Task]) -> list[tuple[int, dict[str, Any]]]:
    outs = batch([dict(t.params) for t in tasks], [t.seed for t in tasks])
    if isinstance(outs, Mapping) or not isinstance(outs, Sequence):
        raise TypeError(f"batch function must return a list of mappings, got {type(outs).__name__}")
    if len(outs) != len(tasks):
        raise ValueError(f"batch function returned {len(outs)} rows for {len(tasks)} points")
    res = []
    for t, out in zip(tasks, outs, strict=True):
        if not isinstance(out, Mapping):
            raise TypeError(f"batch function must return mappings, got {type(out).__name__}")
        res.append((t.index, to_jsonable(dict(out))))
    return res


def make_batches(
    tasks: Sequence[Task], batch_size: int, shape_key: Callable[[dict[str, Any]], Any] | None = None
) -> list[list[Task]]:
    """Group tasks by ``shape_key(params)`` (first-seen order) and cut each group into batches."""
    if not isinstance(batch_size, int) or batch_size < 1:
        raise ValueError(f"batch_size must be a positive integer, got {batch_size!r}")
    groups: dict[str, list[Task]] = {}
    for t in tasks:
        key = json.dumps(to_jsonable(shape_key(dict(t.params))) if shape_key else None, sort_keys=True)
        groups.setdefault(key, []).append(t)
    return [g[i : i + batch_size] for g in groups.values() for i in range(0, len(g), batch_size)]


def _progress(done: int, total: int, start: float, enabled: bool) -> None:
    if enabled:
        print(f"\r  sweep: {done}/{total} points, {time.perf_counter() - start:6.1f} s", end="",
              file=sys.stderr, flush=True)


def run_sweep(
    func: SweepFunc,
    points: Iterable[Mapping[str, Any]],
    *,
    seed: int,
    cache_dir: str | Path | None = None,
    backend: Literal["joblib", "serial", "dask"] = "joblib",
    n_jobs: int = -1,
    scheduler: Any = None,
    progress: bool = True,
    batch: BatchFunc | None = None,
    batch_size: int = 64,
    shape_key: Callable[[dict[str, Any]], Any] | None = None,
) -> SweepResult:
    """Map ``func(params, seed)`` over ``points``; return the tidy table in point order.

    With ``batch`` the points run in batches of at most ``batch_size`` points of one
    ``shape_key`` through ``batch(params_list, seeds)`` (module docstring); the
    table is the same as ``func``'s.

    ``scheduler`` (an address like ``"tcp://127.0.0.1:8786"`` or a
    ``distributed.Client``) selects the Dask backend.  Finished points are
    cached in ``cache_dir`` as they complete; a rerun with the same function,
    points and seed resumes.  A task that raises stops the sweep with the
    error, after the points finished so far are cached.
    """
    tasks = make_tasks(points, seed=seed)
    name = _func_name(func)
    cache = Path(cache_dir) if cache_dir is not None else None
    if cache is not None:
        cache.mkdir(parents=True, exist_ok=True)
    results: dict[int, dict[str, Any]] = {}
    todo: list[Task] = []
    for t in tasks:
        path = cache / f"{t.key(name)}.json" if cache is not None else None
        if path is not None and path.exists():
            results[t.index] = json.loads(path.read_text(encoding="utf-8"))["out"]
        else:
            todo.append(t)
    n_cached = len(results)
    if scheduler is not None:
        backend = "dask"
    start = time.perf_counter()
    by_index = {t.index: t for t in todo}

    def store(index: int, out: dict[str, Any]) -> None:
        results[index] = out
        if cache is not None:
            t = by_index[index]
            payload = {"params": to_jsonable(t.params), "seed": t.seed, "out": out}
            tmp = cache / f"{t.key(name)}.tmp"
            tmp.write_text(json.dumps(payload), encoding="utf-8")
            tmp.replace(cache / f"{t.key(name)}.json")  # atomic: no half-written cache entries
        _progress(len(results), len(tasks), start, progress)

    if batch is not None:
        batches = make_batches(todo, batch_size, shape_key)
        for part in _execute_batches(batch, batches, backend=backend, n_jobs=n_jobs, scheduler=scheduler):
            for index, out in part:
                store(index, out)
    else:
        for index, out in _execute(func, todo, backend=backend, n_jobs=n_jobs, scheduler=scheduler):
            store(index, out)
    if progress and todo:
        print(file=sys.stderr)
    rows = [{**t.params, "seed": t.seed, **results[t.index]} for t in tasks]
    return SweepResult(
        rows=rows,
        computed=len(todo),
        cached=n_cached,
        wall_time=time.perf_counter() - start,
        backend=backend,
        meta={
            "function": name, "seed": seed, "points": len(tasks),
            **({"batch_function": _func_name(batch), "batch_size": batch_size} if batch is not None else {}),
        },
    )


_T = TypeVar("_T")


def _map_unordered(
    worker: Callable[..., _T], args: list[tuple[Any, ...]], *, backend: str, n_jobs: int,
    scheduler: Any,
) -> Iterator[_T]:
    """``worker(*a)`` for every ``a`` in ``args``, in completion order, on the chosen backend.

    The one place that knows the backends: ``serial`` (in-process), ``joblib`` (local
    processes) and ``dask`` (a ``distributed`` scheduler address or Client).  ``worker`` must be
    a module-level function so that the workers can unpickle it.
    """
    if not args:
        return
    if backend == "serial":
        for a in args:
            yield worker(*a)
    elif backend == "joblib":
        from joblib import Parallel, delayed

        parallel = Parallel(n_jobs=n_jobs, return_as="generator_unordered")
        yield from parallel(delayed(worker)(*a) for a in args)
    elif backend == "dask":
        from distributed import Client, as_completed

        own = not isinstance(scheduler, Client)
        client = Client(scheduler) if own else scheduler
        try:
            futures = [client.submit(worker, *a, pure=False) for a in args]
            for fut in as_completed(futures):
                yield fut.result()
        finally:
            if own:
                client.close()
    else:
        raise ValueError(f"backend must be 'joblib', 'serial' or 'dask', got {backend!r}")


def _execute_batches(
    batch: BatchFunc, batches: list[list[Task]], *, backend: str, n_jobs: int, scheduler: Any
) -> Iterator[list[tuple[int, dict[str, Any]]]]:
    """One task per batch, on the same backends as :func:`_execute`."""
    return _map_unordered(_run_batch, [(batch, b) for b in batches], backend=backend,
                          n_jobs=n_jobs, scheduler=scheduler)


def _execute(
    func: SweepFunc, tasks: list[Task], *, backend: str, n_jobs: int, scheduler: Any
) -> Iterator[tuple[int, dict[str, Any]]]:
    """One task per point."""
    return _map_unordered(_run_task, [(func, t) for t in tasks], backend=backend,
                          n_jobs=n_jobs, scheduler=scheduler)
