"""Closed forms of the zeros of the discretized PD loops, in zeta and x = wn*T.

With T = 1 (only wn*T matters), G(s) = 1/(s^2 + 2 zeta x s + x^2) and
Gr(s) = (2 zeta x s + x^2) G(s).  Write

    C(x) = cos(b x),  S(x) = sin(b x)/b,  b = sqrt(1 - zeta^2)    (zeta < 1),
    C(x) = cosh(m x), S(x) = sinh(m x)/m, m = sqrt(zeta^2 - 1)    (zeta > 1),
    C = 1, S = x                                                   (zeta = 1),

so that e^{-zeta x} C = (a1 + a2)/2 and e^{-zeta x} S = x phi (a_i = e^{p_i},
phi = (a1 - a2)/(p1 - p2), :mod:`ilc_analysis.systems.second_order`).  The numerators
(partial fractions; checked against scipy's cont2discrete + numpy.roots and
sympy in the tests) and their zeros are:

* G, impulse:  phi z                 zeros {0}: no crossing possible.
* Gr, impulse: x z (z - z0),         z0 = e^{-zeta x} (C + (zeta - 1/(2 zeta)) S),
                                     dz0/dx = -e^{-zeta x} (C/(2 zeta) + S/2).
* G, ZOH:      b1 z + b0,            x^2 b1 = 1 - e^{-zeta x}(C + zeta S),
                                     x^2 b0 = e^{-2 zeta x} - e^{-zeta x}(C - zeta S).
* Gr, ZOH:     al z + be,            al = 1 - e^{-zeta x}(C - zeta S),
                                     be = e^{-2 zeta x} - e^{-zeta x}(C + zeta S).
* G, Tustin:   (z + 1)^2             zeros {-1, -1}: marginal, no crossing.
* Gr, Tustin:  (z + 1)(z - z1),      z1 = (4 zeta - x)/(4 zeta + x) in (-1, 1).

A real zero crosses the unit circle only at z = +-1 (all finite zeros here
are real), i.e. where the numerator vanishes at z = +-1.  Up to positive
factors these *crossing functions* are

* Gr impulse:  z0 - 1 and z0 + 1;
* G ZOH:       N(1) ~ D(1) = (1 - a1)(1 - a2) and
               N(-1) = -2 zeta e^{-zeta x} h / x^2, h = sinh(zeta x)/zeta - S,
               dh/dx = cosh(zeta x) - C;
* Gr ZOH:      N(1) ~ D(1) and N(-1) = -2 zeta e^{-zeta x} (sinh(zeta x)/zeta + S);
* Gr Tustin:   z1 - 1 = -2x/(4 zeta + x) and z1 + 1 = 8 zeta/(4 zeta + x).

A vanishing leading coefficient moves a zero through infinity, which is
outside the circle on both sides: not a crossing.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from mpmath import iv
from numpy.typing import NDArray

from ilc_analysis.norms.roots import ScalarFunction
from ilc_analysis.systems.second_order import impulse_invariant_pair

__all__ = ["margin_grid", "crossing_functions"]


# --------------------------------------------------------------- numpy map

def _exp_cs(zeta: NDArray[np.float64], x: NDArray[np.float64]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """e^{-zeta x} C, e^{-zeta x} S and e^{-2 zeta x} on a grid (no overflow)."""
    pair = impulse_invariant_pair(x * x, 2.0 * zeta * x, 1.0)
    a1, a2 = pair.poles[..., 0], pair.poles[..., 1]
    return np.real(a1 + a2) / 2.0, x * pair.g_gain, np.real(a1 * a2)


def margin_grid(system: str, method: str, zeta: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
    """max |finite zero| - 1 on the grid zeta (rows) x wn*T (columns), vectorized.

    Accuracy: the ZOH coefficients lose about eps/x^2 relative by
    cancellation (x^2 b1 ~ x^2/2 from O(1) terms): 2e-10 at x = 1e-3.
    """
    zz, xx = np.meshgrid(np.asarray(zeta, float), np.asarray(x, float), indexing="ij")
    if method == "tustin":
        return np.zeros_like(zz)        # the zero at -1; z1 of Gr is inside
    if system == "G" and method == "impulse":
        return np.full_like(zz, -1.0)   # the only zero is z = 0
    if method == "impulse":
        z0 = impulse_invariant_pair(xx * xx, 2.0 * zz * xx, 1.0).gr_zero
        return np.abs(z0) - 1.0
    ec, es, e2 = _exp_cs(zz, xx)
    if system == "G":
        lead, const = 1.0 - ec - zz * es, e2 - ec + zz * es
    else:
        lead, const = 1.0 - ec + zz * es, e2 - ec - zz * es
    with np.errstate(divide="ignore", invalid="ignore"):
        z1 = -const / lead
    return np.where(lead != 0.0, np.abs(z1) - 1.0, -1.0)


# ----------------------------------------------------- interval closed forms

class _Row:
    """C, S and their interval enclosures for one damping ratio zeta."""

    def __init__(self, zeta: float) -> None:
        self.zeta = zeta
        self.kind = "under" if zeta < 1.0 else ("over" if zeta > 1.0 else "critical")
        z = iv.mpf(zeta)
        self.z_iv = z
        if self.kind == "under":
            self.b, self.b_iv = math.sqrt(1.0 - zeta * zeta), iv.sqrt(1 - z * z)
        elif self.kind == "over":
            self.b, self.b_iv = math.sqrt(zeta * zeta - 1.0), iv.sqrt(z * z - 1)

    def ecs(self, x: float) -> tuple[float, float]:
        """Floats e^{-zeta x} C(x), e^{-zeta x} S(x)."""
        if self.kind == "under":
            e = math.exp(-self.zeta * x)
            return e * math.cos(self.b * x), e * math.sin(self.b * x) / self.b
        if self.kind == "critical":
            e = math.exp(-x)
            return e, e * x
        m = self.b
        e1, e2 = math.exp(-x / (self.zeta + m)), math.exp(-(self.zeta + m) * x)
        return (e1 + e2) / 2.0, e1 * -math.expm1(-2.0 * m * x) / (2.0 * m)

    def ecs_iv(self, x: Any) -> tuple[Any, Any]:
        """Enclosures of e^{-zeta x} C(x), e^{-zeta x} S(x) over an interval x."""
        z = self.z_iv
        if self.kind == "under":
            e = iv.exp(-z * x)
            return e * iv.cos(self.b_iv * x), e * iv.sin(self.b_iv * x) / self.b_iv
        if self.kind == "critical":
            e = iv.exp(-x)
            return e, e * x
        m = self.b_iv
        e1, e2 = iv.exp(-x / (z + m)), iv.exp(-(z + m) * x)
        return (e1 + e2) / 2, e1 * -iv.expm1(-2 * m * x) / (2 * m)

    def s_over_e(self, x: Any, interval: bool) -> Any:
        """S(x) itself (no exponential factor), float or enclosure."""
        if self.kind == "critical":
            return x
        if interval:
            bx = self.b_iv * x
            if self.kind == "under":
                return iv.sin(bx) / self.b_iv
            return (iv.expm1(bx) - iv.expm1(-bx)) / (2 * self.b_iv)
        bx = self.b * x
        return math.sin(bx) / self.b if self.kind == "under" else math.sinh(bx) / self.b


def _sinh_over(zeta: Any, x: Any, interval: bool) -> Any:
    """sinh(zeta x)/zeta, float or enclosure (expm1: no cancellation at small x)."""
    if interval:
        return (iv.expm1(zeta * x) - iv.expm1(-zeta * x)) / (2 * zeta)
    return math.sinh(zeta * x) / zeta


def _d1(row: _Row, x: Any, interval: bool) -> Any:
    """D(1) = (1 - a1)(1 - a2) > 0 written as a product/sum of positive terms."""
    ex = iv.expm1 if interval else math.expm1
    z = row.z_iv if interval else row.zeta
    if row.kind == "under":
        sin = iv.sin if interval else math.sin
        b = row.b_iv if interval else row.b
        e = ex(-z * x)
        return e * e + 4 * (e + 1) * sin(b * x / 2) ** 2
    if row.kind == "critical":
        return ex(-x) ** 2
    m = row.b_iv if interval else row.b
    return ex(-x / (z + m)) * ex(-(z + m) * x)


def _gr_impulse(row: _Row) -> list[ScalarFunction]:
    kappa = row.zeta - 1.0 / (2.0 * row.zeta)
    kappa_iv = row.z_iv - 1 / (2 * row.z_iv)

    def z0(x: float) -> float:
        ec, es = row.ecs(x)
        return ec + kappa * es

    def z0_iv(x: Any) -> Any:
        ec, es = row.ecs_iv(x)
        return ec + kappa_iv * es

    def slope_iv(x: Any) -> Any:
        ec, es = row.ecs_iv(x)
        return -(ec / (2 * row.z_iv) + es / 2)

    return [ScalarFunction("z0 - 1", lambda x: z0(x) - 1.0, lambda x: z0_iv(x) - 1, slope_iv, 1),
            ScalarFunction("z0 + 1", lambda x: z0(x) + 1.0, lambda x: z0_iv(x) + 1, slope_iv, -1)]


def _zoh(row: _Row, system: str) -> list[ScalarFunction]:
    sgn = -1 if system == "G" else 1       # h = sinh(zeta x)/zeta -+ S

    def h(x: float) -> float:
        return _sinh_over(row.zeta, x, False) + sgn * row.s_over_e(x, False)

    def h_iv(x: Any) -> Any:
        return _sinh_over(row.z_iv, x, True) + sgn * row.s_over_e(x, True)

    slope = None
    if system == "G":
        def slope(x: Any) -> Any:       # cosh(zeta x) - C(x) as sums/products of positive terms
            if row.kind == "under":
                return 2 * ((iv.expm1(row.z_iv * x / 2) - iv.expm1(-row.z_iv * x / 2)) / 2) ** 2 \
                    + 2 * iv.sin(row.b_iv * x / 2) ** 2
            if row.kind == "critical":
                return iv.exp(x) / 2 + iv.exp(-x) / 2 - 1
            zp, zm = (row.z_iv + row.b_iv) * x / 2, x / (2 * (row.z_iv + row.b_iv))
            return (iv.expm1(zp) - iv.expm1(-zp)) * (iv.expm1(zm) - iv.expm1(-zm)) / 2
    name = "N(-1) ~ sinh(zeta x)/zeta " + ("- S" if system == "G" else "+ S")
    return [ScalarFunction("N(1) ~ D(1)", lambda x: _d1(row, x, False), lambda x: _d1(row, x, True), None, -1),
            ScalarFunction(name, h, h_iv, slope, -1)]


def _gr_tustin(row: _Row) -> list[ScalarFunction]:
    z, z_iv = row.zeta, row.z_iv
    return [ScalarFunction("z1 - 1", lambda x: -2.0 * x / (4.0 * z + x), lambda x: -2 * x / (4 * z_iv + x), None, 1),
            ScalarFunction("z1 + 1", lambda x: 8.0 * z / (4.0 * z + x), lambda x: 8 * z_iv / (4 * z_iv + x), None, -1)]


def crossing_functions(system: str, method: str, zeta: float) -> list[ScalarFunction]:
    """The crossing functions of (system, method) along the row ``zeta``.

    Empty where the zeros are structural (G impulse: 0; G Tustin: -1).
    """
    row = _Row(float(zeta))
    if method == "impulse":
        return _gr_impulse(row) if system == "Gr" else []
    if method == "zoh":
        return _zoh(row, system)
    return _gr_tustin(row) if system == "Gr" else []
