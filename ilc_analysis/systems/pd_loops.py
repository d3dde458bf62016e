"""The per-joint linearized loops: G(s) (eq. 7) and Gr(s) (eq. 9).

Closing the PD law (4) around the double integrator that computed torque
and DOB leave behind gives, for each joint,

    q~ = G (u_ILC + (kd s + kp) r + (1 - Q) d),   G = 1 / (s^2 + kd s + kp),

so the map from the command-based ILC input r is Gr = (kd s + kp) G.
The symbolic derivation is in :mod:`proofs.ilc_error_propagation`; here
the loops are built numerically in state space.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ilc_analysis import paper
from ilc_analysis.systems.lti import Lti
from ilc_analysis.arguments import positive_float

__all__ = ["PdGains", "loop_G", "loop_Gr", "paper_gains"]


@dataclass(frozen=True)
class PdGains:
    """PD gains of one joint.

    Parameters
    ----------
    kp : float
        Proportional gain kp > 0 in 1/s^2.
    kd : float
        Derivative gain kd > 0 in 1/s.
    """

    kp: float
    kd: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "kp", positive_float("kp", self.kp))
        object.__setattr__(self, "kd", positive_float("kd", self.kd))

    @classmethod
    def from_wn_zeta(cls, wn_rad_s: float, zeta: float) -> "PdGains":
        """Gains giving natural frequency ``wn_rad_s`` (rad/s) and damping ``zeta``."""
        wn = positive_float("wn_rad_s", wn_rad_s)
        z = positive_float("zeta", zeta)
        return cls(kp=wn * wn, kd=2.0 * z * wn)

    @classmethod
    def critically_damped(cls, kp: float) -> "PdGains":
        """Gains with kd = 2 sqrt(kp) (zeta = 1)."""
        kp = positive_float("kp", kp)
        return cls(kp=kp, kd=2.0 * np.sqrt(kp))

    @property
    def wn_rad_s(self) -> float:
        """Natural frequency sqrt(kp) in rad/s."""
        return float(np.sqrt(self.kp))

    @property
    def zeta(self) -> float:
        """Damping ratio kd / (2 sqrt(kp))."""
        return float(self.kd / (2.0 * np.sqrt(self.kp)))

    def is_critically_damped(self, *, rtol: float = 1e-9) -> bool:
        """kd^2 == 4 kp within ``rtol`` (relative to 4 kp)."""
        return bool(abs(self.kd * self.kd - 4.0 * self.kp) <= rtol * 4.0 * self.kp)


def _gains(gains: PdGains | None, kp: Any, kd: Any) -> PdGains:
    return gains if gains is not None else PdGains(kp=kp, kd=kd)


def loop_G(gains: PdGains | None = None, *, kp: Any = None, kd: Any = None) -> Lti:
    """G(s) = 1 / (s^2 + kd s + kp), controllable canonical realization."""
    g = _gains(gains, kp, kd)
    a = np.array([[0.0, 1.0], [-g.kp, -g.kd]])
    return Lti(a, [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]], None, "G", "continuous")


def loop_Gr(gains: PdGains | None = None, *, kp: Any = None, kd: Any = None) -> Lti:
    """Gr(s) = (kd s + kp) / (s^2 + kd s + kp), same realization, C = [kp, kd]."""
    g = _gains(gains, kp, kd)
    a = np.array([[0.0, 1.0], [-g.kp, -g.kd]])
    return Lti(a, [[0.0], [1.0]], [[g.kp, g.kd]], [[0.0]], None, "Gr", "continuous")


def paper_gains() -> tuple[PdGains, ...]:
    """The paper's six joints: Kp, Kd of Section IV."""
    return tuple(PdGains(kp=p, kd=d) for p, d in zip(paper.KP, paper.KD))
