"""Figures of one ILC law on plants of one's own (no configuration needed).

The building blocks of the report's per-joint figures, for any law of
:mod:`ilc_analysis.ilc` and any plants (an :class:`~ilc_analysis.systems.lti.Lti`,
a python-control or scipy.signal system): the computation is
:func:`ilc_analysis.verdicts.law_convergence.worst_case`, this module only draws it.

Examples
--------
>>> from ilc_analysis import PdGains, design_q, discretize_dob, impulse_invariant, loop_G, make_law
>>> from ilc_analysis import robust_filter, sampled_loop
>>> g, dt = PdGains(3600, 120), 1e-3
>>> dob = discretize_dob(design_q(2, 15.0), dt_s=dt)
>>> law = make_law("control", impulse_invariant(loop_G(g), dt), robust_filter(2, 20.0, dt))
>>> fig, wc = law_condition_figure(law, [sampled_loop(g, dob, dt_s=dt, alpha=a) for a in (0.8, 1.5)],
...                                labels=["alpha = 0.8", "alpha = 1.5"])
>>> wc.worst_label, len(fig.axes[0].lines)
('alpha = 1.5', 3)
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from matplotlib.figure import Figure

from ilc_analysis.arguments import as_float_array
from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.ilc.convergence import error_operator
from ilc_analysis.systems.lti import as_lti
from ilc_analysis.verdicts.law_convergence import WorstCase, worst_case

__all__ = ["law_condition_figure", "condition_magnitudes_db"]


def _frequencies(dt_s: float, f_hz: Any) -> np.ndarray:
    if f_hz is None:
        return np.geomspace(0.1, 0.5 / dt_s, 600)
    f = as_float_array("f_hz", f_hz)
    if f.ndim != 1 or f.size < 2 or np.any(f <= 0) or np.any(f > 0.5 / dt_s):
        raise InvalidParameter(f"f_hz: expected at least 2 frequencies in (0, {0.5 / dt_s:g}] Hz, got {f.size}")
    return f


def condition_magnitudes_db(law: Any, plant: Any, f_hz: np.ndarray) -> np.ndarray:
    """20 log10 |Q (1 - z L P)| of ``law`` on ``plant`` at ``f_hz`` (dB; the limit is 0 dB)."""
    e = error_operator(law, as_lti(plant))
    with np.errstate(divide="ignore"):
        return 20.0 * np.log10(np.abs(e.freqresp(2.0 * np.pi * np.asarray(f_hz, float))))


def law_condition_figure(law: Any, plants: Sequence[Any], *, labels: Sequence[str] | None = None,
                         f_hz: Any = None, title: str | None = None) -> tuple[Figure, WorstCase]:
    """|Q(1 - zLP)| in dB of one law on each plant, the 0 dB limit, the worst plant drawn bold.

    Parameters
    ----------
    law : LearningLaw, GradientLaw or NormOptimalLaw
    plants : sequence of Lti or convertible
        E.g. the sampled loop at a list of inertia ratios.
    labels : sequence of str, keyword-only, optional
        One name per plant.
    f_hz : array_like, keyword-only, optional
        Frequencies in Hz (default 600 log-spaced points from 0.1 Hz to Nyquist).
    title : str, keyword-only, optional

    Returns
    -------
    (Figure, WorstCase)
        The figure, and the certified condition per plant with the worst one
        (the legend quotes each plant's verified upper end).
    """
    wc = worst_case(law, plants, labels=labels)
    f = _frequencies(law.q.dt_s, f_hz)
    fig = Figure(figsize=(6.4, 3.6), dpi=100)
    ax = fig.add_subplot()
    for i, (plant, name, cond) in enumerate(zip(plants, wc.labels, wc.conditions)):
        worst = i == wc.worst
        bound = f"{cond.hinf_upper:.4g}" if np.isfinite(cond.hinf_upper) else "no bound"
        ax.semilogx(f, condition_magnitudes_db(law, plant, f), lw=2.0 if worst else 1.0,
                    label=f"{name}: ||E||_inf <= {bound}{' (worst)' if worst else ''}")
    ax.axhline(0.0, color="k", lw=0.8, label="limit 0 dB (|E| = 1)")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("|Q(1 - zLP)| (dB)")
    ax.grid(True, which="major", lw=0.3)
    ax.legend(fontsize=8, loc="best")
    ax.set_title(title or f"ILC condition of the {getattr(law, 'name', 'law')} law: "
                          f"{'holds' if wc.holds else 'fails'} on {len(wc.labels)} plant(s)", fontsize=9)
    fig.tight_layout()
    return fig, wc
