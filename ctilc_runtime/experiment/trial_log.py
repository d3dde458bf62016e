"""Trial-log format v2 (v1 still read): logged ILC trials of a real (or simulated) arm, read and written strictly.

A trial set is a folder::

    meta.toml          format = "ctilc-trials", version = 2, dt_s, joints, [units], [ilc], [trials], ...
    trial_000.csv      t_s, q_d.<joint>..., q.<joint>..., v.<joint>..., [tau.<joint>...]
    trial_001.csv      (or .parquet, read with pyarrow when it is installed)
    ...

``meta.toml`` keys
    ``format`` = ``"ctilc-trials"``, ``version`` = 2 (or 1; both required);
    ``dt_s`` (control period, s); ``joints`` (names, the column suffixes);
    ``[units]`` ``t = "s"``, ``q = "rad"``, ``v`` = ``"rad/s^2"`` (control-based: u_ILC) or ``"rad"``
    (command-based: r), optional ``tau = "N*m"``;
    ``[ilc]`` ``kind`` = ``"control"`` | ``"command"`` | ``"none"`` (no ILC: reference trials, no ``v``
    columns), optional ``config`` (a ctilc TOML file, relative to the folder);
    ``[trials]`` optional ``noise`` (true: every trial carries its own non-repetitive disturbance, the
    default for real trials; false: the repetitive part only), ``name``;
    ``[plant]`` optional ``coupling_M_inv_M0`` (n x n, the arm's M^-1 M0 when known);
    ``[related]`` optional ``noise_free``, ``reference`` (folders of companion trial sets, relative).

Version 2 adds the record of what ran (:data:`RECORD_LAYOUT`, all optional: a set imported from a bag
knows no law): in ``[ilc]`` the law (``law``, ``learning``, ``robust_order``, ``robust_cutoff_hz``,
``zero_phase``, ``advance`` and the law's gains ``gain``, ``gain_d``, ``l_num``, ``l_den``, ``beta``,
``w_e``, ``w_dv``, ``w_v`` for this kind), in ``[controller]`` the PD gains ``kp``/``kd``, the DOB
(``dob``, ``dob_order``, ``dob_cutoff_hz``, ``dob_method``), ``delay_samples`` and
``velocity_filter_hz``, in ``[robot]`` ``model`` and ``file_sha256`` (of the model file), and the
top-level ``config_sha256`` (of the ``ilc.config`` file's bytes).  Version 1 keeps ``learning``,
``robust_order`` and ``robust_cutoff_hz`` in ``[ilc]`` as checked copies.

Columns: ``t_s`` (uniform, step ``dt_s``), ``q_d.<joint>`` desired and ``q.<joint>`` measured
position (rad), ``v.<joint>`` the ILC input applied in that trial (``units.v``), optional
``tau.<joint>`` (N m).  The measured error is ``q_d - q``.  Numbers are written with ``repr``
(shortest round trip), so a written set reads back bit for bit.

Bounds, checked before the numbers are parsed (:mod:`ilc_analysis.limits`): regular files only (no
link, FIFO or device), at most ``TRIAL_FILES`` trials of at most ``TRIAL_SAMPLES`` rows and
``TRIAL_SET_SAMPLES`` rows together (file sizes and line counts first); every cell finite, at most
``TRIAL_VALUE_ABS`` in magnitude and not subnormal.  A UTF-8 byte-order mark is skipped.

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

from ilc_analysis import limits
from ilc_analysis.exceptions import InvalidParameter

from ctilc_runtime.output.atomic import write_text
from ctilc_runtime.output.files import check_regular, read_regular

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["FORMAT", "VERSION", "VERSIONS", "V_UNITS", "RECORD_LAYOUT", "Trial", "TrialSet", "read_trial_set",
           "read_trial_csv", "write_meta", "write_trial_csv", "write_input_csv", "toml_text", "is_trial_set",
           "read_meta", "recorded_of", "trial_files"]

FloatArray = NDArray[np.float64]

FORMAT = "ctilc-trials"
#: The version written.
VERSION = 2
#: The versions read.
VERSIONS = (1, 2)
#: Unit keyword of the ILC input per kind.
V_UNITS = {"control": "rad/s^2", "command": "rad"}
_UNITS = {"t": "s", "q": "rad", "tau": "N*m"}
#: Largest deviation of a time step from dt_s, relative to dt_s: a logger stamping in ns at 1 ms is exact to
#: 1e-6 dt_s; anything coarser is not uniform sampling and must be resampled before the analysis applies.
TIME_RTOL = 1e-6
_MAX_META_BYTES = 1_000_000
#: Bytes one cell may take in a CSV (a repr'd double is at most 24 characters, plus the separator and spaces).
_BYTES_PER_CELL = 32
#: Format v2: configuration key -> (meta.toml table or "" for top level, key) of the record of what ran.
RECORD_LAYOUT: dict[str, tuple[str, str]] = {
    "ilc.law": ("ilc", "law"), "ilc.learning": ("ilc", "learning"), "ilc.robust_order": ("ilc", "robust_order"),
    "ilc.robust_cutoff_hz": ("ilc", "robust_cutoff_hz"), "ilc.zero_phase": ("ilc", "zero_phase"),
    "ilc.advance": ("ilc", "advance"), "ilc.gain": ("ilc", "gain"), "ilc.gain_d": ("ilc", "gain_d"),
    "ilc.l_num": ("ilc", "l_num"), "ilc.l_den": ("ilc", "l_den"), "ilc.beta": ("ilc", "beta"),
    "ilc.w_e": ("ilc", "w_e"), "ilc.w_dv": ("ilc", "w_dv"), "ilc.w_v": ("ilc", "w_v"),
    "pd.kp": ("controller", "kp"), "pd.kd": ("controller", "kd"), "dob.enabled": ("controller", "dob"),
    "dob.order": ("controller", "dob_order"), "dob.cutoff_hz": ("controller", "dob_cutoff_hz"),
    "dob.method": ("controller", "dob_method"), "plant.delay_samples": ("controller", "delay_samples"),
    "sensors.velocity_filter_hz": ("controller", "velocity_filter_hz"),
    "robot.model": ("robot", "model"), "robot.file_sha256": ("robot", "file_sha256"),
    "config_sha256": ("", "config_sha256"),
}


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
    """A folder of trials with its ``meta.toml`` (module docstring).

    ``version`` is the format version read; ``notes`` are one-line remarks for the user (a v1 set
    records no law, ...).
    """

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
    version: int = VERSION
    notes: tuple[str, ...] = ()

    @property
    def n_joints(self) -> int:
        """Number of joints (taken from the data)."""
        return len(self.joints)

    @property
    def v_unit(self) -> str | None:
        """Unit keyword of the ILC input."""
        return V_UNITS.get(self.kind)

    @property
    def meta_path(self) -> Path:
        """The set's ``meta.toml``."""
        return self.path / "meta.toml"

    def recorded(self) -> dict[str, Any]:
        """The v2 record of what ran, by configuration key (:data:`RECORD_LAYOUT`; empty for v1)."""
        return recorded_of(self.meta) if self.version >= 2 else {}

    def errors_rad(self) -> list[FloatArray]:
        """q_d - q of every trial (rad)."""
        return [t.error_rad for t in self.trials]


def recorded_of(meta: Mapping[str, Any]) -> dict[str, Any]:
    """The recorded settings of a v2 ``meta.toml`` by configuration key (those present)."""
    out = {}
    for key, (table, name) in RECORD_LAYOUT.items():
        node = meta if not table else meta.get(table, {})
        if isinstance(node, Mapping) and name in node:
            out[key] = node[name]
    return out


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
               with_tau: bool = False, record: Mapping[str, Any] | None = None, version: int = VERSION) -> Path:
    """Write ``meta.toml`` of a trial set (format v2; ``version=1`` writes the old format without ``record``).

    ``record`` maps configuration keys of :data:`RECORD_LAYOUT` to the values the trials ran with.
    """
    if kind not in ("control", "command", "none"):
        raise InvalidParameter(f"kind: expected 'control', 'command' or 'none', got {kind!r}")
    if version not in VERSIONS or (record and version < 2):
        raise InvalidParameter(f"version: expected one of {VERSIONS} (a record needs 2), got {version!r}")
    units = {"t": "s", "q": "rad"}
    if kind != "none":
        units["v"] = V_UNITS[kind]
    if with_tau:
        units["tau"] = "N*m"
    ilc: dict[str, Any] = {"kind": kind}
    if config is not None:
        ilc["config"] = config
    ilc.update(ilc_info or {})
    data: dict[str, Any] = {"format": FORMAT, "version": version, "dt_s": float(dt_s), "joints": list(joints)}
    tables: dict[str, dict[str, Any]] = {"units": units, "ilc": ilc, "controller": {}, "robot": {}}
    for key, value in (record or {}).items():
        if key not in RECORD_LAYOUT:
            raise InvalidParameter(f"record: expected keys of trial_log.RECORD_LAYOUT, got {key!r}")
        table, name_ = RECORD_LAYOUT[key]
        (tables[table] if table else data)[name_] = value
    data.update({k: v for k, v in tables.items() if v})
    data["trials"] = {"noise": bool(noise), "name": name}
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
    """``folder`` holds a ``meta.toml`` (of any file type: the reader then refuses a FIFO or a link by name)."""
    meta = Path(folder) / "meta.toml"
    return meta.exists() or meta.is_symlink()


def _get(meta: Mapping[str, Any], key: str, where: str, types: tuple[type, ...], expected: str) -> Any:
    node: Any = meta
    for part in key.split("."):
        if not isinstance(node, Mapping) or part not in node:
            raise InvalidParameter(f"{where}: key {key!r}: expected {expected}, got nothing (missing)")
        node = node[part]
    if not isinstance(node, types) or (isinstance(node, bool) and bool not in types):
        raise InvalidParameter(f"{where}: key {key!r}: expected {expected}, got {node!r}")
    return node


def _decode(raw: bytes, path: Path, what: str) -> str:
    try:
        return raw.decode("utf-8").removeprefix("\ufeff")       # a byte-order mark is skipped, not refused
    except UnicodeDecodeError as exc:
        raise InvalidParameter(f"{path}: expected UTF-8 {what}, got undecodable bytes at byte {exc.start}") from None


def _read_meta(folder: Path) -> dict[str, Any]:
    path = folder / "meta.toml"
    if not path.exists() and not path.is_symlink():
        raise InvalidParameter(f"--trials: expected a trial-log folder with meta.toml (format v1 or v2), got "
                               f"{str(folder)!r} without {path.name}")
    raw = read_regular(path, what="--trials", max_bytes=_MAX_META_BYTES)
    try:
        return tomllib.loads(_decode(raw, path, "TOML"))
    except tomllib.TOMLDecodeError as exc:
        raise InvalidParameter(f"{path}: expected UTF-8 TOML, got {' '.join(str(exc).split())}") from None


def read_meta(folder: str | Path) -> dict[str, Any]:
    """The checked ``meta.toml`` of a trial set (format, version, dt_s, joints, kind, units)."""
    meta = _read_meta(Path(folder))
    _check_meta(meta, str(Path(folder) / "meta.toml"))
    return meta


def _check_meta(meta: dict[str, Any], where: str) -> tuple[float, tuple[str, ...], str, int]:
    fmt = _get(meta, "format", where, (str,), f"{FORMAT!r}")
    if fmt != FORMAT:
        raise InvalidParameter(f"{where}: key 'format': expected {FORMAT!r}, got {fmt!r}")
    version = _get(meta, "version", where, (int,), " or ".join(map(str, VERSIONS)))
    if version not in VERSIONS:
        raise InvalidParameter(f"{where}: key 'version': expected {' or '.join(map(str, VERSIONS))} (this reader), "
                               f"got {version!r}")
    dt = float(_get(meta, "dt_s", where, (int, float), "a control period in s"))
    if not (math.isfinite(dt) and 1e-6 <= dt <= 1.0):
        raise InvalidParameter(f"{where}: key 'dt_s': expected a period in [1e-6, 1] s, got {dt!r}")
    joints = _get(meta, "joints", where, (list,), "a list of joint names")
    if not joints or len(joints) > 64 or not all(isinstance(j, str) and re.fullmatch(r"[A-Za-z0-9_\-]+", j)
                                                 for j in joints) or len(set(joints)) != len(joints):
        raise InvalidParameter(f"{where}: key 'joints': expected 1 to 64 distinct names of letters, digits, '_' or "
                               f"'-', got {joints!r}"[:400])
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
    return dt, tuple(joints), kind, version


def _bad_cell(path: Path, column: str, row: int, text: Any, *, bound: str = "a finite number") -> InvalidParameter:
    return InvalidParameter(f"{path}: column {column!r}, row {row}: expected {bound}, got {text!r}")


def _check_values(path: Path, header: Sequence[str], data: FloatArray, cells: Sequence[Sequence[str]] | None) -> None:
    """Every cell finite, |x| <= TRIAL_VALUE_ABS (t_s: <= 1e9 s) and not subnormal; names the first bad one."""
    cap = np.array([1e9 if h == "t_s" else limits.TRIAL_VALUE_ABS for h in header])
    mag = np.abs(data)
    bad = ~np.isfinite(data) | (mag > cap) | ((mag > 0) & (mag < limits.SUBNORMAL))
    if not bad.any():
        return
    i, j = (int(x) for x in np.argwhere(bad)[0])
    text = cells[i][j].strip() if cells is not None else float(data[i, j])
    if not math.isfinite(data[i, j]):
        raise _bad_cell(path, header[j], i + 1, text)
    if mag[i, j] > cap[j]:
        raise _bad_cell(path, header[j], i + 1, text, bound=f"|value| <= {cap[j]:g} (the logs' bound)")
    raise _bad_cell(path, header[j], i + 1, text, bound="0 or a normal number (|x| >= 2.2e-308)")


def _table_csv(path: Path, raw: bytes) -> tuple[list[str], FloatArray]:
    text = _decode(raw, path, "CSV")
    lines = text.count("\n") + (0 if text.endswith("\n") else 1)
    if lines - 1 > limits.TRIAL_SAMPLES[1]:
        raise InvalidParameter(f"{path}: expected at most {limits.TRIAL_SAMPLES[1]} rows of samples (the logs' "
                               f"bound), got {lines - 1}")
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        raise InvalidParameter(f"{path}: expected a header row, got an empty file")
    header = [h.strip() for h in rows[0]]
    body = rows[1:]
    try:
        data = np.array(body, dtype=np.float64).reshape(len(body), len(header))
    except ValueError:                                  # a ragged row or a text cell: find and name it
        data = np.empty((len(body), len(header)))
        for i, row in enumerate(body, start=1):
            if len(row) != len(header):
                raise InvalidParameter(f"{path}: row {i}: expected {len(header)} columns as in the header, "
                                       f"got {len(row)}") from None
            for j, cell in enumerate(row):
                try:
                    data[i - 1, j] = float(cell)
                except ValueError:
                    raise _bad_cell(path, header[j], i, cell.strip()) from None
    _check_values(path, header, data, body)
    return header, data


def _table_parquet(path: Path, raw: bytes, n_columns: int) -> tuple[list[str], FloatArray]:
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ModuleNotFoundError:
        raise InvalidParameter(f"{path}: expected CSV (reading .parquet needs pyarrow: pip install 'ctilc[parquet]'),"
                               f" got a parquet file") from None
    try:
        pf = pq.ParquetFile(pa.BufferReader(raw))
        rows, cols = pf.metadata.num_rows, pf.metadata.num_columns
        if rows > limits.TRIAL_SAMPLES[1] or cols > n_columns:
            raise InvalidParameter(f"{path}: expected at most {limits.TRIAL_SAMPLES[1]} rows and {n_columns} "
                                   f"columns (the logs' bound), got {rows} x {cols}")
        table = pf.read()
        header = list(table.column_names)
        data = np.column_stack([np.asarray(table.column(c).to_numpy(), dtype=np.float64) for c in header])
    except InvalidParameter:
        raise
    except Exception as exc:                          # noqa: BLE001 - a torn or foreign file: name it
        raise InvalidParameter(f"{path}: expected a parquet table of numeric columns, got "
                               f"{type(exc).__name__}: {' '.join(str(exc).split())[:160]}") from None
    _check_values(path, header, data, None)
    return header, data


def _max_file_bytes(n_columns: int) -> int:
    return 4096 + limits.TRIAL_SAMPLES[1] * n_columns * _BYTES_PER_CELL


def read_trial_csv(path: str | Path, *, joints: Sequence[str], kind: str, dt_s: float, index: int = 0) -> Trial:
    """Read and check one trial file (CSV or parquet) against its set's meta."""
    path = Path(path)
    n_columns = 1 + 4 * len(joints)
    raw = read_regular(path, what="--trials", max_bytes=_max_file_bytes(n_columns))
    header, data = _table_parquet(path, raw, n_columns) if path.suffix == ".parquet" else _table_csv(path, raw)
    dup = sorted({h for h in header if header.count(h) > 1})
    if dup:
        raise InvalidParameter(f"{path}: column {dup[0]!r}: expected once in the header, got {header.count(dup[0])}")
    need = ["t_s"] + [f"{p}.{j}" for p in ("q_d", "q") + (("v",) if kind != "none" else ()) for j in joints]
    for col in need:
        if col not in header:
            raise InvalidParameter(f"{path}: column {col!r}: expected in the header (trial-log format), "
                                   f"got {header!r}"[:400])
    allowed = set(need) | {f"tau.{j}" for j in joints} | ({f"v.{j}" for j in joints} if kind == "none" else set())
    extra = [h for h in header if h not in allowed]
    if extra:
        raise InvalidParameter(f"{path}: column {extra[0]!r}: expected one of t_s, q_d.<joint>, q.<joint>, v.<joint>, "
                               f"tau.<joint> for the joints {list(joints)}, got an unknown column"[:400])
    if data.shape[0] < limits.TRIAL_SAMPLES[0]:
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


_TRIAL_NAME = re.compile(r"trial_(\d{3,})\.(csv|parquet)")


def trial_files(folder: str | Path) -> list[Path]:
    """The set's trial files in trial order (numeric: ``trial_1000`` after ``trial_999``), checked for gaps."""
    folder = Path(folder)
    numbered: dict[int, Path] = {}
    for p in folder.iterdir():
        m = _TRIAL_NAME.fullmatch(p.name)
        if m is None:
            continue
        k = int(m.group(1))
        if k in numbered:
            raise InvalidParameter(f"{folder}: expected one file per trial, got {numbered[k].name} and {p.name} for "
                                   f"trial {k}")
        numbered[k] = p
        if len(numbered) > limits.TRIAL_FILES:
            raise InvalidParameter(f"{folder}: expected at most {limits.TRIAL_FILES} trial files (the logs' bound), "
                                   f"got more")
    files = [numbered[k] for k in sorted(numbered)]
    for k, p in enumerate(files):
        if int(_TRIAL_NAME.fullmatch(p.name).group(1)) != k:
            raise InvalidParameter(f"{folder}: expected trial files trial_000 ... numbered without gaps, got "
                                   f"{p.name} where trial_{k:03d} belongs")
    return files


def _check_sizes(folder: Path, files: Sequence[Path], n_columns: int) -> None:
    """File types and sizes of the whole set before any is parsed (a FIFO, a link to /dev/zero, 100 GB of logs)."""
    total = 0
    for p in files:
        total += check_regular(p, what="--trials", max_bytes=_max_file_bytes(n_columns)).st_size
    cap = limits.TRIAL_SET_SAMPLES * n_columns * _BYTES_PER_CELL
    if total > cap:
        raise InvalidParameter(f"--trials: expected trial files of at most {cap} bytes together (the logs' bound of "
                               f"{limits.TRIAL_SET_SAMPLES} samples), got {total} bytes in {str(folder)!r}")


def _read_trials(folder: Path, files: Sequence[Path], joints: tuple[str, ...], kind: str,
                 dt: float) -> tuple[Trial, ...]:
    trials: list[Trial] = []
    for k, p in enumerate(files):
        tr = read_trial_csv(p, joints=joints, kind=kind, dt_s=dt, index=k)
        if trials and tr.t_s.size != trials[0].t_s.size:
            raise InvalidParameter(f"{tr.path}: expected {trials[0].t_s.size} rows as in {trials[0].path.name} (every "
                                   f"trial has the same length), got {tr.t_s.size}")
        if not trials and tr.t_s.size * len(files) > limits.TRIAL_SET_SAMPLES:
            raise InvalidParameter(f"--trials: expected at most {limits.TRIAL_SET_SAMPLES} samples over all trials "
                                   f"(the logs' bound), got {len(files)} trials of {tr.t_s.size} in {str(folder)!r}")
        trials.append(tr)
    return tuple(trials)


def _coupling(meta: Mapping[str, Any], where: str, n: int) -> FloatArray | None:
    """``plant.coupling_M_inv_M0``: a finite n x n matrix whose diagonal gives inertia ratios in the stated range."""
    if "coupling_M_inv_M0" not in meta.get("plant", {}):
        return None
    key = f"{where}: key 'plant.coupling_M_inv_M0'"
    raw = meta["plant"]["coupling_M_inv_M0"]
    try:
        coupling = np.asarray(raw, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidParameter(f"{key}: expected a {n} x {n} matrix of numbers, got {str(raw)[:80]}") from None
    if coupling.shape != (n, n) or not np.all(np.isfinite(coupling)):
        raise InvalidParameter(f"{key}: expected a finite {n} x {n} matrix, got shape {coupling.shape}")
    mag = np.abs(coupling)
    if np.any((mag > 0) & (mag < limits.SUBNORMAL)) or np.any(mag > limits.INERTIA_RATIO[1]):
        i, j = np.argwhere((mag > 0) & ((mag < limits.SUBNORMAL) | (mag > limits.INERTIA_RATIO[1])))[0]
        raise InvalidParameter(f"{key}: expected 0 or normal entries of magnitude <= {limits.INERTIA_RATIO[1]:g}, "
                               f"got {coupling[i, j]!r} at [{i}][{j}]")
    lo, hi = limits.INERTIA_RATIO
    diag = np.diag(coupling)
    bad = np.flatnonzero(~((diag >= 1.0 / hi) & (diag <= 1.0 / lo)))
    if bad.size:
        i = int(bad[0])
        raise InvalidParameter(f"{key}: expected diagonal entries in [{1 / hi:g}, {1 / lo:g}] (inertia ratios "
                               f"1 / (M^-1 M0)_ii in [{lo:g}, {hi:g}]), got {diag[i]!r} at [{i}][{i}]")
    return coupling


def _notes(folder: Path, version: int, recorded: Mapping[str, Any], kind: str) -> tuple[str, ...]:
    if version < 2:
        return (f"{folder / 'meta.toml'} is trial-log format v1: the law, controller and robot it ran are not "
                f"recorded; the configuration's are assumed",)
    if kind != "none" and "ilc.law" not in recorded:
        return (f"{folder / 'meta.toml'} records no learning law (e.g. imported from a bag); the configuration's "
                f"is assumed",)
    return ()


def read_trial_set(folder: str | Path, *, min_trials: int = 1) -> TrialSet:
    """Read a trial set (format v1 or v2) and check everything; raises InvalidParameter naming file, column, row."""
    folder = Path(folder)
    meta = _read_meta(folder)
    where = str(folder / "meta.toml")
    dt, joints, kind, version = _check_meta(meta, where)
    files = trial_files(folder)
    if len(files) < min_trials:
        raise InvalidParameter(f"--trials: expected at least {min_trials} trial files trial_000.csv ... in "
                               f"{str(folder)!r}, got {len(files)}")
    _check_sizes(folder, files, 1 + 4 * len(joints))
    trials = _read_trials(folder, files, joints, kind, dt)
    ilc = meta.get("ilc", {})
    config = None
    if "config" in ilc:
        config = folder / _get(meta, "ilc.config", where, (str,), "a file name relative to the folder")
        if not config.is_file():
            raise InvalidParameter(f"{where}: key 'ilc.config': expected an existing file, got {str(config)!r}")
    coupling = _coupling(meta, where, len(joints))
    tr_meta = meta.get("trials", {})
    noise = tr_meta.get("noise", True)
    if not isinstance(noise, bool):
        raise InvalidParameter(f"{where}: key 'trials.noise': expected true or false, got {noise!r}")
    related_raw = meta.get("related", {})
    if not isinstance(related_raw, Mapping) or not all(isinstance(v, str) for v in related_raw.values()):
        raise InvalidParameter(f"{where}: key 'related': expected a table of folder names, got {related_raw!r}"[:300])
    related = {k: (folder / v).resolve() for k, v in related_raw.items()}
    return TrialSet(folder, dt, joints, kind, noise, str(tr_meta.get("name") or folder.name), config, coupling,
                    related, trials, meta, version, _notes(folder, version, recorded_of(meta), kind))
