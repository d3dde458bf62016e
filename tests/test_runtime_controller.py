"""The controller of ctilc_runtime: its linear law, the closed loop on MuJoCo, failures.

References are independent of the code under test: the analysis's own
blocks (``pd_discrete``, ``DiscreteDob.step``, ``VelocityEstimator``,
``sampled_loop``), a hand-written ZOH double integrator, and the exact
sampled recursion of a perfect computed-torque loop
(:func:`ctilc_runtime.experiment.validation.sampling_floor`, derived in its docstring).
"""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

from ctilc_runtime.sim.controller import W_SLICES, ControllerSettings, linear_law
from ctilc_runtime.experiment.jobs import Arm
from ctilc_runtime.sim.robot import load_robot, nominal_friction, nominal_pin_model, Mismatch
from ctilc_runtime.sim.robot.disturbance import DisturbanceConfig
from ctilc_runtime.experiment.runtime_config import load_runtime_config, run_settings
from ctilc_runtime.sim.sensors import VelocityEstimator
from ctilc_runtime.sim.trial import ClosedLoop
from ctilc_runtime.experiment.validation import rms, sampling_floor
from ilc_analysis import paper
from ilc_analysis.dob.observer import design_q
from ilc_analysis.exceptions import InvalidParameter, InvalidType, SimulationDiverged
from ilc_analysis.ilc.convergence import lti_filter
from ilc_analysis.systems.pd_loops import paper_gains
from ilc_analysis.dob.sampled_loop import discretize_dob, pd_discrete, sampled_loop

T = paper.SAMPLING_PERIOD_S
EXACT = ["mismatch.payload_mass_kg=0", "mismatch.payload_inertia_kgm2=0", "mismatch.link_mass_scale=1",
         "mismatch.link_inertia_scale=1", "mismatch.armature_scale=1", "mismatch.coulomb_scale=1",
         "mismatch.viscous_scale=1", "robot.friction_scale=0"]


def _dobs(dt_s=T):
    return tuple(discretize_dob(design_q(2, f), dt_s=dt_s) for f in paper.DOB_CUTOFF_HZ)


def _settings(*, dob=True, delay=0, vel_hz=None):
    return ControllerSettings(T, paper_gains(), _dobs() if dob else None, delay_samples=delay,
                              velocity_filter_hz=vel_hz)


# ------------------------------------------------------------------ the linear law
@pytest.mark.parametrize("vel_hz", [None, 80.0])
def test_linear_law_equals_the_analysis_blocks_step_by_step(vel_hz):
    """S z + G w reproduces pd_discrete, DiscreteDob.step and VelocityEstimator on random signals."""
    settings = _settings(vel_hz=vel_hz)
    law = linear_law(settings)
    rng = np.random.default_rng(3)
    n = 300
    q_m = np.cumsum(rng.normal(0, 1e-4, (n, 6)), axis=0)
    w = rng.normal(0, 1e-3, (n, 24))
    w[:, W_SLICES["qdd_d"]] *= 1e4
    z = np.zeros(law.n_z)
    z[:law.n_state] = law.initial_state(w[0, W_SLICES["q_d"]], q_m[0])
    pds = [pd_discrete(g, dt_s=T) for g in settings.gains]
    pd_x = [np.array([w[0, i] - q_m[0, i]]) for i in range(6)]
    dob_x = [np.zeros(d.a.shape[0]) for d in settings.dob]
    vel = VelocityEstimator(6, T, cutoff_hz=vel_hz)
    vel.reset(q_m[0])
    for k in range(n):
        z[law.qm_slice] = q_m[k]
        y = law.step(z, w[k])
        z[:law.n_state] = y[:law.n_state]
        q_d, r, u_ilc, qdd = (w[k, W_SLICES[b]] for b in ("q_d", "r", "u_ilc", "qdd_d"))
        acc_ref = np.empty(6)
        for i in range(6):
            e = q_d[i] - q_m[k, i] - r[i]
            u_fb = float(pds[i].c[0] @ pd_x[i] + pds[i].d[0, 0] * e)
            pd_x[i] = pds[i].a @ pd_x[i] + pds[i].b[:, 0] * e
            u_dob, dob_x[i] = settings.dob[i].step(dob_x[i], q_d[i] - q_m[k, i], u_ilc[i] - u_fb)
            acc_ref[i] = qdd[i] + u_fb + u_dob - u_ilc[i]
        qd_ref = vel.update(q_m[k])
        # Same arithmetic in another order: agreement to ~1e-12 of the signal scale.
        np.testing.assert_allclose(y[law.acc_slice], acc_ref, rtol=1e-10, atol=1e-10 * np.max(np.abs(acc_ref)))
        np.testing.assert_allclose(y[law.qd_slice], qd_ref, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("kind,delay,alpha", [("u_ilc", 0, 1.0), ("u_ilc", 1, 1.4), ("r", 0, 1.7), ("r", 2, 0.8)])
def test_law_on_an_ideal_double_integrator_is_the_sampled_loop(kind, delay, alpha):
    """Closing the law around a ZOH double integrator of inertia ratio alpha gives exactly
    ilc_analysis.dob.sampled_loop.sampled_loop from u_ilc / r to q~ (with the velocity filter on:
    it feeds only rnea, not the loop)."""
    settings = _settings(delay=delay, vel_hz=50.0)
    law = linear_law(settings)
    rng = np.random.default_rng(7)
    n = 400
    v = rng.normal(0, 1.0 if kind == "u_ilc" else 1e-3, (n, 6))
    w = np.zeros((n, 24))
    w[:, W_SLICES[kind]] = v
    q, qd = np.zeros(6), np.zeros(6)
    pending = [np.zeros(6)] * delay
    z = np.zeros(law.n_z)
    z[:law.n_state] = law.initial_state(np.zeros(6), np.zeros(6))
    q_tilde = np.empty((n, 6))
    for k in range(n):
        q_tilde[k] = -q
        z[law.qm_slice] = q
        y = law.step(z, w[k])
        z[:law.n_state] = y[:law.n_state]
        pending.append(y[law.acc_slice].copy())
        acc = pending.pop(0) / alpha
        q, qd = q + T * qd + 0.5 * T * T * acc, qd + T * acc
    for i, (g, dob) in enumerate(zip(settings.gains, settings.dob)):
        ref = lti_filter(sampled_loop(g, dob, dt_s=T, alpha=alpha, delay_samples=delay, input=kind)).apply(v[:, i])
        # Two exact linear recursions in double precision: 1e-9 of the peak covers roundoff growth.
        np.testing.assert_allclose(q_tilde[:, i], ref, atol=1e-9 * np.max(np.abs(ref)))


def test_law_without_dob_has_no_dob_states():
    law = linear_law(_settings(dob=False))
    assert law.n_state == 12 and not any(name.startswith("dob") for name in law.state_names)
    assert law.s.shape == (law.n_y, law.n_z) and law.g.shape == (law.n_y, 24)


def test_controller_settings_reject_bad_input():
    with pytest.raises(InvalidType, match="gains: expected one PdGains per joint"):
        ControllerSettings(T, (), None)
    with pytest.raises(InvalidType, match=r"dob: expected None or 5 DiscreteDob \(one per joint\)"):
        ControllerSettings(T, paper_gains()[:5], _dobs())          # five joints, six DOBs
    with pytest.raises(InvalidParameter, match=r"dob\[0\]: expected dt_s = 0.001"):
        ControllerSettings(T, paper_gains(), _dobs(dt_s=5e-4))
    with pytest.raises(InvalidParameter, match="velocity_filter_hz: expected below the Nyquist"):
        ControllerSettings(T, paper_gains(), None, velocity_filter_hz=600.0)
    with pytest.raises(InvalidParameter, match="delay_samples: expected an integer >= 0"):
        ControllerSettings(T, paper_gains(), None, delay_samples=-1)
    with pytest.raises(InvalidType, match="settings: expected ControllerSettings"):
        linear_law("not settings")


# ----------------------------------------------------------------- the closed loop
@pytest.fixture(scope="module")
def arm():
    return Arm(run_settings(load_runtime_config(overrides=["experiment.duration_s=1.0"])))


def test_physics_step_must_divide_the_control_period():
    robot = load_robot(timestep_s=3e-4)
    mm = Mismatch()
    with pytest.raises(InvalidParameter, match="control_period_s: expected an integer multiple of timestep_s"):
        ClosedLoop(robot, linear_law(_settings()), pin_nominal=nominal_pin_model(robot, mm),
                   friction=nominal_friction(robot, mm), max_samples=10)


def test_restored_trials_are_bit_identical(arm):
    loop = arm.closed_loop(dob=True)
    snap = arm.settled(loop, arm.settings.disturbance)
    w, traj = arm.exogenous(None, None), arm.trajectory
    tau = np.zeros_like(traj.q_rad)
    logs = []
    for _ in range(2):
        loop.restore(snap)
        logs.append(loop.run(w, qd_d_rad_s=traj.qd_rad_s, tau_d_nm=tau))
    assert np.array_equal(logs[0].q_rad, logs[1].q_rad) and np.array_equal(logs[0].ctrl_nm, logs[1].ctrl_nm)
    # The encoder: at most half a count from the true angle (sensors.quantize).
    assert np.all(np.abs(logs[0].q_meas_rad - logs[0].q_rad) <= 0.5 * loop.resolution_rad * (1 + 1e-9))


def test_torque_saturation_names_joint_iteration_and_time(arm):
    loop = arm.closed_loop(dob=True)
    snap = arm.settled(loop, arm.settings.disturbance)
    w, traj = arm.exogenous(None, None), arm.trajectory
    w[300:, W_SLICES["u_ilc"].start + 2] = 1e4            # -1e4 rad/s^2 asked of joint 3 from t = 0.3 s
    loop.restore(snap)
    with pytest.raises(SimulationDiverged, match="torque saturation") as info:
        loop.run(w, qd_d_rad_s=traj.qd_rad_s, tau_d_nm=np.zeros_like(traj.q_rad), iteration=7)
    assert info.value.joint == 3 and info.value.iteration == 7
    assert info.value.time_s == pytest.approx(0.300, abs=1e-9)
    assert "joint 3, iteration 7, t = 0.3000 s" in str(info.value)


def test_nan_disturbance_is_caught_as_a_simulation_failure(arm, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)                           # MuJoCo logs its warning to ./MUJOCO_LOG.TXT
    loop = arm.closed_loop(dob=False)
    snap = arm.settled(loop, arm.settings.disturbance)
    traj = arm.trajectory
    tau = np.zeros_like(traj.q_rad)
    tau[150, 1] = np.nan
    loop.restore(snap)
    with pytest.raises(SimulationDiverged, match="MuJoCo warning mjWARN_BAD|non-finite") as info:
        loop.run(arm.exogenous(None, None), qd_d_rad_s=traj.qd_rad_s, tau_d_nm=tau, iteration=2)
    assert info.value.iteration == 2 and info.value.time_s is not None and info.value.time_s >= 0.150


def test_run_rejects_wrong_shapes(arm):
    loop = arm.closed_loop(dob=True)
    loop.reset(arm.trajectory.q_rad[0])
    with pytest.raises(InvalidParameter, match=r"tau_d_nm: expected shape \(10, 6\)"):
        loop.run(np.zeros((10, 24)), qd_d_rad_s=np.zeros((10, 6)), tau_d_nm=np.zeros((10, 5)))
    with pytest.raises(InvalidParameter, match="w: expected 1 to"):
        loop.run(np.zeros((10 ** 6, 24)), qd_d_rad_s=np.zeros((10, 6)), tau_d_nm=np.zeros((10, 6)))


def test_control_loop_allocates_nothing_that_grows(arm):
    """Python-visible allocations of the inner loop: bounded, independent of the number of periods."""
    loop = arm.closed_loop(dob=True)
    snap = arm.settled(loop, arm.settings.disturbance)
    n = arm.n_samples
    loop.law.feedforward(arm.exogenous(None, None), out=loop._ff[:n])
    tau = np.zeros((n, 6))
    peaks = []
    for periods in (100, n):
        loop.restore(snap)
        tracemalloc.start()
        loop._periods(0, periods, tau)
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
    # pin.rnea returns a fresh 6-vector per call (freed at once): a few hundred bytes at peak.
    assert peaks[1] < 4096 and peaks[1] <= peaks[0] + 512


@pytest.mark.parametrize("delay", [0, 1])
def test_computed_torque_on_an_exact_model_tracks_to_the_sampling_and_delay_floor(delay):
    """Exact model (no payload, scales 1), no friction, no disturbance, physics at 1/16 ms:
    CT alone tracks to the floor set by the held torque and the delay, as predicted by the
    sampled recursion of validation.sampling_floor."""
    s = run_settings(load_runtime_config(overrides=EXACT + [
        "robot.timestep_s=0.0000625", f"plant.delay_samples={delay}", "experiment.duration_s=2.0"]))
    arm = Arm(s)
    loop = arm.closed_loop(dob=False)
    loop.restore(arm.settled(loop, DisturbanceConfig.none()))
    traj = arm.trajectory
    log = loop.run(arm.exogenous(None, None), qd_d_rad_s=traj.qd_rad_s, tau_d_nm=np.zeros_like(traj.q_rad))
    e = traj.q_rad - log.q_rad
    pred = sampling_floor(s.controller.without_dob(), traj.q_rad, traj.qd_rad_s, traj.qdd_rad_s2)
    # What the prediction leaves out: C0 evaluated with the backward-difference velocity (lags T/2),
    # M(q) changing while the torque is held, encoder quantization (<= 5e-7 rad against a floor of
    # 1e-5 .. 8e-5 rad) and the integrator (1/16 ms): measured at 2-12 % of the waveform; 20 % bound.
    assert np.all(rms(e - pred) <= 0.20 * rms(pred))
    # The floor is tiny: below 1e-4 rad (0.006 deg) on every joint, against 0.05-1 deg for CT on
    # the mismatched arm of the default configuration.
    assert np.all(rms(e) < 1e-4)
    if delay:
        # One sample of delay triples the floor of the undelayed loop (predicted 1e-5 .. 2.4e-5 rad):
        # the floor is delay-limited.
        no_delay = sampling_floor(ControllerSettings(T, s.controller.gains, None), traj.q_rad, traj.qd_rad_s,
                                  traj.qdd_rad_s2)
        assert np.all(rms(e) > 2.0 * rms(no_delay))
