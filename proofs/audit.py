"""The equation audit: every checked printed equation against its derivation.

Run ``python -m proofs.audit [--json]`` or ``ctilc audit``.

Items come from the three proofs and are not recomputed here:
:mod:`proofs.appendix_lemma` (eq10, lemma_G, lemma_Gr),
:mod:`proofs.dob_properness` (eq3, eq5, eq6, eq7, dob_Q_reldeg, ...) and
:mod:`proofs.ilc_error_propagation` (eq9 and the ILC items).  For each
disagreement, ``consequence`` states what the printed form would do,
demonstrated numerically on the lifted linear loop of joint 1 (the
paper's gains, T = 1 ms, robust filter 20 Hz, nominal impulse-invariant
plant, a smooth 3 Hz test error of 1 mrad).
"""

from __future__ import annotations

import argparse
import functools
import json
import sys
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ilc_analysis import paper
from ilc_analysis.systems.discretize import impulse_invariant
from ilc_analysis.ilc.convergence import convergence, default_law, error_operator, simulate_trials
from ilc_analysis.systems.pd_loops import PdGains, loop_G, loop_Gr
from ilc_analysis.norms.certified import linf_norm

__all__ = ["AuditItem", "audit", "REQUIRED_IDS", "main", "to_markdown", "math_of"]

REQUIRED_IDS = ("eq3", "eq5", "eq6", "eq7", "eq9", "eq10", "lemma_G", "lemma_Gr", "dob_Q_reldeg",
                "ilc_ctrl_update", "ilc_cmd_update", "ilc_ctrl_condition", "ilc_cmd_condition",
                "ilc_ctrl_limit", "ilc_cmd_limit", "ilc_ctrl_Q_reldeg", "ilc_cmd_Q_reldeg")
CONFIRMED = "none: the derivation confirms the printed form"


@dataclass(frozen=True)
class AuditItem:
    """One audited equation."""

    id: str
    printed: str
    derived: str
    agrees_with_paper: bool
    consequence: str
    source: str
    note: str = ""


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def _seq(errors: np.ndarray) -> str:
    return "[" + ", ".join("inf" if not np.isfinite(v) else f"{v * 1e3:.4g}" for v in map(_rms, errors)) + "] mrad"


@functools.lru_cache(maxsize=1)
def _demo() -> dict[str, Any]:
    """Numeric demonstrations on the lifted nominal loop of joint 1."""
    dt = paper.SAMPLING_PERIOD_S
    gains = PdGains(kp=paper.KP[0], kd=paper.KD[0])
    t = np.arange(2001) * dt
    d = 1e-3 * np.sin(2 * np.pi * 3.0 * t) * np.sin(np.pi * t / t[-1]) ** 2
    out: dict[str, Any] = {}
    for kind, loop in (("ctrl", loop_G), ("cmd", loop_Gr)):
        p = impulse_invariant(loop(gains), dt)
        laws = {v: default_law("control" if kind == "ctrl" else "command", p, order=2,
                               cutoff_hz=paper.ROBUST_CUTOFF_HZ[0], variant=v) for v in ("derived", "printed")}
        dd = d[: d.size - 1 + laws["derived"].k.advance]
        dp = d[: d.size - 1 + laws["printed"].k.advance]
        # The printed L with the corrected sign: L = P^-1 on e(k+1), sign -1.
        mixed = type(laws["printed"])(laws["printed"].ilc_type, laws["printed"].q, laws["printed"].k,
                                      laws["printed"].k_filter, -1.0)
        out[kind] = {
            "derived": simulate_trials(laws["derived"], p, dd, 5),
            "printed": simulate_trials(laws["printed"], p, dp, 5),
            "mixed": simulate_trials(mixed, p, dp, 40),
            "derived_long": simulate_trials(laws["derived"], p, dd, 40),
            "norm_printed_law": convergence(laws["printed"], p).hinf,
            "norm_printed_condition": linf_norm(error_operator(mixed, p)).value,
            "norm_derived": convergence(laws["derived"], p).hinf,
        }
    return out


def _consequence(item_id: str) -> str | None:
    kind = "ctrl" if "_ctrl_" in item_id else "cmd" if "_cmd_" in item_id else None
    if kind is None:
        return None
    x = _demo()[kind]
    if item_id.endswith("_update"):
        return (f"on the lifted nominal loop (joint 1) the printed law gives RMS(e^0..e^5) = {_seq(x['printed'])}: "
                f"||Q(1 + zLP)||_inf = {x['norm_printed_law']:.4f}, the error doubles every trial; the derived law "
                f"gives {_seq(x['derived'])} (||E||_inf = {x['norm_derived']:.2e})")
    if item_id.endswith("_condition"):
        return (f"the printed condition evaluates to {x['norm_printed_condition']:.4f} < 1 (claims convergence) "
                f"while the printed law's true operator has norm {x['norm_printed_law']:.4f} and diverges "
                f"({_seq(x['printed'])}); the toolkit evaluates the printed condition for the sign-corrected law")
    if item_id.endswith("_limit"):
        return (f"under the printed law there is no limit ({_seq(x['printed'])}); under the sign-corrected law the "
                f"printed formula is the fixed point: after 40 trials RMS = {_rms(x['mixed'][-1]) * 1e3:.4g} mrad")
    if item_id.endswith("_learning_filter"):
        return (f"with the sign corrected, the printed L gives {_seq(x['mixed'][:6])} and converges to "
                f"{_rms(x['mixed'][-1]) * 1e3:.4g} mrad; L = (zP)^-1 gives {_seq(x['derived'])} "
                f"(one-iteration convergence, limit {_rms(x['derived_long'][-1]) * 1e3:.4g} mrad = RMS((1 - Q) d'))")
    if item_id.endswith("_Q_reldeg"):
        return ("a sufficient but stricter-than-needed requirement: it excludes robust filters of relative degree 1-2 "
                "that would make Q z L causal; the toolkit filters the whole recorded trial offline, so any Q works")
    return None


def _from_lemma() -> list[AuditItem]:
    from proofs import appendix_lemma

    proof = appendix_lemma.prove()
    items = {i.id: i for i in proof.items}
    out = []
    for i in ("G_bar", "Gr_bar", "A1", "A2", "eq10", "eq10_bound"):
        it = items[i]
        out.append(AuditItem(it.id, it.printed, it.derived, it.agrees_with_paper,
                             CONFIRMED if it.agrees_with_paper else it.note, "proofs.appendix_lemma", it.note))
    for name, claim in (("lemma_G", proof.G), ("lemma_Gr", proof.Gr)):
        rd = 1 if name == "lemma_G" else 0
        ok = claim.proven and claim.relative_degree == rd and claim.minimum_phase
        out.append(AuditItem(name, f"{name[6:]}_bar is minimum phase with relative degree {rd}",
                             f"relative degree {claim.relative_degree}, zeros {claim.zeros}, minimum phase "
                             f"{claim.minimum_phase} (proven: {claim.proven})", ok,
                             CONFIRMED if ok else "the lemma's claim fails", "proofs.appendix_lemma"))
    return out


def _from_dob() -> list[AuditItem]:
    from proofs import dob_properness

    return [AuditItem(i["id"], i["printed"], i["derived"], i["agrees_with_paper"], i.get("consequence") or CONFIRMED,
                      "proofs.dob_properness", i.get("note", "")) for i in dob_properness.prove().to_dict()["items"]]


def _from_ilc() -> list[AuditItem]:
    from proofs import ilc_error_propagation

    out = []
    for it in ilc_error_propagation.prove().items:
        cons = CONFIRMED if it.agrees_with_paper else (_consequence(it.id) or it.note)
        out.append(AuditItem(it.id, it.printed, it.derived, it.agrees_with_paper, cons,
                             "proofs.ilc_error_propagation", it.note))
    return out


def audit() -> list[AuditItem]:
    """All audit items, ordered by equation; every id of :data:`REQUIRED_IDS` present."""
    items = _from_dob() + _from_ilc() + _from_lemma()
    ids = [i.id for i in items]
    missing = [r for r in REQUIRED_IDS if r not in ids]
    if missing:
        raise RuntimeError(f"audit: expected items {missing}, got none (a proof changed its ids)")
    order = {r: n for n, r in enumerate(REQUIRED_IDS)}
    return sorted(items, key=lambda i: (order.get(i.id, len(order)), ids.index(i.id)))


def _formula(text: str):
    from proofs.mathml import formula, parse_expression

    expr = parse_expression(text)
    return None if expr is None else formula(expr)


def _expression_cell(text: str) -> str:
    """A pure sympy expression as ``$LaTeX$``; anything else verbatim as a code span (never emphasis)."""
    f = _formula(text)
    if f is not None:
        return f"${f.latex}$"
    return "`" + text.replace("`", "'").replace("|", "\\|") + "`"


def math_of(items: list[AuditItem]) -> dict[str, str]:
    """``{latex: presentation MathML}`` of every formula :func:`to_markdown` prints."""
    found = [f for i in items for f in (_formula(i.printed), _formula(i.derived)) if f is not None]
    return {f.latex: f.mathml for f in found}


def to_markdown(items: list[AuditItem]) -> str:
    """The audit table as Markdown: expressions as ``$LaTeX$``, other printed/derived text as code."""
    out = ["# Equation audit", "", "| id | printed | derived | agrees | consequence |", "|---|---|---|---|---|"]
    for i in items:
        out.append(f"| {i.id} | {_expression_cell(i.printed)} | {_expression_cell(i.derived)} | "
                   f"{'yes' if i.agrees_with_paper else '**no**'} | {str(i.consequence).replace('|', chr(92) + '|')} |")
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Print the audit (Markdown, or ``{"items": [...]}`` with ``--json``)."""
    ap = argparse.ArgumentParser(prog="python -m proofs.audit", description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    items = audit()
    sys.stdout.write(json.dumps({"items": [asdict(i) for i in items]}, indent=2) + "\n" if args.json
                     else to_markdown(items))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
