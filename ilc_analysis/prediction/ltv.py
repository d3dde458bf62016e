"""The lifted trial-to-trial operator of the whole arm, linearized along a trial (model ``ltv``).

The closed loop the simulator runs is, per control period k (T seconds):

1. sample the joint positions q[k] (the controller's q_m; quantization is
   not linearized);
2. the linear controller ``y = S z + G w`` of
   :mod:`ctilc_runtime.sim.controller` with ``z = [s; q_m]``: PD, DOB,
   velocity difference, the ILC input v in its block of w;
3. computed torque on the nominal model ``tau = rnea0(q_m, qd_est, acc)``;
4. the motor command tau / N applied ``delay`` periods later and held over
   the period (ZOH);
5. the true plant's period map (MuJoCo, friction constraint included).

Linearized along a recorded trial (the operating point), the deviations
obey, exactly to first order,

    y_k       = S_s s_k + S_q dq_k + G_v v_k                    (controller)
    dtau_k    = M0_k acc(y_k) + R_v,k qd_est(y_k) + R_q,k dq_k  (d rnea0 / d(q, qd, a))
    dcmd_k    = N^-1 dtau_k
    dp_{k+1}  = Phi_k dp_k + Gamma_k dcmd_{k-delay}             (d x_{k+1} / d(x_k, ctrl_k))
    s_{k+1}   = y_k[:n_state]

with dp = [dq; dqd] the plant state, s the controller state, and the
tracking error's deviation ``dq~_k = -dq_k`` (q_d is fixed).  Stacking
``x = [dp; pending commands; s]`` gives ``x_{k+1} = A_k x_k + B_k v_k``,
``dq~_k = C x_k``, x_0 = 0 (every trial starts from the same settled
state): a causal LTV system whose lifted matrix (n_out * joints by
n_in * joints, block lower triangular, not Toeplitz) is :math:`P` of the
trial-to-trial recursion ``e^{j+1} - e^j = P (v^{j+1} - v^j)``.

:class:`LtvLoop` applies that matrix without forming it: one block
recursion over time per application (``apply``), O(n nx^2) operations;
the dense matrix is built only by :meth:`LtvLoop.lifted_matrix` for tests.
The law's L and Q act on the output as they do on the arm
(``LearningLaw.update``), so the contraction predicted by this model is
``||P M v^1|| / ||P v^1||`` with ``M v = Q (v - L P v)``, computed by the
same functions as for the LTI models (they need only ``apply``).

References
----------
Bristow, Tharayil and Alleyne, "A survey of iterative learning control",
IEEE Control Systems Magazine 26(3), 2006 (lifted-system framework, LTV
plants).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ilc_analysis.exceptions import InvalidParameter

__all__ = ["ControllerMatrices", "LtvLoop", "ltv_loop"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class ControllerMatrices:
    """The linear controller ``y = S z + G_v v`` as the simulator runs it (one ILC input block).

    Attributes
    ----------
    s : ndarray, shape (n_y, n_state + n_joints)
        Map from ``z = [state; q_m]`` to ``y = [state_next; acc; qd_est]``.
    g_v : ndarray, shape (n_y, n_joints)
        Columns of G for the ILC input v (u_ILC in rad/s^2 or r in rad).
    n_state : int
        Controller states (``z[:n_state]``).
    acc : slice
        Rows of y holding the commanded acceleration (rad/s^2).
    qd : slice
        Rows of y holding the velocity given to rnea (rad/s).
    delay_samples : int
        Periods between computing a command and applying it.
    """

    s: FloatArray
    g_v: FloatArray
    n_state: int
    acc: slice
    qd: slice
    delay_samples: int

    @property
    def n_joints(self) -> int:
        """Number of joints."""
        return int(self.g_v.shape[1])


@dataclass(frozen=True, eq=False)
class LtvLoop:
    """The closed loop linearized along a trial: ``x_{k+1} = A_k x_k + B_k v_k``, ``dq~_k = c x_k``.

    The state is ordered ``x = [dq; dqd | pending commands, newest first | controller state]``;
    only its first ``r`` rows (the plant and the newest command) have time-varying
    dynamics, so A_k and B_k are stored as their varying rows per period and
    their constant rows once (a fifth of the memory of the dense sequence).

    Attributes
    ----------
    a_var : ndarray, shape (n, r, nx)
    b_var : ndarray, shape (n, r, n_joints)
        The varying rows of A_k and B_k (v = u_ILC in rad/s^2 or r in rad).
    a_const : ndarray, shape (nx - r, nx)
    b_const : ndarray, shape (nx - r, n_joints)
        The constant rows.
    c : ndarray, shape (n_joints, nx)
        Output map to the tracking-error deviation (rad).
    kind : str
        ``"control"`` or ``"command"``.
    """

    a_var: FloatArray
    b_var: FloatArray
    a_const: FloatArray
    b_const: FloatArray
    c: FloatArray
    kind: str

    @property
    def n_samples(self) -> int:
        """Periods the linearization covers (the longest output record)."""
        return int(self.a_var.shape[0])

    def a(self, k: int) -> FloatArray:
        """The dense A_k (tests)."""
        return np.vstack([self.a_var[k], self.a_const])

    def b(self, k: int) -> FloatArray:
        """The dense B_k (tests)."""
        return np.vstack([self.b_var[k], self.b_const])

    def apply(self, v: FloatArray, n_out: int) -> FloatArray:
        """dq~ (n_out, joints) for the input v (n_in, joints) or a batch (n_in, joints, m); x_0 = 0.

        Parameters
        ----------
        v : ndarray, shape (n_in, n_joints) or (n_in, n_joints, m)
            ILC input deviation per period (zero past its end).
        n_out : int
            Output samples (at most :attr:`n_samples`).

        Returns
        -------
        ndarray, shape (n_out, n_joints) or (n_out, n_joints, m)
            Tracking-error deviation (rad).
        """
        v = np.asarray(v, dtype=np.float64)
        nj = self.b_var.shape[2]
        vb = v[:, :, None] if v.ndim == 2 else v
        if vb.ndim != 3 or vb.shape[1] != nj:
            raise InvalidParameter(f"v: expected shape (n, {nj}) or (n, {nj}, m), got {v.shape}")
        if not 0 < n_out <= self.n_samples or vb.shape[0] > self.n_samples:
            raise InvalidParameter(f"n_out: expected 1 to {self.n_samples} samples (and an input no longer), "
                                   f"got n_out = {n_out}, input {vb.shape[0]}")
        n_in, r, m = min(vb.shape[0], n_out - 1), self.a_var.shape[1], vb.shape[2]
        drive_var = np.einsum("kij,kjm->kim", self.b_var[:n_in], vb[:n_in], optimize=False)
        drive_const = np.einsum("ij,kjm->kim", self.b_const, vb[:n_in], optimize=False)
        states = np.zeros((n_out, self.a_var.shape[2], m))
        a_var, a_const, dot = self.a_var, self.a_const, np.dot
        for k in range(n_out - 1):
            x, nxt = states[k], states[k + 1]
            dot(a_var[k], x, out=nxt[:r])
            dot(a_const, x, out=nxt[r:])
            if k < n_in:
                nxt[:r] += drive_var[k]
                nxt[r:] += drive_const[k]
        out = np.einsum("ij,kjm->kim", self.c, states, optimize=False)
        return out[:, :, 0] if v.ndim == 2 else out

    def lifted_matrix(self, n: int) -> FloatArray:
        """The dense lifted matrix (n * joints, n * joints), rows/columns ordered (sample, joint); tests only."""
        if not 0 < n <= min(self.n_samples, 400):
            raise InvalidParameter(f"n: expected 1 to {min(self.n_samples, 400)} samples for a dense matrix, got {n}")
        nj = self.b_var.shape[2]
        eye = np.eye(n * nj).reshape(n, nj, n * nj)
        return self.apply(eye, n).reshape(n * nj, n * nj)


def _check_shapes(phi: FloatArray, gamma: FloatArray, m0: FloatArray, dtau_dq: FloatArray, dtau_dv: FloatArray,
                  gear: FloatArray, ctrl: ControllerMatrices) -> int:
    n, nx = phi.shape[0], phi.shape[1]
    nj = ctrl.n_joints
    expect = {"phi": (phi, (n, nx, nx)), "gamma": (gamma, (n, nx, nj)), "m0": (m0, (n, nj, nj)),
              "dtau_dq": (dtau_dq, (n, nj, nj)), "dtau_dv": (dtau_dv, (n, nj, nj)), "gear": (gear, (nj,))}
    for name, (arr, shape) in expect.items():
        if arr.shape != shape:
            raise InvalidParameter(f"{name}: expected shape {shape}, got {arr.shape}")
    if nx != 2 * nj:
        raise InvalidParameter(f"phi: expected the plant state [dq; dqd] of {nj} joints ({2 * nj} states), got {nx}")
    if ctrl.s.shape[1] != ctrl.n_state + nj:
        raise InvalidParameter(f"ctrl.s: expected {ctrl.n_state + nj} columns, got {ctrl.s.shape[1]}")
    return nj


def _stacked_gemm(stack: FloatArray, right: FloatArray) -> FloatArray:
    """``stack[k] @ right`` for every k as one matrix product (n, i, j) x (j, l) -> (n, i, l)."""
    n, i, j = stack.shape
    return (stack.reshape(n * i, j) @ right).reshape(n, i, right.shape[1])


def ltv_loop(*, phi: Any, gamma: Any, m0: Any, dtau_dq: Any, dtau_dv: Any, gear: Any,
             controller: ControllerMatrices, kind: str) -> LtvLoop:
    """Assemble the closed-loop :class:`LtvLoop` (module docstring) from its per-period blocks.

    Parameters
    ----------
    phi : ndarray, shape (n, 2 nj, 2 nj), keyword-only
        d[q; qd]_{k+1} / d[q; qd]_k of the true plant over period k (rad, rad/s).
    gamma : ndarray, shape (n, 2 nj, nj), keyword-only
        d[q; qd]_{k+1} / d ctrl_k (motor torque held over the period, N m).
    m0, dtau_dq, dtau_dv : ndarray, shape (n, nj, nj), keyword-only
        d rnea0 / d(acc, q, qd) of the nominal model at period k (N m per rad/s^2, rad, rad/s).
    gear : ndarray, shape (nj,), keyword-only
        Joint torque = gear * motor torque.
    controller : ControllerMatrices, keyword-only
    kind : {"control", "command"}, keyword-only

    Returns
    -------
    LtvLoop
    """
    if kind not in ("control", "command"):
        raise InvalidParameter(f"kind: expected 'control' or 'command', got {kind!r}")
    arrs = [np.asarray(x, dtype=np.float64) for x in (phi, gamma, m0, dtau_dq, dtau_dv, gear)]
    phi, gamma, m0, dtau_dq, dtau_dv, gear = arrs
    nj = _check_shapes(phi, gamma, m0, dtau_dq, dtau_dv, gear, controller)
    n, ns, d = phi.shape[0], controller.n_state, controller.delay_samples
    s_s, s_q, g_v = controller.s[:, :ns], controller.s[:, ns:], controller.g_v
    acc, qd = controller.acc, controller.qd
    # dcmd = N^-1 (M0 acc(y) + R_v qd_est(y) + R_q dq),  y = S_s s + S_q dq + G_v v
    right = np.hstack([s_s[acc], s_q[acc], g_v[acc]]), np.hstack([s_s[qd], s_q[qd], g_v[qd]])
    k_all = _stacked_gemm(m0, right[0]) + _stacked_gemm(dtau_dv, right[1])      # (n, nj, ns + 2 nj)
    k_all[:, :, ns:ns + nj] += dtau_dq
    k_all *= (1.0 / gear)[None, :, None]
    # x = [dq; dqd | pending commands, newest first | controller state]
    nx, r = 2 * nj + nj * d + ns, 2 * nj + nj * min(d, 1)
    p, q_, s_ = slice(0, 2 * nj), slice(0, nj), slice(2 * nj + nj * d, nx)
    a_var, b_var = np.zeros((n, r, nx)), np.zeros((n, r, nj))
    a_const, b_const = np.zeros((nx - r, nx)), np.zeros((nx - r, nj))
    a_var[:, p, p] = phi
    if d == 0:
        g_k = np.einsum("kij,kjl->kil", gamma, k_all, optimize=False)         # (n, 2 nj, ns + 2 nj)
        a_var[:, p, s_] = g_k[:, :, :ns]
        a_var[:, p, q_] += g_k[:, :, ns:ns + nj]
        b_var[:, p, :] = g_k[:, :, ns + nj:]
    else:
        newest, oldest = slice(2 * nj, 3 * nj), slice(2 * nj + nj * (d - 1), 2 * nj + nj * d)
        a_var[:, p, oldest] = gamma                      # the command computed d periods ago
        a_var[:, newest, s_] = k_all[:, :, :ns]
        a_var[:, newest, q_] = k_all[:, :, ns:ns + nj]
        b_var[:, newest, :] = k_all[:, :, ns + nj:]
        for i in range(1, d):                            # the older commands shift by one
            a_const[nj * (i - 1):nj * i, 2 * nj + nj * (i - 1):2 * nj + nj * i] = np.eye(nj)
    s_rows = slice(nx - r - ns, nx - r)
    a_const[s_rows, s_] = s_s[:ns]
    a_const[s_rows, q_] = s_q[:ns]
    b_const[s_rows] = g_v[:ns]
    c = np.zeros((nj, nx))
    c[:, q_] = -np.eye(nj)
    return LtvLoop(a_var, b_var, a_const, b_const, c, kind)
