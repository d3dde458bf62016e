"""`ctilc reproduce --quick`: report files, required keys, self-contained HTML, determinism."""

import io
import json
import re

import pytest

from ctilc_runtime.cli import main


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    a, b = tmp_path_factory.mktemp("a"), tmp_path_factory.mktemp("b")
    codes = [main(["reproduce", "--quick", "--out", str(d)], out=io.StringIO()) for d in (a, b)]
    return codes, a, b


@pytest.mark.slow
def test_report_keys_and_verdicts(two_runs):
    codes, a, _ = two_runs
    # Exit 0: the coupled arm of the paper is not monotone but converges (issue 24,
    # tests/test_analyze_cli.py); every section passes and the runs are validated.
    assert codes == [0, 0]
    d = json.loads((a / "report.json").read_text())
    assert {"lemma", "audit", "analysis", "runs", "config"} <= set(d)
    s = d["summary"]
    assert s["complete"] and s["all_pass"] and d["missing"] == []
    assert s["sections"] == {"lemma": True, "dob": True, "audit": True, "analysis": True, "runs": True, "laws": True}
    assert s["stability"]["coupled"]["control"]["holds"] is False
    assert s["stability"]["coupled"]["control"]["converges"] is True
    assert all(j["holds"] for j in s["stability"]["joints"])
    assert any(line.startswith("Coupled control-based ILC") and "converges; the error can grow by up to" in line
               and "monotone from trial" in line for line in s["headline"])
    assert d["lemma"]["proven"] is True
    assert len(d["analysis"]["joints"]) == 6
    assert set(d["runs"]["configurations"]) == {"CT", "CT+DOB", "CT+DOB+Ctrl-ILC", "CT+DOB+Cmd-ILC"}


@pytest.mark.slow
def test_html_is_self_contained(two_runs):
    _, a, _ = two_runs
    html = (a / "report.html").read_text()
    # No external references: every src is a data URI, no href to another document or host.
    assert re.findall(r"src='(?!data:image/png;base64,)", html) == []
    assert "http://" not in html and "https://" not in html and "<script" not in html
    for needle in ("Summary", "Appendix lemma", "Equation audit", "Stability analysis", "Table 1",
                   "Predicted vs measured", "Configuration used"):
        assert needle in html
    figs = sorted(p.name for p in (a / "figures").iterdir())
    assert {"fig7_rms_vs_iteration.png", "fig8_error_vs_time.png", "table1.png", "ilc_condition.png"} <= set(figs)
    assert html.count("data:image/png;base64,") == len(figs)


@pytest.mark.slow
def test_regeneration_is_identical_apart_from_timing(two_runs):
    _, a, b = two_runs
    # Wall times live in timing.json (git-ignored for the reference report), not in report.json.
    assert "timing" not in json.loads((a / "report.json").read_text())
    t = json.loads((a / "timing.json").read_text())
    assert set(t) == {"started_utc", "sections_wall_s"}
    assert set(t["sections_wall_s"]) == {"lemma", "dob", "audit", "analysis", "runs", "laws"}
    assert all(v > 0 for v in t["sections_wall_s"].values())
    assert (a / "report.json").read_text() == (b / "report.json").read_text()
    assert (a / "report.md").read_text() == (b / "report.md").read_text()
    assert (a / "report.html").read_text() == (b / "report.html").read_text()
    for png in (a / "figures").iterdir():
        assert png.read_bytes() == (b / "figures" / png.name).read_bytes()
    assert not list(a.glob("**/*.tmp"))          # atomic writes leave no temporary files


@pytest.mark.parametrize("workers", ["1", "2"])
def test_interrupted_run_keeps_completed_sections(tmp_path, monkeypatch, workers):
    """A failure in the runs keeps the finished sections on disk and lists what is missing.

    Serially (1 worker) the build stops at the failure, so the laws section after the runs is missing
    too; in parallel the pool sections (the laws included) are computed anyway and kept."""
    from ctilc_runtime.report import build as rep
    from ilc_analysis.exceptions import SimulationDiverged

    def boom(*_a, **_k):
        raise SimulationDiverged("forced for the test", joint=3, iteration=1, time_s=0.5)

    monkeypatch.setattr(rep, "_runs", boom)
    monkeypatch.setenv("CTILC_REPORT_WORKERS", workers)
    out = io.StringIO()
    assert main(["reproduce", "--quick", "--out", str(tmp_path)], out=out) == 1
    d = json.loads((tmp_path / "report.json").read_text())
    kept = {"lemma", "dob", "audit", "analysis"} | ({"laws"} if workers == "2" else set())
    assert d["missing"] == (["runs"] if workers == "2" else ["runs", "laws"]) and "joint 3" in d["error"]
    assert {p.name for p in (tmp_path / "sections").iterdir()} == {f"{n}.json" for n in kept}
    assert "missing sections: runs" in out.getvalue()
