"""Your own arm (issues 12 and 25): other robots through config and CLI, defaults derived from the arm, a design
that scales, chains pulled out of trees, trajectories from files.

References: the design's claims are re-checked by the analysis
(:func:`ilc_analysis.analysis.analyze`, :func:`ilc_analysis.dob.robust.loop_margins`),
which do not use :mod:`ilc_analysis.design.gains`; derived defaults against
closed forms worked here from the URDF text (masses, a sphere's inertia) and
against Pinocchio itself (``crba`` on a model built here from the file); a
locked chain against a Pinocchio model built here from a text whose locked
joints are made ``fixed`` (another route than ``buildReducedModel``);
coupled-mode ratios against ``numpy.linalg.eigvals`` of M^-1 M0 computed here
from MuJoCo's ``mj_fullM`` and Pinocchio's ``crba``; the file trajectory
against the file's own samples.
"""

from __future__ import annotations

import io
import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from ctilc_runtime.cli import main
from ilc_analysis.exceptions import ConfigError

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "arms"
#: The old default payload (the RA605's), which made W_22 <= 0 on asr TwoDofs (issue 25).
RA605_PAYLOAD = ["mismatch.payload_mass_kg=2", "mismatch.payload_inertia_kgm2=0.002", "mismatch.payload_com_x_m=0",
                 "mismatch.payload_com_y_m=0.05", "mismatch.payload_com_z_m=0"]


def _json(argv):
    out = io.StringIO()
    code = main(argv, out=out)
    return code, json.loads(out.getvalue())


@pytest.fixture(scope="module")
def ur10_config():
    from ctilc_runtime.experiment.arm_config import load_arm_config

    return load_arm_config(robot="ur10")


def test_per_joint_keys_have_the_arms_length(ur10_config):
    from ctilc_runtime.experiment.arm_config import load_arm_config

    assert ur10_config.n_joints == 6 and len(ur10_config.get("pd.kp")) == 6
    assert ur10_config.get("robot.model") == "ur10" and ur10_config.get("sensors.encoder_bits") == 24
    explicit = load_arm_config(robot="ur10", overrides=["pd.kp=900", "pd.kd=60", "dob.cutoff_hz=8",
                                                        "ilc.robust_cutoff_hz=5"])
    assert explicit.get("pd.kp") == (900.0,) * 6 and explicit.get("ilc.robust_cutoff_hz") == (5.0,) * 6


def test_ur10_designed_gains_satisfy_the_rule_they_claim(ur10_config):
    """ur10 failed to design before issue 25 ("no wn keeps a 45 deg phase margin"): the gains on the normalised
    plant, checked by the analysis and the loop margins, independently of the design code."""
    from ilc_analysis.analysis import analyze
    from ilc_analysis.dob.observer import design_q
    from ilc_analysis.dob.robust import loop_margins
    from ilc_analysis.systems.pd_loops import PdGains
    from ilc_analysis.dob.sampled_loop import discretize_dob, loop_factor

    from ctilc_runtime.experiment.arm_plants import arm_plant_set

    cfg = ur10_config
    ps = arm_plant_set(cfg)
    result = analyze(cfg, plant_set=ps)
    dt = cfg.get("sampling.T_s")
    for j, ja in enumerate(result.joints):
        kp, kd = cfg.joint("pd.kp", j), cfg.joint("pd.kd", j)
        center = math.sqrt(ps.alpha_min[j] * ps.alpha_max[j])           # the joint's central inertia ratio
        wn = kd / (2.0 * center)
        assert kp == pytest.approx(center * wn * wn, rel=1e-9)            # critically damped at alpha = a_c
        assert wn * dt <= 0.1 * (1 + 1e-12)                               # wn T <= 0.1
        for kind in ("control", "command"):                               # ILC condition with margin 0.1
            assert ja.ilc[kind].sampled.hinf <= 0.9 + 1e-9, (j, kind, ja.ilc[kind].sampled.hinf)
        lo, hi = 0.8 * ps.alpha_min[j], 1.25 * ps.alpha_max[j]
        fac = loop_factor(PdGains(kp, kd), discretize_dob(design_q(2, cfg.joint("dob.cutoff_hz", j)), dt_s=dt,
                                                          method="tustin"), dt_s=dt)
        assert loop_margins(fac, alpha_min=lo, alpha_max=hi).robust.holds  # stable over the widened range
        pd_only = loop_margins(loop_factor(PdGains(kp, kd), None, dt_s=dt), alpha_min=lo, alpha_max=hi)
        assert pd_only.worst_phase_margin_deg >= 45.0 - 1e-9
    assert all(j.holds for j in result.joints)


def _subtree_mass(urdf: Path, joint: str) -> float:
    """Mass of the child link of ``joint`` and every link below it, from the URDF text."""
    root = ET.parse(urdf).getroot()
    children: dict[str, list[str]] = {}
    child_of = {}
    for j in root.findall("joint"):
        children.setdefault(j.find("parent").get("link"), []).append(j.find("child").get("link"))
        child_of[j.get("name")] = j.find("child").get("link")
    mass = {lk.get("name"): float(lk.find("inertial/mass").get("value")) if lk.find("inertial/mass") is not None
            else 0.0 for lk in root.findall("link")}
    stack, total = [child_of[joint]], 0.0
    while stack:
        link = stack.pop()
        total += mass[link]
        stack += children.get(link, [])
    return total


def test_design_json_states_every_derived_default_with_its_reason():
    from ctilc_runtime.sim.robot.sources import robot_source

    code, d = _json(["design", "--robot", "ur10", "--json"])
    assert code == 0 and d["robot"] == "ur10" and d["n_joints"] == 6 and len(d["joints"]) == 6 and d["rule"]
    assert d["joint_names"][0] == "shoulder_pan_joint"
    assert {"kp", "kd", "dob_cutoff_hz", "ilc_robust_cutoff_hz", "inertia_ratio_range", "alpha_center",
            "inertia"} <= set(d["joints"][0])
    defaults = d["defaults"]
    for key in ("mismatch.payload_mass_kg", "mismatch.payload_inertia_kgm2", "disturbance.repetitive_amplitude_nm",
                "trajectory.peak_deg", "trajectory.q0_deg", "robot.armature_kgm2"):
        assert defaults[key]["reason"], key
    distal = _subtree_mass(robot_source("ur10").path, "wrist_3_joint")    # what the last joint moves
    mass = defaults["mismatch.payload_mass_kg"]["value"]
    assert "lowered" not in defaults["mismatch.payload_mass_kg"]["reason"]   # ur10's wrist carries half its link
    assert mass == pytest.approx(0.5 * distal, rel=1e-6)
    radius = (3.0 * mass / (4.0 * math.pi * (2.0 / (4.0 / 3.0 * math.pi * 0.05 ** 3)))) ** (1 / 3)   # RA605's density
    assert defaults["mismatch.payload_inertia_kgm2"]["value"] == pytest.approx(0.4 * mass * radius ** 2, rel=1e-6)
    com = [defaults[f"mismatch.payload_com_{c}_m"]["value"] for c in "xyz"]
    assert math.hypot(*com) == pytest.approx(radius, rel=1e-6)            # one radius out of the tool frame
    assert d["robot_import"]["locked_joints"] == [] and d["robot_import"]["tool_frame"] == "tool0"


# --------------------------------------------------------------------- an n != 6 URDF without armature
@pytest.fixture(scope="module")
def planar3_run():
    """One short run of the hand-written 3-link planar URDF (no armature, no actuators), defaults only."""
    code, d = _json(["run", "--robot", str(EXAMPLES / "planar3.urdf"), "--iterations", "3", "--duration-s", "2",
                     "--json"])
    return code, d


def test_planar3_runs_with_three_joints_everywhere(planar3_run):
    from ctilc_runtime.cli.run import _text

    code, d = planar3_run
    for conf in d["configurations"].values():
        assert all(len(row) == 3 for row in conf["rms_deg"]) and all(len(row) == 3 for row in conf["max_deg"])
    verdicts = []
    for name in ("CT+DOB+Ctrl-ILC", "CT+DOB+Cmd-ILC"):
        v = d["configurations"][name]["validation"]
        assert len(v["verdict"]) == 3 and set(v["verdict"]) <= {"validated", "refuted", "inconclusive"}
        verdicts += v["verdict"]
    assert code == (0 if d["passed"] else 1)
    assert verdicts.count("validated") >= 5, verdicts                     # the default model holds on this arm
    assert d["table1"]["paper"] is None                                    # the paper's columns only for the RA605
    text = _text(d, 0.0)
    assert " J3 " in text.splitlines()[1] + " " and "J4" not in text and "paper" not in text


def test_planar3_defaults_follow_the_arm_not_the_ra605():
    """Payload from the file's last link, capped where it doubles the last joint's inertia (a closed form of the
    rod and the sphere, solved here); disturbance as 1.7 rad/s^2 of M_ii(q0) from Pinocchio itself."""
    from scipy.optimize import brentq

    from ctilc_runtime.cli.design import design_data
    from ctilc_runtime.experiment.arm_config import load_arm_config

    path = EXAMPLES / "planar3.urdf"
    cfg = load_arm_config(robot=str(path))
    data = design_data(cfg)
    d = data["defaults"]
    # link3: a 0.5 kg rod of 0.2 m (iyy from the file, about its end), the tool 0.2 m out along it; half of 0.5 kg adds
    # 191 %: the mass where the sphere (one radius further out, 0.4 m r^2 of its own) adds exactly 100 %
    link3 = next(lk for lk in ET.parse(path).getroot().findall("link") if lk.get("name") == "link3")
    m_33 = float(link3.find("inertial/inertia").get("iyy")) + 0.5 * 0.1 ** 2       # about the joint: + m (L/2)^2
    rho = 2.0 / (4.0 / 3.0 * math.pi * 0.05 ** 3)
    radius = lambda m: (3.0 * m / (4.0 * math.pi * rho)) ** (1.0 / 3.0)  # noqa: E731
    added = lambda m: m * (0.2 + radius(m)) ** 2 + 0.4 * m * radius(m) ** 2 - m_33  # noqa: E731
    capped = brentq(added, 1e-9, 0.25, xtol=1e-15)
    assert d["mismatch.payload_mass_kg"]["value"] == pytest.approx(capped, rel=1e-7)     # rounded to 1e-9 kg
    assert "lowered from 0.25 kg" in d["mismatch.payload_mass_kg"]["reason"]
    assert data["joints"][2]["inertia"]["payload_share"] == pytest.approx(0.5, rel=1e-6)
    com = [d[f"mismatch.payload_com_{c}_m"]["value"] for c in "xyz"]
    assert com[0] > 0 and com[1] == com[2] == 0.0                          # along the link, out of the tool
    model = pin.buildModelFromUrdf(str(path))
    q0 = np.radians(cfg.get("trajectory.q0_deg"))
    m_ii = np.diag(pin.crba(model, model.createData(), q0))
    assert cfg.get("disturbance.repetitive_amplitude_nm") == pytest.approx(tuple(1.7 * m_ii), rel=1e-5)
    assert cfg.get("disturbance.nonrepetitive_rms_nm") == pytest.approx(tuple(0.34 * m_ii), rel=1e-5)
    assert "no armature" in d["robot.armature_kgm2"]["reason"] and "robot.armature_kgm2" in d["robot.armature_kgm2"][
        "reason"]


def _two_link(path: Path, *, velocity: float) -> Path:
    link = ('<link name="{0}"><inertial><origin xyz="0.15 0 0"/><mass value="1"/><inertia ixx="1e-4" iyy="0.0075" '
            'izz="0.0075" ixy="0" ixz="0" iyz="0"/></inertial></link>')
    joint = ('<joint name="{0}" type="revolute"><parent link="{1}"/><child link="{2}"/><origin xyz="{3} 0 0"/>'
             f'<axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="50" velocity="{velocity}"/></joint>')
    path.write_text('<robot name="slow"><link name="base"/>' + link.format("l1") + link.format("l2")
                    + joint.format("j1", "base", "l1", 0) + joint.format("j2", "l1", "l2", 0.3) + "</robot>")
    return path


def test_default_trajectory_keeps_half_the_velocity_limit(tmp_path):
    """kinova needed amplitude_scale 0.45 by hand: the derived peaks keep |q'| <= 0.5 v_max, reached exactly."""
    from ctilc_runtime.experiment.arm_config import load_arm_config
    from ctilc_runtime.experiment.jobs import Arm
    from ctilc_runtime.experiment.runtime_config import run_settings

    cfg = load_arm_config(robot=str(_two_link(tmp_path / "slow.urdf", velocity=0.2)), design=False)
    traj = Arm(run_settings(cfg)).trajectory
    peak_velocity = np.max(np.abs(traj.qd_rad_s), axis=0)
    assert np.all(peak_velocity <= 0.5 * 0.2 * (1 + 1e-9))
    assert np.all(peak_velocity >= 0.5 * 0.2 * (1 - 1e-9))                  # both joints lowered to the bound
    assert all(p < 8.0 for p in cfg.get("trajectory.peak_deg"))


# --------------------------------------------------------------------- a tree with a gripper
_TREE_LINK = ('<link name="{0}"><inertial><origin xyz="{1} 0 0"/><mass value="{2}"/><inertia ixx="{3}" iyy="{3}" '
              'izz="{3}" ixy="0" ixz="0" iyz="0"/></inertial></link>')


def _tree_urdf(path: Path) -> Path:
    """Three revolute joints to a hand with two prismatic fingers (one a <mimic> of the other), and a camera
    on its own revolute joint on link 1 (a second branch)."""
    links = [("l1", 0.0, 2.0, 0.01), ("l2", 0.15, 1.5, 0.008), ("l3", 0.12, 1.0, 0.004), ("hand", 0.02, 0.5, 0.001),
             ("left_finger", 0.01, 0.05, 1e-5), ("right_finger", 0.01, 0.05, 1e-5), ("camera", 0.03, 0.2, 2e-4)]
    joints = [("j1", "revolute", "base", "l1", "0 0 0.1", "0 0 1", ""),
              ("j2", "revolute", "l1", "l2", "0 0 0.1", "0 1 0", ""),
              ("j3", "revolute", "l2", "l3", "0.3 0 0", "0 1 0", ""),
              ("hand_joint", "fixed", "l3", "hand", "0.25 0 0", "", ""),
              ("finger_joint", "prismatic", "hand", "left_finger", "0.05 0.02 0", "0 1 0", ""),
              ("finger_joint_mimic", "prismatic", "hand", "right_finger", "0.05 -0.02 0", "0 -1 0",
               '<mimic joint="finger_joint"/>'),
              ("camera_pan", "revolute", "l1", "camera", "0 0.1 0.05", "0 0 1", "")]
    text = '<robot name="tree"><link name="base"/>' + "".join(_TREE_LINK.format(*lk) for lk in links)
    for name, kind, parent, child, xyz, axis, extra in joints:
        limit = '<limit lower="-1" upper="1" effort="30" velocity="3"/>' if kind != "fixed" else ""
        axis_el = f'<axis xyz="{axis}"/>' if axis else ""
        text += (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
                 f'<origin xyz="{xyz}"/>{axis_el}{limit}{extra}</joint>')
    path.write_text(text + "</robot>")
    return path


@pytest.fixture(scope="module")
def tree(tmp_path_factory):
    return _tree_urdf(tmp_path_factory.mktemp("tree") / "tree.urdf")


def test_a_tree_names_its_branches_and_the_key_that_picks_one(tree):
    from ctilc_runtime.experiment.arm_config import load_arm_config

    with pytest.raises(ConfigError, match=r"expected a serial chain, got a tree .*'camera'.*set robot\.tip_link"):
        load_arm_config(robot=str(tree))


def test_one_chain_of_a_tree_with_a_gripper_keeps_every_mass(tree):
    """tip_link = hand: the fingers (auto: name, distal prismatic, mimic) and the camera (off the chain) are
    locked; the chain's mass matrix equals a Pinocchio model of the same text with those joints made fixed."""
    from ctilc_runtime.sim.robot.model import ChainOptions, load_robot

    robot = load_robot(model=str(tree), chain=ChainOptions("auto", tip_link="hand"))
    assert robot.joint_names == ("j1", "j2", "j3") and robot.tool_name == "hand"
    assert set(robot.chain.locked) == {"finger_joint", "finger_joint_mimic", "camera_pan"}
    assert "not on the chain" in robot.chain.reasons["camera_pan"]
    assert "mimic" in robot.chain.reasons["finger_joint_mimic"] or "finger" in robot.chain.reasons["finger_joint_mimic"]
    root = ET.parse(tree).getroot()
    for j in root.findall("joint"):
        if j.get("name") in robot.chain.locked:
            j.set("type", "fixed")
            for tag in ("limit", "mimic", "axis"):
                for e in j.findall(tag):
                    j.remove(e)
    reference = pin.buildModelFromXML(ET.tostring(root, encoding="unicode"))
    total = sum(float(lk.find("inertial/mass").get("value")) for lk in root.findall("link")
                if lk.find("inertial/mass") is not None)
    assert robot.moving_mass_kg == pytest.approx(total, rel=1e-9)          # fingers and camera kept, rigid
    rng = np.random.default_rng(25)
    m, data = robot.mj_model, mujoco.MjData(robot.mj_model)
    for q in rng.uniform(-1.0, 1.0, (3, 3)):
        m_ref = pin.crba(reference, reference.createData(), q)
        m_ref = np.triu(m_ref) + np.triu(m_ref, 1).T
        m_pin = pin.crba(robot.pin_model, robot.pin_model.createData(), q)
        m_pin = np.triu(m_pin) + np.triu(m_pin, 1).T
        data.qpos[:] = q
        mujoco.mj_forward(m, data)
        m_mj = np.zeros((3, 3))
        mujoco.mj_fullM(m, data, m_mj)
        # 1e-9 relative: the same inertials summed in double precision by two algorithms (~1e-15 seen)
        assert np.max(np.abs(m_pin - m_ref)) <= 1e-9 * np.max(np.abs(m_ref))
        assert np.max(np.abs(m_mj - m_ref)) <= 1e-9 * np.max(np.abs(m_ref))


def test_tree_designs_from_the_cli_with_its_chain_named(tree):
    code, d = _json(["design", "--robot", str(tree), "--set", 'robot.tip_link="hand"', "--json"])
    assert code == 0 and d["n_joints"] == 3 and d["joint_names"] == ["j1", "j2", "j3"]
    assert sorted(d["robot_import"]["locked_joints"]) == ["camera_pan", "finger_joint", "finger_joint_mimic"]
    assert d["robot_import"]["tip_link"] == "hand"


def test_a_mimic_of_a_free_joint_is_refused_naming_the_key(tmp_path):
    f = tmp_path / "mimic.urdf"
    f.write_text(_two_link(tmp_path / "m.urdf", velocity=3).read_text().replace(
        '<joint name="j2" type="revolute">', '<joint name="j2" type="revolute"><mimic joint="j1"/>'))
    from ctilc_runtime.experiment.arm_config import load_arm_config

    with pytest.raises(ConfigError, match=r"<mimic joint='j1'> in <joint name='j2'>.*robot\.lock_joints"):
        load_arm_config(robot=str(f))


# --------------------------------------------------------------------- W_ii <= 0
@pytest.fixture(scope="module")
def twodofs_heavy():
    """asr TwoDofs with the RA605's 2 kg payload: W_22 = (M^-1 M0)_22 <= 0 along the whole trajectory."""
    from ctilc_runtime.experiment.arm_config import load_arm_config
    from ctilc_runtime.sim.robot.sources import example_robot_data_dir

    path = example_robot_data_dir() / "asr_twodof_description" / "urdf" / "TwoDofs.urdf"
    return load_arm_config(robot=str(path), overrides=RA605_PAYLOAD, design=False)


def test_w_ii_not_positive_takes_the_coupled_modes_ratios(twodofs_heavy):
    from ctilc_runtime.experiment.arm_plants import arm_plant_set
    from ctilc_runtime.experiment.jobs import Arm
    from ctilc_runtime.experiment.runtime_config import run_settings

    ps = arm_plant_set(twodofs_heavy)
    assert ps.joint_sources[0] == "" and ps.joint_sources[1].startswith("coupled: W_ii")
    arm = Arm(run_settings(twodofs_heavy))
    idx = np.arange(0, arm.trajectory.time_s.size, 10)                 # the plant set's 10 ms stride
    data = mujoco.MjData(arm.robot.mj_model)
    modes, diag = [], []
    for q in arm.trajectory.q_rad[idx]:
        data.qpos[:] = q
        mujoco.mj_forward(arm.robot.mj_model, data)
        m_true = np.zeros((2, 2))
        mujoco.mj_fullM(arm.robot.mj_model, data, m_true)
        m0 = pin.crba(arm.pin_nominal, arm.pin_nominal.createData(), q)
        w = np.linalg.solve(m_true, np.triu(m0) + np.triu(m0, 1).T)
        modes += list(1.0 / np.real(np.linalg.eigvals(w)))
        diag.append(w[1, 1])
    assert max(diag) <= 0.0                                                # the case of the issue
    assert ps.alpha_min[1] == pytest.approx(min(modes), rel=1e-9) and ps.alpha_max[1] == pytest.approx(max(modes),
                                                                                                    rel=1e-9)


def test_w_ii_not_positive_designs_instead_of_crashing(twodofs_heavy):
    from ctilc_runtime.experiment.arm_design import arm_design

    design = arm_design(twodofs_heavy)
    lo, hi = design.alpha_ranges[1]
    assert design.joints[1].alpha_center == pytest.approx(math.sqrt(lo * hi), rel=1e-12)
    assert design.to_dict()["joints"][1]["inertia_ratio_source"].startswith("coupled")


def test_no_design_names_the_joint_its_inertia_and_the_keys(twodofs_heavy):
    """A 20 kg payload on TwoDofs spreads joint 2's ratios over ~40x: no wn keeps the phase margin."""
    from ctilc_runtime.experiment.arm_config import load_arm_config
    from ctilc_runtime.experiment.arm_design import arm_design

    heavy = load_arm_config(robot=twodofs_heavy.get("robot.model"),
                            overrides=RA605_PAYLOAD + ["mismatch.payload_mass_kg=20"], design=False)
    with pytest.raises(ConfigError, match=r"no design for joint 2 \(J2\) .*nominal M0_ii = .* true M_ii = .*payload "
                                          r".*robot\.armature_kgm2.*trajectory\.amplitude_scale"):
        arm_design(heavy)


# --------------------------------------------------------------------- other arms through the CLI
def test_analyze_panda_has_seven_joints():
    code, d = _json(["analyze", "--robot", "panda", "--json"])
    assert code in (0, 1) and len(d["joints"]) == 7
    assert all(len(j["plant"]["inertia_ratio_range"]) == 2 for j in d["joints"])


def _csv(path, t, q):
    rows = "".join(",".join(repr(float(x)) for x in (ti, *qi)) + "\n" for ti, qi in zip(t, q))
    path.write_text("t_s," + ",".join(f"q_{i}" for i in range(1, q.shape[1] + 1)) + "\n" + rows)


def test_file_trajectory_is_followed_exactly_where_no_ramp_applies(tmp_path):
    """q_d equals the file's samples at the sample times to 1e-9 rad outside the 0.5 s ramps."""
    from ctilc_runtime.experiment.arm_config import load_arm_config
    from ctilc_runtime.experiment.runtime_config import run_settings
    from ctilc_runtime.experiment.jobs import Arm

    t = np.arange(0, 2001) * 1e-3
    q0 = np.radians([0.0, -20.0, 20.0, 0.0, -60.0, 0.0])
    q = q0 + np.radians(5.0) * np.column_stack([np.sin(2 * np.pi * 0.7 * t + i) for i in range(6)])
    f = tmp_path / "traj.csv"
    _csv(f, t, q)
    arm = Arm(run_settings(load_arm_config(None, ["trajectory.kind=file", f'trajectory.path="{f}"'])))
    traj = arm.trajectory
    inside = (traj.time_s > 0.5) & (traj.time_s < 1.5)
    assert traj.q_rad.shape == (2001, 6)
    assert np.max(np.abs(traj.q_rad[inside] - q[inside])) < 1e-9
    assert np.all(traj.qd_rad_s[[0, -1]] == 0.0) and np.all(np.abs(traj.qdd_rad_s2[[0, -1]]) < 1e-12)


def test_design_and_analyze_take_the_trajectory_they_depend_on(tmp_path):
    """--trajectory on design and analyze (refused before issue 25): the file's motion sets the plant set."""
    t = np.arange(0, 2001) * 1e-3
    q = np.radians([10.0, -30.0, 30.0]) + np.radians(3.0) * np.column_stack(
        [np.sin(2 * np.pi * 0.5 * t + i) for i in range(3)])
    f = tmp_path / "traj.csv"
    _csv(f, t, q)
    arm = str(EXAMPLES / "three_link.xml")
    code, d = _json(["design", "--robot", arm, "--trajectory", str(f), "--json"])
    assert code == 0 and d["n_joints"] == 3
    assert "trajectory.peak_deg" not in d["defaults"]                    # the file, not the multi-sine, moves
    code_a, a = _json(["analyze", "--robot", arm, "--trajectory", str(f), "--json"])
    assert code_a in (0, 1)
    assert [j["plant"]["inertia_ratio_range"] for j in a["joints"]] == [j["inertia_ratio_range"] for j in d["joints"]]


@pytest.mark.slow
@pytest.mark.parametrize("robot,n", [("ur5", 6), ("panda", 7)])
def test_run_other_arms_both_ilc_types(robot, n):
    code, d = _json(["run", "--robot", robot, "--iterations", "3", "--duration-s", "2", "--json"])
    for name, conf in d["configurations"].items():
        assert len(conf["rms_deg"][0]) == n and len(conf["max_deg"][0]) == n
    for name in ("CT+DOB+Ctrl-ILC", "CT+DOB+Cmd-ILC"):
        v = d["configurations"][name]["validation"]
        assert len(v["verdict"]) == n and set(v["verdict"]) <= {"validated", "refuted", "inconclusive"}
    assert code == (0 if d["passed"] else 1)
    assert d["table1"]["paper"] is None                     # the paper's columns only for the RA605


# --------------------------------------------------------------------- armature, torque budget, the report
def _geared(path: Path, *, effort: float) -> Path:
    """Two links whose second joint has a geared drive's friction (2 N m s/rad, 1 N m) and no armature."""
    text = _two_link(path, velocity=3).read_text().replace('effort="50"', f'effort="{effort}"')
    path.write_text(text.replace('<joint name="j2" type="revolute">',
                                 '<joint name="j2" type="revolute"><dynamics damping="2" friction="1"/>'))
    return path


def test_friction_without_armature_gets_the_ra605s_friction_per_inertia(tmp_path):
    """xArm7's last joint diverged with 1 N m of Coulomb friction on 1.5e-4 kg m^2: the armature that brings
    b / M and Fc / M to the RA605's medians (4.35 1/s, 5.06 rad/s^2), M_22 from Pinocchio itself."""
    from ctilc_runtime.experiment.arm_config import load_arm_config

    path = _geared(tmp_path / "g.urdf", effort=50)
    cfg = load_arm_config(robot=str(path), design=False)
    model = pin.buildModelFromUrdf(str(path))
    m_22 = pin.crba(model, model.createData(), np.radians(cfg.get("trajectory.q0_deg")))[1, 1]
    expected = max(2.0 / 4.35, 1.0 / 5.06) - m_22
    assert cfg.get("robot.armature_kgm2")[0] == 0.0                          # no friction on j1: the file's 0
    assert cfg.get("robot.armature_kgm2")[1] == pytest.approx(expected, rel=1e-5)   # stated to 6 digits


def test_default_motion_keeps_a_quarter_of_the_torque_left_above_the_static_load(tmp_path):
    """The runtime's own trajectory against torques computed here with Pinocchio (file, derived armature)."""
    from ctilc_runtime.experiment.arm_config import load_arm_config
    from ctilc_runtime.experiment.jobs import Arm
    from ctilc_runtime.experiment.runtime_config import run_settings

    path = _geared(tmp_path / "g.urdf", effort=2.5)
    cfg = load_arm_config(robot=str(path), overrides=["mismatch.payload_mass_kg=0"], design=False)
    traj = Arm(run_settings(cfg)).trajectory
    model = pin.buildModelFromUrdf(str(path))
    model.armature = np.asarray(cfg.get("robot.armature_kgm2"))
    data = model.createData()
    fc, b = np.array([0.0, 1.0]), np.array([0.0, 2.0])
    static = np.abs(pin.computeGeneralizedGravity(model, data, traj.q_rad[0])) + fc
    allowed = static + 0.25 * (2.5 - static)
    tau = np.array([pin.rnea(model, data, q, qd, qdd) + fc * np.sign(qd) + b * qd
                    for q, qd, qdd in zip(traj.q_rad, traj.qd_rad_s, traj.qdd_rad_s2)])
    peak = np.max(np.abs(tau), axis=0)
    assert np.all(peak <= allowed * (1 + 1e-9)), (peak, allowed)
    assert np.any(peak >= 0.8 * allowed), (peak, allowed)                # lowered to the budget, not to rest
    assert cfg.get("trajectory.peak_deg")[1] < 10.0


def test_the_report_states_the_arms_defaults_and_import():
    from ctilc_runtime.experiment.arm_config import load_arm_config
    from ctilc_runtime.report.analysis_section import arm_defaults_section

    md, data = arm_defaults_section(load_arm_config(robot=str(EXAMPLES / "planar3.urdf"), design=False))
    assert md.startswith("### The arm and its derived defaults") and "3 joints (joint1, joint2, joint3)" in md
    for key in ("mismatch.payload_mass_kg", "disturbance.repetitive_amplitude_nm", "trajectory.peak_deg"):
        assert f"| `{key}` |" in md and data["defaults"][key]["reason"]
    assert data["robot_import"]["tool_frame"] == "tool0"


_TWO_REVOLUTE = """<robot name="r">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0 0 0.1"/><mass value="1.0"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.005" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0 0 0.05"/><mass value="0.3"/>
    <inertia ixx="0.001" iyy="0.001" izz="0.0005" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="3"/></joint>
  <joint name="{name}" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.2"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="5" velocity="3"/></joint>
</robot>
"""


@pytest.mark.parametrize("part", ["finger", "gripper", "jaw", "claw", "thumb", "hand"])
def test_auto_locks_a_revolute_joint_named_like_an_end_effector(part, tmp_path):
    """auto: a revolute joint whose name contains finger/gripper/jaw/claw/thumb/hand below an arm joint is
    locked (docs/tutorials/my-urdf.md); with another name it stays in the chain."""
    from ctilc_runtime.sim.robot.model import ChainOptions, load_robot

    for name, locked in ((f"left_{part}_joint", True), ("elbow", False)):
        f = tmp_path / f"{name}.urdf"
        f.write_text(_TWO_REVOLUTE.format(name=name))
        robot = load_robot(model=str(f), chain=ChainOptions("auto"))
        assert robot.joint_names == (("shoulder",) if locked else ("shoulder", "elbow")), name
        assert (name in robot.chain.locked) is locked
