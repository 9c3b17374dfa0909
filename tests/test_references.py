"""Every reference in code, tests, reproductions, README and reports points into the repository.

A reader of this repository (or of a report archived from it) must be able to follow every
reference: to a file in the repository, or to the paper's own numbering ("Fan et al.,
eq. (17)").  This test fails on

* references to notes kept outside the repository: "notes" followed by an item number
  such as E1, the shared notes folder, or a Markdown file name that is not in the repository;
* absolute paths of a particular machine (under /work, /home, /root, /tmp, /Users, /mnt);
* a ``.txt`` file name that is not in the repository (a source text that was never
  committed), and a ``[paper] source`` of a ``published.toml`` naming such a file.

Tests are exempt from the ``.txt`` rule only: they write fictitious sources of synthetic
papers into temporary folders.  The generated reports are checked on the synthetic report
of ``tests/test_report.py`` here and on the papers' reports in the browser test.
"""

from __future__ import annotations

import re
import tomllib
from collections.abc import Iterable
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

#: What is scanned (relative to the repository), and the file types read.
SCANNED = ("src", "tests", "reproductions", "README.md", "reports/README.md")
SUFFIXES = {".py", ".j2", ".toml", ".md", ".html", ".txt", ".json", ".cfg", ".ini", ""}
SKIPPED_PARTS = {"__pycache__", ".egg-info", ".hypothesis", ".mypy_cache", ".ruff_cache"}

#: File names the project itself defines as outputs or conventions (they exist once generated).
DEFINED_NAMES = {"log.txt", "derivations.md", "README.md"}

_OUTSIDE_NOTES = re.compile(r"\b(?i:notes)\s+(?:[A-Za-z]\.?\d[\w.]*|E\b)|shared/notes")
_ABSOLUTE = re.compile(r"(?<![\w.~:/-])/(?:work|home|root|tmp|Users|mnt)(?=/|\b)")
_MD_NAME = re.compile(r"(?<![\w.-])((?:[\w.-]+/)*[\w-]+\.md)\b")
_TXT_NAME = re.compile(r"(?<![\w.-])((?:[\w.-]+/)*[\w-]+\.txt)\b")


def repository_names(root: Path = REPO) -> set[str]:
    """The base names of every file in the repository (work tree, without caches and .git)."""
    names = set()
    for path in root.rglob("*"):
        rel = path.relative_to(root).parts
        if not rel or rel[0] in {".git", ".nox", ".venv", ".cache"}:
            continue
        if path.is_file():
            names.add(path.name)
    return names


def reference_problems(label: str, text: str, known: set[str], *, txt_rule: bool = True) -> list[str]:
    """One line per reference in ``text`` that leads outside the repository."""
    problems = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        where = f"{label}:{lineno}"
        m = _OUTSIDE_NOTES.search(line)
        if m:
            problems.append(f"{where}: refers to notes outside the repository ({m.group(0)!r})")
        m = _ABSOLUTE.search(line)
        if m:
            problems.append(f"{where}: absolute path {line[m.start():m.start() + 40]!r}")
        for name in _MD_NAME.findall(line):
            base = name.rsplit("/", 1)[-1]
            if base not in known and base not in DEFINED_NAMES:
                problems.append(f"{where}: {name!r} is not a file of the repository")
        if txt_rule:
            for name in _TXT_NAME.findall(line):
                base = name.rsplit("/", 1)[-1]
                if base not in known and base not in DEFINED_NAMES:
                    problems.append(f"{where}: the text {name!r} is not in the repository")
    return problems


def scanned_files(root: Path = REPO) -> Iterable[Path]:
    for entry in SCANNED:
        path = root / entry
        if path.is_file():
            yield path
        elif path.is_dir():
            for f in sorted(path.rglob("*")):
                if not f.is_file() or f.suffix not in SUFFIXES:
                    continue
                if any(part in SKIPPED_PARTS or part.endswith(".egg-info") for part in f.parts):
                    continue
                yield f


def scan_report(report_dir: Path, known: set[str]) -> list[str]:
    """The problems of every page and JSON file of a generated report folder."""
    problems = []
    for f in sorted(report_dir.rglob("*")):
        if f.is_file() and f.suffix in {".html", ".json"}:
            problems += reference_problems(
                f.relative_to(report_dir).as_posix(), f.read_text(encoding="utf-8"), known
            )
    return problems


def test_the_repository_refers_only_to_itself() -> None:
    known = repository_names()
    problems = []
    for f in scanned_files():
        if f == Path(__file__).resolve():
            continue  # this file states the patterns it looks for
        rel = f.relative_to(REPO).as_posix()
        problems += reference_problems(
            rel, f.read_text(encoding="utf-8", errors="replace"), known,
            txt_rule=not rel.startswith("tests/"),
        )
    assert not problems, "\n".join(problems)


def test_paper_sources_are_in_the_repository() -> None:
    known = repository_names()
    for toml in sorted((REPO / "reproductions").glob("*/published.toml")):
        source = tomllib.loads(toml.read_text(encoding="utf-8")).get("paper", {}).get("source")
        if isinstance(source, str) and re.search(r"\.\w{2,4}$", source.strip()):
            assert Path(source).name in known, f"{toml}: source {source!r} is not in the repository"


def test_the_generated_report_refers_only_to_itself(tmp_path: Path) -> None:
    from test_report import make_report

    out = make_report(tmp_path)
    problems = scan_report(out, repository_names())
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize(
    ("line", "found"),
    [
        ("the dilated form (notes E1, T1R)", "notes outside"),
        ("see NOTES E", "notes outside"),
        ("beta_i > (1 - nu) pi_i (notes e.10)", "notes outside"),
        ("../shared/notes/x", "notes outside"),
        ("derived in fan_reconstruction.md section C", "not a file of the repository"),
        ("read /work/data/paper.pdf", "absolute path"),
        ("PATH=/root/.local/bin", "absolute path"),
        ("cache under /tmp", "absolute path"),
        ("source = 'fan_consensus_asynchronous_dynamics.txt'", "not in the repository"),
    ],
)
def test_each_rule_catches_its_reference(line: str, found: str) -> None:
    problems = reference_problems("x", line, {"README.md", "published.toml"})
    assert len(problems) == 1 and found in problems[0], problems


@pytest.mark.parametrize(
    "line",
    [
        "Fan et al., eq. (17); see reproductions/fan/derivations.md",
        "the notes field of the ledger; ledger.notes.append(...)",
        "keynotes E",  # not the word 'notes'
        "relative/work/tree and file:///tmp are not absolute paths of a machine here",
        "workdir /usr/bin/chromium",
        "README.md and published.toml exist; log.txt is the runner's own output",
    ],
)
def test_references_inside_the_repository_pass(line: str) -> None:
    assert reference_problems("x", line, {"README.md", "published.toml"}) == []
