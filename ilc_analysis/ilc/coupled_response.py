"""sigma_max of the coupled trial-to-trial operator Q (I - z L P_W) over frequency.

The coupled condition of :mod:`ilc_analysis.ilc.coupled` is one number per
coupling sample, the certified peak ||E||_inf; :func:`coupled_response` gives
the curve behind it: the largest singular value of E(e^{j 2 pi f T}) on a
frequency grid, for W = M^-1 M0 frozen at each coupling sample.  The grid's
maximum never exceeds the certified upper bound (it is a lower bound of the
norm); with a diagonal W the operator is the six joints' own operators side
by side, so sigma_max is the largest of their |Q (1 - zLP)|
(tests/test_loop_responses.py checks both).

References
----------
Zhou, Doyle and Glover, Robust and Optimal Control (1996), section 4.3
(the H-infinity norm as the peak of sigma_max over frequency).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
from numpy.typing import NDArray

from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.ilc.convergence import LearningLaw
from ilc_analysis.ilc.coupled import coupled_error_operator
from ilc_analysis.dob.sampled_loop import LoopFactor
from ilc_analysis.norms.kernels import SigmaEvaluator
from ilc_analysis.results import ShortRepr

__all__ = ["CoupledResponse", "coupled_response"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False, repr=False)
class CoupledResponse(ShortRepr):
    """sigma_max(E(e^{j 2 pi f T})) of one ILC type at each distinct coupling sample.

    Attributes
    ----------
    ilc_type : str
        "control" or "command".
    f_hz : ndarray
        Frequencies (Hz), ascending.
    sigma_max : ndarray, shape (n_samples, n_f)
        Largest singular value of E at each frequency, one row per distinct W sample (dimensionless).
    times_s : ndarray, shape (n_samples,)
        Trajectory time of each sample (s).
    """

    ilc_type: str
    f_hz: FloatArray
    sigma_max: FloatArray
    times_s: FloatArray

    @property
    def sigma_max_db(self) -> FloatArray:
        """20 log10 sigma_max (dB; the convergence limit ||E||_inf = 1 is 0 dB)."""
        with np.errstate(divide="ignore"):
            return 20.0 * np.log10(self.sigma_max)

    @property
    def worst(self) -> int:
        """Row of the sample with the largest peak on the grid."""
        return int(np.argmax(np.max(self.sigma_max, axis=1)))

    @property
    def peak(self) -> float:
        """Largest sigma_max on the grid over every sample (a lower bound of the worst ||E||_inf)."""
        return float(np.max(self.sigma_max))

    @property
    def peak_hz(self) -> float:
        """Frequency of :attr:`peak` (Hz)."""
        return float(self.f_hz[int(np.argmax(self.sigma_max[self.worst]))])

    def to_dict(self) -> dict[str, Any]:
        """The summary figures, JSON-ready (the curves are figure data, not written)."""
        return {"ilc_type": self.ilc_type, "grid_peak": self.peak, "grid_peak_hz": self.peak_hz,
                "worst_time_s": float(self.times_s[self.worst]), "n_samples": int(self.times_s.size),
                "n_frequencies": int(self.f_hz.size)}


def coupled_response(laws: Sequence[LearningLaw], factors: Sequence[LoopFactor], couplings: Any, *,
                     times_s: Any, f_hz: Any) -> CoupledResponse:
    """sigma_max of Q (I - z L P_W) at ``f_hz`` for each distinct W of ``couplings`` (module docstring).

    Parameters
    ----------
    laws : sequence of LearningLaw
        One filter law per joint, one ILC type.
    factors : sequence of LoopFactor
        The joints' sampled loops.
    couplings : array_like, shape (n, J, J)
        W = M^-1 M0 at the coupling samples (repeated W are evaluated once).
    times_s : array_like, shape (n,), keyword-only
        Trajectory time of each sample (s).
    f_hz : array_like, keyword-only
        Ascending frequencies in (0, Nyquist] Hz.

    Returns
    -------
    CoupledResponse
    """
    ws = np.asarray(couplings, dtype=np.float64)
    ts = np.asarray(times_s, dtype=np.float64)
    if ws.ndim != 3 or ts.shape != (ws.shape[0],):
        raise InvalidParameter(f"couplings, times_s: expected shapes (n, J, J) and (n,), got {ws.shape} "
                               f"and {ts.shape}")
    f = np.asarray(f_hz, dtype=np.float64)
    nyq = 0.5 / factors[0].dt_s
    if f.ndim != 1 or f.size < 2 or np.any(np.diff(f) <= 0) or f[0] <= 0 or f[-1] > nyq * (1 + 1e-12):
        raise InvalidParameter(f"f_hz: expected at least 2 ascending frequencies in (0, {nyq:g}] Hz, "
                               f"got {f.size} values")
    seen: dict[bytes, int] = {}
    rows, times = [], []
    for w, t in zip(ws, ts):
        if w.tobytes() in seen:
            continue
        seen[w.tobytes()] = len(rows)
        e = coupled_error_operator(laws, factors, w)
        ev = SigmaEvaluator(*(np.atleast_2d(np.asarray(x, dtype=np.float64)) for x in (e.A, e.B, e.C, e.D)), e.dt)
        rows.append(ev(2 * np.pi * f))
        times.append(float(t))
    return CoupledResponse(laws[0].ilc_type, f, np.asarray(rows), np.asarray(times))
