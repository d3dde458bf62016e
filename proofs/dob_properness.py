"""Machine proof of the DOB's algebra: (3), (5), (6), (7) derived, and properness of the filters of (5).

Run ``python -m proofs.dob_properness [--json] [--max-order N]``.

Everything is derived by sympy from the signal equations; the printed
forms are typed only to be compared with the derivation afterwards.

1. (3) from (1) and (2) for one joint (scalar M, C, G, F): the OCR lost the
   double dot, q~'' = -u_fb - u_DOB + u_ILC + d.
2. (5) from the DOB block diagram: d^ = Q (s^2 q~ - (u - u_DOB)), u_DOB = d^.
3. (6) by closing (5) around the double integrator s^2 q~ = u - u_DOB + d;
   with an inertia ratio alpha (plant 1/(alpha s^2), nominal DOB) as an
   extension.  (7) by adding the PD law (4).
4. For Butterworth Q of order n = 1..N (exact, cos of rational multiples
   of pi; the defining identity |B(jx)|^2 = 1 + x^(2n) is checked): the
   relative degree of Q, properness, relative degree, poles and cancelled
   factors s of Q s^2/(1-Q) and Q/(1-Q), and Routh-Hurwitz stability of
   their poles other than s = 0.
5. For every n: the same structure for an all-pole Q = D(0)/D(s) with
   generic coefficients (sympy, n = 1..8) and a general-n argument
   (degree bookkeeping, Butterworth pole angles, maximum modulus).
6. The modes of the PD + DOB interconnection for n = 2 and 3, separate and
   shared realizations, as exact characteristic polynomials.
"""

from __future__ import annotations

import functools

import argparse
import json
import sys
from dataclasses import asdict, dataclass, field
from typing import Any

import sympy as sp

from proofs.cache import cached_proof
from proofs.recheck import recheck_dob

__all__ = ["DobItem", "FilterClaim", "OrderResult", "Step", "DobProof", "butterworth_denominator", "prove", "main"]

s = sp.Symbol("s")
wc, kp, kd, alpha = sp.symbols("omega_c k_p k_d alpha", positive=True)
Q = sp.Symbol("Q")
qt, u, udob, d, dhat, uilc, ufb, r = sp.symbols("qtilde u u_DOB d dhat u_ILC u_fb r")
FILTER_NAMES = ("Qs2_over_1mQ", "Q_over_1mQ")


# ------------------------------------------------------------------ results
@dataclass(frozen=True)
class DobItem:
    """One printed-vs-derived comparison."""

    id: str
    printed: str
    derived: str
    agrees_with_paper: bool
    consequence: str
    note: str = ""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict with the keys id, printed, derived, agrees_with_paper, consequence, note."""
        return asdict(self)


@dataclass(frozen=True)
class FilterClaim:
    """What is established for one filter of (5) at one order."""

    expression: str
    relative_degree: int
    proper: bool
    poles_over_wc: list[str]
    pole_at_zero: int
    zero_at_zero: int
    cancelled_s: int
    other_poles_stable: bool


@dataclass(frozen=True)
class OrderResult:
    """Q of order n and its two filters."""

    order: int
    q_relative_degree: int
    butterworth_identity: bool
    denominator: str
    filters: dict[str, FilterClaim]
    proven: bool


@dataclass(frozen=True)
class Step:
    """One step of an argument: established by sympy, or a cited theorem."""

    text: str
    holds: bool
    by: str = "sympy"
    latex: str = ""


@dataclass(frozen=True)
class DobProof:
    """The whole proof: items, per-order results, the general theorem, extensions."""

    proven: bool
    items: list[DobItem]
    orders: list[OrderResult]
    general: list[Step]
    extensions: list[Step]
    derivation: list[Step] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def item(self, id_: str) -> DobItem:
        """The item with this id."""
        return next(i for i in self.items if i.id == id_)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"proven": self.proven, "items": [i.to_dict() for i in self.items],
                "orders": [asdict(o) for o in self.orders], "general": [asdict(g) for g in self.general],
                "extensions": [asdict(e) for e in self.extensions],
                "derivation": [asdict(e) for e in self.derivation], "notes": list(self.notes)}

    def to_markdown(self) -> str:
        """Readable report (Markdown with LaTeX)."""
        out = ["# DOB properness and the closed loop (6), proven by sympy", "",
               f"**Verdict: {'proven' if self.proven else 'NOT proven'}.**", "", "## Derivation", ""]
        out += [f"{i}. {st.text}" + (f"  \n   $$ {st.latex} $$" if st.latex else "")
                for i, st in enumerate(self.derivation, 1)]
        out += ["", "## Per order (Butterworth Q)", "",
                "| n | rel.deg Q | filter | rel.deg | proper | poles / wc | s cancelled | pole at 0 |",
                "|---|---|---|---|---|---|---|---|"]
        for o in self.orders:
            for name, f in o.filters.items():
                out.append(f"| {o.order} | {o.q_relative_degree} | {f.expression} | {f.relative_degree} | "
                           f"{f.proper} | {', '.join(f.poles_over_wc) or '-'} | {f.cancelled_s} | {f.pole_at_zero} |")
        for title, steps in (("General n", self.general), ("Extensions", self.extensions)):
            out += ["", f"## {title}", ""]
            out += [f"- [{st.by}; {'holds' if st.holds else 'FAILS'}] {st.text}" for st in steps]
        out += ["", "## What the poles at s = 0 mean", ""] + [f"- {t}" for t in self.notes]
        out += ["", "## Printed vs derived", "", "| id | printed | derived | agrees | consequence |",
                "|---|---|---|---|---|"]
        out += [f"| {i.id} | {i.printed} | {i.derived} | {'yes' if i.agrees_with_paper else '**no**'} | "
                f"{i.consequence} |" for i in self.items]
        return "\n".join(out) + "\n"


def _equal(a: sp.Expr, b: sp.Expr) -> bool:
    """Exact symbolic equality: simplify(a - b) == 0."""
    return sp.simplify(sp.together(a - b)) == 0


# ------------------------------------------------------- (3), (5), (6), (7)
def _derive_eq3() -> dict[str, Any]:
    """Substitute (2) into (1) for one joint; solve for q~'' (q'' = qd'' - q~'')."""
    M0, dM, C0, dC, G0, dG, F, F0d, qdd_d, qdot, taud, qtdd = sp.symbols(
        "M_0 DeltaM C_0 DeltaC G_0 DeltaG F F_0d qddot_d qdot tau_d qtilde_ddot")
    qdd = qdd_d - qtdd
    tau = M0 * (qdd_d + ufb + udob - uilc) + C0 * qdot + G0 + F0d
    eq1 = sp.Eq((M0 + dM) * qdd + (C0 + dC) * qdot + G0 + dG + F, tau + taud)
    qtdd_sol = sp.solve(eq1, qtdd)[0]
    h = dM * qdd + dC * qdot + dG + F - F0d                 # printed h (uses the true q'')
    d_printed = (h - taud) / M0
    # (3) holds iff M0 (q~'' - rhs(3)) vanishes identically on (1)+(2):
    lhs_minus = sp.expand(((M0 + dM) * qdd + (C0 + dC) * qdot + G0 + dG + F) - (tau + taud))
    residual = sp.expand(lhs_minus + M0 * (qtdd - (-ufb - udob + uilc + d_printed)))
    return {"qtdd": qtdd_sol, "identity": residual == 0, "d": d_printed, "h": h}


def derive_eq5() -> sp.Expr:
    """u_DOB from the block diagram: d^ = Q (s^2 q~ - (u - u_DOB)), u_DOB = d^."""
    sol = sp.solve([sp.Eq(dhat, Q * (s ** 2 * qt - (u - udob))), sp.Eq(udob, dhat)], [dhat, udob], dict=True)[0]
    return sp.simplify(sol[udob])


def derive_eq6(*, beta: sp.Expr = sp.Integer(1)) -> sp.Expr:
    """q~ from s^2 q~ = beta (u - u_DOB) + d and the derived (5); beta = 1/alpha."""
    sol = sp.solve(sp.Eq(s ** 2 * qt, beta * (u - derive_eq5()) + d), qt, dict=True)[0]
    return sp.factor(sp.simplify(sol[qt]), d)


def derive_eq7() -> sp.Expr:
    """q~ from (6) and (4) in Laplace form: u_fb = -[kd (s r - s q~) + kp (r - q~)], u = u_ILC - u_fb."""
    u_fb = -(kd * (s * r - s * qt) + kp * (r - qt))
    sol = sp.solve(sp.Eq(qt, derive_eq6().subs(u, uilc - u_fb)), qt, dict=True)[0]
    return sp.simplify(sol[qt])


def _printed() -> dict[str, sp.Expr]:
    """The paper's printed forms, typed only to be compared."""
    G = 1 / (s ** 2 + kd * s + kp)
    return {
        "eq5": Q * s ** 2 / (1 - Q) * qt - Q / (1 - Q) * u,
        "eq6": u / s ** 2 + (1 - Q) * d / s ** 2,
        "eq6_low": u / s ** 2, "eq6_high": (u + d) / s ** 2,
        "eq7": G * (uilc + (kp + kd * s) * r + (1 - Q) * d),
    }


# ------------------------------------------------------- Butterworth orders
def butterworth_denominator(n: int, x: sp.Symbol = s) -> sp.Expr:
    """Monic normalized Butterworth polynomial B_n(x) from its poles.

    The poles are exp(j pi (2k + n - 1)/(2n)), k = 1..n; conjugate pairs
    give x^2 - 2 cos(theta_k) x + 1, and odd n adds x + 1 (theta = pi).
    """
    factors = [x ** 2 - 2 * sp.cos(sp.pi * (2 * k + n - 1) / (2 * n)) * x + 1 for k in range(1, n // 2 + 1)]
    if n % 2:
        factors.append(x + 1)
    return sp.expand(sp.Mul(*factors))


def _hurwitz_stable(poly: sp.Poly) -> bool:
    """Routh-Hurwitz: all leading principal minors of the Hurwitz matrix positive (exact)."""
    c = poly.all_coeffs()
    m = poly.degree()
    if m <= 0:
        return True
    if not all(sp.simplify(ci).is_positive for ci in c):
        return False
    h = sp.Matrix(m, m, lambda i, j: c[2 * j - i + 1] if 0 <= 2 * j - i + 1 <= m else 0)
    return all(sp.nsimplify(sp.simplify(h[:k, :k].det())).is_positive for k in range(1, m + 1))


def _multiplicity_at_zero(poly: sp.Poly) -> int:
    coeffs = poly.all_coeffs()[::-1]
    return next((i for i, c in enumerate(coeffs) if sp.simplify(c) != 0), len(coeffs))


def _filter_claim(expr: sp.Expr, raw_num: sp.Expr, raw_den: sp.Expr, label: str) -> FilterClaim:
    """Claims for expr = raw_num / raw_den after cancellation (s normalized by wc)."""
    num, den = sp.fraction(sp.cancel(sp.together(expr), extension=True))
    pn, pd = sp.Poly(num, s), sp.Poly(den, s)
    z0, p0 = _multiplicity_at_zero(pn), _multiplicity_at_zero(pd)
    raw_p0 = _multiplicity_at_zero(sp.Poly(raw_den, s))
    rest = sp.Poly(sp.cancel(den / s ** p0), s)
    poles = [sp.Integer(0)] * p0 + [rt for rt in sp.Poly(rest.as_expr().evalf(30), s).nroots(n=15)]
    return FilterClaim(expression=label, relative_degree=int(pd.degree() - pn.degree()),
                       proper=pd.degree() >= pn.degree(),
                       poles_over_wc=[str(sp.N(p, 10)) for p in poles], pole_at_zero=p0, zero_at_zero=z0,
                       cancelled_s=raw_p0 - p0, other_poles_stable=_hurwitz_stable(rest))


def order_result(n: int) -> OrderResult:
    """Establish the filters' claims for the Butterworth Q of order n (s in units of wc)."""
    x = sp.Symbol("x", real=True)
    den = butterworth_denominator(n)
    identity = sp.simplify(sp.expand(den.subs(s, sp.I * x) * den.subs(s, -sp.I * x)) - (1 + x ** (2 * n))) == 0
    q = den.subs(s, 0) / den                                      # unit DC gain
    one_minus_num = sp.expand(den - den.subs(s, 0))              # numerator of 1 - Q (over den)
    q_num, q_den = sp.fraction(sp.cancel(q))
    rel_q = int(sp.Poly(q_den, s).degree() - sp.Poly(q_num, s).degree())
    filters = {
        FILTER_NAMES[0]: _filter_claim(q * s ** 2 / (1 - q), s ** 2, one_minus_num, "Q s^2/(1-Q)"),
        FILTER_NAMES[1]: _filter_claim(q / (1 - q), 1, one_minus_num, "Q/(1-Q)"),
    }
    f1, f2 = filters[FILTER_NAMES[0]], filters[FILTER_NAMES[1]]
    proven = (identity and rel_q == n and f1.relative_degree == n - 2 and f2.relative_degree == n
              and f1.proper == (n >= 2) and f2.pole_at_zero == 1 and f1.pole_at_zero == 0
              and f1.cancelled_s == 1 and f1.other_poles_stable and f2.other_poles_stable)
    return OrderResult(n, rel_q, bool(identity), str(den), filters, bool(proven))


# ---------------------------------------------------------------- general n
def _generic_order(n: int) -> bool:
    """All-pole Q = a0 / D with generic D = s^n + a_{n-1} s^{n-1} + ... + a0, a1 != 0."""
    a = sp.symbols(f"a0:{n}", nonzero=True)
    den = s ** n + sum(a[k] * s ** k for k in range(n))
    q = a[0] / den
    f1 = sp.cancel(sp.together(q * s ** 2 / (1 - q)))
    f2 = sp.cancel(sp.together(q / (1 - q)))
    n1, d1 = (sp.Poly(e, s) for e in sp.fraction(f1))
    n2, d2 = (sp.Poly(e, s) for e in sp.fraction(f2))
    ok1 = d1.degree() - n1.degree() == n - 2 and _multiplicity_at_zero(d1) == 0 and \
        _multiplicity_at_zero(n1) == 1
    ok2 = d2.degree() - n2.degree() == n and _multiplicity_at_zero(d2) == 1
    return bool(ok1 and ok2)


def _log_derivative_identity(m: int) -> bool:
    """D'(0)/D(0) = -sum_k 1/p_k for D = prod_k (s - p_k) with symbolic roots."""
    p = sp.symbols(f"p0:{m}", nonzero=True)
    den = sp.Mul(*[s - pk for pk in p])
    return _equal(sp.diff(den, s).subs(s, 0) / den.subs(s, 0), -sum(1 / pk for pk in p))


def _general_steps(max_generic: int = 8) -> list[Step]:
    """The general-n argument, each step established or cited."""
    n = sp.Symbol("n", integer=True, positive=True)
    k, j = sp.Symbol("k", integer=True, positive=True), sp.Symbol("j", integer=True, nonnegative=True)
    xr = sp.Symbol("x", real=True, nonzero=True)
    generic = all(_generic_order(m) for m in range(1, max_generic + 1))
    angle = (2 * k + n - 1) / (2 * n)                             # in units of pi
    above = sp.simplify(angle - sp.Rational(1, 2))               # k >= 1
    below = sp.simplify(sp.Rational(3, 2) - angle.subs(k, n - j))  # k = n - j <= n
    lhp = bool(above.is_positive) and bool(below.is_positive)
    log_der = all(_log_derivative_identity(m) for m in range(1, 6))
    bounded = bool(sp.simplify(1 - 1 / (1 + xr ** (2 * n))).is_positive)
    rel_f1, rel_f2 = (n - 1) - 1, n - 0
    proper_iff = sp.solve_univariate_inequality(rel_f1 >= 0, n, relational=True)
    return [
        Step(f"generic all-pole Q = a0/D(s) of order n, n = 1..{max_generic}: Q s^2/(1-Q) = a0 s / E(s) "
             "(one s cancelled) and Q/(1-Q) = a0 / (s E(s)), with D - a0 = s E, deg E = n - 1, E(0) = a1",
             generic),
        Step(f"for any n: rel.deg Q s^2/(1-Q) = (n - 1) - 1 = {rel_f1}, rel.deg Q/(1-Q) = {rel_f2}; "
             f"the first is proper iff {proper_iff}", _equal(rel_f1, n - 2)),
        Step(f"Butterworth poles wc exp(j pi (2k+n-1)/(2n)), k = 1..n: angle/pi - 1/2 = {above} > 0 and, with "
             f"k = n - j, 3/2 - angle/pi = {below} > 0, so every pole has Re < 0: D is Hurwitz", lhp),
        Step("a1/D(0) = D'(0)/D(0) = -sum_k 1/p_k (log-derivative, sympy for n = 1..5 with symbolic roots) "
             "= sum_k (-Re p_k)/|p_k|^2 > 0 (conjugate pairs, previous step): E(0) = a1 != 0, so the s of "
             "1 - Q is simple, exactly one s cancels in Q s^2/(1-Q), and Q/(1-Q) has a simple pole at 0",
             log_der and lhp),
        Step("|Q(jw)|^2 = 1/(1 + (w/wc)^(2n)) < 1 for every real w != 0 and every n", bounded),
        Step("maximum modulus principle (Q analytic in Re s >= 0, Q -> 0 at infinity): |Q(s)| < 1 in Re s > 0, "
             "so Q(s) = 1, i.e. s E(s) = 0, has no root with Re s >= 0 other than s = 0: E is Hurwitz for "
             "every n, and both filters are stable apart from the integrator of Q/(1-Q)", bounded and lhp,
             by="cited (maximum modulus) + the sympy steps above"),
    ]


# ------------------------------------------------------------ extensions
def _ccf(expr: sp.Expr) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix, sp.Expr]:
    """Controllable canonical realization of a proper rational function of s."""
    num, den = sp.fraction(sp.cancel(sp.together(expr), extension=True))
    pd = sp.Poly(den, s)
    lead = pd.LC()
    pd, pn = sp.Poly(den / lead, s), sp.Poly(sp.expand(num / lead), s)
    m = pd.degree()
    dq, rem = sp.div(pn, pd) if pn.degree() >= m else (sp.Poly(0, s), pn)
    a_c = pd.all_coeffs()[::-1][:-1]                            # a_0 .. a_{m-1}
    r_c = rem.all_coeffs()[::-1] + [0] * (m - len(rem.all_coeffs()))
    A = sp.zeros(m, m)
    for i in range(m - 1):
        A[i, i + 1] = 1
    for j in range(m):
        A[m - 1, j] = -a_c[j]
    B = sp.zeros(m, 1)
    B[m - 1] = 1
    C = sp.Matrix([[r_c[j] for j in range(m)]])
    return A, B, C, dq.as_expr()


def _loop_charpoly(q: sp.Expr, realization: str) -> sp.Expr:
    """det(sI - A) of the PD + DOB interconnection (plant 1/(alpha s^2)), symbolic."""
    f1, f2 = q * s ** 2 / (1 - q), q / (1 - q)
    blocks = [_ccf(f1), _ccf(-f2)] if realization == "separate" else [_ccf(sp.cancel(s * f2))]
    # States: q~, q~', then the filter states (shared: G_E's and eta).
    sizes = [b[0].shape[0] for b in blocks] if realization == "separate" else [blocks[0][0].shape[0] + 1]
    nx = 2 + sum(sizes)
    X = sp.Matrix(sp.symbols(f"x0:{nx}"))
    y, yd = X[0], X[1]
    u_sig = -(kd * yd + kp * y)                                  # u = -u_fb with r = u_ILC = 0
    xs, off = [], 2
    for sz in sizes:
        xs.append(X[off:off + sz, 0])
        off += sz
    if realization == "separate":
        (A1, B1, C1, D1), (A2, B2, C2, D2) = blocks
        u_dob = (C1 * xs[0])[0] + D1 * y + (C2 * xs[1])[0] + D2 * u_sig
        dots = list(A1 * xs[0] + B1 * y) + list(A2 * xs[1] + B2 * u_sig)
    else:
        # u_DOB = G_E (s q~ - eta), eta' = u  (ilc_analysis.dob.observer docstring)
        (AE, BE, CE, DE), = blocks
        xe, eta = xs[0][:-1, 0], xs[0][-1]
        u_dob = (CE * xe)[0] + (CE * BE)[0] * y
        dots = list(AE * xe + AE * BE * y - BE * eta) + [u_sig]
    rows = [yd, (u_sig - u_dob) / alpha] + dots
    A = sp.Matrix([[sp.diff(rw, xi) for xi in X] for rw in rows])
    return sp.expand((s * sp.eye(nx) - A).det(method="berkowitz"))


def _extension_steps() -> list[Step]:
    beta = 1 / alpha
    mism = derive_eq6(beta=beta)
    expect = (u + alpha * (1 - Q) * d) / (s ** 2 * (alpha * (1 - Q) + Q))
    steps = [Step("inertia mismatch M = alpha M0 with the nominal DOB: q~ = (u + alpha (1-Q) d) / "
                  "(s^2 (alpha (1-Q) + Q)); (6) only at alpha = 1, while q~ -> u/s^2 where Q -> 1 and "
                  "-> (u + alpha d)/(alpha s^2) where Q -> 0", _equal(mism, expect), latex=sp.latex(mism))]
    for n in (2, 3):
        den = butterworth_denominator(n, s / wc)
        q = sp.expand(den.subs(s, 0)) / den
        dpoly = sp.expand(den * wc ** n)
        e_poly = sp.expand((dpoly - dpoly.subs(s, 0)) / s)
        char = sp.expand(s ** 2 * (alpha * (dpoly - dpoly.subs(s, 0)) + dpoly.subs(s, 0)) + (kd * s + kp) * dpoly)
        for real in ("shared", "separate"):
            got = _loop_charpoly(q, real)
            want = char / alpha * (e_poly / sp.Poly(e_poly, s).LC() if real == "separate" else 1)
            same = sp.expand(alpha * (got - want)) == 0             # polynomials: expansion decides
            steps.append(Step(
                f"n = {n}, {real} realization: det(sI - A) = [s^2 (alpha (D - D(0)) + D(0)) + (kd s + kp) D] "
                f"/ alpha" + (" x E(s)/lc(E): the roots of E are extra (cancelled) modes" if real == "separate"
                              else ": no extra modes; at alpha = 1 the modes are the poles of Q and of the PD loop"),
                same, latex=sp.latex(sp.factor(got)) if n == 2 else ""))
    return steps


# ------------------------------------------------------------------ items
def _items(eq3: dict[str, Any], eq5: sp.Expr, eq6: sp.Expr, eq7: sp.Expr, paper_order: OrderResult) -> list[DobItem]:
    p = _printed()
    f1 = paper_order.filters[FILTER_NAMES[0]]
    eq5_ok, eq6_ok, eq7_ok = _equal(p["eq5"], eq5), _equal(p["eq6"], eq6), _equal(p["eq7"], eq7)
    low, high = sp.simplify(eq6.subs(Q, 1)), sp.simplify(eq6.subs(Q, 0))
    limits_ok = _equal(low, p["eq6_low"]) and _equal(high, p["eq6_high"])
    none = "none: the derivation confirms the printed form"
    return [
        DobItem("eq3", "q~ = -u_fb - u_DOB + u_ILC + d",
                f"q~'' = {-ufb - udob + uilc + d}: M0 (q~'' - this) equals (1) with (2) substituted, "
                f"identically, for d = (h - tau_d)/M0 (sympy: {eq3['identity']})", False,
                "The printed (3) is a static map and would make (5)-(7) meaningless; read with q~'' "
                "(OCR dropped the double dot) it is exactly what (1) and (2) give, and every derivation here uses it.",
                "OCR slip, not an error of the paper's algebra"),
        DobItem("eq3_d", "d = M0^-1 (h - tau_d), h = dM q'' + dC q' + dG + F(q') - F0(q'_d)",
                f"d = {eq3['d']}", bool(eq3["identity"]), none),
        DobItem("eq5", str(p["eq5"]), str(eq5), eq5_ok, none if eq5_ok else
                "The printed (5) does not follow from the block diagram d^ = Q (s^2 q~ - (u - u_DOB))."),
        DobItem("eq6", str(p["eq6"]), str(eq6), eq6_ok, none if eq6_ok else "The printed (6) does not follow."),
        DobItem("eq6_limits", "Q ~ 1: q~ ~ u/s^2 (printed '1/c^2', OCR); Q ~ 0: q~ = (u + d)/s^2",
                f"Q = 1: {low}; Q = 0: {high}", limits_ok, none,
                "only at alpha = 1: with an inertia mismatch the high-frequency limit is (u + alpha d)/(alpha s^2)"),
        DobItem("eq7", str(p["eq7"]), str(eq7), eq7_ok, none if eq7_ok else "The printed (7) does not follow."),
        DobItem("remark_filters", "both Q s/(1-Q) and Q/(1-Q) are proper",
                f"(5) needs Q s^2/(1-Q) (relative degree n - 2: {f1.relative_degree} for the paper's n = 2, "
                f"biproper) and Q/(1-Q) (relative degree n, strictly proper, a simple pole at s = 0)", False,
                "The remark checks Q s/(1-Q), proper already for rel.deg Q >= 1, not the Q s^2/(1-Q) that (5) "
                "realizes, proper only for rel.deg Q >= 2; with the paper's Q it is biproper, so q~ reaches u_DOB "
                "with a direct feedthrough of wc^2 (8.9e3 1/s^2 at 15 Hz, 3.6e4 at 30 Hz), and the remark is "
                "silent on the integrator of Q/(1-Q), which is only stable inside the closed loop.",
                "the missing exponent may be an OCR slip; (5) as printed has s^2"),
        DobItem("dob_Q_reldeg", "Q_DOB is a low-pass filter with a relative degree greater than 2",
                "both filters of (5) are proper iff rel.deg Q >= 2 (Q s^2/(1-Q) strictly proper iff >= 3); "
                f"the paper's second-order Butterworth has relative degree {paper_order.q_relative_degree}", False,
                "The text's requirement (> 2) excludes the paper's own filter (relative degree 2), which is "
                "nevertheless realizable: the correct condition is >= 2; > 2 would only buy a strictly proper "
                "Q s^2/(1-Q), i.e. no direct feedthrough of q~ (and its encoder noise) into u_DOB."),
    ]


@functools.lru_cache(maxsize=None)
@cached_proof('dob_properness', modules=['proofs.dob_properness', 'ilc_analysis.systems.symbolic'],
              recheck=recheck_dob, inputs=lambda *, max_order=4: max_order)
def prove(*, max_order: int = 4) -> DobProof:
    """Derive (3), (5), (6), (7) and establish the filters' properties.

    Parameters
    ----------
    max_order : int, keyword-only
        Butterworth orders 1..max_order are treated exactly (2 <= max_order <= 6;
        at n = 7 sympy cannot reduce cos(pi/7) and the identity check fails).

    Returns
    -------
    DobProof
        ``proven`` is True when every step was established (agreement with
        the paper is reported per item, separately).

    References
    ----------
    The paper's eqs. (1)-(7) and the Remark after (5).
    """
    if not (isinstance(max_order, int) and 2 <= max_order <= 6):
        raise ValueError(f"max_order: expected an integer in [2, 6], got {max_order!r}")
    eq3 = _derive_eq3()
    eq5, eq6, eq7 = derive_eq5(), derive_eq6(), derive_eq7()
    orders = [order_result(n) for n in range(1, max_order + 1)]
    general = _general_steps()
    extensions = _extension_steps()
    items = _items(eq3, eq5, eq6, eq7, orders[1])
    derivation = [
        Step("(1) with (2), one joint, q'' = q_d'' - q~'':", bool(eq3["identity"]),
             latex=r"\ddot{\tilde q} = " + sp.latex(-ufb - udob + uilc + d)),
        Step("DOB block diagram: the nominal plant s^2 q~ = (u - u_DOB) + d gives the estimate "
             "d^ = Q (s^2 q~ - (u - u_DOB)); with u_DOB = d^, solving for u_DOB:", True, latex=sp.latex(eq5)),
        Step("closing (5) around s^2 q~ = u - u_DOB + d:", True, latex=r"\tilde q = " + sp.latex(eq6)),
        Step("adding (4), u = u_ILC - u_fb:", True, latex=r"\tilde q = " + sp.latex(eq7)),
        Step("Butterworth orders: see the table; general n: see below.", all(o.proven for o in orders)),
    ]
    proven = (bool(eq3["identity"]) and all(o.proven for o in orders) and all(g.holds for g in general)
              and all(e.holds for e in extensions))
    return DobProof(proven, items, orders, general, extensions, derivation, list(NOTES))


#: Interpretation of the established facts for the realization (not claims of the paper).
NOTES = (
    "Q/(1-Q) = D(0)/(s E(s)) has a simple pole at s = 0: it integrates u = u_ILC - u_fb.  Realized on its own "
    "it is only marginally stable (a constant u ramps its state, any bias drifts), so it may run only inside "
    "the closed loop, whose modes at alpha = 1 are the poles of Q and of the PD loop (extensions above).  It must be "
    "realized once, structurally (eta' = u), so that a discretization keeps it at exactly z = 1; forming "
    "1 - Q(z) numerically would put it at 1 +/- roundoff.",
    "Q s^2/(1-Q) = D(0) s / E(s): the s of 1 - Q cancels one of the s^2, so no pole at 0 remains and the "
    "filter has a zero at s = 0 (zero DC gain: a constant offset of q~ produces no u_DOB).",
    "Realizing the two filters separately duplicates the n - 1 roots of E; one copy of each is unobservable "
    "from u_DOB and stays in the loop as a cancelled mode (stable, since E is Hurwitz).",
)


def main(argv: list[str] | None = None) -> int:
    """Print the proof (Markdown, or JSON with ``--json``); exit 0 when proven."""
    ap = argparse.ArgumentParser(prog="python -m proofs.dob_properness", description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print the JSON object instead of Markdown")
    ap.add_argument("--max-order", type=int, default=4, help="Butterworth orders 1..N treated exactly (2..6)")
    args = ap.parse_args(argv)
    proof = prove(max_order=args.max_order)
    sys.stdout.write(json.dumps(proof.to_dict(), indent=2) + "\n" if args.json else proof.to_markdown())
    return 0 if proof.proven else 1


if __name__ == "__main__":
    raise SystemExit(main())
