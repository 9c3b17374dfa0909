"""The verdict rules of the claims ledger, as data types and one pure function.

A claim is judged by what the reproduction established, never by a verdict the
script names: :func:`decide` maps the kind of check (a comparison with a published
number, a named predicate, or no check at all), whether it holds, the inputs it
rests on with their :class:`~consensus_verify.paper_spec.ReconstructionStatus`,
whether an input was fitted to the compared value, the :class:`Robustness` over
guessed inputs and the :class:`Witness` of a violation to a :class:`Verdict`.

* :class:`Tolerance` -- when a computed number agrees with a published one, and why;
* :class:`Predicate` -- a named statement and its computed slack (holds iff slack >= 0,
  or > 0 when strict);
* :class:`Witness` -- values at which a relation fails, and by how much (re-checked);
* :class:`Robustness` -- the fraction of the plausible range of the guessed inputs
  where the claim holds (built from a :class:`~consensus_verify.sweep.SweepResult`).

:mod:`consensus_verify.claims` re-exports everything here.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from .paper_spec import ReconstructionStatus

if TYPE_CHECKING:
    from .sweep import SweepResult

__all__ = [
    "Verdict",
    "Tolerance",
    "Predicate",
    "Witness",
    "Robustness",
    "Input",
    "Kind",
    "decide",
    "to_jsonable",
]


class Verdict(StrEnum):
    """How a claim fared (computed by :func:`decide`, never set by hand).

    * ``reproduced`` -- an independent check that holds on verbatim/reconstructed inputs,
      or across the whole plausible range of every guessed input;
    * ``consistent`` -- holds for some plausible guesses but not across their range;
    * ``deviates`` -- does not hold (the explanation says by how much and why);
    * ``not-reproducible`` -- the check holds by construction (an input was fitted to the
      published value) or rests on an unrecoverable input; the paper would have to give more;
    * ``flaw`` -- the paper's statement is wrong: a witness violates it;
    * ``not-checked`` -- cannot be checked (the reason is given).
    """

    REPRODUCED = "reproduced"
    CONSISTENT = "consistent"
    DEVIATES = "deviates"
    NOT_REPRODUCIBLE = "not-reproducible"
    FLAW = "flaw"
    NOT_CHECKED = "not-checked"


@dataclass(frozen=True)
class Tolerance:
    """An agreement tolerance and the reason for it.

    ``kind="abs"``: ``|computed - published| <= value`` elementwise;
    ``kind="rel"``: ``|computed - published| <= value * |published|`` elementwise;
    ``kind="rounding"``: the published value is the computed one rounded to
    ``value`` decimals (the check used for printed 4-decimal numbers).
    ``why`` is mandatory: a tolerance without a reason is not a tolerance.
    """

    value: float
    kind: Literal["abs", "rel", "rounding"]
    why: str

    def __post_init__(self) -> None:
        if not self.why.strip():
            raise ValueError("a Tolerance needs a reason ('why')")
        if not (math.isfinite(self.value) and self.value >= 0):
            raise ValueError(f"tolerance value must be finite and >= 0, got {self.value}")
        if self.kind not in ("abs", "rel", "rounding"):
            raise ValueError(f"tolerance kind must be 'abs', 'rel' or 'rounding', got {self.kind!r}")

    def accepts(self, published: Any, computed: Any) -> bool:
        """True if ``computed`` agrees with ``published`` under this tolerance."""
        p = np.asarray(published, dtype=float)
        r = np.asarray(computed, dtype=float)
        if p.shape != r.shape:
            raise ValueError(
                f"published shape {p.shape} and computed shape {r.shape} differ; "
                "compare like with like"
            )
        if not np.all(np.isfinite(r)):
            return False
        if self.kind == "abs":
            return bool(np.all(np.abs(r - p) <= self.value))
        if self.kind == "rel":
            return bool(np.all(np.abs(r - p) <= self.value * np.abs(p)))
        decimals = int(self.value)
        # Half a unit of the last printed digit, plus round-off slack.
        return bool(np.all(np.abs(r - p) <= 0.5 * 10.0**-decimals * (1 + 1e-9)))

    def describe(self) -> str:
        if self.kind == "rounding":
            return f"rounds to {int(self.value)} decimals ({self.why})"
        return f"{self.kind} {self.value:g} ({self.why})"


@dataclass(frozen=True)
class Predicate:
    """A named statement and its computed slack: it holds iff ``slack > 0`` (strict) or ``>= 0``.

    The slack is the margin by which the statement holds (negative: by how much it
    fails), e.g. ``rhs - lhs`` for ``lhs <= rhs``, or the smallest eigenvalue margin
    of an LMI.  Claims whose content is an inequality, a criterion or an existence
    statement are judged by a predicate, never by ``compare`` with ``abs 0``.
    """

    name: str
    slack: float
    strict: bool = False

    def __post_init__(self) -> None:
        if not self.name.strip():
            raise ValueError("a Predicate needs a name (the statement it checks)")
        slack = float(self.slack)
        if math.isnan(slack):
            raise ValueError(f"predicate {self.name!r}: slack is NaN (the check did not compute)")
        object.__setattr__(self, "slack", slack)

    @property
    def holds(self) -> bool:
        return self.slack > 0 if self.strict else self.slack >= 0


_RELATION_RE = re.compile(r"(?<![-=<>!])(<=|>=|==|<|>)(?![=<>])")


@dataclass(frozen=True)
class Witness:
    """Values at which a relation fails: the evidence of a ``flaw``.

    ``relation`` names the relation that should hold, with exactly one comparison
    (``<=``, ``<``, ``>=``, ``>``, ``==``) between its two sides, e.g.
    ``"lhs <= rhs"`` or ``"sum|y|^2 / sum|w|^2 <= gamma^2"``; ``lhs`` and ``rhs`` are
    the two sides evaluated at ``values``.  The ledger re-checks: a witness whose
    relation actually holds is a ``ValueError``.  ``violation`` is by how much it fails.
    """

    values: Mapping[str, Any]
    relation: str
    lhs: float
    rhs: float

    def __post_init__(self) -> None:
        ops = _RELATION_RE.findall(self.relation)
        if len(ops) != 1:
            raise ValueError(
                f"witness relation {self.relation!r} must contain exactly one of "
                f"<=, <, >=, >, == (found {ops or 'none'})"
            )
        lhs, rhs = float(self.lhs), float(self.rhs)
        if math.isnan(lhs) or math.isnan(rhs):
            raise ValueError(f"witness of {self.relation!r}: lhs/rhs is NaN")
        object.__setattr__(self, "lhs", lhs)
        object.__setattr__(self, "rhs", rhs)
        object.__setattr__(self, "values", dict(self.values))
        if not self.violates:
            raise ValueError(
                f"the witness does not violate {self.relation!r}: lhs = {lhs:.6g}, "
                f"rhs = {rhs:.6g} satisfy it"
            )

    @property
    def operator(self) -> str:
        return str(_RELATION_RE.findall(self.relation)[0])

    @property
    def violates(self) -> bool:
        op, lhs, rhs = self.operator, self.lhs, self.rhs
        holds = {
            "<=": lhs <= rhs,
            "<": lhs < rhs,
            ">=": lhs >= rhs,
            ">": lhs > rhs,
            "==": lhs == rhs,
        }[op]
        return not holds

    @property
    def violation(self) -> float:
        """By how much the relation fails (``lhs - rhs`` for ``<=``/``<``, ``|lhs - rhs|`` for ``==``)."""
        op = self.operator
        if op in ("<=", "<"):
            return self.lhs - self.rhs
        if op in (">=", ">"):
            return self.rhs - self.lhs
        return abs(self.lhs - self.rhs)

    def as_dict(self) -> dict[str, Any]:
        return {
            "values": to_jsonable(self.values),
            "relation": self.relation,
            "lhs": self.lhs,
            "rhs": self.rhs,
            "violation": self.violation,
        }


@dataclass(frozen=True)
class Robustness:
    """A claim evaluated across the plausible range of its guessed inputs.

    ``varied`` maps each guessed input to its plausible range in words
    (``"pi in [0.5, 2] (published.toml [ranges])"``, see :meth:`PlausibleRange.describe`);
    ``points`` were evaluated, ``holding`` of them satisfy the claim; ``reading``
    says what "holds" means at a point.
    """

    varied: Mapping[str, str]
    points: int
    holding: int
    reading: str = ""

    def __post_init__(self) -> None:
        if not self.varied:
            raise ValueError("a Robustness record must name the varied (guessed) inputs")
        if isinstance(self.points, bool) or int(self.points) != self.points or self.points < 1:
            raise ValueError(f"robustness: points must be an integer >= 1, got {self.points!r}")
        if int(self.holding) != self.holding or not 0 <= self.holding <= self.points:
            raise ValueError(
                f"robustness: holding must be an integer in [0, points={self.points}], "
                f"got {self.holding!r}"
            )
        object.__setattr__(self, "varied", {str(k): str(v) for k, v in self.varied.items()})
        object.__setattr__(self, "points", int(self.points))
        object.__setattr__(self, "holding", int(self.holding))

    @property
    def fraction(self) -> float:
        return self.holding / self.points

    @classmethod
    def from_sweep(
        cls,
        result: SweepResult,
        holds: str | Callable[[dict[str, Any]], bool],
        varied: Mapping[str, str],
        *,
        reading: str = "",
    ) -> Robustness:
        """Count the rows of a :class:`~consensus_verify.sweep.SweepResult` where the claim holds.

        ``holds`` is the name of a boolean column or a function of a row; a row
        lacking the column is a ``ValueError`` (a missing result is not a failure).
        """
        rows = list(result.rows)
        if not rows:
            raise ValueError("robustness from an empty sweep")
        if isinstance(holds, str):
            name = holds
            missing = [i for i, r in enumerate(rows) if name not in r]
            if missing:
                raise ValueError(f"sweep rows {missing[:5]} lack the column {name!r}")
            count = sum(1 for r in rows if bool(r[name]))
            reading = reading or f"column {name!r} is true"
        else:
            count = sum(1 for r in rows if bool(holds(dict(r))))
        return cls(varied=dict(varied), points=len(rows), holding=count, reading=reading)

    def as_dict(self) -> dict[str, Any]:
        return {
            "varied": dict(self.varied),
            "points": self.points,
            "holding": self.holding,
            "fraction": self.fraction,
            "reading": self.reading,
        }


@dataclass(frozen=True)
class Input:
    """An input a claim rests on, with how it was recovered from the paper."""

    name: str
    status: ReconstructionStatus


def _inputs(claim_id: str, raw: Mapping[str, Any] | None) -> tuple[Input, ...]:
    out = []
    for name, status in (raw or {}).items():
        try:
            out.append(Input(str(name), ReconstructionStatus(status)))
        except ValueError as exc:
            allowed = ", ".join(s.value for s in ReconstructionStatus)
            raise ValueError(
                f"claim {claim_id!r}: input {name!r} has status {status!r}; allowed: {allowed}"
            ) from exc
    return tuple(out)


Kind = Literal["compare", "check", "not_checked"]


def decide(
    *,
    kind: Kind,
    holds: bool | None,
    inputs: Iterable[Input] = (),
    fitted: str | None = None,
    robustness: Robustness | None = None,
    witness: Witness | None = None,
) -> Verdict:
    """The verdict rules (pure; the only place a verdict is made).

    1. ``not_checked`` -> not-checked.
    2. ``fitted`` (not independent) -> not-reproducible, never reproduced.
    3. any ``unrecoverable`` input -> not-reproducible.
    4. a failing ``check`` with a witness -> flaw (without a witness: see 6).
    5. holds: no ``guess`` input -> reproduced; with a guess, ``robustness`` is required:
       fraction 1 -> reproduced, 0 < fraction < 1 -> consistent, 0 -> deviates.
    6. does not hold: deviates; with a guess input, ``robustness`` is required, and a
       fraction > 0 -> consistent (it holds for some plausible guesses).
    """
    if kind == "not_checked":
        return Verdict.NOT_CHECKED
    if kind not in ("compare", "check"):
        raise ValueError(f"kind must be 'compare', 'check' or 'not_checked', got {kind!r}")
    if holds is None:
        raise ValueError("decide: a compare/check claim needs holds=True/False")
    statuses = {i.status for i in inputs}
    if fitted is not None:
        return Verdict.NOT_REPRODUCIBLE
    if ReconstructionStatus.UNRECOVERABLE in statuses:
        return Verdict.NOT_REPRODUCIBLE
    if witness is not None:
        if holds:
            raise ValueError("a witness was given, but the claim holds: a witness must violate it")
        if kind != "check":
            raise ValueError("a witness belongs to check(), not compare()")
        return Verdict.FLAW
    guessed = ReconstructionStatus.GUESS in statuses
    if guessed and robustness is None:
        raise ValueError(
            "the claim rests on a 'guess' input: give robustness=Robustness(...) over its "
            "plausible range (published.toml [ranges])"
        )
    if holds:
        if not guessed or robustness is None:
            return Verdict.REPRODUCED
        if robustness.holding == robustness.points:
            return Verdict.REPRODUCED
        return Verdict.CONSISTENT if robustness.holding > 0 else Verdict.DEVIATES
    if guessed and robustness is not None and robustness.holding > 0:
        return Verdict.CONSISTENT
    return Verdict.DEVIATES


def to_jsonable(obj: Any) -> Any:
    """Convert numpy arrays/scalars, enums, tuples and paths into JSON-ready values."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return to_jsonable(obj.item())
    if isinstance(obj, StrEnum):
        return obj.value
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, float) and not math.isfinite(obj):
        return None if math.isnan(obj) else ("inf" if obj > 0 else "-inf")
    if isinstance(obj, complex):
        return {"re": obj.real, "im": obj.imag}
    return obj

