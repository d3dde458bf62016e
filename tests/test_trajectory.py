"""The multi-sine test trajectory with smooth ends.

References: closed-form values of the quintic smoothstep, central finite
differences (with a truncation bound derived from the amplitudes below),
the joint and velocity limits of ra605_facts.md, and the Jacobian computed
by Pinocchio.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from ctilc_runtime.sim.robot import load_robot
from ctilc_runtime.sim.trajectory import (TrajectoryConfig, amplitude_bound_rad, check_within_limits,
                                      evaluate, multisine_trajectory, smoothstep_window)
from ilc_analysis.exceptions import InvalidParameter, InvalidType

CFG = TrajectoryConfig()
FACT_MAX_VEL_DEG_S = np.array([360, 288, 420, 444, 450, 720])
EPS = np.finfo(float).eps


@pytest.fixture(scope="module")
def traj():
    return multisine_trajectory()


def _derivative_bounds(cfg):
    """Upper bounds of |d^n s / dt^n| (n = 0..4) of the multi-sine and of the
    window derivatives (quintic smoothstep: max |p'| = 15/8, |p''| = 10/sqrt(3),
    |p'''| = 60, |p''''| = 360)."""
    amp = np.radians(np.abs(np.asarray(cfg.amplitudes_deg)))
    omega = 2 * np.pi * np.asarray(cfg.frequencies_hz)
    s = [amp @ omega ** n for n in range(5)]
    r = cfg.ramp_s
    w = [1.0, 15 / 8 / r, 10 / np.sqrt(3) / r ** 2, 60 / r ** 3, 360 / r ** 4]
    return s, w


def _bound_q3(cfg):  # |q'''| <= sum C(3,k) |w^(k)| |s^(3-k)|
    s, w = _derivative_bounds(cfg)
    return w[3] * s[0] + 3 * w[2] * s[1] + 3 * w[1] * s[2] + w[0] * s[3]


def _bound_q4(cfg):
    s, w = _derivative_bounds(cfg)
    return w[4] * s[0] + 4 * w[3] * s[1] + 6 * w[2] * s[2] + 4 * w[1] * s[3] + w[0] * s[4]


def test_sampling_grid_and_shapes(traj):
    assert traj.q_rad.shape == traj.qd_rad_s.shape == traj.qdd_rad_s2.shape == (4001, 6)
    np.testing.assert_allclose(np.diff(traj.time_s), 1e-3, rtol=1e-9)  # linspace rounding
    assert traj.time_s[0] == 0.0 and traj.time_s[-1] == CFG.duration_s
    assert not traj.q_rad.flags.writeable


def test_window_closed_form_values():
    r, T = CFG.ramp_s, CFG.duration_s
    t = np.array([0.0, r / 2, r, T / 2, T - r, T - r / 2, T])
    w, wd, wdd = smoothstep_window(t, duration_s=T, ramp_s=r)
    # p(1/2) = 1/2, p'(1/2) = 15/8, p''(1/2) = 0: exact binary fractions.
    np.testing.assert_allclose(w, [0, 0.5, 1, 1, 1, 0.5, 0], atol=1e-15)
    np.testing.assert_allclose(wd, [0, 15 / 8 / r, 0, 0, 0, -15 / 8 / r, 0], atol=1e-12)
    np.testing.assert_allclose(wdd, 0.0, atol=1e-12)


def test_ends_at_rest_at_the_nominal_pose(traj):
    q0 = np.radians(CFG.q0_deg)
    for k in (0, -1):
        np.testing.assert_allclose(traj.q_rad[k], q0, atol=1e-15)
        np.testing.assert_array_equal(traj.qd_rad_s[k], 0.0)   # w = w' = 0 exactly
        np.testing.assert_array_equal(traj.qdd_rad_s2[k], 0.0)  # w'' = 0 exactly


def test_ends_at_rest_numerically():
    """One-sided differences near the ends vanish like h^2 (q - q0 ~ t^3)."""
    h = 1e-4
    q, _, _ = evaluate(CFG, np.array([0.0, h, 2 * h, CFG.duration_s - 2 * h,
                                      CFG.duration_s - h, CFG.duration_s]))
    s, _ = _derivative_bounds(CFG)
    # |q(t) - q0| <= p(t/r) |s| <= 10 (t/r)^3 s0, so |(q(h) - q0)/h| <= 10 h^2 s0 / r^3.
    bound_v = 10 * h ** 2 * s[0].max() / CFG.ramp_s ** 3 + 4 * EPS / h
    assert np.all(np.abs(q[1] - q[0]) / h <= bound_v)
    assert np.all(np.abs(q[-2] - q[-1]) / h <= bound_v)
    # Second difference / h^2 <= 10 * 8 h s0 / r^3 (q(2h) term dominates).
    bound_a = 80 * h * s[0].max() / CFG.ramp_s ** 3 + 16 * EPS / h ** 2
    assert np.all(np.abs(q[2] - 2 * q[1] + q[0]) / h ** 2 <= bound_a)
    assert np.all(np.abs(q[-3] - 2 * q[-2] + q[-1]) / h ** 2 <= bound_a)


def test_analytic_derivatives_match_central_differences():
    """Central differences with h = 1e-5 s.

    Tolerance = truncation h^2/6 * max|q'''| (resp. q'''') from the amplitude
    bounds, plus round-off ~ 4 eps |q| / h.  Points within 2h of the window
    junctions t = ramp, T - ramp are excluded: the window is C2 only, so
    q''' jumps there and the difference of q' has an O(h) error.
    """
    h = 1e-5
    rng = np.random.default_rng(5)
    t = rng.uniform(2 * h, CFG.duration_s - 2 * h, size=400)
    for junction in (CFG.ramp_s, CFG.duration_s - CFG.ramp_s):
        t = t[np.abs(t - junction) > 2 * h]
    q_p, qd_p, _ = evaluate(CFG, t + h)
    q_m, qd_m, _ = evaluate(CFG, t - h)
    _, qd, qdd = evaluate(CFG, t)
    tol_v = h ** 2 / 6 * _bound_q3(CFG) + 4 * EPS * np.abs(q_p).max() / h
    tol_a = h ** 2 / 6 * _bound_q4(CFG) + 4 * EPS * np.abs(qd_p).max() / h
    assert np.all(np.abs((q_p - q_m) / (2 * h) - qd) <= tol_v)
    assert np.all(np.abs((qd_p - qd_m) / (2 * h) - qdd) <= tol_a)
    assert tol_v.max() < 1e-7 and tol_a.max() < 1e-5  # the test is not vacuous


def test_stays_inside_joint_limits_and_amplitude_bound(traj):
    robot = load_robot()
    limits = robot.mj_model.jnt_range  # from the file (independent of the trajectory code)
    margin = np.radians(10.0)
    assert np.all(traj.q_rad >= limits[:, 0] + margin)
    assert np.all(traj.q_rad <= limits[:, 1] - margin)
    excursion = np.abs(traj.q_rad - np.radians(CFG.q0_deg)).max(axis=0)
    assert np.all(excursion <= amplitude_bound_rad(CFG) + 1e-15)
    assert np.all(np.degrees(excursion) >= 3.0) and np.all(np.degrees(excursion) <= 10.0)
    check_within_limits(CFG, limits, margin_rad=margin)


def test_small_fast_motion_within_velocity_limits(traj):
    assert max(CFG.frequencies_hz) <= 3.0 and len(CFG.frequencies_hz) == 4
    peak_vel_deg_s = np.degrees(np.abs(traj.qd_rad_s).max(axis=0))
    assert np.all(peak_vel_deg_s <= 0.5 * FACT_MAX_VEL_DEG_S)
    # "fast": every joint accelerates by several rad/s^2
    assert np.all(np.abs(traj.qdd_rad_s2).max(axis=0) > 5.0)


def test_stays_away_from_singularities(traj):
    """Condition number of the 6x6 tool Jacobian < 30 along the motion (13 at q0)."""
    robot = load_robot()
    model, data = robot.pin_model, robot.pin_model.createData()
    worst = 0.0
    for q in traj.q_rad[::20]:
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        jac = pin.getFrameJacobian(model, data, robot.tool_frame_id, pin.LOCAL_WORLD_ALIGNED)
        worst = max(worst, np.linalg.cond(jac))
    assert worst < 30.0


def test_configurable_duration():
    cfg = TrajectoryConfig(duration_s=2.0, ramp_s=0.25)
    tr = multisine_trajectory(cfg)
    assert tr.q_rad.shape == (2001, 6)
    np.testing.assert_array_equal(tr.qd_rad_s[-1], 0.0)


@pytest.mark.parametrize("kwargs, match", [
    (dict(duration_s=4.0005), "^duration_s: expected an integer multiple of dt_s"),
    (dict(ramp_s=3.0), r"^duration_s: expected >= 2 ramp_s = 6 s .* got 4"),
    (dict(dt_s=0.0), "^dt_s: expected a finite number > 0"),
    (dict(q0_deg=(0.0,) * 5), "^q0_deg: expected 6 values"),
    (dict(amplitudes_deg=((1.0, 1.0, 1.0),) * 6), r"^amplitudes_deg: expected shape \(6, 4\)"),
    (dict(frequencies_hz=(0.5, 1.0, -2.0, 3.0)), "^frequencies_hz: expected values > 0"),
])
def test_config_rejects_bad_values(kwargs, match):
    with pytest.raises(InvalidParameter, match=match):
        TrajectoryConfig(**kwargs)


def test_limit_check_raises_naming_the_joint():
    robot = load_robot()
    cfg = TrajectoryConfig(q0_deg=(0.0, -20.0, 20.0, 0.0, -110.0, 0.0))
    with pytest.raises(InvalidParameter, match="^config: joint 5 spans"):
        multisine_trajectory(cfg, position_limits_rad=robot.position_limits_rad)
    with pytest.raises(InvalidType, match="^config: expected TrajectoryConfig"):
        multisine_trajectory({"duration_s": 1.0})


@pytest.mark.parametrize("ramp_s", [1e-300, 1e-9, 1e-3, 9e-3])
def test_an_unsampled_ramp_is_refused(ramp_s):
    """Review finding: ramp_s = 1e-300 reached MuJoCo (BADCTRL) as a finding; a ramp shorter than 10
    sampling periods (10 ms at 1 ms) is now bad input."""
    with pytest.raises(InvalidParameter, match=r"^ramp_s: expected >= 10 sampling periods = 0.01 s"):
        TrajectoryConfig(ramp_s=ramp_s)
