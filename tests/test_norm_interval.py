"""Certified norm intervals: lower <= true peak <= upper against mpmath at 50 digits.

The reference evaluates C (zI - A)^{-1} B + D in mpmath (50 significant
digits) on the unit circle and maximizes it by golden-section search in
mpmath around the peak frequency, independently of the float64 evaluator
and of the level-gamma pencil under test.
"""

import control
import mpmath as mp
import numpy as np
import pytest

from ilc_analysis.norms import certified as norms
from ilc_analysis.analysis import _q_of, joint_plants
from ilc_analysis.config.schema import load_config
from ilc_analysis.systems.discretize import impulse_invariant
from ilc_analysis.ilc.convergence import convergence, error_operator, make_law
from ilc_analysis.ilc.filters import robust_filter
from ilc_analysis.systems.pd_loops import PdGains, loop_G, loop_Gr
from ilc_analysis.norms.certified import certified_hinf, linf_norm
from ilc_analysis.systems.operators import Advanced
from ilc_analysis.systems.lti import from_zpk

mp.mp.dps = 50


def _mp_sigma(a, b, c, d, dt, w):
    """sigma_max of the transfer matrix at z = exp(j w dt), in mpmath."""
    z = mp.exp(mp.mpc(0, 1) * mp.mpf(w) * mp.mpf(dt))
    n = a.shape[0]
    am, bm, cm, dm = (mp.matrix(x.tolist()) for x in (a, b, c, d))
    m = z * mp.eye(n) - am
    x = mp.matrix(n, bm.cols)
    for j in range(bm.cols):            # lu_solve takes one right-hand side at a time
        col = mp.lu_solve(m, bm.column(j))
        for i in range(n):
            x[i, j] = col[i]
    h = cm * x + dm
    if h.rows == 1 and h.cols == 1:
        return abs(h[0, 0])
    sv = mp.svd_c(h, compute_uv=False)
    return max(sv[i] for i in range(sv.rows))


def _mp_peak(a, b, c, d, dt, w0, half):
    """Golden-section maximization of the mpmath sigma_max on [w0 - half, w0 + half]."""
    lo, hi = mp.mpf(max(w0 - half, 0.0)), mp.mpf(min(w0 + half, np.pi / dt))
    g = (mp.sqrt(5) - 1) / 2
    f = lambda x: _mp_sigma(a, b, c, d, dt, x)  # noqa: E731
    x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
    f1, f2 = f(x1), f(x2)
    for _ in range(80):
        if f1 < f2:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + g * (hi - lo)
            f2 = f(x2)
        else:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - g * (hi - lo)
            f1 = f(x1)
    return max(f1, f2, f(mp.mpf(max(w0, 0.0))))


def _joint3_control_sampled():
    cfg = load_config()
    loop, gains = joint_plants(cfg, 2)
    nominal = impulse_invariant(loop_G(gains), cfg.get("sampling.T_s"))
    law = make_law("control", nominal, _q_of(cfg, 2))
    return error_operator(law, loop.lti("u_ilc")).causal


def _systems():
    rng = np.random.default_rng(11)
    out = [("resonance", from_zpk([0.3], [0.995 * np.exp(0.05j), 0.995 * np.exp(-0.05j)], 0.01, dt_s=1e-3)),
           ("joint3_control_sampled", _joint3_control_sampled())]
    for k in range(2):
        poles = [0.9 * np.exp(0.3j * (k + 1)), 0.9 * np.exp(-0.3j * (k + 1)), rng.uniform(-0.8, 0.8)]
        out.append((f"random{k}", from_zpk(rng.uniform(-1.2, 1.2, 2), poles, 0.5, dt_s=0.01)))
    return out


@pytest.mark.parametrize("name,sys", _systems(), ids=[n for n, _ in _systems()])
def test_interval_contains_the_mpmath_peak(name, sys):
    res = linf_norm(sys)
    dt = sys.dt_s
    half = 20 * 2 * np.pi * max(1e-3 * 0.5 / dt, 1e-6)
    true = _mp_peak(sys.a, sys.b, sys.c, sys.d, dt, res.peak_rad_s, half)
    # lower is a float64 evaluation: it may exceed the exact peak by its roundoff
    # (res.roundoff, a first-order bound); upper must not be below the exact peak.
    assert res.lower <= true * (1 + 1e-12) + res.roundoff
    assert true <= res.upper
    assert (res.upper - res.lower) / res.upper <= 1e-6
    assert res.verified and res.disagreement == ""


def test_mimo_interval_against_mpmath():
    """A 2x2 discrete system: sigma_max from mpmath's SVD."""
    rng = np.random.default_rng(5)
    a = np.diag([0.9, -0.5, 0.7]) + 0.05 * rng.standard_normal((3, 3))
    b, c, d = rng.standard_normal((3, 2)), rng.standard_normal((2, 3)), 0.1 * rng.standard_normal((2, 2))
    res = certified_hinf(a, b, c, d, dt_s=0.01)
    w = np.linspace(0, np.pi / 0.01, 801)
    i = int(np.argmax([float(_mp_sigma(a, b, c, d, 0.01, x)) for x in w]))
    true = _mp_peak(a, b, c, d, 0.01, w[i], w[1] - w[0])
    assert res.lower <= true * (1 + 1e-12) + res.roundoff and true <= res.upper
    assert (res.upper - res.lower) / res.upper <= 1e-6


def test_joint3_not_below_the_true_peak():
    """The AB13DD value of the joint-3 operator was reported below the true peak; upper never is."""
    sys = _joint3_control_sampled()
    res = linf_norm(sys)
    true = _mp_peak(sys.a, sys.b, sys.c, sys.d, sys.dt_s, res.peak_rad_s, 2 * np.pi * 2.0)
    assert res.upper >= true >= res.lower - res.roundoff


def test_optimizer_claim_half_the_truth_is_not_trusted(monkeypatch):
    """control.linfnorm (AB13DD) returning 0.5x the truth: the interval still contains the peak,
    and the verdict fails closed because AB13DD lies outside the verified interval."""
    sys = from_zpk([0.3], [0.99 * np.exp(0.2j), 0.99 * np.exp(-0.2j)], 0.02, dt_s=1e-3)
    real = control.linfnorm
    monkeypatch.setattr(control, "linfnorm", lambda s, tol=1e-10: (0.5 * real(s, tol=tol)[0], real(s, tol=tol)[1]))
    res = linf_norm(sys)
    true = _mp_peak(sys.a, sys.b, sys.c, sys.d, 1e-3, res.peak_rad_s, 2 * np.pi * 10.0)
    assert res.lower - res.roundoff <= true <= res.upper
    assert not res.ab13dd_consistent and "AB13DD" in res.disagreement


def test_grid_cross_check_catches_a_broken_level_test(monkeypatch):
    """The level test and its evaluator broken (they see 0.4x the operator, no boundary
    eigenvalues), AB13DD too: the verified bound is then 0.8 for the printed law's true 2.0.
    Only the independent grid (norms.hessenberg_freqresp) sees the truth, so the verdict must fail closed.

    Mutation this test kills: making the grid_consistent slack vacuous
    (``GRID_ABS_SLACK = 1e-9`` -> ``1e9`` in ilc_analysis/norms/certified.py) gives holds = True.
    """
    gains = PdGains.critically_damped(3600.0)
    p = impulse_invariant(loop_G(gains), 1e-3)
    law = make_law("control", p, robust_filter(2, 20.0, 1e-3), variant="printed")
    real_call, real_lin, real_terms = norms._Sigma.__call__, control.linfnorm, norms._Sigma.roundoff_terms
    monkeypatch.setattr(norms._Sigma, "__call__", lambda self, w: 0.4 * real_call(self, w))
    # the evaluator's values beside its roundoff bound (issue 26: the upper end adds the bound where they
    # may reach the level) are the same broken evaluator's
    monkeypatch.setattr(norms._Sigma, "roundoff_terms",
                        lambda self, w: (lambda bound, values: (bound, 0.4 * values))(*real_terms(self, w)))
    monkeypatch.setattr(norms, "_boundary_eigs", lambda *a, **k: (np.zeros(0), np.zeros(0)))
    monkeypatch.setattr(control, "linfnorm", lambda s, tol=1e-10: (0.4 * real_lin(s, tol=tol)[0], real_lin(s, tol=tol)[1]))
    c = convergence(law, p)
    assert c.hinf_upper < 1.0                   # the broken certificate claims convergence
    assert c.norm.grid_value > 1.9              # the grid sees |E| = 2
    assert not c.holds and "grid" in c.reason
    assert c.to_dict()["grid_consistent"] is False


def test_robust_order_50_fails_closed_or_is_verified():
    """Order-50 robust filter, joint 1: never holds beside an inconsistent grid.

    The configuration refuses ilc.robust_order = 50 at the boundary (orders 1-10,
    ilc_analysis/limits.py); the law is built directly here to keep testing
    the verdict on a numerically hostile realization.
    """
    from ilc_analysis.exceptions import ConfigError
    from ilc_analysis.ilc.filters import robust_filter

    with pytest.raises(ConfigError, match=r"^ilc\.robust_order: expected"):
        load_config(None, ["ilc.robust_order=50"])
    cfg = load_config(None, [])
    loop, gains = joint_plants(cfg, 0)
    nominal = impulse_invariant(loop_G(gains), cfg.get("sampling.T_s"))
    try:
        q50 = robust_filter(50, cfg.joint("ilc.robust_cutoff_hz", 0), cfg.get("sampling.T_s"))
    except ValueError:              # a realization check may refuse it outright: that is failing closed too
        return
    law = make_law("control", nominal, q50)
    for plant in (nominal, loop.lti("u_ilc")):
        d = convergence(law, plant).to_dict()
        assert not (d["holds"] and not d["grid_consistent"])
        # Q of order 50 is realized correctly now (tests/test_robust_filter.py): verified, with a consistent grid
        assert d["holds"] and d["grid_consistent"] and d["hinf_upper"] < 1.0
        assert d["hinf_upper"] is None or d["hinf_upper"] >= d["grid_hinf"] - 1e-9


def test_static_and_advanced_systems():
    res = certified_hinf(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((2, 0)), [[3.0, 0.0], [0.0, 4.0]], dt_s=0.1)
    assert res.lower == res.upper == pytest.approx(4.0, rel=1e-15)      # sigma_max(diag(3, 4))
    sys = from_zpk([0.5], [0.9, 0.2], 1.0, dt_s=1e-3)
    assert linf_norm(Advanced(sys, 2)).upper == linf_norm(sys).upper
