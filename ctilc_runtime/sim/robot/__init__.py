"""The RA605-class arm: MJCF file, two-engine loader, mismatch and disturbance knobs."""

from ctilc_runtime.sim.robot.disturbance import DisturbanceConfig, DisturbanceTrial, disturbance_trial
from ctilc_runtime.sim.robot.mismatch import (Mismatch, NominalFriction, apply_payload, clear_payload,
                       nominal_friction, nominal_friction_torque, nominal_pin_model,
                       set_payload)
from ctilc_runtime.sim.robot.model import (ACTUATOR_NAMES, DEFAULT_XML_PATH, FLANGE_BODY, JOINT_NAMES, TOOL_FRAME,
                    RobotModel, check_engine_agreement, load_robot, substeps_for)

__all__ = [
    "RobotModel", "load_robot", "substeps_for", "check_engine_agreement",
    "DEFAULT_XML_PATH", "JOINT_NAMES", "ACTUATOR_NAMES", "FLANGE_BODY", "TOOL_FRAME",
    "Mismatch", "set_payload", "apply_payload", "clear_payload", "nominal_pin_model",
    "NominalFriction", "nominal_friction", "nominal_friction_torque",
    "DisturbanceConfig", "DisturbanceTrial", "disturbance_trial",
]
