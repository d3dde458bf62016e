"""The gains of another arm, designed joint by joint from its plant set (``ctilc design``).

:func:`arm_design` takes the arm's inertia-ratio ranges along the trajectory
(:func:`~ctilc_runtime.experiment.arm_plants.arm_plant_set`) and designs
each joint by :func:`ilc_analysis.design.gains.design_joint` (rule
:data:`~ilc_analysis.design.gains.RULE`).  When a joint has no design, the
error names the joint (index and name), its nominal and true inertia with
the payload's and the armature's share, and the keys that would change it.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Any

from ilc_analysis import limits
from ilc_analysis.config.schema import Config
from ilc_analysis.design.gains import RULE, JointDesign, design_joint
from ilc_analysis.exceptions import ConfigError, InvalidParameter

from ctilc_runtime.experiment.arm_defaults import arm_robot
from ctilc_runtime.experiment.arm_plants import JointInertia, arm_plant_set, joint_inertias

__all__ = ["DESIGNED_KEYS", "ArmDesign", "arm_design", "REMEDY_KEYS"]

#: Keys the design fills in when the user gives none.
DESIGNED_KEYS = ("pd.kp", "pd.kd", "dob.cutoff_hz", "ilc.robust_cutoff_hz")
#: What a user can change when a joint has no design (named in the refusal).
REMEDY_KEYS = ("mismatch.payload_mass_kg / mismatch.payload_inertia_kgm2 (a lighter payload)",
               "robot.armature_kgm2 (the drives' reflected rotor inertia, absent from URDF files)",
               "pd.kp, pd.kd, dob.cutoff_hz, ilc.robust_cutoff_hz (gains given instead of designed)",
               "trajectory.amplitude_scale (a smaller motion, a narrower inertia-ratio range)")


@dataclass(frozen=True)
class ArmDesign:
    """Designed gains of every joint with the rule and the plant they were designed for.

    Attributes
    ----------
    model : str
        ``robot.model``.
    joints : tuple of JointDesign
        Per joint, the designed gains and the figures that decided them.
    alpha_ranges : tuple of (float, float)
        Per joint, the inertia-ratio range of the plant set (before the design's widening).
    alpha_sources : tuple of str
        Per joint, where that range came from.
    delay_samples : int
        The configured delay (samples).
    dt_s : float
        Sampling period (s).
    inertias : tuple of JointInertia
        Per joint, the nominal and true inertia at q_d(0) (kg m^2).
    """

    model: str
    joints: tuple[JointDesign, ...]
    alpha_ranges: tuple[tuple[float, float], ...]
    alpha_sources: tuple[str, ...]
    delay_samples: int
    dt_s: float
    inertias: tuple[JointInertia, ...] = field(default=())

    def layer(self) -> dict[str, Any]:
        """The designed values as a configuration layer."""
        return {"pd": {"kp": [j.kp for j in self.joints], "kd": [j.kd for j in self.joints]},
                "dob": {"cutoff_hz": [j.dob_cutoff_hz for j in self.joints]},
                "ilc": {"robust_cutoff_hz": [j.ilc_cutoff_hz for j in self.joints]}}

    def to_dict(self) -> dict[str, Any]:
        """JSON of ``ctilc design`` (``joints[i]`` adds ``inertia`` and ``inertia_ratio_source``)."""
        rows = []
        for i, (j, a) in enumerate(zip(self.joints, self.alpha_ranges)):
            row = {"joint": i + 1, "inertia_ratio_range": list(a), **j.to_dict()}
            if i < len(self.alpha_sources):
                row["inertia_ratio_source"] = self.alpha_sources[i]
            if i < len(self.inertias):
                row["inertia"] = self.inertias[i].to_dict()
            rows.append(row)
        return {"robot": self.model, "rule": RULE, "dt_s": self.dt_s, "delay_samples": self.delay_samples,
                "joints": rows}


@functools.lru_cache(maxsize=64)
def _design_one(dt_s: float, delay: int, alpha_range: tuple[float, float]) -> JointDesign:
    return design_joint(dt_s=dt_s, alpha_range=alpha_range, delay_samples=delay)


def arm_design(config: Config) -> ArmDesign:
    """Design the joints of ``config``'s arm (its plant set, sampling period and delay).

    Raises
    ------
    ConfigError
        ``plant.delay_samples`` beyond the design's bound, or a joint without a design (named with its inertia
        and the keys that would change it).
    """
    model = config.get("robot.model")
    delay = config.get("plant.delay_samples")
    if delay > limits.DESIGN_DELAY_SAMPLES[1]:          # refused before any work (issue 27: 274 s at 20)
        raise ConfigError(f"plant.delay_samples: expected at most {limits.DESIGN_DELAY_SAMPLES[1]} to design the gains "
                          f"of {model} (the design's exact stability test costs O((5 + delay)^6)), "
                          f"got {delay}; give pd.kp, pd.kd, dob.cutoff_hz and ilc.robust_cutoff_hz instead")
    ps = arm_plant_set(config)
    ranges = tuple((float(lo), float(hi)) for lo, hi in zip(ps.alpha_min, ps.alpha_max))
    sources = tuple(ps.joint_dict(i)["inertia_ratio_source"] for i in range(len(ranges)))
    dt = config.get("sampling.T_s")
    inertias = joint_inertias(config)
    joints = []
    for i, r in enumerate(ranges):
        try:
            joints.append(_design_one(dt, delay, r))
        except InvalidParameter as exc:
            name = arm_robot(config).joint_names[i]
            raise ConfigError(f"robot.model: no design for joint {i + 1} ({name}) of {model}: {exc}; its "
                              f"{inertias[i].sentence()}; change {'; '.join(REMEDY_KEYS)}") from None
    return ArmDesign(model, tuple(joints), ranges, sources, delay, dt, inertias)
