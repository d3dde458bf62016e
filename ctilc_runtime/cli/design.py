"""``ctilc design [--robot MODEL] [--config FILE] [--set K=V ...] [--json]``: designed gains of an arm.

Per joint: the critically damped PD gains, the DOB and ILC robust-filter
cutoffs that the rule of :mod:`ilc_analysis.design.gains` gives for the arm's
inertia-ratio range (the plant set of the configured mismatch along the
trajectory) and the configured delay, with the figures that decided them.
For the RA605 it shows what the rule would give beside the paper's gains
(the paper's gains stay the RA605's defaults).  Exit 0 when every joint
could be designed.
"""

from __future__ import annotations

import argparse
from typing import IO

from ctilc_runtime.cli._common import add_config_args


def register(subs: argparse._SubParsersAction) -> None:
    p = subs.add_parser("design", help="design PD gains and DOB / ILC cutoffs for an arm", description=__doc__,
                        formatter_class=argparse.RawDescriptionHelpFormatter)
    add_config_args(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace, out: IO[str]) -> int:
    from ctilc_runtime.cli._common import config_from_args
    from ctilc_runtime.experiment.arm_config import arm_design
    from ctilc_runtime.output.atomic import dumps_json

    from ilc_analysis.compute.interruptible import run_interruptible

    config = config_from_args(args)
    design = run_interruptible(arm_design, config)     # a signal stops it at once, even inside LAPACK
    data = design.to_dict()
    data["n_joints"] = len(design.joints)
    data["joint_names"] = list(_joint_names(config))
    if args.json:
        out.write(dumps_json(data))
        return 0
    out.write(f"designed gains for {data['robot']} (T = {data['dt_s']:g} s, delay {data['delay_samples']})\n")
    out.write(f"rule: {data['rule']}\n")
    out.write("joint  name                     alpha range     kp        kd      DOB Hz   ILC Hz   "
              "hinf ctrl/cmd\n")
    for j, name in zip(data["joints"], data["joint_names"]):
        h = j["ilc_hinf_upper"]
        out.write(f"{j['joint']:>5}  {name:<24} [{j['inertia_ratio_range'][0]:.3f}, {j['inertia_ratio_range'][1]:.3f}]"
                  f" {j['kp']:>9.5g} {j['kd']:>7.4g} {j['dob_cutoff_hz']:>8.4g} {j['ilc_robust_cutoff_hz']:>8.4g}"
                  f"   {h['control']:.3f}/{h['command']:.3f}\n")
    return 0


def _joint_names(config) -> tuple[str, ...]:
    from ctilc_runtime.experiment.arm_config import _robot

    return _robot(config.get("robot.model")).joint_names
