"""Bode diagrams of the sampled PD + DOB loops with their gain and phase margins marked.

The data (frequency response of L = -beta H and the margins) come from
:func:`ilc_analysis.responses.loop_bodes` (:mod:`ilc_analysis.dob.loop_bode`);
this module only draws.  The curve labels are the names the caption quotes
(:mod:`ctilc_runtime.report.captions`, checked by tests/test_captions.py).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MultipleLocator

from ilc_analysis.dob.loop_bode import LoopBode

from ctilc_runtime.report.figures import Margins, fixed_grid

__all__ = ["loop_bode_figure", "LABEL_NOMINAL", "LABEL_ARM"]

LABEL_NOMINAL = "α = 1"
LABEL_ARM = "arm inertia ratio"
#: Magnitude axis (dB) and the lowest frequency drawn (Hz): the crossovers of the paper's loops lie inside.
MAG_RANGE_DB = (-60.0, 60.0)
F_MIN_HZ = 1.0
_LEGEND_ORDER = (LABEL_NOMINAL, LABEL_ARM, "0 dB", "−180 deg", "gain margin", "gain-reduction margin", "phase margin")
_MARGINS = Margins(left_in=0.8, right_in=0.2, bottom_in=0.95, top_in=0.6, wspace_in=0.75, hspace_in=0.62)


def _at(b: LoopBode, f: float, values: np.ndarray) -> float:
    return float(np.interp(np.log(f), np.log(b.f_hz), values))


def _marks(mag, ph, b: LoopBode, ls: str, first: bool) -> None:
    """Gain-margin bars on the magnitude panel, the phase-margin bar on the phase panel."""
    if b.phase_crossover_hz is not None:
        mag.plot([b.phase_crossover_hz] * 2, [_at(b, b.phase_crossover_hz, b.magnitude_db), 0.0], color="C2",
                 ls=ls, lw=1.6, marker="_", label="gain margin" if first else "_gm")
    if b.reduction_crossover_hz is not None:
        mag.plot([b.reduction_crossover_hz] * 2, [0.0, _at(b, b.reduction_crossover_hz, b.magnitude_db)],
                 color="C4", ls=ls, lw=1.6, marker="_", label="gain-reduction margin" if first else "_grm")
    if b.gain_crossover_hz is not None and b.phase_margin_deg is not None:
        fc = b.gain_crossover_hz
        # The bar ends on the drawn phase curve (which may sit 360 deg away from the principal value).
        target = _at(b, fc, b.phase_deg)
        base = target - np.sign(target + 180.0) * b.phase_margin_deg if abs(target + 180.0) < 360 else -180.0
        ph.plot([fc, fc], [base, target], color="C3", ls=ls, lw=1.6, marker="_",
                label="phase margin" if first else "_pm")


def _margin_text(b: LoopBode) -> str:
    pm = "n/a" if b.phase_margin_deg is None else f"{b.phase_margin_deg:.1f}°"
    gm = "∞" if b.gain_margin_db is None else f"{b.gain_margin_db:.1f} dB"
    down = "" if b.gain_reduction_margin_db is None else f", −{b.gain_reduction_margin_db:.1f} dB"
    return f"α = {b.alpha:.3g}: PM {pm}, GM {gm}{down}"


def _phase_range(curves: Sequence[LoopBode]) -> tuple[float, float]:
    """Phase axis (deg) in multiples of 90 around the curves where |L| is on the magnitude axis (the phase
    plunges at Nyquist, where the Tustin DOB has a zero and |L| is far below it)."""
    seen = np.concatenate([b.phase_deg[(b.f_hz >= F_MIN_HZ) & (b.magnitude_db > MAG_RANGE_DB[0])] for b in curves])
    lo, hi = (float(np.min(seen)), float(np.max(seen))) if seen.size else (-270.0, -90.0)
    return 90.0 * np.floor(min(lo, -180.0) / 90.0 - 0.25), 90.0 * np.ceil(max(hi, -180.0) / 90.0 + 0.25)


def _panel(mag, ph, joint: int, curves: Sequence[LoopBode]) -> None:
    for k, b in enumerate(curves):
        ls = "-" if k == 0 else "--"
        label = LABEL_NOMINAL if k == 0 else LABEL_ARM
        keep = b.f_hz >= F_MIN_HZ
        mag.semilogx(b.f_hz[keep], np.clip(b.magnitude_db[keep], *MAG_RANGE_DB), color="C0", ls=ls, label=label)
        ph.semilogx(b.f_hz[keep], b.phase_deg[keep], color="C0", ls=ls, label=label)
        _marks(mag, ph, b, ls, first=joint == 0 and k == 0)
    mag.axhline(0.0, color="k", lw=0.7, label="0 dB")
    ph.axhline(-180.0, color="k", lw=0.7, label="−180 deg")
    mag.set_ylim(*MAG_RANGE_DB)
    mag.yaxis.set_major_locator(MultipleLocator(20))
    ph.set_ylim(*_phase_range(curves))
    ph.yaxis.set_major_locator(MultipleLocator(90))
    arm = f" (arm: α = {curves[1].alpha:.3g})" if len(curves) > 1 else ""
    mag.set_title(f"joint {joint + 1}{arm}", fontsize=9)
    mag.text(0.98, 0.96, "\n".join(_margin_text(b) for b in curves), transform=mag.transAxes, ha="right", va="top",
             fontsize=6.5, bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="0.7", lw=0.5))
    for ax, ylabel in ((mag, "|L| (dB)"), (ph, "arg L (deg)")):
        ax.set_xlim(F_MIN_HZ, curves[0].f_hz[-1])
        ax.set_xlabel("frequency (Hz)", labelpad=1)
        ax.set_ylabel(ylabel)
        ax.grid(True, which="major", lw=0.3)


def loop_bode_figure(bodes: Sequence[Sequence[LoopBode]]) -> Figure:
    """Magnitude (dB) and phase (deg) of each joint's loop gain L, margins marked.

    Parameters
    ----------
    bodes : sequence of sequences of LoopBode
        Per joint: the loop at alpha = 1, optionally followed by the loop at the arm's inertia ratio
        (:func:`ilc_analysis.responses.loop_bodes`).

    Returns
    -------
    Figure
        Per joint a magnitude panel above a phase panel, three joints per row.
    """
    n = len(bodes)
    cols = min(3, n)
    pairs = int(np.ceil(n / cols))
    fig, axes = fixed_grid(2 * pairs, cols, panel_w_in=3.6, panel_h_in=1.55, margins=_MARGINS)
    for j, curves in enumerate(bodes):
        r, c = divmod(j, cols)
        _panel(axes[2 * r, c], axes[2 * r + 1, c], j, curves)
    for j in range(n, pairs * cols):
        r, c = divmod(j, cols)
        axes[2 * r, c].set_visible(False)
        axes[2 * r + 1, c].set_visible(False)
    found = {lab: h for ax in (axes[0, 0], axes[1, 0]) for h, lab in zip(*ax.get_legend_handles_labels())}
    labels = [lab for lab in _LEGEND_ORDER if lab in found]
    fig.legend([found[lab] for lab in labels], labels, loc="lower center", bbox_to_anchor=(0.5, 0.005), ncol=4, fontsize=8)
    fig.suptitle("Sampled PD + DOB loop broken at the plant input, L = −βH (β = 1/α): Bode diagram and margins",
                 fontsize=10)
    return fig
