"""The closed loop linearized along a recorded trial: the blocks of :mod:`ilc_analysis.prediction.ltv`.

Operating point
    The trial the ILC perturbs: the noise-free trial 0 of an ILC job (no ILC
    input, the repetitive disturbance only), recorded by :class:`RecordingLoop`
    while it runs -- per period the MuJoCo integration state the physics step
    starts from (qpos, qvel, warm start, ctrl, qfrc_applied), the controller's
    q_m, qd_est and acc, and the state of the joints' friction constraints
    after the step.  Recording changes nothing in the trial (bit for bit,
    tests/test_ltv_prediction.py).

True plant (MuJoCo)
    ``mujoco.mjd_transitionFD`` (forward differences, ``eps``) at the state
    of period k gives the physics step's Jacobians A_s, B_s (friction
    constraint and noslip included, as the step computes them).  The control
    period is ``substeps`` physics steps with the command held, so
    Phi_k = A_s^substeps and Gamma_k = sum_i A_s^i B_s (``substeps="first"``:
    the Jacobian of the period's first step for all of them), or the product
    of the Jacobians of every step along the period (``substeps="each"``).

Nominal computed torque (Pinocchio)
    ``pinocchio.computeRNEADerivatives`` of the nominal model at the
    period's (q_m, qd_est, acc): d rnea0 / dq, / dqd and M0.  The nominal
    friction F0(q'_d) is a feed-forward of the desired velocity and has no
    deviation.

Where the Jacobians are evaluated
    They vary smoothly along the trajectory except where a joint's friction
    constraint changes state (slip <-> stick, a velocity reversal).  They are
    evaluated every ``decimation`` periods, at both sides of every change of
    the recorded friction states (and the period after it), and at the last
    period; in between, where the friction states do not change, they are
    interpolated linearly.  ``decimation=1`` evaluates every period; on the
    paper's arm 16 gives the same contractions to 1e-4 at a fifth of the
    cost (tests/test_ltv_prediction.py).

Linearization is not a certificate: where a joint sticks, the derivative of
a stick-slip constraint describes only perturbations too small to break it
loose.  The operator is used to predict the measured contraction, never to
certify convergence.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ilc_analysis.exceptions import InvalidParameter, InvalidType
from ilc_analysis.prediction.ltv import ControllerMatrices, LtvLoop, ltv_loop
from ilc_analysis.arguments import positive_float, positive_int

from ctilc_runtime.sim.controller import LinearLaw
from ctilc_runtime.sim.robot.model import RobotModel
from ctilc_runtime.sim.trial import ClosedLoop, PhaseLog

__all__ = ["OperatingPoint", "RecordingLoop", "PlantJacobians", "plant_jacobians", "controller_matrices",
           "linearize_trial", "SUBSTEP_MODES"]

FloatArray = NDArray[np.float64]

#: How the period map is composed from the physics steps' Jacobians (module docstring).
SUBSTEP_MODES = ("first", "each")
_STATE = mujoco.mjtState.mjSTATE_INTEGRATION


@dataclass(frozen=True, eq=False)
class OperatingPoint:
    """What :class:`RecordingLoop` recorded of one trial, per control period k.

    Attributes
    ----------
    mj_states : ndarray, shape (n, n_state)
        MuJoCo integration state the period's physics steps start from (ctrl and qfrc_applied set).
    q_m_rad, qd_est_rad_s, acc_rad_s2 : ndarray, shape (n, joints)
        The controller's measured position, velocity given to rnea and commanded acceleration.
    friction_states : ndarray of int8, shape (n, n_friction)
        ``efc_state`` of the joints' friction-loss constraints after the period.
    substeps : int
        Physics steps per control period.
    """

    mj_states: FloatArray
    q_m_rad: FloatArray
    qd_est_rad_s: FloatArray
    acc_rad_s2: FloatArray
    friction_states: NDArray[np.int8]
    substeps: int

    @property
    def n_samples(self) -> int:
        """Periods recorded."""
        return int(self.mj_states.shape[0])


def _friction_rows(m: mujoco.MjModel) -> int:
    """Number of dof friction-loss constraints; with no equality constraints they are the first efc rows."""
    return int(np.count_nonzero(np.asarray(m.dof_frictionloss) > 0)) if m.neq == 0 and m.ntendon == 0 else 0


class RecordingLoop(ClosedLoop):
    """A :class:`~ctilc_runtime.sim.trial.ClosedLoop` that can record the operating point of its next run.

    Arm with :meth:`record_next`; the next :meth:`run` records every period
    (:class:`OperatingPoint`), :meth:`take_recording` returns it.  Runs
    without a recording are the parent's inner loop, untouched.
    """

    _rec: dict | None = None
    _recorded: OperatingPoint | None = None

    def record_next(self) -> None:
        """Record the periods of the next :meth:`run` (its length is known only then)."""
        self._rec = {}

    def take_recording(self) -> OperatingPoint:
        """The recording of the last armed run."""
        if self._recorded is None:
            raise InvalidParameter("record_next: expected a recorded run before take_recording, got none")
        out, self._recorded = self._recorded, None
        return out

    def run(self, w: FloatArray, **kwargs: object) -> PhaseLog:
        """:meth:`ClosedLoop.run` (the same keyword-only arguments), recording when armed."""
        if self._rec is None:
            return super().run(w, **kwargs)
        m, n, nj = self.robot.mj_model, int(np.shape(w)[0]), self.law.n_joints
        nf = _friction_rows(m)
        self._rec = {"states": np.zeros((n, mujoco.mj_stateSize(m, _STATE))), "q_m": np.zeros((n, nj)),
                     "qd": np.zeros((n, nj)), "acc": np.zeros((n, nj)), "fric": np.zeros((n, nf), np.int8)}
        try:
            log = super().run(w, **kwargs)
            r = self._rec
            self._recorded = OperatingPoint(r["states"], r["q_m"], r["qd"], r["acc"], r["fric"], self.substeps)
        finally:
            self._rec = None
        return log

    def _periods(self, start: int, stop: int, tau_d: FloatArray) -> None:
        if self._rec is None:
            return super()._periods(start, stop, tau_d)
        # the parent's inner loop (tests check bit-for-bit equality) with the recording added
        m, d, nsub = self.robot.mj_model, self.mj_data, self.substeps
        qpos, ctrl, qfrc = d.qpos, d.ctrl, d.qfrc_applied
        z, y, s_mat, ff, f0 = self._z, self._y, self.law.s, self._ff, self._f0
        ns = self.law.n_state
        z_state, y_state, q_m = z[:ns], y[:ns], z[self.law.qm_slice]
        acc, qd_est = y[self.law.acc_slice], y[self.law.qd_slice]
        res, inv_gear = self.resolution_rad, self._inv_gear
        cmd, q_log, delay = self._cmd, self._q_log, self.delay
        model, data = self.pin_nominal, self._pin_data
        rec = self._rec
        states, r_qm, r_qd, r_acc, fric = rec["states"], rec["q_m"], rec["qd"], rec["acc"], rec["fric"]
        nf = fric.shape[1]
        for k in range(start, stop):
            q_log[k] = qpos
            np.divide(qpos, res, out=q_m)
            np.rint(q_m, out=q_m)
            np.multiply(q_m, res, out=q_m)
            np.dot(s_mat, z, out=y)
            np.add(y, ff[k], out=y)
            c = cmd[delay + k]
            np.multiply(pin.rnea(model, data, q_m, qd_est, acc), inv_gear, out=c)
            np.add(c, f0[k], out=c)
            ctrl[:] = cmd[k]
            qfrc[:] = tau_d[k]
            r_qm[k], r_qd[k], r_acc[k] = q_m, qd_est, acc
            mujoco.mj_getState(m, d, states[k], _STATE)
            z_state[:] = y_state
            mujoco.mj_step(m, d, nsub)
            if nf:
                fric[k] = d.efc_state[:nf]


@dataclass(frozen=True, eq=False)
class PlantJacobians:
    """Per-period Jacobians of the true plant and the nominal computed torque (module docstring).

    Attributes
    ----------
    phi : ndarray, shape (n, 2 nj, 2 nj)
    gamma : ndarray, shape (n, 2 nj, nj)
        Per motor torque (N m).
    m0, dtau_dq, dtau_dv : ndarray, shape (n, nj, nj)
    evaluated : ndarray of int
        The periods where they were evaluated (the others interpolated).
    """

    phi: FloatArray
    gamma: FloatArray
    m0: FloatArray
    dtau_dq: FloatArray
    dtau_dv: FloatArray
    evaluated: NDArray[np.int_]


def _schedule(friction_states: NDArray[np.int8], decimation: int) -> NDArray[np.int_]:
    """Periods to evaluate: every ``decimation``-th, both sides of every friction-state change, the last."""
    n = friction_states.shape[0]
    ks = set(range(0, n, decimation)) | {n - 1}
    if friction_states.shape[1]:
        change = np.flatnonzero(np.any(friction_states[1:] != friction_states[:-1], axis=1)) + 1
        for c in change:
            ks.update((int(c) - 1, int(c), min(int(c) + 1, n - 1)))
    return np.array(sorted(ks), dtype=np.int_)


def _interpolate(values: FloatArray, ks: NDArray[np.int_], n: int) -> FloatArray:
    """Linear interpolation over periods 0..n-1 of ``values`` known at the sorted periods ``ks``."""
    if ks.size == 1:
        return np.repeat(values, n, axis=0)
    k = np.arange(n)
    left = np.clip(np.searchsorted(ks, k, side="right") - 1, 0, ks.size - 2)
    w = ((k - ks[left]) / (ks[left + 1] - ks[left])).reshape((n,) + (1,) * (values.ndim - 1))
    return (1.0 - w) * values[left] + w * values[left + 1]


def _period_map(m: mujoco.MjModel, d: mujoco.MjData, state: FloatArray, substeps: int, mode: str, eps: float,
                work: tuple[FloatArray, FloatArray]) -> tuple[FloatArray, FloatArray]:
    a_s, b_s = work
    mujoco.mj_setState(m, d, state, _STATE)
    nx = a_s.shape[0]
    phi, gamma = np.eye(nx), np.zeros_like(b_s)
    for i in range(substeps):
        if mode == "each" or i == 0:
            mujoco.mjd_transitionFD(m, d, eps, False, a_s, b_s, None, None)
        phi, gamma = a_s @ phi, a_s @ gamma + b_s
        if mode == "each" and i < substeps - 1:
            mujoco.mj_step(m, d)
    return phi, gamma


def plant_jacobians(robot: RobotModel, pin_nominal: pin.Model, op: OperatingPoint, *, decimation: int = 16,
                    substeps: str = "first", eps: float = 1e-6) -> PlantJacobians:
    """The per-period Jacobians along ``op`` (module docstring).

    Parameters
    ----------
    robot : RobotModel
        The true plant the trial ran on (payload and friction as in the trial).
    pin_nominal : pinocchio.Model
        The controller's nominal model.
    op : OperatingPoint
    decimation : int, keyword-only
        Evaluate every ``decimation`` periods (and at friction-state changes).
    substeps : {"first", "each"}, keyword-only
    eps : float, keyword-only
        Finite-difference step of ``mjd_transitionFD`` (rad, rad/s, N m).
    """
    if not isinstance(robot, RobotModel):
        raise InvalidType(f"robot: expected RobotModel, got {type(robot).__name__}")
    if substeps not in SUBSTEP_MODES:
        raise InvalidParameter(f"substeps: expected one of {SUBSTEP_MODES}, got {substeps!r}")
    decimation, eps = positive_int("decimation", decimation), positive_float("eps", eps)
    m = robot.mj_model
    nj, nx = robot.n_joints, 2 * m.nv + m.na
    if m.nv != nj or m.na != 0 or m.nu != nj:
        raise InvalidParameter(f"robot: expected {nj} dofs and motors and no actuator states, got nv = {m.nv}, "
                               f"nu = {m.nu}, na = {m.na}")
    n = op.n_samples
    ks = _schedule(op.friction_states, decimation)
    d, work = mujoco.MjData(m), (np.zeros((nx, nx)), np.zeros((nx, nj)))
    phi, gamma = np.empty((ks.size, nx, nx)), np.empty((ks.size, nx, nj))
    pd_ = pin_nominal.createData()
    m0, dq, dv = (np.empty((ks.size, nj, nj)) for _ in range(3))
    for i, k in enumerate(ks):
        phi[i], gamma[i] = _period_map(m, d, op.mj_states[k], op.substeps, substeps, eps, work)
        r_q, r_v, r_a = pin.computeRNEADerivatives(pin_nominal, pd_, op.q_m_rad[k], op.qd_est_rad_s[k],
                                                   op.acc_rad_s2[k])
        dq[i], dv[i], m0[i] = r_q, r_v, np.triu(r_a) + np.triu(r_a, 1).T
    return PlantJacobians(*(_interpolate(x, ks, n) for x in (phi, gamma, m0, dq, dv)), evaluated=ks)


def controller_matrices(law: LinearLaw, kind: str) -> ControllerMatrices:
    """The controller's own S and the G columns of the ILC input of ``kind`` (u_ILC or r)."""
    if kind not in ("control", "command"):
        raise InvalidParameter(f"kind: expected 'control' or 'command', got {kind!r}")
    col = law.w_slices["u_ilc" if kind == "control" else "r"]
    return ControllerMatrices(s=law.s, g_v=law.g[:, col], n_state=law.n_state, acc=law.acc_slice, qd=law.qd_slice,
                              delay_samples=law.settings.delay_samples)


def linearize_trial(robot: RobotModel, pin_nominal: pin.Model, law: LinearLaw, op: OperatingPoint, *,
                    kinds: tuple[str, ...] = ("control", "command"), decimation: int = 16,
                    substeps: str = "first") -> dict[str, LtvLoop]:
    """The :class:`~ilc_analysis.prediction.ltv.LtvLoop` of each ILC type along ``op`` (one set of Jacobians).

    Examples
    --------
    See tests/test_ltv_prediction.py (a short recorded trial of the paper's arm).
    """
    jac = plant_jacobians(robot, pin_nominal, op, decimation=decimation, substeps=substeps)
    gear = np.asarray(robot.gear_ratios, dtype=np.float64)
    return {k: ltv_loop(phi=jac.phi, gamma=jac.gamma, m0=jac.m0, dtau_dq=jac.dtau_dq, dtau_dv=jac.dtau_dv,
                        gear=gear, controller=controller_matrices(law, k), kind=k) for k in kinds}
