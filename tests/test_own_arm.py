"""Your own arm (issue 12): other robots through config and CLI, designed gains, trajectories from files.

References: the design's claims are re-checked by the analysis
(:func:`ilc_analysis.analysis.analyze`, :func:`ilc_analysis.dob.robust.loop_margins`),
which do not use :mod:`ilc_analysis.design.gains`; the file trajectory against
the file's own samples.
"""

from __future__ import annotations

import io
import json
import math

import numpy as np
import pytest

from ctilc_runtime.cli import main


@pytest.fixture(scope="module")
def ur5_config():
    from ctilc_runtime.experiment.arm_config import load_arm_config

    return load_arm_config(robot="ur5")


def test_per_joint_keys_have_the_arms_length(ur5_config):
    from ctilc_runtime.experiment.arm_config import load_arm_config

    assert ur5_config.n_joints == 6 and len(ur5_config.get("pd.kp")) == 6
    assert ur5_config.get("robot.model") == "ur5" and ur5_config.get("sensors.encoder_bits") == 24
    explicit = load_arm_config(robot="ur5", overrides=["pd.kp=900", "pd.kd=60", "dob.cutoff_hz=8",
                                                       "ilc.robust_cutoff_hz=5"])
    assert explicit.get("pd.kp") == (900.0,) * 6 and explicit.get("ilc.robust_cutoff_hz") == (5.0,) * 6


def test_designed_gains_satisfy_the_rule_they_claim(ur5_config):
    """Checked by the analysis, independently of the design code."""
    from ilc_analysis.analysis import analyze
    from ilc_analysis.dob.observer import design_q
    from ilc_analysis.dob.robust import loop_margins
    from ilc_analysis.systems.pd_loops import PdGains
    from ilc_analysis.dob.sampled_loop import discretize_dob, loop_factor

    from ctilc_runtime.experiment.arm_plants import arm_plant_set

    cfg = ur5_config
    ps = arm_plant_set(cfg)
    result = analyze(cfg, plant_set=ps)
    dt = cfg.get("sampling.T_s")
    for j, ja in enumerate(result.joints):
        kp, kd = cfg.joint("pd.kp", j), cfg.joint("pd.kd", j)
        assert kd == pytest.approx(2.0 * math.sqrt(kp), rel=1e-12)            # critically damped
        assert math.sqrt(kp) * dt <= 0.1 * (1 + 1e-12)                        # wn T <= 0.1
        for kind in ("control", "command"):                                  # ILC condition with margin 0.1
            assert ja.ilc[kind].sampled.hinf <= 0.9 + 1e-9, (j, kind, ja.ilc[kind].sampled.hinf)
        lo, hi = 0.8 * ps.alpha_min[j], 1.25 * ps.alpha_max[j]
        fac = loop_factor(PdGains(kp, kd), discretize_dob(design_q(2, cfg.joint("dob.cutoff_hz", j)), dt_s=dt,
                                                          method="tustin"), dt_s=dt)
        m = loop_margins(fac, alpha_min=lo, alpha_max=hi)
        assert m.robust.holds                                                # stable over the widened range
        pd_only = loop_margins(loop_factor(PdGains(kp, kd), None, dt_s=dt), alpha_min=lo, alpha_max=hi)
        assert pd_only.worst_phase_margin_deg >= 45.0 - 1e-9
    assert all(j.holds for j in result.joints)


def test_design_command_json():
    out = io.StringIO()
    assert main(["design", "--robot", "ur5", "--json"], out=out) == 0
    d = json.loads(out.getvalue())
    assert d["robot"] == "ur5" and d["n_joints"] == 6 and len(d["joints"]) == 6 and d["rule"]
    assert d["joint_names"][0] == "shoulder_pan_joint"
    assert {"kp", "kd", "dob_cutoff_hz", "ilc_robust_cutoff_hz", "inertia_ratio_range"} <= set(d["joints"][0])


def test_analyze_panda_has_seven_joints():
    out = io.StringIO()
    code = main(["analyze", "--robot", "panda", "--json"], out=out)
    d = json.loads(out.getvalue())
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


@pytest.mark.slow
@pytest.mark.parametrize("robot,n", [("ur5", 6), ("panda", 7)])
def test_run_other_arms_both_ilc_types(robot, n):
    out = io.StringIO()
    code = main(["run", "--robot", robot, "--iterations", "3", "--duration-s", "2", "--json"], out=out)
    d = json.loads(out.getvalue())
    for name, conf in d["configurations"].items():
        assert len(conf["rms_deg"][0]) == n and len(conf["max_deg"][0]) == n
    for name in ("CT+DOB+Ctrl-ILC", "CT+DOB+Cmd-ILC"):
        v = d["configurations"][name]["validation"]
        assert len(v["verdict"]) == n and set(v["verdict"]) <= {"validated", "refuted", "inconclusive"}
    assert code == (0 if d["passed"] else 1)
    assert d["table1"]["paper"] is None                     # the paper's columns only for the RA605
