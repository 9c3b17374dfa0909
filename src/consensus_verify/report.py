"""The HTML report: one static page per paper, an index and a performance page.

Everything is rendered with jinja2 from the templates in
``consensus_verify/templates/*.j2`` into plain HTML with inline CSS and inline
SVG figures: no JavaScript, no external resources, so a report opens from disk
(``file://``) on any machine and can be archived as a folder.

Layout of an output folder ``<out>/``::

    index.html              papers, verdict counts, links
    performance.html        benchmark ratios and targets (or "no benchmark run yet")
    <paper>/index.html      claims, figures, property checks, reconstruction, provenance
    <paper>/claims.json     the claims as data (:meth:`Ledger.write_json`)
    <paper>/provenance.json commit, date, seeds, versions, machine
    <paper>/properties.json the property checks as data
    <paper>/summary.json    what the index shows (verdict counts, property counts, errors)
    <paper>/figures/*.svg   each figure as a file as well

The page of a paper is rendered from the same JSON-ready dicts that are written
to ``claims.json``, so the HTML and the data cannot disagree.

Benchmark results (``pytest-benchmark --benchmark-json``) are shown on the
performance page.  A benchmark states a speed target through its ``extra_info``:
``ratio`` (measured), ``target`` and optionally ``comparison`` (``">="``, the
default: the ratio must reach the target, or ``"<="``) and ``description``;
``versions`` (a dict) at the top level of the JSON, or in ``extra_info``, is
shown as well.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

import jinja2
from markupsafe import Markup

from .claims import (
    Ledger,
    PaperSpec,
    ReconstructionStatus,
    Tolerance,
    Verdict,
    to_jsonable,
)
from .provenance import Provenance

__all__ = [
    "VERDICT_COLOURS",
    "format_value",
    "scope_svg_ids",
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
    Verdict.CONSISTENT.value: "#dcedc8",
    Verdict.DEVIATES.value: "#ffe0b2",
    Verdict.NOT_REPRODUCIBLE.value: "#e1d5f0",
    Verdict.FLAW.value: "#ffcdd2",
    Verdict.NOT_CHECKED.value: "#e0e0e0",
    "not recorded": "#ffffff",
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
        env.filters["outcome_colour"] = lambda v: OUTCOME_COLOURS.get(str(v), "#ffffff")
        env.filters["seconds"] = _format_seconds
        env.filters["wbr"] = _word_breaks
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
    """Escape ``text`` and allow line breaks after ``_``, ``.`` and ``-`` (long identifiers)."""
    escaped = str(Markup.escape(str(text)))
    return Markup(re.sub(r"([_.\-])", r"\1<wbr>", escaped))  # noqa: S704


_ID_RE = re.compile(r'\bid="([^"]+)"')


def scope_svg_ids(svg: str, prefix: str) -> str:
    """Prefix every ``id`` of an SVG (and the references to it) with ``prefix``.

    Several matplotlib SVGs inlined in one HTML page would otherwise share ids
    (clip paths, glyphs, patches), and a reference ``url(#p1)`` would resolve to
    another figure's element.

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


def _strip_xml_prolog(svg: str) -> str:
    start = svg.find("<svg")
    return svg[start:] if start >= 0 else svg


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_-]+", "-", text).strip("-") or "x"


# -- a paper's page ------------------------------------------------------------------------


def _claim_rows(ledger: Ledger) -> list[dict[str, Any]]:
    """One row per published claim, in published order; unrecorded claims are marked."""
    rows = []
    recorded = {c["id"]: c for c in ledger.claims_as_data()}
    for spec in ledger.spec.claims:
        row = recorded.get(spec.id)
        if row is None:
            row = {
                "id": spec.id,
                "paper": spec.paper,
                "where": spec.where,
                "statement": spec.statement,
                "published": None
                if spec.published is None
                else to_jsonable(asdict(spec.published)),
                "method": "",
                "computed": None,
                "headline": "not recorded: the reproduction did not record this claim",
                "inputs": {},
                "independent": None,
                "tolerance": None,
                "verdict": "not recorded",
                "explanation": "The reproduction did not record this claim.",
                "evidence": {"numbers": {}, "figures": [], "text": ""},
            }
        row = dict(row)
        tol = row.get("tolerance")
        row["tolerance_text"] = Tolerance(**tol).describe() if tol else ""
        rows.append(row)
    return rows


def _reconstruction(spec: PaperSpec) -> tuple[list[dict[str, str]], dict[str, int]]:
    items = [{"item": r.item, "status": r.status.value, "how": r.how} for r in spec.reconstruction]
    counts = {s.value: 0 for s in ReconstructionStatus}
    for r in spec.reconstruction:
        counts[r.status.value] += 1
    return items, counts


def _property_counts(checks: Iterable[Any]) -> dict[str, int]:
    counts: dict[str, int] = {}
    for c in checks:
        counts[c.outcome] = counts.get(c.outcome, 0) + 1
    return counts


def render_paper(ledger: Ledger, provenance: Provenance, *, error: str | None = None) -> str:
    """The HTML page of one paper (a string); see :func:`write_paper_report` for the files."""
    spec = ledger.spec
    figures = [
        {
            "name": f.name,
            "anchor": f"fig-{_slug(f.name)}",
            "caption": f.caption,
            "svg": Markup(scope_svg_ids(_strip_xml_prolog(f.svg), f"f{i}-")),  # noqa: S704
        }
        for i, f in enumerate(ledger.figures.values(), start=1)
    ]
    recon, recon_counts = _reconstruction(spec)
    return (
        _env()
        .get_template("paper.html.j2")
        .render(
            spec=spec,
            claims=_claim_rows(ledger),
            verdict_counts=ledger.verdict_counts(),
            figures=figures,
            figure_anchor={f["name"]: f["anchor"] for f in figures},
            properties=[asdict(p) for p in ledger.properties],
            property_counts=_property_counts(ledger.properties),
            reconstruction=recon,
            reconstruction_counts=recon_counts,
            provenance=provenance.as_dict(),
            notes=ledger.notes,
            error=error,
            verdicts=[v.value for v in Verdict],
        )
    )


def write_paper_report(
    ledger: Ledger, provenance: Provenance, out_dir: str | Path, *, error: str | None = None
) -> Path:
    """Write ``<out_dir>/<paper>/`` (HTML, claims/provenance/properties/summary JSON, SVGs).

    Returns the path of the HTML page.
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
    fig_dir = paper_dir / "figures"
    if ledger.figures:
        fig_dir.mkdir(exist_ok=True)
        for fig in ledger.figures.values():
            (fig_dir / f"{_slug(fig.name)}.svg").write_text(fig.svg, encoding="utf-8")
    summary = {
        "paper": ledger.spec.id,
        "title": ledger.spec.title,
        "authors": ledger.spec.authors,
        "claims": len(ledger.spec.claims),
        "recorded": len(ledger.claims),
        "verdicts": ledger.verdict_counts(),
        "properties": _property_counts(ledger.properties),
        "error": error,
        "date": provenance.date,
        "commit": provenance.commit,
        "dirty": provenance.dirty,
        "quick": provenance.quick,
        "wall_time": provenance.wall_time,
    }
    _write_json(paper_dir / "summary.json", summary)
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
                "properties": {},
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
        ),
        encoding="utf-8",
    )
    return page


# -- the performance page ------------------------------------------------------------------


def load_benchmarks(paths: Sequence[str | Path]) -> list[dict[str, Any]]:
    """Read pytest-benchmark JSON files into the rows of the performance page.

    Raises ``ValueError`` naming the file if it is not valid benchmark JSON.
    """
    runs = []
    for path in paths:
        p = Path(path)
        try:
            data = json.loads(p.read_text(encoding="utf-8"))
        except json.JSONDecodeError as exc:
            raise ValueError(f"{p} is not valid JSON: {exc}") from exc
        if not isinstance(data, dict) or not isinstance(data.get("benchmarks"), list):
            raise ValueError(f"{p} is not pytest-benchmark JSON (no 'benchmarks' list)")
        machine = data.get("machine_info", {}) or {}
        cpu = machine.get("cpu", {}) or {}
        commit = data.get("commit_info", {}) or {}
        versions = dict(data.get("versions", {}) or {})
        rows = []
        for b in data["benchmarks"]:
            stats = b.get("stats", {}) or {}
            extra = dict(b.get("extra_info", {}) or {})
            versions.update(extra.pop("versions", {}) or {})
            ratio, target = extra.pop("ratio", None), extra.pop("target", None)
            comparison = str(extra.pop("comparison", ">="))
            meets = None
            if isinstance(ratio, int | float) and isinstance(target, int | float):
                meets = ratio >= target if comparison == ">=" else ratio <= target
            rows.append(
                {
                    "name": b.get("fullname") or b.get("name", "?"),
                    "group": b.get("group"),
                    "description": extra.pop("description", ""),
                    "mean": stats.get("mean"),
                    "median": stats.get("median"),
                    "min": stats.get("min"),
                    "rounds": stats.get("rounds"),
                    "ratio": ratio,
                    "target": target,
                    "comparison": comparison,
                    "meets": meets,
                    "extra": extra,
                }
            )
        runs.append(
            {
                "file": str(p),
                "datetime": data.get("datetime"),
                "machine": {
                    "node": machine.get("node"),
                    "processor": cpu.get("brand_raw") or machine.get("processor"),
                    "cpu_count": cpu.get("count"),
                    "system": " ".join(
                        str(machine.get(k, "")) for k in ("system", "release", "machine")
                    ).strip(),
                    "python": " ".join(
                        str(machine.get(k, "")) for k in ("python_implementation", "python_version")
                    ).strip(),
                },
                "commit": {"id": commit.get("id"), "dirty": commit.get("dirty")},
                "pytest_benchmark": data.get("version"),
                "versions": versions,
                "benchmarks": rows,
            }
        )
    return runs


def render_performance(runs: Sequence[Mapping[str, Any]]) -> str:
    """The performance page (a string) for the output of :func:`load_benchmarks`."""
    return _env().get_template("performance.html.j2").render(runs=list(runs))


def write_performance(out_dir: str | Path, bench: Sequence[str | Path] = ()) -> Path:
    """Write ``<out_dir>/performance.html``.

    Shows the benchmark JSON files ``bench``; without any, every
    ``<out_dir>/benchmark*.json`` that exists; with none, "no benchmark run yet".
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = [Path(b) for b in bench] or sorted(out.glob("benchmark*.json"))
    page = out / "performance.html"
    page.write_text(render_performance(load_benchmarks(paths)), encoding="utf-8")
    return page
