"""Design from the analysis: PD/DOB gains for a new arm, the robust filter's cutoff per joint and for
the coupled arm, and the stated gain rules of every ILC law.

:mod:`~ilc_analysis.design.gains` (gains in the paper's structure),
:mod:`~ilc_analysis.design.q_cutoff` (Q's cutoff against the converged error
and the robust condition), :mod:`~ilc_analysis.design.q_coupled` (the coupled
condition at designed cutoffs), :mod:`~ilc_analysis.design.law_rules` (rule
gains from the nominal model).  The top of the package: it may import
:mod:`ilc_analysis.analysis` and everything below.
"""

from ilc_analysis.design.gains import JointDesign, design_joint
from ilc_analysis.design.law_rules import RULE_LAWS, rule_gains, rule_overrides
from ilc_analysis.design.q_coupled import CoupledQDesign, coupled_design
from ilc_analysis.design.q_cutoff import JointQDesign, design_cutoff

__all__ = ["JointDesign", "design_joint", "JointQDesign", "design_cutoff", "CoupledQDesign", "coupled_design",
           "RULE_LAWS", "rule_gains", "rule_overrides"]
