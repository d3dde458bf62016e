"""The contraction band abs_tol + eps (2 c_pred + g): its derivation, and that it still rejects wrong models.

(a) theorem-style: on exactly linear trials (a known plant P, a model P^ with a known error) the
    measured contraction differs from the model's by at most eps (2 c_pred + g) (first order);
(b) on the simulated arm: the default model is validated and the alternatives -- and a model made
    wrong on purpose -- are rejected on the same data.
"""

from __future__ import annotations

import numpy as np
import pytest

from ctilc_runtime import load_runtime_config, run_experiment, run_settings
from ctilc_runtime.experiment import validation as V
from ctilc_runtime.experiment.jobs import learning_laws
from ctilc_runtime.experiment.run_predictions import ArmFriction, lti_friction_loop
from ilc_analysis.ilc.laws import update_joints
from ilc_analysis.prediction.band import contraction_band
from ilc_analysis.prediction.model_figures import model_figures

N = 2001


def _linear_trials(settings, kind, plant, d):
    laws = learning_laws(settings, kind)
    upd = lambda v, e: update_joints(laws, v, e)  # noqa: E731
    v1 = upd(np.zeros((N - laws[0].advance, 6)), d)
    e1 = plant.apply(v1, N) + d
    e2 = plant.apply(upd(v1, e1), N) + d
    return upd, v1, e1 - d, V.rms(e2 - e1) / V.rms(e1 - d)


@pytest.mark.parametrize("kind", ["control", "command"])
def test_derived_band_bounds_linear_model_errors(kind):
    """True plant: coupled loops with joint damping (as friction gives the arm); model: the undamped loops
    with W off by up to 20 %.  Over 8 seeded plants, |c_meas - c_pred| <= 1.1 eps (2 c_pred + g) whenever
    eps < 0.13: measured worst ratio 0.92 (control) / 0.86 (command) at these seeds, 1.05 on others (the
    bound is first order in eps).  The old band 0.01 + 0.3 c_pred misses 3 of 46 / 6 of 47 of the same
    joints: it has no g eps term."""
    s = run_settings(load_runtime_config(None, ["experiment.duration_s=2.0"]))
    rng = np.random.default_rng(24 if kind == "control" else 25)
    t = np.arange(N) * s.dt_s
    worst, old_missed = 0.0, 0
    for _ in range(8):
        d = np.column_stack([1e-4 * np.sin(2 * np.pi * f * t + p) * np.minimum(t / 0.5, 1.0)
                             for f, p in zip(rng.uniform(0.5, 5.0, 6), rng.uniform(0, 6, 6))])
        w = np.diag(1.0 / rng.uniform(1.0, 1.8, 6)) + 0.05 * rng.standard_normal((6, 6))
        m = np.diag(rng.uniform(0.5, 5.0, 6))
        b = rng.uniform(0, 3, 6) * np.diag(m) * rng.uniform(1, 8)
        true = lti_friction_loop(s.controller, kind, w, ArmFriction(m, b, np.zeros(6)))
        model = V.coupled_loop(s.controller, kind, w * (1 + rng.uniform(-0.2, 0.2, (6, 6))))
        upd, v1, step1, c_meas = _linear_trials(s, kind, true, d)
        f = model_figures("lti", model, upd, v1=v1, step1=step1, references=[d])
        for i in range(6):
            if f.one_step_error[i] >= 0.13:
                continue
            band = contraction_band(f.contraction_predicted[i], one_step_error=f.one_step_error[i],
                                    learning_gain=f.learning_gain[i], abs_tol=0.0, rel_tol=10.0)
            err = abs(c_meas[i] - f.contraction_predicted[i])
            worst = max(worst, err / band)
            old_missed += err > 0.01 + 0.3 * f.contraction_predicted[i]
    assert worst <= 1.1
    assert old_missed >= 1


def test_band_caps_and_floors():
    # rel_tol caps eps at rel_tol / 2; rel_tol = 0 leaves the floor alone; NaN fails (compares False)
    assert contraction_band(0.2, one_step_error=0.5, learning_gain=1.0, abs_tol=0.01, rel_tol=0.3) == \
        pytest.approx(0.01 + 0.15 * 1.4)
    assert contraction_band(0.2, one_step_error=0.05, learning_gain=1.0, abs_tol=0.01, rel_tol=0.0) == 0.01
    assert np.isnan(contraction_band(0.2, one_step_error=float("nan"), learning_gain=1.0, abs_tol=0.01, rel_tol=0.3))


@pytest.fixture(scope="module")
def short_run():
    settings = run_settings(load_runtime_config(None, ["experiment.iterations=3", "experiment.duration_s=2.0"]))
    return settings, run_experiment(settings, workers=1)


def test_default_model_validated_and_wrong_models_rejected(short_run):
    """ltv (the default) validated on every joint; one_iteration rejected on every joint of both types,
    alpha_1 on all but command joint 6 (measured), lti (today's model) on joint 2 of both types (it
    under-predicts the friction floor there)."""
    _, result = short_run
    for name in ("CT+DOB+Ctrl-ILC", "CT+DOB+Cmd-ILC"):
        v = result.configurations[name].validation.to_dict()
        assert v["model"] == "ltv" and v["models"]["ltv"]["default"] and v["verdict"] == ["validated"] * 6
        assert set(v["models"]) == {"lti", "lti_friction", "ltv"}
        alt = v["alternatives"]
        assert all(alt["one_iteration"]["rejected"]) and sum(alt["alpha_1"]["rejected"]) >= 5
        assert alt["lti"]["rejected"][1] and v["models"]["lti"]["verdict"][1] == "refuted"
        assert v["band"]["reference_model"] == "ltv" and len(v["band"]["learning_gain"]) == 6


def test_the_band_rejects_a_model_made_wrong_on_the_same_data(short_run):
    """Re-validate the same trials with the lti model's W made 0.6 times the arm's: the band of the (right)
    default model rejects it, while the default stays validated.  Measured: rejected on 6 of 6 joints;
    its own verdict refuted on 3, inconclusive on 3 (its one-step error is above the limit there)."""
    settings, _ = short_run
    from ctilc_runtime.experiment.jobs import Arm, Job, run_job
    from ctilc_runtime.experiment.run_predictions import run_models

    arm = Arm(settings)
    coupling = V.coupling_matrix(arm.robot.mj_model, arm.pin_nominal, arm.trajectory.q_rad[0])
    res = run_job(settings, Job("CT+DOB+Ctrl-ILC", 3, noise=False))
    models = run_models(settings, arm, coupling, {"control": res})["control"]
    models["lti"] = V.coupled_loop(settings.controller, "control", 0.6 * coupling)      # wrong on purpose
    tol = {"contraction_abs_tol": settings.contraction_abs_tol, "contraction_rel_tol": settings.contraction_rel_tol,
           "converged_tol": settings.converged_tol}
    # the noise-free trials themselves, driven by d^j = e^0 (trial 0 has no ILC input): validate's fallback
    val = V.validate("control", learning_laws(settings, "control"), settings.controller, coupling,
                     noise_free_errors=res.errors_rad, noise_free_v1=res.inputs[1], ilc_errors=res.errors_rad,
                     reference_errors=[res.errors_rad[0]] * 3, tolerances=tol, models=models).to_dict()
    assert val["verdict"] == ["validated"] * 6                                   # the default is untouched
    assert "validated" not in val["models"]["lti"]["verdict"] and "refuted" in val["models"]["lti"]["verdict"]
    assert sum(val["alternatives"]["lti"]["rejected"]) >= 5
