"""Reports and figures: assembly of the reference report, HTML/Markdown writers, all plotting.

Owns the report of a setup (:mod:`~ctilc_runtime.report.build`: sections
computed in order, written as they complete), its self-contained HTML
(:mod:`~ctilc_runtime.report.html`), the analysis and sweep outputs
(:mod:`~ctilc_runtime.report.analysis_section`, :mod:`~ctilc_runtime.report.sweep_section`)
and every figure, one ``plots_*`` module per figure family, rendered by
:mod:`~ctilc_runtime.report.figures`.  May import
:mod:`ctilc_runtime.experiment`, :mod:`ctilc_runtime.sim`,
:mod:`ctilc_runtime.output`, :mod:`ilc_analysis` and :mod:`proofs`; never
``cli``.  Nothing outside this package imports matplotlib.
"""

from ctilc_runtime.report.build import (QUICK_OVERRIDES, SECTION_ORDER, Report, Section, build_report,
                                        report_markdown, write_report)

__all__ = ["QUICK_OVERRIDES", "SECTION_ORDER", "Report", "Section", "build_report", "report_markdown",
           "write_report"]
