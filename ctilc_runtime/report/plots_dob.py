"""DOB figures: disturbance sensitivity |1 - Q| and stability margin versus cutoff.

Computation lives in :mod:`ilc_analysis.dob.observer` and :mod:`ilc_analysis.dob.robust` / :mod:`ilc_analysis.dob.cutoff`;
these functions only draw (Agg backend) and return a ``Figure``.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.ticker import MultipleLocator  # noqa: E402

from ilc_analysis.dob.observer import QFilter  # noqa: E402
from ilc_analysis.dob.cutoff import CutoffBound, MarginSweep  # noqa: E402

from ctilc_runtime.report.figures import Margins, fixed_grid  # noqa: E402

#: Margin grid: tick labels and labels of each panel beside it, a small title above, the suptitle on top.
_MARGIN_MARGINS = Margins(left_in=0.6, right_in=0.15, bottom_in=0.5, top_in=0.5, wspace_in=0.6, hspace_in=0.8)

__all__ = ["sensitivity_figure", "margin_figure"]


def _same_filter(a: QFilter, b: QFilter) -> bool:
    return a.order == b.order and np.isclose(a.cutoff_hz, b.cutoff_hz, rtol=0.0, atol=1e-12)


def sensitivity_figure(filters: Sequence[QFilter], *, f_hz: np.ndarray | None = None,
                       sampled: Sequence[np.ndarray] | None = None,
                       labels: Sequence[str] | None = None) -> Figure:
    """|1 - Q(j 2 pi f)| in dB over frequency (Hz), one curve per distinct filter.

    Joints whose filters are identical (same order and cutoff) share one
    curve, labelled with all of them, so no curve hides another; distinct
    curves also differ in line style.

    Parameters
    ----------
    filters : sequence of QFilter
        One per joint.
    f_hz : ndarray, keyword-only
        Frequencies in Hz (default 0.1 .. 500 Hz, log).
    sampled : sequence of ndarray, keyword-only
        Optional sampled-loop ratios (:func:`ilc_analysis.dob.sampled_loop.disturbance_ratio`)
        on the same grid, drawn dashed (one per filter; no grouping then).
    labels : sequence of str, keyword-only
        Curve labels (default "joint(s) i, fc Hz"; no grouping then).
    """
    f = np.geomspace(0.1, 500.0, 400) if f_hz is None else np.asarray(f_hz, dtype=np.float64)
    fig, axes = fixed_grid(1, 1, panel_w_in=5.5, panel_h_in=3.15, margins=Margins(
        left_in=0.75, right_in=0.15, bottom_in=0.5, top_in=0.35))
    ax = axes[0, 0]
    groups: list[list[int]] = []
    for i, q in enumerate(filters):
        for g in groups:
            if labels is None and sampled is None and _same_filter(filters[g[0]], q):
                g.append(i)
                break
        else:
            groups.append([i])
    styles = ["-", "--", "-.", ":"]
    for k, g in enumerate(groups):
        q = filters[g[0]]
        js = ", ".join(str(i + 1) for i in g)
        lab = labels[g[0]] if labels is not None else f"joint{'s' if len(g) > 1 else ''} {js}, {q.cutoff_hz:g} Hz"
        (line,) = ax.semilogx(f, 20 * np.log10(np.abs(q.sensitivity(2 * np.pi * f))), ls=styles[k % 4], label=lab)
        if sampled is not None:
            ax.semilogx(f, 20 * np.log10(sampled[g[0]]), ls="--", color=line.get_color(), lw=0.9)
    ax.axhline(0.0, color="k", lw=0.6, label="0 dB")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel(r"$|1 - Q_{DOB}(j\omega)|$ (dB)")
    ax.set_title("Disturbance sensitivity of the DOB, eq. (6)" + (" (dashed: sampled loop)" if sampled else ""),
                 fontsize=9)
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=7, loc="lower right")      # |1 - Q| -> 0 dB at high frequency: lower right is free
    return fig


def margin_figure(sweeps: Sequence[MarginSweep], *, bounds: Sequence[CutoffBound] | None = None,
                  cutoffs_hz: Sequence[float | None] | None = None, phase_margin_deg: float | None = None) -> Figure:
    """Phase margin (alpha = 1, solid; worst over [alpha_min, alpha_max], dashed) versus cutoff, per joint.

    Vertical lines: the given (paper's) cutoff (dotted) and the largest
    stable cutoff (solid red); a horizontal dashed line at
    ``phase_margin_deg``.  Where a curve ends inside the sweep (the loop is
    no longer stable there) its last point is marked with an x.
    """
    n = len(sweeps)
    cols = min(3, n)
    rows = int(np.ceil(n / cols))
    fig, axes = fixed_grid(rows, cols, panel_w_in=3.6, panel_h_in=2.7, margins=_MARGIN_MARGINS)
    for i, (ax, sw) in enumerate(zip(axes.flat, sweeps)):
        for values, ls, label in ((sw.phase_margin_deg, "-", "PM at α = 1"),
                                  (sw.worst_phase_margin_deg, "--", f"worst PM, α ∈ [{sw.alpha_min:g}, {sw.alpha_max:g}]")):
            (line,) = ax.semilogx(sw.cutoffs_hz, values, ls, label=label)
            finite = np.flatnonzero(np.isfinite(values))
            if finite.size and finite[-1] < values.size - 1:
                ax.plot(sw.cutoffs_hz[finite[-1]], values[finite[-1]], "x", color=line.get_color(), ms=7)
        if phase_margin_deg is not None:
            ax.axhline(phase_margin_deg, color="gray", lw=0.8, ls="--", label=f"threshold {phase_margin_deg:g} deg")
        if cutoffs_hz is not None and cutoffs_hz[i] is not None:
            ax.axvline(cutoffs_hz[i], color="k", ls=":", lw=0.9, label=f"given {cutoffs_hz[i]:g} Hz")
        if bounds is not None and bounds[i].max_stable_cutoff_hz is not None:
            ax.axvline(bounds[i].max_stable_cutoff_hz, color="r", lw=0.9,
                       label=f"max stable {bounds[i].max_stable_cutoff_hz:.3g} Hz")
        ax.set_ylim(0, 90)
        ax.yaxis.set_major_locator(MultipleLocator(10))      # the range is fixed: no tick search
        ax.set_title(f"joint {i + 1}: kp = {sw.kp:g}, kd = {sw.kd:g}, delay {sw.delay_samples}", fontsize=8)
        ax.set_xlabel("DOB cutoff (Hz)")
        ax.set_ylabel("phase margin (deg)")
        ax.grid(True, which="both", lw=0.3)           # < 3 decades: the minor grid reads cutoffs, kept
        ax.legend(fontsize=6, loc="lower left")
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    fig.suptitle("Sampled PD + DOB loop: phase margin at the plant input versus DOB cutoff", fontsize=10)
    return fig
