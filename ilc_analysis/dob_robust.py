"""Beyond the paper: the largest DOB cutoff that keeps the sampled loop stable.

The paper tuned the cutoffs "by trial and error".  Here the sampled PD + DOB
loop of :mod:`ilc_analysis.sampled` is checked for an inertia ratio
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

Largest cutoff
--------------
Cutoffs are scanned on a log grid from ``f_min_hz`` to just below the
Nyquist frequency; the largest stable cutoff is the upper end of the first
stable stretch, refined by bisection to a relative ``rtol``.  A later
stretch where stability returns is flagged (``regains_above``), not used.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray
from scipy.optimize import brentq

from . import paper
from .dob import design_q
from .exceptions import InvalidParameter
from .loops import PdGains, paper_gains
from .properties import Verdict
from .sampled import DOB_METHODS, LoopFactor, discretize_dob, loop_factor
from .validation import as_float, nonneg_int, positive_float, positive_int

__all__ = [
    "crossing_alphas", "alpha_stability_interval", "robust_stability", "LoopMargins", "loop_margins",
    "CutoffBound", "max_stable_cutoff", "JointCutoff", "CutoffReport", "cutoff_report", "MarginSweep",
    "margin_sweep", "DEFAULT_PHASE_MARGIN_DEG",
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


@dataclass(frozen=True)
class LoopMargins:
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
    >>> from ilc_analysis.loops import PdGains
    >>> from ilc_analysis.dob import design_q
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


# ------------------------------------------------------------ largest cutoff
@dataclass(frozen=True)
class CutoffBound:
    """The largest DOB cutoff of one joint meeting a criterion.

    Attributes
    ----------
    kp, kd : float
        PD gains.
    order : int
        Order of Q.
    dt_s : float
        Sampling period in s.
    alpha_min, alpha_max : float
        Inertia-ratio interval.
    delay_samples : int
    method : str
        DOB discretization.
    max_stable_cutoff_hz : float or None
        Upper end of the first robustly stable stretch of cutoffs (None
        when even ``f_min_hz`` is unstable).
    stable_bracket_hz : tuple or None
        (last stable, first unstable) cutoff after bisection.
    phase_margin_deg : float
        Required worst-case phase margin of the second criterion.
    max_pm_cutoff_hz : float or None
        Largest cutoff (first stretch) that is robustly stable with a worst
        phase margin >= ``phase_margin_deg``.
    limited_by_nyquist : bool
        The stable stretch reaches the top of the scan (just below Nyquist).
    regains_above : bool
        Some scanned cutoff above the bound is stable again.
    critical_alpha : float or None
        The alpha at which stability is lost just above the bound.
    """

    kp: float
    kd: float
    order: int
    dt_s: float
    alpha_min: float
    alpha_max: float
    delay_samples: int
    method: str
    max_stable_cutoff_hz: float | None
    stable_bracket_hz: tuple[float, float] | None
    phase_margin_deg: float
    max_pm_cutoff_hz: float | None
    limited_by_nyquist: bool
    regains_above: bool
    critical_alpha: float | None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"kp": self.kp, "kd": self.kd, "order": self.order, "dt_s": self.dt_s,
                "alpha_min": self.alpha_min, "alpha_max": self.alpha_max, "delay_samples": self.delay_samples,
                "method": self.method, "max_stable_cutoff_hz": self.max_stable_cutoff_hz,
                "stable_bracket_hz": None if self.stable_bracket_hz is None else list(self.stable_bracket_hz),
                "phase_margin_deg": self.phase_margin_deg, "max_pm_cutoff_hz": self.max_pm_cutoff_hz,
                "limited_by_nyquist": self.limited_by_nyquist, "regains_above": self.regains_above,
                "critical_alpha": self.critical_alpha}


def _first_stretch(ok: Callable[[float], bool], grid: FloatArray, rtol: float, *,
                   flags: Sequence[bool] | None = None) -> tuple[float | None, tuple[float, float] | None, bool, bool]:
    """(upper end, bracket, reaches top, regains above) of the first stretch where ``ok`` holds.

    ``flags`` (optional) are ``ok`` already evaluated on ``grid`` (the batched screen)."""
    flags = [ok(float(f)) for f in grid] if flags is None else list(flags)
    if not flags[0]:
        return None, None, False, any(flags)
    fails = [i for i, f in enumerate(flags) if not f]
    if not fails:
        return float(grid[-1]), None, True, False
    i = fails[0]
    lo, hi = float(grid[i - 1]), float(grid[i])
    while hi - lo > rtol * lo:
        mid = float(np.sqrt(lo * hi))
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo, (lo, hi), False, any(flags[i + 1:])


def _critical_alpha(fac: LoopFactor, lo: float, hi: float) -> float:
    """The alpha in [lo, hi] (ends or crossings) with the largest spectral radius."""
    cands = [lo, hi] + [float(a) for a in crossing_alphas(fac) if lo <= a <= hi]
    return max(cands, key=lambda a: _rho(fac, 1.0 / a))


#: Inertia ratios of the unstable-witness screen: both ends and this many geometric points between.
_SCREEN_POINTS = 7
#: A screened spectral radius above 1 + this is a certain instability (eigenvalues are accurate to
#: ~1e-7 at the double poles of critical damping, see CROSSING_TOL); closer to 1 the exact test decides.
_SCREEN_MARGIN = 1e-6


def _screen_unstable(facs: Sequence[LoopFactor], lo: float, hi: float) -> NDArray[np.bool_]:
    """Per loop: certainly unstable somewhere in [lo, hi] (one batched eigenvalue call over loops and ratios).

    A spectral radius > 1 at a sampled ratio is a witness: the exact test of :func:`robust_stability`
    then fails too (an unstable end, or a crossing between a stable end and the witness).  False means
    "not decided here", never "stable"."""
    betas = 1.0 / np.geomspace(lo, hi, _SCREEN_POINTS) if hi > lo else np.array([1.0 / lo])
    by_shape: dict[int, list[int]] = {}
    for k, fac in enumerate(facs):
        by_shape.setdefault(fac.a0.shape[0], []).append(k)
    out = np.zeros(len(facs), dtype=bool)
    for idx in by_shape.values():
        a0 = np.stack([facs[k].a0 for k in idx])
        m = np.stack([facs[k].b_plant[:, :1] @ facs[k].k_state[:1] for k in idx])
        mats = a0[:, None] + betas[None, :, None, None] * m[:, None]
        rho = np.max(np.abs(np.linalg.eigvals(mats)), axis=(1, 2))
        out[idx] = rho > 1.0 + _SCREEN_MARGIN
    return out


class _CutoffMemo:
    """Loops, exact stability verdicts and worst phase margins of one joint, per cutoff (each computed once)."""

    def __init__(self, fac_at: Callable[[float], LoopFactor], lo: float, hi: float) -> None:
        self.fac_at, self.lo, self.hi = fac_at, lo, hi
        self.facs: dict[float, LoopFactor] = {}
        self.stable_at: dict[float, bool] = {}
        self.pm_at: dict[float, float] = {}

    def fac(self, f: float) -> LoopFactor:
        if f not in self.facs:
            self.facs[f] = self.fac_at(f)
        return self.facs[f]

    def screen(self, fs: Sequence[float]) -> None:
        """Mark the cutoffs the batched screen proves unstable (the rest stay undecided)."""
        todo = [f for f in fs if f not in self.stable_at]
        for f, bad in zip(todo, _screen_unstable([self.fac(f) for f in todo], self.lo, self.hi)):
            if bad:
                self.stable_at[f] = False

    def stable(self, f: float) -> bool:
        if f not in self.stable_at:
            self.screen([f])
        if f not in self.stable_at:
            self.stable_at[f] = robust_stability(self.fac(f), alpha_min=self.lo, alpha_max=self.hi).holds
        return self.stable_at[f]

    def worst_pm(self, f: float) -> float:
        if f not in self.pm_at:
            self.pm_at[f] = _worst_phase_margin(self.fac(f), self.lo, self.hi)
        return self.pm_at[f]


def max_stable_cutoff(gains: PdGains, *, order: int = 2, dt_s: float = paper.SAMPLING_PERIOD_S,
                      alpha_min: float = 1.0, alpha_max: float = 1.0, delay_samples: int = 0,
                      phase_margin_deg: float = DEFAULT_PHASE_MARGIN_DEG, method: str = "tustin",
                      f_min_hz: float = 0.5, n_grid: int = 40, rtol: float = 1e-4) -> CutoffBound:
    """Largest Butterworth cutoff keeping the sampled loop stable for all alpha (module docstring).

    The grid is first screened in one batched eigenvalue call (:func:`_screen_unstable`); only the
    cutoffs it does not prove unstable get the exact test, and every cutoff's loop, verdict and phase
    margin is computed once for both criteria.  The answers are those of the exact test alone.

    Parameters
    ----------
    gains : PdGains
    order : int, keyword-only
        Order of Q (>= 2).
    dt_s : float, keyword-only
        Sampling period in s.
    alpha_min, alpha_max : float, keyword-only
        Interval of M_true / M_nominal.
    delay_samples : int, keyword-only
        Computation delay in samples.
    phase_margin_deg : float, keyword-only
        Required worst-case phase margin (degrees) of the second bound.
    method : {"tustin", "zoh"}, keyword-only
        DOB discretization.
    f_min_hz, n_grid, rtol : keyword-only
        Scan from ``f_min_hz`` to 0.999 x Nyquist on ``n_grid`` log points;
        bisection to relative width ``rtol``.

    Returns
    -------
    CutoffBound
    """
    n = positive_int("order", order)
    t = positive_float("dt_s", dt_s)
    lo, hi = _alpha_range(alpha_min, alpha_max)
    d = nonneg_int("delay_samples", delay_samples)
    pm_req = as_float("phase_margin_deg", phase_margin_deg)
    if method not in DOB_METHODS:
        raise InvalidParameter(f"method: expected one of {DOB_METHODS}, got {method!r}")
    f_top = 0.999 * 0.5 / t
    grid = np.geomspace(positive_float("f_min_hz", f_min_hz), f_top, positive_int("n_grid", n_grid))

    memo = _CutoffMemo(lambda f: loop_factor(gains, discretize_dob(design_q(n, f), dt_s=t, method=method),
                                             dt_s=t, delay_samples=d), lo, hi)
    memo.screen([float(f) for f in grid])
    with_pm = lambda f: memo.stable(f) and memo.worst_pm(f) >= pm_req  # noqa: E731
    stable_flags = [memo.stable(float(f)) for f in grid]
    f_st, bracket, top, regains = _first_stretch(memo.stable, grid, rtol, flags=stable_flags)
    f_pm = _first_stretch(with_pm, grid, rtol)[0]
    crit = _critical_alpha(memo.fac(bracket[1]), lo, hi) if bracket is not None else None
    return CutoffBound(gains.kp, gains.kd, n, t, lo, hi, d, method, f_st, bracket, pm_req, f_pm, top, regains, crit)


@dataclass(frozen=True)
class JointCutoff:
    """One joint: its bound and the margins at its given (paper's) cutoff."""

    joint: int
    bound: CutoffBound
    cutoff_hz: float | None
    margins: LoopMargins | None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"joint": self.joint, "kp": self.bound.kp, "kd": self.bound.kd, "cutoff_hz": self.cutoff_hz,
                "max_stable_cutoff_hz": self.bound.max_stable_cutoff_hz,
                "max_pm_cutoff_hz": self.bound.max_pm_cutoff_hz, "bound": self.bound.to_dict(),
                "margins_at_cutoff": None if self.margins is None else self.margins.to_dict()}


@dataclass(frozen=True)
class CutoffReport:
    """Bounds for several joints (the ``ctilc dob --max-cutoff`` result)."""

    joints: tuple[JointCutoff, ...]

    @property
    def given_cutoffs_stable(self) -> bool:
        """Every joint's given cutoff (where there is one) is robustly stable."""
        return all(j.margins is None or j.margins.robust.holds for j in self.joints)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        b = self.joints[0].bound
        return {"order": b.order, "dt_s": b.dt_s, "alpha_min": b.alpha_min, "alpha_max": b.alpha_max,
                "delay_samples": b.delay_samples, "method": b.method, "phase_margin_deg": b.phase_margin_deg,
                "given_cutoffs_stable": self.given_cutoffs_stable, "joints": [j.to_dict() for j in self.joints]}


def cutoff_report(*, gains: Sequence[PdGains] | None = None, cutoffs_hz: Sequence[float | None] | None = None,
                  order: int = 2, dt_s: float = paper.SAMPLING_PERIOD_S, alpha_min: float = 1.0,
                  alpha_max: float = 1.0, delay_samples: int = 0,
                  phase_margin_deg: float = DEFAULT_PHASE_MARGIN_DEG, method: str = "tustin",
                  n_grid: int = 40, rtol: float = 1e-4) -> CutoffReport:
    """:func:`max_stable_cutoff` per joint, and :func:`loop_margins` at each given cutoff.

    With ``gains`` None the paper's six joints and (``cutoffs_hz`` None)
    the paper's cutoffs are used.  ``n_grid`` and ``rtol`` are the scan of
    :func:`max_stable_cutoff` (``--quick`` reports use 20 and 1e-3).
    """
    if gains is None:
        gains = paper_gains()
        cutoffs_hz = paper.DOB_CUTOFF_HZ if cutoffs_hz is None else cutoffs_hz
    cutoffs = list(cutoffs_hz) if cutoffs_hz is not None else [None] * len(gains)
    if len(cutoffs) != len(gains):
        raise InvalidParameter(f"cutoffs_hz: expected {len(gains)} values (one per joint), got {len(cutoffs)}")
    out = []
    for j, (g, fc) in enumerate(zip(gains, cutoffs), start=1):
        bound = max_stable_cutoff(g, order=order, dt_s=dt_s, alpha_min=alpha_min, alpha_max=alpha_max,
                                  delay_samples=delay_samples, phase_margin_deg=phase_margin_deg, method=method,
                                  n_grid=n_grid, rtol=rtol)
        margins = None
        if fc is not None:
            fac = loop_factor(g, discretize_dob(design_q(order, fc), dt_s=dt_s, method=method), dt_s=dt_s,
                              delay_samples=delay_samples)
            margins = loop_margins(fac, alpha_min=alpha_min, alpha_max=alpha_max, cutoff_hz=float(fc))
        out.append(JointCutoff(j, bound, None if fc is None else float(fc), margins))
    return CutoffReport(tuple(out))


@dataclass(frozen=True)
class MarginSweep:
    """Margins over a range of cutoffs for one joint (the margin-vs-cutoff figure)."""

    kp: float
    kd: float
    cutoffs_hz: FloatArray
    robust: NDArray[np.bool_]
    phase_margin_deg: FloatArray       # alpha = 1; nan where unstable
    worst_phase_margin_deg: FloatArray  # over [alpha_min, alpha_max]; nan where not robustly stable
    alpha_min: float
    alpha_max: float
    delay_samples: int

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (nan as None)."""
        clean = lambda a: [None if not np.isfinite(x) else float(x) for x in a]  # noqa: E731
        return {"kp": self.kp, "kd": self.kd, "cutoffs_hz": self.cutoffs_hz.tolist(), "robust": self.robust.tolist(),
                "phase_margin_deg": clean(self.phase_margin_deg),
                "worst_phase_margin_deg": clean(self.worst_phase_margin_deg),
                "alpha_min": self.alpha_min, "alpha_max": self.alpha_max, "delay_samples": self.delay_samples}


def margin_sweep(gains: PdGains, cutoffs_hz: Any, *, order: int = 2, dt_s: float = paper.SAMPLING_PERIOD_S,
                 alpha_min: float = 1.0, alpha_max: float = 1.0, delay_samples: int = 0,
                 method: str = "tustin") -> MarginSweep:
    """:func:`loop_margins` at each of ``cutoffs_hz`` (Hz)."""
    fs = np.atleast_1d(np.asarray(cutoffs_hz, dtype=np.float64))
    rob, pm, worst = [], [], []
    for f in fs:
        fac = loop_factor(gains, discretize_dob(design_q(order, f), dt_s=dt_s, method=method), dt_s=dt_s,
                          delay_samples=delay_samples)
        m = loop_margins(fac, alpha_min=alpha_min, alpha_max=alpha_max, cutoff_hz=float(f))
        rob.append(m.robust.holds)
        pm.append(np.nan if m.phase_margin_deg is None else m.phase_margin_deg)
        worst.append(np.nan if m.worst_phase_margin_deg is None else m.worst_phase_margin_deg)
    return MarginSweep(gains.kp, gains.kd, fs, np.array(rob), np.array(pm), np.array(worst),
                       float(alpha_min), float(alpha_max), int(delay_samples))
