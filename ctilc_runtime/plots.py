"""Figures. Computation lives in :mod:`ilc_analysis`; this module only draws.

Every function returns a matplotlib ``Figure`` (Agg backend, no screen);
:func:`save_png` writes it deterministically (no timestamps in metadata).
"""

from __future__ import annotations

import io
import os
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ilc_analysis.region import RegionMap  # noqa: E402

from .atomic import write_bytes  # noqa: E402

__all__ = ["region_figure", "save_png", "png_bytes"]


def png_bytes(fig: Figure, *, dpi: int = 110) -> bytes:
    """Render ``fig`` to PNG bytes without time-dependent metadata."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None}, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def save_png(fig: Figure, path: str | os.PathLike[str], *, dpi: int = 110) -> bytes:
    """Save ``fig`` atomically as PNG and return the bytes written."""
    data = png_bytes(fig, dpi=dpi)
    write_bytes(path, data)
    return data


def region_figure(maps: Sequence[RegionMap]) -> Figure:
    """Minimum-phase maps: max|zero| - 1 over (wn T, zeta), one panel per map."""
    n = len(maps)
    cols = 3
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.4 * rows), squeeze=False)
    for ax, m in zip(axes.flat, maps):
        margin = np.clip(m.margin, -1.0, 1.0)
        mesh = ax.pcolormesh(m.wn_T, m.zeta, margin, cmap="RdBu_r", vmin=-1, vmax=1, shading="auto")
        if m.boundary:
            ax.plot([b.wn_T for b in m.boundary], [b.zeta for b in m.boundary], "k.", ms=3, label="boundary")
            ax.legend(loc="lower left", fontsize=7)
        ax.axhline(1.0, color="k", lw=0.6, ls="--")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(f"{m.system}, {m.method}: {m.verdict}", fontsize=8)
        ax.set_xlabel(r"$\omega_n T$")
        ax.set_ylabel(r"$\zeta$")
        fig.colorbar(mesh, ax=ax, label="max|zero| - 1")
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    fig.suptitle("Minimum-phase region of the sampled PD loops (blue: minimum phase)", fontsize=10)
    return fig
