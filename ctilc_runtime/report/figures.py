"""PNG output and layout shared by every figure family: Agg backend, fixed layouts, deterministic bytes.

The ``plots_*`` modules beside this one return matplotlib ``Figure`` objects;
:func:`png_bytes` renders and :func:`save_png` writes them deterministically
(no timestamps in metadata).  :func:`fixed_grid` lays a grid of panels out
once, from margins in inches chosen per figure family, so rendering draws
each figure exactly once (no constrained/tight layout pass, no
``bbox_inches="tight"`` measuring draw); :func:`envelope` decimates a line
to a min/max envelope when it has more points than pixel columns.
"""

from __future__ import annotations

import io
import math
import os
import re
from dataclasses import dataclass

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.ticker import LogFormatterSciNotation, LogLocator, NullLocator  # noqa: E402

from ctilc_runtime.output.atomic import write_bytes  # noqa: E402

__all__ = ["save_png", "png_bytes", "Margins", "FixedLayoutFigure", "fixed_grid", "envelope", "DPI"]

#: Resolution of every report figure (dots per inch).
DPI = 110
#: zlib level of the PNG files (deterministic for a given level; see :func:`png_bytes`).
PNG_COMPRESS_LEVEL = 3
#: Colours of the PNG palette: the figures are line plots on white, and a 256-colour palette (median cut, no
#: dithering) keeps their pixels visibly the same at 37 % of the bytes (the report's 13 figures: 1.79 MB of
#: RGBA PNG, 0.66 MB with the palette; the HTML report embeds them all).
PNG_COLORS = 256


#: Log axes spanning more than this many decades are drawn without minor ticks: the unlabelled marks
#: between decades were about half of the report's rendering time (measured, issue 17).
MINOR_TICK_MAX_DECADES = 3.0
#: Log axes spanning at most this many decades keep every minor tick (2..9): their labels are then the
#: axis' only numbers.  Between the two limits the minor ticks are 2 and 5 of each decade (a quarter of the
#: tick objects, still a readable grid; the tick objects were ~40 % of a log panel's rendering time).
MINOR_TICK_ALL_DECADES = 1.0


_SUPERSCRIPT = str.maketrans("-0123456789", "\u207b\u2070\u00b9\u00b2\u00b3\u2074\u2075\u2076\u2077\u2078\u2079")
_MATHDEFAULT = re.compile(r"^\$\\mathdefault\{(?:([0-9.]+)\\times)?([0-9]+)(?:\^\{(-?[0-9]+)\})?\}\$$")


def _plain_power(label: str) -> str:
    """``$\\mathdefault{2\\times10^{-3}}$`` -> ``2×10⁻³`` (the same number, no mathtext parse); other text as is."""
    m = _MATHDEFAULT.match(label)
    if m is None:
        return label
    mantissa, base, exponent = m.groups()
    power = base + ("" if exponent is None else exponent.translate(_SUPERSCRIPT))
    return power if mantissa is None else f"{mantissa}\u00d7{power}"


class PlainLogFormatter(LogFormatterSciNotation):
    """matplotlib's log tick labels (same ticks labelled, same numbers) as plain text with Unicode
    superscripts: each distinct mathtext label cost ~12 ms of parsing per process, a fifth of the report's
    rendering time (measured)."""

    def __call__(self, x: float, pos: int | None = None) -> str:
        return _plain_power(super().__call__(x, pos))


def _thin_log_axes(fig: Figure) -> None:
    for ax in fig.axes:
        for axis, scale, lim in ((ax.xaxis, ax.get_xscale(), ax.get_xlim()), (ax.yaxis, ax.get_yscale(), ax.get_ylim())):
            lo, hi = sorted(abs(v) for v in lim)
            if scale != "log" or lo <= 0:
                continue
            for which, fmt in (("major", axis.get_major_formatter()), ("minor", axis.get_minor_formatter())):
                # matplotlib's default (not a formatter a figure chose), on a base-10 axis
                if type(fmt) is LogFormatterSciNotation and getattr(axis.get_transform(), "base", None) == 10:
                    plain = PlainLogFormatter(base=10.0, labelOnlyBase=fmt.labelOnlyBase,
                                              minor_thresholds=fmt.minor_thresholds)
                    (axis.set_major_formatter if which == "major" else axis.set_minor_formatter)(plain)
            decades = math.log10(hi / lo)
            if decades > MINOR_TICK_MAX_DECADES:
                axis.set_minor_locator(NullLocator())
            elif decades > MINOR_TICK_ALL_DECADES:
                axis.set_minor_locator(LogLocator(base=10.0, subs=(2.0, 5.0)))


@dataclass(frozen=True)
class Margins:
    """Space around and between the panels of a :func:`fixed_grid`, in inches.

    ``left_in`` / ``wspace_in`` hold the y tick labels and y label of a
    panel, ``bottom_in`` / ``hspace_in`` its x tick labels and x label (and,
    at the bottom, a figure legend), ``top_in`` / ``hspace_in`` the titles.
    """

    left_in: float = 0.8
    right_in: float = 0.2
    bottom_in: float = 0.6
    top_in: float = 0.5
    wspace_in: float = 0.8
    hspace_in: float = 0.8


class FixedLayoutFigure(Figure):
    """A figure laid out once by :func:`fixed_grid`: :func:`png_bytes` draws it once, on its full canvas.

    It has no layout engine on purpose: with one (even a place-holder),
    ``savefig`` draws the figure an extra time before printing it.
    """


def fixed_grid(rows: int, cols: int, *, panel_w_in: float, panel_h_in: float, margins: Margins = Margins(),
               sharex: bool = False, sharey: bool = False) -> tuple[Figure, np.ndarray]:
    """A figure of ``rows`` x ``cols`` panels of a fixed size (inches) with fixed margins.

    The figure size follows from the panels and margins; the layout is set
    once here (:class:`FixedLayoutFigure`, so :func:`png_bytes` draws it
    once, on its full canvas).  Panel titles sit at a fixed height above
    their panel (``axes.titley`` = 1): matplotlib otherwise measures every
    x axis at each draw to move titles clear of top tick labels, which these
    panels do not have.

    Returns
    -------
    fig : Figure
        On an Agg canvas, not registered with pyplot (no global state).
    axes : ndarray of Axes, shape (rows, cols)
    """
    m = margins
    width_in = m.left_in + cols * panel_w_in + (cols - 1) * m.wspace_in + m.right_in
    height_in = m.bottom_in + rows * panel_h_in + (rows - 1) * m.hspace_in + m.top_in
    fig = FixedLayoutFigure(figsize=(width_in, height_in), dpi=DPI)
    FigureCanvasAgg(fig)                                 # the Agg canvas, without pyplot's figure registry
    with matplotlib.rc_context({"axes.titley": 1.0}):
        axes = fig.subplots(rows, cols, sharex=sharex, sharey=sharey, squeeze=False, gridspec_kw=dict(
            left=m.left_in / width_in, right=1.0 - m.right_in / width_in, bottom=m.bottom_in / height_in,
            top=1.0 - m.top_in / height_in, wspace=m.wspace_in / panel_w_in, hspace=m.hspace_in / panel_h_in))
    return fig, axes


def envelope(x: np.ndarray, y: np.ndarray, *, n_columns: int) -> tuple[np.ndarray, np.ndarray]:
    """Decimate a line of sorted ``x`` to at most 2 points per pixel column, keeping every peak.

    Each of ``n_columns`` equal-width bins of ``x`` keeps its minimum and
    maximum of ``y`` in their original order, so the drawn envelope touches
    every extreme the full line reaches.  Lines with at most
    ``2 * n_columns`` points are returned unchanged.
    """
    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    if x.size <= 2 * n_columns:
        return x, y
    span = x[-1] - x[0]
    col = np.minimum(((x - x[0]) / span * n_columns).astype(np.intp), n_columns - 1) if span > 0 else \
        np.zeros(x.size, dtype=np.intp)
    order = np.lexsort((y, col))                     # by column, then by value within the column
    first = np.flatnonzero(np.diff(col[order], prepend=-1))
    last = np.append(first[1:] - 1, order.size - 1)
    idx = np.unique(np.concatenate((order[first], order[last])))    # sorted: the original order of the line
    return x[idx], y[idx]


def png_bytes(fig: Figure, *, dpi: int = DPI) -> bytes:
    """Render ``fig`` to PNG bytes without time-dependent metadata (Agg, one figure per call)."""
    _thin_log_axes(fig)
    buf = io.BytesIO()
    # A fixed layout or a layout engine (constrained / tight) already fits its canvas; bbox_inches="tight"
    # would draw it a second time only to measure it (half of the rendering time of the report).
    tight = None if isinstance(fig, FixedLayoutFigure) or fig.get_layout_engine() is not None else "tight"
    # zlib level 3 instead of 6: the same pixels, 28 % less encoding time for 4 % larger files (the 9 report
    # figures: 0.207 s vs 0.288 s, 1305 kB vs 1251 kB; level 1 is no faster and 7 % larger; issue 17).
    fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None}, bbox_inches=tight,
                pil_kwargs={"compress_level": PNG_COMPRESS_LEVEL})
    plt.close(fig)
    return _palette(buf.getvalue())


def _palette(png: bytes) -> bytes:
    """The PNG with :data:`PNG_COLORS` colours (deterministic: median cut, no dithering, no metadata)."""
    from PIL import Image

    img = Image.open(io.BytesIO(png)).convert("RGB")
    out = io.BytesIO()
    img.quantize(PNG_COLORS, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE).save(
        out, format="PNG", compress_level=6)
    return out.getvalue()


def save_png(fig: Figure, path: str | os.PathLike[str], *, dpi: int = 110) -> bytes:
    """Save ``fig`` atomically as PNG and return the bytes written."""
    data = png_bytes(fig, dpi=dpi)
    write_bytes(path, data)
    return data
