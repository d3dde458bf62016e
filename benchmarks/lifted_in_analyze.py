"""Benchmark the lifted verdicts ``analyze`` adds (issue 13): 12 (joint, type) pairs at the paper's N.

The paper's setup with the arm's plant set (5 inertia ratios per joint, as ``ctilc analyze``): the
wall time of every lifted-verdict call inside one ``analyze`` (N = 4000 control / 4001 command),
best of 2.  Target: <= 0.3 s in all.  With ``--json`` one JSON object with a ``targets`` entry.
"""

from __future__ import annotations

import argparse
import time

import ilc_analysis.analysis as analysis
from ctilc_runtime import load_runtime_config
from ctilc_runtime.experiment.arm_plants import arm_plant_set
from _targets import emit, judge


def measure() -> dict[str, float]:
    config = load_runtime_config(None, [])
    plant_set = arm_plant_set(config)
    original = analysis._lifted
    best, calls = float("inf"), 0
    for _ in range(2):
        spent, n = [0.0], [0]

        def timed(*args, **kwargs):
            t0 = time.perf_counter()
            out = original(*args, **kwargs)
            spent[0] += time.perf_counter() - t0
            n[0] += 1
            return out

        analysis._lifted = timed
        try:
            analysis.analyze(config, plant_set=plant_set, workers=1)   # in this process: the timer sees every call
        finally:
            analysis._lifted = original
        best, calls = min(best, spent[0]), n[0]
    if calls == 0:
        raise SystemExit("lifted_in_analyze: analyze made no lifted-verdict call (nothing measured)")
    return {"lifted_verdicts_in_analyze_s": best, "pairs": float(calls)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    res = measure()
    emit(judge(res, {"lifted_verdicts_in_analyze_s": ("<=", 0.3)}), args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
