"""Symbolic proofs cached across runs, re-verified on every load.

A proof's result (a tree of frozen dataclasses of strings, numbers and
booleans) is stored as JSON under the user's cache directory:
``$CTILC_CACHE_DIR`` when set, else ``$XDG_CACHE_HOME/ctilc``, else
``~/.cache/ctilc`` (never the repository), in ``proofs/<name>-<key>.json``.
``CTILC_CACHE_DIR=off`` (or ``0``/``none``) disables the cache.

The key is the SHA-256 of the proof's name, the source of its module and of
the modules it derives from, the sympy version and the proof's inputs, so an
edited proof or another sympy never reads an old entry.  A loaded entry
must also pass

1. its payload checksum (catches truncation and corruption), and
2. the proof's ``recheck`` (:mod:`proofs.recheck`): the cached identities
   evaluated at random rationals against the cached verdicts, and the
   cached closed forms against a fresh numeric evaluation,

otherwise it is discarded, the proof is recomputed and the entry rewritten
(:data:`LAST_STATUS` says which happened).  Writes are atomic (a temporary
file in the same folder, then ``os.replace``), so concurrent writers of the
same entry are safe: a reader sees one complete entry or none.

Loading never executes cached text: JSON only, dataclasses only from
``proofs.*`` modules, and expressions are parsed by :mod:`proofs.recheck`
from a whitelisted alphabet.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import importlib
import importlib.util
import json
import os
import tempfile
from pathlib import Path
from typing import Any, Callable, Sequence

__all__ = ["cache_dir", "cache_key", "cached_proof", "encode", "decode", "LAST_STATUS", "FORMAT"]

#: Version of the entry layout (part of the key).
FORMAT = 1
#: ``{proof name: "hit" | "miss" | "rejected: <why>" | "disabled"}`` of the last call in this process.
LAST_STATUS: dict[str, str] = {}
_OFF = {"off", "0", "none", "false"}


def cache_dir() -> Path | None:
    """The proof cache folder, or None when disabled (``CTILC_CACHE_DIR=off``)."""
    env = os.environ.get("CTILC_CACHE_DIR")
    if env is not None and env.strip().lower() in _OFF | {""}:
        return None
    if env:
        base = Path(env).expanduser()
    else:
        xdg = os.environ.get("XDG_CACHE_HOME")
        base = (Path(xdg).expanduser() if xdg else Path.home() / ".cache") / "ctilc"
    return base / "proofs"


def _module_source(name: str) -> bytes:
    spec = importlib.util.find_spec(name)
    if spec is None or spec.origin is None:
        raise ImportError(f"module {name!r} not found")
    return Path(spec.origin).read_bytes()


def cache_key(name: str, modules: Sequence[str], inputs: Any = None) -> str:
    """SHA-256 of the name, the modules' sources, the sympy version and the inputs."""
    import sympy

    h = hashlib.sha256()
    h.update(json.dumps([FORMAT, name, sympy.__version__, repr(inputs)]).encode())
    for mod in modules:
        h.update(mod.encode() + b"\0" + hashlib.sha256(_module_source(mod)).digest())
    return h.hexdigest()


# ------------------------------------------------------------------ encoding
def encode(obj: Any) -> Any:
    """A JSON-ready form of a dataclass tree (types tagged, so :func:`decode` restores it exactly)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        cls = type(obj)
        return {"__dataclass__": f"{cls.__module__}:{cls.__qualname__}",
                "fields": {f.name: encode(getattr(obj, f.name)) for f in dataclasses.fields(obj)}}
    if isinstance(obj, tuple):
        return {"__tuple__": [encode(v) for v in obj]}
    if isinstance(obj, list):
        return [encode(v) for v in obj]
    if isinstance(obj, dict):
        return {"__dict__": [[encode(k), encode(v)] for k, v in obj.items()]}
    if obj is None or isinstance(obj, (bool, int, float, str)):
        return obj
    raise TypeError(f"proof cache: cannot store a {type(obj).__name__}")


def decode(data: Any) -> Any:
    """Inverse of :func:`encode`; only dataclasses defined in ``proofs.*`` modules are built."""
    if isinstance(data, list):
        return [decode(v) for v in data]
    if isinstance(data, dict):
        if set(data) == {"__tuple__"}:
            return tuple(decode(v) for v in data["__tuple__"])
        if set(data) == {"__dict__"}:
            return {decode(k): decode(v) for k, v in data["__dict__"]}
        if set(data) == {"__dataclass__", "fields"}:
            mod, _, qual = str(data["__dataclass__"]).partition(":")
            if not mod.startswith("proofs.") or "." in qual:
                raise ValueError(f"proof cache: refusing type {data['__dataclass__']!r}")
            cls = getattr(importlib.import_module(mod), qual)
            if not dataclasses.is_dataclass(cls):
                raise ValueError(f"proof cache: {data['__dataclass__']!r} is not a dataclass")
            names = {f.name for f in dataclasses.fields(cls)}
            if set(data["fields"]) != names:
                raise ValueError(f"proof cache: fields of {qual} differ")
            return cls(**{k: decode(v) for k, v in data["fields"].items()})
        raise ValueError("proof cache: untagged mapping")
    if data is None or isinstance(data, (bool, int, float, str)):
        return data
    raise ValueError(f"proof cache: unexpected {type(data).__name__}")


def _checksum(payload: Any) -> str:
    return hashlib.sha256(json.dumps(payload, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


# ------------------------------------------------------------- load / store
def _load(path: Path, key: str) -> Any:
    entry = json.loads(path.read_text(encoding="utf-8"))
    if entry.get("key") != key:
        raise ValueError("key differs")
    if entry.get("sha256") != _checksum(entry.get("payload")):
        raise ValueError("checksum differs")
    return decode(entry["payload"])


def _store(path: Path, key: str, result: Any) -> None:
    payload = encode(result)
    text = json.dumps({"key": key, "sha256": _checksum(payload), "payload": payload}, sort_keys=True)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with __import__("contextlib").suppress(OSError):
            os.unlink(tmp)
        raise


def cached_proof(name: str, *, modules: Sequence[str], recheck: Callable[[Any], str | None],
                 inputs: Callable[..., Any] | None = None) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Decorator: cache the proof function's result across runs (module docstring).

    Parameters
    ----------
    name : str
        The proof's name (file name prefix).
    modules : sequence of str, keyword-only
        The modules whose source the result depends on (the proof module first).
    recheck : callable, keyword-only
        ``recheck(result) -> None`` when the cached result verifies, else the reason it does not.
    inputs : callable, keyword-only, optional
        Maps the call's arguments to a hashable description of the proof's inputs.
    """
    def wrap(fn: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(fn)
        def call(*args: Any, **kwargs: Any) -> Any:
            folder = cache_dir()
            if folder is None:
                LAST_STATUS[name] = "disabled"
                return fn(*args, **kwargs)
            key = cache_key(name, modules, None if inputs is None else inputs(*args, **kwargs))
            path = folder / f"{name}-{key[:24]}.json"
            status = "miss"
            if path.exists():
                try:
                    result = _load(path, key)
                    why = recheck(result)
                except (OSError, ValueError, TypeError, KeyError, AttributeError) as exc:
                    why = f"{type(exc).__name__}: {exc}"
                if why is None:
                    LAST_STATUS[name] = "hit"
                    return result
                status = f"rejected: {why}"
            result = fn(*args, **kwargs)
            try:
                _store(path, key, result)
            except OSError as exc:                      # a read-only cache never breaks a proof
                status += f" (not stored: {exc.strerror or exc})"
            LAST_STATUS[name] = status
            return result
        return call
    return wrap
