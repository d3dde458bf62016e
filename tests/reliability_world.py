"""Files and harness of the issue-27 case tables (tests/test_reliability_logs.py, tests/test_reliability_inputs.py):
robot files, a recorded run of a 1-joint arm, bags; the case record and the checks every case gets.

Everything here is built from first principles by the test (MJCF/URDF text, numpy arrays, rosbags' own
writer), never by the code under test, except the one ``ctilc run`` whose recorded trial sets the cases
then damage.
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
from typing import Any, Callable

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

ONE_JOINT = """<mujoco model="one">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.00025" integrator="implicitfast"/>
  <worldbody>
    <body name="link_1" pos="0 0 0.1">
      <joint name="j1" type="hinge" axis="0 0 1" {range} armature="0.1" damping="0.5" frictionloss="0.1"/>
      <inertial pos="0.1 0 0" mass="2" diaginertia="0.01 0.01 0.01"/>
      <body name="flange" pos="0.2 0 0">
        <inertial pos="0 0 0" mass="0.001" diaginertia="1e-6 1e-6 1e-6"/>
        <site name="tool0"/>
      </body>
    </body>
  </worldbody>
  <actuator><{actuator} name="m1" joint="j1" gear="50" ctrlrange="-2 2"/></actuator>
</mujoco>
"""

TWO_JOINTS = """<mujoco model="two">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <worldbody>
    <body name="l1" pos="0 0 0.1">
      <joint name="j1" axis="0 0 1" range="-3 3"/>
      <inertial pos="0.1 0 0" mass="2" diaginertia="0.01 0.01 0.01"/>
      <body name="l2" pos="0.2 0 0">
        <joint name="j2" axis="0 1 0" range="-1 1"/>
        <inertial pos="0.1 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
      </body>
    </body>
  </worldbody>
  {extra}
</mujoco>
"""

_LINK = ('<link name="{0}"><inertial><origin xyz="0 0 0.1"/><mass value="1"/>'
         '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>')


def urdf(joints: list[tuple[str, str, str, str, str]]) -> str:
    """A URDF of (name, parent, child, type, extra child elements) joints."""
    links = {"base"} | {c for _, _, c, _, _ in joints}
    js = "".join(f'<joint name="{n}" type="{k}"><parent link="{a}"/><child link="{c}"/><origin xyz="0 0 0.2"/>'
                 f'<axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="10" velocity="1"/>{x}</joint>'
                 for n, a, c, k, x in joints)
    return f'<robot name="t">{"".join(_LINK.format(n) for n in sorted(links))}{js}</robot>'


def write_bag(path: Path, plugin, data: list[dict[str, np.ndarray]], *, names: dict[str, list[str]] | None = None,
              dt_ns: int = 1_000_000) -> None:
    """A ROS 2 bag: JointState q and q_d (per topic joint names, default shoulder/elbow), Float64MultiArray v."""
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    names = names or {}
    store = get_typestore(Stores.ROS2_HUMBLE)
    js_t, arr_t = store.types["sensor_msgs/msg/JointState"], store.types["std_msgs/msg/Float64MultiArray"]
    u32 = store.types["std_msgs/msg/UInt32"]
    header_t, time_t = store.types["std_msgs/msg/Header"], store.types["builtin_interfaces/msg/Time"]
    layout = store.types["std_msgs/msg/MultiArrayLayout"](dim=[], data_offset=0)

    def js(values: np.ndarray, stamp: int, joint_names: list[str]):
        hdr = header_t(stamp=time_t(sec=stamp // 10**9, nanosec=stamp % 10**9), frame_id="")
        return js_t(header=hdr, name=joint_names, position=np.ascontiguousarray(values, dtype=np.float64),
                    velocity=np.zeros(0), effort=np.zeros(0))

    with Writer(path, version=8, storage_plugin=plugin) as w:
        c_q = w.add_connection("/joint_states", js_t.__msgtype__, typestore=store)
        c_d = w.add_connection("/joint_states_desired", js_t.__msgtype__, typestore=store)
        c_v = w.add_connection("/ilc/input", arr_t.__msgtype__, typestore=store)
        c_m = w.add_connection("/ilc/trial", u32.__msgtype__, typestore=store)
        stamp = 1_000_000_000
        q_names = names.get("q", ["shoulder", "elbow"])
        d_names = names.get("q_d", ["shoulder", "elbow"])
        for j, trial in enumerate(data):
            w.write(c_m, stamp, store.serialize_cdr(u32(data=j), u32.__msgtype__))
            for k in range(trial["q"].shape[0]):
                q_d = trial["q_d"][k]
                if d_names != ["shoulder", "elbow"] and sorted(d_names) == ["elbow", "shoulder"]:
                    q_d = q_d[::-1]                         # published in the topic's own joint order
                w.write(c_q, stamp + 1, store.serialize_cdr(js(trial["q"][k], stamp, q_names), js_t.__msgtype__))
                w.write(c_d, stamp + 2, store.serialize_cdr(js(q_d, stamp, d_names), js_t.__msgtype__))
                w.write(c_v, stamp + 3, store.serialize_cdr(arr_t(layout=layout, data=np.ascontiguousarray(
                    trial["v"][k])), arr_t.__msgtype__))
                stamp += dt_ns


@dataclass(frozen=True)
class World:
    """Paths of the shared files (module-scoped: built once per test module and worker)."""

    root: Path
    one: Path
    run: Path

    def path(self, name: str) -> Path:
        return self.root / name

    @property
    def ctrl(self) -> Path:
        """The control-based ILC set of the recorded run."""
        return self.run / "ct_dob_ctrl_ilc" / "trials"

    def copy_run(self, tmp: Path) -> Path:
        """A private copy of the recorded run folder (its manifest dropped: a plain user's folder)."""
        dest = tmp / "run"
        shutil.copytree(self.run, dest, ignore=shutil.ignore_patterns("*.npz", "*.png", ".ctilc-*"))
        return dest


def build_world(root: Path) -> World:
    """Robot files, the recorded run of the 1-joint arm, small trial sets and bags."""
    from rosbags.rosbag2 import StoragePlugin

    from ctilc_runtime.cli import main
    from ctilc_runtime.experiment import trial_log

    one = root / "one.xml"
    one.write_text(ONE_JOINT.format(range='range="-3 3"', actuator="motor"))
    (root / "norange.xml").write_text(ONE_JOINT.format(range="", actuator="motor"))
    (root / "servo.xml").write_text(ONE_JOINT.format(range='range="-3 3"', actuator="position kp=\"100\""))
    (root / "ball.xml").write_text(ONE_JOINT.format(range="", actuator="motor").replace('type="hinge"', 'type="ball"'))
    (root / "eq.xml").write_text(TWO_JOINTS.format(extra='<equality><joint name="couple" joint1="j1" joint2="j2"/>'
                                                         '</equality>'))
    (root / "weld.xml").write_text(TWO_JOINTS.format(extra='<equality><weld name="glue" body1="l2"/></equality>'))
    (root / "mimic.urdf").write_text(urdf([("j1", "base", "l1", "revolute", ""),
                                           ("j2", "l1", "l2", "revolute", '<mimic joint="j1" multiplier="1"/>')]))
    (root / "noname.urdf").write_text(urdf([("", "base", "l1", "revolute", "")]))
    (root / "two.urdf").write_text(urdf([("j1", "base", "l1", "revolute", ""), ("j2", "l1", "l2", "revolute", "")]))
    (root / "bom.urdf").write_bytes(b"\xef\xbb\xbf" + (root / "two.urdf").read_bytes())
    (root / "latin.urdf").write_bytes((root / "two.urdf").read_bytes().replace(b'name="t"', b'name="\xe9"'))
    (root / "empty.xml").write_text("")
    os.mkfifo(root / "fifo")
    os.symlink("/dev/zero", root / "zero.link")
    with open(root / "sparse.bin", "wb") as fh:            # 300 MB that take no disk: larger than every bound
        fh.truncate(300 * 2 ** 20)
    run = root / "run"
    code = main(["run", "--robot", str(one), "--iterations", "3", "--duration-s", "1", "--out", str(run)],
                out=io.StringIO())
    assert code in (0, 1), code
    _small_sets(root, trial_log)
    rng = np.random.default_rng(7)
    data = [{k: rng.standard_normal((30, 2)) for k in ("q", "q_d", "v")} for _ in range(2)]
    np.save(root / "bag_data.npy", np.stack([np.stack([d["q"], d["q_d"], d["v"]]) for d in data]))
    write_bag(root / "bag_ok", StoragePlugin.SQLITE3, data)
    write_bag(root / "bag_swapped", StoragePlugin.SQLITE3, data, names={"q_d": ["elbow", "shoulder"]})
    write_bag(root / "bag_other_joint", StoragePlugin.SQLITE3, data, names={"q_d": ["shoulder", "wrist"]})
    big = [dict(d, q=np.where(np.arange(30)[:, None] == 3, 1e300, d["q"])) for d in data]
    write_bag(root / "bag_1e300", StoragePlugin.MCAP, big)
    shutil.copytree(root / "bag_ok", root / "bag_truncated")
    db = next((root / "bag_truncated").glob("*.db3"))
    db.write_bytes(db.read_bytes()[: db.stat().st_size // 3])
    shutil.copytree(root / "bag_ok", root / "bag_badmeta")
    (root / "bag_badmeta" / "metadata.yaml").write_text("rosbag2_bagfile_information: [unclosed\n")
    shutil.copytree(root / "bag_ok", root / "bag_nometa")
    (root / "bag_nometa" / "metadata.yaml").unlink()
    (root / "junk.mcap").write_bytes(b"\x89MCAP0\r\n" + bytes(range(256)) * 8)
    return World(root, one, run)


def _small_sets(root: Path, trial_log) -> None:
    """A v1 set and a set of 1001 trials, six joints (the paper's arm), tiny trials."""
    joints = [f"j{i}" for i in range(1, 7)]
    rng = np.random.default_rng(3)
    for name, n_trials, n, version in (("v1set", 3, 60, 1), ("set1001", 1001, 5, 2)):
        folder = root / name
        folder.mkdir()
        t = np.arange(n) * 1e-3
        trial_log.write_meta(folder, dt_s=1e-3, joints=joints, kind="control", version=version)
        for k in range(n_trials):
            trial_log.write_trial_csv(folder / f"trial_{k:03d}.csv", t_s=t, joints=joints,
                                      q_d_rad=np.zeros((n, 6)), q_rad=1e-3 * rng.standard_normal((n, 6)),
                                      v=np.zeros((n, 6)) if k == 0 else 1e-2 * rng.standard_normal((n, 6)))


# =========================================================================== the case table's harness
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


class CaseTable:
    """A list of :class:`Case` filled by the ``@table.case(group, name, ...)`` decorator."""

    def __init__(self) -> None:
        self.cases: list[Case] = []

    def case(self, group: str, name: str, **kw: Any) -> Callable:
        def deco(fn: Callable[[World, Path], list[str]]) -> Callable:
            self.cases.append(Case(group, name, fn, **kw))
            return fn
        return deco

    def ids(self) -> list[str]:
        return [f"{c.group}: {c.name}" for c in self.cases]


def rows(path: Path) -> tuple[list[str], list[list[str]]]:
    """Header and cells of a trial CSV."""
    lines = path.read_text().splitlines()
    return lines[0].split(","), [ln.split(",") for ln in lines[1:]]


def write_rows(path: Path, head: list[str], body: list[list[str]]) -> None:
    path.write_text("\n".join([",".join(head)] + [",".join(r) for r in body]) + "\n")


def edit(path: Path, column: str, fn: Callable[[int, str], str]) -> None:
    """Replace every cell of ``column`` by ``fn(row index, text)``."""
    head, body = rows(path)
    j = head.index(column)
    for i, r in enumerate(body):
        r[j] = fn(i, r[j])
    write_rows(path, head, body)


def cell(path: Path, column: str, row: int, value: str) -> None:
    """Set one cell (``row`` 1-based, as the reader names it)."""
    edit(path, column, lambda i, x: value if i == row - 1 else x)


def meta_replace(folder: Path, old: str, new: str) -> None:
    text = (folder / "meta.toml").read_text()
    assert old in text, old
    (folder / "meta.toml").write_text(text.replace(old, new, 1))


def ilc_set(w: World, tmp: Path) -> Path:
    """A private copy of the recorded run's control-based ILC set (with its companions)."""
    return w.copy_run(tmp) / "ct_dob_ctrl_ilc" / "trials"


def validate_argv(path: Path, *extra: str) -> list[str]:
    return ["validate", "--trials", str(path), *extra]


def learn_argv(path: Path, out: Path, *extra: str) -> list[str]:
    return ["learn", "--trials", str(path), "--out", str(out), *extra]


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


def _run(c: Case, argv: list[str], capsys: Any, cwd: Path) -> tuple[int, str]:
    from ctilc_runtime.cli import main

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


def check_case(c: Case, world: World, tmp_path: Path, capsys: Any) -> None:
    """Run one case and check its contract: exit code, stderr lines and text, no traceback, time, no stray change."""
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
