"""Your own plant and graph through consensus_verify: a script to copy and edit.

Run it with ``python examples/own_plant_and_graph.py``. It

1. builds a graph from an edge list (stating which index sends to which), checks that it is
   balanced and computes its mirror-graph rate (Olfati-Saber & Murray 2004);
2. for continuous-time agents with a uniform communication delay: the exact delay margin,
   the characteristic roots and an exact simulation (method of steps) on both sides of it;
3. for sampled-data agents with random delay and packet loss (Fan et al.): a certified
   H-infinity consensus gain by synthesize(), re-checked without the solver by certify();
4. runs a hypothesis property over random balanced digraphs with the library's strategies.

Edit the block marked "YOUR DATA". Every number printed is computed here; nothing is looked up.
"""

from __future__ import annotations

import math
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy: small matrices, one BLAS thread

import numpy as np  # noqa: E402
from hypothesis import given, settings  # noqa: E402

from consensus_verify import delay, graphs  # noqa: E402
from consensus_verify.sim.delayed import fitted_decay_rate, oscillation_frequency, simulate  # noqa: E402
from consensus_verify.synthesis.sampled_hinf import (  # noqa: E402
    SampledConsensusProblem,
    certify,
    synthesize,
)
from consensus_verify.testing.balanced import balanced_digraphs  # noqa: E402

# ---------------------------------------------------------------------------------- YOUR DATA
# agents: double integrators x = (position, velocity), force input, disturbance on the force
A = np.array([[0.0, 1.0], [0.0, 0.0]])
B = np.array([[0.0], [1.0]])
C = np.array([[1.0, 0.0]])  # performance output: the position
G = np.array([[0.0], [1.0]])
K_CONTINUOUS = np.array([[1.0, 2.0]])  # u_i = K sum_j a_ij (x_j(t - tau) - x_i(t - tau))
# the graph: (sender, receiver) pairs, agents numbered from 1 -- a directed ring with two chords
EDGES = [(1, 2), (2, 3), (3, 4), (4, 1), (1, 3), (3, 1)]
# sampled-data network (Fan et al.): period T, delay range, arrival rate of the packets
T, TAU_RANGE, ETA = 0.1, (0.0, 0.05), 0.9
FORM = "generic"  # the F(tau) decomposition; a double integrator is a Jordan block, so not "centred"
# ------------------------------------------------------------------------------------------


def graph_part() -> dict[str, float]:
    adj = graphs.adjacency_from_edges(EDGES, direction="sends-to")
    assert graphs.is_balanced(adj), "these edges do not form a balanced digraph"
    lams = graphs.laplacian_eigenvalues(adj)  # raises if there is no spanning tree
    return {"mirror_lambda2": graphs.mirror_lambda2(adj), "re_lambda2": float(np.min(lams.real)),
            "n_agents": float(adj.shape[0])}


def delayed_part(seed: int = 0) -> dict[str, float]:
    adj = graphs.adjacency_from_edges(EDGES, direction="sends-to")
    lams = graphs.laplacian_eigenvalues(adj)
    tau_star = delay.delay_margin(A, B, K_CONTINUOUS, lams)
    x0 = np.random.default_rng(seed).normal(size=(adj.shape[0], 2))
    out = {"tau_star": tau_star}
    for name, factor in (("below", 0.9), ("above", 1.1)):
        tau = factor * tau_star
        sa = delay.spectral_abscissa(A, B, K_CONTINUOUS, lams, tau)  # rightmost root, all modes
        horizon = min(200.0, 10.0 / abs(sa))
        res = simulate(A, B, K_CONTINUOUS, adj, x0, tau, horizon)
        d = res.disagreement()
        out[f"rate_{name}"] = fitted_decay_rate(res.t, d, t_start=horizon / 2)
        out[f"root_rate_{name}"] = -sa
        out[f"frequency_{name}"] = oscillation_frequency(res.t, d, t_start=horizon / 2)
    return out


def sampled_part(n_grid: int = 41) -> dict[str, float]:
    # Fan et al.'s reduction handles one eigenvalue lambda of the reduced Laplacian per
    # subsystem; here a gain is synthesised for the smallest real eigenvalue and certified
    # for every eigenvalue of the graph (the gain must work for all of them).
    directed = graphs.adjacency_from_edges(EDGES, direction="sends-to")
    adj = 0.5 * (directed + directed.T)  # its mirror graph: undirected, a real spectrum
    lams = np.sort(graphs.laplacian_eigenvalues(adj).real)
    prob = SampledConsensusProblem.create(A, B, C, G, float(lams[0]), T, TAU_RANGE, ETA, case="A", form=FORM)
    res = synthesize(prob, n_grid=n_grid)
    out = {"alpha": res.alpha, "gamma": res.gamma, "certified_at_lambda_min": float(res.certificate.valid)}
    ok = 0
    for lam in np.unique(np.round(lams, 12)):
        p_l = SampledConsensusProblem.create(A, B, C, G, float(lam), T, TAU_RANGE, ETA, case="A", form=FORM)
        ok += certify(p_l, res.K, res.P, res.gamma, res.alpha_1, res.alpha_2, n_grid=n_grid).valid
    out["lambdas_certified"] = float(ok)
    out["lambdas_distinct"] = float(len(np.unique(np.round(lams, 12))))
    return out


@settings(max_examples=10, deadline=None, derandomize=True)
@given(balanced_digraphs(min_nodes=3, max_nodes=5, weighted=True))
def property_margin_positive_and_rate_bounded(adjacency: np.ndarray) -> None:
    """On every balanced digraph: a finite positive delay margin, and Re lambda >= lambda_2 of the mirror graph."""
    lams = graphs.laplacian_eigenvalues(adjacency)
    assert 0 < delay.delay_margin(A, B, K_CONTINUOUS, lams) < math.inf
    assert np.min(lams.real) >= graphs.mirror_lambda2(adjacency) - 1e-10


def main() -> dict[str, dict[str, float]]:
    results = {"graph": graph_part(), "delayed": delayed_part(), "sampled": sampled_part()}
    property_margin_positive_and_rate_bounded()
    for part, values in results.items():
        print(part)
        for k, v in values.items():
            print(f"  {k:26s} {v:.6g}")
    print("property over balanced digraphs: passed")
    return results


if __name__ == "__main__":
    main()
