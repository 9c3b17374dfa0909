"""A paper's derivations document (``reproductions/<paper>/derivations.md``) as report HTML.

The reconstruction of a paper's mathematics -- what is verbatim, what was
reconstructed and how, corrected theorems, obstruction proofs -- is written in
the repository, in the project's own words, as CommonMark.  It is rendered
with ``markdown-it-py`` (tables enabled, raw HTML disabled: the text is escaped)
into the appendix of the paper's page.  Every heading gets the anchor
``deriv-<slug>`` so that claims, evidence text and the table of contents can
link to a section.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

__all__ = ["DERIVATIONS_FILE", "Derivations", "heading_anchor", "load_derivations", "render_derivations"]

#: The file name, inside a paper's folder.
DERIVATIONS_FILE = "derivations.md"


@dataclass(frozen=True)
class Derivations:
    """The rendered document and its headings (level, text, anchor) for a table of contents."""

    html: str
    headings: tuple[tuple[int, str, str], ...]


def heading_anchor(text: str) -> str:
    """The anchor of a heading: ``deriv-`` and the lower-case words joined by ``-``.

    >>> heading_anchor("Lemma 2: the counterexample (x = [1, 0])")
    'deriv-lemma-2-the-counterexample-x-1-0'
    """
    slug = re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")
    return f"deriv-{slug or 'section'}"


def render_derivations(markdown_text: str) -> Derivations:
    """Render CommonMark (with tables) to HTML; headings get unique ``deriv-...`` ids."""
    from markdown_it import MarkdownIt

    md = MarkdownIt("commonmark", {"html": False}).enable("table")
    tokens = md.parse(markdown_text)
    headings: list[tuple[int, str, str]] = []
    used: dict[str, int] = {}
    for i, tok in enumerate(tokens):
        if tok.type != "heading_open":
            continue
        inline = tokens[i + 1]
        text = inline.content
        anchor = heading_anchor(text)
        n = used.get(anchor, 0)
        used[anchor] = n + 1
        if n:
            anchor = f"{anchor}-{n + 1}"
        tok.attrSet("id", anchor)
        headings.append((int(tok.tag[1]), text, anchor))
    html = md.renderer.render(tokens, md.options, {})
    return Derivations(html, tuple(headings))


def load_derivations(directory: str | Path) -> Derivations | None:
    """Render ``<directory>/derivations.md``; ``None`` when the paper has none."""
    path = Path(directory) / DERIVATIONS_FILE
    if not path.is_file():
        return None
    return render_derivations(path.read_text(encoding="utf-8"))
