"""``ctilc sweep --spec FILE [--out DIR] [--executor local|dask] [--scheduler ADDRESS] [--workers N] [--json]``

Property-based verification over gains, filters and plant perturbations.
Every point of the spec (a grid or seeded random draws, see
``ilc_analysis.config.sweep_spec`` and ``examples/sweep_paper.toml``) gets the
lemma verdicts (G_bar, Gr_bar: zeros, relative degree, minimum phase),
DOB properness and discrete stability, and the ILC condition against the
nominal and the sampled plant.  Failing points are shrunk towards the
simplest failing case and listed first.

--out DIR writes points.parquet (points.csv without pyarrow), summary.json
and region maps map_<x>__<y>.png.  --executor dask runs on a dask cluster
(--scheduler ADDRESS, or a LocalCluster of --workers processes); --workers 0
evaluates in this process.

Exit 0 when every point passes, 1 when any fails, 2 for a bad spec.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import IO, Any

from ctilc_runtime.cli._common import add_executor_args, plural, workers_from_args


def register(subs: argparse._SubParsersAction) -> None:
    p = subs.add_parser("sweep", help="verify every condition over a grid or random draws of knobs",
                        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--spec", type=Path, required=True, help="TOML sweep specification")
    p.add_argument("--out", type=Path, default=None, help="directory for points, summary.json and region maps")
    add_executor_args(p)
    p.add_argument("--robot", default=None, metavar="MODEL",
                   help="take the unswept knobs from this arm's configuration (ra605 default, ur5, ur10, panda, a file)")
    p.add_argument("--json", action="store_true", help="print one JSON object {points, summary}")
    p.set_defaults(func=run)


def run(args: argparse.Namespace, out: IO[str]) -> int:
    from ilc_analysis.config.sweep_spec import load_spec

    from ctilc_runtime.output.atomic import dumps_json
    from ctilc_runtime.experiment.sweep import run_sweep

    from ctilc_runtime.report.sweep_section import write_outputs

    spec = load_spec(args.spec)
    if args.robot is not None:
        import dataclasses

        from ilc_analysis.config.sweep_spec import config_defaults

        from ctilc_runtime.experiment.arm_config import load_arm_config

        spec = dataclasses.replace(spec, defaults=config_defaults(load_arm_config(robot=args.robot),
                                                                  spec.defaults.joint))
    workers = workers_from_args(args)
    t0 = time.perf_counter()
    result = run_sweep(spec, executor=args.executor, workers=workers, scheduler=args.scheduler)
    wall_s = time.perf_counter() - t0
    files = write_outputs(result, args.out) if args.out is not None else []
    if args.json:
        out.write(dumps_json(result.to_dict()))
    else:
        _print_text(result.summary(), files, wall_s, out)
    return 0 if result.all_hold else 1


def _print_text(s: dict[str, Any], files: list[str], wall_s: float, out: IO[str]) -> None:
    out.write(f"{s['kind']} sweep over {', '.join(s['swept'])} (joint {s['joint']} defaults): "
              f"{s['n_points']} points, {s['n_pass']} pass, {s['n_fail']} fail "
              f"({wall_s:.1f} s, {s['executor']} executor, {s['workers'] or 'cluster'} workers)\n")
    for check, n in s["failures"].items():
        if n:
            out.write(f"  {check}: fails at {plural(n, 'point')}\n")
    for i, c in enumerate(s["counterexamples"]):
        knobs = ", ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}" for k, v in c["knobs"].items())
        out.write(f"counterexample {i}: {knobs or 'the defaults'} fails {', '.join(c['failed'])} "
                  f"({c['n_points']} points fail this way; shrunk from point {c['shrunk_from']})\n")
    for f in files:
        out.write(f"wrote {f}\n")
    out.write(f"verdict: {'every point passes' if s['all_pass'] else 'SOME POINTS FAIL'}\n")
