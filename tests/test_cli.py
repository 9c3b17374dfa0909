"""Tests for the command line (consensus_verify.cli) and the runner behind it (consensus_verify.runner)."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from consensus_verify.cli import main
from consensus_verify.runner import (
    Context,
    Progress,
    UnknownPaperError,
    derive_seed,
    discover_papers,
    find_root,
    reproduce,
)

REPO = Path(__file__).resolve().parents[1]


def read_claims(path: Path) -> list[dict]:
    """The claim records of a claims.json (a list, or ``{"claims": [...], ...}``)."""
    data = json.loads(path.read_text())
    return data["claims"] if isinstance(data, dict) else data

DEMO_TOML = """
[paper]
id = "demo"
title = "A demo paper"
authors = "A. Author"
source = "demo.txt"

[inputs]
x = 2.0

[[claims]]
id = "square"
where = "eq. (1)"
statement = "x squared is 4."
published = { value = 4.0, units = "m^2", quote = "x^2 = 4" }

[[claims]]
id = "cube"
where = "eq. (2)"
statement = "x cubed is 9."
published = { value = 9.0, quote = "x^3 = 9" }
"""

DEMO_REPRODUCE = """
from consensus_verify.claims import Evidence, Tolerance

def reproduce(ledger, ctx):
    x = ctx.inputs["x"]
    ctx.progress("squaring")
    ledger.compare("square", x * x, method="python", tolerance=Tolerance(0, "abs", "exact"))
    noise = ctx.rng("noise").standard_normal()
    ledger.compare("cube", x**3, method="python", tolerance=Tolerance(0, "abs", "exact"),
                   explanation="8 is not 9", evidence=Evidence(numbers={"noise": noise}))
    (ctx.out_dir / "quick.txt").write_text(str(ctx.quick))
"""

DEMO_TESTS = '''
import pytest
from hypothesis import given, strategies as st

@pytest.mark.properties
@pytest.mark.paper("demo")
@given(st.integers())
def test_square_is_nonnegative(n):
    """Squares are non-negative.

    More text that is not shown.
    """
    assert n * n >= 0

@pytest.mark.paper("demo")
def test_plain():
    """A plain check without hypothesis."""

@pytest.mark.paper("demo")
def test_fails():
    """A check that fails."""
    assert False

@pytest.mark.paper("other")
def test_other_paper():
    """Guards another paper."""

def test_unmarked():
    pass
'''

DEMO_CONFTEST = """
from hypothesis import settings
settings.register_profile("ci", max_examples=37, database=None)
"""


@pytest.fixture
def demo_root(tmp_path: Path) -> Path:
    root = tmp_path / "repo"
    paper = root / "reproductions" / "demo"
    paper.mkdir(parents=True)
    (paper / "published.toml").write_text(DEMO_TOML, encoding="utf-8")
    (paper / "reproduce.py").write_text(DEMO_REPRODUCE, encoding="utf-8")
    return root


# -- list ----------------------------------------------------------------------------------


def test_list_shows_the_repository_papers_and_claims(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["list", "--root", str(REPO)]) == 0
    out = capsys.readouterr().out
    assert "fan: Consensus in multi-agent system" in out
    assert "reduced-laplacian-eigenvalues" in out
    assert "arsal2024:" in out and "general-algebraic-connectivity" in out
    assert "[published: 0.7939]" in out


def test_list_of_a_synthetic_root(demo_root: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["list", "--root", str(demo_root)]) == 0
    out = capsys.readouterr().out
    assert "demo: A demo paper (A. Author)" in out
    assert "  square (eq. (1)): x squared is 4. [published: 4.0 m^2]" in out


# -- reproduce -----------------------------------------------------------------------------


def test_reproduce_the_papers_quick_without_properties(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "reports"
    code = main(["reproduce", "--root", str(REPO), "--out", str(out), "--quick", "--no-properties"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    for paper in discover_papers(REPO):
        assert (out / paper / "index.html").is_file()
        claims = read_claims(out / paper / "claims.json")
        assert {c["id"] for c in claims} == {c.id for c in discover_papers(REPO)[paper].claims}
        prov = json.loads((out / paper / "provenance.json").read_text())
        assert prov["quick"] is True and prov["hypothesis_profile"] is None
    assert (out / "index.html").is_file() and (out / "performance.html").is_file()
    assert "fan: reproducing" in captured.err and "s] " in captured.err  # progress with time
    fan = {c["id"]: c for c in read_claims(out / "fan" / "claims.json")}
    assert fan["reduced-laplacian-eigenvalues"]["verdict"] == "reproduced"
    html = (out / "fan" / "index.html").read_text()
    images = re.findall(r'<img src="(figures/[^"]+\.svg)"', html)
    assert "<svg" in html or images  # figures inline or as files beside the page
    assert all((out / "fan" / src).is_file() for src in images)


def test_unknown_paper_exits_2_and_lists_known(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code = main(["reproduce", "nosuchpaper", "--root", str(REPO), "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2
    assert "unknown paper(s) 'nosuchpaper'" in err
    # the known papers, whatever they are (a new paper must not break this test)
    assert f"known papers: {', '.join(discover_papers(REPO))}" in err
    assert "fan" in discover_papers(REPO)
    assert not (tmp_path / "index.html").exists()


def test_bad_root_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["list", "--root", str(tmp_path)]) == 2
    assert "no reproductions/ folder" in capsys.readouterr().err


def test_missing_command_is_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main([])
    assert exc.value.code == 2


def test_python_dash_m_runs_the_cli() -> None:
    result = subprocess.run(
        [sys.executable, "-m", "consensus_verify", "list", "--root", str(REPO)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    assert "fan:" in result.stdout


def test_demo_reproduction_records_seeds_inputs_and_deviation(
    demo_root: Path, tmp_path: Path
) -> None:
    messages: list[str] = []
    runs = reproduce(
        ["demo"],
        root=demo_root,
        out=tmp_path / "out",
        seed=5,
        properties=False,
        progress=messages.append,
        quick=True,
    )
    (run,) = runs
    assert run.ok and run.error is None
    assert run.ledger.verdict_counts()["deviates"] == 1
    assert run.provenance.seeds == {"noise": derive_seed(5, "demo", "noise")}
    assert (tmp_path / "out" / "demo" / "quick.txt").read_text() == "True"
    assert "demo: squaring" in messages
    claims = read_claims(tmp_path / "out" / "demo" / "claims.json")
    assert claims[1]["evidence"]["numbers"]["noise"] == pytest.approx(
        np.random.default_rng(derive_seed(5, "demo", "noise")).standard_normal()
    )


def test_broken_reproduction_is_reported_not_hidden(
    demo_root: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    script = demo_root / "reproductions" / "demo" / "reproduce.py"
    # records only one of the two claims: finalize() must refuse
    script.write_text(
        "from consensus_verify.claims import Tolerance\n"
        "def reproduce(ledger, ctx):\n"
        "    ledger.compare('square', 4.0, method='m', tolerance=Tolerance(0, 'abs', 'exact'))\n",
        encoding="utf-8",
    )
    code = main(
        [
            "reproduce",
            "--root",
            str(demo_root),
            "--out",
            str(tmp_path / "o"),
            "-q",
            "--no-properties",
        ]
    )
    assert code == 1
    html = (tmp_path / "o" / "demo" / "index.html").read_text()
    assert "did not record [&#39;cube&#39;]" in html and "not recorded" in html
    assert "failed" in (tmp_path / "o" / "index.html").read_text()


def test_reproduce_without_reproduce_function_fails_clearly(
    demo_root: Path, tmp_path: Path
) -> None:
    (demo_root / "reproductions" / "demo" / "reproduce.py").write_text("x = 1\n")
    (run,) = reproduce(root=demo_root, out=tmp_path, properties=False, progress=lambda m: None)
    assert run.error is not None and "must define reproduce(ledger, ctx)" in run.error


def test_folder_name_must_match_paper_id(demo_root: Path) -> None:
    other = demo_root / "reproductions" / "renamed"
    (demo_root / "reproductions" / "demo").rename(other)
    with pytest.raises(ValueError, match="must equal the folder name 'renamed'"):
        discover_papers(demo_root)


def test_unknown_paper_error_names_known_papers(demo_root: Path, tmp_path: Path) -> None:
    with pytest.raises(UnknownPaperError, match="known papers: demo"):
        reproduce(["fan"], root=demo_root, out=tmp_path, properties=False)


def test_find_root_walks_up(demo_root: Path) -> None:
    deep = demo_root / "reproductions" / "demo"
    assert find_root(deep) == demo_root.resolve()


# -- context -------------------------------------------------------------------------------


def test_context_seeds_are_deterministic_named_and_recorded(tmp_path: Path) -> None:
    a = Context("p", tmp_path, tmp_path, base_seed=1)
    b = Context("p", tmp_path, tmp_path, base_seed=1)
    assert a.seed("x") == b.seed("x") != a.seed("y")
    assert a.seed("x") != Context("q", tmp_path, tmp_path, base_seed=1).seed("x")
    assert a.seed("x") != Context("p", tmp_path, tmp_path, base_seed=2).seed("x")
    assert set(a.seeds) == {"x", "y"}
    assert a.rng("x").integers(1 << 30) == b.rng("x").integers(1 << 30)
    with pytest.raises(ValueError, match="non-empty"):
        a.seed(" ")


def test_progress_prints_elapsed_time() -> None:
    import io

    buf = io.StringIO()
    t = iter([10.0, 12.25])
    p = Progress(buf, clock=lambda: next(t))
    p("step one")
    assert buf.getvalue() == "[    2.2s] step one\n"
    Progress(buf, enabled=False)("silent")
    assert "silent" not in buf.getvalue()


# -- property checks -----------------------------------------------------------------------


def test_properties_are_selected_by_paper_and_counted(demo_root: Path, tmp_path: Path) -> None:
    """Run in a subprocess: a nested in-process pytest would share this session's plugins."""
    tests = demo_root / "tests"
    tests.mkdir()
    (tests / "conftest.py").write_text(DEMO_CONFTEST, encoding="utf-8")
    (tests / "test_demo.py").write_text(DEMO_TESTS, encoding="utf-8")
    (demo_root / "pyproject.toml").write_text(
        textwrap.dedent(
            """
            [tool.pytest.ini_options]
            markers = ["properties: p", "paper(id): guards a paper"]
            """
        ),
        encoding="utf-8",
    )
    out = tmp_path / "out"
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "consensus_verify",
            "reproduce",
            "--root",
            str(demo_root),
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 1, result.stderr  # test_fails fails -> exit code 1
    props = {
        p["test"].split("::")[1]: p
        for p in json.loads((out / "demo" / "properties.json").read_text())
    }
    assert set(props) == {"test_square_is_nonnegative", "test_plain", "test_fails"}
    assert props["test_square_is_nonnegative"]["examples"] == 37  # the 'ci' profile of conftest
    assert props["test_square_is_nonnegative"]["statement"] == "Squares are non-negative."
    assert props["test_square_is_nonnegative"]["outcome"] == "passed"
    assert props["test_plain"]["examples"] is None
    assert props["test_fails"]["outcome"] == "failed"
    html = (out / "demo" / "index.html").read_text()
    assert "Squares are non-negative." in html and ">37<" in html
    assert "property tests/test_demo.py::test_fails: failed" in result.stderr  # failures shown
    assert "test_plain: running" not in result.stderr  # the rest is in the log
    log = (out / "demo" / "log.txt").read_text()
    assert "property tests/test_demo.py::test_plain: running" in log
    assert "passed   tests/test_demo.py::test_square_is_nonnegative (37 example(s)" in log
    assert "test_other_paper" not in log.split("-- pytest output")[0]
    assert "properties: 3/3 done (1 failed, 2 passed)" in result.stderr
    assert (out / "reproduce.log").read_text().strip()


STATS_TEXT = """tests/test_demo.py::test_square_nonneg:

  - during reuse phase (0.00 seconds):
    - Typical runtimes: ~ 1ms, of which < 1ms in data generation
    - 3 passing examples, 0 failing examples, 0 invalid examples

  - during generate phase (0.26 seconds):
    - Typical runtimes: ~ 0-8 ms, of which < 1ms in data generation
    - 47 passing examples, 1 failing examples, 2 invalid examples

  - during shrink phase (0.10 seconds):
    - Typical runtimes: ~ 0-8 ms, of which < 1ms in data generation
    - 9 passing examples, 4 failing examples, 0 invalid examples
    - Tried 13 shrinks of which 4 were successful

  - Stopped because settings.max_examples=50
"""


def test_example_count_from_printed_statistics() -> None:
    """The fallback parser counts passing and failing examples of all phases but shrinking."""
    from consensus_verify.runner import _examples_from_text

    assert _examples_from_text(STATS_TEXT) == 51
    assert _examples_from_text("no statistics here") is None


def test_example_count_from_statistics_dict() -> None:
    from consensus_verify.runner import _examples_from_stats

    stats = {
        "reuse-phase": {"test-cases": [{"status": "valid"}]},
        "generate-phase": {
            "test-cases": [{"status": "valid"}] * 4
            + [{"status": "interesting"}, {"status": "invalid"}, {"status": "overrun"}]
        },
        "shrink-phase": {"test-cases": [{"status": "valid"}] * 7},
    }
    assert _examples_from_stats(stats) == 6
