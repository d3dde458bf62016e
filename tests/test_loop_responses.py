"""The data behind the report's engineering figures, checked against independent definitions.

* Loop Bode (:mod:`ilc_analysis.dob.loop_bode`): the gain margins are the
  inertia-ratio interval of stability (:func:`ilc_analysis.dob.robust.alpha_stability_interval`,
  an eigenvalue-crossing computation that never looks at a Bode plot), the
  closed loop at the margin has a mode on the unit circle, and the phase
  margin is :func:`ilc_analysis.dob.robust.loop_margins`' (same definition,
  computed on another grid and Schur form).
* zLP locus (:mod:`ilc_analysis.ilc.learning_locus`): Q (1 - zLP) is the error
  operator :func:`ilc_analysis.ilc.convergence.error_operator` (a state-space
  series connection), for the inversion law and a P-type law; zLP = 1 on the
  nominal model; the grid never exceeds the certified norm.
* Coupled sigma_max (:mod:`ilc_analysis.ilc.coupled_response`): with a
  diagonal W it is the largest of the joints' own |Q (1 - zLP)| (the operator
  is block diagonal); with a coupling W the grid maximum lies inside the
  certified interval of :func:`ilc_analysis.ilc.coupled.coupled_condition`.
"""

from __future__ import annotations

import numpy as np
import pytest

from ilc_analysis import PdGains, design_q, discretize_dob, impulse_invariant, loop_G, make_law, robust_filter
from ilc_analysis.systems.pd_loops import loop_Gr
from ilc_analysis.dob.loop_bode import loop_bode
from ilc_analysis.dob.robust import alpha_stability_interval, loop_margins
from ilc_analysis.dob.sampled_loop import loop_factor, sampled_loop, sampled_loop_ss
from ilc_analysis.exceptions import InvalidParameter, InvalidType
from ilc_analysis.ilc.convergence import convergence, error_operator
from ilc_analysis.ilc.coupled import coupled_condition
from ilc_analysis.ilc.coupled_response import coupled_response
from ilc_analysis.ilc.laws import p_law
from ilc_analysis.ilc.learning_locus import learning_locus

DT = 1e-3
#: Two of the paper's joints: the slowest DOB (joint 1, 15 Hz) and the stiffest gains (joint 6, 30 Hz).
JOINTS = ((PdGains(3600.0, 120.0), 15.0), (PdGains(11025.0, 210.0), 30.0))


@pytest.mark.parametrize("joint", [0, 1])
@pytest.mark.parametrize("delay", [0, 1])
@pytest.mark.parametrize("alpha", [1.0, 1.6])
def test_gain_margins_are_the_inertia_ratio_interval_and_put_a_mode_on_the_circle(joint, delay, alpha):
    gains, cutoff = JOINTS[joint]
    fac = loop_factor(gains, design_q(2, cutoff), dt_s=DT, delay_samples=delay)
    b = loop_bode(fac, alpha=alpha)
    lo, hi = alpha_stability_interval(fac, alpha_ref=alpha)
    # Brent refinement to 1e-12 relative in frequency; the interval's eigenvalue crossings to ~1e-9: 1e-6 dB.
    assert b.gain_margin_db == pytest.approx(-20 * np.log10(lo / alpha), abs=1e-6)
    assert b.gain_reduction_margin_db == pytest.approx(20 * np.log10(hi / alpha), abs=1e-6)
    for margin_db, sign in ((b.gain_margin_db, 1.0), (b.gain_reduction_margin_db, -1.0)):
        beta = 10 ** (sign * margin_db / 20) / alpha          # the loop gain moved by the margin
        rho = np.max(np.abs(np.linalg.eigvals(fac.a(beta))))
        assert rho == pytest.approx(1.0, abs=1e-7)             # a mode on the unit circle: the stability limit
    if alpha == 1.0:
        ref = loop_margins(fac, alpha_min=0.5, alpha_max=2.0)
        assert b.phase_margin_deg == pytest.approx(ref.phase_margin_deg, abs=1e-7)
        assert b.gain_crossover_hz == pytest.approx(ref.crossover_hz, rel=1e-9)


def test_bode_curves_cross_where_the_margins_say():
    fac = loop_factor(*[JOINTS[0][0]], design_q(2, 15.0), dt_s=DT, delay_samples=1)
    b = loop_bode(fac)
    mag_at = np.interp(np.log(b.gain_crossover_hz), np.log(b.f_hz), b.magnitude_db)
    phase_at = np.interp(np.log(b.phase_crossover_hz), np.log(b.f_hz), b.phase_deg)
    assert abs(mag_at) < 0.05                                  # |L| = 1 at the gain crossover (grid interpolation)
    assert abs((phase_at + 180.0 + 180.0) % 360.0 - 180.0) < 0.5   # arg L = -180 deg (mod 360) at the phase crossover
    assert -360.0 < b.phase_deg[0] <= 0.0 and b.phase_deg[0] == pytest.approx(-270.0, abs=5.0)  # three integrators


def test_loop_bode_refuses_bad_input():
    fac = loop_factor(*[JOINTS[0][0]], design_q(2, 15.0), dt_s=DT)
    with pytest.raises(InvalidParameter, match="f_hz: expected at least 2 ascending"):
        loop_bode(fac, f_hz=[10.0, 1.0])
    with pytest.raises(InvalidParameter, match="alpha"):
        loop_bode(fac, alpha=0.0)
    with pytest.raises(InvalidType, match="fac: expected a LoopFactor"):
        loop_bode("loop")


def _law(kind: str, gains: PdGains, cutoff_hz: float = 20.0):
    model = loop_G if kind == "control" else loop_Gr
    return make_law(kind, impulse_invariant(model(gains), DT), robust_filter(2, cutoff_hz, DT))


@pytest.mark.parametrize("law_kind", ["inversion", "p"])
def test_locus_error_gain_is_the_error_operator(law_kind):
    gains, cutoff = JOINTS[0]
    nominal = impulse_invariant(loop_G(gains), DT)
    q = robust_filter(2, 20.0, DT)
    law = make_law("control", nominal, q) if law_kind == "inversion" else p_law(nominal, q, gain=0.5 / 2.8e-4,
                                                                                 ilc_type="control")
    plant = sampled_loop(gains, discretize_dob(design_q(2, cutoff), dt_s=DT), dt_s=DT, alpha=1.6)
    f = np.geomspace(0.1, 500.0, 300)
    loc = learning_locus(law, plant, f_hz=f)
    ref = np.abs(error_operator(law, plant).freqresp(2 * np.pi * f))
    np.testing.assert_allclose(loc.error_gain, ref, rtol=1e-9, atol=1e-12)   # two evaluations of one system
    assert np.max(loc.error_gain) <= convergence(law, plant).hinf_upper * (1 + 1e-9)


def test_locus_is_the_centre_of_the_disc_on_the_nominal_model():
    gains, _ = JOINTS[1]
    nominal = impulse_invariant(loop_G(gains), DT)
    loc = learning_locus(_law("control", gains), nominal, f_hz=np.geomspace(0.1, 500.0, 100))
    np.testing.assert_allclose(loc.zlp, 1.0, atol=1e-9)                   # L = (z P)^-1 inverts P exactly
    assert loc.largest_distance_in_passband < 1e-9
    with pytest.raises(InvalidParameter, match="f_hz"):
        learning_locus(_law("control", gains), nominal, f_hz=[1.0, 600.0])


def _two_joint_inputs(kind: str):
    laws, factors = [], []
    for gains, cutoff in JOINTS:
        dob = discretize_dob(design_q(2, cutoff), dt_s=DT)
        laws.append(_law(kind, gains, 20.0))
        factors.append(loop_factor(gains, dob, dt_s=DT))
    return laws, factors, JOINTS


@pytest.mark.parametrize("kind", ["control", "command"])
def test_coupled_sigma_with_a_diagonal_coupling_is_the_largest_joint_operator(kind):
    laws, factors, joints = _two_joint_inputs(kind)
    alphas = (1.3, 1.6)
    w = np.diag([1.0 / a for a in alphas])[None]
    f = np.geomspace(0.1, 500.0, 200)
    resp = coupled_response(laws, factors, w, times_s=[0.0], f_hz=f)
    inp = "u_ilc" if kind == "control" else "r"
    own = [np.abs(error_operator(law, sampled_loop_ss(g, discretize_dob(design_q(2, c), dt_s=DT), dt_s=DT,
                                                      alpha=a).lti(inp)).freqresp(2 * np.pi * f))
           for law, (g, c), a in zip(laws, joints, alphas)]
    # Two realizations of one operator: the coupled one forms z^-m I - Kc P_W, a difference of nearly equal terms
    # where the learning works (|E| ~ 1e-3 below the cutoff), so it loses ~3 digits there: 1e-6 relative, and
    # 1e-9 absolute on a gain whose limit is 1.
    np.testing.assert_allclose(resp.sigma_max[0], np.maximum(*own), rtol=1e-6, atol=1e-9)


def test_coupled_sigma_peak_lies_in_the_certified_interval():
    laws, factors, _ = _two_joint_inputs("control")
    w = np.array([[[1 / 1.3, -0.3], [-0.4, 1 / 1.6]], [[1 / 1.3, -0.3], [-0.4, 1 / 1.6]],
                  [[1 / 1.2, 0.1], [0.2, 1 / 1.5]]])
    times = [0.0, 1.0, 2.0]
    cond = coupled_condition(laws, factors, w, times)
    resp = coupled_response(laws, factors, w, times_s=times, f_hz=np.geomspace(0.1, 500.0, 4000))
    assert resp.sigma_max.shape[0] == 2                           # the repeated W is evaluated once
    assert resp.peak <= cond.hinf_upper * (1 + 1e-9)              # a grid point is a lower bound of the norm
    assert resp.peak >= cond.hinf_lower * (1 - 2e-3)              # 4000 log points: within 0.2 % of the peak
    assert resp.times_s[resp.worst] == pytest.approx(cond.worst_time_s)
    with pytest.raises(InvalidParameter, match="couplings, times_s"):
        coupled_response(laws, factors, w, times_s=[0.0], f_hz=[1.0, 2.0])
