"""The gradient and norm-optimal laws' frequency symbols and error-domain operators against dense lifted matrices.

References built here, independent of the laws' code: the lifted plants are lower-triangular Toeplitz
matrices of ``scipy.signal.dimpulse`` Markov parameters, Q is ``scipy.signal.sosfilt`` on the identity, the
frequency responses are ``scipy.signal.freqz`` / ``sosfreqz``, and every product, solve and transpose is a
dense numpy one.  Both plants have complex poles: their lifted matrices are not symmetric and their
frequency responses have phase, so conj(P_nom) P differs from P_nom P, and G^T from G, at every frequency
but 0 and Nyquist.

The symbol of a law is the Toeplitz limit of its lifted update: away from the trial's ends a column of the
dense M_v is the kernel of the bi-infinite operator (it decays like 0.83^k here: < 1e-23 at the ends of a
600-sample trial), and its DTFT is E(e^{jwT}) = Q (s + b P).

Mutations these tests kill (tools/mutations.toml): M23 and M26 (a law's frequency terms without the
conjugate of P_nom), M61 (the norm-optimal learning term's transpose applying G^T instead of G).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.signal as sig

from ilc_analysis.ilc.filters import robust_filter, unit_filter
from ilc_analysis.ilc.laws import frequency_terms, gradient_law, tf_to_lti
from ilc_analysis.ilc.norm_optimal import norm_optimal_law
from ilc_analysis.verdicts.law_convergence import error_domain_operator

T = 1e-3
PLANT = ([0.05, 0.03], [1.0, -1.5, 0.6])        # (0.05 z + 0.03) / (z^2 - 1.5 z + 0.6): poles 0.75 +- 0.19j
NOMINAL = ([0.04, 0.02], [1.0, -1.4, 0.65])     # another plant, poles 0.70 +- 0.39j: the model is wrong
N = 600
BETA, W_E, W_DV, W_V = 20.0, 1.0, 0.05, 0.01


def _lifted(tf, n: int) -> np.ndarray:
    """Rows 1..n of the lifted plant (relative degree 1): G[i, k] = h[1 + i - k], from scipy's impulse response."""
    h = np.ravel(sig.dimpulse((tf[0], tf[1], T), n=n + 1)[1][0])
    return sla.toeplitz(h[1:n + 1], np.zeros(n))


def _lti(tf):
    return tf_to_lti("num", tf[0], "den", tf[1], T)


def _dense_q(q, n: int) -> np.ndarray:
    return np.eye(n) if q.order == 0 else sig.sosfilt(q.sos, np.eye(n), axis=0)


def _freqz(tf, theta: np.ndarray) -> np.ndarray:
    """P(e^{j theta}) of a transfer function in descending powers of z (numerator padded to the denominator)."""
    num = np.r_[np.zeros(len(tf[1]) - len(tf[0])), tf[0]]
    return sig.freqz(num, tf[1], worN=theta)[1]


def _q_freq(q, theta: np.ndarray) -> np.ndarray:
    return np.ones_like(theta, dtype=complex) if q.order == 0 else sig.sosfreqz(q.sos, worN=theta)[1]


def _dense_updates(q):
    """Dense M_v = Q (S + B G_t) of each law, built from the lifted matrices alone."""
    gn, gt, qd = _lifted(NOMINAL, N), _lifted(PLANT, N), _dense_q(q, N)
    eye = np.eye(N)
    h = W_E * gn.T @ gn + (W_DV + W_V) * eye
    return {"gradient": (gradient_law(_lti(NOMINAL), q, beta=BETA),
                         qd @ (eye - BETA * gn.T @ gt)),
            "norm_optimal": (norm_optimal_law(_lti(NOMINAL), q, w_e=W_E, w_dv=W_DV, w_v=W_V),
                             qd @ (eye + np.linalg.solve(h, -W_E * gn.T @ gt - W_V * eye)))}


@pytest.mark.parametrize("qkind", ["none", "causal"])
@pytest.mark.parametrize("name", ["gradient", "norm_optimal"])
def test_frequency_terms_are_the_toeplitz_limit_of_the_dense_update(name, qkind):
    """Q (s + b P) of ``frequency_terms`` equals the DTFT of the middle column of the dense M_v.

    Without the conjugate (b = -beta P_nom instead of -beta conj(P_nom)) the symbol differs by
    |b P| |1 - e^{2j arg P_nom}|: 1.3-1.7 times the symbol's peak here (checked below: the test can fail)."""
    q = unit_filter(T) if qkind == "none" else robust_filter(3, 60.0, T)
    law, m = _dense_updates(q)[name]
    j = N // 2
    kernel = m[:, j]
    lags = np.arange(N) - j
    theta = np.linspace(0.0, np.pi, 41)[1:-1]                 # 0 and pi: real responses, conj changes nothing
    ref = np.exp(-1j * np.outer(theta, lags)) @ kernel
    s, b = frequency_terms(law, theta / T)
    got = _q_freq(q, theta) * (s + b * _freqz(PLANT, theta))
    # truncation of the kernel at the trial's ends (< 1e-23) and the dense products and solve: measured
    # 2e-15 of the symbol's peak; 1e-10 allowed
    assert np.max(np.abs(got - ref)) <= 1e-10 * np.max(np.abs(ref))
    pn = _freqz(NOMINAL, theta)
    wrong = _q_freq(q, theta) * (s + b * (pn / np.conj(pn)) * _freqz(PLANT, theta))     # conj(P_nom) -> P_nom
    assert np.max(np.abs(wrong - ref)) > 0.1 * np.max(np.abs(ref))       # the inputs tell conj from no conj


@pytest.mark.parametrize("name", ["gradient", "norm_optimal"])
def test_error_domain_operator_and_its_transpose_match_dense(name):
    """M_e = Q (I + G_t B) (causal Q, no state weight) and its transpose, against the dense matrices:
    B = -beta G_n^T (gradient), -w_e (w_e G_n^T G_n + w_dv I)^-1 G_n^T (norm-optimal)."""
    n = 300
    q = robust_filter(3, 60.0, T)
    gn, gt, qd = _lifted(NOMINAL, n), _lifted(PLANT, n), _dense_q(q, n)
    nominal, plant = _lti(NOMINAL), _lti(PLANT)
    if name == "gradient":
        law, b = gradient_law(nominal, q, beta=BETA), -BETA * gn.T
    else:
        law = norm_optimal_law(nominal, q, w_e=W_E, w_dv=W_DV, w_v=0.0)
        b = np.linalg.solve(W_E * gn.T @ gn + W_DV * np.eye(n), -W_E * gn.T)
    ref = qd @ (np.eye(n) + gt @ b)
    op = error_domain_operator(law, plant, n)
    assert op is not None                                    # exact matrix-free M_e applies to these laws
    scale = np.max(np.abs(ref))
    # PCG to 1e-13 relative residual against numpy's dense solve (cond ~ 1e2): 1e-9 of the largest entry
    assert np.max(np.abs(op.matmat(np.eye(n)) - ref)) <= 1e-9 * scale
    assert np.max(np.abs(op.rmatmat(np.eye(n)) - ref.T)) <= 1e-9 * scale
    # the transpose differs from the matrix itself by O(1) (G_t B is not symmetric): the check can fail
    assert np.max(np.abs(ref - ref.T)) > 0.01 * scale
