"""Validation campaigns (issue 15): spec bounds, seeded points, Parquet streaming + resume, dask == local.

References are independent of the code under test: point values are
recomputed here from numpy's generator and the spec's closed-form
mapping (lo + u (hi - lo), rounded to 6 significant digits); fractions and
false holds of the summary are counted here over hand-made records; the
dask records are compared with the local executor's, column by column.
"""

from __future__ import annotations

import io
import json
import math
from pathlib import Path

import numpy as np
import pytest

from ilc_analysis.exceptions import InvalidParameter
from ctilc_runtime.cli import main
from ctilc_runtime.experiment.campaign import KINDS, read_records, run_campaign, summarize
from ctilc_runtime.experiment.campaign_spec import (MAX_CAMPAIGN_POINTS, load_campaign_spec,
                                                    parse_campaign_spec)

ROOT = Path(__file__).resolve().parents[1]

SMALL = """
[campaign]
kind = "random"
points = 2
seed = 3
iterations = 2
duration_s = 1.0
shrink = true
max_counterexamples = 1
shrink_budget = 1

[campaign.knobs]
"mismatch.payload_mass_kg" = {uniform = [0.5, 4.0]}
"robot.friction_scale" = {log_uniform = [0.5, 2.0]}
"plant.delay_samples" = {int_uniform = [0, 1]}
"experiment.seed" = {int_uniform = [0, 99]}
"""


def _spec(tmp: Path, text: str = SMALL, name: str = "spec.toml") -> Path:
    p = tmp / name
    p.write_text(text, encoding="utf-8")
    return p


def _parse(text: str, **kw):
    import tomllib

    return parse_campaign_spec(tomllib.loads(text), **kw)


# ------------------------------------------------------------------- spec
def test_points_follow_the_seeded_closed_form_and_do_not_depend_on_the_count() -> None:
    spec = _parse(SMALL.replace("points = 2", "points = 5"), check_values=False)
    pts = spec.points()
    for i, p in enumerate(pts):
        rng = np.random.default_rng([3, i])                 # the spec's stated generator, drawn in knob order
        u1 = rng.random()
        u2 = rng.random()
        d = int(rng.integers(0, 2))
        s = int(rng.integers(0, 100))
        assert p["mismatch.payload_mass_kg"] == float(f"{0.5 + u1 * 3.5:.6g}")
        assert p["robot.friction_scale"] == pytest.approx(math.exp(math.log(0.5) + u2 * math.log(4.0)), rel=1e-5)
        assert (p["plant.delay_samples"], p["experiment.seed"]) == (d, s)
    short = _parse(SMALL, check_values=False)
    assert short.points() == pts[:2] and short.spec_hash() == spec.spec_hash()


def test_a_grid_is_the_product_of_the_knob_values() -> None:
    spec = _parse('[campaign]\nkind = "grid"\n[campaign.knobs]\n"plant.delay_samples" = {grid = [0, 1, 2]}\n'
                  '"robot.friction_scale" = {grid = [0.5, 2.0]}\n', check_values=False)
    assert spec.points() == [{"plant.delay_samples": d, "robot.friction_scale": f}
                             for d in (0, 1, 2) for f in (0.5, 2.0)]


@pytest.mark.parametrize("text,needle", [
    ('[campaign]\nbogus = 1\n[campaign.knobs]\n"robot.friction_scale" = {uniform = [1.0, 2.0]}\n', "campaign.bogus"),
    ('[campaign]\n[campaign.knobs]\n"pd.kp" = {uniform = [1.0, 2.0]}\n', "campaign.knobs.pd.kp: expected a runtime knob"),
    ('[campaign]\n[campaign.knobs]\n"robot.friction_scale" = {normal = [1.0, 2.0]}\n', "campaign.knobs.robot.friction_scale"),
    ('[campaign]\n[campaign.knobs]\n"robot.friction_scale" = {uniform = [2.0, 1.0]}\n', "low <= high"),
    ('[campaign]\n[campaign.knobs]\n"plant.delay_samples" = {choice = [0.5]}\n', "expected integers"),
    (f'[campaign]\npoints = {MAX_CAMPAIGN_POINTS + 1}\n[campaign.knobs]\n"robot.friction_scale" = {{uniform = [1.0, 2.0]}}\n',
     f"campaign.points: expected at most {MAX_CAMPAIGN_POINTS} points"),
    ('[campaign]\niterations = 1\n[campaign.knobs]\n"robot.friction_scale" = {uniform = [1.0, 2.0]}\n',
     "campaign.iterations"),
    ('[campaign]\n[campaign.knobs]\n"mismatch.payload_mass_kg" = {uniform = [-1.0, 2.0]}\n',
     "campaign.knobs.mismatch.payload_mass_kg: value -1.0 refused by the configuration: mismatch.payload_mass_kg"),
])
def test_bad_specs_are_refused_naming_the_key(text: str, needle: str) -> None:
    with pytest.raises(InvalidParameter) as info:
        _parse(text)
    assert needle in str(info.value) and "\n" not in str(info.value)


# ---------------------------------------------------------------- summary
def _rec(index: int, verdicts: dict[str, str], *, holds: bool, converged_ok: bool, diverged: bool = False) -> dict:
    r = {"index": index, "diverged": diverged, "analysis.holds": holds, "wall_s.analysis": 1.0, "wall_s.run": 1.0}
    for kind in KINDS:
        r[f"{kind}.holds"] = holds
        for j in (1, 2):
            r[f"{kind}.j{j}.verdict"] = verdicts.get(f"{kind}{j}", "validated")
            r[f"{kind}.j{j}.converged_ok"] = converged_ok
    return r


def test_summary_fractions_and_false_holds_count_the_records() -> None:
    spec = _parse(SMALL.replace("points = 2", "points = 4"), check_values=False)
    recs = [_rec(0, {}, holds=True, converged_ok=True),
            _rec(1, {"control2": "refuted"}, holds=True, converged_ok=False),       # a false hold
            _rec(2, {"command1": "inconclusive"}, holds=False, converged_ok=False),  # no claim: not a false hold
            _rec(3, {"control1": "refuted", "control2": "refuted", "command1": "refuted", "command2": "refuted"},
                 holds=True, converged_ok=True, diverged=True)]                      # diverged under "holds"
    s = summarize(spec, recs, [])
    assert (s["points"], s["finished"], s["false_holds"]) == (4, 4, 2)
    assert s["by_joint"][0]["control"] == {"validated": 0.75, "refuted": 0.25, "inconclusive": 0.0}
    assert s["by_joint"][1]["control"] == {"validated": 0.5, "refuted": 0.5, "inconclusive": 0.0}
    assert s["by_joint"][0]["command"] == {"validated": 0.5, "refuted": 0.25, "inconclusive": 0.25}
    assert s["failing_points"] == 2 and s["diverged_points"] == 1


# ------------------------------------------- streaming, resume, dask == local
def _strip(records) -> list[dict]:
    return [{k: v for k, v in r.items() if not k.startswith("wall_s.")} for r in records]


def _same(a: list[dict], b: list[dict]) -> bool:
    if [sorted(r) for r in a] != [sorted(r) for r in b]:
        return False
    return all((x == y) or (isinstance(x, float) and math.isnan(x) and isinstance(y, float) and math.isnan(y))
               for ra, rb in zip(a, b) for x, y in ((ra[k], rb[k]) for k in ra))


@pytest.fixture(scope="module")
def local_run(tmp_path_factory: pytest.TempPathFactory):
    """The small campaign on the local executor (one worker process), interrupted after one point and resumed.

    One worker process, not ``workers=0``: worker processes run single-threaded BLAS like dask's workers, while
    this test process may not; a multi-threaded BLAS moves the coupled certified bound by ~4e-12 (measured), so
    bit-identical records are a property of the worker processes.
    """
    tmp = tmp_path_factory.mktemp("campaign")
    spec = load_campaign_spec(_spec(tmp))
    out = tmp / "local"
    first = run_campaign(spec, out=out, workers=1, max_new_points=1)
    on_disk, _ = read_records(out, spec)
    second = run_campaign(spec, out=out, workers=1)
    return spec, out, first, on_disk, second


def test_records_stream_to_parquet_and_a_rerun_resumes(local_run) -> None:
    spec, out, first, on_disk, second = local_run
    assert first.computed == 1 and sorted(on_disk) == [0] and not first.complete
    assert second.computed == 1 and second.complete
    assert _same(_strip([on_disk[0]]), _strip(second.records[:1]))      # the resumed record is the one written
    stored, _ = read_records(out, spec)
    assert _same(_strip([stored[i] for i in sorted(stored)]), _strip(second.records))
    summary = json.loads((out / "summary.json").read_text())
    assert summary["finished"] == 2 and summary["points"] == 2


def test_every_record_carries_the_validation_per_joint(local_run) -> None:
    spec, _, _, _, second = local_run
    for r in second.records:
        assert r["knob.plant.delay_samples"] in (0, 1)
        for kind in KINDS:
            for j in range(1, 7):
                assert r[f"{kind}.j{j}.verdict"] in ("validated", "refuted", "inconclusive")
                assert r[f"{kind}.j{j}.contraction_predicted"] >= 0.0 or r["diverged"]
                # issue 24: every model's prediction and verdict, the default's figures in the columns above
                for m in ("lti", "lti_friction", "ltv"):
                    assert r[f"{kind}.j{j}.{m}_verdict"] in ("validated", "refuted", "inconclusive")
                if not r["diverged"]:
                    assert r[f"{kind}.model"] == "ltv"
                    assert r[f"{kind}.j{j}.contraction_predicted"] == r[f"{kind}.j{j}.ltv_contraction_predicted"]
            assert r[f"{kind}.holds"] <= r[f"{kind}.coupled_converges"]


def test_dask_local_cluster_gives_the_local_records(local_run) -> None:
    pytest.importorskip("distributed")
    spec, _, _, _, second = local_run
    dask = run_campaign(spec, executor="dask", workers=1)
    assert _same(_strip(dask.records), _strip(second.records))


def test_cli_resumes_and_prints_the_json_contract(local_run, tmp_path: Path) -> None:
    spec, _, _, _, second = local_run
    folder, spec_path = tmp_path / "cli", str(_spec(tmp_path))
    argv = ["campaign", "--spec", spec_path, "--out", str(folder), "--workers", "1", "--json"]
    first = io.StringIO()
    main(argv + ["--max-new-points", "1"], out=first)           # stopped after one point: the folder resumes
    assert json.loads(first.getvalue())["finished"] == 1
    buf = io.StringIO()
    code = main(argv, out=buf)
    data = json.loads(buf.getvalue())
    assert code == (0 if second.all_validated else 1)
    assert list(data)[:5] == ["points", "finished", "by_joint", "false_holds", "failures"]
    assert (data["run"]["computed"], data["run"]["resumed"], data["finished"]) == (1, 1, 2)
    assert len(data["by_joint"]) == 6
    assert set(data["by_model"]) == {"lti", "lti_friction", "ltv"} and all(len(v) == 6 for v in data["by_model"].values())
    assert data["by_model"]["ltv"] == data["by_joint"] and data["model"] == ["ltv"]
    for joint in data["by_joint"]:
        for kind in KINDS:
            assert sum(joint[kind].values()) == pytest.approx(1.0, abs=1e-12)   # three exclusive verdicts
    stored, previous = read_records(folder, spec)
    assert not previous and _same(_strip([stored[i] for i in sorted(stored)]), _strip(second.records))
    assert json.loads((folder / "summary.json").read_text())["finished"] == 2
    assert (folder / "contraction_error.png").is_file() and (folder / "verdict_fractions.png").is_file()
