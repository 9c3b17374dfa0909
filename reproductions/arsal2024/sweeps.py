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
  the same initial conditions for every point (the notes' seed 1882).
* ``random-graphs`` -- over random strongly connected digraphs of 6 to 50 agents
  (a directed cycle through a random order plus Erdos-Renyi edges, ``networkx``,
  seeded by the task's seed; initial conditions from the same seed), with the
  notes' trigger parameters.  Short horizon: the cost grows with the number of
  events, i.e. with the agents.

Measured per point: events per agent (without the initial one), the smallest
inter-event time, and two consensus times of the position disagreement
``d(t) = max_ij ||p_i - p_j||`` read on a 50 ms grid: the time after which
``d`` stays below 50 % (``t_half``) and 10 % (``t_consensus``) of ``d(0)`` for the
rest of the horizon (``inf`` if not reached; the paper defines no convergence
time).  Also whether ``beta > (1 - nu) pi``, the condition the proof of
Theorem 1 needs but the paper does not state (notes e.10).

Example data: the paper's printed K, L_ob, mu and drag coefficient (Sec. 4); the
trigger parameters, initial conditions and horizons are the notes' guesses
(``arsal2024_reconstruction.md`` section g) -- the paper gives none of them.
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
from consensus_verify.plants import auv_double_integrator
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
DRAG = float(_INPUTS["plant"]["drag_k"])  # phi(x) = -k v^3 (sign reconstructed, notes c)
BHAT = bhat_norm_from_gain(K, MU)
NOTES_TRIGGER = {"pi": 1.0, "beta": 0.6, "nu": 0.5}  # the notes' guesses (section g)
H0 = 1.0
IC_SEED = 1882  # the notes' initial conditions (section g)
HORIZON_PARAMS = 8.0  # s: d(t) falls below 10 % of d(0) after ~5 s on G* (notes' run)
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
    """Positions U(-3, 3), velocities U(-0.5, 0.5); observers at ``[y(0); 0]`` (notes g)."""
    rng = np.random.default_rng(seed)
    x0 = np.hstack([rng.uniform(-3, 3, (n_agents, 3)), rng.uniform(-0.5, 0.5, (n_agents, 3))])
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
    """One ``(pi, beta, nu)`` on G*, the notes' initial conditions (``seed`` unused: same ICs for all)."""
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
    module = sys.modules.get(__name__)
    if module is None:
        return  # not registered: cloudpickle pickles the functions by value anyway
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
    fig, axes = plt.subplots(2, len(pis), figsize=(3.2 * len(pis), 5.2), sharex=True, squeeze=False)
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
        axes[0, j].set_title(f"pi = {pi:g}", fontsize=10)
        axes[1, j].set_xlabel("beta")
        axes[1, j].set_ylim(bottom=0)
    axes[0, 0].set_ylabel("events per agent")
    axes[1, 0].set_ylabel("t_consensus (s)")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    return fig


def graph_figure(res: SweepResult) -> Any:
    """Events per agent per second and t_half over the number of agents."""
    rows = sorted(res.rows, key=lambda r: int(r["n_agents"]))
    n = [int(r["n_agents"]) for r in rows]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(7.0, 3.0))
    a1.plot(n, [_num(r["events_per_agent_per_s"]) for r in rows], "o-")
    a1.set_xlabel("agents")
    a1.set_ylabel("events per agent per second")
    a2.plot(n, [_num(r["t_half"]) for r in rows], "o-")
    a2.set_xlabel("agents")
    a2.set_ylabel("t_half (s)")
    fig.tight_layout()
    return fig


def _sweep(name: str, ctx: Any) -> SweepResult:
    func, points = SWEEPS[name]
    if ctx.quick:
        points = QUICK_POINTS[name]
    ctx.progress(f"sweep {name}: {len(points)} points")
    res = run_sweep(func, points, seed=ctx.seed(f"sweep-{name}"), n_jobs=2, progress=False)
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
        f"agents, the notes' trigger parameters, {_num(res.rows[0]['horizon']):g} s: events per "
        f"agent per second ({min(rate):.0f} to {max(rate):.0f}) and the time after which the "
        "disagreement stays below half its initial value. Table: sweep-random-graphs.csv.",
    )
