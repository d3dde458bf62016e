"""The arm's linear model of the per-joint loops: the sampled loops coupled by W = M^-1 M0.

What the ``lti`` prediction and the validation share (:mod:`ctilc_runtime.experiment.validation`
explains the model; :mod:`ctilc_runtime.experiment.run_predictions` builds the other models on it):
``coupling_matrix`` (W from MuJoCo's and Pinocchio's inertia), ``inertia_ratio``, the per-joint
``siso_plants`` and the :class:`CoupledLoop` of all joints.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import mujoco
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ilc_analysis.dob.sampled_loop import loop_factor, sampled_loop
from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.ilc.coupled import coupled_plant
from ilc_analysis.systems.lti import Lti

from ctilc_runtime.sim.controller import ControllerSettings

__all__ = ["rms", "coupling_matrix", "inertia_ratio", "siso_plants", "CoupledLoop", "coupled_loop"]

FloatArray = NDArray[np.float64]


def rms(x: FloatArray, axis: int = 0) -> FloatArray:
    """Root mean square along ``axis``."""
    x = np.asarray(x, dtype=np.float64)
    return np.sqrt(np.mean(x * x, axis=axis))


def coupling_matrix(mj_model: mujoco.MjModel, pin_nominal: pin.Model, q_rad: FloatArray) -> FloatArray:
    """``M(q)^-1 M0(q)``: true (MuJoCo) inverse inertia times the nominal (Pinocchio) inertia.

    Computed torque applies M0(q) a, so the arm accelerates by
    ``M^-1 M0 a`` (plus the disturbance): the identity for an exact model.
    """
    d = mujoco.MjData(mj_model)
    d.qpos[:] = q_rad
    mujoco.mj_forward(mj_model, d)
    m_true = np.zeros((mj_model.nv, mj_model.nv))
    mujoco.mj_fullM(mj_model, d, m_true)
    m0 = pin.crba(pin_nominal, pin_nominal.createData(), np.asarray(q_rad, dtype=np.float64))
    m0 = np.triu(m0) + np.triu(m0, 1).T
    return np.linalg.solve(m_true, m0)


def inertia_ratio(coupling: FloatArray) -> FloatArray:
    """``alpha_i = 1 / (M^-1 M0)_ii``: the per-joint inertia ratio of :func:`ilc_analysis.dob.sampled_loop.sampled_loop`."""
    return 1.0 / np.diag(np.asarray(coupling))


def _input_name(kind: str) -> str:
    if kind not in ("control", "command"):
        raise InvalidParameter(f"kind: expected 'control' or 'command', got {kind!r}")
    return "u_ilc" if kind == "control" else "r"


def _dobs(controller: ControllerSettings) -> tuple[Any, ...]:
    return controller.dob if controller.dob is not None else (None,) * len(controller.gains)


def siso_plants(controller: ControllerSettings, kind: str, alpha: Sequence[float]) -> tuple[Lti, ...]:
    """The analysis's sampled loops v -> q~ of the six joints at inertia ratios ``alpha``."""
    inp = _input_name(kind)
    return tuple(sampled_loop(g, dob, dt_s=controller.dt_s, alpha=float(a), delay_samples=controller.delay_samples,
                              input=inp) for g, dob, a in zip(controller.gains, _dobs(controller), alpha))


@dataclass(frozen=True, eq=False)
class CoupledLoop:
    """The six sampled loops coupled by the arm: ``x+ = a x + b v``, ``q~ = c x`` (v, q~ in R^6).

    Built from :func:`ilc_analysis.dob.sampled_loop.loop_factor`: joint i's plant
    receives ``sum_j W_ij v_a,j`` instead of ``v_a,i / alpha_i``, with
    W = M^-1 M0 and v_a,j the command joint j's PD + DOB (+ delay) applies.
    With a diagonal W it is exactly the six :func:`sampled_loop` s.
    """

    a: FloatArray
    b: FloatArray
    c: FloatArray
    kind: str
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    def markov(self, n: int) -> FloatArray:
        """Impulse response h[k] = c a^(k-1) b (h[0] = 0), shape (n, 6, 6)."""
        h = np.zeros((n, self.c.shape[0], self.b.shape[1]))
        x = self.b.copy()
        for k in range(1, n):
            h[k] = self.c @ x
            x = self.a @ x
        return h

    def apply(self, v: FloatArray, n_out: int) -> FloatArray:
        """q~ (n_out, 6) for the input v (n_in, 6), zero initial state (FFT convolution)."""
        v = np.asarray(v, dtype=np.float64)
        nfft = 1 << int(np.ceil(np.log2(n_out + v.shape[0])))
        key = (n_out, nfft)
        if key not in self._cache:                  # one impulse response per record length
            self._cache.clear()
            self._cache[key] = np.fft.rfft(self.markov(n_out), nfft, axis=0)
        hf = self._cache[key]
        vf = np.fft.rfft(v, nfft, axis=0)
        return np.fft.irfft(np.einsum("fij,fj->fi", hf, vf), nfft, axis=0)[:n_out]


def coupled_loop(controller: ControllerSettings, kind: str, coupling: FloatArray) -> CoupledLoop:
    """The :class:`CoupledLoop` of ``kind`` for the arm's ``coupling`` = M^-1 M0."""
    facs = [loop_factor(g, dob, dt_s=controller.dt_s, delay_samples=controller.delay_samples)
            for g, dob in zip(controller.gains, _dobs(controller))]
    a, b, c = coupled_plant(facs, coupling, input=_input_name(kind))    # the analysis's coupled condition's plant
    return CoupledLoop(a, b, c, kind)
