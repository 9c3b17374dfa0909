"""Claims of Fan et al. on the H-infinity bound, scope, modelling and proof steps (reproduce.py's ``CLAIMS``).

Each function ``claim_<id>(ledger, ctx, sh)`` computes one claim of ``published.toml`` on the
paper's own data (the robot of [inputs.robot], the complete graph, the initial states) with
the library, judges it by a named predicate with its slack, attaches a witness for a flaw,
and names the property tests that generalise it.  ``sh`` is reproduce.py's ``Shared`` (the
certified gains, the simulations, the robot-range sweep for the robustness records).  The
mathematics: ``derivations.md`` (sections named in each explanation).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from consensus_verify.claims import Evidence, Ledger, Predicate, Robustness, Tolerance, Witness
from consensus_verify.closed_loop import (
    case_a_modes,
    case_b_modes,
    paper_state_from_history,
)
from consensus_verify.graphs import laplacian, reduced_laplacian
from consensus_verify.plants import differential_drive_coefficients
from consensus_verify.runner import Context, import_paper_module
from consensus_verify.sampled import discretize_delayed
from consensus_verify.synthesis.sampled_hinf import SampledConsensusProblem, check_stabilisable

_HERE = Path(__file__).resolve().parent
analysis = import_paper_module(_HERE, "analysis")
sweeps_mod = import_paper_module(_HERE, "sweeps")


_r = analysis.round_evidence


def _expected_pulse_energy(problem: SampledConsensusProblem, K: np.ndarray, channel: int, n_levels: int = 8) -> float:
    """``E sum_k |y(k)|^2`` for a unit pulse on ``channel`` with i.i.d. events (rate ``eta``), uniform delays.

    The second moment ``S(k+1) = eta E[Psi_1 S Psi_1^T] + (1 - eta) Psi_2 S Psi_2^T`` summed over
    ``k``: ``(I - M) vec(S_sum) = vec(Gt e e^T Gt^T)``; ``inf`` if the loop is not MS stable.
    """
    lo, hi = problem.frac_range
    taus = lo + (np.arange(n_levels) + 0.5) * (hi - lo) / n_levels
    mds = [problem.modes(K, float(t)) for t in taus]
    eta = problem.eta
    M = eta * np.mean([np.kron(m.psi1, m.psi1) for m in mds], axis=0) + (1 - eta) * np.kron(mds[0].psi2, mds[0].psi2)
    if float(np.max(np.abs(np.linalg.eigvals(M)))) >= 1:
        return float("inf")
    Gt, Ct = mds[0].Gtil, mds[0].Ctil
    assert Gt is not None and Ct is not None
    g = Gt[:, channel]
    d = g.size
    S = np.linalg.solve(np.eye(d * d) - M, np.outer(g, g).reshape(-1)).reshape(d, d)
    return float(np.trace(Ct @ S @ Ct.T))


# =============================================================================================
# the H-infinity claim (F4.10)
# =============================================================================================


def claim_hinf_unweighted_bound(ledger: Ledger, ctx: Context, sh: Any) -> None:
    """Eqs. (19)-(20): the per-event inequalities do not give sum|y|^2 <= gamma^2 sum|w|^2 (a loss burst)."""
    ctx.progress("H-infinity claim: loss-burst energy ratio of the certified case-A gain")
    res = sh.synth_a
    prob = sh.problem("A")
    a = (res.alpha_1, float(res.alpha_2))
    g2 = res.gamma**2
    best: Any = None
    rows: dict[str, Any] = {}
    for channel in range(prob.G.shape[1]):
        for pre in (1, 3, 10):
            b = analysis.burst_energy(prob, res.K, channel=channel, pre=pre, losses=500, total=21000,
                                      tau_frac=prob.frac_range[1], alphas=a)
            if best is None or b.ratio > best[0].ratio:
                best = (b, channel, pre)
    b, channel, pre = best
    for nl in (0, 100, 200, 500, 1000, 2000):
        bb = analysis.burst_energy(prob, res.K, channel=channel, pre=pre, losses=nl, total=21000,
                                   tau_frac=prob.frac_range[1], alphas=a)
        rows[f"{nl} consecutive losses: sum|y|^2/sum|w|^2, weighted ratio, reception share"] = _r(
            [bb.ratio, bb.weighted_ratio, bb.share], 4)
    rows["gamma^2 of the certified per-event inequalities"] = _r(g2, 5)
    rows["expected pulse energy E sum|y|^2 under i.i.d. losses (channel 1, 2), same gain"] = _r(
        [_expected_pulse_energy(prob, res.K, c) for c in range(prob.G.shape[1])], 4)
    rb = sh.robot_sweep
    rows["across the plausible robots: burst ratio / gamma_A^2"] = _r(
        [r["burst_ratio"] / r["gamma_A"] ** 2 for r in rb.rows if "gamma_A" in r], 4)
    ledger.check(
        "hinf-unweighted-bound",
        predicate=Predicate("sum|y|^2 <= gamma^2 sum|w|^2 on every rate-admissible loss sequence: gamma^2 minus "
                            "the largest pulse-energy ratio found", g2 - b.ratio),
        method="reproductions/fan/analysis.burst_energy (exact minimal-coordinate event maps)",
        inputs=sh.robot_inputs(**{"per-event inequalities (20) = (E.1)": "structure",
                                  "gain K, P, gamma (corrected Theorem 1)": "reconstructed"}),
        witness=Witness(
            values={"gain": "certified case-A gain (claim theorem-1-corrected)", "w": f"unit pulse on noise channel {channel + 1} at k = 0",
                    "events": f"{pre} receptions, 500 consecutive losses, receptions up to k = 21000",
                    "reception share": round(b.share, 4), "eta": sh.eta, "delay tau' [s]": prob.frac_range[1]},
            relation="sum|y|^2 / sum|w|^2 <= gamma^2", lhs=b.ratio, rhs=g2),
        robustness=sh.robot_robustness("burst_violates", "the same burst breaks the unweighted bound for that robot's certified gain"),
        computed={"energy ratio": b.ratio, "gamma^2": g2, "weighted ratio": b.weighted_ratio},
        headline=(f"the H-infinity bound does not follow: one pulse, {pre} receptions, 500 losses, then receptions "
                  f"(share {b.share:.3f} >= eta) give sum|y|^2/sum|w|^2 = {b.ratio:.3g} > gamma^2 = {g2:.3g}"),
        explanation=(
            "The proof sums the per-event inequalities V(k+1) - alpha_s^-2 V(k) + |y|^2 - gamma^2 |w|^2 < 0 "
            "(20). With alpha_2 < 1 (V may grow during a loss) the sum gives only the weighted bound "
            "sum |y(k)|^2 / pi_{k+1} <= gamma^2 sum |w(k)|^2 / pi_{k+1}, pi_k = prod_{j<k} alpha_{s(j)}^-2 "
            "(derivations.md, What the per-event inequalities prove), which holds on the witness sequence "
            f"(weighted ratio {b.weighted_ratio:.3g} <= gamma^2). The unweighted J < 0 of (19) fails: a burst of "
            "losses keeps the input held while the azimuth integrates it, so the output energy grows like the "
            "cube of the burst length, although the sequence still has a reception share above eta (Lemma 2's "
            "rate condition holds). The paper's gamma is therefore not an l2 gain; under i.i.d. losses the "
            "expected pulse energy is small (rows), and a mean-square level is certified in claim "
            "hinf-mean-square. The same happens for every robot of the plausible range (robustness)."
        ),
        evidence=Evidence(numbers=rows, text=(
            "Property test that generalises the summation step: tests/test_ads.py "
            "(test_lemma2_per_sequence_bound_is_exact: the product bound along any event sequence).")),
    )


def claim_hinf_mean_square(ledger: Ledger, ctx: Context, sh: Any) -> None:
    """A gamma of the right kind: the mean-square (expected-energy) H-infinity level, certified."""
    res = sh.synth_ms
    prob = sh.problem("A")
    cert = res.certificate
    margin = cert.min_margin if cert.valid else -abs(cert.min_margin) - 1e-12
    slack = float(min(margin, math.log(res.alpha)))
    exp_e = [_expected_pulse_energy(prob, res.K, c) for c in range(prob.G.shape[1])]
    rows = {
        "K (mean-square design)": _r(res.K, 5),
        "alpha_ms (E V(k) <= alpha_ms^-2k V(0))": _r(res.alpha, 7),
        "gamma_ms (= 1.05 gamma_min), gamma_min": _r([res.gamma, res.gamma_min], 5),
        "certificate": cert.summary(),
        "mean-square radius at eta (exact test)": _r(res.ms_radius, 6),
        "exact expected pulse energy E sum|y|^2 (channel 1, 2) <= gamma_ms^2": _r([*exp_e, res.gamma**2], 5),
        "gamma of the ADS-mode design (a per-event level; claim hinf-unweighted-bound)": _r(sh.synth_a.gamma, 5),
    }
    rb = sh.robot_sweep
    rows["gamma_ms across the plausible robots"] = _r([r.get("gamma_ms", float("nan")) for r in rb.rows], 4)
    ledger.check(
        "hinf-mean-square",
        predicate=Predicate("a gain passes the solver-free mean-square certificate (every delay of case A) with "
                            "alpha_ms > 1: min(certificate margin, log alpha_ms)", slack, strict=True),
        method="consensus_verify.synthesis.sampled_hinf.synthesize(mode='MS') + certify(mode='MS')",
        inputs=sh.robot_inputs(**{"mean-square dissipation inequality (i.i.d. events)": "reconstructed",
                                  "i.i.d. losses of rate 1 - eta (the suite's reading of the paper's 'rate' of S2)": "reconstructed"}),
        robustness=(rob := sh.robot_robustness("ms_certified", "a mean-square level gamma_ms is certified for that robot")),
        computed={"gamma_ms": res.gamma, "alpha_ms": res.alpha, "K": _r(res.K, 5)},
        headline=(f"certified expected-energy level gamma_ms = {res.gamma:.3g}: E sum|y|^2 <= gamma_ms^2 sum|w|^2 "
                  f"for i.i.d. losses (the right kind of gamma; holds at {rob.holding}/{rob.points} sampled robots)"),
        explanation=(
            "The mean-square form of the per-event inequalities, eta Phi_1 + (1 - eta) Phi_2 < 0 with one "
            "alpha_ms > 1 (derivations.md, A gamma of the right kind), gives E V(k+1) - alpha_ms^-2 V(k) + "
            "|y|^2 - gamma_ms^2 |w|^2 < 0 for i.i.d. events, hence mean-square exponential stability and "
            "E sum |y|^2 <= gamma_ms^2 sum |w|^2 for every deterministic finite-energy w. It is certified "
            "without the solver on a delay grid and, via Petersen's lemma, for every delay; the exact expected "
            "pulse energies are below gamma_ms^2 (rows). This is the suite's replacement for the paper's bound, "
            "not the paper's step: item F4.10 (the per-event inequalities give sum |y|^2 <= gamma^2 sum |w|^2) "
            "is decided by claim hinf-unweighted-bound."
        ),
        evidence=Evidence(numbers=rows, text="Property tests of the mean-square form: tests/test_synthesis_sampled_hinf.py."),
        certificate=cert if callable(getattr(cert, "as_record", None)) else None,
    )


# =============================================================================================
# scope and modelling (F-A6, F3.2, F3.10, F3.14, F4.20, F4.22/F4.25)
# =============================================================================================


def _directed_ring(n: int, weight: float = 1.0) -> np.ndarray:
    """Directed ring: agent i receives from agent i-1 (a_{i,i-1} = weight)."""
    adj = np.zeros((n, n))
    for i in range(n):
        adj[i, (i - 1) % n] = weight
    return adj


def claim_directed_graphs(ledger: Ledger, ctx: Context, sh: Any) -> None:
    """Sec. 6: directed graphs. The ring's reduced Laplacian has complex eigenvalues: the theorems do not apply."""
    from consensus_verify.sim.networked import simulate_network

    ring = _directed_ring(sh.adjacency.shape[0])
    lams = np.linalg.eigvals(reduced_laplacian(laplacian(ring)))
    im = float(np.max(np.abs(lams.imag)))
    pl = sh.robot.plant
    K = sh.gain("A")
    radii = [analysis.subsystem_ms_radius(pl.A, pl.B, complex(lv), sh.T, sh.problem("A").frac_range, K, sh.eta)
             for lv in lams]
    Bl = -lams[0] * pl.B
    refused = f"B_lambda = -lambda B has imaginary parts up to {float(np.max(np.abs(Bl.imag))):.3g}: the real LMIs are not defined"
    chain = np.zeros_like(ring)
    for i in range(1, chain.shape[0]):
        chain[i, i - 1] = float(i)  # a directed weighted chain: agent i receives from i-1 with weight i
    lam_c = np.sort(np.linalg.eigvals(reduced_laplacian(laplacian(chain))).real)
    radii_c = [analysis.subsystem_ms_radius(pl.A, pl.B, complex(lv), sh.T, sh.problem("A").frac_range, K, sh.eta)
               for lv in lam_c]
    sim = simulate_network(pl.A, pl.B, K, ring, sh.x0, T=sh.T, tau_range=sh.tau_range("A"), eta=sh.eta,
                           horizon=60.0, runs=4, seed=ctx.seed("directed-ring"), store="final")
    spread = float(np.max(sim.final.max(axis=1) - sim.final.min(axis=1)))
    rows = {
        "directed ring (agent i receives from i-1): eigenvalues of Lbar": [f"{z.real:.4f}{z.imag:+.4f}i" for z in lams],
        "Theorem 1's subsystem with a complex lambda": refused,
        "case-A gain on each complex subsystem: mean-square radius (common events)": _r(radii, 5),
        "full network on the ring, case-A gain, 60 s: largest final disagreement (4 runs)": _r(spread, 3),
        "directed weighted chain (a_{i,i-1} = i - 1): eigenvalues of Lbar (real, unequal)": _r(lam_c, 6),
        "case-A gain on each chain subsystem: mean-square radius": _r(radii_c, 5),
        "across the plausible robots: case-A gain MS-stable on the ring's subsystems": [
            bool(r["directed_ms_stable"]) for r in sh.robot_sweep.rows],
    }
    ledger.check(
        "directed-graphs",
        predicate=Predicate("the directed example's subsystem eigenvalues are real (the hypothesis under which "
                            "the real LMIs of Theorems 1-2 are stated): minus max |Im lambda_i|", -im),
        method="reduced Laplacian spectrum + reproductions/fan/analysis.subsystem_ms_radius (complex subsystems)",
        inputs={"reduction (6), (7)": "structure", "directed ring (the suite's example)": "verbatim",
                **sh.robot_inputs()},
        witness=Witness(values={"graph": "directed ring of the 5 robots", "lambda": f"{lams[0].real:.4f}{lams[0].imag:+.4f}i"},
                        relation="max |Im lambda_i| <= 0", lhs=im, rhs=0.0),
        computed={"max |Im lambda_i|": im, "max MS radius with the case-A gain": max(radii)},
        headline=(f"Theorems 1-2 do not cover directed graphs: the ring's Lbar has complex eigenvalues "
                  f"(|Im| = {im:.3f}); the case-A gain happens to be MS-stable on them (radius {max(radii):.4f})"),
        explanation=(
            "The reduction (6) needs the eigenvalues lambda_i of Lbar; Theorems 1-2 are stated and proved for one "
            "real subsystem B_lambda = -lambda B (all lambda_i equal: the complete graph of the example). A "
            "genuinely directed graph, e.g. the directed ring, has complex lambda_i, for which the real LMIs are "
            "not even defined (row 2); unequal real lambda_i would need one K "
            "certified for every subsystem at once, which the paper does not formulate. So the claim 'the "
            "consensus for MAS with directed information flow was analyzed' is not backed by the theorems. On "
            "this example the case-A gain still stabilises every complex subsystem in mean square and the "
            "network reaches consensus (rows): the conclusion is not refuted, the method does not establish it "
            "(derivations.md, Directed graphs)."
        ),
        evidence=Evidence(numbers=rows, text=(
            "Property tests of the reduction on random digraphs: tests/test_graphs.py::test_reduction_identity, "
            "tests/test_sim_networked.py::test_decoupled_subsystems_reproduce_the_reduced_model (real "
            "diagonalisable Lbar only).")),
    )


def claim_common_events(ledger: Ledger, ctx: Context, sh: Any) -> None:
    """Sec. 3's one-switch model vs per-node events (the paper's TrueTime set-up): consensus value, times, loss."""
    ctx.progress("common vs per-node events: consensus values, times, loss effect")
    rows: dict[str, Any] = {}
    devs: list[np.ndarray] = []
    for case in ("A", "B"):
        for eta in (sh.eta, sh.eta_of("second")):
            common = sh.sim(case, eta, noisy=False)
            indep = sh.sim(case, eta, noisy=False, kind="independent")
            tc, ti = common.consensus_value()[:, 1], indep.consensus_value()[:, 1]
            devs.append(np.abs(ti - tc.mean()))
            rows[f"case {case}, eta {eta:g}: theta_inf common (min, max) / per-node (min, max)"] = _r(
                [tc.min(), tc.max(), ti.min(), ti.max()], 5)
            mc = np.median(sh.sim(case, eta, noisy=True).settling_time, axis=0)
            mi = np.median(sh.sim(case, eta, noisy=True, kind="independent").settling_time, axis=0)
            rows[f"case {case}, eta {eta:g}: median convergence times common / per-node (v, theta, omega) [s]"] = _r(
                [list(mc), list(mi)], 4)
    half = 0.05  # half the last printed digit of '2.3'
    alld = np.concatenate(devs)
    n_runs = int(alld.size)
    dev = float(np.percentile(alld, 95))  # the statistic: a quantile, which does not grow with the run count
    frac_out = float(np.mean(alld > half))
    rows["half of the last printed digit of theta_inf = 2.3"] = half
    rows["per-node runs pooled over the 4 configurations (cases A, B x 2 loss rates)"] = n_runs
    rows["|theta_inf(per-node) - theta_inf(common)| over those runs: median, 95th percentile, max"] = _r(
        [float(np.median(alld)), dev, float(np.max(alld))], 4)
    rows["fraction of per-node runs with |theta_inf - common value| > 0.05"] = _r(frac_out, 4)
    ledger.check(
        "common-events",
        predicate=Predicate("per-node events give the consensus azimuth of the common-event model to the printed "
                            "digit in at least 95 % of runs: 0.05 minus the 95th percentile of "
                            "|theta_inf(per-node) - theta_inf(common)| over the pooled runs", half - dev),
        method="consensus_verify.sim.networked.simulate_network(events='common' | 'independent')",
        inputs=sh.robot_inputs(**{"one delay/loss event per sample for the network (Sec. 3)": "structure",
                                  "per-node TrueTime network (Sec. 5)": "structure",
                                  "gain K (the suite's certified gains)": "reconstructed"}),
        witness=(Witness(values={"events": "independent per agent", "runs (pooled)": n_runs,
                                 "configurations": "cases A, B at eta 0.9 and the second rate, no noise",
                                 "fraction of runs beyond 0.05": round(frac_out, 4)},
                         relation="95th percentile of |theta_inf(per-node) - theta_inf(common)| <= 0.05",
                         lhs=dev, rhs=half)
                 if dev > half else None),
        robustness=None if dev > half else Robustness(
            varied=sh.varied(*sh.ROBOT_GUESSES), points=1, holding=1,
            reading="only the reproduction's own robot was simulated per node"),
        computed={"95th percentile of |theta_inf(per-node) - theta_inf(common)|": dev,
                  "fraction of runs beyond 0.05": frac_out, "runs": n_runs},
        headline=(f"the one-switch model is not the per-node network: per-node events move theta_inf by more than "
                  f"{dev:.3f} in 5 % of {n_runs} runs ({100 * frac_out:.0f} % of runs beyond the printed digit 0.05); "
                  "times and the loss effect barely change" if dev > half else
                  f"per-node events keep theta_inf within {dev:.3f} of the common-event value in 95 % of {n_runs} runs"),
        explanation=(
            "The reduction of Sec. 3 to one asynchronous subsystem needs one delay and one loss event per sample "
            "for the whole network: only then is sum_i u_i = 0 for the balanced complete graph, the mean follows "
            "the open loop and theta_inf = mean theta0 + mean omega0 / b exactly (derivations.md, The hidden "
            "common-event assumption). The paper simulates a TrueTime network with a node per robot, i.e. "
            "independent delays and losses; these break the invariant, and theta_inf spreads over runs "
            f"(95th percentile of the deviation {dev:.3f} over {n_runs} pooled runs; {100 * frac_out:.0f} % of the "
            "runs beyond the printed digit). The statistic is a quantile, so it does not grow with the number of "
            "runs as a maximum would; only the reproduction's robot was simulated per node (the robot-range sweep "
            "has no per-node simulations). The convergence times and the effect of the "
            "loss rate stay essentially those of the common model (rows; claim more-loss-slower), so the "
            "per-node network does not explain the published slowdown either."
        ),
        evidence=Evidence(numbers=rows, figures=["consensus-azimuth"], text=(
            "Property test: tests/test_sim_networked.py::test_independent_losses_break_the_invariant.")),
    )


def claim_remark_4_converse(ledger: Ledger, ctx: Context, sh: Any) -> None:
    """Remark 4: 'no feasible LMI => not stable' -- refuted by the example itself."""
    worst = sh.theorem1_rate_bound
    rho = float(sh.synth_a.ms_radius)
    alpha = float(sh.synth_a.alpha)
    ledger.check(
        "remark-4-converse",
        predicate=Predicate("infeasible LMIs (17), (18) imply that the loop is not robustly exponentially stable: "
                            "1 minus the certified Lemma-2 rate alpha of a gain (robust exponential stability over "
                            "every rate-admissible event sequence iff some alpha > 1 is certified)", 1.0 - alpha),
        method="claim theorem-1 (the printed LMIs are infeasible) + the certified case-A gain's mean-square radius",
        inputs=sh.robot_inputs(**{"LMIs (17R)/(18R)": "reconstructed", "gain K (corrected Theorem 1)": "reconstructed"}),
        witness=Witness(values={"LMIs (17), (18)": f"infeasible for every P (rate bound {worst:.4f} <= 1, claim theorem-1)",
                                "gain": "the certified case-A gain (claim theorem-1-corrected)",
                                "certificate": "Lemma 2 with the corrected LMIs, every delay of case A"},
                        relation="certified Lemma-2 rate alpha <= 1 (not robustly exponentially stable)", lhs=alpha, rhs=1.0),
        computed={"certified Lemma-2 rate alpha": alpha, "mean-square radius of the certified gain": rho,
                  "rate bound of the printed LMIs": worst},
        headline=(f"Remark 4's converse is false: the printed LMIs are infeasible, yet a certified gain makes the "
                  f"loop robustly exponentially stable (Lemma-2 rate alpha = {alpha:.5f} > 1; MS radius {rho:.4f} < 1)"),
        explanation=(
            "Theorems 1-2 are sufficient conditions; their infeasibility says nothing about stability. On the "
            "example the printed LMIs have no solution with (16) for any Lyapunov matrix (claim theorem-1), while "
            "the corrected LMIs give a gain whose Lemma-2 rate alpha > 1 is certified for every delay (claim "
            "theorem-1-corrected): robust exponential stability in the paper's own sense (Lemma 2, over every "
            "rate-admissible event sequence), and mean-square stable as well (exact test) -- so 'the system will not reach robustly exponentially stable state, if "
            "there are no feasible solutions' is false (derivations.md, Remark 4)."
        ),
        evidence=Evidence(numbers={"certified Lemma-2 rate alpha": _r(alpha, 7), "mean-square radius": _r(rho, 6),
                                   "printed-LMI rate bound": _r(worst, 5)}),
    )


def _scalar_instance(sh: Any, a: float, k: float) -> tuple[np.ndarray, np.ndarray]:
    """Event maps (10)/(11) of the plant ``x' = a x + u`` with gain ``k``, the example's T and case-A delays.

    Fan et al., eqs. (8)-(11) for a one-state agent (one subsystem, lambda = 1), built by the
    library's exact sampled model (minimal coordinates [z; h], the hold reading of (11)):
    returns the received maps over 21 delays and the lost-event map.
    """
    prob = SampledConsensusProblem.create(np.array([[a]]), np.array([[1.0]]), np.eye(1), np.eye(1), 1.0, sh.T,
                                          sh.tau_range("A"), sh.eta, case="A", form="generic")
    K = np.array([[k]])
    mds = [prob.modes(K, float(t)) for t in prob.tau_grid(21)]
    return np.array([m.psi1 for m in mds]), mds[0].psi2


def claim_corollary_ii(ledger: Ledger, ctx: Context, sh: Any) -> None:
    """Corollary (ii) is only necessary: an unstable plant of the paper's model diverges below its bound."""
    from consensus_verify.ads import corollary_loss_bound, ms_loss_threshold

    a, k = 1.0, 80.0  # unstable agent x' = x + u, a fast gain: received event stable, holding it overshoots
    fam, psi2 = _scalar_instance(sh, a, k)
    cb = corollary_loss_bound(fam, psi2)
    p_test = round(0.8 * cb.paper_p_max, 3)
    th = ms_loss_threshold(fam, psi2)
    est = analysis.lyapunov_exponent(fam, psi2, p_test, steps=5000 if sh.quick else 20000, chains=16,
                                     seed=ctx.seed("corollary-ii"))
    # the example's own loops are case (i) (open loop critically stable)
    fam_r, psi2_robot = sh.modes_family("A")
    cb_robot = corollary_loss_bound(fam_r, psi2_robot)
    rows = {
        "instance (the suite's construction): agent x' = x + u, gain u = 80 z, T and case-A delays of the example":
            "event maps (10)/(11) by the exact sampled model (hold reading of (11))",
        "rho_1 (max over 21 delays), rho_2": _r([cb.rho_1, cb.rho_2], 6),
        "eigenvalues of Psi_2 (the open loop: e^(aT) > 1, the held input 1)": _r(sorted(np.abs(np.linalg.eigvals(psi2))), 6),
        "Corollary case and its admissible p": [cb.case, _r(cb.paper_p_max, 6)],
        "tested loss rate p (0.8 x the bound)": p_test,
        "exact mean-square threshold p*": _r(th.p_star, 6),
        "top Lyapunov exponent at p (mean, standard error) [1/step]": _r([est.mean, est.stderr], 4),
        "the example's loops: Corollary case (rho_1, rho_2)": [cb_robot.case, _r(cb_robot.rho_1, 6), _r(cb_robot.rho_2, 6)],
    }
    lhs = est.mean - 5 * est.stderr
    is_ii = cb.case == "ii" and cb.rho_1 < 1 < cb.rho_2 and p_test < cb.paper_p_max
    ledger.check(
        "corollary-ii",
        predicate=Predicate("every loss rate below the Corollary (ii) bound gives stability: minus (top Lyapunov "
                            "exponent - 5 standard errors) at 0.8 x the bound, on an instance of case (ii)",
                            -lhs if is_ii else 1.0),
        method="event maps of (10)/(11) (SampledConsensusProblem.modes) + ads.corollary_loss_bound + "
               "analysis.lyapunov_exponent + ads.ms_loss_threshold",
        inputs={"Corollary (ii) formula, rho_s = max |lambda(Psi_s)|": "structure",
                "event maps (10), (11) (hold reading of (11))": "reconstructed",
                "counterexample instance (the suite's construction, not the paper's: x' = x + u, gain 80, the "
                "example's T and case-A delays)": "reconstructed"},
        witness=Witness(values={"agent": "x' = x + u (unstable)", "gain": k, "T [s]": sh.T,
                                "delays [s]": list(sh.tau_range("A")), "p": p_test,
                                "rho_1, rho_2": _r([cb.rho_1, cb.rho_2], 6), "bound": _r(cb.paper_p_max, 6)},
                        relation="top Lyapunov exponent - 5 standard errors <= 0 [1/step]", lhs=lhs, rhs=0.0)
        if is_ii and lhs > 0 else None,
        computed={"bound": cb.paper_p_max, "p tested": p_test, "Lyapunov exponent": est.mean, "MS threshold": th.p_star},
        headline=(f"Corollary (ii) is not sufficient: an unstable agent of the paper's model (x' = x + u, one gain, "
                  f"case-A delays) has bound p < {cb.paper_p_max:.3f}, yet at p = {p_test:.3f} the top Lyapunov "
                  f"exponent is {est.mean:+.3f} per step (almost-sure divergence; MS-unstable from p* = {th.p_star:.3f})"),
        explanation=(
            "The bound p < ln rho_1/(ln rho_1 - ln rho_2) follows from Lemma 4 (alpha_s < 1/rho_s for a common "
            "quadratic V) and (16): it is what Lemma 2 could at best certify, a necessary condition for a Lemma-2 "
            "certificate, not a stability guarantee (derivations.md, The Corollary). The instance is built from "
            "the paper's own model -- an unstable plant (rho_2 = e^(aT) > 1), the example's T and case-A delay "
            "range, one gain, event maps (10)/(11) -- but it is the suite's construction, not the paper's (the "
            "paper's robot is case (i), row). The fast gain makes the received event stable (rho_1 < 1); a lost "
            "packet holds an input sized for the old state, so runs of losses overshoot, and at 0.8 times the "
            "admissible loss rate almost every trajectory diverges."
        ),
        evidence=Evidence(numbers=rows, text="Property test of the formula: tests/test_ads.py::test_corollary_case_ii_formula."),
    )


def claim_corollary_i_stable_open_loop(ledger: Ledger, ctx: Context, sh: Any) -> None:
    """Corollary (i) under its strong premise (Psi_2 power-bounded): a stable agent diverges at some p < 1."""
    from consensus_verify.ads import corollary_loss_bound, ms_loss_threshold

    a, k = -1.0, 10.0  # stable agent x' = -x + u; Psi_2 has the eigenvalues e^(-T) and 1 (semisimple)
    fam, psi2 = _scalar_instance(sh, a, k)
    cb = corollary_loss_bound(fam, psi2)
    alg, geo = analysis.jordan_block_at_one(psi2)
    growth = analysis.psi2_growth(psi2)
    th = ms_loss_threshold(fam, psi2)
    p_test = 0.99
    est = analysis.lyapunov_exponent(fam, psi2, p_test, steps=5000 if sh.quick else 20000, chains=16,
                                     seed=ctx.seed("corollary-i-stable-open-loop"))
    premise = cb.case == "i" and alg == geo and cb.rho_1 < 1 and max(growth.values()) < 10.0
    lhs = est.mean - 5 * est.stderr
    rows = {
        "instance (the suite's construction): agent x' = -x + u, gain u = 10 z, T and case-A delays of the example":
            "event maps (10)/(11) by the exact sampled model (hold reading of (11))",
        "eigenvalues of Psi_2 (open loop: e^(-T) and the held input 1)": _r(sorted(np.abs(np.linalg.eigvals(psi2))), 6),
        "eigenvalue 1 of Psi_2: algebraic / geometric multiplicity (semisimple: critically stable)": [alg, geo],
        "||Psi_2^k|| for k = 10, 100, 1000, 10000 (bounded)": _r(list(growth.values()), 4),
        "rho_1 (received event, max over 21 delays) < 1": _r(cb.rho_1, 6),
        "Corollary case and its admissible p": [cb.case, _r(cb.paper_p_max, 6)],
        "exact mean-square threshold p*": _r(th.p_star, 6),
        "top Lyapunov exponent at p = 0.99 (mean, standard error) [1/step]": _r([est.mean, est.stderr], 4),
    }
    ledger.check(
        "corollary-i-stable-open-loop",
        predicate=Predicate("an instance meeting the strong premise (Psi_2 power-bounded, rho(Psi_1) < 1) is stable "
                            "for every p < 1: minus (top Lyapunov exponent - 5 standard errors) at p = 0.99",
                            -lhs if premise else 1.0),
        method="event maps of (10)/(11) (SampledConsensusProblem.modes) + analysis.jordan_block_at_one, psi2_growth, "
               "lyapunov_exponent + ads.ms_loss_threshold",
        inputs={"Corollary (i) as stated": "structure", "event maps (10), (11) (hold reading of (11))": "reconstructed",
                "counterexample instance (the suite's construction, not the paper's: x' = -x + u, gain 10, the "
                "example's T and case-A delays)": "reconstructed"},
        witness=Witness(values={"agent": "x' = -x + u (stable)", "gain": k, "T [s]": sh.T,
                                "delays [s]": list(sh.tau_range("A")), "p": p_test,
                                "Psi_2": "eigenvalues e^(-T), 1 (semisimple), sup_k ||Psi_2^k|| = "
                                         f"{max(growth.values()):.3g}"},
                        relation="top Lyapunov exponent - 5 standard errors <= 0 [1/step]", lhs=lhs, rhs=0.0)
        if premise and lhs > 0 else None,
        computed={"p* (mean square)": th.p_star, "Lyapunov exponent at p = 0.99": est.mean,
                  "sup ||Psi_2^k||": max(growth.values())},
        headline=(f"Corollary (i) is false even under its strong premise: a stable agent (x' = -x + u, gain 10; "
                  f"Psi_2 power-bounded, rho(Psi_1) = {cb.rho_1:.3f}) is mean-square unstable from p* = {th.p_star:.3f} "
                  f"and diverges almost surely at p = 0.99 (exponent {est.mean:+.4f} +- {est.stderr:.4f} per step)"),
        explanation=(
            "The premise in its strong reading holds on this instance: the open loop Psi_2 (a lost packet holds "
            "the input) has the eigenvalues e^(-T) < 1 and a semisimple 1, so ||Psi_2^k|| stays bounded (rows), "
            "and the received event is stable (rho_1 < 1, the closed-loop condition of the proof, item F4.24). "
            "The conclusion fails: during a long run of losses the state settles where the held input drives it "
            "(plant DC gain 1), and the next reception sets an input 10 times larger in magnitude (loop DC gain "
            "10), so each long burst multiplies |h| by about 10; "
            "with p close to 1 bursts dominate and almost every trajectory diverges. The proof's step "
            "alpha_s < 1/rho_s (Lemma 4) is only necessary for a common quadratic V (derivations.md, The "
            "Corollary). The instance is built from the paper's model (one agent, the example's T and delays, "
            "one gain, event maps (10)/(11)); it is the suite's construction, not the paper's."
        ),
        evidence=Evidence(numbers=rows),
    )


def claim_open_loop_critically_stable(ledger: Ledger, ctx: Context, sh: Any) -> None:
    """Sec. 5 'the open loop MAS is critically stable': true of A_k, false of the lost-event map Psi_2."""
    import scipy.linalg

    pl = sh.robot.plant
    Ak = scipy.linalg.expm(pl.A * sh.T)
    a_alg, a_geo = analysis.jordan_block_at_one(Ak)
    rows: dict[str, Any] = {
        "A_k = e^(AT): |eigenvalues|": _r(sorted(np.abs(np.linalg.eigvals(Ak))), 6),
        "A_k: eigenvalue 1, algebraic / geometric multiplicity (the literal statement: semisimple)": [a_alg, a_geo],
    }
    worst = (0, 0, "")
    for case in ("A", "B"):
        _, psi2 = sh.modes_family(case)
        alg, geo = analysis.jordan_block_at_one(psi2)
        rows[f"case {case}: Psi_2 eigenvalue 1, algebraic / geometric multiplicity"] = [alg, geo]
        rows[f"case {case}: ||Psi_2^k|| for k = 10, 100, 1000, 10000"] = _r(list(analysis.psi2_growth(psi2).values()), 4)
        if geo - alg < worst[1] - worst[0] or not worst[2]:
            worst = (alg, geo, case)
    alg, geo, wcase = worst
    ledger.check(
        "open-loop-critically-stable",
        predicate=Predicate("the open loop of the Corollary, Psi_2 (both cases), is critically stable: its eigenvalue "
                            "1 is semisimple (sup_k ||Psi_2^k|| < inf); geometric minus algebraic multiplicity, the "
                            "smaller over the cases", float(geo - alg)),
        method="reproductions/fan/analysis.jordan_block_at_one, psi2_growth on sh.modes_family (minimal coordinates)",
        inputs=sh.robot_inputs(**{"Psi_2 of (11) and (15) (hold reading)": "reconstructed"}),
        witness=Witness(values={"case": wcase, "map": "Psi_2 (a lost packet holds the input)",
                                "cause": "the azimuth integrates the held input (theta' = omega)"},
                        relation="algebraic multiplicity of the eigenvalue 1 of Psi_2 <= its geometric multiplicity",
                        lhs=float(alg), rhs=float(geo)) if geo < alg else None,
        robustness=None if geo < alg else Robustness(
            varied=sh.varied(*sh.ROBOT_GUESSES), points=1, holding=1,
            reading="the reproduction's robot only"),
        computed={"A_k multiplicities": [a_alg, a_geo], "Psi_2 multiplicities": [alg, geo]},
        headline=(f"A_k is critically stable (simple eigenvalue 1), but the open loop the Corollary uses is not: "
                  f"Psi_2 has a Jordan block at 1 (multiplicities {alg}/{geo}), ||Psi_2^k|| grows without bound"),
        explanation=(
            "The literal statement about the plant holds: A_k = e^(AT) has spectral radius 1 with a simple "
            "eigenvalue 1 (theta' = omega, rows). What the Corollary needs is the open loop of the networked "
            "system -- the lost-event map Psi_2, which holds the last input -- and there the eigenvalue 1 is "
            "defective: the held input keeps driving omega and hence theta, so ||Psi_2^k|| grows linearly "
            "(rows). This holds for every robot of the plausible range (an integrator fed by a held input: the "
            "structure, not the parameter values, makes the Jordan block). Corollary (i) is therefore applied to "
            "an open loop that is not critically stable (claim corollary-admissible-loss; derivations.md, The "
            "Corollary)."
        ),
        evidence=Evidence(numbers=rows),
    )


def claim_lemma_2_rate(ledger: Ledger, ctx: Context, sh: Any) -> None:
    """Lemma 2 'the largest such alpha is the convergence rate' against the loop's actual decay."""
    res = sh.synth_a
    log_alpha = math.log(float(res.alpha))
    est = next(e for e in sh.lyap["A"] if abs(e.p - (1 - sh.eta)) < 1e-9)
    decay = -float(est.mean)
    rel = abs(decay - log_alpha) / decay if decay > 0 else float("inf")
    ok = rel <= 0.1
    ledger.check(
        "lemma-2-rate",
        predicate=Predicate("the certified Lemma-2 log-rate log alpha equals the loop's actual decay rate (minus the "
                            "top Lyapunov exponent at p = 1 - eta) to within 10 %: 0.1 minus the relative difference",
                            0.1 - rel),
        method="certified rate of claim theorem-1-corrected vs analysis.lyapunov_exponent (i.i.d. losses, uniform delays)",
        inputs=sh.robot_inputs(**{"gain K, alpha_1, alpha_2 (corrected Theorem 1)": "reconstructed",
                                  "i.i.d. losses of rate 1 - eta (the suite's reading)": "reconstructed"}),
        robustness=Robustness(
            varied=sh.varied(*sh.ROBOT_GUESSES), points=1, holding=int(ok),
            reading="only the reproduction's robot (the robot-range sweep does not estimate Lyapunov exponents)"),
        computed={"log alpha per step (certified)": log_alpha, "actual decay rate per step": decay,
                  "standard error of the decay rate": float(est.stderr), "ratio actual / certified": decay / log_alpha},
        headline=(f"the certified rate is {'the' if ok else 'only a bound on the'} convergence rate: log alpha = "
                  f"{log_alpha:.4g} per step, actual decay {decay:.4g} +- {est.stderr:.1g} per step "
                  f"({decay / log_alpha:.2g}x; one robot)"),
        explanation="" if ok else (
            "Lemma 2 gives V(k) <= prod alpha_s^-2 V(0): the certified alpha is a guaranteed rate, not the rate at "
            "which the loop converges. On the certified case-A loop the state decays (top Lyapunov exponent at "
            f"the loss rate 1 - eta, i.i.d. losses) {decay / log_alpha:.2g} times faster than the certified "
            "log-rate, and the largest alpha the Lyapunov matrix allows is still a bound (claim "
            "augmented-loop-steps, lemma2_rate). So 'the largest such alpha is the convergence rate' holds only "
            "as a definition of a certified rate (derivations.md, Lemmas 1-4). Checked on the reproduction's "
            "robot only."
        ),
        evidence=Evidence(numbers={"alpha_1, alpha_2, alpha": _r([res.alpha_1, float(res.alpha_2), float(res.alpha)], 7),
                                   "top Lyapunov exponents of the case-A loop (p: mean, se)": {
                                       f"p={e.p:g}": _r([e.mean, e.stderr], 4) for e in sh.lyap["A"]}}),
    )


def claim_rate_depends_on_alphas(ledger: Ledger, ctx: Context, sh: Any) -> None:
    """Remark 4: the certified rate depends on the chosen alpha_s (the region of case A)."""
    eta = sh.eta
    pts = [(a2, a1) for a2, a1 in sh.region_a if math.isfinite(a1)]
    logs = [eta * math.log(a1) + (1 - eta) * math.log(a2) for a2, a1 in pts]
    spread = (max(logs) - min(logs)) / max(abs(v) for v in logs) if len(logs) >= 2 else 0.0
    ok = spread > 0.05
    ledger.check(
        "rate-depends-on-alphas",
        predicate=Predicate("the largest certifiable log-rate differs between the alpha_2 values of the grid by more "
                            "than 5 % of its largest magnitude: relative spread minus 0.05", spread - 0.05, strict=True),
        method="max_certifiable_alpha1 on case A's alpha_2 grid (claim theorem-1-corrected's region)",
        inputs=sh.robot_inputs(**{"corrected LMIs (dilation, full Lyapunov matrix on [z; h])": "reconstructed"}),
        robustness=Robustness(
            varied=sh.varied(*sh.ROBOT_GUESSES), points=1, holding=int(ok),
            reading="only the reproduction's robot (the robot-range sweep certifies one alpha_2 per robot)"),
        computed={"(alpha_2, largest alpha_1, log-rate)": [[_r(a2, 6), _r(a1, 6), _r(v, 4)] for (a2, a1), v in zip(pts, logs, strict=True)],
                  "relative spread": spread},
        headline=(f"the certified rate depends on the chosen alpha_2: log-rates {min(logs):.3g} to {max(logs):.3g} per "
                  f"step over {len(pts)} alpha_2 values (one robot); the actual decay of a fixed gain does not"),
        explanation=(
            "Remark 4's statement holds for the certified rate: for each alpha_2 the largest alpha_1 with feasible "
            "corrected LMIs gives a different alpha_1^eta alpha_2^(1-eta) (region figure). It is a property of the "
            "certificate, not of the loop: the actual decay of a fixed gain is one number (claim lemma-2-rate), "
            "independent of the alpha_s chosen to certify it (derivations.md, Lemmas 1-4). Checked on the "
            "reproduction's robot only."
            if ok else "The certified rate hardly changes with alpha_2 on this grid (rows)."
        ),
        evidence=Evidence(numbers={"region (alpha_2, largest alpha_1)": _r(sh.region_a, 6)}, figures=["alpha-region"]),
    )


def claim_psi2_stated_state(ledger: Ledger, ctx: Context, sh: Any) -> None:
    """Eq. (11): Z = [z(k); z(k-1)] with the lost-event map mis-models two consecutive losses."""
    prob = sh.problem("A")
    K = sh.gain("A")
    d = prob.discretization(0.5 * prob.T)
    lit = case_a_modes(d, K, coords="paper_literal")
    hold = case_a_modes(d, K, coords="paper")
    n = prob.n_states
    z_prev, z0 = sh.x0[1] - sh.x0[0], sh.x0[2] - sh.x0[0]
    Z0 = np.concatenate([z0, z_prev])
    Z1 = hold.psi1 @ Z0  # received: [z(1); z(0)]
    # the loop itself (the hold reading is the loop: tests/test_closed_loop.py)
    Zh = hold.psi2 @ (hold.psi2 @ Z1)  # two losses, input K z(0) held
    Zl = lit.psi2 @ (lit.psi2 @ Z1)
    z2 = hold.psi2 @ Z1
    gap_lit = float(np.max(np.abs(Zl[:n] - Zh[:n])))
    gap_state = float(np.max(np.abs(Zh[n:] - z2[:n])))  # the hold reading's second block is not z(k-1)
    scale = float(np.max(np.abs(Zh[:n])))
    worst = min(gap_lit, gap_state) / scale
    rows = {
        "literal reading ([I, 0] second row): |z(3) - true z(3)| after two losses": _r(gap_lit, 4),
        "hold reading ([0, I] second row): |second block - z(k-1)| after two losses": _r(gap_state, 4),
        "|z(3)| (scale)": _r(scale, 4),
        "expected gap of the literal reading B_T K (z(1) - z(0))": _r(float(np.max(np.abs(d.BT @ K @ (Z1[:n] - Z0[:n])))), 4),
    }
    ledger.check(
        "psi2-stated-state",
        predicate=Predicate("one reading of (11) with the stated state Z = [z(k); z(k-1)] reproduces the loop over "
                            "two consecutive losses: 1e-9 minus the smaller relative gap of the two readings",
                            1e-9 - worst),
        method="consensus_verify.closed_loop.case_a_modes (coords 'paper' and 'paper_literal')",
        inputs=sh.robot_inputs(**{"Psi_1 of (10), stated Z": "structure", "second block row of (11) (both readings)": "reconstructed", "gain K (corrected Theorem 1)": "reconstructed"}),
        witness=Witness(values={"events": "reception, loss, loss", "tau' [s]": 0.5 * prob.T,
                                "initial z(0), z(-1)": "from the paper's initial states"},
                        relation="smaller relative gap of the two readings <= 1e-9", lhs=worst, rhs=1e-9),
        computed={"relative gap, literal reading": gap_lit / scale, "relative gap of the state, hold reading": gap_state / scale},
        headline=("the stated state Z = [z(k); z(k-1)] cannot describe two losses in a row: the literal (11) applies "
                  "K z(k-1), never sent; the hold reading keeps the last transmitted state instead of z(k-1)"),
        explanation=(
            "A loss holds the previous input (Sec. 3, Remark 2; the hold reading reproduces the loop exactly). "
            "With Z = [z(k); z(k-1)] the lost-event map must produce K z(k-1) as the next input, which is the "
            "input of the last *reception* only after a single loss. After two losses the literal second row "
            "[I, 0] feeds back K z(k-1), a state that was never transmitted (gap B_T K (z(1) - z(0)), row 4); "
            "the reconstructed row [0, I] holds the input correctly but then the second block is the last "
            "transmitted state, not z(k-1). The paper's state definition is wrong under consecutive losses; the "
            "consistent model is Z = [z(k); zbar(k)] with zbar the last transmitted state (derivations.md, The "
            "lost-event map)."
        ),
        evidence=Evidence(numbers=rows, text="Property test: tests/test_closed_loop.py::test_literal_s2_reading_is_not_a_hold."),
    )


def claim_case_b_stated_state(ledger: Ledger, ctx: Context, sh: Any) -> None:
    """Eq. (14): Z = [z; u(k-1); u(k-2)] is the state only without loss (case B, m = 2)."""
    prob = sh.problem("B")
    K = sh.gain("B")
    n, p = prob.n_states, prob.n_inputs
    rng = ctx.rng("case-b-stated-state")
    hist = [K @ (sh.x0[2] - sh.x0[0]), K @ (sh.x0[3] - sh.x0[0])]  # u(-1), u(-2)
    z = sh.x0[1] - sh.x0[0]
    zeta = paper_state_from_history(z, hist)
    no_loss_gap = 0.0
    for _ in range(6):
        md = case_b_modes(discretize_delayed(prob.A, prob.B_lambda, prob.T, prob.T + float(rng.uniform(0.1, 0.9)) * prob.T), K)
        u_k = K @ zeta[:n]
        zeta = md.psi1 @ zeta
        hist = [u_k, *hist[:-1]]
        no_loss_gap = max(no_loss_gap, float(np.max(np.abs(zeta - paper_state_from_history(zeta[:n], hist)))))
    md = case_b_modes(discretize_delayed(prob.A, prob.B_lambda, prob.T, 1.5 * prob.T), K)
    u_k = K @ zeta[:n]
    lost = md.psi2 @ zeta
    hist2 = [u_k, *hist[:-1]]
    gap = float(np.max(np.abs(lost[-p:] - hist2[-1])))
    scale = float(np.max(np.abs(lost[-p:]))) or 1.0
    rows = {
        "without loss: max |register state - [z; u(k-1); u(k-2)]| over 6 steps": _r(no_loss_gap, 3),
        "after one loss: held input h (the register model) vs the paper's last slot u(k-2)": [_r(lost[-p:], 5), _r(hist2[-1], 5)],
        "relative gap": _r(gap / scale, 4),
    }
    ledger.check(
        "case-b-stated-state",
        predicate=Predicate("the stated state [z; u(k-1); u(k-2)] is the loop's state after a loss: 1e-9 minus the "
                            "relative gap between the held input and u(k-2)", 1e-9 - gap / scale),
        method="consensus_verify.closed_loop.case_b_modes + paper_state_from_history",
        inputs=sh.robot_inputs(**{"stated Z of (14)": "structure", "Psi_2 of (15)": "reconstructed",
                                  "gain K (corrected Theorem 2)": "reconstructed"}),
        witness=Witness(values={"events": "6 receptions, then one loss", "tau [s]": 1.5 * prob.T},
                        relation="|held input - u(k-2)| / |held input| <= 1e-9", lhs=gap / scale, rhs=1e-9),
        computed={"relative gap after one loss": gap / scale, "gap without loss": no_loss_gap},
        headline=("case B's stated state [z; u(k-1); u(k-2)] is the state only without loss: after one loss the "
                  f"actuator holds an older input (relative gap {gap / scale:.2g})"),
        explanation=(
            "Without loss the register model [z; u(k-1) in flight; h held] equals the paper's Z = [z; u(k-1); "
            "u(k-2)] (row 1: round-off). After a loss the actuator keeps the input it holds, which is then no "
            "longer u(k-2): the paper's state and its (15) (of which only the first row is readable) cannot "
            "describe repeated losses. The reconstructed Psi_2 of the register model does (claim "
            "reduction-steps, with losses; derivations.md, Case B: the register model)."
        ),
        evidence=Evidence(numbers=rows, text=(
            "Property test: tests/test_closed_loop.py::test_case_b_paper_coordinates_agree_exactly_without_loss.")),
    )


# =============================================================================================
# the example's standing assumptions and the proof steps on its data
# =============================================================================================


def claim_robot_assumptions(ledger: Ledger, ctx: Context, sh: Any) -> None:
    """Eq. (1)'s assumptions, A diagonalisable (Sec. 3), and (33) from the Newton-Euler equations (32)."""
    pl = sh.robot.plant
    A, B, C = pl.A, pl.B, pl.C
    try:
        check_stabilisable(A, B, sh.T)
        stab = 1.0
    except ValueError:
        stab = -1.0
    rank_b = int(np.linalg.matrix_rank(B))
    obs = int(np.linalg.matrix_rank(np.vstack([C @ np.linalg.matrix_power(A, k) for k in range(A.shape[0])])))
    lam, V = np.linalg.eig(A)
    cond = float(np.linalg.cond(V))
    p = sh.robot.params
    co = differential_drive_coefficients(**p)  # type: ignore[arg-type]
    # Newton-Euler: (M r^2 + 2 I_w) v' = k r (u_l + u_r) - 2 c v, (I_v r^2 + 2 I_w l^2) omega' = k r l (u_r - u_l) - 2 c l^2 omega
    rng = ctx.rng("robot-newton-euler")
    x, u = rng.standard_normal(3), rng.standard_normal(2)
    mv = p["M"] * p["r"] ** 2 + 2 * p["I_w"]
    mw = p["I_v"] * p["r"] ** 2 + 2 * p["I_w"] * p["l"] ** 2
    ne = np.array([(p["k"] * p["r"] * (u[0] + u[1]) - 2 * p["c"] * x[0]) / mv, x[2],
                   (p["k"] * p["r"] * p["l"] * (u[1] - u[0]) - 2 * p["c"] * p["l"] ** 2 * x[2]) / mw])
    ne_err = float(np.max(np.abs(A @ x + B @ u - ne)))
    slack = min(stab, rank_b - B.shape[1] + 0.5, obs - A.shape[0] + 0.5, 1e6 - cond, 1e-12 - ne_err)
    rb = sh.robot_sweep
    ledger.check(
        "robot-assumptions",
        predicate=Predicate("(A, B) stabilisable, B full column rank, (A, C) observable, A diagonalisable "
                            "(eigenvector condition < 1e6), (33) solves (32) to round-off: the smallest margin", slack),
        method="consensus_verify.synthesis.sampled_hinf.check_stabilisable + ranks + plants.differential_drive_robot",
        inputs=sh.robot_inputs(),
        robustness=sh.robot_robustness("assumptions_hold", "stabilisable with B of full column rank for that robot"),
        computed={"rank B": rank_b, "observability rank": obs, "cond(eigenvectors of A)": cond, "Newton-Euler residual": ne_err},
        headline=f"the robot satisfies the standing assumptions; eigenvalues of A = {', '.join(f'{v:.4g}' for v in np.sort(lam.real))}",
        explanation=(
            "The robot's A = diag(-a, [[0, 1], [0, -b]]) has distinct eigenvalues -a, 0, -b (a, b > 0), so it is "
            "diagonalisable; B acts on v and omega, (A, B) is stabilisable (the uncontrollable direction would "
            "have to be theta without omega, which B reaches through omega), C = I. Note the eigenvalue 0: the "
            "paper's 'without loss of generality nonzero' fails (claim paper-F-form; derivations.md, The example's robot). "
            "The '(33) solves (32)' part is a self-consistency test: the structure of (32) is reconstructed (the "
            "OCR is garbled), and the Newton-Euler equations it is compared with are typed from the same "
            "reconstruction, so it can catch a typo in the plant model, not a misreading of (32)."
        ),
        evidence=Evidence(numbers={"a, b, beta_v, beta_omega": _r([co.a, co.b, co.beta_v, co.beta_omega], 6),
                                   "assumptions across the plausible robots": [bool(r["assumptions_hold"]) for r in rb.rows]},
                          text="Property test: tests/test_plants.py::test_robot_matrices_solve_the_newton_euler_equations."),
    )


def claim_four_node_laplacian(ledger: Ledger, ctx: Context, sh: Any) -> None:
    """Fig. 1: the printed Laplacian of the 4-node complete digraph."""
    adj = np.ones((4, 4)) - np.eye(4)
    L = np.asarray(laplacian(adj), dtype=float)
    ledger.compare(
        "four-node-laplacian",
        L.tolist(),
        method=laplacian,
        tolerance=Tolerance(1e-12, "abs", "integer matrix; floating-point round-off only"),
        inputs={"adjacency 11' - I (Fig. 1, printed)": "verbatim"},
        evidence=Evidence(numbers={"L": L.tolist()}),
    )


def _step_robustness(sh: Any, column: str, reading: str) -> Robustness:
    return sh.robot_robustness(column, reading)


def claim_reduction_steps(ledger: Ledger, ctx: Context, sh: Any) -> None:
    """Eqs. (2)-(7) and the ADS form on the example: full network = reduced = decoupled = Psi_s, with losses."""
    pl = sh.robot.plant
    errs = {c: analysis.reduction_errors(pl.A, pl.B, sh.gain(c), sh.adjacency, sh.x0, T=sh.T, tau_range=sh.tau_range(c),
                                         eta=sh.eta, steps=300 if sh.quick else 600, seed=ctx.seed(f"reduction-{c}"))
            for c in ("A", "B")}
    keys = ("ML_minus_LbarM", "Lbar_entries", "full_vs_reduced", "reduced_vs_decoupled", "decoupled_vs_modes")
    worst = max(errs[c][k] for c in errs for k in keys)
    rtol = sweeps_mod.STEP_RTOL
    ledger.check(
        "reduction-steps",
        predicate=Predicate(f"every reduction step reproduces the next to round-off: {rtol:g} minus the largest "
                            "relative error", rtol - worst),
        method="reproductions/fan/analysis.reduction_errors (sim.networked: network, reduced, decoupled; closed_loop modes)",
        inputs=sh.robot_inputs(**{"initial states": "verbatim", "protocol (2), (3); z_i, Lbar (4-1)": "verbatim",
                                  "gain K (corrected theorems)": "reconstructed"}),
        robustness=_step_robustness(sh, "steps_reduction", "the same errors are within tolerance for that robot (own gains)"),
        computed={"largest relative error": worst},
        headline=f"the reduction (4)-(7) and the asynchronous form hold on the example to {worst:.1g} (with losses, both cases)",
        explanation=("M L = Lbar M, the entries l_ij - l_1j, the decoupling with lambda = 5 and the event maps of "
                     "the lost-event map and of Case B: the register model reproduce the full network step by step, "
                     "with losses (derivations.md, The reduction). Two items rest on this: the loss model (item "
                     "F3.1: a loss holds the previous input, a switch between S1 and S2) is what the event maps "
                     "implement, and they reproduce the network that holds its inputs; and 'consensus iff K "
                     "stabilises the N - 1 decoupled subsystems' (item F2.8) follows because z = (M (x) I) x and "
                     "the decoupling are invertible linear maps applied to the same event sequence, so z -> 0 "
                     "(consensus) iff every subsystem state -> 0 -- the trajectories agree to round-off, which is "
                     "what is computed. Not covered: item F3.16 (consensus of the network for its event sequence "
                     "is not the same notion as robust exponential stability of the ADS over every rate-admissible "
                     "sequence; the latter implies the former, the converse is not shown)."),
        evidence=Evidence(numbers={f"case {c}": _r(v, 3) for c, v in errs.items()}, text=(
            "Property tests that generalise these steps: tests/test_graphs.py::test_reduction_identity, "
            "tests/test_sim_networked.py::test_reduced_model_reproduces_the_full_network, "
            "::test_decoupled_subsystems_reproduce_the_reduced_model, tests/test_closed_loop.py.")),
    )


def claim_discretisation_steps(ledger: Ledger, ctx: Context, sh: Any) -> None:
    """Eqs. (8), (9), (12), (13) on the robot against numerical integration."""
    pl = sh.robot.plant
    e = analysis.discretisation_errors(pl.A, -sh.lam * pl.B, sh.T, seed=ctx.seed("discretisation"))
    slack = min(sweeps_mod.ODE_RTOL - e["sampled_vs_ode"], sweeps_mod.STEP_RTOL - e["B0_plus_B1_minus_BT"],
                -e["case_b_periods_without_exactly_one_arrival"], sweeps_mod.STEP_RTOL - e["case_b_vs_case_a_matrices"])
    ledger.check(
        "discretisation-steps",
        predicate=Predicate("the sampled models match solve_ivp (rel. 1e-8, its own accuracy), B0 + B1 = B_T and the "
                            "case-B matrices equal case A's (1e-9), one arrival per case-B period: the smallest margin", slack),
        method="reproductions/fan/analysis.discretisation_errors (sampled.discretize_delayed vs scipy solve_ivp)",
        inputs=sh.robot_inputs(),
        robustness=_step_robustness(sh, "steps_discretisation", "the same checks pass for that robot"),
        computed=_r(e, 3),
        headline=f"the sampled models (8), (9), (12), (13) are exact (vs solve_ivp: {e['sampled_vs_ode']:.1g} relative)",
        explanation="Exact zero-order-hold models with the delay inside the period (derivations.md, Sampled models).",
        evidence=Evidence(numbers=_r(e, 3), text=(
            "Property tests: tests/test_sampled.py (discretisation vs solve_ivp, B0 + B1 = B_T), "
            "tests/test_closed_loop.py::test_case_b_register_model_is_the_sampled_loop.")),
    )


def claim_uncertainty_bound(ledger: Ledger, ctx: Context, sh: Any) -> None:
    """Sec. 3 after (7): F'F <= I with admissible a_i, and the decomposition reproduces B0, B1."""
    prob = sh.problem("A")
    e = analysis.uncertainty_errors(prob.A, prob.B_lambda, prob.T, prob.frac_range)
    slack = min(1.0 + 1e-12 - e["max_F_norm"], sweeps_mod.STEP_RTOL - e["reconstruction_error"])
    ledger.check(
        "uncertainty-bound",
        predicate=Predicate("max ||F(tau)|| <= 1 and B0bar + D F E = B0(tau) to 1e-9 over 201 delays: the smaller margin", slack),
        method="reproductions/fan/analysis.uncertainty_errors (uncertainty.delay_uncertainty, form 'paper')",
        inputs=sh.robot_inputs(**{"decomposition and a_i condition (Sec. 3)": "structure"}),
        robustness=_step_robustness(sh, "steps_uncertainty", "the bound and the reconstruction hold for that robot"),
        computed=_r(e, 4),
        headline=f"with admissible a_i, ||F(tau)|| <= {e['max_F_norm']:.6g} and the decomposition is exact ({e['reconstruction_error']:.1g})",
        explanation=(
            "Holds on the nonzero eigenvalues of the robot's A with the paper's a_i rule; at the zero eigenvalue "
            "the printed form is undefined and its affine limit is used (claim paper-F-form; derivations.md, The "
            "delay decomposition)."),
        evidence=Evidence(numbers=_r(e, 4), text=(
            "Property tests: tests/test_uncertainty.py::test_paper_form_reconstructs_and_bounds_F, "
            "::test_paper_form_unstable_or_refuses_zero.")),
    )


def claim_augmented_loop_steps(ledger: Ledger, ctx: Context, sh: Any) -> None:
    """Lemmas 1-4, the Schur step and the coordinates of (10) on the certified loops of the example."""
    res = sh.synth_a
    prob = sh.problem("A")
    lem = analysis.lemma_checks(prob, res.K, res.P, (res.alpha_1, float(res.alpha_2)), res.gamma,
                                seed=ctx.seed("lemma-checks"), steps=500 if sh.quick else 2000)
    rb = sh.synth_b  # Theorem 2's proof: the same lemmas on the case-B loop (w = 0 step: F4.18)
    lem_b = analysis.lemma_checks(sh.problem("B"), rb.K, rb.P, (rb.alpha_1, float(rb.alpha_2)), rb.gamma,
                                  seed=ctx.seed("lemma-checks-B"), steps=500 if sh.quick else 2000)
    lem = {**{f"case A: {k}": v for k, v in lem.items()}, **{f"case B: {k}": v for k, v in lem_b.items()}}
    from consensus_verify.closed_loop import case_a_coordinate_map

    K = res.K
    gaps = []
    for t in prob.tau_grid(5):
        d = prob.discretization(float(t))
        mn, pp = case_a_modes(d, K), case_a_modes(d, K, coords="paper")
        Mmap = case_a_coordinate_map(K)
        gaps.append(max(float(np.max(np.abs(mn.psi1 @ Mmap - Mmap @ pp.psi1))),
                        float(np.max(np.abs(mn.psi2 @ Mmap - Mmap @ pp.psi2)))))
    coord_gap = max(gaps)
    slack = min(min(lem.values()), sweeps_mod.STEP_RTOL - coord_gap)
    ledger.check(
        "augmented-loop-steps",
        predicate=Predicate("Lemma 1 (Petersen), Lemma 2 (sequence bound, largest rate), Schur signs, Lemma 3 "
                            "(w = 0), Lemma 4 (alpha_s < 1/rho_s) and the coordinate map of (10) hold on the "
                            "certified case-A and case-B loops: the smallest margin", slack),
        method="reproductions/fan/analysis.lemma_checks + closed_loop.case_a_coordinate_map",
        inputs=sh.robot_inputs(**{"gain K, P (corrected Theorem 1)": "reconstructed",
                                  "Lemmas 1-4 (standard forms)": "structure"}),
        robustness=(rob := _step_robustness(sh, "steps_lemmas", "the lemma checks hold on that robot's certified loops")),
        computed=_r({**lem, "coordinate map gap": coord_gap}, 4),
        headline=(f"Lemmas 1-4 and the proof steps hold on the certified loops of both cases (smallest margin {slack:.2g}; "
                  f"holds at {rob.holding}/{rob.points} sampled robots)"),
        explanation=("The standard lemmas as the proofs use them, on the example's own loops (derivations.md, Lemmas "
                     "1-4). The w = 0 steps (items F4.13, F4.18: with w = 0 the inequalities give exponential "
                     "stability) are decided by lemma2_sequence -- V along simulated event sequences never exceeds "
                     "prod alpha_s^-2 V(0) -- not by lemma3_w0, which is a principal submatrix of (E.1) and negative "
                     "whenever lemma1_petersen is (it cannot fail on its own). Not covered here: Petersen's lemma "
                     "as an 'iff' (item F4.1: only the per-event inequality at the delays of a grid is checked), "
                     "'the largest alpha is the convergence rate' (item F4.3: claim lemma-2-rate; lemma2_rate "
                     "compares two rates of the same P and is >= 0 by construction) and Yu's 3x3 completion "
                     "lemma (item F4.5: none of these entries tests it). The smallest margins (Petersen, about "
                     "1e-6 in case A and 1e-8 in case B; the coordinate map at round-off) are small because a "
                     "certificate at the optimum sits on its boundary: they are not a measure of robustness."),
        evidence=Evidence(numbers=_r({**lem, "coordinate map gap": coord_gap}, 4), text=(
            "Property tests: tests/test_synthesis_sampled_hinf.py (Petersen form, Schur signs), tests/test_ads.py "
            "(Lemma 2 bound, best alphas), tests/test_closed_loop.py::test_paper_and_minimal_coordinates_agree_via_map.")),
    )


def _region_vs_gamma(sh: Any) -> dict[str, Any] | None:
    """Two certified case-A gains: per-event gamma at common rates and stationary region (Fan et al., Sec. 5 insets).

    The gains: the certified case-A gain and case A's gain solved at case B's certified triple
    (claim case-b-same-rates).  ``gamma_min`` of each by the fixed-gain LMI (R.1) at the triple's
    rates (both gains are feasible there); the region by the exact stationary second moment
    (sweeps.noise_point) at the reproduction's noise.  ``None`` if a gamma cannot be computed.
    """
    from consensus_verify.certificate import SynthesisError
    from consensus_verify.synthesis.sampled_hinf.refine import fixed_gain_point

    Kc = sh.same_triple.get("case_a_K")
    if Kc is None:
        return None
    _, a1, a2 = sh.same_triple["triple"]
    prob = sh.problem("A")
    out: dict[str, Any] = {"rates": (float(a1), float(a2))}
    for name, K in (("certified case-A gain", sh.gain("A")), ("case-A gain at case B's triple", np.asarray(Kc, dtype=float))):
        try:
            g = float(fixed_gain_point(prob, K, float(a1), float(a2), n_grid=21).gamma_min)
        except SynthesisError:
            return None
        r = sweeps_mod.noise_point({"q": sh.q, "disturbance": str(sh.inp["robot"]["disturbance"]), "K": K.tolist(),
                                    "horizon": float(sh.inp["noise"]["paper_horizon"]), "published": 2.3}, 0)
        out[name] = (g, np.asarray(r["disagreement_rms"], dtype=float))
    return out


def claim_region_attribution(ledger: Ledger, ctx: Context, sh: Any) -> None:
    """Figs. 6-9 insets: the delay uncertainty alone leaves no region; the region is not ordered by gamma."""
    ctx.progress("region attribution: noise-free runs, two certified gains' gamma and region")
    rows: dict[str, Any] = {}
    worst = 0.0
    for case in ("A", "B"):
        r0 = sh.sim(case, sh.eta, noisy=False)
        late = r0.t >= 0.75 * sh.horizon(case)
        rel = r0.spread[:, late, :].max(axis=(0, 1)) / r0.spread[0, 0]
        worst = max(worst, float(np.max(rel)))
        rows[f"case {case}, no noise (random delays and losses only): late disagreement / initial (v, theta, omega)"] = _r(rel, 3)
    rms = {f"q={r['q']:g}, G={r['disturbance']}": _r(r["disagreement_rms"], 3) for r in sh.noise_sweep.rows}
    rows["with noise: stationary rms disagreement (v, theta, omega), the same gain, across q (scales with sqrt(q))"] = rms
    rows["gamma of the designs: ADS (per-event), mean-square"] = _r([sh.synth_a.gamma, sh.synth_ms.gamma], 4)
    floor = 1e-9
    rg = _region_vs_gamma(sh)
    order_slack = float("inf")
    wit = None
    if rg is not None:
        (n1, (g1, r1)), (n2, (g2, r2)) = [(k, v) for k, v in rg.items() if k != "rates"]
        lo_name, lo, hi_name, hi = (n1, (g1, r1), n2, (g2, r2)) if g1 <= g2 else (n2, (g2, r2), n1, (g1, r1))
        rel_gap = (hi[1] - lo[1]) / lo[1]  # >= 0 in every coordinate if the smaller gamma has the smaller region
        j = int(np.argmin(rel_gap))
        order_slack = float(rel_gap[j])
        rows["two certified case-A gains at the same rates (alpha_1, alpha_2)"] = _r(list(rg["rates"]), 6)
        rows[f"{lo_name}: per-event gamma_min, stationary rms disagreement (v, theta, omega)"] = [_r(lo[0], 5), _r(lo[1], 4)]
        rows[f"{hi_name}: per-event gamma_min, stationary rms disagreement (v, theta, omega)"] = [_r(hi[0], 5), _r(hi[1], 4)]
        if order_slack < 0:
            coord = ("v", "theta", "omega")[j]
            wit = Witness(values={"smaller gamma": f"{lo_name}, gamma_min = {lo[0]:.4g}",
                                  "larger gamma": f"{hi_name}, gamma_min = {hi[0]:.4g}",
                                  "rates": _r(list(rg["rates"]), 6), "noise q": sh.q, "coordinate": coord},
                          relation=f"rms {coord}-disagreement of the smaller-gamma gain <= that of the larger-gamma gain",
                          lhs=float(lo[1][j]), rhs=float(hi[1][j]))
    if wit is None:  # fall back on the delay half: no region without noise
        wit = Witness(values={"noise": "none", "delays": "uniform on the case's range", "eta": sh.eta,
                              "horizon [s]": [sh.horizon("A"), sh.horizon("B")]},
                      relation="late disagreement / initial disagreement >= 1e-9 (a region)", lhs=worst, rhs=floor)
    ledger.check(
        "region-attribution",
        predicate=Predicate("the uncertainties cause the region and gamma determines it: the smaller of (a) the "
                            "largest noise-free late disagreement relative to the initial one minus 1e-9 (the delay "
                            "uncertainty alone leaves a region) and (b) for two certified gains, the relative amount by "
                            "which the larger-gamma gain's stationary region exceeds the smaller-gamma gain's (worst "
                            "coordinate; >= 0 if gamma orders the region)", min(worst - floor, order_slack)),
        method="simulate_network without noise + synthesis.sampled_hinf.refine.fixed_gain_point (gamma_min) + "
               "sweeps.noise_point (exact stationary second moment)",
        inputs=sh.robot_inputs(**{"gain K (the suite's certified gains)": "reconstructed",
                                  "noise intensity q": "guess"}),
        witness=wit,
        computed={"largest relative late disagreement without noise": worst,
                  "region excess of the larger-gamma gain (worst coordinate, relative)": order_slack},
        headline=(f"the region is not caused by the delay uncertainty (without noise the agents agree to {worst:.1g} "
                  "of the initial spread) and not ordered by gamma"
                  + (f": the gain with the smaller gamma ({wit.values['smaller gamma']}) has the larger "
                     f"{wit.values['coordinate']} region ({wit.lhs:.3g} vs {wit.rhs:.3g})" if order_slack < 0 else "")),
        explanation=(
            "Read with 'uncertainties' as the model's uncertainties (the random delay, written as F(tau), and the "
            "noise): the delay uncertainty alone leaves no region -- the loop is exponentially stable in mean "
            "square and the disagreement decays to round-off (rows). The region comes from the noise; its size "
            "scales with sqrt(q) and is fixed by the loop's second-moment dynamics, not by the H-infinity level: "
            "of two certified gains at the same rates, the one with the smaller per-event gamma has the larger "
            "stationary region in some coordinate (witness), so gamma does not even order the region. gamma "
            "bounds finite-energy inputs only (claims noise-l2, hinf-unweighted-bound; derivations.md, Noise: "
            "white noise is not in L2). The comparison does not depend on the guessed intensity q (both regions "
            "scale with sqrt(q)); only the reproduction's robot and its G reading are used (the sweeps do not "
            "compute gamma of two gains)."
        ),
        evidence=Evidence(numbers=rows, figures=["fig6-states", "fig8-states"]),
    )


def claim_case_b_delay_wording(ledger: Ledger, ctx: Context, sh: Any) -> None:
    """Fig. 9's text calls the case-B delay 'short' (a delay within one sampling period)."""
    lo, hi = sh.tau_range("B")
    ledger.check(
        "case-b-delay-wording",
        predicate=Predicate("the case-B delay is short (at most one sampling period): T minus its upper end", sh.T - hi),
        method="published.toml [inputs.network] (case B range against T)",
        inputs={"T, case-B delay range": "structure"},
        witness=Witness(values={"T [s]": sh.T, "case-B delays [s]": [lo, hi]},
                        relation="upper end of the case-B delays <= T", lhs=hi, rhs=sh.T),
        computed={"T": sh.T, "tau range B": [lo, hi]},
        headline="a slip: Fig. 9's text calls the long delay (0.01 s < tau < 0.02 s > T) 'short'",
        explanation=("A wording slip without consequence for the results (counted as a flaw of the text, not of the "
                     "method): the case-B delays reach up to two sampling periods (case B, m = 2; derivations.md, "
                     "Sampled models)."),
        evidence=Evidence(numbers={"T": sh.T, "case B": [lo, hi]}),
    )


#: The claims of this module, in the order reproduce.py computes them (after its own).
CHECK_CLAIMS = [
    claim_four_node_laplacian,
    claim_robot_assumptions,
    claim_reduction_steps,
    claim_discretisation_steps,
    claim_uncertainty_bound,
    claim_augmented_loop_steps,
    claim_psi2_stated_state,
    claim_case_b_stated_state,
    claim_directed_graphs,
    claim_common_events,
    claim_remark_4_converse,
    claim_corollary_ii,
    claim_corollary_i_stable_open_loop,
    claim_open_loop_critically_stable,
    claim_lemma_2_rate,
    claim_rate_depends_on_alphas,
    claim_hinf_unweighted_bound,
    claim_hinf_mean_square,
    claim_region_attribution,
    claim_case_b_delay_wording,
]
