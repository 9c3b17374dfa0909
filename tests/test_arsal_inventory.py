"""The arsal2024 reproduction's data: every checkable inventory item is claimed, every guess has a range.

``reproductions/arsal2024/inventory.toml`` lists the paper's items; each claim of
``published.toml`` names the items it settles (``covers``).  These tests fail when an item
loses its claim, a claim loses its ``covers``, or a range used by ``reproduce.py`` is missing.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from consensus_verify.claims import load_paper_spec

pytestmark = [pytest.mark.paper("arsal2024")]

HERE = Path(__file__).resolve().parents[1] / "reproductions" / "arsal2024"
SPEC = load_paper_spec(HERE)


def test_every_checkable_item_is_covered_by_a_claim() -> None:
    """Each checkable item of inventory.toml appears in some claim's covers."""
    assert SPEC.inventory is not None
    covered = {c for claim in SPEC.claims for c in claim.covers}
    missing = [i.id for i in SPEC.inventory if i.checkable and i.id not in covered]
    assert not missing, f"checkable items without a claim: {missing}"


def test_every_claim_covers_something() -> None:
    """No claim of published.toml is without covers."""
    assert not [c.id for c in SPEC.claims if not c.covers]


def test_ranges_used_by_the_reproduction_exist() -> None:
    """Every range name reproduce.py passes to _varied(...) is in [ranges] with a reason."""
    text = (HERE / "reproduce.py").read_text(encoding="utf-8")
    used = set(re.findall(r'_varied\(ledger, ([^)]*)\)', text))
    names = {n.strip().strip('"') for group in used for n in group.split(",") if n.strip().startswith('"')}
    names |= set(re.findall(r'"(\w+)"', re.search(r"SIM_RANGES = \(([^)]*)\)", text).group(1)))  # type: ignore[union-attr]
    missing = sorted(n for n in names if n not in SPEC.ranges)
    assert not missing, f"ranges used but not defined: {missing}"
    assert all(r.why.strip() for r in SPEC.ranges.values())
