"""Argument checks at the boundary: one-line messages naming the argument; deprecated names kept working."""

from __future__ import annotations

import math
import numbers
import sys
import warnings
from typing import Any

import numpy as np

from ilc_analysis.exceptions import CtilcDeprecationWarning, InvalidParameter, InvalidType

__all__ = ["as_float", "positive_float", "positive_int", "nonneg_int", "as_float_array", "bounded_float", "bounded_int",
           "is_subnormal", "deprecated_alias", "warn_deprecated"]


def warn_deprecated(old: str, new: str, *, stacklevel: int | None = None) -> None:
    """A :class:`~ilc_analysis.exceptions.CtilcDeprecationWarning` saying that ``old`` is now ``new``.

    Attributed to the first caller outside the toolkit's packages (``stacklevel`` None), so that Python's
    default filters show it in a user's script (a DeprecationWarning is shown where ``__main__`` triggers it)."""
    if stacklevel is None:
        import sys
        from pathlib import Path

        ours = (str(Path(__file__).resolve().parent), str(Path(__file__).resolve().parents[1] / "ctilc_runtime"))
        frame, stacklevel = sys._getframe(1), 2                # noqa: SLF001 - the caller's frame
        while frame is not None and frame.f_code.co_filename.startswith(ours):
            frame, stacklevel = frame.f_back, stacklevel + 1
    warnings.warn(f"{old} is deprecated; use {new}", CtilcDeprecationWarning, stacklevel=stacklevel)


def deprecated_alias(old: str, new: str) -> property:
    """A read-only property ``old`` returning attribute ``new``, with a :class:`DeprecationWarning`."""

    def get(self: Any) -> Any:
        warn_deprecated(f"{type(self).__name__}.{old}", f".{new}")
        return getattr(self, new)

    return property(get, doc=f"Deprecated alias of :attr:`{new}` (kept so that older scripts run).")


def is_subnormal(x: float) -> bool:
    """True for a nonzero float below the smallest normal double (2.2e-308): all precision is lost there."""
    return x != 0.0 and abs(x) < sys.float_info.min


def _describe(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def as_float(name: str, value: Any, *, finite: bool = True) -> float:
    """Return ``value`` as a float or raise naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (numbers.Real, np.floating, np.integer)):
        if isinstance(value, str):
            try:
                value = float(value)
            except ValueError:
                raise InvalidType(f"{name}: expected a real number, got {_describe(value)}") from None
        else:
            raise InvalidType(f"{name}: expected a real number, got {type(value).__name__} {_describe(value)}")
    out = float(value)
    if finite and not math.isfinite(out):
        raise InvalidParameter(f"{name}: expected a finite number, got {out}")
    if is_subnormal(out):
        raise InvalidParameter(f"{name}: expected 0 or a normal number (|x| >= {sys.float_info.min:.3g}), "
                               f"got the subnormal {out:g}")
    return out


def bounded_float(name: str, value: Any, low: float, high: float, *, unit: str = "") -> float:
    """Return ``value`` as a float in ``[low, high]`` or raise naming ``name``.

    The bounds are the stated domain of ``name`` (see :mod:`ilc_analysis.limits`).
    """
    out = as_float(name, value)
    if not low <= out <= high:
        u = f" {unit}" if unit else ""
        raise InvalidParameter(f"{name}: expected a value in [{low:g}, {high:g}]{u}, got {out:g}")
    return out


def bounded_int(name: str, value: Any, low: int, high: int) -> int:
    """Return ``value`` as an int in ``[low, high]`` or raise naming ``name``."""
    out = _as_int(name, value)
    if not low <= out <= high:
        raise InvalidParameter(f"{name}: expected an integer in [{low}, {high}], got {_describe(out)}")
    return out


def positive_float(name: str, value: Any) -> float:
    """Return ``value`` as a finite float > 0 or raise naming ``name``."""
    out = as_float(name, value)
    if not out > 0.0:
        raise InvalidParameter(f"{name}: expected a finite number > 0, got {out:g}")
    return out


def positive_int(name: str, value: Any) -> int:
    """Return ``value`` as an int >= 1 or raise naming ``name``."""
    out = _as_int(name, value)
    if out < 1:
        raise InvalidParameter(f"{name}: expected an integer >= 1, got {out}")
    return out


def nonneg_int(name: str, value: Any) -> int:
    """Return ``value`` as an int >= 0 or raise naming ``name``."""
    out = _as_int(name, value)
    if out < 0:
        raise InvalidParameter(f"{name}: expected an integer >= 0, got {out}")
    return out


def _as_int(name: str, value: Any) -> int:
    if isinstance(value, bool):
        raise InvalidType(f"{name}: expected an integer, got bool {value!r}")
    if isinstance(value, (numbers.Integral, np.integer)):
        return int(value)
    if isinstance(value, str):
        try:
            return int(value)
        except ValueError:
            raise InvalidType(f"{name}: expected an integer, got {_describe(value)}") from None
    if isinstance(value, (float, np.floating)) and float(value).is_integer():
        return int(value)
    raise InvalidType(f"{name}: expected an integer, got {type(value).__name__} {_describe(value)}")


def as_float_array(name: str, value: Any, *, positive: bool = False) -> np.ndarray:
    """Return ``value`` as a finite float64 array (optionally all > 0)."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidType(f"{name}: expected an array of real numbers, got {_describe(value)}") from None
    if not np.all(np.isfinite(arr)):
        raise InvalidParameter(f"{name}: expected finite values, got a non-finite entry")
    if positive and not np.all(arr > 0):
        bad = arr[~(arr > 0)].flat[0]
        raise InvalidParameter(f"{name}: expected values > 0, got {bad:g}")
    return arr
