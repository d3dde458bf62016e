"""Linear systems: the SISO LTI object, discretization, non-causal operators, and the per-joint PD loops.

:mod:`~ilc_analysis.systems.lti` (the :class:`Lti` object, conversion to and
from python-control and scipy.signal), :mod:`~ilc_analysis.systems.discretize`
(impulse invariance, ZOH, Tustin), :mod:`~ilc_analysis.systems.operators`
(a causal system times an advance z^m), :mod:`~ilc_analysis.systems.pd_loops`
(G(s) and Gr(s) of the paper's eqs. 7 and 9),
:mod:`~ilc_analysis.systems.second_order` (their impulse-invariant images in
closed form, vectorized over gains), :mod:`~ilc_analysis.systems.properties`
(stability and minimum phase, each verdict with its reason),
:mod:`~ilc_analysis.systems.sos_filter` (second-order-section filtering) and
:mod:`~ilc_analysis.systems.symbolic` (impulse invariance in sympy).  The
bottom of the theory: it imports only the package's foundation modules.
"""

from ilc_analysis.systems.discretize import discretize, impulse_invariant, tustin, zoh
from ilc_analysis.systems.lti import Lti, as_lti, feedback_unity, from_zpk, series
from ilc_analysis.systems.operators import Advanced, delay, inverse_zpk
from ilc_analysis.systems.pd_loops import PdGains, loop_G, loop_Gr, paper_gains
from ilc_analysis.systems.properties import SystemProperties, Verdict, stability_verdict, system_properties
from ilc_analysis.systems.second_order import ImpulseInvariantPair, check_gains_vectorized, impulse_invariant_pair

__all__ = [
    "Lti", "as_lti", "from_zpk", "series", "feedback_unity",
    "impulse_invariant", "zoh", "tustin", "discretize",
    "Advanced", "delay", "inverse_zpk",
    "PdGains", "loop_G", "loop_Gr", "paper_gains",
    "ImpulseInvariantPair", "impulse_invariant_pair", "check_gains_vectorized",
    "Verdict", "SystemProperties", "system_properties", "stability_verdict",
]
