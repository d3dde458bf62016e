"""Figures of ``ctilc run``: Fig. 7 (RMS vs iteration), Fig. 8 (error vs time), Table 1.

Computation lives in :mod:`ctilc_runtime.experiment.run`; these functions only
draw (Agg backend) and return a ``Figure``; :func:`write_run_figures` saves
them deterministically.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ctilc_runtime.report.figures import joint_axes, save_png  # noqa: E402

__all__ = ["rms_vs_iteration_figure", "error_vs_time_figure", "table1_figure", "write_run_figures"]

_COLORS = {"CT": "tab:gray", "CT+DOB": "tab:blue", "CT+DOB+Ctrl-ILC": "tab:red", "CT+DOB+Cmd-ILC": "tab:green"}


def rms_vs_iteration_figure(configurations: dict[str, Any]) -> Figure:
    """Fig. 7: RMS error (deg) per iteration and joint; measured (markers) and predicted (dashed).

    ``configurations`` is the ``"configurations"`` entry of the run's JSON.
    CT and CT+DOB are horizontal lines, the non-repetitive floor a grey band edge.
    """
    n = len(configurations["CT"]["rms_deg"][0])
    fig, axes = joint_axes(n, panel_in=(3.7, 3.0))
    for j, ax in enumerate(axes):
        for name in ("CT+DOB+Ctrl-ILC", "CT+DOB+Cmd-ILC"):
            c = configurations[name]
            meas = [row[j] for row in c["rms_deg"]]
            ax.plot(range(len(meas)), meas, "o-" if "Ctrl" in name else "s-", ms=3.5, color=_COLORS[name],
                    label=f"{name.split('+')[-1]} measured")
            pred = [row[j] for row in c["validation"]["predicted_rms_deg"]]
            ax.plot(range(len(pred)), pred, "--", color=_COLORS[name], lw=1.0, label=f"{name.split('+')[-1]} predicted")
        for name in ("CT", "CT+DOB"):
            ax.axhline(configurations[name]["rms_deg"][0][j], color=_COLORS[name], lw=0.9, ls=":", label=name)
        floor = configurations["CT+DOB+Ctrl-ILC"]["validation"]["floor_rms_deg"][j]
        ax.axhline(floor, color="k", lw=0.7, ls="-.", label="non-repetitive floor")
        ax.set_yscale("log")
        ax.set_title(f"joint {j + 1}", fontsize=9)
        ax.set_xlabel("iteration")
        ax.set_ylabel("RMS error (deg)")
        ax.grid(True, which="both", lw=0.3)
    axes[0].legend(fontsize=6, loc="upper right")
    fig.suptitle("RMS tracking error vs iteration (cf. the paper's Fig. 7)", fontsize=10)
    fig.tight_layout()
    return fig


def error_vs_time_figure(time_s: np.ndarray, errors_rad: dict[str, np.ndarray], *, iteration: int) -> Figure:
    """Fig. 8: tracking error (deg) vs time of the four configurations, one panel per joint."""
    n = next(iter(errors_rad.values())).shape[1]
    fig, axes = plt.subplots(n, 1, figsize=(9.0, 1.85 * n), sharex=True, squeeze=False)
    for j, ax in enumerate(axes[:, 0]):
        for name, e in errors_rad.items():
            ax.plot(time_s, np.degrees(e[:, j]), lw=0.7, color=_COLORS.get(name), label=name)
        ax.set_ylabel(f"joint {j + 1}\n(deg)", fontsize=8)
        ax.grid(True, lw=0.3)
    axes[0, 0].legend(fontsize=7, ncol=4, loc="upper right")
    axes[-1, 0].set_xlabel("time (s)")
    fig.suptitle(f"Tracking error vs time, ILC at iteration {iteration} (cf. the paper's Fig. 8)", fontsize=10)
    fig.tight_layout()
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
    fig, ax = plt.subplots(figsize=(10.0, 0.2 * len(rows) + 0.5))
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
