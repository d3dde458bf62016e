"""``ctilc sweep``: spec semantics, the JSON contract, exit codes, outputs, shrinking, executors.

The verdicts themselves are tested in test_properties_over_gains.py; here
the sweep must report exactly those verdicts (one implementation), in
the documented order, with the documented key semantics.
"""

from __future__ import annotations

import builtins
import csv
import io
import json
import math
from pathlib import Path

import numpy as np
import pytest

from ctilc_runtime.cli import main
from ctilc_runtime.experiment.sweep import complexity, flatten, region_cells, run_sweep, shrink_point
from ctilc_runtime.report.sweep_section import write_outputs
from ilc_analysis.exceptions import ConfigError
from ilc_analysis.config.sweep_spec import parse_spec, paper_defaults, resolve
from ilc_analysis.verdicts.operating_point import evaluate_point

#: Fails where wn T = 1 (the sampled loop is unstable there); robust_cutoff_hz and zeta are
#: irrelevant to that failure, so shrinking must drop them.
FAILING_SPEC = """
[sweep]
kind = "grid"
[sweep.grid]
zeta = [0.9, 1.0]
wn_T = [0.06, 1.0]
robust_cutoff_hz = [20.0, 23.7]
"""
PASSING_SPEC = """
[sweep]
kind = "grid"
[sweep.grid]
inertia_ratio = [0.9, 1.1]
ilc_type = ["control", "command"]
"""


def grid(**table: object) -> dict:
    return {"sweep": {"kind": "grid", "grid": table}}


def run_cli(tmp_path: Path, text: str, *extra: str) -> tuple[int, str]:
    spec = tmp_path / "spec.toml"
    spec.write_text(text, encoding="utf-8")
    buf = io.StringIO()
    code = main(["sweep", "--spec", str(spec), "--workers", "0", *extra], out=buf)
    return code, buf.getvalue()


# --------------------------------------------------------- key semantics
def test_wn_T_zeta_and_kp_resolve_to_the_documented_gains() -> None:
    d = paper_defaults(1)
    p = resolve({"wn_T": 0.12, "zeta": 0.5}, d)
    # kp = (wn_T / T)^2 = 120^2, kd = 2 zeta sqrt(kp) = 120; the rest is joint 1 of the paper.
    assert p.kp == pytest.approx(14400.0, rel=1e-12) and p.kd == pytest.approx(120.0, rel=1e-12)
    assert (p.dt_s, p.dob_cutoff_hz, p.robust_cutoff_hz, p.dob_order, p.ilc_type) == (1e-3, 15.0, 20.0, 2, "control")
    q = resolve({"kp": 100.0}, d)
    assert q.kd == pytest.approx(20.0, rel=1e-12)                     # critically damped by default
    r = resolve({"T_s": 2e-3}, d)
    assert (r.kp, r.kd) == (3600.0, 120.0) and r.wn_T == pytest.approx(0.12, rel=1e-12)


def test_defaults_follow_the_chosen_joint() -> None:
    spec = parse_spec({"sweep": {"kind": "grid", "joint": 3, "grid": {"zeta": 1.0}}})
    p = resolve(spec.points()[0], spec.defaults)
    # Section IV, joint 3: Kp = 1225, Kd = 70, DOB at 8 Hz, robust filter at 20 Hz.
    assert (p.kp, p.kd, p.dob_cutoff_hz, p.robust_cutoff_hz) == (1225.0, 70.0, 8.0, 20.0)


def test_grid_is_the_product_in_spec_order_with_generated_ranges() -> None:
    spec = parse_spec(grid(zeta=[0.5, 1.0], wn_T={"min": 0.01, "max": 1.0, "n": 3, "log": True}))
    pts = spec.points()
    assert spec.n_points == len(pts) == 6
    assert [p["zeta"] for p in pts] == [0.5, 0.5, 0.5, 1.0, 1.0, 1.0]          # last key fastest
    np.testing.assert_allclose([p["wn_T"] for p in pts[:3]], [0.01, 0.1, 1.0], rtol=1e-12)


def test_random_draws_are_seeded_bounded_and_log_uniform_where_asked() -> None:
    data = {"sweep": {"kind": "random", "seed": 3, "samples": 4000, "log": ["kp"],
                      "ranges": {"kp": [1e-2, 1e6], "zeta": [0.5, 1.5], "delay_samples": [0, 2],
                                 "ilc_type": ["control", "command"]}}}
    pts = parse_spec(data).points()
    assert pts == parse_spec(data).points()
    kp = np.array([p["kp"] for p in pts])
    zeta = np.array([p["zeta"] for p in pts])
    assert kp.min() >= 1e-2 and kp.max() <= 1e6 and zeta.min() >= 0.5 and zeta.max() <= 1.5
    # Median of a log-uniform draw is the geometric mean (100), of a uniform one the midpoint (1).
    # Binomial standard deviation at n = 4000: 0.008; 0.04 is five of them.
    assert np.mean(kp < 100.0) == pytest.approx(0.5, abs=0.04)
    assert np.mean(zeta < 1.0) == pytest.approx(0.5, abs=0.04)
    assert {p["delay_samples"] for p in pts} == {0, 1, 2} and {p["ilc_type"] for p in pts} == {"control", "command"}
    # One stream per knob: adding a knob leaves the other draws unchanged.
    data["sweep"]["ranges"]["inertia_ratio"] = [0.5, 2.0]
    assert [p["kp"] for p in parse_spec(data).points()] == list(kp)


@pytest.mark.parametrize("data,fragment", [
    ({"sweep": {"grid": {"zeta": [1.0]}}}, r"sweep\.kind: expected \"grid\" or \"random\", got None"),
    (grid(zeta=[1.0], damping=[2.0]), r"sweep\.grid\.damping: unknown knob"),
    (grid(kp=[100.0], wn_T=[0.1]), r"sweep\.grid\.wn_T: cannot be swept together with kp"),
    (grid(zeta=[1.0, -0.5]), r"sweep\.grid\.zeta\[1\]: expected a finite number > 0, got -0\.5"),
    (grid(dob_order=[2.5]), r"sweep\.grid\.dob_order\[0\]: expected an integer, got 2\.5"),
    (grid(dob_order=[11]), r"sweep\.grid\.dob_order\[0\]: expected an integer in \[1, 10\], got 11"),
    (grid(ilc_type=["both"]), r"sweep\.grid\.ilc_type\[0\]: expected one of \['control', 'command'\]"),
    (grid(zero_phase=[1]), r"sweep\.grid\.zero_phase\[0\]: expected one of \[False, True\], got 1"),
    (grid(zeta={"min": 2.0, "max": 1.0, "n": 3}), r"sweep\.grid\.zeta: expected min < max"),
    (grid(zeta=[1.0, 1.0]), r"sweep\.grid\.zeta: expected distinct values"),
    (grid(zeta={"min": 0.1, "max": 1.0, "n": 1001}, wn_T={"min": 0.1, "max": 1.0, "n": 1001}),
     r"sweep\.grid: expected at most 100000 points .*, got 1002001 \(an estimated 100 min\)"),
    ({"sweep": {"kind": "random", "ranges": {"zeta": [0.5, 1.0]}}}, r"sweep\.samples: missing"),
    ({"sweep": {"kind": "random", "samples": 5, "ranges": {"zeta": [1.0, 0.5]}}}, r"sweep\.ranges\.zeta: expected min <= max"),
    ({"sweep": {"kind": "random", "samples": 5, "log": ["dob_order"], "ranges": {"dob_order": [1, 3]}}},
     r"sweep\.log: expected float keys"),
    ({"sweep": {"kind": "grid", "samples": 5, "grid": {"zeta": [1.0]}}}, r"sweep\.samples: not allowed with kind"),
    ({"sweep": {"kind": "grid", "maps": [["zeta", "kp"]], "grid": {"zeta": [1.0]}}}, r"sweep\.maps: expected swept keys"),
    ({"sweep": {"kind": "grid", "grid": {"zeta": [1.0]}}, "pd": {}}, r"pd: unknown table"),
])
def test_bad_specs_name_the_key(data: dict, fragment: str) -> None:
    with pytest.raises(ConfigError, match=fragment):
        parse_spec(data)


# ------------------------------------------------------------ the command
def test_failing_sweep_lists_failures_first_and_shrinks_them(tmp_path: Path) -> None:
    code, text = run_cli(tmp_path, FAILING_SPEC, "--json")
    data = json.loads(text)
    assert code == 1
    pts, summary = data["points"], data["summary"]
    assert len(pts) == summary["n_points"] == 8 and summary["n_fail"] == 4
    assert [p["passes"] for p in pts] == [False] * 4 + [True] * 4                  # failures first
    assert all(p["wn_T"] == pytest.approx(1.0, rel=1e-12) for p in pts[:4])
    assert pts[0]["failed"] == ["dob.discrete_stable", "ilc.sampled"] and pts[0]["dob"]["spectral_radius"] > 1.0
    assert pts[0]["Gr"]["minimum_phase"] is True and pts[0]["G"]["relative_degree"] == 1
    (cx,) = summary["counterexamples"]
    assert cx["knobs"] == {"wn_T": 1.0} and cx["n_points"] == 4 and cx["failed"] == pts[0]["failed"]
    assert all(p["shrunk_to"] == 0 for p in pts[:4]) and all(p["shrunk_to"] is None for p in pts[4:])
    assert summary["failures"]["ilc.sampled"] == 4 and summary["failures"]["Gr.minimum_phase"] == 0


def test_sweep_reports_the_verdict_functions_exactly(tmp_path: Path) -> None:
    spec = parse_spec(grid(zeta=[0.8], inertia_ratio=[2.0], ilc_type=["control", "command"]))
    result = run_sweep(spec, workers=0)
    for p in result.points:
        ref = evaluate_point(resolve(p["knobs"], spec.defaults)).to_dict()
        assert {k: v for k, v in p.items() if k not in ("index", "knobs", "shrunk_to")} == ref


def test_passing_sweep_exits_0_with_text_output(tmp_path: Path) -> None:
    code, text = run_cli(tmp_path, PASSING_SPEC)
    assert code == 0
    assert "4 points, 4 pass, 0 fail" in text and "verdict: every point passes" in text


def test_text_output_names_the_counterexample(tmp_path: Path) -> None:
    code, text = run_cli(tmp_path, FAILING_SPEC)
    assert code == 1 and "counterexample 0: wn_T=1 fails dob.discrete_stable, ilc.sampled" in text


@pytest.mark.parametrize("text,extra,fragment", [
    ("[sweep]\nkind = \"grid\"\n[sweep.grid]\nzeta = [0]\n", (), "sweep.grid.zeta[0]: expected a finite number > 0"),
    ("[sweep\n", (), "--spec: expected valid TOML"),
    (PASSING_SPEC, ("--scheduler", "tcp://127.0.0.1:1"), "scheduler: expected only with --executor dask"),
    (PASSING_SPEC, ("--workers", "-1"), "workers: expected an integer in [0, 64], got -1"),
])
def test_bad_input_exits_2_with_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str,
                                         extra: tuple[str, ...], fragment: str) -> None:
    code, out = run_cli(tmp_path, text, *extra)
    err = capsys.readouterr().err
    assert code == 2 and out == "" and fragment in err and len(err.strip().splitlines()) == 1


def test_missing_spec_file_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sweep", "--spec", str(tmp_path / "none.toml")], out=io.StringIO()) == 2
    assert "--spec: expected an existing TOML file" in capsys.readouterr().err


# ---------------------------------------------------------------- outputs
def test_outputs_are_written_and_deterministic(tmp_path: Path) -> None:
    spec = parse_spec({"sweep": {"kind": "grid", "grid": {"zeta": [0.9, 1.0], "wn_T": [0.06, 1.0]}}})
    result = run_sweep(spec, workers=0)
    first = [Path(p) for p in write_outputs(result, tmp_path / "a")]
    second = [Path(p) for p in write_outputs(result, tmp_path / "b")]
    names = [p.name for p in first]
    assert names[1:] == ["map_zeta__wn_T.png", "summary.json"] and names[0] in ("points.parquet", "points.csv")
    for a, b in zip(first, second):
        assert a.read_bytes() == b.read_bytes(), a.name
    assert first[1].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert summary["n_fail"] == 2 and summary["files"] == names


def test_csv_fallback_without_pyarrow(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    real_import = builtins.__import__

    def no_pyarrow(name: str, *args: object, **kwargs: object):  # noqa: ANN202
        if name.split(".")[0] == "pyarrow":
            raise ImportError("pyarrow hidden by the test")
        return real_import(name, *args, **kwargs)

    spec = parse_spec(grid(wn_T=[0.06, 1.0]))
    result = run_sweep(spec, workers=0)
    monkeypatch.setattr(builtins, "__import__", no_pyarrow)
    paths = write_outputs(result, tmp_path)
    assert Path(paths[0]).name == "points.csv" and Path(paths[1]).name == "map_wn_T.png"
    rows = list(csv.DictReader(Path(paths[0]).open(encoding="utf-8")))
    assert [r["passes"] for r in rows] == ["False", "True"]
    assert float(rows[1]["ilc.sampled.hinf"]) == result.points[0]["ilc"]["sampled"]["hinf"]   # repr round-trips
    assert rows[0]["failed"] == "dob.discrete_stable;ilc.sampled"


def test_parquet_columns_are_the_flattened_points(tmp_path: Path) -> None:
    pq = pytest.importorskip("pyarrow.parquet")
    spec = parse_spec(grid(wn_T=[0.06, 1.0]))
    result = run_sweep(spec, workers=0)
    table = pq.read_table(write_outputs(result, tmp_path)[0]).to_pylist()
    assert table == [flatten(p) for p in result.ordered()]
    assert "Gr.minimum_phase" in table[0] and "ilc.nominal.hinf" in table[0]


def test_region_cells_pass_fraction() -> None:
    pts = [{"knobs": {"a": a, "b": b}, "passes": ok} for a, b, ok in
           [(1, "x", True), (1, "x", False), (2, "x", True), (1, "y", False)]]
    cells = region_cells(pts, "a", "b")
    assert cells.x_values == (1, 2) and cells.y_values == ("x", "y")
    np.testing.assert_array_equal(cells.counts, [[2, 1], [1, 0]])
    np.testing.assert_array_equal(cells.pass_fraction, [[0.5, 1.0], [0.0, np.nan]])


# -------------------------------------------------------------- shrinking
def test_complexity_prefers_fewer_knobs_then_rounder_values() -> None:
    d = paper_defaults(1)
    assert complexity({}, d) == (0, 0, 0.0)
    assert complexity({"zeta": 1.0}, d) == (0, 0, 0.0)                      # a default is no knob
    assert complexity({"zeta": 0.5}, d) < complexity({"zeta": 0.51}, d) < complexity({"zeta": 0.5, "T_s": 2e-3}, d)
    assert complexity({"zeta": 0.8}, d) < complexity({"zeta": 0.7}, d)       # same digits, closer to 1


def test_shrinking_keeps_the_failure_and_drops_what_does_not_matter() -> None:
    d = paper_defaults(1)
    start = {"zeta": 0.9137, "wn_T": 0.8765, "robust_cutoff_hz": 23.71}
    sig = evaluate_point(resolve(start, d)).failed
    assert sig == ("dob.discrete_stable", "ilc.sampled")
    res = shrink_point(d, start)
    assert set(res["knobs"]) == {"wn_T"} and tuple(res["failed"]) == sig
    assert evaluate_point(resolve(res["knobs"], d)).failed == sig                 # still fails the same way
    # Rounder: fewer significant digits than the start's four (0.8765 -> 0.9, which still fails).
    wn = res["knobs"]["wn_T"]
    assert float(f"{wn:.2g}") == wn and wn > 0.06
    assert res["point"]["wn_T"] == pytest.approx(wn, rel=1e-12)


# -------------------------------------------------------------- executors
def test_process_pool_equals_in_process_point_for_point() -> None:
    spec = parse_spec({"sweep": {"kind": "random", "seed": 11, "samples": 70, "shrink": False,
                                 "ranges": {"zeta": [0.5, 1.5], "wn_T": [0.02, 0.8], "delay_samples": [0, 1],
                                            "ilc_type": ["control", "command"]}}})
    inline = run_sweep(spec, workers=0)
    pooled = run_sweep(spec, workers=2)
    assert pooled.points == inline.points and len(inline.points) == 70          # two batches of 64 + 6
    assert not math.isnan(inline.points[0]["kp"])


def test_dask_executor_without_dask_is_a_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    from ilc_analysis.exceptions import InvalidParameter

    real_import = builtins.__import__

    def no_dask(name: str, *args: object, **kwargs: object):  # noqa: ANN202
        if name.split(".")[0] in ("distributed", "dask"):
            raise ImportError("dask hidden by the test")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_dask)
    spec = parse_spec(grid(zeta=[1.0]))
    with pytest.raises(InvalidParameter, match=r"executor: expected dask\.distributed .*ctilc\[dask\]"):
        run_sweep(spec, executor="dask")
