"""The plant the arm presents to the ILC, identified from logged trials, and the ILC condition on it.

Estimator (stated): Welch cross-spectral H1 estimate with scipy.signal
-----------------------------------------------------------------------
Between consecutive trials the repetitive disturbance cancels, so per joint

    Delta e^k = e^{k+1} - e^k = P Delta v^k + (n^{k+1} - n^k),    Delta v^k = v^{k+1} - v^k,

with P the plant v -> q~ and n the non-repetitive part.  Per joint (SISO: the other joints' inputs
enter as part of the noise) the frequency response is the H1 estimate

    H(f) = S_{dv,de}(f) / S_{dv,dv}(f)

from :func:`scipy.signal.csd` and :func:`scipy.signal.welch` (Hann window, ``nperseg`` samples, no
overlap, no detrending), the spectra averaged over the segments of every trial pair (n_d segments in
all); the coherence is gamma^2 = |S_{dv,de}|^2 / (S_{dv,dv} S_{de,de}).

Confidence: the circle of radius

    r(f)^2 = 2 / (2 n_d - 2) * F_{2, 2 n_d - 2; p} * (1 - gamma^2) * S_{de,de} / S_{dv,dv}

around H contains the true response with probability p (Bendat & Piersol, *Random Data*, 4th ed.,
2010, section 9.2.5, the joint confidence region of gain and phase of the H1 estimate; Goodman's
complex-F result).  It assumes the noise uncorrelated with Delta v; on ILC logs Delta v^k was learned
from e^k, so the noise of trial k enters both -- a bias of order S_nn / (|P|^2 S_{dv,dv}) that is
small while the learned input dominates the noise, which the coherence reports.

The ILC condition on the identified plant
-----------------------------------------
At each estimated frequency (f > 0) the error operator E = Q (1 + sign K P) of the law is bounded over
the confidence circle exactly:

    |Q| max(|1 + sign K H| - |K| r, 0)  <=  |E|  <=  |Q| (|1 + sign K H| + |K| r),

so ``hinf_upper`` = the max of the right side over the grid and ``holds`` = hinf_upper < 1.  This is a
statement at the identified frequencies with confidence p (not a certificate between grid points, and
not a proof: it is data).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
import scipy.signal as sig
import scipy.stats as st
from numpy.typing import NDArray

from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.ilc import LearningLaw
from ilc_analysis.systems import Lti

__all__ = ["FrfEstimate", "IdentifiedCondition", "default_nperseg", "identify_frf", "condition_on_identified",
           "ESTIMATOR"]

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

#: What :func:`identify_frf` computes, for reports.
ESTIMATOR = ("H1 = S_dv,de / S_dv,dv per joint from trial-to-trial differences (scipy.signal.csd / welch, Hann, "
             "no overlap), confidence circle of Bendat & Piersol from the coherence and the F distribution")


@dataclass(frozen=True, eq=False)
class FrfEstimate:
    """An identified frequency response of one joint (v -> q~).

    Attributes
    ----------
    f_hz : ndarray (m,)
        Frequencies (Hz), DC excluded.
    h : ndarray (m,) complex
        H1 estimate (rad per rad/s^2 control-based, rad/rad command-based).
    radius : ndarray (m,)
        Radius of the confidence circle at ``confidence``.
    coherence : ndarray (m,)
        gamma^2 in [0, 1].
    n_averages : int
        Segments averaged (n_d).
    confidence : float
    nperseg : int
    """

    f_hz: FloatArray
    h: ComplexArray
    radius: FloatArray
    coherence: FloatArray
    n_averages: int
    confidence: float
    nperseg: int

    def contains(self, h_true: ComplexArray) -> NDArray[np.bool_]:
        """Whether ``h_true`` (at ``f_hz``) lies inside the confidence circle."""
        return np.abs(np.asarray(h_true) - self.h) <= self.radius

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"f_hz": self.f_hz.tolist(), "re": self.h.real.tolist(), "im": self.h.imag.tolist(),
                "magnitude": np.abs(self.h).tolist(), "radius": self.radius.tolist(),
                "coherence": self.coherence.tolist(), "n_averages": self.n_averages,
                "confidence": self.confidence, "nperseg": self.nperseg}


def default_nperseg(n_samples: int) -> int:
    """The largest power of two giving at least 4 segments per trial (at least 16 samples)."""
    if n_samples < 64:
        raise InvalidParameter(f"trial length: expected at least 64 samples to identify a frequency response, "
                               f"got {n_samples}")
    return int(2 ** np.floor(np.log2(n_samples / 4)))


def identify_frf(dv: Sequence[FloatArray], de: Sequence[FloatArray], *, dt_s: float, nperseg: int | None = None,
                 confidence: float = 0.95) -> FrfEstimate:
    """H1 estimate of one joint from input and error differences of trial pairs (module docstring).

    Parameters
    ----------
    dv, de : sequences of ndarray (n,)
        Delta v and Delta e of each trial pair (same length n).
    dt_s : float
        Sampling period (s).
    nperseg : int, keyword-only, optional
        Segment length (default :func:`default_nperseg`).
    confidence : float, keyword-only
        Probability of the confidence circle.
    """
    if len(dv) < 1 or len(dv) != len(de):
        raise InvalidParameter(f"trial pairs: expected at least one (Delta v, Delta e) pair, got {len(dv)}")
    if not 0.0 < confidence < 1.0:
        raise InvalidParameter(f"confidence: expected a probability in (0, 1), got {confidence!r}")
    n = np.asarray(dv[0]).size
    nseg = default_nperseg(n) if nperseg is None else int(nperseg)
    if not 16 <= nseg <= n:
        raise InvalidParameter(f"nperseg: expected an integer in [16, {n}] (the trial length), got {nperseg!r}")
    opts = dict(fs=1.0 / dt_s, window="hann", nperseg=nseg, noverlap=0, detrend=False)
    pxx = pyy = pxy = 0.0
    for x, y in zip(dv, de):
        f, sxx = sig.welch(x, **opts)
        _, syy = sig.welch(y, **opts)
        _, sxy = sig.csd(x, y, **opts)
        pxx, pyy, pxy = pxx + sxx, pyy + syy, pxy + sxy
    keep = f > 0
    f, pxx, pyy, pxy = f[keep], pxx[keep], pyy[keep], pxy[keep]
    n_d = len(dv) * (n // nseg)
    tiny = np.finfo(float).tiny
    h = pxy / np.maximum(pxx, tiny)
    coh = np.clip(np.abs(pxy) ** 2 / np.maximum(pxx * pyy, tiny), 0.0, 1.0)
    dof = 2 * n_d - 2
    if dof < 2:
        raise InvalidParameter(f"trial pairs: expected at least 2 segments in all for a confidence region, got {n_d}")
    fq = st.f.ppf(confidence, 2, dof)
    radius = np.sqrt(2.0 / dof * fq * (1.0 - coh) * pyy / np.maximum(pxx, tiny))
    return FrfEstimate(f, h, radius, coh, n_d, float(confidence), nseg)


def trial_differences(v: Sequence[FloatArray], e: Sequence[FloatArray]) -> tuple[list[FloatArray], list[FloatArray]]:
    """(Delta v^k, Delta e^k) of consecutive trials, inputs zero-padded to the error's length."""
    n = np.asarray(e[0]).shape[0]
    pad = lambda x: np.concatenate([np.asarray(x), np.zeros((n - np.asarray(x).shape[0],) + np.shape(x)[1:])])  # noqa: E731
    dv = [pad(v[k + 1]) - pad(v[k]) for k in range(len(v) - 1)]
    de = [np.asarray(e[k + 1]) - np.asarray(e[k]) for k in range(len(e) - 1)]
    return dv, de


@dataclass(frozen=True)
class IdentifiedCondition:
    """||Q (1 + sign K P)|| over the confidence circles of an identified P (module docstring)."""

    hinf_lower: float
    hinf_upper: float
    peak_hz: float
    holds: bool
    model_within_confidence: float
    reason: str = ""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return dict(self.__dict__)


def condition_on_identified(law: LearningLaw, est: FrfEstimate, *, model: Lti | None = None,
                            below_hz: float | None = None) -> IdentifiedCondition:
    """Bounds of |E| on the identified plant; ``model_within_confidence`` = fraction of the frequencies
    below ``below_hz`` (default: all) where ``model`` lies inside the confidence circle."""
    w = 2.0 * np.pi * est.f_hz
    q = law.q.freqresp(w)
    k = law.k.freqresp(w)
    centre = np.abs(1.0 + law.sign * k * est.h)
    upper = np.abs(q) * (centre + np.abs(k) * est.radius)
    lower = np.abs(q) * np.maximum(centre - np.abs(k) * est.radius, 0.0)
    i = int(np.argmax(upper))
    frac = float("nan")
    if model is not None:
        sel = est.f_hz < (below_hz if below_hz is not None else np.inf)
        if np.any(sel):
            frac = float(np.mean(est.contains(model.freqresp(w))[sel]))
    hu = float(upper[i])
    holds = bool(np.isfinite(hu) and hu < 1.0)
    why = "" if holds else (f"max over the identified frequencies of |Q|(|1 - zLH| + |zL| r) = {hu:.4g} at "
                            f"{est.f_hz[i]:.4g} Hz: not < 1 (coherence there {est.coherence[i]:.3g})")
    return IdentifiedCondition(float(np.max(lower)), hu, float(est.f_hz[i]), holds, frac, why)
