"""ROS 2 bags (MCAP or sqlite3) to the trial-log format v1, with the pure-Python ``rosbags`` package.

Optional: ``pip install 'ctilc[ros]'``.  The bag is read as the controller logged it, once per
control period (no resampling: sample k of a trial is the k-th message of each topic after the
trial's marker):

* ``--joint-states`` (sensor_msgs/msg/JointState): ``name`` gives the joints, ``position`` the
  measured q (rad);
* ``--desired`` (sensor_msgs/msg/JointState, ``position`` = q_d in rad; default ``/joint_states_desired``);
* ``--ilc-input`` (sensor_msgs/msg/JointState ``position`` or std_msgs/msg/Float64MultiArray ``data``):
  the ILC input applied (u_ILC in rad/s^2 or r in rad, per ``--kind``);
* ``--trial-marker`` (any type): one message at the start of every trial.

Trials are cut at the markers; every trial keeps the length of the shortest one (a message missing at
the end of one trial is the logger's, not the arm's).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ilc_analysis.exceptions import InvalidParameter

from ctilc_runtime.experiment import trial_log

__all__ = ["import_bag"]


def _rosbags() -> Any:
    try:
        from rosbags.highlevel import AnyReader
    except ModuleNotFoundError:
        raise InvalidParameter("import-bag: expected the optional package rosbags (pip install 'ctilc[ros]'), "
                               "got it not installed") from None
    return AnyReader


def _values(msg: Any, topic: str) -> tuple[list[str], np.ndarray]:
    if hasattr(msg, "position"):
        return list(getattr(msg, "name", [])), np.asarray(msg.position, dtype=np.float64)
    if hasattr(msg, "data"):
        return [], np.asarray(msg.data, dtype=np.float64)
    raise InvalidParameter(f"{topic}: expected sensor_msgs/msg/JointState or std_msgs/msg/Float64MultiArray "
                           f"messages, got {type(msg).__name__}")


def _read(bag: Path, topics: dict[str, str]) -> dict[str, list[tuple[int, list[str], np.ndarray | None]]]:
    reader_cls = _rosbags()
    out: dict[str, list] = {k: [] for k in topics}
    with reader_cls([bag]) as reader:
        present = {c.topic for c in reader.connections}
        for key, topic in topics.items():
            if topic not in present:
                raise InvalidParameter(f"--{key.replace('_', '-')}: expected a topic of {str(bag)!r} "
                                       f"({sorted(present)}), got {topic!r}")
        by_topic = {v: k for k, v in topics.items()}
        conns = [c for c in reader.connections if c.topic in by_topic]
        for conn, stamp, raw in reader.messages(connections=conns):
            key = by_topic[conn.topic]
            if key == "trial_marker":
                out[key].append((stamp, [], None))
                continue
            names, vals = _values(reader.deserialize(raw, conn.msgtype), conn.topic)
            out[key].append((stamp, names, vals))
    return out


def import_bag(bag: str | Path, out_dir: str | Path, *, joint_states: str, ilc_input: str, trial_marker: str,
               kind: str, dt_s: float, desired: str = "/joint_states_desired") -> trial_log.TrialSet:
    """Write the trials of a ROS 2 bag as a trial-log set in ``out_dir`` and read it back (checked)."""
    if kind not in ("control", "command"):
        raise InvalidParameter(f"--kind: expected 'control' or 'command', got {kind!r}")
    bag = Path(bag)
    if not bag.exists():
        raise InvalidParameter(f"BAG: expected a ROS 2 bag folder or file, got {str(bag)!r} (missing)")
    msgs = _read(bag, {"joint_states": joint_states, "desired": desired, "ilc_input": ilc_input,
                       "trial_marker": trial_marker})
    starts = [m[0] for m in msgs["trial_marker"]]
    if not starts:
        raise InvalidParameter(f"--trial-marker: expected at least one message on {trial_marker!r}, got none")
    joints = msgs["joint_states"][0][1] if msgs["joint_states"] else []
    if not joints:
        raise InvalidParameter(f"--joint-states: expected JointState messages with joint names on {joint_states!r}, "
                               f"got none")
    edges = starts + [np.iinfo(np.int64).max]
    cut = {k: [[m[2] for m in msgs[k] if lo <= m[0] < hi] for lo, hi in zip(edges[:-1], edges[1:])]
           for k in ("joint_states", "desired", "ilc_input")}
    n = min(len(x) for k in cut for x in cut[k])
    if n < 2:
        raise InvalidParameter(f"BAG: expected at least 2 samples of every topic in every trial, got {n}")
    out = Path(out_dir)
    trial_log.write_meta(out, dt_s=dt_s, joints=joints, kind=kind, name=bag.name)
    t = np.arange(n) * dt_s
    for j in range(len(starts)):
        block = {k: np.vstack(cut[k][j][:n]) for k in cut}
        for k, arr in block.items():
            if arr.shape[1] != len(joints):
                raise InvalidParameter(f"--{k.replace('_', '-')}: expected {len(joints)} values per message (the "
                                       f"joints of {joint_states!r}), got {arr.shape[1]}")
        trial_log.write_trial_csv(out / f"trial_{j:03d}.csv", t_s=t, joints=joints, q_d_rad=block["desired"],
                                  q_rad=block["joint_states"], v=block["ilc_input"])
    return trial_log.read_trial_set(out)
