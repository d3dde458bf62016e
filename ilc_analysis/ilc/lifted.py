"""Lifted (finite-trial) analysis of an ILC law on a plant, matrix-free.

For trial length N the input recursion v^{j+1} = M v^j + c has
M = Q_N (I + sign K_N P_N), where P_N, the causal part of K_N and a causal
Q_N are lower-triangular Toeplitz matrices, K_N contains an N x N advance
(upper shift) and a zero-phase Q_N = F^T F is full and symmetric.  The
N x N matrix is never formed: the mat-vec is the very update used by the
runtime (:meth:`LearningLaw.update` with e = P v), O(N) through
second-order sections, and the transpose runs the filters in reversed
time.  Then

* sigma_max(M) by LOBPCG on M^T M (``scipy.sparse.linalg.lobpcg``) from a
  start block of half-sine-windowed sinusoids at the frequency of the
  certified H-infinity peak (the top singular vectors of a Toeplitz
  matrix are close to such windowed sinusoids) plus a seeded random
  vector; Krylov methods without that start stall at large N because the
  top singular values of a Toeplitz matrix cluster (gap ~ 1/N^2).  The
  result is a Rayleigh-Ritz value, hence a lower bound of sigma_max
  (within 1e-8 relative in the tests; ~1e-3 where |E| has a broad flat
  top); the certified upper bound for a causal law is ||E||_inf,
* rho(M) by ARPACK Arnoldi (``eigs``) — for a causal law M is lower
  triangular with constant diagonal and rho is that diagonal exactly,
  which is returned instead (Arnoldi on a defective Toeplitz matrix is
  unreliable), and
* the converged error of the finite trial by GMRES on (I - M) v = c.

Relation to the H-infinity bound: the error is recorded rel.deg samples
past the last input, so for a causal Q, M = T_N(E) is the Toeplitz
truncation of the error operator and sigma_max(M) <= ||E||_inf, with
equality approached as N grows; for a zero-phase Q = F^T F,
sigma_max(M) <= ||Q1||_inf^2 ||1 + sign K P||_inf.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse.linalg as spla
from numpy.typing import NDArray

from ilc_analysis.exceptions import ConditionViolated
from ilc_analysis.ilc.convergence import LearningLaw, lti_filter
from ilc_analysis.systems.operators import Advanced
from ilc_analysis.arguments import positive_int
from ilc_analysis.results import ShortRepr

ARNOLDI_MAX_N = 4000
LOBPCG_MAXITER = 20
FFT_MAX_N = 20000

__all__ = ["LiftedAnalysis", "lifted_operator", "toeplitz_operator", "lifted_analysis", "lifted_converged_error", "dense_matrix"]


def lifted_operator(law: LearningLaw, plant: Any, n: int) -> spla.LinearOperator:
    """M = Q (I + sign K P) as a matrix-free N x N LinearOperator.

    The error is recorded ``law.advance`` samples past the last input
    (P maps N inputs to N + advance errors), so K P is the exact Toeplitz
    truncation T_N(z^m H P) and, for a causal Q, M = T_N(E).
    """
    pf = lti_filter(plant)
    m = law.advance

    def matmat(x: NDArray[np.float64]) -> NDArray[np.float64]:
        v = np.asarray(x, float).reshape(n, -1).T                       # (k, n): filters run on axis -1
        e = pf.apply(np.concatenate([v, np.zeros((v.shape[0], m))], axis=1))
        return law.update(v, e).T

    def rmatmat(y: NDArray[np.float64]) -> NDArray[np.float64]:
        w = np.asarray(y, float).reshape(n, -1).T
        dv, de = law.update_transpose(w)
        return (dv + pf.apply_transpose(de)[:, :n]).T

    return spla.LinearOperator((n, n), matvec=lambda x: matmat(x)[:, 0], rmatvec=lambda y: rmatmat(y)[:, 0],
                               matmat=matmat, rmatmat=rmatmat, dtype=np.float64)


def toeplitz_operator(first_column: NDArray[np.float64]) -> spla.LinearOperator:
    """Lower-triangular Toeplitz T_N(h) with FFT mat-vecs (zero-padded to 2N).

    Blocks of vectors are transformed in one call; the transpose is the
    correlation, i.e. the convolution of the time-reversed input.
    """
    h = np.asarray(first_column, float)
    n = h.size
    nfft = 1 << int(np.ceil(np.log2(2 * n)))
    hf = np.fft.rfft(h, nfft)[:, None]

    def matmat(x: NDArray[np.float64]) -> NDArray[np.float64]:
        x = np.asarray(x, float).reshape(n, -1)
        return np.fft.irfft(np.fft.rfft(x, nfft, axis=0) * hf, nfft, axis=0)[:n]

    def rmatmat(y: NDArray[np.float64]) -> NDArray[np.float64]:
        return matmat(np.asarray(y, float).reshape(n, -1)[::-1])[::-1]

    return spla.LinearOperator((n, n), matvec=lambda x: matmat(x)[:, 0], rmatvec=lambda y: rmatmat(y)[:, 0],
                               matmat=matmat, rmatmat=rmatmat, dtype=np.float64)


def dense_matrix(op: spla.LinearOperator) -> NDArray[np.float64]:
    """Form the dense matrix column by column (tests and benchmarks only)."""
    n = op.shape[1]
    return np.column_stack([op.matvec(np.eye(n)[:, i]) for i in range(n)])


@dataclass(frozen=True, repr=False)
class LiftedAnalysis(ShortRepr):
    """Finite-trial verdicts of one law on one plant.

    Attributes
    ----------
    n : int
        Trial length in samples.
    sigma_max : float
        Largest singular value of M (monotone convergence in the 2-norm iff < 1).
    spectral_radius : float
        rho(M) (asymptotic convergence iff < 1).
    rho_method : str
        "diagonal" (exact, lower-triangular M) or "arnoldi".
    """

    n: int
    sigma_max: float
    spectral_radius: float
    rho_method: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"n": self.n, "sigma_max": self.sigma_max, "spectral_radius": self.spectral_radius,
                "rho_method": self.rho_method, "monotone": self.sigma_max < 1.0,
                "asymptotic": self.spectral_radius < 1.0}


def _unit(n: int, i: int) -> NDArray[np.float64]:
    e = np.zeros(n)
    e[i] = 1.0
    return e


def _triangular_diagonal(law: LearningLaw, op: spla.LinearOperator) -> NDArray[np.float64] | None:
    """The diagonal of M if M is lower triangular, else None.

    M is lower triangular when Q is causal and the advance of K does not
    exceed the plant's relative degree; this is checked numerically on
    the columns where truncation acts (the first, the middle and the last
    ``advance + 1``).  Toeplitz structure makes the interior diagonal the
    first column's first entry; only the last ``advance`` rows may differ.
    """
    if law.q.zero_phase:
        return None
    n = op.shape[0]
    cols = sorted({0, n // 2, *range(max(0, n - law.advance - 1), n)})
    diag = []
    for j in cols:
        col = op.matvec(_unit(n, j))
        scale = np.max(np.abs(col)) + 1e-300
        if np.any(np.abs(col[:j]) > 1e-12 * scale):
            return None
        diag.append(col[j])
    return np.asarray(diag)


def _start_block(n: int, dt_s: float, peak_hz: float, rng: np.random.Generator) -> NDArray[np.float64]:
    k = np.arange(n)
    win1 = np.sin(np.pi * (k + 1) / (n + 1))
    win2 = np.sin(2 * np.pi * (k + 1) / (n + 1))
    ph = 2 * np.pi * peak_hz * dt_s * k
    cols = [win1 * np.cos(ph), win2 * np.cos(ph), rng.standard_normal(n)]
    if np.any(np.abs(np.sin(ph)) > 1e-12):
        cols.insert(1, win1 * np.sin(ph))
    return np.column_stack(cols)


def _sigma_max(op: spla.LinearOperator, law: LearningLaw, plant: Any, rng: np.random.Generator) -> float:
    """Largest singular value by LOBPCG on M^T M (see the module docstring)."""
    from ilc_analysis.ilc.convergence import error_operator
    from ilc_analysis.norms.certified import grid_norm

    n = op.shape[0]
    if n <= 64:
        return float(np.linalg.svd(dense_matrix(op), compute_uv=False)[0])
    # A coarse grid locates the peak well enough for a start vector.
    peak_hz = grid_norm(error_operator(law, plant), n=256)[1] / (2 * np.pi)
    gram = spla.LinearOperator((n, n), matvec=lambda x: op.rmatmat(op.matmat(np.reshape(x, (n, 1))))[:, 0],
                               matmat=lambda x: op.rmatmat(op.matmat(x)), dtype=np.float64)
    x0 = _start_block(n, Advanced.of(plant).dt_s, peak_hz, rng)
    ax0 = op.matmat(x0)
    scale = float(np.max(np.linalg.norm(ax0, axis=0) / np.linalg.norm(x0, axis=0))) ** 2
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)     # LOBPCG reports its best iterate on maxiter
        try:
            lam = spla.lobpcg(gram, x0, largest=True, tol=1e-10 * max(scale, 1e-300), maxiter=LOBPCG_MAXITER)[0]
        except (ValueError, np.linalg.LinAlgError):       # e.g. an exploding M (unstable L): the start's
            lam = np.array([scale])                       # Rayleigh quotient, still a lower bound
    return float(np.sqrt(max(float(np.max(lam)), scale)))


def lifted_analysis(law: LearningLaw, plant: Any, n: int, *, seed: int = 0) -> LiftedAnalysis:
    """sigma_max and rho of the trial-to-trial matrix for trial length ``n``.

    Parameters
    ----------
    law : LearningLaw
    plant : Lti or convertible
        Discrete plant from v to e.
    n : int
        Trial length in samples (>= 3).
    seed : int, keyword-only
        Seed of the ARPACK starting vector (reproducible results).
    """
    n = positive_int("n", n)
    op = lifted_operator(law, plant, n)
    rng = np.random.default_rng(seed)
    v0 = rng.standard_normal(n)
    diag = _triangular_diagonal(law, op)
    if diag is not None and n <= FFT_MAX_N and np.allclose(diag, diag[0], rtol=1e-12, atol=1e-300):
        # Lower-triangular Toeplitz: M = T_N(first column); FFT mat-vecs (the
        # O(N) section filters win above FFT_MAX_N).
        smax = _sigma_max(toeplitz_operator(op.matvec(_unit(n, 0))), law, plant, rng)
        return LiftedAnalysis(n, smax, float(np.max(np.abs(diag))), "diagonal")
    smax = _sigma_max(op, law, plant, rng)
    if diag is not None:
        return LiftedAnalysis(n, smax, float(np.max(np.abs(diag))), "diagonal")
    if n > ARNOLDI_MAX_N:
        # Arnoldi on a large non-normal Toeplitz-like M stalls; rho <= sigma_max is certified.
        return LiftedAnalysis(n, smax, smax, f"upper bound (sigma_max); arnoldi skipped above N = {ARNOLDI_MAX_N}")
    try:
        vals = spla.eigs(op, k=1, which="LM", v0=v0, return_eigenvectors=False, tol=1e-10,
                         ncv=min(n, 40), maxiter=50 * n)
        rho, how = float(np.max(np.abs(vals))), "arnoldi"
    except spla.ArpackNoConvergence:
        rho, how = smax, "upper bound (sigma_max); arnoldi did not converge"
    return LiftedAnalysis(n, smax, rho, how)


def lifted_converged_error(law: LearningLaw, plant: Any, d: NDArray[np.float64], *,
                           rtol: float = 1e-12) -> NDArray[np.float64]:
    """Exact finite-trial e_inf: solve (I - M) v = Q sign K d, return P v + d.

    ``d`` is the error record without ILC (n + advance samples).
    """
    d = np.ravel(np.asarray(d, float))
    m = law.advance
    n = d.size - m
    op = lifted_operator(law, plant, n)
    rhs = law.q.apply(law.sign * law.learning_term(d, n))
    a = spla.LinearOperator((n, n), matvec=lambda v: np.ravel(v) - op.matvec(v), dtype=np.float64)
    v, info = spla.gmres(a, rhs, rtol=rtol, atol=0.0, restart=60, maxiter=50)
    if info != 0:
        raise ConditionViolated(f"gmres: expected convergence of (I - M) v = c, got info={info} (M may not contract)")
    return lti_filter(plant).apply(np.concatenate([v, np.zeros(m)])) + d
