"""PNG output shared by every figure family: Agg backend, deterministic bytes.

The ``plots_*`` modules beside this one return matplotlib ``Figure`` objects;
:func:`png_bytes` renders and :func:`save_png` writes them deterministically
(no timestamps in metadata).
"""

from __future__ import annotations

import io
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ctilc_runtime.output.atomic import write_bytes  # noqa: E402

__all__ = ["save_png", "png_bytes"]


#: Log axes spanning more than this many decades are drawn without minor ticks: the unlabelled marks
#: between decades were about half of the report's rendering time (measured, issue 17).
MINOR_TICK_MAX_DECADES = 3.0


def _thin_log_axes(fig: Figure) -> None:
    from matplotlib.ticker import NullLocator

    for ax in fig.axes:
        for axis, scale, lim in ((ax.xaxis, ax.get_xscale(), ax.get_xlim()), (ax.yaxis, ax.get_yscale(), ax.get_ylim())):
            lo, hi = sorted(abs(v) for v in lim)
            if scale == "log" and lo > 0 and math.log10(hi / lo) > MINOR_TICK_MAX_DECADES:
                axis.set_minor_locator(NullLocator())


def png_bytes(fig: Figure, *, dpi: int = 110) -> bytes:
    """Render ``fig`` to PNG bytes without time-dependent metadata (Agg, one figure per call)."""
    _thin_log_axes(fig)
    buf = io.BytesIO()
    # A figure with a layout engine (constrained / tight) already fits its canvas; bbox_inches="tight"
    # would draw it a second time only to measure it (half of the rendering time of the report).
    tight = None if fig.get_layout_engine() is not None else "tight"
    fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None}, bbox_inches=tight)
    plt.close(fig)
    return buf.getvalue()


def save_png(fig: Figure, path: str | os.PathLike[str], *, dpi: int = 110) -> bytes:
    """Save ``fig`` atomically as PNG and return the bytes written."""
    data = png_bytes(fig, dpi=dpi)
    write_bytes(path, data)
    return data
