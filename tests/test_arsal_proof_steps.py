"""The numerically checkable steps of the proof of Arsal et al. (2024), Theorem 1 (steps 1-10).

Each test checks one step on random data (hypothesis) in the exact form the proof
uses, with the reconstructed signs of ``reproductions/arsal2024/derivations.md``; the steps that
are false get an explicit witness.  Notation: N agents with p states, zeta the
positive left null vector of the Laplacian L (||zeta||_2 = 1), Ups = diag(zeta),
Lhat = (Ups L + L^T Ups)/2, Bhat = P B B^T P, s = -(L (x) I) xhat.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from consensus_verify import graphs
from consensus_verify.nonlinear import CubicDrag, stacked_coupling_bound
from consensus_verify.synthesis.observer_consensus import condition14_matrix, synthesize_observer
from consensus_verify.testing.strategies import digraphs

pytestmark = [pytest.mark.properties, pytest.mark.paper("arsal2024")]

# Quadratic-form inequalities are compared with a slack relative to the size of
# the terms: every side is a sum of O(N p) products of O(1)-O(10) numbers, so the
# round-off is ~1e-14 relative; 1e-9 leaves a wide berth without hiding a
# violation (the witnesses below violate by O(1) relative).
RTOL = 1e-9

I3, Z3 = np.eye(3), np.zeros((3, 3))
AUV_A = np.block([[Z3, I3], [Z3, Z3]])
AUV_B = np.vstack([Z3, I3])
AUV_H = AUV_B.copy()
AUV_C = np.hstack([I3, Z3])


def _le(lhs: float, rhs: float, *terms: float) -> bool:
    scale = max([1.0, abs(lhs), abs(rhs), *map(abs, terms)])
    return lhs <= rhs + RTOL * scale


def _rng(seed: int) -> np.random.Generator:
    return np.random.default_rng(seed)


def _spd(rng: np.random.Generator, n: int) -> np.ndarray:
    X = rng.standard_normal((n, n))
    return X @ X.T + 0.1 * np.eye(n)


def _graph_data(adj: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    L = graphs.laplacian(adj)
    zeta = graphs.left_null_vector(L, normalization="l2")
    Ups = np.diag(zeta)
    Lhat = (Ups @ L + L.T @ Ups) / 2
    return L, zeta, Ups, Lhat, float(graphs.algebraic_connectivity(L, zeta))


seeds = st.integers(0, 2**32 - 1)
sc_graphs = digraphs(min_nodes=2, max_nodes=6, kind="strongly_connected", weighted=True)


# ------------------------------------------------------------------ step 1


@given(seed=seeds, n=st.integers(1, 6), k=st.floats(0.01, 2.0), v_max=st.floats(0.1, 3.0))
def test_step1_sector_bound(seed: int, n: int, k: float, v_max: float) -> None:
    """Step 1, eqs. (19)-(24): psi~^T psi~ <= U^2 x~^T x~ for x_i, x^_i in the region |v| <= v_max."""
    rng = _rng(seed)
    drag = CubicDrag(k, v_max, state_dim=6, indices=(3, 4, 5))
    x = rng.uniform(-v_max, v_max, (n, 6))
    xh = rng.uniform(-v_max, v_max, (n, 6))
    psi_t = (drag(x) - drag(xh)).ravel()
    xt = (x - xh).ravel()
    assert _le(float(psi_t @ psi_t), drag.U**2 * float(xt @ xt))


def test_step1_fails_outside_region() -> None:
    """Step 1 needs the region: at v = 2, v^ = 1.5 > v_max = 1 the sector bound U = 3k fails."""
    drag = CubicDrag(1.0, 1.0)
    d_psi = float(drag(np.array([2.0]))[0] - drag(np.array([1.5]))[0])  # -(8 - 3.375)
    assert d_psi**2 > drag.U**2 * 0.5**2


# ------------------------------------------------------------------ step 2


@pytest.fixture(scope="module")
def auv_observer() -> tuple:
    """A certified solution (Gamma, L_ob, Q, eps) of (44)/(14) for the AUV plant at U = 0.45 (v_max = 1)."""
    d = synthesize_observer(AUV_A, AUV_C, AUV_H, 0.45)
    assert d.certificate.valid
    return d.Gamma, d.L_ob, d.Q, d.eps


@settings(max_examples=max(10, settings().max_examples))
@given(seed=seeds, n=st.integers(1, 4))
def test_step2_s_procedure(auv_observer: tuple, seed: int, n: int) -> None:
    """Step 2, eqs. (25)-(28): under (14), V_o' <= -sum x~_i^T Q x~_i along (13) (cubic drag, |v| <= 1)."""
    G, Lob, Q, eps = auv_observer
    rng = _rng(seed)
    drag = CubicDrag(0.15, 1.0, state_dim=6, indices=(3, 4, 5))
    x = rng.uniform(-1.0, 1.0, (n, 6))
    xh = rng.uniform(-1.0, 1.0, (n, 6))
    Ac = AUV_A - Lob @ AUV_C
    Vo_dot = 0.0
    bound = 0.0
    for i in range(n):
        xt = x[i] - xh[i]
        pt = drag(x[i]) - drag(xh[i])
        xt_dot = Ac @ xt + AUV_H @ pt  # eq. (12)
        Vo_dot += 2 * xt @ G @ xt_dot
        bound += -xt @ Q @ xt
    assert _le(Vo_dot, bound, float(np.abs(G).max()))
    # and the inequality is exactly Omega^T Xi Omega <= 0 plus the S-procedure term
    M = condition14_matrix(AUV_A, AUV_C, AUV_H, Lob, G, Q, eps, 0.45)
    assert np.linalg.eigvalsh(M)[-1] < 0


# ------------------------------------------------------------------ step 3


@given(adj=sc_graphs, seed=seeds)
def test_step3_closed_loop_and_Vs_derivative(adj: np.ndarray, seed: int) -> None:
    """Step 3, eqs. (10), (11), (30): s' from the observer loop and V_s' = 2 s^T (Ups (x) P) s' in the printed form."""
    rng = _rng(seed)
    L, zeta, Ups, Lhat, _ = _graph_data(adj)
    N, p = L.shape[0], 6
    drag = CubicDrag(0.15, 1.0, state_dim=p, indices=(3, 4, 5))
    A, B, H, C = AUV_A, AUV_B, AUV_H, AUV_C
    Lob = rng.standard_normal((p, 3))
    P = _spd(rng, p)
    mu = float(rng.uniform(0.01, 1.0))
    K = mu * B.T @ P
    xh = rng.uniform(-1, 1, (N, p))
    xt = rng.standard_normal((N, p))
    e = rng.standard_normal(N * p)
    Ip = np.eye(p)
    s = -np.kron(L, Ip) @ xh.ravel()
    # eq. (10) with u_i = K s_i(t_k) = K (s_i + e_i), eq. (9)
    s_tk = (s + e).reshape(N, p)
    xh_dot = np.array(
        [A @ xh[i] + H @ drag(xh[i]) + B @ K @ s_tk[i] + Lob @ C @ xt[i] for i in range(N)]
    ).ravel()
    s_dot_direct = -np.kron(L, Ip) @ xh_dot
    psi = np.concatenate([drag(xh[i]) for i in range(N)])
    # eq. (11) with the reconstructed minus signs and L (x) H (the scrape prints L (x) I)
    s_dot_11 = (
        (np.kron(np.eye(N), A) - np.kron(L, B @ K)) @ s
        - np.kron(L, B @ K) @ e
        - np.kron(L, Lob @ C) @ xt.ravel()
        - np.kron(L, H) @ psi
    )
    np.testing.assert_allclose(s_dot_11, s_dot_direct, atol=1e-9 * max(1.0, np.abs(s_dot_direct).max()))
    # eq. (30)
    Vs_dot = 2 * s @ np.kron(Ups, P) @ s_dot_direct
    Ahat = (P @ A + A.T @ P) / 2
    Bhat = P @ B @ B.T @ P
    eq30 = (
        s @ np.kron(Ups, 2 * Ahat) @ s
        - s @ np.kron(2 * Lhat, mu * Bhat) @ s
        - 2 * mu * s @ np.kron(Ups @ L, Bhat) @ e
        - 2 * s @ np.kron(Ups @ L, P @ Lob @ C) @ xt.ravel()
        - 2 * s @ np.kron(Ups @ L, P @ H) @ psi
    )
    assert eq30 == pytest.approx(Vs_dot, rel=1e-9, abs=1e-9)


# ------------------------------------------------------------------ step 4


@st.composite
def young_data(draw: st.DrawFn) -> tuple:
    adj = draw(sc_graphs)
    seed = draw(seeds)
    rng = _rng(seed)
    L, zeta, Ups, _, _ = _graph_data(adj)
    N = L.shape[0]
    p, q, r, m = draw(st.integers(1, 4)), draw(st.integers(1, 3)), draw(st.integers(1, 3)), draw(st.integers(1, 3))
    return dict(
        L=L, Ups=Ups, N=N, p=p, P=_spd(rng, p), B=rng.standard_normal((p, q)),
        H=rng.standard_normal((p, m)), Lob=rng.standard_normal((p, r)), C=rng.standard_normal((r, p)),
        mu=float(rng.uniform(0.01, 2.0)), s=rng.standard_normal(N * p), e=rng.standard_normal(N * p),
        xt=rng.standard_normal(N * p), psi=rng.standard_normal(N * m), m=m,
    )  # fmt: skip


@given(young_data())
def test_step4_young_31(d: dict) -> None:
    """Step 4, eq. (31): 2 s^T (Ups L (x) mu Bhat) e <= s^T (Ups L L^T Ups (x) mu^2 Bhat) s + e^T (I (x) Bhat) e."""
    Ups, L, P, B, mu, s, e = d["Ups"], d["L"], d["P"], d["B"], d["mu"], d["s"], d["e"]
    Bhat = P @ B @ B.T @ P
    lhs = 2 * s @ np.kron(Ups @ L, mu * Bhat) @ e
    t1 = s @ np.kron(Ups @ L @ L.T @ Ups, mu**2 * Bhat) @ s
    t2 = e @ np.kron(np.eye(d["N"]), Bhat) @ e
    assert _le(lhs, t1 + t2, t1, t2)


@given(young_data())
def test_step4_young_32(d: dict) -> None:
    """Step 4, eq. (32): 2 s^T (Ups L (x) P L_ob C) x~ <= s^T (Ups L L^T Ups (x) P L_ob C C^T L_ob^T P) s + x~^T x~."""
    Ups, L, P, Lob, C, s, xt = d["Ups"], d["L"], d["P"], d["Lob"], d["C"], d["s"], d["xt"]
    lhs = 2 * s @ np.kron(Ups @ L, P @ Lob @ C) @ xt
    # (L_ob C)(L_ob C)^T = L_ob C C^T L_ob^T as printed
    t1 = s @ np.kron(Ups @ L @ L.T @ Ups, P @ Lob @ C @ C.T @ Lob.T @ P) @ s
    t2 = xt @ xt
    assert _le(lhs, t1 + t2, t1, t2)


@given(young_data())
def test_step4_young_33(d: dict) -> None:
    """Step 4, eq. (33): 2 s^T (Ups L (x) P H) psi <= s^T (Ups^2 (x) P H H^T P) s + psi^T (L^T L (x) I) psi."""
    Ups, L, P, H, s, psi = d["Ups"], d["L"], d["P"], d["H"], d["s"], d["psi"]
    lhs = 2 * s @ np.kron(Ups @ L, P @ H) @ psi
    t1 = s @ np.kron(Ups @ Ups, P @ H @ H.T @ P) @ s
    t2 = psi @ np.kron(L.T @ L, np.eye(d["m"])) @ psi
    assert _le(lhs, t1 + t2, t1, t2)


@given(seed=seeds, n=st.integers(1, 5), k=st.integers(1, 4))
def test_step4_general_young(seed: int, n: int, k: int) -> None:
    """Step 4, the Young inequality behind (31)-(33): 2 a^T X b <= a^T X Y^-1 X^T a + b^T Y b for Y > 0."""
    rng = _rng(seed)
    a, b = rng.standard_normal(n), rng.standard_normal(k)
    X = rng.standard_normal((n, k))
    Y = _spd(rng, k)
    t1 = a @ X @ np.linalg.solve(Y, X.T @ a)
    t2 = b @ Y @ b
    assert _le(2 * a @ X @ b, t1 + t2, t1, t2)


# ------------------------------------------------------------------ step 5


def test_step5_eq35_false() -> None:
    """Step 5, eq. (35): psi^T (L^T L (x) I) psi <= U^2 sum ||s_i||^2 is FALSE (Lemma 2 witness, 3 agents)."""
    drag = CubicDrag(1.0, 1.0)  # U = 3
    xh = np.array([[0.0], [0.5], [-1.0]])
    adj = np.array([[0.0, 2.0, 1.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    b = stacked_coupling_bound(drag, adj, xh)
    assert b.printed_rhs == 0.0 and b.lhs > 0.5
    assert not b.printed_holds and b.corrected_holds


@given(adj=sc_graphs, seed=seeds)
def test_step5_eq35_corrected(adj: np.ndarray, seed: int) -> None:
    """Step 5 corrected: psi^T (L^T L (x) I) psi <= U^2 sum_i (sum_j a_ij ||x^_j - x^_i||)^2."""
    rng = _rng(seed)
    drag = CubicDrag(0.15, 1.0, state_dim=6, indices=(3, 4, 5))
    xh = rng.uniform(-1, 1, (adj.shape[0], 6))
    L = graphs.laplacian(adj)
    psi = np.concatenate([drag(x) for x in xh])
    lhs = psi @ np.kron(L.T @ L, np.eye(3)) @ psi
    b = stacked_coupling_bound(drag, adj, xh)
    assert b.lhs == pytest.approx(lhs, rel=1e-10, abs=1e-12)
    assert b.corrected_holds


# ------------------------------------------------------------------ step 6


@given(adj=sc_graphs, seed=seeds, p=st.integers(1, 3))
def test_step6_algebraic_connectivity(adj: np.ndarray, seed: int, p: int) -> None:
    """Step 6, eq. (36): s^T (Lhat (x) Bhat) s >= a(L) s^T (Ups (x) Bhat) s for s = -(L (x) I) x^ ((zeta^T (x) I) s = 0)."""
    rng = _rng(seed)
    L, zeta, Ups, Lhat, a = _graph_data(adj)
    N = L.shape[0]
    Bm = rng.standard_normal((p, p))
    Bhat = Bm @ Bm.T  # any PSD matrix, as P B B^T P
    s = -np.kron(L, np.eye(p)) @ rng.standard_normal(N * p)
    assert np.allclose(np.kron(zeta, np.eye(p)) @ s, 0.0, atol=1e-9 * max(1.0, np.abs(s).max()))
    lhs = s @ np.kron(Lhat, Bhat) @ s
    rhs = a * s @ np.kron(Ups, Bhat) @ s
    assert _le(rhs, lhs)


def test_step6_needs_zeta_orthogonality() -> None:
    """Step 6 fails for s = 1 (x) v, which violates (zeta^T (x) I) s = 0: Lhat 1 = 0 but a(L) zeta^T 1 > 0."""
    adj = np.array([[0, 1, 0], [0, 0, 1], [1, 0, 0]], dtype=float)
    L, zeta, Ups, Lhat, a = _graph_data(adj)
    s = np.ones(3)
    assert s @ Lhat @ s == pytest.approx(0.0, abs=1e-14)
    assert a * s @ Ups @ s > 0.5


# ------------------------------------------------------------------ step 7


@given(adj=sc_graphs)
def test_step7_zeta_bounds(adj: np.ndarray) -> None:
    """Step 7, eqs. (37)-(38): Ups L L^T Ups <= ||L||^2 Ups^2 <= zeta_M ||L||^2 Ups and Ups^2 <= zeta_M Ups."""
    L, zeta, Ups, _, _ = _graph_data(adj)
    nL2 = np.linalg.norm(L, 2) ** 2
    zM = zeta.max()
    scale = nL2 * zM
    for lo, hi in [
        (Ups @ L @ L.T @ Ups, nL2 * Ups @ Ups),
        (nL2 * Ups @ Ups, zM * nL2 * Ups),
        (Ups @ Ups, zM * Ups),
    ]:
        assert np.linalg.eigvalsh(hi - lo)[0] >= -RTOL * scale


@given(adj=sc_graphs, seed=seeds, p=st.integers(1, 3))
def test_step7_kronecker_bound_37(adj: np.ndarray, seed: int, p: int) -> None:
    """Step 7, eq. (37) term: Ups L L^T Ups (x) P L_ob C C^T L_ob^T P <= zeta_M Lambda (Ups (x) P^2)."""
    rng = _rng(seed)
    L, zeta, Ups, _, _ = _graph_data(adj)
    P = _spd(rng, p)
    LC = rng.standard_normal((p, p))
    Lam = np.linalg.norm(L, 2) ** 2 * np.linalg.norm(LC, 2) ** 2
    lo = np.kron(Ups @ L @ L.T @ Ups, P @ LC @ LC.T @ P)
    hi = zeta.max() * Lam * np.kron(Ups, P @ P)
    assert np.linalg.eigvalsh(hi - lo)[0] >= -RTOL * max(1.0, np.abs(hi).max())


# ------------------------------------------------------------------ step 8


@given(adj=sc_graphs, seed=seeds)
def test_step8_bracket_of_38_is_the_riccati_matrix_of_15(adj: np.ndarray, seed: int) -> None:
    """Step 8, eq. (39): the bracket of (38) is zeta_i times the left side of (15) (library condition15_matrix)."""
    from consensus_verify.synthesis.observer_consensus import ControllerLMIData, condition15_matrix

    rng = _rng(seed)
    L, zeta, _, _, a = _graph_data(adj)
    P = _spd(rng, 6)
    mu = float(rng.uniform(0.01, 1.0)) * 2 * a / (zeta.max() * np.linalg.norm(L, 2) ** 2)
    Lob = rng.standard_normal((6, 3))
    U = float(rng.uniform(0.0, 1.0))
    nL2 = np.linalg.norm(L, 2) ** 2
    Lam = nL2 * np.linalg.norm(Lob @ AUV_C, 2) ** 2
    kappa = 2 * mu * a - mu**2 * zeta.max() * nL2
    Bhat = P @ AUV_B @ AUV_B.T @ P
    Ahat = (P @ AUV_A + AUV_A.T @ P) / 2
    zM, zm = zeta.max(), zeta.min()
    bracket = (2 * Ahat - 2 * a * mu * Bhat + zM * nL2 * mu**2 * Bhat + zM * Lam * P @ P
               + zM * P @ AUV_H @ AUV_H.T @ P + U**2 / zm * np.eye(6))
    M15 = condition15_matrix(AUV_A, AUV_B, AUV_H, P, ControllerLMIData(kappa, zM, zm, Lam, U))
    np.testing.assert_allclose(bracket, M15, atol=1e-9 * max(1.0, np.abs(M15).max()))


# ------------------------------------------------------------------ step 9


def test_step9_needs_Q_above_identity(auv_observer: tuple) -> None:
    """Step 9, eq. (40): with Q = I/2 (14) still holds, but the library's Q > I check rejects it (and accepts 1.01 I)."""
    from consensus_verify.synthesis.observer_consensus import check_q_above_identity

    G, Lob, Q, eps = auv_observer
    Qs = 0.5 * np.eye(6)
    assert np.linalg.eigvalsh(condition14_matrix(AUV_A, AUV_C, AUV_H, Lob, G, Qs, eps, 0.45))[-1] < 0
    assert not check_q_above_identity(Qs).passed
    assert check_q_above_identity(1.01 * np.eye(6)).passed  # just past the boundary Q = I


# ------------------------------------------------------------------ step 10


@given(
    Bn=st.floats(0.1, 50.0),
    nu=st.floats(0.01, 0.99),
    beta=st.floats(0.01, 5.0),
    pi=st.floats(0.05, 5.0),
)
def test_step10_printed_41_drops_positive_term(Bn: float, nu: float, beta: float, pi: float) -> None:
    """Step 10, eq. (41): at an event of the library's rule (16), V' + h' exceeds the printed -beta h by (1 - nu) pi h."""
    import warnings

    from consensus_verify.triggering import DynamicTrigger, UnstatedConditionWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnstatedConditionWarning)
        c = DynamicTrigger(Bn, pi, beta, nu, 1.0).coefficients(1)
    h = np.array([1.0])
    e2 = np.array([pi / Bn])  # at the event: ||Bhat|| ||e||^2 = pi h (g = 0)
    assert abs(float(c.trigger_function(e2, h)[0])) <= 1e-12 * max(1.0, pi)
    w_dot = Bn * e2[0] + float(c.h_rate(e2, h)[0])  # (40) at s = 0, x~ = 0, plus h'
    assert w_dot == pytest.approx(-beta + (1 - nu) * pi, rel=1e-9, abs=1e-12)
    assert w_dot > -beta  # the printed (41) fails by (1 - nu) pi h > 0
    assert w_dot <= -(beta - (1 - nu) * pi) + 1e-12 * (1 + pi)  # the corrected (41) holds


def test_step10_decay_condition_boundary() -> None:
    """Step 10: the library's decay condition beta > (1 - nu) pi fails at beta = (1 - nu) pi - 1e-9 and holds just above."""
    import warnings

    from consensus_verify.triggering import DynamicTrigger, UnstatedConditionWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnstatedConditionWarning)
        below = DynamicTrigger(2.0, 1.0, 0.5 - 1e-9, 0.5, 1.0)
    above = DynamicTrigger(2.0, 1.0, 0.5 + 1e-9, 0.5, 1.0)
    assert not below.satisfies_decay_condition and above.satisfies_decay_condition


# ------------------------------------------------------------------ step 5, corrected constant


@given(adj=sc_graphs, seed=seeds)
def test_step5_corrected_35_with_c_psi(adj: np.ndarray, seed: int) -> None:
    """Corrected (35): psi^T (L^T L (x) I) psi <= (||L|| / sigma_zeta)^2 U^2 ||s||^2 in the slope-bound region."""
    from scipy.linalg import null_space

    rng = _rng(seed)
    L, zeta, _, _, _ = _graph_data(adj)
    sig = float(np.linalg.svd(L @ null_space(zeta[None, :]), compute_uv=False).min())
    c_psi = np.linalg.norm(L, 2) ** 2 / sig**2
    drag = CubicDrag(0.15, 1.1, state_dim=6, indices=(3, 4, 5))
    xh = rng.uniform(-1.1, 1.1, (adj.shape[0], 6))
    b = stacked_coupling_bound(drag, adj, xh)
    s = -(L @ xh)
    assert _le(b.lhs, c_psi * drag.U**2 * float((s * s).sum()))


def test_step5_c_psi_is_needed() -> None:
    """The printed constant 1 in place of c_psi fails on a strongly connected 3-agent graph (the claim's witness)."""
    drag = CubicDrag(0.15, 1.1, state_dim=6, indices=(3, 4, 5))
    adj = np.array([[0.0, 2.0, 1.0], [0.01, 0.0, 0.0], [0.01, 0.0, 0.0]])
    xh = np.zeros((3, 6))
    xh[:, 3] = [0.0, 0.5, -1.0]
    b = stacked_coupling_bound(drag, adj, xh)
    assert not b.printed_holds and b.lhs > 100 * b.printed_rhs
    L = graphs.laplacian(adj)
    z = graphs.left_null_vector(L, normalization="l2")
    from scipy.linalg import null_space

    sig = float(np.linalg.svd(L @ null_space(z[None, :]), compute_uv=False).min())
    s = -(L @ xh)
    assert b.lhs <= (np.linalg.norm(L, 2) / sig) ** 2 * drag.U**2 * float((s * s).sum())
