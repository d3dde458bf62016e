"""Issue 27: hostile trial logs, robot files, bags, campaigns and outputs, table-driven.

Every case states the exit code and the text of the one stderr line it must give (the argument, key or
file named), and is checked for: no traceback, bounded wall time, and no file outside ``--out`` changed
(a snapshot of the test's folders by inode, size and mtime before and after).  In-process cases run
in a daemon thread with a deadline (a FIFO that would block fails the case, it cannot hang the suite);
cases marked ``process`` run as a real ``ctilc`` process under a 2 GB address-space limit (a device that
never ends, a file or archive larger than memory: the bound must hold before anything is read).  References are the files the cases build
(numpy arrays, MJCF/URDF text, rosbags' writer) and the bounds stated in the README / ``ilc_analysis.limits``.
"""

from __future__ import annotations

import io
import os
import resource
import shutil
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
import pytest

from ctilc_runtime.cli import main
from reliability_world import World, build_world

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Case:
    """One hostile input: ``build(world, tmp) -> argv``; ``code`` None means "a verdict" (0 or 1)."""

    group: str
    name: str
    build: Callable[[World, Path], list[str]]
    code: int | None = 2
    needle: str | None = None
    lines: int = 1
    process: bool = False
    timeout_s: float = 30.0


CASES: list[Case] = []


def case(group: str, name: str, **kw) -> Callable:
    def deco(fn: Callable[[World, Path], list[str]]) -> Callable:
        CASES.append(Case(group, name, fn, **kw))
        return fn
    return deco


# --------------------------------------------------------------------------- helpers
def _rows(path: Path) -> tuple[list[str], list[list[str]]]:
    lines = path.read_text().splitlines()
    return lines[0].split(","), [ln.split(",") for ln in lines[1:]]


def _write_rows(path: Path, head: list[str], rows: list[list[str]]) -> None:
    path.write_text("\n".join([",".join(head)] + [",".join(r) for r in rows]) + "\n")


def _edit(path: Path, column: str, fn: Callable[[int, str], str]) -> None:
    head, rows = _rows(path)
    j = head.index(column)
    for i, r in enumerate(rows):
        r[j] = fn(i, r[j])
    _write_rows(path, head, rows)


def _cell(path: Path, column: str, row: int, value: str) -> None:
    _edit(path, column, lambda i, x: value if i == row - 1 else x)


def _meta(path: Path, old: str, new: str) -> None:
    text = (path / "meta.toml").read_text()
    assert old in text, old
    (path / "meta.toml").write_text(text.replace(old, new, 1))


def _set(w: World, tmp: Path) -> Path:
    return w.copy_run(tmp) / "ct_dob_ctrl_ilc" / "trials"


def _validate(path: Path, *extra: str) -> list[str]:
    return ["validate", "--trials", str(path), *extra]


def _learn(path: Path, out: Path, *extra: str) -> list[str]:
    return ["learn", "--trials", str(path), "--out", str(out), *extra]


# ======================================================================= trial logs: tampering and records
@case("logs", "input x3", needle="expected trial 2's input to be the law's update of trial 1")
def _(w, tmp):
    s = _set(w, tmp)
    _edit(s / "trial_002.csv", "v.j1", lambda i, x: repr(3 * float(x)))
    return _validate(s)


@case("logs", "input zeroed", needle="column 'v.j1'")
def _(w, tmp):
    s = _set(w, tmp)
    _edit(s / "trial_002.csv", "v.j1", lambda i, x: "0.0")
    return _validate(s)


@case("logs", "trials swapped", needle="expected trial 1's input to be the law's update of trial 0")
def _(w, tmp):
    s = _set(w, tmp)
    (s / "trial_001.csv").rename(s / "x.csv")
    (s / "trial_002.csv").rename(s / "trial_001.csv")
    (s / "x.csv").rename(s / "trial_002.csv")
    return _validate(s)


@case("logs", "another trajectory", needle="expected the desired trajectory of")
def _(w, tmp):
    s = _set(w, tmp)
    _edit(s / "trial_002.csv", "q_d.j1", lambda i, x: repr(float(x) + 1e-3))
    return _validate(s)


@case("logs", "companion from another trajectory", needle="noise_free/trials/trial_001.csv: column 'q_d.j1'")
def _(w, tmp):
    s = _set(w, tmp)
    _edit(s.parent / "noise_free" / "trials" / "trial_001.csv", "q_d.j1", lambda i, x: repr(float(x) + 1e-3))
    return _validate(s)


@case("logs", "reference from another trajectory", needle="ct_dob/trials/trial_000.csv: column 'q_d.j1'")
def _(w, tmp):
    s = _set(w, tmp)
    _edit(s.parent.parent / "ct_dob" / "trials" / "trial_000.csv", "q_d.j1", lambda i, x: repr(float(x) - 2e-3))
    return _validate(s)


@case("logs", "noise-free input tampered", needle="noise_free/trials/trial_002.csv: column 'v.j1'")
def _(w, tmp):
    s = _set(w, tmp)
    _edit(s.parent / "noise_free" / "trials" / "trial_002.csv", "v.j1", lambda i, x: repr(1.5 * float(x)))
    return _validate(s)


for _name, _col, _value, _needle in (
        ("cell 1e300", "q.j1", "1e300", "column 'q.j1', row 7: expected |value| <= 1e+06"),
        ("cell 1e308", "q_d.j1", "1e308", "column 'q_d.j1', row 7: expected |value| <= 1e+06"),
        ("cell -1e300 in v", "v.j1", "-1e300", "column 'v.j1', row 7: expected |value| <= 1e+06"),
        ("subnormal cell", "q.j1", "1e-310", "0 or a normal number"), ("inf cell", "q.j1", "inf", "finite"),
        ("nan cell", "tau.j1", "nan", "column 'tau.j1', row 7: expected a finite number"),
        ("text cell", "q.j1", "0x1p3", "'q.j1', row 7")):
    @case("logs", _name, needle=_needle)
    def _(w, tmp, col=_col, value=_value):
        s = _set(w, tmp)
        _cell(s / "trial_001.csv", col, 7, value)
        return _validate(s)


@case("logs", "q = q_d everywhere", needle="got q = q_d in every row of every trial")
def _(w, tmp):
    s = _set(w, tmp)
    for f in sorted(s.glob("trial_*.csv")):
        head, rows = _rows(f)
        for r in rows:
            r[head.index("q.j1")] = r[head.index("q_d.j1")]
        _write_rows(f, head, rows)
    return _validate(s, "--as-law")          # past the input check: the degenerate data itself is refused


@case("logs", "missing noise-free companion", needle="key 'related.noise_free': expected a trial-log folder")
def _(w, tmp):
    s = _set(w, tmp)
    shutil.rmtree(s.parent / "noise_free")
    return _validate(s)


@case("logs", "missing reference companion", needle="key 'related.reference': expected a trial-log folder")
def _(w, tmp):
    s = _set(w, tmp)
    shutil.rmtree(s.parent.parent / "ct_dob")
    return _validate(s)


@case("logs", "companion of another law", needle="noise_free/trials/meta.toml: key 'ilc.robust_order'")
def _(w, tmp):
    s = _set(w, tmp)
    _meta(s.parent / "noise_free" / "trials", "robust_order = 2", "robust_order = 3")
    return _validate(s)


for _name, _flags, _needle in (
        ("another law", ["--set", "ilc.law=p", "--set", "ilc.gain=0.5"], "ilc.law: expected 'inversion' as"),
        ("another kp", ["--set", "pd.kp=3000"], "pd.kp: expected ["),
        ("another robust cutoff", ["--set", "ilc.robust_cutoff_hz=5"], "ilc.robust_cutoff_hz: expected ["),
        ("zero phase", ["--set", "ilc.zero_phase=true"], "ilc.zero_phase: expected False"),
        ("another delay", ["--set", "plant.delay_samples=2"], "plant.delay_samples: expected 0"),
        ("another DOB cutoff", ["--set", "dob.cutoff_hz=5"], "dob.cutoff_hz: expected ["),
        ("another law gain", ["--set", "ilc.law=p", "--set", "ilc.gain=0.5", "--set", "ilc.gain_command=0.7"],
         "ilc.law: expected 'inversion'"),
        ("another robot", ["--robot", "ra605"], "robot.model: expected '"),
        ("printed law", ["--set", "ilc.learning=printed"], "ilc.learning: expected 'derived'")):
    @case("records", f"validate {_name}", needle=_needle)
    def _(w, tmp, flags=tuple(_flags)):
        return _validate(w.ctrl, *flags)

    @case("records", f"learn {_name}", needle=_needle)
    def _(w, tmp, flags=tuple(_flags)):
        return _learn(w.ctrl, tmp / "next.csv", *flags)


@case("records", "--as-law asks what another law would do", code=None, lines=0)
def _(w, tmp):
    return _learn(w.ctrl, tmp / "next.csv", "--set", "ilc.law=p", "--set", "ilc.gain=0.5", "--as-law")


@case("records", "--config of another law", needle="ilc.law: expected 'inversion' as")
def _(w, tmp):
    cfg = tmp / "p.toml"
    cfg.write_text((w.ctrl / "config.toml").read_text() + '\n')
    text = cfg.read_text().replace("[ilc]\n", '[ilc]\nlaw = "p"\ngain = 0.5\n', 1)
    cfg.write_text(text)
    return _validate(w.ctrl, "--config", str(cfg))


@case("records", "edited ilc.config", needle="ilc.config: expected the file the trials ran with")
def _(w, tmp):
    s = _set(w, tmp)
    (s / "config.toml").write_text((s / "config.toml").read_text() + "\n# edited\n")
    return _validate(s)


@case("records", "robot file changed since the run", needle="robot.model: expected the model file the trials ran")
def _(w, tmp):
    s = _set(w, tmp)
    for meta in s.parent.parent.glob("**/meta.toml"):          # every set of the run recorded the old file
        text = meta.read_text()
        start = text.index('file_sha256 = "') + len('file_sha256 = "')
        meta.write_text(text[:start] + "0" * 64 + text[start + 64:])
    return _validate(s)


@case("records", "v1 set loads with a note", code=None, needle="is trial-log format v1")
def _(w, tmp):
    return _learn(w.path("v1set"), tmp / "next.csv")


@case("records", "1001 trials in numeric order", code=None, needle="records no learning law")
def _(w, tmp):
    return _learn(w.path("set1001"), tmp / "next.csv", "--trial", "1000")


@case("records", "recorded set validates", code=None, lines=0)
def _(w, tmp):
    return _validate(w.ctrl)


# ======================================================================= trial logs: format and bounds
for _name, _change, _needle in (
        ("version 3", ("version = 2", "version = 3"), "key 'version': expected 1 or 2"),
        ("another format", ('format = "ctilc-trials"', 'format = "csv"'), "key 'format'"),
        ("unit of v", ('v = "rad/s^2"', 'v = "rad"'), "key 'units.v'"),
        ("dt_s subnormal", ("dt_s = 0.001", "dt_s = 1e-310"), "key 'dt_s'"),
        ("duplicate joints", ('joints = ["j1"]', 'joints = ["j1", "j1"]'), "key 'joints'"),
        ("coupling not square", ("coupling_M_inv_M0 = [[", "coupling_M_inv_M0 = [[1.0, 2.0], ["),
         "key 'plant.coupling_M_inv_M0': expected a"),
        ("related not a table", ("[related]\n", "[related.nested]\n"), "key 'related': expected a table")):
    @case("format", _name, needle=_needle)
    def _(w, tmp, change=_change):
        s = _set(w, tmp)
        _meta(s, *change)
        return _validate(s)


for _name, _value, _needle in (("coupling 1e300", "[[1e300]]", "magnitude <= 1000"),
                               ("coupling zero diagonal", "[[0.0]]", "expected diagonal entries in [0.001, 1000]"),
                               ("coupling subnormal entry", "[[1e-310]]", "0 or normal entries"),
                               ("coupling as text", '"abc"', "expected a 1 x 1 matrix of numbers")):
    @case("format", _name, needle=_needle)
    def _(w, tmp, value=_value):
        s = _set(w, tmp)
        text = (s / "meta.toml").read_text()
        start = text.index("coupling_M_inv_M0 = ")
        end = text.index("\n", start)
        (s / "meta.toml").write_text(text[:start] + f"coupling_M_inv_M0 = {value}" + text[end:])
        return _validate(s)


@case("format", "BOM in meta.toml and a trial file", code=None, lines=0)
def _(w, tmp):
    s = _set(w, tmp)
    for f in (s / "meta.toml", s / "trial_001.csv"):
        f.write_bytes(b"\xef\xbb\xbf" + f.read_bytes())
    return _validate(s)


@case("format", "gap in the numbering", needle="where trial_001 belongs")
def _(w, tmp):
    s = _set(w, tmp)
    (s / "trial_001.csv").rename(s / "trial_007.csv")
    return _validate(s)


@case("format", "two files for one trial", needle="expected one file per trial")
def _(w, tmp):
    s = _set(w, tmp)
    shutil.copy(s / "trial_001.csv", s / "trial_0001.csv")
    return _validate(s)


@case("format", "junk parquet trial", needle="trial_002.parquet: expected a parquet table")
def _(w, tmp):
    s = _set(w, tmp)
    (s / "trial_002.csv").unlink()
    (s / "trial_002.parquet").write_bytes(b"PAR1" + bytes(200))
    return _validate(s)


@case("format", "ragged row", needle="row 4: expected")
def _(w, tmp):
    s = _set(w, tmp)
    lines = (s / "trial_001.csv").read_text().splitlines()
    lines[4] += ",1.0"
    (s / "trial_001.csv").write_text("\n".join(lines) + "\n")
    return _validate(s)


@case("format", "unknown column", needle="column 'w.j1'")
def _(w, tmp):
    s = _set(w, tmp)
    head, rows = _rows(s / "trial_001.csv")
    _write_rows(s / "trial_001.csv", head + ["w.j1"], [r + ["0.0"] for r in rows])
    return _validate(s)


@case("format", "non-uniform time", needle="column 't_s', row 10: expected uniform time steps")
def _(w, tmp):
    s = _set(w, tmp)
    _cell(s / "trial_002.csv", "t_s", 10, "0.0095")
    return _validate(s)


@case("format", "trial 0 with an input", needle="expected trial 0 without ILC input")
def _(w, tmp):
    s = _set(w, tmp)
    _cell(s / "trial_000.csv", "v.j1", 3, "0.5")
    return _validate(s)


@case("format", "--trial out of range", needle="--trial: expected a logged trial index in [0, 2]")
def _(w, tmp):
    return _learn(w.ctrl, tmp / "n.csv", "--trial", "7")


@case("bounds", "trial file linked to /dev/zero", needle="got a symbolic link to '/dev/zero'", process=True)
def _(w, tmp):
    s = _set(w, tmp)
    (s / "trial_002.csv").unlink()
    os.symlink("/dev/zero", s / "trial_002.csv")
    return _validate(s)


@case("bounds", "trial file is a FIFO", needle="got a FIFO (named pipe)")
def _(w, tmp):
    s = _set(w, tmp)
    (s / "trial_002.csv").unlink()
    os.mkfifo(s / "trial_002.csv")
    return _validate(s)


@case("bounds", "meta.toml is a FIFO", needle="--trials: expected a regular file, got a FIFO")
def _(w, tmp):
    s = _set(w, tmp)
    (s / "meta.toml").unlink()
    os.mkfifo(s / "meta.toml")
    return _validate(s)


@case("bounds", "trial of 100001 rows", needle="expected at most 100000 rows of samples")
def _(w, tmp):
    s = _set(w, tmp)
    head, rows = _rows(s / "trial_001.csv")
    line = ",".join(["0"] * len(head))
    (s / "trial_001.csv").write_text(",".join(head) + "\n" + (line + "\n") * 100_001)
    return _validate(s)


@case("bounds", "trial file of 300 MB", needle="expected a file of at most", process=True)
def _(w, tmp):
    s = _set(w, tmp)
    (s / "trial_001.csv").unlink()
    with open(s / "trial_001.csv", "wb") as fh:
        fh.truncate(300 * 2 ** 20)
    return _validate(s)


@case("bounds", "meta.toml of 300 MB", needle="expected a file of at most 1000000 bytes")
def _(w, tmp):
    s = _set(w, tmp)
    (s / "meta.toml").unlink()
    with open(s / "meta.toml", "wb") as fh:
        fh.truncate(300 * 2 ** 20)
    return _validate(s)


# ======================================================================= learn --out: nothing a user owns replaced
@case("out", "/dev/null", needle="got a character device '/dev/null'")
def _(w, tmp):
    return _learn(w.ctrl, Path("/dev/null"), "--force")


@case("out", "a FIFO", needle="got a FIFO (named pipe)")
def _(w, tmp):
    os.mkfifo(tmp / "pipe.csv")
    return _learn(w.ctrl, tmp / "pipe.csv", "--force")


@case("out", "a symbolic link", needle="got a symbolic link")
def _(w, tmp):
    (tmp / "mine.csv").write_text("mine\n")
    os.symlink(tmp / "mine.csv", tmp / "link.csv")
    return _learn(w.ctrl, tmp / "link.csv", "--force")


@case("out", "its own --config", needle="expected a file that is not an input of this command")
def _(w, tmp):
    shutil.copy(w.ctrl / "config.toml", tmp / "u.toml")
    return _learn(w.ctrl, tmp / "u.toml", "--config", str(tmp / "u.toml"), "--force")


@case("out", "the set's ilc.config outside the set", needle="expected a file that is not an input of this command")
def _(w, tmp):
    s = _set(w, tmp)
    shutil.move(s / "config.toml", s.parent / "cfg.toml")
    _meta(s, 'config = "config.toml"', 'config = "../cfg.toml"')
    return _learn(s, s.parent / "cfg.toml", "--force", "--as-law")


@case("out", "a hard link to a trial file", needle="expected a file that is not an input of this command")
def _(w, tmp):
    s = _set(w, tmp)
    os.link(s / "trial_001.csv", tmp / "alias.csv")
    return _learn(s, tmp / "alias.csv", "--force")


for _name in ("trial_003.parquet", "TRIAL_010.CSV", "meta.toml", "trial_000.csv"):
    @case("out", f"set/{_name}", needle="expected a new file that is not a trial log of the set")
    def _(w, tmp, name=_name):
        s = _set(w, tmp)
        return _learn(s, s / name, "--force")


@case("out", "an existing file without --force", needle="or --force to replace a regular file")
def _(w, tmp):
    (tmp / "old.csv").write_text("old\n")
    return _learn(w.ctrl, tmp / "old.csv")


@case("out", "a folder", needle="--out: expected a CSV file path, got the folder")
def _(w, tmp):
    return _learn(w.ctrl, tmp)


@case("out", "inside a run folder", needle="expected a path outside folders another ctilc command wrote")
def _(w, tmp):
    return _learn(w.ctrl, w.run / "next.csv")


@case("out", "a new file", code=None, lines=0)
def _(w, tmp):
    return _learn(w.ctrl, tmp / "next.csv")


@case("out", "--force over a regular non-input", code=None, lines=0)
def _(w, tmp):
    (tmp / "old.csv").write_text("old\n")
    return _learn(w.ctrl, tmp / "old.csv", "--force")


# ======================================================================= robot files
for _file, _needle in (("eq.xml", "got the <equality> constraint <joint> 'couple'"),
                       ("weld.xml", "got the <equality> constraint <weld> 'glue'"),
                       ("mimic.urdf", "mimic.urdf: expected independent joints"),
                       ("servo.xml", "expected <motor> actuators on joints"),
                       ("noname.urdf", "noname.urdf: expected a name on every <joint>"),
                       ("ball.xml", "ball.xml: expected revolute joints only, got ball joint 'j1'"),
                       ("empty.xml", "expected well-formed XML in"),
                       ("latin.urdf", "expected a UTF-8 text file"),
                       ("fifo", "robot.model: expected a regular file, got a FIFO"),
                       ("zero.link", "robot.model: expected a regular file, got a character device"),
                       ("sparse.bin", "robot.model: expected a file of at most 16777216 bytes")):
    @case("robot", _file, needle=_needle)
    def _(w, tmp, f=_file):
        return ["design", "--robot", str(w.path(f))]


for _file in ("one.xml", "norange.xml", "bom.urdf", "two.urdf"):
    @case("robot", f"{_file} is designed", code=0, lines=0)
    def _(w, tmp, f=_file):
        return ["design", "--robot", str(w.path(f)), "--json"]


@case("robot", "1-joint run in text mode", code=None, lines=0, timeout_s=60.0)
def _(w, tmp):
    return ["run", "--robot", str(w.one), "--iterations", "2", "--duration-s", "1"]


@case("robot", "1-joint analyze", code=None, lines=0)
def _(w, tmp):
    return ["analyze", "--robot", str(w.one)]


# ======================================================================= import-bag
def _bag(w: World, tmp: Path, name: str, *extra: str) -> list[str]:
    return ["import-bag", str(w.path(name)), "--ilc-input", "/ilc/input", "--trial-marker", "/ilc/trial", "--kind",
            "control", "--dt-s", "0.001", "--out", str(tmp / "imported"), *extra]


for _name, _needle in (("bag_truncated", "BAG: expected a readable ROS 2 bag"),
                       ("junk.mcap", "BAG: expected a readable ROS 2 bag"),
                       ("bag_badmeta", "Could not load YAML"),
                       ("bag_nometa", "BAG: expected a readable ROS 2 bag"),
                       ("fifo", "BAG: expected a regular file, got a FIFO"),
                       ("bag_other_joint", "--desired: expected the joints ['shoulder', 'elbow']"),
                       ("bag_1e300", "|value| <= 1e+06")):
    @case("bag", _name, needle=_needle)
    def _(w, tmp, name=_name):
        return _bag(w, tmp, name)


@case("bag", "joints mapped by name", code=0, lines=0)
def _(w, tmp):
    return _bag(w, tmp, "bag_swapped")


@case("bag", "a missing topic", needle="--ilc-input: expected a topic of")
def _(w, tmp):
    return ["import-bag", str(w.path("bag_ok")), "--ilc-input", "/nope", "--trial-marker", "/ilc/trial", "--kind",
            "control", "--dt-s", "0.001", "--out", str(tmp / "imported")]


# ======================================================================= campaign
_TINY = """[campaign]
robot = "{robot}"
points = {points}
seed = 1
iterations = 2
duration_s = {duration}
shrink = false
[campaign.knobs]
"experiment.seed" = {{int_uniform = [0, 99]}}
"""


def _spec(w: World, tmp: Path, *, points: int = 1, duration: str = "1.0") -> Path:
    path = tmp / "spec.toml"
    path.write_text(_TINY.format(robot=w.one, points=points, duration=duration))
    return path


def _campaign_folder(tmp: Path, parts: dict[str, bytes]) -> Path:
    folder = tmp / "camp"
    (folder / "points").mkdir(parents=True)
    for name, data in parts.items():
        (folder / "points" / name).write_bytes(data)
    (folder / ".ctilc-manifest").write_text("# files\n# command: campaign\n" +
                                            "".join(f"points/{n}\n" for n in parts))
    return folder


def _parquet(rows: list[dict]) -> bytes:
    import pyarrow as pa
    import pyarrow.parquet as pq

    buf = io.BytesIO()
    pq.write_table(pa.Table.from_pylist(rows), buf)
    return buf.getvalue()


@case("campaign", "duration_s 0.001", needle="campaign.duration_s: value 0.001 refused by the configuration: "
                                            "experiment.duration_s")
def _(w, tmp):
    return ["campaign", "--spec", str(_spec(w, tmp, duration="0.001")), "--out", str(tmp / "c"), "--workers", "0"]


@case("campaign", "another spec's records", needle="with the records of another spec (spec_hash deadbeef")
def _(w, tmp):
    folder = _campaign_folder(tmp, {"part-00000.parquet": _parquet([{"index": 0, "spec_hash": "deadbeef"}])})
    return ["campaign", "--spec", str(_spec(w, tmp)), "--out", str(folder), "--workers", "0"]


@case("campaign", "a damaged part", code=None, needle="cannot be read", timeout_s=60.0)
def _(w, tmp):
    folder = _campaign_folder(tmp, {"part-00000.parquet": b"not parquet"})
    return ["campaign", "--spec", str(_spec(w, tmp)), "--out", str(folder), "--workers", "0"]


@case("campaign", "--spec is a FIFO", needle="--spec: expected a regular TOML file, got a FIFO")
def _(w, tmp):
    return ["campaign", "--spec", str(w.path("fifo")), "--out", str(tmp / "c")]


@case("campaign", "--out locked by another process", needle="expected a folder no other ctilc command is writing")
def _(w, tmp):
    folder = tmp / "busy"
    folder.mkdir()
    _hold_lock(folder)
    return ["campaign", "--spec", str(_spec(w, tmp)), "--out", str(folder), "--workers", "0"]


_HOLDERS: list[subprocess.Popen] = []


def _hold_lock(folder: Path) -> None:
    """Another process holding ``folder``'s lock until the module ends."""
    code = ("import sys; from ctilc_runtime.output import folder_lock; "
            f"folder_lock.acquire({str(folder)!r}, command='campaign'); print('locked', flush=True); sys.stdin.read()")
    proc = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                            env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert proc.stdout.readline().strip() == "locked"
    _HOLDERS.append(proc)


# ======================================================================= trajectories, configurations, bounds
def _npz_bomb(path: Path) -> None:
    """A .npz whose t_s member expands to 400 MB (written in chunks: the test never holds it)."""
    import zipfile

    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as z:
        with z.open("t_s.npy", "w", force_zip64=True) as fh:
            hdr = io.BytesIO()
            np.lib.format.write_array_header_1_0(hdr, {"descr": "<f8", "fortran_order": False,
                                                       "shape": (50_000_000,)})
            fh.write(hdr.getvalue())
            chunk = bytes(8_000_000)
            for _ in range(50):
                fh.write(chunk)
        with z.open("q_rad.npy", "w") as fh:
            np.lib.format.write_array(fh, np.zeros((10, 1)))


@case("files", ".npz that expands to 400 MB", needle="expected members of at most", process=True)
def _(w, tmp):
    _npz_bomb(tmp / "bomb.npz")
    return ["run", "--robot", str(w.one), "--trajectory", str(tmp / "bomb.npz")]


@case("files", ".npy of objects", needle="expected numbers in the file, got dtype object")
def _(w, tmp):
    np.save(tmp / "obj.npy", np.array([{"a": 1}], dtype=object))
    return ["run", "--robot", str(w.one), "--trajectory", str(tmp / "obj.npy")]


@case("files", "trajectory is a FIFO", needle="trajectory.path: expected a regular file, got a FIFO")
def _(w, tmp):
    os.mkfifo(tmp / "traj.csv")
    return ["run", "--robot", str(w.one), "--trajectory", str(tmp / "traj.csv")]


@case("files", "trajectory linked to /dev/zero", needle="got a character device")
def _(w, tmp):
    os.symlink("/dev/zero", tmp / "traj.csv")
    return ["run", "--robot", str(w.one), "--trajectory", str(tmp / "traj.csv")]


@case("files", "--config is a FIFO", needle="--config: expected a regular TOML file, got a FIFO")
def _(w, tmp):
    return ["design", "--robot", str(w.one), "--config", str(w.path("fifo"))]


@case("files", "--config is /dev/zero", needle="--config: expected a regular TOML file, got a device")
def _(w, tmp):
    return ["design", "--robot", str(w.one), "--config", "/dev/zero"]


@case("files", "--config with a BOM", code=0, lines=0)
def _(w, tmp):
    (tmp / "bom.toml").write_bytes(b"\xef\xbb\xbf[pd]\nkp = 900.0\nkd = 60.0\n")
    return ["design", "--robot", str(w.one), "--config", str(tmp / "bom.toml"), "--json"]


@case("files", "duration shorter than the ramps", needle="experiment.duration_s: expected >= 2 trajectory.ramp_s")
def _(w, tmp):
    return ["run", "--robot", str(w.one), "--duration-s", "0.5"]


@case("bounds", "design at delay 20", needle="plant.delay_samples: expected at most 12 to design the gains",
      timeout_s=15.0)
def _(w, tmp):
    return ["design", "--set", "plant.delay_samples=20"]


@case("bounds", "another arm's defaults at delay 50", needle="plant.delay_samples: expected at most 12",
      timeout_s=15.0)
def _(w, tmp):
    return ["analyze", "--robot", str(w.one), "--set", "plant.delay_samples=50"]


@case("bounds", "analyze at the delay bound", code=None, lines=0, timeout_s=60.0)
def _(w, tmp):
    return ["analyze", "--robot", str(w.one), "--set", "plant.delay_samples=50", "--set", "pd.kp=400",
            "--set", "pd.kd=40", "--set", "dob.cutoff_hz=2", "--set", "ilc.robust_cutoff_hz=2"]


# --------------------------------------------------------------------------- the test
@pytest.fixture(scope="module")
def world(tmp_path_factory: pytest.TempPathFactory) -> World:
    w = build_world(tmp_path_factory.mktemp("world"))
    yield w
    for proc in _HOLDERS:
        proc.stdin.close()
        proc.wait(timeout=30)


def _outs(argv: list[str]) -> list[Path]:
    return [Path(argv[i + 1]).resolve() for i, a in enumerate(argv[:-1]) if a == "--out"]


def _snapshot(roots: list[Path], exclude: list[Path]) -> dict[str, tuple[int, int, int, int]]:
    """(mode, inode, size, mtime) of every entry below ``roots`` except ``exclude`` and what is below them."""
    out = {}
    for root in roots:
        for dirpath, dirnames, filenames in os.walk(root):
            for name in dirnames + filenames:
                p = Path(dirpath, name)
                if any(p.resolve() == e or e in p.resolve().parents for e in exclude):
                    continue
                st = os.lstat(p)
                out[str(p)] = (st.st_mode, st.st_ino, st.st_size, st.st_mtime_ns)
    return out


def _limit_memory() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (2 * 1024 ** 3, 2 * 1024 ** 3))


def _run(c: Case, argv: list[str], capsys: pytest.CaptureFixture[str], cwd: Path) -> tuple[int, str]:
    if c.process:
        env = dict(os.environ, PYTHONPATH=str(ROOT), OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
        proc = subprocess.run([sys.executable, "-m", "ctilc_runtime.cli", *argv], cwd=cwd, env=env,
                              capture_output=True, text=True, timeout=c.timeout_s, preexec_fn=_limit_memory)
        return proc.returncode, proc.stderr
    capsys.readouterr()
    result: list[int] = []

    def call() -> None:
        try:
            result.append(main(argv, out=io.StringIO()))
        except SystemExit as exc:               # argparse errors exit from parse_args
            result.append(int(exc.code))

    # In a daemon thread with a deadline: a command blocked on a FIFO fails the case instead of hanging the suite.
    worker = threading.Thread(target=call, daemon=True)
    worker.start()
    worker.join(c.timeout_s)
    assert not worker.is_alive(), f"still running after {c.timeout_s} s: {argv}"
    return result[0], capsys.readouterr().err


def test_the_table_has_at_least_80_cases_in_every_group() -> None:
    groups = {c.group for c in CASES}
    assert len(CASES) >= 80 and len({(c.group, c.name) for c in CASES}) == len(CASES)
    assert groups >= {"logs", "records", "format", "bounds", "out", "robot", "bag", "campaign", "files"}


@pytest.mark.parametrize("c", CASES, ids=[f"{c.group}: {c.name}" for c in CASES])
def test_case(c: Case, world: World, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = c.build(world, tmp_path)
    watched = [world.root, tmp_path]
    before = _snapshot(watched, _outs(argv))
    t0 = time.perf_counter()
    code, err = _run(c, argv, capsys, tmp_path)
    wall_s = time.perf_counter() - t0
    lines = err.splitlines()
    assert (code in (0, 1)) if c.code is None else (code == c.code), err
    assert len(lines) == c.lines or (c.code is None and c.needle is None and len(lines) <= 1 and
                                     "note:" in err), err
    assert "Traceback" not in err and "Exception ignored" not in err, err
    if c.needle is not None:
        assert c.needle in err, err
    assert wall_s < c.timeout_s, wall_s
    assert _snapshot(watched, _outs(argv)) == before          # nothing outside --out changed


def test_an_imported_bag_maps_values_by_joint_name(world: World, tmp_path: Path) -> None:
    """The desired topic publishes (elbow, shoulder): the set must hold the published arrays in joint order."""
    from ctilc_runtime.experiment import trial_log

    assert main(_bag(world, tmp_path, "bag_swapped"), out=io.StringIO()) == 0
    ts = trial_log.read_trial_set(tmp_path / "imported")
    data = np.load(world.path("bag_data.npy"))
    assert ts.joints == ("shoulder", "elbow") and ts.version == 2
    for k, tr in enumerate(ts.trials):
        assert np.array_equal(tr.q_rad, data[k, 0]) and np.array_equal(tr.q_d_rad, data[k, 1])


def test_a_refused_bag_leaves_no_set_behind(world: World, tmp_path: Path) -> None:
    """The 1e300 value is refused after the trials were assembled: no trial file and no meta.toml remain."""
    assert main(_bag(world, tmp_path, "bag_1e300"), out=io.StringIO()) == 2
    assert not (tmp_path / "imported").exists() or not any(
        p.name != ".ctilc-manifest" for p in (tmp_path / "imported").iterdir())


def test_a_damaged_part_is_kept_and_its_points_recomputed(world: World, tmp_path: Path, capsys) -> None:
    import json

    folder = _campaign_folder(tmp_path, {"part-00000.parquet": b"not parquet"})
    buf = io.StringIO()
    code = main(["campaign", "--spec", str(_spec(world, tmp_path)), "--out", str(folder), "--workers", "0",
                 "--json"], out=buf)
    data = json.loads(buf.getvalue())
    assert code in (0, 1) and data["finished"] == 1 and data["run"]["computed"] == 1
    assert data["damaged_parts"][0]["file"] == "points/part-00000.parquet"
    assert (folder / "points" / "part-00000.parquet").read_bytes() == b"not parquet"      # kept as it was
    assert (folder / "points" / "part-00001.parquet").is_file()                          # numbered after it
    assert "part-00000.parquet cannot be read" in capsys.readouterr().err


def test_a_recorded_set_records_what_ran(world: World) -> None:
    """The v2 record of the run's set is the run's configuration (config.toml beside it, the robot file)."""
    import hashlib
    import tomllib

    meta = tomllib.loads((world.ctrl / "meta.toml").read_text())
    cfg = tomllib.loads((world.ctrl / "config.toml").read_text())
    assert meta["version"] == 2 and meta["ilc"]["law"] == "inversion" and meta["ilc"]["advance"] == [1]
    assert meta["controller"]["kp"] == cfg["pd"]["kp"] and meta["controller"]["dob_cutoff_hz"] == cfg["dob"]["cutoff_hz"]
    assert meta["controller"]["delay_samples"] == cfg["plant"]["delay_samples"]
    assert meta["robot"]["model"] == str(world.one.resolve())
    assert meta["robot"]["file_sha256"] == hashlib.sha256(world.one.read_bytes()).hexdigest()
    assert meta["config_sha256"] == hashlib.sha256((world.ctrl / "config.toml").read_bytes()).hexdigest()
