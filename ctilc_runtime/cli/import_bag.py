"""``ctilc import-bag BAG --joint-states TOPIC --ilc-input TOPIC --trial-marker TOPIC --ilc-type control|command
--dt-s T [--desired TOPIC] --out D``

Reads a ROS 2 bag (MCAP or sqlite3) with the optional pure-Python ``rosbags`` package
(``pip install 'ctilc[ros]'``) and writes its trials in the trial-log format v2 (see the
documentation, reference/file-formats, and :mod:`ctilc_runtime.experiment.rosbag_import`).  Exit 0
when written, 2 for bad input.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import IO

from ctilc_runtime.cli._common import add_renamed_arg


def register(subs: argparse._SubParsersAction) -> None:
    p = subs.add_parser("import-bag", help="ROS 2 bag -> trial-log format v1 (needs ctilc[ros])", description=__doc__,
                        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("bag", type=Path, help="ROS 2 bag (folder with metadata.yaml, or an .mcap / .db3 file)")
    p.add_argument("--joint-states", default="/joint_states", help="measured positions (JointState)")
    p.add_argument("--desired", default="/joint_states_desired", help="desired positions (JointState)")
    p.add_argument("--ilc-input", required=True, help="ILC input applied (JointState or Float64MultiArray)")
    p.add_argument("--trial-marker", required=True, help="one message at the start of every trial")
    add_renamed_arg(p, "--ilc-type", dest="ilc_type", legacy=("--kind",), required=True,
                    help="control (u_ILC, rad/s^2) or command (r, rad)")
    p.add_argument("--dt-s", required=True, dest="dt_s", help="control period of the logged topics (s)")
    p.add_argument("--out", type=Path, required=True, help="trial-log folder to write")
    p.set_defaults(func=run)


def run(args: argparse.Namespace, out: IO[str]) -> int:
    from ilc_analysis.arguments import bounded_float

    from ctilc_runtime.experiment.rosbag_import import import_bag

    dt = bounded_float("dt_s", args.dt_s, 1e-6, 1.0, unit="s")
    ts = import_bag(args.bag, args.out, joint_states=args.joint_states, ilc_input=args.ilc_input,
                    trial_marker=args.trial_marker, ilc_type=args.ilc_type, dt_s=dt, desired=args.desired)
    out.write(f"wrote {len(ts.trials)} trials of {ts.trials[0].t_s.size} samples, joints {list(ts.joints)}, "
              f"to {ts.path}\n")
    return 0
