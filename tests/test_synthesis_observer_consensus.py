"""Tests for consensus_verify.synthesis.observer_consensus (Arsal et al. (2024), Thms 1-2)."""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import HealthCheck, find, given, settings
from hypothesis import strategies as st
from scipy.signal import place_poles

from consensus_verify import graphs
from consensus_verify.certificate import InfeasibleError, SolveReport, SynthesisError
from consensus_verify.synthesis.observer_consensus import (
    ControllerLMIData,
    analyze_observer_gain,
    bounded_real_certificate,
    certify_observer_gain,
    check_condition14,
    check_condition15,
    check_observable,
    check_theorem1,
    condition14_matrix,
    condition15_matrix,
    consensus_spectral_abscissa,
    controller_lmi_obstruction,
    factor_consensus_gain,
    hinf_norm,
    hinf_norm_peak,
    lmi44_matrix,
    lmi45_matrix,
    lmi45_schur_complement,
    synthesize_controller,
    synthesize_observer,
    theorem1_constants,
)
from consensus_verify.testing.strategies import digraphs, plants

# Expensive properties (one or more LMI solves per example) scale from the profile.
LMI_EXAMPLES = max(3, settings().max_examples // 10)

# Sign comparisons of congruent matrices: congruence preserves inertia exactly, but
# the eigenvalues computed for the two sides differ in magnitude (by up to
# ||S||^2 here, S with entries O(1)) and by round-off ~1e-13 relative to the entries.
# Examples whose extreme eigenvalue is within 1e-8 of zero (relative to the matrix
# norm) are not sign-decidable in floating point and are skipped.
SIGN_RTOL = 1e-8

I3, Z3 = np.eye(3), np.zeros((3, 3))
AUV_A = np.block([[Z3, I3], [Z3, Z3]])
AUV_B = np.vstack([Z3, I3])
AUV_H = AUV_B.copy()
AUV_C = np.hstack([I3, Z3])


def _lmax(M: np.ndarray) -> float:
    return float(np.linalg.eigvalsh((M + M.T) / 2)[-1])


def _decidable(M: np.ndarray) -> bool:
    return abs(_lmax(M)) > SIGN_RTOL * max(1.0, float(np.linalg.norm(M, 2)))


def _sweep_sigma_max(A: np.ndarray, B: np.ndarray, w: np.ndarray) -> float:
    """max over the grid w of sigma_max((j w I - A)^-1 B): an independent lower bound of the H-inf norm
    (one batched solve and SVD over the whole grid)."""
    n = A.shape[0]
    G = np.linalg.solve(
        1j * w[:, None, None] * np.eye(n) - A, np.broadcast_to(B, (w.size, *B.shape))
    )
    return float(np.linalg.svd(G, compute_uv=False)[:, 0].max())


def _spd(draw: st.DrawFn, n: int, lo: float = 0.2, hi: float = 3.0) -> np.ndarray:
    """A symmetric positive definite matrix with eigenvalues in [lo, hi], from small data."""
    vals = draw(st.lists(st.floats(lo, hi), min_size=n, max_size=n))
    seed = draw(st.integers(0, 2**16))
    Qm, _ = np.linalg.qr(np.random.default_rng(seed).standard_normal((n, n)))
    return Qm @ np.diag(vals) @ Qm.T


def _matrix(draw: st.DrawFn, rows: int, cols: int, scale: float = 1.0) -> np.ndarray:
    seed = draw(st.integers(0, 2**16))
    return scale * np.random.default_rng(seed).standard_normal((rows, cols))


@st.composite
def controller_data(draw: st.DrawFn) -> tuple:
    """Random (A, B, H, S, theta_bar, data) for the (15)/(45) equivalences."""
    n = draw(st.integers(1, 4))
    m = draw(st.integers(1, 3))
    q = draw(st.integers(1, 3))
    shift = draw(st.floats(0.0, 6.0))
    A = _matrix(draw, n, n) - shift * np.eye(n)
    B = _matrix(draw, n, q)
    H = _matrix(draw, n, m, 0.5)
    S = _spd(draw, n)
    tb = draw(st.floats(0.1, 10.0))
    zM = draw(st.floats(0.1, 1.0))
    zm = draw(st.floats(0.05, 1.0)) * zM
    data = ControllerLMIData(
        kappa=draw(st.floats(0.0, 5.0)),
        zeta_max=zM,
        zeta_min=zm,
        Lambda=draw(st.floats(0.0, 2.0)),
        U=draw(st.floats(0.0, 2.0)),
    )
    return A, B, H, S, tb, data


# ------------------------------------------------------------------ (15) <-> (45)


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@given(controller_data())
def test_lmi45_congruence_form_equivalent_to_15(case: tuple) -> None:
    """(45) in congruence form < 0 iff (15) holds with P = S^-1, theta = 1/thetabar (Schur + congruence)."""
    A, B, H, S, tb, d = case
    M45 = lmi45_matrix(A, B, H, S, tb, d, form="congruence")
    P = np.linalg.inv(S)
    M15 = condition15_matrix(A, B, H, P, d) + np.eye(A.shape[0]) / tb
    Sc = lmi45_schur_complement(A, B, H, S, tb, d, form="congruence")
    # the Schur complement is exactly the congruence S (LHS(15) + theta I) S
    np.testing.assert_allclose(Sc, S @ M15 @ S, atol=1e-10 * max(1.0, np.abs(Sc).max()))
    if not (_decidable(M45) and _decidable(M15)):
        return
    assert (_lmax(M45) < 0) == (_lmax(M15) < 0)


#: The shrunk witness (kept readable) that the printed (45) is NOT equivalent to (15):
#: n = m = q = 1, A = -1, B = 0, H = 1, zeta_M = zeta_m = 1/2, Lambda = 0, U = 1,
#: kappa = 0, S = 2, thetabar = 4.  Printed Schur complement:
#: 2(-1)(2) + 0.25 + 1/0.5 + 4/4 = -0.75 < 0, but (15) at P = 1/2:
#: congruence Schur complement -4 + 0.5 + 4/0.5 + 1 = 5.5 > 0.
PRINTED_WITNESS = dict(
    A=[[-1.0]], B=[[0.0]], H=[[1.0]], S=[[2.0]], theta_bar=4.0,
    data=ControllerLMIData(kappa=0.0, zeta_max=0.5, zeta_min=0.5, Lambda=0.0, U=1.0),
)  # fmt: skip


def _printed_disagrees(case: tuple) -> bool:
    A, B, H, S, tb, d = case
    Mp = lmi45_matrix(A, B, H, S, tb, d, form="printed")
    M15 = condition15_matrix(A, B, H, np.linalg.inv(S), d) + np.eye(A.shape[0]) / tb
    if not (_decidable(Mp) and _decidable(M15)):
        return False
    return (_lmax(Mp) < 0) != (_lmax(M15) < 0)


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
def test_printed_lmi45_not_equivalent_to_15_search() -> None:
    """The printed (45) is not equivalent to (15): hypothesis finds S where they disagree."""
    found = find(
        controller_data(),
        _printed_disagrees,
        settings=settings(
            database=None, max_examples=3000, derandomize=True,
            suppress_health_check=[HealthCheck.too_slow],
        ),
    )  # fmt: skip
    assert _printed_disagrees(found)


@pytest.mark.paper("arsal2024")
def test_printed_lmi45_witness() -> None:
    """Printed (45) holds at S = 2, thetabar = 4 (scalar example) while (15) fails at P = 1/2."""
    w = PRINTED_WITNESS
    A, B, H, S, tb, d = w["A"], w["B"], w["H"], w["S"], w["theta_bar"], w["data"]
    Sc_p = lmi45_schur_complement(A, B, H, S, tb, d, form="printed")
    Sc_c = lmi45_schur_complement(A, B, H, S, tb, d, form="congruence")
    assert Sc_p[0, 0] == pytest.approx(-0.75, abs=1e-14)
    assert Sc_c[0, 0] == pytest.approx(5.5, abs=1e-14)
    assert _lmax(lmi45_matrix(A, B, H, S, tb, d, form="printed")) < 0
    c15 = check_condition15(A, B, H, [[0.5]], 1.0 / tb, d)
    assert not c15.valid
    assert c15.checks[0].extreme_eigenvalue == pytest.approx(5.5 / 4, abs=1e-14)
    # and the converse direction: a = -2, S = 1/2, thetabar = 1 satisfies (15) but not printed (45)
    Sc_p2 = lmi45_schur_complement([[-2.0]], B, H, [[0.5]], 1.0, d, form="printed")
    Sc_c2 = lmi45_schur_complement([[-2.0]], B, H, [[0.5]], 1.0, d, form="congruence")
    assert Sc_p2[0, 0] == pytest.approx(0.5, abs=1e-14) and Sc_c2[0, 0] == pytest.approx(
        -0.75, abs=1e-14
    )


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@given(controller_data())
def test_printed_lmi45_schur(case: tuple) -> None:
    """Printed (45) < 0 iff Phi + zeta_M^2 H H^T + U^2/zeta_m I + theta S^2 < 0 (its Schur complement)."""
    A, B, H, S, tb, d = case
    M = lmi45_matrix(A, B, H, S, tb, d, form="printed")
    Sc = lmi45_schur_complement(A, B, H, S, tb, d, form="printed")
    if not (_decidable(M) and _decidable(Sc)):
        return
    assert (_lmax(M) < 0) == (_lmax(Sc) < 0)


# ------------------------------------------------------------------ (14) <-> (44)


@st.composite
def observer_data(draw: st.DrawFn) -> tuple:
    n = draw(st.integers(1, 4))
    r = draw(st.integers(1, 2))
    m = draw(st.integers(1, 2))
    A = _matrix(draw, n, n)
    C = _matrix(draw, r, n)
    H = _matrix(draw, n, m)
    L = _matrix(draw, n, r)
    G = _spd(draw, n)
    Q = _spd(draw, n, 0.1, 2.0)
    eps = draw(st.floats(0.05, 5.0))
    U = draw(st.floats(0.0, 2.0))
    return A, C, H, L, G, Q, eps, U


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@given(observer_data())
def test_lmi44_equals_condition14(case: tuple) -> None:
    """(44) with Y = Gamma L_ob is (14) entry by entry, so one holds exactly when the other does."""
    A, C, H, L, G, Q, eps, U = case
    M14 = condition14_matrix(A, C, H, L, G, Q, eps, U)
    M44 = lmi44_matrix(A, C, H, G, G @ L, Q, eps, U)
    np.testing.assert_allclose(M44, M14, atol=1e-12 * max(1.0, np.abs(M14).max()))
    cert = check_condition14(A, C, H, L, G, Q, eps, U, require_q_above_identity=False)
    assert cert.checks[0].passed == (_lmax(M44) < -cert.checks[0].tol)


# ------------------------------------------------------------------ observer synthesis


def _observable_H(draw: st.DrawFn, n: int) -> np.ndarray:
    m = draw(st.integers(1, 2))
    return _matrix(draw, n, m, 0.5)


def _kalman_gain(A: np.ndarray, C: np.ndarray) -> np.ndarray:
    """A well-conditioned stabilising observer gain (dual LQR / Kalman, unit weights)."""
    X = sla.solve_continuous_are(A.T, C.T, np.eye(A.shape[0]), np.eye(C.shape[0]))
    return X @ C.T


def _placed_gain(A: np.ndarray, C: np.ndarray) -> np.ndarray:
    """A pole-placement observer gain (poles -1, -1.7, ...): often large and badly conditioned.

    place_poles refuses some multi-output placements (its rank conditions); then a
    high-gain (10x) Kalman gain stands in, also a stabilising but large gain.
    """
    try:
        return place_poles(A.T, C.T, -1.0 - np.arange(A.shape[0]) * 0.7).gain_matrix.T
    except ValueError:
        return 10.0 * _kalman_gain(A, C)


@st.composite
def observer_problems(draw: st.DrawFn, gain: str = "kalman") -> tuple:
    """Observable (A, C), an H, a stabilising L0 and U = frac * U_sup(L0) (so (44) is feasible)."""
    A, _, C = draw(plants(min_states=1, max_states=4, max_outputs=2, observable=True))
    H = _observable_H(draw, A.shape[0])
    L0 = _kalman_gain(A, C) if gain == "kalman" else _placed_gain(A, C)
    an = analyze_observer_gain(A, C, H, L0)
    frac = draw(st.floats(0.05, 0.999 if gain == "placed" else 0.9))
    return A, C, H, L0, an, frac * an.U_sup


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@settings(max_examples=LMI_EXAMPLES)
@given(observer_problems())
def test_observer_synthesis_certified(case: tuple) -> None:
    """(44) synthesis on random observable plants gives L_ob passing (14) with Q > I; perturbed, it fails."""
    A, C, H, _, _, U = case
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        design = synthesize_observer(A, C, H, U)
    assert design.certificate.valid
    assert any("Q - I" in c.name for c in design.certificate.checks)
    re_cert = check_condition14(A, C, H, design.L_ob, design.Gamma, design.Q, design.eps, U)
    assert re_cert.valid and re_cert.min_margin == pytest.approx(design.certificate.min_margin)
    assert np.max(np.linalg.eigvals(A - design.L_ob @ C).real) < 0
    # perturb Q by c I with c = 1 - lambda_min(top block of (14)): then [x; 0]^T (14) [x; 0] >= 1
    # for the unit vector x of that lambda_min, so (14) fails (and Q stays > 0).
    M = condition14_matrix(A, C, H, design.L_ob, design.Gamma, design.Q, design.eps, U)
    n = A.shape[0]
    c = 1.0 - float(np.linalg.eigvalsh(M[:n, :n])[0])
    bad = check_condition14(
        A, C, H, design.L_ob, design.Gamma, design.Q + c * np.eye(n), design.eps, U
    )
    assert not bad.valid and not bad.checks[0].passed


def test_observer_synthesis_auv_and_objective() -> None:
    """AUV plant: (44) is feasible at U = 0.45 and the min ||Y||_F gain is Hurwitz and block-diagonal per axis."""
    d = synthesize_observer(AUV_A, AUV_C, AUV_H, 0.45)
    assert d.certificate.valid
    # the problem is invariant under rotations of the 3 axes, so the min-norm
    # solution is L_ob = [l1 I; l2 I] up to solver accuracy (1e-5 relative).
    l1, l2 = d.L_ob[0, 0], d.L_ob[3, 0]
    np.testing.assert_allclose(d.L_ob, np.vstack([l1 * I3, l2 * I3]), atol=1e-5 * l1)
    feas = synthesize_observer(AUV_A, AUV_C, AUV_H, 0.45, objective="feasibility", gamma_lower=None)
    assert feas.certificate.valid
    only_pos = synthesize_observer(AUV_A, AUV_C, AUV_H, 0.45, q_lower=1e-3)
    assert only_pos.certificate.valid
    assert not any("Q - I" in c.name for c in only_pos.certificate.checks)


def test_unstated_q_above_identity_flagged() -> None:
    """A (14) solution with 0 < Q < I passes the stated conditions but fails the flagged Q > I check."""
    d = synthesize_observer(AUV_A, AUV_C, AUV_H, 0.45)
    Qs = 0.5 * np.eye(6)  # decreasing Q keeps (14) < 0
    cert = check_condition14(AUV_A, AUV_C, AUV_H, d.L_ob, d.Gamma, Qs, d.eps, 0.45)
    failed = cert.failures()
    assert not cert.valid and len(failed) == 1 and "Q - I" in failed[0]
    stated = check_condition14(
        AUV_A, AUV_C, AUV_H, d.L_ob, d.Gamma, Qs, d.eps, 0.45, require_q_above_identity=False
    )
    assert stated.valid


# ------------------------------------------------------------------ H-inf, bounded real


@st.composite
def stable_systems(draw: st.DrawFn) -> tuple:
    A, B, C = draw(
        plants(min_states=1, max_states=4, max_inputs=2, max_outputs=2, stability="stable")
    )
    return A, B, C


@pytest.mark.properties
@given(stable_systems())
def test_hinf_norm_vs_frequency_sweep(sys: tuple) -> None:
    """||G||_inf from the Hamiltonian iteration >= every swept sigma_max(G(jw)), and is attained."""
    A, B, C = sys
    g, w = hinf_norm_peak(A, B, C)
    ws = np.concatenate([[0.0], np.logspace(-3, 3, 600)])
    n = A.shape[0]
    sweep = max(
        np.linalg.svd(C @ np.linalg.solve(1j * x * np.eye(n) - A, B), compute_uv=False)[0]
        for x in ws
    )
    # the sweep is a lower bound; the returned value is within 2e-10 relative of the norm.
    # Absolute slack 1e-12 ||B|| ||C||: a G that vanishes identically evaluates to
    # round-off (~1e-16), which is not ordered (the plants' similarity cond <= 8.4).
    assert sweep <= g * (1 + 1e-8) + 1e-12 * max(1.0, np.linalg.norm(B) * np.linalg.norm(C))
    at_peak = np.linalg.svd(C @ np.linalg.solve(1j * w * np.eye(n) - A, B), compute_uv=False)[0]
    assert at_peak == pytest.approx(g, rel=1e-12)


@pytest.mark.properties
@given(stable_systems())
def test_hinf_norm_vs_python_control(sys: tuple) -> None:
    """Agrees with python-control's norm(sys, 'inf') (square systems: padded with zero columns/rows)."""
    import control

    A, B, C = sys
    k = max(B.shape[1], C.shape[0])
    Bp = np.hstack([B, np.zeros((A.shape[0], k - B.shape[1]))])
    Cp = np.vstack([C, np.zeros((k - C.shape[0], A.shape[0]))])
    mine = hinf_norm(A, B, C)
    if mine == 0.0:  # G == 0: python-control's bisection divides by its lower bound 0
        markov = [C @ np.linalg.matrix_power(A, j) @ B for j in range(A.shape[0])]
        assert all(np.allclose(Mj, 0.0, atol=1e-12) for Mj in markov)  # round-off only
        return
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = control.norm(control.ss(A, Bp, Cp, np.zeros((k, k))), p="inf", tol=1e-10)
    # python-control bisects to relative 1e-10 with isclose-based axis detection
    assert mine == pytest.approx(ref, rel=1e-6)


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@settings(max_examples=max(2, settings().max_examples // 20))
@given(observer_problems())
def test_condition14_feasible_iff_U_below_hinf_bound(case: tuple) -> None:
    """(14) with L_ob fixed is feasible iff U ||(sI - A_c)^-1 H||_inf < 1: LMI bisection on U agrees."""
    A, C, H, L0, an, _ = case

    def feasible(U: float) -> bool:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                certify_observer_gain(A, C, H, L0, U, precheck=False)
            return True
        except SynthesisError:  # includes InfeasibleError and inaccurate solves
            return False

    lo, hi = 0.0, 2.0 * an.U_sup
    for _ in range(12):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if feasible(mid) else (lo, mid)
    # 12 halvings of [0, 2 U_sup] resolve 2^-11 U_sup = 4.9e-4 U_sup; the LMI margin
    # (1e-6 with Q >= 1.001 I) moves the numerical boundary by far less for these
    # well-conditioned (Kalman) gains, so the bracket must contain U_sup to 1e-3.
    assert lo <= an.U_sup * (1 + 1e-6) and hi >= an.U_sup * (1 - 1e-3)
    assert hi - lo <= 2.0 * an.U_sup / 2**12 * (1 + 1e-9)


@pytest.mark.paper("arsal2024")
def test_condition14_bisection_auv_published() -> None:
    """Published L_ob: LMI bisection on U for (14) stops at 1/||(sI-A_c)^-1 H||_inf (frequency sweep here)."""
    Ac = AUV_A - PUBLISHED_LOB @ AUV_C
    w = np.linspace(0.0, 5.0, 50001)  # the peak lies near the imaginary part of eig(A_c), ~1 rad/s
    sweep = _sweep_sigma_max(Ac, AUV_H, w)
    u_sup = 1.0 / sweep  # grid step 1e-4 at a smooth peak: relative error ~1e-8
    lo, hi = 0.3, 0.9
    for _ in range(12):
        mid = (lo + hi) / 2
        try:
            certify_observer_gain(AUV_A, AUV_C, AUV_H, PUBLISHED_LOB, mid, precheck=False)
            lo = mid
        except SynthesisError:
            hi = mid
    # bracket width 0.6 / 2^12 = 1.5e-4; the LMI margin (1e-6) moves the boundary far less
    assert lo <= u_sup * (1 + 1e-6) and hi >= u_sup * (1 - 2e-4) and hi - lo < 1.5e-4


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@given(observer_problems(gain="placed"))
def test_bounded_real_riccati_certificate(case: tuple) -> None:
    """If U ||(sI - A_c)^-1 H||_inf < 1, the Riccati construction gives (Gamma, Q > I, eps) satisfying (14), solver-free."""
    A, C, H, L0, an, U = case
    d = bounded_real_certificate(A, C, H, L0, U)
    assert d.certificate.valid
    assert any("Q - I" in c.name for c in d.certificate.checks)


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@given(observer_problems(), st.floats(1.0 + 1e-9, 3.0), st.integers(0, 2**16))
def test_condition14_infeasible_above_hinf_bound(case: tuple, over: float, seed: int) -> None:
    """If U ||(sI - A_c)^-1 H||_inf >= 1, (14) fails for EVERY Gamma, Q, eps > 0 (KYP frequency-domain witness)."""
    A, C, H, L0, an, _ = case
    U = over * an.U_sup
    rng = np.random.default_rng(seed)
    n = A.shape[0]
    X, Y = rng.standard_normal((n, n)), rng.standard_normal((n, n))
    Gamma, Q, eps = X @ X.T + 0.01 * np.eye(n), Y @ Y.T + 0.01 * np.eye(n), rng.uniform(0.01, 5)
    M = condition14_matrix(A, C, H, L0, Gamma, Q, eps, U)
    # z = [(j w* I - A_c)^-1 H v; v], v the top right singular vector of G(j w*)
    Ac = A - L0 @ C
    Gw = np.linalg.solve(1j * an.peak_frequency * np.eye(n) - Ac, H)
    _, sv, Vh = np.linalg.svd(Gw)
    v = Vh[0].conj()
    z = np.concatenate([Gw @ v, v])
    quad = float(np.real(z.conj() @ M @ z))
    # z^* M z = eps (U^2 ||x||^2 - ||v||^2) + x^* Q x >= eps (U^2 gamma^2 - 1) >= 0
    x = Gw @ v
    expected = eps * (U**2 * float(np.real(x.conj() @ x)) - 1.0) + float(np.real(x.conj() @ Q @ x))
    assert quad == pytest.approx(expected, rel=1e-7, abs=1e-9 * max(1.0, np.abs(M).max()))
    assert sv[0] == pytest.approx(an.hinf, rel=1e-9)
    assert quad >= -1e-9 * max(1.0, np.abs(M).max())
    assert not check_condition14(A, C, H, L0, Gamma, Q, eps, U).checks[0].passed
    with pytest.raises(InfeasibleError, match="bounded-real"):
        bounded_real_certificate(A, C, H, L0, U)


def test_certify_observer_gain_precheck_reasons() -> None:
    """A given L_ob: (14) is refused with the bounded-real numbers above U_sup, or if not Hurwitz."""
    L = np.vstack([I3, I3])
    an = analyze_observer_gain(AUV_A, AUV_C, AUV_H, L)
    ok = certify_observer_gain(AUV_A, AUV_C, AUV_H, L, 0.9 * an.U_sup)
    assert ok.certificate.valid
    with pytest.raises(InfeasibleError, match="bounded-real"):
        certify_observer_gain(AUV_A, AUV_C, AUV_H, L, 1.01 * an.U_sup)
    with pytest.raises(InfeasibleError, match="not Hurwitz"):
        certify_observer_gain(AUV_A, AUV_C, AUV_H, -L, 0.1)
    bad = analyze_observer_gain(AUV_A, AUV_C, AUV_H, -L)
    assert not bad.hurwitz and bad.U_sup == 0.0


# ------------------------------------------------------------------ obstruction


@st.composite
def critical_controller_problems(draw: st.DrawFn) -> tuple:
    A, B, _ = draw(plants(min_states=1, max_states=4, max_inputs=2, stability="critical"))
    n = A.shape[0]
    H = _matrix(draw, n, draw(st.integers(1, 2)), 0.5)
    S = _spd(draw, n)
    tb = draw(st.floats(0.1, 10.0))
    zM = draw(st.floats(0.1, 1.0))
    d = ControllerLMIData(
        kappa=draw(st.floats(0.0, 3.0)),
        zeta_max=zM,
        zeta_min=draw(st.floats(0.1, 1.0)) * zM,
        Lambda=draw(st.floats(0.0, 3.0)),
        U=draw(st.floats(0.0, 1.0)),
    )
    return A, B, H, S, tb, d


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@given(critical_controller_problems(), st.sampled_from(["congruence", "printed"]))
def test_obstruction_bound_holds_for_every_S(case: tuple, form: str) -> None:
    """w^* Sc(S) w >= w^* M0 w for A^T w = lam w, Re lam >= 0, and every S > 0 (the obstruction's premise)."""
    A, B, H, S, tb, d = case
    ob = controller_lmi_obstruction(A, B, H, d, form=form)  # type: ignore[arg-type]
    assert ob.w is not None and ob.eigenvalue is not None and ob.eigenvalue.real >= -1e-9
    w = ob.w
    assert np.linalg.norm(A.T @ w - ob.eigenvalue * w) < 1e-6 * max(1.0, np.linalg.norm(A))
    Sc = lmi45_schur_complement(A, B, H, S, tb, d, form=form)  # type: ignore[arg-type]
    lhs = float(np.real(w.conj() @ Sc @ w))
    assert lhs >= ob.value - 1e-9 * max(1.0, np.abs(Sc).max())
    if ob.obstructed:
        assert _lmax(lmi45_matrix(A, B, H, S, tb, d, form=form)) > -1e-9  # type: ignore[arg-type]


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@settings(max_examples=LMI_EXAMPLES)
@given(critical_controller_problems())
def test_obstruction_agrees_with_solver(case: tuple) -> None:
    """When the analytic obstruction proves (45) infeasible, the solver reports infeasible too."""
    A, B, H, _, _, d = case
    ob = controller_lmi_obstruction(A, B, H, d)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if ob.obstructed:
            # a solver "optimal" would either pass the certificate (the obstruction is
            # wrong: no raise, test fails) or fail it (SynthesisError, a solver inaccuracy)
            with pytest.raises(SynthesisError):
                synthesize_controller(A, B, H, d, 0.1, check_obstruction=False)
            return
        try:
            des = synthesize_controller(A, B, H, d, 0.1, check_obstruction=False)
        except InfeasibleError as exc:
            # infeasible for a reason the analytic test does not cover: legitimate (the test is
            # only sufficient), but the error must say that no analytic reason was found
            assert "no analytic reason found" in str(exc), str(exc)
            return
        except SynthesisError as exc:
            # Critical modes (Re lam = 0) make some random cases nearly degenerate: Clarabel then
            # gives up (status '..._inaccurate' or a solver failure; seen on ~1 in 20 random
            # examples). That is an honest refusal, not a wrong certificate, so it is allowed;
            # a failed certificate ("fails its certificate") is not.
            assert re.search(
                r"solver CLARABEL (failed|returned status '\w*inaccurate')", str(exc)
            ), str(exc)
            return
    # a returned design must be certified and satisfy (15) (congruence form)
    assert des.certificate.valid and des.theorem1_holds


def test_obstruction_not_applicable_for_hurwitz_A() -> None:
    """A Hurwitz A has no S-independent direction: the test reports no obstruction and why."""
    d = ControllerLMIData(kappa=0.0, zeta_max=1.0, zeta_min=1.0, Lambda=100.0, U=1.0)
    ob = controller_lmi_obstruction(-np.eye(2), np.eye(2), np.eye(2), d)
    assert not ob.obstructed and "no eigenvalue with Re >= 0" in ob.reason


def test_controller_synthesis_feasible_example_certified() -> None:
    """A feasible (45) (stable A, strong kappa): congruence solution satisfies (15) at P = S^-1."""
    A = np.array([[0.0, 1.0], [-1.0, -1.0]])
    B = np.array([[0.0], [1.0]])
    d = ControllerLMIData(kappa=5.0, zeta_max=0.5, zeta_min=0.3, Lambda=0.1, U=0.2)
    des = synthesize_controller(A, B, B, d, mu=0.2)
    assert des.certificate.valid and des.theorem1_holds
    np.testing.assert_allclose(des.K, 0.2 * B.T @ des.P, rtol=1e-12)
    c15 = check_condition15(A, B, B, des.P, des.theta, d, tol=1e-10)
    assert c15.valid
    pr = synthesize_controller(A, B, B, d, mu=0.2, form="printed", objective="min_theta_bar")
    assert pr.certificate.checks[0].passed  # (45) as printed holds; (15) reported separately


# ------------------------------------------------------------------ the AUV example


@pytest.fixture(scope="module")
def auv_graph() -> np.ndarray:
    """Candidate graph G* of the reconstruction notes (in-neighbour rows)."""
    return np.array(
        [
            [0, 0, 0, 0, 0, 1],
            [1, 0, 1, 0, 0, 1],
            [0, 0, 0, 1, 0, 0],
            [0, 0, 0, 0, 1, 1],
            [0, 1, 0, 1, 0, 0],
            [1, 1, 0, 1, 1, 0],
        ],
        dtype=float,
    )


#: Published gains (Arsal et al. (2024), Sec. 4.1) -- test inputs only.
PUBLISHED_LOB = np.array(
    [[0.9631, 0.0003, 0], [0.0003, 0.9631, 0], [0, 0, 0.9631],
     [1.3280, 0.0008, 0], [0.0008, 1.3280, 0], [0, 0, 1.3280]]
)  # fmt: skip
PUBLISHED_K = np.array(
    [[0.21, 0.0004, 0, 0.491, 0, 0], [0.0004, 0.21, 0, 0, 0.491, 0], [0, 0, 0.21, 0, 0, 0.491]]
)
PUBLISHED_MU = 0.0869


@pytest.mark.paper("arsal2024")
def test_auv_published_observer_gain() -> None:
    """Published L_ob: A - L_ob C Hurwitz, its spectrum that of s^2 + l1 s + l2 per axis (couplings
    3e-4..8e-4 aside), ||(sI-A_c)^-1 H||_inf from a frequency sweep, U_sup its reciprocal."""
    an = analyze_observer_gain(AUV_A, AUV_C, AUV_H, PUBLISHED_LOB)
    assert an.hurwitz
    l1, l2 = 0.9631, 1.3280
    roots = np.roots([1.0, l1, l2])  # the decoupled per-axis observer error dynamics
    # the off-diagonal couplings (<= 8e-4) move the eigenvalues by O(1e-3) (non-defective pairs)
    np.testing.assert_allclose(
        np.sort(an.eigenvalues.real), np.full(6, roots.real.max()), atol=2e-3
    )
    np.testing.assert_allclose(
        np.sort(np.abs(an.eigenvalues.imag)), np.full(6, abs(roots.imag).max()), atol=2e-3
    )
    Ac = AUV_A - PUBLISHED_LOB @ AUV_C
    w = np.linspace(0.0, 5.0, 50001)
    sweep = _sweep_sigma_max(Ac, AUV_H, w)
    assert an.hinf == pytest.approx(sweep, rel=1e-6)  # grid step 1e-4 at a smooth peak
    assert an.U_sup == 1.0 / an.hinf
    # the per-axis formula |[1, jw + l1]| / |l2 - w^2 + j l1 w| without the couplings
    l1, l2 = 0.9631, 1.3280
    w = np.linspace(0, 5, 200001)
    per_axis = np.max(np.sqrt(1 + w**2 + l1**2) / np.abs(l2 - w**2 + 1j * l1 * w))
    assert per_axis == pytest.approx(
        hinf_norm(AUV_A - np.vstack([l1 * I3, l2 * I3]) @ AUV_C, AUV_H, np.eye(6)), rel=1e-8
    )


@pytest.mark.paper("arsal2024")
def test_auv_published_gain_infeasible_with_reason(auv_graph: np.ndarray) -> None:
    """(45)/(15) are infeasible for the AUV example: kappa << zeta_M (Lambda + 1) on the velocity directions."""
    L = graphs.laplacian(auv_graph)
    const = theorem1_constants(L, PUBLISHED_MU, PUBLISHED_LOB, AUV_C)
    # independent: the left null vector from scipy's null space, unit 2-norm, made positive
    z = sla.null_space(L.T)[:, 0]
    z = z / np.linalg.norm(z) * np.sign(z.sum())
    assert const.zeta_max == pytest.approx(z.max(), rel=1e-12)
    assert const.zeta_min == pytest.approx(z.min(), rel=1e-12)
    assert const.norm_L == pytest.approx(float(np.linalg.norm(L, 2)), rel=1e-12)
    # general algebraic connectivity (Yu et al. 2010): min over x ⟂ zeta of
    # x^T (Xi L + L^T Xi) x / (2 x^T Xi x), Xi = diag(zeta) -- a generalised eigenvalue problem
    Xi = np.diag(z)
    W = sla.null_space(z[None, :])
    a_ind = float(sla.eigh(W.T @ (Xi @ L + L.T @ Xi) @ W / 2, W.T @ Xi @ W, eigvals_only=True)[0])
    assert const.a == pytest.approx(a_ind, rel=1e-9)
    assert 0 < const.kappa < const.kappa_opt < 0.05
    for U in (0.3, 0.5939):
        d = const.lmi_data(U)
        for form in ("congruence", "printed"):
            ob = controller_lmi_obstruction(AUV_A, AUV_B, AUV_H, d, form=form)  # type: ignore[arg-type]
            assert ob.obstructed and ob.eigenvalue == 0
            # w lies in the velocity subspace
            assert np.linalg.norm(ob.w[:3]) < 1e-12
            need = (
                const.zeta_max * (const.Lambda + 1)
                if form == "congruence"
                else (const.zeta_max * const.Lambda + const.zeta_max**2 + U**2 / const.zeta_min)
            )
            assert ob.value == pytest.approx(need - const.kappa, rel=1e-10)
            with pytest.raises(InfeasibleError, match="infeasible for every S"):
                synthesize_controller(AUV_A, AUV_B, AUV_H, d, PUBLISHED_MU, form=form)  # type: ignore[arg-type]
            with pytest.raises(InfeasibleError, match="status 'infeasible'"):
                synthesize_controller(
                    AUV_A,
                    AUV_B,
                    AUV_H,
                    d,
                    PUBLISHED_MU,
                    form=form,  # type: ignore[arg-type]
                    check_obstruction=False,
                )
    # with the published a(L) = 0.7939 the conclusion is the same
    const2 = theorem1_constants(L, PUBLISHED_MU, PUBLISHED_LOB, AUV_C, a=0.7939)
    assert controller_lmi_obstruction(AUV_A, AUV_B, AUV_H, const2.lmi_data(0.3)).obstructed


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@given(
    adj=digraphs(min_nodes=2, max_nodes=6, kind="strongly_connected", weighted=True),
    frac=st.floats(0.05, 0.95),
    l1=st.floats(0.01, 3.0),
    l2=st.floats(0.01, 3.0),
    U=st.floats(0.0, 1.0),
)
def test_double_integrator_obstruction_is_kappa_vs_zeta_lambda(
    adj: np.ndarray, frac: float, l1: float, l2: float, U: float
) -> None:
    """AUV-like plant, any graph: (45) needs kappa > zeta_M (Lambda + 1); the obstruction value is exactly that gap."""
    L = graphs.laplacian(adj)
    zeta = graphs.left_null_vector(L, normalization="l2")
    mu = frac * graphs.mu_bound(L, zeta)
    Lob = np.vstack([l1 * I3, l2 * I3])
    c = theorem1_constants(L, mu, Lob, AUV_C)
    ob = controller_lmi_obstruction(AUV_A, AUV_B, AUV_H, c.lmi_data(U))
    gap = c.zeta_max * (c.Lambda + 1.0) - c.kappa
    assert ob.value == pytest.approx(gap, rel=1e-9, abs=1e-12)
    assert ob.obstructed == (gap >= 0)


def test_double_integrator_feasible_with_small_observer_gain() -> None:
    """The obstruction is not vacuous: K3, L_ob = [0.05 I; 0.000625 I], U = U_sup/2 -- all of Theorem 1 holds."""
    L = graphs.laplacian(np.ones((3, 3)) - np.eye(3))
    zeta = graphs.left_null_vector(L, normalization="l2")
    mu = 0.5 * graphs.mu_bound(L, zeta)  # kappa-optimal
    Lob = np.vstack([0.05 * I3, 0.05**2 / 4 * I3])
    an = analyze_observer_gain(AUV_A, AUV_C, AUV_H, Lob)
    U = 0.5 * an.U_sup  # this slow observer tolerates only U ~ 3e-4 (v_max ~ 2.6 cm/s)
    assert U < 5e-4
    c = theorem1_constants(L, mu, Lob, AUV_C)
    d = c.lmi_data(U)
    assert not controller_lmi_obstruction(AUV_A, AUV_B, AUV_H, d).obstructed
    des = synthesize_controller(AUV_A, AUV_B, AUV_H, d, mu)
    assert des.certificate.valid and des.theorem1_holds
    obs = bounded_real_certificate(AUV_A, AUV_C, AUV_H, Lob, U)
    cert = check_theorem1(
        AUV_A, AUV_B, AUV_C, AUV_H, laplacian=L, mu=mu, U=U, L_ob=Lob, Gamma=obs.Gamma,
        Q=obs.Q, eps=obs.eps, P=des.P, theta=des.theta,
    )  # fmt: skip
    assert cert.valid, cert.failures()


@pytest.mark.paper("arsal2024")
def test_auv_published_K_factorisation(auv_graph: np.ndarray) -> None:
    """Published K = mu B^T P for a symmetric P > 0 (velocity block 5.650 I), P_11 (positions) free."""
    f = factor_consensus_gain(PUBLISHED_K, AUV_B, PUBLISHED_MU)
    assert f.factorisable and f.asymmetry == 0.0 and f.residual < 1e-14
    np.testing.assert_allclose(f.P11_tilde, 0.491 / PUBLISHED_MU * I3, rtol=1e-12)
    assert f.U2.shape == (6, 3) and np.linalg.norm(f.U2[3:]) < 1e-12  # free block = positions
    P = f.completion()
    assert np.linalg.eigvalsh(P)[0] > 0
    np.testing.assert_allclose(PUBLISHED_MU * AUV_B.T @ P, PUBLISHED_K, atol=1e-14)
    L = graphs.laplacian(auv_graph)
    # independent: the disagreement modes A - lambda_i B K over the nonzero Laplacian eigenvalues
    lam = np.linalg.eigvals(L)
    lam = lam[np.abs(lam) > 1e-9]
    absc = max(float(np.linalg.eigvals(AUV_A - li * AUV_B @ PUBLISHED_K).real.max()) for li in lam)
    assert consensus_spectral_abscissa(AUV_A, AUV_B, PUBLISHED_K, L) == pytest.approx(
        absc, abs=1e-9
    )
    assert absc < 0
    # and no P at all satisfies (15): the obstruction is independent of P
    const = theorem1_constants(L, PUBLISHED_MU, PUBLISHED_LOB, AUV_C)
    c15 = check_condition15(AUV_A, AUV_B, AUV_H, P, 1e-3, const.lmi_data(0.3))
    assert not c15.valid


@pytest.mark.properties
@given(
    P=st.integers(0, 2**16).map(lambda s: np.random.default_rng(s).standard_normal((4, 4))),
    mu=st.floats(0.01, 2.0),
)
def test_factor_consensus_gain_recovers_P(P: np.ndarray, mu: float) -> None:
    """K = mu B^T P with P > 0 is recognised; its determined blocks are recovered exactly."""
    P = P @ P.T + 0.5 * np.eye(4)
    B = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.3, 1.0]])
    f = factor_consensus_gain(mu * B.T @ P, B, mu)
    assert f.factorisable and f.residual < 1e-10
    np.testing.assert_allclose(mu * B.T @ f.completion(), mu * B.T @ P, atol=1e-9 * np.abs(P).max())


def test_factor_consensus_gain_rejects() -> None:
    """A K whose determined block is asymmetric or indefinite is not mu B^T P with P > 0."""
    B = np.vstack([np.zeros((2, 2)), np.eye(2)])
    K_asym = np.hstack([np.eye(2), np.array([[1.0, 0.5], [0.0, 1.0]])])
    assert not factor_consensus_gain(K_asym, B, 1.0).factorisable
    K_indef = np.hstack([np.eye(2), np.diag([1.0, -1.0])])
    f = factor_consensus_gain(K_indef, B, 1.0)
    assert not f.factorisable and f.lambda_min_P11 < 0


# ------------------------------------------------------------------ constants, theorem check


@pytest.mark.properties
@given(digraphs(min_nodes=2, max_nodes=6, kind="strongly_connected"), st.floats(0.05, 0.95))
def test_theorem1_constants_match_graphs(adj: np.ndarray, frac: float) -> None:
    """kappa and the mu bound agree with consensus_verify.graphs; kappa > 0 inside the bound."""
    L = graphs.laplacian(adj)
    zeta = graphs.left_null_vector(L, normalization="l2")
    bound = graphs.mu_bound(L, zeta)
    mu = frac * bound
    c = theorem1_constants(L, mu, np.ones((2, 1)), np.ones((1, 2)))
    assert c.mu_bound == pytest.approx(bound, rel=1e-10)
    assert c.kappa == pytest.approx(graphs.kappa(mu, L, zeta), rel=1e-10)
    assert 0 < c.kappa <= c.kappa_opt * (1 + 1e-12)
    assert c.Lambda == pytest.approx(c.norm_L**2 * 4.0, rel=1e-12)  # ||ones(2, 2)||_2 = 2


def test_check_theorem1_full() -> None:
    """check_theorem1 assembles (14), (15), Q > I and kappa > 0 for a small feasible design."""
    A = np.array([[0.0, 1.0], [-2.0, -3.0]])
    B = np.array([[0.0], [1.0]])
    C = np.array([[1.0, 0.0]])
    H = 0.1 * B
    adj = np.array([[0, 1, 1], [1, 0, 1], [1, 1, 0]], dtype=float)
    L = graphs.laplacian(adj)
    zeta = graphs.left_null_vector(L, normalization="l2")
    mu = 0.5 * graphs.mu_bound(L, zeta)
    U = 0.2
    od = synthesize_observer(A, C, H, U)
    const = theorem1_constants(L, mu, od.L_ob, C)
    cd = synthesize_controller(A, B, H, const.lmi_data(U), mu)
    cert = check_theorem1(
        A, B, C, H, laplacian=L, mu=mu, U=U, L_ob=od.L_ob, Gamma=od.Gamma, Q=od.Q, eps=od.eps,
        P=cd.P, theta=cd.theta,
    )  # fmt: skip
    assert cert.valid, cert.failures()


# ------------------------------------------------------------------ bad input


def test_not_observable_raises() -> None:
    """Non-observable (A, C) is refused by the PBH test, naming the eigenvalue."""
    with pytest.raises(ValueError, match="not observable"):
        check_observable(np.diag([-1.0, -2.0]), np.array([[1.0, 0.0]]))
    with pytest.raises(ValueError, match="not observable"):
        synthesize_observer(AUV_A, np.hstack([Z3, I3]), AUV_H, 0.1)  # velocity outputs only


def test_not_strongly_connected_raises() -> None:
    """Theorem 1 constants need a strongly connected graph (Assumption 2)."""
    chain = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=float)
    with pytest.raises(ValueError, match="not strongly connected"):
        theorem1_constants(graphs.laplacian(chain), 0.01, np.ones((2, 1)), np.ones((1, 2)))


def test_bad_laplacian_and_normalization_raise() -> None:
    """A matrix that is not a Laplacian, or an unknown zeta normalisation, is refused."""
    L = graphs.laplacian(np.ones((3, 3)) - np.eye(3))
    with pytest.raises(ValueError, match="zero row sums"):
        theorem1_constants(L + np.eye(3), 0.1, np.ones((2, 1)), np.ones((1, 2)))
    with pytest.raises(ValueError, match="nonpositive off-diagonal"):
        theorem1_constants(-L, 0.1, np.ones((2, 1)), np.ones((1, 2)))
    with pytest.raises(ValueError, match="normalization"):
        theorem1_constants(L, 0.1, np.ones((2, 1)), np.ones((1, 2)), normalization="l1")  # type: ignore[arg-type]


@pytest.mark.parametrize("mu", [0.0, -0.1, 10.0, float("nan")])
def test_mu_outside_range_raises(mu: float) -> None:
    """mu outside (0, 2 a(L) / (zeta_M ||L||^2)) is refused, naming mu."""
    L = graphs.laplacian(np.ones((3, 3)) - np.eye(3))
    with pytest.raises(ValueError, match="mu"):
        theorem1_constants(L, mu, np.ones((2, 1)), np.ones((1, 2)))


def test_matrix_bad_input() -> None:
    """Shape mismatch, NaN, bad form names and inconsistent data raise ValueError."""
    d = ControllerLMIData(kappa=1.0, zeta_max=0.5, zeta_min=0.2, Lambda=1.0, U=0.5)
    with pytest.raises(ValueError, match="form"):
        lmi45_matrix(AUV_A, AUV_B, AUV_H, np.eye(6), 1.0, d, form="paper")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="S must be 6x6"):
        lmi45_matrix(AUV_A, AUV_B, AUV_H, np.eye(5), 1.0, d)
    with pytest.raises(ValueError, match="H must have 6 rows"):
        condition15_matrix(AUV_A, AUV_B, np.ones((5, 3)), np.eye(6), d)
    with pytest.raises(ValueError, match="NaN"):
        condition14_matrix(
            AUV_A, AUV_C, AUV_H, np.full((6, 3), np.nan), np.eye(6), np.eye(6), 1.0, 0.1
        )
    with pytest.raises(ValueError, match="zeta_min"):
        ControllerLMIData(kappa=1.0, zeta_max=0.2, zeta_min=0.5, Lambda=1.0, U=0.5)
    with pytest.raises(ValueError, match="U must be >= 0"):
        ControllerLMIData(kappa=1.0, zeta_max=0.5, zeta_min=0.2, Lambda=1.0, U=-0.5)
    with pytest.raises(ValueError, match="Hurwitz"):
        hinf_norm(AUV_A, AUV_H, np.eye(6))
    with pytest.raises(ValueError, match="full column rank"):
        factor_consensus_gain(np.ones((2, 4)), np.ones((4, 2)), 1.0)
    with pytest.raises(ValueError, match="mu must be > 0"):
        factor_consensus_gain(PUBLISHED_K, AUV_B, 0.0)
    with pytest.raises(ValueError, match="zero eigenvalues"):
        consensus_spectral_abscissa(AUV_A, AUV_B, PUBLISHED_K, np.zeros((3, 3)))
    with pytest.raises(ValueError, match="objective"):
        synthesize_observer(AUV_A, AUV_C, AUV_H, 0.1, objective="max")  # type: ignore[arg-type]


# ------------------------------------------------------------------ the checks at their boundaries
#
# Each check of (14)/(15)/(45) is pushed across its margin alone: a parameter that enters only
# that inequality is moved until its eigenvalue margin is tol (1 +- 1e-3); and for each
# definiteness/scalar side condition an input is built in which it alone fails while the main
# inequality holds (so a certificate that dropped the side condition would accept it).

TOL = 1e-4  # a tolerance well above round-off (entries O(1): ~1e-15) so the boundary is resolved


def _names_failing(cert: object) -> list[str]:
    out = [c.name for c in cert.checks if not c.passed]  # type: ignore[attr-defined]
    return out + [n for n, _, _, ok in cert.scalars if not ok]  # type: ignore[attr-defined]


def _obs_example() -> tuple:
    """AUV-like double integrator with a placed observer gain and its Riccati certificate."""
    Lob = np.vstack([2.0 * I3, 1.5 * I3])
    an = analyze_observer_gain(AUV_A, AUV_C, AUV_H, Lob)
    U = 0.5 * an.U_sup
    d = bounded_real_certificate(AUV_A, AUV_C, AUV_H, Lob, U)
    return Lob, d.Gamma, d.Q, d.eps, U


def test_condition14_margin_boundary_in_U() -> None:
    """(14) alone at its margin: U enters only (14) (eps U^2 I, monotone), bisected to margin tol."""
    Lob, G, Q, eps, U0 = _obs_example()

    def margin(U: float) -> float:
        return -_lmax(condition14_matrix(AUV_A, AUV_C, AUV_H, Lob, G, Q, eps, U))

    lo, hi = U0, 10 * U0
    assert margin(lo) > TOL > margin(hi)
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if margin(mid) > TOL else (lo, mid)
    c_in = check_condition14(AUV_A, AUV_C, AUV_H, Lob, G, Q, eps, lo, tol=TOL)
    c_out = check_condition14(AUV_A, AUV_C, AUV_H, Lob, G, Q, eps, hi * (1 + 1e-6), tol=TOL)
    assert c_in.valid, c_in.failures()
    assert _names_failing(c_out) == ["(14)"]
    m = {c.name: c.margin for c in c_in.checks}
    assert m["(14)"] == pytest.approx(TOL, rel=1e-6)
    assert m["Gamma > 0"] == pytest.approx(float(np.linalg.eigvalsh(G)[0]), rel=1e-12)
    assert m["Q > 0"] == pytest.approx(float(np.linalg.eigvalsh(Q)[0]), rel=1e-12)
    assert m["Q - I > 0 (unstated in Thm 1; needed by proof step (40))"] == pytest.approx(
        float(np.linalg.eigvalsh(Q)[0]) - 1.0, rel=1e-12
    )


def test_gamma_positive_is_checked_on_its_own() -> None:
    """(14) can hold with Gamma < 0 when A - L_ob C is anti-stable; only 'Gamma > 0' then fails."""
    A, C, H = 2.0 * np.eye(2), np.eye(2), 0.3 * np.eye(2)
    Lob = np.eye(2)  # A_c = +I
    Q = 1.2 * np.eye(2)
    G_bad = -2.0 * np.eye(2)
    cert = check_condition14(A, C, H, Lob, G_bad, Q, 1.0, 0.5)
    assert -_lmax(condition14_matrix(A, C, H, Lob, G_bad, Q, 1.0, 0.5)) > 0.1  # (14) itself holds
    assert _names_failing(cert) == ["Gamma > 0"]
    assert not cert.valid


@pytest.mark.parametrize("rel, ok", [(1 + 1e-3, True), (1 - 1e-3, False)])
def test_gamma_positive_boundary(rel: float, ok: bool) -> None:
    """Gamma's smallest eigenvalue at tol (1 +- 1e-3) on a decoupled coordinate where (14) has room
    (A_c = -2 I, U = 0, Q small there): exactly 'Gamma > 0' is decided by rel."""
    A, C, H = -2.0 * np.eye(2), np.eye(2), 0.1 * np.eye(2)
    G = np.diag([1.0, TOL * rel])
    Q = np.diag([1.5, 2.0 * TOL])  # row 2 of (14): -4 tol rel + 2 tol: margin ~2 tol
    cert = check_condition14(A, C, H, np.zeros((2, 2)), G, Q, 1.0, 0.0, require_q_above_identity=False,
                             tol=TOL)  # fmt: skip
    m = {c.name: c.margin for c in cert.checks}
    assert m["Gamma > 0"] == pytest.approx(TOL * rel, rel=1e-12)
    assert _names_failing(cert) == ([] if ok else ["Gamma > 0"]), m


def test_q_checks_on_their_own() -> None:
    """Q indefinite with (14) holding: 'Q > 0' fails; Q = 0.5 I: only the unstated 'Q > I' fails;
    Q = (1 + tol (1 +- 1e-3)) I: the Q > I check at its boundary."""
    A, C, H = -np.eye(2), np.eye(2), 0.1 * np.eye(2)
    Lob, G = np.zeros((2, 2)), np.eye(2)
    bad = check_condition14(
        A, C, H, Lob, G, np.diag([0.5, -TOL]), 1.0, 0.1, require_q_above_identity=False
    )
    assert _names_failing(bad) == ["Q > 0"]
    half = check_condition14(A, C, H, Lob, G, 0.5 * np.eye(2), 1.0, 0.1)
    assert _names_failing(half) == ["Q - I > 0 (unstated in Thm 1; needed by proof step (40))"]
    assert check_condition14(
        A, C, H, Lob, G, 0.5 * np.eye(2), 1.0, 0.1, require_q_above_identity=False
    ).valid
    for rel, ok in [(1 + 1e-3, True), (1 - 1e-3, False)]:
        c = check_condition14(A, C, H, Lob, G, (1 + TOL * rel) * np.eye(2), 1.0, 0.1, tol=TOL)
        assert c.valid is ok and _names_failing(c) == ([] if ok else [
            "Q - I > 0 (unstated in Thm 1; needed by proof step (40))"])  # fmt: skip


def test_eps_scalar_recorded() -> None:
    """eps > 0 is recorded as a strict scalar condition with its value (eps = 0 fails it)."""
    A, C, H = -np.eye(2), np.eye(2), 0.1 * np.eye(2)
    c = check_condition14(A, C, H, np.zeros((2, 2)), np.eye(2), 0.5 * np.eye(2), 0.0, 0.1,
                          require_q_above_identity=False)  # fmt: skip
    assert ("eps > 0", 0.0, 0.0, False) in c.scalars and not c.valid


def _c15_example() -> tuple:
    A = np.array([[0.0, 1.0], [-1.0, -1.0]])
    B = np.array([[0.0], [1.0]])
    d = ControllerLMIData(kappa=5.0, zeta_max=0.5, zeta_min=0.3, Lambda=0.1, U=0.2)
    des = synthesize_controller(A, B, B, d, mu=0.2)
    return A, B, d, des


def test_condition15_margin_boundary_in_theta() -> None:
    """(15) alone at its margin: theta enters only LHS + theta I, whose margin is -lambda_max(LHS) - theta."""
    A, B, d, des = _c15_example()
    lam = _lmax(condition15_matrix(A, B, B, des.P, d))
    assert lam < -10 * TOL
    for rel, ok in [(1 + 1e-3, True), (1 - 1e-3, False)]:
        theta = -lam - TOL * rel
        cert = check_condition15(A, B, B, des.P, theta, d, tol=TOL)
        m = {c.name: c.margin for c in cert.checks}
        assert m["(15) LHS + theta I"] == pytest.approx(TOL * rel, rel=1e-6)
        assert m["P > 0"] == pytest.approx(float(np.linalg.eigvalsh(des.P)[0]), rel=1e-12)
        assert cert.valid is ok and _names_failing(cert) == ([] if ok else ["(15) LHS + theta I"])


def test_condition15_side_conditions_on_their_own() -> None:
    """P < 0 with A anti-stable satisfies LHS + theta I < 0: only 'P > 0' fails; theta = -1e-3
    with a very negative LHS: only 'theta > 0' fails (theta = +1e-3 passes)."""
    A, B, H = np.eye(2), np.eye(2), 0.1 * np.eye(2)
    d = ControllerLMIData(kappa=0.0, zeta_max=0.5, zeta_min=0.3, Lambda=0.1, U=0.2)
    P = -np.eye(2)
    assert _lmax(condition15_matrix(A, B, H, P, d)) < -1.0
    assert _names_failing(check_condition15(A, B, H, P, 0.1, d)) == ["P > 0"]
    A2 = -3.0 * np.eye(2)
    for theta, ok in [(-1e-3, False), (1e-3, True)]:
        c = check_condition15(A2, B, H, np.eye(2), theta, d)
        assert c.valid is ok and _names_failing(c) == ([] if ok else ["theta > 0"])


def test_controller_certificate_numbers() -> None:
    """(45) and S > 0 margins of synthesize_controller equal the eigenvalues assembled here; the
    (15) check at P = S^-1 uses the tolerance scaled by ||S||^2 (never below 1e-12 ||LHS||)."""
    A, B, d, des = _c15_example()
    m = {c.name: c for c in des.certificate.checks}
    lmi = lmi45_matrix(A, B, B, des.S, des.theta_bar, d)
    assert m["(45) congruence"].margin == pytest.approx(-_lmax(lmi), rel=1e-9)
    assert m["S > 0"].margin == pytest.approx(float(np.linalg.eigvalsh(des.S)[0]), rel=1e-9)
    c15 = m["(15) LHS + theta I"]
    lhs = condition15_matrix(A, B, B, des.P, d)
    expected_tol = max(1e-7 / max(1.0, float(np.linalg.norm(des.S, 2))) ** 2,
                       1e-12 * max(1.0, float(np.linalg.norm(lhs, 2))))  # fmt: skip
    assert c15.tol == pytest.approx(expected_tol, rel=1e-12)
    assert c15.margin == pytest.approx(-_lmax(lhs) - des.theta, rel=1e-9)
    assert ("theta_bar > 0", des.theta_bar, 0.0, True) in des.certificate.scalars
    assert des.theta == pytest.approx(1.0 / des.theta_bar, rel=1e-15)


def test_observer_certificate_numbers() -> None:
    """synthesize_observer: the (14) margin is -lambda_max of (14) at L_ob = Gamma^-1 Y (assembled here)."""
    des = synthesize_observer(AUV_A, AUV_C, AUV_H, 0.2)
    m = {c.name: c.margin for c in des.certificate.checks}
    M = condition14_matrix(
        AUV_A, AUV_C, AUV_H, np.linalg.solve(des.Gamma, des.Y), des.Gamma, des.Q, des.eps, 0.2
    )
    assert m["(14)"] == pytest.approx(-_lmax(M), rel=1e-6)
    assert m["(14)"] > 1e-7 and des.certificate.valid


def test_condition_helpers_name_their_bad_input() -> None:
    """Bad input raises ValueError naming the argument (project rule), for each helper."""
    with pytest.raises(ValueError, match="^zeta_min must be"):
        ControllerLMIData(kappa=1.0, zeta_max=1.0, zeta_min=0.0, Lambda=0.1, U=0.2)
    with pytest.raises(ValueError, match="^zeta_max must be"):
        ControllerLMIData(kappa=1.0, zeta_max=-1.0, zeta_min=0.5, Lambda=0.1, U=0.2)
    L = graphs.laplacian(np.ones((3, 3)) - np.eye(3))
    Lob = np.vstack([0.5 * I3, 0.5 * I3])
    with pytest.raises(ValueError, match="laplacian"):
        theorem1_constants(np.ones((3, 2)), 0.1, Lob, AUV_C)
    with pytest.raises(ValueError, match="^a must be"):
        theorem1_constants(L, 0.1, Lob, AUV_C, a=-1.0)
    with pytest.raises(ValueError, match="^C must have 3 rows"):
        theorem1_constants(L, 0.1, Lob, np.eye(6))
    assert theorem1_constants(L, 0.1, Lob, AUV_C, a=0.5).a_source == "given"
    assert theorem1_constants(L, 0.1, Lob, AUV_C).a_source == "computed (Yu et al. 2010)"
    with pytest.raises(ValueError, match="^Y must"):
        lmi44_matrix(AUV_A, AUV_C, AUV_H, np.eye(6), np.ones((6, 2)), np.eye(6), 1.0, 0.1)


def test_condition15_reads_integer_P_as_float_and_default_forms() -> None:
    """P given as small integers is read as floats (int8 sums would wrap); (45)'s Schur complement
    defaults to the congruence form; check_theorem1 records 'kappa > 0'."""
    A, B, H = -3.0 * np.eye(2), np.eye(2), 0.1 * np.eye(2)
    d = ControllerLMIData(kappa=0.0, zeta_max=0.5, zeta_min=0.3, Lambda=0.1, U=0.2)
    P8 = np.array([[100, 0], [0, 100]], dtype=np.int8)
    c = check_condition15(A, B, H, P8, 1e-3, d)
    assert {x.name: x.margin for x in c.checks}["P > 0"] == 100.0
    S = np.diag([0.5, 0.7])
    np.testing.assert_array_equal(lmi45_schur_complement(A, B, H, S, 2.0, d),
                                  lmi45_schur_complement(A, B, H, S, 2.0, d, form="congruence"))  # fmt: skip
    assert not np.allclose(lmi45_schur_complement(A, B, H, S, 2.0, d),
                           lmi45_schur_complement(A, B, H, S, 2.0, d, form="printed"))  # fmt: skip


def test_condition14_names_bad_matrices_and_theorem1_records_kappa() -> None:
    with pytest.raises(ValueError, match="^L_ob must"):
        condition14_matrix(AUV_A, AUV_C, AUV_H, np.ones((6, 2)), np.eye(6), np.eye(6), 1.0, 0.1)
    with pytest.raises(ValueError, match="^Gamma must"):
        condition14_matrix(AUV_A, AUV_C, AUV_H, np.ones((6, 3)), np.eye(5), np.eye(6), 1.0, 0.1)
    L = graphs.laplacian(np.ones((3, 3)) - np.eye(3))
    zeta = graphs.left_null_vector(L, normalization="l2")
    mu = 0.5 * graphs.mu_bound(L, zeta)
    Lob = np.vstack([0.05 * I3, 0.05**2 / 4 * I3])
    cert = check_theorem1(
        AUV_A, AUV_B, AUV_C, AUV_H, laplacian=L, mu=mu, U=1e-4, L_ob=Lob, Gamma=np.eye(6),
        Q=2 * np.eye(6), eps=1.0, P=np.eye(6), theta=0.1,
    )  # fmt: skip
    kappa = theorem1_constants(L, mu, Lob, AUV_C).kappa
    assert [(n, v) for n, v, _, _ in cert.scalars if n == "kappa > 0"] == [("kappa > 0", kappa)]


def test_lmi44_and_constants_name_bad_input_and_accept_every_normalisation() -> None:
    with pytest.raises(ValueError, match="^Gamma must"):
        lmi44_matrix(AUV_A, AUV_C, AUV_H, np.eye(5), np.ones((6, 3)), np.eye(6), 1.0, 0.1)
    with pytest.raises(ValueError, match="^Y must"):
        lmi44_matrix(AUV_A, AUV_C, AUV_H, np.eye(6), np.ones((5, 3)), np.eye(6), 1.0, 0.1)
    L = graphs.laplacian(np.ones((3, 3)) - np.eye(3))
    with pytest.raises(ValueError, match="^L_ob must"):
        theorem1_constants(L, 0.1, np.ones((5, 3)), AUV_C)
    Lob = np.vstack([0.5 * I3, 0.5 * I3])
    for norm in ("sum", "max", "l2"):
        c = theorem1_constants(L, 0.1, Lob, AUV_C, normalization=norm)  # type: ignore[arg-type]
        z = c.zeta
        assert {"sum": z.sum(), "max": z.max(), "l2": np.linalg.norm(z)}[norm] == pytest.approx(
            1.0, rel=1e-12
        )


def test_more_condition_inputs_are_named() -> None:
    """The remaining argument names in the (14)/(15)/(44) helpers' errors, and the row-sum tolerance
    of the Laplacian check (1e-12 x max(1, max |L_ij|): 1.5e-12 on unit entries is refused)."""
    d = ControllerLMIData(kappa=1.0, zeta_max=0.5, zeta_min=0.3, Lambda=0.1, U=0.2)
    with pytest.raises(ValueError, match="^theta"):
        check_condition15(-np.eye(2), np.eye(2), np.eye(2), np.eye(2), float("nan"), d)
    with pytest.raises(ValueError, match="^L_ob must"):
        condition14_matrix(AUV_A, AUV_C, AUV_H, np.ones((5, 3)), np.eye(6), np.eye(6), 1.0, 0.1)
    with pytest.raises(ValueError, match="^P must"):
        condition15_matrix(-np.eye(2), np.eye(2), np.eye(2), np.eye(3), d)
    with pytest.raises(ValueError, match="^Q must"):
        lmi44_matrix(AUV_A, AUV_C, AUV_H, np.eye(6), np.ones((6, 3)), np.eye(5), 1.0, 0.1)
    with pytest.raises(ValueError, match="^U must"):
        lmi44_matrix(AUV_A, AUV_C, AUV_H, np.eye(6), np.ones((6, 3)), np.eye(6), 1.0, -0.1)
    with pytest.raises(ValueError, match="^Lambda must"):
        ControllerLMIData(kappa=1.0, zeta_max=0.5, zeta_min=0.3, Lambda=-0.1, U=0.2)
    L = graphs.laplacian(np.ones((3, 3)) - np.eye(3)) / 2.0  # entries <= 1
    Lob = np.vstack([0.5 * I3, 0.5 * I3])
    with pytest.raises(ValueError, match="^mu.*Thm 1 needs 0 < mu < 2 a\\(L\\)"):
        theorem1_constants(L, 100.0, Lob, AUV_C)
    bad = L.copy()
    bad[0, 0] += 1.5e-12
    with pytest.raises(ValueError, match="laplacian must have zero row sums"):
        theorem1_constants(bad, 0.1, Lob, AUV_C)
    ok = L.copy()
    ok[0, 0] += 0.5e-12
    theorem1_constants(ok, 0.1, Lob, AUV_C)


# ------------------------------------------------------------------ closed forms of the helpers
#
# Small cases worked by hand (in the comments), so that the numbers the synthesis layer reports
# (H-inf norms, bounded-real certificates, obstructions, PBH verdicts) are pinned independently.


def test_hinf_norm_closed_forms() -> None:
    """||G||_inf and its peak frequency for transfer functions with known peaks:
    G = 1/(s^2 + 2 z s + 1), z = 0.1: peak 1/(2 z sqrt(1 - z^2)) at w = sqrt(1 - 2 z^2);
    G = 2/(s + 4): peak 1/2 at w = 0; G = s (s^2 + 1)/(s + 1)^4 (controllable canonical form):
    |G(jw)| = w |1 - w^2| / (1 + w^2)^2, zero at w = 0 and at the pole magnitude 1 (the starting
    candidates), maximal 1/4 at w = sqrt 2 -+ 1.  The iteration returns a lower bound within
    2 rtol = 2e-10 of the norm."""
    z = 0.1
    g, w = hinf_norm_peak([[0.0, 1.0], [-1.0, -2 * z]], [[0.0], [1.0]], [[1.0, 0.0]])
    assert g == pytest.approx(1 / (2 * z * np.sqrt(1 - z**2)), rel=3e-10)
    assert g <= 1 / (2 * z * np.sqrt(1 - z**2)) * (1 + 1e-14)  # a lower bound (attained value)
    assert w == pytest.approx(np.sqrt(1 - 2 * z**2), rel=1e-4)  # flat peak: w error ~ sqrt(rtol)
    assert hinf_norm_peak([[-4.0]], [[2.0]], [[1.0]]) == pytest.approx((0.5, 0.0), rel=1e-12)
    A4 = np.array([[0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1], [-1, -4, -6, -4]], dtype=float)
    B4, C4 = np.array([[0.0], [0.0], [0.0], [1.0]]), np.array([[0.0, 1.0, 0.0, 1.0]])
    g4, w4 = hinf_norm_peak(A4, B4, C4)
    assert g4 == pytest.approx(0.25, rel=3e-10)
    assert min(abs(w4 - (np.sqrt(2) - 1)), abs(w4 - (np.sqrt(2) + 1))) < 1e-4 * w4
    # a coarse rtol is honoured: within 2 rtol below the norm, never above
    gc = hinf_norm(A4, B4, C4, rtol=1e-3)
    assert 0.25 * (1 - 2.1e-3) <= gc <= 0.25 * (1 + 1e-12)


def test_hinf_norm_zero_system_and_hurwitz_boundary() -> None:
    """G == 0 (B = 0, C = 0, or no mode both controllable and observable) gives (0, 0); an
    eigenvalue on the imaginary axis (max Re = 0, the boundary) is refused with its value."""
    A = np.diag([-1.0, -2.0])
    assert hinf_norm_peak(A, np.zeros((2, 1)), np.eye(2)) == (0.0, 0.0)
    assert hinf_norm_peak(A, np.ones((2, 1)), np.zeros((1, 2))) == (0.0, 0.0)
    # mode 1 controllable only, mode 2 observable only: C A^j B = 0 for all j
    assert hinf_norm_peak(A, [[1.0], [0.0]], [[0.0, 1.0]]) == (0.0, 0.0)
    with pytest.raises(
        ValueError, match=r"^A must be Hurwitz for the H-infinity norm; max Re eig\(A\) = 0$"
    ):
        hinf_norm_peak(np.diag([-1.0, 0.0]), np.ones((2, 1)), np.eye(2))
    with pytest.raises(ValueError, match="^B must have 2 rows"):
        hinf_norm_peak(A, np.ones((3, 1)), np.eye(2))
    with pytest.raises(ValueError, match="^C must have 2 columns"):
        hinf_norm_peak(A, np.ones((2, 1)), np.eye(3))
    with pytest.raises(ValueError, match="^A must be square"):
        hinf_norm_peak(np.ones((2, 3)), np.ones((2, 1)), np.eye(2))


def test_analyze_observer_gain_scalar_closed_form() -> None:
    """A = 1, C = 1, H = 1: L_ob = 3 gives A_c = -2, ||1/(s + 2)||_inf = 1/2 at w = 0, U_sup = 2;
    L_ob = 1 gives A_c = 0 (not Hurwitz: U_sup = 0, norm inf); H = 0 gives norm 0, U_sup = inf."""
    an = analyze_observer_gain([[1.0]], [[1.0]], [[1.0]], [[3.0]])
    assert an.hurwitz and an.spectral_abscissa == -2.0
    np.testing.assert_array_equal(an.eigenvalues, [-2.0])
    assert (an.hinf, an.peak_frequency, an.U_sup) == pytest.approx((0.5, 0.0, 2.0), rel=1e-12)
    crit = analyze_observer_gain([[1.0]], [[1.0]], [[1.0]], [[1.0]])
    assert not crit.hurwitz and crit.spectral_abscissa == 0.0
    assert crit.hinf == np.inf and np.isnan(crit.peak_frequency) and crit.U_sup == 0.0
    np.testing.assert_array_equal(crit.eigenvalues, [0.0])  # the spectrum is reported either way
    free = analyze_observer_gain([[1.0]], [[1.0]], [[0.0]], [[3.0]])
    assert free.hurwitz and free.hinf == 0.0 and free.U_sup == np.inf
    with pytest.raises(ValueError, match="^L_ob must have 1 rows"):
        analyze_observer_gain([[1.0]], [[1.0]], [[1.0]], [[3.0], [1.0]])


def test_bounded_real_certificate_scalar_closed_form() -> None:
    """A = C = H = 1, L_ob = 3 (A_c = -2, gamma = 1/2), U = 1: delta = (1/gamma^2 - U^2)/2 = 3/2;
    the stabilising root of X^2 - 4 X + (U^2 + delta) = 0 (A_c + X < 0) is X = 2 - sqrt(3/2);
    the scale is c = max(2 q_lower/delta, 1e-3/-lambda_max) = 2.002/1.5, so Gamma = c X,
    Q = c delta/2 = 1.001 (= q_lower: Q > I just holds), eps = c, Y = Gamma L_ob."""
    d = bounded_real_certificate([[1.0]], [[1.0]], [[1.0]], [[3.0]], 1.0)
    c = 2 * 1.001 / 1.5
    assert d.eps == pytest.approx(c, rel=1e-12)
    assert d.Gamma[0, 0] == pytest.approx(c * (2 - np.sqrt(1.5)), rel=1e-10)  # Riccati solve ~1e-15
    assert d.Q[0, 0] == pytest.approx(1.001, rel=1e-12)
    assert d.Y[0, 0] == pytest.approx(3 * d.Gamma[0, 0], rel=1e-12)
    assert d.U == 1.0 and d.L_ob[0, 0] == 3.0 and d.report is None
    assert d.certificate.valid and [x.name for x in d.certificate.checks][-1].startswith("Q - I")
    # with q_lower <= 1 the flagged Q > I check is not asked for
    d0 = bounded_real_certificate([[1.0]], [[1.0]], [[1.0]], [[3.0]], 1.0, q_lower=0.5)
    assert d0.eps == pytest.approx(2 * 0.5 / 1.5, rel=1e-12)
    assert not any(x.name.startswith("Q - I") for x in d0.certificate.checks)
    # H = 0: gamma = 0, any U is tolerated (delta = 1); the Riccati equation is linear: X = (U^2 + 1)/4
    d1 = bounded_real_certificate([[1.0]], [[1.0]], [[0.0]], [[3.0]], 1.0)
    assert d1.certificate.valid
    assert d1.Gamma[0, 0] / d1.eps == pytest.approx(2.0 / 4, rel=1e-10)


def test_bounded_real_boundary_and_reasons() -> None:
    """U gamma = 1 exactly (U = U_sup = 2 in the scalar case) is infeasible, with the numbers in the
    reason; just below it the certificate exists.  A non-Hurwitz A_c is refused with its abscissa."""
    with pytest.raises(InfeasibleError) as exc:
        bounded_real_certificate([[1.0]], [[1.0]], [[1.0]], [[3.0]], 2.0)
    assert exc.value.reason == (
        "U ||(sI - A_c)^-1 H||_inf = 2 * 0.5 = 1 >= 1 (bounded-real lemma; U must be < 2)"
    )
    assert str(exc.value).startswith("(14) is infeasible for this L_ob: ")
    assert bounded_real_certificate([[1.0]], [[1.0]], [[1.0]], [[3.0]], 1.99).certificate.valid
    with pytest.raises(InfeasibleError) as exc2:
        certify_observer_gain([[1.0]], [[1.0]], [[1.0]], [[0.5]], 0.1)
    assert exc2.value.reason == "A - L_ob C is not Hurwitz (max Re eig = 0.5)"
    assert str(exc2.value).startswith("(14) is infeasible for this L_ob: A - L_ob C")
    with pytest.raises(ValueError, match="^q_lower must be > 0"):
        bounded_real_certificate([[1.0]], [[1.0]], [[1.0]], [[3.0]], 1.0, q_lower=0.0)
    with pytest.raises(ValueError, match="^U must be >= 0"):
        bounded_real_certificate([[1.0]], [[1.0]], [[1.0]], [[3.0]], -1.0)
    with pytest.raises(ValueError, match="^L_ob must have 1 columns"):
        bounded_real_certificate([[1.0]], [[1.0]], [[1.0]], [[3.0, 1.0]], 1.0)


def _pbh_threshold_delta(a: np.ndarray, c0: float, rtol: float) -> tuple[float, float]:
    """For A = diag(a), C = [[c0, delta]]: the delta at which sigma_min([lam I - A; C]) at lam = a[1]
    equals rtol * max(1, ||[A; C]||_2), from the (linear in delta) singular value at delta = 1e-3."""
    A = np.diag(a)

    def smin(delta: float) -> float:
        M = np.vstack([a[1] * np.eye(2) - A, [[c0, delta]]])
        return float(np.linalg.svd(M, compute_uv=False)[-1])

    slope = smin(1e-3) / 1e-3
    scale = max(1.0, float(np.linalg.norm(np.vstack([A, [[c0, 1e-6]]]), 2)))
    return rtol * scale / slope, scale


@pytest.mark.parametrize("a, c0", [((-0.1, -0.2), 0.5), ((-1.0, -3.0), 1.0)])
def test_check_observable_pbh_boundary(a: tuple[float, float], c0: float) -> None:
    """The PBH threshold is 1e-6 x max(1, ||[A; C]||_2): with the second mode observed through
    delta only, delta at 1.03x the threshold is accepted and 0.97x refused, naming the eigenvalue
    (first plant: norm < 1, so the max(1, .) floor applies; second: spectral norm 3, Frobenius
    norm 3.3 -- 10 % apart, so the spectral norm is the one used)."""
    d_star, scale = _pbh_threshold_delta(np.array(a), c0, 1e-6)
    A = np.diag(a)
    check_observable(A, [[c0, 1.03 * d_star]])
    with pytest.raises(ValueError) as exc:
        check_observable(A, [[c0, 0.97 * d_star]])
    msg = str(exc.value)
    assert msg.startswith(f"(A, C) is not observable (PBH test): eigenvalue {a[1]:.6g}")
    assert f"<= 1e-06 * {scale:.3g}" in msg and msg.endswith(
        "Arsal et al. (2024) Assumption 1 fails"
    )
    with pytest.raises(ValueError, match="^C must have 2 columns"):
        check_observable(A, [[1.0, 1.0, 1.0]])


def test_obstruction_closed_forms() -> None:
    """controller_lmi_obstruction on cases by hand (zeta_M = 0.8, zeta_m = 0.4, Lambda = 0.25, U = 0.6):
    * A = diag(1, -1), B = e2, H = (0.5, 0.3): the unstable mode w = e1 has B^T w = 0, so
      congruence w^* M0 w = zeta_M Lambda + zeta_M 0.25 = 0.4, printed 0.2 + 0.64 x 0.25 + 0.36/0.4
      = 1.26 -- obstructed whatever kappa;
    * A = rotation (eigenvalues +-j), B = I, H = 0: value zeta_M Lambda - kappa = 0.2 - kappa,
      decided by kappa on either side of 0.2; the eigenvalue reported is +j."""
    d = ControllerLMIData(kappa=5.0, zeta_max=0.8, zeta_min=0.4, Lambda=0.25, U=0.6)
    A, B, H = np.diag([1.0, -1.0]), np.array([[0.0], [1.0]]), np.array([[0.5], [0.3]])
    ob = controller_lmi_obstruction(A, B, H, d)
    assert ob.obstructed and ob.form == "congruence" and ob.eigenvalue == 1.0
    assert ob.value == pytest.approx(0.4, rel=1e-12)
    np.testing.assert_allclose(np.abs(ob.w), [1.0, 0.0], atol=1e-15)
    assert ob.terms == pytest.approx(
        {"zeta_M Lambda ||w||^2": 0.2, "w^* (zeta_M H H^T) w": 0.2, "kappa ||B^T w||^2": 0.0},
        abs=1e-12,
    )
    assert ob.reason.startswith(
        "(45, congruence form) is infeasible for every S > 0: for A^T w = 1 w"
    )
    assert "w^* M0 w = 0.4 >= 0" in ob.reason and ob.reason.endswith("w^*(zeta_M H H^T)w = 0.4")
    pr = controller_lmi_obstruction(A, B, H, d, form="printed")
    assert pr.obstructed and pr.value == pytest.approx(1.26, rel=1e-12)
    assert pr.terms["w^* (zeta_M^2 H H^T + U^2/zeta_m I) w"] == pytest.approx(1.06, rel=1e-12)
    rot = np.array([[0.0, 1.0], [-1.0, 0.0]])
    for kappa, obstructed in [(0.2 - 1e-9, True), (0.2 + 1e-9, False)]:
        dk = ControllerLMIData(kappa=kappa, zeta_max=0.8, zeta_min=0.4, Lambda=0.25, U=0.6)
        o = controller_lmi_obstruction(rot, np.eye(2), np.zeros((2, 1)), dk)
        assert o.obstructed is obstructed and o.eigenvalue == 1j
        assert o.value == pytest.approx(0.2 - kappa, abs=1e-14)
        assert (
            np.iscomplexobj(o.w)
            and np.linalg.norm(rot.T @ o.w - 1j * o.w) < 1e-14
            and np.linalg.norm(o.w) == pytest.approx(1.0)
        )
    ok = controller_lmi_obstruction(rot, np.eye(2), np.zeros((2, 1)), d)
    assert ok.reason == (
        "no obstruction: on every eigenspace of A^T with Re lam >= 0 the S-independent part is "
        "negative (worst -4.8 at lam = 0+1j)"
    )
    with pytest.raises(ValueError, match="^form must be one of"):
        controller_lmi_obstruction(A, B, H, d, form="paper")  # type: ignore[arg-type]


def test_consensus_spectral_abscissa_closed_form_and_gain_completion() -> None:
    """Scalar agents x' = u on K3 (Laplacian eigenvalues 0, 3, 3), K = 1: the disagreement modes are
    A - 3 B K = -3.  The completion of K = mu B^T P with a given P22 is that P itself."""
    L = graphs.laplacian(np.ones((3, 3)) - np.eye(3))
    assert consensus_spectral_abscissa([[0.0]], [[1.0]], [[1.0]], L) == pytest.approx(
        -3.0, rel=1e-12
    )
    assert consensus_spectral_abscissa([[0.5]], [[1.0]], [[2.0]], L) == pytest.approx(
        -5.5, rel=1e-12
    )
    P = np.array([[2.0, 0.5], [0.5, 3.0]])
    B = np.array([[0.0], [1.0]])
    f = factor_consensus_gain(0.5 * B.T @ P, B, 0.5)
    # U1 = e2 (up to sign), U2 = e1 (up to sign): P~22 = P_11 = 2 reproduces P exactly
    np.testing.assert_allclose(f.completion([[2.0]]), P, atol=1e-14)
    assert f.P22_min[0, 0] == pytest.approx(0.5**2 / 3.0, rel=1e-12)  # P12^2 / P22 (Schur)
    np.testing.assert_allclose(
        f.completion(), [[2 * 0.5**2 / 3.0 + 1.0, 0.5], [0.5, 3.0]], atol=1e-14
    )
    with pytest.raises(ValueError, match="^P22_tilde must be 1x1"):
        f.completion(np.eye(2))
    with pytest.raises(ValueError, match="^K must have 1 rows"):
        factor_consensus_gain(np.ones((2, 2)), B, 0.5)
    with pytest.raises(ValueError, match="^K must have 2 rows"):
        consensus_spectral_abscissa(np.zeros((2, 2)), np.ones((2, 2)), np.ones((1, 2)), L)


def _assert_rigorously_proved(cert: object) -> None:
    """Every item of a synthesis certificate is proved by the interval verifier, and each matrix
    check's rigorous margin agrees with its float margin (exact small data: enclosures a few ulps
    wide, so 1e-9 relative is generous)."""
    assert cert.proved  # type: ignore[attr-defined]
    for i, chk in enumerate(cert.checks):  # type: ignore[attr-defined]
        v = cert.check_verification(i)  # type: ignore[attr-defined]
        assert v.status == "proved", (chk.name, v)
        assert v.margin == pytest.approx(chk.margin, rel=1e-9, abs=1e-12), chk.name


def test_observer_synthesis_scalar_min_norm_band() -> None:
    """Scalar (44) with A = C = H = U = 1, Gamma >= 1, Q >= 1.001: by Schur, (44) < 0 needs
    y > g + (e + q + g^2/e)/2 >= 2 g + q/2 >= 2.5005 (e = g, g = 1, q = 1.001), so f* = min |Y| = 2.5005
    (up to the 1e-6 solver margin).  The min_Y design lies in the band f* < |Y| <= 1.05 f* (backoff);
    its reported L_ob = Gamma^-1 Y, U and certificate match a recomputation, and the certificate
    is proved with a positive margin."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        d = synthesize_observer([[1.0]], [[1.0]], [[1.0]], 1.0)
    f_star = 2.5005
    assert f_star - 1e-5 < abs(d.Y[0, 0]) <= 1.05 * f_star + 1e-5  # 1e-5: margin 1e-6 + solver 1e-8
    # an interior point of the band, not the boundary minimiser: (14) margin far above the 1e-6 solver margin
    assert abs(d.Y[0, 0]) > f_star + 1e-3 and d.certificate.checks[0].margin > 1e-4
    assert d.L_ob[0, 0] == pytest.approx(d.Y[0, 0] / d.Gamma[0, 0], rel=1e-12)
    assert d.Gamma[0, 0] >= 1.0 - 1e-7 and d.Q[0, 0] >= 1.001 - 1e-7 and d.U == 1.0
    again = check_condition14([[1.0]], [[1.0]], [[1.0]], d.L_ob, d.Gamma, d.Q, d.eps, 1.0)
    assert again.valid and again.min_margin == pytest.approx(d.certificate.min_margin, rel=1e-12)
    assert d.certificate.min_margin > 1e-7 and d.report is not None and d.report.status == "optimal"
    assert d.report.solver == "CLARABEL"
    _assert_rigorously_proved(d.certificate)
    # backoff = 0.5 widens the band to (f*, 1.5 f*]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        d2 = synthesize_observer([[1.0]], [[1.0]], [[1.0]], 1.0, backoff=0.5)
    assert f_star - 1e-5 < abs(d2.Y[0, 0]) <= 1.5 * f_star + 1e-5 and d2.certificate.valid


def test_synthesis_arguments_are_checked_before_solving() -> None:
    """Bad arguments of the synthesis functions are refused by name before any solve."""
    A, C, H = AUV_A, AUV_C, AUV_H
    with pytest.raises(ValueError, match="^U must be >= 0"):
        synthesize_observer(A, C, H, -0.1)
    with pytest.raises(ValueError, match="^q_lower must be > 0"):
        synthesize_observer(A, C, H, 0.1, q_lower=0.0)
    with pytest.raises(ValueError, match="^gamma_lower must be > 0"):
        synthesize_observer(A, C, H, 0.1, gamma_lower=-1.0)
    with pytest.raises(ValueError, match="^objective must be 'min_Y' or 'feasibility', got 'max'$"):
        synthesize_observer(A, C, H, 0.1, objective="max")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="^backoff must be > 0"):
        synthesize_observer(A, C, H, 0.1, backoff=0.0)
    with pytest.raises(ValueError, match="^H must have 6 rows"):
        synthesize_observer(A, C, np.ones((5, 3)), 0.1)
    with pytest.raises(ValueError, match="^C must have 6 columns"):
        synthesize_observer(A, np.ones((3, 5)), H, 0.1)
    with pytest.raises(ValueError, match="^A must be square"):
        certify_observer_gain(np.ones((6, 5)), C, H, np.ones((6, 3)), 0.1)
    with pytest.raises(ValueError, match="^L_ob must have 3 columns"):
        certify_observer_gain(A, C, H, np.ones((6, 2)), 0.1)
    with pytest.raises(ValueError, match="^U must be >= 0"):
        certify_observer_gain(A, C, H, np.ones((6, 3)), -0.1)
    d = ControllerLMIData(kappa=1.0, zeta_max=0.5, zeta_min=0.3, Lambda=0.1, U=0.2)
    with pytest.raises(ValueError, match="^mu must be > 0"):
        synthesize_controller(A, AUV_B, H, d, 0.0)
    with pytest.raises(ValueError, match="^backoff must be > 0"):
        synthesize_controller(A, AUV_B, H, d, 0.1, backoff=-1.0)
    with pytest.raises(ValueError, match="^form must be one of"):
        synthesize_controller(A, AUV_B, H, d, 0.1, form="paper")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="^B must have 6 rows"):
        synthesize_controller(A, np.ones((5, 3)), H, d, 0.1)
    with pytest.raises(
        ValueError, match="^objective must be 'feasibility' or 'min_theta_bar', got 'max'$"
    ):
        synthesize_controller(-np.eye(2), np.eye(2), np.eye(2), d, 0.1, objective="max")  # type: ignore[arg-type]


def test_controller_infeasible_reasons() -> None:
    """Each route to 'infeasible' names its cause (scalar/2-state LMIs, solved in milliseconds):
    * A = diag(1, -1), B = e2: the analytic obstruction (w = e1, B^T w = 0) refuses without a
      solve, and with check_obstruction=False the solver's verdict carries the same reason;
    * A = -1, B = H = 0, zeta_M = zeta_m = Lambda = 1, U = 1.5: (15) needs
      U^2/zeta_m < 2p - zeta_M Lambda p^2 <= 1 for some p > 0, impossible (2.25 > 1), while
      A is Hurwitz, so no analytic reason exists and the error says so."""
    d = ControllerLMIData(kappa=5.0, zeta_max=0.8, zeta_min=0.4, Lambda=0.25, U=0.6)
    A, B, H = np.diag([1.0, -1.0]), np.array([[0.0], [1.0]]), np.array([[0.5], [0.3]])
    why = controller_lmi_obstruction(A, B, H, d).reason
    with pytest.raises(InfeasibleError) as e1:
        synthesize_controller(A, B, H, d, 0.1)
    assert e1.value.reason == why and str(e1.value).startswith(
        "controller LMI (45, congruence form) is infeasible: "
    )
    with pytest.raises(InfeasibleError) as e2:
        synthesize_controller(A, B, H, d, 0.1, check_obstruction=False)
    assert e2.value.reason == why and "(solver CLARABEL, status 'infeasible')" in str(e2.value)
    d2 = ControllerLMIData(kappa=0.0, zeta_max=1.0, zeta_min=1.0, Lambda=1.0, U=1.5)
    with pytest.raises(InfeasibleError) as e3:
        synthesize_controller([[-1.0]], [[0.0]], [[0.0]], d2, 0.1)
    assert e3.value.reason == (
        "no analytic reason found (A has no eigenvalue with Re >= 0: every direction of (45) depends on S)"
    )


def test_observer_synthesis_infeasible_beyond_the_dc_gain_bound() -> None:
    """Double integrator measured in position with the disturbance 2 d on the measured state
    (A = [[0, 1], [0, 0]], C = [1, 0], H = 2 e1): the error transfer is 2 [s; -l2]/(s^2 + l1 s + l2),
    whose second entry is exactly 2 at w = 0 for EVERY stabilising L_ob, so ||.||_inf >= 2 and (44)
    is infeasible for U >= 1/2 (U = 0.8: the bounded-real reason with 1/U = 1.25, the solver's
    verdict named); U = 0.45 is feasible (L_ob = (10, 1) reaches the norm 2), and the returned gain
    meets U ||.||_inf < 1 when re-analysed."""
    A, C, H = np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[1.0, 0.0]]), np.array([[2.0], [0.0]])
    reason = (
        "equivalently (bounded-real lemma) no L_ob gives A - L_ob C Hurwitz with "
        "||(sI - A + L_ob C)^-1 H||_inf < 1/U = 1.25"
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(InfeasibleError) as e1:
            synthesize_observer(A, C, H, 0.8)
        assert e1.value.reason == reason
        assert str(e1.value).startswith(
            "observer LMI (44), min ||Y|| is infeasible (solver CLARABEL, status 'infeasible')"
        )
        with pytest.raises(InfeasibleError) as e2:
            synthesize_observer(A, C, H, 0.8, objective="feasibility")
        assert e2.value.reason == reason
        assert str(e2.value).startswith(
            "observer LMI (44) is infeasible (solver CLARABEL, status 'infeasible')"
        )
        d = synthesize_observer(A, C, H, 0.45)
    assert analyze_observer_gain(A, C, H, np.array([[10.0], [1.0]])).hinf == pytest.approx(
        2.0, rel=1e-9
    )
    an = analyze_observer_gain(A, C, H, d.L_ob)
    assert an.hurwitz and 0.45 * an.hinf < 1.0 and d.certificate.min_margin > 1e-7


def test_observer_designs_accept_u_zero_and_ask_q_above_identity_only_above_one() -> None:
    """U = 0 (linear agents) is a valid input of all three observer designs; q_lower = 1 exactly
    asks only Q >= I of the solver, so the flagged strict Q > I check is not added (it is for
    q_lower > 1).  Scalar A = C = H = 1, L_ob = 3 (U_sup = 2)."""
    one = [[1.0]]

    def names(d: object) -> list[str]:
        return [c.name for c in d.certificate.checks]  # type: ignore[attr-defined]

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for U in (0.0, 1.0):
            designs = [
                synthesize_observer(one, one, one, U, q_lower=1.0),
                certify_observer_gain(one, one, one, [[3.0]], U, q_lower=1.0),
                bounded_real_certificate(one, one, one, [[3.0]], U, q_lower=1.0),
            ]
            for d in designs:
                assert d.U == U and d.certificate.valid, d.certificate.failures()
                assert names(d) == ["(14)", "Gamma > 0", "Q > 0"]
                assert d.Q[0, 0] >= 1.0 - 1e-7  # the solver's Q >= q_lower I (to its accuracy)


def test_controller_min_theta_bar_scalar_band() -> None:
    """Scalar (15) with A = -1, kappa = 0 (B irrelevant), H = 0, zeta_M = zeta_m = Lambda = 1, U = 0.5:
    LHS + theta = -2p + p^2 + 0.25 + theta <= 0 for some p > 0 iff theta <= 0.75 (p = 1), so the
    smallest thetabar is 4/3.  min_theta_bar returns thetabar in [4/3, 1.05 x 4/3] (backoff), and
    every reported number is recomputed from the returned S: P = S^-1, K = mu B^T P,
    theta = 1/thetabar, the (45) and (15) margins, theorem1_holds."""
    d = ControllerLMIData(kappa=0.0, zeta_max=1.0, zeta_min=1.0, Lambda=1.0, U=0.5)
    A, B, H = [[-1.0]], [[1.0]], [[0.0]]
    des = synthesize_controller(A, B, H, d, 0.3, objective="min_theta_bar")
    assert (
        4 / 3 - 1e-5 <= des.theta_bar <= 1.05 * 4 / 3 + 1e-5
    )  # 1e-5: LMI margin 1e-6, solver 1e-8
    assert des.P[0, 0] == pytest.approx(1 / des.S[0, 0], rel=1e-12)
    assert des.K[0, 0] == pytest.approx(0.3 * des.P[0, 0], rel=1e-12)
    assert des.theta == 1 / des.theta_bar and des.form == "congruence" and des.theorem1_holds
    assert [c.name for c in des.certificate.checks] == [
        "(45) congruence",
        "S > 0",
        "(15) LHS + theta I",
        "P > 0",
    ]
    m = {c.name: c.margin for c in des.certificate.checks}
    assert m["(45) congruence"] == pytest.approx(
        -_lmax(lmi45_matrix(A, B, H, des.S, des.theta_bar, d)), rel=1e-12
    )
    # stage 2 is an interior point of {thetabar <= 1.05 thetabar*}: strictly above the stage-1 optimum
    # (which sits on the LMI boundary, margin ~ the 1e-6 solver margin), with a margin far above it
    assert des.theta_bar > 4 / 3 + 1e-3 and m["(45) congruence"] > 1e-4
    p = des.P[0, 0]
    assert m["(15) LHS + theta I"] == pytest.approx(2 * p - p**2 - 0.25 - des.theta, rel=1e-9)
    assert (
        des.report is not None
        and des.report.status == "optimal"
        and des.report.solver == "CLARABEL"
    )
    _assert_rigorously_proved(des.certificate)
    # the feasibility objective is not bound to the band, but is certified the same way
    feas = synthesize_controller(A, B, H, d, 0.3)
    assert feas.certificate.valid and feas.theta_bar >= 4 / 3 - 1e-5
    # printed form: (45) holds at its solution but (15) does not (here); theorem1_holds reports
    # exactly the recomputed (15) check
    pr = synthesize_controller(A, B, H, d, 0.3, form="printed", objective="min_theta_bar")
    assert pr.certificate.checks[0].name == "(45) printed" and pr.certificate.checks[0].passed
    c15 = [c for c in pr.certificate.checks if c.name in ("(15) LHS + theta I", "P > 0")]
    recheck = check_condition15(A, B, H, pr.P, pr.theta, d, tol=c15[0].tol)
    assert pr.theorem1_holds == recheck.checks[0].passed == recheck.valid
    assert pr.theorem1_holds is False and not pr.certificate.valid


def test_bounded_real_margin_floor_and_certify_observer_gain_numbers() -> None:
    """bounded_real_certificate scales to an eigenvalue margin of at least 1e-3: with q_lower = 1e-6
    the Q floor is inactive and the (14) margin is exactly 1e-3.  certify_observer_gain reports
    Y = Gamma L_ob and U as given, asks Q > I only for q_lower > 1, and without the precheck the
    solver's own verdict above U_sup = 2 is 'infeasible'."""
    one = [[1.0]]
    d = bounded_real_certificate(one, one, one, [[3.0]], 1.0, q_lower=1e-6)
    m = {c.name: c.margin for c in d.certificate.checks}
    assert m["(14)"] == pytest.approx(1e-3, rel=1e-9)
    # independently: c = 1e-3 / -lambda_max(M1), M1 = (14) at Gamma = X, Q = delta/2, eps = 1
    X = 2 - np.sqrt(1.5)
    c = 1e-3 / -_lmax(condition14_matrix(one, one, one, [[3.0]], [[X]], [[0.75]], 1.0, 1.0))
    assert d.eps == pytest.approx(c, rel=1e-9)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        g = certify_observer_gain(one, one, one, [[3.0]], 1.0)
        assert g.Y[0, 0] == pytest.approx(3.0 * g.Gamma[0, 0], rel=1e-12) and g.U == 1.0
        assert g.certificate.valid and g.certificate.min_margin > 1e-7
        assert g.certificate.checks[-1].name.startswith("Q - I") and g.Q[0, 0] >= 1.001 - 1e-7
        g2 = certify_observer_gain(one, one, one, [[3.0]], 1.0, q_lower=0.5)
        assert [x.name for x in g2.certificate.checks] == ["(14)", "Gamma > 0", "Q > 0"]
        assert g.report is not None and g.report.solver == "CLARABEL"
        with pytest.raises(
            InfeasibleError,
            match=r"^condition \(14\) with L_ob fixed is infeasible \(solver CLARABEL, status 'infeasible'\)$",
        ):
            certify_observer_gain(one, one, one, [[3.0]], 2.5, precheck=False)


def test_critical_eigenspace_threshold_and_no_critical_mode() -> None:
    """Only eigenvalues with Re >= -1e-9 ||A||_2 count as critical: A = diag(-1.5e-9, -1, -1, -1)
    (||A||_2 = 1, Frobenius norm sqrt 3) has none -- the obstruction says so, with no witness;
    A = diag(0, -1) has the zero mode, with a real witness.  With B = e1 and kappa = zeta_M Lambda
    the S-independent part is exactly 0 on it, and 0 already obstructs ((45) needs < 0 there)."""
    d = ControllerLMIData(kappa=0.0, zeta_max=0.5, zeta_min=0.5, Lambda=1.0, U=0.0)
    z4 = np.zeros((4, 1))
    none = controller_lmi_obstruction(np.diag([-1.5e-9, -1.0, -1.0, -1.0]), z4, z4, d)
    assert (
        not none.obstructed and none.value == -np.inf and none.eigenvalue is None and none.w is None
    )
    assert none.terms == {} and none.reason == (
        "A has no eigenvalue with Re >= 0: every direction of (45) depends on S"
    )
    z = np.zeros((2, 1))
    zero = controller_lmi_obstruction(np.diag([0.0, -1.0]), z, z, d)
    assert zero.obstructed and zero.eigenvalue == 0 and zero.value == pytest.approx(0.5, rel=1e-12)
    assert np.isrealobj(zero.w) and abs(zero.w[0]) == pytest.approx(1.0, rel=1e-12)
    tie = ControllerLMIData(kappa=0.5, zeta_max=0.5, zeta_min=0.5, Lambda=1.0, U=0.0)
    at0 = controller_lmi_obstruction(np.diag([0.0, -1.0]), [[1.0], [0.0]], z, tie)
    assert at0.value == 0.0 and at0.obstructed


def test_gain_factorisation_boundaries() -> None:
    """factor_consensus_gain: B = [0; I2], K = 0.1 [I, M] with M = [[1, a], [0, 1]], mu = 1:
    P~11 = 0.1 M, so the asymmetry is ||M - M^T||_F / ||M||_F = sqrt 2 a / sqrt(2 + a^2) and the
    residual of the symmetrised factorisation ||(M - M^T)/2||_F / ||[I, M]||_F
    = (a / sqrt 2) / sqrt(4 + a^2) (both relative: the 0.1 puts ||P~11|| and ||K|| below 1, where
    an absolute floor would show); the default asymmetry_tol 1e-3 decides a = 1e-3 (1 -+ 1e-2), and
    lambda_min(P~11) = 0.1 (1 - a/2) is positive but below 1.  Rank: B = diag(1.5, s) is refused
    at s = 1.2e-12 and accepted at 1.8e-12 (threshold 1e-12 x max(1, max |R|) = 1.5e-12)."""
    B = np.vstack([np.zeros((2, 2)), np.eye(2)])
    for a, ok in [(1e-3 * (1 - 1e-2), True), (1e-3 * (1 + 1e-2), False)]:
        K = 0.1 * np.hstack([np.eye(2), np.array([[1.0, a], [0.0, 1.0]])])
        f = factor_consensus_gain(K, B, 1.0)
        assert f.asymmetry == pytest.approx(np.sqrt(2) * a / np.sqrt(2 + a**2), rel=1e-9)
        assert f.residual == pytest.approx((a / np.sqrt(2)) / np.sqrt(4 + a**2), rel=1e-9)
        assert f.factorisable is ok and f.lambda_min_P11 == pytest.approx(
            0.1 * (1 - a / 2), rel=1e-9
        )
        assert np.isfinite(f.P22_min).all()  # P~11 > 0: the Schur bound exists
    # the caller's asymmetry_tol replaces the default on both sides
    K_lo = 0.1 * np.hstack([np.eye(2), np.array([[1.0, 0.99e-3], [0.0, 1.0]])])
    assert not factor_consensus_gain(K_lo, B, 1.0, asymmetry_tol=0.5e-3).factorisable
    assert factor_consensus_gain(K, B, 1.0, asymmetry_tol=2e-3).factorisable  # a = 1.01e-3
    K_indef = np.hstack([np.eye(2), np.diag([1.0, -1.0])])
    assert np.isnan(factor_consensus_gain(K_indef, B, 1.0).P22_min).all()
    K_sing = np.hstack([np.eye(2), np.diag([1.0, 0.0])])  # P~11 = diag(1, 0): only semidefinite
    fs = factor_consensus_gain(K_sing, B, 1.0)
    assert fs.lambda_min_P11 == 0.0 and not fs.factorisable
    with pytest.raises(ValueError, match=r"^B must have full column rank to factor K = mu B\^T P$"):
        factor_consensus_gain(np.ones((2, 2)), np.diag([1.5, 1.2e-12]), 1.0)
    assert factor_consensus_gain(np.diag([1.5, 1.8e-12]), np.diag([1.5, 1.8e-12]), 1.0).factorisable
    with pytest.raises(ValueError, match="^B must be a 2-D matrix"):
        factor_consensus_gain(np.ones((1, 2)), np.ones(2), 1.0)
    L3 = graphs.laplacian(np.ones((3, 3)) - np.eye(3))
    with pytest.raises(ValueError, match="^A must be square"):
        consensus_spectral_abscissa(np.ones((1, 2)), [[1.0]], [[1.0]], L3)
    with pytest.raises(ValueError, match="^B must have 1 rows"):
        consensus_spectral_abscissa([[0.0]], np.ones((2, 1)), [[1.0]], L3)
    with pytest.raises(ValueError, match="^laplacian must be square"):
        consensus_spectral_abscissa([[0.0]], [[1.0]], [[1.0]], np.ones((2, 3)))
    with pytest.raises(ValueError, match="^K must have 1 columns"):
        consensus_spectral_abscissa([[0.0]], [[1.0]], [[1.0, 2.0]], L3)
    adj = np.zeros((3, 3))
    adj[0, 1] = 1.0  # node 2 isolated: two zero Laplacian eigenvalues
    with pytest.raises(
        ValueError, match=r"^the Laplacian has 2 zero eigenvalues; consensus needs exactly one"
    ):
        consensus_spectral_abscissa([[0.0]], [[1.0]], [[1.0]], graphs.laplacian(adj))


def test_synthesis_certificates_use_the_callers_tol() -> None:
    """A tol passed to the synthesis functions is the threshold of every check they certify (scalar
    cases, milliseconds): the observer designs' (14), Gamma, Q, Q - I checks, and the controller's
    (45) and S > 0 checks; its (15) check uses tol / ||S||^2 (floored at 1e-12 ||LHS||)."""
    # tol below the 1e-3 margins these designs have, far above the default 1e-7
    one, tol = [[1.0]], 1e-4
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        designs = [
            synthesize_observer(one, one, one, 1.0, tol=tol),
            certify_observer_gain(one, one, one, [[3.0]], 1.0, tol=tol),
            bounded_real_certificate(one, one, one, [[3.0]], 1.0, tol=tol),
        ]
    for d in designs:
        assert [c.tol for c in d.certificate.checks] == [tol] * 4
    dc = ControllerLMIData(kappa=0.0, zeta_max=1.0, zeta_min=1.0, Lambda=1.0, U=0.5)
    des = synthesize_controller([[-1.0]], [[1.0]], [[0.0]], dc, 0.3, tol=tol)
    tols = {c.name: c.tol for c in des.certificate.checks}
    assert tols["(45) congruence"] == tol and tols["S > 0"] == tol
    lhs = abs(condition15_matrix([[-1.0]], [[1.0]], [[0.0]], des.P, dc)[0, 0])
    expected = max(tol / max(1.0, des.S[0, 0]) ** 2, 1e-12 * max(1.0, lhs))
    assert tols["(15) LHS + theta I"] == pytest.approx(expected, rel=1e-12)
    assert des.certificate.valid
    # two decoupled copies: S is 2x2 with ||S||_2 > 1, and its spectral (not Frobenius) norm scales tol
    two = synthesize_controller(-np.eye(2), np.eye(2), np.zeros((2, 1)), dc, 0.3, tol=tol)
    s2 = float(np.linalg.norm(two.S, 2))
    lhs2 = float(
        np.linalg.norm(condition15_matrix(-np.eye(2), np.eye(2), np.zeros((2, 1)), two.P, dc), 2)
    )
    assert s2 > 1.0 and np.linalg.norm(two.S) > 1.2 * s2  # the two norms are far apart here
    expected2 = max(tol / s2**2, 1e-12 * max(1.0, lhs2))
    assert {c.name: c.tol for c in two.certificate.checks}["(15) LHS + theta I"] == pytest.approx(
        expected2, rel=1e-12
    )
    # a tiny tol with ||LHS||_2 > 1 (A = -3 I): the floor is 1e-12 x the spectral norm of LHS(15)
    big = synthesize_controller(-3.0 * np.eye(2), np.eye(2), np.zeros((2, 1)), dc, 0.3, tol=1e-14)
    lhs3 = condition15_matrix(-3.0 * np.eye(2), np.eye(2), np.zeros((2, 1)), big.P, dc)
    assert np.linalg.norm(lhs3, 2) > 1.0 and np.linalg.norm(lhs3) > 1.2 * np.linalg.norm(lhs3, 2)
    tol_big = {c.name: c.tol for c in big.certificate.checks}["(15) LHS + theta I"]
    assert tol_big == pytest.approx(1e-12 * float(np.linalg.norm(lhs3, 2)), rel=1e-12)
    # a tiny tol: the (15) tol is then the round-off floor 1e-12 x max(1, ||LHS||) (||LHS|| < 1 here)
    tiny = synthesize_controller([[-1.0]], [[1.0]], [[0.0]], dc, 0.3, tol=1e-14)
    lhs_t = abs(condition15_matrix([[-1.0]], [[1.0]], [[0.0]], tiny.P, dc)[0, 0])
    assert lhs_t < 1.0
    assert {c.name: c.tol for c in tiny.certificate.checks}["(15) LHS + theta I"] == 1e-12


def test_hinf_norm_negligible_and_tiny_systems() -> None:
    """A = diag(-1, -3), B = e1, C = [eps, 1]: G = eps/(s + 1) (the second mode is not excited), its
    Markov parameters are eps (-1)^j, relative to ||B|| ||C|| ~ 1 (the j = 1 term is not scaled up by
    ||A|| = 3: they are divided by ||A||^j); at or below the
    round-off level 1e-14 (eps = 4e-15) G is taken as 0, above it (eps = 2.5e-14) the norm eps at
    w = 0 is returned.  A tiny but genuine G = 1e-310/(s + 1) (B = C = 1e-155) evaluates to
    subnormal numbers <= 1e-300 at the candidate frequencies, so the frequency-grid start is
    used; the norm 1e-310 is still found (subnormals carry ~14 digits at 1e-310)."""
    A = np.diag([-1.0, -3.0])
    assert hinf_norm_peak(A, [[1.0], [0.0]], [[4e-15, 1.0]]) == (0.0, 0.0)
    # exactly at the threshold (||C B|| = 1e-14 = 1e-14 ||B|| ||C|| in floating point): still 0
    assert hinf_norm_peak(A, [[1.0], [0.0]], [[1e-14, 1.0]]) == (0.0, 0.0)
    g, w = hinf_norm_peak(A, [[1.0], [0.0]], [[2.5e-14, 1.0]])
    assert g == pytest.approx(2.5e-14, rel=1e-9, abs=0.0) and w == 0.0
    # the threshold is relative to ||B||_2 ||C||_2: B = [e1, e3] (||B||_2 = 1, Frobenius sqrt 2) and
    # C = [1.2e-14, 1, 0] give ||C B|| = 1.2e-14 > 1e-14 (kept); C scaled by 10 with 0.5e-14
    # gives 5e-14 <= 1e-14 x 10 (taken as 0)
    A3, B3 = np.diag([-1.0, -3.0, -5.0]), np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
    assert hinf_norm_peak(A3, B3, [[1.2e-14, 1.0, 0.0]])[0] == pytest.approx(
        1.2e-14, rel=1e-9, abs=0.0
    )
    assert hinf_norm_peak(A3, B3, [[0.5e-13, 10.0, 0.0]]) == (0.0, 0.0)
    g, w = hinf_norm_peak([[-1.0]], [[1e-155]], [[1e-155]])
    assert g == pytest.approx(1e-310, rel=1e-9, abs=0.0) and 0.0 <= w < 1e-4


def _lying_solver(problem: object, **_: object) -> SolveReport:
    """Stands in for solve_checked: claims 'optimal' but leaves a point that violates the LMI --
    every symmetric variable I, every other matrix variable 0, every scalar 1."""
    for v in problem.variables():  # type: ignore[attr-defined]
        if v.shape == ():
            v.value = 1.0
        elif v.is_symmetric():
            v.value = np.eye(v.shape[0])
        else:
            v.value = np.zeros(v.shape)
    return SolveReport("optimal", "CLARABEL", 0.0, 1.0)


def test_a_wrong_solver_answer_is_caught_by_the_certificate(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The solver is never trusted: if it reports 'optimal' for a point that violates the LMI, the
    solver-free re-check refuses it with SynthesisError naming the failed checks.  Scalar A = C = H = 1
    (unstable): Gamma = Q = eps = 1, Y = 0 (L_ob = 0) violate (14); A = 1, S = 1, thetabar = 1
    violate (45) (Phi = 2 A S - kappa B^2 + zeta_M Lambda > 0 for kappa = 0.5)."""
    import consensus_verify.synthesis.observer_consensus.controller as ctrl
    import consensus_verify.synthesis.observer_consensus.observer as obs

    monkeypatch.setattr(obs, "solve_checked", _lying_solver)
    monkeypatch.setattr(ctrl, "solve_checked", _lying_solver)
    one = [[1.0]]
    with pytest.raises(
        SynthesisError, match=r"^observer LMI \(44\) solution fails its certificate: \['\(14\)"
    ):
        synthesize_observer(one, one, one, 0.5)
    with pytest.raises(SynthesisError, match=r"^\(14\) solution fails its certificate: \['\(14\)"):
        certify_observer_gain(one, one, one, [[0.0]], 0.5, precheck=False)
    d = ControllerLMIData(kappa=0.5, zeta_max=0.5, zeta_min=0.5, Lambda=0.1, U=0.1)
    with pytest.raises(
        SynthesisError, match=r"^\(45\) solution fails its certificate: \['\(45\) congruence"
    ):
        synthesize_controller(one, one, [[0.0]], d, 0.1, check_obstruction=False)


def test_bounded_real_riccati_failures_are_named(monkeypatch: pytest.MonkeyPatch) -> None:
    """The Riccati route never returns an unverified answer: a Riccati solver error, or a solution
    that does not make (14) negative definite (here X = -1 for A_c = -2: the top block is then
    positive), raise SynthesisError with the cause and the U gamma product (= 1 x 1/2)."""
    import consensus_verify.synthesis.observer_consensus.observer as obs

    one = [[1.0]]

    def singular(*_: object) -> np.ndarray:
        raise np.linalg.LinAlgError("singular Hamiltonian")

    monkeypatch.setattr(obs.sla, "solve_continuous_are", singular)
    with pytest.raises(
        SynthesisError, match="^bounded-real Riccati equation not solvable: singular Hamiltonian$"
    ):
        bounded_real_certificate(one, one, one, [[3.0]], 1.0)
    monkeypatch.setattr(obs.sla, "solve_continuous_are", lambda *_: -np.eye(1))
    with pytest.raises(SynthesisError) as exc:
        bounded_real_certificate(one, one, one, [[3.0]], 1.0)
    msg = str(exc.value)
    assert msg.startswith("bounded-real Riccati solution does not satisfy (14) (lambda_max = ")
    assert msg.endswith("; U gamma = 0.5 is too close to 1 for double precision")


def test_obstruction_sees_a_real_critical_mode_after_a_conjugate_pair() -> None:
    """A = blockdiag(rotation, 0): eigenvalues (+j, -j, 0) in that order.  The -j member is skipped
    (its subspace is the conjugate of +j's), and the zero mode after it is still examined: with
    B = [I2; 0] it is invisible to the consensus term, so w^* M0 w = zeta_M Lambda = 0.5 >= 0 there
    (obstructed, at eigenvalue 0), while the rotation modes give 0.5 - kappa < 0."""
    A = np.zeros((3, 3))
    A[0, 1], A[1, 0] = 1.0, -1.0
    B = np.vstack([np.eye(2), np.zeros((1, 2))])
    d = ControllerLMIData(kappa=5.0, zeta_max=0.5, zeta_min=0.5, Lambda=1.0, U=0.0)
    ob = controller_lmi_obstruction(A, B, np.zeros((3, 1)), d)
    assert ob.obstructed and ob.eigenvalue == 0 and ob.value == pytest.approx(0.5, rel=1e-12)
