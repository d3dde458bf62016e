"""Lti wrapper: conversions to/from python-control and scipy, zeros, poles, interconnections."""

import control
import numpy as np
import pytest
import scipy.signal as sig

from ilc_analysis.exceptions import InvalidParameter, InvalidType
from ilc_analysis.systems.lti import Lti, as_lti, feedback_unity, from_zpk, series


def assert_roots_close(actual, desired, *, atol, rtol=0.0):
    """Compare root sets by greedy nearest matching (order-free): |a - r| <= atol + rtol |r|."""
    actual, desired = list(np.asarray(actual, complex)), list(np.asarray(desired, complex))
    assert len(actual) == len(desired), (actual, desired)
    for r in desired:
        i = int(np.argmin([abs(r - a) for a in actual]))
        assert abs(actual[i] - r) <= atol + rtol * abs(r), (actual, desired)
        actual.pop(i)


def _ref_tf(num, den, w):
    """Reference frequency response from scipy.signal.freqs (independent route)."""
    return sig.freqs(num, den, worN=w)[1]


def test_conversions_round_trip_python_control_and_scipy():
    num, den = [2.0, 3.0], [1.0, 4.0, 5.0]
    w = np.array([0.1, 1.0, 10.0])
    ref = _ref_tf(num, den, w)
    for obj in (control.tf(num, den), control.ss(control.tf(num, den)), sig.lti(num, den),
                sig.ZerosPolesGain(*sig.tf2zpk(num, den)), (num, den)):
        sys = as_lti(obj)
        # Tolerance 1e-12: a 2-state realization evaluated by a linear solve; roundoff only.
        np.testing.assert_allclose(sys.freqresp(w), ref, rtol=1e-12)
        back_c = sys.to_control_tf()
        np.testing.assert_allclose(back_c(1j * w), ref, rtol=1e-12)
        back_s = sys.to_scipy()
        np.testing.assert_allclose(sig.freqresp(back_s, w)[1], ref, rtol=1e-12)


def test_discrete_conversion_keeps_dt():
    d = control.tf([1.0, -0.5], [1.0, -0.9, 0.2], 0.01)
    sys = as_lti(d)
    assert sys.dt_s == 0.01
    w = np.array([1.0, 50.0])
    np.testing.assert_allclose(sys.freqresp(w), d(np.exp(1j * w * 0.01)), rtol=1e-12)
    sd = as_lti(sig.dlti([1.0, -0.5], [1.0, -0.9, 0.2], dt=0.01))
    np.testing.assert_allclose(sd.freqresp(w), d(np.exp(1j * w * 0.01)), rtol=1e-12)
    assert as_lti(sys.to_scipy()).dt_s == 0.01
    assert as_lti(sys.to_control_ss()).dt_s == 0.01


def test_zeros_and_poles_match_slycot_via_python_control():
    rng = np.random.default_rng(3)
    np.random.seed(3)                        # control.rss draws from NumPy's global generator: seeded here
    for _ in range(10):
        g = control.rss(4, 1, 1)
        g = control.ss(g.A, g.B, g.C, rng.normal(size=(1, 1)))
        sys = as_lti(g)
        # python-control zeros() uses slycot ab08nd: an independent algorithm.
        # 1e-8 (absolute, plus relative to the zero's modulus): simple zeros of a random 4-state system; the
        # QZ error is ~1e-14 times conditioning times the modulus (an unseeded run met a zero at |z| = 307
        # with 1.7e-8 absolute, 5e-11 relative, error).
        assert_roots_close(sys.zeros(), g.zeros(), atol=1e-8, rtol=1e-8)
        assert_roots_close(sys.poles(), g.poles(), atol=1e-10)


def test_from_zpk_matches_scipy_zpk_response_without_polynomials():
    z, p, k = [0.99, 0.5], [0.999, 0.998, 0.3 + 0.2j, 0.3 - 0.2j], 1e-6
    with pytest.raises(InvalidParameter, match="conjugate pairs"):
        from_zpk([], [0.3 + 0.2j], 1.0)
    sys = from_zpk(z, p, k, dt_s=1e-3)
    w = np.array([0.5, 5.0, 500.0])
    pts = np.exp(1j * w * 1e-3)
    ref = k * np.prod(pts[:, None] - np.array(z), axis=1) / np.prod(pts[:, None] - np.array(p), axis=1)
    # Relative 1e-9: poles at 0.999 amplify roundoff by ~1/(1-0.999)^2 in the sections.
    np.testing.assert_allclose(sys.freqresp(w), ref, rtol=1e-9)
    assert np.isclose(sys.gain(), k, rtol=1e-9)
    assert_roots_close(sys.zeros(), z, atol=1e-9)
    assert_roots_close(sys.poles(), p, atol=1e-9)
    # Complex zeros with only real poles: the real poles must be paired.
    sys2 = from_zpk([0.2 + 0.5j, 0.2 - 0.5j], [0.9, 0.8, 0.1], 2.0, dt_s=0.1)
    pts2 = np.exp(1j * np.array([1.0, 10.0]) * 0.1)
    ref2 = 2.0 * (pts2 - 0.2 - 0.5j) * (pts2 - 0.2 + 0.5j) / ((pts2 - 0.9) * (pts2 - 0.8) * (pts2 - 0.1))
    np.testing.assert_allclose(sys2.freqresp([1.0, 10.0]), ref2, rtol=1e-12)


def test_series_and_feedback_against_python_control():
    g1, g2 = control.tf([1.0], [1.0, 2.0]), control.tf([3.0, 1.0], [1.0, 1.0, 4.0])
    w = np.array([0.3, 3.0])
    np.testing.assert_allclose(series(as_lti(g1), as_lti(g2)).freqresp(w), (g2 * g1)(1j * w), rtol=1e-12)
    np.testing.assert_allclose(feedback_unity(as_lti(g2)).freqresp(w), control.feedback(g2, 1)(1j * w), rtol=1e-12)


def test_series_refuses_mixed_domains():
    with pytest.raises(InvalidParameter, match="same time domain"):
        series(as_lti(([1.0], [1.0, 1.0])), as_lti(([1.0], [1.0, 0.5], 0.1)))


def test_bad_inputs_are_named():
    with pytest.raises(InvalidType, match="system: expected"):
        as_lti("not a system")
    with pytest.raises(InvalidParameter, match="dt_s"):
        Lti([[0.0]], [[1.0]], [[1.0]], [[0.0]], -1.0)
    with pytest.raises(InvalidParameter, match="a: expected finite"):
        Lti([[np.nan]], [[1.0]], [[1.0]], [[0.0]])
    with pytest.raises(InvalidParameter, match="SISO"):
        as_lti(control.rss(2, 2, 1))
