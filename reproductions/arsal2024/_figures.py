"""Matplotlib figures of the Arsal et al. (2024) reproduction (regenerated, not copied).

Every function returns a ``matplotlib.figure.Figure``; ``Ledger.add_figure`` turns it into
an inlined SVG and closes it.  Dense point clouds are rasterised to keep the SVG small.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

AXES = ("x", "y", "z")
COLOURS = plt.get_cmap("tab10").colors
#: Fonts >= 9 pt (12 px at the natural size; the report lint asks for >= 10 px).
plt.rcParams.update({"font.size": 9, "axes.titlesize": 10, "axes.labelsize": 9, "xtick.labelsize": 9,
                     "ytick.labelsize": 9, "legend.fontsize": 9, "figure.titlesize": 10})
#: Units of the quantities the paper plots (Sec. 4: positions in m, velocities in m/s, inputs in m/s^2
#: -- the double integrator's input is an acceleration; the paper labels none of them).
UNITS = {"position": "m", "velocity": "m/s", "input": "m/s^2 = N/kg"}


def _legend_right(ax: Any, **kw: Any) -> None:
    """A legend outside the axes, to the right (never over data)."""
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, **kw)


def _shade(ax: Any, intervals: Sequence[tuple[float, float]]) -> None:
    for a, b in intervals:
        ax.axvspan(a, b, color="0.85", zorder=0, lw=0)


def trajectories(
    t: np.ndarray,
    X: np.ndarray,
    *,
    t_end: float,
    ylabel: str,
    title: str,
    shade: Sequence[tuple[float, float]] = (),
) -> Figure:
    """Three panels (x, y, z) of ``X`` (``T x N x 3``) for every agent, up to ``t_end``."""
    m = t <= t_end + 1e-9
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.2), sharey=True)
    for k, ax in enumerate(axes):
        _shade(ax, shade)
        for i in range(X.shape[1]):
            ax.plot(t[m], X[m, i, k], color=COLOURS[i], lw=1.1, label=f"agent {i + 1}")
        ax.set_title(f"{ylabel} {AXES[k]}")
        ax.set_xlabel("t (s)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(f"{ylabel} ({UNITS.get(ylabel, '-')})")
    _legend_right(axes[-1])
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def inputs(
    t: np.ndarray,
    u: np.ndarray,
    events: Sequence[np.ndarray],
    *,
    t_end: float,
    title: str,
) -> Figure:
    """Held input u_x of every agent (steps) and the event times of each agent (rug)."""
    m = t <= t_end + 1e-9
    fig, (ax, ax2) = plt.subplots(
        2, 1, figsize=(11, 4.2), sharex=True, gridspec_kw={"height_ratios": [3, 1.4]}
    )
    for i in range(u.shape[1]):
        ax.step(t[m], u[m, i, 0], where="post", color=COLOURS[i], lw=0.9, label=f"agent {i + 1}")
    ax.set_ylabel(f"u_x ({UNITS['input']})")
    ax.grid(alpha=0.3)
    _legend_right(ax)
    for i, ev in enumerate(events):
        e = ev[ev <= t_end]
        ax2.vlines(e, i + 0.6, i + 1.4, color=COLOURS[i], lw=0.4, rasterized=True)
    ax2.set_yticks(range(1, len(events) + 1))
    ax2.set_ylabel("agent (index)")
    ax2.set_xlabel("t (s)")
    ax2.set_title("event times (one tick per event)")
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def internal_variables(
    t: np.ndarray, h: np.ndarray, lower: np.ndarray, upper: np.ndarray, *, t_end: float, title: str
) -> Figure:
    """h_i(t) on a log scale between the bounds of eq. (18) and h(0) exp(-beta t)."""
    m = t <= t_end + 1e-9
    fig, ax = plt.subplots(figsize=(9, 3.4))
    for i in range(h.shape[1]):
        ax.semilogy(t[m], h[m, i], color=COLOURS[i], lw=1.0, label=f"h_{i + 1}")
    ax.semilogy(t[m], lower[m], "k--", lw=1, label="h(0) exp(-(beta + nu pi) t)  (18)")
    ax.semilogy(t[m], upper[m], "k:", lw=1, label="h(0) exp(-beta t)")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("h_i (-)")
    ax.grid(alpha=0.3, which="both")
    _legend_right(ax)
    ax.set_title(title)
    fig.tight_layout()
    return fig


def disagreement_curves(curves: dict[str, tuple[np.ndarray, np.ndarray]], *, eps: float, title: str) -> Figure:
    """max_ij ||p_i - p_j|| against time for several scenarios (log scale)."""
    fig, ax = plt.subplots(figsize=(10, 3.6))
    for k, (name, (t, e)) in enumerate(curves.items()):
        ax.semilogy(t, np.maximum(e, 1e-12), lw=1.2, color=COLOURS[k % 10], label=name)
    ax.axhline(eps, color="k", lw=0.8, ls="--", label=f"threshold {eps:g} m")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("max_ij ||p_i - p_j||  (m)")
    ax.grid(alpha=0.3, which="both")
    _legend_right(ax)
    ax.set_title(title)
    fig.tight_layout()
    return fig


def events_per_window(
    series: dict[str, np.ndarray], width: float, *, title: str
) -> Figure:
    """Events of the whole network per window, for several rules (log scale)."""
    fig, ax = plt.subplots(figsize=(10, 3.6))
    for k, (name, counts) in enumerate(series.items()):
        centres = width * (np.arange(counts.size) + 0.5)
        ax.semilogy(centres, np.maximum(counts, 0.5), "o-", ms=3, lw=1.1, color=COLOURS[k % 10], label=name)
    ax.set_xlabel(f"window centre (s), windows of {width:g} s")
    ax.set_ylabel("events per window (count)")
    ax.grid(alpha=0.3, which="both")
    _legend_right(ax)
    ax.set_title(title)
    fig.tight_layout()
    return fig


def zeno(
    ends: Sequence[np.ndarray],
    taus: Sequence[np.ndarray],
    t_grid: np.ndarray,
    bounds: dict[str, np.ndarray],
    *,
    title: str,
) -> Figure:
    """Measured inter-event times against the Theorem 3 bounds (49) (log scale)."""
    fig, ax = plt.subplots(figsize=(10, 3.8))
    for i, (e, tau) in enumerate(zip(ends, taus, strict=True)):
        ax.semilogy(e, tau, ".", ms=1.5, color=COLOURS[i], rasterized=True, label=f"agent {i + 1}")
    for k, (name, b) in enumerate(bounds.items()):
        ax.semilogy(t_grid, b, ("k-", "k--", "k:")[k % 3], lw=1.2, label=name)
    ax.set_xlabel("t_{k+1} (s)")
    ax.set_ylabel("inter-event time (s)")
    ax.grid(alpha=0.3, which="both")
    _legend_right(ax, markerscale=6)
    ax.set_title(title)
    fig.tight_layout()
    return fig


def a_of_L(table: list[dict[str, Any]], columns: Sequence[str], published: float, candidate: int | None) -> Figure:
    """Every a(L) definition on every graph with the published zeta, against the published a(L)."""
    fig, ax = plt.subplots(figsize=(11, 3.8))
    rng = np.random.default_rng(0)  # horizontal jitter only (display)
    for k, col in enumerate(columns):
        vals = np.array([row[col] for row in table])
        ax.plot(k + rng.uniform(-0.25, 0.25, vals.size), vals, ".", ms=3, color=COLOURS[k % 10], alpha=0.6)
        if candidate is not None:
            ax.plot(k, table[candidate][col], "k*", ms=9)
    ax.axhline(published, color="r", lw=1, label=f"published a(L) = {published:g}")
    ax.plot([], [], "k*", label="candidate G*")
    ax.set_xticks(range(len(columns)))
    ax.set_xticklabels(columns, rotation=20)
    ax.set_xlabel("definition of a(L) (-)")
    ax.set_ylabel("a(L) (-)")
    ax.set_yscale("log")
    ax.grid(alpha=0.3, which="both")
    _legend_right(ax)
    ax.set_title(f"a(L) under each definition, on the {len(table)} 0/1 graphs with the published zeta")
    fig.tight_layout()
    return fig


def sweep(rows: list[dict[str, Any]], *, title: str) -> Figure:
    """Events per agent and final disagreement for each (pi, beta, nu) point."""
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.6))
    labels = [f"pi={r['pi']:g}\nbeta={r['beta']:g}\nnu={r['nu']:g}" for r in rows]
    x = np.arange(len(rows))
    ev = [r["events_total"] / 6.0 if r["completed"] else np.nan for r in rows]
    stopped = [r["events_total"] / 6.0 if not r["completed"] else np.nan for r in rows]
    ax1.bar(x, ev, color="C0", label="events per agent")
    ax1.bar(x, stopped, color="C3", label="stopped at max_events")
    ax1.set_yscale("log")
    ax1.set_xticks(x)
    ax1.set_xticklabels(labels)
    ax1.set_xlabel("(pi, beta, nu) point (-)")
    ax1.set_ylabel("events per agent (count)")
    ax1.set_title("events per agent over the horizon")
    ax1.legend(loc="upper left", bbox_to_anchor=(0.0, -0.45))
    ax1.grid(alpha=0.3, axis="y", which="both")
    first = np.array([r["first_window_events"] for r in rows], dtype=float)
    last = np.array([r["last_window_events"] for r in rows], dtype=float)
    ax2.bar(x - 0.2, first, width=0.4, label="first window")
    ax2.bar(x + 0.2, last, width=0.4, label="last window")
    ax2.set_yscale("log")
    ax2.set_xticks(x)
    ax2.set_xticklabels(labels)
    ax2.set_xlabel("(pi, beta, nu) point (-)")
    ax2.set_ylabel("events per window (count)")
    ax2.set_title("first and last window")
    ax2.legend(loc="upper left", bbox_to_anchor=(0.0, -0.45))
    ax2.grid(alpha=0.3, axis="y", which="both")
    fig.suptitle(title)
    fig.tight_layout()
    return fig
