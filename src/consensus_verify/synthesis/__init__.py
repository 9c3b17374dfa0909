"""LMI synthesis with certificates that are re-checked without the solver.

Modules:

The solver-independent re-check (assemble each inequality, compute its eigenvalues, state the
margin) and the guarded solve live one level up, in :mod:`consensus_verify.certificate`: they are
not specific to synthesis (``ads`` uses them too).

* :mod:`consensus_verify.synthesis.sampled_hinf` -- sampled-data H-infinity
  consensus gains under random delay and packet loss (Fan et al.).  A package:
  ``problem`` (the subsystem data), ``inequalities`` (numeric (E.1) and its forms),
  ``certification`` (:func:`~consensus_verify.synthesis.sampled_hinf.certify` of a given
  ``(K, P)``), ``dilated`` (the dilated-LMI builder ``SampledHinfSynthesis``), ``search``
  (rate search, ``synthesize``), ``paper`` (the paper's Theorem 1/2 structures and the
  Gap-2 obstruction).  Import from the package: every name is re-exported.
* :mod:`consensus_verify.synthesis.observer_consensus` -- observer and consensus
  gains for Lipschitz-type nonlinear agents (Arsal et al. 2024).  A package: ``common``,
  ``hinf`` (H-infinity norm), ``conditions`` (Theorem 1: (14), (15), (44), (45)),
  ``observer`` (LMI (44) synthesis, published observer gains), ``obstruction``,
  ``controller`` (LMI (45) synthesis), ``gains`` (published consensus gains).
"""
