"""ctilc_runtime: the controller on a MuJoCo-simulated arm, experiments, reports and the ``ctilc`` CLI.

Sub-packages, in the only direction imports may go (each may import those
listed after it, and :mod:`ilc_analysis`):

* :mod:`ctilc_runtime.cli` -- ``main()`` and one thin module per subcommand;
* :mod:`ctilc_runtime.report` -- report assembly, HTML/Markdown, all plotting;
* :mod:`ctilc_runtime.experiment` -- configurations, jobs, validation, runtime config, sweeps;
* :mod:`ctilc_runtime.sim` -- the simulated arm and the controller on it;
* :mod:`ctilc_runtime.output` -- atomic writes, deterministic records, progress.

The names below are the public API; they are imported on first use, so
``import ctilc_runtime`` (and ``ctilc check``) does not load MuJoCo.
"""

from __future__ import annotations

import importlib
import importlib.abc
import sys
from typing import Any


class _OldPaths(importlib.abc.MetaPathFinder):
    """0.1 module paths of this package (``ctilc_runtime.experiment.config``, ...), reached only when no module
    has the name: handed to :mod:`ilc_analysis.compute.moved_modules`, imported then and not before, so that
    ``import ctilc_runtime`` stays light (the CLI installs its signal handling before the heavy imports)."""

    def find_spec(self, fullname: str, path: Any = None, target: Any = None) -> Any:
        if not fullname.startswith("ctilc_runtime."):
            return None
        from ilc_analysis.compute import moved_modules

        return moved_modules.find_spec(fullname)


if not any(isinstance(f, _OldPaths) for f in sys.meta_path):
    sys.meta_path.append(_OldPaths())

#: Public name -> module that defines it.
_API = {
    "RobotModel": "ctilc_runtime.sim.robot", "load_robot": "ctilc_runtime.sim.robot",
    "check_engine_agreement": "ctilc_runtime.sim.robot", "Mismatch": "ctilc_runtime.sim.robot",
    "DisturbanceConfig": "ctilc_runtime.sim.robot", "ControllerSettings": "ctilc_runtime.sim.controller",
    "Trajectory": "ctilc_runtime.sim.trajectory", "TrajectoryConfig": "ctilc_runtime.sim.trajectory",
    "multisine_trajectory": "ctilc_runtime.sim.trajectory", "ClosedLoop": "ctilc_runtime.sim.trial",
    "RunSettings": "ctilc_runtime.experiment.runtime_config", "load_runtime_config": "ctilc_runtime.experiment.runtime_config",
    "run_settings": "ctilc_runtime.experiment.runtime_config", "Arm": "ctilc_runtime.experiment.jobs",
    "learning_laws": "ctilc_runtime.experiment.jobs", "run_experiment": "ctilc_runtime.experiment.run",
    "ExperimentResult": "ctilc_runtime.experiment.run", "Validation": "ctilc_runtime.experiment.validation",
    "validate": "ctilc_runtime.experiment.validation", "coupling_matrix": "ctilc_runtime.experiment.validation",
    "run_sweep": "ctilc_runtime.experiment.sweep", "SweepResult": "ctilc_runtime.experiment.sweep",
    "build_report": "ctilc_runtime.report.build", "write_report": "ctilc_runtime.report.build",
    "main": "ctilc_runtime.cli",
    "__version__": "ilc_analysis",
}

__all__ = sorted(n for n in _API if n != "__version__")


def __getattr__(name: str) -> Any:
    """Import a public name from its module on first use (PEP 562)."""
    module = _API.get(name)
    if module is None:
        raise AttributeError(f"module 'ctilc_runtime' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_API))
