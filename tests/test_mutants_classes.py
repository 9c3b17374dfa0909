"""Format checks of tests/mutants_classes.toml (issue 9: which test kills which class of hole).

Only fast, solver-free checks of the file itself: the runs (each edit applied in a temporary
copy, its tests required to fail) are ``python tests/mutants_classes.py``, minutes long.  These
checks keep the note honest between runs: an entry whose original source text no longer
occurs exactly once, or that names a test which does not exist, fails here at once.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
import mutants_classes as mc  # noqa: E402  (tests/ is not a package)

ENTRIES = mc.load(mc.DEFAULT_TOML)


def _test_functions(path: Path) -> set[str]:
    """Names of the module-level test functions of a test file (parsed, not imported)."""
    tree = ast.parse(path.read_text())
    return {n.name for n in tree.body if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef)}


def test_every_class_of_the_issue_has_an_entry() -> None:
    """Classes 1..12 of issue 9 each have at least one edit, and no entry names another class."""
    assert {m.cls for m in ENTRIES} == set(range(1, 13))
    names = {m.cls: {x.class_name for x in ENTRIES if x.cls == m.cls} for m in ENTRIES}
    assert all(len(v) == 1 for v in names.values()), names  # one wording per class


@pytest.mark.parametrize("m", ENTRIES, ids=[m.id for m in ENTRIES])
def test_entry_applies_to_the_current_source(m: mc.Mutant) -> None:
    """Each original occurs exactly once in its file, and the edited file still parses
    (an edit that no longer applies, or a syntax error that 'kills' every test, proves nothing)."""
    texts: dict[str, str] = {}
    for e in m.edits:
        text = texts.get(e.file, (ROOT / e.file).read_text())
        assert text.count(e.original) == 1, (m.id, e.file, e.original)
        texts[e.file] = text.replace(e.original, e.mutated)
    for f, text in texts.items():
        ast.parse(text, filename=f)
        assert text != (ROOT / f).read_text()


@pytest.mark.parametrize("m", ENTRIES, ids=[m.id for m in ENTRIES])
def test_entry_names_existing_tests(m: mc.Mutant) -> None:
    """Every named node is 'tests/<file>.py::<function>' of a test function that exists."""
    for node in m.tests:
        fname, _, func = node.partition("::")
        assert "::" not in func and "[" not in func, node  # whole functions, all their cases
        assert func in _test_functions(ROOT / fname), node


def test_loader_refuses_malformed_entries(tmp_path: Path) -> None:
    """Duplicate ids, a test that is not a node id, and an edit that changes nothing are refused."""
    good = mc.DEFAULT_TOML.read_text()
    start = good.index("\n[[mutant]]\n")  # the first entry (the header comments mention the word)
    first = good[start : good.index("\n[[mutant]]\n", start + 1)] + "\n"
    dup = tmp_path / "dup.toml"
    dup.write_text(first + first)
    with pytest.raises(ValueError, match="duplicate ids"):
        mc.load(dup)
    bad_node = tmp_path / "node.toml"
    bad_node.write_text(first.replace("tests/test_certificate.py::", "tests/test_certificate.py:"))
    with pytest.raises(ValueError, match="node ids"):
        mc.load(bad_node)
    same = tmp_path / "same.toml"
    same.write_text(first.replace("DEFAULT_MARGIN = 0.0", "DEFAULT_MARGIN = 1e-7"))
    with pytest.raises(ValueError, match="different mutated text"):
        mc.load(same)


def test_apply_reports_an_ambiguous_original_and_restores(tmp_path: Path) -> None:
    """In a scratch copy: an original occurring twice is 'edit not found' and nothing is written;
    a unique one is replaced, and restore() puts the bytes back."""
    f = tmp_path / "src" / "mod.py"
    f.parent.mkdir()
    f.write_text("x = 1\nx = 1\ny = 2\n")
    twice = mc.Mutant(
        "t", 1, "c", "w", ("tests/t.py::t",), (mc.Edit("src/mod.py", "x = 1", "x = 3"),)
    )
    saved, status, detail = mc.apply(tmp_path, twice)
    assert status == mc.NOT_FOUND and "2 times" in detail and saved == {}
    assert f.read_text() == "x = 1\nx = 1\ny = 2\n"
    once = mc.Mutant(
        "u", 1, "c", "w", ("tests/t.py::t",), (mc.Edit("src/mod.py", "y = 2", "y = 5"),)
    )
    saved, status, _ = mc.apply(tmp_path, once)
    assert status == "" and f.read_text() == "x = 1\nx = 1\ny = 5\n"
    mc.restore(saved)
    assert f.read_text() == "x = 1\nx = 1\ny = 2\n"
    broken = mc.Mutant(
        "v", 1, "c", "w", ("tests/t.py::t",), (mc.Edit("src/mod.py", "y = 2", "y = ("),)
    )
    saved, status, _ = mc.apply(tmp_path, broken)
    assert status == mc.NO_COMPILE and saved == {} and f.read_text() == "x = 1\nx = 1\ny = 2\n"
