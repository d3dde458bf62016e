"""Numeric DOB analysis: Q design, the filters of (5), the sampled loop and the cutoff bound.

References are independent of the code under test: scipy.signal.butter /
freqs / cont2discrete on the closed-form filters, python-control's
stability margins, closed forms worked here, and a time-domain simulation
of the sampled loop written from scratch in this file.
"""

from __future__ import annotations

import control
import numpy as np
import pytest
import scipy.signal as sig
from hypothesis import given, settings
from hypothesis import strategies as st

from ilc_analysis import paper
from ilc_analysis.dob.observer import (continuous_loop_modes, design_q, dob_filters, dob_state_space, paper_q_filters)
from ilc_analysis.dob.cutoff import max_stable_cutoff
from ilc_analysis.dob.robust import alpha_stability_interval, loop_margins, robust_stability
from ilc_analysis.exceptions import InvalidParameter, InvalidType
from ilc_analysis.systems.pd_loops import PdGains, paper_gains
from ilc_analysis.dob.sampled_loop import discretize_dob, disturbance_ratio, loop_factor, sampled_loop, sampled_loop_ss

T = paper.SAMPLING_PERIOD_S


# ------------------------------------------------------------ independent helpers
def butter_tf_normalized(n: int) -> tuple[np.ndarray, np.ndarray]:
    """scipy's analog Butterworth with cutoff 1 rad/s as (b, a) polynomials."""
    b, a = sig.butter(n, 1.0, analog=True, output="ba")
    return np.atleast_1d(b), a


def filters_freq(n: int, cutoff_hz: float, w_rad_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Q s^2/(1-Q) and Q/(1-Q) at j w from scipy.signal.freqs of the normalized butter."""
    wc = 2 * np.pi * cutoff_hz
    b, a = butter_tf_normalized(n)
    _, q = sig.freqs(b, a, worN=w_rad_s / wc)
    s = 1j * w_rad_s
    return q * s ** 2 / (1 - q), q / (1 - q)


def order2_filters_discrete(cutoff_hz: float, method: str = "bilinear") -> list[tuple[np.ndarray, np.ndarray]]:
    """Closed forms for order 2: F1 = wc^2 s/(s + sqrt2 wc), F2 = wc^2/(s (s + sqrt2 wc)), discretized by scipy."""
    wc = 2 * np.pi * cutoff_hz
    out = []
    for num, den in (([wc ** 2, 0.0], [1.0, np.sqrt(2) * wc]), ([wc ** 2], [1.0, np.sqrt(2) * wc, 0.0])):
        nd, dd, _ = sig.cont2discrete((num, den), T, method=method)
        out.append((np.ravel(nd), np.ravel(dd)))
    return out


def simulate_loop(kp: float, kd: float, cutoff_hz: float, *, alpha: float, delay: int, n_steps: int) -> np.ndarray:
    """Time-domain simulation of the sampled PD + DOB loop, from scratch.

    Plant q~'' = -v/alpha held over each period (exact closed form of the
    double integrator), PD with backward difference, the two order-2 DOB
    filters stepped as separate scipy state-space systems, v delayed by
    ``delay`` samples.  Starts from q~ = 1e-3, everything else at rest.
    """
    (n1, d1), (n2, d2) = order2_filters_discrete(cutoff_hz)
    f1, f2 = (sig.tf2ss(nn, dd) for nn, dd in ((n1, d1), (n2, d2)))
    x1, x2 = np.zeros(f1[0].shape[0]), np.zeros(f2[0].shape[0])
    q, qd, e_prev = 1e-3, 0.0, 0.0
    queue = [0.0] * delay
    out = np.empty(n_steps)
    for k in range(n_steps):
        out[k] = q
        e = q                                            # r = 0
        u_fb = kp * e + kd * (e - e_prev) / T
        e_prev = e
        u = -u_fb                                        # u_ILC = 0
        y1 = (f1[2] @ x1 + f1[3][:, 0] * q)[0]
        y2 = (f2[2] @ x2 + f2[3][:, 0] * u)[0]
        x1 = f1[0] @ x1 + f1[1][:, 0] * q
        x2 = f2[0] @ x2 + f2[1][:, 0] * u
        v = u_fb + (y1 - y2)                            # u_fb + u_DOB - u_ILC
        queue.append(v)
        v_a = queue.pop(0)
        acc = -v_a / alpha
        q, qd = q + T * qd + 0.5 * T * T * acc, qd + T * acc
    return out


def growth(trace: np.ndarray) -> float:
    """max|q~| over the last fifth over max|q~| over the second fifth (envelope growth)."""
    n = trace.size // 5
    return float(np.max(np.abs(trace[-n:])) / np.max(np.abs(trace[n:2 * n])))


# ------------------------------------------------------------------ Q and (5)
def test_design_q_matches_scipy_butter() -> None:
    """Poles and the -3 dB point of the paper's filters against scipy.signal.butter(output='zpk')."""
    for q, fc in zip(paper_q_filters(), paper.DOB_CUTOFF_HZ):
        _, p, k = sig.butter(2, 2 * np.pi * fc, analog=True, output="zpk")
        # Poles of a 2nd-order Butterworth are well conditioned: roundoff only.
        np.testing.assert_allclose(np.sort_complex(q.poles_rad_s), np.sort_complex(p), rtol=1e-12)
        assert abs(abs(q.freqresp([2 * np.pi * fc])[0]) ** 2 - 0.5) < 1e-12   # |Q(j wc)|^2 = 1/2 exactly


@settings(derandomize=True, max_examples=60, deadline=None, database=None)
@given(order=st.integers(min_value=1, max_value=8), log_fc=st.floats(min_value=-1.0, max_value=3.3))
def test_properness_theorem_over_order_and_cutoff(order: int, log_fc: float) -> None:
    """Theorem: for a Butterworth Q of order n and any cutoff, rel.deg Q = n, Q s^2/(1-Q) has relative
    degree n - 2 (proper iff n >= 2) and no pole at 0, Q/(1-Q) has relative degree n and a simple pole at 0.

    Hypothesis space: n in {1, ..., 8}, cutoff 10**x Hz with x in [-1, 3.3] (0.1 Hz .. 2 kHz),
    derandomized, 60 examples.  The expected values are the closed forms; the independent
    check is the asymptotic slope of scipy.signal.freqs responses.
    """
    fc = 10.0 ** log_fc
    f = dob_filters(design_q(order, fc))
    assert f.q.relative_degree == order
    assert (f.qs2.relative_degree, f.q1.relative_degree) == (order - 2, order)
    assert f.qs2.proper == (order >= 2) and f.q1.proper and f.proper == (order >= 2)
    assert f.q1.integrator and not f.qs2.integrator and f.qs2.cancelled_at_origin == 1
    wc = 2 * np.pi * fc
    hi = np.array([1e3, 1e4]) * wc
    f1, f2 = filters_freq(order, fc, hi)
    # One decade at 1e3..1e4 wc: the next term of the expansion is ~ 2.6 wc/w <= 3e-3 relative, so the
    # measured slope is within 0.01 of -(relative degree).
    assert abs(np.log10(abs(f1[1] / f1[0])) + (order - 2)) < 0.01
    assert abs(np.log10(abs(f2[1] / f2[0])) + order) < 0.01
    lo = np.array([1e-5, 1e-4]) * wc
    f1, f2 = filters_freq(order, fc, lo)
    # A simple pole at 0 gives slope -1, a simple zero slope +1, to O(w/wc) = 1e-4; 1 - Q loses
    # ~10 digits at w = 1e-5 wc, so allow 0.01.
    assert abs(np.log10(abs(f2[1] / f2[0])) + 1) < 0.01
    assert abs(np.log10(abs(f1[1] / f1[0])) - 1) < 0.01


@pytest.mark.parametrize("order", [2, 3, 4, 6])
def test_filter_poles_are_roots_of_E(order: int) -> None:
    """Poles of both filters = wc x roots of (a(s) - b)/s from scipy's butter (ba form), plus 0 for Q/(1-Q)."""
    fc = 15.0
    b, a = butter_tf_normalized(order)
    e = (a - np.concatenate([np.zeros(a.size - 1), b]))[:-1]   # (D - D(0)) / s
    ref = np.sort_complex(np.roots(e)) * 2 * np.pi * fc
    f = dob_filters(design_q(order, fc))
    # np.roots of a well-scaled degree <= 5 polynomial: relative error ~1e-13; 1e-9 leaves margin.
    np.testing.assert_allclose(np.sort_complex(f.qs2.poles_rad_s), ref, rtol=1e-9)
    p2 = np.sort_complex(f.q1.poles_rad_s)
    assert np.count_nonzero(p2 == 0) == 1
    np.testing.assert_allclose(np.sort_complex(p2[p2 != 0]), ref, rtol=1e-9)


@pytest.mark.parametrize("order", [2, 3, 4, 6])
def test_shared_realization_has_the_transfer_functions_of_5(order: int) -> None:
    """The 2-input realization reproduces Q s^2/(1-Q) and Q/(1-Q) from scipy.signal.freqs."""
    fc = 15.0
    ss = dob_state_space(dob_filters(design_q(order, fc)))
    w = 2 * np.pi * np.array([0.3, 3.0, 15.0, 60.0, 400.0])
    f1, f2 = filters_freq(order, fc, w)
    # Both sides are well-conditioned evaluations (1 - Q loses ~2 digits at 0.3 Hz): 1e-9 relative.
    np.testing.assert_allclose(ss.filter_lti("Qs2_over_1mQ").freqresp(w), f1, rtol=1e-9)
    np.testing.assert_allclose(ss.filter_lti("Q_over_1mQ").freqresp(w), f2, rtol=1e-9)
    assert np.all(ss.a[-1] == 0.0)          # the integrator of Q/(1-Q) is structural: a zero row


@pytest.mark.parametrize("method,scipy_method", [("tustin", "bilinear"), ("zoh", "zoh")])
def test_discrete_dob_equals_scipy_discretization_of_each_filter(method: str, scipy_method: str) -> None:
    """Tustin / ZOH are realization independent, so the shared discrete DOB must match scipy's map of
    each SISO closed-form filter (order 2)."""
    dob = discretize_dob(design_q(2, 15.0), dt_s=T, method=method)
    w = np.array([1.0, 10.0, 100.0, 1000.0, 3000.0])
    z = np.exp(1j * w * T)
    for (nd, dd), name in zip(order2_filters_discrete(15.0, scipy_method), ("Qs2_over_1mQ", "Q_over_1mQ")):
        ref = np.polyval(nd, z) / np.polyval(dd, z)
        # Polynomial evaluation near z = 1 at T = 1 ms loses ~4 digits: 1e-9 relative.
        np.testing.assert_allclose(dob.filter_lti(name).freqresp(w), ref, rtol=1e-9)
    assert np.array_equal(dob.a[-1], np.eye(dob.a.shape[0])[-1])   # integrator exactly at z = 1


# ------------------------------------------------------- continuous internal stability
@pytest.mark.parametrize("joint", range(6))
def test_continuous_modes_of_the_paper_loops(joint: int) -> None:
    """As realized by (5): modes = poles of Q and the double PD pole -sqrt(kp), plus the root -sqrt(2) wc
    of E cancelled; the shared realization has no cancelled mode."""
    g, q = paper_gains()[joint], paper_q_filters()[joint]
    wc = q.cutoff_rad_s
    _, p, _ = sig.butter(2, wc, analog=True, output="zpk")
    sep = continuous_loop_modes(g, q, realization="separate")
    assert sep.internally_stable
    stable = np.sort_complex([m.value for m in sep.modes if m.kind == "stable"])
    ref = np.sort_complex(np.concatenate([p, [-np.sqrt(g.kp)] * 2]))
    # The PD pole is double (critical damping): the centroid is accurate to ~1e-12 relative.
    np.testing.assert_allclose(stable, ref, rtol=1e-9)
    cancelled = [m.value for m in sep.modes if m.kind == "cancelled"]
    assert len(cancelled) == 1 and abs(cancelled[0] + np.sqrt(2) * wc) < 1e-9 * wc
    shared = continuous_loop_modes(g, q, realization="shared")
    assert shared.internally_stable and all(m.kind == "stable" for m in shared.modes)


# ----------------------------------------------------------------- the sampled loop
def _closed_forms(kp: float, kd: float, cutoff_hz: float | None, z: np.ndarray, *, alpha: float = 1.0,
                  delay: int = 0) -> dict[str, np.ndarray]:
    """u_ilc, r, d -> q~ worked by hand: v = (1 + F2) PD (q~ - r) + F1 q~ - (1 + F2) u_ilc."""
    p = T ** 2 * (z + 1) / (2 * (z - 1) ** 2)                   # ZOH of 1/s^2
    pd = kp + kd * (1 - 1 / z) / T
    if cutoff_hz is None:
        f1 = f2 = np.zeros_like(z)
    else:
        (n1, d1), (n2, d2) = order2_filters_discrete(cutoff_hz)
        f1, f2 = np.polyval(n1, z) / np.polyval(d1, z), np.polyval(n2, z) / np.polyval(d2, z)
    loop = p * z ** (-delay) / alpha
    k = (1 + f2) * pd + f1
    den = 1 + loop * k
    return {"u_ilc": loop * (1 + f2) / den, "r": loop * (1 + f2) * pd / den, "d": p / den}


@pytest.mark.parametrize("cutoff_hz,alpha,delay", [(None, 1.0, 0), (15.0, 1.0, 0), (30.0, 0.5, 1), (8.0, 2.0, 2)])
def test_sampled_loop_equals_hand_closed_form(cutoff_hz: float | None, alpha: float, delay: int) -> None:
    """All three inputs of the interconnection against the loop algebra done by hand (signs of (4), (5))."""
    kp, kd = 3600.0, 120.0
    w = np.array([0.5, 5.0, 50.0, 500.0, 2500.0])
    ref = _closed_forms(kp, kd, cutoff_hz, np.exp(1j * w * T), alpha=alpha, delay=delay)
    dob = None if cutoff_hz is None else design_q(2, cutoff_hz)
    for inp in ("u_ilc", "r", "d"):
        got = sampled_loop(PdGains(kp, kd), dob, dt_s=T, alpha=alpha, delay_samples=delay, input=inp).freqresp(w)
        # The hand forms are polynomial ratios with a triple pole near z = 1: ~1e-10 relative at 0.5 rad/s.
        np.testing.assert_allclose(got, ref[inp], rtol=1e-7)


@pytest.mark.parametrize("joint", range(6))
def test_discrete_loop_stable_at_the_paper_gains(joint: int) -> None:
    """Paper's gains and cutoffs, T = 1 ms, no delay, alpha = 1: stable, the spectral radius agrees with
    python-control's poles of the loop closed from transfer functions, and a simulation decays."""
    g, fc = paper_gains()[joint], paper.DOB_CUTOFF_HZ[joint]
    loop = sampled_loop_ss(g, design_q(2, fc), dt_s=T)
    assert loop.stability().holds
    assert all(m.kind == "stable" for m in loop.modes())
    p = control.tf([T ** 2 / 2, T ** 2 / 2], [1, -2, 1], T)
    pd = control.tf([g.kp + g.kd / T, -g.kd / T], [1, 0], T)
    (n1, d1), (n2, d2) = order2_filters_discrete(fc)
    f1, f2 = control.tf(n1, d1, T), control.tf(n2, d2, T)
    cl = control.feedback(p, (1 + f2) * pd + f1)
    rho_ref = np.max(np.abs(cl.poles()))
    # python-control's poles come from polynomial roots: the triple cluster near z = 1 is resolved
    # to ~1e-5, far below the 0.02..0.08 distance of the outermost pole to the unit circle.
    assert abs(loop.spectral_radius() - rho_ref) < 1e-4
    assert growth(simulate_loop(g.kp, g.kd, fc, alpha=1.0, delay=0, n_steps=2000)) < 1e-3


def test_pd_only_loop_is_the_same_function_with_dob_none() -> None:
    """DOB disabled: only the plant, PD and delay states remain."""
    loop = sampled_loop_ss(PdGains(3600, 120), None, dt_s=T, delay_samples=1)
    assert loop.state_names == ("q_tilde", "q_tilde_dot", "pd_e_prev", "delay1")
    assert loop.stability().holds


def test_disturbance_ratio_follows_one_minus_q_at_low_frequency() -> None:
    """(6)-(7): with DOB the d -> q~ map is (1 - Q) times the PD-only one; the sampled loop agrees at
    frequencies far below the cutoff and the Nyquist frequency."""
    q = design_q(2, 15.0)
    w = 2 * np.pi * np.array([0.1, 0.5, 1.0])
    ratio = disturbance_ratio(PdGains(3600, 120), q, dt_s=T, w_rad_s=w)
    # Tustin/ZOH mismatch is O(w T) and O(wc T) ~ 0.1 relative on a quantity ~1e-3: 15 % tolerance.
    np.testing.assert_allclose(ratio, np.abs(q.sensitivity(w)), rtol=0.15)


# ------------------------------------------------------------------ robustness
@pytest.mark.parametrize("delay", [0, 1])
def test_alpha_interval_matches_python_control_gain_margins(delay: int) -> None:
    """The exact alpha interval (Kronecker eigenproblem) against python-control's gain margins of
    L = -H broken at the plant input (alpha_lo = 1/GM_up, alpha_hi = 1/GM_down)."""
    fac = loop_factor(PdGains(3600, 120), design_q(2, 15.0), dt_s=T, delay_samples=delay)
    lo, hi = alpha_stability_interval(fac)
    gms = control.stability_margins(control.ss(fac.a0, fac.b_plant, -fac.k_state, 0, T), returnall=True)[0]
    ref = np.sort(1.0 / np.asarray(gms))
    # python-control locates real-axis crossings by polynomial roots: ~1e-6 relative here.
    assert min(abs(lo / ref - 1)) < 1e-5 and min(abs(hi / ref - 1)) < 1e-5
    loop = control.ss(fac.a0, fac.b_plant, -fac.k_state, 0, T)
    pms = control.stability_margins(loop, returnall=True)[1]
    m = loop_margins(fac, alpha_min=1.0, alpha_max=1.0)
    pm_ref, cross_hz = _phase_margin_dense(fac.a0, fac.b_plant, -fac.k_state)
    # Independent reference: dense-grid crossover refined by Brent; both refine the same crossover of
    # a smooth |L|, to ~1e-10 rad/sample: 1e-6 deg and 1e-6 Hz cover it.
    assert m.phase_margin_deg == pytest.approx(pm_ref, abs=1e-6)
    assert m.crossover_hz == pytest.approx(cross_hz, abs=1e-6)
    if delay == 0:
        # python-control's crossover search (polynomial form, ill-conditioned at T = 1 ms) finds no
        # crossover of this loop, although |L| crosses 1 at 22.8 Hz: assert that known absence, so a
        # python-control that starts finding it makes this test say so.
        assert len(pms) == 0
    else:
        # Both refine the same crossover; 0.01 deg covers python-control's interpolation.
        assert len(pms) > 0 and min(abs(np.asarray(pms) - m.phase_margin_deg)) < 0.01


def _phase_margin_dense(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> tuple[float, float]:
    """Smallest phase margin (deg) of L = c (zI - a)^-1 b over its unity-gain crossovers, and where (Hz).

    L is evaluated by dense solves on 200001 frequencies, every sign change of |L| - 1 refined by
    scipy's Brent method; PM = 180 - |arg L| at each crossover (negative feedback 1 + L).
    """
    from scipy.optimize import brentq

    def lf(theta: np.ndarray) -> np.ndarray:
        z = np.exp(1j * np.atleast_1d(theta))
        x = np.linalg.solve(z[:, None, None] * np.eye(a.shape[0]) - a, np.broadcast_to(b, (z.size,) + b.shape))
        return (c @ x)[:, 0, 0]

    theta = np.geomspace(1e-6, np.pi * (1 - 1e-9), 200001)
    g = np.abs(lf(theta)) - 1.0
    crossings = [brentq(lambda t: abs(lf(t)[0]) - 1.0, theta[i], theta[i + 1], xtol=1e-14)
                 for i in np.flatnonzero(np.sign(g[:-1]) != np.sign(g[1:]))]
    assert crossings, "no unity-gain crossover on the grid"
    pms = [(180.0 - abs(np.degrees(np.angle(lf(t)[0]))), t / (2 * np.pi * T)) for t in crossings]
    return min(pms)


def test_delay_margin_drops_by_one_period_per_sample_of_delay() -> None:
    """A delay leaves |L| (hence the crossover) unchanged and removes exactly T from the delay margin."""
    g, q = PdGains(3600, 120), design_q(2, 15.0)
    m0, m1 = (loop_margins(loop_factor(g, q, dt_s=T, delay_samples=d), alpha_min=1, alpha_max=1) for d in (0, 1))
    assert abs(m0.crossover_hz - m1.crossover_hz) < 1e-9          # same crossover to Brent tolerance
    assert abs((m0.delay_margin_s - m1.delay_margin_s) - T) < 1e-9  # same crossover: exactly one period


def test_cutoff_too_high_for_the_delay_is_flagged_unstable() -> None:
    """Joint 6 of the paper at its own 30 Hz with 2 samples of delay and alpha down to 0.5: flagged
    unstable, and the simulation at alpha = 0.5 (largest loop gain 1/alpha) grows."""
    g = paper_gains()[5]
    fac = loop_factor(g, design_q(2, 30.0), dt_s=T, delay_samples=2)
    assert not robust_stability(fac, alpha_min=0.5, alpha_max=2.0).holds
    assert growth(simulate_loop(g.kp, g.kd, 30.0, alpha=0.5, delay=2, n_steps=3000)) > 1e2


@pytest.fixture(scope="module")
def bound_joint1_delay1():
    return max_stable_cutoff(paper_gains()[0], alpha_min=0.5, alpha_max=2.0, delay_samples=1, n_grid=24)


def test_max_cutoff_confirmed_by_simulation_below_and_above(bound_joint1_delay1) -> None:
    """Joint 1, one sample of delay, alpha in [0.5, 2]: the simulation decays at 0.97 f* for alpha in
    {0.5, 1, 2} and grows at 1.03 f* for alpha = 0.5 (the largest loop gain)."""
    b = bound_joint1_delay1
    f_star = b.max_stable_cutoff_hz
    assert f_star is not None and 20.0 < f_star < 200.0 and b.critical_alpha == 0.5
    g = paper_gains()[0]
    # 3 % either side moves the outermost pole by ~0.005 in |z|: over the ~2400 samples between the
    # two windows of growth() that is a factor e^(+-12); 1e-2 / 1e2 leave wide margins.
    for alpha in (0.5, 1.0, 2.0):
        assert growth(simulate_loop(g.kp, g.kd, 0.97 * f_star, alpha=alpha, delay=1, n_steps=4000)) < 1e-2
    assert growth(simulate_loop(g.kp, g.kd, 1.03 * f_star, alpha=0.5, delay=1, n_steps=4000)) > 1e2


def test_max_cutoff_orders_and_phase_margin_bound(bound_joint1_delay1) -> None:
    """The phase-margin bound lies below the stability bound, and the worst-case margin at the paper's
    15 Hz is >= 30 deg exactly when 15 Hz is below the phase-margin bound (the bound is consistent)."""
    b = bound_joint1_delay1
    assert b.max_pm_cutoff_hz is not None and b.max_pm_cutoff_hz < b.max_stable_cutoff_hz
    m = loop_margins(loop_factor(paper_gains()[0], design_q(2, 15.0), dt_s=T, delay_samples=1),
                     alpha_min=0.5, alpha_max=2.0)
    assert m.robust.holds
    assert (m.worst_phase_margin_deg >= 30.0) == (15.0 <= b.max_pm_cutoff_hz)


# ------------------------------------------------------------------ bad input
def test_bad_input_messages() -> None:
    with pytest.raises(InvalidParameter, match=r"order: expected an integer >= 1, got 0"):
        design_q(0, 15.0)
    with pytest.raises(InvalidType, match=r"cutoff_hz: expected a real number"):
        design_q(2, "fast")
    with pytest.raises(InvalidParameter, match=r"cutoff_hz: expected a value below the Nyquist frequency 500 Hz"):
        discretize_dob(design_q(2, 500.0), dt_s=T)
    with pytest.raises(InvalidParameter, match=r"filters: expected proper filters"):
        dob_state_space(dob_filters(design_q(1, 15.0)))
    with pytest.raises(InvalidParameter, match=r"input: expected one of"):
        sampled_loop(PdGains(3600, 120), None, dt_s=T, input="q")
    with pytest.raises(InvalidParameter, match=r"alpha: expected a finite number > 0"):
        sampled_loop(PdGains(3600, 120), None, dt_s=T, alpha=0.0)
    with pytest.raises(InvalidParameter, match=r"delay_samples: expected an integer >= 0, got -1"):
        sampled_loop(PdGains(3600, 120), None, dt_s=T, delay_samples=-1)
    with pytest.raises(InvalidParameter, match=r"dob: expected a DOB discretized at dt_s = 0.001"):
        sampled_loop(PdGains(3600, 120), discretize_dob(design_q(2, 15.0), dt_s=2e-3), dt_s=T)
    with pytest.raises(InvalidParameter, match=r"alpha_max: expected a value >= alpha_min"):
        robust_stability(loop_factor(PdGains(3600, 120), None, dt_s=T), alpha_min=2.0, alpha_max=1.0)


def test_singular_pencil_falls_back_and_reports_the_fixed_unit_mode() -> None:
    """A mode at z = 1 that no beta moves (a decoupled integrator appended to the loop) makes the
    Kronecker pencil singular; the fallback scan runs and the loop is reported not stable."""
    from dataclasses import replace

    fac = loop_factor(PdGains(3600, 120), design_q(2, 15.0), dt_s=T)
    n = fac.a0.shape[0]
    a0 = np.block([[fac.a0, np.zeros((n, 1))], [np.zeros((1, n)), np.ones((1, 1))]])
    pad = lambda m, rows: np.vstack([m, np.zeros((rows, m.shape[1]))])  # noqa: E731
    bad = replace(fac, a0=a0, b0=pad(fac.b0, 1), b_plant=pad(fac.b_plant, 1),
                  k_state=np.hstack([fac.k_state, [[0.0]]]), c=np.hstack([fac.c, [[0.0]]]),
                  state_names=fac.state_names + ("stray_integrator",))
    verdict = robust_stability(bad, alpha_min=0.5, alpha_max=2.0)
    assert not verdict.holds and "spectral radius" in verdict.reason
