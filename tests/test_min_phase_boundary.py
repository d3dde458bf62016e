"""Boundary semantics of the minimum-phase verdicts: a zero *on* the unit circle is not minimum phase.

The lemma says "minimum phase" = every finite zero strictly inside the unit
circle; :mod:`ilc_analysis.systems.properties` calls a root within ``tol`` of the
circle marginal, i.e. not minimum phase.  These tests put Gr_bar's zero z0
exactly on the circle (and at a known distance inside and outside it) and
check both routes -- the closed form of :mod:`ilc_analysis.systems.second_order`
(used by the sweep and ``lemma_verdicts``) and the Rosenbrock pencil of
:func:`ilc_analysis.verdicts.gain_check.check_gain_pair`.

Reference: z0 at 50 digits from the residues of Gr(s) and the crossing
wn T found by mpmath root finding (tests/references.py); nothing of the code
under test.  With zeta = 0.05 and T = 1 s, z0 crosses -1 at
wn T = 0.2013509777858...

Mutations these tests kill (the first one passed every other test of the suite, issue 18):

* ``ilc_analysis/systems/second_order.py``: ``gr_min_phase=np.abs(z0) < 1.0 - tol`` ->
  ``< 1.0 + tol`` (the closed form accepts zeros on the circle);
* ``ilc_analysis/systems/properties.py``: ``if dist[worst] >= -tol:`` -> ``>= tol`` (the
  pencil route accepts zeros within tol inside the circle).
"""

from __future__ import annotations

import mpmath as mp
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ilc_analysis.verdicts.gain_check import check_gain_pair
from ilc_analysis.systems.second_order import check_gains_vectorized, impulse_invariant_pair
from ilc_analysis.verdicts.operating_point import lemma_verdicts
from references import gr_zero_mpmath, unit_circle_crossing_wn_t
from strategies import log_uniform

ZETA = 0.05
WN_T_ON_CIRCLE = unit_circle_crossing_wn_t(ZETA)


def _gains(wn_t: float) -> tuple[float, float, float]:
    """(kp, kd, T) with T = 1 s: the loop depends on (zeta, wn T) only."""
    return wn_t * wn_t, 2.0 * ZETA * wn_t, 1.0


def test_reference_puts_the_zero_on_the_circle() -> None:
    """The float gains of the crossing still have |z0| = 1 to within a few ulps (d|z0|/d wnT ~ 10 there)."""
    kp, kd, t = _gains(WN_T_ON_CIRCLE)
    assert WN_T_ON_CIRCLE == pytest.approx(0.20135097778582, abs=1e-13)
    assert abs(abs(gr_zero_mpmath(kp, kd, t)) - 1) < 1e-14


def test_zero_on_the_unit_circle_is_not_minimum_phase() -> None:
    kp, kd, t = _gains(WN_T_ON_CIRCLE)
    pair = impulse_invariant_pair(kp, kd, t)
    # The closed form's z0 agrees with the reference to roundoff (1e-14 absolute at |z0| = 1) ...
    assert abs(float(pair.gr_zero) - float(gr_zero_mpmath(kp, kd, t))) < 1e-14
    # ... and, |z0| being within tol = 1e-10 of 1, every route calls it marginal: not minimum phase.
    assert not bool(pair.gr_min_phase)
    assert not lemma_verdicts(kp, kd, t)[0].gr_minimum_phase
    assert not bool(check_gains_vectorized(kp, kd, t))
    pencil = check_gain_pair(kp, kd, t).Gr.minimum_phase
    assert not pencil.holds and "marginal" in pencil.reason


@pytest.mark.parametrize("side", [-1.0, 1.0])
def test_a_zero_within_tol_of_the_circle_is_marginal_on_both_sides(side: float) -> None:
    """|z0| = 1 -/+ 1e-4 with tol = 1e-3: marginal on both sides; with tol = 1e-6 only the inside holds."""
    wn_t = unit_circle_crossing_wn_t(ZETA, target_abs=1.0 + side * 1e-4)
    kp, kd, t = _gains(wn_t)
    distance = float(abs(gr_zero_mpmath(kp, kd, t))) - 1.0
    assert distance == pytest.approx(side * 1e-4, abs=1e-14)
    for tol, expected in ((1e-3, False), (1e-6, side < 0)):
        assert bool(impulse_invariant_pair(kp, kd, t, tol=tol).gr_min_phase) is expected, tol
        assert lemma_verdicts(kp, kd, t, tol=tol)[0].gr_minimum_phase is expected, tol
        assert check_gain_pair(kp, kd, t, tol=tol).Gr.minimum_phase.holds is expected, tol


@given(offset=log_uniform(1e-8, 1e-2), side=st.sampled_from([-1.0, 1.0]), tol=log_uniform(1e-9, 1e-1))
def test_closed_form_verdict_is_strictly_inside_by_tol(offset: float, side: float, tol: float) -> None:
    """For |z0| = 1 + side * offset: minimum phase iff |z0| < 1 - tol (mpmath distance as the reference)."""
    kp, kd, t = _gains(unit_circle_crossing_wn_t(ZETA, target_abs=1.0 + side * offset))
    distance = abs(gr_zero_mpmath(kp, kd, t)) - 1
    # The float gains move z0 by a few ulps of wn T times d|z0|/d wnT (~10): decide only outside 1e-13 of
    # the threshold, where the float computation cannot be on the other side.
    if abs(distance + tol) > mp.mpf("1e-13"):
        assert bool(impulse_invariant_pair(kp, kd, t, tol=tol).gr_min_phase) is bool(distance < -tol)


def test_critically_damped_zero_is_eq10_and_strictly_inside() -> None:
    """The lemma's case, for contrast: z0 = e^{-x}(1 + x/2) in (0, 1) at the paper's gains (kp = 3600, T = 1 ms)."""
    with mp.workdps(50):
        z0 = gr_zero_mpmath(3600.0, 120.0, 1e-3)
        x = 60 * mp.mpf(1e-3)                               # sqrt(kp) T with the float T the code receives
        assert abs(z0 - mp.exp(-x) * (1 + x / 2)) < mp.mpf("1e-45")
    assert bool(impulse_invariant_pair(3600.0, 120.0, 1e-3).gr_min_phase)
    assert np.isclose(float(impulse_invariant_pair(3600.0, 120.0, 1e-3).gr_zero), float(z0), rtol=1e-15, atol=0)
