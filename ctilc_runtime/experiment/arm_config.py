"""The configuration of any arm: the RA605's paper setup, or defaults and designed gains for another arm.

:func:`load_arm_config` is what every command loads.  For ``robot.model =
ra605`` (the default) it is :func:`~ctilc_runtime.experiment.runtime_config.load_runtime_config`:
the paper's setup.  For another arm (``ur5``, ``ur10``, ``panda`` or a
URDF/MJCF path, given by ``[robot] model``, ``--set robot.model=...`` or
``--robot``) the paper's per-joint values do not apply; its defaults are
derived from the arm's own model (:mod:`ctilc_runtime.experiment.arm_defaults`,
each with its reason, in ``ctilc design --json`` and the report):

* the part of the file that is the arm: ``robot.lock_joints = "auto"``
  (fingers, grippers, their mimic joints, distal prismatic joints),
  ``robot.base_link`` / ``robot.tip_link`` (:mod:`ctilc_runtime.sim.robot.chain`);
* ``trajectory.q0_deg``: a low-gravity, well-conditioned pose near the
  arm's test pose with room for the motion (:func:`~ctilc_runtime.experiment.arm_defaults.rest_pose`);
* ``trajectory.peak_deg``: the RA605's excursions, kept within a stated
  fraction of each joint's position and velocity range;
* ``mismatch.payload_*``: a stated fraction of the arm's distal mass (or of
  ``robot.rated_payload_kg``), its inertia following its mass, its COM on
  the tool frame's approach axis;
* ``disturbance.*``: an equivalent acceleration of each joint;
* ``pd.kp``/``pd.kd``, ``dob.cutoff_hz``, ``ilc.robust_cutoff_hz``:
  designed by :func:`ilc_analysis.design.gains.design_joint` from the arm's
  inertia-ratio ranges (the plant set of the configured mismatch along the
  trajectory) and the configured delay; the rule is
  :data:`ilc_analysis.design.gains.RULE`;
* ``sensors.encoder_bits = 24`` when the file has no gears (encoders on
  the joints: the joint-side resolution of the RA605's 17-bit motor
  encoders behind a ~100:1 gear);
* everything else as for the RA605 (scalars apply to every joint).

The user's file and ``--set`` still override every key; a per-joint list
must then have the arm's number of joints (the error names the key, the
expected length and the arm).
"""

from __future__ import annotations

import functools
import sys
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ilc_analysis.config.schema import Config, default_toml, load_config, parse_override, read_toml
from ilc_analysis.exceptions import ConfigError, InvalidParameter

from ctilc_runtime.experiment.arm_design import DESIGNED_KEYS, ArmDesign, arm_design
from ctilc_runtime.experiment.arm_defaults import (ArmDefaults, Derived, RA605_PEAKS_DEG, _robot, armature_defaults,
                                                   arm_robot, disturbance_defaults, payload_defaults, rest_pose,
                                                   trajectory_peaks)
from ctilc_runtime.experiment.runtime_config import RUNTIME_SCHEMA, _config_message, load_runtime_config, runtime_toml
from ctilc_runtime.sim.robot.model import ChainOptions, RobotModel

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["requested_model", "requested_chain", "load_arm_config", "ArmDesign", "arm_design", "DESIGNED_KEYS",
           "rest_pose", "arm_defaults", "arm_robot"]

_ARM_KEYS = DESIGNED_KEYS + ("trajectory.q0_deg", "disturbance.repetitive_amplitude_nm",
                             "disturbance.nonrepetitive_rms_nm")


def requested_model(path: str | Path | None, overrides: Sequence[str], robot: str | None = None) -> str:
    """``robot.model`` as the command will see it: ``--robot``, else the last ``--set``, else the file, else ra605."""
    if robot is not None:
        return str(robot)
    for text in reversed(list(overrides)):
        section, key, value = parse_override(text)
        if (section, key) == ("robot", "model"):
            return str(value)
    if path is not None:
        layer = read_toml(path, flag="--config")
        model = layer.get("robot", {}).get("model") if isinstance(layer.get("robot"), dict) else None
        if model is not None:
            return str(model)
    return "ra605"


_CHAIN_KEYS = ("lock_joints", "base_link", "tip_link", "balance_inertia")


def requested_chain(path: str | Path | None, overrides: Sequence[str]) -> ChainOptions:
    """The ``[robot]`` chain keys as the command will see them (the last ``--set``, else the file), checked by the
    schema, before the configuration itself can be loaded (they decide the number of joints)."""
    from ilc_analysis.config.schema import _validate_value

    values: dict[str, Any] = {}
    if path is not None:
        layer = read_toml(path, flag="--config")
        robot = layer.get("robot") if isinstance(layer.get("robot"), dict) else {}
        values.update({k: robot[k] for k in _CHAIN_KEYS if k in robot})
    for text in overrides:
        section, key, value = parse_override(text)
        if section == "robot" and key in _CHAIN_KEYS:
            values[key] = value
    checked = {k: _validate_value("robot", k, RUNTIME_SCHEMA["robot"][k], v) for k, v in values.items()}
    lock = checked.get("lock_joints", "auto")
    return ChainOptions(lock if isinstance(lock, str) else tuple(lock), checked.get("base_link", ""),
                        checked.get("tip_link", ""), bool(checked.get("balance_inertia", False)))




def _base_layers(model: str) -> list[dict[str, Any]]:
    """The paper's and the runtime's defaults without their RA605 per-joint values."""
    layers = [tomllib.loads(default_toml()), tomllib.loads(runtime_toml())]
    for layer in layers:
        for dotted in _ARM_KEYS:
            section, key = dotted.split(".")
            layer.get(section, {}).pop(key, None)
    layers[1]["robot"]["model"] = model
    layers[1]["robot"]["gear_ratios"] = "file"
    return layers


def _first_layer(robot: RobotModel) -> dict[str, Any]:
    """The defaults the derived ones depend on: the rest pose, the encoders, placeholders for the gains."""
    desired = np.radians([RA605_PEAKS_DEG[i % len(RA605_PEAKS_DEG)] for i in range(robot.n_joints)])
    q0 = rest_pose(robot, peak_rad=desired)
    layer: dict[str, Any] = {"trajectory": {"q0_deg": np.degrees(q0).round(6).tolist()},
                             # placeholders, replaced by the design (wn = 50 rad/s, the paper's cutoffs' order)
                             "pd": {"kp": 2500.0, "kd": 100.0}, "dob": {"cutoff_hz": 15.0},
                             "ilc": {"robust_cutoff_hz": 10.0},
                             # placeholders, replaced by the derived defaults (they need q0 first)
                             "disturbance": {"repetitive_amplitude_nm": 0.0, "nonrepetitive_rms_nm": 0.0}}
    if np.all(np.asarray(robot.gear_ratios) == 1.0):
        # No gears in the file: the encoders sit on the joints.  24 bits per joint revolution is the joint-side
        # resolution of the RA605's 17-bit motor encoders behind a ~100:1 gear (2^17 x 100 ~ 2^23.6).
        layer["sensors"] = {"encoder_bits": 24}
    return layer


def arm_defaults(config: Config, *, include_explicit: bool = False) -> ArmDefaults:
    """The defaults derived from ``config``'s arm (module docstring), each with its reason; keys the user gave
    are left out unless ``include_explicit``."""
    robot = arm_robot(config)
    q0 = np.radians(config.get("trajectory.q0_deg"))
    rated = config["robot"].get("rated_payload_kg")
    settings = {"frequencies_hz": config.get("trajectory.frequencies_hz"), "duration_s": config.get(
        "experiment.duration_s"), "dt_s": config.get("sampling.T_s"), "ramp_s": config.get("trajectory.ramp_s")}
    armature_key, armature = armature_defaults(robot, q0)
    if "robot.armature_kgm2" in config.explicit:        # the user's (or "file"): what the arm then has
        given = config.get("robot.armature_kgm2")
        armature = np.asarray(robot.armature_kgm2 if isinstance(given, str) else given, dtype=float)
    payload_keys, payload = payload_defaults(
        robot, q0, rated_payload_kg=rated, armature_kgm2=armature,
        mass_kg=config.get("mismatch.payload_mass_kg") if "mismatch.payload_mass_kg" in config.explicit else None)
    values = [Derived("trajectory.q0_deg", list(config.get("trajectory.q0_deg")),
                      "rest pose: per joint the test pose value or +-90 deg from it, inside the inner 80 % of the "
                      "range with room for the motion; the one with the least gravity load (gravity torque over torque limit, largest joint) "
                      "whose tool Jacobian has a condition number below 100"),
              armature_key, *payload_keys, *disturbance_defaults(robot, q0, armature_kgm2=armature)]
    if config.get("trajectory.kind") == "file":       # the file's motion: no pose or excursion of the multi-sine
        values = [d for d in values if d.key != "trajectory.q0_deg"]
    else:
        values.append(trajectory_peaks(robot, q0, settings, armature_kgm2=armature, payload=payload))
    if np.all(np.asarray(robot.gear_ratios) == 1.0):
        values.append(Derived("sensors.encoder_bits", 24, "no gears in the file: encoders on the joints; 24 bits "
                              "per joint revolution is the joint-side resolution of the RA605's 17-bit motor "
                              "encoders behind a ~100:1 gear"))
    if include_explicit:
        return ArmDefaults(tuple(values))
    return ArmDefaults(tuple(d for d in values if d.key not in config.explicit))


def load_arm_config(path: str | Path | None = None, overrides: Sequence[str] = (), *,
                    robot: str | None = None, design: bool = True) -> Config:
    """The configuration of the arm the command is about (module docstring).

    Parameters
    ----------
    path : str or Path, optional
        A TOML file.
    overrides : sequence of str
        ``SECTION.KEY=VALUE`` strings.
    robot : str, keyword-only, optional
        ``--robot``: overrides ``robot.model``.
    design : bool, keyword-only
        Design the gains the user did not give (another arm only).
    """
    model = requested_model(path, overrides, robot)
    overrides = list(overrides) + ([f"robot.model={_toml_string(model)}"] if robot is not None else [])
    if model == "ra605":
        return load_runtime_config(path, overrides)
    chain = requested_chain(path, overrides)
    try:
        arm = _robot(model, chain)
    except InvalidParameter as exc:
        raise ConfigError(str(exc)) from None
    layers = _base_layers(model) + [_first_layer(arm)]

    def load(layers_: list[dict[str, Any]]) -> Config:
        return load_config(path, overrides, schema=RUNTIME_SCHEMA, defaults=layers_, n_joints=arm.n_joints,
                           arm=model)

    cfg = load(layers)
    try:
        layers.append(arm_defaults(cfg, include_explicit=True).layer())
    except InvalidParameter as exc:          # e.g. a trajectory the multi-sine refuses: named by its keys
        raise ConfigError(_config_message(str(exc))) from None
    cfg = load(layers)
    if design and not all(k in cfg.explicit for k in DESIGNED_KEYS):
        layers.append(arm_design(cfg).layer())
        cfg = load(layers)
    return cfg


def _toml_string(text: str) -> str:
    """A TOML basic string of ``text`` (paths with backslashes or quotes survive ``--set`` parsing)."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'
