"""The ``ctilc`` command line: parse, call the library, print.

Owns :func:`main` (the console script) and one thin module per subcommand;
may import every other layer, and nothing imports it.  Each subcommand lives
in :mod:`ctilc_runtime.cli` as a module with
``register(subparsers)`` (adds its parser, sets ``func``) and
``run(args, out) -> int``.  Exit codes: 0 when every verdict holds, 1 when
one fails, 2 for bad input (a one-line message, never a traceback).
"""

from __future__ import annotations

import os

# Before numpy/scipy load their BLAS: the toolkit's matrices are small (<= ~100 states), where OpenBLAS
# threads only contend; on a loaded 2-core machine the default threading made `ctilc analyze` take
# 18-73 s instead of ~2 s.  A value the user set is kept.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")


def _quiet_early_signals() -> None:
    """SIGINT/SIGTERM while the ``ctilc`` process is still importing (before ``main`` installs its handlers)
    end it quietly: one line, exit 130/143 (reliability review: a KeyboardInterrupt traceback through the imports).
    Only in the console script or ``python -m ctilc_runtime.cli``, never in a program that imports the CLI."""
    import signal
    import sys
    import threading

    orig = list(getattr(sys, "orig_argv", []))
    script = bool(sys.argv) and os.path.basename(sys.argv[0]) in ("ctilc", "ctilc.exe")
    module = any(a == "-m" and b in ("ctilc_runtime.cli", "ctilc_runtime.cli.__main__") for a, b in zip(orig, orig[1:]))
    if not (script or module) or threading.current_thread() is not threading.main_thread():
        return

    def _exit(signum: int, _frame: object) -> None:
        os.write(2, b"ctilc: interrupted\n")
        os._exit(128 + signum)

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, _exit)


_quiet_early_signals()

import argparse  # noqa: E402  (after the BLAS thread settings)
import importlib  # noqa: E402
import re
import sys
import warnings
from pathlib import Path
from typing import IO, Any, Sequence

import numpy as np

from ilc_analysis.exceptions import CtilcError, InvalidParameter, InvalidType

from ctilc_runtime.cli import _common

__all__ = ["main", "COMMANDS", "EXAMPLES", "build_parser", "plain_text"]

#: Commands that draw their own progress (the others get an elapsed-time indicator on a TTY).
_OWN_PROGRESS = frozenset({"reproduce", "run"})
#: Commands that resume from what their --out holds: its files stay in place (manifest.claim(keep=True)).
_RESUMABLE = frozenset({"campaign"})

#: Subcommand modules, in the order ``ctilc --help`` lists them.
COMMANDS: tuple[str, ...] = ("lemma", "check", "region", "dob", "audit", "analyze", "reproduce", "sweep", "run",
                             "design", "ilc", "learn", "validate", "import-bag", "campaign",
                             "design-q")


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line and exit with status 2.

    Negative numbers in scientific notation (``--T -1e-3``) are taken as
    values, not options, so they reach validation and get a clear message.
    """

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|nan)$")

    def error(self, message: str) -> None:  # type: ignore[override]
        # a renamed flag with hidden old names is a required group of one visible flag: say it plainly
        message = re.sub(r"^one of the arguments (\S+) is required$", r"the following arguments are required: \1",
                         message)
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The full ``ctilc`` parser with every subcommand registered."""
    parser = _Parser(prog="ctilc", description="Verify CT + DOB + PD + ILC trajectory-tracking control.")
    parser.add_argument("--version", action="version", version=f"ctilc {_version()}")
    subs = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    subs.required = True
    for name in COMMANDS:
        importlib.import_module(f"ctilc_runtime.cli.{name.replace('-', '_')}").register(subs)
    for name, sub in subs.choices.items():
        if not any("--progress" in a.option_strings for a in sub._actions):
            _common.add_progress_args(sub)
        sub.description = plain_text(sub.description or "")
        sub.epilog = f"example:\n  {EXAMPLES[name]}"
        sub.formatter_class = argparse.RawDescriptionHelpFormatter
    return parser


#: One runnable example per subcommand, printed at the end of its ``--help`` (a test parses each).
EXAMPLES: dict[str, str] = {
    "lemma": "ctilc lemma --json",
    "check": "ctilc check --kp 3600 --kd 120 --dt-s 0.001",
    "region": "ctilc region --n-zeta 41 --n-wnT 41 --out region/",
    "dob": "ctilc dob --order 2 --cutoff-hz 20 --kp 3600 --kd 120",
    "audit": "ctilc audit --json",
    "analyze": "ctilc analyze --set ilc.robust_cutoff_hz=15 --json",
    "reproduce": "ctilc reproduce --quick --out report/",
    "sweep": "ctilc sweep --spec examples/sweep_paper.toml --out sweep/",
    "run": "ctilc run --iterations 3 --duration-s 2 --out run/",
    "design": "ctilc design --robot ur5 --json",
    "ilc": "ctilc ilc --plant-num 0,1 --plant-den 1,-0.9 --dt-s 0.001 --law p --gain 0.5 --trial-samples 1000",
    "learn": "ctilc learn --trials run/ct_dob_ctrl_ilc/trials --out next_input.csv",
    "validate": "ctilc validate --trials run/ct_dob_ctrl_ilc/trials --json",
    "import-bag": ("ctilc import-bag trials.mcap --ilc-input /ilc_input --trial-marker /trial_start "
                   "--ilc-type control --dt-s 0.001 --out trials/"),
    "campaign": "ctilc campaign --spec examples/campaign_paper.toml --out campaign/ --workers 2",
    "design-q": "ctilc design-q --ilc-type control --no-measure",
}

_ROLE = re.compile(r":(?:func|mod|class|meth|attr|data|obj|exc|ref):`~?([^`]+)`")


def plain_text(doc: str) -> str:
    """A module docstring as plain text for ``--help``: no reStructuredText roles or literal quotes."""
    text = _ROLE.sub(lambda m: m.group(1).rsplit(".", 1)[-1] if m.group(0).count("~") else m.group(1), doc)
    text = text.replace("``", "")
    return re.sub(r"(?<![\w`])`([^`]+)`(?![\w`])", r"\1", text)


def _version() -> str:
    """The installed distribution's version."""
    import importlib.metadata

    try:
        return importlib.metadata.version("ctilc")
    except importlib.metadata.PackageNotFoundError:
        return "unknown (not installed)"


#: Numeric failures inside the toolkit: the inputs are outside what the computation can evaluate (exit 2).
_NUMERIC_ERRORS: tuple[type[BaseException], ...] = (ArithmeticError, MemoryError, ValueError, np.linalg.LinAlgError)


def _numeric_errors() -> tuple[type[BaseException], ...]:
    extra: list[type[BaseException]] = []
    if "mujoco" in sys.modules:
        extra += [sys.modules["mujoco"].FatalError]
    return _NUMERIC_ERRORS + tuple(extra)


def _first_line(exc: BaseException, limit: int = 160) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _inputs(argv: Sequence[str]) -> str:
    """The user's flags and values after the subcommand, for messages that cannot name one key."""
    text = " ".join(repr(a) if (not a or " " in a) else a for a in argv[1:]) or "(the defaults)"
    return text if len(text) <= 200 else text[:197] + "..."


def _refuse_empty_out(argv: Sequence[str]) -> str | None:
    """``--out ""`` (or ``--out=``) would write into the current folder: refuse it."""
    for i, a in enumerate(argv):
        value = a[len("--out="):] if a.startswith("--out=") else (argv[i + 1] if a == "--out" and i + 1 < len(argv)
                                                                    else None)
        if value is not None and not value.strip():
            return f"--out: expected a folder path, got the empty string {value!r}"
    return None


def main(argv: Sequence[str] | None = None, *, out: IO[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status.

    0: every verdict holds; 1: a verdict fails; 2: bad input, including
    inputs the computation cannot evaluate (overflow, singular matrices,
    MuJoCo errors), reported in one line naming the flags; 128 + signal
    number after SIGINT (130) or SIGTERM (143).
    """
    out = out or sys.stdout
    argv = list(argv) if argv is not None else sys.argv[1:]
    parser = build_parser()
    problem = _refuse_empty_out(argv)
    if problem:
        command = argv[0] if argv and argv[0] in COMMANDS else "ctilc"
        sys.stderr.write(f"ctilc {command}: error: {problem}\n" if command != "ctilc" else f"ctilc: error: {problem}\n")
        return 2
    args = parser.parse_args(argv)
    from ctilc_runtime.output import manifest

    if "ctilc_runtime.sim.mj_warnings" in sys.modules:
        sys.modules["ctilc_runtime.sim.mj_warnings"].reset()
    with warnings.catch_warnings(record=True) as caught, _common.new_interrupt():
        warnings.simplefilter("default")           # once per location: a flood is one record
        try:
            code, message = _call(args, argv, out, _flags_of(parser, args.command, argv))
        finally:
            manifest.release()
    if message:
        sys.stderr.write(message + "\n")
    elif caught and code < 128:                  # after SIGINT/SIGTERM the interrupt is the one line
        sys.stderr.write(_warning_summary(args.command, caught) + "\n")
    mj = sys.modules.get("ctilc_runtime.sim.mj_warnings")      # only when the simulator was used
    if code in (0, 1) and mj is not None and mj.summary():
        sys.stderr.write(f"ctilc {args.command}: note: {mj.summary()}\n")
    return code


def _flags_of(parser: argparse.ArgumentParser, command: str, argv: Sequence[str] = ()) -> dict[str, str]:
    """{destination: long flag} of ``command``'s options (``delay_samples`` -> ``--delay-samples``).

    A destination with several flags (a renamed flag and its hidden old names) maps to the one in
    ``argv``, else to the flag ``--help`` shows."""
    for action in parser._actions:                          # noqa: SLF001 - argparse has no public accessor
        if isinstance(action, argparse._SubParsersAction) and command in action.choices:
            found: dict[str, list[tuple[str, bool]]] = {}
            for a in action.choices[command]._actions:
                if a.option_strings:
                    found.setdefault(a.dest, []).append((a.option_strings[-1], a.help != argparse.SUPPRESS))
            out = {}
            for dest, cands in found.items():
                used = [f for f, _ in cands if any(x == f or x.startswith(f + "=") for x in argv)]
                shown = [f for f, visible in cands if visible]
                out[dest] = (used or shown or [cands[-1][0]])[0]
            return out
    return {}


def _as_flag(message: str, flags: dict[str, str], argv: Sequence[str]) -> str:
    """A message that begins with a Python argument name of one of the command's flags names the flag
    instead (``delay_samples: ...`` -> ``--delay-samples: ...``; review finding): always on commands
    without ``--set`` (the value can only come from the flag or its default), else only when the user
    passed that flag.  Configuration keys (dotted) are left as they are."""
    name, sep, rest = message.partition(":")
    flag = flags.get(name) if sep and name.isidentifier() else None
    if flag is None or flag == name:
        return message
    passed = any(a == flag or a.startswith(flag + "=") for a in argv)
    if not passed and "--set" in flags.values():      # the value may have come from the configuration
        return message
    return flag + sep + rest


def _warning_summary(command: str, caught: list[warnings.WarningMessage]) -> str:
    first = caught[0]
    return (f"ctilc {command}: note: {_common.plural(len(caught), 'numeric warning')} "
            f"(first: {first.category.__name__}: {_first_line(first.message)} at "
            f"{Path(first.filename).name}:{first.lineno})")


def _call(args: argparse.Namespace, argv: Sequence[str], out: IO[str],
          flags: dict[str, str] | None = None) -> tuple[int, str]:
    """Run the subcommand; map every failure to (exit code, one-line message).

    ``flags`` maps the subcommand's option destinations to their flags (:func:`_flags_of`)."""
    from ctilc_runtime.output import manifest

    from ctilc_runtime.output.progress import Activity

    cmd = f"ctilc {args.command}"
    try:
        if getattr(args, "out", None) is not None:
            manifest.claim(args.out, command=args.command,    # clears what it wrote there before, refuses others'
                           keep=args.command in _RESUMABLE)
        if args.command in _OWN_PROGRESS:
            return int(args.func(args, out)), ""
        with Activity(sys.stderr, cmd, forced=_common.progress_choice(args)):
            return int(args.func(args, out)), ""
    except (InvalidParameter, InvalidType) as exc:
        return 2, f"{cmd}: error: {_as_flag(_first_line(exc, 400), flags or {}, argv)}"
    except OSError as exc:                       # --out on a file, unreadable --config/--spec, ...
        where = f" {exc.filename!r}" if getattr(exc, "filename", None) else ""
        return 2, f"{cmd}: error: expected a usable path, got{where}: {exc.strerror or _first_line(exc)}"
    except CtilcError as exc:
        if getattr(args, "json", False):       # --json stays one JSON object (second review: stdout was empty)
            from ctilc_runtime.output.atomic import dumps_json

            where = {k: getattr(exc, k) for k in ("joint", "iteration", "time_s") if getattr(exc, k, None) is not None}
            out.write(dumps_json({"error": {"type": type(exc).__name__, "message": _first_line(exc, 400), **where},
                                  "passed": False}))
        return 1, f"{cmd}: {type(exc).__name__}: {_first_line(exc, 400)}"
    except KeyboardInterrupt:
        return _common.INTERRUPT.exit_code, f"{cmd}: interrupted"
    except RecursionError:
        raise
    except _numeric_errors() as exc:
        return 2, (f"{cmd}: error: the inputs {_inputs(argv)}: expected values the computation can evaluate "
                   f"(see the bounds in the documentation: how-to/bounds), got {type(exc).__name__}: {_first_line(exc)}")
