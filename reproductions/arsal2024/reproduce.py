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

from collections.abc import Callable

import numpy as np
import scipy.linalg

from consensus_verify.claims import Evidence, Ledger, Tolerance
from consensus_verify.graphs import algebraic_connectivity, laplacian, left_null_vector
from consensus_verify.runner import Context

# The paper prints its numbers with 4 decimals.
FOUR_DECIMALS = Tolerance(4, "rounding", "the paper prints 4 decimals")


def _candidate(ctx: Context) -> tuple[str, np.ndarray, str]:
    g = ctx.inputs["candidate_graph"]
    return str(g["name"]), np.asarray(g["adjacency"], dtype=float), str(g["zeta_normalization"])


def _wu_a1(lap: np.ndarray) -> float:
    """Wu (2005) a_1 = min over x orthogonal to 1 of x'((L + L')/2)x / x'x (a cross-check only)."""
    basis = scipy.linalg.null_space(np.ones((1, lap.shape[0])))
    sym = 0.5 * (lap + lap.T)
    return float(np.linalg.eigvalsh(basis.T @ sym @ basis)[0])


def claim_left_null_vector(ledger: Ledger, ctx: Context) -> None:
    """Sec. 4: zeta, the positive left null vector of L (unit 2-norm), on the candidate G*."""
    name, adjacency, norm = _candidate(ctx)
    ctx.progress(f"left null vector of the {name}")
    lap = laplacian(adjacency)
    zeta = left_null_vector(lap, normalization=norm)
    ok = FOUR_DECIMALS.accepts(ledger.spec.claim("left-null-vector").published.value, zeta)  # type: ignore[union-attr]
    ledger.compare(
        "left-null-vector",
        zeta,
        method=left_null_vector,
        tolerance=FOUR_DECIMALS,
        explanation=""
        if ok
        else f"The candidate graph G* (a guess, not the paper's Fig. 1) has zeta = {zeta.round(4)}.",
        evidence=Evidence(
            numbers={
                "residual_norm_zeta_T_L": float(np.linalg.norm(zeta @ lap)),
                "zeta_times_12": (12 * zeta).round(10),
                "zeta_min": float(zeta.min()),
            }
        ),
    )


def claim_general_algebraic_connectivity(ledger: Ledger, ctx: Context) -> None:
    """Sec. 4: a(L) of Yu et al. (2010), on the candidate G*; compared with Wu's a_1."""
    name, adjacency, norm = _candidate(ctx)
    ctx.progress(f"general algebraic connectivity of the {name}")
    lap = laplacian(adjacency)
    zeta = left_null_vector(lap, normalization=norm)
    a_yu = algebraic_connectivity(lap, zeta)
    a_wu = _wu_a1(lap)
    published = float(ledger.spec.claim("general-algebraic-connectivity").published.value)  # type: ignore[union-attr]
    explanation = ""
    if not FOUR_DECIMALS.accepts(published, a_yu):
        wu_matches = FOUR_DECIMALS.accepts(published, a_wu)
        explanation = (
            f"On the candidate graph G* (a guess, not the paper's Fig. 1) the paper's own "
            f"definition (Yu et al. 2010: min over x with zeta'x = 0 of x'Lhat x / x'Upsilon x) "
            f"gives a(L) = {a_yu:.4f}, not {published:.4f}. "
            + (
                f"Wu's (2005) a_1 = min over x orthogonal to 1 of x'((L+L')/2)x / x'x is "
                f"{a_wu:.4f} for G*, which matches the published value: the paper may have "
                "computed another quantity than the one it defines. "
                if wu_matches
                else f"Wu's (2005) a_1 of G* is {a_wu:.4f}, which does not match either. "
            )
            + "The reconstruction notes (section b) report that no 0/1 graph with this zeta has "
            "a Yu a(L) that rounds to 0.7939, so the deviation is not an artefact of the "
            "choice of G* alone."
        )
    ledger.compare(
        "general-algebraic-connectivity",
        a_yu,
        method=algebraic_connectivity,
        tolerance=FOUR_DECIMALS,
        explanation=explanation,
        evidence=Evidence(
            numbers={
                "a_yu_candidate": a_yu,
                "wu_a1_candidate": a_wu,
                "spectral_norm_L": float(np.linalg.norm(lap, 2)),
            }
        ),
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
