"""Campaign specifications: which arm, which runtime knobs, which distributions (``ctilc campaign --spec``).

A spec is a TOML file with one ``[campaign]`` table::

    [campaign]
    robot = "ra605"          # any --robot (optional); config = "file.toml" (optional, relative to the spec)
    kind = "random"          # or "grid" (the product of every knob's grid)
    points = 200             # random only
    seed = 0                 # point i draws from numpy's default_rng([seed, i])
    iterations = 3           # trials per ILC configuration (experiment.iterations)
    duration_s = 2.0         # trial length (experiment.duration_s)
    set = []                 # extra SECTION.KEY=VALUE overrides applied to every point
    shrink = true            # shrink the failing points (at most max_counterexamples, shrink_budget runs each)

    [campaign.knobs]
    "mismatch.payload_mass_kg" = {uniform = [0.0, 5.0]}
    "robot.friction_scale" = {log_uniform = [0.5, 2.0]}
    "plant.delay_samples" = {int_uniform = [0, 2]}
    "sensors.encoder_bits" = {choice = [14, 17, 20]}
    "experiment.seed" = {int_uniform = [0, 999]}

Knobs are runtime configuration keys (:data:`KNOB_PREFIXES`) applied as
``--set`` overrides per point; their bounds are the configuration's own
(every extreme value is loaded through the arm's configuration before
anything runs, so a bad value is refused naming the knob).  Point ``i``
depends only on ``(seed, i)`` and the knob table, never on ``points``:
growing a campaign keeps its first points.  Floats are drawn to 6
significant digits, so the override text is the value exactly.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ilc_analysis.config.schema import Config, read_toml
from ilc_analysis.exceptions import ConfigError, InvalidParameter
from ilc_analysis.arguments import bounded_float, bounded_int
from ilc_analysis import limits

__all__ = ["KNOB_PREFIXES", "DISTRIBUTIONS", "MAX_CAMPAIGN_POINTS", "Knob", "CampaignSpec", "load_campaign_spec",
           "parse_campaign_spec", "override_text"]

#: Configuration keys a campaign may vary (exact keys, or sections ending in ".").
KNOB_PREFIXES = ("mismatch.", "disturbance.", "robot.friction_scale", "plant.delay_samples", "sensors.encoder_bits",
                 "sensors.velocity_filter_hz", "experiment.seed")
DISTRIBUTIONS = ("uniform", "log_uniform", "int_uniform", "choice", "grid")
#: Points of one campaign (each point is a short simulated run of ~10 s of CPU).
MAX_CAMPAIGN_POINTS = 5000
_KEYS = {"robot", "config", "kind", "points", "seed", "iterations", "duration_s", "set", "shrink",
         "max_counterexamples", "shrink_budget", "knobs"}
_INT_KEYS = ("plant.delay_samples", "sensors.encoder_bits", "experiment.seed")


def override_text(key: str, value: Any) -> str:
    """``key=value`` as a ``--set`` override (floats by repr: exact)."""
    return f"{key}={value!r}" if isinstance(value, float) else f"{key}={value}"


@dataclass(frozen=True)
class Knob:
    """One varied configuration key and its distribution (``dist``: one of :data:`DISTRIBUTIONS`)."""

    key: str
    dist: str
    values: tuple[Any, ...]

    @property
    def is_int(self) -> bool:
        """Integer-valued knob."""
        return self.dist == "int_uniform" or all(isinstance(v, int) for v in self.values)

    @property
    def extremes(self) -> tuple[Any, ...]:
        """Values whose validity implies that of every draw (bounds are intervals)."""
        return self.values if self.dist in ("choice", "grid") else (self.values[0], self.values[1])

    @property
    def width(self) -> float:
        """Spread of the knob's values (for the distance of shrinking); 1 when degenerate."""
        lo, hi = min(self.extremes), max(self.extremes)
        return float(hi - lo) if hi > lo else 1.0

    def draw(self, rng: np.random.Generator) -> Any:
        """One value (the generator advances by the same amount whatever the value)."""
        if self.dist == "int_uniform":
            return int(rng.integers(self.values[0], self.values[1] + 1))
        if self.dist in ("choice", "grid"):
            return self.values[int(rng.integers(0, len(self.values)))]
        u = float(rng.random())
        lo, hi = float(self.values[0]), float(self.values[1])
        x = lo + u * (hi - lo) if self.dist == "uniform" else math.exp(math.log(lo) + u * (math.log(hi) - math.log(lo)))
        return min(max(float(f"{x:.6g}"), lo), hi)

    def to_dict(self) -> dict[str, Any]:
        """``{dist: [values]}`` as in the spec."""
        return {self.dist: list(self.values)}


@dataclass(frozen=True)
class CampaignSpec:
    """A parsed campaign (module docstring); :meth:`points` gives the knob values of every point."""

    knobs: tuple[Knob, ...]
    kind: str = "random"
    n_points: int = 10
    seed: int = 0
    iterations: int = 3
    duration_s: float = 2.0
    robot: str | None = None
    config: str | None = None
    config_text: str = ""
    overrides: tuple[str, ...] = ()
    shrink: bool = True
    max_counterexamples: int = 3
    shrink_budget: int = 6

    def points(self) -> list[dict[str, Any]]:
        """Knob values of every point, in campaign order."""
        if self.kind == "grid":
            return [dict(zip((k.key for k in self.knobs), combo))
                    for combo in itertools.product(*(k.values for k in self.knobs))]
        out = []
        for i in range(self.n_points):
            rng = np.random.default_rng([self.seed, i])
            out.append({k.key: k.draw(rng) for k in self.knobs})
        return out

    def base_overrides(self) -> list[str]:
        """Overrides every point gets: the spec's ``set``, then the trial count and length."""
        return list(self.overrides) + [f"experiment.iterations={self.iterations}",
                                       f"experiment.duration_s={self.duration_s!r}"]

    def point_overrides(self, knobs: Mapping[str, Any]) -> list[str]:
        """Overrides of one point (base, then the point's knobs)."""
        return self.base_overrides() + [override_text(k, v) for k, v in knobs.items()]

    def load(self, knobs: Mapping[str, Any] = {}) -> Config:  # noqa: B006 (read only)
        """The arm's runtime configuration at one point."""
        from ctilc_runtime.experiment.arm_config import load_arm_config

        return load_arm_config(self.config, self.point_overrides(knobs), robot=self.robot)

    def spec_hash(self) -> str:
        """What a point's record depends on: not ``points`` (growing a campaign keeps its points) nor the
        shrinking settings (they change the summary's failures, never a record)."""
        d = self.to_dict()
        for key in ("points", "shrink", "max_counterexamples", "shrink_budget"):
            d.pop(key)
        d["config_text"] = self.config_text
        return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()[:16]

    def to_dict(self) -> dict[str, Any]:
        """The spec as understood (JSON-ready)."""
        return {"kind": self.kind, "points": len(self.points()) if self.kind == "grid" else self.n_points,
                "seed": self.seed, "iterations": self.iterations, "duration_s": self.duration_s,
                "robot": self.robot, "config": self.config, "set": list(self.overrides), "shrink": self.shrink,
                "max_counterexamples": self.max_counterexamples, "shrink_budget": self.shrink_budget,
                "knobs": {k.key: k.to_dict() for k in self.knobs}}


def _number(name: str, v: Any) -> float | int:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ConfigError(f"{name}: expected a finite number, got {v!r}")
    return v


def _knob(key: Any, value: Any) -> Knob:
    name = f"campaign.knobs.{key}"
    if not any(key == p or (p.endswith(".") and key.startswith(p) and len(key) > len(p)) for p in KNOB_PREFIXES):
        raise ConfigError(f"{name}: expected a runtime knob ({', '.join(p + '*' if p.endswith('.') else p for p in KNOB_PREFIXES)}), got {key!r}")
    if not isinstance(value, dict) or len(value) != 1 or next(iter(value)) not in DISTRIBUTIONS:
        raise ConfigError(f"{name}: expected one of {{{', '.join(d + ' = [...]' for d in DISTRIBUTIONS)}}}, got {value!r}")
    dist, raw = next(iter(value.items()))
    if not isinstance(raw, list) or not raw or len(raw) > 1000:
        raise ConfigError(f"{name}.{dist}: expected a list of 1 to 1000 values, got {raw!r}")
    vals = tuple(_number(f"{name}.{dist}[{i}]", v) for i, v in enumerate(raw))
    if key in _INT_KEYS and not all(isinstance(v, int) for v in vals):
        raise ConfigError(f"{name}.{dist}: expected integers (an integer key), got {list(vals)!r}")
    if dist in ("uniform", "log_uniform", "int_uniform"):
        if len(vals) != 2 or not vals[0] <= vals[1]:
            raise ConfigError(f"{name}.{dist}: expected [low, high] with low <= high, got {list(vals)!r}")
        if dist == "log_uniform" and vals[0] <= 0:
            raise ConfigError(f"{name}.log_uniform: expected low > 0, got {list(vals)!r}")
        if dist == "int_uniform" and not all(isinstance(v, int) for v in vals):
            raise ConfigError(f"{name}.int_uniform: expected integers, got {list(vals)!r}")
        if dist != "int_uniform":
            vals = tuple(float(v) for v in vals)
    return Knob(str(key), dist, vals)


def _check_points(spec: CampaignSpec) -> None:
    n = spec.n_points if spec.kind == "random" else math.prod(len(k.values) for k in spec.knobs)
    if spec.kind == "grid" and any(k.dist != "grid" for k in spec.knobs):
        raise ConfigError("campaign.knobs: expected only grid = [...] knobs with kind = \"grid\", got "
                          + ", ".join(f"{k.key} ({k.dist})" for k in spec.knobs if k.dist != "grid"))
    if n > MAX_CAMPAIGN_POINTS:
        what = "campaign.points" if spec.kind == "random" else "campaign.knobs (the grid's product)"
        raise ConfigError(f"{what}: expected at most {MAX_CAMPAIGN_POINTS} points, got {n}")


def _settings(spec: CampaignSpec, knobs: Mapping[str, Any]) -> None:
    """The arm's configuration at ``knobs`` loaded *and* turned into run settings (the cross-key checks a run
    makes: trial length against the ramp and T_s, frequencies below Nyquist, the physics step)."""
    from ctilc_runtime.experiment.budget import check_budget
    from ctilc_runtime.experiment.runtime_config import run_settings

    check_budget(run_settings(spec.load(knobs)))


def _check_values(spec: CampaignSpec) -> None:
    """Load the arm's configuration at every knob's extreme values: bad values are refused naming the knob."""
    try:
        _settings(spec, {})
    except ConfigError as exc:
        text = str(exc)
        for key, name in (("experiment.duration_s", "duration_s"), ("experiment.iterations", "iterations")):
            if text.startswith(key):
                raise ConfigError(f"campaign.{name}: value {getattr(spec, name)!r} refused by the configuration: "
                                  f"{text}") from None
        raise ConfigError(f"campaign: the base configuration (robot, config, set) is refused: {text}") from None
    for k in spec.knobs:
        for v in k.extremes:
            try:
                _settings(spec, {k.key: v})
            except ConfigError as exc:
                raise ConfigError(f"campaign.knobs.{k.key}: value {v!r} refused by the configuration: {exc}") from None


def parse_campaign_spec(data: Mapping[str, Any], *, origin: str = "<spec>", base_dir: Path | None = None,
                        check_values: bool = True) -> CampaignSpec:
    """Validate a spec's parsed TOML (module docstring); ``ConfigError`` names the key."""
    top = set(data) - {"campaign"}
    if top or not isinstance(data.get("campaign"), dict):
        raise ConfigError(f"--spec: expected one [campaign] table in {origin}, got "
                          f"{sorted(top) if top else 'no [campaign] table'}")
    c = data["campaign"]
    unknown = sorted(set(c) - _KEYS)
    if unknown:
        raise ConfigError(f"campaign.{unknown[0]}: expected one of {sorted(_KEYS)}, got an unknown key")
    kind = c.get("kind", "random")
    if kind not in ("random", "grid"):
        raise ConfigError(f"campaign.kind: expected 'random' or 'grid', got {kind!r}")
    knobs_raw = c.get("knobs", {})
    if not isinstance(knobs_raw, dict) or not knobs_raw:
        raise ConfigError(f"campaign.knobs: expected a table of at least one knob, got {knobs_raw!r}")
    for key in ("robot", "config"):
        if key in c and not (isinstance(c[key], str) and c[key].strip()):
            raise ConfigError(f"campaign.{key}: expected a non-empty string, got {c[key]!r}")
    sets = c.get("set", [])
    if not isinstance(sets, list) or not all(isinstance(s, str) and "=" in s for s in sets):
        raise ConfigError(f"campaign.set: expected a list of 'SECTION.KEY=VALUE' strings, got {sets!r}")
    if not isinstance(c.get("shrink", True), bool):
        raise ConfigError(f"campaign.shrink: expected true or false, got {c['shrink']!r}")
    config = c.get("config")
    if config is not None and base_dir is not None and not Path(config).is_absolute():
        config = str(base_dir / config)
    text = Path(config).read_text(encoding="utf-8", errors="replace") if config and Path(config).is_file() else ""
    spec = CampaignSpec(
        knobs=tuple(_knob(k, v) for k, v in knobs_raw.items()), kind=kind,
        n_points=bounded_int("campaign.points", c.get("points", 10), 1, 10**12), seed=bounded_int(
            "campaign.seed", c.get("seed", 0), 0, 2**32 - 1),
        iterations=bounded_int("campaign.iterations", c.get("iterations", 3), *limits.ITERATIONS),
        duration_s=bounded_float("campaign.duration_s", c.get("duration_s", 2.0), 1e-3, limits.DURATION_S[1], unit="s"),
        robot=c.get("robot"), config=config, config_text=text, overrides=tuple(sets), shrink=c.get("shrink", True),
        max_counterexamples=bounded_int("campaign.max_counterexamples", c.get("max_counterexamples", 3), 0, 50),
        shrink_budget=bounded_int("campaign.shrink_budget", c.get("shrink_budget", 6), 1, 200))
    _check_points(spec)
    if check_values:
        _check_values(spec)
    return spec


def load_campaign_spec(path: str | Path) -> CampaignSpec:
    """Read and validate a campaign spec file (``ConfigError`` names the flag or key)."""
    p = Path(path)
    try:
        return parse_campaign_spec(read_toml(p, flag="--spec"), origin=str(p), base_dir=p.parent)
    except InvalidParameter as exc:
        if isinstance(exc, ConfigError):
            raise
        raise ConfigError(str(exc)) from None
