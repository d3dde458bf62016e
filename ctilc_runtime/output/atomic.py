"""Atomic, deterministic file output: write to a temporary file, then rename."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

from ctilc_runtime.output import manifest

__all__ = ["write_text", "write_bytes", "write_json", "dumps_json"]


def write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (same-directory temp file + rename)."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    manifest.record(target)                      # listed before it exists: a killed run still lists it
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)            # mkstemp creates 0600; give the usual file mode
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target


def write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write UTF-8 ``text`` atomically."""
    return write_bytes(path, text.encode("utf-8"))


def _round_floats(obj: Any, digits: int) -> Any:
    if isinstance(obj, float):
        # strict JSON (RFC 8259) has no NaN/Infinity: a non-finite figure is written as null
        return float(f"{obj:.{digits}g}") if obj == obj and abs(obj) != float("inf") else None
    if isinstance(obj, dict):
        return {k: _round_floats(v, digits) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_round_floats(v, digits) for v in obj]
    return obj


def dumps_json(obj: Any, *, digits: int = 12) -> str:
    """Deterministic, strict JSON: floats to ``digits`` significant digits (non-finite: null), fixed indent."""
    return json.dumps(_round_floats(obj, digits), indent=2, sort_keys=False, allow_nan=False) + "\n"


def write_json(path: str | os.PathLike[str], obj: Any, *, digits: int = 12) -> Path:
    """Write ``obj`` as deterministic JSON atomically."""
    return write_text(path, dumps_json(obj, digits=digits))
