"""Machine proof of the Appendix lemma: impulse-invariant G_bar and Gr_bar
of a critically damped PD loop are minimum phase with relative degrees 1, 0.

Run ``python -m proofs.appendix_lemma [--json]`` or ``ctilc lemma``.

Every step is established by sympy from G(s) = 1/(s^2 + kd s + kp) and
Gr(s) = (kd s + kp)/(s^2 + kd s + kp) with kd = 2 sqrt(kp), kp > 0, T > 0;
the printed forms of the paper are only compared against the derivation.
Inequalities on (0, oo) use the fundamental theorem of calculus:
f(0) - f(x) = int_0^x -f'(xi) dxi, which sympy evaluates, with -f' > 0
decided by sympy's assumptions, hence f(x) < f(0) for every x > 0.
"""

from __future__ import annotations

import functools
from dataclasses import asdict, dataclass, field
from typing import Any

import sympy as sp

from ilc_analysis.systems.symbolic import finite_zeros, impulse_invariant_symbolic, partial_fractions, relative_degree
from proofs._cli import proof_main
from proofs.cache import cached_proof
from proofs.recheck import recheck_lemma
from proofs.mathml import Formula, formula, frac, math_map, overbar, raw

__all__ = ["LemmaItem", "SystemClaim", "LemmaProof", "prove", "main"]

s, z = sp.symbols("s z")
kp, T = sp.symbols("k_p T", positive=True)
x, xi = sp.symbols("x xi", positive=True)
r, A1s, A2s = sp.symbols("r A_1 A_2")


@dataclass(frozen=True)
class LemmaItem:
    """One printed-vs-derived comparison."""

    id: str
    printed: str
    derived: str
    agrees_with_paper: bool
    printed_latex: str = ""
    derived_latex: str = ""
    note: str = ""


@dataclass(frozen=True)
class SystemClaim:
    """What is established for G_bar or Gr_bar."""

    relative_degree: int
    minimum_phase: bool
    zeros: list[str]
    proven: bool
    steps: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class LemmaProof:
    """The whole lemma: claims, printed-vs-derived items and the derivation."""

    proven: bool
    G: SystemClaim
    Gr: SystemClaim
    items: list[LemmaItem]
    derivation: list[tuple[str, str]]
    #: ``{latex: presentation MathML}`` of every formula :meth:`to_markdown` prints (not part of the JSON).
    mathml: dict[str, str] = field(default_factory=dict, compare=False, repr=False)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (the ``ctilc lemma --json`` contract)."""
        return {
            "proven": self.proven,
            "G": asdict(self.G),
            "Gr": asdict(self.Gr),
            "items": [asdict(i) for i in self.items],
            "derivation": [{"step": a, "latex": b} for a, b in self.derivation],
        }

    def to_markdown(self) -> str:
        """Readable derivation (Markdown with LaTeX)."""
        out = ["# Appendix lemma, proven by sympy", "",
               f"**Verdict: {'proven' if self.proven else 'NOT proven'}.** "
               "Symbols: " + ", ".join(f"${f.latex}$" for f in _symbol_formulas()) + ".", ""]
        for i, (text, tex) in enumerate(self.derivation, 1):
            out.append(f"{i}. {text}" + (f"  \n   $$ {tex} $$" if tex else ""))
        for name, claim in (("G_bar", self.G), ("Gr_bar", self.Gr)):
            out += ["", f"## {name}", "", f"- relative degree: {claim.relative_degree}",
                    f"- finite zeros: {', '.join(claim.zeros)}",
                    f"- minimum phase: {claim.minimum_phase}; proven: {claim.proven}"]
            out += [f"  - {st}" for st in claim.steps]
        out += ["", "## Printed vs derived", "", "| id | printed | derived | agrees |", "|---|---|---|---|"]
        for it in self.items:
            out.append(f"| {it.id} | ${it.printed_latex}$ | ${it.derived_latex}$ | "
                       f"{'yes' if it.agrees_with_paper else '**no**'} |")
        return "\n".join(out) + "\n"


def _symbol_formulas() -> list[Formula]:
    """The symbols line: k_p > 0, T > 0, k_d = 2 sqrt(k_p), x = sqrt(k_p) T."""
    kd = sp.Symbol("k_d")
    return [formula(kp, ">", 0), formula(T, ">", 0), formula(kd, "=", 2 * sp.sqrt(kp)),
            formula(x, "=", sp.sqrt(kp) * T)]


def _fn(name_latex: str, name_mathml: str, arg: str) -> Formula:
    """A function-value left-hand side such as G_r(s)."""
    return raw(f"{name_latex}({arg})", f"<mrow>{name_mathml}<mo>(</mo><mi>{arg}</mi><mo>)</mo></mrow>")


_G = "<mi>G</mi>"
_GR = "<msub><mi>G</mi><mi>r</mi></msub>"
_BAR = overbar("<mi>G</mi>")
_BAR_R = f"<msub>{overbar('<mi>G</mi>')}<mi>r</mi></msub>"
_Z0 = raw("z_0", "<msub><mi>z</mi><mn>0</mn></msub>")


def _equal(a: sp.Expr, b: sp.Expr) -> bool:
    """Exact symbolic equality: simplify(a - b) == 0."""
    return sp.simplify(sp.together(a - b)) == 0


def _item(id_: str, printed: sp.Expr, derived: sp.Expr, note: str = "") -> LemmaItem:
    return LemmaItem(id_, str(printed), str(derived), _equal(printed, derived),
                     sp.latex(printed), sp.latex(derived), note)


def _below_value_at_zero(f: sp.Expr) -> tuple[bool, str]:
    """Establish f(x) < f(0) for all x > 0 from f' < 0 and the FTC."""
    df = sp.simplify(sp.diff(f, x))
    decreasing = bool(sp.simplify(-df).is_positive)
    integral = sp.integrate(-df.subs(x, xi), (xi, 0, x))
    ftc = _equal(integral, f.subs(x, 0) - f)
    ok = decreasing and ftc
    return ok, (f"d/dx = {df} < 0 for x > 0 (sympy: {decreasing}); "
                f"f(0) - f(x) = int_0^x -f'(xi) dxi (sympy: {ftc})")


def _derive() -> dict[str, Any]:
    kd = 2 * sp.sqrt(kp)
    G = 1 / (s ** 2 + kd * s + kp)
    Gr = (kd * s + kp) / (s ** 2 + kd * s + kp)
    terms = partial_fractions(Gr, s)
    gterms = partial_fractions(G, s)
    G_bar = impulse_invariant_symbolic(G, s, z, T)
    Gr_bar = impulse_invariant_symbolic(Gr, s, z, T)
    return {"kd": kd, "G": G, "Gr": Gr, "terms": terms, "gterms": gterms, "G_bar": G_bar, "Gr_bar": Gr_bar}


def _printed() -> dict[str, sp.Expr]:
    """The Appendix's printed forms, typed only to be compared."""
    a = sp.exp(r * T)
    return {
        "G_bar": T ** 2 * a * z / (z - a) ** 2,
        "Gr_bar": (T * A1s * z ** 2 + T * a * (T * A2s - A1s) * z) / (z - a) ** 2,
        "A1": 2 * sp.sqrt(kp), "A2": -kp,
        "eq10_first": -a * (T * A2s - A1s) / A1s,
        "eq10": sp.exp(-sp.sqrt(kp) * T) * (sp.sqrt(kp) * T / 2 + 1),
    }


@functools.lru_cache(maxsize=None)
@cached_proof('appendix_lemma', modules=['proofs.appendix_lemma', 'ilc_analysis.systems.symbolic', 'proofs.mathml'],
              recheck=recheck_lemma)
def prove() -> LemmaProof:
    """Derive G_bar, Gr_bar and establish the lemma step by step.

    Returns
    -------
    LemmaProof
        ``proven`` is True only when every step was established by sympy.

    References
    ----------
    The paper's Appendix (Lemma, eq. (10)).
    """
    d = _derive()
    p = _printed()
    pole = {t.pole for t in d["terms"]}
    (r_val,) = pole
    coeff = {t.power: t.coefficient for t in d["terms"]}
    A1, A2 = coeff[1], coeff[2]
    sub = {r: r_val, A1s: A1, A2s: A2}
    rd_G, rd_Gr = relative_degree(d["G_bar"], z), relative_degree(d["Gr_bar"], z)
    zG, zGr = finite_zeros(d["G_bar"], z), finite_zeros(d["Gr_bar"], z)
    nontrivial = [k for k in zGr if not _equal(k, 0)]
    z0 = nontrivial[0] if len(nontrivial) == 1 else sp.nan
    z0x = sp.simplify(z0.subs(kp, (x / T) ** 2))
    only_x = z0x.free_symbols == {x}
    z0_at_0 = sp.simplify(z0x.subs(x, 0))
    z0_pos = bool(z0x.is_positive)
    below, below_why = _below_value_at_zero(z0x)
    bound = only_x and _equal(z0_at_0, 1) and z0_pos and below
    pole_x = sp.simplify(sp.exp(r_val * T).subs(kp, (x / T) ** 2))
    pole_below, pole_why = _below_value_at_zero(pole_x)
    poles_inside = bool(pole_x.is_positive) and _equal(pole_x.subs(x, 0), 1) and pole_below

    g_zero_ok = set(zG) == {0} and zG[0] == 1
    gr_zero_ok = len(zGr) == 2 and any(_equal(k, 0) for k in zGr) and bound
    G = SystemClaim(rd_G, g_zero_ok, [str(k) for k in zG], g_zero_ok and rd_G == 1, [
        f"relative degree = deg den - deg num = {rd_G}",
        f"finite zeros {sorted(map(str, zG))}: the only one is z = 0, |0| < 1"])
    Gr = SystemClaim(rd_Gr, gr_zero_ok, [str(k) for k in zGr], gr_zero_ok and rd_Gr == 0, [
        f"relative degree = {rd_Gr}",
        f"z0(x) = {z0x} depends on x = sqrt(kp) T only: {only_x}",
        f"z0(0) = {z0_at_0}", f"z0(x) > 0 for x > 0 (sympy assumptions): {z0_pos}",
        f"z0 strictly decreasing: {below_why}", f"hence 0 < z0(x) < z0(0) = 1 for all x > 0: {bound}"])
    bound_printed = formula(0, "<", raw(r"z(\sqrt{k_p}T)", "<mrow><mi>z</mi><mo>(</mo><msqrt><msub><mi>k</mi>"
                                                           "<mi>p</mi></msub></msqrt><mi>T</mi><mo>)</mo></mrow>"),
                            "<", 1)
    bound_derived = formula(0, "<", z0x, "<", 1)
    item_exprs = [(p["G_bar"].subs(sub), d["G_bar"]), (p["Gr_bar"].subs(sub), d["Gr_bar"]), (p["A1"], A1),
                  (p["A2"], A2), (p["eq10_first"].subs(sub), z0), (p["eq10"], z0), (sp.exp(r * T), pole_x)]
    items = [
        _item("G_bar", p["G_bar"].subs(sub), d["G_bar"]),
        _item("Gr_bar", p["Gr_bar"].subs(sub), d["Gr_bar"]),
        _item("A1", p["A1"], A1, "printed A1 = kd = 2 sqrt(kp) (OCR line 'z_sqrt(kp)' is a slip)"),
        _item("A2", p["A2"], A2),
        _item("eq10_first", p["eq10_first"].subs(sub), z0, "first printed form of (10): -e^{rT}(T A2 - A1)/A1"),
        _item("eq10", p["eq10"], z0),
        LemmaItem("eq10_bound", "0 < z(sqrt(kp) T) < z(0) = 1 for all kp > 0", f"0 < {z0x} < 1 for all x > 0: {bound}",
                  bound, bound_printed.latex, bound_derived.latex,
                  "established by z0(0) = 1, z0 > 0 and dz0/dx < 0"),
        LemmaItem("poles", "double pole at e^{rT}", f"double pole at {pole_x}, 0 < e^(-x) < 1: {poles_inside}",
                  poles_inside, sp.latex(sp.exp(r * T)), sp.latex(pole_x), pole_why),
    ]
    s_r = raw("s - r", "<mrow><mi>s</mi><mo>-</mo><mi>r</mi></mrow>")
    steps = [
        ("Critical damping: kd = 2 sqrt(kp); G(s) and Gr(s):",
         formula(_fn("G", _G, "s"), "=", d["G"], r",\quad", _fn("G_r", _GR, "s"), "=", d["Gr"])),
        (f"Double pole r = {r_val} (sympy roots of the denominator); partial fractions by the residue formula:",
         formula(_fn("G_r", _GR, "s"), "=", frac(A1, s_r), "+",
                 frac(A2, raw("(s - r)^2", "<msup><mrow><mo>(</mo><mi>s</mi><mo>-</mo><mi>r</mi><mo>)</mo></mrow>"
                                           "<mn>2</mn></msup>")))),
        ("Sampling h[n] = T g(nT) and the z-transform Z{n^j a^n} = (-z d/dz)^j z/(z-a):",
         formula(_fn("\\bar G", _BAR, "z"), "=", d["G_bar"])),
        ("Likewise for Gr:", formula(_fn("\\bar G_r", _BAR_R, "z"), "=", d["Gr_bar"])),
        ("Finite zeros of Gr_bar (sympy roots of the numerator): z = 0 and", formula(_Z0, "=", z0)),
        ("In x = sqrt(kp) T, with z0(0) = 1, z0 > 0 and",
         formula(frac(raw("dz_0", "<mrow><mi>d</mi><msub><mi>z</mi><mn>0</mn></msub></mrow>"), raw("dx", "<mrow><mi>d</mi><mi>x</mi></mrow>")),
                 "=", sp.simplify(sp.diff(z0x, x)), "<", 0)),
        ("Hence, for all kp > 0 and T > 0:", formula(0, "<", _fn("z_0", "<msub><mi>z</mi><mn>0</mn></msub>", "x"), "<", 1)),
    ]
    derivation = [(text, f.latex) for text, f in steps]
    shown = [f for _t, f in steps] + _symbol_formulas() + [bound_printed, bound_derived]
    shown += [formula(e) for pair in item_exprs for e in pair]
    proven = G.proven and Gr.proven and poles_inside
    return LemmaProof(proven, G, Gr, items, derivation, math_map(shown))


def main(argv: list[str] | None = None) -> int:
    """Print the proof (Markdown, or JSON with ``--json``); exit 0 when proven."""
    return proof_main(argv, prog="python -m proofs.appendix_lemma", doc=__doc__, prove=prove)


if __name__ == "__main__":
    raise SystemExit(main())
