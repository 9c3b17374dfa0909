"""Verified certification (issue 13): the cost of rigorous margins next to the float certificate.

Target: certifying a gain *with* the rigorous verification of every inequality
(:meth:`consensus_verify.certificate.Certificate.verify`: enclosed discretisation,
enclosed assembly, verified Cholesky, the Petersen residual bound) costs at most 3x
the float certification of the same gain.  Each row times both paths side by side in
the same run (interleaved rounds, so that the load of a shared machine hits both
alike); the ratio is verified wall / float wall.

Rows:

* ``test_fan_case_a`` / ``test_fan_case_b`` -- Fan et al., Theorems 1/2 as corrected:
  :func:`~consensus_verify.synthesis.sampled_hinf.certify` on 101 delays + S2 +
  Petersen (all delays) + eq. (16), for the robot gain of the case (solved once,
  not timed);
* ``test_arsal_observer`` -- Arsal et al. (2024), eq. (14): the solver-free
  certification of the observer gain ``L_ob``
  (:func:`~consensus_verify.synthesis.observer_consensus.bounded_real_certificate`:
  bounded-real analysis, Riccati, the (14) check);
* ``test_arsal_condition14_check_only`` -- a baseline row without a target: the bare
  (14) check (four 6x6/9x9 eigenvalue calls) against its verification; on matrices
  this small the verification's cost is numpy call overhead, so the ratio is large.

Every verified certificate must be proved (an assertion: a fast unproved result is not
a result).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from consensus_verify.synthesis.observer_consensus import (
    analyze_observer_gain,
    bounded_real_certificate,
    check_condition14,
)
from consensus_verify.synthesis.sampled_hinf import (
    SampledConsensusProblem,
    SampledHinfSynthesis,
    certify,
    synthesize,
)

TARGET = 3.0  # verified certification <= 3 x the float certification of the same gain
ROUNDS = 5
N_GRID = 101


def _side_by_side(
    benchmark: Any, float_path: Callable[[], Any], verified_path: Callable[[], Any], rounds: int
) -> tuple[float, float, Any]:
    """Interleaved rounds; the verified path under pytest-benchmark.  Returns (float mean, verified mean, last)."""
    float_times: list[float] = []
    outs: list[Any] = []

    def setup() -> None:  # pytest-benchmark runs it before every round, untimed
        t0 = time.perf_counter()
        float_path()
        float_times.append(time.perf_counter() - t0)

    def once() -> None:
        outs.append(verified_path())

    float_path()
    verified_path()  # warm-up (imports, caches)
    benchmark.pedantic(once, setup=setup, rounds=rounds, iterations=1, warmup_rounds=0)
    return float(np.mean(float_times)), float(benchmark.stats.stats.mean), outs[-1]


def _robot_problem(robot: dict[str, Any], case: str) -> SampledConsensusProblem:
    r = robot
    rng = (0.0, r["T"]) if case == "A" else (r["T"], 2 * r["T"])
    return SampledConsensusProblem.create(
        r["A"], r["B"], r["C"], r["G"], r["lam"], r["T"], rng, r["eta"], case=case  # type: ignore[arg-type]
    )


@pytest.fixture(scope="module")
def fan_gains(robot: dict[str, Any]) -> dict[str, tuple[SampledConsensusProblem, tuple[Any, ...]]]:
    pa = _robot_problem(robot, "A")
    sol = SampledHinfSynthesis(pa).solve(1.012, 0.97)
    pb = _robot_problem(robot, "B")
    res = synthesize(pb, alphas=(1.008, 0.95), n_grid=51)
    return {
        "A": (pa, (sol.K, sol.P, sol.gamma, sol.alpha_1, sol.alpha_2)),
        "B": (pb, (res.K, res.P, res.gamma, res.alpha_1, res.alpha_2)),
    }


def _fan_row(case: str, benchmark: Any, fan_gains: dict[str, Any], record: Any) -> None:
    prob, (K, P, g, a1, a2) = fan_gains[case]

    def float_path() -> Any:
        return certify(prob, K, P, g, a1, a2, n_grid=N_GRID)

    def verified_path() -> Any:
        c = certify(prob, K, P, g, a1, a2, n_grid=N_GRID)
        c.verify()
        return c

    f, v, cert = _side_by_side(benchmark, float_path, verified_path, ROUNDS)
    assert cert.valid and cert.proved, cert.unproved()
    items = cert.as_record()["inequalities"]
    mats = [i for i in items if i["kind"] == "matrix"]
    worst = min(mats, key=lambda i: i["float_margin"])
    record(
        v / f, TARGET, "<=",
        f"Fan et al. case {case}: certify ({N_GRID} delays, S2, Petersen, eq. (16)) with the rigorous "
        "verification of every inequality / the float certify of the same gain",
        float_ms=1e3 * f, verified_ms=1e3 * v, inequalities=len(items), proved=bool(cert.proved),
        smallest_float_margin=worst["float_margin"], its_verified_margin=worst["verified_margin"],
        smallest_margin_item=worst["name"], measured_under="shared 2-core machine (8 engineers' jobs)",
    )


@pytest.mark.paper("fan")
def test_fan_case_a(benchmark: Any, fan_gains: dict[str, Any], record: Any) -> None:
    _fan_row("A", benchmark, fan_gains, record)


@pytest.mark.paper("fan")
def test_fan_case_b(benchmark: Any, fan_gains: dict[str, Any], record: Any) -> None:
    _fan_row("B", benchmark, fan_gains, record)


@pytest.fixture(scope="module")
def arsal_data(auv: dict[str, Any]) -> tuple[Any, ...]:
    A, C, H, L = auv["A"], auv["C"], auv["H"], auv["L_ob"]
    an = analyze_observer_gain(A, C, H, L)
    return A, C, H, L, 0.5 * an.U_sup


@pytest.mark.paper("arsal2024")
def test_arsal_observer(benchmark: Any, arsal_data: tuple[Any, ...], record: Any) -> None:
    A, C, H, L, U = arsal_data

    def float_path() -> Any:
        return bounded_real_certificate(A, C, H, L, U)

    def verified_path() -> Any:
        d = bounded_real_certificate(A, C, H, L, U)
        d.certificate.verify()
        d.certificate.as_record()
        return d

    f, v, d = _side_by_side(benchmark, float_path, verified_path, 20)
    assert d.certificate.proved, d.certificate.unproved()
    record(
        v / f, TARGET, "<=",
        "Arsal et al. (2024) eq. (14): solver-free certification of L_ob (bounded-real analysis, "
        "Riccati, (14) check) with every inequality verified / the float certification",
        float_ms=1e3 * f, verified_ms=1e3 * v, measured_under="shared 2-core machine (8 engineers' jobs)",
    )


@pytest.mark.paper("arsal2024")
def test_arsal_condition14_check_only(benchmark: Any, arsal_data: tuple[Any, ...], record: Any) -> None:
    A, C, H, L, U = arsal_data
    d = bounded_real_certificate(A, C, H, L, U)

    def float_path() -> Any:
        return check_condition14(A, C, H, L, d.Gamma, d.Q, d.eps, U)

    def verified_path() -> Any:
        c = check_condition14(A, C, H, L, d.Gamma, d.Q, d.eps, U)
        c.as_record()
        return c

    f, v, c = _side_by_side(benchmark, float_path, verified_path, 50)
    assert c.proved
    record(
        v / f, None, "<=",
        "baseline: the bare (14) check (4 small eigenvalue calls) with / without its verification "
        "(per-call numpy overhead of the enclosure arithmetic dominates at this size)",
        float_ms=1e3 * f, verified_ms=1e3 * v,
    )
