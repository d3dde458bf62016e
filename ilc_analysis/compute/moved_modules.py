"""Module paths of the flat 0.1 layout that still import, with a :class:`CtilcDeprecationWarning`.

``import ilc_analysis.laws`` (0.1) gives :mod:`ilc_analysis.ilc.laws` (0.2) itself, the same module object,
after a warning naming the new path; CHANGELOG.md lists every move.  Old names that are sub-packages now
(``ilc_analysis.dob``, ``ilc_analysis.ilc``, ...) import the sub-package; the table says where each module went.
One meta-path finder, installed when ``ilc_analysis`` or ``ctilc_runtime`` is imported.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
import warnings
from types import ModuleType

__all__ = ["MOVED_MODULES", "install", "find_spec"]

#: Old module path -> new module path (0.1 -> 0.2).
MOVED_MODULES: dict[str, str] = {
    "ilc_analysis.validation": "ilc_analysis.arguments",
    "ilc_analysis.blas_threads": "ilc_analysis.compute.blas_threads",
    "ilc_analysis.workers": "ilc_analysis.compute.workers",
    "ilc_analysis.operators": "ilc_analysis.systems.operators",
    "ilc_analysis.discretize": "ilc_analysis.systems.discretize",
    "ilc_analysis.sections": "ilc_analysis.systems.sos_filter",
    "ilc_analysis.properties": "ilc_analysis.systems.properties",
    "ilc_analysis.loops": "ilc_analysis.systems.pd_loops",
    "ilc_analysis.second_order": "ilc_analysis.systems.second_order",
    "ilc_analysis.symbolic": "ilc_analysis.systems.symbolic",
    "ilc_analysis.norm_kernels": "ilc_analysis.norms.kernels",
    "ilc_analysis.interval_roots": "ilc_analysis.norms.roots",
    "ilc_analysis.dob_robust": "ilc_analysis.dob.robust",
    "ilc_analysis.dob_cutoff": "ilc_analysis.dob.cutoff",
    "ilc_analysis.sampled": "ilc_analysis.dob.sampled_loop",
    "ilc_analysis.ilc_filters": "ilc_analysis.ilc.filters",
    "ilc_analysis.laws": "ilc_analysis.ilc.laws",
    "ilc_analysis.norm_optimal": "ilc_analysis.ilc.norm_optimal",
    "ilc_analysis.lifted": "ilc_analysis.ilc.lifted",
    "ilc_analysis.coupled": "ilc_analysis.ilc.coupled",
    "ilc_analysis.configured_law": "ilc_analysis.ilc.configured_law",
    "ilc_analysis.gain_check": "ilc_analysis.verdicts.gain_check",
    "ilc_analysis.sampling": "ilc_analysis.verdicts.pathological_sampling",
    "ilc_analysis.region": "ilc_analysis.verdicts.min_phase_region",
    "ilc_analysis.region_forms": "ilc_analysis.verdicts.region_forms",
    "ilc_analysis.plant_set": "ilc_analysis.verdicts.plant_set",
    "ilc_analysis.law_verdicts": "ilc_analysis.verdicts.law_convergence",
    "ilc_analysis.siso_case": "ilc_analysis.verdicts.siso_case",
    "ilc_analysis.sweep_spec": "ilc_analysis.config.sweep_spec",
    "ilc_analysis.q_design": "ilc_analysis.design.q_cutoff",
    "ilc_analysis.q_coupled": "ilc_analysis.design.q_coupled",
    "ilc_analysis.law_rules": "ilc_analysis.design.law_rules",
    "ctilc_runtime.experiment.config": "ctilc_runtime.experiment.runtime_config",
    "ctilc_runtime.experiment.plant_set": "ctilc_runtime.experiment.arm_plants",
    "ctilc_runtime.report.analysis": "ctilc_runtime.report.analysis_section",
    "ctilc_runtime.report.laws": "ctilc_runtime.report.laws_section",
    "ctilc_runtime.report.sweep": "ctilc_runtime.report.sweep_section",
}


class _MovedModuleFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds the old paths only; loading one puts the new module in its place in ``sys.modules``."""

    def find_spec(self, fullname: str, path=None, target=None):  # noqa: ANN001 - importlib's protocol
        if fullname not in MOVED_MODULES:
            return None
        return importlib.machinery.ModuleSpec(fullname, self)

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType | None:
        return None

    def exec_module(self, module: ModuleType) -> None:
        from ilc_analysis.exceptions import CtilcDeprecationWarning

        new = MOVED_MODULES[module.__name__]
        # stacklevel 2 past importlib's own frames (which warnings skips): the user's import statement.
        warnings.warn(f"{module.__name__} moved to {new} in 0.2.0; import {new} (the old path goes in 0.4)",
                      CtilcDeprecationWarning, stacklevel=2)
        sys.modules[module.__name__] = importlib.import_module(new)   # what the import statement returns


def install() -> None:
    """Add the finder to ``sys.meta_path`` once (idempotent)."""
    if not any(isinstance(f, _MovedModuleFinder) for f in sys.meta_path):
        sys.meta_path.append(_MovedModuleFinder())


def find_spec(fullname: str) -> importlib.machinery.ModuleSpec | None:
    """The spec of an old path (None for any other name), for a finder that defers to this one."""
    return _MovedModuleFinder().find_spec(fullname)
