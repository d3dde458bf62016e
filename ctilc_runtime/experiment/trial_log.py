"""Trial-log format v1: logged ILC trials of a real (or simulated) arm, read and written strictly.

A trial set is a folder::

    meta.toml          format = "ctilc-trials", version = 1, dt_s, joints, [units], [ilc], [trials], ...
    trial_000.csv      t_s, q_d.<joint>..., q.<joint>..., v.<joint>..., [tau.<joint>...]
    trial_001.csv      (or .parquet, read with pyarrow when it is installed)
    ...

``meta.toml`` keys
    ``format`` = ``"ctilc-trials"``, ``version`` = 1 (both required);
    ``dt_s`` (control period, s); ``joints`` (names, the column suffixes);
    ``[units]`` ``t = "s"``, ``q = "rad"``, ``v`` = ``"rad/s^2"`` (control-based: u_ILC) or ``"rad"``
    (command-based: r), optional ``tau = "N*m"``;
    ``[ilc]`` ``kind`` = ``"control"`` | ``"command"`` | ``"none"`` (no ILC: reference trials, no ``v``
    columns), optional ``config`` (a ctilc TOML file, relative to the folder: the law's settings;
    ``learning``, ``robust_order``, ``robust_cutoff_hz`` are informative copies);
    ``[trials]`` optional ``noise`` (true: every trial carries its own non-repetitive disturbance, the
    default for real trials; false: the repetitive part only), ``name``;
    ``[plant]`` optional ``coupling_M_inv_M0`` (n x n, the arm's M^-1 M0 when known);
    ``[related]`` optional ``noise_free``, ``reference`` (folders of companion trial sets, relative).

Columns: ``t_s`` (uniform, step ``dt_s``), ``q_d.<joint>`` desired and ``q.<joint>`` measured
position (rad), ``v.<joint>`` the ILC input applied in that trial (``units.v``), optional
``tau.<joint>`` (N m).  The measured error is ``q_d - q``.  Numbers are written with ``repr``
(shortest round trip), so a written set reads back bit for bit.

Every check names the file, the column and the row (:class:`~ilc_analysis.exceptions.InvalidParameter`,
exit 2 at the CLI).
"""

from __future__ import annotations

import csv
import io
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from ilc_analysis.exceptions import InvalidParameter

from ctilc_runtime.output.atomic import write_text

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["FORMAT", "VERSION", "V_UNITS", "Trial", "TrialSet", "read_trial_set", "read_trial_csv",
           "write_meta", "write_trial_csv", "write_input_csv", "toml_text", "is_trial_set", "read_meta"]

FloatArray = NDArray[np.float64]

FORMAT = "ctilc-trials"
VERSION = 1
#: Unit keyword of the ILC input per kind.
V_UNITS = {"control": "rad/s^2", "command": "rad"}
_UNITS = {"t": "s", "q": "rad", "tau": "N*m"}
#: Largest deviation of a time step from dt_s, relative to dt_s: a logger stamping in ns at 1 ms is exact to
#: 1e-6 dt_s; anything coarser is not uniform sampling and must be resampled before the analysis applies.
TIME_RTOL = 1e-6
_MAX_META_BYTES = 1_000_000


@dataclass(frozen=True, eq=False)
class Trial:
    """One logged trial: arrays (n,) and (n, joints).

    Attributes
    ----------
    index : int
    path : Path
    t_s : ndarray (n,)
    q_d_rad, q_rad : ndarray (n, joints)
        Desired and measured position (rad).
    v : ndarray (n, joints) or None
        ILC input applied (rad/s^2 control-based, rad command-based); None for kind "none".
    tau_nm : ndarray (n, joints) or None
    """

    index: int
    path: Path
    t_s: FloatArray
    q_d_rad: FloatArray
    q_rad: FloatArray
    v: FloatArray | None
    tau_nm: FloatArray | None = None

    @property
    def error_rad(self) -> FloatArray:
        """Measured error q~ = q_d - q (rad)."""
        return self.q_d_rad - self.q_rad


@dataclass(frozen=True, eq=False)
class TrialSet:
    """A folder of trials with its ``meta.toml`` (module docstring)."""

    path: Path
    dt_s: float
    joints: tuple[str, ...]
    kind: str
    noise: bool
    name: str
    config: Path | None
    coupling: FloatArray | None
    related: dict[str, Path]
    trials: tuple[Trial, ...]
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def n_joints(self) -> int:
        """Number of joints (taken from the data)."""
        return len(self.joints)

    @property
    def v_unit(self) -> str | None:
        """Unit keyword of the ILC input."""
        return V_UNITS.get(self.kind)

    def errors_rad(self) -> list[FloatArray]:
        """q_d - q of every trial (rad)."""
        return [t.error_rad for t in self.trials]


# --------------------------------------------------------------------------- writing


def _toml_scalar(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        x = float(value)
        return "nan" if math.isnan(x) else ("inf" if x == math.inf else ("-inf" if x == -math.inf else repr(x)))
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_toml_scalar(v) for v in value) + "]"
    raise InvalidParameter(f"toml value: expected a number, string, bool or list, got {type(value).__name__}")


def toml_text(data: Mapping[str, Any]) -> str:
    """TOML of top-level scalars and one level of tables (floats exact: ``repr``)."""
    lines = [f"{k} = {_toml_scalar(v)}" for k, v in data.items() if not isinstance(v, Mapping)]
    for k, v in data.items():
        if isinstance(v, Mapping):
            lines += ["", f"[{k}]"] + [f"{kk} = {_toml_scalar(vv)}" for kk, vv in v.items() if vv is not None]
    return "\n".join(lines) + "\n"


def write_meta(folder: str | Path, *, dt_s: float, joints: Sequence[str], kind: str, noise: bool = True,
               name: str = "", config: str | None = None, coupling: FloatArray | None = None,
               related: Mapping[str, str] | None = None, ilc_info: Mapping[str, Any] | None = None,
               with_tau: bool = False) -> Path:
    """Write ``meta.toml`` of a trial set (format v1)."""
    if kind not in ("control", "command", "none"):
        raise InvalidParameter(f"kind: expected 'control', 'command' or 'none', got {kind!r}")
    units = {"t": "s", "q": "rad"}
    if kind != "none":
        units["v"] = V_UNITS[kind]
    if with_tau:
        units["tau"] = "N*m"
    ilc: dict[str, Any] = {"kind": kind}
    if config is not None:
        ilc["config"] = config
    ilc.update(ilc_info or {})
    data: dict[str, Any] = {"format": FORMAT, "version": VERSION, "dt_s": float(dt_s), "joints": list(joints),
                            "units": units, "ilc": ilc, "trials": {"noise": bool(noise), "name": name}}
    if coupling is not None:
        data["plant"] = {"coupling_M_inv_M0": np.asarray(coupling, dtype=np.float64).tolist()}
    if related:
        data["related"] = dict(related)
    return write_text(Path(folder) / "meta.toml", toml_text(data))


def _csv_text(header: Sequence[str], columns: Sequence[FloatArray]) -> str:
    block = np.column_stack([np.asarray(c, dtype=np.float64) for c in columns])
    buf = io.StringIO()
    buf.write(",".join(header) + "\n")
    for row in block.tolist():
        buf.write(",".join(map(repr, row)) + "\n")
    return buf.getvalue()


def write_trial_csv(path: str | Path, *, t_s: FloatArray, joints: Sequence[str], q_d_rad: FloatArray,
                    q_rad: FloatArray, v: FloatArray | None = None, tau_nm: FloatArray | None = None) -> Path:
    """One trial as CSV (``v`` shorter than the trial is zero-padded: no input past its end)."""
    n = np.asarray(t_s).size
    header, cols = ["t_s"], [np.asarray(t_s)]
    blocks = [("q_d", q_d_rad), ("q", q_rad)]
    if v is not None:
        vv = np.zeros((n, len(joints)))
        vv[:np.asarray(v).shape[0]] = v
        blocks.append(("v", vv))
    if tau_nm is not None:
        blocks.append(("tau", tau_nm))
    for prefix, arr in blocks:
        arr = np.asarray(arr, dtype=np.float64).reshape(n, len(joints))
        header += [f"{prefix}.{j}" for j in joints]
        cols += [arr[:, i] for i in range(len(joints))]
    return write_text(path, _csv_text(header, cols))


def write_input_csv(path: str | Path, *, t_s: FloatArray, joints: Sequence[str], v: FloatArray) -> Path:
    """The next trial's input: columns ``t_s`` and ``v.<joint>`` (zero-padded to the trial length)."""
    n = np.asarray(t_s).size
    vv = np.zeros((n, len(joints)))
    vv[:np.asarray(v).shape[0]] = v
    return write_text(path, _csv_text(["t_s"] + [f"v.{j}" for j in joints],
                                      [np.asarray(t_s)] + [vv[:, i] for i in range(len(joints))]))


# --------------------------------------------------------------------------- reading


def is_trial_set(folder: str | Path) -> bool:
    """``folder`` holds a ``meta.toml``."""
    return (Path(folder) / "meta.toml").is_file()


def _get(meta: Mapping[str, Any], key: str, where: str, types: tuple[type, ...], expected: str) -> Any:
    node: Any = meta
    for part in key.split("."):
        if not isinstance(node, Mapping) or part not in node:
            raise InvalidParameter(f"{where}: key {key!r}: expected {expected}, got nothing (missing)")
        node = node[part]
    if not isinstance(node, types) or (isinstance(node, bool) and bool not in types):
        raise InvalidParameter(f"{where}: key {key!r}: expected {expected}, got {node!r}")
    return node


def _read_meta(folder: Path) -> dict[str, Any]:
    path = folder / "meta.toml"
    if not path.is_file():
        raise InvalidParameter(f"--trials: expected a trial-log folder with meta.toml (format v1), got {str(folder)!r}"
                               f" without {path.name}")
    raw = path.read_bytes()
    if len(raw) > _MAX_META_BYTES:
        raise InvalidParameter(f"{path}: expected at most {_MAX_META_BYTES} bytes, got {len(raw)}")
    try:
        return tomllib.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise InvalidParameter(f"{path}: expected UTF-8 TOML, got {' '.join(str(exc).split())}") from None


def read_meta(folder: str | Path) -> dict[str, Any]:
    """The checked ``meta.toml`` of a trial set (format, version, dt_s, joints, kind, units)."""
    meta = _read_meta(Path(folder))
    _check_meta(meta, str(Path(folder) / "meta.toml"))
    return meta


def _check_meta(meta: dict[str, Any], where: str) -> tuple[float, tuple[str, ...], str]:
    fmt = _get(meta, "format", where, (str,), f"{FORMAT!r}")
    if fmt != FORMAT:
        raise InvalidParameter(f"{where}: key 'format': expected {FORMAT!r}, got {fmt!r}")
    version = _get(meta, "version", where, (int,), str(VERSION))
    if version != VERSION:
        raise InvalidParameter(f"{where}: key 'version': expected {VERSION} (this reader), got {version!r}")
    dt = float(_get(meta, "dt_s", where, (int, float), "a control period in s"))
    if not (math.isfinite(dt) and 1e-6 <= dt <= 1.0):
        raise InvalidParameter(f"{where}: key 'dt_s': expected a period in [1e-6, 1] s, got {dt!r}")
    joints = _get(meta, "joints", where, (list,), "a list of joint names")
    if not joints or not all(isinstance(j, str) and re.fullmatch(r"[A-Za-z0-9_\-]+", j) for j in joints) \
            or len(set(joints)) != len(joints):
        raise InvalidParameter(f"{where}: key 'joints': expected distinct names of letters, digits, '_' or '-', "
                               f"got {joints!r}")
    kind = _get(meta, "ilc.kind", where, (str,), "'control', 'command' or 'none'")
    if kind not in ("control", "command", "none"):
        raise InvalidParameter(f"{where}: key 'ilc.kind': expected 'control', 'command' or 'none', got {kind!r}")
    units = dict(_UNITS, **({"v": V_UNITS[kind]} if kind != "none" else {}))
    for key, unit in units.items():
        if key == "tau" and "tau" not in meta.get("units", {}):
            continue
        got = _get(meta, f"units.{key}", where, (str,), repr(unit))
        if got != unit:
            raise InvalidParameter(f"{where}: key 'units.{key}': expected {unit!r}"
                                   f"{' for ilc.kind = ' + repr(kind) if key == 'v' else ''}, got {got!r}")
    return dt, tuple(joints), kind


def _cell(text: str, path: Path, column: str, row: int) -> float:
    try:
        x = float(text)
    except ValueError:
        x = math.nan
    if not math.isfinite(x):
        raise InvalidParameter(f"{path}: column {column!r}, row {row}: expected a finite number, got {text!r}")
    return x


def _table_csv(path: Path) -> tuple[list[str], FloatArray]:
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise InvalidParameter(f"{path}: expected UTF-8 CSV, got undecodable bytes at {exc.start}") from None
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        raise InvalidParameter(f"{path}: expected a header row, got an empty file")
    header = [h.strip() for h in rows[0]]
    data = np.empty((len(rows) - 1, len(header)))
    for i, row in enumerate(rows[1:], start=1):
        if len(row) != len(header):
            raise InvalidParameter(f"{path}: row {i}: expected {len(header)} columns as in the header, got {len(row)}")
        for j, cell in enumerate(row):
            data[i - 1, j] = _cell(cell.strip(), path, header[j], i)
    return header, data


def _table_parquet(path: Path) -> tuple[list[str], FloatArray]:
    try:
        import pyarrow.parquet as pq
    except ModuleNotFoundError:
        raise InvalidParameter(f"{path}: expected CSV (reading .parquet needs pyarrow: pip install 'ctilc[parquet]'),"
                               f" got a parquet file") from None
    table = pq.read_table(path)
    header = list(table.column_names)
    data = np.column_stack([np.asarray(table.column(c).to_numpy(), dtype=np.float64) for c in header])
    bad = np.argwhere(~np.isfinite(data))
    if bad.size:
        i, j = bad[0]
        raise InvalidParameter(f"{path}: column {header[j]!r}, row {i + 1}: expected a finite number, got {data[i, j]!r}")
    return header, data


def read_trial_csv(path: str | Path, *, joints: Sequence[str], kind: str, dt_s: float, index: int = 0) -> Trial:
    """Read and check one trial file (CSV or parquet) against its set's meta."""
    path = Path(path)
    header, data = (_table_parquet if path.suffix == ".parquet" else _table_csv)(path)
    dup = sorted({h for h in header if header.count(h) > 1})
    if dup:
        raise InvalidParameter(f"{path}: column {dup[0]!r}: expected once in the header, got {header.count(dup[0])}")
    need = ["t_s"] + [f"{p}.{j}" for p in ("q_d", "q") + (("v",) if kind != "none" else ()) for j in joints]
    for col in need:
        if col not in header:
            raise InvalidParameter(f"{path}: column {col!r}: expected in the header (format v1), got {header!r}"[:400])
    allowed = set(need) | {f"tau.{j}" for j in joints} | ({f"v.{j}" for j in joints} if kind == "none" else set())
    extra = [h for h in header if h not in allowed]
    if extra:
        raise InvalidParameter(f"{path}: column {extra[0]!r}: expected one of t_s, q_d.<joint>, q.<joint>, v.<joint>, "
                               f"tau.<joint> for the joints {list(joints)}, got an unknown column")
    if data.shape[0] < 2:
        raise InvalidParameter(f"{path}: expected at least 2 rows of samples, got {data.shape[0]}")
    col = {h: data[:, i] for i, h in enumerate(header)}
    t = col["t_s"]
    step = np.diff(t)
    bad = np.flatnonzero(np.abs(step - dt_s) > TIME_RTOL * dt_s)
    if bad.size:
        k = int(bad[0]) + 1
        raise InvalidParameter(f"{path}: column 't_s', row {k + 1}: expected uniform time steps of dt_s = {float(dt_s):g} s "
                               f"(to {TIME_RTOL:g} dt_s), got a step of {float(step[k - 1]):.10g} s")
    block = lambda p: np.column_stack([col[f"{p}.{j}"] for j in joints])  # noqa: E731
    has_tau = all(f"tau.{j}" in col for j in joints)
    v = block("v") if kind != "none" else None
    return Trial(index, path, t, block("q_d"), block("q"), v, block("tau") if has_tau else None)


def _trial_files(folder: Path) -> list[Path]:
    files = sorted(p for p in folder.iterdir() if re.fullmatch(r"trial_\d{3,}\.(csv|parquet)", p.name))
    for k, p in enumerate(files):
        if int(p.name.split("_")[1].split(".")[0]) != k:
            raise InvalidParameter(f"{folder}: expected trial files trial_000 ... numbered without gaps, got "
                                   f"{p.name} where trial_{k:03d} belongs")
    return files


def read_trial_set(folder: str | Path, *, min_trials: int = 1) -> TrialSet:
    """Read a trial set (format v1) and check everything; raises InvalidParameter naming file, column, row."""
    folder = Path(folder)
    meta = _read_meta(folder)
    where = str(folder / "meta.toml")
    dt, joints, kind = _check_meta(meta, where)
    files = _trial_files(folder)
    if len(files) < min_trials:
        raise InvalidParameter(f"--trials: expected at least {min_trials} trial files trial_000.csv ... in "
                               f"{str(folder)!r}, got {len(files)}")
    trials = tuple(read_trial_csv(p, joints=joints, kind=kind, dt_s=dt, index=k) for k, p in enumerate(files))
    for tr in trials[1:]:
        if tr.t_s.size != trials[0].t_s.size:
            raise InvalidParameter(f"{tr.path}: expected {trials[0].t_s.size} rows as in {trials[0].path.name} (every "
                                   f"trial has the same length), got {tr.t_s.size}")
    ilc = meta.get("ilc", {})
    config = None
    if "config" in ilc:
        config = folder / _get(meta, "ilc.config", where, (str,), "a file name relative to the folder")
        if not config.is_file():
            raise InvalidParameter(f"{where}: key 'ilc.config': expected an existing file, got {str(config)!r}")
    coupling = None
    if "coupling_M_inv_M0" in meta.get("plant", {}):
        coupling = np.asarray(meta["plant"]["coupling_M_inv_M0"], dtype=np.float64)
        if coupling.shape != (len(joints), len(joints)) or not np.all(np.isfinite(coupling)):
            raise InvalidParameter(f"{where}: key 'plant.coupling_M_inv_M0': expected a finite {len(joints)} x "
                                   f"{len(joints)} matrix, got shape {coupling.shape}")
    tr_meta = meta.get("trials", {})
    noise = tr_meta.get("noise", True)
    if not isinstance(noise, bool):
        raise InvalidParameter(f"{where}: key 'trials.noise': expected true or false, got {noise!r}")
    related = {k: (folder / v).resolve() for k, v in meta.get("related", {}).items() if isinstance(v, str)}
    return TrialSet(folder, dt, joints, kind, noise, str(tr_meta.get("name") or folder.name), config, coupling,
                    related, trials, meta)
