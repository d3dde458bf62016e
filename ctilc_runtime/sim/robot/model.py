"""Load the RA605-class arm into MuJoCo (true plant) and Pinocchio (nominal model).

Both engines read the SAME MJCF file (``ra605.xml``).  The gear-ratio choice
is applied to both: MuJoCo through :class:`mujoco.MjSpec` before compiling
(joint ``armature`` and actuator ``gear``), Pinocchio by setting
``model.armature`` to the same values.  Rotor inertias are recovered from the
file as ``J_m = armature / gear^2`` so that the file stays the only source.

After loading, :func:`check_engine_agreement` compares joint names, order,
joint types/axes (through the tool position at a test pose) and armature, and
raises if the engines disagree.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import mujoco
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ilc_analysis.exceptions import InvalidParameter, InvalidType
from ilc_analysis.paper import GEAR_RATIOS, N_JOINTS
from ilc_analysis.validation import as_float_array, nonneg_int, positive_float

__all__ = [
    "DEFAULT_XML_PATH", "JOINT_NAMES", "ACTUATOR_NAMES", "FLANGE_BODY", "TOOL_FRAME",
    "RobotModel", "load_robot", "substeps_for", "check_engine_agreement",
]

DEFAULT_XML_PATH = Path(__file__).with_name("ra605.xml")
JOINT_NAMES: tuple[str, ...] = tuple(f"joint_{i}" for i in range(1, N_JOINTS + 1))
ACTUATOR_NAMES: tuple[str, ...] = tuple(f"motor_{i}" for i in range(1, N_JOINTS + 1))
#: Leaf body carrying the run-time payload (MuJoCo body / Pinocchio frame).
FLANGE_BODY = "flange"
#: Tool frame at the flange (MuJoCo site / Pinocchio frame).
TOOL_FRAME = "tool0"
#: Deterministic test pose for the engine-agreement check (rad): all joints
#: away from zero so that a flipped axis or swapped joint moves the tool.
_CHECK_POSE_RAD = (0.3, -0.4, 0.5, -0.6, 0.7, -0.8)


@dataclass(frozen=True, eq=False)
class RobotModel:
    """The arm in both engines plus the drive data taken from the file.

    The MuJoCo model is mutable by nature (a payload is set in place, see
    :mod:`ctilc_runtime.sim.robot.mismatch`); every array here is read-only.

    Attributes
    ----------
    mj_model : mujoco.MjModel
        True plant.  ``ctrl`` is motor torque (N m); joint torque = gear * ctrl.
    pin_model : pinocchio.Model
        Nominal model built from the same file (armature included).
    joint_names : tuple of str
        Joint names, in the (shared) order of ``qpos`` / ``q``.
    gear_ratios : ndarray, shape (6,)
        Gear ratios N (motor rev per joint rev).
    rotor_inertia_kgm2 : ndarray, shape (6,)
        Motor rotor inertia J_m (kg m^2), motor side.
    armature_kgm2 : ndarray, shape (6,)
        Reflected rotor inertia J_m N^2 (kg m^2), joint side.
    motor_torque_limit_nm : ndarray, shape (6,)
        Peak motor torque (N m): the actuator ctrlrange.
    joint_torque_limit_nm : ndarray, shape (6,)
        Peak joint torque N * motor limit (N m).
    coulomb_friction_nm : ndarray, shape (6,)
        True Coulomb friction level (MJCF frictionloss), N m at the joint.
    viscous_friction_nm_s_rad : ndarray, shape (6,)
        True viscous coefficient (MJCF damping), N m s/rad at the joint.
    position_limits_rad : ndarray, shape (6, 2)
        Lower and upper joint limits (rad).
    timestep_s : float
        MuJoCo physics step (s).
    flange_body_id : int
        MuJoCo id of the payload body.
    tool_frame_id : int
        Pinocchio frame id of the tool frame.
    xml_path : pathlib.Path
        The file both engines were built from.
    """

    mj_model: mujoco.MjModel
    pin_model: pin.Model
    joint_names: tuple[str, ...]
    gear_ratios: NDArray[np.float64]
    rotor_inertia_kgm2: NDArray[np.float64]
    armature_kgm2: NDArray[np.float64]
    motor_torque_limit_nm: NDArray[np.float64]
    joint_torque_limit_nm: NDArray[np.float64]
    coulomb_friction_nm: NDArray[np.float64]
    viscous_friction_nm_s_rad: NDArray[np.float64]
    position_limits_rad: NDArray[np.float64]
    timestep_s: float
    flange_body_id: int
    tool_frame_id: int
    xml_path: Path

    @property
    def n_joints(self) -> int:
        """Number of actuated joints (6)."""
        return len(self.joint_names)

    @property
    def total_mass_kg(self) -> float:
        """Mass of every body including the fixed base (kg), MuJoCo side."""
        return float(mujoco.mj_getTotalmass(self.mj_model))

    @property
    def moving_mass_kg(self) -> float:
        """Mass carried by the joints (kg): links 1-6 plus flange body, MuJoCo side."""
        m = self.mj_model
        moving = [b for b in range(1, m.nbody) if _has_joint_ancestor(m, b)]
        return float(np.sum(m.body_mass[moving]))

    def substeps(self, control_period_s: float) -> int:
        """Physics steps per control period; see :func:`substeps_for`."""
        return substeps_for(control_period_s, self.timestep_s)


def substeps_for(control_period_s: float, timestep_s: float) -> int:
    """Number of physics steps in one control period.

    Parameters
    ----------
    control_period_s : float
        Control (sampling) period in seconds, e.g. 1e-3.
    timestep_s : float
        Physics step in seconds.

    Returns
    -------
    int
        ``control_period_s / timestep_s``, which must be an integer >= 1.

    Raises
    ------
    InvalidParameter
        If either value is not positive or the ratio is not an integer
        (relative tolerance 1e-9, far above float rounding of 1e-3 / 2.5e-4).

    Examples
    --------
    >>> substeps_for(1e-3, 2.5e-4)
    4
    """
    period = positive_float("control_period_s", control_period_s)
    step = positive_float("timestep_s", timestep_s)
    ratio = period / step
    n = round(ratio)
    if n < 1 or abs(ratio - n) > 1e-9 * ratio:
        raise InvalidParameter(
            f"control_period_s: expected an integer multiple of timestep_s = {step:g} s, "
            f"got {period:g} s (ratio {ratio:.6g})")
    return int(n)


def _has_joint_ancestor(m: mujoco.MjModel, body: int) -> bool:
    while body > 0:
        if m.body_jntnum[body] > 0:
            return True
        body = int(m.body_parentid[body])
    return False


def _validated_gears(gear_ratios: Sequence[float]) -> NDArray[np.float64]:
    if isinstance(gear_ratios, (str, bytes)) or not hasattr(gear_ratios, "__len__"):
        raise InvalidType(f"gear_ratios: expected a sequence of {N_JOINTS} numbers, "
                          f"got {type(gear_ratios).__name__}")
    gears = as_float_array("gear_ratios", gear_ratios, positive=True)
    if gears.shape != (N_JOINTS,):
        raise InvalidParameter(f"gear_ratios: expected {N_JOINTS} values, got shape {gears.shape}")
    return gears


def _compile_mujoco(xml_path: Path, gears: NDArray[np.float64], *, timestep_s: float | None,
                    noslip_iterations: int | None) -> tuple[mujoco.MjModel, NDArray[np.float64]]:
    """Compile the file with armature J_m N^2 and actuator gear N; return (model, J_m)."""
    spec = mujoco.MjSpec.from_file(str(xml_path))
    rotor = np.empty(N_JOINTS)
    for i, (jname, aname) in enumerate(zip(JOINT_NAMES, ACTUATOR_NAMES)):
        joint, act = spec.joint(jname), spec.actuator(aname)
        if joint is None or act is None:
            raise InvalidParameter(f"xml_path: {xml_path} lacks joint {jname!r} or actuator {aname!r}")
        rotor[i] = joint.armature / act.gear[0] ** 2
        joint.armature = rotor[i] * gears[i] ** 2
        act.gear[0] = gears[i]
    if timestep_s is not None:
        spec.option.timestep = positive_float("timestep_s", timestep_s)
    if noslip_iterations is not None:
        spec.option.noslip_iterations = nonneg_int("noslip_iterations", noslip_iterations)
    return spec.compile(), rotor


def _readonly(arr: NDArray[np.float64]) -> NDArray[np.float64]:
    out = np.array(arr, dtype=np.float64, copy=True)
    out.setflags(write=False)
    return out


def load_robot(*, gear_ratios: Sequence[float] = GEAR_RATIOS,
               xml_path: str | Path | None = None, timestep_s: float | None = None,
               noslip_iterations: int | None = None) -> RobotModel:
    """Build the true plant and the nominal model from one MJCF file.

    Parameters
    ----------
    gear_ratios : sequence of 6 float, keyword-only
        Gear ratios N; the paper's (80, 100, 80, 81, 80, 50) by default,
        ``ilc_analysis.paper.GEAR_RATIOS_VENDOR`` for the HIWIN J4 = 108.
        Armature (J_m N^2) and actuator gear follow in both engines.
    xml_path : str or Path, keyword-only, optional
        MJCF file; the packaged ``ra605.xml`` by default.
    timestep_s : float, keyword-only, optional
        Override of the file's physics step (s).
    noslip_iterations : int, keyword-only, optional
        Override of the file's noslip iterations (0 gives the soft,
        creeping frictionloss of plain MuJoCo).

    Returns
    -------
    RobotModel
        Both models and the drive data.

    Raises
    ------
    InvalidParameter
        Bad gear ratios or timestep, missing file, or engines that disagree.

    Examples
    --------
    >>> robot = load_robot()
    >>> robot.joint_names[0], float(robot.gear_ratios[3]), robot.substeps(1e-3)
    ('joint_1', 81.0, 4)
    """
    gears = _validated_gears(gear_ratios)
    path = Path(DEFAULT_XML_PATH if xml_path is None else xml_path)
    if not path.is_file():
        raise InvalidParameter(f"xml_path: expected an existing MJCF file, got {str(path)!r}")
    mj_model, rotor = _compile_mujoco(path, gears, timestep_s=timestep_s,
                                      noslip_iterations=noslip_iterations)
    pin_model = pin.buildModelFromMJCF(str(path))
    pin_model.armature = rotor * gears ** 2
    motor_limit = np.array([mj_model.actuator_ctrlrange[mj_model.actuator(a).id, 1]
                            for a in ACTUATOR_NAMES])
    pin_model.effortLimit = motor_limit * gears
    robot = _assemble(mj_model, pin_model, gears=gears, rotor=rotor, motor_limit=motor_limit,
                      path=path)
    check_engine_agreement(robot)
    return robot


def _assemble(mj_model: mujoco.MjModel, pin_model: pin.Model, *, gears: NDArray[np.float64],
              rotor: NDArray[np.float64], motor_limit: NDArray[np.float64],
              path: Path) -> RobotModel:
    jnt = [mj_model.joint(j).id for j in JOINT_NAMES]
    dofs = [int(mj_model.jnt_dofadr[j]) for j in jnt]
    return RobotModel(
        mj_model=mj_model, pin_model=pin_model, joint_names=JOINT_NAMES,
        gear_ratios=_readonly(gears), rotor_inertia_kgm2=_readonly(rotor),
        armature_kgm2=_readonly(rotor * gears ** 2), motor_torque_limit_nm=_readonly(motor_limit),
        joint_torque_limit_nm=_readonly(motor_limit * gears),
        coulomb_friction_nm=_readonly(mj_model.dof_frictionloss[dofs]),
        viscous_friction_nm_s_rad=_readonly(mj_model.dof_damping[dofs]),
        position_limits_rad=_readonly(mj_model.jnt_range[jnt]),
        timestep_s=float(mj_model.opt.timestep),
        flange_body_id=int(mj_model.body(FLANGE_BODY).id),
        tool_frame_id=int(pin_model.getFrameId(TOOL_FRAME)),
        xml_path=path,
    )


def check_engine_agreement(robot: RobotModel, *, q_rad: Sequence[float] | None = None,
                           tol_m: float = 1e-9) -> None:
    """Raise unless MuJoCo and Pinocchio describe the same chain.

    Checks joint names and order (MuJoCo joint i has qpos address i and is
    Pinocchio joint i + 1), armature, position limits, and the tool position
    at a test pose (a flipped axis, a swapped joint or a wrong offset moves it).

    Parameters
    ----------
    robot : RobotModel
        Loaded models.
    q_rad : sequence of 6 float, keyword-only, optional
        Test pose (rad); a fixed non-symmetric pose by default.
    tol_m : float, keyword-only
        Allowed tool position difference (m).  1e-9 m: both engines compute
        the same products of rotations in double precision (~1e-16 m apart).

    Raises
    ------
    InvalidParameter
        Naming ``xml_path`` and what differs.
    """
    mj, pm = robot.mj_model, robot.pin_model
    where = f"xml_path: {robot.xml_path.name}"
    pin_names = tuple(pm.names[1:])
    mj_names = tuple(mj.joint(i).name for i in range(mj.njnt))
    if pin_names != robot.joint_names or mj_names != robot.joint_names:
        raise InvalidParameter(f"{where} joint order differs: MuJoCo {mj_names}, Pinocchio {pin_names}")
    if list(mj.jnt_qposadr) != list(range(N_JOINTS)) or pm.nq != N_JOINTS:
        raise InvalidParameter(f"{where} expected {N_JOINTS} hinge joints with qpos addresses 0..5")
    if not np.allclose(mj.dof_armature, pm.armature, rtol=1e-12, atol=0.0):
        raise InvalidParameter(f"{where} armature differs: {mj.dof_armature} vs {pm.armature}")
    if not (np.allclose(mj.jnt_range[:, 0], pm.lowerPositionLimit)
            and np.allclose(mj.jnt_range[:, 1], pm.upperPositionLimit)):
        raise InvalidParameter(f"{where} position limits differ between the engines")
    q = np.asarray(_CHECK_POSE_RAD if q_rad is None else q_rad, dtype=np.float64)
    data = mujoco.MjData(mj)
    data.qpos[:] = q
    mujoco.mj_kinematics(mj, data)
    p_mj = data.site(TOOL_FRAME).xpos
    pdata = pm.createData()
    pin.framesForwardKinematics(pm, pdata, q)
    p_pin = pdata.oMf[robot.tool_frame_id].translation
    gap = float(np.max(np.abs(p_mj - p_pin)))
    if not math.isfinite(gap) or gap > tol_m:
        raise InvalidParameter(f"{where} tool position differs by {gap:.3g} m at q = {q.round(3)}")
