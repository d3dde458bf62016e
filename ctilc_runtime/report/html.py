"""A self-contained HTML page from the report: figures as PNG data URIs, MathML equations, no external assets.

The first screen is the verdict box (``#findings``, :mod:`~ctilc_runtime.report.verdict_box`):
the arm and configuration in the title, the verdict in three lines, the three
blocks (the paper's claims, the toolkit's stricter checks, the simulation) and
the joint x check matrix.  Then the key figures
(:data:`~ctilc_runtime.report.captions.KEY_FIGURES`), then every section
folded into a ``<details>`` whose summary line gives its verdict (its tables,
proofs and other figures open on a click), then the provenance and the
configuration, folded too.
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
STYLE = """body{font-family:system-ui,sans-serif;max-width:1180px;margin:1.2em auto;padding:0 1em;color:#222;
line-height:1.35}h1{font-size:1.45em;margin:.2em 0}.lede{color:#555;margin:.2em 0 .6em}
table{border-collapse:collapse;margin:.6em 0;font-size:.86em}td,th{border:1px solid #bbb;padding:3px 6px;
vertical-align:top}th{background:#eee}.pass{color:#1a7f37;font-weight:600}.fail{color:#c62828;font-weight:600}
math[display=block]{margin:.4em 0;overflow-x:auto}math{font-size:1.05em}table math{font-size:1.16em}
img{max-width:100%;border:1px solid #ddd}figure{margin:1em 0}figcaption{font-size:.9em;color:#444;max-width:1000px}
code{background:#f6f8fa;white-space:pre-wrap}nav a{margin-right:1em}
#findings{border:2px solid #c62828;padding:.3em 1em .6em;margin:.8em 0}#findings.ok{border-color:#1a7f37}
#findings h2{margin:.3em 0}ul.verdict{list-style:none;padding-left:0;margin:.4em 0}ul.verdict>li{margin:.25em 0}
.mark{display:inline-block;width:1.2em;font-weight:700}.mark.ok{color:#1a7f37}.mark.no{color:#c62828}
.mark.info{color:#777}.blocks{display:grid;grid-template-columns:repeat(3,1fr);gap:.8em;margin:.6em 0}
.block{border:1px solid #ccc;border-radius:4px;padding:.2em .7em;font-size:.9em}.block h3{font-size:1em;
margin:.4em 0}.block ul{list-style:none;padding-left:0;margin:.2em 0}.block ul ul{padding-left:1.2em}.block li{margin:.2em 0}.block li li{font-size:.95em}
table.matrix td{text-align:center;white-space:nowrap}table.matrix td:first-child{font-weight:600}
details{margin:.5em 0;border-top:1px solid #ddd;padding-top:.3em}summary{cursor:pointer}
summary h2{display:inline;font-size:1.2em}summary .sv{margin-left:.6em;font-size:.9em;color:#555}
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


def _markup(text: str, math: Mapping[str, str]) -> str:
    """One line of the summary's markup (prose with ``$...$`` spans) as HTML."""
    return inline_to_html(text, math)


def _items_html(items: list[Mapping[str, Any]], math: Mapping[str, str]) -> str:
    from ctilc_runtime.report.markdown_report import mark

    out = []
    for it in items:
        cls = {"✓": "ok", "✗": "no", "·": "info"}[mark(it.get("holds"))]
        link = f" <a href='{html.escape(it['link'])}'>(details)</a>" if it.get("link") else ""
        sub = _items_html(it.get("items", []), math) if it.get("items") else ""
        ids = f" data-ids='{html.escape(' '.join(it['ids']))}'" if it.get("ids") else ""
        out.append(f"<li{ids}><span class='mark {cls}'>{mark(it.get('holds'))}</span>"
                   f"{_markup(it['text'], math)}{link}{sub}</li>")
    return "<ul>" + "".join(out) + "</ul>"


#: The figure each verdict line refers to (linked when the report has it).
_LINE_FIGURES = {"per-joint convergence": "zlp_disc.png", "coupled arm": "coupled_sigma.png",
                 "runs against prediction": "contraction_prediction.png"}


def _matrix_html(matrix: Mapping[str, Any], math: Mapping[str, str]) -> str:
    from ctilc_runtime.report.markdown_report import BLOCK_TITLES, matrix_rows

    cols = matrix.get("columns", [])
    headers, rows = matrix_rows(matrix)
    if not rows:
        return ""
    named = dict(BLOCK_TITLES)
    groups: list[list[Any]] = []
    for c in cols:
        if groups and groups[-1][0] == c["block"]:
            groups[-1][1] += 1
        else:
            groups.append([c["block"], 1])
    top = "<tr><th rowspan='2'>joint</th>" + "".join(
        f"<th colspan='{n}'>{html.escape(named.get(b, b))}</th>" for b, n in groups) + "</tr>"
    second = "<tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in headers[1:]) + "</tr>"
    body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in rows)
    return (f"<table class='matrix'><caption>Verdicts per joint (✓ holds, ✗ fails, · not a verdict)</caption>"
            f"<thead>{top}{second}</thead><tbody>{body}</tbody></table>")


def _findings(report: Any, math: Mapping[str, str], figures: set[str]) -> str:
    """The verdict box: headline, three lines, three blocks, the matrix."""
    from ctilc_runtime.report.markdown_report import BLOCK_TITLES, mark

    s = report.summary(markup=True)
    head = s["headline"]
    cls = "pass" if s["all_verdicts_hold"] else "fail"
    err = f"<p class='fail'>{html.escape(report.error)}</p>" if report.error else ""
    lines = []
    for v in s.get("verdict", []):
        fig = _LINE_FIGURES.get(v.get("topic", ""))
        link = (f" <a href='#fig-{fig.rsplit('.', 1)[0]}'>(figure)</a>" if fig in figures else "")
        ok = {"✓": "ok", "✗": "no", "·": "info"}[mark(v.get("holds"))]
        lines.append(f"<li><span class='mark {ok}'>{mark(v.get('holds'))}</span>{_markup(v['text'], math)}{link}</li>")
    blocks = "".join(f"<div class='block' id='block-{key}'><h3>{html.escape(title)}</h3>"
                     f"{_items_html((s.get('blocks') or {}).get(key, []), math)}</div>"
                     for key, title in BLOCK_TITLES if (s.get("blocks") or {}).get(key))
    missing = "".join(f"<li><span class='mark no'>✗</span>section {html.escape(n)} missing</li>" for n in report.missing)
    return (f"<section id='findings' class='{'ok' if cls == 'pass' else 'findings'}'>"
            f"<h2 id='summary' class='{cls}'>{html.escape(head[0])}</h2>"
            f"<ul class='verdict'>{''.join(lines)}{missing}</ul>{err}"
            f"<div class='blocks'>{blocks}</div>{_matrix_html(s.get('matrix') or {}, math)}</section>")


def _provenance(prov: Mapping[str, Any]) -> str:
    rows = "".join(f"<tr><td>{html.escape(str(k))}</td><td><code>{html.escape(str(v))}</code></td></tr>"
                   for k, v in prov.items())
    short = " ".join(f"{k} {v}" for k, v in prov.items() if k in ("ctilc", "source_commit"))
    return (f"<section id='provenance'><details><summary><h2>Provenance</h2><span class='sv'>{html.escape(short)}"
            f"</span></summary><table><tbody>{rows}</tbody></table></details></section>")


def _config(config: dict[str, Any]) -> str:
    rows = "".join(f"<tr><td>{html.escape(sec)}.{html.escape(k)}</td><td><code>{html.escape(str(v))}</code></td></tr>"
                   for sec, kv in config.items() for k, v in kv.items())
    return (f"<section id='config'><details><summary><h2>Configuration used</h2><span class='sv'>"
            f"{sum(len(kv) for kv in config.values())} keys</span></summary><table><tbody>{rows}</tbody></table>"
            f"</details></section>")


def _section_html(report: Any, name: str, key: set[str]) -> str:
    """One section folded: its heading and verdict in the summary line, everything else inside."""
    from ctilc_runtime.report.captions import caption
    from ctilc_runtime.report.markdown_report import section_markdown
    from ctilc_runtime.report.notation import mathml_map

    sec = report.sections[name]
    md = section_markdown(report, name)
    math = {**mathml_map(md), **sec.math}
    first, _, rest = md.lstrip("\n").partition("\n")
    title = re.sub(r"^#+\s*", "", first)
    figs = [f for f in sorted(sec.figures) if f not in key]
    shown = [f for f in sorted(sec.figures) if f in key]
    n_tables = sum(1 for line in rest.splitlines() if re.match(r"\|\s*:?-+", line))
    plural = lambda n, word: f"{n} {word}" + ("s" if n != 1 else "")  # noqa: E731
    parts = [f"{'pass' if sec.passed else 'FAIL'}"] + ([plural(n_tables, "table")] if n_tables else []) + (
        [plural(len(figs), "figure")] if figs else []) + ([f"figures above: {', '.join(shown)}"] if shown else [])
    body = markdown_to_html(rest, math) + "".join(_img(f, sec.figures[f], caption(f)) for f in figs)
    return (f"<section id='{name}'><details><summary><h2>{inline_to_html(title, math)}</h2>"
            f"<span class='sv {'pass' if sec.passed else 'fail'}'>{html.escape(' · '.join(parts))}</span>"
            f"</summary>{body}</details></section>")


def render_html(report: Any) -> str:
    """The report as one HTML document (no external references): the verdict box, the key figures, the
    sections (folded), the provenance and the configuration (folded)."""
    from ctilc_runtime.report.captions import KEY_FIGURES, caption
    from ctilc_runtime.report.markdown_report import figure_owner
    from ctilc_runtime.report.notation import mathml_map

    s = report.summary(markup=True)
    owners = figure_owner(report)
    key = [f for f in KEY_FIGURES if f in owners]
    present = [n for n in HTML_ORDER if n in report.sections]
    nav = "".join(f"<a href='#{n}'>{n}</a>" for n in ["findings", "figures", *present, "provenance", "config"])
    box_math = mathml_map("\n".join(_all_texts(s)))
    title = html.escape(s.get("title") or "ctilc report")
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>ctilc report: {title}</title>",
             f"<style>{STYLE}</style></head><body><h1>{title}</h1>",
             "<p class='lede'>ctilc report: the toolkit's verdicts on this arm and configuration (computed torque, "
             "disturbance observer, PD feedback, iterative learning control). Every section below opens on a "
             "click.</p>", f"<nav>{nav}</nav>", _findings(report, box_math, set(owners))]
    if key:
        parts.append("<section id='figures'><h2>Figures</h2>" + "".join(
            _img(f, report.sections[owners[f]].figures[f], caption(f)) for f in key) + "</section>")
    parts += [_section_html(report, name, set(key)) for name in present]
    parts += [_provenance(report.provenance), _config(report.config), "</body></html>\n"]
    return "\n".join(parts)


def _all_texts(obj: Any) -> list[str]:
    """Every string of the summary (for the MathML map of its ``$...$`` spans)."""
    if isinstance(obj, str):
        return [obj]
    if isinstance(obj, dict):
        return [t for v in obj.values() for t in _all_texts(v)]
    if isinstance(obj, list):
        return [t for v in obj for t in _all_texts(v)]
    return []
