"""The HTML report: MathML equations, no Markdown emphasis inside math or code, findings and provenance first.

Reference values are built in the tests: sympy expressions typed here, the
standard library's XML parser for well-formedness, SHA-256 from hashlib.
"""

from __future__ import annotations

import hashlib
import html.entities
import importlib.metadata
import io
import json
import re
import xml.etree.ElementTree as ET

import pytest
import sympy as sp

from ctilc_runtime.report.html import inline_to_html, markdown_to_html

MATH = re.compile(r"<math\b[^>]*>.*?</math>", re.S)
CODE = re.compile(r"<code>.*?</code>", re.S)


def _xml(fragment: str) -> ET.Element:
    """Parse an HTML fragment as XML: HTML5 named entities (&InvisibleTimes;) become their characters first."""
    def named(m: re.Match[str]) -> str:
        name = m.group(1)
        if name in ("lt", "gt", "amp", "quot", "apos"):
            return m.group(0)
        return html.entities.html5[name + ";"]
    return ET.fromstring(re.sub(r"&([A-Za-z]+);", named, fragment))


def _identifiers(root: ET.Element) -> set[str]:
    return {e.text for e in root.iter("mi") if e.text}


# --- the inline converter ----------------------------------------------------------------------------------


def test_python_power_in_code_and_math_is_never_emphasis():
    math = {"s^{2}": "<msup><mi>s</mi><mn>2</mn></msup>"}
    out = inline_to_html("a `d*(1 - Q)/s**2 + u/s**2` b $s^{2}$ and **bold**", math)
    assert "<code>d*(1 - Q)/s**2 + u/s**2</code>" in out
    assert "<math><msup><mi>s</mi><mn>2</mn></msup></math>" in out
    assert out.count("<strong>") == 1 and "<strong>bold</strong>" in out


def test_math_not_in_the_map_is_marked_unrendered_and_escaped():
    out = inline_to_html(r"$\frac{a<b}{c}$", {})
    assert "class='unrendered'" in out and "a&lt;b" in out and "\\frac" in out


def test_display_math_in_a_list_item_is_a_block_math_element():
    md = "1. step:  \n   $$ x = 1 $$"
    out = markdown_to_html(md, {"x = 1": "<mi>x</mi><mo>=</mo><mn>1</mn>"})
    assert "<math display='block'><mi>x</mi><mo>=</mo><mn>1</mn></math>" in out


def test_table_cells_keep_escaped_pipes_and_code_verbatim():
    md = "| a | b |\n|---|---|\n| `x \\| **y**` | $z$ |"
    out = markdown_to_html(md, {"z": "<mi>z</mi>"})
    assert "<code>x | **y**</code>" in out and "<math><mi>z</mi></math>" in out and "<strong>" not in out


# --- the proofs' MathML -------------------------------------------------------------------------------------


def test_parse_expression_reads_the_audit_strings_as_the_expressions_typed_here():
    from proofs.mathml import parse_expression

    Q, d, u, s = sp.symbols("Q d u s")
    got = parse_expression("d*(1 - Q)/s**2 + u/s**2")
    assert sp.simplify(got - (d * (1 - Q) / s ** 2 + u / s ** 2)) == 0
    assert Q in got.free_symbols                         # Q is a symbol, not sympy's assumption object
    for prose in ("q~ = -u_fb + d", "||Q (1 - z L G_bar)||_inf < 1", "Q = 1: u/s**2", "relative degree 1"):
        assert parse_expression(prose) is None


def test_mathml_is_well_formed_and_names_the_expression_symbols():
    from proofs.mathml import formula

    kp, T, z = sp.symbols("k_p T z", positive=True)
    f = formula(0, "<", T ** 2 * z * sp.exp(-T * sp.sqrt(kp)) / (z - 1) ** 2, "<", 1)
    root = _xml(f"<math>{f.mathml}</math>")
    assert root.find(".//mfrac") is not None and root.find(".//msqrt") is not None
    assert [e.text for e in root.iter("mo") if e.text == "<"] == ["<", "<"]     # escaped in the source
    assert "&lt;" in f.mathml
    assert {"T", "z", "k", "p"} <= _identifiers(root)
    assert f.latex.startswith("0 <") and f.latex.endswith("< 1")


def test_every_formula_of_the_lemma_markdown_has_mathml():
    from proofs.appendix_lemma import prove

    proof = prove()
    spans = [a or b for a, b in re.findall(r"\$\$(.+?)\$\$|\$([^$]+)\$", proof.to_markdown())]
    assert len(spans) >= 20
    missing = [s for s in spans if s.strip() not in proof.mathml]
    assert missing == []
    for m in proof.mathml.values():
        _xml(f"<math>{m}</math>")


def test_audit_markdown_puts_expressions_in_math_and_prose_in_code():
    from proofs.audit import AuditItem, math_of, to_markdown

    items = [AuditItem("eq6", "d*(1 - Q)/s**2 + u/s**2", "-(d*(Q - 1) - u)/s**2", True, "none", "t"),
             AuditItem("eq3", "q~ = -u_fb + d", "q~'' = d", False, "a | b", "t")]
    md = to_markdown(items)
    assert "**2" not in md.split("`q~")[0]                # expressions are LaTeX, not Python
    assert "`q~ = -u_fb + d`" in md and "a \\| b" in md
    maps = math_of(items)
    assert len(maps) == 2
    out = markdown_to_html(md, maps)
    assert "class='unrendered'" not in out
    for m in MATH.findall(out) + CODE.findall(out):
        assert "<strong>" not in m and "<em>" not in m


# --- the whole page: lemma and audit sections, findings and provenance first -------------------------------


@pytest.fixture(scope="module")
def page():
    from ctilc_runtime.experiment.runtime_config import load_runtime_config
    from ctilc_runtime.report import build
    from ctilc_runtime.report.html import render_html
    from ctilc_runtime.report.provenance import provenance

    config = load_runtime_config(None, [])
    sections = {"lemma": build._lemma(config), "audit": build._audit(config)}
    report = build.Report(sections, config.to_dict(), ("dob", "analysis", "runs"), "",
                          provenance(config.to_dict()))
    return report, render_html(report), build.report_markdown(report)


def test_every_equation_is_a_rendered_math_element_without_emphasis(page):
    _, text, _ = page
    maths = MATH.findall(text)
    assert len(maths) >= 40
    assert "class='unrendered'" not in text
    for m in maths + CODE.findall(text):
        assert "<strong>" not in m and "<em>" not in m
    for m in maths:
        _xml(m)
    body = re.sub(r"<math\b.*?</math>|<code>.*?</code>|<style>.*?</style>", "", text, flags=re.S)
    assert "$" not in body and "\\frac" not in body and "**" not in body


def test_markdown_keeps_latex(page):
    _, _, md = page
    assert "$$ G(s) = \\frac{1}" in md and "$\\frac{d \\left(1 - Q\\right)}{s^{2}}" in md


def test_verdict_box_first_then_the_sections_then_the_provenance_folded(page):
    report, text, _ = page
    f, first, p = text.index("id='findings'"), text.index("<section id='lemma'"), text.index("<section id='provenance'")
    assert f < first < p
    s = report.summary()
    assert s["audit"]["disagree"] > 0
    findings = text[f:first]
    # Every disagreeing printed equation is named in the paper's block, the control / command twins in one item.
    ids = re.findall(r"data-ids='([^']*)'", findings)
    assert sorted(i for group in ids for i in group.split()) == sorted(s["audit"]["ids"])
    assert len(ids) < len(s["audit"]["ids"])                     # merged: fewer items than ids
    assert any("ilc_ctrl_update" in g and "ilc_cmd_update" in g for g in ids)
    assert "INCOMPLETE" in findings                 # three sections were not computed here
    # Proofs and provenance fold into <details>; the provenance's summary line names the commit.
    for sec in ("lemma", "audit", "provenance"):
        start = text.index(f"<section id='{sec}'")
        assert text[start:start + 80].startswith(f"<section id='{sec}'><details><summary>")


def test_provenance_block_is_deterministic_and_complete(page):
    from ctilc_runtime.report.provenance import provenance

    report, text, _ = page
    prov = report.provenance
    assert set(prov) >= {"ctilc", "source_commit", "source_date", "config_sha256", "python", "numpy", "scipy",
                         "sympy", "control", "mujoco", "pinocchio", "machine"}
    assert prov["ctilc"] == importlib.metadata.version("ctilc")
    assert prov["numpy"] == importlib.metadata.version("numpy")
    assert prov == provenance(report.config)
    canonical = json.dumps(report.config, sort_keys=True, separators=(",", ":"), default=str)
    assert prov["config_sha256"] == hashlib.sha256(canonical.encode()).hexdigest()
    other = json.loads(json.dumps(report.config))
    other["pd"]["kp"][0] += 1.0
    assert provenance(other)["config_sha256"] != prov["config_sha256"]
    assert re.fullmatch(r"[0-9a-f]{40}(\+dirty)?|not a git checkout", prov["source_commit"])
    for value in prov.values():
        assert str(value) in text or __import__("html").escape(str(value)) in text


# --- CLI: --version, progress flags ------------------------------------------------------------------------


def test_version_flag_prints_the_distribution_version(capsys):
    from ctilc_runtime.cli import main

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"ctilc {importlib.metadata.version('ctilc')}"


@pytest.mark.parametrize("flag", ["--progress", "--no-progress"])
def test_progress_goes_to_stderr_and_json_stays_clean(capsys, flag):
    from ctilc_runtime.cli import main
    from ctilc_runtime.output.progress import MISSING_TQDM

    out = io.StringIO()
    assert main(["check", "--kp", "100", "--kd", "20", "--T", "1e-3", "--json", flag], out=out) == 0
    json.loads(out.getvalue())                       # stdout: one JSON object, nothing else
    err = capsys.readouterr().err
    if flag == "--no-progress":
        assert err == ""
    else:
        try:
            import tqdm  # noqa: F401
            assert "ctilc check" in err
        except ImportError:
            assert MISSING_TQDM in err


def test_plural():
    from ctilc_runtime.cli._common import plural

    assert [plural(n, "crossing") for n in (0, 1, 2)] == ["0 crossings", "1 crossing", "2 crossings"]
