"""The fixed-gain refinement of the sampled H-infinity synthesis (synthesis.sampled_hinf.refine).

The reproducer of the conservatism: single integrator, lambda = 1, T = 0.5, tau in [0.1, 0.45]
(case A), eta = 0.6. The gain K = 0.75 with P = 100 R diag(1, e^2.25) R^T (R the rotation by
0.9424778 rad), gamma = 1e3, passes certify() at alpha = (1.55, 0.595), while the dilated LMI
(slack G12 = 0) is infeasible there. The refinement (R.1) -- an LMI in P for the fixed K --
must accept it, and synthesize() must return a certified gain.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from consensus_verify.certificate import InfeasibleError
from consensus_verify.synthesis.sampled_hinf import (
    FixedGainLMI,
    PaperTheorem2Result,
    SampledConsensusProblem,
    SampledHinfSynthesis,
    certify,
    fixed_gain_point,
    max_alpha1_fixed_gain,
    paper_theorem2_lmi,
    refine_gain,
    synthesize,
)

ALPHA = (1.55, 0.595)


def _problem(T: float = 0.5, tau: tuple[float, float] = (0.1, 0.45)) -> SampledConsensusProblem:
    return SampledConsensusProblem.create(
        [[0.0]], [[1.0]], [[1.0]], [[1.0]], 1.0, T, tau, 0.6, case="A"
    )


def _reproducer_P() -> np.ndarray:
    th = 0.9424778
    R = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    return 100 * R @ np.diag([1.0, math.exp(2.25)]) @ R.T


@pytest.fixture(scope="module")
def problem() -> SampledConsensusProblem:
    return _problem()


def test_reproducer_certified_but_dilated_lmi_infeasible(problem):
    """The conservatism itself: certify() accepts (K, P) where the dilated sufficient LMI is infeasible."""
    assert certify(problem, [[0.75]], _reproducer_P(), 1e3, *ALPHA).valid
    assert not SampledHinfSynthesis(problem).feasible(*ALPHA)


def test_fixed_gain_lmi_accepts_the_reproducer_and_its_point_certifies(problem):
    """(R.1) for K = 0.75 is feasible at alpha = (1.55, 0.595) and its solution passes certify()."""
    assert FixedGainLMI(problem, [[0.75]]).feasible(*ALPHA)
    pt = fixed_gain_point(problem, [[0.75]], *ALPHA, n_grid=41)
    assert pt.certificate.valid
    # the returned P is in the builder's normalisation: certify re-checks it as it stands
    assert certify(problem, pt.K, pt.P, pt.gamma, *ALPHA, n_grid=41).valid


def test_fixed_gain_bound_fails_just_past_its_maximum(problem):
    """max_alpha1_fixed_gain is a boundary: (R.1) is feasible 0.2 % below it in log alpha_1 and not 0.2 % above."""
    a1 = max_alpha1_fixed_gain(problem, [[0.75]], ALPHA[1], rtol=1e-4)
    assert a1 > ALPHA[0]  # better than the point of the issue
    lmi = FixedGainLMI(problem, [[0.75]])
    assert lmi.feasible(math.exp(math.log(a1) * 0.998), ALPHA[1])
    assert not lmi.feasible(math.exp(math.log(a1) * 1.002), ALPHA[1])


def test_refine_gain_never_lowers_the_rate(problem):
    """Alternating (R.1)/(R.2) from a poor gain (K = 0.3) raises the certified alpha_1."""
    r = refine_gain(problem, [[0.3]], ALPHA[1], iterations=2, n_grid=41)
    first = r.history[0][1]
    assert all(c.passed for c in r.certificate.checks)  # every inequality; the rate is < 1 here
    assert r.alpha_1 >= math.exp(math.log(first) * 0.999)
    assert max(a for step, a in r.history if step == "P") > first  # the alternation helped here


@pytest.mark.parametrize(("T", "tau"), [(0.5, (0.1, 0.45)), (1.0, (0.0, 0.9))])
def test_synthesize_certifies_the_reproducer(T, tau):
    """synthesize() returns a certified gain with alpha_1^eta alpha_2^(1-eta) > 1 (it raised before)."""
    prob = _problem(T, tau)
    res = synthesize(prob, n_grid=41)
    assert res.certificate.valid and res.alpha > 1
    assert certify(prob, res.K, res.P, res.gamma, res.alpha_1, res.alpha_2, n_grid=41).valid


def test_refinement_errors_are_worded_as_sufficient_conditions(problem):
    with pytest.raises(ValueError, match="K0 must have 1 columns"):
        refine_gain(problem, [[0.75, 0.0]], ALPHA[1])
    # a destabilising gain: no P certifies it, and the error says what that means
    with pytest.raises(InfeasibleError, match="sufficient LMI"):
        refine_gain(problem, [[10.0]], ALPHA[1], iterations=0)


def test_case_b_twin_runs_and_keeps_the_protocol_gain_structure():
    """paper_theorem2_lmi (Fan et al., Theorem 2 structure): structured=True gives Kbar = [K, 0] when solved."""
    prob = SampledConsensusProblem.create(
        [[-1.0]], [[1.0]], [[1.0]], [[1.0]], 1.0, 0.5, (0.6, 0.9), 0.6, case="B"
    )
    res = paper_theorem2_lmi(prob, 0.99, 0.99, structured=True, n_grid=5)
    assert isinstance(res, PaperTheorem2Result)
    assert np.isfinite(res.max_margin) or math.isnan(res.max_margin)
    if res.Kbar is not None:
        assert np.allclose(res.Kbar[:, 1:], 0.0)
    with pytest.raises(ValueError, match="case B"):
        paper_theorem2_lmi(_problem(), 0.99, 0.99, structured=True)


def test_mean_square_refinement_certifies_a_faster_rate(problem):
    """MS mode on the reproducer: the fixed-gain refinement certifies a larger alpha_ms than the dilated LMI alone."""
    dilated = synthesize(problem, mode="MS", n_grid=41, gain_refinement=-1)
    refined = synthesize(problem, mode="MS", n_grid=41)
    assert dilated.method == "dilated" and refined.method == "fixed-gain"
    assert refined.certificate.valid and refined.alpha > dilated.alpha > 1
    assert certify(
        problem, refined.K, refined.P, refined.gamma, refined.alpha_1, None, mode="MS", n_grid=41
    ).valid


# ---------------------------------------------------------------------------------------------
# the rate bisections (refine._bisect_log, refine._max_alpha1) on feasible sets known exactly
# ---------------------------------------------------------------------------------------------


class _Threshold:
    """A stand-in LMI: feasible iff log alpha_1 <= c (records every rate asked)."""

    def __init__(self, c: float) -> None:
        self.c = c
        self.asked: list[float] = []

    def feasible(self, a1: float, a2: float | None = None) -> bool:
        self.asked.append(a1)
        return math.log(a1) <= self.c


@pytest.mark.parametrize("c", [0.37, -0.2, 1e-4])
def test_bisect_log_brackets_the_threshold(c: float) -> None:
    """Largest feasible x in [lo, hi] on the log scale, within rtol max(|log hi|, 1e-3) below c."""
    from consensus_verify.synthesis.sampled_hinf.refine import _bisect_log

    lo, hi = math.exp(c - 1.0), math.exp(c + 0.5)
    for rtol in (1e-2, 1e-6):
        x = _bisect_log(_Threshold(c).feasible, lo, hi, rtol)
        assert math.log(x) <= c
        assert c - math.log(x) <= rtol * max(abs(c) + 2 * rtol, 1e-3)


@pytest.mark.parametrize(
    ("c", "start"), [(0.8, 1.0), (0.8, 1.3), (-0.3, 1.0), (0.1, 1.5), (2e-3, 1.0)]
)
def test_max_alpha1_expands_or_contracts_to_the_threshold(c: float, start: float) -> None:
    """From a feasible start the step doubles until infeasible, from an infeasible one it steps
    down (by 0.5 |log start| + 0.05 in log) until feasible; then the bisection: within rtol of c."""
    from consensus_verify.synthesis.sampled_hinf.refine import _max_alpha1

    lmi = _Threshold(c)
    got = _max_alpha1(lmi, 0.9, start, 1e-5)
    assert math.log(got) <= c and c - math.log(got) <= 1e-5 * max(abs(c) * 1.1, 1e-3)
    if math.log(start) > c:  # the first steps down are exactly the documented ones
        step = 0.5 * abs(math.log(start)) + 0.05
        assert math.log(lmi.asked[1]) == pytest.approx(math.log(start) - step, abs=1e-14)
    else:  # the first step up is max(0.05, |log start|)
        assert math.log(lmi.asked[1]) == pytest.approx(
            math.log(start) + max(0.05, abs(math.log(start))), abs=1e-14
        )


def test_max_alpha1_gives_nan_after_eight_steps_down() -> None:
    """Nothing feasible within 8 steps below the start: nan (8 + 1 feasibility calls)."""
    from consensus_verify.synthesis.sampled_hinf.refine import _max_alpha1

    lmi = _Threshold(
        -0.05 * 8.5
    )  # each step from start 1 lowers log alpha by 0.05: 8 steps reach -0.4
    assert math.isnan(_max_alpha1(lmi, 0.9, 1.0, 1e-4))
    assert len(lmi.asked) == 9
    ok = _Threshold(-0.05 * 7.5)  # reached at the 8th step
    assert math.log(_max_alpha1(ok, 0.9, 1.0, 1e-4)) == pytest.approx(-0.375, abs=1e-4)


# ---------------------------------------------------------------------------------------------
# fixed_gain_point: gamma at its boundary, the point re-certified, bad input
# ---------------------------------------------------------------------------------------------


def test_fixed_gain_point_gamma_min_is_the_lmi_boundary(problem):
    """gamma_min is where (R.1) gains a margin: feasible at gamma_min, not 0.3 % below it (the
    bisection resolves 1e-3 in log gamma); gamma = backoff gamma_min; P on the supply scale T."""
    K = [[0.75]]
    pt = fixed_gain_point(problem, K, *ALPHA, n_grid=11, gamma_backoff=1.2)
    lmi = FixedGainLMI(problem, K)
    assert lmi.margin_at(*ALPHA, gamma=pt.gamma_min) > lmi.mu
    assert lmi.margin_at(*ALPHA, gamma=pt.gamma_min * math.exp(-3e-3)) <= lmi.mu
    assert pt.gamma == pytest.approx(1.2 * pt.gamma_min, rel=1e-14)
    assert pt.margin > lmi.mu and pt.epsilon > 0 and (pt.alpha_1, pt.alpha_2) == ALPHA
    assert pt.certificate.valid and pt.K.tolist() == K
    # the P of the point is in certify's default normalisation (supply scale T): valid as it stands,
    # and the certificate fails for a gamma below the LMI's minimum
    assert certify(problem, pt.K, pt.P, pt.gamma, *ALPHA, n_grid=11).valid
    assert not certify(problem, pt.K, pt.P, 0.5 * pt.gamma_min, *ALPHA, n_grid=11).valid


def test_fixed_gain_point_refusals_name_the_cause(problem):
    """No margin even at gamma_cap, or at the rates: InfeasibleError saying which."""
    with pytest.raises(
        InfeasibleError,
        match=r"no margin for the gain at alpha = \(1\.55, 0\.595\) with gamma <= 0\.001",
    ):
        fixed_gain_point(problem, [[0.75]], *ALPHA, gamma_cap=1e-3, n_grid=5)
    with pytest.raises(InfeasibleError, match=r"fixed-gain LMI \(R\.1\).*alpha = \(3, 0\.595\)"):
        fixed_gain_point(problem, [[0.75]], 3.0, ALPHA[1], n_grid=5)
    with pytest.raises(ValueError, match="alpha_2 is required"):
        FixedGainLMI(problem, [[0.75]]).margin_at(1.1)
    with pytest.raises(ValueError, match="mode must be 'ADS' or 'MS'"):
        FixedGainLMI(problem, [[0.75]], mode="XX")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="K must have 1 columns"):
        FixedGainLMI(problem, [[0.75, 1.0]])


# ---------------------------------------------------------------------------------------------
# the alternation (refine_gain) and the alpha_2 search (best_rate_fixed_gain) on stand-in LMIs
# ---------------------------------------------------------------------------------------------


def _c(k: float) -> float:
    """Stand-in boundary: (R.1) for the gain k is feasible iff log alpha_1 <= 0.5 - (k - 1)^2."""
    return 0.5 - (k - 1.0) ** 2


class _Stubs:
    """Stand-ins for FixedGainLMI, FixedLyapunovLMI and certify inside refine.py.

    (R.1) for gain k: feasible iff log a1 <= _c(k) + shift(a2); its point is P = [[k]], s = 0.3,
    gamma = 2. (R.2) for that P: feasible iff log a1 <= _c(k') with the improved gain
    k' = (k + 1) / 2, which gain() returns. certify passes iff log alpha_1 <= cert_max."""

    def __init__(
        self,
        cert_max: float = math.inf,
        flat: bool = False,
        margin_ok: bool = True,
        level: float = 0.5,
    ) -> None:
        self.cert_max, self.flat, self.margin_ok = cert_max, flat, margin_ok
        self.cert_calls: list[tuple] = []
        self.built: list[float] = []
        self.built_kw: list[dict] = []
        self.level = level
        stubs = self

        def bound(k: float, a2: float | None) -> float:
            shift = 0.0 if a2 is None else -4.0 * (math.log(a2) + 0.3) ** 2  # best alpha_2 = e^-0.3
            return (stubs.level if stubs.flat else _c(k)) + shift

        class FG:
            mu = REFINE_MARGIN_STUB

            def __init__(self, problem: object, K: object, **kw: object) -> None:
                self.k = float(np.asarray(K)[0, 0])
                stubs.built.append(self.k)
                stubs.built_kw.append(kw)

            def feasible(self, a1: float, a2: float | None = None) -> bool:
                return math.log(a1) <= bound(self.k, a2)

            def margin_at(self, a1: float, a2: float | None = None) -> float:
                return 1.0 if stubs.margin_ok and self.feasible(a1, a2) else 0.0

            def point(self) -> tuple:
                return np.array([[self.k]]), 0.3, 2.0

        class FL:
            def __init__(self, problem: object, P: object, **kw: object) -> None:
                self.k = (float(np.asarray(P)[0, 0]) + 1.0) / 2.0

            def feasible(self, a1: float, a2: float | None = None) -> bool:
                return math.log(a1) <= bound(self.k, a2)

            def gain(self) -> np.ndarray:
                return np.array([[self.k]])

        self.FG, self.FL = FG, FL

    def certify(
        self,
        problem: object,
        K: object,
        P: object,
        gamma: float,
        a1: float,
        a2: float | None,
        **kw: object,
    ) -> object:
        from consensus_verify.certificate import Certificate, check_definite

        self.cert_calls.append((np.asarray(K).tolist(), gamma, a1, a2, kw))
        c = Certificate()
        c.add(
            check_definite(
                np.array([[1.0 if math.log(a1) <= self.cert_max else -1.0]]),
                "stand-in",
                sense="pos",
            )
        )
        return c

    def install(self, monkeypatch: pytest.MonkeyPatch) -> None:
        from consensus_verify.synthesis.sampled_hinf import refine

        monkeypatch.setattr(refine, "FixedGainLMI", self.FG)
        monkeypatch.setattr(refine, "FixedLyapunovLMI", self.FL)
        monkeypatch.setattr(refine, "certify", self.certify)


REFINE_MARGIN_STUB = 2e-7


def test_refine_gain_alternation_follows_the_improving_gains(monkeypatch, problem):
    """Each round: (R.1)'s P for the current gain, (R.2)'s gain for that P, (R.1) again; the history
    records both boundaries; the best gain is kept; the final rate is log-backed-off by 0.999 and
    certified with gamma * 1.001 and the point's supply scale."""
    st = _Stubs()
    st.install(monkeypatch)
    r = refine_gain(problem, [[0.2]], None, mode="MS", iterations=2, rtol=1e-6, n_grid=7)
    ks = [0.2, 0.6, 0.6, 0.8, 0.8]  # k0, then (R.2)'s k' = (k + 1)/2 twice
    assert [s for s, _ in r.history] == ["P", "K", "P", "K", "P"]
    for (_, a), k in zip(r.history, ks, strict=True):
        assert _c(k) - 1e-6 * 1.1 * abs(_c(k)) <= math.log(a) <= _c(k)
    assert r.K.tolist() == [[0.8]] and r.alpha_2 is None
    a_best = r.history[-1][1]
    assert (
        r.alpha_1 == pytest.approx(math.exp(math.log(a_best) * 0.999), rel=1e-14)
        and r.rate == r.alpha_1
    )
    assert (
        r.gamma == pytest.approx(2.0 * 1.001, rel=1e-14)
        and r.supply_scale == 0.3
        and r.P.tolist() == [[0.8]]
    )
    ((Kc, gc, a1c, a2c, kw),) = st.cert_calls
    assert Kc == [[0.8]] and gc == r.gamma and a1c == r.alpha_1 and a2c is None
    assert kw == {"mode": "MS", "supply_scale": 0.3, "n_grid": 7} and r.certificate.valid


def test_refine_gain_stops_when_the_rate_stalls_and_backs_off_further(monkeypatch, problem):
    """A flat boundary: the first round gains nothing, so the loop stops after it (iterations = 5);
    iterations = 0 keeps K0; a certificate passing only further inside is met by the next back-off
    (0.99, 0.95, 0.9 in log alpha_1); one failing everywhere is an InfeasibleError naming it."""
    st = _Stubs(flat=True)
    st.install(monkeypatch)
    r = refine_gain(problem, [[0.2]], None, mode="MS", iterations=5, rtol=1e-6)
    assert [s for s, _ in r.history] == ["P", "K", "P"]
    r0 = refine_gain(problem, [[0.2]], None, mode="MS", iterations=0, rtol=1e-6)
    assert len(r0.history) == 1 and r0.K.tolist() == [[0.2]]
    a_best = r0.history[0][1]
    for bo in (0.99, 0.95, 0.9):
        st2 = _Stubs(flat=True, cert_max=math.log(a_best) * (bo + 0.001))
        st2.install(monkeypatch)
        r2 = refine_gain(problem, [[0.2]], None, mode="MS", iterations=0, rtol=1e-6)
        assert r2.alpha_1 == pytest.approx(math.exp(math.log(a_best) * bo), rel=1e-14)
        assert len(st2.cert_calls) == {0.99: 2, 0.95: 3, 0.9: 4}[bo]
    _Stubs(flat=True, cert_max=0.0).install(monkeypatch)
    with pytest.raises(
        InfeasibleError,
        match=r"fixed-gain LMI \(R\.1\): the solver point failed the certificate: \['stand-in",
    ):
        refine_gain(problem, [[0.2]], None, mode="MS", iterations=0)
    _Stubs(flat=True, margin_ok=False).install(monkeypatch)
    with pytest.raises(InfeasibleError, match=r"no margin at the backed-off rate \(0\.000e\+00\)"):
        refine_gain(problem, [[0.2]], None, mode="MS", iterations=0)


def test_refine_gain_below_rate_one_and_refusals(monkeypatch, problem):
    """A best rate below 1 is backed off multiplicatively (alpha * 0.999); a gain for which (R.1) is
    nowhere feasible raises; iterations must be a non-negative integer."""
    st = _Stubs()
    st.install(monkeypatch)
    r = refine_gain(problem, [[0.1]], None, mode="MS", iterations=0, rtol=1e-6)  # _c(0.1) = -0.31
    a_best = r.history[0][1]
    assert a_best < 1 and r.alpha_1 == pytest.approx(a_best * 0.999, rel=1e-14)
    with pytest.raises(
        InfeasibleError,
        match=r"infeasible for the given gain at every alpha_1 tried \(alpha_2 = None\)",
    ):
        refine_gain(
            problem, [[-3.0]], None, mode="MS", iterations=0
        )  # _c(-3) = -15.5: beyond 8 steps down
    for bad in (-1, 1.5):
        with pytest.raises(
            ValueError, match=f"iterations must be a non-negative integer, got {bad}"
        ):
            refine_gain(problem, [[0.2]], None, iterations=bad)  # type: ignore[arg-type]


def test_best_rate_fixed_gain_finds_the_best_alpha_2(monkeypatch, problem):
    """The stand-in (R.1) boundary log a1 <= 0.5 - (k-1)^2 - 4 (log a2 + 0.3)^2: the rate
    0.6 log a1 + 0.4 log a2 is largest at log a2 = -0.3 + 0.4 / (2 * 0.6 * 4) = -0.2167; the grid's
    best point, refined by golden sections, is returned with its alpha_1 (bisection, rtol)."""
    from consensus_verify.synthesis.sampled_hinf import best_rate_fixed_gain

    _Stubs().install(monkeypatch)
    grid = [0.5, 0.7, 0.8, 0.95]
    for steps in (0, 4):
        rate, a1, a2 = best_rate_fixed_gain(problem, [[1.0]], grid, golden_steps=steps)
        assert rate == pytest.approx(a1**0.6 * a2**0.4, rel=1e-14)
        assert (
            0.5 - 4 * (math.log(a2) + 0.3) ** 2 - 1.1e-4 * 0.5
            <= math.log(a1)
            <= 0.5 - 4 * (math.log(a2) + 0.3) ** 2
        )
        if steps == 0:
            assert a2 == 0.8  # log 0.8 = -0.223, the grid point nearest -0.2167
        else:
            assert abs(math.log(a2) + 0.2167) < 0.02
    # defaults: 4 golden steps, rtol 1e-4 (alpha_1 within 1e-4 |log alpha_1| of its boundary)
    rate, a1, a2 = best_rate_fixed_gain(problem, [[1.0]], grid)
    lb = 0.5 - 4 * (math.log(a2) + 0.3) ** 2
    assert lb - 1.1e-4 * abs(lb) <= math.log(a1) <= lb and abs(math.log(a2) + 0.2167) < 0.02
    assert best_rate_fixed_gain(problem, [[-3.0]], grid)[0] == 0.0  # nothing feasible: rate 0
    with pytest.raises(ValueError, match="alpha2_grid is empty"):
        best_rate_fixed_gain(problem, [[1.0]], [])
    with pytest.raises(ValueError, match="alpha_2"):
        best_rate_fixed_gain(problem, [[1.0]], [0.5, -0.1])


# ---------------------------------------------------------------------------------------------
# (R.1) and (R.2) re-assembled in numpy at the solver's point (the module docstring's forms)
# ---------------------------------------------------------------------------------------------


def _schur_lmi(problem, P, a, s, h, blocks, unc):
    """The scaled Schur form of (E.1) (``< 0``) as the refine module's docstring writes it.

    ``blocks``: (weight, Psi, uncertain); ``unc``: None, ("R1", delta, Eb) or ("R2", eps, Eb)."""
    from consensus_verify.synthesis.sampled_hinf import input_normalisation

    su, _ = input_normalisation(problem)
    ucl = problem.uncertain_loop(su)
    Gt, Ct, Db = ucl.Gtil, ucl.Ctil, ucl.Dbar
    N, q, nb = P.shape[0], Gt.shape[1], len(blocks)
    extra = 0 if unc is None else (Db.shape[1] if unc[0] == "R1" else unc[2].shape[0])
    dim = N + q + nb * N + extra
    M = np.zeros((dim, dim))
    M[:N, :N] = -(a * P - s * Ct.T @ Ct)
    M[N : N + q, N : N + q] = -h * np.eye(q)
    for i, (w, Psi, _) in enumerate(blocks):
        o = N + q + i * N
        M[o : o + N, :N] = w * P @ Psi
        M[o : o + N, N : N + q] = w * P @ Gt
        M[o : o + N, o : o + N] = -P
    if unc is not None:
        kind, mult, Eb = unc
        iu, (wu, _, _) = next((i, b) for i, b in enumerate(blocks) if b[2])
        o = N + q + iu * N
        if kind == "R1":  # Schur complement of -delta I: delta Eb^T Eb and the column P Dbar
            M[:N, :N] += mult * Eb.T @ Eb
            M[dim - extra :, o : o + N] = wu * Db.T @ P
        else:  # eps U U^T in the Psi block, Eb (K) in the extra row
            M[o : o + N, o : o + N] += mult * wu**2 * P @ Db @ Db.T @ P
            M[dim - extra :, :N] = Eb
        M[dim - extra :, dim - extra :] = -mult * np.eye(extra)
    M = np.tril(M) + np.tril(M, -1).T
    W = np.eye(dim)
    W[:N, :N] = np.eye(N) / math.sqrt(problem.T)
    for i, (w, _, _) in enumerate(blocks):
        W[:N, N + q + i * N : N + q + (i + 1) * N] = w * np.eye(N) / math.sqrt(problem.T)
    return W @ M @ W.T


def _blocks(problem, mode, Kh):
    from consensus_verify.synthesis.sampled_hinf import input_normalisation

    ucl = problem.uncertain_loop(input_normalisation(problem)[0])
    psi1, psi2 = ucl.psi1_nominal(Kh), ucl.psi2(Kh)
    if mode == "MS":
        return (
            [(math.sqrt(problem.eta), psi1, True), (math.sqrt(1 - problem.eta), psi2, False)],
            psi2,
            ucl,
        )
    return [(1.0, psi1, True)], psi2, ucl


# lambda_max at the solver's point vs its margin t: Clarabel's feasibility tolerance ~1e-8 on
# these O(1)-scaled blocks; 1e-6 leaves room for badly scaled optima and still separates a
# wrong block (the perturbed gain below moves lambda_max by > 1e-3)
SOLVER_ATOL = 1e-6


@pytest.mark.parametrize(("mode", "alphas"), [("ADS", ALPHA), ("MS", (1.02, None))])
def test_fixed_gain_lmi_point_reassembled_has_the_reported_margin(problem, mode, alphas):
    """(R.1) at the solver's (P, delta, s, h): every LMI has lambda_max <= -t, the largest = -t;
    P <= I, s in [1e-7 T, T], h <= gamma_cap^2 s; point() maps P back (W_c^T P W_c), gamma = sqrt(h/s)."""
    from consensus_verify.synthesis.sampled_hinf import input_normalisation

    K = np.array([[0.75]])
    lmi = FixedGainLMI(problem, K, mode=mode)
    t = lmi.margin_at(*alphas)
    su, Wc = input_normalisation(problem)
    Kh = su[:, None] * K
    blocks, psi2, ucl = _blocks(problem, mode, Kh)
    P, d, s, h = (np.asarray(v.value, dtype=float) for v in (lmi.P, lmi.delta, lmi.s, lmi.h))
    P = (P + P.T) / 2
    lm = [
        _lmax(
            _schur_lmi(problem, P, alphas[0] ** -2, s, h, blocks, ("R1", float(d), ucl.Ebar_of(Kh)))
        )
    ]
    if mode == "ADS":
        lm.append(_lmax(_schur_lmi(problem, P, alphas[1] ** -2, s, h, [(1.0, psi2, False)], None)))
    assert max(lm) == pytest.approx(-t, abs=SOLVER_ATOL) and t > lmi.mu
    assert _lmax(P) <= 1 + 1e-7 and problem.T * 1e-7 * (1 - 1e-6) <= s <= problem.T * (1 + 1e-9)
    Po, so, go = lmi.point()
    assert np.allclose(Po, Wc.T @ P @ Wc, rtol=1e-12, atol=1e-14) and so == float(s)
    assert go == pytest.approx(math.sqrt(float(h) / float(s)), rel=1e-12)
    # a wrong gain in the re-assembly is seen (the check can fail)
    bad, _, _ = _blocks(problem, mode, 1.5 * Kh)
    assert (
        _lmax(
            _schur_lmi(
                problem, P, alphas[0] ** -2, s, h, bad, ("R1", float(d), ucl.Ebar_of(1.5 * Kh))
            )
        )
        > -t + 1e-3
    )


# the reproducer's P is a mean-square Lyapunov matrix for some gain only at alpha_ms < 1
@pytest.mark.parametrize(("mode", "alphas"), [("ADS", ALPHA), ("MS", (0.9, None))])
def test_fixed_lyapunov_lmi_point_reassembled_has_the_reported_margin(problem, mode, alphas):
    """(R.2) for the reproducer's P (normalised to ||P_hat|| = 1): at the solver's (K, eps, s, h)
    every LMI has lambda_max <= -t, the largest = -t; gain() maps K back; the gain certifies."""
    from consensus_verify.synthesis.sampled_hinf import FixedLyapunovLMI, input_normalisation

    su, Wc = input_normalisation(problem)
    Wi = np.linalg.inv(Wc)
    P0 = _reproducer_P()
    lmi = FixedLyapunovLMI(problem, P0, mode=mode)
    t = lmi.margin_at(*alphas)
    Ph = Wi.T @ P0 @ Wi
    Ph = Ph / np.linalg.norm(Ph, 2)
    Kh = np.asarray(lmi.Kh.value, dtype=float)
    e, s, h = (float(np.asarray(v.value)) for v in (lmi.eps, lmi.s, lmi.h))
    blocks, psi2, ucl = _blocks(problem, mode, Kh)
    lm = [_lmax(_schur_lmi(problem, Ph, alphas[0] ** -2, s, h, blocks, ("R2", e, ucl.Ebar_of(Kh))))]
    if mode == "ADS":
        lm.append(_lmax(_schur_lmi(problem, Ph, alphas[1] ** -2, s, h, [(1.0, psi2, False)], None)))
    assert max(lm) == pytest.approx(-t, abs=SOLVER_ATOL) and t > lmi.mu and lmi.feasible(*alphas)
    assert np.allclose(lmi.gain(), Kh / su[:, None], rtol=1e-14)
    assert np.linalg.norm(Kh) <= 1e4 * (1 + 1e-9) and problem.T * 1e-7 * (
        1 - 1e-6
    ) <= s <= problem.T * (1 + 1e-9)
    # the gain is certified with that P (rescaled to the LMI's supply scale s)
    cert = certify(
        problem,
        lmi.gain(),
        Wc.T @ Ph @ Wc,
        math.sqrt(h / s) * 1.001,
        *alphas,
        mode=mode,
        supply_scale=s,
        n_grid=11,
    )
    assert all(c.passed for c in cert.checks), cert.failures()
    with pytest.raises(ValueError, match="alpha_2 is required for mode='ADS'"):
        FixedLyapunovLMI(problem, P0).margin_at(1.1)
    with pytest.raises(ValueError, match="P must be 2x2"):
        FixedLyapunovLMI(problem, np.eye(3))


def _lmax(M):
    return float(np.linalg.eigvalsh(M)[-1])


def test_fixed_gain_point_names_a_bad_backoff(problem):
    with pytest.raises(ValueError, match="^gamma_backoff must be"):
        fixed_gain_point(problem, [[0.75]], *ALPHA, gamma_backoff=-1.0, n_grid=3)


def test_refine_gain_defaults_and_a_best_rate_of_exactly_one(monkeypatch, problem):
    """The (R.1) builders get the documented defaults (mode, Clarabel, gamma_cap 1e4); a best
    rate of exactly 1 is backed off multiplicatively (1 * 0.999), not in log (which would stay 1)."""
    st = _Stubs(flat=True, level=0.0)  # feasible iff log alpha_1 <= 0: the bisection returns 1.0
    st.install(monkeypatch)
    r = refine_gain(problem, [[0.2]], None, mode="MS", iterations=0)
    assert r.history == [("P", 1.0)] and r.alpha_1 == 0.999
    assert all(kw == {"mode": "MS", "solver": "CLARABEL", "gamma_cap": 1e4} for kw in st.built_kw)
    refine_gain(problem, [[0.2]], None, mode="MS", iterations=0, solver="SCS", gamma_cap=50.0)
    assert st.built_kw[-1] == {"mode": "MS", "solver": "SCS", "gamma_cap": 50.0}


def test_feasible_needs_a_margin_strictly_above_the_floor(problem):
    """feasible() is margin > floor: a margin equal to the floor is not strict feasibility, one
    just above is (the solve replaced by its stated margin); a solver failure counts as infeasible."""
    from consensus_verify.certificate import SynthesisError
    from consensus_verify.synthesis.sampled_hinf import FixedLyapunovLMI, SampledHinfSynthesis

    lmis = [FixedGainLMI(problem, [[0.75]]), FixedLyapunovLMI(problem, _reproducer_P()),
            SampledHinfSynthesis(problem)]  # fmt: skip
    for lmi in lmis:
        for value, ok in ((lmi.mu, False), (lmi.mu * (1 + 1e-12), True)):
            lmi.margin_at = lambda *a, v=value, **k: v  # type: ignore[method-assign]
            assert lmi.feasible(*ALPHA) is ok

        def fail(*a: object, **k: object) -> float:
            raise SynthesisError("stand-in solver failure")

        lmi.margin_at = fail  # type: ignore[method-assign]
        assert lmi.feasible(*ALPHA) is False


def test_fixed_gain_lmi_names_a_bad_gamma(problem):
    with pytest.raises(ValueError, match="^gamma must be"):
        FixedGainLMI(problem, [[0.75]]).margin_at(*ALPHA, gamma=-1.0)
    with pytest.raises(ValueError, match="^alpha_1 must be"):
        FixedGainLMI(problem, [[0.75]]).margin_at(-1.0, ALPHA[1])
    with pytest.raises(ValueError, match="^alpha_2 must be"):
        FixedGainLMI(problem, [[0.75]]).margin_at(ALPHA[0], 0.0)
