"""Hypothesis profiles shared by the whole suite.

* ``dev``      -- quick local runs (default when no profile is selected);
* ``ci``       -- ``nox -s tests``: enough examples to catch regressions, the
                 whole session well under 15 minutes on 2 cores;
* ``thorough`` -- ``nox -s properties``: 10x the ``ci`` examples, for nightly runs;
* ``mutants``  -- ``nox -s mutants``: derandomized like ``ci`` (a mutant is killed or not,
                 the same on every run) with 20 examples, because every mutant re-runs the
                 tests that reach it; no example database (a mutant must not teach the next)
                 and no shrinking (the first failing example kills the mutant).

Select with ``pytest --hypothesis-profile=ci``.  Deadlines are disabled because
LMI solves and simulations have heavy-tailed run times on shared CI machines;
speed is measured in benchmarks, never in tests.
"""

from __future__ import annotations

import os

# One BLAS thread: the suite's many tiny matrix operations run ~3x slower with a threaded
# BLAS on a 2-core machine.  Must happen before numpy is first imported.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from hypothesis import HealthCheck, Phase, settings  # noqa: E402

_COMMON = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow])

settings.register_profile("dev", max_examples=20, **_COMMON)
# CI draws the same examples on every run of the same code (derandomize), so a red CI is
# reproducible; `thorough` (nightly) explores new random examples every run.
settings.register_profile("ci", max_examples=50, print_blob=True, derandomize=True, **_COMMON)
settings.register_profile("thorough", max_examples=500, print_blob=True, **_COMMON)
# no shrinking under `mutants`: a mutant is killed by the first failing example; shrinking it
# (seconds to minutes of re-runs) only made killed mutants run into mutmut's timeout
settings.register_profile(
    "mutants",
    max_examples=20,
    derandomize=True,
    database=None,
    phases=[Phase.explicit, Phase.reuse, Phase.generate],
    **_COMMON,
)
settings.load_profile("dev")
