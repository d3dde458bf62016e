"""Benchmark: cost of one control period of the full controller against a bare loop.

Ours: :class:`ctilc_runtime.sim.trial.ClosedLoop` (sensors, CT via ``pin.rnea``, PD,
DOB, ILC feed-forward, torque hold, one control period of physics) on the
default arm with the DOB and a control-based ILC input.  Bare: the same
MuJoCo substeps with the same torque and disturbance sequence (replayed, so
the arm follows the same motion and ``mj_step`` does the same work) plus one
``pin.rnea`` per period.  Both run in this process, interleaved, from the same
snapshot.  The machine is shared, so timings of a whole trial vary by up to
2x from one repeat to the next; the ratio is that of the fastest (least
disturbed) repeat of each, as ``timeit`` does, and the median of the paired
per-repeat ratios is printed beside it.

Target (issue 5): ratio <= 2.0.  Prints the figures; ``--json`` prints one
JSON object with a ``targets`` entry (see ``benchmarks/run_all.py``).
"""

from __future__ import annotations

import argparse
import json
import time

import mujoco
import numpy as np
import pinocchio as pin

from ctilc_runtime.experiment.jobs import Arm, learning_laws
from ctilc_runtime.sim.robot.disturbance import disturbance_trial
from ctilc_runtime.experiment.runtime_config import load_runtime_config, run_settings
from _targets import emit, judge


def _bare(loop, cmd: np.ndarray, tau_d: np.ndarray) -> None:
    """Replay ``cmd`` with the same substeps and one rnea per period."""
    m, d, nsub = loop.robot.mj_model, loop.mj_data, loop.substeps
    qpos, qvel, ctrl, qfrc = d.qpos, d.qvel, d.ctrl, d.qfrc_applied
    model, data, zeros = loop.pin_nominal, loop.pin_nominal.createData(), np.zeros(6)
    rnea, step = pin.rnea, mujoco.mj_step
    for k in range(cmd.shape[0]):
        rnea(model, data, qpos, qvel, zeros)
        ctrl[:] = cmd[k]
        qfrc[:] = tau_d[k]
        step(m, d, nsub)


def measure(*, duration_s: float = 2.0, repeats: int = 15) -> dict[str, float]:
    settings = run_settings(load_runtime_config(overrides=[f"experiment.duration_s={duration_s}"]))
    arm = Arm(settings)
    loop = arm.closed_loop(dob=True)
    snap = arm.settled(loop, settings.disturbance)
    traj, n = arm.trajectory, arm.n_samples
    dist = disturbance_trial(settings.disturbance, n_samples=n, dt_s=settings.dt_s, trial=0)
    laws = learning_laws(settings, "control")
    e0 = traj.q_rad - loop.run(arm.exogenous(None, None), qd_d_rad_s=traj.qd_rad_s, tau_d_nm=dist.total_nm).q_meas_rad
    v1 = np.column_stack([law.update(np.zeros(n - 1), e0[:, i]) for i, law in enumerate(laws)])
    w = arm.exogenous("control", v1)
    ours, bare = [], []
    for _ in range(repeats):
        loop.restore(snap)
        t0 = time.perf_counter()
        log = loop.run(w, qd_d_rad_s=traj.qd_rad_s, tau_d_nm=dist.total_nm)
        ours.append((time.perf_counter() - t0) / n)
        loop.restore(snap)
        cmd = np.vstack([np.asarray(snap.pending_ctrl), log.ctrl_nm])[:n]   # what was applied per period
        t0 = time.perf_counter()
        _bare(loop, cmd, np.asarray(dist.total_nm))
        bare.append((time.perf_counter() - t0) / n)
    ratios = np.asarray(ours) / np.asarray(bare)
    return {"ratio": float(min(ours) / min(bare)), "median_paired_ratio": float(np.median(ratios)),
            "ours_us_per_step": float(min(ours)) * 1e6, "bare_us_per_step": float(min(bare)) * 1e6,
            "substeps": loop.substeps,
            "periods_per_repeat": n, "repeats": repeats}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    res = measure()
    judge(res, {"ratio": ("<=", 2.0)})
    if args.json:
        print(json.dumps(res))
    else:
        for k in ("ratio", "median_paired_ratio", "ours_us_per_step", "bare_us_per_step", "substeps"):
            print(f"{k:20s} {res[k]:.4g}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
