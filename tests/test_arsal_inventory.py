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


#: Checkable items that no claim decides (a nominal cover was removed after review); each with the
#: reason.  The report lists them as uncovered.  The test fails when an item silently loses its
#: claim, and when one of these gains a claim (then delete it here).
UNCOVERED = {
    "A-A9": "Sec. 5 'converge exponentially' about the example: the figure claims measure consensus, not an exponential rate",
    "A3.9": "kappa > 0 iff 0 < mu < bound is the algebra of 2 mu a - mu^2 zeta_M ||L||^2; only mu < bound is computed (mu-gain-bound)",
    "A3.36": "the Dini step D+||e_i|| <= ||e_i'|| is the triangle inequality (derivations.md); no computation decides more",
    "A3.10": "the rule (16) and its h dynamics as a modelling item: the readings of (16) are compared instead",
    "A3.25": "step (39) with the printed (35)/(15): no instance of the printed (15) exists (it is infeasible)",
    "A3.30": "(15) nonlinear in P, Kronecker terms dropping out: only (44) = (14) is checked",
    "A4.17": "'far fewer resources than continuous communication': the suite compares with periodic sampling",
}

#: Claims that settle no inventory item (reports across claims), with the reason.
NO_COVERS = {
    "step-39-repaired": "the corrected step (39) on the feasible instance: a suite result, not a printed item",
    "rule-16-reading-dependence": "the per-reading verdict table over other claims",
}


def test_every_checkable_item_is_covered_by_a_claim() -> None:
    """Each checkable item of inventory.toml is in some claim's covers, or in UNCOVERED with a reason."""
    assert SPEC.inventory is not None
    covered = {c for claim in SPEC.claims for c in claim.covers}
    missing = sorted(i.id for i in SPEC.inventory if i.checkable and i.id not in covered)
    assert missing == sorted(UNCOVERED), f"checkable items without a claim: {missing}"


def test_every_claim_covers_something() -> None:
    """No claim of published.toml is without covers, except those of NO_COVERS."""
    assert sorted(c.id for c in SPEC.claims if not c.covers) == sorted(NO_COVERS)


def test_ranges_used_by_the_reproduction_exist() -> None:
    """Every range name reproduce.py passes to _varied(...) is in [ranges] with a reason."""
    text = (HERE / "reproduce.py").read_text(encoding="utf-8")
    used = set(re.findall(r'_varied\(ledger, ([^)]*)\)', text))
    names = {n.strip().strip('"') for group in used for n in group.split(",") if n.strip().startswith('"')}
    names |= set(re.findall(r'"(\w+)"', re.search(r"SIM_RANGES = \(([^)]*)\)", text).group(1)))  # type: ignore[union-attr]
    missing = sorted(n for n in names if n not in SPEC.ranges)
    assert not missing, f"ranges used but not defined: {missing}"
    assert all(r.why.strip() for r in SPEC.ranges.values())
