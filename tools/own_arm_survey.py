"""Bring-your-own-arm survey (issue 25): design, analyze and run every arm of a fixed list with defaults only.

Every fixed-base serial arm of example-robot-data (and the packaged RA605, and the hand-written arms of
``examples/arms/``) goes through ``ctilc design``, ``ctilc analyze`` and ``ctilc run --iterations N
--duration-s S``, each in its own process, with ``--json`` (and, with ``--text``, once more without): the
exit code (0 or 1 is a verdict, 2 bad input, anything else or a traceback on stderr a crash), the wall time
and, for ``run``, the verdicts per joint and ILC type of the default prediction model.  Trees (Baxter,
Tiago) need one chain named (``robot.tip_link``); their entries say so; finger_edu is run both with
defaults (MuJoCo refuses a link inertia: exit 2, naming it) and with ``robot.balance_inertia = true``.

Usage: ``python tools/own_arm_survey.py [--arms a,b,...] [--iterations 3] [--duration-s 2] [--text]
[--json FILE]``; prints a Markdown table.  Sequential on purpose (one arm at a time, one thread each).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _erd(rel: str) -> str:
    from ctilc_runtime.sim.robot.sources import example_robot_data_dir

    return str(example_robot_data_dir() / rel)


#: name -> (model, extra --set overrides, note)
ARMS: dict[str, tuple[str, tuple[str, ...], str]] = {
    "ra605": ("ra605", (), "packaged MJCF, the paper's setup"),
    "ur3": ("ur_description/urdf/ur3_robot.urdf", (), ""),
    "ur5": ("ur5", (), "builtin"),
    "ur10": ("ur10", (), "builtin"),
    "panda": ("panda", (), "builtin (fingers locked)"),
    "panda.urdf": ("panda_description/urdf/panda.urdf", (), "by path: fingers locked by auto"),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", (), ""),
    "kinova": ("kinova_description/robots/kinova.urdf", (), ""),
    "z1": ("z1_description/urdf/z1.urdf", (), "gripper locked by auto"),
    "so100": ("so_arm_description/urdf/so100.urdf", (), "gripper locked by auto"),
    "so101": ("so_arm_description/urdf/so101.urdf", (), "gripper locked by auto"),
    "finger_edu": ("finger_edu_description/robots/finger_edu.urdf", (), "defaults: a refused link inertia"),
    "finger_edu+balance": ("finger_edu_description/robots/finger_edu.urdf", ("robot.balance_inertia=true",),
                           "robot.balance_inertia = true"),
    "double_pendulum": ("double_pendulum_description/urdf/double_pendulum.urdf", (), "unlimited hinges"),
    "asr_twodof": ("asr_twodof_description/urdf/TwoDofs.urdf", (), ""),
    "borinot": ("borinot_description/urdf/borinot_flying_arm_2.urdf", (), "flying arm, base fixed"),
    "hextilt": ("hextilt_description/urdf/hextilt_flying_arm_5.urdf", (), "flying arm, base fixed"),
    "talos_left_arm": ("talos_data/robots/talos_left_arm.urdf", (), "gripper locked by auto"),
    "baxter": ("baxter_description/urdf/baxter.urdf", ('robot.tip_link="left_gripper"',),
               "tree: robot.tip_link = left_gripper"),
    "tiago": ("tiago_description/robots/tiago.urdf", ('robot.base_link="torso_lift_link"',
                                                      'robot.tip_link="arm_tool_link"', "robot.balance_inertia=true"),
              "tree: base torso_lift_link, tip arm_tool_link, balance_inertia"),
    "three_link.xml": (str(ROOT / "examples/arms/three_link.xml"), (), "hand-written MJCF, armature and gears"),
    "planar2.urdf": (str(ROOT / "examples/arms/planar2.urdf"), (), "hand-written"),
    "planar3.urdf": (str(ROOT / "examples/arms/planar3.urdf"), (), "hand-written"),
}


def _model(entry: str) -> str:
    return entry if entry in ("ra605", "ur5", "ur10", "panda") or entry.startswith("/") else _erd(entry)


def _ctilc(argv: list[str]) -> tuple[int, float, str, str]:
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "ctilc_runtime.cli", *argv], capture_output=True, text=True, env=env,
                       cwd=ROOT)
    return p.returncode, time.perf_counter() - t0, p.stdout, p.stderr


def _status(code: int, err: str) -> str:
    if "Traceback" in err or code not in (0, 1, 2):
        return f"CRASH({code})"
    return {0: "0", 1: "1", 2: "2"}[code]


def survey_arm(name: str, *, iterations: int, duration_s: float, text: bool,
               steps: tuple[str, ...] = ("design", "analyze", "run")) -> dict:
    """Every command on one arm: codes, times, verdicts (see the module docstring)."""
    model, sets, note = ARMS[name]
    base = ["--robot", _model(model), *[a for s in sets for a in ("--set", s)]]
    row: dict = {"arm": name, "note": note}
    for cmd, extra in (("design", []), ("analyze", []),
                       ("run", ["--iterations", str(iterations), "--duration-s", str(duration_s)])):
        if cmd not in steps:
            row[cmd], row[f"{cmd}_s"] = "-", 0.0
            continue
        code, wall, out, err = _ctilc([cmd, *base, *extra, "--json"])
        row[cmd] = _status(code, err)
        row[f"{cmd}_s"] = round(wall, 1)
        if code == 2 or row[cmd].startswith("CRASH"):
            row[f"{cmd}_error"] = (err.strip().splitlines() or [""])[-1][:400]
        if cmd == "design" and code == 0:
            row["n"] = json.loads(out)["n_joints"]
        if cmd == "run" and code in (0, 1):
            data = json.loads(out)
            if "error" in data:                      # diverged: refuted on every joint of both types
                row["run_error"] = data["error"].get("message", "")[:300]
                n = row.get("n", 0)
                row["verdicts"] = {k: ["refuted"] * n for k in ("CT+DOB+Ctrl-ILC", "CT+DOB+Cmd-ILC")}
                continue
            confs = data["configurations"]
            verdicts = {k: confs[k]["validation"]["verdict"]
                        for k in ("CT+DOB+Ctrl-ILC", "CT+DOB+Cmd-ILC") if "validation" in confs.get(k, {})}
            row["verdicts"] = verdicts
        if text:
            tcode, _, _, terr = _ctilc([cmd, *base, *extra])
            row[f"{cmd}_text"] = _status(tcode, terr)
    return row


def table(rows: list[dict]) -> str:
    """The Markdown table of the survey."""
    lines = ["| arm | n | design | analyze | run | validated / total | wall s (design, analyze, run) | note |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        flat = [v for vs in (r.get("verdicts") or {}).values() for v in vs]
        ver = f"{sum(v == 'validated' for v in flat)}/{len(flat)}" if flat else "-"
        other = [f"{v} {k.split('+')[-1]} J{i + 1}" for k, vs in (r.get("verdicts") or {}).items()
                 for i, v in enumerate(vs) if v != "validated"]
        note = "; ".join(x for x in (r["note"], ", ".join(other), r.get("design_error") or r.get("run_error") or
                                     r.get("analyze_error") or "") if x)
        cells = [r["arm"], str(r.get("n", "-"))]
        for c in ("design", "analyze", "run"):
            cells.append(r[c] + (f" / text {r[c + '_text']}" if c + "_text" in r else ""))
        cells += [ver, f"{r['design_s']}, {r['analyze_s']}, {r['run_s']}", note.replace("|", "/")]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--arms", default=",".join(ARMS), help="comma-separated names (default: all)")
    p.add_argument("--iterations", type=int, default=3)
    p.add_argument("--duration-s", type=float, default=2.0)
    p.add_argument("--text", action="store_true", help="also run every command without --json (no traceback)")
    p.add_argument("--json", type=Path, default=None, help="write the rows here")
    p.add_argument("--steps", default="design,analyze,run", help="commands to run (default: all three)")
    args = p.parse_args(argv)
    rows = []
    for name in args.arms.split(","):
        rows.append(survey_arm(name, iterations=args.iterations, duration_s=args.duration_s, text=args.text,
                               steps=tuple(args.steps.split(","))))
        print(table(rows[-1:]).splitlines()[-1], file=sys.stderr, flush=True)
        if args.json is not None:
            args.json.write_text(json.dumps(rows, indent=1))
    sys.stdout.write(table(rows))
    flat = [v for r in rows for vs in (r.get("verdicts") or {}).values() for v in vs]
    ok = sum(r["run"] in ("0", "1") and r["design"] == "0" for r in rows)
    print(f"\n{ok}/{len(rows)} arms design and run (exit 0/1); "
          f"{sum(v == 'validated' for v in flat)}/{len(flat)} verdicts validated", file=sys.stdout)
    return 0


if __name__ == "__main__":
    sys.exit(main())
