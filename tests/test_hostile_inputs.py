"""Hostile inputs across every subcommand: exit 2, one stderr line naming the key or flag, bounded time/memory.

Each case runs in-process through :func:`ctilc_runtime.cli.main` (stderr
captured); a handful also run as real subprocesses under an address-space
limit (RLIMIT_AS), which proves the bound is refused before any large
allocation.  Reference: the stated bounds of ``ilc_analysis.limits`` and
the README's table; nothing here is computed by the code under test.
"""

from __future__ import annotations

import io
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ctilc_runtime.cli import main

ROOT = Path(__file__).resolve().parents[1]


def _spec(tmp: Path, name: str, text: str) -> str:
    path = tmp / name
    path.write_text(text, encoding="utf-8")
    return str(path)


def _files(tmp: Path) -> dict[str, str]:
    """Hostile files: binary, NUL bytes, oversized and over-budget sweep specs."""
    binary = tmp / "binary.toml"
    binary.write_bytes(bytes(range(256)) * 4)
    nul = tmp / "nul.toml"
    nul.write_bytes(b"[pd]\nkp = 1.0\x00\n")
    big = tmp / "big.toml"
    big.write_bytes(b"# " + b"x" * 1_100_000 + b"\n")
    foreign = tmp / "foreign"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine\n")
    return {
        "BIN": str(binary), "NUL": str(nul), "BIG": str(big), "FOREIGN": str(foreign),
        "SWEEP_1E6": _spec(tmp, "s1.toml", "[sweep]\nkind = \"grid\"\n[sweep.grid]\n"
                           "zeta = {min = 0.1, max = 1.0, n = 1000}\nwn_T = {min = 0.01, max = 1.0, n = 1000}\n"),
        "SWEEP_RANDOM_1E6": _spec(tmp, "s2.toml", "[sweep]\nkind = \"random\"\nsamples = 1000000\n"
                                  "[sweep.ranges]\nzeta = [0.5, 1.0]\n"),
        "SWEEP_KP": _spec(tmp, "s3.toml", "[sweep]\nkind = \"grid\"\n[sweep.grid]\nkp = [3600.0, 1e308]\n"),
        "SWEEP_NYQ": _spec(tmp, "s4.toml", "[sweep]\nkind = \"grid\"\n[sweep.grid]\ndob_cutoff_hz = [10.0, 600.0]\n"),
        "SWEEP_T": _spec(tmp, "s5.toml", "[sweep]\nkind = \"grid\"\n[sweep.grid]\nT_s = [1e-320]\n"),
        "SWEEP_WN": _spec(tmp, "s6.toml", "[sweep]\nkind = \"grid\"\n[sweep.grid]\n"
                          "wn_T = [0.1, 50.0]\nT_s = [1e-6, 1e-3]\n"),
        # campaign specs (issue 15): a knob that is no runtime key, and more points than the bound
        "CAMPAIGN_KNOB": _spec(tmp, "c1.toml", "[campaign]\n[campaign.knobs]\n\"pd.kp\" = {uniform = [1.0, 2.0]}\n"),
        "CAMPAIGN_1E6": _spec(tmp, "c2.toml", "[campaign]\npoints = 1000000\n[campaign.knobs]\n"
                              "\"robot.friction_scale\" = {uniform = [0.5, 2.0]}\n"),
        "CAMPAIGN_VALUE": _spec(tmp, "c3.toml", "[campaign]\n[campaign.knobs]\n"
                                "\"mismatch.payload_mass_kg\" = {uniform = [0.0, 1e30]}\n"),
        # own-arm inputs (issue 12): a prismatic and a branching URDF, a malformed and an out-of-range trajectory
        # a prismatic joint inside the chain (a distal one is locked by robot.lock_joints = "auto", issue 25)
        "PRISMATIC": _spec(tmp, "prism.urdf", _urdf([("j1", "base", "l1", "revolute"), ("s", "l1", "l2", "prismatic"),
                                                     ("j3", "l2", "l3", "revolute")])),
        "TREE": _spec(tmp, "tree.urdf", _urdf([("j1", "base", "l1", "revolute"), ("j2", "base", "l2", "revolute")])),
        "BAD_CSV": _spec(tmp, "bad.csv", "t_s,q_1,q_2,q_3,q_4,q_5,q_6\n0,0,0,0,0,0,0\n0.001,0,0,x,0,0,0\n"),
        "FAR_CSV": _spec(tmp, "far.csv", "t_s,q_1,q_2,q_3,q_4,q_5,q_6\n"
                         + "".join(f"{k / 1000:.3f},0,0,0,0,{k / 100.0:.4f},0\n" for k in range(2001))),
    }


_LINK = '<link name="{0}"><inertial><origin xyz="0 0 0.1"/><mass value="1"/>' \
        '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>'


def _urdf(joints: list[tuple[str, str, str, str]]) -> str:
    links = {"base"} | {c for _, _, c, _ in joints}
    js = "".join(f'<joint name="{n}" type="{k}"><parent link="{a}"/><child link="{c}"/><origin xyz="0 0 0.2"/>'
                 f'<axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint>'
                 for n, a, c, k in joints)
    return f'<robot name="t">{"".join(_LINK.format(n) for n in sorted(links))}{js}</robot>'



#: (argv, text the single stderr line must contain).  Placeholders in CAPS are files of _files().
CASES: list[tuple[list[str], str]] = [
    # design
    (["design", "--robot", "PRISMATIC"], "expected revolute joints only"),
    (["design", "--robot", "ur5", "--set", "dob.cutoff_hz=[10, 10]"], "dob.cutoff_hz: expected 6 values"),
    # lemma
    (["lemma", "--out", ""], "--out: expected a folder path"),
    (["lemma", "--bogus"], "--bogus"),
    (["lemma", "extra"], "extra"),
    (["lemma", "--progress=yes"], "--progress"),           # a flag pair, not a value
    (["lemma", "--no-progress", "--bogus"], "--bogus"),
    # check
    (["check", "--kp", "3600", "--kd", "120", "--T", "1e-320"], "T: expected"),
    (["check", "--kp", "1e308", "--kd", "120", "--T", "1e-3"], "kp"),
    (["check", "--kp", "abc", "--kd", "120", "--T", "1e-3"], "--kp"),
    (["check", "--kp", "nan", "--kd", "1", "--T", "1e-3"], "kp: expected a finite number"),
    (["check", "--kp", "-1", "--kd", "120", "--T", "1e-3"], "kp: expected"),
    (["check", "--kp", "1e11", "--kd", "120", "--T", "1e-3"], "kp: expected a value in [1e-06, 1e+10] 1/s^2"),
    (["check", "--kp", "3600", "--kd", "2e5", "--T", "1e-3"], "kd: expected a value in [1e-06, 100000] 1/s"),
    (["check", "--kp", "3600", "--kd", "120", "--T", "2"], "T: expected a value in [1e-06, 1] s"),
    (["check", "--kp", "3600", "--kd", "120", "--T", "1e-7"], "T: expected a value in [1e-06, 1] s"),
    # region
    (["region", "--n-zeta", "1"], "--n-zeta"),
    (["region", "--n-wnT", "100000000"], "--n-wnT"),
    (["region", "--n-zeta", "x"], "--n-zeta"),
    (["region", "--out", ""], "--out: expected a folder path"),
    # dob
    (["dob", "--order", "2", "--cutoff-hz", "10", "--kp", "1e308", "--kd", "120"], "kp: expected a value in"),
    (["dob", "--order", "2", "--cutoff-hz", "10", "--T", "1e-320"], "T: expected 0 or a normal number"),
    (["dob", "--order", "99", "--cutoff-hz", "10"], "order: expected an integer in [1, 10]"),
    (["dob", "--order", "2.5", "--cutoff-hz", "10"], "order: expected an integer"),
    (["dob", "--order", "2", "--cutoff-hz", "600"], "--cutoff-hz: expected a value below"),
    (["dob", "--order", "2", "--cutoff-hz", "1e-320"], "--cutoff-hz: expected 0 or a normal"),
    (["dob", "--order", "2", "--cutoff-hz", "1e-9"], "--cutoff-hz: expected at least"),
    (["dob", "--order", "2", "--cutoff-hz", "10", "--kd", "1e300", "--kp", "3600"], "kd: expected a value in"),
    (["dob", "--order", "2", "--cutoff-hz", "10", "--T", "10"], "T: expected a value in"),
    (["dob", "--max-cutoff", "--delay-samples", "1000000000"], "--delay-samples: expected an integer"),
    (["dob", "--max-cutoff", "--alpha-min", "-1"], "--alpha-min: expected a value"),
    (["dob", "--max-cutoff", "--alpha-max", "1e308"], "--alpha-max: expected a value in"),
    # audit
    (["audit", "--out", ""], "--out: expected a folder path"),
    (["audit", "--bogus"], "--bogus"),
    # analyze
    (["analyze", "--set", "pd.kp=1e-320"], "pd.kp[0]: expected 0 or a normal number"),
    (["analyze", "--set", "pd.kp=1e308"], "pd.kp[0]: expected a value in"),
    (["analyze", "--set", "sampling.T_s=1e-320"], "sampling.T_s"),
    (["analyze", "--set", "sampling.T_s=1e-9"], "sampling.T_s: expected a value in"),
    (["analyze", "--set", "dob.cutoff_hz=1e-320"], "dob.cutoff_hz[0]"),
    (["analyze", "--set", "ilc.robust_cutoff_hz=1e-9"], "ilc.robust_cutoff_hz[0]: expected at least"),
    (["analyze", "--set", "dob.order=1000"], "dob.order: expected a value in"),
    (["analyze", "--set", "plant.inertia_ratio=1e9"], "plant.inertia_ratio[0]"),
    (["analyze", "--set", "pd.kd=inf"], "pd.kd[0]: expected a finite number"),
    # issue 13: every law on the arm; its keys are named when missing or out of range
    (["analyze", "--set", "ilc.law=gradient"], "ilc.beta: expected a value per joint for ilc.law = 'gradient'"),
    (["analyze", "--set", "ilc.law=gradient", "--set", "ilc.beta=-1"], "ilc.beta[0]: expected a value in (0, "),
    (["analyze", "--set", "ilc.law=norm-optimal"], "ilc.w_dv: expected a value per joint"),
    (["analyze", "--set", "ilc.w_dv=0"], "ilc.w_dv[0]: expected a value in (0, "),
    (["analyze", "--set", "ilc.w_v_command=-1"], "ilc.w_v_command[0]: expected a value in [0, "),
    (["analyze", "--set", "ilc.law=lti", "--set", "ilc.l_den=[1.0]"], "ilc.l_num: expected a value"),
    # review findings: a zero learning gain (NaN validation before) and the key named once, not "ilc.ilc."
    (["analyze", "--set", "ilc.law=p", "--set", "ilc.gain=0"], "ilc.gain[0]: expected a non-zero value"),
    (["analyze", "--set", "ilc.law=p", "--set", "ilc.gain=1", "--set", "ilc.gain_command=0"],
     "ilc.gain_command[0]: expected a non-zero value"),
    (["analyze", "--set", "ilc.law=lti", "--set", "ilc.l_num=[1.0]"], "error: ilc.l_den: expected a value"),
    (["analyze", "--set", "ilc.law=lti", "--set", "ilc.l_num=[1.0, 2.0]", "--set", "ilc.l_den=[1.0]"],
     "ilc.l_num: expected a proper transfer function"),
    (["analyze", "--set", "ilc.law=lti", "--set", "ilc.l_num=[1.0]", "--set", "ilc.l_den=[0.0]"],
     "ilc.l_den: expected a non-zero denominator"),
    (["analyze", "--set", "ilc.l_num=[1e300]"], "ilc.l_num[0]: expected a value in"),
    (["analyze", "--set", "ilc.law=newton"], "ilc.law: expected one of"),
    (["run", "--set", "ilc.law=norm_optimal", "--duration-s", "1", "--iterations", "2"],
     "ilc.w_dv: expected a value per joint"),
    (["run", "--set", "ilc.law=pd", "--set", "ilc.gain=1.0", "--duration-s", "1", "--iterations", "2"],
     "ilc.gain_d: expected a value per joint"),
    (["analyze", "--config", "BIN"], "--config: expected a UTF-8 text file"),
    (["analyze", "--config", "NUL"], "--config"),
    (["analyze", "--config", "BIG"], "--config: expected a TOML file of at most"),
    (["analyze", "--out", ""], "--out: expected a folder path"),
    (["analyze", "--out", "FOREIGN"], "--out: expected an empty folder or one ctilc wrote"),
    # reproduce
    (["reproduce", "--set", "experiment.duration_s=1e6"], "experiment.duration_s: expected a value in (0, 600] s"),
    (["reproduce", "--set", "experiment.iterations=100000"], "experiment.iterations"),
    (["reproduce", "--set", "experiment.duration_s=500", "--out", "FOREIGN/../r"], "physics steps"),
    (["reproduce", "--out", ""], "--out: expected a folder path"),
    (["reproduce", "--out", "FOREIGN"], "--out: expected an empty folder or one ctilc wrote"),
    (["reproduce", "--config", "BIN"], "--config: expected a UTF-8 text file"),
    # sweep
    (["sweep", "--spec", "BIN"], "--spec: expected a UTF-8 text file"),
    (["sweep", "--spec", "SWEEP_1E6"], "sweep.grid: expected at most"),
    (["sweep", "--spec", "SWEEP_RANDOM_1E6"], "sweep.samples"),
    (["sweep", "--spec", "SWEEP_KP"], "sweep.grid.kp[1]"),
    (["sweep", "--spec", "SWEEP_NYQ"], "sweep.grid.dob_cutoff_hz: expected below the Nyquist"),
    (["sweep", "--spec", "SWEEP_T"], "sweep.grid.T_s[0]"),
    (["sweep", "--spec", "SWEEP_WN"], "sweep.grid.wn_T: expected kp in"),
    (["sweep", "--spec", ""], "--spec"),
    (["sweep", "--spec", str(ROOT / "examples" / "sweep_paper.toml"), "--workers", "100000"],
     "workers: expected an integer in [0, 64]"),
    # ilc (SISO law verdicts)
    (["ilc", "--plant-num", "0.1", "--plant-den", "1,-0.9", "--dt", "1e-3", "--law", "p", "--trial-samples", "100"],
     "--gain: expected a learning gain"),
    (["ilc", "--plant-num", "0.1", "--plant-den", "1,-0.9", "--dt", "1e-320", "--law", "p", "--gain", "1",
      "--trial-samples", "100"], "--dt: expected 0 or a normal number"),
    (["ilc", "--plant-num", "0.1", "--plant-den", "1,-0.9", "--dt", "1e-3", "--law", "p", "--gain", "1",
      "--trial-samples", "100000000"], "--trial-samples: expected an integer in [2, 100000]"),
    (["ilc", "--plant-num", "0.1,x", "--plant-den", "1,-0.9", "--dt", "1e-3", "--law", "p", "--gain", "1",
      "--trial-samples", "100"], "--plant-num: expected a real number"),
    (["ilc", "--plant-num", "1,2,3", "--plant-den", "1,-0.9", "--dt", "1e-3", "--law", "p", "--gain", "1",
      "--trial-samples", "100"], "--plant-num: expected a proper transfer function"),
    (["ilc", "--plant-num", "0.1", "--plant-den", "1,-0.9", "--dt", "1e-3", "--law", "p", "--gain=-0",
      "--trial-samples", "50"], "--gain: expected a non-zero learning gain, got 0"),
    (["ilc", "--plant-num", "1e20", "--plant-den", "1,-0.9", "--dt", "1e-3", "--law", "inversion",
      "--trial-samples", "50"], "--plant-num: expected coefficients of magnitude <= 1e+12"),
    (["ilc", "--plant-num", "0.1", "--plant-den", "1,-0.9", "--dt", "1e-3", "--law", "lti", "--l-num", "1",
      "--l-den", "0,1", "--trial-samples", "50"], "--l-den: expected a non-zero leading coefficient"),
    (["ilc", "--plant-num", "0.1", "--plant-den", "1,-0.9", "--dt", "1e-3", "--law", "inversion", "--gain", "2",
      "--trial-samples", "50"], "--gain: expected only with --law p or pd or lti or gradient"),
    (["ilc", "--plant-num", "0.1", "--plant-den", "1,-0.9", "--dt", "1e-3", "--law", "lti", "--l-num",
      ",".join(["0.01"] * 65), "--l-den", "1", "--trial-samples", "100"], "--l-num: expected at most 64 coefficients"),
    (["ilc", "--plant-num", "0.1", "--plant-den", "1,-0.9", "--dt", "1e-3", "--law", "q-type", "--trial-samples",
      "100"], "--law: expected one of"),
    (["ilc", "--plant-num", "0.1", "--plant-den", "1,-0.9", "--dt", "1e-3", "--law", "p", "--gain", "1",
      "--q-order", "2", "--q-cutoff-hz", "600", "--trial-samples", "100"], "--q-cutoff-hz: expected below the Nyquist frequency 500 Hz, got 600"),
    (["ilc", "--plant-num", "0.1", "--plant-den", "1,-0.9", "--dt", "1e-3", "--law", "p", "--gain", "1",
      "--q-order", "99", "--q-cutoff-hz", "10", "--trial-samples", "100"], "--q-order: expected an integer in [1, 10]"),
    (["ilc", "--plant-num", "0.1", "--plant-den", "1,-0.9", "--dt", "1e-3", "--law", "norm-optimal",
      "--weights", "1,0,0", "--trial-samples", "100"], "--weights: expected w_dv in (0"),
    (["ilc", "--plant-num", "0.1", "--plant-den", "1,-0.9", "--dt", "1e-3", "--law", "gradient", "--gain", "-1",
      "--trial-samples", "100"], "--gain: expected a step size beta > 0"),
    (["ilc", "--plant-num", "0.1", "--plant-den", "1,-0.9", "--dt", "1e-3", "--law", "lti", "--l-num", "1",
      "--trial-samples", "100"], "--l-num/--l-den: expected both"),
    (["ilc", "--plant-num", "1,-1.5", "--plant-den", "1,-0.9,0", "--dt", "1e-3", "--law", "inversion",
      "--trial-samples", "100"], "plant_nominal: expected a minimum-phase plant"),
    (["ilc", "--plant-num", "0.1", "--plant-den", "1,-0.9", "--dt", "1e-3", "--law", "p", "--gain", "1",
      "--advance", "1000", "--trial-samples", "100"], "--advance: expected an integer in [0, 50]"),
    # campaign
    (["campaign", "--spec", "CAMPAIGN_KNOB", "--out", "FOREIGN/../c1"], "campaign.knobs.pd.kp: expected a runtime knob"),
    (["campaign", "--spec", "CAMPAIGN_1E6", "--out", "FOREIGN/../c2"], "campaign.points: expected at most 5000 points"),
    (["campaign", "--spec", "CAMPAIGN_VALUE", "--out", "FOREIGN/../c3"],
     "campaign.knobs.mismatch.payload_mass_kg: value 1e+30 refused by the configuration"),
    (["campaign", "--spec", "BIN", "--out", "FOREIGN/../c4"], "--spec: expected a UTF-8 text file"),
    (["campaign", "--spec", str(ROOT / "examples" / "campaign_paper.toml"), "--out", "FOREIGN/../c5",
      "--workers", "100000"], "workers: expected an integer in [0, 64]"),
    # design-q (issue 13, robust-filter design)
    (["design-q", "--type", "both-ish"], "--type: expected control, command or both, got 'both-ish'"),
    (["design-q", "--margin", "1.5"], "--margin: expected a number in [0, 1), got '1.5'"),
    (["design-q", "--margin", "nan"], "--margin"),
    (["design-q", "--iterations", "1"], "--iterations: expected an integer >= 2"),
    (["design-q", "--duration", "-1"], "--duration"),
    (["design-q", "--duration", "1e6"], "experiment.duration_s: expected a value in (0, 600] s"),
    (["design-q", "--set", "ilc.robust_cutoff_hz=600"], "ilc.robust_cutoff_hz"),
    (["design-q", "--robot", "PRISMATIC"], "expected revolute joints only"),
    (["design-q", "--coupled=yes"], "argument --coupled: ignored explicit argument 'yes'"),
    (["design-q", "--coupled", "--margin", "-0.1"], "--margin: expected a number in [0, 1), got '-0.1'"),
    # run
    (["run", "--duration-s", "1e6"], "experiment.duration_s: expected a value in (0, 600] s"),
    (["run", "--robot", "PRISMATIC"], "expected revolute joints only, got slide joint 's'"),
    (["run", "--robot", "TREE"], "expected a serial chain"),
    (["run", "--robot", "/nonexistent/arm.urdf"], "robot.model: expected an existing"),
    (["run", "--robot", "panda", "--set", "pd.kp=[1, 2, 3, 4, 5, 6]"], "pd.kp: expected 7 values (one per joint of panda)"),
    (["run", "--trajectory", "BAD_CSV"], "bad.csv: row 3, column q_3: expected a number, got 'x'"),
    (["run", "--trajectory", "FAR_CSV"], "trajectory: joint 5 (joint_5) at t ="),
    (["run", "--trajectory", ""], "--trajectory: expected a CSV"),
    (["run", "--duration-s", "1e308"], "experiment.duration_s"),
    (["run", "--set", "sensors.encoder_bits=100000"], "sensors.encoder_bits: expected a value in"),
    (["run", "--set", "robot.timestep_s=1e-9"], "robot.timestep_s: expected a value in"),
    (["run", "--set", "robot.timestep_s=1e-6"], "robot.timestep_s: expected a value in [sampling.T_s / 100"),
    (["run", "--set", "experiment.settle_s=1e9"], "experiment.settle_s"),
    (["run", "--set", "experiment.duration_s=500"], "physics steps in total (the budget), got an estimated"),
    (["run", "--set", "experiment.workers=1000"], "experiment.workers"),
    (["run", "--set", "trajectory.q0_deg=1e308"], "trajectory.q0_deg[0]"),
    (["run", "--set", "mismatch.payload_mass_kg=1e30"], "mismatch.payload_mass_kg"),
    (["run", "--set", "disturbance.repetitive_f1_hz=1e5"], "disturbance.repetitive_f1_hz: expected below the Nyquist"),
    (["run", "--set", "sensors.velocity_filter_hz=1e-320"], "sensors.velocity_filter_hz"),
    (["run", "--out", ""], "--out: expected a folder path"),
    # learn (broken logs: tests/test_trial_logs.py names file, column and row)
    (["learn", "--trials", "FOREIGN", "--out", "FOREIGN/../next.csv"], "--trials: expected a trial-log folder with meta"),
    (["learn", "--out", "FOREIGN/../next.csv"], "--trials"),
    (["learn", "--trials", "BIN", "--out", "FOREIGN/../next.csv"], "--trials: expected a trial-log folder"),
    # validate
    (["validate", "--trials", "FOREIGN"], "or a ctilc run folder with */trials/meta.toml"),
    (["validate", "--trials", "BIN"], "--trials: expected a trial-log folder"),
    (["validate", "--trials", "FOREIGN", "--out", ""], "--out: expected a folder path"),
    # import-bag
    (["import-bag", "FOREIGN/../no_bag", "--ilc-input", "/v", "--trial-marker", "/m", "--kind", "control", "--dt-s",
      "0.001", "--out", "FOREIGN/../imported"], "BAG: expected a ROS 2 bag"),
    (["import-bag", "FOREIGN/../no_bag", "--ilc-input", "/v", "--trial-marker", "/m", "--kind", "both", "--dt-s",
      "0.001", "--out", "FOREIGN/../imported"], "--kind: expected 'control' or 'command'"),
    (["import-bag", "FOREIGN/../no_bag", "--ilc-input", "/v", "--trial-marker", "/m", "--kind", "control", "--dt-s",
      "1e-320", "--out", "FOREIGN/../imported"], "--dt-s: expected 0 or a normal"),
]


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    return _files(tmp_path_factory.mktemp("hostile"))


def _argv(argv: list[str], files: dict[str, str]) -> list[str]:
    out = []
    for a in argv:
        for key, path in files.items():
            if a == key or a.startswith(key + "/"):
                a = path + a[len(key):]
        out.append(a)
    return out


def test_the_table_covers_every_subcommand() -> None:
    from ctilc_runtime.cli import COMMANDS

    counts = {c: sum(a[0] == c for a, _ in CASES) for c in COMMANDS}
    assert len(CASES) >= 40 and all(n >= 2 for n in counts.values()), counts


@pytest.mark.parametrize("argv,needle", CASES, ids=[" ".join(a)[:60] for a, _ in CASES])
def test_hostile_input_exits_2_with_one_line(argv: list[str], needle: str, files: dict[str, str],
                                             capsys: pytest.CaptureFixture[str]) -> None:
    t0 = time.perf_counter()
    try:
        code = main(_argv(argv, files), out=io.StringIO())
    except SystemExit as exc:                    # argparse errors exit from parse_args
        code = exc.code
    wall_s = time.perf_counter() - t0
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and err.endswith("\n"), err
    assert needle in err and "Traceback" not in err and "Warning" not in err, err
    assert wall_s < 10.0                          # refused before any real work


def test_a_foreign_folder_is_left_untouched(files: dict[str, str]) -> None:
    assert sorted(os.listdir(files["FOREIGN"])) == ["notes.txt"]


#: Run as real processes under a 2 GB address-space limit: the bound is refused before any allocation.
SUBPROCESS_CASES = [
    (["run", "--duration-s", "1e6"], "experiment.duration_s"),
    (["run", "--set", "robot.timestep_s=1e-9"], "robot.timestep_s"),
    (["dob", "--order", "2", "--cutoff-hz", "10", "--kp", "1e308", "--kd", "120"], "kp"),
    (["sweep", "--spec", "SWEEP_1E6"], "sweep.grid"),
    (["sweep", "--spec", "BIN"], "--spec"),
]


def _limit_memory() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (2 * 1024 ** 3, 2 * 1024 ** 3))


@pytest.mark.parametrize("argv,needle", SUBPROCESS_CASES, ids=[" ".join(a)[:40] for a, _ in SUBPROCESS_CASES])
def test_hostile_input_as_a_process(argv: list[str], needle: str, files: dict[str, str], tmp_path: Path) -> None:
    env = dict(os.environ, PYTHONPATH=str(ROOT), OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    proc = subprocess.run([sys.executable, "-m", "ctilc_runtime.cli", *_argv(argv, files)], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=60, preexec_fn=_limit_memory)
    assert proc.returncode == 2, proc.stderr
    assert len(proc.stderr.splitlines()) == 1 and needle in proc.stderr and "Traceback" not in proc.stderr
    assert os.listdir(tmp_path) == []             # nothing written into the working folder (no MUJOCO_LOG.TXT)


def test_an_unstable_sampled_dob_loop_is_a_failing_verdict(capsys: pytest.CaptureFixture[str]) -> None:
    """Tustin Q_DOB at 490 Hz (just below Nyquist) with kp = 3600, kd = 120 at T = 1 ms: exit 1, not 0."""
    out = io.StringIO()
    code = main(["dob", "--order", "2", "--cutoff-hz", "490", "--kp", "3600", "--kd", "120", "--json"], out=out)
    import json

    data = json.loads(out.getvalue())
    # The verdict against the listed poles (numpy modulus): a pair lies outside the unit circle.
    radius = max(abs(complex(re, im)) for re, im in data["sampled_loop"]["poles"])
    assert radius > 1.0 and data["sampled_loop"]["stable"] is False and code == 1
    assert main(["dob", "--order", "2", "--cutoff-hz", "15", "--kp", "3600", "--kd", "120"], out=io.StringIO()) == 0


def test_messages_name_the_flag_the_user_passed() -> None:
    """A Python argument name becomes the flag only when the user passed that flag (review finding)."""
    from ctilc_runtime.cli import _as_flag

    flags = {"delay_samples": "--delay-samples", "kp": "--kp"}
    msg = "delay_samples: expected an integer in [0, 50], got 99"
    assert _as_flag(msg, flags, ["dob", "--delay-samples", "99"]) == "--delay-samples" + msg[len("delay_samples"):]
    assert _as_flag(msg, flags, ["dob", "--delay-samples=99"]).startswith("--delay-samples: ")
    assert _as_flag(msg, flags, ["dob"]).startswith("--delay-samples: ")   # no --set: only the flag gives it
    with_set = {**flags, "overrides": "--set"}
    assert _as_flag(msg, with_set, ["run"]) == msg                    # --set exists, flag not passed: unchanged
    assert _as_flag(msg, with_set, ["run", "--delay-samples", "3"]).startswith("--delay-samples: ")
    assert _as_flag("pd.kp[0]: expected", flags, ["--kp", "1"]) == "pd.kp[0]: expected"   # a configuration key
    assert _as_flag("no colon here", flags, ["--kp", "1"]) == "no colon here"
