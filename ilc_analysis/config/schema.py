"""Configuration: TOML files with a schema, the paper's setup as default.

A schema maps ``section -> key -> Field``.  :func:`load_config` reads the
embedded default (``ilc_analysis/data/paper.toml``), overlays an optional
user file and ``--set SECTION.KEY=VALUE`` overrides, and validates every
value.  Unknown sections or keys, wrong lengths and invalid values raise
:class:`~ilc_analysis.exceptions.ConfigError` naming the key.  A scalar
given for a per-joint key applies to all joints.

The analysis schema is :data:`ANALYSIS_SCHEMA`; the runtime extends it
with its own sections by passing a merged schema (``ilc_analysis`` knows
nothing of the runtime).
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from ilc_analysis import limits
from ilc_analysis.exceptions import ConfigError
from ilc_analysis.dob.sampled_loop import MAX_DELAY_SAMPLES
from ilc_analysis.arguments import is_subnormal

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["Field", "ANALYSIS_SCHEMA", "check_positive", "check_nonneg", "check_at_least_one", "check_range",
           "check_above", "Config", "load_config",
           "parse_override", "N_JOINTS", "default_toml", "read_toml", "MAX_FILE_BYTES"]

N_JOINTS = 6


@dataclass(frozen=True)
class Field:
    """One configuration key.

    Attributes
    ----------
    kind : {"float", "int", "bool", "str"}
        Element type.
    per_joint : bool
        A list of ``N_JOINTS`` values (a scalar is broadcast).
    check : callable or None
        ``check(value) -> str | None``: an error description or None.
    choices : tuple or None
        Allowed values for strings.
    doc : str
        What the key means, with its unit.
    or_choices : tuple or None
        For a per-joint or vector key: words accepted instead of the list
        (e.g. ``"file"``: take the value from the robot's model file).
    vector : bool
        A list of any length >= 1 (not per joint), e.g. shared frequencies.
    """

    kind: str
    per_joint: bool = False
    check: Callable[[Any], str | None] | None = None
    choices: tuple[str, ...] | None = None
    doc: str = ""
    or_choices: tuple[str, ...] | None = None
    vector: bool = False
    #: May be absent (then the code's default applies and the configuration echo is unchanged).
    optional: bool = False


def check_positive(v: Any) -> str | None:
    return None if v > 0 else "a value > 0"


def check_nonneg(v: Any) -> str | None:
    return None if v >= 0 else "a value >= 0"


def check_at_least_one(v: Any) -> str | None:
    return None if v >= 1 else "an integer >= 1"


def check_range(low: float, high: float, unit: str = "") -> Callable[[Any], str | None]:
    """A check accepting ``low <= v <= high`` (a stated bound, see :mod:`ilc_analysis.limits`)."""
    u = f" {unit}" if unit else ""

    def check(v: Any) -> str | None:
        return None if low <= v <= high else f"a value in [{low:g}, {high:g}]{u}"
    return check


def check_nonzero_range(low: float, high: float) -> Callable[[Any], str | None]:
    """A check accepting ``low <= v <= high``, ``v != 0`` (a learning gain of 0 learns nothing)."""
    def check(v: Any) -> str | None:
        return None if low <= v <= high and v != 0 else f"a non-zero value in [{low:g}, {high:g}]"
    return check


def check_above(low: float, high: float, unit: str = "") -> Callable[[Any], str | None]:
    """A check accepting ``low < v <= high``."""
    u = f" {unit}" if unit else ""

    def check(v: Any) -> str | None:
        return None if low < v <= high else f"a value in ({low:g}, {high:g}]{u}"
    return check


ANALYSIS_SCHEMA: dict[str, dict[str, Field]] = {
    "sampling": {"T_s": Field("float", check=check_range(*limits.T_S, "s"), doc="sampling period (s)")},
    "pd": {"kp": Field("float", True, check_range(*limits.KP), doc="proportional gains (1/s^2)"),
           "kd": Field("float", True, check_range(*limits.KD), doc="derivative gains (1/s)")},
    "dob": {"enabled": Field("bool", doc="DOB in the loop"),
            "order": Field("int", check=check_range(*limits.FILTER_ORDER), doc="Butterworth order of Q_DOB"),
            "cutoff_hz": Field("float", True, check_positive, doc="Q_DOB cutoff per joint (Hz)"),
            "method": Field("str", choices=("tustin", "zoh"), doc="discretization of the DOB filters")},
    "ilc": {"type": Field("str", choices=("control", "command"), doc="ILC type analysed by default"),
            "robust_order": Field("int", check=check_range(*limits.FILTER_ORDER),
                                  doc="Butterworth order of the robust filter Q"),
            "robust_cutoff_hz": Field("float", True, check_positive, doc="robust filter cutoff per joint (Hz)"),
            "zero_phase": Field("bool", doc="forward-backward (zero-phase) robust filter"),
            "learning": Field("str", choices=("derived", "printed"),
                              doc="learning law: derived (sign-corrected, L = (zP)^-1) or as printed"),
            # Optional keys (absent from the paper's defaults, so its reports are unchanged): see ilc_analysis.ilc.laws.
            "law": Field("str", choices=("inversion", "p", "pd", "lti", "norm-optimal", "norm_optimal", "gradient"),
                         doc="learning law: plant inversion (the paper), P-type, PD-type, any LTI L, norm-optimal "
                             "or gradient (ilc_analysis.ilc.laws)", optional=True),
            "gain": Field("float", True, check_nonzero_range(*limits.ILC_GAIN), doc="P/PD-type gain gamma_p per joint (lti: a factor on L, default 1)", optional=True),
            "gain_d": Field("float", True, check_range(*limits.ILC_GAIN), doc="PD-type gain gamma_d per joint", optional=True),
            "gain_command": Field("float", True, check_nonzero_range(*limits.ILC_GAIN), optional=True,
                                  doc="command-based P/PD-type gain per joint (default ilc.gain)"),
            "gain_d_command": Field("float", True, check_range(*limits.ILC_GAIN), optional=True,
                                    doc="command-based PD-type gain gamma_d per joint (default ilc.gain_d)"),
            "l_num": Field("float", check=check_range(*limits.ILC_GAIN), vector=True, optional=True,
                           doc="lti law: numerator of L's causal part, descending powers of z (every joint)"),
            "l_den": Field("float", check=check_range(*limits.ILC_GAIN), vector=True, optional=True,
                           doc="lti law: denominator of L's causal part, descending powers of z (every joint)"),
            "l_num_command": Field("float", check=check_range(*limits.ILC_GAIN), vector=True, optional=True,
                                   doc="lti law, command-based: numerator (default ilc.l_num)"),
            "l_den_command": Field("float", check=check_range(*limits.ILC_GAIN), vector=True, optional=True,
                                   doc="lti law, command-based: denominator (default ilc.l_den)"),
            "beta": Field("float", True, check_above(0.0, limits.ILC_GAIN[1]), optional=True,
                          doc="gradient law: step size beta > 0 per joint"),
            "beta_command": Field("float", True, check_above(0.0, limits.ILC_GAIN[1]), optional=True,
                                  doc="gradient law, command-based: step size per joint (default ilc.beta)"),
            **{f"{w}{suffix}": Field("float", True, (check_range(0.0, limits.ILC_GAIN[1]) if w == "w_v" else
                                                     check_above(0.0, limits.ILC_GAIN[1])), optional=True,
                                     doc=f"norm-optimal law{', command-based' if suffix else ''}: weight {w} per "
                                         f"joint ({'default ilc.' + w if suffix else what})")
               for w, what in (("w_e", "of the predicted error, default 1"), ("w_dv", "of the input change, required"),
                               ("w_v", "of the input, default 0")) for suffix in ("", "_command")},
            "advance": Field("int", check=check_range(*limits.ILC_ADVANCE),
                             doc="advance m of L (samples; default: the nominal plant's relative degree)", optional=True)},
    "plant": {"delay_samples": Field("int", check=lambda v: None if 0 <= v <= MAX_DELAY_SAMPLES else
                                     f"an integer in [0, {MAX_DELAY_SAMPLES}]",
                                     doc="computation delay (samples)"),
              "inertia_ratio": Field("float", True, check_range(*limits.INERTIA_RATIO),
                                     doc="alpha = M_true / M_nominal per joint")},
}


def default_toml() -> str:
    """Text of the embedded default configuration (the paper's setup)."""
    return resources.files("ilc_analysis").joinpath("data/paper.toml").read_text(encoding="utf-8")


def _coerce(where: str, field: Field, value: Any) -> Any:
    kinds = {"float": (int, float), "int": (int,), "bool": (bool,), "str": (str,)}
    ok = kinds[field.kind]
    if isinstance(value, str) and len(value) > 200:
        raise ConfigError(f"{where}: expected a {field.kind}, got a string of {len(value)} characters")
    if isinstance(value, bool) and field.kind != "bool" or not isinstance(value, ok):
        article = "an" if field.kind == "int" else "a"
        raise ConfigError(f"{where}: expected {article} {field.kind}, got {type(value).__name__} {value!r}")
    if field.kind == "float":
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(f"{where}: expected a finite number, got {value}")
        if is_subnormal(value):
            raise ConfigError(f"{where}: expected 0 or a normal number (|x| >= {sys.float_info.min:.3g}), "
                              f"got the subnormal {value:g}")
    if field.choices is not None and value not in field.choices:
        raise ConfigError(f"{where}: expected one of {list(field.choices)}, got {value!r}")
    if field.check is not None:
        problem = field.check(value)
        if problem:
            raise ConfigError(f"{where}: expected {problem}, got {value!r}")
    return value


def _validate_value(section: str, key: str, field: Field, value: Any, n_joints: int = N_JOINTS,
                    arm: str = "") -> Any:
    where = f"{section}.{key}"
    if field.or_choices is not None and isinstance(value, str):
        if value in field.or_choices:
            return value
        things = "names" if field.kind == "str" else "numbers"
        raise ConfigError(f"{where}: expected one of {list(field.or_choices)} or a list of {things}, got {value!r}")
    if field.vector:
        values = value if isinstance(value, list) else [value]
        if not 1 <= len(values) <= 64:
            raise ConfigError(f"{where}: expected a list of 1 to 64 values, got {len(values)}")
        return tuple(_coerce(f"{where}[{i}]", field, v) for i, v in enumerate(values))
    if not field.per_joint:
        if isinstance(value, list):
            raise ConfigError(f"{where}: expected a single {field.kind}, got a list")
        return _coerce(where, field, value)
    values = value if isinstance(value, list) else [value] * n_joints
    if len(values) != n_joints:
        of = f" of {arm}" if arm else ""
        raise ConfigError(f"{where}: expected {n_joints} values (one per joint{of}) or one scalar, "
                          f"got {len(values)}")
    return tuple(_coerce(f"{where}[{i}]", field, v) for i, v in enumerate(values))


@dataclass(frozen=True)
class Config:
    """A validated configuration: ``values[section][key]``.

    Per-joint values are tuples of length ``n_joints`` (6 for the paper's RA605).
    """

    values: Mapping[str, Mapping[str, Any]]
    source: str = "paper default"
    #: Dotted keys given by the user's file or ``--set`` (not by the defaults).
    explicit: frozenset[str] = frozenset()
    #: Number of joints every per-joint key has.
    n_joints: int = N_JOINTS

    def __getitem__(self, section: str) -> Mapping[str, Any]:
        return self.values[section]

    def get(self, dotted: str) -> Any:
        """``config.get("pd.kp")``."""
        section, key = dotted.split(".", 1)
        return self.values[section][key]

    def joint(self, dotted: str, joint: int) -> Any:
        """Value of a per-joint key for 0-based ``joint``."""
        return self.get(dotted)[joint]

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """JSON-ready nested dict (tuples as lists)."""
        return {s: {k: list(v) if isinstance(v, tuple) else v for k, v in kv.items()} for s, kv in self.values.items()}


def _merge(schema: Mapping[str, Mapping[str, Field]], base: dict[str, dict[str, Any]],
           layer: Mapping[str, Any], origin: str, n_joints: int = N_JOINTS, arm: str = "") -> None:
    for section, content in layer.items():
        if section not in schema:
            raise ConfigError(f"{section}: unknown section in {origin}; expected one of {sorted(schema)}")
        if not isinstance(content, Mapping):
            raise ConfigError(f"{section}: expected a table in {origin}, got {type(content).__name__}")
        for key, value in content.items():
            if key not in schema[section]:
                raise ConfigError(f"{section}.{key}: unknown key in {origin}; expected one of "
                                  f"{sorted(schema[section])}")
            base.setdefault(section, {})[key] = _validate_value(section, key, schema[section][key], value,
                                                                n_joints, arm)


def parse_override(text: str) -> tuple[str, str, Any]:
    """Parse ``SECTION.KEY=VALUE`` (VALUE in TOML syntax; bare words are strings)."""
    if "=" not in text or "." not in text.split("=", 1)[0]:
        raise ConfigError(f"--set: expected SECTION.KEY=VALUE, got {text!r}")
    lhs, rhs = text.split("=", 1)
    section, key = lhs.strip().split(".", 1)
    try:
        value = tomllib.loads(f"v = {rhs.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = rhs.strip()
    return section.strip(), key.strip(), value


#: Largest configuration or spec file read (bytes); a real one is a few kB.
MAX_FILE_BYTES = 1_000_000


def _read_regular(p: Path, flag: str) -> bytes:
    """At most MAX_FILE_BYTES + 1 bytes of a regular file (a FIFO would block ``open``, a device never end)."""
    import errno
    import os
    import stat

    try:
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except FileNotFoundError:
        raise ConfigError(f"{flag}: expected an existing TOML file, got {str(p)!r}") from None
    except IsADirectoryError:
        raise ConfigError(f"{flag}: expected a TOML file, got the directory {str(p)!r}") from None
    except OSError as exc:
        what = "a FIFO" if exc.errno == errno.ENXIO else exc.strerror
        raise ConfigError(f"{flag}: expected a readable TOML file, got {str(p)!r} ({what})") from None
    try:
        mode = os.fstat(fd).st_mode
        if stat.S_ISDIR(mode):
            raise ConfigError(f"{flag}: expected a TOML file, got the directory {str(p)!r}")
        if not stat.S_ISREG(mode):
            raise ConfigError(f"{flag}: expected a regular TOML file, got a "
                              f"{'FIFO' if stat.S_ISFIFO(mode) else 'device or special file'} {str(p)!r}")
        with os.fdopen(os.dup(fd), "rb") as fh:
            return fh.read(MAX_FILE_BYTES + 1)
    finally:
        os.close(fd)


def read_toml(path: str | Path, *, flag: str) -> dict[str, Any]:
    """Parse the TOML file ``path`` given by ``flag``, refusing anything but a small UTF-8 TOML text.

    Raises
    ------
    ConfigError
        One line naming ``flag`` and the path: missing, a directory, larger
        than :data:`MAX_FILE_BYTES`, not UTF-8, or invalid TOML.
    """
    p = Path(path)
    if str(path) == "":
        raise ConfigError(f"{flag}: expected a TOML file, got the empty path ''")
    raw = _read_regular(p, flag)
    if len(raw) > MAX_FILE_BYTES:
        raise ConfigError(f"{flag}: expected a TOML file of at most {MAX_FILE_BYTES} bytes, got a larger one "
                          f"{str(p)!r}")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise ConfigError(f"{flag}: expected a UTF-8 text file, got undecodable bytes in {str(p)!r}") from None
    text = text.removeprefix("\ufeff")              # a UTF-8 byte-order mark (editors on Windows) is not TOML
    if "\x00" in text:
        raise ConfigError(f"{flag}: expected a text file, got NUL bytes in {str(p)!r}")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        detail = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ConfigError(f"{flag}: expected valid TOML in {str(p)!r}, got: {detail}") from None


def load_config(path: str | Path | None = None, overrides: Sequence[str] = (), *,
                schema: Mapping[str, Mapping[str, Field]] | None = None,
                defaults: Sequence[str | Mapping[str, Any]] | None = None, n_joints: int = N_JOINTS,
                arm: str = "") -> Config:
    """Load the default configuration, a user file and overrides.

    Parameters
    ----------
    path : str or Path, optional
        A TOML file; its keys replace the defaults.
    overrides : sequence of str
        ``SECTION.KEY=VALUE`` strings applied last.
    schema : mapping, keyword-only, optional
        Allowed sections and keys (default :data:`ANALYSIS_SCHEMA`, the analysis keys).
    defaults : sequence of str or mapping, keyword-only
        TOML texts (or parsed tables) of the defaults (default: the embedded paper setup).
    n_joints : int, keyword-only
        Length of every per-joint list (6: the paper's arm).
    arm : str, keyword-only
        Name of the arm, for error messages.
    """
    schema = ANALYSIS_SCHEMA if schema is None else schema
    values: dict[str, dict[str, Any]] = {}
    for layer_ in (defaults if defaults is not None else [default_toml()]):
        _merge(schema, values, tomllib.loads(layer_) if isinstance(layer_, str) else layer_, "defaults",
               n_joints, arm)
    source = "paper default"
    if path is not None:
        p = Path(path)
        layer = read_toml(p, flag="--config")
        _merge(schema, values, layer, str(p), n_joints, arm)
        source = str(p)
        explicit = {f"{sec}.{k}" for sec, kv in layer.items() if isinstance(kv, Mapping) for k in kv}
    else:
        explicit = set()
    for text in overrides:
        section, key, value = parse_override(text)
        _merge(schema, values, {section: {key: value}}, "--set", n_joints, arm)
        explicit.add(f"{section}.{key}")
    missing = [f"{s}.{k}" for s, fields in schema.items() for k, f in fields.items()
               if k not in values.get(s, {}) and not f.optional]
    if missing:
        raise ConfigError(f"{missing[0]}: missing from the configuration (no default)")
    _check_nyquist(values)
    return Config({s: dict(kv) for s, kv in values.items()}, source, frozenset(explicit), n_joints)


def _check_nyquist(values: Mapping[str, Mapping[str, Any]]) -> None:
    """Every per-joint cutoff below the Nyquist frequency of sampling.T_s."""
    t = values.get("sampling", {}).get("T_s")
    if t is None:
        return
    nyq = 0.5 / t
    low = limits.MIN_CUTOFF_T / t
    for key in ("dob.cutoff_hz", "ilc.robust_cutoff_hz"):
        section, name = key.split(".")
        for i, f in enumerate(values.get(section, {}).get(name, ())):
            if not f < nyq:
                raise ConfigError(f"{key}[{i}]: expected below the Nyquist frequency {nyq:g} Hz of sampling.T_s, "
                                  f"got {f:g}")
            if f < low:        # wc T below 2 pi 1e-6: the filter poles are indistinguishable from z = 1
                raise ConfigError(f"{key}[{i}]: expected at least {limits.MIN_CUTOFF_T:g} / sampling.T_s = "
                                  f"{low:g} Hz, got {f:g}")
