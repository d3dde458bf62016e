"""Numeric kernels of the certified norm (:mod:`ilc_analysis.norms.certified`).

* :class:`SigmaEvaluator`: sigma_max of C (pI - A)^{-1} B + D at many
  frequencies on the complex Schur form (batched triangular solves), with
  its roundoff bound, and a one-solve path for a single frequency;
* :func:`level_pencil` and :func:`pencil_eigvals`: the level-gamma pencil of
  the module docstring of :mod:`ilc_analysis.norms.certified` and its homogeneous
  eigenvalues (LAPACK dggev);
* :func:`bounded_max`: scipy's bounded Brent maximization (the scalar
  refinements of the evaluated lower end).

Every function here computes the numbers of the code it replaced bit for bit
(for sweep throughput; tests/test_sweep_fast_paths.py): they remove
Python and wrapper overhead only.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray
from scipy.linalg.lapack import _compute_lwork
from scipy.optimize import minimize_scalar

__all__ = ["SigmaEvaluator", "bounded_max", "level_pencil", "pencil_eigvals", "balance", "complex_schur",
           "hessenberg_q"]

#: Frequencies per batched triangular solve.
_CHUNK = 256


class SigmaEvaluator:
    """sigma_max of C (pI - A)^{-1} B + D at frequencies (complex Schur form, batched triangular solves).

    A = U T U^H (unitary U, upper triangular T, backward stable); each
    frequency needs one triangular solve (pI - T) X = U^H B, O(n^2) instead
    of the O(n^3) of a general LU.  Many frequencies at once run as one
    back substitution vectorised over the frequencies (n numpy steps); a
    few (the scalar refinements) as one LAPACK ``trtrs`` call each.
    """

    def __init__(self, a: NDArray, b: NDArray, c: NDArray, d: NDArray, dt_s: float | None) -> None:
        self.n, self.dt_s, self.d = a.shape[0], dt_s, d.astype(complex)
        self.a_norm = float(np.linalg.norm(a)) if self.n else 0.0
        if self.n:
            t, u = complex_schur(a)
            self.t, self.b, self.c = t, u.conj().T @ b, c @ u
            # for the componentwise roundoff bound: |U^H| |B|, |C| |U| and |T| off its diagonal
            self._abs_uhb, self._abs_cu = np.abs(u.conj().T) @ np.abs(b), np.abs(c) @ np.abs(u)
            self._abs_t_off = np.abs(np.triu(t, 1))
            self._trtrs = sla.get_lapack_funcs("trtrs", (t,))
            self._neg_t = -t

    def _points(self, w_rad_s: Any) -> tuple[NDArray, NDArray]:
        w = np.atleast_1d(np.asarray(w_rad_s, float))
        return w, (np.exp(1j * w * self.dt_s) if self.dt_s is not None else 1j * w)

    def _solve(self, pts: NDArray, rhs: NDArray, *, adjoint: bool = False) -> NDArray:
        """X[f] = (p_f I - T)^{-1} rhs (or (p_f I - T)^{-H} rhs): shape (F, n, k)."""
        n, k = self.n, rhs.shape[1]
        if pts.size <= 8:
            out = np.empty((pts.size, n, k), dtype=complex)
            for f, p in enumerate(pts):
                m = self._neg_t.copy()
                m.flat[::n + 1] += p
                out[f], info = self._trtrs(m, rhs, lower=0, trans=2 if adjoint else 0)[:2]
                if info > 0:                    # exactly singular: a pole on the point
                    out[f] = np.inf
            return out
        if pts.size > _CHUNK:          # keep the working rows in cache (measured: 1.6x faster at n = 60)
            return np.concatenate([self._solve(pts[i:i + _CHUNK], rhs, adjoint=adjoint)
                                   for i in range(0, pts.size, _CHUNK)])
        # Rows of X as (n, F*k): each step is one BLAS matrix-vector product.
        f_k = pts.size * k
        x = np.empty((n, f_k), dtype=complex)
        diag = np.repeat(np.diag(self.t)[:, None] - pts[None, :], k, axis=1)     # (n, F*k), minus pI - T
        rhs_rows = np.tile(rhs, (1, pts.size))                                      # (n, F*k)
        with np.errstate(all="ignore"):
            if not adjoint:                     # back substitution, last row first
                for i in range(n - 1, -1, -1):
                    x[i] = -(rhs_rows[i] + self.t[i, i + 1:] @ x[i + 1:]) / diag[i]
            else:                               # (pI - T)^H is lower triangular: forward substitution
                tc = self.t.conj()
                diag = diag.conj()
                for i in range(n):
                    x[i] = -(rhs_rows[i] + tc[:i, i] @ x[:i]) / diag[i]
        return np.ascontiguousarray(x.reshape(n, pts.size, k).transpose(1, 0, 2))

    def response(self, w_rad_s: Any) -> NDArray[np.complex128]:
        """H(p) at the frequencies: shape (F, p, m)."""
        w, pts = self._points(w_rad_s)
        if self.n == 0:
            return np.array(np.broadcast_to(self.d, (w.size,) + self.d.shape))
        with np.errstate(all="ignore"):
            return self.c @ self._solve(pts, self.b) + self.d

    def _at(self, w_rad_s: float) -> NDArray[np.float64]:
        """``self(w)`` of a SISO system at one frequency w >= 0 (the scalar refinements call it
        ~50 times per norm): the operations of :meth:`response` with ``pts.size == 1``, in the
        same order, without the layers of calls around them; bit-identical
        (tests/test_sweep_fast_paths.py).  The point: ``(1j * w) * T`` is exactly
        ``complex(0, w * T)`` in IEEE arithmetic (0 * w = 0, 1 * w = w)."""
        n = self.n
        if self.dt_s is not None:
            pt = np.exp(np.array([complex(0.0, w_rad_s * self.dt_s)]))[0]
        else:
            pt = (1j * np.array([w_rad_s], dtype=float))[0]
        m = self._neg_t.copy()
        m.flat[::n + 1] += pt
        x, info = self._trtrs(m, self.b, lower=0, trans=0)[:2]
        out = np.empty((1, n, 1), dtype=complex)
        out[0] = x
        if info > 0:                            # exactly singular: a pole on the point
            out[0] = np.inf
        with np.errstate(all="ignore"):
            val = np.abs((self.c @ out + self.d)[:, 0, 0])
        if not np.isfinite(val[0]):
            val[0] = np.inf                     # a pole on the point (0/0 included)
        return val

    def __call__(self, w_rad_s: Any) -> NDArray[np.float64]:
        if isinstance(w_rad_s, float) and w_rad_s >= 0.0 and self.n and self.d.shape == (1, 1):   # float, np.float64
            return self._at(w_rad_s)
        return self._sigma_of(self.response(w_rad_s))

    @staticmethod
    def _sigma_of(resp: NDArray[np.complex128]) -> NDArray[np.float64]:
        """sigma_max of each H(p) in ``resp`` (F, p, m); inf where H is not finite (a pole on the point)."""
        if resp.shape[1:] == (1, 1):
            out = np.abs(resp[:, 0, 0])
            out[~np.isfinite(out)] = np.inf         # a pole on the point (0/0 included)
            return out
        bad = ~np.all(np.isfinite(resp), axis=(1, 2))
        resp[bad] = 0.0
        # sigma_max^2 is the largest eigenvalue of the Hermitian Gram matrix of
        # the smaller side: computed to ~eps * sigma_max^2 (absolute), i.e. the
        # largest singular value to ~eps relative, at a third of a batched SVD.
        gram = (np.conj(np.swapaxes(resp, 1, 2)) @ resp if resp.shape[2] <= resp.shape[1]
                else resp @ np.conj(np.swapaxes(resp, 1, 2)))
        out = np.sqrt(np.maximum(np.linalg.eigvalsh(gram)[:, -1], 0.0))
        out[bad] = np.inf
        return out

    def roundoff(self, w_rad_s: Any) -> float:
        """First-order bound of the evaluation error of sigma_max over ``w_rad_s`` (absolute): the largest
        of :meth:`roundoff_terms`."""
        bound = self.roundoff_terms(w_rad_s)[0]
        return float(np.max(bound[np.isfinite(bound)])) if np.any(np.isfinite(bound)) else float("inf")

    def roundoff_terms(self, w_rad_s: Any) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(first-order bound of the evaluation error of sigma_max, sigma_max) at each of ``w_rad_s``.

        With x = (pI - T)^{-1} U^H B and y = (pI - T)^{-H} (C U)^H (so |C (pI - A)^{-1} dM x| <=
        |y|' |dM| |x|), each step's backward error enters as

        * the Schur form, normwise (T = U^H (A + E) U, ||E||_F <~ n eps ||A||_F): ||E|| ||x|| ||y||;
        * U^H B and C U, componentwise (|d(U^H B)| <~ n eps |U^H| |B|): |y|' |U^H| |B| and |C| |U| |x|;
        * the triangular solve, componentwise (|dT| <~ n eps |pI - T|, Higham 2002, Thm 8.5):
          |y|' |pI - T| |x|;
        * the product (C U) x + D: |C U| |x| + |D|,

        each with the factor 8 n eps (n eps the textbook constant, 8 a margin).  The componentwise terms
        do not change under a diagonal scaling of the realization (the balancing of an almost nilpotent
        A, as in the plant inverse (z P)^{-1} of tests/test_norm_as_given.py, scales by 2^-60: a normwise
        bound of the solve then grew ~1e3 x the norm itself).  Near-zero norms of non-minimal
        realizations (P^{-1} P with poles near z = 1) are dominated by this bound.

        References
        ----------
        N. J. Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed., SIAM 2002 (Thm 8.5,
        triangular systems; sec. 3.5, matrix products); Golub and Van Loan, *Matrix Computations*, 4th ed.
        (sec. 7.5.6, backward stability of the QR algorithm).
        """
        w, pts = self._points(w_rad_s)
        if self.n == 0:
            return np.zeros(w.size), self._sigma_of(np.array(np.broadcast_to(self.d, (w.size,) + self.d.shape)))
        if self.d.shape == (1, 1):
            return self._roundoff_siso(pts)
        x = self._solve(pts, self.b)
        y = self._solve(pts, np.ascontiguousarray(self.c.conj().T), adjoint=True)
        nrm = lambda m: np.linalg.norm(m, axis=(1, 2))  # noqa: E731 - Frobenius >= 2-norm
        eps = np.finfo(float).eps
        with np.errstate(all="ignore"):
            ax, ay_t = np.abs(x), np.swapaxes(np.abs(y), 1, 2)                          # (F, n, m), (F, p, n)
            m_ax = self._abs_t_off @ ax + np.abs(pts[:, None, None] - np.diag(self.t)[None, :, None]) * ax
            componentwise = (ay_t @ m_ax + ay_t @ self._abs_uhb + self._abs_cu @ ax
                             + np.abs(self.c) @ ax + np.abs(self.d)[None])               # (F, p, m)
            err = 8 * self.n * eps * (nrm(componentwise) + self.a_norm * nrm(y) * nrm(x)) + eps * np.linalg.norm(self.d)
            values = self._sigma_of(self.c @ x + self.d)
        err[~np.isfinite(err)] = np.inf
        return err, values

    def _roundoff_siso(self, pts: NDArray) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """:meth:`roundoff_terms` of a SISO system: the same terms on (n, F) arrays (vectors per frequency,
        2-D products instead of stacked ones)."""
        x = self._solve(pts, self.b)[:, :, 0].T                                        # (n, F)
        y = self._solve(pts, np.ascontiguousarray(self.c.conj().T), adjoint=True)[:, :, 0].T
        eps = np.finfo(float).eps
        with np.errstate(all="ignore"):
            ax, ay = np.abs(x), np.abs(y)
            m_ax = self._abs_t_off @ ax + np.abs(np.diag(self.t)[:, None] - pts[None, :]) * ax
            d_abs = abs(self.d[0, 0])
            componentwise = (np.einsum("if,if->f", ay, m_ax) + self._abs_uhb[:, 0] @ ay + self._abs_cu[0] @ ax
                             + np.abs(self.c[0]) @ ax + d_abs)
            norms = np.sqrt(np.einsum("if,if->f", ax, ax) * np.einsum("if,if->f", ay, ay))
            err = 8 * self.n * eps * (componentwise + self.a_norm * norms) + eps * d_abs
            values = np.abs(self.c[0] @ x + self.d[0, 0])
        values[~np.isfinite(values)] = np.inf
        err[~np.isfinite(err)] = np.inf
        return err, values




def bounded_max(fun: Any, lo: float, hi: float, *, xatol: float, maxfun: int = 500) -> tuple[float, float]:
    """max of ``fun`` on [lo, hi] (finite, lo < hi) by Brent's bounded method: (value, w).

    ``scipy.optimize.minimize_scalar(lambda x: -fun(x), bounds=(lo, hi), method="bounded")`` (the
    library's optimizer; a transcription that saved its option handling was not kept: the team uses
    the libraries' algorithms rather than copies).  It only raises the evaluated lower end of a
    norm: the upper end is verified by the level test.
    """
    res = minimize_scalar(lambda x: -fun(x), bounds=(lo, hi), method="bounded",
                          options={"xatol": xatol, "maxiter": maxfun})
    return float(-res.fun), float(res.x)



def level_pencil(a: NDArray, b: NDArray, c: NDArray, d: NDArray, discrete: bool) -> tuple[NDArray, NDArray]:
    """(E, F) of the module docstring, the blocks written in place (the entries np.block would copy)."""
    n, m = b.shape
    size = 2 * n + m
    x, q, u = slice(0, n), slice(n, 2 * n), slice(2 * n, size)
    e, f = np.zeros((size, size)), np.zeros((size, size))
    diag_x, diag_q = np.arange(n), np.arange(n, 2 * n)
    r = np.eye(m) - d.T @ d
    f[x, x], f[x, u] = a, b
    f[u, x], f[u, q], f[u, u] = -(d.T @ c), -b.T, r
    e[diag_x, diag_x] = 1.0
    if discrete:
        e[q, x], e[q, q], e[q, u] = c.T @ c, a.T, c.T @ d
        f[diag_q, diag_q] = 1.0
    else:
        e[diag_q, diag_q] = 1.0
        f[q, x], f[q, q], f[q, u] = -(c.T @ c), -a.T, -(c.T @ d)
    return e, f


def balance(a: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(D^-1 A D, diag(D)) with D of powers of two: ``scipy.linalg.matrix_balance(a, permute=False,
    separate=True)`` (LAPACK dgebal, the same call and so the same numbers) without its wrapper's
    permutation bookkeeping, a sixth of its cost on these matrices."""
    if not np.isfinite(a).all():
        raise ValueError("array must not contain infs or NaNs")
    ba, lo, hi, ps, info = _GEBAL(a, scale=1, permute=0)
    if info < 0:
        raise ValueError(f"xGEBAL exited with the internal error \"illegal value in argument number {-info}.\"")
    scaling = np.ones_like(ps, dtype=float)
    scaling[lo:hi + 1] = ps[lo:hi + 1]
    return ba, scaling


def complex_schur(a: NDArray[np.float64]) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
    """(T, U) with A = U T U^H, U unitary, T upper triangular: ``scipy.linalg.schur(a.astype(complex),
    output="complex")`` (LAPACK zgees, the same call with the same workspace, so the same numbers) without
    its wrapper's checks and workspace query per call."""
    ac = np.array(a, dtype=complex, order="F")
    n = ac.shape[0]
    lwork = _GEES_LWORK.get(n)
    if lwork is None:
        lwork = _GEES_LWORK[n] = int(_GEES(_no_sort, ac, lwork=-1)[-2][0].real)
    out = _GEES(_no_sort, ac, lwork=lwork, overwrite_a=1, sort_t=0)
    if out[-1] != 0:
        raise np.linalg.LinAlgError(f"Schur form (zgees) did not converge (LAPACK info={out[-1]})")
    return out[0], out[-3]


def hessenberg_q(a: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(H, Q) with A = Q H Q', H upper Hessenberg: ``scipy.linalg.hessenberg(a, calc_q=True)`` (LAPACK
    dgebal without scaling or permuting, dgehrd, dorghr: the same calls with the same workspace, so the
    same numbers) without its wrapper's checks and two workspace queries per call."""
    n = a.shape[0]
    if n <= 2:
        return np.array(a, dtype=float), np.eye(n)
    lwork = _HESS_LWORK.get(n)
    if lwork is None:
        lwork = _HESS_LWORK[n] = (_compute_lwork(_GEHRD_LWORK, n, lo=0, hi=n - 1),
                                  _compute_lwork(_ORGHR_LWORK, n, lo=0, hi=n - 1))
    ba, lo, hi, _, info = _GEBAL(a, scale=0, permute=0)       # lo = 0, hi = n - 1: scipy's calls exactly
    hq, tau, info = _GEHRD(ba, lo=lo, hi=hi, lwork=lwork[0], overwrite_a=1)
    if info != 0:
        raise ValueError(f"gehrd (hessenberg) failed (LAPACK info={info})")
    h = np.triu(hq, -1)
    q, info = _ORGHR(a=hq, tau=tau, lo=lo, hi=hi, lwork=lwork[1], overwrite_a=1)
    if info != 0:
        raise ValueError(f"orghr (hessenberg) failed (LAPACK info={info})")
    return h, q


#: LAPACK workspace sizes of dgehrd and dorghr per matrix size.
_HESS_LWORK: dict[int, tuple[int, int]] = {}


def _no_sort(_x: Any) -> None:
    return None


#: LAPACK workspace size of zgees per matrix size: the query depends on the size only.
_GEES_LWORK: dict[int, int] = {}


#: LAPACK workspace size of dggev per pencil size: the query depends on the size only.
_GGEV_LWORK: dict[int, int] = {}


def pencil_eigvals(f: NDArray, e: NDArray) -> tuple[NDArray, NDArray]:
    """Homogeneous eigenvalues (alpha, beta) of the pencil f - lambda e.

    The LAPACK call ``scipy.linalg.eig(f, e, right=False,
    homogeneous_eigvals=True)`` makes (dggev, the same workspace query,
    no eigenvectors), without its wrapper's overhead; the arrays are fresh,
    so LAPACK may overwrite them.
    """
    if not (np.isfinite(f).all() and np.isfinite(e).all()):
        raise ValueError("array must not contain infs or NaNs")
    ggev = _GGEV
    size = f.shape[0]
    lwork = _GGEV_LWORK.get(size)
    if lwork is None:
        lwork = _GGEV_LWORK[size] = int(ggev(f, e, lwork=-1)[-2][0].real)
    alphar, alphai, beta, _, _, _, info = ggev(f, e, 0, 0, lwork, 1, 1)
    if info != 0:
        raise np.linalg.LinAlgError(f"generalized eig algorithm (ggev) did not converge (LAPACK info={info})")
    w = np.vstack((alphar + _I * alphai, beta))    # as scipy.linalg.eig forms them (beta complex)
    return w[0], w[1]


_GGEV = sla.get_lapack_funcs("ggev", (np.zeros((1, 1)), np.zeros((1, 1))))
_GEBAL = sla.get_lapack_funcs("gebal", (np.zeros((1, 1)),))
_GEES = sla.get_lapack_funcs("gees", (np.zeros((1, 1), dtype=complex),))
_GEHRD, _GEHRD_LWORK, _ORGHR, _ORGHR_LWORK = sla.get_lapack_funcs(("gehrd", "gehrd_lwork", "orghr", "orghr_lwork"),
                                                                  (np.zeros((1, 1)),))
_I = np.array(1j, dtype="F")    # scipy.linalg._decomp's constant
