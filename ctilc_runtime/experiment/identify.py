"""The plant the arm presents to the ILC, identified from logged trials, and the ILC condition on it.

Estimator (stated): a lifted least-squares fit of the impulse response
------------------------------------------------------------------------
Between consecutive trials the repetitive disturbance cancels and both trials start from the same
state, so per joint, exactly in the lifted (lower-triangular Toeplitz) form,

    Delta e^k = e^{k+1} - e^k = T(Delta v^k) h + (n^{k+1} - n^k),    Delta v^k = v^{k+1} - v^k,

with h the first m samples of the impulse response of the plant v -> q~ (an FIR model: the loop's
response must have decayed within m samples) and n the non-repetitive part.  Per joint (SISO: the
other joints' inputs enter as part of the noise) the pairs are stacked and h is the least-squares
solution (SVD of the stacked lifted matrix); H(f) = sum_k h_k e^{-j 2 pi f k T} on the grid f = i / (m T).

Confidence: with the residual variance s^2 (dof = rows - m) the covariance of h is
s^2 (A^T A)^-1; at each f the 2 x 2 covariance S_f of (Re H, Im H) gives the ellipse
(x - H)^T S_f^-1 (x - H) <= 2 F_{2, dof; p}, which holds the true response with probability p for
Gaussian white residuals (the standard linear-regression confidence region); the reported
``radius`` is the circle around it, sqrt(2 F lambda_max(S_f)) (conservative).  The residual's lag-1
autocorrelation is reported: a coloured noise makes the region too small.  On ILC logs Delta v^k was
learned from e^k, so the noise of trial k enters both sides -- a bias of order S_nn / (|P|^2 S_dv),
small while the learned input dominates the noise.  That holds for the first pair (trial 0 has no
input; trial 1's was learned once from e^0, mostly the repetitive error) and fails for the later
ones: the law removes the repetitive part by the contraction each trial, so v^{k+1} - v^k soon is
mostly the noise of trial k learned back.  On synthetic logs of a known plant (tests) the first pair
alone covers the truth at the nominal rate and the later pairs pull it down, so
:func:`ctilc_runtime.experiment.validate_logs.validate_set` fits the first pair by default
(``pairs="all"`` uses every consecutive pair).  The Welch/H1 estimator was tried first and
rejected: with 2 s trials its segments (256 samples) are as short as the loop's memory, and the
segment-boundary leakage and the window's resolution put the truth outside its confidence circle at
most frequencies below the robust-filter cutoff (tests/test_trial_logs.py checks the fit instead).

The ILC condition on the identified plant
-----------------------------------------
At each grid frequency (f > 0) the error operator E = Q (1 + sign K P) of the law is bounded over the
confidence circle exactly:

    |Q| max(|1 + sign K H| - |K| r, 0)  <=  |E|  <=  |Q| (|1 + sign K H| + |K| r),

so ``hinf_upper`` = the max of the right side over the grid and ``holds`` = hinf_upper < 1.  This is a
statement at the identified frequencies with confidence p (not a certificate between grid points, and
not a proof: it is data).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
import scipy.stats as st
from numpy.typing import NDArray

from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.ilc.convergence import LearningLaw, learner_stability
from ilc_analysis.ilc.laws import frequency_terms
from ilc_analysis.systems.lti import Lti

__all__ = ["FrfEstimate", "IdentifiedCondition", "default_fir_samples", "identify_frf", "condition_on_identified",
           "ESTIMATOR"]

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

#: What :func:`identify_frf` computes, for reports.
ESTIMATOR = ("lifted least-squares FIR fit per joint of the trial-to-trial differences Delta e = T(Delta v) h "
             "(SVD of the lifted matrix), confidence circle from the regression covariance and the F distribution")


@dataclass(frozen=True, eq=False)
class FrfEstimate:
    """An identified frequency response of one joint (v -> q~).

    Attributes
    ----------
    f_hz : ndarray (m,)
        Frequencies (Hz), DC excluded: i / (m T).
    h : ndarray (m,) complex
        Estimated response (rad per rad/s^2 control-based, rad/rad command-based).
    radius : ndarray (m,)
        Radius of the confidence circle at ``confidence`` (inf where the data do not determine H).
    snr : ndarray (m,)
        |H| / radius (below 1: the data cannot tell H from 0).
    dof : int
        Residual degrees of freedom (rows - m).
    confidence : float
    fir_samples : int
    residual_lag1 : float
        Lag-1 autocorrelation of the residual (0 for white; coloured noise makes the region too small).
    pairs_used : int
    """

    f_hz: FloatArray
    h: ComplexArray
    radius: FloatArray
    snr: FloatArray
    dof: int
    confidence: float
    fir_samples: int
    residual_lag1: float
    pairs_used: int

    def contains(self, h_true: ComplexArray) -> NDArray[np.bool_]:
        """Whether ``h_true`` (at ``f_hz``) lies inside the confidence circle."""
        return np.abs(np.asarray(h_true) - self.h) <= self.radius

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        fin = lambda x: [float(v) if np.isfinite(v) else None for v in x]  # noqa: E731
        return {"f_hz": self.f_hz.tolist(), "re": self.h.real.tolist(), "im": self.h.imag.tolist(),
                "magnitude": np.abs(self.h).tolist(), "radius": fin(self.radius), "snr": fin(self.snr),
                "dof": self.dof, "confidence": self.confidence, "fir_samples": self.fir_samples,
                "residual_lag1": self.residual_lag1, "pairs_used": self.pairs_used}


def default_fir_samples(n_samples: int, dt_s: float) -> int:
    """FIR length m: 0.5 s of impulse response (the PD + DOB loops settle in < 0.2 s), at most a quarter trial."""
    m = min(int(round(0.5 / dt_s)), n_samples // 4)
    if m < 16:
        raise InvalidParameter(f"trial length: expected at least 64 samples to identify a frequency response, "
                               f"got {n_samples}")
    return m


#: Largest stacked regression matrix (entries): 3e7 float64 = 240 MB; beyond it the first pairs (and of a trial
#: longer than MAX_ENTRIES / m samples, its first samples) that fit are used.
MAX_ENTRIES = 30_000_000


def _svd_of_regression(xs: Sequence[FloatArray], y: FloatArray, m: int,
                       scale: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Singular values and right vectors of A / scale (A the stacked lifted matrices of ``xs``) and U^T y.

    SVD, not the normal equations: A^T A squares the condition number, and its rounding turns the weakly
    excited directions into eigenvalues of either sign; the singular values keep them small and positive,
    so their (large) variance is what the radius reports.  The SVD is taken of R from a Householder QR of
    [A / scale, y] done in place (LAPACK dgeqrf): A = Q R has A's singular values and right vectors, and
    Q^T y is R's last column, so neither U (rows x m) nor a copy of A is ever formed -- one matrix of
    MAX_ENTRIES doubles at most.
    """
    import scipy.linalg as sla

    rows = xs[0].size
    aug = np.zeros((rows * len(xs), m + 1), order="F")        # Fortran order: factorized in place, no copy
    for p, x in enumerate(xs):
        block = aug[p * rows:(p + 1) * rows]
        for k in range(m):
            block[k:, k] = x[:rows - k] / scale
        block[:, m] = y[p * rows:(p + 1) * rows]
    lwork = int(sla.lapack.dgeqrf_lwork(aug.shape[0], aug.shape[1])[0])      # blocked (the minimum is unblocked)
    qr, _tau, _work, info = sla.lapack.dgeqrf(aug, lwork=max(lwork, aug.shape[1]), overwrite_a=1)
    if info != 0:
        raise InvalidParameter(f"trial pairs: the lifted regression could not be factorized (LAPACK info {info})")
    r = np.triu(qr[:m + 1])
    u_r, sv, vt = np.linalg.svd(r[:m, :m])
    return sv, vt, u_r.T @ r[:m, m]


def identify_frf(dv: Sequence[FloatArray], de: Sequence[FloatArray], *, dt_s: float, fir_samples: int | None = None,
                 confidence: float = 0.95) -> FrfEstimate:
    """Lifted least-squares estimate of one joint's response from trial-pair differences (module docstring).

    Parameters
    ----------
    dv, de : sequences of ndarray (n,)
        Delta v and Delta e of each trial pair (same length n).
    dt_s : float
        Sampling period (s).
    fir_samples : int, keyword-only, optional
        FIR length m (default :func:`default_fir_samples`); also sets the grid f = i / (m T).
    confidence : float, keyword-only
        Probability of the confidence region.
    """
    if len(dv) < 1 or len(dv) != len(de):
        raise InvalidParameter(f"trial pairs: expected at least one (Delta v, Delta e) pair, got {len(dv)}")
    if not 0.0 < confidence < 1.0:
        raise InvalidParameter(f"confidence: expected a probability in (0, 1), got {confidence!r}")
    n = np.asarray(dv[0]).size
    m = default_fir_samples(n, dt_s) if fir_samples is None else int(fir_samples)
    if not 16 <= m <= n // 2:
        raise InvalidParameter(f"fir_samples: expected an integer in [16, {n // 2}] (half the trial), got {fir_samples!r}")
    # A prefix of a lifted convolution is exact (Delta e[:k] depends on Delta v[:k] only), so a long trial is fit
    # on its first MAX_ENTRIES / m samples: the regression stays within MAX_ENTRIES (issue 27: 1e6 samples
    # reached 5.1 GB).
    rows = min(n, MAX_ENTRIES // m)
    pairs = max(1, min(len(dv), MAX_ENTRIES // (rows * m)))
    xs = [np.asarray(x, dtype=np.float64)[:rows] for x in dv[:pairs]]
    y = np.concatenate([np.asarray(x, dtype=np.float64)[:rows] for x in de[:pairs]])
    scale = max(float(np.max(np.abs(x))) for x in xs) or 1.0          # column scaling only (exact)
    sv, vt, u_qty = _svd_of_regression(xs, y, m, scale)
    ok = sv > 0.0                                                        # a zero singular value: H undetermined
    h = vt[ok].T @ (u_qty[ok] / sv[ok]) / scale
    resid = y - np.concatenate([np.convolve(x, h)[:rows] for x in xs])   # A h: the lifted convolution
    dof = y.size - m
    s2 = float(resid @ resid) / dof
    f_hz = np.arange(1, m // 2 + 1) / (m * dt_s)
    f_hz = f_hz[f_hz < 0.5 / dt_s]
    phase = 2 * np.pi * np.outer(f_hz, np.arange(m)) * dt_s
    rows = np.stack([np.cos(phase), -np.sin(phase)], axis=1) @ vt.T     # (f, 2, m) in the right singular basis
    proj = rows[..., ok] / (sv[ok] * scale)
    lam = np.linalg.eigvalsh(s2 * np.einsum("fim,fjm->fij", proj, proj))[:, -1]
    if not np.all(ok):
        lam = np.where(np.any(np.abs(rows[..., ~ok]) > 0, axis=(1, 2)), np.inf, lam)
    radius = np.sqrt(2.0 * st.f.ppf(confidence, 2, dof) * np.maximum(lam, 0.0))
    hf = np.exp(-1j * phase) @ h
    lag1 = float(resid[1:] @ resid[:-1] / max(float(resid @ resid), 1e-300))
    return FrfEstimate(f_hz, hf, radius, np.abs(hf) / np.maximum(radius, 1e-300), int(dof), float(confidence), m,
                       lag1, pairs)


def trial_differences(v: Sequence[FloatArray], e: Sequence[FloatArray]) -> tuple[list[FloatArray], list[FloatArray]]:
    """(Delta v^k, Delta e^k) of consecutive trials, inputs zero-padded to the error's length."""
    n = np.asarray(e[0]).shape[0]
    pad = lambda x: np.concatenate([np.asarray(x), np.zeros((n - np.asarray(x).shape[0],) + np.shape(x)[1:])])  # noqa: E731
    dv = [pad(v[k + 1]) - pad(v[k]) for k in range(len(v) - 1)]
    de = [np.asarray(e[k + 1]) - np.asarray(e[k]) for k in range(len(e) - 1)]
    return dv, de


@dataclass(frozen=True)
class IdentifiedCondition:
    """||Q (1 + sign K P)|| over the confidence circles of an identified P (module docstring).

    ``hinf_upper`` is the max over the whole grid (fail closed: where the data do not determine P the
    circle is wide); ``hinf_lower`` and ``hinf_upper_below_cutoff`` only over the frequencies below the
    robust filter's cutoff, where the learned input excites the plant and the fit is checked against a
    known plant (above it the input change is mostly learned noise, which biases H beyond its circle,
    so a lower bound there could claim a violation the plant does not have).
    """

    hinf_lower: float
    hinf_upper: float
    hinf_upper_below_cutoff: float
    peak_hz: float
    holds: bool
    model_within_confidence: float
    reason: str = ""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {k: (v if not isinstance(v, float) or np.isfinite(v) else None) for k, v in self.__dict__.items()}


def condition_on_identified(law: LearningLaw, est: FrfEstimate, *, model: Lti | None = None,
                            below_hz: float | None = None) -> IdentifiedCondition:
    """Bounds of |E| on the identified plant; ``model_within_confidence`` = fraction of the frequencies
    below ``below_hz`` (default: all) where ``model`` lies inside the confidence circle."""
    w = 2.0 * np.pi * est.f_hz
    q = law.q.freqresp(w)
    s, k = frequency_terms(law, w)                          # E = Q (s + k H); filter laws: s = 1, k = sign zL
    centre = np.abs(s + k * est.h)
    with np.errstate(invalid="ignore"):                    # 0 * inf where |Q| underflows: bounded by |Q| = 0
        upper = np.nan_to_num(np.abs(q) * (centre + np.abs(k) * est.radius), nan=0.0, posinf=np.inf)
    lower = np.abs(q) * np.maximum(centre - np.abs(k) * est.radius, 0.0)
    sel = est.f_hz < (below_hz if below_hz is not None else np.inf)
    i = int(np.argmax(upper))
    frac = float("nan")
    if model is not None and np.any(sel):
        frac = float(np.mean(est.contains(model.freqresp(w))[sel]))
    hu = float(upper[i])
    holds = bool(np.isfinite(hu) and hu < 1.0)
    why = "" if holds else (f"max over the identified frequencies of |Q|(|1 - zLH| + |zL| r) = {hu:.4g} at "
                            f"{est.f_hz[i]:.4g} Hz: not < 1 (|H| / r there {est.snr[i]:.3g})")
    learner = learner_stability(law)
    if learner is not None and not learner.holds:       # the frequency bound needs a stable L (review finding)
        holds, why = False, f"fails closed: learning filter not stable: {learner.reason}"
    band_lo = float(np.max(lower[sel])) if np.any(sel) else float("nan")
    band_hi = float(np.max(upper[sel])) if np.any(sel) else float("nan")
    return IdentifiedCondition(band_lo, hu, band_hi, float(est.f_hz[i]), holds, frac, why)
