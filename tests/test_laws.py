"""ILC laws beyond inversion against closed forms and dense lifted matrices.

References are independent of the code under test: closed forms worked
here for a first-order plant P = b/(z - a) (Markov parameters h_k = b a^(k-1)),
dense lifted matrices built from ``scipy.signal.dimpulse`` / ``sosfilt`` on
the identity and dense numpy solves/SVDs/eigenvalues.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.signal as sig
from hypothesis import given
from hypothesis import strategies as st

from ilc_analysis.ilc.convergence import LearningLaw, lti_filter, simulate_trials
from ilc_analysis.ilc.filters import learning_operator, robust_filter, unit_filter
from ilc_analysis.verdicts.law_convergence import law_verdicts, lifted_verdicts
from ilc_analysis.ilc.laws import gradient_law, lti_law, p_law, pd_law, tf_to_lti
from ilc_analysis.ilc.lifted import dense_matrix, lifted_operator
from ilc_analysis.ilc.norm_optimal import norm_optimal_law

T = 1e-3


def _first_order(a: float, b: float):
    return tf_to_lti("num", [b], "den", [1.0, -a], T)


def _toeplitz_g(num, den, n: int, m: int) -> np.ndarray:
    """Rows m..m+n-1 of the lifted plant from scipy's impulse response (independent of lti_filter)."""
    h = np.ravel(sig.dimpulse((num, den, T), n=n + m)[1][0])
    col = h[m:m + n]
    return sla.toeplitz(col, np.zeros(n))


def _dense_q(q, n: int) -> np.ndarray:
    """The lifted Q from scipy.signal.sosfilt on the identity (F^T F when zero-phase)."""
    if q.order == 0:
        return np.eye(n)
    f = sig.sosfilt(q.sos, np.eye(n), axis=0)
    return f.T @ f if q.zero_phase else f


# ----------------------------------------------------------------- closed forms
@pytest.mark.parametrize("a,b,gamma", [(0.9, 0.1, 5.0), (0.5, 1.0, 0.8), (-0.6, 0.3, 2.0), (0.95, 0.05, 30.0)])
def test_p_type_first_order_closed_form(a, b, gamma):
    """1 - gamma z P = ((1 - gamma b) z - a)/(z - a): |.| is monotone in cos w, so the
    L-inf norm is the larger of w = 0 and w = pi; rho = |1 - gamma b| (the constant diagonal)."""
    p = _first_order(a, b)
    law = p_law(p, unit_filter(T), gain=gamma)
    c = 1.0 - gamma * b
    hinf = max(abs((c - a) / (1 - a)), abs((c + a) / (1 + a)))
    res = law_verdicts(law, p, 120)
    f = res.frequency_condition
    # The certified interval has relative width <= 1e-6 (ilc_analysis.norms.certified) around the true norm.
    assert f.hinf_lower <= hinf * (1 + 1e-9) and f.hinf_upper >= hinf * (1 - 1e-12)
    assert f.hinf_upper == pytest.approx(hinf, rel=1e-6)
    assert res.lifted.rho == pytest.approx(abs(c), rel=1e-12, abs=1e-15)
    # sigma_max of the Toeplitz truncation never exceeds the symbol's norm (error and input alike).
    assert res.lifted.sigma_max_input <= hinf * (1 + 1e-9)
    assert res.lifted.sigma_max_error <= hinf * (1 + 1e-9)
    assert res.lifted.monotone_error == (hinf < 1 - 1e-6) or hinf > 1


@given(gamma=st.floats(-50.0, 50.0), a=st.floats(-0.95, 0.95), b=st.floats(0.01, 2.0),
       causal_q=st.booleans())
def test_p_type_rho_is_one_minus_gamma_h_m_for_all_gains(gamma, a, b, causal_q):
    """rho = |q0 (1 - gamma h_1)| with h_1 = b the first Markov parameter of P and q0 that of Q
    (lower-triangular Toeplitz M with constant diagonal)."""
    p = _first_order(a, b)
    q = robust_filter(2, 50.0, T) if causal_q else unit_filter(T)
    q0 = q.sos[0, 0] * np.prod(q.sos[1:, 0]) if causal_q else 1.0
    res = lifted_verdicts(p_law(p, q, gain=gamma), p, 40)
    expected = abs(q0 * (1.0 - gamma * b))
    # the diagonal of M is one product of two numbers: rounding ~1e-15 relative, 1e-12 absolute for huge |gamma b|.
    assert res.rho == pytest.approx(expected, rel=1e-10, abs=1e-12)
    assert res.asymptotic == (expected * (1 + 1e-10) < 1.0)


def test_gradient_first_order_closed_form():
    """Nominal = plant, Q = 1: E = 1 - beta |P|^2, |P|^2 = b^2/(1 + a^2 - 2a cos w) monotone in cos w,
    so ||E||_inf = max |1 - beta b^2/(1 -+ a)^2|; M_v = I - beta G^T G is symmetric."""
    a, b, beta = 0.9, 0.1, 1.5
    p = _first_order(a, b)
    res = law_verdicts(gradient_law(p, unit_filter(T), beta=beta), p, 200)
    hinf = max(abs(1 - beta * b ** 2 / (1 - a) ** 2), abs(1 - beta * b ** 2 / (1 + a) ** 2))
    assert res.frequency_condition.hinf_upper == pytest.approx(hinf, rel=1e-6)
    g = _toeplitz_g([b], [1.0, -a], 200, 1)
    ev = np.linalg.eigvalsh(np.eye(200) - beta * g.T @ g)
    # symmetric M: sigma_max = rho = max |eigenvalue| (dense reference, LAPACK accuracy ~1e-13).
    assert res.lifted.sigma_max_input == pytest.approx(np.max(np.abs(ev)), rel=1e-9)
    assert res.lifted.rho == pytest.approx(np.max(np.abs(ev)), rel=1e-8)
    assert res.lifted.monotone_input and res.lifted.monotone_error and res.frequency_condition.holds


def test_norm_optimal_first_order_closed_form_symbol():
    """Nominal = plant, w_v = 0, Q = 1: E = w_dv/(w_e |P|^2 + w_dv), largest where |P| is smallest (w = pi for a > 0)."""
    a, b, we, wdv = 0.9, 0.1, 1.0, 0.01
    p = _first_order(a, b)
    res = law_verdicts(norm_optimal_law(p, unit_filter(T), w_e=we, w_dv=wdv, w_v=0.0), p, 100)
    hinf = wdv / (we * b ** 2 / (1 + a) ** 2 + wdv)
    assert res.frequency_condition.hinf_upper == pytest.approx(hinf, rel=1e-6)
    assert res.frequency_condition.holds and res.lifted.monotone_error and res.lifted.asymptotic


# ----------------------------------------------------------------- dense references
A, B = 0.9, 0.1
PLANT = ([B], [1.0, -A])          # P = b/(z - a)
PLANT2 = ([0.05, 0.03], [1.0, -1.5, 0.6])    # a second-order, rel. deg. 1 plant for the nominal of a mismatch test


def _laws(q, nominal):
    return {
        "p": (p_law(nominal, q, gain=4.0), lambda g: 4.0 * np.eye(g.shape[0])),
        "pd": (pd_law(nominal, q, gain=3.0, gain_d=1.5),
               lambda g: 4.5 * np.eye(g.shape[0]) - 1.5 * np.eye(g.shape[0], k=-1)),
        "lti": (lti_law(q, num=[2.0, -1.0], den=[1.0, -0.5], advance=1),
                lambda g: sla.toeplitz(np.ravel(sig.dimpulse(([2.0, -1.0], [1.0, -0.5], T), n=g.shape[0])[1][0]),
                                       np.zeros(g.shape[0]))),
    }


@pytest.mark.parametrize("qkind", ["none", "causal", "zero_phase"])
@pytest.mark.parametrize("name", ["p", "pd", "lti"])
def test_lti_laws_lifted_operator_matches_dense(name, qkind):
    n = 150
    q = {"none": unit_filter(T), "causal": robust_filter(2, 40.0, T),
         "zero_phase": robust_filter(2, 40.0, T, zero_phase=True)}[qkind]
    plant = tf_to_lti("n", PLANT2[0], "d", PLANT2[1], T)
    nominal = _first_order(A, B)
    law, l_dense = _laws(q, nominal)[name]
    g = _toeplitz_g(*PLANT2, n, 1)
    ref = _dense_q(q, n) @ (np.eye(n) - l_dense(g) @ g)          # M_v = Q (I - L G)
    m = dense_matrix(lifted_operator(law, plant, n))
    assert np.max(np.abs(m - ref)) <= 1e-12 * max(1.0, np.max(np.abs(ref)))
    res = lifted_verdicts(law, plant, n)
    assert res.sigma_max_input == pytest.approx(np.linalg.svd(ref, compute_uv=False)[0], rel=1e-9)
    me = g @ ref @ np.linalg.inv(g)                                # M_e = G M_v G^-1
    assert res.sigma_max_error == pytest.approx(np.linalg.svd(me, compute_uv=False)[0], rel=1e-7)


@pytest.mark.parametrize("qkind", ["none", "causal"])
def test_gradient_and_norm_optimal_operators_match_dense(qkind):
    n = 400
    q = unit_filter(T) if qkind == "none" else robust_filter(3, 60.0, T)
    nominal = _first_order(A, B)
    plant = tf_to_lti("n", PLANT2[0], "d", PLANT2[1], T)
    gn, gt = _toeplitz_g(*PLANT, n, 1), _toeplitz_g(*PLANT2, n, 1)
    qd = _dense_q(q, n)
    beta, we, wdv, wv = 20.0, 1.0, 1e-3, 1e-4
    h = we * gn.T @ gn + (wdv + wv) * np.eye(n)
    refs = {
        "gradient": (gradient_law(nominal, q, beta=beta), qd @ (np.eye(n) - beta * gn.T @ gt)),
        "norm_optimal": (norm_optimal_law(nominal, q, w_e=we, w_dv=wdv, w_v=wv),
                         qd @ (np.eye(n) + np.linalg.solve(h, -we * gn.T @ gt - wv * np.eye(n)))),
    }
    for law, ref in refs.values():
        m = dense_matrix(lifted_operator(law, plant, n))
        # PCG to a 1e-13 relative residual; the dense solve's own error is cond(H) eps ~ 1e-11 here.
        assert np.max(np.abs(m - ref)) <= 1e-8 * max(1.0, np.max(np.abs(ref)))
        op = lifted_operator(law, plant, n)
        rng = np.random.default_rng(1)
        x, y = rng.standard_normal(n), rng.standard_normal(n)
        assert y @ op.matvec(x) == pytest.approx(op.rmatvec(y) @ x, rel=1e-9)     # the adjoint is exact


def test_norm_optimal_update_is_the_dense_minimiser_on_an_arm_joint():
    """The update minimises J: against numpy's dense solve of the normal equations (N = 400, a sampled PD loop)."""
    from ilc_analysis.systems.discretize import impulse_invariant
    from ilc_analysis.systems.pd_loops import PdGains, loop_G

    nominal = impulse_invariant(loop_G(PdGains(kp=3600.0, kd=120.0)), T)
    law = norm_optimal_law(nominal, unit_filter(T), w_e=1.0, w_dv=1e-6, w_v=1e-8)
    n, m = 400, law.advance
    h = np.ravel(sig.dimpulse((nominal.a, nominal.b, nominal.c, nominal.d, T), n=n + m)[1][0])
    g = sla.toeplitz(h[m:m + n], np.zeros(n))
    rng = np.random.default_rng(3)
    v, e = rng.standard_normal(n), rng.standard_normal(n + m)
    hess = g.T @ g + (1e-6 + 1e-8) * np.eye(n)
    dv = np.linalg.solve(hess, -g.T @ e[m:] - 1e-8 * v)          # toolkit sign: e = y - r
    # cond(H) ~ 1e6 here: the dense solve itself carries ~1e-10 relative error.
    np.testing.assert_allclose(law.update(v, e), v + dv, rtol=0, atol=1e-8 * np.max(np.abs(v + dv)))


# ----------------------------------------------------------------- the three notions
def test_asymptotic_but_not_monotone_with_transient_growth():
    """P-type with gamma = 5 on b/(z - a): ||1 - gamma z P||_inf = 4 fails, rho = 0.5 < 1: the
    error grows for many trials before it decays (simulate_trials)."""
    p = _first_order(A, B)
    law = p_law(p, unit_filter(T), gain=5.0)
    n = 40
    res = law_verdicts(law, p, n)
    assert not res.frequency_condition.holds and not res.lifted.monotone_error and res.lifted.asymptotic
    d = np.sin(np.linspace(0, np.pi, n + 1))
    e = simulate_trials(law, p, d, 400)
    norms = np.linalg.norm(e[:, 1:], axis=1)
    assert np.max(norms) > 10 * norms[0]                 # transient growth (50x here)
    assert norms[-1] < 1e-6 * norms[0]                   # and yet convergence (M^j -> 0)


def test_zero_phase_vs_causal_q():
    """Zero-phase Q = F^T F: symmetric lifted Q, real non-negative symbol |Q1|^2; causal Q: lower triangular."""
    p = _first_order(A, B)
    n = 100
    causal, zp = robust_filter(2, 30.0, T), robust_filter(2, 30.0, T, zero_phase=True)
    qc = dense_matrix(lifted_operator(p_law(p, causal, gain=0.0), p, n))      # gain 0: M = Q
    qz = dense_matrix(lifted_operator(p_law(p, zp, gain=0.0), p, n))
    np.testing.assert_allclose(qc, _dense_q(causal, n), atol=1e-14)
    np.testing.assert_allclose(qz, _dense_q(zp, n), atol=1e-14)
    assert np.allclose(qz, qz.T, atol=1e-15) and np.allclose(np.triu(qc, 1), 0.0, atol=0)
    w = np.linspace(1.0, 3000.0, 50)
    assert np.allclose(zp.freqresp(w).imag, 0) and np.all(zp.freqresp(w).real >= 0)
    np.testing.assert_allclose(zp.freqresp(w).real, np.abs(causal.freqresp(w)) ** 2, rtol=1e-12)
    # inversion on the nominal plant is exact whichever Q: the lifted operator vanishes.
    k = learning_operator(p)
    inv = LearningLaw("siso", zp, k, lti_filter(k.causal), -1.0, "inversion")
    assert np.max(np.abs(dense_matrix(lifted_operator(inv, p, n)))) < 1e-12


def test_large_n_causal_law_is_certified_by_the_frequency_bound():
    """Above the dense limit a causal LTI law is decided on ||E||_inf (M = T_N(E))."""
    p = _first_order(A, B)
    law = p_law(p, robust_filter(2, 30.0, T), gain=2.0)
    res = lifted_verdicts(law, p, 5000)
    f = law_verdicts(law, p, 50).frequency_condition
    assert res.sigma_max_input_upper == f.hinf_upper and res.sigma_max_input <= f.hinf_upper
    assert res.monotone_input == f.holds and res.monotone_error == f.holds


def test_an_unstable_learning_filter_fails_closed():
    """L = -0.001 z / (z - 1.5) (pole at 1.5): the norm on the unit circle is below 1 (0.998), but the lifted
    trial map grows like 1.5^N, so no certificate may be issued (review finding: 'certified 0.998' with a
    measured sigma_max of 1e65).  Reference: the pole given, and the dense lifted matrix's growth."""
    from ilc_analysis.ilc.filters import robust_filter
    from ilc_analysis.verdicts.law_convergence import frequency_condition, lifted_verdicts
    from ilc_analysis.ilc.laws import lti_law
    import scipy.signal as sig

    plant = sig.dlti([0.1], [1.0, -0.9], dt=1e-3)
    law = lti_law(robust_filter(2, 10.0, 1e-3), num=[-0.001, 0.0], den=[1.0, -1.5], advance=1)
    fc = frequency_condition(law, plant)
    assert not fc.holds and "learning filter not stable" in fc.reason and "1.5" in fc.reason
    assert fc.hinf_lower < 1.0                              # what the circle alone would have certified
    for n in (300, 1000):                                   # dense, and matrix-free (LOBPCG on an exploding M)
        lv = lifted_verdicts(law, plant, n)
        assert not lv.monotone_error and not lv.monotone_input
        assert not np.isfinite(lv.sigma_max_error_upper) or lv.sigma_max_error_upper > 1e10
