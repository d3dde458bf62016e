"""The simulated arm and the controller on it.

Owns the robot model files and their loading into MuJoCo (true plant) and
Pinocchio (nominal model) (:mod:`~ctilc_runtime.sim.robot`), model mismatch
and disturbance, the sensors (encoders, velocity differencing, delay), the
trajectory, the control law (CT + PD + DOB + ILC feed-forward,
:mod:`~ctilc_runtime.sim.controller`) and one closed-loop trial
(:mod:`~ctilc_runtime.sim.trial`).  May import :mod:`ilc_analysis` and
:mod:`ctilc_runtime.output`; never ``experiment``, ``report`` or ``cli``,
and never plotting.
"""

from ctilc_runtime.sim.controller import ControllerSettings, LinearLaw, linear_law
from ctilc_runtime.sim.robot import (DisturbanceConfig, Mismatch, RobotModel, check_engine_agreement, load_robot,
                                     nominal_pin_model)
from ctilc_runtime.sim.trajectory import Trajectory, TrajectoryConfig, multisine_trajectory
from ctilc_runtime.sim.trial import ClosedLoop, LoopState

__all__ = ["RobotModel", "load_robot", "check_engine_agreement", "nominal_pin_model", "Mismatch", "DisturbanceConfig",
           "ControllerSettings", "LinearLaw", "linear_law", "Trajectory", "TrajectoryConfig", "multisine_trajectory",
           "ClosedLoop", "LoopState"]
