"""Gains for a new arm in the paper's structure, designed from the analysis itself.

The rule (per joint, for the sampling period T, the configured delay d and
the joint's inertia-ratio range [a_min, a_max] widened to
[0.8 a_min, 1.25 a_max] for robustness):

0. **Normalised plant.**  Under computed torque with a nominal model M0 the
   joint's loop gain is 1/alpha (alpha = true / nominal inertia), so the
   phase margin of a PD loop depends on alpha, not on wn (18 deg at every
   wn for alpha = 16).  The gains are therefore scaled by the joint's
   central ratio a_c = sqrt(a_min a_max): kp = a_c wn^2, kd = 2 a_c wn, a
   loop critically damped with natural frequency wn at alpha = a_c.  Only
   the spread a_max / a_min matters then: a uniform inertia error (a file
   without its drives' armature, a payload) never makes a design
   impossible.  a_c = 1 gives the paper's kd = 2 sqrt(kp).
1. **PD**: the largest wn on a
   log grid of :data:`N_WN` points in [:data:`WN_MIN_RAD_S`, 0.1 / T]
   (0.1 / T: the paper's upper end, its joint 6 has wn T = 0.105) for which
   the sampled PD loop without DOB is stable with a worst-case phase margin
   >= :data:`PD_PHASE_MARGIN_DEG` over the widened range.
2. **DOB** (second-order Butterworth Q, Tustin): cutoff = min(2 wn / 2 pi,
   0.5 x the largest cutoff keeping the sampled PD + DOB loop stable with a
   worst-case phase margin >= :data:`DOB_PHASE_MARGIN_DEG` over the widened
   range).  2 wn / 2 pi is the paper's median ratio of DOB cutoff to PD
   bandwidth (1.4-2.5 over its six joints); the factor 0.5 keeps a margin
   of two on the stability bound of :func:`ilc_analysis.dob.cutoff.max_stable_cutoff`.
3. **ILC robust filter** (second-order Butterworth, causal): the largest
   cutoff in [1 Hz, 4 wn / 2 pi] for which the sampled ILC condition of
   BOTH types (plant-inversion law of the impulse-invariant nominal)
   satisfies hinf_upper <= 1 - :data:`ILC_MARGIN` at both ends of the
   widened range, by bisection (:data:`N_BISECT` steps) on the cutoff.

Every figure is checked again, independently of this module, by
:func:`ilc_analysis.analysis.analyze` on the designed configuration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ilc_analysis.systems.discretize import impulse_invariant
from ilc_analysis.dob.observer import design_q
from ilc_analysis.dob.cutoff import max_stable_cutoff
from ilc_analysis.dob.robust import loop_margins
from ilc_analysis import limits
from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.ilc.convergence import convergence, make_law
from ilc_analysis.ilc.filters import robust_filter
from ilc_analysis.systems.pd_loops import PdGains, loop_G, loop_Gr
from ilc_analysis.dob.sampled_loop import discretize_dob, loop_factor, sampled_loop
from ilc_analysis.arguments import nonneg_int, positive_float
from ilc_analysis.results import ShortRepr

__all__ = ["JointDesign", "design_joint", "normalised_gains", "RULE", "WN_MIN_RAD_S", "PD_PHASE_MARGIN_DEG",
           "DOB_PHASE_MARGIN_DEG", "ILC_MARGIN"]

WN_MIN_RAD_S = 10.0
N_WN = 12
PD_PHASE_MARGIN_DEG = 45.0
DOB_PHASE_MARGIN_DEG = 30.0
ILC_MARGIN = 0.1
N_BISECT = 10
ROBUST_WIDEN = (0.8, 1.25)
RULE = ("PD on the normalised plant (kp = a_c wn^2, kd = 2 a_c wn, a_c = sqrt(alpha_min alpha_max): critically "
        "damped at the joint's central inertia ratio) with the largest wn <= 0.1/T keeping a 45 deg worst-case phase "
        "margin (PD alone); "
        "DOB cutoff = min(2 wn/2pi, half the largest cutoff keeping a 30 deg worst-case phase margin); "
        "ILC robust cutoff = the largest in [1 Hz, 4 wn/2pi] with hinf_upper <= 0.9 for both ILC types; "
        "worst case over the joint's inertia-ratio range widened by x0.8 / x1.25 and the configured delay")


@dataclass(frozen=True, repr=False)
class JointDesign(ShortRepr):
    """Designed gains and cutoffs of one joint, with the figures that decided them.

    Attributes
    ----------
    kp, kd : float
        PD gains (1/s^2, 1/s).
    wn_rad_s : float
        Natural frequency (rad/s).
    dob_cutoff_hz, ilc_cutoff_hz : float
        Cutoffs of Q_DOB and of the ILC robust filter (Hz).
    pd_phase_margin_deg : float
        Worst-case phase margin of the PD loop at the chosen wn.
    dob_max_pm_cutoff_hz : float or None
        Largest DOB cutoff with the DOB phase margin (the bound halved).
    ilc_hinf_upper : dict
        ``{"control": h, "command": h}`` at the chosen ILC cutoff (worst of both range ends).
    alpha_range : tuple of float
        The widened inertia-ratio range the design holds for.
    alpha_center : float
        a_c = sqrt(a_min a_max) of the joint's range, the ratio the gains are scaled by
        (kp = a_c wn^2, kd = 2 a_c wn).
    """

    kp: float
    kd: float
    wn_rad_s: float
    dob_cutoff_hz: float
    ilc_cutoff_hz: float
    pd_phase_margin_deg: float
    dob_max_pm_cutoff_hz: float | None
    ilc_hinf_upper: dict[str, float]
    alpha_range: tuple[float, float]
    alpha_center: float = 1.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"kp": self.kp, "kd": self.kd, "wn_rad_s": self.wn_rad_s, "dob_cutoff_hz": self.dob_cutoff_hz,
                "ilc_robust_cutoff_hz": self.ilc_cutoff_hz, "pd_phase_margin_deg": self.pd_phase_margin_deg,
                "dob_max_pm_cutoff_hz": self.dob_max_pm_cutoff_hz, "ilc_hinf_upper": dict(self.ilc_hinf_upper),
                "alpha_range": list(self.alpha_range), "alpha_center": self.alpha_center}


def normalised_gains(wn_rad_s: float, alpha_center: float) -> PdGains:
    """kp = a_c wn^2, kd = 2 a_c wn: critically damped with natural frequency wn at inertia ratio a_c.

    Examples
    --------
    >>> g = normalised_gains(50.0, 4.0)
    >>> g.kp, g.kd
    (10000.0, 400.0)
    """
    return PdGains(alpha_center * wn_rad_s * wn_rad_s, 2.0 * alpha_center * wn_rad_s)


def _pd_margin(gains: PdGains, dt_s: float, lo: float, hi: float, delay: int) -> float:
    m = loop_margins(loop_factor(gains, None, dt_s=dt_s, delay_samples=delay), alpha_min=lo, alpha_max=hi)
    return float(m.worst_phase_margin_deg) if m.robust.holds and m.worst_phase_margin_deg is not None else -math.inf


def _ilc_worst(gains: PdGains, dob: Any, cutoff_hz: float, dt_s: float, lo: float, hi: float,
               delay: int) -> dict[str, float]:
    out = {}
    for kind, loop, inp in (("control", loop_G, "u_ilc"), ("command", loop_Gr, "r")):
        law = make_law(kind, impulse_invariant(loop(gains), dt_s), robust_filter(2, cutoff_hz, dt_s))
        verdicts = [convergence(law, sampled_loop(gains, dob, dt_s=dt_s, alpha=a, delay_samples=delay, input=inp),
                                grid_points=200) for a in (lo, hi)]
        # a verdict that fails closed (methods disagree) counts as unbounded; an interval only too wide to meet
        # the analysis' 1e-6 still has a verified upper end, which is all the design asks (<= 0.9): seen at
        # |E| ~ 1e-3 under a 1 Hz filter (relative gap 5e-6), where 0.9 is three orders of magnitude away
        out[kind] = max(v.hinf if not v.reason.startswith("fails closed") or
                        v.reason.startswith("fails closed: interval too wide") else math.inf for v in verdicts)
    return out


def _largest_wn(dt_s: float, lo: float, hi: float, delay: int, center: float) -> tuple[float, float]:
    """(wn, its worst-case PD phase margin): the largest wn of the grid keeping PD_PHASE_MARGIN_DEG (rule 1)."""
    for cand in np.geomspace(0.1 / dt_s, WN_MIN_RAD_S, N_WN):          # largest first
        pm = _pd_margin(normalised_gains(float(cand), center), dt_s, lo, hi, delay)
        if pm >= PD_PHASE_MARGIN_DEG:
            return float(cand), pm
    raise InvalidParameter(f"alpha_range: no wn in [{WN_MIN_RAD_S:g}, {0.1 / dt_s:g}] rad/s keeps a "
                           f"{PD_PHASE_MARGIN_DEG:g} deg phase margin for alpha in [{lo:.3g}, {hi:.3g}] (a spread "
                           f"of {hi / lo:.3g}, gains normalised by a_c = {center:.3g}: the inertia ratio varies "
                           f"too much along the trajectory)")


def design_joint(*, dt_s: float, alpha_range: tuple[float, float], delay_samples: int = 0,
                 normalise: bool = True) -> JointDesign:
    """Design one joint by the module's rule.

    Parameters
    ----------
    dt_s : float, keyword-only
        Sampling period T (s).
    alpha_range : (float, float), keyword-only
        The joint's inertia-ratio range (true / nominal inertia), before widening.
    delay_samples : int, keyword-only
        Computation delay (samples).
    normalise : bool, keyword-only
        Scale the gains by a_c = sqrt(a_min a_max) (rule 0); False: a_c = 1 (critically damped at
        alpha = 1, the rule before the normalised plant).

    Raises
    ------
    InvalidParameter
        When no wn, DOB or ILC cutoff on the search ranges meets the rule.
    """
    t = positive_float("dt_s", dt_s)
    d = nonneg_int("delay_samples", delay_samples)
    if d > limits.DESIGN_DELAY_SAMPLES[1]:
        raise InvalidParameter(f"delay_samples: expected at most {limits.DESIGN_DELAY_SAMPLES[1]} for a design (its "
                               f"exact stability test costs O((5 + delay)^6)), got {d}")
    a_lo, a_hi = (positive_float("alpha_range", a) for a in alpha_range)
    lo, hi = ROBUST_WIDEN[0] * min(a_lo, a_hi), ROBUST_WIDEN[1] * max(a_lo, a_hi)
    center = math.sqrt(min(a_lo, a_hi) * max(a_lo, a_hi)) if normalise else 1.0
    wn, pm = _largest_wn(t, lo, hi, d, center)
    gains = normalised_gains(wn, center)
    bound = max_stable_cutoff(gains, dt_s=t, alpha_min=lo, alpha_max=hi, delay_samples=d,
                              phase_margin_deg=DOB_PHASE_MARGIN_DEG, n_grid=24, rtol=1e-3)
    if bound.max_pm_cutoff_hz is None:
        raise InvalidParameter(f"alpha_range: no DOB cutoff keeps a {DOB_PHASE_MARGIN_DEG:g} deg phase margin "
                               f"for wn = {wn:.4g} rad/s and alpha in [{lo:.3g}, {hi:.3g}]")
    f_dob = float(f"{min(2 * wn / (2 * math.pi), 0.5 * bound.max_pm_cutoff_hz):.4g}")
    dob = discretize_dob(design_q(2, f_dob), dt_s=t, method="tustin")
    f_lo, f_hi = 1.0, min(4 * wn / (2 * math.pi), 0.45 / t)
    target = 1.0 - ILC_MARGIN
    if max(_ilc_worst(gains, dob, f_lo, t, lo, hi, d).values()) > target:
        raise InvalidParameter(f"alpha_range: even a 1 Hz ILC robust filter misses hinf <= {target:g} for "
                               f"alpha in [{lo:.3g}, {hi:.3g}]")
    if max(_ilc_worst(gains, dob, f_hi, t, lo, hi, d).values()) <= target:
        f_lo = f_hi
    else:
        for _ in range(N_BISECT):                                     # geometric bisection on the cutoff
            mid = math.sqrt(f_lo * f_hi)
            if max(_ilc_worst(gains, dob, mid, t, lo, hi, d).values()) <= target:
                f_lo = mid
            else:
                f_hi = mid
    step = 10.0 ** (math.floor(math.log10(f_lo)) - 2)
    f_ilc = math.floor(f_lo / step * (1 + 1e-12)) * step               # rounded down to 3 significant digits
    f_ilc = float(f"{f_ilc:.3g}")
    return JointDesign(gains.kp, gains.kd, wn, f_dob, f_ilc, pm, bound.max_pm_cutoff_hz,
                       _ilc_worst(gains, dob, f_ilc, t, lo, hi, d), (lo, hi), center)
