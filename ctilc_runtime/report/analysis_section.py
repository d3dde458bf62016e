"""Rendering and writing the stability analysis (JSON, Markdown, PNG)."""

from __future__ import annotations

from pathlib import Path

from typing import Any

import numpy as np

from ilc_analysis.analysis import Analysis
from ilc_analysis.config.schema import Config
from ilc_analysis.results import joints_phrase
from ilc_analysis.verdicts.plant_set import PlantSet

from ctilc_runtime.output.atomic import write_json, write_text

__all__ = ["analysis_markdown", "write_analysis", "analysis_figures", "engineering_figures", "plant_markdown",
           "arm_defaults_section"]


def _fmt(x: Any) -> str:
    return "n/a" if x is None else f"{x:.4g}"


def plant_markdown(result: Analysis) -> list[str]:
    """The plant set (inertia-ratio ranges, where they came from) and the coupled condition."""
    lines = ["", f"Sampled plant: {result.plant_source}.", "",
             "| joint | inertia ratio range | ctrl-ILC worst at ratio | cmd-ILC worst at ratio |", "|---|---|---|---|"]
    for j in result.joints:
        lo, hi = j.plant.get("inertia_ratio_range", [float("nan")] * 2)
        c, m = j.ilc["control"], j.ilc["command"]
        worst = lambda v: (f"{v.sampled.hinf:.3g} @ {v.worst_inertia_ratio:.3f}"  # noqa: E731
                           if np.isfinite(v.sampled.hinf) else "no certified bound")
        lines.append(f"| {j.joint} | [{lo:.3f}, {hi:.3f}] | {worst(c)} | {worst(m)} |")
    if result.coupled is None:
        return lines + ["", "Coupled condition: not evaluated (no plant set of an arm given)."]
    lines += ["", "Coupled multi-joint condition ||Q (I - z L P_W)||_inf < 1, W = M^-1 M0 of the arm frozen at "
              f"trajectory samples (plant: {joints_phrase(len(result.joints))} coupled; reported beside the per-joint "
              f"verdicts):", "",
              "| type | H-inf interval (worst sample) | monotone | peak Hz | worst at t (s) | samples | "
              "H-inf of E^j (upper), j = 1.. | converges |",
              "|---|---|---|---|---|---|---|---|"]
    for kind, c in result.coupled.items():
        d = c.to_dict()
        tr = (result.transient or {}).get(kind)
        powers = "n/a" if tr is None else ", ".join(_fmt(x) if np.isfinite(x) else "none" for x in tr.transient)
        conv = "n/a" if tr is None else ("ok" if tr.converges else "**FAIL**")
        lines.append(f"| {kind} | [{_fmt(d['hinf_lower'])}, {_fmt(d['hinf_upper'])}] | "
                     f"{'ok' if c.holds else 'not certified'} | {_fmt(d['peak_hz'])} | {_fmt(d['worst_time_s'])} | "
                     f"{c.n_samples} | {powers} | {conv} |")
    for kind, tr in (result.transient or {}).items():
        lines.append(f"\nCoupled {kind}-based ILC: {tr.sentence()}.")
    return lines


def analysis_markdown(result: Analysis) -> str:
    """Per-joint tables of the verdicts (each contraction figure names its plant)."""
    coupled = ("not evaluated" if result.coupled_holds is None else
               f"converges {result.coupled_converges}, monotone {result.coupled_holds}; deciding: {result.require}")
    lines = ["# Stability analysis", "", f"**All conditions hold: {result.holds}** (coupled arm: {coupled})",
             *plant_markdown(result), "",
             "Per-joint conditions (nominal: impulse-invariant model; sampled: worst case over the inertia ratios "
             "above):", "",
             "| joint | lemma | DOB proper | sampled loop stable (max abs pole) | "
             "ctrl-ILC nominal | ctrl-ILC sampled | cmd-ILC nominal | cmd-ILC sampled |",
             "|---|---|---|---|---|---|---|---|"]
    for j in result.joints:
        c, m = j.ilc["control"], j.ilc["command"]
        cell = lambda v: (f"{v.hinf:.3g} @ {v.peak_hz:.3g} Hz {'ok' if v.holds else '**FAIL**'}"  # noqa: E731
                          if np.isfinite(v.hinf) else "no certified bound (fails closed) **FAIL**")
        lines.append(f"| {j.joint} | {'ok' if j.lemma.lemma_holds else '**FAIL**'} | {j.dob_proper} | "
                     f"{j.sampled_stable.holds} ({j.sampled_spectral_radius:.4f}) | {cell(c.nominal)} | "
                     f"{cell(c.sampled)} | {cell(m.nominal)} | {cell(m.sampled)} |")
    lines += ["", "Robustness of ||Q(1 - zLP)||_inf on perturbed sampled plants (reported, not deciding):", "",
              "| joint | type | " + " | ".join(result.joints[0].ilc["control"].perturbed) + " |",
              "|---|---|" + "---|" * len(result.joints[0].ilc["control"].perturbed)]
    for j in result.joints:
        for kind, v in j.ilc.items():
            lines.append(f"| {j.joint} | {kind} | " + " | ".join(
                (f"{p.hinf:.3g}" if np.isfinite(p.hinf) else "no bound") + ("" if p.holds else " **FAIL**")
                for p in v.perturbed.values()) + " |")
    lines += ["", "Predicted converged-error gain |e_inf / d'| on the sampled plant:", "",
              "| joint | type | " + " | ".join(result.joints[0].ilc["control"].e_inf_gain) + " |",
              "|---|---|" + "---|" * len(result.joints[0].ilc["control"].e_inf_gain)]
    for j in result.joints:
        for kind, v in j.ilc.items():
            lines.append(f"| {j.joint} | {kind} | " + " | ".join(f"{g:.3g}" for g in v.e_inf_gain.values()) + " |")
    return "\n".join(lines + lifted_markdown(result)) + "\n"


def lifted_markdown(result: Analysis) -> list[str]:
    """The lifted (finite-trial) verdicts of the configured law per joint and type ([] when not computed)."""
    rows = [(j.joint, kind, v.lifted) for j in result.joints for kind, v in j.ilc.items() if v.lifted]
    if not rows:
        return []
    up = lambda x: "none (fails closed)" if x is None else f"{x:.4g}"  # noqa: E731
    lines = ["", "Lifted verdicts of the configured law for the trial the runtime runs (N samples; plant: the "
             "sampled loop over the inertia ratios above; certified upper bounds decide, `reasons` in the JSON):", "",
             "| joint | type | N | sigma_max(M_e) upper | sigma_max(M_v) upper | rho | monotone error / input | "
             "asymptotic |", "|---|---|---|---|---|---|---|---|"]
    for joint, kind, d in rows:
        rho = "n/a" if d.get("rho") is None else f"{d['rho']:.3g}"
        lines.append(f"| {joint} | {kind} | {d['N']} | {up(d.get('sigma_max_error_upper'))} | "
                     f"{up(d.get('sigma_max_input_upper'))} | {rho} | {d['monotone_error']} / {d['monotone_input']} | "
                     f"{d['asymptotic']} |")
    return lines


def analysis_figures(config: Config, *, plant_set: PlantSet | None = None,
                     result: Analysis | None = None) -> dict[str, bytes]:
    """PNG bytes of the analysis figures by file name.

    The ILC condition over the plant set, the robust filters and the pole-zero maps; with the analysis
    ``result`` also the engineering views of its verdicts (:mod:`ilc_analysis.responses`): the Bode
    diagram of each joint's loop with its margins, zLP against the convergence disc, and (with a plant
    set) sigma_max of the coupled operator over frequency.
    """
    from ctilc_runtime.report.figures import png_bytes
    from ctilc_runtime.report.plots_analysis import ilc_condition_figure, pole_zero_figure, robust_filter_figure

    out = {"ilc_condition.png": png_bytes(ilc_condition_figure(config, plant_set=plant_set)),
           "robust_filters.png": png_bytes(robust_filter_figure(config)),
           "pole_zero.png": png_bytes(pole_zero_figure(config))}
    if result is not None:
        out.update(engineering_figures(config, result, plant_set=plant_set))
    return out


def engineering_figures(config: Config, result: Analysis, *, plant_set: PlantSet | None = None) -> dict[str, bytes]:
    """loop_bode.png, zlp_disc.png and (with a plant set and a coupled condition) coupled_sigma.png."""
    from ilc_analysis.responses import coupled_responses, learning_loci, loop_bodes

    from ctilc_runtime.report.figures import png_bytes
    from ctilc_runtime.report.plots_bode import loop_bode_figure
    from ctilc_runtime.report.plots_coupled import coupled_sigma_figure
    from ctilc_runtime.report.plots_locus import learning_locus_figure

    if not config.get("dob.enabled") or not all(j.dob_proper for j in result.joints):
        return {}                                        # no sampled PD + DOB loop to draw
    out = {"loop_bode.png": png_bytes(loop_bode_figure(loop_bodes(config, plant_set=plant_set)))}
    loci = learning_loci(config, result)
    alphas = [{k: j.ilc[k].worst_inertia_ratio for k in per} for j, per in zip(result.joints, loci)]
    if any(loci):
        out["zlp_disc.png"] = png_bytes(learning_locus_figure(loci, alphas=alphas))
    if plant_set is not None and result.coupled:
        responses = coupled_responses(config, plant_set)
        if responses:
            out["coupled_sigma.png"] = png_bytes(coupled_sigma_figure(
                responses, conditions=result.coupled, transients=result.transient or {}))
    return out


def write_analysis(result: Analysis, config: Config, out_dir: str | Path, *,
                   plant_set: PlantSet | None = None) -> list[Path]:
    """Write analysis.json, analysis.md and figures/*.png atomically."""
    from ctilc_runtime.output.atomic import write_bytes

    out = Path(out_dir)
    paths = [write_json(out / "analysis.json", result.to_dict()), write_text(out / "analysis.md", analysis_markdown(result))]
    for name, data in analysis_figures(config, plant_set=plant_set, result=result).items():
        paths.append(write_bytes(out / "figures" / name, data))
    return paths


def arm_defaults_section(config: Config) -> tuple[str, dict[str, Any]]:
    """Markdown and JSON of another arm's import (locked joints, tool frame) and derived defaults."""
    from ctilc_runtime.experiment.arm_config import arm_defaults, arm_robot

    robot = arm_robot(config)
    defaults = arm_defaults(config).to_dict()
    data = {"robot_import": {**robot.chain.to_dict(), "tool_frame": robot.tool_name}, "defaults": defaults}
    locked = ", ".join(f"`{n}` ({why})" for n, why in robot.chain.reasons.items()) or "none"
    md = ["### The arm and its derived defaults", "",
          f"{robot.n_joints} joints ({', '.join(robot.joint_names)}); locked: {locked}; tool frame "
          f"`{robot.tool_name}`.", "", "| key | value | reason |", "|---|---|---|"]
    md += [f"| `{k}` | {d['value']} | {d['reason']} |" for k, d in defaults.items()]
    return "\n".join(md) + "\n", data
