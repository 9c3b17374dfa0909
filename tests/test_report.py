"""Tests for consensus_verify.report (HTML pages, JSON files) and consensus_verify.provenance."""

from __future__ import annotations

import json
import re
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import matplotlib
import pytest

from consensus_verify.claims import (
    Evidence,
    Ledger,
    Predicate,
    PropertyCheck,
    Tolerance,
    Witness,
    load_paper_spec,
)
from consensus_verify.provenance import Provenance, collect, git_state, versions
from consensus_verify.report import (
    format_value,
    load_benchmarks,
    scope_svg_ids,
    write_index,
    write_paper_report,
    write_performance,
)

matplotlib.use("Agg")

SPEC_TOML = """
[paper]
id = "demo"
title = "Consensus & <friends>"
authors = "A. Author, B. Author"
source = "demo.txt"

[[claims]]
id = "eigs"
where = "Sec. 5"
statement = "The eigenvalues of the reduced Laplacian are all 5."
published = { value = [5, 5, 5, 5], units = "1/s", quote = "lambda2 = lambda3 = 5" }

[[claims]]
id = "connectivity"
where = "Sec. 4"
statement = "a(L) = 0.7939."
published = { value = 0.7939, quote = "a ( L ) = 0.7939" }

[[claims]]
id = "lemma-2"
where = "Lemma 2"
statement = "The nonlinear term is bounded by U^2 sum ||s_i||^2."

[[claims]]
id = "never-recorded"
where = "Fig. 9"
statement = "h_i decays."

[[reconstruction]]
item = "eq. (1)"
status = "verbatim"
how = "readable"

[[reconstruction]]
item = "Fig. 1 graph"
status = "unrecoverable"
how = "not in the source"

[[reconstruction]]
item = "candidate graph"
status = "guess"
how = "enumeration"
"""


def make_ledger(tmp_path: Path, *, complete: bool = True) -> Ledger:
    d = tmp_path / "reproductions" / "demo"
    d.mkdir(parents=True, exist_ok=True)
    (d / "published.toml").write_text(SPEC_TOML, encoding="utf-8")
    ledger = Ledger(load_paper_spec(d))
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot([0, 1], [0, 1], label="line")
    ax.legend()
    ledger.add_figure("eigenvalue plot", fig, "Eigenvalues in the complex plane.")
    fig2, ax2 = plt.subplots(figsize=(3, 2))
    ax2.plot([0, 1], [1, 0])
    ledger.add_figure("second", fig2, "Another figure.")
    ledger.compare(
        "eigs",
        [5.0, 5.0, 5.0, 5.000000000000002],
        method="numpy.linalg.eigvals",
        tolerance=Tolerance(1e-12, "abs", "round-off of an exact integer spectrum"),
        evidence=Evidence(numbers={"max_abs_imag": 0.0}, figures=["eigenvalue plot"]),
    )
    ledger.compare(
        "connectivity",
        0.838629,
        method="consensus_verify.graphs.algebraic_connectivity",
        tolerance=Tolerance(4, "rounding", "published to 4 decimals"),
        explanation="Under the Yu definition the candidate graph gives 0.8386.",
        evidence=Evidence(numbers={"wu_a1": 0.793880}),
    )
    ledger.check(
        "lemma-2",
        predicate=Predicate("lhs <= rhs for every x", slack=-1.5),
        method="consensus_verify.nonlinear.lemma2_counterexample",
        witness=Witness({"x": [1, -1, 0]}, "lhs <= rhs", lhs=2.5, rhs=1.0),
        explanation="False for two neighbours.",
        evidence=Evidence(text="x = (1, -1, 0) violates the bound."),
    )
    if complete:
        ledger.not_checked("never-recorded", reason="needs the simulator")
    ledger.add_properties(
        [
            PropertyCheck(
                "tests/test_x.py::test_ml", "M L = Lbar M on random digraphs.", "passed", 50, 0.31
            ),
            PropertyCheck("tests/test_x.py::test_bad", "A failing check.", "failed", 3, 0.02),
        ]
    )
    return ledger


def make_provenance() -> Provenance:
    return Provenance(
        commit="0123456789abcdef0123456789abcdef01234567",
        dirty=True,
        git_note="",
        date="2026-01-02T03:04:05+00:00",
        base_seed=7,
        seeds={"noise": 12345, "initial-states": 678},
        versions={"python": "3.11.7", "numpy": "9.9.9", "cvxpy": "1.2.3"},
        python="CPython 3.11.7",
        platform="Linux-test",
        processor="x86_64",
        cpu_count=2,
        wall_time=12.5,
        command="consensus-verify reproduce demo",
        hypothesis_profile="ci",
    )


class _Collector(HTMLParser):
    """Collects tags, ids and the rows of the claims table from an HTML page."""

    def __init__(self) -> None:
        super().__init__()
        self.tags: list[str] = []
        self.ids: set[str] = set()
        self.links: list[str] = []
        self.errors: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.tags.append(tag)
        d = dict(attrs)
        if d.get("id"):
            if d["id"] in self.ids:
                self.errors.append(f"duplicate id {d['id']}")
            self.ids.add(str(d["id"]))
        for key in ("href", "src"):
            if d.get(key):
                self.links.append(str(d[key]))


def parse(html: str) -> _Collector:
    c = _Collector()
    c.feed(html)
    return c


def claim_row(html: str, claim_id: str) -> str:
    """The HTML of one row of the claims table (up to the next claim row or the table end)."""
    start = html.index(f'<tr id="claim-{claim_id}"')
    rest = html[start + 1 :]
    ends = [i for i in (rest.find('<tr id="claim-'), rest.find("</tbody>\n</table>")) if i >= 0]
    return html[start : start + 1 + min(ends)]


@pytest.fixture
def written(tmp_path: Path) -> tuple[Path, str]:
    out = tmp_path / "reports"
    page = write_paper_report(make_ledger(tmp_path), make_provenance(), out)
    return out, page.read_text(encoding="utf-8")


def test_paper_page_has_one_row_per_claim_with_verdicts(written: tuple[Path, str]) -> None:
    _, html = written
    assert html.count('class="claim-row"') == 4
    for cid in ("eigs", "connectivity", "lemma-2", "never-recorded"):
        assert f'id="claim-{cid}"' in html
    row = claim_row(html, "connectivity")
    assert "0.7939" in row and "0.838629" in row and "deviates" in row
    assert "rounds to 4 decimals (published to 4 decimals)" in row
    assert "Under the Yu definition" in row and "wu_<wbr>a1" in row and "0.79388" in row
    assert "“a ( L ) = 0.7939”" in row
    eigs = claim_row(html, "eigs")
    assert "[5, 5, 5, 5]</span> 1/s" in eigs and "reproduced" in eigs
    assert 'href="#fig-eigenvalue-plot"' in eigs


def test_paper_page_escapes_text_and_inlines_svg(written: tuple[Path, str]) -> None:
    _, html = written
    assert "Consensus &amp; &lt;friends&gt;" in html
    assert "<friends>" not in html
    assert html.count("<svg") == 2 and html.count("</svg>") == 2
    assert "<?xml" not in html  # the prolog is stripped before inlining
    assert 'id="fig-eigenvalue-plot"' in html and "Eigenvalues in the complex plane." in html
    collector = parse(html)
    assert collector.errors == []  # ids of the two SVGs were scoped apart


def test_paper_page_shows_properties_reconstruction_and_provenance(
    written: tuple[Path, str],
) -> None:
    _, html = written
    assert html.count('class="property-row"') == 2
    assert "M L = Lbar M on random digraphs." in html and ">50<" in html
    assert "1 passed" in html and "1 failed" in html
    assert "1 verbatim" in html and "1 unrecoverable" in html and "1 guess" in html
    assert "0 structure" in html
    for field in (
        "0123456789abcdef0123456789abcdef01234567",
        "working tree dirty",
        "2026-01-02T03:04:05+00:00",
        "12.5 s",
        "noise</code> = 12345",
        "numpy",
        "9.9.9",
        "Linux-test",
        "CPython 3.11.7",
    ):
        assert field in html, field


def test_unrecorded_claim_and_error_are_visible(tmp_path: Path) -> None:
    ledger = make_ledger(tmp_path, complete=False)
    page = write_paper_report(
        ledger, make_provenance(), tmp_path / "out", error="RuntimeError: boom"
    )
    html = page.read_text(encoding="utf-8")
    assert "not recorded" in claim_row(html, "never-recorded")
    assert "RuntimeError: boom" in html
    summary = json.loads((tmp_path / "out" / "demo" / "summary.json").read_text())
    assert summary["error"] == "RuntimeError: boom" and summary["recorded"] == 3


def test_page_uses_no_external_resources_or_scripts(written: tuple[Path, str]) -> None:
    _, html = written
    collector = parse(html)
    assert "script" not in collector.tags
    assert "link" not in collector.tags
    for link in collector.links:
        assert not re.match(r"^[a-z]+://", link), link  # relative or in-page links only


def test_claims_json_round_trips(written: tuple[Path, str], tmp_path: Path) -> None:
    out, _ = written
    doc = json.loads((out / "demo" / "claims.json").read_text())
    assert doc["paper"] == "demo" and doc["seed"] == 7 and doc["commit"] == make_provenance().commit
    data = doc["claims"]
    assert [c["id"] for c in data] == ["eigs", "connectivity", "lemma-2", "never-recorded"]
    assert data == make_ledger(tmp_path / "again").claims_as_data()
    by_id = {c["id"]: c for c in data}
    assert by_id["connectivity"]["verdict"] == "deviates"
    assert by_id["connectivity"]["tolerance"] == {
        "value": 4,
        "kind": "rounding",
        "why": "published to 4 decimals",
    }
    assert by_id["lemma-2"]["witness"]["violation"] == 1.5
    prov = Provenance.from_dict(json.loads((out / "demo" / "provenance.json").read_text()))
    assert prov == make_provenance()
    props = json.loads((out / "demo" / "properties.json").read_text())
    assert props[0]["examples"] == 50 and props[1]["outcome"] == "failed"
    assert (out / "demo" / "figures" / "eigenvalue-plot.svg").read_text().startswith("<svg")


def test_index_lists_papers_with_verdict_counts(written: tuple[Path, str], tmp_path: Path) -> None:
    out, _ = written
    other = tmp_path / "reproductions" / "other"
    other.mkdir(parents=True)
    (other / "published.toml").write_text(
        SPEC_TOML.replace('id = "demo"', 'id = "other"').replace("Consensus &", "Other"),
        encoding="utf-8",
    )
    papers = {"other": load_paper_spec(other)}
    html = write_index(out, papers).read_text(encoding="utf-8")
    assert 'href="demo/index.html"' in html and 'href="performance.html"' in html
    row = html[html.index('id="paper-demo"') :]
    row = row[: row.index("</tr>")]
    cells = re.findall(r'<td class="num">([^<]*)</td>', row)
    # claims recorded/total, then reproduced, consistent, deviates, not-reproducible, flaw,
    # not-checked
    assert cells == ["4/4", "1", "0", "1", "0", "1", "1"]
    assert "not reproduced yet" in html[html.index('id="paper-other"') :]


def test_performance_page_without_benchmarks(tmp_path: Path) -> None:
    html = write_performance(tmp_path).read_text(encoding="utf-8")
    assert "No benchmark run yet" in html


BENCH = {
    "machine_info": {
        "node": "ci-box",
        "processor": "x86_64",
        "machine": "x86_64",
        "python_implementation": "CPython",
        "python_version": "3.11.7",
        "system": "Linux",
        "release": "6.1",
        "cpu": {"brand_raw": "Test CPU", "count": 2},
    },
    "commit_info": {"id": "abc123", "dirty": False},
    "benchmarks": [
        {
            "name": "test_sparse_laplacian",
            "fullname": "benchmarks/test_graphs.py::test_sparse_laplacian",
            "stats": {"mean": 0.002, "median": 0.0019, "min": 0.0015, "rounds": 40},
            "extra_info": {"ratio": 12.5, "target": 10, "n": 10000, "versions": {"scipy": "1.17"}},
        },
        {
            "name": "test_lmi",
            "fullname": "benchmarks/test_lmi.py::test_lmi",
            "stats": {"mean": 1.5, "median": 1.4, "min": 1.2, "rounds": 3},
            "extra_info": {"ratio": 0.9, "target": 0.5, "comparison": "<="},
        },
    ],
    "datetime": "2026-01-01T00:00:00",
    "version": "5.2.3",
}


def test_performance_page_shows_ratios_targets_machine(tmp_path: Path) -> None:
    (tmp_path / "benchmarks.json").write_text(json.dumps(BENCH), encoding="utf-8")
    runs = load_benchmarks([tmp_path / "benchmarks.json"])
    rows = runs[0]["benchmarks"]
    assert [r["meets"] for r in rows] == [True, False]
    assert runs[0]["versions"] == {"scipy": "1.17"}
    html = write_performance(tmp_path).read_text(encoding="utf-8")  # found by glob
    assert "No benchmark run yet" not in html
    for text in (
        "ci-box",
        "Test CPU",
        "CPython 3.11.7",
        "12.5",
        "&gt;= 10",
        "&lt;= 0.5",
        "n: 10000",
    ):
        assert text in html, text
    assert html.count(">yes<") == 1 and html.count(">no<") == 1


def test_load_benchmarks_rejects_non_benchmark_json(tmp_path: Path) -> None:
    bad = tmp_path / "b.json"
    bad.write_text("{not json", encoding="utf-8")
    with pytest.raises(ValueError, match="not valid JSON"):
        load_benchmarks([bad])
    bad.write_text('{"results": []}', encoding="utf-8")
    with pytest.raises(ValueError, match="no 'benchmarks' list"):
        load_benchmarks([bad])


def test_format_value() -> None:
    assert format_value([5.000000000000002, 5]) == "[5, 5]"
    assert format_value([[1.0, 0.5], [0.25, 1e-9]]) == "[[1, 0.5], [0.25, 1e-09]]"
    assert format_value(0.83862917) == "0.838629"
    assert format_value({"re": 0.5, "im": 1.5}) == "0.5+1.5j"
    assert format_value({"lhs": 2.5}) == "{lhs: 2.5}"
    assert format_value(True) == "true" and format_value(None) == "—"


def test_scope_svg_ids_renames_ids_and_references() -> None:
    svg = (
        '<svg><defs><path id="g1"/><clipPath id="p1"><rect/></clipPath></defs>'
        '<use xlink:href="#g1"/><g clip-path="url(#p1)"/><g id="p10"/></svg>'
    )
    out = scope_svg_ids(svg, "f2-")
    assert 'id="f2-g1"' in out and 'href="#f2-g1"' in out and "url(#f2-p1)" in out
    assert 'id="f2-p10"' in out
    assert 'id="g1"' not in out and "url(#p1)" not in out


# -- provenance ----------------------------------------------------------------------------


def test_git_state_of_this_repository() -> None:
    root = Path(__file__).resolve().parents[1]
    state = git_state(root)
    expected = subprocess.run(
        ["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True
    ).stdout.strip()
    if not expected:
        pytest.skip("not running from a git checkout")
    assert state.commit == expected and isinstance(state.dirty, bool)


def test_git_state_outside_a_repository(tmp_path: Path) -> None:
    state = git_state(tmp_path)
    assert state.commit == "unknown" and state.dirty is None and state.note


def test_collect_records_seeds_versions_machine(tmp_path: Path) -> None:
    prov = collect(tmp_path, base_seed=3, seeds={"noise": 42}, wall_time=1.25, quick=True)
    assert prov.base_seed == 3 and prov.seeds == {"noise": 42} and prov.quick
    for name in (
        "python",
        "numpy",
        "scipy",
        "cvxpy",
        "clarabel",
        "scs",
        "control",
        "hypothesis",
        "matplotlib",
    ):
        assert prov.versions[name] not in ("", "not installed"), name
    assert prov.cpu_count and prov.platform
    assert re.match(r"\d{4}-\d\d-\d\dT", prov.date)
    assert json.loads(json.dumps(prov.as_dict()))["seeds"] == {"noise": 42}


def test_versions_reports_missing_distributions() -> None:
    assert versions({"nope": "no-such-distribution-xyz"})["nope"] == "not installed"
