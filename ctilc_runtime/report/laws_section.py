"""The report's ``laws`` section: every ILC law on the simulated arm, compared in one table and one figure.

Setup (a pure function of the configuration; no shared state, so the section may run in its own
process): for each law of :data:`ilc_analysis.design.law_rules.RULE_LAWS` the configured arm runs the
paper's experiment (:func:`ctilc_runtime.experiment.run.run_experiment`, both ILC types, with the
same seeded disturbances and the same validation as the ``runs`` section) with

* the law's gains from the stated rules of :mod:`ilc_analysis.design.law_rules` (from the nominal model,
  never tuned on a result; the paper's robust filter Q is kept for every law; ``inversion`` is the
  paper's law);
* fewer and shorter trials than the ``runs`` section, to keep ``ctilc reproduce`` reasonable:
  ``min(experiment.iterations, LAWS_ITERATIONS)`` trials of ``min(LAWS_DURATION_S,
  experiment.duration_s / 2)`` seconds (``--quick`` reduces both through its own overrides).

Figures per law and ILC type (RMS over the trial, per joint, in degrees; the plant is the MuJoCo arm):

* converged RMS / floor: the last trial's RMS over the non-repetitive floor (the RMS of the CT+DOB
  error's trial-to-trial part, which no ILC removes; the validation's ``converged_over_floor``);
* iterations to converge: the first trial j whose RMS has made REDUCTION_REACHED (90 %) of the
  run's best reduction RMS_0 - min_j RMS_j (0: trial 0 is the best), and last / best: the last
  trial's RMS over the smallest (> 1: the error grew again after its best trial, not monotone);
* the validation verdicts (validated / refuted / inconclusive joints), and the certified ||E||_inf
  of each joint's sampled loop at the arm's inertia ratio (``hinf_siso``, the run's own plant).

What was simulated: ``setup.baseline_trials`` (the CT and CT+DOB trials, once for every law) and
each law's ``trials_simulated`` (its ILC trials, noisy and noise-free, both types), each of
``setup.duration_s``.

The comparison decides no exit status (``passed`` is True): it compares alternatives to the
configured law; a law that diverges is reported with its failure, not raised.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ilc_analysis.config.schema import Config, load_config
from ilc_analysis.exceptions import SimulationDiverged
from ilc_analysis.design.law_rules import EPS, KAPPA, LTI_POLE_HZ, RULE_LAWS, rule_overrides

__all__ = ["LAWS_ITERATIONS", "LAWS_DURATION_S", "REDUCTION_REACHED", "laws_setup", "law_config", "compare_laws",
           "iterations_to_converge", "laws_markdown", "laws_section"]

#: Most trials per law and ILC type (the paper's ILC settles within 1-2 iterations; 5 show the plateau).
LAWS_ITERATIONS = 5
#: Longest trial of the comparison (s); at most half the runs section's trial.
LAWS_DURATION_S = 2.0
#: A joint has converged at the first trial that made this fraction of the run's best RMS reduction.
REDUCTION_REACHED = 0.9
KINDS = {"control": "CT+DOB+Ctrl-ILC", "command": "CT+DOB+Cmd-ILC"}


def laws_setup(config: Config) -> dict[str, Any]:
    """Trials and trial length of the comparison for ``config`` (module docstring)."""
    t_s = config.get("sampling.T_s")
    duration = min(LAWS_DURATION_S, config.get("experiment.duration_s") / 2.0)
    duration = max(round(duration / t_s) * t_s, 2.0 * config.get("trajectory.ramp_s"))
    return {"iterations": int(min(config.get("experiment.iterations"), LAWS_ITERATIONS)),
            "duration_s": float(duration)}


def law_config(config: Config, law: str, *, rules: list[str] | None = None) -> Config:
    """``config`` with ``law`` and its rule gains, and the comparison's trials (re-validated).

    Parameters
    ----------
    config : Config
    law : str
        One of :data:`ilc_analysis.design.law_rules.RULE_LAWS`.
    rules : list of str or None, keyword-only
        The law's ``rule_overrides(config, law)`` when the caller has them already (they discretize
        every joint's nominal plant: computed once per law, not once per use); None computes them.
    """
    from ctilc_runtime.experiment.runtime_config import RUNTIME_SCHEMA

    setup = laws_setup(config)
    if law == "inversion":
        overrides = ["ilc.law=inversion"]
    else:
        overrides = list(rule_overrides(config, law) if rules is None else rules)
    overrides += [f"experiment.iterations={setup['iterations']}", f"experiment.duration_s={setup['duration_s']!r}"]
    return load_config(None, overrides, schema=RUNTIME_SCHEMA, defaults=[config.to_dict()],
                       n_joints=config.n_joints)


def iterations_to_converge(rms_deg: Any) -> list[int]:
    """Per joint: the first trial whose RMS has made REDUCTION_REACHED of the run's best reduction
    (RMS_0 - min RMS); 0 when trial 0 is the best."""
    rms = np.asarray(rms_deg, dtype=np.float64)
    best = np.min(rms, axis=0)
    target = best + (1.0 - REDUCTION_REACHED) * (rms[0] - best)
    return [int(np.argmax(rms[:, i] <= target[i])) for i in range(rms.shape[1])]


def _kind_summary(conf: Any) -> dict[str, Any]:
    val = conf.validation.to_dict()
    verdicts = val["verdict"]
    return {"rms_deg": conf.rms_deg, "floor_rms_deg": val["floor_rms_deg"],
            "converged_over_floor": val["converged_over_floor"],
            "iterations_to_converge": iterations_to_converge(conf.rms_deg),
            "last_over_best": (np.asarray(conf.rms_deg)[-1] / np.min(conf.rms_deg, axis=0)).tolist(),
            "hinf_siso": val["hinf_siso"], "verdict": verdicts,
            "counts": {v: verdicts.count(v) for v in ("validated", "refuted", "inconclusive")},
            "contraction_predicted": val["contraction_predicted"],
            "contraction_measured": val["contraction_measured"]}


def _run_law(config: Config, law: str, baselines: tuple[Any, ...] = ()) -> dict[str, Any]:
    from ctilc_runtime.experiment.runtime_config import run_settings
    from ctilc_runtime.experiment.jobs import learning_laws
    from ctilc_runtime.experiment.run import plan_jobs, run_experiment

    rules = [] if law == "inversion" else rule_overrides(config, law)
    settings = run_settings(law_config(config, law, rules=rules))
    out: dict[str, Any] = {"overrides": rules,
                           "laws": {k: [x.to_dict() for x in learning_laws(settings, k)] for k in KINDS}}
    given = {b.job for b in baselines}
    # The trials this law's run simulates (the shared baselines are simulated once, by _baselines).
    out["trials_simulated"] = sum(j.n_trials for j in plan_jobs(settings) if j not in given)
    try:
        res = run_experiment(settings, workers=1, baselines=baselines)
    except SimulationDiverged as exc:                  # ILCDiverged included: a finding of this law, reported
        out["failure"] = f"{type(exc).__name__}: {exc}"
        return out
    out.update({k: _kind_summary(res.configurations[name]) for k, name in KINDS.items()})
    return out


def compare_laws(config: Config, *, workers: int | None = 1) -> dict[str, Any]:
    """Every law of :data:`RULE_LAWS` on the arm of ``config`` (module docstring): JSON-ready; the
    laws run by up to ``workers`` processes (``None``: the CPUs), the same result for any number."""
    rules = {"p": f"gamma = {KAPPA:g} / P_nom(1)",
             "pd": f"gamma_p, gamma_d = {KAPPA:g} x first-order expansion of (z^m P_nom)^-1 at z = 1",
             "lti": f"P-type gain through a first-order low-pass at {LTI_POLE_HZ:g} Hz",
             "gradient": "beta = 1 / ||P_nom||_inf^2", "norm_optimal": f"w_e = 1, w_v = 0, w_dv = {EPS:g} ||P_nom||_inf^2",
             "inversion": "L = (z P_nom)^-1 (the paper's law)"}
    base, results = _run_laws(config, workers=workers)
    return {"setup": {**laws_setup(config), "reduction_reached": REDUCTION_REACHED, "rules": rules,
                      "plant": "the simulated arm (MuJoCo plant, Pinocchio nominal); P_nom = G_bar (control) or "
                               "Gr_bar (command) per joint; hinf_siso: sampled loop at the arm's alpha_i",
                      "baseline_trials": sum(b.job.n_trials for b in base)},
            "laws": dict(zip(RULE_LAWS, results))}


def _baselines(config: Config) -> tuple[Any, ...]:
    """The CT and CT+DOB trials of the laws' setup, simulated once for every law (they do not depend
    on the learning law: :func:`ctilc_runtime.experiment.run.run_experiment`'s ``baselines``)."""
    from ctilc_runtime.experiment.runtime_config import run_settings
    from ctilc_runtime.experiment.jobs import run_jobs
    from ctilc_runtime.experiment.run import baseline_jobs

    settings = run_settings(law_config(config, RULE_LAWS[0]))
    results = run_jobs(settings, baseline_jobs(settings), workers=1)
    for r in results:
        r.raise_failure()
    return tuple(results)


def _run_laws(config: Config, *, workers: int | None) -> tuple[tuple[Any, ...], list[dict[str, Any]]]:
    """(the shared baselines, each law's summary in :data:`RULE_LAWS` order), the laws run by up to
    ``workers`` forked processes (the section is the longest of the report's pool, so it may fork once
    more); the same result for any ``workers`` (each law's run is deterministic)."""
    from ilc_analysis.compute.workers import run_tasks

    try:
        base = _baselines(config)
    except SimulationDiverged:             # each law then runs (and reports) its own failing baseline
        base = ()
    return base, run_tasks(_run_law, [(config, law, base) for law in RULE_LAWS], workers=workers, nested=True)


def _row(law: str, kind: str, s: dict[str, Any]) -> str:
    cof = np.asarray(s["converged_over_floor"])
    c = s["counts"]
    its = s["iterations_to_converge"]
    per = " ".join(f"{x:.2f}" for x in cof)
    return (f"| {law} | {kind} | {np.max(cof):.2f} (J{int(np.argmax(cof)) + 1}) | {per} | {max(its)} | "
            f"{np.max(s['last_over_best']):.2f} | {c['validated']}/{c['refuted']}/{c['inconclusive']} | "
            f"{np.max(s['hinf_siso']):.3f} |")


def laws_markdown(data: dict[str, Any]) -> str:
    """The section's Markdown: setup and the laws table."""
    st = data["setup"]
    md = ["## ILC laws on the arm", "",
          f"Every law on the simulated arm, {st['iterations']} trials of {st['duration_s']:g} s per ILC type "
          "(the runs section's seeded disturbances and validation), gains by stated rules from the nominal model "
          "(ilc_analysis/design/law_rules.py), the paper's robust filter Q for every law. Converged RMS / floor: the last "
          "trial's RMS over the non-repetitive floor; iterations to converge: first trial that made "
          f"{st['reduction_reached']:.0%} of the run's best RMS reduction (worst joint); last / best: the last trial's "
          "RMS over the smallest (worst joint; > 1: the error grew again); verdicts: validated / refuted / "
          "inconclusive joints; max $\\Vert E\\Vert_\\infty$: certified, sampled loop at the arm's inertia ratio. This comparison "
          "decides no exit status.", "",
          "| law | type | converged RMS / floor, worst joint | per joint 1..n | iterations to converge | "
          "last / best | verdicts v/r/i | max $\\Vert E\\Vert_\\infty$ |", "|---|---|---|---|---|---|---|---|"]
    for law, d in data["laws"].items():
        if "failure" in d:
            md.append(f"| {law} | both | failed: {d['failure']} | | | | | |")
            continue
        md += [_row(law, kind, d[kind]) for kind in KINDS]
    md += ["", "Rules: " + "; ".join(f"{k}: {v}" for k, v in st["rules"].items()) + "."]
    return "\n".join(md) + "\n"


def laws_section(config: Config, *, workers: int | None = 1) -> tuple[dict[str, Any], str, dict[str, bytes]]:
    """The ``laws`` section's (data, Markdown, figures): :func:`ctilc_runtime.report.build` wraps them
    in its ``Section`` (``passed`` True: the comparison decides no exit status)."""
    from ctilc_runtime.report.figures import png_bytes
    from ctilc_runtime.report.plots_laws import laws_rms_figure

    data = compare_laws(config, workers=workers)
    return data, laws_markdown(data), {"laws_rms_vs_iteration.png": png_bytes(laws_rms_figure(data))}
