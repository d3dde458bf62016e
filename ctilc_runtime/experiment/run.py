"""The paper's experiment on the simulated arm: four configurations, N iterations, validation.

:func:`run_experiment` plans the jobs (:mod:`ctilc_runtime.experiment.jobs`), runs them
in worker processes, validates both ILCs against the analysis
(:mod:`ctilc_runtime.experiment.validation`) and assembles the results:

* CT: one trial (seed 0).
* CT+DOB: trials 0..N-1 (seeds 0..N-1); its trial 0 is the configuration's
  result, all N are the no-ILC references of the validation (the same
  disturbance realizations the ILC trials see).
* CT+DOB+Ctrl-ILC, CT+DOB+Cmd-ILC: trials 0..N-1 (trial 0 without ILC
  input, so it equals CT+DOB's trial 0), plus three noise-free trials each
  for the contraction.

Per configuration, iteration and joint the max and RMS error (deg) are
reported; Table 1 is taken at ``table_iteration`` (the paper's 5th
iteration; the last trial when fewer were run) beside the paper's values.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from ilc_analysis import paper
from ilc_analysis.exceptions import InvalidParameter

from ctilc_runtime.output.atomic import write_json, write_text
from ctilc_runtime.experiment.jobs import SPECS, Arm, Job, JobResult, learning_laws, run_jobs
from ctilc_runtime.experiment.runtime_config import RunSettings
from ctilc_runtime.experiment.run_predictions import run_models
from ctilc_runtime.experiment.validation import Validation, coupling_matrix, validate

__all__ = ["plan_jobs", "baseline_jobs", "relative_paths", "ConfigurationResult", "ExperimentResult", "run_experiment", "table1", "table1_markdown"]

#: Noise-free trials run per ILC type for the contraction (e^0, e^1, e^2).
CONTRACTION_TRIALS = 3


def plan_jobs(settings: RunSettings) -> list[Job]:
    """The jobs of one experiment, in a fixed order (results never depend on scheduling)."""
    n = settings.iterations
    return [Job("CT", 1), Job("CT+DOB", n), Job("CT+DOB+Ctrl-ILC", n), Job("CT+DOB+Cmd-ILC", n),
            Job("CT+DOB+Ctrl-ILC", CONTRACTION_TRIALS, noise=False),
            Job("CT+DOB+Cmd-ILC", CONTRACTION_TRIALS, noise=False)]


@dataclass(frozen=True, eq=False)
class ConfigurationResult:
    """One configuration: errors per iteration and joint, and its validation.

    Attributes
    ----------
    name : str
    rms_deg, max_deg : list of list of float
        Per iteration (one for CT and CT+DOB), per joint (deg).
    validation : Validation or None
        For the two ILC configurations.
    trials_rms_deg : list of list of float
        Every trial run (CT+DOB: all N references).
    files : list of str
    """

    name: str
    rms_deg: list[list[float]]
    max_deg: list[list[float]]
    validation: Validation | None
    trials_rms_deg: list[list[float]]
    files: list[str]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (contract keys first)."""
        spec = SPECS[self.name]
        out: dict[str, Any] = {"rms_deg": self.rms_deg, "max_deg": self.max_deg}
        if self.validation is not None:
            out["validation"] = self.validation.to_dict()
        out.update({"dob": spec.dob, "ilc": spec.ilc, "iterations": len(self.rms_deg),
                    "trials_rms_deg": self.trials_rms_deg, "files": self.files})
        return out


@dataclass(frozen=True, eq=False)
class ExperimentResult:
    """Everything ``ctilc run`` reports.

    Attributes
    ----------
    configurations : dict of ConfigurationResult
        Keyed by the paper's names, in the paper's order.
    table : dict
        Table 1 (ours and the paper's) at ``table_trial``.
    table_trial : int
        The ILC iteration of Table 1 and Fig. 8: ``table_iteration``, or the last when fewer ran.
    coupling : ndarray (6, 6)
        M^-1 M0 of the arm at q_d(0).
    settings : RunSettings
    errors_rad : dict
        Error records (n, 6) at the table trial per configuration (for Fig. 8).
    time_s : ndarray
    figures : list of str
    """

    configurations: dict[str, ConfigurationResult]
    table: dict[str, Any]
    table_trial: int
    coupling: np.ndarray
    settings: RunSettings
    errors_rad: dict[str, np.ndarray]
    time_s: np.ndarray
    figures: tuple[str, ...] = ()

    @property
    def passed(self) -> bool:
        """Every joint of both ILC validations passed."""
        return all(all(c.validation.passed) for c in self.configurations.values() if c.validation is not None)

    def to_dict(self) -> dict[str, Any]:
        """The ``ctilc run`` JSON object (deterministic: no timing)."""
        return {"configurations": {k: v.to_dict() for k, v in self.configurations.items()},
                "passed": self.passed, "table1": self.table, "coupling_M_inv_M0": self.coupling.tolist(),
                "figures": list(self.figures), "config": self.settings.to_dict()}


def table1(configs: dict[str, ConfigurationResult], trial: int, *, paper_columns: bool = True) -> dict[str, Any]:
    """Our Table 1 at ``trial`` (ILC configurations; CT and CT+DOB have one trial) and, for the RA605, the paper's."""
    ours = {}
    for name, c in configs.items():
        j = min(trial, len(c.rms_deg) - 1)
        ours[name] = {"max_deg": c.max_deg[j], "rms_deg": c.rms_deg[j], "iteration": j}
    used = max(v["iteration"] for v in ours.values())
    return {"iteration": used, "requested_iteration": trial, "ours": ours,
            "paper": {k: {m: list(v) for m, v in d.items()} for k, d in paper.TABLE1.items()} if paper_columns
            else None}


def table1_markdown(table: dict[str, Any]) -> str:
    """Table 1 as Markdown: ours beside the paper's, per configuration and joint (deg)."""
    n = len(next(iter(table["ours"].values()))["rms_deg"])
    head = "| configuration | metric | " + " | ".join(f"J{i}" for i in range(1, n + 1)) + " |"
    with_paper = table.get("paper") is not None
    title = "ours / paper (deg)" if with_paper else "(deg)"
    lines = [f"Table 1 at iteration {table['iteration']}: {title}", "", head, "|" + "---|" * (n + 2)]
    for name, ours in table["ours"].items():
        for metric in ("max_deg", "rms_deg"):
            cells = ([f"{o:.4f} / {p:.3f}" for o, p in zip(ours[metric], table["paper"][name][metric])] if with_paper
                     else [f"{o:.4f}" for o in ours[metric]])
            lines.append(f"| {name} | {metric.split('_')[0].upper()} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _validations(settings: RunSettings, results: list[JobResult], coupling: np.ndarray,
                 arm: Arm | None = None) -> dict[str, Validation]:
    by = {(r.job.configuration, r.job.noise): r for r in results}
    models = run_models(settings, arm, coupling, {SPECS[n].ilc: by[(n, False)] for n in
                                                  ("CT+DOB+Ctrl-ILC", "CT+DOB+Cmd-ILC")}) if arm is not None else {}
    tol = {"contraction_abs_tol": settings.contraction_abs_tol, "contraction_rel_tol": settings.contraction_rel_tol,
           "converged_tol": settings.converged_tol}
    out = {}
    for name in ("CT+DOB+Ctrl-ILC", "CT+DOB+Cmd-ILC"):
        kind = SPECS[name].ilc
        noise_free = by[(name, False)]
        out[name] = validate(kind, learning_laws(settings, kind), settings.controller, coupling,
                             noise_free_errors=noise_free.errors_rad, noise_free_v1=noise_free.inputs[1],
                             ilc_errors=by[(name, True)].errors_rad, reference_errors=by[("CT+DOB", True)].errors_rad,
                             tolerances=tol, models=models.get(kind))
    return out


def _configurations(results: list[JobResult], validations: dict[str, Validation]) -> dict[str, ConfigurationResult]:
    by = {r.job.configuration: r for r in results if r.job.noise}
    extra = {r.job.configuration: r.files for r in results if not r.job.noise}
    out = {}
    for name in paper.CONFIGURATIONS:
        r = by[name]
        keep = len(r.rms_deg) if SPECS[name].ilc else 1
        out[name] = ConfigurationResult(name, r.rms_deg[:keep], r.max_deg[:keep], validations.get(name),
                                        r.rms_deg, r.files + extra.get(name, []))
    return out


FigureWriter = Callable[["ExperimentResult", Path], list[str]]


def baseline_jobs(settings: RunSettings) -> list[Job]:
    """The jobs of :func:`plan_jobs` without ILC (CT, CT+DOB): they do not depend on the learning law."""
    return [j for j in plan_jobs(settings) if not SPECS[j.configuration].ilc]


def run_experiment(settings: RunSettings, *, out: str | Path | None = None, workers: int | None = None,
                   figures: FigureWriter | None = None,
                   progress: Callable[[str], None] | None = None,
                   baselines: Sequence[JobResult] = ()) -> ExperimentResult:
    """Run the four configurations, validate both ILCs and (with ``out``) write everything.

    Parameters
    ----------
    settings : RunSettings
    out : str or Path, keyword-only, optional
        Output directory: per-trial NPZ and progress JSON while running, then
        ``results.json``, ``table1.md`` and (``figures``) the PNGs.
    workers : int, keyword-only, optional
        Worker processes (default ``settings.workers``).
    figures : callable, keyword-only, optional
        ``figures(result, out_dir) -> paths`` draws the figures when ``out`` is
        given (e.g. :func:`ctilc_runtime.report.plots_runs.write_run_figures`);
        computation never imports plotting, so the caller injects it.  ``None``
        (or ``False``) draws nothing.
    progress : callable, keyword-only, optional
        Receives one-line progress messages.
    baselines : sequence of JobResult, keyword-only
        Results of :func:`baseline_jobs` run with settings that differ from ``settings`` in the ILC
        law alone (the report's laws section shares them across laws: the CT and CT+DOB trials do not
        depend on the learning law, and each job is seeded by its own identity); a planned job equal
        to a baseline's job is taken from it instead of being simulated again.  ILC jobs are never
        taken.  Not written to ``out`` (use it without ``out``).

    Raises
    ------
    SimulationDiverged, ILCDiverged
        The first failing job's error (its completed trials are on disk).
    """
    say = progress or (lambda message: None)
    out_dir = None if out is None else Path(out)
    jobs = plan_jobs(settings)
    n_trials = sum(j.n_trials for j in jobs)
    say(f"running {n_trials} trial{'s' if n_trials != 1 else ''} in {len(jobs)} job{'s' if len(jobs) != 1 else ''}")
    given = {r.job: r for r in baselines if not SPECS[r.job.configuration].ilc}
    if given and out_dir is not None:
        raise InvalidParameter("baselines: expected none when writing to out (their trials are not on disk), "
                               f"got {len(given)}")
    todo = [j for j in jobs if j not in given]
    ran = iter(run_jobs(settings, todo, out=out_dir, workers=settings.workers if workers is None else workers))
    results = [given[j] if j in given else next(ran) for j in jobs]
    for r in results:
        r.raise_failure()
    arm = Arm(settings)
    coupling = coupling_matrix(arm.robot.mj_model, arm.pin_nominal, arm.trajectory.q_rad[0])
    say("validating against the sampled-loop analysis")
    configs = _configurations(results, _validations(settings, results, coupling, arm))
    table = table1(configs, settings.table_iteration, paper_columns=settings.robot_model == "ra605")
    by = {r.job.configuration: r for r in results if r.job.noise}
    errors = {n: by[n].errors_rad[v["iteration"]] for n, v in table["ours"].items()}
    result = ExperimentResult(configs, table, table["iteration"], coupling, settings, errors, arm.trajectory.time_s)
    if out_dir is not None:
        result = _write(result, out_dir, figures, say)
    return result


def _write(result: ExperimentResult, out_dir: Path, figures: FigureWriter | None,
           say: Callable[[str], None]) -> ExperimentResult:
    paths: list[str] = []
    if figures:
        say("drawing figures")
        paths = list(figures(result, out_dir))
    result = ExperimentResult(result.configurations, result.table, result.table_trial, result.coupling,
                              result.settings, result.errors_rad, result.time_s, tuple(paths))
    write_text(out_dir / "table1.md", table1_markdown(result.table))
    write_json(out_dir / "results.json", relative_paths(result.to_dict(), out_dir))
    return result


def relative_paths(data: dict[str, Any], out_dir: str | Path) -> dict[str, Any]:
    """results.json with its trial and figure paths relative to ``out_dir``: the same run into two folders
    writes the same file (review finding: absolute paths made them differ)."""
    root = Path(out_dir).resolve()
    rel = lambda f: Path(f).resolve().relative_to(root).as_posix() if root in Path(f).resolve().parents else f  # noqa: E731
    for conf in data["configurations"].values():
        conf["files"] = [rel(f) for f in conf.get("files", [])]
    data["figures"] = [rel(f) for f in data.get("figures", [])]
    return data
