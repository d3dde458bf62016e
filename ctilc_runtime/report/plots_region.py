"""Region figure of ``ctilc region``: where the sampled PD loops stay minimum phase.

Computation lives in :mod:`ilc_analysis.verdicts.min_phase_region`; this module only draws.
"""

from __future__ import annotations

from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ilc_analysis.verdicts.min_phase_region import RegionMap  # noqa: E402

__all__ = ["region_figure"]


def region_figure(maps: Sequence[RegionMap]) -> Figure:
    """Minimum-phase maps: max|zero| - 1 over (wn T, zeta), one panel per map."""
    n = len(maps)
    cols = min(3, n)
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.6 * cols, 3.6 * rows + 0.6), squeeze=False,
                             layout="constrained")           # colour bars and tick labels never overlap
    for ax, m in zip(axes.flat, maps):
        margin = np.clip(m.margin, -1.0, 1.0)
        mesh = ax.pcolormesh(m.wn_T, m.zeta, margin, cmap="RdBu_r", vmin=-1, vmax=1, shading="auto")
        if m.boundary:
            ax.plot([b.wn_T for b in m.boundary], [b.zeta for b in m.boundary], "k.", ms=3, label="boundary")
            ax.legend(loc="lower left", fontsize=7)
        for u in m.unresolved:         # undecided pieces of a row: shown, not hidden
            ax.plot([u.wn_T_lo, u.wn_T_hi], [u.zeta, u.zeta], "r-", lw=2)
        ax.axhline(1.0, color="k", lw=0.6, ls="--")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(f"{m.system}, {m.method}: {m.verdict}" + ("" if m.certified else " (unresolved pieces in red)"),
                     fontsize=8)
        ax.set_xlabel(r"$\omega_n T$ (natural frequency x sampling period, rad)")
        ax.set_ylabel(r"damping ratio $\zeta$ (-)")
        fig.colorbar(mesh, ax=ax, label="max|zero| - 1 (-), clipped to [-1, 1]", shrink=0.9)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    fig.suptitle("Minimum-phase region of the sampled PD loops (blue: minimum phase)", fontsize=10)
    return fig
