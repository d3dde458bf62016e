"""Configuration of ``ctilc run``: the analysis sections plus the runtime's own.

One TOML configuration serves both packages: the controller (``[sampling]``,
``[pd]``, ``[dob]``, ``[ilc]``, ``[plant] delay_samples``) is read from the
analysis sections of :data:`ilc_analysis.config.schema.ANALYSIS_SCHEMA`, so the
arm runs the controller the analysis certifies; the arm, the mismatch, the
disturbance, the trajectory and the experiment come from the sections of
:data:`RUNTIME_SECTIONS` (defaults in ``ctilc_runtime/data/runtime.toml``).

:func:`run_settings` turns a validated :class:`~ilc_analysis.config.schema.Config`
into the frozen :class:`RunSettings` the experiment uses.  ``dob.enabled``
and ``ilc.type`` are analysis defaults; ``ctilc run`` always runs the four
configurations and sets both per configuration.  ``plant.inertia_ratio``
is the analysis's assumption; the runtime measures the ratio of its arm
instead (:mod:`ctilc_runtime.experiment.validation`).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Sequence

from ilc_analysis import limits
from ilc_analysis.config.schema import ANALYSIS_SCHEMA, Config, Field, check_above, check_range, default_toml, load_config
from ilc_analysis.dob.observer import design_q
from ilc_analysis.exceptions import ConfigError, InvalidParameter
from ilc_analysis.systems.pd_loops import PdGains
from ilc_analysis.paper import GEAR_RATIOS, GEAR_RATIOS_VENDOR
from ilc_analysis.dob.sampled_loop import discretize_dob

from ctilc_runtime.sim.controller import ControllerSettings
from ctilc_runtime.sim.robot.disturbance import DisturbanceConfig, default_phases_rad
from ctilc_runtime.sim.robot.mismatch import Mismatch
from ctilc_runtime.sim.robot.model import ChainOptions, DriveOverrides, substeps_for
from ctilc_runtime.sim.trajectory import TrajectoryConfig, multisine_phases
from ctilc_runtime.sim.trajectory_file import FileTrajectoryConfig

__all__ = ["RUNTIME_SECTIONS", "RUNTIME_SCHEMA", "runtime_toml", "load_runtime_config", "RunSettings",
           "run_settings", "chain_options"]


_NONNEG = check_range(0.0, 1e6)          # a generic non-negative factor or amplitude, bounded
_SCALE = check_range(1e-3, 1e3)          # nominal / true ratios
_FREQ = check_above(0.0, 0.5 / limits.T_S[0], "Hz")   # below Nyquist: checked against T_s in _check_cross

RUNTIME_SECTIONS: dict[str, dict[str, Field]] = {
    "robot": {
        "model": Field("str", doc="ra605 (default), ur5, ur10, panda, or a path to a URDF/MJCF file"),
        "gear_ratios": Field("float", True, check_range(1e-3, 1e4), or_choices=("file", "paper", "vendor"),
                             doc="gear ratios per joint, or 'file' (the model's; 1 without actuators); RA605 also "
                                 "'paper' (= file) or 'vendor' (J4 = 108)"),
        "armature_kgm2": Field("float", True, check_range(0.0, 1e3, "kg m^2"), or_choices=("file",),
                               doc="reflected rotor inertia per joint (kg m^2), or 'file' (0 if absent)"),
        "coulomb_friction_nm": Field("float", True, check_range(0.0, 1e4, "N m"), or_choices=("file",),
                                     doc="true Coulomb friction per joint (N m), or 'file' (0 if absent)"),
        "viscous_friction_nm_s_rad": Field("float", True, check_range(0.0, 1e4, "N m s/rad"), or_choices=("file",),
                                           doc="true viscous friction per joint (N m s/rad), or 'file' (0 if absent)"),
        "joint_torque_limit_nm": Field("float", True, check_range(1e-3, 1e6, "N m"), or_choices=("file",),
                                       doc="peak joint torque per joint (N m), or 'file' (unlimited if absent)"),
        "timestep_s": Field("float", check=check_range(*limits.TIMESTEP_S, "s"),
                            doc="MuJoCo physics step (s); must divide T_s"),
        "noslip_iterations": Field("int", check=check_range(0, 1000), doc="MuJoCo noslip iterations"),
        "friction_scale": Field("float", check=check_range(0.0, 100.0),
                                doc="factor on the file's joint friction (true plant; F0 follows via the scales)"),
        # Optional keys (absent from the defaults, so the RA605's reports are unchanged); see sim/robot/chain.py.
        "lock_joints": Field("str", vector=True, or_choices=("auto", "none"), optional=True,
                             doc="joints to lock in both engines (fingers, other branches): a list of names, 'auto' "
                                 "(the default: end-effector, mimic and distal prismatic joints) or 'none'"),
        "base_link": Field("str", optional=True, doc="first link of the chain to keep (default: the root)"),
        "tip_link": Field("str", optional=True,
                          doc="last link of the chain to keep: every joint off the path base_link -> tip_link is "
                              "locked (one arm of a tree)"),
        "balance_inertia": Field("bool", optional=True,
                                 doc="replace link inertias MuJoCo refuses by the isotropic inertia of the same trace "
                                     "(URDF; default false: refused naming the link)"),
        "rated_payload_kg": Field("float", check=check_above(0.0, 1e3, "kg"), optional=True,
                                  doc="the arm's rated payload (kg): another arm's default payload is 0.4 of it "
                                      "(else 0.5 of its distal mass)"),
    },
    "mismatch": {
        "payload_mass_kg": Field("float", check=check_range(0.0, 100.0, "kg"), doc="payload in the true plant (kg)"),
        "payload_com_x_m": Field("float", check=check_range(-1.0, 1.0, "m"), doc="payload COM x in the flange frame (m)"),
        "payload_com_y_m": Field("float", check=check_range(-1.0, 1.0, "m"), doc="payload COM y in the flange frame (m)"),
        "payload_com_z_m": Field("float", check=check_range(-1.0, 1.0, "m"), doc="payload COM z in the flange frame (m)"),
        "payload_inertia_kgm2": Field("float", check=check_range(0.0, 10.0, "kg m^2"),
                                      doc="payload principal moments (kg m^2)"),
        "link_mass_scale": Field("float", True, _SCALE, doc="nominal / true link mass"),
        "link_inertia_scale": Field("float", True, _SCALE, doc="nominal / true link inertia"),
        "armature_scale": Field("float", True, _SCALE, doc="nominal / true armature"),
        "coulomb_scale": Field("float", True, _SCALE, doc="nominal / true Coulomb friction"),
        "viscous_scale": Field("float", True, _SCALE, doc="nominal / true viscous friction"),
    },
    "disturbance": {
        "repetitive_amplitude_nm": Field("float", True, check_range(0.0, 1e4, "N m"), doc="repetitive amplitude (N m)"),
        "repetitive_f1_hz": Field("float", check=_FREQ, doc="first repetitive frequency (Hz)"),
        "repetitive_f2_hz": Field("float", check=_FREQ, doc="second repetitive frequency (Hz)"),
        "second_harmonic_ratio": Field("float", check=check_range(-100.0, 100.0),
                                       doc="amplitude of the second sinusoid / first"),
        "nonrepetitive_rms_nm": Field("float", True, check_range(0.0, 1e4, "N m"), doc="non-repetitive RMS (N m)"),
        "nonrepetitive_band_hz": Field("float", check=_FREQ, doc="non-repetitive band edge (Hz)"),
    },
    "trajectory": {
        "kind": Field("str", choices=("multisine", "file"), doc="multisine (default) or file"),
        "path": Field("str", doc="CSV/.npy/.npz trajectory file when kind = file (rad)"),
        "smoothing": Field("float", check=check_range(0.0, 1e6), doc="0: interpolating spline; > 0: smoothing penalty"),
        "frequencies_hz": Field("float", check=check_above(0.0, 0.5 / limits.T_S[0], "Hz"), vector=True,
                                doc="multi-sine component frequencies shared by the joints (Hz)"),
        "ramp_s": Field("float", check=check_above(0.0, limits.DURATION_S[1] / 2, "s"), doc="window edge length (s)"),
        "q0_deg": Field("float", True, check_range(-360.0, 360.0, "deg"), doc="nominal pose (deg)"),
        "amplitude_scale": Field("float", check=check_range(0.0, 10.0), doc="factor on the default amplitudes"),
        "peak_deg": Field("float", True, check_range(0.0, 360.0, "deg"), optional=True,
                          doc="peak excursion of each joint from q0 (deg), the sum of its components' amplitudes "
                              "(default: the RA605's 8 6 8 10 10 10; another arm's is derived from its limits)"),
    },
    "experiment": {
        "iterations": Field("int", check=lambda v: None if limits.ITERATIONS[0] <= v <= limits.ITERATIONS[1] else
                            f"an integer in [{limits.ITERATIONS[0]}, {limits.ITERATIONS[1]}] (trial 0 runs without "
                            "ILC; validation needs a learning trial)",
                            doc="trials per ILC configuration"),
        "duration_s": Field("float", check=check_above(*limits.DURATION_S, "s"), doc="trial length (s)"),
        "settle_s": Field("float", check=check_range(*limits.SETTLE_S, "s"), doc="hold at q0 before each trial (s)"),
        "seed": Field("int", check=check_range(0, 2 ** 63 - 1), doc="seed of the non-repetitive disturbance"),
        "workers": Field("int", check=check_range(*limits.WORKERS), doc="worker processes"),
        "divergence_ratio": Field("float", check=check_above(1.0, 1e6), doc="RMS growth that flags ILC divergence"),
        "table_iteration": Field("int", check=check_range(0, limits.ITERATIONS[1]), doc="trial reported in Table 1"),
    },
    "sensors": {
        "encoder_bits": Field("int", check=check_range(*limits.ENCODER_BITS),
                              doc="encoder bits per motor revolution"),
        "velocity_filter_hz": Field("float", check=check_range(0.0, 0.5 / limits.T_S[0], "Hz"),
                                    doc="velocity low-pass for C0 qd (Hz), 0 = off"),
    },
    "validation": {
        "contraction_abs_tol": Field("float", check=_NONNEG, doc="absolute tolerance on the contraction"),
        "contraction_rel_tol": Field("float", check=_NONNEG, doc="relative tolerance on the contraction"),
        "converged_tol": Field("float", check=_NONNEG,
                               doc="tolerance on the converged RMS, as a fraction of the RMS change ILC makes"),
    },
}

#: The merged schema (analysis sections first).
RUNTIME_SCHEMA: dict[str, dict[str, Field]] = {**ANALYSIS_SCHEMA, **RUNTIME_SECTIONS}


def runtime_toml() -> str:
    """Text of the runtime defaults (``ctilc_runtime/data/runtime.toml``)."""
    return resources.files("ctilc_runtime").joinpath("data/runtime.toml").read_text(encoding="utf-8")


def load_runtime_config(path: str | Path | None = None, overrides: Sequence[str] = ()) -> Config:
    """The paper's analysis defaults, the runtime defaults, a user file and ``--set`` overrides."""
    return load_config(path, overrides, schema=RUNTIME_SCHEMA, defaults=[default_toml(), runtime_toml()])


def _check_cross(cfg: Config) -> None:
    """Runtime keys bounded by T_s: frequencies below Nyquist, physics step within one period.

    Checked by :func:`run_settings` (a run), not by the loader, so that ``analyze`` with another T_s does not
    need the simulator's keys changed too.
    """
    t = cfg.get("sampling.T_s")
    nyq = 0.5 / t
    for key in ("disturbance.repetitive_f1_hz", "disturbance.repetitive_f2_hz", "disturbance.nonrepetitive_band_hz",
                "sensors.velocity_filter_hz"):
        if not cfg.get(key) < nyq:
            raise ConfigError(f"{key}: expected below the Nyquist frequency {nyq:g} Hz of sampling.T_s, "
                              f"got {cfg.get(key):g}")
    step = cfg.get("robot.timestep_s")
    if not t / limits.MAX_SUBSTEPS * (1 - 1e-9) <= step <= t * (1 + 1e-9):   # 1e-9: float rounding of T/step
        raise ConfigError(f"robot.timestep_s: expected a value in [sampling.T_s / {limits.MAX_SUBSTEPS}, sampling.T_s]"
                          f" = [{t / limits.MAX_SUBSTEPS:g}, {t:g}] s, got {step:g}")
    for key in ("experiment.duration_s", "experiment.settle_s"):
        if cfg.get(key) / t > 1e7:
            raise ConfigError(f"{key}: expected at most 1e7 samples of sampling.T_s = {t:g} s, got "
                              f"{cfg.get(key) / t:.3g} samples")


@dataclass(frozen=True)
class RunSettings:
    """Everything ``ctilc run`` needs, validated and frozen.

    Attributes
    ----------
    controller : ControllerSettings
        PD gains, DOB (from the ``[dob]`` section), delay, velocity filter.
    ilc_robust_order : int
    ilc_robust_cutoff_hz : tuple of 6 float
    ilc_zero_phase : bool
    ilc_learning : str
        ``"derived"`` (the toolkit's law) or ``"printed"`` (diverges; for the demonstration only).
    gear_ratios : tuple of float or None
        None: the model file's.
    robot_model : str
        ``ra605``, ``ur5``, ``ur10``, ``panda`` or a model file path.
    drive : DriveOverrides
        Per-joint armature, friction and torque limits (``None`` entries: the file's).
    chain : ChainOptions
        Locked joints, base and tip link, inertia balancing (``[robot]``).
    timestep_s : float
    noslip_iterations : int
    friction_scale : float
        Factor on the true joint friction of the file (0: frictionless arm).
    mismatch : Mismatch
    disturbance : DisturbanceConfig
        With ``seed`` = the experiment seed.
    trajectory : TrajectoryConfig or FileTrajectoryConfig
    iterations : int
    settle_s : float
    workers : int
    divergence_ratio : float
    table_iteration : int
    encoder_bits : int
    contraction_abs_tol, contraction_rel_tol, converged_tol : float
    config : Config
        The configuration it came from.
    """

    controller: ControllerSettings
    ilc_robust_order: int
    ilc_robust_cutoff_hz: tuple[float, ...]
    ilc_zero_phase: bool
    ilc_learning: str
    gear_ratios: tuple[float, ...] | None
    timestep_s: float
    noslip_iterations: int
    friction_scale: float
    mismatch: Mismatch
    disturbance: DisturbanceConfig
    trajectory: TrajectoryConfig
    iterations: int
    settle_s: float
    workers: int
    divergence_ratio: float
    table_iteration: int
    encoder_bits: int
    contraction_abs_tol: float
    contraction_rel_tol: float
    converged_tol: float
    config: Config
    robot_model: str = "ra605"
    drive: DriveOverrides = DriveOverrides()
    chain: ChainOptions = ChainOptions("auto")

    @property
    def n_joints(self) -> int:
        """Number of joints of the arm."""
        return self.controller.n_joints

    @property
    def dt_s(self) -> float:
        """Control period T (s)."""
        return self.controller.dt_s

    def to_dict(self) -> dict[str, Any]:
        """The configuration as a JSON-ready dict (what reproduces the run)."""
        return self.config.to_dict()


def _controller(cfg: Config) -> ControllerSettings:
    dt = cfg.get("sampling.T_s")
    gains = tuple(PdGains(kp, kd) for kp, kd in zip(cfg.get("pd.kp"), cfg.get("pd.kd")))
    dob = tuple(discretize_dob(design_q(cfg.get("dob.order"), fc), dt_s=dt, method=cfg.get("dob.method"))
                for fc in cfg.get("dob.cutoff_hz"))
    fv = cfg.get("sensors.velocity_filter_hz")
    return ControllerSettings(dt, gains, dob, delay_samples=cfg.get("plant.delay_samples"),
                              velocity_filter_hz=fv if fv > 0 else None)


def _mismatch(cfg: Config) -> Mismatch:
    m = cfg["mismatch"]
    return Mismatch(n_joints=cfg.n_joints, payload_mass_kg=m["payload_mass_kg"],
                    payload_com_m=(m["payload_com_x_m"], m["payload_com_y_m"], m["payload_com_z_m"]),
                    payload_inertia_kgm2=(m["payload_inertia_kgm2"],) * 3,
                    link_mass_scale=m["link_mass_scale"], link_inertia_scale=m["link_inertia_scale"],
                    armature_scale=m["armature_scale"], coulomb_scale=m["coulomb_scale"],
                    viscous_scale=m["viscous_scale"])


def _trajectory(cfg: Config) -> TrajectoryConfig | FileTrajectoryConfig:
    """The multi-sine of the configuration, or the file trajectory (``trajectory.kind = "file"``).

    Multi-sine amplitudes: the RA605's rows (8, 6, 8, 10, 10, 10 deg peak), joint i taking row i mod 6,
    split equally over the components when their number is not four; times ``amplitude_scale``.
    """
    if cfg.get("trajectory.kind") == "file":
        if not cfg.get("trajectory.path"):
            raise ConfigError("trajectory.path: expected a CSV, .npy or .npz file when trajectory.kind = 'file', "
                              "got ''")
        return FileTrajectoryConfig(cfg.get("trajectory.path"), dt_s=cfg.get("sampling.T_s"),
                                    ramp_s=cfg.get("trajectory.ramp_s"), smoothing=cfg.get("trajectory.smoothing"))
    base = TrajectoryConfig()
    scale = cfg.get("trajectory.amplitude_scale")
    freqs = tuple(cfg.get("trajectory.frequencies_hz"))
    n, k = cfg.n_joints, len(freqs)
    rows = [base.amplitudes_deg[i % len(base.amplitudes_deg)] for i in range(n)]
    if k != len(base.frequencies_hz):
        rows = [(sum(r) / k,) * k for r in rows]
    peaks = cfg["trajectory"].get("peak_deg")
    if peaks is not None:                            # the components keep their proportions, their sum the peak
        rows = [tuple(a * p / sum(row) for a in row) for row, p in zip(rows, peaks)]
    amps = tuple(tuple(scale * a for a in row) for row in rows)
    phases = base.phases_rad if (n, k) == (len(base.phases_rad), len(base.frequencies_hz)) else multisine_phases(n, k)
    return TrajectoryConfig(duration_s=cfg.get("experiment.duration_s"), dt_s=cfg.get("sampling.T_s"),
                            ramp_s=cfg.get("trajectory.ramp_s"), q0_deg=cfg.get("trajectory.q0_deg"),
                            frequencies_hz=freqs, amplitudes_deg=amps, phases_rad=phases)


def chain_options(cfg: Config) -> ChainOptions:
    """The ``[robot]`` keys that say which part of the model file is the arm (absent: ``auto``, the root, the only
    leaf, no balancing)."""
    r = cfg["robot"]
    lock = r.get("lock_joints", "auto")
    return ChainOptions(lock if isinstance(lock, str) else tuple(lock), r.get("base_link", ""), r.get("tip_link", ""),
                        bool(r.get("balance_inertia", False)))


def _drive(cfg: Config) -> tuple[tuple[float, ...] | None, DriveOverrides]:
    """Gear ratios (None: the file's) and the per-joint drive overrides of ``[robot]``."""
    def per_joint(key: str) -> tuple[float, ...] | None:
        v = cfg.get(key)
        return None if isinstance(v, str) else tuple(v)

    g = cfg.get("robot.gear_ratios")
    if g in ("vendor", "paper"):
        if cfg.get("robot.model") != "ra605":
            raise ConfigError(f"robot.gear_ratios: {g!r} is a set of the RA605, got it for "
                              f"robot.model = {cfg.get('robot.model')!r}")
        gears = tuple(GEAR_RATIOS_VENDOR if g == "vendor" else GEAR_RATIOS)
    else:
        gears = None if isinstance(g, str) else tuple(g)
    drive = DriveOverrides(gears, per_joint("robot.armature_kgm2"), per_joint("robot.coulomb_friction_nm"),
                           per_joint("robot.viscous_friction_nm_s_rad"), per_joint("robot.joint_torque_limit_nm"))
    return gears, drive


#: Argument names of the runtime's constructors -> the configuration keys they come from (issue 27: a campaign's
#: duration_s = 0.001 failed naming ``duration_s``, an internal name).
_ARG_KEYS = {"duration_s": "experiment.duration_s", "ramp_s": "trajectory.ramp_s", "q0_deg": "trajectory.q0_deg",
             "frequencies_hz": "trajectory.frequencies_hz", "amplitudes_deg": "trajectory.amplitude_scale",
             "dt_s": "sampling.T_s"}


def _config_message(message: str) -> str:
    """A constructor's message with its argument names replaced by configuration keys."""
    name, sep, rest = message.partition(":")
    if not sep or name not in _ARG_KEYS:
        return f"configuration: {message}"
    for arg, key in _ARG_KEYS.items():
        rest = re.sub(rf"(?<![\w.]){arg}\b", key, rest)
    return f"{_ARG_KEYS[name]}:{rest}"


def run_settings(cfg: Config) -> RunSettings:
    """Validate the cross-key conditions and freeze the settings of a run.

    Raises
    ------
    ConfigError
        Naming the key, e.g. a duration that is not a multiple of T_s.
    """
    _check_cross(cfg)
    try:
        controller = _controller(cfg)
        trajectory = _trajectory(cfg)
        mismatch = _mismatch(cfg)
        d = cfg["disturbance"]
        disturbance = DisturbanceConfig(
            repetitive_amplitude_nm=d["repetitive_amplitude_nm"],
            repetitive_frequencies_hz=(d["repetitive_f1_hz"], d["repetitive_f2_hz"]),
            second_harmonic_ratio=d["second_harmonic_ratio"], nonrepetitive_rms_nm=d["nonrepetitive_rms_nm"],
            nonrepetitive_band_hz=d["nonrepetitive_band_hz"], seed=cfg.get("experiment.seed"),
            repetitive_phases_rad=default_phases_rad(cfg.n_joints))
    except ConfigError:
        raise
    except ValueError as exc:                       # InvalidParameter from a constructor: name the key
        raise ConfigError(_config_message(str(exc))) from None
    try:
        substeps_for(cfg.get("sampling.T_s"), cfg.get("robot.timestep_s"))
    except InvalidParameter as exc:
        raise ConfigError(f"robot.timestep_s: {exc}") from None
    gears, drive = _drive(cfg)
    e, v = cfg["experiment"], cfg["validation"]
    settings = RunSettings(
        controller=controller, ilc_robust_order=cfg.get("ilc.robust_order"),
        ilc_robust_cutoff_hz=tuple(cfg.get("ilc.robust_cutoff_hz")), ilc_zero_phase=cfg.get("ilc.zero_phase"),
        ilc_learning=cfg.get("ilc.learning"), gear_ratios=gears, timestep_s=cfg.get("robot.timestep_s"),
        noslip_iterations=cfg.get("robot.noslip_iterations"), friction_scale=cfg.get("robot.friction_scale"),
        mismatch=mismatch, disturbance=disturbance,
        trajectory=trajectory, iterations=e["iterations"], settle_s=e["settle_s"], workers=e["workers"],
        divergence_ratio=e["divergence_ratio"], table_iteration=e["table_iteration"],
        encoder_bits=cfg.get("sensors.encoder_bits"), contraction_abs_tol=v["contraction_abs_tol"],
        contraction_rel_tol=v["contraction_rel_tol"], converged_tol=v["converged_tol"], config=cfg,
        robot_model=cfg.get("robot.model"), drive=drive, chain=chain_options(cfg))
    return settings
