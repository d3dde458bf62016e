"""The four configurations on the simulated arm, the ILC loop and its validation.

Claims checked against the analysis (ilc_analysis.dob.sampled_loop / lifted) or against
each other, never against numbers produced by the code under test alone.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from ctilc_runtime.experiment.run import plan_jobs, run_experiment, table1_markdown
from ctilc_runtime.experiment.jobs import Job, learning_laws, run_job, run_jobs
from ctilc_runtime.output.records import npz_bytes
from ctilc_runtime.experiment.runtime_config import RUNTIME_SCHEMA, load_runtime_config, run_settings
from ilc_analysis import paper
from ilc_analysis.config.schema import ANALYSIS_SCHEMA
from ilc_analysis.exceptions import ConfigError, ILCDiverged, InvalidParameter

SHORT = ["experiment.duration_s=2.0", "experiment.iterations=4"]


def _settings(*extra):
    return run_settings(load_runtime_config(overrides=list(SHORT) + list(extra)))


# --------------------------------------------------------------------- configuration
def test_defaults_join_the_analysis_and_runtime_sections():
    s = run_settings(load_runtime_config())
    assert set(ANALYSIS_SCHEMA) < set(RUNTIME_SCHEMA)
    assert s.iterations == 10 and s.trajectory.duration_s == 4.0 and s.dt_s == paper.SAMPLING_PERIOD_S
    # The controller the arm runs is the analysis's: paper gains and DOB cutoffs.
    assert [g.kp for g in s.controller.gains] == list(paper.KP)
    assert [d.cutoff_hz for d in s.controller.dob] == list(paper.DOB_CUTOFF_HZ)
    assert s.ilc_robust_cutoff_hz == paper.ROBUST_CUTOFF_HZ and s.ilc_learning == "derived"
    assert s.gear_ratios == paper.GEAR_RATIOS and s.mismatch.payload_mass_kg == 2.0


def test_overrides_reach_the_settings():
    s = _settings("robot.gear_ratios=vendor", "plant.delay_samples=2", "sensors.velocity_filter_hz=40",
                  "mismatch.link_mass_scale=[1, 1, 1, 1, 1, 0.5]")
    assert s.gear_ratios == paper.GEAR_RATIOS_VENDOR and s.controller.delay_samples == 2
    assert s.controller.velocity_filter_hz == 40.0 and s.mismatch.link_mass_scale[5] == 0.5


@pytest.mark.parametrize("override,match", [
    ("robot.timestep_s=0.0003", "robot.timestep_s: control_period_s: expected an integer multiple"),
    ("experiment.duration_s=2.0005", "^experiment.duration_s: expected an integer multiple of sampling.T_s"),
    ("experiment.iterations=1", r"experiment.iterations: expected an integer in \[2, 200\]"),
    ("experiment.divergence_ratio=1", r"experiment.divergence_ratio: expected a value in \(1, 1e\+06\]"),
    ("mismatch.armature_scale=[1, 1]", "mismatch.armature_scale: expected 6 values"),
    ("robot.payload=3", "robot.payload: unknown key"),
])
def test_bad_configuration_names_the_key(override, match):
    with pytest.raises(ConfigError, match=match):
        run_settings(load_runtime_config(overrides=[override]))


def test_learning_laws_use_the_paper_plants():
    s = _settings()
    ctrl, cmd = learning_laws(s, "control"), learning_laws(s, "command")
    # Relative degree 1 (G_bar) and 0 (Gr_bar) of the impulse-invariant plants (paper, Appendix).
    assert {law.k.advance for law in ctrl} == {1} and {law.k.advance for law in cmd} == {0}
    assert all(law.sign == -1.0 for law in ctrl + cmd)
    assert {law.k.advance for law in learning_laws(s, "control", variant="printed")} == {2}
    with pytest.raises(InvalidParameter, match="kind: expected 'control' or 'command'"):
        learning_laws(s, "both")


def test_npz_files_are_byte_deterministic():
    arrays = {"a": np.arange(5.0), "b": np.eye(2)}
    assert npz_bytes(arrays) == npz_bytes(dict(arrays))


# ------------------------------------------------------------------------ experiments
def test_dob_reduces_the_error_of_ct_on_every_joint():
    """Under the default mismatch (2 kg payload unknown to the model, 12 % light links,
    7 % light rotors, 25 % of the friction unmodelled) the DOB removes most of what CT leaves."""
    ct, dob = run_jobs(_settings(), [Job("CT", 1), Job("CT+DOB", 1)], workers=1)
    rms_ct, rms_dob = np.asarray(ct.rms_deg[0]), np.asarray(dob.rms_deg[0])
    assert np.all(rms_dob < 0.5 * rms_ct)
    assert np.all(np.asarray(dob.max_deg[0]) < np.asarray(ct.max_deg[0]))


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    return run_experiment(_settings(), out=out, workers=2, figures=False), out


def test_both_ilcs_converge_and_match_their_prediction(default_run):
    result, _ = default_run
    c = result.configurations
    base = np.asarray(c["CT+DOB"].rms_deg[0])
    for name in ("CT+DOB+Ctrl-ILC", "CT+DOB+Cmd-ILC"):
        v = c[name].validation
        assert all(v.passed), (name, v.to_dict())
        rms = np.asarray(c[name].rms_deg)
        assert rms.shape == (4, 6)
        assert np.all(rms[-1] < 0.9 * base)              # ILC removes repetitive error on every joint
        assert np.all(rms[1:] < base)                     # ... from the first learning step on
        # Plant inversion converges fast: the measured contraction is small (the paper: "in one iteration").
        assert max(j.contraction_measured for j in v.joints) < 0.5
        # The analysis certifies convergence of each joint's law on its sampled loop.
        assert all(j.hinf_siso < 1.0 for j in v.joints)


def test_ilc_trial_zero_is_ct_dob_and_results_are_on_disk(default_run):
    result, out = default_run
    c = result.configurations
    for name in ("CT+DOB+Ctrl-ILC", "CT+DOB+Cmd-ILC"):
        assert c[name].rms_deg[0] == c["CT+DOB"].trials_rms_deg[0]     # same seed, no ILC input: same run
    data = json.loads((out / "results.json").read_text())
    assert list(data["configurations"]) == list(paper.CONFIGURATIONS)
    with np.load(out / "ct_dob_cmd_ilc" / "trial_003.npz") as z:
        assert z["error_rad"].shape == (2001, 6) and z["ilc_input"].shape == (2001, 6)
    with np.load(out / "ct_dob_ctrl_ilc" / "trial_001.npz") as z:
        assert z["ilc_input"].shape == (2000, 6)                       # one sample of advance
    assert "| CT+DOB | RMS |" in (out / "table1.md").read_text()
    assert table1_markdown(result.table).startswith("Table 1 at iteration 3")


def test_friction_is_what_the_linear_prediction_leaves_out():
    """Without joint friction the coupled sampled-loop model predicts the arm almost exactly:
    the validation tolerances are spent on Coulomb friction alone (validation.py docstring)."""
    result = run_experiment(_settings("robot.friction_scale=0"), workers=2, figures=False)
    for name in ("CT+DOB+Ctrl-ILC", "CT+DOB+Cmd-ILC"):
        for j in result.configurations[name].validation.joints:
            # Measured 0.1-1.1e-2, 0.01-0.3 % and 0.3-1.4 %: integrator and quantization only.
            assert abs(j.contraction_measured - j.contraction_predicted) < 0.02
            assert abs(j.converged_rms_measured_deg - j.converged_rms_predicted_deg) < 0.01 * j.learned_rms_deg
            assert j.model_error_one_step < 0.02


def test_sign_flipped_learning_law_diverges_and_is_detected(tmp_path):
    s = _settings("ilc.learning=printed")
    res = run_job(s, Job("CT+DOB+Ctrl-ILC", 6), tmp_path)
    assert res.failure is not None and res.failure["type"] == "ILCDiverged"
    it = res.failure["iteration"]
    assert 1 <= it < 6 and 1 <= res.failure["joint"] <= 6 and res.failure["time_s"] is not None
    # The RMS of the blamed joint grew beyond 2x its best previous trial.
    rms = np.asarray(res.rms_deg)[:, res.failure["joint"] - 1]
    assert rms[it] > 2.0 * max(rms[:it].min(), rms[0])     # the noisy job's reference (jobs module docstring)
    # Every trial that completed is on disk, the diverged one included.
    files = sorted(p.name for p in (tmp_path / "ct_dob_ctrl_ilc").glob("trial_*.npz"))
    assert files == [f"trial_{j:03d}.npz" for j in range(it + 1)]
    with pytest.raises(ILCDiverged, match=r"CT\+DOB\+Ctrl-ILC: ILC diverged.*joint \d, iteration \d"):
        res.raise_failure()


def test_results_do_not_depend_on_the_number_of_workers(tmp_path):
    s = _settings("experiment.duration_s=1.0")
    jobs = [Job("CT", 1), Job("CT+DOB", 2), Job("CT+DOB+Cmd-ILC", 2)]
    one = run_jobs(s, jobs, out=tmp_path / "one", workers=1)
    two = run_jobs(s, jobs, out=tmp_path / "two", workers=2)
    for a, b in zip(one, two):
        assert a.rms_deg == b.rms_deg
    for sub in ("ct", "ct_dob", "ct_dob_cmd_ilc"):
        for f in (tmp_path / "one" / sub).rglob("*"):          # NPZ, progress and the trial logs (trials/)
            if f.is_file():
                rel = f.relative_to(tmp_path / "one")
                assert f.read_bytes() == (tmp_path / "two" / rel).read_bytes()


def test_plan_covers_every_configuration_and_the_contraction_runs():
    jobs = plan_jobs(_settings())
    assert {j.configuration for j in jobs} == set(paper.CONFIGURATIONS)
    assert sum(not j.noise for j in jobs) == 2 and all(j.n_trials == 3 for j in jobs if not j.noise)


def _record(rms_rows: list[list[float]], *, noise: bool = True):
    from ctilc_runtime.experiment.jobs import JobResult

    r = JobResult(Job("CT+DOB+Ctrl-ILC", len(rms_rows), noise=noise))
    r.rms_deg.extend(rms_rows)
    return r


def test_noise_floor_fluctuation_is_not_divergence_but_the_same_without_noise_is():
    """The UR5's default run (25 trials of 1 s, joint 5): the learned RMS wanders 0.0009-0.0023 deg around
    the 0.0017 deg of trial 0 (no learning): 2.6x its best trial, 1.3x trial 0.  With the non-repetitive
    disturbance that is a random draw, not divergence; a noise-free job has no such draws and 2.6x its best
    is growth."""
    from ctilc_runtime.experiment.jobs import _check_divergence

    e = np.zeros((10, 2))
    rows = [[1.0, 0.00174], [1.0, 0.00173], [1.0, 0.00089], [1.0, 0.00232]]
    _check_divergence(_record(rows), 2.0, 3, e, 1e-3)                   # no exception
    with pytest.raises(ILCDiverged, match=r"2.61 times the best previous 0.00089 deg"):
        _check_divergence(_record(rows, noise=False), 2.0, 3, e, 1e-3)


def test_geometric_growth_is_divergence_and_names_the_joint_that_grew():
    from ctilc_runtime.experiment.jobs import _check_divergence

    e = np.zeros((10, 2))
    e[7, 1] = 1.0
    rows = [[1.0, 0.5], [1.0, 0.1], [1.0, 0.3], [1.1, 1.2]]            # joint 2: 2.4x trial 0 (its reference)
    with pytest.raises(ILCDiverged, match=r"2.4 times the larger of the best previous and trial 0's 0.5 deg") \
            as info:
        _check_divergence(_record(rows), 2.0, 3, e, 1e-3)
    assert (info.value.joint, info.value.iteration, info.value.time_s) == (2, 3, pytest.approx(7e-3))
    rows[-1][1] = 0.9                                                   # 9x its best, 1.8x trial 0
    _check_divergence(_record(rows), 2.0, 3, e, 1e-3)
    rows[-1][0] = float("nan")                                          # not finite: diverged whatever the ratio
    with pytest.raises(ILCDiverged) as info:
        _check_divergence(_record(rows), 2.0, 3, e, 1e-3)
    assert info.value.joint == 1
