"""Numeric check of one PD gain pair: properties of impulse-invariant
G_bar and Gr_bar for any gains, critically damped or not.

The state-space route (:func:`~ilc_analysis.systems.discretize.impulse_invariant`
and the Rosenbrock pencil) is used here; the closed form of
:mod:`ilc_analysis.systems.second_order` is its vectorized twin, and tests check
that the two agree.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ilc_analysis.systems.discretize import impulse_invariant
from ilc_analysis.exceptions import ImplausibleSamplingWarning, InvalidParameter
from ilc_analysis.systems.pd_loops import PdGains, loop_G, loop_Gr
from ilc_analysis.systems.properties import DEFAULT_TOL, SystemProperties, system_properties
from ilc_analysis.verdicts.pathological_sampling import InvertibilityVerdict, SamplingVerdict, invertibility_verdict, sampling_verdict
from ilc_analysis.arguments import deprecated_alias, positive_float
from ilc_analysis.results import ShortRepr

__all__ = ["GainCheck", "check_gain_pair", "warn_implausible_sampling", "MAX_PLAUSIBLE_WN_T"]


@dataclass(frozen=True, repr=False)
class GainCheck(ShortRepr):
    """Verdicts of the lemma's conclusions for one (kp, kd, T).

    Attributes
    ----------
    gains : PdGains
        The gains checked.
    dt_s : float
        Sampling period in seconds.
    G, Gr : SystemProperties
        Properties of G_bar and Gr_bar.
    sampling : SamplingVerdict or None
        Pathological-sampling verdict (shared poles of G and Gr).
    invertibility : dict of InvertibilityVerdict
        ``{"G": ..., "Gr": ...}``: gain and condition of L = (z P)^{-1}.
    """

    gains: PdGains
    dt_s: float
    G: SystemProperties
    Gr: SystemProperties
    sampling: SamplingVerdict | None = None
    invertibility: dict[str, InvertibilityVerdict] = field(default_factory=dict)

    @property
    def critically_damped(self) -> bool:
        """kd^2 == 4 kp within a relative 1e-9."""
        return self.gains.is_critically_damped()

    @property
    def lemma_holds(self) -> bool:
        """The lemma's conclusions: both minimum phase with relative degrees 1 (G_bar) and 0 (Gr_bar)."""
        return (self.G.minimum_phase.holds and self.Gr.minimum_phase.holds
                and self.G.relative_degree == 1 and self.Gr.relative_degree == 0)

    @property
    def holds(self) -> bool:
        """:attr:`lemma_holds`, sampling not pathological, and both practically invertible (``check``'s exit code)."""
        return (self.lemma_holds and not (self.sampling is not None and self.sampling.pathological)
                and all(v.holds for v in self.invertibility.values()))

    passes = deprecated_alias("passes", "lemma_holds")
    usable = deprecated_alias("usable", "holds")

    def _summary_items(self) -> list[tuple[str, Any]]:
        return [("kp", self.gains.kp), ("kd", self.gains.kd), ("dt_s", self.dt_s), ("zeta", self.gains.zeta),
                ("lemma_holds", self.lemma_holds), ("holds", self.holds)]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (the ``ctilc check --json`` contract)."""
        return {
            "kp": self.gains.kp, "kd": self.gains.kd, "T": self.dt_s,
            "zeta": self.gains.zeta, "wn_rad_s": self.gains.wn_rad_s,
            "critically_damped": self.critically_damped,
            "G": self._loop_dict("G"), "Gr": self._loop_dict("Gr"), "passes": self.lemma_holds, "usable": self.holds,
        }

    def _loop_dict(self, name: str) -> dict[str, Any]:
        out = getattr(self, name).to_dict()
        if self.sampling is not None:
            out["sampling"] = {"pathological": self.sampling.pathological, "reason": self.sampling.reason,
                               "rho": self.sampling.rho, "wd_T": self.sampling.wd_T}
        if name in self.invertibility:
            out["invertibility"] = self.invertibility[name].to_dict()
        return out


def check_gain_pair(kp: Any, kd: Any, dt_s: Any, *, tol: float = DEFAULT_TOL) -> GainCheck:
    """Properties of impulse-invariant G_bar and Gr_bar for (kp, kd, T).

    Parameters
    ----------
    kp, kd : float
        PD gains, > 0 (1/s^2 and 1/s).
    dt_s : float
        Sampling period T in seconds, > 0.
    tol : float, keyword-only
        Boundary tolerance (:mod:`ilc_analysis.systems.properties`).

    Returns
    -------
    GainCheck

    Examples
    --------
    >>> check_gain_pair(3600, 120, 1e-3).holds
    True
    """
    gains = PdGains(kp=kp, kd=kd)
    t = positive_float("dt_s", dt_s)
    _representable(gains, t)
    warn_implausible_sampling(gains, t)
    try:
        g = system_properties(impulse_invariant(loop_G(gains), t).with_label("G_bar"), tol=tol)
        gr = system_properties(impulse_invariant(loop_Gr(gains), t).with_label("Gr_bar"), tol=tol)
    except InvalidParameter:
        raise InvalidParameter(f"kp, kd, dt_s: expected values whose sampled loop is representable in floating point "
                               f"(exp(A T) overflows), got kp={gains.kp:g}, kd={gains.kd:g}, dt_s={t:g}") from None
    inv = {"G": invertibility_verdict(impulse_invariant(loop_G(gains), t)),
           "Gr": invertibility_verdict(impulse_invariant(loop_Gr(gains), t))}
    return GainCheck(gains, t, g, gr, sampling_verdict(gains, t), inv)


#: Largest wn T that is a plausible sampling of a PD loop: beyond it a period of one sample is longer
#: than the loop's time constant 1/wn (the paper samples at wn T = 0.06).
MAX_PLAUSIBLE_WN_T = 1.0


def warn_implausible_sampling(gains: PdGains, dt_s: float) -> bool:
    """Warn (:class:`~ilc_analysis.exceptions.ImplausibleSamplingWarning`) when wn T > 1; True if it did.

    The lemma is proven for every T, so such a period is checked, not refused; but it usually means a
    period given in milliseconds where seconds were meant (T = 1 for 1 ms).
    """
    x = gains.wn_rad_s * dt_s
    if x <= MAX_PLAUSIBLE_WN_T:
        return False
    warnings.warn(f"dt_s: wn*T = {x:.3g} > {MAX_PLAUSIBLE_WN_T:g} (wn = {gains.wn_rad_s:.4g} rad/s, T = {dt_s:g} s): "
                  f"one sample is longer than the loop's time constant; is T in seconds?",
                  ImplausibleSamplingWarning, stacklevel=3)
    return True


def _representable(gains: PdGains, t: float) -> None:
    """Refuse subnormal inputs and products that overflow or underflow float64 (named)."""
    tiny = np.finfo(float).tiny
    for name, v in (("kp", gains.kp), ("kd", gains.kd), ("dt_s", t)):
        if v < tiny:
            raise InvalidParameter(f"{name}: expected a normal float64 >= {tiny:.3g} (subnormal values underflow), "
                                   f"got {v:g}")
    with np.errstate(over="ignore", under="ignore"):
        terms = {"kp": (4.0 * gains.kp, gains.kp * t * t), "kd": (gains.kd * gains.kd, gains.kd * t)}
    for name, (big, scaled) in terms.items():
        if not np.isfinite(big):
            raise InvalidParameter(f"{name}: expected a value whose loop coefficients are finite in float64 "
                                   f"(overflow), got {getattr(gains, name):g}")
        if scaled < tiny:
            raise InvalidParameter(f"dt_s: expected a period with {name} T^{2 if name == 'kp' else 1} a normal float64 "
                                   f"(underflow), got dt_s={t:g}")
