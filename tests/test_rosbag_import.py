"""``ctilc import-bag``: a ROS 2 bag written by ``rosbags`` in the test (sqlite3 and MCAP) to the trial-log format.

Reference: the arrays the test publishes; the imported set must hold them exactly.  rosbags is in the
``test`` extra (and the optional ``ros`` extra), so this always runs under ``make test``.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest

from rosbags.rosbag2 import StoragePlugin, Writer  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402

from ctilc_runtime.cli import main  # noqa: E402
from ctilc_runtime.experiment import trial_log  # noqa: E402

JOINTS = ["shoulder", "elbow"]


def _write_bag(path: Path, plugin: StoragePlugin, data: list[dict[str, np.ndarray]], dt_ns: int) -> None:
    store = get_typestore(Stores.ROS2_HUMBLE)
    js_t = store.types["sensor_msgs/msg/JointState"]
    arr_t = store.types["std_msgs/msg/Float64MultiArray"]
    u32 = store.types["std_msgs/msg/UInt32"]
    header_t, time_t = store.types["std_msgs/msg/Header"], store.types["builtin_interfaces/msg/Time"]
    layout = store.types["std_msgs/msg/MultiArrayLayout"](dim=[], data_offset=0)

    def js(values: np.ndarray, stamp: int):
        hdr = header_t(stamp=time_t(sec=stamp // 10**9, nanosec=stamp % 10**9), frame_id="")
        return js_t(header=hdr, name=JOINTS, position=np.asarray(values, dtype=np.float64),
                    velocity=np.zeros(0), effort=np.zeros(0))

    with Writer(path, version=8, storage_plugin=plugin) as w:
        c_q = w.add_connection("/joint_states", js_t.__msgtype__, typestore=store)
        c_d = w.add_connection("/joint_states_desired", js_t.__msgtype__, typestore=store)
        c_v = w.add_connection("/ilc/input", arr_t.__msgtype__, typestore=store)
        c_m = w.add_connection("/ilc/trial", u32.__msgtype__, typestore=store)
        stamp = 1_000_000_000
        for j, trial in enumerate(data):
            w.write(c_m, stamp, store.serialize_cdr(u32(data=j), u32.__msgtype__))
            for k in range(trial["q"].shape[0]):
                w.write(c_q, stamp + 1, store.serialize_cdr(js(trial["q"][k], stamp), js_t.__msgtype__))
                w.write(c_d, stamp + 2, store.serialize_cdr(js(trial["q_d"][k], stamp), js_t.__msgtype__))
                w.write(c_v, stamp + 3, store.serialize_cdr(arr_t(layout=layout, data=trial["v"][k]),
                                                             arr_t.__msgtype__))
                stamp += dt_ns


@pytest.mark.parametrize("plugin", [StoragePlugin.SQLITE3, StoragePlugin.MCAP], ids=["sqlite3", "mcap"])
def test_a_bag_becomes_a_trial_set(tmp_path: Path, plugin: StoragePlugin) -> None:
    rng = np.random.default_rng(5)
    data = [{k: rng.standard_normal((40, 2)) for k in ("q", "q_d", "v")} for _ in range(3)]
    bag = tmp_path / "bag"
    _write_bag(bag, plugin, data, dt_ns=1_000_000)
    out = tmp_path / "trials"
    code = main(["import-bag", str(bag), "--joint-states", "/joint_states", "--ilc-input", "/ilc/input",
                 "--trial-marker", "/ilc/trial", "--kind", "command", "--dt-s", "0.001", "--out", str(out)],
                out=io.StringIO())
    assert code == 0
    ts = trial_log.read_trial_set(out)
    assert ts.joints == tuple(JOINTS) and ts.kind == "command" and len(ts.trials) == 3
    for tr, d in zip(ts.trials, data):
        assert np.array_equal(tr.q_rad, d["q"]) and np.array_equal(tr.q_d_rad, d["q_d"]) and np.array_equal(tr.v, d["v"])
        np.testing.assert_allclose(np.diff(tr.t_s), 1e-3, rtol=1e-12)


def test_a_missing_topic_is_named(tmp_path: Path, capsys) -> None:
    rng = np.random.default_rng(1)
    bag = tmp_path / "bag"
    _write_bag(bag, StoragePlugin.SQLITE3, [{k: rng.standard_normal((5, 2)) for k in ("q", "q_d", "v")}], 1_000_000)
    code = main(["import-bag", str(bag), "--ilc-input", "/nope", "--trial-marker", "/ilc/trial", "--kind", "control",
                 "--dt-s", "0.001", "--out", str(tmp_path / "t")], out=io.StringIO())
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "--ilc-input" in err[0] and "'/nope'" in err[0], err
