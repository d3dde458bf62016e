"""Certified H-infinity / L-infinity norms as verified intervals.

SLICOT AB13DD (``control.linfnorm``) returns the peak gain to within its
tolerance, *not* an upper bound: on the paper's joint-3 control-based
operator it came out 1e-9..4e-8 (relative) below the true peak.  Here the
norm is an interval ``[lower, upper]``:

* ``lower`` is a largest singular value actually evaluated at a frequency:
  at 0, Nyquist, AB13DD's peak frequency and the grid's peak (the warm
  start), then at the frequencies the level tests point at.
* ``upper`` is ``level_upper`` plus what the realization as given may hide
  above it.  ``level_upper`` is a level gamma verified by the level test:
  gamma is not a singular value of H at any frequency iff the pencil below
  has no eigenvalue on the unit circle (imaginary axis for continuous time);
  together with ``lower < gamma`` (continuity: sigma_max(H) < gamma at one
  frequency, hence everywhere) this proves ``||H||_inf < gamma`` for the
  system the floating-point computation saw.  The evaluator's first-order
  roundoff bound (:meth:`SigmaEvaluator.roundoff_terms
  <ilc_analysis.norms.kernels.SigmaEvaluator.roundoff_terms>`: the backward
  errors of the Schur form, of the transformed B and C, of the triangular
  solves and of the products) bounds how far that system is from the one
  given; it is added where sigma_max may reach the level (the peak and the
  frequencies the final pencil points at), and sigma_max + bound must stay
  below ``upper`` on the check grid (:func:`_hidden`).  ``roundoff`` is the
  largest bound over the check frequencies (the slack of the cross-checks).
  On an order-11 loop of the paper's arm (cond(A - e^{j theta} I) ~ 3e14)
  the level test alone, bisected to a 1e-12 gap, verified a gamma 3.6e-12
  (relative) *below* a 40-digit evaluation of the given matrices, with a
  normwise roundoff figure of 8.5e-9 reported beside it; now 2.3e-9 is added
  (tests/test_norm_as_given.py).

The level-set iteration (Boyd and Balakrishnan 1990; Bruinsma and Steinbuch
1990): test gamma = max(AB13DD, grid peak) (1 + :data:`LEVEL_STEP`), with
sigma_max at 0, Nyquist and both warm frequencies evaluated in the same
batch as that test's probes; where a test finds eigenvalues near the
boundary, sigma_max is evaluated at their frequencies and at the midpoints
between consecutive ones (one batched evaluation), which raises ``lower``
above gamma wherever gamma was below the peak, and the next gamma is
``lower (1 + LEVEL_STEP)``; where it finds them on the boundary without a
larger value (a flat or very sharp peak at roundoff level) the step grows
x4.  One pencil solve per step: on 123 of the 132 paper loops the first
level is verified, on the others the second (AB13DD's value was up to
~4e-8 below the peak).  Once verified, gamma is bisected towards ``lower``
only if the gap exceeds :data:`TARGET_GAP` (or, for a norm of roundoff,
half the absolute slack).

The level-gamma pencil, with C and D scaled by 1/gamma (so the level is 1)
and v = [x; q; u]:  discrete  lambda E v = F v,

    E = [[I, 0, 0], [C'C, A', C'D], [0, 0, 0]],
    F = [[A, 0, B], [0, I, 0], [-D'C, -B', I - D'D]],

(x+ = A x + B u and the adjoint q = z (A' q + C' y) closed by
u = H~ y); continuous: E = diag(I, I, 0), F = [[A, 0, B], [-C'C, -A', -C'D],
[-D'C, -B', I - D'D]].  The realization is diagonally balanced first
(power-of-two similarity, exact in floating point: it hides nothing).  MIMO
systems are accepted (:func:`certified_hinf`).

sigma_max is evaluated on the complex Schur form A = U T U^H: one
triangular solve per frequency (O(n^2)), many frequencies at once as one
back substitution vectorised over them
(:class:`~ilc_analysis.norms.kernels.SigmaEvaluator`).  A dense SISO grid,
evaluated by an independent route (:func:`hessenberg_freqresp`: Hessenberg
form and Gaussian elimination), is reported beside the interval: the grid
can only miss a peak, so it must not exceed ``upper``; AB13DD must lie in
the interval; otherwise the result fails closed (:attr:`NormResult.disagreement`).

Speed (benchmarks/hinf_speed.py): the previous iteration refined
every window the level test pointed at by a bounded Brent maximization
(~40 % of its time) and bisected gamma to a 1e-12 gap; the level-set steps
above need no scalar optimizer.  On the 132 paper loops ``linf_norm`` (grid
and AB13DD cross-checks included) went from 2.3-2.5 to 1.7 CPU-ms per loop,
1.85x a plain level-set bisection measured in the same run.  The public
functions run with BLAS on one thread
(:func:`~ilc_analysis.compute.blas_threads.small_matrix_blas`).

References
----------
S. Boyd, V. Balakrishnan and P. Kabamba, Math. Control Signals Systems 2 (1989) 207-219;
S. Boyd and V. Balakrishnan, Systems & Control Letters 15 (1990) 1-7;
N. A. Bruinsma and M. Steinbuch, Systems & Control Letters 14 (1990) 287-293;
SLICOT AB13DD (Benner, Sima and Voigt).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import control
import numpy as np
from numpy.typing import NDArray

from ilc_analysis.compute.blas_threads import small_matrix_blas
from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.norms.grid import _frequency_grid, _grid_peak, grid_norm, hessenberg_freqresp
from ilc_analysis.norms.kernels import SigmaEvaluator, balance, level_pencil, pencil_eigvals
from ilc_analysis.systems.operators import Advanced
from ilc_analysis.systems.lti import as_lti
from ilc_analysis.results import ShortRepr

__all__ = ["NormResult", "certified_hinf", "linf_norm", "grid_norm", "TARGET_GAP", "GRID_REL_SLACK",
           "GRID_ABS_SLACK", "hessenberg_freqresp", "LEVEL_STEP"]

TARGET_GAP = 1e-6
# Two evaluations of the same realization (batched Hessenberg solves, SVD)
# differ by roundoff, ~1e-13 relative for the loops here; 1e-9 leaves margin.
GRID_REL_SLACK = 1e-9
# Near-zero norms (exact inversion on the nominal plant) are pure roundoff,
# ~1e-12; an absolute 1e-9 cannot change a verdict about "< 1".
GRID_ABS_SLACK = 1e-9
# A pencil eigenvalue is "on the unit circle" when | |alpha| - |beta| | <=
# CIRCLE_TOL max(|alpha|, |beta|).  QZ is backward stable: well separated
# eigenvalues carry errors ~ 1e-15 times the pencil norm; 1e-8 is far above
# that, and an eigenvalue that roundoff could have moved off the circle is
# caught anyway by evaluating sigma_max at every eigenvalue within BAND
# (and between consecutive ones).
CIRCLE_TOL = 1e-8
BAND = 1e-2
#: First level tried above the warm value, relative: twice AB13DD's tolerance (1e-10), and 20x the
#: evaluation roundoff of the paper's loops (<= 5e-12 relative against 40-digit mpmath), so that the
#: first level test is decisive, not a coin toss at roundoff level.
LEVEL_STEP = 2e-10
_MAX_ITER = 80


@dataclass(frozen=True, repr=False)
class NormResult(ShortRepr):
    """A certified L-infinity norm as a verified interval.

    Attributes
    ----------
    value : float
        The verified upper bound (``upper``); ``inf`` when not verified.
    peak_rad_s, peak_hz : float
        Frequency where ``lower`` was evaluated.
    grid_value, grid_peak_hz : float
        Peak over the independent dense grid and where it is.
    tol : float
        Relative tolerance passed to AB13DD.
    method : str
        How the interval was obtained.
    lower, upper : float
        ``lower <= ||H||_inf <= upper`` for the realization as given;
        ``lower`` is evaluated (it may exceed the norm by ``roundoff``),
        ``upper = level_upper + roundoff``.
    verified : bool
        The upper bound passed the level test.
    verified_by : str
        Text naming the verification.
    ab13dd_value : float
        AB13DD's claim (NaN when it failed).
    roundoff : float
        First-order bound of the evaluation error of sigma_max (absolute), over the check
        frequencies and the peak: what floating point can hide of the system as given.
    level_upper : float
        The level gamma the pencil test verified (``upper`` before ``roundoff`` is added).
    """

    value: float
    peak_rad_s: float
    peak_hz: float
    grid_value: float
    grid_peak_hz: float
    tol: float
    method: str = "level-set iteration on the level-gamma pencil"
    lower: float = float("nan")
    upper: float = float("nan")
    verified: bool = False
    verified_by: str = ""
    ab13dd_value: float = float("nan")
    roundoff: float = 0.0
    level_upper: float = float("nan")

    @property
    def slack(self) -> float:
        """Absolute slack of the cross-checks: max(GRID_ABS_SLACK, evaluation roundoff bound)."""
        return max(GRID_ABS_SLACK, self.roundoff)

    @property
    def relative_gap(self) -> float:
        """(upper - lower) / upper (0 for a zero norm)."""
        if not np.isfinite(self.upper):
            return float("inf")
        return 0.0 if self.upper == 0 else (self.upper - self.lower) / self.upper

    @property
    def grid_consistent(self) -> bool:
        """The independent grid never exceeds the verified upper bound (beyond roundoff)."""
        return bool(self.grid_value <= self.upper * (1.0 + GRID_REL_SLACK) + self.slack)

    @property
    def ab13dd_consistent(self) -> bool:
        """AB13DD's claim lies in [lower, upper] widened by the certified precision TARGET_GAP."""
        if not np.isfinite(self.ab13dd_value):
            return True      # AB13DD failed: nothing to disagree with
        return bool(self.lower * (1 - TARGET_GAP) - self.slack <= self.ab13dd_value
                    <= self.upper * (1 + TARGET_GAP) + self.slack)

    @property
    def disagreement(self) -> str:
        """Empty when every method agrees; else the reason to fail closed."""
        if not self.verified:
            return f"upper bound not verified ({self.verified_by})"
        if not self.grid_consistent:
            return (f"methods disagree: grid peak {self.grid_value:.10g} above the verified upper bound "
                    f"{self.upper:.10g}")
        if not self.ab13dd_consistent:
            return (f"methods disagree: AB13DD {self.ab13dd_value:.10g} outside the verified interval "
                    f"[{self.lower:.10g}, {self.upper:.10g}]")
        if not _gap_ok(self.upper, self.lower, self.roundoff):
            return f"interval too wide: relative gap {self.relative_gap:.3g} > {TARGET_GAP:g}"
        return ""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        d = asdict(self)
        d.update(grid_consistent=self.grid_consistent, ab13dd_consistent=self.ab13dd_consistent,
                 relative_gap=self.relative_gap)
        return {k: (v if not isinstance(v, float) or np.isfinite(v) else None) for k, v in d.items()}


#: The evaluator of the certificate (the name the tests and earlier code use).
_Sigma = SigmaEvaluator


def _gap_ok(upper: float, lower: float, roundoff: float) -> bool:
    """The interval is as narrow as certified: upper - lower <= TARGET_GAP upper + the cross-checks' slack
    max(GRID_ABS_SLACK, roundoff) + the roundoff added to the verified level."""
    return bool(upper - lower <= TARGET_GAP * upper + max(GRID_ABS_SLACK, roundoff) + roundoff)


def _w_max(dt_s: float | None) -> float:
    return np.pi / dt_s if dt_s is not None else np.inf


def _boundary_eigs(a, b, c, d, gamma: float, dt_s: float | None) -> tuple[NDArray, NDArray]:
    """Pencil eigenvalues at level gamma near the boundary: (relative distance, frequency rad/s)."""
    e, f = level_pencil(a, b, c / gamma, d / gamma, dt_s is not None)
    alpha, beta = pencil_eigvals(f, e)
    fin = np.abs(beta) > 1e-14 * np.maximum(np.abs(alpha), 1e-300)
    lam = alpha[fin] / beta[fin]
    if dt_s is not None:
        dist = np.abs(np.abs(lam) - 1.0) / np.maximum(np.abs(lam), 1.0)
        w = np.abs(np.angle(lam)) / dt_s
    else:
        dist = np.abs(lam.real) / (1.0 + np.abs(lam))
        w = np.abs(lam.imag)
    keep = dist < BAND
    return dist[keep], w[keep]


def _probe_points(w_rad_s: NDArray, dt_s: float | None) -> NDArray:
    """The boundary eigenvalues' frequencies and the midpoints between consecutive ones (and the ends
    0 and Nyquist): where gamma is below sigma_max, a midpoint of two crossings lies where it is above."""
    ends = [0.0, np.pi / dt_s] if dt_s is not None else [0.0]
    w = np.sort(np.concatenate([ends, np.clip(w_rad_s, 0.0, _w_max(dt_s))]))
    return np.concatenate([w, 0.5 * (w[1:] + w[:-1])])


def _level_test(a, b, c, d, sigma: _Sigma, gamma: float, best: tuple[float, float],
                extra: NDArray | None = None) -> tuple[bool, tuple, NDArray, tuple | None]:
    """(gamma verified as an upper bound, improved (lower, w), the frequencies of the pencil's eigenvalues
    within BAND of the boundary, the roundoff terms evaluated or None): one pencil solve, one batched
    evaluation.  With ``extra`` (the first test: the warm start's frequencies and the check grid) the
    evaluation is :meth:`~SigmaEvaluator.roundoff_terms` there and at the probes, (w, bound, sigma_max),
    which the upper end reuses when this test verifies the level."""
    dist, w = _boundary_eigs(a, b, c, d, gamma, sigma.dt_s)
    terms = None
    if w.size or extra is not None:
        pts = _probe_points(w, sigma.dt_s) if w.size else np.zeros(0)
        if extra is None:
            vals = sigma(pts)
        else:
            pts = np.concatenate([pts, extra])
            bound, vals = sigma.roundoff_terms(pts)
            terms = (pts, bound, vals)
        i = int(np.argmax(vals))
        best = max(best, (float(vals[i]), float(pts[i])))
    verified = bool(not np.any(dist <= CIRCLE_TOL) and best[0] < gamma)
    return verified, best, w, terms


def _ab13dd(a, b, c, d, dt_s: float | None, tol: float) -> tuple[float, float]:
    try:
        value, peak = control.linfnorm(control.ss(a, b, c, d, 0 if dt_s is None else dt_s), tol=tol)
        return float(value), float(peak)
    except Exception:  # noqa: BLE001 - AB13DD failing is reported as NaN, never trusted
        return float("nan"), float("nan")


def _start_points(dt_s: float | None, ab_w: float, grid_w: float) -> NDArray:
    """0, Nyquist (1e12 rad/s in continuous time), AB13DD's and the grid's peak frequencies."""
    nyq = _w_max(dt_s)
    pts = [0.0, nyq if np.isfinite(nyq) else 1e12]
    return np.asarray(pts + [float(min(max(x, 0.0), nyq)) for x in (ab_w, grid_w) if np.isfinite(x)])


def _start(sigma: _Sigma, ab: tuple[float, float], grid: tuple[float, float]) -> tuple[float, float]:
    """The warm start: sigma_max evaluated at :func:`_start_points` in one batched evaluation (and on a
    64-point grid if that is all zero): (value, w)."""
    pts = _start_points(sigma.dt_s, ab[1], grid[1])
    vals = sigma(pts)
    i = int(np.argmax(vals))
    best = (float(vals[i]), float(pts[i]))
    if best[0] == 0.0 and not (np.isfinite(ab[0]) and ab[0] > 0):
        w = _frequency_grid(sigma.dt_s, 64)
        vals = sigma(w)
        best = max(best, (float(np.max(vals)), float(w[int(np.argmax(vals))])))
    return best


def _next_gamma(gamma: float, hi: float, lo: float, best: tuple, step: float, raised: bool) -> tuple[float, float]:
    """(next level, next step) of :func:`_level_set`."""
    if not np.isfinite(hi):
        if raised and best[0] >= gamma:          # sigma_max found above gamma: restart just above it
            return best[0] * (1 + step), step
        step *= 4.0                              # boundary eigenvalues without a larger value: widen
        return max(gamma, best[0]) * (1 + step), step
    if hi - lo > 0.25 * TARGET_GAP * hi:         # verified, gap too wide: bisect
        return 0.5 * (lo + hi), step
    return best[0] * (1 + 0.5 * TARGET_GAP), step


def _level_set(a, b, c, d, sigma: _Sigma, ab: tuple[float, float],
               grid: tuple[float, float]) -> tuple[float, tuple, int, NDArray, tuple | None]:
    """Level tests from the warm start until one verifies with the target gap: (level_upper or inf, best,
    tests, the frequencies where the pencil at level_upper comes near the boundary, the first test's
    roundoff terms when that test gave level_upper, else None).

    The first level is LEVEL_STEP above the larger of AB13DD's and the grid's values; sigma_max at the
    start points (:func:`_start_points`) and the roundoff terms on the check grid are evaluated with that
    test's probes (one batch).  Without either value (AB13DD failed, no grid value) the start points are
    evaluated first (:func:`_start`).

    The gap: TARGET_GAP relative, or half the absolute GRID_ABS_SLACK (a near-zero norm of roundoff, e.g.
    exact inversion on the nominal plant: bisecting a level of 1e-13 further says nothing)."""
    hi, step, failed_at, near, kept = float("inf"), LEVEL_STEP, 0.0, np.zeros(0), None
    warm = max((x for x in (ab[0], grid[0]) if np.isfinite(x)), default=0.0)
    best = (0.0, 0.0)
    extra = np.concatenate([_start_points(sigma.dt_s, ab[1], grid[1]), _frequency_grid(sigma.dt_s, 64)])
    if not warm > 0.0:
        best, extra = _start(sigma, ab, grid), None
    gamma = max(best[0], warm) * (1 + step)
    for it in range(1, _MAX_ITER + 1):
        ok, new, w_near, terms = _level_test(a, b, c, d, sigma, gamma, best, extra)
        extra = None
        raised, best = new[0] > best[0], new
        if ok and gamma < hi:
            hi, near, kept = gamma, w_near, terms
        elif not ok:
            failed_at = max(failed_at, gamma)
        if np.isfinite(hi) and hi - best[0] <= TARGET_GAP * hi + 0.5 * GRID_ABS_SLACK:
            return hi, best, it, near, kept
        gamma, step = _next_gamma(gamma, hi, max(best[0], failed_at), best, step, raised)
        if step > 1e3:
            break
    return hi, best, _MAX_ITER, near, kept


def _as_matrices(a: Any, b: Any, c: Any, d: Any) -> tuple[NDArray, ...]:
    mats = [np.atleast_2d(np.asarray(x, float)) for x in (a, b, c, d)]
    a_, b_, c_, d_ = mats
    n = a_.shape[0] if a_.size else 0
    if a_.size == 0:
        a_, b_, c_ = np.zeros((0, 0)), np.zeros((0, d_.shape[1])), np.zeros((d_.shape[0], 0))
    for name, x in zip("abcd", (a_, b_, c_, d_)):
        if not np.all(np.isfinite(x)):
            raise InvalidParameter(f"{name}: expected finite entries, got a non-finite entry")
    if a_.shape != (n, n) or b_.shape[0] != n or c_.shape[1] != n or d_.shape != (c_.shape[0], b_.shape[1]):
        raise InvalidParameter(f"a, b, c, d: expected shapes (n, n), (n, m), (p, n), (p, m), got "
                               f"{a_.shape}, {b_.shape}, {c_.shape}, {d_.shape}")
    return a_, b_, c_, d_


def _hidden(level: float, w_rad_s: NDArray, bound: NDArray, values: NDArray, w_near: NDArray) -> float:
    """What the realization as given may hide above the verified level (first order).

    sigma_max of the system as given is within ``bound`` of the computed one; the level test proved the
    computed one below ``level`` at every frequency.  So the norm is at most ``level`` plus the bound
    where sigma_max comes near the level -- the peak and the frequencies the final pencil points at
    (``w_near``) -- and at most sigma_max + bound at the check frequencies (``w_rad_s``, which include
    them): a large bound where sigma_max is far below the level (near a cancelled pole) hides nothing.
    """
    if not np.isfinite(level):
        return 0.0
    fin = np.isfinite(bound) & np.isfinite(values)
    at_peak = np.zeros(w_rad_s.size, dtype=bool)
    at_peak[np.minimum(np.searchsorted(w_rad_s, w_near), w_rad_s.size - 1)] = True     # w_rad_s: sorted, has them
    at_peak &= fin
    near = float(np.max(bound[at_peak])) if at_peak.any() else float(np.max(bound[fin], initial=0.0))
    return max(near, float(np.max(values[fin] + bound[fin] - level, initial=0.0)))


def _result(level: float, best: tuple, grid: tuple[float, float], tol: float, ab: float, how: str,
            roundoff: float = 0.0, hidden: float | None = None) -> NormResult:
    """The NormResult of a verified level (or inf): upper = level + hidden (default: + roundoff), at least
    every evaluation."""
    upper = level + (roundoff if hidden is None else hidden)
    verified = bool(np.isfinite(upper) and best[0] <= upper)
    if verified and upper < grid[0] <= upper * (1.0 + GRID_REL_SLACK) + max(GRID_ABS_SLACK, roundoff):
        # The grid's own evaluation above the upper end by less than roundoff (a near-zero norm): the
        # interval is widened to contain it, so no reported evaluation exceeds its upper end (review finding).
        upper = float(grid[0])
        how += "; upper raised to the grid peak (within roundoff)"
    up = upper if verified else float("inf")
    return NormResult(up, best[1], best[1] / (2 * np.pi), grid[0], grid[1] / (2 * np.pi), tol, lower=best[0],
                      upper=up, verified=verified, verified_by=how, ab13dd_value=ab, roundoff=roundoff,
                      level_upper=level if verified else float("inf"))


def _exact(a, b, c, d, grid: tuple[float, float], tol: float, ab: float) -> NormResult | None:
    """The static cases (no state, or B = 0 or C = 0): the norm is sigma_max(D) exactly; else None."""
    if a.shape[0] and np.any(c) and np.any(b):
        return None
    val = float(np.linalg.norm(d, 2)) if d.size else 0.0
    how = "exact: static gain sigma_max(D)" if a.shape[0] == 0 or (not np.any(c) and not np.any(b)) \
        else "exact: B = 0 or C = 0, norm sigma_max(D)"
    return _result(val, (val, 0.0), grid, tol, ab, how)


@small_matrix_blas
def certified_hinf(a: Any, b: Any, c: Any, d: Any, *, dt_s: float | None, tol: float = 1e-10,
                   grid: tuple[float, float] | None = None) -> NormResult:
    """Verified interval for the L-infinity norm of a (MIMO) state-space system.

    Parameters
    ----------
    a, b, c, d : array_like
        Realization, shapes (n, n), (n, m), (p, n), (p, m).
    dt_s : float or None, keyword-only
        Sampling period in seconds (None: continuous time).
    tol : float, keyword-only
        Relative tolerance of the AB13DD starting value.
    grid : (float, float), keyword-only
        (peak, rad/s) of an independent grid cross-check; default: a
        1000-point grid evaluated here.

    Returns
    -------
    NormResult
        ``value == upper`` bounds the norm of the realization as given
        (level test plus roundoff); ``inf`` with ``verified = False`` when
        the level test does not converge or A has a root on the boundary.

    Examples
    --------
    >>> r = certified_hinf([[0.9]], [[1.0]], [[0.3]], [[0.0]], dt_s=1e-3)   # 0.3 / (z - 0.9): peak 3 at w = 0
    >>> round(r.lower, 12), round(r.upper, 8), r.upper >= 3.0, r.disagreement
    (3.0, 3.0, True, '')
    """
    a_, b_, c_, d_ = _as_matrices(a, b, c, d)
    return _certified(a_, b_, c_, d_, dt_s, tol, grid)


def _certified(a_: NDArray, b_: NDArray, c_: NDArray, d_: NDArray, dt_s: float | None, tol: float,
               grid: tuple[float, float] | None, balanced: tuple[NDArray, NDArray] | None = None) -> NormResult:
    """:func:`certified_hinf` on validated float64 matrices (an :class:`~ilc_analysis.systems.lti.Lti`'s),
    with the balancing of ``a_`` when already computed."""
    if a_.shape[0]:
        ab_, scale = balance(a_) if balanced is None else balanced
        a_, b_, c_ = ab_, b_ / scale[:, None], c_ * scale[None, :]
    sigma = _Sigma(a_, b_, c_, d_, dt_s)
    if grid is None:
        w = _frequency_grid(dt_s, 1000)
        s = sigma(w)
        grid = (float(np.max(s)), float(w[int(np.argmax(s))]))
    ab_value, ab_peak = _ab13dd(a_, b_, c_, d_, dt_s, tol)
    exact = _exact(a_, b_, c_, d_, grid, tol, ab_value)
    if exact is not None:
        return exact
    poles = np.diag(sigma.t)                      # the Schur form's diagonal: the eigenvalues of A
    edge = np.abs(np.abs(poles) - 1.0) if dt_s is not None else np.abs(poles.real)
    if np.any(edge <= 1e-12 * (1 + np.abs(poles))):
        return _result(float("inf"), _start(sigma, (ab_value, ab_peak), grid), grid, tol, ab_value,
                       "not verified: a pole on the stability boundary (unbounded norm)")
    level, best, it, near, kept = _level_set(a_, b_, c_, d_, sigma, (ab_value, ab_peak), grid)
    if kept is not None:          # the first test verified: its batch has the check grid, the peak, near
        w_all, bound_all, values_all = kept
        w_check, first = np.unique(w_all, return_index=True)
        bound, values = bound_all[first], values_all[first]
    else:
        w_check = np.unique(np.concatenate([_frequency_grid(dt_s, 64), [best[1], grid[1]], near]))
        w_check = w_check[np.isfinite(w_check)]
        bound, values = sigma.roundoff_terms(w_check)
    fin = np.isfinite(bound)
    roundoff = float(np.max(bound[fin])) if fin.any() else float("inf")
    hidden = _hidden(level, w_check, bound, values, np.concatenate([[best[1]], near]))
    how = (f"level-gamma pencil: no eigenvalue within {CIRCLE_TOL:g} of the "
           f"{'unit circle' if dt_s is not None else 'imaginary axis'} at gamma = {level:.12g} and sigma_max < "
           f"gamma at {best[1]:.6g} rad/s ({it} level tests from max(AB13DD, grid peak)); upper = gamma + "
           f"{hidden:.3g}, the roundoff bound where sigma_max may reach the level (the realization as given)"
           if np.isfinite(level) else f"not verified: level test did not converge in {it} steps")
    return _result(level, best, grid, tol, ab_value, how, roundoff, hidden)


@small_matrix_blas
def linf_norm(system: Any, *, tol: float = 1e-10, grid_points: int = 1000) -> NormResult:
    """Certified L-infinity norm of a SISO system or :class:`Advanced` operator.

    Parameters
    ----------
    system : Lti, Advanced, python-control or scipy system
        For an ``Advanced`` operator the causal part is used (|z^m| = 1).
    tol : float, keyword-only
        Relative tolerance of the AB13DD starting value.
    grid_points : int, keyword-only
        Size of the cross-check grid (it does not change ``value``).

    Returns
    -------
    NormResult
        ``value == upper`` (verified); see :func:`certified_hinf`.

    References
    ----------
    SLICOT AB13DD; Bruinsma and Steinbuch, Systems & Control Letters 14 (1990);
    Boyd, Balakrishnan and Kabamba, Math. Control Signals Systems 2 (1989).
    """
    sys = system.causal if isinstance(system, Advanced) else as_lti(system)
    balanced = balance(sys.a) if sys.order else None                         # shared by the grid and the certificate
    grid = _grid_peak(sys, grid_points, balanced)
    return _certified(sys.a, sys.b, sys.c, sys.d, sys.dt_s, tol, grid, balanced)   # an Lti is validated already
