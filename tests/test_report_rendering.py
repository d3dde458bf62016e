"""Rendering of report.md and report.html: rectangular tables, mathematics as math, the overbar, the notation.

The checkers (:func:`ragged_md_tables`, :func:`ragged_html_tables`, :func:`ascii_math_in_prose`) parse the
written text with the standard library (``re``, ``html.parser``), independently of the writers; they run
here on a cheap report (lemma and audit sections) and in tests/test_reproduce.py on the quick reproduce.
"""

from __future__ import annotations

import html.entities
import json
import re
import xml.etree.ElementTree as ET
from html.parser import HTMLParser
from pathlib import Path

import pytest

from ctilc_runtime.report.notation import (ASCII_PHRASES, ascii_to_markup, latex_to_mathml, latex_to_text,
                                           markdown_with_math, markup_to_text, math_spans)

#: ASCII spellings of mathematics that must not be left in prose (outside code and math spans).
ASCII_MATH = (r"\|\|", r"\w_bar\b", r"_inf\b", r"\^-1\b", r"\bsqrt\(", r"\bH-inf\b", r"\bsigma_max\b", r">=", r"<=",
              r"\*exp\(", r"(?<![\w`])q~", r"\bM0\b", r"\b[A-Za-z]\^\w", r"\balpha\b")


def _cells(row: str) -> list[str]:
    return re.split(r"(?<!\\)\|", row.strip().strip("|"))


def ragged_md_tables(md: str) -> list[str]:
    """Header lines of Markdown tables whose rows do not all have the header's number of cells."""
    bad, block = [], []
    for line in md.splitlines() + [""]:
        if line.startswith("|"):
            block.append(line)
            continue
        if block and len({len(_cells(r)) for r in block}) > 1:
            bad.append(block[0][:80])
        block = []
    return bad


class _Tables(HTMLParser):
    """Per table, the width of each row (colspan and rowspan counted)."""

    def __init__(self) -> None:
        super().__init__()
        self.tables: list[list[int]] = []
        self._pending: list[list[int]] = []
        self._row = -1

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "table":
            self.tables.append([])
            self._pending.append([])
            self._row = -1
        elif tag == "tr" and self.tables:
            self._row = len(self.tables[-1])
            self.tables[-1].append(sum(1 for r in self._pending[-1] if r == self._row))
        elif tag in ("td", "th") and self.tables:
            span, rows = int(a.get("colspan", 1)), int(a.get("rowspan", 1))
            self.tables[-1][-1] += span
            self._pending[-1] += [self._row + k for k in range(1, rows) for _ in range(span)]


def ragged_html_tables(text: str) -> list[list[int]]:
    """Row widths of every HTML table whose rows differ in width."""
    p = _Tables()
    p.feed(text)
    return [t for t in p.tables if len(set(t)) > 1]


def ascii_math_in_prose(md: str) -> list[str]:
    """Lines whose prose (code spans, math spans and fenced display math removed) spells mathematics in ASCII."""
    out = []
    for line in md.splitlines():
        prose = re.sub(r"`[^`]*`|\$\$.*?\$\$|\$[^$]*\$", "", line)
        if any(re.search(p, prose) for p in ASCII_MATH):
            out.append(line[:160])
    return out


def _xml(fragment: str) -> ET.Element:
    def named(m: re.Match[str]) -> str:
        name = m.group(1)
        return m.group(0) if name in ("lt", "gt", "amp", "quot", "apos") else html.entities.html5[name + ";"]
    return ET.fromstring(re.sub(r"&([A-Za-z]+);", named, fragment))


# --- the checkers can fail --------------------------------------------------------------------------------------


def test_checkers_catch_the_split_header_and_the_ascii_norm_issue_29_found():
    md = "| law | max ||E||_inf |\n|---|---|\n| p | 0.9 |\n"
    assert ragged_md_tables(md) == ["| law | max ||E||_inf |"]
    assert ragged_html_tables("<table><tr><th>a</th><th>b</th></tr><tr><td>1</td></tr></table>") == [[2, 1]]
    assert ragged_html_tables("<table><tr><th rowspan='2'>j</th><th colspan='2'>g</th></tr>"
                              "<tr><th>a</th><th>b</th></tr><tr><td>1</td><td>2</td><td>3</td></tr></table>") == []
    assert ascii_math_in_prose("Finite zeros of Gr_bar and ||Q(1 - zLP)||_inf") != []
    assert ascii_math_in_prose("`Gr_bar` and $\\bar G_r$") == []


# --- the notation -----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("ascii_text,latex", [
    ("||Q(1 - zLP)||_inf", r"\Vert Q(1 - zLP)\Vert_\infty"),
    ("||Q (I - z L P_W)||_inf", r"\Vert Q(I - zLP_W)\Vert_\infty"),
    ("Gr_bar", r"\bar G_r"),
    ("W = M^-1 M0", r"W = M^{-1} M_0"),
    ("H-inf", r"H_\infty"),
])
def test_ascii_phrases_become_latex(ascii_text, latex):
    assert ascii_to_markup(f"the {ascii_text} here") == f"the ${latex}$ here"


def test_code_and_math_spans_are_left_alone():
    text = "`||E||_inf` and $x^2$ but ||E||_inf"
    assert ascii_to_markup(text) == "`||E||_inf` and $x^2$ but $\\Vert E\\Vert_\\infty$"


def test_every_phrase_renders_as_well_formed_mathml_and_plain_text():
    for pattern, latex in ASCII_PHRASES:
        if callable(latex):
            continue
        filled = re.sub(r"\\(\d)", "x", latex)          # a group stands for a letter
        root = _xml(f"<math>{latex_to_mathml(filled)}</math>")
        assert root.find(".//mi") is not None or root.find(".//mo") is not None, pattern
        assert "\\" not in latex_to_text(filled), (pattern, latex_to_text(filled))


def test_plain_text_of_the_norms():
    assert latex_to_text(r"\Vert Q(1 - zLP)\Vert_\infty") == "‖Q(1 − zLP)‖∞"
    assert markup_to_text(r"worst $\Vert E^j\Vert_\infty$ < 1") == "worst ‖Eʲ‖∞ < 1"


def test_the_overbar_is_a_plain_overscript_chromium_draws():
    # U+2015 as an overscript (no accent): Chromium draws U+203E / U+00AF without a math font as a few faint
    # pixels (tests/browser/check_report.py checks the pixels).
    from proofs.mathml import to_mathml
    import sympy as sp

    for mathml in (latex_to_mathml(r"\bar G"), to_mathml(sp.Symbol("Gbar"))):
        mover = _xml(f"<math>{mathml}</math>").find(".//mover")
        assert mover is not None and "accent" not in mover.attrib
        assert mover[1].tag == "mo" and mover[1].text == "\u2015"


def test_markdown_tables_keep_their_columns_when_a_norm_is_converted():
    md = "| law | max \\|\\|E\\|\\|_inf |\n|---|---|\n| p | \\|\\|Q(1 - zLP)\\|\\|_inf = 0.9 |\n"
    out = markdown_with_math(md)
    assert ragged_md_tables(out) == []
    assert "$\\Vert E\\Vert_\\infty$" in out and "|" not in "".join(math_spans(out))


# --- a cheap report: the lemma and audit sections -------------------------------------------------------------


@pytest.fixture(scope="module")
def page():
    from ctilc_runtime.experiment.runtime_config import load_runtime_config
    from ctilc_runtime.report import build
    from ctilc_runtime.report.html import render_html
    from ctilc_runtime.report.provenance import provenance

    config = load_runtime_config(None, [])
    sections = {"lemma": build._lemma(config), "audit": build._audit(config)}
    report = build.Report(sections, config.to_dict(), ("dob", "analysis", "runs", "laws"), "",
                          provenance(config.to_dict()))
    return render_html(report), build.report_markdown(report)


def test_cheap_report_tables_prose_and_math(page):
    text, md = page
    assert ragged_md_tables(md) == [] and ragged_html_tables(text) == []
    assert ascii_math_in_prose(md) == []
    assert "class='unrendered'" not in text
    body = re.sub(r"<math\b.*?</math>|<code>.*?</code>|<style>.*?</style>", "", text, flags=re.S)
    for pattern in ASCII_MATH[:9]:
        assert not re.search(pattern, re.sub(r"<[^>]+>", "", body)), pattern


# --- the committed reference reports ----------------------------------------------------------------------------

REPORTS = Path(__file__).resolve().parents[1] / "reports"


@pytest.mark.parametrize("arm", ["ra605_paper", "ur5", "panda"])
def test_committed_reports_have_rectangular_tables_and_no_ascii_math(arm):
    md = (REPORTS / arm / "report.md").read_text()
    text = (REPORTS / arm / "report.html").read_text()
    assert ragged_md_tables(md) == [] and ragged_html_tables(text) == []
    assert ascii_math_in_prose(md) == []
    assert "class='unrendered'" not in text
    summary = json.loads((REPORTS / arm / "report.json").read_text())["summary"]
    # The paper's audit is the headline's findings only on the paper's arm; elsewhere one line with a link.
    audit = [i for i in summary["blocks"]["paper"] if "printed equations" in i["text"]]
    assert len(audit) == 1 and audit[0]["link"] == "#audit"
    assert bool(audit[0].get("items")) is (arm == "ra605_paper")
