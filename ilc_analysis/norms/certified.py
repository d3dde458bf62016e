"""Certified H-infinity / L-infinity norms as verified intervals.

SLICOT AB13DD (``control.linfnorm``) returns the peak gain to within its
tolerance, *not* an upper bound: on the paper's joint-3 control-based
operator it came out 1e-9..4e-8 (relative) below the true peak.  Here the
norm is an interval ``[lower, upper]``:

* ``lower`` is a largest singular value actually evaluated at a frequency
  (AB13DD's peak frequency, the frequencies where the level-gamma pencil
  has eigenvalues near the unit circle / imaginary axis, and a dense grid,
  each refined by a bounded scalar maximization).
* ``upper`` is a level gamma verified by the level test: gamma is not a
  singular value of H at any frequency iff the pencil below has no
  eigenvalue on the unit circle (imaginary axis for continuous time);
  together with ``lower < gamma`` (continuity: sigma_max(H) < gamma at one
  frequency, hence everywhere) this proves ``||H||_inf < gamma``.  gamma
  starts at max(lower, AB13DD) (1 + 1e-12) and is raised (x4 per failure), then bisected,
  until it is verified with ``(upper - lower) / upper <= 1e-6``.

The level-gamma pencil, with C and D scaled by 1/gamma (so the level is 1)
and v = [x; q; u]:  discrete  lambda E v = F v,

    E = [[I, 0, 0], [C'C, A', C'D], [0, 0, 0]],
    F = [[A, 0, B], [0, I, 0], [-D'C, -B', I - D'D]],

(x+ = A x + B u and the adjoint q = z (A' q + C' y) closed by
u = H~ y); continuous: E = diag(I, I, 0), F = [[A, 0, B], [-C'C, -A', -C'D],
[-D'C, -B', I - D'D]].  The realization is diagonally balanced first
(power-of-two similarity, exact in floating point).  MIMO systems are
accepted (:func:`certified_hinf`).

sigma_max is evaluated on the complex Schur form A = U T U^H: one
triangular solve per frequency (O(n^2)), many frequencies at once as one
back substitution vectorised over them
(:class:`~ilc_analysis.norms.kernels.SigmaEvaluator`); the evaluation
error is bounded by its ``roundoff`` (Schur and triangular-solve
backward errors).  A dense SISO grid, evaluated by an independent route
(:func:`hessenberg_freqresp`: Hessenberg form and Gaussian elimination),
is reported beside the interval: the grid can only miss a peak, so it must
not exceed ``upper``.

Speed (issue 17): on the paper's arm ``ctilc analyze`` certifies ~170
norms; the previous evaluator (Hessenberg form, a general LU per
frequency, one scalar refinement per pencil eigenvalue) spent 2.6 s of its
3.7 s there.  The intervals are unchanged up to evaluation roundoff
(tests/test_analysis_speed_oracle.py).  Issue 7 (sweep throughput) removed
overhead only, every number bit for bit (tests/test_sweep_fast_paths.py):
the pencils are filled in place and passed to LAPACK dggev directly, a
scalar frequency takes a one-solve path of the evaluator (the refinements
still use scipy's bounded ``minimize_scalar``,
:func:`~ilc_analysis.norms.kernels.bounded_max`); those kernels live in
:mod:`ilc_analysis.norms.kernels`.
"""

from __future__ import annotations

import functools
from dataclasses import asdict, dataclass
from typing import Any

import control
import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.norms.kernels import SigmaEvaluator, bounded_max, level_pencil, pencil_eigvals
from ilc_analysis.systems.operators import Advanced
from ilc_analysis.systems.lti import as_lti
from ilc_analysis.results import ShortRepr

__all__ = ["NormResult", "certified_hinf", "linf_norm", "grid_norm", "TARGET_GAP", "GRID_REL_SLACK",
           "GRID_ABS_SLACK", "hessenberg_freqresp"]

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
# caught anyway by evaluating sigma_max at every eigenvalue within BAND.
CIRCLE_TOL = 1e-8
BAND = 1e-2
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
        ``lower <= ||H||_inf <= upper``; ``lower`` is evaluated, ``upper`` verified.
    verified : bool
        The upper bound passed the level test.
    verified_by : str
        Text naming the verification.
    ab13dd_value : float
        AB13DD's claim (NaN when it failed).
    """

    value: float
    peak_rad_s: float
    peak_hz: float
    grid_value: float
    grid_peak_hz: float
    tol: float
    method: str = "level-gamma pencil bisection"
    lower: float = float("nan")
    upper: float = float("nan")
    verified: bool = False
    verified_by: str = ""
    ab13dd_value: float = float("nan")
    roundoff: float = 0.0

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
        if self.upper - self.lower > TARGET_GAP * self.upper + self.slack:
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


def _w_max(dt_s: float | None) -> float:
    return np.pi / dt_s if dt_s is not None else np.inf


def _refine(sigma: _Sigma, w0: float, half_width: float) -> tuple[float, float]:
    """Bounded scalar maximization of sigma_max around w0: (value, w)."""
    w0 = float(min(max(w0, 0.0), _w_max(sigma.dt_s)))
    best = (float(sigma(w0)[0]), w0)
    lo, hi = max(0.0, w0 - half_width), min(_w_max(sigma.dt_s), w0 + half_width)
    if hi > lo and np.isfinite(hi):
        for r_lo, r_hi, found in sigma.refined:
            # A window inside one already refined whose maximizer it contains: the same local
            # peak (the start, the level tests and the grid often point at one peak).
            if r_lo <= lo and hi <= r_hi and lo <= found[1] <= hi:
                return max(best, found)
        value, w = bounded_max(lambda x: float(sigma(x)[0]), lo, hi, xatol=max(1e-15 * hi, 1e-300))
        if value > best[0]:
            best = (value, w)
        sigma.refined.append((lo, hi, best))
    return best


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


def _level_test(a, b, c, d, sigma: _Sigma, gamma: float, best: tuple[float, float]) -> tuple[bool, tuple]:
    """(gamma verified as an upper bound, improved (lower, w))."""
    dist, w = _boundary_eigs(a, b, c, d, gamma, sigma.dt_s)
    if w.size:
        vals = sigma(w)
        scale = 1.0 / sigma.dt_s if sigma.dt_s is not None else np.maximum(w, 1.0)
        width = np.maximum(4 * dist, 1e-9) * scale
        done: list[tuple[float, float]] = []
        # A peak shows up as up to four pencil eigenvalues (lambda, 1/conj(lambda)
        # and their conjugates) at one frequency: refine each window once, widest first.
        for i in sorted(np.nonzero(vals >= gamma * (1 - 1e-3))[0], key=lambda k: -width[k]):
            if any(abs(w[i] - c0) + width[i] <= h0 * (1 + 1e-9) for c0, h0 in done):
                continue                                  # inside a window already refined
            best = max(best, _refine(sigma, float(w[i]), float(width[i])))
            done.append((float(w[i]), float(width[i])))
        i = int(np.argmax(vals))
        best = max(best, (float(vals[i]), float(w[i])))
    verified = bool(not np.any(dist <= CIRCLE_TOL) and best[0] < gamma)
    return verified, best


def _ab13dd(a, b, c, d, dt_s: float | None, tol: float) -> tuple[float, float]:
    try:
        value, peak = control.linfnorm(control.ss(a, b, c, d, 0 if dt_s is None else dt_s), tol=tol)
        return float(value), float(peak)
    except Exception:  # noqa: BLE001 - AB13DD failing is reported as NaN, never trusted
        return float("nan"), float("nan")


def _start(sigma: _Sigma, ab: tuple[float, float]) -> tuple[float, float]:
    nyq = _w_max(sigma.dt_s)
    pts = [0.0, nyq] if np.isfinite(nyq) else [0.0, 1e12]
    best = max((float(sigma(x)[0]), x) for x in pts)
    if np.isfinite(ab[1]):
        width = (1e-3 * nyq) if np.isfinite(nyq) else 1e-3 * max(ab[1], 1.0)
        best = max(best, _refine(sigma, ab[1], width))
    return best


def _bisect(a, b, c, d, sigma: _Sigma, best: tuple, ab: float) -> tuple[float, tuple, int]:
    """Raise, then bisect, gamma until verified with the target gap: (upper or inf, best, iterations)."""
    hi, step, failed_at = float("inf"), 1e-12, 0.0
    gamma = max(best[0], ab if np.isfinite(ab) else 0.0) * (1 + step)
    for it in range(1, _MAX_ITER + 1):
        ok, best = _level_test(a, b, c, d, sigma, gamma, best)
        if ok:
            hi = gamma
        else:
            failed_at = max(failed_at, gamma)
        lo = max(best[0], failed_at)
        if np.isfinite(hi) and hi - best[0] <= TARGET_GAP * hi:
            return hi, best, it
        if not np.isfinite(hi):
            step *= 4.0
            gamma = max(gamma, best[0]) * (1 + step)
            if step > 1e3:
                break
        else:
            gamma = 0.5 * (lo + hi) if hi - lo > 0.25 * TARGET_GAP * hi else best[0] * (1 + 0.5 * TARGET_GAP)
    return hi, best, _MAX_ITER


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


def _result(upper: float, best: tuple, grid: tuple[float, float], tol: float, ab: float, how: str,
            roundoff: float = 0.0) -> NormResult:
    verified = bool(np.isfinite(upper) and best[0] <= upper)
    if np.isfinite(upper) and not verified and best[0] - upper <= roundoff:
        # Evaluation and level test disagree by less than the evaluation's own
        # roundoff bound (a near-zero norm): the norm is below lower + roundoff.
        upper, verified = best[0] + roundoff, True
        how += f"; roundoff-dominated: upper = lower + evaluation roundoff bound {roundoff:.3g}"
    if verified and upper < grid[0] <= upper * (1.0 + GRID_REL_SLACK) + max(GRID_ABS_SLACK, roundoff):
        # The grid's own evaluation above the verified end by less than roundoff (a near-zero norm): the
        # interval is widened to contain it, so no reported evaluation exceeds its upper end (review finding).
        upper = float(grid[0])
        how += "; upper raised to the grid peak (within roundoff)"
    return NormResult(upper if verified else float("inf"), best[1], best[1] / (2 * np.pi), grid[0],
                      grid[1] / (2 * np.pi), tol, lower=best[0], upper=upper if verified else float("inf"),
                      verified=verified, verified_by=how, ab13dd_value=ab, roundoff=roundoff)


def _grid_refined(sigma: _Sigma, best: tuple, grid: tuple[float, float]) -> tuple[float, float]:
    """best improved by re-evaluating (and refining) the grid's peak frequency with the
    verification evaluator (the grid value itself is only a cross-check)."""
    if not np.isfinite(grid[1]):
        return best
    if grid[0] <= best[0] and any(lo <= grid[1] <= hi for lo, hi, _ in sigma.refined):
        # The grid found nothing above ``lower``, at a frequency already refined: the
        # same peak (the upper end is verified by the level test either way).
        return best
    width = 1e-3 * (_w_max(sigma.dt_s) if sigma.dt_s is not None else max(grid[1], 1.0))
    return max(best, _refine(sigma, grid[1], width))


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
        ``value == upper``; ``inf`` with ``verified = False`` when the
        level test does not converge or A has a root on the boundary.
    """
    a_, b_, c_, d_ = _as_matrices(a, b, c, d)
    if a_.shape[0]:
        ab_, (scale, _) = sla.matrix_balance(a_, permute=False, separate=True)
        a_, b_, c_ = ab_, b_ / scale[:, None], c_ * scale[None, :]
    sigma = _Sigma(a_, b_, c_, d_, dt_s)
    if grid is None:
        w = _frequency_grid(dt_s, 1000)
        s = sigma(w)
        grid = (float(np.max(s)), float(w[int(np.argmax(s))]))
    ab_value, ab_peak = _ab13dd(a_, b_, c_, d_, dt_s, tol)
    if a_.shape[0] == 0 or (not np.any(c_) and not np.any(b_)):
        val = float(np.linalg.norm(d_, 2)) if d_.size else 0.0
        return _result(val, (val, 0.0), grid, tol, ab_value, "exact: static gain sigma_max(D)")
    if not np.any(c_) or not np.any(b_):
        val = float(np.linalg.norm(d_, 2))
        return _result(val, (val, 0.0), grid, tol, ab_value, "exact: B = 0 or C = 0, norm sigma_max(D)")
    poles = sla.eigvals(a_)
    edge = np.abs(np.abs(poles) - 1.0) if dt_s is not None else np.abs(poles.real)
    if np.any(edge <= 1e-12 * (1 + np.abs(poles))):
        return _result(float("inf"), _start(sigma, (ab_value, ab_peak)), grid, tol, ab_value,
                       "not verified: a pole on the stability boundary (unbounded norm)")
    best = _start(sigma, (ab_value, ab_peak))
    if best[0] == 0.0 and not (np.isfinite(ab_value) and ab_value > 0):
        best = (float(np.max(sigma(_frequency_grid(dt_s, 64)))), best[1])
    upper, best, it = _bisect(a_, b_, c_, d_, sigma, best, ab_value)
    refined = _grid_refined(sigma, best, grid)
    if refined[0] > best[0]:
        # The grid's frequency carries a larger evaluated value (a peak the level
        # test missed, or roundoff of a near-zero norm above the exact level of
        # the stored realization): start again above it.  ``upper`` then stays
        # independent of the grid size unless the grid found more.
        best = refined
        if not best[0] < upper:
            upper, best, it2 = _bisect(a_, b_, c_, d_, sigma, best, ab_value)
            it += it2
    how = (f"level-gamma pencil: no eigenvalue within {CIRCLE_TOL:g} of the "
           f"{'unit circle' if dt_s is not None else 'imaginary axis'} at gamma = upper and sigma_max < gamma "
           f"at {best[1]:.6g} rad/s ({it} level tests, start max(lower, AB13DD))"
           if np.isfinite(upper) else f"not verified: level test did not converge in {it} steps")
    w_check = np.unique(np.concatenate([_frequency_grid(dt_s, 64), [best[1], grid[1]]]))
    return _result(upper, best, grid, tol, ab_value, how, sigma.roundoff(w_check[np.isfinite(w_check)]))


@functools.lru_cache(maxsize=64)
def _frequency_grid(dt_s: float | None, n: int) -> np.ndarray:
    """Frequencies in rad/s (read-only: one array per (T, n), shared by the nominal and
    sampled norms of a sweep point and by each norm's grid and roundoff check)."""
    if dt_s is None:
        w = np.geomspace(1e-3, 1e6, n)
    else:
        nyq = np.pi / dt_s
        w = np.unique(np.concatenate([np.geomspace(nyq * 1e-6, nyq, n // 2), np.linspace(0.0, nyq, n // 2)]))
    w.setflags(write=False)
    return w


def hessenberg_freqresp(system: Any, w_rad_s: Any) -> NDArray[np.complex128]:
    """SISO H at ``w_rad_s`` by a route independent of the certificate's evaluator.

    Diagonally balanced, reduced to upper Hessenberg form H = Q' A Q, then
    (pI - H) x = Q' B by Gaussian elimination with adjacent-row partial
    pivoting (the only pivoting a Hessenberg matrix needs; backward stable,
    growth <= n), vectorised over the frequencies: O(n^2) per frequency, as
    :meth:`ilc_analysis.systems.lti.Lti.freqresp` computes with a general LU.
    The certificate's evaluator (:class:`~ilc_analysis.norms.kernels.SigmaEvaluator`) uses a complex Schur form and
    triangular solves instead.
    """
    sys = as_lti(system)
    w = np.atleast_1d(np.asarray(w_rad_s, dtype=np.float64))
    n = sys.order
    if n == 0:
        return np.full(w.shape, sys.d[0, 0], dtype=np.complex128)
    pts = np.exp(1j * w * sys.dt_s) if sys.is_discrete else 1j * w
    ab, (scale, _) = sla.matrix_balance(sys.a, permute=False, separate=True)
    h, q = sla.hessenberg(ab, calc_q=True)
    bq, cq = q.T @ (sys.b[:, 0] / scale), (sys.c[0] * scale) @ q
    # Frequencies last: every step works on contiguous rows of F values.
    m = np.repeat(-h.astype(complex)[:, :, None], w.size, axis=2)
    m[np.arange(n), np.arange(n), :] += pts[None, :]
    rhs = np.repeat(bq.astype(complex)[:, None], w.size, axis=1)
    with np.errstate(all="ignore"):
        for k in range(n - 1):
            swap = np.abs(m[k + 1, k]) > np.abs(m[k, k])
            if swap.any():                                # swap rows k and k + 1 there (by selection:
                top, low = m[k, k:, :], m[k + 1, k:, :]   # the same values as masked indexing, faster)
                top_new = np.where(swap, low, top)
                low[...] = np.where(swap, top, low)
                top[...] = top_new
                r_top, r_low = rhs[k], rhs[k + 1]
                r_top_new = np.where(swap, r_low, r_top)
                r_low[...] = np.where(swap, r_top, r_low)
                r_top[...] = r_top_new
            ell = m[k + 1, k] / m[k, k]
            m[k + 1, k:] -= ell[None, :] * m[k, k:]
            rhs[k + 1] -= ell * rhs[k]
        x = np.empty_like(rhs)
        for i in range(n - 1, -1, -1):
            x[i] = (rhs[i] - np.einsum("jf,jf->f", m[i, i + 1:], x[i + 1:])) / m[i, i]
    return cq @ x + sys.d[0, 0]


def grid_norm(system: Any, *, n: int = 1000) -> tuple[float, float]:
    """Peak |H| over a dense grid: (value, frequency in rad/s), by :func:`hessenberg_freqresp`."""
    op = system if isinstance(system, Advanced) else Advanced.of(system) if as_lti(system).is_discrete else None
    sys = op.causal if op is not None else as_lti(system)
    w = _frequency_grid(sys.dt_s, n)
    mag = np.abs(hessenberg_freqresp(sys, w))
    i = int(np.argmax(mag))
    return float(mag[i]), float(w[i])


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
    grid = grid_norm(sys, n=grid_points)
    return certified_hinf(sys.a, sys.b, sys.c, sys.d, dt_s=sys.dt_s, tol=tol, grid=grid)
