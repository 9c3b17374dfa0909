"""A paper as data: ``published.toml``, ``inventory.toml`` and the ``[ranges]`` of guessed inputs.

``reproductions/<paper>/published.toml`` holds the paper's metadata, its claims
(where, statement, published value, the inventory items each ``covers``, whether it
is one of the ``main`` numbers), the plausible ``[ranges]`` of guessed inputs, and
the ``[[reconstruction]]`` status of each recovered item (layout in
:mod:`consensus_verify.claims`).  ``inventory.toml`` (optional) lists the paper's
checkable items; a ``covers`` id that is not among them is a load error.
:func:`load_paper_spec` validates both and raises ``ValueError`` naming the file and
the problem.  :mod:`consensus_verify.claims` re-exports everything here.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Any

__all__ = [
    "ReconstructionStatus",
    "Published",
    "ClaimSpec",
    "ReconstructionItem",
    "INVENTORY_KINDS",
    "InventoryItem",
    "PlausibleRange",
    "PaperSpec",
    "load_inventory",
    "load_paper_spec",
]


def _fmt(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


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
class ClaimSpec:
    """A claim as the paper states it (read from ``published.toml``)."""

    id: str
    paper: str
    where: str
    statement: str
    published: Published | None = None
    covers: tuple[str, ...] = ()
    main: bool = False  # one of the paper's main numbers: shown in the report's summary table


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
            rng = f"{self.name} in {{{', '.join(_fmt(v) for v in self.values)}}}"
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

