"""Benchmark the interactive commands against `ctilc check` (the start-up bound), in one run.

Targets (issue 17): ``ctilc region`` (default grid) <= 3x and ``ctilc dob --max-cutoff
--delay-samples 5`` <= 3x the wall time of ``ctilc check --kp 3600 --kd 120 --T 0.001``, each
command run once here, one after the other (the same interpreter start-up and imports in all three).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from _targets import emit, judge

COMMANDS = {"check": ["check", "--kp", "3600", "--kd", "120", "--T", "0.001"],
            "region": ["region"],
            "dob_max_cutoff_delay5": ["dob", "--max-cutoff", "--delay-samples", "5"]}


def _wall(args: list[str]) -> float:
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "ctilc_runtime.cli", *args, "--json"], capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode not in (0, 1):
        raise SystemExit(f"ctilc {' '.join(args)} failed ({proc.returncode}): {proc.stderr[-300:]}")
    return wall


def measure() -> dict[str, float]:
    walls = {name: _wall(args) for name, args in COMMANDS.items()}
    return {**{f"{k}_wall_s": v for k, v in walls.items()},
            "region_over_check": walls["region"] / walls["check"],
            "dob_max_cutoff_delay5_over_check": walls["dob_max_cutoff_delay5"] / walls["check"]}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    res = measure()
    judge(res, {k: ("<=", 3.0) for k in ("region_over_check", "dob_max_cutoff_delay5_over_check")})
    res["printed"] = [f"{k}_wall_s" for k in COMMANDS]
    emit(res, args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
