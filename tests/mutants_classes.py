"""Issue 9: every class of test hole has a test that fails on a realistic edit of the library.

A reviewer's mutation review found classes of holes: edits of the library source that the
suite did not notice although each gave a wrong answer on some input (a certificate accepting
margins just below its tolerance, a dropped ``Gamma > 0`` check, ...).  The issue asks that
every class "has a test that fails on the corresponding edit" and that it is written down
which test kills which class.  ``tests/mutants_classes.toml`` is that note; this script makes
it a command that can be re-run and fails when a claim stops being true::

    python tests/mutants_classes.py              # every entry
    python tests/mutants_classes.py --only 5     # the entries of class 5 (or --only 5b, --only 5,7)
    python tests/mutants_classes.py --json classes.json   # the results as JSON too

How a claim is checked (never touching the working tree, where other people work):

1. ``src/``, ``tests/`` and ``pyproject.toml`` are copied into a temporary directory (byte
   code is not copied and not written, ``PYTHONDONTWRITEBYTECODE=1``, so an edited module
   can never be served from a stale ``.pyc``; numba's on-disk caches are copied, they are
   keyed by their source file's time stamp and size and only spare compile time).
2. Every test is run with ``PYTHONPATH=<copy>/src`` from inside the copy, and the script
   first asks a fresh interpreter where ``consensus_verify`` comes from: it must be the copy
   (an editable install of the working tree would otherwise be imported, and every edit
   would "survive").
3. Baseline: the named tests of each test file run once on the unedited copy and must pass.
   A test that fails without the edit proves nothing about the edit.
4. For each entry: every ``original`` snippet must occur exactly once in its file (otherwise
   "edit not found": the source changed and the entry must be updated), the edited file must
   still compile (a syntax error would "kill" every test and prove nothing), then EACH named
   test runs alone (``pytest -q -p no:cacheprovider --hypothesis-profile=ci -x <node>``) and
   must FAIL.  The file is restored (and checked byte for byte) before the next entry.

Results per (entry, test): ``killed`` (the test failed: pytest exit status 1), ``SURVIVED``
(it passed), ``timeout`` (counted as killed, as in mutation testing: the edit made the test
hang), ``error`` (pytest could not run it, e.g. a collection error: not a kill), ``baseline
failed``.  Per entry: ``edit not found`` / ``does not compile`` when the edit cannot be
applied.  The exit status is 1 unless every named test kills its edit.

The TOML format (one ``[[mutant]]`` per edit; an edit may change several places, e.g. class
5, where two layers are weakened together)::

    [[mutant]]
    id = "1a"                      # unique; --only accepts the id or the class number
    class = 1
    class_name = "certificate never tested at its boundary"
    what = "DEFAULT_MARGIN set to 0"
    tests = ["tests/test_certificate.py::test_default_tolerance_is_not_zero"]
    [[mutant.edit]]
    file = "src/consensus_verify/certificate.py"
    original = '''DEFAULT_MARGIN = 1e-7'''
    mutated = '''DEFAULT_MARGIN = 0.0'''
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_TOML = ROOT / "tests" / "mutants_classes.toml"
#: wall seconds per pytest run; a hanging test is reported as "timeout"
TIMEOUT = 900.0
PYTEST = ["-m", "pytest", "-q", "-p", "no:cacheprovider", "--hypothesis-profile=ci", "-x"]
#: the result words of the table (also the JSON values)
KILLED, SURVIVED, TIMEOUT_WORD, ERROR = "killed", "SURVIVED", "timeout", "error"
NOT_FOUND, NO_COMPILE, BASELINE_FAILED = "edit not found", "does not compile", "baseline failed"
#: results that count as the test failing on the edit
KILLS = (KILLED, TIMEOUT_WORD)


@dataclass(frozen=True)
class Edit:
    """Replace ``original`` (must occur exactly once in ``file``) by ``mutated``."""

    file: str
    original: str
    mutated: str


@dataclass(frozen=True)
class Mutant:
    """One realistic edit of a class of holes and the tests claimed to fail on it."""

    id: str
    cls: int
    class_name: str
    what: str
    tests: tuple[str, ...]
    edits: tuple[Edit, ...]


@dataclass
class Outcome:
    """The result of one entry: per test its result word, or one word for the whole entry."""

    id: str
    cls: int
    class_name: str
    what: str
    files: list[str]
    status: str = ""  # NOT_FOUND / NO_COMPILE, or "" when the edit applied
    detail: str = ""
    tests: dict[str, str] = field(default_factory=dict)
    seconds: dict[str, float] = field(default_factory=dict)
    #: per killed test, pytest's short summary line ("FAILED <node> - AssertionError ..."): the
    #: record shows HOW the test failed (an assertion, not an import error)
    reasons: dict[str, str] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return not self.status and bool(self.tests) and all(r in KILLS for r in self.tests.values())


def load(path: Path) -> list[Mutant]:
    """Read and check the TOML file (unique ids, test node ids, non-empty edits)."""
    with path.open("rb") as fh:
        data = tomllib.load(fh)
    out: list[Mutant] = []
    for i, m in enumerate(data.get("mutant", [])):
        where = f"{path.name}: mutant #{i + 1} ({m.get('id', '?')})"
        for key in ("id", "class", "class_name", "what", "tests", "edit"):
            if key not in m:
                raise ValueError(f"{where} has no {key!r}")
        tests = tuple(m["tests"])
        if not tests or not all(
            isinstance(t, str) and t.startswith("tests/") and "::" in t for t in tests
        ):
            raise ValueError(f"{where}: tests must be pytest node ids 'tests/<file>.py::<name>'")
        edits = tuple(Edit(e["file"], e["original"], e["mutated"]) for e in m["edit"])
        for e in edits:
            if not e.file.startswith("src/") or not e.original or e.original == e.mutated:
                raise ValueError(
                    f"{where}: an edit needs a src/ file, an original and a different mutated text"
                )
        out.append(Mutant(str(m["id"]), int(m["class"]), m["class_name"], m["what"], tests, edits))
    ids = [m.id for m in out]
    if len(set(ids)) != len(ids):
        raise ValueError(
            f"{path.name}: duplicate ids {sorted({x for x in ids if ids.count(x) > 1})}"
        )
    return out


def make_copy(dest: Path) -> None:
    """``src/``, ``tests/``, ``pyproject.toml`` into ``dest``, without byte code (numba caches kept)."""

    def ignore(directory: str, names: list[str]) -> set[str]:
        skip = {
            n
            for n in names
            if n.endswith((".pyc", ".pyo")) or n in (".hypothesis", ".pytest_cache")
        }
        return skip

    for name in ("src", "tests"):
        shutil.copytree(ROOT / name, dest / name, ignore=ignore, symlinks=True)
    shutil.copy2(ROOT / "pyproject.toml", dest / "pyproject.toml")


def environment(copy: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(copy / "src")
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    env["COLUMNS"] = "250"  # pytest's summary line keeps the exception ("FAILED node - Assert...")
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        env[var] = "1"
    return env


def check_import_location(copy: Path, env: dict[str, str]) -> str:
    """The file ``consensus_verify`` is imported from, which must lie inside the copy."""
    res = subprocess.run(
        [sys.executable, "-c", "import consensus_verify; print(consensus_verify.__file__)"],
        cwd=copy,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    where = res.stdout.strip()
    if res.returncode != 0 or not Path(where).resolve().is_relative_to(copy.resolve()):
        raise RuntimeError(
            f"consensus_verify is not imported from the copy {copy}: {where!r} {res.stderr[-500:]}"
        )
    return where


def run_pytest(copy: Path, env: dict[str, str], nodes: list[str]) -> tuple[str, float, str]:
    """Run ``nodes`` in the copy: (result word, seconds, output tail).  Exit 1 = a test failed."""
    t0 = time.monotonic()
    try:
        res = subprocess.run(
            [sys.executable, *PYTEST, *nodes],
            cwd=copy,
            env=env,
            capture_output=True,
            text=True,
            timeout=TIMEOUT,
        )
    except subprocess.TimeoutExpired:
        return TIMEOUT_WORD, time.monotonic() - t0, ""
    dt = time.monotonic() - t0
    tail = (res.stdout + res.stderr)[-1500:]
    # 0: all passed; 1: some test failed (or errored in its fixture); 2-5: interrupted,
    # internal error, usage error, no tests collected -- the test never ran: not a kill
    word = {0: SURVIVED, 1: KILLED}.get(res.returncode, ERROR)
    return word, dt, tail


def failure_line(output: str) -> str:
    """pytest's short test summary line of the first failure (``-ra`` is in pyproject.toml)."""
    lines = [ln for ln in output.splitlines() if ln.startswith(("FAILED ", "ERROR "))]
    return lines[0][:300] if lines else ""


def apply(copy: Path, m: Mutant) -> tuple[dict[Path, bytes], str, str]:
    """Apply ``m``'s edits in the copy: (saved originals, status, detail); status '' = applied."""
    saved: dict[Path, bytes] = {}
    texts: dict[Path, str] = {}
    for e in m.edits:
        path = copy / e.file
        if not path.is_file():
            return {}, NOT_FOUND, f"{e.file} does not exist"
        if path not in texts:
            raw = path.read_bytes()
            saved[path] = raw
            texts[path] = raw.decode()
        n = texts[path].count(e.original)
        if n != 1:
            return (
                {},
                NOT_FOUND,
                f"{e.file}: the original occurs {n} times (must be once): {e.original[:80]!r}",
            )
        texts[path] = texts[path].replace(e.original, e.mutated)
    for path, text in texts.items():
        try:
            compile(text, str(path), "exec")
        except SyntaxError as exc:
            return {}, NO_COMPILE, f"{path.name}: {exc}"
    for path, text in texts.items():
        path.write_text(text)
    return saved, "", ""


def restore(saved: dict[Path, bytes]) -> None:
    for path, raw in saved.items():
        path.write_bytes(raw)
        if hashlib.sha256(path.read_bytes()).digest() != hashlib.sha256(raw).digest():
            raise RuntimeError(f"could not restore {path}")


def select(mutants: list[Mutant], only: str | None) -> list[Mutant]:
    if only is None:
        return mutants
    keys = {k.strip() for k in only.split(",") if k.strip()}
    chosen = [m for m in mutants if m.id in keys or str(m.cls) in keys]
    unknown = keys - {m.id for m in mutants} - {str(m.cls) for m in mutants}
    if unknown or not chosen:
        raise SystemExit(f"--only {only}: no entry has the id or class number {sorted(unknown)}")
    return chosen


def table(outcomes: list[Outcome]) -> str:
    rows = [("class", "id", "edit", "test", "result")]
    for o in outcomes:
        label = f"{o.cls}. {o.class_name}"
        if o.status:
            rows.append((label, o.id, o.what, "-", f"{o.status}: {o.detail}"))
        for node, word in o.tests.items():
            rows.append(
                (label, o.id, o.what, node.split("::", 1)[1] if "::" in node else node, word)
            )
    widths = [min(max(len(r[i]) for r in rows), cap) for i, cap in enumerate((48, 4, 60, 70, 40))]

    def fmt(r: tuple[str, ...]) -> str:
        return " | ".join(
            (c if len(c) <= w else c[: w - 1] + "~").ljust(w)
            for c, w in zip(r, widths, strict=True)
        )

    return "\n".join([fmt(rows[0]), "-+-".join("-" * w for w in widths), *map(fmt, rows[1:])])


def git_state() -> dict[str, Any]:
    """HEAD and the uncommitted changes of src/ and tests/ at the time of the copy (read only)."""

    def git(*args: str) -> str:
        try:
            return subprocess.run(
                ["git", *args], cwd=ROOT, capture_output=True, text=True, timeout=60
            ).stdout
        except (OSError, subprocess.TimeoutExpired):
            return ""

    return {
        "head": git("rev-parse", "HEAD").strip(),
        "uncommitted": git(
            "status", "--porcelain", "--", "src", "tests", "pyproject.toml"
        ).splitlines(),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--only",
        help="only the entries with these ids or class numbers, comma-separated (e.g. 5b or 5,7)",
    )
    ap.add_argument("--json", type=Path, help="write the results as JSON to this path")
    ap.add_argument(
        "--toml", type=Path, default=DEFAULT_TOML, help="the entries (default: %(default)s)"
    )
    ap.add_argument(
        "--keep", action="store_true", help="keep the temporary copy (its path is printed)"
    )
    args = ap.parse_args(argv)
    mutants = select(load(args.toml), args.only)
    state = git_state()
    tmp = Path(tempfile.mkdtemp(prefix="mutants_classes_"))
    outcomes: list[Outcome] = []
    baseline: dict[str, dict[str, Any]] = {}
    try:
        copy = tmp / "repo"
        make_copy(copy)
        env = environment(copy)
        imported = check_import_location(copy, env)
        print(f"copy: {copy}\nconsensus_verify imported from {imported}", flush=True)
        # baseline: the named tests of each test file, once, on the unedited copy
        by_file: dict[str, list[str]] = {}
        for m in mutants:
            for node in m.tests:
                nodes = by_file.setdefault(node.split("::", 1)[0], [])
                if node not in nodes:
                    nodes.append(node)
        for fname, nodes in by_file.items():
            word, dt, tail = run_pytest(copy, env, nodes)
            passed = word == SURVIVED  # exit 0: every named test passes without the edit
            baseline[fname] = {
                "passed": passed,
                "seconds": round(dt, 1),
                "nodes": nodes,
                **({} if passed else {"output": tail}),
            }
            print(f"baseline {fname}: {'pass' if passed else 'FAIL'} ({dt:.0f} s)", flush=True)
            if not passed:
                print(tail, flush=True)
        for m in mutants:
            o = Outcome(m.id, m.cls, m.class_name, m.what, sorted({e.file for e in m.edits}))
            outcomes.append(o)
            saved, o.status, o.detail = apply(copy, m)
            if o.status:
                print(f"[{m.id}] {o.status}: {o.detail}", flush=True)
                continue
            try:
                for node in m.tests:
                    if not baseline[node.split("::", 1)[0]]["passed"]:
                        o.tests[node] = BASELINE_FAILED
                        continue
                    word, dt, tail = run_pytest(copy, env, [node])
                    o.tests[node], o.seconds[node] = word, round(dt, 1)
                    if word == KILLED:
                        o.reasons[node] = failure_line(tail)
                    print(f"[{m.id}] {node}: {word} ({dt:.0f} s)", flush=True)
                    if word == ERROR:
                        print(tail, flush=True)
            finally:
                restore(saved)
    finally:
        if args.keep:
            print(f"kept {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)
    print()
    print(table(outcomes))
    bad = [o.id for o in outcomes if not o.ok]
    n_tests = sum(len(o.tests) for o in outcomes)
    print(
        f"\n{len(outcomes)} edits, {n_tests} (edit, test) pairs; "
        + (
            "every named test fails on its edit"
            if not bad
            else f"NOT killed by every named test: {', '.join(bad)}"
        )
    )
    if args.json is not None:
        record = {
            "command": " ".join(
                [
                    "python",
                    "tests/mutants_classes.py",
                    *(argv if argv is not None else sys.argv[1:]),
                ]
            ),
            "pytest": " ".join(["python", *PYTEST, "<node>"]),
            "git": state,
            "python": sys.version.split()[0],
            "baseline": baseline,
            "entries": [asdict(o) | {"ok": o.ok} for o in outcomes],
            "all_killed": not bad,
        }
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(record, indent=2) + "\n")
    return 0 if not bad else 1


if __name__ == "__main__":
    sys.exit(main())
