"""Reproduce the claims of Arsal, Rehan, Khalid, Hong (2024), "Adaptive Event-Triggered Consensus
Control of Nonlinear Multi-Agent Systems via Output Feedback Methodology".

Run with ``consensus-verify reproduce arsal2024``.  The published values and the inputs are in
``published.toml`` next to this file (``ctx.inputs``); this script only computes.

The graph of the paper's Fig. 1 is not in the source text.  Every graph-dependent claim is checked
on the CANDIDATE graph G* of ``[inputs.candidate_graph]`` (a guess, not the paper's graph), and
the graph claims also on every 0/1 graph with the published zeta; every explanation says so.  The
triggering parameters, initial conditions and horizons are not in the paper either: the values in
``[inputs.simulation]`` / ``[inputs.trigger]`` are documented guesses with plausible ranges in
``[ranges]``; every claim that rests on a guess is evaluated across them by the robustness sweep
(``sweeps.robust_point``, cached in ``ctx.cache_dir``) and carries a ``Robustness`` record.  No
verdict is set here: each claim is a ``ledger.compare`` (a printed number), a ``ledger.check``
(a predicate with its slack; a ``Witness`` for a flaw) with its inputs' reconstruction statuses, and
``fitted=`` where an input was chosen from the very value or behaviour the claim compares against.
The reconstruction behind the claims is in ``derivations.md`` next to this file.

To add a claim: add its ``[[claims]]`` entry (with ``covers``, ids of ``inventory.toml``) to
``published.toml``, write a function ``claim_<something>(ledger, ctx, study)`` below and append it
to ``CLAIMS``.  Expensive results (the graph enumeration, every simulation scenario, the sweep)
are computed once, on first use, by :class:`_study.Study` and reused by every claim and figure.

Helper modules of this folder (loaded by path under private names): ``_study.py`` (the example
as data, the scenarios), ``_readings.py`` (the simulator of the mixed and relative readings of
(16), the trajectory metrics), ``_steps.py`` (the proof steps on the example's data, the repaired
theorems), ``_figures.py`` (matplotlib) and ``sweeps.py``.
"""

from __future__ import annotations

import csv
import math
import re
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from consensus_verify.certificate import InfeasibleError, SynthesisError, check_definite
from consensus_verify.claims import Evidence, Ledger, Predicate, Robustness, Tolerance, Witness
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
steps = _load("_steps")
Study = _study.Study

# The paper prints its numbers with 4 decimals.
FOUR_DECIMALS = Tolerance(4, "rounding", "the paper prints 4 decimals")
GUESS = "a guess: Fig. 1 is not in the source"
PARAMS_GUESS = (
    "triggering parameters, initial conditions and horizons are documented guesses (not in the paper)"
)


#: The inputs every simulation claim rests on (name -> reconstruction status).
GRAPH_INPUT = {"graph G* (candidate for Fig. 1)": "guess"}
PLANT_INPUTS = {"plant (1) and drag k = 0.15": "verbatim", "drag sign": "reconstructed",
                "gains K, L_ob, mu": "verbatim"}
SIM_INPUTS = {**GRAPH_INPUT, **PLANT_INPUTS, "trigger parameters (pi, beta, nu, h0)": "guess",
              "initial conditions": "guess", "reading of rule (16)": "guess"}
SIM_RANGES = ("graph", "pi", "beta", "nu", "h0", "position_range", "velocity_range", "rule_reading", "sigma")


def _varied(ledger: Ledger, *names: str) -> dict[str, str]:
    """The plausible range of each guessed input, in words (published.toml [ranges])."""
    return {n: ledger.spec.ranges[n].describe() for n in names}


def _rows(study: Any) -> list[dict[str, Any]]:
    return list(study.robust.rows)


#: claim id -> {reading or rule: (holding, points)}: the per-reading robustness counts, collected by
#: :func:`_sweep_robustness` and reported by the claim ``rule-16-reading-dependence``.
PER_READING: dict[str, dict[str, tuple[int, int]]] = {}


def _sweep_robustness(ledger: Ledger, study: Any, holds: dict[str, Callable[[dict[str, Any]], bool | None]],
                      names: tuple[str, ...] = SIM_RANGES, extra: str = "", claim: str = "") -> tuple[Robustness, str]:
    """Robustness over the sweep's points x the readings in ``holds`` (reading -> predicate of a row).

    A row whose run was stopped (too many events) counts as not holding.  A predicate that returns
    ``None`` says the row cannot decide it (e.g. too few windows for a fit): that row is left out of
    the count and the text says how many were.  ``claim`` files the per-reading counts under
    :data:`PER_READING`.
    """
    rows = _rows(study)
    points = holding = 0
    parts = []
    for reading, f in holds.items():
        ok = n = 0
        for r in rows:
            try:
                v = f(r)
            except (KeyError, TypeError, ValueError):
                v = False
            if v is None:
                continue
            n += 1
            ok += bool(v)
        points += n
        holding += ok
        parts.append(f"{reading}: {ok} of {n}" + (f" ({len(rows) - n} undecidable)" if n < len(rows) else ""))
        if claim:
            PER_READING.setdefault(claim, {})[reading] = (ok, n)
    text = (f"robustness sweep ({len(rows)} points across [ranges], {study.robust_horizon:g} s): "
            + "; ".join(parts) + (f". {extra}" if extra else ""))
    return Robustness(_varied(ledger, *names), points, holding, reading=text), text


def _window_decay(mins: list[float], width: float) -> float:
    """Fitted exponential decay rate (1/s) of per-window minima over the second half of the windows."""
    y = np.asarray(mins, dtype=float)
    c = width * (np.arange(y.size) + 0.5)
    m = (c >= c[-1] / 2) & np.isfinite(y) & (y > 0)
    if m.sum() < 2:
        return math.nan
    return float(-np.polyfit(c[m], np.log(y[m]), 1)[0])


def _shortening_slack(first: float, last: float, margin: float) -> float:
    """Fig. 8 criterion: relative shortening of the mean interval beyond ``margin``: (first - last) / first - margin."""
    return float((first - last) / first - margin)


def _printed_48_margin(g: np.ndarray, sz_s2: np.ndarray, pi_h: np.ndarray) -> np.ndarray:
    """Margin of the printed (48), ||Bhat|| ||e||^2 >= sigma zeta ||s||^2 + pi h, relative to its threshold.

    ``g = ||Bhat|| ||e||^2 - pi h`` at the events (sigma-free trigger function), ``sz_s2 = sigma_i zeta_i
    ||s_i||^2``, ``pi_h = pi_i h_i``: returns ``(g - sz_s2) / (sz_s2 + pi_h)`` (>= 0 where (48) holds).
    """
    return np.asarray((g - sz_s2) / (sz_s2 + pi_h), dtype=float)


def _filter_recovery_slack(noise_ratios: list[float], recoveries: list[tuple[float, float]]) -> float:
    """A-A15 criterion: min(1 - worst rms noise ratio, 1 - worst end/peak of a dropout's excess error)."""
    worst_rec = max((e / pk if pk > 0 else 0.0) for pk, e in recoveries)
    return float(min(1.0 - max(noise_ratios), 1.0 - worst_rec))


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
    n_fit = len(study.family)
    ledger.compare(
        "left-null-vector",
        zeta,
        method=left_null_vector,
        tolerance=FOUR_DECIMALS,
        inputs={**GRAPH_INPUT, "zeta normalisation ||zeta||_2 = 1": "verbatim"},
        fitted="the candidate graphs (G* among them) were enumerated as the 0/1 solutions of zeta^T L = 0 "
        "with the published zeta, so every one of them has it",
        robustness=Robustness(_varied(ledger, "graph"), n_fit, n_fit, "every enumerated graph has the published zeta by construction"),
        headline=f"by construction: all {n_fit} candidate graphs have the published zeta (unit 2-norm)",
        explanation=(
            "Not a reproduction: Fig. 1 is not in the source, and the candidate graphs were found by solving "
            "zeta^T L = 0 for the published zeta, so agreement to 4 decimals cannot fail. What the check does "
            f"establish: {n_fit} strongly connected unweighted graphs realise this zeta, and the paper normalises "
            "||zeta||_2 = 1. To reproduce zeta the paper would have to give its graph (Fig. 1 / ref. [16])."
        ),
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


#: Derived columns: a factor-2 slip of Yu's definition (derivations.md, "Recovering Fig. 1").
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
    yu_hits = hits_by_def["yu2010"]
    explanation = (
        f"Fig. 1 is not in the source, so the graph is unknown. Every one of the {len(family)} "
        f"strongly connected 0/1 digraphs whose left null vector is the published zeta "
        f"(= {list(family.weights)}/12) was enumerated: under the paper's own definition "
        f"(Yu et al. 2010) their a(L) lies in [{yu_all.min():.4f}, {yu_all.max():.4f}] and "
        f"{yu_hits} round to {published:.4f} (nearest {nearest:.4f}). So the published pair (zeta, a(L)) "
        f"has no unweighted realisation under the cited definition: Fig. 1 has other weights, "
        f"a(L) was computed with another formula, or a number is misprinted. Of the "
        f"{len(columns)} definitions tried only Wu's (2005) a_1 hits, on {hits_by_def['wu2005_a1']} "
        f"graphs ({mirror_note}); the candidate G* is "
        f"{'one of them' if cand in wu_hit_idx else 'NOT one of them'} (a_1 = {a_wu:.6f}; its Yu "
        f"a(L) = {a_yu:.4f}). One hit among ~{len(columns)} formulas is a coincidence-sized event, so "
        f"G* remains a guess."
    )
    ledger.compare(
        "general-algebraic-connectivity",
        a_yu,
        method=connectivity_table,
        tolerance=FOUR_DECIMALS,
        inputs={**GRAPH_INPUT, "a(L) definition (Yu et al. 2010, Lemma 1)": "verbatim"},
        robustness=Robustness(_varied(ledger, "graph"), len(family), yu_hits,
                              "Yu's a(L) of the graph rounds to the published 0.7939"),
        headline=f"no graph that fits zeta has a(L) = {published:g} (Yu): range [{yu_all.min():.4f}, {yu_all.max():.4f}]",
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
    computed = {
        f"bound on G* (own a = {own.a:.4f})": own.mu_bound,
        f"bound on G* (published a = {pub.a:.4f})": pub.mu_bound,
        "mu / bound (own a)": mu / own.mu_bound,
    }
    ledger.check(
        "mu-gain-bound",
        predicate=Predicate("0 < mu < 2 a(L) / (zeta_M ||L||^2) on G* (own and published a(L)); slack = min bound - mu",
                            min(own.mu_bound, pub.mu_bound) - mu, strict=True),
        method=theorem1_constants,
        computed=computed,
        inputs={**GRAPH_INPUT, "mu = 0.0869": "verbatim", "||L|| read as the spectral norm": "reconstructed"},
        robustness=Robustness(_varied(ledger, "graph"), int(bounds.size), inside, "mu below the bound with the graph's own (Yu) a(L)"),
        headline=f"mu = {mu:g} is {100 * mu / own.mu_bound:.0f} % of the bound on G*; admitted by {inside} of {bounds.size} graphs",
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
    ledger.check(
        "observer-gain-hurwitz",
        predicate=Predicate("A - L_ob C is Hurwitz; slack = -max Re eig", -an.spectral_abscissa, strict=True),
        method="consensus_verify.synthesis.observer_consensus.analyze_observer_gain",
        computed={"max Re eig": an.spectral_abscissa},
        inputs={"L_ob (printed)": "verbatim", "A, C (printed)": "verbatim"},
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
    ledger.check(
        "observer-gain-lmi44",
        predicate=Predicate("(14) holds for the printed L_ob at the U the simulated velocities need; slack = U_sup - U_traj",
                            (U_sup - U_traj) if ok else min(-1e-12, U_sup - U_traj)),
        method="consensus_verify.synthesis.observer_consensus.analyze_observer_gain + bounded_real_certificate",
        computed={"U_sup": U_sup, "v_max(U_sup) (m/s)": v_sup, "U_traj": U_traj},
        inputs={"L_ob (printed)": "verbatim", "U (never stated)": "unrecoverable", "drag region v_max = 1.1 m/s": "guess"},
        fitted="U (and the region |v| <= v_max) is not in the paper: v_max = 1.1 m/s was chosen as the largest "
        "0.1-rounded region the printed L_ob tolerates, and the initial conditions to stay inside it",
        headline=f"(44) holds for the printed L_ob iff U < {U_sup:.4f} (|v| < {v_sup:.3f} m/s); U is not stated",
        certificate=cert.certificate,  # the solver-free (14) certificate at U_design, with rigorous margins
        explanation="Not a reproduction: every Hurwitz L_ob satisfies (14) for a small enough U, and U was chosen "
        "to fit. The finding is the bound: " + (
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
            + f" ({PARAMS_GUESS}). To check (44) the paper would have to state U (or v_max)."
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
    ledger.compare(
        "observer-gain-numbers",
        np.round(design.L_ob, 4) + 0.0,  # 4 decimals, as printed (+ 0.0: no "-0")
        method=synthesize_observer,
        tolerance=FOUR_DECIMALS,
        inputs={"U (never stated)": "unrecoverable", "objective / normalisation of the solve": "unrecoverable",
                "A, C, H (printed)": "verbatim"},
        headline=f"not regenerable: U and the solver objective are unstated (ours differs by up to {diff:.3f})",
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
    slack = min(1e-3 - fac.asymmetry, fac.lambda_min_P11, -absc)
    ledger.check(
        "consensus-gain-structure",
        predicate=Predicate("K/mu = B^T P with P symmetric to 1e-3 rel. (3-4 printed digits) and P~11 > 0, and "
                            "A - lambda B K Hurwitz for every nonzero Laplacian eigenvalue; slack = min of the margins", slack),
        method=factor_consensus_gain,
        computed={"asymmetry": fac.asymmetry, "lambda_min(P~11)": fac.lambda_min_P11, "abscissa": absc},
        inputs={**GRAPH_INPUT, "K, mu (printed)": "verbatim"},
        robustness=Robustness(_varied(ledger, "graph"), int(all_absc.size), int(np.sum(all_absc < 0)),
                              "the linear consensus abscissa of K is negative on the graph"),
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
    kappa_g, need_g = out["kappa (G*, own a)"], out["needed: kappa > zeta_M (Lambda + 1)"]
    ledger.check(
        "consensus-gain-lmi45",
        predicate=Predicate("(45) (printed and congruence form) is feasible for the example; slack = kappa - zeta_M (Lambda + 1)",
                            kappa_g - need_g if all_obstructed else 0.0),
        witness=Witness({"kappa (G*, mu = 0.0869)": kappa_g, "zeta_M": float(study.zeta.max()),
                         "Lambda": out["Lambda = ||L||^2 ||L_ob C||^2"], "S": "every S > 0 (analytic obstruction)"},
                        "kappa > zeta_M (Lambda + 1)", kappa_g, need_g) if all_obstructed else None,
        method=controller_lmi_obstruction,
        computed={"(45) feasible": not all_obstructed},
        inputs={**GRAPH_INPUT, "(45) layout": "structure", "L_ob, mu, k (printed)": "verbatim", "U": "guess"},
        robustness=Robustness(_varied(ledger, "graph"), len(study.family), len(study.family) - n_obs,
                              "(45), congruence form, not obstructed on the graph"),
        headline=f"(45) infeasible for every S: needs kappa > {need_g:.1f}, kappa <= {out['kappa* = a^2/(zeta_M ||L||^2) (best over mu)']:.3f} ({n_obs}/{len(study.family)} graphs)",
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
            + " So the printed K cannot come from a feasible (45). This is a statement about the example's "
            "numbers, not about Theorem 2 in general: every Young step of the proof is invariant under "
            "zeta -> c zeta, and with a rescaled zeta and a re-chosen mu the corrected (45) becomes feasible "
            "for small U (claim theorem-1-repaired)."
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
    curves[f"mixed reading of (16), sigma = {study.sigma:g}"] = (study.mixed.t, study.mixed.pos_err)
    curves["relative static rule"] = (study.relative.t, study.relative.pos_err)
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
    f = study.consensus_fraction
    rob, rob_text = _sweep_robustness(ledger, study, {
        "sigma-free (16)": lambda r: r["dyn_err_end"] < f * r["dyn_err0"] and r["dyn_rate"] > 0,
        "mixed (16)": lambda r: r["mix_err_end"] < f * r["mix_err0"] and r["mix_rate"] > 0,
    }, claim="fig-2-4-position-consensus")
    ledger.check(
        "fig-2-4-position-consensus",
        predicate=Predicate(f"max_ij ||p_i - p_j|| at the end below {100 * f:g} % of its initial value and still "
                            "decaying; slack = min(fraction - ratio, rate)", min(f - eL / e0, rate)),
        method="consensus_verify.sim.event_triggered.simulate",
        computed={f"max_ij ||p_i - p_j|| at {TL:g} s / initial": eL / e0, "decay rate (1/s)": rate},
        inputs=SIM_INPUTS,
        robustness=rob,
        explanation=(
            f"The consensus error goes from {e0:.3g} m to {_at(study, n)} (e(T)/e(T/2) = "
            f"{eL / n.err_at(TL / 2):.2f}); "
            + (f"the fitted exponential rate over the second half is {rate:.3f} /s. " if rate > 0 else
               f"the fitted exponential rate over the second half is {rate:.3f} /s, i.e. the least-squares trend of "
               "log max_ij ||p_i - p_j|| does not decrease there (the maximum oscillates between agent pairs). ")
            + f"Checked on the candidate G* ({GUESS}); {PARAMS_GUESS}."
            + ("" if ok else f" The criterion fails on this horizon: the end error is {100 * eL / e0:.2g} % of "
               f"the initial one (criterion {100 * study.consensus_fraction:g} %) -- a longer run decides.")
        ),
        evidence=Evidence(
            numbers={
                "time to reach the threshold (s)": settle,
                "Assumption 3 region kept (max |v|, |v^|)": [n.max_abs_v, n.max_abs_vhat],
                "numerical check: normal run re-simulated with dt/2": study.accuracy_check,
                "RK4 steps, right-hand sides": [n.result.stats["n_steps"], n.result.stats["n_rhs"]],
            },
            figures=["fig-2-4", "fig-disagreement"],
            text=_consensus_criterion(study, "p") + " " + rob_text,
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
    f = study.consensus_fraction
    rob, rob_text = _sweep_robustness(ledger, study, {
        "sigma-free (16)": lambda r: r["dyn_verr_ratio"] < f,
        "mixed (16)": lambda r: r["mix_verr_ratio"] < f,
    }, claim="fig-5-7-velocity-consensus")
    ledger.check(
        "fig-5-7-velocity-consensus",
        predicate=Predicate(f"max_ij ||v_i - v_j|| at the end below {100 * f:g} % of its initial value and still "
                            "decaying; slack = min(fraction - ratio, rate)", min(f - eL / e0, rate)),
        method="consensus_verify.sim.event_triggered.simulate",
        inputs=SIM_INPUTS,
        robustness=rob,
        computed={
            f"max_ij ||v_i - v_j|| at {TL:g} s / initial": eL / e0,
            f"common speed |v_bar| at {T:g} s (m/s)": speed_T,
        },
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
            text=_consensus_criterion(study, "v") + " " + rob_text,
            numbers={"initial velocity spread (m/s)": e0},
            figures=["fig-5-7"],
        ),
    )


def claim_fig_8(ledger: Ledger, ctx: Context, study: Any) -> None:
    n = study.normal
    T, TL, w = study.horizon, n.horizon, study.window
    ev = _events(n)
    evT = tuple(e[e < T] for e in ev)
    allT = tuple(e[e < T] for e in n.result.event_times())
    cnt_T = _study.window_counts(evT, T, w).sum(axis=1)
    cnt_L = _study.window_counts(ev, TL, w).sum(axis=1)
    mean_T = np.nanmean(_study.window_mean_interval(allT, T, w), axis=1)
    mean_L = np.nanmean(_study.window_mean_interval(n.result.event_times(), TL, w), axis=1)
    # significance margin: a shortening counts only beyond 10 % of the first window's mean interval
    # (window means of a few dozen intervals with CV ~ 0.6 move by a few % between windows by chance)
    margin = 0.10
    rel_short = _shortening_slack(mean_T[0], mean_T[-1], 0.0)
    slack = _shortening_slack(mean_T[0], mean_T[-1], margin)
    rob, rob_text = _sweep_robustness(ledger, study, {
        "sigma-free (16)": lambda r: r["dyn_mean_tau_last"] < (1 - margin) * r["dyn_mean_tau_first"],
        "mixed (16)": lambda r: r["mix_mean_tau_last"] < (1 - margin) * r["mix_mean_tau_first"],
    }, claim="fig-8-intervals-shrink")
    shrinks = slack > 0
    ledger.check(
        "fig-8-intervals-shrink",
        predicate=Predicate(
            f"the agent-averaged mean inter-event time is shorter in the last {w:g}-s window of the figure horizon "
            f"than in the first by more than {margin:.0%}; slack = (first - last) / first - {margin:g}", slack),
        method="consensus_verify.sim.event_triggered.EventTriggeredResult.event_times",
        computed={f"agent-averaged mean inter-event time per {w:g}-s window, 0-{T:g} s (s)": mean_T.tolist()},
        inputs=SIM_INPUTS,
        robustness=rob,
        headline=(f"mean interval per window {mean_T[0]:.4f} -> {mean_T[-1]:.4f} s over 0-{T:g} s ("
                  + (f"{rel_short:.1%} shorter" if rel_short > 0 else f"{-rel_short:.1%} longer")
                  + f"; the criterion needs > {margin:.0%} shorter); holds at {rob.holding}/{rob.points} sweep points x readings"),
        explanation=(
            f"(The aperiodic, piecewise-constant part of Fig. 8 is claim fig-8-aperiodic.) The agent-averaged mean "
            f"inter-event time per {w:g}-s window is "
            f"{', '.join(f'{x:.4f}' for x in mean_T)} s up to {T:g} s"
            + (f" ({', '.join(f'{x:.4f}' for x in mean_L)} s over the long run)" if TL > T else "")
            + (f": the intervals shorten by {rel_short:.1%} on the figure horizon" if shrinks else
               f": on the figure horizon the intervals do not shorten by more than {margin:.0%} (relative change "
               f"{-rel_short:+.1%}; "
               "the network count of events per window, "
               f"{cnt_T.tolist()}, rises only because the agents differ; the earlier criterion read that count)")
            + (f". Clear shortening appears later ({', '.join(f'{x:.3g}' for x in cnt_L)} network events per window "
               f"over {TL:g} s): the onset of the densification examined under energy-efficiency -- the threshold "
               f"pi_i h_i decays faster than the consensus error"
               if TL > T and mean_L[-1] < (1 - margin) * mean_L[0] else
               f". Network events per window over the whole run ({TL:g} s): {', '.join(f'{x:.3g}' for x in cnt_L)}")
            + ". Whether the figure horizon shows shorter intervals "
            f"depends on the guessed (pi, beta, nu, h0), the initial conditions and the reading of (16): "
            f"{rob_text} Candidate G* ({GUESS}); {PARAMS_GUESS}."
        ),
        evidence=Evidence(
            text=f"Criterion: agent-averaged mean inter-event time in the last {w:g}-s window of the figure horizon more than {margin:.0%} below the first window's (the paper: 'the triggering time is initially large ... it reduces with time').",
            numbers={
                f"network events per {w:g}-s window (figure horizon)": cnt_T.tolist(),
                "events per agent (figure horizon)": [int(e.size) for e in evT],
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
    m = study.mixed
    m_low = bool(np.all(m.result.h >= study.rule.h_lower_bound(m.t, 6) * (1 - slack)))
    lo_margin = float(np.min(h / (lower * (1 - slack)) - 1.0))
    ledger.check(
        "fig-9-h-decay",
        predicate=Predicate("h_i between h(0) exp(-(beta + nu pi) t) (18) and h(0) exp(-beta t), rates in "
                            "[beta, beta + nu pi]; slack = min relative margin above (18)", lo_margin if ok else min(lo_margin, -1e-12)),
        method="consensus_verify.sim.event_triggered.simulate (h_i by variation of constants)",
        computed={"fitted decay rates of h_i (1/s)": rates},
        inputs=SIM_INPUTS,
        fitted="the reading of h' in (16) was chosen because it yields the paper's (17)-(18); the bounds then hold "
        "for every trajectory",
        robustness=Robustness(_varied(ledger, "rule_reading"), 2, int(ok) + int(m_low),
                              "(18) holds along the base run under each reading of (16)"),
        headline=f"h_i decays at {min(rates):.3f}-{max(rates):.3f} /s, inside [beta, beta + nu pi] -- by construction of the reading",
        explanation="Not a reproduction: the reading of (16) was chosen so that (17)-(18) hold, which makes the "
        "decay an identity of every trajectory (also under the mixed reading: "
        f"{'holds' if m_low else 'fails'} along its run). The paper would have to print (16) legibly for this to "
        "be a check. " + (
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
    t_last = max(fl.t_end for fl in study.failures)
    if T < t_last + 2.0 or study.robust_horizon < t_last + 2.0:
        ledger.not_checked(
            "fig-10-12-link-failure",
            reason=(f"the figure horizon ({T:g} s) or the sweep horizon ({study.robust_horizon:g} s) ends less than 2 s "
                    f"after the last link failure ({t_last:g} s): the recovery after the failures cannot be measured "
                    "(--quick); the full run decides"),
            headline=f"not decidable on {min(T, study.robust_horizon):g} s (last failure ends at {t_last:g} s)",
        )
        return
    mask = n.t <= T + 1e-9
    t_n = {e: _study.settling_time(n.t[mask], n.pos_err[mask], e) for e in study.settle_thresholds}
    t_f = {e: _study.settling_time(f.t, f.pos_err, e) for e in study.settle_thresholds}
    both = [e for e in study.settle_thresholds if math.isfinite(t_n[e]) and math.isfinite(t_f[e])]
    eps = min(both) if both else math.nan
    eT_n, eT_f = n.err_at(T), f.err_at(T)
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
    ev_n = int(sum((e < T).sum() for e in _events(n)))
    ev_f = int(sum(e.size for e in _events(f)))
    rob, rob_text = _sweep_robustness(ledger, study, {
        "sigma-free (16)": lambda r: r["fail_rate"] > 0 and r["fail_err_end"] > r["dyn_err_end"],
    }, names=tuple(x for x in SIM_RANGES if x not in ("rule_reading", "sigma")), claim="fig-10-12-link-failure")
    ledger.check(
        "fig-10-12-link-failure",
        predicate=Predicate("after the last failure the error decays again (rate > 0) and consensus comes later "
                            "(larger error at the figure horizon, later threshold crossing); slack = min(rate, "
                            "error(failure) - error(normal), crossing time(failure) - crossing time(normal)) over the "
                            "parts that can be computed (no common threshold: the crossing part is left out)",
                            min(r_f, eT_f - eT_n, *([t_f[eps] - t_n[eps]] if both else []))),
        method="consensus_verify.sim.event_triggered.simulate (LinkFailure)",
        inputs={**SIM_INPUTS, "link failures (Sec. 4.2)": "verbatim"},
        robustness=rob,
        computed={
            f"time to {eps:g} m: normal / failure (s)": [t_n.get(eps, math.nan), t_f.get(eps, math.nan)],
            f"error at {T:g} s: normal / failure (m)": [eT_n, eT_f],
            f"decay rate after {t_last + 1:g} s: normal / failure (1/s)": [r_n, r_f],
        },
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
            + f"The failures cost events: {ev_f} vs {ev_n}. Candidate G* ({GUESS}); {PARAMS_GUESS}. {rob_text}"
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
    rel = study.relative
    eR = rel.err_at(rel.horizon)
    qR = eR / rel.err_at(rel.horizon / 2)
    eN_T = n.err_at(rel.horizon)
    rel_ok = qR >= 0.5 and eR > 10 * eN_T
    rob, rob_text = _sweep_robustness(ledger, study, {
        "constant threshold": lambda r: r["cst_err_end"] >= 0.5 * r["cst_err_half"] and r["cst_err_end"] > 10 * r["dyn_err_end"],
        "relative threshold": lambda r: r["rel_err_end"] >= 0.5 * r["rel_err_half"] and r["rel_err_end"] > 10 * r["dyn_err_end"],
    }, names=(*SIM_RANGES, "static_rule", "static_threshold"), claim="fig-13-15-static-residual-error")
    ledger.check(
        "fig-13-15-static-residual-error",
        predicate=Predicate("the static error stalls (e(T)/e(T/2) >= 0.5) and ends above 10x the adaptive rule's; "
                            "slack = min(q_static - 0.5, e_static / (10 e_adaptive) - 1)", min(q_s - 0.5, eL_s / (10 * eL_n) - 1)),
        method="consensus_verify.sim.event_triggered.simulate (StaticTrigger); _readings.simulate_rule (RelativeStaticTrigger)",
        inputs={**SIM_INPUTS, "static rule of refs. [11, 26, 31]": "guess", "static threshold": "guess"},
        robustness=rob,
        headline=(f"static error {eL_s:.3g} m vs adaptive {eL_n:.3g} m at {TL:g} s (e(T)/e(T/2) {q_s:.2f} vs {q_n:.2f}): "
                  f"{'a residual error' if ok else 'no residual error on this horizon'}; relative static rule {eR:.3g} m "
                  f"(ratio {qR:.2f}); holds at {rob.holding}/{rob.points} sweep points x rules"),
        computed={
            f"consensus error at {TL:g} s: static / dynamic (m)": [eL_s, eL_n],
            f"e({TL:g} s) / e({TL / 2:g} s): static / dynamic": [q_s, q_n],
        },
        explanation=(
            "The paper gives neither its static rule nor a threshold (both guesses, varied in the sweep). The constant "
            "threshold ||Bhat|| ||e_i||^2 >= pi h(0) leaves an error band ||e_i|| ~ sqrt(pi h(0) / ||Bhat||) "
            "only asymptotically, so the criterion decides on the simulated horizon (no 'fitted': the rule was not "
            f"chosen from Figs. 13-15); on this run the static error {'has stalled' if ok else 'has not stalled yet'} "
            f"(e({TL:g})/e({TL / 2:g}) = {q_s:.2f}). Under the relative static rule (the "
            f"mixed rule with h excluded, sigma = {study.sigma:g}) the error at {rel.horizon:g} s is {eR:.3g} m "
            f"(e(T)/e(T/2) = {qR:.2f}; adaptive rule {eN_T:.3g} m): "
            + ("it too stalls. " if rel_ok else "no stall -- a relative static rule converges, so 'static triggering "
               "cannot provide complete consensus' holds only for the constant-threshold reading. ")
            + rob_text + " "
            +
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
    if finite.size < 2:
        ledger.not_checked("fig-16-static-intervals-grow",
                           reason=f"fewer than two {study.window:g}-s windows with intervals on {s.horizon:g} s: no trend")
        return
    rel = study.relative
    rel_tau = np.nanmean(_study.window_mean_interval(rel.result.event_times(), rel.horizon, study.window), axis=1)
    rob, rob_text = _sweep_robustness(ledger, study, {
        "constant threshold": lambda r: r["cst_mean_tau_last"] > r["cst_mean_tau_first"],
        "relative threshold": lambda r: r["rel_mean_tau_last"] > r["rel_mean_tau_first"],
    }, names=(*SIM_RANGES, "static_rule", "static_threshold"), claim="fig-16-static-intervals-grow")
    ledger.check(
        "fig-16-static-intervals-grow",
        predicate=Predicate("agent-averaged mean inter-event time: last window longer than the first; slack = last - first (s)",
                            float(finite[-1] - finite[0])),
        method="consensus_verify.sim.event_triggered.EventTriggeredResult.event_times",
        computed={"mean inter-event time per window, agent-average (s)": mean_tau.tolist()},
        inputs={**SIM_INPUTS, "static rule of refs. [11, 26, 31]": "guess", "static threshold": "guess"},
        robustness=rob,
        headline=(f"constant static threshold: mean interval {finite[0]:.3g} -> {finite[-1]:.3g} s; relative static rule "
                  f"{rel_tau[0]:.3g} -> {rel_tau[-1]:.3g} s; grows at {rob.holding}/{rob.points} sweep points x rules"),
        explanation="The static rule and its threshold are guesses (varied in the sweep). A constant absolute threshold "
        "makes the intervals grow once the error has settled near its band, which the simulated horizons do not "
        "always reach, so the outcome is measured, not built in. Under the relative static rule the mean interval per window is "
        f"{', '.join(f'{x:.3g}' for x in rel_tau)} s. {rob_text} " + (
            f"Under the static threshold the intervals {'grow' if finite[-1] > finite[0] else 'do not grow'}: mean inter-event time per "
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
    # consensus rate from the two end points of the second half (the least-squares fit of log max_ij ||p_i - p_j||
    # is distorted by the oscillating maximum, and can come out negative while the error decreases)
    r_c = -math.log(n.err_at(TL) / n.err_at(TL / 2)) / (TL / 2)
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
    for name, sc in ((f"mixed reading (16), sigma = {study.sigma:g}", study.mixed), ("relative static rule", study.relative)):
        series[name] = _study.window_counts(_events(sc), sc.horizon, w).sum(axis=1)
    for T_p, sc in sorted(study.periodic.items()):
        series[f"periodic T = {T_p:g} s"] = _study.window_counts(_events(sc, ("periodic",)), TL, w).sum(axis=1)
    ledger.add_figure(
        "fig-events",
        figs.events_per_window(series, w, title=f"Events per {w:g}-s window, long horizon ({TL:g} s)"),
        f"Network events per window for the dynamic rule (sigma-free reading of (16)), the constant static "
        f"threshold and periodic sampling over {TL:g} s, and the mixed reading of (16) and the relative static "
        f"rule over the figure horizon ({study.horizon:g} s). Candidate G* ({GUESS}); {PARAMS_GUESS}.",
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
        f"r_h = {r_h:.3f} and consensus rate r_c = -ln(e(T)/e(T/2)) / (T/2) = {r_c:.3f} /s: predicted {predicted:.3f} /s. "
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
    mix = study.mixed
    mix_ev = mix.result.events_per_agent(("trigger",))
    free_T = np.array([int((e < mix.horizon).sum()) for e in study.normal.result.event_times(["trigger"])])
    rob, rob_text = _sweep_robustness(ledger, study, {
        "sigma-free (16)": lambda r: r["dyn_events_per_agent"] < r["per_events_per_agent"] and r["dyn_err_end"] <= r["per_err_end"],
        "mixed (16)": lambda r: r["mix_events_per_agent"] < r["per_events_per_agent"] and r["mix_err_end"] <= r["per_err_end"],
    }, extra=f"'holds' = fewer updates per agent than periodic sampling with T = {study.robust_period:g} s and no larger final error", claim="energy-efficiency")
    slack = float(matched[1] - dyn_updates.max()) if matched is not None else -1.0
    ledger.check(
        "energy-efficiency",
        predicate=Predicate("the adaptive rule needs fewer control updates per agent than periodic sampling at the "
                            "same accuracy over the long horizon; slack = periodic updates - max event-triggered updates",
                            slack, strict=True),
        method="consensus_verify.sim.event_triggered.simulate (dynamic, static, PeriodicSampler); consensus_verify.sweep.run_sweep",
        inputs=SIM_INPUTS,
        robustness=rob,
        headline=(f"{TL:g} s: periodic T = {matched[0]:g} s needs {matched[1]} updates/agent, the sigma-free rule {int(dyn_updates.min())}-{int(dyn_updates.max())}; "
                  f"{mix.horizon:g} s: mixed reading {int(mix_ev.min())}-{int(mix_ev.max())} vs sigma-free {int(free_T.min())}-{int(free_T.max())}" if matched is not None
                  else "no periodic sampler matched the accuracy"),
        computed={
            "dynamic: events per agent over the long horizon": dyn_updates.tolist(),
            "periodic at the same accuracy: period (s), updates per agent": list(matched[:2]) if matched else None,
        },
        explanation=explanation
        + f" Under the mixed reading of (16) (sigma = {study.sigma:g}) the same initial conditions need "
        f"{int(mix_ev.min())}-{int(mix_ev.max())} events per agent over {mix.horizon:g} s (sigma-free reading: "
        f"{int(free_T.min())}-{int(free_T.max())} over the same {mix.horizon:g} s): the reading changes the event "
        f"counts by an order of magnitude. {rob_text}"
        + ("" if refuted else " The paper gives no event counts."),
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
    mix = study.mixed
    Wm = mix.result.W
    kw_m = dict(
        W_initial=float(np.max(Wm)), zeta=study.zeta, P=study.P, Gamma=study.observer_certificate.Gamma,
        A=study.A, B=study.B, C=study.C, K=study.K, L_ob=study.L_ob, adjacency=study.adjacency,
        U=study.U_design, H=study.H,
    )  # fmt: skip
    min_mix = zeno_bound(study.rule, form="corrected", **kw_m).min_ratio(mix.result.event_times())
    # the tightest valid slope bound: U = 3 k max(|v|, |v^|)^2 along each run (a smaller U gives a larger bound)
    kw_n = dict(kw_m, W_initial=W_sup)
    U_n = cubic_drag_U(study.k_drag, max(n.max_abs_v, n.max_abs_vhat))
    U_m = cubic_drag_U(study.k_drag, max(mix.max_abs_v, mix.max_abs_vhat))
    tight_n = zeno_bound(study.rule, form="corrected", **dict(kw_n, U=U_n)).min_ratio(times)
    tight_m = zeno_bound(study.rule, form="corrected", **dict(kw_m, U=U_m)).min_ratio(mix.result.event_times())
    ratios4 = [min_c, min_mix, tight_n, tight_m]
    ledger.check(
        "zeno-bound-49",
        predicate=Predicate("every inter-event time >= the printed (49) (printed What_0) and >= the corrected (49) "
                            "(ratio >= 1), with W(0) replaced by the measured sup W; slack = min ratio - 1",
                            min(min_p, min_c) - 1.0),
        method=zeno_bound,
        computed={"min tau / bound: printed What_0, corrected What_0": [min_p, min_c], "mixed reading, corrected": min_mix,
                  "corrected with the tightest valid U (sigma-free, mixed)": [tight_n, tight_m]},
        inputs={**SIM_INPUTS, "W(0) replaced by the measured sup W (15 infeasible)": "reconstructed",
                "factor '(||L|| N)' of (47)": "reconstructed", "slope bound U": "guess"},
        robustness=Robustness(_varied(ledger, "rule_reading", "v_region"), 4, sum(int(r >= 1) for r in ratios4),
                              "the corrected (49) bounds every inter-event time of the base run, under each reading, "
                              "with U of the region |v| <= 1.1 m/s and with the tightest U the run needs"),
        headline=(f"(49) holds along the runs (min ratio: printed {min_p:.3g}, corrected {min_c:.3g} sigma-free, {min_mix:.3g} "
                  "mixed; W(0) = measured sup W); its derivation (47) is flawed (step-47-what0)"),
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
            f"the bound is conservative, not because it is tight. The step (47) that the printed bound rests on "
            f"is not valid in general (claim step-47-what0); under the mixed reading the threshold at an event is "
            f"larger, so (49) still applies (min ratio {min_mix:.3g})."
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
    """Sec. 5: 'the minimum inter-event time is larger than zero' -- the trend of the per-window minimum.

    The predicate is the fitted exponential decay rate of the smallest inter-event time per window
    over the second half of the long run (slack = -rate).  The fit needs at least two windows in
    the second half; when the run is too short (``--quick``) the claim is recorded not-checked
    with that reason, and a sweep row too short for the fit is left out of the robustness count.
    """
    n = study.normal
    _, corr, _ = _zeno_bounds(study)
    TL, w = n.horizon, study.window
    ev = n.result.event_times()
    mins = _study.window_min_interval(ev, TL, w)
    decay = _window_decay(mins.tolist(), w)
    b_end = float(corr(TL).min())
    fin = mins[np.isfinite(mins)]
    verb = ("falls" if fin[-1] < fin[0] else "rises" if fin[-1] > fin[0] else "stays") if fin.size >= 2 else "has one window"
    trend = f"the smallest interval per {w:g}-s window {verb} {fin[0]:.3g} -> {fin[-1]:.3g} s" if fin.size else "no intervals"
    bound_text = (f"Theorem 3 gives no positive minimum inter-event time: its bound (49) is amplitude x "
                  f"exp(-(beta_i + nu pi_i) t / 2), which tends to 0 (corrected form: {float(corr(0.0).min()):.3g} s at "
                  f"t = 0, {b_end:.3g} s at {TL:g} s, rate {float(corr.rate.min()):.3g} /s).")
    numbers = {"corrected bound at 0 s / end (s)": [float(corr(0.0).min()), b_end],
               f"smallest inter-event time per {w:g}-s window (s)": mins.tolist()}
    rows = _rows(study)
    decidable = any(math.isfinite(_window_decay(list(r.get("dyn_min_tau_windows") or [math.nan]), w)) for r in rows)
    if not (math.isfinite(decay) and decidable):
        full = float(ctx.inputs["simulation"]["long_horizon"])
        ledger.not_checked(
            "zeno-positive-dwell-time",
            reason=(f"the base run ({TL:g} s) or the sweep runs ({study.robust_horizon:g} s) have fewer than two "
                    f"{w:g}-s windows in their second half, so the trend of the smallest inter-event time cannot be "
                    f"fitted (the full run uses {full:g} s); measured: {trend}. {bound_text}"),
            headline=f"not decidable on {TL:g} s: {trend}",
            evidence=Evidence(numbers=numbers, figures=["fig-zeno", "fig-events"]),
        )
        return

    def trend_holds(key: str) -> Callable[[dict[str, Any]], bool | None]:
        def f(r: dict[str, Any]) -> bool | None:
            if r.get(f"{key}_stopped"):
                return False  # stopped: denser than robust_max_events allows
            d = _window_decay(r[f"{key}_min_tau_windows"], w)
            return None if not math.isfinite(d) else d <= 0
        return f

    rob, rob_text = _sweep_robustness(ledger, study, {"sigma-free (16)": trend_holds("dyn"),
                                                      "mixed (16)": trend_holds("mix")},
                                      claim="zeno-positive-dwell-time",
                                      extra="'holds' = the smallest inter-event time per window does not decay "
                                            "over the second half of the horizon")
    ledger.check(
        "zeno-positive-dwell-time",
        predicate=Predicate("a uniform positive lower bound on the inter-event times: the smallest inter-event time "
                            "per window does not decay over the second half of the long run; slack = -fitted decay rate (1/s)",
                            -decay),
        method=zeno_bound,
        computed={
            f"smallest inter-event time per {w:g}-s window (s)": mins.tolist(),
            "fitted decay rate of the per-window minimum, second half (1/s)": decay,
            "bound (49) decay rate (beta + nu pi)/2 (1/s)": float(corr.rate.min()),
        },
        inputs=SIM_INPUTS,
        robustness=rob,
        headline=f"{trend} (fitted rate {decay:.3g} /s over the second half); the bound (49) decays at {float(corr.rate.min()):.2f} /s",
        explanation=(
            f"{bound_text} The measured smallest inter-event time per {w:g}-s window: "
            f"{', '.join(f'{x:.3g}' for x in mins)} s; fitted decay rate {decay:.3f} /s over the second half "
            + ("(it decays: 'minimum inter-event time larger than zero' holds on each finite horizon only, with a "
               "minimum that shrinks with the horizon). " if decay > 0 else
               "(no decay on this run: the minimum does not shrink with the horizon here). ")
            + f"Candidate G* ({GUESS}); {PARAMS_GUESS}. {rob_text}"
        ),
        evidence=Evidence(numbers=numbers, figures=["fig-zeno", "fig-events"]),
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
    ledger.check(
        "lemma-2",
        predicate=Predicate("Lemma 2 with the norm outside the sums (the reading step (35) uses) holds at the "
                            "witness; slack = rhs - lhs", w.evaluation.rhs - w.evaluation.lhs),
        method=lemma2_counterexample,
        computed={"witness lhs, rhs (norm outside)": [w.evaluation.lhs, w.evaluation.rhs]},
        inputs={"norm bars of Lemma 2 (lost in the source text)": "guess", "Assumption 3": "verbatim"},
        robustness=Robustness(_varied(ledger, "lemma2_reading"), 2, 1,
                              "norm outside: false (witness); norm of each summand (triangle form): true for every c_ij >= 0"),
        headline=f"false with the norm outside the sums (lhs {w.evaluation.lhs:.3g} > rhs {w.evaluation.rhs:.3g}); true in the triangle form",
        explanation=(
            "The source text lost every norm bar of Lemma 2. With the norm outside both sums the lemma is false "
            "for any nonlinear phi and two neighbours: the right side vanishes when the neighbours balance "
            f"around x_i while the left side does not (witness: {w.describe()}). With the norm of each summand "
            "on the right (<= U sum_j c_ij ||x_j - x_i||) it is the triangle inequality and true. So the lemma as "
            "printed is consistent with one reading; the false reading is the one the proof uses in (35) "
            "(claim proof-step-35)."
        ),
        evidence=Evidence(numbers={"corrected (triangle) form of (35) along the run": "holds at every sampled time"}),
    )


def claim_step_35(ledger: Ledger, ctx: Context, study: Any) -> None:
    """Step (35): Lemma 2 (norm outside) applied with c_ij = a_ij; a strongly connected witness."""
    n = study.normal
    idx = np.arange(0, n.t.size, 10)
    viol, ratios, outside = 0, [], 0
    for k in idx:
        if not study.drag.in_region(n.result.xhat[k]):
            outside += 1
            continue
        b = stacked_coupling_bound(study.drag, study.adjacency, n.result.xhat[k])
        viol += not b.printed_holds
        if b.printed_rhs > 0:
            ratios.append(b.lhs / b.printed_rhs)
    # witness: 3 agents, strongly connected (a12 = 2, a13 = 1, a21 = a31 = 0.01), the paper's drag in its region
    eps = 0.01
    adj_w = np.array([[0.0, 2.0, 1.0], [eps, 0.0, 0.0], [eps, 0.0, 0.0]])
    Xw = np.zeros((3, 6))
    Xw[:, 3] = [0.0, 0.5, -1.0]
    bw = stacked_coupling_bound(study.drag, adj_w, Xw)
    ledger.check(
        "proof-step-35",
        predicate=Predicate("psi^T (L^T L (x) I) psi <= U^2 sum ||s_i||^2 for every state in the slope-bound region; "
                            "slack = rhs - lhs at the witness", bw.printed_rhs - bw.lhs),
        witness=Witness({"adjacency (strongly connected)": adj_w.tolist(), "velocities v_x (m/s)": [0.0, 0.5, -1.0],
                         "k": study.k_drag, "v_max (m/s)": study.v_max, "U": study.U_design},
                        "psi^T (L^T L (x) I) psi <= U^2 sum ||s_i||^2", bw.lhs, bw.printed_rhs),
        method=stacked_coupling_bound,
        computed={"witness lhs, rhs": [bw.lhs, bw.printed_rhs], "max lhs/rhs along the run (G*)": float(max(ratios)) if ratios else math.nan},
        inputs={"Lemma 2 (norm outside, as (35) uses it)": "reconstructed", "drag, k = 0.15": "verbatim"},
        headline=f"(35) fails: lhs {bw.lhs:.3g} > rhs {bw.printed_rhs:.3g} on a strongly connected 3-agent graph; harmless along the example's run",
        explanation=(
            "Step (35) applies Lemma 2 in the norm-outside form with c_ij = a_ij and concludes "
            "psi^T (L^T L (x) I) psi <= U^2 sum s_i^T s_i. That needs the false form: agent 1 of the witness "
            "receives from two neighbours that balance (s_1 = 0) while the drag differences do not, and its "
            f"neighbours' s_i are small (back-links of weight {eps:g}): lhs {bw.lhs:.4g} > rhs {bw.printed_rhs:.4g} "
            f"with the paper's drag k = {study.k_drag:g} inside |v| <= {study.v_max:g} m/s. The corrected bound "
            "(triangle form) is psi^T (L^T L (x) I) psi <= U^2 ||L||^2 / sigma_zeta^2 ||s||^2 (derivations.md, "
            "'Step (35)'), which the repaired theorem uses. On the example's unweighted G* the printed (35) "
            f"happens to hold along the run ({viol} violations at {idx.size - outside} sampled times; max lhs/rhs "
            f"{(max(ratios) if ratios else math.nan):.2g}), and a numerical search over velocities in the region "
            "found none either: the false step is harmless there, but the proof needs it for every state and graph."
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
    ledger.check(
        "proof-step-40-q-above-identity",
        predicate=Predicate("every Q > 0 that satisfies (14) makes -x~^T (Q - I) x~ <= 0; slack = lambda_min(Q - I) at a feasible point",
                            q_minus_i),
        witness=Witness({"(Gamma, Q, eps)": "the (14) certificate of the printed L_ob scaled to lambda_max(Q) = 0.5",
                         "U": study.U_design, "(14) holds": holds_14}, "lambda_min(Q - I) >= 0", q_minus_i, 0.0),
        method=check_condition14,
        computed={"lambda_min(Q - I) at a feasible point of (14)": q_minus_i},
        inputs={"L_ob (printed)": "verbatim", "(14)": "verbatim", "U": "guess"},
        robustness=Robustness(_varied(ledger, "v_region"), 1, 0, "any U below 0.5939 admits the scaled point"),
        headline=(f"a point of (14) with lambda_min(Q - I) = {q_minus_i:.3g} < 0: Theorem 1 assumes Q > 0 but (40) needs "
                  "Q > I -- a gap in the statement, repairable by scaling ((14) is homogeneous)"),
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
    # witness: parameters the paper allows (pi = 1, beta = 0.2, 0 < nu = 0.5 < 1), one agent at an event
    # with s = 0, x~ = 0, h = 1: the bound from (40), (16), (17) against the printed (41)
    wr = study.dynamic_rule(1.0, 0.2, 0.5)
    cw = wr.coefficients(1)
    e2 = float(cw.pi[0]) * 1.0 / study.bhat  # at the event ||Bhat|| ||e||^2 = pi h
    lhs = study.bhat * e2 + float(cw.h_rate(np.array([e2]), np.array([1.0]))[0])
    rhs = -float(cw.beta[0]) * 1.0
    ledger.check(
        "proof-step-41-dropped-term",
        predicate=Predicate("the bound that (40), (16), (17) give implies the printed (41) for every admissible "
                            "(pi, beta, nu); slack = printed (41) - derived bound at the witness", rhs - lhs),
        witness=Witness({"pi": 1.0, "beta": 0.2, "nu": 0.5, "h": 1.0, "s": 0, "x~": 0, "at an event": True},
                        "V' + h' (from (40), (16), (17)) <= -beta h (printed (41))", lhs, rhs),
        method="consensus_verify.triggering.DynamicTrigger.coefficients().h_rate",
        computed={"max dropped term / beta_i h_i at events (base run)": ratio},
        inputs={"reading of rule (16)": "reconstructed", "(40), (41) as printed": "verbatim"},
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
    # the verbatim excerpt of published.toml: every line of the paper's text that contains a sigma
    lines = [str(x) for x in ctx.inputs["source_excerpts"]["sigma_lines"]]
    where_from = "the verbatim excerpt [inputs.source_excerpts] of published.toml (every line with a sigma)"
    defined = [ln for ln in lines if re.search(r"σ\s*i\s*=", ln)]
    cert = study.observer_certificate
    q_term = float(np.linalg.eigvalsh(cert.Q - np.eye(6))[0] / np.linalg.eigvalsh(cert.Gamma)[-1])
    beta_term = float(study.rule.decay_condition().min())
    n = study.normal
    W = n.result.W
    assert W is not None
    w_rate = _study.decay_rate(n.t, W, 0.0, n.horizon)
    ledger.check(
        "proof-step-42-phi",
        predicate=Predicate("every symbol of the printed phi is defined in the paper; slack = lines defining sigma_i - 1",
                            len(defined) - 1.0),
        witness=Witness({"lines with sigma": lines, "lines defining sigma_i": defined},
                        "lines defining sigma_i >= 1", float(len(defined)), 1.0) if not defined else None,
        method="search of the verbatim sigma lines + corrected phi (derivations.md, Corrected Theorem 1)",
        computed={"lines of the source with sigma": len(lines), "of them defining sigma_i": len(defined)},
        inputs={"sigma lines of the text": "verbatim"},
        explanation=(
            f"sigma_i appears in {len(lines)} line(s) of the source text (listed below) and is defined "
            f"in {len(defined)}: phi uses an undefined quantity. It fits the mixed reading of (16) (threshold "
            f"sigma_i zeta_i ||s_i||^2 + pi_i h_i, claim rule-16-readings), which the printed (16) does not show. The corrected rate is phi = min{{lambda_min(Q - I)/lambda_max(Gamma), "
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
    # on the AUV's (A, B, H): the printed (45) solved on the repaired instance's data (the example's own
    # data make (45) infeasible in either form); does its S satisfy (15) at P = S^-1?
    rp = study.repaired
    nLr = float(np.linalg.norm(study.L, 2))
    d_auv = ControllerLMIData(rp.kappa, float(rp.zeta.max()), float(rp.zeta.min()),
                              nLr**2 * float(np.linalg.norm(study.L_ob @ study.C, 2)) ** 2, rp.U_eff)
    auv: dict[str, Any] = {}
    for obj in ("feasibility", "min_theta_bar"):
        try:
            dz = synthesize_controller(study.A, study.B, study.H, d_auv, rp.mu, form="printed", objective=obj)
        except (InfeasibleError, SynthesisError) as exc:
            auv[obj] = f"printed (45) not solved: {type(exc).__name__}"
            continue
        Pz = np.linalg.inv(dz.S)
        lam15 = float(np.linalg.eigvalsh(condition15_matrix(study.A, study.B, study.H, Pz, d_auv)
                                         + np.eye(6) / dz.theta_bar).max())
        auv[obj] = {"(15) at P = S^-1: lambda_max": lam15, "theorem 1 holds": bool(dz.theorem1_holds)}
    bad = [(o, v["(15) at P = S^-1: lambda_max"]) for o, v in auv.items()
           if isinstance(v, dict) and v["(15) at P = S^-1: lambda_max"] > 0]
    auv_w = max(bad, key=lambda t: t[1]) if bad else None
    ledger.check(
        "lmi45-printed-vs-congruence",
        predicate=Predicate("a solution of the printed (45) satisfies (15) at P = S^-1, theta = 1/thetabar; slack = "
                            "-lambda_max of (15) at the witness (the AUV one when found, else the scalar one)",
                            -auv_w[1] if auv_w else (-c15.extreme_eigenvalue if ok else 0.0)),
        witness=(Witness({"plant": "the AUV's (A, B, H)", "data": f"the repaired instance's kappa, zeta, Lambda, U (c = {rp.c:g})",
                          "S, thetabar": f"the solver's solution of the printed (45) ({auv_w[0]})"},
                         "lambda_max((15) at P = S^-1) < 0", auv_w[1], 0.0) if auv_w else
                 Witness({"A": -1, "B": 0, "H": 1, "zeta_M = zeta_m": 0.5, "Lambda": 0, "U": 1, "kappa": 0, "S": 2,
                          "thetabar": 4, "printed (45) lambda_max": printed.extreme_eigenvalue},
                         "lambda_max((15) at P = S^-1) < 0", c15.extreme_eigenvalue, 0.0) if ok else None),
        headline=(f"on the AUV plant (repaired instance's data) a solution of the printed (45) fails (15) at P = S^-1: "
                  f"lambda_max {auv_w[1]:.3g} > 0; scalar witness {c15.extreme_eigenvalue:.3g}" if auv_w else ""),
        method="consensus_verify.synthesis.observer_consensus.lmi45_matrix (printed vs congruence)",
        computed={"printed (45): lambda_max": printed.extreme_eigenvalue, "(15): lambda_max": c15.extreme_eigenvalue},
        inputs={"(45) layout": "structure", "(15) signs": "reconstructed"},
        explanation=(
            "Congruence of (15) with S = P^-1 and Schur complements gives [[Phi, zeta_M H, U S, S], "
            "[*, -zeta_M I, 0, 0], [*, *, -zeta_m I, 0], [*, *, *, -thetabar I]] < 0; the printed (45) "
            "has -I for -zeta_M I and U I for U S, so its Schur complement differs from S (LHS(15) + "
            "theta I) S by (zeta_M^2 - zeta_M) HH' + U^2 zeta_m^-1 (I - S^2), which is indefinite in "
            f"general (checked on the AUV data with a random S: relative residual {resid:.1g}). Witness "
            f"S (scalar: A = -1, B = 0, H = 1, zeta_M = zeta_m = 1/2, Lambda = 0, U = 1, kappa = 0, "
            f"S = 2, thetabar = 4): the printed (45) holds (lambda_max {printed.extreme_eigenvalue:.3g}) "
            f"while (15) fails at P = S^-1 (lambda_max {c15.extreme_eigenvalue:.3g}). So a solution of "
            f"the printed LMI need not satisfy Theorem 1. On the paper's plant: with the AUV's (A, B, H) and the "
            f"repaired instance's data (the example's own data make (45) infeasible in both forms), the solver's "
            f"solution of the printed (45) gives (15) at P = S^-1 with lambda_max "
            + ", ".join(f"{v['(15) at P = S^-1: lambda_max']:.3g} ({o_})" for o_, v in auv.items() if isinstance(v, dict))
            + (" -- a printed-(45) solution on the AUV data that fails Theorem 1's (15) (the witness)." if auv_w else ".")
            if ok
            else "The witness did not separate the two forms."
        ),
        evidence=Evidence(numbers={"Schur-difference identity, relative residual (AUV data)": resid,
                                   "AUV plant, repaired instance's data: printed (45) solved, then (15)": auv}),
    )


# =============================================================================================
# New claims (issue 8): assumptions, proof steps on the example, readings of (16)
# =============================================================================================


def claim_observability(ledger: Ledger, ctx: Context, study: Any) -> None:
    O = np.vstack([study.C @ np.linalg.matrix_power(study.A, k) for k in range(study.A.shape[0])])
    sv = float(np.linalg.svd(O, compute_uv=False).min())
    ledger.check(
        "observability",
        predicate=Predicate("rank [C; CA; ...; CA^5] = 6 with positions as outputs; slack = smallest singular value", sv, strict=True),
        method="numpy.linalg.svd of the observability matrix",
        computed={"smallest singular value of the observability matrix": sv, "outputs": "positions d_x, d_y, d_z"},
        inputs={"A, C (printed)": "verbatim"},
        headline=f"(A, C) observable from positions alone (sigma_min = {sv:.3g})",
        explanation="",
    )


def claim_lemma_1(ledger: Ledger, ctx: Context, study: Any) -> None:
    ctx.progress("Lemma 1 on every graph with the published zeta")
    r = steps.lemma1_on_family(study.family, ctx.rng("lemma-1"))
    slack = min(r["min zeta_i"], r["min a(L)"], r["min (Rayleigh quotient - a) / a"] + 1e-9, 1e-9 - r["max ||zeta^T L||"])
    n = len(study.family)
    ledger.check(
        "lemma-1-zeta-and-a",
        predicate=Predicate("on every graph: zeta > 0, zeta^T L = 0 (to 1e-9), a(L) > 0 and no zeta-orthogonal "
                            "Rayleigh quotient below a(L); slack = min of the margins", slack),
        method=steps.lemma1_on_family,
        computed=r,
        inputs=GRAPH_INPUT,
        robustness=Robustness(_varied(ledger, "graph"), n, n if slack >= 0 else 0, "Lemma 1 holds on the graph"),
        headline=f"on all {n} graphs: zeta > 0 (min {r['min zeta_i']:.3g}), a(L) >= {r['min a(L)']:.3g}",
        explanation="" if slack >= 0 else "Lemma 1 failed on some graph (see the numbers).",
    )


def claim_directed(ledger: Ledger, ctx: Context, study: Any) -> None:
    asym = [not np.array_equal(g, g.T) for g in study.family]
    one_way = int(np.sum((study.adjacency > 0) & (study.adjacency.T == 0)))
    rob, rob_text = _sweep_robustness(ledger, study, {
        "sigma-free (16)": lambda r: r["dyn_rate"] > 0 and r["dyn_err_end"] < 0.1 * r["dyn_err0"],
    }, names=("graph", "pi", "beta", "nu", "h0", "position_range", "velocity_range"), claim="directed-topology")
    n = study.normal
    ratio = n.err_at(study.horizon) / float(n.pos_err[0])
    ledger.check(
        "directed-topology",
        predicate=Predicate("the graph has one-way links and the closed loop reaches consensus on it (error below 10 % "
                            "of its initial value at the figure horizon); slack = min(one-way links, 0.1 - ratio)",
                            min(float(one_way), 0.1 - ratio)),
        method="consensus_verify.sim.event_triggered.simulate",
        computed={"one-way links of G*": one_way, "graphs with zeta that are directed": f"{sum(asym)} of {len(asym)}",
                  "error ratio at the figure horizon": ratio},
        inputs=SIM_INPUTS,
        robustness=rob,
        headline=(f"G* has {one_way} one-way links; all {sum(asym)} candidate graphs are directed; error ratio on G* at "
                  f"{study.horizon:g} s {ratio:.3g} ({'below' if ratio < 0.1 else 'not below'} 0.1); consensus at "
                  f"{rob.holding}/{rob.points} sweep points"),
        explanation=("A non-uniform zeta (the published one) is impossible on an undirected graph, so Fig. 1 is "
                     f"directed whatever it is. {rob_text}"),
    )


def claim_assumption_3(ledger: Ledger, ctx: Context, study: Any) -> None:
    ctx.progress("Assumption 3: a trajectory from larger initial conditions")
    sc = study.region_exit
    v_sup = cubic_drag_vmax(study.k_drag, study.observer.U_sup)
    vmax = max(sc.max_abs_v, sc.max_abs_vhat)
    U_need = cubic_drag_U(study.k_drag, vmax)
    ledger.check(
        "assumption-3-region",
        predicate=Predicate("the states stay in a region where the drag's slope bound U keeps (14) feasible for the "
                            f"printed L_ob (|v| < {v_sup:.3f} m/s); slack = v_sup - max |v| (m/s)", v_sup - vmax),
        witness=Witness({"initial positions": "U(-5, 5) m per axis", "initial velocities": "U(-1, 1) m/s per axis",
                         "observer initial state": 0, "horizon (s)": sc.horizon, "slope bound needed U": U_need,
                         "U the printed L_ob tolerates": study.observer.U_sup},
                        "max |v|, |v^| along the run <= v_max(U_sup)", vmax, v_sup) if vmax > v_sup else None,
        method="consensus_verify.sim.event_triggered.simulate + nonlinear.check_region",
        computed={"max |v|, |v^| (m/s)": [sc.max_abs_v, sc.max_abs_vhat], "v_max(U_sup) (m/s)": v_sup},
        inputs={**PLANT_INPUTS, **GRAPH_INPUT, "trigger parameters (pi, beta, nu, h0)": "guess"},
        robustness=Robustness(_varied(ledger, "graph", "pi", "beta", "nu", "h0"), 1, 0,
                              "one trajectory suffices: the paper gives no invariance argument for any parameter"),
        headline=f"from |p| <= 5 m, |v| <= 1 m/s the velocities reach {vmax:.2f} m/s > {v_sup:.3f} m/s: Assumption 3 (hence (14)) is left",
        explanation=(
            "The cubic drag -k v^3 is slope bounded only on a bounded velocity region (slope -3 k v^2), so "
            "Assumption 3 holds for the example only while |v| <= v_max, and the theorems apply only if the "
            "closed loop stays there; the paper states no U and gives no invariance argument. A run of the "
            "example's closed loop (printed K and L_ob, G*) from larger 'random initial conditions' (positions "
            f"U(-5, 5) m, velocities U(-1, 1) m/s, observers at 0) reaches |v| = {sc.max_abs_v:.2f}, |v^| = "
            f"{sc.max_abs_vhat:.2f} m/s: a slope bound U = {U_need:.2f} is needed there, while the printed L_ob "
            f"satisfies (14) only for U < {study.observer.U_sup:.4f} (|v| < {v_sup:.3f} m/s). The simulations of "
            "the figures keep their initial conditions small enough to stay inside (checked per scenario)."
        ),
        evidence=Evidence(numbers={"region left at (s)": sc.region.first_violation_time if hasattr(sc.region, "first_violation_time") else "see max |v|"}),
    )


def claim_closed_loop_identities(ledger: Ledger, ctx: Context, study: Any) -> None:
    r = steps.closed_loop_identities(study)
    worst = max(r.values())
    ledger.check(
        "closed-loop-identities",
        predicate=Predicate("(6), (zeta^T (x) I) s = 0, (11) and (30) hold along the run to 1e-9 relative; slack = 1e-9 - worst residual",
                            1e-9 - worst),
        method=steps.closed_loop_identities,
        computed=r,
        inputs={**SIM_INPUTS, "(11) signs and L (x) H": "reconstructed", "P (free block of K = mu B^T P)": "guess"},
        robustness=Robustness(_varied(ledger, "graph", "rule_reading"), 1, 1,
                              "algebraic identities: they hold at every state, graph and reading (checked at the run's states)"),
        headline=f"the stacked identities hold along the run (worst relative residual {worst:.1g})",
        explanation="",
        evidence=Evidence(text="The identities are algebraic; the held error enters (11) and (30) as e = s(t_k) - s(t), "
                          "evaluated at the run's states with K_P = mu B^T P (P from K, free block guessed) and a "
                          "synthetic held error (the identities hold for every e)."),
    )


def claim_observer_steps(ledger: Ledger, ctx: Context, study: Any) -> None:
    r = steps.observer_steps(study)
    worst = min(r.values())
    ledger.check(
        "observer-steps",
        predicate=Predicate("(24) and (28) along the run (inside the drag region, with the (14) certificate); slack = min relative margin", worst),
        method=steps.observer_steps,
        computed=r,
        inputs={**SIM_INPUTS, "slope bound U (v_max = 1.1 m/s)": "guess"},
        robustness=Robustness(_varied(ledger, "v_region"), 1, int(worst >= 0),
                              "1 point, the base run: the step is an inequality at every state in the region, the guesses only choose the sampled states"),
        headline=f"(19)-(28) hold along the run (min relative margin {worst:.3g})",
        explanation="" if worst >= 0 else "a step failed along the run (see the numbers)",
    )


def claim_young_steps(ledger: Ledger, ctx: Context, study: Any) -> None:
    r = steps.young_and_bounds(study)
    ry = {k: r[k] for k in ("(31)", "(32)", "(33)", "(34)")}
    worst = min(ry.values())
    ledger.check(
        "young-steps",
        predicate=Predicate("(31)-(34) along the run; slack = min relative margin", worst),
        method=steps.young_and_bounds,
        computed=ry,
        inputs={**SIM_INPUTS, "P (free block of K = mu B^T P)": "guess"},
        robustness=Robustness(_varied(ledger, "graph"), 1, int(worst >= 0), "1 point, the base run: Young's inequality holds at every state; the guesses only choose the sampled states"),
        headline=f"(31)-(34) hold along the run (min relative margin {worst:.3g})",
        explanation="" if worst >= 0 else "a Young step failed (see the numbers)",
    )
    study.__dict__["_young"] = r


def claim_steps_36_38(ledger: Ledger, ctx: Context, study: Any) -> None:
    r = study.__dict__.get("_young") or steps.young_and_bounds(study)
    rb = {k: r[k] for k in ("(36)", "(37)", "(38)")}
    worst = min(rb.values())
    ledger.check(
        "steps-36-38",
        predicate=Predicate("(36)-(38) along the run; slack = min relative margin", worst),
        method=steps.young_and_bounds,
        computed=rb,
        inputs={**SIM_INPUTS, "P (free block of K = mu B^T P)": "guess"},
        robustness=Robustness(_varied(ledger, "graph"), 1, int(worst >= 0), "1 point, the base run: the bounds hold for every zeta-orthogonal s; the guesses only choose the sampled states"),
        headline=f"(36)-(38) hold along the run (min relative margin {worst:.3g})",
        explanation="" if worst >= 0 else "a bound failed (see the numbers)",
    )


def claim_step_46(ledger: Ledger, ctx: Context, study: Any) -> None:
    r = steps.step_46(study)
    worst = min(r.values())
    ledger.check(
        "step-46",
        predicate=Predicate("(46) along the run (W(t) <= W(0) observed); slack = min relative margin", worst),
        method=steps.step_46,
        computed=r,
        inputs={**SIM_INPUTS, "P (free block of K = mu B^T P)": "guess"},
        robustness=Robustness(_varied(ledger, "graph"), 1, int(worst >= 0), "1 point, the base run: (46) needs only W(t) <= W(0), observed on it"),
        headline=f"(46) holds along the run (min relative margin {worst:.3g})",
        explanation="" if worst >= 0 else "W(t) exceeded W(0) or the norm bound failed",
    )


def _what0_on_repaired(study: Any) -> dict[str, Any]:
    """The printed What_0 of (47) on the repaired feasible instance (Theorem 3's corrected hypotheses hold).

    Candidate witness states: observers in consensus (xhat = 0, s = 0, held inputs 0), h_i -> 0,
    one agent's estimation error along the direction v maximising ||L_ob C v||^2 / v' Gamma v,
    taken as its own initial state (W(0) = W(state); both sides scale with sqrt(W)); and every
    sample of the instance's simulated run (W(t) <= W(0)).  Returns the largest ||s_i'|| / What_0.
    """
    from scipy.linalg import eigh

    from consensus_verify.nonlinear import CubicDrag
    from consensus_verify.triggering import lyapunov_value

    rp = study.repaired
    N = study.adjacency.shape[0]
    P, Kw, Gamma, z = rp.design.P, rp.design.K, rp.Gamma, rp.zeta
    LC = study.L_ob @ study.C
    _, V = eigh(LC.T @ LC, Gamma)
    v = V[:, -1] / math.sqrt(float(V[:, -1] @ Gamma @ V[:, -1]))
    kw = dict(zeta=z, P=P, Gamma=Gamma, A=study.A, B=study.B, C=study.C, K=Kw, L_ob=study.L_ob,
              adjacency=study.adjacency, U=rp.U, H=study.H)
    state_ratio = 0.0
    for j in range(N):
        x = np.zeros((N, 6))
        x[j] = v
        W = lyapunov_value(x, np.zeros((N, 6)), np.full(N, 1e-12), study.adjacency, P, Gamma, z)
        paper = zeno_bound(rp.rule, form="paper", W_initial=W, **kw)  # type: ignore[arg-type]
        rate = np.linalg.norm(-(study.L @ (x @ LC.T)), axis=1)
        state_ratio = max(state_ratio, float(np.max(rate / paper.What0)))
    res = rp.result
    W_run = np.asarray(res.W)
    paper_run = zeno_bound(rp.rule, form="paper", W_initial=float(W_run[0]), **kw)  # type: ignore[arg-type]
    drag = CubicDrag(study.k_drag, rp.v_max, state_dim=6, indices=study.drag_idx)
    run_ratio = 0.0
    for k in range(0, res.t.size, max(1, res.t.size // 200)):
        X, Xh, Uk = res.x[k], res.xhat[k], res.u[k]
        Xhd = Xh @ study.A.T + drag(Xh) @ study.H.T + Uk @ study.B.T + (X - Xh) @ LC.T
        run_ratio = max(run_ratio, float(np.max(np.linalg.norm(-(study.L @ Xhd), axis=1) / paper_run.What0)))
    return {"state": state_ratio, "run": run_ratio, "W_monotone": bool(np.all(W_run <= W_run[0] * (1 + 1e-9))),
            "c": rp.c, "U": rp.U}


def claim_step_47(ledger: Ledger, ctx: Context, study: Any) -> None:
    """(47) as a derivation step: W <= W(0) => ||s_i'|| <= printed What_0, given (14) and K = mu B^T P.

    The witness (example's plant, L_ob and G*; P = 1e4 x the example's P with K = mu B^T P; Gamma =
    1e-8 x the (14) certificate) satisfies every premise the derivation of (47) uses ((14),
    K = mu B^T P, W <= W(0)), but not (15), which is infeasible for the example's data for every P.
    So the flaw claimed is in the derivation step, not in Theorem 3's conclusion: on the repaired
    feasible instance (all corrected hypotheses) the printed What_0 is not violated
    (:func:`_what0_on_repaired`).
    """
    from consensus_verify.triggering import lyapunov_value

    N = 6
    P = 1e4 * study.P
    Kw = study.mu * study.B.T @ P
    Gamma = 1e-8 * study.observer_certificate.Gamma
    xh = np.zeros((N, 6))
    x = xh.copy()
    x[0, 0] = 1.0  # observers in consensus (s = 0, held inputs 0), one position estimate off by 1 m
    W = lyapunov_value(x, xh, np.full(N, 1e-12), study.adjacency, P, Gamma, study.zeta)
    kw = dict(W_initial=W, zeta=study.zeta, P=P, Gamma=Gamma, A=study.A, B=study.B, C=study.C, K=Kw,
              L_ob=study.L_ob, adjacency=study.adjacency, U=study.U_design, H=study.H)
    paper = zeno_bound(study.rule, form="paper", **kw)  # type: ignore[arg-type]
    corr = zeno_bound(study.rule, form="corrected", **kw)  # type: ignore[arg-type]
    xh_dot = (x - xh) @ study.C.T @ study.L_ob.T  # xhat_i' = L_ob C x~_i (every other term vanishes here)
    rate = np.linalg.norm(-(study.L @ xh_dot), axis=1)
    i = int(np.argmax(rate - paper.What0))
    corr_ok = bool(np.all(rate <= corr.What0))
    rep = _what0_on_repaired(study)
    ledger.check(
        "step-47-what0",
        predicate=Predicate("the derivation step of (47): at every state with W <= W(0), given (14) and K = mu B^T P (the "
                            "premises the step uses; not (15)), ||s_i'|| <= What_0 (printed); slack = What_0 - ||s_i'|| "
                            "at the witness", float(paper.What0[i] - rate[i])),
        witness=Witness({"xhat": "all 0 (s = 0, held inputs 0)", "x": "agent 1's position 1 m, else 0",
                         "P": "1e4 x the example's P, K = mu B^T P", "Gamma": "1e-8 x the (14) certificate",
                         "(15)": "not satisfied (infeasible for the example's data for every P)",
                         "h_i": 1e-12, "agent": i + 1, "W": W}, "||s_i'|| <= What_0 (printed)",
                        float(rate[i]), float(paper.What0[i])) if rate[i] > paper.What0[i] else None,
        method=zeno_bound,
        computed={"||s_i'|| per agent": rate.tolist(), "printed What_0": paper.What0.tolist(),
                  "corrected What_0": corr.What0.tolist(), "corrected bounds every agent": corr_ok,
                  "repaired instance: max ||s_i'|| / printed What_0, witness-type states": rep["state"],
                  "repaired instance: max ||s_i'|| / printed What_0 along its run": rep["run"]},
        inputs={"(47) factor '(||L|| N)'": "reconstructed", "L_ob, mu (printed)": "verbatim", **GRAPH_INPUT},
        robustness=Robustness(_varied(ledger, "graph"), 1, 0, "one witness state suffices: the flaw is in the derivation"),
        headline=(f"the derivation of (47) fails off (15): ||s_{i + 1}'|| = {rate[i]:.3g} > printed What_0 = {paper.What0[i]:.3g}; "
                  f"on the feasible instance (all hypotheses) the printed What_0 holds (ratio <= {max(rep['state'], rep['run']):.2g})"),
        explanation=(
            "What this flaw claims, and what not: the printed derivation of (47) multiplies the observer-error term by "
            "W_0 (it must be sqrt(V_o / lambda_min(Gamma)) <= X_0), treats the held s_j(t_k^j) as s_i(t) and bounds the "
            "drag term with the false Lemma 2, so the step 'W <= W(0) implies ||s_i'|| <= What_0' fails for data that meet "
            "every premise the step uses. Witness on the example's plant, L_ob and G*: observers in consensus (s = 0), "
            "agent 1's position estimate off by 1 m, h_i = 1e-12, P = 1e4 x the example's P with K = mu B^T P, "
            "Gamma = 1e-8 x the (14) certificate (still a solution of (14), which is homogeneous): the printed bound "
            "scales like sqrt(V / lambda_min(P)) while ||s_i'|| = ||sum_j a_ij L_ob C (x~_j - x~_i)|| does not, so "
            f"||s_{i + 1}'|| = {rate[i]:.4g} > What_0 = {paper.What0[i]:.4g}; the corrected constant ({corr.What0[i]:.4g}) "
            f"bounds every agent: {corr_ok}. This P does not satisfy (15) -- no P does for the example "
            "(consensus-gain-lmi45) -- so the witness is not an instance of Theorem 3's hypotheses. On the repaired "
            f"feasible instance (c = {rep['c']:g}, U = {rep['U']:g}; (14) and the corrected (15) hold) the printed What_0 "
            f"is NOT violated: the largest ||s_i'|| / What_0 is {rep['state']:.3g} over witness-type states (estimation "
            f"error along the worst direction, W(0) = W(state)) and {rep['run']:.3g} along the instance's run "
            f"(W(t) <= W(0): {rep['W_monotone']}); there zeta_m lambda_min(P) is small, which inflates W_0. So the flaw is "
            "in the derivation (the step does not follow from its premises); Theorem 3's conclusion is not refuted "
            "(zeno-repaired-instance). The Dini step D+||e_i|| <= ||e_i'|| = ||s_i'|| itself is correct."
        ),
    )


def claim_rule_16_readings(ledger: Ledger, ctx: Context, study: Any) -> None:
    """(48) as printed (with the sigma_i zeta_i ||s_i||^2 term) at the trigger events of each reading of (16).

    Sigma-free reading: an event is located where ||Bhat|| ||e_i||^2 = pi_i h_i, so the printed (48)
    ``||Bhat|| ||e_i||^2 >= sigma_i zeta_i ||s_i||^2 + pi_i h_i`` fails there by sigma_i zeta_i ||s_i||^2
    (s_i at the event interpolated on the output grid).  Mixed reading: the printed (48) is the
    rule's own trigger condition, so it holds at every located event by construction.
    """
    n, m = study.normal, study.mixed
    tol = 1e-3  # located events have g ~ 0 to the locator's tolerance; 1e-3 of pi h separates that from a real violation
    res = n.result
    trig = np.flatnonzero(res.event_cause == 1)
    S = -np.einsum("ij,tjp->tip", study.L, res.xhat)  # s_i on the output grid
    s_sq = np.empty(trig.size)
    for q, k in enumerate(trig):
        i = int(res.event_agent[k])
        s_sq[q] = float(sum(np.interp(res.event_time[k], res.t, S[:, i, c]) ** 2 for c in range(S.shape[2])))
    z_ag = study.zeta[res.event_agent[trig]]
    h = res.event_h[trig]
    step_free = res.event_g[trig] / (study.pi * h)  # (||Bhat|| ||e||^2 - pi h) / (pi h): the threshold step
    # relative to the printed threshold sigma zeta ||s||^2 + pi h (in [-1, 0] when the event fires at pi h)
    printed_free = _printed_48_margin(res.event_g[trig], study.sigma * z_ag * s_sq, study.pi * h)
    q_free = int(np.argmin(printed_free))
    mg_free_step, mg_free_printed = float(step_free.min()), float(printed_free.min())
    mres = m.result
    mtrig = np.flatnonzero(mres.event_cause == 1)
    Sm = -np.einsum("ij,tjp->tip", study.L, mres.xhat)
    sm_sq = np.array([float(sum(np.interp(mres.event_time[k], mres.t, Sm[:, int(mres.event_agent[k]), c]) ** 2
                                for c in range(Sm.shape[2]))) for k in mtrig])
    thr_m = study.sigma * study.zeta[mres.event_agent[mtrig]] * sm_sq + study.pi * mres.event_h[mtrig]
    # the mixed trigger function is g_mix = g - sigma zeta ||s||^2, so g = g_mix + sigma zeta ||s||^2
    sz_m = thr_m - study.pi * mres.event_h[mtrig]
    mg_mix_printed = float(np.min(_printed_48_margin(mres.event_g[mtrig] + sz_m, sz_m, study.pi * mres.event_h[mtrig])))
    mg_mix_step = float(mres.stats["min_threshold_margin"])
    ev_free_T = int(sum((e < study.horizon).sum() for e in res.event_times(["trigger"])))
    ev_mix = int(mres.events_per_agent(("trigger",)).sum())
    ok_free, ok_mix = mg_free_printed >= -tol, mg_mix_printed >= -tol
    PER_READING["rule-16-readings"] = {"sigma-free (16)": (int(ok_free), 1), "mixed (16)": (int(ok_mix), 1)}
    ledger.check(
        "rule-16-readings",
        predicate=Predicate("the printed (48), ||Bhat|| ||e_i||^2 >= sigma_i zeta_i ||s_i||^2 + pi_i h_i, at every trigger "
                            "event of the base (sigma-free) reading; slack = min (||Bhat|| ||e||^2 - sigma zeta ||s||^2 - "
                            f"pi h) / (sigma zeta ||s||^2 + pi h) + {tol:g} (the event locator's tolerance; s_i "
                            "interpolated on the output grid)", mg_free_printed + tol),
        method="sim.event_triggered.simulate (sigma-free, s_i interpolated at the events); _readings.simulate_rule (mixed)",
        computed={"printed (48): min margin relative to its threshold at events, sigma-free / mixed": [mg_free_printed, mg_mix_printed],
                  "threshold step ||Bhat|| ||e||^2 >= pi h: min relative margin, sigma-free / mixed": [mg_free_step, mg_mix_step],
                  "events (figure horizon): sigma-free, mixed": [ev_free_T, ev_mix]},
        inputs={**SIM_INPUTS, "sigma of the mixed reading": "guess"},
        robustness=Robustness({"rule_reading": ledger.spec.ranges["rule_reading"].describe(),
                               "sigma": f"fixed at {study.sigma:g} (the base point; under the sigma-free reading the "
                                        "printed (48) fails for every sigma > 0 wherever s_i != 0)"},
                              2, int(ok_free) + int(ok_mix), "the printed (48) at every event of the base run, per reading"),
        headline=(f"printed (48) at the events: sigma-free reading min margin {mg_free_printed:.3g} (fails), mixed "
                  f"{mg_mix_printed:.2g} (holds by construction); the step ||Bhat|| ||e||^2 >= pi h holds under both"),
        explanation=(
            "The printed (16) shows no sigma, but the printed (48) reads 'sigma_i zeta_i gamma_i ||s_i||^2 + pi_i h_i', "
            "the printed (42) has (1 - sigma_M), and Sec. 3 says that excluding h_i leaves a static rule: all three "
            "fit a mixed threshold ||Bhat|| ||e_i||^2 >= sigma_i zeta_i ||s_i||^2 + pi_i h_i with h_i' = -beta_i h_i - "
            "nu (||Bhat|| ||e_i||^2 - sigma_i zeta_i ||s_i||^2) (triggering.MixedTrigger; derivations.md). Under the "
            "sigma-free reading an event fires where ||Bhat|| ||e_i||^2 = pi_i h_i, so the printed (48) fails there by "
            f"sigma_i zeta_i ||s_i||^2 (smallest relative margin {mg_free_printed:.3g}, agent "
            f"{int(res.event_agent[trig[q_free]]) + 1} at t = {float(res.event_time[trig[q_free]]):.3g} s); under the "
            f"mixed reading the printed (48) is the trigger condition itself (margin {mg_mix_printed:.2g}: true by "
            "construction of the event locator, not a test). The weaker step ||Bhat|| ||e_i||^2 >= pi_i h_i that (49) "
            f"needs holds under both ({mg_free_step:.2g}, {mg_mix_step:.2g}), also by construction. So (48) as printed "
            "belongs to the mixed reading; see rule-16-reading-dependence for the verdicts that change with the reading."
        ),
        evidence=Evidence(numbers={"trigger events of the mixed run": int(mtrig.size),
                                   "trigger events of the sigma-free run (long horizon)": int(trig.size)}),
    )


def claim_static_reduction(ledger: Ledger, ctx: Context, study: Any) -> None:
    """Sec. 3 after (8): excluding h_i from (16) leaves a static rule -- the reduced rule under each reading.

    Sigma-free reading: the reduced rule is ``||Bhat|| ||e_i||^2 >= 0``; right after a reset
    (``e_i = 0``) its trigger function is 0, so it fires again at once: inter-event time 0 (computed
    from :meth:`ZeroThresholdTrigger.trigger_function` at ``e = 0``).  Mixed reading: the relative
    static rule ``||Bhat|| ||e_i||^2 >= sigma_i zeta_i ||s_i||^2``, simulated (base run and every
    sweep point).  The slack is the base reading's (sigma-free, the reading of the figures)
    smallest inter-event time; the other reading enters through the robustness record.
    """
    from consensus_verify.triggering import ZeroThresholdTrigger

    z = ZeroThresholdTrigger(study.bhat)
    g_reset = float(z.trigger_function(0.0))  # trigger function right after a reset (e_i = 0)
    tau_free = 0.0 if g_reset >= 0.0 else math.inf  # g >= 0 at the reset: the next event is the reset instant
    rel = study.relative
    taus = np.concatenate([np.diff(t) for t in rel.result.event_times()])
    tau_min = float(taus.min()) if taus.size else math.nan

    def rel_positive(r: dict[str, Any]) -> bool:
        if r.get("rel_stopped"):
            return False
        mins = [v for v in r["rel_min_tau_windows"] if v is not None and math.isfinite(v)]
        return bool(mins) and min(mins) > 0.0

    rob, rob_text = _sweep_robustness(ledger, study, {
        "sigma-free (16)": lambda r: tau_free > 0.0,
        "mixed (16)": rel_positive,
    }, names=("rule_reading", "sigma", "graph", "position_range", "velocity_range"), claim="static-reduction",
        extra="'holds' = the reduced rule runs with positive inter-event times over the sweep horizon "
              "(sigma-free: the reduced rule fires at the reset instant at every point)")
    ledger.check(
        "static-reduction",
        predicate=Predicate("excluding h_i leaves a rule with positive inter-event times; slack = the reduced rule's "
                            "smallest inter-event time (s) under the base (sigma-free) reading", tau_free, strict=True),
        method="triggering.ZeroThresholdTrigger.trigger_function at e = 0; _readings.simulate_rule (RelativeStaticTrigger)",
        computed={"sigma-free reduction: trigger function right after a reset": g_reset,
                  "sigma-free reduction: inter-event time (s)": tau_free,
                  "mixed reduction (relative static): min inter-event time, base run (s)": tau_min},
        inputs={"reading of rule (16)": "guess", "sigma (mixed reading)": "guess",
                "graph, initial conditions (mixed reading's runs)": "guess"},
        robustness=rob,
        headline=(f"sigma-free reading: the reduced rule fires at every reset (interval {tau_free:g} s); mixed reading: "
                  f"a relative static rule, smallest interval {tau_min:.3g} s (base run)"),
        explanation=(
            "Under the sigma-free reading, deleting h_i from ||Bhat|| ||e_i||^2 - pi_i h_i >= 0 leaves "
            f"||Bhat|| ||e_i||^2 >= 0, whose trigger function right after a reset is {g_reset:g} >= 0: the next "
            "event is the reset instant, inter-event time 0 -- continuous sampling, not a static event-triggered "
            "rule. Under the mixed reading the same deletion leaves the relative rule ||Bhat|| ||e_i||^2 >= "
            f"sigma_i zeta_i ||s_i||^2, which runs with positive intervals (smallest {tau_min:.3g} s over "
            f"{rel.horizon:g} s in the base run). Per reading: sigma-free -> deviates, mixed -> holds at the "
            f"sweep points counted below; the sentence fits the mixed reading only. {rob_text}"
        ),
    )


def claim_static_intervals(ledger: Ledger, ctx: Context, study: Any) -> None:
    n, s, rel = study.normal, study.static, study.relative
    T = study.horizon

    def mean_tau(sc: Any) -> float:
        t = [x[x < T] for x in sc.result.event_times()]
        d = np.concatenate([np.diff(x) for x in t])
        return float(d.mean())

    md, ms, mr = mean_tau(n), mean_tau(s), mean_tau(rel)
    # the Zeno half of the statement: the relative rule's smallest interval per window as s -> 0
    rel_mins = _study.window_min_interval(rel.result.event_times(), rel.horizon, study.window)
    rob, rob_text = _sweep_robustness(ledger, study, {
        "constant threshold": lambda r: r["cst_mean_tau"] < r["dyn_mean_tau"],
        "relative threshold": lambda r: r["rel_mean_tau"] < r["dyn_mean_tau"],
    }, names=(*SIM_RANGES, "static_rule", "static_threshold"), claim="static-intervals-small")
    ledger.check(
        "static-intervals-small",
        predicate=Predicate("the static rule's mean inter-event time is below the adaptive rule's (figure horizon); "
                            "slack = adaptive - static (s)", md - ms),
        method="consensus_verify.sim.event_triggered.simulate; _readings.simulate_rule",
        computed={"mean inter-event time (s): adaptive, constant static, relative static": [md, ms, mr],
                  f"relative static rule: smallest inter-event time per {study.window:g}-s window (s)": rel_mins.tolist()},
        inputs={**SIM_INPUTS, "static rule": "guess", "static threshold": "guess"},
        robustness=rob,
        headline=f"mean interval: adaptive {md:.3g} s, constant static {ms:.3g} s, relative static {mr:.3g} s",
        explanation=(
            f"Over {T:g} s the constant static threshold triggers {'more' if ms < md else 'less'} often than the "
            f"adaptive rule (mean interval {ms:.3g} vs {md:.3g} s); the relative static rule {mr:.3g} s. Whether "
            f"'static ET has very small inter-event times' holds depends on the unstated static rule: {rob_text} "
            f"The Zeno half ('a Zeno problem'): the relative rule's smallest interval per {study.window:g}-s window is "
            f"{', '.join(f'{x:.3g}' for x in rel_mins)} s -- "
            + ("it shrinks as the consensus error decays" if rel_mins.size >= 2 and rel_mins[-1] < rel_mins[0]
               else "it does not shrink on this horizon")
            + "."
        ),
    )


def claim_observer_noise(ledger: Ledger, ctx: Context, study: Any) -> None:
    """Sec. 4.1: the observer is robust against noise and data loss and acts as a filter.

    Measured as effects, with the noise-free run from the same initial state subtracted (the
    decay of the initial observer error x~(0) = [0; v(0)] is not an effect of noise or loss):
    (a) noise: rms over agents and ``t >= t_settle`` of ||p~_noisy - p~_free|| (position estimation
    error) against the rms of the measurement noise vector ||n_i|| (white, std ``level`` per axis,
    redrawn every RK4 step); "acts as a filter" <=> the ratio is below 1.  (b) data loss: an output
    dropout of ``d`` s starting at ``t_drop``; the excess estimation error max_i ||x~_drop - x~_free||
    must shrink once the data return (its value at the end of the run below its peak: the loss
    leaves no lasting error).  Every noise level and dropout length is a robustness point.
    """
    from consensus_verify.synthesis.observer_consensus import hinf_norm

    Ac = study.A - study.L_ob @ study.C
    g_pos = float(hinf_norm(Ac, study.L_ob, study.C))  # peak gain noise -> position estimation error
    T, t_settle, t_drop = 8.0, 2.0, 3.0
    levels = [0.01] if study.quick else [0.003, 0.01, 0.03]
    drops = [1.0] if study.quick else [0.5, 1.0, 2.0]
    n_eval = 801

    def run(noise: float = 0.0, drop: float = 0.0) -> Any:
        return _readings_mod().simulate_rule(
            study.A, study.B, study.C, study.H, study.K, study.L_ob, study.adjacency, study._fast_drag, study.rule,
            study.x0, study.xhat0, T, dt=study.dt, n_eval=n_eval, noise=noise, noise_seed=ctx.seed(f"observer-noise-{noise:g}"),
            dropouts=[(t_drop, t_drop + drop)] if drop > 0 else [])

    ctx.progress(f"observer noise and data loss: {1 + len(levels) + len(drops)} runs of {T:g} s")
    base = run()
    xt0 = base.x - base.xhat
    ratios: dict[float, float] = {}
    for lv in levels:
        r = run(noise=lv)
        dp = (r.x - r.xhat)[..., :3] - xt0[..., :3]
        m = r.t >= t_settle
        rms_err = float(np.sqrt(np.mean(np.sum(dp[m] ** 2, axis=-1))))
        ratios[lv] = rms_err / (math.sqrt(3.0) * lv)
    recov: dict[float, tuple[float, float]] = {}
    for d in drops:
        r = run(drop=d)
        ex = np.linalg.norm((r.x - r.xhat) - xt0, axis=2).max(axis=1)
        recov[d] = (float(ex.max()), float(ex[-1]))
    worst_noise = max(ratios.values())
    worst_rec = max(e / pk if pk > 0 else 0.0 for pk, e in recov.values())
    slack = _filter_recovery_slack(list(ratios.values()), list(recov.values()))
    pts = len(levels) + len(drops)
    hold = sum(v < 1.0 for v in ratios.values()) + sum((e / pk if pk > 0 else 0.0) < 1.0 for pk, e in recov.values())
    lv0 = 0.01 if 0.01 in ratios else levels[0]
    d0 = 1.0 if 1.0 in recov else drops[0]
    ledger.check(
        "observer-noise-robustness",
        predicate=Predicate("noise: rms position-estimation error caused by the noise (noise-free run subtracted) below "
                            "the rms of the measurement noise; data loss: the excess error a dropout causes shrinks once "
                            "the data return (end of the run below its peak); slack = min(1 - rms ratio, 1 - end/peak)", slack),
        method="_readings.simulate_rule (noise, dropout) against the noise-free run; synthesis.observer_consensus.hinf_norm",
        computed={"rms noise effect / rms noise, per noise level (m)": {f"{k:g}": v for k, v in ratios.items()},
                  "dropout excess error: peak, at the end, per dropout length (s)":
                      {f"{k:g}": list(v) for k, v in recov.items()},
                  "peak gain noise -> position error (H-infinity)": g_pos},
        inputs={"L_ob (printed)": "verbatim", "noise level": "guess", "dropout length": "guess",
                **GRAPH_INPUT, "initial conditions": "guess"},
        robustness=Robustness({"noise level": f"white, std {', '.join(f'{x:g}' for x in levels)} m per axis (the paper gives none)",
                               "dropout length": f"{', '.join(f'{x:g}' for x in drops)} s from t = {t_drop:g} s",
                               "graph, trigger parameters, initial conditions": "fixed at the base point"},
                              pts, hold, "each noise level and each dropout length"),
        headline=(f"noise effect rms = {ratios[lv0]:.3g} x the noise rms (std {lv0:g} m); a {d0:g}-s dropout's excess error "
                  f"{recov[d0][0]:.3g} -> {recov[d0][1]:.3g} by {T:g} s"),
        explanation=(
            f"Effects measured against the noise-free run from the same state (the initial observer error decays the same "
            f"way in both and cancels). Noise: over t >= {t_settle:g} s the position estimation error caused by white "
            f"measurement noise has rms {', '.join(f'{v:.3g}' for v in ratios.values())} x the rms of the noise itself "
            f"(std {', '.join(f'{x:g}' for x in levels)} m per axis): "
            + ("the observer filters the noise" if worst_noise < 1 else "the observer does not attenuate the noise")
            + f" in the rms sense. The peak (H-infinity) gain from noise to position error is {g_pos:.3g} > 1: a "
            "resonance amplifies noise in a narrow band, and at low frequency the gain is exactly 1 for this observer "
            "(the estimate follows the measured position), so 'peak gain <= 1' would sit at its boundary by "
            "construction; the rms criterion is the meaning of 'acts as a filter' for white noise. Data loss: an output "
            f"dropout of {', '.join(f'{x:g}' for x in drops)} s from {t_drop:g} s leaves an excess estimation error "
            + "; ".join(f"peak {pk:.3g}, {e:.3g} at {T:g} s" for pk, e in recov.values())
            + (f": the observer recovers after the loss (to at most {worst_rec:.1%} of the peak by {T:g} s)." if worst_rec < 1
               else ": the loss leaves a lasting error.")
            + f" Candidate G* ({GUESS}); base-point trigger parameters and initial conditions."
        ),
    )


def claim_assumption_2_failures(ledger: Ledger, ctx: Context, study: Any) -> None:
    """Assumption 2 during the link failures of Sec. 4.2: strongly connected under each failure set?

    Evaluated on every 0/1 graph with the published zeta (the plausible range of the guessed graph);
    a failed link that a graph does not have removes nothing.  G* is the base point.
    """
    fails = study.failures

    def failed(adj: np.ndarray) -> list[bool]:
        out = []
        for fl in fails:
            g = np.array(adj, dtype=float)
            for i, j in fl.links:
                g[i, j] = 0.0
            out.append(bool(is_strongly_connected(g)))
        return out

    base = failed(study.adjacency)
    fam = [failed(np.asarray(g)) for g in study.family]
    all_ok = sum(all(f) for f in fam)
    per_set = [sum(f[k] for f in fam) for k in range(len(fails))]
    lost = [k for k, ok in enumerate(base) if not ok]
    names = [f"[{fl.t_start:g}, {fl.t_end:g}) s without {', '.join(f'a{i + 1}{j + 1}' for i, j in fl.links)}" for fl in fails]
    every_fails = all_ok == 0
    ledger.check(
        "assumption-2-link-failures",
        predicate=Predicate("the graph stays strongly connected during every failure interval of Sec. 4.2; slack = "
                            "-(failure intervals during which G* is not strongly connected)", -float(len(lost))),
        witness=Witness({"graph": "every one of the graphs with the published zeta (G* shown)",
                         "failure interval": names[lost[0]] if lost else "",
                         "graphs strongly connected under all failure sets": all_ok},
                        "graphs strongly connected during every failure >= 1", float(all_ok), 1.0)
        if every_fails and lost else None,
        method="graphs.is_strongly_connected on each failure set",
        computed={"G*: strongly connected per failure interval": dict(zip(names, base, strict=True)),
                  "graphs with zeta strongly connected per failure interval": dict(zip(names, per_set, strict=True)),
                  "graphs with zeta strongly connected during every failure": f"{all_ok} of {len(fam)}"},
        inputs={**GRAPH_INPUT, "link failures (Sec. 4.2)": "verbatim"},
        robustness=None if every_fails else Robustness(_varied(ledger, "graph"), len(fam), all_ok,
                                                        "strongly connected during every failure interval"),
        headline=(f"G* loses strong connectivity during {len(lost)} of {len(fails)} failure intervals; "
                  f"{all_ok} of {len(fam)} graphs with zeta stay strongly connected during every failure"),
        explanation=(
            "Assumption 2 (strongly connected graph) is what Theorems 1-3 use, and Sec. 4.2 applies them with links "
            f"removed. Removing each failure set from G*: {', '.join(f'{n}: {ok}' for n, ok in zip(names, base, strict=True))} "
            f"(strongly connected). Over the {len(fam)} graphs with the published zeta, {all_ok} stay strongly connected "
            "during every failure interval"
            + (": no graph consistent with the paper's zeta satisfies Assumption 2 during the failures, so the "
               "theorems do not cover Figs. 10-12." if every_fails else
               "; whether the paper's graph does depends on the unknown Fig. 1.")
            + " A failed link that a graph lacks removes nothing."
        ),
    )


def claim_fig_8_aperiodic(ledger: Ledger, ctx: Context, study: Any) -> None:
    """Fig. 8: the event-triggered inputs are piecewise constant and aperiodic (CV of the intervals)."""
    n = study.normal
    T = study.horizon
    allT = tuple(e[e < T] for e in n.result.event_times())
    taus = np.concatenate([np.diff(e) for e in allT])
    cv = float(np.std(taus) / np.mean(taus))
    # piecewise constant: u_i on the output grid changes only at agent i's events
    res = n.result
    m = res.t < T
    du = np.abs(np.diff(res.u[m], axis=0)).max(axis=2)  # (steps, agents)
    jumps_without_event = 0
    for i in range(res.u.shape[1]):
        ev = allT[i]
        for k in np.flatnonzero(du[:, i] > 1e-12):
            lo, hi = res.t[m][k], res.t[m][k + 1]
            jumps_without_event += int(not np.any((ev > lo - 1e-9) & (ev <= hi + 1e-9)))
    rob, rob_text = _sweep_robustness(ledger, study, {
        "sigma-free (16)": lambda r: r["dyn_cv"] > 0.1,
        "mixed (16)": lambda r: r["mix_cv"] > 0.1,
    }, claim="fig-8-aperiodic")
    ledger.check(
        "fig-8-aperiodic",
        predicate=Predicate("the inputs change only at events (piecewise constant) and the inter-event times are aperiodic "
                            "(coefficient of variation > 0.1); slack = min(CV - 0.1, -input jumps without an event)",
                            min(cv - 0.1, 0.0 - jumps_without_event)),
        method="EventTriggeredResult: u on the output grid against the event times; CV of the inter-event times",
        computed={"coefficient of variation of the inter-event times": cv,
                  "input jumps between grid samples without an event": jumps_without_event},
        inputs=SIM_INPUTS,
        robustness=rob,
        headline=f"inputs change only at events; inter-event times aperiodic (CV {cv:.2f}); CV > 0.1 at {rob.holding}/{rob.points} sweep points x readings",
        explanation=(f"Over {T:g} s the inputs u_i = K s_i(t_k^i) change only at agent i's events "
                     f"({jumps_without_event} jumps without one) and the intervals vary (CV {cv:.2f} > 0.1: aperiodic). "
                     f"Candidate G* ({GUESS}); {PARAMS_GUESS}. {rob_text}"),
    )


def claim_monitor_information(ledger: Ledger, ctx: Context, study: Any) -> None:
    """(7) and (16): agent i's input needs s_i only at its events, but its monitor (16) needs s_i(t) for all t.

    e_i(t) = s_i(t_k^i) - s_i(t) with s_i(t) = sum_j a_ij (xhat_j(t) - xhat_i(t)): the trigger
    function g_i depends on the neighbours' current observer states.  Computed: the derivative of
    g_i with respect to xhat_j (j a neighbour of i) at a state of the base run between two events.
    """
    n = study.normal
    res = n.result
    k = int(res.t.size // 3)
    Xh = res.xhat[k]
    S = -(study.L @ Xh)
    # held values: s_i at agent i's last event before t_k (interpolated on the grid)
    t = float(res.t[k])
    S_held = np.empty_like(S)
    for i, ev in enumerate(res.event_times()):
        tk = float(ev[ev <= t].max())
        Sg = -np.einsum("jl,tlp->tjp", study.L[i:i + 1], res.xhat)[:, 0, :]
        S_held[i] = [np.interp(tk, res.t, Sg[:, c]) for c in range(Sg.shape[1])]

    def g(Xh_: np.ndarray) -> np.ndarray:
        E = S_held - (-(study.L @ Xh_))
        return study.rule.bhat_norm * (E * E).sum(1) - study.rule.pi * res.h[k]  # g_i of (16)

    best = (0.0, 0, 0)
    for i in range(study.adjacency.shape[0]):
        for j in np.flatnonzero(study.adjacency[i] > 0):
            d = np.zeros_like(Xh)
            d[j, 0] = 1e-6
            dg = abs(float(g(Xh + d)[i] - g(Xh - d)[i])) / 2e-6
            if dg > best[0]:
                best = (dg, i, int(j))
    dg, i, j = best
    ledger.check(
        "monitor-information",
        predicate=Predicate("between its events agent i needs no neighbour information (its trigger function (16) does "
                            "not depend on the neighbours' current estimates); slack = -max |d g_i / d xhat_j|",
                            -dg),
        witness=Witness({"state": f"the base run at t = {t:.3g} s", "agent i": i + 1, "neighbour j": j + 1,
                         "perturbed": "first position component of xhat_j"},
                        "|d g_i / d xhat_j| == 0", dg, 0.0) if dg > 0 else None,
        method="finite difference of the trigger function of (16) with respect to a neighbour's observer state",
        computed={"max |d g_i / d xhat_j| over neighbour pairs": dg},
        inputs={"rule (16), input (7)": "verbatim", **GRAPH_INPUT},
        headline=(f"u_i needs s_i only at events, but the monitor (16) reads the neighbours continuously: "
                  f"|d g_{i + 1} / d xhat_{j + 1}| = {dg:.3g} between events"),
        explanation=(
            "The input (7) u_i = K s_i(t_k^i) is held between events, so the controller needs s_i only at the "
            "triggering times. The rule (16) decides when the next event comes from e_i(t) = s_i(t_k^i) - s_i(t), and "
            "s_i(t) = sum_j a_ij (xhat_j(t) - xhat_i(t)) contains the neighbours' current observer states: "
            f"at the base run's state at t = {t:.3g} s the trigger function of agent {i + 1} changes with neighbour "
            f"{j + 1}'s estimate at rate {dg:.3g}. Agent i therefore needs its neighbours' estimates at every instant "
            "(continuous communication) to evaluate (16); the paper's 'only at its triggering times' holds for the "
            "input, not for the monitor. Candidate G*; the dependence is structural (any neighbour pair)."
        ),
    )


def claim_zeno_repaired(ledger: Ledger, ctx: Context, study: Any) -> None:
    """Theorem 3 on the only instance that satisfies the (corrected) hypotheses: (49) and the interval trend."""
    rp = study.repaired
    res = rp.result
    W = np.asarray(res.W)
    kw = dict(W_initial=float(W[0]), zeta=rp.zeta, P=rp.design.P, Gamma=rp.Gamma, A=study.A, B=study.B,
              C=study.C, K=rp.design.K, L_ob=study.L_ob, adjacency=study.adjacency, U=rp.U, H=study.H)
    corr = zeno_bound(rp.rule, form="corrected", **kw)  # type: ignore[arg-type]
    times = res.event_times()
    min_c = corr.min_ratio(times)
    taus = np.concatenate([np.diff(t) for t in times])
    T = float(res.t[-1])
    half = [np.diff(t[t <= T / 2]) for t in times]
    late = [np.diff(t[t > T / 2]) for t in times]
    m1 = float(min(x.min() for x in half if x.size))
    m2 = float(min(x.min() for x in late if x.size))
    per_agent_rate = float(np.mean([t.size for t in times]) / T)
    ledger.check(
        "zeno-repaired-instance",
        predicate=Predicate("every inter-event time of the feasible instance >= the corrected bound (49) with its own W(0) "
                            "(ratio >= 1); slack = min ratio - 1", min_c - 1.0),
        method=zeno_bound,
        computed={"min tau / corrected bound (49)": min_c, "smallest inter-event time: first / second half (s)": [m1, m2],
                  "events per agent per second": per_agent_rate, "smallest inter-event time (s)": float(taus.min()),
                  "corrected bound at t = 0 / end (s)": [float(corr(0.0).min()), float(corr(T).min())]},
        inputs={"plant, drag, L_ob (printed)": "verbatim", **GRAPH_INPUT, "the instance (c, U, mu, corrected (15))": "reconstructed",
                "trigger parameters, initial conditions of the instance": "reconstructed"},
        robustness=Robustness({"graph": "G* only (the instance is built on it; not swept)"}, 1, int(min_c >= 1),
                              "(49) along the instance's run"),
        headline=(f"feasible instance: min tau / bound (49) = {min_c:.3g}; {per_agent_rate:.0f} events per agent per second, "
                  f"smallest interval {m1:.3g} s (first half) -> {m2:.3g} s (second half)"),
        explanation=(
            "The printed example does not satisfy Theorem 3's hypotheses ((15) is infeasible), so zeno-bound-49 tests the "
            f"bound on data the theorem does not cover. The repaired instance (c = {rp.c:g}, U = {rp.U:g}; corrected (35), "
            "Q > I, beta > (1 - nu) pi) is the instance of the corrected hypotheses; along its run "
            f"({T:g} s) every inter-event time is {'above' if min_c >= 1 else 'NOT above'} the corrected bound (49) with the "
            f"instance's W(0) (min ratio {min_c:.3g}). It fires {per_agent_rate:.0f} events per agent per second (smallest "
            f"interval {float(taus.min()):.3g} s): no Zeno accumulation on the run, but near-continuous sampling -- the "
            "exclusion of Zeno behaviour is of no practical use on the only instance the theorems cover. One instance "
            "(the instance's parameters are the suite's choice, not the paper's)."
        ),
    )


def _fraction_verdict(holding: int, points: int) -> str:
    """The verdict a claim would get if this reading alone were the paper's (rules 5-6: the fraction decides)."""
    if points == 0:
        return "undecided"
    return "reproduced" if holding == points else "deviates" if holding == 0 else "consistent"


def claim_reading_dependence(ledger: Ledger, ctx: Context, study: Any) -> None:
    """Issue: which verdicts change with the reading of (16) (and with the static rule of Figs. 13-16).

    For every claim whose robustness record was split by reading (:data:`PER_READING`), the verdict
    each reading alone would give (fraction holding: 1 -> reproduced, 0 -> deviates, else
    consistent) next to the claim's pooled verdict.  The predicate: no verdict depends on the reading.
    """
    rows: dict[str, str] = {}
    changed: list[str] = []
    for cid, per in PER_READING.items():
        if len(per) < 2 or cid not in ledger.claims:
            continue
        by = {rd: _fraction_verdict(k, n) for rd, (k, n) in per.items()}
        pooled = ledger.claims[cid].verdict.value
        rows[cid] = "; ".join(f"{rd}: {k}/{n} -> {by[rd]}" for rd, (k, n) in per.items()) + f" (report: {pooled})"
        if len({v for v in by.values() if v != "undecided"}) > 1:
            changed.append(cid)
    ledger.check(
        "rule-16-reading-dependence",
        predicate=Predicate("no verdict changes with the reading of (16) (sigma-free vs mixed) or of the static rule "
                            "(constant vs relative threshold); slack = -(number of claims whose per-reading verdicts differ)",
                            -float(len(changed))),
        method="the per-reading robustness counts of the claims below (one sweep, split by reading)",
        computed={"claims whose verdict changes with the reading": changed, "claims compared": len(rows)},
        inputs={"both readings of (16)": "reconstructed", "both static rules": "reconstructed"},
        headline=(f"{len(changed)} of {len(rows)} reading-split verdicts change with the reading: {', '.join(changed)}"
                  if changed else f"no verdict of the {len(rows)} reading-split claims changes with the reading"),
        explanation=(
            "The printed (16) has no sigma term while (42), (48) and the remark on static triggering use one; the "
            "static rule of Figs. 13-16 is not given. Each claim below was evaluated across the sweep under every "
            "reading; the table gives, per reading, the points that hold and the verdict that reading alone would "
            "give (1 of 1 or n of n -> reproduced, 0 -> deviates, in between -> consistent), and the report's "
            "pooled verdict. "
            + (f"The verdicts of {', '.join(changed)} depend on which reading the paper means: its conclusions there "
               "are not determined by the printed text." if changed else "")
        ),
        evidence=Evidence(numbers=rows, text="Per claim and reading: holding / points -> the verdict under that reading "
                          "alone (report: the verdict over both readings)."),
    )


def _readings_mod() -> ModuleType:
    return _load("_readings")


def claim_lmi44(ledger: Ledger, ctx: Context, study: Any) -> None:
    from consensus_verify.synthesis.observer_consensus import condition14_matrix, lmi44_matrix

    cert = study.observer_certificate
    G, Q, eps = cert.Gamma, cert.Q, cert.eps
    M14 = condition14_matrix(study.A, study.C, study.H, study.L_ob, G, Q, eps, study.U_design)
    M44 = lmi44_matrix(study.A, study.C, study.H, G, G @ study.L_ob, Q, eps, study.U_design)
    resid = float(np.abs(M14 - M44).max() / np.abs(M14).max())
    ledger.check(
        "lmi44-change-of-variables",
        predicate=Predicate("(44) at Y = Gamma L_ob equals (14) to 1e-12 relative; slack = 1e-12 - residual", 1e-12 - resid),
        method="synthesis.observer_consensus.lmi44_matrix vs condition14_matrix",
        computed={"relative residual": resid},
        inputs={"(14), (44)": "verbatim", "L_ob (printed)": "verbatim", "U": "guess"},
        robustness=Robustness({"v_region": "fixed at the design U (one point; the identity holds for every U by algebra)"},
                              1, int(resid <= 1e-12), "an identity in Gamma, L_ob for every U"),
        headline=f"(44) = (14) at Y = Gamma L_ob (residual {resid:.1g}); (14) is bilinear, (44) linear in (Gamma, Y)",
        explanation="",
    )


def claim_repaired(ledger: Ledger, ctx: Context, study: Any) -> None:
    rp = study.repaired
    ok_region = rp.vmax_traj <= rp.v_max
    # W(t) <= exp(-phi t) W(0)  <=>  -ln(W(t) / W(0)) / t >= phi: the average decay rate up to t (t > 0;
    # at t = 0 both sides are equal, which made the old relative margin identically 0)
    Wr, tr = np.asarray(rp.result.W), np.asarray(rp.result.t)
    avg_rate = -np.log(Wr[1:] / Wr[0]) / tr[1:]
    k_min = int(np.argmin(avg_rate))
    rate_slack = float(avg_rate[k_min] - rp.phi)
    ctx.progress("corrected Theorem 1: further runs of the feasible instance (simulate_batch)")
    variants = steps.repaired_variants(study, rp, 2 if study.quick else 4, ctx.seed("repaired-variants"))
    v_hold = sum(v.holds for v in variants)
    base_holds = rate_slack >= 0 and ok_region
    ledger.check(
        "theorem-1-repaired",
        predicate=Predicate("W(t) <= exp(-phi t) W(0) with the corrected phi for t > 0 along the simulated feasible "
                            "instance, inside the drag region; slack = min(min_{t > 0} (-ln(W(t)/W(0)) / t) - phi (1/s), "
                            "v_max - max |v| (m/s))",
                            min(rate_slack, rp.v_max - rp.vmax_traj)),
        method="steps.repaired_instance (synthesize_controller, congruence form; simulate)",
        computed={"phi (1/s)": rp.phi, "terms of phi": rp.phi_terms, "fitted decay rate of W (1/s)": rp.w_rate,
                  "W(end) / W(0)": float(rp.result.W[-1] / rp.result.W[0]), "max |v| (m/s)": rp.vmax_traj,
                  "v_max of the region (m/s)": rp.v_max},
        inputs={"plant, drag, L_ob (printed)": "verbatim", **GRAPH_INPUT, "zeta scale c, U, mu": "guess",
                "corrected Theorems 1-2": "reconstructed", "trigger parameters": "guess"},
        robustness=Robustness({"trigger parameters": "pi log-uniform in [0.2, 2], nu uniform in [0.25, 0.9], beta = (1 - nu) pi "
                                                         "+ d, d log-uniform in [0.05, 1] (so beta > (1 - nu) pi)",
                               "initial conditions": "positions within 1 cm, velocities within 5 mm/s (the instance's region)",
                               "c, U (the design)": f"fixed at c = {rp.c:g}, U = {rp.U:g} (one LMI design; not swept)"},
                              1 + len(variants), int(base_holds) + v_hold,
                              "W(t) <= exp(-phi t) W(0) for t > 0 with each run's corrected phi, inside the region"),
        headline=(f"on one feasible design (c = {rp.c:g}, U = {rp.U:g}), {int(base_holds) + v_hold} of {1 + len(variants)} runs "
                  f"(trigger parameters, initial conditions): base run's slowest average decay of W {float(avg_rate[k_min]):.3g} /s "
                  f">= phi = {rp.phi:.3g} /s (a weak rate; |v| <= {rp.vmax_traj:.3g} < {rp.v_max:.3g} m/s)"),
        explanation=(
            f"A feasible instance of the corrected theorems: zeta scaled by c = {rp.c:g} (every Young step is "
            f"invariant under zeta -> c zeta), mu = mu*(c) = {rp.mu:.4g}, U = {rp.U:g} (|v| <= {rp.v_max:.3f} m/s), "
            f"(15) in the congruence form of (45) with U^2 replaced by U^2 c_psi, c_psi = ||L||^2 / sigma_zeta^2 = "
            f"{rp.c_psi:.3g} (the corrected (35)), theta = {rp.design.theta:.4g}, K = mu B^T P with entries up to "
            f"{float(np.abs(rp.design.K).max()):.0f}; (14) from the printed L_ob's certificate scaled so that Q > I; "
            f"beta > (1 - nu) pi. Corrected phi = min{{{', '.join(f'{k}: {v:.3g}' for k, v in rp.phi_terms.items())}}}. "
            f"Along the simulated run ({rp.result.t[-1]:g} s, {int(rp.result.events_per_agent().sum())} events) W(t) "
            f"stays below exp(-phi t) W(0): its average decay rate up to t is at least {float(avg_rate[k_min]):.3g} /s "
            f"(at t = {float(tr[1:][k_min]):.3g} s) against phi = {rp.phi:.3g} /s; W actually decays at {rp.w_rate:.3g} /s, "
            "so the corrected phi is valid but very conservative. Further runs of the same design with drawn trigger "
            "parameters and initial conditions: "
            + "; ".join(f"(pi, beta, nu) = ({v.pi:.3g}, {v.beta:.3g}, {v.nu:.3g}): slowest average rate {v.min_avg_rate:.3g} "
                        f"vs phi {v.phi:.3g} /s, max |v| {v.vmax_traj:.3g} m/s" for v in variants)
            + ". The design (c, U, hence K and P) is one LMI solution and is not swept. "
            "The repaired theory covers only small velocities and disagreements and needs very large gains: the "
            "printed example is not an instance of it."
        ),
    )


def claim_step_39(ledger: Ledger, ctx: Context, study: Any) -> None:
    rp = study.repaired
    ledger.check(
        "step-39-repaired",
        predicate=Predicate("V_s' <= -theta sum zeta_i ||s_i||^2 + sum e_i' Bhat e_i + sum ||x~_i||^2 along the feasible "
                            "instance; slack = min relative margin", rp.step39_slack),
        method="steps.repaired_instance",
        computed={"min relative margin of (39)": rp.step39_slack, "theta": rp.design.theta},
        inputs={"plant, drag, L_ob (printed)": "verbatim", **GRAPH_INPUT, "zeta scale c, U, mu": "guess",
                "(15) with the corrected (35)": "reconstructed"},
        robustness=Robustness({"instance": f"one feasible instance (c = {rp.c:g}, U = {rp.U:g})"}, 1,
                              int(rp.step39_slack >= 0), "(39) along the instance's run"),
        headline=f"(39) holds along one run of the feasible instance (min relative margin {rp.step39_slack:.3g}); not swept",
        explanation="" if rp.step39_slack >= 0 else "(39) failed along the run of the feasible instance",
        evidence=Evidence(text="(39) for the printed example cannot be checked: (15) is infeasible there "
                          "(consensus-gain-lmi45). e' Bhat e (not ||Bhat|| ||e||^2) is used: it is what (38) gives before the norm step."),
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
    claim_step_35,
    claim_step_40,
    claim_step_41,
    claim_step_42,
    claim_lmi45_printed,
    claim_observability,
    claim_lemma_1,
    claim_directed,
    claim_assumption_3,
    claim_closed_loop_identities,
    claim_observer_steps,
    claim_young_steps,
    claim_steps_36_38,
    claim_step_39,
    claim_repaired,
    claim_step_46,
    claim_step_47,
    claim_rule_16_readings,
    claim_static_reduction,
    claim_static_intervals,
    claim_observer_noise,
    claim_lmi44,
    claim_assumption_2_failures,
    claim_fig_8_aperiodic,
    claim_monitor_information,
    claim_zeno_repaired,
    claim_reading_dependence,
]

#: The verdicts of the previous report (before issue 8) and why each one changed.
PREVIOUS: dict[str, tuple[str, str]] = {
    "left-null-vector": ("reproduced", "the candidate graphs were enumerated from the published zeta: by construction"),
    "general-algebraic-connectivity": ("not-reproducible", "judged across all 272 graphs that fit zeta: none has the published a(L)"),
    "mu-gain-bound": ("reproduced", "rests on the guessed graph: 252 of the 272 graphs admit mu"),
    "observer-gain-lmi44": ("reproduced", "U and v_max were chosen to fit the printed L_ob: by construction"),
    "fig-2-4-position-consensus": ("reproduced", "evaluated across the guessed parameters, initial conditions, graphs and both readings of (16)"),
    "fig-5-7-velocity-consensus": ("reproduced", "evaluated across the guessed parameters, initial conditions, graphs and both readings of (16)"),
    "fig-8-intervals-shrink": ("reproduced", "the criterion reads the agent-averaged interval (the paper's 'triggering time'), not the network count; evaluated across the guesses"),
    "fig-9-h-decay": ("reproduced", "the reading of (16) was chosen so that (18) holds: by construction"),
    "fig-10-12-link-failure": ("reproduced", "evaluated across the guessed parameters, initial conditions and graphs"),
    "fig-13-15-static-residual-error": ("reproduced", "a constant absolute threshold guarantees the residual error: by construction"),
    "fig-16-static-intervals-grow": ("reproduced", "a constant absolute threshold guarantees growing intervals: by construction"),
    "energy-efficiency": ("flaw", "the refutation rests on guessed parameters and on the sigma-free reading; judged across both"),
    "zeno-bound-49": ("reproduced", "evaluated under both readings; the flawed step (47) is now its own claim"),
    "zeno-positive-dwell-time": ("flaw", "the decay of the minimum is a measured criterion across the guesses, not a witness"),
    "lemma-2": ("flaw", "the norm bars are lost: the triangle reading of Lemma 2 is true; the flaw moved to step (35)"),
    "consensus-gain-structure": ("reproduced", "rests on the guessed graph: negative abscissa on all 272 graphs"),
    "consensus-gain-lmi45": ("flaw", ""),
}


#: The verdicts at the reviewed commit (the review of the converted reproduction read a --quick run)
#: and why each one changed; in a --quick run these replace the older entry of PREVIOUS.
REVIEWED: dict[str, tuple[str, str]] = {
    "static-reduction": ("consistent", "the slack was a literal 0.0; now the reduced rule's inter-event time is computed per reading (sigma-free 0 s at every point, mixed from the sweep)"),
    "zeno-positive-dwell-time": ("deviates", "a literal slack -1.0 stood in for an impossible fit; the fitted trend now decides, and a run too short for the fit is not-checked"),
    "fig-13-15-static-residual-error": ("not-reproducible", "'fitted' dropped: the static rule was not chosen from Figs. 13-15 and the residual error is not guaranteed on the simulated horizons; the sweep decides"),
    "fig-16-static-intervals-grow": ("not-reproducible", "'fitted' dropped: growing intervals are measured, not built in; the sweep decides"),
    "observer-noise-robustness": ("deviates", "noise and data loss now measured as effects (noise-free run subtracted, rms against the noise rms, dropout runs) instead of a peak gain at its boundary by construction"),
    "rule-16-readings": ("reproduced", "the predicate is now the printed (48) (with its sigma zeta ||s||^2 term) per reading, which can fail, not the threshold step that the event locator guarantees"),
    "fig-8-intervals-shrink": ("deviates", "a 10 % significance margin on the shortening; one horizon for the sweep and the figure in --quick; the aperiodic part is its own claim"),
    "fig-10-12-link-failure": ("consistent", "in --quick the horizons end before the recovery after the last failure: not decidable there"),
    "directed-topology": ("consistent", "one horizon for the sweep and the predicate in --quick"),
    "step-47-what0": ("flaw", "the flaw is restricted to the derivation step (a witness off (15)); on the feasible instance the printed What_0 holds"),
    "theorem-1-repaired": ("reproduced", "the slack excludes t = 0 (it was identically 0 there)"),
}


def reproduce(ledger: Ledger, ctx: Context) -> None:
    """Record every claim of ``published.toml`` (the runner then calls ``ledger.finalize()``)."""
    study = Study(ledger.spec, ctx)
    PER_READING.clear()
    for claim in CLAIMS:
        claim(ledger, ctx, study)
    # the review read a --quick run: its verdicts are the previous ones only for a --quick run
    for cid, (prev, why) in ({**PREVIOUS, **REVIEWED} if ctx.quick else PREVIOUS).items():
        c = ledger.claims.get(cid)
        if c is not None and c.verdict.value != prev and why:
            ledger.change(cid, previous=prev, why=why)
    # The (pi, beta, nu) sweep is a claim's evidence above; sweeps.py adds the scale sweep over
    # random strongly connected graphs of 6 to 50 agents (also `consensus-verify sweep arsal2024`).
    _load("sweeps").add_sweeps(ledger, ctx, names=("random-graphs",))
    rows = ["scenario                                  horizon(s)  events  RK4 steps  max|v|(m/s)"]
    for r in study.log:
        rows.append(
            f"{r['scenario']:<41} {r['horizon_s']:<11g} {r['events']:<7} {r['rk4_steps']:<10} "
            f"{r['max_abs_v']:.3f}"
        )
        if math.isfinite(r["simulate_s"]):
            ledger.timing(f"simulate: {r['scenario']}", r["simulate_s"])
    ledger.notes.append(
        "Every simulation of this run (sim.event_triggered.simulate: RK4, dt = "
        f"{study.dt:g} s, events located to 1e-10 s; the mixed and relative static readings with "
        "_readings.simulate_rule; each scenario simulated once and reused; timings in provenance.json):\n"
        + "\n".join(rows)
    )
