"""The cost of one experiment, refused beyond a stated budget before anything is allocated.

``ctilc run`` and ``ctilc reproduce`` call :func:`check_budget` on their
:class:`~ctilc_runtime.experiment.runtime_config.RunSettings`: the estimate is the
number of MuJoCo physics steps over every trial of every job of
:func:`~ctilc_runtime.experiment.run.plan_jobs`, and the budget is
:data:`ilc_analysis.limits.MAX_PHYSICS_STEPS`.
"""

from __future__ import annotations

from ilc_analysis import limits
from ilc_analysis.exceptions import ConfigError

from ctilc_runtime.experiment.runtime_config import RunSettings
from ctilc_runtime.experiment.run import plan_jobs

__all__ = ["physics_steps", "check_budget"]


def physics_steps(settings: RunSettings) -> int:
    """Estimated cost of one experiment: MuJoCo steps over every trial of every job."""
    per_trial = round((settings.trajectory.duration_s + settings.settle_s) / settings.timestep_s)
    return sum(j.n_trials for j in plan_jobs(settings)) * per_trial


def check_budget(settings: RunSettings) -> None:
    """Refuse an experiment whose estimated cost exceeds :data:`ilc_analysis.limits.MAX_PHYSICS_STEPS`.

    Raises
    ------
    ConfigError
        With the estimate and the keys that set it.
    """
    steps = physics_steps(settings)
    trials = sum(j.n_trials for j in plan_jobs(settings))
    if steps > limits.MAX_PHYSICS_STEPS:
        raise ConfigError(f"experiment.duration_s/settle_s/iterations, robot.timestep_s: expected at most "
                          f"{limits.MAX_PHYSICS_STEPS:.3g} physics steps in total (the budget), got an estimated "
                          f"{steps:.3g} ({trials} trials for iterations = {settings.iterations} of duration_s "
                          f"{settings.trajectory.duration_s:g} s + settle_s {settings.settle_s:g} s at timestep_s "
                          f"{settings.timestep_s:g} s)")
