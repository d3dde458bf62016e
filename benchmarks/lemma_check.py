"""Benchmark: vectorized lemma check throughput and `ctilc lemma` wall time.

Targets (issue 2): >= 1e4 gain sets per second for the vectorized numeric
check; `ctilc lemma` under 20 s.  Prints the measured figures; with
``--json`` one JSON object.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time

import numpy as np

from ilc_analysis.systems.second_order import check_gains_vectorized
from ilc_analysis.verdicts.gain_check import check_gain_pair
from _targets import emit, judge


def measure(n: int = 200_000, repeats: int = 5) -> dict[str, float]:
    rng = np.random.default_rng(0)
    kp = 10 ** rng.uniform(-2, 7, n)
    kd = 2.0 * np.sqrt(kp) * rng.uniform(0.5, 2.0, n)
    dt = 10 ** rng.uniform(-5, -1, n)
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        check_gains_vectorized(kp, kd, dt)
        best = min(best, time.perf_counter() - t0)
    t0 = time.perf_counter()
    m = 500
    for i in range(m):
        check_gain_pair(kp[i], kd[i], dt[i])
    per_pair_s = (time.perf_counter() - t0) / m
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "ctilc_runtime.cli", "lemma", "--json"], capture_output=True)
    lemma_s = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"ctilc lemma failed: {proc.stderr.decode()[-300:]}")
    return {"vectorized_gain_sets_per_s": n / best, "state_space_gain_sets_per_s": 1.0 / per_pair_s,
            "ctilc_lemma_wall_s": lemma_s}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    res = measure()
    targets = {"vectorized_gain_sets_per_s": (">=", 1e4), "ctilc_lemma_wall_s": ("<=", 20.0)}
    judge(res, targets)
    if args.json:
        print(json.dumps(res))
    else:
        for k in ("vectorized_gain_sets_per_s", "state_space_gain_sets_per_s", "ctilc_lemma_wall_s"):
            print(f"{k:32s} {res[k]:.4g}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
