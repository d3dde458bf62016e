"""Discretization: the impulse-invariance identity and cross-checks with scipy and python-control."""

import control
import numpy as np
import pytest
import scipy.signal as sig
from hypothesis import given

from ilc_analysis.systems.discretize import discretize, impulse_invariant, tustin, zoh
from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.systems.pd_loops import loop_G, loop_Gr
from strategies import log_uniform

# Hypothesis space: kp in [1e-2, 1e7], T in [1e-5, 1e-1], damping zeta in [0.1, 5], each
# log-uniform (tests/strategies.py); kd = 2 zeta sqrt(kp).
kps = log_uniform(1e-2, 1e7)
dts = log_uniform(1e-5, 1e-1)
zetas = log_uniform(0.1, 5.0)


@given(kp=kps, dt=dts, zeta=zetas)
def test_impulse_invariance_identity_h_k_equals_T_g_kT(kp, dt, zeta):
    """h[k] = T g(kT), k = 0..N, against scipy's continuous impulse response."""
    kd = 2.0 * zeta * np.sqrt(kp)
    for loop in (loop_G(kp=kp, kd=kd), loop_Gr(kp=kp, kd=kd)):
        disc = impulse_invariant(loop, dt)
        n = 40
        t = dt * np.arange(n)
        _, g = sig.impulse(loop.to_scipy(), T=t)
        u = np.zeros(n)
        u[0] = 1.0
        _, h, _ = sig.dlsim(disc.to_scipy(), u, t=t)
        scale = np.max(np.abs(g)) + 1e-300
        # Tolerance: both routes use expm; relative 1e-9 of the peak covers
        # scipy.signal.impulse's own eigen-decomposition error at kp = 1e7.
        np.testing.assert_allclose(np.ravel(h), dt * g, atol=1e-9 * dt * scale, rtol=1e-7)


@given(kp=kps, dt=dts)
def test_impulse_matches_scipy_cont2discrete_and_control_sample_system(kp, dt):
    kd = 2.0 * np.sqrt(kp)
    loop = loop_Gr(kp=kp, kd=kd)
    ours = impulse_invariant(loop, dt)
    a, b, c, d, _ = sig.cont2discrete((loop.a, loop.b, loop.c, loop.d), dt, method="impulse")
    ref = control.ss(a, b, c, d, dt)
    w = np.array([0.1, 0.4, 0.9]) * np.pi / dt
    # Same realization up to a similarity: compare responses, relative 1e-9.
    np.testing.assert_allclose(ours.freqresp(w), ref(np.exp(1j * w * dt)), rtol=1e-9)
    sampled = control.sample_system(loop.to_control_ss(), dt, method="impulse")
    np.testing.assert_allclose(ours.freqresp(w), sampled(np.exp(1j * w * dt)), rtol=1e-9)


@pytest.mark.parametrize("method,scipy_method", [("zoh", "zoh"), ("tustin", "bilinear")])
def test_zoh_and_tustin_match_python_control(method, scipy_method):
    loop = loop_G(kp=3600.0, kd=120.0)
    dt = 1e-3
    ours = discretize(loop, dt, method=method)
    ref = control.sample_system(loop.to_control_ss(), dt, method=scipy_method)
    w = np.array([1.0, 100.0, 1000.0])
    np.testing.assert_allclose(ours.freqresp(w), ref(np.exp(1j * w * dt)), rtol=1e-10)
    assert ours.method == method and ours.dt_s == dt


def test_zoh_step_invariance():
    """ZOH: the discrete step response equals the continuous one at the samples."""
    loop = loop_Gr(kp=1600.0, kd=80.0)
    dt = 1e-3
    t = dt * np.arange(200)
    _, y = sig.step(loop.to_scipy(), T=t)
    _, yd, _ = sig.dlsim(zoh(loop, dt).to_scipy(), np.ones(200), t=t)
    # 1e-10: both are exact at the samples; scipy.signal.step integrates by expm.
    np.testing.assert_allclose(np.ravel(yd), y, atol=1e-10)


def test_tustin_frequency_warping_closed_form():
    """Tustin: H(e^{jwT}) = G(j (2/T) tan(wT/2)), worked in the test."""
    loop = loop_G(kp=2500.0, kd=100.0)
    dt = 1e-3
    w = np.array([10.0, 300.0, 2000.0])
    wa = 2.0 / dt * np.tan(w * dt / 2.0)
    ref = 1.0 / ((1j * wa) ** 2 + 100.0 * 1j * wa + 2500.0)
    np.testing.assert_allclose(tustin(loop, dt).freqresp(w), ref, rtol=1e-10)


def test_errors():
    with pytest.raises(InvalidParameter, match="strictly proper"):
        impulse_invariant(control.ss(-1.0, 1.0, 1.0, 1.0), 1e-3)
    with pytest.raises(InvalidParameter, match="dt_s: expected a finite number > 0"):
        impulse_invariant(loop_G(kp=1.0, kd=2.0), 0.0)
    with pytest.raises(InvalidParameter, match="continuous-time"):
        zoh(impulse_invariant(loop_G(kp=1.0, kd=2.0), 0.1), 0.1)
    with pytest.raises(InvalidParameter, match="method: expected one of"):
        discretize(loop_G(kp=1.0, kd=2.0), 0.1, method="foh2")
