"""The grid cross-check of a certified norm can fail, and says so.

The certified ||.||_inf is an interval [lower, upper] whose upper end is
verified by a level test, independently of SLICOT AB13DD; AB13DD and a
dense grid are cross-checks.  These tests show the AB13DD cross-check
failing on a wrong optimizer claim (python-control's ``linfnorm``
monkeypatched to under-report) while the verified interval stays right, and
the grid check staying silent where the grid merely misses a narrow peak.
(The grid check failing on a broken level test is in
tests/test_norm_interval.py.)

Reference: closed forms worked here.  H = b/(z - a) peaks at w = 0 with
|b|/(1 - |a|) (a > 0); the grid includes w = 0, so its value is that peak
to roundoff.  A lightly damped resonance H = (1 - r)^2 / ((z - r e^{jt})(z -
r e^{-jt})) has a peak of half-width ~ (1 - r) rad/sample that a coarse grid
misses.

Mutations these tests kill: trusting AB13DD's claim as the upper bound
(the interval would be [0.5 x, 0.5 x]), or a vacuous AB13DD cross-check.
"""

from __future__ import annotations

import numpy as np
import pytest

import ilc_analysis.norms.certified as norms
from ilc_analysis.norms.certified import linf_norm
from ilc_analysis.systems.lti import from_zpk

DT_S = 1e-3


def _first_order(a: float = 0.9, b: float = 0.3):
    return from_zpk([], [a], b, dt_s=DT_S)


def test_correct_certified_value_is_grid_consistent() -> None:
    res = linf_norm(_first_order())
    exact = 0.3 / (1 - 0.9)                                  # closed form, at w = 0
    assert res.value == pytest.approx(exact, rel=1e-9)
    assert res.grid_value == pytest.approx(exact, rel=1e-12)  # w = 0 is on the grid: roundoff only
    assert res.grid_consistent


@pytest.mark.parametrize("factor", [0.5, 0.99, 1.0 - 1e-5])   # 1e-5: 10 x the certified precision TARGET_GAP
def test_under_reported_certified_value_fails_the_cross_check(monkeypatch: pytest.MonkeyPatch,
                                                              factor: float) -> None:
    """An optimizer claim below the true peak by a relative 1e-5 or more is caught; the interval stays right."""
    true_linfnorm = norms.control.linfnorm

    def wrong(sys, **kw):
        value, peak = true_linfnorm(sys, **kw)
        return value * factor, peak

    monkeypatch.setattr(norms.control, "linfnorm", wrong)
    res = linf_norm(_first_order())
    assert res.ab13dd_value == pytest.approx(factor * 3.0, rel=1e-9)
    assert res.lower <= 3.0 * (1 + 1e-12) and res.upper >= 3.0 * (1 - 1e-12)   # exact peak 3.0 inside
    assert res.relative_gap <= 1e-6
    assert res.grid_value == pytest.approx(3.0, rel=1e-12)
    assert res.grid_consistent                       # the grid agrees with the verified interval
    assert not res.ab13dd_consistent                 # ... and flags the optimizer's wrong claim


def test_over_reported_value_is_consistent_the_grid_can_only_miss() -> None:
    """The check is one-sided: a narrow peak the grid misses leaves it consistent, with a visible gap."""
    r, theta = 1.0 - 1e-5, 0.3 * np.pi
    poles = [r * np.exp(1j * theta), r * np.exp(-1j * theta)]
    sys = from_zpk([], poles, (1 - r) ** 2, dt_s=DT_S)
    res = linf_norm(sys, grid_points=64)
    # Near the pole: |H| ~ (1 - r)^2 / ((1 - r) |2 sin theta|) = (1 - r) / (2 sin theta) at the peak.
    peak_closed = (1 - r) / (2 * np.sin(theta))
    assert res.value == pytest.approx(peak_closed, rel=1e-4)    # first-order in (1 - r): 1e-5 relative
    assert res.grid_value < 0.1 * res.value                     # 64 points miss a 1e-5 rad/sample wide peak
    assert res.grid_consistent
