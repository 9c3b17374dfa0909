"""Reproduce the claims of Arsal, Rehan, Khalid, Hong (2024), "Adaptive Event-Triggered Consensus
Control of Nonlinear Multi-Agent Systems via Output Feedback Methodology".

Run with ``consensus-verify reproduce arsal2024``.  The published values and the inputs are in
``published.toml`` next to this file (``ctx.inputs``); this script only computes.

The graph of the paper's Fig. 1 is not in the source text.  Every graph-dependent claim is checked
on the CANDIDATE graph G* of ``[inputs.candidate_graph]`` (a guess, not the paper's graph), and
the graph claims also on every 0/1 graph with the published zeta; every explanation says so.  The
triggering parameters, initial conditions and horizons are not in the paper either: the values in
``[inputs.simulation]`` / ``[inputs.trigger]`` are documented guesses, and the (pi, beta, nu) sweep
shows how the conclusions depend on them.

To add a claim: add its ``[[claims]]`` entry to ``published.toml``, write a function
``claim_<something>(ledger, ctx, study)`` below and append it to ``CLAIMS``.  Expensive results
(the graph enumeration, every simulation scenario) are computed once, on first use, by
:class:`_study.Study` and reused by every claim and figure.

Helper modules of this folder (loaded by path under private names): ``_study.py`` (the example
as data, the scenarios, the metrics) and ``_figures.py`` (matplotlib).
"""

from __future__ import annotations

import csv
import math
import os
import re
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from consensus_verify.certificate import InfeasibleError, SynthesisError, check_definite
from consensus_verify.claims import Evidence, Ledger, Tolerance, Verdict
from consensus_verify.graphs import (
    CONNECTIVITY_DEFINITIONS,
    algebraic_connectivity,
    connectivity_table,
    has_spanning_tree,
    integer_direction,
    is_strongly_connected,
    laplacian,
    left_null_vector,
    matching_rows,
    wu_algebraic_connectivity,
)
from consensus_verify.nonlinear import (
    cubic_drag_U,
    cubic_drag_vmax,
    lemma2_counterexample,
    stacked_coupling_bound,
)
from consensus_verify.runner import Context, import_paper_module
from consensus_verify.synthesis.observer_consensus import (
    ControllerLMIData,
    certify_observer_gain,
    check_condition14,
    check_q_above_identity,
    condition15_matrix,
    consensus_spectral_abscissa,
    controller_lmi_obstruction,
    factor_consensus_gain,
    lmi45_matrix,
    lmi45_schur_complement,
    synthesize_controller,
    synthesize_observer,
    theorem1_constants,
)
from consensus_verify.triggering import zeno_bound

_HERE = Path(__file__).resolve().parent


def _load(name: str) -> ModuleType:
    """Import ``<this folder>/<name>.py`` (see :func:`consensus_verify.runner.import_paper_module`)."""
    return import_paper_module(_HERE, name)


_study = _load("_study")
figs = _load("_figures")
Study = _study.Study

# The paper prints its numbers with 4 decimals.
FOUR_DECIMALS = Tolerance(4, "rounding", "the paper prints 4 decimals")
GUESS = "a guess: Fig. 1 is not in the source"
PARAMS_GUESS = (
    "triggering parameters, initial conditions and horizons are documented guesses (not in the paper)"
)


def _g(x: Any) -> str:
    """A table cell: 4 significant digits, '-' for a missing value (NaN becomes None in JSON)."""
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.4g}"


def _point(row: dict[str, Any]) -> str:
    """A sweep point as ``(pi, beta, nu)``."""
    return f"({row['pi']:g}, {row['beta']:g}, {row['nu']:g})"


# =============================================================================================
# Graph quantities
# =============================================================================================


def claim_left_null_vector(ledger: Ledger, ctx: Context, study: Any) -> None:
    """Sec. 4: zeta, the positive left null vector of L (unit 2-norm), on the candidate G*."""
    spec = ledger.spec.claim("left-null-vector")
    assert spec.published is not None
    ctx.progress(f"left null vector of the {study.graph_name}")
    zeta = study.zeta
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
                "residual_norm_zeta_T_L": float(np.linalg.norm(zeta @ study.L)),
                "integer_direction": list(integer_direction(zeta).weights),
                "norm_2": float(np.linalg.norm(zeta)),
                "norm_1 (sum; not the paper's normalisation)": float(zeta.sum()),
                "max (not the paper's normalisation)": float(zeta.max()),
            },
            text=(
                "The published zeta is [7, 3, 3, 6, 5, 4]/12 and 7^2+3^2+3^2+6^2+5^2+4^2 = 144 = 12^2: "
                "the paper normalises ||zeta||_2 = 1.  The graph G* is a guess (one of the graphs "
                "enumerated under general-algebraic-connectivity); every one of them has this zeta."
            ),
        ),
    )


#: Derived columns: a factor-2 slip of Yu's definition (notes b, "other definitions tried").
_DERIVED = {"2 x yu2010": ("yu2010", 2.0), "yu2010 / 2": ("yu2010", 0.5)}


def claim_general_algebraic_connectivity(ledger: Ledger, ctx: Context, study: Any) -> None:
    """Sec. 4: a(L) under every definition, on every 0/1 graph with the published zeta and on G*."""
    spec = ledger.spec.claim("general-algebraic-connectivity")
    assert spec.published is not None
    published = float(spec.published.value)
    family = study.family
    table = [dict(r) for r in study.table]
    for name, (col, factor) in _DERIVED.items():
        for row in table:
            row[name] = factor * row[col]
    columns = [*CONNECTIVITY_DEFINITIONS, *_DERIVED]
    cand = study.candidate_index
    a_yu = algebraic_connectivity(study.L, study.zeta)
    a_wu = wu_algebraic_connectivity(study.L)
    yu_all = np.array([r["yu2010"] for r in table])

    definitions: dict[str, str] = {}
    hits_by_def: dict[str, int] = {}
    for col in columns:
        vals = np.array([r[col] for r in table])
        hits = matching_rows(table, published, decimals=4, columns=[col])
        hits_by_def[col] = len(hits)
        nearest = float(vals[np.argmin(np.abs(vals - published))])
        definitions[f"definition {col}"] = (
            f"{len(hits)} of {len(table)} round to {published:g}; range "
            f"[{vals.min():.4f}, {vals.max():.4f}]; nearest {nearest:.4f}"
        )
    consistent = matching_rows(table, published, decimals=4, columns=columns)
    consistent_desc = [
        f"#{i} ({col} = {v:.6f}; {table[i]['n_edges']} edges: "
        + " ".join(f"{a}<-{b}" for a, b in table[i]["edges"])
        + ")"
        for i, col, v in consistent
    ]
    # the full table as an artefact next to the report
    csv_path = ctx.out_dir / "a_of_L_table.csv"
    with csv_path.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=["index", "n_edges", "edges", *columns, "norm_L", "mu_bound"])
        writer.writeheader()
        for r in table:
            writer.writerow({k: r[k] for k in writer.fieldnames})
    ledger.add_figure(
        "fig-a-of-L",
        figs.a_of_L(table, columns, published, cand),
        f"Every a(L) definition on the {len(table)} strongly connected 0/1 digraphs whose left null "
        f"vector is the published zeta (horizontal jitter for legibility); the star is the "
        f"candidate G* ({GUESS}). Only Wu's a_1 reaches the published value, on {hits_by_def['wu2005_a1']} "
        f"graphs. The whole table is in a_of_L_table.csv.",
    )
    nearest = float(yu_all[np.argmin(np.abs(yu_all - published))])
    wu_hit_idx = [i for i, col, _ in consistent if col == "wu2005_a1"]
    mirror_note = "not a mirror pair"
    if len(wu_hit_idx) == 2:
        w_int = np.asarray(family.weights)
        g1, g2 = (np.asarray(family[i]) for i in wu_hit_idx)
        for i in range(w_int.size):
            for j in range(i + 1, w_int.size):
                if w_int[i] == w_int[j]:
                    perm = np.arange(w_int.size)
                    perm[[i, j]] = perm[[j, i]]
                    if np.array_equal(g1[np.ix_(perm, perm)], g2):
                        mirror_note = (
                            f"a mirror pair: swapping nodes {i + 1} and {j + 1}, both of weight "
                            f"{w_int[i]}, maps one onto the other"
                        )
    evidence = Evidence(
        numbers={
            "0/1 solutions of zeta^T L = 0 (incl. A = 0)": family.n_solutions,
            "strongly connected graphs with the published zeta": len(family),
            "integer direction of zeta": list(family.weights),
            "a_yu (paper's definition) on G*": a_yu,
            "wu2005_a1 on G*": a_wu,
            "candidate G* is graph": f"#{cand}" if cand is not None else "not in the family",
            **definitions,
            "graphs consistent with both zeta and a(L)": consistent_desc or "none",
        },
        figures=["fig-a-of-L"],
        text=(
            "Definitions (graphs.CONNECTIVITY_REFERENCES): yu2010 = min over zeta'x = 0 of "
            "x'Lhat x / x'Upsilon x (the paper's Lemma 1); wu2005_a1 = min over x perp 1 of "
            "x'((L+L')/2)x / x'x; wu2005_a2 (w with max 1); wu2005_a3 (= yu2010); fiedler_sym = "
            "lambda_2((L+L')/2); re_lambda2 = Re lambda_2(L); "
            "lambda2_lhat_l2 = lambda_2(Lhat) with ||zeta||_2 = 1; 2 x yu2010 and yu2010 / 2 are "
            "factor slips.  The table (a_of_L_table.csv) lists every graph and value."
        ),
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
    if hits_by_def["yu2010"] == 0:
        explanation = (
            f"Fig. 1 is not in the source, so the graph is unknown. Every one of the {len(family)} "
            f"strongly connected 0/1 digraphs whose left null vector is the published zeta "
            f"(= {list(family.weights)}/12) was enumerated: under the paper's own definition "
            f"(Yu et al. 2010) their a(L) lies in [{yu_all.min():.4f}, {yu_all.max():.4f}] and none "
            f"rounds to {published:.4f} (nearest {nearest:.4f}). So the published pair (zeta, a(L)) "
            f"has no unweighted realisation under the cited definition: Fig. 1 has other weights, "
            f"a(L) was computed with another formula, or a number is misprinted. Of the "
            f"{len(columns)} definitions tried only Wu's (2005) a_1 hits, on {hits_by_def['wu2005_a1']} "
            f"graphs ({mirror_note}); the candidate G* is "
            f"{'one of them' if cand in wu_hit_idx else 'NOT one of them'} (a_1 = {a_wu:.6f}; its Yu "
            f"a(L) = {a_yu:.4f}). One hit among ~{len(columns)} "
            f"formulas is a coincidence-sized event, so G* remains a guess."
        )
        verdict = Verdict.NOT_REPRODUCIBLE
    else:
        explanation = (
            f"The candidate G* ({GUESS}) gives a(L) = {a_yu:.4f}, but {hits_by_def['yu2010']} of the "
            f"{len(family)} graphs with the published zeta match under the paper's definition: the "
            f"candidate should be one of those."
        )
        verdict = Verdict.DEVIATES
    ledger.record(
        "general-algebraic-connectivity",
        method=connectivity_table,
        reproduced=a_yu,
        verdict=verdict,
        tolerance=FOUR_DECIMALS,
        explanation=explanation,
        evidence=evidence,
    )


def claim_mu_gain_bound(ledger: Ledger, ctx: Context, study: Any) -> None:
    """Theorem 1: 0 < mu < 2 a(L) / (zeta_M ||L||^2), on G* (own and published a) and all graphs."""
    ctx.progress("mu against the bound of Theorem 1")
    mu = study.mu
    own = theorem1_constants(study.L, mu, study.L_ob, study.C, normalization="l2")
    pub = theorem1_constants(study.L, mu, study.L_ob, study.C, normalization="l2", a=study.a_published)
    bounds = np.array([r["mu_bound"] for r in study.table])
    inside = int(np.sum(mu < bounds))
    ok = 0.0 < mu < own.mu_bound and mu < pub.mu_bound
    reproduced = {
        f"bound on G* (own a = {own.a:.4f})": own.mu_bound,
        f"bound on G* (published a = {pub.a:.4f})": pub.mu_bound,
        "mu / bound (own a)": mu / own.mu_bound,
    }
    ledger.record(
        "mu-gain-bound",
        method=theorem1_constants,
        reproduced=reproduced,
        verdict=Verdict.REPRODUCED if ok else Verdict.DEVIATES,
        tolerance=Tolerance(0.0, "abs", "inequality 0 < mu < bound (exact to round-off)"),
        explanation=(
            f"On the candidate G* ({GUESS}) mu = {mu:g} is {100 * mu / own.mu_bound:.1f} % of the "
            f"bound with G*'s own a(L) and {100 * mu / pub.mu_bound:.1f} % with the published a(L): "
            f"consistent. It is not the kappa-optimal gain mu* = a/(zeta_M ||L||^2) = "
            f"{own.mu_bound / 2:.4f} (kappa({mu:g}) = {own.kappa:.4f} < kappa* = {own.kappa_opt:.4f}). "
            f"{inside} of the {bounds.size} graphs with the published zeta admit mu (bound with Yu's a)."
            + ("" if ok else " mu violates the bound on G*.")
        ),
        evidence=Evidence(
            text="Criterion: 0 < mu < bound strictly; the bound (eigenvalues and one SVD of a 6x6 Laplacian) is exact to round-off, far below the 4 printed decimals.",
            numbers={
                "zeta_M (||zeta||_2 = 1)": own.zeta_max,
                "||L||_2 on G*": own.norm_L,
                "kappa(mu) own a / published a": [own.kappa, pub.kappa],
                "kappa* own a / published a": [own.kappa_opt, pub.kappa_opt],
                "graphs admitting mu (of those with zeta)": f"{inside} of {bounds.size}",
                "bound over those graphs [min, max]": [float(bounds.min()), float(bounds.max())],
            }
        ),
    )


# =============================================================================================
# Observer gain
# =============================================================================================


def claim_observer_gain_hurwitz(ledger: Ledger, ctx: Context, study: Any) -> None:
    """Sec. 4.1: eig(A - L_ob C) for the published L_ob."""
    an = study.observer
    ev = np.sort_complex(an.eigenvalues)
    ledger.record(
        "observer-gain-hurwitz",
        method="consensus_verify.synthesis.observer_consensus.analyze_observer_gain",
        reproduced={"max Re eig": an.spectral_abscissa},
        verdict=Verdict.REPRODUCED if an.hurwitz else Verdict.DEVIATES,
        tolerance=Tolerance(0.0, "abs", "Hurwitz: every Re eig < 0"),
        explanation=(
            f"A - L_ob C is Hurwitz: eigenvalues {', '.join(f'{z.real:.4f}{z.imag:+.4f}j' for z in ev if z.imag > 0)} "
            f"(each with its conjugate; three near-identical pairs, one per axis, split slightly by the "
            f"0.0003/0.0008 x-y couplings). The observer error (12) of the linear part converges."
        ),
        evidence=Evidence(
            text="Criterion: every eigenvalue has Re < 0; the smallest |Re| (0.48) is ~1e14 times the round-off of a 6x6 eigenvalue problem.",numbers={"eigenvalues": [complex(z) for z in ev]}),
    )


def claim_observer_gain_lmi44(ledger: Ledger, ctx: Context, study: Any) -> None:
    """(14)/(44) for the published L_ob: the U range (bounded-real lemma), certificates, region."""
    ctx.progress("condition (14)/(44) for the published L_ob")
    an = study.observer
    U_sup = an.U_sup
    v_sup = cubic_drag_vmax(study.k_drag, U_sup)
    cert = study.observer_certificate  # solver-free, at U_design
    q_margin = float(np.linalg.eigvalsh(cert.Q - np.eye(cert.Q.shape[0]))[0])
    # cross-check with the LMI solver: feasible at U_design, infeasible just above U_sup
    try:
        lmi = certify_observer_gain(study.A, study.C, study.H, study.L_ob, study.U_design, precheck=False)
        lmi_ok = bool(lmi.certificate.valid)
        lmi_note = f"Clarabel finds (Gamma, Q > I, eps) at U = {study.U_design:.3g}, re-checked (margin {lmi.certificate.min_margin:.3g})"
    except (InfeasibleError, SynthesisError) as exc:
        lmi_ok, lmi_note = False, f"solver failed at U = {study.U_design:.3g}: {exc}"
    over = 1.05 * U_sup
    try:
        certify_observer_gain(study.A, study.C, study.H, study.L_ob, over, precheck=False)
        over_note = f"unexpectedly feasible at U = {over:.4f}"
    except InfeasibleError:
        over_note = f"infeasible at U = 1.05 U_sup = {over:.4f} (solver), as the bounded-real lemma says"
    except SynthesisError as exc:
        over_note = f"solver inconclusive at U = {over:.4f}: {exc}"
    scen = {"dynamic": study.normal, "link failure": study.failure, "static": study.static}
    vmax_traj = max(max(s.max_abs_v, s.max_abs_vhat) for s in scen.values())
    U_traj = cubic_drag_U(study.k_drag, vmax_traj)
    inside = all(s.region.inside for s in scen.values())
    ok = an.hurwitz and bool(cert.certificate.valid) and lmi_ok and U_traj < U_sup and inside
    region_numbers = {
        f"max |v|, |v^| ({name})": [s.max_abs_v, s.max_abs_vhat] for name, s in scen.items()
    }
    ledger.record(
        "observer-gain-lmi44",
        method="consensus_verify.synthesis.observer_consensus.analyze_observer_gain + bounded_real_certificate",
        reproduced={"U_sup": U_sup, "v_max(U_sup) (m/s)": v_sup, "U_traj": U_traj},
        verdict=Verdict.REPRODUCED if ok else Verdict.DEVIATES,
        tolerance=Tolerance(0.0, "abs", "certificate margin > 1e-7; U_traj < U_sup"),
        explanation=(
            f"(14) with L_ob fixed holds for some Gamma, Q, eps iff A - L_ob C is Hurwitz and "
            f"U ||(sI - A_c)^-1 H||_inf < 1 (bounded-real lemma): for the published L_ob the H-inf norm "
            f"is {an.hinf:.4f} (peak at {an.peak_frequency:.3f} rad/s), so (44) holds exactly for "
            f"U < {U_sup:.4f}, i.e. the drag region |v| < {v_sup:.3f} m/s (U = 3 k v_max^2, k = "
            f"{study.k_drag:g}). The paper never states U. The simulations use the region |v| <= "
            f"{study.v_max:g} m/s (U = {study.U_design:.3f}, a guess): a solver-free Riccati "
            f"certificate with Q > I holds there (margin {cert.certificate.min_margin:.3g}, "
            f"lambda_min(Q - I) = {q_margin:.3g}); {lmi_note}; {over_note}. Along every simulated "
            f"scenario max(|v|, |v^|) = {vmax_traj:.3f} m/s, i.e. U = {U_traj:.3f} "
            f"{'<' if U_traj < U_sup else '>='} {U_sup:.4f}"
            + ("" if inside else " -- but some scenario leaves the chosen region |v| <= v_max")
            + f" ({PARAMS_GUESS})."
        ),
        evidence=Evidence(
            text="Criterion: a re-checked certificate of (14) with Q > I at the chosen U (eigenvalue margin > 1e-7), and the U that the simulated |v|, |v^| need below U_sup.",
            numbers={
                "H-inf norm ||(sI - A_c)^-1 H||": an.hinf,
                "certificate at U_design valid / min margin": [bool(cert.certificate.valid), cert.certificate.min_margin],
                "eps, lambda_max(Gamma) of the certificate": [cert.eps, float(np.linalg.eigvalsh(cert.Gamma)[-1])],
                **region_numbers,
                "region |v| <= v_max kept (all scenarios)": inside,
            }
        ),
    )


def claim_observer_gain_numbers(ledger: Ledger, ctx: Context, study: Any) -> None:
    """Sec. 4.1: solve (44) ourselves; the printed numbers depend on an unstated U and objective."""
    ctx.progress("solving the observer LMI (44)")
    rows = {}
    design = None
    for U in (0.1, study.U_design, 0.59):
        d = synthesize_observer(study.A, study.C, study.H, U)
        if U == study.U_design:
            design = d
        rows[f"our L_ob at U = {U:g} (diag pos, diag vel)"] = [
            float(np.mean(np.diag(d.L_ob[:3]))), float(np.mean(np.diag(d.L_ob[3:])))
        ]
    assert design is not None
    diff = float(np.max(np.abs(design.L_ob - study.L_ob)))
    ledger.record(
        "observer-gain-numbers",
        method=synthesize_observer,
        reproduced=np.round(design.L_ob, 4) + 0.0,  # 4 decimals, as printed (+ 0.0: no "-0")
        verdict=Verdict.NOT_REPRODUCIBLE,
        explanation=(
            f"(44) has infinitely many solutions: the printed L_ob is one of them (feasible for "
            f"U < {study.observer.U_sup:.4f}, see observer-gain-lmi44), but the paper states neither U "
            f"nor the objective or normalisation of its solve, so its digits cannot be regenerated. "
            f"Our certified solution at U = {study.U_design:.3g} (Gamma >= I, Q > I, min ||Y||_F) is "
            f"shown; it differs from the printed one by up to {diff:.3f}. The printed 0.0003/0.0008 "
            f"x-y couplings (of a problem symmetric in x, y, z) suggest an unstructured numerical solve."
        ),
        evidence=Evidence(
            numbers={
                **rows,
                "certificate of our L_ob at U_design (valid, margin)": [
                    bool(design.certificate.valid), design.certificate.min_margin
                ],
                "max |our - printed|": diff,
            }
        ),
    )


# =============================================================================================
# Consensus gain
# =============================================================================================


def claim_consensus_gain_structure(ledger: Ledger, ctx: Context, study: Any) -> None:
    """K = mu B^T P for a symmetric P > 0, and a consensus gain for the linear part."""
    fac = factor_consensus_gain(study.K, study.B, study.mu)
    absc = consensus_spectral_abscissa(study.A, study.B, study.K, study.L)
    all_absc = np.array(
        [consensus_spectral_abscissa(study.A, study.B, study.K, laplacian(g.astype(float))) for g in study.family]
    )
    ok = fac.factorisable and absc < 0
    ledger.record(
        "consensus-gain-structure",
        method=factor_consensus_gain,
        reproduced={"asymmetry": fac.asymmetry, "lambda_min(P~11)": fac.lambda_min_P11, "abscissa": absc},
        verdict=Verdict.REPRODUCED if ok else Verdict.DEVIATES,
        tolerance=Tolerance(1e-3, "rel", "symmetry to 1e-3 rel. (3-4 printed digits)"),
        explanation=(
            f"K/mu = B^T P fixes the velocity rows of P: P~11 = {fac.P11_tilde[0, 0]:.4f} I (symmetric, "
            f"lambda_min {fac.lambda_min_P11:.4f} > 0) and the position-velocity block K_pos/mu = "
            f"{study.K[0, 0] / study.mu:.4f} I (+ the 0.0004 coupling); the position block is free and any "
            f"P~22 > P~21 P~11^-1 P~12 completes a P > 0, so K has the form mu B^T P. Its linear consensus "
            f"abscissa on the candidate G* ({GUESS}) is {absc:.4f} < 0 (slowest Laplacian mode), and "
            f"negative on all {all_absc.size} graphs with the published zeta (max {all_absc.max():.4f}): "
            f"K is a consensus gain for the double integrators."
        ),
        evidence=Evidence(
            text="Criterion: the block of P fixed by K = mu B^T P is symmetric to 1e-3 relative (the printed K has 3-4 significant digits) and positive definite, and the linear consensus spectral abscissa is < 0.",
            numbers={
                "||Bhat|| = ||K||^2 / mu^2": study.bhat,
                "relative residual of the factorisation": fac.residual,
                "spectral abscissa over the graphs with zeta [min, max]": [float(all_absc.min()), float(all_absc.max())],
                "P used for W(t) (free block = 2 P22_min + I), eigenvalues": np.linalg.eigvalsh(study.P),
            }
        ),
    )


def _lmi_data_for_graph(adj: np.ndarray, a: float, study: Any, U: float) -> ControllerLMIData:
    L = np.asarray(laplacian(adj.astype(float)), dtype=float)
    z = left_null_vector(L, normalization=study.zeta_normalization)
    nL = float(np.linalg.norm(L, 2))
    nLC = float(np.linalg.norm(study.L_ob @ study.C, 2))
    mu = study.mu
    kappa = 2 * mu * a - mu**2 * float(z.max()) * nL**2
    return ControllerLMIData(kappa, float(z.max()), float(z.min()), nL**2 * nLC**2, U)


def claim_consensus_gain_lmi45(ledger: Ledger, ctx: Context, study: Any) -> None:
    """(45) printed and congruence form: analytic obstruction, solver confirmation, every graph."""
    ctx.progress("controller LMI (45): obstruction and solver")
    out: dict[str, Any] = {}
    reasons = []
    all_obstructed = True
    for a_name, a in (("own a", None), ("published a", study.a_published)):
        const = theorem1_constants(study.L, study.mu, study.L_ob, study.C, a=a)
        data = const.lmi_data(study.U_design)
        for form in ("printed", "congruence"):
            ob = controller_lmi_obstruction(study.A, study.B, study.H, data, form=form)
            all_obstructed &= ob.obstructed
            try:
                synthesize_controller(study.A, study.B, study.H, data, study.mu, form=form, check_obstruction=False)
                solver = "FEASIBLE (unexpected)"
            except InfeasibleError:
                solver = "infeasible"
            except SynthesisError as exc:
                solver = f"inconclusive: {exc}"
            out[f"(45) {form}, {a_name}: obstruction value / solver"] = f"{ob.value:.4g} / {solver}"
            if a_name == "own a" and form == "congruence":
                reasons.append(ob.reason)
                need = data.zeta_max * (data.Lambda + 1.0)
                out["kappa (G*, own a)"] = data.kappa
                out["needed: kappa > zeta_M (Lambda + 1)"] = need
                out["kappa* = a^2/(zeta_M ||L||^2) (best over mu)"] = const.kappa_opt
                out["Lambda = ||L||^2 ||L_ob C||^2"] = data.Lambda
    # every graph with the published zeta (Yu a of each), congruence form: still obstructed?
    n_obs = 0
    kstar = []
    for g, row in zip(study.family, study.table, strict=True):
        d = _lmi_data_for_graph(g, row["yu2010"], study, study.U_design)
        kstar.append(row["yu2010"] ** 2 / (d.zeta_max * row["norm_L"] ** 2))
        n_obs += controller_lmi_obstruction(study.A, study.B, study.H, d, form="congruence").obstructed
    out["graphs with zeta where (45) is obstructed"] = f"{n_obs} of {len(study.family)}"
    out["max kappa* over those graphs"] = float(max(kstar))
    ledger.record(
        "consensus-gain-lmi45",
        method=controller_lmi_obstruction,
        reproduced={"(45) feasible": not all_obstructed},
        verdict=Verdict.FLAW if all_obstructed else Verdict.NOT_CHECKED,
        explanation=(
            "(45) -- as printed and in the form that is the exact congruence of (15) -- is infeasible "
            "for this example, for every S > 0, so the published K cannot come from a feasible (45). "
            "Reason (synthesis.observer_consensus.controller_lmi_obstruction): A has the eigenvalue 0 "
            "with left eigenvectors w = velocity directions; there w'(SA' + AS)w = 0 for EVERY S, and "
            "every Schur term only adds PSD matrices, so (45) needs kappa ||B'w||^2 > zeta_M Lambda + "
            "w'(zeta_M HH')w, i.e. kappa > zeta_M (Lambda + 1) since H = B. With Lambda = ||L||^2 "
            f"||L_ob C||^2 = {out['Lambda = ||L||^2 ||L_ob C||^2']:.2f} this needs kappa > "
            f"{out['needed: kappa > zeta_M (Lambda + 1)']:.2f}, while kappa <= kappa* = "
            f"{out['kappa* = a^2/(zeta_M ||L||^2) (best over mu)']:.4f} for any mu. Clarabel agrees "
            f"(infeasible) for both forms and both a(L) values; the obstruction holds on {n_obs} of "
            f"the {len(study.family)} graphs with the published zeta, so it does not hinge on the "
            f"guess G*. " + (reasons[0] if reasons else "")
            if all_obstructed
            else "The analytic obstruction did not apply: " + "; ".join(reasons)
        ),
        evidence=Evidence(numbers=out),
    )


# =============================================================================================
# Figures 2-16: the simulated example
# =============================================================================================


def _events(sc: Any, causes: tuple[str, ...] = ("trigger",)) -> tuple[np.ndarray, ...]:
    return tuple(sc.result.event_times(list(causes)))


def figures(ledger: Ledger, ctx: Context, study: Any) -> None:
    """Regenerate Figs. 2-16 (and the comparison figures) from the scenarios, once."""
    ctx.progress("drawing the figures")
    T = study.horizon
    half = study.A.shape[0] // 2
    n, f, s = study.normal, study.failure, study.static
    note = f"Candidate G* ({GUESS}); {PARAMS_GUESS}."
    ledger.add_figure(
        "fig-2-4",
        figs.trajectories(n.t, n.result.x[:, :, :half], t_end=T, ylabel="position",
                          title="Figs. 2-4: positions, adaptive rule (16), normal links"),
        f"Positions d_x, d_y, d_z of the six agents under the dynamic rule (16). {note}",
    )  # fmt: skip
    ledger.add_figure(
        "fig-5-7",
        figs.trajectories(n.t, n.result.x[:, :, half:], t_end=T, ylabel="velocity",
                          title="Figs. 5-7: velocities, adaptive rule (16), normal links"),
        f"Velocities v_x, v_y, v_z. {note}",
    )  # fmt: skip
    ledger.add_figure(
        "fig-8",
        figs.inputs(n.t, n.result.u, _events(n), t_end=T,
                    title="Fig. 8: event-triggered input u_x, adaptive rule (16)"),
        f"Held input u_x of every agent and each agent's trigger events. {note}",
    )  # fmt: skip
    lower = study.rule.h_lower_bound(n.t, 6)[:, 0]
    upper = study.h0 * np.exp(-study.beta * n.t)
    ledger.add_figure(
        "fig-9",
        figs.internal_variables(n.t, n.result.h, lower, upper, t_end=n.horizon,
                                title="Fig. 9: internal variables h_i (log scale)"),
        f"h_i(t) over the long horizon between h(0)exp(-(beta+nu pi)t) (eq. (18)) and h(0)exp(-beta t). {note}",
    )  # fmt: skip
    shade = [(fl.t_start, fl.t_end) for fl in study.failures]
    ledger.add_figure(
        "fig-10-12",
        figs.trajectories(f.t, f.result.x[:, :, :half], t_end=T, ylabel="position", shade=shade,
                          title="Figs. 10-12: positions under link failures (grey: failure intervals)"),
        f"a21 = a45 = 0 on [2, 5) s and a34 = a56 = 0 on [8, 11) s (a56 is not a link of G*). {note}",
    )  # fmt: skip
    ledger.add_figure(
        "fig-13-15",
        figs.trajectories(s.t, s.result.x[:, :, :half], t_end=T, ylabel="position",
                          title="Figs. 13-15: positions, static threshold ||Bhat|| ||e_i||^2 >= pi h(0)"),
        f"Static comparison: the dynamic rule with h frozen at h(0) (the paper gives no static rule or threshold). {note}",
    )  # fmt: skip
    ledger.add_figure(
        "fig-16",
        figs.inputs(s.t, s.result.u, _events(s), t_end=s.horizon,
                    title="Fig. 16: input u_x, static threshold (long horizon)"),
        f"Held input u_x and events under the static threshold. {note}",
    )  # fmt: skip
    curves = {
        "dynamic (16)": (n.t, n.pos_err),
        "dynamic, link failures": (f.t, f.pos_err),
        "static threshold": (s.t, s.pos_err),
    }
    for T_p, sc in study.periodic.items():
        curves[f"periodic T = {T_p:g} s"] = (sc.t, sc.pos_err)
    ledger.add_figure(
        "fig-disagreement",
        figs.disagreement_curves(curves, eps=study.settle_thresholds[-1],
                                 title="Consensus error max_ij ||p_i - p_j|| of every scenario"),
        f"The consensus error (2) of every simulated scenario (log scale). {note}",
    )  # fmt: skip


def _consensus_tolerance(study: Any) -> Tolerance:
    return Tolerance(study.consensus_fraction, "rel", "end error / initial; still decaying")


def _consensus_criterion(study: Any, what: str) -> str:
    return (
        f"Criterion (the paper gives no number): max_ij ||{what}_i - {what}_j|| at the end of the long "
        f"run below {100 * study.consensus_fraction:g} % of its initial value, and still decaying "
        f"exponentially (fitted rate > 0 over the second half of the long run)."
    )


def _at(study: Any, sc: Any) -> str:
    """'at T s and at T_long s' (or just 'at T s' when the long run is the figure horizon)."""
    T, TL = study.horizon, sc.horizon
    if TL <= T:
        return f"{sc.err_at(T):.3g} m at {T:g} s"
    return f"{sc.err_at(T):.3g} m at {T:g} s and {sc.err_at(TL):.3g} m at {TL:g} s"


def claim_fig_2_4(ledger: Ledger, ctx: Context, study: Any) -> None:
    n = study.normal
    TL = n.horizon
    e0, eL = float(n.pos_err[0]), n.err_at(TL)
    rate = _study.decay_rate(n.t, n.pos_err, TL / 2, TL)
    settle = {f"{e:g} m": _study.settling_time(n.t, n.pos_err, e) for e in study.settle_thresholds}
    ok = eL < study.consensus_fraction * e0 and rate > 0
    ledger.record(
        "fig-2-4-position-consensus",
        method="consensus_verify.sim.event_triggered.simulate",
        reproduced={f"max_ij ||p_i - p_j|| at {TL:g} s / initial": eL / e0, "decay rate (1/s)": rate},
        verdict=Verdict.REPRODUCED if ok else Verdict.DEVIATES,
        tolerance=_consensus_tolerance(study),
        explanation=(
            f"The positions converge: the consensus error falls from {e0:.3g} m to {_at(study, n)}, "
            f"decaying exponentially at {rate:.3f} /s over the second half of the run. Checked on the "
            f"candidate G* ({GUESS}); {PARAMS_GUESS}."
            + ("" if ok else f" The criterion fails on this horizon: the end error is {100 * eL / e0:.2g} % of "
               f"the initial one (criterion {100 * study.consensus_fraction:g} %) -- a longer run decides.")
        ),
        evidence=Evidence(
            text=_consensus_criterion(study, "p"),
            numbers={
                "time to reach the threshold (s)": settle,
                "Assumption 3 region kept (max |v|, |v^|)": [n.max_abs_v, n.max_abs_vhat],
                "numerical check: normal run re-simulated with dt/2": study.accuracy_check,
                "RK4 steps, right-hand sides, wall time (s)": [
                    n.result.stats["n_steps"], n.result.stats["n_rhs"], n.result.stats["wall_time"]
                ],
            },
            figures=["fig-2-4", "fig-disagreement"],
        ),
    )


def claim_fig_5_7(ledger: Ledger, ctx: Context, study: Any) -> None:
    n = study.normal
    T, TL = study.horizon, n.horizon
    half = study.A.shape[0] // 2
    e0, eT = float(n.vel_err[0]), float(_study.value_at(n.t, n.vel_err, T))
    eL = float(n.vel_err[-1])
    rate = _study.decay_rate(n.t, n.vel_err, TL / 2, TL)
    t_10 = _study.settling_time(n.t, n.vel_err, 0.1 * e0)
    vbar = n.result.x[:, :, half:].mean(axis=1)
    speed_T = float(np.linalg.norm(_study.value_at(n.t, vbar, T)))
    speed_0 = float(np.linalg.norm(vbar[0]))
    ok = eL < study.consensus_fraction * e0 and rate > 0
    ledger.record(
        "fig-5-7-velocity-consensus",
        method="consensus_verify.sim.event_triggered.simulate",
        reproduced={
            f"max_ij ||v_i - v_j|| at {TL:g} s / initial": eL / e0,
            f"common speed |v_bar| at {T:g} s (m/s)": speed_T,
        },
        verdict=Verdict.REPRODUCED if ok else Verdict.DEVIATES,
        tolerance=_consensus_tolerance(study),
        explanation=(
            f"The velocities agree: their spread falls from {e0:.3g} m/s to {eT:.3g} m/s at {T:g} s"
            + (f" and {eL:.3g} m/s at {TL:g} s" if TL > T else "")
            + f" (below 10 % of the initial spread from t = {t_10:.2f} s; rate "
            f"{rate:.3f} /s over the second half). The common velocity has magnitude {speed_T:.3g} m/s at "
            f"{T:g} s (initial mean {speed_0:.3g} m/s): the consensus inputs nearly cancel over the "
            f"agents, so the group drifts on, slowly braked by the drag -k v^3 -- a 'reasonable velocity' "
            f"set by the initial conditions. Candidate G* ({GUESS}); {PARAMS_GUESS}."
            + ("" if ok else f" The criterion fails on this horizon: the end spread is {100 * eL / e0:.2g} % of "
               f"the initial one (criterion {100 * study.consensus_fraction:g} %) -- a longer run decides.")
        ),
        evidence=Evidence(
            text=_consensus_criterion(study, "v"),
            numbers={"initial velocity spread (m/s)": e0},
            figures=["fig-5-7"],
        ),
    )


def claim_fig_8(ledger: Ledger, ctx: Context, study: Any) -> None:
    n = study.normal
    T, TL, w = study.horizon, n.horizon, study.window
    ev = _events(n)
    cnt_T = _study.window_counts(tuple(e[e < T] for e in ev), T, w).sum(axis=1)
    cnt_L = _study.window_counts(ev, TL, w).sum(axis=1)
    mean_tau = _study.window_mean_interval(ev, TL, w)
    taus = np.concatenate([np.diff(e[e < T]) for e in ev])
    cv = float(np.std(taus) / np.mean(taus))
    first_T, last_T = int(cnt_T[0]), int(cnt_T[-1])
    ok = last_T > first_T and cv > 0.1
    dip = " (after a first drop)" if cnt_T.size > 2 and cnt_T[1] < cnt_T[0] else ""
    ledger.record(
        "fig-8-intervals-shrink",
        method="consensus_verify.sim.event_triggered.EventTriggeredResult.event_times",
        reproduced={f"events per {w:g}-s window (all agents), 0-{T:g} s": cnt_T.tolist()},
        verdict=Verdict.REPRODUCED if ok else Verdict.DEVIATES,
        tolerance=Tolerance(0.0, "abs", f"more events in the last {w:g}-s window than the first"),
        explanation=(
            f"The inputs are piecewise constant with aperiodic events (coefficient of variation of the "
            f"inter-event times {cv:.2f}). Network events per {w:g}-s window: {cnt_T.tolist()} up to "
            f"{T:g} s"
            + (f" and {cnt_L.tolist()} over the long run" if TL > T else "")
            + (
                f". The event rate is larger at the end than at the start{dip}, i.e. the intervals "
                f"shorten, as the paper describes -- but this is the onset of the densification examined "
                f"under energy-efficiency: the threshold pi_i h_i decays faster than the consensus error. "
                if ok
                else ". The event rate does not end above its initial value on this horizon: the "
                "intervals do not shorten here. "
            )
            + f"Candidate G* ({GUESS}); {PARAMS_GUESS}."
        ),
        evidence=Evidence(
            text=f"Criterion: more events in the last {w:g}-s window of the figure horizon than in the first (shorter mean inter-event time), and aperiodic events (coefficient of variation of the inter-event times > 0.1).",
            numbers={
                "mean inter-event time per window, agent-average (s)": np.nanmean(mean_tau, axis=1).tolist(),
                "events per agent (figure horizon)": [int((e < T).sum()) for e in ev],
            },
            figures=["fig-8", "fig-events"],
        ),
    )


def claim_fig_9(ledger: Ledger, ctx: Context, study: Any) -> None:
    n = study.normal
    h = n.result.h
    lower = study.rule.h_lower_bound(n.t, 6)
    upper = study.h0 * np.exp(-study.beta * n.t)[:, None]
    # h is advanced by exact variation of constants; on the grid it is interpolated with the
    # step's quadrature, relative error ~1e-10: a 1e-6 relative slack separates that from a
    # real violation of the bounds (which would be O(1) relative).
    slack = 1e-6
    low_ok = bool(np.all(h >= lower * (1 - slack)))
    up_ok = bool(np.all(h <= upper * (1 + slack)))
    rates = [_study.decay_rate(n.t, h[:, i], 0.0, n.horizon) for i in range(h.shape[1])]
    lo_r, hi_r = study.beta, study.beta + study.nu * study.pi
    ok = low_ok and up_ok and all(lo_r - 1e-9 <= r <= hi_r + 1e-9 for r in rates)
    ledger.record(
        "fig-9-h-decay",
        method="consensus_verify.sim.event_triggered.simulate (h_i by variation of constants)",
        reproduced={"fitted decay rates of h_i (1/s)": rates},
        verdict=Verdict.REPRODUCED if ok else Verdict.DEVIATES,
        tolerance=Tolerance(slack, "rel", "bounds of (18) to 1e-6 rel.; rates in [beta, beta + nu pi]"),
        explanation=(
            f"h_i decays exponentially, at fitted rates {', '.join(f'{r:.3f}' for r in rates)} /s, "
            f"inside [beta, beta + nu pi] = [{lo_r:g}, {hi_r:g}] as (16)-(18) force: "
            f"h' = -beta h - nu ||Bhat|| ||e||^2 with 0 <= ||Bhat|| ||e||^2 <= pi h between events. "
            f"h_i({n.horizon:g} s) is {float(h[-1].max()):.2g} at most: the threshold vanishes, which is "
            f"what makes the triggering dense later (energy-efficiency). {PARAMS_GUESS.capitalize()}."
        ),
        evidence=Evidence(
            text=f"Criterion: h_i between h(0)exp(-(beta+nu pi)t) (eq. (18)) and h(0)exp(-beta t) at every grid point (relative slack 1e-6 >> the ~1e-10 quadrature error of h), fitted rates in [beta, beta + nu pi] = [{lo_r:g}, {hi_r:g}].",
            numbers={"lower bound (18) holds": low_ok, "upper bound h(0)exp(-beta t) holds": up_ok},
            figures=["fig-9"],
        ),
    )


def claim_fig_10_12(ledger: Ledger, ctx: Context, study: Any) -> None:
    n, f = study.normal, study.failure
    T = study.horizon
    mask = n.t <= T + 1e-9
    t_n = {e: _study.settling_time(n.t[mask], n.pos_err[mask], e) for e in study.settle_thresholds}
    t_f = {e: _study.settling_time(f.t, f.pos_err, e) for e in study.settle_thresholds}
    both = [e for e in study.settle_thresholds if math.isfinite(t_n[e]) and math.isfinite(t_f[e])]
    eps = min(both) if both else math.nan
    eT_n, eT_f = n.err_at(T), f.err_at(T)
    t_last = max(fl.t_end for fl in study.failures)
    r_f = _study.decay_rate(f.t, f.pos_err, t_last + 1.0, T)
    r_n = _study.decay_rate(n.t, n.pos_err, t_last + 1.0, T)
    conn = {}
    weak: list[str] = []
    spanning: list[bool] = []
    absent_all: list[str] = []
    for fl in study.failures:
        adj = study.failure_network.adjacency_at(0.5 * (fl.t_start + fl.t_end))
        absent = [f"a{i + 1}{j + 1}" for i, j in fl.links if study.adjacency[i, j] == 0]
        absent_all += absent
        if not is_strongly_connected(adj):
            weak.append(f"[{fl.t_start:g}, {fl.t_end:g}) s")
            spanning.append(has_spanning_tree(adj))
        conn[f"G* during [{fl.t_start:g}, {fl.t_end:g}) s"] = (
            f"strongly connected: {is_strongly_connected(adj)}, spanning tree: {has_spanning_tree(adj)}"
            + (f"; {', '.join(absent)} not a link of G*" if absent else "")
        )
    later = bool(both) and t_f[eps] > t_n[eps] and eT_f > eT_n
    ok = r_f > 0 and later
    ev_n = int(sum((e < T).sum() for e in _events(n)))
    ev_f = int(sum(e.size for e in _events(f)))
    ledger.record(
        "fig-10-12-link-failure",
        method="consensus_verify.sim.event_triggered.simulate (LinkFailure)",
        reproduced={
            f"time to {eps:g} m: normal / failure (s)": [t_n.get(eps, math.nan), t_f.get(eps, math.nan)],
            f"error at {T:g} s: normal / failure (m)": [eT_n, eT_f],
            f"decay rate after {t_last + 1:g} s: normal / failure (1/s)": [r_n, r_f],
        },
        verdict=Verdict.REPRODUCED if ok else Verdict.DEVIATES,
        tolerance=Tolerance(0.0, "abs", "converges again; reaches thresholds later"),
        explanation=(
            f"With the failures the positions still converge -- after the links are restored the error "
            f"decays at {r_f:.3f} /s (normal links: {r_n:.3f} /s) -- but later: {eT_f:.3g} m vs {eT_n:.3g} m "
            f"at {T:g} s; time to reach "
            + "; ".join(f"{e:g} m: {t_f[e]:.2f} s vs {t_n[e]:.2f} s" for e in study.settle_thresholds)
            + f" (inf: not within {T:g} s). "
            + (
                f"During {', '.join(weak)} G* is not strongly connected (it keeps a spanning tree: "
                f"{all(spanning)}), so Assumption 2 fails there; Theorems 1 and 3 also assume a fixed "
                f"graph. "
                if weak
                else "G* stays strongly connected during the failures. "
            )
            + (f"{', '.join(absent_all)} is not a link of G*. " if absent_all else "")
            + f"The failures cost events: {ev_f} vs {ev_n}. Candidate G* ({GUESS}); {PARAMS_GUESS}."
        ),
        evidence=Evidence(
            text=f"Criterion: after the last failure the error decays exponentially again (fitted rate > 0 on [{t_last + 1:g}, {T:g}] s); it is larger at {T:g} s and reaches the smallest threshold of {study.settle_thresholds} m that both runs reach later than with normal links.",
            numbers={
                **conn,
                "trigger events up to the figure horizon: normal / failure": [ev_n, ev_f],
                "switch-forced events (failure run)": int(np.sum(f.result.event_cause == 2)),
                "Assumption 3 region kept (max |v|, |v^|)": [f.max_abs_v, f.max_abs_vhat],
            },
            figures=["fig-10-12", "fig-disagreement"],
        ),
    )


def claim_fig_13_15(ledger: Ledger, ctx: Context, study: Any) -> None:
    n, s = study.normal, study.static
    TL = s.horizon
    r_s = _study.decay_rate(s.t, s.pos_err, TL / 2, TL)
    r_n = _study.decay_rate(n.t, n.pos_err, TL / 2, TL)
    eL_s, eL_n = s.err_at(TL), n.err_at(TL)
    # residual error: over the second half of the long run the static error does not even halve
    # (it stalls) while the dynamic one does, and it ends above 10x the dynamic error.
    q_s, q_n = eL_s / s.err_at(TL / 2), eL_n / n.err_at(TL / 2)
    ok = q_s >= 0.5 and q_n < 0.5 and eL_s > 10 * eL_n
    ledger.record(
        "fig-13-15-static-residual-error",
        method="consensus_verify.sim.event_triggered.simulate (StaticTrigger)",
        reproduced={
            f"consensus error at {TL:g} s: static / dynamic (m)": [eL_s, eL_n],
            f"e({TL:g} s) / e({TL / 2:g} s): static / dynamic": [q_s, q_n],
        },
        verdict=Verdict.REPRODUCED if ok else Verdict.DEVIATES,
        tolerance=Tolerance(0.5, "rel", "stalls: e(T)/e(T/2) >= 0.5; > 10x dynamic"),
        explanation=(
            f"Under the constant threshold the error stalls: {_at(study, s)} (e({TL:g})/e({TL / 2:g}) = "
            f"{q_s:.2f}; fitted rate {r_s:.3f} /s over the second half), while the dynamic rule keeps "
            f"converging ({eL_n:.3g} m, ratio {q_n:.2f}, {r_n:.3f} /s): practical, not exact, consensus, "
            f"as the paper says -- the constant threshold lets ||e_i|| reach "
            f"{math.sqrt(study.static_pi * study.static_h0 / study.bhat):.3g} forever. The paper does not "
            f"give its static rule; this is (16) with h frozen at h(0) (the literal h = 0 would trigger "
            f"continuously: triggering.ZeroThresholdTrigger). Candidate G* ({GUESS}); {PARAMS_GUESS}."
            + ("" if ok else " The residual-error criterion fails on this horizon (see the ratios): a longer "
               "run decides.")
        ),
        evidence=Evidence(
            text=f"Criterion (residual error): over the second half of the long run the static error does not fall below half its value at {TL / 2:g} s while the dynamic one does, and the static error ends above 10x the dynamic one.",
            numbers={
                "static threshold pi h(0) / ||Bhat|| on ||e_i||^2": study.static_pi * study.static_h0 / study.bhat,
                "events per agent (static, long horizon)": s.result.events_per_agent().tolist(),
            },
            figures=["fig-13-15", "fig-disagreement"],
        ),
    )


def claim_fig_16(ledger: Ledger, ctx: Context, study: Any) -> None:
    s = study.static
    ev = _events(s)
    mean_tau = np.nanmean(_study.window_mean_interval(ev, s.horizon, study.window), axis=1)
    cnt = _study.window_counts(ev, s.horizon, study.window).sum(axis=1)
    finite = mean_tau[np.isfinite(mean_tau)]
    ok = finite.size >= 2 and finite[-1] > finite[0]
    ledger.record(
        "fig-16-static-intervals-grow",
        method="consensus_verify.sim.event_triggered.EventTriggeredResult.event_times",
        reproduced={"mean inter-event time per window, agent-average (s)": mean_tau.tolist()},
        verdict=Verdict.REPRODUCED if ok else Verdict.DEVIATES,
        tolerance=Tolerance(0.0, "abs", "mean interval: last window > first"),
        explanation=(
            f"Under the static threshold the intervals grow: mean inter-event time per "
            f"{study.window:g}-s window {', '.join(f'{x:.3g}' for x in mean_tau)} s (network events per "
            f"window {cnt.tolist()}). Growing intervals go with the stalled error (fig-13-15): the "
            f"threshold does not shrink with the error. {PARAMS_GUESS.capitalize()}."
        ),
        evidence=Evidence(
            text=f"Criterion: the agent-averaged mean inter-event time in the last {study.window:g}-s window is longer than in the first.",figures=["fig-16", "fig-events"]),
    )


# =============================================================================================
# Energy and Zeno
# =============================================================================================


def claim_energy(ledger: Ledger, ctx: Context, study: Any) -> None:
    """Events vs periodic sampling at the same accuracy, events per window, the parameter sweep."""
    n, s = study.normal, study.static
    TL, w = n.horizon, study.window
    ev = _events(n)
    cnt = _study.window_counts(ev, TL, w).sum(axis=1)
    cnt_s = _study.window_counts(_events(s), TL, w).sum(axis=1)
    # exponential growth rate of the event rate over the second half of the long run
    centres = w * (np.arange(cnt.size) + 0.5)
    m = (centres >= TL / 2) & (cnt > 0)
    growth = float(np.polyfit(centres[m], np.log(cnt[m]), 1)[0]) if m.sum() >= 2 else math.nan
    # mechanism: tau ~ sqrt(pi h / ||Bhat||) / ||s'||, h ~ exp(-r_h t), ||s'|| ~ exp(-r_c t)
    r_h = float(np.mean([_study.decay_rate(n.t, n.result.h[:, i], TL / 2, TL) for i in range(6)]))
    r_c = _study.decay_rate(n.t, n.pos_err, TL / 2, TL)
    predicted = r_h / 2 - r_c
    # periodic sampling at the same accuracy: the largest period (inside the drag region) whose
    # consensus error at the end of the long run is no larger than the dynamic rule's; the errors
    # at the checkpoints (every window from the figure horizon on) are reported alongside.
    checkpoints = [t for t in np.arange(w, TL + 1e-9, w) if t >= min(study.horizon, TL)]
    dyn_err = [n.err_at(t) for t in checkpoints]
    per_rows = {}
    matched = None
    for T_p, sc in sorted(study.periodic.items()):
        errs = [sc.err_at(t) for t in checkpoints]
        as_good = errs[-1] <= dyn_err[-1]
        worst = max(e / d for e, d in zip(errs, dyn_err, strict=True))
        updates = int(sc.result.events_per_agent()[0])
        per_rows[f"periodic T = {T_p:g} s: updates/agent; error at checkpoints; worst ratio to dynamic; in region"] = (
            f"{updates}; {', '.join(f'{e:.3g}' for e in errs)} m; {worst:.2f}; {sc.region.inside}"
        )
        if as_good and sc.region.inside:
            matched = (T_p, updates, worst)
    dyn_updates = n.result.events_per_agent(("trigger",))
    sweep = study.sweep
    ctx.progress("writing the sweep table")
    lines = [
        "pi     beta   nu    beta-(1-nu)pi  completed  events/agent  stopped(s)  error@end(m)  rate(1/s)  events: first/last window",
    ]
    for r in sweep:
        lines.append(
            f"{r['pi']:<6g} {r['beta']:<6g} {r['nu']:<5g} {_g(r['decay_condition']):<14} "
            f"{str(r['completed']):<10} {_g(r['events_total'] / 6):<13} {_g(r['stopped_at_s']):<11} "
            f"{_g(r['final_disagreement_m']):<13} {_g(r['consensus_rate']):<10} "
            f"{_g(r['first_window_events'])}/{_g(r['last_window_events'])}"
        )
    table = "\n".join(lines)
    ledger.notes.append(
        f"(pi, beta, nu) sweep (energy-efficiency claim): dynamic rule (16) on the candidate G* "
        f"({GUESS}), horizon {study.sweep_horizon:g} s, same initial conditions, stopped at "
        f"{study.sweep_max_events} events; windows of {w:g} s.\n{table}"
    )
    with (ctx.out_dir / "sweep.csv").open("w", newline="", encoding="utf-8") as fh:
        wr = csv.DictWriter(fh, fieldnames=list(sweep[0]))
        wr.writeheader()
        wr.writerows(sweep)
    ledger.add_figure(
        "fig-sweep",
        figs.sweep(sweep, title=f"(pi, beta, nu) sweep, {study.sweep_horizon:g} s (candidate G*, guessed parameters)"),
        f"Events per agent and events in the first and last {w:g}-s window for each (pi, beta, nu); "
        f"red: stopped at {study.sweep_max_events} events (dense triggering). Table under Notes and in "
        f"sweep.csv. Candidate G* ({GUESS}).",
    )
    series = {"dynamic (16)": cnt, "static threshold": cnt_s}
    for T_p, sc in sorted(study.periodic.items()):
        series[f"periodic T = {T_p:g} s"] = _study.window_counts(_events(sc, ("periodic",)), TL, w).sum(axis=1)
    ledger.add_figure(
        "fig-events",
        figs.events_per_window(series, w, title=f"Events per {w:g}-s window, long horizon ({TL:g} s)"),
        f"Network events per window for the dynamic rule, the static threshold and periodic sampling. "
        f"Candidate G* ({GUESS}); {PARAMS_GUESS}.",
    )
    sparse = [r for r in sweep if r["completed"] and r["last_window_events"] < r["first_window_events"]]
    # every sweep point against the matched periodic sampler over the sweep horizon
    cheaper: list[dict[str, Any]] = []
    crossings: list[tuple[dict[str, Any], float]] = []
    per_sweep = None
    if matched is not None:
        sc = study.periodic[matched[0]]
        hs = study.sweep_horizon
        per_sweep = (int(np.sum(sc.result.event_times(["periodic"])[0] < hs - 1e-9)), sc.err_at(hs))
        cheaper = [
            r for r in sweep
            if r["completed"] and r["events_total"] / 6 < per_sweep[0]
            and r["final_disagreement_m"] <= per_sweep[1]
        ]  # fmt: skip
        # naive extrapolation: periodic adds 1/T updates per agent per second, a sparse point its
        # last-window rate; where would the totals cross?
        p_rate = 1.0 / matched[0]
        for r in sparse:
            et_rate = r["last_window_events"] / 6 / w
            if et_rate < p_rate and r["events_total"] / 6 > per_sweep[0]:
                crossings.append((r, hs + (r["events_total"] / 6 - per_sweep[0]) / (p_rate - et_rate)))
    dense = [r for r in sweep if not r["completed"] or r["last_window_events"] > r["first_window_events"]]
    refuted = matched is not None and matched[1] < int(dyn_updates.min()) and not cheaper
    explanation = (
        f"Over {TL:g} s the dynamic rule's events per {w:g}-s window are {cnt.tolist()}: after the "
        f"first seconds the event rate grows exponentially ({growth:.3f} /s over the second half). "
        f"Mechanism: at an event ||e_i||^2 = pi_i h_i / ||Bhat||, and e_i grows at the rate ||s_i'||, "
        f"so tau ~ sqrt(pi h / ||Bhat||) / ||s'|| ~ exp(-(r_h/2 - r_c) t) with the fitted h decay "
        f"r_h = {r_h:.3f} and consensus rate r_c = {r_c:.3f} /s: predicted {predicted:.3f} /s. "
        f"Whenever beta_i / 2 exceeds the consensus rate, h -> 0 makes the triggering asymptotically "
        f"continuous -- and shrinking intervals, which the paper reports for its Fig. 8, are the "
        f"signature of exactly this regime. Against time-triggered sampling at the same accuracy: "
        + (
            f"periodic sampling with T = {matched[0]:g} s ({matched[1]} updates per agent, inside the "
            f"drag region) ends with a consensus error no larger than the dynamic rule's "
            f"({dyn_err[-1]:.3g} m at {TL:g} s) and stays within {matched[2]:.2f}x of it at every "
            f"checkpoint ({', '.join(f'{t:g}' for t in checkpoints)} s), while the dynamic rule needs "
            f"{int(dyn_updates.min())}-{int(dyn_updates.max())} events per agent. "
            if matched is not None
            else "no tested period reached the dynamic rule's accuracy. "
        )
        + f"In the sweep, {len(sparse)} of {len(sweep)} (pi, beta, nu) points thin out "
        f"({', '.join(_point(r) for r in sparse) or 'none'}: small "
        f"beta, intervals growing -- the opposite of the paper's Fig. 8) and {len(dense)} densify; "
        f"over the sweep horizon the sparse ones converge as fast as the base point (fitted consensus "
        f"rates {', '.join(_g(r['consensus_rate']) for r in sparse) or '-'} vs "
        f"{_g(sweep[0]['consensus_rate'])} /s). "
        + (
            f"Over {study.sweep_horizon:g} s the periodic sampler needs {per_sweep[0]} updates per agent "
            f"(error {per_sweep[1]:.3g} m) and {len(cheaper)} sweep point(s) beat it with fewer events "
            f"and no larger error{(': ' + ', '.join(_point(r) for r in cheaper)) if cheaper else ''}. "
            + (
                "If a sparse point kept its last-window event rate and its accuracy, it would overtake "
                "the periodic sampler after "
                + ", ".join(f"{_point(r)}: {_g(tc)} s" for r, tc in crossings)
                + " -- so a small-beta tuning may save updates on long horizons, but it is not the "
                "regime the paper shows. "
                if crossings
                else ""
            )
            if per_sweep is not None
            else ""
        )
        + "The monitor of (16) also needs s_i(t), i.e. the neighbours' observer states, continuously: "
        "the scheme saves control updates, not sensing or communication. Everything here is on the "
        f"candidate G* ({GUESS}); {PARAMS_GUESS}; the mechanism is general."
    )
    ledger.record(
        "energy-efficiency",
        method="consensus_verify.sim.event_triggered.simulate (dynamic, static, PeriodicSampler); consensus_verify.sweep.run_sweep",
        reproduced={
            "dynamic: events per agent over the long horizon": dyn_updates.tolist(),
            "periodic at the same accuracy: period (s), updates per agent": list(matched[:2]) if matched else None,
        },
        verdict=Verdict.FLAW if refuted else Verdict.NOT_REPRODUCIBLE,
        explanation=explanation
        if refuted
        else explanation + " The claim could not be refuted with these runs; the paper gives no event counts.",
        evidence=Evidence(
            numbers={
                f"dynamic: events per {w:g}-s window": cnt.tolist(),
                f"static: events per {w:g}-s window": cnt_s.tolist(),
                "dynamic: smallest inter-event time per window (s)": _study.window_min_interval(ev, TL, w).tolist(),
                "dynamic: consensus error at the checkpoints (m)": dyn_err,
                **per_rows,
                "event-rate growth measured / predicted (1/s)": [growth, predicted],
            },
            figures=["fig-events", "fig-sweep", "fig-disagreement"],
        ),
    )


def _zeno_bounds(study: Any) -> tuple[Any, Any, float]:
    n = study.normal
    W = n.result.W
    assert W is not None
    W_sup = float(np.max(W))
    kw = dict(
        W_initial=W_sup, zeta=study.zeta, P=study.P, Gamma=study.observer_certificate.Gamma,
        A=study.A, B=study.B, C=study.C, K=study.K, L_ob=study.L_ob, adjacency=study.adjacency,
        U=study.U_design, H=study.H,
    )  # fmt: skip
    return zeno_bound(study.rule, form="paper", **kw), zeno_bound(study.rule, form="corrected", **kw), W_sup


def claim_zeno_bound(ledger: Ledger, ctx: Context, study: Any) -> None:
    n = study.normal
    paper, corr, W_sup = _zeno_bounds(study)
    times = n.result.event_times()
    r_p = paper.ratios(times)
    r_c = corr.ratios(times)
    min_p = float(min(r.min() for r in r_p if r.size))
    min_c = float(min(r.min() for r in r_c if r.size))
    W = n.result.W
    assert W is not None
    monotone = bool(np.all(np.diff(W) <= 1e-12 * W[0]))
    tg = np.linspace(0, n.horizon, 400)
    ends = [t[1:] for t in times]
    taus = [np.diff(t) for t in times]
    ledger.add_figure(
        "fig-zeno",
        figs.zeno(ends, taus, tg, {
            "(49), printed What_0 (agent 1)": paper(tg, agent=0),
            "(49), corrected What_0 (agent 1)": corr(tg, agent=0),
        }, title="Inter-event times against the Theorem 3 bound (49)"),
        f"Every inter-event time of the dynamic run against the bound (49) with the printed and the "
        f"corrected What_0 (agent 1's bound; the others are similar). Candidate G* ({GUESS}); {PARAMS_GUESS}.",
    )  # fmt: skip
    ok = min_p >= 1 and min_c >= 1
    ledger.record(
        "zeno-bound-49",
        method=zeno_bound,
        reproduced={"min tau / bound: printed What_0, corrected What_0": [min_p, min_c]},
        verdict=Verdict.REPRODUCED if ok else Verdict.FLAW,
        tolerance=Tolerance(0.0, "abs", "every tau / bound >= 1 (no slack)"),
        explanation=(
            f"Along the dynamic run every inter-event time exceeds both bounds: min ratio "
            f"{min_p:.3g} (printed What_0) and {min_c:.3g} (corrected What_0). The printed derivation "
            f"is not a proof: it multiplies the x~ term by W_0 (it should be sqrt(V_o/lambda_min(Gamma))), "
            f"treats the held s_j(t_k^j) as s_i(t) and bounds the nonlinear term with the false Lemma 2; "
            f"the corrected What_0 (2 d_i factors, X_0, sigma*) fixes this and is "
            f"{float(np.min(corr.What0 / paper.What0)):.2f}-{float(np.max(corr.What0 / paper.What0)):.2f}x "
            f"larger. Both need W(t) <= W(0), which Theorem 1 would give -- but (15) is infeasible "
            f"(consensus-gain-lmi45), so W(0) is replaced by the measured sup W = {W_sup:.4g} (W "
            f"{'decreased monotonically' if monotone else 'was not monotone'} on the grid, with P from K "
            f"and a guessed free block, Gamma from the (14) certificate). The ratios are large because "
            f"the bound is conservative, not because it is tight."
            if ok
            else f"Some inter-event time is below the bound: min ratio {min_p:.3g} (printed) / {min_c:.3g} (corrected)."
        ),
        evidence=Evidence(
            text="Criterion: every measured inter-event time is >= the bound (ratio >= 1, no slack; the event times are located to 1e-10 s, see the accuracy check under fig-2-4).",
            numbers={
                "W_0 (46), X_0": [corr.W0, corr.X0],
                "What_0 per agent, printed": paper.What0.tolist(),
                "What_0 per agent, corrected": corr.What0.tolist(),
                "min ratio per agent, printed": [float(r.min()) for r in r_p],
                "min ratio per agent, corrected": [float(r.min()) for r in r_c],
                "W(end) / W(0)": float(W[-1] / W[0]),
            },
            figures=["fig-zeno"],
        ),
    )


def claim_zeno_dwell(ledger: Ledger, ctx: Context, study: Any) -> None:
    n = study.normal
    paper, corr, _ = _zeno_bounds(study)
    TL, w = n.horizon, study.window
    ev = n.result.event_times()
    mins = _study.window_min_interval(ev, TL, w)
    centres = w * (np.arange(mins.size) + 0.5)
    m = (centres >= TL / 2) & np.isfinite(mins)
    decay = float(-np.polyfit(centres[m], np.log(mins[m]), 1)[0]) if m.sum() >= 2 else math.nan
    b_end = float(corr(TL).min())
    ledger.record(
        "zeno-positive-dwell-time",
        method=zeno_bound,
        reproduced={
            f"smallest inter-event time per {w:g}-s window (s)": mins.tolist(),
            "bound (49) decay rate (beta + nu pi)/2 (1/s)": float(corr.rate.min()),
        },
        verdict=Verdict.FLAW,
        explanation=(
            f"Theorem 3 excludes Zeno behaviour (no accumulation of events in finite time) but gives no "
            f"positive minimum inter-event time: its bound (49) is amplitude x exp(-(beta_i + nu pi_i) "
            f"t / 2), which tends to 0 (corrected form: {float(corr(0.0).min()):.3g} s at t = 0, "
            f"{b_end:.3g} s at {TL:g} s, rate {float(corr.rate.min()):.3g} /s). The measured smallest "
            f"inter-event time per {w:g}-s window also decays ({', '.join(f'{x:.3g}' for x in mins)} s; "
            f"fitted rate {decay:.3f} /s over the second half), so the Conclusions' 'minimum "
            f"inter-event time is larger than zero' holds on each finite horizon only, with a minimum "
            f"that shrinks exponentially with the horizon. Candidate G* ({GUESS}); {PARAMS_GUESS}; the "
            f"decay of the bound holds for every parameter choice (beta_i > 0)."
        ),
        evidence=Evidence(
            numbers={"corrected bound at 0 s / end (s)": [float(corr(0.0).min()), b_end]},
            figures=["fig-zeno", "fig-events"],
        ),
    )


# =============================================================================================
# Proof steps
# =============================================================================================


def claim_lemma_2(ledger: Ledger, ctx: Context, study: Any) -> None:
    ctx.progress("Lemma 2: counterexample and (35) along the simulation")
    w = lemma2_counterexample()
    n = study.normal
    idx = np.arange(0, n.t.size, 10)
    viol, ratios, outside = 0, [], 0
    for k in idx:
        if not study.drag.in_region(n.result.xhat[k]):
            outside += 1  # Lemma 2 says nothing outside the slope-bound region
            continue
        b = stacked_coupling_bound(study.drag, study.adjacency, n.result.xhat[k])
        viol += not b.printed_holds
        if b.printed_rhs > 0:
            ratios.append(b.lhs / b.printed_rhs)
        if not b.corrected_holds:
            raise AssertionError("the corrected (triangle-inequality) form of (35) failed")
    ledger.record(
        "lemma-2",
        method=lemma2_counterexample,
        reproduced={"witness lhs, rhs": [w.evaluation.lhs, w.evaluation.rhs]},
        verdict=Verdict.FLAW,
        explanation=(
            "Lemma 2 is false for any nonlinear phi and two neighbours: the right side vanishes when the "
            "neighbours balance around x_i (sum_j c_ij (x_j - x_i) = 0) while the left side does not. "
            f"Witness: {w.describe()}. What holds is the triangle-inequality form <= U sum_j c_ij "
            f"||x_j - x_i||. Step (35) of the proof uses the false form; along the simulated observer "
            f"states (candidate G*, {GUESS}) the printed (35) fails at {viol} of {idx.size - outside} sampled "
            f"times, while the corrected form holds at all"
            + (
                f" (max lhs/rhs {max(ratios):.2g}): on this trajectory the full-state differences in s_i "
                f"(positions included) dominate, so the false step happens to be harmless here -- the "
                f"proof, however, needs it for every state."
                if viol == 0 and ratios
                else "."
            )
        ),
        evidence=Evidence(
            numbers={
                "(35) as printed fails at sampled times": f"{viol} of {idx.size - outside}",
                "sampled times outside the region |v^| <= v_max (skipped)": outside,
                "max lhs / printed rhs of (35) along the run": float(max(ratios)) if ratios else math.nan,
            },
        ),
    )


def claim_step_40(ledger: Ledger, ctx: Context, study: Any) -> None:
    cert = study.observer_certificate
    # (14) is homogeneous in (Gamma, Q, eps): scale the certificate until lambda_max(Q) = 1/2.
    c = 0.5 / float(np.linalg.eigvalsh(cert.Q)[-1])
    G, Q, eps = c * cert.Gamma, c * cert.Q, c * cert.eps
    scaled = check_condition14(study.A, study.C, study.H, study.L_ob, G, Q, eps, study.U_design,
                               require_q_above_identity=False)  # fmt: skip
    q_check = check_q_above_identity(Q)
    holds_14 = bool(scaled.valid)
    q_minus_i = q_check.extreme_eigenvalue
    ledger.record(
        "proof-step-40-q-above-identity",
        method=check_condition14,
        reproduced={"lambda_min(Q - I) at a feasible point of (14)": q_minus_i},
        verdict=Verdict.FLAW,
        explanation=(
            "The Young step (32) adds + x~'x~ to V_s', which only -x~'Qx~ from (28) can absorb: (40) "
            "reads -sum x~_i'(Q - I)x~_i and is a decrease only if Q > I; Theorem 1 assumes just Q > 0. "
            f"Witness: the published L_ob with (Gamma, Q, eps) scaled so that lambda_max(Q) = 0.5 still "
            f"satisfies (14) at U = {study.U_design:.3g} (all other checks pass: {holds_14}), but then "
            f"Q - I has eigenvalue {q_minus_i:.3g} < 0 and (40) allows V to grow along x~. The flaw is "
            f"repairable: (14) is homogeneous in (Gamma, Q, eps), so any feasible point can be scaled "
            f"to Q > I (the certificate used elsewhere has lambda_min(Q) = "
            f"{float(np.linalg.eigvalsh(cert.Q)[0]):.3g}); the theorem should state Q > I."
        ),
        evidence=Evidence(
            numbers={
                **{f"{chk.name}: passed, extreme eigenvalue": [chk.passed, chk.extreme_eigenvalue]
                   for chk in [*scaled.checks, q_check]},
                "eps > 0": eps,
            }
        ),
    )


def claim_step_41(ledger: Ledger, ctx: Context, study: Any) -> None:
    n = study.normal
    res = n.result
    trig = res.event_cause == 1
    agents = res.event_agent[trig]
    h_ev = res.event_h[trig]
    g_ev = res.event_g[trig]
    pi = np.full(6, study.pi)
    rel_g = float(np.max(np.abs(g_ev) / (pi[agents] * h_ev))) if h_ev.size else math.nan
    # at an event ||Bhat|| ||e_i||^2 = pi_i h_i + g (g ~ 0): the dropped term (1 - nu) ||Bhat|| ||e||^2
    dropped = (1 - study.nu) * (pi[agents] * h_ev + g_ev)
    ratio = float(np.max(dropped / (study.beta * h_ev))) if h_ev.size else math.nan
    bad = [r for r in study.sweep if r["decay_condition"] < 0]
    ledger.record(
        "proof-step-41-dropped-term",
        method="consensus_verify.triggering.DynamicTrigger.decay_condition",
        reproduced={"max dropped term / beta_i h_i at events": ratio},
        verdict=Verdict.FLAW,
        explanation=(
            "From (40), (17) and h' = -beta h - nu ||Bhat|| ||e||^2: W' <= -theta sum zeta_i ||s_i||^2 "
            "- sum x~'(Q - I)x~ + sum (1 - nu) ||Bhat|| ||e_i||^2 - sum beta_i h_i. (41) drops the "
            "(1 - nu) ||Bhat|| ||e_i||^2 >= 0 term, legitimate only for nu >= 1 (excluded: 0 < nu < 1). "
            "With ||Bhat|| ||e_i||^2 <= pi_i h_i (16) the correct bound is - sum (beta_i - (1 - nu) "
            "pi_i) h_i, which needs the unstated beta_i > (1 - nu) pi_i. Measured along the dynamic run: "
            f"at every trigger event ||Bhat|| ||e_i||^2 = pi_i h_i (|g| / pi h <= {rel_g:.1g}), so the "
            f"dropped term reaches {ratio:.3f} x beta_i h_i = (1 - nu) pi / beta; with our guess it is "
            f"< 1, but the paper's conditions allow (1 - nu) pi > beta, e.g. the sweep point(s) "
            + (", ".join(f"(pi, beta, nu) = {_point(r)}" for r in bad) or "none")
            + " -- where (41) as printed is not implied (consensus still happens there: the condition "
            "is the proof's, not the behaviour's)."
        ),
        evidence=Evidence(numbers={"beta - (1 - nu) pi (our guess)": float(study.rule.decay_condition().min())}),
    )


def claim_step_42(ledger: Ledger, ctx: Context, study: Any) -> None:
    # the full source text, if this machine has it (env CONSENSUS_VERIFY_PAPERS, <root>/papers or
    # <root>/../shared/papers); otherwise the verbatim excerpt of published.toml
    excerpt = [str(x) for x in ctx.inputs["source_excerpts"]["sigma_lines"]]
    dirs = [os.environ.get("CONSENSUS_VERIFY_PAPERS", ""), ctx.root / "papers", ctx.root.parent / "shared" / "papers"]
    found = [Path(d) / ledger.spec.source for d in dirs if str(d) and (Path(d) / ledger.spec.source).is_file()]
    if found:
        lines = [ln for ln in found[0].read_text(encoding="utf-8").splitlines() if "σ" in ln]
        if lines != excerpt:
            raise ValueError("the sigma excerpt in published.toml does not match the source text")
        where_from = f"the full source text ({found[0].name}); the excerpt in published.toml matches it"
    else:
        lines = excerpt
        where_from = "the verbatim excerpt in published.toml (the full source text is not on this machine)"
    defined = [ln for ln in lines if re.search(r"σ\s*i\s*=", ln)]
    cert = study.observer_certificate
    q_term = float(np.linalg.eigvalsh(cert.Q - np.eye(6))[0] / np.linalg.eigvalsh(cert.Gamma)[-1])
    beta_term = float(study.rule.decay_condition().min())
    n = study.normal
    W = n.result.W
    assert W is not None
    w_rate = _study.decay_rate(n.t, W, 0.0, n.horizon)
    ledger.record(
        "proof-step-42-phi",
        method="source-text search + corrected phi (notes e.11)",
        reproduced={"lines of the source with sigma": len(lines), "of them defining sigma_i": len(defined)},
        verdict=Verdict.FLAW if lines and not defined else Verdict.NOT_CHECKED,
        explanation=(
            f"sigma_i appears in {len(lines)} line(s) of the source text (listed below) and is defined "
            f"in {len(defined)}: phi uses an undefined quantity (a remnant of ref. [18]'s rule, which is "
            f"not this paper's (16)). The corrected rate is phi = min{{lambda_min(Q - I)/lambda_max(Gamma), "
            f"theta zeta_m/(zeta_M lambda_max(P)), min_i(beta_i - (1 - nu) pi_i)}}: also ||Q - I|| must "
            f"be lambda_min(Q - I), and beta_m must be reduced by (1 - nu) pi_i (proof-step-41). For the "
            f"example: first term {q_term:.3g} (our (14) certificate, with Q just above I), third "
            f"{beta_term:.3g}; the second "
            f"needs theta from (15), which is infeasible (consensus-gain-lmi45), so phi cannot be "
            f"evaluated. The simulated W(t) decays at {w_rate:.3f} /s anyway (sufficient conditions)."
        ),
        evidence=Evidence(
            numbers={"searched": where_from},
            text="\n".join(lines),
        ),
    )


def claim_lmi45_printed(ledger: Ledger, ctx: Context, study: Any) -> None:
    # A scalar witness: n = m = q = 1, A = -1, B = 0, H = 1, zeta_M = zeta_m = 1/2, Lambda = 0,
    # U = 1, kappa = 0, S = 2, thetabar = 4 (constructed here; not a published number).
    A, B, H, S, tb = [[-1.0]], [[0.0]], [[1.0]], [[2.0]], 4.0
    d = ControllerLMIData(kappa=0.0, zeta_max=0.5, zeta_min=0.5, Lambda=0.0, U=1.0)
    printed = check_definite(lmi45_matrix(A, B, H, S, tb, d, form="printed"), "(45) printed")
    P = np.linalg.inv(np.asarray(S))
    m15 = condition15_matrix(A, B, H, P, d) + np.eye(1) / tb
    c15 = check_definite(m15, "(15) at P = S^-1, theta = 1/thetabar")
    # on the AUV data: the two Schur complements differ by (zeta_M^2 - zeta_M) HH' + U^2/zeta_m (I - S^2)
    data = theorem1_constants(study.L, study.mu, study.L_ob, study.C).lmi_data(study.U_design)
    rng = ctx.rng("lmi45-random-S")
    Mr = rng.standard_normal((6, 6))
    Sr = Mr @ Mr.T + 6 * np.eye(6)
    diff = lmi45_schur_complement(study.A, study.B, study.H, Sr, 1.0, data, form="printed") - \
        lmi45_schur_complement(study.A, study.B, study.H, Sr, 1.0, data, form="congruence")
    expect = (data.zeta_max**2 - data.zeta_max) * study.H @ study.H.T + data.U**2 / data.zeta_min * (np.eye(6) - Sr @ Sr)
    resid = float(np.max(np.abs(diff - expect)) / np.max(np.abs(expect)))
    ok = printed.passed and not c15.passed
    ledger.record(
        "lmi45-printed-vs-congruence",
        method="consensus_verify.synthesis.observer_consensus.lmi45_matrix (printed vs congruence)",
        reproduced={"printed (45): lambda_max": printed.extreme_eigenvalue, "(15): lambda_max": c15.extreme_eigenvalue},
        verdict=Verdict.FLAW if ok else Verdict.NOT_CHECKED,
        explanation=(
            "Congruence of (15) with S = P^-1 and Schur complements gives [[Phi, zeta_M H, U S, S], "
            "[*, -zeta_M I, 0, 0], [*, *, -zeta_m I, 0], [*, *, *, -thetabar I]] < 0; the printed (45) "
            "has -I for -zeta_M I and U I for U S, so its Schur complement differs from S (LHS(15) + "
            "theta I) S by (zeta_M^2 - zeta_M) HH' + U^2 zeta_m^-1 (I - S^2), which is indefinite in "
            f"general (checked on the AUV data with a random S: relative residual {resid:.1g}). Witness "
            f"S (scalar: A = -1, B = 0, H = 1, zeta_M = zeta_m = 1/2, Lambda = 0, U = 1, kappa = 0, "
            f"S = 2, thetabar = 4): the printed (45) holds (lambda_max {printed.extreme_eigenvalue:.3g}) "
            f"while (15) fails at P = S^-1 (lambda_max {c15.extreme_eigenvalue:.3g}). So a solution of "
            f"the printed LMI need not satisfy Theorem 1."
            if ok
            else "The witness did not separate the two forms."
        ),
        evidence=Evidence(numbers={"Schur-difference identity, relative residual (AUV data)": resid}),
    )


#: The claims of the paper, in the order they are computed.
CLAIMS: list[Callable[[Ledger, Context, Any], None]] = [
    claim_left_null_vector,
    claim_general_algebraic_connectivity,
    claim_mu_gain_bound,
    claim_observer_gain_hurwitz,
    claim_observer_gain_lmi44,
    claim_observer_gain_numbers,
    claim_consensus_gain_structure,
    claim_consensus_gain_lmi45,
    figures,
    claim_fig_2_4,
    claim_fig_5_7,
    claim_fig_8,
    claim_fig_9,
    claim_fig_10_12,
    claim_fig_13_15,
    claim_fig_16,
    claim_energy,
    claim_zeno_bound,
    claim_zeno_dwell,
    claim_lemma_2,
    claim_step_40,
    claim_step_41,
    claim_step_42,
    claim_lmi45_printed,
]


def reproduce(ledger: Ledger, ctx: Context) -> None:
    """Record every claim of ``published.toml`` (the runner then calls ``ledger.finalize()``)."""
    study = Study(ledger.spec, ctx)
    for claim in CLAIMS:
        claim(ledger, ctx, study)
    # The (pi, beta, nu) sweep is a claim's evidence above; sweeps.py adds the scale sweep over
    # random strongly connected graphs of 6 to 50 agents (also `consensus-verify sweep arsal2024`).
    _load("sweeps").add_sweeps(ledger, ctx, names=("random-graphs",))
    rows = ["scenario                                  horizon(s)  events  RK4 steps  simulate(s)  max|v|(m/s)"]
    for r in study.log:
        rows.append(
            f"{r['scenario']:<41} {r['horizon_s']:<11g} {r['events']:<7} {r['rk4_steps']:<10} "
            f"{r['simulate_s']:<12.2f} {r['max_abs_v']:.3f}"
        )
    ledger.notes.append(
        "Every simulation of this run (sim.event_triggered.simulate: RK4, dt = "
        f"{study.dt:g} s, events located to 1e-10 s; each scenario simulated once and reused):\n"
        + "\n".join(rows)
    )
