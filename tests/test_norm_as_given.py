"""Issue 26: ``hinf_upper`` bounds the norm of the system *as given*, not of what floating point saw.

The paper loop of the issue: joint 3, control-based ILC, the sampled loop at the worst inertia ratio of
the arm's plant set with one more sample of delay (``analyze``'s ``delay_plus_1`` perturbation): order
11, cond(A - e^{j theta} I) ~ 3e14 at its peak.  Before issue 26 its certified upper end was 3.6e-12
(relative) *below* a 40-digit evaluation of the same matrices, with an 8.5e-9 (normwise) roundoff bound
reported beside it but not added.  Now the upper end adds the evaluator's roundoff bound where sigma_max
may reach the verified level (ilc_analysis.norms.certified._hidden; 2.3e-9 on this loop).

Reference: mpmath at 40 digits evaluates C (zI - A)^{-1} B + D of the float entries exactly (LU in
40-digit arithmetic on a matrix of condition ~3e14 leaves ~26 correct digits) and a golden-section search
maximizes it around the reported peak (a lower bound of the true norm, to those digits), independently of
ilc_analysis.norms.  The same loop in deliberately ill-conditioned coordinates (a similarity of condition
10, not undone by the diagonal balancing) makes the float evaluation and the level test err by ~1e-3..1e-2
relative: there the verified level alone is below the 40-digit value, so the test kills the mutation that
drops the roundoff bound (tools/mutations.toml, M19).
"""

from __future__ import annotations

import mpmath as mp
import numpy as np
import pytest

from ilc_analysis.analysis import N_ALPHA_POINTS, _law_of, joint_plants
from ilc_analysis.ilc.convergence import convergence, error_operator
from ilc_analysis.norms.certified import LEVEL_STEP, TARGET_GAP, linf_norm
from ilc_analysis.systems.lti import Lti
from ilc_analysis.systems.pd_loops import PdGains

from ctilc_runtime.experiment.arm_plants import arm_plant_set
from ctilc_runtime.experiment.runtime_config import load_runtime_config

DPS = 40


@pytest.fixture(scope="module")
def paper_loop() -> Lti:
    """The order-11 error operator of the issue, built as ``analyze`` builds it."""
    config = load_runtime_config()
    plant_set = arm_plant_set(config)
    joint = 2
    gains = PdGains(kp=config.joint("pd.kp", joint), kd=config.joint("pd.kd", joint))
    law = _law_of(config, joint, "control", gains)[0]
    ratios = plant_set.ratios(joint, N_ALPHA_POINTS)
    worst = max(ratios, key=lambda a: convergence(law, joint_plants(config, joint, alpha=a)[0].lti("u_ilc")).hinf)
    loop = joint_plants(config, joint, extra_delay=1, alpha=worst)[0]
    return error_operator(law, loop.lti("u_ilc")).causal


def _mp_gain(sys: Lti, w_rad_s) -> mp.mpf:
    z = mp.expj(mp.mpf(w_rad_s) * mp.mpf(sys.dt_s))
    a, b, c = (mp.matrix(np.asarray(x, float).tolist()) for x in (sys.a, sys.b, sys.c))
    return abs((c * mp.lu_solve(z * mp.eye(a.rows) - a, b))[0, 0] + mp.mpf(float(sys.d[0, 0])))


def _mp_peak(sys: Lti, w0_rad_s: float, half_rad_s: float) -> mp.mpf:
    """Golden-section maximum of the 40-digit gain on [w0 - half, w0 + half] (60 steps: 1e-13 of the window)."""
    mp.mp.dps = DPS
    lo, hi = mp.mpf(w0_rad_s - half_rad_s), mp.mpf(w0_rad_s + half_rad_s)
    g = (mp.sqrt(5) - 1) / 2
    x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
    f1, f2 = _mp_gain(sys, x1), _mp_gain(sys, x2)
    for _ in range(60):
        if f1 < f2:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + g * (hi - lo)
            f2 = _mp_gain(sys, x2)
        else:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - g * (hi - lo)
            f1 = _mp_gain(sys, x1)
    return max(f1, f2, _mp_gain(sys, w0_rad_s))


def test_the_paper_loop_is_the_ill_conditioned_one(paper_loop):
    res = linf_norm(paper_loop)
    theta = res.peak_rad_s * paper_loop.dt_s
    assert paper_loop.order == 11
    assert np.linalg.cond(paper_loop.a - np.exp(1j * theta) * np.eye(11)) > 1e13


def test_upper_bounds_the_40_digit_norm_of_the_paper_loop(paper_loop):
    """40-digit peak <= upper; upper is within the added roundoff (and the first level step) of it; lower
    is an evaluation within its roundoff bound; one level test from AB13DD's warm start."""
    res = linf_norm(paper_loop)
    true = _mp_peak(paper_loop, res.peak_rad_s, 2 * np.pi * 0.5)   # the peak is ~1 Hz wide at 7.35 Hz
    assert true <= res.upper
    assert res.upper - true <= res.roundoff + 2 * LEVEL_STEP * res.upper
    assert abs(res.lower - true) <= res.roundoff
    assert res.roundoff > 1e-9 and res.disagreement == "" and "(1 level tests" in res.verified_by


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_upper_bounds_the_norm_in_ill_conditioned_coordinates(paper_loop, seed):
    """T A T^-1, T B, C T^-1 with cond(T) = 10 (seeded): a different realization, so a different system
    once rounded; its 40-digit peak lies below upper although the float computation errs by ~1e-2."""
    rng = np.random.default_rng(seed)
    n = paper_loop.order
    u, _ = np.linalg.qr(rng.normal(size=(n, n)))
    v, _ = np.linalg.qr(rng.normal(size=(n, n)))
    t = u @ np.diag(np.logspace(0.0, 1.0, n)) @ v
    ti = np.linalg.inv(t)
    sys = Lti(t @ paper_loop.a @ ti, t @ paper_loop.b, paper_loop.c @ ti, paper_loop.d, paper_loop.dt_s)
    res = linf_norm(sys)
    true = _mp_peak(sys, res.peak_rad_s, 2 * np.pi * 0.5)
    assert true <= res.upper
    assert res.level_upper < true           # the level test alone is fooled here: the roundoff bound matters


def test_roundoff_bound_survives_the_balancing_of_a_plant_inverse():
    """(z P)^{-1} of joint 2's impulse-invariant G: an almost nilpotent A (eigenvalues 0 and 7.5e-19),
    which the diagonal balancing scales by 2^-60 (B by 2^60).  The roundoff bound is componentwise in the
    solves, so it stays ~1e-14 of the norm there (the normwise bound was 5.6e9 = 1400x the norm 4.0e6 and
    moved the reported invertibility gain as much); the interval still contains the 40-digit peak (at
    Nyquist), and the Schur evaluator agrees with 40-digit mpmath within the bound at every frequency tried."""
    from ilc_analysis.ilc.filters import learning_operator  # noqa: PLC0415
    from ilc_analysis.norms.kernels import SigmaEvaluator, balance  # noqa: PLC0415
    from ilc_analysis.systems.discretize import impulse_invariant  # noqa: PLC0415
    from ilc_analysis.systems.pd_loops import loop_G  # noqa: PLC0415

    inv = learning_operator(impulse_invariant(loop_G(PdGains(kp=1600.0, kd=80.0)), 1e-3)).causal
    res = linf_norm(inv)
    nyq = np.pi / inv.dt_s
    true = _mp_peak(inv, nyq - 2 * np.pi * 0.5, 2 * np.pi * 0.5)       # the window ends at Nyquist
    assert true <= res.upper <= true * (1 + TARGET_GAP)
    assert res.roundoff <= 1e-12 * res.upper and res.disagreement == ""
    a, scale = balance(inv.a)
    assert scale.min() < 2.0 ** -50                                      # the pathological balancing
    sigma = SigmaEvaluator(a, inv.b / scale[:, None], inv.c * scale[None, :], inv.d, inv.dt_s)
    w = np.array([0.0, 10.0, 1e3, nyq])
    bound = sigma.roundoff(w)
    for wk, got in zip(w, sigma(w)):
        assert abs(got - float(_mp_gain(inv, wk))) <= bound
