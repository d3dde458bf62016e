"""The test trajectory: a per-joint multi-sine with smooth ends (paper, Fig. 6).

Each joint follows ``q0 + w(t) * s(t)`` where ``s`` is a sum of four
sinusoids up to 3 Hz and ``w`` is a C2 window: a quintic smoothstep that
rises from 0 to 1 over ``ramp_s``, stays at 1 and falls back to 0 over the
last ``ramp_s``.  Because ``w``, ``w'`` and ``w''`` vanish at both ends, the
trajectory starts and ends at rest at the nominal pose ``q0`` with zero
velocity and zero acceleration, so every ILC trial starts from the same
state.  Derivatives are analytic (product rule), never finite differences.

The amplitude bound ``|q - q0| <= sum_k |A_k|`` holds because ``0 <= w <= 1``;
:func:`check_within_limits` uses it against the joint limits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ilc_analysis.exceptions import InvalidParameter, InvalidType
from ilc_analysis.paper import N_JOINTS, SAMPLING_PERIOD_S
from ilc_analysis.arguments import as_float_array, positive_float

__all__ = [
    "TrajectoryConfig", "Trajectory", "multisine_trajectory", "evaluate",
    "smoothstep_window", "amplitude_bound_rad", "check_within_limits", "multisine_phases",
]

#: Fewest sampling periods a ramp may last.
MIN_RAMP_SAMPLES = 10

#: Nominal pose (deg): upper arm tilted 20 deg forward, forearm horizontal,
#: wrist pitched -60 deg.  Jacobian condition number about 13 at this pose:
#: far from the wrist singularity (q5 = 0) and the elbow/shoulder ones.
_Q0_DEG = (0.0, -20.0, 20.0, 0.0, -60.0, 0.0)
_FREQUENCIES_HZ = (0.5, 1.1, 1.9, 3.0)
#: Per joint, amplitudes of the four components (deg).  Sums (the largest
#: excursion from q0): 8, 6, 8, 10, 10, 10 deg.  Amplitudes fall with
#: frequency so that accelerations stay near 10-25 rad/s^2.
_AMPLITUDES_DEG = (
    (3.2, 2.4, 1.6, 0.8),
    (2.4, 1.8, 1.2, 0.6),
    (3.2, 2.4, 1.6, 0.8),
    (4.0, 3.0, 2.0, 1.0),
    (4.0, 3.0, 2.0, 1.0),
    (4.0, 3.0, 2.0, 1.0),
)
def multisine_phases(n_joints: int, n_components: int = 4) -> tuple[tuple[float, ...], ...]:
    """Fixed, distinct phases (rad): golden-ratio sequence, reproducible, for any number of joints."""
    return tuple(tuple(round(2.0 * math.pi * ((1 + 4 * i + k) * 0.6180339887498949 % 1.0), 6)
                       for k in range(n_components)) for i in range(n_joints))


_PHASES_RAD = multisine_phases(N_JOINTS)


@dataclass(frozen=True)
class TrajectoryConfig:
    """Parameters of the multi-sine test trajectory.

    Parameters
    ----------
    duration_s : float
        Trial length T in seconds; must be an integer multiple of ``dt_s``.
    dt_s : float
        Sampling (control) period in seconds; the paper's 1 ms by default.
    ramp_s : float
        Length of the rising and of the falling window edge, in seconds
        (``0 < ramp_s <= duration_s / 2``).
    q0_deg : tuple of float
        Nominal pose in degrees, one value per joint.
    frequencies_hz : tuple of float, or tuple of tuple of float
        The component frequencies in Hz: shared by all joints (1-D), or one
        row per joint (2-D, shape (n_joints, K)).
    amplitudes_deg : tuple of tuple of float
        Per joint, the amplitude of each component in degrees.
    phases_rad : tuple of tuple of float
        Per joint, the phase of each component in radians.
    """

    duration_s: float = 4.0
    dt_s: float = SAMPLING_PERIOD_S
    ramp_s: float = 0.5
    q0_deg: tuple[float, ...] = _Q0_DEG
    frequencies_hz: tuple[float, ...] = _FREQUENCIES_HZ
    amplitudes_deg: tuple[tuple[float, ...], ...] = field(default=_AMPLITUDES_DEG)
    phases_rad: tuple[tuple[float, ...], ...] = field(default=_PHASES_RAD)

    def __post_init__(self) -> None:
        duration = positive_float("duration_s", self.duration_s)
        dt = positive_float("dt_s", self.dt_s)
        ramp = positive_float("ramp_s", self.ramp_s)
        if ramp < MIN_RAMP_SAMPLES * dt:
            # an unsampled ramp is a step the limit check cannot see (review finding: ramp_s = 1e-300 ran
            # into MuJoCo's BADCTRL); 10 samples let the torque check see its peak
            raise InvalidParameter(f"ramp_s: expected >= {MIN_RAMP_SAMPLES} sampling periods = "
                                   f"{MIN_RAMP_SAMPLES * dt:g} s (the ramp must be sampled), got {ramp:g}")
        if ramp > duration / 2.0:
            raise InvalidParameter(        # names both: either may be the value the user changed
                f"duration_s: expected >= 2 ramp_s = {2.0 * ramp:g} s (the ramp in and out, ramp_s = {ramp:g} s), "
                f"got {duration:g}")
        steps = duration / dt
        if abs(steps - round(steps)) > 1e-9 * max(1.0, steps):
            raise InvalidParameter(
                f"duration_s: expected an integer multiple of dt_s = {dt:g}, got {duration:g}")
        q0 = as_float_array("q0_deg", self.q0_deg)
        freqs = as_float_array("frequencies_hz", self.frequencies_hz, positive=True)
        amps = as_float_array("amplitudes_deg", self.amplitudes_deg)
        phases = as_float_array("phases_rad", self.phases_rad)
        n = amps.shape[0] if amps.ndim == 2 else q0.size
        if q0.shape != (n,) or n < 1:
            raise InvalidParameter(f"q0_deg: expected {n} values (one per joint, as the rows of amplitudes_deg), "
                                   f"got shape {q0.shape}")
        n_comp = freqs.shape[-1] if freqs.ndim in (1, 2) else -1
        if n_comp < 1 or (freqs.ndim == 2 and freqs.shape[0] != n):
            raise InvalidParameter(f"frequencies_hz: expected a 1-D sequence or one row per joint "
                                   f"(shape ({n}, K)), got shape {freqs.shape}")
        for name, arr in (("amplitudes_deg", amps), ("phases_rad", phases)):
            if arr.shape != (n, n_comp):
                raise InvalidParameter(
                    f"{name}: expected shape ({n}, {n_comp}), got {arr.shape}")

    @property
    def n_joints(self) -> int:
        """Number of joints (the length of ``q0_deg``)."""
        return len(self.q0_deg)

    @property
    def n_samples(self) -> int:
        """Number of samples including both ends, ``T / dt + 1``."""
        return int(round(self.duration_s / self.dt_s)) + 1


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A sampled desired trajectory.

    Attributes
    ----------
    time_s : ndarray, shape (n,)
        Sample times in seconds, ``k * dt_s``.
    q_rad, qd_rad_s, qdd_rad_s2 : ndarray, shape (n, 6)
        Desired position (rad), velocity (rad/s) and acceleration (rad/s^2).
    config : TrajectoryConfig
        The parameters that produced it.
    """

    time_s: NDArray[np.float64]
    q_rad: NDArray[np.float64]
    qd_rad_s: NDArray[np.float64]
    qdd_rad_s2: NDArray[np.float64]
    config: TrajectoryConfig


def smoothstep_window(time_s: NDArray[np.float64], *, duration_s: float,
                      ramp_s: float) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                              NDArray[np.float64]]:
    """C2 window and its first two time derivatives.

    The edges are the quintic smoothstep ``p(x) = 10x^3 - 15x^4 + 6x^5``
    with ``x = t / ramp_s`` (rising) and ``x = (T - t) / ramp_s`` (falling);
    ``p`` has zero first and second derivatives at x = 0 and x = 1.

    Returns
    -------
    w, w_dot_1_s, w_ddot_1_s2 : ndarray
        Window (dimensionless), its derivative (1/s) and second derivative (1/s^2).
    """
    t = np.asarray(time_s, dtype=np.float64)
    rise = np.clip(t / ramp_s, 0.0, 1.0)
    fall = np.clip((duration_s - t) / ramp_s, 0.0, 1.0)
    # Outside the edges p' and p'' are zero, and the clipped x gives p(0) = 0 or p(1) = 1.
    in_rise = (t > 0.0) & (t < ramp_s)
    in_fall = (t > duration_s - ramp_s) & (t < duration_s)

    def p(x):
        return x ** 3 * (10.0 + x * (-15.0 + 6.0 * x))

    def dp(x):
        return 30.0 * x ** 2 * (1.0 - x) ** 2

    def ddp(x):
        return 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x)

    w = p(rise) * p(fall)
    # d/dt of x_rise is 1/ramp, of x_fall is -1/ramp; the edges never overlap
    # (ramp_s <= T/2), so at most one factor differs from 1 at any t.
    w_dot = np.where(in_rise, dp(rise) / ramp_s, 0.0) - np.where(in_fall, dp(fall) / ramp_s, 0.0)
    w_ddot = (np.where(in_rise, ddp(rise), 0.0) + np.where(in_fall, ddp(fall), 0.0)) / ramp_s ** 2
    return w, w_dot, w_ddot


def evaluate(config: TrajectoryConfig, time_s: NDArray[np.float64]
             ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Evaluate the trajectory analytically at arbitrary times.

    Parameters
    ----------
    config : TrajectoryConfig
        Trajectory parameters.
    time_s : array_like, shape (n,)
        Times in seconds (values outside ``[0, T]`` give the rest pose).

    Returns
    -------
    q_rad, qd_rad_s, qdd_rad_s2 : ndarray, shape (n, 6)
        Position (rad), velocity (rad/s), acceleration (rad/s^2).
    """
    t = np.atleast_1d(np.asarray(time_s, dtype=np.float64))
    amp = np.radians(np.asarray(config.amplitudes_deg))                # (n_joints, K)
    omega = np.broadcast_to(2.0 * np.pi * np.asarray(config.frequencies_hz), amp.shape)  # (n_joints, K)
    phase = np.asarray(config.phases_rad)                              # (n_joints, K)
    arg = t[:, None, None] * omega[None, :, :] + phase[None, :, :]     # (n, n_joints, K)
    sin, cos = np.sin(arg), np.cos(arg)
    s = np.einsum("jk,njk->nj", amp, sin)
    s_dot = np.einsum("jk,njk->nj", amp * omega, cos)
    s_ddot = -np.einsum("jk,njk->nj", amp * omega ** 2, sin)
    w, w_dot, w_ddot = smoothstep_window(t, duration_s=config.duration_s, ramp_s=config.ramp_s)
    w, w_dot, w_ddot = w[:, None], w_dot[:, None], w_ddot[:, None]
    q = np.radians(np.asarray(config.q0_deg))[None, :] + w * s
    qd = w_dot * s + w * s_dot
    qdd = w_ddot * s + 2.0 * w_dot * s_dot + w * s_ddot
    return q, qd, qdd


def amplitude_bound_rad(config: TrajectoryConfig) -> NDArray[np.float64]:
    """Per-joint bound on ``|q - q0|`` in rad: the sum of the absolute amplitudes."""
    return np.radians(np.abs(np.asarray(config.amplitudes_deg)).sum(axis=1))


def check_within_limits(config: TrajectoryConfig, position_limits_rad: NDArray[np.float64],
                        *, margin_rad: float = 0.0) -> None:
    """Raise unless ``q0 +- bound`` lies inside the joint limits minus a margin.

    Parameters
    ----------
    config : TrajectoryConfig
        Trajectory parameters.
    position_limits_rad : array_like, shape (6, 2)
        Lower and upper joint limits in rad.
    margin_rad : float, keyword-only
        Required distance from each limit in rad.

    Raises
    ------
    InvalidParameter
        Naming the first joint whose range would be left.
    """
    limits = np.asarray(position_limits_rad, dtype=np.float64)      # +-inf: a joint without range
    if np.isnan(limits).any():
        raise InvalidParameter("position_limits_rad: expected numbers or +-inf, got nan")
    n = config.n_joints
    if limits.shape != (n, 2):
        raise InvalidParameter(
            f"position_limits_rad: expected shape ({n}, 2), got {limits.shape}")
    q0 = np.radians(np.asarray(config.q0_deg))
    bound = amplitude_bound_rad(config)
    low, high = q0 - bound, q0 + bound
    for j in range(n):
        if low[j] < limits[j, 0] + margin_rad or high[j] > limits[j, 1] - margin_rad:
            room = min(q0[j] - limits[j, 0], limits[j, 1] - q0[j]) - margin_rad
            raise InvalidParameter(
                f"config: joint {j + 1} spans [{low[j]:.4f}, {high[j]:.4f}] rad (q0 +- its peak excursion "
                f"{bound[j]:.4f} rad), outside limits [{limits[j, 0]:.4f}, {limits[j, 1]:.4f}] rad minus margin "
                f"{margin_rad:g}: at most {max(room, 0.0):.4f} rad of excursion fit (trajectory.amplitude_scale, "
                f"trajectory.peak_deg or trajectory.q0_deg)")


def multisine_trajectory(config: TrajectoryConfig | None = None, *,
                         position_limits_rad: NDArray[np.float64] | None = None
                         ) -> Trajectory:
    """Sample the multi-sine test trajectory at the control period.

    Parameters
    ----------
    config : TrajectoryConfig, optional
        Parameters; the defaults give a 4 s, four-component (0.5-3 Hz) motion
        of 6-10 deg per joint around a non-singular pose.
    position_limits_rad : array_like, shape (6, 2), keyword-only, optional
        When given, the amplitude bound is checked against these limits.

    Returns
    -------
    Trajectory
        Arrays of shape (T/dt + 1, 6) in rad, rad/s, rad/s^2.

    Examples
    --------
    >>> traj = multisine_trajectory()
    >>> traj.q_rad.shape
    (4001, 6)
    >>> bool(abs(traj.qd_rad_s[0]).max() == 0.0 and abs(traj.qdd_rad_s2[-1]).max() == 0.0)
    True
    """
    config = TrajectoryConfig() if config is None else config
    if not isinstance(config, TrajectoryConfig):
        raise InvalidType(f"config: expected TrajectoryConfig, got {type(config).__name__}")
    if position_limits_rad is not None:
        check_within_limits(config, position_limits_rad)
    # linspace makes the last sample exactly T, where the window is exactly 0.
    time_s = np.linspace(0.0, config.duration_s, config.n_samples)
    q, qd, qdd = evaluate(config, time_s)
    for arr in (time_s, q, qd, qdd):
        arr.setflags(write=False)
    return Trajectory(time_s=time_s, q_rad=q, qd_rad_s=qd, qdd_rad_s2=qdd, config=config)
