"""Bode data of the sampled PD + DOB loop broken at the plant input, with its gain and phase margins.

The loop of :mod:`ilc_analysis.dob.sampled_loop` broken where the plant's
input gain beta = 1/alpha acts has the loop gain L(z) = -beta H(z) in the
negative-feedback convention (:class:`~ilc_analysis.dob.sampled_loop.LoopFactor`,
det(zI - A) = det(zI - a0)(1 - beta H)).  On the unit circle z = e^{j w T}:

* a gain crossover is where |L| = 1; the phase margin there is
  180 deg - |arg L| (the phase distance to -1, the convention of
  :func:`ilc_analysis.dob.robust.loop_margins`), the smallest over the
  crossovers is reported;
* a phase crossover is where arg L = -180 deg (mod 360), i.e. H is real and
  positive; the gain margin there is -20 log10 |L| dB, and the loop's gain
  margin is the smallest positive one (how much the loop gain may grow).
  The PD + DOB loop has three integrators (the plant's two, the DOB's one),
  so its phase starts at -270 deg and it is conditionally stable: a phase
  crossover below the gain crossover, with |L| > 1, bounds how much the
  loop gain may DROP (``gain_reduction_margin_db``, the smallest
  20 log10 |L| > 0 there).  Growing the loop gain by k is the inertia ratio
  alpha / k, so for a loop stable at alpha the two margins are
  -20 log10(alpha_lo / alpha) and 20 log10(alpha_hi / alpha) with
  (alpha_lo, alpha_hi) of :func:`ilc_analysis.dob.robust.alpha_stability_interval`
  (tests/test_loop_responses.py checks both identities).

Crossovers are found on a log grid of frequencies and refined by Brent's
method on the same response.

References
----------
Franklin, Powell and Workman, Digital Control of Dynamic Systems, 3rd ed.
(1998), section 7.4 (gain and phase margins of sampled loops).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from ilc_analysis.arguments import positive_float
from ilc_analysis.exceptions import InvalidParameter, InvalidType
from ilc_analysis.dob.sampled_loop import LoopFactor
from ilc_analysis.results import ShortRepr

__all__ = ["LoopBode", "loop_bode", "N_BODE_POINTS"]

FloatArray = NDArray[np.float64]

#: Frequencies of the default grid (log-spaced from 0.1 Hz to Nyquist).
N_BODE_POINTS = 800


def _fin(x: float | None) -> float | None:
    return None if x is None or not np.isfinite(x) else float(x)


@dataclass(frozen=True, eq=False, repr=False)
class LoopBode(ShortRepr):
    """Frequency response of L = -beta H of one sampled loop and its margins.

    Attributes
    ----------
    f_hz : ndarray
        Frequencies (Hz), ascending, up to Nyquist.
    magnitude_db : ndarray
        20 log10 |L(e^{j 2 pi f T})| (dB).
    phase_deg : ndarray
        arg L, unwrapped along the grid, shifted so that the lowest frequency lies in (-360, 0] (deg).
    alpha : float
        Inertia ratio M_true / M_nominal of the loop (beta = 1/alpha).
    delay_samples : int
        Computation delay of the loop (samples).
    gain_crossover_hz : float or None
        Gain crossover with the smallest phase margin (Hz); None without a crossover.
    phase_margin_deg : float or None
        Smallest phase distance to -1 over the gain crossovers (deg).
    phase_crossover_hz : float or None
        Phase crossover of the gain margin (Hz); None when no phase crossover has |L| < 1.
    gain_margin_db : float or None
        Smallest -20 log10 |L| > 0 over the phase crossovers (dB): how much the loop gain may grow;
        None: no such crossover on the grid.
    reduction_crossover_hz : float or None
        Phase crossover of the gain-reduction margin (Hz).
    gain_reduction_margin_db : float or None
        Smallest 20 log10 |L| > 0 over the phase crossovers (dB): how much the loop gain may drop.
    """

    f_hz: FloatArray
    magnitude_db: FloatArray
    phase_deg: FloatArray
    alpha: float
    delay_samples: int
    gain_crossover_hz: float | None
    phase_margin_deg: float | None
    phase_crossover_hz: float | None
    gain_margin_db: float | None
    reduction_crossover_hz: float | None = None
    gain_reduction_margin_db: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """The margins, JSON-ready (the curves are figure data, not written)."""
        return {"alpha": self.alpha, "delay_samples": self.delay_samples,
                "gain_crossover_hz": _fin(self.gain_crossover_hz), "phase_margin_deg": _fin(self.phase_margin_deg),
                "phase_crossover_hz": _fin(self.phase_crossover_hz), "gain_margin_db": _fin(self.gain_margin_db),
                "reduction_crossover_hz": _fin(self.reduction_crossover_hz),
                "gain_reduction_margin_db": _fin(self.gain_reduction_margin_db)}


def _grid(f_hz: Any, nyquist_hz: float) -> FloatArray:
    if f_hz is None:
        return np.geomspace(0.1, nyquist_hz, N_BODE_POINTS)
    f = np.asarray(f_hz, dtype=np.float64)
    if f.ndim != 1 or f.size < 2 or np.any(np.diff(f) <= 0) or f[0] <= 0 or f[-1] > nyquist_hz * (1 + 1e-12):
        raise InvalidParameter(f"f_hz: expected at least 2 ascending frequencies in (0, {nyquist_hz:g}] Hz, "
                               f"got {f.size} values")
    return f


def _refine(fun: Any, f: FloatArray, values: FloatArray) -> list[float]:
    """Frequencies where ``values`` (``fun`` on the grid ``f``) changes sign, refined by Brent's method."""
    idx = np.flatnonzero(np.sign(values[:-1]) * np.sign(values[1:]) < 0)
    return [float(brentq(fun, f[i], f[i + 1], xtol=1e-12, rtol=1e-12)) for i in idx]


def _margins(h_of: Any, beta: float, f: FloatArray, h: NDArray[np.complex128]) -> tuple:
    """(gain crossover, phase margin, (phase crossover, gain margin), (its crossover, gain-reduction margin))
    of L = -beta H on the grid ``f``."""
    level = np.log(np.abs(h)) + np.log(beta)                   # log |L|: zero at a gain crossover
    gains = _refine(lambda x: float(np.log(abs(h_of(x))) + np.log(beta)), f, level)
    pm = cross = None
    for fc in gains:
        dist = 180.0 - abs(float(np.degrees(np.angle(-h_of(fc)))))
        if pm is None or dist < pm:
            pm, cross = dist, fc
    phases = [fp for fp in _refine(lambda x: float(h_of(x).imag), f, h.imag) if h_of(fp).real > 0.0]
    if h[-1].real > 0.0 and abs(h[-1].imag) <= 1e-12 * abs(h[-1]):
        phases.append(float(f[-1]))                            # H real at Nyquist: a crossover there
    up: tuple[float | None, float | None] = (None, None)
    down: tuple[float | None, float | None] = (None, None)
    for fp in phases:
        margin = -20.0 * float(np.log10(beta * abs(h_of(fp))))
        if margin > 0.0 and (up[1] is None or margin < up[1]):
            up = (fp, margin)
        elif margin < 0.0 and (down[1] is None or -margin < down[1]):
            down = (fp, -margin)
    return cross, pm, up, down


def loop_bode(fac: LoopFactor, *, alpha: float = 1.0, f_hz: Any = None) -> LoopBode:
    """Bode data and margins of ``fac`` at the inertia ratio ``alpha`` (module docstring).

    Parameters
    ----------
    fac : LoopFactor
        The sampled loop (:func:`ilc_analysis.dob.sampled_loop.loop_factor`).
    alpha : float, keyword-only
        Inertia ratio M_true / M_nominal (> 0).
    f_hz : array_like, keyword-only, optional
        Ascending frequencies in (0, Nyquist] Hz (default :data:`N_BODE_POINTS` log-spaced from 0.1 Hz).

    Returns
    -------
    LoopBode

    Examples
    --------
    >>> from ilc_analysis.systems.pd_loops import PdGains
    >>> from ilc_analysis.dob.observer import design_q
    >>> from ilc_analysis.dob.sampled_loop import loop_factor
    >>> b = loop_bode(loop_factor(PdGains(3600, 120), design_q(2, 15.0), dt_s=1e-3, delay_samples=1))
    >>> round(b.phase_margin_deg), b.gain_margin_db > 0
    (41, True)
    """
    if not isinstance(fac, LoopFactor):
        raise InvalidType(f"fac: expected a LoopFactor (ilc_analysis.dob.loop_factor), got {type(fac).__name__}")
    a = positive_float("alpha", alpha)
    beta = 1.0 / a
    f = _grid(f_hz, 0.5 / fac.dt_s)
    ol = fac.open_loop()
    h = np.asarray(ol.freqresp(2 * np.pi * f), dtype=complex)
    h_of = lambda x: complex(ol.freqresp(2 * np.pi * np.array([x]))[0])  # noqa: E731
    cross, pm, up, down = _margins(h_of, beta, f, h)
    lg = -beta * h
    phase = np.degrees(np.unwrap(np.angle(lg)))
    phase -= 360.0 * np.ceil(phase[0] / 360.0)                 # the lowest frequency in (-360, 0]
    with np.errstate(divide="ignore"):
        mag = 20.0 * np.log10(np.abs(lg))
    return LoopBode(f, mag, phase, a, fac.delay_samples, cross, pm, up[0], up[1], down[0], down[1])
