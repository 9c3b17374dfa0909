"""The claims ledger: one published statement of a paper, checked.

A *claim* is one statement a paper makes -- a number in a table, a curve in a
figure, a step in a proof -- together with everything needed to judge it:

* where it stands (``where``: "Fig. 6", "Table 2", "eq. (17)", "Sec. 4");
* the statement, and the published value with its units and the words it
  came from (:class:`Published`);
* how it is reproduced (``method``: the function that computes it);
* the reproduced value, the tolerance and why (:class:`Tolerance`);
* the verdict (:class:`Verdict`) and the evidence (:class:`Evidence`).

Published values are *data*: they are read from
``reproductions/<paper>/published.toml`` (see :func:`load_paper_spec`) and are
never written in library code.  A reproduction script fills a :class:`Ledger`
by calling :meth:`Ledger.compare` (numeric claims: the verdict follows from the
tolerance) or :meth:`Ledger.record` (everything else: the verdict is argued in
the explanation and backed by evidence).  :meth:`Ledger.finalize` refuses a
ledger in which a published claim was silently left out.

The layout of ``published.toml``::

    [paper]
    id = "fan"
    title = "..."
    authors = "..."
    source = "fan_consensus_asynchronous_dynamics.txt"

    [[claims]]
    id = "reduced-laplacian-eigenvalues"
    where = "Sec. 5, below eq. (34)"
    statement = "The eigenvalues of the reduced Laplacian are all equal to 5."
    published = { value = [5, 5, 5, 5], units = "", quote = "lambda2 = ... = lambda5 = 5" }

    [[reconstruction]]
    item = "eq. (10), Psi_1"
    status = "structure"        # verbatim | structure | reconstructed | guess | unrecoverable
    how = "OCR skeleton fits exactly one standard form"
"""

from __future__ import annotations

import json
import math
import tomllib
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Any, Literal

import numpy as np

__all__ = [
    "Verdict",
    "ReconstructionStatus",
    "Published",
    "Tolerance",
    "Evidence",
    "ClaimSpec",
    "Claim",
    "Figure",
    "PropertyCheck",
    "ReconstructionItem",
    "PaperSpec",
    "Ledger",
    "load_paper_spec",
    "to_jsonable",
]


class Verdict(StrEnum):
    """How a claim fared.

    * ``reproduced`` -- the suite's value agrees with the published one within the tolerance;
    * ``deviates`` -- it does not, and the explanation says by how much and why;
    * ``not-reproducible`` -- the paper leaves out what is needed (named in the explanation);
    * ``flaw`` -- the paper's statement is wrong; a counterexample or proof is attached;
    * ``not-checked`` -- deliberately not checked (the explanation says why).
    """

    REPRODUCED = "reproduced"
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

    ``kind="abs"``: ``|reproduced - published| <= value`` elementwise;
    ``kind="rel"``: ``|reproduced - published| <= value * |published|`` elementwise;
    ``kind="rounding"``: the published value is the reproduced one rounded to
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

    def accepts(self, published: Any, reproduced: Any) -> bool:
        """True if ``reproduced`` agrees with ``published`` under this tolerance."""
        p = np.asarray(published, dtype=float)
        r = np.asarray(reproduced, dtype=float)
        if p.shape != r.shape:
            raise ValueError(
                f"published shape {p.shape} and reproduced shape {r.shape} differ; "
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
        sym = "abs" if self.kind == "abs" else "rel"
        return f"{sym} {self.value:g} ({self.why})"


@dataclass
class Evidence:
    """What backs a verdict: named numbers, figure names, and free text (a proof, a witness)."""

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


@dataclass
class Claim:
    """A checked claim: the spec plus method, reproduced value, tolerance, verdict, evidence."""

    spec: ClaimSpec
    method: str
    reproduced: Any
    verdict: Verdict
    tolerance: Tolerance | None = None
    explanation: str = ""
    evidence: Evidence = field(default_factory=Evidence)

    def __post_init__(self) -> None:
        self.verdict = Verdict(self.verdict)
        if not self.method.strip():
            raise ValueError(f"claim {self.spec.id!r}: name the method that reproduces it")
        if self.verdict is not Verdict.REPRODUCED and not self.explanation.strip():
            raise ValueError(
                f"claim {self.spec.id!r}: verdict {self.verdict.value!r} needs an explanation"
            )
        if self.verdict is Verdict.FLAW and self.evidence.is_empty():
            raise ValueError(
                f"claim {self.spec.id!r}: a 'flaw' verdict needs evidence (a counterexample or proof)"
            )
        if self.verdict is Verdict.REPRODUCED and self.spec.published is not None:
            if self.tolerance is None:
                raise ValueError(
                    f"claim {self.spec.id!r}: 'reproduced' against a published value needs a tolerance"
                )

    @property
    def id(self) -> str:
        return self.spec.id

    def as_dict(self) -> dict[str, Any]:
        pub = self.spec.published
        return to_jsonable(
            {
                "id": self.spec.id,
                "paper": self.spec.paper,
                "where": self.spec.where,
                "statement": self.spec.statement,
                "published": None if pub is None else asdict(pub),
                "method": self.method,
                "reproduced": self.reproduced,
                "tolerance": None if self.tolerance is None else asdict(self.tolerance),
                "verdict": self.verdict.value,
                "explanation": self.explanation,
                "evidence": asdict(self.evidence),
            }
        )


@dataclass(frozen=True)
class Figure:
    """A regenerated figure, stored as an SVG string (inlined in the report)."""

    name: str
    caption: str
    svg: str


@dataclass(frozen=True)
class PropertyCheck:
    """A property test that guards a paper's derivation, and how it fared."""

    test: str
    statement: str
    outcome: str  # "passed" | "failed" | "skipped" | "error"
    examples: int | None
    duration: float


@dataclass(frozen=True)
class ReconstructionItem:
    """How one item of the paper was recovered (see :class:`ReconstructionStatus`)."""

    item: str
    status: ReconstructionStatus
    how: str


@dataclass(frozen=True)
class PaperSpec:
    """A paper's metadata, its published claims and the reconstruction status of its items."""

    id: str
    title: str
    authors: str
    source: str
    claims: tuple[ClaimSpec, ...]
    reconstruction: tuple[ReconstructionItem, ...]
    directory: Path

    def claim(self, claim_id: str) -> ClaimSpec:
        for c in self.claims:
            if c.id == claim_id:
                return c
        raise KeyError(f"paper {self.id!r} has no claim {claim_id!r} in published.toml")


def load_paper_spec(directory: str | Path) -> PaperSpec:
    """Read ``<directory>/published.toml`` into a :class:`PaperSpec`, validating it.

    Raises ``ValueError`` naming the file and the problem: a missing section or
    field, duplicate claim ids, or an unknown reconstruction status.
    """
    directory = Path(directory)
    path = directory / "published.toml"
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError as exc:
        raise ValueError(f"{path} does not exist: every paper needs its published.toml") from exc
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path} is not valid TOML: {exc}") from exc
    try:
        meta = data["paper"]
        paper_id = str(meta["id"])
        title, authors, source = str(meta["title"]), str(meta["authors"]), str(meta["source"])
    except KeyError as exc:
        raise ValueError(f"{path}: [paper] needs id, title, authors, source (missing {exc})") from exc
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
        claims.append(ClaimSpec(cid, paper_id, where, statement, published))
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
    return PaperSpec(paper_id, title, authors, source, tuple(claims), tuple(recon), directory)


class Ledger:
    """The claims of one paper as a reproduction fills them in.

    >>> ledger = Ledger(spec)                                   # doctest: +SKIP
    >>> ledger.compare("reduced-laplacian-eigenvalues", eigs,   # doctest: +SKIP
    ...     method="consensus_verify.graphs.reduced_laplacian",
    ...     tolerance=Tolerance(1e-12, "abs", "exact integer spectrum; round-off only"))
    """

    def __init__(self, spec: PaperSpec) -> None:
        self.spec = spec
        self.claims: dict[str, Claim] = {}
        self.figures: dict[str, Figure] = {}
        self.properties: list[PropertyCheck] = []
        self.notes: list[str] = []

    # -- claims -------------------------------------------------------------------------
    def record(
        self,
        claim_id: str,
        *,
        method: str | Callable[..., Any],
        reproduced: Any,
        verdict: Verdict | str,
        tolerance: Tolerance | None = None,
        explanation: str = "",
        evidence: Evidence | None = None,
    ) -> Claim:
        """Record a claim with an explicit verdict (argued in ``explanation``)."""
        if claim_id in self.claims:
            raise ValueError(f"claim {claim_id!r} recorded twice")
        spec = self.spec.claim(claim_id)
        claim = Claim(
            spec=spec,
            method=_method_name(method),
            reproduced=reproduced,
            verdict=Verdict(verdict),
            tolerance=tolerance,
            explanation=explanation,
            evidence=evidence or Evidence(),
        )
        self.claims[claim_id] = claim
        return claim

    def compare(
        self,
        claim_id: str,
        reproduced: Any,
        *,
        method: str | Callable[..., Any],
        tolerance: Tolerance,
        explanation: str = "",
        evidence: Evidence | None = None,
    ) -> Claim:
        """Record a numeric claim whose verdict follows from the tolerance.

        ``reproduced`` when within ``tolerance`` of the published value, else
        ``deviates``; for a deviation, ``explanation`` must say why (it is
        required then, and shown beside the numbers).
        """
        spec = self.spec.claim(claim_id)
        if spec.published is None:
            raise ValueError(f"claim {claim_id!r} has no published value to compare with")
        ok = tolerance.accepts(spec.published.value, reproduced)
        if not ok and not explanation.strip():
            raise ValueError(
                f"claim {claim_id!r} deviates from its published value; explain the deviation"
            )
        ev = evidence or Evidence()
        ev.numbers.setdefault(
            "max_abs_difference",
            float(
                np.max(
                    np.abs(
                        np.asarray(reproduced, dtype=float)
                        - np.asarray(spec.published.value, dtype=float)
                    )
                )
            ),
        )
        return self.record(
            claim_id,
            method=method,
            reproduced=reproduced,
            verdict=Verdict.REPRODUCED if ok else Verdict.DEVIATES,
            tolerance=tolerance,
            explanation=explanation,
            evidence=ev,
        )

    # -- figures, properties ------------------------------------------------------------
    def add_figure(self, name: str, figure: Any, caption: str) -> Figure:
        """Store a figure (a matplotlib Figure, closed afterwards, or an SVG string)."""
        if name in self.figures:
            raise ValueError(f"figure {name!r} added twice")
        svg = figure if isinstance(figure, str) else _figure_to_svg(figure)
        fig = Figure(name, caption, svg)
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
                "record each claim, with verdict 'not-checked' and a reason if need be"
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

    def claims_as_data(self) -> list[dict[str, Any]]:
        """The claims in published order, as JSON-ready dicts (``claims.json``)."""
        return [self.claims[c.id].as_dict() for c in self.spec.claims if c.id in self.claims]

    def write_json(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps(self.claims_as_data(), indent=2), encoding="utf-8")


def _method_name(method: str | Callable[..., Any]) -> str:
    if isinstance(method, str):
        return method
    mod = getattr(method, "__module__", "")
    qual = getattr(method, "__qualname__", repr(method))
    return f"{mod}.{qual}" if mod else qual


def _figure_to_svg(fig: Any) -> str:
    import io

    import matplotlib.pyplot as plt

    buf = io.StringIO()
    fig.savefig(buf, format="svg", bbox_inches="tight")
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
