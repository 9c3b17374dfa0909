"""Repeated synthesis: one LMI family re-solved over a grid of rates (Fan et al., Theorem 1 as corrected).

:class:`~consensus_verify.synthesis.sampled_hinf.SampledHinfSynthesis` builds its
cvxpy problems once with the rates ``a_s = alpha_s^-2`` as Parameters (DPP), so
a re-solve skips canonicalisation and only re-applies the parameters ("data
stuffing") before calling Clarabel.  Target: the total time of a re-solve is
within 2x of the bare Clarabel time (``solver_stats.solve_time``, as recorded in
each :class:`~consensus_verify.certificate.SolveReport`).

Rows (each ratio = wall time of the path / bare Clarabel solve time of the same
calls, measured in the same run):

* ``test_resolve_dpp`` -- ``builder.solve(alpha_1, alpha_2)`` over the grid (two
  solver calls per point: minimise gamma, then the max-margin point);
* ``test_rebuild_each_time`` -- a fresh ``SampledHinfSynthesis`` per point, then
  the same ``solve`` (what a loop without build-once pays: expression building
  and DPP canonicalisation every time); a baseline row, without a target;
* ``test_feasibility_resolve_dpp`` -- the feasibility re-solve behind every
  bisection step of ``max_certifiable_alpha1`` (``builder.margin_at``);
* ``test_feasibility_direct_clarabel`` -- the same problem through cvxpy's
  ``get_problem_data`` (parameters applied to the cached DPP program) and the
  Clarabel interface's ``solve_via_data``, skipping ``Problem.solve``'s
  bookkeeping and the unpacking of the solution into the variables.  It is
  checked to return the same margin as ``margin_at``.

The robot plant is the notes' reconstruction (section G); the grid is inside the
feasible region (checked: every point is solved by the direct gamma
minimisation, so every solver call is in the reports).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from consensus_verify.sweep import grid
from consensus_verify.synthesis.sampled_hinf import (
    LMISolution,
    SampledConsensusProblem,
    SampledHinfSynthesis,
)

TARGET = 2.0  # total time per re-solve <= 2 x bare Clarabel time
POINTS = grid(alpha_1=[1.002, 1.006, 1.010], alpha_2=[0.97, 0.98])
REBUILD_POINTS = POINTS[:3]  # a rebuild costs ~4 re-solves; three points show it
ROUNDS = 3
# margin agreement of the direct path: both paths hand Clarabel the same data, so the
# optimal t agrees to the solver's tolerance (Clarabel: 1e-8 relative gap/feasibility)
MARGIN_TOL = 1e-6


@pytest.fixture(scope="module")
def problem(robot: dict[str, Any]) -> SampledConsensusProblem:
    r = robot
    return SampledConsensusProblem.create(
        r["A"], r["B"], r["C"], r["G"], r["lam"], r["T"], (0.0, r["T"]), r["eta"], case="A"
    )


@pytest.fixture(scope="module")
def builder(problem: SampledConsensusProblem) -> SampledHinfSynthesis:
    """Built once; one solve of each problem first, so the DPP compilation is not timed."""
    bld = SampledHinfSynthesis(problem)
    bld.solve(POINTS[0]["alpha_1"], POINTS[0]["alpha_2"])
    bld.margin_at(POINTS[0]["alpha_1"], POINTS[0]["alpha_2"])
    return bld


def _problems(bld: SampledHinfSynthesis) -> list[Any]:
    """The two problems ``solve`` uses (minimise gamma, max margin); benchmark-only access."""
    return [bld._p_gamma, bld._p_margin]


def _bare(sols: list[LMISolution]) -> tuple[float, int]:
    times = [r.solve_time for s in sols for r in s.reports]
    assert all(t is not None and t > 0 for t in times), "Clarabel did not report a solve time"
    return float(np.sum(times)), len(times)  # type: ignore[arg-type]


def _rounds(run: Callable[[], Any], benchmark: Any, rounds: int) -> tuple[list[Any], float]:
    """Run ``run`` ``rounds`` times under pytest-benchmark; return every round's output and the mean wall."""
    outs: list[Any] = []

    def once() -> None:
        outs.append(run())

    benchmark.pedantic(once, rounds=rounds, iterations=1, warmup_rounds=0)
    return outs, float(benchmark.stats.stats.mean)


def test_resolve_dpp(benchmark: Any, builder: SampledHinfSynthesis, record: Any) -> None:
    def run() -> list[LMISolution]:
        return [builder.solve(p["alpha_1"], p["alpha_2"]) for p in POINTS]

    outs, wall = _rounds(run, benchmark, ROUNDS)
    assert all(s.gamma_method == "direct" for sols in outs for s in sols)
    bare = float(np.mean([_bare(sols)[0] for sols in outs]))
    calls = _bare(outs[0])[1]
    iters = [r.num_iters for s in outs[0] for r in s.reports if r.num_iters is not None]
    psd = [list(pr.get_problem_data("CLARABEL")[0]["dims"].psd) for pr in _problems(builder)]
    record(
        wall / bare, TARGET, "<=",
        "Fan et al. LMI re-solved over a (alpha_1, alpha_2) grid with cvxpy Parameters (DPP): "
        "wall time / bare Clarabel solve time",
        points=len(POINTS), solver_calls_per_round=calls,
        wall_per_call_ms=1e3 * wall / calls, bare_per_call_ms=1e3 * bare / calls,
        overhead_per_call_ms=1e3 * (wall - bare) / calls,
        mean_interior_point_iterations=float(np.mean(iters)) if iters else None,
        psd_cone_sizes_gamma_and_margin_problems=psd,
        limit="the Clarabel solve itself (interior-point iterations on the PSD cones above); "
        "cvxpy adds the parameter application and the unpacking of the solution per call",
    )


def test_rebuild_each_time(
    benchmark: Any, problem: SampledConsensusProblem, builder: SampledHinfSynthesis, record: Any
) -> None:
    build_times: list[float] = []

    def run() -> list[LMISolution]:
        sols = []
        for p in REBUILD_POINTS:
            bld = SampledHinfSynthesis(problem)
            build_times.append(bld.build_time)
            sols.append(bld.solve(p["alpha_1"], p["alpha_2"]))
        return sols

    outs, wall = _rounds(run, benchmark, 1)
    sols = outs[0]
    bare, calls = _bare(sols)
    # side by side: the same points re-solved by the built-once problem
    t0 = time.perf_counter()
    again = [builder.solve(p["alpha_1"], p["alpha_2"]) for p in REBUILD_POINTS]
    resolve_wall = time.perf_counter() - t0
    # both paths solve the same LMIs: the same optimal gamma to solver accuracy
    np.testing.assert_allclose([s.gamma for s in sols], [s.gamma for s in again], rtol=1e-4)
    record(
        wall / bare, None, "<=",
        "baseline for test_resolve_dpp: the same grid points, rebuilding the cvxpy problems for "
        "each point: wall / bare Clarabel",
        points=len(REBUILD_POINTS), solver_calls=calls,
        wall_per_point_s=wall / len(REBUILD_POINTS),
        build_per_point_s=float(np.mean(build_times)),
        slowdown_vs_resolve=wall / resolve_wall,
        limit="expression building and DPP canonicalisation on every point (first solve "
        "compiles the parametrised program)",
    )


def test_feasibility_resolve_dpp(benchmark: Any, builder: SampledHinfSynthesis, record: Any) -> None:
    prob = builder._p_free  # the feasibility problem of margin_at(gamma=None) (benchmark only)

    def run() -> tuple[list[float], list[float]]:
        margins, bare = [], []
        for p in POINTS:
            margins.append(builder.margin_at(p["alpha_1"], p["alpha_2"]))
            bare.append(float(prob.solver_stats.solve_time))
        return margins, bare

    outs, wall = _rounds(run, benchmark, ROUNDS)
    bare = float(np.mean([np.sum(b) for _, b in outs]))
    record(
        wall / bare, TARGET, "<=",
        "feasibility re-solve (margin_at: each bisection step of max_certifiable_alpha1), "
        "cvxpy DPP: wall / bare Clarabel",
        points=len(POINTS), wall_per_call_ms=1e3 * wall / len(POINTS),
        bare_per_call_ms=1e3 * bare / len(POINTS),
    )


def test_feasibility_direct_clarabel(
    benchmark: Any, builder: SampledHinfSynthesis, record: Any
) -> None:
    prob = builder._p_free
    reference = [builder.margin_at(p["alpha_1"], p["alpha_2"]) for p in POINTS]
    _, chain, _ = prob.get_problem_data("CLARABEL")
    solver = chain.solver

    def run() -> tuple[list[float], list[float]]:
        margins, bare = [], []
        for p in POINTS:
            builder.a1.value = p["alpha_1"] ** -2
            builder.a2.value = p["alpha_2"] ** -2
            data, _, _ = prob.get_problem_data("CLARABEL")  # DPP: parameters applied only
            sol = solver.solve_via_data(data, False, False, {})
            assert str(sol.status) == "Solved", sol.status
            margins.append(-float(sol.obj_val))  # maximise t == minimise -t (offset 0 here)
            bare.append(float(sol.solve_time))
        return margins, bare

    outs, wall = _rounds(run, benchmark, ROUNDS)
    np.testing.assert_allclose(outs[0][0], reference, rtol=0, atol=MARGIN_TOL)
    bare = float(np.mean([np.sum(b) for _, b in outs]))
    # Clarabel can keep its solver and update the data (cvxpy: warm_start=True), but only with
    # presolve and chordal decomposition off; measure what that costs on the same points
    no_chordal = {"presolve_enable": False, "chordal_decomposition_enable": False}
    bare_nc = 0.0
    for p in POINTS:
        builder.a1.value = p["alpha_1"] ** -2
        builder.a2.value = p["alpha_2"] ** -2
        data, _, _ = prob.get_problem_data("CLARABEL")
        sol = solver.solve_via_data(data, False, False, dict(no_chordal))
        assert str(sol.status) == "Solved", sol.status
        bare_nc += float(sol.solve_time)
    record(
        wall / bare, TARGET, "<=",
        "the same feasibility re-solve through get_problem_data + Clarabel's solve_via_data "
        "(no Problem.solve bookkeeping, no unpacking): wall / bare Clarabel",
        points=len(POINTS), wall_per_call_ms=1e3 * wall / len(POINTS),
        bare_per_call_ms=1e3 * bare / len(POINTS),
        solve_slowdown_without_chordal_decomposition=bare_nc / bare,
        note="Clarabel solver reuse (cvxpy warm_start=True -> DefaultSolver.update) requires "
        "presolve and chordal decomposition off; the slowdown of the bare solve without them is "
        "measured above, so solver reuse is not used",
    )
