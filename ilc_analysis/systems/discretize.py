"""Discretization: impulse invariance (the paper's convention), ZOH, Tustin.

The paper's impulse invariance samples the impulse response and scales it
by T, the k = 0 sample included:  h[k] = T g(kT), k >= 0.  In state space,
with g(t) = C e^{At} B,

    H(z) = sum_k T C A_d^k B z^{-k} = T C A_d (zI - A_d)^{-1} B + T C B,

with A_d = e^{AT}: a realization (A_d, A_d B, T C, T C B), the same that
``scipy.signal.cont2discrete(..., method="impulse")`` uses.  Everything is
done in state space (``scipy.linalg.expm``) to stay well conditioned at
T = 1 ms.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.signal as sig

from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.systems.lti import Lti, as_lti
from ilc_analysis.arguments import positive_float

__all__ = ["impulse_invariant", "zoh", "tustin", "discretize", "METHODS"]

METHODS = ("impulse", "zoh", "tustin")


def _continuous(system: object, name: str = "system") -> Lti:
    sys = as_lti(system)
    if sys.is_discrete:
        raise InvalidParameter(f"{name}: expected a continuous-time system, got dt_s={sys.dt_s}")
    return sys


def impulse_invariant(system: object, dt_s: float) -> Lti:
    """Impulse-invariant image with h[k] = T g(kT), k >= 0.

    Parameters
    ----------
    system : Lti or python-control / scipy system
        Strictly proper continuous-time SISO system.
    dt_s : float
        Sampling period T in seconds.

    Returns
    -------
    Lti
        Discrete system with ``dt_s`` and ``method="impulse"``.

    References
    ----------
    The paper's Appendix (impulse invariance of G and Gr); scipy's
    ``cont2discrete(method="impulse")`` uses the same convention.
    """
    sys = _continuous(system)
    t = positive_float("dt_s", dt_s)
    if not np.allclose(sys.d, 0.0):
        raise InvalidParameter("system: expected a strictly proper system for impulse invariance, "
                               f"got D = {sys.d[0, 0]:g}")
    ad = sla.expm(sys.a * t)
    return Lti(ad, ad @ sys.b, t * sys.c, t * (sys.c @ sys.b), t,
               (sys.label + "_bar") if sys.label else "", "impulse")


def zoh(system: object, dt_s: float) -> Lti:
    """Zero-order-hold equivalent (exact for piecewise-constant inputs)."""
    sys = _continuous(system)
    t = positive_float("dt_s", dt_s)
    a, b, c, d, _ = sig.cont2discrete((sys.a, sys.b, sys.c, sys.d), t, method="zoh")
    return Lti(a, b, c, d, t, (sys.label + "_zoh") if sys.label else "", "zoh")


def tustin(system: object, dt_s: float) -> Lti:
    """Bilinear (Tustin) equivalent, s = (2/T)(z - 1)/(z + 1)."""
    sys = _continuous(system)
    t = positive_float("dt_s", dt_s)
    a, b, c, d, _ = sig.cont2discrete((sys.a, sys.b, sys.c, sys.d), t, method="bilinear")
    return Lti(a, b, c, d, t, (sys.label + "_tustin") if sys.label else "", "tustin")


def discretize(system: object, dt_s: float, *, method: str = "impulse") -> Lti:
    """Dispatch to :func:`impulse_invariant`, :func:`zoh` or :func:`tustin`."""
    try:
        fn = {"impulse": impulse_invariant, "zoh": zoh, "tustin": tustin}[method]
    except KeyError:
        raise InvalidParameter(f"method: expected one of {METHODS}, got {method!r}") from None
    return fn(system, dt_s)
