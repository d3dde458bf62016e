"""The laws section simulates the CT and CT+DOB baselines once for every law, and runs the laws in
parallel: both must leave every figure unchanged.

Reference: the same experiment run the plain way (every job simulated, one process), compared
whole (``to_dict``), so any difference in a trial, a validation or a table would show.
"""

from __future__ import annotations

import json
import multiprocessing
from concurrent.futures import ProcessPoolExecutor

import pytest

from ctilc_runtime import load_runtime_config
from ctilc_runtime.experiment.runtime_config import run_settings
from ctilc_runtime.experiment.jobs import run_jobs
from ctilc_runtime.experiment.run import baseline_jobs, run_experiment
from ctilc_runtime.report import laws_section as laws_mod
from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.compute.workers import resolve_workers

SHORT = ["experiment.iterations=2", "experiment.duration_s=1.0", "experiment.workers=1"]


def _dump(result) -> str:
    d = result.to_dict()
    return json.dumps(d, sort_keys=True, default=str)


@pytest.mark.slow
def test_baselines_of_another_law_give_the_same_experiment():
    base_cfg = laws_mod.law_config(load_runtime_config(None, SHORT), "inversion")
    p_cfg = laws_mod.law_config(load_runtime_config(None, SHORT), "p")
    base = run_jobs(run_settings(base_cfg), baseline_jobs(run_settings(base_cfg)), workers=1)
    assert [r.job.configuration for r in base] == ["CT", "CT+DOB"]
    plain = run_experiment(run_settings(p_cfg), workers=1)
    shared = run_experiment(run_settings(p_cfg), workers=1, baselines=base)
    assert _dump(shared) == _dump(plain)


def test_baselines_are_refused_when_writing_files(tmp_path):
    settings = run_settings(load_runtime_config(None, SHORT))

    class Fake:                              # never simulated: the refusal comes first
        job = baseline_jobs(settings)[0]

    with pytest.raises(InvalidParameter, match="baselines"):
        run_experiment(settings, out=tmp_path, baselines=[Fake()])


def _inner(_x: int) -> tuple[int, int]:
    return resolve_workers(2, 4), resolve_workers(2, 4, nested=True)


def test_nesting_only_when_asked():
    ctx = multiprocessing.get_context("fork")
    with ProcessPoolExecutor(1, mp_context=ctx) as pool:      # a worker process, as the report's pool
        assert pool.submit(_inner, 0).result() == (1, 2)
    with ctx.Pool(1) as pool:                                 # a daemon: never a child, even when asked
        assert pool.map(_inner, [0]) == [(1, 1)]
