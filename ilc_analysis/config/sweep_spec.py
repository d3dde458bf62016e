"""Sweep specifications: which knobs vary, over which values, from which defaults.

A spec is a TOML file with one ``[sweep]`` table::

    [sweep]
    kind = "grid"                 # or "random"
    joint = 1                     # defaults of the paper's joint 1..6 (default 1)
    seed = 0                      # random: seed of the draws (default 0)
    samples = 1000                # random: number of points (required)
    log = ["kp", "T_s"]           # random: float keys drawn log-uniformly
    shrink = true                 # shrink failing points (default true)
    max_counterexamples = 8       # at most this many distinct failures are shrunk
    maps = [["zeta", "wn_T"]]     # region maps to draw (default: pairs of swept keys, at most 6)

    [sweep.grid]                  # kind = "grid": the Cartesian product, last key fastest
    zeta = [0.5, 0.7, 1.0]                          # a list of values
    wn_T = {min = 1e-3, max = 1.0, n = 13, log = true}   # or a generated range
    T_s = 1e-3                                      # a scalar: one value

    [sweep.ranges]                # kind = "random"
    kp = [1e-2, 1e7]              # numbers: [min, max] (integers: inclusive)
    zero_phase = [true, false]    # bools and strings: the choices

Knobs (:data:`KNOBS`) and their meaning
---------------------------------------
Every knob not swept keeps the paper's value for the chosen joint
(:func:`paper_defaults`, read from ``ilc_analysis/data/paper.toml``).  The
gains are resolved as

* ``kp`` (1/s^2) if swept; else ``kp = (wn_T / T_s)^2`` if ``wn_T`` is
  swept; else the joint's kp (so sweeping ``T_s`` alone keeps the physical
  gains and changes wn_T).  ``kp`` and ``wn_T`` cannot both be swept;
* ``kd = 2 zeta sqrt(kp)`` always, with ``zeta`` the swept value or the
  joint's damping ratio (1 for the paper: critically damped).

The other knobs map one to one onto :class:`~ilc_analysis.verdicts.operating_point.PointParams`:
``T_s`` (s), ``dob_order``, ``dob_cutoff_hz`` (Hz), ``robust_order``,
``robust_cutoff_hz`` (Hz), ``zero_phase``, ``delay_samples``,
``inertia_ratio`` (alpha = M_true / M_nominal) and ``ilc_type``.

Random draws use one independent stream per knob,
``numpy.random.default_rng([seed, knob index])``, so adding a knob to a
spec does not change the values drawn for the others.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ilc_analysis import limits
from ilc_analysis.config.schema import load_config, read_toml
from ilc_analysis.dob.sampled_loop import MAX_DELAY_SAMPLES
from ilc_analysis.exceptions import ConfigError, InvalidParameter
from ilc_analysis.verdicts.operating_point import ILC_TYPES, PointParams

__all__ = ["Knob", "KNOBS", "MAX_POINTS", "Defaults", "paper_defaults", "config_defaults", "resolve", "SweepSpec", "parse_spec",
           "load_spec"]

#: Largest number of points a spec may describe (about 10 min at the benchmarked 1e4 points per minute).
MAX_POINTS = limits.MAX_SWEEP_POINTS


@dataclass(frozen=True)
class Knob:
    """One sweepable key.

    Attributes
    ----------
    kind : {"float", "int", "bool", "str"}
    low, high : float
        Allowed closed range for numbers (``low`` exclusive for floats: > 0).
    choices : tuple
        Allowed values for bools and strings.
    doc : str
        Meaning and unit.
    """

    kind: str
    low: float = 0.0
    high: float = math.inf
    choices: tuple = ()
    doc: str = ""

    @property
    def numeric(self) -> bool:
        """Float or int."""
        return self.kind in ("float", "int")


KNOBS: dict[str, Knob] = {
    "kp": Knob("float", *limits.KP, doc="proportional gain (1/s^2)"),
    "zeta": Knob("float", 1e-3, 1e3, doc="damping ratio; kd = 2 zeta sqrt(kp)"),
    "wn_T": Knob("float", 1e-6, 100.0, doc="normalized natural frequency sqrt(kp) T_s; sets kp = (wn_T / T_s)^2"),
    "T_s": Knob("float", *limits.T_S, doc="sampling period (s)"),
    "dob_cutoff_hz": Knob("float", 0.0, 0.5 / limits.T_S[0], doc="Q_DOB cutoff (Hz)"),
    "dob_order": Knob("int", *limits.FILTER_ORDER, doc="Butterworth order of Q_DOB"),
    "robust_cutoff_hz": Knob("float", 0.0, 0.5 / limits.T_S[0], doc="cutoff of the ILC robust filter (Hz)"),
    "robust_order": Knob("int", *limits.FILTER_ORDER, doc="Butterworth order of the ILC robust filter"),
    "zero_phase": Knob("bool", choices=(False, True), doc="forward-backward robust filter"),
    "delay_samples": Knob("int", 0, MAX_DELAY_SAMPLES, doc="computation delay (samples)"),
    "inertia_ratio": Knob("float", *limits.INERTIA_RATIO, doc="alpha = M_true / M_nominal"),
    "ilc_type": Knob("str", choices=ILC_TYPES, doc="ILC input: control (u_ILC) or command (r)"),
}
_SWEEP_KEYS = ("kind", "joint", "seed", "samples", "log", "shrink", "max_counterexamples", "maps", "grid",
               "ranges")


@dataclass(frozen=True)
class Defaults:
    """The values of every knob when it is not swept (one joint of the paper's setup).

    Attributes
    ----------
    joint : int
        1-based joint index.
    values : mapping
        ``{knob: value}`` for every knob except ``wn_T`` (derived:
        sqrt(kp) T_s), plus ``dob_method`` and ``learning``.
    """

    joint: int
    values: Mapping[str, Any]

    def knob(self, name: str) -> Any:
        """Default value of knob ``name`` (``wn_T`` from kp and T_s)."""
        if name == "wn_T":
            return math.sqrt(self.values["kp"]) * self.values["T_s"]
        return self.values[name]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"joint": self.joint, **dict(self.values), "wn_T": self.knob("wn_T")}


def paper_defaults(joint: int = 1) -> Defaults:
    """Defaults of the paper's joint ``joint`` (1..6) from the embedded configuration."""
    return config_defaults(load_config(), joint)


def config_defaults(cfg: Any, joint: int = 1) -> Defaults:
    """Defaults of joint ``joint`` (1-based) of any configuration (e.g. another arm's, ``--robot``)."""
    n = len(cfg.get("pd.kp"))
    if not 1 <= joint <= n:
        raise InvalidParameter(f"sweep.joint: expected 1..{n} (the arm's joints), got {joint}")
    j = joint - 1
    kp, kd = cfg.joint("pd.kp", j), cfg.joint("pd.kd", j)
    values = {"kp": kp, "zeta": kd / (2.0 * math.sqrt(kp)), "T_s": cfg.get("sampling.T_s"),
              "dob_cutoff_hz": cfg.joint("dob.cutoff_hz", j), "dob_order": cfg.get("dob.order"),
              "robust_cutoff_hz": cfg.joint("ilc.robust_cutoff_hz", j), "robust_order": cfg.get("ilc.robust_order"),
              "zero_phase": cfg.get("ilc.zero_phase"), "delay_samples": cfg.get("plant.delay_samples"),
              "inertia_ratio": cfg.joint("plant.inertia_ratio", j), "ilc_type": cfg.get("ilc.type"),
              "dob_method": cfg.get("dob.method"), "learning": cfg.get("ilc.learning")}
    return Defaults(joint=joint, values=values)


def resolve(knobs: Mapping[str, Any], defaults: Defaults) -> PointParams:
    """The operating point of ``knobs`` (swept values) over ``defaults`` (module docstring).

    Examples
    --------
    >>> p = resolve({"wn_T": 0.12, "zeta": 0.5}, paper_defaults(1))
    >>> round(p.kp, 6), round(p.kd, 6), p.dt_s          # (0.12 / 1e-3)^2, 2 * 0.5 * 120
    (14400.0, 120.0, 0.001)
    """
    d = defaults.values
    get = lambda k: knobs[k] if k in knobs else d[k]  # noqa: E731
    t = float(get("T_s"))
    if "kp" in knobs:
        kp = float(knobs["kp"])
    elif "wn_T" in knobs:
        kp = (float(knobs["wn_T"]) / t) ** 2
    else:
        kp = float(d["kp"])
    kd = 2.0 * float(get("zeta")) * math.sqrt(kp)
    return PointParams(kp=kp, kd=kd, dt_s=t, dob_order=get("dob_order"), dob_cutoff_hz=get("dob_cutoff_hz"),
                       robust_order=get("robust_order"), robust_cutoff_hz=get("robust_cutoff_hz"),
                       zero_phase=get("zero_phase"), delay_samples=get("delay_samples"),
                       inertia_ratio=get("inertia_ratio"), ilc_type=get("ilc_type"),
                       dob_method=d["dob_method"], learning=d["learning"])


# ------------------------------------------------------------- validation
def _value(where: str, knob: Knob, value: Any) -> Any:
    """One knob value, validated; raises ConfigError naming ``where``."""
    if knob.kind in ("bool", "str"):
        if value not in knob.choices or (knob.kind == "bool") != isinstance(value, bool):
            raise ConfigError(f"{where}: expected one of {list(knob.choices)}, got {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{where}: expected a number, got {type(value).__name__} {value!r}")
    if knob.kind == "int":
        if not float(value).is_integer():
            raise ConfigError(f"{where}: expected an integer, got {value!r}")
        value = int(value)
        if not knob.low <= value <= knob.high:
            raise ConfigError(f"{where}: expected an integer in [{knob.low:g}, {knob.high:g}], got {value}")
        return value
    value = float(value)
    if not (math.isfinite(value) and value > 0.0):
        raise ConfigError(f"{where}: expected a finite number > 0, got {value!r}")
    if not (knob.low <= value <= knob.high) or value < 2.2250738585072014e-308:   # includes subnormals
        raise ConfigError(f"{where}: expected a value in [{max(knob.low, 2.2250738585072014e-308):g}, "
                          f"{knob.high:g}], got {value!r}")
    return value


def _grid_values(where: str, knob: Knob, raw: Any) -> tuple:
    if isinstance(raw, Mapping):
        return _generated(where, knob, raw)
    values = raw if isinstance(raw, list) else [raw]
    if not values:
        raise ConfigError(f"{where}: expected at least one value, got an empty list")
    out = tuple(_value(f"{where}[{i}]", knob, v) for i, v in enumerate(values))
    if len(set(out)) != len(out):
        raise ConfigError(f"{where}: expected distinct values, got {list(values)!r}")
    return out


def _generated(where: str, knob: Knob, table: Mapping[str, Any]) -> tuple:
    """``{min, max, n, log}`` as a tuple of floats."""
    if knob.kind != "float":
        raise ConfigError(f"{where}: expected a list of values ({{min, max, n}} is for float keys), got a table")
    extra = sorted(set(table) - {"min", "max", "n", "log"})
    if extra or not {"min", "max", "n"} <= set(table):
        raise ConfigError(f"{where}: expected a table with keys min, max, n (and optional log), got {sorted(table)}")
    lo, hi = _value(f"{where}.min", knob, table["min"]), _value(f"{where}.max", knob, table["max"])
    n = table["n"]
    if isinstance(n, bool) or not isinstance(n, int) or n < 2 or n > MAX_POINTS:
        raise ConfigError(f"{where}.n: expected an integer in [2, {MAX_POINTS}], got {n!r}")
    if not lo < hi:
        raise ConfigError(f"{where}: expected min < max, got min = {lo:g}, max = {hi:g}")
    log = table.get("log", False)
    if not isinstance(log, bool):
        raise ConfigError(f"{where}.log: expected a bool, got {log!r}")
    vals = np.geomspace(lo, hi, n) if log else np.linspace(lo, hi, n)
    return tuple(float(v) for v in vals)


def _range(where: str, knob: Knob, raw: Any) -> tuple:
    if not isinstance(raw, list) or not raw:
        raise ConfigError(f"{where}: expected a list ([min, max] or choices), got {raw!r}")
    if knob.numeric:
        if len(raw) != 2:
            raise ConfigError(f"{where}: expected [min, max], got {len(raw)} values")
        lo, hi = _value(f"{where}[0]", knob, raw[0]), _value(f"{where}[1]", knob, raw[1])
        if not lo <= hi:
            raise ConfigError(f"{where}: expected min <= max, got [{lo:g}, {hi:g}]")
        return (lo, hi)
    return tuple(dict.fromkeys(_value(f"{where}[{i}]", knob, v) for i, v in enumerate(raw)))


def _checked_keys(where: str, table: Any) -> dict[str, Any]:
    if not isinstance(table, Mapping) or not table:
        raise ConfigError(f"{where}: expected a non-empty table of knobs, got {table!r}")
    for key in table:
        if key not in KNOBS:
            raise ConfigError(f"{where}.{key}: unknown knob; expected one of {list(KNOBS)}")
    if "kp" in table and "wn_T" in table:
        raise ConfigError(f"{where}.wn_T: cannot be swept together with kp (both set kp)")
    return dict(table)


def _int_option(sweep: Mapping[str, Any], key: str, default: int, low: int, high: int) -> int:
    value = sweep.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ConfigError(f"sweep.{key}: expected an integer in [{low}, {high}], got {value!r}")
    return value


# ------------------------------------------------------------------- spec
@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep specification (module docstring).

    Attributes
    ----------
    kind : {"grid", "random"}
    defaults : Defaults
        Values of the knobs not swept.
    keys : tuple of str
        Swept knobs, in the order of the spec.
    grid : mapping
        ``{knob: tuple of values}`` (grid).
    ranges : mapping
        ``{knob: (min, max)}`` for numbers or ``{knob: choices}`` (random).
    log : frozenset of str
        Float knobs drawn log-uniformly (random).
    seed, samples : int
        Random only (samples = 0 for a grid).
    shrink : bool
        Shrink failing points.
    max_counterexamples : int
        At most this many distinct failures are shrunk.
    maps : tuple of (str, str)
        Region maps to draw (empty: the default choice).
    """

    kind: str
    defaults: Defaults
    keys: tuple[str, ...]
    grid: Mapping[str, tuple] = field(default_factory=dict)
    ranges: Mapping[str, tuple] = field(default_factory=dict)
    log: frozenset[str] = frozenset()
    seed: int = 0
    samples: int = 0
    shrink: bool = True
    max_counterexamples: int = 8
    maps: tuple[tuple[str, str], ...] = ()

    @property
    def n_points(self) -> int:
        """Number of points the spec describes."""
        if self.kind == "random":
            return self.samples
        return math.prod(len(v) for v in self.grid.values())

    def points(self) -> list[dict[str, Any]]:
        """The swept knob values of every point, ``[{knob: value}, ...]`` in sweep order."""
        if self.kind == "grid":
            return [dict(zip(self.keys, combo)) for combo in itertools.product(*(self.grid[k] for k in self.keys))]
        columns = {k: self._draw(k) for k in self.keys}
        return [{k: columns[k][i] for k in self.keys} for i in range(self.samples)]

    def _draw(self, key: str) -> list[Any]:
        knob, spec = KNOBS[key], self.ranges[key]
        rng = np.random.default_rng([self.seed, list(KNOBS).index(key)])
        if not knob.numeric:
            return [spec[i] for i in rng.integers(0, len(spec), self.samples)]
        lo, hi = spec
        if knob.kind == "int":
            return [int(v) for v in rng.integers(lo, hi + 1, self.samples)]
        if key in self.log:
            return [float(v) for v in np.exp(rng.uniform(math.log(lo), math.log(hi), self.samples))]
        return [float(v) for v in rng.uniform(lo, hi, self.samples)]

    def map_pairs(self) -> tuple[tuple[str, str], ...]:
        """Axes of the region maps: ``maps`` or every pair of swept keys (at most 6)."""
        if self.maps:
            return self.maps
        varied = [k for k in self.keys if self.kind == "random" or len(self.grid[k]) > 1]
        return tuple(itertools.combinations(varied, 2))[:6]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (the spec as understood, defaults included)."""
        out: dict[str, Any] = {"kind": self.kind, "joint": self.defaults.joint, "keys": list(self.keys),
                               "n_points": self.n_points, "shrink": self.shrink,
                               "max_counterexamples": self.max_counterexamples,
                               "maps": [list(p) for p in self.map_pairs()], "defaults": self.defaults.to_dict()}
        if self.kind == "grid":
            out["grid"] = {k: list(v) for k, v in self.grid.items()}
        else:
            out.update(seed=self.seed, samples=self.samples, log=sorted(self.log),
                       ranges={k: list(v) for k, v in self.ranges.items()})
        return out


def _parse_maps(raw: Any, keys: tuple[str, ...]) -> tuple[tuple[str, str], ...]:
    if not isinstance(raw, list) or not all(isinstance(p, list) and len(p) == 2 for p in raw):
        raise ConfigError(f"sweep.maps: expected a list of [x, y] key pairs, got {raw!r}")
    for pair in raw:
        for k in pair:
            if k not in keys:
                raise ConfigError(f"sweep.maps: expected swept keys {list(keys)}, got {k!r}")
    return tuple((str(x), str(y)) for x, y in raw)


def _parse_random(sweep: Mapping[str, Any]) -> dict[str, Any]:
    if "grid" in sweep:
        raise ConfigError("sweep.grid: not allowed with kind = \"random\" (use [sweep.ranges])")
    if "samples" not in sweep:
        raise ConfigError("sweep.samples: missing (required with kind = \"random\")")
    ranges = {k: _range(f"sweep.ranges.{k}", KNOBS[k], v)
              for k, v in _checked_keys("sweep.ranges", sweep.get("ranges")).items()}
    log = sweep.get("log", [])
    if not isinstance(log, list):
        raise ConfigError(f"sweep.log: expected a list of float keys, got {log!r}")
    for k in log:
        if k not in ranges or KNOBS[k].kind != "float":
            raise ConfigError(f"sweep.log: expected float keys of [sweep.ranges] {[r for r in ranges if KNOBS[r].kind == 'float']}, got {k!r}")
    return {"keys": tuple(ranges), "ranges": ranges, "log": frozenset(log),
            "seed": _int_option(sweep, "seed", 0, 0, 2 ** 63 - 1),
            "samples": _int_option(sweep, "samples", 0, 1, MAX_POINTS)}   # the same budget as a grid


def _parse_grid(sweep: Mapping[str, Any]) -> dict[str, Any]:
    for key in ("ranges", "samples", "seed", "log"):
        if key in sweep:
            raise ConfigError(f"sweep.{key}: not allowed with kind = \"grid\" (random sweeps only)")
    grid = {k: _grid_values(f"sweep.grid.{k}", KNOBS[k], v)
            for k, v in _checked_keys("sweep.grid", sweep.get("grid")).items()}
    n = math.prod(len(v) for v in grid.values())
    if n > MAX_POINTS:
        raise ConfigError(f"sweep.grid: expected at most {MAX_POINTS} points (the budget, about 10 min at 1e4 "
                          f"points per minute), got {n} (an estimated {n / 1e4:.3g} min)")
    return {"keys": tuple(grid), "grid": grid}


def _extent(name: str, parts: Mapping[str, Any], defaults: Defaults) -> tuple[float, float, str]:
    """Smallest and largest value of knob ``name`` over the spec, and the key that sets it."""
    if name in parts.get("grid", {}):
        vals = parts["grid"][name]
        return float(min(vals)), float(max(vals)), f"sweep.grid.{name}"
    if name in parts.get("ranges", {}):
        lo, hi = parts["ranges"][name]
        return float(lo), float(hi), f"sweep.ranges.{name}"
    v = float(defaults.knob(name))
    return v, v, f"joint {defaults.joint} default {name}"


def _check_every_point(parts: Mapping[str, Any], defaults: Defaults) -> None:
    """The cross-key checks of ``--config`` at every point: cutoffs vs Nyquist, derived kp and kd in bounds.

    Every condition is monotonic in each knob, so checking the extremes covers every point.
    """
    t_lo, t_hi, _ = _extent("T_s", parts, defaults)
    for name in ("dob_cutoff_hz", "robust_cutoff_hz"):
        f_lo, f_hi, key = _extent(name, parts, defaults)
        if not f_hi < 0.5 / t_hi:
            raise ConfigError(f"{key}: expected below the Nyquist frequency {0.5 / t_hi:g} Hz of T_s = {t_hi:g} s "
                              f"at every point, got {f_hi:g}")
        if f_lo < limits.MIN_CUTOFF_T / t_lo:
            raise ConfigError(f"{key}: expected at least {limits.MIN_CUTOFF_T:g} / T_s = "
                              f"{limits.MIN_CUTOFF_T / t_lo:g} Hz at every point, got {f_lo:g}")
    if "wn_T" in parts.get("grid", {}) or "wn_T" in parts.get("ranges", {}):
        w_lo, w_hi, key = _extent("wn_T", parts, defaults)
        kp_lo, kp_hi = (w_lo / t_hi) ** 2, (w_hi / t_lo) ** 2
    else:
        kp_lo, kp_hi, key = _extent("kp", parts, defaults)
    if not (limits.KP[0] <= kp_lo and kp_hi <= limits.KP[1]):
        raise ConfigError(f"{key}: expected kp in [{limits.KP[0]:g}, {limits.KP[1]:g}] 1/s^2 at every point, "
                          f"got kp from {kp_lo:g} to {kp_hi:g}")
    z_lo, z_hi, zkey = _extent("zeta", parts, defaults)
    kd_lo, kd_hi = 2.0 * z_lo * math.sqrt(kp_lo), 2.0 * z_hi * math.sqrt(kp_hi)
    if not (limits.KD[0] <= kd_lo and kd_hi <= limits.KD[1]):
        raise ConfigError(f"{zkey}: expected kd = 2 zeta sqrt(kp) in [{limits.KD[0]:g}, {limits.KD[1]:g}] 1/s at "
                          f"every point, got kd from {kd_lo:g} to {kd_hi:g}")


def parse_spec(data: Mapping[str, Any], *, origin: str = "spec") -> SweepSpec:
    """Validate a parsed TOML mapping into a :class:`SweepSpec`.

    Raises
    ------
    ConfigError
        One line naming the offending key (``sweep.grid.zeta[1]``, ...).
    """
    extra = sorted(set(data) - {"sweep"})
    if extra:
        raise ConfigError(f"{extra[0]}: unknown table in {origin}; expected only [sweep]")
    sweep = data.get("sweep")
    if not isinstance(sweep, Mapping):
        raise ConfigError(f"sweep: missing table in {origin}")
    unknown = sorted(set(sweep) - set(_SWEEP_KEYS))
    if unknown:
        raise ConfigError(f"sweep.{unknown[0]}: unknown key; expected one of {list(_SWEEP_KEYS)}")
    kind = sweep.get("kind")
    if kind not in ("grid", "random"):
        raise ConfigError(f"sweep.kind: expected \"grid\" or \"random\", got {kind!r}")
    parts = _parse_grid(sweep) if kind == "grid" else _parse_random(sweep)
    shrink = sweep.get("shrink", True)
    if not isinstance(shrink, bool):
        raise ConfigError(f"sweep.shrink: expected a bool, got {shrink!r}")
    maps = _parse_maps(sweep["maps"], parts["keys"]) if "maps" in sweep else ()
    defaults = paper_defaults(_int_option(sweep, "joint", 1, 1, 6))
    _check_every_point(parts, defaults)
    return SweepSpec(kind=kind, defaults=defaults, shrink=shrink,
                     max_counterexamples=_int_option(sweep, "max_counterexamples", 8, 0, 1000), maps=maps, **parts)


def load_spec(path: str | Path) -> SweepSpec:
    """Read and validate a TOML spec file.

    Raises
    ------
    ConfigError
        Missing file, invalid TOML, or an invalid key (named).
    """
    p = Path(path)
    data = read_toml(p, flag="--spec")
    return parse_spec(data, origin=str(p))
