"""Provenance: everything needed to tell which code, data and machine produced a report.

A reproduction is only worth something if it can be re-run and compared.  The
:class:`Provenance` of a run records

* the source: the git commit (``git rev-parse HEAD``) and whether the working
  tree had uncommitted changes (``git status --porcelain``) -- a *dirty* tree means
  the commit alone does not identify the code;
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

__all__ = ["TRACKED_DISTRIBUTIONS", "GitState", "Provenance", "git_state", "versions", "collect"]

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
    not a git work tree or git is not installed; the reason is in ``note``.
    """

    commit: str
    dirty: bool | None
    note: str = ""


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

    Never raises: outside a git work tree (e.g. an unpacked sdist) the commit is
    ``"unknown"`` and ``note`` says why, so a report can still be written.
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
        status = _git(root, "status", "--porcelain", "--untracked-files=no")
    except (subprocess.CalledProcessError, subprocess.TimeoutExpired) as exc:
        return GitState(commit, None, f"git status failed: {exc}")
    return GitState(commit, bool(status.strip()))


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
    )
