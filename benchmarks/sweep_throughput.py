"""Benchmark: `ctilc sweep` throughput on this machine (issue 7: >= 1e4 points per minute).

Two analysis-only sweeps around the paper's joint 1, every verdict
computed at every point (lemma, DOB properness and sampled stability, ILC
against the nominal and the sampled plant), shrinking off:

* ``random``: seeded random draws where no two points share a building
  block (the worst case for the caches): kp, zeta, T_s, both cutoffs,
  filter orders, zero_phase, delay, inertia ratio and ILC type all vary;
* ``grid``: a grid over zeta x wn_T x inertia_ratio x delay x ilc_type,
  where laws, DOB discretizations and nominal verdicts repeat.

Wall time is end to end (spawning the worker processes included); the
worker CPU time gives the throughput the machine would reach with its
cores free (it is shared with other jobs).
Prints the figures; with ``--json`` one JSON object with a ``targets`` entry.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import time

from ilc_analysis.config.sweep_spec import parse_spec
from ctilc_runtime.experiment.sweep import run_sweep
from _targets import emit, judge

RANDOM_SPEC = {"sweep": {
    "kind": "random", "seed": 7, "samples": 3000, "shrink": False, "log": ["kp", "T_s"],
    "ranges": {"kp": [400.0, 2e4], "zeta": [0.6, 1.5], "T_s": [5e-4, 2e-3], "dob_cutoff_hz": [5.0, 40.0],
               "dob_order": [2, 3], "robust_cutoff_hz": [5.0, 40.0], "robust_order": [1, 3],
               "zero_phase": [False, True], "delay_samples": [0, 2], "inertia_ratio": [0.7, 1.5],
               "ilc_type": ["control", "command"]}}}
GRID_SPEC = {"sweep": {
    "kind": "grid", "shrink": False,
    "grid": {"zeta": {"min": 0.5, "max": 2.0, "n": 10, "log": True},
             "wn_T": {"min": 0.01, "max": 0.3, "n": 10, "log": True},
             "inertia_ratio": [0.8, 1.0, 1.25], "delay_samples": [0, 1], "ilc_type": ["control", "command"]}}}


def _children_cpu_s() -> float:
    use = resource.getrusage(resource.RUSAGE_CHILDREN)
    return use.ru_utime + use.ru_stime


def measure(spec_data: dict, workers: int) -> dict[str, float]:
    """Wall-clock throughput, and the CPU seconds the worker processes used (startup included).

    On a shared machine the wall clock depends on what else runs; points per
    worker CPU second times the core count is what the machine would give
    with its cores free.
    """
    spec = parse_spec(spec_data)
    cpu0, t0 = _children_cpu_s(), time.perf_counter()
    result = run_sweep(spec, workers=workers)
    wall, cpu = time.perf_counter() - t0, _children_cpu_s() - cpu0
    n = len(result.points)
    return {"points": n, "wall_s": wall, "points_per_min": 60.0 * n / wall, "worker_cpu_s": cpu,
            "ms_per_point_per_core": 1e3 * cpu / n,
            "points_per_min_if_cores_free": 60.0 * n / cpu * min(workers, os.cpu_count() or 1),
            "fail_fraction": sum(not p["passes"] for p in result.points) / n}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args()
    rnd = measure(RANDOM_SPEC, args.workers)
    grid = measure(GRID_SPEC, args.workers)
    res = {"random_points_per_min": rnd["points_per_min"], "grid_points_per_min": grid["points_per_min"],
           "random": rnd, "grid": grid, "workers": args.workers, "cpu_count": os.cpu_count()}
    targets = {"random_points_per_min": (">=", 1e4), "grid_points_per_min": (">=", 1e4)}
    judge(res, targets)
    if args.json:
        print(json.dumps(res))
    else:
        for name, r in (("random", rnd), ("grid", grid)):
            print(f"{name:6s} {r['points']:6d} points in {r['wall_s']:6.2f} s: {r['points_per_min']:8.0f} points/min "
                  f"({100 * r['fail_fraction']:.0f} % failing), {args.workers} workers; "
                  f"{r['ms_per_point_per_core']:.2f} ms of worker CPU per point, "
                  f"{r['points_per_min_if_cores_free']:.0f} points/min with the cores free")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
