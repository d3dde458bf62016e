"""Benchmark validation campaigns: points per minute (local, dask) and the scaling model.

A point is the analysis of its plant plus a validated run of 3 trials x 2 s
(``examples/campaign_paper.toml``'s settings).  Measured in one run: the
cost of one point in this process (split into analysis and run, after a
warm-up point), the same point's wall time in the campaign's worker
processes (mean of the records' ``wall_s.*`` of the local campaign), and
``ctilc run`` of the same plant, 3 trials x 2 s, as a subprocess (its own
start-up and imports included, its default job processes), the median of
three timings interleaved with the campaigns (so that both see the same
machine load, reported as ``load_avg_1min``);
then the wall time of ``--points`` points on the local executor and on a
dask LocalCluster with ``--workers`` processes.  Scaling model:
wall(N, W) = s + ceil(N / W) * c with ``c`` the in-process point cost and
``s`` (start-up and scheduling overhead) fitted from each executor's wall
time.  Targets: ``point_cost_over_run`` = the point's wall time
in the campaign worker / ``ctilc run`` alone <= 1.5; ``local_points_per_hour`` >= 60 on 2 workers.
With ``--json`` one JSON object with a ``targets`` entry.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from _targets import emit, judge

ROOT = Path(__file__).resolve().parents[1]


def _timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def _ctilc_run_s(spec, knobs) -> float:
    """Wall time of ``ctilc run`` of the point's plant (same overrides, 3 trials x 2 s) in a subprocess."""
    cmd = [sys.executable, "-m", "ctilc_runtime.cli", "run", "--json"]
    if spec.robot is not None:
        cmd += ["--robot", str(spec.robot)]
    if spec.config is not None:
        cmd += ["--config", str(spec.config)]
    for text in spec.point_overrides(knobs):
        cmd += ["--set", text]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    if proc.returncode not in (0, 1):
        raise RuntimeError(f"ctilc run failed (exit {proc.returncode}): {proc.stderr.strip()[-300:]}")
    return wall


def measure(n_points: int, workers: int) -> dict[str, float]:
    from ctilc_runtime.experiment.campaign import evaluate_point, run_campaign
    from ctilc_runtime.experiment.campaign_spec import load_campaign_spec

    spec = load_campaign_spec(ROOT / "examples" / "campaign_paper.toml")
    spec = dataclasses.replace(spec, n_points=n_points, shrink=False)
    knobs = spec.points()[0]
    evaluate_point(spec, 0, knobs)                   # warm imports and caches first
    rec = evaluate_point(spec, 0, knobs)
    load_start = os.getloadavg()[0]
    run_alone = [_ctilc_run_s(spec, knobs)]
    point_s = rec["wall_s.analysis"] + rec["wall_s.run"]
    out: dict[str, float] = {"point_s": point_s, "point_analysis_s": rec["wall_s.analysis"],
                             "point_run_s": rec["wall_s.run"], "points": n_points, "workers": workers}
    for executor in ("local", "dask"):
        t0 = time.perf_counter()
        res = run_campaign(spec, executor=executor, workers=workers)
        wall = time.perf_counter() - t0
        walls = [r["wall_s.analysis"] + r["wall_s.run"] for r in res.records]
        out[f"{executor}_wall_s"] = wall
        out[f"{executor}_point_in_worker_s"] = float(sum(walls) / len(walls))
        out[f"{executor}_points_per_min"] = 60.0 * n_points / wall
        out[f"{executor}_points_per_hour"] = 3600.0 * n_points / wall
        out[f"{executor}_overhead_s"] = wall - math.ceil(n_points / workers) * point_s
        run_alone.append(_ctilc_run_s(spec, knobs))      # interleaved: the same load as the campaigns
    run_alone_s = float(np.median(run_alone))
    out["ctilc_run_alone_s"] = run_alone_s
    out["load_avg_1min"] = 0.5 * (load_start + os.getloadavg()[0])
    out["point_cost_over_run"] = out["local_point_in_worker_s"] / run_alone_s
    out["point_in_process_over_run"] = point_s / run_alone_s
    out["note"] = (f"campaign scaling model: wall(N, W) = s + ceil(N / W) * {point_s:.2f} s per point; "
                   f"s = {out['local_overhead_s']:.1f} s (local), {out['dask_overhead_s']:.1f} s (dask); "
                   f"{out['local_points_per_min']:.2f} / {out['dask_points_per_min']:.2f} points/min (local / dask); "
                   f"a point in a worker {out['local_point_in_worker_s']:.2f} s vs ctilc run alone "
                   f"{run_alone_s:.2f} s")
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--points", type=int, default=4)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    res = measure(args.points, args.workers)
    # Issue 26: >= 60 points per hour on 2 workers, the default (ltv) prediction included (it is: the
    # campaign's runs validate with the default model).
    targets = {"point_cost_over_run": ("<=", 1.5), "local_points_per_hour": (">=", 60.0)}
    emit(judge(res, targets), args.json, width=28)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
