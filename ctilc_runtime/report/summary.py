"""The report's headline: the findings first, then the verdicts.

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
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

__all__ = ["summarize", "headline_lines"]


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


def _stability_lines(st: Mapping[str, Any] | None) -> list[str]:
    if st is None:
        return ["Stability: not analysed"]
    ok = [j["joint"] for j in st["joints"] if j["holds"]]
    bad = [j["joint"] for j in st["joints"] if not j["holds"]]
    rng = "; ".join(f"J{j['joint']} [{j['inertia_ratio_range'][0]:.3g}, {j['inertia_ratio_range'][1]:.3g}]"
                    for j in st["joints"] if j.get("inertia_ratio_range"))
    line = (f"Stability per joint (sampled PD + DOB loop, worst case over each joint's inertia ratio"
            + (f": {rng}" if rng else "") + f"): hold on {_joints(ok, len(st['joints'])) if ok else 'no joint'}"
            + (f"; FAIL on {_joints(bad, len(st['joints']))}" if bad else ""))
    out = [line]
    for kind, c in st["coupled"].items():
        lo, hi = c.get("hinf_lower"), c.get("hinf_upper")
        figure = "unbounded" if hi is None else f"in [{lo:.4g}, {hi:.4g}]"
        if c.get("converges") is None:           # a report without the transient (before issue 24)
            verdict = "holds" if c.get("holds") else "FAILS: monotone convergence of the coupled arm is not certified"
        else:
            how = c.get("sentence") or ("converges" if c["converges"] else "convergence not certified")
            verdict = how if c["converges"] else f"FAILS: {how}"
        out.append(f"Coupled {kind}-based ILC (all joints, W = M^-1 M0 frozen at {c.get('n_samples')} "
                   f"trajectory samples): ||Q(I - zLP_W)||_inf {figure}; {verdict}")
    return out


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


def summarize(sections: Mapping[str, Mapping[str, Any]], passed: Mapping[str, bool],
              missing: Sequence[str], error: str = "", *,
              provenance: Mapping[str, str] | None = None) -> dict[str, Any]:
    """The report's ``summary``: findings first, then the per-section verdicts.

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
    out["headline"] = headline_lines(out)
    return out


def _joints(js: Sequence[int], n_joints: int | None = None) -> str:
    if n_joints is not None and list(js) == list(range(1, n_joints + 1)):
        return f"all {n_joints} joints"
    return "joint" + ("s " if len(js) > 1 else " ") + ", ".join(str(j) for j in js)


def headline_lines(s: Mapping[str, Any]) -> list[str]:
    """The headline as lines of text (Markdown-safe; the first line is the verdict)."""
    lines = []
    if s["all_verdicts_hold"]:
        first = "Summary: all verdicts hold (complete report, no finding)"
    elif not s["complete"]:
        first = f"Summary: INCOMPLETE: missing {', '.join(s['missing'])}" + (f" ({s['error']})" if s.get("error") else "")
    elif not s["all_pass"]:
        failed = [n for n, ok in s["sections"].items() if not ok]
        first = f"Summary: verdicts FAIL in {', '.join(failed)}"
    else:
        first = "Summary: the toolkit's verdicts hold, with the findings below"
    lines.append(first)
    a = s.get("audit")
    if a is None:
        lines.append("Equation audit: not run")
    elif a["disagree"]:
        lines.append(f"Equation audit: {a['disagree']} of {a['total']} printed equations disagree with their "
                     f"derivation ({', '.join(a['ids'])}); the toolkit uses the derived forms")
        lines += [f"Audit {i}: {a.get('consequences', {}).get(i) or 'see the audit table'}" for i in a["ids"]]
    else:
        lines.append(f"Equation audit: all {a['total']} printed equations agree with their derivation")
    lines += _stability_lines(s.get("stability"))
    m, unknown = s.get("margins_below_threshold", []), s.get("margins_unknown", [])
    if unknown and not m:
        lines.append(f"Margins below threshold: not known (missing {', '.join(unknown)})")
    else:
        lines.append(f"Margins below threshold: {len(m)}" + (": " + "; ".join(m) if m else " (none)")
                     + (f" (not known for the missing {', '.join(unknown)})" if unknown else ""))
    if s.get("runs"):
        for name, per in s["runs"].items():
            n = sum(len(js) for js in per.values())
            parts = [f"{verdict} on {_joints(js, n)}" for verdict, js in per.items()]
            lines.append(f"Runs, {name}: {'; '.join(parts)}")
    else:
        lines.append("Runs: not run")
    sections = ", ".join(f"{n} {'pass' if ok else 'FAIL'}" for n, ok in s["sections"].items())
    lines.append(f"Sections: {sections or 'none'}" + (f"; missing: {', '.join(s['missing'])}" if s["missing"] else ""))
    p = s.get("provenance")
    if p:
        lines.append(f"Provenance: ctilc {p.get('ctilc')}, source commit {p.get('source_commit')}, "
                     f"config sha256 {str(p.get('config_sha256'))[:16]}")
    return lines
