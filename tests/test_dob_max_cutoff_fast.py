"""The batched, memoised largest-cutoff search gives the answers of the exact test alone (issue 17).

Reference values are copied from ``ctilc dob --max-cutoff`` output before the speed-up (main at
46210a9: every cutoff through the exact Kronecker test, phase margins recomputed per criterion);
the search's bisection stops at relative width 1e-4, and the same scan and decisions must give the
same brackets, so they are compared to 1e-9 relative (roundoff only).  Independent of the code under
test: the time-domain simulation of tests/test_dob_numeric.py at the found bound +/- 3 %.
"""

from __future__ import annotations

import numpy as np
import pytest

from ilc_analysis.dob.observer import design_q
from ilc_analysis.dob.cutoff import _screen_unstable, cutoff_report
from ilc_analysis.dob.robust import robust_stability
from ilc_analysis.systems.pd_loops import paper_gains
from ilc_analysis import paper
from ilc_analysis.dob.sampled_loop import loop_factor

from test_dob_numeric import growth, simulate_loop

T = 1e-3
#: delay 5, alpha in [1, 1], order 2, tustin: (max stable, max with PM >= 30 deg, first unstable) per joint.
OLD_DELAY5 = [(19.704012577, 5.14969518367, 19.7057165116), (25.3945216703, 7.92897067759, 25.3967177004),
              (27.5711267506, 8.1726131365, 27.573511006), (22.0750397407, 7.13386722593, 22.0769487136),
              (16.8798816124, None, 16.881341326), (6.32537817132, None, 6.32592516807)]
#: alpha in [0.5, 2] (the report's DOB section): {delay: [(max stable, max with PM)]} and the worst PM at
#: the paper's cutoffs.
OLD_REPORT = {0: [(196.362191846, 64.676040375, 33.5581751948), (206.283278499, 73.2017883105, 34.957892069),
                  (208.705504582, 76.0537878517, 35.4996759591), (201.366061616, 68.3917523212, 33.800143022),
                  (188.753665146, 60.6303528091, 32.4857883583), (173.342101396, 33.0241069416, 30.2089599776)],
              1: [(59.2004503277, 13.0340977823, 28.8868037714), (66.1123060736, 24.4781903728, 31.1406389258),
                  (68.0908011116, 24.8127779512, 32.884301153), (62.4663962456, 13.1894280365, 29.5541550853),
                  (54.8721557202, 13.8690022243, 20.8919543071), (47.2397247044, 13.2924759031, 15.2907703811)]}


def _close(a, b) -> bool:
    return (a is None and b is None) or (a is not None and b is not None and abs(a - b) <= 1e-9 * abs(b))


def test_delay5_bounds_equal_the_old_exact_search() -> None:
    rep = cutoff_report(delay_samples=5)
    for j, (st, pm, first_bad) in zip(rep.joints, OLD_DELAY5):
        b = j.bound
        assert _close(b.max_stable_cutoff_hz, st) and _close(b.max_pm_cutoff_hz, pm), j.joint
        assert _close(b.stable_bracket_hz[1], first_bad) and not b.regains_above and b.critical_alpha == 1.0


@pytest.mark.parametrize("delay", [0, 1])
def test_report_range_bounds_equal_the_old_exact_search(delay: int) -> None:
    rep = cutoff_report(gains=paper_gains(), cutoffs_hz=paper.DOB_CUTOFF_HZ, alpha_min=0.5, alpha_max=2.0,
                        delay_samples=delay)
    for j, (st, pm, worst) in zip(rep.joints, OLD_REPORT[delay]):
        assert _close(j.bound.max_stable_cutoff_hz, st) and _close(j.bound.max_pm_cutoff_hz, pm), j.joint
        assert _close(j.margins.worst_phase_margin_deg, worst), j.joint


def test_delay5_bound_confirmed_by_simulation_and_eigenvalues() -> None:
    """Joint 1, 5 samples of delay, alpha = 1: the from-scratch simulation decays 3 % below the bound and
    grows 3 % above it; the closed-loop eigenvalues (numpy eigvals of A(1)) say the same."""
    g = paper_gains()[0]
    f_star = OLD_DELAY5[0][0]
    # 3 % moves the outermost pole by a few 1e-3 in |z|: over ~3000 samples a factor e^(+-5) or more.
    assert growth(simulate_loop(g.kp, g.kd, 0.97 * f_star, alpha=1.0, delay=5, n_steps=6000)) < 1e-1
    assert growth(simulate_loop(g.kp, g.kd, 1.03 * f_star, alpha=1.0, delay=5, n_steps=6000)) > 1e1
    for f, inside in ((0.97 * f_star, True), (1.03 * f_star, False)):
        fac = loop_factor(g, design_q(2, f), dt_s=T, delay_samples=5)
        assert (np.max(np.abs(np.linalg.eigvals(fac.a(1.0)))) < 1.0) == inside


def test_screen_never_calls_a_stable_loop_unstable() -> None:
    """The batched screen is a witness only: wherever it says unstable, the exact test agrees."""
    g = paper_gains()[2]
    fs = np.geomspace(0.5, 499.0, 30)
    for delay, (lo, hi) in ((0, (0.5, 2.0)), (1, (0.5, 2.0)), (3, (1.0, 1.0))):
        facs = [loop_factor(g, design_q(2, f), dt_s=T, delay_samples=delay) for f in fs]
        flags = _screen_unstable(facs, lo, hi)
        assert flags.any() and not flags.all()
        for fac, bad in zip(facs, flags):
            if bad:
                assert not robust_stability(fac, alpha_min=lo, alpha_max=hi).holds
