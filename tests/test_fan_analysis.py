"""Tests of the Fan et al. reproduction's own paper logic (reproductions/fan/analysis.py).

The robot is built from the inputs of reproductions/fan/published.toml; published numbers are never
expected values here.  Each check is shown holding and failing just past its boundary.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from consensus_verify.ads import ms_spectral_radius
from consensus_verify.closed_loop import iterate_modes
from consensus_verify.runner import import_paper_module
from consensus_verify.synthesis.sampled_hinf import SampledConsensusProblem, synthesize

FAN = Path(__file__).resolve().parents[1] / "reproductions" / "fan"
analysis = import_paper_module(FAN, "analysis")
robot_mod = import_paper_module(FAN, "robot")
INPUTS = tomllib.loads((FAN / "published.toml").read_text(encoding="utf-8"))["inputs"]
ROBOT = robot_mod.robot_from_inputs(INPUTS["robot"]).plant
T = float(INPUTS["network"]["T"])
#: a stabilising case-A gain of the robot (mean-square radius < 1 at eta = 0.9; checked below)
K0 = np.array([[0.107, -0.109, -0.061], [0.107, 0.109, 0.061]])


def _problem(case: str = "A", eta: float = 0.9) -> SampledConsensusProblem:
    rng = tuple(INPUTS["network"][f"tau_range_{case}"])
    return SampledConsensusProblem.create(ROBOT.A, ROBOT.B, ROBOT.C, ROBOT.G, 5.0, T, rng, eta, case=case)


@pytest.fixture(scope="module")
def certified() -> object:
    """A certified case-A design (corrected Theorem 1) at a fixed rate pair."""
    return synthesize(_problem(), alphas=(1.01, math.exp(-6 * T)), n_grid=11)


@pytest.mark.paper("fan")
@pytest.mark.guards("Fan et al., eqs. (19)-(20)", claims=["hinf-unweighted-bound"])
def test_burst_energy_is_the_direct_pulse_response() -> None:
    """Fan et al., eq. (19): the energy ratio equals the pulse response of the event maps iterated directly."""
    prob = _problem()
    b = analysis.burst_energy(prob, K0, channel=1, pre=2, losses=30, total=400, tau_frac=0.004, alphas=(1.0, 1.0))
    md = prob.modes(K0, 0.004)
    events = [1, 1] + [2] * 30 + [1] * 368
    w = np.zeros((400, 2))
    w[0, 1] = 1.0
    traj = iterate_modes([md] * 400, events, np.zeros(md.dim), w)
    y = traj @ md.Ctil.T
    assert b.ratio == pytest.approx(float(np.sum(y**2)), rel=1e-12)
    assert b.share == pytest.approx(370 / 400)
    # with alpha_s = 1 the weights are all 1: weighted = unweighted
    assert b.weighted_ratio == pytest.approx(b.ratio, rel=1e-12)


def test_burst_energy_refuses_a_sequence_that_does_not_fit() -> None:
    """A burst longer than the horizon is a ValueError naming the problem."""
    with pytest.raises(ValueError, match="do not fit"):
        analysis.burst_energy(_problem(), K0, channel=0, pre=5, losses=10, total=14, tau_frac=0.0, alphas=(1.0, 1.0))
    analysis.burst_energy(_problem(), K0, channel=0, pre=5, losses=10, total=15, tau_frac=0.0, alphas=(1.0, 1.0))


@pytest.mark.paper("fan")
@pytest.mark.guards("Fan et al., eqs. (19)-(20)", claims=["hinf-unweighted-bound"])
@pytest.mark.exhibits_flaw("hinf-unweighted-bound")
def test_weighted_bound_holds_and_unweighted_fails_past_a_burst(certified: object) -> None:
    """The per-event inequalities imply the weighted bound; the unweighted one fails once the burst is long."""
    res = certified
    prob = _problem()
    g2 = res.gamma**2  # type: ignore[attr-defined]
    a = (res.alpha_1, res.alpha_2)  # type: ignore[attr-defined]
    ratios = []
    for losses in (0, 50, 2000):
        b = analysis.burst_energy(prob, res.K, channel=1, pre=3, losses=losses, total=30000,  # type: ignore[attr-defined]
                                  tau_frac=prob.frac_range[1], alphas=a)
        assert b.weighted_ratio <= g2  # what the proof does give, on every sequence
        ratios.append(b.ratio)
    assert ratios[0] <= g2 and ratios[1] <= g2  # short bursts: within gamma^2
    assert ratios[2] > g2  # a long one breaks the unweighted bound
    assert ratios[0] < ratios[1] < ratios[2]


@pytest.mark.paper("fan")
@pytest.mark.guards("Fan et al., eq. (6)", claims=["directed-graphs"])
def test_complex_subsystem_reduces_to_the_real_one() -> None:
    """Fan et al., eq. (6) with a real lambda: the real form of the complex subsystem has the same MS radius."""
    prob = _problem()
    lo, hi = prob.frac_range
    taus = lo + (np.arange(8) + 0.5) * (hi - lo) / 8
    modes = [prob.modes(K0, float(t)) for t in taus]
    real = ms_spectral_radius([m.psi1 for m in modes], modes[0].psi2, 0.9)
    cplx = analysis.subsystem_ms_radius(ROBOT.A, ROBOT.B, 5.0 + 0j, T, prob.frac_range, K0, 0.9)
    assert cplx == pytest.approx(real, rel=1e-10)
    assert real < 1.0  # K0 stabilises the robot in mean square
    psi1, _ = analysis.complex_subsystem_modes(ROBOT.A, ROBOT.B, 5.0 + 0j, T, 0.003, K0)
    assert np.allclose(psi1[:5, :5], prob.modes(K0, 0.003).psi1, atol=1e-14)
    assert np.allclose(psi1[:5, 5:], 0.0)


@pytest.mark.paper("fan")
@pytest.mark.guards("Fan et al., eqs. (4)-(7)", claims=["reduction-steps"])
def test_reduction_errors_are_round_off_and_detect_a_wrong_laplacian() -> None:
    """Fan et al., eqs. (4)-(7): full network = reduced = decoupled = Psi_s; a wrong Lbar entry is caught."""
    adj = np.asarray(INPUTS["graph"]["adjacency"], dtype=float)
    x0 = np.column_stack([INPUTS["initial"][k] for k in ("v", "theta", "omega")]).astype(float)
    for case in ("A", "B"):
        e = analysis.reduction_errors(ROBOT.A, ROBOT.B, K0, adj, x0, T=T, tau_range=tuple(INPUTS["network"][f"tau_range_{case}"]),
                                      eta=0.8, steps=150, seed=3)
        assert max(e[k] for k in ("ML_minus_LbarM", "Lbar_entries", "full_vs_reduced", "reduced_vs_decoupled",
                                  "decoupled_vs_modes")) <= 1e-12
        assert e["losses_in_the_sequence"] > 0  # the check includes lost packets
    with pytest.raises(ValueError, match="real diagonalisable"):
        ring = np.roll(np.eye(5), -1, axis=1).T
        analysis.reduction_errors(ROBOT.A, ROBOT.B, K0, ring, x0, T=T, tau_range=(0.0, T), eta=0.8, steps=10, seed=3)


@pytest.mark.paper("fan")
@pytest.mark.guards("Fan et al., eqs. (8), (9), (12), (13)", claims=["discretisation-steps"])
def test_discretisation_errors_small_and_a_shifted_delay_is_caught() -> None:
    """Fan et al., eqs. (8), (9), (12), (13) match solve_ivp; a 10 % wrong delay in the model would not."""
    e = analysis.discretisation_errors(ROBOT.A, -5.0 * ROBOT.B, T, seed=4)
    assert e["sampled_vs_ode"] <= 1e-8
    assert e["B0_plus_B1_minus_BT"] <= 1e-12 and e["case_b_vs_case_a_matrices"] <= 1e-12
    assert e["case_b_periods_without_exactly_one_arrival"] == 0
    from consensus_verify.sampled import discretize_delayed

    d_true, d_off = discretize_delayed(ROBOT.A, -5.0 * ROBOT.B, T, 0.005), discretize_delayed(ROBOT.A, -5.0 * ROBOT.B, T, 0.0055)
    assert float(np.abs(d_true.B0 - d_off.B0).max()) > 1e-3  # far above the tolerance 1e-8


@pytest.mark.paper("fan")
@pytest.mark.guards("Fan et al., Sec. 3 after eq. (7)", claims=["uncertainty-bound"])
def test_uncertainty_bound_holds_at_the_admissible_a_i() -> None:
    """Sec. 3 after (7): ||F(tau)|| <= 1 and the decomposition reproduces B0(tau) on the robot."""
    prob = _problem()
    e = analysis.uncertainty_errors(prob.A, prob.B_lambda, T, prob.frac_range)
    assert e["max_F_norm"] <= 1 + 1e-12
    assert e["reconstruction_error"] <= 1e-12


@pytest.mark.paper("fan")
@pytest.mark.guards("Fan et al., Lemmas 1-4", claims=["augmented-loop-steps"])
def test_lemma_checks_hold_on_a_certified_loop_and_fail_past_the_rate(certified: object) -> None:
    """Lemmas 1-4 on a certified loop; claiming a larger alpha_1 than certified breaks Lemma 2's sequence bound."""
    res = certified
    prob = _problem()
    a = (res.alpha_1, res.alpha_2)  # type: ignore[attr-defined]
    ok = analysis.lemma_checks(prob, res.K, res.P, a, res.gamma, seed=5, n_grid=5, steps=300)  # type: ignore[attr-defined]
    assert min(ok.values()) >= 0
    bad = analysis.lemma_checks(prob, res.K, res.P, (1.2, a[1]), res.gamma, seed=5, n_grid=5, steps=300)  # type: ignore[attr-defined]
    assert bad["lemma2_sequence"] < 0 and bad["lemma1_petersen"] < 0


def test_mean_trajectory_readings_and_bad_names() -> None:
    """The expected-trajectory times under both readings of h0 and of the delay distribution; bad names refused."""
    prob = _problem()
    x0 = np.column_stack([INPUTS["initial"][k] for k in ("v", "theta", "omega")]).astype(float)
    base = analysis.mean_trajectory_settling(prob, K0, 0.9, x0, 20.0)
    for h0 in ("zero", "initial"):
        for delays in ("uniform", "ends"):
            t = analysis.mean_trajectory_settling(prob, K0, 0.9, x0, 20.0, h0=h0, delays=delays)
            assert np.all(np.isfinite(t)) and np.all(t > 0)
    assert np.array_equal(base, analysis.mean_trajectory_settling(prob, K0, 0.9, x0, 20.0, h0="zero", delays="uniform"))
    # the averaged map with a one-level 'range' reduces to that delay's maps
    M = analysis.averaged_mode(prob, K0, 0.9, delays="ends")
    lo, hi = prob.frac_range
    ref = 0.9 * 0.5 * (prob.modes(K0, lo).psi1 + prob.modes(K0, hi).psi1) + 0.1 * prob.modes(K0, lo).psi2
    assert np.allclose(M, ref, atol=1e-14)
    with pytest.raises(ValueError, match="h0 must be"):
        analysis.mean_trajectory_settling(prob, K0, 0.9, x0, 1.0, h0="held")
    with pytest.raises(ValueError, match="delays must be"):
        analysis.averaged_mode(prob, K0, 0.9, delays="gamma")


@pytest.mark.paper("fan")
@pytest.mark.guards("Fan et al., Theorem 1 proof (V = z'Pz + z(k-1)'Qz(k-1))", claims=["theorem-1"])
def test_diag_pq_margin_decides_feasibility_at_its_boundary() -> None:
    """Fan et al., Theorem 1: the diag(P, Q) test is feasible exactly when every alpha_s < 1/rho_s (scaled identities)."""
    psi1 = [0.5 * np.eye(2)]  # Psi' V Psi - alpha^-2 V = (rho^2 - alpha^-2) V: feasible iff alpha < 1/rho
    psi2 = 0.8 * np.eye(2)
    assert analysis.diag_pq_margin(psi1, psi2, 1, 1.99, 1.24) > 0
    assert analysis.diag_pq_margin(psi1, psi2, 1, 2.01, 1.24) < 0  # just past alpha_1 = 1/0.5
    assert analysis.diag_pq_margin(psi1, psi2, 1, 1.99, 1.26) < 0  # just past alpha_2 = 1/0.8
    with pytest.raises(ValueError, match="paper's coordinates"):
        analysis.diag_pq_margin(psi1, np.eye(3), 1, 1.5, 1.1)


@pytest.mark.paper("fan")
@pytest.mark.guards("Fan et al., eq. (16)", claims=["theorem-1"])
def test_diag_pq_cover_pairs_lie_below_every_pair_with_eq16() -> None:
    """Fan et al., eq. (16): each tested pair is at or below rate 1, and the pairs span [a_0, 1] in alpha_2."""
    psi1 = [0.95 * np.eye(2)]
    psi2 = 0.8 * np.eye(2)
    cov = analysis.diag_pq_cover(psi1, psi2, 1, 0.9, 4)
    eta = 0.9
    rates = [a1**eta * a2 ** (1 - eta) for a1, a2 in cov["pairs"]]
    assert all(r <= 1 + 1e-12 for r in rates)
    assert cov["pairs"][0][1] == pytest.approx(0.95**9)
    assert cov["pairs"][-1][0] == pytest.approx(1.0)
    # this family is feasible at every covering pair (alpha_s below 1/rho_s): the test would say so
    assert cov["largest"] > 0


def _scalar_modes(a: float, k: float) -> tuple[np.ndarray, np.ndarray]:
    prob = SampledConsensusProblem.create(np.array([[a]]), np.array([[1.0]]), np.eye(1), np.eye(1), 1.0, T,
                                          tuple(INPUTS["network"]["tau_range_A"]), 0.9, case="A", form="generic")
    mds = [prob.modes(np.array([[k]]), float(t)) for t in prob.tau_grid(11)]
    return np.array([m.psi1 for m in mds]), mds[0].psi2


@pytest.mark.paper("fan")
@pytest.mark.guards("Fan et al., Corollary (i)", claims=["corollary-i-stable-open-loop"])
@pytest.mark.exhibits_flaw("corollary-i-stable-open-loop")
def test_stable_agent_with_power_bounded_hold_map_is_ms_unstable_below_p1() -> None:
    """Fan et al., Corollary (i): Psi_2 power-bounded, rho(Psi_1) < 1, yet MS-unstable for some p < 1 (loop DC gain > 1)."""
    from consensus_verify.ads import ms_loss_threshold

    fam, psi2 = _scalar_modes(-1.0, 10.0)
    alg, geo = analysis.jordan_block_at_one(psi2)
    assert alg == geo == 1
    assert max(analysis.psi2_growth(psi2).values()) < 2.0
    assert max(float(np.max(np.abs(np.linalg.eigvals(m)))) for m in fam) < 1
    assert ms_loss_threshold(fam, psi2).p_star < 0.95
    # with loop DC gain below 1 a long burst no longer amplifies the input: stable up to p -> 1
    fam_s, psi2_s = _scalar_modes(-1.0, 0.5)
    assert ms_loss_threshold(fam_s, psi2_s).p_star > 0.999


@pytest.mark.paper("fan")
@pytest.mark.guards("Fan et al., Corollary (ii)", claims=["corollary-ii"])
@pytest.mark.exhibits_flaw("corollary-ii")
def test_unstable_agent_is_ms_unstable_below_the_corollary_ii_bound() -> None:
    """Fan et al., Corollary (ii): with a fast gain the loop is MS-unstable well below ln rho_1/(ln rho_1 - ln rho_2)."""
    from consensus_verify.ads import corollary_loss_bound, ms_loss_threshold

    fam, psi2 = _scalar_modes(1.0, 80.0)
    cb = corollary_loss_bound(fam, psi2)
    assert cb.case == "ii" and cb.rho_1 < 1 < cb.rho_2
    assert ms_loss_threshold(fam, psi2).p_star < 0.5 * cb.paper_p_max
    # a slow gain on the same agent: the bound is then conservative (stable up to past it)
    fam_s, psi2_s = _scalar_modes(1.0, 5.0)
    cb_s = corollary_loss_bound(fam_s, psi2_s)
    assert cb_s.case == "ii"
    assert ms_loss_threshold(fam_s, psi2_s).p_star > cb_s.paper_p_max
