"""The configuration of any arm: the RA605's paper setup, or defaults and designed gains for another arm.

:func:`load_arm_config` is what every command loads.  For ``robot.model =
ra605`` (the default) it is :func:`~ctilc_runtime.experiment.runtime_config.load_runtime_config`:
the paper's setup.  For another arm (``ur5``, ``ur10``, ``panda`` or a
URDF/MJCF path, given by ``[robot] model``, ``--set robot.model=...`` or
``--robot``) the paper's per-joint values do not apply; its defaults are

* ``trajectory.q0_deg``: a low-gravity, well-conditioned pose near the
  arm's test pose (:func:`rest_pose`);
* ``disturbance.repetitive_amplitude_nm``: 1 % of each joint's torque limit
  (of |G(q0)| + 1 N m where the file gives none), ``nonrepetitive_rms_nm``
  20 % of that -- the RA605's proportions;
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
import pinocchio as pin

from ilc_analysis import limits
from ilc_analysis.config.schema import Config, default_toml, load_config, parse_override, read_toml
from ilc_analysis.design.gains import RULE, JointDesign, design_joint
from ilc_analysis.exceptions import ConfigError, InvalidParameter

from ctilc_runtime.experiment.runtime_config import RUNTIME_SCHEMA, load_runtime_config, runtime_toml
from ctilc_runtime.sim.robot.model import RobotModel, check_pose, load_robot

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["requested_model", "load_arm_config", "ArmDesign", "arm_design", "DESIGNED_KEYS", "rest_pose"]

#: Keys the design fills in when the user gives none.
DESIGNED_KEYS = ("pd.kp", "pd.kd", "dob.cutoff_hz", "ilc.robust_cutoff_hz")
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


@functools.lru_cache(maxsize=8)
def _robot(model: str) -> RobotModel:
    return load_robot(model=model)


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


def rest_pose(robot: RobotModel, *, max_condition: float = 100.0) -> np.ndarray:
    """The arm's default nominal pose: low gravity load, away from singularities.

    Candidates per joint: the test pose value c_i of :func:`check_pose` and
    c_i +- pi/2 (kept inside the inner 80 % of the range); the pose chosen
    minimises max_i |G_i(q)| / (joint torque limit_i) (|G_i| where the file
    gives no limit) among those whose tool Jacobian has a condition number
    below ``max_condition`` (ties: the first in candidate order, c_i first).
    """
    import itertools

    base = check_pose(robot)
    lo, hi = robot.position_limits_rad[:, 0], robot.position_limits_rad[:, 1]
    span = np.where(np.isfinite(lo) & np.isfinite(hi) & (hi > lo), hi - lo, np.inf)   # unlimited hinge: inf
    cands = [[c for c in (b, b + np.pi / 2, b - np.pi / 2) if not np.isfinite(s) or
              lo_ + 0.1 * s <= c <= hi_ - 0.1 * s] for b, lo_, hi_, s in zip(base, lo, hi, span)]
    model, data = robot.pin_model, robot.pin_model.createData()
    limit = np.asarray(robot.joint_torque_limit_nm, dtype=float)
    scale = np.where(np.isfinite(limit), limit, 1.0)
    best, best_q = np.inf, base
    for q in itertools.product(*cands):
        q = np.asarray(q)
        load = float(np.max(np.abs(pin.computeGeneralizedGravity(model, data, q)) / scale))
        if load >= best:
            continue
        jac = np.asarray(pin.computeFrameJacobian(model, data, q, robot.tool_frame_id,
                                                  pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)).reshape(6, -1)   # 1 joint: (6,)
        s = np.linalg.svd(jac, compute_uv=False)
        if s[-1] > 0 and s[0] / s[min(len(s), jac.shape[1]) - 1] < max_condition:
            best, best_q = load, q
    return best_q


def _arm_layer(robot: RobotModel) -> dict[str, Any]:
    q0 = rest_pose(robot)
    limit = np.asarray(robot.joint_torque_limit_nm, dtype=float)
    g0 = np.abs(pin.computeGeneralizedGravity(robot.pin_model, robot.pin_model.createData(), q0)) + 1.0
    rep = 0.01 * np.where(np.isfinite(limit), limit, g0)
    layer: dict[str, Any] = {"trajectory": {"q0_deg": np.degrees(q0).round(6).tolist()},
            "disturbance": {"repetitive_amplitude_nm": rep.round(6).tolist(),
                            "nonrepetitive_rms_nm": (0.2 * rep).round(6).tolist()},
            # placeholders, replaced by the design (wn = 50 rad/s, the paper's cutoffs' order)
            "pd": {"kp": 2500.0, "kd": 100.0}, "dob": {"cutoff_hz": 15.0}, "ilc": {"robust_cutoff_hz": 10.0}}
    if np.all(np.asarray(robot.gear_ratios) == 1.0):
        # No gears in the file: the encoders sit on the joints.  24 bits per joint revolution is the joint-side
        # resolution of the RA605's 17-bit motor encoders behind a ~100:1 gear (2^17 x 100 ~ 2^23.6).
        layer["sensors"] = {"encoder_bits": 24}
    return layer


class ArmDesign:
    """Designed gains of every joint with the rule and the plant they were designed for."""

    def __init__(self, model: str, joints: Sequence[JointDesign], alpha_ranges: Sequence[tuple[float, float]],
                 delay_samples: int, dt_s: float) -> None:
        self.model, self.joints, self.alpha_ranges = model, tuple(joints), tuple(alpha_ranges)
        self.delay_samples, self.dt_s = delay_samples, dt_s

    def layer(self) -> dict[str, Any]:
        """The designed values as a configuration layer."""
        return {"pd": {"kp": [j.kp for j in self.joints], "kd": [j.kd for j in self.joints]},
                "dob": {"cutoff_hz": [j.dob_cutoff_hz for j in self.joints]},
                "ilc": {"robust_cutoff_hz": [j.ilc_cutoff_hz for j in self.joints]}}

    def to_dict(self) -> dict[str, Any]:
        """JSON of ``ctilc design``."""
        return {"robot": self.model, "rule": RULE, "dt_s": self.dt_s, "delay_samples": self.delay_samples,
                "joints": [{"joint": i + 1, "inertia_ratio_range": list(a), **j.to_dict()}
                           for i, (j, a) in enumerate(zip(self.joints, self.alpha_ranges))]}


@functools.lru_cache(maxsize=16)
def _design(model: str, dt_s: float, delay: int, ranges: tuple[tuple[float, float], ...]) -> tuple[JointDesign, ...]:
    return tuple(design_joint(dt_s=dt_s, alpha_range=r, delay_samples=delay) for r in ranges)


def arm_design(config: Config) -> ArmDesign:
    """Design the joints of ``config``'s arm (its plant set, sampling period and delay)."""
    from ctilc_runtime.experiment.arm_plants import arm_plant_set

    delay = config.get("plant.delay_samples")
    if delay > limits.DESIGN_DELAY_SAMPLES[1]:          # refused before any work (issue 27: 274 s at 20)
        raise ConfigError(f"plant.delay_samples: expected at most {limits.DESIGN_DELAY_SAMPLES[1]} to design the gains "
                          f"of {config.get('robot.model')} (the design's exact stability test costs O((5 + delay)^6)), "
                          f"got {delay}; give pd.kp, pd.kd, dob.cutoff_hz and ilc.robust_cutoff_hz instead")
    ps = arm_plant_set(config)
    ranges = tuple((float(lo), float(hi)) for lo, hi in zip(ps.alpha_min, ps.alpha_max))
    dt, delay = config.get("sampling.T_s"), config.get("plant.delay_samples")
    try:
        joints = _design(config.get("robot.model"), dt, delay, ranges)
    except InvalidParameter as exc:
        raise ConfigError(f"robot.model: no design for {config.get('robot.model')}: {exc}") from None
    return ArmDesign(config.get("robot.model"), joints, ranges, delay, dt)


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
    try:
        arm = _robot(model)
    except InvalidParameter as exc:
        raise ConfigError(str(exc)) from None
    base = _base_layers(model)
    layers = base + [_arm_layer(arm)]
    cfg = load_config(path, overrides, schema=RUNTIME_SCHEMA, defaults=layers, n_joints=arm.n_joints, arm=model)
    if design and not all(k in cfg.explicit for k in DESIGNED_KEYS):
        layers.append(arm_design(cfg).layer())
        cfg = load_config(path, overrides, schema=RUNTIME_SCHEMA, defaults=layers, n_joints=arm.n_joints, arm=model)
    return cfg


def _toml_string(text: str) -> str:
    """A TOML basic string of ``text`` (paths with backslashes or quotes survive ``--set`` parsing)."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'
