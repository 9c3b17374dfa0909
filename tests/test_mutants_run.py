"""Tests of the mutation-testing harness (tests/mutants_run.py) and of its page.

The harness itself runs mutmut (minutes to hours), so these tests exercise what it computes
from mutmut's results: the interval of a sampled group, the size-weighted estimate over
groups that the issue's targets are judged by, and the summary the performance page shows.
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest
from scipy import stats

from consensus_verify.report import write_performance

HERE = Path(__file__).resolve().parent


def _harness() -> ModuleType:
    spec = importlib.util.spec_from_file_location("mutants_run", HERE / "mutants_run.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


mr = _harness()


def _group(killed: int, survived: int, sample: dict[str, int] | None = None) -> dict[str, Any]:
    counts = {"killed": killed, "survived": survived}
    return mr._summarise(counts) | {
        "files": {},
        "sample": sample,
        "commit": "0123456789abcdef",
        "date": "2026-12-16 23:00 UTC",
        "seconds": 1.0,
    }


@pytest.mark.parametrize(("k", "n"), [(0, 10), (9, 10), (10, 10), (57, 60), (1, 1)])
def test_wilson_interval_matches_scipy(k: int, n: int) -> None:
    """Wilson's score interval, against scipy's (same z = 1.96 up to its 1.959964 quantile:
    the bounds agree to 1e-4)."""
    ref = stats.binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    lo, hi = mr.wilson(k, n)
    assert lo == pytest.approx(ref.low, abs=1e-4)
    assert hi == pytest.approx(ref.high, abs=1e-4)


def test_estimate_weights_a_sampled_group_by_its_size() -> None:
    """A whole group of 10 mutants at 100 % and a 20-mutant sample of a 200-mutant group at
    50 % give (10 * 1 + 200 * 0.5) / 210, not the pooled (10 + 10) / 30."""
    groups = {
        "whole": _group(10, 0),
        "sampled": _group(10, 10, {"sampled": 20, "of": 200, "seed": 1}),
    }
    est = mr.estimate(groups, ["whole", "sampled"])
    assert est is not None
    assert est["kill_rate"] == pytest.approx(110 / 210, rel=1e-12)
    assert est["mutants"] == 210
    assert est["sampled"] == ["sampled"]
    # stratified normal interval: only the sampled group contributes variance
    half = 1.96 * (200 * (0.25 / 20) ** 0.5) / 210
    assert est["interval"] == pytest.approx([110 / 210 - half, 110 / 210 + half], rel=1e-12)


def test_estimate_of_whole_groups_is_exact_and_missing_groups_give_none() -> None:
    groups = {"a": _group(9, 1), "b": _group(3, 1)}
    est = mr.estimate(groups, ["a", "b"])
    assert est is not None
    assert est["kill_rate"] == pytest.approx(12 / 14, rel=1e-12)
    assert est["interval"] == pytest.approx([12 / 14, 12 / 14], rel=1e-12)
    assert mr.estimate(groups, ["a", "absent"]) is None


def test_no_tests_counts_as_surviving_and_equivalent_leaves_the_denominator() -> None:
    s = mr._summarise({"killed": 8, "timeout": 1, "no tests": 1, "equivalent": 5})
    assert s["kill_rate"] == pytest.approx(9 / 10, rel=1e-12)
    assert s["complete"] is True
    unfinished = mr._summarise({"killed": 1, "not checked": 3})
    assert unfinished["kill_rate"] == 1.0 and unfinished["complete"] is False


def _page(tmp_path: Path, target: float) -> str:
    out = tmp_path / "reports"
    groups = {"a": _group(9, 1), "b": _group(18, 2, {"sampled": 20, "of": 200, "seed": 3})}
    mr.write_report(
        out, groups, "mutmut 3.10.0", {"both": {"target": target, "groups": ["a", "b"]}}
    )
    doc = json.loads((out / "mutants.json").read_text(encoding="utf-8"))
    assert doc["targets"]["both"]["estimate"]["kill_rate"] == pytest.approx(0.9, rel=1e-12)
    return write_performance(out, root=tmp_path).read_text(encoding="utf-8")


def test_performance_page_shows_the_mutation_run_and_its_target(tmp_path: Path) -> None:
    html = _page(tmp_path, 0.90)  # 0.9 >= 0.90: met, just at the boundary
    assert 'id="mutants"' in html and 'href="mutants.html"' in html
    assert "90.0 %" in html and "sample of 20 of 200, seed 3" in html
    assert '<td class="ok">yes</td>' in html


def test_performance_page_says_a_missed_target(tmp_path: Path) -> None:
    html = _page(tmp_path, 0.901)  # just past the boundary: not met
    assert '<td class="bad">no</td>' in html


def test_performance_page_without_a_mutation_run_says_how_to_run_one(tmp_path: Path) -> None:
    html = write_performance(tmp_path / "out", root=tmp_path).read_text(encoding="utf-8")
    assert 'id="no-mutants"' in html and "nox -s mutants" in html


def test_a_partial_run_updates_the_record_and_keeps_its_other_groups(tmp_path: Path) -> None:
    """CI's --quick run refreshes one group over the committed record; --record saves it."""
    record = tmp_path / "record.json"
    mr.write_report(
        tmp_path / "first",
        {"a": _group(1, 1), "b": _group(3, 1)},
        "m",
        record=True,
        record_file=record,
    )
    doc = mr.write_report(tmp_path / "ci", {"a": _group(2, 0)}, "m", record_file=record)
    assert doc["groups"]["a"]["kill_rate"] == 1.0  # refreshed
    assert doc["groups"]["b"]["kill_rate"] == pytest.approx(0.75, rel=1e-12)  # kept from the record
    assert (
        json.loads(record.read_text(encoding="utf-8"))["groups"]["a"]["kill_rate"] == 0.5
    )  # not recorded
    # the page of a checkout without any run here shows the committed record
    (tmp_path / "tests").mkdir()
    (tmp_path / "tests" / "mutants_record.json").write_bytes(record.read_bytes())
    html = write_performance(tmp_path / "elsewhere", root=tmp_path).read_text(encoding="utf-8")
    assert "mutants_record.json" in html and "75.0 %" in html


def test_a_malformed_mutants_json_is_refused_by_name(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "mutants.json").write_text('{"groups": []}', encoding="utf-8")
    with pytest.raises(ValueError, match=r"mutants\.json is not a mutation-testing summary"):
        write_performance(out, root=tmp_path)
