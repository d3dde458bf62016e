"""Beyond the lemma: where do the sampled PD loops stay minimum phase?

The lemma covers only critical damping (zeta = 1) and impulse invariance.
Here G and Gr are discretized by impulse invariance, ZOH and Tustin over
damping ratio zeta and normalized natural frequency wn*T (only these two
numbers matter: the loops are G(s) = 1/(s^2 + 2 zeta wn s + wn^2) and
scaling time by T leaves wn*T).  The margin

    m(zeta, wn T) = max |finite zero| - 1

is negative where the system is minimum phase.  For each zeta on a grid
the sign changes of m along wn*T are bracketed on a log grid and then
refined by Brent's method (a bracketing, bisection-safe root finder), so
the boundary is located to ``xtol`` and not only to grid resolution.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from .discretize import discretize
from .loops import PdGains, loop_G, loop_Gr
from .properties import DEFAULT_TOL, cluster_centroids
from .validation import positive_int

__all__ = ["RegionMap", "BoundaryPoint", "zero_margin", "minimum_phase_region", "SYSTEMS"]

SYSTEMS = ("G", "Gr")
METHODS = ("impulse", "zoh", "tustin")


def zero_margin(system: str, method: str, zeta: float, wn_t: float) -> float:
    """max |finite zero| - 1 of the discretized ``system`` ("G" or "Gr").

    Roots of a repeated cluster are replaced by their centroid (see
    :mod:`ilc_analysis.properties`); a system without finite zeros gets -1.
    """
    gains = PdGains.from_wn_zeta(wn_t, zeta)       # T = 1: wn is wn*T
    loop = loop_G(gains) if system == "G" else loop_Gr(gains)
    zeros = cluster_centroids(discretize(loop, 1.0, method=method).zeros())
    return float(np.max(np.abs(zeros)) - 1.0) if zeros.size else -1.0


@dataclass(frozen=True)
class BoundaryPoint:
    """A point (zeta, wn*T) where a zero crosses the unit circle."""

    zeta: float
    wn_T: float
    direction: str   # "exits" when minimum phase is lost as wn*T grows, "enters" otherwise


@dataclass(frozen=True)
class RegionMap:
    """Minimum-phase map of one (system, method).

    Attributes
    ----------
    system, method : str
        "G"/"Gr" and "impulse"/"zoh"/"tustin".
    zeta, wn_T : ndarray
        Grid axes.
    margin : ndarray, shape (len(zeta), len(wn_T))
        max |zero| - 1 on the grid.
    boundary : list of BoundaryPoint
        Refined crossings.
    verdict : str
        "minimum phase everywhere", "marginal everywhere", "never minimum
        phase" or "boundary" (then see ``boundary``).
    """

    system: str
    method: str
    zeta: NDArray[np.float64]
    wn_T: NDArray[np.float64]
    margin: NDArray[np.float64]
    boundary: list[BoundaryPoint] = field(default_factory=list)
    verdict: str = ""
    tolerance: float = DEFAULT_TOL

    def to_dict(self, *, with_grid: bool = False) -> dict[str, Any]:
        """JSON-ready summary (grid values only on request)."""
        out: dict[str, Any] = {
            "system": self.system, "method": self.method, "verdict": self.verdict,
            "zeta_range": [float(self.zeta[0]), float(self.zeta[-1])],
            "wn_T_range": [float(self.wn_T[0]), float(self.wn_T[-1])],
            "max_margin": float(np.max(self.margin)), "min_margin": float(np.min(self.margin)),
            "boundary": [{"zeta": b.zeta, "wn_T": b.wn_T, "direction": b.direction} for b in self.boundary],
        }
        if with_grid:
            out["zeta"] = self.zeta.tolist()
            out["wn_T"] = self.wn_T.tolist()
            out["margin"] = self.margin.tolist()
        return out


def _classify(margin: np.ndarray, tol: float) -> str:
    if np.all(margin < -tol):
        return "minimum phase everywhere"
    if np.all(np.abs(margin) <= tol):
        return "marginal everywhere"
    if np.all(margin > tol):
        return "never minimum phase"
    return "boundary"


def _crossings(system: str, method: str, zeta: float, wn_t: np.ndarray, row: np.ndarray,
               xtol: float) -> list[BoundaryPoint]:
    out = []
    sign = np.sign(row)
    for i in np.nonzero(sign[:-1] * sign[1:] < 0)[0]:
        lo, hi = np.log(wn_t[i]), np.log(wn_t[i + 1])
        root = brentq(lambda u: zero_margin(system, method, zeta, float(np.exp(u))), lo, hi, xtol=xtol)
        out.append(BoundaryPoint(float(zeta), float(np.exp(root)), "exits" if row[i] < 0 else "enters"))
    return out


def minimum_phase_region(system: str, method: str, *, zeta_range: tuple[float, float] = (0.05, 10.0),
                         wn_t_range: tuple[float, float] = (1e-3, 10.0), n_zeta: int = 41,
                         n_wn_t: int = 121, xtol: float = 1e-10, tol: float = DEFAULT_TOL) -> RegionMap:
    """Map the minimum-phase region of one discretized loop.

    Parameters
    ----------
    system : {"G", "Gr"}
        Which loop.
    method : {"impulse", "zoh", "tustin"}
        Discretization.
    zeta_range, wn_t_range : (float, float), keyword-only
        Ranges of damping ratio and wn*T (log-spaced grids).
    n_zeta, n_wn_t : int, keyword-only
        Grid sizes.
    xtol : float, keyword-only
        Absolute tolerance on log(wn*T) of the refined boundary.
    tol : float, keyword-only
        Boundary tolerance on |z| (marginal band).

    Returns
    -------
    RegionMap
    """
    if system not in SYSTEMS:
        raise ValueError(f"system: expected one of {SYSTEMS}, got {system!r}")
    if method not in METHODS:
        raise ValueError(f"method: expected one of {METHODS}, got {method!r}")
    zeta = np.geomspace(*zeta_range, positive_int("n_zeta", n_zeta))
    wn_t = np.geomspace(*wn_t_range, positive_int("n_wn_t", n_wn_t))
    margin = np.array([[zero_margin(system, method, zt, w) for w in wn_t] for zt in zeta])
    margin_c = np.where(np.abs(margin) <= tol, 0.0, margin)
    boundary: list[BoundaryPoint] = []
    for zt, row in zip(zeta, margin_c):
        boundary += _crossings(system, method, float(zt), wn_t, row, xtol)
    return RegionMap(system, method, zeta, wn_t, margin, boundary, _classify(margin, tol), tol)
