"""Non-causal discrete LTI operators: a causal system times an advance z^m.

ILC filters act on a whole recorded trial, so they may be non-causal.  An
operator ``z^m H(z)`` with ``H`` a proper :class:`~ilc_analysis.systems.lti.Lti`
and ``m >= 0`` covers the plant inverses used as learning filters (the
inverse of a relative-degree-r plant is ``z^r`` times a biproper system).
On the unit circle ``|z^m| = 1``, so the L-infinity norm of ``z^m H`` is
that of ``H``: norms are computed on the causal part.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.systems.lti import Lti, as_lti, check_same_domain, from_zpk, series

__all__ = ["Advanced", "delay", "inverse_zpk"]


def delay(n: int, dt_s: float) -> Lti:
    """The pure delay z^-n as a discrete Lti (n >= 0)."""
    if n < 0:
        raise InvalidParameter(f"n: expected a delay >= 0 samples, got {n}")
    if n == 0:
        return Lti(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[1.0]], dt_s, "1", "delay")
    a = np.diag(np.ones(n - 1), -1)
    b = np.zeros((n, 1))
    b[0, 0] = 1.0
    c = np.zeros((1, n))
    c[0, -1] = 1.0
    return Lti(a, b, c, [[0.0]], dt_s, f"z^-{n}", "delay")


@dataclass(frozen=True)
class Advanced:
    """The operator z^advance * causal, with ``causal`` a proper discrete Lti.

    Attributes
    ----------
    causal : Lti
        Proper discrete system.
    advance : int
        Number of samples of advance (>= 0; 0 means causal).
    """

    causal: Lti
    advance: int = 0

    def __post_init__(self) -> None:
        if not self.causal.is_discrete:
            raise InvalidParameter("causal: expected a discrete-time system, got a continuous one")
        if self.advance < 0:
            raise InvalidParameter(f"advance: expected >= 0, got {self.advance}")

    @property
    def dt_s(self) -> float:
        """Sampling period in seconds."""
        assert self.causal.dt_s is not None
        return self.causal.dt_s

    @classmethod
    def of(cls, system: Any) -> "Advanced":
        """Wrap a causal discrete system (any accepted type)."""
        return system if isinstance(system, Advanced) else cls(as_lti(system), 0)

    def freqresp(self, w_rad_s: Any) -> NDArray[np.complex128]:
        """Frequency response e^{j w T m} H(e^{j w T})."""
        w = np.atleast_1d(np.asarray(w_rad_s, float))
        return np.exp(1j * w * self.dt_s * self.advance) * self.causal.freqresp(w)

    def then(self, other: "Advanced | Lti") -> "Advanced":
        """Composition ``other * self`` (apply self first)."""
        o = Advanced.of(other)
        return Advanced(series(self.causal, o.causal), self.advance + o.advance)

    def scaled(self, k: float) -> "Advanced":
        """``k * self``."""
        c = self.causal
        return Advanced(Lti(c.a, c.b, k * c.c, k * c.d, c.dt_s, c.label, c.method), self.advance)

    def plus(self, other: "Advanced | Lti") -> "Advanced":
        """``self + other`` over a common advance (the other side is delayed)."""
        o = Advanced.of(other)
        m = max(self.advance, o.advance)
        # A delay of 0 samples is the static gain 1: series with it copies the realization
        # (C and D times 1.0, exact), so the side already at the common advance is used as is.
        a = self.causal if m == self.advance else series(self.causal, delay(m - self.advance, self.dt_s))
        b = o.causal if m == o.advance else series(o.causal, delay(m - o.advance, self.dt_s))
        return Advanced(_parallel(a, b), m)

    def minus(self, other: "Advanced | Lti") -> "Advanced":
        """``self - other``."""
        return self.plus(Advanced.of(other).scaled(-1.0))


def _parallel(a: Lti, b: Lti) -> Lti:
    check_same_domain(b, a)
    n1, n2 = a.order, b.order
    am = np.zeros((n1 + n2, n1 + n2))           # block diagonal, filled in place (np.block is slow)
    am[:n1, :n1] = a.a
    am[n1:, n1:] = b.a
    return Lti(am, np.vstack([a.b, b.b]), np.hstack([a.c, b.c]), a.d + b.d, a.dt_s, "", "interconnection")


def inverse_zpk(zeros: Any, poles: Any, gain: float, *, dt_s: float) -> Advanced:
    """Inverse of a discrete zpk system as z^r times a biproper causal part.

    For P = k prod(z - z_i)/prod(z - p_i) with relative degree r,
    P^{-1} = z^r * [prod(z - p_i) / (k z^r prod(z - z_i))]: the bracket has
    as many poles (the zeros of P, plus r at the origin) as zeros.
    """
    z = np.atleast_1d(np.asarray(zeros, complex))
    p = np.atleast_1d(np.asarray(poles, complex))
    r = p.size - z.size
    if r < 0:
        raise InvalidParameter(f"zeros: expected a proper system to invert, got {z.size} zeros > {p.size} poles")
    if gain == 0:
        raise InvalidParameter("gain: expected a non-zero gain to invert, got 0")
    causal = from_zpk(p, np.concatenate([z, np.zeros(r)]), 1.0 / gain, dt_s=dt_s, label="P^-1", method="inverse")
    return Advanced(causal, r)
