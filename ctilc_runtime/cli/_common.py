"""Helpers shared by subcommands: config file + --set overrides, and the signal state of the command."""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from pathlib import Path
from typing import Any

from ilc_analysis.config.schema import Config


def add_config_args(p: argparse.ArgumentParser, *, trajectory: bool = False) -> None:
    """``--config FILE``, repeatable ``--set SECTION.KEY=VALUE``, ``--robot MODEL`` (and ``--trajectory FILE``)."""
    p.add_argument("--config", type=Path, default=None, help="TOML configuration (default: the paper's setup)")
    p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE", dest="overrides",
                   help="override one key (repeatable); a scalar for a per-joint key applies to all joints")
    p.add_argument("--robot", default=None, metavar="MODEL",
                   help="ra605 (default), ur5, ur10, panda, or a URDF/MJCF file (robot.model)")
    if trajectory:
        p.add_argument("--trajectory", default=None, metavar="FILE",
                       help="desired trajectory from a CSV/.npy/.npz file (trajectory.kind = file)")


def add_renamed_arg(p: argparse.ArgumentParser, flag: str, *, dest: str, legacy: tuple[str, ...],
                    required: bool = False, **kwargs: Any) -> None:
    """Add ``flag`` (shown in ``--help``) and its old names ``legacy`` (hidden, still accepted).

    The names are mutually exclusive; ``required`` means one of them is.  Messages about the value name
    the flag the user typed (:func:`ctilc_runtime.cli._flags_of`).  The old names are listed as
    deprecated in CHANGELOG.md.
    """
    group = p.add_mutually_exclusive_group(required=required)
    group.add_argument(flag, dest=dest, **kwargs)
    hidden = {k: v for k, v in kwargs.items() if k not in ("help", "metavar")}
    for old in legacy:
        group.add_argument(old, dest=dest, help=argparse.SUPPRESS, **hidden)


def add_dt_arg(p: argparse.ArgumentParser, *, legacy: tuple[str, ...], required: bool = False,
               default: Any = None, help: str = "sampling period T > 0 (s)", **kwargs: Any) -> None:
    """``--dt-s S``, the sampling period in seconds (old names ``legacy``, hidden)."""
    add_renamed_arg(p, "--dt-s", dest="dt_s", legacy=legacy, required=required, default=default, metavar="S",
                    help=help, **kwargs)


def robot_overrides(args: argparse.Namespace) -> list[str]:
    """``--set`` overrides plus those ``--trajectory`` stands for."""
    extra = []
    path = getattr(args, "trajectory", None)
    if path is not None:
        if not str(path).strip():
            from ilc_analysis.exceptions import ConfigError

            raise ConfigError("--trajectory: expected a CSV, .npy or .npz file, got ''")
        quoted = '"' + str(path).replace("\\", "\\\\").replace('"', '\\"') + '"'
        extra = ["trajectory.kind=file", f"trajectory.path={quoted}"]
    return list(args.overrides) + extra


def plural(n: int, word: str, many: str | None = None) -> str:
    """``1 crossing``, ``2 crossings`` (``many`` for irregular plurals)."""
    return f"{n} {word if n == 1 else (many or word + 's')}"


def add_progress_args(p: argparse.ArgumentParser) -> None:
    """``--progress`` / ``--no-progress``: force progress on stderr on or off (default: only on a TTY)."""
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="progress on stderr (default: only when stderr is a terminal); stdout is never touched")


def progress_choice(args: argparse.Namespace) -> bool | None:
    """The user's ``--progress`` choice: True, False, or None (decide by whether stderr is a TTY)."""
    return getattr(args, "progress", None)


def config_from_args(args: argparse.Namespace) -> Config:
    """Load the configuration named by ``--config``/``--set``/``--robot`` with the full
    runtime schema, so that one file serves ``analyze``, ``run`` and ``reproduce``."""
    from ctilc_runtime.experiment.arm_config import load_arm_config

    return load_arm_config(args.config, robot_overrides(args), robot=getattr(args, "robot", None))


class _Interrupted:
    """SIGTERM handled like SIGINT: the first signal raises KeyboardInterrupt, later ones are ignored so the
    partial report can still be written.

    A KeyboardInterrupt raised while Python runs a finalizer (``__del__``, a weakref callback) cannot
    propagate: Python prints "Exception ignored in ..." and the interrupt is lost (reliability review, seen on
    SIGTERM of ``reproduce``).  While the command runs, ``sys.unraisablehook`` catches that case quietly
    and delivers the interrupt again (from SIGALRM, 1 ms later) to the code the finalizer interrupted.
    """

    def __init__(self) -> None:
        self.signum: int | None = None
        self._previous: dict[int, Any] = {}
        self._redeliver = False
        self._hook: Any = None

    def _handler(self, signum: int, _frame: Any) -> None:
        if self.signum is None:
            self.signum = signum
            raise KeyboardInterrupt

    def _alarm(self, _signum: int, _frame: Any) -> None:
        if self._redeliver:
            self._redeliver = False
            raise KeyboardInterrupt

    def _unraisable(self, unraisable: Any) -> None:
        if self.signum is not None and unraisable.exc_type is not None and \
                issubclass(unraisable.exc_type, KeyboardInterrupt):
            # Deliver it again in 1 ms, from SIGALRM: by then the finalizer has returned (tripping the signal
            # here would run the handler inside this hook); if it lands in a finalizer again, so does this.
            self._redeliver = True
            signal.setitimer(signal.ITIMER_REAL, 1e-3)
            return
        self._hook(unraisable)

    def __enter__(self) -> "_Interrupted":
        if threading.current_thread() is threading.main_thread():
            for sig, handler in ((signal.SIGTERM, self._handler), (signal.SIGINT, self._handler),
                                 (signal.SIGALRM, self._alarm)):
                self._previous[sig] = signal.signal(sig, handler)
            self._hook, sys.unraisablehook = sys.unraisablehook, self._unraisable
        return self

    def __exit__(self, *_exc: Any) -> None:
        if self._previous:
            signal.setitimer(signal.ITIMER_REAL, 0.0)
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        if self._hook is not None:
            sys.unraisablehook = self._hook

    @property
    def exit_code(self) -> int:
        """128 + the signal number (130 for SIGINT, 143 for SIGTERM)."""
        return 128 + (self.signum or signal.SIGINT)


#: The signal state of the running command (``reproduce`` reads it for its exit code).
INTERRUPT = _Interrupted()


def new_interrupt() -> _Interrupted:
    """A fresh signal state for one command (``main`` enters it around the call)."""
    global INTERRUPT
    INTERRUPT = _Interrupted()
    return INTERRUPT


def add_executor_args(p: argparse.ArgumentParser) -> None:
    """``--executor local|dask``, ``--scheduler ADDRESS`` and ``--workers N`` (sweeps and campaigns)."""
    p.add_argument("--executor", choices=("local", "dask"), default="local",
                   help="local processes (default) or a dask.distributed cluster")
    p.add_argument("--scheduler", default=None, help="dask scheduler address (default: start a LocalCluster)")
    p.add_argument("--workers", default=None, help="worker processes (default: CPU count; 0: in this process)")


def workers_from_args(args: argparse.Namespace) -> int | None:
    """``--workers`` bounded by ``ilc_analysis.limits.WORKERS`` (None: the executor's default)."""
    from ilc_analysis import limits
    from ilc_analysis.arguments import bounded_int

    return None if args.workers is None else bounded_int("workers", args.workers, 0, limits.WORKERS[1])
