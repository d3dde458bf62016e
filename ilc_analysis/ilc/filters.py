"""ILC filters: robust filters Q (causal or zero-phase Butterworth) and
learning filters L by plant inversion.

Conventions (derived in :mod:`proofs.ilc_error_propagation`): the update
of trial j+1 is

    v^{j+1}(k) = Q [ v^j(k) - L e^j(k+1) ],

with v = u_ILC (control-based) or r (command-based) and e = q~.  The
plant from v to e is P (G_bar or Gr_bar), with a *positive* sign, so the
trial-to-trial error operator is Q (1 - z L P).  Plant inversion that
honours the one-step advance is therefore L = (z P_nom)^{-1}; the
operator actually applied to the recorded error, K = z L = P_nom^{-1},
is non-causal by rel.deg(P_nom) samples — harmless, because the whole
trial is filtered offline between trials.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.signal as sig

from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.systems.operators import Advanced, inverse_zpk
from ilc_analysis.systems.properties import system_properties
from ilc_analysis.systems.sos_filter import checked_sos, sosfilt_last
from ilc_analysis.systems.lti import Lti, as_lti, series
from ilc_analysis.arguments import positive_float, positive_int
from ilc_analysis.results import ShortRepr

__all__ = ["RobustFilter", "robust_filter", "unit_filter", "learning_operator", "causality_requirement"]


@dataclass(frozen=True, repr=False)
class RobustFilter(ShortRepr):
    """A robust filter Q of the ILC.

    Attributes
    ----------
    order : int
        Butterworth order.
    cutoff_hz : float
        -3 dB cutoff in Hz (of the single pass).
    dt_s : float
        Sampling period in seconds.
    zero_phase : bool
        True for forward-backward filtering (|Q|^2, no phase).
    sos : ndarray
        Second-order sections of the single causal pass (scipy layout).
    causal : Lti
        The single causal pass Q1(z) as an Lti.
    """

    order: int
    cutoff_hz: float
    dt_s: float
    zero_phase: bool
    sos: np.ndarray
    causal: Lti

    def __post_init__(self) -> None:
        object.__setattr__(self, "sos", checked_sos(self.sos))      # checked once, not per call

    def magnitude_equivalent(self) -> Lti:
        """A causal system with the same magnitude on the unit circle as Q:
        Q1 for causal, Q1^2 for zero-phase (|Q1(z) Q1(1/z)| = |Q1|^2)."""
        return series(self.causal, self.causal) if self.zero_phase else self.causal

    def freqresp(self, w_rad_s: Any) -> np.ndarray:
        """Q(e^{jwT}): Q1 for causal, |Q1|^2 (real, >= 0) for zero-phase."""
        h = self.causal.freqresp(w_rad_s)
        return np.abs(h) ** 2 + 0j if self.zero_phase else h

    def apply(self, x: np.ndarray) -> np.ndarray:
        """Filter a whole trial (last axis): sosfilt, or sosfilt forward and
        backward with zero initial state (exactly the lifted F^T F)."""
        y = sosfilt_last(self.sos, x)                          # bit-for-bit sig.sosfilt(axis=-1)
        if self.zero_phase:
            y = sosfilt_last(self.sos, y[..., ::-1])[..., ::-1]
        return y

    def apply_transpose(self, x: np.ndarray) -> np.ndarray:
        """The transpose of :meth:`apply` as a lifted matrix."""
        if self.zero_phase:
            return self.apply(x)
        return sosfilt_last(self.sos, x[..., ::-1])[..., ::-1]


def robust_filter(order: int, cutoff_hz: float, dt_s: float, *, zero_phase: bool = False) -> RobustFilter:
    """Digital Butterworth low-pass (``scipy.signal.butter``, bilinear with prewarping).

    Parameters
    ----------
    order : int
        Filter order >= 1.
    cutoff_hz : float
        Cutoff in Hz, 0 < cutoff < Nyquist.
    dt_s : float
        Sampling period in seconds.
    zero_phase : bool, keyword-only
        Forward-backward (non-causal, zero phase) instead of causal.
    """
    n = positive_int("order", order)
    t = positive_float("dt_s", dt_s)
    fc = positive_float("cutoff_hz", cutoff_hz)
    if fc >= 0.5 / t:
        raise InvalidParameter(f"cutoff_hz: expected below the Nyquist frequency {0.5 / t:g} Hz, got {fc:g}")
    z, p, k = sig.butter(n, fc, btype="low", output="zpk", fs=1.0 / t)
    unit = sig.zpk2sos(z, p, 1.0, pairing="minimal")      # no added poles at 0
    sos = _scipy_sos(z, p, k, unit)
    causal = _realize_sos(_balanced_sos(z, p, k, unit), t)
    _check_butterworth(causal, n, fc, t)
    return RobustFilter(n, fc, t, bool(zero_phase), sos, causal)


def _scipy_sos(z: np.ndarray, p: np.ndarray, k: float, unit: np.ndarray) -> np.ndarray:
    """``scipy.signal.butter(..., output="sos")``: ``zpk2sos(z, p, k)`` (pairing "nearest").

    With as many zeros as poles and an even count, "nearest" and "minimal"
    pair the roots alike (they differ only in padding an odd count with a
    root at 0 and in a last lone real pole), and zpk2sos applies k last, to
    the first numerator: then the result is ``unit`` with that row scaled
    by k, bit for bit (tests/test_sweep_fast_paths.py), which saves one
    zpk2sos (~0.3 ms).  Otherwise zpk2sos is called.
    """
    if len(z) == len(p) and len(p) % 2 == 0 and len(p):
        sos = unit.copy()
        sos[0][:3] *= k
        return sos
    return sig.zpk2sos(z, p, k)


def _balanced_sos(z: np.ndarray, p: np.ndarray, k: float, unit: np.ndarray | None = None) -> np.ndarray:
    """Butterworth sections with the gain k spread evenly, |k|^(1/sections) each.

    scipy puts the whole gain into the first section (k ~ 1e-70 at order
    50, 20 Hz, 1 ms), whose numerator ``tf2ss`` then strips as "zero"
    (BadCoefficients): the realization collapsed to |Q| ~ 1e-41.  ``unit``:
    ``zpk2sos(z, p, 1.0, pairing="minimal")`` when already computed.
    """
    sos = sig.zpk2sos(z, p, 1.0, pairing="minimal") if unit is None else unit.copy()   # no added poles at 0
    share = abs(k) ** (1.0 / sos.shape[0])
    sos[:, :3] *= share
    sos[0, :3] *= np.sign(k)
    return sos


def _realize_sos(sos: np.ndarray, dt_s: float) -> Lti:
    """The cascade of second-order sections in state space (no high-degree polynomial)."""
    out: Lti | None = None
    for b, a in zip(sos[:, :3], sos[:, 3:]):
        if a[0] == 0.0 and b[0] == 0.0:     # the first-order section of an odd order
            b, a = b[1:], a[1:]
        sec = Lti(*sig.tf2ss(b, a), dt_s, "", "sos")
        out = sec if out is None else series(out, sec)
    assert out is not None
    return out.with_label("Q", method="butter")


def _check_butterworth(q: Lti, order: int, cutoff_hz: float, dt_s: float) -> None:
    """Refuse a realization whose magnitude is not the digital Butterworth's.

    Reference: |Q(e^{jwT})| = 1/sqrt(1 + (tan(wT/2)/tan(wc T/2))^(2n)) (the
    analog Butterworth after the prewarped bilinear map).  Checked at DC
    (1 to 1e-9), at the cutoff (1/sqrt 2 to 1e-6) and at 0.25, 0.5, 2 and 4
    times the cutoff below Nyquist (to 1e-6 absolute).  The tolerances are
    far above the roundoff of a correct cascade (~3e-11 measured at order
    50, against scipy's sosfreqz) and far below the error of a broken one (|Q| ~ 1e-41).
    """
    f_hz = np.array([0.0, cutoff_hz] + [r * cutoff_hz for r in (0.25, 0.5, 2.0, 4.0) if r * cutoff_hz < 0.5 / dt_s])
    ratio = np.tan(np.pi * f_hz * dt_s) / np.tan(np.pi * cutoff_hz * dt_s)
    with np.errstate(over="ignore"):        # ratio^(2n) -> inf: the expected |Q| is 0
        expected = 1.0 / np.sqrt(1.0 + ratio ** (2 * order))
    got = np.abs(q.freqresp(2.0 * np.pi * f_hz))
    err = np.abs(got - expected)
    tol = np.where(f_hz == 0.0, 1e-9, 1e-6)
    if not np.all(np.isfinite(got)) or np.any(err > tol):
        worst = int(np.argmax(err / tol))
        raise InvalidParameter(
            f"order, cutoff_hz: expected a Butterworth Q of order {order} realizable at "
            f"{cutoff_hz:g} Hz, T = {dt_s:g} s, got |Q| = {got[worst]:.3g} at {f_hz[worst]:g} Hz instead of "
            f"{expected[worst]:.6g} (error {err[worst]:.3g})")


def unit_filter(dt_s: float) -> RobustFilter:
    """Q = 1 (no robust filter): ``order = 0``, ``cutoff_hz = inf``.

    Parameters
    ----------
    dt_s : float
        Sampling period in seconds.
    """
    t = positive_float("dt_s", dt_s)
    one = Lti(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[1.0]], t, "Q=1", "identity")
    return RobustFilter(0, float("inf"), t, False, np.array([[1.0, 0.0, 0.0, 1.0, 0.0, 0.0]]), one)


def learning_operator(plant_nominal: Any, *, variant: str = "derived") -> Advanced:
    """K = z L applied to the recorded error e^j(k), by plant inversion.

    Parameters
    ----------
    plant_nominal : Lti or convertible
        Minimum-phase discrete nominal plant (G_bar or Gr_bar).
    variant : {"derived", "printed"}, keyword-only
        "derived": L = (z P)^{-1}, so K = P^{-1} and z L P = 1.
        "printed": the paper's L = P^{-1}, so K = z P^{-1} and z L P = z.

    Returns
    -------
    Advanced
        z^m times a causal system.
    """
    p = as_lti(plant_nominal)
    props = system_properties(p)
    if not props.minimum_phase.holds:
        raise InvalidParameter(f"plant_nominal: expected a minimum-phase plant to invert, got {props.minimum_phase.reason}")
    inv = inverse_zpk(props.zeros, props.poles, p.gain(), dt_s=p.dt_s)
    if variant == "derived":
        return inv
    if variant == "printed":
        return Advanced(inv.causal, inv.advance + 1)
    raise InvalidParameter(f"variant: expected 'derived' or 'printed', got {variant!r}")


def causality_requirement(plant_relative_degree: int, *, variant: str = "derived") -> int:
    """Smallest rel. degree of Q making Q z L causal (a proper operator on e(k)).

    Q z L = Q K with K improper by r (derived) or r + 1 (printed), where r
    is the plant's relative degree: Q must have relative degree >= that.
    """
    extra = {"derived": 0, "printed": 1}.get(variant)
    if extra is None:
        raise InvalidParameter(f"variant: expected 'derived' or 'printed', got {variant!r}")
    return int(plant_relative_degree) + extra
