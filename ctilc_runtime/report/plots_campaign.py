"""Figures of a validation campaign (drawing only; the records come from
:func:`ctilc_runtime.experiment.campaign.run_campaign`).

* ``contraction_error.png``: |c_meas - c_pred| of every finished point
  against each perturbation knob (one column per knob, one row per ILC
  type; all joints, coloured by joint), with the widest band the
  validation allows at that point as a reference (``contraction_tolerance``
  of the joint, drawn as a small grey mark); diverged points have no
  contraction and are drawn as red crosses at the top.
* ``verdict_fractions.png``: per joint and type, the fraction of points
  validated / refuted / inconclusive (stacked bars).

Rendered with Agg and saved by :func:`ctilc_runtime.report.figures.save_png`
(no time-dependent metadata).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ctilc_runtime.report.figures import save_png  # noqa: E402

if TYPE_CHECKING:  # pragma: no cover
    from ctilc_runtime.experiment.campaign import CampaignResult

__all__ = ["contraction_error_figure", "verdict_fractions_figure", "write_campaign_figures"]

_KINDS = ("control", "command")
_COLORS = {"validated": "tab:green", "refuted": "tab:red", "inconclusive": "tab:orange"}


def _n_joints(records: Sequence[Mapping[str, Any]]) -> int:
    return sum(1 for k in records[0] if k.startswith("control.j") and k.endswith(".verdict")) if records else 0


def contraction_error_figure(records: Sequence[Mapping[str, Any]], knobs: Sequence[str]) -> plt.Figure:
    """|c_meas - c_pred| against every knob, per ILC type (rows) and knob (columns)."""
    n = _n_joints(records)
    fig, axes = plt.subplots(len(_KINDS), max(len(knobs), 1), figsize=(3.6 * max(len(knobs), 1), 6.4),
                             squeeze=False, sharey="row")
    cmap = plt.get_cmap("tab10")
    for r, kind in enumerate(_KINDS):
        for c, key in enumerate(knobs):
            ax = axes[r][c]
            x = np.array([float(rec[f"knob.{key}"]) for rec in records])
            for i in range(1, n + 1):
                err = np.array([abs(rec[f"{kind}.j{i}.contraction_measured"] - rec[f"{kind}.j{i}.contraction_predicted"])
                                for rec in records])
                tol = np.array([rec[f"{kind}.j{i}.contraction_tolerance"] for rec in records])
                ax.scatter(x, err, s=9, color=cmap(i - 1), label=f"J{i}" if c == 0 else None, alpha=0.8)
                ax.scatter(x, tol, s=4, color="0.6", marker="_")
            div = np.array([bool(rec["diverged"]) for rec in records])
            if div.any():
                ax.scatter(x[div], np.full(div.sum(), ax.get_ylim()[1]), marker="x", color="red", label="diverged")
            ax.set_xlabel(key)
            if c == 0:
                ax.set_ylabel(f"{kind}: |c_meas - c_pred|")
            ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=7, ncol=2)
    fig.suptitle(f"Contraction error over {len(records)} points (grey: the validation band at the point)")
    fig.tight_layout()
    return fig


def verdict_fractions_figure(by_joint: Sequence[Mapping[str, Mapping[str, float]]]) -> plt.Figure:
    """Stacked fractions validated / refuted / inconclusive per joint, one panel per ILC type."""
    fig, axes = plt.subplots(1, len(_KINDS), figsize=(9.0, 3.4), sharey=True)
    joints = np.arange(1, len(by_joint) + 1)
    for ax, kind in zip(axes, _KINDS):
        bottom = np.zeros(len(by_joint))
        for verdict, color in _COLORS.items():
            f = np.array([j[kind][verdict] for j in by_joint])
            ax.bar(joints, f, bottom=bottom, color=color, label=verdict)
            bottom += f
        ax.set_title(f"{kind} ILC")
        ax.set_xlabel("joint")
        ax.set_xticks(joints)
    axes[0].set_ylabel("fraction of points")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    return fig


def write_campaign_figures(result: "CampaignResult", out: str | Path) -> list[str]:
    """Draw both figures of ``result`` into ``out``; returns their paths (none without finished points)."""
    if not result.records:
        return []
    out = Path(out)
    paths = []
    for name, fig in (("contraction_error.png", contraction_error_figure(result.records,
                                                                         [k.key for k in result.spec.knobs])),
                      ("verdict_fractions.png", verdict_fractions_figure(result.summary()["by_joint"]))):
        save_png(fig, out / name)
        plt.close(fig)
        paths.append(str(out / name))
    return paths
