"""The report's first screen: the verdict in three lines, three blocks kept apart, a joint x check matrix.

Read from the sections' JSON data (what the report shows), never recomputed:

* :func:`verdict_lines` -- per-joint convergence (the worst joint and its
  certified ||Q(1 - zLP)||_inf), the coupled arm (how it converges, in
  words, from ``analysis.coupled[type]``), the runs against the prediction
  (n of n validated, with the prediction model ``validation.model``);
* :func:`paper_block` -- the paper's claims checked: the lemma, the DOB's
  realizability, the paper's own convergence condition on its model, and the
  equation audit with the control- and command-based twins merged and the
  items whose note names an OCR slip marked as such.  For an arm other than
  the paper's, the audit (the same for every arm) is one line with a link;
* :func:`stricter_block` -- the toolkit's stricter checks (sampled loop,
  coupled arm, phase-margin threshold, perturbed plants, lifted verdicts);
* :func:`simulation_block` -- the simulated arm (runs, Table 1, the laws);
* :func:`check_matrix` -- per joint, every per-joint check, grouped by block.

Texts are markup: prose with ``$...$`` LaTeX spans of
:mod:`ctilc_runtime.report.notation` (report.json gets them as plain text).
An item is ``{"text", "holds"}`` (``holds`` None: reported, not a verdict),
optionally ``"items"`` (nested), ``"ids"``, ``"ocr_suspect"``, ``"link"``.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

from ctilc_runtime.report.notation import ascii_to_markup

__all__ = ["verdict_lines", "paper_block", "stricter_block", "simulation_block", "check_matrix", "joint_list",
           "AUDIT_CLAIMS", "KIND_RUNS"]

#: The runs' configuration of each ILC type.
KIND_RUNS = {"control": "CT+DOB+Ctrl-ILC", "command": "CT+DOB+Cmd-ILC"}
#: What each merged audit claim is about (ids with ``_ctrl_`` / ``_cmd_`` merged into one).
AUDIT_CLAIMS = {"eq3": "eq. (3), the error dynamics", "dob_Q_reldeg": "the relative degree of $Q_{DOB}$",
                "ilc_update": "the ILC update laws", "ilc_condition": "the convergence conditions",
                "ilc_limit": "the converged error", "ilc_Q_reldeg": "the relative degree of the robust filter Q",
                "remark_filters": "the remark on the filters of (5)",
                "ilc_learning_filter": "the learning filter L (the plant inverse)"}
NORM_SISO = r"$\Vert Q(1 - zLP)\Vert_\infty$"
NORM_COUPLED = r"$\Vert Q(I - zLP_W)\Vert_\infty$"


def joint_list(js: Sequence[int], n_joints: int | None = None) -> str:
    """``all 6 joints`` / ``joint 3`` / ``joints 1, 4`` (1-based joint numbers)."""
    if n_joints is not None and list(js) == list(range(1, n_joints + 1)):
        return f"all {n_joints} joints"
    return "joint" + ("s " if len(js) > 1 else " ") + ", ".join(str(j) for j in js)


def _item(text: str, holds: bool | None, **extra: Any) -> dict[str, Any]:
    return {"text": text, "holds": holds, **extra}


def _fmt(x: Any, spec: str = ".3g") -> str:
    return "n/a" if x is None else format(x, spec)


# --- the three lines ------------------------------------------------------------------------------------------


def _per_joint_line(analysis: Mapping[str, Any]) -> dict[str, Any]:
    joints = analysis.get("joints") or []
    if not joints:
        return _item("Per joint: not analysed", None, topic="per-joint convergence")
    worst, bad = None, [j["joint"] for j in joints if not j.get("holds")]
    for j in joints:
        for kind, v in j.get("ilc", {}).items():
            hi = (v.get("sampled") or {}).get("hinf_upper")
            if hi is None:
                hi = float("inf")
            if worst is None or hi > worst[0]:
                worst = (hi, j["joint"], kind, (v.get("sampled") or {}).get("worst_inertia_ratio"))
    head = (f"converges on {joint_list([j['joint'] for j in joints], len(joints))}" if not bad
            else f"FAILS on {joint_list(bad)}")
    if worst is None:                       # no joint has an ILC verdict (sections of another report layout)
        return _item(f"Per joint: {head}; no ILC verdict per joint", not bad, topic="per-joint convergence")
    hi, joint, kind, ratio = worst
    value = "no certified bound" if hi == float("inf") else f"{NORM_SISO} ≤ {hi:.3g}"
    at = "" if ratio is None else f" at inertia ratio {ratio:.3g}"
    return _item(f"Per joint: {head}; worst joint {joint}, {value} ({kind}-based ILC on the sampled loop{at})",
                 not bad, topic="per-joint convergence", worst_joint=joint, worst_hinf_upper=hi, worst_type=kind)


def _coupled_detail(c: Mapping[str, Any]) -> str:
    """How one type converges (its sentence as markup), without the verdict words the line already says."""
    sentence = str(c.get("sentence") or "")
    for head in ("converges; ", "converges ", "convergence not certified: "):
        if sentence.startswith(head):
            sentence = sentence[len(head):]
            break
    return ascii_to_markup(sentence)


def _coupled_line(analysis: Mapping[str, Any]) -> dict[str, Any]:
    coupled = analysis.get("coupled") or {}
    if not coupled:
        return _item("Coupled arm: not evaluated (no plant set of an arm)", None, topic="coupled arm")
    converges = [bool(c.get("converges")) for c in coupled.values()]
    monotone = [bool(c.get("monotone", c.get("holds"))) for c in coupled.values()]
    head = ("converges monotonically" if all(monotone) else "converges, not monotonically" if all(converges)
            else "convergence NOT certified")
    parts = []
    for kind, c in coupled.items():
        norm = f"{NORM_COUPLED} ≤ {_fmt(c.get('hinf_upper'), '.4g')}"
        parts.append(f"{kind}-based: {_coupled_detail(c)} ({norm})")
    n = next(iter(coupled.values())).get("n_samples")
    return _item(f"Coupled arm ($W = M^{{-1}} M_0$ at {n} trajectory samples): {head} — " + "; ".join(parts),
                 all(converges), topic="coupled arm", monotone=all(monotone))


def _run_verdicts(runs: Mapping[str, Any]) -> dict[str, list[str]]:
    out = {}
    for kind, name in KIND_RUNS.items():
        v = ((runs.get("configurations") or {}).get(name) or {}).get("validation")
        if v:
            out[kind] = [str(x) for x in v.get("verdict", ["validated" if p else "refuted" for p in v.get("passed", [])])]
    return out


def _model_of(runs: Mapping[str, Any]) -> str:
    for name in KIND_RUNS.values():
        v = ((runs.get("configurations") or {}).get(name) or {}).get("validation")
        if v:
            return str(v.get("model", "ltv"))
    return "ltv"


def _runs_line(runs: Mapping[str, Any]) -> dict[str, Any]:
    verdicts = _run_verdicts(runs)
    if not verdicts:
        return _item("Runs against prediction: not run", None, topic="runs against prediction")
    total = sum(len(v) for v in verdicts.values())
    ok = sum(x == "validated" for v in verdicts.values() for x in v)
    others = [f"{x} on {kind} {joint_list([j + 1 for j, y in enumerate(v) if y == x])}"
              for kind, v in verdicts.items() for x in dict.fromkeys(v) if x != "validated"]
    n_joints = max(len(v) for v in verdicts.values())
    tail = f"; {'; '.join(others)}" if others else ""
    return _item(f"Runs against prediction: {ok} of {total} validated ({n_joints} joints × {len(verdicts)} ILC types, "
                 f"prediction model {_model_of(runs)}){tail}", ok == total, topic="runs against prediction",
                 validated=ok, total=total, model=_model_of(runs))


def verdict_lines(sections: Mapping[str, Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The three lines: per-joint convergence, the coupled arm, the runs against the prediction."""
    analysis, runs = sections.get("analysis", {}), sections.get("runs", {})
    return [_per_joint_line(analysis), _coupled_line(analysis), _runs_line(runs)]


# --- the paper's claims -----------------------------------------------------------------------------------------


def _first_sentence(text: str, limit: int = 260) -> str:
    head = text.split("; ")[0].split(". ")[0].strip().rstrip(".")
    return head if len(head) <= limit else head[:limit].rsplit(" ", 1)[0] + " …"


def _merged_audit(items: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """One finding per claim: the control- and command-based twins of a disagreeing item merged."""
    groups: dict[str, list[Mapping[str, Any]]] = {}
    for it in items:
        if not it.get("agrees_with_paper", True):
            key = str(it["id"]).replace("_ctrl_", "_").replace("_cmd_", "_")
            groups.setdefault(key, []).append(it)
    out = []
    for key, group in groups.items():
        ids = [str(g["id"]) for g in group]
        which = ("control- and command-based" if any("_ctrl_" in i for i in ids) and any("_cmd_" in i for i in ids)
                 else "command-based only" if any("_cmd_" in i for i in ids)
                 else "control-based only" if any("_ctrl_" in i for i in ids) else "")
        ocr = any("ocr" in str(g.get("note", "")).lower() for g in group)
        about = AUDIT_CLAIMS.get(key, key)
        text = (f"{about}{f' ({which})' if which else ''}: "
                f"{ascii_to_markup(_first_sentence(str(group[0].get('consequence', ''))))}")
        out.append(_item(text + (" — OCR suspect: the printed text may be a scanning slip" if ocr else ""), False,
                         ids=ids, ocr_suspect=ocr))
    return out


def _audit_item(audit: Mapping[str, Any], paper_arm: bool) -> dict[str, Any]:
    items = audit.get("items", [])
    bad = [i for i in items if not i.get("agrees_with_paper", True)]
    if not paper_arm:
        return _item(f"The paper's printed equations (the same for every arm): {len(bad)} of {len(items)} disagree "
                     "with their derivation; see the equation audit", None, link="#audit")
    findings = _merged_audit(items)
    ocr = sum(f["ocr_suspect"] for f in findings)
    return _item(f"Equation audit: {len(items) - len(bad)} of {len(items)} printed equations agree with their "
                 f"derivation, {len(bad)} disagree: {len(findings)} findings (control and command merged"
                 f"{f', {ocr} OCR suspect' if ocr else ''}); the toolkit uses the derived forms",
                 not bad, items=findings, link="#audit")


def _nominal_item(analysis: Mapping[str, Any]) -> dict[str, Any] | None:
    joints = analysis.get("joints") or []
    if not joints:
        return None
    bad = sorted({j["joint"] for j in joints for v in j.get("ilc", {}).values()
                  if not (v.get("nominal") or {}).get("holds")})
    where = (f"holds on {joint_list([j['joint'] for j in joints], len(joints))}, both ILC types" if not bad
             else f"FAILS on {joint_list(bad)}")
    return _item(f"The paper's convergence condition {NORM_SISO} < 1 on its impulse-invariant model "
                 f"(with the derived law, $zLP = 1$): {where}", not bad)


def paper_block(sections: Mapping[str, Mapping[str, Any]], *, paper_arm: bool) -> list[dict[str, Any]]:
    """The paper's claims checked (module docstring)."""
    out = []
    lemma = sections.get("lemma")
    if lemma is not None:
        checks = lemma.get("gain_checks", [])
        bad = [c["joint"] for c in checks if c.get("passes") is False]
        gains = (f"; the {len(checks)} configured gain pairs satisfy it" if not bad
                 else f"; FAILS for the gain pairs of {joint_list(bad)}")
        out.append(_item(r"Appendix lemma: $\bar G$ and $\bar G_r$ are minimum phase (relative degree 1 and 0) and "
                         r"$0 < z_0 < 1$ of eq. (10), for all $k_p, T > 0$: "
                         + ("proven by sympy" if lemma.get("proven") else "NOT proven") + gains,
                         bool(lemma.get("proven")) and not bad))
    dob = sections.get("dob")
    if dob is not None:
        proven = bool((dob.get("proof") or {}).get("proven"))
        out.append(_item("The DOB filters of (5) are realizable for relative degree of $Q_{DOB}$ ≥ 2 (orders 1–4): "
                         + ("proven by sympy" if proven else "NOT proven"), proven))
    nominal = _nominal_item(sections.get("analysis", {}))
    if nominal is not None:
        out.append(nominal)
    if "audit" in sections:
        out.append(_audit_item(sections["audit"], paper_arm))
    return out


# --- the toolkit's stricter checks ------------------------------------------------------------------------------


def _sampled_items(analysis: Mapping[str, Any], delay: int) -> list[dict[str, Any]]:
    joints = analysis.get("joints") or []
    if not joints:
        return []
    n = len(joints)
    unstable = [j["joint"] for j in joints if not (j.get("dob") or {}).get("sampled_stable")]
    radius = max(joints, key=lambda j: (j.get("dob") or {}).get("sampled_spectral_radius") or 0.0)
    r = (radius.get("dob") or {}).get("sampled_spectral_radius")
    stable = _item(f"Sampled PD + DOB loop (ZOH plant, discrete PD and DOB, delay {delay}) over the arm's inertia "
                   f"ratios: " + (f"stable on {joint_list([j['joint'] for j in joints], n)} (largest pole radius "
                                  f"{_fmt(r, '.4f')}, joint {radius['joint']})" if not unstable
                                  else f"UNSTABLE on {joint_list(unstable)}"), not unstable)
    bad = sorted({j["joint"] for j in joints for v in j.get("ilc", {}).values()
                  if not (v.get("sampled") or {}).get("holds")})
    ilc = _item(f"The convergence condition {NORM_SISO} < 1 on the sampled loop, worst inertia ratio: "
                + (f"holds on {joint_list([j['joint'] for j in joints], n)}, both ILC types" if not bad
                   else f"FAILS on {joint_list(bad)}"), not bad)
    return [stable, ilc]


def _coupled_item(analysis: Mapping[str, Any]) -> dict[str, Any] | None:
    coupled = analysis.get("coupled") or {}
    if not coupled:
        return None
    norms = ", ".join(f"{_fmt(c.get('hinf_upper'), '.4g')} {k}" for k, c in coupled.items())
    monotone = all(c.get("monotone", c.get("holds")) for c in coupled.values())
    conv = [f"from trial {c.get('monotone_from_trial')} ({k})" for k, c in coupled.items() if c.get("converges")]
    tail = ("" if monotone else
            f"; convergence certified by $\\Vert E^j\\Vert_\\infty < 1$ {', '.join(conv)}" if len(conv) == len(coupled)
            else "; convergence NOT certified for " + ", ".join(k for k, c in coupled.items() if not c.get("converges")))
    return _item(f"Coupled arm: the monotone condition {NORM_COUPLED} < 1 " + ("holds" if monotone else "is not met")
                 + f" ({norms}){tail}", all(c.get("converges") for c in coupled.values()))


def _pm_item(dob: Mapping[str, Any]) -> dict[str, Any] | None:
    reports = dob.get("max_cutoff") or {}
    if not reports:
        return None
    parts, threshold, below_any = [], None, False
    for rep in reports.values():
        threshold = rep.get("phase_margin_deg", threshold)
        low = [(j["joint"], (j.get("margins_at_cutoff") or {}).get("worst_phase_margin_deg"))
               for j in rep.get("joints", [])]
        bad = [(j, pm) for j, pm in low if pm is None or (threshold is not None and pm < threshold)]
        below_any |= bool(bad)
        worst = min(bad, key=lambda x: -1.0 if x[1] is None else x[1]) if bad else None
        delay = rep.get("delay_samples")
        parts.append(f"delay {delay}: " + ("above it on every joint" if not bad else
                                             f"below on {joint_list([j for j, _ in bad])} (worst "
                                             f"{_fmt(worst[1], '.3g')}° on joint {worst[0]})"))
    first = next(iter(reports.values()))
    return _item(f"DOB phase margin ≥ {_fmt(threshold, 'g')}° at the configured cutoffs, inertia ratio in "
                 f"[{_fmt(first.get('alpha_min'), 'g')}, {_fmt(first.get('alpha_max'), 'g')}] (a threshold of the "
                 f"toolkit, reported): " + "; ".join(parts), None if not below_any else False)


def _perturbed_item(analysis: Mapping[str, Any]) -> dict[str, Any] | None:
    joints = analysis.get("joints") or []
    fails: dict[str, list[tuple[int, float | None]]] = {}
    for j in joints:
        for v in j.get("ilc", {}).values():
            for name, p in (v.get("perturbed") or {}).items():
                fails.setdefault(name, [])
                if p.get("holds") is False:
                    fails[name].append((j["joint"], p.get("hinf")))
    if not fails:
        return None
    label = lambda n: n.replace("inertia_x", "inertia ×").replace("dob_cutoff_x", "DOB cutoff ×").replace(  # noqa: E731
        "delay_plus_1", "delay + 1")
    bad = [f"{label(n)} on {joint_list(sorted({j for j, _ in f}))} (up to "
           f"{_fmt(max((h for _, h in f if h is not None), default=None), '.3g')})" for n, f in fails.items() if f]
    good = [label(n) for n, f in fails.items() if not f]
    text = "Perturbed sampled plants (reported, not deciding): " + (
        f"{NORM_SISO} ≥ 1 for " + "; ".join(bad) if bad else "the condition holds on every perturbation")
    if bad and good:
        text += "; holds for " + ", ".join(good)
    return _item(text, None if not bad else False)


def _lifted_item(analysis: Mapping[str, Any]) -> dict[str, Any] | None:
    rows = [(j["joint"], v["lifted"]) for j in analysis.get("joints") or [] for v in j.get("ilc", {}).values()
            if v.get("lifted")]
    if not rows:
        return None
    bad = sorted({j for j, d in rows if not (d.get("monotone_error") and d.get("monotone_input"))})
    n = rows[0][1].get("N")
    n_joints = len(analysis.get("joints") or [])
    return _item(f"Lifted verdicts for the trial the runtime runs (N = {n} samples): monotone error and input on "
                 + (f"{joint_list(sorted({j for j, _ in rows}), n_joints)}, both ILC types" if not bad
                    else f"every joint but {joint_list(bad)}"), not bad)


def stricter_block(sections: Mapping[str, Mapping[str, Any]], *, delay_samples: int = 0) -> list[dict[str, Any]]:
    """The toolkit's stricter checks (module docstring); items that were not computed are left out."""
    analysis, dob = sections.get("analysis", {}), sections.get("dob", {})
    out = _sampled_items(analysis, delay_samples)
    out += [x for x in (_coupled_item(analysis), _pm_item(dob), _perturbed_item(analysis), _lifted_item(analysis))
            if x is not None]
    return out


# --- the simulation -------------------------------------------------------------------------------------------


def _models_item(runs: Mapping[str, Any]) -> dict[str, Any] | None:
    per_model: dict[str, list[str]] = {}
    default = None
    for name in KIND_RUNS.values():
        v = ((runs.get("configurations") or {}).get(name) or {}).get("validation") or {}
        default = v.get("model", default)
        for model, m in (v.get("models") or {}).items():
            per_model.setdefault(model, []).extend(str(x) for x in m.get("verdict", []))
    if not per_model:
        return None
    parts = [f"{model}{' (default)' if model == default else ''} {sum(x == 'validated' for x in vs)} of {len(vs)}"
             for model, vs in per_model.items()]
    return _item("Measured contraction against each prediction model (validated (joint, type) pairs): "
                 + ", ".join(parts), None)


def _table_item(runs: Mapping[str, Any]) -> dict[str, Any] | None:
    table = runs.get("table1") or {}
    ours = table.get("ours") or {}
    base = (ours.get("CT+DOB") or {}).get("rms_deg")
    if not base:
        return None
    parts = []
    for kind, name in KIND_RUNS.items():
        rms = (ours.get(name) or {}).get("rms_deg")
        if rms:
            cut = [100.0 * (1.0 - r / b) for r, b in zip(rms, base) if b > 0]
            parts.append(f"by {min(cut):.0f}–{max(cut):.0f} % ({name.split('+')[-1]})")
    return _item(f"Table 1 at iteration {table.get('iteration')}: ILC lowers the RMS tracking error of CT+DOB per "
                 "joint " + " and ".join(parts), None)


def _laws_item(laws: Mapping[str, Any]) -> dict[str, Any] | None:
    entries = {k: v for k, v in (laws.get("laws") or {}).items() if "failure" not in v}
    if not entries:
        return None
    counts = {"validated": 0, "refuted": 0, "inconclusive": 0}
    best = None
    for law, d in entries.items():
        for kind in KIND_RUNS:
            s = d.get(kind) or {}
            for k, n in (s.get("counts") or {}).items():
                counts[k] = counts.get(k, 0) + int(n)
            ratio = max(s.get("converged_over_floor") or [float("inf")])
            if best is None or ratio < best[0]:
                best = (ratio, law, kind)
    total = sum(counts.values())
    failed = [k for k, v in (laws.get("laws") or {}).items() if "failure" in v]
    return _item(f"{len(entries)} ILC laws on the arm (reported, not deciding): {counts['validated']} of {total} "
                 f"(law, type, joint) validated; smallest converged RMS over the floor, worst joint: {best[1]}, "
                 f"{best[2]}-based ({best[0]:.2f})" + (f"; failed: {', '.join(failed)}" if failed else ""), None)


def simulation_block(sections: Mapping[str, Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The simulated arm: runs against prediction per model, Table 1, the laws compared."""
    runs = sections.get("runs")
    if runs is None:
        return [_item("Runs: not run", None)]
    out = [_runs_line(runs)]
    out += [x for x in (_models_item(runs), _table_item(runs), _laws_item(sections.get("laws", {}))) if x is not None]
    return out


# --- the joint x check matrix ---------------------------------------------------------------------------------

#: (id, header, block) of the matrix columns.
MATRIX_COLUMNS = (("lemma", "lemma", "paper"), ("nominal_control", "nominal ctrl", "paper"),
                  ("nominal_command", "nominal cmd", "paper"), ("sampled_stable", "sampled loop", "stricter"),
                  ("dob_pm", "DOB PM, worst of delay 0, 1", "stricter"), ("sampled_control", "sampled ctrl", "stricter"),
                  ("sampled_command", "sampled cmd", "stricter"), ("inertia_x2", "inertia ×2", "stricter"),
                  ("lifted", "lifted", "stricter"), ("run_control", "run ctrl", "simulation"),
                  ("run_command", "run cmd", "simulation"))


def _cell(holds: bool | None, value: str = "") -> dict[str, Any]:
    return {"holds": holds, "value": value}


def _joint_cells(j: Mapping[str, Any], lemma: Mapping[int, bool], pm: Mapping[int, float | None],
                 threshold: float | None, runs: Mapping[str, list[str]]) -> dict[str, dict[str, Any]]:
    n = j["joint"]
    ilc = j.get("ilc", {})
    cells = {"lemma": _cell(lemma.get(n), "")}
    for kind in KIND_RUNS:
        v = ilc.get(kind, {})
        cells[f"nominal_{kind}"] = _cell((v.get("nominal") or {}).get("holds"), "")
        s = v.get("sampled") or {}
        cells[f"sampled_{kind}"] = _cell(s.get("holds"), _fmt(s.get("hinf_upper")))
        verdict = runs.get(kind, [])
        cells[f"run_{kind}"] = (_cell(verdict[n - 1] == "validated", verdict[n - 1]) if n <= len(verdict)
                                else _cell(None, "n/a"))
    dob = j.get("dob") or {}
    cells["sampled_stable"] = _cell(dob.get("sampled_stable"), _fmt(dob.get("sampled_spectral_radius"), ".4f"))
    p = pm.get(n)
    cells["dob_pm"] = _cell(None if threshold is None or p is None else p >= threshold,
                            "n/a" if p is None else f"{p:.1f}°")
    x2 = [(v.get("perturbed") or {}).get("inertia_x2") for v in ilc.values()]
    x2 = [x for x in x2 if x]
    cells["inertia_x2"] = (_cell(all(x.get("holds") for x in x2), _fmt(max(x.get("hinf") or 0.0 for x in x2)))
                           if x2 else _cell(None, "n/a"))
    lifted = [v.get("lifted") for v in ilc.values() if v.get("lifted")]
    cells["lifted"] = (_cell(all(d.get("monotone_error") and d.get("monotone_input") for d in lifted), "")
                       if lifted else _cell(None, "n/a"))
    return cells


def check_matrix(sections: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
    """``{"columns": [{id, header, block}], "rows": [{"joint", "cells": {id: {holds, value}}}]}``.

    ``holds`` None: not computed.  The DOB phase margin is the worst over the delays the DOB section
    reports, against its threshold (a reported threshold: it decides no exit status)."""
    analysis = sections.get("analysis", {})
    lemma = {c["joint"]: bool(c.get("passes")) for c in (sections.get("lemma") or {}).get("gain_checks", [])}
    pm: dict[int, float | None] = {}
    threshold = None
    for rep in ((sections.get("dob") or {}).get("max_cutoff") or {}).values():
        threshold = rep.get("phase_margin_deg", threshold)
        for j in rep.get("joints", []):
            value = (j.get("margins_at_cutoff") or {}).get("worst_phase_margin_deg")
            old = pm.get(j["joint"], float("inf"))
            pm[j["joint"]] = None if value is None or old is None else min(old, value)
    runs = _run_verdicts(sections.get("runs", {}))
    rows = [{"joint": j["joint"], "cells": _joint_cells(j, lemma, pm, threshold, runs)}
            for j in analysis.get("joints") or []]
    return {"columns": [{"id": i, "header": h, "block": b} for i, h, b in MATRIX_COLUMNS], "rows": rows,
            "phase_margin_threshold_deg": threshold}
