"""Assembling the reference report of the paper's setup.

The report is a JSON document (``report.json``) and a Markdown rendering
(``report.md``); each section is computed by the library and only
formatted here.  Output is deterministic: no timestamps, fixed float
formatting (:func:`ctilc_runtime.atomic.dumps_json`), stable ordering.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from ilc_analysis import paper
from ilc_analysis.gain_check import GainCheck, check_gain_pair

from .atomic import write_json, write_text

__all__ = ["Report", "build_report", "write_report"]


@dataclass(frozen=True)
class Report:
    """The computed report: a JSON-ready dict and its Markdown text."""

    data: dict[str, Any]
    markdown: str

    @property
    def passed(self) -> bool:
        """True when every verdict in the report holds."""
        return bool(self.data["summary"]["all_pass"])


def _paper_config() -> dict[str, Any]:
    return {"sampling": {"T_s": paper.SAMPLING_PERIOD_S},
            "pd": {"kp": list(paper.KP), "kd": list(paper.KD)}}


def _checks_markdown(checks: list[GainCheck]) -> list[str]:
    lines = ["## Numeric check of the paper's six gain pairs (impulse invariance, T = 1 ms)", "",
             "| joint | kp | kd | zeta | G_bar rel. deg. | G_bar min. phase | Gr_bar rel. deg. | Gr_bar zeros | "
             "Gr_bar min. phase | pass |", "|---|---|---|---|---|---|---|---|---|---|"]
    for j, c in enumerate(checks, 1):
        zeros = ", ".join(f"{z.real:.6f}" for z in c.Gr.zeros)
        lines.append(f"| {j} | {c.gains.kp:g} | {c.gains.kd:g} | {c.gains.zeta:.4g} | {c.G.relative_degree} | "
                     f"{c.G.minimum_phase.holds} | {c.Gr.relative_degree} | {zeros} | {c.Gr.minimum_phase.holds} | "
                     f"{'yes' if c.passes else '**no**'} |")
    return lines


def build_report(*, progress: Callable[[str], None] | None = None) -> Report:
    """Compute every section of the report.

    Parameters
    ----------
    progress : callable, keyword-only
        Called with a short message as each section starts.
    """
    from proofs.appendix_lemma import prove

    say = progress or (lambda _msg: None)
    say("lemma")
    lemma = prove()
    say("gain checks")
    checks = [check_gain_pair(kp, kd, paper.SAMPLING_PERIOD_S) for kp, kd in zip(paper.KP, paper.KD)]
    data = {
        "summary": {"lemma_proven": lemma.proven, "gain_checks_pass": all(c.passes for c in checks)},
        "lemma": lemma.to_dict(),
        "gain_checks": [dict(joint=j, **c.to_dict()) for j, c in enumerate(checks, 1)],
        "config": _paper_config(),
    }
    data["summary"]["all_pass"] = all(v for k, v in data["summary"].items())
    md = ["# ctilc reference report: the paper's setup", "",
          f"- Appendix lemma proven: **{lemma.proven}**",
          f"- All six gain pairs pass the numeric check: **{data['summary']['gain_checks_pass']}**", "",
          lemma.to_markdown().replace("# Appendix lemma", "## Appendix lemma", 1), *_checks_markdown(checks)]
    return Report(data, "\n".join(md) + "\n")


def write_report(report: Report, out_dir: str | Path) -> list[Path]:
    """Write ``report.json`` and ``report.md`` atomically into ``out_dir``."""
    out = Path(out_dir)
    return [write_json(out / "report.json", report.data), write_text(out / "report.md", report.markdown)]
