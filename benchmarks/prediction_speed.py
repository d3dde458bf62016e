"""Benchmark the ltv prediction of one trial against simulating that trial (issue 24).

One 6-joint, 2000-sample (2 s at 1 ms) control-based trial of the paper's arm:

* ``simulate_trial_s``: ClosedLoop.run of the trial (best of 3; the settle before it excluded);
* ``ltv_prediction_s``: from the trial's recorded operating point, the Jacobians
  (``mjd_transitionFD``, Pinocchio RNEA derivatives), the lifted operator, and the predicted
  contraction ||P M v^1|| / ||P v^1|| with its one-step input v^1 = update(0, e^0) (best of 3);
* ``ltv_over_simulation`` = their ratio, target <= 2, measured in the same run.

Printed beside it: the recording's own cost over a plain trial (the run records only noise-free
trial 0 of each ILC job).  ``--json``: one JSON object with a ``targets`` entry.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from ctilc_runtime import load_runtime_config, run_settings
from ctilc_runtime.experiment.jobs import Arm, Job, _disturbance_for, learning_laws
from ctilc_runtime.experiment.validation import contraction_coupled
from ctilc_runtime.sim.controller import linear_law
from ctilc_runtime.sim.linearize import RecordingLoop, linearize_trial
from ctilc_runtime.sim.robot.disturbance import disturbance_trial
from ilc_analysis.ilc.laws import update_joints
from _targets import emit, judge


def _best(fn, repeats: int = 3) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def measure() -> dict[str, float]:
    s = run_settings(load_runtime_config(None, ["experiment.duration_s=2.0"]))
    arm = Arm(s)
    law = linear_law(s.controller)
    loop = RecordingLoop(arm.robot, law, pin_nominal=arm.pin_nominal, friction=arm.friction,
                         max_samples=max(arm.n_samples, arm.n_settle), encoder_bits=s.encoder_bits)
    dist_cfg = _disturbance_for(Job("CT+DOB+Ctrl-ILC", 3, noise=False), s)
    snap = arm.settled(loop, dist_cfg)
    tau = disturbance_trial(dist_cfg, n_samples=arm.n_samples, dt_s=s.dt_s, trial=0).total_nm
    w, qd = arm.exogenous(None, None), arm.trajectory.qd_rad_s

    def simulate():
        loop.restore(snap)
        return loop.run(w, qd_d_rad_s=qd, tau_d_nm=tau)

    def recorded():
        loop.restore(snap)
        loop.record_next()
        log = loop.run(w, qd_d_rad_s=qd, tau_d_nm=tau)
        return log, loop.take_recording()

    sim_s = _best(simulate)
    rec_s = _best(recorded)
    log, op = recorded()
    laws = learning_laws(s, "control")
    e0 = arm.trajectory.q_rad - log.q_meas_rad
    v1 = update_joints(laws, np.zeros((e0.shape[0] - laws[0].advance, 6)), e0)

    def predict():
        ltv = linearize_trial(arm.robot, arm.pin_nominal, law, op, kinds=("control",))["control"]
        return contraction_coupled(laws, ltv, v1)

    t0 = time.perf_counter()
    linearize_trial(arm.robot, arm.pin_nominal, law, op, kinds=("control",))
    lin_s = time.perf_counter() - t0
    pred_s = _best(predict)
    return {"samples": int(arm.n_samples), "simulate_trial_s": sim_s, "ltv_prediction_s": pred_s,
            "ltv_over_simulation": pred_s / sim_s, "linearize_s": lin_s, "recording_over_plain": rec_s / sim_s,
            "printed": ["linearize_s", "recording_over_plain"]}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    res = measure()
    emit(judge(res, {"ltv_over_simulation": ("<=", 2.0)}), args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
