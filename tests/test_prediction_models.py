"""The ``lti_friction`` model and the choice of the default model.

References: the coupled loop of ilc_analysis.ilc.coupled (damping 0 must give it exactly), scipy's
ZOH discretization of the damped double integrator, and closed-form reversal counts.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal as sig

from ctilc_runtime import load_runtime_config, run_settings
from ctilc_runtime.experiment.run_predictions import DEFAULT_ORDER, default_model, prediction_models
from ilc_analysis.ilc.coupled import coupled_plant
from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.prediction.friction import _zoh_damped, coulomb_equivalent_damping, damped_coupled_plant
from ilc_analysis.dob.sampled_loop import loop_factor


@pytest.fixture(scope="module")
def factors():
    s = run_settings(load_runtime_config(None, []))
    c = s.controller
    return s, [loop_factor(g, d, dt_s=c.dt_s, delay_samples=c.delay_samples) for g, d in zip(c.gains, c.dob)]


@pytest.mark.parametrize("inp", ["u_ilc", "r"])
def test_zero_damping_is_the_coupled_loop(factors, inp):
    _, facs = factors
    w = np.eye(6) + 0.1 * np.random.default_rng(0).standard_normal((6, 6))
    ref = coupled_plant(facs, w, input=inp)
    got = damped_coupled_plant(facs, w, np.zeros((6, 6)), input=inp)
    for x, y in zip(got, ref):
        # expm of the nilpotent double integrator vs the closed-form ZOH: roundoff only
        assert np.allclose(x, y, rtol=0, atol=1e-12)


def test_damped_zoh_matches_scipy():
    d = np.array([[5.0, 1.0], [0.5, 2.0]])
    phi, gamma = _zoh_damped(d, 1e-3)
    a = np.block([[np.zeros((2, 2)), np.eye(2)], [np.zeros((2, 2)), -d]])
    b = np.vstack([np.zeros((2, 2)), -np.eye(2)])
    ad, bd, *_ = sig.cont2discrete((a, b, np.eye(4), np.zeros((4, 2))), 1e-3, method="zoh")
    assert np.allclose(phi, ad, rtol=0, atol=1e-14) and np.allclose(gamma, bd, rtol=0, atol=1e-14)


def test_coulomb_equivalent_counts_interior_reversals_only():
    t = np.arange(4001) * 1e-3
    qd = np.column_stack([np.sin(2 * np.pi * t), np.full_like(t, 0.3), np.sin(np.pi * t) ** 2])
    qdd = np.column_stack([2 * np.pi * np.cos(2 * np.pi * t), np.zeros_like(t), np.pi * np.sin(2 * np.pi * t)])
    b = coulomb_equivalent_damping(qd, qdd, coulomb_nm=[2.0, 2.0, 2.0], dt_s=1e-3)
    # sin(2 pi t) on [0, 4] s: 7 interior reversals, |q''| = 2 pi at each; a constant or a touching velocity: none
    assert b[0] == pytest.approx(2 * 2.0 * 7 / (2 * np.pi) / 4.001, rel=1e-6) and b[1] == 0.0 and b[2] == 0.0
    with pytest.raises(InvalidParameter, match="coulomb_nm"):
        coulomb_equivalent_damping(qd, qdd, coulomb_nm=[1.0], dt_s=1e-3)


def test_default_is_the_most_faithful_model(factors):
    s, _ = factors
    models = prediction_models(s.controller, "control", np.eye(6))
    assert list(models) == ["lti"] and default_model(models) == "lti"
    assert DEFAULT_ORDER == ("ltv", "lti_friction", "lti")
    assert default_model({"lti": 0, "lti_friction": 0}) == "lti_friction"
    assert default_model({"lti": 0, "ltv": 0, "lti_friction": 0}) == "ltv"
    with pytest.raises(InvalidParameter, match="models"):
        default_model({})
