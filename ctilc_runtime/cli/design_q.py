"""``ctilc design-q [--robot X] [--config F] [--set K=V ...] [--trajectory FILE]
[--ilc-type control|command|both] [--margin M] [--coupled] [--no-measure] [--iterations N] [--duration-s S] [--json] [--out DIR]``: design the ILC robust-filter
cutoffs.

Per joint and ILC type: the predicted converged RMS (repetitive residual plus
amplified non-repetitive part, from the spectra of CT+DOB measured on the
simulated arm) and the certified robust condition hinf_upper over the plant
set, as functions of Q's cutoff; the designed cutoff minimises the
predicted RMS subject to hinf_upper <= 1 - margin.  The coupled n-joint
condition (what ``analyze`` reports as "coupled") is evaluated at the
configured and at the designed cutoffs; --coupled scales the designed
cutoffs towards the configured ones, f(s) = f_c^(1-s) f_d^s with one
common s in [0, 1] (bisection), so that its certified bound is no worse
than at the configured cutoffs (ilc_analysis/design/q_coupled.py).  Then (unless
--no-measure) the ILC runs on the arm with the configured and with the
designed cutoffs, and the measured converged RMS and floor are reported.
--no-measure still runs the CT+DOB trials the spectra come from.

Exit 0 when every joint has a feasible cutoff, 1 when some joint has none,
2 for bad input (the coupled condition is reported, it does not change the
exit status).  --out writes design_q.json.
"""

from __future__ import annotations

import argparse
from pathlib import Path
import sys
from typing import IO, Any

from ctilc_runtime.cli._common import add_config_args, add_renamed_arg, robot_overrides


def register(subs: argparse._SubParsersAction) -> None:
    p = subs.add_parser("design-q", help="design the ILC robust-filter cutoff per joint (predicted and measured)",
                        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_config_args(p, trajectory=True)
    add_renamed_arg(p, "--ilc-type", dest="ilc_type", legacy=("--type",), default="both",
                    help="control, command or both (default)")
    p.add_argument("--margin", default=None, help="feasible when hinf_upper <= 1 - margin (default 0.05)")
    p.add_argument("--coupled", action="store_true",
                   help="restrict the design: coupled condition no worse than at the configured cutoffs")
    p.add_argument("--no-measure", action="store_true", dest="no_measure",
                   help="do not run the ILC with the configured and the designed cutoffs")
    p.add_argument("--iterations", default=None, help="trials per run (>= 2; experiment.iterations)")
    add_renamed_arg(p, "--duration-s", dest="duration_s", legacy=("--duration",), default=None, metavar="S",
                    help="trial length in s (experiment.duration_s)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--out", type=Path, default=None, help="output folder for design_q.json")
    p.set_defaults(func=run)


def _kinds(text: str) -> tuple[str, ...]:
    from ilc_analysis.exceptions import InvalidParameter

    choices = {"control": ("control",), "command": ("command",), "both": ("control", "command")}
    if text not in choices:
        raise InvalidParameter(f"ilc_type: expected control, command or both, got {text!r}")
    return choices[text]


def _margin(text: str | None) -> float:
    from ilc_analysis.exceptions import InvalidParameter
    from ilc_analysis.design.q_cutoff import DEFAULT_MARGIN
    from ilc_analysis.arguments import as_float

    if text is None:
        return DEFAULT_MARGIN
    m = as_float("--margin", text)
    if not 0.0 <= m < 1.0:
        raise InvalidParameter(f"--margin: expected a number in [0, 1), got {text!r}")
    return m


def _overrides(args: argparse.Namespace) -> list[str]:
    from ilc_analysis.exceptions import InvalidParameter
    from ilc_analysis.arguments import positive_float, positive_int

    extra = []
    if args.iterations is not None:
        n = positive_int("--iterations", args.iterations)
        if n < 2:
            raise InvalidParameter(f"--iterations: expected an integer >= 2 (trial 0 runs without ILC), got {n}")
        extra.append(f"experiment.iterations={n}")
    if args.duration_s is not None:
        extra.append(f"experiment.duration_s={positive_float('duration_s', args.duration_s)!r}")
    return robot_overrides(args) + extra


def run(args: argparse.Namespace, out: IO[str]) -> int:
    from ctilc_runtime.experiment.arm_config import load_arm_config
    from ctilc_runtime.experiment.budget import check_budget
    from ctilc_runtime.experiment.runtime_config import run_settings
    from ctilc_runtime.experiment.q_design import design_q_on_arm
    from ctilc_runtime.output.atomic import dumps_json, write_json

    kinds, margin = _kinds(args.ilc_type), _margin(args.margin)
    config = load_arm_config(args.config, _overrides(args), robot=args.robot)
    check_budget(run_settings(config))
    result = design_q_on_arm(config, kinds=kinds, margin=margin, measure=not args.no_measure,
                             coupled=args.coupled, workers=int(config.get("experiment.workers")))
    data = result.to_dict()
    if args.out is not None:
        write_json(Path(args.out) / "design_q.json", data)
    for kind, runs in result.measured.items():
        for which, m in runs.items():
            if m.failure:
                sys.stderr.write(f"ctilc design-q: note: {kind} ILC with the {which} cutoffs: {m.failure}\n")
    out.write(dumps_json(data) if args.json else _text(data))
    return 0 if result.feasible else 1


def _f(x: Any, fmt: str) -> str:
    return "-" if x is None else format(x, fmt)


def _holds(ok: bool) -> str:
    return "holds" if ok else "FAILS"


def _coupled_lines(c: dict[str, Any] | None) -> list[str]:
    if c is None:
        return []
    conf, des = c["configured_hinf_upper"], c["designed_hinf_upper"]
    lines = [f"  coupled ({c['mode']} design, scale {c['scale']:.4g}): hinf_upper configured {_f(conf, '.4f')} "
             f"({_holds(c['configured_holds'])}), designed {_f(des, '.4f')} ({_holds(c['designed_holds'])})",
             f"    plant: {c['plant']}"]
    if c["mode"] == "coupled" and c["scale"] < 1.0:
        tried = ", ".join(f"s={t['scale']:.4g}: {_f(t['coupled_hinf_upper'], '.4f')}"
                          + ("" if t["accepted"] else " rejected") for t in c.get("tried", []))
        lines.append("    --coupled: " + ("no factor s in (0, 1] tried was accepted: the designed cutoffs are the "
                                         "configured ones" if c["scale"] == 0.0 else
                                         f"designed cutoffs f_c^(1-s) f_d^s at s = {c['scale']:.4g}")
                     + f" (coupled hinf_upper {tried})")
    if not c["configured_holds"]:
        lines.append("    the CONFIGURED cutoffs already fail the coupled condition")
    if not c["designed_holds"]:
        worse = conf is None or des is None or des > conf
        lines.append("    the DESIGNED cutoffs FAIL the coupled condition" + (
            " and make it WORSE than the configured ones" if worse else ""))
    return lines


def _text(data: dict[str, Any]) -> str:
    lines = [f"robust-filter design for {data['robot']} (law {data['law']}, feasible when hinf_upper <= "
             f"{1 - data['margin']:g})", data["plant"], ""]
    for kind, t in data["types"].items():
        lines.append(f"{kind}-based ILC: cutoff Hz (configured -> designed), predicted / measured / floor RMS (deg), "
                     "hinf_upper")
        for j in t["joints"]:
            p, d = j["paper"], j["designed"] or {}
            lines.append(f"  J{j['joint']}: {j['paper_cutoff_hz']:6.3g} -> {_f(j['designed_cutoff_hz'], '6.3g')}  "
                         f"configured {_f(p['predicted_rms_deg'], '.4g')} / {_f(p['measured_rms_deg'], '.4g')} / "
                         f"{_f(p['floor_rms_deg'], '.4g')} h {_f(p['hinf_upper'], '.3f')}   designed "
                         f"{_f(d.get('predicted_rms_deg'), '.4g')} / {_f(d.get('measured_rms_deg'), '.4g')} "
                         f"h {_f(d.get('hinf_upper'), '.3f')}" + ("" if j["feasible"] else f"  ({j['reason']})")
                         + (f"  (at the search's {j['designed_at_bound']} bound)" if j.get("designed_at_bound") else ""))
        lines += _coupled_lines(t.get("coupled"))
    ok = all(j["feasible"] for t in data["types"].values() for j in t["joints"])
    lines.append(f"verdict: {'every joint has a feasible cutoff' if ok else 'SOME JOINT HAS NO FEASIBLE CUTOFF'}")
    bad = [k for k, t in data["types"].items() if t.get("coupled") and not t["coupled"]["designed_holds"]]
    lines.append("coupled: " + (f"the designed cutoffs FAIL the coupled n-joint condition ({', '.join(bad)}); "
                                "per-joint feasibility does not certify the coupled arm" if bad
                                else "the designed cutoffs satisfy the coupled n-joint condition"))
    return "\n".join(lines) + "\n"
