"""Issue 27: a campaign killed at random instants loses no finished point.

A tiny campaign (a 1-joint arm, 5 points of two 1 s trials) runs as a real process and is killed at
seeded random instants -- SIGKILL, SIGTERM and SIGINT in turn, in the import, the spec check of a resume,
a point, a part write or the summary -- then resumed, until it completes.  After every kill the finished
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
    lost, kills, history = 0, 0, []
    for k in range(KILLS + 20):
        proc = _start(spec_path, out, workers=k % 2)
        sig = SIGNALS[kills % len(SIGNALS)]
        delay_s = float(rng.uniform(0.5, 5.0)) if kills < KILLS else None
        try:
            proc.wait(timeout=delay_s if delay_s is not None else 300)
        except subprocess.TimeoutExpired:
            proc.send_signal(sig)
            kills += 1
        _, err = proc.communicate(timeout=120)
        if delay_s is None or proc.returncode in (0, 1):
            assert proc.returncode in (0, 1) and "locked" not in err, err
        if sig != signal.SIGKILL:
            assert "Traceback" not in err and len(err.splitlines()) <= 1, err
            assert proc.returncode in (0, 1, 130, 143, -signal.SIGTERM, -signal.SIGINT), (proc.returncode, err)
        now = _records(out, spec)
        lost += sum(1 for i, r in seen.items() if now.get(i) != r)
        seen.update(now)
        history.append((kills, len(now), proc.returncode))
        if proc.returncode in (0, 1) and len(now) == POINTS:
            break
    print(f"\ncampaign kill test: {kills} kills at random instants, points finished after each run "
          f"{[n for _, n, _ in history]}, return codes {[c for _, _, c in history]}, points lost: {lost}")
    assert kills >= 3 and lost == 0
    assert sorted(seen) == list(range(POINTS))
    assert all(seen[i][f"knob.{k}"] == v for i, p in enumerate(spec.points()) for k, v in p.items())
    assert not (out / ".ctilc-previous").exists()
