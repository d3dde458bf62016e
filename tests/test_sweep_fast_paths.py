"""Issue 7 (sweep throughput): the fast paths give the very numbers of the paths they replace.

Each fast path is checked bit for bit (``np.array_equal`` / ``==``, no tolerance) against the
code it replaced, written out here as the reference oracle, or against the library call it
transcribes (scipy's bounded Brent method, ``scipy.linalg.eig``, ``scipy.signal.butter``);
the one-frequency evaluator is also checked against an independent mpmath evaluation.
Bit-identity is the claim because the sweep's verdicts and certified intervals must not move
at all (not "within a tolerance").
"""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
import scipy.linalg as sla
import scipy.signal as sig
from hypothesis import given
from hypothesis import strategies as st
from scipy.optimize import minimize_scalar

from ilc_analysis.norms import certified as norms, kernels as norm_kernels
from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.ilc.filters import robust_filter
from ilc_analysis.systems.operators import _parallel
from ilc_analysis.systems.lti import Lti, series

from strategies import log_uniform

SEEDS = st.integers(0, 2**32 - 1)


def _normal_stable(rng: np.random.Generator, n: int, radius: float) -> np.ndarray:
    """Real normal matrix (rotated block diagonal of 1x1 and 2x2 rotation-scaling blocks),
    eigenvalues of modulus <= radius: ||(zI - A)^-1|| <= 1 / (1 - radius) on |z| = 1."""
    blocks, left = [], n
    while left:
        r = radius * rng.uniform(0.0, 1.0)
        if left >= 2 and rng.uniform() < 0.5:
            th = rng.uniform(0.0, np.pi)
            blocks.append(r * np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]]))
            left -= 2
        else:
            blocks.append(np.array([[r * rng.choice([-1.0, 1.0])]]))
            left -= 1
    q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    return q @ sla.block_diag(*blocks) @ q.T


def _sigma(seed: int, n: int, dt_s: float | None) -> tuple[norm_kernels.SigmaEvaluator, tuple[np.ndarray, ...]]:
    rng = np.random.default_rng(seed)
    a = _normal_stable(rng, n, 0.95)
    if dt_s is None:                                    # continuous: shift the spectrum to Re s <= -0.05
        a = a - np.eye(n)
    b, c, d = rng.normal(size=(n, 1)), rng.normal(size=(1, n)), rng.normal(size=(1, 1))
    return norm_kernels.SigmaEvaluator(a, b, c, d, dt_s), (a, b, c, d)


# ------------------------------------------------------------------------ one-frequency evaluation
@given(seed=SEEDS, n=st.integers(1, 12), dt_s=st.one_of(st.none(), log_uniform(1e-5, 1e-1)),
       frac=st.floats(0.0, 1.0))
def test_one_frequency_path_is_the_batched_evaluation(seed, n, dt_s, frac):
    """sigma(w) for a float w (the refinements' path) == |response| of the one-element array path."""
    sig_, _ = _sigma(seed, n, dt_s)
    w = frac * (np.pi / dt_s if dt_s is not None else 1e4)
    fast = sig_(float(w))
    ref = np.abs(sig_.response(np.array([w]))[:, 0, 0])
    ref[~np.isfinite(ref)] = np.inf
    assert fast.shape == (1,) and np.array_equal(fast, ref)
    assert np.array_equal(sig_(np.float64(w)), ref)


@given(seed=SEEDS, n=st.integers(1, 6), dt_s=log_uniform(1e-4, 1e-1), frac=st.floats(0.0, 1.0))
def test_one_frequency_path_against_mpmath(seed, n, dt_s, frac):
    """|C (zI - A)^-1 B + D| at z = e^{jwT} in 30 digits.  Tolerance: A is normal with spectral
    radius <= 0.95, so the resolvent norm is <= 20 and the double evaluation errs by
    ~ n eps ||A|| 20 ||B|| ||C|| < 1e-12 (||.|| ~ n); 1e-10 (1 + ||B|| ||C||) has margin."""
    sig_, (a, b, c, d) = _sigma(seed, n, dt_s)
    w = frac * np.pi / dt_s
    mpmath.mp.dps = 30
    z = mpmath.exp(1j * mpmath.mpf(w) * mpmath.mpf(dt_s))
    m = mpmath.matrix([[(z if i == j else 0) - mpmath.mpf(a[i, j]) for j in range(n)] for i in range(n)])
    x = mpmath.lu_solve(m, mpmath.matrix([mpmath.mpf(v) for v in b[:, 0]]))
    h = sum(mpmath.mpf(c[0, i]) * x[i] for i in range(n)) + mpmath.mpf(d[0, 0])
    tol = 1e-10 * (1.0 + np.linalg.norm(b) * np.linalg.norm(c))
    assert abs(float(sig_(float(w))[0]) - float(abs(h))) <= tol


def test_one_frequency_path_on_a_pole_is_infinite():
    """A pole on the point: inf, as the batched path says."""
    s = norm_kernels.SigmaEvaluator(np.array([[1.0]]), np.array([[1.0]]), np.array([[1.0]]), np.array([[0.0]]), 1e-3)
    assert s(0.0)[0] == np.inf
    assert s(np.array([0.0]))[0] == np.inf


# ------------------------------------------------------------------------ bounded Brent maximization
@given(coef=st.lists(st.floats(-3.0, 3.0), min_size=4, max_size=4), lo=st.floats(0.0, 1e3),
       width=log_uniform(1e-9, 1e3), xatol=st.sampled_from(["rel", 1e-5, 1e-10]))
def test_bounded_max_is_scipy_bounded(coef, lo, width, xatol):
    """_bounded_max(f) == minimize_scalar(-f, method="bounded"): same maximizer and value, bit for bit."""
    hi = lo + width
    if not hi > lo:
        return
    tol = max(1e-15 * hi, 1e-300) if xatol == "rel" else xatol
    c0, c1, c2, c3 = coef

    def f(x):
        return math.cos(c0 * x) * math.exp(-abs(c1) * (x - lo) ** 2 / width ** 2) + c2 * math.sin(c3 * x) ** 3

    ref = minimize_scalar(lambda x: -f(x), bounds=(lo, hi), method="bounded", options={"xatol": tol})
    value, w = norm_kernels.bounded_max(f, lo, hi, xatol=tol)
    assert float(-ref.fun) == value and float(ref.x) == w


@given(seed=SEEDS, n=st.integers(1, 10), frac=st.floats(0.0, 1.0), half=st.floats(1e-6, 0.5))
def test_bounded_max_on_a_norm_evaluation_is_scipy_bounded(seed, n, frac, half):
    """The same on sigma_max of a system (the refinements' objective)."""
    s, _ = _sigma(seed, n, 1e-3)
    nyq = np.pi / 1e-3
    lo, hi = max(0.0, (frac - half) * nyq), min(nyq, (frac + half) * nyq)
    ref = minimize_scalar(lambda x: -float(s(x)[0]), bounds=(lo, hi), method="bounded",
                          options={"xatol": max(1e-15 * hi, 1e-300)})
    value, w = norm_kernels.bounded_max(lambda x: float(s(x)[0]), lo, hi, xatol=max(1e-15 * hi, 1e-300))
    assert float(-ref.fun) == value and float(ref.x) == w


# ------------------------------------------------------------------------ level-gamma pencil
def _block_pencil(a, b, c, d, discrete):
    """The pencil as the module docstring writes it, by np.block (the replaced code)."""
    n, m = b.shape
    i_n, z_nm, z_mn = np.eye(n), np.zeros((n, m)), np.zeros((m, n))
    ctc, ctd, dtc = c.T @ c, c.T @ d, d.T @ c
    r = np.eye(m) - d.T @ d
    if discrete:
        e = np.block([[i_n, np.zeros((n, n)), z_nm], [ctc, a.T, ctd], [z_mn, z_mn, np.zeros((m, m))]])
        f = np.block([[a, np.zeros((n, n)), b], [np.zeros((n, n)), i_n, z_nm], [-dtc, -b.T, r]])
    else:
        e = sla.block_diag(i_n, i_n, np.zeros((m, m)))
        f = np.block([[a, np.zeros((n, n)), b], [-ctc, -a.T, -ctd], [-dtc, -b.T, r]])
    return e, f


@given(seed=SEEDS, n=st.integers(1, 8), m=st.integers(1, 3), p=st.integers(1, 3), discrete=st.booleans(),
       gamma=log_uniform(1e-3, 1e3))
def test_pencil_and_its_eigenvalues_are_the_block_matrix_and_scipy_eig(seed, n, m, p, discrete, gamma):
    rng = np.random.default_rng(seed)
    a, b, c, d = rng.normal(size=(n, n)), rng.normal(size=(n, m)), rng.normal(size=(p, n)), rng.normal(size=(p, m))
    e, f = norm_kernels.level_pencil(a, b, c / gamma, d / gamma, discrete)
    e_ref, f_ref = _block_pencil(a, b, c / gamma, d / gamma, discrete)
    assert np.array_equal(e, e_ref) and np.array_equal(f, f_ref)
    alpha_ref, beta_ref = sla.eig(f_ref, e_ref, right=False, homogeneous_eigvals=True)
    alpha, beta = norm_kernels.pencil_eigvals(e=e.copy(), f=f.copy())
    assert np.array_equal(alpha, alpha_ref) and np.array_equal(beta, beta_ref)
    assert alpha.dtype == alpha_ref.dtype and beta.dtype == beta_ref.dtype


def test_pencil_eigenvalues_refuse_non_finite_entries():
    e, f = np.eye(3), np.eye(3)
    f[1, 2] = np.nan
    with pytest.raises(ValueError, match="infs or NaNs"):
        norm_kernels.pencil_eigvals(f, e)


# ------------------------------------------------------------------------ interconnections
def _lti(rng, n, dt_s):
    return Lti(rng.normal(size=(n, n)), rng.normal(size=(n, 1)), rng.normal(size=(1, n)), rng.normal(size=(1, 1)),
               dt_s)


@given(seed=SEEDS, n1=st.integers(0, 6), n2=st.integers(0, 6))
def test_series_and_parallel_are_the_block_interconnections(seed, n1, n2):
    """The matrices of the replaced np.block code, and H2 H1 / H1 + H2 by an independent evaluation."""
    rng = np.random.default_rng(seed)
    g1, g2 = _lti(rng, n1, 1e-3), _lti(rng, n2, 1e-3)
    s = series(g1, g2)
    assert np.array_equal(s.a, np.block([[g1.a, np.zeros((n1, n2))], [g2.b @ g1.c, g2.a]]))
    assert np.array_equal(s.b, np.vstack([g1.b, g2.b @ g1.d]))
    assert np.array_equal(s.c, np.hstack([g2.d @ g1.c, g2.c]))
    assert np.array_equal(s.d, g2.d @ g1.d)
    par = _parallel(g1, g2)
    assert np.array_equal(par.a, np.block([[g1.a, np.zeros((n1, n2))], [np.zeros((n2, n1)), g2.a]]))
    # Independent: dense solves at points well away from the spectra (|z| = 10 * (1 + ||A||)).
    z = 10.0 * (1.0 + max(np.linalg.norm(g1.a), np.linalg.norm(g2.a))) * np.exp(1j * np.array([0.3, 1.7]))

    def h(g, zz):
        return np.array([(g.c @ np.linalg.solve(x * np.eye(g.order) - g.a, g.b))[0, 0] if g.order else 0.0
                         for x in zz]) + g.d[0, 0]
    h1, h2 = h(g1, z), h(g2, z)
    # Resolvents of norm <= 1/(9 (1 + ||A||)) here: double roundoff ~1e-15 relative; 1e-10 has margin.
    assert np.allclose(s.evaluate(z), h1 * h2, rtol=1e-10, atol=1e-12)
    assert np.allclose(par.evaluate(z), h1 + h2, rtol=1e-10, atol=1e-12)


@given(dt=log_uniform(1e-6, 1.0), rel=st.floats(-1e-11, 1e-11))
def test_series_time_domain_check_is_np_isclose(dt, rel):
    """series refuses two periods exactly when np.isclose(rtol=1e-12, atol=0) says they differ."""
    rng = np.random.default_rng(0)
    dt2 = dt * (1.0 + rel)
    g1, g2 = _lti(rng, 1, dt), _lti(rng, 1, dt2)
    if np.isclose(dt, dt2, rtol=1e-12, atol=0):
        series(g1, g2)
    else:
        with pytest.raises(InvalidParameter, match=r"^systems: expected the same time domain"):
            series(g1, g2)


def test_lti_validation_unchanged():
    """The faster validation still refuses what it refused, naming the argument."""
    with pytest.raises(InvalidParameter, match=r"^a: expected finite entries"):
        Lti(np.array([[np.nan]]), [[1.0]], [[1.0]], [[0.0]], 1e-3)
    with pytest.raises(InvalidParameter, match=r"^b: expected shape"):
        Lti(np.eye(2), np.ones((2, 2)), np.ones((1, 2)), [[0.0]], 1e-3)
    with pytest.raises(InvalidParameter, match=r"^a: expected a square matrix"):
        Lti(np.ones((2, 3)), np.ones((2, 1)), np.ones((1, 3)), [[0.0]])
    g = Lti([[0.5]], [1], [[2]], 0, 1e-3)                       # lists and ints are converted
    assert g.a.dtype == np.float64 and g.d.shape == (1, 1) and not g.a.flags.writeable
    assert g.evaluate([2.0])[0] == pytest.approx(2.0 * 1.0 / (2.0 - 0.5))


# ------------------------------------------------------------------------ robust filter, grids
@given(order=st.integers(1, 12), frac=log_uniform(1e-4, 0.98), dt_s=log_uniform(1e-5, 1e-1))
def test_robust_filter_sos_is_scipy_butter_sos(order, frac, dt_s):
    """One butter design: the sos is scipy.signal.butter(output="sos"), bit for bit (signs of zeros too)."""
    fc = frac * 0.5 / dt_s
    try:
        q = robust_filter(order, fc, dt_s)
    except InvalidParameter:                # a realization check refusing: not the point here
        return
    ref = sig.butter(order, fc, btype="low", output="sos", fs=1.0 / dt_s)
    assert q.sos.shape == ref.shape and np.array_equal(q.sos, ref)
    assert np.array_equal(np.signbit(q.sos), np.signbit(ref))


@pytest.mark.parametrize("dt_s,n", [(None, 1000), (1e-3, 128), (7.3e-4, 64), (1.0, 1000)])
def test_frequency_grid_is_cached_read_only(dt_s, n):
    w = norms._frequency_grid(dt_s, n)
    if dt_s is None:
        ref = np.geomspace(1e-3, 1e6, n)
    else:
        nyq = np.pi / dt_s
        ref = np.unique(np.concatenate([np.geomspace(nyq * 1e-6, nyq, n // 2), np.linspace(0.0, nyq, n // 2)]))
    assert np.array_equal(w, ref) and norms._frequency_grid(dt_s, n) is w
    with pytest.raises(ValueError):
        w[0] = 1.0


# ------------------------------------------------------------------------ the grid's evaluator
def _masked_swap_freqresp(sys, w):
    """hessenberg_freqresp as it was (rows swapped by masked indexing): the reference."""
    n = sys.order
    pts = np.exp(1j * w * sys.dt_s)
    ab, (scale, _) = sla.matrix_balance(sys.a, permute=False, separate=True)
    h, q = sla.hessenberg(ab, calc_q=True)
    bq, cq = q.T @ (sys.b[:, 0] / scale), (sys.c[0] * scale) @ q
    m = np.repeat(-h.astype(complex)[:, :, None], w.size, axis=2)
    m[np.arange(n), np.arange(n), :] += pts[None, :]
    rhs = np.repeat(bq.astype(complex)[:, None], w.size, axis=1)
    with np.errstate(all="ignore"):
        for k in range(n - 1):
            swap = np.abs(m[k + 1, k]) > np.abs(m[k, k])
            if np.any(swap):
                top, low = m[k, k:, :], m[k + 1, k:, :]
                top[:, swap], low[:, swap] = low[:, swap], top[:, swap].copy()
                rhs[k, swap], rhs[k + 1, swap] = rhs[k + 1, swap], rhs[k, swap].copy()
            ell = m[k + 1, k] / m[k, k]
            m[k + 1, k:] -= ell[None, :] * m[k, k:]
            rhs[k + 1] -= ell * rhs[k]
        x = np.empty_like(rhs)
        for i in range(n - 1, -1, -1):
            x[i] = (rhs[i] - np.einsum("jf,jf->f", m[i, i + 1:], x[i + 1:])) / m[i, i]
    return cq @ x + sys.d[0, 0]


@given(seed=SEEDS, n=st.integers(1, 16), scale=log_uniform(1e-2, 1e1))
def test_grid_evaluator_swaps_rows_as_before(seed, n, scale):
    """Pivoting rows swapped by selection (np.where) instead of masked indexing: the same response."""
    rng = np.random.default_rng(seed)
    g = Lti(scale * rng.normal(size=(n, n)), rng.normal(size=(n, 1)), rng.normal(size=(1, n)),
            rng.normal(size=(1, 1)), 1e-3)
    w = norms._frequency_grid(1e-3, 128)
    assert np.array_equal(norms.hessenberg_freqresp(g, w), _masked_swap_freqresp(g, w), equal_nan=True)


@given(seed=SEEDS, n1=st.integers(0, 5), n2=st.integers(0, 5), adv1=st.integers(0, 3), adv2=st.integers(0, 3))
def test_advanced_sum_is_the_sum_over_delayed_sides(seed, n1, n2, adv1, adv2):
    """plus() with one side already at the common advance used as is == the old series with z^0."""
    from ilc_analysis.systems.operators import Advanced, delay

    rng = np.random.default_rng(seed)
    x, y = Advanced(_lti(rng, n1, 1e-3), adv1), Advanced(_lti(rng, n2, 1e-3), adv2)
    got = x.plus(y)
    m = max(adv1, adv2)
    ref = _parallel(series(x.causal, delay(m - adv1, 1e-3)), series(y.causal, delay(m - adv2, 1e-3)))
    assert got.advance == m
    for name in "abcd":
        assert np.array_equal(getattr(got.causal, name), getattr(ref, name))
    with pytest.raises(InvalidParameter, match=r"^systems: expected the same time domain"):
        x.plus(Advanced(_lti(rng, n2, 2e-3), adv2))
