"""The dense-grid cross-check of the certified norm, by a route independent of its evaluator.

:func:`hessenberg_freqresp` evaluates a SISO system on a frequency grid through the Hessenberg form and
Gaussian elimination with adjacent-row pivoting (the certificate's
:class:`~ilc_analysis.norms.kernels.SigmaEvaluator` uses a complex Schur form and triangular solves);
:func:`grid_norm` is its peak on :func:`_frequency_grid`.  The grid can only miss a peak, so
:func:`ilc_analysis.norms.certified.certified_hinf` fails closed when it exceeds the verified upper end.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ilc_analysis.norms.kernels import balance, hessenberg_q
from ilc_analysis.systems.lti import as_lti
from ilc_analysis.systems.operators import Advanced

__all__ = ["hessenberg_freqresp", "grid_norm"]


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
    return _hessenberg_response(sys, w, np.exp(1j * w * sys.dt_s) if sys.is_discrete else 1j * w)


def _hessenberg_response(sys: Any, w: NDArray, pts: NDArray,
                         balanced: tuple[NDArray, NDArray] | None = None) -> NDArray[np.complex128]:
    """:func:`hessenberg_freqresp` of an Lti at ``w`` given its points ``pts`` on the boundary (and the
    balancing of its A, when already computed)."""
    n = sys.order
    if n == 0:
        return np.full(w.shape, sys.d[0, 0], dtype=np.complex128)
    ab, scale = balance(sys.a) if balanced is None else balanced
    h, q = hessenberg_q(ab)
    bq, cq = q.T @ (sys.b[:, 0] / scale), (sys.c[0] * scale) @ q
    # Frequencies last: every step works on contiguous rows of F values.  Row k + 1 of pI - H is still the
    # matrix's own when step k reaches it (constants but its diagonal entry), so it is formed for every
    # frequency only where a pivot swap needs it, and only the row carried down from step k - 1 is held per
    # frequency; the pivot rows are kept for the back substitution.  Each entry gets the operations, and so
    # the bits, of eliminating in a full (n, n, F) array (tests/test_sweep_fast_paths.py).
    neg_h = -h.astype(complex)
    cur = np.repeat(neg_h[0, :, None], w.size, axis=1)
    cur[0] += pts
    r_cur = np.repeat(bq.astype(complex)[:1], w.size)
    u_rows, rhs = [], np.empty((n, w.size), dtype=complex)
    with np.errstate(all="ignore"):
        for k in range(n - 1):
            sub, diag = neg_h[k + 1, k], neg_h[k + 1, k + 1] + pts      # row k + 1: (sub, diag, rest)
            rest, r_nxt = neg_h[k + 1, k + 2:, None], bq.astype(complex)[k + 1]
            swap = np.abs(sub) > np.abs(cur[0])
            if swap.any():                                # pivot row and the other, by selection
                nxt = np.empty_like(cur)
                nxt[0], nxt[1], nxt[2:] = sub, diag, rest
                cur, nxt = np.where(swap, nxt, cur), np.where(swap, cur, nxt)
                r_cur, r_nxt = np.where(swap, r_nxt, r_cur), np.where(swap, r_cur, r_nxt)
                sub, diag, rest = nxt[0], nxt[1], nxt[2:]
            ell = sub / cur[0]
            u_rows.append(cur)
            rhs[k] = r_cur
            new = np.empty((n - k - 1, w.size), dtype=complex)
            new[0] = diag - ell * cur[1]
            new[1:] = rest - ell[None, :] * cur[2:]
            cur, r_cur = new, r_nxt - ell * r_cur
        u_rows.append(cur)
        rhs[n - 1] = r_cur
        x = np.empty_like(rhs)
        for i in range(n - 1, -1, -1):
            x[i] = (rhs[i] - np.einsum("jf,jf->f", u_rows[i][1:], x[i + 1:])) / u_rows[i][0]
    return cq @ x + sys.d[0, 0]


def grid_norm(system: Any, *, n: int = 1000) -> tuple[float, float]:
    """Peak |H| over a dense grid: (value, frequency in rad/s), by :func:`hessenberg_freqresp`."""
    op = system if isinstance(system, Advanced) else Advanced.of(system) if as_lti(system).is_discrete else None
    return _grid_peak(op.causal if op is not None else as_lti(system), n)


def _grid_peak(sys: Any, n: int, balanced: tuple[NDArray, NDArray] | None = None) -> tuple[float, float]:
    """:func:`grid_norm` of an Lti (its boundary points cached with the grid)."""
    w = _frequency_grid(sys.dt_s, n)
    mag = np.abs(_hessenberg_response(sys, w, _grid_points(sys.dt_s, n), balanced))
    i = int(np.argmax(mag))
    return float(mag[i]), float(w[i])


@functools.lru_cache(maxsize=64)
def _grid_points(dt_s: float | None, n: int) -> np.ndarray:
    """exp(j w T) (j w in continuous time) on :func:`_frequency_grid` (read-only, cached with it)."""
    w = _frequency_grid(dt_s, n)
    pts = np.exp(1j * w * dt_s) if dt_s is not None else 1j * w
    pts.setflags(write=False)
    return pts
