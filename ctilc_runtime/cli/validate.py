"""``ctilc validate --trials D [--config FILE] [--set K=V ...] [--robot M] [--pairs first|all] [--as-law] [--json]
[--out DIR]``

Logged ILC trials (trial-log format v2 or v1, or a ``ctilc run --out`` folder holding them) against the
analysis: measured contraction and converged error with run's definitions and JSON keys
(``validation``), the driven plant identified per joint from the trial differences by a lifted
least-squares fit with its confidence region (``identified``), the ILC condition re-checked on it
(``identified.hinf_upper``, ``identified.holds``), and the verdicts validated / refuted /
inconclusive per joint.  With --out: ``validation.json``, ``validation.html`` and ``figures/*.png``.

The logs are checked first (bad input, exit 2, naming trial and joint): a v2 set's recorded law and
controller agree with the configuration (``--as-law``: judge them with the configured law anyway),
each trial's input is the law's update of the previous trial, and every trial and companion set tracks
the same q_d.

Exit 0 when every joint is validated and the condition holds on every identified plant, 1 when one
fails (fail closed), 2 for bad input.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import IO, Any

from ctilc_runtime.cli._common import add_config_args


def register(subs: argparse._SubParsersAction) -> None:
    p = subs.add_parser("validate", help="validate logged trials against the analysis, identify the plant",
                        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--trials", type=Path, required=True, help="trial-log folder or a ctilc run --out folder")
    add_config_args(p)
    p.add_argument("--pairs", default="first", help="trial pairs for the identification: first (default) or all")
    p.add_argument("--as-law", action="store_true", dest="as_law",
                   help="judge the logs with the configured law even where the set records another")
    p.add_argument("--out", type=Path, default=None, help="write validation.json, validation.html, figures here")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace, out: IO[str]) -> int:
    from ctilc_runtime.experiment.validate_logs import validate_folder
    from ctilc_runtime.output.atomic import dumps_json

    results = validate_folder(args.trials, config=args.config, overrides=args.overrides, pairs=args.pairs,
                              robot=args.robot, as_law=args.as_law)
    data: dict[str, Any] = {"configurations": {r.setup.trials.name: r.to_dict() for r in results},
                            "passed": all(r.passed for r in results)}
    if args.out is not None:
        from ctilc_runtime.report.plots_validate import write_validation_report

        data["files"] = write_validation_report(results, data, args.out)
    out.write(dumps_json(data) if args.json else _text(data))
    for note in dict.fromkeys(n for r in results for n in r.notes):
        sys.stderr.write(f"ctilc validate: note: {note}\n")
    return 0 if data["passed"] else 1


def _row(values: Any, fmt: str = "{:8.4f}") -> str:
    return " ".join("    null" if v is None else fmt.format(v) for v in values)


def _text(data: dict[str, Any]) -> str:
    lines = []
    for name, c in data["configurations"].items():
        v, i = c["validation"], c["identified"]
        lines += [f"{name} ({c['kind']}-based, {c['n_trials']} trials in {c['trials']}; contraction: "
                  f"{c['definition']} trials; plant: {c['plant']['coupling_source']})",
                  f"  contraction predicted {_row(v['contraction_predicted'])}  (model {v.get('model', 'lti')})",
                  f"  contraction measured  {_row(v['contraction_measured'])}",
                  f"  band (abs)            {_row(v['contraction_tolerance'])}",
                  f"  converged RMS pred    {_row(v['converged_rms_predicted_deg'])}",
                  f"  converged RMS meas    {_row(v['converged_rms_measured_deg'])}",
                  f"  model error one step  {_row(v['model_error_one_step'])}  (limit {v['model_error_limit']:g})",
                  "  verdict               " + " ".join(f"{x[:8]:>8s}" for x in v["verdict"]),
                  f"  identified hinf upper {_row(i['hinf_upper'])}  ({i['confidence']:.0%} confidence)",
                  f"  identified hinf lower {_row(i['hinf_lower'])}",
                  "  identified holds      " + " ".join(f"{str(x):>8s}" for x in i["holds"]),
                  f"  model inside region   {_row(i['model_within_confidence'], '{:8.2f}')}  (below the Q cutoff)"]
    lines.append(f"verdict: {'every joint validated, the condition holds on the identified plants' if data['passed'] else 'SOME VERDICT FAILS'}")
    return "\n".join(lines) + "\n"
