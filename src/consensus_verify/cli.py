"""Command line: ``consensus-verify`` (also ``python -m consensus_verify``).

Sub-commands
------------
``reproduce [PAPER ...] [--out DIR] [--root DIR] [--seed N] [--quick] [--no-properties]``
    Recompute the claims of the papers (default: all), run the property tests
    that guard them and write the HTML/JSON reports (default ``<root>/reports``).
    Exit code 0 if every reproduction ran and every property check passed,
    1 otherwise, 2 for a usage error (e.g. an unknown paper).
``list [--root DIR]``
    The papers and their claims, read from ``reproductions/*/published.toml``.
``performance [--bench FILE ...] [--out DIR]``
    Render ``performance.html`` from pytest-benchmark JSON files.

Each sub-command is one ``_cmd_<name>(args) -> int`` function registered in
:func:`build_parser`; adding one (e.g. ``sweep``) is a parser block and a function.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

__all__ = ["build_parser", "main"]

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2


def _add_root(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--root",
        type=Path,
        default=None,
        help="repository root holding reproductions/ (default: the cwd or its nearest ancestor)",
    )


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (sub-commands: reproduce, list, performance)."""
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
        "--out", type=Path, default=None, help="report folder (default: <root>/reports)"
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
