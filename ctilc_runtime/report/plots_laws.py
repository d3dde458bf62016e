"""Figure of the ``laws`` section: RMS error per iteration per law, one panel per ILC type and joint.

Computation lives in :mod:`ctilc_runtime.report.laws_section`; this module only draws (Agg backend).
"""

from __future__ import annotations

from typing import Any

import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ctilc_runtime.report.figures import Margins, fixed_grid  # noqa: E402

__all__ = ["laws_rms_figure"]

#: Small panels: 7-pt log tick labels beside each, titles between rows, x labels and a 1-row legend below.
_MARGINS = Margins(left_in=0.75, right_in=0.1, bottom_in=0.8, top_in=0.3, wspace_in=0.55, hspace_in=0.35)

_STYLE = {"inversion": ("k", "-", "o"), "p": ("tab:blue", "--", "s"), "pd": ("tab:orange", "-.", "^"),
          "lti": ("tab:green", ":", "v"), "gradient": ("tab:red", "--", "D"), "norm_optimal": ("tab:purple", "-", "x")}


def laws_rms_figure(data: dict[str, Any]) -> Figure:
    """RMS (deg, log scale) per iteration of every law, rows = ILC type, columns = joints; the
    non-repetitive floor of each joint dotted grey."""
    laws = {k: v for k, v in data["laws"].items() if "failure" not in v}
    first = next(iter(laws.values()), None)
    n_joints = len(first["control"]["rms_deg"][0]) if first else 1
    fig, axes = fixed_grid(2, n_joints, panel_w_in=1.75, panel_h_in=1.9, margins=_MARGINS, sharex=True)
    for r, kind in enumerate(("control", "command")):
        for j in range(n_joints):
            ax = axes[r][j]
            for law, d in laws.items():
                rms = np.asarray(d[kind]["rms_deg"])[:, j]
                color, ls, mk = _STYLE.get(law, ("tab:gray", "-", "."))
                ax.semilogy(np.arange(rms.size), rms, color=color, ls=ls, marker=mk, ms=3, lw=1, label=law)
            if first:
                ax.axhline(first[kind]["floor_rms_deg"][j], color="0.5", ls=":", lw=1, label="floor")
            ax.set_title(f"{kind}, joint {j + 1}", fontsize=8)
            ax.tick_params(which="both", labelsize=7)
            if j == 0:
                ax.set_ylabel("RMS error (deg)", fontsize=8)
            if r == 1:
                ax.set_xlabel("iteration", fontsize=8)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", bbox_to_anchor=(0.5, 0.005), ncol=len(labels), fontsize=8,
               frameon=False)
    return fig
