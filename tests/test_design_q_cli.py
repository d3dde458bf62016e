"""``ctilc design-q`` on the simulated arm (short trials): the JSON contract, the exit codes, --out.

What is checked against an independent source: measured_over_floor is the
ratio of the two reported figures; the designed cutoff is inside the grid
and its hinf_upper satisfies the stated margin; the repetitive error of the
runtime's spectra reproduces, by Parseval, the RMS of the record (the arm's
CT+DOB trial); the exit status follows feasibility (a margin no cutoff can
meet gives exit 1); the "coupled" object equals the coupled condition of
ilc_analysis.ilc.coupled called here on laws and loop factors built here (the
documented construction: plant inversion of the impulse-invariant nominal,
Butterworth Q at the cutoffs, the arm's couplings), and with --coupled
the designed bound is no worse than the configured one and the cutoffs lie
on the stated log-f segment (worked here in numpy).
"""

from __future__ import annotations

import io
import json

import numpy as np
import pytest

from ctilc_runtime.cli import main

JOINT_KEYS = {"joint", "paper_cutoff_hz", "designed_cutoff_hz", "feasible", "designed_at_bound", "reason", "curve",
              "paper", "designed"}
COUPLED_KEYS = {"configured_hinf_upper", "designed_hinf_upper", "configured_holds", "designed_holds", "plant", "mode",
                "scale", "per_joint_cutoff_hz", "designed_cutoff_hz", "tried"}
SHORT = ["--iterations", "2", "--duration", "1"]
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
        at_cap = j["designed_cutoff_hz"] >= c["cutoff_hz"][-1] * (1 - 1e-9)      # the flag, from the curve itself
        assert j["designed_at_bound"] == ("upper" if at_cap else j["designed_at_bound"]) and (
            at_cap or j["designed_at_bound"] != "upper")
        assert j["designed"]["hinf_upper"] <= 1 - 0.05
        best = min(p for p, ok in zip(c["predicted_rms_deg"], c["feasible"]) if ok)
        assert j["designed"]["predicted_rms_deg"] <= best * (1 + 1e-12)
        for point in (j["paper"], j["designed"]):
            assert point["measured_rms_deg"] > 0 and point["floor_rms_deg"] > 0
            assert point["measured_over_floor"] == pytest.approx(point["measured_rms_deg"] / point["floor_rms_deg"],
                                                                 rel=1e-9)
    assert set(data["types"]["control"]) == {"joints", "coupled"}
    assert set(data["types"]["control"]["coupled"]) == COUPLED_KEYS
    assert json.loads((folder / "design_q.json").read_text()) == data
    assert (folder / ".ctilc-manifest").exists()


@pytest.mark.slow
def test_spectra_reproduce_the_record_rms():
    from ctilc_runtime.experiment.arm_config import load_arm_config
    from ctilc_runtime.experiment.runtime_config import run_settings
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


def _independent_coupled(kind: str, cutoffs_hz):
    """The coupled condition of ilc_analysis.ilc.coupled on laws and factors built here from the configuration."""
    from ctilc_runtime.experiment.arm_config import load_arm_config
    from ctilc_runtime.experiment.arm_plants import arm_plant_set
    from ilc_analysis.ilc.coupled import coupled_condition
    from ilc_analysis.systems.discretize import impulse_invariant
    from ilc_analysis.dob.observer import design_q
    from ilc_analysis.ilc.convergence import make_law
    from ilc_analysis.ilc.filters import robust_filter
    from ilc_analysis.systems.pd_loops import PdGains, loop_G, loop_Gr
    from ilc_analysis.dob.sampled_loop import discretize_dob, loop_factor

    cfg = load_arm_config(None, ["experiment.iterations=2", "experiment.duration_s=1.0"])
    ps = arm_plant_set(cfg)
    dt = cfg.get("sampling.T_s")
    laws, factors = [], []
    for j, f in enumerate(cutoffs_hz):
        gains = PdGains(cfg.joint("pd.kp", j), cfg.joint("pd.kd", j))
        nominal = impulse_invariant((loop_G if kind == "control" else loop_Gr)(gains), dt)
        q = robust_filter(cfg.get("ilc.robust_order"), f, dt, zero_phase=cfg.get("ilc.zero_phase"))
        laws.append(make_law(kind, nominal, q, variant=cfg.get("ilc.learning")))
        dob = discretize_dob(design_q(cfg.get("dob.order"), cfg.joint("dob.cutoff_hz", j)), dt_s=dt,
                             method=cfg.get("dob.method"))
        factors.append(loop_factor(gains, dob, dt_s=dt, delay_samples=cfg.get("plant.delay_samples")))
    return coupled_condition(laws, factors, ps.couplings, ps.coupling_times_s)


@pytest.mark.slow
def test_coupled_key_is_the_coupled_condition_at_the_cutoffs(measured):
    _code, data, _folder = measured
    c = data["types"]["control"]["coupled"]
    joints = data["types"]["control"]["joints"]
    designed = [j["designed_cutoff_hz"] for j in joints]
    assert c["designed_cutoff_hz"] == designed and c["scale"] == 1.0 and c["mode"] == "per-joint"
    for which, cutoffs in (("configured", [j["paper_cutoff_hz"] for j in joints]), ("designed", designed)):
        ref = _independent_coupled("control", cutoffs)
        # the JSON prints 12 significant digits (ctilc_runtime.output.atomic.dumps_json)
        assert c[f"{which}_hinf_upper"] == pytest.approx(ref.hinf_upper, rel=1e-10)
        assert c[f"{which}_holds"] == ref.holds == (ref.hinf_upper < 1.0)
    assert "W = M^-1 M0" in c["plant"] and "ra605" in c["plant"]


@pytest.mark.slow
def test_text_output_states_the_coupled_verdict(measured):
    from ctilc_runtime.cli.design_q import _text

    _code, data, _folder = measured
    text = _text(data)
    c = data["types"]["control"]["coupled"]
    assert "(configured -> designed)" in text and "paper" not in text.split("\n", 2)[2]
    coupled_line = [ln for ln in text.splitlines() if ln.startswith("coupled: ")]
    assert len(coupled_line) == 1
    assert ("FAIL" in coupled_line[0]) == (not c["designed_holds"])
    if not c["configured_holds"]:
        assert "CONFIGURED cutoffs already fail the coupled condition" in text


@pytest.mark.slow
def test_coupled_mode_is_never_worse_than_configured():
    out = io.StringIO()
    code = main(["design-q", "--type", "control", "--coupled", "--no-measure", *SHORT, "--json", "--no-progress"],
                out=out)
    data = json.loads(out.getvalue())
    c = data["types"]["control"]["coupled"]
    assert c["mode"] == "coupled" and 0.0 <= c["scale"] <= 1.0
    # the accepted point is compared with the same certified number; 1e-10 covers the 12-digit JSON print only
    assert c["designed_hinf_upper"] <= c["configured_hinf_upper"] * (1 + 1e-10)
    joints = data["types"]["control"]["joints"]
    f_c = np.array([j["paper_cutoff_hz"] for j in joints])
    f_d = np.array(c["per_joint_cutoff_hz"])
    seg = np.exp((1 - c["scale"]) * np.log(f_c) + c["scale"] * np.log(f_d))
    assert np.allclose(c["designed_cutoff_hz"], seg, rtol=1e-10, atol=0)
    for t in c["tried"]:            # every accepted factor is no worse; the reported one is the largest accepted
        if t["accepted"]:
            assert t["coupled_hinf_upper"] <= c["configured_hinf_upper"] * (1 + 1e-10) and t["scale"] <= c["scale"]
    for j, f in zip(joints, c["designed_cutoff_hz"]):
        if j["feasible"]:
            assert j["designed_cutoff_hz"] == pytest.approx(f, rel=1e-10) and j["designed"]["hinf_upper"] <= 0.95
    assert code == (0 if all(j["feasible"] for j in joints) else 1)
