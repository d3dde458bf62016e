"""Trial-log format v1, ``ctilc learn`` and ``ctilc validate`` (issue 14).

References: the run's own results.json and in-memory inputs (what the arm applied), and for the
identification a known linear plant discretized by scipy (``cont2discrete``, ZOH) whose response comes
from ``scipy.signal.freqz`` -- never from the code under test.
"""

from __future__ import annotations

import io
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import scipy.signal as sig

from ctilc_runtime.cli import main
from ctilc_runtime.experiment import trial_log
from ctilc_runtime.experiment.runtime_config import load_runtime_config, run_settings
from ctilc_runtime.experiment.identify import identify_frf, trial_differences
from ctilc_runtime.experiment.jobs import learning_laws
from ctilc_runtime.experiment.validate_logs import validate_set
from ilc_analysis import paper
from ilc_analysis.exceptions import InvalidParameter

ILC_SETS = ("ct_dob_ctrl_ilc", "ct_dob_cmd_ilc")


def cli(argv: list[str]) -> tuple[int, str]:
    out = io.StringIO()
    return main(argv, out=out), out.getvalue()


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("run")
    code, text = cli(["run", "--iterations", "4", "--duration-s", "2", "--json", "--out", str(out)])
    assert code == 0, text[-500:]
    return out, json.loads(text)


@pytest.fixture(scope="module")
def validated(run_dir, tmp_path_factory) -> tuple[int, dict, Path]:
    out_dir = tmp_path_factory.mktemp("val")
    code, text = cli(["validate", "--trials", str(run_dir[0]), "--json", "--out", str(out_dir)])
    return code, json.loads(text), out_dir


# --------------------------------------------------------------------------- format


def _tiny_set(folder: Path, *, kind: str = "control", n: int = 50, trials: int = 3, seed: int = 0) -> dict:
    rng = np.random.default_rng(seed)
    joints = ["a", "b"]
    t = np.arange(n) * 1e-3
    data = [{"q_d": rng.standard_normal((n, 2)), "q": rng.standard_normal((n, 2)), "v": rng.standard_normal((n, 2)),
             "tau": rng.standard_normal((n, 2))} for _ in range(trials)]
    trial_log.write_meta(folder, dt_s=1e-3, joints=joints, kind=kind, with_tau=True)
    for k, d in enumerate(data):
        trial_log.write_trial_csv(folder / f"trial_{k:03d}.csv", t_s=t, joints=joints, q_d_rad=d["q_d"], q_rad=d["q"],
                                  v=d["v"], tau_nm=d["tau"])
    return {"t": t, "data": data}


def test_written_trials_read_back_bit_for_bit(tmp_path: Path) -> None:
    ref = _tiny_set(tmp_path)
    ts = trial_log.read_trial_set(tmp_path)
    assert ts.joints == ("a", "b") and ts.kind == "control" and ts.v_unit == "rad/s^2" and len(ts.trials) == 3
    for tr, d in zip(ts.trials, ref["data"]):
        assert np.array_equal(tr.t_s, ref["t"]) and np.array_equal(tr.q_d_rad, d["q_d"])
        assert np.array_equal(tr.q_rad, d["q"]) and np.array_equal(tr.v, d["v"]) and np.array_equal(tr.tau_nm, d["tau"])
        assert np.array_equal(tr.error_rad, d["q_d"] - d["q"])


def _edit_csv(path: Path, row: int, col: str, value: str) -> None:
    lines = path.read_text().splitlines()
    head = lines[0].split(",")
    cells = lines[row].split(",")
    cells[head.index(col)] = value
    lines[row] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")


BROKEN = [
    ("nan", lambda f: _edit_csv(f / "trial_001.csv", 7, "q.b", "nan"), ["trial_001.csv", "'q.b'", "row 7", "finite"]),
    ("text", lambda f: _edit_csv(f / "trial_000.csv", 3, "v.a", "x1"), ["trial_000.csv", "'v.a'", "row 3"]),
    ("time", lambda f: _edit_csv(f / "trial_002.csv", 11, "t_s", "0.0105"), ["trial_002.csv", "'t_s'", "row 11",
                                                                            "uniform"]),
    ("missing", lambda f: (f / "trial_001.csv").write_text(
        "\n".join(",".join(c for i, c in enumerate(l.split(",")) if i != 3) for l in
                  (f / "trial_001.csv").read_text().splitlines()) + "\n"), ["trial_001.csv", "'q_d.b'"]),
    ("length", lambda f: (f / "trial_002.csv").write_text(
        "\n".join((f / "trial_002.csv").read_text().splitlines()[:-4]) + "\n"), ["trial_002.csv", "46", "50"]),
    ("units", lambda f: (f / "meta.toml").write_text((f / "meta.toml").read_text().replace('v = "rad/s^2"',
                                                                                            'v = "rad"')),
     ["meta.toml", "units.v", "'rad/s^2'", "'rad'"]),
    ("version", lambda f: (f / "meta.toml").write_text((f / "meta.toml").read_text().replace("version = 2",
                                                                                              "version = 3")),
     ["meta.toml", "'version'", "got 3"]),
    ("gap", lambda f: (f / "trial_001.csv").rename(f / "trial_005.csv"), ["trial_002.csv where trial_001 belongs", "without gaps"]),
]


@pytest.mark.parametrize("name,breaks,needles", BROKEN, ids=[b[0] for b in BROKEN])
def test_the_reader_names_file_column_and_row(tmp_path: Path, name: str, breaks, needles: list[str]) -> None:
    _tiny_set(tmp_path)
    breaks(tmp_path)
    with pytest.raises(InvalidParameter) as err:
        trial_log.read_trial_set(tmp_path)
    message = str(err.value)
    assert "\n" not in message and all(n in message for n in needles), message


def test_a_broken_log_exits_2_with_one_line(tmp_path: Path, capsys) -> None:
    _tiny_set(tmp_path)
    _edit_csv(tmp_path / "trial_001.csv", 7, "q.b", "nan")
    for argv in (["validate", "--trials", str(tmp_path)], ["learn", "--trials", str(tmp_path), "--out",
                                                           str(tmp_path / "n.csv")]):
        code, _ = cli(argv)
        err = capsys.readouterr().err.strip().splitlines()
        assert code == 2 and len(err) == 1 and "'q.b', row 7" in err[0], err


# --------------------------------------------------------------------------- run -> validate / learn


def test_run_writes_its_trials_in_the_format(run_dir) -> None:
    out, data = run_dir
    for name in ILC_SETS:
        ts = trial_log.read_trial_set(out / name / "trials")
        assert len(ts.trials) == 4 and ts.n_joints == 6 and ts.noise and ts.coupling.shape == (6, 6)
        assert set(ts.related) == {"noise_free", "reference"}
        assert len(trial_log.read_trial_set(ts.related["noise_free"]).trials) == 3
    assert trial_log.read_trial_set(out / "ct_dob" / "trials").kind == "none"
    assert (out / "ct_dob_ctrl_ilc" / "trial_000.npz").exists() and (out / "results.json").exists()  # kept


def test_validate_reproduces_the_runs_contractions_and_verdicts(run_dir, validated) -> None:
    _, run = run_dir
    code, data, _ = validated
    for name in ("CT+DOB+Ctrl-ILC", "CT+DOB+Cmd-ILC"):
        mine, theirs = data["configurations"][name]["validation"], run["configurations"][name]["validation"]
        assert data["configurations"][name]["definition"] == "noise_free"
        # 1e-9: run's JSON is rounded to 12 significant digits; the logs hold the errors bit for bit.
        np.testing.assert_allclose(mine["contraction_measured"], theirs["contraction_measured"], rtol=0, atol=1e-9)
        # logs carry no simulator state: validate's model is lti, run's default ltv (issue 24); run's lti figures
        # (the same coupled loops on the same v^1 and e^1 - e^0) are reproduced
        assert mine["model"] == "lti" and theirs["model"] == "ltv"
        for key in ("contraction_predicted", "model_error_one_step", "learning_gain"):
            np.testing.assert_allclose(mine["models"]["lti"][key], theirs["models"]["lti"][key], rtol=0, atol=1e-9)
        ident = data["configurations"][name]["identified"]
        assert len(ident["hinf_upper"]) == 6 and all(u >= lo for u, lo in zip(ident["hinf_upper"], ident["hinf_lower"]))
        assert ident["holds"] == [u < 1 for u in ident["hinf_upper"]]
    assert code == (0 if data["passed"] else 1)


def test_validate_writes_its_report(validated) -> None:
    _, data, out_dir = validated
    assert json.loads((out_dir / "validation.json").read_text())["configurations"] == data["configurations"]
    html = (out_dir / "validation.html").read_text()
    assert html.count("data:image/png;base64,") == 6 and "<table>" in html
    for stem in ("ct_dob_ctrl_ilc", "ct_dob_cmd_ilc"):
        for kind in ("bode", "contraction", "error"):
            assert (out_dir / "figures" / f"{stem}_{kind}.png").stat().st_size > 0


@pytest.mark.parametrize("name", ILC_SETS + tuple(f"{s}/noise_free" for s in ILC_SETS))
def test_learn_writes_the_input_the_next_trial_applied(run_dir, tmp_path: Path, name: str) -> None:
    folder = run_dir[0] / name / "trials"
    ts = trial_log.read_trial_set(folder)
    for k in range(len(ts.trials) - 1):
        target = tmp_path / f"next_{k}.csv"
        code, _ = cli(["learn", "--trials", str(folder), "--trial", str(k), "--out", str(target)])
        got = np.loadtxt(target, delimiter=",", skiprows=1)
        assert code == 0 and got.shape == (ts.trials[0].t_s.size, 7)
        np.testing.assert_allclose(got[:, 1:], ts.trials[k + 1].v, rtol=0, atol=1e-12)


def test_learn_on_the_first_trials_only(run_dir, tmp_path: Path) -> None:
    """``learn`` on a set holding trials 0..k (the last one is k) gives trial k+1's input."""
    src = run_dir[0] / "ct_dob_cmd_ilc" / "trials"
    part = tmp_path / "part"
    part.mkdir()
    for f in ("meta.toml", "config.toml", "trial_000.csv", "trial_001.csv"):
        shutil.copy(src / f, part / f)
    code, text = cli(["learn", "--trials", str(part), "--out", str(tmp_path / "n.csv"), "--json"])
    data = json.loads(text)
    got = np.loadtxt(tmp_path / "n.csv", delimiter=",", skiprows=1)[:, 1:]
    np.testing.assert_allclose(got, trial_log.read_trial_set(src).trials[2].v, rtol=0, atol=1e-12)
    assert code == 0 and data["next_trial"] == 2 and data["holds"] is True and len(data["verdicts"]) == 6
    assert data["law"]["kind"] == "command" and data["law"]["unit"] == "rad"
    assert all(v["sampled"]["hinf_upper"] < 1 for v in data["verdicts"])


# --------------------------------------------------------------------------- known plant


def _known_plant_logs(folder: Path, *, noise_rad: float, seed: int, n_trials: int = 5, alpha: float = 0.8):
    """ILC logs of six known plants alpha / (s^2 + alpha kd s + alpha kp) (ZOH, scipy), learned by the runtime's
    control-based law from a broadband repetitive error, with white measurement noise."""
    dt = 1e-3
    settings = run_settings(load_runtime_config(None, []))
    laws = learning_laws(settings, "control")
    n = 2001
    rng = np.random.default_rng(seed)
    plants = []
    for kp, kd in zip(paper.KP, paper.KD):
        bd, ad, _ = sig.cont2discrete(([alpha], [1.0, alpha * kd, alpha * kp]), dt, method="zoh")
        plants.append((np.ravel(bd), ad))
    w = sig.sosfilt(sig.butter(2, 40.0, fs=1 / dt, output="sos"), rng.standard_normal((n, 6)), axis=0) * 50.0
    d = np.column_stack([sig.lfilter(b, a, w[:, i]) for i, (b, a) in enumerate(plants)])
    joints = [f"j{i + 1}" for i in range(6)]
    trial_log.write_meta(folder, dt_s=dt, joints=joints, kind="control", name="known plant")
    adv = laws[0].k.advance
    v = np.zeros((n - adv, 6))
    for j in range(n_trials):
        vv = np.vstack([v, np.zeros((adv, 6))])
        e = d + np.column_stack([sig.lfilter(b, a, vv[:, i]) for i, (b, a) in enumerate(plants)]) \
            + noise_rad * rng.standard_normal((n, 6))
        trial_log.write_trial_csv(folder / f"trial_{j:03d}.csv", t_s=np.arange(n) * dt, joints=joints,
                                  q_d_rad=np.zeros((n, 6)), q_rad=-e, v=v)
        v = np.column_stack([law.update(v[:, i], e[:, i]) for i, law in enumerate(laws)])
    return plants, settings


def test_validate_identifies_a_known_plant_within_its_confidence(tmp_path: Path) -> None:
    """Issue 14: the true response inside the reported region at >= 90 % of the frequencies below the
    robust-filter cutoff (pooled over the six joints; 95 % regions, and ILC logs bias them slightly:
    identify.py)."""
    plants, settings = _known_plant_logs(tmp_path, noise_rad=2e-6, seed=0)
    result = validate_set(tmp_path)
    inside, total = 0, 0
    for i, est in enumerate(result.frf):
        _, h_true = sig.freqz(*plants[i], worN=est.f_hz, fs=1e3)
        below = est.f_hz < settings.ilc_robust_cutoff_hz[i]
        inside += int(np.sum(est.contains(h_true)[below]))
        total += int(np.sum(below))
        assert np.all(np.isfinite(est.radius[below])) and np.all(est.snr[below] > 10)   # informative there
    assert total >= 30 and inside / total >= 0.9, (inside, total)
    data = result.to_dict()
    assert data["definition"] == "noisy" and data["reference"].startswith("d^j = e^0")
    assert data["plant"]["coupling_source"].startswith("diag(1 / plant.inertia_ratio)")


def test_the_fit_is_exact_without_noise() -> None:
    """Noise-free trial differences of an FIR-representable plant: the lifted least squares is exact."""
    rng = np.random.default_rng(3)
    b, a = sig.cont2discrete(([1.0], [1.0, 120.0, 3600.0]), 1e-3, method="zoh")[:2]
    b = np.ravel(b)
    dv = [rng.standard_normal(1000)]
    de = [sig.lfilter(b, a, dv[0])]
    est = identify_frf(dv, de, dt_s=1e-3, fir_samples=250)
    _, h_true = sig.freqz(b, a, worN=est.f_hz, fs=1e3)
    # the response's tail past 250 samples is e^(-60 * 0.25) ~ 3e-7 of its peak: the FIR truncation error
    np.testing.assert_allclose(est.h, h_true, rtol=1e-5, atol=1e-5 * np.max(np.abs(h_true)))


def test_trial_differences_pad_the_inputs() -> None:
    v = [np.ones((8, 2)), 3 * np.ones((8, 2))]
    e = [np.zeros((10, 2)), np.ones((10, 2))]
    dv, de = trial_differences(v, e)
    assert dv[0].shape == (10, 2) and np.array_equal(dv[0][:8], 2 * np.ones((8, 2))) and not dv[0][8:].any()
    assert np.array_equal(de[0], np.ones((10, 2)))


def test_two_trials_need_a_noise_free_companion(tmp_path: Path) -> None:
    """`run --iterations 2` writes 2 ILC trials plus a noise-free companion of 3, which validate takes
    (review finding: it refused them); without a companion the set itself must hold e^0, e^1, e^2."""
    _tiny_set(tmp_path, trials=2)
    with pytest.raises(InvalidParameter, match=r"expected at least 3 trial files .* \(or 2 with a noise-free "
                                               r"companion set of 3\), got 2"):
        validate_set(tmp_path)


def test_learn_never_overwrites_its_trials_or_another_commands_files(run_dir, tmp_path: Path, capsys) -> None:
    """Review finding: `learn --out` replaced the trial log it read and a run's results.json."""
    folder = run_dir[0] / "ct_dob_ctrl_ilc" / "trials"
    before = {p: p.read_bytes() for p in (folder / "trial_001.csv", run_dir[0] / "results.json")}
    other = run_dir[0] / "ct_dob_cmd_ilc" / "trials" / "TRIAL_099.csv"           # another set of the run folder
    for target, needle in ((folder / "trial_001.csv", "expected a new file that is not a trial log of the set"),
                           (run_dir[0] / "results.json", "written by `ctilc run`"),
                           (other, "expected a new file that is not a trial log"),
                           (run_dir[0] / "next.csv", "expected a path outside folders another ctilc command wrote")):
        capsys.readouterr()
        code, _ = cli(["learn", "--trials", str(folder), "--out", str(target)])
        assert code == 2 and needle in capsys.readouterr().err
    assert all(p.read_bytes() == b for p, b in before.items())
    target = tmp_path / "next.csv"
    assert cli(["learn", "--trials", str(folder), "--out", str(target)])[0] == 0
    assert cli(["learn", "--trials", str(folder), "--out", str(target)])[0] == 2      # issue 27: a new file only ...
    assert cli(["learn", "--trials", str(folder), "--out", str(target), "--force"])[0] == 0   # ... or --force
    assert cli(["learn", "--trials", str(folder), "--out", str(folder / "trial_099.csv")])[0] == 2   # a fake trial
    assert not other.exists() and not (run_dir[0] / "next.csv").exists()
