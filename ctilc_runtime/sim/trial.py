"""The controller closed around the MuJoCo arm: sensors, CT, torque hold, delay, physics.

:class:`ClosedLoop` is the runtime's workspace: every array it touches in
the control loop is allocated at construction, and one control period is

1. sample ``qpos`` (log it) and quantize it to whole encoder counts
   (17-bit encoders on the motor shaft, :mod:`ctilc_runtime.sim.sensors`);
2. ``y = S z + (G w)[k]``: PD, DOB, velocity difference and the ILC
   feed-forward of :mod:`ctilc_runtime.sim.controller` (one product, one add);
3. ``tau = rnea0(q_m, qd_est, acc)`` on the nominal Pinocchio model, plus
   the nominal friction F0(q'_d) precomputed for the trial;
4. motor torque ``tau / N`` stored as the command of period k; the command
   of period ``k - delay`` is written to ``ctrl`` and held by MuJoCo for the
   whole period (ZOH), with the external disturbance in ``qfrc_applied``;
5. ``mj_step(m, d, nstep=substeps)``: the physics step divides the control
   period exactly (checked at construction).

Failures are checked every ``check_every`` periods on the logs, so the
inner loop stays a few numpy calls: MuJoCo warnings (a NaN/inf in qacc
makes MuJoCo reset the state and count a warning), a non-finite position
and a commanded motor torque beyond the actuator's peak (MuJoCo would clamp
it silently).  Each raises :class:`~ilc_analysis.exceptions.SimulationDiverged`
naming the joint, the iteration and the time of the first bad sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ilc_analysis.exceptions import InvalidParameter, InvalidType, SimulationDiverged
from ilc_analysis.paper import ENCODER_BITS
from ilc_analysis.arguments import positive_int

from ctilc_runtime.sim import mj_warnings
from ctilc_runtime.sim.controller import LinearLaw
from ctilc_runtime.sim.robot.mismatch import NominalFriction
from ctilc_runtime.sim.robot.model import RobotModel, substeps_for
from ctilc_runtime.sim.sensors import encoder_resolution_rad, quantize

mj_warnings.install()      # count MuJoCo warnings instead of printing one line per physics step

__all__ = ["PhaseLog", "LoopState", "ClosedLoop", "WARNING_NAMES"]

FloatArray = NDArray[np.float64]

#: MuJoCo warning names by index (mjtWarning order).
WARNING_NAMES: tuple[str, ...] = tuple(
    mujoco.mjtWarning(i).name for i in range(int(mujoco.mjtWarning.mjNWARNING)))
#: Warnings whose ``lastinfo`` is a dof / actuator index (engine_forward.c, mj_check*).
_INDEXED_WARNINGS = frozenset({"mjWARN_BADQPOS", "mjWARN_BADQVEL", "mjWARN_BADQACC", "mjWARN_BADCTRL"})


@dataclass(frozen=True, eq=False)
class PhaseLog:
    """What one run segment recorded, sample k at the start of period k.

    Attributes
    ----------
    q_rad : ndarray, shape (n, 6)
        True joint positions sampled by the controller (rad).
    q_meas_rad : ndarray, shape (n, 6)
        The same, quantized to encoder counts (rad): what the controller used.
    ctrl_nm : ndarray, shape (n, 6)
        Motor torque commanded in period k (N m, motor side; joint torque is
        N times this); applied in period k + delay.
    """

    q_rad: FloatArray
    q_meas_rad: FloatArray
    ctrl_nm: FloatArray


@dataclass(frozen=True, eq=False)
class LoopState:
    """A snapshot of the closed loop: MuJoCo integration state, controller state, pending commands."""

    mj_state: FloatArray
    controller_state: FloatArray
    pending_ctrl: FloatArray


class ClosedLoop:
    """The controller of :mod:`ctilc_runtime.sim.controller` driving the MuJoCo arm.

    Parameters
    ----------
    robot : RobotModel
        True plant (MuJoCo model, payload already applied) and drive data.
    law : LinearLaw
        Linear part of the controller (PD, DOB, velocity, delay in its settings).
    pin_nominal : pinocchio.Model
        Nominal model for M0, C0, G0 (see ``nominal_pin_model``).
    friction : NominalFriction
        Nominal friction F0, evaluated at the desired velocity.
    max_samples : int, keyword-only
        Longest segment that :meth:`run` will be asked for (buffers).
    encoder_bits : int, keyword-only
        Bits per motor revolution (17).
    check_every : int, keyword-only
        Periods between failure checks (100: 0.1 s at 1 ms).
    """

    def __init__(self, robot: RobotModel, law: LinearLaw, *, pin_nominal: pin.Model,
                 friction: NominalFriction, max_samples: int, encoder_bits: int = ENCODER_BITS,
                 check_every: int = 100) -> None:
        if not isinstance(robot, RobotModel):
            raise InvalidType(f"robot: expected RobotModel, got {type(robot).__name__}")
        if not isinstance(law, LinearLaw):
            raise InvalidType(f"law: expected LinearLaw, got {type(law).__name__}")
        if not isinstance(friction, NominalFriction):
            raise InvalidType(f"friction: expected NominalFriction, got {type(friction).__name__}")
        if law.n_joints != robot.n_joints:
            raise InvalidParameter(f"law: expected a controller for the {robot.n_joints} joints of {robot.source}, "
                                   f"got {law.n_joints} joints")
        self.robot, self.law, self.friction = robot, law, friction
        self.dt_s = law.settings.dt_s
        self.substeps = substeps_for(self.dt_s, robot.timestep_s)
        self.delay = law.settings.delay_samples
        self.max_samples = positive_int("max_samples", max_samples)
        self.check_every = positive_int("check_every", check_every)
        self.resolution_rad = encoder_resolution_rad(robot.gear_ratios, bits=encoder_bits)
        self._inv_gear = 1.0 / np.asarray(robot.gear_ratios)
        self._ctrl_limit = np.asarray(robot.motor_torque_limit_nm)
        self.pin_nominal = pin_nominal
        self._pin_data = pin_nominal.createData()
        self.mj_data = mujoco.MjData(robot.mj_model)
        self._state_kind = mujoco.mjtState.mjSTATE_INTEGRATION
        n = self.max_samples
        self._z = np.zeros(law.n_z)
        self._y = np.zeros(law.n_y)
        self._ff = np.zeros((n, law.n_y))
        nj = law.n_joints
        self._f0 = np.zeros((n, nj))
        self._q_log = np.zeros((n, nj))
        self._cmd = np.zeros((self.delay + n, nj))

    # ----------------------------------------------------------- state
    def reset(self, q0_rad: FloatArray) -> None:
        """Arm at rest at ``q0_rad`` (rad); controller at rest; pending commands = gravity compensation."""
        q0 = np.asarray(q0_rad, dtype=np.float64)
        if q0.shape != (self.law.n_joints,):
            raise InvalidParameter(f"q0_rad: expected {self.law.n_joints} values, got shape {q0.shape}")
        d = self.mj_data
        mujoco.mj_resetData(self.robot.mj_model, d)
        d.qpos[:] = q0
        d.qvel[:] = 0.0
        mujoco.mj_forward(self.robot.mj_model, d)
        q_m = quantize(q0, self.resolution_rad)
        self._z[:self.law.n_state] = self.law.initial_state(q0, q_m)
        zeros = np.zeros(self.law.n_joints)
        gravity = pin.rnea(self.pin_nominal, self._pin_data, q_m, zeros, zeros)
        self._cmd[:self.delay] = gravity * self._inv_gear

    def snapshot(self) -> LoopState:
        """Copy of everything the next period depends on."""
        m, d = self.robot.mj_model, self.mj_data
        state = np.empty(mujoco.mj_stateSize(m, self._state_kind))
        mujoco.mj_getState(m, d, state, self._state_kind)
        return LoopState(state, self._z[:self.law.n_state].copy(), self._cmd[:self.delay].copy())

    def restore(self, snap: LoopState) -> None:
        """Return exactly to a :meth:`snapshot` (trials then start from the same state)."""
        if not isinstance(snap, LoopState):
            raise InvalidType(f"snap: expected LoopState, got {type(snap).__name__}")
        mujoco.mj_setState(self.robot.mj_model, self.mj_data, snap.mj_state, self._state_kind)
        self._z[:self.law.n_state] = snap.controller_state
        self._cmd[:self.delay] = snap.pending_ctrl

    # ------------------------------------------------------------- run
    def run(self, w: FloatArray, *, qd_d_rad_s: FloatArray, tau_d_nm: FloatArray,
            iteration: int | None = None, t0_s: float = 0.0) -> PhaseLog:
        """Run ``len(w)`` control periods from the current state.

        Parameters
        ----------
        w : ndarray, shape (n, 24)
            Exogenous signals per period ``[q_d, r, u_ILC, q''_d]`` (rad, rad,
            rad/s^2, rad/s^2); see :data:`ctilc_runtime.sim.controller.EXOGENOUS`.
        qd_d_rad_s : ndarray, shape (n, 6), keyword-only
            Desired velocity (rad/s), for F0(q'_d).
        tau_d_nm : ndarray, shape (n, 6), keyword-only
            External joint disturbance held over each period (N m).
        iteration : int, keyword-only, optional
            Trial index, for error messages.
        t0_s : float, keyword-only
            Time of the first sample, for error messages (s).

        Returns
        -------
        PhaseLog
            Copies of the logs of this segment.

        Raises
        ------
        SimulationDiverged
            On a MuJoCo warning, a non-finite position or torque saturation.
        """
        n = self._check_inputs(w, qd_d_rad_s, tau_d_nm)
        self.law.feedforward(w, out=self._ff[:n])
        self.friction.torque_nm(qd_d_rad_s, out=self._f0[:n])
        self._f0[:n] *= self._inv_gear
        baseline = np.array(self.mj_data.warning.number)
        for start in range(0, n, self.check_every):
            stop = min(n, start + self.check_every)
            self._periods(start, stop, np.asarray(tau_d_nm))
            self._check(start, stop, baseline, iteration, t0_s)
        cmd = self._cmd[self.delay:self.delay + n].copy()
        q = self._q_log[:n].copy()
        if self.delay:
            self._cmd[:self.delay] = self._cmd[n:n + self.delay]
        return PhaseLog(q_rad=q, q_meas_rad=quantize(q, self.resolution_rad), ctrl_nm=cmd)

    def _check_inputs(self, w: FloatArray, qd: FloatArray, tau_d: FloatArray) -> int:
        n = int(np.shape(w)[0])
        if not 1 <= n <= self.max_samples:
            raise InvalidParameter(f"w: expected 1 to {self.max_samples} periods, got {n}")
        for name, arr, width in (("w", w, self.law.g.shape[1]), ("qd_d_rad_s", qd, self.law.n_joints),
                                 ("tau_d_nm", tau_d, self.law.n_joints)):
            if np.shape(arr) != (n, width):
                raise InvalidParameter(f"{name}: expected shape ({n}, {width}), got {np.shape(arr)}")
        return n

    def _periods(self, start: int, stop: int, tau_d: FloatArray) -> None:
        """The inner loop: periods start..stop-1 (no allocation in our code)."""
        m, d, nsub = self.robot.mj_model, self.mj_data, self.substeps
        qpos, ctrl, qfrc = d.qpos, d.ctrl, d.qfrc_applied
        z, y, s_mat, ff, f0 = self._z, self._y, self.law.s, self._ff, self._f0
        ns = self.law.n_state
        z_state, y_state, q_m = z[:ns], y[:ns], z[self.law.qm_slice]
        acc, qd_est = y[self.law.acc_slice], y[self.law.qd_slice]
        res, inv_gear = self.resolution_rad, self._inv_gear
        cmd, q_log, delay = self._cmd, self._q_log, self.delay
        model, data = self.pin_nominal, self._pin_data
        multiply, divide, add, rint, dot = np.multiply, np.divide, np.add, np.rint, np.dot
        rnea, step = pin.rnea, mujoco.mj_step
        for k in range(start, stop):
            q_log[k] = qpos
            divide(qpos, res, out=q_m)                    # sensors.quantize, inlined
            rint(q_m, out=q_m)
            multiply(q_m, res, out=q_m)
            dot(s_mat, z, out=y)
            add(y, ff[k], out=y)
            c = cmd[delay + k]
            multiply(rnea(model, data, q_m, qd_est, acc), inv_gear, out=c)
            add(c, f0[k], out=c)
            ctrl[:] = cmd[k]
            qfrc[:] = tau_d[k]
            z_state[:] = y_state
            step(m, d, nsub)

    def _check(self, start: int, stop: int, baseline: NDArray[np.int_], iteration: int | None,
               t0_s: float) -> None:
        d = self.mj_data
        time_of = lambda k: t0_s + k * self.dt_s  # noqa: E731
        new = np.array(d.warning.number) - baseline
        if np.any(new > 0):
            idx = int(np.flatnonzero(new > 0)[0])
            name = WARNING_NAMES[idx]
            joint = int(d.warning[idx].lastinfo) + 1 if name in _INDEXED_WARNINGS else None
            raise SimulationDiverged(f"MuJoCo warning {name} (state reset by MuJoCo) between "
                                     f"t = {time_of(start):.4f} s and t = {time_of(stop):.4f} s",
                                     joint=joint, iteration=iteration, time_s=time_of(stop))
        q = self._q_log[start:stop]
        bad = ~np.isfinite(q)
        if bad.any():
            k, j = np.argwhere(bad)[0]
            raise SimulationDiverged("non-finite joint position", joint=int(j) + 1, iteration=iteration,
                                     time_s=time_of(start + int(k)))
        cmd = self._cmd[self.delay + start:self.delay + stop]
        over = ~(np.abs(cmd) <= self._ctrl_limit)                 # NaN counts as over
        if over.any():
            k = int(np.flatnonzero(over.any(axis=1))[0])          # first bad period; blame the worst joint
            load = np.where(np.isfinite(cmd[k]), np.abs(cmd[k]) / self._ctrl_limit, np.inf)
            j = int(np.argmax(load))
            raise SimulationDiverged(f"torque saturation: motor torque {cmd[k, j]:.4g} N m beyond the peak "
                                     f"{self._ctrl_limit[j]:g} N m", joint=int(j) + 1, iteration=iteration,
                                     time_s=time_of(start + int(k)))
