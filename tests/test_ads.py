"""Tests of consensus_verify.ads: Lemma 2 (rates of events), the Corollary, exact MS stability.

The modes used by the property tests are the case-A closed loop of Fan et al. in
minimal coordinates ``[z; held input]`` (notes, section C), built here from
random plants of :func:`consensus_verify.testing.strategies.plants`, the exact
discretisation of :mod:`consensus_verify.sampled` and a random gain:

    Psi_1(tau) = [[Ad + B0(tau) K, B1(tau)], [K, 0]]     (packet received, delay tau)
    Psi_2      = [[Ad, B_T], [0, I]]                      (packet lost, input held)
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize
from hypothesis import given, settings
from hypothesis import strategies as st

from consensus_verify.ads import (
    as_mode_family,
    best_alphas,
    certified_rate,
    check_rates,
    corollary_loss_bound,
    corollary_loss_bound_alpha,
    empirical_rate,
    lemma2_certificate,
    lemma2_holds,
    lemma2_log_bound_along,
    lemma2_rate,
    lyapunov_along,
    ms_loss_threshold,
    ms_operator,
    ms_spectral_radius,
    propagate,
    sample_events,
    spectral_radius,
)
from consensus_verify.sampled import discretize_delayed
from consensus_verify.testing.strategies import delay_ranges, loss_rates, plants


def _closed_loop_modes(
    A: np.ndarray, B: np.ndarray, K: np.ndarray, T: float, taus: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    n, m = B.shape
    fam = []
    for tau in taus:
        d = discretize_delayed(A, B, T, float(tau))
        top = np.hstack([d.Ad + d.B0 @ K, d.B1])
        bot = np.hstack([K, np.zeros((m, m))])
        fam.append(np.vstack([top, bot]))
    d0 = discretize_delayed(A, B, T, 0.0)
    psi2 = np.block([[d0.Ad, d0.BT], [np.zeros((m, n)), np.eye(m)]])
    return np.array(fam), psi2


def _random_spd(rng: np.random.Generator, n: int) -> np.ndarray:
    M = rng.normal(size=(n, n))
    return M @ M.T + 0.1 * np.eye(n)


@st.composite
def _ads_case(draw: st.DrawFn):  # type: ignore[no-untyped-def]
    A, B, _ = draw(plants(max_states=3, max_inputs=2, stability="any", eigenvalues="any"))
    T = draw(st.sampled_from([0.1, 0.5]))
    lo, hi = draw(delay_ranges(0.0, T))
    seed = draw(st.integers(0, 2**32 - 1))
    eta = draw(loss_rates())
    rng = np.random.default_rng(seed)
    K = 0.5 * rng.normal(size=(B.shape[1], A.shape[0]))
    fam, psi2 = _closed_loop_modes(A, B, K, T, np.linspace(lo, hi, 4))
    P = _random_spd(rng, fam.shape[1])
    return fam, psi2, P, eta, seed


# ---------------------------------------------------------------------------------------------
# best alphas
# ---------------------------------------------------------------------------------------------


@pytest.mark.properties
@pytest.mark.paper("fan")
@settings(max_examples=max(10, settings().max_examples // 2))
@given(case=_ads_case())
def test_best_alphas_is_the_generalised_eigenvalue(case) -> None:  # type: ignore[no-untyped-def]
    """Fan et al., Lemma 2 with V = x^T P x: alpha_s^-2 = lambda_max(Psi^T P Psi, P), the worst over the delay grid."""
    fam, psi2, P, _eta, _seed = case
    alphas = best_alphas([fam, psi2], P)
    for s, mode in enumerate([fam, psi2[None]]):
        gen = max(float(scipy.linalg.eigh(M.T @ P @ M, P, eigvals_only=True)[-1]) for M in mode)
        # two different algorithms (Cholesky + SVD vs generalised symmetric eigensolver): they
        # agree to ~1e-12 relative for cond(P) <~ 1e3 (P = M M^T + 0.1 I with M 3..5 x 3..5)
        assert alphas[s] ** -2 == pytest.approx(gen, rel=1e-8, abs=1e-12)
        # the inequality holds with alpha_s and is tight: lambda_max(Psi^T P Psi - alpha^-2 P) ~ 0
        worst = max(float(np.linalg.eigvalsh(M.T @ P @ M - alphas[s] ** -2 * P)[-1]) for M in mode)
        scale = float(np.linalg.eigvalsh(P)[-1]) * max(1.0, alphas[s] ** -2)
        assert -1e-8 * scale <= worst <= 1e-9 * scale


# ---------------------------------------------------------------------------------------------
# Lemma 2 along event sequences
# ---------------------------------------------------------------------------------------------

#: round-off allowance for ln V along a sequence: each step adds a few ulps to the logs
#: (renormalised propagation), relative to the O(1..10) per-step log increments
LOG_TOL_PER_STEP = 1e-10


@pytest.mark.properties
@pytest.mark.paper("fan")
@settings(max_examples=max(10, settings().max_examples // 2))
@given(case=_ads_case(), n_steps=st.integers(1, 300))
def test_lemma2_per_sequence_bound_is_exact(case, n_steps: int) -> None:  # type: ignore[no-untyped-def]
    """Fan et al., Lemma 2 proof: V(k) <= prod_{j<k} alpha_{s(j)}^-2 V(0) for EVERY event sequence and delay choice."""
    fam, psi2, P, eta, seed = case
    modes = [fam, psi2]
    alphas = best_alphas(modes, P)
    rng = np.random.default_rng(seed + 1)
    events = sample_events([eta, 1 - eta], n_steps, rng)
    members = np.where(events == 0, rng.integers(0, fam.shape[0], size=n_steps), 0)
    x0 = rng.normal(size=fam.shape[1])
    logV = lyapunov_along(modes, P, x0, events, members, log=True)
    bound = lemma2_log_bound_along(alphas, events)
    k = np.arange(n_steps + 1)
    assert np.all(logV - logV[0] <= bound + LOG_TOL_PER_STEP * (k + 1) * (1 + np.abs(bound)))
    # the same statement through the observed frequencies: V(N) <= empirical_rate^{-2N} V(0)
    emp = empirical_rate(alphas, events)
    tol_n = LOG_TOL_PER_STEP * (n_steps + 1) * (1 + abs(bound[-1]))
    assert logV[-1] - logV[0] <= -2 * n_steps * np.log(emp) + tol_n
    # ... and it is the best such bound: one step of mode s from the worst direction (top
    # generalised eigenvector of the worst member) attains alpha_s^-2 (to round-off)
    for s, mode in enumerate([fam, psi2[None]]):
        tops = [scipy.linalg.eigh(M.T @ P @ M, P) for M in mode]
        j = int(np.argmax([w[-1] for w, _ in tops]))
        xw = tops[j][1][:, -1]
        ev1 = np.array([s])
        lv = lyapunov_along(modes, P, xw, ev1, np.array([j if s == 0 else 0]), log=True)
        assert lv[1] - lv[0] == pytest.approx(lemma2_log_bound_along(alphas, ev1)[1], abs=1e-7)
    # the propagated state agrees with the log-domain computation
    if n_steps <= 30:
        xs = propagate(modes, x0, events, members)
        V = np.einsum("ki,ij,kj->k", xs, P, xs)
        assert np.allclose(np.log(V), logV, rtol=1e-9, atol=1e-9)


def _two_mode_decaying_example() -> tuple[list[np.ndarray], np.ndarray, float]:
    """A 2-state ADS with a contracting 'received' mode and an expanding 'lost' mode."""
    psi1 = np.array([[0.6, 0.3], [-0.2, 0.5]])
    psi2 = np.array([[1.05, 0.1], [0.0, 1.02]])
    P = scipy.linalg.solve_discrete_lyapunov(psi1.T, np.eye(2))  # psi1^T P psi1 - P = -I
    return [psi1, psi2], P, 0.8


@pytest.mark.properties
@pytest.mark.paper("fan")
@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_lemma2_rate_holds_with_observed_frequencies(seed: int) -> None:
    """Fan et al., Lemma 2 / eq. (16): i.i.d. events at rates (eta, 1-eta) decay at the certified rate, up to the binomial fluctuation."""
    modes, P, eta = _two_mode_decaying_example()
    cr = certified_rate(modes, P, [eta, 1 - eta])
    assert cr.holds and cr.rate > 1.0
    N = 2000
    events = sample_events([eta, 1 - eta], N, seed)
    logV = lyapunov_along(modes, P, np.array([1.0, -1.0]), events, log=True)
    # Hoeffding: P(|N_1/N - eta| > eps) <= 2 exp(-2 N eps^2); delta = 1e-6 per run gives
    # eps = sqrt(ln(2/delta) / (2N)) = 0.0852 at N = 2000.  Since
    # ln(empirical rate) = ln(rate) + (N_1/N - eta)(ln alpha_1 - ln alpha_2),
    # V(N)/V(0) <= exp(-2N [ln rate - eps |ln alpha_1 - ln alpha_2|]) with probability 1 - 1e-6.
    eps = np.sqrt(np.log(2 / 1e-6) / (2 * N))
    la = np.log(cr.alphas)
    freq1 = float(np.mean(events == 0))
    assert abs(freq1 - eta) <= eps
    allowed = -2 * N * (np.log(cr.rate) - eps * abs(la[0] - la[1]))
    assert logV[-1] - logV[0] <= allowed
    # and exactly with the observed frequencies (no statistics involved)
    assert logV[-1] - logV[0] <= -2 * N * np.log(empirical_rate(cr.alphas, events)) + 1e-7


@pytest.mark.properties
@pytest.mark.paper("fan")
def test_lemma2_check_fails_for_a_violated_mode_inequality() -> None:
    """Fan et al., Lemma 2: a V that violates Psi_s^T P Psi_s <= alpha_s^-2 P is rejected, and the bound then really fails."""
    modes, P, eta = _two_mode_decaying_example()
    good = best_alphas(modes, P) * (1 - 1e-4)  # strictly inside: margin ~ 2e-4 alpha^-2
    cert = lemma2_certificate(modes, P, good, [eta, 1 - eta])
    assert cert.valid, cert.failures()
    # claim a faster rate for mode 1 than P supports
    bad = good.copy()
    bad[0] = good[0] * 1.05
    cert_bad = lemma2_certificate(modes, P, bad, [eta, 1 - eta])
    assert not cert_bad.valid
    assert any("mode 1" in f for f in cert_bad.failures())
    assert not any("mode 2" in f for f in cert_bad.failures())
    # with the violated inequality the per-sequence "bound" is exceeded: start at the top
    # generalised eigenvector of (Psi_1^T P Psi_1, P) and apply event 1 once
    w, V = scipy.linalg.eigh(modes[0].T @ P @ modes[0], P)
    x0 = V[:, -1]
    logV = lyapunov_along(modes, P, x0, np.array([0]), log=True)
    assert logV[1] - logV[0] > lemma2_log_bound_along(bad, np.array([0]))[1]
    # a rate product below 1 is rejected by the scalar condition even if every mode holds
    cert_slow = lemma2_certificate(modes, P, good, [0.05, 0.95])
    assert not cert_slow.valid and any("prod alpha" in f for f in cert_slow.failures())


def test_lemma2_rate_and_eq16() -> None:
    """Fan et al., eq. (16): alpha_1^eta alpha_2^(1-eta) > alpha > 1."""
    assert lemma2_rate([1.2, 0.9], [0.5, 0.5]) == pytest.approx(np.sqrt(1.08), rel=1e-15)
    assert lemma2_holds([1.02, 0.97], [0.9, 0.1])  # 1.0149 > 1
    assert lemma2_holds([1.02, 0.97], [0.9, 0.1], alpha=1.01)
    assert not lemma2_holds([1.02, 0.97], [0.9, 0.1], alpha=1.02)  # rate 1.0149 < 1.02
    assert not lemma2_holds([1.02, 0.97], [0.9, 0.1], alpha=1.0)  # alpha must exceed 1
    assert not lemma2_holds([1.02, 0.97], [0.5, 0.5])
    # a zero mode (alpha = inf) used at a positive rate gives an infinite rate
    assert best_alphas([np.zeros((2, 2))], np.eye(2))[0] == np.inf
    assert lemma2_rate([np.inf, 0.5], [0.5, 0.5]) == np.inf
    assert lemma2_rate([np.inf, 0.5], [0.0, 1.0]) == 0.5


# ---------------------------------------------------------------------------------------------
# exact mean-square stability
# ---------------------------------------------------------------------------------------------


@pytest.mark.properties
@pytest.mark.paper("fan")
def test_ms_operator_matches_monte_carlo_second_moments() -> None:
    """Exact MS test (Fan et al., Corollary; reproductions/fan/derivations.md, The Corollary): vec E[x x^T] evolves by eta E_tau[Psi1 (x) Psi1] + (1-eta) Psi2 (x) Psi2 (Monte Carlo check)."""
    rng = np.random.default_rng(42)
    fam = np.array([[[0.7, 0.4], [-0.3, 0.6]], [[0.5, 0.8], [-0.1, 0.4]], [[0.9, 0.0], [0.3, 0.2]]])
    w = np.array([0.5, 0.3, 0.2])
    psi2 = np.array([[1.02, 0.2], [0.0, 0.98]])
    eta = 0.7
    x0 = np.array([1.0, -0.5])
    K, n_mc = 6, 40000
    M = ms_operator(fam, psi2, eta, w)
    X = np.outer(x0, x0).ravel()
    for _ in range(K):
        X = M @ X
    exact = X.reshape(2, 2)
    # Monte Carlo: n_mc independent runs, K steps each
    x = np.tile(x0, (n_mc, 1))
    for _ in range(K):
        recv = rng.random(n_mc) < eta
        member = rng.choice(3, size=n_mc, p=w)
        mats = np.where(recv[:, None, None], fam[member], psi2[None])
        x = np.einsum("kij,kj->ki", mats, x)
    samples = np.einsum("ki,kj->kij", x, x)
    mc = samples.mean(axis=0)
    se = samples.std(axis=0, ddof=1) / np.sqrt(n_mc)
    # 5 standard errors per entry: a false alarm has probability ~6e-7 per entry (CLT)
    assert np.all(np.abs(mc - exact) <= 5 * se + 1e-15)
    # and the operator really is second-moment propagation (a wrong eta weighting moves the
    # prediction by many standard errors)
    M_wrong = ms_operator(fam, psi2, 1 - eta, w)
    Xw = np.outer(x0, x0).ravel()
    for _ in range(K):
        Xw = M_wrong @ Xw
    assert np.any(np.abs(mc - Xw.reshape(2, 2)) > 10 * se)


@pytest.mark.properties
@pytest.mark.paper("fan")
@given(
    a=st.lists(st.floats(-1.5, 1.5), min_size=1, max_size=4),
    b=st.floats(-2.0, 2.0),
    eta=loss_rates(),
    data=st.data(),
)
def test_ms_scalar_closed_form(a: list[float], b: float, eta: float, data: st.DataObject) -> None:
    """Exact MS test for 1x1 modes: rho = eta sum w_j a_j^2 + (1-eta) b^2, and the threshold p* = (1 - m1)/(b^2 - m1)."""
    raw = data.draw(st.lists(st.floats(0.1, 1.0), min_size=len(a), max_size=len(a)))
    w = np.array(raw) / np.sum(raw)
    fam = np.array(a).reshape(-1, 1, 1)
    m1 = float(np.sum(w * np.array(a) ** 2))
    rho = ms_spectral_radius(fam, [[b]], eta, w)
    assert rho == pytest.approx(eta * m1 + (1 - eta) * b**2, rel=1e-12, abs=1e-15)
    th = ms_loss_threshold(fam, [[b]], w, tol=1e-10)
    if m1 >= 1:
        assert th.p_star == 0.0
    elif b**2 < 1:
        assert th.p_star == 1.0
    else:
        # the radius (1-p) m1 + p b^2 is affine and increasing: one crossing, found to tol
        assert th.monotone_on_scan and not th.restabilises
        assert th.p_star == pytest.approx((1 - m1) / (b**2 - m1), abs=2e-10)


def test_corollary_case_i_claim_vs_truth() -> None:
    """Fan et al., Corollary (i) claims every p < 1 when the open loop is critically stable; a stable Psi_1 and a rotation Psi_2 refute it."""
    psi1 = np.array([[0.5, 4.0], [0.0, 0.5]])  # rho = 0.5
    psi2 = np.array([[0.0, -1.0], [1.0, 0.0]])  # rotation: rho = 1, critically stable
    cb = corollary_loss_bound(psi1, psi2)
    assert cb.case == "i" and cb.paper_p_max == 1.0 and cb.rho_2 == pytest.approx(1.0)
    th = ms_loss_threshold(psi1, psi2)
    assert th.p_star < 0.05  # MS-unstable for nearly every loss rate
    # not only in mean square: the top Lyapunov exponent at p = 0.5 is positive (almost-sure
    # divergence).  Estimated from 20 batches of 2000 steps; the test asks for the batch mean
    # to exceed 0 by 5 standard errors of the batch means.
    rates = []
    for batch in range(20):
        ev = sample_events([0.5, 0.5], 2000, seed=100 + batch)
        lv = lyapunov_along([psi1, psi2], np.eye(2), [1.0, 1.0], ev, log=True)
        rates.append((lv[-1] - lv[0]) / (2 * ev.size))
    mean, se = float(np.mean(rates)), float(np.std(rates, ddof=1) / np.sqrt(len(rates)))
    assert mean - 5 * se > 0
    # hence no quadratic V can certify Lemma 2 at p = 0.5 although the Corollary admits it:
    # e.g. P = I gives a rate far below 1
    assert certified_rate([psi1, psi2], np.eye(2), [0.5, 0.5]).rate < 1


def test_corollary_case_ii_formula() -> None:
    """Fan et al., Corollary (ii): p < ln rho_1 / (ln rho_1 - ln rho_2); the alpha form p < ln a1/(ln a1 - ln a2)."""
    fam = np.array([np.diag([0.5, 0.2]), np.diag([0.4, 0.45])])  # rho_1 = max over tau = 0.5
    psi2 = np.diag([2.0, 0.3])
    cb = corollary_loss_bound(fam, psi2)
    assert cb.case == "ii"
    assert cb.rho_1 == pytest.approx(0.5) and cb.rho_2 == pytest.approx(2.0)
    expected = np.log(0.5) / (np.log(0.5) - np.log(2.0))
    assert cb.paper_p_max == pytest.approx(expected, rel=1e-14)
    assert cb.necessary_interval == pytest.approx((0.0, expected))
    # the alpha form at the limiting alpha_s = 1/rho_s gives the same number
    assert corollary_loss_bound_alpha(2.0, 0.5) == pytest.approx(expected, rel=1e-14)
    assert corollary_loss_bound_alpha(1.02, 1.1) == 1.0
    # for these commuting diagonal modes the MS threshold can be checked against the bound:
    # the necessary condition of the Corollary is weaker than MS stability here
    th = ms_loss_threshold(fam, psi2)
    assert 0 < th.p_star < 1
    # an unstable Psi_1 (rho_1 > 1) and a stable Psi_2: the necessary interval is p > ...
    cb2 = corollary_loss_bound(np.diag([1.5]), np.diag([0.5]))
    assert cb2.case == "i" and cb2.necessary_interval is not None
    assert cb2.necessary_interval[0] == pytest.approx(np.log(1.5) / (np.log(1.5) - np.log(0.5)))
    assert corollary_loss_bound(np.diag([1.5]), np.diag([1.5])).necessary_interval is None


def test_sample_events_seeded_and_frequencies() -> None:
    """The event sampler is reproducible from its seed and its frequencies match the rates (Hoeffding, delta = 1e-6)."""
    a = sample_events([0.2, 0.5, 0.3], 5000, seed=9)
    b = sample_events([0.2, 0.5, 0.3], 5000, seed=9)
    assert np.array_equal(a, b)
    eps = np.sqrt(np.log(2 * 3 / 1e-6) / (2 * 5000))  # union bound over the 3 events
    freq = np.bincount(a, minlength=3) / a.size
    assert np.all(np.abs(freq - [0.2, 0.5, 0.3]) <= eps)
    assert sample_events([1.0], 0, seed=1).size == 0


# ---------------------------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------------------------


def test_bad_input() -> None:
    I2 = np.eye(2)
    with pytest.raises(ValueError, match="must sum to 1"):
        lemma2_rate([1.1, 0.9], [0.5, 0.6])
    with pytest.raises(ValueError, match="non-negative"):
        check_rates([1.5, -0.5])
    with pytest.raises(ValueError, match="one entry per mode"):
        lemma2_rate([1.1, 0.9, 1.0], [0.5, 0.5])
    with pytest.raises(ValueError, match="alphas must be > 0"):
        lemma2_rate([0.0, 1.0], [0.5, 0.5])
    with pytest.raises(ValueError, match="alphas contains NaN"):
        lemma2_rate([np.nan, 1.0], [0.5, 0.5])
    for eta in (0.0, 1.0, 1.5, -0.1):
        with pytest.raises(ValueError, match="eta must lie in the open interval"):
            ms_spectral_radius(I2, I2, eta)
    with pytest.raises(ValueError, match="must be square"):
        best_alphas([np.ones((2, 3))], I2)
    with pytest.raises(ValueError, match=r"modes\[1\] must be 2x2"):
        best_alphas([I2, np.eye(3)], I2)
    with pytest.raises(ValueError, match="positive definite"):
        best_alphas([I2], np.diag([1.0, -1.0]))
    with pytest.raises(ValueError, match="symmetric"):
        best_alphas([I2], np.array([[1.0, 0.5], [0.0, 1.0]]))
    with pytest.raises(ValueError, match="P must be 2x2"):
        best_alphas([I2], np.eye(3))
    with pytest.raises(ValueError, match="contains NaN"):
        as_mode_family([[np.nan]])
    with pytest.raises(ValueError, match="single matrix"):
        ms_spectral_radius(I2, np.array([I2, I2]), 0.5)
    with pytest.raises(ValueError, match="weights must sum to 1"):
        ms_spectral_radius(np.array([I2, I2]), I2, 0.5, weights=[0.5, 0.6])
    with pytest.raises(ValueError, match="events must lie in"):
        propagate([I2], [1.0, 0.0], np.array([0, 1]))
    with pytest.raises(ValueError, match="members"):
        propagate([np.array([I2, I2])], [1.0, 0.0], np.array([0, 0]), members=np.array([0, 2]))
    with pytest.raises(ValueError, match="x0 must have length 2"):
        propagate([I2], [1.0], np.array([0]))
    with pytest.raises(ValueError, match="alpha_1 form needs alpha_1 > 1|needs alpha_1 > 1"):
        corollary_loss_bound_alpha(0.99, 0.5)
    with pytest.raises(ValueError, match="n_steps"):
        sample_events([0.5, 0.5], -1, seed=0)
    with pytest.raises(ValueError, match="x0 must be nonzero"):
        lyapunov_along([I2], I2, [0.0, 0.0], np.array([0]))
    with pytest.raises(ValueError, match="sequence of modes"):
        best_alphas(I2, I2)  # type: ignore[arg-type]
    assert spectral_radius(np.array([[0.0, 2.0], [-2.0, 0.0]])) == pytest.approx(2.0)


# ---------------------------------------------------------------------------------------------
# lemma2_certificate at its boundaries
# ---------------------------------------------------------------------------------------------

L2_TOL = 1e-4  # far above the round-off (~1e-16) of these 2x2 diagonal examples


def _mode_margin(psi: np.ndarray, P: np.ndarray, alpha: float) -> float:
    """-lambda_max(Psi^T P Psi - alpha^-2 P) / lambda_max(P), assembled here."""
    M = psi.T @ P @ psi - alpha**-2 * P
    return -float(np.linalg.eigvalsh((M + M.T) / 2)[-1]) / float(np.linalg.eigvalsh(P)[-1])


@pytest.mark.parametrize("rel, ok", [(1 + 1e-3, True), (1 - 1e-3, False)])
def test_lemma2_certificate_mode_inequality_boundary(rel: float, ok: bool) -> None:
    """Mode 1 placed at margin tol (1 +- 1e-3), mode 2 far inside: exactly mode 1 is decided.

    P = diag(1, 4) and diagonal modes make the margin a closed form, normalised by the LARGEST
    eigenvalue of P (4): min(a^-2 - p1^2, 4 (a^-2 - p2^2)) / 4; a normalisation by lambda_min
    (1) would give 4x the number."""
    P = np.diag([1.0, 4.0])
    p1, p2 = 0.9, 0.5
    psi1 = np.diag([p1, p2])
    # the binding row is the first: a^-2 - p1^2 = 4 tol rel (row 2: 4 (a^-2 - p2^2) is larger)
    a1 = (p1**2 + 4 * L2_TOL * rel) ** -0.5
    psi2 = 0.5 * np.eye(2)
    cert = lemma2_certificate([psi1, psi2], P, [a1, 1.5], [0.5, 0.5], tol=L2_TOL)
    m = {c.name: c.margin for c in cert.checks}
    assert m["Psi^T P Psi - alpha^-2 P (mode 1)"] == pytest.approx(L2_TOL * rel, rel=1e-9)
    assert m["Psi^T P Psi - alpha^-2 P (mode 1)"] == pytest.approx(
        _mode_margin(psi1, P, a1), rel=1e-12
    )
    assert m["Psi^T P Psi - alpha^-2 P (mode 2)"] == pytest.approx(
        _mode_margin(psi2, P, 1.5), rel=1e-12
    )
    failing = [c.name for c in cert.checks if not c.passed]
    assert failing == ([] if ok else ["Psi^T P Psi - alpha^-2 P (mode 1)"])
    assert cert.valid is ok


def test_lemma2_certificate_reports_the_failing_family_member() -> None:
    """A family (a mode over a delay grid): only the member that violates its inequality is named."""
    P = np.eye(2)
    fam = np.array([0.5 * np.eye(2), np.diag([0.5, 0.95]), 0.6 * np.eye(2)])
    cert = lemma2_certificate([fam, 0.5 * np.eye(2)], P, [1 / 0.9, 1.5], [0.5, 0.5])
    assert [c.name for c in cert.checks if not c.passed] == [
        "Psi^T P Psi - alpha^-2 P (mode 1 member 1)"
    ]
    m = {c.name: c.margin for c in cert.checks}
    assert m["Psi^T P Psi - alpha^-2 P (mode 1 member 1)"] == pytest.approx(
        0.81 - 0.95**2, rel=1e-12
    )
    assert m["Psi^T P Psi - alpha^-2 P (mode 1 member 0)"] == pytest.approx(0.81 - 0.25, rel=1e-12)


@pytest.mark.parametrize("rel, ok", [(1 + 1e-9, True), (1 - 1e-9, False)])
def test_lemma2_certificate_rate_boundaries(rel: float, ok: bool) -> None:
    """prod alpha_s^r_s > 1 (alpha=None) and > alpha (given), each at its boundary; alpha > 1 strict."""
    P = np.eye(2)
    modes = [0.5 * np.eye(2), 0.5 * np.eye(2)]  # both far inside any alpha < 2
    r = [0.9, 0.1]
    a2 = 0.9
    a1 = (rel * a2**-0.1) ** (1 / 0.9)  # rate a1^0.9 a2^0.1 = rel
    c = lemma2_certificate(modes, P, [a1, a2], r)
    assert all(x.passed for x in c.checks)
    ((name, value, thr, passed),) = c.scalars
    assert name == "prod alpha_s^r_s > 1" and thr == 1.0 and value == pytest.approx(rel, abs=1e-14)
    assert passed is ok and c.valid is ok
    # with a target alpha: rate = 1.01 rel against alpha = 1.01
    a1b = (1.01 * rel * a2**-0.1) ** (1 / 0.9)
    cb = lemma2_certificate(modes, P, [a1b, a2], r, alpha=1.01)
    got = {n: (v, t, p) for n, v, t, p in cb.scalars}
    assert got["prod alpha_s^r_s > alpha"][1] == 1.01
    assert got["prod alpha_s^r_s > alpha"][2] is ok and got["alpha > 1"][2] is True
    assert cb.valid is ok
    # alpha exactly 1 is not > 1, whatever the rate
    c1 = lemma2_certificate(modes, P, [1.5, 1.5], r, alpha=1.0)
    assert [n for n, _, _, p in c1.scalars if not p] == ["alpha > 1"]
    c1b = lemma2_certificate(modes, P, [1.5, 1.5], r, alpha=1.0 + 1e-12)
    assert c1b.valid


def test_lemma2_holds_is_strict() -> None:
    """eq. (16) is strict: a rate of exactly 1 (or exactly alpha) does not hold; NaN alpha is named."""
    assert lemma2_rate([1.0, 1.0], [0.5, 0.5]) == 1.0
    assert not lemma2_holds([1.0, 1.0], [0.5, 0.5])
    r = lemma2_rate([1.2, 1.1], [0.5, 0.5])
    assert not lemma2_holds([1.2, 1.1], [0.5, 0.5], alpha=r)
    assert lemma2_holds([1.2, 1.1], [0.5, 0.5], alpha=r * (1 - 1e-12))
    with pytest.raises(ValueError, match="alpha"):
        lemma2_holds([1.2, 1.1], [0.5, 0.5], alpha=float("nan"))


def test_lemma2_certificate_normalised_by_the_largest_eigenvalue_3x3() -> None:
    """With P = diag(1, 2, 4) the margin is divided by lambda_max = 4 (not by the middle or
    smallest eigenvalue): closed form min_i P_ii (a^-2 - p_i^2) / 4 for a diagonal mode."""
    P = np.diag([1.0, 2.0, 4.0])
    p = np.array([0.9, 0.3, 0.2])
    a = 1.05
    cert = lemma2_certificate([np.diag(p)], P, [a], [1.0])
    expected = float(np.min(np.diag(P) * (a**-2 - p**2))) / 4.0
    assert cert.checks[0].margin == pytest.approx(expected, rel=1e-12)
    assert cert.checks[0].margin == pytest.approx(_mode_margin(np.diag(p), P, a), rel=1e-12)


def test_lemma2_certificate_names_members_of_a_two_member_family() -> None:
    fam = np.array([0.5 * np.eye(2), 0.6 * np.eye(2)])
    cert = lemma2_certificate([fam], np.eye(2), [1.5], [1.0])
    assert [c.name for c in cert.checks] == [
        "Psi^T P Psi - alpha^-2 P (mode 1 member 0)",
        "Psi^T P Psi - alpha^-2 P (mode 1 member 1)",
    ]
    single = lemma2_certificate([fam[:1]], np.eye(2), [1.5], [1.0])
    assert [c.name for c in single.checks] == ["Psi^T P Psi - alpha^-2 P (mode 1)"]


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(P=np.eye(3)), "P must be"),
        (dict(alphas=[1.5]), "one entry per mode"),
        (dict(rates=[1.0]), "rates"),
    ],
)
def test_lemma2_certificate_bad_input(kw: dict, match: str) -> None:
    args: dict = dict(
        modes=[0.5 * np.eye(2), 0.5 * np.eye(2)], P=np.eye(2), alphas=[1.5, 1.5], rates=[0.5, 0.5]
    )
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        lemma2_certificate(**args)


@pytest.mark.parametrize(
    "a1, a2, match",
    [
        (float("nan"), 0.9, "alpha_1"),
        (1.02, float("nan"), "alpha_2"),
        (0.0, 0.9, "alpha_1 and alpha_2 must be > 0, got 0.0, 0.9"),
        (1.02, 0.0, "alpha_1 and alpha_2 must be > 0, got 1.02, 0.0"),
        (-1.0, 2.0, "must be > 0"),
        (1.0, 0.9, "the Corollary's alpha form needs alpha_1 > 1"),
    ],
)
def test_corollary_alpha_form_bad_input(a1: float, a2: float, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        corollary_loss_bound_alpha(a1, a2)


def test_corollary_alpha_form_boundary_at_alpha_2_one() -> None:
    """alpha_2 >= 1: every p < 1 works (1.0); just below 1 the formula ln a1 / (ln a1 - ln a2)."""
    assert corollary_loss_bound_alpha(1.02, 1.0) == 1.0
    a2 = 1.0 - 1e-9
    expected = np.log(1.02) / (np.log(1.02) - np.log(a2))
    assert corollary_loss_bound_alpha(1.02, a2) == pytest.approx(expected, rel=1e-12)
    assert corollary_loss_bound_alpha(1.02, a2) < 1.0


def test_ms_operator_bad_input_is_named() -> None:
    good = 0.5 * np.eye(2)
    with pytest.raises(ValueError, match="psi1_samples"):
        ms_operator(np.full((2, 2), np.nan), good, 0.5)
    with pytest.raises(ValueError, match="psi2"):
        ms_operator(good, np.eye(3), 0.5)
    with pytest.raises(ValueError, match="psi2 must be a single matrix"):
        ms_operator(good, np.array([good, good]), 0.5)
    with pytest.raises(ValueError, match="weights"):
        ms_operator(np.array([good, good]), good, 0.5, weights=[1.0])
    fam = np.array([good, 0.3 * np.eye(2)])
    M = ms_operator(fam, good, 0.5, weights=[0.25, 0.75])
    ref = 0.5 * (0.25 * np.kron(fam[0], fam[0]) + 0.75 * np.kron(fam[1], fam[1])) + 0.5 * np.kron(
        good, good
    )
    np.testing.assert_allclose(M, ref, rtol=1e-15)


@pytest.mark.parametrize(
    "events", [np.zeros((2, 2), dtype=int), np.array([0, -1]), np.array([0, 2])]
)
def test_event_sequences_out_of_range_are_refused(events: np.ndarray) -> None:
    with pytest.raises(ValueError, match="events must be a 1-D array with entries in 0..1"):
        lemma2_log_bound_along([1.1, 0.9], events)
    with pytest.raises(
        ValueError, match="events must be a non-empty 1-D array with entries in 0..1"
    ):
        empirical_rate([1.1, 0.9], events)
    with pytest.raises(ValueError, match="non-empty"):
        empirical_rate([1.1, 0.9], np.array([], dtype=int))
    assert lemma2_log_bound_along([1.1, 0.9], np.array([], dtype=int)).tolist() == [0.0]
    np.testing.assert_allclose(lemma2_log_bound_along([1.1, 0.9], np.array([1, 0])),
                               [0.0, -2 * np.log(0.9), -2 * np.log(0.9) - 2 * np.log(1.1)], rtol=1e-15)  # fmt: skip


def test_corollary_boundaries_of_the_critical_tolerance() -> None:
    """rho_2 exactly 1 + tol is case (i), just above it (ii); rho_1 exactly 1 - tol fails the
    precondition (strict <), just below passes; the necessary interval at g1 = 0 is [0, 1)."""
    tol = 1e-6
    c_i = corollary_loss_bound(np.diag([0.5]), np.diag([1.0 + tol]), critical_tol=tol)
    c_ii = corollary_loss_bound(np.diag([0.5]), np.diag([1.0 + 2 * tol]), critical_tol=tol)
    assert c_i.case == "i" and c_i.paper_p_max == 1.0
    assert c_ii.case == "ii"
    g0, g1 = -np.log(0.5), -np.log(1.0 + 2 * tol)
    assert c_ii.paper_p_max == pytest.approx(g0 / (g0 - g1), rel=1e-12)
    edge = corollary_loss_bound(np.diag([1.0 - tol]), np.diag([0.5]), critical_tol=tol)
    assert not edge.precondition_holds and np.isnan(edge.paper_p_max)
    inside = corollary_loss_bound(np.diag([1.0 - 2 * tol]), np.diag([0.5]), critical_tol=tol)
    assert inside.precondition_holds and inside.paper_p_max == 1.0
    with pytest.raises(ValueError, match="the Corollary needs a Schur-stable received-event mode"):
        corollary_loss_bound(np.diag([1.5]), np.diag([0.5]), strict=True)
    crit = corollary_loss_bound(np.diag([0.5]), np.diag([1.0]))
    assert crit.rho_2 == 1.0 and crit.necessary_interval == (0.0, 1.0)
    # g0 <= 0 < g1: only large loss rates satisfy the necessary condition
    inv = corollary_loss_bound(np.diag([2.0]), np.diag([0.5]))
    lo, hi = inv.necessary_interval  # type: ignore[misc]
    assert hi == 1.0 and lo == pytest.approx(np.log(2.0) / (np.log(2.0) + np.log(2.0)), rel=1e-12)
    assert corollary_loss_bound(np.diag([2.0]), np.diag([2.0])).necessary_interval is None


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: spectral_radius(np.full((2, 2), np.nan)), "mode"),
        (lambda: corollary_loss_bound(np.full((2, 2), np.nan), np.eye(2)), "psi1"),
        (lambda: corollary_loss_bound(np.eye(2), np.eye(3)), "psi2"),
        (
            lambda: corollary_loss_bound(np.eye(2), np.array([np.eye(2), np.eye(2)])),
            "psi2 must be a single matrix \\(the loss mode does not depend on tau\\)",
        ),
    ],
)
def test_ads_bad_input_names_the_argument(call: object, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        call()  # type: ignore[operator]


def test_ads_more_boundaries_and_messages() -> None:
    """NaN alphas named; rho_1 = rho_2 = 1 has an empty necessary interval; the strict Corollary
    error with rho_1 = rho_2 still formats (nan formula); default delay weights are uniform."""
    with pytest.raises(ValueError, match="^alphas contains NaN"):
        lemma2_rate([float("nan"), 1.0], [0.5, 0.5])
    assert corollary_loss_bound(np.diag([1.0]), np.diag([1.0])).necessary_interval is None
    with pytest.raises(ValueError, match="its formula would give nan"):
        corollary_loss_bound(np.diag([1.5]), np.diag([1.5]), strict=True)
    fam = np.array([0.5 * np.eye(2), 0.3 * np.eye(2)])
    psi2 = 0.9 * np.eye(2)
    np.testing.assert_array_equal(
        ms_operator(fam, psi2, 0.5), ms_operator(fam, psi2, 0.5, weights=[0.5, 0.5])
    )
    with pytest.raises(ValueError, match="psi2"):
        ms_loss_threshold(fam, np.eye(3))


def test_ads_remaining_messages() -> None:
    with pytest.raises(ValueError, match="^modes must contain at least one mode"):
        best_alphas([], np.eye(2))
    with pytest.raises(ValueError, match="^psi2 must be a single matrix"):
        corollary_loss_bound(np.eye(2), np.array([np.eye(2), np.eye(2)]))
    with pytest.raises(ValueError, match="P must be"):
        lyapunov_along([0.5 * np.eye(2)], np.eye(3), np.ones(2), np.array([0]))
    with pytest.raises(ValueError, match="^n_scan must be >= 2, got 1"):
        ms_loss_threshold(0.5 * np.eye(2), 1.1 * np.eye(2), n_scan=1)


def test_ads_seed2_survivors() -> None:
    """Boundaries and messages found by a second mutation sample."""
    import warnings
    from fractions import Fraction

    # rho_1 = 1 exactly with rho_2 > 1: no loss rate satisfies the necessary condition
    assert corollary_loss_bound(np.diag([1.0]), np.diag([1.5])).necessary_interval is None
    with pytest.raises(ValueError, match="^modes must be a sequence of modes"):
        best_alphas(np.eye(2), np.eye(2))  # type: ignore[arg-type]
    assert lemma2_rate([Fraction(3, 2), Fraction(9, 10)], [0.5, 0.5]) == pytest.approx(
        np.sqrt(1.35), rel=1e-15
    )
    with pytest.raises(ValueError, match="^events must be a 1-D integer array"):
        propagate([0.5 * np.eye(2)], np.ones(2), np.array([0.5]))
    with pytest.raises(ValueError, match="^P must be symmetric"):
        best_alphas([np.eye(2)], np.array([[1.0, 0.5], [0.0, 1.0]]))
    with pytest.raises(ValueError, match="^P must be positive definite"):
        best_alphas([np.eye(2)], -np.eye(2))
    assert certified_rate([np.eye(2)], np.eye(2), [1.0]).rate == 1.0
    assert not certified_rate([np.eye(2)], np.eye(2), [1.0]).holds  # rate 1 is not > 1
    with pytest.raises(ValueError, match="^psi2"):
        corollary_loss_bound(np.eye(2), np.eye(3))
    with pytest.raises(ValueError, match="not a probability\\)$"):
        corollary_loss_bound(np.diag([1.5]), np.diag([0.5]), strict=True)
    with pytest.raises(ValueError, match="^x0"):
        lyapunov_along([0.5 * np.eye(2)], np.eye(2), np.ones(3), np.array([0]))
    with pytest.raises(ValueError, match="^psi2 must be a single matrix"):
        ms_loss_threshold(0.5 * np.eye(2), np.array([np.eye(2), np.eye(2)]))
    ev = sample_events([0.3, 0.7], 10, 0)
    assert ev.dtype.kind == "i"
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # 0 * log(inf) is masked without a warning
        assert lemma2_rate([np.inf, 0.5], [0.0, 1.0]) == 0.5


# ---------------------------------------------------------------------------------------------
# ms_loss_threshold: every field, the bisection and its arguments
# ---------------------------------------------------------------------------------------------


def test_ms_loss_threshold_bad_input_names_the_argument() -> None:
    """Each refused argument is named at the start of the message; tol = 0 is refused (tol > 0)."""
    good = 0.5 * np.eye(2)
    with pytest.raises(ValueError, match="^psi1_samples contains NaN"):
        ms_loss_threshold(np.full((2, 2), np.nan), good)
    with pytest.raises(ValueError, match="^psi2 must be 2x2"):
        ms_loss_threshold(good, np.eye(3))
    with pytest.raises(ValueError, match="^tol must be finite"):
        ms_loss_threshold(good, good, tol=float("nan"))
    with pytest.raises(ValueError, match="^tol must be > 0, got 0.0"):
        ms_loss_threshold(good, good, tol=0.0)
    with pytest.raises(ValueError, match="^tol must be > 0"):
        ms_loss_threshold(good, good, tol=-1e-8)
    with pytest.raises(ValueError, match="^weights must have one entry per mode"):
        ms_loss_threshold(np.array([good, good]), good, weights=[1.0])
    # the smallest admissible scan, n_scan = 2, is the two ends p = 0 and p = 1
    th = ms_loss_threshold(good, good, n_scan=2)
    assert th.scan_p.tolist() == [0.0, 1.0]


def test_ms_loss_threshold_never_unstable_reports_the_scan() -> None:
    """Scalar modes a = 0.5, b = 0.9: rho(p) = (1 - p) 0.25 + p 0.81 < 1 on [0, 1] (no threshold).

    The scan has exactly n_scan points p_i = i/(n_scan-1) with the affine radius; float
    rounding of (1-p) 0.25 + p 0.81 is ~1e-16."""
    th = ms_loss_threshold(np.array([[0.5]]), np.array([[0.9]]), n_scan=5)
    p = np.linspace(0.0, 1.0, 5)
    assert th.p_star == 1.0
    assert th.rho_no_loss == pytest.approx(0.25, rel=1e-14)
    assert th.rho_all_loss == pytest.approx(0.81, rel=1e-14)
    assert th.monotone_on_scan is True and th.restabilises is False
    np.testing.assert_array_equal(th.scan_p, p)
    np.testing.assert_allclose(th.scan_rho, (1 - p) * 0.25 + p * 0.81, rtol=1e-14)


def test_ms_loss_threshold_unstable_without_loss() -> None:
    """a = 1.1, b = 0.5: rho(0) = 1.21 >= 1, so p* = 0; rho(p) = 1.21 - 0.96 p < 1 for
    p > 0.21875, so the loop restabilises and the radius decreases (not monotone)."""
    th = ms_loss_threshold(np.array([[1.1]]), np.array([[0.5]]), n_scan=9)
    assert th.p_star == 0.0
    assert th.rho_no_loss == pytest.approx(1.21, rel=1e-14)
    assert th.rho_all_loss == pytest.approx(0.25, rel=1e-14)
    assert th.monotone_on_scan is False and th.restabilises is True
    assert th.scan_p.size == 9 and th.scan_rho.size == 9
    np.testing.assert_allclose(th.scan_rho, 1.21 - 0.96 * th.scan_p, rtol=1e-14)


def test_ms_loss_threshold_crossing_in_the_first_scan_interval() -> None:
    """a = 0.5, b = 10: p* = (1 - 0.25)/(100 - 0.25) = 0.00752 lies between the first two scan
    points (0 and 1/64): the bisection bracket is [p_0, p_1]. Every field of the crossing branch."""
    exact = 0.75 / 99.75
    th = ms_loss_threshold(np.array([[0.5]]), np.array([[10.0]]), tol=1e-12)
    assert th.p_star == pytest.approx(exact, abs=2e-12)  # bisection to tol = 1e-12
    assert th.p_star >= exact - 1e-15  # the returned end is the unstable one (hi)
    assert th.rho_no_loss == pytest.approx(0.25, rel=1e-14)
    assert th.rho_all_loss == pytest.approx(100.0, rel=1e-14)
    assert th.monotone_on_scan is True and th.restabilises is False
    assert th.scan_p.size == 65 and th.scan_rho[1] > 1.0


def test_ms_loss_threshold_bisection_stops_at_tol_and_returns_the_unstable_end() -> None:
    """a = 0.5, b^2 = 0.25 + 0.75/0.501: p* = 0.501 in the scan bracket [32/64, 33/64] (n_scan = 65).

    With tol = 2^-7 the bisection halves once (width 2^-6 > tol, then 2^-7 = tol stops it):
    mid = 0.5 + 2^-7 is unstable (> p*), so the bracket is [0.5, 0.5078125] and p_star its
    upper, unstable end; all numbers are dyadic, so the comparison is exact."""
    b2 = 0.25 + 0.75 / 0.501
    th = ms_loss_threshold(np.array([[0.5]]), np.array([[np.sqrt(b2)]]), tol=2.0**-7)
    assert th.p_star == 0.5 + 2.0**-7
    # a finer tol keeps halving: the bracket containing p* = 0.501 is then [0.5, 0.5 + 2^-9]
    fine = ms_loss_threshold(np.array([[0.5]]), np.array([[np.sqrt(b2)]]), tol=2.0**-9)
    assert fine.p_star == 0.5 + 2.0**-9


@pytest.mark.parametrize("step, monotone", [(5e-13, True), (2e-12, False)])
def test_ms_loss_threshold_monotone_tolerance(step: float, monotone: bool) -> None:
    """The radius may fall by up to 1e-12 per scan step and still count as nondecreasing
    (round-off of the eigenvalues, ~1e-16 here); a fall of 2e-12 per step does not.

    Scalar modes: rho(p) = 0.25 - 2 step p, so with n_scan = 3 (p = 0, 1/2, 1) each step falls
    by `step`."""
    b = np.sqrt(0.25 - 2 * step)
    th = ms_loss_threshold(np.array([[0.5]]), np.array([[b]]), n_scan=3)
    assert th.monotone_on_scan is monotone
    assert th.p_star == 1.0


def test_ms_loss_threshold_restabilises_for_two_stable_modes() -> None:
    """Psi_1 = [[0.5, 2], [0, 0.5]], Psi_2 = Psi_1^T: each is MS stable alone (rho = 0.25 at
    p = 0 and p = 1), random switching between them is not. rho(p) = rho(1 - p) by symmetry
    (transposition), so the unstable set is (p*, 1 - p*): not monotone, restabilises.

    p* is compared with a root found by scipy's brentq on a radius assembled here (tol 1e-10)."""
    a = np.array([[0.5, 2.0], [0.0, 0.5]])

    def rho(p: float) -> float:
        M = (1 - p) * np.kron(a, a) + p * np.kron(a.T, a.T)
        return float(np.max(np.abs(np.linalg.eigvals(M))))

    exact = scipy.optimize.brentq(lambda p: rho(p) - 1.0, 0.0, 0.125, xtol=1e-14)
    th = ms_loss_threshold(a, a.T, n_scan=9, tol=1e-10)
    assert th.p_star == pytest.approx(exact, abs=2e-10)
    assert th.rho_no_loss == pytest.approx(0.25, rel=1e-12)
    assert th.rho_all_loss == pytest.approx(0.25, rel=1e-12)
    assert th.monotone_on_scan is False and th.restabilises is True
    np.testing.assert_allclose(th.scan_rho, [rho(p) for p in np.linspace(0, 1, 9)], rtol=1e-12)


def test_lemma2_certificate_rate_item_is_rigorously_verified() -> None:
    """The scalar item prod alpha_s^r_s > 1 (alpha = None) carries a rigorous verification:
    proved when the rate clears 1 (rate 1.5^0.5 0.9^0.5 = 1.162), not proved when it is below
    1 (0.05/0.95 rates: 1.5^0.05 0.9^0.95 = 0.92); its rigorous margin never exceeds the float one."""
    modes = [0.5 * np.eye(2), 0.5 * np.eye(2)]
    ok = lemma2_certificate(modes, np.eye(2), [1.5, 0.9], [0.5, 0.5])
    assert ok.valid and ok.proved
    v = ok.scalar_verification(0)
    assert v.status == "proved"
    name, value, thr, _ = ok.scalars[0]
    assert name == "prod alpha_s^r_s > 1" and value == pytest.approx(np.sqrt(1.35), rel=1e-15)
    assert 0 < v.margin <= value - thr
    slow = lemma2_certificate(modes, np.eye(2), [1.5, 0.9], [0.05, 0.95])
    assert not slow.valid and not slow.proved
    assert slow.scalar_verification(0).status != "proved"
    # with a target alpha both scalar items are proved: the rate one by interval logarithms,
    # alpha > 1 by exact comparison of the given float
    tgt = lemma2_certificate(modes, np.eye(2), [1.5, 0.9], [0.5, 0.5], alpha=1.1)
    assert [tgt.scalar_verification(i).status for i in range(2)] == ["proved", "proved"]
    assert 0 < tgt.scalar_verification(0).margin <= np.sqrt(1.35) - 1.1


def test_mode_family_messages_name_the_mode() -> None:
    """_as_modes names the offending entry, modes[0] included."""
    with pytest.raises(ValueError, match=r"^modes\[0\] must be square"):
        best_alphas([np.ones((2, 3))], np.eye(2))
    with pytest.raises(ValueError, match=r"^modes\[0\] contains NaN"):
        lemma2_certificate([np.full((2, 2), np.nan)], np.eye(2), [1.5], [1.0])
    with pytest.raises(ValueError, match=r"^modes\[1\] must be 2x2, got 3x3"):
        best_alphas([np.eye(2), np.eye(3)], np.eye(2))


def test_ms_loss_threshold_tol_below_the_float_spacing_terminates() -> None:
    """A positive tol below the float spacing at p* (here ~1e-18) used to loop forever (the
    midpoint of two adjacent floats is one of them); the bisection now stops at adjacent ends.

    a = 0.5, b = 10: p* = 0.75/99.75 = 0.00752 (closed form); the radius is evaluated with
    ~1e-16 relative round-off, so the computed crossing is within ~1e-15 of it."""
    exact = 0.75 / 99.75
    th = ms_loss_threshold(np.array([[0.5]]), np.array([[10.0]]), tol=1e-300)
    assert th.p_star == pytest.approx(exact, abs=1e-15)
    coarse = ms_loss_threshold(np.array([[0.5]]), np.array([[10.0]]), tol=1e-13)
    assert abs(th.p_star - coarse.p_star) <= 1e-13


def test_p_symmetry_check_boundary() -> None:
    """P is accepted with an asymmetry of exactly 1e-10 relative (the check is strict >) and
    refused with 2e-10; scale = max |P_ij| = 1 here, so the numbers are exact."""
    at = np.array([[1.0, 1e-10], [0.0, 1.0]])
    assert best_alphas([0.5 * np.eye(2)], at)[0] == pytest.approx(2.0, rel=1e-9)
    with pytest.raises(ValueError, match="^P must be symmetric"):
        best_alphas([0.5 * np.eye(2)], np.array([[1.0, 2e-10], [0.0, 1.0]]))


def test_mode_family_and_rate_validation_messages() -> None:
    """as_mode_family, check_rates and the alphas check refuse each bad input with a message
    that names the argument and the problem (anchored, so a renamed argument fails)."""
    with pytest.raises(
        ValueError, match=r"^mode must be an \(n, n\) matrix .*got shape \(0, 2, 2\)"
    ):
        as_mode_family(np.zeros((0, 2, 2)))
    with pytest.raises(ValueError, match=r"^psi must be an \(n, n\) matrix .*got shape \(2,\)"):
        as_mode_family([1.0, 2.0], "psi")
    with pytest.raises(ValueError, match="^mode must be a square matrix or a family of them"):
        as_mode_family([[1.0, 2.0], [3.0]])  # ragged
    with pytest.raises(ValueError, match=r"^mode must be square, got matrices of shape \(2, 3\)"):
        as_mode_family(np.ones((2, 3)))
    with pytest.raises(ValueError, match="^fam must be 3x3, got 2x2"):
        as_mode_family(np.eye(2), "fam", size=3)
    assert as_mode_family(np.eye(2)).shape == (1, 2, 2)
    assert as_mode_family([np.eye(2), np.eye(2)], size=2).shape == (2, 2, 2)
    with pytest.raises(ValueError, match=r"^rates must have one entry per mode \(2\), got 3"):
        check_rates([0.2, 0.3, 0.5], 2)
    with pytest.raises(ValueError, match=r"^w must be non-negative, got \[1.5, -0.5\]"):
        check_rates([1.5, -0.5], name="w")
    with pytest.raises(ValueError, match="^rates must sum to 1, got sum 1.1"):
        check_rates([0.5, 0.6])
    # RATE_SUM_TOL = 1e-9: a sum off by 1e-10 is accepted (round-off of given rates), 1e-8 is not
    assert check_rates([0.5, 0.5 + 1e-10]).size == 2
    with pytest.raises(ValueError, match="must sum to 1"):
        check_rates([0.5, 0.5 + 1e-8])
    with pytest.raises(ValueError, match="^alphas must be a numeric vector"):
        lemma2_rate(["a", "b"], [0.5, 0.5])
    with pytest.raises(ValueError, match=r"^alphas must be a 1-D vector, got shape \(1, 2\)"):
        lemma2_rate([[1.1, 0.9]], [0.5, 0.5])
    with pytest.raises(ValueError, match=r"^alphas must be > 0, got \[-1.0, 1.0\]"):
        lemma2_rate([-1.0, 1.0], [0.5, 0.5])
    with pytest.raises(ValueError, match=r"^alphas must have one entry per mode \(2\), got 1"):
        lemma2_certificate([0.5 * np.eye(2), 0.5 * np.eye(2)], np.eye(2), [1.5], [0.5, 0.5])


def test_event_sequence_validation_messages() -> None:
    """sample_events and the sequence checks of propagate/lyapunov_along name the problem."""
    fam = np.array([0.5 * np.eye(2), 0.6 * np.eye(2)])
    with pytest.raises(ValueError, match=r"^n_steps must be a non-negative integer, got 1.5"):
        sample_events([0.5, 0.5], 1.5, seed=0)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="^n_steps must be a non-negative integer, got -1"):
        sample_events([0.5, 0.5], -1, seed=0)
    assert sample_events([0.5, 0.5], np.int64(3), seed=0).size == 3
    # a Generator is used as given (not reseeded): the draws continue its stream
    g1, g2 = np.random.default_rng(5), np.random.default_rng(5)
    np.testing.assert_array_equal(
        sample_events([0.3, 0.7], 20, g1), g2.choice(2, size=20, p=[0.3, 0.7])
    )
    # a certain event
    assert sample_events([0.0, 1.0], 10, seed=1).tolist() == [1] * 10
    with pytest.raises(ValueError, match=r"^events must lie in 0\.\.1"):
        propagate([fam, 0.5 * np.eye(2)], np.ones(2), np.array([2]))
    with pytest.raises(ValueError, match=r"^events must lie in 0\.\.1"):
        propagate([fam, 0.5 * np.eye(2)], np.ones(2), np.array([-1]))
    with pytest.raises(
        ValueError, match="^members must be an integer array of the same length as events"
    ):
        propagate([fam], np.ones(2), np.array([0, 0]), members=np.array([0]))
    with pytest.raises(
        ValueError, match="^members must be an integer array of the same length as events"
    ):
        propagate([fam], np.ones(2), np.array([0]), members=np.array([0.5]))
    with pytest.raises(
        ValueError, match=r"^members\[k\] must index the family of mode events\[k\]"
    ):
        propagate([fam, 0.5 * np.eye(2)], np.ones(2), np.array([0, 1]), members=np.array([1, 1]))
    with pytest.raises(
        ValueError, match=r"^members\[k\] must index the family of mode events\[k\]"
    ):
        propagate([fam], np.ones(2), np.array([0]), members=np.array([-1]))
    with pytest.raises(ValueError, match="^events must be a 1-D integer array"):
        propagate([fam], np.ones(2), np.zeros((1, 1), dtype=int))
    # the members select the family member; the highest index of each family is allowed
    xs = propagate(
        [fam, 0.5 * np.eye(2)], [1.0, 2.0], np.array([0, 1, 0]), members=np.array([1, 0, 0])
    )
    np.testing.assert_allclose(xs, [[1.0, 2.0], [0.6, 1.2], [0.3, 0.6], [0.15, 0.3]], rtol=1e-15)
    assert propagate([fam], [1.0, 2.0], np.array([], dtype=int)).tolist() == [[1.0, 2.0]]


def test_lyapunov_along_values_and_a_zero_mode() -> None:
    """V = x^T P x along a sequence by hand (P = diag(1, 4), diagonal mode 0.5 I: V quarters each
    step); a zero mode sends V to 0 (log -inf) for the rest of the sequence."""
    P = np.diag([1.0, 4.0])
    modes = [0.5 * np.eye(2), np.zeros((2, 2))]
    V = lyapunov_along(modes, P, [1.0, 1.0], np.array([0, 0]))
    np.testing.assert_allclose(V, [5.0, 1.25, 0.3125], rtol=1e-14)
    logV = lyapunov_along(modes, P, [1.0, 1.0], np.array([0, 0]), log=True)
    np.testing.assert_allclose(logV, np.log([5.0, 1.25, 0.3125]), rtol=1e-14)
    z = lyapunov_along(modes, P, [1.0, 1.0], np.array([0, 1, 0]), log=True)
    assert z[1] == pytest.approx(np.log(1.25), rel=1e-14) and z[2] == -np.inf and z[3] == -np.inf
    np.testing.assert_array_equal(
        lyapunov_along(modes, P, [1.0, 1.0], np.array([1, 0]))[1:], [0.0, 0.0]
    )


def test_ms_loss_threshold_radius_exactly_one_is_unstable() -> None:
    """rho = 1 is not mean-square stable (the second moment does not decay): a = 1 gives
    rho(0) = 1 exactly, so p* = 0 although rho(p) = 1 - 0.75 p < 1 for every p > 0 (b = 0.5)."""
    th = ms_loss_threshold(np.array([[1.0]]), np.array([[0.5]]), n_scan=5)
    assert th.rho_no_loss == 1.0
    assert th.p_star == 0.0 and th.restabilises is True


def test_corollary_names_psi1() -> None:
    with pytest.raises(ValueError, match="^psi1 contains NaN"):
        corollary_loss_bound(np.full((2, 2), np.nan), np.eye(2))


def test_ms_loss_threshold_midpoint_with_radius_exactly_one() -> None:
    """a = 0.5, b = 1.5: rho(p) = 0.25 (1 - p) + 2.25 p = 1 exactly at p = 3/8 (dyadic: exact
    arithmetic), the first bisection midpoint of the scan bracket [1/4, 1/2] (n_scan = 5).
    rho = 1 is unstable, so 3/8 is the upper (unstable) end from then on: p_star is 3/8 exactly."""
    th = ms_loss_threshold(np.array([[0.5]]), np.array([[1.5]]), n_scan=5, tol=1e-8)
    np.testing.assert_array_equal(th.scan_rho, [0.25, 0.75, 1.25, 1.75, 2.25])
    assert th.p_star == 0.375


def test_lemma2_certificate_names_alpha() -> None:
    with pytest.raises(ValueError, match="^alpha must be finite"):
        lemma2_certificate([0.5 * np.eye(2)], np.eye(2), [1.5], [1.0], alpha=float("nan"))
