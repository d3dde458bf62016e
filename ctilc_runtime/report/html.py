"""A self-contained HTML page from the report: figures as PNG data URIs, no external assets.

The sections' Markdown is converted by a small converter for the subset the
report uses (headings, tables, lists, display math, paragraphs); math is shown
as its LaTeX source, since no script may be loaded.
"""

from __future__ import annotations

import base64
import html
import re
from typing import Any

__all__ = ["render_html", "markdown_to_html"]

HTML_ORDER = ("lemma", "audit", "analysis", "dob", "runs")
STYLE = """body{font-family:system-ui,sans-serif;max-width:1180px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:.6em 0;font-size:.86em}td,th{border:1px solid #bbb;padding:3px 6px;
vertical-align:top}th{background:#eee}.pass{color:#1a7f37;font-weight:600}.fail{color:#c62828;font-weight:600}
pre.math{background:#f6f8fa;padding:.4em;overflow-x:auto}img{max-width:100%;border:1px solid #ddd;margin:.5em 0}
code{background:#f6f8fa}nav a{margin-right:1em}"""


def _inline(text: str) -> str:
    out = html.escape(text)
    out = re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", out)
    out = re.sub(r"`([^`]+)`", r"<code>\1</code>", out)
    out = re.sub(r"\$([^$]+)\$", r"<code>\1</code>", out)
    return out


def _table(rows: list[str]) -> str:
    cells = [[c.strip() for c in re.split(r"(?<!\\)\|", r.strip().strip("|"))] for r in rows]
    body = [c for c in cells[1:] if not all(re.fullmatch(r":?-+:?", x or "-") for x in c)]
    head = "".join(f"<th>{_inline(c.replace(chr(92) + '|', '|'))}</th>" for c in cells[0])
    trs = "".join("<tr>" + "".join(f"<td>{_inline(c.replace(chr(92) + '|', '|'))}</td>" for c in r) + "</tr>"
                  for r in body)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{trs}</tbody></table>"


def markdown_to_html(md: str) -> str:
    """Convert the report's Markdown subset to HTML."""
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
            out.append(_table(block))
            continue
        m = re.match(r"(#+)\s+(.*)", line)
        if m:
            level = min(len(m.group(1)) + 1, 6)
            out.append(f"<h{level}>{_inline(m.group(2))}</h{level}>")
        elif line.strip().startswith("$$"):
            out.append(f"<pre class='math'>{html.escape(line.strip().strip('$').strip())}</pre>")
        elif re.match(r"\s*(-|\d+\.)\s", line):
            item = re.sub(r"^\s*(-|\d+\.)\s", "", line)
            math = re.search(r"\$\$(.+)\$\$", item)
            item = re.sub(r"\s*\$\$.+\$\$", "", item)
            out.append(f"<ul><li>{_inline(item)}" + (f"<pre class='math'>{html.escape(math.group(1).strip())}</pre>"
                                                       if math else "") + "</li></ul>")
        elif line.strip():
            out.append(f"<p>{_inline(line)}</p>")
        i += 1
    return "\n".join(out)


def _img(name: str, png: bytes) -> str:
    data = base64.b64encode(png).decode("ascii")
    return f"<figure><img alt='{html.escape(name)}' src='data:image/png;base64,{data}'><figcaption>{name}</figcaption></figure>"


def _summary(report: Any) -> str:
    s = report.summary()
    rows = "".join(f"<tr><td>{n}</td><td class='{'pass' if ok else 'fail'}'>{'pass' if ok else 'FAIL'}</td></tr>"
                   for n, ok in s["sections"].items())
    rows += "".join(f"<tr><td>{n}</td><td class='fail'>missing</td></tr>" for n in report.missing)
    head = s["headline"]
    cls = "pass" if s["all_verdicts_hold"] else "fail"
    findings = "".join(f"<li>{html.escape(line)}</li>" for line in head[1:])
    err = f"<p class='fail'>{html.escape(report.error)}</p>" if report.error else ""
    return (f"<h2 id='summary' class='{cls}'>{html.escape(head[0])}</h2><ul>{findings}</ul>{err}"
            f"<table><thead><tr><th>section</th><th>verdict</th></tr></thead><tbody>{rows}</tbody></table>")


def _config(config: dict[str, Any]) -> str:
    rows = "".join(f"<tr><td>{html.escape(sec)}.{html.escape(k)}</td><td><code>{html.escape(str(v))}</code></td></tr>"
                   for sec, kv in config.items() for k, v in kv.items())
    return f"<h2 id='config'>Configuration used</h2><table><tbody>{rows}</tbody></table>"


def render_html(report: Any) -> str:
    """The report as one HTML document (no external references)."""
    present = [n for n in HTML_ORDER if n in report.sections]
    nav = "".join(f"<a href='#{n}'>{n}</a>" for n in ["summary", *present, "config"])
    parts = ["<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>ctilc reference report</title>",
             f"<style>{STYLE}</style></head><body><h1>ctilc reference report</h1><nav>{nav}</nav>", _summary(report)]
    for name in present:
        sec = report.sections[name]
        parts.append(f"<section id='{name}'>{markdown_to_html(sec.markdown)}")
        parts.extend(_img(fig, png) for fig, png in sorted(sec.figures.items()))
        parts.append("</section>")
    parts.append(_config(report.config))
    parts.append("</body></html>\n")
    return "\n".join(parts)
