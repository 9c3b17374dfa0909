"""Wall time of the suite itself: ``nox -s tests`` and ``nox -s reproduce``, and hypothesis speed.

Runs both sessions as subprocesses (one after the other, never in parallel: the
2 cores are shared), times them, and writes a JSON in the pytest-benchmark
layout that ``consensus-verify performance`` renders (``benchmarks`` rows with
``stats`` and ``extra_info`` holding ``ratio``, ``target``, ``comparison``,
``description``, ``versions``):

* ``suite: tests`` -- ratio = wall minutes, target ``<= 15`` (CI);
* ``suite: reproduce`` -- ratio = wall minutes, target ``<= 5``;
* ``hypothesis: <test>`` -- the slowest properties (by the time hypothesis spent
  on them, from ``--hypothesis-show-statistics``): ratio = examples per second
  (no target; the row shows where the suite's time goes).

It is slow (the whole test suite and every reproduction), so ``nox -s bench``
runs it only when asked: ``nox -s bench -- --suite``.  Directly::

    python benchmarks/suite_timing.py [--out reports/benchmark-suite.json] [--direct]

``--direct`` runs the commands of the sessions (``pytest --hypothesis-profile=ci
--ignore=benchmarks ...`` and ``consensus-verify reproduce``) in the current
environment instead of through nox (no virtualenv install in the time).  The
reproduction writes to a temporary folder (the report in ``reports/`` is left
alone).  The full output of each command is kept next to the JSON
(``suite-tests.log``, ``suite-reproduce.log``).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
TARGET_TESTS_MIN = 15.0
TARGET_REPRODUCE_MIN = 5.0

_TEST_ID = re.compile(r"^(\S+::\S+):\s*$")
_PHASE = re.compile(r"^\s*- during (\w+) phase \(([\d.]+) seconds\):")
# "50 passing examples, 0 failing examples, 3 invalid examples" (hypothesis 6.1xx) or
# "5 passing, 0 failing, and 0 invalid test cases" (newer)
_COUNTS = re.compile(
    r"^\s*- (\d+) passing(?: examples?)?, (\d+) failing(?: examples?)?, (?:and )?(\d+) invalid"
)
_PYTEST_SUMMARY = re.compile(
    r"^=*\s*(\d+ (?:passed|failed|errors?|skipped|deselected|xfailed|xpassed)\b.*?) in ([\d.]+)s",
    re.MULTILINE,
)


def parse_hypothesis_statistics(text: str) -> list[dict[str, Any]]:
    """Per property test: seconds hypothesis spent (all phases) and examples run (passing, failing, invalid).

    Reads the blocks that ``pytest --hypothesis-show-statistics`` prints::

        tests/test_x.py::test_y:
          - during generate phase (0.52 seconds):
            - 50 passing examples, 0 failing examples, 3 invalid examples
    """
    out: dict[str, dict[str, Any]] = {}
    current: str | None = None
    for line in text.splitlines():
        m = _TEST_ID.match(line)
        if m:
            current = m.group(1)
            out.setdefault(current, {"test": current, "seconds": 0.0, "examples": 0, "phases": {}})
            continue
        if current is None:
            continue
        m = _PHASE.match(line)
        if m:
            phase, sec = m.group(1), float(m.group(2))
            out[current]["seconds"] += sec
            out[current]["phases"][phase] = sec
            continue
        m = _COUNTS.match(line)
        if m:
            out[current]["examples"] += sum(int(g) for g in m.groups())
    for row in out.values():
        row["examples_per_s"] = row["examples"] / row["seconds"] if row["seconds"] > 0 else None
    return sorted(out.values(), key=lambda r: -r["seconds"])


def _pytest_summary(text: str) -> dict[str, Any]:
    found = _PYTEST_SUMMARY.findall(text)
    if not found:
        return {}
    summary, secs = found[-1]
    return {"pytest_summary": summary.strip(), "pytest_seconds": float(secs)}


def _run(cmd: list[str], log: Path) -> tuple[float, int, str]:
    print(f"suite_timing: {' '.join(cmd)}", file=sys.stderr, flush=True)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    text = proc.stdout + "\n" + proc.stderr
    log.write_text(text, encoding="utf-8")
    print(f"suite_timing: exit {proc.returncode} after {wall:.1f} s (log: {log})", file=sys.stderr)
    return wall, proc.returncode, text


def _machine() -> dict[str, Any]:
    try:  # the same fields pytest-benchmark records
        from pytest_benchmark.plugin import pytest_benchmark_generate_machine_info

        return dict(pytest_benchmark_generate_machine_info())
    except Exception:  # noqa: BLE001 - any failure: fall back to the platform module
        uname = platform.uname()
        return {
            "node": uname.node, "processor": uname.processor, "machine": uname.machine,
            "python_implementation": platform.python_implementation(),
            "python_version": platform.python_version(), "system": uname.system,
            "release": uname.release, "cpu": {"count": os.cpu_count()},
        }


def _row(name: str, seconds: float, extra: dict[str, Any]) -> dict[str, Any]:
    return {
        "name": name, "fullname": name, "group": "suite",
        "stats": {"mean": seconds, "median": seconds, "min": seconds, "max": seconds, "rounds": 1},
        "extra_info": extra,
    }


def _hypothesis_rows(text: str, top: int, common: dict[str, Any]) -> list[dict[str, Any]]:
    return [
        _row(f"hypothesis: {prop['test']}", prop["seconds"], {
            **common, "ratio": prop["examples_per_s"],
            "description": "one of the slowest properties: ratio = hypothesis examples per "
            "second (all phases; no target)",
            "examples": prop["examples"], "phases_s": prop["phases"],
        })
        for prop in parse_hypothesis_statistics(text)[:top]
    ]


def _reparse(out: Path, top: int) -> int:
    data = json.loads(out.read_text(encoding="utf-8"))
    suite = [r for r in data["benchmarks"] if r["name"].startswith("suite:")]
    tests = next((r for r in suite if r["name"] == "suite: tests"), None)
    if tests is None:
        raise SystemExit(f"{out} has no 'suite: tests' row to attach the properties to")
    common = {k: tests["extra_info"][k] for k in ("versions", "cpu_count", "runner",
                                                  "load_average_1_5_15min")}
    text = (out.parent / "suite-tests.log").read_text(encoding="utf-8")
    data["benchmarks"] = suite[:1] + _hypothesis_rows(text, top, common) + suite[1:]
    out.write_text(json.dumps(data, indent=2), encoding="utf-8")
    print(f"suite_timing: rebuilt the hypothesis rows of {out}", file=sys.stderr)
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "reports" / "benchmark-suite.json")
    parser.add_argument("--direct", action="store_true", help="run the commands without nox")
    parser.add_argument("--skip-tests", action="store_true")
    parser.add_argument("--skip-reproduce", action="store_true")
    parser.add_argument("--top", type=int, default=5, help="slowest properties to report")
    parser.add_argument(
        "--reparse", action="store_true",
        help="run nothing: rebuild the hypothesis rows of --out from the kept suite-tests.log",
    )
    args = parser.parse_args(argv)
    if args.reparse:
        return _reparse(args.out, args.top)

    sys.path.insert(0, str(ROOT / "src"))
    from consensus_verify.provenance import git_state, versions

    use_nox = not args.direct and shutil.which("nox") is not None
    out = args.out
    out.parent.mkdir(parents=True, exist_ok=True)
    env_note = "nox (session install included)" if use_nox else "direct (current environment)"
    common = {
        "versions": versions(), "cpu_count": os.cpu_count(), "runner": env_note,
        "load_average_1_5_15min": [round(x, 2) for x in os.getloadavg()] if hasattr(os, "getloadavg") else None,
    }
    rows: list[dict[str, Any]] = []
    failed = False
    if not args.skip_tests:
        stats_flag = "--hypothesis-show-statistics"
        cmd = (
            ["nox", "-s", "tests", "--", stats_flag] if use_nox
            else [sys.executable, "-m", "pytest", "--hypothesis-profile=ci", "--ignore=benchmarks",
                  "--durations=15", stats_flag]
        )
        wall, rc, text = _run(cmd, out.parent / "suite-tests.log")
        failed |= rc != 0
        rows.append(_row("suite: tests", wall, {
            **common, "ratio": wall / 60.0, "target": TARGET_TESTS_MIN, "comparison": "<=",
            "description": f"wall minutes of {' '.join(cmd[:3])} (hypothesis ci profile); "
            f"exit code {rc}",
            "exit_code": rc, "command": " ".join(cmd), **_pytest_summary(text),
        }))
        rows.extend(_hypothesis_rows(text, args.top, common))
    if not args.skip_reproduce:
        with tempfile.TemporaryDirectory(prefix="cv-suite-reproduce-") as tmp:
            cmd = (
                ["nox", "-s", "reproduce", "--", "--out", tmp] if use_nox
                else [sys.executable, "-m", "consensus_verify", "reproduce", "--out", tmp]
            )
            wall, rc, _ = _run(cmd, out.parent / "suite-reproduce.log")
        failed |= rc != 0
        rows.append(_row("suite: reproduce", wall, {
            **common, "ratio": wall / 60.0, "target": TARGET_REPRODUCE_MIN, "comparison": "<=",
            "description": f"wall minutes of {' '.join(cmd[:3])} (every paper, its property "
            f"checks, the reports); exit code {rc}",
            "exit_code": rc, "command": " ".join(cmd[:-2]),
        }))
    git = git_state(ROOT)
    payload = {
        "machine_info": _machine(),
        "commit_info": {"id": git.commit, "dirty": git.dirty},
        "datetime": _dt.datetime.now(_dt.UTC).isoformat(),
        "version": "benchmarks/suite_timing.py",
        "benchmarks": rows,
    }
    out.write_text(json.dumps(payload, indent=2), encoding="utf-8")
    for r in rows:
        e = r["extra_info"]
        tgt = f" (target {e['comparison']} {e['target']:g})" if "target" in e else ""
        ratio = e["ratio"]
        print(f"{r['name']}: ratio {ratio:.4g}{tgt}" if ratio is not None else f"{r['name']}: -")
    print(f"suite_timing: wrote {out}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
