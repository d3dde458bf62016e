"""The arm: model sources (RA605 MJCF, example-robot-data, any URDF/MJCF), two-engine loader, mismatch, disturbance."""

from ctilc_runtime.sim.robot.disturbance import DisturbanceConfig, DisturbanceTrial, disturbance_trial
from ctilc_runtime.sim.robot.mismatch import (Mismatch, NominalFriction, apply_payload, clear_payload,
                                              nominal_friction, nominal_friction_torque, nominal_pin_model,
                                              set_payload)
from ctilc_runtime.sim.robot.model import (ACTUATOR_NAMES, DEFAULT_XML_PATH, FLANGE_BODY, JOINT_NAMES, MAX_JOINTS,
                                           PAYLOAD_BODY, TOOL_FRAME, DriveOverrides, RobotModel, check_engine_agreement,
                                           load_robot, substeps_for)
from ctilc_runtime.sim.robot.sources import BUILTIN_ROBOTS, RobotSource, robot_source

__all__ = [
    "RobotModel", "load_robot", "substeps_for", "check_engine_agreement", "DriveOverrides",
    "DEFAULT_XML_PATH", "JOINT_NAMES", "ACTUATOR_NAMES", "FLANGE_BODY", "TOOL_FRAME", "PAYLOAD_BODY", "MAX_JOINTS",
    "BUILTIN_ROBOTS", "RobotSource", "robot_source",
    "Mismatch", "set_payload", "apply_payload", "clear_payload", "nominal_pin_model",
    "NominalFriction", "nominal_friction", "nominal_friction_torque",
    "DisturbanceConfig", "DisturbanceTrial", "disturbance_trial",
]
