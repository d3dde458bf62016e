"""``ctilc design-q`` on the simulated arm (short trials): the JSON contract, the exit codes, --out.

What is checked against an independent source: measured_over_floor is the
ratio of the two reported figures; the designed cutoff is inside the grid
and its hinf_upper satisfies the stated margin; the repetitive error of the
runtime's spectra reproduces, by Parseval, the RMS of the record (the arm's
CT+DOB trial); the exit status follows feasibility (a margin no cutoff can
meet gives exit 1).
"""

from __future__ import annotations

import io
import json

import numpy as np
import pytest

from ctilc_runtime.cli import main

JOINT_KEYS = {"joint", "paper_cutoff_hz", "designed_cutoff_hz", "feasible", "reason", "curve", "paper", "designed"}
POINT_KEYS = {"predicted_rms_deg", "hinf_upper", "measured_rms_deg", "floor_rms_deg", "measured_over_floor"}


@pytest.fixture(scope="module")
def measured(tmp_path_factory):
    folder = tmp_path_factory.mktemp("dq") / "out"
    out = io.StringIO()
    code = main(["design-q", "--type", "control", "--iterations", "2", "--duration", "1", "--json", "--out",
                 str(folder), "--no-progress"], out=out)
    return code, json.loads(out.getvalue()), folder


@pytest.mark.slow
def test_contract_and_measured_figures(measured):
    code, data, folder = measured
    assert code == 0
    assert set(data) == {"robot", "law", "margin", "types", "plant"} and data["margin"] == 0.05
    assert list(data["types"]) == ["control"] and data["robot"] == "ra605" and "simulated arm" in data["plant"]
    joints = data["types"]["control"]["joints"]
    assert [j["joint"] for j in joints] == [1, 2, 3, 4, 5, 6]
    paper_hz = [20.0, 13.0, 20.0, 10.0, 13.0, 13.0]            # ilc_analysis/data/paper.toml
    for j, f_paper in zip(joints, paper_hz):
        assert set(j) == JOINT_KEYS and set(j["paper"]) == POINT_KEYS and set(j["designed"]) == POINT_KEYS
        assert j["paper_cutoff_hz"] == f_paper and j["feasible"] and j["reason"] == ""
        c = j["curve"]
        assert set(c) == {"cutoff_hz", "predicted_rms_deg", "hinf_upper", "feasible"}
        assert len(set(len(v) for v in c.values())) == 1 and np.all(np.diff(c["cutoff_hz"]) > 0)
        assert c["cutoff_hz"][0] <= j["designed_cutoff_hz"] <= c["cutoff_hz"][-1] * (1 + 1e-12)
        assert j["designed"]["hinf_upper"] <= 1 - 0.05
        best = min(p for p, ok in zip(c["predicted_rms_deg"], c["feasible"]) if ok)
        assert j["designed"]["predicted_rms_deg"] <= best * (1 + 1e-12)
        for point in (j["paper"], j["designed"]):
            assert point["measured_rms_deg"] > 0 and point["floor_rms_deg"] > 0
            assert point["measured_over_floor"] == pytest.approx(point["measured_rms_deg"] / point["floor_rms_deg"],
                                                                 rel=1e-9)
    assert json.loads((folder / "design_q.json").read_text()) == data
    assert (folder / ".ctilc-manifest").exists()


@pytest.mark.slow
def test_spectra_reproduce_the_record_rms():
    from ctilc_runtime.experiment.arm_config import load_arm_config
    from ctilc_runtime.experiment.config import run_settings
    from ctilc_runtime.experiment.jobs import Job, run_jobs
    from ctilc_runtime.experiment.q_design import measure_spectra

    settings = run_settings(load_arm_config(None, ["experiment.iterations=2", "experiment.duration_s=1.0"]))
    spectra = measure_spectra(settings)
    e0 = run_jobs(settings, [Job("CT+DOB", 1, noise=False)])[0].errors_rad[0]     # deterministic: the same record
    for j, sp in enumerate(spectra.spectra):
        assert sp.rms(sp.e0) == pytest.approx(float(np.sqrt(np.mean(e0[:, j] ** 2))), rel=1e-9)
        assert np.degrees(sp.rms(sp.n)) == pytest.approx(spectra.floor_rms_deg[j], rel=1e-9)
    assert all(0.1 < a < 10 for a in spectra.alpha)


@pytest.mark.slow
def test_no_feasible_cutoff_exits_1(capsys):
    out = io.StringIO()
    code = main(["design-q", "--type", "command", "--margin", "0.99999", "--no-measure", "--iterations", "2",
                 "--duration", "1", "--json", "--no-progress"], out=out)
    data = json.loads(out.getvalue())
    assert code == 1
    for j in data["types"]["command"]["joints"]:
        assert not j["feasible"] and j["designed_cutoff_hz"] is None and j["designed"] is None
        assert "no cutoff" in j["reason"] and j["paper"]["measured_rms_deg"] is None
