"""Tests for consensus_verify.report (HTML pages, JSON files), figure_lint and provenance.

The synthetic paper ``demo`` below exercises every part of a page: each verdict, input
badges, a fitted claim, a robustness record, a certificate, a witness, figures cited by
claims, grouped property checks (one exhibiting a flaw), coverage, a change since the
previous verdicts, and a derivations appendix.  ``make_report`` is also used by the
browser test.
"""

from __future__ import annotations

import json
import math
import re
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import matplotlib
import numpy as np
import pytest

from consensus_verify.claims import (
    Evidence,
    Ledger,
    Predicate,
    PropertyCheck,
    Robustness,
    Tolerance,
    Witness,
    load_paper_spec,
)
from consensus_verify.figure_lint import MIN_FONT_PT, figure_problems
from consensus_verify.provenance import Provenance, collect, git_state, versions
from consensus_verify.report import (
    format_value,
    load_benchmarks,
    scope_svg_ids,
    verdict_words,
    write_index,
    write_paper_report,
    write_performance,
)
from consensus_verify.report_derivations import heading_anchor, render_derivations

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

SPEC_TOML = """
[paper]
id = "demo"
title = "Consensus & <friends>"
authors = "A. Author, B. Author"

[ranges.pi]
low = 0.5
high = 2.0
why = "only pi * beta is printed"

[[claims]]
id = "eigs"
where = "Sec. 5"
statement = "The eigenvalues of the reduced Laplacian are all 5."
published = { value = [5, 5, 5, 5], units = "1/s", quote = "lambda2 = lambda3 = 5" }
covers = ["D1"]
main = true

[[claims]]
id = "connectivity"
where = "Sec. 4"
statement = "a(L) = 0.7939."
published = { value = 0.7939, quote = "a ( L ) = 0.7939" }
covers = ["D2"]
main = true

[[claims]]
id = "lemma-2"
where = "Lemma 2"
statement = "The nonlinear term is bounded by U^2 sum ||s_i||^2."
covers = ["D3"]

[[claims]]
id = "intervals-shrink"
where = "Fig. 8"
statement = "The inter-event intervals shrink."
covers = ["D4"]

[[claims]]
id = "theta"
where = "Sec. 5"
statement = "theta = 2.3."
published = { value = 2.3 }
covers = ["D5"]

[[claims]]
id = "lmi-44"
where = "eq. (44)"
statement = "LMI (44) is feasible."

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

INVENTORY_TOML = """
[[item]]
id = "D1"
kind = "N"
where = "Sec. 5"
what = "the spectrum"

[[item]]
id = "D2"
kind = "N"
where = "Sec. 4"
what = "the connectivity"

[[item]]
id = "D3"
kind = "T"
where = "Lemma 2"
what = "the bound"

[[item]]
id = "D4"
kind = "G"
where = "Fig. 8"
what = "intervals"

[[item]]
id = "D5"
kind = "N"
where = "Sec. 5"
what = "theta"

[[item]]
id = "D6"
kind = "S"
where = "eq. (39)"
what = "a proof step nobody checks"

[[item]]
id = "D7"
kind = "G"
where = "Fig. 2"
what = "the robot photograph"
checkable = false
why = "a photograph: nothing to compute"
"""

DERIVATIONS_MD = """# Derivations of the demo paper

## Lemma 2: the counterexample

For two neighbours the bound fails: see `x = [1, -1, 0]`.

| quantity | value |
|---|---|
| lhs | 2.5 |

<script>alert("raw html is escaped")</script>

## Lemma 2: the counterexample
"""


class _Cert:
    def as_record(self) -> dict[str, object]:
        return {"proved": True, "inequalities": [
            {"name": "LMI (44)", "float_margin": 1e-3, "verified_margin": 9e-4, "verified": True}]}


def _line_figure(title: str) -> object:
    fig, ax = plt.subplots(figsize=(4, 2.6))
    ax.plot([0, 1], [0, 1], label="line")
    ax.legend(loc="lower right")
    ax.set(title=title, xlabel="time t (s)", ylabel="state x (m)")
    return fig


def make_ledger(tmp_path: Path, *, complete: bool = True) -> Ledger:
    d = tmp_path / "reproductions" / "demo"
    d.mkdir(parents=True, exist_ok=True)
    (d / "published.toml").write_text(SPEC_TOML, encoding="utf-8")
    (d / "inventory.toml").write_text(INVENTORY_TOML, encoding="utf-8")
    (d / "derivations.md").write_text(DERIVATIONS_MD, encoding="utf-8")
    ledger = Ledger(load_paper_spec(d))
    ledger.add_figure("eigenvalue plot", _line_figure("Eigenvalues"), "Eigenvalues in the plane.")
    ledger.add_figure("second", _line_figure("Intervals"), "Another figure.")
    ledger.compare(
        "eigs",
        [5.0, 5.0, 5.0, 5.000000000000002],
        method="numpy.linalg.eigvals",
        tolerance=Tolerance(1e-12, "abs", "round-off of an exact integer spectrum"),
        inputs={"adjacency": "verbatim"},
        evidence=Evidence(numbers={"max_abs_imag": 0.0}, figures=["eigenvalue plot"]),
    )
    ledger.compare(
        "connectivity",
        0.838629,
        method="consensus_verify.graphs.algebraic_connectivity",
        tolerance=Tolerance(4, "rounding", "published to 4 decimals"),
        inputs={"graph": "reconstructed"},
        explanation="Under the Yu definition the candidate graph gives 0.8386.",
        evidence=Evidence(numbers={"wu_a1": 0.793880}),
    )
    ledger.check(
        "lemma-2",
        predicate=Predicate("lhs <= rhs for every x", slack=-1.5),
        method="consensus_verify.nonlinear.lemma2_counterexample",
        inputs={"U": "verbatim"},
        witness=Witness({"x": [1, -1, 0]}, "lhs <= rhs", lhs=2.5, rhs=1.0),
        explanation="False for two neighbours (derivations: Lemma 2: the counterexample).",
        evidence=Evidence(text="x = (1, -1, 0) violates the bound."),
    )
    ledger.check(
        "intervals-shrink",
        predicate=Predicate("mean interval decreases", slack=-0.0008),
        method="m",
        inputs={"pi": "guess", "beta": "guess"},
        robustness=Robustness({"pi": ledger.spec.ranges["pi"].describe(), "beta": "beta in [1, 2]"},
                              points=8, holding=3, reading="the mean interval decreases"),
        evidence=Evidence(figures=["second", "eigenvalue plot"]),
    )
    ledger.compare(
        "theta", 2.3, method="m", tolerance=Tolerance(1e-9, "abs", "exact"),
        inputs={"b": "reconstructed"}, fitted="b = 16/15 solved from theta = 2.3",
        explanation="The paper would have to print b.",
    )
    ledger.check("lmi-44", predicate=Predicate("LMI (44) feasible", 1e-3), method="m",
                 certificate=_Cert(), inputs={"U": "verbatim"})
    if complete:
        ledger.not_checked("never-recorded", reason="needs the simulator")
    ledger.change("theta", previous="reproduced", why="b was solved from the published theta")
    ledger.timing("synthesis", 12.5)
    ledger.add_properties(
        [
            PropertyCheck("tests/test_x.py::test_ml", "M L = Lbar M on random digraphs.", "passed",
                          50, 0.31, guards="Demo, eq. (4-1)", claims=("eigs",)),
            PropertyCheck("tests/test_x.py::test_ml2", "Another identity.", "passed", 50, 0.1,
                          guards="Demo, eq. (4-1)", claims=("eigs", "nope")),
            PropertyCheck("tests/test_x.py::test_lemma", "The bound fails for two neighbours.",
                          "passed", None, 0.01, guards="Demo, Lemma 2", claims=("lemma-2",),
                          exhibits_flaw=True),
            PropertyCheck("tests/test_x.py::test_bad", "A failing check.", "failed", 3, 0.02),
        ]
    )
    return ledger


def make_provenance(**changes: object) -> Provenance:
    data: dict[str, object] = dict(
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
    data.update(changes)
    return Provenance(**data)  # type: ignore[arg-type]


def make_report(tmp_path: Path) -> Path:
    """The demo paper's report folder (index, performance page, paper page)."""
    out = tmp_path / "reports"
    ledger = make_ledger(tmp_path)
    write_paper_report(ledger, make_provenance(), out)
    write_index(out, {"demo": ledger.spec})
    (out / "benchmarks.json").write_text(json.dumps(BENCH), encoding="utf-8")
    write_performance(out, root=tmp_path)
    return out


class _Collector(HTMLParser):
    """Collects tags, ids, links, image sources and classes from an HTML page."""

    def __init__(self) -> None:
        super().__init__()
        self.tags: list[str] = []
        self.ids: set[str] = set()
        self.links: list[str] = []
        self.images: list[str] = []
        self.errors: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.tags.append(tag)
        d = dict(attrs)
        if d.get("id"):
            if d["id"] in self.ids:
                self.errors.append(f"duplicate id {d['id']}")
            self.ids.add(str(d["id"]))
        if d.get("href"):
            self.links.append(str(d["href"]))
        if tag == "img" and d.get("src"):
            self.images.append(str(d["src"]))


def parse(html: str) -> _Collector:
    c = _Collector()
    c.feed(html)
    return c


def card(html: str, claim_id: str) -> str:
    """The HTML of one claim card."""
    start = html.index(f'<article class="claim" id="claim-{claim_id}"')
    return html[start : html.index("</article>", start)]


@pytest.fixture
def written(tmp_path: Path) -> tuple[Path, str]:
    out = tmp_path / "reports"
    page = write_paper_report(make_ledger(tmp_path), make_provenance(), out)
    return out, page.read_text(encoding="utf-8")


# -- the paper page ------------------------------------------------------------------------


def test_findings_come_first(written: tuple[Path, str]) -> None:
    _, html = written
    summary = html[html.index('<section id="summary">') : html.index("</section>")]
    assert html.index('<section id="summary">') < html.index('id="claims"')
    assert "1 flaw, 2 independent reproductions, 1 consistent, 1 deviates, 1 not reproducible" in summary
    assert "coverage" in summary and "5 of 6 checkable items (83 %)" in summary
    flaws = summary[summary.index('<ul class="flaws">') : summary.index("</ul>")]
    assert "Lemma 2</a>: at x = [1, -1, 0], lhs &lt;= rhs fails: 2.5 vs 1 (violated by 1.5)" in flaws
    numbers = summary[summary.index('<table class="numbers">') :]
    assert 'href="#claim-eigs"' in numbers and 'href="#claim-connectivity"' in numbers
    assert 'href="#claim-theta"' not in numbers  # only the claims flagged main = true
    assert '<nav class="toc"' in summary


def test_every_link_in_the_page_resolves(written: tuple[Path, str]) -> None:
    out, html = written
    c = parse(html)
    assert not c.errors
    for link in c.links + c.images:
        if link.startswith("#"):
            assert link[1:] in c.ids, link
        elif not link.startswith("../"):
            assert (out / "demo" / link).is_file(), link


def test_each_claim_has_a_headline_badges_and_collapsed_evidence(written: tuple[Path, str]) -> None:
    _, html = written
    for cid in ("eigs", "connectivity", "lemma-2", "intervals-shrink", "theta", "lmi-44",
                "never-recorded"):
        c = card(html, cid)
        headline = re.search(r'<span class="headline">([^<]+)</span>', c)
        assert headline and headline.group(1).strip(), cid
    eigs = card(html, "eigs")
    assert 'title="adjacency"' in eigs and ">1 verbatim</span>" in eigs and ">independent<" in eigs
    assert "<details>\n<summary>" in eigs and "evidence</span></span></summary>" in eigs
    assert "</span> adjacency</td>" in eigs  # each input by name inside the evidence
    assert ">[5, 5, 5, 5] 1/s computed vs [5, 5, 5, 5] published<" in eigs
    assert "not independent: fitted" in card(html, "theta")
    robust = card(html, "intervals-shrink")
    assert 'title="pi, beta"' in robust and ">2 guess</span>" in robust
    assert "robust 3/8 (38 %)" in robust
    assert "consistent" in robust and "pi in [0.5, 2]" in robust
    assert "proved certificate" in card(html, "lmi-44")
    assert ">needs the simulator<" in card(html, "never-recorded")


def test_figures_sit_beside_their_claims_and_link_back(written: tuple[Path, str]) -> None:
    out, html = written
    eigs = card(html, "eigs")
    assert '<a href="#fig-eigenvalue-plot"' in eigs and 'src="figures/eigenvalue-plot.svg"' in eigs
    fig = html[html.index('<figure id="fig-eigenvalue-plot"') :]
    fig = fig[: fig.index("</figure>")]
    assert '<a href="figures/eigenvalue-plot.svg">' in fig
    assert 'href="#claim-eigs"' in fig and 'href="#claim-intervals-shrink"' in fig
    assert (out / "demo" / "figures" / "eigenvalue-plot.svg").read_text().startswith("<svg")


def test_property_checks_are_grouped_by_what_they_guard(written: tuple[Path, str]) -> None:
    _, html = written
    section = html[html.index('id="properties"') : html.index('id="coverage"')]
    groups = re.findall(r'<details class="group" id="([^"]+)">', section)
    assert groups == ["guards-Demo-Lemma-2", "guards-Demo-eq-4-1",
                      "guards-tests-test_x-py-step-not-named"]
    lemma = section[section.index('id="guards-Demo-Lemma-2"') : section.index('id="guards-Demo-eq')]
    assert "exhibits a flaw" in lemma and 'href="#claim-lemma-2"' in lemma
    eq = section[section.index('id="guards-Demo-eq-4-1"') :]
    assert "<code>nope</code> (unknown claim)" in eq
    assert 'href="#guards-Demo-eq-4-1"' in card(html, "eigs")  # the claim links to its checks


def test_changes_coverage_and_derivations(written: tuple[Path, str]) -> None:
    _, html = written
    changes = html[html.index('id="changes"') : html.index('id="claims"')]
    assert 'href="#claim-theta"' in changes and "b was solved from the published theta" in changes
    assert ">reproduced</span> → <span" in changes and ">not-reproducible</span>" in changes
    cov = html[html.index('id="coverage"') : html.index('id="reconstruction"')]
    assert "<code>D6</code>" in cov and "a photograph: nothing to compute" in cov
    deriv = html[html.index('id="derivations"') :]
    assert 'id="deriv-lemma-2-the-counterexample"' in deriv
    assert 'id="deriv-lemma-2-the-counterexample-2"' in deriv  # duplicate headings stay unique
    assert "<table>" in deriv and "<script>" not in deriv and "&lt;script&gt;" in deriv
    assert '<a href="#deriv-lemma-2-the-counterexample">' in card(html, "lemma-2")


def test_paper_page_escapes_text(written: tuple[Path, str]) -> None:
    _, html = written
    assert "Consensus &amp; &lt;friends&gt;" in html
    assert "<friends>" not in html


def test_page_uses_no_external_resources_or_scripts(written: tuple[Path, str]) -> None:
    _, html = written
    c = parse(html)
    assert "script" not in c.tags and "link" not in c.tags
    for link in c.links + c.images:
        assert not re.match(r"^[a-z]+://", link), link  # relative or in-page links only


def test_unrecorded_claim_and_error_are_visible(tmp_path: Path) -> None:
    ledger = make_ledger(tmp_path, complete=False)
    page = write_paper_report(ledger, make_provenance(), tmp_path / "out", error="RuntimeError: x")
    html = page.read_text(encoding="utf-8")
    assert 'id="error"' in html and "RuntimeError: x" in html
    assert ">the reproduction stopped before this claim<" in card(html, "never-recorded")


def test_claims_json_is_the_object_of_the_spec(written: tuple[Path, str], tmp_path: Path) -> None:
    out, _ = written
    doc = json.loads((out / "demo" / "claims.json").read_text())
    assert doc["paper"] == "demo" and doc["seed"] == 7 and doc["quick"] is False
    assert doc["commit"] == make_provenance().commit and doc["versions"]["numpy"] == "9.9.9"
    assert doc["coverage"]["checkable"] == 6 and doc["coverage"]["settled"] == 5
    assert doc["summary"]["flaw"] == 1 and doc["summary"]["consistent"] == 1
    ids = [c["id"] for c in doc["claims"]]
    assert ids == ["eigs", "connectivity", "lemma-2", "intervals-shrink", "theta", "lmi-44",
                   "never-recorded"]
    assert doc["claims"] == make_ledger(tmp_path / "again").claims_as_data()
    prov = json.loads((out / "demo" / "provenance.json").read_text())
    assert prov["timings"] == {"synthesis": 12.5}
    assert Provenance.from_dict(prov) == make_provenance()
    assert "synthesis" not in (out / "demo" / "claims.json").read_text()
    props = json.loads((out / "demo" / "properties.json").read_text())
    assert props[2]["exhibits_flaw"] is True and props[3]["outcome"] == "failed"


def test_claims_json_is_byte_identical_across_runs(tmp_path: Path) -> None:
    """Two runs with the same seed: other dates and wall times, the same claims.json bytes."""
    a = write_paper_report(make_ledger(tmp_path / "a"), make_provenance(), tmp_path / "ra")
    b = write_paper_report(
        make_ledger(tmp_path / "b"),
        make_provenance(date="2026-05-05T00:00:00+00:00", wall_time=99.0),
        tmp_path / "rb",
    )
    assert (a.parent / "claims.json").read_bytes() == (b.parent / "claims.json").read_bytes()


# -- index and performance -----------------------------------------------------------------


def test_index_has_one_line_per_paper_in_words(written: tuple[Path, str], tmp_path: Path) -> None:
    out, _ = written
    other = tmp_path / "reproductions" / "other"
    other.mkdir(parents=True)
    (other / "published.toml").write_text(
        SPEC_TOML.replace('id = "demo"', 'id = "other"').replace("Consensus &", "Other"),
        encoding="utf-8",
    )
    papers = {"other": load_paper_spec(other)}
    html = write_index(out, papers).read_text(encoding="utf-8")
    row = html[html.index('id="paper-demo"') :]
    row = row[: row.index("</li>")]
    assert 'href="demo/index.html"' in row
    assert ("1 flaw, 2 independent reproductions, 1 consistent, 1 deviates, 1 not reproducible, "
            "1 not checked") in row
    assert "coverage 5/6 checkable items (83 %)" in row and "1 exhibit a flaw" in row
    assert "not reproduced yet" in html[html.index('id="paper-other"') :]
    assert 'href="#verdicts"' in html and 'id="verdicts"' in html
    for verdict in ("reproduced", "consistent", "deviates", "not-reproducible", "flaw",
                    "not-checked"):
        assert f">{verdict}</td>" in html, verdict


def test_verdict_words() -> None:
    assert verdict_words({"reproduced": 1, "deviates": 2, "flaw": 0}) == (
        "1 independent reproduction, 2 deviate"
    )
    assert verdict_words({}) == "no claims recorded"


def test_performance_page_without_benchmarks_says_how_to_run_them(tmp_path: Path) -> None:
    html = write_performance(tmp_path / "out", root=tmp_path).read_text(encoding="utf-8")
    assert "None run" in html and "nox -s bench" in html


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
    assert runs[0]["file"] == "benchmarks.json"  # a name, never an absolute path
    html = write_performance(tmp_path, root=tmp_path).read_text(encoding="utf-8")  # by glob
    assert "None run" not in html and str(tmp_path) not in html
    for text in (
        "2026-01-01 00:00 on ci-box",
        "Test CPU",
        "CPython 3.11.7",
        "12.5",
        "&gt;= 10",
        "&lt;= 0.5",
        "n: 10000",
    ):
        assert text in html, text
    assert html.count(">yes<") == 1 and html.count(">no<") == 1


def test_performance_page_falls_back_to_the_repository_results(tmp_path: Path) -> None:
    """A report written elsewhere (reports-quick/) shows the last `nox -s bench` of reports/."""
    (tmp_path / "reports").mkdir()
    (tmp_path / "reports" / "benchmarks.json").write_text(json.dumps(BENCH), encoding="utf-8")
    html = write_performance(tmp_path / "reports-quick", root=tmp_path).read_text(encoding="utf-8")
    assert "ci-box" in html and "None run" not in html


# -- figure checks -------------------------------------------------------------------------


def _fig(**kw: object) -> tuple[object, object]:
    fig, ax = plt.subplots(figsize=(4, 3))
    ax.set(title="T", xlabel="time t (s)", ylabel="x (m)")
    return fig, ax


def test_a_legend_over_data_is_found() -> None:
    fig, ax = _fig()
    x = np.linspace(0, 1, 50)
    ax.plot(x, x, label="rising")
    ax.plot(x, 1 - x, label="falling")
    ax.legend(loc="center")
    problems = figure_problems(fig)
    assert len(problems) == 1 and "the legend covers data of line 'rising'" in problems[0]
    plt.close(fig)


def test_a_line_crossing_the_legend_between_two_vertices_is_found() -> None:
    fig, ax = _fig()
    ax.plot([0, 1], [0.5, 0.5], label="flat")  # two vertices, the segment passes the legend
    ax.plot([0, 1], [0, 1], alpha=0)
    ax.legend(loc="center")
    assert any("covers data of line 'flat'" in p for p in figure_problems(fig))
    plt.close(fig)


def test_a_legend_beside_the_data_is_fine() -> None:
    fig, ax = _fig()
    x = np.linspace(0, 1, 50)
    ax.plot(x, x**4, label="steep")
    ax.legend(loc="upper left")  # the curve stays near zero on the left
    assert figure_problems(fig) == []
    ax.get_legend().remove()
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0))  # outside the axes
    assert figure_problems(fig) == []
    plt.close(fig)


def test_scatter_points_and_bars_under_a_legend_are_found() -> None:
    fig, ax = _fig()
    ax.scatter([0.5], [0.5], label="point")
    ax.set(xlim=(0, 1), ylim=(0, 1))
    ax.legend(loc="center")
    assert any("points 'point'" in p for p in figure_problems(fig))
    plt.close(fig)
    fig, ax = _fig()
    ax.bar([0, 1, 2], [1, 2, 3], label="bars")
    ax.legend(loc="upper right")
    assert any("covers data of bar" in p for p in figure_problems(fig))
    plt.close(fig)


@pytest.mark.parametrize(
    ("label", "ok"),
    [("time t (s)", True), ("x [m]", True), ("ratio (-)", True), ("time t", False), ("", False),
     ("()", False)],
)
def test_axis_labels_need_units(label: str, ok: bool) -> None:
    fig, ax = _fig()
    ax.plot([0, 1], [0, 1])
    ax.set_xlabel(label)
    problems = figure_problems(fig)
    assert (problems == []) is ok, problems
    plt.close(fig)


def test_shared_axes_without_tick_labels_need_no_label() -> None:
    fig, (a, b) = plt.subplots(2, 1, sharex=True)
    for ax in (a, b):
        ax.plot([0, 1], [0, 1])
        ax.set(title="panel", ylabel="x (m)")
    b.set_xlabel("time t (s)")
    assert figure_problems(fig) == []
    plt.close(fig)


def test_an_inset_shares_the_parent_units_and_title() -> None:
    fig, ax = _fig()
    ax.plot([0, 1], [0, 1])
    from mpl_toolkits.axes_grid1.inset_locator import inset_axes

    inset = inset_axes(ax, width="30%", height="30%", loc="lower right")  # a figure axes
    inset.plot([0, 1], [0, 1])
    assert inset in fig.axes and figure_problems(fig) == []
    side = fig.add_axes((0.92, 0.1, 0.05, 0.3))  # beside, not inside: a panel of its own
    side.plot([0, 1], [0, 1])
    assert any("axes 3" in p for p in figure_problems(fig))
    plt.close(fig)


def test_titles_small_text_and_unplotted_values() -> None:
    fig, ax = plt.subplots()
    ax.plot([0, 1, 2], [0, math.inf, 1], label="with inf")
    ax.set(xlabel="agents N (-)", ylabel="rate (1/s)")
    ax.tick_params(labelsize=MIN_FONT_PT - 1)
    problems = figure_problems(fig, caption="rates")
    assert any("no title" in p for p in problems)
    assert any(f"under {MIN_FONT_PT} pt" in p for p in problems)
    assert any("1 inf/NaN value(s) that are not drawn" in p for p in problems)
    fig.suptitle("Rates")
    ax.tick_params(labelsize=10)
    assert figure_problems(fig, caption="N = 50 is not plotted: the rate is infinite") == []
    plt.close(fig)


def test_add_figure_refuses_a_figure_with_problems(tmp_path: Path) -> None:
    ledger = make_ledger(tmp_path)
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    with pytest.raises(ValueError, match=r"figure 'bad' is refused: the x axis of 'axes 1' has no"):
        ledger.add_figure("bad", fig, "caption")
    assert "bad" not in ledger.figures and not plt.fignum_exists(fig.number)
    assert ledger.figures["second"].checked
    assert not ledger.add_figure("svg", "<svg></svg>", "an SVG string is stored as it is").checked
    with pytest.raises(ValueError, match="needs a caption"):
        ledger.add_figure("bare", "<svg></svg>", " ")
    page = write_paper_report(ledger, make_provenance(), tmp_path / "out").read_text()
    fig = page[page.index('<figure id="fig-svg"') :]
    assert ">not checked</span>" in fig[: fig.index("</figure>")]
    summary = json.loads((tmp_path / "out" / "demo" / "summary.json").read_text())
    assert summary["figures"]["svg"] == {"checked": False}
    assert summary["figures"]["second"] == {"checked": True}


# -- derivations ---------------------------------------------------------------------------


def test_derivation_headings_get_anchors() -> None:
    d = render_derivations("# A\n\n## Step (39): why\n\ntext *em*\n")
    assert d.headings == ((1, "A", "deriv-a"), (2, "Step (39): why", "deriv-step-39-why"))
    assert '<h2 id="deriv-step-39-why">' in d.html and "<em>em</em>" in d.html
    assert heading_anchor("!!!") == "deriv-section"


# -- formatting ----------------------------------------------------------------------------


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
