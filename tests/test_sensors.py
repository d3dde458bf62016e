"""Encoder quantization, velocity differencing and the delay line.

References: the facts file's resolution column, closed forms of the
backward difference and of a first-order filter's step response, and the
definition y[k] = x[k - d].
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ctilc_runtime.sim.sensors import DelayLine, VelocityEstimator, encoder_resolution_rad, quantize
from ilc_analysis.exceptions import InvalidParameter, InvalidType
from ilc_analysis.paper import GEAR_RATIOS, GEAR_RATIOS_VENDOR

RES = encoder_resolution_rad(GEAR_RATIOS)


def test_encoder_resolution_matches_facts_table():
    # ra605_facts.md, 3 significant digits: rel 5e-3 covers the rounding.
    facts = [5.99e-7, 4.79e-7, 5.99e-7, 4.44e-7, 5.99e-7, 9.59e-7]   # J4 listed for N = 108
    np.testing.assert_allclose(encoder_resolution_rad(GEAR_RATIOS_VENDOR), facts, rtol=5e-3)
    np.testing.assert_allclose(RES, 2 * np.pi / (131072 * np.asarray(GEAR_RATIOS)), rtol=1e-15)
    assert encoder_resolution_rad([1.0], bits=1)[0] == pytest.approx(np.pi, rel=1e-15)


@settings(max_examples=200, derandomize=True, deadline=None, database=None)
@given(st.lists(st.floats(-2 * math.pi, 2 * math.pi), min_size=6, max_size=6))
def test_quantization_error_is_at_most_half_a_count(q):
    q = np.array(q)
    out = quantize(q, RES)
    # Half a count plus float rounding of q/res (|q/res| < 2.7e7, eps ~ 2e-16).
    assert np.all(np.abs(out - q) <= RES * (0.5 + 1e-8))
    counts = out / RES
    np.testing.assert_allclose(counts, np.rint(counts), rtol=0, atol=1e-6)  # on the count grid


def test_quantize_in_place_and_idempotent():
    rng = np.random.default_rng(0)
    q = rng.uniform(-3, 3, size=(50, 6))
    out = np.empty_like(q)
    result = quantize(q, RES, out=out)
    assert result is out
    np.testing.assert_array_equal(quantize(out, RES), out)  # already on the grid
    q_copy = q.copy()
    assert quantize(q_copy, RES, out=q_copy) is q_copy  # out may alias the input
    np.testing.assert_array_equal(q_copy, out)


def test_quantize_known_values():
    res = np.array([0.5])
    np.testing.assert_array_equal(quantize(np.array([0.74]), res), [0.5])
    np.testing.assert_array_equal(quantize(np.array([0.76]), res), [1.0])
    np.testing.assert_array_equal(quantize(np.array([-0.26]), res), [-0.5])


def test_backward_difference_of_a_ramp_is_exact():
    dt, v = 1e-3, np.array([0.5, -1.0, 2.0])
    est = VelocityEstimator(3, dt)
    est.reset(np.zeros(3))
    out = np.empty(3)
    for k in range(1, 20):
        assert est.update(k * dt * v, out=out) is out
        np.testing.assert_allclose(out, v, rtol=1e-9)  # (k - (k-1)) dt v / dt, float rounding


def test_backward_difference_of_a_sine_matches_closed_form():
    dt, w = 1e-3, 2 * np.pi * 3.0
    t = np.arange(200) * dt
    q = np.sin(w * t)
    est = VelocityEstimator(1, dt)
    est.reset(q[:1])
    got = np.array([est.update(q[k:k + 1])[0] for k in range(1, 200)])
    # (sin(w t) - sin(w (t - dt))) / dt = 2 cos(w (t - dt/2)) sin(w dt/2) / dt
    expected = 2 * np.cos(w * (t[1:] - dt / 2)) * np.sin(w * dt / 2) / dt
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-10)  # eps * |q| / dt ~ 2e-13


def test_first_reading_after_reset_gives_zero_velocity():
    est = VelocityEstimator(2, 1e-3, cutoff_hz=50.0)
    est.reset(np.array([1.0, -2.0]))
    np.testing.assert_array_equal(est.update(np.array([1.0, -2.0])), [0.0, 0.0])


def test_low_pass_step_response_matches_closed_form():
    dt, fc = 1e-3, 20.0
    est = VelocityEstimator(1, dt, cutoff_hz=fc)
    a = math.exp(-2 * math.pi * fc * dt)
    assert est.pole == pytest.approx(a, rel=1e-15)
    est.reset(np.zeros(1))
    # Position ramp of slope 1 -> raw velocity is a unit step from k = 1.
    got = np.array([est.update(np.array([k * dt]))[0] for k in range(1, 300)])
    expected = 1.0 - a ** np.arange(1, 300)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9)  # raw difference rounding ~1e-13
    assert got[-1] == pytest.approx(1.0, abs=1e-9)  # unit DC gain


@pytest.mark.parametrize("delay", [0, 1, 3, 7])
def test_delay_line_delays_by_d_samples(delay):
    rng = np.random.default_rng(delay)
    x = rng.normal(size=(40, 4))
    line = DelayLine(4, delay, initial=np.full(4, -9.0))
    out = np.empty(4)
    ys = []
    for k in range(40):
        assert line.push(x[k], out=out) is out
        ys.append(out.copy())
    ys = np.array(ys)
    np.testing.assert_array_equal(ys[delay:], x[:40 - delay])
    np.testing.assert_array_equal(ys[:delay], -9.0)


def test_delay_line_reset_and_errors():
    line = DelayLine(2, 2)
    line.push(np.array([1.0, 2.0]))
    line.reset()
    np.testing.assert_array_equal(line.push(np.array([3.0, 4.0])), [0.0, 0.0])
    with pytest.raises(InvalidParameter, match="^delay_samples: expected an integer >= 0"):
        DelayLine(2, -1)
    with pytest.raises(InvalidType, match="^delay_samples: expected an integer"):
        DelayLine(2, 1.5)
    with pytest.raises(InvalidParameter, match=r"^initial: expected shape \(2,\)"):
        DelayLine(2, 1, initial=np.zeros(3))
    with pytest.raises(InvalidParameter, match="^dt_s: expected a finite number > 0"):
        VelocityEstimator(2, 0.0)
    with pytest.raises(InvalidParameter, match="^gear_ratios: expected values > 0"):
        encoder_resolution_rad([80.0, 0.0])
