"""LMI synthesis with certificates that are re-checked without the solver.

Modules:

The solver-independent re-check (assemble each inequality, compute its eigenvalues, state the
margin) and the guarded solve live one level up, in :mod:`consensus_verify.certificate`: they are
not specific to synthesis (``ads`` uses them too).

* :mod:`consensus_verify.synthesis.sampled_hinf` -- sampled-data H-infinity
  consensus gains under random delay and packet loss (Fan et al.).
* :mod:`consensus_verify.synthesis.observer_consensus` -- observer and consensus
  gains for Lipschitz-type nonlinear agents (Arsal et al. 2024).
"""
