"""Load an arm into MuJoCo (true plant) and Pinocchio (nominal model) from one file.

Both engines read the SAME model text (:mod:`ctilc_runtime.sim.robot.sources`:
the packaged RA605 MJCF ``ra605.xml``, the example-robot-data UR5/UR10/Panda
URDFs, or any URDF/MJCF of a serial revolute arm).  The drive data (gear
ratios, armature, friction, torque limits) is applied to both: MuJoCo through
:class:`mujoco.MjSpec` before compiling (joint ``armature``, ``damping``,
``frictionloss`` and a motor actuator per joint with ``gear``, added when the
file has none), Pinocchio by setting ``armature``, ``damping``, ``friction``
and ``effortLimit`` to the same values.  Rotor inertias are recovered from
the file as ``J_m = armature / gear^2`` so that the file stays the only
source; a file without actuators has gear 1 unless ``[robot] gear_ratios``
says otherwise.

The payload of the mismatch is carried by the body ``flange`` when the file
has one (RA605), else by a massless body ``ctilc_payload`` added to the end
of the chain in MuJoCo (a massless welded body changes no dynamics, so the
engines still agree).

After loading, :func:`check_engine_agreement` compares joint names, order,
joint types/axes (through the tool position at a test pose), armature, the
mass matrix and gravity at that pose, and raises if the engines disagree.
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
from ilc_analysis.arguments import as_float_array, nonneg_int, positive_float

from ctilc_runtime.sim.robot.agreement import _position_limits, check_engine_agreement, check_pose
from ctilc_runtime.sim.robot.chain import ChainSelection, lock_in_spec, pinocchio_urdf, reduce_pinocchio, select_chain
from ctilc_runtime.sim.robot.sources import (BUILTIN_ROBOTS, RobotSource, check_independent_joints, check_serial_chain,
                                             robot_source)

__all__ = [
    "DEFAULT_XML_PATH", "JOINT_NAMES", "ACTUATOR_NAMES", "FLANGE_BODY", "TOOL_FRAME", "PAYLOAD_BODY",
    "MAX_JOINTS", "DriveOverrides", "ChainOptions", "RobotModel", "load_robot", "substeps_for",
    "check_engine_agreement", "check_pose",
]

DEFAULT_XML_PATH = Path(__file__).with_name("ra605.xml")
#: Joint and actuator names of the packaged RA605 (other arms keep their files' names).
JOINT_NAMES: tuple[str, ...] = tuple(f"joint_{i}" for i in range(1, 7))
ACTUATOR_NAMES: tuple[str, ...] = tuple(f"motor_{i}" for i in range(1, 7))
#: Largest number of joints accepted (a bound on every per-joint allocation).
MAX_JOINTS = 12
#: Massless payload carrier added to arms whose file has no ``flange`` body.
PAYLOAD_BODY = "ctilc_payload"
#: Physics step given to files without simulator options (URDF): the RA605's.
DEFAULT_TIMESTEP_S = 0.00025
#: Leaf body carrying the run-time payload (MuJoCo body / Pinocchio frame).
FLANGE_BODY = "flange"
#: Tool frame at the flange (MuJoCo site / Pinocchio frame).
TOOL_FRAME = "tool0"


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
    gear_ratios : ndarray, shape (n,)
        Gear ratios N (motor rev per joint rev).
    rotor_inertia_kgm2 : ndarray, shape (n,)
        Motor rotor inertia J_m (kg m^2), motor side.
    armature_kgm2 : ndarray, shape (n,)
        Reflected rotor inertia J_m N^2 (kg m^2), joint side.
    motor_torque_limit_nm : ndarray, shape (n,)
        Peak motor torque (N m): the actuator ctrlrange.
    joint_torque_limit_nm : ndarray, shape (n,)
        Peak joint torque N * motor limit (N m).
    coulomb_friction_nm : ndarray, shape (n,)
        True Coulomb friction level (MJCF frictionloss), N m at the joint.
    viscous_friction_nm_s_rad : ndarray, shape (n,)
        True viscous coefficient (MJCF damping), N m s/rad at the joint.
    position_limits_rad : ndarray, shape (n, 2)
        Lower and upper joint limits (rad).
    timestep_s : float
        MuJoCo physics step (s).
    flange_body_id : int
        MuJoCo id of the payload body.
    tool_frame_id : int
        Pinocchio frame id of the tool frame.
    xml_path : pathlib.Path
        The file both engines were built from.
    source : str
        ``ra605``, ``ur5``, ``ur10``, ``panda`` or the path given.
    tool_name : str
        MuJoCo site or body at the tool end (same name as the Pinocchio frame).
    chain : ChainSelection
        The joints locked in both engines to leave this serial chain, and why.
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
    source: str = "ra605"
    tool_name: str = TOOL_FRAME
    chain: ChainSelection = ChainSelection()

    @property
    def n_joints(self) -> int:
        """Number of actuated joints (6 for the RA605)."""
        return len(self.joint_names)

    @property
    def total_mass_kg(self) -> float:
        """Mass of every body including the fixed base (kg), MuJoCo side."""
        return float(mujoco.mj_getTotalmass(self.mj_model))

    @property
    def moving_mass_kg(self) -> float:
        """Mass carried by the joints (kg): the moving links plus the payload carrier, MuJoCo side."""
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


def _per_joint_or_none(name: str, value: Sequence[float] | None, n: int, *, positive: bool = False,
                       nonneg: bool = False) -> NDArray[np.float64] | None:
    if value is None:
        return None
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__"):
        raise InvalidType(f"{name}: expected a sequence of {n} numbers, got {type(value).__name__}")
    arr = as_float_array(name, value, positive=positive)
    if arr.shape != (n,):
        raise InvalidParameter(f"{name}: expected {n} values (one per joint of the arm), got shape {arr.shape}")
    if nonneg and np.any(arr < 0.0):
        raise InvalidParameter(f"{name}: expected values >= 0, got {arr}")
    return arr


@dataclass(frozen=True)
class DriveOverrides:
    """Per-joint drive data given by the user (``[robot]`` lists); ``None`` keeps the file's values.

    Attributes
    ----------
    gear_ratios : sequence of float or None
        Gear ratios N (motor rev per joint rev).  With an actuator in the file
        the rotor inertia J_m = armature / N_file^2 is kept and the armature
        follows as J_m N^2; without one, N defaults to 1.
    armature_kgm2 : sequence of float or None
        Reflected rotor inertia at the joint (kg m^2); default: the file's
        joint armature (0 for URDF).
    coulomb_friction_nm, viscous_friction_nm_s_rad : sequence of float or None
        True joint friction; default: the file's (MJCF frictionloss/damping,
        URDF <dynamics friction/damping>), 0 if absent.
    joint_torque_limit_nm : sequence of float or None
        Peak joint torque; default: the file's actuator range times N, or the
        URDF effort limit, or unlimited (inf) when the file gives none.
    """

    gear_ratios: Sequence[float] | None = None
    armature_kgm2: Sequence[float] | None = None
    coulomb_friction_nm: Sequence[float] | None = None
    viscous_friction_nm_s_rad: Sequence[float] | None = None
    joint_torque_limit_nm: Sequence[float] | None = None


def _actuator_of(spec: mujoco.MjSpec, joint_name: str):
    for act in spec.actuators:
        if act.target == joint_name and act.trntype == mujoco.mjtTrn.mjTRN_JOINT:
            return act
    return None


def _set_default_options(spec: mujoco.MjSpec, source: RobotSource) -> None:
    """URDF has no simulator options: the RA605's (0.25 ms step, implicitfast, noslip 10)."""
    if source.format == "urdf":
        spec.option.timestep = DEFAULT_TIMESTEP_S
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        spec.option.noslip_iterations = 10


def _drive_data(spec: mujoco.MjSpec, names: list[str], drive: DriveOverrides, where: str,
                efforts: dict[str, float]) -> dict[str, NDArray[np.float64]]:
    """Gear, rotor inertia, torque limits and friction per joint; writes them into ``spec``."""
    n = len(names)
    gears = _per_joint_or_none("gear_ratios", drive.gear_ratios, n, positive=True)
    arm = _per_joint_or_none("armature_kgm2", drive.armature_kgm2, n, nonneg=True)
    coul = _per_joint_or_none("coulomb_friction_nm", drive.coulomb_friction_nm, n, nonneg=True)
    visc = _per_joint_or_none("viscous_friction_nm_s_rad", drive.viscous_friction_nm_s_rad, n, nonneg=True)
    tlim = _per_joint_or_none("joint_torque_limit_nm", drive.joint_torque_limit_nm, n, positive=True)
    out = {k: np.empty(n) for k in ("gear", "rotor", "motor_limit")}
    for i, name in enumerate(names):
        joint, act = spec.joint(name), _actuator_of(spec, name)
        file_gear = float(act.gear[0]) if act is not None else 1.0
        if file_gear <= 0.0:
            raise InvalidParameter(f"{where}: actuator of joint {name!r} has gear {file_gear:g}, expected > 0")
        gear = file_gear if gears is None else float(gears[i])
        armature = (joint.armature / file_gear ** 2) * gear ** 2 if arm is None else float(arm[i])
        if act is None:
            act = spec.add_actuator()
            act.name, act.target, act.trntype = f"ctilc_motor_{i + 1}", name, mujoco.mjtTrn.mjTRN_JOINT
            effort = float(joint.actfrcrange[1]) if joint.actfrclimited == mujoco.mjtLimited.mjLIMITED_TRUE \
                else efforts.get(name, math.inf)
            act.ctrlrange = [-effort / gear, effort / gear] if math.isfinite(effort) else [0.0, 0.0]
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE if math.isfinite(effort) \
                else mujoco.mjtLimited.mjLIMITED_FALSE
        motor_limit = float(act.ctrlrange[1]) * file_gear / gear if act.ctrllimited != \
            mujoco.mjtLimited.mjLIMITED_FALSE else math.inf
        if tlim is not None:
            motor_limit = float(tlim[i]) / gear
            act.ctrlrange = [-motor_limit, motor_limit]
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        elif math.isfinite(motor_limit):
            act.ctrlrange = [-motor_limit, motor_limit]
        act.gear[0] = gear
        joint.armature = armature
        if coul is not None:
            joint.frictionloss = float(coul[i])
        if visc is not None:
            joint.damping = np.array([float(visc[i]), 0.0, 0.0])   # MuJoCo 4: linear + 2 higher-order terms
        out["gear"][i], out["rotor"][i], out["motor_limit"][i] = gear, armature / gear ** 2, motor_limit
    return out


@dataclass(frozen=True)
class ChainOptions:
    """Which part of the file is the arm (``[robot]`` keys; :mod:`ctilc_runtime.sim.robot.chain`).

    Attributes
    ----------
    lock_joints : str or tuple of str
        ``"auto"``, ``"none"`` or joint names to lock (``robot.lock_joints``); ``()`` locks nothing more
        than a builtin arm's fingers.
    base_link, tip_link : str
        Ends of the chain to keep (``robot.base_link``, ``robot.tip_link``); "" for the root / the only leaf.
    balance_inertia : bool
        Balance link inertias MuJoCo refuses (``robot.balance_inertia``, URDF).
    """

    lock_joints: str | tuple[str, ...] = ()
    base_link: str = ""
    tip_link: str = ""
    balance_inertia: bool = False


def _compile_error(where: str, exc: Exception) -> InvalidParameter:
    """MuJoCo's message in one line, with the element it names (e.g. ``Element name 'finger_lower_link'``)."""
    return InvalidParameter(f"{where}: MuJoCo cannot compile the file: {' '.join(str(exc).split())[:300]}")


def _compile_mujoco(source: RobotSource, drive: DriveOverrides, *, timestep_s: float | None,
                    noslip_iterations: int | None, chain: ChainOptions
                    ) -> tuple[mujoco.MjModel, dict[str, NDArray[np.float64]], ChainSelection]:
    """Compile the source with its chain locked and the drive data in MuJoCo; return (model, drive arrays, chain)."""
    where = f"robot.model: {source.name}"
    try:
        spec = (mujoco.MjSpec.from_file(str(source.path)) if source.format == "mjcf"
                else mujoco.MjSpec.from_string(source.text))
        full = spec.compile()
    except ValueError as exc:
        raise _compile_error(where, exc) from None
    builtin = BUILTIN_ROBOTS[source.name][1] if source.builtin else ()
    lock = chain.lock_joints if isinstance(chain.lock_joints, str) else tuple(chain.lock_joints) + tuple(
        n for n in source.locked_joints if n not in builtin)
    selection = select_chain(full, lock=lock, base_link=chain.base_link, tip_link=chain.tip_link,
                             builtin=builtin, where=where)
    lock_in_spec(spec, full, selection, urdf=source.format == "urdf", where=where)
    try:
        probe = spec.compile()
    except ValueError as exc:
        raise _compile_error(where, exc) from None
    check_serial_chain(probe, where=where)
    check_independent_joints(probe, where=where)
    names = [probe.joint(i).name for i in range(probe.njnt)]
    if len(names) > MAX_JOINTS:
        raise InvalidParameter(f"{where}: expected at most {MAX_JOINTS} joints, got {len(names)}")
    _set_default_options(spec, source)
    data = _drive_data(spec, names, drive, where, source.effort_limits_nm)
    if _payload_carrier(probe, source) is None:
        leaf = spec.body(selection.tip_link or probe.body(_leaf_body(probe, selection.locked_bodies)).name)
        carrier = leaf.add_body()
        carrier.name = PAYLOAD_BODY
    if timestep_s is not None:
        spec.option.timestep = positive_float("timestep_s", timestep_s)
    if noslip_iterations is not None:
        spec.option.noslip_iterations = nonneg_int("noslip_iterations", noslip_iterations)
    try:
        return spec.compile(), data, selection
    except ValueError as exc:                  # e.g. an actuator ctilc added to a joint MuJoCo cannot target
        raise InvalidParameter(f"{where}: MuJoCo cannot compile the file with ctilc's drive data: "
                               f"{' '.join(str(exc).split())[:200]}") from None


#: Name parts of a link preferred as the tool end (below the last joint), before the deepest link.
TOOL_NAME_PARTS = ("tcp", "tool", "flange", "end_effector", "eef", "ee_link")


def _leaf_body(m: mujoco.MjModel, locked_bodies: tuple[str, ...] = ()) -> int:
    """The tool end of the chain: the deepest body below the last joint whose name names a tool
    (:data:`TOOL_NAME_PARTS`), else the deepest body there; never below a locked joint (a finger)."""
    last = int(m.jnt_bodyid[m.njnt - 1])
    skip = {int(m.body(name).id) for name in locked_bodies if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name) >= 0}
    best, key_best = last, (False, 0)
    for b in range(1, m.nbody):
        d, x = 0, b
        while x > 0 and x != last and x not in skip:
            x, d = int(m.body_parentid[x]), d + 1
        key = (any(p in m.body(b).name.lower() for p in TOOL_NAME_PARTS), d)
        if x == last and key > key_best:
            best, key_best = b, key
    return best


def _payload_carrier(m: mujoco.MjModel, source: RobotSource) -> str | None:
    for name in (FLANGE_BODY, PAYLOAD_BODY):
        if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name) >= 0:
            return name
    return None


def _readonly(arr: NDArray[np.float64]) -> NDArray[np.float64]:
    out = np.array(arr, dtype=np.float64, copy=True)
    out.setflags(write=False)
    return out


def _pinocchio(source: RobotSource, selection: ChainSelection, mj_model: mujoco.MjModel) -> pin.Model:
    """The nominal model: the file in Pinocchio, the same joints locked (``buildReducedModel``), and MuJoCo's
    ``jnt_limited`` respected (a URDF ``lower = upper = 0`` is no range in MuJoCo: (-inf, inf) in both)."""
    where = f"robot.model: {source.name}"
    try:
        full = (pin.buildModelFromMJCF(str(source.path)) if source.format == "mjcf"
                else pin.buildModelFromXML(pinocchio_urdf(source.text, selection)))
    except (RuntimeError, ValueError) as exc:
        text = str(exc)
        detail = text.split("message:", 1)[1] if "message:" in text else text   # past "From file: ..., at line"
        raise InvalidParameter(f"{where}: Pinocchio cannot read the file: "
                               f"{' '.join(detail.split())[:300] or type(exc).__name__}") from None
    model = reduce_pinocchio(full, selection, where=where)
    if model.nq == mj_model.njnt:
        free = ~np.asarray(mj_model.jnt_limited[:mj_model.njnt], dtype=bool)
        lower, upper = np.array(model.lowerPositionLimit), np.array(model.upperPositionLimit)
        lower[free], upper[free] = -np.inf, np.inf
        model.lowerPositionLimit, model.upperPositionLimit = lower, upper
    return model


def _with_locks(chain: ChainOptions, lock_joints: Sequence[str] | str) -> ChainOptions:
    """``chain`` with ``lock_joints`` (the shortcut argument of :func:`load_robot`) when given."""
    if not lock_joints:
        return chain
    lock = lock_joints if isinstance(lock_joints, str) else tuple(lock_joints)
    return ChainOptions(lock, chain.base_link, chain.tip_link, chain.balance_inertia)


def load_robot(*, model: str | Path = "ra605", gear_ratios: Sequence[float] | None = None,
               xml_path: str | Path | None = None, timestep_s: float | None = None,
               noslip_iterations: int | None = None, drive: DriveOverrides | None = None,
               lock_joints: Sequence[str] | str = (), chain: ChainOptions | None = None) -> RobotModel:
    """Build the true plant and the nominal model from one model file.

    Parameters
    ----------
    model : str or Path, keyword-only
        ``ra605`` (default, the packaged MJCF), ``ur5``, ``ur10``, ``panda``
        (example-robot-data URDFs; Panda's fingers locked) or a path to a
        URDF or MJCF file of a serial manipulator with revolute joints.
    gear_ratios : sequence of float, keyword-only, optional
        Gear ratios N (shortcut for ``drive.gear_ratios``); the file's by
        default (the paper's (80, 100, 80, 81, 80, 50) for the RA605;
        ``ilc_analysis.paper.GEAR_RATIOS_VENDOR`` for the HIWIN J4 = 108).
        Armature (J_m N^2) and actuator gear follow in both engines.
    xml_path : str or Path, keyword-only, optional
        A model file (same as ``model=xml_path``; kept for compatibility).
    timestep_s : float, keyword-only, optional
        Override of the file's physics step (s).
    noslip_iterations : int, keyword-only, optional
        Override of the file's noslip iterations (0 gives the soft,
        creeping frictionloss of plain MuJoCo).
    drive : DriveOverrides, keyword-only, optional
        Per-joint armature, friction and torque limits (``[robot]`` lists).
    lock_joints : sequence of str or str, keyword-only
        Joints to lock in both engines (e.g. gripper fingers), or ``"auto"``
        (:mod:`ctilc_runtime.sim.robot.chain`); shortcut for ``chain.lock_joints``.
    chain : ChainOptions, keyword-only, optional
        Locked joints, the chain's base and tip links, inertia balancing.

    Returns
    -------
    RobotModel
        Both models and the drive data.

    Raises
    ------
    InvalidParameter
        Bad drive data or timestep, missing or non-serial file, or engines that disagree.

    Examples
    --------
    >>> robot = load_robot()
    >>> robot.joint_names[0], float(robot.gear_ratios[3]), robot.substeps(1e-3)
    ('joint_1', 81.0, 4)
    >>> load_robot(model="panda").n_joints
    7
    """
    chain = _with_locks(chain or ChainOptions(), lock_joints)
    source = robot_source(model if xml_path is None else xml_path, key="robot.model" if xml_path is None else
                          "xml_path", balance_inertia=chain.balance_inertia)
    drive = drive or DriveOverrides()
    if gear_ratios is not None:
        drive = DriveOverrides(gear_ratios, drive.armature_kgm2, drive.coulomb_friction_nm,
                               drive.viscous_friction_nm_s_rad, drive.joint_torque_limit_nm)
    mj_model, data, selection = _compile_mujoco(source, drive, timestep_s=timestep_s,
                                                noslip_iterations=noslip_iterations, chain=chain)
    pin_model = _with_drive(_pinocchio(source, selection, mj_model), mj_model, data)
    robot = _assemble(mj_model, pin_model, data, source, selection)
    check_engine_agreement(robot)
    return robot


def _with_drive(pin_model: pin.Model, mj_model: mujoco.MjModel, data: dict[str, NDArray[np.float64]]) -> pin.Model:
    """The nominal model with the drive data MuJoCo compiled: armature, damping, friction, effort limits."""
    gears = data["gear"]
    pin_model.armature = data["rotor"] * gears ** 2
    dofs = [int(mj_model.jnt_dofadr[j]) for j in range(mj_model.njnt)]
    pin_model.damping = np.array(mj_model.dof_damping[dofs])
    pin_model.friction = np.array(mj_model.dof_frictionloss[dofs])
    pin_model.effortLimit = np.where(np.isfinite(data["motor_limit"]), data["motor_limit"] * gears, 0.0)
    return pin_model


def _tool_frame(mj_model: mujoco.MjModel, pin_model: pin.Model, tip_link: str = "",
                locked_bodies: tuple[str, ...] = ()) -> tuple[str, int]:
    """(MuJoCo site or body name, Pinocchio frame id) of the tool end: ``tool0``, else ``tip_link``, else the
    deepest body below the last joint that Pinocchio has a frame of."""
    for kind in (mujoco.mjtObj.mjOBJ_SITE, mujoco.mjtObj.mjOBJ_BODY):
        if mujoco.mj_name2id(mj_model, kind, TOOL_FRAME) >= 0 and pin_model.existFrame(TOOL_FRAME) and not tip_link:
            return TOOL_FRAME, int(pin_model.getFrameId(TOOL_FRAME))
    body = int(mj_model.body(tip_link).id) if tip_link else _leaf_body(mj_model, locked_bodies)
    name = mj_model.body(body).name
    while body > 0 and not pin_model.existFrame(name, pin.FrameType.BODY):     # a joint may share a link's name
        body = int(mj_model.body_parentid[body])
        name = mj_model.body(body).name
    return name, int(pin_model.getFrameId(name, pin.FrameType.BODY))


def _assemble(mj_model: mujoco.MjModel, pin_model: pin.Model, data: dict[str, NDArray[np.float64]],
              source: RobotSource, selection: ChainSelection) -> RobotModel:
    jnt = list(range(mj_model.njnt))
    dofs = [int(mj_model.jnt_dofadr[j]) for j in jnt]
    gears, rotor, motor_limit = data["gear"], data["rotor"], data["motor_limit"]
    tool_name, tool_id = _tool_frame(mj_model, pin_model, selection.tip_link, selection.locked_bodies)
    carrier = _payload_carrier(mj_model, source)
    return RobotModel(
        mj_model=mj_model, pin_model=pin_model, joint_names=tuple(mj_model.joint(j).name for j in jnt),
        gear_ratios=_readonly(gears), rotor_inertia_kgm2=_readonly(rotor),
        armature_kgm2=_readonly(rotor * gears ** 2), motor_torque_limit_nm=_readonly(motor_limit),
        joint_torque_limit_nm=_readonly(motor_limit * gears),
        coulomb_friction_nm=_readonly(mj_model.dof_frictionloss[dofs]),
        viscous_friction_nm_s_rad=_readonly(mj_model.dof_damping[dofs]),
        position_limits_rad=_readonly(_position_limits(mj_model)),
        timestep_s=float(mj_model.opt.timestep),
        flange_body_id=int(mj_model.body(carrier).id),
        tool_frame_id=tool_id,
        xml_path=source.path,
        source=source.name,
        tool_name=tool_name,
        chain=selection,
    )
