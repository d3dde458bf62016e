"""The coupled transient's rules (monotone_from_trial, peak_growth, converges, the worst sample, the
divergence screen) on trial-to-trial operators whose ||E^j||_inf are known in closed form.

Each coupling sample's E is constructed here instead of from an arm (``coupled_error_operator`` is
replaced by a table): E(z) = D h(z) I with a constant 2 x 2 matrix D and the scalar low-pass
h(z) = (1 - a)/(z - a), 0 < a < 1, whose modulus is at most 1 and equals 1 only at z = 1.  So
E(e^{jwT})^j = D^j h^j and ||E^j||_inf = sigma_max(D^j) exactly, at w = 0; for D = [[p, q], [0, p]]
(non-normal: the powers first grow, then decay)

    D^j = [[p^j, j q p^(j-1)], [0, p^j]],   sigma_max = (|q_j| + sqrt(q_j^2 + 4 p_j^2)) / 2.

The spectral radius of E(e^{jwT}) is max |eig D| |h| <= the largest |eigenvalue| of D, reached at w = 0.

Mutations these tests kill (tools/mutations.toml): M51 (monotone from the first power whose LOWER end is
below 1), M52 (peak growth = the first bound, not the largest), M53 (the worst sample the smallest norm),
M54 (``monotone`` = converges), M55 (a coupled condition that failed closed without a reason not reused),
M64 (the divergence screen with the smallest eigenvalue modulus).
"""

from __future__ import annotations

from types import SimpleNamespace

import control
import numpy as np
import pytest

from ilc_analysis.ilc.coupled import CoupledCondition, mimo_interval
from ilc_analysis.prediction import transient as T

DT = 1e-3
A_POLE = 0.5
LAWS = [SimpleNamespace(ilc_type="control")] * 2        # only ilc_type is read (the operators are given)


def _e(d: np.ndarray) -> control.StateSpace:
    """E(z) = D (1 - a)/(z - a): A = a I, B = (1 - a) I, C = D."""
    return control.ss(A_POLE * np.eye(2), (1 - A_POLE) * np.eye(2), np.asarray(d, float), np.zeros((2, 2)), DT)


def _sigma(p: float, q: float, j: int) -> float:
    """sigma_max([[p, q], [0, p]]^j) in closed form."""
    pj, qj = p ** j, j * q * p ** (j - 1)
    return (abs(qj) + np.sqrt(qj ** 2 + 4 * pj ** 2)) / 2


def _transient(monkeypatch, ds, **kw):
    """coupled_transient over one coupling sample per matrix of ``ds`` (sample i is W = [[i]], at t = i s)."""
    systems = [_e(d) for d in ds]
    monkeypatch.setattr(T, "coupled_error_operator", lambda laws, factors, w: systems[int(w[0, 0])])
    couplings = np.arange(len(ds), dtype=float).reshape(-1, 1, 1)
    return T.coupled_transient(LAWS, [None, None], couplings, times_s=np.arange(len(ds), dtype=float), **kw)


GROWTH = np.array([[0.8, 0.5], [0.0, 0.8]])   # 1.088, 1.155, 1.182, 1.168, 1.120, 1.048, 0.963: peak at j = 3


def test_growth_peaks_after_the_first_trial(monkeypatch):
    tr = _transient(monkeypatch, [GROWTH])
    expected = [_sigma(0.8, 0.5, j) for j in range(1, 8)]
    assert np.argmax(expected) == 2 and expected[5] > 1.0 > expected[6]            # the inputs' shape
    # the certified intervals contain the closed forms (relative width <= 1e-6; evaluated at w = 0 exactly)
    for lo, hi, x in zip(tr.transient_lower, tr.transient, expected):
        assert lo <= x * (1 + 1e-12) and x <= hi <= x * (1 + 1e-6)
    assert tr.converges and tr.monotone_from_trial == 7 and not tr.monotone
    assert tr.peak_growth == max(tr.transient[:6]) == tr.transient[2]               # j = 3, not j = 1
    assert tr.to_dict()["monotone"] is False
    assert tr.sentence() == "converges; the error can grow by up to 18 % over the first 3 trials; monotone from trial 7"


def test_the_worst_sample_decides_every_power(monkeypatch):
    """Sample 0 (0.5 I, every power < 1) first, then the growing one: the worst is sample 1 at every j."""
    tr = _transient(monkeypatch, [0.5 * np.eye(2), GROWTH])
    assert tr.monotone_from_trial == 7 and tr.worst_time_s == (1.0,) * 7
    assert tr.transient[0] == pytest.approx(_sigma(0.8, 0.5, 1), rel=1e-6)        # the certified gap
    assert all(lo <= hi for lo, hi in zip(tr.transient_lower, tr.transient))


def _straddle_q() -> tuple[float, tuple[float, float, float]]:
    """q with lower < 1 < upper for D = [[0.5, q], [0, 0.5]] (sigma_max = 1 at q = 0.75), by bisection."""
    lo_q, hi_q = 0.7, 0.8
    for _ in range(80):
        q = 0.5 * (lo_q + hi_q)
        iv = mimo_interval(_e([[0.5, q], [0.0, 0.5]]))
        if iv[1] <= 1.0:
            lo_q = q
        elif iv[0] >= 1.0:          # at q = 0.75 the evaluated lower end is 1.0 exactly: not below 1
            hi_q = q
        else:
            return q, iv
    raise AssertionError("no q with lower < 1 < upper found")


def test_monotone_is_decided_on_the_verified_upper_end(monkeypatch):
    """||E||_inf's interval straddles 1 (the true norm may be below 1, but that is not certified): not
    monotone; ||E^2|| = 0.83 < 1 is certified, so monotone from trial 2, the growth bound just above 1."""
    q, (lo, hi, _) = _straddle_q()
    assert lo < 1.0 < hi and q == pytest.approx(0.75, abs=1e-6)
    tr = _transient(monkeypatch, [np.array([[0.5, q], [0.0, 0.5]])])
    assert tr.transient_lower[0] < 1.0 < tr.transient[0]
    assert tr.monotone_from_trial == 2 and not tr.monotone and tr.converges
    assert tr.peak_growth == tr.transient[0]
    assert tr.transient[1] == pytest.approx(_sigma(0.5, q, 2), rel=1e-6)                 # the certified gap


def test_a_spectral_radius_above_one_stops_at_the_first_power(monkeypatch):
    """eig D = 1.2 and 0.5: rho(E(e^{j0})) = 1.2, so ||E^j|| >= 1.2^j and no power can be below 1."""
    tr = _transient(monkeypatch, [np.array([[1.2, 0.3], [0.0, 0.5]])])
    assert not tr.converges and tr.monotone_from_trial is None and len(tr.transient) == 1
    assert tr.reason.startswith("diverges: spectral radius of E = 1.2 > 1 at 0 Hz")
    rho, f_hz = T.spectral_radius_peak(_e([[1.2, 0.3], [0.0, 0.5]]))
    # max |eig| at w = 0: 1.2 |h(1)| = 1.2, from one 2 x 2 eigenvalue solve (roundoff ~1e-16)
    assert rho == pytest.approx(1.2, rel=1e-12) and f_hz == 0.0


def test_a_condition_that_failed_closed_is_reused(monkeypatch):
    """A coupled condition with an unbounded upper end fails the transient closed even with no reason and
    no sample evaluated; here E itself (0.5 I) would converge monotonically."""
    bad = CoupledCondition("control", float("nan"), float("inf"), False, float("nan"), float("nan"), 0, (), "")
    tr = _transient(monkeypatch, [0.5 * np.eye(2)], condition=bad)
    assert not tr.converges and tr.reason == "the coupled condition failed closed" and tr.transient == (float("inf"),)
    assert _transient(monkeypatch, [0.5 * np.eye(2)]).monotone                    # the same E without it
