"""Rendering and writing the stability analysis (JSON, Markdown, PNG)."""

from __future__ import annotations

from pathlib import Path

from ilc_analysis.analysis import Analysis
from ilc_analysis.config import Config

from ctilc_runtime.output.atomic import write_json, write_text

__all__ = ["analysis_markdown", "write_analysis", "analysis_figures"]


def analysis_markdown(result: Analysis) -> str:
    """Per-joint tables of the verdicts."""
    lines = ["# Stability analysis", "", f"**All conditions hold: {result.holds}**", "",
             "| joint | lemma | DOB proper | sampled loop stable (max abs pole) | "
             "ctrl-ILC nominal | ctrl-ILC sampled | cmd-ILC nominal | cmd-ILC sampled |",
             "|---|---|---|---|---|---|---|---|"]
    for j in result.joints:
        c, m = j.ilc["control"], j.ilc["command"]
        cell = lambda v: f"{v.hinf:.3g} @ {v.peak_hz:.3g} Hz {'ok' if v.holds else '**FAIL**'}"  # noqa: E731
        lines.append(f"| {j.joint} | {'ok' if j.lemma.passes else '**FAIL**'} | {j.dob_proper} | "
                     f"{j.sampled_stable.holds} ({j.sampled_spectral_radius:.4f}) | {cell(c.nominal)} | "
                     f"{cell(c.sampled)} | {cell(m.nominal)} | {cell(m.sampled)} |")
    lines += ["", "Robustness of ||Q(1 - zLP)||_inf on perturbed sampled plants (reported, not deciding):", "",
              "| joint | type | " + " | ".join(result.joints[0].ilc["control"].perturbed) + " |",
              "|---|---|" + "---|" * len(result.joints[0].ilc["control"].perturbed)]
    for j in result.joints:
        for kind, v in j.ilc.items():
            lines.append(f"| {j.joint} | {kind} | " + " | ".join(
                f"{p.hinf:.3g}{'' if p.holds else ' **FAIL**'}" for p in v.perturbed.values()) + " |")
    lines += ["", "Predicted converged-error gain |e_inf / d'| on the sampled plant:", "",
              "| joint | type | " + " | ".join(result.joints[0].ilc["control"].e_inf_gain) + " |",
              "|---|---|" + "---|" * len(result.joints[0].ilc["control"].e_inf_gain)]
    for j in result.joints:
        for kind, v in j.ilc.items():
            lines.append(f"| {j.joint} | {kind} | " + " | ".join(f"{g:.3g}" for g in v.e_inf_gain.values()) + " |")
    return "\n".join(lines) + "\n"


def analysis_figures(config: Config) -> dict[str, bytes]:
    """PNG bytes of the analysis figures by file name."""
    from ctilc_runtime.report.figures import png_bytes
    from ctilc_runtime.report.plots_analysis import ilc_condition_figure, pole_zero_figure, robust_filter_figure

    return {"ilc_condition.png": png_bytes(ilc_condition_figure(config)),
            "robust_filters.png": png_bytes(robust_filter_figure(config)),
            "pole_zero.png": png_bytes(pole_zero_figure(config))}


def write_analysis(result: Analysis, config: Config, out_dir: str | Path) -> list[Path]:
    """Write analysis.json, analysis.md and figures/*.png atomically."""
    from ctilc_runtime.output.atomic import write_bytes

    out = Path(out_dir)
    paths = [write_json(out / "analysis.json", result.to_dict()), write_text(out / "analysis.md", analysis_markdown(result))]
    for name, data in analysis_figures(config).items():
        paths.append(write_bytes(out / "figures" / name, data))
    return paths
