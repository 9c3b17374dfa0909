"""The generated reports render and read well in a real browser (headless Chromium), from disk.

Two sets of pages are checked: the reports of every paper (``reproduce --quick`` without
properties, into ``tmp_path``) and the synthetic ``demo`` report of ``tests/test_report.py``
(every part of a page, fast).  Each page is opened with ``file://``; a copy of it with a
small measuring script (the reports themselves have none) reports, after layout:

* the findings (``#summary``) end within the first 1000 px at 1400 px width;
* every in-page link (table of contents, figure thumbnails, back links) names an existing id,
  and every image (figure thumbnails) loaded;
* every claim card has a non-empty headline;
* with every ``<details>`` collapsed, a paper page is at most 8000 px tall at 1400 px;
* at 1024 px no page scrolls horizontally.

A screenshot of the first screen (1400 x 1000) of each page is saved under ``tmp_path`` and
copied to ``reports/screenshots/`` when that folder is writable (to look at them).

Skipped -- with the reason -- only if no Chromium binary exists.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
from pathlib import Path
from typing import Any

import matplotlib
import matplotlib.image
import numpy as np
import pytest

from consensus_verify.runner import discover_papers, reproduce

matplotlib.use("Agg")

REPO = Path(__file__).resolve().parents[1]
CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
]
WIDE, NARROW, SCREEN = 1400, 1024, 1000
MAX_PAPER_HEIGHT = 8000
SUMMARY_WITHIN = 1000


def find_browser() -> str | None:
    """A Chromium binary: $CHROMIUM, then /usr/bin/chromium, then the usual names on PATH."""
    env = os.environ.get("CHROMIUM")
    if env and Path(env).is_file():
        return env
    if Path("/usr/bin/chromium").is_file():
        return "/usr/bin/chromium"
    for name in CANDIDATES:
        found = shutil.which(name)
        if found:
            return found
    return None


BROWSER = find_browser()

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(
        BROWSER is None,
        reason="no Chromium binary ($CHROMIUM, /usr/bin/chromium, or "
        + ", ".join(CANDIDATES)
        + " on PATH); install Debian's chromium (apt-get install chromium) to run this test",
    ),
]

#: Injected into a copy of a page: collapse every <details>, measure, write the result as JSON.
MEASURE = """<script>
window.addEventListener("load", () => {
  document.querySelectorAll("details").forEach((d) => { d.open = false; });
  const de = document.documentElement;
  const ids = (sel) => [...document.querySelectorAll(sel)];
  const summary = document.getElementById("summary");
  const r = {
    height: Math.max(de.scrollHeight, document.body.scrollHeight),
    scrollWidth: de.scrollWidth,
    clientWidth: de.clientWidth,
    summaryBottom: summary ? summary.getBoundingClientRect().bottom + window.scrollY : null,
    tocLinks: ids("nav.toc a").length,
    badAnchors: ids('a[href^="#"]').map((a) => a.getAttribute("href").slice(1))
      .filter((id) => id && !document.getElementById(decodeURIComponent(id))),
    claims: ids("article.claim").length,
    noHeadline: ids("article.claim").filter((a) => {
      const h = a.querySelector(".headline");
      return !(h && h.textContent.trim());
    }).map((a) => a.id),
    images: ids("img").length,
    brokenImages: ids("img").filter((i) => !(i.complete && i.naturalWidth > 0))
      .map((i) => i.getAttribute("src")),
    wide: ids("body *").filter((e) => e.getBoundingClientRect().right > de.clientWidth + 1)
      .slice(0, 5).map((e) => e.tagName + "." + e.className),
  };
  const pre = document.createElement("pre");
  pre.id = "__metrics";
  pre.textContent = JSON.stringify(r);
  document.body.appendChild(pre);
});
</script>"""


def chromium(args: list[str], profile: Path) -> subprocess.CompletedProcess[str]:
    assert BROWSER is not None
    profile.mkdir(parents=True, exist_ok=True)
    return subprocess.run(
        [BROWSER, *FLAGS, f"--user-data-dir={profile}", *args],
        capture_output=True,
        text=True,
        timeout=180,
        stdin=subprocess.DEVNULL,
    )


def measure(page: Path, width: int, profile: Path) -> dict[str, Any]:
    """Lay ``page`` out at ``width`` px in Chromium and return the measurements of MEASURE."""
    probe = page.with_name(f".measure-{width}-{page.name}")
    html = page.read_text(encoding="utf-8")
    probe.write_text(html.replace("</body>", MEASURE + "</body>"), encoding="utf-8")
    try:
        result = chromium(
            [f"--window-size={width},{SCREEN}", "--virtual-time-budget=15000", "--dump-dom",
             probe.as_uri()],
            profile,
        )
    finally:
        probe.unlink()
    m = re.search(r'<pre id="__metrics">(.*?)</pre>', result.stdout, re.S)
    assert m, f"{page}: no measurement; stderr: {result.stderr[-2000:]}"
    data: dict[str, Any] = json.loads(m.group(1).replace("&amp;", "&").replace("&lt;", "<")
                                      .replace("&gt;", ">").replace("&quot;", '"'))
    return data


def pages(report_dir: Path, papers: list[str]) -> list[tuple[str, Path]]:
    found = [("index", report_dir / "index.html"), ("performance", report_dir / "performance.html")]
    found += [(p, report_dir / p / "index.html") for p in papers]
    return found


@pytest.fixture(scope="module")
def paper_reports(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("browser") / "reports"
    runs = reproduce(root=REPO, out=out, quick=True, properties=False, progress=lambda m: None)
    errors = {r.spec.id: r.error for r in runs if r.error}
    assert not errors, errors
    return out


@pytest.fixture(scope="module")
def demo_report(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from test_report import make_report

    return make_report(tmp_path_factory.mktemp("demo"))


def check_pages(report_dir: Path, papers: list[str], tmp_path: Path, tag: str) -> None:
    problems: list[str] = []
    for name, page in pages(report_dir, papers):
        wide = measure(page, WIDE, tmp_path / f"profile-{tag}-{name}")
        narrow = measure(page, NARROW, tmp_path / f"profile-{tag}-{name}-n")
        if wide["badAnchors"]:
            problems.append(f"{name}: links to missing anchors {wide['badAnchors'][:5]}")
        if wide["brokenImages"]:
            problems.append(f"{name}: images that do not load {wide['brokenImages'][:5]}")
        if narrow["scrollWidth"] > narrow["clientWidth"]:
            problems.append(
                f"{name}: scrolls horizontally at {NARROW} px ({narrow['scrollWidth']} > "
                f"{narrow['clientWidth']}; widest: {narrow['wide']})"
            )
        if name in papers:
            if wide["summaryBottom"] is None or wide["summaryBottom"] > SUMMARY_WITHIN:
                problems.append(f"{name}: the findings end at {wide['summaryBottom']} px")
            if wide["tocLinks"] < 5:
                problems.append(f"{name}: table of contents has {wide['tocLinks']} links")
            if wide["noHeadline"] or wide["claims"] == 0:
                problems.append(f"{name}: claims without headline {wide['noHeadline']}")
            if wide["height"] > MAX_PAPER_HEIGHT:
                problems.append(f"{name}: {wide['height']} px tall at {WIDE} px (collapsed)")
            print(f"{tag}/{name}: {wide['height']} px tall at {WIDE} px, {narrow['height']} px at "
                  f"{NARROW} px; findings end at {wide['summaryBottom']:.0f} px; "
                  f"{wide['claims']} claims, {wide['images']} images")
    assert not problems, "\n".join(problems)


def screenshots(report_dir: Path, papers: list[str], tmp_path: Path, tag: str) -> None:
    shots = tmp_path / "screenshots"
    shots.mkdir(exist_ok=True)
    for name, page in pages(report_dir, papers):
        png = shots / f"{tag}-{name}.png"
        result = chromium(
            [f"--screenshot={png}", f"--window-size={WIDE},{SCREEN}", page.as_uri()],
            tmp_path / f"profile-shot-{tag}-{name}",
        )
        assert png.is_file(), f"{name}: no screenshot; stderr: {result.stderr[-2000:]}"
        assert _png_size(png) == (WIDE, SCREEN)
        pixels = matplotlib.image.imread(png)[..., :3]
        # a rendered page has text and borders: not a single colour
        assert float(np.std(pixels)) > 0.02, f"{name}: screenshot looks blank"
        dark = float(np.mean(pixels.mean(axis=-1) < 0.5))
        assert dark > 0.002, f"{name}: almost no dark pixels (no text?)"
    keep = REPO / "reports" / "screenshots"
    try:
        keep.mkdir(parents=True, exist_ok=True)
        for png in shots.glob(f"{tag}-*.png"):
            shutil.copy2(png, keep / png.name)
    except OSError:
        pass  # a read-only checkout: the screenshots stay under tmp_path


def _png_size(path: Path) -> tuple[int, int]:
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")


def test_demo_pages_read_well(demo_report: Path, tmp_path: Path) -> None:
    check_pages(demo_report, ["demo"], tmp_path, "demo")
    screenshots(demo_report, ["demo"], tmp_path, "demo")


def test_every_report_figure_passed_the_figure_checks(paper_reports: Path) -> None:
    """Every figure of the papers' reports came as a matplotlib Figure and passed figure_lint.

    (No legend over data, units on every axis, a title, fonts >= 10 px, inf/NaN explained:
    ``Ledger.add_figure`` refuses a figure that fails; an SVG string cannot be checked.)
    """
    unchecked = {}
    for pid in discover_papers(REPO):
        summary = json.loads((paper_reports / pid / "summary.json").read_text(encoding="utf-8"))
        names = [n for n, f in summary["figures"].items() if not f["checked"]]
        if names:
            unchecked[pid] = names
    assert not unchecked, f"figures given as SVG strings, not checked: {unchecked}"


def test_paper_pages_read_well(paper_reports: Path, tmp_path: Path) -> None:
    papers = list(discover_papers(REPO))
    for pid in papers:
        spec = discover_papers(REPO)[pid]
        html = (paper_reports / pid / "index.html").read_text(encoding="utf-8")
        assert html.count('<article class="claim"') == len(spec.claims), pid
    check_pages(paper_reports, papers, tmp_path, "paper")
    screenshots(paper_reports, papers, tmp_path, "paper")


def test_paper_reports_refer_only_to_the_repository(paper_reports: Path) -> None:
    """No notes outside the repository, absolute paths or missing source texts in the reports."""
    from test_references import repository_names, scan_report

    problems = scan_report(paper_reports, repository_names())
    assert not problems, "\n".join(problems[:40])


BAD_PAGE = """<!DOCTYPE html><html><head><meta charset="utf-8"></head><body>
<div style="height: 1200px">spacer</div>
<section id="summary"><nav class="toc"><a href="#a">a</a><a href="#b">b</a><a href="#c">c</a>
<a href="#d">d</a><a href="#nowhere">missing</a></nav></section>
<span id="a"></span><span id="b"></span><span id="c"></span><span id="d"></span>
<article class="claim" id="claim-x"><span class="headline"> </span></article>
<img src="figures/missing.svg" alt="gone">
<table style="width: 2000px"><tr><td>wide</td></tr></table>
<details><summary>collapsed</summary><div style="height: 20000px"></div></details>
<div style="height: 8000px">tall</div>
</body></html>"""


def test_the_measurements_catch_a_bad_page(tmp_path: Path) -> None:
    """Each check of check_pages fails on a page built to violate it."""
    out = tmp_path / "bad"
    (out / "bad").mkdir(parents=True)
    (out / "bad" / "index.html").write_text(BAD_PAGE, encoding="utf-8")
    for name in ("index.html", "performance.html"):
        (out / name).write_text("<!DOCTYPE html><html><body><p>ok</p></body></html>",
                                encoding="utf-8")
    with pytest.raises(AssertionError) as info:
        check_pages(out, ["bad"], tmp_path, "bad")
    text = str(info.value)
    for expected in ("links to missing anchors ['nowhere']", "images that do not load",
                     "scrolls horizontally at 1024 px", "the findings end at",
                     "claims without headline ['claim-x']", "px tall at 1400 px (collapsed)"):
        assert expected in text, expected
    assert "20000" not in text  # collapsed details do not count


def _pdf_pages(path: Path) -> int:
    return len(re.findall(rb"/Type\s*/Page[^s]", path.read_bytes()))


def test_print_expands_the_collapsed_evidence(demo_report: Path, tmp_path: Path) -> None:
    """The print stylesheet opens every <details>: the printout is longer than without it."""
    page = demo_report / "demo" / "index.html"
    html = page.read_text(encoding="utf-8")
    rule = "details::details-content { content-visibility: visible; display: block; }"
    assert rule in html
    bare = page.with_name("bare.html")
    bare.write_text(html.replace(rule, ""), encoding="utf-8")
    counts = []
    for source in (page, bare):
        pdf = tmp_path / f"{source.stem}.pdf"
        chromium(["--no-pdf-header-footer", f"--print-to-pdf={pdf}", source.as_uri()],
                 tmp_path / f"profile-print-{source.stem}")
        assert pdf.is_file(), f"no PDF printed from {source.name}"
        counts.append(_pdf_pages(pdf))
    assert counts[0] > counts[1] >= 1, counts
