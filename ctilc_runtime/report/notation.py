"""The report's mathematics in prose: one LaTeX source, three renderings (Markdown, MathML, plain text).

The report's own sentences write mathematics as ``$...$`` spans of a small
LaTeX subset (:func:`latex_to_mathml`, :func:`latex_to_text`): letters,
digits, operators, ``_`` and ``^`` scripts, ``\\|`` norms, ``\\bar{}`` and
``\\tilde{}``, ``\\sqrt{}``, Greek letters and a few symbols.  report.md keeps
the LaTeX, report.html gets presentation MathML, report.json plain Unicode
(``‖Q(1 − zLP)‖∞``).

Text the report quotes from other modules spells mathematics in ASCII
(``||Q(1 - zLP)||_inf``, ``Gr_bar``, ``W = M^-1 M0``); :func:`ascii_to_markup`
turns the phrases of :data:`ASCII_PHRASES` in prose into ``$...$`` spans
(code and math spans are left alone) and ``>=`` / ``<=`` into ``≥`` / ``≤``.
tests/test_report_rendering.py checks that no ASCII mathematics is left in
the prose of the generated report.
"""

from __future__ import annotations

import html
import re
from typing import Any, Iterator

__all__ = ["latex_to_mathml", "latex_to_text", "ascii_to_markup", "markdown_with_math", "markup_to_text", "math_spans", "mathml_map",
           "ASCII_PHRASES", "UnsupportedLatex"]


class UnsupportedLatex(ValueError):
    """A LaTeX span outside the subset this module renders."""


#: Commands of the subset: (MathML element, its text, plain-text rendering).
_SYMBOLS = {"infty": ("mi", "∞", "∞"), "alpha": ("mi", "α", "α"), "beta": ("mi", "β", "β"),
            "sigma": ("mi", "σ", "σ"), "omega": ("mi", "ω", "ω"), "rho": ("mi", "ρ", "ρ"), "zeta": ("mi", "ζ", "ζ"),
            "varepsilon": ("mi", "ε", "ε"), "gamma": ("mi", "γ", "γ"), "ge": ("mo", "≥", "≥"), "le": ("mo", "≤", "≤"),
            "ldots": ("mo", "…", "…"), "cdot": ("mo", "·", "·"), "to": ("mo", "→", "→"), "times": ("mo", "×", "×"),
            "approx": ("mo", "≈", "≈"), "int": ("mo", "∫", "∫"), "xi": ("mi", "ξ", "ξ"), "in": ("mo", "∈", "∈"), "max": ("mi", "max", "max"),
            "min": ("mi", "min", "min"), "|": ("mo", "‖", "‖"), "Vert": ("mo", "‖", "‖"), "vert": ("mo", "|", "|"), ",": ("mspace", "", ""), "quad": ("mspace", "", " ")}
_ACCENT = {"bar": ("&#x2015;", "\u0304"), "tilde": ("~", "\u0303"), "ddot": ("&#xA8;", "\u0308")}
_SUP = str.maketrans("0123456789-+ij", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻⁺ⁱʲ")
_SUB = str.maketrans("0123456789", "₀₁₂₃₄₅₆₇₈₉")
_OPS = set("+-=<>()[]/,.:;|'!*")
#: A control word; the norm fence ``\\Vert`` also swallows the spaces after it (``\\Vert Q`` reads ``‖Q``).
_TOKEN = re.compile(r"\\(Vert|\|)\s*|\\([A-Za-z]+|,)|([A-Za-z])|([0-9]+(?:\.[0-9]+)?)|(\s+)|([{}_^])|(.)")


def _strip_marks(text: str) -> str:
    """``text`` without combining marks (one letter with an accent counts as one character)."""
    import unicodedata

    return "".join(c for c in text if not unicodedata.combining(c))


def _tokens(latex: str) -> list[tuple[str, str]]:
    out = []
    for m in _TOKEN.finditer(latex):
        fence, cmd, letter, number, space, brace, other = m.groups()
        cmd = fence if fence is not None else cmd
        out.append(("cmd", cmd) if cmd is not None else ("mi", letter) if letter is not None else
                   ("mn", number) if number is not None else ("space", space) if space is not None else
                   ("brace", brace) if brace is not None else ("mo", other))
    return out


class _Parser:
    """Recursive descent over the subset: items with optional scripts; groups in braces."""

    def __init__(self, latex: str) -> None:
        self.toks, self.i, self.src = _tokens(latex), 0, latex

    def _peek(self) -> tuple[str, str] | None:
        return self.toks[self.i] if self.i < len(self.toks) else None

    def _fail(self, why: str) -> UnsupportedLatex:
        return UnsupportedLatex(f"latex: {why} in {self.src!r}")

    def group(self) -> tuple[str, str]:
        """One script or argument: a braced group or a single item (MathML, text)."""
        while self._peek() is not None and self._peek()[0] == "space":
            self.i += 1
        tok = self._peek()
        if tok is None:
            raise self._fail("missing argument")
        if tok == ("brace", "{"):
            self.i += 1
            ml, txt = self.sequence(until="}")
            self.i += 1
            return f"<mrow>{ml}</mrow>", txt
        return self.atom()

    def atom(self) -> tuple[str, str]:
        kind, val = self.toks[self.i]
        self.i += 1
        if kind == "mi":
            return f"<mi>{val}</mi>", val
        if kind == "mn":
            return f"<mn>{val}</mn>", val
        if kind == "mo":
            if val not in _OPS:
                raise self._fail(f"character {val!r}")
            shown = {"-": "−", "*": "·"}.get(val, val)
            return f"<mo>{html.escape(shown, quote=False)}</mo>", shown
        if kind == "cmd":
            return self._command(val)
        raise self._fail(f"unexpected {val!r}")

    def _command(self, name: str) -> tuple[str, str]:
        if name in _ACCENT:
            base_ml, base_txt = self.group()
            mark, combining = _ACCENT[name]
            if name == "bar":                    # the report's one overbar (proofs.mathml.overbar)
                from proofs.mathml import overbar

                return overbar(base_ml), (base_txt + combining if len(_strip_marks(base_txt)) == 1
                                          else f"{name}({base_txt})")
            return (f"<mover accent='true'>{base_ml}<mo>{mark}</mo></mover>",
                    base_txt + combining if len(_strip_marks(base_txt)) == 1 else f"{name}({base_txt})")
        if name == "sqrt":
            ml, txt = self.group()
            return f"<msqrt>{ml}</msqrt>", "√" + (txt if len(txt) == 1 else f"({txt})")
        if name == "mathrm":
            ml, txt = self.group()
            return f"<mi mathvariant='normal'>{html.escape(txt)}</mi>", txt
        if name not in _SYMBOLS:
            raise self._fail(f"command \\{name}")
        tag, shown, txt = _SYMBOLS[name]
        if tag == "mspace":
            return "<mspace width='0.2em'/>", txt
        variant = " mathvariant='normal'" if len(shown) > 1 and tag == "mi" else ""
        return f"<{tag}{variant}>{shown}</{tag}>", txt

    def sequence(self, until: str | None = None) -> tuple[str, str]:
        ml, txt = [], []
        while self._peek() is not None and self._peek() != ("brace", until):
            kind, val = self._peek()
            if kind == "space":
                self.i += 1
                txt.append(" ")
                continue
            if kind == "brace" and val in "_^":
                raise self._fail(f"script {val!r} without a base")
            base_ml, base_txt = self.group()
            sub = sup = None
            while self._peek() is not None and self._peek()[0] == "brace" and self._peek()[1] in "_^":
                which = self._peek()[1]
                self.i += 1
                if which == "_":
                    sub = self.group()
                else:
                    sup = self.group()
            ml.append(_scripted(base_ml, sub, sup))
            txt.append(base_txt + _script_text(sub, _SUB, "_") + _script_text(sup, _SUP, "^"))
        if until is not None and self._peek() is None:
            raise self._fail("unbalanced braces")
        return "".join(ml), "".join(txt)


def _scripted(base: str, sub: tuple[str, str] | None, sup: tuple[str, str] | None) -> str:
    if sub and sup:
        return f"<msubsup>{base}{sub[0]}{sup[0]}</msubsup>"
    if sub:
        return f"<msub>{base}{sub[0]}</msub>"
    if sup:
        return f"<msup>{base}{sup[0]}</msup>"
    return base


def _script_text(script: tuple[str, str] | None, table: dict, mark: str) -> str:
    if script is None:
        return ""
    txt = script[1].replace("−", "-")
    mapped = txt.translate(table)
    if all(ord(c) > 127 for c in mapped):
        return mapped
    return f"{mark}{txt}" if len(txt) == 1 or txt.isalnum() else f"{mark}({txt})"


def latex_to_mathml(latex: str) -> str:
    """Presentation MathML (the content of ``<math>``) of a LaTeX span of the subset.

    Raises
    ------
    UnsupportedLatex
        For a command or character outside the subset.

    Examples
    --------
    >>> latex_to_mathml(r"\\bar G_r")
    '<mrow><msub><mover><mi>G</mi><mo>&#x2015;</mo></mover><mi>r</mi></msub></mrow>'
    """
    return "<mrow>" + _Parser(latex).sequence()[0] + "</mrow>"


def latex_to_text(latex: str) -> str:
    """The span as plain Unicode text (``\\Vert Q(1 - zLP)\\Vert_\\infty`` -> ``‖Q(1 − zLP)‖∞``).

    Examples
    --------
    >>> latex_to_text(r"\\Vert Q(I - zLP_W)\\Vert_\\infty")
    '‖Q(I − zLP_W)‖∞'
    """
    return _Parser(latex).sequence()[1]


_SPAN = re.compile(r"\$\$(.+?)\$\$|\$([^$]+)\$|`([^`]+)`")


def math_spans(markup: str) -> Iterator[str]:
    """The LaTeX of every ``$...$`` / ``$$...$$`` span of ``markup`` (code spans skipped)."""
    for m in _SPAN.finditer(markup):
        if m.group(3) is None:
            yield (m.group(1) or m.group(2)).strip()


def mathml_map(markup: str) -> dict[str, str]:
    """``{LaTeX: MathML}`` of the spans of ``markup`` this module renders (others are left to the caller)."""
    out = {}
    for latex in math_spans(markup):
        try:
            out[latex] = latex_to_mathml(latex)
        except UnsupportedLatex:
            continue
    return out


def markup_to_text(markup: str) -> str:
    """Plain text of a line: every ``$...$`` span replaced by its Unicode rendering (code spans kept)."""
    def one(m: re.Match[str]) -> str:
        if m.group(3) is not None:
            return m.group(0)
        latex = (m.group(1) or m.group(2)).strip()
        try:
            return latex_to_text(latex)
        except UnsupportedLatex:
            return latex
    return _SPAN.sub(one, markup)


def _bar_norm(m: re.Match[str]) -> str:
    return r"\Vert Q(1 - zL\bar G" + ("_r" if m.group(1) == "Gr" else "") + r")\Vert_\infty"


def _bar_inverse(m: re.Match[str]) -> str:
    return r"(z \bar G" + ("_r" if m.group(1) == "Gr" else "") + ")^{-1}"


#: ASCII spellings in prose (regular expressions, tried in order) and their LaTeX (``\1`` is the first group;
#: a callable gets the match).
ASCII_PHRASES: tuple[tuple[str, Any], ...] = (
    (r"\|\|Q ?\(1 ([-+]) z ?L ?P\)\|\|(?:_inf)?", r"\Vert Q(1 \1 zLP)\Vert_\infty"),
    (r"\|\|Q ?\(I - z ?L ?P_W\)\|\|(?:_inf)?", r"\Vert Q(I - zLP_W)\Vert_\infty"),
    (r"\|\|Q ?\(1 - z ?L ?(G|Gr)_bar\)\|\|(?:_inf)?", _bar_norm),
    (r"\|\|E\^j\|\|(?:_inf)?", r"\Vert E^j\Vert_\infty"),
    (r"\|\|E\^(\d)\|\|(?:_inf)?", r"\Vert E^\1\Vert_\infty"),
    (r"\|\|E\|\|(?:_inf)?", r"\Vert E\Vert_\infty"),
    (r"\|\|\(zP\)\^-1\|\|(?:_inf)?", r"\Vert (zP)^{-1}\Vert_\infty"),
    (r"\|\|P_nom\|\|_inf\^2", r"\Vert P_{nom}\Vert_\infty^2"),
    (r"\|\|e2 - e1\|\| / \|\|e1 - e0\|\|", r"\Vert e^2 - e^1\Vert  / \Vert e^1 - e^0\Vert "),
    (r"\(z\^m P_nom\)\^-1", r"(z^m P_{nom})^{-1}"),
    (r"\bP_nom\(1\)", r"P_{nom}(1)"),
    (r"\bL = \(zP\)\^-1", r"L = (zP)^{-1}"),
    (r"\bL = \(z P_nom\)\^-1", r"L = (z P_{nom})^{-1}"),
    (r"\bgamma_p, gamma_d\b", r"\gamma_p, \gamma_d"),
    (r"\bgamma = ", r"\gamma ="),
    (r"\bbeta = ", r"\beta ="),
    (r"\bw_e = 1, w_v = 0, w_dv = ", r"w_e = 1, w_v = 0, w_{dv} ="),
    (r"\(z (G|Gr)_bar\)\^-1", _bar_inverse),
    (r"\b1/\(M\^-1 M0\)_ii\b", r"1/(M^{-1} M_0)_{ii}"),
    (r"\bW = M\^-1 M0\b", r"W = M^{-1} M_0"),
    (r"\bM\^-1 M0\b", r"M^{-1} M_0"),
    (r"\balpha_i = 1/W_ii\(q_d\(0\)\)", r"\alpha_i = 1/W_{ii}(q_d(0))"),
    (r"\bsigma_max\((M_[ev])\)", r"\sigma_{\max}(\1)"),
    (r"\bRMS\(e\^0\.\.e\^5\)", r"\mathrm{RMS}(e^0 \ldots e^5)"),
    (r"\|e_inf / d'\|", r"\vert e_\infty / d'\vert"),
    (r"\bH-inf\b", r"H_\infty"),
    (r"\bGr_bar\b", r"\bar G_r"),
    (r"\bG_bar\b", r"\bar G"),
    (r"\bq~''", r"\ddot{\tilde q}"),
    (r"(?<![\w`])q~(?![\w'])", r"\tilde q"),
    (r"\bkd = 2 sqrt\(kp\)", r"k_d = 2 \sqrt{k_p}"),
    (r"\br = -sqrt\(k_p\)", r"r = -\sqrt{k_p}"),
    (r"\bx = sqrt\(kp\) T\b", r"x = \sqrt{k_p} T"),
    (r"\bQ s\^2/\(1-Q\)", r"Q s^2/(1 - Q)"),
    (r"\bQ s/\(1-Q\)", r"Q s/(1 - Q)"),
    (r"\bQ/\(1-Q\)", r"Q/(1 - Q)"),
    (r"\bwc\^2", r"\omega_c^2"),
    (r"\b1/s\^2", r"1/s^2"),
    (r"\brel\.deg Q >= (\d)", r"\mathrm{rel.deg}\, Q \ge \1"),
    (r"\(T\*sqrt\(k_p\) \+ 2\)\*exp\(-T\*sqrt\(k_p\)\)/2", r"(T \sqrt{k_p} + 2)\, e^{-T \sqrt{k_p}}/2"),
    (r"\bz0\(x\) = \(x \+ 2\)\*exp\(-x\)/2", r"z_0(x) = (x + 2)\, e^{-x}/2"),
    (r"\bd/dx = \(-x - 1\)\*exp\(-x\)/2", r"dz_0/dx = (-x - 1)\, e^{-x}/2"),
    (r"\bf\(0\) - f\(x\) = int_0\^x -f'\(xi\) dxi", r"f(0) - f(x) = \int_0^x -f'(\xi)\, d\xi"),
    (r"\bZ\{n\^j a\^n\} = \(-z d/dz\)\^j z/\(z-a\)", r"\mathrm{Z}[n^j a^n] = (-z\, d/dz)^j z/(z - a)"),
    (r"\bz0(?=\W|$)", r"z_0"),
    (r"\bkp\b", r"k_p"),
    (r"\bkd\b", r"k_d"),
    (r"\bzeta\b", r"\zeta"),
    (r"\b([A-Za-z])\^(\w)\b", r"\1^\2"),
    (r"\b(\d+(?:\.\d+)?)\^j\b", r"\1^j"),
    (r"\balpha = 1\b", r"\alpha = 1"),
    (r"\balpha\b", r"\alpha"),
)
_COMPILED = [(re.compile(p), latex) for p, latex in ASCII_PHRASES]


def _latex_of(m: re.Match[str], latex: Any) -> str:
    if callable(latex):
        return latex(m)
    return re.sub(r"\\(\d)", lambda g: m.group(int(g.group(1))), latex)


def _convert_prose(text: str) -> str:
    # Each phrase works on the pieces outside $...$ only, so what an earlier phrase produced stays intact.
    for pattern, latex in _COMPILED:
        parts = re.split(r"(\$[^$]*\$)", text)
        for k in range(0, len(parts), 2):
            parts[k] = pattern.sub(lambda m, lt=latex: "$" + _latex_of(m, lt) + "$", parts[k])
        text = "".join(parts)
    return text.replace(">=", "≥").replace("<=", "≤")


def ascii_to_markup(text: str) -> str:
    """Prose with the :data:`ASCII_PHRASES` as ``$...$`` spans; code and math spans are left alone.

    Examples
    --------
    >>> ascii_to_markup("the printed law: ||Q(1 + zLP)||_inf = 2, `G_bar` and Gr_bar")
    'the printed law: $\\\\Vert Q(1 + zLP)\\\\Vert_\\\\infty$ = 2, `G_bar` and $\\\\bar G_r$'
    """
    out, pos = [], 0
    for m in _SPAN.finditer(text):
        out.append(_convert_prose(text[pos:m.start()]))
        out.append(m.group(0))
        pos = m.end()
    out.append(_convert_prose(text[pos:]))
    return "".join(out)


def _cells(row: str) -> list[str]:
    """The cells of a Markdown table row (split on unescaped pipes)."""
    return [c.strip() for c in re.split(r"(?<!\\)\|", row.strip().strip("|"))]


def markdown_with_math(md: str) -> str:
    """A Markdown document with :func:`ascii_to_markup` applied to its prose, table cells included.

    Table cells are converted one by one (escaped pipes read as ``|`` first and escaped again after), so a
    norm ``\\|\\|E\\|\\|_inf`` in a cell becomes ``$\\Vert E\\Vert_\\infty$`` and no pipe of the mathematics
    splits the row; separator rows, display math and code spans are left alone.
    """
    out = []
    for line in md.splitlines():
        if line.startswith("|") and not re.fullmatch(r"\|(\s*:?-+:?\s*\|)+\s*", line):
            cells = [ascii_to_markup(c.replace("\\|", "|")) for c in _cells(line)]
            out.append("| " + " | ".join(_escape_pipes(c) for c in cells) + " |")
        elif line.strip().startswith("$$"):
            out.append(line)
        else:
            out.append(ascii_to_markup(line))
    return "\n".join(out) + ("\n" if md.endswith("\n") else "")


def _escape_pipes(cell: str) -> str:
    return re.sub(r"(?<!\\)\|", r"\\|", cell)
