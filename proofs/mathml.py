"""LaTeX and presentation MathML of the proofs' expressions, from one source.

Each :class:`Formula` carries the LaTeX used by the Markdown report and the
presentation MathML (sympy's printer) used by the HTML report, built from
the same sympy expressions, so the two cannot drift apart.  Nothing here
decides a proof; it only prints.

:func:`parse_expression` reads back the plain sympy strings the audit keeps
(``d*(1 - Q)/s**2 + u/s**2``); text that is not a pure expression gives
``None`` and is shown verbatim (as code), never through Markdown emphasis.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Union

import sympy as sp
from sympy.parsing.sympy_parser import parse_expr, standard_transformations
from sympy.printing.mathml import MathMLPresentationPrinter

__all__ = ["OVERBAR", "overbar", "Formula", "formula", "frac", "raw", "to_mathml", "parse_expression", "math_map"]


@dataclass(frozen=True)
class Formula:
    """One printed formula: its LaTeX and its presentation MathML (the content of ``<math>``)."""

    latex: str
    mathml: str


Part = Union[Formula, sp.Basic, str, int]

#: Operators and spacing the proofs put between expressions: LaTeX, MathML.
_OPS = {"=": ("=", "<mo>=</mo>"), "<": ("<", "<mo>&lt;</mo>"), ">": (">", "<mo>&gt;</mo>"),
        "+": ("+", "<mo>+</mo>"), "-": ("-", "<mo>-</mo>"), ",": (",", "<mo>,</mo>"),
        r",\quad": (r",\quad", "<mo>,</mo><mspace width='1em'/>")}

#: The overbar of G_bar: U+2015 HORIZONTAL BAR as a plain overscript (``<mover>`` without ``accent``).
#: Chromium without a math font draws U+203E OVERLINE and U+00AF MACRON as a bar of a few faint pixels, and
#: an accent U+2015 touching the letter; U+2015 as an overscript is a full-width bar just above it
#: (measured in headless Chromium; tests/browser/check_report.py checks it by pixel).
OVERBAR = "&#x2015;"


def overbar(base: str) -> str:
    """``base`` (MathML) with the bar of G_bar over it (:data:`OVERBAR`)."""
    return f"<mover>{base}<mo>{OVERBAR}</mo></mover>"
#: Symbol-name suffixes printed as accents (sympy's LaTeX printer does the same).
_ACCENTS = {"tilde": "~", "bar": OVERBAR, "hat": "^", "ddot": "&#xA8;", "dot": "&#x2D9;"}


def _accented(match: re.Match[str]) -> str:
    base, accent = match.group(1), match.group(2)
    if accent == "bar":
        return overbar(f"<mi>{base}</mi>")
    return f"<mover accent='true'><mi>{base}</mi><mo>{_ACCENTS[accent]}</mo></mover>"


def to_mathml(expr: sp.Basic) -> str:
    """Presentation MathML of ``expr`` (well-formed XML: ``<`` is escaped, accents rendered)."""
    printer = MathMLPresentationPrinter({"mul_symbol": None})
    text = printer._print(sp.sympify(expr)).toxml()
    return re.sub(r"<mi>([A-Za-z]+?)(tilde|bar|hat|ddot|dot)</mi>", _accented, text)


def raw(latex: str, mathml: str) -> Formula:
    """A hand-written piece (a left-hand side such as ``G(s)``) given in both forms."""
    return Formula(latex, mathml)


def _part(p: Part) -> Formula:
    if isinstance(p, Formula):
        return p
    if isinstance(p, str) and p in _OPS:
        return Formula(*_OPS[p])
    if isinstance(p, str):
        raise ValueError(f"formula part: expected a sympy expression, a Formula or one of {sorted(_OPS)}, got {p!r}")
    expr = sp.sympify(p)
    return Formula(sp.latex(expr), to_mathml(expr))


def formula(*parts: Part) -> Formula:
    """Join expressions and operators (``formula(lhs, "=", expr, "<", 0)``) into one formula."""
    done = [_part(p) for p in parts]
    return Formula(" ".join(f.latex for f in done), "<mrow>" + "".join(f.mathml for f in done) + "</mrow>")


def frac(num: Part, den: Part) -> Formula:
    """``num / den`` as a built-up fraction in both forms."""
    a, b = _part(num), _part(den)
    return Formula(f"\\frac{{{a.latex}}}{{{b.latex}}}", f"<mfrac><mrow>{a.mathml}</mrow><mrow>{b.mathml}</mrow></mfrac>")


def math_map(formulas: list[Formula]) -> dict[str, str]:
    """``{latex: mathml}`` for the HTML writer, which finds each ``$latex$`` of the Markdown in it."""
    return {f.latex: f.mathml for f in formulas}


#: The only functions a plain expression string may call; every other name is a symbol (``Q`` is not sympy's Q).
_FUNCTIONS = {"exp": sp.exp, "sqrt": sp.sqrt}
_EXPRESSION = re.compile(r"[A-Za-z0-9_\s*+\-/().]+")


def parse_expression(text: str) -> sp.Expr | None:
    """The sympy expression a plain sympy string denotes, or ``None`` for prose, relations or lists."""
    if not _EXPRESSION.fullmatch(text) or not re.search(r"[A-Za-z0-9]", text):
        return None
    names = {n: sp.Symbol(n) for n in re.findall(r"[A-Za-z_]\w*", text) if n not in _FUNCTIONS}
    try:
        expr = parse_expr(text, local_dict=names, global_dict={**_FUNCTIONS, "Integer": sp.Integer,
                                                                "Float": sp.Float, "Symbol": sp.Symbol},
                          transformations=standard_transformations)
    except (SyntaxError, TypeError, ValueError, sp.SympifyError, AttributeError):
        return None
    return expr if isinstance(expr, sp.Expr) else None
