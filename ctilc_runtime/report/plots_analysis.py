"""Figures of the stability analysis (computation in :mod:`ilc_analysis.analysis`)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ilc_analysis.analysis import joint_plants  # noqa: E402
from ilc_analysis.config import Config  # noqa: E402
from ilc_analysis.discretize import impulse_invariant  # noqa: E402
from ilc_analysis.ilc import error_operator, make_law  # noqa: E402
from ilc_analysis.ilc_filters import robust_filter  # noqa: E402
from ilc_analysis.loops import loop_G, loop_Gr  # noqa: E402
from ilc_analysis.plant_set import PlantSet  # noqa: E402

from ctilc_runtime.report.figures import joint_axes  # noqa: E402

__all__ = ["ilc_condition_figure", "robust_filter_figure", "pole_zero_figure"]


def _freqs(config: Config) -> np.ndarray:
    nyq = 0.5 / config.get("sampling.T_s")
    return np.geomspace(0.1, nyq, 600)


def _law(config: Config, joint: int, kind: str, gains):
    dt = config.get("sampling.T_s")
    nominal = impulse_invariant((loop_G if kind == "control" else loop_Gr)(gains), dt)
    q = robust_filter(config.get("ilc.robust_order"), config.joint("ilc.robust_cutoff_hz", joint), dt,
                      zero_phase=config.get("ilc.zero_phase"))
    return make_law(kind, nominal, q, variant=config.get("ilc.learning")), nominal


def ilc_condition_figure(config: Config, *, plant_set: PlantSet | None = None) -> Figure:
    """|Q(1 - zLP)| against 1 for both types, nominal and sampled, per joint.

    With a plant set the sampled curves are drawn at both ends of each
    joint's inertia-ratio range (solid: max, dashed: min).
    """
    f = _freqs(config)
    w = 2 * np.pi * f
    fig, axes = joint_axes(config.n_joints, sharex=True)
    for j, ax in enumerate(axes):
        base = float(config.joint("plant.inertia_ratio", j))
        ends = (base,) if plant_set is None else (plant_set.alpha_max[j], plant_set.alpha_min[j])
        for kind, color in (("control", "C0"), ("command", "C3")):
            for k, alpha in enumerate(ends):
                loop, gains = joint_plants(config, j, alpha=alpha)
                law, nominal = _law(config, j, kind, gains)
                sampled = loop.lti("u_ilc" if kind == "control" else "r")
                ax.loglog(f, np.abs(error_operator(law, sampled).freqresp(w)), color=color, ls="-" if k == 0 else "--",
                          label=f"{kind}, sampled (ratio {alpha:.2f})")
            ax.loglog(f, np.maximum(np.abs(error_operator(law, nominal).freqresp(w)), 1e-16), color=color,
                      ls=":", label=f"{kind}, nominal")
        ax.axhline(1.0, color="k", lw=0.8)
        ax.set_ylim(1e-6, 3)
        ax.set_title(f"joint {j + 1}", fontsize=9)
        ax.set_xlabel("Hz")
    axes[0].legend(fontsize=7)
    fig.suptitle(r"ILC condition $|Q(1 - zLP)|$ (must stay below 1)")
    fig.tight_layout()
    return fig


def robust_filter_figure(config: Config) -> Figure:
    """|Q| and |1 - Q| of the robust filters."""
    f = _freqs(config)
    w = 2 * np.pi * f
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for j in range(len(config.get("pd.kp"))):
        q = robust_filter(config.get("ilc.robust_order"), config.joint("ilc.robust_cutoff_hz", j),
                          config.get("sampling.T_s"), zero_phase=config.get("ilc.zero_phase"))
        h = q.freqresp(w)
        ax[0].loglog(f, np.abs(h), label=f"J{j + 1} ({q.cutoff_hz:g} Hz)")
        ax[1].loglog(f, np.maximum(np.abs(1 - h), 1e-12))
    ax[0].set_title("|Q| (robust filter)")
    ax[1].set_title("|1 - Q| (what ILC leaves of a repetitive error)")
    for a in ax:
        a.set_xlabel("Hz")
        a.grid(True, which="both", lw=0.3)
    ax[0].legend(fontsize=7)
    fig.tight_layout()
    return fig


def pole_zero_figure(config: Config) -> Figure:
    """Poles and zeros of the sampled loops u_ILC -> q~ (z-plane, zoomed near z = 1 inset-free)."""
    fig, axes = joint_axes(config.n_joints, panel_in=(4.0, 3.75))
    t = np.linspace(0, 2 * np.pi, 400)
    for j, ax in enumerate(axes):
        loop, _ = joint_plants(config, j)
        sys = loop.lti("u_ilc")
        p, zz = sys.poles(), sys.zeros()
        ax.plot(np.cos(t), np.sin(t), "k", lw=0.6)
        ax.plot(p.real, p.imag, "x", color="C3", label="poles")
        ax.plot(zz.real, zz.imag, "o", mfc="none", color="C0", label="zeros")
        ax.set_aspect("equal")
        ax.set_title(f"joint {j + 1}: max|p| = {np.max(np.abs(p)):.4f}", fontsize=9)
    axes[0].legend(fontsize=7)
    fig.suptitle(r"Sampled PD + DOB loop $u_{ILC} \to \tilde q$: pole-zero maps")
    fig.tight_layout()
    return fig
