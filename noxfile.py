"""Sessions for testing, reproducing and checking consensus_verify (``nox -l`` lists them).

The quick start (``python3 dev.py reproduce`` / ``python3 dev.py tests``) runs these sessions
from the tools environment ``.venv`` that ``dev.py`` builds; ``.venv/bin/nox -s NAME`` runs one
directly.  CI path: ``nox -s lint typecheck tests reproduce``.

Pinned environments: every session builds its own virtual environment (uv, else virtualenv)
with the Python that runs nox and installs exactly the versions of ``requirements.lock``
(hash-checked; one lock for Python 3.11-3.13 on every platform), then the package itself
(editable, without dependencies).  The provenance of a report records the lock's SHA-256 and
any installed version that differs from it.

Drift: ``nox -s latest`` runs the test suite against the newest versions that
``pyproject.toml`` admits and lists where they differ from the lock; with
``CONSENSUS_VERIFY_UNLOCKED=1`` every session installs the newest versions instead of the
lock (``CONSENSUS_VERIFY_UNLOCKED=1 nox -s reproduce``: the reports then name the differences).
``nox -s lock`` regenerates the lock from ``pyproject.toml``.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import nox

nox.options.default_venv_backend = "uv|virtualenv"
nox.options.sessions = ["lint", "typecheck", "tests", "reproduce"]
nox.options.reuse_existing_virtualenvs = True

LINT_PATHS = ["src", "tests", "reproductions", "examples", "noxfile.py", "benchmarks", "dev.py", ".ci"]
LOCK = "requirements.lock"
#: The extras the lock covers (`nox -s lock` resolves pyproject.toml with all of them).
LOCK_EXTRAS = ("test", "dev", "dask")
UNLOCKED = os.environ.get("CONSENSUS_VERIFY_UNLOCKED", "").strip() not in ("", "0")

# The suite does many small dense linear-algebra operations (5x5 expm, 20x20 eigh); on a
# 2-core machine a multi-threaded BLAS makes them ~3x slower (thread start-up per call, and
# oversubscription with pytest/joblib workers).  One BLAS thread per process.
SINGLE_THREAD_BLAS = {
    "OPENBLAS_NUM_THREADS": "1",
    "OMP_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "MPLBACKEND": "Agg",
}
for _name, _value in SINGLE_THREAD_BLAS.items():
    os.environ.setdefault(_name, _value)  # inherited by every session's commands
# uv uses the interpreter that runs nox; it must never download a Python build of its own.
os.environ.setdefault("UV_PYTHON_DOWNLOADS", "never")


def _uses_uv(session: nox.Session) -> bool:
    return getattr(session.virtualenv, "venv_backend", "") == "uv"


def _uv() -> str:
    try:
        from nox.virtualenv import find_uv

        return find_uv()[1]
    except ImportError:  # an old nox: uv on PATH
        return "uv"


def install_locked(session: nox.Session, *, package: bool = True, only: tuple[str, ...] = ()) -> None:
    """Install the versions of ``requirements.lock`` (or only the pins named in ``only``).

    With ``package``, the project itself follows, editable and without dependencies (they
    are all in the lock).  With ``CONSENSUS_VERIFY_UNLOCKED=1``: the newest versions instead.
    """
    if UNLOCKED:
        target = [f"-e.[{','.join(LOCK_EXTRAS)}]"] if package else list(only)
        session.install("--upgrade", *target)
        return
    lock = LOCK
    if only:
        lock = _lock_subset(session, only)
    if _uses_uv(session):
        python = str(Path(session.bin) / ("python.exe" if sys.platform == "win32" else "python"))
        # sync: exactly the lock (a reused environment loses whatever else it had)
        session.run_install(
            _uv(), "pip", "sync", "--require-hashes", "--python", python, lock, external=True
        )
    else:
        session.install("--require-hashes", "-r", lock)
    if package:
        session.install("--no-deps", "-e", ".")


def _lock_subset(session: nox.Session, names: tuple[str, ...]) -> str:
    """A requirements file with the lock's entries (pins and hashes) for ``names`` only."""
    wanted = {n.lower() for n in names}
    keep, out = False, []
    for line in Path(LOCK).read_text(encoding="utf-8").splitlines():
        if line and not line[0].isspace() and not line.startswith("#"):
            keep = line.split("==", 1)[0].strip().lower() in wanted
        if keep and not line.lstrip().startswith("#"):
            out.append(line)
    missing = wanted - {ln.split("==", 1)[0].strip().lower() for ln in out if "==" in ln}
    if missing:
        session.error(f"{LOCK} has no pin for {', '.join(sorted(missing))}: run `nox -s lock`")
    path = Path(session.create_tmp()) / f"lock-{'-'.join(sorted(wanted))}.txt"
    path.write_text("\n".join(out) + "\n", encoding="utf-8")
    return str(path)


@nox.session
def tests(session: nox.Session) -> None:
    """The whole test suite (without benchmarks/) under the hypothesis 'ci' profile."""
    install_locked(session)
    session.run(
        "pytest",
        "--hypothesis-profile=ci",
        "--ignore=benchmarks",
        "--durations=15",
        *session.posargs,
    )


@nox.session
def properties(session: nox.Session) -> None:
    """Only the property tests (-m properties), 10x the examples (hypothesis 'thorough' profile)."""
    install_locked(session)
    session.run(
        "pytest",
        "-m",
        "properties",
        "--hypothesis-profile=thorough",
        "--ignore=benchmarks",
        *session.posargs,
    )


@nox.session
def reproduce(session: nox.Session) -> None:
    """Reproduce every paper: reports/ (open reports/index.html); with --quick: reports-quick/."""
    install_locked(session)
    session.run("consensus-verify", "reproduce", *session.posargs)


@nox.session
def lint(session: nox.Session) -> None:
    """ruff check over the sources, tests, reproductions, benchmarks and the tooling scripts."""
    install_locked(session, package=False, only=("ruff",))
    paths = [p for p in LINT_PATHS if Path(p).exists()]  # benchmarks/ may not exist yet
    session.run("ruff", "check", *paths, *session.posargs)


@nox.session
def typecheck(session: nox.Session) -> None:
    """mypy over src/ (configuration in pyproject.toml)."""
    install_locked(session)
    session.run("mypy", "src", *session.posargs)


@nox.session
def bench(session: nox.Session) -> None:
    """pytest-benchmark over benchmarks/, JSON to reports/benchmarks.json, then performance.html.

    ``nox -s bench -- --suite`` also times the suite itself (benchmarks/suite_timing.py runs
    ``nox -s tests`` and ``nox -s reproduce``: slow) into reports/benchmark-suite.json; the page
    shows that file too whenever it exists.  Other arguments go to pytest, e.g.
    ``nox -s bench -- --mc-runs 1000 --et-horizon 5`` for a smoke run.
    """
    install_locked(session)
    Path("reports").mkdir(exist_ok=True)
    result = Path("reports/benchmarks.json")
    suite_json = Path("reports/benchmark-suite.json")
    result.unlink(missing_ok=True)
    args = [a for a in session.posargs if a != "--suite"]
    # exit code 5 = no benchmark collected yet: the page then says "no benchmark run yet"
    session.run("pytest", "benchmarks", f"--benchmark-json={result}", *args, success_codes=[0, 5])
    if "--suite" in session.posargs:
        # exit code 1: a session failed; its time is still recorded (with the exit code)
        session.run(
            "python", "benchmarks/suite_timing.py", "--out", str(suite_json), success_codes=[0, 1]
        )
    bench_args = [a for f in (result, suite_json) if f.is_file() for a in ("--bench", str(f))]
    session.run("consensus-verify", "performance", *bench_args, "--out", "reports")


@nox.session
def latest(session: nox.Session) -> None:
    """Drift check: the test suite against the newest versions pyproject.toml admits.

    Installs ``-e .[test,dev,dask]`` with ``--upgrade`` (no lock), prints every installed
    version that differs from ``requirements.lock``, then runs the tests (arguments go to
    pytest).  A failure here and a pass of ``nox -s tests`` means a new release changed
    something: update the code or pin below it, then ``nox -s lock``.
    """
    session.install("--upgrade", f"-e.[{','.join(LOCK_EXTRAS)}]")
    session.run(
        "python",
        "-c",
        "from consensus_verify.provenance import lock_state\n"
        "s = lock_state('.')\n"
        "print(f'{len(s.mismatches)} of {s.pins} locked versions differ from the newest:')\n"
        "[print(f'  {k}: {v}') for k, v in s.mismatches.items()]",
    )
    session.run("pytest", "--hypothesis-profile=ci", "--ignore=benchmarks", *session.posargs)


@nox.session(venv_backend="none")
def lock(session: nox.Session) -> None:
    """Regenerate requirements.lock from pyproject.toml (uv pip compile, universal, hashed).

    Run it after changing a dependency; ``-- --upgrade`` moves every pin to the newest version.
    """
    extras = [a for e in LOCK_EXTRAS for a in ("--extra", e)]
    session.run(
        _uv(), "pip", "compile", "pyproject.toml", *extras,
        "--universal", "--python-version", "3.11", "--generate-hashes",
        "-o", LOCK, *session.posargs,
        external=True,
    )


@nox.session(venv_backend="none")
def fresh(session: nox.Session) -> None:
    """Clone the committed HEAD into an empty folder and run the README's quick start there.

    ``.ci/fresh.py``: a fresh HOME, nothing installed but Python, the two commands as the
    README prints them, then their results are checked (every report, the tests' summary,
    the command line).  Slow (the whole suite twice over, with every download): arguments go
    to the script, e.g. ``nox -s fresh -- --python /usr/bin/python3 --keep /tmp/fresh``.
    """
    session.run(sys.executable, ".ci/fresh.py", *session.posargs, external=True)


@nox.session
def mutants(session: nox.Session) -> None:
    """Mutation testing (mutmut 3) of the numerical library: kill rate per module, survivors listed.

    Runs tests/mutants_run.py: each group of tests/mutants.toml (certificate, sampled_hinf,
    observer_consensus, uncertainty, ads, sampled, closed_loop, triggering, sim) is mutated in
    a snapshot under .cache/mutants/ against its own test files; equivalent mutants are read
    from tests/mutants_equivalent.toml.  Writes reports/mutants.json and reports/mutants.html.
    ``nox -s mutants -- --quick --fail-under`` is the CI guard (the certificate module, a few
    minutes; fails if a mutant survives that tests/mutants.toml's ``fail_under`` does not
    allow); ``-- --group ads --group sampled`` runs chosen groups (merged into the report);
    ``-- --sample 100 --seed 1`` a seeded sample of each group (an estimate with its 95 %
    interval); ``-- --record`` saves the result as tests/mutants_record.json (the committed
    measurement the performance page shows); without arguments every group runs whole
    (hours on 2 cores: the nightly run).
    """
    install_locked(session)
    session.install("mutmut==3.10.0")  # not in the lock: only this session needs it
    session.run("python", "tests/mutants_run.py", *session.posargs)


@nox.session(venv_backend="none")
def nightly(session: nox.Session) -> None:
    """The long checks CI leaves out: thorough properties, benchmarks, every mutant.

    Queues ``properties`` (10x the examples), ``bench`` (speed targets), ``holes`` (issue 9's
    classes of test holes, each edit killed by its named tests) and ``mutants``
    (every group whole, hours on 2 cores; ``tests/mutants_record.json`` is then refreshed
    with ``--record``: commit it).  Arguments after ``--`` go to the mutants run.
    """
    session.notify("properties")
    session.notify("bench")
    session.notify("holes")
    session.notify("mutants", ["--record", "--jobs", str(os.cpu_count() or 1), *session.posargs])


@nox.session
def holes(session: nox.Session) -> None:
    """Issue 9's classes of test holes, each as a realistic edit the named tests must kill.

    Runs tests/mutants_classes.py (tests/mutants_classes.toml: class, edit, killing tests):
    each edit is applied in a temporary copy, never the working tree; ~10 min on 2 cores.
    ``-- --only 5b`` runs one entry.
    """
    install_locked(session)
    session.run("python", "tests/mutants_classes.py", *session.posargs)
