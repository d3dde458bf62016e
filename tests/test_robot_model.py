"""The RA605 MJCF file and its two-engine loader.

References: the numbers in ``/work/shared/ra605_facts.md`` (copied here as
literals), the other engine (MuJoCo vs Pinocchio), and closed forms.  Both
engines compute the same rigid-body quantities in double precision; they
agree to ~1e-15 relative, so 1e-9 leaves six orders of magnitude for
summation-order differences while still catching any modelling difference
(the smallest physical entry -- the 1e-6 kg flange placeholder -- would show
up at ~1e-8).
"""

from __future__ import annotations

import copy
import dataclasses

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from ctilc_runtime.sim.robot import (DEFAULT_XML_PATH, JOINT_NAMES, check_engine_agreement,
                                 disturbance_trial, load_robot, substeps_for)
from ctilc_runtime.sim.trajectory import multisine_trajectory
from ilc_analysis.exceptions import InvalidParameter, InvalidType
from ilc_analysis.paper import GEAR_RATIOS, GEAR_RATIOS_VENDOR

#: Relative tolerance of engine-vs-engine comparisons (see module docstring).
REL_TOL = 1e-9

# ---- facts file literals (ra605_facts.md) ---------------------------------
FACT_ORIGINS_M = [(0, 0, 0.375), (0, 0.03, 0), (0, 0, 0.34), (0, 0, 0.04), (0, 0.338, 0),
                  (0, 0.0865, 0)]
FACT_AXES = [(0, 0, 1), (1, 0, 0), (1, 0, 0), (0, 1, 0), (1, 0, 0), (0, 1, 0)]
FACT_LIMITS_DEG = [(-165, 165), (-125, 85), (-55, 185), (-190, 190), (-115, 115), (-360, 360)]
FACT_FLANGE_AT_ZERO_M = (0.0, 0.4545, 0.755)
FACT_ROTOR_INERTIA_KGM2 = np.array([0.6, 0.6, 0.3, 0.1, 0.1, 0.05]) * 1e-4
FACT_COULOMB_NM = np.array([3, 3, 2, 0.4, 0.4, 0.3])
FACT_VISCOUS_NM_S_RAD = np.array([3, 3, 2, 0.3, 0.3, 0.2])
#: (mass @1100 kg/m^3, COM, diagonal I/m, products I/m) per body, base first.
FACT_INERTIA_TABLE = {
    "base_link": (8.18, (0.0, -0.0099, 0.1127), (0.00762, 0.00688, 0.00529), (0.0, 0.0, -0.00002)),
    "link_1": (3.90, (0.0, 0.0148, -0.0557), (0.00537, 0.00520, 0.00321), (0.0, 0.0, -0.00077)),
    "link_2": (7.79, (-0.0178, -0.0105, 0.1513), (0.01431, 0.01889, 0.00682),
               (0.00006, -0.00006, 0.00006)),
    "link_3": (2.72, (0.0, 0.0046, 0.0186), (0.00374, 0.00243, 0.00334), (0.0, 0.0, -0.00040)),
    "link_4": (3.05, (0.0, 0.2105, 0.0), (0.00589, 0.00219, 0.00639), (0.0, 0.0, 0.0)),
    "link_5": (0.49, (0.0, 0.0152, 0.0), (0.00126, 0.00069, 0.00118), (0.0, 0.0, 0.0)),
    "link_6": (0.06, (0.0, -0.0082, 0.0), (0.00030, 0.00055, 0.00030), (0.0, 0.0, 0.0)),
}


@pytest.fixture(scope="module")
def robot():
    return load_robot()


def _random_states(robot, n, seed):
    rng = np.random.default_rng(seed)
    low, high = robot.position_limits_rad.T
    for _ in range(n):
        yield rng.uniform(low, high), rng.normal(scale=2.0, size=6), rng.normal(scale=20.0, size=6)


def _mj_mass_matrix(robot, q):
    data = mujoco.MjData(robot.mj_model)
    data.qpos[:] = q
    mujoco.mj_forward(robot.mj_model, data)
    out = np.zeros((6, 6))
    mujoco.mj_fullM(robot.mj_model, data, out)
    return out, data


def _rel_err(a, b):
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


# ---- the file against the facts ------------------------------------------
def test_joint_names_order_and_axes_match_facts(robot):
    m, pm = robot.mj_model, robot.pin_model
    assert robot.joint_names == JOINT_NAMES
    assert tuple(pm.names[1:]) == JOINT_NAMES
    assert tuple(m.joint(i).name for i in range(m.njnt)) == JOINT_NAMES
    np.testing.assert_array_equal(m.jnt_axis, np.array(FACT_AXES, dtype=float))
    shortnames = [pm.joints[i].shortname() for i in range(1, 7)]
    assert shortnames == ["JointModelR" + "XYZ"[int(np.argmax(a))] for a in FACT_AXES]
    for i, origin in enumerate(FACT_ORIGINS_M):
        # Exact decimal literals parsed by both engines: equality to 1e-15 m.
        np.testing.assert_allclose(pm.jointPlacements[i + 1].translation, origin, atol=1e-15)
        np.testing.assert_allclose(m.body_pos[m.body(f"link_{i + 1}").id], origin, atol=1e-15)


def test_flange_position_at_zero_pose_matches_facts(robot):
    data = mujoco.MjData(robot.mj_model)
    mujoco.mj_kinematics(robot.mj_model, data)
    pdata = robot.pin_model.createData()
    pin.framesForwardKinematics(robot.pin_model, pdata, np.zeros(6))
    # Sum of exact decimal offsets: 1e-12 m covers float addition only.
    np.testing.assert_allclose(data.site("tool0").xpos, FACT_FLANGE_AT_ZERO_M, atol=1e-12)
    np.testing.assert_allclose(pdata.oMf[robot.tool_frame_id].translation,
                               FACT_FLANGE_AT_ZERO_M, atol=1e-12)


def test_joint_limits_and_friction_match_facts(robot):
    # Radians are written with 8 significant digits in the file: 1e-7 rad.
    np.testing.assert_allclose(robot.position_limits_rad, np.radians(FACT_LIMITS_DEG), atol=1e-7)
    np.testing.assert_allclose(robot.pin_model.lowerPositionLimit, np.radians(FACT_LIMITS_DEG)[:, 0],
                               atol=1e-7)
    np.testing.assert_array_equal(robot.coulomb_friction_nm, FACT_COULOMB_NM)
    np.testing.assert_array_equal(robot.viscous_friction_nm_s_rad, FACT_VISCOUS_NM_S_RAD)
    # Pinocchio reads the same friction (not used by its rnea, kept for reference).
    np.testing.assert_array_equal(robot.pin_model.upperDryFrictionLimit, FACT_COULOMB_NM)
    np.testing.assert_array_equal(robot.pin_model.damping, FACT_VISCOUS_NM_S_RAD)


def test_inertials_match_facts_table_and_are_physical(robot):
    m = robot.mj_model
    for name, (mass, com, diag, prod) in FACT_INERTIA_TABLE.items():
        body = m.body(name).id
        tensor_per_kg = np.array([[diag[0], prod[0], prod[1]],
                                  [prod[0], diag[1], prod[2]],
                                  [prod[1], prod[2], diag[2]]])
        principal = np.sort(np.linalg.eigvalsh(mass * tensor_per_kg))
        assert m.body_mass[body] == pytest.approx(mass, rel=1e-12)  # literal copied
        np.testing.assert_allclose(m.body_ipos[body], com, atol=1e-15)
        # The file stores m * (I/m) rounded to 7 significant digits: rel 1e-6.
        np.testing.assert_allclose(np.sort(m.body_inertia[body]), principal, rtol=1e-6)
        a, b, c = principal
        assert a > 0 and a + b >= c  # triangle inequality (margin >= 5e-5 m^2/kg * m)


def test_total_and_moving_mass(robot):
    masses = [row[0] for row in FACT_INERTIA_TABLE.values()]
    placeholder_kg = 1e-6
    # Exact sums of two-decimal literals: 1e-12 kg covers float addition.
    assert robot.total_mass_kg == pytest.approx(sum(masses) + placeholder_kg, abs=1e-12)
    assert robot.moving_mass_kg == pytest.approx(sum(masses[1:]) + placeholder_kg, abs=1e-12)
    pin_total = sum(robot.pin_model.inertias[i].mass for i in range(robot.pin_model.njoints))
    assert pin_total == pytest.approx(robot.total_mass_kg, abs=1e-12)


def test_simulation_options(robot):
    m = robot.mj_model
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert m.opt.timestep == 2.5e-4
    assert m.opt.noslip_iterations == 10
    assert np.all(m.geom_contype == 0) and np.all(m.geom_conaffinity == 0)
    primitive = {int(mujoco.mjtGeom.mjGEOM_CAPSULE), int(mujoco.mjtGeom.mjGEOM_BOX)}
    assert set(int(t) for t in m.geom_type) <= primitive
    assert robot.substeps(1e-3) == 4


# ---- engine against engine -----------------------------------------------
def test_mass_matrix_agrees_between_engines(robot):
    pdata = robot.pin_model.createData()
    for q, _, _ in _random_states(robot, 25, seed=1):
        m_mj, _ = _mj_mass_matrix(robot, q)
        m_pin = pin.crba(robot.pin_model, pdata, q)
        m_pin = np.triu(m_pin) + np.triu(m_pin, 1).T
        assert _rel_err(m_pin, m_mj) < REL_TOL


def test_gravity_agrees_between_engines(robot):
    pdata = robot.pin_model.createData()
    data = mujoco.MjData(robot.mj_model)
    for q, _, _ in _random_states(robot, 25, seed=2):
        data.qpos[:] = q
        data.qvel[:] = 0.0
        mujoco.mj_forward(robot.mj_model, data)
        g_pin = pin.computeGeneralizedGravity(robot.pin_model, pdata, q)
        assert _rel_err(g_pin, data.qfrc_bias) < REL_TOL
        assert _rel_err(pin.rnea(robot.pin_model, pdata, q, np.zeros(6), np.zeros(6)),
                        data.qfrc_bias) < REL_TOL


def test_inverse_dynamics_agrees_between_engines(robot):
    """rnea(q, v, a) = qfrc_inverse + qfrc_passive with constraints off.

    With friction-loss and limit constraints disabled, MuJoCo's inverse
    dynamics is ``M a + c - qfrc_passive``; the passive force of this model is
    the joint damping ``-b v`` (checked against the closed form too).
    """
    m = copy.deepcopy(robot.mj_model)
    m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
    data = mujoco.MjData(m)
    pdata = robot.pin_model.createData()
    for q, v, a in _random_states(robot, 25, seed=3):
        data.qpos[:], data.qvel[:], data.qacc[:] = q, v, a
        mujoco.mj_inverse(m, data)
        tau_pin = pin.rnea(robot.pin_model, pdata, q, v, a)
        assert _rel_err(data.qfrc_inverse + data.qfrc_passive, tau_pin) < REL_TOL
        np.testing.assert_allclose(data.qfrc_passive, -FACT_VISCOUS_NM_S_RAD * v,
                                   rtol=1e-12, atol=1e-12)  # one product per entry


@pytest.mark.parametrize("gears", [GEAR_RATIOS, GEAR_RATIOS_VENDOR], ids=["paper", "vendor"])
def test_armature_is_rotor_inertia_times_gear_squared(gears):
    robot = load_robot(gear_ratios=gears)
    expected = FACT_ROTOR_INERTIA_KGM2 * np.asarray(gears) ** 2
    # One multiplication of exact decimals: rel 1e-12.
    np.testing.assert_allclose(robot.mj_model.dof_armature, expected, rtol=1e-12)
    np.testing.assert_allclose(robot.pin_model.armature, expected, rtol=1e-12)
    np.testing.assert_allclose(robot.rotor_inertia_kgm2, FACT_ROTOR_INERTIA_KGM2, rtol=1e-12)
    np.testing.assert_array_equal(robot.mj_model.actuator_gear[:, 0], gears)
    np.testing.assert_array_equal(robot.gear_ratios, gears)


def test_vendor_gear_changes_only_joint4_inertia_in_both_engines(robot):
    vendor = load_robot(gear_ratios=GEAR_RATIOS_VENDOR)
    q = np.array([0.2, -0.3, 0.4, 0.5, -0.6, 0.7])
    delta = np.zeros((6, 6))
    delta[3, 3] = FACT_ROTOR_INERTIA_KGM2[3] * (108.0 ** 2 - 81.0 ** 2)  # closed form
    for r0, r1 in ((robot, vendor),):
        m0, _ = _mj_mass_matrix(r0, q)
        m1, _ = _mj_mass_matrix(r1, q)
        np.testing.assert_allclose(m1 - m0, delta, atol=1e-12)  # difference of O(1) numbers
        p0 = pin.crba(r0.pin_model, r0.pin_model.createData(), q)
        p1 = pin.crba(r1.pin_model, r1.pin_model.createData(), q)
        np.testing.assert_allclose(np.triu(p1 - p0), np.triu(delta), atol=1e-12)


# ---- actuators and torque limits -----------------------------------------
def test_actuator_maps_motor_torque_to_joint_torque_and_clamps(robot):
    m = robot.mj_model
    data = mujoco.MjData(m)
    ctrl = 0.5 * robot.motor_torque_limit_nm * np.array([1, -1, 1, -1, 1, -1])
    data.ctrl[:] = ctrl
    mujoco.mj_forward(m, data)
    np.testing.assert_allclose(data.qfrc_actuator, robot.gear_ratios * ctrl, rtol=1e-12)
    data.ctrl[:] = 10.0 * robot.motor_torque_limit_nm
    mujoco.mj_forward(m, data)
    np.testing.assert_allclose(data.qfrc_actuator, robot.joint_torque_limit_nm, rtol=1e-12)
    np.testing.assert_allclose(robot.joint_torque_limit_nm,
                               robot.gear_ratios * m.actuator_ctrlrange[:, 1], rtol=1e-12)


def test_torque_limits_cover_the_test_trajectory_with_margin(robot):
    """Limits exceed rnea + true friction + |tau_d| with a 3 kg payload by >= 3x.

    3x leaves room for feedback torque during transients; the payload is the
    upper end of the mismatch range, added independently here with Pinocchio.
    """
    model = pin.Model(robot.pin_model)
    frame = model.frames[model.getFrameId("flange")]
    payload = pin.Inertia(3.0, np.array([0.0, 0.05, 0.0]), np.eye(3) * 0.4 * 3.0 * 0.05 ** 2)
    model.inertias[frame.parentJoint] = model.inertias[frame.parentJoint] + frame.placement.act(payload)
    data = model.createData()
    traj = multisine_trajectory()
    tau = np.array([pin.rnea(model, data, q, v, a)
                    for q, v, a in zip(traj.q_rad[::5], traj.qd_rad_s[::5], traj.qdd_rad_s2[::5])])
    qd = traj.qd_rad_s[::5]
    tau += FACT_COULOMB_NM * np.sign(qd) + FACT_VISCOUS_NM_S_RAD * qd
    dist = disturbance_trial(n_samples=traj.time_s.size, dt_s=1e-3, trial=0).total_nm
    need = np.abs(tau).max(axis=0) + np.abs(dist).max(axis=0)
    assert np.all(robot.joint_torque_limit_nm >= 3.0 * need), need


def test_coulomb_friction_holds_a_joint_below_breakaway(robot):
    """With noslip the frictionloss constraint sticks: drift < 1e-4 rad in 0.5 s.

    Gravity is compensated exactly (Pinocchio) and 50 % of the Coulomb level
    is added; plain soft frictionloss would creep ~1e-2 rad/s, i.e. ~5e-3 rad.
    """
    m = robot.mj_model
    data = mujoco.MjData(m)
    q0 = np.radians([0.0, -20.0, 20.0, 0.0, -60.0, 0.0])
    data.qpos[:] = q0
    g = pin.computeGeneralizedGravity(robot.pin_model, robot.pin_model.createData(), q0)
    data.ctrl[:] = (g + 0.5 * FACT_COULOMB_NM) / robot.gear_ratios
    mujoco.mj_step(m, data, nstep=2000)
    assert np.max(np.abs(data.qpos - q0)) < 1e-4


# ---- checks and errors -----------------------------------------------------
@pytest.mark.parametrize("period, step, n", [(1e-3, 1e-3, 1), (1e-3, 5e-4, 2), (1e-3, 2.5e-4, 4),
                                             (1e-3, 1e-4, 10), (2e-3, 2.5e-4, 8)])
def test_substeps_for_integer_ratios(period, step, n):
    assert substeps_for(period, step) == n


@pytest.mark.parametrize("period, step", [(1e-3, 3e-4), (1e-3, 2e-3), (1e-3, 6e-4)])
def test_substeps_for_rejects_non_integer_ratio(period, step):
    with pytest.raises(InvalidParameter, match=r"^control_period_s: expected an integer multiple "
                                               r"of timestep_s"):
        substeps_for(period, step)


@pytest.mark.parametrize("period, step, name", [(0.0, 1e-3, "control_period_s"),
                                                (1e-3, -1.0, "timestep_s"),
                                                (float("nan"), 1e-3, "control_period_s")])
def test_substeps_for_rejects_bad_values(period, step, name):
    with pytest.raises(InvalidParameter, match=f"^{name}:"):
        substeps_for(period, step)


def test_load_robot_rejects_bad_arguments(tmp_path):
    with pytest.raises(InvalidParameter, match="^gear_ratios: expected 6 values"):
        load_robot(gear_ratios=(80.0, 100.0))
    with pytest.raises(InvalidParameter, match="^gear_ratios: expected values > 0"):
        load_robot(gear_ratios=(80.0, 100.0, 80.0, -81.0, 80.0, 50.0))
    with pytest.raises(InvalidType, match="^gear_ratios:"):
        load_robot(gear_ratios="80 100 80 81 80 50")
    with pytest.raises(InvalidParameter, match="^xml_path: expected an existing MJCF file"):
        load_robot(xml_path=tmp_path / "missing.xml")
    with pytest.raises(InvalidParameter, match="^timestep_s:"):
        load_robot(timestep_s=0.0)


def test_load_robot_timestep_override():
    robot = load_robot(timestep_s=5e-4, noslip_iterations=0)
    assert robot.timestep_s == 5e-4 and robot.substeps(1e-3) == 2
    assert robot.mj_model.opt.noslip_iterations == 0


def test_engine_agreement_check_catches_a_flipped_axis(robot, tmp_path):
    text = DEFAULT_XML_PATH.read_text()
    flipped = text.replace('<joint name="joint_3" type="hinge" axis="1 0 0"',
                           '<joint name="joint_3" type="hinge" axis="-1 0 0"')
    assert flipped != text
    path = tmp_path / "flipped.xml"
    path.write_text(flipped)
    wrong = dataclasses.replace(robot, pin_model=pin.buildModelFromMJCF(str(path)))
    wrong.pin_model.armature = robot.pin_model.armature.copy()
    with pytest.raises(InvalidParameter, match="^xml_path: .*tool position differs"):
        check_engine_agreement(wrong)
    check_engine_agreement(robot)  # the real pair passes
