"""Matplotlib figures of the Fan et al. reproduction (returned as Figure objects for ledger.add_figure).

Report conventions (checked by ``consensus_verify.figure_lint`` when the figure is added): every
figure has a title, every axis a label with units in brackets (``[1]`` for a dimensionless
quantity), no legend over plotted data (legends sit outside the axes or below the figure), text of
at least 9 pt (the base size is 11 pt: >= 10 px when the figure is shown at page width), and values
that cannot be drawn (inf) are marked and named in the caption.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import matplotlib as mpl
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import MaxNLocator
from mpl_toolkits.axes_grid1.inset_locator import inset_axes, mark_inset

#: Base font sizes of every figure of this module (points).
FONT = {"font.size": 11, "axes.titlesize": 12, "axes.labelsize": 11, "legend.fontsize": 10,
        "xtick.labelsize": 10, "ytick.labelsize": 10, "figure.titlesize": 12}
mpl.rcParams.update(FONT)
SMALL = 9  # the smallest text used (inset ticks, annotations)

STATE_LABELS = ("line velocity $v$", r"azimuth $\theta$", r"angular velocity $\omega$")
STATE_UNITS = ("m/s", "rad", "rad/s")
AGENT_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e")


def noise_figure(t: np.ndarray, xi: np.ndarray, q: float, T: float) -> Any:
    """Fig. 5 analogue: one sample path of the sampled white noise (piecewise constant over T)."""
    fig, ax = plt.subplots(figsize=(8.0, 3.4))
    ax.step(t, xi, where="post", lw=0.6, color="0.25", label=r"$\xi_k$ (held over T)")
    sd = float(np.sqrt(q / T))
    ax.axhline(sd, color="#d62728", lw=1.0, ls="--", label=rf"$\pm\sqrt{{q/T}}$ = $\pm${sd:.3g}")
    ax.axhline(-sd, color="#d62728", lw=1.0, ls="--")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel(r"noise $\xi(t)$ [m/s$^2$, rad/s$^2$]")
    ax.set_xlim(float(t[0]), float(t[-1]))
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.28), ncol=2, frameon=False)
    ax.set_title(f"Fig. 5 analogue: white noise, q = {q:g}, sampled at T = {T:g} s")
    fig.tight_layout()
    return fig


def states_figure(
    t: np.ndarray,
    x: np.ndarray,
    title: str,
    zoom: tuple[float, float],
    consensus: Sequence[float],
    zoom_halfwidth: Sequence[float],
) -> Any:
    """Figs. 6-9 analogue: the states of the five robots (``x``: ``(len(t), 5, 3)``), zoomed insets.

    Each inset shows ``zoom = (t0, t1)`` with the y-range ``consensus +- zoom_halfwidth``:
    the noise-limited convergence region.  The legend sits below the panels.
    """
    fig, axes = plt.subplots(1, 3, figsize=(13.0, 4.6))
    for c, ax in enumerate(axes):
        for i in range(x.shape[1]):
            ax.plot(t, x[:, i, c], lw=1.0, color=AGENT_COLOURS[i % 5], label=f"robot {i + 1}")
        ax.set_xlabel("time t [s]")
        ax.set_ylabel(f"{STATE_LABELS[c]} [{STATE_UNITS[c]}]")
        ax.set_xlim(float(t[0]), float(t[-1]))
        ax.set_title(f"({'abc'[c]}) {STATE_LABELS[c]}")
        # the azimuth settles high in its panel, v and omega low: put the inset where the curves are not
        loc = "lower right" if consensus[c] > 0.5 * (ax.get_ylim()[0] + ax.get_ylim()[1]) else "upper right"
        # lower insets sit higher: their tick and axis labels must not reach the panel's own x labels
        ins = inset_axes(ax, width="48%", height="38%", loc=loc, borderpad=1.2 if loc == "upper right" else 3.0)
        sel = (t >= zoom[0]) & (t <= zoom[1])
        for i in range(x.shape[1]):
            ins.plot(t[sel], x[sel, i, c], lw=0.7, color=AGENT_COLOURS[i % 5])
        ins.set_xlim(*zoom)
        ins.set_ylim(consensus[c] - zoom_halfwidth[c], consensus[c] + zoom_halfwidth[c])
        ins.tick_params(labelsize=SMALL)
        ins.set_xlabel("t [s]", fontsize=SMALL, labelpad=1)
        ins.set_ylabel(f"[{STATE_UNITS[c]}]", fontsize=SMALL, labelpad=1)
        ins.set_title("zoom: the region", fontsize=SMALL, pad=2)
        ins.xaxis.set_major_locator(MaxNLocator(3))
        ins.yaxis.set_major_locator(MaxNLocator(3))
        ins.yaxis.get_offset_text().set_fontsize(SMALL)
        corners = (1, 2) if loc == "lower right" else (3, 4)
        mark_inset(ax, ins, loc1=corners[0], loc2=corners[1], fc="none", ec="0.6", lw=0.6)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=x.shape[1], frameon=False, bbox_to_anchor=(0.5, 0.0))
    fig.suptitle(title)
    fig.subplots_adjust(left=0.06, right=0.99, bottom=0.22, top=0.84, wspace=0.34)
    return fig


def alpha_region_figure(
    region_a: Sequence[tuple[float, float]],
    etas: Sequence[float],
    chosen_a: tuple[float, float],
    chosen_b: tuple[float, float],
    b_limit: tuple[float, float],
    forms: dict[str, float],
    alpha2_forms: float,
) -> Any:
    """The certified region in (alpha_2, alpha_1): largest certifiable alpha_1 per alpha_2 (case A).

    A form whose alpha_1 is not finite (not certifiable) is named in the legend as 'not plotted'.
    """
    fig, ax = plt.subplots(figsize=(11.5, 5.2))
    fig.subplots_adjust(left=0.08, right=0.56, bottom=0.12, top=0.9)
    a2 = np.array([p[0] for p in region_a])
    a1 = np.array([p[1] for p in region_a])
    ax.fill_between(a2, 1.0 - 0.004, a1, color="#1f77b4", alpha=0.18, label="case A: certified (corrected LMIs feasible)")
    ax.plot(a2, a1, "o-", color="#1f77b4", ms=4)
    grid = np.linspace(min(a2.min(), 0.9) - 0.01, 1.0, 200)
    for eta, ls in zip(etas, ("-", "--", ":"), strict=False):
        ax.plot(grid, grid ** (-(1 - eta) / eta), color="0.3", ls=ls, lw=0.9,
                label=rf"eq. (16) boundary $\alpha_1^{{\eta}}\alpha_2^{{1-\eta}} = 1$, $\eta$ = {eta:g}")
    ax.add_patch(plt.Rectangle((grid[0], 1.0 - 0.004), 1.0 - grid[0], 0.004, color="#d62728", alpha=0.25, lw=0,
                               label=r"paper's (17)/(18) structure: only $\alpha_1, \alpha_2 \leq 1$"))
    ax.plot(*chosen_a, "*", ms=13, color="#1f77b4", mec="k",
            label=rf"case A gain: $\alpha_1$ = {chosen_a[1]:.4f}, $\alpha_2$ = {chosen_a[0]:.4f}")
    ax.plot(*b_limit, "^", ms=8, color="#ff7f0e", mec="k", label=rf"case B: largest $\alpha_1$ at this $\alpha_2$ ({b_limit[1]:.4f})")
    ax.plot(*chosen_b, "*", ms=13, color="#ff7f0e", mec="k",
            label=rf"case B gain: $\alpha_1$ = {chosen_b[1]:.4f}, $\alpha_2$ = {chosen_b[0]:.4f}")
    marks = {"paper": "s", "centred": "o", "real_jordan": "D", "generic": "v"}
    for form, val in forms.items():
        if np.isfinite(val):
            ax.plot(alpha2_forms, val, marks.get(form, "x"), ms=6, mfc="none", mec="#2ca02c",
                    label=f"case A, F-form '{form}': {val:.5f}")
        else:
            ax.plot([], [], marks.get(form, "x"), ms=6, mfc="none", mec="0.5",
                    label=f"case A, F-form '{form}': not plotted (not certifiable)")
    ax.set_xlabel(r"$\alpha_2$ (lost packet, S2) [1]")
    ax.set_ylabel(r"$\alpha_1$ (received packet, S1) [1]")
    ax.set_ylim(1.0 - 0.004, max(a1.max(), chosen_a[1]) + 0.006)
    ax.set_xlim(grid[0], 1.0)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    ax.set_title("Certified Lemma-2 rates (case A; case B at the chosen $\\alpha_2$)")
    return fig


def ms_figure(curves: dict[str, tuple[np.ndarray, np.ndarray, float]], lemma2_p: dict[str, float],
              lyap: dict[str, list[tuple[float, float]]]) -> Any:
    """Mean-square spectral radius against the loss rate p (and the Lemma-2 admissible p)."""
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(12.0, 5.4))
    colours = {"A": "#1f77b4", "B": "#ff7f0e"}
    for case, (p, rho, pstar) in curves.items():
        ax.plot(p, rho, "-", color=colours[case], label=f"case {case}: MS radius, threshold p* = {pstar:.4f}")
        ax.axvline(pstar, color=colours[case], lw=0.8, ls="--")
        lp = lemma2_p.get(case)
        if lp is not None:
            ax.axvline(lp, color=colours[case], lw=0.8, ls=":", label=f"case {case}: Lemma-2 certificate covers p < {lp:.3f}")
    ax.axhline(1.0, color="k", lw=0.8)
    ax.axvspan(0, 1, ymin=0, ymax=0.03, color="#d62728", alpha=0.4,
               label="Corollary (i): claimed stable for every p < 1")
    ax.set_xlabel("packet-loss rate p = 1 - eta [1]")
    ax.set_ylabel(r"MS radius $\rho(\eta E[\Psi_1\otimes\Psi_1] + (1-\eta)\Psi_2\otimes\Psi_2)$ [1]")
    ax.set_xlim(0, 1)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=1, frameon=False)
    ax.set_title("mean-square stability of the designed loops")
    for case, pts in lyap.items():
        ps = np.array([a for a, _ in pts])
        ls = np.array([b for _, b in pts])
        ax2.plot(ps, ls / 0.01, "o-", color=colours[case], label=f"case {case}")
    ax2.axhline(0.0, color="k", lw=0.8)
    ax2.set_xlabel("packet-loss rate p [1]")
    ax2.set_ylabel("top Lyapunov exponent [1/s]")
    ax2.set_title("almost-sure growth rate (> 0: unstable)")
    ax2.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)
    fig.tight_layout()
    return fig


def implied_gain_figure(curves: dict[str, tuple[np.ndarray, np.ndarray]], published: dict[str, tuple[float, float, float]],
                        implied: dict[str, float]) -> Any:
    """Convergence times of the expected disagreement against a scale s of our gain (s K).

    A time that is infinite (not settled within the horizon) is not plotted on the log axis: it is
    marked by a triangle at the top edge (the caption says so).
    """
    fig, axes = plt.subplots(1, 2, figsize=(12.0, 5.0), sharey=True)
    for ax, (case, (s, times)) in zip(axes, curves.items(), strict=False):
        finite_max = float(np.nanmax(np.where(np.isfinite(times), times, np.nan)))
        top = 3.0 * max(finite_max, *published[case])
        for c, (lab, col) in enumerate(zip(("v", r"$\theta$", r"$\omega$"), ("#1f77b4", "#d62728", "#2ca02c"), strict=True)):
            tc = np.where(np.isfinite(times[:, c]), times[:, c], np.nan)
            ax.loglog(s, tc, "-", color=col, label=f"{lab}: ours (s K)")
            ax.axhline(published[case][c], color=col, ls=":", lw=1.2, label=f"{lab}: published")
            bad = ~np.isfinite(times[:, c])
            if np.any(bad):
                ax.plot(s[bad], np.full(int(bad.sum()), top), "^", color=col, ms=7, clip_on=False,
                        label=f"{lab}: inf (not settled in the horizon)")
        ax.axvline(implied[case], color="0.4", ls="--", lw=0.8)
        ax.text(implied[case], 0.04, f" s = {implied[case]:.4f}", fontsize=SMALL,
                transform=ax.get_xaxis_transform())
        ax.set_xlabel("gain scale s (1 = certified gain) [1]")
        ax.set_title(f"case {case}, eta = 0.9")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)
    axes[0].set_ylabel("2 % convergence time [s]")
    fig.tight_layout()
    return fig


def azimuth_figure(samples: dict[str, np.ndarray], exact: float, band: tuple[float, float], band_label: str) -> Any:
    """Consensus azimuth over Monte Carlo runs: common events, independent per-agent events, noise."""
    fig, ax = plt.subplots(figsize=(11.0, 4.6))
    fig.subplots_adjust(left=0.08, right=0.55, bottom=0.14, top=0.9)
    allv = np.concatenate([v for v in samples.values()])
    lo, hi = float(allv.min()), float(allv.max())
    pad = max(0.01, 0.05 * (hi - lo))
    bins = np.linspace(lo - pad, hi + pad, 41)
    for (lab, v), col in zip(samples.items(), ("#1f77b4", "#d62728", "#2ca02c", "#9467bd"), strict=False):
        ax.hist(v, bins=bins, alpha=0.55, color=col, label=lab, histtype="stepfilled")
    ax.set_yscale("log")  # identical common-event runs next to spread-out per-node runs
    ax.axvline(exact, color="k", lw=1.0, ls="--", label=rf"mean $\theta_0$ + mean $\omega_0$/b = {exact:.4f}")
    ax.axvspan(*band, color="0.85", zorder=0, label=band_label)
    ax.set_xlabel(r"consensus azimuth $\theta_\infty$ (mean over agents at the end) [rad]")
    ax.set_ylabel("runs [1]")
    ax.set_title("Consensus azimuth: common vs per-node events, noise")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    return fig
