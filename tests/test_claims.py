"""Tests for consensus_verify.claims: published.toml parsing, tolerances, verdict rules, the ledger."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import matplotlib
import numpy as np
import pytest

from consensus_verify.claims import (
    Claim,
    ClaimSpec,
    Evidence,
    Input,
    Ledger,
    Predicate,
    Published,
    ReconstructionStatus,
    Robustness,
    Tolerance,
    Verdict,
    Witness,
    decide,
    load_paper_spec,
    to_jsonable,
)
from consensus_verify.sweep import SweepResult

matplotlib.use("Agg")

GOOD_TOML = """
[paper]
id = "demo"
title = "A demo paper"
authors = "A. Author"
source = "demo.txt"

[[claims]]
id = "eigs"
where = "eq. (1)"
statement = "The eigenvalues are 5."
published = { value = [5, 5], units = "1/s", quote = "lambda = 5" }

[[claims]]
id = "rate"
where = "Table 2"
statement = "The rate is 0.7939."
published = { value = 0.7939 }

[[claims]]
id = "proof-step"
where = "eq. (35)"
statement = "Lemma 2 bounds the nonlinear term."

[[reconstruction]]
item = "eq. (1)"
status = "verbatim"
how = "readable"

[[reconstruction]]
item = "eq. (35)"
status = "guess"
"""


def write_spec(tmp_path: Path, text: str) -> Path:
    d = tmp_path / "paper"
    d.mkdir(exist_ok=True)
    (d / "published.toml").write_text(text, encoding="utf-8")
    return d


@pytest.fixture
def ledger(tmp_path: Path) -> Ledger:
    return Ledger(load_paper_spec(write_spec(tmp_path, GOOD_TOML)))


ROUNDOFF = Tolerance(1e-12, "abs", "round-off of a 2x2 eigenproblem")
FOUR_DP = Tolerance(4, "rounding", "published to 4 decimals")


# -- published.toml ------------------------------------------------------------------------


def test_load_paper_spec_reads_claims_and_reconstruction(tmp_path: Path) -> None:
    spec = load_paper_spec(write_spec(tmp_path, GOOD_TOML))
    assert spec.id == "demo" and spec.title == "A demo paper"
    assert [c.id for c in spec.claims] == ["eigs", "rate", "proof-step"]
    eigs = spec.claim("eigs")
    assert eigs.published == Published([5, 5], "1/s", "lambda = 5")
    assert spec.claim("proof-step").published is None
    assert [r.status for r in spec.reconstruction] == [
        ReconstructionStatus.VERBATIM,
        ReconstructionStatus.GUESS,
    ]
    assert spec.reconstruction[1].how == ""


def test_unknown_claim_id_raises_key_error(ledger: Ledger) -> None:
    with pytest.raises(KeyError, match="no claim 'nope'"):
        ledger.spec.claim("nope")


def test_missing_file_is_reported(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="published.toml does not exist"):
        load_paper_spec(tmp_path)


def test_invalid_toml_is_reported(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="not valid TOML"):
        load_paper_spec(write_spec(tmp_path, "[paper\nid = 1"))


def test_missing_paper_field_is_named(tmp_path: Path) -> None:
    text = GOOD_TOML.replace('authors = "A. Author"\n', "")
    with pytest.raises(ValueError, match="missing 'authors'"):
        load_paper_spec(write_spec(tmp_path, text))


def test_source_is_optional(tmp_path: Path) -> None:
    spec = load_paper_spec(write_spec(tmp_path, GOOD_TOML.replace('source = "demo.txt"\n', "")))
    assert spec.source is None


def test_claim_without_statement_is_named(tmp_path: Path) -> None:
    text = GOOD_TOML.replace('statement = "The rate is 0.7939."\n', "")
    with pytest.raises(ValueError, match="claim #1 lacks 'statement'"):
        load_paper_spec(write_spec(tmp_path, text))


def test_duplicate_claim_ids_are_rejected(tmp_path: Path) -> None:
    text = GOOD_TOML.replace('id = "rate"', 'id = "eigs"')
    with pytest.raises(ValueError, match="duplicate claim id 'eigs'"):
        load_paper_spec(write_spec(tmp_path, text))


def test_published_without_value_is_rejected(tmp_path: Path) -> None:
    text = GOOD_TOML.replace("published = { value = 0.7939 }", 'published = { units = "s" }')
    with pytest.raises(ValueError, match="'published' without a 'value'"):
        load_paper_spec(write_spec(tmp_path, text))


def test_bad_reconstruction_status_lists_the_allowed_ones(tmp_path: Path) -> None:
    text = GOOD_TOML.replace('status = "guess"', 'status = "probably"')
    with pytest.raises(ValueError, match=r"status 'probably'; allowed: verbatim, structure"):
        load_paper_spec(write_spec(tmp_path, text))


def test_reconstruction_without_status_is_rejected(tmp_path: Path) -> None:
    text = GOOD_TOML.replace('status = "guess"\n', "")
    with pytest.raises(ValueError, match="reconstruction #1 lacks 'status'"):
        load_paper_spec(write_spec(tmp_path, text))


# -- tolerances ----------------------------------------------------------------------------


def test_tolerance_needs_a_reason() -> None:
    with pytest.raises(ValueError, match="needs a reason"):
        Tolerance(1e-9, "abs", "   ")


@pytest.mark.parametrize("bad", [-1.0, math.inf, math.nan])
def test_tolerance_value_must_be_finite_nonnegative(bad: float) -> None:
    with pytest.raises(ValueError, match="finite and >= 0"):
        Tolerance(bad, "abs", "because")


def test_abs_tolerance_is_elementwise() -> None:
    tol = Tolerance(1e-3, "abs", "solver accuracy")
    assert tol.accepts([1.0, 2.0], [1.0009, 1.9991])
    assert not tol.accepts([1.0, 2.0], [1.0, 2.0011])


def test_rel_tolerance_scales_with_the_published_value() -> None:
    tol = Tolerance(1e-2, "rel", "1 % plotted accuracy")
    assert tol.accepts([100.0, 0.1], [100.9, 0.1009])
    assert not tol.accepts([100.0, 0.1], [100.9, 0.1011])


def test_rounding_tolerance_is_half_a_unit_of_the_last_digit() -> None:
    # 0.79385 rounds to 0.7939 (within half a unit of the 4th decimal); 0.79384 does not.
    assert FOUR_DP.accepts(0.7939, 0.793851)
    assert FOUR_DP.accepts(0.7939, 0.793949)
    assert not FOUR_DP.accepts(0.7939, 0.79384)
    assert not FOUR_DP.accepts(0.7939, 0.8386)
    assert FOUR_DP.accepts([0.5833, 0.25], [7 / 12, 0.25])


def test_tolerance_rejects_nonfinite_reproduced_values() -> None:
    assert not ROUNDOFF.accepts([5.0, 5.0], [5.0, math.nan])
    assert not ROUNDOFF.accepts(5.0, math.inf)


def test_tolerance_refuses_shape_mismatch() -> None:
    with pytest.raises(ValueError, match="compare like with like"):
        ROUNDOFF.accepts([5.0, 5.0], [5.0, 5.0, 5.0])


def test_tolerance_describe_names_kind_and_reason() -> None:
    assert FOUR_DP.describe() == "rounds to 4 decimals (published to 4 decimals)"
    assert ROUNDOFF.describe().startswith("abs 1e-12 (round-off")


# -- inventory, covers, ranges -------------------------------------------------------------

INVENTORY = """
[[item]]
id = "D1"
kind = "N"
where = "eq. (1)"
what = "the eigenvalues"
checkable = true

[[item]]
id = "D2"
kind = "T"
where = "Lemma 2"
what = "the bound of the nonlinear term"

[[item]]
id = "D3"
kind = "G"
where = "Fig. 3"
what = "the trajectories"
checkable = false
why = "the paper gives no data for the figure"
"""

COVERED_TOML = GOOD_TOML.replace(
    'published = { value = [5, 5], units = "1/s", quote = "lambda = 5" }',
    'published = { value = [5, 5], units = "1/s", quote = "lambda = 5" }\ncovers = ["D1"]',
).replace(
    'statement = "Lemma 2 bounds the nonlinear term."',
    'statement = "Lemma 2 bounds the nonlinear term."\ncovers = ["D2"]',
)

RANGES = """
[ranges.pi]
low = 0.5
high = 2.0
why = "the paper prints only the product pi * beta"

[ranges.graph]
text = "the 272 graphs that fit zeta"
why = "the figure of the graph is unreadable"

[ranges.reading]
values = ["sigma", "mixed"]
why = "rule (16) has two readings"
"""


def write_inventory(d: Path, text: str = INVENTORY) -> None:
    (d / "inventory.toml").write_text(text, encoding="utf-8")


def test_covers_are_read_and_validated_against_the_inventory(tmp_path: Path) -> None:
    d = write_spec(tmp_path, COVERED_TOML)
    write_inventory(d)
    spec = load_paper_spec(d)
    assert spec.claim("eigs").covers == ("D1",)
    assert spec.inventory is not None and [i.id for i in spec.inventory] == ["D1", "D2", "D3"]
    write_spec(tmp_path, COVERED_TOML.replace('["D1"]', '["D1", "D9"]'))
    with pytest.raises(ValueError, match=r"covers \['D9'\], which are not items of inventory"):
        load_paper_spec(d)


def test_a_paper_without_inventory_loads_and_its_coverage_is_unknown(tmp_path: Path) -> None:
    spec = load_paper_spec(write_spec(tmp_path, COVERED_TOML))
    assert spec.inventory is None and spec.claim("eigs").covers == ("D1",)
    assert Ledger(spec).coverage() == "unknown"


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (('kind = "N"', 'kind = "X"'), "kind 'X'; allowed: Q, T, S, N, G"),
        (('why = "the paper gives no data for the figure"', ""), "not checkable: say why"),
        (('id = "D2"', 'id = "D1"'), "duplicate item id 'D1'"),
        (('what = "the trajectories"', ""), "item #2 lacks 'what'"),
    ],
)
def test_bad_inventory_is_named(tmp_path: Path, edit: tuple[str, str], message: str) -> None:
    d = write_spec(tmp_path, GOOD_TOML)
    write_inventory(d, INVENTORY.replace(*edit))
    with pytest.raises(ValueError, match=re.escape(message)):
        load_paper_spec(d)


def test_ranges_are_loaded_with_their_reasons(tmp_path: Path) -> None:
    spec = load_paper_spec(write_spec(tmp_path, GOOD_TOML + RANGES))
    assert spec.ranges["pi"].low == 0.5 and spec.ranges["pi"].high == 2.0
    assert spec.ranges["pi"].describe() == (
        "pi in [0.5, 2] (the paper prints only the product pi * beta; published.toml [ranges])"
    )
    assert spec.ranges["graph"].describe().startswith("the 272 graphs that fit zeta (")
    assert spec.ranges["reading"].values == ("sigma", "mixed")


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (('why = "the paper prints only the product pi * beta"', ""), "[ranges.pi] needs a reason"),
        (("high = 2.0", ""), "[ranges.pi] gives only one of low/high"),
        (("high = 2.0", "high = 0.1"), "[ranges.pi] has low > high"),
        (('text = "the 272 graphs that fit zeta"', ""), "[ranges.graph] needs low/high, values"),
    ],
)
def test_bad_ranges_are_named(tmp_path: Path, edit: tuple[str, str], message: str) -> None:
    with pytest.raises(ValueError, match=re.escape(message)):
        load_paper_spec(write_spec(tmp_path, GOOD_TOML + RANGES.replace(*edit)))


# -- decide(): the verdict rules, as a pure function ---------------------------------------

VERB = (Input("K", ReconstructionStatus.VERBATIM), Input("T", ReconstructionStatus.RECONSTRUCTED))
GUESS = (*VERB, Input("pi", ReconstructionStatus.GUESS))
LOST = (*VERB, Input("h0", ReconstructionStatus.UNRECOVERABLE))


def robust(holding: int, points: int = 8) -> Robustness:
    return Robustness({"pi": "pi in [0.5, 2]"}, points=points, holding=holding)


def a_witness() -> Witness:
    return Witness({"x": [1, 0]}, "lhs <= rhs", lhs=0.75, rhs=0.0)


@pytest.mark.parametrize(
    ("kwargs", "verdict"),
    [
        ({"kind": "not_checked", "holds": None}, Verdict.NOT_CHECKED),
        ({"kind": "compare", "holds": True, "inputs": VERB}, Verdict.REPRODUCED),
        ({"kind": "compare", "holds": False, "inputs": VERB}, Verdict.DEVIATES),
        ({"kind": "compare", "holds": True, "inputs": VERB, "fitted": "b from 2.3"},
         Verdict.NOT_REPRODUCIBLE),
        ({"kind": "compare", "holds": True, "inputs": LOST}, Verdict.NOT_REPRODUCIBLE),
        ({"kind": "check", "holds": False, "inputs": VERB, "witness": a_witness()}, Verdict.FLAW),
        ({"kind": "check", "holds": False, "inputs": VERB}, Verdict.DEVIATES),
        ({"kind": "check", "holds": True, "inputs": GUESS, "robustness": robust(8)},
         Verdict.REPRODUCED),
        ({"kind": "check", "holds": True, "inputs": GUESS, "robustness": robust(3)},
         Verdict.CONSISTENT),
        ({"kind": "check", "holds": True, "inputs": GUESS, "robustness": robust(0)},
         Verdict.DEVIATES),
        ({"kind": "check", "holds": False, "inputs": GUESS, "robustness": robust(3)},
         Verdict.CONSISTENT),
        ({"kind": "check", "holds": False, "inputs": GUESS, "robustness": robust(0)},
         Verdict.DEVIATES),
        # a robustness record on non-guessed inputs does not change the rule
        ({"kind": "check", "holds": True, "inputs": VERB, "robustness": robust(3)},
         Verdict.REPRODUCED),
    ],
)
def test_decide_follows_the_verdict_rules(kwargs: dict[str, object], verdict: Verdict) -> None:
    assert decide(**kwargs) is verdict  # type: ignore[arg-type]


def test_decide_never_reproduces_a_fitted_check() -> None:
    for inputs in (VERB, GUESS, LOST):
        for rob in (None, robust(8)):
            v = decide(kind="compare", holds=True, inputs=inputs, fitted="U fitted", robustness=rob)
            assert v is Verdict.NOT_REPRODUCIBLE


@pytest.mark.parametrize("holds", [True, False])
def test_decide_refuses_a_guess_without_robustness(holds: bool) -> None:
    with pytest.raises(ValueError, match="rests on a 'guess' input: give robustness"):
        decide(kind="check", holds=holds, inputs=GUESS)


def test_decide_refuses_a_witness_for_a_claim_that_holds() -> None:
    with pytest.raises(ValueError, match="the claim holds"):
        decide(kind="check", holds=True, inputs=VERB, witness=a_witness())


# -- predicates and witnesses --------------------------------------------------------------


def test_predicate_at_its_boundary() -> None:
    assert Predicate("lhs <= rhs", slack=0.0).holds
    assert not Predicate("lhs < rhs", slack=0.0, strict=True).holds
    assert not Predicate("lhs <= rhs", slack=-1e-12).holds  # just past the boundary
    assert Predicate("lhs < rhs", slack=1e-12, strict=True).holds
    with pytest.raises(ValueError, match="NaN"):
        Predicate("x", slack=math.nan)


@pytest.mark.parametrize(
    ("relation", "lhs", "rhs", "violation"),
    [
        ("lhs <= rhs", 0.75, 0.0, 0.75),
        ("lhs < rhs", 1.0, 1.0, 0.0),
        ("energy ratio >= 1", 0.5, 1.0, 0.5),
        ("a > b", 1.0, 1.0, 0.0),
        ("M L == Lbar M", 1.0, 1.25, 0.25),
        ("sum|y|^2 / sum|w|^2 <= gamma^2 (x -> 0)", 6.9, 2.49, 6.9 - 2.49),
    ],
)
def test_a_witness_records_by_how_much_it_violates(
    relation: str, lhs: float, rhs: float, violation: float
) -> None:
    w = Witness({"x": 1}, relation, lhs, rhs)
    assert w.violation == pytest.approx(violation)
    assert w.as_dict()["violation"] == pytest.approx(violation)


@pytest.mark.parametrize(
    ("relation", "lhs", "rhs"),
    [("lhs <= rhs", 0.0, 0.0), ("lhs < rhs", 0.0, 1e-12), ("a >= b", 1.0, 1.0), ("a == b", 2, 2)],
)
def test_a_witness_that_does_not_violate_is_refused(relation: str, lhs: float, rhs: float) -> None:
    with pytest.raises(ValueError, match="does not violate"):
        Witness({}, relation, lhs, rhs)


@pytest.mark.parametrize("relation", ["lhs fails", "0 < x <= 1"])
def test_a_witness_relation_needs_exactly_one_comparison(relation: str) -> None:
    with pytest.raises(ValueError, match="exactly one of"):
        Witness({}, relation, 1.0, 0.0)


# -- robustness ----------------------------------------------------------------------------


def test_robustness_from_a_sweep() -> None:
    rows = [{"pi": p, "seed": i, "holds": p < 1.0, "margin": 1.0 - p} for i, p in
            enumerate([0.5, 0.75, 1.25, 2.0])]
    result = SweepResult(rows=rows)
    r = Robustness.from_sweep(result, "holds", {"pi": "pi in [0.5, 2]"})
    assert (r.points, r.holding, r.fraction) == (4, 2, 0.5)
    r2 = Robustness.from_sweep(result, lambda row: row["margin"] > -0.5, {"pi": "pi in [0.5, 2]"},
                               reading="margin > -0.5")
    assert r2.holding == 3 and r2.reading == "margin > -0.5"
    with pytest.raises(ValueError, match="lack the column 'nope'"):
        Robustness.from_sweep(result, "nope", {"pi": "x"})
    with pytest.raises(ValueError, match="empty sweep"):
        Robustness.from_sweep(SweepResult(rows=[]), "holds", {"pi": "x"})


@pytest.mark.parametrize(
    ("varied", "points", "holding", "message"),
    [
        ({}, 4, 1, "name the varied"),
        ({"pi": "x"}, 0, 0, "points must be an integer >= 1"),
        ({"pi": "x"}, 4, 5, "holding must be an integer in [0, points=4]"),
        ({"pi": "x"}, 4, -1, "holding must be an integer"),
    ],
)
def test_robustness_validates_its_counts(
    varied: dict[str, str], points: int, holding: int, message: str
) -> None:
    with pytest.raises(ValueError, match=re.escape(message)):
        Robustness(varied, points, holding)


# -- the ledger ----------------------------------------------------------------------------


def test_compare_gives_reproduced_within_tolerance(ledger: Ledger) -> None:
    claim = ledger.compare(
        "eigs", np.array([5.0, 5.0 + 1e-14]), method="np.linalg.eigvals", tolerance=ROUNDOFF,
        inputs={"adjacency": "verbatim"},
    )
    assert claim.verdict is Verdict.REPRODUCED and claim.independent
    assert claim.evidence.numbers["max_abs_difference"] == pytest.approx(1e-14, abs=1e-15)


def test_compare_just_past_its_tolerance_deviates_and_needs_an_explanation(ledger: Ledger) -> None:
    # 0.79385 is the boundary of "rounds to 0.7939"; 0.79384 is just past it.
    with pytest.raises(ValueError, match="explain the deviation"):
        ledger.compare("rate", 0.79384, method="m", tolerance=FOUR_DP)
    claim = ledger.compare(
        "rate", 0.79384, method="m", tolerance=FOUR_DP, explanation="a different definition"
    )
    assert claim.verdict is Verdict.DEVIATES
    assert claim.evidence.numbers["max_abs_difference"] == pytest.approx(6e-5)


def test_compare_needs_a_published_value(ledger: Ledger) -> None:
    with pytest.raises(ValueError, match="no published value"):
        ledger.compare("proof-step", 1.0, method="m", tolerance=ROUNDOFF)


def test_compare_accepts_a_callable_method_name(ledger: Ledger) -> None:
    claim = ledger.compare("eigs", [5.0, 5.0], method=np.linalg.eigvals, tolerance=ROUNDOFF)
    assert claim.method.endswith("eigvals")


def test_a_fitted_claim_cannot_be_reproduced(ledger: Ledger) -> None:
    """A check that holds because an input was fitted to the published value is no reproduction."""
    with pytest.raises(ValueError, match="say what the paper would have to give"):
        ledger.compare("rate", 0.7939, method="m", tolerance=FOUR_DP, fitted="b solved from 0.7939")
    claim = ledger.compare(
        "rate", 0.7939, method="m", tolerance=FOUR_DP, fitted="b solved from 0.7939",
        explanation="the paper would have to print b",
    )
    assert claim.verdict is Verdict.NOT_REPRODUCIBLE and not claim.independent
    assert claim.as_dict()["independent"] is False
    assert claim.as_dict()["fitted"] == "b solved from 0.7939"


def test_a_hand_set_verdict_is_refused(ledger: Ledger) -> None:
    with pytest.raises(TypeError, match="was removed"):
        ledger.record("eigs", method="m", reproduced=1, verdict="reproduced")
    with pytest.raises(TypeError):
        ledger.compare("eigs", [5.0, 5.0], method="m", tolerance=ROUNDOFF,  # type: ignore[call-arg]
                       verdict="reproduced")
    with pytest.raises(TypeError):
        ledger.check("proof-step", predicate=Predicate("p", -1.0), method="m",  # type: ignore[call-arg]
                     verdict="flaw", explanation="x")
    with pytest.raises(TypeError):
        ledger.not_checked("proof-step", reason="x", verdict="reproduced")  # type: ignore[call-arg]
    with pytest.raises(TypeError):
        Claim(ClaimSpec("c", "demo", "w", "s"), kind="not_checked", method="",  # type: ignore[call-arg]
              explanation="x", verdict=Verdict.REPRODUCED)
    assert not ledger.claims


def test_a_guess_input_without_robustness_is_refused(ledger: Ledger) -> None:
    with pytest.raises(ValueError, match="'proof-step'.*give robustness"):
        ledger.check("proof-step", predicate=Predicate("bound holds", 0.1), method="m",
                     inputs={"pi": "guess"})
    assert "proof-step" not in ledger.claims


@pytest.mark.parametrize(
    ("holding", "verdict"),
    # fraction 1, just below 1, partial, just above 0, and 0
    [(8, Verdict.REPRODUCED), (7, Verdict.CONSISTENT), (5, Verdict.CONSISTENT),
     (1, Verdict.CONSISTENT), (0, Verdict.DEVIATES)],
)
def test_robustness_fraction_decides_a_guessed_claim(
    ledger: Ledger, holding: int, verdict: Verdict
) -> None:
    claim = ledger.check(
        "proof-step", predicate=Predicate("bound holds at the chosen pi", 0.1), method="m",
        inputs={"pi": "guess", "K": "verbatim"}, robustness=robust(holding),
        explanation="fails for every plausible pi" if holding == 0 else "",
    )
    assert claim.verdict is verdict
    assert claim.as_dict()["robustness"]["fraction"] == holding / 8
    assert f"{holding}/8" in claim.headline


def test_a_failing_check_with_witness_is_a_flaw(ledger: Ledger) -> None:
    claim = ledger.check(
        "proof-step", predicate=Predicate("lhs <= rhs for all x", slack=-0.75), method="m",
        inputs={"U": "verbatim"}, witness=a_witness(), explanation="false for two neighbours",
    )
    assert claim.verdict is Verdict.FLAW
    data = claim.as_dict()
    assert data["witness"] == {"values": {"x": [1, 0]}, "relation": "lhs <= rhs", "lhs": 0.75,
                               "rhs": 0.0, "violation": 0.75}
    assert data["slack"] == -0.75 and data["predicate"] == {"name": "lhs <= rhs for all x",
                                                            "strict": False}
    assert claim.headline == (
        "flaw: at x = [1, 0], lhs <= rhs fails: 0.75 vs 0 (violated by 0.75)"
    )


def test_a_failing_check_without_witness_deviates(ledger: Ledger) -> None:
    with pytest.raises(ValueError, match="explain the deviation"):
        ledger.check("proof-step", predicate=Predicate("p", -0.1), method="m")
    claim = ledger.check("proof-step", predicate=Predicate("p", -0.1), method="m",
                         explanation="no counterexample, the margin is negative")
    assert claim.verdict is Verdict.DEVIATES


def test_predicate_boundary_through_the_ledger(tmp_path: Path) -> None:
    def verdict(slack: float, strict: bool) -> Verdict:
        ledger = Ledger(load_paper_spec(write_spec(tmp_path, GOOD_TOML)))
        return ledger.check("proof-step", predicate=Predicate("p", slack, strict), method="m",
                            explanation="fails").verdict

    assert verdict(0.0, strict=False) is Verdict.REPRODUCED
    assert verdict(0.0, strict=True) is Verdict.DEVIATES
    assert verdict(-1e-12, strict=False) is Verdict.DEVIATES
    assert verdict(1e-12, strict=True) is Verdict.REPRODUCED


def test_a_witness_for_a_holding_predicate_is_refused(ledger: Ledger) -> None:
    with pytest.raises(ValueError, match="the claim holds"):
        ledger.check("proof-step", predicate=Predicate("p", 0.5), method="m", witness=a_witness())


def test_an_unrecoverable_input_makes_a_claim_not_reproducible(ledger: Ledger) -> None:
    claim = ledger.compare("rate", 0.5, method="m", tolerance=FOUR_DP,
                           inputs={"h0": "unrecoverable"}, explanation="h0 is not printed")
    assert claim.verdict is Verdict.NOT_REPRODUCIBLE


def test_an_unknown_input_status_is_named(ledger: Ledger) -> None:
    with pytest.raises(ValueError, match="input 'K' has status 'roughly'; allowed: verbatim"):
        ledger.compare("rate", 0.7939, method="m", tolerance=FOUR_DP, inputs={"K": "roughly"})


def test_not_checked_needs_a_reason(ledger: Ledger) -> None:
    with pytest.raises(ValueError, match="give the reason"):
        ledger.not_checked("proof-step", reason=" ")
    claim = ledger.not_checked("proof-step", reason="The paper gives no data. More text here.")
    assert claim.verdict is Verdict.NOT_CHECKED
    assert claim.headline == "not-checked: The paper gives no data."


def test_default_headline_of_a_comparison_names_both_numbers(ledger: Ledger) -> None:
    claim = ledger.compare("eigs", [5.0, 5.0], method="m", tolerance=ROUNDOFF)
    assert claim.headline == "reproduced: [5, 5] 1/s computed vs [5, 5] published"


def test_a_headline_is_one_line(ledger: Ledger) -> None:
    with pytest.raises(ValueError, match="one line"):
        ledger.compare("eigs", [5.0, 5.0], method="m", tolerance=ROUNDOFF, headline="a\nb")
    claim = ledger.compare("rate", 0.79391, method="m", tolerance=FOUR_DP, headline="rate agrees")
    assert claim.headline == "rate agrees"


class _Cert:
    def as_record(self) -> dict[str, object]:
        return {"proved": True, "inequalities": [{"name": "LMI (44)", "float_margin": 1e-3,
                                                  "verified_margin": 9e-4, "verified": True}]}


def test_certificate_record_is_stored(ledger: Ledger) -> None:
    claim = ledger.check("proof-step", predicate=Predicate("LMI (44) feasible", 1e-3), method="m",
                         certificate=_Cert())
    assert claim.as_dict()["certificate"]["proved"] is True
    with pytest.raises(TypeError, match="as_record"):
        ledger.compare("eigs", [5.0, 5.0], method="m", tolerance=ROUNDOFF, certificate=object())


def test_recording_a_claim_twice_is_an_error(ledger: Ledger) -> None:
    ledger.compare("eigs", [5.0, 5.0], method="m", tolerance=ROUNDOFF)
    with pytest.raises(ValueError, match="recorded twice"):
        ledger.compare("eigs", [5.0, 5.0], method="m", tolerance=ROUNDOFF)


def test_recording_an_unknown_claim_is_an_error(ledger: Ledger) -> None:
    with pytest.raises(KeyError, match="no claim 'typo'"):
        ledger.not_checked("typo", reason="x")


def test_finalize_names_the_missing_claims(ledger: Ledger) -> None:
    ledger.compare("eigs", [5.0, 5.0], method="m", tolerance=ROUNDOFF)
    with pytest.raises(ValueError, match=r"did not record \['rate', 'proof-step'\]"):
        ledger.finalize()


def test_finalize_checks_cited_figures(ledger: Ledger) -> None:
    ledger.compare(
        "eigs", [5.0, 5.0], method="m", tolerance=ROUNDOFF, evidence=Evidence(figures=["fig-eigs"])
    )
    ledger.compare("rate", 0.79391, method="m", tolerance=FOUR_DP)
    ledger.not_checked("proof-step", reason="needs the nonlinear helper")
    with pytest.raises(ValueError, match="cites figure 'fig-eigs'"):
        ledger.finalize()
    ledger.add_figure("fig-eigs", "<svg></svg>", "eigenvalues")
    ledger.finalize()
    assert ledger.verdict_counts() == {
        "reproduced": 2,
        "consistent": 0,
        "deviates": 0,
        "not-reproducible": 0,
        "flaw": 0,
        "not-checked": 1,
    }


def test_changes_name_a_valid_previous_verdict(ledger: Ledger) -> None:
    with pytest.raises(ValueError, match="'almost'"):
        ledger.change("eigs", previous="almost", why="x")
    with pytest.raises(ValueError, match="say why"):
        ledger.change("eigs", previous="reproduced", why=" ")
    with pytest.raises(KeyError, match="no claim 'typo'"):
        ledger.change("typo", previous="reproduced", why="x")
    ch = ledger.change("rate", previous="reproduced", why="b was fitted from the published value")
    assert ledger.changes == [ch] and ch.previous == "reproduced"


def test_add_figure_twice_is_an_error(ledger: Ledger) -> None:
    ledger.add_figure("f", "<svg></svg>", "c")
    with pytest.raises(ValueError, match="added twice"):
        ledger.add_figure("f", "<svg></svg>", "c")


def test_matplotlib_figure_becomes_inline_svg(ledger: Ledger) -> None:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("state x (m)")
    ax.set_title("A line")
    stored = ledger.add_figure("line", fig, "a line")
    assert stored.checked
    assert stored.svg.startswith("<svg") and stored.svg.rstrip().endswith("</svg>")
    assert not plt.fignum_exists(fig.number)  # closed after conversion


# -- coverage and claims.json --------------------------------------------------------------


def test_coverage_counts_checkable_items_settled_by_a_verdict(tmp_path: Path) -> None:
    d = write_spec(tmp_path, COVERED_TOML)
    write_inventory(d)
    ledger = Ledger(load_paper_spec(d))
    ledger.compare("eigs", [5.0, 5.0], method="m", tolerance=ROUNDOFF)
    ledger.not_checked("proof-step", reason="needs the nonlinear helper")  # covers D2: not settled
    assert ledger.coverage() == {
        "checkable": 2,
        "settled": 1,
        "fraction": 0.5,
        "uncovered": ["D2"],
        "not_checkable": [{"id": "D3", "why": "the paper gives no data for the figure"}],
    }


def _seeded_ledger(directory: Path, seed: int) -> Ledger:
    rng = np.random.default_rng(seed)
    ledger = Ledger(load_paper_spec(directory))
    ledger.compare("eigs", 5.0 + 1e-14 * rng.standard_normal(2), method=np.linalg.eigvals,
                   tolerance=ROUNDOFF, inputs={"adjacency": "verbatim"},
                   evidence=Evidence(numbers={"draw": rng.standard_normal(3)}))
    ledger.compare("rate", 0.79391, method="m", tolerance=FOUR_DP, inputs={"pi": "guess"},
                   robustness=robust(int(rng.integers(1, 8))),
                   explanation="holds for part of the plausible range")
    ledger.check("proof-step", predicate=Predicate("bound", -0.75), method="m",
                 witness=Witness({"x": rng.standard_normal(2)}, "lhs <= rhs", 0.75, 0.0),
                 explanation="false")
    ledger.timing("synthesis", float(rng.random()) + 123.0)  # must not reach claims.json
    return ledger


def test_same_seed_gives_a_byte_identical_claims_json(tmp_path: Path) -> None:
    d = write_spec(tmp_path, COVERED_TOML)
    write_inventory(d)
    meta = {"commit": "abc", "seed": 3, "quick": False, "versions": {"numpy": "2.0"}}
    paths = []
    for run in range(2):
        path = tmp_path / f"claims{run}.json"
        _seeded_ledger(d, 3).write_json(path, **meta)  # type: ignore[arg-type]
        paths.append(path)
    assert paths[0].read_bytes() == paths[1].read_bytes()
    other = tmp_path / "other.json"
    _seeded_ledger(d, 4).write_json(other, **meta)  # type: ignore[arg-type]
    assert other.read_bytes() != paths[0].read_bytes()
    data = json.loads(paths[0].read_text())
    assert list(data) == ["paper", "commit", "seed", "quick", "versions", "coverage", "summary",
                          "claims"]
    assert data["summary"]["consistent"] == 1 and data["summary"]["flaw"] == 1
    assert data["coverage"]["settled"] == 2
    assert "synthesis" not in paths[0].read_text() and "123." not in paths[0].read_text()
    assert list(data["claims"][0]) == [
        "id", "where", "statement", "covers", "inputs", "independent", "fitted", "verdict",
        "headline", "published", "computed", "tolerance", "predicate", "slack", "robustness",
        "witness", "certificate", "method", "explanation", "evidence",
    ]


def test_to_jsonable_handles_numpy_complex_and_nonfinite() -> None:
    out = to_jsonable(
        {
            "a": np.array([1.0, 2.0]),
            "z": 1 + 2j,
            "n": math.nan,
            "i": -math.inf,
            "v": Verdict.FLAW,
            "t": (np.int64(3),),
        }
    )
    assert out == {
        "a": [1.0, 2.0],
        "z": {"re": 1.0, "im": 2.0},
        "n": None,
        "i": "-inf",
        "v": "flaw",
        "t": [3],
    }
    json.dumps(out)
