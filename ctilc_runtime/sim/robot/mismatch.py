"""Model mismatch between the true plant (MuJoCo) and the nominal model (Pinocchio).

The paper's uncertain term ``h = dM qdd + dC qd + dG + F(qd) - F0(qd_d)``
(after eq. (3)) is produced here by four knobs:

* a payload at the flange, present in the TRUE plant only (MuJoCo side);
* link mass / rotational-inertia scale errors of the NOMINAL model;
* an armature (reflected rotor inertia) error of the NOMINAL model;
* a nominal friction F0 that is a fraction of the true friction.

The MuJoCo payload is written in place into ``body_mass`` / ``body_inertia``
/ ``body_ipos`` / ``body_iquat`` of the flange leaf body (no recompile), then
``mj_setConst`` refreshes the derived constants (subtree masses, inverse
weights used by the friction constraint) exactly as compiling would.  The
nominal model is a modified COPY of the loaded Pinocchio model.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import mujoco
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ilc_analysis.exceptions import InvalidParameter, InvalidType
from ilc_analysis.paper import N_JOINTS
from ilc_analysis.arguments import as_float, as_float_array, positive_int

from ctilc_runtime.sim.robot.model import RobotModel

__all__ = [
    "Mismatch", "set_payload", "apply_payload", "clear_payload", "nominal_pin_model",
    "NominalFriction", "nominal_friction", "nominal_friction_torque",
]

#: Placeholder inertial of the empty flange body (MuJoCo rejects zero mass).
PLACEHOLDER_MASS_KG = 1e-6
PLACEHOLDER_INERTIA_KGM2 = 1e-12


def _per_joint(name: str, value: float | Sequence[float], n: int) -> tuple[float, ...]:
    arr = as_float_array(name, value, positive=True)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise InvalidParameter(f"{name}: expected a number or {n} values, got shape {arr.shape}")
    return tuple(float(x) for x in arr)


def _principal_inertia(name: str, value: Sequence[float]) -> tuple[float, float, float]:
    arr = as_float_array(name, value)
    if arr.shape != (3,) or np.any(arr < 0.0):
        raise InvalidParameter(f"{name}: expected 3 principal moments >= 0, got {arr}")
    a, b, c = np.sort(arr)
    if a + b < c * (1.0 - 1e-12):
        raise InvalidParameter(f"{name}: principal moments violate the triangle inequality, got {arr}")
    return (float(arr[0]), float(arr[1]), float(arr[2]))


@dataclass(frozen=True)
class Mismatch:
    """Knobs of the plant/model mismatch; defaults make CT, CT+DOB and ILC differ.

    Notes
    -----
    The defaults, and why:

    * ``payload_mass_kg = 2.0`` (40 % of the 5 kg rating), COM 0.05 m out of
      the flange: unknown to the nominal model, it gives the gravity and
      inertia error that CT alone cannot remove (largest on joints 3-5, where
      it adds 50-100 % to M0).  With ``payload_mass_kg=0`` the CT and CT+DOB
      errors come out close to the paper's Table 1 on joints 1-3.
    * ``link_mass_scale = link_inertia_scale = 0.88``: the nominal link
      masses and inertias are 12 % low (CAD without cables, grease, brakes).
    * ``armature_scale = 0.93``: nominal rotor inertia 7 % low (datasheet
      tolerance); it dominates M(q) of the wrist joints.
    * ``coulomb_scale = viscous_scale = 0.75``: the nominal friction F0 is
      75 % of the true one (friction is hard to identify and drifts).

    All errors point the same way (nominal too light and too frictionless),
    so they add up instead of cancelling.  Their repetitive effect is mostly
    low-frequency, which is what DOB removes; ILC then removes the repetitive
    residual left above the DOB bandwidth.  Use :meth:`exact` for no mismatch.

    Parameters
    ----------
    payload_mass_kg : float
        Payload in the true plant (kg), >= 0; 0 means no payload.
    payload_com_m : tuple of 3 float
        Payload COM in the flange (tool0) frame (m).  The flange axis is +y.
    payload_inertia_kgm2 : tuple of 3 float
        Principal moments about the payload COM, along the flange axes
        (kg m^2).  Default: solid sphere of radius 0.05 m, 0.4 m r^2 = 0.002.
    link_mass_scale, link_inertia_scale : float or 6 floats
        Nominal / true mass and rotational inertia (about the COM) of links
        1-6; the COMs are kept.
    armature_scale : float or 6 floats
        Nominal / true armature.
    coulomb_scale, viscous_scale : float or 6 floats
        Nominal / true Coulomb level and viscous coefficient.
    n_joints : int
        Joints of the arm (6 for the RA605); per-joint lists have this length.
    """

    payload_mass_kg: float = 2.0
    payload_com_m: tuple[float, float, float] = (0.0, 0.05, 0.0)
    payload_inertia_kgm2: tuple[float, float, float] = (0.002, 0.002, 0.002)
    link_mass_scale: float | tuple[float, ...] = 0.88
    link_inertia_scale: float | tuple[float, ...] = 0.88
    armature_scale: float | tuple[float, ...] = 0.93
    coulomb_scale: float | tuple[float, ...] = 0.75
    viscous_scale: float | tuple[float, ...] = 0.75
    n_joints: int = N_JOINTS

    def __post_init__(self) -> None:
        n = positive_int("n_joints", self.n_joints)
        mass = as_float("payload_mass_kg", self.payload_mass_kg)
        if mass < 0.0:
            raise InvalidParameter(f"payload_mass_kg: expected a value >= 0, got {mass:g}")
        com = as_float_array("payload_com_m", self.payload_com_m)
        if com.shape != (3,):
            raise InvalidParameter(f"payload_com_m: expected 3 values, got shape {com.shape}")
        object.__setattr__(self, "payload_mass_kg", mass)
        object.__setattr__(self, "payload_com_m", tuple(float(x) for x in com))
        object.__setattr__(self, "payload_inertia_kgm2",
                           _principal_inertia("payload_inertia_kgm2", self.payload_inertia_kgm2))
        for name in ("link_mass_scale", "link_inertia_scale", "armature_scale",
                     "coulomb_scale", "viscous_scale"):
            object.__setattr__(self, name, _per_joint(name, getattr(self, name), n))

    @classmethod
    def exact(cls, n_joints: int = N_JOINTS) -> "Mismatch":
        """No payload and all scales 1: plant and nominal model coincide."""
        return cls(payload_mass_kg=0.0, payload_inertia_kgm2=(0.0, 0.0, 0.0),
                   link_mass_scale=1.0, link_inertia_scale=1.0, armature_scale=1.0,
                   coulomb_scale=1.0, viscous_scale=1.0, n_joints=n_joints)


def set_payload(mj_model: mujoco.MjModel, *, body_id: int, mass_kg: float,
                com_m: Sequence[float] = (0.0, 0.0, 0.0),
                inertia_kgm2: Sequence[float] = (0.0, 0.0, 0.0)) -> None:
    """Write a payload into a (leaf, welded) MuJoCo body in place.

    Parameters
    ----------
    mj_model : mujoco.MjModel
        Model to modify (in place; no recompile).
    body_id : int, keyword-only
        Body that carries the payload (``RobotModel.flange_body_id``).
    mass_kg : float, keyword-only
        Payload mass (kg); 0 restores the file's placeholder (1e-6 kg at the
        body origin; ``com_m`` and ``inertia_kgm2`` are then ignored).
    com_m : 3 floats, keyword-only
        Payload COM in the body frame (m).
    inertia_kgm2 : 3 floats, keyword-only
        Principal moments about the COM along the body axes (kg m^2).
    """
    if not isinstance(mj_model, mujoco.MjModel):
        raise InvalidType(f"mj_model: expected mujoco.MjModel, got {type(mj_model).__name__}")
    if not 0 < int(body_id) < mj_model.nbody:
        raise InvalidParameter(f"body_id: expected 1..{mj_model.nbody - 1}, got {body_id}")
    mass = as_float("mass_kg", mass_kg)
    if mass < 0.0:
        raise InvalidParameter(f"mass_kg: expected a value >= 0, got {mass:g}")
    com = as_float_array("com_m", com_m)
    if com.shape != (3,):
        raise InvalidParameter(f"com_m: expected 3 values, got shape {com.shape}")
    inertia = np.asarray(_principal_inertia("inertia_kgm2", inertia_kgm2))
    if mass == 0.0:  # exactly the file's placeholder inertial (at the body origin)
        mass, inertia = PLACEHOLDER_MASS_KG, np.full(3, PLACEHOLDER_INERTIA_KGM2)
        com = np.zeros(3)
    inertia = np.maximum(inertia, PLACEHOLDER_INERTIA_KGM2)  # MuJoCo wants > 0
    mj_model.body_mass[body_id] = mass
    mj_model.body_inertia[body_id] = inertia
    mj_model.body_ipos[body_id] = com
    mj_model.body_iquat[body_id] = (1.0, 0.0, 0.0, 0.0)
    mujoco.mj_setConst(mj_model, mujoco.MjData(mj_model))


def apply_payload(robot: RobotModel, mismatch: Mismatch) -> None:
    """Put the mismatch's payload on the true plant's flange (MuJoCo only, in place)."""
    _check_types(robot, mismatch)
    set_payload(robot.mj_model, body_id=robot.flange_body_id, mass_kg=mismatch.payload_mass_kg,
                com_m=mismatch.payload_com_m, inertia_kgm2=mismatch.payload_inertia_kgm2)


def clear_payload(robot: RobotModel) -> None:
    """Remove any payload from the true plant's flange (placeholder mass again)."""
    set_payload(robot.mj_model, body_id=robot.flange_body_id, mass_kg=0.0)


def _check_types(robot: RobotModel, mismatch: Mismatch) -> None:
    if not isinstance(robot, RobotModel):
        raise InvalidType(f"robot: expected RobotModel, got {type(robot).__name__}")
    if not isinstance(mismatch, Mismatch):
        raise InvalidType(f"mismatch: expected Mismatch, got {type(mismatch).__name__}")
    if mismatch.n_joints != robot.n_joints:
        raise InvalidParameter(f"mismatch: expected per-joint scales for the {robot.n_joints} joints of "
                               f"{robot.source}, got {mismatch.n_joints}")


def nominal_pin_model(robot: RobotModel, mismatch: Mismatch) -> pin.Model:
    """A copy of the Pinocchio model with the nominal scale errors applied.

    Link i (Pinocchio joint i, i = 1..6) gets mass ``m * link_mass_scale[i]``
    and rotational inertia about its COM ``I_c * link_inertia_scale[i]``
    with the COM unchanged; the armature is multiplied by ``armature_scale``.
    The payload is NOT added (the nominal model does not know it).
    ``robot.pin_model`` itself is left untouched.

    Returns
    -------
    pinocchio.Model
        The nominal model M0, C0, G0 (rnea, crba include its armature).
    """
    _check_types(robot, mismatch)
    model = pin.Model(robot.pin_model)
    for i in range(1, model.njoints):
        old = model.inertias[i]
        model.inertias[i] = pin.Inertia(old.mass * mismatch.link_mass_scale[i - 1],
                                        np.array(old.lever),
                                        np.array(old.inertia) * mismatch.link_inertia_scale[i - 1])
    model.armature = np.asarray(robot.pin_model.armature) * np.asarray(mismatch.armature_scale)
    return model


def nominal_friction_torque(qd_rad_s: NDArray[np.float64], *, coulomb_nm: NDArray[np.float64],
                            viscous_nm_s_rad: NDArray[np.float64],
                            out: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """Friction model ``F0(qd) = Fc sign(qd) + Fv qd`` (vectorized).

    Parameters
    ----------
    qd_rad_s : ndarray, shape (..., 6)
        Joint velocities (rad/s); the paper evaluates F0 at the DESIRED
        velocity (eq. (2)) to avoid chattering.
    coulomb_nm, viscous_nm_s_rad : ndarray, shape (6,), keyword-only
        Coulomb level (N m) and viscous coefficient (N m s/rad).
    out : ndarray, keyword-only, optional
        Preallocated result of the broadcast shape (written in place).

    Returns
    -------
    ndarray
        Friction torque (N m); ``out`` when given.  ``sign(0) = 0``.
    """
    qd = np.asarray(qd_rad_s)
    if out is None:
        out = np.empty(np.broadcast_shapes(qd.shape, np.shape(coulomb_nm)))
    np.sign(qd, out=out)
    out *= coulomb_nm
    out += viscous_nm_s_rad * qd
    return out


@dataclass(frozen=True, eq=False)
class NominalFriction:
    """The nominal friction F0 of the controller (read-only parameters)."""

    coulomb_nm: NDArray[np.float64]
    viscous_nm_s_rad: NDArray[np.float64]

    def torque_nm(self, qd_rad_s: NDArray[np.float64], *,
                  out: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """F0(qd) in N m; see :func:`nominal_friction_torque`."""
        return nominal_friction_torque(qd_rad_s, coulomb_nm=self.coulomb_nm,
                                       viscous_nm_s_rad=self.viscous_nm_s_rad, out=out)


def nominal_friction(robot: RobotModel, mismatch: Mismatch) -> NominalFriction:
    """F0 parameters: the true friction of ``robot`` times the mismatch scales."""
    _check_types(robot, mismatch)
    coulomb = robot.coulomb_friction_nm * np.asarray(mismatch.coulomb_scale)
    viscous = robot.viscous_friction_nm_s_rad * np.asarray(mismatch.viscous_scale)
    coulomb.setflags(write=False)
    viscous.setflags(write=False)
    return NominalFriction(coulomb_nm=coulomb, viscous_nm_s_rad=viscous)
