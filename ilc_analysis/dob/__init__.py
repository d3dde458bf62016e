"""The disturbance observer: Q_DOB design, the filters of (5), the sampled PD + DOB loop, robust stability.

:mod:`~ilc_analysis.dob.observer` designs Q_DOB and the filters of the
paper's eq. (5) and checks their properness and the continuous loop's
internal stability; :mod:`~ilc_analysis.dob.sampled_loop` builds the loop the
runtime runs (ZOH plant, discrete PD and DOB, delay) as a discrete
state-space interconnection; :mod:`~ilc_analysis.dob.robust` gives the range
of inertia ratios it stays stable for and its margins;
:mod:`~ilc_analysis.dob.cutoff` the largest robustly stable cutoff per joint;
:mod:`~ilc_analysis.dob.loop_bode` its Bode data with gain and phase margins.
Imports :mod:`ilc_analysis.systems` and the foundation.
"""

from ilc_analysis.dob.loop_bode import LoopBode, loop_bode
from ilc_analysis.dob.cutoff import CutoffBound, CutoffReport, cutoff_report, margin_sweep, max_stable_cutoff
from ilc_analysis.dob.observer import DobFilters, QFilter, design_q, dob_filters, paper_q_filters
from ilc_analysis.dob.robust import LoopMargins, alpha_stability_interval, loop_margins, robust_stability
from ilc_analysis.dob.sampled_loop import (DiscreteDob, LoopFactor, SampledLoop, delay_line, discretize_dob,
                                          loop_factor, paper_sampled_loops, pd_discrete, plant_zoh, sampled_loop,
                                          sampled_loop_ss)

__all__ = [
    "QFilter", "design_q", "paper_q_filters", "DobFilters", "dob_filters",
    "DiscreteDob", "discretize_dob", "pd_discrete", "plant_zoh", "delay_line", "LoopFactor", "loop_factor",
    "SampledLoop", "sampled_loop", "sampled_loop_ss", "paper_sampled_loops",
    "alpha_stability_interval", "robust_stability", "LoopMargins", "loop_margins",
    "CutoffBound", "max_stable_cutoff", "CutoffReport", "cutoff_report", "margin_sweep", "LoopBode", "loop_bode",
]
