"""The reference report of a setup: proofs, audit, analysis and validated runs.

The sections are data (:data:`SECTIONS`: name, builder, where it runs);
adding one is one line there.  :func:`build_report` computes them in
parallel processes (``concurrent.futures.ProcessPoolExecutor``, workers =
min(CPU count, pool sections)); the runs section, which has its own
worker processes (``experiment.workers``) and the trial progress, runs in
this process at the same time.  Each section renders its figures in the
process that computed it.  Finished sections are written at once (by this
process, so the output folder's manifest lists them) to
``DIR/sections/<name>.json`` and ``DIR/figures/`` (atomic writes), so an
interrupted run leaves the completed parts on disk; the report then lists
what is missing.  ``report.json`` is deterministic and does not depend on
the number of workers or the order sections finish in: no timestamps,
fixed float formatting, stable ordering, a deterministic ``provenance``
block (:mod:`~ctilc_runtime.report.provenance`).  Wall times and the time
of the run go to ``timing.json`` beside it (git-ignored for the committed
reference report), so regenerating an unchanged checkout changes no
tracked file.

``--quick`` (:data:`QUICK_OVERRIDES` and ``quick=True``): 3 iterations of
a 2 s trajectory, the DOB cutoff scan on 20 instead of 40 grid points
bisected to 1e-3 instead of 1e-4, and the margin-vs-cutoff figure on 16
instead of 48 cutoffs; every section is still computed.
"""

from __future__ import annotations

import importlib
import time
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ilc_analysis.config.schema import Config
from ilc_analysis.exceptions import SimulationDiverged
from ilc_analysis.results import joints_phrase

from ctilc_runtime.output.atomic import write_bytes, write_json, write_text
from ctilc_runtime.report.section_pool import section_workers, start_pool as _pool, stop_pool as _stop_pool

__all__ = ["Section", "SectionSpec", "SectionContext", "Report", "build_report", "write_report", "SECTIONS",
           "SECTION_ORDER", "QUICK_OVERRIDES", "TIMING_NAME"]

#: The file (beside report.json) with the wall times of the sections and the time of the run.
TIMING_NAME = "timing.json"

#: The reduced experiment of ``--quick``: a short trajectory and few iterations.
QUICK_OVERRIDES = ("experiment.iterations=3", "experiment.duration_s=2.0")


@dataclass(frozen=True)
class SectionSpec:
    """One section of the report.

    Attributes
    ----------
    name : str
        Key in report.json and file name under ``sections/``.
    builder : str
        ``"module:function"``; called as ``function(config, ctx)`` with a :class:`SectionContext`, it
        returns a :class:`Section` (imported where it runs, so a new section needs no import here).
    in_process : bool
        Run in this process rather than the pool (the runs: own worker processes, trial progress,
        trial files written under the output folder).
    cost : float
        Relative expected wall time (a scheduling hint only: the pool starts the costliest first, so
        the longest section does not start last; the report's order and content do not depend on it).
    """

    name: str
    builder: str
    in_process: bool = False
    cost: float = 1.0


@dataclass(frozen=True)
class SectionContext:
    """What a section builder gets besides the configuration."""

    out_dir: Path | None = None
    quick: bool = False
    run_progress: Callable[[str], None] | None = None


#: The report's sections in report order (the pool starts the costliest first; costs: measured wall
#: times of the paper's report, rounded).
SECTIONS: tuple[SectionSpec, ...] = (
    SectionSpec("lemma", "ctilc_runtime.report.build:_lemma", cost=0.5),
    SectionSpec("dob", "ctilc_runtime.report.build:_dob", cost=6.0),
    SectionSpec("audit", "ctilc_runtime.report.build:_audit", cost=0.3),
    SectionSpec("analysis", "ctilc_runtime.report.build:_analysis", cost=6.0),
    SectionSpec("runs", "ctilc_runtime.report.build:_runs", in_process=True, cost=9.0),
    SectionSpec("laws", "ctilc_runtime.report.build:_laws", cost=15.0),
)
SECTION_ORDER = tuple(spec.name for spec in SECTIONS)


@dataclass(frozen=True)
class Section:
    """One computed section: JSON data, Markdown, figures and its verdict."""

    name: str
    data: dict[str, Any]
    markdown: str
    figures: dict[str, bytes] = field(default_factory=dict)
    passed: bool = True
    wall_s: float = 0.0
    #: ``{LaTeX: presentation MathML}`` of the formulas in ``markdown`` (the HTML writer's lookup).
    math: dict[str, str] = field(default_factory=dict)
    #: Python objects other sections use after this one finishes (not written anywhere): the analysis
    #: section's ``Analysis`` and plant set, the runs' configuration dicts (the reconciliation table).
    shared: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)
    #: (category, message, file, line) of the warnings raised while it was computed: re-issued in the
    #: process that collects the section, so the CLI's one-line ``note:`` counts pool sections' warnings too.
    warnings: tuple[tuple[Any, str, str, int], ...] = field(default=(), compare=False, repr=False)


@dataclass(frozen=True)
class Report:
    """All sections computed so far and what is missing."""

    sections: dict[str, Section]
    config: dict[str, Any]
    missing: tuple[str, ...] = ()
    error: str = ""
    provenance: dict[str, str] = field(default_factory=dict)
    started_utc: str = ""

    @property
    def present_sections(self) -> list[str]:
        """Names of the sections this report has, in :data:`SECTION_ORDER`."""
        return [n for n in SECTION_ORDER if n in self.sections]

    @property
    def passed(self) -> bool:
        """Complete, and every section's verdicts hold."""
        return not self.missing and all(s.passed for s in self.sections.values())

    @property
    def data(self) -> dict[str, Any]:
        """report.json content."""
        out: dict[str, Any] = {"summary": self.summary(), "provenance": dict(self.provenance)}
        for name in SECTION_ORDER:
            if name in self.sections:
                out[name] = self.sections[name].data
        out["config"] = self.config
        out["missing"] = list(self.missing)
        if self.error:
            out["error"] = self.error
        return out

    @property
    def timing(self) -> dict[str, Any]:
        """timing.json content: when the run started (UTC) and each section's wall time."""
        return {"started_utc": self.started_utc,
                "sections_wall_s": {n: round(s.wall_s, 3) for n, s in self.sections.items()}}

    def summary(self, *, markup: bool = False) -> dict[str, Any]:
        """The verdict box, the findings (audit disagreements, margins below threshold, run verdicts) and the
        verdict per section (:func:`ctilc_runtime.report.summary.summarize`; ``markup``: texts keep their
        ``$...$`` LaTeX spans, for the Markdown and HTML writers)."""
        from ctilc_runtime.report.summary import summarize

        present = [n for n in SECTION_ORDER if n in self.sections]
        return summarize({n: self.sections[n].data for n in present},
                         {n: self.sections[n].passed for n in present}, self.missing, self.error,
                         provenance=self.provenance, config=self.config, markup=markup)


def _lemma(config: Config, _ctx: SectionContext | None = None) -> Section:
    from ilc_analysis.verdicts.gain_check import check_gain_pair
    from proofs.appendix_lemma import prove

    proof = prove()
    checks = [check_gain_pair(kp, kd, config.get("sampling.T_s")) for kp, kd in
              zip(config.get("pd.kp"), config.get("pd.kd"))]
    data = proof.to_dict()
    data["gain_checks"] = [dict(joint=j, **c.to_dict()) for j, c in enumerate(checks, 1)]
    md = [proof.to_markdown().replace("# Appendix lemma", "## Appendix lemma", 1), "",
          "### Numeric check of the configured gain pairs", "",
          "| joint | kp | kd | zeta | G_bar rel. deg. | G_bar min. phase | Gr_bar rel. deg. | Gr_bar zeros | "
          "Gr_bar min. phase |", "|---|---|---|---|---|---|---|---|---|"]
    for j, c in enumerate(checks, 1):
        md.append(f"| {j} | {c.gains.kp:g} | {c.gains.kd:g} | {c.gains.zeta:.4g} | {c.G.relative_degree} | "
                  f"{c.G.minimum_phase.holds} | {c.Gr.relative_degree} | "
                  f"{', '.join(f'{z.real:.6f}' for z in c.Gr.zeros)} | {c.Gr.minimum_phase.holds} |")
    return Section("lemma", data, "\n".join(md) + "\n", passed=proof.proven and all(c.lemma_holds for c in checks),
                   math=dict(proof.mathml))


def _dob(config: Config, ctx: SectionContext | None = None) -> Section:
    from ilc_analysis.dob.observer import design_q
    from ilc_analysis.dob.cutoff import cutoff_report, margin_sweep
    from ilc_analysis.systems.pd_loops import PdGains
    from proofs.dob_properness import prove

    from ctilc_runtime.report.figures import png_bytes
    from ctilc_runtime.report.plots_dob import margin_figure, sensitivity_figure

    proof = prove()
    gains = [PdGains(kp=p, kd=d) for p, d in zip(config.get("pd.kp"), config.get("pd.kd"))]
    cutoffs, order, dt = config.get("dob.cutoff_hz"), config.get("dob.order"), config.get("sampling.T_s")
    ctx = ctx or SectionContext()
    scan = dict(n_grid=20, rtol=1e-3) if ctx.quick else dict(n_grid=40, rtol=1e-4)
    reports = {f"delay_{d}": cutoff_report(gains=gains, cutoffs_hz=cutoffs, order=order, dt_s=dt, alpha_min=0.5,
                                           alpha_max=2.0, delay_samples=d, **scan) for d in (0, 1)}
    # The sweep runs past the largest stable cutoff of every joint, so each curve visibly ends at its limit.
    limits = [j.bound.max_stable_cutoff_hz for j in reports["delay_0"].joints if j.bound.max_stable_cutoff_hz]
    top_hz = 1.25 * max(limits + [max(cutoffs)])
    sweep_hz = np.geomspace(1.0, top_hz, 16 if ctx.quick else 48)
    sweeps = [margin_sweep(g, sweep_hz, order=order, dt_s=dt, alpha_min=0.5, alpha_max=2.0) for g in gains]
    figures = {"dob_sensitivity.png": png_bytes(sensitivity_figure([design_q(order, c) for c in cutoffs])),
               "dob_margins.png": png_bytes(margin_figure(sweeps, bounds=[j.bound for j in reports["delay_0"].joints],
                                                          cutoffs_hz=list(cutoffs),
                                                          phase_margin_deg=reports["delay_0"].joints[0].bound.phase_margin_deg))}
    data = {"proof": proof.to_dict(), "max_cutoff": {k: r.to_dict() for k, r in reports.items()},
            "scan": {**scan, "margin_sweep_points": int(sweep_hz.size)}}
    md = ["## DOB", "", f"Proof of properness for orders 1..4 (sympy): **{proof.proven}**", "",
          "Largest cutoff (Hz) keeping the sampled loop stable for every inertia ratio in [0.5, 2]:", "",
          "| joint | cutoff (Hz) | max stable, d = 0 | with PM >= 30 deg, d = 0 | max stable, d = 1 | "
          "with PM >= 30 deg, d = 1 |", "|---|---|---|---|---|---|"]
    def hz(x: float | None) -> str:                 # None: no cutoff in the scanned range keeps it (another arm's gains)
        return "none" if x is None else f"{x:.4g}"

    for a, b in zip(reports["delay_0"].joints, reports["delay_1"].joints):
        md.append(f"| {a.joint} | {a.cutoff_hz:g} | {hz(a.bound.max_stable_cutoff_hz)} | {hz(a.bound.max_pm_cutoff_hz)} | "
                  f"{hz(b.bound.max_stable_cutoff_hz)} | {hz(b.bound.max_pm_cutoff_hz)} |")
    passed = proof.proven and reports["delay_0"].given_cutoffs_stable
    return Section("dob", data, "\n".join(md) + "\n", figures, passed)


def _audit(_config: Config, _ctx: SectionContext | None = None) -> Section:
    from dataclasses import asdict

    from proofs.audit import audit, math_of, to_markdown

    items = audit()
    md = to_markdown(items).replace("# Equation audit", "## Equation audit", 1)
    return Section("audit", {"items": [asdict(i) for i in items]}, md, passed=True, math=math_of(items))


#: The last configuration analysed and its (plant set, analysis): the analysis section and the runs'
#: reconciliation table of one report share them instead of computing the plant set and analysis twice.
_ARM_ANALYSIS: dict[str, Any] = {}


def _arm_analysis(config: Config) -> tuple[Any, Any]:
    """(plant set, analysis) of ``config``'s arm, computed once per configuration object."""
    from ilc_analysis.analysis import analyze

    from ctilc_runtime.experiment.arm_plants import arm_plant_set

    if _ARM_ANALYSIS.get("config") is not config:
        plant_set = arm_plant_set(config)
        _ARM_ANALYSIS.update(config=config, value=(plant_set, analyze(config, plant_set=plant_set)))
    return _ARM_ANALYSIS["value"]


def _analysis(config: Config, _ctx: SectionContext | None = None) -> Section:
    from ctilc_runtime.report.analysis_section import analysis_figures, analysis_markdown, arm_defaults_section

    plant_set, result = _arm_analysis(config)
    md = analysis_markdown(result).replace("# Stability analysis", "## Stability analysis", 1)
    data = result.to_dict()
    if config.get("robot.model") != "ra605":         # another arm: what was derived from its model, and why
        arm_md, data["arm"] = arm_defaults_section(config)
        md = md + "\n" + arm_md
    return Section("analysis", data, md, analysis_figures(config, plant_set=plant_set, result=result),
                   result.holds,
                   shared={"arm_analysis": (plant_set, result)})


def _runs(config: Config, ctx: SectionContext | None = None) -> Section:
    """The validated runs; the reconciliation table is appended by :func:`_finish_runs` (it needs the analysis)."""
    from ctilc_runtime.experiment.run import run_experiment, table1_markdown
    from ctilc_runtime.report.figures import png_bytes
    from ctilc_runtime.report.plots_runs import error_vs_time_figure, rms_vs_iteration_figure, table1_figure
    from ctilc_runtime.experiment.runtime_config import run_settings

    settings = run_settings(config)
    ctx = ctx or SectionContext()
    out_dir = ctx.out_dir
    result = run_experiment(settings, out=None if out_dir is None else out_dir / "runs", figures=None,
                            progress=ctx.run_progress)
    data = result.to_dict()
    data.pop("config", None)                 # the report's config section holds it
    data["figures"] = []
    if out_dir is not None:                  # paths relative to the report: identical across output dirs
        for conf in data["configurations"].values():
            conf["files"] = [str(Path(f).resolve().relative_to(out_dir.resolve())) for f in conf.get("files", [])]
    confs = {k: v.to_dict() for k, v in result.configurations.items()}
    from ctilc_runtime.report.plots_contraction import contraction_figure

    validations = {k: confs[name]["validation"] for k, name in (("control", "CT+DOB+Ctrl-ILC"),
                                                                  ("command", "CT+DOB+Cmd-ILC"))
                   if name in confs and confs[name].get("validation")}
    figures = {"fig7_rms_vs_iteration.png": png_bytes(rms_vs_iteration_figure(confs)),
               "fig8_error_vs_time.png": png_bytes(error_vs_time_figure(result.time_s, result.errors_rad,
                                                                         iteration=result.table_trial)),
               "table1.png": png_bytes(table1_figure(result.table))}
    if validations:
        figures["contraction_prediction.png"] = png_bytes(contraction_figure(validations))
    md = ["## Runs on the simulated arm", "", table1_markdown(result.table), ""]
    return Section("runs", data, "\n".join(md) + "\n", figures, result.passed, shared={"confs": confs})


def _finish_runs(runs: Section, config: Config, analysis: Section | None) -> Section:
    """The runs' Markdown with the reconciliation table (the analysis section's result, else computed here)."""
    if analysis is not None and "arm_analysis" in analysis.shared:
        _ARM_ANALYSIS.update(config=config, value=analysis.shared["arm_analysis"])
    md = runs.markdown + "\n".join(_reconciliation(config, runs.shared["confs"])) + "\n"
    return replace(runs, markdown=md)


def _reconciliation(config: Config, confs: dict[str, Any]) -> list[str]:
    """One table per joint: every contraction figure of the report, each with the plant it refers to."""
    _, an = _arm_analysis(config)
    kinds = {"control": "CT+DOB+Ctrl-ILC", "command": "CT+DOB+Cmd-ILC"}
    md = ["### Predicted vs measured convergence: every contraction figure reconciled (per joint)", "",
          "Certified H-inf norms bound the trial-to-trial gain for every input; the run's figures are the "
          "ratio ||e2 - e1|| / ||e1 - e0|| on the arm's own learning step, hence smaller."]
    for j in range(len(an.joints)):
        ja = an.joints[j]
        md += ["", f"Joint {j + 1}:", "", "| figure | plant | control | command |", "|---|---|---|---|"]
        cell = lambda f: " | ".join(f(k) for k in kinds)  # noqa: E731
        md.append(f"| analysis H-inf, alpha = 1 | sampled loop, inertia ratio 1 (no mismatch) | "
                  + cell(lambda k: f"{ja.ilc[k].sampled_over_set.get(1.0, float('nan')):.3f}"
                         if 1.0 in ja.ilc[k].sampled_over_set else "n/a") + " |")
        md.append(f"| analysis H-inf, worst case | sampled loop over inertia ratios {ja.plant['inertia_ratio_range']} | "
                  + cell(lambda k: f"{ja.ilc[k].sampled.hinf:.3f} @ {ja.ilc[k].worst_inertia_ratio:.3f}") + " |")
        md.append(f"| coupled H-inf (upper) | {joints_phrase(len(an.joints))}, W = M^-1 M0 at trajectory samples | "
                  + cell(lambda k: f"{an.coupled[k].hinf_upper:.3f}" if an.coupled and k in an.coupled else "n/a")
                  + " |")
        md.append("| coupled H-inf of E^j (upper), j = 1.. | the same, worst over the samples; converges? | "
                  + cell(lambda k: _transient_cell(an, k)) + " |")
        md += _prediction_rows(confs, kinds, j, cell)
    return md


#: The plant each prediction model of the runs refers to (issue 24, ctilc_runtime/experiment/run_predictions.py).
_MODEL_PLANTS = {"lti": "coupled sampled loops, W at q_d(0), on the arm's v^1",
                 "lti_friction": "the same with the arm's viscous joint damping",
                 "ltv": "whole closed loop linearized along trial 0 (MuJoCo + Pinocchio derivatives)"}


def _transient_cell(an: Any, kind: str) -> str:
    tr = (an.transient or {}).get(kind)
    if tr is None:
        return "n/a"
    powers = ", ".join(f"{x:.3f}" for x in tr.transient)
    return f"{powers} ({'converges' if tr.converges else 'not certified'})"


def _prediction_rows(confs: dict[str, Any], kinds: dict[str, str], j: int, cell: Any) -> list[str]:
    """SISO, every model's prediction (the default marked), measured, verdict of joint j."""
    val = lambda k: confs[kinds[k]]["validation"]  # noqa: E731
    rows = [f"| SISO prediction for the run | per-joint loop at alpha_i = 1/W_ii(q_d(0)) | "
            + cell(lambda k: f"{val(k)['contraction_predicted_siso'][j]:.3f}") + " |"]
    models = val("control").get("models") or {"lti": {"contraction_predicted": val("control")["contraction_predicted"]}}
    default = val("control").get("model", "lti")
    for name in models:
        mark = " (default)" if name == default else ""
        rows.append(f"| predicted for the run, model {name}{mark} | {_MODEL_PLANTS.get(name, name)} | "
                    + cell(lambda k: f"{(val(k).get('models') or {}).get(name, val(k))['contraction_predicted'][j]:.3f}")
                    + " |")
    rows.append("| measured | the MuJoCo arm (noise-free trials 0-2) | "
                + cell(lambda k: f"{val(k)['contraction_measured'][j]:.3f}") + " |")
    rows.append(f"| verdict ({default}) | band abs_tol + eps (2 c_pred + g), eps and g of {default}; "
                "model error <= limit | " + cell(lambda k: val(k)['verdict'][j]) + " |")
    return rows


def _laws(config: Config, _ctx: SectionContext | None = None) -> Section:
    from ctilc_runtime.report.laws_section import laws_section      # every ILC law on the arm (issue 13)

    from ilc_analysis.design.law_rules import RULE_LAWS

    # The longest pool section: its laws run in up to section_workers processes (1 when serial).
    data, md, figures = laws_section(config, workers=section_workers(len(RULE_LAWS)))
    return Section("laws", data, md, figures, passed=True)       # a comparison: decides no exit status


def _compute(spec: SectionSpec, config: Config, ctx: SectionContext) -> Section:
    """Build one section (in a pool worker or here) and time it."""
    mod, _, func = spec.builder.partition(":")
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default")
        sec = getattr(importlib.import_module(mod), func)(config, ctx)
    raised = tuple((w.category, str(w.message), w.filename, w.lineno) for w in caught)
    return replace(sec, wall_s=time.perf_counter() - t0, warnings=raised)


def _reissue(section: Section) -> None:
    """Issue the section's recorded warnings again here (where the caller records them)."""
    for category, message, filename, lineno in section.warnings:
        warnings.warn_explicit(message, category, filename, lineno)


def _save_section(section: Section, out_dir: Path) -> None:
    write_json(out_dir / "sections" / f"{section.name}.json", section.data)
    for name, png in section.figures.items():
        write_bytes(out_dir / "figures" / name, png)


def _failure(name: str, exc: BaseException) -> str:
    if isinstance(exc, KeyboardInterrupt):
        return f"interrupted during {name}"
    return f"{name}: {type(exc).__name__}: {exc}"


def build_report(config: Config, *, out_dir: str | Path | None = None,
                 progress: Callable[[str], None] | None = None,
                 run_progress: Callable[[str], None] | None = None, quick: bool = False,
                 workers: int | None = None) -> Report:
    """Compute every section, in parallel processes, writing each as it completes when ``out_dir`` is given.

    Parameters
    ----------
    config : Config
        The full (analysis + runtime) configuration.
    out_dir : path, keyword-only, optional
        Where sections, figures and trial records go as they complete.
    progress : callable, keyword-only, optional
        Called with a section name as it starts.
    run_progress : callable, keyword-only, optional
        Receives the runtime's progress messages.
    quick : bool, keyword-only
        The coarser scans of ``--quick`` (module docstring).
    workers : int, keyword-only, optional
        Pool processes (default :func:`section_workers`); 1 computes every section here, in order.

    Returns
    -------
    Report
        With ``missing`` naming the sections that did not complete (after an
        interrupt or a simulation failure, whose message is in ``error``).
        The same report.json whatever ``workers`` is.
    """
    from datetime import datetime, timezone

    from ctilc_runtime.report.provenance import provenance

    started = datetime.now(timezone.utc).isoformat(timespec="seconds")
    out = None if out_dir is None else Path(out_dir)
    say = progress or (lambda _m: None)
    ctx = SectionContext(out_dir=out, quick=quick, run_progress=run_progress)
    pooled = sorted((spec for spec in SECTIONS if not spec.in_process), key=lambda spec: -spec.cost)
    n_workers = section_workers(len(pooled)) if workers is None else int(workers)
    done: dict[str, Section] = {}
    errors: list[str] = []

    def finished(sec: Section) -> None:
        _reissue(sec)
        done[sec.name] = sec
        if out is not None:
            _save_section(sec, out)

    if n_workers <= 1 or not pooled:
        for spec in SECTIONS:
            say(spec.name)
            try:
                finished(_compute(spec, config, ctx))
            except (KeyboardInterrupt, SimulationDiverged) as exc:   # includes ILCDiverged: keep what was computed
                errors.append(_failure(spec.name, exc))
                break
    else:
        errors = _build_parallel(config, ctx, pooled, n_workers, say, finished)
    if "runs" in done:
        done["runs"] = _finish_runs(done["runs"], config, done.get("analysis"))
    missing = tuple(n for n in SECTION_ORDER if n not in done)
    sections = {n: done[n] for n in SECTION_ORDER if n in done}
    return Report(sections, config.to_dict(), missing, "; ".join(errors), provenance(config.to_dict()), started)


def _build_parallel(config: Config, ctx: SectionContext, pooled: list[SectionSpec], n_workers: int,
                    say: Callable[[str], None], finished: Callable[[Section], None]) -> list[str]:
    """Pool sections in worker processes while the in-process ones run here; returns the failures.

    A collector thread takes each pool section as it completes (written at once, as in a serial
    build); this thread runs the in-process sections and alone receives SIGINT / SIGTERM."""
    import threading
    from concurrent.futures import FIRST_COMPLETED, wait

    errors: list[str] = []
    pool = _pool(n_workers)
    futures: dict[Any, SectionSpec] = {}
    consumed: set[str] = set()
    lock = threading.Lock()
    stop = threading.Event()
    crash: list[BaseException] = []

    def take(fut: Any) -> None:
        with lock:
            if futures[fut].name in consumed:
                return
            consumed.add(futures[fut].name)
            exc = fut.exception()
            if exc is None:
                say(futures[fut].name)
                finished(fut.result())
            elif isinstance(exc, SimulationDiverged):     # includes ILCDiverged: keep what was computed
                errors.append(_failure(futures[fut].name, exc))
            else:
                raise exc

    def collect() -> None:
        pending = set(futures)
        try:
            while pending and not stop.is_set():
                ready, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
                for fut in sorted(ready, key=lambda f: SECTION_ORDER.index(futures[f].name)):
                    take(fut)
        except BaseException as exc:                      # noqa: BLE001 - re-raised in the main thread
            crash.append(exc)

    for spec in pooled:
        # Callables stay here: the pool sections get the picklable part of the context.
        futures[pool.submit(_compute, spec, config, replace(ctx, run_progress=None))] = spec
    collector = threading.Thread(target=collect, name="ctilc-report-sections", daemon=True)
    collector.start()
    current = ""
    try:
        for spec in SECTIONS:
            if spec.in_process:
                current = spec.name
                say(spec.name)
                try:
                    finished(_compute(spec, config, ctx))
                except SimulationDiverged as exc:
                    errors.append(_failure(spec.name, exc))
        current = ""
        while collector.is_alive():
            collector.join(timeout=0.2)
    except KeyboardInterrupt:
        stop.set()
        collector.join()
        for fut in sorted(futures, key=lambda f: SECTION_ORDER.index(futures[f].name)):
            if fut.done() and not fut.cancelled() and fut.exception() is None:
                take(fut)                                 # keep what finished before the interrupt
        running = [current] * bool(current) + [s.name for s in futures.values() if s.name not in consumed]
        errors.insert(0, f"interrupted during {', '.join(running)}")
        _stop_pool(pool)
        return errors
    if crash:
        _stop_pool(pool)
        raise crash[0]
    pool.shutdown(wait=True)
    return errors


def report_markdown(report: Report) -> str:
    """The whole report as Markdown (:func:`ctilc_runtime.report.markdown_report.report_markdown`)."""
    from ctilc_runtime.report.markdown_report import report_markdown as markdown

    return markdown(report)


def write_report(report: Report, out_dir: str | Path) -> list[Path]:
    """Write report.json, report.md, the self-contained report.html and timing.json atomically.

    Returns the paths of the three report files (timing.json is written too, not listed)."""
    from ctilc_runtime.report.html import render_html

    out = Path(out_dir)
    for sec in report.sections.values():
        for name, png in sec.figures.items():
            write_bytes(out / "figures" / name, png)
    paths = [write_json(out / "report.json", report.data), write_text(out / "report.md", report_markdown(report)),
             write_text(out / "report.html", render_html(report))]
    write_json(out / TIMING_NAME, report.timing)
    return paths
