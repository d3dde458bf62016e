"""Certified norms: H-infinity / L-infinity norms as verified intervals, and certified root isolation.

:mod:`~ilc_analysis.norms.certified` brackets ||G||_inf by an interval whose
upper end is verified by a level test on a structured pencil (no unit-circle
eigenvalue at that level), independently of the optimizer that found the
lower end; :mod:`~ilc_analysis.norms.kernels` holds its numeric kernels,
:mod:`~ilc_analysis.norms.grid` its independent dense-grid cross-check, and
:mod:`~ilc_analysis.norms.roots` the certified isolation of the roots of a
scalar function on an interval.  Imports only :mod:`ilc_analysis.systems`
and the foundation.
"""

from ilc_analysis.norms.certified import NormResult, certified_hinf, grid_norm, linf_norm
from ilc_analysis.norms.roots import Isolation, ScalarFunction, isolate_roots, refine_root

__all__ = ["NormResult", "certified_hinf", "linf_norm", "grid_norm",
           "ScalarFunction", "Isolation", "isolate_roots", "refine_root"]
