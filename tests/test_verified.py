"""Tests of consensus_verify.verified (issue 13): enclosures, the verified definiteness test, certificates.

* interval arithmetic: every result contains the exact one (exact rationals or
  60-digit decimals as the reference);
* the verified Cholesky test against the exact rational oracle (LDL^T), on matrices
  built to sit within ~1e-12 of singular (where float eigenvalues get the sign
  wrong -- shown to happen in the family), and on well-conditioned ones (always
  proved); just inside / just outside singular;
* certificates: ``as_record``, ``proved`` only when every item is verified;
* the papers' certify functions (Fan et al.'s sampled-data certificate, Arsal et
  al.'s (14), Lemma 2): proved where the float certificate holds with margin, the
  rigorous margins within rounding of the float ones, and not proved for a gain that
  fails.
"""

from __future__ import annotations

import decimal
import math
from decimal import Decimal
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from consensus_verify.certificate import Certificate, Verification, check_definite, exact_comparison
from consensus_verify.verified import (
    IMat,
    Iv,
    exact_is_positive_definite,
    exact_ldl_pivots,
    expm_enclosure,
    iv_exp,
    iv_log,
    iv_phi,
    verify_negative_definite,
    verify_positive_definite,
)
from consensus_verify.verified.intervals import gamma, mm_up

decimal.getcontext().prec = 60


# ---------------------------------------------------------------------------------------------
# exact references
# ---------------------------------------------------------------------------------------------


def _frac(A: np.ndarray) -> list[list[Fraction]]:
    return [[Fraction(float(x)) for x in row] for row in np.atleast_2d(A)]


def _fmatmul(X: list[list[Fraction]], Y: list[list[Fraction]]) -> list[list[Fraction]]:
    return [[sum((X[i][k] * Y[k][j] for k in range(len(Y))), Fraction(0)) for j in range(len(Y[0]))]
            for i in range(len(X))]


def _contains_exact(E: IMat, exact: list[list[Fraction]]) -> bool:
    for i, row in enumerate(exact):
        for j, v in enumerate(row):
            if abs(v - Fraction(float(E.mid[i, j]))) > Fraction(float(E.rad[i, j])):
                return False
    return True


def _dec_expm(M: np.ndarray, terms: int = 60) -> list[list[Decimal]]:
    """``e^M`` in 60-digit decimals (Taylor series; ``||M|| <= 2``: the tail is < 1e-55)."""
    n = M.shape[0]
    Md = [[Decimal(float(x)) for x in row] for row in M]
    term = [[Decimal(int(i == j)) for j in range(n)] for i in range(n)]
    out = [row[:] for row in term]
    for k in range(1, terms):
        term = [[sum((term[i][m] * Md[m][j] for m in range(n)), Decimal(0)) / k for j in range(n)] for i in range(n)]
        out = [[out[i][j] + term[i][j] for j in range(n)] for i in range(n)]
    return out


# ---------------------------------------------------------------------------------------------
# interval arithmetic
# ---------------------------------------------------------------------------------------------

_small = st.floats(-4.0, 4.0, allow_nan=False, allow_infinity=False)


@settings(max_examples=30)
@given(
    st.integers(1, 4), st.integers(1, 4), st.integers(1, 4), st.integers(0, 2**31 - 1),
    st.sampled_from([0.0, 1e-12, 1e-3]),
)
def test_imat_product_and_sum_enclose_every_member(r: int, k: int, c: int, seed: int, width: float) -> None:
    """``A @ B`` and ``A + B`` of enclosures contain the exact product/sum of corner members (exact rationals)."""
    rng = np.random.default_rng(seed)
    A = IMat(rng.standard_normal((r, k)), width * rng.random((r, k)))
    B = IMat(rng.standard_normal((k, c)), width * rng.random((k, c)))
    AB = A @ B
    C = IMat(rng.standard_normal((r, k)), width * rng.random((r, k)))
    S = A + C
    for _ in range(3):
        sa = rng.choice([-1, 1], size=(r, k))
        sb = rng.choice([-1, 1], size=(k, c))
        sc = rng.choice([-1, 1], size=(r, k))
        Ax = [[Fraction(float(A.mid[i, j])) + int(sa[i, j]) * Fraction(float(A.rad[i, j])) for j in range(k)]
              for i in range(r)]
        Bx = [[Fraction(float(B.mid[i, j])) + int(sb[i, j]) * Fraction(float(B.rad[i, j])) for j in range(c)]
              for i in range(k)]
        Cx = [[Fraction(float(C.mid[i, j])) + int(sc[i, j]) * Fraction(float(C.rad[i, j])) for j in range(k)]
              for i in range(r)]
        assert _contains_exact(AB, _fmatmul(Ax, Bx))
        assert _contains_exact(S, [[Ax[i][j] + Cx[i][j] for j in range(k)] for i in range(r)])


def test_float_product_error_bound_is_rigorous_on_cancellation() -> None:
    """``|fl(XY) - XY| <= gamma_k |X||Y|``: the product bound on a catastrophic cancellation (exact check)."""
    X = np.array([[1.0, 1e-16, -1.0]])
    Y = np.array([[1.0], [1.0], [1.0]])
    P = IMat(X) @ Y
    assert _contains_exact(P, _fmatmul(_frac(X), _frac(Y)))
    up = mm_up(np.abs(X), np.abs(Y))
    assert Fraction(float(up[0, 0])) >= sum(abs(Fraction(float(x))) for x in X.ravel())
    assert gamma(3) >= 3 * 2.0**-53


def test_expm_enclosure_of_a_nilpotent_matrix_is_exact_enough() -> None:
    """``e^N = I + N + N^2/2`` for ``N^3 = 0`` (exact rationals): contained, with a tiny radius."""
    N = np.array([[0.0, 0.3, -1.7], [0.0, 0.0, 2.5], [0.0, 0.0, 0.0]])
    E = expm_enclosure(IMat(N))
    F = _frac(N)
    N2 = _fmatmul(F, F)
    exact = [[Fraction(int(i == j)) + F[i][j] + N2[i][j] / 2 for j in range(3)] for i in range(3)]
    assert _contains_exact(E, exact)
    assert E.width() < 1e-13  # six squarings (||N|| ~ 3.1 scaled to <= 1/8)


@settings(max_examples=15)
@given(st.integers(1, 4), st.integers(0, 2**31 - 1), st.floats(0.01, 2.0))
def test_expm_enclosure_contains_the_exponential(n: int, seed: int, nrm: float) -> None:
    """Random ``M`` with ``||M||_2 = nrm``: the 60-digit exponential lies in the enclosure, radius ~1e-14."""
    rng = np.random.default_rng(seed)
    M = rng.standard_normal((n, n))
    M *= nrm / max(float(np.linalg.norm(M, 2)), 1e-300)
    E = expm_enclosure(IMat(M))
    ref = _dec_expm(M)
    for i in range(n):
        for j in range(n):
            assert abs(ref[i][j] - Decimal(float(E.mid[i, j]))) <= Decimal(float(E.rad[i, j]))
    assert E.width() < 1e-12


def test_expm_enclosure_of_an_interval_step() -> None:
    """``exp(h M)`` for every ``h`` in ``[0.3 - 1e-9, 0.3 + 1e-9]``: both ends inside, width ~ ``||M|| 1e-9``."""
    M = np.array([[-1.6, 0.0, 1.0], [0.0, -1.0, 0.5], [0.0, 0.0, 0.0]])
    E = expm_enclosure(IMat(M[None]).scale_each(np.array([0.3 - 1e-9]), np.array([0.3 + 1e-9])))[0]
    for h in (0.3 - 1e-9, 0.3 + 1e-9):
        ref = _dec_expm(M * h)  # M*h rounds: a member within ~1e-17 of the exact one, far inside
        for i in range(3):
            for j in range(3):
                assert abs(ref[i][j] - Decimal(float(E.mid[i, j]))) <= Decimal(float(E.rad[i, j]))
    assert 1e-10 < E.width() < 1e-8


@pytest.mark.parametrize("x", [1e-8, 0.37, 1.0, 1.0 + 2**-40, 2.0, 3.5, 1e5, 7e-200])
def test_iv_log_exp_contain_the_60_digit_values(x: float) -> None:
    lg = iv_log(x)
    assert Decimal(lg.lo) <= Decimal(x).ln() <= Decimal(lg.hi)
    assert lg.hi - lg.lo <= 1e-13 * max(1.0, abs(math.log(x)))
    if abs(x) < 50:
        ex = iv_exp(x)
        assert Decimal(ex.lo) <= Decimal(x).exp() <= Decimal(ex.hi)


@pytest.mark.parametrize(("lam", "h"), [(-1.6, 0.01), (0.0, 0.3), (2.0, 1e-12), (-5.0, 2.0), (1e-9, 0.5)])
def test_iv_phi_contains_the_60_digit_value(lam: float, h: float) -> None:
    ph = iv_phi(lam, h)
    ref = Decimal(h) if lam == 0 else ((Decimal(lam) * Decimal(h)).exp() - 1) / Decimal(lam)
    assert Decimal(ph.lo) <= ref <= Decimal(ph.hi)
    assert ph.hi - ph.lo <= 1e-14 * abs(float(ref))


def test_interval_refuses_empty_and_zero_division() -> None:
    with pytest.raises(ValueError, match="empty"):
        Iv(1.0, 0.0)
    with pytest.raises(ZeroDivisionError):
        Iv(-1.0, 1.0).inv()
    with pytest.raises(ValueError, match="negative"):
        IMat(np.eye(2), -np.eye(2))
    with pytest.raises(ValueError, match="NaN"):
        IMat([[np.nan]])


# ---------------------------------------------------------------------------------------------
# the verified definiteness test against the exact oracle
# ---------------------------------------------------------------------------------------------


def test_exact_oracle_on_known_matrices() -> None:
    assert exact_is_positive_definite(np.eye(3))
    assert not exact_is_positive_definite(np.array([[1.0, 1.0], [1.0, 1.0]]))  # singular
    assert not exact_is_positive_definite(np.array([[1.0, 2.0], [2.0, 1.0]]))  # indefinite
    # leading minors 1, 2^-60: the pivots are exact rationals
    assert exact_ldl_pivots(np.array([[1.0, 1.0], [1.0, 1.0 + 2**-52]]))[-1] == Fraction(1, 2**52)
    with pytest.raises(ValueError, match="symmetric"):
        exact_ldl_pivots(np.array([[1.0, 2.0], [0.0, 1.0]]))


@st.composite
def near_singular(draw: st.DrawFn) -> np.ndarray:
    """``B B^T`` (integer, rank n-1, exactly singular) plus ``+-10^e ||.|| I`` with ``e`` in [-17, -11].

    The shift is rounded into the diagonal (or lost entirely), so the float matrix sits
    within ~1e-11 (relative) of singular on either side; the oracle decides which.
    """
    n = draw(st.integers(2, 6))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    B = rng.integers(-4, 5, (n, n - 1)).astype(float)
    A0 = B @ B.T
    e = draw(st.floats(-17.0, -11.0))
    sign = draw(st.sampled_from([-1.0, 1.0]))
    return np.asarray(A0 + sign * 10.0**e * max(float(np.abs(A0).max()), 1.0) * np.eye(n))


@st.composite
def near_singular_rotated(draw: st.DrawFn) -> np.ndarray:
    """``Q diag(lambda) Q^T`` in floating point with ``lambda_min = +-10^e``, ``e`` in [-16, -12]."""
    n = draw(st.integers(2, 5))
    rng = np.random.default_rng(draw(st.integers(0, 2**31 - 1)))
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    lam = rng.uniform(0.5, 2.0, n)
    lam[0] = draw(st.sampled_from([-1.0, 1.0])) * 10.0 ** draw(st.floats(-16.0, -12.0))
    A = (Q * lam) @ Q.T
    return np.asarray(0.5 * (A + A.T))


@pytest.mark.properties
@settings(max_examples=300)
@given(st.one_of(near_singular(), near_singular_rotated()))
def test_verified_never_proves_a_matrix_the_oracle_finds_not_definite(A: np.ndarray) -> None:
    """The soundness property: "proved" => exactly PD; "disproved" => exactly not PD."""
    exact = exact_is_positive_definite(A)
    # one matrix (scalar Cholesky) and a stack of three (the vectorised one used for delay grids)
    stacked = verify_positive_definite(np.stack([A, 2.0 * A, A]))
    for res in [verify_positive_definite(A)[0], *stacked]:
        if res.status == "proved":
            assert exact, (A, res)
        if res.status == "disproved":
            assert not exact, (A, res)


def test_the_near_singular_family_fools_float_eigenvalues() -> None:
    """The family is meaningful: float eigenvalues give the wrong sign on many members; the verified test never does."""
    rng = np.random.default_rng(0)
    wrong = 0
    for _ in range(400):
        n = int(rng.integers(3, 7))
        B = rng.integers(-4, 5, (n, n - 1)).astype(float)
        A0 = B @ B.T
        A = A0 + rng.choice([-1.0, 1.0]) * 10.0 ** rng.uniform(-17, -14) * np.abs(A0).max() * np.eye(n)
        exact = exact_is_positive_definite(A)
        if (float(np.linalg.eigvalsh(A)[0]) > 0) != exact:
            wrong += 1
        res = verify_positive_definite(A)[0]
        assert res.status != ("proved" if not exact else "disproved")
    assert wrong >= 10


@settings(max_examples=50)
@given(st.integers(1, 12), st.integers(0, 2**31 - 1), st.floats(1.0, 1e6))
def test_well_conditioned_matrices_are_proved_with_a_tight_bound(n: int, seed: int, cond: float) -> None:
    rng = np.random.default_rng(seed)
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    lam = np.geomspace(1.0, cond, n)
    A = (Q * lam) @ Q.T
    A = 0.5 * (A + A.T)
    res = verify_positive_definite(A)[0]
    est = float(np.linalg.eigvalsh(A)[0])
    assert res.status == "proved"
    assert est - 1e-12 * cond * n <= res.lower + 1e-12 * cond * n and res.lower <= est + 1e-13 * cond


def test_float_cholesky_success_alone_is_not_a_proof() -> None:
    """``[[7, 1], [1, fl(1/7)]]`` is exactly indefinite (``fl(1/7) < 1/7``), yet float Cholesky completes.

    A naive "Cholesky succeeded, so PD" rule would prove it; the ``gamma_{n+1} ||R||_F^2``
    term of the criterion is what keeps the bound below zero.
    """
    from consensus_verify.verified.definite import _lower_bounds, float_cholesky

    A = np.array([[7.0, 1.0], [1.0, 1.0 / 7.0]])
    assert not exact_is_positive_definite(A)
    R, _ = float_cholesky(A)
    assert R is not None and not np.isnan(R).any()  # the float factorisation runs to completion
    L, _ = _lower_bounds(A[None], np.zeros((1, 2, 2)), np.zeros(1))
    assert L[0] < 0
    assert not verify_positive_definite(A)[0].proved


def test_below_the_resolution_is_undecided_never_wrong() -> None:
    """``lambda_min = 2^-53`` is below the method's resolution (``gamma_3 tr ~ 7e-16``): undecided, both sides."""
    for sign in (1.0, -1.0):
        res = verify_positive_definite(np.array([[1.0, 1.0], [1.0, 1.0 + sign * 2.0**-52]]))[0]
        assert res.status == "undecided"


@pytest.mark.parametrize("k", [30, 40, 46])
def test_boundary_just_inside_and_just_outside_singular(k: int) -> None:
    """``[[1, 1], [1, 1 + d]]`` has determinant ``d``: proved for ``d = 2^-k``, not for ``0``, disproved for ``-2^-k``.

    (``lambda_min ~ d/2``; the resolution of the criterion is ``gamma_3 tr(A) ~ 7e-16``, so ``k <= 46``.)
    """
    d = 2.0**-k
    inside = verify_positive_definite(np.array([[1.0, 1.0], [1.0, 1.0 + d]]))[0]
    assert inside.proved and 0 < inside.lower <= d / 2
    at = verify_positive_definite(np.array([[1.0, 1.0], [1.0, 1.0]]))[0]
    assert not at.proved
    outside = verify_positive_definite(np.array([[1.0, 1.0], [1.0, 1.0 - d]]))[0]
    assert outside.status == "disproved" and outside.upper < 0


def test_boundary_of_an_enclosure_radius() -> None:
    """``I`` with radius ``r`` in every entry: members down to ``lambda_min = 1 - n r``; proved iff ``n r < 1``."""
    n = 4
    ok = verify_positive_definite(IMat(np.eye(n), np.full((n, n), 0.99 / n)))[0]
    assert ok.proved and 0 < ok.lower <= 0.01
    # radius 1/n reaches the singular member I - ones/n... (lambda_min = 0): not proved
    edge = verify_positive_definite(IMat(np.eye(n), np.full((n, n), 1.0 / n)))[0]
    assert not edge.proved
    beyond = verify_positive_definite(IMat(np.eye(n), np.full((n, n), 1.01 / n)))[0]
    assert not beyond.proved


def test_negative_definite_and_stacks() -> None:
    A = -np.array([[2.0, 0.5], [0.5, 1.0]])
    st_ = np.stack([A, -A, A - 10 * np.eye(2)])
    res = verify_negative_definite(st_)
    assert [r.status for r in res] == ["proved", "disproved", "proved"]
    with pytest.raises(ValueError, match="symmetric"):
        verify_positive_definite(np.array([[1.0, 0.1], [0.0, 1.0]]))
    with pytest.raises(ValueError, match="square"):
        verify_positive_definite(np.ones((2, 3)))


def test_underflow_range_is_refused() -> None:
    """An entry below 2^-500 (the no-underflow condition of the Cholesky bound) gives 'undecided', never 'proved'."""
    res = verify_positive_definite(2.0**-600 * np.eye(2))[0]
    assert res.status == "undecided" and "underflow" in res.reason


# ---------------------------------------------------------------------------------------------
# certificates
# ---------------------------------------------------------------------------------------------


def test_certificate_record_and_proved() -> None:
    cert = Certificate()
    M = -np.eye(2)
    cert.add(check_definite(M, "M < 0", enclosure=lambda: IMat(M)))
    cert.add_scalar("eps > 0", 0.5, 0.0, exact=True)
    rec = cert.as_record()
    assert rec["proved"] is True and cert.proved
    assert [i["name"] for i in rec["inequalities"]] == ["M < 0", "eps > 0"]
    item = rec["inequalities"][0]
    assert set(item) >= {"name", "float_margin", "verified_margin", "verified"}
    assert item["verified"] and 0 < item["verified_margin"] <= item["float_margin"]
    # one item without an enclosure: not proved, named with the reason
    cert.add(check_definite(np.eye(2), "I > 0", sense="pos"))
    cert2 = Certificate(cert.checks, cert.scalars)
    assert not cert2.proved and cert2.valid
    assert any("I > 0: not-enclosed" in s for s in cert2.unproved())
    assert cert2.as_record()["inequalities"][1]["verified_margin"] is None  # matrix checks come first


def test_certificate_verifications_survive_copying_and_a_failing_verifier() -> None:
    a = Certificate()
    a.add(check_definite(-np.eye(2), "(a)", enclosure=lambda: IMat(-np.eye(2))))
    a.add_scalar("x > 0", 1.0, 0.0, exact=True)
    b = Certificate()
    b.extend(a.checks)
    b.scalars.extend(a.scalars)
    assert b.proved

    def broken(c: Certificate) -> None:
        raise RuntimeError("boom")

    c = Certificate()
    c.add(check_definite(-np.eye(2), "(c)"))
    c.set_verifier(broken)
    assert c.valid and not c.proved
    assert all("boom" in i["reason"] for i in c.as_record()["inequalities"])
    b.set_verifier(broken)  # the checks' own verifiers still prove them
    assert b.proved


def test_certificate_pickles_with_its_verifications() -> None:
    """Verifiers are closures; pickling materialises the verifications (worker processes, caches)."""
    import pickle

    cert = Certificate()
    cert.add(check_definite(-np.eye(2), "(a)", enclosure=lambda: IMat(-np.eye(2))))
    cert.add(check_definite(-np.eye(2), "(b)"))
    cert.add_scalar("x > 0", 1.0, 0.0, exact=True)
    cert.add_scalar("y > 0", 1.0, 0.0, verification=lambda: Verification("proved", 1.0))
    back = pickle.loads(pickle.dumps(cert))
    assert back.as_record() == cert.as_record()
    assert back.checks == cert.checks and back.scalars == cert.scalars
    assert pickle.loads(pickle.dumps(cert.checks[0])).verifier is None  # a lone check: not-enclosed after


def test_exact_comparison_boundary() -> None:
    assert exact_comparison(1.0 + 2**-52, 1.0).verified
    assert not exact_comparison(1.0, 1.0).verified
    assert not exact_comparison(1.0 - 2**-53, 1.0).verified
    assert exact_comparison(0.5, 1.0, greater=False).verified
    assert Verification("proved", 1.0).verified and not Verification("undecided").verified


def test_enclosure_that_misses_the_float_matrix_is_caught_by_disproof() -> None:
    """A float check that passes while its enclosure (the exact matrix) is indefinite: disproved, not proved."""
    M = -np.eye(2)
    chk = check_definite(M, "M < 0", enclosure=lambda: IMat(np.diag([-1.0, 1e-3])))
    cert = Certificate([chk])
    assert cert.valid and not cert.proved
    assert cert.check_verification(0).status == "disproved"


# ---------------------------------------------------------------------------------------------
# the papers' certificates
# ---------------------------------------------------------------------------------------------


def test_lemma2_certificate_proved_and_failing() -> None:
    """Fan et al., Lemma 2 (:func:`consensus_verify.ads.lemma2_certificate`)."""
    from consensus_verify.ads import lemma2_certificate

    P = np.eye(2)
    Psi1 = np.array([[0.5, 0.1], [0.0, 0.6]])
    Psi2 = np.array([[1.05, 0.0], [0.0, 1.0]])
    ok = lemma2_certificate([Psi1, Psi2], P, [1.5, 0.95], [0.9, 0.1], alpha=1.2)
    assert ok.valid and ok.proved
    rec = {i["name"]: i for i in ok.as_record()["inequalities"]}
    for item in rec.values():
        assert item["verified_margin"] <= item["float_margin"] + 1e-15
    # alpha_2 = 1/1.05 exactly at the boundary of mode 2: the float margin is ~0 (fails the tol)
    # and the rigorous one does not prove it
    edge = lemma2_certificate([Psi1, Psi2], P, [1.5, 1.0 / 1.05], [0.9, 0.1])
    assert not edge.proved
    bad = lemma2_certificate([Psi1, Psi2], P, [1.5, 1.0], [0.9, 0.1])  # ||Psi2|| = 1.05 > 1/alpha_2
    assert not bad.valid and not bad.proved
    assert bad.check_verification(1).status == "disproved"


@pytest.fixture(scope="module")
def arsal_design() -> tuple:
    from auv_example import A_AUV, C_AUV, H_AUV, LOB_AUV

    from consensus_verify.synthesis.observer_consensus import (
        analyze_observer_gain,
    )

    an = analyze_observer_gain(A_AUV, C_AUV, H_AUV, LOB_AUV)
    return (A_AUV, C_AUV, H_AUV, LOB_AUV, an.U_sup)


@pytest.mark.paper("arsal2024")
@pytest.mark.parametrize("frac", [0.5, 0.99])
def test_arsal_condition14_certificate_is_proved(arsal_design: tuple, frac: float) -> None:
    """Arsal et al. (2024), eq. (14) with the bounded-real (Gamma, Q, eps): every item proved, margins ~ float."""
    from consensus_verify.synthesis.observer_consensus import bounded_real_certificate

    A, C, H, L, U_sup = arsal_design
    d = bounded_real_certificate(A, C, H, L, frac * U_sup)
    cert = d.certificate
    assert cert.valid and cert.proved, cert.unproved()
    for item in cert.as_record()["inequalities"]:
        assert item["verified_margin"] <= item["float_margin"] + 1e-15
        assert item["float_margin"] - item["verified_margin"] <= 1e-9 * max(1.0, item["float_margin"])


@pytest.mark.paper("arsal2024")
def test_arsal_condition14_fails_just_past_the_eps_boundary(arsal_design: tuple) -> None:
    """(14) with eps scaled down until its -eps I block loses: not proved (and not valid)."""
    from consensus_verify.synthesis.observer_consensus import (
        bounded_real_certificate,
        check_condition14,
    )

    A, C, H, L, U_sup = arsal_design
    d = bounded_real_certificate(A, C, H, L, 0.5 * U_sup)
    bad = check_condition14(A, C, H, L, d.Gamma, d.Q, 1e-3 * d.eps, 0.5 * U_sup)
    assert not bad.valid and not bad.proved
    assert bad.check_verification(0).status in ("disproved", "undecided")


@pytest.fixture(scope="module")
def robot_a_solution() -> tuple:
    from test_synthesis_sampled_hinf import _robot

    from consensus_verify.synthesis.sampled_hinf import SampledHinfSynthesis

    prob = _robot("A")
    sol = SampledHinfSynthesis(prob).solve(1.012, 0.97)
    return prob, sol


@pytest.mark.paper("fan")
def test_fan_case_a_certificate_is_proved_with_margins_near_the_float_ones(robot_a_solution: tuple) -> None:
    """Fan et al., Theorem 1 (corrected) on the robot: every grid delay, S2, Petersen (all delays), eq. (16) proved."""
    from consensus_verify.synthesis.sampled_hinf import certify

    prob, sol = robot_a_solution
    cert = certify(prob, sol.K, sol.P, sol.gamma, sol.alpha_1, sol.alpha_2, n_grid=21)
    assert cert.valid and cert.proved, cert.unproved()
    items = cert.as_record()["inequalities"]
    names = [i["name"] for i in items]
    assert any("Petersen" in nm for nm in names) and sum("S1 dissipation" in nm for nm in names) == 21
    for item in items:
        if item["kind"] == "matrix":
            assert item["verified_margin"] <= item["float_margin"] + 1e-15
            assert item["float_margin"] - item["verified_margin"] <= 1e-8 * max(1.0, item["float_margin"])
    pet = next(i for i in items if "Petersen" in i["name"])
    assert "rho <=" in pet["reason"]


@pytest.mark.paper("fan")
def test_fan_perturbed_gain_is_disproved(robot_a_solution: tuple) -> None:
    from consensus_verify.synthesis.sampled_hinf import certify

    prob, sol = robot_a_solution
    rng = np.random.default_rng(7)
    dK = rng.standard_normal(sol.K.shape)
    K = sol.K + 0.5 * np.linalg.norm(sol.K) * dK / np.linalg.norm(dK)
    bad = certify(prob, K, sol.P, sol.gamma, sol.alpha_1, sol.alpha_2, n_grid=5)
    assert not bad.proved
    assert any(bad.check_verification(i).status == "disproved" for i in range(len(bad.checks)))


@pytest.mark.paper("fan")
def test_fan_rate_just_below_one_is_not_proved(robot_a_solution: tuple) -> None:
    """eq. (16) at ``alpha_1^eta alpha_2^(1-eta)`` just below 1: the scalar item is not proved."""
    from consensus_verify.synthesis.sampled_hinf import certify

    prob, sol = robot_a_solution
    eta = prob.eta
    a2 = sol.alpha_2
    a1 = math.exp((-1e-12 - (1 - eta) * math.log(a2)) / eta)
    cert = certify(prob, sol.K, sol.P, sol.gamma, a1, a2, n_grid=3)
    rate = next(i for i, s in enumerate(cert.scalars) if "eq. (16)" in s[0])
    assert not cert.scalar_verification(rate).verified
    assert not cert.proved


@pytest.mark.paper("fan")
def test_fan_discretisation_enclosure_contains_the_exact_matrices() -> None:
    """``A_d``, ``B_T``, ``B_0(tau)``, ``B_1(tau)`` enclosures contain the 60-digit Van Loan values."""
    from consensus_verify.verified.sampled import discretisation_enclosure

    A = np.array([[-1.6, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -16 / 15]])
    B = IMat(np.array([[1.667, 1.667], [0.0, 0.0], [-4.444, 4.444]]) * -5.0)
    T = 0.01
    taus = np.array([0.0, 0.0037, T])
    disc = discretisation_enclosure(A, B, None, T, taus)
    n, p = 3, 2
    M = np.zeros((n + p, n + p))
    M[:n, :n], M[:n, n:] = A, B.mid
    E = _dec_expm(M * T)
    for i in range(n):
        for j in range(n):
            assert abs(E[i][j] - Decimal(float(disc["Ad"].mid[i, j]))) <= Decimal(float(disc["Ad"].rad[i, j]))
        for j in range(p):
            assert abs(E[i][n + j] - Decimal(float(disc["BT"].mid[i, j]))) <= Decimal(float(disc["BT"].rad[i, j]))
    # B0(tau) = Gamma(T - tau) and B0 + B1 = B_T: the enclosures of B0 + B1 and B_T overlap
    S = disc["B0"] + disc["B1"]
    for k in range(3):
        gap = np.abs(S.mid[k] - disc["BT"].mid) - S.rad[k] - disc["BT"].rad
        assert np.all(gap <= 0)


@pytest.mark.paper("fan")
@pytest.mark.parametrize("case", ["A", "B"])
def test_fan_enclosed_event_maps_match_the_library_ones(case: str) -> None:
    """The enclosed ``Psi_1(tau)``, ``Psi_2`` contain (to rounding) :func:`closed_loop_modes`' matrices.

    Guards the verified assembly against drifting from the library's model (Fan et al.,
    eqs. (10), (11), (14)).
    """
    from test_synthesis_sampled_hinf import _robot

    from consensus_verify.verified.sampled import _b_lambda, _psi_stack, discretisation_enclosure

    prob = _robot(case)
    rng = np.random.default_rng(3)
    K = rng.standard_normal((prob.n_inputs, prob.n_states))
    taus = prob.tau_grid(4)
    Bl = _b_lambda(prob.B, prob.lam)
    disc = discretisation_enclosure(prob.A, Bl, prob.G, prob.T, taus)
    psi1 = _psi_stack(disc, K, prob.m, taus.size, 1)
    psi2 = _psi_stack(disc, K, prob.m, 1, 2)
    for k, t in enumerate(taus):
        md = prob.modes(K, float(t))
        assert np.all(np.abs(md.psi1 - psi1.mid[k]) <= psi1.rad[k] + 1e-13)
        assert np.all(np.abs(md.psi2 - psi2.mid[0]) <= psi2.rad[0] + 1e-13)
    assert psi1.width() < 1e-12


@pytest.mark.paper("fan")
def test_fan_non_centred_form_names_the_petersen_item_unproved() -> None:
    """With the ``"generic"`` decomposition the all-delays item is not enclosed, and the reason says why."""
    from test_synthesis_sampled_hinf import (
        ROBOT_A,
        ROBOT_B,
        ROBOT_C,
        ROBOT_ETA,
        ROBOT_G,
        ROBOT_LAM,
        ROBOT_T,
    )

    from consensus_verify.synthesis.sampled_hinf import SampledConsensusProblem, certify

    prob = SampledConsensusProblem.create(ROBOT_A, ROBOT_B, ROBOT_C, ROBOT_G, ROBOT_LAM, ROBOT_T,
                                          (0.0, ROBOT_T), ROBOT_ETA, case="A", form="generic")
    K = np.array([[0.107, -0.109, -0.061], [0.107, 0.109, 0.061]]) * 0.2
    cert = certify(prob, K, np.eye(5), 50.0, 1.0001, 0.9999, n_grid=3)
    pet = next(i for i, c in enumerate(cert.checks) if "Petersen" in c.name)
    v = cert.check_verification(pet)
    assert v.status == "not-enclosed" and "centred" in v.reason
    assert not cert.proved


@pytest.mark.paper("fan")
@pytest.mark.parametrize("case", ["A", "B"])
def test_fan_decomposition_residual_bound_holds_at_many_delays(case: str) -> None:
    """``rho >= ||B_0(tau) - B0bar - D F(tau) E||`` with ``B_0`` and the exact centred ``F`` in 60 digits.

    The bound is uniform in ``tau`` (module :mod:`consensus_verify.verified.sampled`); here it
    is compared with the residual at 9 delays of the range, computed independently.
    """
    from test_synthesis_sampled_hinf import _robot

    from consensus_verify.synthesis.sampled_hinf import input_normalisation
    from consensus_verify.verified.sampled import centred_residual_bound

    prob = _robot(case)
    su, _ = input_normalisation(prob)
    unc = prob.uncertain_loop(su).unc
    rho, why = centred_residual_bound(unc, IMat(unc.B))
    assert rho is not None, why
    A, B = unc.A, unc.B
    n, p = B.shape
    T = Decimal(unc.T)
    lo, hi = (Decimal(x) for x in unc.tau_range)
    assert unc.eigenvalues is not None
    lam = [Decimal(float(x)) for x in unc.eigenvalues]

    def g(li: Decimal, h: Decimal) -> Decimal:
        return h if li == 0 else ((li * h).exp() - 1) / li

    worst = 0.0
    for tau in np.linspace(float(lo), float(hi), 9):
        h = T - Decimal(float(tau))
        M = np.zeros((n + p, n + p))
        M[:n, :n], M[:n, n:] = A, B
        # the exponential of h*M in decimals: scale the float matrix by the exact decimal h
        Md = [[Decimal(float(x)) * h for x in row] for row in M]
        E = _dec_expm_d(Md)
        f = []
        for li in lam:
            c = (g(li, T - lo) + g(li, T - hi)) / 2
            d = (g(li, T - lo) - g(li, T - hi)) / 2
            f.append(Decimal(0) if d == 0 else (g(li, h) - c) / d)
        res = np.zeros((n, p))
        for i in range(n):
            for j in range(p):
                rep = Decimal(float(unc.B0bar[i, j])) + sum(
                    (Decimal(float(unc.D[i, k])) * f[k] * Decimal(float(unc.E[k, j])) for k in range(n)), Decimal(0)
                )
                res[i, j] = float(E[i][n + j] - rep)
        worst = max(worst, float(np.linalg.norm(res, 2)))
    print(f"case {case}: max residual {worst:.3e} <= rho {rho:.3e}")
    assert worst <= rho * 1.01 + 1e-300
    assert rho < 1e-13  # and it is small: the Petersen item keeps its margin


def _dec_expm_d(Md: list[list[Decimal]], terms: int = 40) -> list[list[Decimal]]:
    n = len(Md)
    term = [[Decimal(int(i == j)) for j in range(n)] for i in range(n)]
    out = [row[:] for row in term]
    for k in range(1, terms):
        term = [[sum((term[i][m] * Md[m][j] for m in range(n)), Decimal(0)) / k for j in range(n)] for i in range(n)]
        out = [[out[i][j] + term[i][j] for j in range(n)] for i in range(n)]
    return out


@pytest.mark.paper("arsal2024")
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_arsal_enclosures_contain_the_library_matrices(seed: int) -> None:
    """(14), (15) + theta I, (45) in both forms: the enclosures contain the float matrices of the library."""
    from consensus_verify.synthesis.observer_consensus import (
        ControllerLMIData,
        condition14_matrix,
        condition15_matrix,
        lmi45_matrix,
    )
    from consensus_verify.verified.assembly import (
        condition14_enclosure,
        condition15_enclosure,
        lmi45_enclosure,
    )

    rng = np.random.default_rng(seed)
    n, m, r = 4, 2, 2
    A, B, H, C = (rng.standard_normal(s) for s in ((n, n), (n, m), (n, m), (r, n)))
    L = rng.standard_normal((n, r))
    X = rng.standard_normal((n, n))
    G = X @ X.T + np.eye(n)
    Q = np.eye(n) * 1.5
    P = G / 3.0
    d = ControllerLMIData(kappa=0.7, zeta_max=0.6, zeta_min=0.2, Lambda=3.0, U=0.4)

    def inside(E: IMat, M: np.ndarray) -> bool:
        return bool(np.all(np.abs(E.mid - M) <= E.rad + 4e-16 * np.abs(M).max()))

    assert inside(condition14_enclosure(A, C, H, L, G, Q, 0.9, 0.4), condition14_matrix(A, C, H, L, G, Q, 0.9, 0.4))
    M15 = condition15_matrix(A, B, H, P, d) + 0.3 * np.eye(n)
    assert inside(condition15_enclosure(A, B, H, P, 0.3, d.kappa, d.zeta_max, d.zeta_min, d.Lambda, d.U), M15)
    for form in ("printed", "congruence"):
        E45 = lmi45_enclosure(A, B, H, G, 2.0, d.kappa, d.zeta_max, d.zeta_min, d.Lambda, d.U, form=form)
        assert inside(E45, lmi45_matrix(A, B, H, G, 2.0, d, form=form))  # type: ignore[arg-type]


@pytest.mark.paper("arsal2024")
def test_arsal_controller_certificate_is_proved() -> None:
    """Arsal et al. (2024), LMI (45) (congruence form) and (15) at ``P = S^-1`` on a feasible instance."""
    from consensus_verify.synthesis.observer_consensus import (
        ControllerLMIData,
        synthesize_controller,
    )

    A = np.array([[0.0, 1.0], [-1.0, -1.0]])
    B = np.array([[0.0], [1.0]])
    d = ControllerLMIData(kappa=5.0, zeta_max=0.5, zeta_min=0.3, Lambda=0.1, U=0.2)
    cert = synthesize_controller(A, B, B, d, mu=0.2).certificate
    assert cert.valid and cert.proved, cert.unproved()
    names = [i["name"] for i in cert.as_record()["inequalities"]]
    assert "(45) congruence" in names and "(15) LHS + theta I" in names
