"""The ``ctilc`` command line: parse, call the library, print.

Owns :func:`main` (the console script) and one thin module per subcommand;
may import every other layer, and nothing imports it.  Each subcommand lives
in :mod:`ctilc_runtime.cli` as a module with
``register(subparsers)`` (adds its parser, sets ``func``) and
``run(args, out) -> int``.  Exit codes: 0 when every verdict holds, 1 when
one fails, 2 for bad input (a one-line message, never a traceback).
"""

from __future__ import annotations

import argparse
import importlib
import re
import sys
from typing import IO, Sequence

from ilc_analysis.exceptions import CtilcError, InvalidParameter, InvalidType

__all__ = ["main", "COMMANDS"]

#: Subcommand modules, in the order ``ctilc --help`` lists them.
COMMANDS: tuple[str, ...] = ("lemma", "check", "region", "dob", "audit", "analyze", "reproduce", "sweep", "run")


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line and exit with status 2.

    Negative numbers in scientific notation (``--T -1e-3``) are taken as
    values, not options, so they reach validation and get a clear message.
    """

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|nan)$")

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The full ``ctilc`` parser with every subcommand registered."""
    parser = _Parser(prog="ctilc", description="Verify CT + DOB + PD + ILC trajectory-tracking control.")
    subs = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    subs.required = True
    for name in COMMANDS:
        importlib.import_module(f"ctilc_runtime.cli.{name}").register(subs)
    return parser


def main(argv: Sequence[str] | None = None, *, out: IO[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status."""
    out = out or sys.stdout
    parser = build_parser()
    args = parser.parse_args(list(argv) if argv is not None else None)
    try:
        return int(args.func(args, out))
    except (InvalidParameter, InvalidType) as exc:
        sys.stderr.write(f"ctilc {args.command}: error: {exc}\n")
        return 2
    except OSError as exc:                       # --out on a file, unreadable --config/--spec, ...
        where = f" {exc.filename!r}" if getattr(exc, "filename", None) else ""
        sys.stderr.write(f"ctilc {args.command}: error: expected a usable path, got{where}: {exc.strerror or exc}\n")
        return 2
    except CtilcError as exc:
        sys.stderr.write(f"ctilc {args.command}: {type(exc).__name__}: {exc}\n")
        return 1
    except KeyboardInterrupt:
        sys.stderr.write(f"ctilc {args.command}: interrupted\n")
        return 130
