"""Outputs that are never half-written, quick runs kept apart, same seed -> same bytes, progress.

Every test runs a tiny synthetic paper in a temporary repository root (not the real papers).
"""

from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from consensus_verify.cli import main
from consensus_verify.runner import (
    PAPER_LOG,
    RUN_LOG,
    OverwriteError,
    Progress,
    _clean_stale_staging,
    reproduce,
)

TOML = """
[paper]
id = "tiny"
title = "A tiny paper"
authors = "A. Author"
source = "tiny.txt"

[inputs]
x = 3.0

[[claims]]
id = "square"
where = "eq. (1)"
statement = "x squared is 9."
published = { value = 9.0, quote = "x^2 = 9" }

[[claims]]
id = "noisy"
where = "eq. (2)"
statement = "a noisy estimate of x is 3."
published = { value = 3.0, quote = "x = 3" }
"""

REPRODUCE = """
import os, time
from pathlib import Path
from consensus_verify.claims import Evidence, Tolerance

def reproduce(ledger, ctx):
    x = ctx.inputs["x"]
    ctx.progress("squaring")
    ledger.compare("square", x * x, method="python", tolerance=Tolerance(0, "abs", "exact"))
    noise = float(ctx.rng("noise").standard_normal())
    ledger.compare("noisy", x + 1e-3 * noise, method="python",
                   tolerance=Tolerance(0.01, "abs", "noise of size 1e-3"),
                   evidence=Evidence(numbers={"noise": noise}))
    (ctx.out_dir / "artefact.txt").write_text(f"{ctx.out_dir}")
    extra = os.environ.get("TINY_EXTRA_FILE")
    if extra:
        (ctx.out_dir / extra).write_text("only in this run")
    started = os.environ.get("TINY_STARTED")
    if started:  # tell the test we are midway, then hang until killed
        Path(started).write_text(str(ctx.out_dir))
        time.sleep(600)
"""


@pytest.fixture
def root(tmp_path: Path) -> Path:
    repo = tmp_path / "repo"
    paper = repo / "reproductions" / "tiny"
    paper.mkdir(parents=True)
    (paper / "published.toml").write_text(TOML, encoding="utf-8")
    (paper / "reproduce.py").write_text(REPRODUCE, encoding="utf-8")
    return repo


def _run(root: Path, out: Path | None = None, **kwargs: object) -> None:
    (run,) = reproduce(
        ["tiny"], root=root, out=out, properties=False, progress=lambda _m: None, **kwargs
    )
    assert run.error is None, run.error


def _snapshot(folder: Path) -> dict[str, bytes]:
    """Every visible file (hidden staging folders excluded) with its bytes."""
    files = (p for p in sorted(folder.rglob("*")) if p.is_file())
    return {
        str(p.relative_to(folder)): p.read_bytes()
        for p in files
        if not p.relative_to(folder).parts[0].startswith(".")
    }


# -- staging -------------------------------------------------------------------------------


def test_a_report_is_built_in_a_staging_folder_and_moved_into_place(root: Path) -> None:
    out = root / "reports"
    _run(root, out)
    written_in = Path((out / "tiny" / "artefact.txt").read_text())
    assert written_in.name == "tiny" and written_in.parent.name.startswith(".staging-")
    assert written_in.parent.parent == out and not written_in.exists()  # staging removed
    assert {"index.html", "claims.json", "provenance.json", PAPER_LOG} <= set(
        _snapshot(out / "tiny")
    )
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # nothing left behind
    page = (out / "tiny" / "index.html").read_text()
    assert 'href="log.txt"' in page  # the report links its log
    assert "Lock file" in page
    assert (out / "index.html").is_file() and (out / RUN_LOG).is_file()


def test_stale_files_of_an_earlier_run_do_not_survive(
    root: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = root / "reports"
    monkeypatch.setenv("TINY_EXTRA_FILE", "sweep-old.csv")
    _run(root, out)
    assert (out / "tiny" / "sweep-old.csv").is_file()
    monkeypatch.delenv("TINY_EXTRA_FILE")
    _run(root, out)
    assert not (out / "tiny" / "sweep-old.csv").exists()
    assert (out / "tiny" / "artefact.txt").is_file()


def test_a_killed_run_leaves_the_previous_report_intact(root: Path, tmp_path: Path) -> None:
    """Kill a run midway (SIGKILL: no clean-up code runs); the old report is untouched."""
    out = root / "reports"
    _run(root, out)
    before = _snapshot(out)
    started = tmp_path / "started"
    env = {**os.environ, "TINY_STARTED": str(started), "TINY_EXTRA_FILE": "half.csv"}
    cmd = [sys.executable, "-m", "consensus_verify", "reproduce", "tiny", "--root", str(root),
           "--out", str(out), "--no-properties", "-q"]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120
        while not started.exists():
            assert proc.poll() is None, proc.stderr.read() if proc.stderr else ""
            assert time.monotonic() < deadline, "the run never got midway"
            time.sleep(0.05)
        staged = Path(started.read_text())
        assert (staged / "half.csv").is_file()  # it really was midway, writing
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=60)
        if proc.stderr:
            proc.stderr.close()
    assert _snapshot(out) == before  # the visible report is exactly the previous one
    assert staged.exists()  # the dead run's staging folder is hidden but still there ...
    _run(root, out)  # ... until the next run removes it
    assert not staged.parent.exists()
    assert not (out / "tiny" / "half.csv").exists()


def test_an_interrupted_swap_is_undone_by_the_next_run(tmp_path: Path) -> None:
    """A run that died between moving the old report aside and moving the new one in."""
    out = tmp_path / "reports"
    old = out / ".old-tiny-99999-123"
    old.mkdir(parents=True)
    (old / "index.html").write_text("previous")
    (out / ".staging-99999-abc").mkdir()
    _clean_stale_staging(out)
    assert (out / "tiny" / "index.html").read_text() == "previous"
    assert sorted(p.name for p in out.iterdir()) == ["tiny"]


def test_index_pages_are_written_without_temporary_files(root: Path) -> None:
    out = root / "reports"
    _run(root, out)
    _run(root, out)
    names = sorted(p.name for p in out.iterdir())
    assert names == ["index.html", "performance.html", RUN_LOG, "tiny"]
    assert 'href="tiny/index.html"' in (out / "index.html").read_text()


# -- quick runs ----------------------------------------------------------------------------


def test_a_quick_run_writes_to_its_own_folder(root: Path) -> None:
    _run(root)  # full run: <root>/reports
    full = _snapshot(root / "reports")
    _run(root, quick=True)
    assert _snapshot(root / "reports") == full
    prov = json.loads((root / "reports-quick" / "tiny" / "provenance.json").read_text())
    assert prov["quick"] is True


def test_a_quick_run_refuses_to_replace_a_full_report(
    root: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = root / "reports"
    _run(root, out)
    full = _snapshot(out)
    with pytest.raises(OverwriteError, match="holds a full .* report of tiny"):
        _run(root, out, quick=True)
    assert main(["reproduce", "--root", str(root), "--out", str(out), "--quick", "-q",
                 "--no-properties"]) == 2
    assert "--overwrite" in capsys.readouterr().err
    assert _snapshot(out) == full
    _run(root, out, quick=True, overwrite=True)  # explicitly allowed
    assert json.loads((out / "tiny" / "provenance.json").read_text())["quick"] is True
    _run(root, out, quick=True)  # quick over quick: nothing full to lose
    _run(root, out)  # a full run may always replace a quick one


# -- same seed, same numbers ---------------------------------------------------------------


def test_two_runs_with_the_same_seed_give_byte_identical_claims_json(root: Path) -> None:
    _run(root, root / "a", seed=7)
    _run(root, root / "b", seed=7)
    _run(root, root / "c", seed=8)
    a, b, c = ((root / d / "tiny" / "claims.json").read_bytes() for d in "abc")
    assert a == b
    assert a != c  # the seed does reach the numbers (just past the boundary: one seed apart)


# -- progress ------------------------------------------------------------------------------


class FakeClock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def test_counter_updates_one_line_on_a_terminal() -> None:
    buf, clock = io.StringIO(), FakeClock()
    p = Progress(buf, clock=clock, tty=True)
    c = p.counter("properties", total=3)
    for outcome in ("passed", "passed", "failed"):
        clock.now += 1.0
        c.add(outcome, f"tests/t.py::test_{clock.now:.0f}")
    c.close()
    text = buf.getvalue()
    assert text.count("\n") == 1  # one finished line; the updates overwrite each other
    assert text.count("\r") >= 3
    assert text.endswith("[    3.0s] properties: 3/3 done (1 failed, 2 passed)\n")
    assert "tests/t.py::test_1: passed" in "\n".join(p.lines)  # the details go to the log


def test_a_failure_is_printed_above_the_counter_line() -> None:
    buf, clock = io.StringIO(), FakeClock()
    p = Progress(buf, clock=clock, tty=True)
    c = p.counter("properties", total=2)
    c.add("passed", "t::a")
    c.add("failed", "t::b")
    c.interrupt("property t::b: failed")
    c.close()
    screen = [line.rsplit("\x1b[2K", 1)[-1] for line in buf.getvalue().split("\n")]
    assert screen == [
        "[    0.0s] property t::b: failed",
        "[    0.0s] properties: 2/2 done (1 failed, 1 passed)",
        "",
    ]


def test_counter_prints_plain_periodic_lines_off_a_terminal() -> None:
    buf, clock = io.StringIO(), FakeClock()
    p = Progress(buf, clock=clock, tty=False, interval=10.0)
    c = p.counter("properties", total=30)
    for _ in range(30):
        clock.now += 1.0
        c.add("passed")
    c.close()
    lines = buf.getvalue().splitlines()
    assert "\r" not in buf.getvalue()
    assert lines == [
        "[   10.0s] properties: 10/30 done (10 passed)",
        "[   20.0s] properties: 20/30 done (20 passed)",
        "[   30.0s] properties: 30/30 done (30 passed)",  # the interval again ...
        "[   30.0s] properties: 30/30 done (30 passed)",  # ... and the final count
    ]


def test_counter_does_not_print_before_the_interval() -> None:
    buf, clock = io.StringIO(), FakeClock()
    c = Progress(buf, clock=clock, tty=False, interval=10.0).counter("p")
    clock.now = 9.99
    c.add("passed")
    assert buf.getvalue() == ""
    clock.now = 10.0
    c.add("passed")
    assert buf.getvalue() == "[   10.0s] p: 2 done (2 passed)\n"


def test_steps_are_printed_and_logged_and_the_paper_log_has_them(root: Path) -> None:
    buf = io.StringIO()
    reproduce(["tiny"], root=root, out=root / "r", properties=False, progress=Progress(buf))
    printed = buf.getvalue()
    assert "tiny: squaring" in printed and "tiny: reproducing 2 claim(s)" in printed
    assert all(line.startswith("[") and "s] " in line for line in printed.splitlines())
    log = (root / "r" / "tiny" / PAPER_LOG).read_text()
    assert "tiny: squaring" in log
    assert "tiny: squaring" in (root / "r" / RUN_LOG).read_text()
