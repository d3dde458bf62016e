"""Benchmark `ctilc reproduce` (full, not quick): simulated seconds per wall second.

Target (issue 6): >= 20.  Reported two ways, both measured in one run:
the whole command (proofs, audit and analysis included) and the runs
section alone (the simulation phase, from the report's timing entry).
Simulated time counts the recorded trials times the trial length (the
settling hold before each job is not counted).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def measure() -> dict[str, float]:
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "ctilc_runtime.cli", "reproduce", "--out", tmp],
                              capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if proc.returncode != 0:
            raise SystemExit(f"ctilc reproduce failed: {proc.stderr[-400:]}")
        report = json.loads((Path(tmp) / "report.json").read_text())
        trials = len(list((Path(tmp) / "runs").glob("**/trial_*.npz")))
    simulated = trials * float(report["config"]["experiment"]["duration_s"])
    runs_wall = float(report["timing"]["runs"])
    return {"simulated_s": simulated, "wall_s": wall, "runs_wall_s": runs_wall,
            "sim_per_wall_whole_command": simulated / wall, "sim_per_wall_runs_section": simulated / runs_wall,
            **{f"section_{k}_s": v for k, v in report["timing"].items()}}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    res = measure()
    res["targets"] = {k: {"op": ">=", "value": 20.0, "met": bool(res[k] >= 20.0)}
                      for k in ("sim_per_wall_whole_command", "sim_per_wall_runs_section")}
    if args.json:
        print(json.dumps(res))
    else:
        for k, v in res.items():
            if k != "targets":
                print(f"{k:32s} {v:.4g}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
