"""The Arsal et al. (2024) example as data, and every simulation of it, computed once.

``reproduce.py`` builds one :class:`Study` per run and hands it to each claim; the
graph enumeration, the observer/controller analyses and every simulation
scenario are ``cached_property`` attributes, so a scenario is simulated once and
reused by every claim and figure that needs it.

All numbers come from ``published.toml``: the plant and the link failures from
``[inputs]`` (verbatim), the published gains and graph quantities from the
claims' ``published`` values, and the simulation choices the paper does not give
(initial conditions, triggering parameters, horizons) from ``[inputs]`` where
each is marked as a guess.  Nothing here is a published number.

The graph of the paper's Fig. 1 is unrecoverable; every graph-dependent result
below uses the CANDIDATE graph G* of ``[inputs.candidate_graph]`` -- a guess.
"""

from __future__ import annotations

import math
import re
import time
import warnings
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from consensus_verify.claims import PaperSpec
from consensus_verify.graphs import (
    connectivity_table,
    graphs_with_left_null_vector,
    laplacian,
    left_null_vector,
)
from consensus_verify.nonlinear import CubicDrag, RegionCheck, check_region
from consensus_verify.plants import auv_double_integrator
from consensus_verify.runner import Context
from consensus_verify.sim.event_triggered import (
    EventTriggeredNetwork,
    EventTriggeredResult,
    LinkFailure,
    LyapunovSpec,
    TooManyEventsError,
    simulate,
)
from consensus_verify.synthesis.observer_consensus import (
    ObserverDesign,
    ObserverGainAnalysis,
    analyze_observer_gain,
    bounded_real_certificate,
    factor_consensus_gain,
)
from consensus_verify.triggering import (
    DynamicTrigger,
    MixedTrigger,
    PeriodicSampler,
    RelativeStaticTrigger,
    StaticTrigger,
    UnstatedConditionWarning,
    bhat_norm_from_gain,
)

GRAPH_GUESS = "candidate G* (a guess: Fig. 1 is not in the source)"


def _paper_module(name: str) -> Any:
    """A sibling module of this folder (loaded by path, see runner.import_paper_module)."""
    from pathlib import Path

    from consensus_verify.runner import import_paper_module

    return import_paper_module(Path(__file__).resolve().parent, name)


def _readings() -> Any:
    return _paper_module("_readings")


def published_value(spec: PaperSpec, claim_id: str) -> Any:
    """The published value of a claim (the single source of every published number)."""
    pub = spec.claim(claim_id).published
    if pub is None:
        raise ValueError(f"claim {claim_id!r} has no published value")
    return pub.value


# -- metrics on trajectories (defined in _readings.py, which the sweep workers can unpickle) --------
_m = _readings()
disagreement = _m.disagreement
settling_time = _m.settling_time
decay_rate = _m.decay_rate
window_counts = _m.window_counts
window_mean_interval = _m.window_mean_interval
window_min_interval = _m.window_min_interval
value_at = _m.value_at


@dataclass(frozen=True)
class Scenario:
    """One simulated scenario: its result and the metrics every claim reads."""

    name: str
    result: EventTriggeredResult
    horizon: float
    pos_err: np.ndarray
    vel_err: np.ndarray
    region: RegionCheck
    max_abs_v: float
    max_abs_vhat: float

    @property
    def t(self) -> np.ndarray:
        return self.result.t

    def err_at(self, when: float) -> float:
        return float(value_at(self.t, self.pos_err, when))


# -- the study -----------------------------------------------------------------------------


class Study:
    """The AUV example of Arsal et al. (2024), Sec. 4, and its simulations (computed lazily, once)."""

    def __init__(self, spec: PaperSpec, ctx: Context) -> None:
        self.spec = spec
        self.ctx = ctx
        self.log: list[dict[str, Any]] = []  # one row per simulation run (for the Notes)
        inp = ctx.inputs
        plant = inp["plant"]
        # the plant from its physics (plants.auv_double_integrator), checked against the matrices
        # printed in Sec. 4 (verbatim data in published.toml)
        built = auv_double_integrator(int(plant["dim"]))
        for name, M in zip(("A", "B", "C", "H"), built, strict=True):
            printed = np.asarray(plant[name], dtype=float)
            if printed.shape != M.shape or not np.array_equal(printed, M):
                raise ValueError(f"plants.auv_double_integrator's {name} differs from the printed {name}")
        self.A, self.B, self.C, self.H = built.A, built.B, built.C, built.H
        self.k_drag = float(plant["drag_k"])
        self.drag_idx = tuple(int(k) - 1 for k in plant["drag_components"])  # 1-based in toml
        if int(plant["drag_sign"]) != -1:
            raise ValueError("only the reconstructed drag -k v^3 (drag_sign = -1) is modelled")
        g = inp["candidate_graph"]
        self.graph_name = str(g["name"])
        self.adjacency = np.asarray(g["adjacency"], dtype=float)
        self.zeta_normalization = str(g["zeta_normalization"])
        self.L = np.asarray(laplacian(self.adjacency), dtype=float)
        self.zeta = np.asarray(left_null_vector(self.L, normalization=self.zeta_normalization))
        # published gains (claims' published values; inputs to the analyses, never outputs)
        self.L_ob = np.asarray(published_value(spec, "observer-gain-hurwitz"), dtype=float)
        self.K = np.asarray(published_value(spec, "consensus-gain-structure"), dtype=float)
        self.mu = float(published_value(spec, "mu-gain-bound"))
        self.a_published = float(published_value(spec, "general-algebraic-connectivity"))
        self.zeta_published = np.asarray(published_value(spec, "left-null-vector"), dtype=float)
        sim = inp["simulation"]
        self.quick = ctx.quick
        self.dt = float(sim["dt"])
        self.rate = int(sim["samples_per_second"])
        self.horizon = float(sim["quick_horizon" if ctx.quick else "horizon"])
        self.long_horizon = float(sim["quick_long_horizon" if ctx.quick else "long_horizon"])
        self.window = float(sim["window"])
        self.v_max = float(sim["v_max"])
        self.consensus_fraction = float(sim["consensus_fraction"])
        self.settle_thresholds = [float(x) for x in sim["settle_thresholds"]]
        self.accuracy_check_horizon = float(sim["accuracy_check_horizon"])
        self.pos_range = float(sim["position_range"])
        self.vel_range = float(sim["velocity_range"])
        trig = inp["trigger"]
        self.pi, self.beta = float(trig["pi"]), float(trig["beta"])
        self.nu, self.h0 = float(trig["nu"]), float(trig["h0"])
        self.static_pi, self.static_h0 = float(trig["static_pi"]), float(trig["static_h0"])
        self.sigma = float(trig["sigma"])
        self.failures = [
            LinkFailure(
                float(f["start"]),
                float(f["end"]),
                tuple((int(i) - 1, int(j) - 1) for i, j in f["links"]),
            )
            for f in inp["link_failures"]["intervals"]
        ]
        per = inp["periodic"]
        self.periods = [float(x) for x in per["quick_periods" if ctx.quick else "periods"]]
        sw = inp["sweep"]
        self.sweep_points = [
            {"pi": float(p), "beta": float(b), "nu": float(n)}
            for p, b, n in sw["quick_points" if ctx.quick else "points"]
        ]
        self.sweep_horizon = float(sw["quick_horizon" if ctx.quick else "horizon"])
        self.sweep_max_events = int(sw["max_events"])
        self.robust_n = int(sw["quick_robust_points" if ctx.quick else "robust_points"])
        self.robust_horizon = float(sw["quick_robust_horizon" if ctx.quick else "robust_horizon"])
        self.robust_period = float(sw["robust_period"])
        self.robust_max_events = int(sw["robust_max_events"])
        self.drag = CubicDrag(self.k_drag, self.v_max, state_dim=self.A.shape[0], indices=self.drag_idx)
        self.U_design = self.drag.U  # = 3 k v_max^2, the slope bound on the chosen region
        self.bhat = bhat_norm_from_gain(self.K, self.mu)
        rng = ctx.rng("initial-conditions")
        N, p = self.adjacency.shape[0], self.A.shape[0]
        half = p // 2
        pos = rng.uniform(-self.pos_range, self.pos_range, (N, half))
        vel = rng.uniform(-self.vel_range, self.vel_range, (N, half))
        self.x0 = np.hstack([pos, vel])
        # observers start at the measured positions with zero velocity estimate (a guess)
        self.xhat0 = np.hstack([pos, np.zeros((N, half))])

    # -- graph family ------------------------------------------------------------------------
    @cached_property
    def family(self) -> Any:
        """Every strongly connected 0/1 digraph whose left null vector is the published zeta."""
        return graphs_with_left_null_vector(self.zeta_published)

    @cached_property
    def table(self) -> list[dict[str, Any]]:
        """Every a(L) definition (and the mu bound) on every graph of :attr:`family`."""
        self.ctx.progress(f"a(L) under every definition on the {len(self.family)} graphs with zeta")
        return connectivity_table(self.family, normalization=self.zeta_normalization)

    @cached_property
    def candidate_index(self) -> int | None:
        for k, g in enumerate(self.family):
            if np.array_equal(g, self.adjacency.astype(np.int8)):
                return k
        return None

    # -- observer and controller -------------------------------------------------------------
    @cached_property
    def observer(self) -> ObserverGainAnalysis:
        return analyze_observer_gain(self.A, self.C, self.H, self.L_ob)

    @cached_property
    def observer_certificate(self) -> ObserverDesign:
        """Solver-free (Gamma, Q > I, eps) for the published L_ob in (14) at ``U_design``."""
        return bounded_real_certificate(self.A, self.C, self.H, self.L_ob, self.U_design)

    @cached_property
    def P(self) -> np.ndarray:
        """A symmetric P > 0 with K = mu B^T P: the determined block from K, the free block guessed."""
        return factor_consensus_gain(self.K, self.B, self.mu).completion()

    @cached_property
    def network(self) -> EventTriggeredNetwork:
        return EventTriggeredNetwork(
            self.A, self.B, self.C, self.K, self.L_ob, self.adjacency, H=self.H, phi=self.drag
        )

    @cached_property
    def failure_network(self) -> EventTriggeredNetwork:
        return EventTriggeredNetwork(
            self.A, self.B, self.C, self.K, self.L_ob, self.adjacency, H=self.H, phi=self.drag,
            link_failures=self.failures,
        )  # fmt: skip

    def dynamic_rule(self, pi: float, beta: float, nu: float) -> DynamicTrigger:
        with warnings.catch_warnings():
            # beta > (1 - nu) pi may fail on purpose in the sweep; it is reported there.
            warnings.simplefilter("ignore", UnstatedConditionWarning)
            return DynamicTrigger(self.bhat, pi, beta, nu, self.h0)

    @cached_property
    def rule(self) -> DynamicTrigger:
        return self.dynamic_rule(self.pi, self.beta, self.nu)

    @cached_property
    def lyapunov(self) -> LyapunovSpec:
        return LyapunovSpec(self.P, self.observer_certificate.Gamma, self.zeta)

    # -- simulations -------------------------------------------------------------------------
    def _fast_drag(self, X: np.ndarray) -> np.ndarray:
        """``-k v^3`` on the drag components, rows of ``X`` (the same values as :attr:`drag`)."""
        return -self.k_drag * X[:, list(self.drag_idx)] ** 3

    def _scenario(
        self,
        name: str,
        net: EventTriggeredNetwork,
        rule: Any,
        horizon: float,
        *,
        dt: float | None = None,
        lyapunov: LyapunovSpec | None = None,
        max_events: int = 1_000_000,
        readings: bool = False,
    ) -> Scenario:
        self.ctx.progress(f"simulating '{name}' ({horizon:g} s)")
        t_start = time.perf_counter()
        if readings:  # the mixed / relative static readings of (16): _readings.simulate_rule
            res = _readings().simulate_rule(
                self.A, self.B, self.C, self.H, self.K, self.L_ob, self.adjacency, self._fast_drag, rule,
                self.x0, self.xhat0, horizon, dt=self.dt if dt is None else dt,
                n_eval=int(round(horizon * self.rate)) + 1, max_events=max_events,
                lyapunov=None if lyapunov is None else (lyapunov.P, lyapunov.Gamma, lyapunov.zeta),
            )  # fmt: skip
        else:
            res = simulate(
                net, rule, self.x0, self.xhat0, horizon, dt=self.dt if dt is None else dt,
                n_eval=int(round(horizon * self.rate)) + 1, lyapunov=lyapunov, max_events=max_events,
            )  # fmt: skip
        half = self.A.shape[0] // 2
        both = np.concatenate([res.x, res.xhat], axis=1)  # (T, 2N, p): true and observer states
        region = check_region(self.drag, both, res.t)
        sc = Scenario(
            name=name,
            result=res,
            horizon=horizon,
            pos_err=disagreement(res.x[:, :, :half]),
            vel_err=disagreement(res.x[:, :, half:]),
            region=region,
            max_abs_v=float(np.abs(res.x[:, :, half:]).max()),
            max_abs_vhat=float(np.abs(res.xhat[:, :, half:]).max()),
        )
        self.log.append(
            {
                "scenario": name,
                "horizon_s": horizon,
                "events": int(res.events_per_agent().sum()),
                "rk4_steps": int(res.stats["n_steps"]),
                "simulate_s": time.perf_counter() - t_start,
                "with_metrics_s": time.perf_counter() - t_start,
                "max_abs_v": sc.max_abs_v,
            }
        )
        return sc

    @cached_property
    def normal(self) -> Scenario:
        """Dynamic rule (16), fixed graph, long horizon (Figs. 2-9 use its first ``horizon`` s)."""
        return self._scenario(
            "dynamic, normal links", self.network, self.rule, self.long_horizon,
            lyapunov=self.lyapunov,
        )  # fmt: skip

    @cached_property
    def failure(self) -> Scenario:
        """Dynamic rule (16) with the link failures of Sec. 4.2 (Figs. 10-12)."""
        return self._scenario("dynamic, link failures", self.failure_network, self.rule, self.horizon)

    @cached_property
    def static(self) -> Scenario:
        """Constant threshold ||Bhat|| ||e_i||^2 >= pi h(0) (Figs. 13-16), long horizon."""
        rule = StaticTrigger(self.bhat, self.static_pi, self.static_h0)
        return self._scenario("static threshold", self.network, rule, self.long_horizon)

    @cached_property
    def mixed(self) -> Scenario:
        """The mixed reading of (16) (threshold sigma zeta_i ||s_i||^2 + pi h_i), figure horizon."""
        rule = MixedTrigger(self.bhat, self.sigma, self.zeta, self.pi, self.beta, self.nu, self.h0)
        return self._scenario("mixed reading of (16)", self.network, rule, self.horizon, readings=True,
                              lyapunov=self.lyapunov)

    @cached_property
    def relative(self) -> Scenario:
        """The relative static rule (the mixed rule with h excluded), figure horizon."""
        rule = RelativeStaticTrigger(self.bhat, self.sigma, self.zeta)
        return self._scenario("relative static rule", self.network, rule, self.horizon, readings=True)

    @cached_property
    def region_exit(self) -> Scenario:
        """The dynamic rule from larger initial conditions (|p| <= 5 m, |v| <= 1 m/s, xhat(0) = 0)."""
        rng = self.ctx.rng("region-exit")
        N, half = self.adjacency.shape[0], self.A.shape[0] // 2
        saved = self.x0, self.xhat0
        self.x0 = np.hstack([rng.uniform(-5, 5, (N, half)), rng.uniform(-1, 1, (N, half))])
        self.xhat0 = np.zeros_like(self.x0)
        try:
            return self._scenario("dynamic, larger initial conditions", self.network, self.rule, 5.0)
        finally:
            self.x0, self.xhat0 = saved

    @cached_property
    def repaired(self) -> Any:
        """A feasible instance of the corrected Theorems 1-2 (steps.repaired_instance), simulated."""
        self.ctx.progress("corrected Theorems 1-2 on a feasible instance (rescaled zeta, small U)")
        rp = _paper_module("_steps").repaired_instance(
            self, c=0.01, U=0.005, cert_scale=10.0, horizon=1.0 if self.quick else 2.0, dt=1e-3
        )
        return rp

    @cached_property
    def robust(self) -> Any:
        """The robustness sweep (sweeps.robust_point) across the [ranges] of published.toml."""
        sw = _paper_module("sweeps")
        base = {
            "graph_index": -1 if self.candidate_index is None else int(self.candidate_index),
            "adjacency": self.adjacency.astype(int).tolist(),
            "pi": self.pi, "beta": self.beta, "nu": self.nu, "h0": self.h0, "sigma": self.sigma,
            "static_threshold": self.static_pi * self.static_h0,
            "pos_range": self.pos_range, "vel_range": self.vel_range, "window": self.window,
            "period": self.robust_period, "max_events": self.robust_max_events, "ic_draw": 0,
        }  # fmt: skip
        pts = sw.robustness_points(self.ctx.inputs, self.spec.ranges, self.family, self.robust_n,
                                   self.ctx.seed("robustness-points"), self.robust_horizon, base)
        return sw.run_robustness(self.ctx, pts)

    @cached_property
    def periodic(self) -> dict[float, Scenario]:
        """Time-triggered sampling at each period of ``[inputs.periodic]``, long horizon."""
        return {
            T: self._scenario(f"periodic, T = {T:g} s", self.network, PeriodicSampler(T), self.long_horizon)
            for T in self.periods
        }

    @cached_property
    def accuracy_check(self) -> dict[str, float]:
        """The normal scenario re-simulated with dt/2 over a short horizon: event-time agreement."""
        h = min(self.accuracy_check_horizon, self.long_horizon)
        fine = self._scenario(f"accuracy check, dt = {self.dt / 2:g} s", self.network, self.rule, h,
                              dt=self.dt / 2)  # fmt: skip
        coarse_t = [ti[ti < h - 1e-6] for ti in self.normal.result.event_times()]
        fine_t = [ti[ti < h - 1e-6] for ti in fine.result.event_times()]
        same = all(a.size == b.size for a, b in zip(coarse_t, fine_t, strict=True))
        diff = (
            max(float(np.max(np.abs(a - b))) if a.size else 0.0 for a, b in zip(coarse_t, fine_t, strict=True))
            if same
            else math.inf
        )
        return {
            "horizon_s": h,
            "dt_s": self.dt,
            "events_equal": same,
            "max_event_time_difference_s": diff,
            "events_compared": int(sum(a.size for a in coarse_t)),
        }

    # -- the sweep ---------------------------------------------------------------------------
    def sweep_point(self, params: dict[str, Any], seed: int) -> dict[str, Any]:
        """One (pi, beta, nu) point: events per agent, disagreement, event trend (sweep function)."""
        del seed  # deterministic: the initial conditions are the study's
        rule = self.dynamic_rule(params["pi"], params["beta"], params["nu"])
        h = self.sweep_horizon
        try:
            sc = self._scenario(
                f"sweep pi={params['pi']:g} beta={params['beta']:g} nu={params['nu']:g}",
                self.network, rule, h, max_events=self.sweep_max_events,
            )  # fmt: skip
        except TooManyEventsError as exc:
            m = re.search(r"by t = ([0-9.eE+-]+)", str(exc))
            self.log.append(
                {
                    "scenario": f"sweep pi={params['pi']:g} beta={params['beta']:g} nu={params['nu']:g}"
                    " (stopped)",
                    "horizon_s": float(m.group(1)) if m else math.nan,
                    "events": self.sweep_max_events,
                    "rk4_steps": -1,
                    "simulate_s": math.nan,
                    "with_metrics_s": math.nan,
                    "max_abs_v": math.nan,
                }
            )
            return {
                "completed": False,
                "events_total": self.sweep_max_events,
                "stopped_at_s": float(m.group(1)) if m else math.nan,
                "events_per_agent_mean": math.nan,
                "final_disagreement_m": math.nan,
                "consensus_rate": math.nan,
                "first_window_events": math.nan,
                "last_window_events": math.nan,
                "decay_condition": float(rule.decay_condition().min()),
                "max_abs_v": math.nan,
            }
        return self._sweep_row(sc, rule)

    def _sweep_row(self, sc: Scenario, rule: DynamicTrigger, horizon: float | None = None) -> dict[str, Any]:
        h = sc.horizon if horizon is None else horizon
        trig = tuple(ti[ti < h] for ti in sc.result.event_times(["trigger"]))
        counts = window_counts(trig, h, self.window).sum(axis=1)
        n_ev = int(sum(ti.size for ti in trig))
        k = int(np.argmin(np.abs(sc.t - h)))
        return {
            "completed": True,
            "events_total": n_ev,
            "stopped_at_s": h,
            "events_per_agent_mean": n_ev / self.adjacency.shape[0],
            "final_disagreement_m": float(sc.pos_err[k]),
            "consensus_rate": decay_rate(sc.t[: k + 1], sc.pos_err[: k + 1], h / 2, h),
            "first_window_events": int(counts[0]),
            "last_window_events": int(counts[-1]),
            "decay_condition": float(rule.decay_condition().min()),
            "max_abs_v": float(np.abs(sc.result.x[: k + 1, :, self.A.shape[0] // 2 :]).max()),
        }

    @cached_property
    def sweep(self) -> list[dict[str, Any]]:
        """The (pi, beta, nu) sweep: the base point from :attr:`normal`, the others simulated."""
        from consensus_verify.sweep import run_sweep

        base = {"pi": self.pi, "beta": self.beta, "nu": self.nu}
        if self.sweep_horizon > self.normal.horizon + 1e-9:
            raise ValueError("the sweep horizon must not exceed the long horizon (the base point is reused)")
        base_row = {**base, "seed": None, **self._sweep_row(self.normal, self.rule, self.sweep_horizon)}
        # the horizon is part of each point, so quick and full rows never share a cache entry
        others = [dict(p, horizon=self.sweep_horizon) for p in self.sweep_points if p != base]
        res = run_sweep(
            self.sweep_point, others, seed=self.ctx.seed("sweep"), backend="serial", progress=False,
            cache_dir=self.ctx.cache_dir,
        )
        rows = [{k: v for k, v in r.items() if k != "horizon"} for r in res.rows]
        return [base_row, *rows]
