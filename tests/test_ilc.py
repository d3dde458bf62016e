"""ILC laws and error operators against independent closed forms and dense lifted algebra.

Hypothesis space (property test): critically damped gains with kp in
[1, 1e5] (kd = 2 sqrt(kp)), T in [1e-4, 1e-2], robust cutoff a fraction
[0.01, 0.2] of the sampling frequency, order 1..4.
"""

import control
import numpy as np
import pytest
import scipy.linalg as sla
import scipy.signal as sig
from hypothesis import given
from hypothesis import strategies as st

from ilc_analysis.systems.discretize import impulse_invariant, zoh
from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.ilc.convergence import (convergence, converged_error_spectrum, default_law, error_operator, lti_filter,
                              make_law, simulate_trials)
from ilc_analysis.ilc.filters import causality_requirement, learning_operator, robust_filter
from ilc_analysis.ilc.lifted import lifted_converged_error
from ilc_analysis.systems.pd_loops import PdGains, loop_G, loop_Gr
from strategies import log_uniform

T = 1e-3
GAINS = PdGains(kp=3600.0, kd=120.0)


def g_bar_closed_form(z, kp, dt):
    """Appendix: G_bar = T^2 a z/(z - a)^2, a = exp(-sqrt(kp) T) (worked in the test)."""
    a = np.exp(-np.sqrt(kp) * dt)
    return dt * dt * a * z / (z - a) ** 2


def test_learning_operator_inverts_the_nominal_plant():
    p = impulse_invariant(loop_G(GAINS), T)
    w = np.array([1.0, 100.0, 2000.0])
    z = np.exp(1j * w * T)
    k_der = learning_operator(p, variant="derived")
    k_pr = learning_operator(p, variant="printed")
    # K = zL: derived K G_bar = 1; printed K G_bar = z.  1e-9: poles at 0.94.
    np.testing.assert_allclose(k_der.freqresp(w) * g_bar_closed_form(z, 3600.0, T), 1.0, rtol=1e-9)
    np.testing.assert_allclose(k_pr.freqresp(w) * g_bar_closed_form(z, 3600.0, T), z, rtol=1e-9)
    assert k_der.advance == 1 and k_pr.advance == 2


def test_error_operator_on_zoh_plant_matches_hand_formula():
    """E = Q (1 - P_zoh / G_bar) with P_zoh from python-control's sample_system."""
    p_nom = impulse_invariant(loop_G(GAINS), T)
    law = default_law("control", p_nom, order=2, cutoff_hz=20.0)
    pz = control.sample_system(control.tf([1.0], [1.0, 120.0, 3600.0]), T, method="zoh")
    b, a = sig.butter(2, 20.0, fs=1 / T)
    w = np.array([0.5, 30.0, 125.0, 900.0])
    z = np.exp(1j * w * T)
    q = np.polyval(b, z) / np.polyval(a, z)
    ref = q * (1.0 - pz(z) / g_bar_closed_form(z, 3600.0, T))
    got = error_operator(law, zoh(loop_G(GAINS), T)).freqresp(w)
    # atol 1e-8: at low frequency E is 1 - P/G_bar ~ 3e-4, a difference of
    # near-equal numbers; the reference's polynomial tf (coefficients ~1e-7 at
    # T = 1 ms) carries ~1e-9 absolute error there.
    np.testing.assert_allclose(got, ref, rtol=1e-7, atol=1e-8)


def test_lti_filter_matches_dimpulse_including_delay():
    p = zoh(loop_G(GAINS), T)
    n = 60
    u = np.zeros(n)
    u[0] = 1.0
    _, ref, _ = sig.dlsim(p.to_scipy(), u)
    np.testing.assert_allclose(lti_filter(p).apply(u), np.ravel(ref), atol=1e-15)


def _toeplitz_lower(h):
    return sla.toeplitz(h, np.zeros_like(h))


def test_simulate_trials_equals_dense_lifted_recursion():
    """Dense reference: e^j = P_N v^j + d with v^{j+1} = Q_N (v^j - K_N e^j_(shifted))."""
    n = 120
    p_nom = impulse_invariant(loop_G(GAINS), T)
    plant = zoh(loop_G(GAINS), T)
    law = default_law("control", p_nom, order=2, cutoff_hz=20.0)
    imp = np.zeros(n + 1)
    imp[0] = 1.0
    _, hp, _ = sig.dlsim(plant.to_scipy(), imp)
    P = _toeplitz_lower(np.ravel(hp))                       # (n+1) x (n+1)
    Qn = _toeplitz_lower(sig.sosfilt(law.q.sos, imp[:n]))
    # K = G_bar^-1 = (z - a)^2 / (T^2 a z): FIR taps on e(k+1), e(k), e(k-1).
    a = np.exp(-60.0 * T)
    taps = np.array([1.0, -2 * a, a * a]) / (T * T * a)
    K = np.zeros((n, n + 1))
    for k in range(n):
        for i, c in enumerate(taps):
            if 0 <= k + 1 - i <= n:
                K[k, k + 1 - i] = c
    d = 1e-3 * np.sin(np.linspace(0, 3 * np.pi, n + 1))
    v = np.zeros(n)
    ref = []
    for _ in range(4):
        e = P[:, :n] @ v + d
        ref.append(e)
        v = Qn @ (v - K @ e)
    got = simulate_trials(law, plant, d, 3)
    np.testing.assert_allclose(got, np.array(ref), rtol=1e-9, atol=1e-15)


def test_converged_error_lifted_and_spectrum_agree_with_iteration():
    p_nom = impulse_invariant(loop_Gr(GAINS), T)
    plant = zoh(loop_Gr(GAINS), T)
    law = default_law("command", p_nom, order=2, cutoff_hz=20.0)
    t = np.arange(3000) * T
    d = 1e-3 * np.sin(2 * np.pi * 2 * t) * np.sin(np.pi * t / t[-1]) ** 2
    last = simulate_trials(law, plant, d, 60)[-1]
    np.testing.assert_allclose(lifted_converged_error(law, plant, d), last, atol=1e-12)
    # The FFT fixed point assumes periodicity: away from the ends it matches to
    # the size of the end transient (the window makes d small there).
    spec = converged_error_spectrum(law, plant, d)
    assert np.max(np.abs(spec - last)[300:-300]) < 2e-3 * np.max(np.abs(last))


def test_zero_phase_filter_is_symmetric_and_matches_sosfiltfilt_inside():
    q = robust_filter(3, 13.0, T, zero_phase=True)
    n = 400
    m = np.column_stack([q.apply(np.eye(n)[:, i]) for i in range(n)])
    np.testing.assert_allclose(m, m.T, atol=1e-14)
    x = np.sin(np.linspace(0, 8 * np.pi, 4000)) + 0.3 * np.cos(np.linspace(0, 90 * np.pi, 4000))
    ours = q.apply(x)
    ref = sig.sosfiltfilt(q.sos, x)
    # Edges differ (sosfiltfilt pads and sets initial states); in the interior
    # both are |Q|^2 filtering: agreement to 1e-6 of the signal amplitude.
    assert np.max(np.abs(ours - ref)[500:-500]) < 1e-6


def test_errors_named():
    with pytest.raises(InvalidParameter, match="^cutoff_hz: expected below the Nyquist"):
        robust_filter(2, 600.0, T)
    with pytest.raises(InvalidParameter, match="type: expected"):
        make_law("position", impulse_invariant(loop_G(GAINS), T), robust_filter(2, 20.0, T))
    with pytest.raises(InvalidParameter, match="minimum-phase"):
        learning_operator(impulse_invariant(loop_Gr(kp=1.0, kd=0.05), 1.0))
    with pytest.raises(InvalidParameter, match="variant"):
        causality_requirement(1, variant="other")


@given(kp=log_uniform(1.0, 1e5), dt=log_uniform(1e-4, 1e-2), frac=st.floats(0.01, 0.2),
       order=st.integers(1, 4), kind=st.sampled_from(["control", "command"]))
def test_derived_law_converges_and_printed_law_diverges_on_nominal(kp, dt, frac, order, kind):
    gains = PdGains.critically_damped(kp)
    p = impulse_invariant((loop_G if kind == "control" else loop_Gr)(gains), dt)
    q = robust_filter(order, frac / dt, dt)
    der = convergence(make_law(kind, p, q), p)
    prt = convergence(make_law(kind, p, q, variant="printed"), p)
    # Derived: E = Q (1 - P^-1 P) = 0 up to roundoff of the non-minimal
    # realization (a double pole at exp(-sqrt(kp) T), as close as 1 - 1e-4,
    # amplifies it by ~1/(1 - a)^2); 1e-4 is far below any meaningful contraction.
    assert der.hinf < 1e-4 and der.holds
    # Printed: E = Q (1 + z); at DC |Q(1) * 2| = 2 exactly.
    assert prt.hinf >= 2.0 - 1e-6 and not prt.holds


@pytest.mark.parametrize("taps", [3, 10, 21])
def test_lti_filter_of_a_long_fir_matches_lfilter(taps):
    """An FIR of many taps (z^(n-1) poles at 0, zeros on the unit circle) realises as sections: scipy's
    keep_odd pairing raised IndexError for 10 taps (a traceback from `ctilc ilc --law lti`); the
    reference is scipy.signal.lfilter of the same taps, which needs no pairing."""
    b = np.linspace(1.0, 2.0, taps) / taps
    a = np.r_[1.0, np.zeros(taps - 1)]
    f = lti_filter(sig.dlti(b, a, dt=1e-3))
    x = np.random.default_rng(taps).standard_normal(300)
    # tolerance: sections of unit-circle zeros from np.roots of the taps (roundoff ~1e-13 of |x|)
    np.testing.assert_allclose(f.apply(x), sig.lfilter(b, a, x), rtol=0, atol=1e-11 * np.max(np.abs(x)))


@pytest.mark.parametrize("num,den", [
    ([1.0 / 64] * 64, [1.0] + [0.0] * 63),                   # FIR of 64 taps: sections 2e-3 off (measured)
    (np.poly([0.9] * 20)[::-1][:1].tolist(), np.poly([0.9] * 20).tolist()),   # 1 / (z - 0.9)^20: clustered poles
])
def test_coefficients_their_roots_do_not_reproduce_are_refused(num, den):
    """The zpk route of tf_to_lti is refused when its impulse response is not the coefficients' own recursion
    (scipy.signal.lfilter, the reference) to 1e-8, instead of silently becoming another filter."""
    from ilc_analysis.ilc.laws import tf_to_lti

    with pytest.raises(InvalidParameter, match=r"^l_num: expected coefficients \(with l_den\) whose zeros"):
        tf_to_lti("l_num", num, "l_den", den, 1e-3)
