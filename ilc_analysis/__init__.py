"""ilc_analysis: symbolic and numeric frequency-domain analysis of CT + DOB + PD + ILC loops.

No simulation, no files, no CLI: :mod:`ctilc_runtime` builds on this package.
"""

from .analysis import Analysis, analyze
from .config import Config, load_config
from .discretize import discretize, impulse_invariant, tustin, zoh
from .exceptions import (ConditionViolated, ConfigError, CtilcError, ILCDiverged, InvalidParameter, InvalidType,
                         SimulationDiverged)
from .gain_check import GainCheck, check_gain_pair
from .ilc import Convergence, LearningLaw, convergence, error_operator, make_law, simulate_trials
from .ilc_filters import RobustFilter, learning_operator, robust_filter
from .lifted import LiftedAnalysis, lifted_analysis, lifted_converged_error
from .norms import NormResult, linf_norm
from .operators import Advanced
from .dob import DobFilters, QFilter, design_q, dob_filters
from .dob_cutoff import cutoff_report, max_stable_cutoff
from .sampled import (DiscreteDob, SampledLoop, delay_line, discretize_dob, paper_sampled_loops, pd_discrete, plant_zoh,
                      sampled_loop, sampled_loop_ss)
from .loops import PdGains, loop_G, loop_Gr, paper_gains
from .properties import SystemProperties, Verdict, system_properties
from .systems import Lti, as_lti, feedback_unity, from_zpk, series

__all__ = [
    "Lti", "as_lti", "from_zpk", "series", "feedback_unity",
    "PdGains", "loop_G", "loop_Gr", "paper_gains",
    "impulse_invariant", "zoh", "tustin", "discretize",
    "Verdict", "SystemProperties", "system_properties",
    "GainCheck", "check_gain_pair",
    "RobustFilter", "robust_filter", "learning_operator", "LearningLaw", "make_law", "error_operator",
    "Convergence", "convergence", "simulate_trials", "LiftedAnalysis", "lifted_analysis", "lifted_converged_error",
    "NormResult", "linf_norm", "Advanced",
    "QFilter", "design_q", "DobFilters", "dob_filters", "max_stable_cutoff", "cutoff_report",
    "DiscreteDob", "discretize_dob", "pd_discrete", "plant_zoh", "delay_line", "SampledLoop", "sampled_loop",
    "sampled_loop_ss", "paper_sampled_loops",
    "Config", "load_config", "Analysis", "analyze",
    "CtilcError", "InvalidParameter", "InvalidType", "ConfigError", "ConditionViolated",
    "SimulationDiverged", "ILCDiverged",
]
