"""Predicted against measured trial-to-trial contraction, per joint and prediction model, with the band.

Data: the runs' validation (``configurations.<name>.validation`` of
report.json: ``contraction_measured`` and, per model of ``models``,
``contraction_predicted``, ``contraction_tolerance`` and ``verdict``; the
band is derived in :mod:`ilc_analysis.prediction.band`).  This module only
draws.  Curve labels are the names the caption quotes (tests/test_captions.py).
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np
from matplotlib.figure import Figure

from ctilc_runtime.report.figures import Margins, fixed_grid

__all__ = ["contraction_figure", "LABEL_MEASURED", "band_label"]

LABEL_MEASURED = "measured"
_MARGINS = Margins(left_in=0.8, right_in=0.2, bottom_in=1.0, top_in=0.55, wspace_in=0.75, hspace_in=0.5)
_MODEL_COLORS = ("C0", "C2", "C1", "C4", "C5")
_MARKERS = ("o", "s", "D", "^", "v")


def band_label(model: str) -> str:
    """The legend label of a model's band (``"ltv band"``)."""
    return f"{model} band"


def _models(validation: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """{model: {contraction_predicted, contraction_tolerance, verdict}} (one entry for a run without models)."""
    models = validation.get("models")
    if models:
        return dict(models)
    return {validation.get("model", "lti"): {k: validation[k] for k in
                                             ("contraction_predicted", "contraction_tolerance", "verdict")
                                             if k in validation}}


def _panel(ax, kind: str, validation: Mapping[str, Any]) -> None:
    measured = np.asarray(validation["contraction_measured"], dtype=float)
    joints = np.arange(1, measured.size + 1)
    models = _models(validation)
    default = validation.get("model")         # the model that decides (named in the title)
    width = 0.7
    offsets = np.linspace(-0.22, 0.22, len(models)) if len(models) > 1 else np.zeros(1)
    xs = np.repeat(joints, 3).astype(float)
    xs[2::3] = np.nan
    bars_x = np.column_stack([joints - width / 2, joints + width / 2, np.full(joints.size, np.nan)]).ravel()
    bars_y = np.column_stack([measured, measured, np.full(joints.size, np.nan)]).ravel()
    ax.plot(bars_x, bars_y, color="k", lw=2.0, label=LABEL_MEASURED, zorder=3)
    for k, (name, m) in enumerate(models.items()):
        pred = np.asarray(m["contraction_predicted"], dtype=float)
        tol = np.asarray(m.get("contraction_tolerance", np.zeros_like(pred)), dtype=float)
        verdict = list(m.get("verdict", ["validated"] * pred.size))
        x = joints + offsets[k]
        color, marker = _MODEL_COLORS[k % len(_MODEL_COLORS)], _MARKERS[k % len(_MARKERS)]
        seg_x = np.column_stack([x, x, np.full(x.size, np.nan)]).ravel()
        seg_y = np.column_stack([pred - tol, pred + tol, np.full(x.size, np.nan)]).ravel()
        ax.plot(seg_x, seg_y, color=color, lw=1.0, alpha=0.8, label=band_label(name))
        ok = np.array([v == "validated" for v in verdict])
        ax.plot(x[ok], pred[ok], marker, color=color, ms=5, ls="none", label=name)
        if np.any(~ok):
            ax.plot(x[~ok], pred[~ok], marker, color=color, mfc="white", ms=5, ls="none", label=f"_{name}_not")
    ax.set_xticks(joints)
    ax.set_xlim(0.4, joints[-1] + 0.6)
    ax.set_ylim(0.0, None)
    ax.set_title(f"{kind}-based ILC: {sum(v == 'validated' for v in validation.get('verdict', []))} of "
                 f"{measured.size} joints validated ({default or 'lti'} model)", fontsize=9)
    ax.set_xlabel("joint (-)")
    ax.set_ylabel("contraction c (-)")
    ax.grid(True, axis="y", lw=0.3)


def contraction_figure(validations: Mapping[str, Mapping[str, Any]]) -> Figure:
    """One panel per ILC type: the measured contraction per joint and each model's prediction with its band.

    Parameters
    ----------
    validations : mapping of str to mapping
        Per ILC type ("control", "command"), the run's ``validation`` dict.
    """
    kinds = list(validations)
    fig, axes = fixed_grid(1, max(1, len(kinds)), panel_w_in=5.2, panel_h_in=2.9, margins=_MARGINS)
    for ax, kind in zip(axes[0], kinds):
        _panel(ax, kind, validations[kind])
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", bbox_to_anchor=(0.5, 0.005), ncol=4, fontsize=8)
    fig.suptitle("Trial-to-trial contraction on the simulated arm: measured against each prediction model "
                 "(bar: prediction ± band)", fontsize=10)
    return fig
