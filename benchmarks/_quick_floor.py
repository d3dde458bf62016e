"""``ctilc reproduce --quick`` without its two simulation sections (runs, laws): the lower bound of
``--quick``'s wall time that no shorter trial or fewer iterations can cut (start-up, imports, proofs,
DOB scans, analysis, figures, writing).  Run by reproduce_speed.py as
``python _quick_floor.py OUT_DIR``; the report it writes lists runs and laws as missing (exit 1)."""

from __future__ import annotations

import sys

import ctilc_runtime.cli as cli            # sets the single-threaded BLAS defaults before numpy loads
from ctilc_runtime.report import build

build.SECTIONS = tuple(spec for spec in build.SECTIONS if spec.name not in ("runs", "laws"))

if __name__ == "__main__":
    raise SystemExit(cli.main(["reproduce", "--quick", "--no-progress", "--out", sys.argv[1]]))
