"""The unified control law (2) for the six joints: CT + PD (4) + DOB (5) + ILC feed-forward.

Once per control period T the controller reads the quantized positions
q_m[k] and computes, for every joint at once (the sampled loop of
:mod:`ilc_analysis.dob.sampled_loop`, term by term):

    q~[k]    = q_d[k] - q_m[k]
    e[k]     = q~[k] - r[k]                                 (r: command-based ILC)
    u_fb[k]  = kp e[k] + kd (e[k] - e[k-1]) / T             (PD (4), backward difference)
    u[k]     = u_ILC[k] - u_fb[k]
    u_DOB[k] = c x[k] + d [q~[k]; u[k]],  x[k+1] = a x[k] + b [q~[k]; u[k]]   (DOB (5))
    acc[k]   = q''_d[k] + u_fb[k] + u_DOB[k] - u_ILC[k]
    qd_est[k] = (q_m[k] - q_m[k-1]) / T   (optionally low-passed, see below)
    tau[k]   = rnea0(q_m[k], qd_est[k], acc[k]) + F0(q'_d[k])   (CT (2))

``rnea0`` is Pinocchio's recursive Newton-Euler on the NOMINAL model:
M0(q) acc + C0(q, qd) qd + G0(q) in one call.  ``(a, b, c, d)`` are the
matrices of :class:`ilc_analysis.dob.sampled_loop.DiscreteDob` of each joint, so the
DOB the arm runs is the DOB the analysis discretized.

Everything in that list except ``rnea0`` and ``F0`` is linear, so it is
assembled once into one matrix: with the state
``s = [e_prev, x_dob, q_prev (, v_filtered)]`` and ``z = [s; q_m]``,

    y = S z + G w[k],   y = [s_next; acc; qd_est],   w = [q_d; r; u_ILC; q''_d].

``G w[k]`` depends only on the trial's known signals (the ILC inputs
included), so it is computed for the whole trial before it starts
(:meth:`LinearLaw.feedforward`); per period the law is one matrix-vector
product, one addition and one copy.

The optional velocity low-pass (``velocity_filter_hz``) acts only on the
velocity given to ``rnea0`` (C0 qd): the PD keeps the backward difference
of the analysis, so the linear prediction of :mod:`ilc_analysis.dob.sampled_loop`
stays exact for the loop.

References
----------
Eqs. (2), (4), (5) of the paper; :mod:`ilc_analysis.dob.sampled_loop` (docstring)
for the sampled loop this mirrors.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
from numpy.typing import NDArray

from ilc_analysis.exceptions import InvalidParameter, InvalidType
from ilc_analysis.systems.pd_loops import PdGains
from ilc_analysis.paper import N_JOINTS
from ilc_analysis.dob.sampled_loop import DiscreteDob
from ilc_analysis.arguments import nonneg_int, positive_float

__all__ = ["ControllerSettings", "LinearLaw", "linear_law", "EXOGENOUS", "W_SLICES", "w_slices"]

FloatArray = NDArray[np.float64]

#: Blocks of the exogenous vector w[k], in order (each n_joints wide).
EXOGENOUS: tuple[str, ...] = ("q_d", "r", "u_ilc", "qdd_d")


def w_slices(n_joints: int) -> dict[str, slice]:
    """Column slices of each block of w for an arm of ``n_joints`` joints."""
    return {name: slice(n_joints * i, n_joints * (i + 1)) for i, name in enumerate(EXOGENOUS)}


#: Column slices of each block in w (the RA605's six joints; see :func:`w_slices`).
W_SLICES: dict[str, slice] = w_slices(N_JOINTS)


@dataclass(frozen=True)
class ControllerSettings:
    """What the controller is made of (validated once, here).

    Parameters
    ----------
    dt_s : float
        Control (sampling) period T in s.
    gains : tuple of 6 PdGains
        PD gains per joint (kp in 1/s^2, kd in 1/s).
    dob : tuple of 6 DiscreteDob or None
        The discrete DOB of each joint (same order on every joint), or None
        for no DOB.
    delay_samples : int
        Computation delay d >= 0: the torque computed from sample k is
        applied during period k + d.
    velocity_filter_hz : float or None
        Cutoff of the first-order low-pass on the velocity given to rnea
        (pole exp(-2 pi f T), unit DC gain); None for the raw difference.
    """

    dt_s: float
    gains: tuple[PdGains, ...]
    dob: tuple[DiscreteDob, ...] | None
    delay_samples: int = 0
    velocity_filter_hz: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "dt_s", positive_float("dt_s", self.dt_s))
        gains = tuple(self.gains)
        if not gains or not all(isinstance(g, PdGains) for g in gains):
            raise InvalidType(f"gains: expected one PdGains per joint, got {gains!r:.80}")
        object.__setattr__(self, "gains", gains)
        n = len(gains)
        if self.dob is not None:
            dob = tuple(self.dob)
            if len(dob) != n or not all(isinstance(x, DiscreteDob) for x in dob):
                raise InvalidType(f"dob: expected None or {n} DiscreteDob (one per joint), got {dob!r:.80}")
            orders = {x.a.shape[0] for x in dob}
            if len(orders) != 1:
                raise InvalidParameter(f"dob: expected the same state dimension on every joint, got {sorted(orders)}")
            for i, x in enumerate(dob):
                if not math.isclose(x.dt_s, self.dt_s, rel_tol=1e-12):
                    raise InvalidParameter(f"dob[{i}]: expected dt_s = {self.dt_s:g} s, got {x.dt_s:g}")
            object.__setattr__(self, "dob", dob)
        object.__setattr__(self, "delay_samples", nonneg_int("delay_samples", self.delay_samples))
        if self.velocity_filter_hz is not None:
            fc = positive_float("velocity_filter_hz", self.velocity_filter_hz)
            if fc >= 0.5 / self.dt_s:
                raise InvalidParameter(f"velocity_filter_hz: expected below the Nyquist frequency "
                                       f"{0.5 / self.dt_s:g} Hz, got {fc:g}")
            object.__setattr__(self, "velocity_filter_hz", fc)

    @property
    def n_joints(self) -> int:
        """Number of joints (the length of ``gains``)."""
        return len(self.gains)

    @property
    def kp(self) -> FloatArray:
        """Proportional gains (1/s^2), shape (n_joints,)."""
        return np.array([g.kp for g in self.gains])

    @property
    def kd(self) -> FloatArray:
        """Derivative gains (1/s), shape (n_joints,)."""
        return np.array([g.kd for g in self.gains])

    def without_dob(self) -> "ControllerSettings":
        """The same controller with the DOB switched off (configuration CT)."""
        return ControllerSettings(self.dt_s, self.gains, None, self.delay_samples, self.velocity_filter_hz)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"dt_s": self.dt_s, "kp": self.kp.tolist(), "kd": self.kd.tolist(),
                "dob": None if self.dob is None else {"order": self.dob[0].order, "method": self.dob[0].method,
                                                      "cutoff_hz": [x.cutoff_hz for x in self.dob]},
                "delay_samples": self.delay_samples, "velocity_filter_hz": self.velocity_filter_hz}


@dataclass(frozen=True, eq=False)
class LinearLaw:
    """The linear part of the controller for all joints: ``y = S z + G w``.

    Attributes
    ----------
    s : ndarray, shape (n_y, n_z)
        Map from ``z = [state; q_m]`` (rad) to ``y = [state_next; acc; qd_est]``.
    g : ndarray, shape (n_y, 24)
        Map from ``w = [q_d; r; u_ILC; q''_d]`` (rad, rad, rad/s^2, rad/s^2).
    n_state : int
        Length of the state part (``z[:n_state]``).
    state_names : tuple of str
        One name per state entry.
    settings : ControllerSettings
    """

    s: FloatArray
    g: FloatArray
    n_state: int
    state_names: tuple[str, ...]
    settings: ControllerSettings

    @property
    def n_joints(self) -> int:
        """Number of joints."""
        return self.settings.n_joints

    @property
    def w_slices(self) -> dict[str, slice]:
        """Column slices of the blocks of w (see :func:`w_slices`)."""
        return w_slices(self.n_joints)

    @property
    def n_z(self) -> int:
        """Length of z (state plus the measured positions)."""
        return self.n_state + self.n_joints

    @property
    def n_y(self) -> int:
        """Length of y (next state, acc, qd_est)."""
        return self.n_state + 2 * self.n_joints

    @property
    def acc_slice(self) -> slice:
        """Where acc (rad/s^2) sits in y."""
        return slice(self.n_state, self.n_state + self.n_joints)

    @property
    def qd_slice(self) -> slice:
        """Where qd_est (rad/s) sits in y."""
        return slice(self.n_state + self.n_joints, self.n_state + 2 * self.n_joints)

    @property
    def qm_slice(self) -> slice:
        """Where q_m (rad) sits in z."""
        return slice(self.n_state, self.n_state + self.n_joints)

    def initial_state(self, q_d0_rad: FloatArray, q_m0_rad: FloatArray) -> FloatArray:
        """State at rest: e_prev = q_d0 - q_m0, x_dob = 0, q_prev = q_m0, filter 0."""
        s = np.zeros(self.n_state)
        n = self.n_joints
        s[:n] = np.asarray(q_d0_rad) - np.asarray(q_m0_rad)
        i = self.state_names.index("q_prev_1")
        s[i:i + n] = q_m0_rad
        return s

    def feedforward(self, w: FloatArray, *, out: FloatArray | None = None) -> FloatArray:
        """``G w[k]`` for every k of a trial: (n, 4 n_joints) -> (n, n_y), into ``out`` when given.

        Deliberately not BLAS: a threaded dgemm leaves OpenBLAS worker
        threads spinning for a while afterwards, and on a 2-core machine they
        take a core from the control loop that follows (measured: the loop ran
        2x slower).  ``einsum`` without ``optimize`` stays in one thread.
        """
        return np.einsum("nk,jk->nj", w, self.g, out=out, optimize=False)

    def step(self, z: FloatArray, w: FloatArray) -> FloatArray:
        """One period, unoptimized (tests): ``S z + G w``."""
        return self.s @ z + self.g @ w


def _dob_stack(dob: Sequence[DiscreteDob]) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    return (np.stack([x.a for x in dob]), np.stack([x.b for x in dob]), np.stack([x.c[0] for x in dob]),
            np.stack([x.d[0] for x in dob]))


def linear_law(settings: ControllerSettings) -> LinearLaw:
    """Assemble ``S`` and ``G`` (module docstring) by writing every signal as a row.

    Each signal is a (6, n_all) array whose row i expresses joint i's value
    as a linear combination of ``[z, w]``; the equations of the module
    docstring are then written literally and the rows of the outputs
    stacked.  Joints are independent (block-diagonal S and G).
    """
    if not isinstance(settings, ControllerSettings):
        raise InvalidType(f"settings: expected ControllerSettings, got {type(settings).__name__}")
    n, dt = settings.n_joints, settings.dt_s
    nd = 0 if settings.dob is None else settings.dob[0].a.shape[0]
    filtered = settings.velocity_filter_hz is not None
    pole = math.exp(-2.0 * math.pi * settings.velocity_filter_hz * dt) if filtered else 0.0
    n_state = n * (2 + nd + (1 if filtered else 0))
    n_z = n_state + n
    eye = np.eye(n_z + len(EXOGENOUS) * n)

    def block(offset: int) -> FloatArray:
        return eye[offset:offset + n]

    e_prev, q_prev = block(0), block(n + n * nd)
    x = eye[n:n + n * nd].reshape(n, nd, eye.shape[1])
    v_filt = block(2 * n + n * nd) if filtered else None
    q_m = block(n_state)
    q_d, r, u_ilc, qdd_d = (block(n_z + n * i) for i in range(len(EXOGENOUS)))
    kp, kd = settings.kp[:, None], settings.kd[:, None]

    q_tilde = q_d - q_m
    e = q_tilde - r
    u_fb = kp * e + kd * (e - e_prev) / dt
    u = u_ilc - u_fb
    if nd:
        a, b, c, d = _dob_stack(settings.dob)
        u_dob = np.einsum("im,imk->ik", c, x) + d[:, 0, None] * q_tilde + d[:, 1, None] * u
        x_next = (np.einsum("iml,ilk->imk", a, x) + b[:, :, 0, None] * q_tilde[:, None, :]
                  + b[:, :, 1, None] * u[:, None, :])
    else:
        u_dob, x_next = np.zeros_like(e), np.zeros((n, 0, eye.shape[1]))
    acc = qdd_d + u_fb + u_dob - u_ilc
    v_raw = (q_m - q_prev) / dt
    rows = [e, x_next.reshape(n * nd, eye.shape[1]), q_m]
    names = [f"e_prev_{i + 1}" for i in range(n)] + [f"dob_{i + 1}_{m}" for i in range(n) for m in range(nd)]
    names += [f"q_prev_{i + 1}" for i in range(n)]
    if filtered:
        v_next = pole * v_filt + (1.0 - pole) * v_raw
        rows.append(v_next)
        names += [f"v_filt_{i + 1}" for i in range(n)]
        qd_est = v_next
    else:
        qd_est = v_raw
    big = np.vstack(rows + [acc, qd_est])
    s_mat, g_mat = np.ascontiguousarray(big[:, :n_z]), np.ascontiguousarray(big[:, n_z:])
    for arr in (s_mat, g_mat):
        arr.setflags(write=False)
    return LinearLaw(s=s_mat, g=g_mat, n_state=n_state, state_names=tuple(names), settings=settings)
