"""Every figure: labelled axes with units, legends of visible curves only, PNGs of sensible size and not blank.

The PNG checks decode the bytes with Pillow (independent of matplotlib's
writer) and measure the pixels: a blank or near-blank image has almost no
non-background pixels.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from ctilc_runtime.report.figures import png_bytes

REFERENCE = Path(__file__).resolve().parents[1] / "reports" / "ra605_paper" / "figures"
UNIT = ("(Hz)", "(deg)", "(dB)", "(s)", "-)", "Re z", "Im z", "rad)", "iteration")


def _check_png(data: bytes, *, min_w: int = 400, min_h: int = 250) -> None:
    img = Image.open(io.BytesIO(data))
    img.load()
    assert img.format == "PNG"
    w, h = img.size
    assert w >= min_w and h >= min_h and w <= 4000 and h <= 4000, img.size
    px = np.asarray(img.convert("L"), dtype=np.float64)
    # Non-blank: more than 2 % of the pixels differ from the background (white) and the image has contrast.
    assert np.mean(px < 245) > 0.02, np.mean(px < 245)
    assert px.std() > 10.0


def _check_axes(fig) -> None:
    """Every visible main axes has labelled x and y axes naming a unit; legends list only drawn artists."""
    main = [a for a in fig.axes if a.get_visible() and a.get_label() != "<colorbar>" and a.get_axes_locator() is None
            and not a.get_label().startswith("inset")]
    parents = {id(child) for a in fig.axes for child in a.child_axes}
    for ax in main:
        if id(ax) in parents or ax.axison is False:
            continue
        xl, yl = ax.get_xlabel(), ax.get_ylabel()
        assert xl and yl, (ax.get_title(), xl, yl)
        assert any(u in xl for u in UNIT) or "omega" in xl, xl
        assert any(u in yl for u in UNIT) or "zeta" in yl, yl
    legends = [a.get_legend() for a in fig.axes if a.get_legend() is not None] + list(fig.legends)
    drawn = {line.get_label() for a in fig.axes for line in a.get_lines() if len(line.get_xdata())}
    for leg in legends:
        for text in leg.get_texts():
            label = text.get_text()
            assert label in drawn or "below axis floor" in label or label.startswith("limit"), label


@pytest.fixture(scope="module")
def config():
    from ctilc_runtime.experiment.runtime_config import load_runtime_config

    return load_runtime_config(None, [])


def test_robust_filter_and_pole_zero_figures(config):
    from ctilc_runtime.report.plots_analysis import pole_zero_figure, robust_filter_figure

    for make in (robust_filter_figure, pole_zero_figure):
        fig = make(config)
        _check_axes(fig)
        _check_png(png_bytes(fig))


def test_pole_zero_map_has_a_zoom_inset_at_one_per_joint(config):
    from ctilc_runtime.report.plots_analysis import pole_zero_figure

    fig = pole_zero_figure(config)
    n = len(config.get("pd.kp"))
    insets = [c for a in fig.axes for c in a.child_axes]
    assert len(insets) == n
    for ins in insets:
        lo, hi = ins.get_xlim()
        assert lo < 1.0 < hi and hi - lo < 0.5          # a zoom, around z = 1


def test_ilc_condition_names_the_curves_below_the_axis_floor(config):
    from ctilc_runtime.experiment.arm_plants import arm_plant_set
    from ctilc_runtime.report.plots_analysis import AXIS_FLOOR_DB, ilc_condition_figure

    fig = ilc_condition_figure(config, plant_set=arm_plant_set(config))
    _check_axes(fig)
    labels = [t.get_text() for leg in fig.legends for t in leg.get_texts()]
    assert "control, nominal: below axis floor" in labels       # zLP = 1 on the nominal plant: |.| ~ 1e-16
    for ax in fig.axes:                                          # dB, as every frequency-response figure
        assert ax.get_ylim()[0] == pytest.approx(AXIS_FLOOR_DB) and "(dB)" in ax.get_ylabel()
        assert ax.xaxis.get_tick_params()["labelbottom"]         # shared frequency axis labelled on every panel
    _check_png(png_bytes(fig))


def test_dob_figures_group_equal_filters_and_reach_the_stability_limit():
    from ilc_analysis.dob.observer import design_q
    from ilc_analysis.dob.cutoff import max_stable_cutoff, margin_sweep
    from ilc_analysis.systems.pd_loops import PdGains
    from ctilc_runtime.report.plots_dob import margin_figure, sensitivity_figure

    fig = sensitivity_figure([design_q(2, c) for c in (15.0, 15.0, 8.0)])
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels == ["joints 1, 2, 15 Hz", "joint 3, 8 Hz", "0 dB"]
    _check_axes(fig)
    _check_png(png_bytes(fig))

    gains = PdGains(kp=3600.0, kd=120.0)
    bound = max_stable_cutoff(gains, order=2, dt_s=1e-3, alpha_min=0.5, alpha_max=2.0)
    sweep = margin_sweep(gains, np.geomspace(1.0, 1.25 * bound.max_stable_cutoff_hz, 12), order=2, dt_s=1e-3,
                         alpha_min=0.5, alpha_max=2.0)
    assert not np.isfinite(sweep.worst_phase_margin_deg[-1])    # the sweep passes the limit
    fig = margin_figure([sweep], bounds=[bound], cutoffs_hz=[15.0], phase_margin_deg=30.0)
    _check_axes(fig)
    marks = [ln for ln in fig.axes[0].get_lines() if ln.get_marker() == "x"]
    assert marks                                               # where the worst-case curve ends
    _check_png(png_bytes(fig))


def _fake_run(n_joints: int, n_iter: int = 4):
    rng = np.random.default_rng(0)
    confs = {}
    for name in ("CT", "CT+DOB", "CT+DOB+Ctrl-ILC", "CT+DOB+Cmd-ILC"):
        rms = [[0.1 / (k + 1) for _ in range(n_joints)] for k in range(n_iter)]
        confs[name] = {"rms_deg": rms, "validation": {"predicted_rms_deg": rms,
                                                      "floor_rms_deg": [0.001] * n_joints}}
    t = np.arange(500) * 1e-3
    errors = {name: 1e-3 * rng.standard_normal((t.size, n_joints)) for name in confs}
    table = {"iteration": n_iter - 1, "ours": {}, "paper": {}}
    for name in confs:
        table["ours"][name] = {"max_deg": [0.1] * n_joints, "rms_deg": [0.05] * n_joints}
        table["paper"][name] = {"max_deg": [0.2] * n_joints, "rms_deg": [0.1] * n_joints}
    return confs, t, errors, table


@pytest.mark.parametrize("n_joints", [2, 6, 7])
def test_run_figures_for_any_number_of_joints(n_joints):
    from ctilc_runtime.report.plots_runs import error_vs_time_figure, rms_vs_iteration_figure, table1_figure

    confs, t, errors, table = _fake_run(n_joints)
    fig7 = rms_vs_iteration_figure(confs)
    assert sum(a.get_visible() for a in fig7.axes) == n_joints
    _check_axes(fig7)
    ctrl = [ln for ln in fig7.axes[0].get_lines() if ln.get_label() == "Ctrl-ILC measured"][0]
    cmd = [ln for ln in fig7.axes[0].get_lines() if ln.get_label() == "Cmd-ILC measured"][0]
    assert ctrl.get_marker() != cmd.get_marker() and ctrl.get_linestyle() != cmd.get_linestyle()
    assert not np.allclose(ctrl.get_xdata(), cmd.get_xdata())   # offset: equal values stay visible
    _check_png(png_bytes(fig7))
    fig8 = error_vs_time_figure(t, errors, iteration=3)
    assert len(fig8.axes) == n_joints
    styles = {ln.get_label(): (ln.get_linestyle(), ln.get_linewidth()) for ln in fig8.axes[0].get_lines()}
    assert len(set(styles.values())) == 4
    _check_png(png_bytes(fig8))
    _check_png(png_bytes(table1_figure(table)), min_h=100)


def test_region_figure_layout():
    from ilc_analysis.verdicts.min_phase_region import minimum_phase_region
    from ctilc_runtime.report.plots_region import region_figure

    maps = [minimum_phase_region("G", m, n_zeta=5, n_wn_t=7) for m in ("impulse", "zoh")]
    fig = region_figure(maps)
    assert fig.get_layout_engine() is not None                 # constrained: colour bars do not overlap
    _check_axes(fig)
    _check_png(png_bytes(fig))


@pytest.mark.parametrize("name", sorted(p.name for p in REFERENCE.glob("*.png")))
def test_reference_report_pngs_are_not_blank(name):
    _check_png((REFERENCE / name).read_bytes(), min_h=100)


def test_reference_report_has_every_figure():
    expected = {"dob_margins.png", "dob_sensitivity.png", "fig7_rms_vs_iteration.png", "fig8_error_vs_time.png",
                "ilc_condition.png", "pole_zero.png", "robust_filters.png", "table1.png", "loop_bode.png",
                "zlp_disc.png", "coupled_sigma.png", "contraction_prediction.png"}
    assert expected <= {p.name for p in REFERENCE.glob("*.png")}
