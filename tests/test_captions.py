"""Every caption is true to its figure: each curve a caption names is drawn, in the style the caption gives.

Captions name curves by their legend labels in ‘single quotes’, optionally with a style in parentheses
(:mod:`ctilc_runtime.report.captions`).  Each report figure is built here from cheap inputs (the paper's
configuration on a 2 s trial, a two-sample plant set instead of the arm's, synthetic runs, the reference
report's validation) and every named label must belong to a line with data; the reference is the
figure's own artists (matplotlib's ``Line2D`` labels and styles), not the caption text.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from ctilc_runtime.report.captions import CAPTIONS, KEY_FIGURES, caption, named_curves

REFERENCE = Path(__file__).resolve().parents[1] / "reports" / "ra605_paper" / "report.json"


def problems(fig, text: str) -> list[str]:
    """What ``text`` says about ``fig`` that is not drawn (empty: the caption is true to the figure)."""
    axes = list(fig.axes) + [c for a in fig.axes for c in a.child_axes]
    lines = [ln for ax in axes for ln in ax.get_lines()]
    out = []
    for label, style in named_curves(text):
        drawn = [ln for ln in lines if ln.get_label() == label and len(ln.get_xdata())]
        if not drawn:
            out.append(f"{label!r} is not drawn")
        elif style is not None and not any(ln.get_linestyle() == style for ln in drawn):
            out.append(f"{label!r} is not drawn {style!r} (drawn {sorted({ln.get_linestyle() for ln in drawn})})")
    return out


@pytest.fixture(scope="module")
def inputs():
    """(config, plant set, analysis) of the paper's setup on a 2 s trial with a two-sample plant set."""
    from ctilc_runtime.experiment.runtime_config import load_runtime_config
    from ilc_analysis.analysis import analyze
    from ilc_analysis.verdicts.plant_set import PlantSet

    config = load_runtime_config(None, ["experiment.duration_s=2.0"])
    lo = np.array([1.50, 1.26, 1.72, 1.33, 1.55, 1.25])          # the arm's ranges, rounded
    hi = lo + 0.05
    w0 = np.diag(2.0 / (lo + hi))
    couplings = np.stack([w0 + 0.03 * np.triu(np.ones((6, 6)), 1), w0 - 0.03 * np.tril(np.ones((6, 6)), -1)])
    ps = PlantSet(tuple(lo), tuple(hi), couplings, np.array([0.0, 1.0]), 2, "test: two coupling samples")
    return config, ps, analyze(config, plant_set=ps, workers=1)


def _fake_run(n_joints: int = 6, n_iter: int = 4):
    rng = np.random.default_rng(0)
    confs = {}
    for name in ("CT", "CT+DOB", "CT+DOB+Ctrl-ILC", "CT+DOB+Cmd-ILC"):
        rms = [[0.1 / (k + 1) for _ in range(n_joints)] for k in range(n_iter)]
        confs[name] = {"rms_deg": rms, "validation": {"predicted_rms_deg": rms, "floor_rms_deg": [0.001] * n_joints}}
    t = np.arange(500) * 1e-3
    errors = {name: 1e-3 * rng.standard_normal((t.size, n_joints)) for name in confs}
    return confs, t, errors


def _figures(config, ps, analysis) -> dict:
    from ilc_analysis.dob.cutoff import margin_sweep, max_stable_cutoff
    from ilc_analysis.dob.observer import design_q
    from ilc_analysis.responses import coupled_responses, learning_loci, loop_bodes
    from ilc_analysis.systems.pd_loops import PdGains
    from ctilc_runtime.report.plots_analysis import ilc_condition_figure, pole_zero_figure, robust_filter_figure
    from ctilc_runtime.report.plots_bode import loop_bode_figure
    from ctilc_runtime.report.plots_contraction import contraction_figure
    from ctilc_runtime.report.plots_coupled import coupled_sigma_figure
    from ctilc_runtime.report.plots_dob import margin_figure, sensitivity_figure
    from ctilc_runtime.report.plots_laws import laws_rms_figure
    from ctilc_runtime.report.plots_locus import learning_locus_figure
    from ctilc_runtime.report.plots_runs import error_vs_time_figure, rms_vs_iteration_figure

    loci = learning_loci(config, analysis)
    alphas = [{k: j.ilc[k].worst_inertia_ratio for k in per} for j, per in zip(analysis.joints, loci)]
    confs, t, errors = _fake_run()
    runs = json.loads(REFERENCE.read_text())["runs"]["configurations"]
    gains = PdGains(kp=3600.0, kd=120.0)
    bound = max_stable_cutoff(gains, order=2, dt_s=1e-3, alpha_min=0.5, alpha_max=2.0)
    sweep = margin_sweep(gains, np.geomspace(1.0, 1.25 * bound.max_stable_cutoff_hz, 10), order=2, dt_s=1e-3,
                         alpha_min=0.5, alpha_max=2.0)
    per_kind = {"rms_deg": [[0.01 / (k + 1)] * 6 for k in range(4)], "floor_rms_deg": [0.001] * 6}
    return {
        "loop_bode.png": lambda: loop_bode_figure(loop_bodes(config, plant_set=ps)),
        "zlp_disc.png": lambda: learning_locus_figure(loci, alphas=alphas),
        "coupled_sigma.png": lambda: coupled_sigma_figure(coupled_responses(config, ps), conditions=analysis.coupled,
                                                          transients=analysis.transient),
        "contraction_prediction.png": lambda: contraction_figure(
            {"control": runs["CT+DOB+Ctrl-ILC"]["validation"], "command": runs["CT+DOB+Cmd-ILC"]["validation"]}),
        "ilc_condition.png": lambda: ilc_condition_figure(config, plant_set=ps),
        "robust_filters.png": lambda: robust_filter_figure(config),
        "pole_zero.png": lambda: pole_zero_figure(config),
        "dob_sensitivity.png": lambda: sensitivity_figure([design_q(2, c) for c in config.get("dob.cutoff_hz")]),
        "dob_margins.png": lambda: margin_figure([sweep], bounds=[bound], cutoffs_hz=[15.0], phase_margin_deg=30.0),
        "fig7_rms_vs_iteration.png": lambda: rms_vs_iteration_figure(confs),
        "fig8_error_vs_time.png": lambda: error_vs_time_figure(t, errors, iteration=3),
        "laws_rms_vs_iteration.png": lambda: laws_rms_figure(
            {"laws": {law: {"control": per_kind, "command": per_kind} for law in ("inversion", "p")}}),
    }


#: Figures without curves to name (a table; the region map of ``ctilc region``, a colour map).
UNNAMED = {"table1.png", "region.png"}


def test_every_report_figure_has_a_caption_naming_its_curves():
    assert set(KEY_FIGURES) <= set(CAPTIONS)
    for name, text in CAPTIONS.items():
        assert caption(name) == text
        if name not in UNNAMED:
            assert named_curves(text), name                      # at least one curve named, so checkable


@pytest.mark.parametrize("name", sorted(set(CAPTIONS) - UNNAMED))
def test_caption_names_only_curves_the_figure_draws(inputs, name):
    fig = _figures(*inputs)[name]()
    assert problems(fig, caption(name)) == []


def test_the_checker_catches_the_captions_issue_29_found_untrue(inputs):
    figs = _figures(*inputs)
    # ilc_condition.png described dotted nominal curves that are not drawn (zLP = 1: below the axis floor) ...
    assert problems(figs["ilc_condition.png"](), "‘control, nominal’ (dotted)") == ["'control, nominal' is not drawn"]
    # ... and dob_sensitivity.png named Q beside 1 - Q, drawing only 1 - Q.
    assert problems(figs["dob_sensitivity.png"](), "gain of ‘Q’ and of 1 - Q") == ["'Q' is not drawn"]
    # A named curve in the wrong style is caught too.
    assert problems(figs["loop_bode.png"](), "‘α = 1’ (dashed)")[0].startswith("'α = 1' is not drawn '--'")


def test_frequency_figures_are_in_db_with_every_panel_labelled(inputs):
    figs = _figures(*inputs)
    for name in ("loop_bode.png", "coupled_sigma.png", "ilc_condition.png", "robust_filters.png",
                 "dob_sensitivity.png"):
        fig = figs[name]()
        for ax in fig.axes:
            if not ax.get_visible() or ax.get_xlabel() != "frequency (Hz)":
                continue
            assert "(dB)" in ax.get_ylabel() or "(deg)" in ax.get_ylabel(), (name, ax.get_ylabel())
            assert ax.xaxis.get_tick_params()["labelbottom"], name   # shared axes keep their tick labels
