"""What the controller measures: encoder quantization, velocity differencing, delay.

* Encoders are 17-bit absolute encoders on the MOTOR shaft (paper, Sec. IV),
  so one count is ``2 pi / 2^17`` rad of motor angle and ``2 pi / (2^17 N)``
  rad of joint angle.  :func:`quantize` rounds to the nearest count
  (mid-tread; a counting encoder floors, which only adds a constant
  half-count bias of < 5e-7 rad).
* Velocity is the backward difference of the quantized position, optionally
  smoothed by a first-order low-pass ``v_f[k] = a v_f[k-1] + (1 - a) v[k]``
  with ``a = exp(-2 pi f_c dt)`` (pole-matched image of ``1 / (1 + s / w_c)``,
  unit DC gain).
* :class:`DelayLine` delays a vector signal by a fixed number of samples
  (computation delay), in a preallocated ring buffer.

The stateful objects are workspaces: build them once, then call ``update`` /
``push`` every control period; those calls allocate nothing when ``out=`` is
given.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.paper import ENCODER_BITS
from ilc_analysis.arguments import as_float_array, nonneg_int, positive_float, positive_int

__all__ = ["encoder_resolution_rad", "quantize", "VelocityEstimator", "DelayLine"]


def encoder_resolution_rad(gear_ratios: Sequence[float], *,
                           bits: int = ENCODER_BITS) -> NDArray[np.float64]:
    """Joint-side resolution of motor-side encoders, ``2 pi / (2^bits N)``.

    Parameters
    ----------
    gear_ratios : sequence of float
        Gear ratio N per joint (> 0).
    bits : int, keyword-only
        Encoder bits per motor revolution (17 in the paper).

    Returns
    -------
    ndarray
        One count in joint radians, per joint (rad).

    Examples
    --------
    >>> float(encoder_resolution_rad([80.0])[0])  # doctest: +ELLIPSIS
    5.99...e-07
    """
    gears = as_float_array("gear_ratios", gear_ratios, positive=True)
    n_bits = positive_int("bits", bits)
    return 2.0 * math.pi / (float(2 ** n_bits) * gears)


def quantize(q_rad: NDArray[np.float64], resolution_rad: NDArray[np.float64], *,
             out: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """Round joint angles to whole encoder counts: ``res * rint(q / res)``.

    Parameters
    ----------
    q_rad : ndarray, shape (..., n)
        True joint angles (rad).
    resolution_rad : ndarray, shape (n,)
        One count per joint (rad), from :func:`encoder_resolution_rad`.
    out : ndarray, keyword-only, optional
        Preallocated result (may be ``q_rad`` itself); written in place.

    Returns
    -------
    ndarray
        Quantized angles (rad); ``out`` when given.  Error per entry is at
        most half a count.
    """
    out = np.divide(q_rad, resolution_rad, out=out)
    np.rint(out, out=out)
    np.multiply(out, resolution_rad, out=out)
    return out


class VelocityEstimator:
    """Backward-difference velocity, optionally first-order low-pass filtered.

    Parameters
    ----------
    n_joints : int
        Signal width.
    dt_s : float
        Sample period (s).
    cutoff_hz : float, keyword-only, optional
        Low-pass cutoff (Hz); ``None`` gives the raw difference.

    Notes
    -----
    Call :meth:`reset` with the initial position before the first
    :meth:`update`, so the first difference is zero instead of ``q / dt``.
    """

    def __init__(self, n_joints: int, dt_s: float, *, cutoff_hz: float | None = None) -> None:
        self.n_joints = positive_int("n_joints", n_joints)
        self.dt_s = positive_float("dt_s", dt_s)
        self.cutoff_hz = None if cutoff_hz is None else positive_float("cutoff_hz", cutoff_hz)
        #: Filter pole a (0 without filter).
        self.pole = 0.0 if self.cutoff_hz is None else math.exp(-2.0 * math.pi * self.cutoff_hz * self.dt_s)
        self._q_prev = np.zeros(self.n_joints)
        self._v = np.zeros(self.n_joints)
        self._raw = np.zeros(self.n_joints)

    def reset(self, q0_rad: NDArray[np.float64], *,
              v0_rad_s: NDArray[np.float64] | None = None) -> None:
        """Set the previous position (rad) and the filter state (rad/s, default 0)."""
        self._q_prev[:] = q0_rad
        self._v[:] = 0.0 if v0_rad_s is None else v0_rad_s

    def update(self, q_rad: NDArray[np.float64], *,
               out: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """Take the new position sample (rad) and return the velocity estimate (rad/s).

        ``(q[k] - q[k-1]) / dt``, then ``a v[k-1] + (1 - a) raw`` when filtered.
        """
        np.subtract(q_rad, self._q_prev, out=self._raw)
        self._raw /= self.dt_s
        self._q_prev[:] = q_rad
        if self.cutoff_hz is None:
            self._v[:] = self._raw
        else:
            self._v *= self.pole
            self._raw *= 1.0 - self.pole
            self._v += self._raw
        if out is None:
            return self._v.copy()
        out[:] = self._v
        return out


class DelayLine:
    """Fixed delay of ``delay_samples`` for a vector signal: ``y[k] = x[k - d]``.

    Parameters
    ----------
    n_channels : int
        Signal width.
    delay_samples : int
        Delay d >= 0 in samples (0 passes the input through).
    initial : array_like, keyword-only, optional
        Output for the first d pushes (default zeros).
    """

    def __init__(self, n_channels: int, delay_samples: int, *,
                 initial: NDArray[np.float64] | None = None) -> None:
        self.n_channels = positive_int("n_channels", n_channels)
        self.delay_samples = nonneg_int("delay_samples", delay_samples)
        self._buf = np.zeros((max(self.delay_samples, 1), self.n_channels))
        self._idx = 0
        self.reset(initial)

    def reset(self, initial: NDArray[np.float64] | None = None) -> None:
        """Fill the line with ``initial`` (default zeros)."""
        if initial is None:
            self._buf[:] = 0.0
        else:
            init = as_float_array("initial", initial)
            if init.shape not in ((), (self.n_channels,)):
                raise InvalidParameter(
                    f"initial: expected shape ({self.n_channels},), got {init.shape}")
            self._buf[:] = init
        self._idx = 0

    def push(self, x: NDArray[np.float64], *,
             out: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """Insert ``x[k]`` and return ``x[k - d]`` (into ``out`` when given)."""
        if out is None:
            out = np.empty(self.n_channels)
        if self.delay_samples == 0:
            out[:] = x
            return out
        slot = self._buf[self._idx]
        out[:] = slot
        slot[:] = x
        self._idx += 1
        if self._idx == self.delay_samples:
            self._idx = 0
        return out
