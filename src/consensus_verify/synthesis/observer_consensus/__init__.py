"""Observer-based consensus of slope-bounded nonlinear agents (Arsal et al. (2024), Thms 1-2).

The agents are ``x_i' = A x_i + H phi(x_i) + B u_i``, ``y_i = C x_i`` with the
Luenberger observer of eq. (3), ``x^_i' = A x^_i + H phi(x^_i) + B u_i + L_ob (y_i - C x^_i)``,
and the consensus gain ``K = mu B^T P``.  ``phi`` satisfies Assumption 3 with
constant ``U`` (see :mod:`consensus_verify.nonlinear`).

This module gives, for the two conditions of Theorem 1,

* **checks** of given matrices, returning :class:`~consensus_verify.certificate.Certificate`
  objects (:func:`check_condition14`, :func:`check_condition15`, :func:`check_theorem1`),
  including the requirement ``Q > I`` that the proof needs in step (40) but the
  theorem does not state;
* **synthesis** by the LMIs of Theorem 2: the observer LMI (44)
  (:func:`synthesize_observer`, ``Y = Gamma L_ob``, an exact congruence of (14)) and
  the controller LMI (45) (:func:`synthesize_controller`) both *as printed* and in the
  form that is the exact congruence of (15) -- the two differ, see :func:`lmi45_matrix`;
* an **analytic infeasibility certificate** for (45)/(15) (:func:`controller_lmi_obstruction`):
  a direction in which the LMI does not depend on ``S`` at all;
* analysis of **published gains**: is ``A - L_ob C`` Hurwitz, for which ``U`` does it satisfy
  (14) (bounded-real lemma, :func:`analyze_observer_gain`, :func:`hinf_norm`), and is a
  given ``K`` of the form ``mu B^T P`` with ``P > 0`` (:func:`factor_consensus_gain`).

Conventions.  ``zeta`` is the positive left null vector of the Laplacian
(``zeta^T L = 0``), normalised as the caller chooses (the paper: ``||zeta||_2 = 1``);
``zeta_M = max zeta_i``, ``zeta_m = min zeta_i``, ``a(L)`` the general algebraic
connectivity (Yu et al. 2010), ``kappa = 2 mu a(L) - mu^2 zeta_M ||L||^2`` and
``Lambda = ||L||^2 ||L_ob C||^2`` (spectral norms).  Every check uses
:func:`~consensus_verify.certificate.check_definite`: an inequality passes
only with an eigenvalue margin above ``tol``.
"""

from __future__ import annotations

from .common import LMI_MARGIN, check_observable
from .conditions import (
    ControllerLMIData,
    Theorem1Constants,
    check_condition14,
    check_condition15,
    check_q_above_identity,
    check_theorem1,
    condition14_matrix,
    condition15_matrix,
    lmi44_matrix,
    lmi45_matrix,
    lmi45_schur_complement,
    theorem1_constants,
)
from .controller import ControllerDesign, synthesize_controller
from .gains import GainFactorisation, consensus_spectral_abscissa, factor_consensus_gain
from .hinf import hinf_norm, hinf_norm_peak
from .observer import (
    ObserverDesign,
    ObserverGainAnalysis,
    analyze_observer_gain,
    bounded_real_certificate,
    certify_observer_gain,
    synthesize_observer,
)
from .obstruction import Obstruction, controller_lmi_obstruction

__all__ = [
    "LMI_MARGIN",
    "check_observable",
    "hinf_norm",
    "hinf_norm_peak",
    "Theorem1Constants",
    "theorem1_constants",
    "ControllerLMIData",
    "condition14_matrix",
    "check_condition14",
    "check_q_above_identity",
    "condition15_matrix",
    "check_condition15",
    "check_theorem1",
    "lmi44_matrix",
    "lmi45_matrix",
    "lmi45_schur_complement",
    "ObserverDesign",
    "synthesize_observer",
    "certify_observer_gain",
    "bounded_real_certificate",
    "ObserverGainAnalysis",
    "analyze_observer_gain",
    "ControllerDesign",
    "synthesize_controller",
    "Obstruction",
    "controller_lmi_obstruction",
    "GainFactorisation",
    "factor_consensus_gain",
    "consensus_spectral_abscissa",
]
