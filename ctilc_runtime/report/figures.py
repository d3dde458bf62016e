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

__all__ = ["save_png", "png_bytes", "joint_axes"]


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


def joint_axes(n_joints: int, *, cols: int = 3, panel_in: tuple[float, float] = (4.3, 3.2), **kw):
    """(fig, axes list of length n_joints): one panel per joint on a grid of ``cols`` columns, extras hidden."""
    rows = max(1, -(-n_joints // cols))
    fig, axes = plt.subplots(rows, cols, figsize=(panel_in[0] * cols, panel_in[1] * rows), squeeze=False, **kw)
    flat = list(axes.flat)
    for ax in flat[n_joints:]:
        ax.set_visible(False)
    return fig, flat[:n_joints]
