"""Converged error of ILC with a robust filter: repetitive residual and amplified noise (sympy).

Run ``python -m proofs.q_design_error [--json]``.

Setting (textbook sign, per frequency w on the unit circle, every operator
an LTI symbol, i.e. the periodic / infinite-trial limit of the lifted
Toeplitz operators): trial j has the error and the update

    e_j = e0 - G v_j + n_j,        v_{j+1} = Q (v_j + L e_j),

with e0 the repetitive error (the error without learning), n_j the
non-repetitive part, independent across trials, zero mean, spectrum S_n.
The toolkit's code writes the same loop as e = P v + d and
v+ = Q (v + s K e) (:mod:`ilc_analysis.ilc.convergence`, s = -1 for the derived law):
the map is G = -P, L = s K.

Derived here (complex symbols written as x + i y with real x, y; every
identity is an exact sympy equality)::

    R1  the fixed point of the noise-free recursion, v* = Q (v* + L (e0 - G v*)),
        is v* = (1 - Q + Q L G)^{-1} Q L e0, and the converged residual
        e_inf = e0 - G v* = [1 - G (1 - Q + Q L G)^{-1} Q L] e0 = (1 - Q)/(1 - Q + Q L G) e0.
    R2  in the code's convention (G = -P, L = s K) the same residual is
        (1 - Q)/(1 - Q (1 + s K P)) e0 = (1 - Q)/(1 - E) e0 with E the code's error operator.
    N1  the deviation w_j = v_j - v* obeys w_{j+1} = A w_j + Q L n_j with
        A = Q (1 - L G), and e_j - e_inf = n_j - G w_j.
    N2  |A w + B n|^2 = |A|^2 |w|^2 + |B|^2 |n|^2 + 2 Re(A w conj(B n)) (B = Q L); w_j depends
        on n_0 .. n_{j-1} only, so the cross term has zero mean and the trial-to-trial
        variance obeys S_w,j+1 = |A|^2 S_w,j + |Q L|^2 S_n.  Its fixed point (reached
        geometrically iff |A| < 1: the series sum_k |A|^(2k) converges to 1/(1 - |A|^2))
        is S_w = |Q L|^2 S_n / (1 - |A|^2).
    N3  likewise E|n_j - G w_j|^2 = S_n + |G|^2 S_w, so the trial-stationary error spectrum is
        S_e = e_inf spectrum + S_n (1 + |G Q L|^2 / (1 - |Q (1 - L G)|^2)).
    N4  Q = 1: the amplification is 1 + |G L|^2 / (1 - |1 - L G|^2).
    N5  for |A| < 1 the amplification is >= 1 (the added term is a ratio of a square
        and a positive number); for |A| >= 1 the variance recursion has no finite fixed point.

These are the formulas :mod:`ilc_analysis.design.q_cutoff` evaluates on the sampled loop.

References
----------
Bristow, Tharayil and Alleyne, IEEE Control Systems Magazine 26(3), 2006,
eq. (6)-(8) (converged error); Longman, Int. J. Control 73(10), 2000
(noise amplification of ILC).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import sympy as sp

from proofs._cli import proof_main

__all__ = ["Item", "QDesignErrorProof", "prove", "main"]


def _cplx(name: str) -> sp.Expr:
    re, im = sp.symbols(f"{name}_re {name}_im", real=True)
    return re + sp.I * im


G, Q, L, E0, N, W = (_cplx(n) for n in ("G", "Q", "L", "e0", "n", "w"))
P, K = _cplx("P"), _cplx("K")
s = sp.Symbol("s", real=True)
S_n = sp.Symbol("S_n", positive=True)


@dataclass(frozen=True)
class Item:
    """One derived statement and whether sympy established it."""

    id: str
    statement: str
    proven: bool


@dataclass(frozen=True)
class QDesignErrorProof:
    """All items."""

    proven: bool
    items: list[Item]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"proven": self.proven, "items": [asdict(i) for i in self.items]}

    def to_markdown(self) -> str:
        """Readable summary (Markdown)."""
        out = ["# Converged ILC error: repetitive residual and amplified noise (sympy)", "",
               "| id | statement | proven |", "|---|---|---|"]
        out += [f"| {i.id} | {i.statement} | {'yes' if i.proven else '**no**'} |" for i in self.items]
        return "\n".join(out) + "\n"


def _abs2(z: sp.Expr) -> sp.Expr:
    return sp.expand(z * sp.conjugate(z))


def _zero(expr: sp.Expr) -> bool:
    return sp.simplify(sp.together(sp.expand(expr))) == 0


def _fixed_point() -> tuple[sp.Expr, list[Item]]:
    v = sp.Symbol("v")
    sol = sp.solve(sp.Eq(v, Q * (v + L * (E0 - G * v))), v)
    v_star = sol[0] if len(sol) == 1 else sp.nan
    e_inf = E0 - G * v_star
    brief = (1 - G * Q * L / (1 - Q + Q * L * G)) * E0
    items = [Item("R1", "v* = (1 - Q + QLG)^-1 QL e0 and e_inf = [1 - G (1 - Q + QLG)^-1 QL] e0 = (1-Q)/(1-Q+QLG) e0",
                  len(sol) == 1 and _zero(v_star - Q * L * E0 / (1 - Q + Q * L * G)) and _zero(e_inf - brief)
                  and _zero(e_inf - (1 - Q) / (1 - Q + Q * L * G) * E0))]
    code = ((1 - Q) / (1 - Q + Q * L * G) * E0).subs({G: -P, L: s * K}, simultaneous=True)
    items.append(Item("R2", "with G = -P, L = sK: e_inf = (1 - Q)/(1 - Q (1 + sKP)) e0 (the code's (1-Q)/(1-E))",
                      _zero(code - (1 - Q) / (1 - Q * (1 + s * K * P)) * E0)))
    return v_star, items


def _noise_items(v_star: sp.Expr) -> list[Item]:
    a_op, b_op = Q * (1 - L * G), Q * L
    v_next = Q * ((v_star + W) + L * (E0 - G * (v_star + W) + N))
    n1 = _zero(v_next - v_star - (a_op * W + b_op * N))
    e_dev = (E0 - G * (v_star + W) + N) - (E0 - G * v_star)
    n1 = n1 and _zero(e_dev - (N - G * W))
    cross = 2 * sp.re(sp.expand(a_op * W * sp.conjugate(b_op * N)))
    n2a = _zero(_abs2(a_op * W + b_op * N) - (_abs2(a_op) * _abs2(W) + _abs2(b_op) * _abs2(N) + cross))
    r, k = sp.Symbol("r", positive=True), sp.Symbol("k", integer=True, nonnegative=True)
    series = sp.summation(r ** k, (k, 0, sp.oo))       # r = |A|^2: converges iff r < 1
    n2b = _zero(sp.piecewise_fold(series).args[0][0] - 1 / (1 - r)) if isinstance(series, sp.Piecewise) else False
    a2, b2 = sp.symbols("a2 b2", nonnegative=True)
    s_w = sp.solve(sp.Eq(sp.Symbol("S_w"), a2 * sp.Symbol("S_w") + b2 * S_n), sp.Symbol("S_w"))
    n2c = len(s_w) == 1 and _zero(s_w[0] - b2 * S_n / (1 - a2))
    cross_e = 2 * sp.re(sp.expand(N * sp.conjugate(-G * W)))
    n3a = _zero(_abs2(N - G * W) - (_abs2(N) + _abs2(G) * _abs2(W) + cross_e))
    s_e = S_n + _abs2(G) * (_abs2(b_op) * S_n / (1 - _abs2(a_op)))
    n3 = n3a and _zero(s_e - S_n * (1 + _abs2(G * Q * L) / (1 - _abs2(Q * (1 - L * G)))))
    q_re, q_im = sp.symbols("Q_re Q_im", real=True)
    q1 = _zero((s_e / S_n).subs({q_re: 1, q_im: 0}) - (1 + _abs2(G * L) / (1 - _abs2(1 - L * G))))
    n5 = (_zero(_abs2(G * Q * L) - _abs2(G) * _abs2(Q) * _abs2(L))
          and all(bool(_abs2(z).is_nonnegative) for z in (G, Q, L)))
    return [Item("N1", "w = v - v*: w+ = Q(1 - LG) w + QL n, and e - e_inf = n - G w", n1),
            Item("N2", "|Aw + Bn|^2 = |A|^2|w|^2 + |B|^2|n|^2 + 2Re(Aw conj(Bn)); sum_k r^k = 1/(1-r) (r<1); "
                       "S_w = |QL|^2 S_n/(1 - |A|^2)", n2a and n2b and n2c),
            Item("N3", "S_e - |e_inf|^2 = S_n (1 + |GQL|^2/(1 - |Q(1-LG)|^2))", n3),
            Item("N4", "Q = 1: amplification 1 + |GL|^2/(1 - |1 - LG|^2)", q1),
            Item("N5", "|Q(1-LG)| < 1: |GQL|^2 = |G|^2|Q|^2|L|^2 >= 0 over a positive denominator, amplification >= 1",
                 n5)]


def prove() -> QDesignErrorProof:
    """Establish R1, R2, N1-N5 (see the module docstring)."""
    v_star, items = _fixed_point()
    items += _noise_items(v_star)
    return QDesignErrorProof(all(i.proven for i in items), items)


def main(argv: list[str] | None = None) -> int:
    """``python -m proofs.q_design_error [--json]``; exit 0 when proven."""
    return proof_main(argv, prog="python -m proofs.q_design_error", doc=__doc__, prove=prove)


if __name__ == "__main__":
    raise SystemExit(main())
