"""ROS 2 bags (MCAP or sqlite3) to the trial-log format v2, with the pure-Python ``rosbags`` package.

Optional: ``pip install 'ctilc[ros]'``.  The bag is read as the controller logged it, once per
control period (no resampling: sample k of a trial is the k-th message of each topic after the
trial's marker):

* ``--joint-states`` (sensor_msgs/msg/JointState): ``name`` gives the joints (the first message's
  order is the set's), ``position`` the measured q (rad);
* ``--desired`` (sensor_msgs/msg/JointState, ``position`` = q_d in rad; default ``/joint_states_desired``);
* ``--ilc-input`` (sensor_msgs/msg/JointState ``position`` or std_msgs/msg/Float64MultiArray ``data``):
  the ILC input applied (u_ILC in rad/s^2 or r in rad, per ``--ilc-type``);
* ``--trial-marker`` (any type): one message at the start of every trial.

Every JointState message is mapped by its ``name`` field onto the joints of the first measured message
(a bag whose publishers order the joints differently would otherwise swap them: reliability review); a message
naming other joints is refused, one without names is taken in order.  Float64MultiArray carries no
names: its values are taken in the joints' order.

Trials are cut at the markers; every trial keeps the length of the shortest one (a message missing at
the end of one trial is the logger's, not the arm's).  Nothing is written until every trial has been
assembled and checked with the reader's bounds (:mod:`ctilc_runtime.experiment.trial_log`); the trial
files come first and ``meta.toml`` last, and a failure while writing removes what was written, so a
refused bag leaves no half-written set behind.  A truncated or foreign bag is refused in one line
naming it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Iterator

import numpy as np

from ilc_analysis import limits
from ilc_analysis.exceptions import InvalidParameter

from ctilc_runtime.experiment import trial_log

__all__ = ["import_bag"]

_Messages = dict[str, list[tuple[int, list[str], np.ndarray | None]]]


def _rosbags() -> Any:
    try:
        from rosbags.highlevel import AnyReader
    except ModuleNotFoundError:
        raise InvalidParameter("import-bag: expected the optional package rosbags (pip install 'ctilc[ros]'), "
                               "got it not installed") from None
    return AnyReader


def _values(msg: Any, topic: str) -> tuple[list[str], np.ndarray]:
    if hasattr(msg, "position"):
        return list(getattr(msg, "name", [])), np.asarray(msg.position, dtype=np.float64).ravel()
    if hasattr(msg, "data"):
        return [], np.asarray(msg.data, dtype=np.float64).ravel()
    raise InvalidParameter(f"{topic}: expected sensor_msgs/msg/JointState or std_msgs/msg/Float64MultiArray "
                           f"messages, got {type(msg).__name__}")


def _bag_error(bag: Path, exc: BaseException) -> InvalidParameter:
    detail = " ".join(str(exc).split())[:200] or type(exc).__name__
    return InvalidParameter(f"BAG: expected a readable ROS 2 bag (MCAP or sqlite3 with its metadata), got "
                            f"{str(bag)!r}: {type(exc).__name__}: {detail}")


def _stream(reader: Any, bag: Path, topics: dict[str, str]) -> Iterator[tuple[str, int, Any]]:
    by_topic = {v: k for k, v in topics.items()}
    conns = [c for c in reader.connections if c.topic in by_topic]
    for conn, stamp, raw in reader.messages(connections=conns):
        key = by_topic[conn.topic]
        yield key, stamp, (None if key == "trial_marker" else reader.deserialize(raw, conn.msgtype))


def _read(bag: Path, topics: dict[str, str]) -> _Messages:
    reader_cls = _rosbags()
    out: _Messages = {k: [] for k in topics}
    cap = limits.TRIAL_SET_SAMPLES + limits.TRIAL_FILES
    try:
        with reader_cls([bag]) as reader:
            present = {c.topic for c in reader.connections}
            for key, topic in topics.items():
                if topic not in present:
                    raise InvalidParameter(f"--{key.replace('_', '-')}: expected a topic of {str(bag)!r} "
                                           f"({sorted(present)}), got {topic!r}"[:400])
            for key, stamp, msg in _stream(reader, bag, topics):
                if len(out[key]) >= cap:
                    raise InvalidParameter(f"--{key.replace('_', '-')}: expected at most {cap} messages (the logs' "
                                           f"bound of {limits.TRIAL_SET_SAMPLES} samples), got more in {str(bag)!r}")
                out[key].append((stamp, [], None) if msg is None else (stamp, *_values(msg, topics[key])))
    except InvalidParameter:
        raise
    except Exception as exc:                       # noqa: BLE001 - rosbags raises many types for a broken bag
        raise _bag_error(bag, exc) from None
    return out


def _by_name(values: np.ndarray, names: list[str], joints: list[str], key: str, topic: str, index: int) -> np.ndarray:
    """``values`` in the order of ``joints`` (a JointState's own order is its ``name`` field)."""
    if not names:
        if values.size != len(joints):
            raise InvalidParameter(f"--{key.replace('_', '-')}: expected {len(joints)} values per message (the "
                                   f"joints {joints}), got {values.size} in message {index} of {topic!r}")
        return values
    if sorted(names) != sorted(joints) or len(set(names)) != len(names) or values.size != len(names):
        raise InvalidParameter(f"--{key.replace('_', '-')}: expected the joints {joints} (of the first measured "
                               f"message) with one position each, got names {names} and {values.size} positions in "
                               f"message {index} of {topic!r}"[:400])
    order = [names.index(j) for j in joints]
    return values[order]


def _trials(msgs: _Messages, topics: dict[str, str], joints: list[str]) -> tuple[list[dict[str, np.ndarray]], int]:
    """Per trial the (n, joints) arrays of q, q_d and v, every trial cut to the shortest one's n samples."""
    starts = [m[0] for m in msgs["trial_marker"]]
    edges = starts + [np.iinfo(np.int64).max]
    keys = ("joint_states", "desired", "ilc_input")
    mapped = {k: [(m[0], _by_name(m[2], m[1], joints, k, topics[k], i)) for i, m in enumerate(msgs[k])] for k in keys}
    cut = {k: [[v for stamp, v in mapped[k] if lo <= stamp < hi] for lo, hi in zip(edges[:-1], edges[1:])]
           for k in keys}
    n = min(len(x) for k in cut for x in cut[k])
    if n < limits.TRIAL_SAMPLES[0]:
        raise InvalidParameter(f"BAG: expected at least 2 samples of every topic in every trial, got {n}")
    if n > limits.TRIAL_SAMPLES[1]:
        raise InvalidParameter(f"BAG: expected at most {limits.TRIAL_SAMPLES[1]} samples per trial (the logs' bound), "
                               f"got {n}")
    return [{k: np.vstack(cut[k][j][:n]) for k in keys} for j in range(len(starts))], n


def _write(out: Path, trials: list[dict[str, np.ndarray]], *, joints: list[str], dt_s: float, kind: str,
           name: str) -> None:
    """Trial files first, ``meta.toml`` last; on any failure what was written is removed again."""
    written: list[Path] = []
    t = np.arange(trials[0]["joint_states"].shape[0]) * dt_s
    try:
        for j, block in enumerate(trials):
            path = out / f"trial_{j:03d}.csv"
            written.append(path)
            trial_log.write_trial_csv(path, t_s=t, joints=joints, q_d_rad=block["desired"],
                                      q_rad=block["joint_states"], v=block["ilc_input"])
        written.append(out / "meta.toml")
        trial_log.write_meta(out, dt_s=dt_s, joints=joints, kind=kind, name=name)
        trial_log.read_trial_set(out)             # the reader's checks, on what was written
    except BaseException:
        for path in written:
            path.unlink(missing_ok=True)
        raise


def _check_bag(bag: Path) -> None:
    """A bag is a folder (metadata.yaml + storage files) or one regular .mcap / .db3 file."""
    from ctilc_runtime.output.files import check_regular

    if not bag.exists() and not bag.is_symlink():
        raise InvalidParameter(f"BAG: expected a ROS 2 bag folder or file, got {str(bag)!r} (missing)")
    if not bag.is_dir():
        check_regular(bag, what="BAG")


def import_bag(bag: str | Path, out_dir: str | Path, *, joint_states: str, ilc_input: str, trial_marker: str,
               ilc_type: str | None = None, dt_s: float, desired: str = "/joint_states_desired",
               kind: str | None = None) -> trial_log.TrialSet:
    """Write the trials of a ROS 2 bag as a trial-log set in ``out_dir`` and read it back (checked).

    ``ilc_type`` is ``"control"`` or ``"command"`` (``kind``: its name before 0.2, deprecated)."""
    if kind is not None:
        import warnings

        from ilc_analysis.exceptions import CtilcDeprecationWarning

        if ilc_type is not None:
            raise InvalidParameter("ilc_type, kind: expected one of them (kind is its old name), got both")
        warnings.warn("import_bag(kind=...) is ilc_type=... since 0.2.0", CtilcDeprecationWarning, stacklevel=2)
        ilc_type = kind
    kind = ilc_type
    if kind not in ("control", "command"):
        raise InvalidParameter(f"ilc_type: expected 'control' or 'command', got {kind!r}")
    bag = Path(bag)
    _check_bag(bag)
    topics = {"joint_states": joint_states, "desired": desired, "ilc_input": ilc_input, "trial_marker": trial_marker}
    msgs = _read(bag, topics)
    if not msgs["trial_marker"]:
        raise InvalidParameter(f"--trial-marker: expected at least one message on {trial_marker!r}, got none")
    if len(msgs["trial_marker"]) > limits.TRIAL_FILES:
        raise InvalidParameter(f"--trial-marker: expected at most {limits.TRIAL_FILES} trials, got "
                               f"{len(msgs['trial_marker'])}")
    joints = msgs["joint_states"][0][1] if msgs["joint_states"] else []
    if not joints:
        raise InvalidParameter(f"--joint-states: expected JointState messages with joint names on {joint_states!r}, "
                               f"got none")
    trials, n = _trials(msgs, topics, list(joints))
    if n * len(trials) > limits.TRIAL_SET_SAMPLES:
        raise InvalidParameter(f"BAG: expected at most {limits.TRIAL_SET_SAMPLES} samples over all trials (the logs' "
                               f"bound), got {len(trials)} trials of {n}")
    out = Path(out_dir)
    _write(out, trials, joints=list(joints), dt_s=dt_s, kind=kind, name=bag.name)
    return trial_log.read_trial_set(out)
