"""Minimum-phase region beyond critical damping."""

import numpy as np
import pytest

from ilc_analysis.verdicts.min_phase_region import minimum_phase_region, zero_margin
from ilc_analysis.systems.second_order import impulse_invariant_pair


def test_impulse_gr_boundary_is_a_true_crossing():
    m = minimum_phase_region("Gr", "impulse", n_zeta=9, n_wn_t=41)
    assert m.verdict == "boundary" and m.boundary
    for b in m.boundary:
        # At the refined boundary the closed-form zero (independent route,
        # ilc_analysis.systems.second_order) has |z0| = 1 to within the brentq xtol
        # on log(wnT) times the slope (|d|z0|/d log wnT| < 1e2 here).
        z0 = float(impulse_invariant_pair(b.wn_T ** 2, 2 * b.zeta * b.wn_T, 1.0).gr_zero)
        assert abs(abs(z0) - 1.0) < 1e-7


def test_critical_damping_line_is_inside_for_impulse():
    """The lemma: zeta = 1 is minimum phase for every wn T."""
    for wnt in np.geomspace(1e-3, 10, 15):
        assert zero_margin("Gr", "impulse", 1.0, wnt) < 0


def test_low_damping_large_wnT_is_not_minimum_phase():
    assert zero_margin("Gr", "impulse", 0.05, 2.0) > 0


def test_tustin_is_marginal_everywhere_and_zoh_minimum_phase():
    assert minimum_phase_region("G", "tustin", n_zeta=3, n_wn_t=5).verdict == "marginal everywhere"
    assert minimum_phase_region("Gr", "zoh", n_zeta=3, n_wn_t=5).verdict == "minimum phase everywhere"


def test_bad_names():
    with pytest.raises(ValueError, match="system"):
        minimum_phase_region("H", "zoh")
    with pytest.raises(ValueError, match="method"):
        minimum_phase_region("G", "foh")
