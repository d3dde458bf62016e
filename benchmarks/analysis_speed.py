"""Benchmark the analysis: certified norm per joint, the 6-joint analyze, lifted sigma_max.

Targets (issue 6): certified ||.||_inf per joint <= 10 ms; the whole
6-joint `analyze` without figures <= 2 s; lifted sigma_max at N = 1e5
<= 2 s and >= 50x faster than a dense SVD at N = 2000.  With ``--json``
one JSON object with a ``targets`` entry.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from ilc_analysis.analysis import analyze, joint_plants
from ilc_analysis.config import load_config
from ilc_analysis.discretize import impulse_invariant
from ilc_analysis.ilc import convergence, default_law
from ilc_analysis.lifted import dense_matrix, lifted_analysis, lifted_operator
from ilc_analysis.loops import loop_G


def _best(fn, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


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
    return {"certified_norm_ms_per_joint": norm_ms, "analyze_6_joints_s": analyze_s,
            "lifted_sigma_max_N1e5_s": lifted_1e5_s, "lifted_N2000_s": ours_2000, "dense_svd_N2000_s": dense_2000,
            "lifted_speedup_vs_dense_N2000": dense_2000 / ours_2000}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    res = measure()
    targets = {"certified_norm_ms_per_joint": ("<=", 10.0), "analyze_6_joints_s": ("<=", 2.0),
               "lifted_sigma_max_N1e5_s": ("<=", 2.0), "lifted_speedup_vs_dense_N2000": (">=", 50.0)}
    res["targets"] = {k: {"op": op, "value": v, "met": bool(res[k] >= v if op == ">=" else res[k] <= v)}
                      for k, (op, v) in targets.items()}
    if args.json:
        print(json.dumps(res))
    else:
        for k, v in res.items():
            if k != "targets":
                print(f"{k:34s} {v:.4g}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
