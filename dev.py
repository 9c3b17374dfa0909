#!/usr/bin/env python3
"""Quick start and developer entry point (standard library only).

    python3 dev.py reproduce [ARGS]   regenerate every report      (nox -s reproduce -- ARGS)
    python3 dev.py tests [ARGS]       run the test suite           (nox -s tests -- ARGS)
    python3 dev.py cli [ARGS]         the consensus-verify command (.venv/bin/consensus-verify)
    python3 dev.py nox [ARGS]         any nox session, e.g. ``python3 dev.py nox -s lint typecheck``
    python3 dev.py env                only build the tools environment .venv
    python3 dev.py lock               regenerate requirements.lock (nox -s lock)

Works with any CPython 3.11+, including a Debian/Ubuntu system Python that refuses
``pip install`` outside a virtual environment (PEP 668, "externally-managed-environment"):
nothing is installed outside the repository.  The first command builds ``.venv``:

1. ``python3 -m venv .venv``; where the interpreter has no ``ensurepip`` (Debian without the
   python3-venv package), ``python3 -m venv --without-pip .venv`` and the interpreter's own pip
   (``pip --python .venv/bin/python``), or a ``uv`` found on PATH;
2. uv, pinned and hash-checked from ``requirements.lock``;
3. every pinned version of ``requirements.lock`` (hash-checked) and the package itself
   (editable), so ``.venv/bin/consensus-verify`` and ``.venv/bin/nox`` work.

It is rebuilt when the lock, ``pyproject.toml`` or the interpreter change.  Every nox session
then makes its own environment from the same lock (uv's cache makes that quick).  uv never
downloads a Python build (``UV_PYTHON_DOWNLOADS=never``): the sessions use this interpreter.
"""

import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.abspath(__file__))
VENV = os.path.join(ROOT, ".venv")
LOCK = os.path.join(ROOT, "requirements.lock")
PYPROJECT = os.path.join(ROOT, "pyproject.toml")
STAMP = os.path.join(VENV, "consensus-verify-dev.json")
BIN = os.path.join(VENV, "Scripts" if os.name == "nt" else "bin")
MIN_PYTHON = (3, 11)

USAGE = __doc__.split("\n\n")[1]


def say(message):
    print("dev.py: " + message, file=sys.stderr, flush=True)


def fail(message, code=2):
    say("error: " + message)
    sys.exit(code)


def exe(name):
    return os.path.join(BIN, name + (".exe" if os.name == "nt" else ""))


def child_env():
    """The environment of every command: uv uses this interpreter and downloads none."""
    env = dict(os.environ)
    env["UV_PYTHON_DOWNLOADS"] = "never"
    env.setdefault("PIP_DISABLE_PIP_VERSION_CHECK", "1")
    env["PATH"] = BIN + os.pathsep + env.get("PATH", "")
    env.pop("VIRTUAL_ENV", None)  # an activated other environment must not be the target
    env.pop("PYTHONHOME", None)
    return env


def run(cmd, check=True, echo=True, cwd=ROOT, out=False):
    if echo:
        say("$ " + " ".join(cmd))
    # setup output goes to stderr, so `python3 dev.py cli list > file` gets only the listing
    proc = subprocess.run(cmd, cwd=cwd, env=child_env(), stdout=None if out else sys.stderr)
    if check and proc.returncode != 0:
        fail(f"command failed with exit code {proc.returncode}: {' '.join(cmd)}", 1)
    return proc.returncode


def sha256(path):
    with open(path, "rb") as handle:
        return hashlib.sha256(handle.read()).hexdigest()


def wanted_stamp():
    return {
        "lock": sha256(LOCK),
        "pyproject": sha256(PYPROJECT),
        "python": sys.version,
        "executable": os.path.realpath(sys.executable),
    }


def current_stamp():
    try:
        with open(STAMP, encoding="utf-8") as handle:
            return json.load(handle)
    except (OSError, ValueError):
        return None


def lock_entries(names):
    """The lines of requirements.lock (pin and hashes) of the distributions ``names``."""
    wanted = {n.lower() for n in names}
    keep, out = False, []
    with open(LOCK, encoding="utf-8") as handle:
        for line in handle.read().splitlines():
            if line and not line[0].isspace() and not line.startswith("#"):
                keep = line.split("==", 1)[0].strip().lower() in wanted
            if keep and not line.lstrip().startswith("#"):
                out.append(line)
    found = {ln.split("==", 1)[0].strip().lower() for ln in out if "==" in ln}
    if found != wanted:
        fail(f"requirements.lock has no pin for {', '.join(sorted(wanted - found))}")
    return "\n".join(out) + "\n"


def has_module(python, module):
    code = f"import {module}"
    return subprocess.run([python, "-c", code], stdout=subprocess.DEVNULL,
                          stderr=subprocess.DEVNULL).returncode == 0


def outer_pip_can_target():
    """True if this interpreter's pip can install into another environment (pip >= 22.3)."""
    proc = subprocess.run([sys.executable, "-m", "pip", "--version"], capture_output=True,
                          text=True)
    if proc.returncode != 0:
        return False
    try:
        major, minor = (int(x) for x in proc.stdout.split()[1].split(".")[:2])
    except (IndexError, ValueError):
        return False
    return (major, minor) >= (22, 3)


def create_venv():
    """Create .venv and put a pinned uv in it (see the module docstring for the fallbacks)."""
    if os.path.exists(VENV):
        shutil.rmtree(VENV)
    py = f"{sys.executable} (Python {sys.version.split()[0]})"
    uv_pin = lock_entries(["uv"])
    with tempfile.TemporaryDirectory() as tmp:
        uv_req = os.path.join(tmp, "uv.txt")
        with open(uv_req, "w", encoding="utf-8") as handle:
            handle.write(uv_pin)
        pip_install = ["install", "--require-hashes", "--no-deps", "-r", uv_req]
        if has_module(sys.executable, "ensurepip"):
            say(f"creating .venv with {py}")
            if run([sys.executable, "-m", "venv", VENV], check=False) == 0:
                run([exe("python"), "-m", "pip", "--disable-pip-version-check", *pip_install])
                return
            say("python -m venv failed (no ensurepip?); trying without pip")
            shutil.rmtree(VENV, ignore_errors=True)
        if outer_pip_can_target():
            say(f"creating .venv without pip (no ensurepip in {py}); uv via its own pip")
            run([sys.executable, "-m", "venv", "--without-pip", VENV])
            run([sys.executable, "-m", "pip", "--python", exe("python"), *pip_install])
            return
        system_uv = shutil.which("uv")
        if system_uv:
            say(f"creating .venv with {system_uv} --python {sys.executable}")
            run([system_uv, "venv", "--python", sys.executable, VENV])
            run([system_uv, "pip", "install", "--python", exe("python"),
                 "--require-hashes", "--no-deps", "-r", uv_req])
            return
    fail(
        f"{sys.executable} has neither ensurepip (python -m venv) nor pip, and no uv is on "
        "PATH.\n  On Debian/Ubuntu: apt install python3-venv   (or python3-pip)\n"
        "  Elsewhere: use a Python from python.org, pyenv or your distribution with venv."
    )


def write_stamp(stamp):
    with open(STAMP, "w", encoding="utf-8") as handle:
        json.dump(stamp, handle, indent=1)


def ensure_venv():
    if sys.version_info < MIN_PYTHON:
        need = ".".join(map(str, MIN_PYTHON))
        fail(f"consensus_verify needs Python {need} or newer; this is {sys.version.split()[0]} "
             f"({sys.executable}). Run dev.py with a newer one, e.g. python3.11 dev.py ...")
    if not os.path.isfile(LOCK):
        fail("requirements.lock is missing (regenerate it with: uv pip compile, see noxfile.py)")
    stamp = wanted_stamp()
    have = current_stamp()
    if have == stamp and os.path.isfile(exe("nox")):
        return
    uv = exe("uv")
    same_but_pyproject = (
        have is not None
        and os.path.isfile(uv)
        and {k: v for k, v in have.items() if k != "pyproject"}
        == {k: v for k, v in stamp.items() if k != "pyproject"}
    )
    if same_but_pyproject:  # the locked versions stand: only the package (entry points) again
        say("pyproject.toml changed: reinstalling the package into .venv")
        run([uv, "pip", "install", "--python", exe("python"), "--no-deps", "-e", ROOT])
        write_stamp(stamp)
        return
    create_venv()
    say("installing the locked versions of requirements.lock into .venv")
    run([uv, "pip", "install", "--python", exe("python"), "--require-hashes", "-r", LOCK])
    run([uv, "pip", "install", "--python", exe("python"), "--no-deps", "-e", ROOT])
    write_stamp(stamp)
    say(".venv is ready: .venv/bin/consensus-verify, .venv/bin/nox "
        "(or `source .venv/bin/activate`)")


def nox(*args):
    return run([exe("python"), "-m", "nox", *args], check=False, out=True)


def main(argv):
    if not argv or argv[0] in ("-h", "--help", "help"):
        print(USAGE)
        return 0 if argv else 2
    command, rest = argv[0], list(argv[1:])
    if rest[:1] == ["--"]:
        rest = rest[1:]
    if command not in ("reproduce", "tests", "cli", "nox", "env", "lock"):
        print(USAGE, file=sys.stderr)
        fail(f"unknown command {command!r}")
    ensure_venv()
    if command in ("reproduce", "tests"):
        return nox("-s", command, *(["--", *rest] if rest else []))
    if command == "cli":
        return run([exe("consensus-verify"), *rest], check=False, echo=False, cwd=os.getcwd(), out=True)
    if command == "nox":
        return nox(*rest)
    if command == "lock":
        return nox("-s", "lock", *(["--", *rest] if rest else []))
    return 0  # env


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except KeyboardInterrupt:
        sys.exit(130)
