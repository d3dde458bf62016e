"""Warnings raised inside report sections reach the caller, pool or not (review finding: a pool section's
numeric warnings never reached the CLI's one-line ``note:``).

Reference: the warnings the two stand-in sections below raise themselves (known category, message, line).
"""

from __future__ import annotations

import warnings

import pytest

from ctilc_runtime.report import build


def _warning_section(_config, _ctx=None):
    warnings.warn("stand-in overflow in the lemma section", RuntimeWarning)
    return build.Section("lemma", {}, "")


def _quiet_section(_config, _ctx=None):
    return build.Section("audit", {}, "")


@pytest.mark.parametrize("workers", [1, 2])
def test_section_warnings_reach_the_caller(monkeypatch, workers):
    monkeypatch.setattr(build, "SECTIONS", (build.SectionSpec("lemma", f"{__name__}:_warning_section"),
                                            build.SectionSpec("audit", f"{__name__}:_quiet_section")))
    from ctilc_runtime.experiment.runtime_config import load_runtime_config

    config = load_runtime_config(None, [])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default")
        report = build.build_report(config, workers=workers)
    assert set(report.sections) == {"lemma", "audit"}
    ours = [w for w in caught if "stand-in overflow" in str(w.message)]
    assert len(ours) == 1 and ours[0].category is RuntimeWarning and ours[0].filename == __file__
    assert report.sections["lemma"].warnings and not report.sections["audit"].warnings
