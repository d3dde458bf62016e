"""``ctilc analyze [--config FILE] [--set K=V ...] [--out DIR] [--json]``: stability report of all joints.

Exit 0 when every condition holds (lemma, DOB, both ILC types on the
nominal and the sampled plant), 1 when any fails, 2 for bad input.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import IO

from ctilc_runtime.cli._common import add_config_args, config_from_args


def register(subs: argparse._SubParsersAction) -> None:
    p = subs.add_parser("analyze", help="stability report: lemma, DOB and ILC verdicts per joint", description=__doc__)
    add_config_args(p)
    p.add_argument("--out", type=Path, default=None, help="write analysis.json, analysis.md and figures here")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace, out: IO[str]) -> int:
    from ilc_analysis.analysis import analyze

    from ctilc_runtime.report.analysis import analysis_markdown, write_analysis
    from ctilc_runtime.output.atomic import dumps_json

    config = config_from_args(args)
    result = analyze(config)
    if args.out is not None:
        write_analysis(result, config, args.out)
    out.write(dumps_json(result.to_dict()) if args.json else analysis_markdown(result))
    return 0 if result.holds else 1
