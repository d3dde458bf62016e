"""A self-contained HTML page from the report: figures as PNG data URIs, MathML equations, no external assets.

The page opens with the findings (:mod:`~ctilc_runtime.report.summary`) and
the provenance (:mod:`~ctilc_runtime.report.provenance`), then the sections.
The sections' Markdown is converted by a small converter for the subset the
report uses (headings, tables, lists, display math, paragraphs).  Inline
text is split first into math (``$...$``, ``$$...$$``), code (backticks)
and prose; only prose gets emphasis, so expression text such as ``s**2``
never turns into ``<strong>``.  Each math span becomes a ``<math>`` element
holding the presentation MathML that the proofs printed from the same
sympy expression (the section's ``math`` map, LaTeX -> MathML); browsers
render MathML natively, no script is loaded.  A LaTeX span missing from the
map is shown as ``<math class='unrendered'><mtext>LaTeX</mtext></math>``
(the tests require none in the reference report).
"""

from __future__ import annotations

import base64
import html
import re
from typing import Any, Mapping

__all__ = ["render_html", "markdown_to_html", "inline_to_html"]

HTML_ORDER = ("lemma", "audit", "analysis", "dob", "runs", "laws")
STYLE = """body{font-family:system-ui,sans-serif;max-width:1180px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:.6em 0;font-size:.86em}td,th{border:1px solid #bbb;padding:3px 6px;
vertical-align:top}th{background:#eee}.pass{color:#1a7f37;font-weight:600}.fail{color:#c62828;font-weight:600}
math[display=block]{margin:.4em 0;overflow-x:auto}math{font-size:1.05em}img{max-width:100%;border:1px solid #ddd}
figure{margin:1em 0}figcaption{font-size:.9em;color:#444;max-width:900px}
code{background:#f6f8fa;white-space:pre-wrap}nav a{margin-right:1em}
#findings{border:2px solid #c62828;padding:.2em 1em;margin:1em 0}#findings.ok{border-color:#1a7f37}
#findings li{margin:.15em 0}
#provenance td:first-child{font-weight:600}"""

_SPAN = re.compile(r"\$\$(.+?)\$\$|\$([^$]+)\$|`([^`]+)`")


def _math(latex: str, math: Mapping[str, str], *, block: bool) -> str:
    display = " display='block'" if block else ""
    key = latex.strip()
    if key in math:
        return f"<math{display}>{math[key]}</math>"
    return f"<math{display} class='unrendered'><mtext>{html.escape(key)}</mtext></math>"


def _prose(text: str) -> str:
    out = html.escape(text, quote=False)
    return re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", out)


def inline_to_html(text: str, math: Mapping[str, str] | None = None) -> str:
    """One line of Markdown: math spans to ``<math>``, code spans escaped verbatim, emphasis only in prose."""
    math = math or {}
    out, pos = [], 0
    for m in _SPAN.finditer(text):
        out.append(_prose(text[pos:m.start()]))
        if m.group(1) is not None:
            out.append(_math(m.group(1), math, block=True))
        elif m.group(2) is not None:
            out.append(_math(m.group(2), math, block=False))
        else:
            out.append(f"<code>{html.escape(m.group(3), quote=False)}</code>")
        pos = m.end()
    out.append(_prose(text[pos:]))
    return "".join(out).replace("  \n", "<br>")


def _table(rows: list[str], math: Mapping[str, str]) -> str:
    cells = [[c.strip() for c in re.split(r"(?<!\\)\|", r.strip().strip("|"))] for r in rows]
    body = [c for c in cells[1:] if not all(re.fullmatch(r":?-+:?", x or "-") for x in c)]
    cell = lambda c: inline_to_html(c.replace("\\|", "|"), math)  # noqa: E731
    head = "".join(f"<th>{cell(c)}</th>" for c in cells[0])
    trs = "".join("<tr>" + "".join(f"<td>{cell(c)}</td>" for c in r) + "</tr>" for r in body)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{trs}</tbody></table>"


def markdown_to_html(md: str, math: Mapping[str, str] | None = None) -> str:
    """Convert the report's Markdown subset to HTML (``math``: LaTeX -> presentation MathML)."""
    math = math or {}
    out: list[str] = []
    lines = md.splitlines()
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("|"):
            block = []
            while i < len(lines) and lines[i].startswith("|"):
                block.append(lines[i])
                i += 1
            out.append(_table(block, math))
            continue
        m = re.match(r"(#+)\s+(.*)", line)
        if m:
            level = min(len(m.group(1)) + 1, 6)
            out.append(f"<h{level}>{inline_to_html(m.group(2), math)}</h{level}>")
        elif line.strip().startswith("$$"):
            out.append(f"<p>{inline_to_html(line.strip(), math)}</p>")
        elif re.match(r"\s*(-|\d+\.)\s", line):
            item = re.sub(r"^\s*(-|\d+\.)\s", "", line)
            out.append(f"<ul><li>{inline_to_html(item.rstrip(), math)}</li></ul>")
        elif line.strip():
            out.append(f"<p>{inline_to_html(line, math)}</p>")
        i += 1
    return "\n".join(out)


def _img(name: str, png: bytes, caption: str) -> str:
    data = base64.b64encode(png).decode("ascii")
    text = html.escape(caption or name)
    return (f"<figure id='fig-{html.escape(name.rsplit('.', 1)[0])}'><img alt='{text}' "
            f"src='data:image/png;base64,{data}'><figcaption><b>{html.escape(name)}</b>: {text}</figcaption></figure>")


def _finding_items(lines: list[str]) -> str:
    """The headline lines as a list: audit consequences nested under the audit line, margins one per item."""
    out: list[str] = []
    nested: list[str] = []

    def flush() -> None:
        if nested:
            out[-1] = out[-1].replace("</li>", "<ul>" + "".join(nested) + "</ul></li>")
            nested.clear()

    for line in lines:
        if line.startswith("Audit ") and out:
            key, _, rest = line[len("Audit "):].partition(": ")
            nested.append(f"<li><code>{html.escape(key)}</code>: {html.escape(rest)}</li>")
            continue
        flush()
        head, sep, rest = line.partition(": ")
        if line.startswith("Margins below threshold") and sep and "; " in rest.partition(": ")[2]:
            count, _, items = rest.partition(": ")
            out.append(f"<li>{html.escape(head)}: {html.escape(count)}</li>")
            nested.extend(f"<li>{html.escape(m)}</li>" for m in items.split("; "))
            flush()
        else:
            out.append(f"<li>{html.escape(line)}</li>")
    flush()
    return "<ul>" + "".join(out) + "</ul>"


def _findings(report: Any) -> str:
    s = report.summary()
    rows = "".join(f"<tr><td>{n}</td><td class='{'pass' if ok else 'fail'}'>{'pass' if ok else 'FAIL'}</td></tr>"
                   for n, ok in s["sections"].items())
    rows += "".join(f"<tr><td>{n}</td><td class='fail'>missing</td></tr>" for n in report.missing)
    head = s["headline"]
    cls = "pass" if s["all_verdicts_hold"] else "fail"
    err = f"<p class='fail'>{html.escape(report.error)}</p>" if report.error else ""
    return (f"<section id='findings' class='{'ok' if cls == 'pass' else 'findings'}'>"
            f"<h2 id='summary' class='{cls}'>{html.escape(head[0])}</h2>{_finding_items(head[1:])}{err}"
            f"<table><thead><tr><th>section</th><th>verdict</th></tr></thead><tbody>{rows}</tbody></table></section>")


def _provenance(prov: Mapping[str, Any]) -> str:
    rows = "".join(f"<tr><td>{html.escape(str(k))}</td><td><code>{html.escape(str(v))}</code></td></tr>"
                   for k, v in prov.items())
    return f"<section id='provenance'><h2>Provenance</h2><table><tbody>{rows}</tbody></table></section>"


def _config(config: dict[str, Any]) -> str:
    rows = "".join(f"<tr><td>{html.escape(sec)}.{html.escape(k)}</td><td><code>{html.escape(str(v))}</code></td></tr>"
                   for sec, kv in config.items() for k, v in kv.items())
    return f"<section id='config'><h2>Configuration used</h2><table><tbody>{rows}</tbody></table></section>"


def render_html(report: Any) -> str:
    """The report as one HTML document (no external references): findings, provenance, then the sections."""
    from ctilc_runtime.report.captions import caption

    present = [n for n in HTML_ORDER if n in report.sections]
    nav = "".join(f"<a href='#{n}'>{n}</a>" for n in ["findings", "provenance", *present, "config"])
    parts = ["<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>ctilc reference report</title>",
             f"<style>{STYLE}</style></head><body><h1>ctilc reference report</h1><nav>{nav}</nav>",
             _findings(report), _provenance(report.provenance)]
    for name in present:
        sec = report.sections[name]
        parts.append(f"<section id='{name}'>{markdown_to_html(sec.markdown, sec.math)}")
        parts.extend(_img(fig, png, caption(fig)) for fig, png in sorted(sec.figures.items()))
        parts.append("</section>")
    parts.append(_config(report.config))
    parts.append("</body></html>\n")
    return "\n".join(parts)
