"""The ``ltv`` model: the closed loop linearized along a recorded trial, against the simulator itself.

References are independent of the code under test: finite differences of the
simulated closed loop (ClosedLoop.run with perturbed ILC inputs), a re-simulated
learning trial, and the LTI sampled loops of ilc_analysis (an independent
construction) on an arm where both must agree.
"""

from __future__ import annotations

import numpy as np
import pytest

from ctilc_runtime import load_runtime_config, run_settings
from ctilc_runtime.experiment import validation as V
from ctilc_runtime.experiment.jobs import Arm, Job, _disturbance_for, learning_laws, run_job
from ctilc_runtime.experiment.run_predictions import run_models
from ctilc_runtime.sim.controller import linear_law
from ctilc_runtime.sim.linearize import RecordingLoop, linearize_trial
from ctilc_runtime.sim.robot.disturbance import disturbance_trial
from ctilc_runtime.sim.trial import ClosedLoop
from ilc_analysis.exceptions import InvalidParameter

# A 1 s trial (0.25 s ramps) keeps every simulation here short; 32-bit encoders make the
# quantization (1.5e-11 rad) negligible against the finite-difference responses (~1e-7 rad).
SHORT = ["experiment.duration_s=1.0", "trajectory.ramp_s=0.25", "experiment.settle_s=0.1"]
WINDOW = 20          # periods of the dense finite-difference block (120 input columns)


class Case:
    def __init__(self, overrides):
        self.settings = s = run_settings(load_runtime_config(None, SHORT + overrides))
        self.arm = arm = Arm(s)
        self.law = linear_law(s.controller)
        self.loop = RecordingLoop(arm.robot, self.law, pin_nominal=arm.pin_nominal, friction=arm.friction,
                                  max_samples=arm.n_samples, encoder_bits=s.encoder_bits)
        dist_cfg = _disturbance_for(Job("CT+DOB+Ctrl-ILC", 3, noise=False), s)
        self.snap = arm.settled(self.loop, dist_cfg)
        self.tau = disturbance_trial(dist_cfg, n_samples=arm.n_samples, dt_s=s.dt_s, trial=0).total_nm
        self.w0 = arm.exogenous(None, None)
        self.loop.restore(self.snap)
        self.loop.record_next()
        self.log0 = self.loop.run(self.w0, qd_d_rad_s=arm.trajectory.qd_rad_s, tau_d_nm=self.tau)
        self.op = self.loop.take_recording()

    def ltv(self, kind="control", **kw):
        return linearize_trial(self.arm.robot, self.arm.pin_nominal, self.law, self.op, kinds=(kind,), **kw)[kind]

    def fd_block(self, k0, n, *, kind="control", h=1e-2):
        """Central differences of the simulation: d q~[k0..k0+n] / d v[k0..k0+n-1] (joint-major within a sample)."""
        traj, lp = self.arm.trajectory, self.loop
        col = self.law.w_slices["u_ilc" if kind == "control" else "r"]
        lp.restore(self.snap)
        if k0:
            lp.run(self.w0[:k0], qd_d_rad_s=traj.qd_rad_s[:k0], tau_d_nm=self.tau[:k0])
        mid = lp.snapshot()
        seg = slice(k0, k0 + n + 1)
        out = np.zeros(((n + 1) * 6, n * 6))
        for c in range(n * 6):
            resp = []
            for sign in (1.0, -1.0):
                w = self.w0[seg].copy()
                w[c // 6, col.start + c % 6] += sign * h
                lp.restore(mid)
                resp.append(traj.q_rad[seg] - lp.run(w, qd_d_rad_s=traj.qd_rad_s[seg], tau_d_nm=self.tau[seg]).q_rad)
            out[:, c] = ((resp[0] - resp[1]) / (2 * h)).ravel()
        return out


def lifted_block(plant, k0, n):
    """The block of ``plant``'s lifted matrix for inputs k0..k0+n-1 and outputs k0..k0+n, from ``apply``."""
    eye = np.zeros((k0 + n, 6, n * 6))
    for c in range(n * 6):
        eye[k0 + c // 6, c % 6, c] = 1.0
    if hasattr(plant, "n_samples"):                                   # LtvLoop: batched
        return plant.apply(eye, k0 + n + 1)[k0:].reshape((n + 1) * 6, n * 6)
    return np.stack([plant.apply(eye[k0:, :, c], n + 1) for c in range(n * 6)], axis=-1).reshape((n + 1) * 6, n * 6)


def rel(a, b):
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


@pytest.fixture(scope="module")
def case():
    return Case(["sensors.encoder_bits=32"])


def test_recording_changes_nothing(case):
    """The recording loop runs the parent's inner loop: the same trial bit for bit."""
    arm, s = case.arm, case.settings
    plain = ClosedLoop(arm.robot, case.law, pin_nominal=arm.pin_nominal, friction=arm.friction,
                       max_samples=arm.n_samples, encoder_bits=s.encoder_bits)
    plain.restore(case.snap)
    log = plain.run(case.w0, qd_d_rad_s=arm.trajectory.qd_rad_s, tau_d_nm=case.tau)
    assert np.array_equal(log.q_rad, case.log0.q_rad) and np.array_equal(log.ctrl_nm, case.log0.ctrl_nm)
    assert case.op.n_samples == arm.n_samples and case.op.substeps == 4


@pytest.mark.parametrize("where", ["at_rest", "sliding"])
def test_lifted_operator_matches_finite_differences(case, where):
    """The ltv lifted block equals central differences of the simulated closed loop.

    At rest (the trial's start, joints held by the friction constraint) and in a window where every
    joint slides.  Measured 4.8e-5 (at rest) and 6.0e-5 / 7.9e-5 (sliding, each / first): the forward
    differences (eps 1e-6) of mjd_transitionFD and the O(h^2) of the reference; 1e-3 leaves a factor
    12.  The LTI coupled loop misses the same block by 2.8 % sliding and 101 % at rest: the check can
    tell a wrong model from the right one.
    """
    vel = case.op.mj_states[:, 7:13]
    ok = np.all(np.abs(vel) > 0.02, axis=1)
    k0 = 0 if where == "at_rest" else next(k for k in range(len(ok) - WINDOW - 1) if ok[k:k + WINDOW + 1].all())
    ref = case.fd_block(k0, WINDOW)
    for mode in ("each", "first"):
        assert rel(lifted_block(case.ltv(substeps=mode, decimation=1), k0, WINDOW), ref) < 1e-3, mode
    coupling = V.coupling_matrix(case.arm.robot.mj_model, case.arm.pin_nominal, case.arm.trajectory.q_rad[0])
    lti = V.coupled_loop(case.settings.controller, "control", coupling)
    assert rel(lifted_block(lti, k0, WINDOW), ref) > (0.3 if where == "at_rest" else 0.01)


def test_decimated_linearization_matches_every_period(case):
    """Jacobians every 16 periods (and at friction-state changes), interpolated, give the same operator."""
    full, dec = case.ltv(decimation=1), case.ltv(decimation=16)
    rng = np.random.default_rng(24)
    v = rng.standard_normal((case.arm.n_samples - 1, 6))
    n = case.arm.n_samples
    # measured 6.1e-5 relative on this trial (the interpolation between evaluations); 1e-3 a factor 16 above
    assert rel(dec.apply(v, n), full.apply(v, n)) < 1e-3


def test_apply_batches_and_refuses_bad_shapes(case):
    ltv = case.ltv()
    rng = np.random.default_rng(1)
    v = rng.standard_normal((50, 6, 3))
    batch = ltv.apply(v, 60)
    for m in range(3):
        assert np.allclose(batch[:, :, m], ltv.apply(v[:, :, m], 60), rtol=1e-12, atol=0)
    with pytest.raises(InvalidParameter, match="v: expected shape"):
        ltv.apply(np.zeros((10, 5)), 20)
    with pytest.raises(InvalidParameter, match="n_out"):
        ltv.apply(np.zeros((10, 6)), ltv.n_samples + 1)


@pytest.fixture(scope="module")
def learning_run():
    """Noise-free trials 0, 1 of control-based ILC on the default arm (17-bit encoders, friction, payload),
    2 s as a campaign point (on a 1 s trial the 0.25 s ramps make the learned input large against the
    stick-slip of joints 2 and 5: no linear model describes that trial, ltv 19 % and 72 % there)."""
    s = run_settings(load_runtime_config(None, ["experiment.duration_s=2.0"]))
    arm = Arm(s)
    res = run_job(s, Job("CT+DOB+Ctrl-ILC", 2, noise=False))
    coupling = V.coupling_matrix(arm.robot.mj_model, arm.pin_nominal, arm.trajectory.q_rad[0])
    return s, res, run_models(s, arm, coupling, {"control": res})["control"]


def test_ltv_predicts_a_resimulated_learning_trial(learning_run):
    """e^1 - e^0 of the re-simulated trial 1 (input v^1 = update(0, e^0)) against P v^1 of each model.

    The one-step error of ltv is measured 0.8-3.5 % per joint here (quantization, the stick-slip of a
    finite perturbation); the LTI models leave 3-13 %.  ltv must be below 5 % on every joint and
    below lti on every joint but one.
    """
    _, res, models = learning_run
    e0, e1 = res.errors_rad[0], res.errors_rad[1]
    v1, step = res.inputs[1], e1 - e0
    err = {m: V.rms(step - p.apply(v1, step.shape[0])) / V.rms(step) for m, p in models.items()}
    assert np.all(err["ltv"] < 0.05), err["ltv"]
    assert np.sum(err["ltv"] < err["lti"]) >= 5, (err["ltv"], err["lti"])
    assert res.operating_point is not None and res.operating_point.n_samples == step.shape[0]


def test_frictionless_exact_arm_ltv_agrees_with_the_lti_loops():
    """Exact nominal model and no friction: W = I, and the LTV linearization (MuJoCo finite differences,
    Pinocchio derivatives, the controller's S and G) must reproduce the independent LTI sampled loops
    of ilc_analysis on inputs in the band ILC inputs occupy (below Q's 13-20 Hz: white noise through a
    20 Hz Butterworth).  Measured 2.9e-3 (control) and 6.9e-3 (command): MuJoCo integrates each 1 ms
    period by 4 semi-implicit Euler steps (q gains 10 h^2 a = 0.625 T^2 a where the ZOH of the LTI loops
    has 0.5 T^2 a), which the LTV model carries and the LTI loops do not; it grows with frequency (white
    inputs: 0.6 % / 7 %).  1.5e-2 is twice the larger figure; a wrong sign, delay or gain is O(1)."""
    import scipy.signal as sg

    c = Case(["sensors.encoder_bits=32", "robot.friction_scale=0", "mismatch.payload_mass_kg=0",
              "mismatch.link_mass_scale=1", "mismatch.link_inertia_scale=1", "mismatch.armature_scale=1"])
    sos = sg.butter(4, 20.0, fs=1.0 / c.settings.dt_s, output="sos")
    white = np.random.default_rng(7).standard_normal((c.arm.n_samples - 1, 6))
    for kind, scale in (("control", 1.0), ("command", 1e-4)):
        ltv = c.ltv(kind)
        lti = V.coupled_loop(c.settings.controller, kind, np.eye(6))
        v = scale * sg.sosfilt(sos, white, axis=0)
        n = c.arm.n_samples
        assert rel(ltv.apply(v, n), lti.apply(v, n)) < 1.5e-2, kind
