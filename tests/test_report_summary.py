"""The report's headline of an incomplete report (review finding: with no section computed it read
"Margins below threshold: 0 (none)").  Reference: the sections given, by hand."""

from __future__ import annotations

from ctilc_runtime.report.summary import summarize


def test_missing_margin_sources_are_named_not_read_as_none():
    s = summarize({}, {}, ["lemma", "dob", "audit", "analysis", "runs", "laws"], "interrupted")
    assert s["margins_unknown"] == ["lemma", "dob", "analysis"] and not s["complete"]
    line = next(x for x in s["headline"] if x.startswith("Margins below threshold"))
    assert line == "Margins below threshold: not known (missing lemma, dob, analysis)"
    full = summarize({"lemma": {}, "dob": {}, "analysis": {}}, {"lemma": True, "dob": True, "analysis": True}, [])
    assert full["margins_unknown"] == []
    assert any(x == "Margins below threshold: 0 (none)" for x in full["headline"])
