"""Run every benchmark script in this folder and print one table.

Each script accepts ``--json`` and prints one JSON object whose
``targets`` entry lists ``{name: {"op", "value", "met"}}`` (and an optional
``printed`` list of further figures shown without a target, e.g. the
cold-cache reproduce figure).  Scripts run
one after the other with single-threaded BLAS; run ``make bench`` on an
otherwise idle machine.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path


def main() -> int:
    here = Path(__file__).resolve().parent
    rows, notes = [], []
    for script in sorted(here.glob("*.py")):
        if script.name == "run_all.py" or script.name.startswith("_"):      # _targets.py: shared helpers
            continue
        # Single-threaded BLAS: on this 2-core machine idle OpenBLAS threads
        # spin and steal the core the next measurement needs (seen 2-5x).
        env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
        proc = subprocess.run([sys.executable, str(script), "--json"], capture_output=True, text=True, env=env)
        if proc.returncode != 0:
            rows.append((script.stem, "FAILED", proc.stderr.strip().splitlines()[-1:] or [""], ""))
            continue
        res = json.loads(proc.stdout.strip().splitlines()[-1])
        notes.extend([res["note"]] if "note" in res else [])           # e.g. the campaign's scaling model
        for name, tgt in res.get("targets", {}).items():
            rows.append((script.stem, name, f"{res[name]:.4g}", f"{tgt['op']} {tgt['value']:.4g}: "
                         f"{'met' if tgt['met'] else 'MISSED'}"))
        for name in res.get("printed", []):                            # figures shown beside the targets
            rows.append((script.stem, name, f"{res[name]:.4g}", "(printed, no target)"))
    width = max(len(r[1]) for r in rows) if rows else 10
    bench_w = max([16] + [len(r[0]) for r in rows])
    print(f"{'benchmark':{bench_w}s} {'figure':{width}s} {'measured':>12s}  target")
    for bench, name, value, target in rows:
        print(f"{bench:{bench_w}s} {name:{width}s} {str(value):>12s}  {target}")
    for note in notes:
        print(note)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
