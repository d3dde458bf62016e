"""Benchmark `ctilc reproduce`: simulated seconds per wall second (cold and warm proof cache), and --quick.

Targets, measured in one run of this script, each command once:

- the whole command, warm proof cache (the second run into a fresh cache folder): >= 40 simulated
  seconds per wall second; the cold-cache figure (first run) is printed beside it;
- ``--quick`` (warm) <= 1/3 of the full command's (warm) wall time.  Printed beside it:
  ``quick_floor_s``, ``--quick`` without its runs and laws sections (``_quick_floor.py``), the part
  of ``--quick`` that fewer or shorter trials cannot cut, and its ratio to the full command.

Simulated time counts every trial the command simulates: the recorded trials of the runs section
(noisy and noise-free) times the trial length, plus the laws section's trials (its CT and CT+DOB
baselines once, and every law's noisy and noise-free ILC trials, both types) times its trial length.
The settling holds before the trials are not counted.  The per-section wall times come from
``timing.json`` (report.json has none).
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
    """Every trial the laws section simulated times its trial length (0 without the section).

    The section reports its own counts (``setup.baseline_trials``, each law's ``trials_simulated``);
    they are checked here against the count from the experiment's plan: 1 CT + N CT+DOB baseline
    trials once, and per law and ILC type N noisy + 3 noise-free trials."""
    laws = report.get("laws") or {}
    if not laws:
        return 0.0
    setup = laws["setup"]
    n = int(setup["iterations"])
    shared = int(setup["baseline_trials"])
    reported = shared + sum(int(d["trials_simulated"]) for d in laws["laws"].values())
    per_law = 2 * (n + 3) + (0 if shared else 1 + n)        # without shared baselines each law runs its own
    expected = (1 + n if shared else 0) + len(laws["laws"]) * per_law
    if not any("failure" in d for d in laws["laws"].values()) and reported != expected:
        raise SystemExit(f"laws section: reports {reported} simulated trials, the plan has {expected}")
    return float(setup["duration_s"]) * reported


def _quick_floor(out: Path, cache: Path) -> float:
    """Wall time of --quick without its runs and laws sections (``_quick_floor.py``)."""
    env = {**os.environ, "CTILC_CACHE_DIR": str(cache)}
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, str(Path(__file__).with_name("_quick_floor.py")), str(out)],
                          capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    report = json.loads((out / "report.json").read_text())
    if proc.returncode not in (0, 1) or sorted(report["missing"]) != ["laws", "runs"]:
        raise SystemExit(f"_quick_floor.py failed ({proc.returncode}): {proc.stderr[-400:]}")
    return wall


def measure() -> dict[str, float]:
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        cold_wall, report, _, trials = _reproduce(root / "cold", root / "cache")
        warm_wall, _, timing, _ = _reproduce(root / "warm", root / "cache")
        quick_wall, _, _, _ = _reproduce(root / "quick", root / "cache", "--quick")
        floor_wall = _quick_floor(root / "floor", root / "cache")
    simulated = trials * float(report["config"]["experiment"]["duration_s"]) + _laws_simulated_s(report)
    sections = timing["sections_wall_s"]
    return {"simulated_s": simulated, "wall_s_cold_cache": cold_wall, "wall_s_warm_cache": warm_wall,
            "quick_wall_s": quick_wall,
            "sim_per_wall_whole_command_warm": simulated / warm_wall,
            "sim_per_wall_whole_command_cold": simulated / cold_wall,
            "sim_per_wall_runs_section": simulated / sections["runs"],
            "quick_over_full": quick_wall / warm_wall,
            "quick_floor_s": floor_wall, "quick_floor_over_full": floor_wall / warm_wall,
            **{f"section_{k}_s": v for k, v in sections.items()}}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    res = measure()
    targets = {"sim_per_wall_whole_command_warm": (">=", 40.0), "quick_over_full": ("<=", 1 / 3)}
    res["printed"] = ["sim_per_wall_whole_command_cold", "wall_s_warm_cache", "wall_s_cold_cache", "quick_wall_s",
                      "quick_floor_s", "quick_floor_over_full"]
    emit(judge(res, targets), args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
