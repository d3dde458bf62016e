"""Benchmark the analysis: certified norm per joint, the 6-joint analyze, lifted sigma_max.

Targets (issue 6): certified ||.||_inf per joint <= 10 ms; the whole
6-joint `analyze` without figures <= 2 s; lifted sigma_max at N = 1e5
<= 2 s and >= 50x faster than a dense SVD at N = 2000.  Issue 17:
``analyze_compute_after_imports_s`` <= 1 s, what ``ctilc analyze --json``
computes on the default configuration (the arm's plant set, the per-joint
verdicts, the coupled condition, the JSON text), timed in a fresh process
after the imports the command needs (``analyze_imports_s``, reported
beside it); best of three processes, with the CPU time of the process and
its workers, the serial (``workers=1``) figures and the load average beside
it.  With ``--json`` one JSON object with
a ``targets`` entry.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from ilc_analysis.analysis import analyze, joint_plants
from ilc_analysis.config.schema import load_config
from ilc_analysis.systems.discretize import impulse_invariant
from _targets import emit, judge
from ilc_analysis.ilc.convergence import convergence, default_law
from ilc_analysis.ilc.lifted import dense_matrix, lifted_analysis, lifted_operator
from ilc_analysis.systems.pd_loops import loop_G


def _best(fn, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


ROOT = Path(__file__).resolve().parents[1]

# What `ctilc analyze --json` runs (ctilc_runtime/cli/analyze.py), imports timed apart from the computation.
_CLI_ANALYZE = """
import json, os, sys, time
t0 = time.perf_counter()
from ilc_analysis.analysis import analyze
from ctilc_runtime.experiment.arm_config import load_arm_config
from ctilc_runtime.experiment.arm_plants import arm_plant_set
from ctilc_runtime.output.atomic import dumps_json
t1 = time.perf_counter()
c1, k1 = time.process_time(), os.times()
config = load_arm_config(None, [])
text = dumps_json(analyze(config, plant_set=arm_plant_set(config), workers=int(sys.argv[1])).to_dict())
t2 = time.perf_counter()
c2, k2 = time.process_time(), os.times()
children = (k2.children_user + k2.children_system) - (k1.children_user + k1.children_system)
print(json.dumps({"imports_s": t1 - t0, "compute_s": t2 - t1, "cpu_s": c2 - c1 + children,
                  "pyplot": "matplotlib.pyplot" in sys.modules, "mujoco": "mujoco" in sys.modules}))
"""


def cli_analyze(repeats: int = 3) -> dict[str, float]:
    """Imports and compute of ``ctilc analyze --json`` in fresh processes: best of ``repeats``.

    The default (up to ``os.cpu_count()`` forked workers) and ``workers=1``
    are timed interleaved; CPU time is the parent's plus its children's
    (``time.process_time`` + ``os.times().children_*``).  The 1-minute load
    average before and after is reported: the machine may be shared.
    """
    runs: dict[int, list[dict]] = {0: [], 1: []}
    load = [os.getloadavg()[0]]
    for _ in range(repeats):
        for workers in (0, 1):
            arg = str(workers or (os.cpu_count() or 1))
            proc = subprocess.run([sys.executable, "-c", _CLI_ANALYZE, arg], cwd=ROOT, capture_output=True,
                                  text=True, check=True)
            runs[workers].append(json.loads(proc.stdout.strip().splitlines()[-1]))
    load.append(os.getloadavg()[0])
    best = {w: min(r, key=lambda x: x["compute_s"]) for w, r in runs.items()}
    return {"analyze_compute_after_imports_s": best[0]["compute_s"], "analyze_cpu_s": best[0]["cpu_s"],
            "analyze_serial_compute_s": best[1]["compute_s"], "analyze_serial_cpu_s": best[1]["cpu_s"],
            "analyze_imports_s": min(r["imports_s"] for r in runs[0]),
            "analyze_imports_pyplot": float(runs[0][0]["pyplot"]),
            "load_average_1min_before": load[0], "load_average_1min_after": load[1], "cpu_count": float(os.cpu_count() or 1)}


def measure() -> dict[str, float]:
    config = load_config()
    loop, gains = joint_plants(config, 0)
    law = default_law("control", impulse_invariant(loop_G(gains), 1e-3), order=2, cutoff_hz=20.0)
    sampled = loop.lti("u_ilc")
    norm_ms = 1e3 * _best(lambda: convergence(law, sampled), 20)
    analyze_s = _best(lambda: analyze(config), 3)
    lifted_1e5_s = _best(lambda: lifted_analysis(law, sampled, 100_000), 2)
    ours_2000 = _best(lambda: lifted_analysis(law, sampled, 2000), 3)
    op = lifted_operator(law, sampled, 2000)
    m = dense_matrix(op)                 # forming it is not charged to the SVD
    dense_2000 = _best(lambda: np.linalg.svd(m, compute_uv=False), 2)
    return {**cli_analyze(), "certified_norm_ms_per_joint": norm_ms, "analyze_6_joints_s": analyze_s,
            "lifted_sigma_max_N1e5_s": lifted_1e5_s, "lifted_N2000_s": ours_2000, "dense_svd_N2000_s": dense_2000,
            "lifted_speedup_vs_dense_N2000": dense_2000 / ours_2000}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    res = measure()
    targets = {"analyze_compute_after_imports_s": ("<=", 1.0), "certified_norm_ms_per_joint": ("<=", 10.0), "analyze_6_joints_s": ("<=", 2.0),
               "lifted_sigma_max_N1e5_s": ("<=", 2.0), "lifted_speedup_vs_dense_N2000": (">=", 50.0)}
    emit(judge(res, targets), args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
