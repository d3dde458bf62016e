"""``ctilc learn --trials D [--config FILE] [--set K=V ...] [--robot M] [--trial K] --out NEXT.csv [--force]
[--as-law] [--json]``

The next trial's ILC input from a logged trial set (trial-log format v2 or v1, see the documentation: reference/file-formats): for the
last logged trial k (or ``--trial K``), v^{k+1} = law.update(v^k, e^k) per joint with the very
``LearningLaw`` the runtime uses, written as a CSV with ``t_s`` and ``v.<joint>`` (u_ILC in rad/s^2
or r in rad; the last ``advance`` samples are zero: they reach no recorded error).  The law comes
from ``--config``, else the set's ``ilc.config``, else the paper's setup; a v2 set records the law it
ran, and a configuration that disagrees is refused (naming the key and both values) unless ``--as-law``
asks what the configured law would have done.  ``--out`` is a new file, or with ``--force`` an existing
regular file that is no input of the command (never a device, pipe, link or trial log).  With --json: the law, its
verdicts on the configured plant (per joint, the sampled loop at the inertia ratio of the set's
coupling or the configuration) and the predicted RMS error of the next trial.

Exit 0 when the ILC condition holds on every joint's configured plant, 1 when one fails, 2 for bad input.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import IO

from ctilc_runtime.cli._common import add_config_args


def register(subs: argparse._SubParsersAction) -> None:
    p = subs.add_parser("learn", help="next trial's ILC input from logged trials", description=__doc__,
                        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--trials", type=Path, required=True, help="trial-log folder (meta.toml + trial_NNN.csv)")
    add_config_args(p)
    p.add_argument("--trial", default=None, help="learn from this trial index (default: the last)")
    p.add_argument("--out", type=Path, required=True, dest="out_file", help="CSV file for the next input (a new file)")
    p.add_argument("--force", action="store_true", help="replace an existing regular file that is no input")
    p.add_argument("--as-law", action="store_true", dest="as_law",
                   help="use the configured law even where the set records another (what would it have done)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace, out: IO[str]) -> int:
    from ilc_analysis.exceptions import InvalidParameter
    from ilc_analysis.arguments import nonneg_int

    from ctilc_runtime.experiment import trial_log, validate_logs
    from ctilc_runtime.output.atomic import dumps_json
    from ctilc_runtime.output.files import check_output_file

    if args.out_file.is_dir():
        raise InvalidParameter(f"--out: expected a CSV file path, got the folder {str(args.out_file)!r}")
    _refuse_overwrite(args.out_file, args.trials)
    ts = trial_log.read_trial_set(args.trials)
    inputs = [p for p in (args.config, ts.config, ts.meta_path, *(t.path for t in ts.trials)) if p is not None]
    check_output_file(args.out_file, what="--out", force=args.force, inputs=inputs)
    setup = validate_logs.setup_for(ts, config=args.config, overrides=args.overrides, robot=args.robot,
                                    as_law=args.as_law)
    k = -1
    if args.trial is not None:
        k = nonneg_int("trial", args.trial)
        if k >= len(ts.trials):
            raise InvalidParameter(f"--trial: expected a logged trial index in [0, {len(ts.trials) - 1}], got {k}")
    result = validate_logs.learn(setup, trial=k)
    trial_log.write_input_csv(args.out_file, t_s=ts.trials[result["from_trial"]].t_s, joints=ts.joints,
                              v=result.pop("v"))
    for note in ts.notes:
        sys.stderr.write(f"ctilc learn: note: {note}\n")
    result["out"] = str(args.out_file)
    if args.json:
        out.write(dumps_json(result))
    else:
        out.write(f"wrote {args.out_file}: input of trial {result['next_trial']} ({ts.kind}-based, "
                  f"{result['law']['unit']}) from trial {result['from_trial']}\n"
                  f"RMS error (deg) last: {' '.join(f'{x:.4f}' for x in result['last_rms_deg'])}\n"
                  f"predicted next:       {' '.join(f'{x:.4f}' for x in result['predicted_next_rms_deg'])}\n"
                  f"ILC condition on the configured plant: "
                  f"{'holds on every joint' if result['holds'] else 'FAILS on a joint'}\n")
    return 0 if result["holds"] else 1


def _refuse_overwrite(target: Path, trials: Path) -> None:
    """No --out onto a trial log's name (``meta.toml``, ``trial_*`` of any extension or case) in any trial-log
    folder, nor into a folder another ctilc command wrote (review findings: learn replaced its own trial log, a
    run's results.json, and dropped a file into another trial set of a run folder; reliability review:
    ``--out set/trial_003.parquet`` made the set unreadable)."""
    from ilc_analysis.exceptions import InvalidParameter
    from ctilc_runtime.output.manifest import writer_of

    full = target.resolve()
    name = full.name.lower()
    log_name = name == "meta.toml" or name.startswith("trial_")
    if (full.parent / "meta.toml").is_file() and log_name:
        raise InvalidParameter(f"--out: expected a new file that is not a trial log of the set in "
                               f"{str(full.parent)!r}, got {str(target)!r}")
    for folder in full.parents:
        writer = writer_of(folder)
        if writer is not None:
            raise InvalidParameter(f"--out: expected a path outside folders another ctilc command wrote, got "
                                   f"{str(target)!r} inside {str(folder)!r} (written by `ctilc {writer}`)")
