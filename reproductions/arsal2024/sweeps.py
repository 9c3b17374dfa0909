"""Parameter sweeps of Arsal et al. (2024): how many events, and how fast consensus, as things vary.

``SWEEPS`` maps a sweep name to ``(point function, default points)``; run one with
``consensus-verify sweep arsal2024 trigger-parameters`` (or ``random-graphs``),
resumable, locally or on a Dask cluster, or from the reproduction with
:func:`add_sweeps` (figures + CSV in the report).  Every run is the exact
event-triggered simulator :func:`consensus_verify.sim.event_triggered.simulate`
(events located, not quantised) of the six-AUV closed loop (eqs. (1), (3), (6),
(7), trigger (16)).

* ``trigger-parameters`` -- over the trigger parameters ``(pi, beta, nu)`` (the
  paper gives none; ``h_i(0) = 1``) on the candidate graph G* of ``published.toml``,
  the same initial conditions for every point (seed 1882).
* ``random-graphs`` -- over random strongly connected digraphs of 6 to 50 agents
  (a directed cycle through a random order plus Erdos-Renyi edges, ``networkx``,
  seeded by the task's seed; initial conditions from the same seed), with the
  base trigger parameters of ``published.toml``.  Short horizon: the cost grows with the number of
  events, i.e. with the agents.

Measured per point: events per agent (without the initial one), the smallest
inter-event time, and two consensus times of the position disagreement
``d(t) = max_ij ||p_i - p_j||`` read on a 50 ms grid: the time after which
``d`` stays below 50 % (``t_half``) and 10 % (``t_consensus``) of ``d(0)`` for the
rest of the horizon (``inf`` if not reached; the paper defines no convergence
time).  Also whether ``beta > (1 - nu) pi``, the condition the proof of
Theorem 1 needs but the paper does not state (``derivations.md``, "Step (41)").

* ``robustness`` -- the claims that rest on guessed inputs, across their plausible
  ranges (``[ranges]`` of ``published.toml``): random points (graph among the 272 that
  fit zeta, pi, beta, nu, h0, sigma, initial-condition ranges and seed), each simulated
  under both readings of rule (16) (sigma-free and mixed), both static readings
  (constant and relative threshold), with the link failures and with periodic
  sampling; one row holds every metric the claims' predicates read.

Example data: the paper's printed K, L_ob, mu and drag coefficient (Sec. 4); the
trigger parameters, initial conditions and horizons are documented guesses
(``published.toml`` [inputs], [ranges]) -- the paper gives none of them.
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
import networkx as nx
import numpy as np

from consensus_verify.claims import load_paper_spec
from consensus_verify.graphs import is_strongly_connected, laplacian
from consensus_verify.nonlinear import CubicDrag
from consensus_verify.plants import auv_double_integrator
from consensus_verify.runner import import_paper_module
from consensus_verify.sim.event_triggered import EventTriggeredNetwork, simulate
from consensus_verify.sim.networked import settling_times
from consensus_verify.sweep import SweepResult, grid, run_sweep
from consensus_verify.triggering import DynamicTrigger, bhat_norm_from_gain

HERE = Path(__file__).resolve().parent

A, B, C, H = auv_double_integrator(3)
_SPEC = load_paper_spec(HERE)
_PUBLISHED = {c.id: c.published.value for c in _SPEC.claims if c.published is not None}
_INPUTS = tomllib.loads((HERE / "published.toml").read_text(encoding="utf-8"))["inputs"]
# The paper's printed gains (with their small x-y couplings) and mu, read from published.toml.
K = np.asarray(_PUBLISHED["consensus-gain-structure"], dtype=float)
L_OB = np.asarray(_PUBLISHED["observer-gain-numbers"], dtype=float)
MU = float(_PUBLISHED["mu-gain-bound"])  # ||Bhat|| = ||K||^2 / mu^2 (K = mu B^T P)
DRAG = float(_INPUTS["plant"]["drag_k"])  # phi(x) = -k v^3 (sign reconstructed, derivations.md)
BHAT = bhat_norm_from_gain(K, MU)
NOTES_TRIGGER = {k: float(_INPUTS["trigger"][k]) for k in ("pi", "beta", "nu")}  # base guesses
H0 = float(_INPUTS["trigger"]["h0"])
IC_SEED = 1882  # initial conditions of the parameter sweep (a fixed seed)
HORIZON_PARAMS = 8.0  # s: d(t) falls below 10 % of d(0) after ~5 s on G*
HORIZON_GRAPHS = 4.0  # s: d(t) halves after ~2-3 s; 50 agents make ~6000 events in 4 s
GRID_DT = 0.05  # s: the output grid on which d(t) is read
EXTRA_EDGE_DEGREE = 1.5  # mean extra in-degree of the random graphs (beyond the cycle)


def _candidate_graph() -> np.ndarray:
    try:
        return np.asarray(_INPUTS["candidate_graph"]["adjacency"], dtype=float)
    except KeyError as exc:
        raise ValueError("reproductions/arsal2024/published.toml lacks [inputs.candidate_graph] adjacency") from exc


G_STAR = _candidate_graph()


def drag(X: np.ndarray) -> np.ndarray:
    """``phi(x) = -k v^3`` on the velocities, vectorised over rows (Arsal et al. (2024), Sec. 4)."""
    v = X[:, 3:6]
    return -DRAG * v * v * v


def initial_states(n_agents: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Positions U(-3, 3) m, velocities U(-0.5, 0.5) m/s; observers at ``[y(0); 0]`` (guesses)."""
    return initial_states_in(n_agents, seed, 3.0, 0.5)


def initial_states_in(n_agents: int, seed: int, pos: float, vel: float) -> tuple[np.ndarray, np.ndarray]:
    """Positions U(-pos, pos) m, velocities U(-vel, vel) m/s per axis; observers at ``[y(0); 0]``."""
    rng = np.random.default_rng(seed)
    x0 = np.hstack([rng.uniform(-pos, pos, (n_agents, 3)), rng.uniform(-vel, vel, (n_agents, 3))])
    return x0, np.hstack([x0[:, :3], np.zeros((n_agents, 3))])


def random_strongly_connected(n_agents: int, seed: int, degree: float = EXTRA_EDGE_DEGREE) -> np.ndarray:
    """A random strongly connected 0/1 digraph: a directed cycle through a random order plus G(n, p) edges.

    ``a_ij = 1``: agent ``i`` receives from ``j``.  The extra edges are
    ``networkx.gnp_random_graph(n, degree / n, directed=True)``; the cycle makes the
    union strongly connected (checked).  Deterministic in ``seed``.
    """
    if n_agents < 2:
        raise ValueError(f"n_agents must be >= 2, got {n_agents}")
    rng = np.random.default_rng(seed)
    order = rng.permutation(n_agents)
    g = nx.gnp_random_graph(n_agents, min(1.0, degree / n_agents), seed=int(rng.integers(2**31)), directed=True)
    adj = nx.to_numpy_array(g, nodelist=range(n_agents)).T  # edge j -> i: i receives from j
    adj[order, np.roll(order, -1)] = 1.0
    np.fill_diagonal(adj, 0.0)
    if not is_strongly_connected(adj):  # pragma: no cover - the cycle guarantees it
        raise RuntimeError("internal error: the random graph is not strongly connected")
    return adj


def linear_consensus_margin(adjacency: np.ndarray) -> float:
    """``max Re eig(A - lambda B K)`` over the nonzero Laplacian eigenvalues (< 0: linear consensus)."""
    ev = np.linalg.eigvals(np.asarray(laplacian(adjacency), dtype=float))
    ev = ev[np.abs(ev) > 1e-9 * max(1.0, float(np.max(np.abs(ev))))]
    return float(max(np.max(np.linalg.eigvals(A - lam * B @ K).real) for lam in ev))


def _run(adjacency: np.ndarray, pi: float, beta: float, nu: float, ic_seed: int, horizon: float) -> dict[str, Any]:
    N = adjacency.shape[0]
    net = EventTriggeredNetwork(A, B, C, K, L_OB, adjacency, H=H, phi=drag)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the unstated condition is recorded as a column instead
        rule = DynamicTrigger(BHAT, pi=pi, beta=beta, nu=nu, h0=H0)
    x0, xh0 = initial_states(N, ic_seed)
    n_eval = int(round(horizon / GRID_DT)) + 1
    t0 = time.perf_counter()
    res = simulate(net, rule, x0, xh0, horizon, n_eval=n_eval)
    wall = time.perf_counter() - t0
    P = res.x[:, :, :3]
    d = np.max(np.linalg.norm(P[:, :, None, :] - P[:, None, :, :], axis=-1), axis=(1, 2))
    half, tenth = (float(settling_times(d[None, :, None], GRID_DT, f)[0, 0]) for f in (0.5, 0.1))
    per_agent = res.events_per_agent()
    gaps = [np.diff(t) for t in res.event_times()]
    return {
        "n_agents": N,
        "events_per_agent": per_agent.tolist(),
        "mean_events_per_agent": float(per_agent.mean()),
        "events_per_agent_per_s": float(per_agent.mean() / horizon),
        "min_inter_event_s": float(min(g.min() for g in gaps if g.size)),
        "t_half": half,
        "t_consensus": tenth,
        "final_over_initial_disagreement": float(d[-1] / d[0]),
        "repaired_condition": bool(rule.satisfies_decay_condition),
        "horizon": horizon,
        "seconds": wall,
    }


def trigger_point(params: dict[str, Any], seed: int) -> dict[str, Any]:
    """One ``(pi, beta, nu)`` on G*, fixed initial conditions (``seed`` unused: same ICs for all)."""
    del seed
    return _run(G_STAR, float(params["pi"]), float(params["beta"]), float(params["nu"]), IC_SEED,
                float(params.get("horizon", HORIZON_PARAMS)))


def graph_point(params: dict[str, Any], seed: int) -> dict[str, Any]:
    """One random strongly connected digraph of ``n_agents`` agents; graph and ICs from ``seed``."""
    n = int(params["n_agents"])
    adj = random_strongly_connected(n, seed)
    out = _run(adj, NOTES_TRIGGER["pi"], NOTES_TRIGGER["beta"], NOTES_TRIGGER["nu"], seed + 1,
               float(params.get("horizon", HORIZON_GRAPHS)))
    out["edges"] = int(adj.sum())
    out["linear_consensus_margin"] = linear_consensus_margin(adj)
    return out


def _trigger_points(quick: bool) -> list[dict[str, Any]]:
    if quick:
        return grid(pi=[1.0], beta=[0.3, 1.2], nu=[0.25, 0.75], horizon=[4.0])
    return grid(pi=[0.5, 2.0], beta=[0.3, 0.6, 1.2], nu=[0.25, 0.75])


def _graph_points(quick: bool) -> list[dict[str, Any]]:
    if quick:
        return grid(n_agents=[6, 12], horizon=[1.5])
    return grid(n_agents=[6, 12, 25, 50])


#: name -> (point function, default points); ``consensus-verify sweep arsal2024 NAME`` runs one.
SWEEPS: dict[str, tuple[Any, list[dict[str, Any]]]] = {
    "trigger-parameters": (trigger_point, _trigger_points(False)),
    "random-graphs": (graph_point, _graph_points(False)),
}
QUICK_POINTS: dict[str, list[dict[str, Any]]] = {
    "trigger-parameters": _trigger_points(True),
    "random-graphs": _graph_points(True),
}


# ---------------------------------------------------------------------------------------------
# into the report
# ---------------------------------------------------------------------------------------------


def _picklable_by_value() -> None:
    """Let worker processes unpickle this file's functions: it is loaded by path, not importable."""
    for module in (sys.modules.get(__name__), _readings):
        if module is None:
            continue  # not registered: cloudpickle pickles the functions by value anyway
        for name in ("joblib.externals.cloudpickle", "cloudpickle"):
            if importlib.util.find_spec(name.split(".")[0]) is None:
                continue
            try:
                importlib.import_module(name).register_pickle_by_value(module)
            except (ImportError, ValueError):  # pragma: no cover - very old cloudpickle
                continue


def _num(v: Any) -> float:
    """A table value as a float (``"inf"`` and ``None`` come back from the JSON-ready rows)."""
    if v is None:
        return math.nan
    return float(v)


def trigger_figure(res: SweepResult) -> Any:
    """Events per agent and consensus time over beta, one panel per pi, one line per nu."""
    rows = res.rows
    pis = sorted({float(r["pi"]) for r in rows})
    nus = sorted({float(r["nu"]) for r in rows})
    fig, axes = plt.subplots(2, len(pis), figsize=(3.6 * len(pis) + 1.6, 5.4), sharex=True, squeeze=False)
    for j, pi in enumerate(pis):
        for nu in nus:
            sel = sorted((r for r in rows if float(r["pi"]) == pi and float(r["nu"]) == nu),
                         key=lambda r: float(r["beta"]))
            beta = [float(r["beta"]) for r in sel]
            for i, key in enumerate(("mean_events_per_agent", "t_consensus")):
                (line,) = axes[i, j].plot(beta, [_num(r[key]) for r in sel], "-", label=f"nu = {nu:g}")
                # open markers where beta > (1 - nu) pi fails (Theorem 1's decay unproven)
                for b, r in zip(beta, sel, strict=True):
                    axes[i, j].plot(b, _num(r[key]), "o", color=line.get_color(),
                                    mfc=line.get_color() if r["repaired_condition"] else "white")
        axes[0, j].set_title(f"pi = {pi:g}")
        axes[1, j].set_xlabel("beta (1/s)")
        axes[1, j].set_ylim(bottom=0)
    axes[0, 0].set_ylabel("events per agent (count)")
    axes[1, 0].set_ylabel("t_consensus (s)")
    axes[0, -1].legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    fig.suptitle("Trigger-parameter sweep on G* (open markers: beta > (1 - nu) pi fails)")
    fig.tight_layout()
    return fig


def graph_figure(res: SweepResult) -> Any:
    """Events per agent per second and t_half over the number of agents.

    A ``t_half`` of ``inf`` (the disagreement did not stay below half its initial value within
    the horizon) is drawn as an open triangle at the top of the panel, labelled "inf".
    """
    rows = sorted(res.rows, key=lambda r: int(r["n_agents"]))
    n = [int(r["n_agents"]) for r in rows]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9.0, 3.4))
    a1.plot(n, [_num(r["events_per_agent_per_s"]) for r in rows], "o-")
    a1.set_xlabel("agents (count)")
    a1.set_ylabel("events per agent per second (1/s)")
    a1.set_title("event rate")
    th = np.array([_num(r["t_half"]) for r in rows])
    fin = np.isfinite(th)
    a2.plot(np.array(n)[fin], th[fin], "o-")
    horizon = max(_num(r["horizon"]) for r in rows)
    top = horizon * 1.1
    for k in np.flatnonzero(~fin):
        a2.plot(n[k], top, "^", mfc="white", color="C3", ms=9)
        a2.annotate(f"inf: not reached\nwithin {horizon:g} s", (n[k], top), textcoords="offset points",
                    xytext=(-70, -28), color="C3")
    a2.axhline(horizon, color="0.5", lw=0.8, ls=":")
    a2.set_ylim(0, top * 1.08)
    a2.set_xlabel("agents (count)")
    a2.set_ylabel("t_half (s)")
    a2.set_title("time to halve the disagreement")
    fig.suptitle("Random strongly connected digraphs")
    fig.tight_layout()
    return fig


def _sweep(name: str, ctx: Any) -> SweepResult:
    func, points = SWEEPS[name]
    if ctx.quick:
        points = QUICK_POINTS[name]
    ctx.progress(f"sweep {name}: {len(points)} points")
    res = run_sweep(func, points, seed=ctx.seed(f"sweep-{name}"), n_jobs=2, progress=False,
                    cache_dir=ctx.cache_dir)
    ctx.progress(f"sweep {name} done in {res.wall_time:.1f} s")
    Path(ctx.out_dir).mkdir(parents=True, exist_ok=True)
    res.to_csv(Path(ctx.out_dir) / f"sweep-{name}.csv")
    return res


def add_sweeps(ledger: Any, ctx: Any, names: tuple[str, ...] = ("trigger-parameters", "random-graphs")) -> None:
    """Run the named sweeps (smaller under ``--quick``), add figures ``sweep-<name>``, write
    ``<ctx.out_dir>/sweep-<name>.csv``.  Two local processes."""
    _picklable_by_value()
    if "trigger-parameters" in names:
        _add_trigger_sweep(ledger, ctx)
    if "random-graphs" in names:
        _add_graph_sweep(ledger, ctx)


def _add_trigger_sweep(ledger: Any, ctx: Any) -> None:
    res = _sweep("trigger-parameters", ctx)
    ev = [_num(r["mean_events_per_agent"]) for r in res.rows]
    horizon = _num(res.rows[0]["horizon"])
    ledger.add_figure(
        "sweep-trigger-parameters",
        trigger_figure(res),
        f"Dynamic trigger (16) on the candidate graph G*, same initial conditions, {horizon:g} s: "
        f"events per agent ({min(ev):.0f} to {max(ev):.0f}) and the time after which the position "
        "disagreement stays below 10 % of its initial value, over beta (x), nu (lines) and pi "
        "(panels). Open markers: beta > (1 - nu) pi fails, so Theorem 1's decay is not proven there "
        "(the paper gives no trigger parameters). Table: sweep-trigger-parameters.csv.",
    )


def _add_graph_sweep(ledger: Any, ctx: Any) -> None:
    res = _sweep("random-graphs", ctx)
    rate = [_num(r["events_per_agent_per_s"]) for r in res.rows]
    ledger.add_figure(
        "sweep-random-graphs",
        graph_figure(res),
        "Random strongly connected digraphs (directed cycle + Erdos-Renyi edges, seeded) of "
        f"{min(int(r['n_agents']) for r in res.rows)} to {max(int(r['n_agents']) for r in res.rows)} "
        f"agents, the base trigger parameters, {_num(res.rows[0]['horizon']):g} s: events per "
        f"agent per second ({min(rate):.0f} to {max(rate):.0f}) and the time after which the "
        "disagreement stays below half its initial value. "
        + (f"For {', '.join(str(int(r['n_agents'])) for r in res.rows if not math.isfinite(_num(r['t_half'])))} agents "
           "t_half is inf (it is infinite in the CSV): the disagreement did not stay below half its initial value "
           "within the horizon; it is drawn as an open triangle at the top. "
           if any(not math.isfinite(_num(r["t_half"])) for r in res.rows) else "")
        + "Table: sweep-random-graphs.csv.",
    )


# ---------------------------------------------------------------------------------------------
# robustness: every claim that rests on a guess, across the plausible ranges
# ---------------------------------------------------------------------------------------------

_readings = import_paper_module(HERE, "_readings")
_study_metrics = _readings  # the trajectory metrics live in _readings.py (picklable by value)
ROBUSTNESS_VERSION = 5  # part of every point: bump to invalidate cached rows when the metrics change


def _fast_drag(X: np.ndarray) -> np.ndarray:
    return -DRAG * X[:, 3:6] ** 3


#: One drag object for every batched network (simulate_batch needs the same phi; the numba kernel a CubicDrag).
_DRAG_OBJ = CubicDrag(DRAG, 1.1, state_dim=6, indices=(3, 4, 5))


def _run_metrics(res: Any, horizon: float, window: float, prefix: str) -> dict[str, Any]:
    """Consensus, event and interval metrics of one run (keys prefixed)."""
    m = _study_metrics
    t = res.t
    d = m.disagreement(res.x[:, :, :3])
    dv = m.disagreement(res.x[:, :, 3:])
    ev = tuple(res.event_times(["trigger", "periodic", "switch"]))
    allev = tuple(res.event_times())
    cnt = m.window_counts(ev, horizon, window).sum(axis=1)
    mean_tau = np.nanmean(m.window_mean_interval(allev, horizon, window), axis=1)
    mins = m.window_min_interval(allev, horizon, window)
    half = horizon / 2
    taus = np.concatenate([np.diff(x) for x in allev])
    vmax = float(max(np.abs(res.x[..., 3:6]).max(), np.abs(res.xhat[..., 3:6]).max()))
    return {
        f"{prefix}_err0": float(d[0]),
        f"{prefix}_err_end": float(d[-1]),
        f"{prefix}_err_half": float(m.value_at(t, d, half)),
        f"{prefix}_verr_ratio": float(dv[-1] / dv[0]) if dv[0] > 0 else math.nan,
        f"{prefix}_rate": m.decay_rate(t, d, half, horizon),
        f"{prefix}_events_per_agent": float(np.mean([x.size for x in ev])),
        f"{prefix}_first_window_events": int(cnt[0]),
        f"{prefix}_last_window_events": int(cnt[-1]),
        f"{prefix}_mean_tau_first": float(mean_tau[0]),
        f"{prefix}_mean_tau_last": float(mean_tau[-1]),
        f"{prefix}_mean_tau": float(np.mean(taus)) if taus.size else math.nan,
        f"{prefix}_min_tau_first": float(mins[0]),
        f"{prefix}_min_tau_last": float(mins[-1]),
        f"{prefix}_min_tau_windows": [float(v) for v in mins],
        f"{prefix}_cv": float(np.std(taus) / np.mean(taus)) if taus.size > 1 else math.nan,
        f"{prefix}_vmax": vmax,
    }


def _stopped(prefix: str, exc: Exception) -> dict[str, Any]:
    return {f"{prefix}_stopped": str(exc)[:120]}


def _point_setup(params: dict[str, Any], seed: int) -> dict[str, Any]:
    """The data of one robustness point: graph, initial states, zeta, the sigma-free rule."""
    from consensus_verify.graphs import laplacian as _lap
    from consensus_verify.graphs import left_null_vector

    adj = np.asarray(params["adjacency"], dtype=float)
    x0, xh0 = initial_states_in(adj.shape[0], seed, float(params["pos_range"]), float(params["vel_range"]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        dyn = DynamicTrigger(BHAT, pi=params["pi"], beta=params["beta"], nu=params["nu"], h0=params["h0"])
    return {"adj": adj, "x0": x0, "xh0": xh0, "zeta": left_null_vector(_lap(adj), normalization="l2"), "dyn": dyn}


def _batched_runs(prefix: str, nets: list[Any], rules: list[Any], sets: list[dict[str, Any]], T: float,
                  n_eval: int, maxev: int) -> list[Any]:
    """simulate_batch over the points; a batch that stops (too many events) is rerun network by network."""
    from consensus_verify.sim.batched import simulate_batch
    from consensus_verify.sim.event_triggered import TooManyEventsError

    X0 = np.stack([d["x0"] for d in sets])
    Xh0 = np.stack([d["xh0"] for d in sets])
    try:
        return list(simulate_batch(nets, rules, X0, Xh0, T, n_eval=n_eval, max_events=maxev))
    except TooManyEventsError:
        out: list[Any] = []
        for b in range(len(nets)):
            try:
                out.extend(simulate_batch([nets[b]], [rules[b]], X0[b], Xh0[b], T, n_eval=n_eval, max_events=maxev))
            except TooManyEventsError as exc:
                out.append(exc)
        return out


def _single_run(prefix: str, params: dict[str, Any], d: dict[str, Any], net: Any, T: float, n_eval: int,
                maxev: int) -> Any:
    """The runs of one point that are not batched: periodic sampling, the mixed and relative readings."""
    from consensus_verify.triggering import MixedTrigger, PeriodicSampler, RelativeStaticTrigger

    if prefix == "per":
        return simulate(net, PeriodicSampler(params["period"]), d["x0"], d["xh0"], T, n_eval=n_eval)
    if prefix == "mix":
        rule: Any = MixedTrigger(BHAT, params["sigma"], d["zeta"], params["pi"], params["beta"], params["nu"],
                                 params["h0"])
    else:
        rule = RelativeStaticTrigger(BHAT, params["sigma"], d["zeta"])
    return _readings.simulate_rule(A, B, C, H, K, L_OB, d["adj"], _fast_drag, rule, d["x0"], d["xh0"], T,
                                   n_eval=n_eval, max_events=maxev)


def robust_batch(params_list: list[dict[str, Any]], seeds: list[int]) -> list[dict[str, Any]]:
    """Robustness points in one batch (the ``batch=`` function of run_sweep; rows as :func:`robust_point`).

    The sigma-free, constant-static and link-failure runs of all points go through
    :func:`consensus_verify.sim.batched.simulate_batch` (a network gives the same events alone or
    in any batch); periodic sampling (:func:`simulate`) and the mixed and relative readings
    (``_readings.simulate_rule``) run point by point.
    """
    from consensus_verify.sim.event_triggered import LinkFailure, TooManyEventsError
    from consensus_verify.triggering import StaticTrigger

    if len({float(p["horizon"]) for p in params_list}) != 1 or len({float(p["window"]) for p in params_list}) != 1:
        raise ValueError("a robustness batch needs one horizon and one window")
    T, w = float(params_list[0]["horizon"]), float(params_list[0]["window"])
    n_eval = int(round(T * 50)) + 1
    sets = [_point_setup(p, s) for p, s in zip(params_list, seeds, strict=True)]
    fails = [LinkFailure(float(f["start"]), float(f["end"]), tuple((int(i) - 1, int(j) - 1) for i, j in f["links"]))
             for f in _INPUTS["link_failures"]["intervals"]]
    nets = [EventTriggeredNetwork(A, B, C, K, L_OB, d["adj"], H=H, phi=_DRAG_OBJ) for d in sets]
    fnets = [EventTriggeredNetwork(A, B, C, K, L_OB, d["adj"], H=H, phi=_DRAG_OBJ, link_failures=fails) for d in sets]
    maxev = max(int(p.get("max_events", 20000)) for p in params_list)
    batched = {
        "dyn": _batched_runs("dyn", nets, [d["dyn"] for d in sets], sets, T, n_eval, maxev),
        "cst": _batched_runs("cst", nets, [StaticTrigger(BHAT, p["static_threshold"], 1.0) for p in params_list],
                             sets, T, n_eval, maxev),
        "fail": _batched_runs("fail", fnets, [d["dyn"] for d in sets], sets, T, n_eval, maxev),
    }
    rows = []
    for b, (params, d) in enumerate(zip(params_list, sets, strict=True)):
        out: dict[str, Any] = {"decay_condition": float(d["dyn"].decay_condition().min()), "max_events": maxev}
        results: dict[str, Any] = {k: v[b] for k, v in batched.items()}
        for prefix in ("per", "mix", "rel"):
            try:
                results[prefix] = _single_run(prefix, params, d, nets[b], T, n_eval, maxev)
            except TooManyEventsError as exc:
                results[prefix] = exc
        for prefix in ("dyn", "cst", "per", "mix", "rel", "fail"):
            res = results[prefix]
            if isinstance(res, Exception):
                out.update(_stopped(prefix, res))
                continue
            out[f"{prefix}_stopped"] = ""
            out.update(_run_metrics(res, T, w, prefix))
        rows.append(out)
    return rows


def robust_point(params: dict[str, Any], seed: int) -> dict[str, Any]:
    """One point of the robustness sweep: all readings of (16) and both static rules on one draw.

    ``params``: ``adjacency`` (a graph that fits the published zeta), ``pi, beta, nu, h0,
    sigma, static_threshold, pos_range, vel_range, horizon, window, period``; the initial
    conditions come from ``seed``.  The same rows as :func:`robust_batch` (a batch of one).
    """
    return robust_batch([params], [seed])[0]


def robustness_points(spec_inputs: dict[str, Any], ranges: dict[str, Any], family: Any, n: int,
                      seed: int, horizon: float, base: dict[str, Any]) -> list[dict[str, Any]]:
    """``n`` points: the base point first, then random draws across the plausible ranges.

    Scalars are drawn log-uniformly in ``[low, high]`` of their ``[ranges]`` entry; the graph
    uniformly among the graphs that fit the published zeta; ``nu`` uniformly.
    """
    rng = np.random.default_rng(seed)

    def logu(name: str) -> float:
        r = ranges[name]
        return float(np.exp(rng.uniform(np.log(r.low), np.log(r.high))))

    pts = [dict(base)]
    for _ in range(n - 1):
        g = int(rng.integers(len(family)))
        p = dict(base)
        p.update(
            graph_index=g,
            adjacency=np.asarray(family[g]).astype(int).tolist(),
            pi=round(logu("pi"), 4),
            beta=round(logu("beta"), 4),
            nu=round(float(rng.uniform(ranges["nu"].low, ranges["nu"].high)), 4),
            h0=round(logu("h0"), 4),
            sigma=round(float(rng.uniform(ranges["sigma"].low, ranges["sigma"].high)), 4),
            static_threshold=round(logu("static_threshold"), 4),
            pos_range=round(float(rng.uniform(ranges["position_range"].low, ranges["position_range"].high)), 3),
            vel_range=round(float(rng.uniform(ranges["velocity_range"].low, ranges["velocity_range"].high)), 3),
            ic_draw=int(rng.integers(2**31)),
        )
        pts.append(p)
    for p in pts:
        p["horizon"] = horizon
        p["version"] = ROBUSTNESS_VERSION
    return pts


def run_robustness(ctx: Any, points: list[dict[str, Any]]) -> SweepResult:
    """The robustness sweep, cached per point in ``ctx.cache_dir`` (a rerun reads the rows)."""
    _picklable_by_value()
    ctx.progress(f"robustness sweep: {len(points)} points x 6 runs")
    res = run_sweep(robust_point, points, seed=ctx.seed("robustness-sweep"), cache_dir=ctx.cache_dir,
                    n_jobs=2, progress=False, batch=robust_batch, batch_size=max(1, (len(points) + 1) // 2))
    ctx.progress(f"robustness sweep: {res.computed} computed, {res.cached} from the cache")
    return res
