"""Files for tests/test_reliability_cases.py (issue 27): robot files, a recorded run of a 1-joint arm, bags.

Everything here is built from first principles by the test (MJCF/URDF text, numpy arrays, rosbags' own
writer), never by the code under test, except the one ``ctilc run`` whose recorded trial sets the cases
then damage.
"""

from __future__ import annotations

import io
import os
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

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
