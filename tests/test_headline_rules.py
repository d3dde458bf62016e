"""The report headline's rules on a table of synthetic section results, one row per branch.

The headline says "all verdicts hold" only when the report is complete, every section passes and there is
no finding; it says INCOMPLETE when a section is missing (whatever the others say), FAIL naming the sections
whose verdict fails, and "hold, with the findings below" when every section passes but something is found:
a printed equation that disagrees, a run not validated on ONE joint, ONE joint's stability failing, or the
coupled arm of ONE ILC type not converging.  Each row differs from a clean report in one of these only, and
the rows with one bad joint / one bad type among good ones tell "every" from "any".

Mutations these tests kill (tools/mutations.toml): M41 (a run not validated only when every joint is),
M42 (the joints' stability from any joint), M43 (the coupled arm from any type), M44 (all sections pass
when one does), M45 (all_pass without a complete report).
"""

from __future__ import annotations

import copy

import pytest

from ctilc_runtime.report.summary import summarize

ALL_HOLD = "Summary: all verdicts hold (complete report, no finding)"
FINDINGS = "Summary: the toolkit's verdicts hold, with the findings below"


def _clean() -> dict:
    """Sections of a report with no finding: audit agrees, margins fine, 6 joints hold, both coupled types
    converge, every joint of both runs validated."""
    joints = [{"joint": j, "holds": True, "plant": {"inertia_ratio_range": [1.2, 1.6]}, "ilc": {}}
              for j in range(1, 7)]
    coupled = {k: {"hinf_lower": 1.29, "hinf_upper": 1.2900001, "holds": False, "n_samples": 9, "converges": True,
                   "sentence": "converges; the error can grow by up to 29 % in the first trial; monotone from trial 3"}
               for k in ("control", "command")}
    runs = {"configurations": {name: {"validation": {"verdict": ["validated"] * 6}}
                               for name in ("CT+DOB+Ctrl-ILC", "CT+DOB+Cmd-ILC")}}
    return {"lemma": {"gain_checks": [{"joint": 1, "kp": 3600.0, "passes": True}]}, "dob": {"max_cutoff": {}},
            "audit": {"items": [{"id": "eq7", "agrees_with_paper": True}]},
            "analysis": {"joints": joints, "coupled": coupled}, "runs": runs}


def _with(change):
    s = _clean()
    change(s)
    return s


def _one_run_joint(s):
    s["runs"]["configurations"]["CT+DOB+Cmd-ILC"]["validation"]["verdict"][3] = "refuted"


def _one_joint_unstable(s):
    s["analysis"]["joints"][4]["holds"] = False


def _one_type_diverges(s):
    s["analysis"]["coupled"]["command"].update(converges=False, sentence="convergence not certified")


def _one_type_not_monotone_old_report(s):          # a report without the transient: holds decides
    for k in ("control", "command"):
        s["analysis"]["coupled"][k].pop("converges")
    s["analysis"]["coupled"]["control"]["holds"] = True


def _audit_disagrees(s):
    s["audit"]["items"].append({"id": "eq8", "agrees_with_paper": False, "consequence": "doubles the error"})


PASS = {n: True for n in ("lemma", "dob", "audit", "analysis", "runs")}

# (id, sections, passed, missing, first line, all_pass, all_verdicts_hold)
ROWS = [
    ("clean", _clean(), PASS, [], ALL_HOLD, True, True),
    ("incomplete", _clean(), PASS, ["laws"], "Summary: INCOMPLETE: missing laws (interrupted)", False, False),
    ("one_section_fails", _clean(), {**PASS, "runs": False}, [], "Summary: verdicts FAIL in runs", False, False),
    ("all_sections_fail", _clean(), {n: False for n in PASS}, [],
     "Summary: verdicts FAIL in lemma, dob, audit, analysis, runs", False, False),
    ("one_run_joint_refuted", _with(_one_run_joint), PASS, [], FINDINGS, True, False),
    ("one_joint_unstable", _with(_one_joint_unstable), PASS, [], FINDINGS, True, False),
    ("one_type_diverges", _with(_one_type_diverges), PASS, [], FINDINGS, True, False),
    ("old_report_one_type_not_monotone", _with(_one_type_not_monotone_old_report), PASS, [], FINDINGS, True, False),
    ("audit_disagrees", _with(_audit_disagrees), PASS, [], FINDINGS, True, False),
]


@pytest.mark.parametrize("sections,passed,missing,first,all_pass,all_hold", [r[1:] for r in ROWS],
                         ids=[r[0] for r in ROWS])
def test_headline_rules(sections, passed, missing, first, all_pass, all_hold):
    s = summarize(copy.deepcopy(sections), passed, missing, "interrupted" if missing else "")
    assert s["headline"][0] == first
    assert s["all_pass"] is all_pass and s["all_verdicts_hold"] is all_hold and s["complete"] is (not missing)


def test_the_lines_name_the_one_bad_joint_and_type():
    """The verdict box names exactly the one refuted run joint, the one unstable joint and the one ILC type
    whose coupled arm does not converge (each among good ones: every, not any)."""
    s = summarize(_with(lambda x: (_one_run_joint(x), _one_joint_unstable(x), _one_type_diverges(x))), PASS, [])
    lines = s["headline"]
    runs = [x for x in lines if x.startswith("Runs against prediction:")]
    assert runs == ["Runs against prediction: 11 of 12 validated (6 joints × 2 ILC types, prediction model ltv); "
                    "refuted on command joint 4"]
    assert [x for x in lines if x.startswith("Per joint:")][0].startswith("Per joint: FAILS on joint 5;")
    coupled = [x for x in lines if x.startswith("Coupled arm")][0]
    assert "convergence NOT certified" in coupled
    control, command = coupled.split(" — ", 1)[1].split("; command-based: ")
    assert control.startswith("control-based:") and "monotone from trial 3" in control
    assert command.startswith("convergence not certified")
    clean = summarize(_clean(), PASS, [])["headline"]
    assert [x for x in clean if x.startswith("Coupled arm")][0].split(":", 1)[1].startswith(
        " converges, not monotonically")
