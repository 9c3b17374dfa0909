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

The rules live in :mod:`consensus_verify.verdicts` (:func:`decide`, the tolerance,
predicate, witness and robustness types), the paper's data in
:mod:`consensus_verify.paper_spec` (``published.toml``, ``inventory.toml``); both are
re-exported here, so ``from consensus_verify.claims import ...`` is the one import.

``reproductions/<paper>/inventory.toml`` (optional) lists the paper's checkable
items (``[[item]]`` with ``id``, ``kind`` Q/T/S/N/G, ``where``, ``what``,
``checkable``, ``why``); :meth:`Ledger.coverage` counts the checkable items
settled by a claim with a verdict other than ``not-checked``.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .paper_spec import (
    INVENTORY_KINDS,
    ClaimSpec,
    InventoryItem,
    PaperSpec,
    PlausibleRange,
    Published,
    ReconstructionItem,
    ReconstructionStatus,
    load_inventory,
    load_paper_spec,
)
from .verdicts import (
    Input,
    Kind,
    Predicate,
    Robustness,
    Tolerance,
    Verdict,
    Witness,
    _inputs,
    decide,
    to_jsonable,
)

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
    "INVENTORY_KINDS",
    "InventoryItem",
    "PlausibleRange",
    "PaperSpec",
    "Ledger",
    "decide",
    "default_headline",
    "load_inventory",
    "load_paper_spec",
    "to_jsonable",
]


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

