"""sigma_max of the coupled operator Q (I - z L P_W) over frequency, with the 0 dB limit.

Data: :func:`ilc_analysis.responses.coupled_responses` (the curves),
:class:`~ilc_analysis.ilc.coupled.CoupledCondition` (the certified peak) and
:class:`~ilc_analysis.prediction.transient.CoupledTransient` (the powers
||E^j||_inf); this module only draws.  Curve labels are the names the
caption quotes (tests/test_captions.py).
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np
from matplotlib.figure import Figure

from ilc_analysis.ilc.coupled_response import CoupledResponse

from ctilc_runtime.report.figures import Margins, fixed_grid

__all__ = ["coupled_sigma_figure", "LABEL_SAMPLES", "LABEL_WORST", "LABEL_LIMIT", "LABEL_PEAK"]

LABEL_SAMPLES = "other W samples"
LABEL_WORST = "worst W sample"
LABEL_LIMIT = "0 dB limit"
LABEL_PEAK = "certified peak"
#: Magnitude axis (dB): from the learning band (curves below it are drawn at its floor) to above the
#: paper's coupled peaks (+2.2 and +3.5 dB), so that the part above 0 dB is visible.
DB_RANGE = (-50.0, 6.0)
_MARGINS = Margins(left_in=0.85, right_in=0.2, bottom_in=0.95, top_in=0.85, wspace_in=0.85, hspace_in=0.5)
_COLORS = {"control": "C0", "command": "C3"}


def _powers_text(transient: Any) -> str:
    """The certified powers, e.g. ``‖E²‖∞ ≤ 1.08, ‖E³‖∞ ≤ 0.934: monotone from trial 3``."""
    if transient is None:
        return "powers of E not evaluated"
    bounds = ", ".join(f"‖E{_sup(j)}‖∞ ≤ {x:.3g}" for j, x in enumerate(transient.transient, 1)
                       if j > 1 and np.isfinite(x))
    if transient.monotone:
        return "monotone: every trial reduces the error"
    if not transient.converges:
        return (bounds + ": " if bounds else "") + "convergence not certified"
    return f"{bounds}: monotone from trial {transient.monotone_from_trial}"


def _sup(j: int) -> str:
    return str(j).translate(str.maketrans("0123456789", "⁰¹²³⁴⁵⁶⁷⁸⁹"))


def _panel(ax, kind: str, resp: CoupledResponse, condition: Any, transient: Any) -> None:
    db = np.clip(resp.sigma_max_db, DB_RANGE[0], None)
    first = True
    for i in range(db.shape[0]):
        if i != resp.worst:
            ax.semilogx(resp.f_hz, db[i], color="0.65", lw=0.7, label=LABEL_SAMPLES if first else "_samples")
            first = False
    ax.semilogx(resp.f_hz, db[resp.worst], color=_COLORS.get(kind, "C0"), lw=1.8,
                label=LABEL_WORST)
    ax.axhline(0.0, color="k", lw=0.9, label=LABEL_LIMIT)
    if condition is not None and np.isfinite(condition.hinf_upper) and np.isfinite(condition.peak_hz):
        ax.plot([condition.peak_hz], [20 * np.log10(condition.hinf_upper)], "v", color="k", ms=7, label=LABEL_PEAK)
    ax.set_ylim(*DB_RANGE)
    ax.set_xlim(resp.f_hz[0], resp.f_hz[-1])
    peak = "" if condition is None else f": ‖E‖∞ ≤ {condition.hinf_upper:.4g} (W at t = {condition.worst_time_s:g} s)"
    ax.set_title(f"{kind}-based ILC{peak}\n{_powers_text(transient)}", fontsize=9)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel(r"$\sigma_{max}(Q(I - zLP_W))$ (dB)")
    ax.grid(True, which="major", lw=0.3)


def coupled_sigma_figure(responses: Mapping[str, CoupledResponse], *, conditions: Mapping[str, Any] | None = None,
                         transients: Mapping[str, Any] | None = None) -> Figure:
    """One panel per ILC type: sigma_max of the coupled operator at every W sample, the worst bold.

    Parameters
    ----------
    responses : mapping of str to CoupledResponse
        Per ILC type (:func:`ilc_analysis.responses.coupled_responses`).
    conditions : mapping of str to CoupledCondition, keyword-only, optional
        The certified condition per type (its peak is marked).
    transients : mapping of str to CoupledTransient, keyword-only, optional
        The certified powers ||E^j||_inf per type (quoted in the panel).
    """
    kinds = list(responses)
    fig, axes = fixed_grid(1, max(1, len(kinds)), panel_w_in=5.2, panel_h_in=3.0, margins=_MARGINS)
    for ax, kind in zip(axes[0], kinds):
        _panel(ax, kind, responses[kind], (conditions or {}).get(kind), (transients or {}).get(kind))
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", bbox_to_anchor=(0.5, 0.005), ncol=4, fontsize=8)
    fig.suptitle("Coupled arm: largest singular value of the trial-to-trial operator, W = M⁻¹M₀ frozen at "
                 "trajectory samples", fontsize=10)
    return fig
