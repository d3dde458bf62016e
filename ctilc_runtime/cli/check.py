"""``ctilc check --kp KP --kd KD --dt-s T [--json]``: one gain pair, numerically.

The Appendix lemma's conclusions for impulse-invariant G_bar and Gr_bar
(minimum phase, relative degrees 1 and 0), pathological sampling, and the
practical invertibility of L = (z P)^-1.  Exit 0 when all hold, 1 when one
fails, 2 for bad input.
"""

from __future__ import annotations

import argparse
import json
from typing import IO

from ctilc_runtime.cli._common import add_dt_arg


def register(subs: argparse._SubParsersAction) -> None:
    p = subs.add_parser("check", help="check impulse-invariant G_bar, Gr_bar for one gain pair",
                        description=__doc__)
    p.add_argument("--kp", type=float, required=True, help="proportional gain kp > 0 (1/s^2)")
    p.add_argument("--kd", type=float, required=True, help="derivative gain kd > 0 (1/s)")
    add_dt_arg(p, legacy=("--T",), required=True, type=float)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def _check_bounds(args: argparse.Namespace) -> None:
    """The stated bounds of ``ilc_analysis.limits`` (as for ``dob`` and the configuration), before computing.

    Non-positive, non-finite and subnormal values are left to :func:`check_gain_pair`, whose messages say so.
    """
    import math
    import sys

    from ilc_analysis import limits
    from ilc_analysis.arguments import bounded_float

    for name, value, (low, high), unit in (("kp", args.kp, limits.KP, "1/s^2"), ("kd", args.kd, limits.KD, "1/s"),
                                           ("dt_s", args.dt_s, limits.T_S, "s")):
        if math.isfinite(value) and value >= sys.float_info.min:
            bounded_float(name, value, low, high, unit=unit)


def run(args: argparse.Namespace, out: IO[str]) -> int:
    from ilc_analysis.verdicts.gain_check import check_gain_pair

    _check_bounds(args)
    res = check_gain_pair(args.kp, args.kd, args.dt_s)
    if args.json:
        out.write(json.dumps(res.to_dict(), indent=2) + "\n")
    else:
        out.write(f"kp = {res.gains.kp:g}, kd = {res.gains.kd:g}, T = {res.dt_s:g} s, "
                  f"zeta = {res.gains.zeta:.6g} ({'critically damped' if res.critically_damped else 'not critically damped'})\n")
        for name, p in (("G_bar", res.G), ("Gr_bar", res.Gr)):
            out.write(f"{name}: relative degree {p.relative_degree}; minimum phase: {p.minimum_phase.holds} "
                      f"({p.minimum_phase.reason}); stable: {p.stable.holds}\n")
        if res.sampling is not None:
            out.write(f"sampling: {'PATHOLOGICAL' if res.sampling.pathological else 'ok'} ({res.sampling.reason})\n")
        for name, v in res.invertibility.items():
            out.write(f"invertibility {name}_bar: {v.holds} ({v.reason})\n")
        out.write(f"verdict: {'PASS' if res.holds else 'FAIL'}\n")
    return 0 if res.holds else 1
