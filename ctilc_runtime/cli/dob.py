"""``ctilc dob``: the DOB filters of (5), and the largest stable cutoff.

``ctilc dob --order N --cutoff-hz F [--dt-s 0.001] [--kp KP --kd KD] [--json]``
    Q_DOB (Butterworth), properness / relative degree / poles of
    Q s^2/(1-Q) and Q/(1-Q); with --kp/--kd also the continuous modes and
    the sampled loop.  Exit 0 when both filters are proper (and, with
    --kp/--kd, the sampled loop is stable), 1 when not.

``ctilc dob --max-cutoff --alpha-min A --alpha-max B --delay-samples D [--json] [--out DIR]``
    The largest cutoff per joint (paper's gains, or --kp/--kd) for which
    the sampled loop is stable for every alpha in [A, B], and the one with
    a worst-case phase margin >= --phase-margin-deg; margins at the paper's
    cutoffs (or --cutoff-hz).  Exit 0 when those cutoffs are robustly
    stable, 1 when one is not.

Bad input exits 2: order outside [1, 10], T outside [1e-6, 1] s, kp outside
[1e-6, 1e10], kd outside [1e-6, 1e5], cutoff below 1e-6 / T or at/above
Nyquist, inertia ratios outside [1e-3, 1e3], delay outside [0, 50] samples,
non-numeric values.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import IO, Any

from ctilc_runtime.cli._common import add_dt_arg


def register(subs: argparse._SubParsersAction) -> None:
    p = subs.add_parser("dob", help="DOB filters of (5) and the largest stable DOB cutoff", description=__doc__,
                        formatter_class=argparse.RawDescriptionHelpFormatter)
    # Numbers are parsed by the library's validators, so messages name the argument.
    p.add_argument("--order", default=None, help="order of the Butterworth Q_DOB (>= 1; default 2 with --max-cutoff)")
    p.add_argument("--cutoff-hz", default=None, dest="cutoff_hz", help="cutoff of Q_DOB in Hz (0 < F < Nyquist)")
    add_dt_arg(p, legacy=("--T",), default="0.001", help="sampling period in s (default 0.001)")
    p.add_argument("--kp", default=None, help="proportional gain kp > 0 (1/s^2)")
    p.add_argument("--kd", default=None, help="derivative gain kd > 0 (1/s)")
    p.add_argument("--method", default="tustin", choices=("tustin", "zoh"), help="DOB discretization")
    p.add_argument("--max-cutoff", action="store_true", dest="max_cutoff", help="compute the largest stable cutoff")
    p.add_argument("--alpha-min", default="1", dest="alpha_min", help="smallest inertia ratio M/M0 (default 1)")
    p.add_argument("--alpha-max", default="1", dest="alpha_max", help="largest inertia ratio M/M0 (default 1)")
    p.add_argument("--delay-samples", default="0", dest="delay_samples", help="computation delay in samples")
    p.add_argument("--phase-margin-deg", default="30", dest="phase_margin_deg",
                   help="worst-case phase margin of the second bound (degrees, default 30)")
    p.add_argument("--out", type=Path, default=None, help="with --max-cutoff: directory for the figures")
    p.add_argument("--robot", default=None, metavar="MODEL",
                   help="with --max-cutoff and no --kp/--kd: this arm's gains and cutoffs (default: the paper's)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def _gains(args: argparse.Namespace) -> Any:
    from ilc_analysis import limits
    from ilc_analysis.exceptions import InvalidParameter
    from ilc_analysis.systems.pd_loops import PdGains
    from ilc_analysis.arguments import bounded_float

    if args.kp is None and args.kd is None:
        return None
    if args.kp is None or args.kd is None:
        missing = "kp" if args.kp is None else "kd"
        raise InvalidParameter(f"{missing}: expected a number when --kp and --kd are used together, got none")
    return PdGains(kp=bounded_float("kp", args.kp, *limits.KP, unit="1/s^2"),
                   kd=bounded_float("kd", args.kd, *limits.KD, unit="1/s"))


def _period_and_order(args: argparse.Namespace, default_order: int | None) -> tuple[float, int]:
    """``--dt-s`` and ``--order`` within their stated bounds (:mod:`ilc_analysis.limits`)."""
    from ilc_analysis import limits
    from ilc_analysis.arguments import bounded_float, bounded_int

    order = bounded_int("order", default_order if args.order is None else args.order, *limits.FILTER_ORDER)
    return bounded_float("dt_s", args.dt_s, *limits.T_S, unit="s"), order


def _cutoff(args: argparse.Namespace, dt_s: float) -> float:
    """``--cutoff-hz`` below Nyquist and at least MIN_CUTOFF_T / T."""
    from ilc_analysis import limits
    from ilc_analysis.exceptions import InvalidParameter
    from ilc_analysis.dob.sampled_loop import check_cutoff_below_nyquist

    cutoff = check_cutoff_below_nyquist(args.cutoff_hz, dt_s)
    if cutoff < limits.MIN_CUTOFF_T / dt_s:     # wc T below 2 pi 1e-6: poles indistinguishable from z = 1
        raise InvalidParameter(f"cutoff_hz: expected at least {limits.MIN_CUTOFF_T:g} / T = "
                               f"{limits.MIN_CUTOFF_T / dt_s:g} Hz, got {cutoff:g}")
    return cutoff


_MAX_CUTOFF_ONLY = (("alpha_min", "--alpha-min", "1"), ("alpha_max", "--alpha-max", "1"),
                    ("delay_samples", "--delay-samples", "0"), ("phase_margin_deg", "--phase-margin-deg", "30"),
                    ("out", "--out", None))


def _check_options(args: argparse.Namespace) -> None:
    """Refuse options that would be silently ignored, and an impossible phase margin."""
    from ilc_analysis.exceptions import InvalidParameter
    from ilc_analysis.arguments import as_float

    if not args.max_cutoff:
        for attr, flag, default in _MAX_CUTOFF_ONLY:
            if getattr(args, attr) != default:
                raise InvalidParameter(f"{flag}: expected only together with --max-cutoff, got {getattr(args, attr)}")
    pm = as_float("phase_margin_deg", args.phase_margin_deg)
    if not 0.0 < pm < 90.0:
        raise InvalidParameter(f"phase_margin_deg: expected a value in (0, 90) degrees, got {pm:g}")


def run(args: argparse.Namespace, out: IO[str]) -> int:
    _check_options(args)
    return _run_max_cutoff(args, out) if args.max_cutoff else _run_filters(args, out)


def _run_filters(args: argparse.Namespace, out: IO[str]) -> int:
    from ilc_analysis.dob.observer import continuous_loop_modes, design_q, dob_filters
    from ilc_analysis.exceptions import InvalidParameter
    from ilc_analysis.dob.sampled_loop import discretize_dob, sampled_loop_ss

    from ctilc_runtime.output.atomic import dumps_json

    if args.order is None or args.cutoff_hz is None:
        name = "order" if args.order is None else "cutoff_hz"
        raise InvalidParameter(f"{name}: expected a value (--order and --cutoff-hz are required "
                               "without --max-cutoff), got none")
    dt_s, order = _period_and_order(args, None)
    cutoff = _cutoff(args, dt_s)
    gains = _gains(args)
    filters = dob_filters(design_q(order, cutoff))
    result = filters.to_dict()
    result.update({"dt_s": dt_s, "nyquist_hz": 0.5 / dt_s})
    if filters.proper:
        dob = discretize_dob(filters, dt_s=dt_s, method=args.method)
        result["discrete_dob"] = dob.to_dict()
        if gains is not None:
            result["continuous_loop"] = continuous_loop_modes(gains, filters.q).to_dict()
            result["sampled_loop"] = sampled_loop_ss(gains, dob, dt_s=dt_s).to_dict()
    if args.json:
        out.write(dumps_json(result))
    else:
        out.write(f"Q_DOB: Butterworth order {order}, cutoff {cutoff:g} Hz, relative degree {order}\n")
        for key, f in (("Q s^2/(1-Q)", filters.qs2), ("Q/(1-Q)", filters.q1)):
            poles = ", ".join(f"{p.real:.6g}{p.imag:+.6g}j" for p in f.poles_rad_s) or "none"
            out.write(f"{key}: proper {f.proper}, relative degree {f.relative_degree}, poles (rad/s) {poles}"
                      f"{'; integrator at s = 0' if f.integrator else ''}\n")
        if "sampled_loop" in result:
            sl = result["sampled_loop"]
            out.write(f"sampled loop (T = {dt_s:g} s): stable {sl['stable']} ({sl['stable_reason']})\n")
        verdict = "both filters proper" if filters.proper else "NOT proper"
        if "sampled_loop" in result:
            verdict += ", sampled loop stable" if result["sampled_loop"]["stable"] else ", sampled loop UNSTABLE"
        out.write(f"verdict: {verdict}\n")
    stable = result.get("sampled_loop", {}).get("stable", True)
    return 0 if filters.proper and stable else 1


def _run_max_cutoff(args: argparse.Namespace, out: IO[str]) -> int:
    from ilc_analysis import limits
    from ilc_analysis.compute.interruptible import run_interruptible
    from ilc_analysis.dob.cutoff import cutoff_report
    from ilc_analysis.dob.sampled_loop import MAX_DELAY_SAMPLES
    from ilc_analysis.arguments import as_float, bounded_float, bounded_int

    from ctilc_runtime.output.atomic import dumps_json

    dt_s, order = _period_and_order(args, 2)
    gains = _gains(args)
    cutoff = None if args.cutoff_hz is None else _cutoff(args, dt_s)
    common = dict(order=order, dt_s=dt_s, alpha_min=bounded_float("alpha_min", args.alpha_min, *limits.INERTIA_RATIO),
                  alpha_max=bounded_float("alpha_max", args.alpha_max, *limits.INERTIA_RATIO),
                  delay_samples=bounded_int("delay_samples", args.delay_samples, 0, MAX_DELAY_SAMPLES),
                  phase_margin_deg=as_float("phase_margin_deg", args.phase_margin_deg), method=args.method)
    if gains is None:
        from ilc_analysis.systems.pd_loops import PdGains

        from ctilc_runtime.experiment.arm_config import load_arm_config
        cfg = load_arm_config(robot=args.robot)
        arm_gains = [PdGains(kp, kd) for kp, kd in zip(cfg.get("pd.kp"), cfg.get("pd.kd"))]
        # in a forked child: a signal stops it at once (issue 27: minutes inside one eigenvalue call at delay 50)
        report = run_interruptible(cutoff_report, gains=arm_gains, cutoffs_hz=[cutoff] * len(arm_gains) if cutoff
                                   else list(cfg.get("dob.cutoff_hz")), **common)
    else:
        report = run_interruptible(cutoff_report, gains=[gains], cutoffs_hz=[cutoff], **common)
    result = report.to_dict()
    if args.out is not None:
        result["figures"] = _write_figures(report, args.out, common)
    ok = report.given_cutoffs_stable and all(j.bound.max_stable_cutoff_hz is not None for j in report.joints)
    if args.json:
        out.write(dumps_json(result))
    else:
        out.write(f"alpha in [{result['alpha_min']:g}, {result['alpha_max']:g}], delay {result['delay_samples']} "
                  f"samples, T = {dt_s:g} s, order {order}, {args.method}\n")
        for j in report.joints:
            b, m = j.bound, j.margins
            fmt = lambda x: "none" if x is None else f"{x:.4g} Hz"  # noqa: E731
            line = (f"joint {j.joint} (kp {b.kp:g}, kd {b.kd:g}): max stable cutoff {fmt(b.max_stable_cutoff_hz)}, "
                    f"max cutoff with PM >= {b.phase_margin_deg:g} deg {fmt(b.max_pm_cutoff_hz)}")
            if m is not None:
                pm = "n/a" if m.worst_phase_margin_deg is None else f"{m.worst_phase_margin_deg:.3g} deg"
                line += f"; at {j.cutoff_hz:g} Hz: {'stable' if m.robust.holds else 'UNSTABLE'}, worst PM {pm}"
            out.write(line + "\n")
        out.write(f"verdict: {'given cutoffs robustly stable' if ok else 'SOME CUTOFF UNSTABLE'}\n")
    return 0 if ok else 1


def _write_figures(report: Any, directory: Path, common: dict[str, Any]) -> list[str]:
    import numpy as np

    from ilc_analysis.dob.observer import design_q
    from ilc_analysis.dob.cutoff import margin_sweep
    from ilc_analysis.systems.pd_loops import PdGains
    from ilc_analysis.dob.sampled_loop import disturbance_ratio

    from ctilc_runtime.report.figures import save_png
    from ctilc_runtime.report.plots_dob import margin_figure, sensitivity_figure

    gains = [PdGains(j.bound.kp, j.bound.kd) for j in report.joints]
    cutoffs = [j.cutoff_hz or (j.bound.max_pm_cutoff_hz or 10.0) for j in report.joints]
    grid = np.geomspace(1.0, 0.95 * 0.5 / common["dt_s"], 36)
    sweeps = [margin_sweep(g, grid, order=common["order"], dt_s=common["dt_s"], alpha_min=common["alpha_min"],
                           alpha_max=common["alpha_max"], delay_samples=common["delay_samples"],
                           method=common["method"]) for g in gains]
    paths = [directory / "dob_sensitivity.png", directory / "dob_margins.png"]
    qs = [design_q(common["order"], f) for f in cutoffs]
    f_hz = np.geomspace(0.1, 0.9 * 0.5 / common["dt_s"], 300)
    sampled = [disturbance_ratio(g, q, dt_s=common["dt_s"], w_rad_s=2 * np.pi * f_hz,
                                 delay_samples=common["delay_samples"]) for g, q in zip(gains, qs)]
    save_png(sensitivity_figure(qs, f_hz=f_hz, sampled=sampled), paths[0])
    save_png(margin_figure(sweeps, bounds=[j.bound for j in report.joints], cutoffs_hz=cutoffs,
                           phase_margin_deg=common["phase_margin_deg"]), paths[1])
    return [str(p) for p in paths]
