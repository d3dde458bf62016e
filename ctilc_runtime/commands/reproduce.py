"""``ctilc reproduce [--out DIR] [--json]``: the reference report of the paper's setup."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import IO


def register(subs: argparse._SubParsersAction) -> None:
    p = subs.add_parser("reproduce", help="write the full report for the paper's setup", description=__doc__)
    p.add_argument("--out", type=Path, default=Path("reports/ra605_paper"), help="output directory")
    p.add_argument("--json", action="store_true", help="print the report JSON on stdout")
    p.set_defaults(func=run)


def run(args: argparse.Namespace, out: IO[str]) -> int:
    from ..atomic import dumps_json
    from ..report import build_report, write_report

    quiet = args.json or not sys.stderr.isatty()
    report = build_report(progress=None if quiet else (lambda m: sys.stderr.write(f"[reproduce] {m}\n")))
    paths = write_report(report, args.out)
    if args.json:
        out.write(dumps_json(report.data))
    else:
        out.write("".join(f"wrote {p}\n" for p in paths))
        out.write(f"verdict: {'all checks pass' if report.passed else 'SOME CHECKS FAIL'}\n")
    return 0 if report.passed else 1
