"""Command line: ``consensus-verify`` (also ``python -m consensus_verify``).

Sub-commands
------------
``reproduce [PAPER ...] [--out DIR] [--root DIR] [--seed N] [--quick [--overwrite]] [--no-properties]``
    Recompute the claims of the papers (default: all), run the property tests
    that guard them and write the HTML/JSON reports (default ``<root>/reports``,
    ``<root>/reports-quick`` for ``--quick``; a quick run refuses to replace a full
    report unless ``--overwrite``).  Each report is built in a staging folder and
    moved into place when complete; the log is ``<out>/reproduce.log`` and
    ``<out>/<paper>/log.txt``.  Exit code 0 if every reproduction ran and every
    property check passed, 1 otherwise, 2 for a usage error (e.g. an unknown paper).
``list [--root DIR]``
    The papers and their claims, read from ``reproductions/*/published.toml``.
``performance [--bench FILE ...] [--out DIR]``
    Render ``performance.html`` from pytest-benchmark JSON files.
``sweep PAPER [NAME] [--scheduler tcp://...] [--cache DIR] [--jobs N] [--out DIR] [--seed N] [--limit N]``
    Run the sweep ``NAME`` of ``reproductions/<PAPER>/sweeps.py`` (its ``SWEEPS``
    dict maps a name to ``(function, default points)``) with
    :func:`consensus_verify.sweep.run_sweep`: on the local cores (joblib), in
    process (``--jobs 1``) or on a Dask cluster (``--scheduler``); every finished
    point is cached (default ``<out>/.cache``) so an interrupted sweep resumes.
    Writes ``<out>/<PAPER>-<NAME>.csv`` (the tidy table) and ``.json`` (table and
    run metadata).  Without ``NAME``: list the paper's sweeps.  Exit code 0,
    1 if a point raised (the points finished before are kept), 2 for a usage error.

Each sub-command is one ``_cmd_<name>(args) -> int`` function registered in
:func:`build_parser`; adding one (e.g. ``sweep``) is a parser block and a function.
"""

from __future__ import annotations

import os

# One BLAS thread per process, set before numpy is first imported (the package's
# __init__ imports nothing heavy).  The suite runs thousands of tiny dense operations
# (5x5 expm, 20x20 eigh); with a threaded OpenBLAS on a 2-core machine each pays
# thread wake-up and contention costs: measured 7.2 s instead of 0.29 s for one
# certificate of the Fan robot under load.  Results do not depend on it; run time does.
# An explicit setting in the environment wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import sys  # noqa: E402
from collections.abc import Callable, Sequence  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

__all__ = ["build_parser", "load_sweeps", "main"]

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2


def _add_root(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--root",
        type=Path,
        default=None,
        help="repository root holding reproductions/ (default: the cwd or its nearest ancestor)",
    )


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (sub-commands: reproduce, list, performance, sweep)."""
    parser = argparse.ArgumentParser(
        prog="consensus-verify",
        description="Verify and reproduce the claims of multi-agent consensus-control papers.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    rep = sub.add_parser(
        "reproduce",
        help="recompute papers' claims, run their property checks, write reports",
        description="Recompute the published claims of PAPER(s) (default: all), run the "
        "property tests marked @pytest.mark.paper(PAPER), and write HTML/JSON reports.",
    )
    rep.add_argument("papers", nargs="*", metavar="PAPER", help="paper id(s); default: all")
    rep.add_argument(
        "--out",
        type=Path,
        default=None,
        help="report folder (default: <root>/reports; with --quick <root>/reports-quick)",
    )
    _add_root(rep)
    rep.add_argument(
        "--seed", type=int, default=0, help="base seed of every random quantity (default 0)"
    )
    rep.add_argument(
        "--quick",
        action="store_true",
        help="coarse grids and short runs: a smoke test, not a verdict",
    )
    rep.add_argument(
        "--overwrite",
        action="store_true",
        help="let a --quick run replace a full report in --out (refused otherwise)",
    )
    rep.add_argument(
        "--no-properties",
        action="store_true",
        help="do not run the property tests guarding the papers",
    )
    rep.add_argument(
        "--hypothesis-profile",
        default="ci",
        help="hypothesis profile of the property tests (dev, ci, thorough; default ci)",
    )
    rep.add_argument(
        "--bench",
        type=Path,
        action="append",
        default=[],
        help="pytest-benchmark JSON to show on the performance page (repeatable)",
    )
    rep.add_argument("-q", "--quiet", action="store_true", help="no progress lines on stderr")
    rep.set_defaults(func=_cmd_reproduce)

    lst = sub.add_parser("list", help="list the papers and their claims")
    _add_root(lst)
    lst.set_defaults(func=_cmd_list)

    perf = sub.add_parser("performance", help="render performance.html from benchmark JSON")
    perf.add_argument(
        "--bench",
        type=Path,
        action="append",
        default=[],
        help="pytest-benchmark JSON file (repeatable; default: <out>/benchmark*.json)",
    )
    perf.add_argument(
        "--out", type=Path, default=Path("reports"), help="report folder (default reports)"
    )
    perf.set_defaults(func=_cmd_performance)

    swp = sub.add_parser(
        "sweep",
        help="run a named parameter sweep of a paper (local cores or Dask; resumable)",
        description="Run the sweep NAME of reproductions/PAPER/sweeps.py (SWEEPS: name -> "
        "(function, default points)); finished points are cached, so a rerun resumes. "
        "Without NAME, list the paper's sweeps.",
    )
    swp.add_argument("paper", metavar="PAPER", help="paper id (folder under reproductions/)")
    swp.add_argument("name", nargs="?", default=None, metavar="NAME", help="sweep name")
    swp.add_argument(
        "--scheduler", default=None,
        help="Dask scheduler address, e.g. tcp://host:8786 (default: the local cores via joblib)",
    )
    swp.add_argument(
        "--cache", type=Path, default=None,
        help="cache folder of finished points (default <out>/.cache)",
    )
    swp.add_argument("--no-cache", action="store_true", help="do not read or write the cache")
    swp.add_argument(
        "--jobs", type=int, default=-1,
        help="local worker processes (joblib; default -1 = all cores; 1 = in this process)",
    )
    swp.add_argument(
        "--out", type=Path, default=None, help="output folder (default <root>/reports/sweeps)"
    )
    _add_root(swp)
    swp.add_argument("--seed", type=int, default=0, help="seed of the sweep (default 0)")
    swp.add_argument(
        "--limit", type=int, default=None, help="run only the first N points (a smoke test)"
    )
    swp.add_argument("-q", "--quiet", action="store_true", help="no progress line on stderr")
    swp.set_defaults(func=_cmd_sweep)
    return parser


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from .runner import Progress, reproduce

    progress = Progress(enabled=not args.quiet)
    runs = reproduce(
        args.papers,
        root=args.root,
        out=args.out,
        seed=args.seed,
        quick=args.quick,
        properties=not args.no_properties,
        profile=args.hypothesis_profile,
        progress=progress,
        bench=args.bench,
        overwrite=args.overwrite,
    )
    failed = [r.spec.id for r in runs if not r.ok]
    for run in runs:
        counts = run.ledger.verdict_counts()
        summary = ", ".join(f"{n} {v}" for v, n in counts.items() if n) or "no claims"
        props = run.ledger.properties
        bad = sum(p.outcome in {"failed", "error"} for p in props)
        if run.error:
            status = "FAILED: " + run.error
        else:
            status = "ok" if run.ok else f"FAILED: {bad} property check(s)"
        print(
            f"{run.spec.id}: {summary}; properties {len(props) - bad}/{len(props)} ok; "
            f"{status} -> {run.report_dir}"
        )
    if failed:
        print(f"failed: {', '.join(failed)}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def _cmd_list(args: argparse.Namespace) -> int:
    from .runner import discover_papers, find_root

    papers = discover_papers(find_root(args.root))
    for pid, spec in papers.items():
        print(f"{pid}: {spec.title} ({spec.authors})")
        for claim in spec.claims:
            pub = ""
            if claim.published is not None:
                units = f" {claim.published.units}" if claim.published.units else ""
                pub = f" [published: {claim.published.value}{units}]"
            print(f"  {claim.id} ({claim.where}): {claim.statement}{pub}")
        if not spec.claims:
            print("  (no claims yet)")
    return EXIT_OK


def _cmd_performance(args: argparse.Namespace) -> int:
    from .report import write_performance

    page = write_performance(args.out, args.bench)
    print(page)
    return EXIT_OK


def load_sweeps(root: Path, paper: str) -> dict[str, tuple[Callable[..., Any], list[dict[str, Any]]]]:
    """The ``SWEEPS`` dict of ``<root>/reproductions/<paper>/sweeps.py`` (validated).

    The file is imported by path as ``_consensus_verify_<paper>_sweeps`` (a stable
    name, so cache keys are stable) and registered for pickling by value, so that
    worker processes (joblib, Dask) that cannot import it by name can still run
    its functions.  ``ValueError`` if the file or a well-formed ``SWEEPS`` is missing.
    """

    path = root / "reproductions" / paper / "sweeps.py"
    if not path.is_file():
        raise ValueError(f"paper {paper!r} has no sweeps ({path} does not exist)")
    from .runner import import_paper_module

    module = import_paper_module(path.parent, "sweeps", reload=True)
    _pickle_by_value(module)
    sweeps = getattr(module, "SWEEPS", None)
    if not isinstance(sweeps, dict) or not sweeps:
        raise ValueError(f"{path} must define SWEEPS = {{name: (function, points), ...}}")
    for name, entry in sweeps.items():
        ok = (
            isinstance(entry, tuple) and len(entry) == 2 and callable(entry[0])
            and isinstance(entry[1], list) and all(isinstance(p, dict) for p in entry[1])
        )
        if not ok:
            raise ValueError(f"{path}: SWEEPS[{name!r}] must be (function, [dict, ...])")
    return sweeps


def _pickle_by_value(module: Any) -> None:
    import importlib

    for name in ("joblib.externals.cloudpickle", "cloudpickle"):
        try:
            importlib.import_module(name).register_pickle_by_value(module)
        except (ImportError, AttributeError, ValueError):  # not installed / too old
            continue


def _cmd_sweep(args: argparse.Namespace) -> int:
    import json

    from .provenance import versions
    from .runner import UnknownPaperError, discover_papers, find_root
    from .sweep import run_sweep

    root = find_root(args.root)
    papers = discover_papers(root)
    if args.paper not in papers:
        raise UnknownPaperError([args.paper], list(papers))
    sweeps = load_sweeps(root, args.paper)
    if args.name is None:
        for name, (func, points) in sweeps.items():
            doc = (func.__doc__ or "").strip().splitlines()
            print(f"{name}: {len(points)} points -- {doc[0] if doc else func.__name__}")
        return EXIT_OK
    if args.name not in sweeps:
        raise ValueError(
            f"paper {args.paper!r} has no sweep {args.name!r}; its sweeps: {', '.join(sweeps)}"
        )
    if args.jobs == 0 or args.jobs < -1:
        raise ValueError(f"--jobs must be -1 (all cores) or a positive number, got {args.jobs}")
    if args.limit is not None and args.limit < 1:
        raise ValueError(f"--limit must be >= 1, got {args.limit}")
    func, points = sweeps[args.name]
    points = points[: args.limit] if args.limit is not None else points
    out = args.out if args.out is not None else root / "reports" / "sweeps"
    out.mkdir(parents=True, exist_ok=True)
    cache = None if args.no_cache else (args.cache if args.cache is not None else out / ".cache")
    backend = "dask" if args.scheduler else ("serial" if args.jobs == 1 else "joblib")
    where = args.scheduler or ("this process" if backend == "serial" else f"joblib, {args.jobs} jobs")
    if not args.quiet:
        print(f"{args.paper} {args.name}: {len(points)} points on {where}; cache {cache}",
              file=sys.stderr)
    try:
        res = run_sweep(
            func, points, seed=args.seed, cache_dir=cache, backend=backend,  # type: ignore[arg-type]
            n_jobs=args.jobs, scheduler=args.scheduler, progress=not args.quiet,
        )
    except Exception as exc:  # a point raised: report it; the finished points are cached
        kept = "" if cache is None else f" (finished points are kept in {cache}; rerun to resume)"
        print(f"consensus-verify: error: sweep {args.name!r} failed: "
              f"{type(exc).__name__}: {exc}{kept}", file=sys.stderr)
        return EXIT_FAILED
    stem = out / f"{args.paper}-{args.name}"
    res.to_csv(stem.with_suffix(".csv"))
    meta = {
        **res.meta, "paper": args.paper, "sweep": args.name, "computed": res.computed,
        "cached": res.cached, "wall_time": res.wall_time, "backend": res.backend,
        "versions": versions(),
    }
    stem.with_suffix(".json").write_text(
        json.dumps({"meta": meta, "rows": res.rows}, indent=1), encoding="utf-8"
    )
    print(
        f"{args.paper} {args.name}: {len(res.rows)} points ({res.computed} computed, "
        f"{res.cached} from the cache) in {res.wall_time:.1f} s -> {stem.with_suffix('.csv')}"
    )
    return EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (0 ok, 1 failures, 2 usage error)."""
    from .runner import UnknownPaperError

    parser = build_parser()
    args = parser.parse_args(argv)
    func: Callable[[argparse.Namespace], int] = args.func
    try:
        return func(args)
    except UnknownPaperError as exc:
        print(f"consensus-verify: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except ValueError as exc:  # bad root, malformed published.toml, bad benchmark JSON
        print(f"consensus-verify: error: {exc}", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
