"""Shared data and helpers of the benchmarks (pytest-benchmark; run with ``nox -s bench``).

Every benchmark times one path with pytest-benchmark and, in the same run, the
path it is compared with, then calls the :func:`record` fixture with the
**ratio** and its **target**.  These go into ``benchmark.extra_info`` (with the
package versions, the machine's load and the BLAS thread setting), hence into
the pytest-benchmark JSON that ``consensus-verify performance`` renders
(``ratio``, ``target``, ``comparison``, ``description``, ``versions`` are read
by :func:`consensus_verify.report.load_benchmarks`).  The ratios are also
printed at the end of the run.  Nothing here asserts a time: a missed target is
reported, not failed.  Correctness checks (same events, same margins, a
stabilising gain) *are* assertions -- a fast wrong answer is not a result.

Example data (the agents of the two papers) are the project notes'
reconstructions, built with :mod:`consensus_verify.plants`:
``/work/shared/notes/fan_reconstruction.md`` section G (robot: placeholder
parameters, the friction solved so that ``b = 16/15``; ``G`` is a guess) and
``arsal2024_reconstruction.md`` sections c, f, g (AUV; the trigger parameters
and initial conditions are the notes' guesses, the paper gives none).

Options (``nox -s bench -- --mc-runs 1000``): ``--mc-runs``, ``--mc-horizon``,
``--et-horizon``, ``--et-batch``, ``--et-max-n`` shrink the long benchmarks for a
smoke run; the defaults are the sizes the targets are stated for.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from consensus_verify.plants import (
    auv_double_integrator,
    differential_drive_robot,
    friction_for_yaw_damping,
)
from consensus_verify.provenance import versions


def pytest_collect_file(file_path: Any, parent: Any) -> Any:
    """Collect ``benchmarks/bench_*.py`` (the project's ``python_files`` are ``test_*.py``)."""
    if file_path.suffix != ".py" or not file_path.name.startswith("bench_"):
        return None
    if parent.session.isinitpath(file_path):
        return None  # named on the command line: pytest's python plugin collects it already
    return pytest.Module.from_parent(parent, path=file_path)


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("consensus_verify benchmarks")
    group.addoption(
        "--mc-runs", type=int, default=10_000,
        help="Monte Carlo runs of the networked benchmark (default 10000, the target's size)",
    )
    group.addoption(
        "--mc-horizon", type=float, default=300.0,
        help="horizon (s) of each Monte Carlo run (default 300, the target's size)",
    )
    group.addoption(
        "--et-horizon", type=float, default=20.0,
        help="horizon (s) of the six-AUV event-triggered run (default 20, the notes' run)",
    )
    group.addoption(
        "--et-batch", type=int, default=256,
        help="networks in the batched event-triggered benchmark (default 256, the target's size)",
    )
    group.addoption(
        "--et-max-n", type=int, default=1000,
        help="largest network of the event-triggered scaling benchmark (default 1000)",
    )


# ---------------------------------------------------------------------------------------------
# example data
# ---------------------------------------------------------------------------------------------

# the notes' placeholder parameters (section G); the friction c is solved from b = 16/15
_PHYS = {"M": 5.0, "I_v": 0.5, "I_w": 0.005, "r": 0.1, "l": 0.25}
_c = friction_for_yaw_damping(16 / 15, **_PHYS)
_robot = differential_drive_robot(**_PHYS, k=1.0, c=_c, disturbance="acceleration")
ROBOT: dict[str, Any] = {
    # x = [v, theta, omega], u = [u_l, u_r] (Fan et al., eqs. (32), (33); notes G)
    "A": _robot.A,
    "B": _robot.B,
    "C": _robot.C,
    "G": _robot.G,  # noise as disturbance accelerations of v and omega: a guess (notes G)
    "T": 0.01,
    "lam": 5.0,  # complete digraph of 5 robots: reduced Laplacian 5 I
    "eta": 0.9,  # loss 0.1 (Figs. 6 and 8)
    "adjacency": np.ones((5, 5)) - np.eye(5),
    # initial states of the paper (v, theta, omega per robot), rows = agents
    "x0": np.array([[1, 3, 2, 0, 5], [0, -2, 3, 1, 2], [0, 4, -1, 2, 3]], dtype=float).T,
    # the notes' certified case-A gain (section I); re-checked by the MS test in the benchmark
    "K": np.array([[0.107, -0.109, -0.061], [0.107, 0.109, 0.061]]),
    "noise_intensity": 1e-5,  # the notes' check computation (section G, caveats)
}

_I3 = np.eye(3)
_auv = auv_double_integrator(3)
AUV: dict[str, Any] = {
    # x = [position; velocity] (Arsal et al. (2024), Sec. 4; notes c)
    "A": _auv.A,
    "B": _auv.B,
    "H": _auv.H,
    "C": _auv.C,
    "K": np.hstack([0.21 * _I3, 0.491 * _I3]),
    "L_ob": np.vstack([0.9631 * _I3, 1.3280 * _I3]),
    "mu": 0.0869,
    "drag": 0.15,
    # the candidate graph G* of the notes (section b; a guess, not the paper's Fig. 1)
    "adjacency": np.array(
        [
            [0, 0, 0, 0, 0, 1],
            [1, 0, 1, 0, 0, 1],
            [0, 0, 0, 1, 0, 0],
            [0, 0, 0, 0, 1, 1],
            [0, 1, 0, 1, 0, 0],
            [1, 1, 0, 1, 1, 0],
        ],
        dtype=float,
    ),
    # trigger parameters: the notes' guesses (section g; the paper gives none)
    "pi": 1.0, "beta": 0.6, "nu": 0.5, "h0": 1.0,
    "seed": 1882,  # initial conditions of the notes' runs (section g)
}


def auv_drag(X: np.ndarray) -> np.ndarray:
    """phi(x) = -k v^3 on the velocities, vectorised over rows (Arsal et al. (2024), Sec. 4)."""
    v = X[:, 3:6]
    return -AUV["drag"] * v * v * v


def auv_initial(n_agents: int = 6, seed: int = AUV["seed"]) -> tuple[np.ndarray, np.ndarray]:
    """Positions U(-3, 3), velocities U(-0.5, 0.5); observers start at ``[y(0); 0]`` (notes g)."""
    rng = np.random.default_rng(seed)
    x0 = np.hstack([rng.uniform(-3, 3, (n_agents, 3)), rng.uniform(-0.5, 0.5, (n_agents, 3))])
    return x0, np.hstack([x0[:, :3], np.zeros((n_agents, 3))])


@pytest.fixture(scope="session")
def robot() -> dict[str, Any]:
    """The five-robot example of Fan et al. (notes G): plant, graph, rates, initial states, gain."""
    return ROBOT


@pytest.fixture(scope="session")
def auv() -> dict[str, Any]:
    """The six-AUV example of Arsal et al. (2024) (notes c, f, g), with ``phi`` and ``initial``."""
    return {**AUV, "phi": auv_drag, "initial": auv_initial}


# ---------------------------------------------------------------------------------------------
# recording ratios
# ---------------------------------------------------------------------------------------------

_SUMMARY: list[str] = []


def _environment() -> dict[str, Any]:
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    return {
        "versions": versions(),
        "cpu_count": os.cpu_count(),
        "load_average_1_5_15min": None if load is None else [round(x, 2) for x in load],
        "blas_threads": os.environ.get("OPENBLAS_NUM_THREADS", "unset"),
    }


@pytest.fixture
def record(benchmark: Any, request: pytest.FixtureRequest) -> Callable[..., None]:
    """``record(ratio, target, comparison, description, **extra)``: into extra_info, and printed.

    ``comparison`` is ``">="`` (the ratio must reach the target, e.g. a speed-up)
    or ``"<="`` (it must stay below, e.g. overhead or seconds).  ``target=None``
    marks a baseline row (shown for comparison, no target of its own).  Besides
    ``ratio``, ``target`` and ``comparison``, extra_info gets ``better``
    (``"higher"`` for ``">="``, ``"lower"`` for ``"<="``) and ``met`` (a boolean
    computed from the three; ``None`` for a baseline row), so that a script reads
    the verdict without re-deriving it.
    """

    def _record(
        ratio: float, target: float | None, comparison: str, description: str, **extra: Any
    ) -> None:
        if comparison not in (">=", "<="):
            raise ValueError(f"comparison must be '>=' or '<=', got {comparison!r}")
        info = benchmark.extra_info
        info.update(_environment())
        met = None if target is None else bool(ratio >= target if comparison == ">=" else ratio <= target)
        info.update(
            ratio=float(ratio), target=None if target is None else float(target),
            comparison=comparison, better="higher" if comparison == ">=" else "lower", met=met,
            description=description,
        )
        info.update(extra)
        if target is None:  # a baseline row: its ratio is shown, it has no target of its own
            line = f"{request.node.name}: ratio {ratio:.4g} (baseline, no target)"
        else:
            meets = ratio >= target if comparison == ">=" else ratio <= target
            line = (
                f"{request.node.name}: ratio {ratio:.4g} (target {comparison} {target:g}) "
                f"{'meets the target' if meets else 'MISSES the target'}"
            )
        _SUMMARY.append(line)
        print("\n" + line)

    return _record


def pytest_terminal_summary(terminalreporter: Any) -> None:
    if _SUMMARY:
        terminalreporter.section("ratios against targets (consensus_verify benchmarks)")
        for line in _SUMMARY:
            terminalreporter.write_line(line)
