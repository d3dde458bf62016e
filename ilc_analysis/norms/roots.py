"""Certified isolation of the roots of a scalar function on an interval.

A function is given by a float closed form and by rigorous enclosures of
itself and (optionally) of its derivative over an interval, computed with
``mpmath.iv`` (interval arithmetic with outward rounding).  The interval
[lo, hi] is bisected (near the geometric mean: the variable is wn*T, which
spans decades) and each piece I is decided as follows:

1. If the derivative enclosure F'(I) excludes 0, f is strictly monotone on
   I, so it has at most one root there; the signs at the two ends, taken
   from rigorous point enclosures, decide whether it has one (a *bracket*)
   or none.
2. Otherwise, if the enclosure F(I) excludes 0, f has no root on I.
3. Otherwise I is halved, unless it is already narrower than
   ``min_rel_width``: then it is reported *unresolved* (a possible
   tangency or a root on a piece's end), never silently dropped.

Every root of f on [lo, hi] therefore lies in exactly one bracket or in an
unresolved piece: two roots can never share a piece, since a piece is
accepted only when f is monotone on it or provably root-free.  Each bracket
has a certified sign change and is refined by Brent's method.

References
----------
R. E. Moore, R. B. Kearfott and M. J. Cloud, *Introduction to Interval
Analysis*, SIAM 2009 (range enclosure, monotonicity test, bisection).
R. P. Brent, *Algorithms for Minimization without Derivatives*, 1973.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Optional

from mpmath import iv
from scipy.optimize import brentq
from ilc_analysis.results import ShortRepr

__all__ = ["ScalarFunction", "Isolation", "isolate_roots", "refine_root"]

Enclosure = Callable[[Any], Any]

# Split pieces slightly off their geometric mean, so that round numbers
# (1, 10, ...) are not bisection points: a root exactly on a piece's end
# can only be reported unresolved.
_SPLIT = 0.5 - 1.0 / (2.0 * math.e ** 4)


@dataclass(frozen=True)
class ScalarFunction:
    """A scalar function of x > 0 with rigorous enclosures.

    Attributes
    ----------
    name : str
        What the function is (shown in reports).
    value : callable float -> float
        The closed form in floating point (used by Brent's method).
    enclose : callable iv.mpf -> iv.mpf
        An enclosure of f over an interval (a point interval gives a
        rigorous value).
    enclose_slope : callable iv.mpf -> iv.mpf, or None
        An enclosure of df/dx over an interval.
    outside_sign : int
        +1 or -1: the sign of f on the side where the zero it watches is
        outside the unit circle.
    """

    name: str
    value: Callable[[float], float]
    enclose: Enclosure
    enclose_slope: Optional[Enclosure] = None
    outside_sign: int = 1


@dataclass(frozen=True, repr=False)
class Isolation(ShortRepr):
    """Result of :func:`isolate_roots`.

    Attributes
    ----------
    brackets : tuple of (float, float, int)
        (a, b, slope sign): f is monotone on [a, b] with a certified sign
        change, so exactly one root lies in it.
    unresolved : tuple of (float, float)
        Pieces narrower than the resolution on which neither test decided.
    pieces : int
        Number of enclosures evaluated (cost).
    """

    brackets: tuple[tuple[float, float, int], ...]
    unresolved: tuple[tuple[float, float], ...]
    pieces: int


def _sign(x: Any) -> int:
    """Certified sign of an interval: +1, -1, or 0 when it contains 0."""
    if x.a > 0:
        return 1
    if x.b < 0:
        return -1
    return 0


def _monotone_piece(fn: ScalarFunction, a: float, b: float) -> Optional[tuple[str, int]]:
    """Decide a piece by the monotonicity test; None when it does not apply."""
    if fn.enclose_slope is None:
        return None
    slope = _sign(fn.enclose_slope(iv.mpf([a, b])))
    if slope == 0:
        return None
    sa, sb = _sign(fn.enclose(iv.mpf(a))), _sign(fn.enclose(iv.mpf(b)))
    if sa == 0 or sb == 0:
        return ("unresolved", slope)           # a root on an end of the piece
    return ("bracket", slope) if sa != sb else ("empty", slope)


def isolate_roots(fn: ScalarFunction, lo: float, hi: float, *, min_rel_width: float = 1e-12,
                  max_pieces: int = 200_000) -> Isolation:
    """Isolate every root of ``fn`` on [lo, hi] (0 < lo < hi).

    Parameters
    ----------
    fn : ScalarFunction
        The function and its enclosures.
    lo, hi : float
        The interval.
    min_rel_width : float, keyword-only
        Pieces with hi/lo - 1 below this are reported unresolved.
    max_pieces : int, keyword-only
        Work limit; pieces left when it is reached are reported unresolved.

    Returns
    -------
    Isolation
    """
    stack = [(float(lo), float(hi))]
    brackets: list[tuple[float, float, int]] = []
    unresolved: list[tuple[float, float]] = []
    pieces = 0
    while stack:
        a, b = stack.pop()
        pieces += 1
        if pieces > max_pieces:
            unresolved.append((a, b))
            continue
        decided = _monotone_piece(fn, a, b)
        if decided is not None and decided[0] != "unresolved":
            if decided[0] == "bracket":
                brackets.append((a, b, decided[1]))
            continue
        if decided is None and _sign(fn.enclose(iv.mpf([a, b]))) != 0:
            continue
        if b / a - 1.0 <= min_rel_width:
            unresolved.append((a, b))
            continue
        m = math.exp(_SPLIT * math.log(a) + (1.0 - _SPLIT) * math.log(b))
        if not a < m < b:
            unresolved.append((a, b))
            continue
        stack += [(m, b), (a, m)]
    brackets.sort()
    unresolved.sort()
    return Isolation(tuple(brackets), tuple(unresolved), pieces)


def refine_root(fn: ScalarFunction, a: float, b: float, *, xtol: float = 1e-10) -> float:
    """The root in a certified bracket [a, b], by Brent's method on log x.

    ``xtol`` is absolute on log(x).  Where the float closed form does not
    reproduce the certified end signs (|f| at the roundoff level at an
    end), the bracket is bisected on the rigorous enclosures instead.
    """
    la, lb = math.log(a), math.log(b)
    fa, fb = fn.value(a), fn.value(b)
    if fa * fb < 0:
        return math.exp(brentq(lambda u: fn.value(math.exp(u)), la, lb, xtol=xtol))
    sa = _sign(fn.enclose(iv.mpf(a)))
    while lb - la > xtol:
        mid = 0.5 * (la + lb)
        sm = _sign(fn.enclose(iv.mpf(math.exp(mid))))
        if sm == 0:
            break
        la, lb = (mid, lb) if sm == sa else (la, mid)
    return math.exp(0.5 * (la + lb))
