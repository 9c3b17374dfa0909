"""Tests for consensus_verify.claims: published.toml parsing, tolerances, verdict rules, the ledger."""

from __future__ import annotations

import json
import math
from pathlib import Path

import matplotlib
import numpy as np
import pytest

from consensus_verify.claims import (
    Claim,
    ClaimSpec,
    Evidence,
    Ledger,
    Published,
    ReconstructionStatus,
    Tolerance,
    Verdict,
    load_paper_spec,
    to_jsonable,
)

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
    text = GOOD_TOML.replace('source = "demo.txt"\n', "")
    with pytest.raises(ValueError, match="missing 'source'"):
        load_paper_spec(write_spec(tmp_path, text))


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


# -- claims and verdict rules ---------------------------------------------------------------


ONE = Published(1.0)


def _spec(published: Published | None = ONE) -> ClaimSpec:
    return ClaimSpec("c", "demo", "eq. (1)", "statement", published)


def test_claim_needs_a_method() -> None:
    with pytest.raises(ValueError, match="name the method"):
        Claim(_spec(), method=" ", reproduced=1.0, verdict=Verdict.REPRODUCED, tolerance=ROUNDOFF)


@pytest.mark.parametrize(
    "verdict", [Verdict.DEVIATES, Verdict.NOT_REPRODUCIBLE, Verdict.NOT_CHECKED, Verdict.FLAW]
)
def test_every_verdict_but_reproduced_needs_an_explanation(verdict: Verdict) -> None:
    with pytest.raises(ValueError, match="needs an explanation"):
        Claim(_spec(), method="m", reproduced=2.0, verdict=verdict, evidence=Evidence(text="x"))


def test_flaw_needs_evidence() -> None:
    with pytest.raises(ValueError, match="needs evidence"):
        Claim(_spec(None), method="m", reproduced=None, verdict="flaw", explanation="wrong")
    claim = Claim(
        _spec(None),
        method="m",
        reproduced=None,
        verdict="flaw",
        explanation="wrong",
        evidence=Evidence(numbers={"counterexample_margin": -0.3}),
    )
    assert claim.verdict is Verdict.FLAW


def test_reproduced_against_a_published_value_needs_a_tolerance() -> None:
    with pytest.raises(ValueError, match="needs a tolerance"):
        Claim(_spec(), method="m", reproduced=1.0, verdict=Verdict.REPRODUCED)


def test_unknown_verdict_word_is_rejected() -> None:
    with pytest.raises(ValueError, match="'almost'"):
        Claim(_spec(), method="m", reproduced=1.0, verdict="almost", explanation="x")


# -- the ledger ----------------------------------------------------------------------------


def test_compare_gives_reproduced_within_tolerance(ledger: Ledger) -> None:
    claim = ledger.compare(
        "eigs", np.array([5.0, 5.0 + 1e-14]), method="np.linalg.eigvals", tolerance=ROUNDOFF
    )
    assert claim.verdict is Verdict.REPRODUCED
    assert claim.evidence.numbers["max_abs_difference"] == pytest.approx(1e-14, abs=1e-15)


def test_compare_gives_deviates_and_requires_an_explanation(ledger: Ledger) -> None:
    with pytest.raises(ValueError, match="explain the deviation"):
        ledger.compare("rate", 0.8386, method="m", tolerance=FOUR_DP)
    claim = ledger.compare(
        "rate", 0.8386, method="m", tolerance=FOUR_DP, explanation="different definition"
    )
    assert claim.verdict is Verdict.DEVIATES
    assert claim.evidence.numbers["max_abs_difference"] == pytest.approx(0.0447)


def test_compare_needs_a_published_value(ledger: Ledger) -> None:
    with pytest.raises(ValueError, match="no published value"):
        ledger.compare("proof-step", 1.0, method="m", tolerance=ROUNDOFF)


def test_compare_accepts_a_callable_method_name(ledger: Ledger) -> None:
    claim = ledger.compare("eigs", [5.0, 5.0], method=np.linalg.eigvals, tolerance=ROUNDOFF)
    assert claim.method.endswith("eigvals")


def test_recording_a_claim_twice_is_an_error(ledger: Ledger) -> None:
    ledger.compare("eigs", [5.0, 5.0], method="m", tolerance=ROUNDOFF)
    with pytest.raises(ValueError, match="recorded twice"):
        ledger.compare("eigs", [5.0, 5.0], method="m", tolerance=ROUNDOFF)


def test_recording_an_unknown_claim_is_an_error(ledger: Ledger) -> None:
    with pytest.raises(KeyError, match="no claim 'typo'"):
        ledger.record("typo", method="m", reproduced=1, verdict="not-checked", explanation="x")


def test_finalize_names_the_missing_claims(ledger: Ledger) -> None:
    ledger.compare("eigs", [5.0, 5.0], method="m", tolerance=ROUNDOFF)
    with pytest.raises(ValueError, match=r"did not record \['rate', 'proof-step'\]"):
        ledger.finalize()


def test_finalize_checks_cited_figures(ledger: Ledger) -> None:
    ledger.compare(
        "eigs", [5.0, 5.0], method="m", tolerance=ROUNDOFF, evidence=Evidence(figures=["fig-eigs"])
    )
    ledger.compare("rate", 0.79391, method="m", tolerance=FOUR_DP)
    ledger.record(
        "proof-step",
        method="m",
        reproduced=None,
        verdict="not-checked",
        explanation="needs the nonlinear helper",
    )
    with pytest.raises(ValueError, match="cites figure 'fig-eigs'"):
        ledger.finalize()
    ledger.add_figure("fig-eigs", "<svg></svg>", "eigenvalues")
    ledger.finalize()
    assert ledger.verdict_counts() == {
        "reproduced": 2,
        "deviates": 0,
        "not-reproducible": 0,
        "flaw": 0,
        "not-checked": 1,
    }


def test_add_figure_twice_is_an_error(ledger: Ledger) -> None:
    ledger.add_figure("f", "<svg></svg>", "c")
    with pytest.raises(ValueError, match="added twice"):
        ledger.add_figure("f", "<svg></svg>", "c")


def test_matplotlib_figure_becomes_inline_svg(ledger: Ledger) -> None:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    stored = ledger.add_figure("line", fig, "a line")
    assert stored.svg.startswith("<svg") and stored.svg.rstrip().endswith("</svg>")
    assert not plt.fignum_exists(fig.number)  # closed after conversion


def test_write_json_round_trips_in_published_order(ledger: Ledger, tmp_path: Path) -> None:
    ledger.record(
        "proof-step",
        method="m",
        reproduced=None,
        verdict="flaw",
        explanation="false for 2 neighbours",
        evidence=Evidence(numbers={"ratio": np.float64(1.5)}, text="counterexample"),
    )
    ledger.compare("eigs", np.array([5.0, 5.0]), method="m", tolerance=ROUNDOFF)
    path = tmp_path / "claims.json"
    ledger.write_json(path)
    data = json.loads(path.read_text())
    assert [c["id"] for c in data] == ["eigs", "proof-step"]
    assert data[0]["reproduced"] == [5.0, 5.0]
    assert data[0]["tolerance"] == {
        "value": 1e-12,
        "kind": "abs",
        "why": "round-off of a 2x2 eigenproblem",
    }
    assert data[0]["published"] == {"value": [5, 5], "units": "1/s", "quote": "lambda = 5"}
    assert data[1]["verdict"] == "flaw" and data[1]["evidence"]["numbers"] == {"ratio": 1.5}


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
