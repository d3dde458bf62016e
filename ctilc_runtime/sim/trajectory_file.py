"""A desired trajectory from a file: CSV, ``.npy`` or ``.npz``, resampled to the control period.

Formats
-------
* CSV with a header ``t_s,<joint names...>`` (the arm's joint names, in
  any order) or ``t_s,q_1,...,q_n`` (joint order), positions in rad;
* ``.npy``: an array of shape (N, n + 1), columns ``t_s, q_1 .. q_n``;
* ``.npz``: arrays ``t_s`` (N,) and ``q_rad`` (N, n).

Times must start at 0 and increase strictly; at most :data:`MAX_SAMPLES`
rows.

Resampling and derivatives
--------------------------
q(t) is a quintic spline through the samples
(:func:`scipy.interpolate.make_interp_spline`, ``k = 5``, not-a-knot ends):
with the default ``smoothing = 0`` it interpolates, so a file sampled at
the control period is followed exactly (q_d equals the file's samples to
rounding), and velocity and acceleration are the spline's derivatives
(C4, so the acceleration the computed torque feeds forward is smooth).
With ``smoothing = lam > 0`` the cubic smoothing spline of
:func:`scipy.interpolate.make_smoothing_spline` with penalty ``lam`` is
used instead (for noisy recorded trajectories).

Rest at both ends
-----------------
The arm starts and ends at rest: over the first and the last ``ramp_s``
seconds the trajectory is blended from the file's end positions with the
quintic smoothstep of :func:`~ctilc_runtime.sim.trajectory.smoothstep_window`,
q = q_file(0) + p(t / ramp) (q_file(t) - q_file(0)) at the start and
likewise at the end, so q, q' and q'' are continuous and q' = q'' = 0 at
t = 0 and t = T.  Outside the ramps q_d is the spline itself.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np
import scipy.interpolate as si
from numpy.typing import NDArray

from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.arguments import positive_float

from ctilc_runtime.output.files import check_regular, read_regular
from ctilc_runtime.sim.trajectory import Trajectory

if TYPE_CHECKING:
    import pinocchio as pin

    from ctilc_runtime.sim.robot.model import RobotModel

__all__ = ["FileTrajectoryConfig", "read_trajectory_file", "file_trajectory", "check_trajectory_limits", "MAX_SAMPLES"]

#: Largest number of rows read from a trajectory file.
MAX_SAMPLES = 2_000_000
#: Largest number of joint columns (the arms' bound, ``ctilc_runtime.sim.robot.model.MAX_JOINTS``).
MAX_JOINT_COLUMNS = 12
#: Largest trajectory file, and largest uncompressed .npz member (bytes): MAX_SAMPLES rows of 13 doubles.
MAX_FILE_BYTES = MAX_SAMPLES * (MAX_JOINT_COLUMNS + 1) * 8 + 4096
FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class FileTrajectoryConfig:
    """Where the trajectory comes from and how it is resampled.

    Parameters
    ----------
    path : str
        The file (CSV, ``.npy`` or ``.npz``).
    dt_s : float
        Control period (s) it is resampled to.
    ramp_s : float
        Length of the blend to rest at each end (s), 0 < ramp_s <= T/2.
    smoothing : float
        0: interpolating quintic spline; > 0: penalty of the cubic smoothing spline.
    """

    path: str
    dt_s: float = 1e-3
    ramp_s: float = 0.5
    smoothing: float = 0.0

    @property
    def duration_s(self) -> float:
        """Trial length (s): the last time in the file, rounded down to the period."""
        t, _ = read_trajectory_file(self.path, joint_names=None)
        return float(np.floor(t[-1] / self.dt_s + 1e-9) * self.dt_s)


def _fail(path: Path, what: str) -> InvalidParameter:
    return InvalidParameter(f"trajectory.path: {path.name}: {what}")


def _read_csv(path: Path, joint_names: Sequence[str] | None) -> tuple[FloatArray, FloatArray]:
    raw = read_regular(path, what="trajectory.path", max_bytes=MAX_FILE_BYTES, follow_links=True)
    try:
        text = raw.decode("utf-8").removeprefix("\ufeff")          # a byte-order mark is skipped
    except UnicodeDecodeError as exc:
        raise _fail(path, f"expected UTF-8 text, got undecodable bytes at byte {exc.start}") from None
    if text.count("\n") > MAX_SAMPLES + 1:
        raise _fail(path, f"expected at most {MAX_SAMPLES} rows")
    reader = csv.reader(io.StringIO(text))
    try:
        header = [h.strip() for h in next(reader)]
    except StopIteration:
        raise _fail(path, "expected a header line t_s,<joints...>, got an empty file") from None
    if not header or header[0] != "t_s" or len(header) < 2:
        raise _fail(path, f"expected the header to start with t_s and name the joints, got {header[:4]}")
    names = header[1:]
    order = _column_order(path, names, joint_names)
    rows = []
    for i, row in enumerate(reader, start=2):
        if len(row) != len(header):
            raise _fail(path, f"row {i}: expected {len(header)} columns, got {len(row)}")
        try:
            rows.append([float(x) for x in row])
        except ValueError:
            bad = next(j for j, x in enumerate(row) if not _is_float(x))
            raise _fail(path, f"row {i}, column {header[bad]}: expected a number, got {row[bad]!r}") from None
    if len(rows) < 2:
        raise _fail(path, f"expected at least 2 rows of samples, got {len(rows)}")
    data = np.asarray(rows)
    return data[:, 0], data[:, 1:][:, order]


def _is_float(x: str) -> bool:
    try:
        float(x)
    except ValueError:
        return False
    return True


def _column_order(path: Path, names: list[str], joint_names: Sequence[str] | None) -> list[int]:
    """Column index of each joint (file columns named after the joints, or q_1..q_n in joint order)."""
    generic = [f"q_{i}" for i in range(1, len(names) + 1)]
    if names == generic or joint_names is None:
        if joint_names is not None and len(names) != len(joint_names):
            raise _fail(path, f"expected {len(joint_names)} joint columns, got {len(names)}")
        return list(range(len(names)))
    missing = [j for j in joint_names if j not in names]
    extra = [n for n in names if n not in joint_names]
    if missing or extra:
        raise _fail(path, f"expected columns t_s,{','.join(joint_names)} (or q_1..q_{len(joint_names)}), "
                          f"missing {missing}, unknown {extra}")
    return [names.index(j) for j in joint_names]


def _npy_header(fh: Any, path: Path, name: str) -> tuple[tuple[int, ...], np.dtype]:
    """Shape and dtype of a .npy stream from its header, before any data is read."""
    try:
        version = np.lib.format.read_magic(fh)
        read = np.lib.format.read_array_header_1_0 if version == (1, 0) else np.lib.format.read_array_header_2_0
        shape, _fortran, dtype = read(fh)
    except (ValueError, OSError, SyntaxError) as exc:
        raise _fail(path, f"expected a numpy array {name}, got: {' '.join(str(exc).split())[:120]}") from None
    if dtype.kind not in "fiu" or dtype.hasobject:
        raise _fail(path, f"expected numbers in {name}, got dtype {dtype}")
    if math.prod(shape) > MAX_SAMPLES * (MAX_JOINT_COLUMNS + 1):
        raise _fail(path, f"expected at most {MAX_SAMPLES} rows of at most {MAX_JOINT_COLUMNS} joints in {name}, "
                          f"got shape {shape}")
    return shape, dtype


def _check_npz_index(path: Path) -> None:
    """The members' uncompressed sizes from the zip index, before anything is decompressed (reliability review: a small
    .npz expanded to 4.8 GB before the row count was checked)."""
    import zipfile

    try:
        with zipfile.ZipFile(path) as z:
            infos = z.infolist()
            if len(infos) > 16:
                raise _fail(path, f"expected the arrays t_s and q_rad, got {len(infos)} members")
            for info in infos:
                if info.file_size > MAX_FILE_BYTES:
                    raise _fail(path, f"expected members of at most {MAX_FILE_BYTES} bytes uncompressed, got "
                                      f"{info.filename!r} of {info.file_size} bytes")
                if info.filename in ("t_s.npy", "q_rad.npy"):
                    with z.open(info) as fh:
                        _npy_header(fh, path, info.filename[:-4])
    except zipfile.BadZipFile as exc:
        raise _fail(path, f"expected a numpy .npz file, got: {exc}") from None


def _read_numpy(path: Path) -> tuple[FloatArray, FloatArray]:
    check_regular(path, what="trajectory.path", max_bytes=MAX_FILE_BYTES, follow_links=True)
    try:
        if path.suffix == ".npz":
            _check_npz_index(path)
            with np.load(path, allow_pickle=False) as z:
                if "t_s" not in z or "q_rad" not in z:
                    raise _fail(path, f"expected arrays t_s and q_rad, got {sorted(z.files)}")
                t, q = np.asarray(z["t_s"], float), np.asarray(z["q_rad"], float)
        else:
            with open(path, "rb") as fh:
                _npy_header(fh, path, "the file")
            a = np.asarray(np.load(path, allow_pickle=False), float)
            if a.ndim != 2 or a.shape[1] < 2:
                raise _fail(path, f"expected an array of shape (N, n + 1) (t_s, q_1..q_n), got {a.shape}")
            t, q = a[:, 0], a[:, 1:]
    except (ValueError, OSError) as exc:
        if isinstance(exc, InvalidParameter):
            raise
        raise _fail(path, f"expected a numpy file, got: {str(exc).splitlines()[0]}") from None
    if t.ndim != 1 or q.ndim != 2 or q.shape[0] != t.size:
        raise _fail(path, f"expected t_s of shape (N,) and q_rad of shape (N, n), got {t.shape} and {q.shape}")
    if t.size > MAX_SAMPLES:
        raise _fail(path, f"expected at most {MAX_SAMPLES} rows, got {t.size}")
    return t, q


def read_trajectory_file(path: str | Path, *, joint_names: Sequence[str] | None) -> tuple[FloatArray, FloatArray]:
    """(t_s, q_rad) of a trajectory file, checked (columns, finite values, strictly increasing time from 0)."""
    p = Path(path)
    if not p.exists() and not p.is_symlink():
        raise InvalidParameter(f"trajectory.path: expected an existing CSV, .npy or .npz file, got {str(p)!r}")
    check_regular(p, what="trajectory.path", max_bytes=MAX_FILE_BYTES, follow_links=True)
    t, q = _read_numpy(p) if p.suffix in (".npy", ".npz") else _read_csv(p, joint_names)
    if joint_names is not None and q.shape[1] != len(joint_names):
        raise _fail(p, f"expected {len(joint_names)} joint columns, got {q.shape[1]}")
    bad = np.argwhere(~np.isfinite(np.column_stack([t, q])))
    if bad.size:
        row, col = bad[0]
        raise _fail(p, f"row {row + 1}, column {'t_s' if col == 0 else col}: expected a finite number")
    if t[0] != 0.0:
        raise _fail(p, f"expected the first time to be 0, got {t[0]:g} s")
    steps = np.diff(t)
    if np.any(steps <= 0.0):
        row = int(np.argmax(steps <= 0.0)) + 2
        raise _fail(p, f"row {row}: expected strictly increasing t_s, got {t[row - 2]:g} then {t[row - 1]:g}")
    return t, q


def _spline(t: FloatArray, q: FloatArray, smoothing: float) -> si.BSpline:
    if smoothing > 0.0:
        return si.make_smoothing_spline(t, q, lam=smoothing, axis=0)
    k = min(5, t.size - 1 - (1 - t.size % 2) if t.size < 6 else 5)
    return si.make_interp_spline(t, q, k=max(1, k), axis=0)


def file_trajectory(config: FileTrajectoryConfig, *, joint_names: Sequence[str] | None = None) -> Trajectory:
    """Sample the file's trajectory at ``config.dt_s`` with rest at both ends (module docstring).

    Returns
    -------
    Trajectory
        ``q_rad``, ``qd_rad_s``, ``qdd_rad_s2`` of shape (T/dt + 1, n).
    """
    from ctilc_runtime.sim.trajectory import smoothstep_window

    t_file, q_file = read_trajectory_file(config.path, joint_names=joint_names)
    dt = positive_float("trajectory.dt_s", config.dt_s)
    ramp = positive_float("trajectory.ramp_s", config.ramp_s)
    duration = float(np.floor(t_file[-1] / dt + 1e-9) * dt)
    if ramp > duration / 2.0:
        raise InvalidParameter(f"trajectory.ramp_s: expected <= half the file's duration {duration / 2:g} s, "
                               f"got {ramp:g}")
    spline = _spline(t_file, q_file, float(config.smoothing))
    time_s = np.linspace(0.0, duration, int(round(duration / dt)) + 1)
    s, s1, s2 = spline(time_s), spline(time_s, 1), spline(time_s, 2)
    q0, q_end = spline(0.0), spline(duration)
    rise, rise1, rise2 = smoothstep_window(time_s, duration_s=2 * duration, ramp_s=ramp)   # rising edge only
    fall, fall1, fall2 = smoothstep_window(duration - time_s, duration_s=2 * duration, ramp_s=ramp)
    fall1 = -fall1                                                          # d/dt of p((T - t) / ramp)
    w, w1, w2 = (x[:, None] for x in (rise * fall, rise1 * fall + rise * fall1,
                                      rise2 * fall + 2 * rise1 * fall1 + rise * fall2))
    # Anchor: q0 during the first ramp, q_end during the last; the edges never overlap (ramp <= T/2).
    anchor = np.where((time_s < duration / 2)[:, None], q0, q_end)
    q = anchor + w * (s - anchor)
    qd = w1 * (s - anchor) + w * s1
    qdd = w2 * (s - anchor) + 2 * w1 * s1 + w * s2
    for arr in (time_s, q, qd, qdd):
        arr.setflags(write=False)
    return Trajectory(time_s=time_s, q_rad=q, qd_rad_s=qd, qdd_rad_s2=qdd, config=config)


#: What to change when a trajectory leaves a limit (named in the message).
_HINT = ("lower trajectory.amplitude_scale or trajectory.peak_deg, or move trajectory.q0_deg (multi-sine), "
         "or change the file (trajectory.path)")


def check_trajectory_limits(trajectory: Trajectory, robot: "RobotModel", pin_model: "pin.Model | None" = None,
                            *, stride: int = 10) -> None:
    """Raise unless the trajectory stays inside the arm's position, velocity and torque limits.

    Positions against the joint ranges; velocities against the model's
    velocity limits where the file gives them (URDF ``<limit velocity>``);
    torques ``rnea(q, qd, qdd) + friction`` of the model file's dynamics
    (every ``stride``-th sample; the payload of the mismatch is not
    included) against the joint torque limits.  The message names the joint
    (1-based and by name) and the time.
    """
    import pinocchio as pin

    model = robot.pin_model if pin_model is None else pin_model
    names = robot.joint_names
    lo, hi = robot.position_limits_rad[:, 0], robot.position_limits_rad[:, 1]
    t = trajectory.time_s
    bounded = hi > lo
    q = trajectory.q_rad
    bad = bounded & ((q < lo - 1e-12) | (q > hi + 1e-12))
    if bad.any():
        j = int(np.argwhere(bad)[0][1])                 # the first joint that leaves its range, at its worst sample
        beyond = np.maximum(lo[j] - q[:, j], q[:, j] - hi[j])
        k, first = int(np.argmax(beyond)), int(np.argmax(bad[:, j]))
        raise InvalidParameter(f"trajectory: joint {j + 1} ({names[j]}) at t = {t[k]:.4g} s: position peak "
                               f"{q[k, j]:.5g} rad outside the limits [{lo[j]:.5g}, {hi[j]:.5g}] rad (first crossing "
                               f"at t = {t[first]:.4g} s); {_HINT}")
    vmax = np.asarray(model.velocityLimit, dtype=float)
    if vmax.shape == (robot.n_joints,) and np.any(vmax > 0):
        qd = np.abs(trajectory.qd_rad_s)
        over = (vmax > 0) & (qd > vmax)
        if over.any():
            j = int(np.argwhere(over)[0][1])
            k, first = int(np.argmax(qd[:, j])), int(np.argmax(over[:, j]))
            raise InvalidParameter(f"trajectory: joint {j + 1} ({names[j]}) at t = {t[k]:.4g} s: velocity peak "
                                   f"{qd[k, j]:.4g} rad/s above the limit {vmax[j]:.4g} rad/s (first crossing at t = "
                                   f"{t[first]:.4g} s); the velocity scales with the amplitude: a factor "
                                   f"{vmax[j] / qd[k, j]:.3g} on it keeps the limit ({_HINT})")
    limit = np.asarray(robot.joint_torque_limit_nm, dtype=float)
    if not np.any(np.isfinite(limit)):
        return
    data = model.createData()
    # every stride-th sample, plus each joint's largest |acceleration| and |velocity| samples: a short ramp's
    # spike lies between strided samples (review finding: ramp_s = 1e-3 s saturated the motors at t = 1 ms)
    peaks = np.concatenate([np.argmax(np.abs(trajectory.qdd_rad_s2), axis=0),
                            np.argmax(np.abs(trajectory.qd_rad_s), axis=0)])
    for k in sorted(set(range(0, t.size, max(1, int(stride)))) | {int(i) for i in peaks}):
        q, qd, qdd = trajectory.q_rad[k], trajectory.qd_rad_s[k], trajectory.qdd_rad_s2[k]
        tau = pin.rnea(model, data, q, qd, qdd) + robot.coulomb_friction_nm * np.sign(qd) \
            + robot.viscous_friction_nm_s_rad * qd
        over = np.abs(tau) > limit
        if over.any():
            j = int(np.argmax(over))
            raise InvalidParameter(f"trajectory: joint {j + 1} ({names[j]}) at t = {t[k]:.4g} s needs "
                                   f"{abs(tau[j]):.4g} N m, above its torque limit {limit[j]:.4g} N m "
                                   f"(robot.joint_torque_limit_nm); {_HINT}")
