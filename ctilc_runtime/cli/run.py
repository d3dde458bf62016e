"""``ctilc run [--config FILE] [--set K=V ...] [--iterations N] [--duration-s S] [--out DIR] [--json]``

Runs the paper's four configurations (CT, CT+DOB, CT+DOB+Ctrl-ILC,
CT+DOB+Cmd-ILC) on the simulated RA605-class arm for N iterations and
validates both ILCs against the analysis of the sampled loop.  Prints one
JSON object with --json (``"configurations"``: per configuration
``"rms_deg"``/``"max_deg"`` per iteration per joint, and ``"validation"`` for
the ILC ones), else Table 1 beside the paper's and the verdicts.  With
--out, every trial is written as it completes (NPZ + progress JSON), then
results.json, table1.md and the figures.

Exit 0 when every validation passed, 1 when one failed or the simulation
diverged, 2 for bad input.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import IO, Any

from ctilc_runtime.cli._common import add_config_args, robot_overrides


def register(subs: argparse._SubParsersAction) -> None:
    p = subs.add_parser("run", help="run CT / CT+DOB / both ILCs on the simulated arm and validate",
                        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_config_args(p, trajectory=True)
    p.add_argument("--iterations", default=None, help="trials per ILC configuration, 2..200 (trial 0 without ILC; experiment.iterations)")
    p.add_argument("--duration-s", default=None, dest="duration_s", help="trial length in s (experiment.duration_s)")
    p.add_argument("--out", type=Path, default=None, help="output directory (trials, results.json, figures)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def _overrides(args: argparse.Namespace) -> list[str]:
    from ilc_analysis.arguments import positive_float

    extra = []
    if args.iterations is not None:
        from ilc_analysis.arguments import bounded_int

        # [2, 200]: trial 0 runs without ILC and validation needs a learning trial (docs: how-to/bounds)
        n = bounded_int("iterations", args.iterations, 2, 200)
        extra.append(f"experiment.iterations={n}")
    if args.duration_s is not None:
        extra.append(f"experiment.duration_s={positive_float('duration_s', args.duration_s)!r}")
    return robot_overrides(args) + extra


def run(args: argparse.Namespace, out: IO[str]) -> int:
    from ctilc_runtime.output.atomic import dumps_json
    from ctilc_runtime.experiment.run import run_experiment
    from ctilc_runtime.experiment.arm_config import load_arm_config
    from ctilc_runtime.experiment.runtime_config import run_settings
    from ctilc_runtime.report.plots_runs import write_run_figures

    settings = run_settings(load_arm_config(args.config, _overrides(args), robot=args.robot))
    from ctilc_runtime.experiment.budget import check_budget    # (issue 11.7) refuse an oversized run first
    check_budget(settings)
    from ctilc_runtime.cli._common import progress_choice
    from ctilc_runtime.output.progress import enabled
    quiet = not enabled(sys.stderr, progress_choice(args))      # --progress/--no-progress, else only on a TTY
    t0 = time.perf_counter()
    result = run_experiment(settings, out=args.out, figures=write_run_figures,
                            progress=None if quiet else (lambda m: sys.stderr.write(f"[run] {m}\n")))
    wall_s = time.perf_counter() - t0
    if args.json:
        from ctilc_runtime.experiment.run import relative_paths

        data = result.to_dict() if args.out is None else relative_paths(result.to_dict(), args.out)
        data["wall_s"] = wall_s
        out.write(dumps_json(data))
    else:
        out.write(_text(result.to_dict(), wall_s))
    return 0 if result.passed else 1


def _row(values: Any, fmt: str = "{:8.4f}") -> str:
    return " ".join(fmt.format(v) for v in values)


def _text(data: dict[str, Any], wall_s: float) -> str:
    t = data["table1"]
    paper = t.get("paper")                      # None on any arm but the RA605 (issue 27: a TypeError here)
    n = len(next(iter(t["ours"].values()))["rms_deg"])
    lines = [f"Table 1 at iteration {t['iteration']} (deg; ours{', then the paper' + chr(39) + 's' if paper else ''}):",
             f"{'':34s}" + " ".join(f"{'J' + str(i):>8s}" for i in range(1, n + 1))]
    for name, ours in t["ours"].items():
        for metric in ("max_deg", "rms_deg"):
            tag = metric.split("_")[0].upper()
            lines.append(f"{name + ' ' + tag:26s} ours  " + _row(ours[metric]))
            if paper:
                lines.append(f"{'':26s} paper " + _row(paper[name][metric]))
    for name in ("CT+DOB+Ctrl-ILC", "CT+DOB+Cmd-ILC"):
        v = data["configurations"][name]["validation"]
        lines.append(f"{name} validation (tolerances {v['tolerances']}):")
        lines.append(f"  contraction predicted {_row(v['contraction_predicted'])}  (model {v.get('model', 'lti')})")
        for m, f in (v.get("models") or {}).items():
            lines.append(f"    model {m:15s} {_row(f['contraction_predicted'])}  "
                         + " ".join(x[:4] for x in f["verdict"]))
        lines.append(f"  contraction measured  {_row(v['contraction_measured'])}")
        lines.append(f"  converged RMS pred    {_row(v['converged_rms_predicted_deg'])}")
        lines.append(f"  converged RMS meas    {_row(v['converged_rms_measured_deg'])}")
        lines.append(f"  converged / floor     {_row(v['converged_over_floor'], '{:8.2f}')}")
        lines.append(f"  band (abs)           {_row(v['contraction_tolerance'])}")
        lines.append(f"  model error one step  {_row(v['model_error_one_step'])}  (limit {v['model_error_limit']:g})")
        lines.append("  verdict               " + " ".join(f"{x[:8]:>8s}" for x in v["verdict"]))
        for alt, a in v["alternatives"].items():
            lines.append(f"  alt. {alt:16s} {_row(a['predicted'])}  rejected: {sum(a['rejected'])}/{len(a['rejected'])}")
        lines.append("  passed                " + " ".join(f"{str(p):>8s}" for p in v["passed"]))
    lines.append(f"verdict: {'all validations pass' if data['passed'] else 'SOME VALIDATION FAILS'} "
                 f"({wall_s:.1f} s)")
    return "\n".join(lines) + "\n"
