"""The coupled condition's verdict rules on constructed couplings W.

Two joints of the paper's arm (joints 1 and 2, control- and command-based laws) keep every certificate
cheap (20 states).  The couplings are built so that each rule gives a different answer from its plausible
wrong twin:

* W whose certified interval [lower, upper] of ||Q (I - z L P_W)||_inf straddles 1 (found by bisection of
  the scale of W): decided on the verified upper end the condition does not hold; on the lower end it would;
* W = diag(1, 50): joint 1's loop is stable, joint 2's is not (the per-joint sampled loops, built by
  :func:`ilc_analysis.dob.sampled_loop.sampled_loop_ss`, are the reference), so the largest eigenvalue
  modulus of the coupled loop is above 1 and the smallest below it;
* AB13DD (``control.linfnorm``) made to claim half the peak: the certified interval's methods disagree and the
  interval must fail closed (upper = inf), not report the level test's value as if all agreed.

Mutations these tests kill (tools/mutations.toml): M20 (stability from the smallest eigenvalue modulus),
M21 (the verdict on the lower end), M22 (the interval no longer failing closed).
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from ilc_analysis import analysis as A
from ilc_analysis.config import load_config
from ilc_analysis.dob.sampled_loop import sampled_loop_ss
from ilc_analysis.ilc.coupled import coupled_condition, coupled_error_operator, mimo_interval
from ilc_analysis.systems.pd_loops import PdGains

#: A coupling shape with off-diagonal terms (joint 1 drives joint 2 and back); its scale s is bisected.
W0 = np.array([[1.0, 0.3], [-0.2, 1.0]])


@pytest.fixture(scope="module")
def two_joints():
    cfg = load_config(None, [])
    laws, factors = A._coupled_inputs(cfg)
    return cfg, {k: v[:2] for k, v in laws.items()}, factors[:2]


def _straddling_scale(laws, factors) -> tuple[float, tuple[float, float, float]]:
    """A scale s with lower < 1 < upper for W = s W0, by bisection between a scale where the certified
    norm is above 1 (s = 0.5: 1.35 / 1.26 control / command) and one where it is below (s = 0.6: 0.89 / 0.83)."""
    lo_s, hi_s = 0.5, 0.6
    assert mimo_interval(coupled_error_operator(laws, factors, lo_s * W0))[0] > 1.0
    assert mimo_interval(coupled_error_operator(laws, factors, hi_s * W0))[1] < 1.0
    for _ in range(80):
        s = 0.5 * (lo_s + hi_s)
        iv = mimo_interval(coupled_error_operator(laws, factors, s * W0))
        if iv[0] >= 1.0:
            lo_s = s
        elif iv[1] <= 1.0:
            hi_s = s
        else:
            return s, iv
    raise AssertionError("no scale with lower < 1 < upper found")


@pytest.mark.parametrize("kind", ["control", "command"])
def test_coupled_verdict_is_decided_on_the_verified_upper_end(two_joints, kind):
    _, laws, factors = two_joints
    s, (lo, hi, _) = _straddling_scale(laws[kind], factors)
    assert lo < 1.0 < hi and (hi - lo) <= 1e-6 * hi            # a certified interval of width <= 1e-6 across 1
    cond = coupled_condition(laws[kind], factors, [s * W0], [0.0])
    assert cond.hinf_lower == lo and cond.hinf_upper == hi and cond.reason == ""
    assert cond.holds is False                                    # 1 may lie inside: not certified below 1
    # the same rule on either side of the straddle: a W certified below 1 holds, one above does not
    assert coupled_condition(laws[kind], factors, [0.6 * W0], [0.0]).holds is True
    # the worst of several samples decides: the straddling one beside the one that holds
    both = coupled_condition(laws[kind], factors, [0.6 * W0, s * W0], [0.0, 1.0])
    assert both.holds is False and both.worst_time_s == 1.0 and both.hinf_upper == hi


@pytest.mark.parametrize("kind", ["control", "command"])
def test_an_unstable_coupled_loop_fails_closed(two_joints, kind):
    """W = diag(1, 50): joint 2 sees inertia ratio 1/50 and its sampled loop is unstable."""
    cfg, laws, factors = two_joints
    dt = cfg.get("sampling.T_s")
    rho = []
    for j, alpha in enumerate((1.0, 1.0 / 50.0)):
        gains = PdGains(cfg.joint("pd.kp", j), cfg.joint("pd.kd", j))
        dob = A._discrete_dob(cfg.get("dob.order"), cfg.joint("dob.cutoff_hz", j), dt, cfg.get("dob.method"))
        rho.append(sampled_loop_ss(gains, dob, dt_s=dt, alpha=alpha,
                                   delay_samples=cfg.get("plant.delay_samples")).spectral_radius())
    assert rho[0] < 1.0 < rho[1]                 # the reference: one stable joint, one unstable (1.8 here)
    cond = coupled_condition(laws[kind], factors, [np.diag([1.0, 50.0])], [2.5])
    assert cond.holds is False and np.isinf(cond.hinf_upper) and "not stable at t = 2.5 s" in cond.reason
    assert f"{rho[1]:.6g}" in cond.reason        # the largest modulus, the unstable joint's


def test_mimo_interval_fails_closed_when_ab13dd_disagrees(two_joints, monkeypatch):
    """AB13DD claiming half the peak lies outside the verified interval: the interval's upper end is inf
    and the coupled condition does not hold, though the level test alone verified a bound below 1."""
    _, laws, factors = two_joints
    e = coupled_error_operator(laws["control"], factors, 0.6 * W0)
    lo, hi, _ = mimo_interval(e)
    assert hi < 1.0                               # unpatched: certified below 1 (0.89 here)
    real = control.linfnorm
    monkeypatch.setattr(control, "linfnorm", lambda s, tol=1e-10: (0.5 * real(s, tol=tol)[0], real(s, tol=tol)[1]))
    lo_b, hi_b, _ = mimo_interval(e)
    # the lower end is still an evaluation (the level tests may stop elsewhere within the 1e-6 target gap)
    assert lo_b == pytest.approx(lo, rel=1e-6) and np.isinf(hi_b)
    assert coupled_condition(laws["control"], factors, [0.6 * W0], [0.0]).holds is False
