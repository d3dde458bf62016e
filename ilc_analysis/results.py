"""What every result object of the analysis shares: a short ``repr``, a one-screen HTML summary.

Results are frozen dataclasses that carry arrays (poles, spectra, grids); the
dataclass ``repr`` would print them whole.  :class:`ShortRepr` replaces it by
one line that shows scalars, verdicts and the *shape* of arrays, and gives
notebooks a small table (``_repr_html_``).  Use it as a base class together
with ``@dataclass(frozen=True, repr=False)``; a class may override
:meth:`ShortRepr._summary_items` to choose what is shown.
"""

from __future__ import annotations

import dataclasses
import html
import math
from typing import Any, Iterable

import numpy as np

__all__ = ["ShortRepr", "short_value", "MAX_REPR_CHARS", "count_word", "joints_phrase"]

_WORDS = ("zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten", "eleven", "twelve")


def count_word(n: int) -> str:
    """``n`` in words up to twelve (the most joints an arm may have), else in digits.

    Examples
    --------
    >>> count_word(6), count_word(13)
    ('six', '13')
    """
    return _WORDS[n] if 0 <= n < len(_WORDS) else str(n)


def joints_phrase(n: int) -> str:
    """``"all six joints"`` for the arm's ``n`` joints (``"the one joint"`` for a 1-joint arm).

    Examples
    --------
    >>> joints_phrase(7), joints_phrase(1)
    ('all seven joints', 'the one joint')
    """
    return "the one joint" if n == 1 else f"all {count_word(n)} joints"

#: Longest ``repr`` of a result object (characters); longer ones are cut with "...".
MAX_REPR_CHARS = 300


def short_value(value: Any, *, depth: int = 0) -> str:
    """A short text of ``value``: scalars as themselves, arrays by shape, nested results by their class."""
    if isinstance(value, (bool, np.bool_)):
        return str(bool(value))
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        x = float(value)
        return f"{x:.6g}" if math.isfinite(x) else str(x)
    if isinstance(value, complex):
        return f"{value:.4g}"
    if isinstance(value, str):
        return repr(value if len(value) <= 60 else value[:57] + "...")
    if isinstance(value, np.ndarray):
        if value.size <= 4 and value.ndim <= 1:
            return "[" + ", ".join(short_value(v, depth=depth + 1) for v in value.tolist()) + "]"
        return f"<array {value.shape} {value.dtype}>"
    if isinstance(value, (tuple, list)):
        if len(value) <= 4 and all(isinstance(v, (bool, int, float, str, np.number)) for v in value):
            inner = ", ".join(short_value(v, depth=depth + 1) for v in value)
            return f"({inner})" if isinstance(value, tuple) else f"[{inner}]"
        return f"<{len(value)} items>"
    if isinstance(value, dict):
        return "{" + ", ".join(str(k) for k in list(value)[:6]) + (", ..." if len(value) > 6 else "") + "}"
    if value is None:
        return "None"
    if dataclasses.is_dataclass(value) and depth == 0:
        fields = [f.name for f in dataclasses.fields(value) if f.repr]
        simple = [getattr(value, n) for n in fields]
        if len(fields) <= 3 and all(isinstance(v, (bool, int, float, str, np.number)) for v in simple):
            return f"{type(value).__name__}(" + ", ".join(f"{n}={short_value(v, depth=1)}"
                                                         for n, v in zip(fields, simple)) + ")"
    if depth == 0 and hasattr(value, "holds") and isinstance(getattr(value, "holds", None), (bool, np.bool_)):
        return f"<{type(value).__name__} holds={bool(value.holds)}>"
    return f"<{type(value).__name__}>"


class ShortRepr:
    """Mixin: a one-line ``repr`` and an HTML table for frozen result dataclasses (see the module docstring)."""

    def _summary_items(self) -> Iterable[tuple[str, Any]]:
        """``(name, value)`` pairs shown by ``repr`` and ``_repr_html_``: the dataclass fields, then ``holds``."""
        names = [f.name for f in dataclasses.fields(self) if f.repr and not f.name.startswith("_")]  # type: ignore[arg-type]
        items = [(n, getattr(self, n)) for n in names]
        if "holds" not in names and isinstance(getattr(type(self), "holds", None), property):
            items.append(("holds", self.holds))  # type: ignore[attr-defined]
        return items

    def __repr__(self) -> str:
        body = ", ".join(f"{k}={short_value(v)}" for k, v in self._summary_items())
        text = f"{type(self).__name__}({body})"
        return text if len(text) <= MAX_REPR_CHARS else text[:MAX_REPR_CHARS - 4] + "...)"

    def _repr_html_(self) -> str:
        rows = "".join(f"<tr><th style='text-align:left'>{html.escape(str(k))}</th>"
                       f"<td>{html.escape(short_value(v))}</td></tr>" for k, v in self._summary_items())
        return f"<table><caption>{html.escape(type(self).__name__)}</caption>{rows}</table>"
