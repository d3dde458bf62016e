"""The largest DOB cutoff that keeps the sampled loop robustly stable (and meets a phase margin), per joint.

Built on the exact robust-stability test in the inertia ratio and the loop margins of
:mod:`ilc_analysis.dob.robust` (split from it: one concept per module).

Cutoffs are scanned on a log grid from ``f_min_hz`` to just below the
Nyquist frequency; the largest stable cutoff is the upper end of the first
stable stretch, refined by bisection to a relative ``rtol``.  A later
stretch where stability returns is flagged (``regains_above``), not used.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from ilc_analysis import paper
from ilc_analysis.dob.observer import design_q
# the robust-stability kernels of the sibling module (same concept family, not public API)
from ilc_analysis.dob.robust import (DEFAULT_PHASE_MARGIN_DEG, LoopMargins, _alpha_range, _rho, _worst_phase_margin,
                         crossing_alphas, loop_margins, robust_stability)
from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.systems.pd_loops import PdGains, paper_gains
from ilc_analysis.dob.sampled_loop import DOB_METHODS, LoopFactor, discretize_dob, loop_factor
from ilc_analysis.arguments import as_float, nonneg_int, positive_float, positive_int
from ilc_analysis.results import ShortRepr
from ilc_analysis.compute.blas_threads import small_matrix_blas

__all__ = ["CutoffBound", "max_stable_cutoff", "JointCutoff", "CutoffReport", "cutoff_report", "MarginSweep",
           "margin_sweep"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, repr=False)
class CutoffBound(ShortRepr):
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


@small_matrix_blas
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


@dataclass(frozen=True, repr=False)
class JointCutoff(ShortRepr):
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


@dataclass(frozen=True, repr=False)
class CutoffReport(ShortRepr):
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


@small_matrix_blas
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


@dataclass(frozen=True, repr=False)
class MarginSweep(ShortRepr):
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


@small_matrix_blas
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
