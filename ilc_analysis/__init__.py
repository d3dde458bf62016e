"""ilc_analysis: symbolic and numeric frequency-domain analysis of CT + DOB + PD + ILC loops.

No simulation, no files, no CLI: :mod:`ctilc_runtime` builds on this package.
"""

from .discretize import discretize, impulse_invariant, tustin, zoh
from .exceptions import (ConditionViolated, ConfigError, CtilcError, ILCDiverged, InvalidParameter, InvalidType,
                         SimulationDiverged)
from .gain_check import GainCheck, check_gain_pair
from .loops import PdGains, loop_G, loop_Gr, paper_gains
from .properties import SystemProperties, Verdict, system_properties
from .systems import Lti, as_lti, feedback_unity, from_zpk, series

__all__ = [
    "Lti", "as_lti", "from_zpk", "series", "feedback_unity",
    "PdGains", "loop_G", "loop_Gr", "paper_gains",
    "impulse_invariant", "zoh", "tustin", "discretize",
    "Verdict", "SystemProperties", "system_properties",
    "GainCheck", "check_gain_pair",
    "CtilcError", "InvalidParameter", "InvalidType", "ConfigError", "ConditionViolated",
    "SimulationDiverged", "ILCDiverged",
]
