"""The claims ledger: one published statement of a paper, checked -- and the verdict computed.

A *claim* is one statement a paper makes -- a number in a table, a curve in a
figure, a step in a proof.  A reproduction script records what it computed and
what that rests on; the **verdict is always computed by the ledger**
(:func:`decide`), never passed by the script.  Three entry points:

* :meth:`Ledger.compare` -- a published number against the computed one; it holds
  iff the :class:`Tolerance` accepts the computed value;
* :meth:`Ledger.check` -- a statement (an inequality, a criterion, an existence
  claim) judged by a named :class:`Predicate` with its computed slack; a failing
  predicate with a :class:`Witness` (values, relation, by how much) is a ``flaw``;
* :meth:`Ledger.not_checked` -- a claim that cannot be checked, with the reason.

Each claim names the inputs it rests on with their :class:`ReconstructionStatus`
(``inputs={"K": "reconstructed"}``); ``fitted="..."`` says that an input was
chosen from the very value the claim compares against (the check then cannot
fail, so it is never a reproduction); a claim resting on a ``guess`` carries a
:class:`Robustness` record: the plausible range of each guessed input (from the
``[ranges]`` table of ``published.toml``) and the fraction of it where the claim
holds.

Published values are *data*: they are read from
``reproductions/<paper>/published.toml`` (see :func:`load_paper_spec`) and are
never written in library code.  The layout::

    [paper]
    id = "fan"
    title = "..."
    authors = "..."
    source = "..."              # optional: the source text the quotes come from

    [ranges.pi]                 # the plausible range of a guessed input, with the reason
    low = 0.5
    high = 2.0                  # or: values = [...]; or: text = "the 272 graphs that fit zeta"
    why = "the paper prints only the product pi * beta"

    [[claims]]
    id = "reduced-laplacian-eigenvalues"
    where = "Sec. 5, below eq. (34)"
    statement = "The eigenvalues of the reduced Laplacian are all equal to 5."
    published = { value = [5, 5, 5, 5], units = "", quote = "lambda2 = ... = lambda5 = 5" }
    covers = ["F5.3"]           # ids of reproductions/<paper>/inventory.toml
    main = true                 # optional: one of the main numbers (summary table of the report)

    [[reconstruction]]
    item = "eq. (10), Psi_1"
    status = "structure"        # verbatim | structure | reconstructed | guess | unrecoverable
    how = "OCR skeleton fits exactly one standard form"

``reproductions/<paper>/inventory.toml`` (optional) lists the paper's checkable
items (``[[item]]`` with ``id``, ``kind`` Q/T/S/N/G, ``where``, ``what``,
``checkable``, ``why``); :meth:`Ledger.coverage` counts the checkable items
settled by a claim with a verdict other than ``not-checked``.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from collections.abc import Callable, Iterable, Mapping
from dataclasses import asdict, dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

if TYPE_CHECKING:
    from .sweep import SweepResult

__all__ = [
    "Verdict",
    "ReconstructionStatus",
    "Published",
    "Tolerance",
    "Predicate",
    "Witness",
    "Robustness",
    "Input",
    "Evidence",
    "ClaimSpec",
    "Claim",
    "Change",
    "Figure",
    "PropertyCheck",
    "ReconstructionItem",
    "InventoryItem",
    "PlausibleRange",
    "PaperSpec",
    "Ledger",
    "decide",
    "default_headline",
    "load_paper_spec",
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


class ReconstructionStatus(StrEnum):
    """How an item of a paper (an equation, a parameter) was recovered from its text."""

    VERBATIM = "verbatim"  # readable in the source text
    STRUCTURE = "structure"  # the garble's skeleton fits exactly one standard form
    RECONSTRUCTED = "reconstructed"  # derived from theory; the paper's form cannot be read
    GUESS = "guess"  # a documented choice, not the paper's
    UNRECOVERABLE = "unrecoverable"


@dataclass(frozen=True)
class Published:
    """A published value: the number(s), their units and the words they came from."""

    value: Any
    units: str = ""
    quote: str = ""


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


@dataclass
class Evidence:
    """What backs a verdict: named numbers, figure names, and free text (a proof, a witness).

    Numbers must not contain wall or solver times (use :meth:`Ledger.timing`), so that
    ``claims.json`` is byte-identical between two runs with the same seed.
    """

    numbers: dict[str, Any] = field(default_factory=dict)
    figures: list[str] = field(default_factory=list)
    text: str = ""

    def is_empty(self) -> bool:
        return not (self.numbers or self.figures or self.text.strip())


@dataclass(frozen=True)
class ClaimSpec:
    """A claim as the paper states it (read from ``published.toml``)."""

    id: str
    paper: str
    where: str
    statement: str
    published: Published | None = None
    covers: tuple[str, ...] = ()
    main: bool = False  # one of the paper's main numbers: shown in the report's summary table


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


#: Verdicts that need an explanation from the script.
_NEEDS_EXPLANATION = {
    Verdict.DEVIATES,
    Verdict.NOT_REPRODUCIBLE,
    Verdict.FLAW,
    Verdict.NOT_CHECKED,
}


def _short(value: Any, digits: int = 6, limit: int = 60) -> str:
    """A compact one-line rendering of a value for headlines."""
    v = to_jsonable(value)
    if isinstance(v, float):
        text = f"{v:.{digits}g}"
    elif isinstance(v, dict):
        text = ", ".join(f"{k} = {_short(x, digits, limit)}" for k, x in v.items())
    elif isinstance(v, list):
        text = "[" + ", ".join(_short(x, digits, limit) for x in v) + "]"
    else:
        text = str(v)
    return text if len(text) <= limit else text[: limit - 1] + "…"


def _first_sentence(text: str, limit: int = 140) -> str:
    line = " ".join(text.split())
    m = re.search(r"(?<=[.;])\s", line)
    if m and m.start() < limit:
        line = line[: m.start()]
    return line if len(line) <= limit else line[: limit - 1] + "…"


def default_headline(claim: Claim) -> str:
    """One line: the verdict plus the key number or the witness."""
    v = claim.verdict.value
    if claim.verdict is Verdict.NOT_CHECKED:
        return f"{v}: {_first_sentence(claim.explanation)}"
    if claim.witness is not None:
        w = claim.witness
        where = f"at {_short(w.values, 4, 70)}, " if w.values else ""
        return (
            f"{v}: {where}{w.relation} fails: {w.lhs:.4g} vs {w.rhs:.4g} "
            f"(violated by {w.violation:.3g})"
        )
    if claim.predicate is not None:
        p = claim.predicate
        text = f"{v}: {p.name} (slack {p.slack:.3g})"
    elif claim.spec.published is not None:
        units = f" {claim.spec.published.units}" if claim.spec.published.units else ""
        text = (
            f"{v}: {_short(claim.computed, 6, 50)}{units} computed vs "
            f"{_short(claim.spec.published.value, 6, 50)} published"
        )
    else:
        text = f"{v}: {_short(claim.computed)}"
    if claim.robustness is not None:
        r = claim.robustness
        text += f"; holds at {r.holding}/{r.points} plausible points"
    if claim.fitted is not None:
        text += f"; by construction ({_first_sentence(claim.fitted, 80)})"
    return text


@dataclass
class Claim:
    """A checked claim; the verdict is computed from the evidence (:func:`decide`)."""

    spec: ClaimSpec
    kind: Kind
    method: str
    computed: Any = None
    inputs: tuple[Input, ...] = ()
    fitted: str | None = None
    tolerance: Tolerance | None = None
    predicate: Predicate | None = None
    witness: Witness | None = None
    robustness: Robustness | None = None
    certificate: dict[str, Any] | None = None
    headline: str = ""
    explanation: str = ""
    evidence: Evidence = field(default_factory=Evidence)
    verdict: Verdict = field(init=False)

    def __post_init__(self) -> None:
        cid = self.spec.id
        if self.kind != "not_checked" and not self.method.strip():
            raise ValueError(f"claim {cid!r}: name the method that computes it")
        if self.fitted is not None and not str(self.fitted).strip():
            raise ValueError(f"claim {cid!r}: fitted= must say what was fitted to what")
        holds: bool | None = None
        if self.kind == "compare":
            if self.spec.published is None:
                raise ValueError(f"claim {cid!r} has no published value to compare with")
            if self.tolerance is None:
                raise ValueError(f"claim {cid!r}: compare needs a tolerance")
            holds = self.tolerance.accepts(self.spec.published.value, self.computed)
        elif self.kind == "check":
            if self.predicate is None:
                raise ValueError(f"claim {cid!r}: check needs a predicate")
            holds = self.predicate.holds
        try:
            self.verdict = decide(
                kind=self.kind,
                holds=holds,
                inputs=self.inputs,
                fitted=self.fitted,
                robustness=self.robustness,
                witness=self.witness,
            )
        except ValueError as exc:
            raise ValueError(f"claim {cid!r}: {exc}") from exc
        if self.verdict in _NEEDS_EXPLANATION and not self.explanation.strip():
            what = {
                Verdict.NOT_REPRODUCIBLE: "say what the paper would have to give",
                Verdict.DEVIATES: "explain the deviation",
                Verdict.FLAW: "state the flaw",
                Verdict.NOT_CHECKED: "give the reason",
            }[self.verdict]
            raise ValueError(
                f"claim {cid!r} comes out {self.verdict.value!r}: {what} (explanation=...)"
            )
        if "\n" in self.headline:
            raise ValueError(f"claim {cid!r}: a headline is one line")
        if not self.headline.strip():
            self.headline = default_headline(self)

    @property
    def id(self) -> str:
        return self.spec.id

    @property
    def independent(self) -> bool:
        return self.fitted is None

    @property
    def holds(self) -> bool | None:
        if self.predicate is not None:
            return self.predicate.holds
        if self.kind == "compare" and self.tolerance is not None and self.spec.published:
            return self.tolerance.accepts(self.spec.published.value, self.computed)
        return None

    def as_dict(self) -> dict[str, Any]:
        """The claim as a JSON-ready dict, with the field order of ``claims.json``."""
        pub = self.spec.published
        return to_jsonable(
            {
                "id": self.spec.id,
                "where": self.spec.where,
                "statement": self.spec.statement,
                "covers": list(self.spec.covers),
                "inputs": {i.name: i.status.value for i in self.inputs},
                "independent": self.independent,
                "fitted": self.fitted,
                "verdict": self.verdict.value,
                "headline": self.headline,
                "published": None if pub is None else asdict(pub),
                "computed": self.computed,
                "tolerance": None if self.tolerance is None else asdict(self.tolerance),
                "predicate": None
                if self.predicate is None
                else {"name": self.predicate.name, "strict": self.predicate.strict},
                "slack": None if self.predicate is None else self.predicate.slack,
                "robustness": None if self.robustness is None else self.robustness.as_dict(),
                "witness": None if self.witness is None else self.witness.as_dict(),
                "certificate": self.certificate,
                "method": self.method,
                "explanation": self.explanation,
                "evidence": asdict(self.evidence),
            }
        )


@dataclass(frozen=True)
class Change:
    """A verdict that changed since the previous report, and why."""

    claim: str
    previous: str
    why: str


@dataclass(frozen=True)
class Figure:
    """A regenerated figure, stored as an SVG string.

    ``checked`` is true when the figure came as a matplotlib Figure and passed
    :func:`consensus_verify.figure_lint.figure_problems`; an SVG string cannot be checked.
    """

    name: str
    caption: str
    svg: str
    checked: bool = False


@dataclass(frozen=True)
class PropertyCheck:
    """A property test that guards a paper's derivation, and how it fared.

    ``guards`` names the equation or proof step the test guards (its group on the
    report), ``claims`` the claim ids it supports, ``exhibits_flaw`` marks a test
    whose purpose is to exhibit a flaw of the paper (set from pytest markers, see
    :func:`consensus_verify.runner.run_properties`).
    """

    test: str
    statement: str
    outcome: str  # "passed" | "failed" | "skipped" | "error" | "xfailed" | "xpassed"
    examples: int | None
    duration: float
    guards: str = ""
    claims: tuple[str, ...] = ()
    exhibits_flaw: bool = False


@dataclass(frozen=True)
class ReconstructionItem:
    """How one item of the paper was recovered (see :class:`ReconstructionStatus`)."""

    item: str
    status: ReconstructionStatus
    how: str


INVENTORY_KINDS = {
    "Q": "qualitative statement",
    "T": "theorem or lemma",
    "S": "proof or modelling step",
    "N": "number",
    "G": "figure",
}


@dataclass(frozen=True)
class InventoryItem:
    """One checkable item of a paper (``reproductions/<paper>/inventory.toml``)."""

    id: str
    kind: str
    where: str
    what: str
    checkable: bool = True
    why: str = ""


@dataclass(frozen=True)
class PlausibleRange:
    """The plausible range of a guessed input (``[ranges.<name>]`` of ``published.toml``)."""

    name: str
    why: str
    low: float | None = None
    high: float | None = None
    values: tuple[Any, ...] = ()
    text: str = ""

    def describe(self) -> str:
        """``"pi in [0.5, 2] (why)"``: the words a :class:`Robustness` ``varied`` entry takes."""
        if self.text:
            rng = self.text
        elif self.values:
            rng = f"{self.name} in {{{', '.join(_short(v) for v in self.values)}}}"
        else:
            rng = f"{self.name} in [{self.low:g}, {self.high:g}]"
        return f"{rng} ({self.why}; published.toml [ranges])"


@dataclass(frozen=True)
class PaperSpec:
    """A paper's metadata, its published claims, inventory, ranges and reconstruction items."""

    id: str
    title: str
    authors: str
    source: str | None
    claims: tuple[ClaimSpec, ...]
    reconstruction: tuple[ReconstructionItem, ...]
    directory: Path
    inventory: tuple[InventoryItem, ...] | None = None
    ranges: Mapping[str, PlausibleRange] = field(default_factory=dict)

    def claim(self, claim_id: str) -> ClaimSpec:
        for c in self.claims:
            if c.id == claim_id:
                return c
        raise KeyError(f"paper {self.id!r} has no claim {claim_id!r} in published.toml")


def _read_toml(path: Path) -> dict[str, Any]:
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path} is not valid TOML: {exc}") from exc


def load_inventory(path: Path) -> tuple[InventoryItem, ...]:
    """Read ``inventory.toml`` (``[[item]]`` entries), validating ids, kinds and reasons."""
    data = _read_toml(path)
    items: list[InventoryItem] = []
    seen: set[str] = set()
    for i, raw in enumerate(data.get("item", [])):
        try:
            iid, kind = str(raw["id"]), str(raw["kind"])
            where, what = str(raw["where"]), str(raw["what"])
        except KeyError as exc:
            raise ValueError(f"{path}: item #{i} lacks {exc}") from exc
        if iid in seen:
            raise ValueError(f"{path}: duplicate item id {iid!r}")
        seen.add(iid)
        if kind not in INVENTORY_KINDS:
            raise ValueError(
                f"{path}: item {iid!r} has kind {kind!r}; allowed: {', '.join(INVENTORY_KINDS)}"
            )
        checkable = raw.get("checkable", True)
        if not isinstance(checkable, bool):
            raise ValueError(f"{path}: item {iid!r}: checkable must be true or false")
        why = str(raw.get("why", ""))
        if not checkable and not why.strip():
            raise ValueError(f"{path}: item {iid!r} is not checkable: say why (why = ...)")
        items.append(InventoryItem(iid, kind, where, what, checkable, why))
    return tuple(items)


def _load_ranges(path: Path, raw: Any) -> dict[str, PlausibleRange]:
    if not isinstance(raw, dict):
        raise ValueError(f"{path}: [ranges] must be a table of tables")
    out: dict[str, PlausibleRange] = {}
    for name, r in raw.items():
        if not isinstance(r, dict):
            raise ValueError(f"{path}: [ranges.{name}] must be a table (low/high, values or text)")
        why = str(r.get("why", ""))
        if not why.strip():
            raise ValueError(f"{path}: [ranges.{name}] needs a reason (why = ...)")
        low, high = r.get("low"), r.get("high")
        values, text = tuple(r.get("values", ())), str(r.get("text", ""))
        if (low is None) != (high is None):
            raise ValueError(f"{path}: [ranges.{name}] gives only one of low/high")
        if low is not None and not float(low) <= float(high):  # type: ignore[arg-type]
            raise ValueError(f"{path}: [ranges.{name}] has low > high")
        if low is None and not values and not text.strip():
            raise ValueError(f"{path}: [ranges.{name}] needs low/high, values or text")
        out[str(name)] = PlausibleRange(
            str(name),
            why,
            None if low is None else float(low),
            None if high is None else float(high),
            values,
            text,
        )
    return out


def load_paper_spec(directory: str | Path) -> PaperSpec:
    """Read ``<directory>/published.toml`` (and ``inventory.toml`` if present), validating them.

    Raises ``ValueError`` naming the file and the problem: a missing section or
    field, duplicate claim ids, an unknown reconstruction status, a ``covers`` id
    that is not in the inventory, a range without a reason.
    """
    directory = Path(directory)
    path = directory / "published.toml"
    if not path.is_file():
        raise ValueError(f"{path} does not exist: every paper needs its published.toml")
    data = _read_toml(path)
    try:
        meta = data["paper"]
        paper_id = str(meta["id"])
        title, authors = str(meta["title"]), str(meta["authors"])
    except KeyError as exc:
        raise ValueError(f"{path}: [paper] needs id, title, authors (missing {exc})") from exc
    source = None if meta.get("source") is None else str(meta["source"])
    inv_path = directory / "inventory.toml"
    inventory = load_inventory(inv_path) if inv_path.is_file() else None
    known_items = None if inventory is None else {i.id for i in inventory}
    claims: list[ClaimSpec] = []
    seen: set[str] = set()
    for i, raw in enumerate(data.get("claims", [])):
        try:
            cid = str(raw["id"])
            where, statement = str(raw["where"]), str(raw["statement"])
        except KeyError as exc:
            raise ValueError(f"{path}: claim #{i} lacks {exc}") from exc
        if cid in seen:
            raise ValueError(f"{path}: duplicate claim id {cid!r}")
        seen.add(cid)
        pub_raw = raw.get("published")
        published = None
        if pub_raw is not None:
            if "value" not in pub_raw:
                raise ValueError(f"{path}: claim {cid!r} has 'published' without a 'value'")
            published = Published(
                pub_raw["value"], str(pub_raw.get("units", "")), str(pub_raw.get("quote", ""))
            )
        covers = raw.get("covers", [])
        if not isinstance(covers, list):
            raise ValueError(f"{path}: claim {cid!r}: covers must be a list of inventory ids")
        covers_t = tuple(str(c) for c in covers)
        if known_items is not None:
            unknown = [c for c in covers_t if c not in known_items]
            if unknown:
                raise ValueError(
                    f"{path}: claim {cid!r} covers {unknown}, which are not items of {inv_path.name}"
                )
        main = raw.get("main", False)
        if not isinstance(main, bool):
            raise ValueError(f"{path}: claim {cid!r}: main must be true or false")
        claims.append(ClaimSpec(cid, paper_id, where, statement, published, covers_t, main))
    recon: list[ReconstructionItem] = []
    for i, raw in enumerate(data.get("reconstruction", [])):
        try:
            status = ReconstructionStatus(raw["status"])
        except KeyError as exc:
            raise ValueError(f"{path}: reconstruction #{i} lacks {exc}") from exc
        except ValueError as exc:
            allowed = ", ".join(s.value for s in ReconstructionStatus)
            raise ValueError(
                f"{path}: reconstruction #{i} has status {raw['status']!r}; allowed: {allowed}"
            ) from exc
        recon.append(ReconstructionItem(str(raw["item"]), status, str(raw.get("how", ""))))
    ranges = _load_ranges(path, data.get("ranges", {}))
    return PaperSpec(
        paper_id, title, authors, source, tuple(claims), tuple(recon), directory, inventory, ranges
    )


class Ledger:
    """The claims of one paper as a reproduction fills them in.

    >>> ledger = Ledger(spec)                                   # doctest: +SKIP
    >>> ledger.compare("reduced-laplacian-eigenvalues", eigs,   # doctest: +SKIP
    ...     method="consensus_verify.graphs.reduced_laplacian",
    ...     tolerance=Tolerance(1e-12, "abs", "exact integer spectrum; round-off only"),
    ...     inputs={"adjacency": "verbatim"})
    """

    def __init__(self, spec: PaperSpec) -> None:
        self.spec = spec
        self.claims: dict[str, Claim] = {}
        self.figures: dict[str, Figure] = {}
        self.properties: list[PropertyCheck] = []
        self.notes: list[str] = []
        self.timings: dict[str, float] = {}
        self.changes: list[Change] = []

    # -- claims -------------------------------------------------------------------------
    def record(self, *args: Any, **kwargs: Any) -> Claim:
        """Removed: a verdict is computed, never passed.  Use compare, check or not_checked."""
        raise TypeError(
            "Ledger.record(..., verdict=...) was removed: a verdict is computed by the ledger; "
            "use ledger.compare(...), ledger.check(...) or ledger.not_checked(...)"
        )

    def _add(self, claim: Claim) -> Claim:
        if claim.id in self.claims:
            raise ValueError(f"claim {claim.id!r} recorded twice")
        self.claims[claim.id] = claim
        return claim

    def compare(
        self,
        claim_id: str,
        computed: Any,
        *,
        method: str | Callable[..., Any],
        tolerance: Tolerance,
        inputs: Mapping[str, str | ReconstructionStatus] | None = None,
        fitted: str | None = None,
        robustness: Robustness | None = None,
        headline: str = "",
        explanation: str = "",
        evidence: Evidence | None = None,
        certificate: Any = None,
    ) -> Claim:
        """A published number against the computed one; it holds iff ``tolerance`` accepts it.

        ``max_abs_difference`` is added to the evidence numbers.
        """
        spec = self.spec.claim(claim_id)
        if spec.published is None:
            raise ValueError(f"claim {claim_id!r} has no published value to compare with")
        claim = self._add(
            Claim(
                spec=spec,
                kind="compare",
                method=_method_name(method),
                computed=computed,
                inputs=_inputs(claim_id, inputs),
                fitted=fitted,
                tolerance=tolerance,
                robustness=robustness,
                certificate=_certificate_record(claim_id, certificate),
                headline=headline,
                explanation=explanation,
                evidence=evidence or Evidence(),
            )
        )
        diff = np.abs(np.asarray(computed, dtype=float) - np.asarray(spec.published.value, dtype=float))
        claim.evidence.numbers.setdefault(
            "max_abs_difference", float(np.max(diff)) if diff.size else 0.0
        )
        return claim

    def check(
        self,
        claim_id: str,
        *,
        predicate: Predicate,
        method: str | Callable[..., Any],
        inputs: Mapping[str, str | ReconstructionStatus] | None = None,
        fitted: str | None = None,
        robustness: Robustness | None = None,
        witness: Witness | None = None,
        computed: Any = None,
        headline: str = "",
        explanation: str = "",
        evidence: Evidence | None = None,
        certificate: Any = None,
    ) -> Claim:
        """A statement judged by a named predicate with its computed slack.

        Failing with a ``witness`` -> flaw; failing without one -> deviates (or
        consistent, see :func:`decide`).  A witness for a predicate that holds is an error.
        """
        if not isinstance(predicate, Predicate):
            raise TypeError(f"claim {claim_id!r}: predicate must be a Predicate")
        if witness is not None and not isinstance(witness, Witness):
            raise TypeError(f"claim {claim_id!r}: witness must be a Witness")
        return self._add(
            Claim(
                spec=self.spec.claim(claim_id),
                kind="check",
                method=_method_name(method),
                computed=computed,
                inputs=_inputs(claim_id, inputs),
                fitted=fitted,
                predicate=predicate,
                witness=witness,
                robustness=robustness,
                certificate=_certificate_record(claim_id, certificate),
                headline=headline,
                explanation=explanation,
                evidence=evidence or Evidence(),
            )
        )

    def not_checked(
        self, claim_id: str, *, reason: str, headline: str = "", evidence: Evidence | None = None
    ) -> Claim:
        """A claim that cannot be checked at all, with the reason."""
        return self._add(
            Claim(
                spec=self.spec.claim(claim_id),
                kind="not_checked",
                method="",
                headline=headline,
                explanation=reason,
                evidence=evidence or Evidence(),
            )
        )

    def change(self, claim_id: str, *, previous: str, why: str) -> Change:
        """Note that ``claim_id`` had verdict ``previous`` in the previous report, and why it changed."""
        self.spec.claim(claim_id)
        if not why.strip():
            raise ValueError(f"change of {claim_id!r}: say why the verdict changed")
        ch = Change(claim_id, str(Verdict(previous).value), why)
        self.changes.append(ch)
        return ch

    def timing(self, name: str, seconds: float) -> None:
        """Store a wall/solver time; timings go to ``provenance.json`` only, never claims.json."""
        if not name.strip():
            raise ValueError("a timing needs a name")
        self.timings[name] = float(seconds)

    # -- figures, properties ------------------------------------------------------------
    def add_figure(self, name: str, figure: Any, caption: str, *, tight: bool = True) -> Figure:
        """Store a figure: a matplotlib Figure (checked, rendered to SVG, closed) or an SVG string.

        A matplotlib Figure is checked first (:func:`consensus_verify.figure_lint.figure_problems`:
        legend over data, axis without units, no title, text under 10 px, unexplained inf/NaN);
        a figure with problems is refused with a ``ValueError`` listing them.  ``tight=False``
        saves without ``bbox_inches="tight"`` (one draw less, for fixed layouts).  An SVG string
        is stored unchecked (``Figure.checked`` false, flagged on the report).
        """
        if name in self.figures:
            raise ValueError(f"figure {name!r} added twice")
        if not caption.strip():
            raise ValueError(f"figure {name!r} needs a caption")
        if isinstance(figure, str):
            fig = Figure(name, caption, figure, checked=False)
        else:
            from .figure_lint import figure_problems

            problems = figure_problems(figure, caption)
            if problems:
                import matplotlib.pyplot as plt

                plt.close(figure)
                raise ValueError(f"figure {name!r} is refused: " + "; ".join(problems))
            fig = Figure(name, caption, _figure_to_svg(figure, tight=tight), checked=True)
        self.figures[name] = fig
        return fig

    def add_properties(self, checks: Iterable[PropertyCheck]) -> None:
        self.properties.extend(checks)

    # -- completion ---------------------------------------------------------------------
    def missing(self) -> list[str]:
        return [c.id for c in self.spec.claims if c.id not in self.claims]

    def finalize(self) -> None:
        """Check that every published claim was recorded and every cited figure exists."""
        missing = self.missing()
        if missing:
            raise ValueError(
                f"paper {self.spec.id!r}: the reproduction did not record {missing}; "
                "record each claim, with ledger.not_checked(id, reason=...) if need be"
            )
        for claim in self.claims.values():
            for name in claim.evidence.figures:
                if name not in self.figures:
                    raise ValueError(f"claim {claim.id!r} cites figure {name!r}, which was not added")

    def verdict_counts(self) -> dict[str, int]:
        counts = {v.value: 0 for v in Verdict}
        for c in self.claims.values():
            counts[c.verdict.value] += 1
        return counts

    def coverage(self) -> dict[str, Any] | str:
        """Checkable inventory items settled by a claim with a verdict other than not-checked.

        ``"unknown"`` when the paper has no ``inventory.toml``.
        """
        inv = self.spec.inventory
        if inv is None:
            return "unknown"
        settled_ids: set[str] = set()
        for c in self.claims.values():
            if c.verdict is not Verdict.NOT_CHECKED:
                settled_ids.update(c.spec.covers)
        checkable = [i for i in inv if i.checkable]
        settled = [i for i in checkable if i.id in settled_ids]
        return {
            "checkable": len(checkable),
            "settled": len(settled),
            "fraction": len(settled) / len(checkable) if checkable else 1.0,
            "uncovered": [i.id for i in checkable if i.id not in settled_ids],
            "not_checkable": [{"id": i.id, "why": i.why} for i in inv if not i.checkable],
        }

    def claims_as_data(self) -> list[dict[str, Any]]:
        """The claims in published order, as JSON-ready dicts."""
        return [self.claims[c.id].as_dict() for c in self.spec.claims if c.id in self.claims]

    def document(
        self, *, commit: str, seed: int, quick: bool, versions: Mapping[str, str]
    ) -> dict[str, Any]:
        """The ``claims.json`` object (no timings: the same seed gives the same bytes)."""
        return {
            "paper": self.spec.id,
            "commit": commit,
            "seed": int(seed),
            "quick": bool(quick),
            "versions": dict(versions),
            "coverage": self.coverage(),
            "summary": self.verdict_counts(),
            "claims": self.claims_as_data(),
        }

    def write_json(
        self,
        path: str | Path,
        *,
        commit: str = "unknown",
        seed: int = 0,
        quick: bool = False,
        versions: Mapping[str, str] | None = None,
    ) -> None:
        """Write ``claims.json`` (see :meth:`document`)."""
        doc = self.document(commit=commit, seed=seed, quick=quick, versions=versions or {})
        Path(path).write_text(json.dumps(to_jsonable(doc), indent=2) + "\n", encoding="utf-8")


def _certificate_record(claim_id: str, certificate: Any) -> dict[str, Any] | None:
    if certificate is None:
        return None
    as_record = getattr(certificate, "as_record", None)
    if not callable(as_record):
        raise TypeError(
            f"claim {claim_id!r}: certificate= needs an object with as_record() -> dict, "
            f"got {type(certificate).__name__}"
        )
    record = as_record()
    if not isinstance(record, dict):
        raise TypeError(f"claim {claim_id!r}: certificate.as_record() must return a dict")
    return dict(to_jsonable(record))


def _method_name(method: str | Callable[..., Any]) -> str:
    if isinstance(method, str):
        return method
    mod = getattr(method, "__module__", "")
    qual = getattr(method, "__qualname__", repr(method))
    return f"{mod}.{qual}" if mod else qual


def _figure_to_svg(fig: Any, *, tight: bool = True) -> str:
    import io

    import matplotlib.pyplot as plt

    buf = io.StringIO()
    fig.savefig(buf, format="svg", bbox_inches="tight" if tight else None)
    plt.close(fig)
    text = buf.getvalue()
    start = text.find("<svg")
    return text[start:] if start >= 0 else text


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
