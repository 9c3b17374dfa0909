"""The performance page: the last benchmark results, with their date and machine.

Benchmark results (``pytest-benchmark --benchmark-json``) are shown on
``performance.html``.  A benchmark states a speed target through its
``extra_info``: ``ratio`` (measured), ``target`` and optionally ``comparison``
(``">="``, the default: the ratio must reach the target, or ``"<="``) and
``description``; ``versions`` (a dict) at the top level of the JSON, or in
``extra_info``, is shown as well.

The page is never empty: without benchmark files next to the report it shows
the ones of the repository's ``reports/`` folder (the last ``nox -s bench``), and
without any it says so and how to run them.

The page also shows the last mutation-testing run (``mutants.json``, written by
``nox -s mutants``, found the same way): the kill rate of each module group, the
issue's targets with their 95 % intervals, and a link to ``mutants.html`` (every
survivor's diff) when that page sits beside it.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

__all__ = [
    "find_benchmarks",
    "find_mutants",
    "load_benchmarks",
    "load_mutants",
    "render_performance",
    "write_performance",
]

_PATTERN = "benchmark*.json"


def find_benchmarks(out_dir: str | Path, root: str | Path | None = None) -> list[Path]:
    """Benchmark files: ``<out_dir>/benchmark*.json``, else ``<root>/reports/benchmark*.json``.

    ``root`` defaults to the repository around the working directory (if any).
    """
    found = sorted(Path(out_dir).glob(_PATTERN))
    if found:
        return found
    reports = _repo_reports(root)
    return [] if reports is None else sorted(reports.glob(_PATTERN))


def _short_commit(commit: str) -> str:
    """A commit id shortened to 10 hex digits (keeping a ``-dirty`` mark); any other text as is."""
    head, dirty, _ = commit.partition("-dirty")
    if head and all(c in "0123456789abcdef" for c in head):
        return head[:10] + dirty
    return commit


def _read_json(p: Path) -> Any:
    """The JSON in ``p``; ``ValueError`` naming the file if it is not valid JSON."""
    try:
        return json.loads(p.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise ValueError(f"{p} is not valid JSON: {exc}") from exc


def _repo_reports(root: str | Path | None) -> Path | None:
    if root is None:
        from .runner import find_root

        try:
            root = find_root()
        except ValueError:
            return None
    return Path(root) / "reports"


def find_mutants(out_dir: str | Path, root: str | Path | None = None) -> Path | None:
    """The mutation-testing summary: ``<out_dir>/mutants.json``, else ``<root>/reports/mutants.json``
    (the last ``nox -s mutants`` here), else the committed ``<root>/tests/mutants_record.json``."""
    here = Path(out_dir) / "mutants.json"
    if here.is_file():
        return here
    reports = _repo_reports(root)
    if reports is None:
        return None
    for candidate in (reports / "mutants.json", reports.parent / "tests" / "mutants_record.json"):
        if candidate.is_file():
            return candidate
    return None


def load_mutants(path: str | Path | None) -> dict[str, Any] | None:
    """The rows of the page's mutation-testing section from a ``mutants.json``, or None.

    Raises ``ValueError`` naming the file if it is not the JSON ``tests/mutants_run.py`` writes.
    """
    if path is None:
        return None
    p = Path(path)
    data = _read_json(p)
    if not isinstance(data, dict) or not isinstance(data.get("groups"), dict):
        raise ValueError(f"{p} is not a mutation-testing summary (no 'groups' object)")
    groups = []
    for name, g in data["groups"].items():
        counts = g.get("counts", {})
        groups.append(
            {
                "name": name,
                "files": len(g.get("files", {})),
                "mutants": g.get("mutants"),
                "killed": counts.get("killed", 0) + counts.get("timeout", 0),
                "survived": counts.get("survived", 0) + counts.get("no tests", 0),
                "equivalent": counts.get("equivalent", 0),
                "kill_rate": g.get("kill_rate"),
                "interval": g.get("interval"),
                "sample": g.get("sample"),
                "complete": g.get("complete"),
                "commit": _short_commit(g.get("commit") or ""),
                "date": g.get("date"),
            }
        )
    targets = [
        {"name": k, "target": v.get("target"), "estimate": v.get("estimate"), "met": v.get("met")}
        for k, v in (data.get("targets") or {}).items()
    ]
    page = p.parent / "mutants.html"
    return {
        "file": p.name,
        "tool": data.get("tool"),
        "profile": data.get("profile"),
        "targets": targets,
        "groups": groups,
        "page": page.name if page.is_file() else None,
    }


def load_benchmarks(paths: Sequence[str | Path]) -> list[dict[str, Any]]:
    """Read pytest-benchmark JSON files into the rows of the performance page.

    Raises ``ValueError`` naming the file if it is not valid benchmark JSON.
    """
    runs = []
    for path in paths:
        p = Path(path)
        data = _read_json(p)
        if not isinstance(data, dict) or not isinstance(data.get("benchmarks"), list):
            raise ValueError(f"{p} is not pytest-benchmark JSON (no 'benchmarks' list)")
        machine = data.get("machine_info", {}) or {}
        cpu = machine.get("cpu", {}) or {}
        commit = data.get("commit_info", {}) or {}
        versions = dict(data.get("versions", {}) or {})
        rows = []
        for b in data["benchmarks"]:
            stats = b.get("stats", {}) or {}
            extra = dict(b.get("extra_info", {}) or {})
            versions.update(extra.pop("versions", {}) or {})
            ratio, target = extra.pop("ratio", None), extra.pop("target", None)
            comparison = str(extra.pop("comparison", ">="))
            meets = None
            if isinstance(ratio, int | float) and isinstance(target, int | float):
                meets = ratio >= target if comparison == ">=" else ratio <= target
            rows.append(
                {
                    "name": b.get("fullname") or b.get("name", "?"),
                    "group": b.get("group"),
                    "description": extra.pop("description", ""),
                    "mean": stats.get("mean"),
                    "median": stats.get("median"),
                    "min": stats.get("min"),
                    "rounds": stats.get("rounds"),
                    "ratio": ratio,
                    "target": target,
                    "comparison": comparison,
                    "meets": meets,
                    "extra": extra,
                }
            )
        runs.append(
            {
                "file": p.name,  # the name only: a report never shows an absolute path
                "datetime": data.get("datetime"),
                "machine": {
                    "node": machine.get("node"),
                    "processor": cpu.get("brand_raw") or machine.get("processor"),
                    "cpu_count": cpu.get("count"),
                    "system": " ".join(
                        str(machine.get(k, "")) for k in ("system", "release", "machine")
                    ).strip(),
                    "python": " ".join(
                        str(machine.get(k, "")) for k in ("python_implementation", "python_version")
                    ).strip(),
                },
                "commit": {"id": commit.get("id"), "dirty": commit.get("dirty")},
                "pytest_benchmark": data.get("version"),
                "versions": versions,
                "benchmarks": rows,
            }
        )
    return runs


def render_performance(
    runs: Sequence[Mapping[str, Any]], mutants: Mapping[str, Any] | None = None
) -> str:
    """The performance page (a string) for the output of :func:`load_benchmarks` and
    :func:`load_mutants`."""
    from .report import _env

    return _env().get_template("performance.html.j2").render(runs=list(runs), mutants=mutants)


def write_performance(
    out_dir: str | Path, bench: Sequence[str | Path] = (), *, root: str | Path | None = None
) -> Path:
    """Write ``<out_dir>/performance.html``.

    Shows the benchmark JSON files ``bench``; without any, those :func:`find_benchmarks`
    finds; with none, "no benchmark run yet" and how to run them.  Below them, the last
    mutation-testing run that :func:`find_mutants` finds (or how to run one).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = [Path(b) for b in bench] or find_benchmarks(out, root)
    page = out / "performance.html"
    mutants = load_mutants(find_mutants(out, root))
    page.write_text(render_performance(load_benchmarks(paths), mutants), encoding="utf-8")
    return page
