"""The report's ``laws`` section (issue 13): every law on the arm in one table and one figure.

References: iterations to converge and last / best worked by hand on small arrays; the section's
figures come from the runs it made (checked against the run's own validation, which has its own tests).
"""

from __future__ import annotations

import numpy as np
import pytest

from ctilc_runtime import load_runtime_config
from ctilc_runtime.report import laws_section as laws_mod
from ctilc_runtime.report.build import SECTION_ORDER


def test_iterations_to_converge_by_hand():
    rms = [[10.0, 5.0, 4.0], [2.0, 5.0, 3.0], [1.5, 5.0, 3.5], [1.1, 5.0, 2.0], [1.0, 5.0, 2.5]]
    # joint 1: best 1.0, target 1.0 + 0.1 * 9 = 1.9 -> trial 2 (1.5); joint 2: flat -> 0; joint 3: best 2.0,
    # target 2.0 + 0.1 * 2 = 2.2 -> trial 3
    assert laws_mod.iterations_to_converge(rms) == [2, 0, 3]


def test_setup_is_derived_from_the_configuration():
    paper = load_runtime_config(None, [])
    assert laws_mod.laws_setup(paper) == {"iterations": 5, "duration_s": 2.0}
    quick = load_runtime_config(None, ["experiment.iterations=3", "experiment.duration_s=2.0"])
    assert laws_mod.laws_setup(quick) == {"iterations": 3, "duration_s": 1.0}
    cfg = laws_mod.law_config(load_runtime_config(None, ["robot.friction_scale=0.5"]), "gradient")
    assert cfg.get("ilc.law") == "gradient" and cfg.get("robot.friction_scale") == 0.5   # the user's keys kept
    assert cfg.get("experiment.duration_s") == 2.0 and len(cfg.get("ilc.beta_command")) == 6


def test_the_section_comes_after_runs():
    assert SECTION_ORDER.index("laws") == SECTION_ORDER.index("runs") + 1


@pytest.mark.slow
def test_laws_section_on_the_arm(monkeypatch):
    monkeypatch.setattr(laws_mod, "RULE_LAWS", ("inversion", "gradient"))
    cfg = load_runtime_config(None, ["experiment.iterations=2", "experiment.duration_s=2.0"])
    from ctilc_runtime.report.build import _laws

    sec = _laws(cfg)
    assert sec.name == "laws" and sec.passed
    assert set(sec.data["laws"]) == {"inversion", "gradient"}
    for law, d in sec.data["laws"].items():
        for kind in ("control", "command"):
            s = d[kind]
            assert np.asarray(s["rms_deg"]).shape == (2, 6)
            assert sum(s["counts"].values()) == 6
            np.testing.assert_allclose(s["converged_over_floor"],
                                       np.asarray(s["rms_deg"])[-1] / np.asarray(s["floor_rms_deg"]), rtol=1e-12)
        assert all(x["name"] == law for x in d["laws"]["control"])
    # What was simulated, counted from the plan by hand: 1 CT + 2 CT+DOB baseline trials once; per law and
    # ILC type 2 noisy + 3 noise-free trials.
    assert sec.data["setup"]["baseline_trials"] == 3
    assert [d["trials_simulated"] for d in sec.data["laws"].values()] == [10, 10]
    rows = [line for line in sec.markdown.splitlines() if line.startswith("| inversion") or line.startswith("| gradient")]
    assert len(rows) == 4
    assert sec.figures["laws_rms_vs_iteration.png"].startswith(b"\x89PNG")
