"""The report's summary: the verdict box (:mod:`~ctilc_runtime.report.verdict_box`), the findings, the verdicts.

:func:`summarize` reads the sections' JSON data (what the report shows) and
lists, in this order: how many printed equations disagree with their
derivation (with their ids), every margin below its threshold (DOB phase
margins at the configured cutoffs, ILC conditions on the nominal, sampled
and perturbed plants, gain pairs failing the lemma's properties), and which
runs were validated, refuted or inconclusive per joint (read from
``configurations.<name>.validation.verdict`` when present, else from
``passed``).  The headline says "all verdicts hold" only when the report is
complete, every section passes and there is no finding at all.  The
stability line says which plant the verdicts refer to (the sampled loop,
worst case over each joint's inertia-ratio range) and gives the coupled
multi-joint condition beside them.

Beside these keys (read by other tests and users, kept), ``summarize`` adds
the first screen of the report: ``title`` (arm and configuration), ``arm``,
``paper_arm``, ``verdict`` (three lines: per-joint convergence, the coupled
arm, the runs against prediction), ``blocks`` (``paper``, ``stricter``,
``simulation``, kept apart) and ``matrix`` (joint x check).  Their texts are
plain Unicode in report.json; ``markup=True`` keeps the ``$...$`` LaTeX spans
of :mod:`ctilc_runtime.report.notation` for the Markdown and HTML writers.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

from ctilc_runtime.report.notation import markup_to_text
from ctilc_runtime.report.verdict_box import (check_matrix, paper_block, simulation_block, stricter_block,
                                              verdict_lines)

__all__ = ["summarize", "headline_lines", "title_of", "PAPER_ARM"]

#: The paper's arm (its report is the reference; another arm's report names the paper only in the audit line).
PAPER_ARM = "ra605"


def _first_sentence(text: str, limit: int = 240) -> str:
    head = text.split("; ")[0].split(". ")[0].strip().rstrip(".")
    return head if len(head) <= limit else head[:limit].rsplit(" ", 1)[0] + " ..."


def _audit(data: Mapping[str, Any]) -> dict[str, Any]:
    items = data.get("items", [])
    bad = [i for i in items if not i.get("agrees_with_paper", True)]
    return {"disagree": len(bad), "total": len(items), "ids": [i["id"] for i in bad],
            "consequences": {i["id"]: _first_sentence(str(i.get("consequence", ""))) for i in bad}}


def _dob_margins(data: Mapping[str, Any]) -> list[str]:
    out = []
    for rep in data.get("max_cutoff", {}).values():
        threshold = rep.get("phase_margin_deg")
        for j in rep.get("joints", []):
            m = j.get("margins_at_cutoff") or {}
            where = (f"DOB joint {j['joint']} at {j['cutoff_hz']:g} Hz, delay {rep.get('delay_samples')}, "
                     f"alpha in [{rep.get('alpha_min'):g}, {rep.get('alpha_max'):g}]")
            if m.get("robustly_stable") is False:
                out.append(f"{where}: sampled loop not robustly stable")
            pm = m.get("worst_phase_margin_deg")
            if threshold is not None and pm is not None and pm < threshold:
                out.append(f"{where}: worst phase margin {pm:.3g} deg < {threshold:g} deg")
    return out


def _ilc_margins(data: Mapping[str, Any]) -> list[str]:
    out = []
    for j in data.get("joints", []):
        for kind, plants in j.get("ilc", {}).items():
            cases = [(p, v) for p, v in plants.items() if p != "perturbed"]
            cases += [(f"perturbed {p}", v) for p, v in plants.get("perturbed", {}).items()]
            for plant, v in cases:
                if isinstance(v, Mapping) and v.get("holds") is False:
                    hinf = v.get("hinf")
                    norm = "unstable plant" if hinf is None else f"||Q(1 - zLP)|| = {hinf:.3g} >= 1"
                    out.append(f"ILC joint {j['joint']} {kind}, {plant}: {norm}")
        if j.get("dob", {}).get("sampled_stable") is False:
            out.append(f"DOB joint {j['joint']}: sampled PD + DOB loop unstable")
    return out


def _stability(data: Mapping[str, Any]) -> dict[str, Any] | None:
    """Per-joint verdicts with the plant they refer to, and the coupled condition."""
    joints = data.get("joints")
    if not joints:
        return None
    per = []
    for j in joints:
        rng = (j.get("plant") or {}).get("inertia_ratio_range")
        per.append({"joint": j["joint"], "holds": bool(j.get("holds")), "inertia_ratio_range": rng})
    coupled = {k: {"hinf_lower": v.get("hinf_lower"), "hinf_upper": v.get("hinf_upper"), "holds": v.get("holds"),
                   "n_samples": v.get("n_samples"), "converges": v.get("converges"),
                   "transient": v.get("transient"), "sentence": v.get("sentence")}
               for k, v in (data.get("coupled") or {}).items()}
    return {"joints": per, "coupled": coupled, "plant_source": data.get("plant_source")}


def _coupled_ok(c: Mapping[str, Any]) -> bool:
    """The coupled arm's deciding verdict: ``converges`` when reported, else the monotone condition."""
    return bool(c.get("holds") if c.get("converges") is None else c.get("converges"))


def _lemma_margins(data: Mapping[str, Any]) -> list[str]:
    return [f"lemma joint {c['joint']}: gain pair kp {c.get('kp', c.get('gains', {}).get('kp', '?'))} fails "
            "the minimum-phase / relative-degree properties" for c in data.get("gain_checks", [])
            if c.get("passes") is False]


def _joint_verdicts(validation: Mapping[str, Any]) -> list[str]:
    if isinstance(validation.get("verdict"), Sequence) and not isinstance(validation.get("verdict"), str):
        return [str(v) for v in validation["verdict"]]
    return ["validated" if p else "refuted" for p in validation.get("passed", [])]


def _runs(data: Mapping[str, Any]) -> dict[str, dict[str, list[int]]]:
    out: dict[str, dict[str, list[int]]] = {}
    for name, conf in data.get("configurations", {}).items():
        v = conf.get("validation")
        if not v:
            continue
        per: dict[str, list[int]] = {}
        for joint, verdict in enumerate(_joint_verdicts(v), 1):
            per.setdefault(verdict, []).append(joint)
        out[name] = per
    return out


def title_of(config: Mapping[str, Any] | None) -> tuple[str, str, bool]:
    """(title, arm, is the paper's arm) of a report on ``config`` (its dict form).

    The title names the arm and the configuration: the sampling period, the trial (iterations x
    duration), the DOB and robust-filter cutoffs, and whether the PD gains are the paper's.
    """
    from ilc_analysis import paper

    cfg = config or {}
    robot = (cfg.get("robot") or {}).get("model", PAPER_ARM)
    arm = str(robot).rsplit("/", 1)[-1].rsplit(".", 1)[0]
    is_paper = arm == PAPER_ARM
    pd = cfg.get("pd") or {}
    paper_gains = list(pd.get("kp", [])) == list(getattr(paper, "KP", [])) and bool(pd.get("kp"))
    setup = "paper's setup" if is_paper and paper_gains else ("paper's arm, own gains" if is_paper else "own setup")
    parts = [setup]
    t = (cfg.get("sampling") or {}).get("T_s")
    if t:
        parts.append(f"T = {1e3 * t:g} ms")
    exp = cfg.get("experiment") or {}
    if exp.get("iterations") and exp.get("duration_s"):
        parts.append(f"{exp['iterations']} trials of {exp['duration_s']:g} s")
    dob = cfg.get("dob") or {}
    if dob.get("enabled", True) and dob.get("cutoff_hz"):
        parts.append("DOB " + "/".join(f"{c:g}" for c in dob["cutoff_hz"]) + " Hz")
    q = (cfg.get("ilc") or {}).get("robust_cutoff_hz")
    if q:
        parts.append("Q " + "/".join(f"{c:g}" for c in (q if isinstance(q, list) else [q])) + " Hz")
    return f"{arm.upper() if is_paper else arm}: {', '.join(parts)}", arm, is_paper


def _plain(obj: Any) -> Any:
    """``obj`` with every string's ``$...$`` spans as plain Unicode text."""
    if isinstance(obj, str):
        return markup_to_text(obj)
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_plain(v) for v in obj]
    return obj


def summarize(sections: Mapping[str, Mapping[str, Any]], passed: Mapping[str, bool],
              missing: Sequence[str], error: str = "", *,
              provenance: Mapping[str, str] | None = None, config: Mapping[str, Any] | None = None,
              markup: bool = False) -> dict[str, Any]:
    """The report's ``summary``: the verdict box, the findings, the per-section verdicts.

    Parameters
    ----------
    sections : mapping
        ``{name: section JSON data}`` of the sections computed.
    passed : mapping
        ``{name: verdict}`` of the same sections.
    missing : sequence of str
        Sections that did not complete.
    error : str
        Why they did not.
    provenance : mapping, keyword-only, optional
        The report's provenance (:mod:`ctilc_runtime.report.provenance`): its last headline line.
    config : mapping, keyword-only, optional
        The configuration (dict form): the title names its arm and setup.
    markup : bool, keyword-only
        Keep the ``$...$`` LaTeX spans in the texts (the writers); default plain text (report.json).
    """
    audit = _audit(sections["audit"]) if "audit" in sections else None
    margins = (_lemma_margins(sections.get("lemma", {})) + _dob_margins(sections.get("dob", {}))
               + _ilc_margins(sections.get("analysis", {})))
    runs = _runs(sections["runs"]) if "runs" in sections else {}
    stability = _stability(sections.get("analysis", {}))
    not_validated = any(v != "validated" for per in runs.values() for v in per)
    unstable = stability is not None and (not all(j["holds"] for j in stability["joints"])
                                          or not all(_coupled_ok(c) for c in stability["coupled"].values()))
    findings = bool((audit and audit["disagree"]) or margins or not_validated or unstable)
    complete = not missing
    all_pass = complete and all(passed.values())
    out: dict[str, Any] = {"complete": complete, "all_pass": all_pass,
                           "all_verdicts_hold": all_pass and not findings,
                           "sections": dict(passed)}
    out["audit"] = audit
    out["margins_below_threshold"] = margins
    # which margin sources were not computed (an incomplete report must not read as "none below")
    out["margins_unknown"] = [n for n in ("lemma", "dob", "analysis") if n not in sections]
    out["stability"] = stability
    out["runs"] = runs
    out["missing"] = list(missing)
    if error:
        out["error"] = error
    if provenance:
        out["provenance"] = {k: provenance[k] for k in ("ctilc", "source_commit", "config_sha256") if k in provenance}
    title, arm, paper_arm = title_of(config)
    delay = ((config or {}).get("plant") or {}).get("delay_samples", 0)
    out.update(title=title, arm=arm, paper_arm=paper_arm, verdict=verdict_lines(sections),
               blocks={"paper": paper_block(sections, paper_arm=paper_arm),
                       "stricter": stricter_block(sections, delay_samples=delay),
                       "simulation": simulation_block(sections)},
               matrix=check_matrix(sections))
    out["headline"] = headline_lines(out)
    return out if markup else _plain(out)


def _block_lines(prefix: str, items: Sequence[Mapping[str, Any]]) -> list[str]:
    out = []
    for it in items:
        out.append(f"{prefix}: {it['text']}")
        out += [f"{prefix} finding: {sub['text']}" for sub in it.get("items", [])]
    return out


def headline_lines(s: Mapping[str, Any]) -> list[str]:
    """The headline as lines of text: the verdict first, then the verdict box's lines and blocks, the
    margins below threshold (counted; listed in ``margins_below_threshold``), the sections, the provenance."""
    if s["all_verdicts_hold"]:
        first = "Summary: all verdicts hold (complete report, no finding)"
    elif not s["complete"]:
        first = f"Summary: INCOMPLETE: missing {', '.join(s['missing'])}" + (f" ({s['error']})" if s.get("error") else "")
    elif not s["all_pass"]:
        failed = [n for n, ok in s["sections"].items() if not ok]
        first = f"Summary: verdicts FAIL in {', '.join(failed)}"
    else:
        first = "Summary: the toolkit's verdicts hold, with the findings below"
    lines = [first]
    if s.get("title"):
        lines.append(f"Report: {s['title']}")
    lines += [v["text"] for v in s.get("verdict", [])]
    blocks = s.get("blocks") or {}
    lines += _block_lines("Paper", blocks.get("paper", []))
    lines += _block_lines("Stricter", blocks.get("stricter", []))
    lines += _block_lines("Simulation", blocks.get("simulation", []))
    m, unknown = s.get("margins_below_threshold", []), s.get("margins_unknown", [])
    if unknown and not m:
        lines.append(f"Margins below threshold: not known (missing {', '.join(unknown)})")
    else:
        lines.append(f"Margins below threshold: {len(m)}" + (" (listed in margins_below_threshold)" if m else " (none)")
                     + (f" (not known for the missing {', '.join(unknown)})" if unknown else ""))
    sections = ", ".join(f"{n} {'pass' if ok else 'FAIL'}" for n, ok in s["sections"].items())
    lines.append(f"Sections: {sections or 'none'}" + (f"; missing: {', '.join(s['missing'])}" if s["missing"] else ""))
    p = s.get("provenance")
    if p:
        lines.append(f"Provenance: ctilc {p.get('ctilc')}, source commit {p.get('source_commit')}, "
                     f"config sha256 {str(p.get('config_sha256'))[:16]}")
    return lines
