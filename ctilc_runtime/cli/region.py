"""``ctilc region [--json] [--out DIR]``: where the sampled loops stay minimum phase.

A map, not a verdict: exit 0 whenever the map was computed."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import IO


def register(subs: argparse._SubParsersAction) -> None:
    p = subs.add_parser("region", help="map the minimum-phase region over zeta and wn*T", description=__doc__)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--out", type=Path, default=None, help="directory for region.png and region.json")
    p.add_argument("--n-zeta", type=int, default=41, help="grid points in zeta (default 41)")
    p.add_argument("--n-wnT", type=int, default=121, dest="n_wn_t", help="grid points in wn*T (default 121)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace, out: IO[str]) -> int:
    from ilc_analysis.verdicts.min_phase_region import METHODS, SYSTEMS, minimum_phase_region

    from ctilc_runtime.output.atomic import dumps_json, write_json
    from ctilc_runtime.report.figures import save_png
    from ctilc_runtime.report.plots_region import region_figure

    from ilc_analysis.exceptions import InvalidParameter

    from ctilc_runtime.cli._common import plural

    for flag, n in (("--n-zeta", args.n_zeta), ("--n-wnT", args.n_wn_t)):
        if not 2 <= n <= 2000:
            raise InvalidParameter(f"{flag}: expected an integer in [2, 2000], got {n}")
    maps = [minimum_phase_region(s, m, n_zeta=args.n_zeta, n_wn_t=args.n_wn_t) for s in SYSTEMS for m in METHODS]
    result = {"maps": [m.to_dict() for m in maps]}
    if args.out is not None:
        write_json(args.out / "region.json", {"maps": [m.to_dict(with_grid=True) for m in maps]})
        save_png(region_figure(maps), args.out / "region.png")
        result["figure"] = str(args.out / "region.png")
    if args.json:
        out.write(dumps_json(result))
    else:
        for m in maps:
            line = f"{m.system:>2} {m.method:<8} {m.verdict}"
            if m.boundary:
                pts = ", ".join(f"(zeta={b.zeta:.3g}, wnT={b.wn_T:.6g} {b.direction})" for b in m.boundary[:4])
                line += f": {plural(len(m.boundary), 'crossing')}, e.g. {pts}"
            if m.unresolved:
                line += f"; {plural(len(m.unresolved), 'piece')} unresolved (crossing list not certified complete)"
            out.write(line + "\n")
        if args.out is not None:
            out.write(f"wrote {args.out / 'region.png'} and {args.out / 'region.json'}\n")
    return 0
