"""Numeric check of one PD gain pair: properties of impulse-invariant
G_bar and Gr_bar for any gains, critically damped or not.

The state-space route (:func:`~ilc_analysis.discretize.impulse_invariant`
and the Rosenbrock pencil) is used here; the closed form of
:mod:`ilc_analysis.second_order` is its vectorized twin, and tests check
that the two agree.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from .discretize import impulse_invariant
from .exceptions import InvalidParameter
from .loops import PdGains, loop_G, loop_Gr
from .properties import DEFAULT_TOL, SystemProperties, system_properties
from .validation import positive_float

__all__ = ["GainCheck", "check_gain_pair"]


@dataclass(frozen=True)
class GainCheck:
    """Verdicts of the lemma's conclusions for one (kp, kd, T).

    Attributes
    ----------
    gains : PdGains
        The gains checked.
    dt_s : float
        Sampling period in seconds.
    G, Gr : SystemProperties
        Properties of G_bar and Gr_bar.
    """

    gains: PdGains
    dt_s: float
    G: SystemProperties
    Gr: SystemProperties

    @property
    def critically_damped(self) -> bool:
        """kd^2 == 4 kp within a relative 1e-9."""
        return self.gains.is_critically_damped()

    @property
    def passes(self) -> bool:
        """Both minimum phase with relative degrees 1 (G_bar) and 0 (Gr_bar)."""
        return (self.G.minimum_phase.holds and self.Gr.minimum_phase.holds
                and self.G.relative_degree == 1 and self.Gr.relative_degree == 0)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (the ``ctilc check --json`` contract)."""
        return {
            "kp": self.gains.kp, "kd": self.gains.kd, "T": self.dt_s,
            "zeta": self.gains.zeta, "wn_rad_s": self.gains.wn_rad_s,
            "critically_damped": self.critically_damped,
            "G": self.G.to_dict(), "Gr": self.Gr.to_dict(), "passes": self.passes,
        }


def check_gain_pair(kp: Any, kd: Any, dt_s: Any, *, tol: float = DEFAULT_TOL) -> GainCheck:
    """Properties of impulse-invariant G_bar and Gr_bar for (kp, kd, T).

    Parameters
    ----------
    kp, kd : float
        PD gains, > 0 (1/s^2 and 1/s).
    dt_s : float
        Sampling period T in seconds, > 0.
    tol : float, keyword-only
        Boundary tolerance (:mod:`ilc_analysis.properties`).

    Returns
    -------
    GainCheck

    Examples
    --------
    >>> check_gain_pair(3600, 120, 1e-3).passes
    True
    """
    gains = PdGains(kp=kp, kd=kd)
    t = positive_float("T", dt_s)
    try:
        g = system_properties(impulse_invariant(loop_G(gains), t).with_label("G_bar"), tol=tol)
        gr = system_properties(impulse_invariant(loop_Gr(gains), t).with_label("Gr_bar"), tol=tol)
    except InvalidParameter:
        raise InvalidParameter(f"kp, kd, T: expected values whose sampled loop is representable in floating point "
                               f"(exp(A T) overflows), got kp={gains.kp:g}, kd={gains.kd:g}, T={t:g}") from None
    return GainCheck(gains, t, g, gr)
