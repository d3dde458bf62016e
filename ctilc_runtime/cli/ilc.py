"""``ctilc ilc``: frequency-domain, monotone (error and input) and asymptotic verdicts of one SISO ILC law.

Textbook convention: P maps the learned input v to y, e = r - y and
v+ = Q(v + L e); coefficients in descending powers of z (scipy.signal).
Exit 0 when monotone on the error, 1 otherwise, 2 for bad input.
"""

from __future__ import annotations

import argparse
import json
from typing import IO

from ctilc_runtime.cli._common import add_dt_arg


def register(subs: argparse._SubParsersAction) -> None:
    p = subs.add_parser("ilc", help="verdicts of one SISO ILC law (P, PD, LTI, inversion, gradient, norm-optimal)",
                        description=__doc__)
    p.add_argument("--plant-num", required=True, help="plant numerator, comma-separated, descending powers of z")
    p.add_argument("--plant-den", required=True, help="plant denominator, comma-separated")
    add_dt_arg(p, legacy=("--dt",), required=True, type=float, help="sampling period (s)")
    p.add_argument("--nominal-num", default=None, help="nominal plant numerator (default: the plant)")
    p.add_argument("--nominal-den", default=None, help="nominal plant denominator")
    p.add_argument("--law", required=True, help="inversion, p, pd, lti, norm-optimal or gradient")
    p.add_argument("--gain", type=float, default=None, help="gamma (p), gamma_p (pd) or beta (gradient)")
    p.add_argument("--gain-d", type=float, default=None, help="gamma_d (pd)")
    p.add_argument("--advance", type=int, default=None, help="advance m of L (default: the relative degree of the nominal plant)")
    p.add_argument("--l-num", default=None, help="L numerator (lti)")
    p.add_argument("--l-den", default=None, help="L denominator (lti)")
    p.add_argument("--q", default=None, help="'none' for Q = 1 (the default without --q-order)")
    p.add_argument("--q-order", type=int, default=None, help="Butterworth order of Q")
    p.add_argument("--q-cutoff-hz", type=float, default=None, help="Butterworth cutoff of Q (Hz)")
    p.add_argument("--zero-phase", action="store_true", help="forward-backward (zero-phase) Q")
    p.add_argument("--weights", default=None, help="norm-optimal w_e,w_dv,w_v (default 1,1e-3,0)")
    p.add_argument("--trial-samples", type=int, required=True, help="trial length N (samples)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace, out: IO[str]) -> int:
    from ilc_analysis.verdicts.siso_case import siso_case

    res = siso_case(plant_num=args.plant_num, plant_den=args.plant_den, dt_s=args.dt_s, law=args.law,
                    trial_samples=args.trial_samples, nominal_num=args.nominal_num, nominal_den=args.nominal_den,
                    q=args.q, q_order=args.q_order, q_cutoff_hz=args.q_cutoff_hz, zero_phase=args.zero_phase,
                    gain=args.gain, gain_d=args.gain_d, advance=args.advance, l_num=args.l_num, l_den=args.l_den,
                    weights=args.weights)
    d = res.to_dict()
    if args.json:
        out.write(json.dumps(d, indent=2) + "\n")
    else:
        f, lf = d["frequency_condition"], d["lifted"]
        num = lambda x, none: none if x is None else f"{x:.10g}"  # noqa: E731 - JSON null: not finite
        out.write(f"law: {json.dumps(d['law'])}\n")
        out.write(f"frequency condition ||E||_inf in [{num(f['hinf_lower'], 'not evaluated')}, "
                  f"{num(f['hinf_upper'], 'no certified bound')}]: {'holds' if f['holds'] else 'FAILS'} "
                  f"({f['reason']})\n")
        out.write(f"lifted, N = {lf['N']}: sigma_max on the error {num(lf['sigma_max_error'], 'not computed')}, "
                  f"on the input {num(lf['sigma_max_input'], 'not computed')}, rho {num(lf['rho'], 'not computed')}\n")
        for r in lf["reasons"]:
            out.write(f"  {r}\n")
    return 0 if res.lifted.monotone_error else 1
