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
