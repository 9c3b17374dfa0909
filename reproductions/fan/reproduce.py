"""Reproduce the claims of Fan et al., "Consensus in multi-agent system with communication
constraints based on asynchronous dynamics".

Run with ``consensus-verify reproduce fan``.  The published values and the paper's inputs are in
``published.toml`` next to this file (``ctx.inputs``); this script only computes.

To add a claim: add its ``[[claims]]`` entry to ``published.toml``, write a function
``claim_<something>(ledger, ctx)`` below that computes it with the library and records it
(``ledger.compare`` for a number, ``ledger.record`` otherwise), and append it to ``CLAIMS``.
"""

from __future__ import annotations

from collections.abc import Callable

import matplotlib.pyplot as plt
import numpy as np

from consensus_verify.claims import Evidence, Ledger, Tolerance
from consensus_verify.graphs import laplacian, reduced_laplacian
from consensus_verify.runner import Context


def _graph(ctx: Context) -> tuple[str, np.ndarray]:
    graph = ctx.inputs["graph"]
    return str(graph["name"]), np.asarray(graph["adjacency"], dtype=float)


def claim_reduced_laplacian_eigenvalues(ledger: Ledger, ctx: Context) -> None:
    """Sec. 5: the reduced Laplacian of the complete 5-agent digraph has lambda_2..5 = 5."""
    name, adjacency = _graph(ctx)
    ctx.progress(f"reduced Laplacian of the {name}")
    lap = laplacian(adjacency)
    lbar = reduced_laplacian(lap)
    eig_bar = np.linalg.eigvals(lbar)
    eig_l = np.linalg.eigvals(lap)
    order = np.argsort(eig_bar.real)
    reproduced = eig_bar.real[order]
    # sigma(L) = {0} u sigma(Lbar) (notes, Sec. A): the spectrum of L without one zero.
    rest = np.delete(eig_l, np.argmin(np.abs(eig_l)))
    spectrum_gap = float(
        np.max(np.abs(np.sort_complex(rest) - np.sort_complex(eig_bar.astype(complex))))
    )

    fig, ax = plt.subplots(figsize=(4.8, 3.4))
    ax.axhline(0, color="0.7", lw=0.8)
    ax.axvline(0, color="0.7", lw=0.8)
    ax.plot(eig_l.real, eig_l.imag, "o", ms=11, mfc="none", mew=1.5, label="eig(L)")
    ax.plot(eig_bar.real, eig_bar.imag, "x", ms=8, mew=1.5, label=r"eig($\bar L$)")
    ax.set_xlabel("Re")
    ax.set_ylabel("Im")
    ax.set_xlim(-0.5, float(np.max(eig_l.real)) + 1)
    ax.set_ylim(-1, 1)
    ax.legend(loc="upper left")
    ax.set_title(f"Laplacian spectra, {adjacency.shape[0]} agents")
    ledger.add_figure(
        "laplacian-spectra",
        fig,
        f"Eigenvalues of L and of the reduced Laplacian Lbar for the {name}: "
        "sigma(L) = {0} u sigma(Lbar); every eigenvalue of Lbar is real and equal.",
    )

    ledger.compare(
        "reduced-laplacian-eigenvalues",
        reproduced,
        method=reduced_laplacian,
        # Lbar = n I has integer entries, so LAPACK returns n up to a few ulps (backward error
        # ~ n * eps * ||Lbar|| ~ 1e-14); 1e-12 leaves room for that and nothing else.
        tolerance=Tolerance(1e-12, "abs", "integer matrix; floating-point round-off only"),
        evidence=Evidence(
            numbers={
                "max_abs_imag_part": float(np.max(np.abs(eig_bar.imag))),
                "max_abs_Lbar_minus_nI": float(
                    np.max(np.abs(lbar - adjacency.shape[0] * np.eye(adjacency.shape[0] - 1)))
                ),
                "spectrum_L_minus_one_zero_vs_Lbar": spectrum_gap,
            },
            figures=["laplacian-spectra"],
        ),
    )


#: The claims of the paper, in the order they are computed.
CLAIMS: list[Callable[[Ledger, Context], None]] = [
    claim_reduced_laplacian_eigenvalues,
]


def reproduce(ledger: Ledger, ctx: Context) -> None:
    """Record every claim of ``published.toml`` (the runner then calls ``ledger.finalize()``)."""
    for claim in CLAIMS:
        claim(ledger, ctx)
