"""The generated report renders in a real browser (headless Chromium), from disk.

Generates the reports of every paper into ``tmp_path`` (quick, without properties), opens each
page with ``file://`` in headless Chromium, checks the rendered DOM (claims table, one row per
claim, SVG figures) and takes a 1280x1600 screenshot of each page, saved under ``tmp_path`` and
copied to ``reports/screenshots/`` when that folder is writable (to look at them).

Skipped -- with the reason -- only if no Chromium binary exists.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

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
WIDTH, HEIGHT = 1280, 1600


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


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("browser") / "reports"
    runs = reproduce(root=REPO, out=out, quick=True, properties=False, progress=lambda m: None)
    errors = {r.spec.id: r.error for r in runs if r.error}
    assert not errors, errors
    return out


def pages(report_dir: Path) -> list[tuple[str, Path]]:
    found = [("index", report_dir / "index.html"), ("performance", report_dir / "performance.html")]
    found += [(p, report_dir / p / "index.html") for p in discover_papers(REPO)]
    return found


def test_pages_render_with_claims_table_and_figures(report_dir: Path, tmp_path: Path) -> None:
    papers = discover_papers(REPO)
    for name, page in pages(report_dir):
        result = chromium(["--dump-dom", page.as_uri()], tmp_path / f"profile-{name}")
        dom = result.stdout
        assert "</html>" in dom, f"{name}: no DOM dumped; stderr: {result.stderr[-2000:]}"
        assert "ERR_FILE_NOT_FOUND" not in dom and "This site can" not in dom
        if name == "index":
            assert 'id="papers-table"' in dom
            for pid in papers:
                assert f'href="{pid}/index.html"' in dom
        elif name == "performance":
            assert "Performance" in dom
        else:
            spec = papers[name]
            assert 'id="claims-table"' in dom
            assert dom.count('class="claim-row"') == len(spec.claims)
            for claim in spec.claims:
                assert f'id="claim-{claim.id}"' in dom
            figures = (report_dir / name / "figures").glob("*.svg")
            n_fig = len(list(figures))
            assert dom.count("<svg") >= n_fig
            assert dom.count('class="figure"') == n_fig
            assert 'id="provenance"' in dom and 'id="reconstruction-table"' in dom


def _png_size(path: Path) -> tuple[int, int]:
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")


def test_screenshots_are_not_blank(report_dir: Path, tmp_path: Path) -> None:
    shots = tmp_path / "screenshots"
    shots.mkdir()
    for name, page in pages(report_dir):
        png = shots / f"{name}.png"
        result = chromium(
            [f"--screenshot={png}", f"--window-size={WIDTH},{HEIGHT}", page.as_uri()],
            tmp_path / f"profile-shot-{name}",
        )
        assert png.is_file(), f"{name}: no screenshot; stderr: {result.stderr[-2000:]}"
        assert _png_size(png) == (WIDTH, HEIGHT)
        pixels = matplotlib.image.imread(png)[..., :3]
        # a rendered page has text and table borders: not a single colour
        assert float(np.std(pixels)) > 0.02, f"{name}: screenshot looks blank"
        dark = float(np.mean(pixels.mean(axis=-1) < 0.5))
        assert dark > 0.002, f"{name}: almost no dark pixels (no text?)"
    keep = REPO / "reports" / "screenshots"
    try:
        keep.mkdir(parents=True, exist_ok=True)
        for png in shots.glob("*.png"):
            shutil.copy2(png, keep / png.name)
    except OSError:
        pass  # a read-only checkout: the screenshots stay under tmp_path
