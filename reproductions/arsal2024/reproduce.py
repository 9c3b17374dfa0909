"""Reproduce the claims of Arsal, Rehan, Khalid, Hong (2024), "Adaptive Event-Triggered Consensus
Control of Nonlinear Multi-Agent Systems via Output Feedback Methodology".

Run with ``consensus-verify reproduce arsal2024``.  The published values and the inputs are in
``published.toml`` next to this file (``ctx.inputs``); this script only computes.

The graph of the paper's Fig. 1 is not in the source text.  The graph claims are checked on the
CANDIDATE graph G* of ``[inputs.candidate_graph]`` (a guess, not the paper's graph); every
explanation says so.

To add a claim: add its ``[[claims]]`` entry to ``published.toml``, write a function
``claim_<something>(ledger, ctx)`` below and append it to ``CLAIMS``.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from consensus_verify.claims import Evidence, Ledger, Tolerance, Verdict
from consensus_verify.graphs import (
    algebraic_connectivity,
    graphs_with_left_null_vector,
    integer_direction,
    laplacian,
    left_null_vector,
    wu_algebraic_connectivity,
)
from consensus_verify.runner import Context

# The paper prints its numbers with 4 decimals.
FOUR_DECIMALS = Tolerance(4, "rounding", "the paper prints 4 decimals")


def _candidate(ctx: Context) -> tuple[str, np.ndarray, str]:
    g = ctx.inputs["candidate_graph"]
    return str(g["name"]), np.asarray(g["adjacency"], dtype=float), str(g["zeta_normalization"])


def claim_left_null_vector(ledger: Ledger, ctx: Context) -> None:
    """Sec. 4: zeta, the positive left null vector of L (unit 2-norm), on the candidate G*."""
    name, adjacency, norm = _candidate(ctx)
    spec = ledger.spec.claim("left-null-vector")
    assert spec.published is not None
    ctx.progress(f"left null vector of the {name}")
    lap = laplacian(adjacency)
    zeta = left_null_vector(lap, normalization=norm)
    ok = FOUR_DECIMALS.accepts(spec.published.value, zeta)
    ledger.compare(
        "left-null-vector",
        zeta,
        method=left_null_vector,
        tolerance=FOUR_DECIMALS,
        explanation=""
        if ok
        else f"The candidate G* (a guess, not the paper's Fig. 1) has zeta = {zeta.round(4)}.",
        evidence=Evidence(
            numbers={
                "residual_norm_zeta_T_L": float(np.linalg.norm(zeta @ lap)),
                "integer_direction": list(integer_direction(zeta).weights),
                "norm_2": float(np.linalg.norm(zeta)),
            }
        ),
    )


def claim_general_algebraic_connectivity(ledger: Ledger, ctx: Context) -> None:
    """Sec. 4: a(L) of Yu et al. (2010) on G*, and on every 0/1 graph with the published zeta."""
    name, adjacency, norm = _candidate(ctx)
    spec = ledger.spec.claim("general-algebraic-connectivity")
    zeta_spec = ledger.spec.claim("left-null-vector")
    assert spec.published is not None and zeta_spec.published is not None
    published = float(spec.published.value)
    ctx.progress(f"general algebraic connectivity of the {name}")
    lap = laplacian(adjacency)
    zeta = left_null_vector(lap, normalization=norm)
    a_yu = algebraic_connectivity(lap, zeta)
    a_wu = wu_algebraic_connectivity(lap)

    # Is there ANY unweighted graph with the published zeta and the published a(L)?
    ctx.progress("enumerating the 0/1 digraphs whose left null vector is the published zeta")
    family = graphs_with_left_null_vector(zeta_spec.published.value)
    yu_all = np.array([algebraic_connectivity(laplacian(g.astype(float))) for g in family])
    wu_all = np.array([wu_algebraic_connectivity(laplacian(g.astype(float))) for g in family])
    yu_hits = int(sum(FOUR_DECIMALS.accepts(published, v) for v in yu_all))
    wu_hits = int(sum(FOUR_DECIMALS.accepts(published, v) for v in wu_all))
    candidate_in_family = any(np.array_equal(g, adjacency) for g in family)
    nearest = float(yu_all[np.argmin(np.abs(yu_all - published))]) if yu_all.size else math.nan

    evidence = Evidence(
        numbers={
            "a_yu_candidate": a_yu,
            "wu_a1_candidate": a_wu,
            "integer_direction_of_zeta": list(family.weights),
            "strongly_connected_graphs_with_zeta": len(family),
            "candidate_is_one_of_them": candidate_in_family,
            "graphs_with_yu_a_rounding_to_published": yu_hits,
            "graphs_with_wu_a1_rounding_to_published": wu_hits,
            "yu_a_min_over_them": float(yu_all.min()) if yu_all.size else math.nan,
            "yu_a_max_over_them": float(yu_all.max()) if yu_all.size else math.nan,
            "yu_a_nearest_to_published": nearest,
        }
    )
    if FOUR_DECIMALS.accepts(published, a_yu):
        ledger.compare(
            "general-algebraic-connectivity",
            a_yu,
            method=algebraic_connectivity,
            tolerance=FOUR_DECIMALS,
            evidence=evidence,
        )
        return
    if yu_hits == 0:
        explanation = (
            f"Fig. 1 is not in the source, so the graph is unknown. Every one of the {len(family)} "
            f"strongly connected 0/1 digraphs whose left null vector is the published zeta "
            f"(= {list(family.weights)}/{int(round(float(np.linalg.norm(family.weights))))}) was "
            f"enumerated: under the paper's own definition (Yu et al. 2010, min over zeta'x = 0 "
            f"of x'Lhat x / x'Upsilon x) their a(L) lies in [{yu_all.min():.4f}, "
            f"{yu_all.max():.4f}] and none rounds to {published:.4f} (nearest {nearest:.4f}). "
            f"So the published pair (zeta, a(L)) has no unweighted realisation: Fig. 1 has other "
            f"weights, or a(L) was computed with another formula, or a number is misprinted. "
            f"The candidate G* (a guess, not the paper's graph) gives a(L) = {a_yu:.4f}; Wu's "
            f"(2005) a_1 = min over x orthogonal to 1 of x'((L+L')/2)x / x'x is {a_wu:.4f} for "
            f"G*, and {wu_hits} of the enumerated graphs have a Wu a_1 that rounds to the "
            f"published value -- a coincidence of one formula among many tried, not a recovery."
        )
        verdict = Verdict.NOT_REPRODUCIBLE
    else:
        explanation = (
            f"The candidate G* (a guess, not the paper's graph) gives a(L) = {a_yu:.4f}, but "
            f"{yu_hits} of the {len(family)} graphs with the published zeta match under the "
            f"paper's definition: the candidate should be one of those."
        )
        verdict = Verdict.DEVIATES
    ledger.record(
        "general-algebraic-connectivity",
        method=algebraic_connectivity,
        reproduced=a_yu,
        verdict=verdict,
        tolerance=FOUR_DECIMALS,
        explanation=explanation,
        evidence=evidence,
    )


#: The claims of the paper, in the order they are computed.
CLAIMS: list[Callable[[Ledger, Context], None]] = [
    claim_left_null_vector,
    claim_general_algebraic_connectivity,
]


def reproduce(ledger: Ledger, ctx: Context) -> None:
    """Record every claim of ``published.toml`` (the runner then calls ``ledger.finalize()``)."""
    for claim in CLAIMS:
        claim(ledger, ctx)
