"""Independent references shared by several test files (nothing here imports the code under test).

* :func:`gr_zero_mpmath` -- the non-trivial zero of impulse-invariant Gr_bar at
  50 digits, worked from the residues of Gr(s) = (kd s + kp)/((s - p1)(s - p2)):
  g(t) = R1 e^{p1 t} + R2 e^{p2 t}, so Gr_bar = T z [(R1 + R2) z - (R1 a2 + R2 a1)]
  / ((z - a1)(z - a2)) with a_i = e^{p_i T}, R1 + R2 = kd, and z0 = (R1 a2 + R2 a1)/kd.
* :func:`unit_circle_crossing_wn_t` -- the wn T at which |z0| = 1 for a damping zeta
  (mpmath root finding on the function above, T = 1 s).
"""

from __future__ import annotations

import mpmath as mp

__all__ = ["gr_zero_mpmath", "unit_circle_crossing_wn_t"]

_DPS = 50


def gr_zero_mpmath(kp: float, kd: float, dt_s: float) -> mp.mpf:
    """z0 of Gr_bar at 50 significant digits (real for real gains)."""
    with mp.workdps(_DPS):
        kp_m, kd_m, t_m = mp.mpf(kp), mp.mpf(kd), mp.mpf(dt_s)
        root = mp.sqrt(mp.mpc(kd_m * kd_m - 4 * kp_m))
        if abs(root) < mp.mpf(10) ** (-30) * kd_m:            # double pole: the limit of the residue form
            r = -kd_m / 2
            a = mp.exp(r * t_m)
            # g(t) = (A1 + A2 t) e^{rt}, A1 = kd, A2 = kd r + kp; Z{T g(kT)} numerator T z (kd z - a (kd - T A2)).
            return mp.re(a * (kd_m - t_m * (kd_m * r + kp_m)) / kd_m)
        p1, p2 = (-kd_m + root) / 2, (-kd_m - root) / 2
        r1, r2 = (kd_m * p1 + kp_m) / (p1 - p2), (kd_m * p2 + kp_m) / (p2 - p1)
        return mp.re((r1 * mp.exp(p2 * t_m) + r2 * mp.exp(p1 * t_m)) / kd_m)


def unit_circle_crossing_wn_t(zeta: float, *, target_abs: float = 1.0, guess: float = 0.2) -> float:
    """wn T (T = 1 s) where |z0| = ``target_abs`` for damping ``zeta``, by mpmath's secant iteration."""
    with mp.workdps(_DPS):
        f = lambda w: abs(gr_zero_mpmath(w * w, 2 * zeta * w, 1.0)) - mp.mpf(target_abs)  # noqa: E731
        return float(mp.findroot(f, mp.mpf(guess)))
