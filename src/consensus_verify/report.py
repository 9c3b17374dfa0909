"""The HTML report: one static page per paper, an index and a performance page.

Everything is rendered with jinja2 from the templates in
``consensus_verify/templates/*.j2`` into plain HTML with inline CSS: no
JavaScript, no external resources, so a report opens from disk (``file://``)
on any machine and can be archived as a folder.

A paper's page reads top-down the way a reviewer does: the **findings** first
(verdict counts, each flaw in one sentence with its witness, the main published
numbers beside the suite's, coverage, a table of contents), then one card per
claim (a one-line headline, input badges, independence, robustness,
certificate, the evidence collapsed in ``<details>``, figure thumbnails), the
figures (each linking back to its claims), the property checks grouped by the
equation or proof step they guard, coverage, reconstruction, the derivations
appendix (``reproductions/<paper>/derivations.md``) and the provenance.

Layout of an output folder ``<out>/``::

    index.html              one line per paper in words; what the verdicts mean
    performance.html        the last benchmark results (or how to run them)
    <paper>/index.html      the paper's page
    <paper>/claims.json     the claims as data (:meth:`Ledger.document`)
    <paper>/provenance.json commit, date, seeds, versions, machine, timings
    <paper>/properties.json the property checks as data
    <paper>/summary.json    what the index shows
    <paper>/figures/*.svg   each figure (the page shows them from here)

The page is rendered from the same JSON-ready dicts that are written to
``claims.json``, so the HTML and the data cannot disagree.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable, Mapping
from dataclasses import asdict
from pathlib import Path
from typing import Any

import jinja2
from markupsafe import Markup

from .claims import (
    INVENTORY_KINDS,
    Ledger,
    PaperSpec,
    PropertyCheck,
    ReconstructionStatus,
    Tolerance,
    Verdict,
    to_jsonable,
)
from .provenance import Provenance
from .report_derivations import Derivations, load_derivations
from .report_performance import load_benchmarks, render_performance, write_performance

__all__ = [
    "VERDICT_COLOURS",
    "STATUS_COLOURS",
    "format_value",
    "scope_svg_ids",
    "verdict_words",
    "render_paper",
    "write_paper_report",
    "write_index",
    "render_performance",
    "write_performance",
    "load_benchmarks",
]

#: Background colours of the verdicts (also explained in reports/README.md).
VERDICT_COLOURS: dict[str, str] = {
    Verdict.REPRODUCED.value: "#c8e6c9",
    Verdict.CONSISTENT.value: "#e6f0c2",
    Verdict.DEVIATES.value: "#ffe0b2",
    Verdict.NOT_REPRODUCIBLE.value: "#e1d5f0",
    Verdict.FLAW.value: "#ffcdd2",
    Verdict.NOT_CHECKED.value: "#e0e0e0",
    "not recorded": "#ffffff",
}

#: Colours of the input badges (reconstruction status of what a claim rests on).
STATUS_COLOURS: dict[str, str] = {
    ReconstructionStatus.VERBATIM.value: "#e3f2e3",
    ReconstructionStatus.STRUCTURE.value: "#e8f0fa",
    ReconstructionStatus.RECONSTRUCTED.value: "#dde8f7",
    ReconstructionStatus.GUESS.value: "#fff0c8",
    ReconstructionStatus.UNRECOVERABLE.value: "#f6d3d3",
}

OUTCOME_COLOURS: dict[str, str] = {
    "passed": "#c8e6c9",
    "failed": "#ffcdd2",
    "error": "#ffcdd2",
    "skipped": "#e0e0e0",
    "xfailed": "#e0e0e0",
    "xpassed": "#ffe0b2",
    "not run": "#ffffff",
}

#: How many claims the "main numbers" table shows when published.toml flags none as main.
MAIN_NUMBERS = 5

_ENV: jinja2.Environment | None = None


def _env() -> jinja2.Environment:
    global _ENV
    if _ENV is None:
        env = jinja2.Environment(
            loader=jinja2.PackageLoader("consensus_verify", "templates"),
            autoescape=True,
            undefined=jinja2.StrictUndefined,
            trim_blocks=True,
            lstrip_blocks=True,
            keep_trailing_newline=True,
        )
        env.filters["fmt"] = format_value
        env.filters["verdict_colour"] = lambda v: VERDICT_COLOURS.get(str(v), "#ffffff")
        env.filters["status_colour"] = lambda v: STATUS_COLOURS.get(str(v), "#ffffff")
        env.filters["outcome_colour"] = lambda v: OUTCOME_COLOURS.get(str(v), "#ffffff")
        env.filters["seconds"] = _format_seconds
        env.filters["wbr"] = _word_breaks
        env.filters["slug"] = _slug
        env.filters["percent"] = lambda x: f"{100 * float(x):.0f} %"
        env.filters["unprefix"] = _unprefix
        env.filters["by_status"] = _by_status
        env.filters["first_sentence"] = _first_sentence
        _ENV = env
    return _ENV


# -- formatting ----------------------------------------------------------------------------


def format_value(value: Any, digits: int = 6) -> str:
    """A compact, human-readable rendering of a (JSON-ready) value.

    Floats get ``digits`` significant digits, integers stay exact, nested lists
    keep their brackets, ``{"re", "im"}`` dicts print as complex numbers.

    >>> format_value([5.000000000000002, 5, 4.999999999999998])
    '[5, 5, 5]'
    >>> format_value({"re": 1.0, "im": -2.0})
    '1-2j'
    >>> format_value(None)
    '—'
    """
    if value is None:
        return "—"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            return str(value)
        return f"{value:.{digits}g}"
    if isinstance(value, complex):
        return f"{value.real:.{digits}g}{value.imag:+.{digits}g}j"
    if isinstance(value, Mapping):
        if set(value) == {"re", "im"}:
            return format_value(complex(float(value["re"]), float(value["im"])), digits)
        inner = ", ".join(f"{k}: {format_value(v, digits)}" for k, v in value.items())
        return "{" + inner + "}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(format_value(v, digits) for v in value) + "]"
    if hasattr(value, "tolist"):
        return format_value(value.tolist(), digits)
    return str(value)


def _format_seconds(value: Any) -> str:
    if value is None:
        return "—"
    v = float(value)
    if v < 1e-6:
        return f"{v * 1e9:.3g} ns"
    if v < 1e-3:
        return f"{v * 1e6:.3g} µs"
    if v < 1:
        return f"{v * 1e3:.3g} ms"
    if v < 120:
        return f"{v:.1f} s"
    return f"{v / 60:.1f} min"


def _word_breaks(text: Any) -> Markup:
    """Escape ``text`` and allow line breaks after ``_``, ``.``, ``-`` and ``/`` (identifiers)."""
    escaped = str(Markup.escape(str(text)))
    return Markup(re.sub(r"([_.\-/])", r"\1<wbr>", escaped))  # noqa: S704


_ID_RE = re.compile(r'\bid="([^"]+)"')


def scope_svg_ids(svg: str, prefix: str) -> str:
    """Prefix every ``id`` of an SVG (and the references to it) with ``prefix``.

    Several SVGs inlined in one HTML page would otherwise share ids (clip paths,
    glyphs, patches), and a reference ``url(#p1)`` would resolve to another
    figure's element.

    >>> scope_svg_ids('<svg><clipPath id="c"/><g clip-path="url(#c)"/></svg>', "f1-")
    '<svg><clipPath id="f1-c"/><g clip-path="url(#f1-c)"/></svg>'
    """
    ids = set(_ID_RE.findall(svg))
    if not ids:
        return svg
    pattern = re.compile(
        r'(\bid="|href="#|url\(#)('
        + "|".join(re.escape(i) for i in sorted(ids, key=len)[::-1])
        + r')(?=["\)])'
    )
    return pattern.sub(lambda m: f"{m.group(1)}{prefix}{m.group(2)}", svg)


def _unprefix(headline: str, verdict: str) -> str:
    """The headline without a leading ``"<verdict>: "`` (the card shows the verdict as a badge)."""
    prefix = f"{verdict}: "
    return headline[len(prefix):] if headline.startswith(prefix) else headline


def _by_status(inputs: Mapping[str, str]) -> list[tuple[str, list[str]]]:
    """The input names per reconstruction status, in the order of :class:`ReconstructionStatus`."""
    out = []
    for status in ReconstructionStatus:
        names = [n for n, s in inputs.items() if s == status.value]
        if names:
            out.append((status.value, names))
    return out


def _first_sentence(text: str) -> str:
    """The first sentence of a caption (up to the first '. ' after 20 characters)."""
    m = re.search(r"(?<=[.;:])\s", text[20:])
    return text if m is None else text[: 20 + m.start()]


def _slug(text: Any) -> str:
    return re.sub(r"[^A-Za-z0-9_-]+", "-", str(text)).strip("-") or "x"


_WORDS = {
    Verdict.FLAW.value: ("flaw", "flaws"),
    Verdict.REPRODUCED.value: ("independent reproduction", "independent reproductions"),
    Verdict.CONSISTENT.value: ("consistent", "consistent"),
    Verdict.DEVIATES.value: ("deviates", "deviate"),
    Verdict.NOT_REPRODUCIBLE.value: ("not reproducible", "not reproducible"),
    Verdict.NOT_CHECKED.value: ("not checked", "not checked"),
}


def verdict_words(counts: Mapping[str, int]) -> str:
    """The verdict counts in words, flaws first.

    >>> verdict_words({"flaw": 5, "reproduced": 6, "consistent": 4, "deviates": 1})
    '5 flaws, 6 independent reproductions, 4 consistent, 1 deviates'
    """
    parts = []
    for verdict, (one, many) in _WORDS.items():
        n = int(counts.get(verdict, 0))
        if n:
            parts.append(f"{n} {one if n == 1 else many}")
    return ", ".join(parts) or "no claims recorded"


# -- a paper's page ------------------------------------------------------------------------


def _unrecorded_row(spec: Any) -> dict[str, Any]:
    return {
        "id": spec.id,
        "where": spec.where,
        "statement": spec.statement,
        "covers": list(spec.covers),
        "inputs": {},
        "independent": None,
        "fitted": None,
        "verdict": "not recorded",
        "headline": "not recorded: the reproduction stopped before this claim",
        "published": None if spec.published is None else to_jsonable(asdict(spec.published)),
        "computed": None,
        "tolerance": None,
        "predicate": None,
        "slack": None,
        "robustness": None,
        "witness": None,
        "certificate": None,
        "method": "",
        "explanation": "The reproduction did not record this claim.",
        "evidence": {"numbers": {}, "figures": [], "text": ""},
    }


def _claim_rows(ledger: Ledger, figure_files: Mapping[str, str]) -> list[dict[str, Any]]:
    """One row per published claim, in published order; unrecorded claims are marked."""
    recorded = {c["id"]: c for c in ledger.claims_as_data()}
    guards = _claim_property_groups(ledger.properties)
    rows = []
    for spec in ledger.spec.claims:
        row = dict(recorded.get(spec.id) or _unrecorded_row(spec))
        tol = row.get("tolerance")
        row["tolerance_text"] = Tolerance(**tol).describe() if tol else ""
        row["main"] = spec.main
        row["figure_links"] = [
            {"name": f, "anchor": f"fig-{_slug(f)}", "file": figure_files.get(f)}
            for f in row["evidence"]["figures"]
        ]
        row["guarded_by"] = guards.get(spec.id, [])
        rows.append(row)
    return rows


def _link_derivations(rows: list[dict[str, Any]], derivations: Derivations | None) -> None:
    """Give each claim the derivation sections its words name (``row["derivations"]``).

    A section is linked when its heading (at least 8 characters, "Fan et al.: ..." title
    excluded) appears in the claim's headline, explanation or evidence text.
    """
    headings = [] if derivations is None else [
        (text, anchor) for level, text, anchor in derivations.headings if level >= 2 and len(text) >= 8
    ]
    for row in rows:
        words = " ".join(
            [row.get("headline", ""), row.get("explanation", ""), row["evidence"].get("text", "")]
        ).lower()
        row["derivations"] = [
            {"text": text, "anchor": anchor} for text, anchor in headings if text.lower() in words
        ]


def _summary_view(rows: list[dict[str, Any]]) -> dict[str, Any]:
    flaws = [r for r in rows if r["verdict"] == Verdict.FLAW.value]
    numeric = [r for r in rows if r["published"] is not None and r["verdict"] != "not recorded"]
    main = [r for r in numeric if r["main"]] or numeric[:MAIN_NUMBERS]
    return {"flaws": flaws, "main_numbers": main}


def _group_key(check: PropertyCheck) -> str:
    """The step a check guards; without a ``guards`` marker, its test module."""
    if check.guards:
        return check.guards
    module = check.test.split("::", 1)[0]
    return f"{module} (step not named)"


def _claim_property_groups(checks: Iterable[PropertyCheck]) -> dict[str, list[dict[str, str]]]:
    out: dict[str, list[dict[str, str]]] = {}
    for c in checks:
        for cid in c.claims:
            groups = out.setdefault(cid, [])
            key = _group_key(c)
            if all(g["guards"] != key for g in groups):
                groups.append({"guards": key, "anchor": f"guards-{_slug(key)}"})
    return out


def _property_groups(checks: Iterable[PropertyCheck], claim_ids: set[str]) -> list[dict[str, Any]]:
    """The checks grouped by the equation / proof step they guard, flaw-exhibiting groups first."""
    groups: dict[str, dict[str, Any]] = {}
    for c in checks:
        key = _group_key(c)
        g = groups.setdefault(
            key,
            {"guards": key, "anchor": f"guards-{_slug(key)}", "checks": [], "claims": [],
             "counts": {}, "exhibits_flaw": False},
        )
        g["checks"].append(asdict(c))
        g["counts"][c.outcome] = g["counts"].get(c.outcome, 0) + 1
        g["exhibits_flaw"] = g["exhibits_flaw"] or c.exhibits_flaw
        for cid in c.claims:
            if cid not in g["claims"]:
                g["claims"].append(cid)
    out = list(groups.values())
    for g in out:
        g["known_claims"] = [cid for cid in g["claims"] if cid in claim_ids]
        g["ok"] = all(k in ("passed", "xfailed", "skipped") for k in g["counts"])
    out.sort(key=lambda g: (not g["exhibits_flaw"], g["guards"].endswith("(step not named)")))
    return out


def _reconstruction(spec: PaperSpec) -> tuple[list[dict[str, str]], dict[str, int]]:
    items = [{"item": r.item, "status": r.status.value, "how": r.how} for r in spec.reconstruction]
    counts = {s.value: 0 for s in ReconstructionStatus}
    for r in spec.reconstruction:
        counts[r.status.value] += 1
    return items, counts


def _coverage_view(ledger: Ledger) -> dict[str, Any] | None:
    cov = ledger.coverage()
    if not isinstance(cov, dict) or ledger.spec.inventory is None:
        return None
    items = {i.id: i for i in ledger.spec.inventory}
    uncovered = [asdict(items[i]) for i in cov["uncovered"]]
    not_checkable = [asdict(items[n["id"]]) for n in cov["not_checkable"]]
    return {**cov, "uncovered_items": uncovered, "not_checkable_items": not_checkable,
            "kinds": INVENTORY_KINDS}


def _property_counts(checks: Iterable[PropertyCheck]) -> dict[str, int]:
    counts: dict[str, int] = {}
    for c in checks:
        counts[c.outcome] = counts.get(c.outcome, 0) + 1
    return counts


def _figure_view(ledger: Ledger, rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    cited: dict[str, list[str]] = {}
    for r in rows:
        for f in r["evidence"]["figures"]:
            cited.setdefault(f, []).append(r["id"])
    return [
        {
            "name": f.name,
            "anchor": f"fig-{_slug(f.name)}",
            "file": f"figures/{_slug(f.name)}.svg",
            "caption": f.caption,
            "checked": f.checked,
            "claims": cited.get(f.name, []),
        }
        for f in ledger.figures.values()
    ]


def render_paper(ledger: Ledger, provenance: Provenance, *, error: str | None = None) -> str:
    """The HTML page of one paper (a string); see :func:`write_paper_report` for the files.

    Figures are shown from ``figures/<name>.svg`` beside the page (written by
    :func:`write_paper_report`).
    """
    spec = ledger.spec
    figure_files = {f.name: f"figures/{_slug(f.name)}.svg" for f in ledger.figures.values()}
    rows = _claim_rows(ledger, figure_files)
    derivations = load_derivations(spec.directory)
    _link_derivations(rows, derivations)
    recon, recon_counts = _reconstruction(spec)
    counts = ledger.verdict_counts()
    claim_ids = {c.id for c in spec.claims}
    return (
        _env()
        .get_template("paper.html.j2")
        .render(
            spec=spec,
            claims=rows,
            verdict_counts=counts,
            words=verdict_words(counts),
            summary=_summary_view(rows),
            changes=[asdict(c) for c in ledger.changes],
            verdict_of={r["id"]: r["verdict"] for r in rows},
            figures=_figure_view(ledger, rows),
            property_groups=_property_groups(ledger.properties, claim_ids),
            property_counts=_property_counts(ledger.properties),
            coverage=_coverage_view(ledger),
            reconstruction=recon,
            reconstruction_counts=recon_counts,
            derivations=derivations,
            provenance=provenance.as_dict(),
            notes=ledger.notes,
            error=error,
            verdicts=[v.value for v in Verdict],
        )
    )


def _summary_data(ledger: Ledger, provenance: Provenance, error: str | None) -> dict[str, Any]:
    counts = ledger.verdict_counts()
    cov = ledger.coverage()
    return {
        "paper": ledger.spec.id,
        "title": ledger.spec.title,
        "authors": ledger.spec.authors,
        "claims": len(ledger.spec.claims),
        "recorded": len(ledger.claims),
        "verdicts": counts,
        "words": verdict_words(counts),
        "coverage": cov,
        "properties": _property_counts(ledger.properties),
        "exhibits_flaw": sum(1 for p in ledger.properties if p.exhibits_flaw),
        "figures": {f.name: {"checked": f.checked} for f in ledger.figures.values()},
        "error": error,
        "date": provenance.date,
        "commit": provenance.commit,
        "dirty": provenance.dirty,
        "quick": provenance.quick,
        "wall_time": provenance.wall_time,
    }


def write_paper_report(
    ledger: Ledger, provenance: Provenance, out_dir: str | Path, *, error: str | None = None
) -> Path:
    """Write ``<out_dir>/<paper>/`` (HTML, claims/provenance/properties/summary JSON, SVGs).

    ``claims.json`` takes commit, seed, quick flag and versions from ``provenance``;
    the ledger's timings are merged into ``provenance.json`` only.  Returns the page's path.
    """
    paper_dir = Path(out_dir) / ledger.spec.id
    paper_dir.mkdir(parents=True, exist_ok=True)
    ledger.write_json(
        paper_dir / "claims.json",
        commit=provenance.commit,
        seed=provenance.base_seed,
        quick=provenance.quick,
        versions=provenance.versions,
    )
    _write_json(paper_dir / "provenance.json", {**provenance.as_dict(), "timings": ledger.timings})
    _write_json(paper_dir / "properties.json", [asdict(p) for p in ledger.properties])
    if ledger.figures:
        fig_dir = paper_dir / "figures"
        fig_dir.mkdir(exist_ok=True)
        for fig in ledger.figures.values():
            (fig_dir / f"{_slug(fig.name)}.svg").write_text(fig.svg, encoding="utf-8")
    _write_json(paper_dir / "summary.json", _summary_data(ledger, provenance, error))
    page = paper_dir / "index.html"
    page.write_text(render_paper(ledger, provenance, error=error), encoding="utf-8")
    return page


def _write_json(path: Path, data: Any) -> None:
    path.write_text(json.dumps(to_jsonable(data), indent=2), encoding="utf-8")


# -- the index -----------------------------------------------------------------------------


def write_index(out_dir: str | Path, papers: Mapping[str, PaperSpec] | None = None) -> Path:
    """Write ``<out_dir>/index.html`` from every ``<out_dir>/<paper>/summary.json``.

    ``papers`` (the known papers, e.g. :func:`consensus_verify.runner.discover_papers`)
    adds the papers that have no report yet, so the index lists everything.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows: dict[str, dict[str, Any]] = {}
    for summary_file in sorted(out.glob("*/summary.json")):
        data = json.loads(summary_file.read_text(encoding="utf-8"))
        data["link"] = f"{summary_file.parent.name}/index.html"
        data.setdefault("words", verdict_words(data.get("verdicts") or {}))
        data.setdefault("coverage", "unknown")
        rows[str(data["paper"])] = data
    for pid, spec in (papers or {}).items():
        rows.setdefault(
            pid,
            {
                "paper": pid,
                "title": spec.title,
                "authors": spec.authors,
                "claims": len(spec.claims),
                "recorded": 0,
                "verdicts": None,
                "words": "",
                "coverage": "unknown",
                "properties": {},
                "exhibits_flaw": 0,
                "error": None,
                "link": None,
                "date": None,
            },
        )
    page = out / "index.html"
    page.write_text(
        _env()
        .get_template("index.html.j2")
        .render(
            papers=[rows[k] for k in sorted(rows)],
            verdicts=[v.value for v in Verdict],
            statuses=[s.value for s in ReconstructionStatus],
        ),
        encoding="utf-8",
    )
    return page
