"""Beyond the paper: the largest DOB cutoff that keeps the sampled loop stable.

The paper tuned the cutoffs "by trial and error".  Here the sampled PD + DOB
loop of :mod:`ilc_analysis.dob.sampled_loop` is checked for an inertia ratio
alpha = M_true / M_nominal anywhere in [alpha_min, alpha_max] and a
computation delay of d samples.

Robust stability in alpha, exactly
----------------------------------
The loop depends on alpha only through the plant's input gain
beta = 1/alpha, affinely: A(beta) = A0 + beta M (:class:`LoopFactor`).  The
eigenvalues move continuously with beta, so the loop is stable for every
beta in [beta_min, beta_max] iff it is stable at one of them and no
eigenvalue reaches |z| = 1 in between.  A real matrix with an eigenvalue z
on the unit circle also has z-bar = 1/z (or z = +/-1, z^2 = 1): a pair of
eigenvalues with lambda_i lambda_j = 1, i.e. det(A(beta) (x) A(beta) - I) = 0
(the eigenvalues of a Kronecker product are the products of eigenvalues).
That is a quadratic eigenvalue problem in beta,

    (A0 (x) A0 - I) + beta (A0 (x) M + M (x) A0) + beta^2 (M (x) M),

solved by a companion linearization (a generalized eigenproblem of size
2 n^2).  Its real positive eigenvalues contain every crossing beta; pairs
with lambda_i lambda_j = 1 off the circle (0.5 and 2) are spurious and are
discarded by checking the eigenvalues of A(beta) there.  So the answer is
exact up to eigenvalue accuracy, not a grid of alpha.

Margins
-------
Broken at the plant input (where beta acts), the loop gain is
L(z) = -beta H(z) with H from :meth:`LoopFactor.open_loop`.  The phase
margin at a crossover |L| = 1 is the phase distance pi - |arg L| (a
perturbation e^{j phi} with |phi| below it cannot reach -1 there); the
delay margin is the phase lag arg L + pi divided by the crossover
frequency, in seconds.  Over alpha in [alpha_min, alpha_max], arg L does
not depend on beta and the crossovers are where |H| = alpha, so the worst
phase margin is the smallest phase distance where alpha_min <= |H| <=
alpha_max (on a log grid of 2000 frequencies, crossings refined by Brent's
method: the phase changes by < 0.05 deg between grid points on the paper's
loops).

The largest stable cutoff built on these tests is in :mod:`ilc_analysis.dob.cutoff`.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray
from scipy.optimize import brentq

from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.systems.properties import Verdict
from ilc_analysis.dob.sampled_loop import LoopFactor
from ilc_analysis.arguments import positive_float
from ilc_analysis.results import ShortRepr

__all__ = [
    "crossing_alphas", "alpha_stability_interval", "robust_stability", "LoopMargins", "loop_margins",
    "DEFAULT_PHASE_MARGIN_DEG",
]

FloatArray = NDArray[np.float64]

DEFAULT_PHASE_MARGIN_DEG = 30.0
#: |z| within this of 1 at a candidate beta makes it a genuine crossing.
#: Eigenvalues of the loop matrices are accurate to ~1e-13 at simple
#: eigenvalues and ~1e-7 at the double ones of critical damping; spurious
#: candidates (lambda_i lambda_j = 1 off the circle) sit >= 1e-3 away.
CROSSING_TOL = 1e-6
_N_FREQ = 2000
_THETA_MIN = 1e-5          # rad/sample: 0.0016 Hz at T = 1 ms


# ------------------------------------------------------- stability in alpha
def _rho(fac: LoopFactor, beta: float) -> float:
    return float(np.max(np.abs(sla.eigvals(fac.a(beta)))))


def _candidate_betas(fac: LoopFactor) -> FloatArray:
    """Real positive roots beta of det(A(beta) (x) A(beta) - I) (module docstring)."""
    # A diagonal similarity (balancing A(1)) leaves every eigenvalue of every
    # A(beta) unchanged and brings the entries (kd/T ~ 1e5 next to T^2/2 ~
    # 1e-7) to one scale, so the pencil's singularity test below is relative.
    _, (sc, _) = sla.matrix_balance(fac.a(1.0), permute=False, separate=True)
    a0 = fac.a0 * sc[None, :] / sc[:, None]
    m = (fac.b_plant[:, 0] / sc)[:, None] @ (fac.k_state[0] * sc)[None, :]
    n2 = a0.shape[0] ** 2
    k0 = np.kron(a0, a0) - np.eye(n2)
    k1 = np.kron(a0, m) + np.kron(m, a0)
    k2 = np.kron(m, m)
    z, i = np.zeros((n2, n2)), np.eye(n2)
    lhs = np.block([[z, i], [-k0, -k1]])
    rhs = np.block([[i, z], [z, k2]])
    ab = sla.eig(lhs, rhs, right=False, homogeneous_eigvals=True)
    num, den = ab[0], ab[1]
    scale = np.linalg.norm(lhs) + np.linalg.norm(rhs)
    if np.any((np.abs(num) < 1e-10 * scale) & (np.abs(den) < 1e-10 * scale)):
        return _candidate_betas_scan(fac)        # singular pencil: a beta-independent reciprocal pair
    finite = np.abs(den) > 1e-14 * np.abs(num)
    beta = num[finite] / den[finite]
    real = np.abs(beta.imag) <= 1e-8 * np.abs(beta)
    out = np.real(beta[real])
    return np.unique(out[out > 1e-12])


def _candidate_betas_scan(fac: LoopFactor) -> FloatArray:
    """Fallback: spectral-radius sign changes on a log grid of beta (1e-4 .. 1e4), refined."""
    grid = np.geomspace(1e-4, 1e4, 801)
    f = np.array([_rho(fac, b) - 1.0 for b in grid])
    idx = np.nonzero(np.sign(f[:-1]) != np.sign(f[1:]))[0]
    return np.array([brentq(lambda b: _rho(fac, b) - 1.0, grid[i], grid[i + 1], xtol=1e-14, rtol=1e-12)
                     for i in idx])


#: (weak reference to the last loop asked, its crossing betas): loop_margins asks twice per loop.
_LAST_CROSSINGS: list[Any] = [None, None]


def _crossing_betas(fac: LoopFactor) -> FloatArray:
    """Candidates at which A(beta) really has an eigenvalue on the unit circle (last loop's answer reused)."""
    ref = _LAST_CROSSINGS[0]
    if ref is not None and ref() is fac:
        return _LAST_CROSSINGS[1].copy()
    out = _crossing_betas_of(fac)
    _LAST_CROSSINGS[:] = [weakref.ref(fac), out]
    return out.copy()


def _crossing_betas_of(fac: LoopFactor) -> FloatArray:
    keep: list[float] = []
    for b in np.sort(_candidate_betas(fac)):
        if keep and b - keep[-1] <= 1e-7 * b:
            continue                              # the pairs (i, j) and (j, i) give the same beta
        if np.min(np.abs(np.abs(sla.eigvals(fac.a(b))) - 1.0)) < CROSSING_TOL:
            keep.append(float(b))
    return np.asarray(keep, dtype=np.float64)


def crossing_alphas(fac: LoopFactor) -> FloatArray:
    """Inertia ratios alpha at which a mode of the sampled loop is on the unit circle (ascending)."""
    return np.sort(1.0 / _crossing_betas(fac))


def alpha_stability_interval(fac: LoopFactor, *, alpha_ref: float = 1.0) -> tuple[float, float | None] | None:
    """The stretch of alpha around ``alpha_ref`` on which the loop stays stable.

    Returns
    -------
    (alpha_lo, alpha_hi) or None
        None when unstable at ``alpha_ref``; ``alpha_hi`` None means no
        upper limit (stable for every alpha >= alpha_ref); alpha_lo 0.0
        means no lower limit.
    """
    b_ref = 1.0 / positive_float("alpha_ref", alpha_ref)
    if _rho(fac, b_ref) >= 1.0:
        return None
    cr = _crossing_betas(fac)
    above, below = cr[cr > b_ref], cr[cr < b_ref]
    alpha_lo = float(1.0 / above[0]) if above.size else 0.0
    alpha_hi = float(1.0 / below[-1]) if below.size else None
    return alpha_lo, alpha_hi


def _alpha_range(alpha_min: Any, alpha_max: Any) -> tuple[float, float]:
    lo, hi = positive_float("alpha_min", alpha_min), positive_float("alpha_max", alpha_max)
    if hi < lo:
        raise InvalidParameter(f"alpha_max: expected a value >= alpha_min = {lo:g}, got {hi:g}")
    return lo, hi


def robust_stability(fac: LoopFactor, *, alpha_min: float, alpha_max: float) -> Verdict:
    """Stable for every alpha in [alpha_min, alpha_max]? (exact in alpha, module docstring)."""
    lo, hi = _alpha_range(alpha_min, alpha_max)
    b_lo, b_hi = 1.0 / hi, 1.0 / lo
    # A point interval needs no crossing search: stability at that alpha is the whole question.
    cr = _crossing_betas(fac) if hi > lo else np.empty(0)
    inside = cr[(cr >= b_lo) & (cr <= b_hi)]
    if inside.size:
        return Verdict(False, f"a mode reaches |z| = 1 at alpha = {1.0 / inside[-1]:.10g} in "
                              f"[{lo:g}, {hi:g}]", CROSSING_TOL)
    # Stability is constant between crossings; check both ends for safety.
    worst = max((_rho(fac, b), 1.0 / b) for b in (b_lo, b_hi))
    if worst[0] >= 1.0:
        return Verdict(False, f"spectral radius {worst[0]:.10g} >= 1 at alpha = {worst[1]:g}", CROSSING_TOL)
    return Verdict(True, f"stable for all alpha in [{lo:g}, {hi:g}]; largest spectral radius at the ends "
                         f"{worst[0]:.10g} (alpha = {worst[1]:g})", CROSSING_TOL)


# ------------------------------------------------------------------ margins
#: (weak reference to the last loop, its complex Schur form (T, c = k U, r = U^H b)).
_LAST_SCHUR: list[Any] = [None, None]


def _schur_form(fac: LoopFactor) -> tuple[NDArray[np.complex128], NDArray[np.complex128], NDArray[np.complex128]]:
    ref = _LAST_SCHUR[0]
    if ref is None or ref() is not fac:
        t, u = sla.schur(fac.a0.astype(complex), output="complex")
        _LAST_SCHUR[:] = [weakref.ref(fac), (t, fac.k_state[0] @ u, u.conj().T @ fac.b_plant[:, 0])]
    return _LAST_SCHUR[1]


def _h(fac: LoopFactor, theta: FloatArray) -> NDArray[np.complex128]:
    """H(e^{j theta}) = c (zI - T)^-1 r in the complex Schur form a0 = U T U^H (backward stable, no
    eigenvectors, so the double poles of critical damping are harmless; accurate near z = 1, no
    polynomials): one back substitution vectorised over the frequencies."""
    t, c, r = _schur_form(fac)
    z = np.exp(1j * np.atleast_1d(np.asarray(theta, dtype=np.float64)))
    n = t.shape[0]
    y = np.empty((n, z.size), dtype=complex)
    for i in range(n - 1, -1, -1):
        y[i] = (r[i] + t[i, i + 1:] @ y[i + 1:]) / (z - t[i, i])      # (zI - T) y = r, T upper
    return c @ y


def _crossovers(fac: LoopFactor, theta: FloatArray, mag: FloatArray, level: float) -> list[float]:
    """Frequencies (rad/sample) where |H| = level, refined by Brent's method."""
    g = np.log(mag) - np.log(level)
    idx = np.nonzero(np.sign(g[:-1]) != np.sign(g[1:]))[0]
    f = lambda th: float(np.log(np.abs(_h(fac, np.array([th]))[0])) - np.log(level))  # noqa: E731
    return [brentq(f, theta[i], theta[i + 1], xtol=1e-13, rtol=1e-12) for i in idx]


@dataclass(frozen=True, repr=False)
class LoopMargins(ShortRepr):
    """Stability margins of one sampled PD + DOB loop.

    Attributes
    ----------
    cutoff_hz : float or None
        DOB cutoff (None: PD only).
    delay_samples : int
    alpha_min, alpha_max : float
        The inertia-ratio interval checked.
    robust : Verdict
        Stable for every alpha in [alpha_min, alpha_max].
    alpha_interval : tuple or None
        (alpha_lo, alpha_hi) of stability around alpha = 1 (alpha_hi None:
        unbounded); None when unstable at alpha = 1.
    phase_margin_deg : float or None
        Phase distance at the crossover(s) for alpha = 1, in degrees.
    crossover_hz : float or None
        Crossover frequency (alpha = 1) with the smallest phase margin, Hz.
    delay_margin_s : float or None
        Extra loop delay tolerated at alpha = 1, seconds.
    worst_phase_margin_deg : float or None
        Smallest phase distance over alpha in [alpha_min, alpha_max], degrees.
    """

    cutoff_hz: float | None
    delay_samples: int
    alpha_min: float
    alpha_max: float
    robust: Verdict
    alpha_interval: tuple[float, float | None] | None
    phase_margin_deg: float | None
    crossover_hz: float | None
    delay_margin_s: float | None
    worst_phase_margin_deg: float | None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"cutoff_hz": self.cutoff_hz, "delay_samples": self.delay_samples, "alpha_min": self.alpha_min,
                "alpha_max": self.alpha_max, "robustly_stable": self.robust.holds, "reason": self.robust.reason,
                "alpha_interval": None if self.alpha_interval is None else list(self.alpha_interval),
                "phase_margin_deg": self.phase_margin_deg, "crossover_hz": self.crossover_hz,
                "delay_margin_s": self.delay_margin_s, "worst_phase_margin_deg": self.worst_phase_margin_deg}


def _grid_response(fac: LoopFactor) -> tuple[FloatArray, NDArray[np.complex128]]:
    theta = np.geomspace(_THETA_MIN, np.pi * (1 - 1e-9), _N_FREQ)
    return theta, _h(fac, theta)


def _lag_and_pm(fac: LoopFactor, th: float) -> tuple[float, float]:
    """(phase lag arg L + pi, phase distance pi - |arg L|) at ``th`` rad/sample (beta > 0 drops out)."""
    arg = float(np.angle(-_h(fac, np.array([th]))[0]))
    return arg + np.pi, np.pi - abs(arg)


def _worst_pm(fac: LoopFactor, lo: float, hi: float, theta: FloatArray, h: NDArray[np.complex128],
              crossings: dict[float, list[float]]) -> float:
    """Smallest phase distance (deg) where lo <= |H| <= hi; ``crossings`` caches crossovers per level."""
    mag = np.abs(h)
    band = (mag >= lo) & (mag <= hi)
    dists = list(np.pi - np.abs(np.angle(-h[band])))
    for level in sorted({lo, hi}):
        if level not in crossings:
            crossings[level] = _crossovers(fac, theta, mag, level)
        dists += [_lag_and_pm(fac, th)[1] for th in crossings[level]]
    return float(np.degrees(min(dists))) if dists else 180.0


def _phase_figures(fac: LoopFactor, lo: float, hi: float) -> tuple[float | None, float | None, float | None, float]:
    """(pm at alpha = 1 in deg, its crossover in Hz, delay margin in s, worst pm over [lo, hi] in deg)."""
    theta, h = _grid_response(fac)
    crossings = {1.0: _crossovers(fac, theta, np.abs(h), 1.0)}
    pm = cross = dm = None
    for th in crossings[1.0]:
        lag, dist = _lag_and_pm(fac, th)
        if pm is None or np.degrees(dist) < pm:
            pm, cross = float(np.degrees(dist)), float(th / (2 * np.pi * fac.dt_s))
        dm_here = lag / th * fac.dt_s
        dm = dm_here if dm is None else min(dm, dm_here)
    worst = _worst_pm(fac, lo, hi, theta, h, crossings)
    return pm, cross, (None if dm is None else float(dm)), worst


def _worst_phase_margin(fac: LoopFactor, lo: float, hi: float) -> float:
    """The last entry of :func:`_phase_figures` alone (the largest-cutoff criterion)."""
    theta, h = _grid_response(fac)
    return _worst_pm(fac, lo, hi, theta, h, {})


def loop_margins(fac: LoopFactor, *, alpha_min: float, alpha_max: float,
                 cutoff_hz: float | None = None) -> LoopMargins:
    """Robust-stability verdict, alpha interval and phase/delay margins of ``fac``.

    Examples
    --------
    >>> from ilc_analysis.systems.pd_loops import PdGains
    >>> from ilc_analysis.dob.observer import design_q
    >>> from ilc_analysis.dob.sampled_loop import loop_factor
    >>> fac = loop_factor(PdGains(3600, 120), design_q(2, 15.0), dt_s=1e-3, delay_samples=1)
    >>> m = loop_margins(fac, alpha_min=0.5, alpha_max=2.0, cutoff_hz=15.0)
    >>> m.robust.holds, round(m.worst_phase_margin_deg)
    (True, 29)
    """
    lo, hi = _alpha_range(alpha_min, alpha_max)
    robust = robust_stability(fac, alpha_min=lo, alpha_max=hi)
    interval = alpha_stability_interval(fac)
    pm, cross, dm, worst = _phase_figures(fac, lo, hi) if interval is not None else (None, None, None, None)
    return LoopMargins(cutoff_hz, fac.delay_samples, lo, hi, robust, interval, pm, cross, dm,
                       worst if robust.holds else None)
