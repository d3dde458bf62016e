"""Beyond the lemma: where do the sampled PD loops stay minimum phase?

The lemma covers only critical damping (zeta = 1) and impulse invariance.
Here G and Gr are discretized by impulse invariance, ZOH and Tustin over
damping ratio zeta and normalized natural frequency wn*T (only these two
numbers matter: the loops are G(s) = 1/(s^2 + 2 zeta wn s + wn^2) and
scaling time by T leaves wn*T).  The margin

    m(zeta, wn T) = max |finite zero| - 1

is negative where the system is minimum phase.  The map of m is computed
on the grid from the closed forms of the zeros
(:mod:`ilc_analysis.verdicts.region_forms`), vectorized over the grid.

The boundary is *not* located from sign changes of m between grid points
(which misses an exit and re-entry inside one cell, as happens for small
damping near wn*T ~ 9.4-9.7).  Method: every finite zero is real, so a
zero crosses the unit circle only where a *crossing function* (the
numerator at z = +1 or z = -1, up to a positive factor, in closed form)
vanishes.  Along each row zeta the roots of every crossing function on
the whole wn*T range are isolated by interval bisection
(:mod:`ilc_analysis.norms.roots`, ``mpmath.iv``): a piece is accepted
only when the rigorous enclosure of the function excludes 0 (no root) or
the enclosure of its derivative excludes 0 (monotone: at most one root,
decided by the certified end signs).  Two crossings can therefore never
hide in one piece, whatever the grid; a piece that cannot be decided
down to a relative width of 1e-12 is reported in ``unresolved`` instead of
being dropped.  Each certified bracket is refined by Brent's method to
``xtol`` on log(wn*T).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ilc_analysis.systems.discretize import discretize
from ilc_analysis.norms.roots import isolate_roots, refine_root
from ilc_analysis.systems.pd_loops import PdGains, loop_G, loop_Gr
from ilc_analysis.systems.properties import DEFAULT_TOL, cluster_centroids
from ilc_analysis.verdicts.region_forms import crossing_functions, margin_grid
from ilc_analysis.arguments import positive_int
from ilc_analysis.results import ShortRepr

__all__ = ["RegionMap", "BoundaryPoint", "Unresolved", "zero_margin", "minimum_phase_region", "SYSTEMS"]

SYSTEMS = ("G", "Gr")
METHODS = ("impulse", "zoh", "tustin")


def zero_margin(system: str, method: str, zeta: float, wn_t: float) -> float:
    """max |finite zero| - 1 of the discretized ``system`` ("G" or "Gr"), per point.

    The state-space route (Rosenbrock pencil of the discretized loop), kept
    as an independent evaluation of one point.  Roots of a repeated cluster
    are replaced by their centroid (see :mod:`ilc_analysis.systems.properties`); a
    system without finite zeros gets -1.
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
    function: str = ""   # the crossing function that vanishes there


@dataclass(frozen=True)
class Unresolved:
    """A piece [wn_T_lo, wn_T_hi] of row zeta where a crossing could not be decided."""

    zeta: float
    wn_T_lo: float
    wn_T_hi: float
    function: str


@dataclass(frozen=True, repr=False)
class RegionMap(ShortRepr):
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
        Every crossing on the rows zeta (certified isolation, Brent-refined).
    verdict : str
        "minimum phase everywhere", "marginal everywhere", "never minimum
        phase" or "boundary" (then see ``boundary``).
    unresolved : list of Unresolved
        Pieces where the isolation could not decide (empty: the crossing
        list is complete).
    """

    system: str
    method: str
    zeta: NDArray[np.float64]
    wn_T: NDArray[np.float64]
    margin: NDArray[np.float64]
    boundary: list[BoundaryPoint] = field(default_factory=list)
    verdict: str = ""
    tolerance: float = DEFAULT_TOL
    unresolved: list[Unresolved] = field(default_factory=list)

    @property
    def certified(self) -> bool:
        """True when every crossing on the rows was isolated (nothing unresolved)."""
        return not self.unresolved

    def to_dict(self, *, with_grid: bool = False) -> dict[str, Any]:
        """JSON-ready summary (grid values only on request)."""
        out: dict[str, Any] = {
            "system": self.system, "method": self.method, "verdict": self.verdict,
            "zeta_range": [float(self.zeta[0]), float(self.zeta[-1])],
            "wn_T_range": [float(self.wn_T[0]), float(self.wn_T[-1])],
            "max_margin": float(np.max(self.margin)), "min_margin": float(np.min(self.margin)),
            "boundary": [{"zeta": b.zeta, "wn_T": b.wn_T, "direction": b.direction, "function": b.function}
                         for b in self.boundary],
            "certified": self.certified,
            "unresolved": [{"zeta": u.zeta, "wn_T": [u.wn_T_lo, u.wn_T_hi], "function": u.function}
                           for u in self.unresolved],
        }
        if with_grid:
            out["zeta"] = self.zeta.tolist()
            out["wn_T"] = self.wn_T.tolist()
            out["margin"] = self.margin.tolist()
        return out


def _classify(margin: np.ndarray, tol: float, crossings: bool) -> str:
    if crossings:
        return "boundary"
    if np.all(margin < -tol):
        return "minimum phase everywhere"
    if np.all(np.abs(margin) <= tol):
        return "marginal everywhere"
    if np.all(margin > tol):
        return "never minimum phase"
    return "boundary"


def _row_crossings(system: str, method: str, zeta: float, lo: float, hi: float,
                   xtol: float) -> tuple[list[BoundaryPoint], list[Unresolved]]:
    """Certified crossings of one row zeta on [lo, hi] (all crossing functions)."""
    points: list[BoundaryPoint] = []
    unresolved: list[Unresolved] = []
    for fn in crossing_functions(system, method, zeta):
        iso = isolate_roots(fn, lo, hi)
        for a, b, slope in iso.brackets:
            root = refine_root(fn, a, b, xtol=xtol)
            direction = "exits" if slope == fn.outside_sign else "enters"
            points.append(BoundaryPoint(float(zeta), float(root), direction, fn.name))
        unresolved += [Unresolved(float(zeta), a, b, fn.name) for a, b in iso.unresolved]
    points.sort(key=lambda p: p.wn_T)
    return points, unresolved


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
        Grid sizes.  The crossings are searched on every row zeta over the
        whole wn*T range, independently of ``n_wn_t``.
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
    margin = margin_grid(system, method, zeta, wn_t)
    boundary: list[BoundaryPoint] = []
    unresolved: list[Unresolved] = []
    for zt in zeta:
        pts, unres = _row_crossings(system, method, float(zt), float(wn_t[0]), float(wn_t[-1]), xtol)
        boundary += pts
        unresolved += unres
    verdict = _classify(margin, tol, bool(boundary))
    return RegionMap(system, method, zeta, wn_t, margin, boundary, verdict, tol, unresolved)
