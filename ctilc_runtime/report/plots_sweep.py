"""Region maps of a sweep: where over two knobs do all conditions hold?

Drawing only: the cells come from :func:`ctilc_runtime.experiment.sweep.region_cells`.
Grid sweeps are drawn as cells (the fraction of points passing over the
other knobs, one cell per pair of values, axes in value order); random
sweeps as scatter plots in value space (log axes for the spec's log
keys).  Shrunk counterexamples are marked with stars where both knobs
are set (a knob at its default is drawn at the default).  Figures are
rendered with Agg and saved by :func:`ctilc_runtime.report.figures.save_png`
without time-dependent metadata, so the PNG bytes are reproducible.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

if TYPE_CHECKING:  # pragma: no cover
    from ctilc_runtime.experiment.sweep import SweepResult

__all__ = ["region_map_figure", "strip_figure"]

_MAX_TICKS = 12


def _fmt(v: Any) -> str:
    return f"{v:.3g}" if isinstance(v, float) else str(v)


def _ticks(ax: Axes, axis: str, values: Sequence[Any]) -> None:
    step = max(1, int(np.ceil(len(values) / _MAX_TICKS)))
    idx = list(range(0, len(values), step))
    labels = [_fmt(values[i]) for i in idx]
    if axis == "x":
        ax.set_xticks(idx, labels, rotation=45 if len(idx) > 6 else 0, fontsize=7)
    else:
        ax.set_yticks(idx, labels, fontsize=7)


def _title(result: "SweepResult") -> str:
    s = result.summary()
    return f"{s['kind']} sweep, joint {s['joint']}: {s['n_fail']} of {s['n_points']} points fail"


def _grid_panel(fig: Figure, ax: Axes, result: "SweepResult", x: str, y: str) -> None:
    from ctilc_runtime.experiment.sweep import region_cells

    cells = region_cells(result.points, x, y)
    mesh = ax.pcolormesh(np.arange(len(cells.x_values)), np.arange(len(cells.y_values)), cells.pass_fraction,
                         cmap="RdYlBu", vmin=0.0, vmax=1.0, shading="nearest")
    _ticks(ax, "x", cells.x_values)
    _ticks(ax, "y", cells.y_values)
    fig.colorbar(mesh, ax=ax, label="fraction of points passing")


def _axis_values(result: "SweepResult", key: str, points: Sequence[dict]) -> tuple[np.ndarray, list | None]:
    """Numeric coordinates of ``key`` and, for bools/strings, the category labels."""
    vals = [p["knobs"].get(key, result.spec.defaults.knob(key)) for p in points]
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
        return np.asarray(vals, dtype=float), None
    cats = sorted({str(v) for v in vals} | {str(c) for c in result.spec.ranges.get(key, ())})
    return np.asarray([cats.index(str(v)) for v in vals], dtype=float), cats


def _scatter_panel(ax: Axes, result: "SweepResult", x: str, y: str) -> None:
    pts = list(result.points)
    xs, xcats = _axis_values(result, x, pts)
    ys, ycats = _axis_values(result, y, pts)
    ok = np.array([p["passes"] for p in pts], dtype=bool)
    ax.scatter(xs[ok], ys[ok], s=6, c="tab:blue", label="pass", linewidths=0)
    ax.scatter(xs[~ok], ys[~ok], s=10, c="tab:red", marker="x", label="fail", linewidths=0.8)
    for axis, key, cats in (("x", x, xcats), ("y", y, ycats)):
        if cats is not None:
            _ticks(ax, axis, cats)
        elif key in result.spec.log:
            (ax.set_xscale if axis == "x" else ax.set_yscale)("log")
    ax.legend(loc="best", fontsize=7)


def _mark_counterexamples(ax: Axes, result: "SweepResult", x: str, y: str) -> None:
    marks = [c for c in result.counterexamples if x in c["knobs"] or y in c["knobs"]]
    if not marks or result.spec.kind == "grid":
        return
    xs, _ = _axis_values(result, x, marks)
    ys, _ = _axis_values(result, y, marks)
    ax.scatter(xs, ys, s=90, marker="*", c="k", label="shrunk counterexample", zorder=5)
    ax.legend(loc="best", fontsize=7)


def region_map_figure(result: "SweepResult", x: str, y: str) -> Figure:
    """Pass/fail over knobs ``x`` and ``y`` of a sweep (module docstring)."""
    fig, ax = plt.subplots(figsize=(6.0, 4.6))
    if result.spec.kind == "grid":
        _grid_panel(fig, ax, result, x, y)
    else:
        _scatter_panel(ax, result, x, y)
        _mark_counterexamples(ax, result, x, y)
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.set_title(_title(result), fontsize=9)
    return fig


def strip_figure(result: "SweepResult", x: str) -> Figure:
    """Pass/fail along one knob (a sweep with a single swept key)."""
    fig, ax = plt.subplots(figsize=(6.0, 3.0))
    pts = list(result.points)
    xs, cats = _axis_values(result, x, pts)
    ok = np.array([p["passes"] for p in pts], dtype=float)
    ax.plot(xs, ok, "o", ms=3)
    if cats is not None:
        _ticks(ax, "x", cats)
    elif x in result.spec.log or (xs.min() > 0 and xs.max() / xs.min() > 50):
        ax.set_xscale("log")
    ax.set_yticks([0, 1], ["fail", "pass"])
    ax.set_xlabel(x)
    ax.set_title(_title(result), fontsize=9)
    return fig
