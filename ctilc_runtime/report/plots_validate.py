"""The report of ``ctilc validate``: Bode of model vs identified plant, contraction per trial, error vs time.

Computation lives in :mod:`ctilc_runtime.experiment.validate_logs`; these functions only draw (Agg)
and write ``validation.json``, ``validation.html`` (self-contained, figures embedded with the helpers
of :mod:`ctilc_runtime.report.html`) and ``figures/*.png``.
"""

from __future__ import annotations

import html
from pathlib import Path
from typing import Any, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ctilc_runtime.output.atomic import write_json, write_text  # noqa: E402
from ctilc_runtime.report.figures import save_png  # noqa: E402
from ctilc_runtime.report.html import STYLE, _img, markdown_to_html  # noqa: E402

__all__ = ["bode_figure", "contraction_figure", "error_figure", "validation_markdown", "write_validation_report"]


def _grid(n: int) -> tuple[Figure, np.ndarray]:
    cols = min(3, n)
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(3.8 * cols, 2.9 * rows), squeeze=False)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    return fig, axes


def bode_figure(entry: Any) -> Figure:
    """|P| of the model (per-joint sampled loop) and of the identified plant with its confidence band."""
    ts = entry.setup.trials
    fig, axes = _grid(ts.n_joints)
    cutoffs = entry.setup.settings.ilc_robust_cutoff_hz
    for i, ax in enumerate(axes.flat[:ts.n_joints]):
        est, model = entry.frf[i], entry.model_frf[i]
        mag = np.abs(est.h)
        lo = np.maximum(mag - est.radius, mag * 1e-3)
        hi = np.where(np.isfinite(est.radius), mag + est.radius, np.nan)
        ax.fill_between(est.f_hz, lo, hi, color="tab:orange", alpha=0.3, lw=0,
                        label=f"{est.confidence:.0%} region")
        ax.loglog(est.f_hz, mag, color="tab:orange", lw=1.2, label="identified")
        ax.loglog(est.f_hz, np.abs(model), "k--", lw=1.0, label="model")
        ax.axvline(cutoffs[i], color="tab:gray", lw=0.8, ls=":")
        ax.set_title(f"{ts.joints[i]}: inside {entry.identified[i].model_within_confidence:.0%}", fontsize=9)
        ax.set_xlabel("f (Hz)", fontsize=8)
        ax.tick_params(labelsize=7)
        if i == 0:
            ax.set_ylabel(f"|P| ({'rad per rad/s^2' if ts.kind == 'control' else 'rad/rad'})", fontsize=8)
            ax.legend(fontsize=7)
    fig.suptitle(f"{ts.name}: plant v -> q~, model vs identified", fontsize=10)
    fig.tight_layout()
    return fig


def contraction_figure(entry: Any) -> Figure:
    """||e^{k+1} - e^k|| / ||e^k - e^{k-1}|| per trial and joint, with the predicted contraction."""
    ts = entry.setup.trials
    e = ts.errors_rad()
    d = [np.sqrt(np.mean((e[k + 1] - e[k]) ** 2, axis=0)) for k in range(len(e) - 1)]
    ratios = np.array([d[k + 1] / d[k] for k in range(len(d) - 1)])
    pred = entry.validation.to_dict()["contraction_predicted"]
    fig, ax = plt.subplots(figsize=(6.0, 3.4))
    for i in range(ts.n_joints):
        line, = ax.semilogy(range(2, len(e)), ratios[:, i], "o-", ms=3, label=ts.joints[i])
        ax.axhline(pred[i], color=line.get_color(), ls="--", lw=0.8)
    ax.set_xlabel("trial k", fontsize=8)
    ax.set_ylabel("||e^k - e^(k-1)|| / ||e^(k-1) - e^(k-2)||", fontsize=8)
    ax.set_title(f"{ts.name}: measured contraction per trial (dashed: predicted)", fontsize=9)
    ax.legend(fontsize=7, ncol=3)
    fig.tight_layout()
    return fig


def error_figure(entry: Any) -> Figure:
    """Measured error of the first and the last trial per joint (deg)."""
    ts = entry.setup.trials
    fig, axes = _grid(ts.n_joints)
    first, last = ts.trials[0], ts.trials[-1]
    for i, ax in enumerate(axes.flat[:ts.n_joints]):
        ax.plot(first.t_s, np.degrees(first.error_rad[:, i]), lw=0.7, color="tab:gray", label="trial 0")
        ax.plot(last.t_s, np.degrees(last.error_rad[:, i]), lw=0.7, color="tab:red", label=f"trial {last.index}")
        ax.set_title(ts.joints[i], fontsize=9)
        ax.set_xlabel("t (s)", fontsize=8)
        ax.tick_params(labelsize=7)
        if i == 0:
            ax.set_ylabel("q_d - q (deg)", fontsize=8)
            ax.legend(fontsize=7)
    fig.suptitle(f"{ts.name}: error vs time", fontsize=10)
    fig.tight_layout()
    return fig


def _fmt(values: Sequence[Any], spec: str = "{:.4f}") -> list[str]:
    return ["-" if v is None else (spec.format(v) if isinstance(v, float) else str(v)) for v in values]


def validation_markdown(data: dict[str, Any]) -> str:
    """The validation as Markdown tables (one per trial set)."""
    lines = ["# Validation of logged trials", "",
             f"**{'Every joint validated and the ILC condition holds on every identified plant' if data['passed'] else 'Some verdict fails'}.**",
             ""]
    for name, c in data["configurations"].items():
        v, i = c["validation"], c["identified"]
        lines += [f"## {name}", "",
                  f"{c['kind']}-based, {c['n_trials']} trials; contraction from the {c['definition']} trials; "
                  f"converged-error reference: {c['reference']}; model plant: {c['plant']['coupling_source']}.", "",
                  f"Identification: {i['method']} ({i['pairs_used']} trial pair(s)).", "",
                  "| joint | " + " | ".join(c["joints"]) + " |", "|" + "---|" * (len(c["joints"]) + 1)]
        rows = [("contraction predicted", v["contraction_predicted"]), ("contraction measured", v["contraction_measured"]),
                ("band", v["contraction_tolerance"]), ("converged RMS predicted (deg)", v["converged_rms_predicted_deg"]),
                ("converged RMS measured (deg)", v["converged_rms_measured_deg"]),
                ("one-step model error", v["model_error_one_step"]), ("verdict", v["verdict"]),
                ("identified hinf upper", i["hinf_upper"]), ("identified hinf lower", i["hinf_lower"]),
                ("identified holds", i["holds"]), ("model inside region (below Q cutoff)", i["model_within_confidence"])]
        lines += [f"| {label} | " + " | ".join(_fmt(vals)) + " |" for label, vals in rows]
        lines.append("")
    return "\n".join(lines) + "\n"


_CAPTIONS = {
    "bode": "identified frequency response from the ILC input to the tracking error per joint, with its 95 % "
            "confidence region, beside the analysis' model",
    "contraction": "measured contraction ||e(j+1) - e(j)|| / ||e(j) - e(j-1)|| per trial against the prediction",
    "error": "tracking error against time of the first and the last logged trial",
}


def _caption(name: str) -> str:
    """Caption in words of a validation figure ``figures/<set>_<kind>.png``."""
    return _CAPTIONS.get(name.rsplit("_", 1)[-1].split(".")[0], name)


def write_validation_report(results: Sequence[Any], data: dict[str, Any], out_dir: str | Path) -> list[str]:
    """Write ``validation.json``, ``validation.md``, ``validation.html`` and ``figures/*.png``; return the paths."""
    out = Path(out_dir)
    figs: list[tuple[str, bytes]] = []
    for entry in results:
        stem = entry.setup.trials.name.lower().replace("+", "_").replace("-", "_").replace(" ", "_")
        for kind, draw in (("bode", bode_figure), ("contraction", contraction_figure), ("error", error_figure)):
            if kind == "contraction" and len(entry.setup.trials.trials) < 3:
                continue
            fig = draw(entry)
            name = f"figures/{stem}_{kind}.png"
            figs.append((name, save_png(fig, out / name)))
            plt.close(fig)
    md = validation_markdown(data)
    body = markdown_to_html(md) + "\n" + "\n".join(_img(n, png, _caption(n)) for n, png in figs)
    page = (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>ctilc validate</title><style>{STYLE}</style>"
            f"</head><body>{body}<p><small>{html.escape(str(out))}</small></p></body></html>\n")
    paths = [str(out / "validation.json"), str(out / "validation.md"), str(out / "validation.html")] + \
        [str(out / n) for n, _ in figs]
    write_text(out / "validation.md", md)
    write_text(out / "validation.html", page)
    write_json(out / "validation.json", dict(data, files=paths))
    return paths
