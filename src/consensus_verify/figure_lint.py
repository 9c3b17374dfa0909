"""Figure checks: what makes a report figure unreadable, found from the matplotlib Figure itself.

:func:`figure_problems` lists, in words, every problem of a figure:

* a **legend over data**: the legend's window extent (display pixels) contains plotted
  data -- a line's vertices or points along its segments, scatter points, bars -- that
  lie inside the axes' view;
* an **axis without units**: a visible axis (one with tick labels) whose label is empty
  or carries no unit in parentheses or brackets ("time t (s)", "x [m]", "(-)");
  insets (axes drawn inside another axes) are exempt, they share the parent's units;
* **no title**: neither a figure title (``suptitle``) nor a title on every axes (but insets);
* **small text**: a visible text (ticks, labels, legend, titles) under
  :data:`MIN_FONT_PT` points, i.e. under 10 px at the figure's natural size;
* **unplotted values**: data with inf or NaN (matplotlib silently leaves them out)
  while the caption does not say so.

:meth:`consensus_verify.claims.Ledger.add_figure` refuses a figure with problems.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from typing import Any

import numpy as np

__all__ = ["MIN_FONT_PT", "figure_problems", "legend_overlaps", "axis_label_problems"]

#: Smallest font size (points) accepted: 7.5 pt = 10 px at 96 px per inch.
MIN_FONT_PT = 7.5

#: A unit in parentheses or brackets: "(s)", "[m/s]", "(-)".
_UNITS_RE = re.compile(r"[(\[][^()\[\]]*\S[^()\[\]]*[)\]]")

#: Words in a caption that explain values that are not drawn.
_UNPLOTTED_WORDS = ("not plotted", "not drawn", "inf", "nan", "undefined", "missing")

#: Spacing (display px) of the points sampled along a line segment.
_STEP_PX = 2.0


def _draw(fig: Any) -> None:
    """Lay the figure out (legend positions, tick labels) without producing an image."""
    fig.draw_without_rendering()


def _segment_points(xy: np.ndarray) -> np.ndarray:
    """Points every ~2 px along a polyline in display coordinates (non-finite vertices break it)."""
    out = [xy]
    for a, b in zip(xy[:-1], xy[1:], strict=True):
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
            continue
        n = int(np.hypot(*(b - a)) // _STEP_PX)
        if n > 1:
            t = np.linspace(0.0, 1.0, n + 1)[1:-1, None]
            out.append(a + t * (b - a))
    return np.vstack(out)


def _data_points(ax: Any) -> Iterable[tuple[str, np.ndarray]]:
    """(what, display points) of every line, scatter collection and bar of an axes."""
    from matplotlib.collections import PathCollection
    from matplotlib.patches import Rectangle

    for line in ax.get_lines():
        if not line.get_visible():
            continue
        xy = np.column_stack([np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)])
        if xy.size == 0:
            continue
        disp = line.get_transform().transform(xy)
        if line.get_linestyle() not in ("None", "", " ", "none"):
            disp = _segment_points(disp)
        yield f"line {line.get_label()!r}", disp
    for coll in ax.collections:
        if isinstance(coll, PathCollection) and coll.get_visible():
            offsets = np.asarray(coll.get_offsets(), float)
            if offsets.size:
                yield f"points {coll.get_label()!r}", coll.get_offset_transform().transform(offsets)
    for patch in ax.patches:
        if isinstance(patch, Rectangle) and patch.get_visible():
            bbox = patch.get_window_extent()
            xs = np.linspace(bbox.x0, bbox.x1, 5)
            ys = np.linspace(bbox.y0, bbox.y1, 5)
            yield "bar", np.array([(x, y) for x in xs for y in ys])


def _is_inset(ax: Any, fig: Any) -> bool:
    """True for an axes drawn inside another axes (a zoomed inset: it shares the parent's units)."""
    box = ax.get_window_extent()
    for other in fig.axes:
        if other is ax or not other.get_visible():
            continue
        o = other.get_window_extent()
        if o.x0 <= box.x0 and box.x1 <= o.x1 and o.y0 <= box.y0 and box.y1 <= o.y1:
            if o.width * o.height > box.width * box.height:
                return True
    return False


def legend_overlaps(fig: Any, *, drawn: bool = False) -> list[str]:
    """One sentence per legend whose box contains plotted data inside an axes' view."""
    if not drawn:
        _draw(fig)
    problems = []
    legends = [(ax, ax.get_legend()) for ax in fig.axes if ax.get_legend() is not None]
    legends += [(None, leg) for leg in fig.legends]
    for owner, legend in legends:
        if not legend.get_visible():
            continue
        box = legend.get_window_extent()
        x0, y0, x1, y1 = box.x0 + 1, box.y0 + 1, box.x1 - 1, box.y1 - 1  # 1 px: the frame itself
        for ax in [owner] if owner is not None else fig.axes:
            view = ax.get_window_extent()
            for what, pts in _data_points(ax):
                pts = pts[np.all(np.isfinite(pts), axis=1)]
                inside_view = (
                    (pts[:, 0] >= view.x0) & (pts[:, 0] <= view.x1)
                    & (pts[:, 1] >= view.y0) & (pts[:, 1] <= view.y1)
                )
                pts = pts[inside_view]
                hit = (pts[:, 0] > x0) & (pts[:, 0] < x1) & (pts[:, 1] > y0) & (pts[:, 1] < y1)
                if np.any(hit):
                    title = ax.get_title() or f"axes {fig.axes.index(ax) + 1}"
                    problems.append(f"the legend covers data of {what} in {title!r}")
                    break
    return problems


def _has_tick_labels(axis: Any) -> bool:
    return any(t.get_visible() and t.get_text().strip() for t in axis.get_ticklabels())


def axis_label_problems(fig: Any, *, drawn: bool = False) -> list[str]:
    """One sentence per visible axis whose label is missing or carries no units.

    Insets (axes inside another axes) are exempt: they zoom into the parent's units.
    """
    if not drawn:
        _draw(fig)
    problems = []
    for i, ax in enumerate(fig.axes, start=1):
        if not (ax.get_visible() and ax.axison) or _is_inset(ax, fig):
            continue
        title = ax.get_title() or f"axes {i}"
        for name, axis in (("x", ax.xaxis), ("y", ax.yaxis)):
            if not (axis.get_visible() and _has_tick_labels(axis)):
                continue
            label = axis.get_label_text().strip()
            if not label:
                problems.append(f"the {name} axis of {title!r} has no label (give it units)")
            elif not _UNITS_RE.search(label):
                problems.append(
                    f"the {name} axis label {label!r} of {title!r} carries no units "
                    "in parentheses or brackets (dimensionless: '(-)')"
                )
    return problems


def _title_problems(fig: Any) -> list[str]:
    suptitle = getattr(fig, "_suptitle", None)
    if suptitle is not None and suptitle.get_text().strip():
        return []
    untitled = [
        i for i, ax in enumerate(fig.axes, start=1)
        if ax.get_visible() and ax.axison and not ax.get_title().strip()
        and not hasattr(ax, "_colorbar") and not _is_inset(ax, fig)
    ]
    if untitled:
        return [f"no title: give fig.suptitle(...) or a title to axes {untitled}"]
    return []


def _small_text(fig: Any) -> list[str]:
    from matplotlib.text import Text

    small: dict[str, float] = {}
    for text in fig.findobj(Text):
        if text.get_visible() and text.get_text().strip() and text.get_fontsize() < MIN_FONT_PT:
            key = text.get_text().strip()[:30]
            small[key] = float(text.get_fontsize())
    if not small:
        return []
    sample = ", ".join(f"{k!r} ({v:g} pt)" for k, v in list(small.items())[:3])
    return [f"{len(small)} text(s) under {MIN_FONT_PT} pt (10 px): {sample}"]


def _unplotted(fig: Any, caption: str) -> list[str]:
    low = caption.lower()
    if any(w in low for w in _UNPLOTTED_WORDS):
        return []
    problems = []
    for ax in fig.axes:
        for line in ax.get_lines():
            y = np.asarray(line.get_ydata(), float)
            x = np.asarray(line.get_xdata(), float)
            bad = int(np.sum(~np.isfinite(y)) + np.sum(~np.isfinite(x)))
            if bad:
                problems.append(
                    f"line {line.get_label()!r} has {bad} inf/NaN value(s) that are not drawn: "
                    "say so in the caption ('not plotted', and why)"
                )
    return problems


def figure_problems(fig: Any, caption: str = "") -> list[str]:
    """Every problem of a matplotlib Figure, in words (empty: the figure is fine)."""
    _draw(fig)
    return (
        legend_overlaps(fig, drawn=True)
        + axis_label_problems(fig, drawn=True)
        + _title_problems(fig)
        + _small_text(fig)
        + _unplotted(fig, caption)
    )
