"""Where a report comes from: toolkit version, source commit, configuration hash, library versions, machine.

Everything here is deterministic for an unchanged checkout on one machine,
so ``make reproduce`` leaves the committed report byte-identical:

* ``source_commit`` is the last commit that changed the toolkit's source
  (``ilc_analysis``, ``ctilc_runtime``, ``proofs``, ``pyproject.toml``), not
  ``HEAD``: committing a regenerated report does not change it.  A ``+dirty``
  suffix says the source has uncommitted changes.  Outside a git checkout
  (an installed wheel) it is ``"not a git checkout"``.
* ``source_date`` is that commit's date; the wall-clock time of the run is
  in ``timing.json`` beside the report (git-ignored), with the per-section
  wall times.
* ``config_sha256`` hashes the canonical JSON of the configuration used.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import os
import platform
import subprocess
import sys
from pathlib import Path
from typing import Any, Mapping

__all__ = ["provenance", "ctilc_version", "config_hash", "SOURCE_PATHS"]

#: The paths whose history defines the source commit of a report.
SOURCE_PATHS = ("ilc_analysis", "ctilc_runtime", "proofs", "pyproject.toml")
_LIBRARIES = (("numpy", "numpy"), ("scipy", "scipy"), ("sympy", "sympy"), ("control", "control"),
              ("slycot", "slycot"), ("mujoco", "mujoco"), ("pinocchio", "pin"), ("matplotlib", "matplotlib"))


def ctilc_version() -> str:
    """The installed distribution's version (``ctilc --version``), or the source tree's when not installed."""
    try:
        return importlib.metadata.version("ctilc")
    except importlib.metadata.PackageNotFoundError:
        return "unknown (not installed)"


def config_hash(config: Mapping[str, Any]) -> str:
    """SHA-256 of the configuration's canonical JSON (sorted keys, floats as Python prints them)."""
    import json

    text = json.dumps(config, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _git(root: Path, *args: str) -> str | None:
    try:
        done = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, timeout=10,
                              check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


def _source() -> dict[str, str]:
    root = Path(__file__).resolve().parents[2]
    if _git(root, "rev-parse", "--is-inside-work-tree") != "true":
        return {"source_commit": "not a git checkout", "source_date": "unknown"}
    paths = [p for p in SOURCE_PATHS if (root / p).exists()]
    line = _git(root, "log", "-1", "--format=%H %cI", "--", *paths) or ""
    commit, _, date = line.partition(" ")
    dirty = _git(root, "status", "--porcelain", "--untracked-files=no", "--", *paths)
    return {"source_commit": (commit or "no commit") + ("+dirty" if dirty else ""), "source_date": date or "unknown"}


def _version(dist: str) -> str:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def provenance(config: Mapping[str, Any]) -> dict[str, str]:
    """The report's provenance block (deterministic; see the module docstring)."""
    out = {"ctilc": ctilc_version(), **_source(), "config_sha256": config_hash(config),
           "python": platform.python_version()}
    out.update({name: _version(dist) for name, dist in _LIBRARIES})
    out["machine"] = f"{platform.system()} {platform.machine()}, {os.cpu_count()} CPUs, {sys.byteorder}-endian"
    return out
