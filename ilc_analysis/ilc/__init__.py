"""Iterative learning control: the laws, their filters, and their trial-to-trial convergence.

:mod:`~ilc_analysis.ilc.convergence` holds the law object
(:class:`LearningLaw`), the paper's plant-inversion law, the error operator
Q (1 - z L P) and its certified norm; :mod:`~ilc_analysis.ilc.filters` the
robust filters Q (causal or zero-phase Butterworth) and learning filters L;
:mod:`~ilc_analysis.ilc.laws` the P-type, PD-type, any-LTI and gradient laws;
:mod:`~ilc_analysis.ilc.norm_optimal` norm-optimal ILC;
:mod:`~ilc_analysis.ilc.lifted` the finite-trial (lifted) operator, matrix-free;
:mod:`~ilc_analysis.ilc.coupled` the coupled n-joint condition
||Q (I - z L P_W)||_inf < 1; :mod:`~ilc_analysis.ilc.configured_law` the law
a configuration names; :mod:`~ilc_analysis.ilc.learning_locus` zLP against the
convergence disc and :mod:`~ilc_analysis.ilc.coupled_response` sigma_max of the coupled
operator over frequency (figure data).  Imports :mod:`ilc_analysis.systems`,
:mod:`ilc_analysis.norms`, :mod:`ilc_analysis.dob` and the foundation.
"""

from ilc_analysis.ilc.configured_law import configured_law
from ilc_analysis.ilc.convergence import (Convergence, LearningLaw, convergence, error_operator, learner_stability,
                                         make_law, simulate_trials)
from ilc_analysis.ilc.coupled import CoupledCondition, coupled_condition, coupled_error_operator, coupled_plant
from ilc_analysis.ilc.coupled_response import CoupledResponse, coupled_response
from ilc_analysis.ilc.learning_locus import LearningLocus, learning_locus
from ilc_analysis.ilc.filters import RobustFilter, learning_operator, robust_filter, unit_filter
from ilc_analysis.ilc.laws import GradientLaw, gradient_law, lti_law, p_law, pd_law, tf_to_lti
from ilc_analysis.ilc.lifted import LiftedAnalysis, lifted_analysis, lifted_converged_error, lifted_operator
from ilc_analysis.ilc.norm_optimal import NormOptimalLaw, norm_optimal_law

__all__ = [
    "LearningLaw", "make_law", "p_law", "pd_law", "lti_law", "tf_to_lti", "GradientLaw", "gradient_law",
    "NormOptimalLaw", "norm_optimal_law", "configured_law",
    "RobustFilter", "robust_filter", "unit_filter", "learning_operator",
    "error_operator", "Convergence", "convergence", "learner_stability", "simulate_trials",
    "LiftedAnalysis", "lifted_analysis", "lifted_operator", "lifted_converged_error",
    "CoupledCondition", "coupled_condition", "coupled_error_operator", "coupled_plant",
    "CoupledResponse", "coupled_response", "LearningLocus", "learning_locus",
]
