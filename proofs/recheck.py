"""Cheap re-verification of cached proofs (used by :mod:`proofs.cache` on every load).

A cached proof is accepted only when

- every printed-vs-derived item whose two sides are expressions has the
  verdict its expressions give when evaluated at random rationals (30
  digits: a true identity agrees to ~1e-28, a wrong one differs by O(1)
  at a random point, so the relative threshold 1e-15 separates them),
- the cached closed forms agree with a fresh numeric evaluation
  independent of sympy (lemma: impulse invariance in
  :mod:`ilc_analysis.systems.discretize`; DOB: ``scipy.signal.butter`` poles;
  ILC: the loop algebra evaluated in complex numbers), and
- the cached overall verdict equals the conjunction of the rechecked claims.

Each ``recheck_*`` returns None when the result verifies, else the reason.
Expressions are parsed from a whitelisted alphabet (identifiers become
symbols, only ``exp``/``sqrt``/``I``/``pi`` are functions or constants; no
attribute access, strings or brackets), so cached text is never executed.
"""

from __future__ import annotations

import keyword
import random
import re
from fractions import Fraction
from typing import Any

__all__ = ["parse", "numeric_equal", "recheck_items", "recheck_lemma", "recheck_dob", "recheck_ilc"]

_ALLOWED = re.compile(r"^[A-Za-z0-9_ +\-*/(),.]*$")
_DOT = re.compile(r"\.(?!\d)|(?<!\d)\.")
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_FUNCS = ("exp", "sqrt")
_CONSTS = ("I", "pi")
#: Relative difference separating an identity from a non-identity at 30 digits (module docstring).
_REL_TOL = 1e-15
_DIGITS = 30


def parse(text: str) -> Any | None:
    """The sympy expression of ``text``, or None when it is not a plain expression."""
    import sympy as sp
    from sympy.parsing.sympy_parser import parse_expr, standard_transformations

    if not text or len(text) > 4000 or not _ALLOWED.match(text) or _DOT.search(text) or "__" in text:
        return None
    names = set(_IDENT.findall(text))
    if any(keyword.iskeyword(n) for n in names):
        return None
    local = {n: sp.Symbol(n) for n in names if n not in _FUNCS + _CONSTS}
    glob = {"__builtins__": {}, "exp": sp.exp, "sqrt": sp.sqrt, "I": sp.I, "pi": sp.pi, "Integer": sp.Integer,
            "Float": sp.Float, "Rational": sp.Rational, "Symbol": sp.Symbol}
    try:
        expr = parse_expr(text, local_dict=local, global_dict=glob, transformations=standard_transformations)
    except Exception:                                   # noqa: BLE001 - any parse failure: not an expression
        return None
    return expr if isinstance(expr, sp.Basic) else None


def _point(symbols: Any, rng: random.Random) -> dict[Any, Any]:
    import sympy as sp

    # Four-digit numerators and denominators: a random point hits none of the small rationals (0, 1, 2, 1/2 ...)
    # where the proofs' rational functions have poles or removable singularities.
    out = {}
    for x in symbols:
        num, den = rng.randint(1001, 9973), rng.randint(1001, 9973)
        out[x] = sp.Rational(Fraction(num + (num == den), den))
    return out


def _value(expr: Any, point: dict[Any, Any]) -> complex:
    return complex(expr.evalf(_DIGITS, subs=point))


def numeric_equal(a: Any, b: Any, *, seed: int = 0, points: int = 2) -> bool | None:
    """Do ``a`` and ``b`` agree at ``points`` random rational points? None when not evaluable there."""
    rng = random.Random(seed)
    syms = sorted(a.free_symbols | b.free_symbols, key=str)
    for _ in range(points):
        pt = _point(syms, rng)
        try:
            va, vb = _value(a, pt), _value(b, pt)
        except (TypeError, ValueError, ZeroDivisionError, OverflowError):
            return None
        if not all(map(_finite, (va, vb))):
            return None
        if abs(va - vb) > _REL_TOL * max(1.0, abs(va), abs(vb)):
            return False
    return True


def _finite(v: complex) -> bool:
    return v == v and abs(v) != float("inf")


def recheck_items(items: Any) -> str | None:
    """Each item (``printed``, ``derived``, ``agrees_with_paper``) whose sides parse has the verdict they give."""
    for k, it in enumerate(items):
        a, b = parse(getattr(it, "printed", "")), parse(getattr(it, "derived", ""))
        if a is None or b is None:
            continue
        same = numeric_equal(a, b, seed=k)
        if same is not None and same != bool(it.agrees_with_paper):
            return f"item {it.id}: cached verdict {it.agrees_with_paper} but the expressions give {same}"
    return None


# -------------------------------------------------------------------- lemma
def recheck_lemma(proof: Any) -> str | None:
    """Appendix lemma: items, G_bar/Gr_bar against numeric impulse invariance, z0 a zero, the verdict."""
    import numpy as np
    import sympy as sp

    from ilc_analysis.systems.discretize import impulse_invariant
    from ilc_analysis.systems.pd_loops import PdGains, loop_G, loop_Gr

    why = recheck_items(proof.items)
    if why:
        return why
    by_id = {i.id: i for i in proof.items}
    try:
        exprs = {k: parse(by_id[k].derived) for k in ("G_bar", "Gr_bar", "eq10")}
    except KeyError as exc:
        return f"item {exc} missing"
    if any(v is None for v in exprs.values()):
        return "a derived closed form does not parse"
    rng = np.random.default_rng(17)
    for _ in range(2):
        kp_v, t_v, theta = float(rng.uniform(100, 1e4)), float(rng.uniform(1e-4, 2e-3)), float(rng.uniform(0.1, 3))
        sub = {sp.Symbol("k_p"): kp_v, sp.Symbol("T"): t_v, sp.Symbol("z"): complex(np.exp(1j * theta))}
        gains = PdGains(kp=kp_v, kd=2 * np.sqrt(kp_v))
        for key, loop in (("G_bar", loop_G), ("Gr_bar", loop_Gr)):
            fresh = complex(impulse_invariant(loop(gains), t_v).freqresp(np.array([theta / t_v]))[0])
            cached = complex(exprs[key].evalf(20, subs=sub))
            # Both evaluate the same rational function in double precision at |z| = 1 (conditioning ~1e6).
            if abs(fresh - cached) > 1e-7 * max(abs(fresh), 1e-300):
                return f"{key}: cached closed form {cached} differs from numeric impulse invariance {fresh}"
        z0 = complex(exprs["eq10"].evalf(20, subs=sub))
        num = sp.fraction(sp.together(exprs["Gr_bar"]))[0]
        if abs(complex(num.evalf(20, subs={**sub, sp.Symbol("z"): z0}))) > 1e-8 * abs(
                complex(num.evalf(20, subs={**sub, sp.Symbol("z"): 2 * z0 + 1}))):
            return "eq10: the cached z0 is not a zero of the cached Gr_bar"
        if not 0.0 < z0.real < 1.0:
            return f"eq10: z0 = {z0.real} outside (0, 1) at x = {np.sqrt(kp_v) * t_v:g}"
        for name, key in (("G", "G_bar"), ("Gr", "Gr_bar")):
            why = _recheck_zeros(getattr(proof, name), name, exprs[key], sub)
            if why:
                return why
    claims = (proof.G.relative_degree == 1, proof.Gr.relative_degree == 0, proof.G.proven, proof.Gr.proven,
              proof.G.minimum_phase, proof.Gr.minimum_phase,
              by_id.get("poles") is not None and by_id["poles"].agrees_with_paper)
    if proof.proven != all(claims):
        return "the cached verdict is not the conjunction of its claims"
    return None


def _recheck_zeros(claim: Any, name: str, closed_form: Any, sub: dict) -> str | None:
    """The cached zeros of ``name`` against its (re-verified) closed form at one sampled gain pair:
    as many as the numerator's degree in z, each a root of it, and the minimum-phase claim consistent
    with their moduli there (a necessary condition: a flipped claim or a substituted zero is caught)."""
    import numpy as np
    import sympy as sp

    z = sp.Symbol("z")
    num = sp.fraction(sp.together(closed_form))[0]
    num_at = sp.Poly(num.subs({k: v for k, v in sub.items() if k != z}), z)
    zeros = [parse(x) for x in claim.zeros]
    if any(x is None for x in zeros):
        return f"{name}: a cached zero does not parse"
    if len(zeros) != num_at.degree():
        return f"{name}: {len(zeros)} cached zeros, the closed form's numerator has degree {num_at.degree()}"
    values = [complex(x.evalf(20, subs=sub)) for x in zeros]
    scale = max(abs(complex(num_at.eval(1.0))), abs(complex(num_at.eval(2.0))), 1e-300)
    for v in values:
        # |num(z0)| relative to |num| near the unit circle: a root evaluated in 20-digit arithmetic
        # leaves ~1e-15; a substituted zero leaves O(1).
        if abs(complex(num_at.eval(v))) > 1e-8 * scale:
            return f"{name}: the cached zero {v} is not a root of its closed form's numerator"
    inside = all(abs(v) < 1.0 for v in values)
    if bool(claim.minimum_phase) != inside:
        return f"{name}: cached minimum_phase = {claim.minimum_phase} but the zeros' moduli say {inside}"
    return None


# ---------------------------------------------------------------------- DOB
def recheck_dob(proof: Any) -> str | None:
    """DOB properness: items, Butterworth denominators and filter claims vs scipy, the verdict."""
    import numpy as np
    import sympy as sp
    from scipy.signal import butter

    why = recheck_items(proof.items)
    if why:
        return why
    s = sp.Symbol("s")
    for o in proof.orders:
        n = o.order
        den = parse(o.denominator)
        if den is None:
            return f"order {n}: the denominator does not parse"
        poly = np.poly(butter(n, 1.0, analog=True, output="zpk")[1]).real
        for sv in (0.37, 1.9, -2.3):
            # scipy's poles are accurate to ~1e-15; the polynomial of degree <= 6 at |s| <= 2.3 to ~1e-12.
            if abs(complex(den.evalf(20, subs={s: sv})) - np.polyval(poly, sv)) > 1e-9 * max(1, abs(np.polyval(poly, sv))):
                return f"order {n}: the cached Butterworth denominator differs from scipy's"
        f1, f2 = o.filters.get("Qs2_over_1mQ"), o.filters.get("Q_over_1mQ")
        if f1 is None or f2 is None:
            return f"order {n}: a filter is missing"
        # a(s) - a(0) has degree n and exactly one root at 0 (a's constant and linear coefficients are nonzero).
        rest = np.roots(poly[:-1])                     # (a(s) - a(0)) / s
        if len(f1.poles_over_wc) != n - 1 or not np.allclose(sorted(float(p) for p in f1.poles_over_wc if _real(p)),
                                                             sorted(rest.real[np.abs(rest.imag) < 1e-9]), atol=1e-6):
            return f"order {n}: the cached poles of Q s^2/(1-Q) differ from the roots of (a(s) - a(0))/s"
        expect = (o.q_relative_degree == n and f1.relative_degree == n - 2 and f2.relative_degree == n
                  and f1.proper == (n >= 2) and f2.pole_at_zero == 1 and f1.pole_at_zero == 0 and f1.cancelled_s == 1
                  and bool(np.all(rest.real < 0)) == (f1.other_poles_stable and f2.other_poles_stable))
        if o.proven != (expect and o.butterworth_identity and f1.other_poles_stable and f2.other_poles_stable):
            return f"order {n}: the cached verdict is not the conjunction of its claims"
    proven = (all(o.proven for o in proof.orders) and all(g.holds for g in proof.general)
              and all(e.holds for e in proof.extensions) and bool(proof.derivation) and proof.derivation[0].holds)
    if proof.proven != proven:
        return "the cached verdict is not the conjunction of its claims"
    return None


def _real(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


# ---------------------------------------------------------------------- ILC
def recheck_ilc(proof: Any) -> str | None:
    """ILC error propagation: the cached operators against the loop algebra in complex numbers."""
    import numpy as np
    import sympy as sp

    why = recheck_items(proof.items)
    if why:
        return why
    ops = {k: parse(v) for k, v in proof.operators.items() if k != "plant_sign"}
    need = ("E_printed_law", "F_printed_law", "E_derived_law", "F_derived_law", "G(s)", "Gr(s)")
    if any(ops.get(k) is None for k in need):
        return "an operator does not parse"
    rng = np.random.default_rng(5)
    syms = {n: sp.Symbol(n) for n in ("Q", "L", "P", "z", "s", "k_p", "k_d")}
    for _ in range(2):
        q, l, p, z, s, kp, kd = (complex(*rng.uniform(0.2, 2.0, 2)) for _ in range(7))
        sub = dict(zip(syms.values(), (q, l, p, z, s, kp, kd)))
        for sign, e_key, f_key in ((+1, "E_printed_law", "F_printed_law"), (-1, "E_derived_law", "F_derived_law")):
            # e+ = P v+ + d', v+ = Q (v + sign L z e), v = (e - d') / P: E = Q (1 + sign z L P), F = 1 - Q.
            e_ref, f_ref = q * (1 + sign * z * l * p), 1 - q
            for key, ref in ((e_key, e_ref), (f_key, f_ref)):
                got = complex(ops[key].evalf(20, subs=sub))
                if abs(got - ref) > 1e-12 * max(1, abs(ref)):
                    return f"{key}: cached operator differs from the loop algebra"
        g_ref, gr_ref = 1 / (s * s + kd * s + kp), (kd * s + kp) / (s * s + kd * s + kp)
        if (abs(complex(ops["G(s)"].evalf(20, subs=sub)) - g_ref) > 1e-12 * abs(g_ref)
                or abs(complex(ops["Gr(s)"].evalf(20, subs=sub)) - gr_ref) > 1e-12 * abs(gr_ref)):
            return "G(s)/Gr(s): cached plants differ from (4), (6), (7)"
    if not proof.proven:
        return "the cached derivation did not succeed"
    return None
