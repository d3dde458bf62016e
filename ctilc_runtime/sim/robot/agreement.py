"""The engines agree: MuJoCo (true plant) and Pinocchio (nominal model) describe one arm.

:func:`check_engine_agreement` runs at every load
(:func:`~ctilc_runtime.sim.robot.model.load_robot`, whose
:class:`~ctilc_runtime.sim.robot.model.RobotModel` every function here takes): joint names and order,
armature, position limits, the tool position, the mass matrix and gravity
at a deterministic test pose (:func:`check_pose`).
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import mujoco
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ilc_analysis.exceptions import InvalidParameter

__all__ = ["check_engine_agreement", "check_pose"]

#: Deterministic test pose for the engine-agreement check (rad): all joints
#: away from zero so that a flipped axis or swapped joint moves the tool.
_CHECK_POSE_RAD = (0.3, -0.4, 0.5, -0.6, 0.7, -0.8)


def _position_limits(mj_model: mujoco.MjModel) -> NDArray[np.float64]:
    """(n, 2) joint ranges in rad; a hinge without range (``limited`` false, MuJoCo's range [0, 0]) gets
    (-inf, inf), as Pinocchio reads it."""
    limits = np.array(mj_model.jnt_range[:mj_model.njnt], dtype=np.float64)
    free = ~np.asarray(mj_model.jnt_limited[:mj_model.njnt], dtype=bool)
    limits[free] = (-np.inf, np.inf)
    return limits


def check_pose(robot: Any) -> NDArray[np.float64]:
    """Deterministic test pose (rad): every joint away from zero and inside its limits.

    The RA605 keeps its historical pose (0.3, -0.4, ..., -0.8); other arms
    get +-(0.3 + 0.1 i) clipped to the inner 80 % of each range.
    """
    n = robot.n_joints
    q = np.array([(0.3 + 0.1 * i) * (-1) ** i for i in range(n)])
    lo, hi = robot.position_limits_rad[:, 0], robot.position_limits_rad[:, 1]
    bounded = np.isfinite(lo) & np.isfinite(hi) & (hi > lo)        # a hinge without range has (-inf, inf)
    span = np.where(bounded, hi - lo, 0.0)
    return np.where(bounded, np.clip(q, lo + 0.1 * span, hi - 0.1 * span), q)


def _dynamics_gap(robot: Any, q: NDArray[np.float64]) -> tuple[float, float]:
    """Relative differences of the mass matrix and gravity torque between the engines at ``q``."""
    mj, pm = robot.mj_model, robot.pin_model
    data = mujoco.MjData(mj)
    data.qpos[:] = q
    mujoco.mj_forward(mj, data)
    m_mj = np.zeros((mj.nv, mj.nv))
    mujoco.mj_fullM(mj, data, m_mj)
    pdata = pm.createData()
    m_pin = pin.crba(pm, pdata, q)
    m_pin = np.triu(m_pin) + np.triu(m_pin, 1).T
    g_pin = pin.computeGeneralizedGravity(pm, pdata, q)
    g_mj = data.qfrc_bias                                 # qvel = 0: the bias force is gravity alone
    m_gap = float(np.max(np.abs(m_mj - m_pin)) / max(np.max(np.abs(m_pin)), 1e-300))
    g_gap = float(np.max(np.abs(g_mj - g_pin)) / max(np.max(np.abs(g_pin)), 1e-12))
    return m_gap, g_gap


def check_engine_agreement(robot: Any, *, q_rad: Sequence[float] | None = None,
                           tol_m: float = 1e-9, tol_rel: float = 1e-9) -> None:
    """Raise unless MuJoCo and Pinocchio describe the same chain.

    Checks joint names and order (MuJoCo joint i has qpos address i and is
    Pinocchio joint i + 1), armature, position limits, the tool position at a
    test pose (a flipped axis, a swapped joint or a wrong offset moves it),
    and the mass matrix M(q) and gravity torque G(q) at that pose.

    Parameters
    ----------
    robot : RobotModel
        Loaded models.
    q_rad : sequence of float, keyword-only, optional
        Test pose (rad); :func:`check_pose` by default.
    tol_m : float, keyword-only
        Allowed tool position difference (m).  1e-9 m: both engines compute
        the same products of rotations in double precision (~1e-16 m apart).
    tol_rel : float, keyword-only
        Allowed relative difference of M and G (max-norm relative to the
        Pinocchio value).  1e-9: both are sums of a few dozen products of
        the same inertials in double precision (~1e-16 relative observed).

    Raises
    ------
    InvalidParameter
        Naming ``xml_path`` and what differs.
    """
    mj, pm = robot.mj_model, robot.pin_model
    n = robot.n_joints
    where = f"xml_path: {robot.xml_path.name}"
    pin_names = tuple(pm.names[1:])
    mj_names = tuple(mj.joint(i).name for i in range(mj.njnt))
    if pin_names != robot.joint_names or mj_names != robot.joint_names:
        raise InvalidParameter(f"{where} joint order differs: MuJoCo {mj_names}, Pinocchio {pin_names}")
    if list(mj.jnt_qposadr) != list(range(n)) or pm.nq != n or pm.nv != n:
        raise InvalidParameter(f"{where} expected {n} hinge joints with qpos addresses 0..{n - 1}")
    if not np.allclose(mj.dof_armature, pm.armature, rtol=1e-12, atol=0.0):
        raise InvalidParameter(f"{where} armature differs: {mj.dof_armature} vs {pm.armature}")
    limits = _position_limits(mj)
    pin_limits = np.column_stack([pm.lowerPositionLimit, pm.upperPositionLimit])
    if not np.allclose(limits, pin_limits, rtol=1e-9, atol=0.0):     # equal infinities compare equal
        j = int(np.argmax(np.any(~np.isclose(limits, pin_limits, rtol=1e-9, atol=0.0), axis=1)))
        raise InvalidParameter(f"{where} position limits of joint {robot.joint_names[j]!r} differ between the "
                               f"engines: MuJoCo {limits[j].tolist()}, Pinocchio {pin_limits[j].tolist()} rad")
    q = np.asarray(_CHECK_POSE_RAD if q_rad is None and robot.source == "ra605"
                   else check_pose(robot) if q_rad is None else q_rad, dtype=np.float64)
    data = mujoco.MjData(mj)
    data.qpos[:] = q
    mujoco.mj_kinematics(mj, data)
    site = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_SITE, robot.tool_name)
    p_mj = data.site(site).xpos if site >= 0 else data.body(robot.tool_name).xpos
    pdata = pm.createData()
    pin.framesForwardKinematics(pm, pdata, q)
    p_pin = pdata.oMf[robot.tool_frame_id].translation
    gap = float(np.max(np.abs(p_mj - p_pin)))
    if not math.isfinite(gap) or gap > tol_m:
        raise InvalidParameter(f"{where} tool position differs by {gap:.3g} m at q = {q.round(3)}")
    m_gap, g_gap = _dynamics_gap(robot, q)
    if not (m_gap <= tol_rel and g_gap <= tol_rel):
        raise InvalidParameter(f"{where} dynamics differ between the engines at q = {q.round(3)}: "
                               f"mass matrix by {m_gap:.3g}, gravity by {g_gap:.3g} (relative)")
