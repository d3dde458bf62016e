"""Jobs of trials on the simulated arm: the ILC loop over trials, in worker processes.

A *trial* starts from the settled state (the arm held at rest at q_d(0)
for ``settle_s`` with the controller running, so the DOB has absorbed the
static model error; the state is snapshot once and restored before every
trial: each trial is an independent run from the same initial state),
tracks the multi-sine trajectory for ``duration_s`` and records the
measured error q~ = q_d - q_m at every sample.  Trial j draws its
non-repetitive disturbance from ``(seed, j)``.

Iterations are trials j = 0..N-1.  Trial 0 runs with no ILC input; between
trials the learning law of every joint computes the next input offline
from the whole record (``law.update(v^j, e^j)``; e has ``advance`` samples
more than v).  The control-based input enters as -u_ILC in the commanded
acceleration, the command-based one as r in the PD error q~ - r.

Each trial is written to disk as soon as it is done (``trial_XXX.npz`` and
an updated ``progress.json``), so a later failure leaves the completed
trials in place.  An ILC whose RMS error on a joint exceeds
``divergence_ratio`` times a reference RMS raises
:class:`~ilc_analysis.exceptions.ILCDiverged`.  Without the non-repetitive
disturbance (the contraction jobs) the reference is the joint's best
previous trial.  With it, a trial's RMS is itself a random draw: where
computed torque and the DOB already track to the non-repetitive floor, the
learned error wanders from trial to trial by more than the ratio around a
lucky best trial (the UR5 with default settings, joint 5: 0.0009-0.0023 deg
over 25 trials of 1 s, 0.0017 deg without learning), which is not
divergence; the reference is then the larger of the best previous trial and
trial 0 (no learning).  A divergent ILC still grows geometrically past it,
and the noise-free contraction job of the same law, with the sharp
reference, catches it within its first trials.

The work is cut into :class:`Job` s (a configuration, how many trials,
with or without the non-repetitive disturbance) that run in worker
processes; results do not depend on the number of workers (every draw is
seeded by the trial index).
"""

from __future__ import annotations

import dataclasses
import functools
import json
import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np
from numpy.typing import NDArray

from ilc_analysis import paper
from ilc_analysis.systems.discretize import impulse_invariant
from ilc_analysis.exceptions import ILCDiverged, InvalidParameter, SimulationDiverged
from ilc_analysis.ilc.convergence import LearningLaw
from ilc_analysis.ilc.configured_law import configured_law
from ilc_analysis.ilc.filters import robust_filter
from ilc_analysis.systems.pd_loops import loop_G, loop_Gr

from ctilc_runtime.output.atomic import write_json, write_text
from ctilc_runtime.sim.controller import linear_law, w_slices
from ctilc_runtime.output.records import write_npz
from ctilc_runtime.sim.robot.disturbance import DisturbanceConfig, disturbance_trial
from ctilc_runtime.sim.robot.mismatch import apply_payload, nominal_friction, nominal_pin_model
from ctilc_runtime.sim.robot.model import RobotModel, load_robot
from ctilc_runtime.experiment.runtime_config import RunSettings
from ctilc_runtime.experiment import trial_log
from ctilc_runtime.sim.trajectory import Trajectory, multisine_trajectory
from ctilc_runtime.sim.trajectory_file import FileTrajectoryConfig, check_trajectory_limits, file_trajectory
from ctilc_runtime.sim.linearize import RecordingLoop
from ctilc_runtime.sim.trial import ClosedLoop, LoopState

__all__ = ["ConfigurationSpec", "SPECS", "Job", "JobResult", "Arm", "learning_laws", "error_metrics_deg",
           "run_job", "run_jobs", "slug"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class ConfigurationSpec:
    """One of the paper's four control systems.

    Attributes
    ----------
    name : str
        ``"CT"``, ``"CT+DOB"``, ``"CT+DOB+Ctrl-ILC"`` or ``"CT+DOB+Cmd-ILC"``.
    dob : bool
        DOB in the loop.
    ilc : str or None
        ``"control"``, ``"command"`` or None.
    """

    name: str
    dob: bool
    ilc: str | None


SPECS: dict[str, ConfigurationSpec] = {
    "CT": ConfigurationSpec("CT", False, None),
    "CT+DOB": ConfigurationSpec("CT+DOB", True, None),
    "CT+DOB+Ctrl-ILC": ConfigurationSpec("CT+DOB+Ctrl-ILC", True, "control"),
    "CT+DOB+Cmd-ILC": ConfigurationSpec("CT+DOB+Cmd-ILC", True, "command"),
}
assert tuple(SPECS) == paper.CONFIGURATIONS


def slug(name: str) -> str:
    """Directory name of a configuration: ``"CT+DOB+Ctrl-ILC"`` -> ``"ct_dob_ctrl_ilc"``."""
    return name.lower().replace("+", "_").replace("-", "_")


@dataclass(frozen=True)
class Job:
    """A run of consecutive trials of one configuration.

    Attributes
    ----------
    configuration : str
        Key of :data:`SPECS`.
    n_trials : int
        Trials 0..n_trials-1.
    noise : bool
        With the non-repetitive disturbance (False: the repetitive part
        only, for the validation of :mod:`ctilc_runtime.experiment.validation`).
    """

    configuration: str
    n_trials: int
    noise: bool = True

    @property
    def subdir(self) -> str:
        """Where its files go under the output directory."""
        return slug(self.configuration) + ("" if self.noise else "/noise_free")


@dataclass(eq=False)
class JobResult:
    """What a job measured, filled trial by trial (arrays per completed trial).

    Attributes
    ----------
    job : Job
    errors_rad : list of ndarray, shape (n, 6)
        Measured error q~ = q_d - q_m of each trial (rad).
    inputs : list of ndarray or None
        ILC input v^j of each trial, shape (n - advance, 6) (rad/s^2 for
        control-based, rad for command-based); None without ILC.
    rms_deg, max_deg : list of list of float
        Per trial, per joint (deg).
    files : list of str
        Files written.
    failure : dict or None
        ``{"type", "message", "joint", "iteration", "time_s"}`` when the job stopped.
    operating_point : OperatingPoint or None
        The recording of trial 0 of a noise-free ILC job (the ``ltv`` model's linearization point,
        :mod:`ctilc_runtime.sim.linearize`); None otherwise.
    """

    job: Job
    errors_rad: list[FloatArray] = field(default_factory=list)
    inputs: list[FloatArray] | None = None
    rms_deg: list[list[float]] = field(default_factory=list)
    max_deg: list[list[float]] = field(default_factory=list)
    files: list[str] = field(default_factory=list)
    failure: dict[str, Any] | None = None
    operating_point: Any = None

    def raise_failure(self) -> None:
        """Re-raise the job's failure in this process (domain error with joint, iteration, time)."""
        if self.failure is None:
            return
        f = self.failure
        exc = (ILCDiverged if f["type"] == "ILCDiverged" else SimulationDiverged)(
            f"{self.job.configuration}: {f['message']}")       # the message already names joint, iteration, time
        exc.joint, exc.iteration, exc.time_s = f["joint"], f["iteration"], f["time_s"]
        raise exc


def error_metrics_deg(error_rad: FloatArray) -> tuple[list[float], list[float]]:
    """(RMS, max |.|) per joint of an error record (rad) in degrees."""
    e = np.degrees(np.asarray(error_rad))
    return np.sqrt(np.mean(e * e, axis=0)).tolist(), np.max(np.abs(e), axis=0).tolist()


def learning_laws(settings: RunSettings, kind: str, *, variant: str | None = None) -> tuple[LearningLaw, ...]:
    """The six learning laws of ``kind``: plant inversion of the paper's impulse-invariant
    nominal plant (G_bar for control-based, Gr_bar for command-based) and a Butterworth Q.

    ``variant`` defaults to the configuration's ``ilc.learning`` (``"derived"``).
    """
    if kind not in ("control", "command"):
        raise InvalidParameter(f"kind: expected 'control' or 'command', got {kind!r}")
    args = (kind, variant or settings.ilc_learning, float(settings.dt_s), tuple(settings.controller.gains),
            tuple(float(f) for f in settings.ilc_robust_cutoff_hz), int(settings.ilc_robust_order),
            bool(settings.ilc_zero_phase))
    try:
        ilc_json = json.dumps(dict(settings.config["ilc"]), sort_keys=True)
    except TypeError:                              # a value JSON cannot key: build without the cache
        return _build_laws(*args, dict(settings.config["ilc"]))
    return _cached_laws(*args, ilc_json)


@functools.lru_cache(maxsize=32)
def _cached_laws(kind: str, variant: str, dt: float, gains: tuple[Any, ...], cutoffs_hz: tuple[float, ...],
                 order: int, zero_phase: bool, ilc_json: str) -> tuple[LearningLaw, ...]:
    """:func:`learning_laws` keyed by everything it depends on, built once per process: a run needs
    the same laws in every ILC job and in each validation (the laws are frozen, so sharing them is
    safe: the report's laws section needed 48 constructions, 1.2 s)."""
    return _build_laws(kind, variant, dt, gains, cutoffs_hz, order, zero_phase, json.loads(ilc_json))


def _build_laws(kind: str, variant: str, dt: float, gains: tuple[Any, ...], cutoffs_hz: tuple[float, ...],
                order: int, zero_phase: bool, ilc: dict[str, Any]) -> tuple[LearningLaw, ...]:
    loop = loop_G if kind == "control" else loop_Gr
    out = []
    for g, fc in zip(gains, cutoffs_hz):
        q = robust_filter(order, fc, dt, zero_phase=zero_phase)
        out.append(configured_law(kind, impulse_invariant(loop(g), dt), q, {"ilc": ilc}, len(out), variant=variant))
    return tuple(out)


def _scaled_friction(robot: RobotModel, scale: float) -> RobotModel:
    """The arm with its true friction (MuJoCo frictionloss and damping) times ``scale``."""
    if scale == 1.0:
        return robot
    dofs = [int(robot.mj_model.jnt_dofadr[robot.mj_model.joint(n).id]) for n in robot.joint_names]
    robot.mj_model.dof_frictionloss[dofs] *= scale
    robot.mj_model.dof_damping[dofs] *= scale
    coulomb, viscous = robot.coulomb_friction_nm * scale, robot.viscous_friction_nm_s_rad * scale
    for arr in (coulomb, viscous):
        arr.setflags(write=False)
    return dataclasses.replace(robot, coulomb_friction_nm=coulomb, viscous_friction_nm_s_rad=viscous)


class Arm:
    """The simulated arm of one process: plant with payload, nominal model, trajectory.

    Parameters
    ----------
    settings : RunSettings
    """

    def __init__(self, settings: RunSettings) -> None:
        self.settings = settings
        self.robot = _scaled_friction(load_robot(model=settings.robot_model, gear_ratios=settings.gear_ratios,
                                                 drive=settings.drive, timestep_s=settings.timestep_s,
                                                 noslip_iterations=settings.noslip_iterations,
                                                 chain=settings.chain),
                                      settings.friction_scale)
        if self.robot.n_joints != settings.n_joints:
            raise InvalidParameter(f"robot.model: {settings.robot_model} has {self.robot.n_joints} joints, the "
                                   f"configuration {settings.n_joints}")
        apply_payload(self.robot, settings.mismatch)
        self.pin_nominal = nominal_pin_model(self.robot, settings.mismatch)
        self.friction = nominal_friction(self.robot, settings.mismatch)
        self.trajectory: Trajectory = (
            file_trajectory(settings.trajectory, joint_names=self.robot.joint_names)
            if isinstance(settings.trajectory, FileTrajectoryConfig)
            else multisine_trajectory(settings.trajectory, position_limits_rad=self.robot.position_limits_rad))
        check_trajectory_limits(self.trajectory, self.robot, self.pin_nominal)
        self.n_samples = self.trajectory.time_s.size
        self.n_settle = int(round(settings.settle_s / settings.dt_s))

    def closed_loop(self, *, dob: bool, recording: bool = False) -> ClosedLoop:
        """The controller (with or without DOB) around this arm; ``recording``: a
        :class:`~ctilc_runtime.sim.linearize.RecordingLoop` (the same loop, able to record a trial)."""
        ctrl = self.settings.controller if dob else self.settings.controller.without_dob()
        return (RecordingLoop if recording else ClosedLoop)(self.robot, linear_law(ctrl), pin_nominal=self.pin_nominal, friction=self.friction,
                          max_samples=max(self.n_samples, self.n_settle, 1),
                          encoder_bits=self.settings.encoder_bits)

    def settled(self, loop: ClosedLoop, disturbance: DisturbanceConfig) -> LoopState:
        """Reset at q_d(0), hold there for ``settle_s`` (tau_d frozen at its t = 0 value), snapshot."""
        traj = self.trajectory
        loop.reset(traj.q_rad[0])
        if self.n_settle:
            tau0 = disturbance_trial(disturbance, n_samples=self.n_samples, dt_s=self.settings.dt_s,
                                     trial=0).repetitive_nm[0]
            w = np.zeros((self.n_settle, loop.law.g.shape[1]))
            w[:, loop.law.w_slices["q_d"]] = traj.q_rad[0]
            loop.run(w, qd_d_rad_s=np.zeros((self.n_settle, self.robot.n_joints)),
                     tau_d_nm=np.tile(tau0, (self.n_settle, 1)),
                     t0_s=-self.settings.settle_s)
        return loop.snapshot()

    def exogenous(self, kind: str | None, v: FloatArray | None) -> FloatArray:
        """w = [q_d, r, u_ILC, q''_d] of a trial with ILC input ``v`` (zero past its end)."""
        traj = self.trajectory
        n = self.robot.n_joints
        sl = w_slices(n)
        w = np.zeros((self.n_samples, 4 * n))
        w[:, sl["q_d"]] = traj.q_rad
        w[:, sl["qdd_d"]] = traj.qdd_rad_s2
        if kind is not None and v is not None:
            col = sl["u_ilc" if kind == "control" else "r"]
            w[:v.shape[0], col] = v
        return w


def _disturbance_for(job: Job, settings: RunSettings) -> DisturbanceConfig:
    if job.noise:
        return settings.disturbance
    return dataclasses.replace(settings.disturbance, nonrepetitive_rms_nm=(0.0,) * settings.n_joints)


def _next_input(laws: Sequence[LearningLaw], v: FloatArray, e: FloatArray) -> FloatArray:
    """Per joint ``law.update`` on the whole record (offline; each joint has its own Q and L)."""
    return np.column_stack([law.update(v[:, i], e[:, i]) for i, law in enumerate(laws)])


def _check_divergence(result: JobResult, ratio: float, trial: int, e: FloatArray, dt_s: float) -> None:
    """Raise :class:`ILCDiverged` for the joint whose RMS grew most beyond ``ratio`` x its reference (the best
    previous trial; with the non-repetitive disturbance at least trial 0's, module docstring), or is not finite."""
    rms = np.asarray(result.rms_deg)
    best = rms[:-1].min(axis=0)
    ref = np.maximum(best, rms[0]) if result.job.noise else best
    growth = rms[-1] / np.maximum(ref, 1e-300)
    if np.any(growth > ratio) or not np.all(np.isfinite(rms[-1])):
        j = int(np.argmax(np.where(np.isfinite(growth), growth, np.inf)))
        k = int(np.nanargmax(np.abs(e[:, j])))
        what = "the larger of the best previous and trial 0's" if result.job.noise else "the best previous"
        raise ILCDiverged(f"ILC diverged: RMS error {rms[-1, j]:.4g} deg is {growth[j]:.3g} times {what} "
                          f"{ref[j]:.4g} deg (limit {ratio:g})", joint=j + 1, iteration=trial, time_s=k * dt_s)


def _save_trial(out: Path | None, result: JobResult, trial: int, arrays: dict[str, FloatArray]) -> None:
    if out is None:
        return
    path = out / result.job.subdir / f"trial_{trial:03d}.npz"
    write_npz(path, arrays)
    result.files.append(str(path))
    write_json(out / result.job.subdir / "progress.json",
               {"configuration": result.job.configuration, "noise": result.job.noise,
                "trials_completed": trial + 1, "rms_deg": result.rms_deg, "max_deg": result.max_deg,
                "files": [Path(f).name for f in result.files]})


def _log_folder(out: Path | None, job: Job) -> Path | None:
    """Where the job's trials go in the trial-log format (:mod:`ctilc_runtime.experiment.trial_log`)."""
    return None if out is None else out / job.subdir / "trials"


def _write_trial_meta(arm: Arm, job: Job, folder: Path | None) -> None:
    """meta.toml (format v2: the record of the law, controller and robot) + config.toml of the job's trial-log
    set (the run's configuration, exact)."""
    if folder is None:
        return
    from ctilc_runtime.experiment.trial_record import model_id, settings_record
    from ctilc_runtime.experiment.validation import coupling_matrix

    s, spec = arm.settings, SPECS[job.configuration]
    cfg = s.config.to_dict()
    if "plant.inertia_ratio" not in getattr(s.config, "explicit", frozenset()):   # else an override for analyze
        cfg.get("plant", {}).pop("inertia_ratio", None)
    if "robot" in cfg and "model" in cfg["robot"]:        # a model file by its absolute path: readable from anywhere
        cfg["robot"]["model"] = model_id(cfg["robot"]["model"])
    text = trial_log.toml_text(cfg)
    write_text(folder / "config.toml", text)
    related = {"noise_free": "../noise_free/trials", "reference": "../../ct_dob/trials"} if (spec.ilc and job.noise) \
        else None
    trial_log.write_meta(folder, dt_s=s.dt_s, joints=arm.robot.joint_names, kind=spec.ilc or "none", noise=job.noise,
                         name=job.configuration, config="config.toml", related=related,
                         record=settings_record(s, spec.ilc, laws=learning_laws(s, spec.ilc) if spec.ilc else (),
                                                dob=spec.dob, config_bytes=text.encode("utf-8")),
                         coupling=coupling_matrix(arm.robot.mj_model, arm.pin_nominal, arm.trajectory.q_rad[0]),
                         with_tau=True)


def _run_trials(arm: Arm, job: Job, out: Path | None, result: JobResult) -> None:
    s, spec = arm.settings, SPECS[job.configuration]
    laws = learning_laws(s, spec.ilc) if spec.ilc else None
    record = bool(spec.ilc) and not job.noise            # trial 0: the ltv model's operating point
    loop = arm.closed_loop(dob=spec.dob, recording=record)
    dist_cfg = _disturbance_for(job, s)
    snap = arm.settled(loop, dist_cfg)
    traj, n = arm.trajectory, arm.n_samples
    v = np.zeros((n - laws[0].advance, len(laws))) if laws else None
    result.inputs = [] if laws else None
    logs = _log_folder(out, job)
    _write_trial_meta(arm, job, logs)
    for j in range(job.n_trials):
        dist = disturbance_trial(dist_cfg, n_samples=n, dt_s=s.dt_s, trial=j)
        loop.restore(snap)
        if record and j == 0:
            loop.record_next()
        log = loop.run(arm.exogenous(spec.ilc, v), qd_d_rad_s=traj.qd_rad_s, tau_d_nm=dist.total_nm, iteration=j)
        if record and j == 0:
            result.operating_point = loop.take_recording()
        e = traj.q_rad - log.q_meas_rad
        rms, mx = error_metrics_deg(e)
        result.errors_rad.append(e)
        result.rms_deg.append(rms)
        result.max_deg.append(mx)
        arrays = {"time_s": traj.time_s, "q_d_rad": traj.q_rad, "q_rad": log.q_rad, "q_meas_rad": log.q_meas_rad,
                  "error_rad": e, "ctrl_nm": log.ctrl_nm, "tau_d_nm": dist.total_nm}
        if laws:
            result.inputs.append(v)
            arrays["ilc_input"] = v
        _save_trial(out, result, j, arrays)
        if logs is not None:
            trial_log.write_trial_csv(logs / f"trial_{j:03d}.csv", t_s=traj.time_s, joints=arm.robot.joint_names,
                                      q_d_rad=traj.q_rad, q_rad=log.q_meas_rad, v=v, tau_nm=log.ctrl_nm)
        if laws:
            if j >= 1:
                _check_divergence(result, s.divergence_ratio, j, e, s.dt_s)
            v = _next_input(laws, v, e)


def run_job(settings: RunSettings, job: Job, out: str | Path | None = None) -> JobResult:
    """Run one job in this process; a simulation failure is recorded, not raised (see
    :meth:`JobResult.raise_failure`), so that it crosses process boundaries intact."""
    if job.configuration not in SPECS:
        raise InvalidParameter(f"configuration: expected one of {list(SPECS)}, got {job.configuration!r}")
    result = JobResult(job)
    try:
        _run_trials(Arm(settings), job, None if out is None else Path(out), result)
    except SimulationDiverged as exc:
        result.failure = {"type": type(exc).__name__, "message": str(exc), "joint": exc.joint,
                          "iteration": exc.iteration, "time_s": exc.time_s}
    return result


def _pool_context() -> Any:
    # fork shares the already-imported modules (importing pinocchio + mujoco + scipy
    # costs ~2 s per spawned worker); fall back to the platform default elsewhere.
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("fork") if "fork" in methods else multiprocessing.get_context()


def run_jobs(settings: RunSettings, jobs: Sequence[Job], *, out: str | Path | None = None,
             workers: int = 1) -> list[JobResult]:
    """Run ``jobs`` (longest first on ``workers`` processes) and return results in job order."""
    if workers <= 1 or len(jobs) <= 1:
        return [run_job(settings, job, out) for job in jobs]
    order = sorted(range(len(jobs)), key=lambda i: -jobs[i].n_trials)
    from ilc_analysis.compute.parent_death import die_with_parent

    with ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=_pool_context(),
                             initializer=die_with_parent, initargs=(os.getpid(),)) as pool:
        futures = {i: pool.submit(run_job, settings, jobs[i], out) for i in order}
        return [futures[i].result() for i in range(len(jobs))]
