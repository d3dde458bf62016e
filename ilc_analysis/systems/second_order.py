"""Closed-form impulse-invariant images of the PD loops, vectorized over gains.

For G(s) = 1/((s - p1)(s - p2)) and Gr(s) = (kd s + kp) G(s) with the
paper's convention h[k] = T g(kT), partial fractions give

    G_bar(z)  = T phi z / ((z - a1)(z - a2)),
    Gr_bar(z) = T z (kd z - c) / ((z - a1)(z - a2)),

with a_i = exp(p_i T), phi = (a1 - a2) / (p1 - p2) and
c = kd (a1 - p1 phi) - kp phi.  phi is a divided difference of exp,
evaluated as a2 T expm1(dT)/(dT), d = p1 - p2, when |dT| < 1, which stays
accurate as the poles merge (critical damping, phi -> T e^{rT}).  So G_bar's only finite
zero is z = 0 and Gr_bar's are z = 0 and z0 = c / kd.  A test checks these
against the state-space route (:mod:`ilc_analysis.systems.discretize`), scipy and
sympy.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.systems.properties import DEFAULT_TOL
from ilc_analysis.arguments import as_float_array

__all__ = ["ImpulseInvariantPair", "impulse_invariant_pair", "check_gains_vectorized"]


@dataclass(frozen=True)
class ImpulseInvariantPair:
    """Arrays (broadcast over the gain sets) describing G_bar and Gr_bar.

    Attributes
    ----------
    poles : ndarray, shape (..., 2), complex
        a1, a2 = exp(p_i T) (shared by G_bar and Gr_bar).
    g_gain : ndarray, real
        T phi, the gain of G_bar = g_gain z / ((z - a1)(z - a2)).
    gr_zero : ndarray, real
        z0 = c / kd, the non-trivial zero of Gr_bar.
    gr_gain : ndarray, real
        T kd, the leading coefficient of Gr_bar's numerator.
    g_min_phase, gr_min_phase, stable : ndarray of bool
        Verdicts with boundary tolerance ``tol``.
    critically_damped : ndarray of bool
        kd^2 == 4 kp within a relative 1e-9.
    """

    poles: NDArray[np.complex128]
    g_gain: NDArray[np.float64]
    gr_zero: NDArray[np.float64]
    gr_gain: NDArray[np.float64]
    g_min_phase: NDArray[np.bool_]
    gr_min_phase: NDArray[np.bool_]
    stable: NDArray[np.bool_]
    critically_damped: NDArray[np.bool_]


def _expm1_over_x(x: np.ndarray) -> np.ndarray:
    """expm1(x)/x with the removable singularity at 0 filled by its series."""
    small = np.abs(x) < 1e-8
    safe = np.where(small, 1.0, x)
    return np.where(small, 1.0 + x / 2.0, np.expm1(safe) / safe)


def impulse_invariant_pair(kp: Any, kd: Any, dt_s: Any, *, tol: float = DEFAULT_TOL) -> ImpulseInvariantPair:
    """Vectorized closed-form G_bar, Gr_bar for arrays of (kp, kd, T).

    Parameters
    ----------
    kp, kd : array_like
        PD gains (> 0), broadcast together with ``dt_s``.
    dt_s : array_like
        Sampling period(s) in seconds (> 0).
    tol : float, keyword-only
        Minimum-phase / stability boundary tolerance on |z|.

    Returns
    -------
    ImpulseInvariantPair
    """
    kp_a = as_float_array("kp", kp, positive=True)
    kd_a = as_float_array("kd", kd, positive=True)
    t_a = as_float_array("dt_s", dt_s, positive=True)
    kp_a, kd_a, t_a = np.broadcast_arrays(kp_a, kd_a, t_a)
    disc = (kd_a * kd_a - 4.0 * kp_a).astype(np.complex128)
    root = np.sqrt(disc)
    p1 = (-kd_a + root) / 2.0
    p2 = (-kd_a - root) / 2.0
    a1, a2 = np.exp(p1 * t_a), np.exp(p2 * t_a)
    delta_t = (p1 - p2) * t_a
    # phi = (a1 - a2)/(p1 - p2): by expm1 when the poles are close (no
    # cancellation), directly when they are far apart (no overflow).
    near = np.abs(delta_t) < 1.0
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        phi_near = a2 * t_a * _expm1_over_x(np.where(near, delta_t, 0.0))
        phi_far = (a1 - a2) / np.where(near, 1.0, p1 - p2)
    phi = np.where(near, phi_near, phi_far)
    c = kd_a * (a1 - p1 * phi) - kp_a * phi
    g_gain = np.real(t_a * phi)
    z0 = np.real(c) / kd_a
    poles = np.stack([a1, a2], axis=-1)
    stable = np.all(np.abs(poles) < 1.0 - tol, axis=-1)
    if not np.all(np.isfinite(z0)):
        raise InvalidParameter("kp, kd, dt_s: expected gains giving a finite zero, got overflow")
    return ImpulseInvariantPair(
        poles=poles, g_gain=g_gain, gr_zero=z0, gr_gain=t_a * kd_a,
        # G_bar's only finite zero is z = 0: minimum phase whenever phi != 0.
        g_min_phase=np.abs(g_gain) > 0.0,
        gr_min_phase=np.abs(z0) < 1.0 - tol,
        stable=stable,
        critically_damped=np.abs(kd_a * kd_a - 4.0 * kp_a) <= 1e-9 * 4.0 * kp_a,
    )


def check_gains_vectorized(kp: Any, kd: Any, dt_s: Any, *, tol: float = DEFAULT_TOL) -> NDArray[np.bool_]:
    """True where both G_bar and Gr_bar are minimum phase (rel. degrees 1 and 0).

    The relative degrees are structural (1 for G_bar since g(0) = 0 and
    phi != 0; 0 for Gr_bar since T kd > 0), so the verdict is the
    minimum-phase test of both.
    """
    pair = impulse_invariant_pair(kp, kd, dt_s, tol=tol)
    return pair.g_min_phase & pair.gr_min_phase
