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
    allowance = cell / 2 * np.exp(np.linalg.norm(A, 2) * cell) * slope * (1 + 1e-9) + 1e-9 * (1 + np.abs(b0c).max())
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
    with pytest.raises(ValueError, match="a must be a scalar or have length 2"):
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


def test_compare_forms_numbers_are_the_definitions() -> None:
    """compare_forms: variation, B0 size, envelope (plain and balanced) and centre distance equal
    their definitions evaluated here on the same grid; a form that does not apply says why."""
    A = np.array([[0.0, 1.0], [0.0, -2.0]])  # a zero eigenvalue: the paper form refuses it
    B = np.array([[0.0], [1.0]])
    T, rng, n = 0.1, (0.02, 0.08), 31
    res = compare_forms(A, B, T, rng, n_grid=n)
    taus = np.linspace(*rng, n)
    B0s = [zoh_integral(A, B, T - t)[1] for t in taus]
    b0c = zoh_integral(A, B, T - 0.05)[1]
    variation = max(float(np.linalg.norm(b - b0c, 2)) for b in B0s)
    size = max(float(np.linalg.norm(b, 2)) for b in B0s)
    assert not res["paper"].ok and res["paper"].error and np.isnan(res["paper"].envelope)
    assert res["paper"].variation == pytest.approx(variation, rel=1e-12)
    for form in ("centred", "generic"):
        r = res[form]
        unc = delay_uncertainty(A, B, T, rng, form=form)  # type: ignore[arg-type]
        bal = unc.balanced()
        assert r.ok and r.error is None and r.form == form
        assert r.variation == pytest.approx(variation, rel=1e-12)
        assert r.B0_size == pytest.approx(size, rel=1e-12)
        assert r.envelope == pytest.approx(np.linalg.norm(unc.D, 2) * np.linalg.norm(unc.E, 2), rel=1e-12)
        assert r.envelope_balanced == pytest.approx(np.linalg.norm(bal.D, 2) * np.linalg.norm(bal.E, 2), rel=1e-12)
        dist = min(float(np.linalg.norm(unc.B0bar - b, 2)) for b in B0s)
        assert r.center_distance == pytest.approx(dist, rel=1e-9, abs=1e-15)
        assert r.envelope >= r.variation * (1 - 1e-9)  # an envelope covers the variation
    assert set(compare_forms(A, B, T, rng, forms=("generic",), n_grid=5)) == {"generic"}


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
        if np.linalg.norm(unc.D[:, i : i + size]) > 0 and np.linalg.norm(unc.E[i : i + size, :]) > 0:
            assert dn == pytest.approx(en, rel=1e-12)
        i += size
    np.testing.assert_allclose(bal.D @ bal.E, unc.D @ unc.E, rtol=1e-12, atol=1e-15)
    for name in ("A", "B", "T", "form", "B0bar", "B1bar", "eigenvalues", "S", "a", "_block_sizes", "tau_range"):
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
