"""`ctilc analyze` contract, exit codes and the paper's default verdicts."""

import io
import json
import subprocess
import sys

import pytest

from ctilc_runtime.cli import main


@pytest.fixture(scope="module")
def paper_result():
    out = io.StringIO()
    code = main(["analyze", "--json"], out=out)
    return code, json.loads(out.getvalue())


def _exit_code(argv: list[str]) -> int:
    """``main``'s exit status, as ``sys.exit(main())`` gives it (argparse's own errors exit through SystemExit)."""
    try:
        return main(argv, out=io.StringIO())
    except SystemExit as exc:
        return int(exc.code)


def test_contract_six_joints(paper_result):
    """Every joint's verdicts hold on the paper's setup; the coupled arm converges but not monotonically: exit 0.

    With the default mismatch (2 kg payload unknown to the model, links 12 %
    light) W = M^-1 M0 couples joint 1 into joint 4 (W_41 ~ -0.8) and the
    coupled ||Q(I - zLP_W)||_inf exceeds 1: monotone convergence of the coupled
    arm is not certified.  ||E^j||_inf < 1 from j = 3 (control) / 4 (command)
    is: the arm converges, the error growing by at most ||E||_inf first (issue 24).
    """
    code, d = paper_result
    assert code == 0 and d["holds"] is True and d["require"] == "converges"
    assert all(j["holds"] for j in d["joints"])
    assert d["coupled_holds"] is False and d["coupled_converges"] is True
    assert all(d["coupled"][k]["hinf_lower"] > 1.0 for k in ("control", "command"))
    for kind, j0 in (("control", 3), ("command", 4)):
        c = d["coupled"][kind]
        assert c["converges"] and not c["monotone"] and c["monotone_from_trial"] == j0
        assert len(c["transient"]) == j0 and c["transient"][-1] < 1.0 <= min(c["transient"][:-1])
        assert c["peak_growth"] == c["transient"][0] and "monotone from trial" in c["sentence"]


def test_sampled_plant_is_not_the_nominal_one(paper_result):
    """The impulse-invariant model is exactly inverted (hinf ~ 0) but the
    sampled loop is not: Gr_bar's DC gain is 1 + T kd/2 (trapezoid error of
    impulse invariance), so command-based ILC contracts only by ~T kd / 2."""
    _, d = paper_result
    for j in d["joints"]:
        assert j["ilc"]["control"]["nominal"]["hinf"] < 1e-9
        assert j["ilc"]["command"]["sampled"]["hinf"] > 0.9 * (1e-3 * j["kd"] / 2) / (1 + 1e-3 * j["kd"] / 2)


def test_exact_model_decouples_and_every_verdict_holds():
    """Without mismatch W = I: the coupled operator is block-diagonal, its norm the largest per-joint one."""
    out = io.StringIO()
    code = main(["analyze", "--json", "--set", "mismatch.payload_mass_kg=0", "--set", "mismatch.link_mass_scale=1",
                 "--set", "mismatch.link_inertia_scale=1", "--set", "mismatch.armature_scale=1"], out=out)
    d = json.loads(out.getvalue())
    assert code == 0 and d["holds"] is True and d["coupled_holds"] is True
    for kind in ("control", "command"):
        worst = max(j["ilc"][kind]["sampled"]["hinf"] for j in d["joints"])
        # 1e-6: both are verified intervals of relative width <= 1e-6 around the same peak
        assert d["coupled"][kind]["hinf_upper"] == pytest.approx(worst, rel=1e-6)


def test_failing_condition_exits_1():
    out = io.StringIO()
    assert main(["analyze", "--json", "--set", "ilc.learning=printed"], out=out) == 1
    d = json.loads(out.getvalue())
    assert not d["joints"][0]["ilc"]["control"]["sampled"]["holds"]


def test_large_delay_and_heavy_arm_break_the_sampled_condition():
    out = io.StringIO()
    code = main(["analyze", "--json", "--set", "plant.delay_samples=2", "--set", "plant.inertia_ratio=2.5"], out=out)
    d = json.loads(out.getvalue())
    assert code == 1 and any(not j["holds"] for j in d["joints"])


@pytest.mark.parametrize("args,needle", [
    (["--set", "pd.kp=-1"], "pd.kp[0]: expected a value in [1e-06, 1e+10], got -1"),
    (["--set", "ilc.robust_cutoff_hz=600"], "ilc.robust_cutoff_hz[0]: expected below the Nyquist"),
    (["--config", "/tmp"], "--config: expected a TOML file, got the directory"),
    (["--set", "bogus"], "--set: expected SECTION.KEY=VALUE"),
])
def test_bad_input_exit_2(args, needle, capsys):
    code = _exit_code(["analyze", *args])                      # what the console script calls
    err = capsys.readouterr().err
    assert code == 2 and needle in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_bad_input_exit_2_as_a_process():
    proc = subprocess.run([sys.executable, "-m", "ctilc_runtime.cli", "analyze", "--set", "pd.kp=-1"],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "pd.kp[0]: expected a value in [1e-06, 1e+10], got -1" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_out_dir_writes_files(tmp_path):
    # --require monotone: the coupled arm must converge monotonically, which it does not (see above): exit 1
    assert main(["analyze", "--out", str(tmp_path), "--require", "monotone"], out=io.StringIO()) == 1
    assert (tmp_path / "analysis.json").exists() and (tmp_path / "analysis.md").exists()
    saved = json.loads((tmp_path / "analysis.json").read_text())
    assert saved["require"] == "monotone" and saved["holds"] is False and saved["coupled_converges"] is True
    assert "monotone from trial 3" in (tmp_path / "analysis.md").read_text()
    # The text names the lifted verdicts of every joint and type (review finding: they were JSON-only),
    # the same figures as the JSON's.
    data, md = json.loads((tmp_path / "analysis.json").read_text()), (tmp_path / "analysis.md").read_text()
    for j in data["joints"]:
        for kind, v in j["ilc"].items():
            lv = v["lifted"]
            row = (f"| {j['joint']} | {kind} | {lv['N']} | {lv['sigma_max_error_upper']:.4g} | "
                   f"{lv['sigma_max_input_upper']:.4g} | {lv['rho']:.3g} | {lv['monotone_error']} / ")
            assert row in md
    for name in ("ilc_condition.png", "robust_filters.png", "pole_zero.png"):
        assert (tmp_path / "figures" / name).read_bytes()[:4] == b"\x89PNG"


def test_unstable_sampled_loop_fails_the_ilc_condition():
    """kp = 1e6, kd = 2000 at T = 1 ms: the sampled PD + DOB loop is unstable (a pole at |z| ~ 1.26,
    checked independently below from the loop's A matrix), so no finite H-infinity norm exists."""
    import numpy as np
    from ilc_analysis.config.schema import load_config
    from ilc_analysis.analysis import joint_plants

    cfg = load_config(overrides=["pd.kp=1e6", "pd.kd=2000"])
    loop, _ = joint_plants(cfg, 0)
    assert np.max(np.abs(np.linalg.eigvals(loop.a))) > 1.0
    out = io.StringIO()
    assert main(["analyze", "--json", "--set", "pd.kp=1e6", "--set", "pd.kd=2000"], out=out) == 1
    sampled = json.loads(out.getvalue())["joints"][0]["ilc"]["control"]["sampled"]
    assert sampled["holds"] is False and sampled["hinf"] is None and "not stable" in sampled["reason"]


def test_non_invertible_nominal_plant_is_a_failed_verdict_not_bad_input():
    out = io.StringIO()
    assert main(["analyze", "--json", "--set", "pd.kp=1e6", "--set", "pd.kd=10"], out=out) == 1
    j = json.loads(out.getvalue())["joints"][0]
    assert j["lemma"]["passes"] is False and j["ilc"]["command"]["nominal"]["holds"] is False


def test_out_on_a_file_is_bad_input(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    proc = subprocess.run([sys.executable, "-m", "ctilc_runtime.cli", "analyze", "--out", str(f)],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "expected a usable path" in proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_every_verdict_has_its_reason_plant_and_an_upper_end_above_its_evaluations(paper_result):
    """Review findings: `reason` was missing on holding verdicts, `nominal` had no plant label, and the near-zero
    nominal norms (E = 0 in exact arithmetic) had grid evaluations above their verified upper end."""
    _, d = paper_result
    for j in d["joints"]:
        for kind in ("control", "command"):
            for which in ("nominal", "sampled"):
                v = j["ilc"][kind][which]
                assert v["reason"] and v["plant"].startswith(which)
                assert v["grid_hinf"] <= v["hinf_upper"] and v["hinf_lower"] <= v["hinf_upper"]
