"""Lifted verdicts inside ``analyze`` (issue 13): per joint and ILC type, for the trial the runtime runs.

References, independent of the code under test:
* dense lifted matrices built here from the plant's state-space Markov parameters (h_0 = D, h_k = C A^{k-1} B)
  and scipy.signal.butter's impulse response, their SVD (numpy) and eigenvalues (lower-triangular: the diagonal);
* the closed form of the P-type law's lifted spectral radius: M = Q (I - gamma G) is lower-triangular Toeplitz
  with diagonal q_0 (1 - gamma h_m), so rho = |q_0 (1 - gamma h_m)| for every gain gamma (hypothesis).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.signal as sig
from hypothesis import given, strategies as st

from ctilc_runtime import load_runtime_config
from ilc_analysis.analysis import analyze, joint_plants
from ilc_analysis.ilc.filters import robust_filter
from ilc_analysis.verdicts.law_convergence import DENSE_MAX_N, set_lifted_verdicts
from ilc_analysis.ilc.laws import p_law

T_S = 1e-3


def _markov(plant, n):
    h = np.zeros(n)
    h[0] = plant.d[0, 0]
    x = plant.b[:, 0]
    for k in range(1, n):
        h[k] = plant.c[0] @ x
        x = plant.a @ x
    return h


def _q_dense(cut_hz, n):
    b, a = sig.butter(2, cut_hz, fs=1.0 / T_S)
    unit = np.zeros(n)
    unit[0] = 1.0
    return sla.toeplitz(sig.lfilter(b, a, unit), np.zeros(n))


def _p_dense(plant, gamma, cut_hz, n, m):
    h = _markov(plant, n + m)
    return _q_dense(cut_hz, n) @ (np.eye(n) - gamma * sla.toeplitz(h[m:m + n], np.zeros(n)))


def _plants(alphas, kind="control"):
    cfg = load_runtime_config(None, [])
    inp = "u_ilc" if kind == "control" else "r"
    return {a: joint_plants(cfg, 0, alpha=a)[0].lti(inp) for a in alphas}


def test_analyze_reports_lifted_verdicts_for_the_trial_run():
    a = analyze(load_runtime_config(None, ["experiment.duration_s=0.5"])).to_dict()
    for j in a["joints"]:
        for kind, m in (("control", 1), ("command", 0)):
            v = j["ilc"][kind]
            lifted = v["lifted"]
            assert lifted["N"] == 501 - m                      # 0.5 s at 1 ms: 501 recorded samples
            assert {"sigma_max_error", "sigma_max_input", "rho", "monotone_error", "monotone_input", "asymptotic",
                    "reasons", "plant", "frequency_condition"} <= set(lifted)
            # the paper's causal law: the certified bound is the sampled loop's ||E||_inf
            assert lifted["sigma_max_error_upper"] == v["sampled"]["hinf_upper"]
            assert lifted["sigma_max_input"] <= lifted["sigma_max_input_upper"]
            assert lifted["monotone_error"] == (v["sampled"]["hinf_upper"] < 1)
            assert {"nominal", "sampled", "perturbed", "holds", "causality", "e_inf_gain"} <= set(v)   # unchanged


@pytest.mark.parametrize("n", [120, 350])
def test_cheap_lifted_verdicts_bracket_the_dense_svd_and_give_its_spectral_radius(n):
    plants = _plants((0.7, 1.0, 1.6))
    q = robust_filter(2, 20.0, T_S)
    gamma = 1800.0
    law = p_law(plants[1.0], q, gain=gamma)
    dense = {a: _p_dense(p, gamma, 20.0, n, 1) for a, p in plants.items()}
    sig_dense = {a: float(np.linalg.svd(d, compute_uv=False)[0]) for a, d in dense.items()}
    worst = max(sig_dense, key=sig_dense.get)
    from ilc_analysis.ilc.convergence import convergence

    conv = {a: convergence(law, p) for a, p in plants.items()}
    wa = max(conv, key=lambda a: conv[a].hinf)
    lv, plant = set_lifted_verdicts(law, plants, n, worst=wa, hinf_upper=conv[wa].hinf_upper,
                                    peak_hz=conv[wa].peak_hz)
    assert "every inertia ratio" in plant
    assert max(sig_dense.values()) <= lv.sigma_max_input_upper * (1 + 1e-12)    # certified: ||T_N(E)|| <= ||E||
    # the Rayleigh value is a lower bound of sigma_max at the worst ratio (1e-12: rounding of the mat-vecs)
    assert lv.sigma_max_input <= sig_dense[wa] * (1 + 1e-12)
    assert sig_dense[worst] <= lv.sigma_max_error_upper * (1 + 1e-12)
    rho_dense = max(float(np.max(np.abs(np.diag(d)))) for d in dense.values())   # lower-triangular
    assert np.allclose([np.max(np.abs(np.triu(d, 1))) for d in dense.values()], 0.0)
    assert lv.rho == pytest.approx(rho_dense, rel=1e-12, abs=1e-15)
    assert lv.asymptotic == (rho_dense < 1)


@given(gamma=st.floats(min_value=-2e5, max_value=2e5, allow_nan=False, allow_infinity=False))
def test_p_type_lifted_spectral_radius_closed_form_for_all_gains(gamma):
    plants = _plants((1.0,))
    q = robust_filter(2, 13.0, T_S)
    law = p_law(plants[1.0], q, gain=gamma)
    lv, _ = set_lifted_verdicts(law, plants, 600, worst=1.0, hinf_upper=2.0, peak_hz=1.0)
    b, a = sig.butter(2, 13.0, fs=1.0 / T_S)
    h1 = _markov(plants[1.0], 2)[1]
    assert lv.rho == pytest.approx(abs(b[0] / a[0] * (1 - gamma * h1)), rel=1e-10, abs=1e-15)
    assert not lv.monotone_error and not lv.monotone_input        # hinf_upper = 2: no certificate


def test_laws_without_a_certified_bound_fail_closed_above_the_dense_limit():
    from ilc_analysis.ilc.laws import gradient_law

    plants = _plants((1.0,))
    law = gradient_law(plants[1.0], robust_filter(2, 20.0, T_S), beta=1.0e7)
    lv, _ = set_lifted_verdicts(law, plants, DENSE_MAX_N + 100, worst=1.0, hinf_upper=0.5, peak_hz=1.0)
    assert not (lv.monotone_error or lv.monotone_input or lv.asymptotic)
    assert any("fails closed" in r for r in lv.reasons)
    # `ctilc ilc` (lifted_verdicts) at the same N: rho is only estimated (ARPACK), so the asymptotic verdict
    # fails closed, and its reason says so rather than printing the estimate as ">= 1" (review finding).
    from ilc_analysis.verdicts.law_convergence import lifted_verdicts

    lv_ilc = lifted_verdicts(law, plants[1.0], DENSE_MAX_N + 100)
    (r_a,) = [r for r in lv_ilc.reasons if r.startswith("asymptotic")]
    assert not lv_ilc.asymptotic and "fails closed" in r_a and ">= 1" not in r_a
    lv_small, _ = set_lifted_verdicts(law, plants, 200, worst=1.0, hinf_upper=0.5, peak_hz=1.0)
    g = sla.toeplitz(_markov(plants[1.0], 201)[1:], np.zeros(200))               # the nominal = the plant here
    dense = _q_dense(20.0, 200) @ (np.eye(200) - 1.0e7 * g.T @ g)
    assert lv_small.sigma_max_input == pytest.approx(np.linalg.svd(dense, compute_uv=False)[0], rel=1e-8)
