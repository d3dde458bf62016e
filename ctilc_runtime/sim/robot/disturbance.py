"""External joint disturbance tau_d of eq. (1): repetitive plus non-repetitive.

* Repetitive part: a deterministic function of time, identical in every
  trial -- per joint ``a_i (sin(2 pi f1 t + phi_i1) + r sin(2 pi f2 t + phi_i2))``.
  ILC can learn it (what DOB leaves of it).
* Non-repetitive part: zero-mean band-limited noise, different in every
  trial and reproducible: drawn from ``np.random.default_rng((seed, trial))``
  as random Fourier coefficients on the bins 0 < f <= band, transformed back
  with an inverse real FFT and scaled to the requested RMS per joint.  It
  sets the floor that ILC cannot go below.

A whole trial is generated at once as arrays (no per-step allocation later).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ilc_analysis.exceptions import InvalidParameter, InvalidType
from ilc_analysis.paper import N_JOINTS
from ilc_analysis.arguments import as_float_array, nonneg_int, positive_float, positive_int

__all__ = ["DisturbanceConfig", "DisturbanceTrial", "disturbance_trial", "default_phases_rad"]

_PHASES_RAD = ((0.3, 1.9), (2.2, 0.7), (4.1, 2.9), (1.1, 5.0), (5.5, 3.6), (3.3, 0.2))


def default_phases_rad(n_joints: int) -> tuple[tuple[float, float], ...]:
    """Phases of the repetitive sinusoids: the RA605's six, continued deterministically for more joints."""
    extra = tuple(((2.399963 * k) % (2 * np.pi), (3.883222 * k) % (2 * np.pi)) for k in range(6, n_joints))
    return (_PHASES_RAD + extra)[:n_joints]


@dataclass(frozen=True)
class DisturbanceConfig:
    """Parameters of the external disturbance tau_d.

    Defaults: repetitive amplitudes of 1-2 % of the joints' peak torque
    (1.5 N m on joints 1-2 down to 0.05 N m on joint 6), which through
    ``M0^-1 / kp`` give tracking errors of a few 0.01 deg without DOB;
    non-repetitive RMS about 20 % of that, band-limited to 10 Hz (inside the
    DOB bandwidth, so DOB attenuates part of it, but ILC cannot learn it).

    Parameters
    ----------
    repetitive_amplitude_nm : 6 floats
        Amplitude a_i of the first sinusoid per joint (N m), >= 0.
    repetitive_frequencies_hz : 2 floats
        f1, f2 (Hz), > 0.
    second_harmonic_ratio : float
        r, amplitude of the second sinusoid relative to the first.
    repetitive_phases_rad : 6 x 2 floats
        Phases per joint (rad).
    nonrepetitive_rms_nm : 6 floats
        RMS of the noise per joint (N m), >= 0.
    nonrepetitive_band_hz : float
        Upper edge of the noise band (Hz), > 0.
    seed : int
        Base seed; trial j uses ``default_rng((seed, j))``.
    """

    repetitive_amplitude_nm: tuple[float, ...] = (1.5, 1.5, 0.8, 0.15, 0.1, 0.05)
    repetitive_frequencies_hz: tuple[float, float] = (1.0, 4.0)
    second_harmonic_ratio: float = 0.5
    repetitive_phases_rad: tuple[tuple[float, float], ...] = _PHASES_RAD
    nonrepetitive_rms_nm: tuple[float, ...] = (0.3, 0.3, 0.15, 0.03, 0.02, 0.01)
    nonrepetitive_band_hz: float = 10.0
    seed: int = 0

    @property
    def n_joints(self) -> int:
        """Joints of the arm (the rows of the phases; every per-joint list has this length)."""
        return len(self.repetitive_phases_rad)

    def __post_init__(self) -> None:
        phases = as_float_array("repetitive_phases_rad", self.repetitive_phases_rad)
        n = phases.shape[0] if phases.ndim == 2 else 0       # one row of phases per joint
        for name in ("repetitive_amplitude_nm", "nonrepetitive_rms_nm"):
            arr = as_float_array(name, getattr(self, name))
            if arr.shape != (n,) or np.any(arr < 0.0):
                raise InvalidParameter(f"{name}: expected {n} values >= 0, got {arr}")
        freqs = as_float_array("repetitive_frequencies_hz", self.repetitive_frequencies_hz,
                               positive=True)
        if freqs.shape != (2,):
            raise InvalidParameter(
                f"repetitive_frequencies_hz: expected 2 values, got shape {freqs.shape}")
        if phases.shape != (n, 2) or n < 1:
            raise InvalidParameter(
                f"repetitive_phases_rad: expected shape ({n}, 2), got {phases.shape}")
        as_float_array("second_harmonic_ratio", self.second_harmonic_ratio)
        positive_float("nonrepetitive_band_hz", self.nonrepetitive_band_hz)
        nonneg_int("seed", self.seed)

    @classmethod
    def none(cls, n_joints: int = N_JOINTS) -> "DisturbanceConfig":
        """A configuration with tau_d = 0."""
        zeros = (0.0,) * n_joints
        return cls(repetitive_amplitude_nm=zeros, nonrepetitive_rms_nm=zeros,
                   repetitive_phases_rad=default_phases_rad(n_joints))


@dataclass(frozen=True, eq=False)
class DisturbanceTrial:
    """tau_d of one trial sampled at ``k * dt_s``; all arrays (n, 6) in N m, read-only.

    Attributes
    ----------
    time_s : ndarray, shape (n,)
        Sample times (s).
    repetitive_nm, nonrepetitive_nm, total_nm : ndarray, shape (n, 6)
        The two parts and their sum (N m, joint side).
    trial : int
        0-based trial index used for the seed.
    config : DisturbanceConfig
        Parameters.
    """

    time_s: NDArray[np.float64]
    repetitive_nm: NDArray[np.float64]
    nonrepetitive_nm: NDArray[np.float64]
    total_nm: NDArray[np.float64]
    trial: int
    config: DisturbanceConfig


def _repetitive(config: DisturbanceConfig, time_s: NDArray[np.float64]) -> NDArray[np.float64]:
    f1, f2 = config.repetitive_frequencies_hz
    phase = np.asarray(config.repetitive_phases_rad)
    amp = np.asarray(config.repetitive_amplitude_nm)
    t = time_s[:, None]
    wave = (np.sin(2.0 * np.pi * f1 * t + phase[:, 0])
            + config.second_harmonic_ratio * np.sin(2.0 * np.pi * f2 * t + phase[:, 1]))
    return amp * wave


def _band_limited_noise(config: DisturbanceConfig, n_samples: int, dt_s: float,
                        trial: int) -> NDArray[np.float64]:
    rng = np.random.default_rng((config.seed, trial))
    freqs = np.fft.rfftfreq(n_samples, d=dt_s)
    band = (freqs > 0.0) & (freqs <= config.nonrepetitive_band_hz)
    if not np.any(band):
        raise InvalidParameter(
            f"nonrepetitive_band_hz: band (0, {config.nonrepetitive_band_hz:g}] Hz holds no "
            f"frequency bin of a {n_samples * dt_s:g} s record")
    nj = config.n_joints
    spectrum = np.zeros((freqs.size, nj), dtype=np.complex128)
    n_band = int(band.sum())
    spectrum[band] = rng.standard_normal((n_band, nj)) + 1j * rng.standard_normal((n_band, nj))
    noise = np.fft.irfft(spectrum, n=n_samples, axis=0)
    rms = np.sqrt(np.mean(noise ** 2, axis=0))
    return noise * (np.asarray(config.nonrepetitive_rms_nm) / rms)


def disturbance_trial(config: DisturbanceConfig | None = None, *, n_samples: int, dt_s: float,
                      trial: int) -> DisturbanceTrial:
    """Generate tau_d for one whole trial.

    Parameters
    ----------
    config : DisturbanceConfig, optional
        Parameters (defaults when omitted).
    n_samples : int, keyword-only
        Number of samples (e.g. ``Trajectory.time_s.size``).
    dt_s : float, keyword-only
        Sample period (s), normally the control period (ZOH-held).
    trial : int, keyword-only
        0-based trial index: same index, same noise; other index, other noise.

    Returns
    -------
    DisturbanceTrial
        Read-only arrays of shape (n_samples, 6) in N m.

    Examples
    --------
    >>> a = disturbance_trial(n_samples=1000, dt_s=1e-3, trial=0)
    >>> b = disturbance_trial(n_samples=1000, dt_s=1e-3, trial=1)
    >>> bool((a.repetitive_nm == b.repetitive_nm).all()), bool((a.total_nm == b.total_nm).all())
    (True, False)
    """
    config = DisturbanceConfig() if config is None else config
    if not isinstance(config, DisturbanceConfig):
        raise InvalidType(f"config: expected DisturbanceConfig, got {type(config).__name__}")
    n = positive_int("n_samples", n_samples)
    dt = positive_float("dt_s", dt_s)
    index = nonneg_int("trial", trial)
    time_s = np.arange(n) * dt
    rep = _repetitive(config, time_s)
    if np.any(np.asarray(config.nonrepetitive_rms_nm) > 0.0):
        nonrep = _band_limited_noise(config, n, dt, index)
    else:
        nonrep = np.zeros((n, config.n_joints))
    total = rep + nonrep
    for arr in (time_s, rep, nonrep, total):
        arr.setflags(write=False)
    return DisturbanceTrial(time_s=time_s, repetitive_nm=rep, nonrepetitive_nm=nonrep,
                            total_nm=total, trial=index, config=config)
