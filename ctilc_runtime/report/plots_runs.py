"""Figures of ``ctilc run``: Fig. 7 (RMS vs iteration), Fig. 8 (error vs time), Table 1.

Computation lives in :mod:`ctilc_runtime.experiment.run`; these functions only
draw (Agg backend) and return a ``Figure``; :func:`write_run_figures` saves
them deterministically.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from ctilc_runtime.report.figures import DPI, Margins, envelope, fixed_grid, save_png  # noqa: E402

__all__ = ["rms_vs_iteration_figure", "error_vs_time_figure", "table1_figure", "write_run_figures"]

_COLORS = {"CT": "tab:gray", "CT+DOB": "tab:blue", "CT+DOB+Ctrl-ILC": "tab:red", "CT+DOB+Cmd-ILC": "tab:green"}


#: Line style, marker and horizontal offset (iterations) per ILC configuration, so coinciding curves stay visible.
_ILC_STYLE = {"CT+DOB+Ctrl-ILC": ("-", "o", -0.08, "full"), "CT+DOB+Cmd-ILC": ("--", "s", 0.08, "none")}
#: Line style per configuration in Fig. 8 (drawn CT first, Ctrl-ILC last and thickest, so none hides another).
_TIME_STYLE = {"CT": ("-", 0.7, 1), "CT+DOB": ("-.", 0.8, 2), "CT+DOB+Cmd-ILC": ("--", 1.0, 3),
               "CT+DOB+Ctrl-ILC": (":", 1.4, 4)}


#: Fig. 7 grid: log tick labels + y label beside each panel, x label + title between rows, 3-row legend below.
_FIG7_MARGINS = Margins(left_in=1.05, right_in=0.15, bottom_in=1.05, top_in=0.55, wspace_in=1.05, hspace_in=0.8)
#: Fig. 8 column: two-line y label, shared time axis, 1-row legend below.
_FIG8_MARGINS = Margins(left_in=0.9, right_in=0.15, bottom_in=0.85, top_in=0.4, wspace_in=0.0, hspace_in=0.15)
_FIG8_PANEL_W_IN = 7.9


def _n_joints(configurations: dict[str, Any]) -> int:
    return len(next(iter(configurations.values()))["rms_deg"][0])


def rms_vs_iteration_figure(configurations: dict[str, Any]) -> Figure:
    """Fig. 7: RMS error (deg) per iteration and joint; measured (markers) and predicted (thin).

    ``configurations`` is the ``"configurations"`` entry of the run's JSON.
    CT and CT+DOB are horizontal lines, the non-repetitive floor dash-dotted.
    Ctrl-ILC (filled circles, solid) and Cmd-ILC (open squares, dashed) are
    offset by +-0.08 iteration so that coinciding values stay visible.
    """
    n = _n_joints(configurations)
    cols = min(3, n)
    rows = int(np.ceil(n / cols))
    fig, axes = fixed_grid(rows, cols, panel_w_in=3.2, panel_h_in=2.3, margins=_FIG7_MARGINS)
    for j, ax in enumerate(axes.flat[:n]):
        for name, (ls, marker, dx, fill) in _ILC_STYLE.items():
            c = configurations[name]
            meas = [row[j] for row in c["rms_deg"]]
            short = name.split("+")[-1]
            ax.plot(np.arange(len(meas)) + dx, meas, ls=ls, marker=marker, ms=4.5, fillstyle=fill,
                    color=_COLORS[name], label=f"{short} measured")
            pred = [row[j] for row in c["validation"]["predicted_rms_deg"]]
            ax.plot(np.arange(len(pred)) + dx, pred, ls=ls, color=_COLORS[name], lw=0.7, alpha=0.6,
                    marker="+", ms=4, label=f"{short} predicted")
        for name, ls in (("CT", ":"), ("CT+DOB", (0, (4, 2)))):
            ax.axhline(configurations[name]["rms_deg"][0][j], color=_COLORS[name], lw=1.0, ls=ls, label=name)
        floor = configurations["CT+DOB+Ctrl-ILC"]["validation"]["floor_rms_deg"][j]
        ax.axhline(floor, color="k", lw=0.7, ls="-.", label="non-repetitive floor")
        ax.set_yscale("log")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))       # iterations are integers
        ax.set_title(f"joint {j + 1}", fontsize=9)
        ax.set_xlabel("ILC iteration")
        ax.set_ylabel("RMS tracking error (deg)")
        ax.grid(True, which="both", lw=0.3)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", bbox_to_anchor=(0.5, 0.005), ncol=4, fontsize=8)
    fig.suptitle("RMS tracking error vs iteration (cf. the paper's Fig. 7)", fontsize=10)
    return fig


def error_vs_time_figure(time_s: np.ndarray, errors_rad: dict[str, np.ndarray], *, iteration: int) -> Figure:
    """Fig. 8: tracking error (deg) vs time of the four configurations, one panel per joint.

    Each configuration has its own line style and width, and Ctrl-ILC is
    drawn last, so it cannot hide under Cmd-ILC where the two coincide.
    """
    n = next(iter(errors_rad.values())).shape[1]
    fig, axes = fixed_grid(n, 1, panel_w_in=_FIG8_PANEL_W_IN, panel_h_in=1.3, margins=_FIG8_MARGINS, sharex=True)
    columns = int(_FIG8_PANEL_W_IN * DPI)
    order = sorted(errors_rad, key=lambda k: _TIME_STYLE.get(k, ("-", 0.7, 0))[2])
    for j, ax in enumerate(axes[:, 0]):
        for name in order:
            ls, lw, z = _TIME_STYLE.get(name, ("-", 0.7, 0))
            # Min/max envelope at 2 points per pixel column: every peak drawn, a tenth of the vertices.
            t_plot, e_plot = envelope(time_s, np.degrees(errors_rad[name][:, j]), n_columns=columns)
            ax.plot(t_plot, e_plot, ls=ls, lw=lw, zorder=z, color=_COLORS.get(name),
                    label=name)
        ax.set_ylabel(f"joint {j + 1}\nerror (deg)", fontsize=8)
        ax.grid(True, lw=0.3)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", bbox_to_anchor=(0.5, 0.005), ncol=4, fontsize=8)
    axes[-1, 0].set_xlabel("time (s)")
    fig.suptitle(f"Tracking error vs time, ILC at iteration {iteration} (cf. the paper's Fig. 8)", fontsize=10)
    return fig


def table1_figure(table: dict[str, Any]) -> Figure:
    """Table 1: max and RMS error (deg) per configuration and joint, ours above the paper's."""
    rows, labels = [], []
    for name, ours in table["ours"].items():
        for metric in ("max_deg", "rms_deg"):
            tag = metric.split("_")[0].upper()
            rows.append([f"{x:.4f}" for x in ours[metric]])
            labels.append(f"{name} {tag} (ours)")
            if table.get("paper") is not None:
                rows.append([f"{x:.3f}" for x in table["paper"][name][metric]])
                labels.append(f"{name} {tag} (paper)")
    fig, axes = fixed_grid(1, 1, panel_w_in=8.6, panel_h_in=0.2 * len(rows), margins=Margins(
        left_in=2.1, right_in=0.2, bottom_in=0.1, top_in=0.45))
    ax = axes[0, 0]
    ax.axis("off")
    tab = ax.table(cellText=rows, rowLabels=labels, colLabels=[f"joint {i}" for i in range(1, len(rows[0]) + 1)],
                   bbox=[0.0, 0.0, 1.0, 1.0])
    tab.auto_set_font_size(False)
    tab.set_fontsize(7)
    for (r, _), cell in tab.get_celld().items():
        if r > 0 and labels[r - 1].endswith("(paper)"):
            cell.set_facecolor("#eeeeee")
    ax.set_title(f"Table 1 at iteration {table['iteration']}: max and RMS tracking error (deg)", fontsize=9)
    return fig


def write_run_figures(result: Any, out_dir: str | Path) -> list[str]:
    """Save Fig. 7, Fig. 8 and Table 1 of an :class:`~ctilc_runtime.experiment.run.ExperimentResult`."""
    out = Path(out_dir)
    data = {k: v.to_dict() for k, v in result.configurations.items()}
    figs: Sequence[tuple[str, Figure]] = (
        ("fig7_rms_vs_iteration.png", rms_vs_iteration_figure(data)),
        ("fig8_error_vs_time.png", error_vs_time_figure(result.time_s, result.errors_rad, iteration=result.table_trial)),
        ("table1.png", table1_figure(result.table)),
    )
    paths = []
    for name, fig in figs:
        save_png(fig, out / name)
        paths.append(str(out / name))
    return paths
