"""The fast certified norms (issue 17) against the old code's committed numbers and a dense oracle.

The committed ``reports/ra605_paper/report.json`` analysis section came from
the previous evaluator (Hessenberg form, one general LU per frequency, one
scalar refinement per pencil eigenvalue); its numbers are copied here
literally.  Both evaluators are certified intervals of the same true norm,
so the new interval must meet the old one.  How far apart they may sit: the
two evaluations of sigma_max differ by roundoff, measured against mpmath
(40 digits) at up to ~1e-11 relative on the 60-state coupled operator (the
old evaluator too: its lower end was 5e-12 above the 40-digit value on one
sample) and ~5e-12 on the per-joint loops; the committed values are printed
to 12 significant digits (rounding 5e-13 relative).  REL = 2e-11 covers both
with a factor ~2, far below any verdict's margin (the closest, the coupled
command condition, is 0.50 away from 1).

Issue 26: ``upper`` now bounds the norm of the realization *as given*: it is
the level the pencil verified plus the evaluation's roundoff bound where
sigma_max may reach that level (at most ``norm.roundoff``, the largest bound
over the check frequencies: 2.2e-7 added on the 60-state coupled operator,
<= 4.4e-9 on the per-joint loops), and the level is tried first
LEVEL_STEP = 2e-10 (relative) above the warm start.  So the new upper end may exceed the old one
by roundoff + LEVEL_STEP * upper (+ REL), never fall below it by more than
REL; where the roundoff is not at hand (the coupled per-sample bounds) the
allowance is the stated precision of the certificate, TARGET_GAP = 1e-6
relative (the check of issue 26: certified values unchanged within their
stated gap).
"""

from __future__ import annotations

import mpmath as mp
import numpy as np
import pytest
import scipy.linalg as sla

from ilc_analysis.analysis import _law_of, analyze, joint_plants
from ilc_analysis.ilc.coupled import coupled_error_operator
from ilc_analysis.ilc.convergence import error_operator
from ilc_analysis.systems.pd_loops import PdGains
from ilc_analysis.norms.certified import LEVEL_STEP, TARGET_GAP, certified_hinf

from ctilc_runtime.experiment.runtime_config import load_runtime_config
from ctilc_runtime.experiment.arm_plants import arm_plant_set

REL = 2e-11

# reports/ra605_paper/report.json, analysis.joints[i].ilc[kind].sampled: (hinf_lower, hinf_upper), old code path.
COMMITTED_SAMPLED = {
    (1, "control"): (0.470541247326, 0.470541247327), (1, "command"): (0.522985252955, 0.522985252956),
    (2, "control"): (0.193484850966, 0.193484850966), (2, "command"): (0.239317675894, 0.239317675894),
    (3, "control"): (0.610629195705, 0.610629195706), (3, "command"): (0.640338475924, 0.640338475935),
    (4, "control"): (0.210596899241, 0.210596899241), (4, "command"): (0.233903112671, 0.233903112672),
    (5, "control"): (0.215234859942, 0.215234859943), (5, "command"): (0.237370460399, 0.237370460399),
    (6, "control"): (0.0635705371584, 0.0635705371585), (6, "command"): (0.0972736450706, 0.0972736450709),
}
COMMITTED_WORST_RATIO = {1: 1.59528694236, 2: 1.2855954692, 3: 1.73927027304, 4: 1.42613532591,
                         5: 1.59686409184}
# analysis.coupled[kind]: (hinf_lower, hinf_upper, per_sample_upper)
COMMITTED_COUPLED = {
    "control": (1.29132156911, 1.29132156912,
                (1.28514141305, 1.2567043644, 1.29132156912, 1.28261050344, 1.26140890274, 1.27425516539,
                 1.28000978634, 1.28660588921, 1.28514141305)),
    "command": (1.50466194555, 1.50466194555,
                (1.49879991998, 1.45002645963, 1.50466194555, 1.49573244742, 1.46795916699, 1.47958651444,
                 1.49027667871, 1.49663747757, 1.49879991998)),
}


@pytest.fixture(scope="module")
def paper():
    config = load_runtime_config()
    plant_set = arm_plant_set(config)
    return config, plant_set, analyze(config, plant_set=plant_set)


def _meets(lo: float, hi: float, old_lo: float, old_hi: float) -> bool:
    tol = REL * abs(old_hi)
    return lo <= old_hi + tol and old_lo - tol <= hi


def _added(upper: float, roundoff: float) -> float:
    """What issue 26 adds above the old (tight) upper end: the roundoff bound and the first level step."""
    return roundoff + LEVEL_STEP * upper + REL * upper


def test_per_joint_intervals_reproduce_the_committed_report(paper):
    _, _, result = paper
    # the committed finding: not monotone (||E||_inf > 1), but the coupled arm converges (issue 24)
    assert result.holds is True and result.coupled_holds is False and result.coupled_converges is True
    for j in result.joints:
        for kind in ("control", "command"):
            v = j.ilc[kind]
            old_lo, old_hi = COMMITTED_SAMPLED[(j.joint, kind)]
            lo, hi = v.sampled.hinf_lower, v.sampled.hinf_upper
            assert v.holds and j.holds
            roundoff = v.sampled.norm.roundoff
            assert _meets(lo, hi, old_lo, old_hi), (j.joint, kind, lo, hi, old_lo, old_hi)
            assert -REL * old_hi <= hi - old_hi <= _added(hi, roundoff), (j.joint, kind, hi, old_hi, roundoff)
            # not looser than the old interval (its printed width, plus the print rounding) but for what is added
            assert hi - lo <= max(old_hi - old_lo, 0.0) + 2 * REL * old_hi + _added(hi, roundoff)
            # exact inversion on the nominal model: roundoff only (its bound, <= 2.7e-10 here, included)
            assert v.nominal.hinf_upper < 1e-9
        if j.joint in COMMITTED_WORST_RATIO:
            assert j.ilc["control"].worst_inertia_ratio == pytest.approx(COMMITTED_WORST_RATIO[j.joint], rel=1e-11)


def test_coupled_intervals_reproduce_the_committed_report(paper):
    _, _, result = paper
    for kind, (old_lo, old_hi, old_samples) in COMMITTED_COUPLED.items():
        c = result.coupled[kind]
        assert not c.holds
        assert _meets(c.hinf_lower, c.hinf_upper, old_lo, old_hi), (kind, c.hinf_lower, c.hinf_upper)
        assert c.hinf_upper - c.hinf_lower <= max(old_hi - old_lo, 0.0) + 2 * REL * old_hi + TARGET_GAP * old_hi
        assert len(c.per_sample_upper) == len(old_samples)
        for new, old in zip(c.per_sample_upper, old_samples):
            assert -REL * old <= new - old <= TARGET_GAP * old


def _mp_sigma(a, b, c, d, dt_s: float, w_rad_s: float) -> mp.mpf:
    """sigma_max of C (zI - A)^-1 B + D at 30 digits (dense mpmath, independent of ilc_analysis.norms.certified)."""
    z = mp.exp(1j * mp.mpf(w_rad_s) * mp.mpf(dt_s))
    am, bm, cm, dm = (mp.matrix(np.asarray(x, float).tolist()) for x in (a, b, c, d))
    h = cm * mp.inverse(z * mp.eye(am.rows) - am) * bm + dm
    return max(mp.svd_c(h, compute_uv=False)) if h.rows > 1 or h.cols > 1 else abs(h[0, 0])


def _pencil_min_circle_distance(a, b, c, d, gamma: float) -> float:
    """min | |lambda| - 1 | over the level-gamma symplectic pencil, built here from its textbook form."""
    n, m = b.shape
    c, d = c / gamma, d / gamma
    z = np.zeros
    e = np.block([[np.eye(n), z((n, n)), z((n, m))], [c.T @ c, a.T, c.T @ d], [z((m, n)), z((m, n)), z((m, m))]])
    f = np.block([[a, z((n, n)), b], [z((n, n)), np.eye(n), z((n, m))], [-d.T @ c, -b.T, np.eye(m) - d.T @ d]])
    lam = sla.eigvals(f, e)
    lam = lam[np.isfinite(lam)]
    return float(np.min(np.abs(np.abs(lam) - 1.0)))


def test_joint_interval_against_mpmath_and_the_pencil(paper):
    """Joint 3, control-based, worst inertia ratio: mpmath on a fine grid around the peak stays inside
    [lower - roundoff, upper]; the pencil at gamma = upper has no eigenvalue near the unit circle."""
    config, _, result = paper
    j = result.joints[2]
    v = j.ilc["control"]
    gains = PdGains(kp=config.joint("pd.kp", 2), kd=config.joint("pd.kd", 2))
    law = _law_of(config, 2, "control", gains)[0]
    loop = joint_plants(config, 2, alpha=v.worst_inertia_ratio)[0]
    sys = error_operator(law, loop.lti("u_ilc")).causal
    mp.mp.dps = 30
    w0 = 2 * np.pi * v.sampled.peak_hz
    vals = [_mp_sigma(sys.a, sys.b, sys.c, sys.d, sys.dt_s, w) for w in w0 * (1 + np.linspace(-1e-3, 1e-3, 21))]
    peak = float(max(vals))
    roundoff = v.sampled.norm.roundoff
    assert v.sampled.hinf_lower - max(roundoff, 1e-15) <= peak * (1 + 1e-13)
    assert peak <= v.sampled.hinf_upper
    # tight: within the added roundoff bound (and the first level step) of the true peak
    assert v.sampled.hinf_upper - peak <= REL * peak + _added(peak, roundoff)
    assert _pencil_min_circle_distance(sys.a, sys.b, sys.c, sys.d, v.sampled.norm.level_upper) > 1e-8


def test_coupled_interval_against_mpmath_and_the_pencil(paper):
    """The worst coupled control sample (t = 1 s): 30-digit sigma_max near the peak lies in the interval."""
    config, plant_set, result = paper
    c = result.coupled["control"]
    k = int(np.argmin(np.abs(plant_set.coupling_times_s - c.worst_time_s)))
    from ilc_analysis.analysis import _coupled_inputs  # noqa: PLC0415 - the laws and factors analyze uses
    laws, factors = _coupled_inputs(config)
    sys = coupled_error_operator(laws["control"], factors, plant_set.couplings[k])
    mp.mp.dps = 30
    w0 = 2 * np.pi * c.peak_hz
    peak = float(max(_mp_sigma(sys.A, sys.B, sys.C, sys.D, sys.dt, w) for w in w0 * (1 + np.array([-1e-4, 0, 1e-4]))))
    n = certified_hinf(sys.A, sys.B, sys.C, sys.D, dt_s=sys.dt, tol=1e-10)
    assert n.upper == c.hinf_upper
    assert n.lower - n.slack <= peak <= n.upper
    assert n.upper - peak <= REL * peak + _added(peak, n.roundoff)
    assert _pencil_min_circle_distance(sys.A, sys.B, sys.C, sys.D, n.level_upper) > 1e-8
