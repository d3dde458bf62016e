"""Issue 17: the laws build their filters once, and the batched update is the old per-column update.

Reference oracle: copies of the code paths before the change (kept below, ``_old_*``): the lifted nominal
G / G^T with the sections rebuilt by ``lti_filter`` on every call, the norm-optimal PCG solve on that old
Hessian, and the validation's per-column ``column_stack`` of the old updates.  The claim is bit-for-bit
equality (``np.array_equal``), not a tolerance: caching reuses the very same sections, and ``sosfilt`` along
the last axis of a stacked (joints, n) array runs the same recursion on each row as on the row alone.
The laws are those of the paper's setup (the arm's nominal G_bar / Gr_bar per joint, the paper's robust
filter Q) with the report's rule gains (ilc_analysis/design/law_rules.py) for every law.
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, strategies as st

from ctilc_runtime import load_runtime_config, run_settings
from ctilc_runtime.experiment.jobs import learning_laws
from ctilc_runtime.experiment.validation import converged_error, coupled_loop, predicted_trials
from ilc_analysis.exceptions import ConditionViolated, InvalidParameter
from ilc_analysis.ilc.convergence import lti_filter
from ilc_analysis.ilc.filters import robust_filter
from ilc_analysis.design.law_rules import RULE_LAWS, rule_overrides
from ilc_analysis.ilc.laws import GradientLaw, _shifted, update_joints
from ilc_analysis.ilc.norm_optimal import PCG_MAXITER, PCG_RTOL, NormOptimalLaw

N_SAMPLES = 600          # a 0.6 s trial at T = 1 ms: long enough for every filter's transient


# ---- the old code paths (reference oracle) ------------------------------------------------------------------
def _old_g(nominal, x):
    m = nominal.advance
    y = lti_filter(nominal.system).apply(np.concatenate([x, np.zeros(x.shape[:-1] + (m,))], axis=-1))
    return y[..., m:]


def _old_gt(nominal, y):
    m = nominal.advance
    x = lti_filter(nominal.system).apply_transpose(np.concatenate([np.zeros(y.shape[:-1] + (m,)), y], axis=-1))
    return x[..., :y.shape[-1]]


def _old_solve(law, b):
    hessian = lambda x: law.w_e * _old_gt(law.nominal, _old_g(law.nominal, x)) + (law.w_dv + law.w_v) * x  # noqa: E731
    n = b.shape[-1]
    unit = np.zeros(n)
    unit[0] = 1.0
    lam = law.w_e * np.abs(np.fft.rfft(_old_g(law.nominal, unit))) ** 2 + law.w_dv + law.w_v
    pre = lambda r: np.fft.irfft(np.fft.rfft(r, axis=-1) / lam, n=n, axis=-1)  # noqa: E731
    x, r = np.zeros_like(b), b.copy()
    bnorm = np.linalg.norm(b, axis=-1, keepdims=True)
    if not np.any(bnorm > 0):
        return x
    z = pre(r)
    p = z.copy()
    rz = np.sum(r * z, axis=-1, keepdims=True)
    for _ in range(PCG_MAXITER):
        hp = hessian(p)
        php = np.sum(p * hp, axis=-1, keepdims=True)
        alpha = np.divide(rz, php, out=np.zeros_like(rz), where=php > 0)
        x += alpha * p
        r -= alpha * hp
        if np.all(np.linalg.norm(r, axis=-1, keepdims=True) <= PCG_RTOL * bnorm):
            return x
        z = pre(r)
        rz_new = np.sum(r * z, axis=-1, keepdims=True)
        p = z + np.divide(rz_new, rz, out=np.zeros_like(rz), where=rz > 0) * p
        rz = rz_new
    raise ConditionViolated("old solve did not converge")


def _old_update(law, v, e):
    v = np.asarray(v, float)
    if isinstance(law, GradientLaw):
        return law.q.apply(v - law.beta * _old_gt(law.nominal, _shifted(e, law.advance, v.shape[-1])))
    if isinstance(law, NormOptimalLaw):
        es = _shifted(e, law.advance, v.shape[-1])
        return law.q.apply(v + _old_solve(law, -law.w_e * _old_gt(law.nominal, es) - law.w_v * v))
    return law.q.apply(v + law.sign * law.learning_term(e, v.shape[-1]))   # LearningLaw: k_filter built once before


def _old_columns(laws, v, e):
    return np.column_stack([_old_update(law, v[:, i], e[:, i]) for i, law in enumerate(laws)])


# ---- the paper's setup with every law -----------------------------------------------------------------------
_SETTINGS: dict[str, object] = {}


def _settings(law):
    if law not in _SETTINGS:
        base = load_runtime_config(None, [])
        _SETTINGS[law] = run_settings(load_runtime_config(None, rule_overrides(base, law)))
    return _SETTINGS[law]


def _record(rng, laws):
    n_e = N_SAMPLES + laws[0].advance
    return rng.standard_normal((N_SAMPLES, len(laws))), rng.standard_normal((n_e, len(laws)))


@pytest.mark.parametrize("kind", ["control", "command"])
@pytest.mark.parametrize("law", RULE_LAWS)
def test_batched_update_is_bit_identical_to_the_old_per_column_update(law, kind):
    laws = learning_laws(_settings(law), kind)
    assert {x.name for x in laws} == {law}
    v, e = _record(np.random.default_rng(17), laws)
    new = update_joints(laws, v, e)
    assert np.array_equal(new, _old_columns(laws, v, e))
    assert np.array_equal(new, np.column_stack([x.update(v[:, i], e[:, i]) for i, x in enumerate(laws)]))
    again = update_joints(laws, v, e)                     # the cached sections are not changed by a use
    assert np.array_equal(again, new)


@pytest.mark.parametrize("law", ["gradient", "norm_optimal"])
def test_lifted_nominal_sections_are_built_once_and_give_the_old_products(law, monkeypatch):
    laws = learning_laws(_settings(law), "control")
    rng = np.random.default_rng(3)
    x = rng.standard_normal((4, N_SAMPLES))
    ref_g = [_old_g(lw.nominal, x) for lw in laws]
    ref_gt = [_old_gt(lw.nominal, x) for lw in laws]
    calls = []
    import ilc_analysis.ilc.laws as laws_module
    monkeypatch.setattr(laws_module, "lti_filter", lambda s: calls.append(s))   # any rebuild would be seen
    for lw, g, gt in zip(laws, ref_g, ref_gt):
        assert np.array_equal(lw.nominal.g(x), g) and np.array_equal(lw.nominal.gt(x), gt)
        lw.update(x[0], np.concatenate([x[1], np.zeros(lw.advance)]))
    assert calls == []


@pytest.mark.parametrize("law", ["inversion", "gradient"])
def test_validation_recursions_are_bit_identical_to_the_old_path(law):
    s = _settings(law)
    laws = learning_laws(s, "control")
    coupling = np.eye(6) + 0.05 * np.random.default_rng(5).standard_normal((6, 6))
    plant = coupled_loop(s.controller, "control", coupling)
    rng = np.random.default_rng(9)
    n_e = N_SAMPLES + laws[0].advance
    d = [1e-3 * rng.standard_normal((n_e, 6)) for _ in range(3)]
    # old predicted_trials / converged_error: the same loops around the per-column updates
    v = np.zeros((N_SAMPLES, 6))
    old_pred = []
    for dj in d:
        e = plant.apply(v, n_e) + dj
        old_pred.append(e)
        v = _old_columns(laws, v, e)
    for a, b in zip(predicted_trials(laws, plant, d), old_pred):
        assert np.array_equal(a, b)
    v = np.zeros((N_SAMPLES, 6))
    for _ in range(200):
        e = plant.apply(v, n_e) + d[0]
        v_next = _old_columns(laws, v, e)
        if np.max(np.abs(v_next - v)) <= 1e-9 * max(np.max(np.abs(v_next)), 1e-300):
            break
        v = v_next
    assert np.array_equal(converged_error(laws, plant, d[0]), plant.apply(v_next, n_e) + d[0])


@given(cutoffs=st.lists(st.sampled_from([20.0, 35.0, 60.0]), min_size=2, max_size=5),
       zero_phase=st.booleans(), seed=st.integers(min_value=0, max_value=2**31 - 1))
def test_grouping_by_q_is_bit_identical_for_any_mix_of_cutoffs(cutoffs, zero_phase, seed):
    """For all mixes of per-joint robust cutoffs (some shared, some not), the grouped Q pass is the per-column one."""
    base = learning_laws(_settings("inversion"), "control")
    laws = [dataclasses.replace(base[i % 6], q=robust_filter(4, fc, 1e-3, zero_phase=zero_phase))
            for i, fc in enumerate(cutoffs)]
    rng = np.random.default_rng(seed)
    v, e = rng.standard_normal((200, len(laws))), rng.standard_normal((201, len(laws)))
    assert np.array_equal(update_joints(laws, v, e), _old_columns(laws, v, e))


def test_update_joints_names_a_bad_shape():
    laws = learning_laws(_settings("inversion"), "control")
    with pytest.raises(InvalidParameter, match=r"^v, e: expected \(samples, 6\)"):
        update_joints(laws, np.zeros((10, 5)), np.zeros((11, 5)))


REFERENCE_RUNS = Path(__file__).resolve().parents[1] / "reports" / "ra605_paper" / "sections" / "runs.json"


@pytest.mark.slow
def test_fresh_run_reproduces_the_committed_validation_figures(tmp_path):
    """A fresh ``ctilc run`` of the paper's configuration prints the committed report's validation figures
    (reports/ra605_paper/sections/runs.json, the output of an independent earlier run) to every printed digit.

    ``hinf_siso`` is left out of the comparison on purpose: it is the certified ||E||_inf upper bound of
    :func:`ilc_analysis.ilc.convergence.convergence` (ilc_analysis/norms/certified.py bisection), which no code of this issue touches,
    and main's later norm refinement moved its 12th printed digit on two joints since the report was generated.
    """
    ref = json.loads(REFERENCE_RUNS.read_text())
    proc = subprocess.run([sys.executable, "-m", "ctilc_runtime.cli", "run", "--out", str(tmp_path / "run"), "--json"],
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode in (0, 1), proc.stderr[-2000:]
    got = json.loads(proc.stdout)
    for name in ("CT+DOB+Ctrl-ILC", "CT+DOB+Cmd-ILC"):
        new, old = got["configurations"][name]["validation"], ref["configurations"][name]["validation"]
        assert set(new) == set(old)
        for key in sorted(set(new) - {"hinf_siso"}):
            assert new[key] == old[key], (name, key)
        assert got["configurations"][name]["rms_deg"] == ref["configurations"][name]["rms_deg"]
