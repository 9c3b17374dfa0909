"""Tests of consensus_verify.synthesis.sampled_hinf (Fan et al., Theorems 1/2 as reconstructed).

* the matrix-inequality equivalences behind the LMIs (Schur complement,
  congruence, dilation, Petersen's lemma) on random data, by eigenvalues;
* the paper's structure: the Gap-2 obstruction for random ``P = Q`` and the
  (17R)/(18R) solve on the robot-like example;
* the sound synthesis: certificates re-checked without the solver, a perturbed
  gain failing them, re-solve = rebuild, bad input.

The robot-like plant below is example data (``reproductions/fan/derivations.md``, The example's robot:
placeholder parameters), not library content.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from numpy.typing import ArrayLike

from consensus_verify.certificate import InfeasibleError, SynthesisError
from consensus_verify.closed_loop import case_a_modes
from consensus_verify.synthesis.sampled_hinf import (
    SampledConsensusProblem,
    SampledHinfSynthesis,
    certify,
    check_stabilisable,
    dilated_inequality,
    max_certifiable_alpha1,
    ms_pform_inequality,
    paper_structure_obstruction,
    paper_theorem_lmi,
    petersen_pform,
    pform_inequality,
    synthesize,
    synthesize_case_a,
    synthesize_case_b,
    xform_inequality,
)
from consensus_verify.testing.strategies import plants

# ---------------------------------------------------------------------------------------------
# the robot-like example (placeholders of the notes, section G)
# ---------------------------------------------------------------------------------------------

_a, _b, _bv, _bw = 1.6, 16 / 15, 1.667, 4.444
ROBOT_A = np.array([[-_a, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -_b]])
ROBOT_B = np.array([[_bv, _bv], [0.0, 0.0], [-_bw, _bw]])
ROBOT_C = np.eye(3)
ROBOT_G = np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
ROBOT_T, ROBOT_LAM, ROBOT_ETA = 0.01, 5.0, 0.9


def _robot(case: str) -> SampledConsensusProblem:
    rng = (0.0, ROBOT_T) if case == "A" else (ROBOT_T, 2 * ROBOT_T)
    return SampledConsensusProblem.create(
        ROBOT_A,
        ROBOT_B,
        ROBOT_C,
        ROBOT_G,
        ROBOT_LAM,
        ROBOT_T,
        rng,
        ROBOT_ETA,
        case=case,  # type: ignore[arg-type]
    )


@pytest.fixture(scope="module")
def robot_a() -> tuple[SampledHinfSynthesis, object]:
    bld = SampledHinfSynthesis(_robot("A"))
    return bld, bld.solve(1.012, 0.97)


# ---------------------------------------------------------------------------------------------
# random data for the equivalences
# ---------------------------------------------------------------------------------------------


def _spd(rng: np.random.Generator, n: int, cond: float = 10.0) -> np.ndarray:
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    return Q @ np.diag(np.geomspace(1.0, cond, n)) @ Q.T


def _data(seed: int) -> tuple:
    rng = np.random.default_rng(seed)
    N = int(rng.integers(1, 5))
    q, r = int(rng.integers(1, 3)), int(rng.integers(1, 3))
    Q, _ = np.linalg.qr(rng.standard_normal((N, N)))
    psi = rng.uniform(0.5, 1.2) * Q @ np.diag(rng.uniform(0.7, 1.0, N))
    Gt = 0.3 * rng.standard_normal((N, q))
    Ct = 0.3 * rng.standard_normal((r, N))
    P = _spd(rng, N)
    a = float(rng.uniform(0.5, 2.5))
    gamma = float(rng.uniform(0.5, 5.0))
    s = float(rng.uniform(0.1, 1.0))
    return rng, psi, Gt, Ct, P, a, gamma, s


def _lmax(M: np.ndarray) -> float:
    return float(np.linalg.eigvalsh(M)[-1])


def _lmin(M: np.ndarray) -> float:
    return float(np.linalg.eigvalsh(M)[0])


# Sign comparisons skip examples within 1e-9 of singular: there round-off (~1e-15 of
# entries of size ~10) could flip a sign that the equivalence does not constrain.
SING = 1e-9


@pytest.mark.properties
@pytest.mark.paper("fan")
@given(seed=st.integers(0, 2**32 - 1))
def test_pform_and_xform_agree_in_sign(seed: int) -> None:
    """Schur complement + congruence: (E.1) < 0 iff its X-form (E.2) < 0, X = P^-1 (the (17)/(18) pattern)."""
    _, psi, Gt, Ct, P, a, gamma, s = _data(seed)
    lp = _lmax(pform_inequality(psi, Gt, Ct, P, a, gamma, s))
    lx = _lmax(xform_inequality(psi, Gt, Ct, np.linalg.inv(P), a, gamma, s))
    assume(abs(lp) > SING and abs(lx) > SING)
    assert (lp < 0) == (lx < 0)


def test_pform_and_xform_both_outcomes_occur() -> None:
    """The random data of the sign test produce both signs (so the sign test is not vacuous)."""
    signs = {_lmax(pform_inequality(*_data(seed)[1:])) < 0 for seed in range(60)}
    assert signs == {True, False}


@pytest.mark.properties
@pytest.mark.paper("fan")
@given(seed=st.integers(0, 2**32 - 1), spread=st.floats(0.0, 0.5))
def test_dilated_form_implies_pform(seed: int, spread: float) -> None:
    """Dilation (reproductions/fan/derivations.md, The corrected Theorem 1): [[a(G+G^T-X), ...]] > 0 implies (E.1) < 0 with P = X^-1, for any G."""
    rng, psi, Gt, Ct, P, a, gamma, s = _data(seed)
    psi, a, gamma = (
        0.7 * psi / max(1.0, float(np.abs(np.linalg.eigvals(psi)).max())),
        1.5 + a,
        3.0 + gamma,
    )
    X = np.linalg.inv(P)
    Gs = X + spread * rng.standard_normal(X.shape) * float(np.linalg.norm(X, 2))
    dil = dilated_inequality(psi, Gt, Ct, X, Gs, a, gamma, s)
    assume(_lmin(dil) > SING)
    assert _lmax(pform_inequality(psi, Gt, Ct, P, a, gamma, s)) < 0


@pytest.mark.properties
@pytest.mark.paper("fan")
@given(seed=st.integers(0, 2**32 - 1))
def test_dilated_form_with_g_equal_x_is_the_xform(seed: int) -> None:
    """With G = X the dilated LMI is congruent to -(E.2): same eigenvalues (classical change of variables)."""
    _, psi, Gt, Ct, P, a, gamma, s = _data(seed)
    X = np.linalg.inv(P)
    e1 = np.linalg.eigvalsh(dilated_inequality(psi, Gt, Ct, X, X, a, gamma, s))
    e2 = np.linalg.eigvalsh(-xform_inequality(psi, Gt, Ct, X, a, gamma, s))
    assert np.allclose(e1, e2, atol=1e-12 * max(1.0, float(np.abs(e1).max())))


def _unit_ball_F(rng: np.random.Generator, q: int, r: int) -> np.ndarray:
    U, _ = np.linalg.qr(rng.standard_normal((q, q)))
    V, _ = np.linalg.qr(rng.standard_normal((r, r)))
    S = np.zeros((q, r))
    k = min(q, r)
    S[:k, :k] = np.diag(rng.uniform(-1.0, 1.0, k))
    return U @ S @ V.T


def _schur_pform(
    psi: np.ndarray, Gt: np.ndarray, Ct: np.ndarray, P: np.ndarray, a: float, gamma: float, s: float
) -> np.ndarray:
    """The Schur form of (E.1) that Petersen's lemma robustifies (assembled here, not in the library)."""
    N, q = psi.shape[0], Gt.shape[1]
    top = np.zeros((N + q, N + q))
    top[:N, :N] = -(a * P - s * Ct.T @ Ct)
    top[N:, N:] = -s * gamma**2 * np.eye(q)
    PB = P @ np.hstack([psi, Gt])
    M = np.block([[top, PB.T], [PB, -P]])
    return (M + M.T) / 2


@pytest.mark.properties
@pytest.mark.paper("fan")
@given(seed=st.integers(0, 2**32 - 1), delta=st.sampled_from([0.02, 0.1, 0.3, 1.0]))
def test_petersen_form_implies_inequality_for_every_F(seed: int, delta: float) -> None:
    """Lemma 1 (Petersen): lambda_max of the eps-form bounds lambda_max of the Schur form at every F^T F <= I.

    Checked as numbers for every eps of a grid (not only the sign at the best eps), at random F
    in the unit ball and at its vertices: ``U F V + (U F V)^T <= eps U U^T + V^T V / eps``.  The
    uncertainty scale reaches delta = 1, where the robust term dominates, so a weakened bound
    (a dropped term, eps in the wrong place) exceeds the true value somewhere."""
    rng = np.random.default_rng(seed)
    N, q, r = int(rng.integers(1, 4)), int(rng.integers(1, 3)), int(rng.integers(1, 3))
    Q, _ = np.linalg.qr(rng.standard_normal((N, N)))
    psi = 0.6 * Q
    Gt, Ct = 0.2 * rng.standard_normal((N, 1)), 0.2 * rng.standard_normal((1, N))
    P = _spd(rng, N, 3.0)
    a, gamma, s = 1.2, 3.0, 0.5
    Db, Eb = delta * rng.standard_normal((N, q)), delta * rng.standard_normal((r, N))
    eps_grid = np.geomspace(1e-3, 1e3, 25)
    bounds = np.array(
        [_lmax(petersen_pform(psi, Db, Eb, Gt, Ct, P, a, gamma, s, e)) for e in eps_grid]
    )
    Fs = [_unit_ball_F(rng, q, r) for _ in range(10)]
    if q == r:
        Fs += [
            np.diag(signs) for signs in np.array(np.meshgrid(*[[-1.0, 1.0]] * q)).reshape(q, -1).T
        ]
    scale = 1.0 + float(np.abs(bounds).max())
    for F in Fs:
        true = _lmax(_schur_pform(psi + Db @ F @ Eb, Gt, Ct, P, a, gamma, s))
        assert true <= bounds.min() + 1e-12 * scale
        if bounds.min() < -SING:  # and so (E.1) itself holds at this F
            assert _lmax(pform_inequality(psi + Db @ F @ Eb, Gt, Ct, P, a, gamma, s)) < 0


@pytest.mark.properties
@given(seed=st.integers(0, 2**32 - 1), eta=st.floats(0.05, 0.95))
def test_ms_inequality_is_the_weighted_sum(seed: int, eta: float) -> None:
    """The mean-square inequality is eta Phi_1 + (1 - eta) Phi_2 with a common a (reproductions/fan/derivations.md, A gamma of the right kind)."""
    rng, psi, Gt, Ct, P, a, gamma, s = _data(seed)
    psi2 = psi + 0.1 * rng.standard_normal(psi.shape)
    lhs = ms_pform_inequality(psi, psi2, eta, Gt, Ct, P, a, gamma, s)
    rhs = eta * pform_inequality(psi, Gt, Ct, P, a, gamma, s) + (1 - eta) * pform_inequality(
        psi2, Gt, Ct, P, a, gamma, s
    )
    assert np.allclose(lhs, rhs, atol=1e-12 * max(1.0, float(np.abs(lhs).max())))


# ---------------------------------------------------------------------------------------------
# the paper's structure
# ---------------------------------------------------------------------------------------------


@pytest.mark.properties
@pytest.mark.paper("fan")
@settings(max_examples=max(5, settings().max_examples // 2))
@given(
    plant=plants(min_states=1, max_states=3, max_inputs=2),
    seed=st.integers(0, 2**32 - 1),
    lam=st.sampled_from([1.0, 3.0, 5.0]),
)
def test_paper_structure_obstruction_holds_for_random_P(
    plant: object, seed: int, lam: float
) -> None:
    """Gap 2: with P = Q, S1 forces alpha_1 <= 1 and S2 alpha_2 <= 1, so eq. (16) fails, for any P and K."""
    A, B, C = plant  # type: ignore[misc]
    n, p = B.shape
    rng = np.random.default_rng(seed)
    T = 0.1
    try:  # any decomposition will do (the obstruction does not use it); real_jordan is cheap
        prob = SampledConsensusProblem.create(
            A, B, np.eye(n), np.eye(n), lam, T, (0.0, T), 0.9, form="real_jordan"
        )
    except ValueError:  # defective A
        prob = SampledConsensusProblem.create(
            A, B, np.eye(n), np.eye(n), lam, T, (0.0, T), 0.9, form="generic"
        )
    P = _spd(rng, n, 100.0)
    K = rng.standard_normal((p, n))
    ob = paper_structure_obstruction(P, K, prob)
    assert ob.holds and ob.rate_bound <= 1.0
    assert ob.ratio_1 >= 1.0 and ob.min_ratio_1 >= 1.0 and ob.ratio_2 >= 1.0
    assert max(ob.best_alphas) <= 1.0 + 1e-12
    # independent re-evaluation of the witnesses with the paper-coordinate maps
    Pt = np.block([[P, np.zeros((n, n))], [np.zeros((n, n)), P]])
    md = case_a_modes(prob.discretization(0.5 * T), K, coords="paper")
    for _ in range(5):  # V(Psi1 [z; 0]) >= V([z; 0]) for EVERY z, not only the witness
        w = np.concatenate([rng.standard_normal(n), np.zeros(n)])
        assert (md.psi1 @ w) @ Pt @ (md.psi1 @ w) >= w @ Pt @ w * (1 - 1e-12)
    w2 = ob.witness_2
    assert (md.psi2 @ w2) @ Pt @ (md.psi2 @ w2) == pytest.approx(
        ob.ratio_2 * (w2 @ Pt @ w2), rel=1e-9
    )
    if p < n:  # z_bar in null(K) is a fixed point of Psi_2: ratio 1 for every Lyapunov matrix
        assert ob.witness_2_null is not None and ob.ratio_2_null == pytest.approx(1.0, abs=1e-9)
        assert np.allclose(md.psi2 @ ob.witness_2_null, ob.witness_2_null, atol=1e-12)


@pytest.mark.paper("fan")
def test_paper_theorem_structure_infeasible_when_eq16_holds() -> None:
    """(17R)/(18R) (one block X for z and zbar) have no strictly feasible point at a rate pair satisfying (16)."""
    res = paper_theorem_lmi(_robot("A"), 1.01, 0.98)
    assert res.rate > 1.0
    assert not res.feasible and res.status != "optimal"
    # maximum margin of -(17R), -(18R) (always-feasible solve): no positive margin exists;
    # the supremum 0 is approached as X -> 0, the solver stops within its 1e-8 tolerances
    assert res.max_margin <= 1e-7


@pytest.mark.paper("fan")
def test_paper_theorem_structure_feasible_only_below_rate_one() -> None:
    """(17R)/(18R) are solvable for alpha_1, alpha_2 < 1 -- but then (16) fails: no certificate of stability."""
    res = paper_theorem_lmi(_robot("A"), 0.6, 0.9)
    assert res.status == "optimal" and res.certificate is not None
    matrix_ok = all(c.passed for c in res.certificate.checks)
    assert matrix_ok  # the point solves the per-event inequalities ...
    assert not res.feasible  # ... but alpha_1^eta alpha_2^(1-eta) = res.rate < 1
    assert res.rate < 1.0
    assert res.certificate.failures() == [
        f for f in res.certificate.failures() if "alpha_1^eta" in f
    ]


# ---------------------------------------------------------------------------------------------
# the sound synthesis
# ---------------------------------------------------------------------------------------------


@pytest.mark.paper("fan")
def test_robot_case_a_gain_is_certified(robot_a: tuple) -> None:
    """Case A (T1R): the returned gain passes the solver-free certificate on 101 delays + Petersen."""
    bld, sol = robot_a
    cert = bld.certify(sol)
    assert cert.valid, cert.failures()
    names = [c.name for c in cert.checks]
    assert sum("S1 dissipation" in nm for nm in names) == 101
    assert any("Petersen" in nm for nm in names) and any(
        nm == "S2 dissipation (E.1)" for nm in names
    )
    assert sol.gamma >= sol.gamma_min > 0 and sol.alpha_1**0.9 * sol.alpha_2**0.1 > 1


@pytest.mark.paper("fan")
def test_perturbed_robot_gain_fails_the_certificate(robot_a: tuple) -> None:
    """The certificate can fail: the same (P, gamma, alphas) with a gain perturbed beyond the margin."""
    bld, sol = robot_a
    rng = np.random.default_rng(7)
    dK = rng.standard_normal(sol.K.shape)
    bad = certify(
        bld.problem,
        sol.K + 0.5 * np.linalg.norm(sol.K) * dK / np.linalg.norm(dK),
        sol.P,
        sol.gamma,
        sol.alpha_1,
        sol.alpha_2,
        n_grid=11,
    )
    assert not bad.valid and bad.failures()
    tiny = certify(bld.problem, sol.K, sol.P, sol.gamma, sol.alpha_1, sol.alpha_2, n_grid=11)
    assert tiny.valid  # the unperturbed gain on the coarse grid: the failure is the perturbation's


@pytest.mark.paper("fan")
def test_robot_gain_is_mean_square_stable(robot_a: tuple) -> None:
    """Exact mean-square test of the certified gain: rho(eta E[Psi1 (x) Psi1] + (1-eta) Psi2 (x) Psi2) < 1."""
    from consensus_verify.ads import ms_spectral_radius

    bld, sol = robot_a
    prob = bld.problem
    mds = [prob.modes(sol.K, t) for t in prob.tau_grid(11)]
    assert ms_spectral_radius([m.psi1 for m in mds], mds[0].psi2, prob.eta) < 1.0


@pytest.mark.paper("fan")
def test_robot_case_b_gain_is_certified() -> None:
    """Case B (T2R, m = 2, K in both events): a certified gain for T < tau < 2T."""
    prob = _robot("B")
    res = synthesize(prob, alphas=(1.008, 0.95), n_grid=51)
    assert res.certificate.valid, res.certificate.failures()
    assert res.m == 2 and res.P.shape == (7, 7)


def test_resolve_equals_rebuild(robot_a: tuple) -> None:
    """Re-solving the parameterised problem gives what a freshly built one gives (DPP parameters)."""
    bld, sol = robot_a
    bld.solve(1.005, 0.99)  # move the parameters away and back
    again = bld.solve(1.012, 0.97)
    fresh = SampledHinfSynthesis(bld.problem).solve(1.012, 0.97)
    # both are Clarabel optima of the same problem data (tolerance 1e-8): gamma agrees to 1e-5
    assert again.gamma_min == pytest.approx(fresh.gamma_min, rel=1e-5)
    assert again.gamma_min == pytest.approx(sol.gamma_min, rel=1e-5)


def test_mean_square_mode_is_certified() -> None:
    """mode='MS': one LMI with both events weighted sqrt(eta), sqrt(1-eta); certified mean-square rate."""
    bld = SampledHinfSynthesis(_robot("A"), mode="MS")
    sol = bld.solve(1.005)
    cert = bld.certify(sol, n_grid=21)
    assert cert.valid, cert.failures()
    assert sol.alpha_2 is None


@pytest.mark.properties
@pytest.mark.paper("fan")
@settings(max_examples=max(3, settings().max_examples // 10))
@given(
    # one or two states, one input, real eigenvalues, controllable: stable or critically stable
    plant=st.one_of(
        *(
            plants(
                min_states=1,
                max_states=2,
                max_inputs=1,
                stability=stability,
                eigenvalues="real",
                controllable=True,
            )
            for stability in ("stable", "critical")
        )
    ),
    seed=st.integers(0, 2**32 - 1),
)
def test_random_plant_gain_certified_and_perturbation_fails(plant: object, seed: int) -> None:
    """Synthesis regression: where the sound LMI is feasible, the gain is certified; a perturbed one is not."""
    A, B, _ = plant  # type: ignore[misc]
    n = A.shape[0]
    T = 0.1
    try:
        prob = SampledConsensusProblem.create(
            A, B, np.eye(n), np.eye(n)[:, :1], 1.0, T, (0.0, T), 0.9
        )
        bld = SampledHinfSynthesis(prob, mode="MS")
    except ValueError:  # e.g. a nearly defective A refused by the centred decomposition
        assume(False)
        raise
    a_max = max_certifiable_alpha1(bld, rtol=1e-2)
    assume(np.isfinite(a_max) and a_max > 1.0 + 1e-3)
    sol = bld.solve(math.sqrt(a_max))
    cert = bld.certify(sol, n_grid=21)
    assert cert.valid, cert.failures()
    rng = np.random.default_rng(seed)
    dK = rng.standard_normal(sol.K.shape)
    K_bad = sol.K + 10.0 * (1.0 + np.linalg.norm(sol.K)) * dK / np.linalg.norm(dK)
    bad = certify(prob, K_bad, sol.P, sol.gamma, sol.alpha_1, mode="MS", n_grid=21)
    assert not bad.valid


# ---------------------------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------------------------


def test_case_a_refuses_a_long_delay_range() -> None:
    with pytest.raises(ValueError, match="case A needs 0 <= tau <= T"):
        synthesize_case_a(ROBOT_A, ROBOT_B, ROBOT_C, ROBOT_G, 5.0, 0.01, (0.01, 0.02), 0.9)


def test_case_b_refuses_a_short_delay_range() -> None:
    with pytest.raises(ValueError, match="case B needs"):
        synthesize_case_b(ROBOT_A, ROBOT_B, ROBOT_C, ROBOT_G, 5.0, 0.01, (0.0, 0.01), 0.9)


def test_delay_range_across_cases() -> None:
    with pytest.raises(ValueError, match="spans two delay cases"):
        synthesize_case_a(ROBOT_A, ROBOT_B, ROBOT_C, ROBOT_G, 5.0, 0.01, (0.005, 0.015), 0.9)


@pytest.mark.parametrize("eta", [0.0, 1.0, 1.5, float("nan")])
def test_rate_outside_unit_interval(eta: float) -> None:
    with pytest.raises(ValueError, match="eta"):
        synthesize_case_a(ROBOT_A, ROBOT_B, ROBOT_C, ROBOT_G, 5.0, 0.01, (0.0, 0.01), eta)


@pytest.mark.parametrize(
    "A, B, match",
    [
        (np.full((3, 3), np.nan), ROBOT_B, "A contains NaN"),
        (ROBOT_A, ROBOT_B[:2], "B must have 3 rows"),
        (ROBOT_A[:2], ROBOT_B, "A must be square"),
    ],
)
def test_bad_matrices(A: np.ndarray, B: np.ndarray, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        synthesize_case_a(A, B, ROBOT_C, ROBOT_G, 5.0, 0.01, (0.0, 0.01), 0.9)


def test_unstabilisable_plant_is_refused_before_solving() -> None:
    A = np.diag([1.0, -1.0])  # the unstable mode x1 is not reached by the input
    B = np.array([[0.0], [1.0]])
    with pytest.raises(ValueError, match="not stabilisable"):
        check_stabilisable(A, B)
    with pytest.raises(ValueError, match="not stabilisable"):
        synthesize_case_a(A, B, np.eye(2), np.eye(2), 1.0, 0.1, (0.0, 0.1), 0.9, alphas=(1.01, 0.9))


def test_infeasible_rates_raise(robot_a: tuple) -> None:
    bld, _ = robot_a
    with pytest.raises(InfeasibleError):
        bld.solve(2.0, 0.97)  # a per-step decay factor of 2 is far beyond any gain's reach
    with pytest.raises(InfeasibleError, match="violates eq. \\(16\\)"):
        synthesize(bld.problem, alphas=(1.0, 0.97), builder=bld)


def test_certify_needs_alpha_2_in_ads_mode(robot_a: tuple) -> None:
    bld, sol = robot_a
    with pytest.raises(ValueError, match="alpha_2 is required"):
        certify(bld.problem, sol.K, sol.P, sol.gamma, sol.alpha_1)
    with pytest.raises(ValueError, match="P must be 5x5"):
        certify(bld.problem, sol.K, np.eye(4), sol.gamma, sol.alpha_1, sol.alpha_2)


def test_synthesis_error_is_not_accepted_silently() -> None:
    assert issubclass(InfeasibleError, SynthesisError)


# ---------------------------------------------------------------------------------------------
# the certificate at its boundaries (every inequality, every scalar condition, each layer alone)
# ---------------------------------------------------------------------------------------------


def _by_name(cert: object) -> dict[str, float]:
    return {c.name: c.margin for c in cert.checks}  # type: ignore[attr-defined]


def _independent_margins(
    problem: SampledConsensusProblem,
    K: np.ndarray,
    P: np.ndarray,
    gamma: float,
    a1: float,
    a2: float,
    tau: float,
) -> tuple[float, float, float]:
    """P > 0, S1 at tau and S2 margins computed here from the closed-loop modes and (E.1).

    Same normalisation as the certificate states in its docstring: input-normalised coordinates
    (``W_c`` from :func:`input_normalisation`), divided by ``T ||P_hat||_2``.
    """
    from consensus_verify.synthesis.sampled_hinf import input_normalisation

    _, Wc = input_normalisation(problem)
    Wi = np.linalg.inv(Wc)
    Ph = Wi.T @ P @ Wi
    ev = np.linalg.eigvalsh((Ph + Ph.T) / 2)
    p_margin = ev[0] / ev[-1]  # lambda_min / lambda_max: normalised by the LARGEST eigenvalue
    scale = ev[-1] * problem.T
    md = problem.modes(K, tau)
    Gt, Ct = Wc @ md.Gtil, md.Ctil @ Wi
    s = problem.T / scale

    def phi(psi: np.ndarray, a: float) -> float:
        return -_lmax(pform_inequality(Wc @ psi @ Wi, Gt, Ct, Ph / scale, a**-2, gamma, s))

    return p_margin, phi(md.psi1, a1), phi(md.psi2, a2)


# eigvalsh on these 5x5 / 7x7 matrices with entries O(1): round-off ~1e-15; the margins are
# ~1e-4..1e-2, so 1e-10 absolute is a safe, still discriminating comparison
MARGIN_ATOL = 1e-10


@pytest.mark.paper("fan")
def test_certificate_margins_are_the_independent_eigenvalues(robot_a: tuple) -> None:
    """Each margin of certify() is the number (E.1) gives when assembled here: P > 0, S1 at both
    ends of the delay range, S2 from the LOST-event mode psi2 (not psi1)."""
    bld, sol = robot_a
    prob = bld.problem
    cert = certify(prob, sol.K, sol.P, sol.gamma, sol.alpha_1, sol.alpha_2, n_grid=11)
    m = _by_name(cert)
    lo, hi = prob.frac_range
    p0, s1_lo, s2 = _independent_margins(
        prob, sol.K, sol.P, sol.gamma, sol.alpha_1, sol.alpha_2, lo
    )
    _, s1_hi, _ = _independent_margins(prob, sol.K, sol.P, sol.gamma, sol.alpha_1, sol.alpha_2, hi)
    assert m["P > 0"] == pytest.approx(p0, abs=MARGIN_ATOL)
    assert m[f"S1 dissipation (E.1), tau'={lo:.6g}"] == pytest.approx(s1_lo, abs=MARGIN_ATOL)
    assert m[f"S1 dissipation (E.1), tau'={hi:.6g}"] == pytest.approx(s1_hi, abs=MARGIN_ATOL)
    assert m["S2 dissipation (E.1)"] == pytest.approx(s2, abs=MARGIN_ATOL)
    assert abs(s2 - s1_lo) > 1e-6  # psi1 and psi2 give different numbers: the test tells them apart
    scal = {n: (v, t, ok) for n, v, t, ok in cert.scalars}
    rate = scal["alpha_1^eta alpha_2^(1-eta) (eq. (16))"]
    assert rate[0] == pytest.approx(
        sol.alpha_1**ROBOT_ETA * sol.alpha_2 ** (1 - ROBOT_ETA), rel=1e-14
    )
    assert rate[1] == 1.0
    nF = scal["max ||F(tau)|| on the grid"]
    assert nF[0] <= 1.0 + 1e-9 and nF[1] == pytest.approx(1.0, abs=1e-8)


@pytest.mark.paper("fan")
def test_rate_condition_16_at_its_boundary(robot_a: tuple) -> None:
    """eq. (16): alpha_1 placed so that alpha_1^eta alpha_2^(1-eta) = 1 +- 1e-9; only (16) decides.

    Lowering alpha_1 below the solved one only relaxes the S1 and Petersen inequalities, so the
    matrix checks all pass and exactly the scalar (16) is reported just outside."""
    bld, sol = robot_a
    eta = ROBOT_ETA
    a1_edge = sol.alpha_2 ** (-(1 - eta) / eta)
    for rel, ok in [(1 + 1e-9, True), (1 - 1e-9, False)]:
        a1 = a1_edge * rel
        cert = certify(bld.problem, sol.K, sol.P, sol.gamma, a1, sol.alpha_2, n_grid=5)
        assert all(c.passed for c in cert.checks)
        assert cert.valid is ok, cert.failures()
        if not ok:
            assert len(cert.failures()) == 1 and cert.failures()[0].startswith(
                "alpha_1^eta alpha_2^(1-eta)"
            )
        value = dict((n, v) for n, v, _, _ in cert.scalars)[
            "alpha_1^eta alpha_2^(1-eta) (eq. (16))"
        ]
        assert value == pytest.approx(rel**eta, abs=1e-14)


@pytest.mark.paper("fan")
def test_tolerance_boundary_reports_exactly_the_checks_below_it(robot_a: tuple) -> None:
    """tol just below the smallest margin: valid; just above: exactly that inequality fails.

    tol just above the smallest S1 grid margin: exactly {Petersen, that S1 point} fail.  A
    certificate that accepted margins slightly below its tolerance, or used margin 0, passes
    these cases where it must fail."""
    bld, sol = robot_a
    args = (bld.problem, sol.K, sol.P, sol.gamma, sol.alpha_1, sol.alpha_2)
    m = _by_name(certify(*args, n_grid=11))
    order = sorted(m, key=m.get)  # type: ignore[arg-type]
    worst, second = order[0], order[1]
    assert "Petersen" in worst and "S1" in second  # the robust bound is the most conservative
    assert certify(*args, n_grid=11, tol=m[worst] * (1 - 1e-9)).valid
    just_out = certify(*args, n_grid=11, tol=m[worst] * (1 + 1e-9))
    assert [c.name for c in just_out.checks if not c.passed] == [worst]
    two = certify(*args, n_grid=11, tol=m[second] * (1 + 1e-9))
    assert {c.name for c in two.checks if not c.passed} == {worst, second}
    assert certify(*args, n_grid=11, tol=0.0).valid


@pytest.mark.paper("fan")
def test_only_the_all_delays_bound_fails(robot_a: tuple) -> None:
    """Grid passes, Petersen alone fails: (i) a multiplier eps far from the best; (ii) a gain
    moved along a direction until the robust margin (the smallest) crosses zero while every one of
    101 grid delays still passes.  The certificate must be invalid in both cases."""
    bld, sol = robot_a
    prob = bld.problem
    args = (sol.P, sol.gamma, sol.alpha_1, sol.alpha_2)
    bad_eps = certify(prob, sol.K, *args, n_grid=21, epsilon=1e-4)
    fails = [c.name for c in bad_eps.checks if not c.passed]
    assert len(fails) == 1 and "Petersen, eps=0.0001" in fails[0] and not bad_eps.valid
    good = certify(prob, sol.K, *args, n_grid=21)
    rob_good = next(c for c in good.checks if "Petersen" in c.name)
    rob_bad = next(c for c in bad_eps.checks if "Petersen" in c.name)
    assert rob_bad.margin < 0 < rob_good.margin
    # (ii) bisection on the step along dK for the first s at which the robust margin is < 0
    dK = np.random.default_rng(3).standard_normal(sol.K.shape)
    dK *= np.linalg.norm(sol.K) / np.linalg.norm(dK)

    def robust_and_grid(s: float) -> tuple[float, float]:
        c = certify(prob, sol.K + s * dK, *args, n_grid=101)
        rob = next(x.margin for x in c.checks if "Petersen" in x.name)
        grid = min(x.margin for x in c.checks if x.name.startswith("S1 dissipation"))
        return rob, grid

    lo, hi = 0.0, 0.5
    assert robust_and_grid(hi)[0] < 0
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if robust_and_grid(mid)[0] > 0 else (lo, mid)
    rob, grid = robust_and_grid(hi)
    assert rob < 0 and grid > DEFAULT_MARGIN_TEST
    cert = certify(prob, sol.K + hi * dK, *args, n_grid=101)
    assert [c.name for c in cert.checks if not c.passed] == [
        next(c.name for c in cert.checks if "Petersen" in c.name)
    ]
    assert not cert.valid


DEFAULT_MARGIN_TEST = (
    1e-7  # the certificate's default tol (consensus_verify.certificate.DEFAULT_MARGIN)
)


@pytest.mark.paper("fan")
def test_grid_layer_reports_the_failing_delays(robot_a: tuple) -> None:
    """Converse: a gain failing at the long-delay end; the S1 grid reports exactly the delays at
    which (E.1), assembled independently, has margin <= tol -- the Petersen layer cannot mask it."""
    bld, sol = robot_a
    prob = bld.problem
    dK = np.random.default_rng(11).standard_normal(sol.K.shape)
    dK *= np.linalg.norm(sol.K) / np.linalg.norm(dK)
    taus = prob.tau_grid(11)

    def grid_min(s: float) -> float:
        c = certify(prob, sol.K + s * dK, sol.P, sol.gamma, sol.alpha_1, sol.alpha_2, n_grid=11)
        return min(x.margin for x in c.checks if x.name.startswith("S1 dissipation"))

    lo, hi = 0.0, 1.0
    assert grid_min(hi) < 0
    for _ in range(25):  # the step at which the first grid delay reaches the margin
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if grid_min(mid) > DEFAULT_MARGIN_TEST else (lo, mid)
    K = sol.K + 1.02 * hi * dK  # just past it: some delays fail, the others pass
    cert = certify(prob, K, sol.P, sol.gamma, sol.alpha_1, sol.alpha_2, n_grid=11)
    failing = {c.name for c in cert.checks if not c.passed and c.name.startswith("S1 dissipation")}
    expected = {
        f"S1 dissipation (E.1), tau'={t:.6g}"
        for t in taus
        if _independent_margins(prob, K, sol.P, sol.gamma, sol.alpha_1, sol.alpha_2, t)[1]
        <= DEFAULT_MARGIN_TEST
    }
    assert failing == expected
    assert not cert.valid
    assert failing and len(failing) < len(taus)  # some delays fail and some pass: the grid is read


def _schur_margin(
    problem: SampledConsensusProblem,
    K: np.ndarray,
    P: np.ndarray,
    gamma: float,
    a1: float,
    tau: float,
) -> float:
    """-lambda_max of the Schur form of (E.1) for S1 at the TRUE delay tau (normalised as certify).

    ``[[-diag(a P - s C^T C, s gamma^2 I), [Psi, G]^T P], [P [Psi, G], -P]]``: the matrix whose
    robust version over all ``F^T F <= I`` Petersen's lemma bounds, here at ``Psi = Psi1(tau)``."""
    from consensus_verify.synthesis.sampled_hinf import input_normalisation

    _, Wc = input_normalisation(problem)
    Wi = np.linalg.inv(Wc)
    Ph = Wi.T @ P @ Wi
    Ph = (Ph + Ph.T) / 2
    scale = float(np.linalg.eigvalsh(Ph)[-1]) * problem.T
    Pn, sn = Ph / scale, problem.T / scale
    md = problem.modes(K, tau)
    Gt, Ct, Psi = Wc @ md.Gtil, md.Ctil @ Wi, Wc @ md.psi1 @ Wi
    N, q = Psi.shape[0], Gt.shape[1]
    top = np.zeros((N + q, N + q))
    top[:N, :N] = -(a1**-2 * Pn - sn * Ct.T @ Ct)
    top[N:, N:] = -sn * gamma**2 * np.eye(q)
    PB = Pn @ np.hstack([Psi, Gt])
    M = np.block([[top, PB.T], [PB, -Pn]])
    return -_lmax((M + M.T) / 2)


@pytest.mark.paper("fan")
def test_petersen_margin_bounds_every_delay(robot_a: tuple) -> None:
    """The robust (all-delays) margin never exceeds the margin of the same Schur-form inequality at
    the true Psi1(tau) of any delay of a fine grid, for every multiplier eps: Petersen's bound
    ``U F V + (U F V)^T <= eps U U^T + V^T V / eps``.  A weakened robust form (a dropped term, a
    missing square in ||F||, the wrong mode) exceeds some of them; compared as numbers."""
    bld, sol = robot_a
    prob = bld.problem
    rng = np.random.default_rng(5)
    taus = prob.tau_grid(21)
    for s in (0.0, 0.05, 0.3):
        dK = rng.standard_normal(sol.K.shape)
        K = sol.K + s * np.linalg.norm(sol.K) * dK / np.linalg.norm(dK)
        true = [_schur_margin(prob, K, sol.P, sol.gamma, sol.alpha_1, t) for t in taus]
        for eps in (None, 0.3, 3.0, 30.0):
            cert = certify(
                prob, K, sol.P, sol.gamma, sol.alpha_1, sol.alpha_2, n_grid=3, epsilon=eps
            )
            rob = next(c.margin for c in cert.checks if "Petersen" in c.name)
            assert rob <= min(true) + 1e-12, (s, eps, rob, min(true))
        if (
            s == 0.0
        ):  # not vacuous: at the certified gain, with the best eps, within 3x of the truth
            best = certify(prob, K, sol.P, sol.gamma, sol.alpha_1, sol.alpha_2, n_grid=3)
            rob = next(c.margin for c in best.checks if "Petersen" in c.name)
            assert 0 < rob and min(true) < 3 * rob, (rob, min(true))


@pytest.mark.paper("fan")
def test_p_not_positive_definite_is_reported(robot_a: tuple) -> None:
    """P > 0 at its boundary: P_hat shifted so that lambda_min(P_hat)/lambda_max(P_hat) = tol (1 +- 1e-3)."""
    from consensus_verify.synthesis.sampled_hinf import input_normalisation

    bld, sol = robot_a
    _, Wc = input_normalisation(bld.problem)
    Wi = np.linalg.inv(Wc)
    Ph = Wi.T @ sol.P @ Wi
    w, V = np.linalg.eigh((Ph + Ph.T) / 2)
    tol = 1e-3
    for rel, ok in [(1 + 1e-3, True), (1 - 1e-3, False)]:
        w2 = w.copy()
        w2[0] = tol * rel * w[-1]
        P2 = Wc.T @ (V @ np.diag(w2) @ V.T) @ Wc
        cert = certify(
            bld.problem, sol.K, P2, sol.gamma, sol.alpha_1, sol.alpha_2, n_grid=3, tol=tol
        )
        pc = next(c for c in cert.checks if c.name == "P > 0")
        assert pc.margin == pytest.approx(tol * rel, rel=1e-9)
        assert pc.passed is ok


def test_inequalities_default_supply_scale_is_one_and_integer_input_is_converted() -> None:
    """s defaults to 1 (an unscaled supply rate) in every form; small-integer inputs are read as
    floats (int8 products would wrap around) -- each form equals its float64 evaluation."""
    psi = np.array([[100, 1], [0, 90]], dtype=np.int8)
    Gt = np.array([[1], [2]], dtype=np.int8)
    Ct = np.array([[3, 1]], dtype=np.int8)
    X = np.array([[100, 0], [0, 50]], dtype=np.int8)
    f = [a.astype(float) for a in (psi, Gt, Ct, X)]
    Gs = np.array([[90, 1], [0, 60]], dtype=np.int8)
    a, g = 0.9, 2.0
    assert np.array_equal(pform_inequality(*f, a, g), pform_inequality(*f, a, g, 1.0))
    assert np.array_equal(xform_inequality(psi, Gt, Ct, X, a, g), xform_inequality(*f, a, g, 1.0))
    assert np.array_equal(dilated_inequality(psi, Gt, Ct, X, Gs, a, g),
                          dilated_inequality(*f, Gs.astype(float), a, g, 1.0))  # fmt: skip
    assert np.array_equal(ms_pform_inequality(f[0], f[0].T, 0.3, f[1], f[2], f[3], a, g),
                          ms_pform_inequality(f[0], f[0].T, 0.3, f[1], f[2], f[3], a, g, 1.0))  # fmt: skip
    assert np.array_equal(pform_inequality(psi, Gt, Ct, X, a, g), pform_inequality(*f, a, g))
    Cbig = np.array([[12, 11]], dtype=np.int8)  # Ct^T Ct has 144 > 127: wraps in int8
    assert np.array_equal(ms_pform_inequality(psi, psi.T, 0.3, Gt, Cbig, X, a, g),
                          ms_pform_inequality(f[0], f[0].T, 0.3, f[1], Cbig.astype(float), f[3], a, g))  # fmt: skip


@pytest.mark.paper("fan")
def test_paper_theorem2_structure_case_b() -> None:
    """Theorem 2 as printed (case B): the structured reading (X = diag(X11, X22), Y = [Y1, 0]) gives a
    protocol gain [K, 0] exactly; the free reading's certificate is the (E.1) check of its own point
    (one S1 check per grid delay, S2, eq. (16)), margins as numbers; case A is refused."""
    from consensus_verify.synthesis.sampled_hinf import paper_theorem2_lmi

    prob = _robot("B")
    with pytest.raises(ValueError, match="case B"):
        paper_theorem2_lmi(_robot("A"), 1.005, 0.95, structured=True)
    for structured in (True, False):
        res = paper_theorem2_lmi(prob, 1.002, 0.99, structured=structured, n_grid=5)
        assert res.structured is structured and res.alpha_1 == 1.002 and res.alpha_2 == 0.99
        assert np.isfinite(res.max_margin)
        assert (res.status == "optimal") == (res.Kbar is not None) == (res.certificate is not None)
        if res.status != "optimal":
            assert res.max_margin <= 1e-6  # no strictly feasible point: the max margin says so
            continue
        assert res.Kbar is not None and res.P is not None and res.certificate is not None
        n = prob.n_states
        if structured:
            assert res.past_input_ratio == 0.0 and np.all(res.Kbar[:, n:] == 0.0)
        else:
            assert res.past_input_ratio == pytest.approx(
                np.linalg.norm(res.Kbar[:, n:], 2) / np.linalg.norm(res.Kbar[:, :n], 2), rel=1e-12
            )
        names = [c.name for c in res.certificate.checks]
        assert sum(nm.startswith("S1 (E.1)") for nm in names) == 5 and names[-1] == "S2 (E.1)"
        assert np.linalg.eigvalsh(res.P)[0] > 0
        rate = dict((nm, v) for nm, v, _, _ in res.certificate.scalars)[
            "alpha_1^eta alpha_2^(1-eta)"
        ]
        assert rate == pytest.approx(1.002**ROBOT_ETA * 0.99 ** (1 - ROBOT_ETA), rel=1e-14)


# ---------------------------------------------------------------------------------------------
# the rate search (search.py) against a stand-in builder whose feasible set is known exactly
# ---------------------------------------------------------------------------------------------


def _integrator(
    T: float = 0.5, tau: tuple[float, float] = (0.1, 0.45), eta: float = 0.6
) -> SampledConsensusProblem:
    """Single integrator, lambda = 1 (N = 2): the smallest problem the search runs on."""
    return SampledConsensusProblem.create(
        [[0.0]], [[1.0]], [[1.0]], [[1.0]], 1.0, T, tau, eta, case="A"
    )


def _cert(margin: float) -> object:
    from consensus_verify.certificate import Certificate, check_definite

    c = Certificate()
    c.add(check_definite(np.array([[margin]]), "stand-in", sense="pos"))
    return c


class _StubBuilder:
    """Stands in for SampledHinfSynthesis in the search logic (no solver).

    The dilated LMI is feasible iff ``log alpha_1 <= h(log alpha_2)`` (MS: ``h(0)``), the
    certificate passes iff ``log alpha_1 <= h(.) - cert_gap``, ``gamma = 1 + |log alpha_1|`` (so
    smaller rates have smaller gamma).  Every call is recorded."""

    def __init__(
        self,
        problem: SampledConsensusProblem,
        h: object,
        *,
        mode: str = "ADS",
        cert_gap: float = 0.0,
        fail_solve_above: float = math.inf,
    ) -> None:
        self.problem, self.mode, self.h = problem, mode, h
        self.cert_gap, self.fail_solve_above = cert_gap, fail_solve_above
        self.gamma_backoff = 1.05
        self.solved: list[tuple[float, float | None]] = []
        self.cross: list[tuple] = []

    def _h(self, a2: float | None) -> float:
        return float(self.h(0.0 if a2 is None else math.log(a2)))  # type: ignore[operator]

    def feasible(self, a1: float, a2: float | None = None) -> bool:
        return math.log(a1) <= self._h(a2)

    def solve(self, a1: float, a2: float | None = None) -> object:
        from consensus_verify.synthesis.sampled_hinf import LMISolution

        self.solved.append((a1, a2))
        if not self.feasible(a1, a2) or math.log(a1) > self.fail_solve_above:
            raise InfeasibleError("stand-in LMI", reason=f"infeasible at {a1}")
        g = 1.0 + abs(math.log(a1))
        return LMISolution(
            K=np.array([[0.75]]),
            P=np.eye(2),
            X=np.eye(2),
            G=np.eye(2),
            epsilon=1.0,
            gamma=g,
            gamma_min=g / 1.05,
            margin=1e-3,
            alpha_1=a1,
            alpha_2=a2,
        )

    def certify(self, sol: object, *, n_grid: int = 101, tol: float = 1e-7) -> object:
        a1, a2 = sol.alpha_1, sol.alpha_2  # type: ignore[attr-defined]
        return _cert(1.0 if math.log(a1) <= self._h(a2) - self.cert_gap else -1.0)

    def cross_check(self, a1: float, a2: float | None, gamma: float, solver: str = "SCS") -> object:
        from consensus_verify.certificate import SolveReport

        self.cross.append((a1, a2, gamma, solver))
        return SolveReport(status="optimal", solver=solver, solve_time=0.0, value=0.5)


@pytest.mark.parametrize("h", [0.37, 2e-3, -0.4, -1.5])
def test_max_certifiable_alpha1_brackets_the_feasibility_boundary(h: float) -> None:
    """The bisection returns a feasible log-rate within rtol (relative, in log) of the boundary h;
    h in (-1, 0): found below alpha = 1; h < -1 (below exp(-1)): nan."""
    prob = _integrator()
    bld = _StubBuilder(prob, lambda x: h)
    for rtol in (1e-3, 1e-6):
        a = max_certifiable_alpha1(bld, 0.9, rtol=rtol)  # type: ignore[arg-type]
        if h < -1:
            assert math.isnan(a)
            continue
        la = math.log(a)
        # stopping rule: hi - lo <= rtol max(|hi|, T 1e-3), boundary inside [lo, hi]
        assert la <= h and h - la <= 1.01 * rtol * max(abs(h), prob.T * 1e-3)


def test_max_certifiable_alpha1_doubling_cap_and_start() -> None:
    """log alpha_1 doubles from T (or from log(hi)) until infeasible; past max_doublings the last
    feasible doubling is returned: T 2^3 for max_doublings = 3 when everything is feasible."""
    prob = _integrator()
    T = prob.T
    bld = _StubBuilder(prob, lambda x: 1e3)
    assert math.log(max_certifiable_alpha1(bld, 0.9, max_doublings=3)) == pytest.approx(
        8 * T, rel=1e-12
    )  # type: ignore[arg-type]
    assert math.log(
        max_certifiable_alpha1(bld, 0.9, max_doublings=3, hi=math.exp(0.1))
    ) == pytest.approx(0.8, rel=1e-12)  # type: ignore[arg-type]
    # a boundary at 5.3 with max_doublings = 4: 0.5, 1, 2, 4 feasible, 8 not -> bisected in (4, 8)
    bld2 = _StubBuilder(prob, lambda x: 5.3)
    assert 5.29 < math.log(max_certifiable_alpha1(bld2, 0.9, max_doublings=4)) <= 5.3  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="hi"):
        max_certifiable_alpha1(bld, 0.9, hi=-1.0)  # type: ignore[arg-type]


@pytest.mark.parametrize("h", [0.3, -0.3])
def test_max_certifiable_alpha1_certified_backs_off_until_the_certificate_passes(h: float) -> None:
    """certified=True: the bisection end point, else log alpha_1 reduced by 1 %, 2 %, 4 %, ...
    (for a negative log-rate: moved down by the same fractions) until the certificate passes."""
    prob = _integrator()
    lo_l = math.log(max_certifiable_alpha1(_StubBuilder(prob, lambda x: h), 0.9))  # type: ignore[arg-type]
    for gap_frac, j in [(0.0, -1), (0.015, 1), (0.05, 3), (0.5, 6)]:
        gap = gap_frac * abs(lo_l)
        bld = _StubBuilder(prob, lambda x: h, cert_gap=gap + (h - lo_l))
        got = math.log(max_certifiable_alpha1(bld, 0.9, certified=True, n_grid=3))  # type: ignore[arg-type]
        want = lo_l if j < 0 else lo_l * (1 - 0.01 * 2**j) if lo_l > 0 else lo_l * (1 + 0.01 * 2**j)
        assert got == pytest.approx(want, rel=1e-12), (gap_frac, got, want)
    never = _StubBuilder(prob, lambda x: h, cert_gap=10.0)
    assert math.isnan(max_certifiable_alpha1(never, 0.9, certified=True, n_grid=3))  # type: ignore[arg-type]
    # candidates whose solve fails are skipped, the next one is tried
    skip = _StubBuilder(prob, lambda x: h, fail_solve_above=lo_l - 1e-9 * abs(lo_l))
    got = math.log(max_certifiable_alpha1(skip, 0.9, certified=True, n_grid=3))  # type: ignore[arg-type]
    assert got == pytest.approx(lo_l * (1 - 0.01) if lo_l > 0 else lo_l * (1 + 0.01), rel=1e-12)


# feasible set log a1 <= 0.5 - (log a2 + 0.6)^2: the rate eta log a1 + (1 - eta) log a2 (eta = 0.6)
# is largest at log a2 = -0.6 + (1 - eta) / (2 eta) = -0.2667, where it is 0.6 (0.5 - 1/9) - 0.2667
_H = lambda x: 0.5 - (x + 0.6) ** 2  # noqa: E731
_X_STAR = -0.6 + 0.4 / 1.2
_LOG_RATE_STAR = 0.6 * _H(_X_STAR) + 0.4 * _X_STAR


def test_synthesize_search_finds_the_best_alpha_2_and_backs_off_the_rate() -> None:
    """The automatic ADS search (dilated only): alpha_2 near the known optimum, the rate backed off
    to rate_fraction of the best log-rate found, gamma from the point solved there, every grid
    point recorded; points whose alpha_1 bisection fails (h < -1) count as rate 0."""
    prob = _integrator()
    bld = _StubBuilder(prob, _H)
    res = synthesize(prob, builder=bld, gain_refinement=-1, rate_fraction=0.5, n_grid=3)  # type: ignore[arg-type]
    grid = sorted(
        math.exp(-sg * prob.T) for sg in (0.1, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 40.0)
    )
    searched = [(a1, a2, ok) for a1, a2, ok, _ in res.search]
    assert {a2 for _, a2, _ in searched[: len(grid)]} == set(grid)  # the whole default grid first
    for _a1, a2, ok in searched[: len(grid)]:
        assert ok == (_H(math.log(a2)) >= -1)
    best = max((0.6 * math.log(a1) + 0.4 * math.log(a2), a2) for a1, a2, ok in searched[:-1] if ok)
    assert res.alpha_2 == best[1]
    assert math.log(res.alpha) == pytest.approx(0.5 * best[0], rel=1e-12)
    assert res.alpha == pytest.approx(res.alpha_1**0.6 * res.alpha_2**0.4, rel=1e-14)
    # golden-section refinement: within the flat top (4 steps on a bracket of 0.375 in log a2)
    assert abs(math.log(res.alpha_2) - _X_STAR) < 0.06 and best[0] == pytest.approx(
        _LOG_RATE_STAR, abs=3e-3
    )
    assert bld.solved[-1] == (res.alpha_1, res.alpha_2) and res.gamma == 1.0 + math.log(res.alpha_1)
    assert res.method == "dilated" and res.mode == "ADS" and res.m == 1 and res.cross_check is None
    assert res.search[-1][2] is True and res.search[-1][3] == res.gamma
    assert res.K.tolist() == [[0.75]] and res.certificate.valid


def test_synthesize_search_rate_fraction_one_and_refine_zero() -> None:
    """rate_fraction = 1 solves at the best point itself; refine = 0 keeps the grid's best alpha_2."""
    prob = _integrator()
    grid = [0.5, 0.7, 0.8, 0.95]
    res = synthesize(
        prob,
        builder=_StubBuilder(prob, _H),
        gain_refinement=-1,
        rate_fraction=1.0,
        refine=0,  # type: ignore[arg-type]
        alpha2_grid=grid,
        n_grid=3,
    )
    rates = {a2: 0.6 * math.log(a1) + 0.4 * math.log(a2) for a1, a2, ok, _ in res.search[:-1]}
    assert set(rates) == set(grid)
    a2b = max(rates, key=rates.__getitem__)
    assert res.alpha_2 == a2b and math.log(res.alpha) == pytest.approx(rates[a2b], rel=1e-12)
    assert a2b == 0.8  # log 0.8 = -0.223 is the grid point nearest the optimum -0.267


def test_synthesize_search_raises_when_no_rate_exceeds_one() -> None:
    """No alpha_2 of the grid gives alpha_1^eta alpha_2^(1-eta) > 1: InfeasibleError naming the grid."""
    prob = _integrator()
    with pytest.raises(
        InfeasibleError, match=r"certify no rate pair .* alpha_2 grid \[0\.5, 0\.9\]"
    ):
        synthesize(
            prob,
            builder=_StubBuilder(prob, lambda x: -0.2),
            gain_refinement=-1,  # type: ignore[arg-type]
            alpha2_grid=[0.9, 0.5],
        )
    with pytest.raises(InfeasibleError, match=r"best dilated None"):
        synthesize(
            prob,
            builder=_StubBuilder(prob, lambda x: -3.0),
            gain_refinement=-1,  # type: ignore[arg-type]
            alpha2_grid=[0.9, 0.5],
        )


def test_synthesize_candidates_keep_the_certified_one_with_smallest_gamma() -> None:
    """A list of rate pairs: rate <= 1 is skipped (eq. (16)), a failed solve and a failed
    certificate are reasons, the certified pair with the smallest gamma wins; cross_check runs
    on it with the named solver."""
    prob = _integrator()
    bld = _StubBuilder(prob, lambda x: 0.3, cert_gap=0.05)
    cands = [(1.3, 0.9), (1.1, 0.9), (1.2, 0.9), (1.01, 0.9), (2.0, 0.9)]
    res = synthesize(prob, alphas=cands, builder=bld, cross_check="SCS", n_grid=3)  # type: ignore[arg-type]
    # (1.01, 0.9): rate 1.01^0.6 0.9^0.4 < 1, never solved; (1.3, .): log 1.3 = 0.262 > 0.25 fails
    # the certificate; (2.0, .): infeasible; (1.1) has the smaller gamma of the certified two
    assert res.alpha_1 == 1.1 and res.alpha_2 == 0.9
    assert (1.01, 0.9) not in bld.solved and len(bld.solved) == 4
    assert bld.cross == [(1.1, 0.9, res.gamma, "SCS")] and res.cross_check.solver == "SCS"
    assert [s[2] for s in res.search] == [True, True, True, False, False]
    with pytest.raises(InfeasibleError) as ei:
        synthesize(prob, alphas=[(1.3, 0.9), (1.01, 0.9), (2.0, 0.9)], builder=bld)  # type: ignore[arg-type]
    msg = str(ei.value)
    assert "(1.3, 0.9): solver point failed the certificate" in msg
    # exp(0.6 log 1.01 + 0.4 log 0.9) = 0.964472
    assert "(1.01, 0.9): rate 0.964472 <= 1 violates eq. (16)" in msg
    assert "(2, 0.9): stand-in LMI: infeasible at 2.0" in msg


def test_synthesize_single_pair_and_mean_square_number() -> None:
    """alphas=(a1, a2) is one candidate (ADS); in MS mode a number is the one rate alpha_ms."""
    prob = _integrator()
    res = synthesize(prob, alphas=(1.1, 0.9), builder=_StubBuilder(prob, lambda x: 0.3), n_grid=3)  # type: ignore[arg-type]
    assert (res.alpha_1, res.alpha_2) == (1.1, 0.9)
    ms = _StubBuilder(prob, lambda x: 0.3, mode="MS")
    res = synthesize(prob, alphas=1.2, mode="MS", builder=ms, n_grid=3)  # type: ignore[arg-type]
    assert (res.alpha_1, res.alpha_2, res.alpha, res.mode) == (1.2, None, 1.2, "MS")
    assert ms.solved == [(1.2, None)]


def test_synthesize_mean_square_search_backs_off_and_refuses_rate_one() -> None:
    """MS search: alpha_ms = a_max^rate_fraction with a_max from the bisection; a_max <= 1 refused."""
    prob = _integrator()
    ms = _StubBuilder(prob, lambda x: 0.3, mode="MS")
    res = synthesize(prob, mode="MS", builder=ms, gain_refinement=-1, rate_fraction=0.25, n_grid=3)  # type: ignore[arg-type]
    a_max = res.search[0][0]
    assert 0.3 - 1e-3 * 0.3 <= math.log(a_max) <= 0.3 and res.search[0][1] is None
    assert res.alpha_1 == pytest.approx(a_max**0.25, rel=1e-14) and res.alpha_2 is None
    with pytest.raises(InfeasibleError, match=r"certifies no mean-square rate > 1 \(max 0\.8"):
        synthesize(
            prob,
            mode="MS",
            builder=_StubBuilder(prob, lambda x: -0.2, mode="MS"),
            gain_refinement=-1,
        )  # type: ignore[arg-type]


def test_synthesize_refuses_bad_search_arguments() -> None:
    """Bad input is refused before any solve, each error naming the argument."""
    prob = _integrator()
    bld = _StubBuilder(prob, lambda x: 0.3)
    for rf in (0.0, 1.5):
        with pytest.raises(ValueError, match=r"rate_fraction must lie in \(0, 1\]"):
            synthesize(prob, builder=bld, rate_fraction=rf)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="builder was built for another problem or mode"):
        synthesize(_integrator(), builder=bld)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="builder was built for another problem or mode"):
        synthesize(prob, builder=bld, mode="MS")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="alphas is an empty sequence"):
        synthesize(prob, alphas=[], builder=bld)  # type: ignore[arg-type]
    with pytest.raises(
        ValueError, match=r"an ADS rate candidate must be a pair \(alpha_1, alpha_2\), got 1.1"
    ):
        synthesize(prob, alphas=[1.1, 1.2, 1.3], builder=bld)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="alpha_2"):
        synthesize(prob, alphas=(1.1, -0.9), builder=bld)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="alpha_1"):
        synthesize(prob, alphas=(-1.1, 0.9), builder=bld)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="alpha_ms"):
        synthesize(
            prob, alphas=-1.0, mode="MS", builder=_StubBuilder(prob, lambda x: 0.3, mode="MS")
        )  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="alpha_2"):
        synthesize(prob, builder=bld, alpha2_grid=[0.9, -0.5], gain_refinement=-1)  # type: ignore[arg-type]
    assert bld.solved == []


class _RefineStubs:
    """Stand-ins for refine_gain / best_rate_fixed_gain / fixed_gain_point in search.py (recorded)."""

    def __init__(
        self,
        rate: float,
        alpha_2: float | None,
        *,
        own_best: tuple[float, float, float] | None = None,
        fail: bool = False,
    ) -> None:
        self.rate, self.alpha_2, self.own_best, self.fail = rate, alpha_2, own_best, fail
        self.refine_calls: list[tuple] = []
        self.point_calls: list[tuple] = []
        self.best_calls: list[tuple] = []

    def refine_gain(
        self, problem: object, K0: np.ndarray, alpha_2: float | None, **kw: object
    ) -> object:
        from consensus_verify.synthesis.sampled_hinf import RefinedGain

        self.refine_calls.append((np.asarray(K0).tolist(), alpha_2, kw))
        if self.fail:
            raise InfeasibleError("stand-in (R.1)")
        a1 = self.rate if alpha_2 is None else (self.rate / alpha_2**0.4) ** (1 / 0.6)
        return RefinedGain(
            K=np.array([[0.9]]),
            P=np.eye(2),
            gamma=5.0,
            supply_scale=0.5,
            alpha_1=a1,
            alpha_2=alpha_2,
            rate=self.rate,
            certificate=_cert(1.0),
        )  # type: ignore[arg-type]

    def best_rate_fixed_gain(
        self, problem: object, K: np.ndarray, grid: list, **kw: object
    ) -> tuple:
        self.best_calls.append((np.asarray(K).tolist(), list(grid), kw))
        assert self.own_best is not None
        return self.own_best

    def fixed_gain_point(
        self, problem: object, K: np.ndarray, a1: float, a2: float | None, **kw: object
    ) -> object:
        from consensus_verify.synthesis.sampled_hinf import FixedGainPoint

        self.point_calls.append((np.asarray(K).tolist(), a1, a2, kw))
        P = np.array([[2.0, 0.5], [0.5, 1.0]])
        return FixedGainPoint(
            K=np.asarray(K),
            P=P,
            gamma=7.0,
            gamma_min=6.0,
            margin=0.01,
            epsilon=3.0,
            alpha_1=a1,
            alpha_2=a2,
            certificate=_cert(1.0),
        )  # type: ignore[arg-type]

    def install(self, monkeypatch: pytest.MonkeyPatch) -> None:
        from consensus_verify.synthesis.sampled_hinf import search

        for name in ("refine_gain", "best_rate_fixed_gain", "fixed_gain_point"):
            monkeypatch.setattr(search, name, getattr(self, name))


@pytest.mark.parametrize("own_better", [True, False])
def test_synthesize_uses_the_refined_gain_when_it_certifies_a_better_rate(
    monkeypatch: pytest.MonkeyPatch, own_better: bool
) -> None:
    """gain_refinement >= 0: the dilated gain (solved 2 % inside its boundary) starts the
    refinement at the best alpha_2; if the refined gain's rate beats the dilated one, the result is
    the fixed-gain point at the backed-off rate (X = P^-1, G = X, method 'fixed-gain'), its own best
    alpha_2 used when that is better than the refinement's."""
    prob = _integrator()
    grid = [0.5, 0.7, 0.8, 0.95]
    bld = _StubBuilder(prob, _H)
    r_dil = max(0.6 * _H(math.log(g)) + 0.4 * math.log(g) for g in grid)
    r_ref = math.exp(r_dil) * 1.05
    own = (r_ref * 1.02, 1.4, 0.6) if own_better else (r_ref * 0.98, 1.3, 0.6)
    stubs = _RefineStubs(r_ref, None, own_best=own)
    stubs.install(monkeypatch)
    res = synthesize(
        prob,
        builder=bld,
        alpha2_grid=grid,
        refine=0,
        rate_fraction=0.5,
        n_grid=3,  # type: ignore[arg-type]
        gain_refinement=3,
    )
    ((K0, a2_ref, kw),) = stubs.refine_calls
    assert a2_ref == 0.8 and kw["iterations"] == 3 and kw["n_grid"] == 3 and kw["mode"] == "ADS"
    la = math.log(max_certifiable_alpha1(_StubBuilder(prob, _H), 0.8))  # type: ignore[arg-type]
    assert bld.solved[0] == pytest.approx((math.exp(la - 0.02 * abs(la)), 0.8), rel=1e-12)
    assert stubs.best_calls[0][1] == grid and stubs.best_calls[0][2]["golden_steps"] == 0
    r_k, a2_k = (own[0], own[2]) if own_better else (r_ref, 0.8)
    ((Kp, a1p, a2p, kwp),) = stubs.point_calls
    assert Kp == [[0.9]] and a2p == a2_k and kwp["mode"] == "ADS" and kwp["n_grid"] == 3
    assert a1p**0.6 * a2p**0.4 == pytest.approx(r_k**0.5, rel=1e-12)
    assert res.method == "fixed-gain" and (res.alpha_1, res.alpha_2) == (a1p, a2p)
    assert (
        res.alpha == pytest.approx(r_k**0.5, rel=1e-12)
        and res.gamma == 7.0
        and res.gamma_min == 6.0
    )
    assert np.allclose(res.X, np.linalg.inv(res.P), atol=1e-14) and np.array_equal(res.G, res.X)
    assert res.epsilon == 3.0 and res.margin == 0.01 and res.K.tolist() == [[0.9]]
    assert res.ms_radius is not None and res.solve_reports == [] and res.cross_check is None


def test_synthesize_keeps_the_dilated_point_when_refinement_fails_or_is_worse(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A refinement that raises, or one that certifies a lower rate, leaves the dilated result."""
    prob = _integrator()
    grid = [0.5, 0.7, 0.8, 0.95]
    r_dil = math.exp(max(0.6 * _H(math.log(g)) + 0.4 * math.log(g) for g in grid))
    for stubs in (
        _RefineStubs(2.0, None, fail=True),
        _RefineStubs(r_dil * 0.99, None, own_best=(0.0, math.nan, 0.5)),
    ):
        stubs.install(monkeypatch)
        res = synthesize(prob, builder=_StubBuilder(prob, _H), alpha2_grid=grid, refine=0, n_grid=3)  # type: ignore[arg-type]
        assert res.method == "dilated" and len(stubs.refine_calls) == 1 and stubs.point_calls == []
        # the bisection lands below the boundary by <= rtol |log alpha_1| (rtol 1e-3, |h| < 0.5)
        assert 0 <= 0.5 * math.log(r_dil) - math.log(res.alpha) <= 0.5 * 0.6 * 1.01e-3 * 0.5


def test_synthesize_mean_square_refinement(monkeypatch: pytest.MonkeyPatch) -> None:
    """MS: the refined rate replaces a_max when larger (backed off by rate_fraction), else not."""
    prob = _integrator()
    stubs = _RefineStubs(1.5, None)
    stubs.install(monkeypatch)
    res = synthesize(
        prob,
        mode="MS",
        builder=_StubBuilder(prob, lambda x: 0.3, mode="MS"),
        rate_fraction=0.5,  # type: ignore[arg-type]
        n_grid=3,
        gain_refinement=1,
    )
    assert res.method == "fixed-gain" and res.alpha_1 == pytest.approx(1.5**0.5, rel=1e-14)
    assert (
        stubs.point_calls[0][1:3] == (res.alpha_1, None)
        and stubs.refine_calls[0][2]["mode"] == "MS"
    )
    assert res.search[-2] == (1.5, None, True, res.search[-2][3]) and res.search[-1][3] == 7.0
    lower = _RefineStubs(1.2, None)  # 1.2 < exp(0.3): the dilated a_max wins
    lower.install(monkeypatch)
    res = synthesize(
        prob, mode="MS", builder=_StubBuilder(prob, lambda x: 0.3, mode="MS"), n_grid=3
    )  # type: ignore[arg-type]
    assert res.method == "dilated" and lower.point_calls == []


def test_refinement_start_backs_off_further_when_the_dilated_solve_fails(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """_refined: the dilated gain at 2 %, else 10 %, else 30 % inside the boundary; none: no refinement."""
    prob = _integrator()
    stubs = _RefineStubs(1.5, None)
    stubs.install(monkeypatch)
    h = 0.3
    la = math.log(max_certifiable_alpha1(_StubBuilder(prob, lambda x: h, mode="MS"), None))  # type: ignore[arg-type]
    bld = _StubBuilder(
        prob, lambda x: h, mode="MS", fail_solve_above=la * 0.95
    )  # 2 % fails, 10 % works
    synthesize(prob, mode="MS", builder=bld, n_grid=3)  # type: ignore[arg-type]
    assert [math.log(a) / la for a, _ in bld.solved[:2]] == pytest.approx([0.98, 0.9], rel=1e-12)
    none = _StubBuilder(prob, lambda x: h, mode="MS", fail_solve_above=0.5 * la)
    stubs2 = _RefineStubs(1.5, None)
    stubs2.install(monkeypatch)
    res = synthesize(prob, mode="MS", builder=none, n_grid=3)  # type: ignore[arg-type]
    assert stubs2.refine_calls == [] and res.method == "dilated"
    assert [math.log(a) / la for a, _ in none.solved[:3]] == pytest.approx(
        [0.98, 0.9, 0.7], rel=1e-12
    )


# ---------------------------------------------------------------------------------------------
# the problem data (problem.py): fields, the delay case, the event maps, the scalings, PBH
# ---------------------------------------------------------------------------------------------


def _generic_2d(
    A: ArrayLike, B: ArrayLike, lam: float, T: float, tau_range: tuple[float, float], eta: float
) -> SampledConsensusProblem:
    """A two-state problem with C = G = I and the generic decomposition (no assumption on A)."""
    return SampledConsensusProblem.create(
        A, B, np.eye(2), np.eye(2), lam, T, tau_range, eta, form="generic"
    )


def test_problem_fields_and_delay_case() -> None:
    """create() stores the data as given, B_lambda = -lam B, the fractional range per case."""
    A, B = np.array([[0.0, 1.0], [0.0, -2.0]]), np.array([[0.0], [3.0]])
    pa = SampledConsensusProblem.create(
        A, B, [[1.0, 0.0]], [[1.0], [0.0]], 2.5, 0.2, (0.05, 0.15), 0.7
    )
    assert np.array_equal(pa.A, A) and np.array_equal(pa.B, B) and pa.lam == 2.5 and pa.T == 0.2
    assert pa.C.tolist() == [[1.0, 0.0]] and pa.G.tolist() == [[1.0], [0.0]] and pa.eta == 0.7
    assert (pa.m, pa.tau_range, pa.frac_range) == (1, (0.05, 0.15), (0.05, 0.15))
    assert (pa.n_states, pa.n_inputs, pa.form, pa.form_options) == (2, 1, "centred", {})
    assert np.array_equal(pa.B_lambda, -2.5 * B)
    pb = SampledConsensusProblem.create(
        A, B, [[1.0, 0.0]], [[1.0], [0.0]], 2.5, 0.2, (0.45, 0.55), 0.7, case="B"
    )
    assert pb.m == 3 and pb.frac_range == pytest.approx((0.05, 0.15), abs=1e-15)
    with pytest.raises(
        ValueError,
        match=r"case A needs 0 <= tau <= T = 0\.2; tau_range = \(0\.45, 0\.55\) is a long delay \(m = 3\)",
    ):
        SampledConsensusProblem.create(
            A, B, [[1.0, 0.0]], [[1.0], [0.0]], 2.5, 0.2, (0.45, 0.55), 0.7, case="A"
        )
    with pytest.raises(
        ValueError, match=r"case B needs .*tau_range = \(0\.05, 0\.15\) lies in \[0, T = 0\.2\]"
    ):
        SampledConsensusProblem.create(
            A, B, [[1.0, 0.0]], [[1.0], [0.0]], 2.5, 0.2, (0.05, 0.15), 0.7, case="B"
        )


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        (dict(lam=0.0), "lam"),
        (dict(lam=float("nan")), "lam must be finite"),
        (dict(T=0.0), "T must be"),
        (dict(eta=1.0), "eta must lie in the open interval"),
        (dict(C=[[1.0, 0.0, 0.0]]), "C must have 2 columns"),
        (dict(G=[[1.0]]), "G must have 2 rows"),
        (dict(B=[[1.0]]), "B must have 2 rows"),
        (dict(form="no-such-form"), "form"),
    ],
)
def test_problem_create_refuses_bad_data(kw: dict, match: str) -> None:
    """Every datum is validated when the problem is built, the error naming it."""
    args = dict(
        A=[[0.0, 1.0], [0.0, -2.0]],
        B=[[0.0], [3.0]],
        C=[[1.0, 0.0]],
        G=[[1.0], [0.0]],
        lam=2.5,
        T=0.2,
        tau_range=(0.05, 0.15),
        eta=0.7,
    )
    kw = dict(kw)  # the parametrize dict is shared between runs: never mutate it
    form = kw.pop("form", "centred")
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        SampledConsensusProblem.create(**args, form=form)  # type: ignore[arg-type]


def test_problem_discretization_and_modes_are_the_library_maps() -> None:
    """discretization(t) is discretize_delayed(A, B_lambda, T, t, G) (case B: total delay
    (m-1)T + t); outside the closed fractional range (beyond 1e-12 T) it is refused; modes() are
    closed_loop_modes of it."""
    from consensus_verify.closed_loop import closed_loop_modes
    from consensus_verify.sampled import discretize_delayed

    A, B, G = (
        np.array([[0.0, 1.0], [0.0, -2.0]]),
        np.array([[0.0], [3.0]]),
        np.array([[1.0], [0.0]]),
    )
    for rng, m in (((0.05, 0.15), 1), ((0.25, 0.35), 2)):
        prob = SampledConsensusProblem.create(A, B, [[1.0, 0.0]], G, 2.5, 0.2, rng, 0.7)
        lo, hi = prob.frac_range
        for t in (lo, 0.5 * (lo + hi), hi):
            d = prob.discretization(t)
            ref = discretize_delayed(A, -2.5 * B, 0.2, t, G)
            for f in ("Ad", "B0", "B1", "BT", "Gd"):
                assert np.array_equal(getattr(d, f), getattr(ref, f)), f
            assert (
                d.m == m
                and d.tau == pytest.approx((m - 1) * 0.2 + t, abs=1e-15)
                and d.tau_frac == t
            )
            K = np.array([[0.3, -0.2]])
            md, mr = prob.modes(K, t), closed_loop_modes(ref if m == 1 else d, K, prob.C)
            assert np.array_equal(md.psi1, mr.psi1) and np.array_equal(md.psi2, mr.psi2)
        prob.discretization(hi + 0.5e-12 * 0.2)  # within the rounding allowance
        for bad in (hi + 2e-12 * 0.2, lo - 2e-12 * 0.2):
            with pytest.raises(
                ValueError, match=r"tau_frac = .* lies outside the fractional range"
            ):
                prob.discretization(bad)


def test_problem_tau_grid_and_input_normalisation() -> None:
    """tau_grid spans the closed range (n >= 2); W_c = blkdiag(I_n, diag(s_u) per delayed input)."""
    from consensus_verify.synthesis.sampled_hinf import input_normalisation

    A, B = np.array([[0.0, 1.0], [0.0, -2.0]]), np.array([[0.0, 1.0], [3.0, 0.0]])
    prob = SampledConsensusProblem.create(A, B, np.eye(2), np.eye(2), 2.5, 0.2, (0.25, 0.35), 0.7)
    g = prob.tau_grid(3)
    assert g.tolist() == pytest.approx([0.05, 0.1, 0.15], abs=1e-15) and len(prob.tau_grid(2)) == 2
    with pytest.raises(ValueError, match="n_grid must be >= 2, got 1"):
        prob.tau_grid(1)
    su, Wc = input_normalisation(prob)
    assert su.tolist() == [7.5, 2.5]  # column norms of -2.5 B: 2.5 * 3 and 2.5 * 1
    assert np.array_equal(Wc, np.diag([1.0, 1.0, 7.5, 2.5, 7.5, 2.5]))  # m = 2: two input blocks
    zero = _generic_2d(A, np.array([[0.0, 1.0], [0.0, 1.0]]), 1.0, 0.2, (0.05, 0.15), 0.7)
    with pytest.raises(ValueError, match="B has a zero column"):
        input_normalisation(zero)


def test_problem_uncertain_loop_scales_the_inputs() -> None:
    """uncertain_loop(s_u) is the loop of B_lambda diag(s_u)^-1: B0bar, B1bar, E scale by column, D
    and F(tau) do not."""
    from consensus_verify.uncertainty import delay_uncertainty

    A, B = np.array([[0.0, 1.0], [0.0, -2.0]]), np.array([[0.0], [3.0]])
    prob = SampledConsensusProblem.create(
        A, B, [[1.0, 0.0]], [[1.0], [0.0]], 2.5, 0.2, (0.05, 0.15), 0.7
    )
    plain, scaled = prob.uncertain_loop(), prob.uncertain_loop(np.array([4.0]))
    ref = delay_uncertainty(A, -2.5 * B / 4.0, 0.2, (0.05, 0.15), form="centred")
    assert np.allclose(scaled.unc.B0bar, ref.B0bar, rtol=1e-14, atol=0) and np.allclose(
        scaled.unc.E, ref.E, rtol=1e-14
    )
    assert np.allclose(scaled.unc.B0bar * 4.0, plain.unc.B0bar, rtol=1e-14, atol=1e-300)
    assert np.allclose(scaled.unc.D, plain.unc.D, rtol=1e-14)
    assert scaled.Gtil is not None and plain.Ctil is not None and scaled.dim == plain.dim == 3


def test_check_stabilisable_at_its_boundaries() -> None:
    """PBH: an uncontrollable mode with Re >= -1e-12 is refused (named in the message), one with
    Re < 0 is not; a tiny but real coupling (1e-6) counts as control, 1e-12 does not; the sampled
    pair is refused at a pathological period (T = 2 pi / w: A_d = I, B_T = 0)."""
    B = np.array([[0.0], [1.0]])
    with pytest.raises(ValueError, match=r"uncontrollable modes \[\(1\+0j\)\] with Re >= 0"):
        check_stabilisable(np.diag([1.0, -1.0]), B)
    with pytest.raises(ValueError, match="not stabilisable"):
        check_stabilisable(np.diag([0.0, -1.0]), B)
    check_stabilisable(np.diag([-1e-9, -1.0]), B)  # uncontrollable but stable
    check_stabilisable(np.array([[1.0, 1e-6], [0.0, -1.0]]), B)
    with pytest.raises(ValueError, match="not stabilisable"):
        check_stabilisable(np.array([[1.0, 1e-12], [0.0, -1.0]]), B)
    w = 3.0
    osc = np.array([[0.0, w], [-w, 0.0]])
    check_stabilisable(osc, B, T=1.0)
    with pytest.raises(
        ValueError, match=r"sampled pair \(A_d, B_T\) at T = 2\.094.* \(pathological sampling\)"
    ):
        check_stabilisable(osc, B, T=2 * math.pi / w)
    with pytest.raises(ValueError, match="B must have 2 rows"):
        check_stabilisable(osc, np.ones((3, 1)))


# ---------------------------------------------------------------------------------------------
# the paper's structures (paper.py) on a scalar plant: each solved point re-checked independently
# ---------------------------------------------------------------------------------------------


def _scalar(case: str) -> SampledConsensusProblem:
    """x' = -x + u + xi, y = x, lambda = 1, T = 0.5 (N = 2 in case A): solves take ~0.1 s."""
    rng = (0.1, 0.45) if case == "A" else (0.6, 0.9)
    return SampledConsensusProblem.create(
        [[-1.0]], [[1.0]], [[1.0]], [[1.0]], 1.0, 0.5, rng, 0.6, case=case
    )  # type: ignore[arg-type]


def _paper_margins(
    prob: SampledConsensusProblem,
    K: np.ndarray,
    X: np.ndarray,
    a1: float,
    a2: float,
    gamma: float,
    s: float,
) -> list[float]:
    """-lambda_max of (E.1) in the paper's coordinates [z; zbar], P~ = diag(P, P), P = X^-1, at
    the 21 delays of the certificate and for S2 (assembled here from case_a_modes)."""
    P = np.linalg.inv((X + X.T) / 2)
    Pt = np.kron(np.eye(2), P)
    out = []
    for t in prob.tau_grid(21):
        md = case_a_modes(prob.discretization(t), K, prob.C, coords="paper")
        out.append(-_lmax(pform_inequality(md.psi1, md.Gtil, md.Ctil, Pt, a1**-2, gamma, s)))
    out.append(-_lmax(pform_inequality(md.psi2, md.Gtil, md.Ctil, Pt, a2**-2, gamma, s)))
    return out


@pytest.mark.paper("fan")
def test_paper_theorem_point_satisfies_e1_at_every_delay() -> None:
    """(17R)/(18R) solved below rate 1 at a given gamma: the point's certificate margins are the
    (E.1) margins assembled here (21 delays + S2), all positive (the LMI is Petersen-robust);
    only eq. (16) fails; a fixed gamma leaves less margin than a free one; a gamma too small is
    infeasible and returns no point."""
    prob = _scalar("A")
    a1, a2 = 0.6, 0.9
    res = paper_theorem_lmi(prob, a1, a2, gamma=2.0)
    assert (
        res.status == "optimal"
        and res.K is not None
        and res.X is not None
        and res.certificate is not None
    )
    assert (res.alpha_1, res.alpha_2) == (a1, a2) and res.rate == pytest.approx(
        a1**0.6 * a2**0.4, rel=1e-14
    )
    want = _paper_margins(prob, res.K, res.X, a1, a2, 2.0, prob.T)
    got = [c.margin for c in res.certificate.checks]
    assert got == pytest.approx(want, abs=1e-12) and min(got) > 0
    assert [c.name for c in res.certificate.checks][-1] == "paper S2 (E.1)"
    assert res.certificate.failures() == [
        f for f in res.certificate.failures() if f.startswith("alpha_1^eta")
    ]
    assert len(res.certificate.failures()) == 1 and not res.feasible and len(res.reports) == 2
    assert res.max_margin > 1e-6
    free = paper_theorem_lmi(prob, a1, a2)
    assert (
        free.status == "optimal" and free.max_margin > res.max_margin + 1e-3
    )  # gamma free: more room
    # supply scale given: the certificate uses it (margins recomputed with s = 0.1)
    s01 = paper_theorem_lmi(prob, a1, a2, gamma=2.0, supply_scale=0.1)
    assert s01.K is not None and s01.X is not None and s01.certificate is not None
    assert [c.margin for c in s01.certificate.checks] == pytest.approx(
        _paper_margins(prob, s01.K, s01.X, a1, a2, 2.0, 0.1), abs=1e-12
    )
    small = paper_theorem_lmi(prob, a1, a2, gamma=0.3)
    assert (
        small.status == "infeasible"
        and small.K is None
        and small.X is None
        and small.certificate is None
    )
    assert small.max_margin < 0 and not small.feasible and len(small.reports) == 1


def test_paper_theorem_refuses_bad_input() -> None:
    prob = _scalar("A")
    with pytest.raises(ValueError, match=r"case A \(m = 1\)"):
        paper_theorem_lmi(_scalar("B"), 0.6, 0.9)
    for kw, name in (
        (dict(alpha_1=-0.6), "alpha_1"),
        (dict(alpha_2=0.0), "alpha_2"),
        (dict(gamma=-1.0), "gamma"),
        (dict(supply_scale=0.0), "supply_scale"),
    ):
        args = dict(alpha_1=0.6, alpha_2=0.9) | kw
        with pytest.raises(ValueError, match=f"^{name} must be"):
            paper_theorem_lmi(prob, **args)  # type: ignore[arg-type]


def _theorem2_margins(
    prob: SampledConsensusProblem,
    Kbar: np.ndarray,
    P: np.ndarray,
    a1: float,
    a2: float,
    gamma: float,
    n_grid: int,
) -> list[float]:
    """(E.1) margins of (Kbar, P) at the TRUE Psi1(tau) = H1 + B1 Kbar + Dbar F(tau) Ebar (and S2),
    scaled as documented: P / ||P||, s / ||P||, divided by T."""
    ucl = prob.uncertain_loop()
    pn = float(np.linalg.norm(P, 2))
    out = []
    for t in prob.tau_grid(n_grid):
        psi1 = ucl.H1 + ucl.B1bar @ Kbar + ucl.Dbar @ ucl.unc.F(float(t)) @ ucl.Ebar
        out.append(
            -_lmax(pform_inequality(psi1, ucl.Gtil, ucl.Ctil, P / pn, a1**-2, gamma, prob.T / pn))
            / prob.T
        )
    psi2 = ucl.H2 + ucl.B2bar @ Kbar
    out.append(
        -_lmax(pform_inequality(psi2, ucl.Gtil, ucl.Ctil, P / pn, a2**-2, gamma, prob.T / pn))
        / prob.T
    )
    return out


@pytest.mark.paper("fan")
@pytest.mark.parametrize("structured", [True, False])
def test_paper_theorem2_point_satisfies_e1_at_every_delay(structured: bool) -> None:
    """Theorem 2 as read (case B, scalar plant): the solved (Kbar, P) satisfies (E.1) at the true
    Psi1(tau) of every grid delay, with the certificate's margins equal to those computed here;
    structured=True gives Kbar = [K, 0] exactly; the rate scalar is alpha_1^eta alpha_2^(1-eta)."""
    from consensus_verify.synthesis.sampled_hinf import paper_theorem2_lmi

    prob = _scalar("B")
    a1, a2 = 0.9, 0.95
    res = paper_theorem2_lmi(prob, a1, a2, structured=structured, n_grid=4)
    assert (
        res.status == "optimal"
        and res.Kbar is not None
        and res.P is not None
        and res.certificate is not None
    )
    assert res.gamma is not None and res.max_margin > 1e-6
    want = _theorem2_margins(prob, res.Kbar, res.P, a1, a2, res.gamma, 4)
    got = [c.margin for c in res.certificate.checks]
    assert got == pytest.approx(want, rel=1e-9, abs=1e-12) and min(got) > 0 and len(got) == 5
    rate = dict((nm, v) for nm, v, _, _ in res.certificate.scalars)["alpha_1^eta alpha_2^(1-eta)"]
    assert rate == pytest.approx(a1**0.6 * a2**0.4, rel=1e-14) and not res.certificate.valid
    n = prob.n_states
    ratio = np.linalg.norm(res.Kbar[:, n:], 2) / np.linalg.norm(res.Kbar[:, :n], 2)
    if structured:
        assert np.all(res.Kbar[:, n:] == 0.0) and res.past_input_ratio == 0.0
    else:
        assert res.past_input_ratio == pytest.approx(ratio, rel=1e-12) and ratio > 0.1
    bad = paper_theorem2_lmi(
        prob, 3.0, 3.0, structured=structured, n_grid=4
    )  # a decay factor 1/3 per step
    assert (
        bad.status != "optimal"
        and bad.Kbar is None
        and bad.certificate is None
        and bad.gamma is None
    )
    assert bad.max_margin < 0 and bad.past_input_ratio is None


# ---------------------------------------------------------------------------------------------
# the dilated synthesis (dilated.py): the returned point re-assembled without cvxpy
# ---------------------------------------------------------------------------------------------


def _dilated_lmis(prob: SampledConsensusProblem, sol: object, mode: str) -> list[np.ndarray]:
    """The LMIs of SampledHinfSynthesis (its docstring) at the returned point, assembled in numpy.

    The point is mapped to the input-normalised coordinates (``X_hat = W_c X W_c^T``,
    ``G_hat = W_c G``, ``K_hat = s_u K``), each block written out, then the T-scaling
    ``row_zeta <- (row_zeta - sum_i w_i row_Psi_i) / sqrt(T)`` applied."""
    from consensus_verify.synthesis.sampled_hinf import input_normalisation

    su, Wc = input_normalisation(prob)
    ucl = prob.uncertain_loop(su)
    X, Gm = Wc @ sol.X @ Wc.T, Wc @ sol.G  # type: ignore[attr-defined]
    Kh = su[:, None] * sol.K  # type: ignore[attr-defined]
    eps, g2, s, T = sol.epsilon, sol.gamma**2, prob.T, prob.T  # type: ignore[attr-defined]
    Gt, Ct, Db = ucl.Gtil, ucl.Ctil, ucl.Dbar
    N, q, ny, nr = X.shape[0], Gt.shape[1], Ct.shape[0], ucl.Ebar.shape[0]
    a1 = sol.alpha_1**-2  # type: ignore[attr-defined]

    def lmi(a: float, branches: list[tuple[float, np.ndarray, bool]], dilate: bool) -> np.ndarray:
        V = Gm if dilate else X
        unc = any(u for _, _, u in branches)
        nb = len(branches)
        dim = N + q + nb * N + ny + (nr if unc else 0)
        M = np.zeros((dim, dim))
        M[:N, :N] = a * (Gm + Gm.T - X) if dilate else a * X
        M[N : N + q, N : N + q] = s * g2 * np.eye(q)
        for i, (w, Psi, u) in enumerate(branches):
            o = N + q + i * N
            M[o : o + N, :N] = w * Psi @ V
            M[o : o + N, N : N + q] = w * Gt
            M[o : o + N, o : o + N] = X - (eps * Db @ Db.T if u else 0.0)
        oy = N + q + nb * N
        M[oy : oy + ny, :N] = math.sqrt(s) * Ct @ V
        M[oy : oy + ny, oy : oy + ny] = np.eye(ny)
        if unc:
            w = next(w for w, _, u in branches if u)
            M[oy + ny :, :N] = w * ucl.Ebar_of(Kh) @ V
            M[oy + ny :, oy + ny :] = eps * np.eye(nr)
        M = np.tril(M) + np.tril(M, -1).T  # the lower triangle written above, mirrored
        W = np.eye(dim)
        W[:N, :N] = np.eye(N) / math.sqrt(T)
        for i, (w, _, _) in enumerate(branches):
            W[:N, N + q + i * N : N + q + (i + 1) * N] = -w * np.eye(N) / math.sqrt(T)
        return W @ M @ W.T

    psi1, psi2 = ucl.psi1_nominal(Kh), ucl.psi2(Kh)
    if mode == "MS":
        e = prob.eta
        return [lmi(a1, [(math.sqrt(e), psi1, True), (math.sqrt(1 - e), psi2, False)], True)]
    k_in_psi2 = bool(np.any(ucl.B2bar != 0))
    return [
        lmi(a1, [(1.0, psi1, True)], True),
        lmi(sol.alpha_2**-2, [(1.0, psi2 if k_in_psi2 else ucl.H2, False)], k_in_psi2),
    ]  # type: ignore[attr-defined]


@pytest.mark.parametrize(
    ("case", "mode", "alphas"),
    [("A", "ADS", (1.05, 0.9)), ("B", "ADS", (1.02, 0.95)), ("A", "MS", (1.05, None))],
)
def test_dilated_solution_reassembled_has_the_reported_margin(
    case: str, mode: str, alphas: tuple
) -> None:
    """The returned (K, X, G, epsilon, gamma) satisfy the LMIs of the docstring, re-assembled in
    numpy: every one has lambda_min >= the reported margin, the smallest equals it (the max-margin
    optimum; Clarabel's accuracy ~1e-8 on these O(1) blocks, 1e-6 allowed); P = X^-1; gamma is
    the backed-off gamma_min; G has the zero block G12; and the point passes certify()."""
    prob = _scalar(case)
    bld = SampledHinfSynthesis(prob, mode=mode)  # type: ignore[arg-type]
    sol = bld.solve(*alphas)
    lmins = [_lmin(M) for M in _dilated_lmis(prob, sol, mode)]
    assert min(lmins) == pytest.approx(sol.margin, abs=1e-6) and min(lmins) > bld.mu
    assert all(lm >= sol.margin - 1e-6 for lm in lmins)
    assert np.allclose(sol.P @ sol.X, np.eye(sol.X.shape[0]), atol=1e-9)
    assert np.array_equal(sol.X, sol.X.T) and np.array_equal(sol.P, sol.P.T)
    n = prob.n_states
    assert np.all(sol.G[:n, n:] == 0.0)
    assert (
        sol.gamma == pytest.approx(1.05 * sol.gamma_min, rel=1e-14) and sol.gamma_method == "direct"
    )
    assert (sol.alpha_1, sol.alpha_2) == alphas and sol.epsilon > 0
    assert [r.status for r in sol.reports] == ["optimal", "optimal"]
    # every matrix inequality of the certificate passes (eq. (16) is not asked: rate < 1 here)
    assert all(c.passed for c in bld.certify(sol, n_grid=11).checks)
    # the same LMIs at a gain perturbed by 50 %: the re-assembly sees it (the check can fail)
    sol.K = sol.K * 1.5
    assert min(_lmin(M) for M in _dilated_lmis(prob, sol, mode)) < sol.margin - 1e-4


@pytest.mark.parametrize(
    ("case", "mode", "a"),
    [("A", "ADS", (1.05, 0.9)), ("B", "ADS", (1.02, 0.95)), ("A", "MS", (1.05, None))],
)
def test_dilated_gamma_min_is_the_lmi_boundary(case: str, mode: str, a: tuple) -> None:
    """gamma_min (direct minimisation) is where the max-margin problem at fixed gamma crosses mu:
    1e-4 above it the margin exceeds mu, 1e-4 below it does not (the margin moves by ~2e-5 there,
    Clarabel's accuracy is ~1e-8)."""
    bld = SampledHinfSynthesis(_scalar(case), mode=mode)  # type: ignore[arg-type]
    g_min, how, reports = bld.minimal_gamma(*a)
    assert how == "direct" and len(reports) == 1 and g_min > 0
    assert bld.margin_at(*a, gamma=g_min * (1 + 1e-4)) > bld.mu
    assert bld.margin_at(*a, gamma=g_min * (1 - 1e-4)) <= bld.mu


def test_dilated_bisection_fallback_agrees_with_the_direct_minimum(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The bisection fallback (taken when the direct minimisation is inaccurate) finds the direct
    gamma_min to its relative tolerance 1e-4 (plus the solvers' ~1e-6); infeasible rates raise."""
    prob = _scalar("A")
    bld = SampledHinfSynthesis(prob)
    a = (1.05, 0.9)
    g_min, _, _ = bld.minimal_gamma(*a)
    assert bld.feasible(*a) and not bld.feasible(3.0, 0.9)
    from consensus_verify.synthesis.sampled_hinf import dilated

    real = dilated.SampledHinfSynthesis._solve

    def inaccurate(
        self: SampledHinfSynthesis, prob_: object, what: str, solver: str | None = None
    ) -> object:
        if prob_ is self._p_gamma:
            raise SynthesisError(
                "minimise gamma^2: solver CLARABEL returned status 'optimal_inaccurate'"
            )
        return real(self, prob_, what, solver)

    monkeypatch.setattr(dilated.SampledHinfSynthesis, "_solve", inaccurate)
    g_bis, how_b, rep_b = bld.minimal_gamma(*a)
    assert how_b == "bisection" and rep_b == []
    assert g_bis >= g_min * (1 - 1e-6) and g_bis <= g_min * (1 + 2e-4)
    sol = bld.solve(*a)
    assert sol.gamma_method == "bisection" and sol.gamma == pytest.approx(1.05 * g_bis, rel=1e-12)
    with pytest.raises(
        InfeasibleError, match=r"no margin at these rates \(t\* = .*\); this does not show"
    ):
        bld.minimal_gamma(3.0, 0.9)


def test_dilated_builder_refuses_bad_input() -> None:
    """Every option is validated before anything is built, the message naming it."""
    prob = _scalar("A")
    with pytest.raises(ValueError, match="problem must be a SampledConsensusProblem, got dict"):
        SampledHinfSynthesis({})  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="mode must be 'ADS' or 'MS', got 'XX'"):
        SampledHinfSynthesis(prob, mode="XX")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="gamma_backoff must be >= 1, got 0.9"):
        SampledHinfSynthesis(prob, gamma_backoff=0.9)
    for kw, name in (
        (dict(margin=0.0), "margin"),
        (dict(supply_scale=-1.0), "supply_scale"),
        (dict(gamma_backoff=-1.0), "gamma_backoff"),
    ):
        with pytest.raises(ValueError, match=f"^{name} must be"):
            SampledHinfSynthesis(prob, **kw)  # type: ignore[arg-type]
    unstab = _generic_2d(np.diag([1.0, -1.0]), [[0.0], [1.0]], 1.0, 0.1, (0.0, 0.1), 0.9)
    with pytest.raises(ValueError, match="not stabilisable"):
        SampledHinfSynthesis(unstab)
    bld = SampledHinfSynthesis(prob)
    with pytest.raises(ValueError, match="alpha_2 is required for mode='ADS'"):
        bld.solve(1.05)
    with pytest.raises(ValueError, match="^alpha_1 must be"):
        bld.solve(-1.05, 0.9)
    with pytest.raises(ValueError, match="^alpha_2 must be"):
        bld.margin_at(1.05, 0.0)
    with pytest.raises(ValueError, match="^gamma must be"):
        bld.margin_at(1.05, 0.9, gamma=-2.0)
    ms = SampledHinfSynthesis(prob, mode="MS")
    with pytest.raises(ValueError, match="mode='MS' has one rate alpha_ms; pass alpha_2=None"):
        ms.solve(1.05, 0.9)


def test_dilated_options_scale_and_backoff() -> None:
    """gamma_backoff sets gamma = backoff gamma_min; the exact rescalings (inputs, T rows) change
    neither the feasible rates nor gamma_min beyond the margin's effect (mu = 1e-6 in scaled
    units: 1e-3 relative here); a larger supply scale is the same inequality with P scaled, so
    gamma_min is unchanged too."""
    prob = _scalar("A")
    a = (1.05, 0.9)
    base = SampledHinfSynthesis(prob, gamma_backoff=1.2).solve(*a)
    assert base.gamma == pytest.approx(1.2 * base.gamma_min, rel=1e-14)
    for kw in (dict(scale_inputs=False), dict(t_scale=False), dict(supply_scale=0.05)):
        other = SampledHinfSynthesis(prob, **kw).solve(*a)  # type: ignore[arg-type]
        assert other.gamma_min == pytest.approx(base.gamma_min, rel=1e-3), kw
    cap = SampledHinfSynthesis(prob, gamma_cap=0.1 * base.gamma_min)
    assert not cap.feasible(*a) and SampledHinfSynthesis(prob).feasible(*a)


def test_dilated_cross_check_reports_the_second_solver() -> None:
    """cross_check solves the max-margin problem with another solver and reports its status and
    margin (SCS: first-order, ~1e-4 accuracy); it does not change the Clarabel solution."""
    prob = _scalar("A")
    bld = SampledHinfSynthesis(prob)
    sol = bld.solve(1.05, 0.9)
    rep = bld.cross_check(1.05, 0.9, sol.gamma, solver="SCS")
    assert rep.solver == "SCS" and rep.status in ("optimal", "optimal_inaccurate")
    assert rep.value == pytest.approx(sol.margin, abs=1e-3)
    rep2 = bld.cross_check(1.05, 0.9, sol.gamma, solver="NO_SUCH_SOLVER")
    assert rep2.solver == "NO_SUCH_SOLVER"


def test_synthesize_case_a_and_b_pass_their_options_through() -> None:
    """synthesize_case_a/b build the problem (case checked, form and form_options kept) and pass
    alphas, mode and the builder/search options on: the certified result on the scalar plant has
    the requested rates, n_grid delays in its certificate and gamma = gamma_backoff gamma_min."""
    from consensus_verify.synthesis.sampled_hinf import synthesize_case_a, synthesize_case_b

    data = ([[-1.0]], [[1.0]], [[1.0]], [[1.0]], 1.0, 0.5)
    ra = synthesize_case_a(
        *data, (0.1, 0.45), 0.6, alphas=(1.3, 0.95), n_grid=5, gamma_backoff=1.2, form="generic"
    )
    assert (ra.alpha_1, ra.alpha_2, ra.m, ra.mode) == (1.3, 0.95, 1, "ADS") and ra.certificate.valid
    assert (
        ra.problem.form == "generic"
        and ra.problem.tau_range == (0.1, 0.45)
        and ra.problem.eta == 0.6
    )
    assert sum(c.name.startswith("S1 dissipation") for c in ra.certificate.checks) == 5
    assert ra.gamma == pytest.approx(1.2 * ra.gamma_min, rel=1e-14)
    rb = synthesize_case_b(
        *data,
        (0.6, 0.9),
        0.6,
        alphas=1.02,
        mode="MS",
        n_grid=4,
        form_options={"zero_eigenvalues": "centred"},
    )
    assert (rb.alpha_1, rb.alpha_2, rb.m, rb.mode) == (1.02, None, 2, "MS") and rb.certificate.valid
    assert rb.problem.form_options == {
        "zero_eigenvalues": "centred"
    } and rb.problem.frac_range == pytest.approx((0.1, 0.4))
    assert sum(c.name.startswith("mean-square dissipation") for c in rb.certificate.checks) == 4
    assert rb.gamma == pytest.approx(1.05 * rb.gamma_min, rel=1e-14)
    assert rb.ms_radius is not None and rb.ms_radius < 1 and "MS m=2" in rb.summary()


def test_paper_structure_obstruction_refusals_and_delays() -> None:
    """The obstruction refuses a P that is not positive definite and case B, and evaluates S1 at the
    delays given (the worst ratio kept: a longer list never lowers it)."""
    prob = _scalar("A")
    K = np.array([[0.4]])
    with pytest.raises(ValueError, match="P must be symmetric positive definite"):
        paper_structure_obstruction(np.array([[-1.0]]), K, prob)
    with pytest.raises(ValueError, match="P must be 1x1"):
        paper_structure_obstruction(np.eye(2), K, prob)
    with pytest.raises(ValueError, match="K must have 1 columns"):
        paper_structure_obstruction(np.eye(1), np.array([[0.4, 0.0]]), prob)
    with pytest.raises(ValueError, match=r"case A \(eqs\. \(10\), \(11\)\)"):
        paper_structure_obstruction(np.eye(1), K, _scalar("B"))
    lo, hi = prob.frac_range
    one = paper_structure_obstruction(np.eye(1) * 2.0, K, prob, taus=[lo])
    many = paper_structure_obstruction(np.eye(1) * 2.0, K, prob, taus=[lo, 0.3, hi])
    assert many.ratio_1 >= one.ratio_1 and many.holds and one.holds
    # scalar z, P = p: the witness [1; 0] has ratio (Psi11^2 p + p) / p = Psi11^2 + 1 at that delay
    md = case_a_modes(prob.discretization(lo), K, coords="paper")
    assert one.ratio_1 == pytest.approx(md.psi1[0, 0] ** 2 + 1.0, rel=1e-12)
    assert one.min_ratio_1 == pytest.approx(md.psi1[0, 0] ** 2 + 1.0, rel=1e-12)
    assert one.alpha1_bound == pytest.approx(one.ratio_1**-0.5, rel=1e-14)
    assert one.rate_bound == pytest.approx(one.alpha1_bound**0.6 * one.alpha2_bound**0.4, rel=1e-14)
    assert one.witness_2_null is None and one.ratio_2_null is None  # K = 0.4 has no null space


def test_dilated_solve_refuses_a_point_without_margin(monkeypatch: pytest.MonkeyPatch) -> None:
    """solve() re-solves at gamma = backoff * max(gamma_min, 1e-6); where that gamma leaves no
    margin (here: a gamma_min far below the true one, handed in by a stand-in) it raises
    InfeasibleError naming the margin, the gamma and the backoff -- never a point without margin."""
    bld = SampledHinfSynthesis(_scalar("A"))
    monkeypatch.setattr(bld, "minimal_gamma", lambda a1, a2=None: (0.0, "direct", []))
    with pytest.raises(
        InfeasibleError,
        match=r"margin -.* <= 1\.0e-06 at gamma = 1\.05e-06 \(backoff 1\.05\); this does not",
    ):
        bld.solve(1.05, 0.9)
    monkeypatch.setattr(bld, "minimal_gamma", lambda a1, a2=None: (0.01, "direct", []))
    with pytest.raises(InfeasibleError, match=r"at gamma = 0\.0105 \(backoff 1\.05\)"):
        bld.solve(1.05, 0.9)


def _paper_17r_18r(
    prob: SampledConsensusProblem,
    K: np.ndarray,
    X: np.ndarray,
    a1: float,
    a2: float,
    gamma: float,
) -> object:
    """eps -> [-(17R), -(18R)] (T-scaled) at Y = K X, written out from paper_theorem_lmi's docstring."""
    from consensus_verify.sampled import discretize_delayed
    from consensus_verify.uncertainty import delay_uncertainty

    n, T, s = prob.n_states, prob.T, prob.T
    unc = delay_uncertainty(
        prob.A, prob.B_lambda, T, prob.frac_range, form=prob.form, **prob.form_options
    )  # type: ignore[arg-type]
    d0 = discretize_delayed(prob.A, prob.B_lambda, T, 0.0, prob.G)
    Y = K @ X
    Z = np.zeros
    Xt = np.kron(np.eye(2), X)
    Gt = np.vstack([d0.Gd, Z((n, d0.Gd.shape[1]))])
    Ct = np.hstack([prob.C, Z((prob.C.shape[0], n))])
    Hh = np.vstack([unc.D, Z((n, unc.D.shape[1]))])
    N, q, ny, r = 2 * n, Gt.shape[1], Ct.shape[0], unc.E.shape[0]
    P1X = np.block([[d0.Ad @ X + unc.B0bar @ Y, unc.B1bar @ Y], [X, Z((n, n))]])
    P2X = np.block([[d0.Ad @ X, d0.BT @ Y], [Z((n, n)), X]])
    Nh = np.hstack([unc.E @ Y, -unc.E @ Y])
    rs = math.sqrt(s)

    def at(eps: float) -> list[np.ndarray]:
        return [_scaled(M17(eps)), _scaled(M18)]

    def _scaled(M: np.ndarray) -> np.ndarray:
        W = np.eye(M.shape[0])
        W[:N, N + q : 2 * N + q] = -np.eye(N)
        W[:N] /= math.sqrt(T)
        return -(W @ M @ W.T)

    def M17(eps: float) -> np.ndarray:
        return np.block([
        [-(a1**-2) * Xt, Z((N, q)), P1X.T, rs * Xt @ Ct.T, Nh.T],
        [Z((q, N)), -s * gamma**2 * np.eye(q), Gt.T, Z((q, ny)), Z((q, r))],
        [P1X, Gt, -Xt + eps * Hh @ Hh.T, Z((N, ny)), Z((N, r))],
        [rs * Ct @ Xt, Z((ny, q)), Z((ny, N)), -np.eye(ny), Z((ny, r))],
        [Nh, Z((r, q)), Z((r, N)), Z((r, ny)), -eps * np.eye(r)],
    ])  # fmt: skip

    M18 = np.block([
        [-(a2**-2) * Xt, Z((N, q)), P2X.T, rs * Xt @ Ct.T],
        [Z((q, N)), -s * gamma**2 * np.eye(q), Gt.T, Z((q, ny))],
        [P2X, Gt, -Xt, Z((N, ny))],
        [rs * Ct @ Xt, Z((ny, q)), Z((ny, N)), -np.eye(ny)],
    ])  # fmt: skip
    return at


@pytest.mark.paper("fan")
def test_paper_theorem_point_satisfies_the_lmis_and_bounds_the_max_margin() -> None:
    """The feasibility point (K, X) of (17R)/(18R) at a given gamma, with the best multiplier eps
    (a scalar search here), has margin >= the strictness margin 1e-6 in the LMIs written out from
    the docstring; no point beats the maximum margin the function reports (solver accuracy 1e-7)."""
    import scipy.optimize

    prob = _scalar("A")
    a1, a2, g = 0.6, 0.9, 2.0
    res = paper_theorem_lmi(prob, a1, a2, gamma=g)
    assert res.K is not None and res.X is not None
    lmis = _paper_17r_18r(prob, res.K, res.X, a1, a2, g)

    def neg_t(le: float) -> float:
        return -min(_lmin(M) for M in lmis(math.exp(le)))  # type: ignore[operator]

    best = scipy.optimize.minimize_scalar(
        neg_t, bounds=(-20.0, 20.0), method="bounded", options={"xatol": 1e-8}
    )
    t_point = -float(best.fun)
    assert 1e-6 - 1e-8 <= t_point <= res.max_margin + 1e-7


@pytest.mark.paper("fan")
def test_paper_theorem_uses_the_problem_decomposition_options() -> None:
    """paper_theorem_lmi builds F(tau) with the problem's form and form_options: the paper's form on
    an integrator needs zero_eigenvalues='centred' (refused without it), and the solved point
    satisfies the LMIs assembled with that decomposition."""
    import scipy.optimize

    from consensus_verify.uncertainty import delay_uncertainty

    args = ([[0.0]], [[1.0]], [[1.0]], [[1.0]], 1.0, 0.5, (0.1, 0.45), 0.6)
    prob = SampledConsensusProblem.create(
        *args, form="paper", form_options={"zero_eigenvalues": "centred"}
    )
    with pytest.raises(ValueError):
        delay_uncertainty(prob.A, prob.B_lambda, prob.T, prob.frac_range, form="paper")
    res = paper_theorem_lmi(prob, 0.6, 0.9, gamma=10.0)
    assert res.status == "optimal" and res.K is not None and res.X is not None
    lmis = _paper_17r_18r(prob, res.K, res.X, 0.6, 0.9, 10.0)
    best = scipy.optimize.minimize_scalar(
        lambda le: -min(_lmin(M) for M in lmis(math.exp(le))),  # type: ignore[operator]
        bounds=(-20.0, 20.0), method="bounded", options={"xatol": 1e-8},
    )  # fmt: skip
    assert 1e-6 - 1e-8 <= -float(best.fun) <= res.max_margin + 1e-7
