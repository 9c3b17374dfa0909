"""The quick start, the lock and the fresh-clone check (.ci/fresh.py, dev.py, noxfile.py).

The real fresh run (every download, the whole suite) is `.ci/run` / `nox -s fresh`; these tests
check its pieces cheaply, and run the harness end to end on a tiny synthetic repository.
"""

from __future__ import annotations

import ast
import hashlib
import importlib.util
import json
import os
import subprocess
import sys
import textwrap
import tomllib
from pathlib import Path
from types import ModuleType

import pytest

from consensus_verify.provenance import LOCK_FILE, read_lock

REPO = Path(__file__).resolve().parents[1]


def _load(path: Path, name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def fresh() -> ModuleType:
    return _load(REPO / ".ci" / "fresh.py", "_ci_fresh")


@pytest.fixture(scope="module")
def dev() -> ModuleType:
    return _load(REPO / "dev.py", "_dev_py")


# -- the README's quick start --------------------------------------------------------------


def test_the_readme_quick_start_is_two_commands_and_the_command_line(fresh: ModuleType) -> None:
    commands, cli = fresh.quick_start((REPO / "README.md").read_text(encoding="utf-8"))
    assert len(commands) == 2
    assert all(c.startswith("python3 ") for c in commands)  # any Python, nothing pre-installed
    assert all("pip install" not in c for c in commands + cli)
    assert any("consensus-verify list" in c for c in cli)


def test_quick_start_parsing_rejects_a_readme_without_the_two_commands(fresh: ModuleType) -> None:
    good = "## Quick start\n\n    python3 dev.py reproduce\n    python3 dev.py tests\n\n" \
           "text\n\n```\n.venv/bin/consensus-verify list\n```\n## Next\n"
    assert fresh.quick_start(good) == (
        ["python3 dev.py reproduce", "python3 dev.py tests"],
        [".venv/bin/consensus-verify list"],
    )
    with pytest.raises(ValueError, match="no '## Quick start'"):
        fresh.quick_start("## Start\n")
    with pytest.raises(ValueError, match="two code blocks"):
        fresh.quick_start("## Quick start\n\n    python3 dev.py reproduce\n")
    three = good.replace("tests\n", "tests\n    python3 dev.py other\n")
    with pytest.raises(ValueError, match="must be two commands"):
        fresh.quick_start(three)


def test_ci_runs_the_fresh_check_without_user_overrides() -> None:
    script = (REPO / ".ci" / "run").read_text(encoding="utf-8")
    syntax = subprocess.run(["bash", "-n", str(REPO / ".ci" / "run")], capture_output=True,
                            text=True)
    assert syntax.returncode == 0, syntax.stderr
    code = "\n".join(ln for ln in script.splitlines() if not ln.lstrip().startswith("#"))
    assert ".ci/fresh.py" in code
    assert "PIP_BREAK_SYSTEM_PACKAGES" not in code and "--break-system-packages" not in code
    assert "lint typecheck" in code


# -- the clean environment -----------------------------------------------------------------


def test_clean_env_is_a_new_users(fresh: ModuleType, tmp_path: Path) -> None:
    venv = tmp_path / "venv"
    (venv / "bin").mkdir(parents=True)
    (venv / "pyvenv.cfg").write_text("home = /usr/bin\n")
    old_home = tmp_path / "developer"
    base = {
        "PATH": os.pathsep.join([str(venv / "bin"), str(old_home / ".local" / "bin"), "/usr/bin",
                                 "/bin"]),
        "HOME": str(old_home),
        "PIP_BREAK_SYSTEM_PACKAGES": "1",
        "VIRTUAL_ENV": str(venv),
        "UV_PYTHON": "3.12",
        "PYTHONPATH": "/somewhere",
        "LANG": "C.UTF-8",
    }
    env = fresh.clean_env(base, tmp_path / "home", tmp_path / "shim")
    assert env["HOME"] == str(tmp_path / "home")
    assert env["PATH"].split(os.pathsep) == [str(tmp_path / "shim"), "/usr/bin", "/bin"]
    for gone in ("PIP_BREAK_SYSTEM_PACKAGES", "VIRTUAL_ENV", "UV_PYTHON", "PYTHONPATH"):
        assert gone not in env
    assert env["LANG"] == "C.UTF-8"


# -- checking results ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("output", "code", "ok"),
    [
        ("==== 540 passed, 2 skipped in 150.12s (0:02:30) ====\n", 0, True),
        ("==== 1 failed, 539 passed in 150.12s ====\n", 1, False),
        ("==== 3 passed, 1 error in 1.00s ====\n", 1, False),
        ("==== no tests ran in 0.01s ====\n", 5, False),  # pytest's exit 5
        ("==== 2 skipped in 0.01s ====\n", 0, False),  # nothing passed
        ("nox > Session tests failed.\n", 1, False),
    ],
)
def test_the_tests_check_needs_passes_and_no_failure(
    fresh: ModuleType, output: str, code: int, ok: bool
) -> None:
    step = fresh.Step("tests", "python3 dev.py tests")
    step.output, step.code = output, code
    assert (fresh.check_tests(step) == []) is ok


def test_pytest_counts_reads_the_last_summary_line(fresh: ModuleType) -> None:
    text = "=== 1 failed in 1.0s ===\nretry\n=== 4 passed, 2 skipped, 1 xfailed in 9.5s ===\n"
    assert fresh.pytest_counts(text) == {"passed": 4, "skipped": 2, "xfailed": 1}
    assert fresh.pytest_counts("nothing") is None


# A stand-in for the project in a synthetic repository: the same outputs, made in milliseconds.
FAKE_DEV = '''
import hashlib, json, os, subprocess, sys
from pathlib import Path
root = Path(__file__).parent
cmd = sys.argv[1]
Path(root / "seen-home.txt").write_text(os.environ["HOME"] + "\\n" +
    os.environ.get("PIP_BREAK_SYSTEM_PACKAGES", "unset") + "\\n" + sys.executable)
if cmd == "reproduce":
    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True,
                            text=True).stdout.strip()
    lock = hashlib.sha256((root / "requirements.lock").read_bytes()).hexdigest()
    for paper in ("alpha", "beta"):
        d = root / "reports" / paper
        d.mkdir(parents=True, exist_ok=True)
        for name in ("index.html", "claims.json", "log.txt"):
            (d / name).write_text("{}")
        prov = {"commit": commit, "dirty": False, "lock_sha256": lock, "lock_mismatches": {},
                "quick": os.environ.get("FAKE_QUICK") == "1"}
        (d / "provenance.json").write_text(json.dumps(prov))
    (root / "reports" / "index.html").write_text("<html>")
elif cmd == "tests":
    print("=" * 5, os.environ.get("FAKE_SUMMARY", "3 passed in 0.01s"), "=" * 5)
elif cmd == "cli":
    print("alpha: A\\nbeta: B")
'''

FAKE_README = """# fake

## Quick start

    python3 dev.py reproduce
    python3 dev.py tests

The command line:

    python3 dev.py cli list

## Other
"""


@pytest.fixture
def fake_repo(tmp_path: Path) -> Path:
    repo = tmp_path / "src-repo"
    for paper in ("alpha", "beta"):
        (repo / "reproductions" / paper).mkdir(parents=True)
        (repo / "reproductions" / paper / "published.toml").write_text("[paper]\n")
    (repo / "dev.py").write_text(FAKE_DEV)
    (repo / "README.md").write_text(FAKE_README)
    (repo / "requirements.lock").write_text("x==1\n")
    (repo / ".gitignore").write_text("/reports/\nseen-home.txt\n")
    git = ["git", "-c", "user.name=t", "-c", "user.email=t@example.org"]
    subprocess.run([*git, "init", "-q"], cwd=repo, check=True)
    subprocess.run([*git, "add", "."], cwd=repo, check=True)
    subprocess.run([*git, "commit", "-q", "-m", "init"], cwd=repo, check=True)
    return repo


def test_fresh_clones_runs_the_readme_verbatim_and_checks(
    fresh: ModuleType, fake_repo: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    monkeypatch.setenv("PIP_BREAK_SYSTEM_PACKAGES", "1")  # must not reach the commands
    (fake_repo / "uncommitted.txt").write_text("not in the clone")
    work = tmp_path / "work"
    code = fresh.main(["--source", str(fake_repo), "--workdir", str(work),
                       "--python", sys.executable, "--then", "python3 dev.py cli"])
    out = capsys.readouterr().out
    assert code == 0, out
    assert "fresh: all checks passed" in out and "tests: 3 passed, 0 failed, 0 skipped" in out
    clone = work / "repo"
    home, pip_override, python = (clone / "seen-home.txt").read_text().splitlines()
    assert home == str(work / "home") and pip_override == "unset"
    assert Path(python).resolve() == Path(sys.executable).resolve()
    assert not (clone / "uncommitted.txt").exists()  # the committed HEAD only


@pytest.mark.parametrize(
    ("env", "problem"),
    [
        ({"FAKE_SUMMARY": "1 failed, 2 passed in 0.01s"}, "tests failed"),
        ({"FAKE_SUMMARY": "no tests ran in 0.01s"}, "no pytest summary line"),
        ({"FAKE_QUICK": "1"}, "is a --quick one"),
    ],
)
def test_fresh_fails_when_a_result_is_wrong(
    fresh: ModuleType, fake_repo: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str], env: dict[str, str], problem: str,
) -> None:
    # FAKE_* pass the clean environment (only PIP_/UV_/... and virtualenvs are dropped)
    for key, value in env.items():
        monkeypatch.setenv(key, value)
    code = fresh.main(["--source", str(fake_repo), "--workdir", str(tmp_path / "w"),
                       "--python", sys.executable])
    out = capsys.readouterr().out
    assert code == 1 and problem in out and "fresh: FAILED" in out


def test_fresh_reports_a_provenance_that_is_not_the_clone(fresh: ModuleType, tmp_path: Path) -> None:
    repo = tmp_path / "r"
    (repo / "reproductions" / "alpha").mkdir(parents=True)
    (repo / "reproductions" / "alpha" / "published.toml").write_text("")
    (repo / LOCK_FILE).write_text("x==1\n")
    subprocess.run(["git", "init", "-q"], cwd=repo, check=True)
    subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@e", "commit", "-q",
                    "--allow-empty", "-m", "x"], cwd=repo, check=True)
    d = repo / "reports" / "alpha"
    d.mkdir(parents=True)
    (repo / "reports" / "index.html").write_text("")
    for name in ("index.html", "claims.json", "log.txt"):
        (d / name).write_text("")
    sha = hashlib.sha256(b"x==1\n").hexdigest()
    prov = {"commit": "0" * 40, "dirty": True, "git_note": "1 untracked file(s)",
            "lock_sha256": sha, "lock_mismatches": {"numpy": "locked 1, installed 2"},
            "quick": False}
    (d / "provenance.json").write_text(json.dumps(prov))
    step = fresh.Step("reproduce", "x")
    step.code = 0
    problems = "\n".join(fresh.check_reports(repo, step))
    assert "provenance commit 0000" in problems
    assert "dirty=True" in problems and "versions differ from the lock" in problems


# -- dev.py --------------------------------------------------------------------------------


def test_dev_py_uses_the_standard_library_only() -> None:
    tree = ast.parse((REPO / "dev.py").read_text(encoding="utf-8"))
    imported = {
        alias.name.split(".")[0]
        for node in ast.walk(tree)
        if isinstance(node, ast.Import | ast.ImportFrom)
        for alias in (node.names if isinstance(node, ast.Import) else [ast.alias(node.module or "")])
    }
    assert imported and imported <= set(sys.stdlib_module_names)


def test_dev_py_reads_the_pinned_uv_with_its_hashes(dev: ModuleType) -> None:
    block = dev.lock_entries(["uv"])
    first, *hashes = block.strip().splitlines()
    assert first.startswith("uv==") and hashes
    assert all(h.strip().startswith("--hash=sha256:") for h in hashes)


def test_dev_py_refuses_an_unknown_command_before_building_anything(tmp_path: Path) -> None:
    result = subprocess.run([sys.executable, str(REPO / "dev.py"), "frobnicate"],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and "unknown command 'frobnicate'" in result.stderr
    help_ = subprocess.run([sys.executable, str(REPO / "dev.py"), "--help"],
                           capture_output=True, text=True, timeout=60)
    assert help_.returncode == 0 and "python3 dev.py reproduce" in help_.stdout


# -- the lock ------------------------------------------------------------------------------


def _requirements() -> set[str]:
    import re

    data = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
    reqs = list(data["project"]["dependencies"])
    for extra in data["project"].get("optional-dependencies", {}).values():
        reqs += extra
    return {re.sub(r"[-_.]+", "-", re.split(r"[\s\[<>=!~;]", r, maxsplit=1)[0]).lower()
            for r in reqs}


@pytest.mark.parametrize("python", ["3.11", "3.12", "3.13"])
def test_the_lock_pins_every_dependency_for_each_supported_python(python: str) -> None:
    """Every requirement of pyproject.toml has a pin that applies on Python 3.11-3.13 (Linux)."""
    from packaging.markers import Marker

    env = {"python_version": python, "python_full_version": f"{python}.0",
           "sys_platform": "linux", "platform_system": "Linux",
           "implementation_name": "cpython", "platform_python_implementation": "CPython"}
    applicable = {
        slot.split("#")[0]
        for slot, (_version, marker) in read_lock(REPO / LOCK_FILE).items()
        if not marker or Marker(marker).evaluate(env)
    }
    missing = _requirements() - applicable
    assert not missing, f"{LOCK_FILE} lacks {missing}: run `python3 dev.py lock`"


def test_every_lock_entry_has_hashes() -> None:
    text = (REPO / LOCK_FILE).read_text(encoding="utf-8")
    blocks = [b for b in text.split("\n") if b and not b[0].isspace() and not b.startswith("#")]
    assert blocks and all(b.endswith("\\") for b in blocks)  # each pin continues with --hash


def test_every_installing_nox_session_installs_from_the_lock() -> None:
    tree = ast.parse((REPO / "noxfile.py").read_text(encoding="utf-8"))
    sessions = [
        f for f in tree.body
        if isinstance(f, ast.FunctionDef)
        and any("session" in ast.unparse(d) for d in f.decorator_list)
    ]
    assert {f.name for f in sessions} >= {"tests", "reproduce", "lint", "typecheck", "fresh"}
    for func in sessions:
        source = ast.unparse(func)
        installs = "session.install" in source or "install_locked" in source
        if func.name == "latest":  # the drift check: deliberately the newest versions
            assert "--upgrade" in source
        elif installs:
            assert "install_locked(session" in source, f"{func.name} does not use the lock"


def test_noxfile_never_lets_uv_download_a_python() -> None:
    text = textwrap.dedent((REPO / "noxfile.py").read_text(encoding="utf-8"))
    assert 'os.environ.setdefault("UV_PYTHON_DOWNLOADS", "never")' in text
    assert 'env["UV_PYTHON_DOWNLOADS"] = "never"' in (REPO / "dev.py").read_text()


def _record_runs(dev: ModuleType, monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> list[list[str]]:
    calls: list[list[str]] = []

    def fake_run(cmd: list[str], check: bool = True, **_kw: object) -> int:
        calls.append([str(c) for c in cmd])
        return 0

    monkeypatch.setattr(dev, "VENV", str(tmp_path / ".venv"))
    monkeypatch.setattr(dev, "BIN", str(tmp_path / ".venv" / "bin"))
    monkeypatch.setattr(dev, "run", fake_run)
    return calls


def test_dev_py_without_ensurepip_uses_the_interpreters_own_pip(
    dev: ModuleType, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """Debian without python3-venv: `venv --without-pip`, then `pip --python` (no PEP 668 clash)."""
    calls = _record_runs(dev, monkeypatch, tmp_path)
    monkeypatch.setattr(dev, "has_module", lambda _py, _mod: False)
    monkeypatch.setattr(dev, "outer_pip_can_target", lambda: True)
    dev.create_venv()
    assert calls[0][1:] == ["-m", "venv", "--without-pip", str(tmp_path / ".venv")]
    assert calls[1][1:5] == ["-m", "pip", "--python", str(tmp_path / ".venv" / "bin" / "python")]
    assert "--require-hashes" in calls[1] and "--break-system-packages" not in calls[1]


def test_dev_py_with_ensurepip_uses_plain_venv(
    dev: ModuleType, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    calls = _record_runs(dev, monkeypatch, tmp_path)
    monkeypatch.setattr(dev, "has_module", lambda _py, _mod: True)
    dev.create_venv()
    assert calls[0][1:] == ["-m", "venv", str(tmp_path / ".venv")]
    assert calls[1][0] == str(tmp_path / ".venv" / "bin" / "python")


def test_dev_py_without_venv_pip_or_uv_says_what_to_install(
    dev: ModuleType, monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    calls = _record_runs(dev, monkeypatch, tmp_path)
    monkeypatch.setattr(dev, "has_module", lambda _py, _mod: False)
    monkeypatch.setattr(dev, "outer_pip_can_target", lambda: False)
    monkeypatch.setattr(dev.shutil, "which", lambda _name: None)
    with pytest.raises(SystemExit) as exc:
        dev.create_venv()
    assert exc.value.code == 2 and calls == []
    assert "apt install python3-venv" in capsys.readouterr().err
