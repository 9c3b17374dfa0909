"""Reproduce the claims of Fan et al., "Consensus in multi-agent system with communication
constraints based on asynchronous dynamics".

Run with ``consensus-verify reproduce fan``.  The published values and the paper's inputs are in
``published.toml`` next to this file (``ctx.inputs``); this script only computes.

To add a claim: add its ``[[claims]]`` entry to ``published.toml``, write a function
``claim_<something>(ledger, ctx, shared)`` below that computes it with the library and records it
(``ledger.compare`` for a number, ``ledger.record`` otherwise), and append it to ``CLAIMS``.
Expensive results (the syntheses, the Monte Carlo simulations) are computed once, on first use,
by :class:`Shared` and reused by every claim that needs them.

Helper modules of this folder (loaded by path, under private names): ``robot.py`` (the plant
from [inputs.robot]), ``analysis.py`` (mean-trajectory convergence times, Lyapunov exponents,
the paper's Theorem-2 structure), ``figures.py`` (matplotlib).
"""

from __future__ import annotations

import math
import os
import threading
import time
from collections.abc import Callable
from functools import cached_property
from pathlib import Path
from types import ModuleType
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from consensus_verify.ads import (
    best_alphas,
    corollary_loss_bound,
    corollary_loss_bound_alpha,
    ms_loss_threshold,
)
from consensus_verify.certificate import SynthesisError
from consensus_verify.claims import Evidence, Ledger, Tolerance
from consensus_verify.graphs import laplacian, reduced_laplacian
from consensus_verify.plants import open_loop_limit
from consensus_verify.runner import Context, import_paper_module
from consensus_verify.sim.networked import discrete_noise_covariance, simulate_network
from consensus_verify.synthesis.sampled_hinf import (
    SampledConsensusProblem,
    SampledHinfSynthesis,
    SynthesisResult,
    certify,
    max_certifiable_alpha1,
    paper_structure_obstruction,
    paper_theorem2_lmi,
    paper_theorem_lmi,
    synthesize,
)
from consensus_verify.uncertainty import compare_forms, delay_uncertainty

_HERE = Path(__file__).resolve().parent


def _load(name: str) -> ModuleType:
    """Import ``<this folder>/<name>.py`` (see :func:`consensus_verify.runner.import_paper_module`)."""
    return import_paper_module(_HERE, name)


robot_mod = _load("robot")
analysis = _load("analysis")
figs = _load("figures")

COORDS = ("v", "theta", "omega")
#: (case, which eta) of each convergence-time figure of the paper.
FIGURE_CONFIG = {"fig6": ("A", "first"), "fig7": ("A", "second"), "fig8": ("B", "first"), "fig9": ("B", "second")}


def _r(x: Any, d: int = 6) -> Any:
    """Round floats (and arrays) to ``d`` significant digits for the evidence tables."""
    if isinstance(x, dict):
        return {k: _r(v, d) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_r(v, d) for v in x]
    if isinstance(x, np.ndarray):
        return _r(x.tolist(), d)
    if isinstance(x, float | np.floating):
        xf = float(x)
        if not math.isfinite(xf) or xf == 0.0:
            return xf
        return float(f"{xf:.{d}g}")
    return x


class Shared:
    """Everything several claims need, computed once (on first use) and timed."""

    def __init__(self, ctx: Context) -> None:
        self.ctx = ctx
        self.quick = bool(ctx.quick)
        self.inp = ctx.inputs
        self.timings: dict[str, float] = {}
        self.claim_times: dict[str, float] = {}
        self._problems: dict[tuple[str, str], SampledConsensusProblem] = {}
        self._builders: dict[tuple[str, str], SampledHinfSynthesis] = {}
        self._sims: dict[tuple[str, float, str, bool], Any] = {}
        self._mean_times: dict[tuple[str, float, float], np.ndarray] = {}

    def _timed(self, key: str, t0: float) -> None:
        self.timings[key] = self.timings.get(key, 0.0) + time.perf_counter() - t0

    # -- data -------------------------------------------------------------------------------
    @cached_property
    def robot(self) -> Any:
        return robot_mod.robot_from_inputs(self.inp["robot"])

    @cached_property
    def adjacency(self) -> np.ndarray:
        return np.asarray(self.inp["graph"]["adjacency"], dtype=float)

    @cached_property
    def lam(self) -> float:
        """The (common) eigenvalue of the reduced Laplacian; ValueError if they differ."""
        eig = np.linalg.eigvals(reduced_laplacian(laplacian(self.adjacency)))
        if np.max(np.abs(eig - eig[0])) > 1e-9 or np.max(np.abs(eig.imag)) > 1e-9:
            raise ValueError(f"the reduction to one subsystem needs equal real eigenvalues, got {eig}")
        return float(eig[0].real)

    @cached_property
    def x0(self) -> np.ndarray:
        ini = self.inp["initial"]
        return np.column_stack([ini["v"], ini["theta"], ini["omega"]]).astype(float)

    @property
    def net(self) -> dict[str, Any]:
        return self.inp["network"]

    @property
    def T(self) -> float:
        return float(self.net["T"])

    def tau_range(self, case: str) -> tuple[float, float]:
        lo, hi = self.net[f"tau_range_{case}"]
        return float(lo), float(hi)

    @property
    def eta(self) -> float:
        return float(self.net["eta"])

    @property
    def second_etas(self) -> list[float]:
        return [float(e) for e in self.net["second_eta"]]

    @property
    def etas(self) -> list[float]:
        return [self.eta, *self.second_etas]

    def eta_of(self, which: str) -> float:
        return self.eta if which == "first" else float(self.net["second_eta_primary"])

    @property
    def sim_cfg(self) -> dict[str, Any]:
        return self.inp["simulation"]

    @property
    def runs(self) -> int:
        return int(self.sim_cfg["runs_quick" if self.quick else "runs"])

    def horizon(self, case: str) -> float:
        return float(self.sim_cfg[f"horizon_{case}"])

    @property
    def q(self) -> float:
        return float(self.inp["noise"]["intensity"])

    # -- synthesis --------------------------------------------------------------------------
    def problem(self, case: str, form: str = "centred") -> SampledConsensusProblem:
        key = (case, form)
        if key not in self._problems:
            pl = self.robot.plant
            opts = {"zero_eigenvalues": "centred"} if form == "paper" else None
            self._problems[key] = SampledConsensusProblem.create(
                pl.A, pl.B, pl.C, pl.G, self.lam, self.T, self.tau_range(case), self.eta,
                form=form, case=case, form_options=opts,  # type: ignore[arg-type]
            )
        return self._problems[key]

    def builder(self, case: str, form: str = "centred") -> SampledHinfSynthesis:
        key = (case, form)
        if key not in self._builders:
            t0 = time.perf_counter()
            self._builders[key] = SampledHinfSynthesis(self.problem(case, form))
            self._timed(f"synthesis {case}: build LMIs", t0)
        return self._builders[key]

    @property
    def rtol(self) -> float:
        # relative tolerance on log(alpha_1) of the bisections: 1 % (15 % quick) of ~0.02
        return 0.15 if self.quick else 1e-2

    def _back_off(self, a1max: float, a2: float, fraction: float) -> float:
        """alpha_1 whose Lemma-2 log-rate is ``fraction`` of the best one at this alpha_2."""
        eta = self.eta
        rate = a1max**eta * a2 ** (1 - eta)
        return math.exp((fraction * math.log(rate) - (1 - eta) * math.log(a2)) / eta)

    @cached_property
    def region_a(self) -> list[tuple[float, float]]:
        """(alpha_2, largest certifiable alpha_1) on the sigma grid, case A."""
        ctx = self.ctx
        key = "sigma_grid_quick" if self.quick else "sigma_grid"
        sig = [float(s) for s in self.inp["synthesis"][key]]
        ctx.progress(f"case A: certified region, {len(sig)} alpha_2 values (bisection on alpha_1)")
        t0 = time.perf_counter()
        bld = self.builder("A")
        out = []
        for sg in sig:
            a2 = math.exp(-sg * self.T)
            out.append((a2, max_certifiable_alpha1(bld, a2, rtol=self.rtol)))
        self._timed("synthesis A: rate search", t0)
        return sorted(out)

    def _synthesize(self, case: str, a1max: float, a2: float) -> SynthesisResult:
        inp = self.inp["synthesis"]
        xc = None if self.quick else str(inp["cross_check_solver"])
        n_grid = 41 if self.quick else int(inp["n_grid"])
        bld = self.builder(case)
        rf = float(inp["rate_fraction"])
        t0 = time.perf_counter()
        last: Exception | None = None
        for fraction in (rf, 0.6 * rf, 0.3 * rf):  # further back-off if the boundary point fails to certify
            a1 = self._back_off(a1max, a2, fraction)
            try:
                res = synthesize(self.problem(case), alphas=(a1, a2), builder=bld, cross_check=xc, n_grid=n_grid)
                self._timed(f"synthesis {case}: solve + certify + cross-check", t0)
                return res
            except SynthesisError as exc:
                last = exc
        raise SynthesisError(f"case {case}: no certified gain near alpha_2 = {a2}: {last}")

    @cached_property
    def chosen_a(self) -> tuple[float, float]:
        eta = self.eta
        rates = [(a1**eta * a2 ** (1 - eta) if math.isfinite(a1) else 0.0, a1, a2) for a2, a1 in self.region_a]
        _, a1m, a2 = max(rates)
        return a1m, a2

    @cached_property
    def synth_a(self) -> SynthesisResult:
        self.ctx.progress("case A: minimising gamma at the chosen rates, certificate, cross-check")
        a1m, a2 = self.chosen_a
        return self._synthesize("A", a1m, a2)

    @cached_property
    def b_same_rates_margin(self) -> float:
        """Max margin of the case-B LMIs at case A's (alpha_1, alpha_2), gamma free."""
        t0 = time.perf_counter()
        try:
            m = self.builder("B").margin_at(self.synth_a.alpha_1, self.synth_a.alpha_2)
        except SynthesisError:
            m = float("nan")
        self._timed("synthesis B: rate search", t0)
        return m

    @cached_property
    def b_alpha1_max(self) -> float:
        self.ctx.progress("case B: largest certifiable alpha_1 at case A's alpha_2")
        t0 = time.perf_counter()
        a2 = self.synth_a.alpha_2
        assert a2 is not None
        v = max_certifiable_alpha1(self.builder("B"), a2, rtol=self.rtol)
        self._timed("synthesis B: rate search", t0)
        return v

    @cached_property
    def synth_b(self) -> SynthesisResult:
        a2 = self.synth_a.alpha_2
        assert a2 is not None
        a1m = self.b_alpha1_max
        if not (math.isfinite(a1m) and a1m**self.eta * a2 ** (1 - self.eta) > 1):
            raise SynthesisError(f"case B: no alpha_1 with eq. (16) at alpha_2 = {a2} (max {a1m})")
        self.ctx.progress("case B: minimising gamma, certificate, cross-check")
        return self._synthesize("B", a1m, a2)

    def gain(self, case: str) -> np.ndarray:
        return np.asarray((self.synth_a if case == "A" else self.synth_b).K, dtype=float)

    @cached_property
    def forms_alpha1(self) -> dict[str, float]:
        """Largest certifiable alpha_1 (case A, chosen alpha_2) per F(tau) form."""
        a2 = self.synth_a.alpha_2
        assert a2 is not None
        self.ctx.progress("case A: largest certifiable alpha_1 per F(tau) form")
        out = {"centred": dict(self.region_a)[a2]}
        for form in ("paper", "real_jordan", "generic"):
            t0 = time.perf_counter()
            try:
                out[form] = max_certifiable_alpha1(self.builder("A", form), a2, rtol=self.rtol)
            except ValueError:
                out[form] = float("nan")
            self._timed("forms: alpha_1 per F form", t0)
        return out

    # -- simulation -------------------------------------------------------------------------
    def sim(self, case: str, eta: float, *, noisy: bool, kind: str = "common") -> Any:
        """Monte Carlo runs of the 5 robots (cached). Same seed for every eta of a case: coupled events."""
        key = (case, float(eta), kind, bool(noisy))
        if key not in self._sims:
            t0 = time.perf_counter()
            pl = self.robot.plant
            cfg = self.sim_cfg
            self._sims[key] = simulate_network(
                pl.A, pl.B, self.gain(case), self.adjacency, self.x0,
                T=self.T, tau_range=self.tau_range(case), eta=float(eta), horizon=self.horizon(case),
                runs=self.runs, events=kind, G=pl.G, noise_intensity=self.q if noisy else None,  # type: ignore[arg-type]
                seed=self.ctx.seed(f"sim-{case}-{kind}"), delay_levels=int(cfg["delay_levels"]),
                store="all" if noisy and kind == "common" else "spread", decimate=int(cfg["decimate"]),
                settle_fraction=float(cfg["settle_fraction"]),
            )
            self._timed("simulation: Monte Carlo", t0)
        return self._sims[key]

    def mean_times(self, case: str, eta: float, scale: float = 1.0, K: np.ndarray | None = None,
                   problem_case: str | None = None) -> np.ndarray:
        """Convergence times of the expected disagreement (analysis.mean_trajectory_settling).

        Horizon: the case's simulation horizon for the certified gain; for a scaled-down
        gain three times the published azimuth time of the case (inf beyond it).
        """
        pc = problem_case or case
        key = (f"{case}>{pc}" if K is None else f"custom{id(K)}>{pc}", float(eta), float(scale))
        if key not in self._mean_times:
            t0 = time.perf_counter()
            Km = self.gain(case) if K is None else K
            fig = "fig6" if pc == "A" else "fig8"
            hz = self.horizon(pc) if scale >= 1 else 3.0 * self._published_time(fig)[1]
            self._mean_times[key] = analysis.mean_trajectory_settling(
                self.problem(pc), scale * Km, eta, self.x0, hz, float(self.sim_cfg["settle_fraction"]))
            self._timed("simulation: mean trajectories", t0)
        return self._mean_times[key]

    @cached_property
    def implied(self) -> dict[str, Any]:
        """Gain scale s at which our gain's theta time equals the paper's (eta = 0.9), per case."""
        self.ctx.progress("implied gain scale (mean-trajectory bisection)")
        out = {}
        targets = {"A": self._published_time("fig6"), "B": self._published_time("fig8")}
        for case, target in targets.items():
            t0 = time.perf_counter()
            out[case] = analysis.implied_gain_scale(
                self.problem(case), self.gain(case), self.eta, self.x0, target[1],
                fraction=float(self.sim_cfg["settle_fraction"]))
            self._timed("simulation: implied gain scale", t0)
        return out

    @cached_property
    def implied_mc(self) -> np.ndarray | None:
        """Monte Carlo check of the expected-trajectory model at the implied scale (case A; not under --quick)."""
        if self.quick:
            return None
        t0 = time.perf_counter()
        pl = self.robot.plant
        s = self.implied["A"].scale
        res = simulate_network(
            pl.A, pl.B, s * self.gain("A"), self.adjacency, self.x0, T=self.T, tau_range=self.tau_range("A"),
            eta=self.eta, horizon=3.0 * self._published_time("fig6")[1], runs=8, events="common",
            seed=self.ctx.seed("sim-A-implied"), delay_levels=int(self.sim_cfg["delay_levels"]), store="final",
            settle_fraction=float(self.sim_cfg["settle_fraction"]),
        )
        self._timed("simulation: Monte Carlo", t0)
        return np.asarray(np.median(res.settling_time, axis=0), dtype=float)

    def _published_time(self, fig: str) -> list[float]:
        spec = self.ctx_spec.claim(f"convergence-times-{fig}")
        assert spec.published is not None
        return [float(v) for v in spec.published.value]

    ctx_spec: Any = None  # set by reproduce() (the PaperSpec, to read comparison targets)

    # -- stability ----------------------------------------------------------------------------
    def modes_family(self, case: str, K: np.ndarray | None = None, n: int = 21) -> tuple[np.ndarray, np.ndarray]:
        prob = self.problem(case)
        Km = self.gain(case) if K is None else K
        mds = [prob.modes(Km, float(t)) for t in prob.tau_grid(n)]
        return np.array([m.psi1 for m in mds]), mds[0].psi2

    @cached_property
    def ms(self) -> dict[str, Any]:
        t0 = time.perf_counter()
        out = {}
        for case in ("A", "B"):
            fam, psi2 = self.modes_family(case)
            out[case] = ms_loss_threshold(fam, psi2, n_scan=41 if self.quick else 81)
        self._timed("stability: mean-square thresholds", t0)
        return out

    @cached_property
    def lyap(self) -> dict[str, list[Any]]:
        self.ctx.progress("top Lyapunov exponents of the designed loops")
        t0 = time.perf_counter()
        steps = 5000 if self.quick else int(self.sim_cfg["lyapunov_steps"])
        chains = int(self.sim_cfg["lyapunov_chains"])
        out: dict[str, list[Any]] = {}
        for case in ("A", "B"):
            fam, psi2 = self.modes_family(case)
            out[case] = [
                analysis.lyapunov_exponent(fam, psi2, p, steps=steps, chains=chains,
                                           seed=self.ctx.seed(f"lyapunov-{case}-{p}"))
                for p in (0.1, 0.9, 0.97, 0.99, 0.995)
            ]
        self._timed("stability: Lyapunov exponents", t0)
        return out


# =============================================================================================
# claims
# =============================================================================================


def _graph(ctx: Context) -> tuple[str, np.ndarray]:
    graph = ctx.inputs["graph"]
    return str(graph["name"]), np.asarray(graph["adjacency"], dtype=float)


def claim_reduced_laplacian_eigenvalues(ledger: Ledger, ctx: Context, sh: Shared) -> None:
    """Sec. 5: the reduced Laplacian of the complete 5-agent digraph has lambda_2..5 = 5."""
    name, adjacency = _graph(ctx)
    ctx.progress(f"reduced Laplacian of the {name}")
    lap = laplacian(adjacency)
    lbar = reduced_laplacian(lap)
    eig_bar = np.linalg.eigvals(lbar)
    eig_l = np.linalg.eigvals(lap)
    order = np.argsort(eig_bar.real)
    reproduced = eig_bar.real[order]
    # sigma(L) = {0} u sigma(Lbar) (notes, Sec. A): the spectrum of L without one zero.
    rest = np.delete(eig_l, np.argmin(np.abs(eig_l)))
    spectrum_gap = float(
        np.max(np.abs(np.sort_complex(rest) - np.sort_complex(eig_bar.astype(complex))))
    )

    fig, ax = plt.subplots(figsize=(4.8, 3.4))
    ax.axhline(0, color="0.7", lw=0.8)
    ax.axvline(0, color="0.7", lw=0.8)
    ax.plot(eig_l.real, eig_l.imag, "o", ms=11, mfc="none", mew=1.5, label="eig(L)")
    ax.plot(eig_bar.real, eig_bar.imag, "x", ms=8, mew=1.5, label=r"eig($\bar L$)")
    ax.set_xlabel("Re")
    ax.set_ylabel("Im")
    ax.set_xlim(-0.5, float(np.max(eig_l.real)) + 1)
    ax.set_ylim(-1, 1)
    ax.legend(loc="upper left")
    ax.set_title(f"Laplacian spectra, {adjacency.shape[0]} agents")
    ledger.add_figure(
        "laplacian-spectra",
        fig,
        f"Eigenvalues of L and of the reduced Laplacian Lbar for the {name}: "
        "sigma(L) = {0} u sigma(Lbar); every eigenvalue of Lbar is real and equal.",
    )

    ledger.compare(
        "reduced-laplacian-eigenvalues",
        reproduced,
        method=reduced_laplacian,
        # Lbar = n I has integer entries, so LAPACK returns n up to a few ulps (backward error
        # ~ n * eps * ||Lbar|| ~ 1e-14); 1e-12 leaves room for that and nothing else.
        tolerance=Tolerance(1e-12, "abs", "integer matrix; floating-point round-off only"),
        evidence=Evidence(
            numbers={
                "max_abs_imag_part": float(np.max(np.abs(eig_bar.imag))),
                "max_abs_Lbar_minus_nI": float(
                    np.max(np.abs(lbar - adjacency.shape[0] * np.eye(adjacency.shape[0] - 1)))
                ),
                "spectrum_L_minus_one_zero_vs_Lbar": spectrum_gap,
            },
            figures=["laplacian-spectra"],
        ),
    )


def _states_figures(ledger: Ledger, sh: Shared) -> None:
    """Figs. 6-9: the five robots' states, one noisy run, with zoomed insets."""
    for fig_name, (case, which) in FIGURE_CONFIG.items():
        eta = sh.eta_of(which)
        res = sh.sim(case, eta, noisy=True)
        x = res.x[0]
        t = res.t
        hz = sh.horizon(case)
        zoom = (0.6 * hz, hz)
        sel = t >= zoom[0]
        cons = x[-1].mean(axis=0)
        half = [max(1.4 * float(np.max(np.abs(x[sel, :, c] - cons[c]))), 1e-6) for c in range(3)]
        lo, hi = sh.tau_range(case)
        delay = f"{lo:g} < tau <= {hi:g} s" if case == "A" else f"{lo:g} s < tau < {hi:g} s"
        title = (f"{fig_name.replace('fig', 'Fig. ')} analogue: case {case} ({delay}), eta = {eta:g} "
                 f"(loss {1 - eta:.2g}), white noise q = {sh.q:g}; our certified gain")
        f = figs.states_figure(t, x, title, zoom, cons, half)
        ledger.add_figure(
            f"{fig_name}-states", figs.svg(f),
            f"States of the five robots (one Monte Carlo run of {sh.runs}), case {case}, eta = {eta:g}, "
            f"initial states of the paper, gain of claim theorem-{'1' if case == 'A' else '2'}-corrected. "
            f"Insets: t in [{zoom[0]:g}, {zoom[1]:g}] s, the noise-limited convergence region "
            f"(half-widths {', '.join(f'{h:.2g}' for h in half)} for v, theta, omega).",
        )


def claim_consensus_values(ledger: Ledger, ctx: Context, sh: Shared) -> None:
    """v -> 0, theta -> 2.3, omega -> 0: simulated, with the invariant that fixes 2.3."""
    ctx.progress("consensus values: Monte Carlo, common/independent events, with/without noise")
    rb = sh.robot
    A = rb.plant.A
    w = rb.left_null_vector
    mean0 = sh.x0.mean(axis=0)
    limit = open_loop_limit(A, mean0)
    per_cfg: dict[str, Any] = {}
    finals = []
    worst_spread = 0.0
    for case in ("A", "B"):
        for eta in sh.etas:
            res = sh.sim(case, eta, noisy=False)
            cv = res.consensus_value()
            finals.append(cv)
            worst_spread = max(worst_spread, float(np.max(res.final.max(axis=1) - res.final.min(axis=1))))
            per_cfg[f"{case}, eta={eta:g}: mean final (v, theta, omega)"] = _r(cv.mean(axis=0), 8)
    allc = np.concatenate(finals)
    reproduced = allc.mean(axis=0)
    # independent per-agent events (what a per-node network simulator does) and noise
    indep = {c: sh.sim(c, sh.eta, noisy=False, kind="independent").consensus_value()[:, 1] for c in ("A", "B")}
    noisy = {c: sh.sim(c, sh.eta, noisy=True).consensus_value() for c in ("A", "B")}
    Wd = discrete_noise_covariance(A, rb.plant.G, sh.q, sh.T)
    var_step = analysis.invariant_increment_variance(w, Wd, sh.x0.shape[0])
    from math import erf, sqrt

    spec = ledger.spec.claim("consensus-values")
    assert spec.published is not None
    th_pub = float(spec.published.value[1])
    half = 0.05  # the paper prints one decimal
    std_paper = sqrt(var_step * float(sh.inp["noise"]["paper_horizon"]) / sh.T)
    p_round = erf(half / (std_paper * sqrt(2.0)))
    inv_noisy = {c: noisy[c] @ w for c in ("A", "B")}
    b = rb.coefficients.b
    numbers = {
        "b (yaw damping, input)": _r(b, 10),
        "c solved from b": _r(rb.params["c"], 8),
        "w = (0, 1, 1/b), max |w^T A|": float(np.max(np.abs(w @ A))),
        "open_loop_limit(A, mean x0) (v, theta, omega)": _r(limit, 10),
        "theta_inf = mean theta0 + mean omega0 / b": _r(mean0[1] + mean0[2] / b, 10),
        "b range for which the formula rounds to the published theta": _r([mean0[2] / (th_pub + half - mean0[1]), mean0[2] / (th_pub - half - mean0[1])], 4),
        **per_cfg,
        "common events, max |theta_inf - formula| over all runs (omega not yet exactly 0 at the end)": float(np.max(np.abs(allc[:, 1] - limit[1]))),
        "common events, max |w^T xbar(end) - w^T xbar(0)| (the invariant; round-off)": float(np.max(np.abs(allc @ w - w @ mean0))),
        "common events, max final disagreement (all configurations)": worst_spread,
        "independent events (per node), case A: theta_inf min / mean / max": _r([indep["A"].min(), indep["A"].mean(), indep["A"].max()], 5),
        "independent events (per node), case B: theta_inf min / mean / max": _r([indep["B"].min(), indep["B"].mean(), indep["B"].max()], 5),
        "with noise (q), case A: std over runs of w^T xbar at the end": _r(float(np.std(inv_noisy["A"], ddof=1)), 4),
        "with noise, predicted std sqrt(k w^T Wd w / N) at the end of case A": _r(sqrt(var_step * sh.horizon("A") / sh.T), 4),
        "with noise, predicted std at the paper's horizon (300 s)": _r(std_paper, 4),
        "with noise, probability that theta_inf rounds to the published value at 300 s": _r(p_round, 4),
    }
    ledger.add_figure(
        "consensus-azimuth",
        figs.svg(figs.azimuth_figure(
            {
                f"common events, no noise ({len(allc)} runs, all configs)": allc[:, 1],
                f"independent per-agent events, case A ({sh.runs} runs)": indep["A"],
                f"independent per-agent events, case B ({sh.runs} runs)": indep["B"],
                f"common events, noise q = {sh.q:g}, case B, {sh.horizon('B'):g} s": noisy["B"][:, 1],
            },
            float(limit[1]), (th_pub - half, th_pub + half), f"rounds to {th_pub:g}",
        )),
        "Consensus azimuth over Monte Carlo runs. With one delay/loss event per sample for the whole "
        "network (the paper's model) the mean follows the open loop and theta_inf equals "
        "mean(theta0) + mean(omega0)/b exactly; per-agent (independent) events and noise move it.",
    )
    ledger.compare(
        "consensus-values",
        [float(v) for v in reproduced],
        method="consensus_verify.sim.networked.simulate_network + consensus_verify.plants.open_loop_limit",
        tolerance=Tolerance(1, "rounding", "the paper prints 0, 2.3 and 0 to one decimal"),
        explanation=(
            "v -> 0 and omega -> 0 hold for any stabilising gain because a, b > 0. theta -> 2.3 is NOT an "
            "independent confirmation: the yaw damping b = 16/15 was chosen from this very number "
            "(published.toml [inputs.robot]). What the computation does show: 2.3 = mean(theta0) + "
            "mean(omega0)/b holds to round-off for every gain, delay, case and loss rate, because the "
            "complete graph is balanced (1'L = 0), so sum_i u_i = 0 whenever all agents share one "
            "sample/delay/loss event, the mean follows the open loop, and w = (0, 1, 1/b) is a left null "
            "vector of A. What breaks it: per-agent (independent) delays and losses -- what the paper's "
            "per-node TrueTime simulation does -- and noise (a random walk of the invariant); numbers below."
        ),
        evidence=Evidence(numbers=numbers, figures=["consensus-azimuth", "fig6-states", "fig8-states"]),
    )


def claim_convergence_times(ledger: Ledger, ctx: Context, sh: Shared) -> None:
    """The eight (twelve) convergence times: ours (certified gains) against the paper's."""
    ctx.progress("convergence times: Monte Carlo medians, mean trajectories, implied gain scale")
    imp = sh.implied
    sf = float(sh.sim_cfg["settle_fraction"])
    a = sh.robot.coefficients.a
    for fig, (case, which) in FIGURE_CONFIG.items():
        pub = sh._published_time(fig)
        eta = sh.eta_of(which)
        res = sh.sim(case, eta, noisy=True)
        st = res.settling_time
        med = np.median(st, axis=0)
        q25, q75 = np.percentile(st, [25, 75], axis=0)
        res0 = sh.sim(case, eta, noisy=False)
        mt = sh.mean_times(case, eta)
        s = imp[case].scale
        at_s = sh.mean_times(case, eta, scale=s)
        numbers: dict[str, Any] = {
            "definition": f"time after which max_i x_ic - min_i x_ic stays below {sf:g} x its initial value; "
                          f"median over {sh.runs} Monte Carlo runs (noise q = {sh.q:g}, common events)",
            "eta simulated": eta,
            "ours: median (v, theta, omega) [s]": _r(med, 4),
            "ours: interquartile range [s]": _r(np.stack([q25, q75], axis=1), 4),
            "ours without noise: median [s]": _r(np.median(res0.settling_time, axis=0), 4),
            "ours: expected-trajectory times [s]": _r(mt, 4),
            "published / ours": _r(np.asarray(pub) / med, 4),
            f"gain scale s with theta time = published (case {case}, eta 0.9)": _r(s, 4),
            "times of s K at this eta (v, theta, omega) [s]": _r(at_s, 4),
            "v time bound: open-loop decay a of our plant [1/s]": _r(a, 4),
            "largest a consistent with the published v time, ln(1/0.02)/t_v [1/s]": _r(math.log(1 / sf) / pub[0], 4),
        }
        syn = sh.synth_a if case == "A" else sh.synth_b
        rate_here = syn.alpha_1**eta * float(syn.alpha_2) ** (1 - eta)
        numbers["our Lemma-2 certificate covers this loss rate (alpha_1^eta alpha_2^(1-eta) > 1)"] = (
            f"{rate_here > 1} (rate {rate_here:.6f}; MS radius {sh.ms[case].scan_rho[np.argmin(np.abs(sh.ms[case].scan_p - (1 - eta)))]:.4f} at p ~ {1 - eta:.2g})")
        if fig == "fig6":
            mc = sh.implied_mc
            numbers["Monte Carlo check at s K (8 runs, no noise): median [s]"] = "skipped (--quick)" if mc is None else _r(mc, 4)
        if which == "second":
            for e2 in sh.second_etas:
                if e2 != eta:
                    r2 = sh.sim(case, e2, noisy=True)
                    numbers[f"ours at the other reading eta = {e2:g}: median [s]"] = _r(np.median(r2.settling_time, axis=0), 4)
        expl = (
            f"Deviates by a factor {np.min(np.asarray(pub) / med):.2g}-{np.max(np.asarray(pub) / med):.2g}: our "
            f"certified gain (claim theorem-{'1' if case == 'A' else '2'}-corrected) converges in seconds. "
            "The paper's gain K is unreadable, so the same gain cannot be used. Cause, quantified with the "
            "exact expected-trajectory model: scaling our gain by s = "
            f"{s:.3g} reproduces the published azimuth time ({imp[case].times[1]:.0f} s at eta 0.9), i.e. the "
            "paper's loop behaves like a gain ~"
            f"{1 / s:.0f}x smaller (nothing in Theorems 1-2 asks for speed: they certify a rate alpha > 1 only; "
            f"the published azimuth time corresponds to a decay of ln(50)/{pub[1]:g} s = {math.log(1 / sf) / pub[1]:.3f} 1/s, "
            f"alpha ~ {math.exp(math.log(1 / sf) / pub[1] * sh.T):.5f} per step). "
            "One scale cannot explain all three numbers: at s K the v time is "
            f"{at_s[0]:.1f} s (published {pub[0]:g} s) -- v decays at least at the open-loop rate a = {a:.2f} 1/s of "
            f"our guessed plant, while the published {pub[0]:g} s needs a <= {math.log(1 / sf) / pub[0]:.2f} 1/s -- "
            f"and omega takes {at_s[2]:.0f} s (published {pub[2]:g} s). So the paper's robot parameters "
            "(mass/friction, unreadable) also differ from ours, and the times are not reproducible from what "
            "the paper gives."
        )
        ledger.compare(
            f"convergence-times-{fig}",
            [float(v) for v in med],
            method="consensus_verify.sim.networked.simulate_network (settling_time)",
            tolerance=Tolerance(0.1, "rel", "the paper reads 'about 11s' off its figures: 10 %"),
            explanation=expl,
            evidence=Evidence(numbers=numbers, figures=[f"{fig}-states", "implied-gain"]),
        )
    # the implied-gain figure
    curves = {}
    n_s = 4 if sh.quick else 8
    for case in ("A", "B"):
        ss = np.concatenate([[0.7 * imp[case].scale], np.geomspace(imp[case].scale, 1.0, n_s)])
        curves[case] = (ss, np.array([sh.mean_times(case, sh.eta, scale=float(s)) for s in ss]))
    ledger.add_figure(
        "implied-gain",
        figs.svg(figs.implied_gain_figure(curves, {"A": sh._published_time("fig6"), "B": sh._published_time("fig8")},
                                          {c: imp[c].scale for c in ("A", "B")})),
        "Convergence times (2 % settling of the expected disagreement, eta = 0.9) when our certified gain "
        "is scaled by s; dotted lines: the published times of Figs. 6 (A) and 8 (B). Only a ~100x smaller "
        "gain gives the paper's azimuth times, and no scale gives its line-velocity times.",
    )


def claim_longer_delay_slower(ledger: Ledger, ctx: Context, sh: Shared) -> None:
    """Case B (longer delay) converges more slowly than case A."""
    rows: dict[str, Any] = {}
    ok = True
    for eta in sh.etas:
        ta = np.median(sh.sim("A", eta, noisy=True).settling_time, axis=0)
        tb = np.median(sh.sim("B", eta, noisy=True).settling_time, axis=0)
        rows[f"eta={eta:g}: case A median (v, theta, omega) [s]"] = _r(ta, 4)
        rows[f"eta={eta:g}: case B median [s]"] = _r(tb, 4)
        ok = ok and bool(np.all(tb > ta))
    # the same gain in both delay ranges isolates the delay's effect
    KB = sh.gain("B")
    same_a = sh.mean_times("B", sh.eta, K=KB, problem_case="A")
    same_b = sh.mean_times("B", sh.eta, K=KB, problem_case="B")
    rows["same gain (case B's) under case-A delays: expected-trajectory times [s]"] = _r(same_a, 4)
    rows["same gain (case B's) under case-B delays [s]"] = _r(same_b, 4)
    famA, psi2A = sh.modes_family("A", K=sh.gain("A"))
    fam_ab = np.array([sh.problem("B").modes(sh.gain("A"), float(t)).psi1 for t in sh.problem("B").tau_grid(21)])
    psi2_ab = sh.problem("B").modes(sh.gain("A"), 0.0).psi2
    from consensus_verify.ads import ms_spectral_radius

    rows["case-A gain under case-B delays: MS radius (eta 0.9)"] = _r(ms_spectral_radius(fam_ab, psi2_ab, sh.eta), 6)
    rows["case-A gain under case-A delays: MS radius"] = _r(ms_spectral_radius(famA, psi2A, sh.eta), 6)
    gA, gB = np.linalg.norm(sh.gain("A"), 2), np.linalg.norm(sh.gain("B"), 2)
    rows["||K_A||, ||K_B||"] = _r([gA, gB], 4)
    same_ok = bool(np.all(same_b > same_a))
    rows["paper: Fig. 8 / Fig. 6 times"] = _r(np.asarray(sh._published_time("fig8")) / np.asarray(sh._published_time("fig6")), 4)
    ledger.record(
        "longer-delay-slower",
        method="simulate_network medians (own gains) + mean-trajectory times (same gain)",
        reproduced="case B slower in v, theta and omega at every loss rate" if ok else "not in every coordinate",
        verdict="reproduced" if ok else "deviates",
        tolerance=Tolerance(0, "abs", "criterion: every case-B median exceeds the case-A median (all coordinates, all loss rates), each case with its own theorem's gain as in the paper's Figs. 6 vs 8"),
        explanation=(
            ("Reproduced as the paper states it (each case with the gain of its own theorem). " if ok else
             "Not every case-B time exceeds its case-A time. ")
            + "The cause, measured: the certifiable rate shrinks with the longer delay, so Theorem 2's gain is "
            f"{gA / gB:.1f}x smaller than Theorem 1's. "
            + ("With one and the same gain the longer delay alone hardly matters -- it even converges slightly "
               "faster here (same-gain rows) -- so the slowdown comes from the design, not from the delay."
               if not same_ok else
               "With one and the same gain the longer delay also slows the loop (same-gain rows).")
        ),
        evidence=Evidence(numbers=rows, figures=["fig6-states", "fig8-states"]),
    )


def claim_more_loss_slower(ledger: Ledger, ctx: Context, sh: Shared) -> None:
    """Higher loss rate -> slower; paired Monte Carlo differences (coupled events)."""
    rows: dict[str, Any] = {}
    signs_ok = True
    for case in ("A", "B"):
        base = sh.sim(case, sh.eta, noisy=True).settling_time
        for e2 in sh.second_etas:
            d = sh.sim(case, e2, noisy=True).settling_time - base
            mean, se = d.mean(axis=0), d.std(axis=0, ddof=1) / math.sqrt(d.shape[0])
            rows[f"case {case}, eta {sh.eta:g} -> {e2:g}: paired mean change (v, theta, omega) [s]"] = _r(mean, 3)
            rows[f"case {case}, eta {sh.eta:g} -> {e2:g}: standard error [s]"] = _r(se, 3)
            signs_ok = signs_ok and bool(np.all(mean > 2 * se))
        s = sh.implied[case].scale
        t9 = sh.mean_times(case, sh.eta, scale=s)
        for e2 in sh.second_etas:
            t2 = sh.mean_times(case, e2, scale=s)
            rows[f"case {case}, gain x{s:.3g} (paper-like speed): times at eta {e2:g} / eta {sh.eta:g}"] = _r(t2 / t9, 4)
    pub = {f: sh._published_time(f) for f in FIGURE_CONFIG}
    rows["published: Fig. 7 / Fig. 6"] = _r(np.asarray(pub["fig7"]) / np.asarray(pub["fig6"]), 4)
    rows["published: Fig. 9 / Fig. 8"] = _r(np.asarray(pub["fig9"]) / np.asarray(pub["fig8"]), 4)
    ledger.record(
        "more-loss-slower",
        method="simulate_network with coupled events (same seed: a packet lost at eta 0.9 is lost at 0.85 too)",
        reproduced="slower at every higher loss" if signs_ok else "no consistent slowdown",
        verdict="reproduced" if signs_ok else "deviates",
        tolerance=Tolerance(0, "abs", "criterion: the paired mean change is > 2 standard errors for every coordinate, case and second rate"),
        explanation="" if signs_ok else (
            "With our certified gains a higher loss rate changes the convergence times by hundredths of a "
            "second, not consistently in one direction (paired differences below): a lost packet only "
            "holds the previous input for one more period, which barely matters when the loop is well inside "
            "its mean-square stability region. Even at the paper-like speed (our gain scaled to the paper's "
            "azimuth time) the expected-trajectory model gives ratios near 1, far below the published "
            "+5-13 %. A slowdown of that size points to something the paper's theory does not model -- "
            "e.g. its per-node TrueTime network (independent losses) -- or to different gains per rate."
        ),
        evidence=Evidence(numbers=rows, figures=["fig6-states", "fig7-states"]),
    )


def claim_noise_region(ledger: Ledger, ctx: Context, sh: Shared) -> None:
    """With noise the disagreement settles to a nonzero floor; without, to round-off."""
    rows: dict[str, Any] = {}
    ok = True
    for case in ("A", "B"):
        rn = sh.sim(case, sh.eta, noisy=True)
        r0 = sh.sim(case, sh.eta, noisy=False)
        late = rn.t >= 0.75 * sh.horizon(case)
        late0 = r0.t >= 0.75 * sh.horizon(case)
        floor_n = rn.spread[:, late, :].mean(axis=(0, 1))
        floor_0 = r0.spread[:, late0, :].max(axis=(0, 1))
        rows[f"case {case}: mean disagreement, last quarter, with noise (v, theta, omega)"] = _r(floor_n, 3)
        rows[f"case {case}: max disagreement, last quarter, without noise"] = _r(floor_0, 3)
        rows[f"case {case}: initial disagreement"] = _r(rn.spread[0, 0], 3)
        ok = ok and bool(np.all(floor_n > 1e3 * np.maximum(floor_0, 1e-300)))
    ledger.record(
        "noise-convergence-region",
        method="simulate_network with and without white noise (same events)",
        reproduced="noise-limited region" if ok else "no region",
        verdict="reproduced" if ok else "deviates",
        tolerance=Tolerance(0, "abs", "criterion: the late disagreement with noise is > 1000x the noise-free one (which is round-off)"),
        explanation=(
            "Reproduced: without noise the agents agree to round-off (the delay uncertainty alone does not "
            "leave a region -- the loop is exponentially stable in mean square); with white noise the "
            "disagreement fluctuates at a stationary level set by the noise intensity and the loop's "
            "second-moment dynamics, not by gamma: the H_inf bound concerns finite-energy inputs "
            "(claim noise-l2)."
        ),
        evidence=Evidence(numbers=rows, figures=["fig6-states", "fig8-states"]),
    )


def claim_theorem_1(ledger: Ledger, ctx: Context, sh: Shared) -> None:
    """Theorem 1 as printed ((17R)/(18R), P = Q): infeasible whenever (16) holds -- the obstruction."""
    ctx.progress("Theorem 1 as printed: (17R)/(18R) and the P = Q obstruction")
    prob = sh.problem("A")
    pairs = [(sh.synth_a.alpha_1, float(sh.synth_a.alpha_2)), (1.002, 0.999), (0.6, 0.9)]
    rows: dict[str, Any] = {}
    feasible_with_16 = False
    t0 = time.perf_counter()
    for a1, a2 in pairs:
        res = paper_theorem_lmi(prob, a1, a2)
        matrix_ok = res.certificate is not None and all(c.passed for c in res.certificate.checks)
        rows[f"(alpha_1, alpha_2) = ({a1:.5g}, {a2:.5g}), rate {res.rate:.5g}"] = {
            "solver status": res.status.split(":")[0], "max margin of -(17R), -(18R)": _r(res.max_margin, 3),
            "per-event inequalities hold at the solution": matrix_ok, "Theorem 1 feasible": res.feasible,
        }
        feasible_with_16 = feasible_with_16 or (res.feasible and res.rate > 1)
    rng = ctx.rng("theorem-1-random-P")
    Ps = {"identity": np.eye(3), "z-block of our certified P": sh.synth_a.P[:3, :3]}
    for j in range(3):
        Q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
        Ps[f"random SPD #{j + 1} (cond 100)"] = Q @ np.diag(np.geomspace(1, 100, 3)) @ Q.T
    worst = 0.0
    for name, P in Ps.items():
        ob = paper_structure_obstruction(P, sh.gain("A"), prob)
        rows[f"obstruction, P = {name}"] = {
            "V ratio S1 at witness [z; 0]": _r(ob.ratio_1, 5), "min over z (>= 1)": _r(ob.min_ratio_1, 5),
            "V ratio S2 at [0; zbar], K zbar = 0": _r(ob.ratio_2_null, 5),
            "alpha_1 <=": _r(ob.alpha1_bound, 5), "alpha_2 <=": _r(ob.alpha2_bound, 5),
            "alpha_1^eta alpha_2^(1-eta) <=": _r(ob.rate_bound, 5),
        }
        worst = max(worst, ob.rate_bound)
    sh._timed("theorems as printed", t0)
    proof = (
        "Proof (Gap 2 of the notes). With V = Z'diag(P, P)Z in the paper's coordinates Z = [z; zbar]: in S1 "
        "the second block row of Psi_1 is [I, 0], so for Z = [z; 0], V(Psi_1 Z) = |Psi_11 z|_P^2 + |z|_P^2 >= "
        "V(Z): alpha_1 <= 1. In S2 zbar is kept, so for Z = [0; zbar] with K zbar = 0 (K is 2x3, it has a null "
        "vector) Psi_2 Z = Z: alpha_2 <= 1 for EVERY Lyapunov matrix. Hence alpha_1^eta alpha_2^(1-eta) <= 1 "
        "and (16) fails, whatever P and K. With P != Q the substitution Y = K X linearises only one block: "
        "K P^-1 and K Q^-1 both appear, a bilinear problem (Gap 1). So the printed LMIs cannot have the "
        "solution the example reports."
    )
    ledger.record(
        "theorem-1",
        method=paper_theorem_lmi,
        reproduced="infeasible whenever (16) holds",
        verdict="flaw" if not feasible_with_16 and worst <= 1 else "deviates",
        explanation=(
            "The printed structure is infeasible at every rate pair satisfying (16): Clarabel finds no strictly "
            "feasible point (the largest margin is <= 0) and the obstruction bounds alpha_1^eta alpha_2^(1-eta) "
            f"by {worst:.4f} <= 1 for every P tried. The LMIs are solvable only with alpha_1, alpha_2 < 1 "
            "(pair (0.6, 0.9)), where (16) fails. A corrected Theorem 1 (full Lyapunov matrix on [z; h], "
            "dilation) is feasible: claim theorem-1-corrected."
        ),
        evidence=Evidence(numbers=rows, figures=["alpha-region"], text=proof),
    )


def claim_theorem_2(ledger: Ledger, ctx: Context, sh: Shared) -> None:
    """Theorem 2 as printed: free reading -> not the protocol; structured reading -> infeasible (proof)."""
    ctx.progress("Theorem 2 as printed: both readings of Kbar = Y X^-1")
    prob = sh.problem("B")
    a1, a2 = sh.synth_b.alpha_1, float(sh.synth_b.alpha_2)
    t0 = time.perf_counter()
    free = paper_theorem2_lmi(prob, a1, a2, structured=False)
    struct = paper_theorem2_lmi(prob, a1, a2, structured=True)
    weak = paper_theorem2_lmi(prob, 1.0005, 0.999, structured=True)
    rows: dict[str, Any] = {"rates (alpha_1, alpha_2) = case B's certified pair": _r([a1, a2], 6)}
    n = prob.n_states
    free_not_protocol = False
    if free.Kbar is not None and free.certificate is not None:
        trunc = certify(prob, free.Kbar[:, :n], free.P, free.gamma, a1, a2, n_grid=21)
        rows["free X, Y: status / max margin"] = [free.status, _r(free.max_margin, 3)]
        rows["free: Kbar = Y X^-1 = [K_z | K_u(k-1) | K_h]"] = _r(free.Kbar, 4)
        rows["free: ||[K_u, K_h]|| / ||K_z||"] = _r(free.past_input_ratio, 4)
        rows["free: certificate of the full Kbar (grid)"] = free.certificate.summary()
        rows["free: certificate of the protocol gain [K_z, 0, 0] with the same P"] = trunc.summary()
        free_not_protocol = bool(free.certificate.valid and not trunc.valid and (free.past_input_ratio or 0) > 1e-3)
    else:
        rows["free X, Y: status / max margin"] = [free.status, _r(free.max_margin, 3)]
    rows["block-diagonal X, Y = [Y_1, 0]: status / max margin"] = [struct.status.split("(")[0], _r(struct.max_margin, 3)]
    rows["block-diagonal, weak rates (1.0005, 0.999): status / max margin"] = [weak.status.split("(")[0], _r(weak.max_margin, 3)]
    # numerical witnesses of the proof (any block-diagonal P, here two of them)
    md = prob.modes(sh.gain("B"), 0.5 * prob.T)
    e_th = np.zeros(md.dim)
    e_th[1] = 1.0
    P_full = sh.synth_b.P
    P_bd = np.zeros_like(P_full)
    P_bd[:n, :n], P_bd[n:, n:] = P_full[:n, :n], P_full[n:, n:]
    for name, P in (("identity", np.eye(md.dim)), ("block-diagonal part of our P", P_bd)):
        r1 = float((md.psi1 @ e_th) @ P @ (md.psi1 @ e_th) / (e_th @ P @ e_th))
        h = np.zeros(md.dim)
        h[n + prob.n_inputs:] = [1.0, 0.0]
        r2 = float((md.psi2 @ h) @ P @ (md.psi2 @ h) / (h @ P @ h))
        rows[f"witness, P = {name}: V ratio S1 at [e_theta; 0; 0], S2 at [0; 0; h]"] = _r([r1, r2], 6)
    sh._timed("theorems as printed", t0)
    struct_infeasible = struct.status != "optimal" and not (struct.max_margin > 1e-7)
    proof = (
        "Reading 1 (X, Y free, as printed): the LMIs are feasible, but Kbar = Y X^-1 is a full 2x7 matrix "
        "u(k) = K_z z(k) + K_u u(k-1) + K_h h(k): a dynamic controller that protocol (3), u_i = K sum_j "
        "a_ij (x_j - x_i), cannot implement; its z-block alone fails the certificate. Reading 2 (X = "
        "blkdiag(X_11, X_22), Y = [Y_1, 0], so Kbar = [K, 0, 0]): infeasible for any plant with an "
        "integrator. Proof: A_d e_theta = e_theta, so for zeta = [e_theta; 0; 0] S1 gives [e_theta; K e_theta; 0] "
        "and V(Psi_1 zeta) = V(zeta) + |K e_theta|^2_P22 >= V(zeta): alpha_1 <= 1; S2 keeps the held input h, "
        "so for zeta = [0; 0; h], V(Psi_2 zeta) = |B_T h|^2_P11 + V(zeta) >= V(zeta): alpha_2 <= 1; (25) fails."
    )
    ledger.record(
        "theorem-2",
        method=paper_theorem2_lmi,
        reproduced="not the protocol (reading 1) / infeasible (reading 2)",
        verdict="flaw" if free_not_protocol and struct_infeasible else "not-reproducible",
        explanation=(
            "The entries of (26), (27) and Psi_2 of (15) are unreadable, so both readings of the printed "
            "structure (one Lyapunov matrix, Kbar = Y X^-1) were solved in exact minimal coordinates. Neither "
            "gives what the theorem claims: the free reading certifies a different (dynamic) controller, the "
            "structured reading is infeasible whenever (25) holds. A corrected Theorem 2 (dilation with "
            "G = [[G11, 0], [G21, G22]], L = K G11) is feasible: claim theorem-2-corrected."
        ),
        evidence=Evidence(numbers=rows, text=proof),
    )


def _synthesis_numbers(res: SynthesisResult, sh: Shared, case: str) -> dict[str, Any]:
    cert = res.certificate
    xc = res.cross_check
    return {
        "K (rows u_l, u_r; columns v, theta, omega)": _r(res.K, 5),
        "alpha_1, alpha_2": _r([res.alpha_1, res.alpha_2], 7),
        "alpha = alpha_1^eta alpha_2^(1-eta) (per step)": _r(res.alpha, 7),
        "alpha per second, alpha^(1/T)": _r(res.alpha ** (1 / sh.T), 5),
        "gamma (= 1.05 gamma_min), gamma_min": _r([res.gamma, res.gamma_min], 5),
        "Petersen multiplier epsilon": _r(res.epsilon, 4),
        "certificate": cert.summary(),
        "certificate min margin": _r(cert.min_margin, 4),
        "certificate checks": len(cert.checks),
        "Clarabel solves (status, s)": [[r.status, _r(r.solve_time or 0.0, 3)] for r in res.solve_reports],
        "cross-check": "skipped (--quick)" if xc is None else f"{xc.solver}: {xc.status}, margin t = {_r(xc.value or float('nan'), 3)}, {_r(xc.solve_time or 0.0, 3)} s",
        "mean-square radius at eta (exact test)": _r(res.ms_radius, 6),
        "synthesis wall time (solve + certificate + cross-check) [s]": _r(res.synthesis_time, 3),
    }


def _region_figure(ledger: Ledger, sh: Shared) -> None:
    a2 = float(sh.synth_a.alpha_2)
    ledger.add_figure(
        "alpha-region",
        figs.svg(figs.alpha_region_figure(
            sh.region_a, sh.etas, (float(a2), sh.synth_a.alpha_1), (a2, sh.synth_b.alpha_1),
            (a2, sh.b_alpha1_max), sh.forms_alpha1, a2,
        )),
        "Certified region of the Lemma-2 rates: for each alpha_2 (lost-packet event), the largest alpha_1 "
        "(received) for which the corrected Theorem-1 LMIs (T1R, centred F) are feasible, case A; the chosen "
        "points of cases A and B; the eq. (16) boundaries for eta = 0.9, 0.85, 0.8 (a pair is admissible above "
        "its curve); the largest alpha_1 per F(tau) form at the chosen alpha_2; and (red band) the only part of "
        "the plane where the paper's own (17)/(18) structure can be feasible.",
    )


def claim_theorem_1_corrected(ledger: Ledger, ctx: Context, sh: Shared) -> None:
    res = sh.synth_a
    nums = _synthesis_numbers(res, sh, "A")
    nums["region: (alpha_2, largest certifiable alpha_1)"] = _r(sh.region_a, 6)
    nums["chosen: largest-rate grid point, log-rate backed off to"] = float(sh.inp["synthesis"]["rate_fraction"])
    ok = bool(res.certificate.valid and res.alpha > 1)
    _region_figure(ledger, sh)
    ledger.record(
        "theorem-1-corrected",
        method=synthesize,
        reproduced=f"certified K, alpha = {res.alpha:.6g} > 1, gamma = {res.gamma:.4g}",
        verdict="reproduced" if ok else "deviates",
        tolerance=Tolerance(0, "abs", "criterion: the solver-free certificate passes (all inequalities negative definite with margin) and alpha > 1"),
        explanation=(
            "The paper's own LMIs cannot be solved (claim theorem-1); the corrected ones (full Lyapunov matrix "
            "in [z; h] coordinates, slack G, Petersen's lemma for F(tau)) give a gain that is re-checked without "
            "the solver at every delay of a fine grid and, via Petersen, for all delays. Its numbers cannot be "
            "compared with the paper's (unreadable K, alpha_1, alpha_2, alpha, gamma); only the existence claim is."
        ),
        evidence=Evidence(numbers=nums, figures=["alpha-region", "fig6-states"]),
    )


def claim_theorem_2_corrected(ledger: Ledger, ctx: Context, sh: Shared) -> None:
    res = sh.synth_b
    nums = _synthesis_numbers(res, sh, "B")
    nums["largest certifiable alpha_1 at case A's alpha_2"] = _r(sh.b_alpha1_max, 7)
    ok = bool(res.certificate.valid and res.alpha > 1)
    ledger.record(
        "theorem-2-corrected",
        method=synthesize,
        reproduced=f"certified K, alpha = {res.alpha:.6g} > 1, gamma = {res.gamma:.4g}",
        verdict="reproduced" if ok else "deviates",
        tolerance=Tolerance(0, "abs", "criterion: the solver-free certificate passes and alpha > 1"),
        explanation=(
            "Corrected Theorem 2 (T2R: minimal coordinates [z; u(k-1); h], K in both events through the "
            "register update, one slack (G11, L) for both LMIs): a protocol gain u = K z exists and is certified."
        ),
        evidence=Evidence(numbers=nums, figures=["alpha-region", "fig8-states"]),
    )


def claim_case_b_same_rates(ledger: Ledger, ctx: Context, sh: Shared) -> None:
    a, b = sh.synth_a, sh.synth_b
    margin = sh.b_same_rates_margin
    mu = sh.builder("B").mu
    feasible = bool(margin > mu)
    nums = {
        "case A rates (alpha_1, alpha_2)": _r([a.alpha_1, a.alpha_2], 7),
        "case-B LMIs at these rates: max margin (> mu means feasible)": _r(margin, 4),
        "mu (strictness margin)": mu,
        "case B: largest alpha_1 at the same alpha_2": _r(sh.b_alpha1_max, 7),
        "gamma: case A, case B": _r([a.gamma, b.gamma], 5),
    }
    ledger.record(
        "case-b-same-rates",
        method="SampledHinfSynthesis.margin_at (case B at case A's rates)",
        reproduced="feasible" if feasible else "infeasible at case A's rates",
        verdict="reproduced" if feasible else "deviates",
        tolerance=Tolerance(0, "abs", "criterion: the case-B LMIs have a positive margin at case A's (alpha_1, alpha_2)"),
        explanation="" if feasible else (
            "For our robot the longer delay shrinks the certifiable rates: at case A's alpha_2 the largest "
            f"certifiable alpha_1 in case B is {sh.b_alpha1_max:.6g} < case A's {a.alpha_1:.6g}, and the minimal "
            f"gamma grows from {a.gamma_min:.3g} to {b.gamma_min:.3g}. Keeping 'gamma, alpha_1, alpha_2 the same' "
            "is therefore not generally possible; the paper's statement can only hold for its (unreadable) "
            "numbers if they were conservative enough for both cases."
        ),
        evidence=Evidence(numbers=nums, figures=["alpha-region"]),
    )


def claim_corollary(ledger: Ledger, ctx: Context, sh: Shared) -> None:
    ctx.progress("Corollary: mean-square thresholds, Lyapunov exponents")
    rows: dict[str, Any] = {}
    curves = {}
    lemma2_p = {}
    lyap = {}
    for case in ("A", "B"):
        res = sh.synth_a if case == "A" else sh.synth_b
        fam, psi2 = sh.modes_family(case)
        cb = corollary_loss_bound(fam, psi2)
        alg, geo = analysis.jordan_block_at_one(psi2)
        th = sh.ms[case]
        a2 = float(res.alpha_2)
        pa = corollary_loss_bound_alpha(res.alpha_1, a2)
        ba = best_alphas([fam, psi2], res.P) if case == "A" else None
        rows[f"case {case}: rho(Psi_1) max over delays, rho(Psi_2)"] = _r([cb.rho_1, cb.rho_2], 8)
        rows[f"case {case}: Corollary case, paper's admissible p"] = [cb.case, cb.paper_p_max]
        rows[f"case {case}: eigenvalue 1 of Psi_2: algebraic / geometric multiplicity"] = [alg, geo]
        rows[f"case {case}: ||Psi_2^k|| for k = 10, 100, 1000, 10000"] = _r(list(analysis.psi2_growth(psi2).values()), 4)
        rows[f"case {case}: alpha-form admissible loss p < ln a1/(ln a1 - ln a2) with our alphas"] = _r(pa, 5)
        if ba is not None:
            pb = corollary_loss_bound_alpha(float(ba[0]), float(ba[1])) if ba[0] > 1 else float("nan")
            rows[f"case {case}: best alphas of our P (Psi^T P Psi <= alpha^-2 P) and their p bound"] = _r([*ba, pb], 6)
        rows[f"case {case}: exact mean-square threshold p*"] = _r(th.p_star, 6)
        rows[f"case {case}: MS radius at p = 0 and p = 1"] = _r([th.rho_no_loss, th.rho_all_loss], 6)
        est = sh.lyap[case]
        rows[f"case {case}: top Lyapunov exponent per step (p: mean +- se)"] = {
            f"p={e.p:g}": f"{e.mean:+.5f} +- {e.stderr:.5f}" for e in est
        }
        curves[case] = (th.scan_p, th.scan_rho, th.p_star)
        lemma2_p[case] = pa
        lyap[case] = [(e.p, e.mean) for e in est]
    ledger.add_figure(
        "ms-radius",
        figs.svg(figs.ms_figure(curves, lemma2_p, lyap)),
        "Left: spectral radius of the second-moment operator of the designed loops against the loss rate "
        "(< 1: mean-square stable), with the exact threshold p* (dashed) and the loss rates for which our "
        "Lemma-2 rates satisfy eq. (16) (dotted). Right: top Lyapunov exponent (almost-sure growth rate), "
        "estimated over 16 chains. Both cross zero well before p = 1, contrary to Corollary (i).",
    )
    unstable = [e for c in ("A", "B") for e in sh.lyap[c] if e.mean > 5 * e.stderr]
    witness = max(unstable, key=lambda e: e.mean / e.stderr) if unstable else None
    ledger.record(
        "corollary-admissible-loss",
        method="consensus_verify.ads.ms_loss_threshold + Lyapunov exponents (analysis.lyapunov_exponent)",
        reproduced=f"MS-unstable for p >= {sh.ms['A'].p_star:.3f} (A), {sh.ms['B'].p_star:.3f} (B)",
        verdict="flaw",
        explanation=(
            "Corollary (i) is false for the paper's own example. Its premise 'the open loop is critically "
            "stable' rests on rho(Psi_2) = 1, but the eigenvalue 1 of Psi_2 is defective (a Jordan block: the "
            "azimuth integrates the held input), so ||Psi_2^k|| grows without bound -- not even marginally stable. "
            "And its conclusion fails: the designed loops are mean-square unstable from the loss rate p* on, and "
            "their top Lyapunov exponent is positive at p = 0.99, i.e. almost every trajectory diverges "
            "exponentially." + (f" Witness: case {'A' if witness in sh.lyap['A'] else 'B'}, p = {witness.p:g}: "
                                 f"{witness.mean:+.4f} +- {witness.stderr:.4f} per step." if witness else "")
            + " The proof only shows a necessary condition (Lemma 4 gives alpha_s < 1/rho_s for a common "
            "quadratic V), not stability. The alpha-form bound p < ln a1/(ln a1 - ln a2) is what the Lemma-2 "
            "certificate covers; the true (mean-square) limit is much larger but still < 1."
        ),
        evidence=Evidence(numbers=rows, figures=["ms-radius"]),
    )


def claim_paper_F_form(ledger: Ledger, ctx: Context, sh: Shared) -> None:
    prob = sh.problem("A")
    A, Bl = prob.A, prob.B_lambda
    try:
        delay_uncertainty(A, Bl, prob.T, prob.frac_range, form="paper")
        err = ""
    except ValueError as exc:
        err = str(exc)
    cmp = compare_forms(A, Bl, prob.T, prob.frac_range)
    forms = sh.forms_alpha1
    rows: dict[str, Any] = {
        "eigenvalues of A": _r(np.sort(np.linalg.eigvals(A).real), 6),
        "form='paper' on the robot": err or "no error (unexpected)",
    }
    for f, c in cmp.items():
        rows[f"form {f}: ||D|| ||E|| (balanced), real variation of B0, ||B0bar - B0(tau)|| min"] = (
            c.error[:60] + "..." if not c.ok and c.error else _r([c.envelope_balanced, c.variation, c.center_distance], 4)
        )
    rows["largest certifiable alpha_1 at the chosen alpha_2 per form ('paper' = hybrid: centred at lambda = 0)"] = _r(forms, 6)
    a2 = float(sh.synth_a.alpha_2)
    rows["resulting best rate alpha_1^eta alpha_2^(1-eta) per form"] = _r(
        {f: (v**sh.eta * a2 ** (1 - sh.eta) if math.isfinite(v) else float("nan")) for f, v in forms.items()}, 6)
    lr = {f: math.log(v**sh.eta * a2 ** (1 - sh.eta)) for f, v in forms.items() if math.isfinite(v)}
    log_ratio = lr.get("generic", float("nan")) / lr.get("paper", float("nan"))
    ledger.record(
        "paper-F-form",
        method=delay_uncertainty,
        reproduced="undefined at the robot's zero eigenvalue",
        verdict="flaw",
        explanation=(
            "The assumption is not 'without loss of generality': the paper's own robot has the eigenvalue 0 "
            "(theta' = omega), and the form divides by it (B0bar = S diag(-1/lambda) S^-1 B, D = S "
            "diag(e^(lambda a)/lambda)); its pieces diverge as lambda -> 0 although their sum tends to T - tau. "
            "So the example cannot have been computed with the stated form. Where it applies (nonzero "
            "eigenvalues; the hybrid keeps it there) it is conservative: |D| ~ 1/|lambda| whatever the delay "
            "range, so Petersen's lemma must absorb a perturbation far larger than the real variation of B0, "
            "and the certifiable alpha_1 drops (numbers). The centred form (midpoint and half-range of each "
            "eigen-channel) is valid at lambda = 0; the generic full-block form (D = delta I, F = (B0(tau) - "
            "B0(tau_c))/delta) has an envelope equal to the real variation of B0 and certifies the largest "
            f"alpha_1 here. The choice of form alone moves the certifiable log-rate by a factor {log_ratio:.1f} "
            "(paper hybrid vs generic)."
        ),
        evidence=Evidence(numbers=rows, figures=["alpha-region"]),
    )


def claim_noise_l2(ledger: Ledger, ctx: Context, sh: Shared) -> None:
    T, q = sh.T, sh.q
    rng = ctx.rng("fig5-noise")
    tt = np.arange(0.0, 10.0, T)
    xi = rng.standard_normal(tt.size) * math.sqrt(q / T)
    ledger.add_figure(
        "fig5-noise",
        figs.svg(figs.noise_figure(tt, xi, q, T)),
        f"Fig. 5 analogue: a sample of the environmental noise on one channel, continuous white noise of "
        f"intensity q = {q:g} as seen through a zero-order hold of period T = {T:g} s (variance q/T per "
        "sample). Its energy over [0, t] is about q t / T: it grows without bound in t and diverges as T -> 0.",
    )
    rows: dict[str, Any] = {
        "energy of the sampled noise over [0, 10 s], sum xi_k^2 T (expected q t/T)": _r([float(np.sum(xi**2) * T), q * 10 / T], 4),
        "expected energy over [0, t] for T = 0.01 / 0.001 s, t = 300 s": _r([q * 300 / 0.01, q * 300 / 0.001], 4),
    }
    for case in ("A", "B"):
        res = sh.sim(case, sh.eta, noisy=True)
        x = res.x  # (runs, nsave, N, n)
        z = x[:, :, 1:, :] - x[:, :, :1, :]
        e = np.sum(z**2, axis=(2, 3))  # ||ybar||^2 per saved sample
        h = sh.horizon(case)
        t = res.t
        w1 = (t >= 0.5 * h) & (t < 0.75 * h)
        w2 = t >= 0.75 * h
        rows[f"case {case}: E||y||^2 (y = z, the H_inf output) late windows [0.5h, 0.75h), [0.75h, h]"] = _r(
            [float(e[:, w1].mean()), float(e[:, w2].mean())], 4)
        rows[f"case {case}: so the output energy grows ~ linearly, rate E||y||^2 [1/s]"] = _r(float(e[:, w1 | w2].mean()), 4)
        rows[f"case {case}: gamma of the design"] = _r((sh.synth_a if case == "A" else sh.synth_b).gamma, 4)
    ledger.record(
        "noise-l2",
        method="consensus_verify.sim.networked (Van Loan noise covariance) + energy bookkeeping",
        reproduced="contradiction: white noise has unbounded energy",
        verdict="flaw",
        explanation=(
            "White noise is not in L2[0, inf): for intensity q > 0, E int_0^t |xi|^2 ds = infinity for every "
            "t (its sample paths are not even functions; any band-limited or sampled version has energy "
            "~ q t / T, unbounded in t). So the H_inf statement (19)-(20) -- sum |y|^2 <= gamma^2 sum |w|^2 for "
            "w in l2 -- says nothing about this noise. What the noise does instead (simulated): the "
            "disagreement reaches a stationary second moment E||y||^2 > 0, so the output energy grows linearly "
            "and the agents only reach a region (claim noise-convergence-region); and the mean-azimuth "
            "invariant random-walks, moving theta_inf away from 2.3 (claim consensus-values). The mean-square "
            "H2/covariance picture, not gamma, quantifies the region."
        ),
        evidence=Evidence(numbers=rows, figures=["fig5-noise", "fig6-states"]),
    )


#: The claims of the paper, in the order they are computed.
CLAIMS: list[Callable[[Ledger, Context, Shared], None]] = [
    claim_reduced_laplacian_eigenvalues,
    claim_theorem_1_corrected,
    claim_theorem_2_corrected,
    claim_case_b_same_rates,
    claim_consensus_values,
    claim_convergence_times,
    claim_longer_delay_slower,
    claim_more_loss_slower,
    claim_noise_region,
    claim_theorem_1,
    claim_theorem_2,
    claim_corollary,
    claim_paper_F_form,
    claim_noise_l2,
]


class _BackgroundSweep:
    """The ``delay-loss`` sweep of ``sweeps.py`` (another helper's module), run while the claims compute.

    ``sweeps.add_sweeps`` runs the sweep and then draws its figure; here the sweep
    (two joblib worker processes, no matplotlib) runs in a thread from the start and the
    figure is drawn in the main thread at the end (matplotlib is not thread-safe), with
    the same points, seed, CSV and caption as ``add_sweeps``.  A failure is reported in
    the notes, never fatal for the claims.
    """

    def __init__(self, ctx: Context) -> None:
        self.ctx = ctx
        self.result: Any = None
        self.error: str | None = None
        self.seconds = 0.0
        self._thread: threading.Thread | None = None
        self.mod: ModuleType | None = None
        if ctx.quick:
            # its 4 quick points cost ~20 s of CPU on two workers -- as much as the whole quick
            # reproduction; a smoke test does without it
            self.error = "skipped under --quick (run `consensus-verify reproduce fan` or the sweep CLI)"
            return
        try:
            self.mod: ModuleType | None = _load("sweeps")
        except Exception as exc:  # noqa: BLE001 - another helper's module; report, do not fail
            self.mod, self.error = None, f"{type(exc).__name__}: {exc}"
        if self.mod is not None:
            self.points = self.mod.QUICK_POINTS if ctx.quick else self.mod.DEFAULT_POINTS
            self.seed = ctx.seed("sweep-delay-loss")
            self.mod._picklable_by_value()
            self._env = os.environ.get("OPENBLAS_NUM_THREADS")
            os.environ["OPENBLAS_NUM_THREADS"] = "1"  # inherited by the worker processes
            ctx.progress(f"sweep delay-loss: {len(self.points)} points in the background")
            self._thread = threading.Thread(target=self._run, name="fan-sweep", daemon=True)
            self._thread.start()

    def _run(self) -> None:
        t0 = time.perf_counter()
        try:
            assert self.mod is not None
            self.result = self.mod.run_sweep(self.mod.delay_loss_point, self.points, seed=self.seed,
                                             n_jobs=2, progress=False)
        except Exception as exc:  # noqa: BLE001
            self.error = f"{type(exc).__name__}: {exc}"
        self.seconds = time.perf_counter() - t0

    def finish(self, ledger: Ledger) -> None:
        if self._thread is not None:
            self._thread.join()
            if self._env is None:
                os.environ.pop("OPENBLAS_NUM_THREADS", None)
            else:
                os.environ["OPENBLAS_NUM_THREADS"] = self._env
        if self.result is None or self.mod is None:
            ledger.notes.append(f"sweep delay-loss did not run: {self.error}")
            return
        mod, res = self.mod, self.result
        Path(self.ctx.out_dir).mkdir(parents=True, exist_ok=True)
        res.to_csv(Path(self.ctx.out_dir) / "sweep-delay-loss.csv")
        best = mod.largest_certifiable_delay(res)
        text = ", ".join(
            f"p = {p:g}: {'none' if math.isnan(d) else f'{1e3 * d:g} ms'}" for p, d in sorted(best.items())
        )
        ledger.add_figure(
            "sweep-delay-loss",
            mod.delay_loss_figure(res),
            "Sweep over (delay range, loss rate) (reproductions/fan/sweeps.py): circles are points where the "
            "corrected LMIs with Lemma 2's rate condition gave a certificate (re-checked without the solver); "
            "the black line is the loss rate beyond which the notes' fixed gain is not mean-square stable "
            f"(exact test). Largest certifiable delay on the grid: {text}. Table: sweep-delay-loss.csv.",
        )


def reproduce(ledger: Ledger, ctx: Context) -> None:
    """Record every claim of ``published.toml`` (the runner then calls ``ledger.finalize()``)."""
    t_start = time.perf_counter()
    sweep = _BackgroundSweep(ctx)
    sh = Shared(ctx)
    sh.ctx_spec = ledger.spec
    for claim in CLAIMS:
        t0 = time.perf_counter()
        claim(ledger, ctx, sh)
        sh.claim_times[claim.__name__] = time.perf_counter() - t0
    t0 = time.perf_counter()
    _states_figures(ledger, sh)
    sh.claim_times["_states_figures"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    sweep.finish(ledger)
    sh.claim_times["sweep delay-loss: waiting at the end"] = time.perf_counter() - t0
    sh.timings["sweep delay-loss (background, 2 processes)"] = sweep.seconds
    if "sweep-delay-loss" in ledger.figures:
        ledger.claims["corollary-admissible-loss"].evidence.figures.append("sweep-delay-loss")
    total = time.perf_counter() - t_start
    groups: dict[str, float] = {}
    for k, v in sh.timings.items():
        g = k.split(":")[0].split(" (")[0]
        groups[g] = groups.get(g, 0.0) + v
    summary = {k: round(v, 1) for k, v in sorted(groups.items())} | {"total reproduce()": round(total, 1)}
    for cid in ("theorem-1-corrected", "theorem-2-corrected"):
        ledger.claims[cid].evidence.numbers["wall times of this run [s] (synthesis, simulation, ...)"] = summary
    lines = [f"{k}: {v:.1f} s" for k, v in sorted(sh.timings.items())]
    lines += ["", "per claim (including what it triggered first, and its figures):"]
    lines += [f"{k}: {v:.1f} s" for k, v in sh.claim_times.items()]
    ledger.notes.append(
        "Timings of this reproduction (wall clock, this machine"
        f"{', quick mode' if ctx.quick else ''}; OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset')}):\n"
        + "\n".join(lines) + f"\ntotal reproduce(): {total:.1f} s"
    )
