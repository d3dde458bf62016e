"""Fixed figure layouts (issue 17): nothing clipped or overlapping, deterministic PNG bytes, peak-keeping decimation.

The figures are laid out once from margins in inches (no constrained/tight
layout pass); these tests check what the layout engines used to guarantee:
every text lies inside the canvas, no two panel labels overlap, and a
re-render gives the same bytes.  The decimation reference is the full line
itself (its extremes per pixel column, computed here with a plain loop).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, strategies as st

from ctilc_runtime.report.figures import FixedLayoutFigure, Margins, envelope, fixed_grid, png_bytes


def _inside(bb, w: int, h: int) -> bool:
    # 1 px slack: glyph boxes are rounded to whole pixels.
    return bb.x0 >= -1 and bb.y0 >= -1 and bb.x1 <= w + 1 and bb.y1 <= h + 1


def _check_layout(fig) -> None:
    """Each panel with everything it draws (tick labels, labels, title, legend, insets) inside the canvas and
    clear of every other panel, of the suptitle and of the figure legends."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    w, h = fig.canvas.get_width_height()
    panels = [(ax.get_title() or ax.get_ylabel(), ax.get_tightbbox(renderer))
              for ax in fig.axes if ax.get_visible()]
    extras = [("figure legend", leg.get_window_extent(renderer)) for leg in fig.legends]
    if fig._suptitle is not None and fig._suptitle.get_text():
        extras.append(("suptitle", fig._suptitle.get_window_extent(renderer)))
    for name, bb in panels + extras:
        assert _inside(bb, w, h), (name, bb.bounds, (w, h))
    for (na, ba), (nb, bb) in itertools.combinations(panels + extras, 2):
        assert not ba.overlaps(bb), (na, nb, ba.bounds, bb.bounds)


@pytest.fixture(scope="module")
def config():
    from ctilc_runtime.experiment.runtime_config import load_runtime_config

    return load_runtime_config(None, [])


def _fake_run(n_joints: int, n_iter: int = 10, n_samples: int = 4000):
    rng = np.random.default_rng(1)
    confs = {}
    for name in ("CT", "CT+DOB", "CT+DOB+Ctrl-ILC", "CT+DOB+Cmd-ILC"):
        rms = [[0.05 / (k + 1) ** 0.5 for _ in range(n_joints)] for k in range(n_iter)]
        confs[name] = {"rms_deg": rms, "validation": {"predicted_rms_deg": rms, "floor_rms_deg": [0.002] * n_joints}}
    t = np.arange(n_samples) * 1e-3
    errors = {name: 1e-3 * rng.standard_normal((t.size, n_joints)) for name in confs}
    table = {"iteration": n_iter - 1, "ours": {}, "paper": {}}
    for name in confs:
        table["ours"][name] = {"max_deg": [0.1] * n_joints, "rms_deg": [0.05] * n_joints}
        table["paper"][name] = {"max_deg": [0.2] * n_joints, "rms_deg": [0.1] * n_joints}
    return confs, t, errors, table


def _report_figures(config):
    from ilc_analysis.dob.observer import design_q
    from ilc_analysis.dob.cutoff import margin_sweep
    from ilc_analysis.systems.pd_loops import PdGains
    from ctilc_runtime.report.plots_analysis import ilc_condition_figure, pole_zero_figure, robust_filter_figure
    from ctilc_runtime.report.plots_dob import margin_figure, sensitivity_figure
    from ctilc_runtime.report.plots_runs import error_vs_time_figure, rms_vs_iteration_figure, table1_figure

    confs, t, errors, table = _fake_run(6)
    gains = [PdGains(kp=p, kd=d) for p, d in zip(config.get("pd.kp"), config.get("pd.kd"))]
    sweeps = [margin_sweep(g, np.geomspace(1.0, 250.0, 8), order=2, dt_s=1e-3, alpha_min=0.5, alpha_max=2.0)
              for g in gains]
    return {**_engineering_figures(config), "ilc_condition": lambda: ilc_condition_figure(config),
            "robust_filters": lambda: robust_filter_figure(config),
            "pole_zero": lambda: pole_zero_figure(config),
            "dob_sensitivity": lambda: sensitivity_figure([design_q(2, c) for c in config.get("dob.cutoff_hz")]),
            "dob_margins": lambda: margin_figure(sweeps, cutoffs_hz=list(config.get("dob.cutoff_hz")),
                                                 phase_margin_deg=30.0),
            "fig7": lambda: rms_vs_iteration_figure(confs),
            "fig8": lambda: error_vs_time_figure(t, errors, iteration=3),
            "table1": lambda: table1_figure(table)}


def _engineering_figures(config):
    """The issue-29 figures from cheap inputs: the configured inertia ratio, two coupling samples, the reference
    report's validation."""
    import json
    from pathlib import Path

    from ilc_analysis.analysis import _law_of, joint_plants
    from ilc_analysis.ilc.learning_locus import learning_locus
    from ilc_analysis.responses import coupled_responses, frequency_grid_hz, loop_bodes
    from ilc_analysis.verdicts.plant_set import PlantSet
    from ctilc_runtime.report.plots_bode import loop_bode_figure
    from ctilc_runtime.report.plots_contraction import contraction_figure
    from ctilc_runtime.report.plots_coupled import coupled_sigma_figure
    from ctilc_runtime.report.plots_locus import learning_locus_figure

    n = len(config.get("pd.kp"))
    lo = tuple([1.4] * n)
    ps = PlantSet(lo, tuple([1.5] * n), np.stack([np.eye(n) / 1.45, np.eye(n) / 1.45 + 0.02]), np.array([0.0, 1.0]), 2,
                  "test")
    f = frequency_grid_hz(config, 200)
    loci = [{k: learning_locus(_law_of(config, j, k, joint_plants(config, j)[1])[0],
                               joint_plants(config, j, alpha=1.45)[0].lti("u_ilc" if k == "control" else "r"), f_hz=f)
             for k in ("control", "command")} for j in range(n)]
    runs = json.loads((Path(__file__).resolve().parents[1] / "reports" / "ra605_paper" / "report.json").read_text())
    confs = runs["runs"]["configurations"]
    return {"loop_bode": lambda: loop_bode_figure(loop_bodes(config, plant_set=ps)),
            "zlp_disc": lambda: learning_locus_figure(loci, alphas=[{"control": 1.45, "command": 1.45}] * n),
            "coupled_sigma": lambda: coupled_sigma_figure(coupled_responses(config, ps, f_hz=f)),
            "contraction_prediction": lambda: contraction_figure(
                {"control": confs["CT+DOB+Ctrl-ILC"]["validation"], "command": confs["CT+DOB+Cmd-ILC"]["validation"]})}


@pytest.mark.parametrize("name", ["ilc_condition", "robust_filters", "pole_zero", "dob_sensitivity", "dob_margins",
                                  "fig7", "fig8", "table1", "loop_bode", "zlp_disc", "coupled_sigma",
                                  "contraction_prediction"])
def test_report_figures_have_unclipped_non_overlapping_labels_and_stable_bytes(config, name):
    make = _report_figures(config)[name]
    fig = make()
    # Laid out once: no layout engine (savefig would draw once more for it), no bbox_inches="tight" measuring draw.
    assert isinstance(fig, FixedLayoutFigure) and fig.get_layout_engine() is None
    _check_layout(fig)
    assert png_bytes(make()) == png_bytes(make())   # deterministic: no time-dependent metadata


def test_laws_figure_layout():
    from ctilc_runtime.report.plots_laws import laws_rms_figure

    rms = [[0.01 / (k + 1), 0.02 / (k + 1), 0.005, 0.04 / (k + 1), 0.01, 0.006] for k in range(5)]
    per_kind = {"rms_deg": rms, "floor_rms_deg": [0.001] * 6}
    data = {"laws": {law: {"control": per_kind, "command": per_kind} for law in ("inversion", "p", "pd")}}
    fig = laws_rms_figure(data)
    assert isinstance(fig, FixedLayoutFigure)
    _check_layout(fig)


def test_fixed_grid_size_follows_panels_and_margins():
    m = Margins(left_in=1.0, right_in=0.5, bottom_in=0.7, top_in=0.3, wspace_in=0.4, hspace_in=0.6)
    fig, axes = fixed_grid(2, 3, panel_w_in=2.0, panel_h_in=1.5, margins=m)
    w_in, h_in = fig.get_size_inches()
    assert w_in == pytest.approx(1.0 + 3 * 2.0 + 2 * 0.4 + 0.5) and h_in == pytest.approx(0.7 + 2 * 1.5 + 0.6 + 0.3)
    # Each panel is exactly panel_w_in x panel_h_in at its place (position in figure fractions).
    pos = axes[1, 0].get_position()
    assert pos.x0 * w_in == pytest.approx(1.0) and pos.y0 * h_in == pytest.approx(0.7)
    assert pos.width * w_in == pytest.approx(2.0) and pos.height * h_in == pytest.approx(1.5)
    right = axes[0, 2].get_position()
    assert (1 - right.x1) * w_in == pytest.approx(0.5) and (1 - right.y1) * h_in == pytest.approx(0.3)


def _column_extremes(x, y, n, lo=0.0, hi=5.0):
    """Reference: min and max of y in each of n equal-width columns of [lo, hi] (plain loop, no numpy tricks)."""
    cols: dict[int, list[float]] = {}
    for xi, yi in zip(x, y):
        c = min(int((xi - lo) / (hi - lo) * n), n - 1)
        cols.setdefault(c, []).append(yi)
    return {c: (min(v), max(v)) for c, v in cols.items()}


@given(n_samples=st.integers(min_value=2, max_value=3000), n_columns=st.integers(min_value=1, max_value=400),
       seed=st.integers(min_value=0, max_value=2**16))
def test_envelope_keeps_every_column_extreme_in_order(n_samples, n_columns, seed):
    rng = np.random.default_rng(seed)
    x = np.sort(rng.uniform(0.0, 5.0, n_samples))
    x[0], x[-1] = 0.0, 5.0
    y = rng.standard_normal(n_samples).cumsum()
    xd, yd = envelope(x, y, n_columns=n_columns)
    if n_samples <= 2 * n_columns:
        assert np.array_equal(xd, x) and np.array_equal(yd, y)
        return
    assert xd.size <= 2 * n_columns
    assert np.all(np.diff(xd) >= 0)                       # original order kept: a line, not a scatter
    # Every kept point is a point of the line, and every column's min and max are kept.
    pairs = set(zip(x.tolist(), y.tolist()))
    assert all(p in pairs for p in zip(xd.tolist(), yd.tolist()))
    ref = _column_extremes(x, y, n_columns)
    got = _column_extremes(xd, yd, n_columns)
    assert got == ref
