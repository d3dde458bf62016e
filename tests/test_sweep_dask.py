"""The dask executor: a LocalCluster on loopback gives the local executor's results, point for point.

Skipped only when dask.distributed is not installed (the ``dask`` extra).
"""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Iterator

import pytest

distributed = pytest.importorskip("distributed")

from ctilc_runtime.cli import main  # noqa: E402
from ctilc_runtime.experiment.sweep import run_sweep  # noqa: E402
from ilc_analysis.config.sweep_spec import parse_spec  # noqa: E402

SPEC = {"sweep": {"kind": "random", "seed": 5, "samples": 80, "max_counterexamples": 2,
                  "ranges": {"zeta": [0.5, 1.5], "wn_T": [0.02, 1.2], "inertia_ratio": [0.7, 2.5],
                             "ilc_type": ["control", "command"]}}}


@pytest.fixture(scope="module")
def scheduler() -> Iterator[str]:
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                       dashboard_address=None)
    try:
        yield cluster.scheduler_address
    finally:
        cluster.close()


def test_dask_equals_local_point_for_point(scheduler: str) -> None:
    spec = parse_spec(SPEC)
    local = run_sweep(spec, workers=0)
    remote = run_sweep(spec, executor="dask", scheduler=scheduler)
    assert len(remote.points) == 80 and not remote.all_hold        # the spec reaches failing corners
    assert remote.points == local.points
    assert remote.counterexamples == local.counterexamples and len(local.counterexamples) == 2   # shrunk there too


def test_cli_on_the_cluster(tmp_path: Path, scheduler: str) -> None:
    spec = tmp_path / "spec.toml"
    spec.write_text('[sweep]\nkind = "grid"\n[sweep.grid]\nwn_T = [0.06, 1.0]\nilc_type = ["control", "command"]\n')
    outs = []
    for extra in (["--executor", "dask", "--scheduler", scheduler], ["--workers", "0"]):
        buf = io.StringIO()
        assert main(["sweep", "--spec", str(spec), "--json", *extra], out=buf) == 1
        outs.append(json.loads(buf.getvalue()))
    assert outs[0]["points"] == outs[1]["points"] and len(outs[0]["points"]) == 4
    assert outs[0]["summary"]["executor"] == "dask" and outs[1]["summary"]["executor"] == "local"


def test_bad_scheduler_address_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = tmp_path / "spec.toml"
    spec.write_text('[sweep]\nkind = "grid"\n[sweep.grid]\nzeta = 1.0\n')
    code = main(["sweep", "--spec", str(spec), "--executor", "dask", "--scheduler", "nope://x:1"], out=io.StringIO())
    assert code == 2 and "scheduler: expected a reachable dask scheduler, got 'nope://x:1'" in capsys.readouterr().err


@pytest.mark.filterwarnings("ignore:Port 8787 is already in use")
def test_own_local_cluster_when_no_scheduler_is_given() -> None:
    spec = parse_spec({"sweep": {"kind": "grid", "shrink": False, "grid": {"wn_T": [0.06, 1.0]}}})
    result = run_sweep(spec, executor="dask", workers=1)
    assert result.points == run_sweep(spec, workers=0).points
    assert [p["passes"] for p in result.points] == [True, False]
