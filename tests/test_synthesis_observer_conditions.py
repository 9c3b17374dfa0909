"""Solver-free tests of consensus_verify.synthesis.observer_consensus.conditions (Arsal et al. (2024)).

Closed-form cases worked by hand (in the comments) pin the constants of Theorem 1 and the
blocks of (14)/(44)/(15)/(45); the error-message tests check that bad input is refused with a
message naming the offending argument (the project's rule).  The solver-driven synthesis is
tested in tests/test_synthesis_observer_consensus.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from consensus_verify import graphs
from consensus_verify.certificate import DEFAULT_MARGIN, Certificate
from consensus_verify.synthesis.observer_consensus import (
    ControllerLMIData,
    check_condition14,
    check_condition15,
    check_q_above_identity,
    check_theorem1,
    condition14_matrix,
    condition15_matrix,
    lmi44_matrix,
    lmi45_matrix,
    lmi45_schur_complement,
    theorem1_constants,
)

# Float round-off on O(1)-O(10) entries of these closed forms: a few ulps, so rel=1e-12.
REL = 1e-12

I3, Z3 = np.eye(3), np.zeros((3, 3))
DI_A = np.block([[Z3, I3], [Z3, Z3]])  # double integrator (the AUV model of the paper)
DI_B = np.vstack([Z3, I3])
DI_C = np.hstack([I3, Z3])

# A directed 2-node graph, row i = in-neighbours of i: a_12 = 1, a_21 = 2, so
# L = [[1, -1], [-2, 2]].  By hand: zeta^T L = 0 gives zeta_1 = 2 zeta_2, so the l2-normalised
# zeta = (2, 1)/sqrt 5 (zeta_M = 2/sqrt 5 != zeta_m = 1/sqrt 5).  a(L): Xi L = [[2, -2], [-2, 2]]/sqrt 5
# is symmetric, the only x with zeta^T x = 0 is x = (1, -2): x^T Lhat x = 18/sqrt 5,
# x^T Xi x = 6/sqrt 5, so a = 3.  L = (1, -2)^T (1, -1) has rank one: ||L||_2 = sqrt 5 sqrt 2.
L2 = np.array([[1.0, -1.0], [-2.0, 2.0]])
ZM2, ZMIN2, A2, NL2_SQ = 2 / math.sqrt(5), 1 / math.sqrt(5), 3.0, 10.0


def test_theorem1_constants_closed_form_directed_pair() -> None:
    """Every constant of Theorem 1 on the 2-node digraph above, against the hand computation:
    mu_bound = 2a/(zeta_M ||L||^2), kappa = 2 mu a - mu^2 zeta_M ||L||^2, kappa_opt = a^2/(zeta_M ||L||^2),
    and Lambda = ||L||^2 ||L_ob C||_2^2 with the SPECTRAL norm of L_ob C (rank 2 here:
    L_ob C = diag(2, 1), ||.||_2 = 2, while its Frobenius norm is sqrt 5)."""
    Lob, C = np.diag([2.0, 1.0]), np.eye(2)
    mu = 0.3
    c = theorem1_constants(L2, mu, Lob, C)
    np.testing.assert_allclose(c.zeta, [2 / math.sqrt(5), 1 / math.sqrt(5)], rtol=REL)
    assert c.zeta_max == pytest.approx(ZM2, rel=REL)
    assert c.zeta_min == pytest.approx(ZMIN2, rel=REL)
    assert c.a == pytest.approx(A2, rel=1e-10)  # a(L) from an eigen-solve: ~1e-15 relative
    assert c.norm_L == pytest.approx(math.sqrt(NL2_SQ), rel=REL)
    assert c.mu == mu
    assert c.mu_bound == pytest.approx(2 * A2 / (ZM2 * NL2_SQ), rel=1e-10)
    assert c.kappa == pytest.approx(2 * mu * A2 - mu**2 * ZM2 * NL2_SQ, rel=1e-10)
    assert c.kappa_opt == pytest.approx(A2**2 / (ZM2 * NL2_SQ), rel=1e-10)
    assert c.norm_LobC == pytest.approx(2.0, rel=REL)
    assert c.Lambda == pytest.approx(NL2_SQ * 4.0, rel=REL)
    assert c.a_source == "computed (Yu et al. 2010)"
    # the lmi_data view carries the same numbers, in ControllerLMIData's order
    d = c.lmi_data(0.7)
    assert (d.kappa, d.zeta_max, d.zeta_min, d.Lambda, d.U) == (
        c.kappa,
        c.zeta_max,
        c.zeta_min,
        c.Lambda,
        0.7,
    )


@pytest.mark.parametrize(
    "normalization, zeta",
    [("sum", [2 / 3, 1 / 3]), ("max", [1.0, 0.5]), ("l2", [2 / math.sqrt(5), 1 / math.sqrt(5)])],
)
def test_theorem1_constants_follow_the_normalisation(normalization: str, zeta: list[float]) -> None:
    """zeta -> c zeta scales zeta_M, zeta_m by c and mu_bound, kappa_opt by 1/c; a(L) is invariant."""
    c = theorem1_constants(L2, 0.1, np.eye(2), np.eye(2), normalization=normalization)  # type: ignore[arg-type]
    np.testing.assert_allclose(c.zeta, zeta, rtol=REL)
    assert (c.zeta_max, c.zeta_min) == pytest.approx((max(zeta), min(zeta)), rel=REL)
    assert c.a == pytest.approx(A2, rel=1e-10)
    assert c.mu_bound == pytest.approx(2 * A2 / (max(zeta) * NL2_SQ), rel=1e-10)


def test_theorem1_constants_given_a_and_mu_bound_edges() -> None:
    """A given a(L) replaces the computed one everywhere (bound and kappa); mu just inside the
    bound is accepted (kappa > 0, tiny), mu at the bound is refused naming mu."""
    Lob, C = np.eye(2), np.eye(2)
    c = theorem1_constants(L2, 0.1, Lob, C, a=1.5)
    assert c.a == 1.5 and c.a_source == "given"
    bound = 2 * 1.5 / (ZM2 * NL2_SQ)
    assert c.mu_bound == pytest.approx(bound, rel=REL)
    assert c.kappa == pytest.approx(2 * 0.1 * 1.5 - 0.01 * ZM2 * NL2_SQ, rel=1e-10)
    inside = theorem1_constants(L2, bound * (1 - 1e-9), Lob, C, a=1.5)
    assert 0 < inside.kappa < 1e-8  # kappa = mu zeta_M ||L||^2 (bound - mu): ~ 1e-9 bound * 3
    with pytest.raises(ValueError, match="^mu = .* lies outside"):
        theorem1_constants(L2, bound * (1 + 1e-9), Lob, C, a=1.5)


def test_check_theorem1_kappa_is_flagged_not_enclosed() -> None:
    """The 'kappa > 0' scalar carries a 'not-enclosed' verification whose reason says why: the
    graph constants are floating-point values (a consumer of the rigorous report must see this)."""
    L = graphs.laplacian(np.ones((3, 3)) - np.eye(3))
    Lob = np.vstack([0.05 * I3, 0.05**2 / 4 * I3])
    cert = check_theorem1(
        DI_A, DI_B, DI_C, DI_B, laplacian=L, mu=0.2, U=1e-4, L_ob=Lob, Gamma=np.eye(6),
        Q=2 * np.eye(6), eps=1.0, P=np.eye(6), theta=0.1,
    )  # fmt: skip
    (kap,) = [s for s in cert.scalars if s[0] == "kappa > 0"]
    v = kap.verification
    assert v.status == "not-enclosed" and v.margin is None and v.method == "" and not v.verified
    assert v.reason.startswith("kappa = 2 mu a - mu^2 zeta_M ||L||^2")
    assert "no enclosure of a(L), ||L||" in v.reason
    assert v.reason.endswith("(15) is proved for the computed constants only")


def test_condition14_matrix_closed_form() -> None:
    """(14) on a 1-state, 1-output, 1-disturbance case by hand: A = 1, C = 2, L_ob = 3 (A_c = -5),
    Gamma = 2, H = 0.5, Q = 4, eps = 3, U = 0.5:
    top = 2 Gamma A_c + eps U^2 + Q = -20 + 0.75 + 4 = -15.25, off-diagonal Gamma H = 1, corner -eps."""
    M = condition14_matrix([[1.0]], [[2.0]], [[0.5]], [[3.0]], [[2.0]], [[4.0]], 3.0, 0.5)
    np.testing.assert_allclose(M, [[-15.25, 1.0], [1.0, -3.0]], rtol=REL)
    # (44) at Y = Gamma L_ob = 6 is the same matrix
    M44 = lmi44_matrix([[1.0]], [[2.0]], [[0.5]], [[2.0]], [[6.0]], [[4.0]], 3.0, 0.5)
    np.testing.assert_allclose(M44, M, rtol=REL)


def test_condition15_and_lmi45_closed_form() -> None:
    """(15) and both layouts of (45) on a scalar case by hand: A = 1, B = 2, H = 0.5, P = 2 (S = 0.5),
    kappa = 3, zeta_M = 0.8, zeta_m = 0.4, Lambda = 0.25, U = 0.6:
    LHS(15) = 2 A P - kappa B^2 P^2 + zeta_M Lambda P^2 + zeta_M H^2 P^2 + U^2/zeta_m
            = 4 - 48 + 0.8 + 0.8 + 0.9 = -41.5."""
    d = ControllerLMIData(kappa=3.0, zeta_max=0.8, zeta_min=0.4, Lambda=0.25, U=0.6)
    A, B, H = [[1.0]], [[2.0]], [[0.5]]
    np.testing.assert_allclose(condition15_matrix(A, B, H, [[2.0]], d), [[-41.5]], rtol=REL)
    # Phi = 2 A S - kappa B^2 + zeta_M Lambda = 1 - 12 + 0.2 = -10.8 (S = 0.5), thetabar = 4
    phi = -10.8
    cong = lmi45_matrix(A, B, H, [[0.5]], 4.0, d)
    np.testing.assert_allclose(
        cong,
        [[phi, 0.4, 0.3, 0.5], [0.4, -0.8, 0, 0], [0.3, 0, -0.4, 0], [0.5, 0, 0, -4.0]],
        rtol=REL,
    )
    printed = lmi45_matrix(A, B, H, [[0.5]], 4.0, d, form="printed")
    np.testing.assert_allclose(
        printed,
        [[phi, 0.4, 0.6, 0.5], [0.4, -1.0, 0, 0], [0.6, 0, -0.4, 0], [0.5, 0, 0, -4.0]],
        rtol=REL,
    )
    # Schur complements: congruence Phi + zeta_M H^2 + U^2/zeta_m S^2 + S^2/thetabar
    #   = -10.8 + 0.2 + 0.225 + 0.0625; printed Phi + zeta_M^2 H^2 + U^2/zeta_m + S^2/thetabar
    #   = -10.8 + 0.16 + 0.9 + 0.0625.  And S (LHS(15) + theta I) S = 0.25 (-41.5 + 0.25).
    sc = lmi45_schur_complement(A, B, H, [[0.5]], 4.0, d)
    assert sc[0, 0] == pytest.approx(-10.8 + 0.2 + 0.225 + 0.0625, rel=REL)
    assert sc[0, 0] == pytest.approx(0.25 * (-41.5 + 0.25), rel=REL)
    sp = lmi45_schur_complement(A, B, H, [[0.5]], 4.0, d, form="printed")
    assert sp[0, 0] == pytest.approx(-10.8 + 0.16 + 0.9 + 0.0625, rel=REL)


def test_condition_matrices_name_their_bad_arguments() -> None:
    """Each matrix/scalar argument of the (14)/(45) helpers is named when it is bad."""
    args14 = dict(
        A=DI_A, C=DI_C, H=DI_B, L_ob=np.ones((6, 3)), Gamma=np.eye(6), Q=np.eye(6), eps=1.0, U=0.1
    )
    with pytest.raises(ValueError, match="^Q must be 6x6"):
        condition14_matrix(**(args14 | {"Q": np.eye(5)}))
    with pytest.raises(ValueError, match="^U must be >= 0"):
        condition14_matrix(**(args14 | {"U": -0.1}))
    with pytest.raises(ValueError, match="^eps must be finite"):
        condition14_matrix(**(args14 | {"eps": float("inf")}))
    with pytest.raises(ValueError, match="^eps must be finite"):
        lmi44_matrix(DI_A, DI_C, DI_B, np.eye(6), np.ones((6, 3)), np.eye(6), float("inf"), 0.1)
    d = ControllerLMIData(kappa=1.0, zeta_max=0.5, zeta_min=0.3, Lambda=0.1, U=0.2)
    with pytest.raises(ValueError, match="^theta_bar must be finite"):
        lmi45_matrix(DI_A, DI_B, DI_B, np.eye(6), float("nan"), d)
    with pytest.raises(ValueError, match="^theta_bar must be > 0"):
        lmi45_schur_complement(DI_A, DI_B, DI_B, np.eye(6), 0.0, d)
    with pytest.raises(ValueError, match="^S must be 6x6"):
        lmi45_schur_complement(DI_A, DI_B, DI_B, np.eye(5), 1.0, d)
    with pytest.raises(ValueError, match="^form must be one of"):
        lmi45_schur_complement(DI_A, DI_B, DI_B, np.eye(6), 1.0, d, form="paper")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="^kappa must be finite"):
        ControllerLMIData(kappa=float("nan"), zeta_max=0.5, zeta_min=0.3, Lambda=0.1, U=0.2)


def test_controller_data_boundaries() -> None:
    """zeta_min = zeta_max is allowed (an undirected graph), Lambda = U = 0 are allowed
    (L_ob C = 0, linear agents); zeta_min just above zeta_max is refused with both values."""
    ControllerLMIData(kappa=-1.0, zeta_max=0.5, zeta_min=0.5, Lambda=0.0, U=0.0)
    with pytest.raises(ValueError, match=r"^zeta_min = 0\.5000001 > zeta_max = 0\.5$"):
        ControllerLMIData(kappa=1.0, zeta_max=0.5, zeta_min=0.5000001, Lambda=0.0, U=0.0)


def test_check_condition14_and_15_list_their_checks() -> None:
    """The certificates list exactly the stated checks, in order, for a passing input; the
    margins of the side conditions are the smallest eigenvalues of the given matrices."""
    A, C, H = -np.eye(2), np.eye(2), 0.1 * np.eye(2)
    G, Q = np.diag([1.0, 2.0]), np.diag([1.5, 3.0])
    c14 = check_condition14(A, C, H, np.zeros((2, 2)), G, Q, 1.0, 0.1)
    assert [x.name for x in c14.checks] == [
        "(14)", "Gamma > 0", "Q > 0", "Q - I > 0 (unstated in Thm 1; needed by proof step (40))",
    ]  # fmt: skip
    assert [x.margin for x in c14.checks[1:]] == pytest.approx([1.0, 1.5, 0.5], rel=REL)
    assert [tuple(s) for s in c14.scalars] == [("eps > 0", 1.0, 0.0, True)]
    assert c14.valid
    d = ControllerLMIData(kappa=0.0, zeta_max=0.5, zeta_min=0.25, Lambda=0.0, U=0.5)
    P = np.diag([0.5, 1.0])
    c15 = check_condition15(-3.0 * np.eye(2), np.eye(2), np.zeros((2, 1)), P, 0.25, d)
    # LHS = -6 P + U^2/zeta_m I = diag(-3 + 1, -6 + 1); + theta I: diag(-1.75, -4.75)
    assert [x.name for x in c15.checks] == ["(15) LHS + theta I", "P > 0"]
    assert [x.margin for x in c15.checks] == pytest.approx([1.75, 0.5], rel=REL)
    assert [tuple(s) for s in c15.scalars] == [("theta > 0", 0.25, 0.0, True)]


def test_check_theorem1_uses_the_given_a() -> None:
    """check_theorem1 passes a given a(L) on: the recorded kappa is 2 mu a - mu^2 zeta_M ||L||^2 with
    that a (K3: zeta_M = 1/sqrt 3, ||L||_2 = 3; computed a = 3, given 1.5), and mu is checked
    against the bound 2a/(zeta_M ||L||^2) of the given a (0.577 for a = 1.5, 1.155 for a = 3)."""
    L = graphs.laplacian(np.ones((3, 3)) - np.eye(3))
    Lob = np.vstack([0.05 * I3, 0.05**2 / 4 * I3])
    kw = dict(U=1e-4, L_ob=Lob, Gamma=np.eye(6), Q=2 * np.eye(6), eps=1.0, P=np.eye(6), theta=0.1)
    cert = check_theorem1(DI_A, DI_B, DI_C, DI_B, laplacian=L, mu=0.2, a=1.5, **kw)
    (kap,) = [s for s in cert.scalars if s[0] == "kappa > 0"]
    assert kap[1] == pytest.approx(2 * 0.2 * 1.5 - 0.04 * 9 / math.sqrt(3), rel=1e-10)
    check_theorem1(DI_A, DI_B, DI_C, DI_B, laplacian=L, mu=0.7, **kw)  # inside the bound of a = 3
    with pytest.raises(ValueError, match="^mu = 0.7 lies outside"):
        check_theorem1(DI_A, DI_B, DI_C, DI_B, laplacian=L, mu=0.7, a=1.5, **kw)


def test_check_condition14_reads_integer_gamma_and_q_as_float() -> None:
    """Gamma, Q given as int8 (100 I) are read as floats for the side checks: in int8 the
    symmetrisation 100 + 100 would wrap to -56 and report Gamma, Q indefinite.
    By hand (A_c = -3 I, H = 0.1 I, eps = 1, U = 0.1): top = -600 + 0.01 + 100, so (14) holds."""
    G8 = np.diag([100, 100]).astype(np.int8)
    c = check_condition14(
        -3.0 * np.eye(2), np.eye(2), 0.1 * np.eye(2), np.zeros((2, 2)), G8, G8, 1.0, 0.1
    )
    assert c.valid, c.failures()
    m = {x.name: x.margin for x in c.checks}
    assert (m["Gamma > 0"], m["Q > 0"]) == (100.0, 100.0)


def test_laplacian_and_q_errors_state_the_rule() -> None:
    """A refused Laplacian is told the rule it breaks (L = D - A), and the stand-alone Q > I check
    names Q when it is not square."""
    L = graphs.laplacian(np.ones((3, 3)) - np.eye(3))
    Lob, C = np.eye(2), np.eye(2)
    with pytest.raises(
        ValueError, match=r"^laplacian must have nonpositive off-diagonal entries \(L = D - A\)$"
    ):
        theorem1_constants(-L, 0.1, Lob, C)
    with pytest.raises(ValueError, match=r"^laplacian must have zero row sums \(L = D - A\)$"):
        theorem1_constants(L + np.eye(3), 0.1, Lob, C)
    with pytest.raises(ValueError, match="^laplacian must be square"):
        theorem1_constants(np.ones((2, 3)), 0.1, Lob, C)
    with pytest.raises(
        ValueError,
        match=r"^the graph is not strongly connected: Arsal et al\. \(2024\) Theorem 1 needs "
        r"Assumption 2 \(a positive left null vector zeta of L\)$",
    ):
        theorem1_constants(graphs.laplacian(np.array([[0, 0], [1, 0]], dtype=float)), 0.1, Lob, C)
    with pytest.raises(ValueError, match="^Q must be square"):
        check_q_above_identity(np.ones((2, 3)))
    # Q = (1 + 2 tol) I passes with margin 2 tol, Q = (1 + tol/2) I fails (default tol)
    assert check_q_above_identity((1 + 2 * DEFAULT_MARGIN) * np.eye(2)).passed
    assert not check_q_above_identity((1 + DEFAULT_MARGIN / 2) * np.eye(2)).passed


def test_row_sum_tolerance_scales_with_the_entries() -> None:
    """The zero-row-sum check allows 1e-12 x max(1, max |L_ij|): for L = 1000 x (K3 Laplacian)
    (entries up to 2000, tolerance 2e-9) a row sum of 1e-9 is accepted and 3e-9 refused."""
    L = 1000.0 * graphs.laplacian(np.ones((3, 3)) - np.eye(3))
    Lob, C = np.eye(2), np.eye(2)
    ok = L.copy()
    ok[0, 0] += 1e-9
    theorem1_constants(ok, 1e-4, Lob, C)
    bad = L.copy()
    bad[0, 0] += 3e-9
    with pytest.raises(ValueError, match="^laplacian must have zero row sums"):
        theorem1_constants(bad, 1e-4, Lob, C)


def test_check_theorem1_passes_the_normalisation_and_states_the_mu_range() -> None:
    """check_theorem1 uses the requested zeta normalisation (kappa scales as 1/c under zeta -> c zeta:
    on K3 'sum' gives zeta_M = 1/3, 'l2' 1/sqrt 3); a mu outside the range is refused with the
    paper's condition spelled out at the end of the message."""
    L = graphs.laplacian(np.ones((3, 3)) - np.eye(3))
    Lob = np.vstack([0.05 * I3, 0.05**2 / 4 * I3])
    kw = dict(U=1e-4, L_ob=Lob, Gamma=np.eye(6), Q=2 * np.eye(6), eps=1.0, P=np.eye(6), theta=0.1)
    cert = check_theorem1(DI_A, DI_B, DI_C, DI_B, laplacian=L, mu=0.2, normalization="sum", **kw)
    (kap,) = [s for s in cert.scalars if s[0] == "kappa > 0"]
    assert kap[1] == pytest.approx(2 * 0.2 * 3.0 - 0.04 * 9 / 3.0, rel=1e-10)  # a = 3, ||L||^2 = 9
    with pytest.raises(
        ValueError,
        match=r"^mu = 5\.0 lies outside \(0\.0, [0-9.e+-]+\) "
        r"\(Arsal et al\. \(2024\) Thm 1 needs 0 < mu < 2 a\(L\) / \(zeta_M \|\|L\|\|\^2\)\)$",
    ):
        check_theorem1(DI_A, DI_B, DI_C, DI_B, laplacian=L, mu=5.0, **kw)


def _failing(cert: Certificate) -> list[str]:
    return [c.name for c in cert.checks if not c.passed] + [s[0] for s in cert.scalars if not s[3]]


@pytest.mark.parametrize("rel, ok", [(1 + 1e-3, True), (1 - 1e-3, False)])
def test_q_positive_uses_the_given_tolerance(rel: float, ok: bool) -> None:
    """'Q > 0' is decided with the caller's tol (1e-3 here, far above the default 1e-7): Q's smallest
    eigenvalue at tol (1 +- 1e-3) on a coordinate where (14) has room (A_c = -2 I, U = 0)."""
    tol = 1e-3
    A, C, H = -2.0 * np.eye(2), np.eye(2), 0.1 * np.eye(2)
    Q = np.diag([1.5, tol * rel])
    cert = check_condition14(
        A, C, H, np.zeros((2, 2)), np.eye(2), Q, 1.0, 0.0, require_q_above_identity=False, tol=tol
    )
    assert {c.name: c.margin for c in cert.checks}["Q > 0"] == pytest.approx(tol * rel, rel=1e-12)
    assert _failing(cert) == ([] if ok else ["Q > 0"])


def test_side_checks_are_proved_rigorously_with_their_shift() -> None:
    """The rigorous verifier encloses each side condition with its own matrix: Q > I is enclosed as
    Q - I (shift 1), so Q = 0.5 I is disproved and Q = 2 I proved with margin 1; Gamma > 0, Q > 0,
    P > 0 and (14), (15) of a valid certificate are all proved with margins equal to the float ones
    (exact small data: the enclosures are a few ulps wide)."""
    for q, status, margin in [(0.5, "disproved", -0.5), (2.0, "proved", 1.0)]:
        c = Certificate()
        c.add(check_q_above_identity(q * np.eye(2)))
        v = c.check_verification(0)
        assert v.status == status
        assert v.margin == pytest.approx(margin, abs=1e-12)
    A, C, H = -np.eye(2), np.eye(2), 0.1 * np.eye(2)
    c14 = check_condition14(
        A, C, H, np.zeros((2, 2)), np.diag([1.0, 2.0]), np.diag([1.5, 3.0]), 1.0, 0.1
    )
    d = ControllerLMIData(kappa=0.0, zeta_max=0.5, zeta_min=0.25, Lambda=0.0, U=0.5)
    c15 = check_condition15(
        -3.0 * np.eye(2), np.eye(2), np.zeros((2, 1)), np.diag([0.5, 1.0]), 0.25, d
    )
    for cert in (c14, c15):
        assert cert.valid
        for i, chk in enumerate(cert.checks):
            v = cert.check_verification(i)
            assert v.status == "proved", (chk.name, v)
            assert v.margin == pytest.approx(chk.margin, abs=1e-12), chk.name


@pytest.mark.parametrize("rel, ok", [(1 + 1e-3, True), (1 - 1e-3, False)])
def test_p_positive_uses_the_given_tolerance(rel: float, ok: bool) -> None:
    """'P > 0' is decided with the caller's tol (1e-3): A = -3 I, kappa = Lambda = U = 0, H = 0 give
    LHS(15) = -6 P, so with P = diag(1, tol rel) and theta = 1e-4 the (15) margin is
    6 tol rel - 1e-4 > tol, and P's smallest eigenvalue tol (1 +- 1e-3) decides alone."""
    tol = 1e-3
    d = ControllerLMIData(kappa=0.0, zeta_max=0.5, zeta_min=0.25, Lambda=0.0, U=0.0)
    P = np.diag([1.0, tol * rel])
    cert = check_condition15(-3.0 * np.eye(2), np.eye(2), np.zeros((2, 1)), P, 1e-4, d, tol=tol)
    m = {c.name: c.margin for c in cert.checks}
    assert m["P > 0"] == pytest.approx(tol * rel, rel=1e-12)
    assert m["(15) LHS + theta I"] == pytest.approx(6 * tol * rel - 1e-4, rel=1e-9)
    assert _failing(cert) == ([] if ok else ["P > 0"])
