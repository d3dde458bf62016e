"""``ctilc design [--robot MODEL] [--config FILE] [--set K=V ...] [--trajectory FILE] [--json]``: an arm's gains.

Per joint: the PD gains on the normalised plant, the DOB and ILC
robust-filter cutoffs that the rule of :mod:`ilc_analysis.design.gains`
gives for the arm's inertia-ratio range (the plant set of the configured
mismatch along the trajectory) and the configured delay, with the figures
that decided them and the joint's nominal and true inertia.  For another
arm it also states every default derived from the arm's model and why
(``defaults``) and which joints were locked (``robot_import``).  For the
RA605 it shows what the rule would give beside the paper's gains (the
paper's gains stay the RA605's defaults).  Exit 0 when every joint could be
designed.
"""

from __future__ import annotations

import argparse
from typing import IO, Any

from ctilc_runtime.cli._common import add_config_args


def register(subs: argparse._SubParsersAction) -> None:
    p = subs.add_parser("design", help="design PD gains and DOB / ILC cutoffs for an arm", description=__doc__,
                        formatter_class=argparse.RawDescriptionHelpFormatter)
    add_config_args(p, trajectory=True)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def design_data(config: Any) -> dict[str, Any]:
    """The JSON of ``ctilc design`` for ``config``'s arm."""
    from ctilc_runtime.experiment.arm_config import arm_defaults, arm_design, arm_robot

    from ilc_analysis.compute.interruptible import run_interruptible

    design = run_interruptible(arm_design, config)     # a signal stops it at once, even inside LAPACK
    robot = arm_robot(config)
    data = design.to_dict()
    data["n_joints"] = len(design.joints)
    data["joint_names"] = list(robot.joint_names)
    if config.get("robot.model") != "ra605":
        data["defaults"] = arm_defaults(config).to_dict()
        data["robot_import"] = {**robot.chain.to_dict(), "tool_frame": robot.tool_name}
    return data


def run(args: argparse.Namespace, out: IO[str]) -> int:
    from ctilc_runtime.cli._common import config_from_args
    from ctilc_runtime.output.atomic import dumps_json

    data = design_data(config_from_args(args))
    if args.json:
        out.write(dumps_json(data))
        return 0
    out.write(design_text(data))
    return 0


def design_text(data: dict[str, Any]) -> str:
    """The text of ``ctilc design``."""
    lines = [f"designed gains for {data['robot']} ({data['n_joints']} joints, T = {data['dt_s']:g} s, delay "
             f"{data['delay_samples']})", f"rule: {data['rule']}",
             "joint  name                     alpha range        a_c      kp        kd    DOB Hz   ILC Hz  "
             "hinf ctrl/cmd  M0_ii / M_ii kg m^2 (payload)"]
    for j, name in zip(data["joints"], data["joint_names"]):
        h, lo_hi = j["ilc_hinf_upper"], j["inertia_ratio_range"]
        inertia = j.get("inertia")
        tail = (f"  {inertia['nominal_kgm2']:.3g} / {inertia['true_kgm2']:.3g} ({100 * inertia['payload_share']:.0f} %)"
                if inertia else "")
        lines.append(f"{j['joint']:>5}  {name:<24} [{lo_hi[0]:.3f}, {lo_hi[1]:.3f}] {j['alpha_center']:>7.3g}"
                     f" {j['kp']:>9.5g} {j['kd']:>7.4g} {j['dob_cutoff_hz']:>8.4g} {j['ilc_robust_cutoff_hz']:>8.4g}"
                     f"   {h['control']:.3f}/{h['command']:.3f}{tail}")
        if j.get("inertia_ratio_source", "").startswith("coupled"):
            lines.append(f"       {j['inertia_ratio_source']}")
    imp = data.get("robot_import")
    if imp:
        locked = ", ".join(f"{n} ({why})" for n, why in imp["reasons"].items()) or "none"
        lines.append(f"locked joints: {locked}; tool frame {imp['tool_frame']}")
    for key, d in (data.get("defaults") or {}).items():
        lines.append(f"default {key} = {d['value']}: {d['reason']}")
    return "\n".join(lines) + "\n"
