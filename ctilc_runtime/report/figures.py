"""PNG output shared by every figure family: Agg backend, deterministic bytes.

The ``plots_*`` modules beside this one return matplotlib ``Figure`` objects;
:func:`png_bytes` renders and :func:`save_png` writes them deterministically
(no timestamps in metadata).
"""

from __future__ import annotations

import io
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ctilc_runtime.output.atomic import write_bytes  # noqa: E402

__all__ = ["save_png", "png_bytes"]


def png_bytes(fig: Figure, *, dpi: int = 110) -> bytes:
    """Render ``fig`` to PNG bytes without time-dependent metadata."""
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
