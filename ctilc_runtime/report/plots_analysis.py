"""Figures of the stability analysis (computation in :mod:`ilc_analysis.analysis`)."""

from __future__ import annotations

from typing import Any

import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ilc_analysis.analysis import joint_plants  # noqa: E402
from ilc_analysis.config.schema import Config  # noqa: E402
from ilc_analysis.systems.discretize import impulse_invariant  # noqa: E402
from ilc_analysis.ilc.convergence import error_operator, make_law  # noqa: E402
from ilc_analysis.ilc.filters import robust_filter  # noqa: E402
from ilc_analysis.systems.pd_loops import loop_G, loop_Gr  # noqa: E402
from ilc_analysis.verdicts.law_convergence import worst_case  # noqa: E402
from ilc_analysis.verdicts.plant_set import PlantSet  # noqa: E402

from ctilc_runtime.report.figures import Margins, fixed_grid  # noqa: E402
from ctilc_runtime.report.plots_law import condition_magnitudes_db  # noqa: E402


__all__ = ["ilc_condition_figure", "robust_filter_figure", "pole_zero_figure", "AXIS_FLOOR_DB", "AXIS_FLOOR"]


def _freqs(config: Config) -> np.ndarray:
    nyq = 0.5 / config.get("sampling.T_s")
    return np.geomspace(0.1, nyq, 600)


def _law(config: Config, joint: int, kind: str, gains):
    dt = config.get("sampling.T_s")
    nominal = impulse_invariant((loop_G if kind == "control" else loop_Gr)(gains), dt)
    q = robust_filter(config.get("ilc.robust_order"), config.joint("ilc.robust_cutoff_hz", joint), dt,
                      zero_phase=config.get("ilc.zero_phase"))
    return make_law(kind, nominal, q, variant=config.get("ilc.learning")), nominal


#: Lower end of the gain axis of the ILC condition figure (dB); curves entirely below it are named, not drawn.
AXIS_FLOOR_DB = -120.0
#: The same floor as a gain (the robust-filter figure draws |Q| down to it).
AXIS_FLOOR = 10.0 ** (AXIS_FLOOR_DB / 20.0)


#: Margins (inches) of the per-joint grids: y tick labels + a mathtext y label left of each panel, x label
#: and the panel title between rows, the suptitle on top, a 2-row figure legend at the bottom.
_GRID_MARGINS = Margins(left_in=0.85, right_in=0.15, bottom_in=1.05, top_in=0.7, wspace_in=0.8, hspace_in=0.8)
#: Pole-zero grid: shorter tick labels (no mathtext powers), no figure legend.
_PZ_MARGINS = Margins(left_in=0.75, right_in=0.15, bottom_in=0.6, top_in=0.75, wspace_in=0.85, hspace_in=0.8)


def _grid(n: int, *, width: float = 3.6, height: float = 2.45, margins: Margins = _GRID_MARGINS,
          sharex: bool = False):
    """A fixed-layout grid of ``n`` panels (at most 3 per row); unused panels hidden."""
    cols = min(3, n)
    rows = int(np.ceil(n / cols))
    fig, axes = fixed_grid(rows, cols, panel_w_in=width, panel_h_in=height, margins=margins, sharex=sharex)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    return fig, list(axes.flat)[:n]


def _condition_panel(ax, config: Config, j: int, ends: tuple[float, ...], f: np.ndarray,
                     handles: dict[str, Any]) -> str:
    """One joint's |Q(1 - zLP)| in dB; returns the certified worst per type for the title."""
    # One sampled loop per distinct inertia ratio, shared by both ILC types.
    loops = {float(a): joint_plants(config, j, alpha=a)[0] for a in ends}
    worst = []
    for kind, color in (("control", "C0"), ("command", "C3")):
        # The law and the nominal model depend on the joint's gains only, not on the inertia ratio: built once.
        law, nominal = _law(config, j, kind, joint_plants(config, j)[1])
        inp = "u_ilc" if kind == "control" else "r"
        plants = [loops[float(a)].lti(inp) for a in ends]
        wc = worst_case(law, plants, labels=[f"{a:.3g}" for a in ends])
        worst.append(f"{wc.hinf_upper:.3g}" if np.isfinite(wc.hinf_upper) else "no bound")
        for k, (alpha, plant) in enumerate(zip(ends, plants)):
            which = "sampled" if len(ends) == 1 else ("sampled, largest ratio" if k == 0 else "sampled, smallest ratio")
            db = np.maximum(condition_magnitudes_db(law, plant, f), AXIS_FLOOR_DB - 10.0)
            (line,) = ax.semilogx(f, db, color=color, ls="-" if k == 0 else "--", label=f"{kind}, {which}")
            handles.setdefault(line.get_label(), line)
        nominal_db = condition_magnitudes_db(law, nominal, f)
        if np.max(nominal_db) >= AXIS_FLOOR_DB:
            (line,) = ax.semilogx(f, nominal_db, color=color, ls=":", label=f"{kind}, nominal")
        else:                                # zLP = 1 exactly: marked at the floor, named in the legend
            (line,) = ax.plot([f[0]], [AXIS_FLOOR_DB], marker="v", color=color, ls="none", clip_on=False,
                              label=f"{kind}, nominal: below axis floor")
        handles.setdefault(line.get_label(), line)
    return " / ".join(worst)


def ilc_condition_figure(config: Config, *, plant_set: PlantSet | None = None) -> Figure:
    """|Q(1 - zLP)| in dB against the 0 dB limit for both types, nominal and sampled, per joint.

    With a plant set the sampled curves are drawn at both ends of each
    joint's inertia-ratio range (solid: largest, dashed: smallest); the
    panel title gives the certified worst ||Q(1 - zLP)||_inf over them
    (:func:`ilc_analysis.verdicts.law_convergence.worst_case`), control /
    command.  A curve entirely below :data:`AXIS_FLOOR_DB` (the nominal
    plant, where zLP = 1 cancels exactly) is not drawn; a marker at the
    floor, "below axis floor" in the legend, stands for it.
    """
    f = _freqs(config)
    n = len(config.get("pd.kp"))
    fig, axes = _grid(n, sharex=True)
    handles: dict[str, Any] = {}
    for j, ax in enumerate(axes):
        base = float(config.joint("plant.inertia_ratio", j))
        ends = (base,) if plant_set is None else (plant_set.alpha_max[j], plant_set.alpha_min[j])
        worst = _condition_panel(ax, config, j, tuple(float(a) for a in ends), f, handles)
        (limit,) = [ax.axhline(0.0, color="k", lw=0.8, label="limit 0 dB")]
        handles.setdefault("limit 0 dB", limit)
        ax.set_ylim(AXIS_FLOOR_DB, 15.0)
        rng = "" if len(ends) == 1 else f", α ∈ [{min(ends):.2f}, {max(ends):.2f}]"
        ax.set_title(f"joint {j + 1}{rng}: ‖E‖∞ ≤ {worst}", fontsize=8)
        ax.set_xlabel("frequency (Hz)")
        ax.set_ylabel(r"$|Q(1 - zLP)|$ (dB)")
        ax.tick_params(labelbottom=True)            # shared frequency axis, labelled on every panel
        ax.grid(True, which="major", lw=0.3)
    fig.legend(handles=list(handles.values()), loc="lower center", bbox_to_anchor=(0.5, 0.005), ncol=4, fontsize=8)
    fig.suptitle(r"ILC condition $|Q(1 - zLP)|$ per joint (must stay below 0 dB at every frequency)")
    return fig


def _by_cutoff(cutoffs: list[float]) -> dict[float, list[int]]:
    groups: dict[float, list[int]] = {}
    for j, c in enumerate(cutoffs, 1):
        groups.setdefault(float(c), []).append(j)
    return groups


def _joint_list(js: list[int]) -> str:
    return ("joint " if len(js) == 1 else "joints ") + ", ".join(map(str, js))


def robust_filter_figure(config: Config) -> Figure:
    """|Q| and |1 - Q| of the robust filters in dB; joints sharing a cutoff share one curve."""
    f = _freqs(config)
    w = 2 * np.pi * f
    fig, axes = fixed_grid(1, 2, panel_w_in=4.6, panel_h_in=3.2, margins=Margins(
        left_in=0.95, right_in=0.15, bottom_in=0.55, top_in=0.35, wspace_in=1.0, hspace_in=0.0))
    ax = axes[0]
    n = len(config.get("pd.kp"))
    cutoffs = [config.joint("ilc.robust_cutoff_hz", j) for j in range(n)]
    styles = ["-", "--", "-.", ":"]
    for k, (cut, js) in enumerate(sorted(_by_cutoff(cutoffs).items())):
        q = robust_filter(config.get("ilc.robust_order"), cut, config.get("sampling.T_s"),
                          zero_phase=config.get("ilc.zero_phase"))
        h = q.freqresp(w)
        label = f"{_joint_list(js)} ({q.cutoff_hz:g} Hz)"
        ax[0].semilogx(f, 20 * np.log10(np.maximum(np.abs(h), AXIS_FLOOR)), ls=styles[k % 4], label=label)
        ax[1].semilogx(f, 20 * np.log10(np.maximum(np.abs(1 - h), AXIS_FLOOR)), ls=styles[k % 4], label=label)
    ax[0].set_title(f"robust filter Q (drawn down to {AXIS_FLOOR_DB:g} dB)", fontsize=9)
    ax[0].set_ylabel(r"$|Q(e^{j\omega T})|$ (dB)")
    ax[1].set_title("1 - Q: what ILC leaves of a repetitive error", fontsize=9)
    ax[1].set_ylabel(r"$|1 - Q(e^{j\omega T})|$ (dB)")
    # Fixed legend corners ("best" scans every line vertex): |Q| ~ 0 dB upper left, |1 - Q| small lower left.
    for a, corner in zip(ax, ("lower left", "upper left")):
        a.axhline(0.0, color="k", lw=0.6, label="0 dB")
        a.set_ylim(AXIS_FLOOR_DB, 20.0)
        a.set_xlabel("frequency (Hz)")
        a.grid(True, which="both", lw=0.3)
        a.legend(fontsize=7, loc=corner)
    return fig


def _pz(ax, p: np.ndarray, zz: np.ndarray, *, ms: float) -> None:
    ax.plot(p.real, p.imag, "x", color="C3", ms=ms, mew=1.4, label="poles")
    ax.plot(zz.real, zz.imag, "o", mfc="none", color="C0", ms=ms, label="zeros")


def pole_zero_figure(config: Config) -> Figure:
    """Poles and zeros of the sampled loops u_ILC -> q~ (z-plane), each panel with a zoom inset around z = 1."""
    n = len(config.get("pd.kp"))
    fig, axes = _grid(n, width=3.3, height=3.3, margins=_PZ_MARGINS)
    t = np.linspace(0, 2 * np.pi, 400)
    for j, ax in enumerate(axes):
        loop, _ = joint_plants(config, j)
        sys = loop.lti("u_ilc")
        p, zz = sys.poles(), sys.zeros()
        ax.plot(np.cos(t), np.sin(t), "k", lw=0.6, label="unit circle")
        _pz(ax, p, zz, ms=6)
        ax.set_aspect("equal")
        ax.set_xlim(-1.3, 1.3)
        ax.set_ylim(-1.3, 1.3)
        ax.set_xlabel("Re z")
        ax.set_ylabel("Im z")
        ax.set_title(f"joint {j + 1}: max|pole| = {np.max(np.abs(p)):.4f}", fontsize=9)
        near = np.concatenate([p, zz])
        near = near[np.abs(near - 1) < 0.5]
        half = max(float(np.max(np.abs(near - 1))) * 1.3, 1e-3) if near.size else 0.05
        ins = ax.inset_axes((0.22, 0.56, 0.36, 0.36))     # upper left: no pole or zero there
        ins.plot(np.cos(t), np.sin(t), "k", lw=0.6)
        _pz(ins, p, zz, ms=5)
        ins.set_xlim(1 - half, 1 + 0.3 * half)
        ins.set_ylim(-0.65 * half, 0.65 * half)
        ins.set_title("zoom at z = 1", fontsize=6, pad=2)
        ins.tick_params(labelsize=6)
        ax.indicate_inset_zoom(ins, edgecolor="gray")
    axes[0].legend(fontsize=7, loc="upper right")
    fig.suptitle(r"Sampled PD + DOB loop $u_{ILC} \to \tilde q$: pole-zero maps (unit circle: stability limit)")
    return fig
