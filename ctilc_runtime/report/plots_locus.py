"""zLP on the complex plane against the convergence disc |1 - zLP| < 1, one panel per joint.

Data: :func:`ilc_analysis.responses.learning_loci` (:mod:`ilc_analysis.ilc.learning_locus`);
this module only draws.  Curve labels are the names the caption quotes
(tests/test_captions.py).
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

from ilc_analysis.ilc.learning_locus import LearningLocus

from ctilc_runtime.report.figures import Margins, fixed_grid

__all__ = ["learning_locus_figure", "LABEL_DISC", "LABEL_CENTRE", "locus_label"]

LABEL_DISC = "convergence disc"
LABEL_CENTRE = "nominal: zLP = 1"
#: The view (Re, Im): the disc |1 - zLP| < 1 and a margin around it.
VIEW_RE = (-0.35, 2.35)
VIEW_IM = (-1.35, 1.35)
_COLORS = {"control": "C0", "command": "C3"}
_MARGINS = Margins(left_in=0.75, right_in=0.2, bottom_in=1.05, top_in=0.55, wspace_in=0.75, hspace_in=0.7)


def locus_label(kind: str, passband: bool) -> str:
    """The legend label of one part of a locus (``"control, f ≤ Q cutoff"``)."""
    return f"{kind}, f {'≤' if passband else '>'} Q cutoff"


def _panel(ax, joint: int, loci: Mapping[str, LearningLocus], alphas: Mapping[str, float]) -> None:
    t = np.linspace(0.0, 2 * np.pi, 361)
    ax.fill(1 + np.cos(t), np.sin(t), color="0.93", zorder=0)
    ax.plot(1 + np.cos(t), np.sin(t), color="k", lw=0.9, label=LABEL_DISC)
    for kind, loc in loci.items():
        color = _COLORS.get(kind, "C0")
        inside = loc.passband
        # The stop band starts at the last passband point, so the two parts join.
        start = max(int(np.count_nonzero(inside)) - 1, 0)
        ax.plot(loc.zlp.real[inside], loc.zlp.imag[inside], color=color, lw=1.5, ls="-",
                label=locus_label(kind, True))
        ax.plot(loc.zlp.real[start:], loc.zlp.imag[start:], color=color, lw=1.0, ls=":",
                label=locus_label(kind, False))
    ax.plot([1.0], [0.0], "+", color="k", ms=8, mew=1.2, label=LABEL_CENTRE)
    ax.set_xlim(*VIEW_RE)
    ax.set_ylim(*VIEW_IM)
    ax.set_aspect("equal")
    worst = max(loc.largest_distance_in_passband for loc in loci.values()) if loci else float("nan")
    ratio = ", ".join(f"{a:.3g}" for a in dict.fromkeys(round(float(a), 3) for a in alphas.values()))
    ax.set_title(f"joint {joint + 1} (α = {ratio}): max |1 − zLP| = {worst:.2f} below the cutoff", fontsize=8)
    ax.set_xlabel("Re zLP (-)")
    ax.set_ylabel("Im zLP (-)")
    ax.grid(True, lw=0.3)


def learning_locus_figure(loci: Sequence[Mapping[str, LearningLocus]], *,
                          alphas: Sequence[Mapping[str, float]]) -> Figure:
    """zLP of both ILC types per joint, solid below the robust filter's cutoff, dotted above it.

    Parameters
    ----------
    loci : sequence of mappings of str to LearningLocus
        Per joint, per ILC type (:func:`ilc_analysis.responses.learning_loci`).
    alphas : sequence of mappings of str to float, keyword-only
        Per joint, per ILC type: the inertia ratio of the sampled loop drawn (named in the panel title).
    """
    n = len(loci)
    cols = min(3, n)
    rows = int(np.ceil(n / cols))
    fig, axes = fixed_grid(rows, cols, panel_w_in=3.1, panel_h_in=3.1, margins=_MARGINS)
    for j, ax in enumerate(axes.flat):
        if j < n:
            _panel(ax, j, loci[j], alphas[j])
        else:
            ax.set_visible(False)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", bbox_to_anchor=(0.5, 0.005), ncol=3, fontsize=8)
    fig.suptitle("zLP on the sampled loop (worst inertia ratio of the joint) against the convergence disc "
                 "|1 − zLP| < 1", fontsize=10)
    return fig
