"""Shared hypothesis strategies of the test suite.

A log-uniform draw is meant wherever a parameter spans several decades
(gains, periods, damping): ``st.floats(1e-2, 1e7)`` is *not* one -- it
draws uniformly in the value, so of 60 draws about 50 land in the top
decade [1e6, 1e7] and none in [1e2, 1e4], where the paper's gains are.
:func:`log_uniform` draws the exponent uniformly instead, so every decade
is sampled (tests/test_strategies.py checks the decades hit).
"""

from __future__ import annotations

import math

from hypothesis import strategies as st

__all__ = ["log_uniform", "decade_of"]


def log_uniform(lo: float, hi: float) -> st.SearchStrategy[float]:
    """Floats in [lo, hi] whose base-10 exponent is drawn uniformly (0 < lo < hi).

    The result is clipped to [lo, hi] so that the rounding of ``10 ** e``
    never leaves the stated space.
    """
    if not (0.0 < lo < hi and math.isfinite(hi)):
        raise ValueError(f"lo, hi: expected 0 < lo < hi < inf, got lo={lo!r}, hi={hi!r}")
    return st.floats(math.log10(lo), math.log10(hi)).map(lambda e: min(hi, max(lo, 10.0 ** e)))


def decade_of(x: float, lo: float, hi: float) -> int:
    """Index of the decade [10^k, 10^(k+1)) of ``x`` counted from ``lo`` (the top endpoint joins the last)."""
    n_decades = round(math.log10(hi / lo))
    return min(int(math.floor(math.log10(x / lo) + 1e-12)), n_decades - 1)
