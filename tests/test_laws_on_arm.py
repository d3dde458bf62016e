"""``--set ilc.law=p`` on the simulated arm: the configured law is the one the runtime applies and analyses.

Reference: the P-type law is checked against its definition (L = gamma z^m, the
update v + gamma e(k+m) before Q) on a random record, independently of the arm;
the run checks that the measured command-based error decreases where the
certified condition holds (hinf_upper < 1 on the sampled loop).
"""

from __future__ import annotations

import numpy as np
import pytest

from ctilc_runtime import load_runtime_config, run_experiment, run_settings
from ctilc_runtime.experiment.jobs import learning_laws
from ilc_analysis.analysis import analyze

OVERRIDES = ["ilc.law=p", "ilc.gain=[1080.0, 480.0, 367.5, 1250.0, 2814.0, 8828.0]", "ilc.gain_command=0.75"]


def test_configured_p_law_is_built_for_every_joint():
    settings = run_settings(load_runtime_config(None, OVERRIDES))
    laws = learning_laws(settings, "command")
    assert [law.name for law in laws] == ["p"] * 6 and all(law.advance == 0 for law in laws)   # Gr_bar: rel. deg 0
    ctrl = learning_laws(settings, "control")
    assert [dict(law.params)["gain"] for law in ctrl] == [1080.0, 480.0, 367.5, 1250.0, 2814.0, 8828.0]
    assert all(law.advance == 1 for law in ctrl)                    # G_bar: rel. deg 1
    rng = np.random.default_rng(0)
    v, e = rng.standard_normal(50), rng.standard_normal(51)
    q = ctrl[0].q
    # toolkit sign: v+ = Q (v - gamma e(k + 1))
    np.testing.assert_allclose(ctrl[0].update(v, e), q.apply(v - 1080.0 * e[1:]), rtol=1e-13, atol=1e-13)


def test_default_law_is_unchanged_and_p_law_changes_the_analysis():
    base = load_runtime_config(None, [])
    assert "law" not in base["ilc"]                                 # the paper's configuration echo is unchanged
    a = analyze(load_runtime_config(None, OVERRIDES)).to_dict()
    hinf = [j["ilc"]["command"]["sampled"]["hinf_upper"] for j in a["joints"]]
    assert all(h < 1 for h in hinf)
    ref = analyze(base).to_dict()
    assert hinf != [j["ilc"]["command"]["sampled"]["hinf_upper"] for j in ref["joints"]]


@pytest.mark.slow
def test_p_law_runs_on_the_arm():
    settings = run_settings(load_runtime_config(None, OVERRIDES + ["experiment.iterations=3",
                                                                   "experiment.duration_s=1.0"]))
    res = run_experiment(settings, workers=1)
    rms = np.asarray(res.configurations["CT+DOB+Cmd-ILC"].rms_deg)
    assert np.all(rms[-1] < rms[0])                                 # contraction where hinf_upper < 1


# ---------------------------------------------------------------------------------------------------------------
# Every law on the arm (issue 13): the input each trial received is the law's update of the recorded error.
#
# Reference: dense lifted matrices built here from closed forms, not from the laws' code:
# * the nominal models' Markov parameters from the impulse-invariant closed forms of the critically damped PD
#   loops (w = sqrt(kp)): G_bar: h_k = T (kT) e^{-w kT}; Gr_bar: h_k = T (kd (1 - w kT) + kp kT) e^{-w kT}
#   (the paper's convention, T g(kT) for every k >= 0; checked against the toolkit's model first);
# * Q: the impulse response of scipy.signal.butter's transfer function by scipy.signal.lfilter;
# * every matrix lower-triangular Toeplitz of N = n - advance inputs, the error advanced by the relative degree;
#   filters start from a zero state (the toolkit's lifted convention: e(k + m - 1) before the trial is 0).
# ---------------------------------------------------------------------------------------------------------------

import scipy.linalg as sla  # noqa: E402
import scipy.signal as sig  # noqa: E402

from ctilc_runtime.experiment.jobs import Job, run_job  # noqa: E402
from ilc_analysis.design.law_rules import RULE_LAWS, rule_overrides  # noqa: E402

SHORT = ["experiment.duration_s=1.0", "experiment.iterations=2"]


def _toeplitz(column: np.ndarray) -> np.ndarray:
    return sla.toeplitz(column, np.zeros_like(column))


def _markov(kind: str, kp: float, kd: float, t_s: float, n: int) -> np.ndarray:
    w, k = np.sqrt(kp), np.arange(n) * t_s
    g = k * np.exp(-w * k) if kind == "control" else (kd * (1 - w * k) + kp * k) * np.exp(-w * k)
    return t_s * g


def _dense_update(law_name: str, params: dict, kind: str, kp: float, kd: float, q_cut_hz: float, t_s: float,
                  v: np.ndarray, e: np.ndarray) -> np.ndarray:
    m = 1 if kind == "control" else 0
    n = v.size
    h = _markov(kind, kp, kd, t_s, n + m)
    g = _toeplitz(h[m:m + n])                       # rows m..m+N-1 of the lifted nominal
    b, a = sig.butter(2, q_cut_hz, fs=1.0 / t_s)
    unit = np.zeros(n)
    unit[0] = 1.0
    q = _toeplitz(sig.lfilter(b, a, unit))
    es = e[m:m + n]
    if law_name == "inversion":
        return q @ (v - sla.solve_triangular(g, es, lower=True))
    if law_name == "p":
        return q @ (v - params["gain"] * es)
    if law_name == "pd":
        gp, gd = params["gain"], params["gain_d"]
        return q @ (v - ((gp + gd) * es - gd * np.concatenate([[0.0], es[:-1]])))
    if law_name == "lti":
        lt = _toeplitz(sig.lfilter(params["l_num"], params["l_den"], unit))
        return q @ (v - lt @ es)
    if law_name == "gradient":
        return q @ (v - params["beta"] * g.T @ es)
    hess = params["w_e"] * g.T @ g + (params["w_dv"] + params["w_v"]) * np.eye(n)
    return q @ (v + np.linalg.solve(hess, -params["w_e"] * g.T @ es - params["w_v"] * v))


def test_closed_form_nominal_markov_parameters_match_the_toolkits_models():
    from ilc_analysis.ilc.convergence import lti_filter
    from ilc_analysis.design.law_rules import nominal_of

    cfg = load_runtime_config(None, [])
    for kind in ("control", "command"):
        unit = np.zeros(60)
        unit[0] = 1.0
        h = lti_filter(nominal_of(cfg, 0, kind)).apply(unit)
        np.testing.assert_allclose(h, _markov(kind, 3600.0, 120.0, 1e-3, 60), rtol=1e-9, atol=1e-15)


@pytest.mark.parametrize("law_name", RULE_LAWS)
@pytest.mark.parametrize("kind", ["control", "command"])
def test_every_law_runs_on_the_arm_and_applies_its_lifted_update(law_name, kind):
    base = load_runtime_config(None, [])
    extra = ["ilc.w_v=1e-9", "ilc.w_v_command=0.01"] if law_name == "norm_optimal" else []   # the v term too
    settings = run_settings(load_runtime_config(None, rule_overrides(base, law_name) + extra + SHORT))
    configuration = "CT+DOB+Ctrl-ILC" if kind == "control" else "CT+DOB+Cmd-ILC"
    res = run_job(settings, Job(configuration, 3))
    assert res.failure is None
    laws = learning_laws(settings, kind)
    assert {law.name for law in laws} == {law_name}
    assert len(res.inputs) == 3 and not np.any(res.inputs[0])
    for i, law in enumerate(laws):
        params = {k: v for k, v in law.to_dict().items() if k not in ("name", "kind", "advance", "q")}
        for j in (0, 1):
            v, e = res.inputs[j][:, i], res.errors_rad[j][:, i]
            ref = _dense_update(law_name, params, kind, settings.config.joint("pd.kp", i),
                                settings.config.joint("pd.kd", i), settings.ilc_robust_cutoff_hz[i], 1e-3, v, e)
            # sections vs dense Toeplitz products round at ~1e-13 relative; the norm-optimal PCG stops at a
            # 1e-13 relative residual on a Hessian of condition <= 1 + 1/EPS = 11
            np.testing.assert_allclose(res.inputs[j + 1][:, i], ref, rtol=0,
                                       atol=1e-9 * np.max(np.abs(ref)))
            assert np.any(ref != 0)


@pytest.mark.parametrize("law_name", ["lti", "gradient", "norm_optimal"])
def test_the_runs_validation_works_for_the_lifted_and_lti_laws(law_name):
    from ctilc_runtime.experiment.validation import VERDICTS

    base = load_runtime_config(None, [])
    settings = run_settings(load_runtime_config(None, rule_overrides(base, law_name) + SHORT))
    res = run_experiment(settings, workers=1)
    for name in ("CT+DOB+Ctrl-ILC", "CT+DOB+Cmd-ILC"):
        val = res.configurations[name].validation.to_dict()
        assert set(val["verdict"]) <= set(VERDICTS)
        assert np.all(np.isfinite(val["contraction_predicted"])) and np.all(np.isfinite(val["hinf_siso"]))
        # the first learning step is predicted by the coupled linear model within the validation's limit
        assert np.all(np.asarray(val["model_error_one_step"]) < 0.5)
