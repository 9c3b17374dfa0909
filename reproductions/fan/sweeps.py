"""Parameter sweeps of Fan et al.: what can be certified, and where mean-square stability ends.

``SWEEPS`` maps a sweep name to ``(point function, default points)``; run one with
``consensus-verify sweep fan delay-loss [--jobs N] [--scheduler tcp://...]``
(resumable: every finished point is cached), or from the reproduction with
:func:`add_sweeps` (figure + CSV in the report).

``delay-loss`` -- over (delay range, loss rate ``p = 1 - eta``):

* **certifiable**: for every distinct eigenvalue ``lambda`` of the reduced
  Laplacian, the corrected Theorem 1 (case A) / 2 (case B) LMIs of
  :class:`consensus_verify.synthesis.sampled_hinf.SampledHinfSynthesis` are feasible
  at a Lemma-2 rate ``alpha_1^eta alpha_2^(1-eta) = exp(DECAY T) > 1`` (eq. (16)) for
  some ``alpha_2`` of a small grid, and the solution passes the solver-free
  certificate (a delay grid plus Petersen's bound for every delay).  The *largest
  certifiable delay* of a loss rate is the largest upper end of a certified range
  on the grid.
* **mean-square boundary**: the loss rate ``p*`` beyond which the loop is not
  mean-square stable (:func:`consensus_verify.ads.ms_loss_threshold`, exact test for
  i.i.d. events, delays uniform on the range), for a fixed stabilising case-A gain
  (``FIXED_GAIN``; the paper's gain is unreadable) and for the gain certified at the
  point itself.

``robot-range`` -- the claims that rest on the guessed robot parameters, evaluated over
their plausible ranges (``published.toml`` ``[ranges]``): :func:`robot_point` redoes, for
one robot, the syntheses of the corrected Theorems 1-2, the common-triple check of Sec. 5,
the loss-burst counterexample to the unweighted H-infinity bound, the mean-square
H-infinity level, the Corollary's loss threshold, the expected-trajectory convergence
times and the directed-graph subsystems, and returns one boolean column per claim.

The plant, graph and sampling period come from ``published.toml`` ``[inputs]``
(the robot through :func:`consensus_verify.plants.differential_drive_robot`).
"""

from __future__ import annotations

import importlib
import importlib.util
import math
import sys
import time
import tomllib
import warnings
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from consensus_verify.ads import ms_loss_threshold, ms_spectral_radius
from consensus_verify.certificate import SynthesisError
from consensus_verify.graphs import laplacian, reduced_laplacian
from consensus_verify.plants import differential_drive_robot, friction_for_yaw_damping
from consensus_verify.sweep import SweepResult, grid, run_sweep
from consensus_verify.synthesis.sampled_hinf import SampledConsensusProblem, SampledHinfSynthesis

HERE = Path(__file__).resolve().parent

#: Fixed gain for the mean-square boundary: a stabilising case-A gain for the robot of
#: [inputs.robot] (mean-square radius 0.962 at eta = 0.9, recomputed at every point); fixed so
#: that the boundary does not depend on the point.
FIXED_GAIN = np.array([[0.107, -0.109, -0.061], [0.107, 0.109, 0.061]])
#: alpha_2 = exp(-sigma T) candidates (a small grid: a sweep, not a synthesis)
SIGMAS = (2.0, 5.0, 15.0)
#: the Lemma-2 rate to certify is alpha_1^eta alpha_2^(1-eta) = exp(DECAY T) per step: V is
#: guaranteed to decay at DECAY per second ("certifiable" = at least this rate, eq. (16) > 1)
DECAY = 0.05
#: delays at which each certificate re-checks (E.1) (plus Petersen's bound for all delays)
N_GRID = 51
#: uniform delays on the range as cell midpoints (as the simulator tabulates them); Psi_1 is
#: smooth in the delay, so the midpoint rule's O(h^2) error on a range of <= T is negligible
#: next to the margins read from it (8 levels: the MS threshold scan costs ~ levels x 85 krons)
N_DELAY_LEVELS = 8


def _inputs() -> dict[str, Any]:
    data = tomllib.loads((HERE / "published.toml").read_text(encoding="utf-8"))
    inputs = data.get("inputs", {})
    for key in ("graph", "robot", "network"):
        if key not in inputs:
            raise ValueError(f"reproductions/fan/published.toml lacks [inputs.{key}]")
    return inputs


def _robot(inputs: dict[str, Any]) -> tuple[np.ndarray, ...]:
    rb = inputs["robot"]
    phys = {k: float(rb[k]) for k in ("M", "I_v", "I_w", "r", "l", "k")}
    c = friction_for_yaw_damping(float(rb["yaw_damping_b"]), **{k: phys[k] for k in ("M", "I_v", "I_w", "r", "l")})
    plant = differential_drive_robot(**phys, c=c, disturbance=rb["disturbance"])
    return plant.A, plant.B, plant.C, plant.G


_IN = _inputs()
A, B, C, G = _robot(_IN)
T = float(_IN["network"]["T"])
ADJACENCY = np.asarray(_IN["graph"]["adjacency"], dtype=float)


def subsystem_eigenvalues(adjacency: np.ndarray) -> list[float]:
    """Distinct eigenvalues of the reduced Laplacian (Fan et al., eqs. (4-1), (5)); real ones only."""
    ev = np.linalg.eigvals(reduced_laplacian(laplacian(adjacency)))
    if np.max(np.abs(ev.imag)) > 1e-9 * max(1.0, float(np.max(np.abs(ev)))):
        raise ValueError("the reduced Laplacian has complex eigenvalues: the real subsystem LMIs do not apply")
    # eigenvalues of a repeated root come out ~1e-8 apart (perturbation of a defective/derogatory
    # matrix of size <= 50); merge those within 1e-6 relative
    out: list[float] = []
    for lam in sorted(ev.real):
        if not out or lam - out[-1] > 1e-6 * max(1.0, abs(lam)):
            out.append(float(lam))
    return out


def _delay_levels(problem: SampledConsensusProblem) -> np.ndarray:
    lo, hi = problem.frac_range
    return lo + (np.arange(N_DELAY_LEVELS) + 0.5) * (hi - lo) / N_DELAY_LEVELS


def _ms(problem: SampledConsensusProblem, K: np.ndarray, eta: float) -> tuple[float, float]:
    """(MS spectral radius at eta, loss threshold p*) of gain ``K`` on this delay range."""
    modes = [problem.modes(K, float(t)) for t in _delay_levels(problem)]
    psi1 = [m.psi1 for m in modes]
    rho = ms_spectral_radius(psi1, modes[0].psi2, eta)
    return float(rho), float(ms_loss_threshold(psi1, modes[0].psi2).p_star)


def _certify_at_rate(prob: SampledConsensusProblem) -> dict[str, Any] | None:
    """A certified gain at Lemma-2 rate ``exp(DECAY T)`` on the ``alpha_2`` grid, or ``None``.

    For each ``alpha_2 = exp(-sigma T)`` the ``alpha_1`` with
    ``alpha_1^eta alpha_2^(1-eta) = exp(DECAY T)`` (Fan et al., eq. (16)); the first
    feasible pair is solved (minimal gamma, then the max-margin point) and certified
    without the solver (:func:`consensus_verify.synthesis.sampled_hinf.certify`).
    """
    eta = prob.eta
    log_rate = DECAY * prob.T
    builder = SampledHinfSynthesis(prob)
    for sigma in SIGMAS:
        a2 = math.exp(-sigma * prob.T)
        a1 = math.exp((log_rate - (1.0 - eta) * math.log(a2)) / eta)
        if not builder.feasible(a1, a2):
            continue
        try:
            sol = builder.solve(a1, a2)
        except SynthesisError:  # includes InfeasibleError: not certifiable at this pair
            continue
        cert = builder.certify(sol, n_grid=N_GRID)
        if cert.valid:
            return {"K": sol.K, "gamma": sol.gamma, "alpha_2": a2, "margin": cert.min_margin}
    return None


def delay_loss_point(params: dict[str, Any], seed: int) -> dict[str, Any]:
    """One point of the ``delay-loss`` sweep: certifiable at (delay range, loss)? and the MS boundary.

    ``params``: ``tau_lo``, ``tau_hi`` (seconds; one delay case) and ``loss`` (``p = 1 - eta``
    in (0, 1)).  Certifiable means: for every distinct subsystem eigenvalue, some
    ``alpha_2`` of the grid admits a certified gain at Lemma-2 rate ``exp(DECAY T)``
    (:func:`_certify_at_rate`).  Deterministic (``seed`` unused: no randomness).
    Returns the case ``m``, ``certified``, the largest ``gamma`` and smallest
    certificate margin over the subsystems, and the MS radius at this loss and the
    loss threshold ``p*`` of the fixed gain and of the certified gain.
    """
    del seed
    t0 = time.perf_counter()
    lo, hi, loss = float(params["tau_lo"]), float(params["tau_hi"]), float(params["loss"])
    eta = 1.0 - loss
    certified, gammas, margins, a2s, rho_cert, p_cert = True, [], [], [], [], []
    probs = [
        SampledConsensusProblem.create(A, B, C, G, lam, T, (lo, hi), eta)
        for lam in subsystem_eigenvalues(ADJACENCY)
    ]
    for prob in probs:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # solver chatter; the certificate decides
            got = _certify_at_rate(prob)
        if got is None:
            certified = False
            break
        gammas.append(got["gamma"])
        margins.append(got["margin"])
        a2s.append(got["alpha_2"])
        r_c, p_c = _ms(prob, got["K"], eta)
        rho_cert.append(r_c)
        p_cert.append(p_c)
    rho_fixed, p_star_fixed = _ms(probs[0], FIXED_GAIN, eta)
    nan = float("nan")
    return {
        "m": probs[0].m,
        "certified": certified,
        "gamma": max(gammas) if certified else nan,
        "alpha_2": min(a2s) if certified else nan,
        "certificate_margin": min(margins) if certified else nan,
        "ms_radius_certified_gain": max(rho_cert) if certified else nan,
        "p_star_certified_gain": min(p_cert) if certified else nan,
        "ms_radius_fixed_gain": rho_fixed,
        "p_star_fixed_gain": p_star_fixed,
        "seconds": time.perf_counter() - t0,
    }


def _analysis() -> Any:
    """``analysis.py`` of this folder, loaded by path (also inside a worker process)."""
    from consensus_verify.runner import import_paper_module

    return import_paper_module(HERE, "analysis")


def _burst_ratio(prob: SampledConsensusProblem, K: np.ndarray, alphas: tuple[float, float]) -> tuple[float, float]:
    """Worst unweighted pulse-energy ratio over a few burst positions (500 losses, share >= 0.976)."""
    an = _analysis()
    worst, weighted = 0.0, 0.0
    for channel in range(prob.G.shape[1]):
        for pre in (1, 3, 10):
            b = an.burst_energy(prob, K, channel=channel, pre=pre, losses=500, total=21000,
                                tau_frac=prob.frac_range[1], alphas=alphas)
            if b.ratio > worst:
                worst, weighted = b.ratio, b.weighted_ratio
    return worst, weighted


#: Version of the point functions' results; part of every robot-range/noise point, so that the sweep
#: cache (keyed by function name, parameters and seed) is not reused after the computation changed.
POINT_VERSION = 3

#: Relative tolerance of the exact identities (round-off of a few hundred steps of 5x5 products).
STEP_RTOL = 1e-9
#: Tolerance of the sampled model against solve_ivp (its rtol 1e-11 over one period).
ODE_RTOL = 1e-8
STEP_COLUMNS = ("steps_reduction", "steps_discretisation", "steps_uncertainty", "steps_lemmas")


def robot_steps(plant: Any, pa: SampledConsensusProblem, ra: Any, rb: Any, quick: bool) -> dict[str, Any]:
    """The modelling and proof-step checks of ``analysis.py`` for one robot (claims reduction-steps,
    discretisation-steps, uncertainty-bound, augmented-loop-steps): each column true iff every
    error of its group is within tolerance."""
    an = _analysis()
    x0 = np.column_stack([_IN["initial"][k] for k in ("v", "theta", "omega")]).astype(float)
    net = _IN["network"]
    eta = float(net["eta"])
    red = [an.reduction_errors(plant.A, plant.B, res.K, ADJACENCY, x0, T=T, tau_range=tuple(net[f"tau_range_{c}"]),
                               eta=eta, steps=200 if quick else 400, seed=7)
           for c, res in (("A", ra), ("B", rb)) if res is not None]
    keys = ("ML_minus_LbarM", "Lbar_entries", "full_vs_reduced", "reduced_vs_decoupled", "decoupled_vs_modes")
    disc = an.discretisation_errors(plant.A, plant.B, T, seed=8)
    unc = an.uncertainty_errors(pa.A, pa.B_lambda, T, pa.frac_range)
    lem = an.lemma_checks(pa, ra.K, ra.P, (ra.alpha_1, float(ra.alpha_2)), ra.gamma, seed=9,
                          steps=500 if quick else 2000)
    if rb is not None:
        lem_b = an.lemma_checks(rb.problem, rb.K, rb.P, (rb.alpha_1, float(rb.alpha_2)), rb.gamma, seed=10,
                                steps=500 if quick else 2000)
        lem = {**lem, **{f"B {k}": v for k, v in lem_b.items()}}
    return {
        "steps_reduction": bool(len(red) == 2 and all(r[k] <= STEP_RTOL for r in red for k in keys)),
        "steps_discretisation": bool(disc["sampled_vs_ode"] <= ODE_RTOL and disc["B0_plus_B1_minus_BT"] <= STEP_RTOL
                                     and disc["case_b_periods_without_exactly_one_arrival"] == 0
                                     and disc["case_b_vs_case_a_matrices"] <= STEP_RTOL),
        "steps_uncertainty": bool(unc["max_F_norm"] <= 1 + 1e-12 and unc["reconstruction_error"] <= STEP_RTOL),
        "steps_lemmas": bool(rb is not None and min(lem.values()) >= 0),
    }


def robot_point(params: dict[str, Any], seed: int) -> dict[str, Any]:
    """One robot of the plausible range: every parameter-dependent claim, as booleans.

    ``params``: ``M, I_v, I_w, r, l`` (the guessed physical parameters; ``k`` and the
    yaw damping ``b`` from ``[inputs.robot]``, ``c`` solved from ``b``), ``disturbance``
    (the reading of ``G``) and ``quick`` (coarser bisections).  Deterministic (``seed``
    unused).  Columns: ``assumptions_hold`` (Fan et al., eq. (1): stabilisable, ``B``
    full column rank), ``a_certified``/``b_certified`` (corrected Theorems 1/2: a gain
    with ``alpha > 1``, solver-free certificate), ``same_triple`` (case B's
    ``(gamma, alpha_1, alpha_2)`` certified for case A too), ``b_at_a_rates`` (case B
    feasible at case A's own rates), ``burst_violates`` (the unweighted bound of (19)-(20)
    fails on a rate-admissible loss burst), ``weighted_holds``, ``ms_certified`` (a
    mean-square H-infinity level), ``corollary_fails`` (MS-unstable below ``p = 1``),
    ``longer_delay_slower`` / ``more_loss_slower`` (expected-trajectory times),
    ``directed_ms_stable`` (case A's gain on the directed ring's complex subsystems).
    """
    del seed
    from consensus_verify.synthesis.sampled_hinf import (
        certify,
        check_stabilisable,
        max_certifiable_alpha1,
        synthesize,
    )

    an = _analysis()
    rb = _IN["robot"]
    quick = bool(params.get("quick", False))
    rtol = 0.15 if quick else 0.03
    n_grid = 21 if quick else 41
    phys = {k: float(params[k]) for k in ("M", "I_v", "I_w", "r", "l")}
    c = friction_for_yaw_damping(float(rb["yaw_damping_b"]), **phys)
    plant = differential_drive_robot(**phys, k=float(rb["k"]), c=c, disturbance=params["disturbance"])
    lam = subsystem_eigenvalues(ADJACENCY)[0]
    net = _IN["network"]
    eta = float(net["eta"])
    out: dict[str, Any] = {}
    try:
        check_stabilisable(plant.A, plant.B, T)
        ok = int(np.linalg.matrix_rank(plant.B)) == plant.B.shape[1]
    except ValueError:
        ok = False
    out["assumptions_hold"] = ok

    def problem(case: str, e: float = eta) -> SampledConsensusProblem:
        return SampledConsensusProblem.create(plant.A, plant.B, plant.C, plant.G, lam, T,
                                              tuple(net[f"tau_range_{case}"]), e, case=case)  # type: ignore[arg-type]

    pa, pb = problem("A"), problem("B")
    ba, bb = SampledHinfSynthesis(pa), SampledHinfSynthesis(pb)
    best = None
    for sigma in (3.0, 6.0):
        a2 = math.exp(-sigma * T)
        a1 = max_certifiable_alpha1(ba, a2, rtol=rtol)
        if math.isfinite(a1):
            rate = a1**eta * a2 ** (1 - eta)
            if best is None or rate > best[0]:
                best = (rate, a1, a2)
    out["a_certified"] = out["b_certified"] = out["same_triple"] = out["b_at_a_rates"] = False
    out["burst_violates"] = out["weighted_holds"] = out["ms_certified"] = False
    out["corollary_fails"] = out["longer_delay_slower"] = out["more_loss_slower"] = False
    out["directed_ms_stable"] = False
    for key in STEP_COLUMNS:
        out[key] = False
    if best is None or best[0] <= 1:
        return out
    rate, a1max, a2 = best
    a1 = math.exp((0.5 * math.log(rate) - (1 - eta) * math.log(a2)) / eta)
    try:
        ra = synthesize(pa, alphas=(a1, a2), builder=ba, n_grid=n_grid)
    except SynthesisError:
        return out
    out["a_certified"] = bool(ra.certificate.valid and ra.alpha > 1)
    out["gamma_A"] = ra.gamma
    out["b_at_a_rates"] = bool(bb.feasible(a1, a2))
    a1b = max_certifiable_alpha1(bb, a2, rtol=rtol)
    rb_res = None
    if math.isfinite(a1b) and a1b**eta * a2 ** (1 - eta) > 1:
        a1b_use = math.exp((0.5 * math.log(a1b**eta * a2 ** (1 - eta)) - (1 - eta) * math.log(a2)) / eta)
        try:
            rb_res = synthesize(pb, alphas=(a1b_use, a2), builder=bb, n_grid=n_grid)
        except SynthesisError:
            rb_res = None
    if rb_res is not None:
        out["b_certified"] = bool(rb_res.certificate.valid and rb_res.alpha > 1)
        out["gamma_B"] = rb_res.gamma
        try:
            sol = ba.solve(rb_res.alpha_1, a2)
            cert = certify(pa, sol.K, sol.P, max(rb_res.gamma, sol.gamma), rb_res.alpha_1, a2, n_grid=n_grid)
            out["same_triple"] = bool(cert.valid and sol.gamma <= rb_res.gamma)
        except SynthesisError:
            pass
    out.update(robot_steps(plant, pa, ra, rb_res, quick))
    ratio, weighted = _burst_ratio(pa, ra.K, (ra.alpha_1, a2))
    out["burst_ratio"], out["burst_weighted_ratio"] = ratio, weighted
    out["burst_violates"] = bool(ratio > ra.gamma**2)
    out["weighted_holds"] = bool(weighted <= ra.gamma**2)
    bm = SampledHinfSynthesis(pa, mode="MS")
    ams = max_certifiable_alpha1(bm, None, rtol=rtol)
    if math.isfinite(ams) and ams > 1:
        try:
            rm = synthesize(pa, alphas=math.sqrt(ams), mode="MS", builder=bm, n_grid=n_grid)
            out["ms_certified"] = bool(rm.certificate.valid)
            out["gamma_ms"] = rm.gamma
        except SynthesisError:
            pass
    p_stars = []
    for prob, res in ((pa, ra), (pb, rb_res)):
        if res is not None:
            _, p_star = _ms(prob, res.K, eta)
            p_stars.append(p_star)
    out["corollary_fails"] = bool(p_stars and max(p_stars) < 1.0)
    if rb_res is not None:
        x0 = np.column_stack([_IN["initial"][k] for k in ("v", "theta", "omega")]).astype(float)
        sim = _IN["simulation"]
        frac = float(sim["settle_fraction"])
        etas = [eta, *[float(e) for e in net["second_eta"]]]
        times = {}
        for case, res in (("A", ra), ("B", rb_res)):
            for e in etas:
                pe = problem(case, e)
                times[(case, e)] = an.mean_trajectory_settling(
                    pe, res.K, e, x0, float(sim[f"horizon_{case}"]), frac,
                    h0=str(params.get("h0", "zero")), delays=str(params.get("delays", "uniform")))
        out["longer_delay_slower"] = bool(all(np.all(times[("B", e)] > times[("A", e)]) for e in etas))
        out["more_loss_slower"] = bool(all(
            np.all(times[(c, e2)] > times[(c, eta)]) for c in ("A", "B") for e2 in etas[1:]))
        out["times_A"] = [float(t) for t in times[("A", eta)]]
        out["times_B"] = [float(t) for t in times[("B", eta)]]
    ring = np.roll(np.eye(ADJACENCY.shape[0]), -1, axis=1).T  # agent i receives from i-1
    lams = np.linalg.eigvals(reduced_laplacian(laplacian(ring)))
    radii = [an.subsystem_ms_radius(plant.A, plant.B, complex(lv), T, pa.frac_range, ra.K, eta) for lv in lams]
    out["directed_max_radius"] = max(radii)
    out["directed_ms_stable"] = bool(max(radii) < 1.0)
    return out


def noise_point(params: dict[str, Any], seed: int) -> dict[str, Any]:
    """One noise reading: the stationary disagreement and the azimuth random walk (exact, no simulation).

    ``params``: ``q`` (white-noise intensity), ``disturbance`` (reading of ``G``), ``K``
    (a case-A gain, rows as lists) and ``horizon`` (seconds).  The robot is the one of
    ``[inputs.robot]`` (``G`` as read).  With i.i.d. events of rate ``eta`` and delays
    uniform on the case-A range, the second moment of one subsystem's state obeys
    ``S = eta E[Psi_1 S Psi_1^T] + (1 - eta) Psi_2 S Psi_2^T + Gtil W Gtil^T`` with
    ``W = 2 W_d`` (the noise of ``z_i = x_i - x_1`` is ``xi_i - xi_1``); its stationary
    solution gives the late disagreement ``E |z_i|^2`` (> 0: a convergence region, not
    consensus).  The mean azimuth invariant ``theta + omega/b`` random-walks with
    variance ``w^T W_d w / N`` per sample; ``p_round`` is the probability that
    ``theta_inf`` still rounds to the published value (``published`` in params) at
    ``horizon``.  Deterministic (``seed`` unused).
    """
    del seed
    from math import erf, sqrt

    from consensus_verify.sim.networked import discrete_noise_covariance

    rb = _IN["robot"]
    phys = {k: float(rb[k]) for k in ("M", "I_v", "I_w", "r", "l")}
    b = float(rb["yaw_damping_b"])
    c = friction_for_yaw_damping(b, **phys)
    plant = differential_drive_robot(**phys, k=float(rb["k"]), c=c, disturbance=params["disturbance"])
    net = _IN["network"]
    eta = float(net["eta"])
    lam = subsystem_eigenvalues(ADJACENCY)[0]
    prob = SampledConsensusProblem.create(plant.A, plant.B, plant.C, plant.G, lam, T,
                                          tuple(net["tau_range_A"]), eta, case="A")
    K = np.asarray(params["K"], dtype=float)
    modes = [prob.modes(K, float(t)) for t in _delay_levels(prob)]
    d = modes[0].dim
    M = eta * np.mean([np.kron(m.psi1, m.psi1) for m in modes], axis=0) + (1 - eta) * np.kron(modes[0].psi2, modes[0].psi2)
    q = float(params["q"])
    Wd = discrete_noise_covariance(plant.A, plant.G, q, T)
    Gt = np.zeros((d, Wd.shape[0]))
    Gt[: Wd.shape[0], : Wd.shape[0]] = np.eye(Wd.shape[0])  # the sampled noise enters the state directly
    Q = Gt @ (2.0 * Wd) @ Gt.T
    S = np.linalg.solve(np.eye(d * d) - M, Q.reshape(-1)).reshape(d, d)
    S = 0.5 * (S + S.T)
    n = plant.A.shape[0]
    w = np.array([0.0, 1.0, 1.0 / b])
    N = ADJACENCY.shape[0]
    var_step = float(w @ Wd @ w) / N
    std = sqrt(var_step * float(params["horizon"]) / T)
    half = 0.05
    return {
        "disagreement_rms": [float(sqrt(max(S[i, i], 0.0))) for i in range(n)],
        "region": bool(np.trace(S[:n, :n]) > 0),
        "ms_radius": float(max(abs(np.linalg.eigvals(M)))),
        "theta_std_at_horizon": std,
        "p_round": float(erf(half / (std * sqrt(2.0)))) if std > 0 else 1.0,
    }


def robot_points(n: int, seed: int, quick: bool = False) -> list[dict[str, Any]]:
    """``n`` robots drawn log-uniformly from the plausible ranges of ``published.toml`` ``[ranges]``.

    The first point is the reproduction's own guess ([inputs.robot], ``G`` as read, zero
    initial held input, uniform delays); the others alternate the two readings of ``G``
    (``[ranges.disturbance]``), of the initial held input (``[ranges.h0]``) and of the delay
    distribution (``[ranges.delay_distribution]``), which enter the expected-trajectory times.
    """
    data = tomllib.loads((HERE / "published.toml").read_text(encoding="utf-8"))
    ranges = data.get("ranges", {})
    rb = _IN["robot"]
    names = ("M", "I_v", "I_w", "r", "l")
    missing = [k for k in names if k not in ranges]
    if missing:
        raise ValueError(f"published.toml lacks [ranges.{missing[0]}] (the plausible range of a guessed robot parameter)")
    readings = list(ranges.get("disturbance", {}).get("values", [rb["disturbance"]]))
    h0s = list(ranges.get("h0", {}).get("values", ["zero"]))
    dels = list(ranges.get("delay_distribution", {}).get("values", ["uniform"]))
    rng = np.random.default_rng(seed)
    pts = [{**{k: float(rb[k]) for k in names}, "disturbance": str(rb["disturbance"]), "h0": h0s[0],
            "delays": dels[0], "quick": quick, "version": POINT_VERSION}]
    for i in range(1, n):
        p: dict[str, Any] = {}
        for k in names:
            lo, hi = float(ranges[k]["low"]), float(ranges[k]["high"])
            p[k] = float(round(math.exp(rng.uniform(math.log(lo), math.log(hi))), 6))
        p["disturbance"] = str(readings[i % len(readings)])
        p["h0"] = str(h0s[(i // 2) % len(h0s)])
        p["delays"] = str(dels[(i // 4) % len(dels)])
        p["quick"] = quick
        p["version"] = POINT_VERSION
        pts.append(p)
    return pts


def _points(quick: bool) -> list[dict[str, Any]]:
    lo_b = float(_IN["network"]["tau_range_B"][0])
    ranges = [(0.0, T / 2), (0.0, T), (lo_b, lo_b + T / 2)]
    losses = [0.05, 0.2, 0.35, 0.5]  # certification ends between 0.35 and 0.5 (case A)
    if quick:
        ranges, losses = [(0.0, T), (lo_b, lo_b + T / 2)], [0.1, 0.4]
    return [
        {"tau_lo": lo, "tau_hi": hi, "loss": p["loss"]}
        for lo, hi in ranges
        for p in grid(loss=losses)
    ]


DEFAULT_POINTS = _points(quick=False)
QUICK_POINTS = _points(quick=True)

#: name -> (point function, default points); ``consensus-verify sweep fan NAME`` runs one.
SWEEPS: dict[str, tuple[Any, list[dict[str, Any]]]] = {
    "delay-loss": (delay_loss_point, DEFAULT_POINTS),
    "robot-range": (robot_point, robot_points(6, seed=0)),
}


# ---------------------------------------------------------------------------------------------
# into the report
# ---------------------------------------------------------------------------------------------


def _picklable_by_value() -> None:
    """Let worker processes unpickle this file's functions: it is loaded by path, not importable."""
    module = sys.modules.get(__name__)
    if module is None:
        return  # not registered: cloudpickle pickles the functions by value anyway
    for name in ("joblib.externals.cloudpickle", "cloudpickle"):
        if importlib.util.find_spec(name.split(".")[0]) is None:
            continue
        try:
            cp = importlib.import_module(name)
            cp.register_pickle_by_value(module)
        except (ImportError, ValueError):  # pragma: no cover - very old cloudpickle
            continue


def largest_certifiable_delay(res: SweepResult) -> dict[float, float]:
    """Per loss rate: the largest upper delay ``tau_hi`` of a certified range on the grid (nan if none)."""
    out: dict[float, float] = {}
    for row in res.rows:
        p = float(row["loss"])
        best = out.get(p, float("nan"))
        if row["certified"] and not best >= float(row["tau_hi"]):
            best = float(row["tau_hi"])
        out[p] = best
    return out


def delay_loss_figure(res: SweepResult) -> Any:
    """Certified points over (loss, delay range) and the fixed gain's MS boundary p*(range)."""
    rows = res.rows
    labels = sorted({(float(r["tau_lo"]), float(r["tau_hi"])) for r in rows})
    ypos = {rng: i for i, rng in enumerate(labels)}
    fig, ax = plt.subplots(figsize=(10.0, 4.4))
    fig.subplots_adjust(left=0.16, right=0.62, bottom=0.15, top=0.88)
    for cert, style in ((True, dict(marker="o", color="tab:green", ls="none", label="certified")),
                        (False, dict(marker="x", color="tab:red", ls="none", label="not certified"))):
        pts = [(float(r["loss"]), ypos[(float(r["tau_lo"]), float(r["tau_hi"]))])
               for r in rows if bool(r["certified"]) == cert]
        if pts:
            ax.plot(*zip(*pts, strict=True), ms=8, **style)  # type: ignore[arg-type]
    pstar: dict[tuple[float, float], float] = {}
    for r in rows:
        pstar[(float(r["tau_lo"]), float(r["tau_hi"]))] = float(r["p_star_fixed_gain"])
    ys = [ypos[rng] for rng in labels]
    ax.plot([pstar[rng] for rng in labels], ys, "s-", color="k", ms=6,
            label="MS boundary p* (fixed gain)")
    ax.set_yticks(ys, [f"[{1e3 * lo:g}, {1e3 * hi:g}]" for lo, hi in labels])
    ax.set_xlabel("packet-loss rate p = 1 - eta [1]", fontsize=11)
    ax.set_ylabel("delay range [ms]", fontsize=11)
    ax.tick_params(labelsize=10)
    ax.set_xlim(0, 1)
    ax.margins(y=0.25)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, fontsize=10)
    ax.set_title("Certifiable (Theorems 1/2 corrected, Lemma 2) vs MS stable", fontsize=12)
    return fig


def delay_loss_caption(res: SweepResult) -> str:
    """The caption of :func:`delay_loss_figure`, with the largest certifiable delay per loss rate."""
    best = largest_certifiable_delay(res)
    text = ", ".join(
        f"p = {p:g}: {'none' if math.isnan(d) else f'{1e3 * d:g} ms'}" for p, d in sorted(best.items())
    )
    nan_note = ""
    if any(not math.isfinite(float(r["p_star_fixed_gain"])) for r in res.rows):
        nan_note = (" Where the fixed gain stays mean-square stable up to p = 1 the threshold p* is NaN and "
                    "not plotted.")
    return (
        "Sweep over (delay range, loss rate): circles are points where the corrected LMIs with "
        "Lemma 2's rate condition gave a certificate (re-checked without the solver); the black line "
        "is the loss rate beyond which a fixed stabilising case-A gain is not mean-square stable (exact test). "
        f"Largest certifiable delay on the grid: {text}. Table: sweep-delay-loss.csv.{nan_note}"
    )


def add_sweeps(ledger: Any, ctx: Any) -> None:
    """Run the ``delay-loss`` sweep (``QUICK_POINTS`` under ``--quick``), add its figure, write the CSV.

    The figure is ``sweep-delay-loss``; the tidy table goes to
    ``<ctx.out_dir>/sweep-delay-loss.csv``.  Two local processes (joblib).
    """
    _picklable_by_value()
    points = QUICK_POINTS if ctx.quick else DEFAULT_POINTS
    ctx.progress(f"sweep delay-loss: {len(points)} points (delay range x loss rate)")
    res = run_sweep(delay_loss_point, points, seed=ctx.seed("sweep-delay-loss"), n_jobs=2,
                    progress=False)
    ctx.progress(f"sweep delay-loss done in {res.wall_time:.1f} s")
    Path(ctx.out_dir).mkdir(parents=True, exist_ok=True)
    res.to_csv(Path(ctx.out_dir) / "sweep-delay-loss.csv")
    ledger.add_figure("sweep-delay-loss", delay_loss_figure(res), delay_loss_caption(res))


#: The boolean columns of the robot-range sweep shown in its figure, with the claim each backs.
ROBOT_COLUMNS = {
    "a_certified": "theorem-1-corrected",
    "b_certified": "theorem-2-corrected",
    "same_triple": "case-b-same-rates",
    "ms_certified": "hinf-mean-square",
    "burst_violates": "hinf-unweighted-bound (flaw shown)",
    "corollary_fails": "corollary-admissible-loss (flaw shown)",
    "longer_delay_slower": "longer-delay-slower",
    "more_loss_slower": "more-loss-slower",
    "directed_ms_stable": "directed-graphs (gain MS-stable)",
    "assumptions_hold": "robot-assumptions",
    "steps_reduction": "reduction-steps",
    "steps_discretisation": "discretisation-steps",
    "steps_uncertainty": "uncertainty-bound",
    "steps_lemmas": "augmented-loop-steps",
}


def robot_range_figure(res: SweepResult) -> Any:
    """Which claim holds at which robot of the plausible range (left), and the burst ratio against gamma^2 (right)."""
    rows = res.rows
    cols = list(ROBOT_COLUMNS)
    grid_ = np.array([[1.0 if bool(r.get(c, False)) else 0.0 for r in rows] for c in cols])
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(13.0, 5.6), gridspec_kw={"width_ratios": [1.6, 1.0]})
    ax.imshow(grid_, cmap=plt.matplotlib.colors.ListedColormap(["#f4b6b6", "#b6e3b6"]), aspect="auto", vmin=0, vmax=1)
    ax.set_yticks(range(len(cols)), [ROBOT_COLUMNS[c] for c in cols], fontsize=10)
    ax.set_xticks(range(len(rows)), [f"{i + 1}" for i in range(len(rows))], fontsize=10)
    for i in range(len(cols)):
        for j in range(len(rows)):
            ax.text(j, i, "yes" if grid_[i, j] else "no", ha="center", va="center", fontsize=9)
    ax.set_xlabel("robot of the plausible range (1 = [inputs.robot]) (-)", fontsize=11)
    ax.set_ylabel("claim (-)", fontsize=11)
    ax.set_title("holds at the point (green) or not (red)", fontsize=12)
    ratio = np.array([float(r.get("burst_ratio", np.nan)) for r in rows])
    g2 = np.array([float(r.get("gamma_A", np.nan)) ** 2 for r in rows])
    gms2 = np.array([float(r.get("gamma_ms", np.nan)) ** 2 for r in rows])
    x = np.arange(1, len(rows) + 1)
    ax2.semilogy(x, ratio, "o", color="#d62728", ms=8, label="burst ratio sum|y|^2/sum|w|^2")
    ax2.semilogy(x, g2, "s", color="#1f77b4", ms=7, label="gamma^2 (per-event level)")
    ax2.semilogy(x, gms2, "^", color="#2ca02c", ms=7, label="gamma_ms^2 (mean-square level)")
    ax2.set_xticks(x, [str(i) for i in x], fontsize=10)
    ax2.tick_params(labelsize=10)
    ax2.set_xlabel("robot of the plausible range (-)", fontsize=11)
    ax2.set_ylabel("energy ratio (-)", fontsize=11)
    ax2.set_title("the loss-burst counterexample at every robot", fontsize=12)
    ax2.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), fontsize=10, frameon=False)
    fig.tight_layout()
    return fig


def robot_range_caption(res: SweepResult) -> str:
    """Caption of :func:`robot_range_figure`, naming the points and any value not plotted."""
    parts = []
    for i, r in enumerate(res.rows, start=1):
        parts.append(f"{i}: M = {r['M']:g} kg, I_v = {r['I_v']:g} kg m^2, I_w = {r['I_w']:g} kg m^2, "
                     f"r = {r['r']:g} m, l = {r['l']:g} m, G {r['disturbance']}, h0 {r.get('h0', 'zero')}, "
                     f"delays {r.get('delays', 'uniform')}")
    missing = [i for i, r in enumerate(res.rows, start=1) if "burst_ratio" not in r]
    note = (f" Points {missing} have no certified case-A gain: their ratios are not plotted (NaN)." if missing else "")
    return ("Robustness of the parameter-dependent claims over the plausible robots (sweep robot-range of "
            "reproductions/fan/sweeps.py, ranges of published.toml [ranges]). Points: " + "; ".join(parts) + "."
            + note)
