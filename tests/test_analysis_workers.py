"""analyze in forked worker processes gives the same report as the serial loop (issue 17).

Each task is the same deterministic computation in either process, so the
JSON text must be identical byte for byte, not merely close.
"""

from __future__ import annotations

import pytest

from ilc_analysis.analysis import analyze
from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.compute.workers import nested_worker, resolve_workers, run_tasks

from ctilc_runtime.experiment.arm_plants import arm_plant_set
from ctilc_runtime.output.atomic import dumps_json


def _text(result) -> str:
    return dumps_json(result.to_dict())          # the text `ctilc analyze --json` writes


def test_parallel_analyze_equals_serial():
    """A 3-joint arm (examples/arms/three_link.xml, both coupled conditions): 5 tasks over 2 forked workers.
    The split into tasks does not depend on the arm; the paper's 6 joints cost 5x the suite's time here."""
    from pathlib import Path

    from ctilc_runtime.experiment.arm_config import load_arm_config

    config = load_arm_config(robot=str(Path(__file__).resolve().parents[1] / "examples" / "arms" / "three_link.xml"))
    plant_set = arm_plant_set(config)
    serial = analyze(config, plant_set=plant_set, workers=1)
    parallel = analyze(config, plant_set=plant_set, workers=2)
    assert serial.coupled is not None and set(serial.coupled) == {"control", "command"}
    assert _text(parallel) == _text(serial)


def _nested(_: int) -> tuple[bool, int]:
    return nested_worker(), resolve_workers(4, 8)


def test_a_worker_runs_its_own_tasks_serially():
    """Inside a worker, resolve_workers gives 1: a nested analyze does not fork again."""
    assert nested_worker() is False
    assert resolve_workers(4, 8) == min(4, 8) and resolve_workers(None, 1) == 1
    assert run_tasks(_nested, [(0,), (1,)], workers=2) == [(True, 1), (True, 1)]


def test_results_keep_the_task_order():
    assert run_tasks(pow, [(k, 2) for k in range(7)], workers=2) == [k * k for k in range(7)]


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "two"])
def test_workers_is_validated(bad):
    with pytest.raises((InvalidParameter, TypeError), match="workers"):
        resolve_workers(bad, 3)
