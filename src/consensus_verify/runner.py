"""Run the reproductions of papers, collect their property checks and write the reports.

A paper lives in ``reproductions/<paper>/``:

* ``published.toml`` -- the published claims, as data (layout in :mod:`consensus_verify.claims`);
* ``reproduce.py`` -- defines ``reproduce(ledger: Ledger, ctx: Context) -> None``, which
  recomputes every claim with the library and records it in the ledger.

:func:`reproduce` finds the papers under the repository root, imports each
``reproduce.py`` by path, runs it with a fresh :class:`~consensus_verify.claims.Ledger`
and a :class:`Context`, calls :meth:`~consensus_verify.claims.Ledger.finalize`
(so a published claim cannot be silently skipped), runs the property tests that
guard the paper (tests marked ``@pytest.mark.paper("<paper>")``, in-process with
:func:`pytest.main`, recording outcome, duration, statement and the number of
hypothesis examples), and writes ``<out>/<paper>/`` (HTML, ``claims.json``,
``provenance.json``) plus ``<out>/index.html`` and ``<out>/performance.html``.

>>> runs = reproduce(["fan"], root=".", out="reports", properties=False)   # doctest: +SKIP
>>> runs[0].ledger.verdict_counts()["reproduced"]                         # doctest: +SKIP
1
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import hashlib
import importlib.util
import inspect
import io
import re
import sys
import time
import tomllib
import traceback
from collections.abc import Callable, Generator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import pytest

from .claims import Ledger, PaperSpec, PropertyCheck, load_paper_spec
from .provenance import Provenance, collect

__all__ = [
    "REPRODUCTIONS_DIR",
    "Context",
    "PaperRun",
    "Progress",
    "UnknownPaperError",
    "derive_seed",
    "find_root",
    "discover_papers",
    "load_inputs",
    "load_reproduction",
    "run_properties",
    "reproduce",
]

#: Folder (relative to the repository root) that holds one sub-folder per paper.
REPRODUCTIONS_DIR = "reproductions"


class UnknownPaperError(ValueError):
    """A paper id was asked for that has no ``reproductions/<paper>/published.toml``."""

    def __init__(self, unknown: Sequence[str], known: Sequence[str]) -> None:
        self.unknown = list(unknown)
        self.known = list(known)
        super().__init__(
            f"unknown paper(s) {', '.join(map(repr, self.unknown))}; "
            f"known papers: {', '.join(self.known) or '(none)'}"
        )


class Progress:
    """Print progress lines with the elapsed time to a stream (stderr by default).

    >>> p = Progress(stream=sys.stdout, start=0.0, clock=lambda: 1.5)
    >>> p("fan: start")
    [    1.5s] fan: start
    """

    def __init__(
        self,
        stream: Any = None,
        *,
        enabled: bool = True,
        start: float | None = None,
        clock: Callable[[], float] = time.perf_counter,
    ) -> None:
        self._stream = stream
        self._clock = clock
        self.start = clock() if start is None else start
        self.enabled = enabled

    def elapsed(self) -> float:
        return self._clock() - self.start

    def __call__(self, message: str) -> None:
        if not self.enabled:
            return
        stream = self._stream if self._stream is not None else sys.stderr
        print(f"[{self.elapsed():7.1f}s] {message}", file=stream, flush=True)


def derive_seed(base_seed: int, paper: str, name: str) -> int:
    """A 32-bit seed determined by ``(base_seed, paper, name)`` alone.

    Hash-derived (SHA-256), so a reproduction's seeds do not depend on the order
    in which it asks for them, and adding a new seed name leaves the others alone.

    >>> derive_seed(0, "fan", "noise") == derive_seed(0, "fan", "noise")
    True
    >>> derive_seed(0, "fan", "noise") != derive_seed(1, "fan", "noise")
    True
    """
    digest = hashlib.sha256(f"{int(base_seed)}/{paper}/{name}".encode()).digest()
    return int.from_bytes(digest[:4], "big")


@dataclass
class Context:
    """What a reproduction gets besides its ledger.

    Attributes
    ----------
    paper:
        The paper id (the folder name under ``reproductions/``).
    root:
        The repository root (contains ``reproductions/``); use it to find data files.
    out_dir:
        The paper's report folder, ``<out>/<paper>/``; a reproduction may write
        extra artefacts (CSV, data) here.
    base_seed:
        The run's base seed (``--seed``); never use it directly, ask :meth:`seed`.
    quick:
        ``--quick``: use coarser grids, shorter horizons, fewer samples -- but
        still record every claim (a quick run is a smoke test, not a verdict).
    inputs:
        The ``[inputs]`` table of the paper's ``published.toml``: the data the paper
        gives (graphs, parameters, initial states), as plain TOML values.  Keep inputs
        there rather than in the script, next to the claims they produce.
    seeds:
        Every seed handed out so far, by name; recorded in the provenance.
    """

    paper: str
    root: Path
    out_dir: Path
    base_seed: int = 0
    quick: bool = False
    inputs: dict[str, Any] = field(default_factory=dict)
    seeds: dict[str, int] = field(default_factory=dict)
    _progress: Callable[[str], None] = field(default=lambda _msg: None, repr=False)

    def seed(self, name: str) -> int:
        """The seed for the random quantity ``name`` (deterministic; recorded in provenance)."""
        if not name.strip():
            raise ValueError("seed name must be a non-empty string")
        value = derive_seed(self.base_seed, self.paper, name)
        self.seeds[name] = value
        return value

    def rng(self, name: str) -> np.random.Generator:
        """A numpy Generator seeded with :meth:`seed` ``(name)``."""
        return np.random.default_rng(self.seed(name))

    @property
    def cache_dir(self) -> Path:
        """The paper's sweep cache, ``<root>/.cache/sweeps/<paper>/`` (git-ignored).

        Pass it as ``cache_dir`` to :func:`consensus_verify.sweep.run_sweep`: a second
        ``reproduce`` with the same seed then reads the finished points instead of recomputing
        them.  It lives outside the report folder, so writing a report never clears it.
        """
        path = self.root / ".cache" / "sweeps" / self.paper
        path.mkdir(parents=True, exist_ok=True)
        return path

    def progress(self, message: str) -> None:
        """Report a step of a long computation (printed with the elapsed time)."""
        self._progress(f"{self.paper}: {message}")


@dataclass
class PaperRun:
    """The outcome of reproducing one paper."""

    spec: PaperSpec
    ledger: Ledger
    provenance: Provenance
    error: str | None = None
    report_dir: Path | None = None

    @property
    def ok(self) -> bool:
        """True if the reproduction ran to completion and every property check passed."""
        bad = {"failed", "error"}
        return self.error is None and not any(p.outcome in bad for p in self.ledger.properties)


# -- finding papers ------------------------------------------------------------------------


def find_root(start: str | Path | None = None) -> Path:
    """The repository root: ``start`` (default: cwd) or its nearest ancestor with ``reproductions/``."""
    here = Path(start if start is not None else Path.cwd()).resolve()
    for candidate in (here, *here.parents):
        if (candidate / REPRODUCTIONS_DIR).is_dir():
            return candidate
    raise ValueError(
        f"no {REPRODUCTIONS_DIR}/ folder in {here} or its parents; "
        "run from the repository or pass --root"
    )


def discover_papers(root: str | Path) -> dict[str, PaperSpec]:
    """All papers under ``<root>/reproductions/``, by id, in sorted order.

    A folder counts as a paper if it holds a ``published.toml``; its ``[paper] id``
    must equal the folder name (so ``reproduce fan`` and the report path agree).
    """
    base = Path(root) / REPRODUCTIONS_DIR
    if not base.is_dir():
        raise ValueError(f"{base} does not exist")
    papers: dict[str, PaperSpec] = {}
    for directory in sorted(p for p in base.iterdir() if (p / "published.toml").is_file()):
        spec = load_paper_spec(directory)
        if spec.id != directory.name:
            raise ValueError(
                f"{directory / 'published.toml'}: [paper] id {spec.id!r} must equal "
                f"the folder name {directory.name!r}"
            )
        papers[spec.id] = spec
    return papers


def load_inputs(spec: PaperSpec) -> dict[str, Any]:
    """The ``[inputs]`` table of ``<paper dir>/published.toml`` (empty if there is none)."""
    path = spec.directory / "published.toml"
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    inputs = data.get("inputs", {})
    if not isinstance(inputs, dict):
        raise ValueError(f"{path}: [inputs] must be a table")
    return inputs


def import_paper_module(directory: Path, name: str, *, reload: bool = False) -> ModuleType:
    """Import ``<directory>/<name>.py`` by path under a private, stable module name.

    Paper folders under ``reproductions/`` are not packages on ``sys.path``; their
    files (``reproduce.py``, ``sweeps.py`` and any helpers a reproduction splits
    out) are imported through this function, as ``_consensus_verify_<paper>_<name>``.
    The name is stable, so sweep cache keys and pickling by reference stay valid.
    A module already imported is returned as it is unless ``reload``.
    """
    path = Path(directory) / f"{name}.py"
    if not path.is_file():
        raise ValueError(f"{path} does not exist")
    module_name = f"_consensus_verify_{Path(directory).name}_{name}"
    if not reload and module_name in sys.modules:
        return sys.modules[module_name]
    mod_spec = importlib.util.spec_from_file_location(module_name, path)
    if mod_spec is None or mod_spec.loader is None:  # pragma: no cover - importlib quirk
        raise ValueError(f"cannot import {path}")
    module = importlib.util.module_from_spec(mod_spec)
    sys.modules[module_name] = module
    try:
        mod_spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[module_name]
        raise
    return module


def load_reproduction(spec: PaperSpec) -> Callable[[Ledger, Context], None]:
    """Import ``<paper dir>/reproduce.py`` by path and return its ``reproduce`` function."""
    path = spec.directory / "reproduce.py"
    if not path.is_file():
        raise ValueError(f"{path} does not exist: every paper needs a reproduce.py")
    module = import_paper_module(spec.directory, "reproduce", reload=True)
    func = getattr(module, "reproduce", None)
    if not callable(func):
        raise ValueError(f"{path} must define reproduce(ledger, ctx)")
    params = list(inspect.signature(func).parameters)
    if len(params) != 2:
        raise ValueError(f"{path}: reproduce must take (ledger, ctx), it takes {params}")
    return func  # type: ignore[no-any-return]


# -- property checks -----------------------------------------------------------------------

_EXAMPLES_RE = re.compile(r"- (\d+) passing examples, (\d+) failing examples")
_COUNTED_PHASES = ("explicit", "reuse", "generate", "target")


def _examples_from_stats(stats: dict[str, Any]) -> int:
    """Number of examples run (passing or failing), from a hypothesis statistics dict.

    The dict is what :mod:`hypothesis.statistics` hands to its collector (and what
    ``--hypothesis-show-statistics`` prints): one ``"<phase>-phase"`` entry per
    phase with its ``"test-cases"``.  Invalid examples (rejected by ``assume`` or a
    filter) and the re-runs of the shrinking phase are not counted.
    """
    total = 0
    for phase in _COUNTED_PHASES:
        cases = stats.get(f"{phase}-phase", {}).get("test-cases", [])
        total += sum(1 for case in cases if case.get("status") in ("valid", "interesting"))
    return total


def _examples_from_text(text: str) -> int | None:
    """Fallback: parse ``item.hypothesis_statistics`` (the printed statistics)."""
    counts = []
    for block in text.split("  - during ")[1:]:
        if block.startswith("shrink") or block.startswith("explain"):
            continue
        m = _EXAMPLES_RE.search(block)
        if m:
            counts.append(int(m.group(1)) + int(m.group(2)))
    return sum(counts) if counts else None


def _first_doc_line(obj: Any) -> str:
    doc = inspect.getdoc(obj) or ""
    for line in doc.splitlines():
        if line.strip():
            return line.strip()
    return ""


class _PropertyRecorder:
    """A pytest plugin: keep tests marked ``paper(<id>)`` for the wanted ids, record outcomes."""

    def __init__(self, papers: Sequence[str], progress: Callable[[str], None]) -> None:
        self.papers = set(papers)
        self.progress = progress
        self.items: dict[str, dict[str, Any]] = {}
        self.collection_errors: list[str] = []

    def pytest_collection_modifyitems(self, session: Any, config: Any, items: list[Any]) -> None:
        keep, drop = [], []
        for item in items:
            ids = {str(a) for mark in item.iter_markers("paper") for a in mark.args}
            ids |= {str(v) for mark in item.iter_markers("paper") for v in mark.kwargs.values()}
            wanted = sorted(ids & self.papers)
            if wanted:
                keep.append(item)
                self.items[item.nodeid] = {
                    "papers": wanted,
                    "statement": _first_doc_line(getattr(item, "function", None)),
                    "outcome": "not run",
                    "duration": 0.0,
                    "examples": None,
                }
            else:
                drop.append(item)
        if drop:
            config.hook.pytest_deselected(items=drop)
        items[:] = keep
        self.progress(f"properties: {len(keep)} test(s) guard {', '.join(sorted(self.papers))}")

    def pytest_collectreport(self, report: Any) -> None:
        if report.failed:
            text = str(report.longrepr).strip().splitlines()
            self.collection_errors.append(f"{report.nodeid}: {text[-1] if text else 'error'}")

    @pytest.hookimpl(wrapper=True, trylast=True)  # innermost: sees hypothesis's collector
    def pytest_runtest_call(self, item: Any) -> Generator[None, Any, Any]:
        """Chain onto hypothesis's statistics collector to capture the raw statistics dict."""
        try:
            from hypothesis.statistics import collector as _collector
        except ImportError:  # pragma: no cover - hypothesis always installed
            return (yield)
        collector: Any = _collector  # a DynamicVariable holding hypothesis's callback
        previous = collector.value
        entry = self.items.get(item.nodeid)

        def note(stats: dict[str, Any]) -> None:
            if entry is not None:
                entry["examples"] = _examples_from_stats(stats)
            if previous is not None:
                previous(stats)

        with collector.with_value(note):
            return (yield)

    def pytest_runtest_logstart(self, nodeid: str, location: Any) -> None:
        if nodeid in self.items:
            self.progress(f"property {nodeid}: running")

    def pytest_runtest_logreport(self, report: Any) -> None:
        entry = self.items.get(report.nodeid)
        if entry is None:
            return
        entry["duration"] += float(report.duration)
        if report.when == "setup":
            if report.failed:
                entry["outcome"] = "error"
            elif report.skipped:
                entry["outcome"] = "skipped"
        elif report.when == "call":
            entry["outcome"] = "passed" if report.passed else report.outcome
            if getattr(report, "wasxfail", None) is not None:
                entry["outcome"] = "xfailed" if report.skipped else "xpassed"
        elif report.when == "teardown":
            if report.failed:
                entry["outcome"] = "error"
            self.progress(f"property {report.nodeid}: {entry['outcome']}")

    def pytest_runtest_teardown(self, item: Any) -> None:
        entry = self.items.get(item.nodeid)
        if entry is not None and entry["examples"] is None:
            text = getattr(item, "hypothesis_statistics", None)
            if isinstance(text, str):
                entry["examples"] = _examples_from_text(text)


@dataclass
class PropertyRun:
    """Property checks per paper, plus what went wrong around them."""

    checks: dict[str, list[PropertyCheck]]
    collection_errors: list[str]
    exit_code: int
    log: str


def run_properties(
    papers: Sequence[str],
    root: str | Path,
    *,
    profile: str = "ci",
    progress: Callable[[str], None] | None = None,
    extra_args: Sequence[str] = (),
) -> PropertyRun:
    """Run, in-process, the tests under ``<root>/tests`` marked ``paper(<id>)`` for ``papers``.

    Uses the hypothesis profile ``profile`` (registered in ``tests/conftest.py``).
    Returns one :class:`~consensus_verify.claims.PropertyCheck` per test and paper
    (a test guarding two papers appears under both), with the first line of the
    test's docstring as its statement and the number of hypothesis examples run
    (``None`` for a plain test).  pytest's own output is captured into ``log``.
    """
    root = Path(root).resolve()
    say = progress or (lambda _m: None)
    recorder = _PropertyRecorder(papers, say)
    args = [
        str(root / "tests"),
        f"--rootdir={root}",
        "-p",
        "no:cacheprovider",
        f"--hypothesis-profile={profile}",
        "--continue-on-collection-errors",
        "-o",
        "addopts=",
        "-q",
        *extra_args,
    ]
    config_file = root / "pyproject.toml"
    if config_file.is_file():
        args[1:1] = ["-c", str(config_file)]
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer), contextlib.chdir(root):
        exit_code = int(pytest.main(args, plugins=[recorder]))
    checks: dict[str, list[PropertyCheck]] = {p: [] for p in papers}
    for nodeid, entry in recorder.items.items():
        check = PropertyCheck(
            test=nodeid,
            statement=entry["statement"],
            outcome=entry["outcome"],
            examples=entry["examples"],
            duration=round(float(entry["duration"]), 4),
        )
        for paper in entry["papers"]:
            checks[paper].append(check)
    return PropertyRun(checks, recorder.collection_errors, exit_code, buffer.getvalue())


# -- the whole run -------------------------------------------------------------------------


def reproduce(
    papers: Sequence[str] | None = None,
    *,
    root: str | Path | None = None,
    out: str | Path | None = None,
    seed: int = 0,
    quick: bool = False,
    properties: bool = True,
    profile: str = "ci",
    progress: Callable[[str], None] | None = None,
    bench: Sequence[str | Path] = (),
) -> list[PaperRun]:
    """Reproduce ``papers`` (default: all), run their properties and write the reports.

    A reproduction that raises does not stop the others: its error is recorded in
    its :class:`PaperRun` and shown on its report page.  Raises
    :class:`UnknownPaperError` for a paper id without a ``published.toml``.
    """
    from . import report

    root_dir = find_root(root)
    out_dir = Path(out) if out is not None else root_dir / "reports"
    say = progress or Progress()
    known = discover_papers(root_dir)
    wanted = list(papers) if papers else list(known)
    unknown = [p for p in wanted if p not in known]
    if unknown:
        raise UnknownPaperError(unknown, list(known))
    out_dir.mkdir(parents=True, exist_ok=True)
    _configure_matplotlib()

    runs: list[PaperRun] = []
    for paper in wanted:
        spec = known[paper]
        started = _dt.datetime.now(_dt.UTC)
        t0 = time.perf_counter()
        paper_dir = out_dir / paper
        paper_dir.mkdir(parents=True, exist_ok=True)
        ledger = Ledger(spec)
        ctx = Context(
            paper, root_dir, paper_dir, int(seed), quick, load_inputs(spec), _progress=say
        )
        say(f"{paper}: reproducing {len(spec.claims)} claim(s){' (quick)' if quick else ''}")
        error: str | None = None
        try:
            _set_figure_salt(paper)
            load_reproduction(spec)(ledger, ctx)
            ledger.finalize()
        except Exception as exc:  # a broken reproduction must not hide the others
            error = f"{type(exc).__name__}: {exc}"
            ledger.notes.append("Traceback:\n" + traceback.format_exc(limit=8))
            say(f"{paper}: FAILED -- {error}")
        wall = time.perf_counter() - t0
        prov = collect(
            root_dir,
            base_seed=seed,
            seeds=ctx.seeds,
            wall_time=round(wall, 3),
            quick=quick,
            hypothesis_profile=profile if properties else None,
            started=started,
        )
        runs.append(PaperRun(spec, ledger, prov, error, paper_dir))
        say(f"{paper}: {_summary(ledger)} in {wall:.1f}s")

    if properties:
        say(f"properties: running tests marked paper({', '.join(wanted)}), profile {profile!r}")
        t0 = time.perf_counter()
        prun = run_properties(wanted, root_dir, profile=profile, progress=say)
        (out_dir / "properties.log").write_text(prun.log, encoding="utf-8")
        elapsed = time.perf_counter() - t0
        for run in runs:
            run.ledger.add_properties(prun.checks.get(run.spec.id, []))
            run.ledger.notes.extend(f"test collection error: {e}" for e in prun.collection_errors)
            if run.provenance.wall_time is not None:
                run.provenance.wall_time = round(run.provenance.wall_time + elapsed, 3)
        say(f"properties: done in {elapsed:.1f}s (pytest exit code {prun.exit_code})")

    for run in runs:
        report.write_paper_report(run.ledger, run.provenance, out_dir, error=run.error)
        say(f"{run.spec.id}: report written to {out_dir / run.spec.id / 'index.html'}")
    report.write_index(out_dir, known)
    report.write_performance(out_dir, [Path(b) for b in bench])
    say(f"index: {out_dir / 'index.html'}")
    return runs


def _summary(ledger: Ledger) -> str:
    counts = ledger.verdict_counts()
    return ", ".join(f"{n} {v}" for v, n in counts.items() if n) or "no claims recorded"


def _configure_matplotlib() -> None:
    """Headless backend; SVG text kept as text (small, selectable, no glyph ids to clash)."""
    import matplotlib

    matplotlib.use("Agg")
    matplotlib.rcParams["svg.fonttype"] = "none"


def _set_figure_salt(paper: str) -> None:
    """Deterministic SVG ids per paper (matplotlib salts its ids randomly otherwise)."""
    import matplotlib

    matplotlib.rcParams["svg.hashsalt"] = f"consensus-verify-{paper}"
