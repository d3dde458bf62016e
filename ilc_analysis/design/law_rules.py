"""Stated design rules for the gains of every ILC law, from the nominal model alone.

The laws comparison on the arm (``ctilc reproduce``, section ``laws``) needs
gains for the P, PD, LTI, gradient and norm-optimal laws.  They are set by
the rules below from each joint's nominal impulse-invariant model P_nom
(G_bar for control-based, Gr_bar for command-based ILC, the models the
paper's inversion law inverts), never tuned on a run's result; the
analysis then certifies (or refutes) each law on the sampled loop.

With P_nom(1) its DC gain, m its relative degree and ||P_nom||_inf its
peak magnitude (maximum over a grid of :data:`GRID_POINTS` frequencies;
a design figure, not a verdict):

* ``p``:   gamma = KAPPA / P_nom(1): learns the fraction KAPPA of the
  low-frequency error per trial (|1 - gamma z^m P_nom| = 1 - KAPPA at DC).
* ``pd``:  gamma_p + gamma_d (1 - z^-1) matches KAPPA times the first-order
  expansion of (z^m P_nom)^-1 at z = 1 in w = 1 - z^-1:
  gamma_p = KAPPA a0, gamma_d = KAPPA a1, a0 = 1 / P_nom(1),
  a1 = d/dw (z^m P_nom)^-1 at w = 0 = -a0 (m + sum 1/(1 - z_i) - sum 1/(1 - p_i))
  (z_i, p_i the zeros and poles of P_nom; d/dw = z^2 d/dz, z = 1).
* ``lti``: the P-type gain through a first-order low-pass at
  :data:`LTI_POLE_HZ`: L = gamma z^m (1 - a) z / (z - a), a = exp(-2 pi f T)
  (``ilc.l_num = [1 - a, 0]``, ``ilc.l_den = [1, -a]``, ``ilc.gain`` = gamma).
* ``gradient``: beta = 1 / ||P_nom||_inf^2, the middle of the nominal
  monotonicity range 0 < beta ||P_nom||_inf^2 < 2.
* ``norm_optimal``: w_e = 1, w_v = 0, w_dv = EPS ||P_nom||_inf^2: at the
  peak of |P_nom| the nominal learning gain w_e |P|^2 / (w_e |P|^2 + w_dv)
  is 1 / (1 + EPS).

The paper's robust filter Q and advance are kept for every law.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ilc_analysis.config.schema import Config
from ilc_analysis.systems.discretize import impulse_invariant
from ilc_analysis.ilc.laws import relative_degree
from ilc_analysis.systems.pd_loops import PdGains, loop_G, loop_Gr
from ilc_analysis.systems.lti import as_lti

__all__ = ["KAPPA", "LTI_POLE_HZ", "EPS", "GRID_POINTS", "RULE_LAWS", "nominal_of", "rule_gains", "rule_overrides"]

#: Fraction of the low-frequency error learnt per trial by the P, PD and LTI rules.
KAPPA = 0.5
#: Pole of the LTI rule's first-order low-pass (Hz).
LTI_POLE_HZ = 50.0
#: Input-change weight of the norm-optimal rule relative to ||P_nom||_inf^2.
EPS = 0.1
#: Frequencies of the grid on which ||P_nom||_inf is taken for the rules (0 to Nyquist).
GRID_POINTS = 4096
#: The laws the rules cover, in the report's order (the paper's inversion needs no gain).
RULE_LAWS = ("inversion", "p", "pd", "lti", "gradient", "norm_optimal")


def nominal_of(config: Config, joint: int, kind: str) -> Any:
    """The nominal impulse-invariant model of ``kind`` (G_bar or Gr_bar) of 0-based ``joint``."""
    gains = PdGains(kp=config.joint("pd.kp", joint), kd=config.joint("pd.kd", joint))
    return impulse_invariant((loop_G if kind == "control" else loop_Gr)(gains), config.get("sampling.T_s"))


def _peak(sys: Any) -> float:
    w = np.linspace(0.0, np.pi / sys.dt_s, GRID_POINTS)
    return float(np.max(np.abs(sys.freqresp(w))))


def rule_gains(nominal: Any) -> dict[str, float]:
    """Every rule's gains for one nominal plant (module docstring): ``gamma``, ``gamma_p``,
    ``gamma_d``, ``beta``, ``w_dv``."""
    sys = as_lti(nominal)
    z, p, _ = sys.zpk()
    m = relative_degree(sys)
    a0 = 1.0 / float(np.real(sys.freqresp(np.array([0.0]))[0]))
    a1 = -a0 * float(np.real(m + np.sum(1.0 / (1.0 - z)) - np.sum(1.0 / (1.0 - p))))
    peak2 = _peak(sys) ** 2
    return {"gamma": KAPPA * a0, "gamma_p": KAPPA * a0, "gamma_d": KAPPA * a1, "beta": 1.0 / peak2,
            "w_dv": EPS * peak2}


def rule_overrides(config: Config, law: str) -> list[str]:
    """``--set`` overrides that configure ``law`` with the rules' gains on every joint, both ILC types."""
    if law not in RULE_LAWS:
        raise ValueError(f"law: expected one of {list(RULE_LAWS)}, got {law!r}")
    if law == "inversion":
        return []
    n = config.n_joints
    out = [f"ilc.law={law}"]
    for kind, suffix in (("control", ""), ("command", "_command")):
        g = [rule_gains(nominal_of(config, j, kind)) for j in range(n)]
        fmt = lambda key: "[" + ", ".join(f"{x[key]:.17g}" for x in g) + "]"  # noqa: E731
        if law in ("p", "lti"):
            out.append(f"ilc.gain{suffix}={fmt('gamma')}")
        elif law == "pd":
            out += [f"ilc.gain{suffix}={fmt('gamma_p')}", f"ilc.gain_d{suffix}={fmt('gamma_d')}"]
        elif law == "gradient":
            out.append(f"ilc.beta{suffix}={fmt('beta')}")
        else:
            out.append(f"ilc.w_dv{suffix}={fmt('w_dv')}")
    if law == "lti":
        a = float(np.exp(-2.0 * np.pi * LTI_POLE_HZ * config.get("sampling.T_s")))
        out += [f"ilc.l_num=[{1.0 - a:.17g}, 0.0]", f"ilc.l_den=[1.0, {-a:.17g}]"]
    return out
