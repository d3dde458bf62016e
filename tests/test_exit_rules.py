"""Every-versus-any rules of learn, validate and campaign, on tables whose rows tell them apart.

* trial logs: the uniform-time check is relative to dt_s (TIME_RTOL = 1e-6 dt_s): at dt = 1 ms a step
  off by 1e-8 s (1e-5 relative) is refused, though it is far below 1e-6 s;
* ``learn``: the ILC condition must hold on every joint's configured plant (exit 0), one failing joint is
  exit 1.  A tiny logged set (6 joints, 51 samples) whose recorded coupling gives joint 3 the inertia
  ratio 2.5 (certified ||Q(1 - zLP)||_inf = 1.30 there) and the others 1.5 (0.14-0.42);
* ``validate``: a set passes when every joint is validated AND the condition holds on every identified
  plant; the command exits 0 only when every set passes (``validate_folder`` replaced by a table);
* ``campaign``: a false hold is a type the analysis says holds where the run diverged or missed the
  predicted converged error on ANY joint; a point counts once when either type holds falsely; a point's
  analysis holds only with the coupled condition converging; exit 0 needs every point finished;
* ``analyze``: every joint holds and the coupled arm of BOTH types converges (``--require monotone``: is
  monotone), a coupled condition not evaluated does not fail; ``reproduce``: complete and every section
  passes.

Mutations these tests kill (tools/mutations.toml): M33 (the time check absolute), M34 (learn's holds from
any joint), M35 (validate ignoring the identified plants), M36 (validate's exit from any set), M37, M38
(the false-hold count), M39 (holds ignoring the coupled condition), M40 (exit 0 without every point),
M66-M69 (analyze's every/any and --require), M70, M71 (reproduce's complete / every section).
"""

from __future__ import annotations

import argparse
import io
import json
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from ctilc_runtime.cli import main
from ctilc_runtime.cli import validate as validate_cli
from ctilc_runtime.experiment import campaign as C
from ctilc_runtime.experiment import trial_log
from ctilc_runtime.experiment import validate_logs
from ctilc_runtime.experiment.campaign_spec import parse_campaign_spec
from ilc_analysis.exceptions import InvalidParameter

JOINTS = ("j1", "j2")


# ------------------------------------------------------------------ trial logs: uniform time
@pytest.mark.parametrize("dt_s,shift_s,ok", [
    (1e-3, 1e-8, False),        # 1e-5 dt: refused (an absolute 1e-6 s test would accept it)
    (1e-3, 5e-10, True),        # 5e-7 dt: accepted
    (1e-5, 1e-9, False),        # 1e-4 dt at 100 kHz
    (1.0, 5e-7, True),          # 5e-7 dt at 1 s
    (1.0, 2e-6, False),         # 2e-6 dt at 1 s
])
def test_time_steps_are_uniform_relative_to_dt(tmp_path: Path, dt_s, shift_s, ok):
    n = 20
    t = np.arange(n) * dt_s
    t[7] += shift_s                                   # the steps 6 -> 7 and 7 -> 8 are off by +- shift
    q = np.zeros((n, 2))
    path = trial_log.write_trial_csv(tmp_path / "trial_000.csv", t_s=t, joints=JOINTS, q_d_rad=q, q_rad=q, v=q)
    if ok:
        tr = trial_log.read_trial_csv(path, joints=JOINTS, kind="control", dt_s=dt_s)
        assert np.array_equal(tr.t_s, t)
    else:
        with pytest.raises(InvalidParameter, match=r"'t_s', row 8: expected uniform time steps"):
            trial_log.read_trial_csv(path, joints=JOINTS, kind="control", dt_s=dt_s)


# ------------------------------------------------------------------ learn: every joint
def _logged_set(folder: Path, alpha: list[float]) -> Path:
    """Two trials of 51 samples, 6 joints, format v1 (no record), coupling diag(1 / alpha)."""
    n, names = 51, [f"j{i}" for i in range(1, 7)]
    t = np.arange(n) * 1e-3
    rng = np.random.default_rng(34)
    q_d = 0.1 * np.sin(2 * np.pi * t)[:, None] * np.ones(6)
    folder.mkdir()
    trial_log.write_meta(folder, dt_s=1e-3, joints=names, kind="control", coupling=np.diag(1.0 / np.asarray(alpha)),
                         version=1)
    for k in range(2):
        e = 1e-3 * rng.standard_normal((n, 6))
        v = np.zeros((n, 6)) if k == 0 else 1e-2 * rng.standard_normal((n, 6))
        trial_log.write_trial_csv(folder / f"trial_{k:03d}.csv", t_s=t, joints=names, q_d_rad=q_d, q_rad=q_d - e, v=v)
    return folder


@pytest.mark.parametrize("alpha,holds", [([1.5] * 6, [True] * 6),
                                         ([1.5, 1.5, 2.5, 1.5, 1.5, 1.5], [True, True, False, True, True, True])])
def test_learn_holds_on_every_joint_or_exits_1(tmp_path: Path, alpha, holds):
    folder = _logged_set(tmp_path / "set", alpha)
    out = io.StringIO()
    code = main(["learn", "--trials", str(folder), "--out", str(tmp_path / "next.csv"), "--json"], out=out)
    data = json.loads(out.getvalue())
    assert [v["sampled"]["holds"] for v in data["verdicts"]] == holds
    assert [v["alpha"] for v in data["verdicts"]] == pytest.approx(alpha, rel=1e-12)   # 1 / (1 / alpha): roundoff
    assert data["holds"] is all(holds) and code == (0 if all(holds) else 1)


# ------------------------------------------------------------------ validate: every joint, every set
@pytest.mark.parametrize("validated,identified,passed", [
    ([True, True], [True, True], True),
    ([True, True], [True, False], False),       # the condition fails on an identified plant
    ([True, False], [True, True], False),       # a joint not validated
    ([False, False], [False, False], False),
])
def test_a_set_passes_on_every_joint_and_every_identified_plant(validated, identified, passed):
    sv = validate_logs.SetValidation(setup=None, definition="noisy", reference="", frf=(), model_frf=(),
                                     validation=SimpleNamespace(passed=validated),
                                     identified=tuple(SimpleNamespace(holds=h) for h in identified))
    assert sv.passed is passed


@pytest.mark.parametrize("sets,code", [([True], 0), ([True, True], 0), ([True, False], 1), ([False, True], 1),
                                       ([False, False], 1)])
def test_validate_exits_0_only_when_every_set_passes(monkeypatch, sets, code):
    results = [SimpleNamespace(passed=p, notes=(), setup=SimpleNamespace(trials=SimpleNamespace(name=f"set{i}")),
                               to_dict=lambda p=p: {"passed": p}) for i, p in enumerate(sets)]
    monkeypatch.setattr(validate_logs, "validate_folder", lambda *a, **k: results)
    args = argparse.Namespace(trials=Path("unused"), config=None, overrides=[], pairs="first", robot=None,
                              as_law=False, out=None, json=True)
    out = io.StringIO()
    assert validate_cli.run(args, out) == code
    assert json.loads(out.getvalue())["passed"] is (code == 0)


# ------------------------------------------------------------------ campaign
SPEC = """
[campaign]
kind = "random"
points = 3
seed = 3
iterations = 2
duration_s = 1.0

[campaign.knobs]
"experiment.seed" = {int_uniform = [0, 99]}
"""


def _spec():
    import tomllib

    return parse_campaign_spec(tomllib.loads(SPEC), check_values=False)


def _rec(index: int, *, holds=(True, True), converged_ok=None, diverged=False, verdict="validated") -> dict:
    """A record of 2 joints; ``converged_ok[kind]`` per joint (default: all met)."""
    converged_ok = converged_ok or {}
    r = {"index": index, "diverged": diverged, "analysis.holds": all(holds), "wall_s.analysis": 1.0,
         "wall_s.run": 1.0}
    for kind, h in zip(C.KINDS, holds):
        r[f"{kind}.holds"] = h
        for j, ok in enumerate(converged_ok.get(kind, (True, True)), 1):
            r[f"{kind}.j{j}.verdict"] = verdict
            r[f"{kind}.j{j}.converged_ok"] = ok
    return r


# (record, false hold per kind): one joint missing is enough; a type that does not hold cannot hold falsely
FALSE_HOLDS = [
    (_rec(0), {"control": False, "command": False}),
    (_rec(1, converged_ok={"control": (True, False)}), {"control": True, "command": False}),
    (_rec(2, converged_ok={"command": (False, False)}), {"control": False, "command": True}),
    (_rec(3, holds=(False, True), converged_ok={"control": (False, True)}), {"control": False, "command": False}),
    (_rec(4, holds=(True, False), diverged=True), {"control": True, "command": False}),
]


@pytest.mark.parametrize("rec,expected", FALSE_HOLDS, ids=[f"rec{r['index']}" for r, _ in FALSE_HOLDS])
def test_a_false_hold_is_one_joint_missing_under_holds(rec, expected):
    assert {k: C._false_hold(rec, k, 2) for k in C.KINDS} == expected


def test_false_hold_points_count_either_type():
    s = C.summarize(_spec(), [r for r, _ in FALSE_HOLDS], [])
    # records 1, 2 and 4 hold falsely for one type each; none for both
    assert s["false_holds"] == 3 and s["false_holds_by_kind"] == {"control": 2, "command": 1}


def _fake_analysis(joints_hold: bool, converges: dict[str, bool]):
    joint = SimpleNamespace(joint=1, holds=joints_hold,
                            ilc={k: SimpleNamespace(holds=True, sampled=SimpleNamespace(hinf_upper=0.5))
                                 for k in C.KINDS})
    coupled = {k: SimpleNamespace(hinf_upper=1.2) for k in C.KINDS}
    transient = {k: SimpleNamespace(converges=c, monotone_from_trial=3 if c else None) for k, c in converges.items()}
    return SimpleNamespace(holds=joints_hold and all(converges.values()), joints=[joint], coupled=coupled,
                           transient=transient)


@pytest.mark.parametrize("joints_hold,converges,expected", [
    (True, {"control": True, "command": True}, {"control": True, "command": True}),
    (True, {"control": False, "command": True}, {"control": False, "command": True}),   # the coupled arm decides
    (False, {"control": True, "command": True}, {"control": False, "command": False}),
])
def test_a_points_analysis_holds_with_the_coupled_condition(monkeypatch, joints_hold, converges, expected):
    import ctilc_runtime.experiment.arm_plants as arm_plants
    import ilc_analysis.analysis as analysis

    monkeypatch.setattr(analysis, "analyze", lambda config, plant_set=None: _fake_analysis(joints_hold, converges))
    monkeypatch.setattr(arm_plants, "arm_plant_set", lambda config: None)
    rec = C._analysis_record(None)
    assert {k: rec[f"{k}.holds"] for k in C.KINDS} == expected
    assert {k: rec[f"{k}.coupled_converges"] for k in C.KINDS} == converges


@pytest.mark.parametrize("n_records,verdict,ok", [(3, "validated", True), (2, "validated", False),
                                                   (3, "refuted", False), (0, "validated", False)])
def test_campaign_passes_only_with_every_point_finished_and_validated(n_records, verdict, ok):
    records = tuple(_rec(i, verdict=verdict if i == 0 else "validated") for i in range(n_records))
    res = C.CampaignResult(_spec(), records, (), n_records, "local", 1, 0.0)
    assert res.complete is (n_records == 3) and res.all_validated is ok


# ------------------------------------------------------------------ analyze and reproduce
def _analysis(joints, coupled_holds, converges, require="converges"):
    """An Analysis of joints holding as given; coupled: per type (holds, converges), or None (not evaluated)."""
    from ilc_analysis.analysis import Analysis

    js = [SimpleNamespace(holds=h) for h in joints]
    if coupled_holds is None:
        return Analysis(js, require=require)
    coupled = {k: SimpleNamespace(holds=h) for k, h in zip(C.KINDS, coupled_holds)}
    transient = {k: SimpleNamespace(converges=c) for k, c in zip(C.KINDS, converges)}
    return Analysis(js, coupled=coupled, transient=transient, require=require)


# joints, coupled holds (control, command), converges, require -> holds (the exit status is 0 iff it holds)
ANALYZE = [
    ([True] * 6, (False, False), (True, True), "converges", True),     # the paper's setup: converges, not monotone
    ([True] * 6, (False, False), (True, True), "monotone", False),
    ([True] * 6, (True, True), (True, True), "monotone", True),
    ([True] * 6, (True, False), (True, True), "monotone", False),       # one type not monotone
    ([True] * 6, (False, False), (True, False), "converges", False),    # one type not converging
    ([True] * 5 + [False], (True, True), (True, True), "converges", False),   # one joint fails
    ([True] * 6, None, None, "converges", True),                        # no coupled condition (configured ratio)
    ([False] + [True] * 5, None, None, "monotone", False),
]


@pytest.mark.parametrize("joints,coupled_holds,converges,require,holds", ANALYZE)
def test_analyze_exit_rule(joints, coupled_holds, converges, require, holds):
    a = _analysis(joints, coupled_holds, converges, require)
    assert a.holds is holds
    if coupled_holds is not None:
        assert a.coupled_holds is all(coupled_holds) and a.coupled_converges is all(converges)


@pytest.mark.parametrize("passed,missing,ok", [((True, True), (), True), ((True, False), (), False),
                                               ((False, False), (), False), ((True, True), ("runs",), False)])
def test_reproduce_exit_rule(passed, missing, ok):
    from ctilc_runtime.report.build import Report, Section

    sections = {f"s{i}": Section(f"s{i}", {}, "", passed=p) for i, p in enumerate(passed)}
    assert Report(sections, {}, missing).passed is ok
