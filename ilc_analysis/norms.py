"""Certified L-infinity norms with a dense-grid cross-check.

The certified value comes from python-control's ``linfnorm``, i.e. SLICOT
AB13DD (Bruinsma-Steinbuch / Boyd-Balakrishnan Hamiltonian-pencil
iteration), which returns the peak to a relative tolerance ``tol`` without
a frequency grid.  A grid evaluation (log-spaced plus linear up to
Nyquist) is reported beside it: the grid can only miss a peak, so
``grid_value <= value * (1 + tol)`` must hold, and a large gap means the
peak is narrower than the grid.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import control
import numpy as np

from .operators import Advanced
from .systems import as_lti

__all__ = ["NormResult", "linf_norm", "grid_norm"]


@dataclass(frozen=True)
class NormResult:
    """A certified L-infinity norm.

    Attributes
    ----------
    value : float
        Certified peak gain (AB13DD).
    peak_rad_s, peak_hz : float
        Frequency of the peak in rad/s and Hz.
    grid_value, grid_peak_hz : float
        Peak over the dense grid and where it is.
    tol : float
        Relative tolerance passed to AB13DD.
    method : str
        "slycot-ab13dd".
    """

    value: float
    peak_rad_s: float
    peak_hz: float
    grid_value: float
    grid_peak_hz: float
    tol: float
    method: str = "slycot-ab13dd"

    @property
    def grid_consistent(self) -> bool:
        """The grid never exceeds the certified value (beyond tolerance)."""
        # Absolute 1e-9: near-zero norms (exact inversion) are roundoff-dominated.
        return self.grid_value <= self.value * (1.0 + 10 * self.tol) + 1e-9

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        d = asdict(self)
        d["grid_consistent"] = self.grid_consistent
        return d


def _frequency_grid(dt_s: float | None, n: int) -> np.ndarray:
    if dt_s is None:
        return np.geomspace(1e-3, 1e6, n)
    nyq = np.pi / dt_s
    return np.unique(np.concatenate([np.geomspace(nyq * 1e-6, nyq, n // 2), np.linspace(0.0, nyq, n // 2)]))


def grid_norm(system: Any, *, n: int = 1000) -> tuple[float, float]:
    """Peak |H| over a dense grid: (value, frequency in rad/s)."""
    op = system if isinstance(system, Advanced) else Advanced.of(system) if as_lti(system).is_discrete else None
    sys = op.causal if op is not None else as_lti(system)
    w = _frequency_grid(sys.dt_s, n)
    mag = np.abs(sys.freqresp(w))
    i = int(np.argmax(mag))
    return float(mag[i]), float(w[i])


def linf_norm(system: Any, *, tol: float = 1e-10, grid_points: int = 1000) -> NormResult:
    """Certified L-infinity norm of a SISO system or :class:`Advanced` operator.

    Parameters
    ----------
    system : Lti, Advanced, python-control or scipy system
        For an ``Advanced`` operator the causal part is used (|z^m| = 1).
    tol : float, keyword-only
        Relative tolerance of AB13DD.
    grid_points : int, keyword-only
        Size of the cross-check grid.

    Returns
    -------
    NormResult

    References
    ----------
    SLICOT AB13DD; Bruinsma and Steinbuch, Systems & Control Letters 14 (1990).
    """
    sys = system.causal if isinstance(system, Advanced) else as_lti(system)
    value, peak = control.linfnorm(sys.to_control_ss(), tol=tol)
    gv, gw = grid_norm(sys, n=grid_points)
    return NormResult(float(value), float(peak), float(peak) / (2 * np.pi), gv, gw / (2 * np.pi), tol)
