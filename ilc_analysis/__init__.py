"""ilc_analysis: symbolic and numeric frequency-domain analysis of CT + DOB + PD + ILC loops.

No simulation and no CLI: :mod:`ctilc_runtime` builds on this package.  The
sub-packages follow the theory, each importing only those listed before it:

* :mod:`ilc_analysis.systems` -- the LTI object, discretization, operators, the PD loops G and Gr;
* :mod:`ilc_analysis.norms` -- certified H-infinity intervals and root isolation;
* :mod:`ilc_analysis.dob` -- the DOB's design, the sampled PD + DOB loop, robust stability, cutoffs;
* :mod:`ilc_analysis.ilc` -- learning laws, filters, convergence, lifted and coupled operators;
* :mod:`ilc_analysis.verdicts` -- gain checks, sampling, the minimum-phase region, law verdicts, sweeps;
* :mod:`ilc_analysis.config` -- the configuration and sweep-spec file formats (the only file reading);
* :mod:`ilc_analysis.analysis` -- the stability report of all joints;
* :mod:`ilc_analysis.design` -- gains, robust-filter cutoffs and law rules designed from the analysis.

Below them all, the foundation: :mod:`~ilc_analysis.exceptions`,
:mod:`~ilc_analysis.arguments` (argument checks), :mod:`~ilc_analysis.limits`,
:mod:`~ilc_analysis.paper` and :mod:`~ilc_analysis.compute` (BLAS threads, workers).
"""

#: The toolkit's version (also ``ctilc_runtime.__version__`` and the ``ctilc`` distribution's).
__version__ = "0.2.0"

from ilc_analysis.compute.moved_modules import install as _install_moved_modules

_install_moved_modules()             # 0.1 module paths import with a deprecation warning
from ilc_analysis.analysis import Analysis, analyze
from ilc_analysis.config.schema import Config, load_config
from ilc_analysis.systems.discretize import discretize, impulse_invariant, tustin, zoh
from ilc_analysis.exceptions import (ConditionViolated, ConfigError, CtilcError, ILCDiverged, InvalidParameter, InvalidType,
                         SimulationDiverged)
from ilc_analysis.verdicts.gain_check import GainCheck, check_gain_pair
from ilc_analysis.verdicts.law_convergence import LawVerdicts, WorstCase, law_verdicts, worst_case
from ilc_analysis.ilc.convergence import Convergence, LearningLaw, convergence, error_operator, make_law, simulate_trials
from ilc_analysis.ilc.filters import RobustFilter, learning_operator, robust_filter, unit_filter
from ilc_analysis.ilc.laws import GradientLaw, gradient_law, lti_law, p_law, pd_law, tf_to_lti
from ilc_analysis.ilc.norm_optimal import NormOptimalLaw, norm_optimal_law
from ilc_analysis.ilc.coupled import CoupledCondition, coupled_condition
from ilc_analysis.ilc.lifted import LiftedAnalysis, lifted_analysis, lifted_converged_error
from ilc_analysis.norms.certified import NormResult, linf_norm
from ilc_analysis.systems.operators import Advanced
from ilc_analysis.dob.observer import DobFilters, QFilter, design_q, dob_filters
from ilc_analysis.dob.cutoff import cutoff_report, max_stable_cutoff
from ilc_analysis.dob.sampled_loop import (DiscreteDob, SampledLoop, delay_line, discretize_dob, paper_sampled_loops, pd_discrete, plant_zoh,
                      sampled_loop, sampled_loop_ss)
from ilc_analysis.systems.pd_loops import PdGains, loop_G, loop_Gr, paper_gains
from ilc_analysis.systems.properties import SystemProperties, Verdict, system_properties
from ilc_analysis.systems.lti import Lti, as_lti, feedback_unity, from_zpk, series

__all__ = [
    "Lti", "as_lti", "from_zpk", "series", "feedback_unity",
    "PdGains", "loop_G", "loop_Gr", "paper_gains",
    "impulse_invariant", "zoh", "tustin", "discretize",
    "Verdict", "SystemProperties", "system_properties",
    "GainCheck", "check_gain_pair", "LawVerdicts", "law_verdicts", "WorstCase", "worst_case",
    "RobustFilter", "robust_filter", "unit_filter", "learning_operator", "LearningLaw", "make_law", "error_operator",
    "p_law", "pd_law", "lti_law", "tf_to_lti", "GradientLaw", "gradient_law", "NormOptimalLaw", "norm_optimal_law",
    "CoupledCondition", "coupled_condition",
    "Convergence", "convergence", "simulate_trials", "LiftedAnalysis", "lifted_analysis", "lifted_converged_error",
    "NormResult", "linf_norm", "Advanced",
    "QFilter", "design_q", "DobFilters", "dob_filters", "max_stable_cutoff", "cutoff_report",
    "DiscreteDob", "discretize_dob", "pd_discrete", "plant_zoh", "delay_line", "SampledLoop", "sampled_loop",
    "sampled_loop_ss", "paper_sampled_loops",
    "Config", "load_config", "Analysis", "analyze",
    "CtilcError", "InvalidParameter", "InvalidType", "ConfigError", "ConditionViolated",
    "SimulationDiverged", "ILCDiverged",
]
