"""MuJoCo's warnings, counted instead of printed.

MuJoCo's default handler prints every warning to stdout and appends it to
``MUJOCO_LOG.TXT`` in the working directory: a diverging trial emits one
line per physics step, thousands before the trial's own check
(:meth:`ctilc_runtime.sim.trial.Trial`) turns the first one into a
:class:`~ilc_analysis.exceptions.SimulationDiverged`.  :func:`install`
replaces the handler (process-wide, idempotent) by one that counts the
warnings and keeps the first text; :func:`summary` gives the one line the
CLI prints.  MuJoCo's per-model counters (``MjData.warning``), which the
trial checks, are unaffected.
"""

from __future__ import annotations

import mujoco

__all__ = ["install", "summary", "reset"]

_STATE: dict[str, object] = {"installed": False, "count": 0, "first": ""}


def _handler(message: str) -> None:
    _STATE["count"] = int(_STATE["count"]) + 1
    if not _STATE["first"]:
        _STATE["first"] = " ".join(str(message).split())[:160]


def install() -> None:
    """Route MuJoCo warnings of this process to the counter (once)."""
    if not _STATE["installed"]:
        mujoco.set_mju_user_warning(_handler)
        _STATE["installed"] = True


def reset() -> None:
    """Forget the warnings counted so far."""
    _STATE["count"], _STATE["first"] = 0, ""


def summary() -> str:
    """``""`` when MuJoCo warned nothing in this process, else one line with the count and the first text."""
    n = int(_STATE["count"])
    if not n:
        return ""
    return f"{n} MuJoCo warning{'s' if n != 1 else ''} in this process (first: {_STATE['first']})"
