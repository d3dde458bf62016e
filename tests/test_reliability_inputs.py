"""Issue 27, table-driven (2 of 2): ``learn --out`` onto what a user owns, robot files, ROS bags, campaign
folders, trajectory and configuration files, and the cost bounds of a design.

Every case states the exit code and the text of the one stderr line it must give (the argument, key or
file named), and is checked by :func:`reliability_world.check_case`: no traceback, bounded wall time, and
no file outside ``--out`` changed (a snapshot of the test's folders by inode, size and mtime before and
after).  In-process cases run in a daemon thread with a deadline (a FIFO that would block fails the case,
it cannot hang the suite); cases marked ``process`` run as a real ``ctilc`` process under a 2 GB
address-space limit (a device that never ends, a file or archive larger than memory: the bound must hold
before anything is read).  References are the files the cases build (numpy arrays, MJCF/URDF text,
rosbags' writer) and the bounds stated in the README / ``ilc_analysis.limits``.
"""

from __future__ import annotations

import io
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ctilc_runtime.cli import main
from reliability_world import CaseTable, World, check_case, ilc_set, learn_argv, meta_replace

TABLE = CaseTable()


# ======================================================================= learn --out: nothing a user owns replaced
@TABLE.case("out", "/dev/null", needle="got a character device '/dev/null'")
def _(w, tmp):
    return learn_argv(w.ctrl, Path("/dev/null"), "--force")


@TABLE.case("out", "a FIFO", needle="got a FIFO (named pipe)")
def _(w, tmp):
    os.mkfifo(tmp / "pipe.csv")
    return learn_argv(w.ctrl, tmp / "pipe.csv", "--force")


@TABLE.case("out", "a symbolic link", needle="got a symbolic link")
def _(w, tmp):
    (tmp / "mine.csv").write_text("mine\n")
    os.symlink(tmp / "mine.csv", tmp / "link.csv")
    return learn_argv(w.ctrl, tmp / "link.csv", "--force")


@TABLE.case("out", "its own --config", needle="expected a file that is not an input of this command")
def _(w, tmp):
    shutil.copy(w.ctrl / "config.toml", tmp / "u.toml")
    return learn_argv(w.ctrl, tmp / "u.toml", "--config", str(tmp / "u.toml"), "--force")


@TABLE.case("out", "the set's ilc.config outside the set", needle="expected a file that is not an input of this command")
def _(w, tmp):
    s = ilc_set(w, tmp)
    shutil.move(s / "config.toml", s.parent / "cfg.toml")
    meta_replace(s, 'config = "config.toml"', 'config = "../cfg.toml"')
    return learn_argv(s, s.parent / "cfg.toml", "--force", "--as-law")


@TABLE.case("out", "a hard link to a trial file", needle="expected a file that is not an input of this command")
def _(w, tmp):
    s = ilc_set(w, tmp)
    os.link(s / "trial_001.csv", tmp / "alias.csv")
    return learn_argv(s, tmp / "alias.csv", "--force")


for _name in ("trial_003.parquet", "TRIAL_010.CSV", "meta.toml", "trial_000.csv"):
    @TABLE.case("out", f"set/{_name}", needle="expected a new file that is not a trial log of the set")
    def _(w, tmp, name=_name):
        s = ilc_set(w, tmp)
        return learn_argv(s, s / name, "--force")


@TABLE.case("out", "an existing file without --force", needle="or --force to replace a regular file")
def _(w, tmp):
    (tmp / "old.csv").write_text("old\n")
    return learn_argv(w.ctrl, tmp / "old.csv")


@TABLE.case("out", "a folder", needle="--out: expected a CSV file path, got the folder")
def _(w, tmp):
    return learn_argv(w.ctrl, tmp)


@TABLE.case("out", "inside a run folder", needle="expected a path outside folders another ctilc command wrote")
def _(w, tmp):
    return learn_argv(w.ctrl, w.run / "next.csv")


@TABLE.case("out", "a new file", code=None, lines=0)
def _(w, tmp):
    return learn_argv(w.ctrl, tmp / "next.csv")


@TABLE.case("out", "--force over a regular non-input", code=None, lines=0)
def _(w, tmp):
    (tmp / "old.csv").write_text("old\n")
    return learn_argv(w.ctrl, tmp / "old.csv", "--force")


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
    @TABLE.case("robot", _file, needle=_needle)
    def _(w, tmp, f=_file):
        return ["design", "--robot", str(w.path(f))]


for _file in ("one.xml", "norange.xml", "bom.urdf", "two.urdf"):
    @TABLE.case("robot", f"{_file} is designed", code=0, lines=0)
    def _(w, tmp, f=_file):
        return ["design", "--robot", str(w.path(f)), "--json"]


@TABLE.case("robot", "1-joint run in text mode", code=None, lines=0, timeout_s=60.0)
def _(w, tmp):
    return ["run", "--robot", str(w.one), "--iterations", "2", "--duration-s", "1"]


@TABLE.case("robot", "1-joint analyze", code=None, lines=0)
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
    @TABLE.case("bag", _name, needle=_needle)
    def _(w, tmp, name=_name):
        return _bag(w, tmp, name)


@TABLE.case("bag", "joints mapped by name", code=0, lines=0)
def _(w, tmp):
    return _bag(w, tmp, "bag_swapped")


@TABLE.case("bag", "a missing topic", needle="--ilc-input: expected a topic of")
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


@TABLE.case("campaign", "duration_s 0.001", needle="campaign.duration_s: value 0.001 refused by the configuration: "
                                            "experiment.duration_s")
def _(w, tmp):
    return ["campaign", "--spec", str(_spec(w, tmp, duration="0.001")), "--out", str(tmp / "c"), "--workers", "0"]


@TABLE.case("campaign", "another spec's records", needle="with the records of another spec (spec_hash deadbeef")
def _(w, tmp):
    folder = _campaign_folder(tmp, {"part-00000.parquet": _parquet([{"index": 0, "spec_hash": "deadbeef"}])})
    return ["campaign", "--spec", str(_spec(w, tmp)), "--out", str(folder), "--workers", "0"]


@TABLE.case("campaign", "a damaged part", code=None, needle="cannot be read", timeout_s=60.0)
def _(w, tmp):
    folder = _campaign_folder(tmp, {"part-00000.parquet": b"not parquet"})
    return ["campaign", "--spec", str(_spec(w, tmp)), "--out", str(folder), "--workers", "0"]


@TABLE.case("campaign", "--spec is a FIFO", needle="--spec: expected a regular TOML file, got a FIFO")
def _(w, tmp):
    return ["campaign", "--spec", str(w.path("fifo")), "--out", str(tmp / "c")]


@TABLE.case("campaign", "--out locked by another process", needle="expected a folder no other ctilc command is writing")
def _(w, tmp):
    folder = tmp / "busy"
    folder.mkdir()
    _hold_lock(folder)
    return ["campaign", "--spec", str(_spec(w, tmp)), "--out", str(folder), "--workers", "0"]


_HOLDERS: list[subprocess.Popen] = []


def _hold_lock(folder: Path) -> None:
    """Another process holding ``folder``'s lock (a plain fcntl POSIX record lock) until the module ends."""
    code = ("import fcntl, os, sys\n"
            f"fd = os.open({str(folder / '.ctilc-lock')!r}, os.O_RDWR | os.O_CREAT, 0o644)\n"
            "fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)\n"
            "os.write(fd, f'pid {os.getpid()} (`ctilc campaign`)'.encode())\n"
            "print('locked', flush=True); sys.stdin.read()")
    proc = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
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


@TABLE.case("files", ".npz that expands to 400 MB", needle="expected members of at most", process=True)
def _(w, tmp):
    _npz_bomb(tmp / "bomb.npz")
    return ["run", "--robot", str(w.one), "--trajectory", str(tmp / "bomb.npz")]


@TABLE.case("files", ".npy of objects", needle="expected numbers in the file, got dtype object")
def _(w, tmp):
    np.save(tmp / "obj.npy", np.array([{"a": 1}], dtype=object))
    return ["run", "--robot", str(w.one), "--trajectory", str(tmp / "obj.npy")]


@TABLE.case("files", "trajectory is a FIFO", needle="trajectory.path: expected a regular file, got a FIFO")
def _(w, tmp):
    os.mkfifo(tmp / "traj.csv")
    return ["run", "--robot", str(w.one), "--trajectory", str(tmp / "traj.csv")]


@TABLE.case("files", "trajectory linked to /dev/zero", needle="got a character device")
def _(w, tmp):
    os.symlink("/dev/zero", tmp / "traj.csv")
    return ["run", "--robot", str(w.one), "--trajectory", str(tmp / "traj.csv")]


@TABLE.case("files", "--config is a FIFO", needle="--config: expected a regular TOML file, got a FIFO")
def _(w, tmp):
    return ["design", "--robot", str(w.one), "--config", str(w.path("fifo"))]


@TABLE.case("files", "--config is /dev/zero", needle="--config: expected a regular TOML file, got a device")
def _(w, tmp):
    return ["design", "--robot", str(w.one), "--config", "/dev/zero"]


@TABLE.case("files", "--config with a BOM", code=0, lines=0)
def _(w, tmp):
    (tmp / "bom.toml").write_bytes(b"\xef\xbb\xbf[pd]\nkp = 900.0\nkd = 60.0\n")
    return ["design", "--robot", str(w.one), "--config", str(tmp / "bom.toml"), "--json"]


@TABLE.case("files", "duration shorter than the ramps", needle="experiment.duration_s: expected >= 2 trajectory.ramp_s")
def _(w, tmp):
    return ["run", "--robot", str(w.one), "--duration-s", "0.5"]


@TABLE.case("bounds", "design at delay 20", needle="plant.delay_samples: expected at most 12 to design the gains",
      timeout_s=15.0)
def _(w, tmp):
    return ["design", "--set", "plant.delay_samples=20"]


@TABLE.case("bounds", "another arm's defaults at delay 50", needle="plant.delay_samples: expected at most 12",
      timeout_s=15.0)
def _(w, tmp):
    return ["analyze", "--robot", str(w.one), "--set", "plant.delay_samples=50"]


@TABLE.case("bounds", "analyze at the delay bound", code=None, lines=0, timeout_s=60.0)
def _(w, tmp):
    return ["analyze", "--robot", str(w.one), "--set", "plant.delay_samples=50", "--set", "pd.kp=400",
            "--set", "pd.kd=40", "--set", "dob.cutoff_hz=2", "--set", "ilc.robust_cutoff_hz=2"]


# --------------------------------------------------------------------------- the test
@pytest.fixture(scope="module")
def world(reliability_world: World) -> World:
    yield reliability_world                        # session-scoped (tests/conftest.py): built once per worker
    for proc in _HOLDERS:
        proc.stdin.close()
        proc.wait(timeout=30)


def test_the_two_tables_have_at_least_80_cases_in_every_group() -> None:
    from test_reliability_logs import TABLE as LOGS

    cases = LOGS.cases + TABLE.cases
    assert len(cases) >= 80 and len({(c.group, c.name) for c in cases}) == len(cases)
    assert {c.group for c in cases} >= {"logs", "records", "format", "bounds", "out", "robot", "bag", "campaign",
                                        "files"}


@pytest.mark.parametrize("c", TABLE.cases, ids=TABLE.ids())
def test_case(c, world: World, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    check_case(c, world, tmp_path, capsys)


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
