"""Certified L-infinity norms against closed forms, dense grids and a direct slycot call."""

import control
import numpy as np
import pytest
import slycot
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize_scalar

from ilc_analysis.norms.certified import linf_norm
from ilc_analysis.systems.operators import Advanced, delay
from ilc_analysis.systems.lti import as_lti, from_zpk


def _refined_peak(sys, dt):
    """Independent estimate: dense grid, then bounded scalar refinement around the best point."""
    w = np.linspace(0.0, np.pi / dt, 20001)
    mag = np.abs(sys(np.exp(1j * w * dt)))
    i = int(np.argmax(mag))
    lo, hi = w[max(i - 1, 0)], w[min(i + 1, w.size - 1)]
    res = minimize_scalar(lambda x: -abs(sys(np.exp(1j * x * dt))), bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-12})
    return max(mag[i], -res.fun)


@pytest.mark.parametrize("a,b", [(0.9, 0.3), (-0.7, 2.0), (0.999, 1e-3)])
def test_first_order_closed_form(a, b):
    """H = b/(z - a): peak |b|/(1 - |a|) at w = 0 (a > 0) or Nyquist (a < 0)."""
    dt = 1e-3
    res = linf_norm(from_zpk([], [a], b, dt_s=dt))
    assert res.value == pytest.approx(abs(b) / (1 - abs(a)), rel=1e-9)
    expect_hz = 0.0 if a > 0 else 0.5 / dt
    assert res.peak_hz == pytest.approx(expect_hz, abs=1e-6 * 0.5 / dt)


def test_random_stable_systems_against_grid_and_direct_slycot():
    rng = np.random.default_rng(7)
    for trial in range(12):
        n = int(rng.integers(2, 7))
        # Random stable discrete system: poles inside radius 0.98 (seeded).
        poles = []
        while len(poles) < n:
            r, th = rng.uniform(0.2, 0.98), rng.uniform(0, np.pi)
            poles += [r * np.exp(1j * th), r * np.exp(-1j * th)] if len(poles) + 2 <= n and th > 0.05 else [r]
        zeros = rng.uniform(-1.5, 1.5, size=int(rng.integers(0, n)))
        sys = from_zpk(zeros, poles, float(rng.uniform(0.1, 2.0)), dt_s=0.01)
        res = linf_norm(sys)
        ref_tf = sys.to_control_ss()
        grid_peak = _refined_peak(ref_tf, 0.01)
        # The grid + bounded refinement can only under-estimate; 1e-7 relative
        # covers the refinement tolerance.
        assert grid_peak <= res.value * (1 + 1e-9) + 1e-12
        assert res.value == pytest.approx(grid_peak, rel=1e-7)
        a, b, c, d = (np.asarray(m) for m in (ref_tf.A, ref_tf.B, ref_tf.C, ref_tf.D))
        direct = slycot.ab13dd("D", "I", "N", "D", a.shape[0], 1, 1, a, np.eye(a.shape[0]), b, c, d, 1e-12)[0]
        assert res.value == pytest.approx(direct, rel=1e-8)
        assert res.grid_consistent


def test_advance_does_not_change_the_norm():
    sys = from_zpk([0.5], [0.9, 0.2], 1.0, dt_s=1e-3)
    assert linf_norm(Advanced(sys, 3)).value == pytest.approx(linf_norm(sys).value, rel=1e-12)


def test_continuous_system_norm():
    """Second-order resonance: peak 1/(2 zeta sqrt(1 - zeta^2)) for zeta < 1/sqrt(2)."""
    zeta, wn = 0.1, 10.0
    sys = as_lti(control.tf([wn ** 2], [1, 2 * zeta * wn, wn ** 2]))
    res = linf_norm(sys)
    assert res.value == pytest.approx(1 / (2 * zeta * np.sqrt(1 - zeta ** 2)), rel=1e-8)
    assert res.peak_rad_s == pytest.approx(wn * np.sqrt(1 - 2 * zeta ** 2), rel=1e-5)


def test_delay_is_all_pass():
    """|z^-4| = 1: the evaluated lower bound is 1 to roundoff, the verified upper bound just above it
    (``value`` is the upper bound of a verified interval of relative width <= 1e-6)."""
    res = linf_norm(delay(4, 1e-3))
    assert res.lower == pytest.approx(1.0, rel=1e-12)
    assert 1.0 <= res.upper <= 1.0 + 1e-6 and res.value == res.upper


def test_hessenberg_grid_route_matches_mpmath_on_random_stable_systems():
    """The grid's evaluator (Hessenberg form + elimination with adjacent-row pivoting, frequencies
    vectorised) against 30-digit mpmath on random stable systems of orders 1-12 (pivoting happens:
    random Hessenberg entries).  Tolerance 1e-10 relative: float64 evaluation of these well-scaled
    systems is accurate to ~1e-13; mpmath is exact to 30 digits."""
    import mpmath as mp

    from ilc_analysis.norms.certified import hessenberg_freqresp
    from ilc_analysis.systems.lti import Lti

    rng = np.random.default_rng(17)
    mp.mp.dps = 30
    for n in (1, 2, 3, 5, 8, 12):
        a = rng.standard_normal((n, n))
        a *= 0.95 / np.max(np.abs(np.linalg.eigvals(a)))
        b, c = rng.standard_normal((n, 1)), rng.standard_normal((1, n))
        sys = Lti(a, b, c, [[0.25]], 1e-3)
        w = np.array([0.0, 3.0, 300.0, 1500.0, np.pi / 1e-3])
        got = hessenberg_freqresp(sys, w)
        am, bm, cm = mp.matrix(a.tolist()), mp.matrix(b.tolist()), mp.matrix(c.tolist())
        for wk, g in zip(w, got):
            z = mp.exp(1j * mp.mpf(float(wk)) * mp.mpf(1e-3))
            ref = complex((cm * mp.inverse(z * mp.eye(n) - am) * bm)[0, 0] + mp.mpf(0.25))
            assert abs(g - ref) <= 1e-10 * max(abs(ref), 1e-3), (n, wk, g, ref)


@given(n=st.integers(1, 7), m=st.integers(1, 3), p=st.integers(1, 3), radius=st.floats(0.1, 0.99),
       seed=st.integers(0, 2**31 - 1))
@settings(max_examples=25)
def test_schur_evaluator_matches_mpmath_within_its_roundoff_bound(n, m, p, radius, seed):
    """For all random stable (A, B, C, D) in the strategy space (order 1-7, 1-3 inputs and outputs,
    spectral radius 0.1-0.99): the certificate's sigma_max evaluator (complex Schur form; one LAPACK
    trtrs per frequency for <= 8 frequencies, a vectorised back substitution for more) agrees with
    30-digit mpmath to within its own roundoff bound (plus 1e-13 relative for the final sqrt/eigvalsh),
    and its two paths agree with each other."""
    import mpmath as mp

    from ilc_analysis.norms.certified import _Sigma

    rng = np.random.default_rng(seed)
    a = rng.standard_normal((n, n))
    a *= radius / np.max(np.abs(np.linalg.eigvals(a)))
    b, c, d = rng.standard_normal((n, m)), rng.standard_normal((p, n)), rng.standard_normal((p, m))
    dt = 1e-3
    sig = _Sigma(a, b, c, d, dt)
    w = np.linspace(0.0, np.pi / dt, 12)
    batched = sig(w)
    single = np.array([sig(x)[0] for x in w])
    assert np.allclose(batched, single, rtol=1e-12, atol=0.0)
    bound = sig.roundoff(w)
    mp.mp.dps = 30
    am, bm, cm, dm = (mp.matrix(x.tolist()) for x in (a, b, c, d))
    for wk, got in zip(w[::3], batched[::3]):
        z = mp.exp(1j * mp.mpf(float(wk)) * mp.mpf(dt))
        h = cm * mp.inverse(z * mp.eye(n) - am) * bm + dm
        ref = float(max(mp.svd_c(h, compute_uv=False)))
        assert abs(got - ref) <= bound + 1e-13 * ref, (got, ref, bound)
