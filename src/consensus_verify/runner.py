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
import os
import re
import shutil
import sys
import tempfile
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
    "QUICK_SUFFIX",
    "Context",
    "Counter",
    "OverwriteError",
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


#: A ``--quick`` run writes to ``<root>/reports<QUICK_SUFFIX>`` unless ``--out`` says otherwise.
QUICK_SUFFIX = "-quick"


class OverwriteError(ValueError):
    """A ``--quick`` run would replace a full report (pass ``overwrite=True`` to allow it)."""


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
    """Progress for a terminal: one line per step with the elapsed time, a counter for many items.

    ``progress(msg)`` prints ``[elapsed] msg`` to the stream (stderr by default) and keeps it
    for the log; ``progress.detail(msg)`` only keeps it (the log file has every detail, the
    terminal only the steps).  :meth:`counter` is a single line that updates in place on a
    terminal (``\\r``) and is printed as plain lines at most every ``interval`` seconds
    otherwise (CI logs).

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
        tty: bool | None = None,
        interval: float = 20.0,
    ) -> None:
        self._stream = stream
        self._clock = clock
        self.start = clock() if start is None else start
        self.enabled = enabled
        self._tty = tty
        self.interval = interval
        self.lines: list[str] = []  # every step and detail, with its time: the log

    @property
    def stream(self) -> Any:
        return self._stream if self._stream is not None else sys.stderr

    @property
    def tty(self) -> bool:
        """True if the stream is a terminal (then the counter updates one line in place)."""
        if self._tty is not None:
            return self._tty
        isatty = getattr(self.stream, "isatty", None)
        try:
            return bool(isatty and isatty())
        except ValueError:  # a closed stream
            return False

    def elapsed(self) -> float:
        return self._clock() - self.start

    def _stamp(self, message: str) -> str:
        return f"[{self.elapsed():7.1f}s] {message}"

    def __call__(self, message: str) -> None:
        line = self._stamp(message)
        self.lines.append(line)
        if self.enabled:
            print(line, file=self.stream, flush=True)

    def detail(self, message: str) -> None:
        """Record ``message`` for the log file only."""
        self.lines.append(self._stamp(message))

    def counter(
        self, label: str, total: int | None = None, emit: Callable[[str], None] | None = None
    ) -> Counter:
        """A counter line ``label: done/total (n outcome, ...)``; see :class:`Counter`."""
        return Counter(self, label, total, emit)


class Counter:
    """Counts outcomes of many items (property checks) on one progress line.

    On a terminal the line is rewritten in place after each item; elsewhere it is printed
    when ``progress.interval`` seconds have passed since the last print.  :meth:`close`
    prints the final counts as a normal line (and records it in the log).  Step lines
    (:meth:`interrupt`, the final count) go through ``emit`` (default: the progress itself).
    """

    def __init__(
        self,
        progress: Progress,
        label: str,
        total: int | None = None,
        emit: Callable[[str], None] | None = None,
    ) -> None:
        self.progress = progress
        self.emit = emit if emit is not None else progress
        self.label = label
        self.total = total
        self.counts: dict[str, int] = {}
        self._last_print = progress.elapsed()
        self._open = False  # an in-place line is on the terminal

    @property
    def done(self) -> int:
        return sum(self.counts.values())

    def text(self) -> str:
        of = f"/{self.total}" if self.total is not None else ""
        detail = ", ".join(f"{n} {outcome}" for outcome, n in sorted(self.counts.items()))
        return f"{self.label}: {self.done}{of} done" + (f" ({detail})" if detail else "")

    def add(self, outcome: str, item: str = "") -> None:
        """Count one finished item (``item`` only goes to the log)."""
        self.counts[outcome] = self.counts.get(outcome, 0) + 1
        p = self.progress
        p.detail(f"{self.label}: {item}: {outcome}" if item else f"{self.label}: {outcome}")
        if not p.enabled:
            return
        if p.tty:
            self._draw()
        elif p.elapsed() - self._last_print >= p.interval:
            print(p._stamp(self.text()), file=p.stream, flush=True)
            self._last_print = p.elapsed()

    def interrupt(self, message: str) -> None:
        """Print a step line (e.g. a failure) above the in-place line, then redraw it."""
        p = self.progress
        reopen = self._open and p.enabled
        if reopen:
            print("\r\x1b[2K", end="", file=p.stream)
            self._open = False
        self.emit(message)
        if reopen:
            self._draw()

    def _draw(self) -> None:
        p = self.progress
        width = shutil.get_terminal_size((100, 20)).columns
        line = p._stamp(self.text())[: max(width - 1, 20)]
        print("\r\x1b[2K" + line, end="", file=p.stream, flush=True)
        self._open = True

    def close(self) -> None:
        if self._open and self.progress.enabled:
            print("\r\x1b[2K", end="", file=self.progress.stream)
            self._open = False
        self.emit(self.text())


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


#: Keys of an edge-list graph table under ``[inputs]`` (see :func:`load_inputs`).
EDGE_TABLE_KEYS = frozenset({"edges", "direction", "nodes", "base"})


def _edge_tables_to_adjacency(table: dict[str, Any], where: str) -> dict[str, Any]:
    """Replace every sub-table with an ``edges`` key by its dense adjacency (receive convention)."""
    from .graphs import adjacency_from_edges

    out: dict[str, Any] = {}
    for key, value in table.items():
        name = f"{where}.{key}"
        if isinstance(value, dict) and "edges" in value:
            extra = set(value) - EDGE_TABLE_KEYS
            if extra:
                raise ValueError(
                    f"{name}: an edge-list graph takes only {sorted(EDGE_TABLE_KEYS)}, got {sorted(extra)}"
                )
            if "direction" not in value:
                raise ValueError(
                    f"{name}: an edge list needs direction = 'receives-from' (pair (i, j): i receives "
                    "from j), 'sends-to' (i sends to j) or 'undirected'"
                )
            try:
                adj = adjacency_from_edges(
                    value["edges"], direction=value["direction"], n=value.get("nodes"),
                    base=value.get("base", 1),
                )
            except ValueError as exc:
                raise ValueError(f"{name}: {exc}") from exc
            out[key] = adj.tolist()
        elif isinstance(value, dict):
            out[key] = _edge_tables_to_adjacency(value, name)
        else:
            out[key] = value
    return out


def load_inputs(spec: PaperSpec) -> dict[str, Any]:
    """The ``[inputs]`` table of ``<paper dir>/published.toml`` (empty if there is none).

    A graph may be given as a dense adjacency (``a_ij > 0``: agent ``i`` receives from ``j``)
    or as an edge-list table, which is returned as that dense adjacency (a list of rows)::

        [inputs.graph]
        edges = [[1, 2], [2, 3, 0.5]]   # (i, j) or (i, j, weight)
        direction = "sends-to"          # or "receives-from" or "undirected"; required
        nodes = 3                       # optional (default: the largest label)
        base = 1                        # optional: labels start at 1 (default) or 0

    (:func:`consensus_verify.graphs.adjacency_from_edges`). A malformed edge list is a
    ``ValueError`` naming the table.
    """
    path = spec.directory / "published.toml"
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    inputs = data.get("inputs", {})
    if not isinstance(inputs, dict):
        raise ValueError(f"{path}: [inputs] must be a table")
    return _edge_tables_to_adjacency(inputs, f"{path}: inputs")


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


def _guard_markers(item: Any) -> dict[str, Any]:
    """What a property guards, from its markers (shown grouped on the report).

    ``@pytest.mark.guards("Fan et al., eq. (4-1)", claims=["claim-id", ...])`` names the
    equation or proof step and the claims it supports; ``@pytest.mark.exhibits_flaw("claim-id")``
    marks a test that passes because it exhibits a flaw of the paper (its claims are added).
    """
    guards_mark = item.get_closest_marker("guards")
    flaw_mark = item.get_closest_marker("exhibits_flaw")
    guards = str(guards_mark.args[0]) if guards_mark is not None and guards_mark.args else ""
    claims: list[str] = []
    if guards_mark is not None:
        claims += [str(c) for c in guards_mark.kwargs.get("claims", ())]
    if flaw_mark is not None:
        claims += [str(c) for c in flaw_mark.args if str(c) not in claims]
    return {"guards": guards, "claims": tuple(claims), "exhibits_flaw": flaw_mark is not None}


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
                    **_guard_markers(item),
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
            guards=entry["guards"],
            claims=entry["claims"],
            exhibits_flaw=entry["exhibits_flaw"],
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
    overwrite: bool = False,
) -> list[PaperRun]:
    """Reproduce ``papers`` (default: all), run their properties and write the reports.

    A reproduction that raises does not stop the others: its error is recorded in
    its :class:`PaperRun` and shown on its report page.  Raises
    :class:`UnknownPaperError` for a paper id without a ``published.toml``.

    Outputs are never half-written: every paper's report is built in a hidden staging
    folder inside ``out`` and moved into place (replacing the previous report as a whole,
    so files of an earlier run do not survive) only once it is complete, after the
    property checks; ``index.html`` and ``performance.html`` are replaced atomically.  An
    interrupted run leaves the previous reports as they were; its staging folder is removed
    by the next run.  ``out`` defaults to ``<root>/reports``, and to ``<root>/reports-quick``
    for a ``quick`` run; a quick run into a folder that holds a full report of a paper raises
    :class:`OverwriteError` unless ``overwrite``.

    ``progress`` gets one line per step; when it is a :class:`Progress`, the property checks
    are one counter line and every detail goes to the logs: ``<out>/reproduce.log`` (the
    whole run) and ``<out>/<paper>/log.txt`` (the paper's steps, its property checks and
    pytest's output).
    """
    from . import report

    root_dir = find_root(root)
    if out is not None:
        out_dir = Path(out)
    else:
        out_dir = root_dir / ("reports" + (QUICK_SUFFIX if quick else ""))
    forward = None if progress is None or isinstance(progress, Progress) else progress
    prog = progress if isinstance(progress, Progress) else Progress(enabled=progress is None)

    def say(message: str) -> None:
        prog(message)
        if forward is not None:
            forward(message)

    known = discover_papers(root_dir)
    wanted = list(papers) if papers else list(known)
    unknown = [p for p in wanted if p not in known]
    if unknown:
        raise UnknownPaperError(unknown, list(known))
    if quick and not overwrite:
        full = [p for p in wanted if _holds_full_report(out_dir / p)]
        if full:
            raise OverwriteError(
                f"{out_dir} holds a full (not --quick) report of {', '.join(full)}; a quick run "
                "would replace it: write elsewhere (--out, default reports-quick/) or pass "
                "--overwrite"
            )
    out_dir.mkdir(parents=True, exist_ok=True)
    _clean_stale_staging(out_dir)
    _configure_matplotlib()
    staging = Path(tempfile.mkdtemp(prefix=f"{_STAGING_PREFIX}{os.getpid()}-", dir=out_dir))
    try:
        runs = _run_papers(wanted, known, root_dir, staging, out_dir, seed, quick, profile,
                           properties, say)
        pytest_log = ""
        if properties:
            pytest_log = _run_all_properties(runs, wanted, root_dir, profile, prog, say)
        for run in runs:
            run.provenance.log_file = PAPER_LOG  # written beside the report, linked from it
            report.write_paper_report(run.ledger, run.provenance, staging, error=run.error)
            _write_text(staging / run.spec.id / PAPER_LOG, _paper_log(run, prog.lines, pytest_log))
            _swap_into_place(staging / run.spec.id, out_dir / run.spec.id)
            say(f"{run.spec.id}: report written to {out_dir / run.spec.id / 'index.html'}")
        _write_index_pages(report, out_dir, staging, known, bench)
        say(f"index: {out_dir / 'index.html'}")
        log_text = "\n".join(prog.lines) + "\n" + (f"\n-- pytest output --\n{pytest_log}" if pytest_log else "")
        _write_text(out_dir / RUN_LOG, log_text, staging=staging)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return runs


#: The whole run's log (every step and detail, pytest's output), in the report folder.
RUN_LOG = "reproduce.log"
#: A paper's log (its steps, its property checks, pytest's output), in the paper's folder.
PAPER_LOG = "log.txt"
_STAGING_PREFIX = ".staging-"
_OLD_PREFIX = ".old-"


def _run_papers(
    wanted: Sequence[str],
    known: dict[str, PaperSpec],
    root_dir: Path,
    staging: Path,
    out_dir: Path,
    seed: int,
    quick: bool,
    profile: str,
    properties: bool,
    say: Callable[[str], None],
) -> list[PaperRun]:
    runs: list[PaperRun] = []
    for paper in wanted:
        spec = known[paper]
        started = _dt.datetime.now(_dt.UTC)
        t0 = time.perf_counter()
        paper_dir = staging / paper  # moved to out_dir / paper once the report is complete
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
        runs.append(PaperRun(spec, ledger, prov, error, out_dir / paper))
        say(f"{paper}: {_summary(ledger)} in {wall:.1f}s")
    return runs


_GUARD_RE = re.compile(r"^properties: (\d+) test\(s\) guard ")
_PROPERTY_RE = re.compile(r"^property (.+): (\w+)$")


def _run_all_properties(
    runs: list[PaperRun],
    wanted: Sequence[str],
    root_dir: Path,
    profile: str,
    prog: Progress,
    say: Callable[[str], None],
) -> str:
    """Run the property checks of every paper at once; one counter line, details in the log."""
    say(f"properties: running tests marked paper({', '.join(wanted)}), profile {profile!r}")
    counter = prog.counter("properties", emit=say)

    def route(message: str) -> None:
        guard = _GUARD_RE.match(message)
        result = _PROPERTY_RE.match(message)
        if guard:
            counter.total = int(guard.group(1))
            say(message)
        elif result and result.group(2) == "running":
            prog.detail(message)
        elif result:
            counter.add(result.group(2), result.group(1))
            if result.group(2) in {"failed", "error"}:
                counter.interrupt(message)
        else:
            say(message)

    t0 = time.perf_counter()
    prun = run_properties(wanted, root_dir, profile=profile, progress=route)
    counter.close()
    elapsed = time.perf_counter() - t0
    for run in runs:
        run.ledger.add_properties(prun.checks.get(run.spec.id, []))
        run.ledger.notes.extend(f"test collection error: {e}" for e in prun.collection_errors)
        if run.provenance.wall_time is not None:
            run.provenance.wall_time = round(run.provenance.wall_time + elapsed, 3)
    say(f"properties: done in {elapsed:.1f}s (pytest exit code {prun.exit_code})")
    return prun.log


def _paper_log(run: PaperRun, lines: Sequence[str], pytest_log: str) -> str:
    """The paper's own log: its steps, its property checks (outcome, examples, time), pytest."""
    paper = run.spec.id
    checks = run.ledger.properties
    tests = {c.test for c in checks}

    def relevant(line: str) -> bool:
        item = _ITEM_LINE.search(line)
        if item:  # a single property check: only those guarding this paper
            return item.group(1) in tests
        return f"] {paper}: " in line or not _PAPER_LINE.search(line)

    out = [f"consensus-verify reproduce: log of {paper}", "", *filter(relevant, lines)]
    if checks:
        out += ["", f"-- property checks of {paper} --"]
        out += [
            f"{c.outcome:8} {c.test} ({c.examples if c.examples is not None else '-'} "
            f"example(s), {c.duration:.2f} s)"
            for c in checks
        ]
    if pytest_log:
        out += ["", "-- pytest output (all papers of the run) --", pytest_log.rstrip()]
    return "\n".join(out) + "\n"


# a line about one property check: "[   1.0s] property <nodeid>: running" or
# "[   1.0s] properties: <nodeid>: passed"
_ITEM_LINE = re.compile(r"^\[\s*[\d.]+s\] (?:property |properties: )(\S+::\S+): \w+$")
# a step line of some paper: "[   1.0s] fan: ..." (paper ids are folder names)
_PAPER_LINE = re.compile(r"^\[\s*[\d.]+s\] (?!properties:|property |index:)[\w.-]+: ")


def _holds_full_report(paper_dir: Path) -> bool:
    """True if ``paper_dir`` has the provenance of a complete, non-quick run."""
    import json

    try:
        data = json.loads((paper_dir / "provenance.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(data, dict) and data.get("quick") is False


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process
        return True
    return True


def _clean_stale_staging(out_dir: Path) -> None:
    """Remove staging folders of runs that died; restore a report caught mid-swap."""
    for entry in out_dir.glob(f"{_OLD_PREFIX}*"):
        # ".old-<paper>-<pid>-<token>": the previous report, renamed just before the swap
        paper = entry.name[len(_OLD_PREFIX):].rsplit("-", 2)[0]
        target = out_dir / paper
        if not target.exists():
            os.rename(entry, target)  # the run died between the two renames: put it back
        else:
            shutil.rmtree(entry, ignore_errors=True)
    for entry in out_dir.glob(f"{_STAGING_PREFIX}*"):
        pid_text = entry.name[len(_STAGING_PREFIX):].split("-", 1)[0]
        if not pid_text.isdigit() or not _pid_alive(int(pid_text)) or int(pid_text) == os.getpid():
            shutil.rmtree(entry, ignore_errors=True)


def _swap_into_place(new: Path, target: Path) -> None:
    """Replace the folder ``target`` by ``new`` (same filesystem), never leaving a mixture."""
    old: Path | None = None
    if target.is_symlink() or target.is_file():
        target.unlink()
    elif target.exists():
        old = target.with_name(f"{_OLD_PREFIX}{target.name}-{os.getpid()}-{time.time_ns()}")
        os.rename(target, old)
    os.rename(new, target)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def _write_text(path: Path, text: str, *, staging: Path | None = None) -> None:
    """Write ``path`` atomically (a temporary file in ``staging`` or beside it, then rename)."""
    folder = staging if staging is not None else path.parent
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", dir=folder)
    with os.fdopen(fd, "w", encoding="utf-8") as handle:
        handle.write(text)
    os.replace(tmp, path)


def _write_index_pages(
    report: ModuleType,
    out_dir: Path,
    staging: Path,
    known: dict[str, PaperSpec],
    bench: Sequence[str | Path],
) -> None:
    """Render index.html and performance.html in ``staging``, then rename them into place.

    The index is built from the papers' ``summary.json`` files in ``out_dir``: the staging
    folder sees them through symbolic links, so the page is complete before it replaces
    the old one.
    """
    view = staging / "_index"
    view.mkdir()
    benches = [Path(b) for b in bench] or sorted(out_dir.glob("benchmark*.json"))
    try:
        for entry in sorted(out_dir.iterdir()):
            if entry.is_dir() and not entry.name.startswith(".") and (entry / "summary.json").is_file():
                (view / entry.name).symlink_to(entry.resolve(), target_is_directory=True)
    except OSError:  # no symbolic links here: write in place (not atomic, still complete)
        report.write_index(out_dir, known)
        report.write_performance(out_dir, benches)
        return
    os.replace(report.write_index(view, known), out_dir / "index.html")
    os.replace(report.write_performance(view, benches), out_dir / "performance.html")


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
