"""Verdicts with reasons: the lemma's gain checks, pathological sampling, the minimum-phase region,
the convergence notions of a law, plant sets, and every verdict of one operating point.

:mod:`~ilc_analysis.verdicts.gain_check` (one PD gain pair),
:mod:`~ilc_analysis.verdicts.pathological_sampling` (sampling and the
invertibility of the learning filter), :mod:`~ilc_analysis.verdicts.min_phase_region`
with :mod:`~ilc_analysis.verdicts.region_forms` (where the sampled PD loops
stay minimum phase), :mod:`~ilc_analysis.verdicts.law_convergence` (frequency,
lifted and asymptotic convergence of a law side by side),
:mod:`~ilc_analysis.verdicts.siso_case` (one SISO case from coefficient
lists), :mod:`~ilc_analysis.verdicts.plant_set` (the inertia ratios an arm
presents) and :mod:`~ilc_analysis.verdicts.operating_point` (all verdicts of
one point, cheap enough to sweep).  Imports every theory sub-package below it
(systems, norms, dob, ilc).
"""

from ilc_analysis.verdicts.gain_check import GainCheck, check_gain_pair
from ilc_analysis.verdicts.law_convergence import LawVerdicts, WorstCase, law_verdicts, worst_case
from ilc_analysis.verdicts.min_phase_region import RegionMap, minimum_phase_region
from ilc_analysis.verdicts.operating_point import PointParams, PointVerdicts, evaluate_point, evaluate_points
from ilc_analysis.verdicts.pathological_sampling import (InvertibilityVerdict, SamplingVerdict, invertibility_verdict,
                                                        sampling_verdict)
from ilc_analysis.verdicts.plant_set import PlantSet
from ilc_analysis.verdicts.siso_case import siso_case

__all__ = [
    "GainCheck", "check_gain_pair", "SamplingVerdict", "sampling_verdict", "InvertibilityVerdict",
    "invertibility_verdict", "RegionMap", "minimum_phase_region", "LawVerdicts", "law_verdicts", "WorstCase", "worst_case", "siso_case",
    "PlantSet", "PointParams", "PointVerdicts", "evaluate_point", "evaluate_points",
]
