"""Run the reproduction with one BLAS thread (workaround; see the module docstring).

The reproduction does thousands of tiny dense operations (5x5 ``expm``, 20x20
``eigh``, cvxpy canonicalisation).  With OpenBLAS's default thread pool on a
2-core machine shared with other processes, each such call pays thread
wake-up/contention costs: measured here, :func:`consensus_verify.synthesis.
sampled_hinf.certify` on the robot took 7.2 s with the default pool and 0.29 s
with one thread (load average ~10).  ``noxfile.py`` and ``tests/conftest.py``
set ``OPENBLAS_NUM_THREADS=1`` *before* numpy is imported; the plain
``consensus-verify`` command does not, and by the time ``reproduce.py`` runs,
numpy is loaded, so the environment variable no longer helps.  OpenBLAS has a
runtime setter, which :func:`single_thread_blas` calls through ``ctypes`` for
every OpenBLAS copy mapped into the process (numpy's and scipy's wheels bundle
one each) and restores afterwards.  Anything unexpected (another BLAS, no
``/proc``) makes it a no-op: the results do not depend on the thread count,
only the run time does.
"""

from __future__ import annotations

import contextlib
import ctypes
import re
from collections.abc import Callable, Iterator

# (getter, setter) symbol pairs of OpenBLAS's C interface: scipy-openblas ILP64 (numpy),
# scipy-openblas LP64 (scipy), plain OpenBLAS.
_SYMBOLS = (
    ("scipy_openblas_get_num_threads64_", "scipy_openblas_set_num_threads64_"),
    ("scipy_openblas_get_num_threads", "scipy_openblas_set_num_threads"),
    ("openblas_get_num_threads", "openblas_set_num_threads"),
)


def _openblas_paths() -> list[str]:
    try:
        with open("/proc/self/maps", encoding="utf-8") as fh:
            maps = fh.read()
    except OSError:
        return []
    return sorted(set(re.findall(r"(/\S*openblas\S*\.so[\w.\-]*)", maps)))


@contextlib.contextmanager
def single_thread_blas() -> Iterator[int]:
    """Set every loaded OpenBLAS to one thread inside the block; yields how many were set."""
    restore: list[tuple[Callable[[int], None], int]] = []
    for path in _openblas_paths():
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for get_name, set_name in _SYMBOLS:
            getter = getattr(lib, get_name, None)
            setter = getattr(lib, set_name, None)
            if getter is None or setter is None:
                continue
            getter.restype = ctypes.c_int
            setter.argtypes = [ctypes.c_int]
            before = int(getter())
            setter(1)
            restore.append((setter, before))
            break
    try:
        yield len(restore)
    finally:
        for setter, before in restore:
            setter(before)
