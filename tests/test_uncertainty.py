"""Tests of consensus_verify.uncertainty: B0(tau) = B0bar + D F E, B1 = B1bar - D F E, F^T F <= I.

Every reconstruction is compared with the exact input matrices of
:func:`consensus_verify.sampled.discretize_delayed` (an independent code path:
the decomposition itself never calls it).

Tolerances (stated once, used throughout):

* ``REC_TOL = 1e-10`` relative to ``max(||B_T||, max ||B0||)``: the plants of
  :func:`consensus_verify.testing.strategies.plants` have ``cond(S) <= 8.4`` and
  eigenvalues of modulus >= 0.5, ``T >= 0.01``; the worst cancellation is the
  paper's ``-1/lambda + e^{lambda a}/lambda f`` with ``1/(|lambda| T) <= 200``, so
  round-off is <~ 200 * 8.4 * 16 eps ~ 6e-12.  A modelling error (wrong sign,
  wrong ``a``, wrong block) is O(1).
* ``F_TOL = 1e-12``: ``||F||_2 <= 1`` holds exactly in exact arithmetic; the
  computed entries (``exp``, ``expm1`` ratios, ``expm`` differences divided by a
  bound) carry a few ulps.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from consensus_verify.sampled import discretize_delayed, zoh_integral
from consensus_verify.testing.strategies import delay_ranges, delays, plants, rotating_plants
from consensus_verify.uncertainty import (
    RECONSTRUCTION_TOL,
    DelayUncertainty,
    compare_forms,
    delay_uncertainty,
    generic_delta_bound,
)

# the library must not warn on ordinary input (a deprecated numpy call, a division by zero in a
# discarded branch or an overflow would be a latent bug): every warning fails these tests
pytestmark = pytest.mark.filterwarnings("error")

REC_TOL = 1e-10
F_TOL = 1e-12
PERIODS = st.sampled_from([0.01, 0.1, 0.5])


def _exact(A: np.ndarray, B: np.ndarray, T: float, tau: float) -> tuple[np.ndarray, np.ndarray]:
    d = discretize_delayed(A, B, T, tau)
    assert d.m == 1
    return d.B0, d.B1


def _check_reconstruction(
    unc: DelayUncertainty, taus: list[float], rec_tol: float = REC_TOL
) -> None:
    A, B, T = unc.A, unc.B, unc.T
    BT = discretize_delayed(A, B, T, 0.0).BT
    for tau in taus:
        b0, b1 = _exact(A, B, T, tau)
        scale = max(float(np.linalg.norm(BT, 2)), float(np.linalg.norm(b0, 2)), 1e-300)
        assert np.linalg.norm(unc.B0(tau) - b0, 2) <= rec_tol * scale, (unc.form, tau)
        assert np.linalg.norm(unc.B1(tau) - b1, 2) <= rec_tol * scale, (unc.form, tau)
        assert np.linalg.norm(unc.F(tau), 2) <= 1.0 + F_TOL, (unc.form, tau)
    # B0bar + B1bar = B_T for every form (the perturbations cancel in B0 + B1)
    assert np.linalg.norm(unc.B0bar + unc.B1bar - BT, 2) <= rec_tol * max(
        1.0, float(np.linalg.norm(BT, 2))
    )


@st.composite
def _range_and_taus(draw: st.DrawFn, T: float) -> tuple[tuple[float, float], list[float]]:
    lo, hi = draw(delay_ranges(0.0, T))
    inner = draw(st.lists(delays(lo, hi), min_size=1, max_size=4))
    return (lo, hi), [lo, hi, *inner]


@st.composite
def _case(draw: st.DrawFn, **plant_kwargs: object):  # type: ignore[no-untyped-def]
    plant = draw(plants(**plant_kwargs))  # type: ignore[arg-type]
    T = draw(PERIODS)
    rng, taus = draw(_range_and_taus(T))
    return plant, T, rng, taus


# ---------------------------------------------------------------------------------------------
# the four forms reproduce B0, B1 and keep F^T F <= I
# ---------------------------------------------------------------------------------------------


@pytest.mark.properties
@pytest.mark.paper("fan")
@given(case=_case(max_states=4, stability="stable", eigenvalues="real"))
def test_paper_form_reconstructs_and_bounds_F(case) -> None:  # type: ignore[no-untyped-def]
    """Fan et al., decomposition after eq. (9) (Zhang & Qiu 2007): B0 = B0bar + DFE, B1 = B1bar - DFE, F^T F <= I."""
    (A, B, _), T, rng, taus = case
    unc = delay_uncertainty(A, B, T, rng, form="paper")
    _check_reconstruction(unc, taus)
    # the paper's B1bar = S diag(e^{lambda T}/lambda) S^-1 B is B_T - B0bar
    lam = unc.eigenvalues
    assert lam is not None and np.all(lam < 0)
    # default a_i: the best admissible end T - tau_max (all eigenvalues negative here)
    assert unc.a is not None and np.allclose(unc.a, T - rng[1], rtol=0, atol=1e-15)


@pytest.mark.properties
@pytest.mark.paper("fan")
@given(case=_case(max_states=3, stability="unstable", eigenvalues="real"))
def test_paper_form_unstable_or_refuses_zero(case) -> None:  # type: ignore[no-untyped-def]
    """Fan et al., after eq. (9): a_i >= T - tau_min for lambda_i > 0 keeps F^T F <= I; zero eigenvalues are refused."""
    (A, B, _), T, rng, taus = case
    lam = np.linalg.eigvals(A)
    if np.min(np.abs(lam)) < 1e-8:  # the strategy put a zero eigenvalue in (grid value 0)
        with pytest.raises(ValueError, match="divides by the eigenvalue"):
            delay_uncertainty(A, B, T, rng, form="paper")
        return
    unc = delay_uncertainty(A, B, T, rng, form="paper")
    _check_reconstruction(unc, taus)
    assert unc.eigenvalues is not None and unc.a is not None
    pos = unc.eigenvalues > 0
    assert np.any(pos)
    assert np.allclose(unc.a[pos], T - rng[0], rtol=0, atol=1e-15)


@pytest.mark.properties
@pytest.mark.paper("fan")
@given(case=_case(max_states=4, stability="critical", eigenvalues="real"))
def test_paper_form_refuses_zero_eigenvalue(case) -> None:  # type: ignore[no-untyped-def]
    """Fan et al., after eq. (9): the paper's form divides by lambda, so a zero eigenvalue (integrator) is refused."""
    (A, B, _), T, rng, _taus = case
    with pytest.raises(ValueError, match="divides by the eigenvalue"):
        delay_uncertainty(A, B, T, rng, form="paper")


@pytest.mark.properties
@pytest.mark.paper("fan")
@given(case=_case(max_states=4, stability="any", eigenvalues="real"))
def test_centred_form_reconstructs_tightly(case) -> None:  # type: ignore[no-untyped-def]
    """Centred form (reproductions/fan/derivations.md, The delay decomposition): valid with zero eigenvalues, F^T F <= I, and tight (f_i = +1 at tau_min, -1 at tau_max)."""
    (A, B, _), T, rng, taus = case
    unc = delay_uncertainty(A, B, T, rng, form="centred")
    _check_reconstruction(unc, taus)
    lo, hi = rng
    if hi > lo:
        # f_i(tau_min) = 1, f_i(tau_max) = -1 up to a few ulps of the expm1 ratios
        assert np.allclose(np.diag(unc.F(lo)), 1.0, rtol=0, atol=1e-9)
        assert np.allclose(np.diag(unc.F(hi)), -1.0, rtol=0, atol=1e-9)


@pytest.mark.properties
@pytest.mark.paper("fan")
@given(case=_case(min_states=2, max_states=4, stability="any", eigenvalues="any"))
def test_real_jordan_form_reconstructs(case) -> None:  # type: ignore[no-untyped-def]
    """Real Jordan form (reproductions/fan/derivations.md, The delay decomposition): complex pairs via J = [[s, w], [-w, s]], F_j = e^{J(T-tau-a)}, F^T F <= I."""
    (A, B, _), T, rng, taus = case
    unc = delay_uncertainty(A, B, T, rng, form="real_jordan")
    _check_reconstruction(unc, taus)


@pytest.mark.properties
@pytest.mark.paper("fan")
@given(case=_case(min_states=2, max_states=4, stability="any", eigenvalues="complex"))
def test_complex_eigenvalues_refused_by_paper_and_centred(case) -> None:  # type: ignore[no-untyped-def]
    """Fan et al., after eq. (9): the paper's (and the centred) diagonal form needs real eigenvalues; real_jordan handles the pair."""
    (A, B, _), T, rng, taus = case
    for form in ("paper", "centred"):
        with pytest.raises(ValueError, match="complex eigenvalues"):
            delay_uncertainty(A, B, T, rng, form=form)  # type: ignore[arg-type]
    _check_reconstruction(delay_uncertainty(A, B, T, rng, form="real_jordan"), taus)


@pytest.mark.properties
@pytest.mark.paper("fan")
@given(case=_case(min_states=1, max_states=4, stability="any", eigenvalues="repeated"))
def test_generic_form_any_A(case) -> None:  # type: ignore[no-untyped-def]
    """Generic form (reproductions/fan/derivations.md, The delay decomposition): D = delta I, F = [B0(tau) - B0(tau_c)]/delta works for any A, including Jordan chains."""
    (A, B, _), T, rng, taus = case
    unc = delay_uncertainty(A, B, T, rng, form="generic")
    _check_reconstruction(unc, taus)
    # the diagonal forms either refuse this A (Jordan chain) or reconstruct it correctly
    for form in ("centred", "real_jordan"):
        try:
            other = delay_uncertainty(A, B, T, rng, form=form)  # type: ignore[arg-type]
        except ValueError as exc:
            assert any(w in str(exc) for w in ("diagonalisable", "unreliable", "complex"))
        else:
            # a nearly defective A that passed the library's self-check (relative error <=
            # RECONSTRUCTION_TOL at 9 delays) is only as accurate as that check: the error is a
            # smooth function of tau, so 10x the check's tolerance covers the points between
            _check_reconstruction(other, taus, rec_tol=10 * RECONSTRUCTION_TOL)


@pytest.mark.properties
@pytest.mark.paper("fan")
@settings(max_examples=max(5, settings().max_examples // 4))
@given(case=_case(min_states=1, max_states=4, stability="any", eigenvalues="any"))
def test_generic_delta_is_a_guaranteed_bound(case) -> None:  # type: ignore[no-untyped-def]
    """Generic form: delta bounds max_tau ||B0(tau) - B0(tau_c)|| everywhere, not only on its grid (||F|| <= 1 on a 16x finer grid)."""
    (A, B, _), T, rng, _taus = case
    lo, hi = rng
    delta, grid_max = generic_delta_bound(A, B, T, rng, n_grid=17)  # coarse on purpose
    # reference: one independent block exponential per point of an 8x finer grid
    b0c = zoh_integral(A, B, T - 0.5 * (lo + hi))[1]
    fine = np.linspace(lo, hi, 8 * 16 + 1)
    true_max = max(float(np.linalg.norm(zoh_integral(A, B, T - t)[1] - b0c, 2)) for t in fine)
    assert delta >= true_max
    assert delta >= grid_max
    unc = delay_uncertainty(A, B, T, rng, form="generic", n_grid=17)
    assert unc.max_F_norm(fine[::4]) <= 1.0


@st.composite
def _rotating_case(draw: st.DrawFn):  # type: ignore[no-untyped-def]
    T = draw(PERIODS)
    rng = draw(delay_ranges(0.0, T, min_width=0.5 * T))
    plant = draw(rotating_plants(span=rng[1] - rng[0], turns=(2.0, 8.0), max_states=3))
    return plant, T, rng


@pytest.mark.properties
@pytest.mark.paper("fan")
@settings(max_examples=max(5, settings().max_examples // 4))
@given(case=_rotating_case())
def test_generic_delta_bound_under_fast_rotation(case) -> None:  # type: ignore[no-untyped-def]
    """Generic form with a plant turning 2..8 rad over the delay range: delta bounds the true
    variation on a 128-cell grid, ||F(tau)|| <= 1 between the 16 design cells, and delta exceeds
    the grid maximum by at most the documented cell allowance (half a cell times the slope bound)."""
    (A, B, _), T, rng = case
    lo, hi = rng
    n_grid = 17
    delta, grid_max = generic_delta_bound(A, B, T, rng, n_grid=n_grid)
    b0c = zoh_integral(A, B, T - 0.5 * (lo + hi))[1]
    fine = np.linspace(lo, hi, 8 * 16 + 1)
    true_max = max(float(np.linalg.norm(zoh_integral(A, B, T - t)[1] - b0c, 2)) for t in fine)
    assert delta >= true_max >= 0.0
    # the documented construction: per cell (L + R + Delta M_k)/2 <= max(L, R) + Delta M_k / 2,
    # M_k = e^{||A|| Delta} ||e^{A h} B|| <= e^{||A|| Delta} max_h ||e^{A h} B||  (h in [T-hi, T-lo])
    cell = (hi - lo) / (n_grid - 1)
    slope = max(float(np.linalg.norm(zoh_integral(A, B, T - t)[0] @ B, 2)) for t in fine)
    allowance = cell / 2 * np.exp(np.linalg.norm(A, 2) * cell) * slope * (1 + 1e-9) + 1e-9 * (
        1 + np.abs(b0c).max()
    )
    assert delta <= grid_max + allowance, (delta, grid_max, allowance)
    unc = delay_uncertainty(A, B, T, rng, form="generic", n_grid=n_grid)
    assert unc.max_F_norm(fine) <= 1.0
    _check_reconstruction(unc, [lo, hi, 0.5 * (lo + hi), lo + 0.3 * (hi - lo)])


# ---------------------------------------------------------------------------------------------
# deterministic examples
# ---------------------------------------------------------------------------------------------


def test_notes_real_jordan_self_test() -> None:
    """Real Jordan form self-test: A with eigenvalues -0.5 +- 2i and +0.3 reconstructs B0, B1 to round-off (~1e-16)."""
    rng = np.random.default_rng(2024)
    J = np.array([[-0.5, 2.0, 0.0], [-2.0, -0.5, 0.0], [0.0, 0.0, 0.3]])
    M = rng.normal(size=(3, 3))
    A = M @ J @ np.linalg.inv(M)
    B = rng.normal(size=(3, 2))
    T = 1.0
    unc = delay_uncertainty(A, B, T, (0.1, 0.9), form="real_jordan")
    taus = list(np.linspace(0.1, 0.9, 201))
    # cond(M) ~ 10 here, so round-off ~ 1e-15; 1e-13 still refutes any structural error
    assert unc.reconstruction_error(taus) <= 1e-13
    assert unc.max_F_norm(taus) <= 1.0 + F_TOL
    # the complex block's F_j^T F_j = e^{2 sigma (T - tau - a)} I with sigma < 0, a = T - tau_max
    F = unc.F(0.1)
    blk = F[1:, 1:]
    assert np.allclose(blk.T @ blk, np.exp(2 * -0.5 * (0.9 - 0.1)) * np.eye(2), rtol=1e-12)


def test_jordan_block_refused_by_diagonal_forms() -> None:
    """A defective A (double integrator) has no eigenvector basis: paper/centred/real_jordan refuse it, generic works."""
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    for form in ("centred", "real_jordan"):
        with pytest.raises(ValueError, match="diagonalisable"):
            delay_uncertainty(A, B, 0.1, (0.0, 0.1), form=form)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="divides by the eigenvalue|diagonalisable"):
        delay_uncertainty(A, B, 0.1, (0.0, 0.1), form="paper")
    A2 = np.array([[-1.0, 1.0], [0.0, -1.0]])  # stable Jordan block
    with pytest.raises(ValueError, match="diagonalisable"):
        delay_uncertainty(A2, B, 0.1, (0.0, 0.1), form="paper")
    _check_reconstruction(
        delay_uncertainty(A, B, 0.1, (0.0, 0.1), form="generic"), [0.0, 0.03, 0.1]
    )


def _robot_like() -> tuple[np.ndarray, np.ndarray]:
    """A robot-like example plant (the notes' placeholder numbers; an example, not library data)."""
    a, b, bv, bw, lam = 1.6, 16 / 15, 1.667, 4.444, 5.0
    A = np.array([[-a, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -b]])
    B = -lam * np.array([[bv, bv], [0.0, 0.0], [-bw, bw]])
    return A, B


@pytest.mark.paper("fan")
def test_robot_like_plant_paper_form_conservatism() -> None:
    """Fan et al. robot example: the paper's form refuses the zero eigenvalue; its hybrid is ~100x more conservative than centred."""
    A, B = _robot_like()
    T = 0.01
    res = compare_forms(A, B, T, (0.0, T))
    assert not res["paper"].ok and "divides by the eigenvalue" in (res["paper"].error or "")
    for form in ("centred", "real_jordan", "generic"):
        assert res[form].ok
    # the paper's entries with the zero eigenvalue handled by the centred rule
    hyb = delay_uncertainty(A, B, T, (0.0, T), form="paper", zero_eigenvalues="centred")
    _check_reconstruction(hyb, [0.0, 0.004, T])
    env_h = float(np.linalg.norm(hyb.D, 2) * np.linalg.norm(hyb.E, 2))
    taus = np.linspace(0.0, T, 201)
    b0s = [_exact(A, B, T, t)[0] for t in taus]
    dist_h = min(float(np.linalg.norm(hyb.B0bar - b, 2)) for b in b0s)
    cen = res["centred"]
    # the paper's envelope ~ 1/|lambda| ||E|| does not shrink with the delay range: more than
    # 100x the centred one, and its nominal B0bar lies more than 100x ||B0|| away from every B0
    assert env_h > 100 * cen.envelope
    assert dist_h > 100 * cen.B0_size
    # the centred envelope is within a factor 3 of the real variation (it is tight per channel)
    assert cen.variation <= cen.envelope <= 3 * cen.variation
    assert cen.center_distance < cen.variation
    # generic: envelope == guaranteed delta, within 1e-3 of the grid variation here
    assert (
        res["generic"].variation <= res["generic"].envelope <= (1 + 1e-3) * res["generic"].variation
    )


def test_paper_form_user_constants() -> None:
    """Fan et al.: 'constants a_i should ensure e^{lambda(T - tau - a_i)} <= 1' -- admissible a_i accepted, others refused."""
    A = np.diag([-2.0, 1.0])
    B = np.array([[1.0], [1.0]])
    T, rng = 0.5, (0.1, 0.3)
    # eigenvalues sorted ascending: (-2, 1); need a_0 <= T - tau_max = 0.2, a_1 >= T - tau_min = 0.4
    ok = delay_uncertainty(A, B, T, rng, form="paper", a=[0.0, 0.5])
    _check_reconstruction(ok, [0.1, 0.2, 0.3])
    best = delay_uncertainty(A, B, T, rng, form="paper")
    assert np.allclose(best.a, [0.2, 0.4])  # type: ignore[arg-type]
    # the best admissible a_i give the smallest |D| entries
    assert np.all(
        np.abs(np.diag(np.linalg.inv(best.S) @ best.D))
        <= np.abs(np.diag(np.linalg.inv(ok.S) @ ok.D))
    )  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"a\[0\].*need a_i <= T - tau_max"):
        delay_uncertainty(A, B, T, rng, form="paper", a=[0.25, 0.5])
    with pytest.raises(ValueError, match=r"a\[1\].*need a_i >= T - tau_min"):
        delay_uncertainty(A, B, T, rng, form="paper", a=[0.0, 0.0])
    with pytest.raises(
        ValueError,
        match=r"^a must be a scalar or have length 2 \(one per eigenvalue\), got shape \(3,\)$",
    ):
        delay_uncertainty(A, B, T, rng, form="paper", a=[0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="has no constants"):
        delay_uncertainty(A, B, T, rng, form="centred", a=0.0)


def test_balanced_keeps_the_decomposition() -> None:
    """Rescaling D -> D Sigma, E -> Sigma^-1 E (Sigma commutes with the diagonal F) reproduces the same B0, B1."""
    A, B = _robot_like()
    unc = delay_uncertainty(A, B, 0.01, (0.0, 0.01), form="centred")
    bal = unc.balanced()
    for t in (0.0, 0.005, 0.01):
        assert np.allclose(bal.B0(t), unc.B0(t), rtol=1e-13, atol=1e-16)
    col = np.linalg.norm(bal.D, axis=0)
    row = np.linalg.norm(bal.E, axis=1)
    assert np.allclose(col, row, rtol=1e-12)


def test_degenerate_range_is_a_constant_delay() -> None:
    """tau_min = tau_max: no uncertainty (F = 0 in the centred and generic forms), exact reconstruction."""
    A, B = _robot_like()
    for form in ("centred", "generic"):
        unc = delay_uncertainty(A, B, 0.01, (0.004, 0.004), form=form)  # type: ignore[arg-type]
        assert np.all(unc.F(0.004) == 0.0)
        _check_reconstruction(unc, [0.004])


# ---------------------------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------------------------


def test_bad_input() -> None:
    A, B = np.diag([-1.0, -2.0]), np.ones((2, 1))
    with pytest.raises(ValueError, match="tau_range"):
        delay_uncertainty(A, B, 0.1, (0.0, 0.2))
    with pytest.raises(ValueError, match="tau_range"):
        delay_uncertainty(A, B, 0.1, (0.05, 0.01))
    with pytest.raises(ValueError, match="tau_range"):
        delay_uncertainty(A, B, 0.1, (-0.01, 0.05))
    with pytest.raises(ValueError, match="tau_range must be a pair"):
        delay_uncertainty(A, B, 0.1, (0.0, 0.05, 0.1))
    with pytest.raises(ValueError, match="form must be one of"):
        delay_uncertainty(A, B, 0.1, (0.0, 0.05), form="magic")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="B must have 2 rows"):
        delay_uncertainty(A, np.ones((3, 1)), 0.1, (0.0, 0.05))
    with pytest.raises(ValueError, match="A contains NaN"):
        delay_uncertainty([[np.nan]], [[1.0]], 0.1, (0.0, 0.05))
    with pytest.raises(ValueError, match="T must be > 0"):
        delay_uncertainty(A, B, 0.0, (0.0, 0.0))
    unc = delay_uncertainty(A, B, 0.1, (0.02, 0.05))
    with pytest.raises(ValueError, match="outside the decomposition's range"):
        unc.F(0.06)
    with pytest.raises(ValueError, match="outside the decomposition's range"):
        unc.B0(0.0)
    with pytest.raises(ValueError, match="n_grid must be >= 2"):
        generic_delta_bound(A, B, 0.1, (0.0, 0.05), n_grid=1)
    with pytest.raises(ValueError, match="zero_eigenvalues must be"):
        delay_uncertainty(A, B, 0.1, (0.0, 0.05), form="paper", zero_eigenvalues="ignore")  # type: ignore[arg-type]


@pytest.mark.parametrize("B", [[[0.0], [1.0]], [[1.0, 0.0], [0.5, 1.0]]])
def test_compare_forms_numbers_are_the_definitions(B: list[list[float]]) -> None:
    """compare_forms: variation, B0 size, envelope (plain and balanced: spectral norms, which a
    2-input B tells from Frobenius norms), centre distance and envelope ratio equal their
    definitions evaluated here on the same grid; a form that does not apply says why and has
    NaN for the numbers that need a decomposition."""
    A = np.array([[0.0, 1.0], [0.0, -2.0]])  # a zero eigenvalue: the paper form refuses it
    B = np.array(B)
    T, rng, n = 0.1, (0.02, 0.08), 31
    res = compare_forms(A, B, T, rng, n_grid=n)
    taus = np.linspace(*rng, n)
    B0s = [zoh_integral(A, B, T - t)[1] for t in taus]
    b0c = zoh_integral(A, B, T - 0.05)[1]
    variation = max(float(np.linalg.norm(b - b0c, 2)) for b in B0s)
    size = max(float(np.linalg.norm(b, 2)) for b in B0s)
    p = res["paper"]
    assert not p.ok and p.form == "paper" and "divides by the eigenvalue" in (p.error or "")
    assert np.isnan(p.envelope) and np.isnan(p.envelope_balanced) and np.isnan(p.center_distance)
    assert p.variation == pytest.approx(variation, rel=1e-12, abs=0.0)
    assert p.B0_size == pytest.approx(size, rel=1e-12, abs=0.0)
    for form in ("centred", "generic"):
        r = res[form]
        unc = delay_uncertainty(A, B, T, rng, form=form)  # type: ignore[arg-type]
        bal = unc.balanced()
        assert r.ok and r.error is None and r.form == form
        assert r.variation == pytest.approx(variation, rel=1e-12, abs=0.0)
        assert r.B0_size == pytest.approx(size, rel=1e-12, abs=0.0)
        assert r.envelope == pytest.approx(
            np.linalg.norm(unc.D, 2) * np.linalg.norm(unc.E, 2), rel=1e-12, abs=0.0
        )
        assert r.envelope_balanced == pytest.approx(
            np.linalg.norm(bal.D, 2) * np.linalg.norm(bal.E, 2), rel=1e-12, abs=0.0
        )
        dist = min(float(np.linalg.norm(unc.B0bar - b, 2)) for b in B0s)
        assert r.center_distance == pytest.approx(dist, rel=1e-9, abs=1e-15)
        assert r.envelope >= r.variation * (1 - 1e-9)  # an envelope covers the variation
        assert r.envelope_ratio == pytest.approx(r.envelope / variation, rel=1e-12, abs=0.0)
    assert set(compare_forms(A, B, T, rng, forms=("generic",), n_grid=5)) == {"generic"}
    # a constant delay: no variation, so the ratio is undefined (NaN, not a division by zero)
    const = compare_forms(A, B, T, (0.05, 0.05), forms=("centred",), n_grid=3)["centred"]
    assert const.variation == 0.0 and np.isnan(const.envelope_ratio)


@pytest.mark.parametrize("form", ["centred", "real_jordan", "generic", "paper"])
def test_balanced_keeps_every_field_and_equalises_the_norms(form: str) -> None:
    """balanced(): per block of F, D's columns and E's rows get equal Frobenius norms (D Sigma,
    Sigma^-1 E); the decomposition (B0, B1, F at every delay) and every other field unchanged;
    the generic form (one full block) is returned as is."""
    A = np.array([[-1.0, 0.3], [0.0, -2.0]])
    B = np.array([[0.0], [1.0]])
    T, rng = 0.1, (0.01, 0.09)
    unc = delay_uncertainty(A, B, T, rng, form=form)  # type: ignore[arg-type]
    bal = unc.balanced()
    if form == "generic":
        assert bal is unc
        return
    i = 0
    for size in unc._block_sizes:  # type: ignore[union-attr]
        dn = np.linalg.norm(bal.D[:, i : i + size])
        en = np.linalg.norm(bal.E[i : i + size, :])
        if (
            np.linalg.norm(unc.D[:, i : i + size]) > 0
            and np.linalg.norm(unc.E[i : i + size, :]) > 0
        ):
            assert dn == pytest.approx(en, rel=1e-12, abs=0.0)
        i += size
    np.testing.assert_allclose(bal.D @ bal.E, unc.D @ unc.E, rtol=1e-12, atol=1e-15)
    for name in (
        "A",
        "B",
        "T",
        "form",
        "B0bar",
        "B1bar",
        "eigenvalues",
        "S",
        "a",
        "_block_sizes",
        "tau_range",
    ):
        a, b = getattr(unc, name), getattr(bal, name)
        if a is None:
            assert b is None, name
            continue
        assert (a == b) if isinstance(a, str | float | tuple | list) else np.array_equal(a, b), name
    for tau in (0.01, 0.03, 0.05, 0.09):
        np.testing.assert_allclose(bal.B0(tau), unc.B0(tau), rtol=0, atol=1e-14)
        np.testing.assert_allclose(bal.B1(tau), unc.B1(tau), rtol=0, atol=1e-14)
        np.testing.assert_allclose(bal.F(tau), unc.F(tau), rtol=0, atol=1e-14)
    const = delay_uncertainty(A, B, T, (0.05, 0.05), form="centred")
    cb = const.balanced()  # a block with D = 0 or E = 0 keeps scale 1
    np.testing.assert_array_equal(cb.D, const.D)
    np.testing.assert_array_equal(cb.E, const.E)


def test_generic_delta_bound_names_bad_input_and_accepts_two_points() -> None:
    A, B = -np.eye(2), np.ones((2, 1))
    with pytest.raises(ValueError, match="^A must"):
        generic_delta_bound(np.ones((2, 3)), B, 0.1, (0.0, 0.05))
    with pytest.raises(ValueError, match="^B must have 2 rows"):
        generic_delta_bound(A, np.ones((3, 1)), 0.1, (0.0, 0.05))
    with pytest.raises(ValueError, match="^T must be"):
        generic_delta_bound(A, B, 0.0, (0.0, 0.05))
    with pytest.raises(ValueError, match="n_grid must be >= 2, got 1"):
        generic_delta_bound(A, B, 0.1, (0.0, 0.05), n_grid=1)
    delta2, grid2 = generic_delta_bound(A, B, 0.1, (0.0, 0.05), n_grid=2)  # the two ends only
    delta, _ = generic_delta_bound(A, B, 0.1, (0.0, 0.05))
    assert delta2 >= delta > 0 and delta2 >= grid2


# ---------------------------------------------------------------------------------------------
# fields of the decomposition, thresholds and messages (mutation-testing round 2)
# ---------------------------------------------------------------------------------------------

EPS = float(np.finfo(float).eps)


def _nonnormal(spectrum: list[float], seed: int) -> np.ndarray:
    """``A = M diag(spectrum) M^-1`` with a seeded Gaussian ``M`` (a non-normal A)."""
    M = np.random.default_rng(seed).normal(size=(len(spectrum), len(spectrum)))
    return M @ np.diag(spectrum) @ np.linalg.inv(M)


@pytest.mark.parametrize("form", ["paper", "centred"])
def test_diagonal_forms_report_their_eigenbasis(form: str) -> None:
    """paper/centred: ``eigenvalues`` ascending, ``S`` a unit-column eigenvector basis
    (``A S = S diag(lambda)``), block sizes one per eigenvalue; generic has none of them."""
    A = _nonnormal([-0.5, -3.0, -1.0], seed=1)
    B = np.array([[1.0, 0.0], [0.5, 1.0], [0.0, 2.0]])
    unc = delay_uncertainty(A, B, 0.5, (0.1, 0.3), form=form)  # type: ignore[arg-type]
    lam, S = unc.eigenvalues, unc.S
    assert lam is not None and S is not None
    # eigenvalues of a cond(M) ~ 10 matrix: round-off ~1e-14
    np.testing.assert_allclose(lam, [-3.0, -1.0, -0.5], rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(S, axis=0), 1.0, rtol=0, atol=1e-14)
    np.testing.assert_allclose(A @ S, S @ np.diag(lam), rtol=0, atol=1e-12)
    np.testing.assert_allclose(unc.E, np.linalg.solve(S, B), rtol=0, atol=1e-12)
    assert unc._block_sizes == (1, 1, 1)
    gen = delay_uncertainty(A, B, 0.5, (0.1, 0.3), form="generic")
    assert gen.eigenvalues is None and gen.S is None and gen.a is None
    assert gen._block_sizes is None
    # generic: D = delta I_n (n x n), E = I_m (m x m), delta the guaranteed bound
    delta, _ = generic_delta_bound(A, B, 0.5, (0.1, 0.3))
    np.testing.assert_array_equal(gen.D, delta * np.eye(3))
    np.testing.assert_array_equal(gen.E, np.eye(2))


@pytest.mark.parametrize(
    ("spectrum", "seed"),
    [
        ([-1.0, -1.0, -1.0, -2.0], 3),
        ([-1.0, -1.0, -2.0], 27),
        # ||A|| ~ 2.6e5: the round-off singular values (~1e-10) are small relative to ||A||
        # (the test scales the tolerance by ||A||), not in absolute terms
        ([-1e5, -1e5, -2e5], 8),
    ],
)
def test_repeated_eigenvalue_split_by_round_off_is_one_real_cluster(
    spectrum: list[float], seed: int
) -> None:
    """A diagonalisable non-normal A with eigenvalue -1 of multiplicity 3 (or 2, or -1e5 twice):
    LAPACK returns -1 +- ~1e-16 i for two of them (seeds 3, 27 and 8; the real parts of that pair's
    eigenvectors are parallel); the centred and real_jordan forms treat the copies as one real cluster
    (equal eigenvalues, an eigenvector basis, no complex pair) and reconstruct B0, B1."""
    A = _nonnormal(spectrum, seed=seed)
    assert np.any(np.linalg.eigvals(A).imag != 0)  # the round-off split this test is about
    n = len(spectrum)
    B = np.array([[1.0], [0.0], [2.0], [-1.0]])[:n]
    c = abs(spectrum[0])  # time scale 1/|lambda|: T |lambda| = 0.5 in every case
    T, rng = 0.5 / c, (0.1 / c, 0.3 / c)
    for form in ("centred", "real_jordan"):
        unc = delay_uncertainty(A, B, T, rng, form=form)  # type: ignore[arg-type]
        lam = np.asarray(unc.eigenvalues)
        assert lam.shape == (n,) and np.all(lam.imag == 0)
        # the cluster's value is one Rayleigh quotient, shared exactly by its members
        assert np.all(lam[1:] == lam[1])
        # eigenvalue round-off ~ cond(M) eps ||A||
        np.testing.assert_allclose(lam.real, sorted(spectrum), rtol=0, atol=1e-12 * c)
        S = unc.S
        assert S is not None
        np.testing.assert_allclose(A @ S, S @ np.diag(lam.real), rtol=0, atol=1e-12 * c)
        assert unc.a is None  # real_jordan without complex pairs has no constants a_j
        _check_reconstruction(unc, [0.1 / c, 0.17 / c, 0.3 / c])


def _two_pair_plant() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eigenvalues 0 (real), -0.5 +- 2i and 0.4 +- 1i, built as ``M J M^-1`` (J the real
    Jordan form in the library's order: real first, pairs sorted by (sigma, omega))."""
    J = np.zeros((5, 5))
    J[1:3, 1:3] = [[-0.5, 2.0], [-2.0, -0.5]]
    J[3:5, 3:5] = [[0.4, 1.0], [-1.0, 0.4]]
    M = np.random.default_rng(7).normal(size=(5, 5))
    A = M @ J @ np.linalg.inv(M)
    B = np.random.default_rng(8).normal(size=(5, 2))
    return A, B, J


def test_real_jordan_two_complex_pairs() -> None:
    """real_jordan with two complex pairs after a real eigenvalue: eigenvalue order, the real
    similarity ``S^-1 A S = J``, the default a_j (T - tau_max for sigma < 0, T - tau_min for
    sigma > 0), each 2x2 block ``F_j = e^{J_j (T - tau - a_j)}`` (scipy's expm as reference)
    and the reconstruction."""
    from scipy.linalg import expm

    A, B, J = _two_pair_plant()
    T, (lo, hi) = 0.5, (0.1, 0.4)
    unc = delay_uncertainty(A, B, T, (lo, hi), form="real_jordan")
    expected = np.array([0.0, -0.5 + 2j, -0.5 - 2j, 0.4 + 1j, 0.4 - 1j])
    lam = np.asarray(unc.eigenvalues)
    assert lam.shape == (5,)
    np.testing.assert_allclose(lam, expected, rtol=0, atol=1e-12)
    assert unc.a is not None
    np.testing.assert_allclose(unc.a, [T - hi, T - lo], rtol=0, atol=1e-15)
    assert unc._block_sizes == (1, 2, 2)
    S = unc.S
    assert S is not None
    np.testing.assert_allclose(np.linalg.solve(S, A @ S), J, rtol=0, atol=1e-10)
    for tau in (lo, 0.25, hi):
        F = unc.F(tau)
        assert F.shape == (5, 5)
        for k, j in ((1, 0), (3, 1)):
            Jj = J[k : k + 2, k : k + 2]
            np.testing.assert_allclose(
                F[k : k + 2, k : k + 2], expm(Jj * (T - tau - unc.a[j])), rtol=0, atol=1e-14
            )
        off = F.copy()
        off[1:3, 1:3] = off[3:5, 3:5] = 0.0
        off[0, 0] = 0.0
        assert np.all(off == 0.0)  # block diagonal
        assert F[0, 0] == pytest.approx(1.0 - 2.0 * (tau - lo) / (hi - lo), abs=1e-12)
    _check_reconstruction(unc, [lo, 0.13, 0.25, hi])
    _check_balanced(unc)


def test_real_jordan_user_constants() -> None:
    """real_jordan with the caller's a_j: admissible ones reconstruct, a_j on the wrong side of
    T - tau_max / T - tau_min is refused naming the complex pair, and a for a real-only A is refused."""
    A, B, _ = _two_pair_plant()
    T, (lo, hi) = 0.5, (0.1, 0.4)
    ok = delay_uncertainty(A, B, T, (lo, hi), form="real_jordan", a=[0.0, 0.45])
    assert ok.a is not None and np.array_equal(ok.a, [0.0, 0.45])
    _check_reconstruction(ok, [lo, 0.2, hi])
    # integer constants are stored as floats (the field is a float array)
    ints = delay_uncertainty(A, B, T, (lo, hi), form="real_jordan", a=[0, 1])
    assert ints.a is not None and ints.a.dtype == np.float64 and np.array_equal(ints.a, [0.0, 1.0])
    with pytest.raises(
        ValueError,
        match=r"^a\[0\] = 0.2 breaks F\^T F <= I for the complex pair with real part -0.5 < 0: "
        r"need a_i <= T - tau_max = 0.09999999999999998$",
    ):
        delay_uncertainty(A, B, T, (lo, hi), form="real_jordan", a=[0.2, 0.45])
    with pytest.raises(
        ValueError,
        match=r"^a\[1\] = 0.3 breaks F\^T F <= I for the complex pair with real part 0.4 > 0: "
        r"need a_i >= T - tau_min = 0.4$",
    ):
        delay_uncertainty(A, B, T, (lo, hi), form="real_jordan", a=[0.0, 0.3])
    with pytest.raises(
        ValueError,
        match=r"^a must be a scalar or have length 2 \(one per complex pair\), got shape \(1,\)$",
    ):
        delay_uncertainty(A, B, T, (lo, hi), form="real_jordan", a=[0.0])
    with pytest.raises(
        ValueError,
        match=r"^a was given but A has no complex eigenvalue pairs \(real ones use the centred rule\)$",
    ):
        delay_uncertainty(np.diag([-1.0, -2.0]), np.ones((2, 1)), T, (lo, hi), "real_jordan", a=0.0)
    real = delay_uncertainty(np.diag([-1.0, -2.0]), np.ones((2, 1)), T, (lo, hi), "real_jordan")
    assert real.a is None
    assert np.asarray(real.eigenvalues).shape == (2,)


def test_paper_form_constants_scalar_nan_and_slack() -> None:
    """paper form: a scalar a is used for every eigenvalue; NaN is refused by name; the
    admissibility test has a slack of 1e-12 T (accepted inside, refused just past it)."""
    A = np.diag([-2.0, 1.0])
    B = np.array([[1.0], [1.0]])
    T, (lo, hi) = 0.5, (0.1, 0.3)
    slack = 1e-12 * T
    neg = delay_uncertainty(np.diag([-2.0, -1.0]), B, T, (lo, hi), form="paper", a=0.15)
    assert neg.a is not None and np.array_equal(neg.a, [0.15, 0.15])
    _check_reconstruction(neg, [lo, 0.2, hi])
    with pytest.raises(ValueError, match="^a contains NaN or inf$"):
        delay_uncertainty(A, B, T, (lo, hi), form="paper", a=[np.nan, 0.4])
    inside = delay_uncertainty(
        A, B, T, (lo, hi), form="paper", a=[T - hi + 0.5 * slack, T - lo - 0.5 * slack]
    )
    assert inside.max_F_norm([lo, hi]) <= 1.0 + 1e-12
    with pytest.raises(
        ValueError,
        match=r"^a\[0\] = \S+ breaks F\^T F <= I for the eigenvalue with real part -2 < 0: "
        r"need a_i <= T - tau_max = 0.2$",
    ):
        delay_uncertainty(A, B, T, (lo, hi), form="paper", a=[T - hi + 2 * slack, T - lo])
    with pytest.raises(
        ValueError,
        match=r"^a\[1\] = \S+ breaks F\^T F <= I for the eigenvalue with real part 1 > 0: "
        r"need a_i >= T - tau_min = 0.4$",
    ):
        delay_uncertainty(A, B, T, (lo, hi), form="paper", a=[T - hi, T - lo - 2 * slack])


def test_paper_form_zero_threshold_and_unreliable_message() -> None:
    """paper form: |lambda| <= 64 eps max(1, ||A||) counts as zero (refused, or centred in the
    hybrid); just above it the -1/lambda cancellation is caught by the self-check, whose
    message names the form, the error, the tolerance and cond(S)."""
    B = np.ones((2, 1))
    T, rng = 0.5, (0.1, 0.3)
    below = np.diag([-1.0, 63 * EPS])  # ||A||_2 = 1
    above = np.diag([-1.0, 65 * EPS])
    with pytest.raises(ValueError, match=r"eigenvalue\(s\) \[.*\] ~ 0; use form='centred'"):
        delay_uncertainty(below, B, T, rng, form="paper")
    hyb = delay_uncertainty(below, B, T, rng, form="paper", zero_eigenvalues="centred")
    _check_reconstruction(hyb, [0.1, 0.2, 0.3])
    # the threshold scales with ||A||: with ||A||_2 = 4 it is 256 eps, so 65 eps is zero again
    hyb4 = delay_uncertainty(
        np.diag([-4.0, 65 * EPS]), B, T, rng, "paper", zero_eigenvalues="centred"
    )
    _check_reconstruction(hyb4, [0.1, 0.3])
    # ... measured with the spectral norm (Frobenius would be 8 here, a threshold of 512 eps)
    with pytest.raises(ValueError, match="numerically unreliable"):
        delay_uncertainty(np.diag([-4.0] * 4 + [300 * EPS]), np.ones((5, 1)), T, rng, "paper")
    # ... and never below 64 eps: with ||A||_2 = 0.5, 63 eps is still zero
    with pytest.raises(ValueError, match="divides by the eigenvalue"):
        delay_uncertainty(np.diag([-0.5, 63 * EPS]), B, T, rng, form="paper")
    for ze in ("raise", "centred"):
        with pytest.raises(
            ValueError,
            match=r"^form='paper' is numerically unreliable for this A: relative reconstruction "
            r"error \S+ > 1e-09 \(cond\(S\) = 1\.00e\+00\); use form='generic' "
            r"\(or 'centred' for a nearly zero eigenvalue\)$",
        ):
            delay_uncertainty(above, B, T, rng, form="paper", zero_eigenvalues=ze)  # type: ignore[arg-type]


def test_paper_hybrid_zero_entries_are_centred() -> None:
    """paper form with zero_eigenvalues='centred': the zero eigenvalue's entry follows the
    centred rule exactly -- f = +1 at tau_min, -1 at tau_max, 0 at the midpoint, its D column
    S e_i (tau_max - tau_min)/2 -- its a_i is unused (NaN); a constant delay gives f = 0."""
    A = np.array([[0.0, 1.0], [0.0, -2.0]])  # eigenvalues (-2, 0) ascending
    B = np.array([[0.0], [1.0]])
    T, (lo, hi) = 0.1, (0.02, 0.08)
    unc = delay_uncertainty(A, B, T, (lo, hi), form="paper", zero_eigenvalues="centred")
    assert unc.eigenvalues is not None and unc.S is not None and unc.a is not None
    np.testing.assert_allclose(unc.eigenvalues, [-2.0, 0.0], rtol=0, atol=1e-15)
    assert unc.F(lo)[1, 1] == pytest.approx(1.0, abs=1e-12)
    assert unc.F(hi)[1, 1] == pytest.approx(-1.0, abs=1e-12)
    assert unc.F(0.05)[1, 1] == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(unc.D[:, 1], unc.S[:, 1] * 0.03, rtol=1e-12, atol=1e-16)
    assert np.isnan(unc.a[1]) and unc.a[0] == pytest.approx(T - hi, abs=1e-15)
    # the nonzero entry keeps the paper's F = e^{lambda (T - tau - a)} with a = T - tau_max
    assert unc.F(lo)[0, 0] == pytest.approx(np.exp(-2.0 * (hi - lo)), rel=1e-12, abs=0.0)
    _check_reconstruction(unc, [lo, 0.05, hi])
    const = delay_uncertainty(A, B, T, (0.05, 0.05), form="paper", zero_eigenvalues="centred")
    assert const.F(0.05)[1, 1] == 0.0
    _check_reconstruction(const, [0.05])


def _check_balanced(unc: DelayUncertainty) -> None:
    """balanced(): per block of F equal Frobenius norms of D's columns and E's rows (blocks with
    a zero side keep scale 1), the same D E product, B0, B1, F, and every other field."""
    bal = unc.balanced()
    i = 0
    assert unc._block_sizes is not None
    for size in unc._block_sizes:
        d0 = np.linalg.norm(unc.D[:, i : i + size])
        e0 = np.linalg.norm(unc.E[i : i + size, :])
        dn = np.linalg.norm(bal.D[:, i : i + size])
        en = np.linalg.norm(bal.E[i : i + size, :])
        if d0 > 0 and e0 > 0:
            assert dn == pytest.approx(en, rel=1e-12, abs=0.0)
            # the scale is a positive scalar per block: D's block is a positive multiple
            s = np.sqrt(e0 / d0)
            np.testing.assert_allclose(
                bal.D[:, i : i + size], s * unc.D[:, i : i + size], rtol=1e-14
            )
        else:
            np.testing.assert_array_equal(bal.D[:, i : i + size], unc.D[:, i : i + size])
            np.testing.assert_array_equal(bal.E[i : i + size, :], unc.E[i : i + size, :])
        i += size
    np.testing.assert_allclose(bal.D @ bal.E, unc.D @ unc.E, rtol=1e-12, atol=1e-15)
    for name in ("A", "B", "B0bar", "B1bar", "eigenvalues", "S", "a"):
        a, b = getattr(unc, name), getattr(bal, name)
        assert (b is None) if a is None else np.array_equal(a, b, equal_nan=True), name
    assert (bal.form, bal.T, bal.tau_range, bal._block_sizes) == (
        unc.form,
        unc.T,
        unc.tau_range,
        unc._block_sizes,
    )
    lo, hi = unc.tau_range
    for tau in np.linspace(lo, hi, 5):
        np.testing.assert_allclose(bal.F(tau), unc.F(tau), rtol=0, atol=1e-14)
        scale = max(1.0, float(np.linalg.norm(unc.B0bar + unc.B1bar, 2)))
        np.testing.assert_allclose(bal.B0(tau), unc.B0(tau), rtol=0, atol=1e-13 * scale)
        np.testing.assert_allclose(bal.B1(tau), unc.B1(tau), rtol=0, atol=1e-13 * scale)


def test_balanced_block_with_zero_input_direction() -> None:
    """A mode the input does not excite (a zero row of E) keeps scale 1 in balanced() (no
    division by zero); the other block is balanced."""
    A = np.array([[-1.0, 0.0], [0.0, -3.0]])
    B = np.array([[0.0], [2.0]])  # only the -3 mode is driven: E = [[2], [0]] in ascending order
    unc = delay_uncertainty(A, B, 0.5, (0.1, 0.3), form="centred")
    assert np.linalg.norm(unc.E[1]) == 0.0 and np.linalg.norm(unc.D[:, 1]) > 0
    _check_balanced(unc)
    bal = unc.balanced()
    assert np.all(np.isfinite(bal.D)) and np.all(np.isfinite(bal.E))


def test_reconstruction_error_is_the_relative_2_norm_error() -> None:
    """reconstruction_error: ``max(||B0rec - B0||_2, ||B1rec - B1||_2) / scale`` with
    ``scale = max(||B0bar + B1bar||_2, max_tau ||B0(tau)||_2)`` -- checked with known rank-2
    perturbations of B0bar / B1bar (2-norm != Frobenius) on two plants: one where B_T
    dominates the scale, and a rotation with omega T = 2 pi where B_T ~ 0 and max ||B0|| sets it."""
    from dataclasses import replace

    P = np.array([[3e-3, 0.0], [0.0, 1e-3]])  # ||P||_2 = 3e-3, ||P||_F = 3.16e-3
    w = 2 * np.pi / 0.5
    cases = [
        (np.diag([-1.0, -2.0]), np.eye(2)),  # ||B_T|| > ||B0(tau)|| for every tau
        (np.array([[0.0, w], [-w, 0.0]]), np.eye(2)),  # a full turn: B_T = 0
    ]
    taus = [0.1, 0.2, 0.3]
    for A, B in cases:
        unc = delay_uncertainty(A, B, 0.5, (0.1, 0.3), form="generic")
        BT = zoh_integral(A, B, 0.5)[1]
        b0max = max(float(np.linalg.norm(zoh_integral(A, B, 0.5 - t)[1], 2)) for t in taus)
        for field_name, other in (("B0bar", 0.5 * P), ("B1bar", 0.5 * P)):
            # perturb one part by P (and the other by P/2 on the other side of the check)
            bad = replace(unc, **{field_name: getattr(unc, field_name) + P})
            other_name = "B1bar" if field_name == "B0bar" else "B0bar"
            bad = replace(bad, **{other_name: getattr(bad, other_name) + other})
            scale = max(float(np.linalg.norm(BT + 1.5 * P, 2)), b0max)
            # exact decomposition error (~1e-16) plus the planted one, relative 1e-9
            assert bad.reconstruction_error(taus) == pytest.approx(3e-3 / scale, rel=1e-9, abs=0.0)
        assert unc.reconstruction_error(taus) <= 1e-13


def test_max_F_norm_is_the_spectral_norm_maximum() -> None:
    """max_F_norm is the max of ||F(tau)||_2: the centred F(tau_min) = I (3x3) has norm exactly
    1 (Frobenius would be sqrt 3), the midpoint less; the order of the delays does not matter."""
    A = _nonnormal([-0.5, -3.0, -1.0], seed=1)
    unc = delay_uncertainty(A, np.ones((3, 1)), 0.5, (0.1, 0.3), form="centred")
    assert unc.max_F_norm([0.2, 0.1]) == pytest.approx(1.0, abs=1e-12)
    assert unc.max_F_norm([0.2]) < 0.9


def test_delay_slack_and_exact_clamp() -> None:
    """F(tau) accepts delays up to 1e-12 T outside the range and refuses beyond it, naming tau and
    the range; exact() clamps such a delay into [0, T] (B0(T) and B1(0) are exactly zero)."""
    A, B = np.diag([-1.0, -2.0]), np.ones((2, 1))
    T = 0.1
    slack = 1e-12 * T
    unc = delay_uncertainty(A, B, T, (0.02, 0.05))
    unc.F(0.05 + 0.5 * slack)
    unc.F(0.02 - 0.5 * slack)
    for tau in (0.05 + 2 * slack, 0.02 - 2 * slack):
        with pytest.raises(
            ValueError, match=r"tau = \S+ lies outside the decomposition's range \[0.02, 0.05\]"
        ):
            unc.F(tau)
    with pytest.raises(ValueError, match="tau must be finite"):
        unc.F(float("nan"))
    full = delay_uncertainty(A, B, T, (0.0, T))
    b0, b1 = full.exact(T + 0.5 * slack)
    assert np.all(b0 == 0.0)
    np.testing.assert_allclose(b1, zoh_integral(A, B, T)[1], rtol=1e-14)
    b0, b1 = full.exact(-0.5 * slack)
    assert np.all(b1 == 0.0)
    np.testing.assert_allclose(b0, zoh_integral(A, B, T)[1], rtol=1e-14)


def test_range_names_its_bad_end() -> None:
    """tau_range: a NaN end is refused naming tau_min / tau_max; the range message explains it
    must be a fractional delay range in [0, T]."""
    A, B = np.diag([-1.0, -2.0]), np.ones((2, 1))
    with pytest.raises(ValueError, match="tau_min must be finite"):
        delay_uncertainty(A, B, 0.1, (float("nan"), 0.05))
    with pytest.raises(ValueError, match="tau_max must be finite"):
        delay_uncertainty(A, B, 0.1, (0.0, float("nan")))
    with pytest.raises(
        ValueError,
        match=r"must satisfy 0 <= tau_min <= tau_max <= T = 0.1 \(a fractional delay range; "
        r"for a long delay pass tau' = tau - \(m-1\)T\)",
    ):
        delay_uncertainty(A, B, 0.1, (0.0, 0.2))
    with pytest.raises(
        ValueError, match=r"tau_range must be a pair \(tau_min, tau_max\), got \(0.1,\)"
    ):
        delay_uncertainty(A, B, 0.1, (0.1,))
    # both ends of [0, T] and a zero-width range are admissible
    _check_reconstruction(delay_uncertainty(A, B, 0.1, (0.0, 0.1)), [0.0, 0.1])
    with pytest.raises(ValueError, match="has no constants a_i; pass a=None"):
        delay_uncertainty(A, B, 0.1, (0.0, 0.05), form="generic", a=[0.0, 0.0])


# --------------------------------------------------------------------------- generic_delta_bound


def _documented_grid_bound(
    A: np.ndarray, B: np.ndarray, T: float, lo: float, hi: float, n_grid: int
) -> tuple[float, float]:
    """The documented construction of generic_delta_bound, evaluated independently (one
    zoh_integral per grid point, no recurrence): cells [h_j, h_{j+1}] of h = T - tau,
    ``M_j = e^{||A|| Delta} ||e^{A h_j} B||``, ``delta = max_j (L_j + R_j + Delta M_j)/2``
    ``+ 2 ulp(T) max M + 1e-12 max ||B0||``; and the grid maximum of ``||B0 - B0(tau_c)||``."""
    width = (hi - lo) / (n_grid - 1)
    hs = [(T - hi) + j * width for j in range(n_grid - 1)] + [T - lo]
    b0c = zoh_integral(A, B, T - 0.5 * (lo + hi))[1]
    pts = [zoh_integral(A, B, h) for h in hs]
    dist = np.array([np.linalg.norm(g - b0c, 2) for _, g in pts])
    M = np.exp(np.linalg.norm(A, 2) * width) * np.array(
        [np.linalg.norm(P @ B, 2) for P, _ in pts[:-1]]
    )
    cell = 0.5 * (dist[:-1] + dist[1:] + width * M)
    size = max(float(np.linalg.norm(g, 2)) for _, g in pts)
    return float(cell.max() + 2 * np.spacing(T) * M.max() + 1e-12 * size), float(dist.max())


def test_generic_delta_bound_is_the_documented_grid_construction() -> None:
    """generic_delta_bound's grid branch equals its documented per-cell bound (an independent
    evaluation, no recurrence; relative 1e-12: the library's recurrence re-anchors every 32
    steps, so it carries ~32 ulps), for a 2-input B (2-norm != Frobenius) and a grid longer
    than one re-anchoring interval; and it covers a brute-force maximum on a fine grid."""
    A = np.array([[-0.3, 4.0, 0.0], [-4.0, -0.3, 1.0], [0.0, 0.0, 0.8]])
    B = np.array([[1.0, 0.0], [0.0, 2.0], [1.0, 1.0]])
    T, (lo, hi) = 0.5, (0.05, 0.45)
    for n_grid in (2, 9, 40):
        delta, grid_max = generic_delta_bound(A, B, T, (lo, hi), n_grid=n_grid)
        ref_delta, ref_max = _documented_grid_bound(A, B, T, lo, hi, n_grid)
        assert delta == pytest.approx(ref_delta, rel=1e-12, abs=0.0), n_grid
        assert grid_max == pytest.approx(ref_max, rel=1e-12, abs=0.0), n_grid
    # a range of width 4e-9 T ending at T: B0 = O(width), so it carries no cancellation and the
    # rounding term 2 ulp(T) max M (~2e-7 of delta here) is visible at relative 1e-9
    near = (T - 4e-9 * T, T)
    delta, grid_max = generic_delta_bound(A, B, T, near, n_grid=5)
    ref_delta, ref_max = _documented_grid_bound(A, B, T, *near, 5)
    assert delta == pytest.approx(ref_delta, rel=1e-9, abs=0.0)
    assert grid_max == pytest.approx(ref_max, rel=1e-9, abs=0.0)
    # a range of width 1e-8 T in the middle: the 1e-12 max ||B0|| allowance is ~1e-4 of delta;
    # the distances carry ~eps T ||B|| / width ~ 1e-8 relative cancellation error
    mid = (0.25, 0.25 + 1e-8 * T)
    delta, _ = generic_delta_bound(A, B, T, mid, n_grid=5)
    assert delta == pytest.approx(_documented_grid_bound(A, B, T, *mid, 5)[0], rel=1e-6, abs=0.0)
    b0c = zoh_integral(A, B, T - 0.5 * (lo + hi))[1]
    fine = np.linspace(lo, hi, 401)
    true_max = max(float(np.linalg.norm(zoh_integral(A, B, T - t)[1] - b0c, 2)) for t in fine)
    delta, _ = generic_delta_bound(A, B, T, (lo, hi), n_grid=40)
    # sound, and within the O(1/n_grid) documented over-estimate (here < 10 %)
    assert true_max <= delta <= 1.1 * true_max


def test_generic_delta_bound_constant_delay_is_the_rounding_allowance() -> None:
    """A constant delay (width <= 1e-9 T): delta = reach M0 + 1e-12 ||B0(tau_c)|| with reach the
    distance to the range ends plus 2 ulp(T) (rounding of h = T - tau) and
    ``M0 = e^{||A|| w} ||e^{A (T - tau_max)} B||_2``; at tau = T, B0 = 0 exactly, so delta is the
    rounding allowance 2 ulp(T) ||B||_2 alone.  The grid maximum of this branch is 0 (no grid)."""
    A = np.diag([-1.0, -2.0])
    B = np.diag([3.0, 1.0])  # ||B||_2 = 3, ||B||_F = sqrt(10)
    T = 0.5
    delta, grid_max = generic_delta_bound(A, B, T, (T, T))
    assert grid_max == 0.0
    assert delta == pytest.approx(2 * np.spacing(T) * 3.0, rel=1e-12, abs=0.0)
    # tau = 0.2: h = 0.3, e^{A h} B = diag(3 e^{-0.3}, e^{-0.6}), B0c = diag(3(1 - e^{-0.3}), (1 - e^{-0.6})/2)
    delta, grid_max = generic_delta_bound(A, B, T, (0.2, 0.2))
    expected = 2 * np.spacing(T) * 3 * np.exp(-0.3) + 1e-12 * 3 * -np.expm1(-0.3)
    assert grid_max == 0.0 and delta == pytest.approx(expected, rel=1e-12, abs=0.0)


def test_generic_delta_bound_tiny_range_is_tight() -> None:
    """Scalar plant, range of width 1e-10 T (the constant-delay branch): delta covers the exact
    variation ``|b| e^{a (T - tau_max)} |expm1(a w/2)| / |a|`` and exceeds it by no more than the
    documented allowances (relative 1e-4 for the float midpoint, ~ulp(0.3)/w, plus
    1e-12 ||B0c|| and 2 ulp(T) M0)."""
    a, b, T = -1.0, 100.0, 1.0
    lo = 0.3
    hi = lo + 1e-10 * T
    w = hi - lo
    delta, grid_max = generic_delta_bound([[a]], [[b]], T, (lo, hi))
    assert grid_max == 0.0
    true_max = abs(b) * np.exp(a * (T - hi)) * abs(np.expm1(a * w / 2)) / abs(a)
    b0c = b * np.expm1(a * (T - 0.5 * (lo + hi))) / a
    slack = 1e-12 * abs(b0c) + 2 * np.spacing(T) * abs(b) * 1.01
    assert true_max <= delta <= true_max * (1 + 1e-4) + slack


def test_generic_delta_bound_branch_boundary() -> None:
    """The constant-delay branch is taken for width <= 1e-9 T (grid maximum 0) and not beyond."""
    A, B, T = np.diag([-1.0, -2.0]), np.ones((2, 1)), 0.5
    _, at = generic_delta_bound(A, B, T, (0.0, 1e-9 * T))
    _, past = generic_delta_bound(A, B, T, (0.0, 2e-9 * T))
    assert at == 0.0 and past > 0.0


@pytest.mark.parametrize("rng", [(0.1, 0.4), (0.2, 0.2)])
def test_generic_delta_bound_is_homogeneous_in_B(rng: tuple[float, float]) -> None:
    """B0 is linear in B, and every term of the bound (cell bounds, rounding, the 1e-12 relative
    allowance) scales with it: delta(c B) = c delta(B) for c = 1e-6 and 1e6 (relative 1e-9: the
    block exponential's scaling parameters change with ||B||, round-off ~1e-14)."""
    A = np.array([[-0.5, 2.0], [-1.0, 0.3]])
    B = np.array([[1.0, 0.5], [0.0, 1.0]])
    T = 0.5
    d1, g1 = generic_delta_bound(A, B, T, rng, n_grid=9)
    for c in (1e-6, 1e6):
        dc, gc = generic_delta_bound(A, c * B, T, rng, n_grid=9)
        assert dc == pytest.approx(c * d1, rel=1e-9, abs=0.0), c
        assert gc == pytest.approx(c * g1, rel=1e-9, abs=0.0), c


def test_real_jordan_pairs_sorted_by_omega_without_real_eigenvalues() -> None:
    """Two complex pairs with the same real part and no real eigenvalue: the pairs are ordered by
    omega (-0.5 +- 1i before -0.5 +- 3i), S has only the pairs' columns, and F is two 2x2 blocks."""
    J = np.zeros((4, 4))
    J[0:2, 0:2] = [[-0.5, 1.0], [-1.0, -0.5]]
    J[2:4, 2:4] = [[-0.5, 3.0], [-3.0, -0.5]]
    M = np.random.default_rng(4).normal(size=(4, 4))
    order = [2, 3, 0, 1]  # build A with the omega = 3 pair first: the library must reorder them
    A = M @ J[np.ix_(order, order)] @ np.linalg.inv(M)
    B = np.random.default_rng(5).normal(size=(4, 1))
    T, rng = 0.5, (0.1, 0.4)
    unc = delay_uncertainty(A, B, T, rng, form="real_jordan")
    np.testing.assert_allclose(
        np.asarray(unc.eigenvalues), [-0.5 + 1j, -0.5 - 1j, -0.5 + 3j, -0.5 - 3j], atol=1e-12
    )
    assert unc.S is not None and unc.S.shape == (4, 4) and unc._block_sizes == (2, 2)
    np.testing.assert_allclose(np.linalg.solve(unc.S, A @ unc.S), J, rtol=0, atol=1e-10)
    assert unc.a is not None and np.allclose(unc.a, T - rng[1], rtol=0, atol=1e-15)
    _check_reconstruction(unc, [0.1, 0.25, 0.4])
    _check_balanced(unc)


@pytest.mark.parametrize("form", ["paper", "centred", "real_jordan"])
def test_defective_A_messages_name_the_form_and_cond(form: str) -> None:
    """A defective A (a Jordan block) and a nearly defective one just past the cond(S) limit
    1e8 (cond ~ 3e8; below the limit it would fail the self-check instead) are refused before any
    arithmetic, naming the form, cond(S) and the generic form as the way out."""
    B = np.array([[0.0], [1.0]])
    msg = (
        rf"^form='{form}' needs a diagonalisable A, but its eigenvector matrix has "
        r"cond\(S\) = \d\.\d{3}e\+\d+ \(A is defective or nearly so, e\.g\. a Jordan block\); "
        r"use form='generic'$"
    )
    for A in (np.array([[-1.0, 1.0], [0.0, -1.0]]), np.array([[-1.0, 1.0], [0.0, -1.0 - 6.7e-9]])):
        with pytest.raises(ValueError, match=msg):
            delay_uncertainty(A, B, 0.1, (0.0, 0.1), form=form)  # type: ignore[arg-type]


@pytest.mark.parametrize("form", ["paper", "centred"])
def test_complex_eigenvalue_message(form: str) -> None:
    """paper/centred refuse complex eigenvalues naming the form, the eigenvalue and the forms that
    handle it."""
    # omega = 2.12345678 is reported rounded to 6 decimals
    A = np.array([[-1.25, 2.12345678], [-2.12345678, -1.25]])
    with pytest.raises(
        ValueError,
        match=rf"^form='{form}' needs real eigenvalues, but A has complex eigenvalues "
        r"\[\(-1\.25\+2\.123457j\)\] \(and conjugates\); use form='real_jordan' or form='generic'$",
    ):
        delay_uncertainty(A, np.ones((2, 1)), 0.1, (0.0, 0.1), form=form)  # type: ignore[arg-type]


def test_every_form_records_its_plant_and_range() -> None:
    """Each form records form, T, tau_range, A, B; generic's B0bar is B0 at the midpoint delay;
    the default form is centred and the default grids are 513 (generic) and 201 (compare_forms)."""
    A = np.array([[-1.0, 0.3], [0.0, -2.0]])
    B = np.array([[0.0, 1.0], [1.0, 0.0]])
    T, rng = 0.1, (0.01, 0.07)
    for form in ("paper", "centred", "real_jordan", "generic"):
        unc = delay_uncertainty(A, B, T, rng, form=form)  # type: ignore[arg-type]
        assert unc.form == form and unc.T == T and unc.tau_range == rng
        assert np.array_equal(unc.A, A) and np.array_equal(unc.B, B)
    gen = delay_uncertainty(A, B, T, rng, form="generic")
    np.testing.assert_allclose(gen.B0bar, zoh_integral(A, B, T - 0.04)[1], rtol=1e-14)
    assert gen.D[0, 0] == generic_delta_bound(A, B, T, rng, n_grid=513)[0]
    assert generic_delta_bound(A, B, T, rng) == generic_delta_bound(A, B, T, rng, n_grid=513)
    assert delay_uncertainty(A, B, T, rng).form == "centred"
    d1 = compare_forms(A, B, T, rng, forms=("centred",))["centred"]
    d2 = compare_forms(A, B, T, rng, forms=("centred",), n_grid=201)["centred"]
    assert d1 == d2


def test_compare_forms_names_bad_input() -> None:
    """compare_forms validates like delay_uncertainty, naming the bad argument."""
    A, B = -np.eye(2), np.ones((2, 1))
    with pytest.raises(ValueError, match="^A must be square"):
        compare_forms(np.ones((2, 3)), B, 0.1, (0.0, 0.05))
    with pytest.raises(ValueError, match="^B must have 2 rows"):
        compare_forms(A, np.ones((3, 1)), 0.1, (0.0, 0.05))
    with pytest.raises(ValueError, match="^T must be > 0"):
        compare_forms(A, B, -0.1, (0.0, 0.05))
    with pytest.raises(ValueError, match="^tau_range = "):
        compare_forms(A, B, 0.1, (0.0, 0.5))


def test_paper_hybrid_ignores_a_on_zero_entries() -> None:
    """zero_eigenvalues='centred': the caller's a_i of a zero eigenvalue is unused, so any value
    is accepted there (no admissibility rule applies), while the nonzero entries are still checked."""
    A = np.array([[0.0, 1.0], [0.0, -2.0]])  # eigenvalues (-2, 0)
    B = np.array([[0.0], [1.0]])
    T, rng = 0.1, (0.02, 0.08)
    for a_zero in (-5.0, 0.0, 5.0):
        unc = delay_uncertainty(A, B, T, rng, "paper", a=[0.0, a_zero], zero_eigenvalues="centred")
        assert unc.a is not None and np.isnan(unc.a[1]) and unc.a[0] == 0.0
        _check_reconstruction(unc, [0.02, 0.08])
    with pytest.raises(ValueError, match=r"a\[0\] = 0.05 breaks"):
        delay_uncertainty(A, B, T, rng, "paper", a=[0.05, 0.0], zero_eigenvalues="centred")


def test_paper_constants_inside_the_slack_never_give_norm_above_one() -> None:
    """A user a_i up to 1e-12 T past T - tau_max passes the admissibility test, but F exceeds norm
    1 there by ~|lambda| T 1e-12: with lambda T = -100 that is 9e-11 (accepted, ||F|| <= 1 + 1e-9),
    with lambda T = -1e4 it is 9e-9 and the self-check refuses the decomposition, naming ||F||."""
    T, rng, a = 1.0, (0.1, 0.3), 0.7 + 0.9e-12
    ok = delay_uncertainty([[-100.0]], [[1.0]], T, rng, form="paper", a=a)
    assert 1.0 < ok.max_F_norm([0.3]) <= 1.0 + 1e-9
    with pytest.raises(ValueError, match=r"^form='paper': \|\|F\(tau\)\|\| = 1\.0000000\d+ > 1"):
        delay_uncertainty([[-1e4]], [[1.0]], T, rng, form="paper", a=a)


def test_real_jordan_repeated_complex_pair() -> None:
    """A semisimple repeated complex pair (blockdiag(J, J), LAPACK returns the same eigenvalue
    twice): the tie in the (sigma, omega) order is harmless, both pairs get their 2x2 block."""
    J = np.array([[-0.5, 2.0], [-2.0, -0.5]])
    A = np.kron(np.eye(2), J)
    unc = delay_uncertainty(
        A, np.array([[1.0], [0.0], [2.0], [1.0]]), 0.5, (0.1, 0.4), "real_jordan"
    )
    np.testing.assert_allclose(np.asarray(unc.eigenvalues), [-0.5 + 2j, -0.5 - 2j] * 2, atol=1e-14)
    assert unc._block_sizes == (2, 2)
    _check_reconstruction(unc, [0.1, 0.3, 0.4])


def test_generic_delta_bound_constant_branch_growth_uses_the_spectral_norm() -> None:
    """Constant-delay branch with A = -1e4 I (||A||_2 = 1e4, ||A||_F = 1.41e4), width 5e-10 T
    ending at T: ``delta = reach e^{||A||_2 w} ||B||_2 + 1e-12 ||B0(tau_c)||_2`` (the growth factor
    e^{||A|| w} ~ 1 + 5e-6 is visible at relative 1e-12; every factor is computed in closed form:
    e^{A 0} = I and B0(tau_c) = diag(3, 1) (-expm1(-1e4 h))/1e4)."""
    a, T = 1e4, 1.0
    A = -a * np.eye(2)
    B = np.diag([3.0, 1.0])
    lo, hi = T - 5e-10 * T, T
    delta, grid_max = generic_delta_bound(A, B, T, (lo, hi))
    tc = 0.5 * (lo + hi)
    reach = max(tc - lo, hi - tc) + 2 * np.spacing(T)
    b0c = 3.0 * -np.expm1(-a * (T - tc)) / a
    expected = reach * np.exp(a * (hi - lo)) * 3.0 + 1e-12 * b0c
    assert grid_max == 0.0
    assert delta == pytest.approx(expected, rel=1e-12, abs=0.0)


def test_imaginary_part_tolerance_is_relative_to_max_1_norm_A() -> None:
    """|Im lambda| <= 1e-6 max(1, ||A||) counts as real: with ||A|| ~ 1, a rotation of 1.5e-6 is a
    complex pair (centred refuses it as complex, real_jordan decomposes it) while 0.5e-6 is a
    real -- and then defective-looking -- cluster (refused as not diagonalisable)."""
    B = np.ones((2, 1))
    T, rng = 0.5, (0.1, 0.3)
    pair = np.array([[-1.0, 1.5e-6], [-1.5e-6, -1.0]])
    with pytest.raises(ValueError, match="needs real eigenvalues"):
        delay_uncertainty(pair, B, T, rng, form="centred")
    _check_reconstruction(delay_uncertainty(pair, B, T, rng, form="real_jordan"), [0.1, 0.3])
    near = np.array([[-1.0, 0.5e-6], [-0.5e-6, -1.0]])
    for form in ("centred", "real_jordan"):
        with pytest.raises(ValueError, match="needs a diagonalisable A"):
            delay_uncertainty(near, B, T, rng, form=form)  # type: ignore[arg-type]


def test_imaginary_part_exactly_at_the_tolerance_counts_as_real() -> None:
    """The boundary itself: with ||A|| = 0.5 < 1 the tolerance is exactly 1e-6, and LAPACK returns
    exactly +-1e-6 i for this normal 2x2 block (checked first), which counts as real (then a
    defective-looking cluster: refused as not diagonalisable, not as complex)."""
    A = np.array([[-0.5, 1e-6], [-1e-6, -0.5]])
    assert np.all(np.abs(np.linalg.eigvals(A).imag) == 1e-6)
    with pytest.raises(ValueError, match="needs a diagonalisable A"):
        delay_uncertainty(A, np.ones((2, 1)), 0.5, (0.1, 0.3), form="centred")
