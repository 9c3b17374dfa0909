"""consensus_verify: check the theorems and reproduce the simulations of consensus-control papers.

Modules, one concept each:

* :mod:`consensus_verify.graphs` -- Laplacians, spanning trees, left null vectors,
  general algebraic connectivity, topology recovery, balanced digraphs, edge lists;
* :mod:`consensus_verify.delay` -- exact delay margins and characteristic roots of
  continuous-time consensus with a uniform delay;
* :mod:`consensus_verify.sampled` -- zero-order-hold discretisation with input delay;
* :mod:`consensus_verify.uncertainty` -- the F(tau) delay-uncertainty decompositions;
* :mod:`consensus_verify.closed_loop` -- augmented closed loops under delay and packet loss;
* :mod:`consensus_verify.ads` -- asynchronous dynamical systems (rates of events);
* :mod:`consensus_verify.nonlinear` -- slope-bounded nonlinearities;
* :mod:`consensus_verify.synthesis` -- certified LMI synthesis;
* :mod:`consensus_verify.sim` -- networked, event-triggered and (``sim.delayed``) continuous-time
  delayed simulation;
* :mod:`consensus_verify.claims` -- the claims ledger of a paper;
* :mod:`consensus_verify.report` -- the HTML report;
* :mod:`consensus_verify.sweep` -- parameter sweeps (joblib or Dask);
* :mod:`consensus_verify.testing.strategies` -- hypothesis strategies for your own tests
  (balanced digraphs: :mod:`consensus_verify.testing.balanced`).

Importing the package is cheap: submodules are imported on use.
"""

__version__ = "0.1.0"
