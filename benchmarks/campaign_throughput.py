"""Benchmark validation campaigns: points per minute (local, dask) and the scaling model.

A point is the analysis of its plant plus a validated run of 3 trials x 2 s
(``examples/campaign_paper.toml``'s settings).  Measured: the cost of one
point in this process (``c``, split into analysis and run), ``ctilc run``
alone with the same settings (its default two job processes), and the wall
time of ``--points`` points on the local executor and on a dask
LocalCluster with ``--workers`` processes.  Scaling model:
wall(N, W) = s + ceil(N / W) * c, with ``s`` (start-up and scheduling
overhead) fitted from each executor's wall time.  Target (issue 15): the
validated run of a point <= 1.5x ``ctilc run`` alone; the whole point
(with its analysis, which ``ctilc run`` does not do) is reported beside it.
With ``--json`` one JSON object with a ``targets`` entry.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def measure(n_points: int, workers: int) -> dict[str, float]:
    from ctilc_runtime.experiment.campaign import evaluate_point, run_campaign
    from ctilc_runtime.experiment.campaign_spec import load_campaign_spec
    from ctilc_runtime.experiment.config import run_settings
    from ctilc_runtime.experiment.run import run_experiment

    spec = load_campaign_spec(ROOT / "examples" / "campaign_paper.toml")
    spec = dataclasses.replace(spec, n_points=n_points, shrink=False)
    knobs = spec.points()[0]
    rec = evaluate_point(spec, 0, knobs)             # warm imports and caches first
    rec = evaluate_point(spec, 0, knobs)
    settings = run_settings(spec.load(knobs))
    run_alone_s = min(_timed(lambda: run_experiment(settings)) for _ in range(2))
    point_s = rec["wall_s.analysis"] + rec["wall_s.run"]
    out = {"point_s": point_s, "point_analysis_s": rec["wall_s.analysis"], "point_run_s": rec["wall_s.run"],
           "ctilc_run_alone_s": run_alone_s, "point_run_over_ctilc_run": rec["wall_s.run"] / run_alone_s,
           "point_total_over_ctilc_run": point_s / run_alone_s, "points": n_points, "workers": workers}
    for executor in ("local", "dask"):
        wall = _timed(lambda: run_campaign(spec, executor=executor, workers=workers))
        out[f"{executor}_wall_s"] = wall
        out[f"{executor}_points_per_min"] = 60.0 * n_points / wall
        out[f"{executor}_overhead_s"] = wall - math.ceil(n_points / workers) * point_s
    out["note"] = (f"campaign scaling model: wall(N, W) = s + ceil(N / W) * {point_s:.2f} s per point; "
                   f"s = {out['local_overhead_s']:.1f} s (local), {out['dask_overhead_s']:.1f} s (dask); "
                   f"{out['local_points_per_min']:.2f} / {out['dask_points_per_min']:.2f} points/min (local / dask)")
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--points", type=int, default=4)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    res = measure(args.points, args.workers)
    targets = {"point_run_over_ctilc_run": ("<=", 1.5)}
    res["targets"] = {k: {"op": op, "value": v, "met": bool(res[k] <= v)} for k, (op, v) in targets.items()}
    if args.json:
        print(json.dumps(res))
    else:
        for k, v in res.items():
            if k not in ("targets", "note"):
                print(f"{k:28s} {v:.4g}" if isinstance(v, float) else f"{k:28s} {v}")
        print(res["note"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
