"""Arms beyond the RA605: example-robot-data URDFs and user files, in both engines.

References: MuJoCo (``mj_fullM``, ``qfrc_bias`` at rest) against Pinocchio
(``crba``, ``computeGeneralizedGravity``): two independent implementations
of rigid-body dynamics reading the same model text.  Relative tolerance
1e-9: both sum a few dozen products of the same inertials in double
precision (observed ~5e-16).
"""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from ilc_analysis.exceptions import InvalidParameter
from ctilc_runtime.sim.robot import BUILTIN_ROBOTS, load_robot, robot_source

ARMS = {"ra605": 6, "ur5": 6, "ur10": 6, "panda": 7}


def _dynamics(robot, q):
    m, pm = robot.mj_model, robot.pin_model
    d = mujoco.MjData(m)
    d.qpos[:] = q
    mujoco.mj_forward(m, d)
    mm = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, mm)
    pd = pm.createData()
    mp = pin.crba(pm, pd, q)
    mp = np.triu(mp) + np.triu(mp, 1).T
    return mm, mp, d.qfrc_bias.copy(), pin.computeGeneralizedGravity(pm, pd, q)


@pytest.mark.parametrize("name", sorted(ARMS))
def test_mass_matrix_and_gravity_agree_between_engines(name):
    robot = load_robot(model=name)
    assert robot.n_joints == ARMS[name] == len(robot.joint_names)
    rng = np.random.default_rng(7)
    lo, hi = robot.position_limits_rad[:, 0], robot.position_limits_rad[:, 1]
    for _ in range(5):
        q = rng.uniform(np.maximum(lo, -np.pi), np.minimum(hi, np.pi))
        mm, mp, g_mj, g_pin = _dynamics(robot, q)
        assert np.max(np.abs(mm - mp)) <= 1e-9 * np.max(np.abs(mp))
        assert np.max(np.abs(g_mj - g_pin)) <= 1e-9 * max(np.max(np.abs(g_pin)), 1e-12)
        assert np.all(np.linalg.eigvalsh(mp) > 0)


def test_joint_names_come_from_the_file():
    ur5 = load_robot(model="ur5")
    assert ur5.joint_names[0] == "shoulder_pan_joint" and ur5.joint_names[-1] == "wrist_3_joint"
    panda = load_robot(model="panda")
    assert all(n.startswith("panda_joint") for n in panda.joint_names)        # fingers locked, not joints


def test_locked_fingers_keep_their_mass():
    """Panda's fingers are fixed, not removed: the moving mass includes the hand and both fingers."""
    import xml.etree.ElementTree as ET

    src = robot_source("panda")
    original = ET.parse(src.path).getroot()
    total = sum(float(link.find("inertial/mass").get("value")) for link in original.findall("link")
                if link.find("inertial/mass") is not None)
    robot = load_robot(model="panda")
    base = sum(float(l.find("inertial/mass").get("value")) for l in original.findall("link")
               if l.get("name") == "panda_link0" and l.find("inertial/mass") is not None)
    assert robot.moving_mass_kg == pytest.approx(total - base, rel=1e-12)


def test_urdf_torque_limits_are_the_effort_limits():
    import xml.etree.ElementTree as ET

    robot = load_robot(model="ur5")
    root = ET.parse(robot_source("ur5").path).getroot()
    effort = {j.get("name"): float(j.find("limit").get("effort")) for j in root.findall("joint")
              if j.find("limit") is not None}
    assert robot.joint_torque_limit_nm.tolist() == [effort[n] for n in robot.joint_names]
    assert robot.gear_ratios.tolist() == [1.0] * 6                       # no actuator in the file


def test_drive_overrides_reach_both_engines():
    from ctilc_runtime.sim.robot import DriveOverrides

    drive = DriveOverrides(gear_ratios=[100.0] * 6, armature_kgm2=[0.5, 0.4, 0.3, 0.1, 0.1, 0.05],
                           coulomb_friction_nm=[1.0] * 6, viscous_friction_nm_s_rad=[2.0] * 6,
                           joint_torque_limit_nm=[200.0] * 6)
    robot = load_robot(model="ur5", drive=drive)
    assert robot.armature_kgm2.tolist() == [0.5, 0.4, 0.3, 0.1, 0.1, 0.05]
    assert np.allclose(robot.pin_model.armature, robot.armature_kgm2, rtol=0, atol=0)
    assert robot.coulomb_friction_nm.tolist() == [1.0] * 6 and robot.viscous_friction_nm_s_rad.tolist() == [2.0] * 6
    assert robot.motor_torque_limit_nm.tolist() == [2.0] * 6                # 200 N m / gear 100


def test_wrong_length_list_names_key_and_length():
    from ctilc_runtime.sim.robot import DriveOverrides

    with pytest.raises(InvalidParameter, match=r"^gear_ratios: expected 7 values \(one per joint"):
        load_robot(model="panda", gear_ratios=[1.0] * 6)
    with pytest.raises(InvalidParameter, match=r"^armature_kgm2: expected 6 values"):
        load_robot(model="ur5", drive=DriveOverrides(armature_kgm2=[0.1] * 7))


_LINK = '<link name="{0}"><inertial><origin xyz="0 0 0.1"/><mass value="1"/>' \
        '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>'


def _urdf(joints):
    links = {"base"} | {c for _, _, c, _ in joints}
    body = "".join(_LINK.format(n) for n in sorted(links))
    js = "".join(f'<joint name="{n}" type="{t}"><parent link="{p}"/><child link="{c}"/>'
                 f'<origin xyz="0 0 0.2"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="10" velocity="1"/>'
                 f'</joint>' for n, p, c, t in joints)
    return f'<robot name="t">{body}{js}</robot>'


def test_user_urdf_two_link_arm(tmp_path):
    f = tmp_path / "two.urdf"
    f.write_text(_urdf([("j1", "base", "l1", "revolute"), ("j2", "l1", "l2", "revolute")]))
    robot = load_robot(model=str(f))
    assert robot.joint_names == ("j1", "j2")
    # Closed form at q = 0 with the links upright: gravity torque is zero (COMs above the axes)
    _, mp, g_mj, g_pin = _dynamics(robot, np.zeros(2))
    assert np.allclose(g_pin, 0.0, atol=1e-12) and np.allclose(g_mj, 0.0, atol=1e-12)


def test_prismatic_and_branching_models_are_refused(tmp_path):
    f = tmp_path / "prism.urdf"
    f.write_text(_urdf([("j1", "base", "l1", "revolute"), ("slide", "l1", "l2", "prismatic")]))
    with pytest.raises(InvalidParameter, match=r"robot\.model: .*expected revolute joints only, got slide joint 'slide'"):
        load_robot(model=str(f))
    g = tmp_path / "tree.urdf"
    g.write_text(_urdf([("j1", "base", "l1", "revolute"), ("j2", "base", "l2", "revolute")]))
    with pytest.raises(InvalidParameter, match="expected a serial chain"):
        load_robot(model=str(g))


def test_bad_files_are_refused_with_the_key(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot><link")
    with pytest.raises(InvalidParameter, match=r"^robot\.model: expected well-formed XML"):
        load_robot(model=str(bad))
    other = tmp_path / "x.xml"
    other.write_text("<sdf/>")
    with pytest.raises(InvalidParameter, match=r"^robot\.model: expected a URDF \(<robot>\) or MJCF"):
        load_robot(model=str(other))
    with pytest.raises(InvalidParameter, match=r"^robot\.model: expected an existing"):
        load_robot(model=str(tmp_path / "nope.urdf"))
    assert set(BUILTIN_ROBOTS) == {"ra605", "ur5", "ur10", "panda"}
