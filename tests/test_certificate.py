"""Tests of consensus_verify.certificate: the solver-free re-check every synthesis relies on.

Every inequality is tested at its boundary: a matrix whose extreme eigenvalue is just inside
the margin ``tol`` passes, one just outside fails, and one exactly at it fails (the check is
strict, ``margin > tol``).  The margins are compared as numbers (to round-off of
``numpy.linalg.eigvalsh``, ~1e-15 of the matrix norm), not only as pass/fail booleans, and
the matrices are rotated so that a check that read the diagonal instead of the eigenvalues,
or the wrong end of the spectrum, gives a different number.

:func:`solve_checked` is tested against a real Clarabel solve (optimal, infeasible, and an
iteration-limited solve that Clarabel reports as ``optimal_inaccurate``) and against a stub
problem object for every other status, so each branch of the status logic is pinned down.
"""

from __future__ import annotations

import copy
import pickle
from fractions import Fraction
from typing import Any

import cvxpy as cp
import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from consensus_verify.certificate import (
    DEFAULT_MARGIN,
    NOT_ENCLOSED,
    Certificate,
    InequalityCheck,
    InfeasibleError,
    ScalarCondition,
    SolveReport,
    SynthesisError,
    Verification,
    check_definite,
    exact_comparison,
    solve_checked,
)
from consensus_verify.verified import IMat
from consensus_verify.verified.checks import METHOD_DEFINITE, definite_verification
from consensus_verify.verified.definite import verify_positive_definite

# eigvalsh is backward stable: the computed eigenvalues of a matrix with entries O(1) are
# within ~10 * machine eps of the exact ones.  Boundary cases sit 1e-3 relative (>= 1e-10
# absolute) away from the margin, far above that.
EIG_ATOL = 1e-13


def _rotation(n: int, seed: int = 0) -> np.ndarray:
    Q, _ = np.linalg.qr(np.random.default_rng(seed).standard_normal((n, n)))
    return Q


def _with_spectrum(eigs: list[float], seed: int = 0) -> np.ndarray:
    """A dense symmetric matrix with the given eigenvalues (rotated: the diagonal says nothing)."""
    Q = _rotation(len(eigs), seed)
    M = Q @ np.diag(eigs) @ Q.T
    return (M + M.T) / 2


# ---------------------------------------------------------------------------------------------
# check_definite: the margin is the right eigenvalue, with the right sign
# ---------------------------------------------------------------------------------------------


def test_negative_check_margin_is_minus_the_largest_eigenvalue() -> None:
    """M < 0 is decided by lambda_max: margin = -lambda_max (not lambda_min, not the diagonal)."""
    M = _with_spectrum([-5.0, -2.0, -3e-3])
    c = check_definite(M, "M < 0")
    assert c.sense == "neg" and c.name == "M < 0" and c.size == 3
    assert c.extreme_eigenvalue == pytest.approx(-3e-3, abs=EIG_ATOL)
    assert c.margin == pytest.approx(3e-3, abs=EIG_ATOL)
    assert c.tol == DEFAULT_MARGIN
    assert c.passed


def test_positive_check_margin_is_the_smallest_eigenvalue() -> None:
    """M > 0 is decided by lambda_min: margin = lambda_min."""
    M = _with_spectrum([4e-3, 2.0, 7.0])
    c = check_definite(M, "M > 0", sense="pos")
    assert c.sense == "pos" and c.size == 3
    assert c.extreme_eigenvalue == pytest.approx(4e-3, abs=EIG_ATOL)
    assert c.margin == pytest.approx(4e-3, abs=EIG_ATOL)
    assert c.passed


def test_indefinite_matrix_fails_both_senses_with_the_right_margins() -> None:
    M = _with_spectrum([-2.0, 0.5, 1.5])
    neg = check_definite(M, "neg")
    pos = check_definite(M, "pos", sense="pos")
    assert neg.margin == pytest.approx(-1.5, abs=EIG_ATOL) and not neg.passed
    assert pos.margin == pytest.approx(-2.0, abs=EIG_ATOL) and not pos.passed


@pytest.mark.parametrize("sense", ["neg", "pos"])
@pytest.mark.parametrize("tol", [DEFAULT_MARGIN, 1e-3, 0.25])
def test_margin_boundary_just_inside_passes_just_outside_fails(sense: str, tol: float) -> None:
    """The check passes iff margin > tol: tol (1 + 1e-3) passes, tol (1 - 1e-3) and tol itself fail."""
    sign = -1.0 if sense == "neg" else 1.0
    far = 3.0  # the rest of the spectrum, well inside
    for factor, expected in [(1 + 1e-3, True), (1 - 1e-3, False)]:
        edge = factor * tol
        M = _with_spectrum([sign * edge, sign * far, sign * 2 * far], seed=3)
        c = check_definite(M, "edge", sense=sense, tol=tol)  # type: ignore[arg-type]
        assert c.margin == pytest.approx(edge, abs=EIG_ATOL), (factor, c.margin)
        assert c.passed is expected, (factor, c.margin, tol)
    # exactly at the margin: diagonal, so the eigenvalue is exact -- strict inequality fails
    c0 = check_definite(np.diag([sign * tol, sign * far]), "at", sense=sense, tol=tol)  # type: ignore[arg-type]
    assert c0.margin == tol and not c0.passed


def test_default_tolerance_is_not_zero() -> None:
    """With the default tol, a margin of half DEFAULT_MARGIN fails (margin 0 would accept it)."""
    assert DEFAULT_MARGIN > 0
    assert not check_definite(np.diag([-0.5 * DEFAULT_MARGIN, -1.0]), "tiny").passed
    assert not check_definite(np.diag([0.5 * DEFAULT_MARGIN, 1.0]), "tiny", sense="pos").passed
    assert check_definite(np.diag([-2.0 * DEFAULT_MARGIN, -1.0]), "ok").passed
    # a semidefinite matrix (margin exactly 0) never passes, whatever the tolerance
    assert not check_definite(np.diag([0.0, -1.0]), "semidef", tol=0.0).passed


@pytest.mark.properties
@given(
    eigs=st.lists(st.floats(0.01, 100.0), min_size=1, max_size=6),
    seed=st.integers(0, 2**16),
    rel=st.sampled_from([1e-3, -1e-3]),
)
@example(eigs=[1.0, 50.0], seed=0, rel=-1e-3)
def test_random_spectrum_boundary(eigs: list[float], seed: int, rel: float) -> None:
    """For random spectra: the smallest eigenvalue is the margin; tol just below/above it decides."""
    M = _with_spectrum(eigs, seed)
    lam = min(eigs)
    tol = lam * (1 - rel)  # rel > 0: the margin clears tol; rel < 0: it does not
    scale = max(eigs)
    pos = check_definite(M, "pos", sense="pos", tol=tol)
    neg = check_definite(-M, "neg", tol=tol)
    for c in (pos, neg):
        assert c.margin == pytest.approx(lam, abs=1e-12 * scale)
        assert c.passed is (rel > 0)
    assert neg.extreme_eigenvalue == pytest.approx(-lam, abs=1e-12 * scale)


def test_symmetry_tolerance_is_relative_to_the_norm() -> None:
    """An asymmetry above symmetry_tol * max(1, ||M||_inf) is an assembly bug (ValueError)."""
    for norm in (1e-2, 1.0, 1e4):
        base = norm * np.diag([-1.0, -0.5])
        scale = max(1.0, float(np.linalg.norm(base, ord=np.inf)))
        for factor, raises in [(0.9, False), (1.1, True)]:
            M = base.copy()
            M[0, 1] += factor * 1e-8 * scale  # asymmetry ||M - M^T||_inf = factor * 1e-8 * scale
            if raises:
                with pytest.raises(ValueError, match="'lhs' is not symmetric"):
                    check_definite(M, "lhs")
            else:
                c = check_definite(M, "lhs")
                # the symmetric part is used: off-diagonal factor * 1e-8 * scale / 2
                sym = (M + M.T) / 2
                assert c.extreme_eigenvalue == pytest.approx(
                    float(np.linalg.eigvalsh(sym)[-1]), abs=1e-15 * scale
                )
    M = np.array([[-1.0, 1e-5], [0.0, -1.0]])
    with pytest.raises(ValueError, match="not symmetric"):
        check_definite(M, "x")
    assert check_definite(M, "x", symmetry_tol=1e-4).margin == pytest.approx(1 - 0.5e-5, abs=1e-14)


def test_symmetrised_matrix_decides_not_its_upper_triangle() -> None:
    """The eigenvalues are those of (M + M^T)/2: an asymmetry within tolerance moves them accordingly."""
    M = np.array([[-1.0, 2e-9], [0.0, -1.0]])  # (M + M^T)/2 has off-diagonal 1e-9
    c = check_definite(M, "x")
    assert c.extreme_eigenvalue == pytest.approx(-1.0 + 1e-9, abs=1e-15)


@pytest.mark.parametrize(
    "M, match",
    [
        (np.ones((2, 3)), "must be a square matrix, got shape \\(2, 3\\)"),
        (np.ones(3), "must be a square matrix"),
        (np.ones((2, 2, 2)), "must be a square matrix"),
        (np.array([[np.nan, 0.0], [0.0, -1.0]]), "contains NaN or inf"),
        (np.array([[-np.inf, 0.0], [0.0, -1.0]]), "contains NaN or inf"),
    ],
)
def test_bad_matrices_are_refused_by_name(M: np.ndarray, match: str) -> None:
    with pytest.raises(ValueError, match=f"'bad' {match}"):
        check_definite(M, "bad")


def test_unknown_sense_is_refused() -> None:
    with pytest.raises(ValueError, match="sense must be 'neg' or 'pos'"):
        check_definite(-np.eye(2), "x", sense="negative")  # type: ignore[arg-type]


def test_inequality_check_record() -> None:
    c = check_definite(np.diag([-2.0, -1.0]), "(14)", tol=0.5)
    assert c.as_dict() == {
        "name": "(14)", "sense": "neg", "extreme_eigenvalue": -1.0, "margin": 1.0,
        "tol": 0.5, "size": 2, "passed": True,
    }  # fmt: skip
    edge = InequalityCheck("e", "neg", -0.5, 0.5, 0.5, 1)
    assert not edge.passed and edge.as_dict()["passed"] is False
    assert InequalityCheck("e", "neg", -0.5, 0.5 + 1e-12, 0.5, 1).passed


# ---------------------------------------------------------------------------------------------
# Certificate: valid only if every check and every scalar condition holds
# ---------------------------------------------------------------------------------------------


def _cert(
    margins: list[float], scalars: list[tuple[float, float, bool]] = (), tol: float = 0.1
) -> Certificate:  # type: ignore[assignment]
    cert = Certificate()
    for i, m in enumerate(margins):
        cert.add(check_definite(np.diag([-m, -10.0]), f"c{i}", tol=tol))
    for j, (v, t, greater) in enumerate(scalars):
        cert.add_scalar(f"s{j}", v, t, greater=greater)
    return cert


def test_empty_certificate_is_not_valid() -> None:
    """Nothing checked is not a proof."""
    assert not Certificate().valid
    assert np.isnan(Certificate().min_margin)


def test_certificate_with_only_scalars_or_only_checks() -> None:
    assert _cert([], [(2.0, 1.0, True)]).valid
    assert _cert([1.0]).valid
    assert not _cert([], [(0.5, 1.0, True)]).valid


@pytest.mark.parametrize("bad", range(3))
def test_one_failing_check_invalidates_and_is_the_only_one_reported(bad: int) -> None:
    margins = [1.0, 2.0, 3.0]
    margins[bad] = 0.05  # below tol = 0.1
    cert = _cert(margins, [(2.0, 1.0, True)])
    assert not cert.valid
    assert [c.name for c in cert.checks if not c.passed] == [f"c{bad}"]
    fails = cert.failures()
    assert len(fails) == 1 and fails[0].startswith(f"c{bad}: margin 5.000e-02 <= tol 1.0e-01")
    assert cert.min_margin == pytest.approx(0.05, abs=1e-15)


def test_min_margin_is_the_smallest() -> None:
    assert _cert([3.0, 0.7, 2.0]).min_margin == pytest.approx(0.7, abs=1e-15)


@pytest.mark.parametrize(
    "value, threshold, greater, passed",
    [
        (1.0 + 1e-12, 1.0, True, True),
        (1.0, 1.0, True, False),  # strict
        (1.0 - 1e-12, 1.0, True, False),
        (1.0 - 1e-12, 1.0, False, True),
        (1.0, 1.0, False, False),  # strict
        (1.0 + 1e-12, 1.0, False, False),
        (-0.5, 0.0, True, False),
        (0.5, 0.0, True, True),
    ],
)
def test_scalar_condition_boundaries(
    value: float, threshold: float, greater: bool, passed: bool
) -> None:
    cert = Certificate()
    assert cert.add_scalar("eq. (16)", value, threshold, greater=greater) is passed
    assert cert.scalars == [("eq. (16)", value, threshold, passed)]
    assert cert.valid is passed
    assert (cert.failures() == []) is passed
    if not passed:
        assert cert.failures() == [f"eq. (16): {value:.6g} vs {threshold:.6g}"]


def test_scalar_values_are_stored_as_floats() -> None:
    cert = Certificate()
    cert.add_scalar("k", np.float32(2.0), np.int64(1))  # type: ignore[arg-type]
    name, v, t, ok = cert.scalars[0]
    assert type(v) is float and type(t) is float and ok is True


def test_failing_scalar_is_reported_alongside_checks() -> None:
    cert = _cert([1.0, 0.01], [(0.99, 1.0, True), (3.0, 1.0, True)])
    assert cert.failures() == ["c1: margin 1.000e-02 <= tol 1.0e-01", "s0: 0.99 vs 1"]


def test_add_and_extend_keep_order_and_return_the_check() -> None:
    cert = Certificate()
    a = check_definite(-np.eye(1), "a")
    assert cert.add(a) is a
    b, c = check_definite(-np.eye(1), "b"), check_definite(np.eye(1), "c")
    cert.extend(iter([b, c]))
    assert [x.name for x in cert.checks] == ["a", "b", "c"]
    assert not cert.valid and cert.failures()[0].startswith("c:")


def test_summary_and_record() -> None:
    good = _cert([0.5, 2.0], [(2.0, 1.0, True)])
    assert (
        good.summary()
        == "certificate valid: 2 matrix checks, min margin 5.000e-01; 1 scalar conditions"
    )
    bad = _cert([0.01], [])
    assert bad.summary().startswith("certificate INVALID: 1 matrix checks, min margin 1.000e-02")
    rec = good.as_dict()
    assert rec["valid"] is True and rec["min_margin"] == pytest.approx(0.5, abs=1e-15)
    assert [c["name"] for c in rec["checks"]] == ["c0", "c1"]
    assert rec["scalars"] == [{"name": "s0", "value": 2.0, "threshold": 1.0, "passed": True}]
    assert bad.as_dict()["valid"] is False


# ---------------------------------------------------------------------------------------------
# solve_checked: solver status is never taken as proof, inaccurate never accepted silently
# ---------------------------------------------------------------------------------------------


def _lyapunov_problem(A: np.ndarray) -> cp.Problem:
    X = cp.Variable((A.shape[0], A.shape[0]), symmetric=True)
    return cp.Problem(
        cp.Minimize(cp.trace(X)), [A.T @ X + X @ A << -np.eye(A.shape[0]), X >> np.eye(A.shape[0])]
    )


STABLE = np.array([[-1.0, 2.0, 0.0], [0.0, -3.0, 1.0], [1.0, 0.0, -2.0]])


def test_optimal_solve_is_reported() -> None:
    prob = _lyapunov_problem(STABLE)
    rep = solve_checked(prob)
    assert isinstance(rep, SolveReport)
    assert rep.status == "optimal" and rep.solver == "CLARABEL"
    assert rep.value == pytest.approx(float(prob.value), rel=1e-12)
    assert rep.value is not None and rep.value > 3.0  # trace X > 3 since X >= I
    assert rep.num_iters is not None and rep.num_iters > 0


def test_infeasible_solve_raises_infeasible_error() -> None:
    x = cp.Variable()
    with pytest.raises(
        InfeasibleError, match="my LMI is infeasible \\(solver CLARABEL, status 'infeasible'\\)"
    ):
        solve_checked(cp.Problem(cp.Minimize(x), [x >= 1, x <= 0]), what="my LMI")


@pytest.mark.filterwarnings("ignore:Solution may be inaccurate")
def test_real_inaccurate_solve_is_refused() -> None:
    """An iteration-limited Clarabel solve with loosened reduced tolerances ends 'optimal_inaccurate'."""
    opts = {"max_iter": 3, "reduced_tol_gap_abs": 0.1, "reduced_tol_gap_rel": 0.1,
            "reduced_tol_feas": 0.1, "reduced_tol_ktratio": 0.1}  # fmt: skip
    prob = _lyapunov_problem(STABLE)
    with pytest.raises(SynthesisError, match="returned status 'optimal_inaccurate', not 'optimal'"):
        solve_checked(prob, solver_options=opts, what="lyap")
    assert prob.status == "optimal_inaccurate"
    rep = solve_checked(prob, solver_options=opts, accept_inaccurate=True)
    assert rep.status == "optimal_inaccurate"


class _Stats:
    solve_time = 0.25
    num_iters = 7


class _StubProblem:
    """Duck-typed cvxpy problem that ends in a chosen status (or raises a solver error)."""

    def __init__(self, status: str, value: float | None = 1.5, error: bool = False) -> None:
        self._status, self._value, self._error = status, value, error
        self.status: str | None = None
        self.value: float | None = None
        self.solver_stats = _Stats()
        self.calls: list[dict[str, Any]] = []

    def solve(self, **kwargs: Any) -> None:
        self.calls.append(kwargs)
        if self._error:
            raise cp.error.SolverError("numerical trouble")
        self.status, self.value = self._status, self._value


def test_stub_optimal_report_fields_and_options_passed() -> None:
    prob = _StubProblem("optimal", value=2.5)
    rep = solve_checked(prob, solver="SCS", solver_options={"eps": 1e-9})
    assert prob.calls == [{"solver": "SCS", "eps": 1e-9}]
    assert rep == SolveReport(
        status="optimal", solver="SCS", solve_time=0.25, value=2.5, num_iters=7
    )
    assert solve_checked(_StubProblem("optimal", value=None)).value is None


@pytest.mark.parametrize(
    "status", ["optimal_inaccurate", "infeasible_inaccurate", "unbounded_inaccurate"]
)
def test_inaccurate_statuses_are_refused_by_default(status: str) -> None:
    with pytest.raises(SynthesisError, match=f"returned status '{status}', not 'optimal'") as info:
        solve_checked(_StubProblem(status), what="X")
    assert not isinstance(
        info.value, InfeasibleError
    )  # an inaccurate verdict proves nothing either way


@pytest.mark.parametrize(
    "status",
    ["infeasible_inaccurate", "unbounded_inaccurate", "unbounded", "user_limit", "solver_error"],
)
def test_only_optimal_inaccurate_can_be_opted_in(status: str) -> None:
    """accept_inaccurate admits 'optimal_inaccurate' only (the caller then certifies the point itself)."""
    with pytest.raises(SynthesisError, match=f"status '{status}'"):
        solve_checked(_StubProblem(status), accept_inaccurate=True)
    rep = solve_checked(_StubProblem("optimal_inaccurate"), accept_inaccurate=True)
    assert rep.status == "optimal_inaccurate"


def test_infeasible_is_infeasible_even_when_inaccurate_accepted() -> None:
    with pytest.raises(InfeasibleError):
        solve_checked(_StubProblem("infeasible"), accept_inaccurate=True)


def test_solver_exception_becomes_synthesis_error_naming_the_solver() -> None:
    with pytest.raises(
        SynthesisError, match="LMI: solver CLARABEL failed: numerical trouble"
    ) as info:
        solve_checked(_StubProblem("optimal", error=True))
    assert isinstance(info.value.__cause__, cp.error.SolverError)


def test_infeasible_error_reason() -> None:
    e = InfeasibleError("(45) is infeasible", reason="A has an eigenvalue on the axis")
    assert str(e) == "(45) is infeasible: A has an eigenvalue on the axis" and e.reason.startswith(
        "A has"
    )
    e0 = InfeasibleError("plain")
    assert str(e0) == "plain" and e0.reason is None
    assert issubclass(InfeasibleError, SynthesisError) and issubclass(SynthesisError, RuntimeError)


def test_symmetric_matrix_passes_with_zero_symmetry_tolerance() -> None:
    """Only an asymmetry strictly above the tolerance is refused (exactly symmetric passes at 0)."""
    c = check_definite(_with_spectrum([-1.0, -2.0]), "sym", symmetry_tol=0.0)
    assert c.margin == pytest.approx(1.0, abs=EIG_ATOL)


def test_small_integer_matrices_are_converted_before_arithmetic() -> None:
    """int8 input: (M + M^T) would wrap around at -200; the check works in floating point."""
    M = np.array([[-100, 0], [0, -100]], dtype=np.int8)
    c = check_definite(M, "int8")
    assert c.passed and c.margin == 100.0 and c.extreme_eigenvalue == -100.0
    assert check_definite(M.astype(np.int64).tolist(), "list").margin == 100.0


def test_report_without_solver_statistics() -> None:
    """A solver that reports no statistics gives None fields (not an AttributeError)."""
    prob = _StubProblem("optimal")
    prob.solver_stats = object()  # type: ignore[assignment]
    rep = solve_checked(prob)
    assert rep.solve_time is None and rep.num_iters is None and rep.value == 1.5


# ---------------------------------------------------------------------------------------------
# The rigorous layer (issue 13): enclosure verifiers, exact comparisons, lazy verification,
# records and pickling.  Each Verification is compared whole (status, margin, method, reason):
# a report reads every field.
# ---------------------------------------------------------------------------------------------


# an exactly representable SPD matrix with smallest eigenvalue 2: its point enclosure has no
# radius, so the verified Cholesky bound loses only O(n u tr|A|) ~ 1e-14 (relative 1e-12 is safe)
_E = np.array([[3.0, 1.0, 0.0], [1.0, 3.0, 0.0], [0.0, 0.0, 5.0]])  # eigenvalues 2, 4, 5
_E_MIN = 2.0
TIGHT = 1e-12


def _encl_check(sense: str, scale: float) -> InequalityCheck:
    sign = 1.0 if sense == "pos" else -1.0
    enclosed = sign * _E  # the inequality's exact matrix; the float one was divided by `scale`
    return check_definite(
        enclosed / scale,
        "E",
        sense=sense,
        enclosure=lambda: IMat(enclosed),
        margin_scale=scale,  # type: ignore[arg-type]
    )


@pytest.mark.parametrize("sense", ["pos", "neg"])
def test_enclosure_verification_is_proved_rigorous_and_tight(sense: str) -> None:
    chk = _encl_check(sense, 1.0)
    assert chk.verifier is not None
    v = chk.verifier()
    assert (v.status, v.method, v.reason) == ("proved", METHOD_DEFINITE, "")
    assert v.margin is not None and _E_MIN * (1 - TIGHT) <= v.margin <= _E_MIN
    # unscaled, the margin is the verified Cholesky test's own bound, not rounded once more
    sign = 1.0 if sense == "pos" else -1.0
    own = definite_verification(verify_positive_definite(IMat(_E).sym(), estimate=[chk.margin])[0])
    assert v == own and sign * chk.extreme_eigenvalue == chk.margin


@pytest.mark.parametrize("sense", ["pos", "neg"])
@pytest.mark.parametrize("scale", [2.0, 4.0, 3.0, 0.1])
def test_enclosure_margin_is_divided_by_the_scale_and_rounded_down(
    sense: str, scale: float
) -> None:
    """The float matrix is the enclosed one divided by ``scale``: the rigorous margin is the
    enclosed matrix's, divided by ``scale`` and rounded down (checked in exact rationals), in
    the float margin's units; every other field is the verified test's own."""
    raw = _encl_check(sense, 1.0).verifier()  # type: ignore[misc]
    chk = _encl_check(sense, scale)
    assert chk.margin == pytest.approx(_E_MIN / scale, rel=1e-14)
    v = chk.verifier()  # type: ignore[misc]
    assert (v.status, v.method, v.reason) == (raw.status, raw.method, raw.reason)
    assert v.margin is not None and raw.margin is not None
    assert Fraction(v.margin) * Fraction(scale) <= Fraction(raw.margin)  # rounded down
    assert v.margin >= raw.margin / scale * (1 - 4e-16)  # by one rounding at most
    assert v.margin >= chk.margin * (1 - TIGHT)  # the estimate chose a good shift: tight


def test_enclosure_scale_must_be_positive_and_not_both_verifiers() -> None:
    for bad in (0.0, -1.0):  # at the boundary and past it
        with pytest.raises(ValueError, match=rf"scale must be > 0, got {bad}"):
            check_definite(_E, "E", sense="pos", enclosure=lambda: IMat(_E), margin_scale=bad)
    with pytest.raises(ValueError, match="^give either enclosure or verifier, not both$"):
        check_definite(
            _E, "E", sense="pos", enclosure=lambda: IMat(_E), verifier=lambda: NOT_ENCLOSED
        )


def test_enclosure_of_a_violated_inequality_is_disproved_with_a_negative_bound_in_float_units() -> (
    None
):
    bad = np.diag([1.0, -2.0])
    scale = 4.0
    chk = check_definite(
        bad / scale, "bad", sense="pos", enclosure=lambda: IMat(bad), margin_scale=scale
    )
    raw = check_definite(bad, "bad", sense="pos", enclosure=lambda: IMat(bad)).verifier()  # type: ignore[misc]
    v = chk.verifier()  # type: ignore[misc]
    assert raw.status == v.status == "disproved" and raw.margin is not None and raw.margin < 0
    assert v.margin is not None and Fraction(v.margin) * Fraction(scale) <= Fraction(raw.margin)
    assert v.reason == raw.reason and v.method == raw.method


def test_exact_comparison_fields_at_and_around_its_boundary() -> None:
    method = "exact comparison of given floats"
    fails = "the condition fails for the given values"
    assert exact_comparison(1.0, 0.0) == Verification(
        "proved", float(np.nextafter(1.0, -np.inf)), method
    )
    assert exact_comparison(3.0, 3.0) == Verification(
        "disproved", 0.0, method, fails
    )  # strict: equal fails
    assert exact_comparison(np.nextafter(3.0, np.inf), 3.0).status == "proved"  # one ulp inside
    assert exact_comparison(2.0, 3.0) == Verification(
        "disproved", float(np.nextafter(-1.0, -np.inf)), method, fails
    )
    # value < threshold
    assert exact_comparison(1.0, 3.0, greater=False) == Verification(
        "proved", float(np.nextafter(2.0, -np.inf)), method
    )
    assert exact_comparison(3.0, 3.0, greater=False) == Verification(
        "disproved", 0.0, method, fails
    )


def test_add_scalar_proves_only_exact_data() -> None:
    cert = Certificate()
    cert.add_scalar("computed", 2.0, 1.0)  # a computed value: nothing encloses it
    cert.add_scalar("given", 2.0, 1.0, exact=True)
    cert.add_scalar("given <", 1.0, 3.0, greater=False, exact=True)
    assert cert.scalar_verification(0) == NOT_ENCLOSED
    assert cert.scalar_verification(1).status == "proved"
    assert cert.scalar_verification(2) == Verification(
        "proved", float(np.nextafter(2.0, -np.inf)), "exact comparison of given floats"
    )
    assert cert.unproved() == [
        "computed: not-enclosed (no rigorous enclosure of this inequality was computed)"
    ]
    assert not cert.proved


def test_record_lists_every_item_with_its_kind_float_margin_and_verification() -> None:
    cert = Certificate()
    cert.add(
        check_definite(
            np.diag([2.0, 5.0]),
            "P > 0",
            sense="pos",
            verifier=lambda: Verification("proved", 1.5, "m"),
        )
    )
    cert.add_scalar("alpha > 1", 3.0, 1.0, exact=True)
    cert.add_scalar("rho < 1", 0.25, 1.0, greater=False)  # the second scalar: a '<' one
    cert.add_scalar("inf", float("inf"), 1.0)
    rec = cert.as_record()
    assert rec["proved"] is False
    items = rec["inequalities"]
    assert [i["kind"] for i in items] == ["matrix", "scalar", "scalar", "scalar"]
    assert items[0] == {
        "name": "P > 0", "kind": "matrix", "float_margin": pytest.approx(2.0, rel=1e-14),
        "verified_margin": 1.5, "verified": True, "status": "proved", "method": "m", "reason": "",
    }  # fmt: skip
    assert items[1]["float_margin"] == 2.0 and items[1]["status"] == "proved"
    assert items[2]["float_margin"] == 0.75  # threshold - value for a '<' condition
    assert (
        items[2]["status"] == "not-enclosed"
        and items[2]["method"] == ""
        and items[2]["verified_margin"] is None
    )
    assert items[3]["float_margin"] is None  # inf is not JSON: recorded as None
    assert set(items[3]) == {
        "name",
        "kind",
        "float_margin",
        "verified_margin",
        "verified",
        "status",
        "method",
        "reason",
    }


def test_a_raising_item_verifier_is_not_enclosed_with_its_exception_as_the_reason() -> None:
    def boom() -> Verification:
        raise ArithmeticError("no enclosure")

    cert = Certificate()
    cert.add(check_definite(np.eye(2), "I", sense="pos", verifier=boom))
    expected = Verification(
        "not-enclosed", None, "", "the verification raised ArithmeticError: no enclosure"
    )
    assert cert.check_verification(0) == expected
    assert cert.unproved() == [
        "I: not-enclosed (the verification raised ArithmeticError: no enclosure)"
    ]


def test_the_certificate_verifier_runs_once_and_its_failure_is_every_missing_items_reason() -> None:
    calls = []

    def verifier(c: Certificate) -> None:
        calls.append(1)
        c.set_check_verification(0, Verification("proved", 1.0, "m"))
        raise RuntimeError("enclosure overflow")

    cert = Certificate()
    cert.add(check_definite(np.eye(2), "a", sense="pos"))
    cert.add(check_definite(np.eye(2), "b", sense="pos"))
    cert.set_verifier(verifier)
    assert cert.check_verification(0) == Verification(
        "proved", 1.0, "m"
    )  # reached before the failure
    assert cert.check_verification(1) == Verification(
        "not-enclosed", None, "", "the verification raised RuntimeError: enclosure overflow"
    )
    assert not cert.proved and cert.as_record()["proved"] is False
    assert len(calls) == 1  # lazily, once, however often it is asked
    # a new verifier clears the old failure
    cert.set_verifier(lambda c: c.set_check_verification(1, Verification("proved", 2.0, "m")))
    assert cert.check_verification(1) == Verification("proved", 2.0, "m")


def test_without_any_verifier_items_are_not_enclosed_with_the_standard_reason() -> None:
    cert = Certificate()
    cert.add(check_definite(np.eye(2), "a", sense="pos"))
    assert cert.check_verification(0) == NOT_ENCLOSED
    cert.set_verifier(lambda c: None)  # a verifier that reaches nothing
    assert cert.check_verification(0) == NOT_ENCLOSED
    # a plain 4-tuple scalar (not a ScalarCondition) has no verification either
    plain = Certificate(scalars=[("x", 2.0, 1.0, True)])
    assert plain.scalar_verification(0) == NOT_ENCLOSED


@pytest.mark.parametrize("kind", ["check", "scalar"])
def test_set_verification_refuses_an_index_just_past_the_end(kind: str) -> None:
    cert = Certificate()
    cert.add(check_definite(np.eye(2), "a", sense="pos"))
    cert.add_scalar("s", 2.0, 1.0)
    v = Verification("proved", 1.0, "m")
    setter = cert.set_check_verification if kind == "check" else cert.set_scalar_verification
    setter(0, v)  # the last valid index
    what = "matrix check" if kind == "check" else "scalar condition"
    with pytest.raises(IndexError, match=rf"no {what} 1 \(certificate has 1\)"):
        setter(1, v)
    with pytest.raises(IndexError, match=rf"no {what} -1"):
        setter(-1, v)


def test_pickling_materialises_the_verifications_and_drops_the_closures() -> None:
    cert = Certificate()
    cert.add(
        check_definite(
            np.eye(2), "a", sense="pos", verifier=lambda: Verification("proved", 1.0, "m")
        )
    )
    cert.add_scalar("s", 2.0, 1.0, verification=lambda: Verification("proved", 1.0, "n"))
    cert.set_verifier(lambda c: None)  # a closure: not picklable itself
    back = pickle.loads(pickle.dumps(cert))
    assert back.check_verification(0) == Verification("proved", 1.0, "m")
    assert back.scalar_verification(0) == Verification("proved", 1.0, "n")
    assert back.proved and back == cert
    # never verified, nothing to verify with: still the standard "not enclosed" after a copy
    plain = Certificate()
    plain.add(check_definite(np.eye(2), "a", sense="pos"))
    assert pickle.loads(pickle.dumps(plain)).check_verification(0) == NOT_ENCLOSED


def test_a_scalar_condition_copies_with_its_verification_but_not_a_function() -> None:
    v = Verification("proved", 1.0, "m")
    sc = ScalarCondition("s", 2.0, 1.0, True, v)
    for copied in (copy.deepcopy(sc), pickle.loads(pickle.dumps(sc))):
        assert tuple(copied) == ("s", 2.0, 1.0, True) and copied.verification == v
    lazy = ScalarCondition("s", 2.0, 1.0, True, lambda: v)
    assert copy.deepcopy(lazy).verification is None
