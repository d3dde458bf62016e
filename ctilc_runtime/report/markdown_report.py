"""report.md: the verdict box, the key figures, the sections with their figures, the provenance.

The same content as report.html (:mod:`~ctilc_runtime.report.html`), linear
(Markdown has no folding): the title names the arm and the configuration,
then the verdict in three lines, the three blocks (the paper's claims, the
toolkit's stricter checks, the simulation), the joint x check matrix, the
key figures (``![...](figures/NAME.png)`` with their captions), every section
followed by its other figures, and the provenance.  Mathematics is ``$...$``
LaTeX throughout: the sections' ASCII spellings are converted by
:func:`ctilc_runtime.report.notation.markdown_with_math`.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

from ctilc_runtime.report.captions import KEY_FIGURES, caption
from ctilc_runtime.report.notation import markdown_with_math

__all__ = ["report_markdown", "section_markdown", "verdict_markdown", "matrix_rows", "mark", "BLOCK_TITLES",
           "figure_owner"]

#: The three blocks of the verdict box, in order, with their headings.
BLOCK_TITLES = (("paper", "The paper's claims checked"), ("stricter", "The toolkit's stricter checks"),
                ("simulation", "Simulation"))


def mark(holds: bool | None) -> str:
    """✓ for a verdict that holds, ✗ for one that fails, · for a figure that is reported, not decided."""
    return "✓" if holds is True else "✗" if holds is False else "·"


def section_markdown(report: Any, name: str) -> str:
    """The section's Markdown with its ASCII mathematics as ``$...$`` spans."""
    return markdown_with_math(report.sections[name].markdown)


def _items(items: Sequence[Mapping[str, Any]], depth: int = 0) -> list[str]:
    out = []
    for it in items:
        out.append(f"{'  ' * depth}- {mark(it.get('holds'))} {it['text']}")
        out += _items(it.get("items", []), depth + 1)
    return out


def matrix_rows(matrix: Mapping[str, Any]) -> tuple[list[str], list[list[str]]]:
    """(headers, rows of cells) of the joint x check matrix (a cell: mark and value)."""
    cols = matrix.get("columns", [])
    headers = ["joint"] + [c["header"] for c in cols]
    rows = []
    for r in matrix.get("rows", []):
        cells = [str(r["joint"])]
        for c in cols:
            cell = r["cells"].get(c["id"], {"holds": None, "value": "n/a"})
            cells.append(f"{mark(cell.get('holds'))} {cell.get('value', '')}".strip())
        rows.append(cells)
    return headers, rows


def verdict_markdown(s: Mapping[str, Any]) -> list[str]:
    """The verdict box as Markdown lines (``s``: the summary with markup texts)."""
    lines = [f"**{s['headline'][0]}**", ""]
    lines += [f"- {mark(v.get('holds'))} {v['text']}" for v in s.get("verdict", [])]
    for key, title in BLOCK_TITLES:
        items = (s.get("blocks") or {}).get(key, [])
        if items:
            lines += ["", f"### {title}", ""] + _items(items)
    headers, rows = matrix_rows(s.get("matrix") or {})
    if rows:
        groups = {}
        for c in (s.get("matrix") or {}).get("columns", []):
            groups.setdefault(c["block"], []).append(c["header"])
        named = dict(BLOCK_TITLES)
        lines += ["", "### Verdicts per joint", "",
                  "Columns: " + "; ".join(f"{', '.join(h)} ({named.get(b, b).lower()})" for b, h in groups.items())
                  + ". ✓ holds, ✗ fails, · not a verdict.", "",
                  "| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
        lines += ["| " + " | ".join(r) + " |" for r in rows]
    return lines


def figure_owner(report: Any) -> dict[str, str]:
    """{figure file name: the section that made it}, in section order."""
    return {fig: name for name, sec in report.sections.items() for fig in sorted(sec.figures)}


def _figure_md(name: str) -> list[str]:
    return [f"![{name}](figures/{name})", "", f"*{name}*: {caption(name)}", ""]


def report_markdown(report: Any) -> str:
    """The whole report as Markdown (module docstring)."""
    s = report.summary(markup=True)
    lines = [f"# {s.get('title') or 'ctilc report'}", "",
             "ctilc report: the verdicts of the toolkit on this arm and configuration (computed torque, "
             "disturbance observer, PD feedback, iterative learning control), then the figures, the sections "
             "and the provenance.", ""]
    lines += verdict_markdown(s)
    owners = figure_owner(report)
    key = [f for f in KEY_FIGURES if f in owners]
    if key:
        lines += ["", "## Figures", ""]
        for name in key:
            lines += _figure_md(name)
    for name in report.present_sections:
        lines += ["", section_markdown(report, name)]
        for fig in sorted(report.sections[name].figures):
            if fig not in key:
                lines += _figure_md(fig)
    lines += ["", "## Provenance", "", "| item | value |", "|---|---|"]
    lines += [f"| {k} | `{v}` |" for k, v in report.provenance.items()]
    return "\n".join(lines).rstrip("\n") + "\n"
