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
"""

from __future__ import annotations

from collections.abc import Iterable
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
    "check_definite",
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

    @property
    def passed(self) -> bool:
        return bool(self.margin > self.tol)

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
) -> InequalityCheck:
    """Re-check ``matrix < 0`` (``sense="neg"``) or ``matrix > 0`` without a solver.

    The matrix must be symmetric to ``symmetry_tol`` relative to its norm (an
    asymmetric "LMI" is an assembly bug, reported as ``ValueError``); it is
    symmetrised and its extreme eigenvalue computed with ``numpy.linalg.eigvalsh``.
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
    return InequalityCheck(name, sense, extreme, margin, tol, M.shape[0])


@dataclass
class Certificate:
    """The solver-independent evidence for a synthesis result.

    ``checks`` are matrix inequalities; ``scalars`` are scalar conditions such as
    ``alpha_1**eta * alpha_2**(1-eta) > 1`` recorded as (name, value, threshold,
    passed).  ``valid`` is true only if every check and every scalar condition passed.
    """

    checks: list[InequalityCheck] = field(default_factory=list)
    scalars: list[tuple[str, float, float, bool]] = field(default_factory=list)

    def add(self, check: InequalityCheck) -> InequalityCheck:
        self.checks.append(check)
        return check

    def extend(self, checks: Iterable[InequalityCheck]) -> None:
        self.checks.extend(checks)

    def add_scalar(self, name: str, value: float, threshold: float, *, greater: bool = True) -> bool:
        """Record the scalar condition ``value > threshold`` (or ``<`` if not ``greater``)."""
        passed = bool(value > threshold) if greater else bool(value < threshold)
        self.scalars.append((name, float(value), float(threshold), passed))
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
