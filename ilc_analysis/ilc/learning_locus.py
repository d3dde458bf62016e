"""zLP on the complex plane: the Nyquist-style view of the ILC condition ||Q (1 - z L P)||_inf < 1.

At each frequency the condition |Q| |1 - zLP| < 1 says that zLP lies in the
disc of radius 1/|Q| around 1.  Where the robust filter passes (|Q| ~ 1,
below its cutoff) that is the convergence disc |1 - zLP| < 1; above the
cutoff |Q| shrinks, the disc grows and Q forgives what the plant inverse
gets wrong.  On the nominal model of the paper's plant-inversion law
zLP = 1 exactly (the centre of the disc); on the sampled loop the
controller drives, zLP wanders away from it.

:func:`learning_locus` evaluates zLP for any law of :mod:`ilc_analysis.ilc`:
with its infinite-trial symbol written E = Q (s + b P)
(:func:`ilc_analysis.ilc.laws.frequency_terms`), zLP is defined as
1 - s - b P, so that E = Q (1 - zLP) holds for every law (for a filter law
K = z^m H, s = 1 and zLP = -b P = z^m H P up to the toolkit's sign).

References
----------
Bristow, Tharayil and Alleyne, IEEE Control Systems Magazine 26(3), 2006,
eq. (13) and the frequency-domain robustness discussion around it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.ilc.laws import frequency_terms
from ilc_analysis.results import ShortRepr
from ilc_analysis.systems.lti import as_lti

__all__ = ["LearningLocus", "learning_locus"]

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]


@dataclass(frozen=True, eq=False, repr=False)
class LearningLocus(ShortRepr):
    """zLP(e^{j 2 pi f T}) of one law on one plant, with the robust filter's gain.

    Attributes
    ----------
    ilc_type : str or None
        "control" or "command" (None for a law without a type).
    f_hz : ndarray
        Frequencies (Hz), ascending, up to Nyquist.
    zlp : ndarray of complex
        1 - s - b P at each frequency (dimensionless): zLP of a filter law.
    q_gain : ndarray
        |Q(e^{j 2 pi f T})| (dimensionless; for a zero-phase Q the gain of the filtered pass).
    q_cutoff_hz : float
        The robust filter's -3 dB cutoff (Hz).
    """

    ilc_type: str | None
    f_hz: FloatArray
    zlp: ComplexArray
    q_gain: FloatArray
    q_cutoff_hz: float

    @property
    def error_gain(self) -> FloatArray:
        """|Q (1 - zLP)| at each frequency: the magnitude of the trial-to-trial operator E (dimensionless)."""
        return self.q_gain * np.abs(1.0 - self.zlp)

    @property
    def passband(self) -> NDArray[np.bool_]:
        """Frequencies at or below the robust filter's cutoff, where the disc |1 - zLP| < 1 applies."""
        return self.f_hz <= self.q_cutoff_hz

    @property
    def largest_distance_in_passband(self) -> float:
        """max |1 - zLP| below the cutoff (< 1: the locus stays inside the convergence disc there)."""
        inside = self.passband
        return float(np.max(np.abs(1.0 - self.zlp[inside]))) if np.any(inside) else float("nan")

    def to_dict(self) -> dict[str, Any]:
        """The summary figures, JSON-ready (the curve is figure data, not written)."""
        return {"ilc_type": self.ilc_type, "q_cutoff_hz": self.q_cutoff_hz,
                "largest_distance_in_passband": self.largest_distance_in_passband,
                "largest_error_gain_on_grid": float(np.max(self.error_gain))}


def learning_locus(law: Any, plant: Any, *, f_hz: Any) -> LearningLocus:
    """zLP of ``law`` on ``plant`` at ``f_hz`` (module docstring).

    Parameters
    ----------
    law : LearningLaw, GradientLaw or NormOptimalLaw
    plant : Lti or convertible
        The plant the law meets, e.g. a sampled loop (``SampledLoop.lti("u_ilc")``).
    f_hz : array_like, keyword-only
        Ascending frequencies in (0, Nyquist] Hz.

    Returns
    -------
    LearningLocus

    Examples
    --------
    >>> from ilc_analysis import PdGains, impulse_invariant, loop_G, make_law, robust_filter
    >>> import numpy as np
    >>> nominal = impulse_invariant(loop_G(PdGains(3600, 120)), 1e-3)
    >>> law = make_law("control", nominal, robust_filter(2, 20.0, 1e-3))
    >>> loc = learning_locus(law, nominal, f_hz=np.geomspace(0.1, 500, 50))
    >>> bool(np.allclose(loc.zlp, 1.0))
    True
    """
    sys = as_lti(plant)
    f = np.asarray(f_hz, dtype=np.float64)
    nyq = 0.5 / sys.dt_s
    if f.ndim != 1 or f.size < 2 or np.any(np.diff(f) <= 0) or f[0] <= 0 or f[-1] > nyq * (1 + 1e-12):
        raise InvalidParameter(f"f_hz: expected at least 2 ascending frequencies in (0, {nyq:g}] Hz, "
                               f"got {f.size} values")
    w = 2 * np.pi * f
    s, b = frequency_terms(law, w)
    zlp = 1.0 - np.asarray(s, complex) - np.asarray(b, complex) * np.asarray(sys.freqresp(w), complex)
    q = np.abs(np.asarray(law.q.freqresp(w), complex))
    return LearningLocus(getattr(law, "ilc_type", None), f, zlp, q, float(law.q.cutoff_hz))
