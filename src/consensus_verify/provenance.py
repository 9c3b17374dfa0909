"""Provenance: everything needed to tell which code, data and machine produced a report.

A reproduction is only worth something if it can be re-run and compared.  The
:class:`Provenance` of a run records

* the source: the git commit (``git rev-parse HEAD``) and whether the working
  tree had uncommitted changes (``git status --porcelain``): a modified tracked file
  anywhere, or an untracked (not ignored) file under ``src/``, ``reproductions/`` or
  ``tests/`` (a new reproduction that is not committed yet) -- a *dirty* tree means
  the commit alone does not identify the code;
* the environment: the SHA-256 of the lock file (``requirements.lock``) and whether
  the installed versions are the locked ones (``lock_mismatches`` lists the others),
  so a report regenerated later with other versions says so;
* when: the UTC start time and the wall time of the run;
* randomness: the base seed and every derived seed the reproduction asked for
  (see :meth:`consensus_verify.runner.Context.seed`);
* the software: Python and the versions of the numerical stack (numpy, scipy,
  cvxpy, clarabel, scs, control, hypothesis, matplotlib, ...), read from the
  installed distributions' metadata (so they are what actually ran);
* the machine: platform string, processor and CPU count.

>>> prov = collect(".", base_seed=0)            # doctest: +SKIP
>>> prov.versions["numpy"]                       # doctest: +SKIP
'2.1.3'
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
import subprocess
import sys
from dataclasses import asdict, dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any

__all__ = [
    "DIRTY_UNTRACKED_DIRS",
    "LOCK_FILE",
    "TRACKED_DISTRIBUTIONS",
    "GitState",
    "LockState",
    "Provenance",
    "collect",
    "git_state",
    "lock_state",
    "read_lock",
    "versions",
]

#: Folders in which an untracked (and not git-ignored) file makes the tree dirty: code, a
#: reproduction or a test that is not in the commit changes what the commit would produce.
DIRTY_UNTRACKED_DIRS: tuple[str, ...] = ("src", "reproductions", "tests")

#: The lock file (relative to the repository root) every nox session installs from.
LOCK_FILE = "requirements.lock"

#: Distributions whose versions every report shows (display name -> distribution name).
TRACKED_DISTRIBUTIONS: dict[str, str] = {
    "consensus_verify": "consensus_verify",
    "numpy": "numpy",
    "scipy": "scipy",
    "cvxpy": "cvxpy",
    "clarabel": "clarabel",
    "scs": "scs",
    "control": "control",
    "hypothesis": "hypothesis",
    "matplotlib": "matplotlib",
    "networkx": "networkx",
    "jinja2": "jinja2",
    "pytest": "pytest",
}


@dataclass(frozen=True)
class GitState:
    """The commit of a work tree and whether it had uncommitted changes.

    ``commit`` is ``"unknown"`` (and ``dirty`` is ``None``) when the directory is
    not a git work tree or git is not installed; the reason is in ``note``.  A dirty
    tree's ``note`` says why (modified tracked files, untracked files under
    :data:`DIRTY_UNTRACKED_DIRS`); ``untracked`` lists the latter.
    """

    commit: str
    dirty: bool | None
    note: str = ""
    modified: tuple[str, ...] = ()
    untracked: tuple[str, ...] = ()


@dataclass(frozen=True)
class LockState:
    """The lock file of a repository and how the running environment compares to it.

    ``sha256`` is ``None`` when there is no lock file.  ``mismatches`` maps each locked
    distribution (applicable to this interpreter and platform) whose installed version
    differs to ``"locked X, installed Y"`` (or ``"locked X, not installed"``); empty means
    the environment is the locked one (packages outside the lock are not checked).
    """

    path: str
    sha256: str | None
    pins: int = 0
    mismatches: dict[str, str] = field(default_factory=dict)


@dataclass
class Provenance:
    """Where a report came from (serialised to ``provenance.json``)."""

    commit: str
    dirty: bool | None
    git_note: str
    date: str
    base_seed: int
    seeds: dict[str, int] = field(default_factory=dict)
    versions: dict[str, str] = field(default_factory=dict)
    python: str = ""
    platform: str = ""
    processor: str = ""
    cpu_count: int | None = None
    wall_time: float | None = None
    command: str = ""
    quick: bool = False
    hypothesis_profile: str | None = None
    untracked: list[str] = field(default_factory=list)
    lock_file: str = ""
    lock_sha256: str | None = None
    lock_mismatches: dict[str, str] = field(default_factory=dict)
    log_file: str = ""  # the run's log beside the report (set by the runner), "" if none

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)

    def write_json(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps(self.as_dict(), indent=2), encoding="utf-8")

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Provenance:
        """Rebuild a :class:`Provenance` from :meth:`as_dict` output (unknown keys are ignored)."""
        known = {f for f in cls.__dataclass_fields__}
        return cls(**{k: v for k, v in data.items() if k in known})


def _git(root: Path, *args: str) -> str:
    result = subprocess.run(
        ["git", *args], cwd=root, capture_output=True, text=True, timeout=30, check=True
    )
    return result.stdout


def git_state(root: str | Path) -> GitState:
    """The HEAD commit of the git work tree at ``root`` and whether it is dirty.

    Dirty means a tracked file differs from the commit (anywhere in the tree) or an
    untracked, not git-ignored file lies under one of :data:`DIRTY_UNTRACKED_DIRS`
    (untracked files elsewhere, e.g. a scratch file at the root, do not change what the
    suite computes).  Never raises: outside a git work tree (e.g. an unpacked sdist) the
    commit is ``"unknown"`` and ``note`` says why, so a report can still be written.
    """
    root = Path(root)
    try:
        commit = _git(root, "rev-parse", "HEAD").strip()
    except FileNotFoundError:
        return GitState("unknown", None, "git is not installed")
    except (subprocess.CalledProcessError, subprocess.TimeoutExpired) as exc:
        err = getattr(exc, "stderr", "") or ""
        return GitState("unknown", None, f"not a git work tree ({err.strip() or exc})")
    try:
        top = Path(_git(root, "rev-parse", "--show-toplevel").strip())
        status = _git(top, "status", "--porcelain", "--untracked-files=all", "-z")
    except (subprocess.CalledProcessError, subprocess.TimeoutExpired) as exc:
        return GitState(commit, None, f"git status failed: {exc}")
    modified: list[str] = []
    untracked: list[str] = []
    entries = status.split("\0")
    i = 0
    while i < len(entries):
        entry = entries[i]
        i += 1
        if len(entry) < 4:
            continue
        code, path = entry[:2], entry[3:]
        if code[0] in "RC":  # a rename/copy is followed by its source path
            i += 1
        if code == "??":
            if path.split("/", 1)[0] in DIRTY_UNTRACKED_DIRS:
                untracked.append(path)
        elif code != "!!":
            modified.append(path)
    reasons = []
    if modified:
        reasons.append(f"{len(modified)} modified tracked file(s)")
    if untracked:
        where = ", ".join(f"{d}/" for d in DIRTY_UNTRACKED_DIRS)
        reasons.append(f"{len(untracked)} untracked file(s) under {where}")
    return GitState(
        commit,
        bool(modified or untracked),
        "; ".join(reasons),
        tuple(sorted(modified)),
        tuple(sorted(untracked)),
    )


def read_lock(path: str | Path) -> dict[str, tuple[str, str]]:
    """The pins of a pip-style lock file: normalised name -> (version, environment marker).

    Reads ``name==version [; marker]`` lines (as ``uv pip compile`` writes them);
    ``--hash`` continuation lines, comments and options are skipped.  A name pinned
    twice under different markers keeps every entry (``name``, ``name#2``, ...).
    """
    pins: dict[str, tuple[str, str]] = {}
    for raw in Path(path).read_text(encoding="utf-8").splitlines():
        line = raw.split(" #", 1)[0].strip().rstrip("\\").strip()
        if not line or line.startswith(("#", "-")):
            continue
        req, _, marker = line.partition(";")
        name, sep, version = req.partition("==")
        if not sep:
            continue
        key = _normalise(name.split("[", 1)[0])
        slot, n = key, 1
        while slot in pins:
            n += 1
            slot = f"{key}#{n}"
        pins[slot] = (version.strip(), marker.strip())
    return pins


def _normalise(name: str) -> str:
    import re

    return re.sub(r"[-_.]+", "-", name.strip()).lower()


def _marker_applies(marker: str) -> bool:
    if not marker:
        return True
    try:
        from packaging.markers import Marker
    except ImportError:  # pragma: no cover - packaging comes with pytest
        return True
    try:
        return bool(Marker(marker).evaluate())
    except Exception:  # an unparsable marker: do not guess, check the pin
        return True


def lock_state(root: str | Path, lock_file: str = LOCK_FILE) -> LockState:
    """Hash the lock file under ``root`` and compare its pins with the installed versions."""
    import hashlib

    path = Path(root) / lock_file
    if not path.is_file():
        return LockState(lock_file, None)
    sha = hashlib.sha256(path.read_bytes()).hexdigest()
    pins = read_lock(path)
    mismatches: dict[str, str] = {}
    applicable = 0
    for slot, (version, marker) in pins.items():
        if not _marker_applies(marker):
            continue
        applicable += 1
        name = slot.split("#", 1)[0]
        try:
            installed = metadata.version(name)
        except metadata.PackageNotFoundError:
            mismatches[name] = f"locked {version}, not installed"
            continue
        if _normalise_version(installed) != _normalise_version(version):
            mismatches[name] = f"locked {version}, installed {installed}"
    return LockState(lock_file, sha, applicable, dict(sorted(mismatches.items())))


def _normalise_version(version: str) -> str:
    try:
        from packaging.version import Version

        return str(Version(version))
    except Exception:
        return version.strip()


def versions(distributions: dict[str, str] | None = None) -> dict[str, str]:
    """Installed versions of ``distributions`` (display name -> distribution name).

    A distribution that is not installed is reported as ``"not installed"``
    rather than omitted, so its absence is visible in the report.
    """
    dists = TRACKED_DISTRIBUTIONS if distributions is None else distributions
    out = {"python": platform.python_version()}
    for name, dist in dists.items():
        try:
            out[name] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def _command_line() -> str:
    if not sys.argv:
        return ""
    prog = Path(sys.argv[0]).name
    if prog == "__main__.py":
        prog = "python -m consensus_verify"
    return " ".join([prog, *sys.argv[1:]])


def collect(
    root: str | Path,
    *,
    base_seed: int,
    seeds: dict[str, int] | None = None,
    wall_time: float | None = None,
    quick: bool = False,
    hypothesis_profile: str | None = None,
    started: _dt.datetime | None = None,
) -> Provenance:
    """Gather the provenance of a run over the repository at ``root``.

    ``started`` is the run's start time (default: now, in UTC); ``wall_time`` is
    the run's duration in seconds, if known.
    """
    git = git_state(root)
    lock = lock_state(root)
    start = started or _dt.datetime.now(_dt.UTC)
    return Provenance(
        commit=git.commit,
        dirty=git.dirty,
        git_note=git.note,
        date=start.astimezone(_dt.UTC).isoformat(timespec="seconds"),
        base_seed=int(base_seed),
        seeds=dict(seeds or {}),
        versions=versions(),
        python=f"{platform.python_implementation()} {platform.python_version()}",
        platform=platform.platform(),
        processor=platform.processor() or platform.machine(),
        cpu_count=os.cpu_count(),
        wall_time=wall_time,
        command=_command_line(),
        quick=quick,
        hypothesis_profile=hypothesis_profile,
        untracked=list(git.untracked),
        lock_file=lock.path,
        lock_sha256=lock.sha256,
        lock_mismatches=lock.mismatches,
    )
