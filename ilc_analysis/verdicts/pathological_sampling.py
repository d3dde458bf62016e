"""Pathological sampling and the gain of the plant inversion the learning filter applies.

Sampling.  The PD loop's continuous poles p1, p2 = -zeta wn +/- j wd map to
a_i = exp(p_i T).  Two distinct poles whose images coincide (wd T = k pi,
k >= 1) make the sampled loop lose a mode: G_bar's gain T phi,
phi = (a1 - a2) / (p1 - p2) = exp(-zeta wn T) sin(wd T) / wd, vanishes.  The
distance used is the ratio of the images' separation to its unaliased
value, ``rho = |a1 - a2| / (|p1 - p2| T |a1|) = |sin(wd T)| / (wd T)``
(1 for wd T -> 0, 0 exactly at wd T = k pi).  Sampling is called
*pathological* when ``rho < SAMPLING_RHO_MIN = 1e-3``: the inverse then
amplifies by more than 1e3 over the unaliased design, three decimal digits
of the data lost to the sampling alone.

Invertibility.  L = (z P)^{-1} multiplies the recorded error by
||(z P)^{-1}||_inf at its peak; relative errors of the data (float64
roundoff eps, quantization) are amplified by the condition number
``kappa = ||P||_inf ||(z P)^{-1}||_inf``.  The limit is
``COND_LIMIT = 1 / sqrt(eps) ~ 6.7e7``: above it more than half of the
float64 digits of the learning update are roundoff.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.ilc.filters import learning_operator
from ilc_analysis.systems.pd_loops import PdGains
from ilc_analysis.norms.certified import linf_norm
from ilc_analysis.systems.lti import as_lti
from ilc_analysis.results import ShortRepr

__all__ = ["SamplingVerdict", "InvertibilityVerdict", "sampling_verdict", "invertibility_verdict",
           "SAMPLING_RHO_MIN", "COND_LIMIT"]

SAMPLING_RHO_MIN = 1e-3
COND_LIMIT = 1.0 / np.sqrt(np.finfo(float).eps)


@dataclass(frozen=True, repr=False)
class SamplingVerdict(ShortRepr):
    """Whether sampling at T maps two distinct poles onto (nearly) one point.

    Attributes
    ----------
    pathological : bool
        rho < SAMPLING_RHO_MIN.
    rho : float
        |sin(wd T)| / (wd T) (1 for real or repeated poles).
    wd_T : float
        Damped natural frequency times T (0 for real poles).
    reason : str
        The decisive fact.
    """

    pathological: bool
    rho: float
    wd_T: float
    reason: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"pathological": self.pathological, "rho": self.rho, "wd_T": self.wd_T, "reason": self.reason,
                "rho_min": SAMPLING_RHO_MIN}


def sampling_verdict(gains: PdGains, dt_s: float) -> SamplingVerdict:
    """Pathological-sampling verdict of the PD loop 1/(s^2 + kd s + kp) sampled at ``dt_s``."""
    disc = gains.kd * gains.kd - 4.0 * gains.kp
    if disc >= 0:
        return SamplingVerdict(False, 1.0, 0.0, "real poles: their images exp(p T) are distinct (exp is injective on R)")
    wd_t = 0.5 * np.sqrt(-disc) * dt_s
    rho = float(abs(np.sin(wd_t)) / wd_t)
    k = int(np.round(wd_t / np.pi))
    if rho < SAMPLING_RHO_MIN:
        return SamplingVerdict(True, rho, float(wd_t),
                               f"pathological sampling: wd T = {wd_t:.10g} is within {abs(wd_t - k * np.pi):.3g} of "
                               f"{k} pi, the images exp(p1 T), exp(p2 T) nearly coincide (rho = {rho:.3g} < "
                               f"{SAMPLING_RHO_MIN:g})")
    return SamplingVerdict(False, rho, float(wd_t), f"non-pathological: wd T = {wd_t:.6g}, rho = |sin(wd T)|/(wd T) = "
                                                    f"{rho:.3g} >= {SAMPLING_RHO_MIN:g}")


@dataclass(frozen=True, repr=False)
class InvertibilityVerdict(ShortRepr):
    """Gain of the plant inversion L = (z P)^{-1} and its condition number.

    Attributes
    ----------
    holds : bool
        P minimum phase and kappa <= COND_LIMIT.
    gain : float or None
        Verified upper bound of ||(z P)^{-1}||_inf (None when P is not invertible).
    plant_gain : float or None
        Verified upper bound of ||P||_inf.
    condition : float or None
        plant_gain * gain.
    reason : str
        The decisive fact.
    """

    holds: bool
    gain: float | None
    plant_gain: float | None
    condition: float | None
    reason: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"holds": self.holds, "gain": self.gain, "plant_gain": self.plant_gain, "condition": self.condition,
                "condition_limit": COND_LIMIT, "reason": self.reason}


def invertibility_verdict(plant: Any) -> InvertibilityVerdict:
    """Invertibility verdict of a discrete SISO plant for L = (z P)^{-1}."""
    p = as_lti(plant)
    try:
        k = learning_operator(p)
    except InvalidParameter as exc:
        return InvertibilityVerdict(False, None, None, None, f"not invertible by plant inversion: {exc}")
    inv, fwd = linf_norm(k.causal), linf_norm(p)
    if not (inv.verified and fwd.verified):
        return InvertibilityVerdict(False, None, None, None, "inverse gain not verified: "
                                    + (inv.verified_by if not inv.verified else fwd.verified_by))
    cond = fwd.upper * inv.upper
    if not cond <= COND_LIMIT:
        return InvertibilityVerdict(False, inv.upper, fwd.upper, cond,
                                    f"practically not invertible: ||(zP)^-1||_inf = {inv.upper:.4g}, condition "
                                    f"||P|| ||(zP)^-1|| = {cond:.4g} > {COND_LIMIT:.3g} = 1/sqrt(eps)")
    return InvertibilityVerdict(True, inv.upper, fwd.upper, cond,
                                f"||(zP)^-1||_inf = {inv.upper:.4g}, condition {cond:.4g} <= {COND_LIMIT:.3g}")
