"""Property-based verification over gains, filters and plant perturbations.

These tests use the verdict functions of :mod:`ilc_analysis.verdicts.operating_point`, the
same ones ``ctilc sweep`` maps (one implementation), and check them
against references computed here: the paper's closed forms, scipy's
impulse-invariant polynomials and analog Butterworth responses, and a
dense frequency evaluation through scipy.  Hypothesis runs with the
seeded ``ctilc`` profile of ``conftest.py``.

Hypothesis space (each test states its own sub-space):

* lemma: for all critically damped gains kd = 2 sqrt(kp), kp in
  [1e-2, 1e7] 1/s^2 and T in [1e-5, 1e-1] s (log-uniform), G_bar and
  Gr_bar are minimum phase with relative degrees 1 and 0, and Gr_bar's
  zero is (10); for any damping zeta in [0.05, 10] and wn T in [1e-3, 3]
  the verdicts agree with scipy's impulse-invariant polynomials;
* DOB: for all orders n in 1..4 and cutoffs in (0, Nyquist), the filters
  of (5) have relative degrees n - 2 and n (proper iff n >= 2), as the
  high-frequency slopes of scipy's analog Butterworth say;
* sampled stability: for wn T <= 0.02, cutoff T <= 0.005, zeta in
  [0.5, 2], n in 2..4, no mismatch and no delay, the sampled PD + DOB loop
  is stable with the spectral radius of its continuous limit;
* ILC: for critically damped gains with wn T in [1e-3, 0.3], any robust
  filter (order 1..4, causal or zero-phase, cutoff below Nyquist) and
  either ILC type, the derived law converges on the nominal plant
  (||E|| = 0 up to roundoff), and the certified sampled-plant norm is the
  peak of an independent dense evaluation.
"""

from __future__ import annotations

import math

from typing import Any

import control
import numpy as np
import pytest
import scipy.signal as sig
from hypothesis import event, example, given, settings
from hypothesis import strategies as st

from ilc_analysis.dob.observer import design_q
from ilc_analysis.systems.pd_loops import PdGains
from ilc_analysis.dob.sampled_loop import sampled_loop_ss
from ilc_analysis.config.sweep_spec import paper_defaults, resolve
from ilc_analysis.verdicts.operating_point import PointParams, dob_verdict, evaluate_point, ilc_verdicts, lemma_verdicts
from references import gr_zero_mpmath, unit_circle_crossing_wn_t
from strategies import log_uniform

#: zeta = 0.05: Gr_bar's zero reaches z = -1 at this wn T (mpmath, tests/references.py).
WN_T_ON_CIRCLE = unit_circle_crossing_wn_t(0.05)


def params(**kw: object) -> PointParams:
    base = dict(kp=3600.0, kd=120.0, dt_s=1e-3, dob_order=2, dob_cutoff_hz=15.0, robust_order=2,
                robust_cutoff_hz=20.0)
    base.update(kw)
    return PointParams(**base)  # type: ignore[arg-type]


# ------------------------------------------------------------------ lemma
@given(kp=log_uniform(1e-2, 1e7), dt_s=log_uniform(1e-5, 1e-1))
def test_lemma_holds_for_every_critically_damped_gain(kp: float, dt_s: float) -> None:
    v = lemma_verdicts(kp, 2.0 * math.sqrt(kp), dt_s)[0]
    assert v.holds and v.critically_damped
    assert (v.g_relative_degree, v.gr_relative_degree) == (1, 0)
    x = math.sqrt(kp) * dt_s
    z_paper = math.exp(-x) * (1.0 + x / 2.0)            # eq. (10)
    # No cancellation (c = e^{-x} sqrt(kp) (2 + x)), but the rounded kd^2 - 4 kp (|.| <= eps 4 kp)
    # splits the double pole by delta <= sqrt(eps) x in p T; z0 is symmetric in the two poles, so it
    # moves by O(delta^2) = O(eps x^2), and the rounded exponent adds O(eps x).  Observed: 3e-12 at
    # x = 316 (2e5 draws); the bound below is 30 times that.
    assert v.gr_zero == pytest.approx(z_paper, rel=1e-15 * (1.0 + x) ** 2 + 1e-14)
    assert 0.0 < v.gr_zero < 1.0


@given(zeta=log_uniform(0.05, 10.0), wn_t=log_uniform(1e-3, 3.0))
@example(zeta=0.05, wn_t=WN_T_ON_CIRCLE)                       # the zero on the unit circle
@example(zeta=0.05, wn_t=WN_T_ON_CIRCLE * (1 + 1e-8))          # just outside (|z0| - 1 ~ 2e-8)
@example(zeta=0.05, wn_t=WN_T_ON_CIRCLE * (1 - 1e-8))          # just inside: minimum phase
def test_lemma_verdicts_agree_with_scipy_impulse_polynomials(zeta: float, wn_t: float) -> None:
    # With T = 1 s the loops only depend on (zeta, wn T), and every coefficient is O(1):
    # the polynomial route of scipy is well conditioned here.
    kp, kd = wn_t ** 2, 2.0 * zeta * wn_t
    v = lemma_verdicts(kp, kd, 1.0)[0]
    for name, num_c, holds, rd in (("G", [1.0], v.g_minimum_phase, v.g_relative_degree),
                                   ("Gr", [kd, kp], v.gr_minimum_phase, v.gr_relative_degree)):
        num, den, _ = sig.cont2discrete((num_c, [1.0, kd, kp]), 1.0, method="impulse")
        num = np.trim_zeros(np.ravel(num), "f")
        zeros = np.roots(num)
        margin = float(np.max(np.abs(zeros))) - 1.0 if zeros.size else -1.0
        assert rd == len(den) - len(num)
        if abs(margin) > 1e-6:
            # Away from the unit circle by more than the polynomial roots' error (~1e-12 at these scales).
            event(f"{name}: scipy decides")
            assert holds == (margin < 0.0)
        else:
            # Near the circle scipy's roots cannot decide: the 50-digit zero does.  Minimum phase means
            # |z0| < 1 - tol (tol = 1e-10); within 1e-13 of that threshold the float gains cannot decide.
            event(f"{name}: mpmath decides (|z0| within 1e-6 of 1)")
            distance = float(abs(gr_zero_mpmath(kp, kd, 1.0))) - 1.0
            assert name == "Gr"                        # G_bar's only zero is z = 0
            if abs(distance + 1e-10) > 1e-13:
                assert holds == (distance < -1e-10)


# -------------------------------------------------------------------- DOB
@given(order=st.integers(1, 4), frac=st.floats(1e-3, 0.99), dt_s=log_uniform(1e-4, 1e-2))
def test_dob_filters_have_the_relative_degrees_of_their_slopes(order: int, frac: float, dt_s: float) -> None:
    cutoff_hz = frac * 0.5 / dt_s
    v = dob_verdict(params(dob_order=order, dob_cutoff_hz=cutoff_hz, dt_s=dt_s))
    assert (v.qs2_relative_degree, v.q1_relative_degree) == (order - 2, order)
    assert v.proper == (order >= 2)
    # Reference: |Q s^2/(1-Q)| from scipy's analog Butterworth decays as w^-(n-2) far above the cutoff.
    wc = 2.0 * np.pi * cutoff_hz
    b, a = sig.butter(order, wc, analog=True)
    w = np.array([1e3, 1e4]) * wc
    _, q = sig.freqs(b, a, w)
    f1 = q * (1j * w) ** 2 / (1.0 - q)
    slope = np.log10(abs(f1[1]) / abs(f1[0]))
    # The next term of the expansion is O(wc / w) = 1e-3 relative: the slope is exact to 0.01.
    assert slope == pytest.approx(-(order - 2), abs=1e-2)
    if not v.proper:
        assert not v.discrete_stable and "not built" in v.reason


@settings(max_examples=30)
@given(zeta=st.floats(0.5, 2.0), wn_t=log_uniform(1e-3, 0.02), fc_t=log_uniform(1e-4, 5e-3),
       order=st.integers(2, 4))
def test_fast_sampling_keeps_the_loop_stable(zeta: float, wn_t: float, fc_t: float, order: int) -> None:
    dt_s = 1e-3
    kp = (wn_t / dt_s) ** 2
    p = params(kp=kp, kd=2 * zeta * math.sqrt(kp), dob_order=order, dob_cutoff_hz=fc_t / dt_s)
    v = dob_verdict(p)
    assert v.proper and v.discrete_stable
    # Continuous limit (alpha = 1): the PD poles and the poles of Q (dob.continuous_loop_modes).
    pd = np.roots([1.0, p.kd, p.kp])
    q = design_q(order, p.dob_cutoff_hz).poles_rad_s
    rho_c = float(np.exp(max(np.max(pd.real), np.max(q.real)) * dt_s))
    # Sampling moves e^{lambda T} by O((|lambda| T)^2) <= 1e-3 here; observed at most 2e-4 over
    # 100 random draws of this space: 2e-3 absolute.
    assert v.spectral_radius == pytest.approx(rho_c, abs=2e-3)


# -------------------------------------------------------------------- ILC
@given(wn_t=log_uniform(1e-3, 0.3), order=st.integers(1, 4), frac=st.floats(0.01, 0.95),
       zero_phase=st.booleans(), kind=st.sampled_from(["control", "command"]))
def test_derived_law_converges_on_the_nominal_plant(wn_t: float, order: int, frac: float, zero_phase: bool,
                                                   kind: str) -> None:
    dt_s = 1e-3
    kp = (wn_t / dt_s) ** 2
    p = params(kp=kp, kd=2 * math.sqrt(kp), robust_order=order, robust_cutoff_hz=frac * 0.5 / dt_s,
               zero_phase=zero_phase, ilc_type=kind)
    nominal, _ = ilc_verdicts(p)
    # E = Q (1 - P^-1 P) is zero; what is left is the roundoff of a non-minimal realization of
    # 1 - K P whose poles sit wn T from z = 1.  Observed: 3e-13 at wn T = 0.3, 1.5e-7 at
    # wn T = 1e-3, below eps / (wn T)^3 there; the bound allows a factor 1e3 on that, plus 1e-9.
    assert nominal.holds and nominal.hinf < 1e-9 + 1e3 * np.finfo(float).eps / wn_t ** 3


@settings(max_examples=12)
@given(zeta=st.floats(0.7, 1.5), wn_t=log_uniform(0.02, 0.2), alpha=st.floats(0.8, 1.25),
       delay=st.integers(0, 2), frac=st.floats(0.01, 0.2), zero_phase=st.booleans())
@example(zeta=1.5, wn_t=0.2, alpha=0.8, delay=2, frac=0.1, zero_phase=False)   # unstable: |mode| = 1.12
def test_certified_sampled_norm_is_the_peak_of_an_independent_evaluation(
        zeta: float, wn_t: float, alpha: float, delay: int, frac: float, zero_phase: bool) -> None:
    dt_s = 1e-3
    kp = (wn_t / dt_s) ** 2
    p = params(kp=kp, kd=2 * zeta * math.sqrt(kp), inertia_ratio=alpha, delay_samples=delay,
               robust_cutoff_hz=frac * 0.5 / dt_s, zero_phase=zero_phase)
    _, smp = ilc_verdicts(p)
    if math.isnan(smp.hinf):
        # The sampled loop is unstable: no norm, and the verdict must fail for that reason.  Reference:
        # numpy's eigenvalues of the loop's realization, independent of the verdict's root handling.
        event("sampled loop unstable")
        loop = sampled_loop_ss(PdGains(p.kp, p.kd), design_q(2, 15.0), dt_s=dt_s, alpha=alpha, delay_samples=delay)
        assert float(np.max(np.abs(np.linalg.eigvals(loop.lti("u_ilc").a)))) > 1.0
        assert not smp.holds and "unstable" in smp.reason
        return
    event("sampled loop stable")
    # Independent evaluation of |Q| |1 - P_s / P_nom| on a dense grid, through scipy only.
    w = np.concatenate([np.linspace(0.0, np.pi, 20001), [2 * np.pi * smp.peak_hz * dt_s]])   # rad/sample
    _, q = sig.sosfreqz(sig.butter(2, p.robust_cutoff_hz, output="sos", fs=1 / dt_s), worN=w)
    q_mag = np.abs(q) ** 2 if zero_phase else np.abs(q)
    loop = sampled_loop_ss(PdGains(p.kp, p.kd), design_q(2, 15.0), dt_s=dt_s, alpha=alpha, delay_samples=delay)
    ps = loop.lti("u_ilc")
    z = np.exp(1j * w)
    # C (zI - A)^-1 B by dense solves (scipy's dfreqresp goes through polynomials, ill-conditioned here).
    h_s = np.linalg.solve(z[:, None, None] * np.eye(ps.order) - ps.a, np.broadcast_to(ps.b, (z.size,) + ps.b.shape))
    h_s = (ps.c @ h_s)[:, 0, 0]
    # P_nom = T phi z / ((z - a1)(z - a2)), a_i = e^{p_i T}, phi = (a1 - a2)/(p1 - p2) (partial fractions).
    p1, p2 = np.roots([1.0, p.kd, p.kp]).astype(complex)
    a1, a2 = np.exp(p1 * dt_s), np.exp(p2 * dt_s)
    phi = (a1 - a2) / (p1 - p2) if abs(p1 - p2) * dt_s > 1e-6 else dt_s * a1
    e_mag = q_mag * np.abs(1.0 - h_s * (z - a1) * (z - a2) / (dt_s * phi * z))
    # The grid can only miss a peak: never above the certified value (AB13DD tol 1e-10, plus
    # 1e-8 relative for the roots of a near-double pole from np.roots, error ~ sqrt(eps) T |p| ~ 1e-9);
    # at the certified peak frequency the independent value matches to 1e-6.
    assert float(np.max(e_mag)) <= smp.hinf * (1 + 1e-8) + 1e-12
    assert float(e_mag[-1]) == pytest.approx(smp.hinf, rel=1e-6)


def _zpk_ss(zeros: list[complex], poles: list[complex], gain: float, dt_s: float) -> control.StateSpace:
    """A real discrete state space from zpk through scipy (degree <= 2 here: well conditioned)."""
    a, b, c, d = sig.zpk2ss(np.asarray(zeros), np.asarray(poles), gain)
    return control.ss(np.real(a), np.real(b), np.real(c), np.real(d), dt_s)


def _independent_error_system(p: PointParams, plant: Any, kind: str) -> control.StateSpace:
    """E = Q (1 - P_s / P_nom) built here from scipy's Butterworth, the partial-fraction P_nom and P_s.

    P_nom = T phi z / ((z - a1)(z - a2)) (control) or T kd z (z - z0) / ((z - a1)(z - a2)) (command),
    a_i = e^{p_i T}, phi = (a1 - a2)/(p1 - p2), z0 at 50 digits (tests/references.py).  For the
    control plant P_s / P_nom = (z P_s) (z - a1)(z - a2) / (T phi z^2), with z P_s = (A, B, CA, CB)
    proper because P_s is strictly proper (D = 0); for the command plant the factor is biproper.
    """
    dt_s = p.dt_s
    p1, p2 = np.roots([1.0, p.kd, p.kp]).astype(complex)
    a1, a2 = np.exp(p1 * dt_s), np.exp(p2 * dt_s)
    ps = control.ss(plant.a, plant.b, plant.c, plant.d, dt_s)
    assert np.allclose(plant.d, 0.0)
    if kind == "control":
        phi = (a1 - a2) / (p1 - p2) if abs(p1 - p2) * dt_s > 1e-6 else dt_s * a1
        ratio = _zpk_ss([a1, a2], [0.0, 0.0], float(np.real(1.0 / (dt_s * phi))), dt_s) * control.ss(
            plant.a, plant.b, plant.c @ plant.a, plant.c @ plant.b, dt_s)
    else:
        z0 = float(gr_zero_mpmath(p.kp, p.kd, dt_s))
        ratio = _zpk_ss([a1, a2], [0.0, z0], 1.0 / (dt_s * p.kd), dt_s) * ps
    zq, pq, kq = sig.butter(p.robust_order, p.robust_cutoff_hz, output="zpk", fs=1.0 / dt_s)
    a, b, c, d = sig.zpk2ss(zq, pq, kq)
    q = control.ss(a, b, c, d, dt_s)
    return q * (1 - ratio)


@settings(max_examples=10)
@given(zeta=st.floats(0.7, 1.5), alpha=st.floats(0.6, 2.0), kind=st.sampled_from(["control", "command"]))
@example(zeta=1.0, alpha=1.0, kind="command")                 # critical damping: the double-pole limit
def test_sweep_certified_convergence_against_an_independently_built_error_system(
        zeta: float, alpha: float, kind: str) -> None:
    """The sweep's certified ||Q (1 - zLP)||_inf on the sampled plant equals the norm of E built here.

    Reference: E from scipy's Butterworth, the partial-fraction nominal plant and the sampled plant
    (:func:`_independent_error_system`), its norm by python-control's ``linfnorm`` and its peak on a
    dense grid of 20001 frequencies by dense solves.  Mutation this kills (the test it replaces
    compared the sweep's convergence with ``ilc.convergence``, which it calls): ``ilc_analysis/ilc/convergence.py``
    ``Convergence(n.value, bool(n.value < 1.0), ...)`` -> ``Convergence(n.grid_value, ...)`` (the
    uncertified grid value reported as certified).
    """
    p = resolve({"zeta": zeta, "inertia_ratio": alpha, "ilc_type": kind}, paper_defaults(1))
    loop = sampled_loop_ss(PdGains(p.kp, p.kd), design_q(p.dob_order, p.dob_cutoff_hz), dt_s=p.dt_s,
                           alpha=alpha, delay_samples=p.delay_samples)
    plant = loop.lti("u_ilc" if kind == "control" else "r")
    # No delay, alpha in [0.6, 2]: the loop is stable here (numpy eigenvalues, not the verdict code).
    assert float(np.max(np.abs(np.linalg.eigvals(plant.a)))) < 1.0
    _, smp = ilc_verdicts(p)
    e_sys = _independent_error_system(p, plant, kind)
    ref, _ = control.linfnorm(e_sys, tol=1e-12)
    w = np.linspace(0.0, np.pi, 20001)                        # rad/sample
    z = np.exp(1j * w)
    a, b, c, d = (np.asarray(m) for m in (e_sys.A, e_sys.B, e_sys.C, e_sys.D))
    h = np.linalg.solve(z[:, None, None] * np.eye(a.shape[0]) - a, np.broadcast_to(b, (z.size,) + b.shape))
    dense = float(np.max(np.abs((c @ h)[:, 0, 0] + d[0, 0])))
    # Both AB13DD values are certified to 1e-10 relative; the independent realization of the
    # inverted nominal plant (zeros at a_i ~ 1 - wn T) adds roundoff ~1e-9: 1e-7 relative.
    assert smp.hinf == pytest.approx(float(ref), rel=1e-7)
    # A grid can only miss the peak; 20001 points on a peak of width ~ the 20 Hz cutoff miss < 1e-4.
    assert dense <= smp.hinf * (1 + 1e-7) + 1e-12
    assert dense == pytest.approx(smp.hinf, rel=1e-4)
    assert smp.holds == (float(ref) < 1.0) and smp.grid_consistent


# ------------------------------------------------ frozen sweep failures
def test_frozen_counterexamples_of_the_paper_sweep() -> None:
    """Shrunk by ``ctilc sweep --spec examples/sweep_paper.toml`` (joint 1 defaults), frozen as literals."""
    d = paper_defaults(1)
    base = evaluate_point(resolve({}, d))
    assert base.holds and base.ilc_sampled.hinf == pytest.approx(0.0747227, rel=1e-5)
    mismatch = evaluate_point(resolve({"zeta": 0.8, "inertia_ratio": 2.0}, d))
    assert mismatch.failed == ("ilc.sampled",)
    assert mismatch.ilc_sampled.hinf == pytest.approx(1.0333867, rel=1e-6)
    fast = evaluate_point(resolve({"wn_T": 1.0}, d))
    assert fast.failed == ("dob.discrete_stable", "ilc.sampled") and fast.lemma.holds
    assert fast.dob.spectral_radius > 1.0
