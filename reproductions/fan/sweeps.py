"""Parameter sweeps of Fan et al.: what can be certified, and where mean-square stability ends.

``SWEEPS`` maps a sweep name to ``(point function, default points)``; run one with
``consensus-verify sweep fan delay-loss [--jobs N] [--scheduler tcp://...]``
(resumable: every finished point is cached), or from the reproduction with
:func:`add_sweeps` (figure + CSV in the report).

``delay-loss`` -- over (delay range, loss rate ``p = 1 - eta``):

* **certifiable**: for every distinct eigenvalue ``lambda`` of the reduced
  Laplacian, the corrected Theorem 1 (case A) / 2 (case B) LMIs of
  :class:`consensus_verify.synthesis.sampled_hinf.SampledHinfSynthesis` are feasible
  at a Lemma-2 rate ``alpha_1^eta alpha_2^(1-eta) = exp(DECAY T) > 1`` (eq. (16)) for
  some ``alpha_2`` of a small grid, and the solution passes the solver-free
  certificate (a delay grid plus Petersen's bound for every delay).  The *largest
  certifiable delay* of a loss rate is the largest upper end of a certified range
  on the grid.
* **mean-square boundary**: the loss rate ``p*`` beyond which the loop is not
  mean-square stable (:func:`consensus_verify.ads.ms_loss_threshold`, exact test for
  i.i.d. events, delays uniform on the range), for a fixed gain (the notes'
  certified case-A gain, ``fan_reconstruction.md`` section I -- the paper's gain is
  unreadable) and for the gain certified at the point itself.

The plant, graph and sampling period come from ``published.toml`` ``[inputs]``
(the robot through :func:`consensus_verify.plants.differential_drive_robot`).
"""

from __future__ import annotations

import importlib
import importlib.util
import math
import sys
import time
import tomllib
import warnings
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from consensus_verify.ads import ms_loss_threshold, ms_spectral_radius
from consensus_verify.certificate import SynthesisError
from consensus_verify.graphs import laplacian, reduced_laplacian
from consensus_verify.plants import differential_drive_robot, friction_for_yaw_damping
from consensus_verify.sweep import SweepResult, grid, run_sweep
from consensus_verify.synthesis.sampled_hinf import SampledConsensusProblem, SampledHinfSynthesis

HERE = Path(__file__).resolve().parent

#: Fixed gain for the mean-square boundary: the notes' certified case-A gain (section I).
FIXED_GAIN = np.array([[0.107, -0.109, -0.061], [0.107, 0.109, 0.061]])
#: alpha_2 = exp(-sigma T) candidates (a small grid: a sweep, not a synthesis)
SIGMAS = (2.0, 5.0, 15.0)
#: the Lemma-2 rate to certify is alpha_1^eta alpha_2^(1-eta) = exp(DECAY T) per step: V is
#: guaranteed to decay at DECAY per second ("certifiable" = at least this rate, eq. (16) > 1)
DECAY = 0.05
#: delays at which each certificate re-checks (E.1) (plus Petersen's bound for all delays)
N_GRID = 51
#: uniform delays on the range as cell midpoints (as the simulator tabulates them); Psi_1 is
#: smooth in the delay, so the midpoint rule's O(h^2) error on a range of <= T is negligible
#: next to the margins read from it (8 levels: the MS threshold scan costs ~ levels x 85 krons)
N_DELAY_LEVELS = 8


def _inputs() -> dict[str, Any]:
    data = tomllib.loads((HERE / "published.toml").read_text(encoding="utf-8"))
    inputs = data.get("inputs", {})
    for key in ("graph", "robot", "network"):
        if key not in inputs:
            raise ValueError(f"reproductions/fan/published.toml lacks [inputs.{key}]")
    return inputs


def _robot(inputs: dict[str, Any]) -> tuple[np.ndarray, ...]:
    rb = inputs["robot"]
    phys = {k: float(rb[k]) for k in ("M", "I_v", "I_w", "r", "l", "k")}
    c = friction_for_yaw_damping(float(rb["yaw_damping_b"]), **{k: phys[k] for k in ("M", "I_v", "I_w", "r", "l")})
    plant = differential_drive_robot(**phys, c=c, disturbance=rb["disturbance"])
    return plant.A, plant.B, plant.C, plant.G


_IN = _inputs()
A, B, C, G = _robot(_IN)
T = float(_IN["network"]["T"])
ADJACENCY = np.asarray(_IN["graph"]["adjacency"], dtype=float)


def subsystem_eigenvalues(adjacency: np.ndarray) -> list[float]:
    """Distinct eigenvalues of the reduced Laplacian (Fan et al., eqs. (4-1), (5)); real ones only."""
    ev = np.linalg.eigvals(reduced_laplacian(laplacian(adjacency)))
    if np.max(np.abs(ev.imag)) > 1e-9 * max(1.0, float(np.max(np.abs(ev)))):
        raise ValueError("the reduced Laplacian has complex eigenvalues: the real subsystem LMIs do not apply")
    # eigenvalues of a repeated root come out ~1e-8 apart (perturbation of a defective/derogatory
    # matrix of size <= 50); merge those within 1e-6 relative
    out: list[float] = []
    for lam in sorted(ev.real):
        if not out or lam - out[-1] > 1e-6 * max(1.0, abs(lam)):
            out.append(float(lam))
    return out


def _delay_levels(problem: SampledConsensusProblem) -> np.ndarray:
    lo, hi = problem.frac_range
    return lo + (np.arange(N_DELAY_LEVELS) + 0.5) * (hi - lo) / N_DELAY_LEVELS


def _ms(problem: SampledConsensusProblem, K: np.ndarray, eta: float) -> tuple[float, float]:
    """(MS spectral radius at eta, loss threshold p*) of gain ``K`` on this delay range."""
    modes = [problem.modes(K, float(t)) for t in _delay_levels(problem)]
    psi1 = [m.psi1 for m in modes]
    rho = ms_spectral_radius(psi1, modes[0].psi2, eta)
    return float(rho), float(ms_loss_threshold(psi1, modes[0].psi2).p_star)


def _certify_at_rate(prob: SampledConsensusProblem) -> dict[str, Any] | None:
    """A certified gain at Lemma-2 rate ``exp(DECAY T)`` on the ``alpha_2`` grid, or ``None``.

    For each ``alpha_2 = exp(-sigma T)`` the ``alpha_1`` with
    ``alpha_1^eta alpha_2^(1-eta) = exp(DECAY T)`` (Fan et al., eq. (16)); the first
    feasible pair is solved (minimal gamma, then the max-margin point) and certified
    without the solver (:func:`consensus_verify.synthesis.sampled_hinf.certify`).
    """
    eta = prob.eta
    log_rate = DECAY * prob.T
    builder = SampledHinfSynthesis(prob)
    for sigma in SIGMAS:
        a2 = math.exp(-sigma * prob.T)
        a1 = math.exp((log_rate - (1.0 - eta) * math.log(a2)) / eta)
        if not builder.feasible(a1, a2):
            continue
        try:
            sol = builder.solve(a1, a2)
        except SynthesisError:  # includes InfeasibleError: not certifiable at this pair
            continue
        cert = builder.certify(sol, n_grid=N_GRID)
        if cert.valid:
            return {"K": sol.K, "gamma": sol.gamma, "alpha_2": a2, "margin": cert.min_margin}
    return None


def delay_loss_point(params: dict[str, Any], seed: int) -> dict[str, Any]:
    """One point of the ``delay-loss`` sweep: certifiable at (delay range, loss)? and the MS boundary.

    ``params``: ``tau_lo``, ``tau_hi`` (seconds; one delay case) and ``loss`` (``p = 1 - eta``
    in (0, 1)).  Certifiable means: for every distinct subsystem eigenvalue, some
    ``alpha_2`` of the grid admits a certified gain at Lemma-2 rate ``exp(DECAY T)``
    (:func:`_certify_at_rate`).  Deterministic (``seed`` unused: no randomness).
    Returns the case ``m``, ``certified``, the largest ``gamma`` and smallest
    certificate margin over the subsystems, and the MS radius at this loss and the
    loss threshold ``p*`` of the fixed gain and of the certified gain.
    """
    del seed
    t0 = time.perf_counter()
    lo, hi, loss = float(params["tau_lo"]), float(params["tau_hi"]), float(params["loss"])
    eta = 1.0 - loss
    certified, gammas, margins, a2s, rho_cert, p_cert = True, [], [], [], [], []
    probs = [
        SampledConsensusProblem.create(A, B, C, G, lam, T, (lo, hi), eta)
        for lam in subsystem_eigenvalues(ADJACENCY)
    ]
    for prob in probs:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # solver chatter; the certificate decides
            got = _certify_at_rate(prob)
        if got is None:
            certified = False
            break
        gammas.append(got["gamma"])
        margins.append(got["margin"])
        a2s.append(got["alpha_2"])
        r_c, p_c = _ms(prob, got["K"], eta)
        rho_cert.append(r_c)
        p_cert.append(p_c)
    rho_fixed, p_star_fixed = _ms(probs[0], FIXED_GAIN, eta)
    nan = float("nan")
    return {
        "m": probs[0].m,
        "certified": certified,
        "gamma": max(gammas) if certified else nan,
        "alpha_2": min(a2s) if certified else nan,
        "certificate_margin": min(margins) if certified else nan,
        "ms_radius_certified_gain": max(rho_cert) if certified else nan,
        "p_star_certified_gain": min(p_cert) if certified else nan,
        "ms_radius_fixed_gain": rho_fixed,
        "p_star_fixed_gain": p_star_fixed,
        "seconds": time.perf_counter() - t0,
    }


def _points(quick: bool) -> list[dict[str, Any]]:
    lo_b = float(_IN["network"]["tau_range_B"][0])
    ranges = [(0.0, T / 2), (0.0, T), (lo_b, lo_b + T / 2)]
    losses = [0.05, 0.2, 0.35, 0.5]  # certification ends between 0.35 and 0.5 (case A)
    if quick:
        ranges, losses = [(0.0, T), (lo_b, lo_b + T / 2)], [0.1, 0.4]
    return [
        {"tau_lo": lo, "tau_hi": hi, "loss": p["loss"]}
        for lo, hi in ranges
        for p in grid(loss=losses)
    ]


DEFAULT_POINTS = _points(quick=False)
QUICK_POINTS = _points(quick=True)

#: name -> (point function, default points); ``consensus-verify sweep fan NAME`` runs one.
SWEEPS: dict[str, tuple[Any, list[dict[str, Any]]]] = {
    "delay-loss": (delay_loss_point, DEFAULT_POINTS),
}


# ---------------------------------------------------------------------------------------------
# into the report
# ---------------------------------------------------------------------------------------------


def _picklable_by_value() -> None:
    """Let worker processes unpickle this file's functions: it is loaded by path, not importable."""
    module = sys.modules.get(__name__)
    if module is None:
        return  # not registered: cloudpickle pickles the functions by value anyway
    for name in ("joblib.externals.cloudpickle", "cloudpickle"):
        if importlib.util.find_spec(name.split(".")[0]) is None:
            continue
        try:
            cp = importlib.import_module(name)
            cp.register_pickle_by_value(module)
        except (ImportError, ValueError):  # pragma: no cover - very old cloudpickle
            continue


def largest_certifiable_delay(res: SweepResult) -> dict[float, float]:
    """Per loss rate: the largest upper delay ``tau_hi`` of a certified range on the grid (nan if none)."""
    out: dict[float, float] = {}
    for row in res.rows:
        p = float(row["loss"])
        best = out.get(p, float("nan"))
        if row["certified"] and not best >= float(row["tau_hi"]):
            best = float(row["tau_hi"])
        out[p] = best
    return out


def delay_loss_figure(res: SweepResult) -> Any:
    """Certified points over (loss, delay range) and the fixed gain's MS boundary p*(range)."""
    rows = res.rows
    labels = sorted({(float(r["tau_lo"]), float(r["tau_hi"])) for r in rows})
    ypos = {rng: i for i, rng in enumerate(labels)}
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for cert, style in ((True, dict(marker="o", color="tab:green", ls="none", label="certified")),
                        (False, dict(marker="x", color="tab:red", ls="none", label="not certified"))):
        pts = [(float(r["loss"]), ypos[(float(r["tau_lo"]), float(r["tau_hi"]))])
               for r in rows if bool(r["certified"]) == cert]
        if pts:
            ax.plot(*zip(*pts, strict=True), ms=8, **style)  # type: ignore[arg-type]
    pstar: dict[tuple[float, float], float] = {}
    for r in rows:
        pstar[(float(r["tau_lo"]), float(r["tau_hi"]))] = float(r["p_star_fixed_gain"])
    ys = [ypos[rng] for rng in labels]
    ax.plot([pstar[rng] for rng in labels], ys, "s-", color="k", ms=6,
            label="MS boundary p* (fixed gain)")
    ax.set_yticks(ys, [f"[{1e3 * lo:g}, {1e3 * hi:g}] ms" for lo, hi in labels])
    ax.set_xlabel("packet-loss rate p = 1 - eta")
    ax.set_ylabel("delay range")
    ax.set_xlim(0, 1)
    ax.margins(y=0.25)
    ax.legend(loc="center", fontsize=8)
    ax.set_title("Certifiable (Theorems 1/2 corrected, Lemma 2) vs MS stable", fontsize=10)
    fig.tight_layout()
    return fig


def delay_loss_caption(res: SweepResult) -> str:
    """The caption of :func:`delay_loss_figure`, with the largest certifiable delay per loss rate."""
    best = largest_certifiable_delay(res)
    text = ", ".join(
        f"p = {p:g}: {'none' if math.isnan(d) else f'{1e3 * d:g} ms'}" for p, d in sorted(best.items())
    )
    return (
        "Sweep over (delay range, loss rate): circles are points where the corrected LMIs with "
        "Lemma 2's rate condition gave a certificate (re-checked without the solver); the black line "
        "is the loss rate beyond which the notes' fixed gain is not mean-square stable (exact test). "
        f"Largest certifiable delay on the grid: {text}. Table: sweep-delay-loss.csv."
    )


def add_sweeps(ledger: Any, ctx: Any) -> None:
    """Run the ``delay-loss`` sweep (``QUICK_POINTS`` under ``--quick``), add its figure, write the CSV.

    The figure is ``sweep-delay-loss``; the tidy table goes to
    ``<ctx.out_dir>/sweep-delay-loss.csv``.  Two local processes (joblib).
    """
    _picklable_by_value()
    points = QUICK_POINTS if ctx.quick else DEFAULT_POINTS
    ctx.progress(f"sweep delay-loss: {len(points)} points (delay range x loss rate)")
    res = run_sweep(delay_loss_point, points, seed=ctx.seed("sweep-delay-loss"), n_jobs=2,
                    progress=False)
    ctx.progress(f"sweep delay-loss done in {res.wall_time:.1f} s")
    Path(ctx.out_dir).mkdir(parents=True, exist_ok=True)
    res.to_csv(Path(ctx.out_dir) / "sweep-delay-loss.csv")
    ledger.add_figure("sweep-delay-loss", delay_loss_figure(res), delay_loss_caption(res))
