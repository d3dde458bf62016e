"""ILC error propagation, derived (sympy): trial-to-trial operators, limits,
learning filters and the relative degree the robust filters need.

Run ``python -m proofs.ilc_error_propagation [--json]``.

The plant seen by each ILC comes from (7), which the DOB proof derives
from (3), (4) and (6):  q~ = G (u_ILC + (kd s + kp) r + (1 - Q_DOB) d),
so e = P v + d' with a *positive* P: P = G_bar (v = u_ILC, eq. 8) or
P = Gr_bar (v = r, eq. 9).  The printed update laws are then iterated
symbolically, with SISO LTI operators as commuting symbols and z the
one-step advance of e(k+1):

    v^{j+1} = Q (v^j + L z e^j)            (as printed)
    e^{j+1} = P v^{j+1} + d'.

Nothing of the printed conditions or limits is assumed: they are only
compared with what the algebra gives.
"""

from __future__ import annotations

import functools
from dataclasses import asdict, dataclass
from typing import Any

import sympy as sp

from ilc_analysis.systems.symbolic import relative_degree
from proofs import appendix_lemma
from proofs._cli import proof_main

from proofs.cache import cached_proof
from proofs.recheck import recheck_ilc

__all__ = ["IlcItem", "IlcProof", "prove", "main", "trial_operator"]

P, Q, L, z, d = sp.symbols("P Q L z d_prime")
e_j, v_j = sp.symbols("e_j v_j")
s, kp, kd, QD, u_ilc, r, dist = sp.symbols("s k_p k_d Q_DOB u_ILC r d")


@dataclass(frozen=True)
class IlcItem:
    """One printed-vs-derived comparison of the ILC section."""

    id: str
    printed: str
    derived: str
    agrees_with_paper: bool
    note: str = ""


@dataclass(frozen=True)
class IlcProof:
    """Derived operators, limits and the items."""

    proven: bool
    operators: dict[str, str]
    items: list[IlcItem]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"proven": self.proven, "operators": self.operators, "items": [asdict(i) for i in self.items]}

    def to_markdown(self) -> str:
        """Readable summary (Markdown)."""
        out = ["# ILC error propagation (sympy)", "", "| operator | derived |", "|---|---|"]
        out += [f"| {k} | `{v}` |" for k, v in self.operators.items()]
        out += ["", "| id | printed | derived | agrees |", "|---|---|---|---|"]
        out += [f"| {i.id} | {i.printed} | {i.derived} | {'yes' if i.agrees_with_paper else '**no**'} |"
                for i in self.items]
        return "\n".join(out) + "\n"


def _eq(a: sp.Expr, b: sp.Expr) -> bool:
    return sp.simplify(sp.together(a - b)) == 0


def trial_operator(sign: int) -> tuple[sp.Expr, sp.Expr]:
    """(E, F) with e^{j+1} = E e^j + F d' for v^{j+1} = Q (v^j + sign L z e^j)."""
    v_next = Q * (v_j + sign * L * z * e_j)
    e_next = sp.expand(P * v_next + d)
    e_next = e_next.subs(v_j, (e_j - d) / P)            # e^j = P v^j + d'
    e_next = sp.expand(e_next)
    E = sp.factor(e_next.coeff(e_j))
    F = sp.factor(sp.expand(e_next - E * e_j).coeff(d))
    assert _eq(e_next, E * e_j + F * d)
    return E, F


def _plants() -> dict[str, sp.Expr]:
    """(7) solved for q~ and the two plants of (8), (9) as rational functions of s."""
    qt = sp.Symbol("qt")
    # s^2 q~ = u_i + (1 - Q_DOB) d  (eq. 6), u_i = u_ILC - u_fb,
    # u_fb = -[kd s (r - q~) + kp (r - q~)]  (eq. 4)
    u_fb = -(kd * s * (r - qt) + kp * (r - qt))
    sol = sp.solve(sp.Eq(s ** 2 * qt, u_ilc - u_fb + (1 - QD) * dist), qt)[0]
    G = sp.factor(sp.diff(sol, u_ilc))
    Gr = sp.factor(sp.diff(sol, r))
    return {"q_tilde": sol, "G": G, "Gr": Gr}


def _update_items(E_pr: sp.Expr, E_der: sp.Expr) -> list[IlcItem]:
    return [
        IlcItem("ilc_ctrl_update", "u^{j+1}(k) = Q_t (u^j(k) + L_t q~^j(k+1)), L_t = G_bar^-1",
                "u^{j+1}(k) = Q_t (u^j(k) - L_t q~^j(k+1)), L_t = (z G_bar)^-1",
                False, f"with q~ = +G_bar u_ILC (eq. 8) the printed '+' gives the operator {E_pr} (> 1 where Q ~ 1); "
                       f"the '-' law gives {E_der}, the form of the printed condition"),
        IlcItem("ilc_cmd_update", "q^{j+1}(k) = Q_r (r^j(k) + L_r q~^j(k+1)), L_r = Gr_bar^-1",
                "r^{j+1}(k) = Q_r (r^j(k) - L_r q~^j(k+1)), L_r = (z Gr_bar)^-1",
                False, "the printed left side names q (read r, a typo) and the sign is '+' although "
                       "q~ = +Gr_bar r (eq. 9): same sign error as the control-based law"),
    ]


def _condition_items(E_pr: sp.Expr, F_pr: sp.Expr, E_der: sp.Expr, F_der: sp.Expr) -> list[IlcItem]:
    cond_printed = Q * (1 - z * L * P)
    lim_printed = (1 - Q) / (1 - Q * (1 - z * L * P))
    lim_pr = sp.factor(F_pr / (1 - E_pr))
    lim_der = sp.factor(F_der / (1 - E_der))
    out = []
    for kind, plant in (("ctrl", "G_bar"), ("cmd", "Gr_bar")):
        out.append(IlcItem(
            f"ilc_{kind}_condition", f"||Q (1 - z L {plant})||_inf < 1",
            f"||{E_pr}||_inf < 1 (printed law); ||{E_der}||_inf < 1 (sign-corrected law)",
            _eq(cond_printed, E_pr),
            f"the printed condition is exact for the sign-corrected law (sympy: {_eq(cond_printed, E_der)}) "
            f"but not for the printed one"))
        out.append(IlcItem(
            f"ilc_{kind}_limit", f"q~^inf = (1 - Q)/(1 - Q (1 - z L {plant})) d'",
            f"{lim_pr} (printed law); {lim_der} (sign-corrected law)",
            _eq(lim_printed, lim_pr),
            f"the printed limit is the fixed point of the sign-corrected law (sympy: {_eq(lim_printed, lim_der)})"))
    return out


def _filter_items(G_bar: sp.Expr, Gr_bar: sp.Expr, zz: sp.Symbol) -> list[IlcItem]:
    items = []
    for kind, plant, name, printed_q in (("ctrl", G_bar, "G_bar", "larger than one"),
                                         ("cmd", Gr_bar, "Gr_bar", "greater than two")):
        rd_p = relative_degree(plant, zz)
        residual = sp.simplify(1 - zz * (1 / plant) * plant)        # 1 - z L P with L = P^-1
        exact = sp.simplify(1 - zz * (1 / (zz * plant)) * plant)    # with L = (z P)^-1
        items.append(IlcItem(
            f"ilc_{kind}_learning_filter", f"L = {name}^-1 (plant inversion, 'fastest convergence')",
            f"1 - z L P = {residual} with the printed L; = {exact} only for L = (z {name})^-1",
            False, "with the advance e(k+1) the printed inverse is one sample early: the nominal error "
                   "operator is Q(1 - z), not 0, so no one-iteration convergence"))
        rd_printed_l = relative_degree(zz / plant, zz)               # z L with L = P^-1
        rd_derived_l = relative_degree(1 / plant, zz)                # z L with L = (zP)^-1
        need_pr, need_der = -rd_printed_l, -rd_derived_l
        printed_min = 2 if kind == "ctrl" else 3
        items.append(IlcItem(
            f"ilc_{kind}_Q_reldeg", f"Q_{'t' if kind == 'ctrl' else 'r'} has relative degree {printed_q} "
                                    f"(>= {printed_min}) so that Q z L is causal",
            f"rel.deg {name} = {rd_p}; Q z L causal iff rel.deg Q >= {need_pr} (printed L), "
            f">= {need_der} (L = (z {name})^-1)",
            printed_min == need_pr,
            "" if printed_min == need_pr else
            f"the printed requirement is stricter than needed ({printed_min} vs {need_pr}); "
            "offline (whole-trial) filtering needs none"))
    return items


@functools.lru_cache(maxsize=None)
@cached_proof('ilc_error_propagation', modules=['proofs.ilc_error_propagation', 'proofs.appendix_lemma', 'ilc_analysis.systems.symbolic'],
              recheck=recheck_ilc)
def prove() -> IlcProof:
    """Derive the ILC operators and compare with the printed section.

    Returns
    -------
    IlcProof
        ``proven`` is True when every derivation step succeeded (it says
        nothing about agreement with the paper, which is per item).

    References
    ----------
    The paper's Section III (control- and command-based ILC); Bristow,
    Tharayil and Alleyne, IEEE Control Systems 26(3), 2006 (ILC conditions).
    """
    plants = _plants()
    E_pr, F_pr = trial_operator(+1)
    E_der, F_der = trial_operator(-1)
    lemma = appendix_lemma._derive()
    zz = appendix_lemma.z
    G_printed = 1 / (s ** 2 + kd * s + kp)
    Gr_printed = (kd * s + kp) / (s ** 2 + kd * s + kp)
    items = [
        IlcItem("eq9", "Gr(s) = (kd s + kp)/(s^2 + kd s + kp), q~ = Gr r + d'", f"Gr(s) = {plants['Gr']}",
                _eq(plants["Gr"], Gr_printed), "from (7) with u_ILC = 0; G(s) = "
                f"{plants['G']} (sympy equal to the printed G: {_eq(plants['G'], G_printed)})"),
        *_update_items(E_pr, E_der),
        *_condition_items(E_pr, F_pr, E_der, F_der),
        *_filter_items(lemma["G_bar"], lemma["Gr_bar"], zz),
    ]
    ops = {"plant_sign": "+ (q~ = +P v + d')", "E_printed_law": str(E_pr), "F_printed_law": str(F_pr),
           "E_derived_law": str(E_der), "F_derived_law": str(F_der),
           "e_inf_derived_law": str(sp.factor(F_der / (1 - E_der))),
           "G(s)": str(plants["G"]), "Gr(s)": str(plants["Gr"])}
    proven = _eq(plants["G"], G_printed) and _eq(E_der, Q * (1 - z * L * P)) and _eq(F_der, 1 - Q)
    return IlcProof(bool(proven), ops, items)


def main(argv: list[str] | None = None) -> int:
    """Print the proof (Markdown, or JSON with ``--json``); exit 0 when proven."""
    return proof_main(argv, prog="python -m proofs.ilc_error_propagation", doc=__doc__, prove=prove)


if __name__ == "__main__":
    raise SystemExit(main())
