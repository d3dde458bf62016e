"""The robust filter Q is the digital Butterworth at every order (incl. 50).

References: scipy.signal.butter(..., output="sos") evaluated by
scipy.signal.sosfreqz (scipy keeps the sections separate, so it is well
conditioned at order 50) and the analytic magnitude
1/sqrt(1 + (tan(wT/2)/tan(wc T/2))^(2n)).
"""

import numpy as np
import pytest
import scipy.signal as sig

import ilc_analysis.ilc.filters as ilc_filters
from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.ilc.filters import robust_filter
from ilc_analysis.systems.lti import from_zpk


@pytest.mark.parametrize("order", [1, 2, 3, 8, 20, 50, 51])
@pytest.mark.parametrize("cutoff_hz", [20.0, 150.0])
def test_realization_matches_scipy_sos_and_the_analytic_magnitude(order, cutoff_hz):
    dt_s = 1e-3
    q = robust_filter(order, cutoff_hz, dt_s)
    f_hz = np.linspace(0.0, 499.0, 211)
    got = np.abs(q.causal.freqresp(2 * np.pi * f_hz))
    _, h = sig.sosfreqz(sig.butter(order, cutoff_hz, output="sos", fs=1 / dt_s), worN=f_hz, fs=1 / dt_s)
    ratio = np.tan(np.pi * f_hz * dt_s) / np.tan(np.pi * cutoff_hz * dt_s)
    with np.errstate(over="ignore"):         # ratio^(2n) -> inf means |Q| -> 0, as it should
        analytic = 1 / np.sqrt(1 + ratio ** (2 * order))
    # a cascade of 25 well-scaled sections: roundoff ~1e-11 measured at order 50
    # near the cutoff, where the magnitude is most sensitive to the pole positions
    np.testing.assert_allclose(got, np.abs(h), rtol=0, atol=1e-9)
    np.testing.assert_allclose(got, analytic, rtol=0, atol=1e-9)
    assert q.causal.a.shape == (order, order)          # minimal: no padded poles at 0


def test_a_broken_realization_is_refused(monkeypatch):
    """The old realization (the whole gain k ~ 1e-70 on one section) gave |Q| ~ 1e-41."""
    def whole_gain_on_one_section(sos, dt_s):
        z, p, k = sig.sos2zpk(sos)
        return from_zpk(z, p, float(np.real(k)), dt_s=dt_s, label="Q", method="butter")

    monkeypatch.setattr(ilc_filters, "_realize_sos", whole_gain_on_one_section)
    with pytest.raises(InvalidParameter, match=r"^order, cutoff_hz: expected a Butterworth Q of "
                                               r"order 50 .* got \|Q\| = .* \(error .*\)$"):
        robust_filter(50, 20.0, 1e-3)
    robust_filter(2, 20.0, 1e-3)          # low orders are fine either way


def test_check_tolerance_is_meaningful(monkeypatch):
    """A realization off by 1e-5 in gain passes nowhere near the checks' 1e-9 at DC."""
    real = ilc_filters._realize_sos
    monkeypatch.setattr(ilc_filters, "_realize_sos", lambda sos, dt_s: real(sos * np.r_[[1 + 1e-5] * 3, [1] * 3], dt_s))
    with pytest.raises(InvalidParameter, match="^order, cutoff_hz: expected a Butterworth Q of order 4"):
        robust_filter(4, 20.0, 1e-3)
