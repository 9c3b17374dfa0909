"""Tests of consensus_verify.closed_loop: the augmented event maps of Fan et al. (10)-(11), (14)-(15).

Every model is checked against an *independent* direct recursion of the sampled,
delayed, zero-order-held loop, written here from the timing alone (which packet
arrives when, what the actuator holds after a loss) using only
:func:`consensus_verify.sampled.discretize_delayed`.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from consensus_verify.closed_loop import (
    case_a_coordinate_map,
    case_a_modes,
    case_b_modes,
    case_b_paper_psi1,
    closed_loop_modes,
    delay_case_of_range,
    discretize_subsystem,
    iterate_modes,
    paper_state_from_history,
    subsystem_input_matrix,
    uncertain_closed_loop,
)
from consensus_verify.sampled import discretize_delayed
from consensus_verify.testing.strategies import plants
from consensus_verify.uncertainty import delay_uncertainty

T = 0.1

# Round-off tolerance of the comparisons below: a few dozen products of matrices of
# norm ~1-3 (the plants' eigenvalues are <= 3 in modulus, T = 0.1, gains ~1), so the
# accumulated relative error is ~1e-14; 1e-10 (relative to the trajectory size) leaves
# a wide margin and still catches any modelling error (those are O(1)).
RTOL = 1e-10


def _gain(rng: np.random.Generator, p: int, n: int, scale: float = 0.5) -> np.ndarray:
    return scale * rng.standard_normal((p, n))


def _direct_recursion(
    A: np.ndarray,
    Bl: np.ndarray,
    K: np.ndarray,
    z0: np.ndarray,
    taus: list[float],
    events: list[int],
    h0: np.ndarray,
    register0: list[np.ndarray],
) -> np.ndarray:
    """The loop written from the timing: packet u(j) = K z(j) sent at jT arrives at jT + tau_j.

    For a delay in case m the packet arriving in [kT, (k+1)T) is u(k-(m-1)); on reception
    the actuator switches to it at kT + tau' (B0 weight), else keeps holding h.
    """
    z = z0.copy()
    h = h0.copy()
    sent: dict[int, np.ndarray] = {}
    m = discretize_delayed(A, Bl, T, taus[0]).m
    for j, r in enumerate(register0):  # register0[j] = u(-1-j)
        sent[-1 - j] = r
    out = [z.copy()]
    for k, (tau, s) in enumerate(zip(taus, events, strict=True)):
        d = discretize_delayed(A, Bl, T, tau)
        sent[k] = K @ z
        arriving = sent[k - (m - 1)]
        if s == 1:
            z = d.Ad @ z + d.B0 @ arriving + d.B1 @ h
            h = arriving
        else:
            z = d.Ad @ z + d.BT @ h
        out.append(z.copy())
    return np.asarray(out)


def _random_setting(data: st.DataObject, m: int) -> tuple:
    A, B, _ = data.draw(plants(min_states=1, max_states=3, max_inputs=2, stability="any"))
    lam = data.draw(st.sampled_from([1.0, 2.0, 5.0]))
    seed = data.draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    n, p = B.shape
    K = _gain(rng, p, n)
    steps = 8
    lo, hi = (0.0, T) if m == 1 else ((m - 1) * T, m * T)
    taus = list(rng.uniform(lo, hi, steps)) if m == 1 else list(rng.uniform(lo + 1e-6, hi, steps))
    events = list(rng.choice([1, 2], size=steps, p=[0.6, 0.4]))
    z0 = rng.standard_normal(n)
    return A, B, lam, K, taus, events, z0, rng


# ---------------------------------------------------------------------------------------------
# case A
# ---------------------------------------------------------------------------------------------


@pytest.mark.properties
@pytest.mark.paper("fan")
@settings(max_examples=max(5, settings().max_examples // 2))
@given(data=st.data())
def test_case_a_minimal_model_is_the_sampled_loop(data: st.DataObject) -> None:
    """Case A minimal model [z; h] reproduces the delayed, held sampled loop (eqs. (8)-(11))."""
    A, B, lam, K, taus, events, z0, rng = _random_setting(data, 1)
    Bl = subsystem_input_matrix(B, lam)
    h0 = rng.standard_normal(B.shape[1])
    ref = _direct_recursion(A, Bl, K, z0, taus, events, h0, [])
    modes = [case_a_modes(discretize_delayed(A, Bl, T, t), K) for t in taus]
    traj = iterate_modes(modes, events, np.concatenate([z0, h0]))
    scale = max(1.0, float(np.abs(ref).max()))
    assert np.abs(traj[:, : A.shape[0]] - ref).max() <= RTOL * scale


@pytest.mark.properties
@pytest.mark.paper("fan")
@settings(max_examples=max(5, settings().max_examples // 2))
@given(data=st.data())
def test_paper_and_minimal_coordinates_agree_via_map(data: st.DataObject) -> None:
    """Fan et al. (10), (11) in [z; zbar] map exactly to the minimal [z; K zbar] model."""
    A, B, lam, K, taus, events, z0, rng = _random_setting(data, 1)
    d = discretize_subsystem(A, B, lam, T, taus[0], G=np.eye(A.shape[0]))
    C = np.eye(A.shape[0])
    mn = case_a_modes(d, K, C)
    pp = case_a_modes(d, K, C, coords="paper")
    M = case_a_coordinate_map(K)
    scale = max(1.0, float(np.abs(mn.psi1).max()))
    for s in (1, 2):
        assert np.abs(mn.psi(s) @ M - M @ pp.psi(s)).max() <= RTOL * scale
    assert (
        mn.Gtil is not None and pp.Gtil is not None and mn.Ctil is not None and pp.Ctil is not None
    )
    assert np.abs(mn.Gtil - M @ pp.Gtil).max() == 0.0
    assert np.abs(mn.Ctil @ M - pp.Ctil).max() == 0.0
    # along a random event sequence: M Z(k) = zeta(k) with zeta(0) = M Z(0)
    zbar0 = rng.standard_normal(A.shape[0])
    Z0 = np.concatenate([z0, zbar0])
    mds_p = [case_a_modes(discretize_subsystem(A, B, lam, T, t), K, coords="paper") for t in taus]
    mds_m = [case_a_modes(discretize_subsystem(A, B, lam, T, t), K) for t in taus]
    Zp = iterate_modes(mds_p, events, Z0)
    Zm = iterate_modes(mds_m, events, M @ Z0)
    sc = max(1.0, float(np.abs(Zm).max()))
    assert np.abs(Zp @ M.T - Zm).max() <= RTOL * sc


@pytest.mark.properties
@pytest.mark.paper("fan")
@settings(max_examples=max(5, settings().max_examples // 2))
@given(data=st.data())
def test_literal_s2_reading_is_not_a_hold(data: st.DataObject) -> None:
    """The literal eq. (11) reading (second row [I, 0]) agrees after one loss but not after two."""
    A, B, lam, K, taus, _, z0, rng = _random_setting(data, 1)
    n = A.shape[0]
    Bl = subsystem_input_matrix(B, lam)
    d = discretize_delayed(A, Bl, T, taus[0])
    lit = case_a_modes(d, K, coords="paper_literal")
    hold = case_a_modes(d, K, coords="paper")
    # state after a reception: Z = [z(k); z(k-1)] for both; then two consecutive losses
    Z0 = np.concatenate([z0, rng.standard_normal(n)])
    Z1 = hold.psi1 @ Z0
    one_l, one_h = lit.psi2 @ Z1, hold.psi2 @ Z1
    two_l, two_h = lit.psi2 @ one_l, hold.psi2 @ one_h
    ref = _direct_recursion(A, Bl, K, z0, [taus[0]] * 3, [1, 2, 2], K @ Z0[n:], [])
    sc = max(1.0, float(np.abs(ref).max()))
    # the hold reading is the loop; the literal one agrees on z after the first loss ...
    assert np.abs(two_h[:n] - ref[3]).max() <= RTOL * sc
    assert np.abs(one_l[:n] - ref[2]).max() <= RTOL * sc
    # ... but after the second loss it applies K z(k) (never transmitted) instead of holding
    expected_gap = d.BT @ K @ (Z1[:n] - Z0[:n])
    assert np.allclose(two_l[:n] - two_h[:n], expected_gap, rtol=1e-9, atol=RTOL * sc)
    M = case_a_coordinate_map(K)
    mn = case_a_modes(d, K)
    gap = np.abs(mn.psi2 @ M - M @ lit.psi2).max()
    assert gap == pytest.approx(np.abs(K).max(), rel=1e-12)  # the (2,1) block K != 0


# ---------------------------------------------------------------------------------------------
# case B
# ---------------------------------------------------------------------------------------------


@pytest.mark.properties
@pytest.mark.paper("fan")
@settings(max_examples=max(5, settings().max_examples // 2))
@given(data=st.data(), m=st.sampled_from([2, 3]))
def test_case_b_register_model_is_the_sampled_loop(data: st.DataObject, m: int) -> None:
    """Case B register model [z; u(k-1..k-m+1); h] reproduces the long-delay loop with losses (eq. (12))."""
    A, B, lam, K, taus, events, z0, rng = _random_setting(data, m)
    Bl = subsystem_input_matrix(B, lam)
    p = B.shape[1]
    h0 = rng.standard_normal(p)
    reg0 = [rng.standard_normal(p) for _ in range(m - 1)]  # u(-1), ..., u(-(m-1))
    ref = _direct_recursion(A, Bl, K, z0, taus, events, h0, reg0)
    modes = [case_b_modes(discretize_delayed(A, Bl, T, t), K) for t in taus]
    traj = iterate_modes(modes, events, np.concatenate([z0, *reg0, h0]))
    sc = max(1.0, float(np.abs(ref).max()))
    assert np.abs(traj[:, : A.shape[0]] - ref).max() <= RTOL * sc


@pytest.mark.properties
@pytest.mark.paper("fan")
@settings(max_examples=max(5, settings().max_examples // 2))
@given(data=st.data(), m=st.sampled_from([2, 3]))
def test_case_b_paper_coordinates_agree_exactly_without_loss(data: st.DataObject, m: int) -> None:
    """Eq. (14) equals the register model, and Z = [z; u(k-1); ...; u(k-m)] is its state iff no loss."""
    A, B, lam, K, taus, _, z0, rng = _random_setting(data, m)
    Bl = subsystem_input_matrix(B, lam)
    n, p = B.shape
    d = discretize_delayed(A, Bl, T, taus[0])
    assert np.array_equal(case_b_paper_psi1(d, K), case_b_modes(d, K).psi1)
    hist = [rng.standard_normal(p) for _ in range(m)]  # u(-1), ..., u(-m)
    zeta = paper_state_from_history(z0, hist)  # h(0) = u(-m): consistent with no past loss
    z = z0.copy()
    for k in range(6):
        md = case_b_modes(discretize_delayed(A, Bl, T, taus[k]), K)
        zeta = md.psi1 @ zeta
        u_k = K @ z
        z = zeta[:n]
        hist = [u_k] + hist[:-1]
        paper = paper_state_from_history(z, hist)
        assert np.abs(zeta - paper).max() <= RTOL * max(1.0, float(np.abs(paper).max()))
    # one loss: the held input is no longer u(k-m) (generically), the paper's state mis-models it
    md = case_b_modes(discretize_delayed(A, Bl, T, taus[0]), K)
    lost = md.psi2 @ zeta
    u_k = K @ zeta[:n]
    hist2 = [u_k] + hist[:-1]
    held_true = lost[-p:]
    assert np.array_equal(held_true, zeta[-p:])  # hold: unchanged
    # with generic data the true hold differs from the paper's last slot u(k-m)
    if np.abs(hist2[-1] - held_true).max() > 1e-8:
        assert not np.allclose(paper_state_from_history(lost[:n], hist2), lost)


# ---------------------------------------------------------------------------------------------
# uncertain form (Petersen's input)
# ---------------------------------------------------------------------------------------------


@pytest.mark.properties
@pytest.mark.paper("fan")
@settings(max_examples=max(5, settings().max_examples // 2))
@given(
    data=st.data(), m=st.sampled_from([1, 2, 3]), form=st.sampled_from(["generic", "real_jordan"])
)
def test_uncertain_form_reproduces_the_event_maps(data: st.DataObject, m: int, form: str) -> None:
    """Psi_1 = H + Dbar F(tau') Ebar(K) + Bbar K S and Psi_2 = H2 + B2bar K S reproduce the exact maps (eq. (14))."""
    A, B, lam, K, taus, _, _, rng = _random_setting(data, m)
    Bl = subsystem_input_matrix(B, lam)
    G = np.eye(A.shape[0])
    try:
        unc = delay_uncertainty(A, Bl, T, (0.0, T), form=form)  # type: ignore[arg-type]
    except ValueError:  # a defective A has no real Jordan form decomposition
        assert form == "real_jordan"
        unc = delay_uncertainty(A, Bl, T, (0.0, T), form="generic")
    ucl = uncertain_closed_loop(unc, m, G=G, C=np.eye(A.shape[0]))
    for t in [0.0, float(rng.uniform(0, T)), T]:
        total = t if m == 1 else (m - 1) * T + max(t, 1e-9)
        md = closed_loop_modes(discretize_delayed(A, Bl, T, total, G), K)
        frac = discretize_delayed(A, Bl, T, total).tau_frac
        sc = max(1.0, float(np.abs(md.psi1).max()))
        # the decomposition reconstructs B0 to its documented RECONSTRUCTION_TOL = 1e-9 (relative)
        assert np.abs(ucl.psi1_at(K, frac) - md.psi1).max() <= 1e-8 * sc
        assert np.abs(ucl.psi2(K) - md.psi2).max() <= RTOL * sc
        assert ucl.Gtil is not None and md.Gtil is not None
        assert np.abs(ucl.Gtil - md.Gtil).max() <= RTOL


# ---------------------------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------------------------


def _disc(tau: float = 0.05) -> object:
    return discretize_delayed([[0.0, 1.0], [0.0, -1.0]], [[0.0], [1.0]], T, tau)


def test_case_a_refuses_a_long_delay() -> None:
    with pytest.raises(ValueError, match="case A needs 0 <= tau <= T"):
        case_a_modes(discretize_delayed([[0.0]], [[1.0]], T, 1.5 * T), [[1.0]])


def test_case_b_refuses_a_short_delay() -> None:
    with pytest.raises(ValueError, match="case B needs"):
        case_b_modes(discretize_delayed([[0.0]], [[1.0]], T, 0.5 * T), [[1.0]])


def test_paper_coordinates_only_for_case_a() -> None:
    with pytest.raises(
        ValueError,
        match=r"^coords='paper' exists only for case A; case B uses the minimal register "
        r"coordinates \(which equal the paper's along loss-free sequences\)$",
    ):
        closed_loop_modes(discretize_delayed([[0.0]], [[1.0]], T, 1.5 * T), [[1.0]], coords="paper")


@pytest.mark.parametrize(
    "K, match",
    [
        ([[1.0, 2.0, 3.0]], "K must have 2 columns"),
        ([[np.nan, 1.0]], "K contains NaN"),
        ([1.0, 1.0], "2-D"),
    ],
)
def test_bad_gain(K: object, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        case_a_modes(_disc(), K)  # type: ignore[arg-type]


def test_unknown_coordinates() -> None:
    with pytest.raises(ValueError, match="coords must be one of"):
        case_a_modes(_disc(), [[1.0, 0.0]], coords="polar")  # type: ignore[arg-type]


@pytest.mark.parametrize("lam", [0.0, -1.0, float("nan"), 1 + 2j])
def test_bad_eigenvalue(lam: object) -> None:
    with pytest.raises(ValueError, match="lam"):
        subsystem_input_matrix([[1.0]], lam)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "rng_, match",
    [
        ((0.05, 0.15), "spans two delay cases"),
        ((0.05, 0.05), "tau_min < tau_max"),
        ((-0.1, 0.05), "tau_min"),
    ],
)
def test_delay_range_outside_one_case(rng_: tuple[float, float], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        delay_case_of_range(rng_, T)


def test_iterate_modes_checks_lengths() -> None:
    md = case_a_modes(_disc(), [[1.0, 0.0]])
    with pytest.raises(ValueError, match="same length"):
        iterate_modes([md], [1, 2], np.zeros(3))
    with pytest.raises(ValueError, match="zeta0 must have length 3"):
        iterate_modes([md], [1], np.zeros(2))
    with pytest.raises(ValueError, match="event must be 1"):
        iterate_modes([md], [3], np.zeros(3))


# ---------------------------------------------------------------------------------------------
# deterministic structure checks (every field, every delay case up to m = 4, every message)
# ---------------------------------------------------------------------------------------------

#: a 2-state, 1-input plant with distinct real eigenvalues (-1, -2): diagonalisable, so the
#: "centred" decomposition applies; lam = 2 (an eigenvalue of the reduced Laplacian)
A2 = np.array([[0.0, 1.0], [-2.0, -3.0]])
B2 = np.array([[0.0], [1.0]])
K2 = np.array([[0.4, -0.3]])
LAM = 2.0


@pytest.mark.parametrize("m", [2, 3, 4])
def test_case_b_register_model_deterministic(m: int) -> None:
    """Case B for m = 2, 3, 4 (a register of m - 1 inputs): the register model reproduces the
    timing recursion with losses, and its two maps have the hand-written block structure."""
    Bl = subsystem_input_matrix(B2, LAM)
    rng = np.random.default_rng(m)
    taus = list(rng.uniform((m - 1) * T + 1e-6, m * T, 10))
    events = [1, 2, 2, 1, 1, 2, 1, 2, 1, 1]
    z0 = np.array([1.0, -0.5])
    h0 = np.array([0.3])
    reg0 = [np.array([0.1 * (j + 1)]) for j in range(m - 1)]
    ref = _direct_recursion(A2, Bl, K2, z0, taus, events, h0, reg0)
    modes = [case_b_modes(discretize_delayed(A2, Bl, T, t), K2) for t in taus]
    traj = iterate_modes(modes, events, np.concatenate([z0, *reg0, h0]))
    assert np.abs(traj[:, :2] - ref).max() <= RTOL * max(1.0, float(np.abs(ref).max()))
    # structure (n = 2, p = 1): z at 0:2, r_j at 1 + j (j = 1..m-1), h at 1 + m
    d = discretize_delayed(A2, Bl, T, taus[0])
    md = case_b_modes(d, K2)
    dim = 2 + m
    P1 = np.zeros((dim, dim))
    P2 = np.zeros((dim, dim))
    for P in (P1, P2):
        P[:2, :2] = d.Ad
        P[2, :2] = K2  # r_1+ = K z
        for j in range(2, m):  # r_j+ = r_{j-1}
            P[1 + j, j] = 1.0
    P1[:2, [m]] = d.B0  # the arriving packet r_{m-1}
    P1[:2, [m + 1]] = d.B1  # the held input
    P1[m + 1, m] = 1.0  # h+ = r_{m-1}
    P2[:2, [m + 1]] = d.BT
    P2[m + 1, m + 1] = 1.0  # h+ = h
    np.testing.assert_array_equal(md.psi1, P1)
    np.testing.assert_array_equal(md.psi2, P2)
    assert (md.coords, md.m, md.n_states, md.n_inputs, md.dim) == ("minimal", m, 2, 1, dim)
    assert md.tau == d.tau and md.Gtil is None and md.Ctil is None
    np.testing.assert_array_equal(case_b_paper_psi1(d, K2), P1)


@pytest.mark.parametrize("m", [1, 2, 3, 4])
def test_uncertain_form_deterministic(m: int) -> None:
    """The uncertain form equals the exact maps for m = 1..4 at three fractional delays, and
    its parts have the documented structure (S = [I, 0], EK = E for case A and 0 for case B)."""
    Bl = subsystem_input_matrix(B2, LAM)
    G = np.array([[1.0], [0.5]])
    C = np.array([[1.0, 2.0]])
    unc = delay_uncertainty(A2, Bl, T, (0.0, T))
    ucl = uncertain_closed_loop(unc, m, G=G, C=C)
    dim = 2 + m
    assert (ucl.dim, ucl.m, ucl.n_states, ucl.n_inputs) == (dim, m, 2, 1) and ucl.unc is unc
    np.testing.assert_array_equal(ucl.S, np.eye(2, dim))
    np.testing.assert_array_equal(ucl.EK, unc.E if m == 1 else np.zeros((unc.E.shape[0], 1)))
    for frac in (1e-9, 0.37 * T, T):
        total = frac if m == 1 else (m - 1) * T + frac
        md = closed_loop_modes(discretize_delayed(A2, Bl, T, total, G), K2, C)
        sc = max(1.0, float(np.abs(md.psi1).max()))
        # the decomposition reconstructs B0 to its RECONSTRUCTION_TOL = 1e-9 (relative)
        assert np.abs(ucl.psi1_at(K2, frac) - md.psi1).max() <= 1e-8 * sc
        np.testing.assert_allclose(ucl.psi2(K2), md.psi2, rtol=0, atol=RTOL * sc)
        assert md.Gtil is not None and md.Ctil is not None
        np.testing.assert_allclose(ucl.Gtil, md.Gtil, rtol=0, atol=RTOL)
        np.testing.assert_array_equal(ucl.Ctil, md.Ctil)
    F = unc.F(0.37 * T)
    np.testing.assert_allclose(
        ucl.psi1(K2, F), ucl.psi1_nominal(K2) + ucl.Dbar @ F @ ucl.Ebar_of(K2), rtol=1e-15
    )
    bare = uncertain_closed_loop(unc, m)
    assert bare.Gtil is None and bare.Ctil is None


def test_uncertain_closed_loop_bad_input_is_named() -> None:
    Bl = subsystem_input_matrix(B2, LAM)
    unc = delay_uncertainty(A2, Bl, T, (0.0, T))
    with pytest.raises(ValueError, match="^unc must be a DelayUncertainty, got dict"):
        uncertain_closed_loop({}, 1)  # type: ignore[arg-type]
    for bad in (0, 1.5, "2"):
        with pytest.raises(ValueError, match="^m must be an integer >= 1"):
            uncertain_closed_loop(unc, bad)  # type: ignore[arg-type]
    assert uncertain_closed_loop(unc, np.int64(2)).m == 2  # a numpy integer is an integer
    assert uncertain_closed_loop(unc).m == 1  # the default is case A
    with pytest.raises(ValueError, match="^C must have 2 columns"):
        uncertain_closed_loop(unc, 1, C=np.ones((1, 3)))
    ucl = uncertain_closed_loop(unc, 1)
    q, r = unc.D.shape[1], unc.E.shape[0]
    with pytest.raises(ValueError, match=f"^F must have {r} columns"):
        ucl.psi1(K2, np.zeros((q, r + 1)))
    with pytest.raises(ValueError, match=f"^F must have {q} rows"):
        ucl.psi1(K2, np.zeros((q + 1, r)))
    for call in (ucl.psi1_nominal, ucl.psi2, ucl.Ebar_of):
        with pytest.raises(ValueError, match="^K must have 2 columns"):
            call(np.ones((1, 3)))
        with pytest.raises(ValueError, match="^K must have 1 rows"):
            call(np.ones((2, 2)))


def test_case_a_fields_and_coordinates() -> None:
    """Case A in the three coordinates: dimensions, names and the noise/output maps; the
    dispatcher passes the coordinates on."""
    Bl = subsystem_input_matrix(B2, LAM)
    G = np.array([[1.0], [0.5]])
    C = np.array([[1.0, 2.0]])
    d = discretize_delayed(A2, Bl, T, 0.04, G)
    for coords, dim in (("minimal", 3), ("paper", 4), ("paper_literal", 4)):
        md = closed_loop_modes(d, K2, C, coords=coords)  # type: ignore[arg-type]
        assert (md.coords, md.m, md.n_states, md.n_inputs, md.dim) == (coords, 1, 2, 1, dim)
        assert md.tau == d.tau
        Gt = np.zeros((dim, 1))
        Gt[:2] = d.Gd
        Ct = np.zeros((1, dim))
        Ct[:, :2] = C
        np.testing.assert_array_equal(md.Gtil, Gt)
        np.testing.assert_array_equal(md.Ctil, Ct)
    with pytest.raises(ValueError, match="^C must have 2 columns"):
        case_a_modes(d, K2, np.ones((1, 3)))
    bare = case_a_modes(discretize_delayed(A2, Bl, T, 0.04), K2)
    assert bare.Gtil is None and bare.Ctil is None
    with pytest.raises(ValueError, match="^K must have 1 rows"):
        case_a_modes(d, np.ones((2, 2)))
    with pytest.raises(ValueError, match="^K must have 1 rows"):
        case_b_modes(discretize_delayed(A2, Bl, T, 1.5 * T), np.ones((2, 2)))
    with pytest.raises(ValueError, match="^disc must be a DelayedDiscretization"):
        case_a_modes(object(), K2)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="^K must be a 2-D matrix"):
        case_a_coordinate_map([1.0, 2.0])
    with pytest.raises(
        ValueError, match=r"^eq. \(14\) is the long-delay model \(m >= 2\); got m = 1"
    ):
        case_b_paper_psi1(d, K2)


def test_subsystem_matrices_and_messages() -> None:
    """B_lambda = -lambda B (eq. (7)) and discretize_subsystem = discretize_delayed(A, -lam B);
    every refused argument is named."""
    np.testing.assert_array_equal(subsystem_input_matrix(B2, 2.5), -2.5 * B2)
    d = discretize_subsystem(A2, B2, 2.5, T, 0.03)
    ref = discretize_delayed(A2, -2.5 * B2, T, 0.03)
    np.testing.assert_array_equal(d.B0, ref.B0)
    np.testing.assert_array_equal(d.B1, ref.B1)
    with pytest.raises(ValueError, match="^lam must be a real eigenvalue"):
        subsystem_input_matrix(B2, 1 + 0j)  # type: ignore[arg-type]
    for z in (np.complex64(2.0), np.array(2.0 + 0j)):  # numpy complex, not a Python complex
        with pytest.raises(
            ValueError, match="^lam must be a real eigenvalue of the reduced Laplacian"
        ):
            subsystem_input_matrix(B2, z)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^lam = 0.0 must be > 0 \(.*with a spanning tree\)$"):
        subsystem_input_matrix(B2, 0.0)
    with pytest.raises(ValueError, match="^lam must be finite"):
        subsystem_input_matrix(B2, float("inf"))
    with pytest.raises(ValueError, match="^B must be a 2-D matrix"):
        subsystem_input_matrix([1.0, 2.0], 1.0)
    with pytest.raises(ValueError, match="^A must be square"):
        discretize_subsystem(np.ones((2, 3)), B2, 1.0, T, 0.0)
    with pytest.raises(ValueError, match="^B must have 2 rows"):
        discretize_subsystem(A2, np.ones((3, 1)), 1.0, T, 0.0)


def test_delay_case_of_range_values_and_boundaries() -> None:
    """Case and fractional range; tau_min may be 0 or sit on the case's lower end (m-1)T, or a
    round-off (<= 1e-12 T) below it; 2e-12 T below it spans two cases."""
    assert delay_case_of_range((0.0, 0.05), T) == (1, (0.0, 0.05))
    assert delay_case_of_range([0.02, 0.1], T) == (1, (0.02, 0.1))
    m, (lo, hi) = delay_case_of_range((0.1, 0.2), T)
    assert m == 2 and lo == 0.0 and hi == pytest.approx(T, rel=1e-15)
    # the allowance is relative to T: with T = 2 (case 2 is (2, 4]) tau_min = 2 - 1e-12
    # (0.5e-12 T below) is accepted, 2 - 4e-12 (2e-12 T below) is not; the differences are
    # exact (Sterbenz), their 1e-16 rounding in the offsets is irrelevant
    assert delay_case_of_range((2.0 - 1e-12, 3.0), 2.0) == (2, (0.0, 1.0))
    with pytest.raises(ValueError, match="spans two delay cases"):
        delay_case_of_range((2.0 - 4e-12, 3.0), 2.0)
    # exactly at the allowance: T = 2^-40 / 1e-12 makes 1e-12 T = 2^-40 exactly, and
    # tau_min = T - 2^-40 is exact (2^-40 is a multiple of the ulp of T ~ 0.91); the check is
    # strict (<), so the end itself is accepted, twice as far below it is not
    T40 = 2.0**-40 / 1e-12
    assert 1e-12 * T40 == 2.0**-40 and (T40 - 2.0**-40) - T40 == -(2.0**-40)
    assert delay_case_of_range((T40 - 2.0**-40, 1.5 * T40), T40)[0] == 2
    with pytest.raises(ValueError, match="spans two delay cases"):
        delay_case_of_range((T40 - 2.0**-39, 1.5 * T40), T40)
    with pytest.raises(
        ValueError,
        match=r"^tau_range = \(0.25, 0.75\) spans two delay cases: tau_max is in case m = 2 "
        r"\(0.5 < tau <= 1.0\) but tau_min = 0.25 < 0.5$",
    ):
        delay_case_of_range((0.25, 0.75), 0.5)
    # tau_max = 0 is a valid number (>= 0) but no range: the range check names it
    with pytest.raises(ValueError, match=r"^tau_range = \(0.0, 0.0\) must have tau_min < tau_max"):
        delay_case_of_range((0.0, 0.0), T)
    with pytest.raises(ValueError, match=r"^tau_range must be a pair \(tau_min, tau_max\)"):
        delay_case_of_range((0.0, 0.05, 0.1), T)
    with pytest.raises(ValueError, match="^tau_min must be >= 0"):
        delay_case_of_range((-0.01, 0.05), T)
    with pytest.raises(ValueError, match="^tau_max must be finite"):
        delay_case_of_range((0.0, float("inf")), T)
    with pytest.raises(ValueError, match="^T must be > 0"):
        delay_case_of_range((0.0, 0.05), 0.0)
    with pytest.raises(
        ValueError, match=r"^tau_range = \(0.05, 0.05\) must have tau_min < tau_max"
    ):
        delay_case_of_range((0.05, 0.05), T)


def test_iterate_modes_noise_and_messages() -> None:
    """zeta(k+1) = Psi_s zeta(k) + Gtil w(k), checked step by step; bad vectors are named."""
    Bl = subsystem_input_matrix(B2, LAM)
    G = np.array([[1.0], [0.5]])
    md = case_a_modes(discretize_delayed(A2, Bl, T, 0.04, G), K2)
    w = np.array([[1.0], [-2.0]])
    z0 = [1, 0, 0]  # integers are accepted and converted
    traj = iterate_modes([md, md], [1, 2], z0, w)
    assert traj.dtype == np.float64 and traj.shape == (3, 3)
    z1 = md.psi1 @ np.array([1.0, 0.0, 0.0]) + md.Gtil @ w[0]
    np.testing.assert_array_equal(traj[1], z1)
    np.testing.assert_array_equal(traj[2], md.psi2 @ z1 + md.Gtil @ w[1])
    assert iterate_modes([], [], [1.0, 2.0]).tolist() == [[1.0, 2.0]]
    with pytest.raises(ValueError, match="^w must have 2 rows"):
        iterate_modes([md, md], [1, 2], z0, np.ones((1, 1)))
    with pytest.raises(ValueError, match="^zeta0 contains NaN"):
        iterate_modes([md], [1], [np.nan, 0.0, 0.0])
    with pytest.raises(ValueError, match="^zeta0 must be a 1-D vector"):
        iterate_modes([md], [1], np.zeros((3, 1)))
    bare = case_a_modes(discretize_delayed(A2, Bl, T, 0.04), K2)
    with pytest.raises(ValueError, match="^w given but the modes were built without G"):
        iterate_modes([bare], [1], z0, np.ones((1, 1)))
    with pytest.raises(ValueError, match="^event must be 1 \\(received\\) or 2 \\(lost\\), got 0"):
        md.psi(0)


def test_paper_state_from_history_is_a_float_vector() -> None:
    """Z = [z; u(k-1); ...; u(k-m)] stacked in order, as floats even for integer data."""
    Z = paper_state_from_history([1, 2], [[3], [4.5]])
    assert Z.dtype == np.float64 and Z.tolist() == [1.0, 2.0, 3.0, 4.5]
    assert paper_state_from_history(np.array([[1], [2]]), []).dtype == np.float64
