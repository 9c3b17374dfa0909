"""Sessions for testing, reproducing and checking consensus_verify (``nox -l`` lists them).

CI path: ``nox -s lint typecheck tests reproduce``.  Each session installs the package into its
own virtual environment (uv when available, else virtualenv) with the Python that runs nox, so a
session tests what a user would install, not the developer's site-packages.
"""

from __future__ import annotations

import os
from pathlib import Path

import nox

nox.options.default_venv_backend = "uv|virtualenv"
nox.options.sessions = ["lint", "typecheck", "tests", "reproduce"]
nox.options.reuse_existing_virtualenvs = True

LINT_PATHS = ["src", "tests", "reproductions", "noxfile.py", "benchmarks"]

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


@nox.session
def tests(session: nox.Session) -> None:
    """The whole test suite (without benchmarks/) under the hypothesis 'ci' profile."""
    session.install("-e", ".[test]")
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
    session.install("-e", ".[test]")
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
    """Reproduce every paper and write the HTML reports to reports/ (open reports/index.html)."""
    session.install("-e", ".")
    session.run("consensus-verify", "reproduce", "--out", "reports", *session.posargs)


@nox.session
def lint(session: nox.Session) -> None:
    """ruff check over the sources, tests, reproductions, benchmarks and this file."""
    session.install("ruff>=0.5")
    paths = [p for p in LINT_PATHS if Path(p).exists()]  # benchmarks/ may not exist yet
    session.run("ruff", "check", *paths, *session.posargs)


@nox.session
def typecheck(session: nox.Session) -> None:
    """mypy over src/ (configuration in pyproject.toml)."""
    session.install("-e", ".", "mypy>=1.10")
    session.run("mypy", "src", *session.posargs)


@nox.session
def bench(session: nox.Session) -> None:
    """pytest-benchmark over benchmarks/, JSON to reports/benchmarks.json, then performance.html.

    ``nox -s bench -- --suite`` also times the suite itself (benchmarks/suite_timing.py runs
    ``nox -s tests`` and ``nox -s reproduce``: slow) into reports/benchmark-suite.json; the page
    shows that file too whenever it exists.  Other arguments go to pytest, e.g.
    ``nox -s bench -- --mc-runs 1000 --et-horizon 5`` for a smoke run.
    """
    session.install("-e", ".[test]")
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
def mutants(session: nox.Session) -> None:
    """Mutation testing (mutmut 3) of the numerical library: kill rate per module, survivors listed.

    Runs tests/mutants_run.py: each group of tests/mutants.toml (certificate, synthesis,
    uncertainty, ads, sampled, closed_loop, triggering, sim) is mutated in a snapshot under
    .cache/mutants/ against its own test files; equivalent mutants are read from
    tests/mutants_equivalent.toml.  Writes reports/mutants.json and reports/mutants.html.
    ``nox -s mutants -- --quick`` is the CI subset (the certificate module, a few minutes);
    ``-- --group ads --group sampled`` runs chosen groups (their entries are merged into the
    report); without arguments every group runs (hours on 2 cores: nightly/bench).
    """
    session.install("-e", ".[test]", "mutmut==3.10.0")
    session.run("python", "tests/mutants_run.py", *session.posargs)
