"""Robust-filter design (ilc_analysis/design/q_cutoff.py): the spectral formulas against an independent
Monte-Carlo of the lifted trial recursion, closed forms at Q = 1, the design's optimality and
feasibility, and the sympy derivation (proofs/q_design_error.py).

Oracles: dense lifted matrices built here from scipy.signal.lfilter impulse responses of the
first-order plant P(z) = b/(z - a) and a scipy.signal.butter Q (never the code's filters), a numpy
loop over trials, and frequency responses from scipy.signal.freqz.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.signal as sig
from hypothesis import given
from hypothesis import strategies as st

from ilc_analysis.ilc.filters import robust_filter
from ilc_analysis.ilc.laws import p_law
from ilc_analysis.design.q_cutoff import (Spectra, cutoff_grid, design_cutoff, noise_amplification, predicted_rms,
                                   repetitive_gain)
from ilc_analysis.systems.lti import Lti
from proofs import q_design_error

DT_S = 1e-3


def _plant(a: float, b: float) -> Lti:
    """P(z) = b / (z - a) as a state space (rel. degree 1: the code's e = P v + d, positive sign)."""
    return Lti([[a]], [[1.0]], [[b]], [[0.0]], DT_S, "P", "test")


def _lifted_filter(bnum, aden, n: int) -> np.ndarray:
    """Lower-triangular Toeplitz of a causal filter from its impulse response (lfilter)."""
    imp = np.zeros(n)
    imp[0] = 1.0
    h = sig.lfilter(bnum, aden, imp)
    return sla.toeplitz(h, np.zeros(n))


def _lifted_loop(a: float, b: float, gamma: float, fc_hz: float | None, zero_phase: bool, n: int):
    """(T, Qm): e[1:] = T v + d' (one-step advance folded in) and the lifted Q; law v+ = Q(v - gamma e[k+1])."""
    h = b * a ** np.arange(n)                       # h[k] = coefficient of v[j] in e[j + 1 + k]
    t_mat = sla.toeplitz(h, np.zeros(n))
    if fc_hz is None:
        qm = np.eye(n)
    else:
        bq, aq = sig.butter(2, fc_hz, fs=1.0 / DT_S)
        f = _lifted_filter(bq, aq, n)
        qm = f.T @ f if zero_phase else f
    return t_mat, qm


def _responses(a: float, b: float, gamma: float, fc_hz: float | None, zero_phase: bool, w: np.ndarray):
    """Textbook (G, Q, L) on w by freqz: G = -P, L = s K = -gamma z (the p-type law, derived sign)."""
    _, p = sig.freqz([0.0, b], [1.0, -a], worN=w * DT_S)
    if fc_hz is None:
        q = np.ones_like(p)
    else:
        bq, aq = sig.butter(2, fc_hz, fs=1.0 / DT_S)
        _, q1 = sig.freqz(bq, aq, worN=w * DT_S)
        q = np.abs(q1) ** 2 + 0j if zero_phase else q1
    return -p, q, -gamma * np.exp(1j * w * DT_S)


def _monte_carlo(t_mat, qm, gamma, e0, sigma, *, n_real, n_trials, burn, seed):
    """Error power of the lifted recursion, per sample, averaged over trials >= burn and realizations."""
    n = e0.size
    rng = np.random.default_rng(seed)
    v = np.zeros((n_real, n))
    power = np.zeros((n_real, n))
    for j in range(n_trials):
        e = v @ t_mat.T + e0 + sigma * rng.standard_normal((n_real, n))
        if j >= burn:
            power += e * e
        v = (v - gamma * e) @ qm.T
    return power / (n_trials - burn)


@pytest.mark.parametrize("fc_hz,zero_phase", [(None, False), (60.0, False), (60.0, True)])
def test_noise_amplification_matches_monte_carlo(fc_hz, zero_phase):
    a, b, gamma, n, sigma = 0.6, 0.4, 0.8, 256, 1.0
    t_mat, qm = _lifted_loop(a, b, gamma, fc_hz, zero_phase, n)
    pw = _monte_carlo(t_mat, qm, gamma, np.zeros(n), sigma, n_real=300, n_trials=70, burn=30, seed=1)
    mid = slice(n // 4, 3 * n // 4)                 # away from the trial edges: the Toeplitz recursion ~ LTI
    per_real = pw[:, mid].mean(axis=1)
    measured, se = per_real.mean(), per_real.std(ddof=1) / math.sqrt(per_real.size)
    w = 2 * np.pi * np.fft.fftfreq(4096, DT_S)      # white n: S_n flat, RMS^2 = sigma^2 mean_w amplification
    g, q, l = _responses(a, b, gamma, fc_hz, zero_phase, np.abs(w))
    g, q, l = (np.where(w < 0, np.conj(x), x) for x in (g, q, l))
    predicted = sigma ** 2 * np.mean(noise_amplification(g, q, l))
    assert predicted > 1.05                         # the law really amplifies (the test can fail)
    # 5 standard errors of the Monte-Carlo mean (SE from the 300 independent realizations) plus 1 %
    # for the remaining edge effect of the finite Toeplitz operators inside the central half.
    assert abs(measured - predicted) <= 5 * se + 0.01 * predicted, (measured, predicted, se)


def test_repetitive_residual_matches_lifted_fixed_point():
    a, b, gamma, n = 0.6, 0.4, 0.8, 2000
    t_mat, qm = _lifted_loop(a, b, gamma, 30.0, False, n)
    tt = np.arange(n) * DT_S
    e0 = np.sin(np.pi * tt / tt[-1]) ** 2 * (np.sin(2 * np.pi * 3 * tt) + 0.5 * np.sin(2 * np.pi * 40 * tt))
    v = np.linalg.solve(np.eye(n) - qm + gamma * qm @ t_mat, -gamma * qm @ e0)     # v = Q(v - gamma(T v + e0))
    e_inf = t_mat @ v + e0
    w = 2 * np.pi * np.fft.rfftfreq(n, DT_S)
    g, q, l = _responses(a, b, gamma, 30.0, False, w)
    pred = np.fft.irfft(repetitive_gain(g, q, l) * np.fft.rfft(e0), n)
    rms = lambda x: float(np.sqrt(np.mean(x * x)))  # noqa: E731
    assert rms(e_inf) < 0.7 * rms(e0)               # the ILC removed the 3 Hz part (the 40 Hz one stays above Q)
    # the periodic (FFT) image of the Toeplitz fixed point: edges are at rest (window), so the
    # two differ by the filters' transients only; 1 % of the residual RMS.
    assert rms(e_inf - pred) <= 0.01 * rms(e_inf)


def test_q_equal_one_closed_form():
    # P = 0.5/(z - 0.5), K = z (gamma = 1), derived sign: L G = 0.5 z / (z - 0.5).
    # z = 1: 1 - LG = 0, |GL| = 1, amplification 2.  z = -1: 1 - LG = 2/3, GL = 1/3: 1 + (1/9)/(5/9) = 1.2.
    g = -0.5 / (np.array([1.0, -1.0]) - 0.5)
    l = -np.array([1.0, -1.0])
    assert np.allclose(noise_amplification(g, np.ones(2), l), [2.0, 1.2], rtol=1e-14, atol=0)
    assert np.allclose(repetitive_gain(g, np.ones(2), l), 0.0, atol=0)       # Q = 1 removes e0 entirely


def test_parseval_rms_of_spectra():
    rng = np.random.default_rng(3)
    for n in (1001, 1000):                          # odd and even N (Nyquist bin)
        x = rng.standard_normal(n)
        sp = Spectra.from_records(x, x[None, :], dt_s=DT_S)
        assert sp.rms(sp.e0) == pytest.approx(float(np.sqrt(np.mean(x * x))), rel=1e-12)


def _law(a: float, b: float, gamma: float, fc_hz: float):
    return p_law(_plant(a, b), robust_filter(2, fc_hz, DT_S), gain=gamma, ilc_type="control")


def _spectra(seed: int = 0) -> Spectra:
    n = 3000
    tt = np.arange(n) * DT_S
    e0 = 1e-3 * np.sin(np.pi * tt / tt[-1]) ** 2 * (np.sin(2 * np.pi * 2 * tt) + 0.3 * np.sin(2 * np.pi * 25 * tt))
    rng = np.random.default_rng(seed)
    noise = sig.lfilter(*sig.butter(2, 10.0, fs=1.0 / DT_S), 3e-4 * rng.standard_normal((6, n)), axis=1)
    return Spectra.from_records(e0, noise, dt_s=DT_S)


def test_design_is_feasible_and_optimal_on_the_grid():
    # margin 0.3: the worst plant of the set (b = 0.3) reaches ||Q(1 - gamma z P)|| = 0.72 at a
    # 200 Hz cutoff (freqz), so the constraint hinf_upper <= 0.7 cuts the 1..400 Hz grid
    a, b, gamma, margin = 0.6, 0.4, 0.8, 0.3
    law = _law(a, b, gamma, 10.0)
    set_ab = [(0.6, 0.3), (0.6, 0.4), (0.6, 0.55)]  # plant gains 0.75x .. 1.4x the nominal
    d = design_cutoff(law, joint=1, predict_plant=_plant(a, b), set_plants=[_plant(*p) for p in set_ab],
                      spectra=_spectra(), cap_hz=400.0, margin=margin)
    assert d.feasible and d.designed is not None
    best_grid = min(p.predicted_rms_rad for p in d.curve if p.feasible)
    assert d.designed.predicted_rms_rad <= best_grid
    assert any(not p.feasible for p in d.curve)     # the constraint is active somewhere on this grid
    # feasibility checked independently: |Q(1 - z gamma P)| on a dense freqz grid over the set
    w = np.linspace(0.0, np.pi / DT_S, 20001)
    bq, aq = sig.butter(2, d.designed.cutoff_hz, fs=1.0 / DT_S)
    _, q = sig.freqz(bq, aq, worN=w * DT_S)
    peak = max(np.max(np.abs(q * (1 - gamma * np.exp(1j * w * DT_S) * sig.freqz([0, bb], [1, -aa], worN=w * DT_S)[1])))
               for aa, bb in set_ab)
    assert peak <= d.designed.hinf_upper * (1 + 1e-9) and d.designed.hinf_upper <= 1 - margin
    js = d.to_dict()
    assert js["designed_cutoff_hz"] == d.designed.cutoff_hz and len(js["curve"]["cutoff_hz"]) == len(d.curve)
    # the constraint cuts the grid's top: the design is inside, not at a search bound
    assert js["designed_at_bound"] is None and d.designed.cutoff_hz < d.curve[-1].cutoff_hz


def test_a_design_at_the_grid_cap_says_so():
    """Without an active constraint (margin 0.05, one nominal plant) the predicted RMS keeps falling with the
    cutoff on this spectrum: the design is the grid's last cutoff, flagged (review finding)."""
    law = _law(0.6, 0.4, 0.8, 10.0)
    d = design_cutoff(law, joint=1, predict_plant=_plant(0.6, 0.4), set_plants=[_plant(0.6, 0.4)],
                      spectra=_spectra(), cap_hz=30.0, margin=0.05)
    assert d.feasible and d.designed.cutoff_hz == pytest.approx(d.curve[-1].cutoff_hz, rel=1e-9)
    assert d.at_bound == "upper" and d.to_dict()["designed_at_bound"] == "upper"


def test_no_feasible_cutoff_is_reported():
    law = _law(0.6, 0.4, 3.0, 10.0)                 # gamma b = 1.2 > ... |1 - 1.2 z/(z-0.6)| > 1 at DC
    d = design_cutoff(law, joint=2, predict_plant=_plant(0.6, 0.4), set_plants=[_plant(0.6, 0.4)],
                      spectra=_spectra(), cap_hz=100.0, f_min_hz=5.0, n_grid=4)
    assert not d.feasible and d.designed is None and "no cutoff" in d.reason
    assert d.to_dict()["designed_cutoff_hz"] is None


def test_bad_margin_and_grid_refused():
    law = _law(0.6, 0.4, 0.8, 10.0)
    with pytest.raises(ValueError, match="margin"):
        design_cutoff(law, joint=1, predict_plant=_plant(0.6, 0.4), set_plants=[_plant(0.6, 0.4)],
                      spectra=_spectra(), cap_hz=100.0, margin=1.5)
    with pytest.raises(ValueError, match="cap_hz"):
        cutoff_grid(0.5, DT_S, f_min_hz=1.0)


@given(gamma=st.floats(-3.0, 3.0), a=st.floats(0.0, 0.95), fc_hz=st.floats(1.0, 450.0),
       order=st.integers(1, 4), zero_phase=st.booleans())
def test_amplification_at_least_one_and_finite_iff_contraction(gamma, a, fc_hz, order, zero_phase):
    w = np.linspace(0.0, np.pi / DT_S, 257)
    _, p = sig.freqz([0.0, 1.0 - a], [1.0, -a], worN=w * DT_S)
    bq, aq = sig.butter(order, fc_hz, fs=1.0 / DT_S)
    _, q = sig.freqz(bq, aq, worN=w * DT_S)
    q = np.abs(q) ** 2 + 0j if zero_phase else q
    g, l = -p, -gamma * np.exp(1j * w * DT_S)
    amp = noise_amplification(g, q, l)
    contraction = np.abs(q * (1 - l * g)) < 1.0
    assert np.array_equal(np.isfinite(amp), contraction)
    assert np.all(amp[contraction] >= 1.0)


def test_sympy_derivation_is_proven():
    proof = q_design_error.prove()
    assert proof.proven, [i for i in proof.items if not i.proven]
    assert {i.id for i in proof.items} == {"R1", "R2", "N1", "N2", "N3", "N4", "N5"}


def test_an_unstable_learning_filter_gets_no_design():
    """Third review: design-q predicted RMS figures and reported 'smallest inf' for an L with a pole at 1.5.
    Reference: the pole given; no cutoff of Q can make an unstable L's trial map bounded."""
    from ilc_analysis.ilc.filters import robust_filter
    from ilc_analysis.ilc.laws import lti_law

    law = lti_law(robust_filter(2, 10.0, DT_S), num=[-0.001, 0.0], den=[1.0, -1.5], advance=1)
    d = design_cutoff(law, joint=1, predict_plant=_plant(0.6, 0.4), set_plants=[_plant(0.6, 0.4)],
                      spectra=_spectra(), cap_hz=30.0, n_grid=4)
    assert not d.feasible and d.designed is None and d.reason.startswith("fails closed: learning filter not stable")
