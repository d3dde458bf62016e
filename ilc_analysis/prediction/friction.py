"""Model ``lti_friction``: the coupled sampled loops with the arm's joint friction.

Derivation
----------
Computed torque with the nominal model applies M0 a + C0 qd + G0 + F0(q'_d),
where the nominal friction F0 is evaluated at the DESIRED velocity (eq. (2)
of the paper).  The true arm obeys M q'' + C q' + G + F(q') = tau with the
true friction F(q') = B q' + Fc sign(q') per joint.  Take a trial and a
second trial that differs by a small deviation dq (from a change of the ILC
input).  To first order

    M dq'' = M0 da - B dq' - dF_c(dq') + (gravity/Coriolis terms, second order here),

and F0(q'_d) does not change at all: it is a feed-forward of q'_d.  So the
deviation sees the whole true viscous damping B -- not B - B0: the nominal
F0 cancels the friction of the desired motion, which is the repetitive
disturbance d, not the friction of the deviation.  With q~ = q_d - q the
sampled loop's plant becomes

    q~'' = -W v_a - M^-1 B_eq q~',       W = M^-1 M0,

held over each period (ZOH of the coupled continuous plant, computed with
the matrix exponential).

The Coulomb term is a sign function: its derivative is zero while a joint
slides and a Dirac pulse where the velocity of the operating trajectory
crosses zero.  As a distribution, ``d/dq' Fc sign(q'_0(t)) = 2 Fc delta(q'_0(t))
= 2 Fc sum_r delta(t - t_r) / |q''_0(t_r)|`` over the reversals t_r; its
average over the trial of length T_trial is the equivalent damping

    b_c = (2 Fc / T_trial) sum_r 1 / |q''_d(t_r)|

(:func:`coulomb_equivalent_damping`), added to B: an LTI model can only carry
the average of this time-varying effect, which the ``ltv`` model keeps in
time.  The start from rest (q'_d = q''_d = 0 at t = 0) is not a reversal and
is left out: there the linearization of a stuck joint is a constraint, not
a damping (the ``ltv`` model carries it).

With B_eq = 0 the plant is exactly :func:`ilc_analysis.ilc.coupled.coupled_plant`
(tests/test_prediction_models.py).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from ilc_analysis.ilc.coupled import coupled_plant
from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.dob.sampled_loop import LOOP_INPUTS, LoopFactor

__all__ = ["coulomb_equivalent_damping", "damped_coupled_plant"]

FloatArray = NDArray[np.float64]


def coulomb_equivalent_damping(qd_rad_s: Any, qdd_rad_s2: Any, *, coulomb_nm: Any, dt_s: float) -> FloatArray:
    """Per joint ``b_c = (2 Fc / T_trial) sum_r 1 / |q''(t_r)|`` over the velocity reversals (module docstring).

    Parameters
    ----------
    qd_rad_s, qdd_rad_s2 : array_like, shape (n, joints)
        Velocity (rad/s) and acceleration (rad/s^2) of the operating trajectory at the samples.
    coulomb_nm : array_like, shape (joints,), keyword-only
        True Coulomb friction level per joint (N m).
    dt_s : float, keyword-only
        Sampling period (s).

    Returns
    -------
    ndarray, shape (joints,)
        Equivalent viscous damping (N m s/rad).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(2001) * 1e-3
    >>> qd = np.sin(2 * np.pi * t)[:, None]           # reversals at t = 0.5, 1.0, 1.5 s, |q''| = 2 pi
    >>> qdd = 2 * np.pi * np.cos(2 * np.pi * t)[:, None]
    >>> round(float(coulomb_equivalent_damping(qd, qdd, coulomb_nm=[1.0], dt_s=1e-3)[0]), 3)   # 2 * 3 / (2 pi) / 2
    0.477
    """
    qd, qdd = np.asarray(qd_rad_s, dtype=np.float64), np.asarray(qdd_rad_s2, dtype=np.float64)
    fc = np.asarray(coulomb_nm, dtype=np.float64)
    if qd.ndim != 2 or qdd.shape != qd.shape or fc.shape != (qd.shape[1],):
        raise InvalidParameter(f"qd_rad_s, qdd_rad_s2, coulomb_nm: expected (n, {qd.shape[-1]}) arrays and "
                               f"{qd.shape[-1]} levels, got {qd.shape}, {qdd.shape}, {fc.shape}")
    # a reversal: the sign changes strictly between two samples (the rest at the ends is not one)
    cross = (qd[:-1] * qd[1:]) < 0.0
    # linear interpolation of q'' at the crossing
    w = np.where(cross, qd[:-1] / np.where(cross, qd[:-1] - qd[1:], 1.0), 0.0)
    acc = np.abs((1.0 - w) * qdd[:-1] + w * qdd[1:])
    inv = np.where(cross & (acc > 0.0), 1.0 / np.where(acc > 0.0, acc, 1.0), 0.0)
    return 2.0 * fc * inv.sum(axis=0) / (qd.shape[0] * float(dt_s))


def _zoh_damped(damping: FloatArray, dt_s: float) -> tuple[FloatArray, FloatArray]:
    """ZOH of x' = [[0, I], [0, -D]] x + [0; -I] u over dt_s: (Phi, Gamma), x = [q~; q~']."""
    n = damping.shape[0]
    big = np.zeros((3 * n, 3 * n))
    big[:n, n:2 * n] = np.eye(n)
    big[n:2 * n, n:2 * n] = -damping
    big[n:2 * n, 2 * n:] = -np.eye(n)
    ex = sla.expm(big * dt_s)
    return ex[:2 * n, :2 * n], ex[:2 * n, 2 * n:]


def damped_coupled_plant(factors: Sequence[LoopFactor], coupling: Any, damping_per_inertia: Any, *,
                         input: str) -> tuple[FloatArray, ...]:  # noqa: A002 - the analysis's name
    """(a, b, c) of the coupled loop v -> q~ with the plant ``q~'' = -W v_a - D q~'`` (module docstring).

    Parameters
    ----------
    factors : sequence of LoopFactor
        The joints' sampled loops (:func:`ilc_analysis.dob.sampled_loop.loop_factor`).
    coupling : array_like, shape (n, n)
        W = M^-1 M0.
    damping_per_inertia : array_like, shape (n, n)
        D = M^-1 B_eq (1/s), B_eq the viscous plus Coulomb-equivalent damping (N m s/rad).
    input : {"u_ilc", "r"}, keyword-only
    """
    if input not in LOOP_INPUTS[:2]:
        raise InvalidParameter(f"input: expected 'u_ilc' or 'r', got {input!r}")
    n = len(factors)
    dmp = np.asarray(damping_per_inertia, dtype=np.float64)
    if dmp.shape != (n, n) or not np.all(np.isfinite(dmp)):
        raise InvalidParameter(f"damping_per_inertia: expected a finite ({n}, {n}) array, got shape {dmp.shape}")
    w = np.asarray(coupling, dtype=np.float64)
    col = LOOP_INPUTS.index(input)
    offs = np.cumsum([0] + [f.a0.shape[0] for f in factors])[:-1]
    plant = np.concatenate([offs, offs + 1])                # [q~_1..q~_n, q~'_1..q~'_n]
    phi, gamma = _zoh_damped(dmp, factors[0].dt_s)
    a0 = sla.block_diag(*[f.a0 for f in factors])
    a0[np.ix_(plant, plant)] = phi
    bp = np.zeros((a0.shape[0], n))
    bp[plant] = gamma
    k_state = sla.block_diag(*[f.k_state for f in factors])
    k_input = sla.block_diag(*[f.k_input[:, [col]] for f in factors])
    a = a0 + bp @ w @ k_state
    b = sla.block_diag(*[f.b0[:, [col]] for f in factors]) + bp @ w @ k_input
    c = coupled_plant(factors, w, input=input)[2]
    return a, b, c
