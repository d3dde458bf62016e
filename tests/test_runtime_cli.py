"""``ctilc run``: the JSON contract, exit codes 0 / 1 / 2, files, and the wall-time budget."""

from __future__ import annotations

import io
import json
import subprocess
import sys
import time

import numpy as np
import pytest

from ctilc_runtime.cli import main
from ilc_analysis import paper

SHORT = ["--iterations", "4", "--duration-s", "2"]


def run(argv: list[str]) -> tuple[int, str]:
    out = io.StringIO()
    code = main(["run", *argv], out=out)
    return code, out.getvalue()


@pytest.fixture(scope="module")
def json_run(tmp_path_factory):
    out_dir = tmp_path_factory.mktemp("cli")
    code, text = run(SHORT + ["--json", "--out", str(out_dir)])
    return code, json.loads(text), out_dir


def test_json_contract(json_run):
    code, data, _ = json_run
    assert code == 0 and data["passed"] is True
    configs = data["configurations"]
    assert list(configs) == list(paper.CONFIGURATIONS)
    for name, c in configs.items():
        n_iter = 4 if "ILC" in name else 1
        for key in ("rms_deg", "max_deg"):
            arr = np.asarray(c[key])
            assert arr.shape == (n_iter, 6) and np.all(np.isfinite(arr)) and np.all(arr > 0)
        assert np.all(np.asarray(c["max_deg"]) >= np.asarray(c["rms_deg"]))
        if "ILC" in name:
            v = c["validation"]
            for key in ("contraction_predicted", "contraction_measured"):
                assert len(v[key]) == 6 and all(isinstance(x, float) for x in v[key])
            assert len(v["passed"]) == 6 and all(isinstance(x, bool) for x in v["passed"])
        else:
            assert "validation" not in c


def test_out_directory_holds_trials_results_and_figures(json_run):
    _, data, out_dir = json_run
    on_disk = json.loads((out_dir / "results.json").read_text())
    assert on_disk["configurations"] == data["configurations"]      # printed = written (minus wall time)
    for name in ("fig7_rms_vs_iteration.png", "fig8_error_vs_time.png", "table1.png", "table1.md"):
        assert (out_dir / name).stat().st_size > 0
    progress = json.loads((out_dir / "ct_dob_ctrl_ilc" / "progress.json").read_text())
    assert progress["trials_completed"] == 4 and progress["rms_deg"] == data["configurations"]["CT+DOB+Ctrl-ILC"]["rms_deg"]
    assert len(list((out_dir / "ct_dob").glob("trial_*.npz"))) == 4        # the N no-ILC references


def test_text_output_shows_table_1_beside_the_paper():
    # 2 s: on a 1 s trial (mostly the 0.5 s ramps) joints 5-6 come out refuted/inconclusive at the 0.01 + 0.3 c band.
    code, text = run(["--iterations", "3", "--duration-s", "2"])
    assert code == 0
    assert "Table 1 at iteration 2" in text and "paper" in text
    assert f"{paper.TABLE1['CT']['rms_deg'][2]:8.4f}" in text           # the paper's CT RMS of joint 3
    assert text.rstrip().splitlines()[-1].startswith("verdict: all validations pass")


def test_failed_validation_exits_1():
    code, text = run(["--iterations", "3", "--duration-s", "1", "--json",
                      "--set", "validation.contraction_abs_tol=0", "--set", "validation.contraction_rel_tol=0"])
    data = json.loads(text)
    assert code == 1 and data["passed"] is False
    assert not all(data["configurations"]["CT+DOB+Ctrl-ILC"]["validation"]["passed"])


def test_printed_law_diverges_exit_1_naming_joint_and_iteration(capsys, tmp_path):
    code, _ = run(["--iterations", "6", "--duration-s", "1", "--set", "ilc.learning=printed", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 1
    assert "ILCDiverged" in err and "joint" in err and "iteration" in err and "t = " in err
    assert len(err.strip().splitlines()) == 1
    assert (tmp_path / "ct_dob_ctrl_ilc" / "trial_000.npz").exists()                 # completed trials kept
    # with --json the divergence is one JSON object on stdout too (second review: stdout was empty)
    code, text = run(["--iterations", "6", "--duration-s", "1", "--set", "ilc.learning=printed", "--json",
                      "--out", str(tmp_path)])
    d = json.loads(text)
    assert code == 1 and d["passed"] is False and d["error"]["type"] == "ILCDiverged"
    assert {"joint", "iteration", "time_s"} <= set(d["error"]) and "ILC diverged" in d["error"]["message"]


@pytest.mark.parametrize("argv,fragment", [
    (["--iterations", "-2"], "iterations: expected an integer in [2, 200], got -2"),
    (["--iterations", "0"], "iterations: expected an integer in [2, 200], got 0"),
    (["--iterations", "1"], "iterations: expected an integer in [2, 200], got 1"),
    (["--iterations", "201"], "iterations: expected an integer in [2, 200], got 201"),
    (["--iterations", "many"], "iterations: expected an integer"),
    (["--duration-s", "0"], "--duration-s: expected a finite number > 0"),
    (["--duration-s", "0.0005"], "experiment.duration_s: expected >= 2 trajectory.ramp_s = 1 s"),   # issue 27: keys
    (["--set", "pd.kp=-1"], "pd.kp[0]: expected a value in [1e-06, 1e+10], got -1"),
    (["--set", "nosuch.key=1"], "nosuch: unknown section"),
    (["--config", "/nonexistent/run.toml"], "--config: expected an existing TOML file"),
])
def test_bad_input_exits_2_with_one_line(argv, fragment, capsys):
    code, _ = run(argv)
    err = capsys.readouterr().err
    assert code == 2 and fragment in err and len(err.strip().splitlines()) == 1


@pytest.mark.slow
def test_four_iterations_of_two_seconds_finish_well_under_a_minute():
    """The contract's budget, end to end in a fresh process (imports, workers, validation, figures)."""
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "ctilc_runtime.cli", "run", *SHORT, "--json"],
                          capture_output=True, text=True)
    wall_s = time.perf_counter() - t0
    assert proc.returncode == 0, proc.stderr[-400:]
    # Measured 5-8 s on the shared 2-core machine; 30 s leaves room for a loaded CI box.
    assert wall_s < 30.0
