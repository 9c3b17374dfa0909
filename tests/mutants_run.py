"""Mutation testing of the numerical library with mutmut 3 (``nox -s mutants``).

Usage (from the repository root, in an environment with the package, its test extras and
mutmut installed -- the nox session provides one)::

    python tests/mutants_run.py [--quick] [--group NAME ...] [--jobs N] [--resume] [--report-only]

For every group of ``tests/mutants.toml`` (a library module or package and the test files
that guard it) the script

1. copies ``src/``, ``tests/`` and ``pyproject.toml`` into ``.cache/mutants/<group>/`` (a
   snapshot: mutmut writes its mutated tree there, never into the working tree, so other
   work in the repository is not disturbed and does not disturb the run);
2. writes mutmut's configuration (``setup.cfg``, section ``[mutmut]``) for the group: only the
   group's source files are mutated, only its test files are run, pytest runs with the
   ``mutants`` hypothesis profile (derandomized: a mutant is killed or not, the same every run);
3. runs ``mutmut run`` (mutmut first records which test reaches which function and then runs
   only those tests against each mutant of that function);
4. reads the results, marks the survivors listed in ``tests/mutants_equivalent.toml`` as
   equivalent (with their reason), and writes ``reports/mutants.json`` (per group and file:
   killed, survived, timeouts, no tests, equivalent, the kill rate, every survivor with its diff)
   and ``reports/mutants.html``.  Groups not run this time keep their earlier entry (marked with
   its commit and date), so per-module runs accumulate into one page.

The kill rate is ``(killed + timeout) / (mutants - equivalent)``: a mutant that makes the tests
hang past the timeout is detected, a mutant that no test reaches ("no tests") counts as
surviving.  ``--quick`` runs the groups marked ``quick`` (the certificate module: a few minutes),
the CI subset; without it every group runs (hours on 2 shared cores: the nightly/bench run).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import hashlib
import html
import json
import math
import os
import shutil
import subprocess
import sys
import time
import tomllib
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "tests" / "mutants.toml"
EQUIVALENT = ROOT / "tests" / "mutants_equivalent.toml"
# The last measurement of every group, committed (``--record``): the base that a partial run
# (CI's ``--quick``) updates, and what the performance page shows before any run here.
RECORD = ROOT / "tests" / "mutants_record.json"
WORK = ROOT / ".cache" / "mutants"
DETECTED = {"killed", "timeout", "caught by type check", "segfault"}
_IGNORE = shutil.ignore_patterns(
    "__pycache__", "*.pyc", ".hypothesis", ".pytest_cache", "*.egg-info"
)

# mutmut's exit-code classification (mutmut.stats.status_by_exit_code, 3.10), repeated here
# so the report can be rebuilt without importing mutmut
_STATUS = {
    1: "killed", 3: "killed", 0: "survived", 5: "no tests", 2: "interrupted", None: "not checked",
    33: "no tests", 34: "skipped", 35: "suspicious", 36: "timeout", 37: "caught by type check",
    -24: "timeout", 24: "timeout", 152: "timeout", 255: "timeout", -11: "segfault", -9: "segfault",
}  # fmt: skip


def status_of(code: int | None) -> str:
    return _STATUS.get(code, "suspicious")


def load_config() -> dict[str, Any]:
    with CONFIG.open("rb") as f:
        cfg = tomllib.load(f)
    if not cfg.get("group"):
        raise SystemExit(f"{CONFIG}: no [group.*] tables")
    return cfg


def load_equivalents() -> list[dict[str, str]]:
    if not EQUIVALENT.is_file():
        return []
    with EQUIVALENT.open("rb") as f:
        entries = tomllib.load(f).get("equivalent", [])
    for e in entries:
        missing = {"group", "function", "original", "mutated", "reason"} - set(e)
        if missing:
            raise SystemExit(f"{EQUIVALENT}: entry {e} lacks {sorted(missing)}")
    return entries


def _git(*args: str) -> str:
    try:
        return subprocess.run(
            ["git", *args], cwd=ROOT, capture_output=True, text=True, check=True
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return ""


def _setup_cfg(files: list[str], tests: list[str], tool: dict[str, Any]) -> str:
    lines = ["[mutmut]", "source_paths = src", "only_mutate ="]
    lines += [f"    {f}" for f in files]
    lines += ["pytest_add_cli_args ="]
    lines += [f"    {a}" for a in ("--hypothesis-profile=mutants", "-p", "no:cacheprovider", "-q")]
    lines += ["pytest_add_cli_args_test_selection ="]
    lines += [f"    {t}" for t in tests]
    lines += [
        f"timeout_multiplier = {float(tool.get('timeout_multiplier', 5.0))}",
        f"timeout_constant = {float(tool.get('timeout_constant', 10.0))}",
        "use_git_change_detection = false",
        "",
    ]
    return "\n".join(lines)


def source_digest(group: dict[str, Any]) -> str:
    """SHA-256 over the group's source files (paths and bytes): a snapshot made from other
    sources has other mutants, so it cannot be resumed or sampled."""
    h = hashlib.sha256()
    for p in sorted(q for pattern in group["source"] for q in ROOT.glob(pattern)):
        h.update(str(p.relative_to(ROOT)).encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()


def prepare(name: str, group: dict[str, Any], tool: dict[str, Any], resume: bool) -> Path:
    """Snapshot the tree into .cache/mutants/<name> with the group's mutmut configuration.

    With ``resume`` an earlier snapshot is kept (its mutants and mutmut's results) unless the
    group's sources changed since it was made; the tests are always the newest."""
    work = WORK / name
    digest = source_digest(group)
    stamp = work / "source.sha256"
    if work.exists() and resume and (not stamp.is_file() or stamp.read_text().strip() != digest):
        print(
            f"   {name}: the sources changed since the snapshot was made (or it is unstamped); starting afresh"
        )
        resume = False
    if work.exists() and not resume:
        shutil.rmtree(work)
    work.mkdir(parents=True, exist_ok=True)
    if not (work / "src").exists():  # on --resume the mutated sources (and mutant names) stay
        shutil.copytree(ROOT / "src", work / "src", ignore=_IGNORE)
    shutil.copytree(
        ROOT / "tests", work / "tests", ignore=_IGNORE, dirs_exist_ok=True
    )  # newest tests
    shutil.copy2(ROOT / "pyproject.toml", work / "pyproject.toml")
    files = sorted(
        str(p.relative_to(work))
        for pattern in group["source"]
        for p in work.glob(pattern)
        if p.name != "__init__.py" or p.stat().st_size > 200  # skip re-export-only __init__
    )
    if not files:
        raise SystemExit(f"group {name}: no source file matches {group['source']}")
    tests = [t for t in group["tests"] if (work / t).is_file()]
    if not tests:
        raise SystemExit(f"group {name}: none of the test files {group['tests']} exists")
    (work / "setup.cfg").write_text(_setup_cfg(files, tests, tool), encoding="utf-8")
    stamp.write_text(digest + "\n", encoding="utf-8")
    return work


_NO_MUTANT = "__consensus_verify_generate_only__"


def generate(work: Path) -> None:
    """Generate the group's mutants and mutmut's test-to-function stats without running any
    mutant (so that a sample can be drawn from all of them).

    mutmut has no such command: ``mutmut run <pattern>`` generates the mutants and collects the
    stats first, then stops because the pattern matches no mutant.  Success is judged by the
    files it leaves (the mutants' meta files and ``mutmut-stats.json``), not its exit code."""
    run_mutmut(work, 1, [_NO_MUTANT], quiet=True)
    if not all_mutants(work) or not (work / "mutants" / "mutmut-stats.json").is_file():
        raise SystemExit(f"mutant generation in {work} failed; see {work / 'mutmut.log'}")


def all_mutants(work: Path) -> list[str]:
    """Every mutant generated in an earlier (possibly interrupted) run of this work dir.

    A sample is drawn from all of them (not only the unchecked ones, which mutmut reaches in
    file order), so that it estimates the kill rate of the whole group; mutmut re-runs the
    sampled ones with the current tests."""
    out = []
    for meta in sorted((work / "mutants").glob("src/**/*.py.meta")):
        data = json.loads(meta.read_text(encoding="utf-8"))
        out += sorted(data.get("exit_code_by_key", {}))
    return out


def run_mutmut(work: Path, jobs: int, names: list[str] | None = None, quiet: bool = False) -> float:
    env = dict(os.environ)
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        env[var] = "1"
    env.setdefault("MPLBACKEND", "Agg")
    t0 = time.monotonic()
    log = work / "mutmut.log"  # mutmut's progress output (one spinner line per mutant)
    with log.open("w", encoding="utf-8") as out:
        proc = subprocess.run(
            [sys.executable, "-m", "mutmut", "run", "--max-children", str(jobs), *(names or [])],
            cwd=work, env=env, stdout=out, stderr=subprocess.STDOUT,
        )  # fmt: skip
    if proc.returncode != 0 and not quiet:
        tail = log.read_text(encoding="utf-8", errors="replace")[-3000:]
        print(
            f"mutmut run in {work} exited with {proc.returncode}; end of {log}:\n{tail}",
            file=sys.stderr,
        )
    return time.monotonic() - t0


def _function_of(mutant: str, module: str) -> str:
    rest = mutant[len(module) + 1 :] if mutant.startswith(module + ".") else mutant
    rest = rest.rsplit("__mutmut_", 1)[0]
    if rest.startswith("xǁ"):
        return ".".join(x for x in rest[2:].split("ǁ") if x)
    return rest[2:] if rest.startswith("x_") else rest


def _diff(work: Path, mutant: str) -> str:
    """The mutant's diff, from mutmut's own function in-process (fast), else ``mutmut show``."""
    try:
        from mutmut import configuration
        from mutmut.mutation.diff_apply import get_diff_for_mutant

        old = Path.cwd()
        os.chdir(work)
        try:
            configuration.reset_config()
            return str(get_diff_for_mutant(mutant)).strip()
        finally:
            os.chdir(old)
    except Exception:  # noqa: BLE001 - an internal API that may move: fall back to the CLI
        proc = subprocess.run(
            [sys.executable, "-m", "mutmut", "show", mutant],
            cwd=work,
            capture_output=True,
            text=True,
        )
        return "\n".join(proc.stdout.splitlines()[1:]).strip()


def _changed(diff: str) -> tuple[str, str]:
    minus = [
        ln[1:].strip()
        for ln in diff.splitlines()
        if ln.startswith("-") and not ln.startswith("---")
    ]
    plus = [
        ln[1:].strip()
        for ln in diff.splitlines()
        if ln.startswith("+") and not ln.startswith("+++")
    ]
    return " ".join(minus), " ".join(plus)


def _norm(s: str) -> str:
    return "".join(s.split())


def collect(name: str, work: Path, equivalents: list[dict[str, str]]) -> dict[str, Any]:
    """Per file and in total: counts, kill rate, survivors with their diffs.

    If the last run was a sample (``sample.json`` in the work dir), only the sampled mutants
    are counted: the estimate is then over a seeded uniform sample of the group's mutants."""
    mutants_src = work / "mutants"
    sample_file = work / "sample.json"
    only = (
        set(json.loads(sample_file.read_text(encoding="utf-8"))["mutants"])
        if sample_file.is_file()
        else None
    )
    eq = [e for e in equivalents if e["group"] == name]
    files: dict[str, Any] = {}
    for meta in sorted(mutants_src.glob("src/**/*.py.meta")):
        rel = str(meta.relative_to(mutants_src))[: -len(".meta")]
        module = rel[len("src/") : -len(".py")].replace("/", ".")
        data = json.loads(meta.read_text(encoding="utf-8"))
        counts: dict[str, int] = {}
        survivors, equivalent = [], []
        for mutant, code in sorted(data.get("exit_code_by_key", {}).items()):
            if only is not None and mutant not in only:
                continue
            st = status_of(code)
            if st in ("survived", "no tests", "suspicious"):
                diff = _diff(work, mutant)
                func = _function_of(mutant, module)
                orig, mut = _changed(diff)
                hit = next(
                    (e for e in eq if e["function"] == func and _norm(e["original"]) == _norm(orig)
                     and _norm(e["mutated"]) == _norm(mut)),
                    None,
                )  # fmt: skip
                rec = {"mutant": mutant, "function": func, "status": st, "diff": diff}
                if hit is not None:
                    st = "equivalent"
                    equivalent.append({**rec, "reason": hit["reason"]})
                else:
                    survivors.append(rec)
            counts[st] = counts.get(st, 0) + 1
        files[rel] = _summarise(counts) | {"survivors": survivors, "equivalent": equivalent}
    total: dict[str, int] = {}
    for f in files.values():
        for k, v in f["counts"].items():
            total[k] = total.get(k, 0) + v
    return _summarise(total) | {"files": files}


def _sample_info(work: Path) -> dict[str, int] | None:
    f = work / "sample.json"
    if not f.is_file():
        return None
    d = json.loads(f.read_text(encoding="utf-8"))
    return {"sampled": len(d["mutants"]), "of": int(d["of"]), "seed": int(d["seed"])}


def _summarise(counts: dict[str, int]) -> dict[str, Any]:
    n = sum(counts.values())
    eqv = counts.get("equivalent", 0)
    detected = sum(v for k, v in counts.items() if k in DETECTED)
    unchecked = (
        counts.get("not checked", 0) + counts.get("interrupted", 0) + counts.get("skipped", 0)
    )
    denom = n - eqv - unchecked
    return {
        "counts": dict(sorted(counts.items())),
        "mutants": n,
        "detected": detected,
        "kill_rate": detected / denom if denom > 0 else None,
        "complete": unchecked == 0,
    }


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson's 95 % score interval for a binomial proportion k/n (good at rates near 1,
    where the normal interval overshoots)."""
    if n <= 0:
        return (0.0, 1.0)
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (max(0.0, centre - half), min(1.0, centre + half))


def _judged(g: dict[str, Any]) -> int:
    """Mutants that count in a group's kill rate: run, and not equivalent."""
    c = g["counts"]
    skip = ("equivalent", "not checked", "interrupted", "skipped")
    return sum(v for k, v in c.items() if k not in skip)


def estimate(groups: dict[str, Any], names: list[str]) -> dict[str, Any] | None:
    """The kill rate over several groups, each weighted by its size.

    A group run whole contributes its exact rate; a sampled group its sample's rate, weighted
    by the number of mutants it has (``sample.of``), so that a 100-mutant sample of a
    1000-mutant module counts ten times a 100-mutant module run whole.  The 95 % interval is
    the normal approximation of the stratified estimate (variance sum w^2 p(1-p)/n over the
    sampled groups), clipped to [0, 1]; it is exact (zero width) when every group ran whole.
    None if a group has no result yet or its last run is incomplete (interrupted, or its results
    reset by mutmut because the tests changed afterwards)."""
    if any(
        n not in groups or groups[n].get("kill_rate") is None or not groups[n].get("complete")
        for n in names
    ):
        return None
    W = 0.0
    acc = 0.0
    var = 0.0
    for n in names:
        g = groups[n]
        smp = g.get("sample")
        w = float(smp["of"]) if smp else float(g["mutants"])
        p = float(g["kill_rate"])
        W += w
        acc += w * p
        if smp:
            var += w * w * p * (1 - p) / max(_judged(g), 1)
    rate = acc / W
    half = 1.96 * math.sqrt(var) / W
    return {
        "groups": names, "mutants": int(W), "kill_rate": rate,
        "interval": [max(0.0, rate - half), min(1.0, rate + half)],
        "sampled": [n for n in names if groups[n].get("sample")],
    }  # fmt: skip


def write_report(
    out: Path,
    groups: dict[str, Any],
    tool: str,
    targets: dict[str, Any] | None = None,
    record: bool = False,
    record_file: Path = RECORD,
) -> dict[str, Any]:
    """Write ``out/mutants.{json,html}``: ``groups`` (this run) merged over the earlier entries
    of ``out/mutants.json`` (else of ``record_file``), the targets estimated; with ``record``
    also copy the result to ``record_file``."""
    out.mkdir(parents=True, exist_ok=True)
    path = out / "mutants.json"
    old: dict[str, Any] = {}
    for base in (path, record_file):  # the last run here, else the committed record
        if base.is_file():
            try:
                old = json.loads(base.read_text(encoding="utf-8")).get("groups", {})
            except json.JSONDecodeError:
                continue
            break
    merged = {**old, **groups}
    total: dict[str, int] = {}
    for g in merged.values():
        for k, v in g["counts"].items():
            total[k] = total.get(k, 0) + v
    for g in merged.values():
        if g.get("sample") and g.get("kill_rate") is not None:
            g["interval"] = list(wilson(g["detected"], _judged(g)))
    areas = {}
    for area, spec in (targets or {}).items():
        est = estimate(merged, list(spec["groups"]))
        areas[area] = {"target": float(spec["target"]), "estimate": est,
                       "met": None if est is None else est["kill_rate"] >= float(spec["target"])}  # fmt: skip
    doc = {
        "tool": tool, "profile": "mutants", "overall": _summarise(total), "targets": areas,
        "groups": dict(sorted(merged.items())),
    }  # fmt: skip
    path.write_text(json.dumps(doc, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    (out / "mutants.html").write_text(render_html(doc), encoding="utf-8")
    print(f"wrote {path} and {out / 'mutants.html'}")
    if record:
        shutil.copy2(path, record_file)
        print(f"recorded it in {record_file} (commit it)")
    return doc


def _rate(x: float | None) -> str:
    return "--" if x is None else f"{100 * x:.1f} %"


def render_html(doc: dict[str, Any]) -> str:
    """A self-contained page: the kill rate per group and file, then every survivor's diff."""
    e = html.escape
    rows, details = [], []
    for gname, g in doc["groups"].items():
        for fname, f in g["files"].items():
            c = f["counts"]
            rows.append(
                f"<tr><td>{e(gname)}</td><td><code>{e(fname)}</code></td><td>{f['mutants']}</td>"
                f"<td>{c.get('killed', 0)}</td><td>{c.get('timeout', 0)}</td><td>{c.get('survived', 0)}</td>"
                f"<td>{c.get('no tests', 0)}</td><td>{c.get('equivalent', 0)}</td>"
                f"<td><b>{_rate(f['kill_rate'])}</b>{'' if f['complete'] else ' (incomplete)'}</td></tr>"
            )
            for s in f["survivors"]:
                details.append(
                    f"<h4><code>{e(s['mutant'])}</code> ({e(s['status'])})</h4><pre>{e(s['diff'])}</pre>"
                )
            for s in f["equivalent"]:
                details.append(
                    f"<h4><code>{e(s['mutant'])}</code> (equivalent: {e(s['reason'])})</h4><pre>{e(s['diff'])}</pre>"
                )
        rows.append(
            f"<tr class='group'><td colspan='8'>{e(gname)} total"
            + (
                f" (random sample of {g['sample']['sampled']} of {g['sample']['of']} mutants, seed {g['sample']['seed']})"
                if g.get("sample")
                else ""
            )
            + f" ({e(g.get('commit', ''))[:10]}, "
            f"{e(g.get('date', ''))}, {g.get('seconds', 0):.0f} s)</td><td><b>{_rate(g['kill_rate'])}</b>"
            + (
                f" [{_rate(g['interval'][0])}, {_rate(g['interval'][1])}]"
                if g.get("interval")
                else ""
            )
            + "</td></tr>"
        )
    trows = []
    for area, t in doc.get("targets", {}).items():
        est = t["estimate"]
        if est is None:
            trows.append(
                f"<tr><td>{e(area)}</td><td>{_rate(t['target'])}</td><td colspan='3'>a group has no complete result</td></tr>"
            )
            continue
        how = f"sampled: {', '.join(est['sampled'])}" if est["sampled"] else "every group run whole"
        trows.append(
            f"<tr><td>{e(area)}</td><td>&ge; {_rate(t['target'])}</td><td><b>{_rate(est['kill_rate'])}</b> "
            f"[{_rate(est['interval'][0])}, {_rate(est['interval'][1])}]</td>"
            f"<td>{'met' if t['met'] else 'NOT met'}</td><td>{est['mutants']} mutants; {e(how)}</td></tr>"
        )
    ttable = (
        "<h2>Targets</h2><table><tr><th>modules</th><th>target</th><th>kill rate [95 % interval]</th>"
        "<th>verdict</th><th>basis</th></tr>" + "".join(trows) + "</table>"
        "<p>Each group weighted by its number of mutants; a sampled group (a seeded uniform sample "
        "of its mutants, re-run with the current tests) by its sample's rate, with Wilson's interval "
        "per group and the stratified normal interval overall.</p>"
        if trows
        else ""
    )
    ov = doc["overall"]
    return (
        "<!doctype html><html><head><meta charset='utf-8'><title>Mutation testing</title>"
        "<style>body{font-family:sans-serif;max-width:70em;margin:2em auto}td,th{padding:2px 8px}"
        "tr.group{background:#eef}pre{background:#f6f6f6;padding:4px;overflow-x:auto}</style></head><body>"
        f"<h1>Mutation testing ({e(doc['tool'])})</h1>"
        f"<p>Pooled over the {ov['mutants']} mutants run: kill rate <b>{_rate(ov['kill_rate'])}</b> "
        "(not weighted by module size: the targets below are; kill rate = (killed + timeout) / "
        "(mutants - equivalent)); hypothesis profile "
        f"<code>{e(doc['profile'])}</code>. Regenerate with <code>nox -s mutants</code>.</p>"
        + ttable
        + "<h2>Per group and file</h2><table><tr><th>group</th><th>file</th><th>mutants</th><th>killed</th><th>timeout</th>"
        "<th>survived</th><th>no tests</th><th>equivalent</th><th>kill rate</th></tr>"
        + "".join(rows)
        + "</table><h2>Survivors and equivalent mutants</h2>"
        + "".join(details)
        + "</body></html>\n"
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--quick", action="store_true", help="only the groups marked quick (the CI subset)"
    )
    ap.add_argument("--group", action="append", default=[], help="run this group (repeatable)")
    ap.add_argument(
        "--jobs", type=int, default=1, help="mutmut --max-children (default 1: shared CPU)"
    )
    ap.add_argument(
        "--resume", action="store_true", help="keep .cache/mutants/<group> and mutmut's results"
    )
    ap.add_argument(
        "--report-only", action="store_true", help="only rebuild the report from earlier runs"
    )
    ap.add_argument(
        "--sample", type=int, default=0,
        help="run only a seeded uniform random sample of N of each group's mutants, re-run with "
        "the current tests (an estimate of the kill rate, with its 95 %% interval, when the whole "
        "run does not fit; implies --resume; marked in the report)",
    )  # fmt: skip
    ap.add_argument("--seed", type=int, default=0, help="seed of --sample")
    ap.add_argument("--out", type=Path, default=ROOT / "reports")
    ap.add_argument(
        "--record", action="store_true", help=f"also save the result as {RECORD.relative_to(ROOT)}"
    )
    ap.add_argument(
        "--fail-under", action="store_true",
        help="exit 1 if a group run now kills fewer than its `fail_under` (tests/mutants.toml): the CI guard",
    )  # fmt: skip
    args = ap.parse_args(argv)
    cfg = load_config()
    all_groups: dict[str, Any] = cfg["group"]
    unknown = [g for g in args.group if g not in all_groups]
    if unknown:
        ap.error(f"unknown group(s) {unknown}; known: {sorted(all_groups)}")
    if args.group:
        names = args.group
    elif args.quick:
        names = [g for g, v in all_groups.items() if v.get("quick")]
    else:
        names = list(all_groups)
    tool = cfg.get("tool", {})
    equivalents = load_equivalents()
    commit = _git("rev-parse", "HEAD") + (
        "-dirty" if _git("status", "--porcelain", "src", "tests") else ""
    )
    results: dict[str, Any] = {}
    sampled: dict[str, dict[str, int]] = {}
    for name in names:
        work = WORK / name
        seconds = 0.0
        if not args.report_only:
            work = prepare(name, all_groups[name], tool, args.resume or bool(args.sample))
            print(f"== mutants: group {name} in {work}", flush=True)
            names_to_run: list[str] | None = None
            (work / "sample.json").unlink(missing_ok=True)
            if args.sample:
                import random

                if not all_mutants(work):
                    print("   generating the mutants (none run yet)", flush=True)
                    generate(work)
                pend = all_mutants(work)
                names_to_run = sorted(
                    random.Random(args.seed).sample(pend, min(args.sample, len(pend)))
                )
                print(f"   sampling {len(names_to_run)} of {len(pend)} mutants (seed {args.seed})")
                (work / "sample.json").write_text(
                    json.dumps({"seed": args.seed, "of": len(pend), "mutants": names_to_run}),
                    encoding="utf-8",
                )
            seconds = run_mutmut(work, args.jobs, names_to_run)
            if names_to_run is not None:
                sampled[name] = {"sampled": len(names_to_run), "of": len(pend), "seed": args.seed}
            run_info = {"commit": commit, "date": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC"),
                        "seconds": seconds}  # fmt: skip
            (work / "run.json").write_text(json.dumps(run_info), encoding="utf-8")
        if not (work / "mutants").is_dir():
            print(f"group {name}: no mutmut results in {work}", file=sys.stderr)
            continue
        res = collect(name, work, equivalents)
        # the commit and date of the run that produced these results (not of this report)
        ran = (
            json.loads((work / "run.json").read_text(encoding="utf-8"))
            if (work / "run.json").is_file()
            else {}
        )
        if not ran:  # a run before run.json existed: when mutmut last wrote a result, no commit
            last = max(
                (m.stat().st_mtime for m in (work / "mutants").glob("src/**/*.py.meta")),
                default=None,
            )
            if last is not None:
                when = _dt.datetime.fromtimestamp(last, _dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
                ran = {"commit": "not recorded", "date": when}
        res |= {
            "commit": ran.get("commit", "unknown"), "date": ran.get("date", "unknown"),
            "seconds": ran.get("seconds", seconds), "tests": all_groups[name]["tests"],
            "patterns": all_groups[name]["source"], "quick": bool(all_groups[name].get("quick")),
            "sample": sampled.get(name) or _sample_info(work),
        }  # fmt: skip
        results[name] = res
        print(
            f"   {name}: {res['mutants']} mutants, kill rate {_rate(res['kill_rate'])} {res['counts']}"
        )
        for fname, f in res["files"].items():
            print(f"     {fname}: {_rate(f['kill_rate'])} {f['counts']}")
    tool_name = f"mutmut {cfg.get('tool', {}).get('mutmut', '?')}"
    write_report(args.out, results, tool_name, cfg.get("targets"), args.record)
    if args.fail_under:
        low = [
            f"{n}: kill rate {_rate(r['kill_rate'])} < {_rate(float(all_groups[n]['fail_under']))}"
            for n, r in results.items()
            if "fail_under" in all_groups[n]
            and (r["kill_rate"] or 0.0) < float(all_groups[n]["fail_under"])
        ]
        missing = [n for n in names if n not in results]
        for line in low + [f"{n}: no result" for n in missing]:
            print(f"mutants: FAILED {line}", file=sys.stderr)
        if low or missing:
            return 1
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
