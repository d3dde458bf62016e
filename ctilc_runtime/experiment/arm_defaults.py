"""Defaults derived from another arm's own model, each with the reason it is stated by.

The RA605's paper setup sizes its payload, disturbance and trajectory for
the RA605 (a 2 kg payload on a 5 kg-rated arm, 0.05-1.5 N m of disturbance,
6-10 deg of motion).  Applied to another arm those numbers mean nothing (a
2 kg payload is 58x the inertia of the xArm7's last link).  For another arm
each default is derived from its file instead, by the rules below; every
value and its reason are stated in ``ctilc design --json`` (``defaults``) and
in the report, and any of them is overridden by giving its key.

* **Payload** (``mismatch.payload_*``): :data:`RATED_FRACTION` of a rated
  payload the user gives (``robot.rated_payload_kg``; the RA605's 2 of 5 kg),
  else :data:`DISTAL_FRACTION` of the arm's distal mass (the mass the last
  joint moves: the link the tool is mounted on and everything below it).  A
  solid sphere of the RA605 payload's density (2 kg in r = 0.05 m), so its
  inertia follows its mass (0.4 m r^2); its COM one radius out of the tool
  frame along the approach axis (from the last joint's axis to the tool
  frame, or that axis itself when the tool frame lies on it).
  The mass is lowered (its inertia and COM following it) until the payload
  adds at most :data:`PAYLOAD_MAX_ADDED` (100 %) to every joint's inertia
  M_ii(q0) (the RA605's paper payload adds 50-100 % on its joints 3-5): a
  file without its drives' armature leaves the wrist joints so light that
  half the distal mass would multiply their inertia (kinova's joint 4 by 8)
  and the gains normalised per joint would then couple the joints into an
  unstable loop.
* **Armature** (``robot.armature_kgm2``), only when the file gives none: a
  joint whose file friction per inertia exceeds the RA605's largest
  (viscous b/M_ii(q0) > :data:`VISCOUS_PER_INERTIA_MAX_1_S`, Coulomb
  Fc/M_ii(q0) > :data:`COULOMB_PER_INERTIA_MAX_RAD_S2`) has a geared
  drive's friction without its reflected rotor inertia (xArm7's last joint:
  1 N m of Coulomb friction on 1.5e-4 kg m^2, 7000 rad/s^2): it gets the
  armature that brings both ratios down to the RA605's medians
  (:data:`VISCOUS_PER_INERTIA_MEDIAN_1_S`, :data:`COULOMB_PER_INERTIA_MEDIAN_RAD_S2`).
  Other joints keep the file's 0 (stated, with the key to give it).
* **Disturbance** (``disturbance.repetitive_amplitude_nm``,
  ``nonrepetitive_rms_nm``): an equivalent acceleration of every joint,
  tau_i = :data:`DISTURBANCE_ACCEL_RAD_S2` x M_ii(q0) of the model file (the
  RA605's median of tau_i / M_ii(q0)), non-repetitive
  :data:`NONREPETITIVE_FRACTION` of that.  Not a fraction of the file's
  effort limit: those are often placeholders.
* **Trajectory** (``trajectory.q0_deg``, ``trajectory.peak_deg``): the
  RA605's peak excursions (8, 6, 8, 10, 10, 10 deg), each lowered so that it
  keeps at most :data:`POSITION_FRACTION` of the distance from q0 to the
  joint's nearer position limit and its peak velocity at most
  :data:`VELOCITY_FRACTION` of the joint's velocity limit (the velocity of
  the multi-sine evaluated, not bounded), then lowered joint by joint
  until the torque the motion needs (the file's dynamics with the derived
  armature and payload, and its friction) exceeds the static load (gravity
  and payload at q0, Coulomb friction) by at most :data:`TORQUE_FRACTION`
  of what each joint's torque limit leaves above it, the rest left to
  feedback, the disturbance and the DOB; the rest pose q0 leaves room for
  those excursions where the range allows.
"""

from __future__ import annotations

import copy
import functools
import itertools
import math
from dataclasses import dataclass
from typing import Any, Mapping

import mujoco
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ilc_analysis.config.schema import Config

from ctilc_runtime.experiment.runtime_config import chain_options
from ctilc_runtime.sim.robot.agreement import check_pose
from ctilc_runtime.sim.robot.model import ChainOptions, RobotModel, load_robot
from ctilc_runtime.sim.trajectory import TrajectoryConfig, evaluate, multisine_phases

__all__ = ["DISTAL_FRACTION", "RATED_FRACTION", "PAYLOAD_DENSITY_KG_M3", "DISTURBANCE_ACCEL_RAD_S2",
           "NONREPETITIVE_FRACTION", "POSITION_FRACTION", "VELOCITY_FRACTION", "RA605_PEAKS_DEG", "PAYLOAD_MAX_ADDED",
           "VISCOUS_PER_INERTIA_MAX_1_S", "VISCOUS_PER_INERTIA_MEDIAN_1_S", "COULOMB_PER_INERTIA_MAX_RAD_S2",
           "COULOMB_PER_INERTIA_MEDIAN_RAD_S2", "TORQUE_FRACTION", "armature_defaults", "Payload", "Derived",
           "ArmDefaults", "distal_mass_kg", "approach_axis", "payload_defaults", "disturbance_defaults",
           "trajectory_peaks", "rest_pose", "file_inertia_diag", "arm_robot"]

#: Payload as a fraction of the distal mass (the mass the last joint moves).
DISTAL_FRACTION = 0.5
#: Payload as a fraction of a rated payload the user gives: the RA605's 2 kg of its 5 kg rating.
RATED_FRACTION = 0.4
#: Density of the payload sphere (kg/m^3): the RA605's 2 kg payload is a solid sphere of r = 0.05 m.
PAYLOAD_DENSITY_KG_M3 = 2.0 / (4.0 / 3.0 * math.pi * 0.05 ** 3)
#: Repetitive disturbance as an acceleration of each joint (rad/s^2): the RA605's median tau_i / M_ii(q0)
#: (its six joints: 0.69 to 3.99 rad/s^2).
DISTURBANCE_ACCEL_RAD_S2 = 1.7
#: Non-repetitive RMS / repetitive amplitude (the RA605's proportion).
NONREPETITIVE_FRACTION = 0.2
#: Largest share of the distance from q0 to a joint's nearer position limit the motion uses.
POSITION_FRACTION = 0.5
#: Largest share of a joint's velocity limit the motion's peak velocity uses.
VELOCITY_FRACTION = 0.5
#: The RA605's peak excursions (deg), joint i taking entry i mod 6.
RA605_PEAKS_DEG = (8.0, 6.0, 8.0, 10.0, 10.0, 10.0)
#: Largest increase of a joint's inertia M_ii(q0) by the default payload (1.0: +100 %).
PAYLOAD_MAX_ADDED = 1.0
#: The RA605's largest and median viscous friction per inertia b_i / M_ii(q0) (1/s) over its six joints.
VISCOUS_PER_INERTIA_MAX_1_S = 16.0
VISCOUS_PER_INERTIA_MEDIAN_1_S = 4.35
#: The RA605's largest and median Coulomb friction per inertia Fc_i / M_ii(q0) (rad/s^2).
COULOMB_PER_INERTIA_MAX_RAD_S2 = 24.0
COULOMB_PER_INERTIA_MEDIAN_RAD_S2 = 5.06
#: Share of what a joint's torque limit leaves above the static load (gravity, payload, Coulomb) the default motion
#: may need; the rest is left to feedback, the disturbance, the DOB and the learning.
TORQUE_FRACTION = 0.25


@functools.lru_cache(maxsize=8)
def _robot(model: str, chain: ChainOptions = ChainOptions("auto")) -> RobotModel:
    return load_robot(model=model, chain=chain)


def arm_robot(config: Config) -> RobotModel:
    """The arm of ``config`` as its file gives it (cached; no payload, no mismatch)."""
    return _robot(config.get("robot.model"), chain_options(config))


@dataclass(frozen=True)
class Derived:
    """One derived default: its configuration key, value and reason."""

    key: str
    value: Any
    reason: str


@dataclass(frozen=True)
class ArmDefaults:
    """The derived defaults of one arm (keys the user gave are not among them)."""

    values: tuple[Derived, ...]

    def layer(self) -> dict[str, dict[str, Any]]:
        """The values as a configuration layer."""
        out: dict[str, dict[str, Any]] = {}
        for d in self.values:
            section, key = d.key.split(".")
            out.setdefault(section, {})[key] = d.value
        return out

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """``{key: {"value", "reason"}}`` (``ctilc design --json`` ``defaults``)."""
        return {d.key: {"value": d.value, "reason": d.reason} for d in self.values}

    def merged(self, other: "ArmDefaults") -> "ArmDefaults":
        """Both sets, ``other`` winning on a shared key."""
        keys = {d.key for d in other.values}
        return ArmDefaults(tuple(d for d in self.values if d.key not in keys) + other.values)


def _subtree(m: mujoco.MjModel, body: int) -> list[int]:
    out = []
    for b in range(1, m.nbody):
        x = b
        while x > 0 and x != body:
            x = int(m.body_parentid[x])
        if x == body:
            out.append(b)
    return out


def distal_mass_kg(robot: RobotModel) -> float:
    """Mass the last joint moves (kg): its body and every body below it, the payload carrier excluded."""
    m = robot.mj_model
    bodies = [b for b in _subtree(m, int(m.jnt_bodyid[robot.n_joints - 1])) if b != robot.flange_body_id]
    return float(np.sum(m.body_mass[bodies]))


def approach_axis(robot: RobotModel) -> tuple[NDArray[np.float64], str]:
    """Unit approach axis in the payload carrier's frame, and how it was found.

    The direction from the last joint's axis to the carrier's origin (perpendicular offset and offset along
    the axis together: the way the tool points out of the arm), or the last joint's axis when the carrier
    lies on it within 1 mm.  Both are rigid in the carrier's frame, so any pose gives them (q = 0 here).
    """
    m = robot.mj_model
    data = mujoco.MjData(m)
    mujoco.mj_kinematics(m, data)
    mujoco.mj_comPos(m, data)
    j = robot.n_joints - 1
    rot = data.xmat[robot.flange_body_id].reshape(3, 3)
    d = data.xpos[robot.flange_body_id] - data.xanchor[j]
    if np.linalg.norm(d) > 1e-3:
        u, how = d / np.linalg.norm(d), "from the last joint's axis to the tool frame"
    else:
        u, how = np.array(data.xaxis[j]), "along the last joint's axis (the tool frame lies on it)"
    local = rot.T @ u
    return local / np.linalg.norm(local), how


@dataclass(frozen=True)
class Payload:
    """A payload sphere: mass (kg), COM in the carrier's frame (m), principal moment (kg m^2), radius (m)."""

    mass_kg: float
    com_m: tuple[float, float, float]
    inertia_kgm2: float
    radius_m: float


def _sphere(robot: RobotModel, mass_kg: float) -> Payload:
    """The payload of ``mass_kg`` at the RA605 payload's density, one radius out along the approach axis."""
    radius = (3.0 * mass_kg / (4.0 * math.pi * PAYLOAD_DENSITY_KG_M3)) ** (1.0 / 3.0) if mass_kg > 0 else 0.0
    axis, _ = approach_axis(robot)
    return Payload(float(mass_kg), tuple(float(x) for x in (radius * axis).round(9)),
                   round(0.4 * mass_kg * radius ** 2, 12), radius)


def payload_added_inertia(robot: RobotModel, q_rad: NDArray[np.float64], payload: Payload) -> NDArray[np.float64]:
    """Per joint, what ``payload`` adds to M_ii(q) of the true plant (kg m^2): MuJoCo's ``mj_fullM`` on a copy of
    the arm with the payload written into its carrier, minus the arm without it."""
    from ctilc_runtime.sim.robot.mismatch import set_payload

    def diag(m: mujoco.MjModel) -> NDArray[np.float64]:
        data = mujoco.MjData(m)
        data.qpos[:] = q_rad
        mujoco.mj_forward(m, data)
        full = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, data, full)
        return np.diag(full).copy()

    loaded = copy.deepcopy(robot.mj_model)
    set_payload(loaded, body_id=robot.flange_body_id, mass_kg=payload.mass_kg, com_m=payload.com_m,
                inertia_kgm2=(payload.inertia_kgm2,) * 3)
    return diag(loaded) - diag(robot.mj_model)


def payload_defaults(robot: RobotModel, q0_rad: NDArray[np.float64], *, rated_payload_kg: float | None = None,
                     mass_kg: float | None = None, armature_kgm2: NDArray[np.float64] | None = None
                     ) -> tuple[tuple[Derived, ...], Payload]:
    """The payload keys and the payload (module docstring); ``mass_kg``: a mass the user gave (its inertia and COM
    follow it, uncapped); ``armature_kgm2``: the derived armature the inertia cap counts."""
    if mass_kg is not None:
        mass, why = float(mass_kg), "given (mismatch.payload_mass_kg)"
    elif rated_payload_kg is not None:
        mass = RATED_FRACTION * float(rated_payload_kg)
        why = f"{RATED_FRACTION:g} x robot.rated_payload_kg = {rated_payload_kg:g} kg (the RA605's 2 of 5 kg)"
    else:
        distal = distal_mass_kg(robot)
        mass = DISTAL_FRACTION * distal
        why = (f"{DISTAL_FRACTION:g} x the distal mass {distal:.4g} kg (moved by the last joint "
               f"{robot.joint_names[-1]!r}; give robot.rated_payload_kg to size it by the arm's rating)")
    if mass_kg is None and mass > 0:
        inertia = file_inertia_diag(robot, q0_rad) + (0.0 if armature_kgm2 is None else np.asarray(armature_kgm2))
        share = payload_added_inertia(robot, q0_rad, _sphere(robot, mass)) / inertia
        if np.max(share) > PAYLOAD_MAX_ADDED:
            j = int(np.argmax(share))
            lo, hi = 0.0, mass
            for _ in range(40):                       # the added inertia grows with the mass: bisection
                mid = 0.5 * (lo + hi)
                ok = np.max(payload_added_inertia(robot, q0_rad, _sphere(robot, mid)) / inertia) <= PAYLOAD_MAX_ADDED
                lo, hi = (mid, hi) if ok else (lo, mid)
            why += (f"; lowered from {mass:.4g} kg so that it adds at most {100 * PAYLOAD_MAX_ADDED:.0f} % to every "
                    f"joint's inertia M_ii(q0) (it added {100 * share[j]:.0f} % to joint {j + 1} "
                    f"{robot.joint_names[j]!r}; the RA605's payload adds 50-100 % on its joints 3-5)")
            mass = lo
    payload = _sphere(robot, mass)
    axis, how = approach_axis(robot)
    shape = (f"a solid sphere of the RA605 payload's density ({PAYLOAD_DENSITY_KG_M3:.0f} kg/m^3): r = "
             f"{payload.radius_m:.4g} m")
    derived = (Derived("mismatch.payload_mass_kg", round(mass, 9), why),
               *(Derived(f"mismatch.payload_com_{c}_m", v, f"one payload radius ({payload.radius_m:.4g} m) out of "
                         f"the tool frame {robot.tool_name!r} along its approach axis ({how}): "
                         f"{np.round(axis, 4).tolist()}" if c == "x" else "as mismatch.payload_com_x_m")
                 for c, v in zip("xyz", payload.com_m)),
               Derived("mismatch.payload_inertia_kgm2", payload.inertia_kgm2, f"0.4 m r^2 of {shape}"))
    return derived, payload


def armature_defaults(robot: RobotModel, q0_rad: NDArray[np.float64]) -> tuple[Derived, NDArray[np.float64]]:
    """``robot.armature_kgm2`` when the file gives none (module docstring), and the armature it stands for."""
    if np.any(np.asarray(robot.armature_kgm2) > 0):
        return (Derived("robot.armature_kgm2", "file", "the file's (its actuators' or joints' armature)"),
                np.asarray(robot.armature_kgm2, dtype=float))
    inertia = file_inertia_diag(robot, q0_rad)
    b, fc = np.asarray(robot.viscous_friction_nm_s_rad), np.asarray(robot.coulomb_friction_nm)
    flagged = (b / inertia > VISCOUS_PER_INERTIA_MAX_1_S) | (fc / inertia > COULOMB_PER_INERTIA_MAX_RAD_S2)
    if not np.any(flagged):
        return (Derived("robot.armature_kgm2", "file", "the file gives no armature (URDF has no field for it): 0, a "
                        "direct drive; a geared drive's reflected rotor inertia J_m N^2 often dominates the wrist "
                        "joints' inertia: give robot.armature_kgm2"), np.zeros(robot.n_joints))
    need = np.maximum(b / VISCOUS_PER_INERTIA_MEDIAN_1_S, fc / COULOMB_PER_INERTIA_MEDIAN_RAD_S2) - inertia
    armature = np.where(flagged, np.maximum(need, 0.0), 0.0)
    names = ", ".join(f"{robot.joint_names[i]} (b/M {b[i] / inertia[i]:.3g} 1/s, Fc/M {fc[i] / inertia[i]:.3g} "
                      f"rad/s^2)" for i in np.flatnonzero(flagged))
    why = (f"the file gives friction but no armature, and on {names} its friction per inertia M_ii(q0) exceeds the "
           f"RA605's largest ({VISCOUS_PER_INERTIA_MAX_1_S:g} 1/s, {COULOMB_PER_INERTIA_MAX_RAD_S2:g} rad/s^2): a "
           f"geared drive's friction without its reflected rotor inertia; those joints get the armature that brings "
           f"both down to the RA605's medians ({VISCOUS_PER_INERTIA_MEDIAN_1_S:g} 1/s, "
           f"{COULOMB_PER_INERTIA_MEDIAN_RAD_S2:g} rad/s^2), the others 0; give robot.armature_kgm2 when it is known")
    return Derived("robot.armature_kgm2", [float(f"{x:.6g}") for x in armature], why), armature


def file_inertia_diag(robot: RobotModel, q_rad: NDArray[np.float64]) -> NDArray[np.float64]:
    """M_ii(q) of the model file (kg m^2): Pinocchio's ``crba`` with the file's armature, no payload, no mismatch."""
    return np.diag(pin.crba(robot.pin_model, robot.pin_model.createData(), np.asarray(q_rad, dtype=float))).copy()


def disturbance_defaults(robot: RobotModel, q0_rad: NDArray[np.float64], *,
                         armature_kgm2: NDArray[np.float64] | None = None) -> tuple[Derived, ...]:
    """The disturbance amplitudes (module docstring); ``armature_kgm2``: a derived armature M_ii includes."""
    inertia = file_inertia_diag(robot, q0_rad) + (0.0 if armature_kgm2 is None else np.asarray(armature_kgm2))
    rep = DISTURBANCE_ACCEL_RAD_S2 * inertia
    why = (f"{DISTURBANCE_ACCEL_RAD_S2:g} rad/s^2 x M_ii(q0) of the arm (file and armature; an equivalent "
           f"acceleration of every joint, the RA605's median; M_ii = {', '.join(f'{x:.3g}' for x in inertia)} kg m^2)")
    return (Derived("disturbance.repetitive_amplitude_nm", [float(f"{x:.6g}") for x in rep], why),
            Derived("disturbance.nonrepetitive_rms_nm", [float(f"{x:.6g}") for x in NONREPETITIVE_FRACTION * rep],
                    f"{NONREPETITIVE_FRACTION:g} x the repetitive amplitude (the RA605's proportion)"))


def _room(robot: RobotModel, q0_rad: NDArray[np.float64]) -> NDArray[np.float64]:
    lo, hi = robot.position_limits_rad[:, 0], robot.position_limits_rad[:, 1]
    return np.minimum(q0_rad - lo, hi - q0_rad)              # inf for a joint without range


def _rows(n: int, k: int) -> tuple[tuple[float, ...], ...]:
    """The RA605's component proportions per joint (equal shares for another number of components), summing to 1."""
    base = TrajectoryConfig()
    rows = [base.amplitudes_deg[i % len(base.amplitudes_deg)] for i in range(n)]
    if k != len(base.frequencies_hz):
        rows = [(1.0,) * k for _ in range(n)]
    return tuple(tuple(a / sum(r) for a in r) for r in rows)


def _multisine(settings: Mapping[str, Any], q0_rad: NDArray[np.float64], peak_rad: NDArray[np.float64]
               ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """q, q', q'' (rad, rad/s, rad/s^2) of the multi-sine with these peaks, as the runtime builds it."""
    n, freqs = len(q0_rad), tuple(settings["frequencies_hz"])
    k = len(freqs)
    base = TrajectoryConfig()
    amps = tuple(tuple(math.degrees(p) * a for a in row) for row, p in zip(_rows(n, k), peak_rad))
    phases = base.phases_rad if (n, k) == (len(base.phases_rad), len(base.frequencies_hz)) else multisine_phases(n, k)
    cfg = TrajectoryConfig(duration_s=settings["duration_s"], dt_s=settings["dt_s"], ramp_s=settings["ramp_s"],
                           q0_deg=tuple(np.degrees(q0_rad)), frequencies_hz=freqs, amplitudes_deg=amps,
                           phases_rad=phases)
    return evaluate(cfg, np.arange(cfg.n_samples) * cfg.dt_s)


def _loaded_model(robot: RobotModel, armature: NDArray[np.float64], payload: Payload | None) -> pin.Model:
    """The file's Pinocchio model with the derived armature and the payload appended to the last joint (placed as
    MuJoCo places its carrier: both engines agree on world poses)."""
    model = pin.Model(robot.pin_model)
    model.armature = np.asarray(robot.pin_model.armature) + armature
    if payload is not None and payload.mass_kg > 0:
        data, pdata = mujoco.MjData(robot.mj_model), model.createData()
        mujoco.mj_kinematics(robot.mj_model, data)
        pin.forwardKinematics(model, pdata, np.zeros(model.nq))
        carrier = pin.SE3(data.xmat[robot.flange_body_id].reshape(3, 3).copy(),
                          data.xpos[robot.flange_body_id].copy())
        inertia = pin.Inertia(payload.mass_kg, np.asarray(payload.com_m), np.eye(3) * payload.inertia_kgm2)
        model.appendBodyToJoint(model.njoints - 1, inertia, pdata.oMi[model.njoints - 1].inverse() * carrier)
    return model


def _peak_torque(robot: RobotModel, model: pin.Model, q: NDArray[np.float64], qd: NDArray[np.float64],
                 qdd: NDArray[np.float64]) -> NDArray[np.float64]:
    """Per joint, max over every sample of the motion of |rnea + friction| (N m)."""
    data = model.createData()
    worst = np.zeros(robot.n_joints)
    for k in range(q.shape[0]):
        tau = pin.rnea(model, data, q[k], qd[k], qdd[k]) + robot.coulomb_friction_nm * np.sign(qd[k]) \
            + robot.viscous_friction_nm_s_rad * qd[k]
        worst = np.maximum(worst, np.abs(tau))
    return worst


def _torque_factors(robot: RobotModel, model: pin.Model, q0_rad: NDArray[np.float64], peak: NDArray[np.float64],
                    settings: Mapping[str, Any]) -> tuple[NDArray[np.float64], str]:
    """Per joint the factor s_i <= 1 on ``peak`` whose motion needs at most the static load (gravity and payload at
    q0, Coulomb friction: what any motion needs) plus TORQUE_FRACTION of what the limit leaves above it.

    Each joint over its budget is lowered by budget / excess of its own torque (the motion's torque of a joint
    is mostly its own acceleration's); what the joints still couple is then removed by one common factor found by
    bisection."""
    limit = np.asarray(robot.joint_torque_limit_nm, dtype=float)
    static = np.abs(pin.computeGeneralizedGravity(model, model.createData(), q0_rad)) + robot.coulomb_friction_nm
    if np.any(static >= limit):
        j = int(np.argmax(static / limit))
        return np.ones_like(peak), (f"; the static load of joint {j + 1} ({static[j]:.3g} N m: gravity, payload, "
                                    f"Coulomb friction) already exceeds its torque limit {limit[j]:.3g} N m: not "
                                    f"lowered for torque")
    budget = TORQUE_FRACTION * (limit - static)
    excess = lambda f: _peak_torque(robot, model, *_multisine(settings, q0_rad, f * peak)) - static   # noqa: E731
    first = excess(np.ones_like(peak))
    if np.all(first <= budget):
        return np.ones_like(peak), ""
    factors = np.where(first > budget, budget / np.maximum(first, 1e-300), 1.0)
    lo, hi = 0.0, 1.0
    if not np.all(excess(factors) <= budget):
        for _ in range(20):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if np.all(excess(mid * factors) <= budget) else (lo, mid)
        factors = lo * factors
    lowered = ", ".join(f"{robot.joint_names[i]} x {factors[i]:.3g}" for i in range(len(peak)) if factors[i] < 1)
    return factors, (f"; then {lowered} so that the torque the motion needs (dynamics with the armature and "
                     f"payload, friction) keeps, above the static load, within {100 * TORQUE_FRACTION:.0f} % of what "
                     f"each joint's torque limit leaves")


def _unit_peak_velocity(settings: Mapping[str, Any], n: int) -> NDArray[np.float64]:
    """Per joint, the multi-sine's largest |velocity| (rad/s) for a peak excursion of 1 rad."""
    _, qd, _ = _multisine(settings, np.zeros(n), np.ones(n))
    return np.max(np.abs(qd), axis=0)


def trajectory_peaks(robot: RobotModel, q0_rad: NDArray[np.float64], settings: Mapping[str, Any], *,
                     armature_kgm2: NDArray[np.float64] | None = None, payload: Payload | None = None) -> Derived:
    """``trajectory.peak_deg`` (module docstring); ``settings``: frequencies_hz, duration_s, dt_s, ramp_s."""
    n = robot.n_joints
    desired = np.radians([RA605_PEAKS_DEG[i % len(RA605_PEAKS_DEG)] for i in range(n)])
    by_position = POSITION_FRACTION * np.maximum(_room(robot, q0_rad), 0.0)
    vmax = np.asarray(robot.pin_model.velocityLimit, dtype=float)
    vmax = np.where((vmax > 0) & np.isfinite(vmax), vmax, np.inf)
    by_velocity = VELOCITY_FRACTION * vmax / _unit_peak_velocity(settings, n)
    peak = np.minimum(desired, np.minimum(by_position, by_velocity))
    limited = [f"{robot.joint_names[i]} {'position' if by_position[i] <= by_velocity[i] else 'velocity'}"
               for i in range(n) if peak[i] < desired[i]]
    why = (f"the RA605's peak excursions (8, 6, 8, 10, 10, 10 deg), each keeping at most {POSITION_FRACTION:g} of the "
           f"distance from q0 to the joint's nearer position limit and a peak velocity of at most "
           f"{VELOCITY_FRACTION:g} of its velocity limit"
           + (f"; lowered by the {', '.join(limited)} limit" if limited else "; no joint lowered by them"))
    if np.any(np.isfinite(robot.joint_torque_limit_nm)):
        model = _loaded_model(robot, np.zeros(n) if armature_kgm2 is None else np.asarray(armature_kgm2), payload)
        factors, how = _torque_factors(robot, model, q0_rad, peak, settings)
        peak, why = factors * peak, why + how
    return Derived("trajectory.peak_deg", [float(math.degrees(p)) for p in peak], why)   # unrounded: the bound holds


def rest_pose(robot: RobotModel, *, peak_rad: NDArray[np.float64] | None = None,
              max_condition: float = 100.0) -> NDArray[np.float64]:
    """The arm's default nominal pose: low gravity load, away from singularities, room for the motion.

    Candidates per joint: the test pose value c_i of :func:`~ctilc_runtime.sim.robot.agreement.check_pose`
    and c_i +- pi/2, kept inside the inner 80 % of the range and, where some candidate allows it, at least
    ``peak_rad[i] / POSITION_FRACTION`` from both limits (the motion's excursion fits without lowering it);
    the pose chosen minimises max_i |G_i(q)| / (joint torque limit_i) (|G_i| where the file gives no limit)
    among those whose tool Jacobian has a condition number below ``max_condition`` (ties: the first in
    candidate order, c_i first).
    """
    base = check_pose(robot)
    lo, hi = robot.position_limits_rad[:, 0], robot.position_limits_rad[:, 1]
    span = np.where(np.isfinite(lo) & np.isfinite(hi) & (hi > lo), hi - lo, np.inf)   # unlimited hinge: inf
    peak = np.zeros(robot.n_joints) if peak_rad is None else np.asarray(peak_rad, dtype=float)
    cands = []
    for b, lo_, hi_, s, p in zip(base, lo, hi, span, peak):
        inner = [c for c in (b, b + np.pi / 2, b - np.pi / 2) if not np.isfinite(s) or
                 lo_ + 0.1 * s <= c <= hi_ - 0.1 * s]
        roomy = [c for c in inner if not np.isfinite(s) or min(c - lo_, hi_ - c) >= p / POSITION_FRACTION]
        cands.append(roomy or inner or [b])
    model, data = robot.pin_model, robot.pin_model.createData()
    limit = np.asarray(robot.joint_torque_limit_nm, dtype=float)
    scale = np.where(np.isfinite(limit), limit, 1.0)
    best, best_q = np.inf, np.asarray([c[0] for c in cands])
    for q in itertools.product(*cands):
        q = np.asarray(q)
        load = float(np.max(np.abs(pin.computeGeneralizedGravity(model, data, q)) / scale))
        if load >= best:
            continue
        jac = np.asarray(pin.computeFrameJacobian(model, data, q, robot.tool_frame_id,    # 1 joint: (6,)
                                                  pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)).reshape(6, -1)
        s = np.linalg.svd(jac, compute_uv=False)
        if s[-1] > 0 and s[0] / s[min(len(s), jac.shape[1]) - 1] < max_condition:
            best, best_q = load, q
    return best_q
