"""Reproduce the claims of Fan et al., "Consensus in multi-agent system with communication
constraints based on asynchronous dynamics".

Run with ``consensus-verify reproduce fan``.  The published values and the paper's inputs are in
``published.toml`` next to this file (``ctx.inputs``); this script only computes.

To add a claim: add its ``[[claims]]`` entry to ``published.toml`` (with ``covers``, the ids of
``inventory.toml`` it settles), write a function ``claim_<something>(ledger, ctx, shared)`` that
computes it with the library and records it -- ``ledger.compare`` for a number,
``ledger.check`` with a :class:`~consensus_verify.claims.Predicate` (and a
:class:`~consensus_verify.claims.Witness` for a flaw) for an inequality, criterion or existence
statement, ``ledger.not_checked`` otherwise -- with the ``inputs`` it rests on, ``fitted`` if an
input was chosen from the published value, and a ``Robustness`` record for guessed inputs; then
append it to ``CLAIMS``.  The verdict is computed by the ledger, never set here.  Expensive
results (the syntheses, the Monte Carlo simulations, the robustness sweeps) are computed once, on
first use, by :class:`Shared` and reused by every claim that needs them.

Helper modules of this folder (loaded by path, under private names): ``robot.py`` (the plant
from [inputs.robot]), ``analysis.py`` (mean-trajectory convergence times, Lyapunov exponents,
loss-burst energies, complex subsystems), ``checks.py`` (the claims on the paper's modelling and
proof steps, scope and the H-infinity bound), ``sweeps.py`` (the sweeps), ``figures.py``
(matplotlib).  The mathematics behind every claim is in ``derivations.md``.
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
from consensus_verify.claims import Evidence, Ledger, Predicate, Robustness, Tolerance, Witness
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
sweeps_mod = _load("sweeps")

COORDS = ("v", "theta", "omega")
#: (case, which eta) of each convergence-time figure of the paper.
FIGURE_CONFIG = {"fig6": ("A", "first"), "fig7": ("A", "second"), "fig8": ("B", "first"), "fig9": ("B", "second")}


_r = analysis.round_evidence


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
        self.ctx_spec: Any = None  # set by reproduce() (the PaperSpec: comparison targets, ranges)
        n_robots = 2 if self.quick else 6
        self.robot_sweep_bg = _BackgroundSweep(
            ctx, "robot-range", sweeps_mod.robot_point,
            sweeps_mod.robot_points(n_robots, seed=ctx.seed("robot-range-points"), quick=self.quick),
        )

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


    # -- robustness over the guessed inputs -----------------------------------------------------
    delay_loss_bg: Any = None  # set by reproduce() (None under --quick)

    @cached_property
    def robot_sweep(self) -> Any:
        """The ``robot-range`` sweep (sweeps.robot_point over [ranges] of the robot): waits for it."""
        self.ctx.progress("waiting for the robot-range sweep")
        t0 = time.perf_counter()
        res = self.robot_sweep_bg.result()
        self._timed("sweep robot-range: waiting", t0)
        return res

    def varied(self, *names: str) -> dict[str, str]:
        """``{input: its plausible range in words}`` from published.toml ``[ranges]``."""
        rng = self.ctx_spec.ranges
        missing = [n for n in names if n not in rng]
        if missing:
            raise ValueError(f"published.toml lacks [ranges.{missing[0]}]")
        return {n: rng[n].describe() for n in names}

    ROBOT_GUESSES = ("M", "I_v", "I_w", "r", "l", "disturbance")

    def robot_robustness(self, column: str, reading: str, **extra: str) -> Robustness:
        """Robustness of a claim over the guessed robot (column ``column`` of the robot-range sweep).

        ``extra`` names further guessed inputs and how the sweep treats them (e.g. an input that
        does not enter the swept quantity).
        """
        return Robustness.from_sweep(self.robot_sweep, column,
                                     {**self.varied(*self.ROBOT_GUESSES, "k"), **extra}, reading=reading)

    def robot_inputs(self, **extra: str) -> dict[str, str]:
        """The inputs of a claim that rests on the example's robot (statuses of published.toml)."""
        return {"robot parameters M, I_v, I_w, r, l, k (garbled)": "guess", "noise input G (unreadable)": "guess",
                "yaw damping b (from the consensus azimuth 2.3)": "reconstructed",
                "robot structure (32)-(33)": "reconstructed", "T, delay ranges, eta": "structure", **extra}

    @cached_property
    def noise_sweep(self) -> Any:
        """The noise readings (q over [ranges.noise_intensity], both G readings), exact and serial."""
        from consensus_verify.sweep import grid, run_sweep

        rq = self.ctx_spec.ranges["noise_intensity"]
        qs = [rq.low, float(np.sqrt(rq.low * rq.high)), rq.high]
        pub = self.ctx_spec.claim("consensus-values").published.value
        pts = grid(q=qs, disturbance=list(self.ctx_spec.ranges["disturbance"].values))
        for p in pts:
            p.update(K=self.gain("A").round(12).tolist(), horizon=float(self.inp["noise"]["paper_horizon"]),
                     published=float(pub[1]), version=sweeps_mod.POINT_VERSION)
        t0 = time.perf_counter()
        res = run_sweep(sweeps_mod.noise_point, pts, seed=self.ctx.seed("sweep-noise"), backend="serial",
                        progress=False, cache_dir=self.ctx.cache_dir / "noise")
        self._timed("sweep noise (serial, exact)", t0)
        return res

    @cached_property
    def same_triple(self) -> dict[str, Any]:
        """Case B's certified (gamma, alpha_1, alpha_2), solved and certified for case A as well."""
        b = self.synth_b
        a2 = float(b.alpha_2)
        t0 = time.perf_counter()
        out: dict[str, Any] = {"triple": (b.gamma, b.alpha_1, a2), "case_b_margin": b.certificate.min_margin}
        try:
            sol = self.builder("A").solve(b.alpha_1, a2)
            cert = certify(self.problem("A"), sol.K, sol.P, b.gamma, b.alpha_1, a2,
                           n_grid=41 if self.quick else int(self.inp["synthesis"]["n_grid"]))
            out.update(case_a_margin=cert.min_margin, case_a_valid=cert.valid, case_a_gamma_min=sol.gamma_min,
                       certificate=cert, case_a_K=sol.K)
        except SynthesisError as exc:
            out.update(case_a_margin=float("-inf"), case_a_valid=False, error=str(exc))
        self._timed("synthesis A: case B's triple", t0)
        return out

    @cached_property
    def redesigned(self) -> dict[tuple[str, float], Any]:
        """Gains re-designed at each second loss rate (corrected theorems at that eta), with their times.

        ``{(case, eta): (K, expected-trajectory times) or None}`` (``None``: no certified gain with
        eq. (16) at that rate on the alpha_2 grid).
        """
        self.ctx.progress("gains re-designed at the second loss rates (both cases)")
        t0 = time.perf_counter()
        pl = self.robot.plant
        out: dict[tuple[str, float], Any] = {}
        sigmas = (6.0,) if self.quick else (3.0, 6.0, 12.0)
        for case in ("A", "B"):
            for e2 in self.second_etas:
                prob = SampledConsensusProblem.create(pl.A, pl.B, pl.C, pl.G, self.lam, self.T, self.tau_range(case),
                                                      e2, case=case)  # type: ignore[arg-type]
                bld = SampledHinfSynthesis(prob)
                best = None
                for sg in sigmas:
                    a2 = math.exp(-sg * self.T)
                    a1 = max_certifiable_alpha1(bld, a2, rtol=self.rtol)
                    if math.isfinite(a1) and (best is None or a1**e2 * a2 ** (1 - e2) > best[0]):
                        best = (a1**e2 * a2 ** (1 - e2), a1, a2)
                res = None
                if best is not None and best[0] > 1:
                    a1 = math.exp((0.5 * math.log(best[0]) - (1 - e2) * math.log(best[2])) / e2)
                    try:
                        res = synthesize(prob, alphas=(a1, best[2]), builder=bld, n_grid=21 if self.quick else 41)
                    except SynthesisError:
                        res = None
                out[(case, e2)] = None if res is None else (res.K, analysis.mean_trajectory_settling(
                    prob, res.K, e2, self.x0, self.horizon(case), float(self.sim_cfg["settle_fraction"])))
        self._timed("synthesis: gains re-designed per loss rate", t0)
        return out

    @cached_property
    def synth_ms(self) -> SynthesisResult:
        """Mean-square mode (derivations.md, A gamma of the right kind), case A: certified gamma_ms."""
        self.ctx.progress("case A, mean-square mode: rate, gamma, certificate")
        t0 = time.perf_counter()
        bld = SampledHinfSynthesis(self.problem("A"), mode="MS")
        amax = max_certifiable_alpha1(bld, None, rtol=self.rtol)
        res = synthesize(self.problem("A"), alphas=math.sqrt(amax), mode="MS", builder=bld,
                         n_grid=41 if self.quick else int(self.inp["synthesis"]["n_grid"]))
        self._timed("synthesis A: mean-square mode", t0)
        return res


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
    # sigma(L) = {0} u sigma(Lbar) (derivations.md, The reduction): the spectrum of L without one zero.
    rest = np.delete(eig_l, np.argmin(np.abs(eig_l)))
    spectrum_gap = float(
        np.max(np.abs(np.sort_complex(rest) - np.sort_complex(eig_bar.astype(complex))))
    )

    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ax.axhline(0, color="0.7", lw=0.8)
    ax.axvline(0, color="0.7", lw=0.8)
    ax.plot(eig_l.real, eig_l.imag, "o", ms=13, mfc="none", mew=1.8, label="eig(L)")
    ax.plot(eig_bar.real, eig_bar.imag, "x", ms=10, mew=1.8, label=r"eig($\bar L$)")
    ax.set_xlabel("Re $\\lambda$ [1] (dimensionless: a_ij = 1)")
    ax.set_ylabel("Im $\\lambda$ [1]")
    ax.set_xlim(-0.5, float(np.max(eig_l.real)) + 1)
    ax.set_ylim(-1, 1)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    ax.set_title(f"Laplacian spectra, {adjacency.shape[0]} agents")
    fig.tight_layout()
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
        inputs={"adjacency of the complete graph (Sec. 5, Fig. 4 text)": "verbatim"},
        explanation="For the complete digraph L = N I - 11' and Lbar = N I exactly (derivations.md, The reduction).",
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
            f"{fig_name}-states", f,
            f"States of the five robots (one Monte Carlo run of {sh.runs}), case {case}, eta = {eta:g}, "
            f"initial states of the paper, gain of claim theorem-{'1' if case == 'A' else '2'}-corrected. "
            f"Insets: t in [{zoom[0]:g}, {zoom[1]:g}] s, the noise-limited convergence region "
            f"(half-widths {', '.join(f'{h:.2g}' for h in half)} for v, theta, omega).",
            tight=False,  # fixed layout (subplots_adjust): one draw less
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
        "the same probability across [ranges.noise_intensity] (q: p)": {
            f"q={row['q']:g}, G={row['disturbance']}": _r(row["p_round"], 4) for row in sh.noise_sweep.rows},
    }
    ledger.add_figure(
        "consensus-azimuth",
        figs.azimuth_figure(
            {
                f"common events, no noise ({len(allc)} runs, all configs)": allc[:, 1],
                f"independent per-agent events, case A ({sh.runs} runs)": indep["A"],
                f"independent per-agent events, case B ({sh.runs} runs)": indep["B"],
                f"common events, noise q = {sh.q:g}, case B, {sh.horizon('B'):g} s": noisy["B"][:, 1],
            },
            float(limit[1]), (th_pub - half, th_pub + half), f"rounds to {th_pub:g}",
        ),
        "Consensus azimuth over Monte Carlo runs. With one delay/loss event per sample for the whole "
        "network (the paper's model) the mean follows the open loop and theta_inf equals "
        "mean(theta0) + mean(omega0)/b exactly; per-agent (independent) events and noise move it.",
    )
    ledger.compare(
        "consensus-values",
        [float(v) for v in reproduced],
        method="consensus_verify.sim.networked.simulate_network + consensus_verify.plants.open_loop_limit",
        tolerance=Tolerance(1, "rounding", "the paper prints 0, 2.3 and 0 to one decimal"),
        inputs={"initial states (Sec. 5)": "verbatim", "yaw damping b": "reconstructed",
                "gain K (the suite's certified gain; the paper's is garbled)": "reconstructed"},
        fitted="the yaw damping b = 16/15 was solved from the published consensus azimuth 2.3 "
               "(theta_inf = mean theta0 + mean omega0 / b), so theta -> 2.3 holds by construction",
        headline=f"theta_inf = {reproduced[1]:.4f} by construction of b (v, omega -> 0 for any stabilising gain); "
                 f"per-node events give {min(indep['A'].min(), indep['B'].min()):.3f}-"
                 f"{max(indep['A'].max(), indep['B'].max()):.3f}",
        explanation=(
            "Not reproducible from what the paper gives: to check theta -> 2.3 independently the paper would "
            "have to print the robot's friction and inertia (its b = 2 c l^2/(I_v r^2 + 2 I_w l^2)). "
            "v -> 0 and omega -> 0 hold for any stabilising gain because a, b > 0. theta -> 2.3 is NOT an "
            "independent confirmation: the yaw damping b = 16/15 was chosen from this very number "
            "(published.toml [inputs.robot]). What the computation does show: 2.3 = mean(theta0) + "
            "mean(omega0)/b holds to round-off for every gain, delay, case and loss rate, because the "
            "complete graph is balanced (1'L = 0), so sum_i u_i = 0 whenever all agents share one "
            "sample/delay/loss event, the mean follows the open loop, and w = (0, 1, 1/b) is a left null "
            "vector of A. What breaks it: per-agent (independent) delays and losses -- what the paper's "
            "per-node TrueTime simulation does -- and noise (a random walk of the invariant); numbers below "
            "(derivations.md, Why the consensus azimuth is 2.3)."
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
        ratio = np.asarray(pub) / med
        expl = (
            "Not reproducible from what the paper gives: it would have to print its gain K, the robot's "
            "seven parameters, the noise input G and intensity, and say how it measures a convergence time "
            "(all garbled or absent; inventory F5.3, F5.4, F5.20). What was computed with the suite's own "
            f"certified gain (claim theorem-{'1' if case == 'A' else '2'}-corrected) on the guessed robot: "
            f"the published times are {np.min(ratio):.2g}-{np.max(ratio):.2g} times ours. Scaling our gain by "
            f"s = {s:.3g} reproduces the published azimuth time ({imp[case].times[1]:.0f} s at eta 0.9), i.e. "
            f"the paper's loop behaves like a gain ~{1 / s:.0f}x smaller (nothing in Theorems 1-2 asks for "
            f"speed; the published azimuth time corresponds to a decay of ln(50)/{pub[1]:g} s = "
            f"{math.log(1 / sf) / pub[1]:.3f} 1/s). At s K the v time is {at_s[0]:.1f} s (published {pub[0]:g} s): "
            f"v decays at least at the open-loop rate a = {a:.2f} 1/s of the guessed robot, which depends only on "
            "the guessed mass, wheel inertia and radius -- so these numbers say nothing about the paper's robot "
            "(derivations.md, What cannot be reproduced)."
        )
        ledger.compare(
            f"convergence-times-{fig}",
            [float(v) for v in med],
            method="consensus_verify.sim.networked.simulate_network (settling_time)",
            tolerance=Tolerance(0.1, "rel", "the paper reads 'about 11s' off its figures: 10 %"),
            inputs={"the paper's gain K": "unrecoverable", "robot parameters": "unrecoverable",
                    "noise input G and intensity": "unrecoverable",
                    "definition of the convergence time (2 % settling)": "guess",
                    "initial states": "verbatim", "T, delay range, eta": "structure",
                    **({"second loss rate": "unrecoverable"} if which == "second" else {})},
            headline=(f"not reproducible: K, robot and noise are garbled; the suite's gain gives "
                      f"{', '.join(f'{t:.3g}' for t in med)} s vs {', '.join(f'{t:g}' for t in pub)} s"),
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
        figs.implied_gain_figure(curves, {"A": sh._published_time("fig6"), "B": sh._published_time("fig8")},
                                          {c: imp[c].scale for c in ("A", "B")}),
        "Convergence times (2 % settling of the expected disagreement, eta = 0.9) when our certified gain "
        "is scaled by s; dotted lines: the published times of Figs. 6 (A) and 8 (B). On the guessed robot only "
        "a ~100x smaller gain gives the paper's azimuth times, and no scale gives its line-velocity times. A time "
        "that is infinite (not settled within the horizon) is not plotted on the log axis; it is marked by a "
        "triangle at the top edge.",
    )


def claim_longer_delay_slower(ledger: Ledger, ctx: Context, sh: Shared) -> None:
    """Case B (longer delay) converges more slowly than case A."""
    rows: dict[str, Any] = {}
    gaps = []
    for eta in sh.etas:
        ta = np.median(sh.sim("A", eta, noisy=True).settling_time, axis=0)
        tb = np.median(sh.sim("B", eta, noisy=True).settling_time, axis=0)
        rows[f"eta={eta:g}: case A median (v, theta, omega) [s]"] = _r(ta, 4)
        rows[f"eta={eta:g}: case B median [s]"] = _r(tb, 4)
        gaps.append(float(np.min(tb - ta)))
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
    KA_common = sh.same_triple.get("case_a_K")
    if KA_common is not None:  # the paper's design rule: one (gamma, alpha_1, alpha_2) for both cases
        rows["one triple for both cases (case B's): case-A gain's expected-trajectory times [s]"] = _r(
            sh.mean_times("A", sh.eta, K=KA_common), 4)
        rows["one triple for both cases: case-B gain's expected-trajectory times [s]"] = _r(sh.mean_times("B", sh.eta), 4)
    same_ok = bool(np.all(same_b > same_a))
    rows["paper: Fig. 8 / Fig. 6 times"] = _r(np.asarray(sh._published_time("fig8")) / np.asarray(sh._published_time("fig6")), 4)
    slack = min(gaps)
    ok = slack > 0
    ledger.check(
        "longer-delay-slower",
        predicate=Predicate("every case-B median convergence time exceeds the case-A one (v, theta, omega; "
                            "every loss rate; each case with its own theorem's gain)", slack, strict=True),
        method="simulate_network medians (own gains) + mean-trajectory times (same gain)",
        inputs=sh.robot_inputs(**{"the paper's gain K (the ordering of the times depends on it)": "unrecoverable",
                                  "gain K of the check (the suite's certified gains)": "reconstructed",
                                  "noise intensity q": "guess", "definition of the convergence time": "guess",
                                  "initial held input h0": "guess", "delay distribution": "guess"}),
        robustness=sh.robot_robustness(
            "longer_delay_slower", "the expected-trajectory times of case B exceed those of case A in every "
            "coordinate at every loss rate (each case with the gain certified for that robot)",
            **{"noise intensity q": "does not enter the expected trajectory (zero-mean noise)",
               "definition of the convergence time": sh.varied("settle_fraction")["settle_fraction"],
               "initial held input h0": sh.varied("h0")["h0"],
               "delay distribution": sh.varied("delay_distribution")["delay_distribution"]}),
        computed={"smallest case-B minus case-A median [s]": slack},
        headline=(("not reproducible (the paper's gain is garbled); on the suite's loops, each case with its own "
                   f"theorem's gain, case B is slower by at least {slack:.2g} s" if ok else
                   "not reproducible (the paper's gain is garbled); on the suite's loops not every case-B time "
                   f"exceeds case A's (smallest difference {slack:.2g} s)")
                  + f"; with one and the same gain (case B's) the longer delay {'also slows' if same_ok else 'does not slow'} "
                  f"the loop: theta {same_a[1]:.3g} s (case-A delays) vs {same_b[1]:.3g} s (case-B delays)"),
        explanation=(
            "Not reproducible as a statement about the paper's loops: which case converges faster depends on the "
            "gains, and the paper's gains are garbled (as for claims convergence-times-fig6..9); the paper would "
            "have to print K for both cases (and the robot's parameters). What is computed is the suite's "
            "designed loops. "
            + ("There the figure-to-figure observation holds (each case with the gain of its own theorem). " if ok else
               "There not every case-B time exceeds its case-A time. ")
            + "The cause, measured: the certifiable rate shrinks with the longer delay, so Theorem 2's gain is "
            f"{gA / gB:.1f}x smaller than Theorem 1's. "
            + ("With one and the same gain the longer delay alone hardly matters -- it even converges slightly "
               "faster here (same-gain rows) -- so the slowdown comes from the design, not from the delay: the "
               "paper's causal reading ('the time delay is longer, so the convergence time is longer') is not "
               "supported, only the figure-to-figure observation (derivations.md, What cannot be reproduced)."
               if not same_ok else
               "With one and the same gain the longer delay also slows the loop (same-gain rows).")
        ),
        evidence=Evidence(numbers=rows, figures=["fig6-states", "fig8-states"]),
    )


def claim_more_loss_slower(ledger: Ledger, ctx: Context, sh: Shared) -> None:
    """Higher loss rate -> slower; paired Monte Carlo differences (coupled events)."""
    rows: dict[str, Any] = {}
    slacks = []
    indep_slacks = []
    for case in ("A", "B"):
        for kind, acc in (("common", slacks), ("independent", indep_slacks)):
            base = sh.sim(case, sh.eta, noisy=True, kind=kind).settling_time
            for e2 in sh.second_etas if kind == "common" else [sh.eta_of("second")]:
                d = sh.sim(case, e2, noisy=True, kind=kind).settling_time - base
                mean, se = d.mean(axis=0), d.std(axis=0, ddof=1) / math.sqrt(d.shape[0])
                tag = "" if kind == "common" else " (per-node events)"
                rows[f"case {case}{tag}, eta {sh.eta:g} -> {e2:g}: paired mean change (v, theta, omega) [s]"] = _r(mean, 3)
                rows[f"case {case}{tag}, eta {sh.eta:g} -> {e2:g}: standard error [s]"] = _r(se, 3)
                acc.append(float(np.min(mean - 2 * se)))
        s = sh.implied[case].scale
        t9 = sh.mean_times(case, sh.eta, scale=s)
        for e2 in sh.second_etas:
            t2 = sh.mean_times(case, e2, scale=s)
            rows[f"case {case}, gain x{s:.3g} (paper-like speed): times at eta {e2:g} / eta {sh.eta:g}"] = _r(t2 / t9, 4)
    # the other reading of the design rule: a gain re-designed at each loss rate (eq. (16) depends on eta)
    red_hold = []
    for e2 in sh.second_etas:
        ok_e2 = True
        for case in ("A", "B"):
            got = sh.redesigned[(case, e2)]
            base_t = sh.mean_times(case, sh.eta)
            if got is None:
                rows[f"re-designed at eta {e2:g}, case {case}"] = "no certified gain with eq. (16) at this rate"
                ok_e2 = False
                continue
            rows[f"re-designed at eta {e2:g}, case {case}: expected-trajectory times vs the eta-0.9 design [s]"] = _r(
                [list(got[1]), list(base_t)], 4)
            ok_e2 = ok_e2 and bool(np.all(got[1] > base_t))
        red_hold.append(ok_e2)
    # the loss rate reaches the simulation: lost packets of the coupled runs (same seed as the claims' runs)
    pl = sh.robot.plant
    for case in ("A", "B"):
        counts = {}
        for e in sh.etas:
            ev = simulate_network(pl.A, pl.B, sh.gain(case), sh.adjacency, sh.x0, T=sh.T, tau_range=sh.tau_range(case),
                                  eta=float(e), horizon=sh.horizon(case), runs=sh.runs, events="common",
                                  seed=ctx.seed(f"sim-{case}-common"), delay_levels=int(sh.sim_cfg["delay_levels"]),
                                  store="final", keep_events=True).events
            assert ev is not None
            lost = (~ev.received).sum(axis=0)
            counts[e] = lost
            rows[f"case {case}, eta {e:g}: lost packets per run (mean, min, max) of {ev.steps} samples"] = _r(
                [float(lost.mean()), int(lost.min()), int(lost.max())], 5)
        nested = all(bool(np.all(counts[e] >= counts[sh.eta])) for e in sh.second_etas)
        rows[f"case {case}: every run loses at least as many packets at the lower reception rates (coupled)"] = nested
    pub = {f: sh._published_time(f) for f in FIGURE_CONFIG}
    rows["published: Fig. 7 / Fig. 6"] = _r(np.asarray(pub["fig7"]) / np.asarray(pub["fig6"]), 4)
    rows["published: Fig. 9 / Fig. 8"] = _r(np.asarray(pub["fig9"]) / np.asarray(pub["fig8"]), 4)
    slack = min(slacks)
    ok = slack > 0
    ledger.check(
        "more-loss-slower",
        predicate=Predicate("a higher loss rate lengthens every convergence time: paired mean change > 2 "
                            "standard errors (every coordinate, both cases, both readings of the second rate)",
                            slack, strict=True),
        method="simulate_network with coupled events (same seed: a packet lost at eta 0.9 is lost at 0.85 too)",
        inputs=sh.robot_inputs(**{"the paper's gain K (the size of the loss effect depends on it)": "unrecoverable",
                                  "gain K of the check (the suite's certified gains)": "reconstructed",
                                  "second loss rate": "guess", "noise intensity q": "guess",
                                  "definition of the convergence time": "guess",
                                  "initial held input h0": "guess", "delay distribution": "guess",
                                  "design rule for the second loss rate": "guess"}),
        robustness=_with_redesign(sh.robot_robustness(
            "more_loss_slower", "the expected-trajectory times at both second rates exceed those at eta = 0.9 "
            "in every coordinate, both cases (one gain for all rates, certified for that robot)",
            **{"second loss rate": sh.varied("second_eta")["second_eta"],
               "noise intensity q": "does not enter the expected trajectory (zero-mean noise)",
               "definition of the convergence time": sh.varied("settle_fraction")["settle_fraction"],
               "initial held input h0": sh.varied("h0")["h0"],
               "delay distribution": sh.varied("delay_distribution")["delay_distribution"]}), sh, red_hold),
        computed={"smallest paired change minus 2 standard errors [s]": slack,
                  "the same with per-node events [s]": min(indep_slacks)},
        headline=("not reproducible (the paper's gain is garbled); on the suite's loops "
                  + ("a higher loss rate slows every coordinate" if ok else
                     f"there is no consistent slowdown: paired changes of hundredths of a second (slack {slack:.2g} s; "
                     f"per-node events {min(indep_slacks):.2g} s) against the published +5-13 %")),
        explanation=(
            "Not reproducible as a statement about the paper's loops: how much a lost packet slows the loop "
            "depends on the gain, and the paper's gains are garbled (as for claims convergence-times-fig6..9); "
            "the paper would have to print K (and the robot's parameters). What is computed is the suite's "
            "designed loops. ") + ("On them a higher loss rate slows every coordinate." if ok else (
            "With the certified gains a higher loss rate changes the convergence times by hundredths of a "
            "second, and not towards slower (paired differences below): a lost packet only holds the previous "
            "input for one more period, which barely matters when the loop is well inside its mean-square "
            "stability region. Even at the paper-like speed (our gain scaled to the paper's azimuth time) the "
            "expected-trajectory model gives ratios near 1, far below the published +5-13 %. Per-node "
            "(independent) delays and losses, as in the paper's TrueTime network, do not produce the slowdown "
            "either (rows 'per-node events'; claim common-events). Across the plausible robots the "
            "expected-trajectory times show no slowdown (robustness; derivations.md, Robustness over the guessed inputs). "
            "The other reading of the design rule -- a gain re-designed for the higher loss rate, whose certifiable "
            "rate is smaller -- does slow some cases (rows 're-designed'), as the longer delay does through its "
            "smaller gain; it holds for both cases at "
            + (", ".join(f"eta {e:g}" for e, h in zip(sh.second_etas, red_hold, strict=True) if h) or "neither second rate")
            + "."
        )),
        evidence=Evidence(numbers=rows, figures=["fig6-states", "fig7-states"]),
    )


def claim_noise_region(ledger: Ledger, ctx: Context, sh: Shared) -> None:
    """With noise the disagreement settles to a nonzero floor; without, to round-off."""
    rows: dict[str, Any] = {}
    ratios: dict[str, np.ndarray] = {}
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
        ratios[case] = floor_n / np.maximum(floor_0, 1e-300)
    ratio_min = min(float(np.min(v)) for k, v in ratios.items())
    slack = math.log10(ratio_min) - 3.0
    ns = sh.noise_sweep
    rms = {f"q={r['q']:g}, G={r['disturbance']}": _r(r["disagreement_rms"], 3)
           for r in ns.rows}
    rows["stationary rms disagreement of one subsystem (v, theta, omega) across [ranges.noise_intensity], exact"] = rms
    finite = all(bool(np.all(np.isfinite(np.asarray(r["disagreement_rms"], dtype=float)))) for r in ns.rows)
    ms_rad = float(sh.synth_a.ms_radius)
    rows["mean-square radius of the case-A loop at eta (< 1: finite stationary second moment)"] = _r(ms_rad, 6)
    slack = min(slack, 1.0 - ms_rad, 1.0 if finite else -1.0)
    ledger.check(
        "noise-convergence-region",
        predicate=Predicate("with noise the loop stays stable and only a region is reached: the late disagreement "
                            "stays > 1000x the noise-free one (log10 of the smallest ratio minus 3), the stationary "
                            "second moment is finite at every swept noise reading, and the mean-square radius is "
                            "< 1 (1 minus it): the smallest", slack),
        method="simulate_network with and without white noise (same events); stationary second moment (sweeps.noise_point)",
        inputs=sh.robot_inputs(**{"noise intensity q": "guess",
                                  "gain K (the suite's certified gain)": "reconstructed"}),
        robustness=Robustness.from_sweep(
            ns, "region", {**sh.varied("noise_intensity", "disturbance"),
                           **{k: "fixed at [inputs.robot]: the stationary second moment is positive for every "
                                 "mean-square stable loop with q > 0 (derivations.md, Noise: white noise is not in L2)"
                              for k in ("M", "I_v", "I_w", "r", "l")}},
            reading="the exact stationary disagreement of a subsystem is positive"),
        computed={"smallest late-disagreement ratio noisy / noise-free": ratio_min},
        headline=(f"the loop stays stable under noise (MS radius {ms_rad:.4f} < 1, finite stationary disagreement at "
                  f"every swept noise reading) and reaches only a region (late disagreement >= {ratio_min:.2g} x the noise-free one)"),
        explanation=(
            "The observation holds: the loop stays stable under noise (mean-square radius < 1, finite stationary "
            "disagreement at every swept noise reading), and it reaches a region, not exact consensus. The "
            "'region' half cannot fail for q > 0 and a stable loop; the 'stays stable' half (item F-A7) could. "
            "This claim does not decide the attribution of the region (items F5.24, F5.43: claim "
            "region-attribution): without noise the agents agree to round-off (the delay uncertainty "
            "alone leaves no region -- the loop is exponentially stable in mean square); with white noise the "
            "disagreement fluctuates at a stationary level that scales with sqrt(q) and is fixed by the loop's "
            "second-moment dynamics (rows across q), not by gamma: the H-infinity level concerns finite-energy "
            "inputs (claims noise-l2, hinf-unweighted-bound)."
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
    sh.theorem1_rate_bound = worst
    # P != Q: V = diag(P, Q) in the paper's coordinates with the certified gain fixed (convex), at rate
    # pairs that cover every pair with eq. (16) (analysis.diag_pq_cover)
    from consensus_verify.closed_loop import case_a_modes

    K = sh.gain("A")
    fam_p = [case_a_modes(prob.discretization(float(t)), K, coords="paper").psi1 for t in prob.tau_grid(11)]
    psi2_p = case_a_modes(prob.discretization(0.5 * prob.T), K, coords="paper").psi2
    n_pairs = 8 if sh.quick else 20
    cover = analysis.diag_pq_cover(fam_p, psi2_p, prob.n_states, sh.eta, n_pairs)
    diag_best = float(cover["largest"])
    at_cert = analysis.diag_pq_margin(fam_p, psi2_p, prob.n_states, sh.synth_a.alpha_1, float(sh.synth_a.alpha_2))
    rows["P != Q: V = diag(P, Q), certified case-A gain fixed, 11 delays: rate pairs covering (16) (alpha_1, alpha_2)"] = _r(
        cover["pairs"], 6)
    rows["P != Q: best margin t (P, Q >= I, tr <= 1e4; t > 0 iff feasible) at each pair"] = _r(cover["margins"], 4)
    rows["P != Q: the pairs' lower end a_0 = rho(Psi_1)^(eta/(1-eta)) (Lemma 4), rho(Psi_1)"] = _r([cover["a0"], cover["rho_1"]], 6)
    rows["P != Q: margin at the certified (alpha_1, alpha_2) of claim theorem-1-corrected"] = _r(at_cert, 4)
    sh._timed("theorems as printed", t0)
    proof = (
        "Proof (derivations.md, Theorem 1 as printed is infeasible). With V = Z'diag(P, P)Z in the paper's coordinates Z = [z; zbar]: in S1 "
        "the second block row of Psi_1 is [I, 0], so for Z = [z; 0], V(Psi_1 Z) = |Psi_11 z|_P^2 + |z|_P^2 >= "
        "V(Z): alpha_1 <= 1. In S2 zbar is kept, so for Z = [0; zbar] with K zbar = 0 (K is 2x3, it has a null "
        "vector) Psi_2 Z = Z: alpha_2 <= 1 for EVERY Lyapunov matrix. Hence alpha_1^eta alpha_2^(1-eta) <= 1 "
        "and (16) fails, whatever P and K. With P != Q the substitution Y = K X linearises only one block: "
        "K P^-1 and K Q^-1 both appear, a bilinear problem (one gain in two blocks), and the obstruction for S1 no "
        "longer applies (a small Q lets V fall in S1); S2 still forces alpha_2 < 1. With the gain fixed the "
        "conditions are linear in (P, Q): the rows 'P != Q' solve them at rate pairs that cover every pair with "
        "(16) (feasibility is monotone in alpha_1 and alpha_2; Lemma 4 bounds alpha_2 from below), for the "
        "certified case-A gain only -- other gains are not tested."
    )
    ledger.check(
        "theorem-1",
        predicate=Predicate("the printed structure admits rates with eq. (16): the larger of (P = Q, any gain) the "
                            "best bound on alpha_1^eta alpha_2^(1-eta) over the Lyapunov matrices tried minus 1, and "
                            "(P != Q, V = diag(P, Q), certified gain fixed) the best margin over rate pairs covering (16)",
                            max(worst - 1.0, diag_best), strict=True),
        method=paper_theorem_lmi,
        inputs={"Psi_1 of (10)": "structure", "Psi_2 of (11), second row [0, I]": "reconstructed",
                "V = z'Pz + z(k-1)'Qz(k-1), Y = K X (one X)": "structure",
                "LMIs (17R)/(18R) (entries of (17), (18) garbled)": "reconstructed"},
        witness=Witness(values={"P = Q": "any SPD matrix (proof; evaluated: identity, our certified z-block, 3 random)",
                                "zeta (S1)": "[z; 0]", "zeta (S2)": "[0; zbar] with K zbar = 0"},
                        relation="alpha_1^eta alpha_2^(1-eta) > 1", lhs=worst, rhs=1.0),
        computed={"largest alpha_1^eta alpha_2^(1-eta) with P = Q (best of the matrices tried)": worst,
                  "P != Q, certified gain fixed: best diag(P, Q) margin over the covering pairs": diag_best,
                  "solver finds a point with (16)": feasible_with_16},
        headline=(f"Theorem 1 as printed is infeasible: with P = Q, alpha_1^eta alpha_2^(1-eta) <= 1 for every P "
                  f"and K (proof; <= {worst:.4f} at the {len(Ps)} matrices evaluated); with P != Q, "
                  f"V = diag(P, Q) is infeasible for the certified gain at all {n_pairs} rate pairs covering (16) "
                  f"(best margin {diag_best:.3g}, numerical)"),
        explanation=(
            "What is established: (1) P = Q (one Lyapunov matrix, the reading under which Y = K X linearises "
            "the conditions): alpha_1 <= 1 and alpha_2 <= 1 for every P and every gain (analytic proof in the "
            f"evidence; at the {len(Ps)} matrices evaluated the bound is {worst:.4f}), so (16) fails. (2) P != Q "
            "(the printed V = z'Pz + z(k-1)'Qz(k-1)): the substitution is bilinear, so the printed LMIs are not "
            "LMIs; with the certified case-A gain fixed the conditions are convex in (P, Q), and they are "
            f"infeasible at all {n_pairs} rate pairs that together cover every pair with (16) (best margin "
            f"{diag_best:.3g} < 0; at the certified rates {at_cert:.3g}), a numerical result for that one gain, "
            "not a statement about every gain or every Lyapunov matrix. The (17R)/(18R) solve finds no strictly "
            "feasible point with (16); they are solvable only with alpha_1, alpha_2 < 1 (pair (0.6, 0.9)), where "
            "(16) fails. A corrected Theorem 1 (full Lyapunov matrix on [z; h], dilation) is feasible: claim "
            "theorem-1-corrected (derivations.md, Theorem 1 as printed is infeasible)."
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
    rate_bounds: list[float] = []
    for name, P in (("identity", np.eye(md.dim)), ("block-diagonal part of our P", P_bd)):
        r1 = float((md.psi1 @ e_th) @ P @ (md.psi1 @ e_th) / (e_th @ P @ e_th))
        h = np.zeros(md.dim)
        h[n + prob.n_inputs:] = [1.0, 0.0]
        r2 = float((md.psi2 @ h) @ P @ (md.psi2 @ h) / (h @ P @ h))
        rows[f"witness, P = {name}: V ratio S1 at [e_theta; 0; 0], S2 at [0; 0; h]"] = _r([r1, r2], 6)
        rate_bounds.append(r1 ** (-prob.eta / 2) * r2 ** (-(1 - prob.eta) / 2))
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
    worst = max(rate_bounds)
    ledger.check(
        "theorem-2",
        predicate=Predicate("the printed Theorem 2 yields the protocol's gain Kbar = [K, 0, 0] with eq. (25): best "
                            "bound on alpha_1^eta alpha_2^(1-eta) of the structured reading, minus 1",
                            worst - 1.0, strict=True),
        method=paper_theorem2_lmi,
        inputs={"Z = [z; u(k-1); u(k-2)], Psi_1 of (14)": "structure", "Psi_2 of (15)": "reconstructed",
                "one Lyapunov matrix, Kbar = Y X^-1": "structure",
                "LMIs (26R)/(27R) (entries of (26), (27) garbled)": "reconstructed"},
        witness=Witness(values={"P": "block diagonal (identity; the block-diagonal part of our certified P)",
                                "zeta (S1)": "[e_theta; 0; 0]", "zeta (S2)": "[0; 0; h]"},
                        relation="alpha_1^eta alpha_2^(1-eta) > 1", lhs=worst, rhs=1.0),
        computed={"structured reading: largest alpha_1^eta alpha_2^(1-eta)": worst,
                  "structured reading infeasible (solver)": struct_infeasible,
                  "free reading certifies a non-protocol controller": free_not_protocol},
        headline=("Theorem 2 as printed: the free reading certifies a dynamic controller, not protocol (3); the "
                  f"protocol reading forces alpha_1^eta alpha_2^(1-eta) <= {worst:.4f}"),
        explanation=(
            "The entries of (26), (27) and Psi_2 of (15) are unreadable, so both readings of the printed "
            "structure (one Lyapunov matrix, Kbar = Y X^-1) were solved in exact minimal coordinates. Neither "
            "gives what the theorem claims: the free reading certifies a different (dynamic) controller"
            f"{'' if free_not_protocol else ' (not confirmed in this run: see the numbers)'}, the structured "
            "reading is infeasible whenever (25) holds (proof in the evidence; the witness vectors give "
            f"alpha_1^eta alpha_2^(1-eta) <= {worst:.4f}). A corrected Theorem 2 (dilation with "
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
        "Clarabel solves (status)": [r.status for r in res.solve_reports],
        "cross-check": "skipped (--quick)" if xc is None else f"{xc.solver}: {xc.status}, margin t = {_r(xc.value or float('nan'), 3)}",
        "mean-square radius at eta (exact test)": _r(res.ms_radius, 6),
    }


def _with_redesign(rob: Robustness, sh: Shared, red_hold: list[bool]) -> Robustness:
    """Add the re-designed-gain reading (the reproduction's robot, one point per second rate) to a record."""
    return Robustness(
        varied={**rob.varied, "design rule for the second loss rate": sh.varied("design_rule")["design_rule"]},
        points=rob.points + len(red_hold), holding=rob.holding + sum(red_hold),
        reading=rob.reading + "; the re-designed reading at the reproduction's robot adds one point per second rate",
    )


def _cert(c: Any) -> Any:
    """The certificate if it can be recorded (``as_record``), else ``None``."""
    return c if callable(getattr(c, "as_record", None)) else None


def _cert_slack(res: SynthesisResult) -> float:
    """Slack of 'a certified gain with alpha > 1': the smaller of the certificate margin and log alpha."""
    margin = res.certificate.min_margin if res.certificate.valid else -abs(res.certificate.min_margin) - 1e-12
    return float(min(margin, math.log(res.alpha)))


def _region_figure(ledger: Ledger, sh: Shared) -> None:
    a2 = float(sh.synth_a.alpha_2)
    ledger.add_figure(
        "alpha-region",
        figs.alpha_region_figure(
            sh.region_a, sh.etas, (float(a2), sh.synth_a.alpha_1), (a2, sh.synth_b.alpha_1),
            (a2, sh.b_alpha1_max), sh.forms_alpha1, a2,
        ),
        "Certified region of the Lemma-2 rates: for each alpha_2 (lost-packet event), the largest alpha_1 "
        "(received) for which the corrected Theorem-1 LMIs (centred F) are feasible, case A; the chosen "
        "points of cases A and B; the eq. (16) boundaries for eta = 0.9, 0.85, 0.8 (a pair is admissible above "
        "its curve); the largest alpha_1 per F(tau) form at the chosen alpha_2; and (red band) the only part of "
        "the plane where the paper's own (17)/(18) structure can be feasible.",
    )


def claim_theorem_1_corrected(ledger: Ledger, ctx: Context, sh: Shared) -> None:
    res = sh.synth_a
    nums = _synthesis_numbers(res, sh, "A")
    nums["region: (alpha_2, largest certifiable alpha_1)"] = _r(sh.region_a, 6)
    nums["chosen: largest-rate grid point, log-rate backed off to"] = float(sh.inp["synthesis"]["rate_fraction"])
    _region_figure(ledger, sh)
    slack = _cert_slack(res)
    ledger.check(
        "theorem-1-corrected",
        predicate=Predicate("a gain with alpha_1^eta alpha_2^(1-eta) > 1 passes the solver-free certificate "
                            "(every delay of the range): min(certificate margin, log alpha)", slack, strict=True),
        method=synthesize,
        inputs=sh.robot_inputs(**{"corrected LMIs (dilation, full Lyapunov matrix on [z; h])": "reconstructed"}),
        robustness=(rob := sh.robot_robustness("a_certified", "a certified case-A gain with alpha > 1 exists for that robot")),
        computed={"alpha": res.alpha, "alpha_1": res.alpha_1, "alpha_2": res.alpha_2, "gamma (per-event level)": res.gamma,
                  "K": _r(res.K, 5)},
        headline=(f"certified gain, alpha = {res.alpha:.6g} > 1 per step (alpha_1 = {res.alpha_1:.5g}, "
                  f"alpha_2 = {res.alpha_2:.5g}); its gamma = {res.gamma:.3g} is a per-event level, not an l2 gain "
                  f"(holds at {rob.holding}/{rob.points} sampled robots)"),
        explanation=(
            "The paper's own LMIs cannot be solved (claim theorem-1); the corrected ones (full Lyapunov matrix "
            "in [z; h] coordinates, slack G, Petersen's lemma for F(tau); derivations.md, The corrected "
            "Theorem 1) give a gain that is re-checked without the solver at every delay of a fine grid and, via "
            "Petersen, for all delays. The rate depends on the chosen alpha_2 (region figure: Remark 4), and "
            "0 < alpha_2 < alpha_1 indeed. Its numbers cannot be compared with the paper's (unreadable K, "
            "alpha_1, alpha_2, alpha, gamma); only the existence claim is, and on the guessed robot: it shows "
            "that a corrected theorem is feasible for the example, not that the paper's Theorem 1 holds. The "
            "gamma of the per-event inequalities is not an l2 gain (claim hinf-unweighted-bound)."
        ),
        evidence=Evidence(numbers=nums, figures=["alpha-region", "fig6-states"]),
        certificate=_cert(res.certificate),
    )


def claim_theorem_2_corrected(ledger: Ledger, ctx: Context, sh: Shared) -> None:
    res = sh.synth_b
    nums = _synthesis_numbers(res, sh, "B")
    nums["largest certifiable alpha_1 at case A's alpha_2"] = _r(sh.b_alpha1_max, 7)
    slack = _cert_slack(res)
    ledger.check(
        "theorem-2-corrected",
        predicate=Predicate("a protocol gain u = K z with alpha_1^eta alpha_2^(1-eta) > 1 passes the solver-free "
                            "certificate (every delay of case B): min(certificate margin, log alpha)", slack, strict=True),
        method=synthesize,
        inputs=sh.robot_inputs(**{"corrected LMIs (dilation, minimal coordinates [z; u(k-1); h])": "reconstructed",
                                  "Psi_2 of (15)": "reconstructed"}),
        robustness=(rob := sh.robot_robustness("b_certified", "a certified case-B protocol gain with alpha > 1 exists for that robot")),
        computed={"alpha": res.alpha, "alpha_1": res.alpha_1, "alpha_2": res.alpha_2, "gamma (per-event level)": res.gamma,
                  "K": _r(res.K, 5)},
        headline=(f"certified protocol gain for case B, alpha = {res.alpha:.6g} > 1 per step "
                  f"(holds at {rob.holding}/{rob.points} sampled robots)"),
        explanation=(
            "Corrected Theorem 2 (derivations.md, The corrected Theorem 2: minimal coordinates [z; u(k-1); h], "
            "K in both events through the register update, one slack (G11, L) for both LMIs): a protocol gain "
            "u = K z exists and is certified."
        ),
        evidence=Evidence(numbers=nums, figures=["alpha-region", "fig8-states"]),
        certificate=_cert(res.certificate),
    )


def claim_case_b_same_rates(ledger: Ledger, ctx: Context, sh: Shared) -> None:
    """One (gamma, alpha_1, alpha_2) for both cases: case B's certified triple, certified for case A too."""
    a, b = sh.synth_a, sh.synth_b
    st = sh.same_triple
    margin_ab = sh.b_same_rates_margin
    mu = sh.builder("B").mu
    slack = float(min(st["case_a_margin"], st["case_b_margin"])) if st["case_a_valid"] and b.certificate.valid else \
        float(min(st["case_a_margin"], st["case_b_margin"], -1e-12))
    nums = {
        "the triple (gamma, alpha_1, alpha_2) = case B's certified one": _r(list(st["triple"]), 6),
        "case B at it: certificate min margin": _r(st["case_b_margin"], 4),
        "case A at it (own gain, same gamma, alpha_1, alpha_2): certificate min margin": _r(st["case_a_margin"], 4),
        "case A at it: minimal gamma (<= the triple's gamma)": _r(st.get("case_a_gamma_min", float("nan")), 5),
        "(the previous check) case-B LMIs at case A's own backed-off rates: max margin (> mu: feasible)": _r(margin_ab, 4),
        "mu (strictness margin)": mu,
        "case A rates (alpha_1, alpha_2)": _r([a.alpha_1, a.alpha_2], 7),
        "case B: largest alpha_1 at the same alpha_2": _r(sh.b_alpha1_max, 7),
    }
    cert_a = _cert(st.get("certificate"))
    vm = float("nan")
    if cert_a is not None:
        vms = [i.get("verified_margin") for i in cert_a.as_record()["inequalities"] if i.get("kind") == "matrix"]
        vm = min((float(v) for v in vms if v is not None), default=float("nan"))
    vm_b = float("nan")
    if _cert(b.certificate) is not None:
        vms = [i.get("verified_margin") for i in b.certificate.as_record()["inequalities"] if i.get("kind") == "matrix"]
        vm_b = min((float(v) for v in vms if v is not None), default=float("nan"))
    nums["smallest verified (rigorous) margin of the certificates' matrix inequalities: case A at the triple, case B"] = _r(
        [vm, vm_b], 4)
    ledger.check(
        "case-b-same-rates",
        predicate=Predicate("one triple (gamma, alpha_1, alpha_2) satisfies the per-event inequalities and (25) in "
                            "both cases (each with its own gain): the smaller certificate margin", slack, strict=True),
        method="synthesis.sampled_hinf.certify of case A's gain at case B's certified (gamma, alpha_1, alpha_2)",
        inputs=sh.robot_inputs(**{"corrected LMIs of both cases": "reconstructed"}),
        robustness=sh.robot_robustness("same_triple", "case B's certified triple is also certified for case A"),
        computed={"gamma": st["triple"][0], "alpha_1": st["triple"][1], "alpha_2": st["triple"][2]},
        headline=(f"some common triple exists: (gamma, alpha_1, alpha_2) = ({st['triple'][0]:.4g}, {st['triple'][1]:.6g}, "
                  f"{st['triple'][2]:.6g}) (case B's own) is certified in both cases (smallest verified matrix "
                  f"margins {vm:.2g} (A), {vm_b:.2g} (B), strictness margin mu = {mu:.0e}); the paper's triple is garbled"),
        explanation=(
            "What is checked: that some common triple exists (the paper's own triple is garbled, item F5.16, so "
            "whether it carries over cannot be checked). The paper keeps gamma, alpha_1, alpha_2 'the same' in "
            "case B; with each case's own gain that is possible: case B's certified triple (the harder case) is "
            "also certified for case A, whose LMIs are feasible at a much smaller gamma there (minimal gamma in "
            "the rows), so the check cannot fail in an interesting direction; the margins are small multiples of "
            "the strictness margin mu, as expected for a certificate near the optimum. The earlier version of this claim tested case B at case "
            "A's own rates (the most ambitious pair case A allows), which is infeasible "
            f"(margin {margin_ab:.2g}); that does not contradict the paper, which chose one triple for both."
            if slack > 0 else
            "Case B's certified triple does not certify case A (numbers), so one triple for both is not "
            "shown for this robot."
        ),
        evidence=Evidence(numbers=nums, figures=["alpha-region"]),
        certificate=_cert(st.get("certificate")),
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
        figs.ms_figure(curves, lemma2_p, lyap),
        "Left: spectral radius of the second-moment operator of the designed loops against the loss rate "
        "(< 1: mean-square stable), with the exact threshold p* (dashed) and the loss rates for which our "
        "Lemma-2 rates satisfy eq. (16) (dotted). Right: top Lyapunov exponent (almost-sure growth rate), "
        "estimated over 16 chains. Both cross zero well before p = 1, contrary to Corollary (i).",
    )
    unstable = [e for c in ("A", "B") for e in sh.lyap[c] if e.mean > 5 * e.stderr]
    witness = max(unstable, key=lambda e: e.mean / e.stderr) if unstable else None
    p_min = min(sh.ms["A"].p_star, sh.ms["B"].p_star)
    if witness is not None:
        wcase = "A" if witness in sh.lyap["A"] else "B"
        wit = Witness(values={"case": wcase, "loss rate p": witness.p, "chains": witness.chains, "steps": witness.steps},
                      relation="top Lyapunov exponent - 5 standard errors <= 0 [1/step]",
                      lhs=witness.mean - 5 * witness.stderr, rhs=0.0)
    else:  # the exact mean-square test at the scan point nearest p = 0.99
        th = sh.ms["A"]
        j = int(np.argmin(np.abs(th.scan_p - 0.99)))
        wit = Witness(values={"case": "A", "loss rate p": float(th.scan_p[j])},
                      relation="mean-square spectral radius < 1", lhs=float(th.scan_rho[j]), rhs=1.0)
    ledger.check(
        "corollary-admissible-loss",
        predicate=Predicate("the designed loops (critically stable open loop) are stable for every loss rate p < 1: "
                            "smallest exact mean-square threshold p* minus 1", p_min - 1.0),
        method="consensus_verify.ads.ms_loss_threshold + Lyapunov exponents (analysis.lyapunov_exponent)",
        inputs=sh.robot_inputs(**{"Psi_2 of (11) and (15)": "reconstructed",
                                  "gain K (the suite's certified gains)": "reconstructed"}),
        witness=wit,
        robustness=sh.robot_robustness("corollary_fails", "the designed loops are mean-square unstable below p = 1 "
                                       "(exact threshold p* < 1) for that robot"),
        computed={"mean-square threshold p* (A, B)": [sh.ms["A"].p_star, sh.ms["B"].p_star]},
        headline=(f"the Corollary's 'p < 1' for the example is false: the designed loops are mean-square unstable "
                  f"from p* = {p_min:.3f} on"
                  + (f"; top Lyapunov exponent {witness.mean:+.4f} +- {witness.stderr:.4f} per step at p = {witness.p:g}"
                     if witness is not None else "")),
        explanation=(
            "The Corollary's application to the example (Sec. 5: 'by the Corollary, (35) is robustly "
            "exponentially stable for p < 1') is false. The premise is met only in the spectral reading "
            "rho(Psi_2) = 1: the eigenvalue 1 of Psi_2 is defective (a Jordan block: the azimuth integrates the "
            "held input), so ||Psi_2^k|| grows without bound (claim open-loop-critically-stable). Corollary (i) "
            "itself, under its strong reading (Psi_2 power-bounded), is refuted separately on an instance that "
            "meets it (claim corollary-i-stable-open-loop). On the example the conclusion fails: the designed loops are mean-square unstable from the loss rate p* on, and "
            "their top Lyapunov exponent is positive at p = 0.99, i.e. almost every trajectory diverges "
            "exponentially (witness). The proof only shows a necessary condition (Lemma 4 gives alpha_s < 1/rho_s "
            "for a common quadratic V), not stability (derivations.md, The Corollary). The alpha-form bound "
            "p < ln a1/(ln a1 - ln a2) is what the Lemma-2 certificate covers; the true (mean-square) limit is "
            "much larger but still < 1, for every robot of the plausible range (robustness)."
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
    eig_abs = float(np.min(np.abs(np.linalg.eigvals(A))))
    ledger.check(
        "paper-F-form",
        predicate=Predicate("the example's A has only nonzero eigenvalues, so the printed decomposition is defined: "
                            "min |lambda(A)|", eig_abs, strict=True),
        method=delay_uncertainty,
        inputs={"decomposition formulas (Zhang and Qiu)": "structure", "robot structure theta' = omega (32)-(33)": "reconstructed"},
        witness=Witness(values={"eigenvalue of A": "the azimuth integrator theta' = omega (any robot parameters)"},
                        relation="min |lambda(A)| > 0", lhs=eig_abs, rhs=0.0),
        computed={"min |lambda(A)|": eig_abs, "log-rate ratio generic / paper hybrid": log_ratio},
        headline=("the 'without loss of generality' nonzero-eigenvalue form is undefined for the example: "
                  f"A has the eigenvalue 0 (theta' = omega); where it applies it costs a factor {log_ratio:.1f} in log-rate"),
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
            "(paper hybrid vs generic; on the guessed robot -- the flaw itself holds for every parameter value; "
            "derivations.md, The delay decomposition)."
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
        figs.noise_figure(tt, xi, q, T),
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
    slope = float(np.sum(xi**2) * T / tt[-1])  # energy per second of the sampled path
    ledger.check(
        "noise-l2",
        predicate=Predicate("the noise has finite energy: its energy per unit time tends to 0 (an L2 signal); "
                            "minus the measured energy per second of the sampled noise", -slope),
        method="consensus_verify.sim.networked (Van Loan noise covariance) + energy bookkeeping",
        inputs={"white noise (Sec. 2, eq. (1))": "verbatim", "noise intensity q": "guess"},
        witness=Witness(values={"q": q, "T [s]": T, "path length [s]": float(tt[-1]),
                                "expected energy per second q/T": q / T},
                        relation="energy over [0, t] / t -> 0 (measured energy per second <= 0)", lhs=slope, rhs=0.0),
        computed={"energy per second of the sampled noise": slope, "expected q/T": q / T},
        headline=(f"white noise is not in L2[0, inf): its energy grows like q t / T ({slope:.3g} per second here), "
                  "so the H-infinity bound says nothing about it"),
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


checks = _load("checks")

#: The claims of the paper, in the order they are computed (checks.CHECK_CLAIMS: modelling, proof
#: steps, scope, the H-infinity bound).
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
    *checks.CHECK_CLAIMS,
]

#: Verdicts of the previous report (before the ledger computed them) and why a verdict changed.
PREVIOUS_VERDICTS: dict[str, str] = {
    "reduced-laplacian-eigenvalues": "reproduced",
    "consensus-values": "reproduced",
    "convergence-times-fig6": "deviates",
    "convergence-times-fig7": "deviates",
    "convergence-times-fig8": "deviates",
    "convergence-times-fig9": "deviates",
    "longer-delay-slower": "reproduced",
    "more-loss-slower": "deviates",
    "noise-convergence-region": "reproduced",
    "theorem-1": "flaw",
    "theorem-2": "flaw",
    "theorem-1-corrected": "reproduced",
    "theorem-2-corrected": "reproduced",
    "case-b-same-rates": "deviates",
    "corollary-admissible-loss": "flaw",
    "paper-F-form": "flaw",
    "noise-l2": "flaw",
}
CHANGE_REASONS: dict[str, str] = {
    "consensus-values": "theta -> 2.3 holds by construction (b was solved from 2.3): a fitted input is never a "
                        "reproduction; the computed invariant stays as evidence",
    "convergence-times-fig6": "the paper's gain, robot parameters and noise are unrecoverable: a comparison with the "
                              "suite's own gain on a guessed robot cannot be a deviation of the paper",
    "convergence-times-fig7": "as fig6 (and the second loss rate is unrecoverable)",
    "convergence-times-fig8": "as fig6",
    "convergence-times-fig9": "as fig6 (and the second loss rate is unrecoverable)",
    "longer-delay-slower": "rests on the guessed robot: judged across its plausible range (robot-range sweep)",
    "more-loss-slower": "rests on the guessed robot and second loss rate: judged across their ranges",
    "noise-convergence-region": "rests on the guessed noise: judged across [ranges.noise_intensity] and both G readings",
    "theorem-1-corrected": "rests on the guessed robot: judged across its plausible range",
    "theorem-2-corrected": "rests on the guessed robot: judged across its plausible range",
    "case-b-same-rates": "the paper keeps one triple (gamma, alpha_1, alpha_2) for both cases: case B's certified "
                         "triple is certified for case A too; the old check used case A's own (most ambitious) rates",
}


#: Verdicts of the reviewed version (full run before the review's findings were acted on) and why a
#: verdict changed since (derivations.md, What the review changed).
REVIEWED_VERDICTS: dict[str, str] = {
    "longer-delay-slower": "reproduced",
    "more-loss-slower": "deviates",
    "noise-convergence-region": "reproduced",
    "theorem-1": "flaw",
    "case-b-same-rates": "reproduced",
    "corollary-admissible-loss": "flaw",
    "corollary-ii": "flaw",
    "remark-4-converse": "flaw",
    "common-events": "flaw",
    "region-attribution": "flaw",
    "case-b-delay-wording": "flaw",
}
REVIEW_REASONS: dict[str, str] = {
    "longer-delay-slower": "the ordering of the convergence times depends on the paper's gain, which is unrecoverable "
                           "(as in convergence-times-fig6..9): the check of the suite's loops stays as evidence",
    "more-loss-slower": "the size of the loss effect depends on the paper's gain, which is unrecoverable (as in "
                        "convergence-times-fig6..9): the check of the suite's loops stays as evidence",
}


def _record_changes(ledger: Ledger) -> None:
    """``ledger.change`` for every claim whose verdict differs from the reviewed or the previous report."""
    for cid, prev in REVIEWED_VERDICTS.items():
        claim = ledger.claims.get(cid)
        if claim is None or claim.verdict.value == prev:
            continue
        why = REVIEW_REASONS.get(cid, "re-judged after the review (predicate, witness or statistic changed)")
        ledger.change(cid, previous=prev, why=f"{why} (now {claim.verdict.value})")
    for cid, prev in PREVIOUS_VERDICTS.items():
        claim = ledger.claims.get(cid)
        if claim is None or claim.verdict.value == prev or cid in {c.claim for c in ledger.changes}:
            continue
        why = CHANGE_REASONS.get(cid, "re-judged by the ledger's rules (inputs, robustness, predicate)")
        ledger.change(cid, previous=prev, why=f"{why} (now {claim.verdict.value})")


class _BackgroundSweep:
    """A sweep of ``sweeps.py`` run in a thread (two joblib worker processes) while the claims compute.

    Finished points are cached under ``ctx.cache_dir`` (a second ``reproduce`` with the same
    seed reads them).  :meth:`result` waits for it; matplotlib stays in the main thread.
    """

    def __init__(self, ctx: Context, name: str, func: Callable[..., Any], points: list[dict[str, Any]]) -> None:
        self.ctx, self.name, self.func, self.points = ctx, name, func, points
        self.seed = ctx.seed(f"sweep-{name}")
        self._result: Any = None
        self.error: str | None = None
        self.seconds = 0.0
        sweeps_mod._picklable_by_value()
        self._env = os.environ.get("OPENBLAS_NUM_THREADS")
        os.environ["OPENBLAS_NUM_THREADS"] = "1"  # inherited by the worker processes
        ctx.progress(f"sweep {name}: {len(points)} points in the background")
        self._thread: threading.Thread | None = threading.Thread(target=self._run, name=f"fan-{name}", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        t0 = time.perf_counter()
        try:
            self._result = sweeps_mod.run_sweep(self.func, self.points, seed=self.seed, n_jobs=2,
                                                progress=False, cache_dir=self.ctx.cache_dir / self.name)
        except Exception as exc:  # noqa: BLE001 - reported by result()
            self.error = f"{type(exc).__name__}: {exc}"
        self.seconds = time.perf_counter() - t0

    def result(self) -> Any:
        """The :class:`~consensus_verify.sweep.SweepResult` (waits; ``RuntimeError`` if it failed)."""
        if self._thread is not None:
            self._thread.join()
            self._thread = None
            if self._env is None:
                os.environ.pop("OPENBLAS_NUM_THREADS", None)
            else:
                os.environ["OPENBLAS_NUM_THREADS"] = self._env
        if self._result is None:
            raise RuntimeError(f"sweep {self.name} failed: {self.error}")
        return self._result


def _delay_loss_figure(ledger: Ledger, ctx: Context, sh: Shared) -> None:
    """The ``delay-loss`` sweep (certifiable vs mean-square stable), its CSV and figure."""
    if sh.delay_loss_bg is None:
        ledger.notes.append("sweep delay-loss: skipped under --quick (run `consensus-verify reproduce fan` "
                            "or `consensus-verify sweep fan delay-loss`)")
        return
    try:
        res = sh.delay_loss_bg.result()
    except RuntimeError as exc:
        ledger.notes.append(str(exc))
        return
    Path(ctx.out_dir).mkdir(parents=True, exist_ok=True)
    res.to_csv(Path(ctx.out_dir) / "sweep-delay-loss.csv")
    ledger.add_figure("sweep-delay-loss", sweeps_mod.delay_loss_figure(res), sweeps_mod.delay_loss_caption(res))
    ledger.claims["corollary-admissible-loss"].evidence.figures.append("sweep-delay-loss")


def _robot_range_figure(ledger: Ledger, ctx: Context, sh: Shared) -> None:
    """The robot-range sweep: which claim holds where, the burst ratio per robot; CSV; cited by the claims."""
    res = sh.robot_sweep
    Path(ctx.out_dir).mkdir(parents=True, exist_ok=True)
    res.to_csv(Path(ctx.out_dir) / "sweep-robot-range.csv")
    ledger.add_figure("sweep-robot-range", sweeps_mod.robot_range_figure(res), sweeps_mod.robot_range_caption(res))
    for claim in ledger.claims.values():
        rob = claim.robustness
        if rob is not None and "M" in rob.varied and not rob.varied["M"].startswith("fixed"):
            claim.evidence.figures.append("sweep-robot-range")


def reproduce(ledger: Ledger, ctx: Context) -> None:
    """Record every claim of ``published.toml`` (the runner then calls ``ledger.finalize()``)."""
    t_start = time.perf_counter()
    sh = Shared(ctx)
    sh.ctx_spec = ledger.spec
    sh.delay_loss_bg = None if ctx.quick else _BackgroundSweep(
        ctx, "delay-loss", sweeps_mod.delay_loss_point, sweeps_mod.DEFAULT_POINTS)
    for claim in CLAIMS:
        t0 = time.perf_counter()
        claim(ledger, ctx, sh)
        ledger.timing(f"claim {claim.__name__} (with what it triggered first)", time.perf_counter() - t0)
    t0 = time.perf_counter()
    _states_figures(ledger, sh)
    _delay_loss_figure(ledger, ctx, sh)
    _robot_range_figure(ledger, ctx, sh)
    ledger.timing("figures of Figs. 6-9 and the delay-loss sweep", time.perf_counter() - t0)
    for bg in (sh.robot_sweep_bg, sh.delay_loss_bg):
        if bg is not None:
            ledger.timing(f"sweep {bg.name} (background, 2 processes)", bg.seconds)
    for k, v in sorted(sh.timings.items()):
        ledger.timing(k, v)
    _record_changes(ledger)
    ledger.timing("total reproduce()", time.perf_counter() - t_start)
