"""``ctilc campaign --spec FILE.toml --out DIR [--executor local|dask] [--scheduler ADDR] [--workers N]
[--max-new-points N] [--json]``

Validation campaign: how often does the analysis' prediction hold on the
arm over many randomized plants?  Every point of the spec (see
``ctilc_runtime.experiment.campaign_spec`` and
``examples/campaign_paper.toml``) gets the analysis verdicts of its plant
(with the arm's plant set) and a short validated run of both ILC types;
per joint: predicted and measured contraction, converged RMS vs floor and
the validated/refuted/inconclusive verdict.

Records stream to DIR/points/part-*.parquet as points finish; rerunning
the same spec with the same --out resumes (the part files are read in
place; a damaged one is named, kept and its points run again).  DIR is
locked while the campaign runs (a second campaign on it is refused; a
killed one leaves no stale lock).
DIR/summary.json (the --json object), contraction_error.png and
verdict_fractions.png are written at the end.  --max-new-points N stops
after N new points (resumable); 0 summarizes the finished points of an
incomplete campaign and shrinks their failures.

Exit 0 when every point finished and every joint of both types is
validated, 1 otherwise (a refuted or inconclusive prediction, a divergence),
2 for a bad spec.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import IO, Any

from ctilc_runtime.cli._common import add_executor_args, workers_from_args


def register(subs: argparse._SubParsersAction) -> None:
    p = subs.add_parser("campaign", help="validate the analysis on many randomized plants (local or dask)",
                        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--spec", type=Path, required=True, help="TOML campaign specification")
    p.add_argument("--out", type=Path, required=True, help="folder of points/*.parquet, summary.json and figures")
    add_executor_args(p)
    p.add_argument("--max-new-points", default=None, dest="max_new_points",
                   help="run at most N new points now (0: summarize and shrink the finished points only)")
    p.add_argument("--json", action="store_true", help="print one JSON object (the summary)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace, out: IO[str]) -> int:
    from ilc_analysis.arguments import bounded_int

    from ctilc_runtime.output.atomic import dumps_json
    from ctilc_runtime.experiment.campaign import run_campaign
    from ctilc_runtime.experiment.campaign_spec import load_campaign_spec
    from ctilc_runtime.report.plots_campaign import write_campaign_figures

    spec = load_campaign_spec(args.spec)
    workers = workers_from_args(args)
    limit = None if args.max_new_points is None else bounded_int("max_new_points", args.max_new_points, 0,
                                                                 10**9)
    quiet = args.json or not sys.stderr.isatty()
    result = run_campaign(spec, out=args.out, executor=args.executor, workers=workers, scheduler=args.scheduler,
                          max_new_points=limit,
                          progress=None if quiet else (lambda m: sys.stderr.write(f"[campaign] {m}\n")))
    files = write_campaign_figures(result, args.out)
    summary = result.summary()
    out.write(dumps_json(summary) if args.json else _text(summary, files))
    for d in summary["damaged_parts"]:
        sys.stderr.write(f"ctilc campaign: note: {args.out / d['file']} cannot be read ({d['reason']}); kept as it "
                         f"is, its points were run again\n")
    return 0 if result.all_validated else 1


def _text(s: dict[str, Any], files: list[str]) -> str:
    lines = [f"campaign: {s['finished']} of {s['points']} points finished ({s['run']['computed']} run now, "
             f"{s['run']['resumed']} resumed; {s['run']['wall_s']:.1f} s, {s['run']['executor']} executor)"]
    for i, j in enumerate(s["by_joint"], 1):
        cells = "  ".join(f"{k}: " + "/".join(f"{j[k][v]:.2f}" for v in ("validated", "refuted", "inconclusive"))
                          for k in ("control", "command"))
        lines.append(f"  J{i} validated/refuted/inconclusive  {cells}")
    lines.append(f"analysis 'holds' at {s['holds_points']} points (control/command); false holds: {s['false_holds']}")
    for f in s["failures"]:
        lines.append(f"failure {', '.join(f['failed'])} at {f['n_points']} points; shrunk to {f['knobs']} "
                     f"(from point {f['shrunk_from']}, {f['evaluations']} runs)")
    lines += [f"wrote {f}" for f in files]
    return "\n".join(lines) + "\n"
