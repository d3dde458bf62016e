"""`ctilc reproduce --quick`: report files, required keys, self-contained HTML, determinism, and the same
report from a serial and a parallel section build.

One fixture builds the report twice: serially (``CTILC_REPORT_WORKERS=1``: every section in this process,
one after the other) and in parallel (the pool sections in worker processes).  The two reports being
identical byte for byte shows both that a regeneration is deterministic and that the parallel build changes
nothing (two runs, not four: the suite's time).
"""

import io
import json
import re

import pytest

from ctilc_runtime.cli import main
from ctilc_runtime.report import build


#: Sections of the module's first serial build, kept to serve the failure tests (``_SERVE["on"]``): those
#: test what the build keeps when the runs fail or are interrupted, not how the other sections are computed,
#: which ``two_runs`` checks.  A pool worker is forked from this process, so it sees the same memo.
_MEMO: dict = {}
_SERVE = {"on": False}
_POOL_SECTIONS = ("_lemma", "_dob", "_audit", "_analysis", "_laws")


@pytest.fixture(scope="module", autouse=True)
def _section_memo():
    from ctilc_runtime.report import build as rep

    mp = pytest.MonkeyPatch()
    for name in _POOL_SECTIONS:
        def memo(config, ctx=None, *, _real=getattr(rep, name), _name=name):
            if _SERVE["on"] and _name in _MEMO:
                return _MEMO[_name]
            section = _real(config, ctx)
            _MEMO.setdefault(_name, section)
            return section
        mp.setattr(rep, name, memo)
    yield
    mp.undo()


@pytest.fixture
def served(monkeypatch):
    """The other sections from the memo when it holds them (else computed, and the test is only slower)."""
    monkeypatch.setitem(_SERVE, "on", True)


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    """(exit codes, serial report folder, parallel report folder)."""
    mp = pytest.MonkeyPatch()
    codes, dirs = [], []
    try:
        for label, workers in (("serial", "1"), ("parallel", "2")):
            mp.setenv("CTILC_REPORT_WORKERS", workers)
            d = tmp_path_factory.mktemp(label)
            codes.append(main(["reproduce", "--quick", "--out", str(d)], out=io.StringIO()))
            dirs.append(d)
    finally:
        mp.undo()
    return codes, dirs[0], dirs[1]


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
    coupled = next(v for v in s["verdict"] if v["topic"] == "coupled arm")
    assert coupled["text"] in s["headline"] and coupled["holds"] is True and coupled["monotone"] is False
    assert "not monotonically" in coupled["text"] and "control-based: the error can grow by up to" in coupled["text"]
    assert "monotone from trial" in coupled["text"] and "‖Q(I − zLP_W)‖∞ ≤" in coupled["text"]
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
    for name in ("report.json", "report.md", "report.html"):      # serial and parallel builds, byte for byte
        assert (a / name).read_text() == (b / name).read_text(), name
    assert sorted(p.name for p in (a / "sections").iterdir()) == sorted(p.name for p in (b / "sections").iterdir())
    for png in (a / "figures").iterdir():
        assert png.read_bytes() == (b / "figures" / png.name).read_bytes(), png.name
    assert not list(a.glob("**/*.tmp"))          # atomic writes leave no temporary files


@pytest.mark.parametrize("workers", ["1", "2"])
def test_interrupted_run_keeps_completed_sections(tmp_path, monkeypatch, workers, two_runs, served):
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


def test_interrupt_in_parallel_ends_the_pool_and_keeps_what_finished(tmp_path, monkeypatch, two_runs, served):
    """Ctrl-C while the runs compute here and the laws in the pool: exit 130 at once, the pool's worker that
    computes the laws is ended (not waited for, not left running), the sections that finished are kept."""
    import multiprocessing
    import time

    from ctilc_runtime.report import build as rep

    def interrupted(*_a, **_k):
        time.sleep(3.0)                      # the served pool sections finish meanwhile
        raise KeyboardInterrupt

    def endless_laws(*_a, **_k):             # runs in a forked pool worker
        time.sleep(600.0)

    monkeypatch.setattr(rep, "_runs", interrupted)
    monkeypatch.setattr(rep, "_laws", endless_laws)
    monkeypatch.setenv("CTILC_REPORT_WORKERS", "2")
    out = io.StringIO()
    t0 = time.monotonic()
    assert main(["reproduce", "--quick", "--out", str(tmp_path)], out=out) == 130
    assert time.monotonic() - t0 < 60.0      # the quick report's other sections: ~1 s when served
    d = json.loads((tmp_path / "report.json").read_text())
    assert d["summary"]["complete"] is False and d["missing"] == ["runs", "laws"]
    assert "interrupted during runs, laws" in d["error"]
    kept = {p.stem for p in (tmp_path / "sections").iterdir()}
    assert kept == set(build.SECTION_ORDER) - {"runs", "laws"}
    deadline = time.monotonic() + 10.0
    while multiprocessing.active_children() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert multiprocessing.active_children() == []


@pytest.mark.slow
def test_quick_report_has_every_section(two_runs):
    _, _, d = two_runs
    rep = json.loads((d / "report.json").read_text())
    assert rep["missing"] == [] and set(build.SECTION_ORDER) <= set(rep)
    assert {p.stem for p in (d / "sections").iterdir()} == set(build.SECTION_ORDER)
    timing = json.loads((d / "timing.json").read_text())["sections_wall_s"]
    assert set(timing) == set(build.SECTION_ORDER) and all(v > 0 for v in timing.values())
    # The quick setup is the documented one: 3 iterations of a 2 s trajectory, coarser DOB scans.
    assert rep["config"]["experiment"]["iterations"] == 3 and rep["config"]["experiment"]["duration_s"] == 2.0
    assert rep["dob"]["scan"] == {"n_grid": 20, "rtol": 1e-3, "margin_sweep_points": 16}
    assert rep["runs"]["configurations"] and rep["analysis"]["joints"] and rep["lemma"]["proven"]


def test_section_list_is_data():
    """Every section is one SectionSpec whose builder resolves; the runs alone run in this process."""
    import importlib

    assert build.SECTION_ORDER == tuple(s.name for s in build.SECTIONS)
    assert len(set(build.SECTION_ORDER)) == len(build.SECTIONS)
    for spec in build.SECTIONS:
        mod, _, func = spec.builder.partition(":")
        assert callable(getattr(importlib.import_module(mod), func))
    assert [s.name for s in build.SECTIONS if s.in_process] == ["runs"]


def test_workers_default_and_override(monkeypatch):
    import os

    monkeypatch.delenv("CTILC_REPORT_WORKERS", raising=False)
    assert build.section_workers(4) == max(1, min(os.cpu_count() or 1, 4))
    assert build.section_workers(1) == 1
    monkeypatch.setenv("CTILC_REPORT_WORKERS", "3")
    assert build.section_workers(4) == 3
    monkeypatch.setenv("CTILC_REPORT_WORKERS", "0")
    from ilc_analysis.exceptions import InvalidParameter

    with pytest.raises(InvalidParameter, match="CTILC_REPORT_WORKERS"):
        build.section_workers(4)


@pytest.mark.slow
def test_verdict_box_three_lines_three_blocks_and_the_matrix(two_runs):
    _, a, _ = two_runs
    s = json.loads((a / "report.json").read_text())["summary"]
    assert s["title"].startswith("RA605: paper's setup") and s["paper_arm"] is True
    assert [v["topic"] for v in s["verdict"]] == ["per-joint convergence", "coupled arm", "runs against prediction"]
    per_joint, _, runs = s["verdict"]
    worst = max((j["ilc"][k]["sampled"]["hinf_upper"], j["joint"]) for j in json.loads(
        (a / "report.json").read_text())["analysis"]["joints"] for k in ("control", "command"))
    assert per_joint["worst_joint"] == worst[1] and per_joint["worst_hinf_upper"] == worst[0]
    assert runs["text"].startswith("Runs against prediction: 12 of 12 validated") and runs["model"] == "ltv"
    assert set(s["blocks"]) == {"paper", "stricter", "simulation"}
    audit = next(i for i in s["blocks"]["paper"] if i["text"].startswith("Equation audit"))
    merged = [i["ids"] for i in audit["items"]]
    assert sorted(x for ids in merged for x in ids) == sorted(s["audit"]["ids"])        # every id, once
    assert ["ilc_ctrl_update", "ilc_cmd_update"] in merged                               # twins merged
    assert {tuple(i["ids"]) for i in audit["items"] if i["ocr_suspect"]} == {("eq3",), ("remark_filters",)}
    assert not any("Coupled" in i["text"] for i in s["blocks"]["paper"])                # kept apart
    m = s["matrix"]
    assert [r["joint"] for r in m["rows"]] == [1, 2, 3, 4, 5, 6]
    assert all(set(r["cells"]) == {c["id"] for c in m["columns"]} for r in m["rows"])
    assert all(r["cells"]["run_control"]["value"] == "validated" for r in m["rows"])


@pytest.mark.slow
def test_tables_mathematics_and_figures_of_the_written_report(two_runs):
    from test_report_rendering import ascii_math_in_prose, ragged_html_tables, ragged_md_tables

    from ctilc_runtime.report.captions import KEY_FIGURES

    _, a, _ = two_runs
    md, html = (a / "report.md").read_text(), (a / "report.html").read_text()
    assert ragged_md_tables(md) == [] and ragged_html_tables(html) == []
    assert ascii_math_in_prose(md) == []
    assert "class='unrendered'" not in html
    figures = sorted(p.name for p in (a / "figures").iterdir())
    assert set(KEY_FIGURES) <= set(figures)
    for name in figures:                                   # every figure referenced from report.md, once
        assert md.count(f"](figures/{name})") == 1, name
    first_section = html.index("<section id='lemma'")
    for name in KEY_FIGURES:                               # the key figures come before the folded sections
        assert html.index(f"id='fig-{name[:-4]}'") < first_section
    assert html.count("<details>") >= 8                    # six sections, provenance, configuration


@pytest.mark.slow
def test_for_another_arm_the_paper_audit_is_one_line_with_a_link(two_runs):
    from ctilc_runtime.report.summary import summarize

    _, a, _ = two_runs
    d = json.loads((a / "report.json").read_text())
    names = [n for n in build.SECTION_ORDER if n in d]
    config = json.loads(json.dumps(d["config"]))
    config["robot"]["model"] = "ur5"
    s = summarize({n: d[n] for n in names}, d["summary"]["sections"], [], config=config)
    assert s["title"].startswith("ur5: own setup") and s["paper_arm"] is False
    audit = [i for i in s["blocks"]["paper"] if "printed equations" in i["text"]]
    assert len(audit) == 1 and audit[0]["link"] == "#audit" and "items" not in audit[0]
    assert audit[0]["text"].startswith("The paper's printed equations (the same for every arm): 12 of 27 disagree")
    assert not any(line.startswith("Paper finding") for line in s["headline"])
    assert s["verdict"] == d["summary"]["verdict"]        # the arm changes the audit line, not the verdict
