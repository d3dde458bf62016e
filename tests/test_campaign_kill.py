"""Issue 27: a campaign killed at random instants loses no finished point.

A tiny campaign (a 1-joint arm, 5 points of two 1 s trials) runs as a real process and is killed at
seeded random instants -- SIGKILL, SIGTERM and SIGINT in turn; every other run at an instant from its start
(the imports, the spec check of a resume: issue 27 lost every record there), the others at an instant
after the run's first new part (inside a point, a part write) -- then resumed, until it completes.  At
least one kill must find finished points to lose.  After every kill the finished
records are read back from the folder (pyarrow, in this process): every point readable before a kill must
be readable after it with the same record (``wall_s.*`` excepted), no part may be damaged, and the next
resume must not find the folder locked (a killed run leaves no stale lock).  SIGTERM and SIGINT must end
in at most one stderr line without a traceback (130 / 143, or the bare signal when it lands before the
command has installed its handler).  The printed figures are the issue's: kills, points lost (0).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from ctilc_runtime.experiment.campaign import scan_parts
from ctilc_runtime.experiment.campaign_spec import load_campaign_spec
from reliability_world import ONE_JOINT

ROOT = Path(__file__).resolve().parents[1]
POINTS = 5
KILLS = 4
SIGNALS = (signal.SIGKILL, signal.SIGTERM, signal.SIGINT)


def _start(spec: Path, out: Path, workers: int) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(ROOT), OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    return subprocess.Popen([sys.executable, "-m", "ctilc_runtime.cli", "campaign", "--spec", str(spec), "--out",
                             str(out), "--workers", str(workers), "--json"], cwd=out.parent, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def _records(out: Path, spec) -> dict[int, dict]:
    scan = scan_parts(out, spec)
    assert scan.damaged == () and scan.foreign == (), scan.damaged      # atomic parts: never torn
    return {i: {k: v for k, v in r.items() if not k.startswith("wall_s.")} for i, r in scan.records.items()}


def test_kills_at_random_instants_lose_no_finished_point(tmp_path: Path) -> None:
    robot = tmp_path / "one.xml"
    robot.write_text(ONE_JOINT.format(range='range="-3 3"', actuator="motor"))
    spec_path = tmp_path / "spec.toml"
    spec_path.write_text(f'[campaign]\nrobot = "{robot}"\npoints = {POINTS}\nseed = 2\niterations = 2\n'
                         f'duration_s = 1.0\nshrink = false\n[campaign.knobs]\n'
                         f'"experiment.seed" = {{int_uniform = [0, 99]}}\n'
                         f'"mismatch.payload_mass_kg" = {{uniform = [0.0, 0.5]}}\n')
    spec = load_campaign_spec(spec_path)
    out = tmp_path / "campaign"
    rng = np.random.default_rng(27)                     # seeded: the same instants on every run
    seen: dict[int, dict] = {}
    lost, kills, history, finished_at_kill = 0, 0, [], []
    for k in range(KILLS + 20):
        before = len(list((out / "points").glob("part-*.parquet"))) if (out / "points").is_dir() else 0
        proc = _start(spec_path, out, workers=k % 2)
        sig = SIGNALS[kills % len(SIGNALS)]
        if kills < KILLS:
            # even runs: an instant from the start (imports, the spec check of a resume); odd runs: an instant
            # after this run's first new part (inside a point, a part write, the next chunk)
            if k % 2 == 1:
                _wait_for_part(out, before, proc)
            if _wait(proc, float(rng.uniform(0.5, 4.0) if k % 2 == 0 else rng.uniform(0.0, 1.5))):
                finished_at_kill.append(len(_records(out, spec)))
                proc.send_signal(sig)
                kills += 1
        else:
            proc.wait(timeout=300)
        _, err = proc.communicate(timeout=120)
        if proc.returncode in (0, 1):
            assert "locked" not in err, err
        if sig != signal.SIGKILL:
            assert "Traceback" not in err and len(err.splitlines()) <= 1, err
            assert proc.returncode in (0, 1, 130, 143, -signal.SIGTERM, -signal.SIGINT), (proc.returncode, err)
        now = _records(out, spec)
        lost += sum(1 for i, r in seen.items() if now.get(i) != r)
        seen.update(now)
        history.append((len(now), proc.returncode))
        if proc.returncode in (0, 1) and len(now) == POINTS:
            break
    print(f"\ncampaign kill test: {kills} kills at random instants (points finished when killed "
          f"{finished_at_kill}), points finished after each run {[n for n, _ in history]}, return codes "
          f"{[c for _, c in history]}, points lost: {lost}")
    assert kills >= 3 and max(finished_at_kill) >= 1 and lost == 0     # some kill had finished points to lose
    assert sorted(seen) == list(range(POINTS))
    assert all(seen[i][f"knob.{k}"] == v for i, p in enumerate(spec.points()) for k, v in p.items())
    assert not (out / ".ctilc-previous").exists()


def _wait(proc: subprocess.Popen, delay_s: float) -> bool:
    """Wait ``delay_s``; True when the process is still running (then it is killed)."""
    try:
        proc.wait(timeout=delay_s)
    except subprocess.TimeoutExpired:
        return True
    return False


def _wait_for_part(out: Path, before: int, proc: subprocess.Popen, timeout_s: float = 180.0) -> None:
    """Until the run has written a part file more than the ``before`` the folder held (or it ended)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and proc.poll() is None:
        if (out / "points").is_dir() and len(list((out / "points").glob("part-*.parquet"))) > before:
            return
        time.sleep(0.02)
