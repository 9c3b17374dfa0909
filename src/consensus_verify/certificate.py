"""Certificates: every LMI solution is re-checked by eigenvalues, with a margin.

Solver status is not proof.  A synthesis routine in this package returns its
gains together with a :class:`Certificate`: a list of :class:`InequalityCheck`
objects, each built by assembling one matrix inequality from the returned
numbers with plain numpy and computing its extreme eigenvalue.  A check passes
only if the inequality holds with a strictly positive margin
(``margin > tol``), so round-off at the feasibility boundary is never taken for
feasibility.

:func:`solve_checked` wraps ``cvxpy.Problem.solve``: it reports the status,
solver and solve time, and raises :class:`SynthesisError` for any status other
than ``optimal`` (``optimal_inaccurate`` included) unless the caller opts in to
inspecting inaccurate solutions, which then must still pass the certificate.

Verified margins (issue 13).  The float check is not a proof: neither the assembly
of an inequality nor the eigenvalue carries a checked rounding bound.  A certify
function may therefore attach a *verifier* to its certificate
(:meth:`Certificate.set_verifier`); it runs on demand (:meth:`Certificate.verify`,
:attr:`Certificate.proved`, :meth:`Certificate.as_record`) and records, for every
matrix check and every scalar condition, a :class:`Verification`: the rigorous
lower bound of the margin computed in enclosure arithmetic with Rump's verified
Cholesky test (:mod:`consensus_verify.verified`), or the reason why the item is not
proved.  The float margins and ``valid`` are unchanged by it; ``proved`` is true
only when every item is verified.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "SynthesisError",
    "InfeasibleError",
    "InequalityCheck",
    "Certificate",
    "SolveReport",
    "Verification",
    "NOT_ENCLOSED",
    "ScalarCondition",
    "check_definite",
    "exact_comparison",
    "solve_checked",
    "DEFAULT_MARGIN",
]

#: Default margin for re-checked inequalities: an eigenvalue must clear zero by
#: this much (absolute, after the inequality is scaled as the caller states).
#: Clarabel's default feasibility tolerance is 1e-8; a margin 1e3 larger keeps
#: a certificate away from what the interior-point iterate can fake.
DEFAULT_MARGIN = 1e-7


class SynthesisError(RuntimeError):
    """The LMI could not be solved to a usable accuracy (status named in the message)."""


class InfeasibleError(SynthesisError):
    """The LMI is infeasible; ``reason`` says why where a reason can be given."""

    def __init__(self, message: str, reason: str | None = None) -> None:
        super().__init__(message if reason is None else f"{message}: {reason}")
        self.reason = reason


@dataclass(frozen=True)
class InequalityCheck:
    """One matrix inequality re-checked by eigenvalues.

    ``sense`` is ``"neg"`` for ``M < 0`` (margin = ``-lambda_max(M)``) or ``"pos"``
    for ``M > 0`` (margin = ``lambda_min(M)``).  ``passed`` is ``margin > tol``.
    """

    name: str
    sense: Literal["neg", "pos"]
    extreme_eigenvalue: float
    margin: float
    tol: float
    size: int
    #: lazy rigorous verification (issue 13): returns the :class:`Verification` of this
    #: inequality; travels with the check when it is copied into another certificate
    verifier: Callable[[], Verification] | None = field(default=None, compare=False, repr=False)

    @property
    def passed(self) -> bool:
        return bool(self.margin > self.tol)

    def __getstate__(self) -> dict[str, Any]:
        # the lazy verifier is usually a closure: not pickled (a certificate materialises its
        # verifications before pickling, see Certificate.__getstate__)
        state = dict(self.__dict__)
        state["verifier"] = None
        return state

    def as_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "sense": self.sense,
            "extreme_eigenvalue": self.extreme_eigenvalue,
            "margin": self.margin,
            "tol": self.tol,
            "size": self.size,
            "passed": self.passed,
        }


def check_definite(
    matrix: ArrayLike,
    name: str,
    *,
    sense: Literal["neg", "pos"] = "neg",
    tol: float = DEFAULT_MARGIN,
    symmetry_tol: float = 1e-8,
    enclosure: Callable[[], Any] | None = None,
    margin_scale: float = 1.0,
    verifier: Callable[[], Verification] | None = None,
) -> InequalityCheck:
    """Re-check ``matrix < 0`` (``sense="neg"``) or ``matrix > 0`` without a solver.

    The matrix must be symmetric to ``symmetry_tol`` relative to its norm (an
    asymmetric "LMI" is an assembly bug, reported as ``ValueError``); it is
    symmetrised and its extreme eigenvalue computed with ``numpy.linalg.eigvalsh``.

    ``enclosure`` (issue 13): a function returning a
    :class:`consensus_verify.verified.IMat` that contains the *exact* matrix of the
    inequality assembled from the data (rounding bounded); it is called only when the
    check's :class:`Verification` is asked for, and tested with the verified Cholesky
    criterion.  ``margin_scale > 0``: the float margin is that of ``matrix``, which the
    caller may have divided by ``margin_scale`` relative to the enclosed one; the
    rigorous margin is reported in the float margin's units (divided, rounded down).
    ``verifier``: instead of ``enclosure``, a function returning the
    :class:`Verification` itself.
    """
    M = np.asarray(matrix, dtype=float)
    if M.ndim != 2 or M.shape[0] != M.shape[1]:
        raise ValueError(f"inequality {name!r} must be a square matrix, got shape {M.shape}")
    if not np.all(np.isfinite(M)):
        raise ValueError(f"inequality {name!r} contains NaN or inf")
    scale = max(1.0, float(np.linalg.norm(M, ord=np.inf)))
    asym = float(np.linalg.norm(M - M.T, ord=np.inf))
    if asym > symmetry_tol * scale:
        raise ValueError(f"inequality {name!r} is not symmetric (asymmetry {asym:.2e})")
    eig = np.linalg.eigvalsh((M + M.T) / 2)
    if sense == "neg":
        extreme = float(eig[-1])
        margin = -extreme
    elif sense == "pos":
        extreme = float(eig[0])
        margin = extreme
    else:  # pragma: no cover - guarded by the Literal type
        raise ValueError(f"sense must be 'neg' or 'pos', got {sense!r}")
    if enclosure is not None and verifier is not None:
        raise ValueError("give either enclosure or verifier, not both")
    ver = verifier if enclosure is None else _enclosure_verifier(enclosure, sense, float(margin_scale), margin)
    return InequalityCheck(name, sense, extreme, margin, tol, M.shape[0], ver)


def _enclosure_verifier(
    enclosure: Callable[[], Any], sense: Literal["neg", "pos"], scale: float, float_margin: float
) -> Callable[[], Verification]:
    if not scale > 0:
        raise ValueError(f"scale must be > 0, got {scale}")

    def run() -> Verification:
        from .verified.checks import definite_verification
        from .verified.definite import verify_positive_definite

        enc = enclosure()
        if sense == "neg":
            enc = -enc
        # the float margin (times the scale) estimates lambda_min of the enclosed matrix: it only
        # chooses the Cholesky shift, the bound does not rely on it
        res = verify_positive_definite(enc.sym(), estimate=[float_margin * scale])[0]
        v = definite_verification(res)
        if scale != 1.0 and v.margin is not None:
            m = float(np.nextafter(v.margin / scale, -np.inf))
            v = Verification(v.status, m, v.method, v.reason)
        return v

    return run


class ScalarCondition(tuple):  # type: ignore[type-arg]
    """A scalar condition ``(name, value, threshold, passed)`` (a plain 4-tuple to every reader).

    Carries its :class:`Verification` (or a function computing it) as the attribute
    ``verification`` so that it survives copying into another certificate.
    """

    verification: Verification | Callable[[], Verification] | None

    def __new__(
        cls,
        name: str,
        value: float,
        threshold: float,
        passed: bool,
        verification: Verification | Callable[[], Verification] | None = None,
    ) -> ScalarCondition:
        obj = super().__new__(cls, (name, value, threshold, passed))
        obj.verification = verification
        return obj

    def __reduce__(self) -> tuple[Any, ...]:
        v = self.verification if isinstance(self.verification, Verification) else None
        return (ScalarCondition, (*tuple(self), v))


def exact_comparison(value: float, threshold: float, *, greater: bool = True) -> Verification:
    """Verification of ``value > threshold`` (or ``<``) for values that are exact data (floats as given).

    The float comparison is then exact; the margin ``value - threshold`` is rounded down.
    """
    d = value - threshold if greater else threshold - value  # one rounding: its predecessor is a lower bound
    m = float(np.nextafter(d, -np.inf)) if d != 0 else 0.0
    if d > 0:
        return Verification("proved", m, "exact comparison of given floats")
    return Verification("disproved", m, "exact comparison of given floats", "the condition fails for the given values")


VerificationStatus = Literal["proved", "disproved", "undecided", "not-enclosed"]


@dataclass(frozen=True)
class Verification:
    """The rigorous verdict on one certificate item (issue 13).

    ``verified`` is true iff the inequality is proved (``status == "proved"``);
    ``margin`` is a rigorous lower bound of the item's margin in the same units as
    the float margin (``None`` when nothing could be enclosed); ``method`` names
    the enclosure and test used; ``reason`` says why an item is not proved (or
    states a caveat of a proved one).
    """

    status: VerificationStatus
    margin: float | None = None
    method: str = ""
    reason: str = ""

    @property
    def verified(self) -> bool:
        return self.status == "proved"


#: The verification of an item nobody enclosed.
NOT_ENCLOSED = Verification(
    "not-enclosed", None, "", "no rigorous enclosure of this inequality was computed"
)


@dataclass
class Certificate:
    """The solver-independent evidence for a synthesis result.

    ``checks`` are matrix inequalities; ``scalars`` are scalar conditions such as
    ``alpha_1**eta * alpha_2**(1-eta) > 1`` recorded as (name, value, threshold,
    passed).  ``valid`` is true only if every check and every scalar condition passed.
    """

    checks: list[InequalityCheck] = field(default_factory=list)
    scalars: list[tuple[str, float, float, bool]] = field(default_factory=list)
    check_verifications: dict[int, Verification] = field(default_factory=dict, compare=False, repr=False)
    scalar_verifications: dict[int, Verification] = field(default_factory=dict, compare=False, repr=False)
    _verifier: Callable[[Certificate], None] | None = field(default=None, compare=False, repr=False)
    _verified_done: bool = field(default=False, compare=False, repr=False)
    _less_scalars: set[int] = field(default_factory=set, compare=False, repr=False)
    _verifier_error: str = field(default="", compare=False, repr=False)

    def add(self, check: InequalityCheck) -> InequalityCheck:
        self.checks.append(check)
        return check

    def extend(self, checks: Iterable[InequalityCheck]) -> None:
        self.checks.extend(checks)

    def add_scalar(
        self,
        name: str,
        value: float,
        threshold: float,
        *,
        greater: bool = True,
        exact: bool = False,
        verification: Verification | Callable[[], Verification] | None = None,
    ) -> bool:
        """Record the scalar condition ``value > threshold`` (or ``<`` if not ``greater``).

        ``exact=True``: ``value`` and ``threshold`` are exact data (not computed), so
        the comparison itself is the proof (:func:`exact_comparison`).  Otherwise a
        ``verification`` (or a function returning it) may be given.
        """
        passed = bool(value > threshold) if greater else bool(value < threshold)
        if exact and verification is None:
            verification = exact_comparison(float(value), float(threshold), greater=greater)
        self.scalars.append(ScalarCondition(name, float(value), float(threshold), passed, verification))
        if not greater:
            self._less_scalars.add(len(self.scalars) - 1)
        return passed

    @property
    def valid(self) -> bool:
        return bool(self.checks or self.scalars) and all(c.passed for c in self.checks) and all(
            s[3] for s in self.scalars
        )

    @property
    def min_margin(self) -> float:
        """Smallest eigenvalue margin over all matrix checks (``nan`` if there are none)."""
        return min((c.margin for c in self.checks), default=float("nan"))

    def failures(self) -> list[str]:
        out = [f"{c.name}: margin {c.margin:.3e} <= tol {c.tol:.1e}" for c in self.checks if not c.passed]
        out += [f"{n}: {v:.6g} vs {t:.6g}" for n, v, t, ok in self.scalars if not ok]
        return out

    def summary(self) -> str:
        state = "valid" if self.valid else "INVALID"
        return (
            f"certificate {state}: {len(self.checks)} matrix checks, min margin "
            f"{self.min_margin:.3e}; {len(self.scalars)} scalar conditions"
        )

    def __getstate__(self) -> dict[str, Any]:
        """Pickling materialises every verification first (verifiers are closures, not pickled)."""
        for i in range(len(self.checks)):
            self.check_verification(i)
        for i in range(len(self.scalars)):
            self.scalar_verification(i)
        state = dict(self.__dict__)
        state["_verifier"] = None  # without a verifier, verify() has nothing left to run
        return state

    # ------------------------------------------------------------------ verification
    def set_verifier(self, verifier: Callable[[Certificate], None]) -> None:
        """Attach the function that fills the verifications (run once, on demand)."""
        self._verifier = verifier
        self._verified_done = False
        self._verifier_error = ""

    def set_check_verification(self, index: int, verification: Verification) -> None:
        if not 0 <= index < len(self.checks):
            raise IndexError(f"no matrix check {index} (certificate has {len(self.checks)})")
        self.check_verifications[index] = verification

    def set_scalar_verification(self, index: int, verification: Verification) -> None:
        if not 0 <= index < len(self.scalars):
            raise IndexError(f"no scalar condition {index} (certificate has {len(self.scalars)})")
        self.scalar_verifications[index] = verification

    def verify(self) -> Certificate:
        """Run the verifier (once); an item it leaves out falls back to its own verifier, else not enclosed.

        A verifier that raises leaves every item it did not reach to its own verifier
        or not enclosed, with the exception as the reason (a failed enclosure is never
        a proof).
        """
        if self._verifier is not None and not self._verified_done:
            self._verified_done = True
            try:
                self._verifier(self)
            except Exception as exc:  # noqa: BLE001 - recorded as the reason, never a proof
                self._verifier_error = f"the verification raised {type(exc).__name__}: {exc}"
        return self

    def _missing(self) -> Verification:
        if self._verifier_error:
            return Verification("not-enclosed", None, "", self._verifier_error)
        return NOT_ENCLOSED

    def check_verification(self, index: int) -> Verification:
        """The verification of matrix check ``index`` (the certificate's verifier, else the check's own)."""
        self.verify()
        v = self.check_verifications.get(index)
        if v is None:
            own = self.checks[index].verifier
            if own is None:
                return self._missing()
            v = _run_safely(own)
            self.check_verifications[index] = v
        return v

    def scalar_verification(self, index: int) -> Verification:
        """The verification of scalar condition ``index`` (the verifier's, else the condition's own)."""
        self.verify()
        v = self.scalar_verifications.get(index)
        if v is None:
            own = getattr(self.scalars[index], "verification", None)
            if own is None:
                return self._missing()
            v = own if isinstance(own, Verification) else _run_safely(own)
            self.scalar_verifications[index] = v
        return v

    @property
    def proved(self) -> bool:
        """True iff the certificate has items and every one is verified (rigorously proved).

        Independent of the float ``tol``: a rigorous margin ``> 0`` proves the strict
        inequality whatever the float margin was.
        """
        self.verify()
        if not (self.checks or self.scalars):
            return False
        return all(self.check_verification(i).verified for i in range(len(self.checks))) and all(
            self.scalar_verification(i).verified for i in range(len(self.scalars))
        )

    def unproved(self) -> list[str]:
        """``"name: reason"`` for every item that is not verified."""
        self.verify()
        out = []
        for i, c in enumerate(self.checks):
            v = self.check_verification(i)
            if not v.verified:
                out.append(f"{c.name}: {v.status} ({v.reason})")
        for i, sc in enumerate(self.scalars):
            v = self.scalar_verification(i)
            if not v.verified:
                out.append(f"{sc[0]}: {v.status} ({v.reason})")
        return out

    @property
    def min_verified_margin(self) -> float:
        """Smallest rigorous margin over the matrix checks (``nan`` if any is not enclosed)."""
        self.verify()
        ms = [self.check_verification(i).margin for i in range(len(self.checks))]
        if not ms or any(m is None for m in ms):
            return float("nan")
        return min(float(m) for m in ms if m is not None)

    def as_record(self) -> dict[str, Any]:
        """``{"proved", "inequalities": [{"name", "float_margin", "verified_margin", "verified", ...}]}``.

        One entry per matrix check (``float_margin`` = the eigenvalue margin) and per
        scalar condition (``float_margin = value - threshold``, or ``threshold -
        value`` for a ``<`` condition, as recorded); further keys ``kind``,
        ``status``, ``method``, ``reason``.  ``verified_margin`` is ``None`` when not
        enclosed.  Deterministic (no timings).
        """
        self.verify()
        items: list[dict[str, Any]] = []
        for i, c in enumerate(self.checks):
            v = self.check_verification(i)
            items.append(_record_item(c.name, "matrix", c.margin, v))
        for i, (name, value, thr, _ok) in enumerate(self.scalars):
            v = self.scalar_verification(i)
            fm = thr - value if i in self._less_scalars else value - thr
            items.append(_record_item(name, "scalar", fm, v))
        return {"proved": self.proved, "inequalities": items}

    def as_dict(self) -> dict[str, Any]:
        return {
            "valid": self.valid,
            "min_margin": self.min_margin,
            "checks": [c.as_dict() for c in self.checks],
            "scalars": [
                {"name": n, "value": v, "threshold": t, "passed": ok} for n, v, t, ok in self.scalars
            ],
        }


@dataclass(frozen=True)
class SolveReport:
    """What the solver said: status, solver name, solve time (s), optimal value."""

    status: str
    solver: str
    solve_time: float | None
    value: float | None
    num_iters: int | None = None


_ACCEPTED = ("optimal",)
_INACCURATE = ("optimal_inaccurate", "infeasible_inaccurate", "unbounded_inaccurate")


def solve_checked(
    problem: Any,
    *,
    solver: str = "CLARABEL",
    accept_inaccurate: bool = False,
    solver_options: dict[str, Any] | None = None,
    what: str = "LMI",
) -> SolveReport:
    """Solve a ``cvxpy.Problem`` and refuse any status other than ``optimal``.

    * ``infeasible`` raises :class:`InfeasibleError`;
    * ``*_inaccurate`` raises :class:`SynthesisError` unless ``accept_inaccurate``
      (the caller must then certify the returned values itself);
    * a solver exception is re-raised as :class:`SynthesisError` naming the solver.
    """
    import cvxpy as cp

    opts = dict(solver_options or {})
    try:
        problem.solve(solver=solver, **opts)
    except cp.error.SolverError as exc:
        raise SynthesisError(f"{what}: solver {solver} failed: {exc}") from exc
    status = str(problem.status)
    stats = problem.solver_stats
    report = SolveReport(
        status=status,
        solver=solver,
        solve_time=getattr(stats, "solve_time", None),
        value=None if problem.value is None else float(problem.value),
        num_iters=getattr(stats, "num_iters", None),
    )
    if status in _ACCEPTED:
        return report
    if status in ("infeasible",):
        raise InfeasibleError(f"{what} is infeasible (solver {solver}, status {status!r})")
    if status in _INACCURATE and accept_inaccurate and status == "optimal_inaccurate":
        return report
    raise SynthesisError(f"{what}: solver {solver} returned status {status!r}, not 'optimal'")


def _run_safely(f: Callable[[], Verification]) -> Verification:
    try:
        return f()
    except Exception as exc:  # noqa: BLE001 - a failed enclosure is never a proof
        return Verification("not-enclosed", None, "", f"the verification raised {type(exc).__name__}: {exc}")


def _finite_or_none(x: float | None) -> float | None:
    if x is None:
        return None
    xf = float(x)
    return xf if np.isfinite(xf) else None


def _record_item(name: str, kind: str, float_margin: float, v: Verification) -> dict[str, Any]:
    return {
        "name": name,
        "kind": kind,
        "float_margin": _finite_or_none(float_margin),
        "verified_margin": _finite_or_none(v.margin),
        "verified": v.verified,
        "status": v.status,
        "method": v.method,
        "reason": v.reason,
    }
