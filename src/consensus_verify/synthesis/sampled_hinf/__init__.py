"""Certified sampled-data H-infinity consensus gains under random delay and packet loss (Fan et al.).

One consensus error subsystem (eigenvalue ``lambda`` of the reduced Laplacian,
:mod:`consensus_verify.closed_loop`) switches between the received event ``S1``
(rate ``eta``) and the lost event ``S2``.  Fan et al. ask for a quadratic
``V(zeta) = zeta^T P zeta`` and rates ``alpha_1, alpha_2`` with

.. math::

    \\Phi_s = [\\Psi_s, \\tilde G]^T P [\\Psi_s, \\tilde G]
    - \\operatorname{diag}(\\alpha_s^{-2} P - s\\,\\tilde C^T \\tilde C,\\; s\\gamma^2 I) < 0
    \\quad (s = 1 \\text{ for every admissible delay}),   \\qquad (E.1)

and :math:`\\alpha_1^{\\eta}\\alpha_2^{1-\\eta} > 1` (eq. (16), Lemma 2 of
Hassibi-Boyd-How).  ``s`` is the *supply scale* (default ``T``): multiplying the
supply rate ``|y|^2 - gamma^2 |w|^2`` by ``T`` is the same condition with ``P``
divided by ``T`` (same ``gamma``) and keeps ``P`` of order one.

What is here
------------
* :func:`paper_theorem_lmi`: the paper's Theorem 1 structure as reconstructed
  (``reproductions/fan/derivations.md``, "Theorem 1 as printed is infeasible", (17R)/(18R): coordinates ``[z; zbar]``, one
  Lyapunov block ``X`` for both, ``Xtil = diag(X, X)``, ``Y = K X``), solved.
* :func:`paper_theorem2_lmi`: its case-B twin (Fan et al., Theorem 2, eqs. (25)-(27) as far as
  they are readable; ``structured=True`` imposes the protocol's gain ``Kbar = [K, 0]``).
* :func:`paper_structure_obstruction`: Gap 2 as a checkable statement -- for
  *any* ``P = Q`` the received event forces ``alpha_1 <= 1`` and the lost event
  ``alpha_2 <= 1``, so (16) fails; returns the witness vectors and the computed
  ``V`` ratios.
* :class:`SampledHinfSynthesis`: the sound synthesis (E1 T1R for case A, E2 T2R
  for case B): full Lyapunov matrix ``X = P^{-1}``, slack
  ``G = [[G11, 0], [G21, G22]]``, ``L = K G11``, Petersen's lemma (Fan et al.,
  Lemma 1) with a multiplier ``epsilon`` for the delay uncertainty ``F(tau)``,
  ``gamma^2`` minimised as a variable, the rates as cvxpy ``Parameter`` s (the
  problems are built once, :meth:`SampledHinfSynthesis.solve` re-solves).
  ``mode="MS"`` is the mean-square variant.
* :func:`certify`: the solver-free certificate of ANY given ``(K, P)``.
* :mod:`~consensus_verify.synthesis.sampled_hinf.refine`: for a FIXED gain, (E.1) with
  Petersen's bound is an LMI in ``P`` (R.1), for a fixed ``P`` one in ``K`` (R.2):
  :func:`refine_gain` alternates them from the dilated gain and certifies a rate the dilated
  LMI (sufficient only, slack ``G12 = 0``) can miss; :func:`synthesize` uses it.
* :func:`synthesize_case_a`, :func:`synthesize_case_b`: search the rates, minimise
  ``gamma``, certify; :func:`max_certifiable_alpha1`.

Numerics (exact transformations only)
-------------------------------------
* **T-scaling.**  In the Schur form the ``zeta`` and ``zeta'`` rows are nearly
  equal (``Psi ~ I + O(T)``, ``alpha ~ 1 + O(T)``), which makes the LMI nearly
  singular.  The congruence ``row_zeta <- (row_zeta - row_zeta') / sqrt(T)`` (for
  the MS form with the weights ``sqrt(eta), sqrt(1-eta)``) removes that; it does
  not change the feasible set.  This is what made Clarabel reliable near the
  boundary (measured in the tests' regressions).
* **Input scaling.**  The inputs are rescaled so that ``B_lambda`` has unit
  columns (``u = S_u^{-1} u_hat``); ``K``, ``P``, ``X``, ``G`` are mapped back.
* **Margins.**  Strict LMIs are imposed as ``M >= mu I`` in the scaled form; the
  returned solution comes from a *maximum-margin* re-solve at
  ``gamma = gamma_backoff * gamma_min`` (never the boundary point of the
  minimisation), and is then certified by :func:`certify` in the original
  coordinates with the true delay dependence.
"""

from __future__ import annotations

from ...closed_loop import delay_case_of_range
from .certification import certify
from .dilated import LMISolution, SampledHinfSynthesis
from .inequalities import (
    dilated_inequality,
    ms_pform_inequality,
    petersen_pform,
    pform_inequality,
    xform_inequality,
)
from .paper import (
    ObstructionResult,
    PaperTheorem2Result,
    PaperTheoremResult,
    paper_structure_obstruction,
    paper_theorem2_lmi,
    paper_theorem_lmi,
)
from .problem import SampledConsensusProblem, check_stabilisable, input_normalisation
from .refine import (
    FixedGainLMI,
    FixedGainPoint,
    FixedLyapunovLMI,
    RefinedGain,
    best_rate_fixed_gain,
    fixed_gain_point,
    max_alpha1_fixed_gain,
    refine_gain,
)
from .search import (
    SynthesisResult,
    max_certifiable_alpha1,
    synthesize,
    synthesize_case_a,
    synthesize_case_b,
)

__all__ = [
    "SampledConsensusProblem",
    "LMISolution",
    "SynthesisResult",
    "PaperTheoremResult",
    "ObstructionResult",
    "SampledHinfSynthesis",
    "check_stabilisable",
    "delay_case_of_range",
    "pform_inequality",
    "xform_inequality",
    "dilated_inequality",
    "ms_pform_inequality",
    "petersen_pform",
    "certify",
    "input_normalisation",
    "paper_theorem_lmi",
    "paper_theorem2_lmi",
    "PaperTheorem2Result",
    "paper_structure_obstruction",
    "max_certifiable_alpha1",
    "synthesize",
    "synthesize_case_a",
    "synthesize_case_b",
    "FixedGainLMI",
    "FixedLyapunovLMI",
    "FixedGainPoint",
    "RefinedGain",
    "best_rate_fixed_gain",
    "fixed_gain_point",
    "max_alpha1_fixed_gain",
    "refine_gain",
]
