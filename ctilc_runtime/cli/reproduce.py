"""``ctilc reproduce [--config FILE] [--set K=V ...] [--out DIR] [--quick] [--json]``: the full report.

Runs the lemma proof, the DOB proofs, the equation audit, the stability
analysis and the four-configuration validated runs, and writes
``DIR/report.html`` (self-contained), ``DIR/report.json``, ``DIR/report.md``
and ``DIR/figures/*.png``.  ``--quick`` runs a reduced experiment (3
iterations of a 2 s trajectory, coarser DOB cutoff scans and margin maps; every section is
still computed).  The independent sections run in parallel processes (min(CPU count, sections);
``CTILC_REPORT_WORKERS=1`` computes them one after the other), with identical output.  Progress goes to stderr on a terminal;
nothing when stderr is not a TTY (``--progress`` / ``--no-progress`` force it);
stdout stays clean (``--json`` prints only report.json).  Exit 0 when the report
is complete and every verdict holds, 1 otherwise; after SIGINT or SIGTERM
the completed sections are kept, report.json/md/html are written listing
what is missing, and the exit status is 130 (SIGINT) or 143 (SIGTERM).
A rerun into DIR first moves aside every file an earlier ctilc run wrote
there (``.ctilc-manifest``); a non-empty DIR ctilc did not write is refused.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path
from typing import IO

from ctilc_runtime.cli._common import add_config_args


def register(subs: argparse._SubParsersAction) -> None:
    p = subs.add_parser("reproduce", help="write the full report for the paper's setup", description=__doc__,
                        formatter_class=argparse.RawDescriptionHelpFormatter)
    add_config_args(p, trajectory=True)
    p.add_argument("--out", type=Path, default=None, help="output directory (default reports/<robot>, "
                                                          "reports/ra605_paper for the paper's arm)")
    p.add_argument("--quick", action="store_true", help="reduced setup for CI and first looks: 3 iterations of a 2 s trajectory, coarser "
                                                          "DOB scans and maps (every section still computed)")
    p.add_argument("--json", action="store_true", help="print report.json on stdout")
    p.set_defaults(func=run)


def _run_progress(config, out: Path, forced: bool | None):
    from ctilc_runtime.experiment.run import plan_jobs
    from ctilc_runtime.output.progress import RunProgress, enabled
    from ctilc_runtime.experiment.runtime_config import run_settings

    if not enabled(sys.stderr, forced):
        return contextlib.nullcontext()
    jobs = [(j.configuration + ("" if j.noise else " (noise-free)"), j.subdir, j.n_trials)
            for j in plan_jobs(run_settings(config))]
    return RunProgress(sys.stderr, out / "runs", jobs, forced=forced)


def run(args: argparse.Namespace, out: IO[str]) -> int:
    from ctilc_runtime.output.atomic import dumps_json
    from ctilc_runtime.report.build import QUICK_OVERRIDES, build_report, write_report
    from ctilc_runtime.experiment.budget import check_budget
    from ctilc_runtime.cli._common import robot_overrides
    from ctilc_runtime.experiment.arm_config import load_arm_config
    from ctilc_runtime.experiment.runtime_config import run_settings

    overrides = (list(QUICK_OVERRIDES) if args.quick else []) + robot_overrides(args)
    config = load_arm_config(args.config, overrides, robot=args.robot)
    if args.out is None:
        model = config.get("robot.model")
        args.out = Path("reports") / ("ra605_paper" if model == "ra605" else Path(model).stem)
    check_budget(run_settings(config))            # refuse an oversized experiment before any section runs
    from ctilc_runtime.cli._common import progress_choice
    from ctilc_runtime.output.progress import Steps
    from ctilc_runtime.report.build import SECTION_ORDER

    forced = progress_choice(args)
    state = {"progress": None}
    steps = Steps(sys.stderr, "ctilc reproduce", SECTION_ORDER, forced=forced)

    def section(name: str) -> None:
        steps.start(name)
        if name == "runs":
            state["progress"] = _run_progress(config, args.out, forced)
            state["progress"].__enter__()

    try:
        with steps:
            report = build_report(config, out_dir=args.out, progress=section, quick=args.quick)
    finally:
        if state["progress"] is not None:
            state["progress"].__exit__(None, None, None)
    paths = write_report(report, args.out)
    if args.json:
        out.write(dumps_json(report.data))
    else:
        out.write("".join(f"wrote {p}\n" for p in paths))
        if report.missing:
            out.write(f"missing sections: {', '.join(report.missing)} ({report.error})\n")
        out.write(f"verdict: {report.summary()['headline'][0]}\n")
    if report.error.startswith("interrupted"):
        from ctilc_runtime.cli import _common

        sys.stderr.write(f"ctilc reproduce: interrupted; kept {', '.join(report.sections) or 'no section'}, "
                         f"missing {', '.join(report.missing)} (see {args.out / 'report.json'})\n")
        return _common.INTERRUPT.exit_code           # 130 after SIGINT, 143 after SIGTERM
    return 0 if report.passed else 1
