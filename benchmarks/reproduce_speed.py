"""Benchmark `ctilc reproduce`: simulated seconds per wall second (cold and warm proof cache), and --quick.

Targets (issue 17), measured in one run of this script, each command once:

- the whole command, warm proof cache (the second run into a fresh cache folder): >= 20 simulated
  seconds per wall second; the cold-cache figure (first run) is printed beside it;
- ``--quick`` (warm) <= 1/3 of the full command's (warm) wall time.

Simulated time counts the recorded trials of the runs section times the trial length, plus the ILC
trials of the laws section (every law, both types, times its trial length; its CT and CT+DOB
baselines and every settling hold are not counted: a lower bound of what the command simulates).  The per-section wall times come from ``timing.json`` (report.json has none).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from _targets import emit, judge


def _reproduce(out: Path, cache: Path, *extra: str) -> tuple[float, dict, dict, int]:
    env = {**os.environ, "CTILC_CACHE_DIR": str(cache)}
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "ctilc_runtime.cli", "reproduce", "--no-progress", "--out", str(out),
                           *extra], capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    if proc.returncode not in (0, 1):          # 1: a verdict fails (the paper's coupled condition), a finding
        raise SystemExit(f"ctilc reproduce {' '.join(extra)} failed ({proc.returncode}): {proc.stderr[-400:]}")
    report = json.loads((out / "report.json").read_text())
    timing = json.loads((out / "timing.json").read_text())
    trials = len(list((out / "runs").glob("**/trial_*.npz")))
    return wall, report, timing, trials


def _laws_simulated_s(report: dict) -> float:
    """ILC trials of the laws section times its trial length (0 without the section)."""
    laws = report.get("laws") or {}
    dur = float(laws.get("setup", {}).get("duration_s", 0.0))
    return dur * sum(len(res[k]["rms_deg"]) for res in laws.get("laws", {}).values()
                     for k in ("control", "command") if isinstance(res.get(k), dict))


def measure() -> dict[str, float]:
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        cold_wall, report, _, trials = _reproduce(root / "cold", root / "cache")
        warm_wall, _, timing, _ = _reproduce(root / "warm", root / "cache")
        quick_wall, _, _, _ = _reproduce(root / "quick", root / "cache", "--quick")
    simulated = trials * float(report["config"]["experiment"]["duration_s"]) + _laws_simulated_s(report)
    sections = timing["sections_wall_s"]
    return {"simulated_s": simulated, "wall_s_cold_cache": cold_wall, "wall_s_warm_cache": warm_wall,
            "quick_wall_s": quick_wall,
            "sim_per_wall_whole_command_warm": simulated / warm_wall,
            "sim_per_wall_whole_command_cold": simulated / cold_wall,
            "sim_per_wall_runs_section": simulated / sections["runs"],
            "quick_over_full": quick_wall / warm_wall,
            **{f"section_{k}_s": v for k, v in sections.items()}}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    res = measure()
    targets = {"sim_per_wall_whole_command_warm": (">=", 20.0), "quick_over_full": ("<=", 1 / 3)}
    res["printed"] = ["sim_per_wall_whole_command_cold", "wall_s_warm_cache", "wall_s_cold_cache", "quick_wall_s"]
    emit(judge(res, targets), args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
