"""``ctilc analyze [--config FILE] [--set K=V ...] [--robot M] [--trajectory FILE] [--out DIR] [--json]``.

The stability report of all joints.

The sampled plant is the set the arm of ``ctilc run`` presents: per joint
the inertia-ratio range 1/(M^-1 M0)_ii over the trajectory (an explicit
``plant.inertia_ratio`` in the file or ``--set`` overrides it), plus the
coupled multi-joint condition with W = M^-1 M0 at trajectory samples.

Exit 0 when every condition holds (lemma, DOB, both ILC types on the
nominal and the sampled plant, and the coupled arm converges: some certified
||E^j||_inf < 1, j <= 10), 1 when any fails, 2 for bad input.  With
``--require monotone`` the coupled arm must converge monotonically
(||E||_inf < 1, the condition before 0.2).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import IO

from ctilc_runtime.cli._common import add_config_args, config_from_args


def register(subs: argparse._SubParsersAction) -> None:
    p = subs.add_parser("analyze", help="stability report: lemma, DOB and ILC verdicts per joint", description=__doc__)
    add_config_args(p, trajectory=True)
    p.add_argument("--out", type=Path, default=None, help="write analysis.json, analysis.md and figures here")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--require", choices=("converges", "monotone"), default="converges",
                   help="which verdict of the coupled arm decides the exit status (default: converges)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace, out: IO[str]) -> int:
    from ilc_analysis.analysis import analyze

    from ctilc_runtime.experiment.arm_plants import arm_plant_set
    from ctilc_runtime.report.analysis_section import analysis_markdown, write_analysis
    from ctilc_runtime.output.atomic import dumps_json

    config = config_from_args(args)
    plant_set = arm_plant_set(config)
    result = analyze(config, plant_set=plant_set, require=args.require)
    if args.out is not None:
        write_analysis(result, config, args.out, plant_set=plant_set)
    out.write(dumps_json(result.to_dict()) if args.json else analysis_markdown(result))
    return 0 if result.holds else 1
