"""`ctilc reproduce`: parallel and serial section builds give the same report; --quick keeps every section.

The reference is the serial build (``CTILC_REPORT_WORKERS=1``: every section in this process, one after
the other, as before issue 17); the parallel build computes the pool sections in worker processes.
"""

from __future__ import annotations

import io
import json

import pytest

from ctilc_runtime.cli import main
from ctilc_runtime.report import build


@pytest.fixture(scope="module")
def serial_and_parallel(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    out = {}
    try:
        for label, workers in (("serial", "1"), ("parallel", "2")):
            mp.setenv("CTILC_REPORT_WORKERS", workers)
            d = tmp_path_factory.mktemp(label)
            code = main(["reproduce", "--quick", "--out", str(d)], out=io.StringIO())
            out[label] = (code, d)
    finally:
        mp.undo()
    return out


@pytest.mark.slow
def test_serial_and_parallel_reports_are_identical(serial_and_parallel):
    (c1, a), (c2, b) = serial_and_parallel["serial"], serial_and_parallel["parallel"]
    assert c1 == c2 == 0                  # every deciding verdict holds: the coupled arm converges (monotone from trial 3)
    for name in ("report.json", "report.md", "report.html"):
        assert (a / name).read_text() == (b / name).read_text(), name
    assert sorted(p.name for p in (a / "sections").iterdir()) == sorted(p.name for p in (b / "sections").iterdir())
    for png in (a / "figures").iterdir():
        assert png.read_bytes() == (b / "figures" / png.name).read_bytes(), png.name


@pytest.mark.slow
def test_quick_report_has_every_section(serial_and_parallel):
    _, d = serial_and_parallel["parallel"]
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
