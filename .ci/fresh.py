#!/usr/bin/env python3
"""The fresh-machine check: clone, run the README's quick start verbatim, check the results.

    python3 .ci/fresh.py [--source REPO] [--workdir DIR] [--python PY] [--then CMD ...]

1. ``git clone`` the committed HEAD of ``--source`` (default: this repository) into an empty
   folder (``--workdir``, default a new temporary folder);
2. read the quick start from the clone's README: the first code block of "## Quick start"
   holds the two commands (regenerate every report; run the tests), the second the commands
   that show the command line is at hand (e.g. ``.venv/bin/consensus-verify list``);
3. run them verbatim with ``/bin/sh`` in the clone, with a fresh empty HOME and an environment
   cleaned of everything a new user would not have (virtual environments, PIP_*/UV_* settings
   such as PIP_BREAK_SYSTEM_PACKAGES, user site-packages, caches), ``python3`` on PATH being
   ``--python`` (default: the first python3 on the cleaned PATH);
4. check the results: every paper of reproductions/ has its report (index.html, claims.json,
   provenance.json, log.txt) naming the clone's commit, a clean tree, the lock file's hash and
   no version differing from the lock; the tests' pytest summary has passes and no failure;
   the command line lists every paper; the tree is still clean afterwards;
5. run the ``--then`` commands the same way (CI: lint and typecheck) and print a summary.

Exit code 0 if everything passed, 1 otherwise.  Standard library only.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent
LOCK = "requirements.lock"

#: Variables a fresh machine's user does not have; dropped from the environment.
DROP_EXACT = {
    "VIRTUAL_ENV", "VIRTUAL_ENV_PROMPT", "PYTHONPATH", "PYTHONHOME", "PYTHONUSERBASE",
    "PYTHONSTARTUP", "PYTHONNOUSERSITE", "CONDA_PREFIX", "CONDA_DEFAULT_ENV", "PIPX_HOME",
    "XDG_CACHE_HOME", "XDG_DATA_HOME", "XDG_CONFIG_HOME", "XDG_STATE_HOME",
    "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "MPLBACKEND",
}
DROP_PREFIXES = ("PIP_", "UV_", "NOX_", "HYPOTHESIS_", "PYTEST_", "CONSENSUS_VERIFY_")

_SUMMARY = re.compile(r"^=+ (?P<body>.*\d+ (?:passed|failed|error|errors|skipped).*) in [\d.]+s")
_COUNT = re.compile(r"(\d+) (passed|failed|errors?|skipped|xfailed|xpassed|deselected)")


# -- the README ----------------------------------------------------------------------------


def code_blocks(section: str) -> list[list[str]]:
    """The code blocks of a markdown section (indented by 4 spaces, or fenced) as line lists."""
    blocks: list[list[str]] = []
    current: list[str] | None = None
    fenced = False
    for line in section.splitlines():
        if line.strip().startswith("```"):
            if fenced:
                blocks.append(current or [])
                current, fenced = None, False
            else:
                current, fenced = [], True
            continue
        if fenced:
            assert current is not None
            current.append(line)
        elif line.startswith("    ") and line.strip():
            if current is None:
                current = []
            current.append(line[4:])
        elif line.strip() == "" and current is not None:
            continue  # a blank line inside an indented block
        elif current is not None:
            blocks.append(current)
            current = None
    if current is not None and not fenced:
        blocks.append(current)
    return [[ln.rstrip() for ln in b if ln.strip()] for b in blocks if any(ln.strip() for ln in b)]


def quick_start(readme: str) -> tuple[list[str], list[str]]:
    """(the two quick-start commands, the command-line commands) of the README's "Quick start".

    Raises ValueError if the section or its two code blocks are missing, or the first block
    does not hold exactly two commands (one regenerating the reports, one running the tests).
    """
    match = re.search(r"^## Quick start\s*$(.*?)(?=^## |\Z)", readme, re.M | re.S)
    if not match:
        raise ValueError("README.md has no '## Quick start' section")
    blocks = code_blocks(match.group(1))
    if len(blocks) < 2:
        raise ValueError(
            "the Quick start needs two code blocks (the two commands; the command line), "
            f"found {len(blocks)}"
        )
    commands = [strip_comment(c) for c in blocks[0]]
    if len(commands) != 2 or "reproduce" not in commands[0] or "tests" not in commands[1]:
        raise ValueError(
            f"the first Quick start block must be two commands, reproduce then tests: {commands}"
        )
    return commands, [strip_comment(c) for c in blocks[1]]


def strip_comment(line: str) -> str:
    """A shell line without its trailing ``# comment`` (none of our commands quote a '#')."""
    return line.split(" #", 1)[0].strip()


# -- the environment -----------------------------------------------------------------------


def _in_virtualenv(folder: str) -> bool:
    parent = Path(folder).parent
    return (parent / "pyvenv.cfg").is_file() or (parent / "conda-meta").is_dir()


def clean_env(base: dict[str, str], home: Path, shim_dir: Path | None) -> dict[str, str]:
    """``base`` as a new user would have it: a fresh HOME, no virtual environment, no overrides."""
    env = {
        k: v for k, v in base.items()
        if k not in DROP_EXACT and not k.startswith(DROP_PREFIXES)
    }
    old_home = base.get("HOME", "")
    path = []
    for entry in base.get("PATH", os.defpath).split(os.pathsep):
        if not entry or _in_virtualenv(entry):
            continue
        if old_home and entry.startswith(os.path.join(old_home, ".local")):
            continue  # pip --user installs of the developer
        path.append(entry)
    if shim_dir is not None:
        path.insert(0, str(shim_dir))
    env["PATH"] = os.pathsep.join(path)
    env["HOME"] = str(home)
    env["PYTHONUNBUFFERED"] = "1"
    return env


def resolve_python(python: str | None, env: dict[str, str]) -> str:
    """The real interpreter behind ``python`` (default: python3 on the cleaned PATH)."""
    exe = python or shutil.which("python3", path=env["PATH"])
    if not exe:
        raise SystemExit("fresh: no python3 on PATH")
    out = subprocess.run(
        [exe, "-c", "import sys; print(sys.executable)"], env=env, capture_output=True,
        text=True, check=True,
    )
    return out.stdout.strip()


# -- running -------------------------------------------------------------------------------


class Step:
    def __init__(self, name: str, command: str) -> None:
        self.name, self.command = name, command
        self.code: int | None = None
        self.seconds = 0.0
        self.output = ""


def run_step(step: Step, cwd: Path, env: dict[str, str], log: Path, timeout: float) -> Step:
    """Run ``step.command`` with /bin/sh in ``cwd``; stream and keep its output."""
    print(f"\n=== [fresh] {step.name}: {step.command}", flush=True)
    t0 = time.monotonic()
    lines: list[str] = []
    with open(log, "a", encoding="utf-8") as handle:
        handle.write(f"\n=== {step.name}: {step.command}\n")
        proc = subprocess.Popen(
            ["/bin/sh", "-c", step.command], cwd=cwd, env=env, stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, errors="replace",
        )
        assert proc.stdout is not None
        try:
            for line in proc.stdout:
                sys.stdout.write(line)
                handle.write(line)
                lines.append(line)
                if time.monotonic() - t0 > timeout:
                    proc.kill()
                    lines.append(f"fresh: killed after {timeout:.0f} s\n")
                    break
        finally:
            step.code = proc.wait()
    sys.stdout.flush()
    step.seconds = time.monotonic() - t0
    step.output = "".join(lines)
    print(f"=== [fresh] {step.name}: exit code {step.code} after {step.seconds:.0f} s", flush=True)
    return step


# -- checks --------------------------------------------------------------------------------


def pytest_counts(output: str) -> dict[str, int] | None:
    """The counts of pytest's last summary line (``=== 5 passed, 1 skipped in 3.2s ===``)."""
    found = None
    for line in output.splitlines():
        m = _SUMMARY.match(line.strip())
        if m:
            found = {kind.rstrip("s") if kind.startswith("error") else kind: int(n)
                     for n, kind in _COUNT.findall(m.group("body"))}
    return found


def check_tests(step: Step) -> list[str]:
    problems = []
    counts = pytest_counts(step.output)
    if counts is None:
        problems.append("the tests printed no pytest summary line (no test ran?)")
    else:
        if counts.get("passed", 0) == 0:
            problems.append(f"no test passed: {counts}")
        bad = {k: v for k, v in counts.items() if k in ("failed", "error") and v}
        if bad:
            problems.append(f"tests failed: {bad}")
    if step.code != 0:
        problems.append(f"the tests command exited with {step.code}")
    return problems


def papers_of(repo: Path) -> list[str]:
    return sorted(p.parent.name for p in (repo / "reproductions").glob("*/published.toml"))


def head_commit(repo: Path) -> str:
    return subprocess.run(["git", "rev-parse", "HEAD"], cwd=repo, capture_output=True,
                          text=True, check=True).stdout.strip()


def check_reports(repo: Path, step: Step, reports: str = "reports") -> list[str]:
    """Every paper's report is complete and says it came from this clean, locked checkout."""
    problems = []
    if step.code != 0:
        problems.append(f"the reproduce command exited with {step.code}")
    out = repo / reports
    if not (out / "index.html").is_file():
        problems.append(f"{reports}/index.html is missing")
    commit = head_commit(repo)
    lock = repo / LOCK
    lock_sha = hashlib.sha256(lock.read_bytes()).hexdigest() if lock.is_file() else None
    papers = papers_of(repo)
    if not papers:
        problems.append("no paper under reproductions/")
    for paper in papers:
        folder = out / paper
        missing = [n for n in ("index.html", "claims.json", "provenance.json", "log.txt")
                   if not (folder / n).is_file()]
        if missing:
            problems.append(f"{reports}/{paper}: missing {', '.join(missing)}")
            continue
        prov = json.loads((folder / "provenance.json").read_text(encoding="utf-8"))
        if prov.get("commit") != commit:
            problems.append(f"{paper}: provenance commit {prov.get('commit')} is not {commit}")
        if prov.get("dirty") is not False:
            problems.append(f"{paper}: provenance says dirty={prov.get('dirty')} "
                            f"({prov.get('git_note')}) in a fresh clone")
        if prov.get("lock_sha256") != lock_sha:
            problems.append(f"{paper}: lock hash {prov.get('lock_sha256')} is not {lock_sha}")
        if prov.get("lock_mismatches"):
            problems.append(f"{paper}: versions differ from the lock: {prov['lock_mismatches']}")
        if prov.get("quick") is not False:
            problems.append(f"{paper}: the report is a --quick one")
    leftovers = [p.name for p in out.glob(".*")] if out.is_dir() else []
    if leftovers:
        problems.append(f"{reports}/ has staging leftovers: {leftovers}")
    return problems


def check_cli(repo: Path, step: Step) -> list[str]:
    problems = []
    if step.code != 0:
        problems.append(f"`{step.command}` exited with {step.code}")
    if " list" in f" {step.command}":
        absent = [p for p in papers_of(repo) if f"{p}:" not in step.output]
        if absent:
            problems.append(f"`{step.command}` does not list {', '.join(absent)}")
    return problems


def check_clean(repo: Path) -> list[str]:
    status = subprocess.run(["git", "status", "--porcelain"], cwd=repo, capture_output=True,
                            text=True).stdout
    return [f"the quick start left the tree dirty (not git-ignored):\n{status}"] if status else []


# -- main ----------------------------------------------------------------------------------


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--source", default=str(HERE), help="repository to clone (default: this one)")
    p.add_argument("--workdir", type=Path, default=None,
                   help="empty folder for the clone and HOME (default: a new temporary folder)")
    p.add_argument("--keep", action="store_true", help="keep the work folder afterwards")
    p.add_argument("--python", default=None,
                   help="the interpreter that is `python3` (default: python3 on the clean PATH)")
    p.add_argument("--then", action="append", default=[], metavar="CMD",
                   help="a further command to run in the clone afterwards (repeatable)")
    p.add_argument("--copy-reports", type=Path, default=None, metavar="DIR",
                   help="copy the clone's reports/ here at the end")
    p.add_argument("--timeout", type=float, default=3600.0, help="seconds per command")
    p.add_argument("--skip", action="append", default=[], choices=["reproduce", "tests"],
                   help="do not run one of the two commands (a partial check)")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    work = args.workdir or Path(tempfile.mkdtemp(prefix="consensus-verify-fresh-"))
    work.mkdir(parents=True, exist_ok=True)
    if any(work.iterdir()):
        print(f"fresh: {work} is not empty", file=sys.stderr)
        return 2
    repo, home, shim = work / "repo", work / "home", work / "bin"
    home.mkdir()
    log = work / "fresh.log"
    start = time.monotonic()
    try:
        subprocess.run(["git", "clone", "--quiet", "--no-hardlinks", args.source, str(repo)],
                       check=True)
        commands, cli = quick_start((repo / "README.md").read_text(encoding="utf-8"))
        env = clean_env(dict(os.environ), home, None)
        python = resolve_python(args.python, env)
        shim.mkdir()
        (shim / "python3").symlink_to(python)
        env = clean_env(dict(os.environ), home, shim)
        version = subprocess.run([python, "--version"], capture_output=True, text=True).stdout
        print(f"fresh: clone of {args.source} at {head_commit(repo)[:12]} in {repo}\n"
              f"fresh: HOME={home}; python3 = {python} ({version.strip()})\n"
              f"fresh: quick start: {commands}; command line: {cli}", flush=True)

        results: list[tuple[Step, list[str]]] = []
        reproduce_cmd, tests_cmd = commands
        if "reproduce" not in args.skip:
            step = run_step(Step("reproduce", reproduce_cmd), repo, env, log, args.timeout)
            results.append((step, check_reports(repo, step)))
        if "tests" not in args.skip:
            step = run_step(Step("tests", tests_cmd), repo, env, log, args.timeout)
            results.append((step, check_tests(step)))
        for i, command in enumerate(cli):
            step = run_step(Step(f"cli-{i + 1}", command), repo, env, log, args.timeout)
            results.append((step, check_cli(repo, step)))
        for i, command in enumerate(args.then):
            step = run_step(Step(f"then-{i + 1}", command), repo, env, log, args.timeout)
            results.append((step, [] if step.code == 0 else [f"exit code {step.code}"]))
        clean = check_clean(repo)
        if args.copy_reports is not None and (repo / "reports").is_dir():
            shutil.copytree(repo / "reports", args.copy_reports, symlinks=True,
                            dirs_exist_ok=True)

        print(f"\n=== [fresh] summary ({time.monotonic() - start:.0f} s in all; log {log})")
        failed = 0
        for step, problems in results:
            status = "ok" if not problems else "FAILED"
            failed += bool(problems)
            print(f"  {step.name:10} {status:6} {step.seconds:6.0f} s  {step.command}")
            for problem in problems:
                print(f"      - {problem}")
        for problem in clean:
            print(f"  tree       FAILED: {problem}")
        counts = next((pytest_counts(s.output) for s, _ in results if s.name == "tests"), None)
        if counts:
            # the plain closing line: 'tests: N passed, N failed, N skipped'
            print(f"tests: {counts.get('passed', 0)} passed, "
                  f"{counts.get('failed', 0) + counts.get('error', 0)} failed, "
                  f"{counts.get('skipped', 0)} skipped")
        ok = failed == 0 and not clean
        print("fresh: all checks passed" if ok else "fresh: FAILED", flush=True)
        return 0 if ok else 1
    finally:
        if args.keep or args.workdir is not None:
            print(f"fresh: work folder kept: {work}")
        else:
            shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
