"""The plant the arm presents (inertia-ratio ranges, coupled condition) and the validation verdicts."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest

from ctilc_runtime.cli import main
from ctilc_runtime.experiment.runtime_config import load_runtime_config, run_settings
from ctilc_runtime.experiment.jobs import Arm, Job, learning_laws, run_jobs
from ctilc_runtime.experiment.arm_plants import arm_plant_set
from ctilc_runtime.experiment.validation import (MODEL_ERROR_LIMIT, coupling_matrix, inertia_ratio, validate,
                                                 verdict_of)
from ilc_analysis.analysis import _law_of
from ilc_analysis.ilc.coupled import coupled_error_operator, mimo_interval
from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.ilc.convergence import convergence
from ilc_analysis.systems.pd_loops import PdGains
from ilc_analysis.dob.sampled_loop import discretize_dob, loop_factor, sampled_loop
from ilc_analysis.dob.observer import design_q


@pytest.fixture(scope="module")
def analyzed():
    out = io.StringIO()
    code = main(["analyze", "--json"], out=out)
    return code, json.loads(out.getvalue())


def test_verdicts_fail_closed():
    assert verdict_of(contraction_ok=True, converged_ok=True, model_error=0.05) == "validated"
    assert verdict_of(contraction_ok=True, converged_ok=True, model_error=MODEL_ERROR_LIMIT * 1.01) == "inconclusive"
    assert verdict_of(contraction_ok=True, converged_ok=True, model_error=float("nan")) == "inconclusive"
    assert verdict_of(contraction_ok=False, converged_ok=True, model_error=0.01) == "refuted"
    assert verdict_of(contraction_ok=True, converged_ok=False, model_error=0.5) == "refuted"


def test_plant_set_brackets_the_ratio_at_the_start_and_names_its_source():
    cfg = load_runtime_config()
    ps = arm_plant_set(cfg)
    arm = Arm(run_settings(cfg))
    alpha0 = inertia_ratio(coupling_matrix(arm.robot.mj_model, arm.pin_nominal, arm.trajectory.q_rad[0]))
    # alpha at q_d(0), computed by the validation's own (single-sample) routine, lies in every range.
    assert np.all(np.asarray(ps.alpha_min) <= alpha0 + 1e-12) and np.all(alpha0 <= np.asarray(ps.alpha_max) + 1e-12)
    assert np.all(np.asarray(ps.alpha_min) > 1.2) and "arm" in ps.source and not ps.override
    given = arm_plant_set(load_runtime_config(overrides=["plant.inertia_ratio=1.0"]))
    assert given.override and given.alpha_min == given.alpha_max == (1.0,) * 6 and "override" in given.source


def test_coupled_norm_with_a_diagonal_coupling_is_the_worst_joint():
    """With W diagonal the six loops decouple: the MIMO norm is the largest SISO norm (AB13DD on each)."""
    cfg = load_runtime_config()
    dt = cfg.get("sampling.T_s")
    alpha = np.array([1.6, 1.3, 1.7, 1.4, 1.6, 1.25])
    gains = [PdGains(cfg.joint("pd.kp", j), cfg.joint("pd.kd", j)) for j in range(6)]
    dobs = [discretize_dob(design_q(2, cfg.joint("dob.cutoff_hz", j)), dt_s=dt, method="tustin") for j in range(6)]
    facs = [loop_factor(g, d, dt_s=dt) for g, d in zip(gains, dobs)]
    for kind, inp in (("control", "u_ilc"), ("command", "r")):
        laws = [_law_of(cfg, j, kind, gains[j])[0] for j in range(6)]
        lo, hi, _ = mimo_interval(coupled_error_operator(laws, facs, np.diag(1.0 / alpha)))
        siso = max(convergence(laws[j], sampled_loop(gains[j], dobs[j], dt_s=dt, alpha=alpha[j], input=inp)).hinf
                   for j in range(6))
        assert lo <= hi and abs(hi - siso) < 1e-6 * siso        # two AB13DD runs at tolerance 1e-8 / 1e-10


def test_analyze_certifies_the_set_the_arm_presents(analyzed):
    code, d = analyzed
    # every joint holds over its set; the coupled arm is not monotone on the paper's arm but converges
    # (certified ||E^j||_inf < 1 from j = 3 / 4, issue 24): exit 0
    assert code == 0 and d["holds"] is True and all(j["holds"] for j in d["joints"])
    assert d["coupled_holds"] is False and d["coupled_converges"] is True
    for j in d["joints"]:
        lo, hi = j["plant"]["inertia_ratio_range"]
        assert 1.2 < lo <= hi < 1.8 and "arm" in j["plant"]["inertia_ratio_source"]
        for kind in ("control", "command"):
            s = j["ilc"][kind]["sampled"]
            assert {"hinf", "holds", "margin", "peak_hz"} <= set(s) and lo <= s["worst_inertia_ratio"] <= hi
            assert s["hinf"] == max(h for _, h in s["over_set"])       # worst case over the evaluated ratios
    for kind in ("control", "command"):
        c = d["coupled"][kind]
        assert c["hinf_lower"] <= c["hinf_upper"] and c["holds"] == (c["hinf_upper"] < 1.0)
        # The coupling (W_41 ~ -0.8) makes the coupled norm exceed every per-joint worst case.
        assert c["hinf_upper"] > max(j["ilc"][kind]["sampled"]["hinf"] for j in d["joints"])


def test_explicit_inertia_ratio_is_used_and_said(capsys):
    out = io.StringIO()
    main(["analyze", "--json", "--set", "plant.inertia_ratio=1.0"], out=out)
    j = json.loads(out.getvalue())["joints"][0]
    assert j["plant"]["inertia_ratio_range"] == [1.0, 1.0] and j["plant"]["inertia_ratio_override"] is True
    assert j["ilc"]["control"]["sampled"]["worst_inertia_ratio"] == 1.0


def test_wider_band_than_allowed_is_bad_input():
    code = main(["run", "--iterations", "2", "--duration-s", "1", "--set", "validation.contraction_rel_tol=0.5"],
                out=io.StringIO())
    assert code == 2


@pytest.mark.slow
def test_the_check_rejects_wrong_models_on_the_same_data():
    s = run_settings(load_runtime_config(overrides=["experiment.duration_s=2.0", "experiment.iterations=4"]))
    name = "CT+DOB+Ctrl-ILC"
    nf, noisy, ref = run_jobs(s, [Job(name, 3, noise=False), Job(name, 4), Job("CT+DOB", 4)], workers=2)
    arm = Arm(s)
    w = coupling_matrix(arm.robot.mj_model, arm.pin_nominal, arm.trajectory.q_rad[0])
    tol = {"contraction_abs_tol": 0.01, "contraction_rel_tol": 0.3, "converged_tol": 0.2}
    kw = dict(noise_free_errors=nf.errors_rad, noise_free_v1=nf.inputs[1], ilc_errors=noisy.errors_rad,
              reference_errors=ref.errors_rad, tolerances=tol)
    laws = learning_laws(s, "control")
    right = validate("control", laws, s.controller, w, **kw).to_dict()
    assert right["verdict"] == ["validated"] * 6 and all(right["passed"])
    alt = right["alternatives"]
    assert all(alt["one_iteration"]["rejected"])                    # "one iteration" (c = 0) is refuted
    assert any(alt["siso"]["rejected"]) and any(alt["alpha_1"]["rejected"])
    # A deliberately wrong plant on the same data: no mismatch assumed (W = I).
    wrong = validate("control", laws, s.controller, np.eye(6), **kw).to_dict()
    assert "refuted" in wrong["verdict"] and not all(wrong["passed"])
    with pytest.raises(InvalidParameter, match="validation.contraction_abs_tol: expected a value in"):
        validate("control", laws, s.controller, w, **{**kw, "tolerances": {**tol, "contraction_abs_tol": 0.05}})
