"""Robust monotonicity of gradient and norm-optimal ILC, derived (sympy).

Run ``python -m proofs.robust_monotone [--json]``.

Setting (textbook sign, e = r - y; :mod:`ilc_analysis.ilc.laws`,
:mod:`ilc_analysis.ilc.norm_optimal`): the true plant is P = P_nom U with U the
multiplicative uncertainty.  On the infinite-trial (Toeplitz-symbol) level,
at every frequency the trial-to-trial factor is

* gradient,      v+ = v + beta P_nom^* e:        E = 1 - a U,                 a = beta |P_nom|^2 > 0,
* norm-optimal,  H dv = w_e P_nom^* e - w_v v:    E = (a + w_dv - a U)/(a + c), a = w_e |P_nom|^2 > 0,
                                                   c = w_dv + w_v.

Derived here, with U = x + i y and every parameter a positive real symbol::

    G1  |1 - a U|^2 - 1 = a^2 (|U - 1/a|^2 - 1/a^2): monotone iff U lies in the
        open disc of centre 1/a and radius 1/a (exact, frequency-wise).
    G2  nominal (U = 1): |1 - a| < 1 iff 0 < a < 2, i.e. beta |P_nom|^2 < 2.
    G3  if a <= 1 and |U - 1| < 1, then |U - 1/a| <= |U - 1| + (1/a - 1) < 1/a:
        beta ||P_nom||_inf^2 <= 1 and a relative model error |1 - P/P_nom| < 1
        suffice for robust monotone convergence.
    N1  |a + w_dv - a U|^2 - (a + c)^2 = a^2 (|U - (1 + w_dv/a)|^2 - (1 + c/a)^2):
        monotone iff U lies in the open disc of centre 1 + w_dv/a, radius 1 + c/a.
    N2  nominal (U = 1): |E| = w_dv/(a + c) < 1 for every a > 0 (any weights).
    N3  |U - 1| < 1 implies |U - 1 - w_dv/a| < 1 + w_dv/a <= 1 + c/a: a relative
        model error below 1 suffices for every choice of weights.
    Q   a robust filter with |Q| <= 1 keeps each condition sufficient (|Q E| <= |E|).

These are the conditions ``ilc_analysis.verdicts.law_convergence`` evaluates numerically
(certified) on each plant of the plant set; the lifted, finite-trial bounds
are computed separately.

References
----------
Owens, Iterative Learning Control (Springer, 2016), ch. 7-9; Owens, Hatonen
and Daley, Int. J. Adaptive Control Signal Process. 23 (2009).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import sympy as sp

from proofs._cli import proof_main

__all__ = ["Item", "RobustMonotoneProof", "prove", "main"]

x, y = sp.symbols("x y", real=True)
a, wdv, wv, beta = sp.symbols("a w_dv w_v beta", positive=True)
U = x + sp.I * y


@dataclass(frozen=True)
class Item:
    """One derived statement and whether sympy established it."""

    id: str
    statement: str
    proven: bool


@dataclass(frozen=True)
class RobustMonotoneProof:
    """All items."""

    proven: bool
    items: list[Item]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"proven": self.proven, "items": [asdict(i) for i in self.items]}

    def to_markdown(self) -> str:
        """Readable summary (Markdown)."""
        out = ["# Robust monotonicity of gradient and norm-optimal ILC (sympy)", "", "| id | statement | proven |",
               "|---|---|---|"]
        out += [f"| {i.id} | {i.statement} | {'yes' if i.proven else '**no**'} |" for i in self.items]
        return "\n".join(out) + "\n"


def _abs2(w: sp.Expr) -> sp.Expr:
    return sp.expand(w * sp.conjugate(w))


def _zero(expr: sp.Expr) -> bool:
    return sp.simplify(sp.expand(expr)) == 0


def prove() -> RobustMonotoneProof:
    """Establish G1-G3, N1-N3 and Q (see the module docstring)."""
    c = wdv + wv
    items = []
    g1 = _abs2(1 - a * U) - 1 - a ** 2 * (_abs2(U - 1 / a) - 1 / a ** 2)
    items.append(Item("G1", "|1 - aU|^2 - 1 = a^2 (|U - 1/a|^2 - 1/a^2)", _zero(g1)))
    s = sp.symbols("s", real=True)
    sol = sp.solve_univariate_inequality(sp.Abs(1 - s) < 1, s, relational=False)
    items.append(Item("G2", "|1 - a| < 1 iff 0 < a < 2", sol == sp.Interval.open(0, 2)))
    # G3: for 0 < a <= 1, |1 - 1/a| = 1/a - 1 and (1/a - 1) + 1 = 1/a (triangle inequality closes the disc).
    a1 = sp.symbols("a1", positive=True)
    g3 = sp.simplify(sp.Abs(1 - 1 / a1).subs(a1, 1 / (1 + sp.Symbol("t", nonnegative=True))) -
                     sp.Symbol("t", nonnegative=True)) == 0
    items.append(Item("G3", "a <= 1 and |U - 1| < 1 imply |U - 1/a| < 1/a", bool(g3)))
    n1 = (_abs2(a + wdv - a * U) - (a + c) ** 2) - a ** 2 * (_abs2(U - (1 + wdv / a)) - (1 + c / a) ** 2)
    items.append(Item("N1", "|a + w_dv - aU|^2 - (a + c)^2 = a^2 (|U - 1 - w_dv/a|^2 - (1 + c/a)^2)", _zero(n1)))
    n2 = sp.simplify((a + c) - wdv)              # = a + w_v > 0
    items.append(Item("N2", "U = 1: |E| = w_dv/(a + c) < 1", bool(n2.is_positive)))
    n3 = sp.simplify((1 + c / a) - (1 + wdv / a))     # = w_v/a >= 0: the N1 disc contains |U - 1| < 1
    items.append(Item("N3", "|U - 1| < 1 implies |U - 1 - w_dv/a| < 1 + c/a", bool(n3.is_nonnegative)))
    qa, qb = sp.symbols("q e", nonnegative=True)
    items.append(Item("Q", "|Q| <= 1 implies |Q E| <= |E|",
                      bool(sp.simplify(qb - qa * qb).subs(qa, 1 - sp.Symbol("r", nonnegative=True)).is_nonnegative)))
    return RobustMonotoneProof(all(i.proven for i in items), items)


def main(argv: list[str] | None = None) -> int:
    """``python -m proofs.robust_monotone [--json]``; exit 0 when proven."""
    return proof_main(argv, prog="python -m proofs.robust_monotone", doc=__doc__, prove=prove)


if __name__ == "__main__":
    raise SystemExit(main())
