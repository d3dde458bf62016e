"""The Appendix lemma: symbolic proof, and numeric checks over all gains.

Hypothesis space (stated by the issue): kp in [1e-2, 1e7], T in [1e-5, 1e-1],
kd = 2 sqrt(kp), each log-uniform (tests/strategies.py); x = sqrt(kp) T then
spans [1e-6, ~316].  The damping of the non-critical test, zeta in [0.05, 10],
is log-uniform too.
"""

import functools

import numpy as np
import pytest
import sympy as sp
from hypothesis import given

from ilc_analysis.systems.discretize import impulse_invariant
from ilc_analysis.verdicts.gain_check import check_gain_pair
from ilc_analysis.systems.pd_loops import loop_G, loop_Gr
from ilc_analysis.systems.second_order import check_gains_vectorized, impulse_invariant_pair
from ilc_analysis.systems.symbolic import impulse_invariant_symbolic, partial_fractions, z_transform_power_exp
from proofs import appendix_lemma
from strategies import log_uniform

kps = log_uniform(1e-2, 1e7)
dts = log_uniform(1e-5, 1e-1)


def eq10_worked(kp, dt):
    """Eq. (10) worked by hand in the test: z0 = exp(-x) (1 + x/2), x = sqrt(kp) T."""
    x = np.sqrt(kp) * dt
    return np.exp(-x) * (1.0 + x / 2.0)


@pytest.fixture(scope="module")
def proof():
    return appendix_lemma.prove()


def test_lemma_is_proven_and_items_present(proof):
    d = proof.to_dict()
    assert d["proven"] is True
    assert d["G"]["relative_degree"] == 1 and d["Gr"]["relative_degree"] == 0
    assert d["G"]["minimum_phase"] and d["Gr"]["minimum_phase"]
    ids = {it["id"] for it in d["items"]}
    assert {"G_bar", "Gr_bar", "A1", "A2", "eq10", "eq10_bound"} <= ids
    # The Appendix is correct (apart from OCR slips): every item agrees.
    assert all(it["agrees_with_paper"] for it in d["items"])


def test_derived_symbolic_forms_equal_hand_worked_ones(proof):
    """Independent hand derivation: Gr = A1/(s-r) + A2/(s-r)^2 with
    Z{T A1 e^{rkT}} = T A1 z/(z-a) and Z{T A2 kT e^{rkT}} = T^2 A2 a z/(z-a)^2."""
    kp, T = sp.symbols("k_p T", positive=True)
    z = sp.Symbol("z")
    a = sp.exp(-sp.sqrt(kp) * T)
    A1, A2 = 2 * sp.sqrt(kp), -kp
    hand = T * A1 * z / (z - a) + T ** 2 * A2 * a * z / (z - a) ** 2
    s = sp.Symbol("s")
    derived = impulse_invariant_symbolic((2 * sp.sqrt(kp) * s + kp) / (s + sp.sqrt(kp)) ** 2, s, z, T)
    assert sp.simplify(derived - hand) == 0


def test_partial_fractions_match_sympy_apart():
    s = sp.Symbol("s")
    expr = (3 * s + 2) / ((s + 1) ** 2 * (s + 4))
    terms = partial_fractions(expr, s)
    rebuilt = sum(t.coefficient / (s - t.pole) ** t.power for t in terms)
    assert sp.simplify(rebuilt - sp.apart(expr, s)) == 0


def test_z_transform_of_k_a_power_k_matches_series():
    """Z{k a^k} = a z/(z-a)^2: compare with a truncated series at a numeric point."""
    z, a = sp.symbols("z a")
    expr = z_transform_power_exp(1, a, z)
    val = complex(expr.subs({a: 0.3, z: 1.7}))
    series = sum(k * 0.3 ** k * 1.7 ** (-k) for k in range(200))
    assert abs(val - series) < 1e-12


@pytest.mark.filterwarnings("ignore::ilc_analysis.exceptions.ImplausibleSamplingWarning")  # every T, by design
@given(kp=kps, dt=dts)
def test_numeric_lemma_holds_for_all_gains(kp, dt):
    kd = 2.0 * np.sqrt(kp)
    res = check_gain_pair(kp, kd, dt)
    assert res.critically_damped
    assert res.G.relative_degree == 1 and res.Gr.relative_degree == 0
    assert res.G.minimum_phase.holds and res.Gr.minimum_phase.holds
    assert res.lemma_holds
    # Gr_bar's zeros: {0, eq. (10)}.  Absolute 1e-12: zeros are O(1) or tiny;
    # QZ error is ~1e-15 absolute (relative error of a 1e-135 zero is meaningless).
    zeros = np.sort(np.abs(res.Gr.zeros))
    assert zeros[0] < 1e-12
    assert abs(zeros[1] - eq10_worked(kp, dt)) < 1e-12 + 1e-9 * eq10_worked(kp, dt)
    assert np.all(np.abs(res.G.zeros) < 1e-12)


@given(kp=kps, dt=dts)
def test_closed_form_vectorized_matches_state_space_route(kp, dt):
    kd = 2.0 * np.sqrt(kp)
    pair = impulse_invariant_pair(kp, kd, dt)
    assert abs(float(pair.gr_zero) - eq10_worked(kp, dt)) <= 1e-12 * max(1.0, eq10_worked(kp, dt)) + 1e-300
    ss = impulse_invariant(loop_G(kp=kp, kd=kd), dt)
    # G_bar gain T * phi = T^2 e^{rT} at critical damping, compared with the zpk gain of the SS route.
    assert np.isclose(float(pair.g_gain), ss.gain(), rtol=1e-8, atol=0)
    assert np.isclose(float(pair.g_gain), dt * dt * np.exp(-np.sqrt(kp) * dt), rtol=1e-9)


@given(kp=kps, dt=dts, zeta=log_uniform(0.05, 10.0))
def test_vectorized_gr_zero_matches_pencil_for_any_damping(kp, dt, zeta):
    kd = 2.0 * zeta * np.sqrt(kp)
    z0 = float(impulse_invariant_pair(kp, kd, dt).gr_zero)
    zeros = impulse_invariant(loop_Gr(kp=kp, kd=kd), dt).zeros()
    nontrivial = zeros[np.argmax(np.abs(zeros))]
    # Relative 1e-7 + absolute 1e-12: underdamped poles near z = 1 make the
    # pencil zero sensitive (~1e-9 seen); the closed form is exact to roundoff.
    assert abs(nontrivial.real - z0) <= 1e-7 * abs(z0) + 1e-12


@functools.lru_cache(maxsize=1)
def _gr_bar_lambdified():
    """The proof's derived Gr_bar as a numpy function of (T, k_p, z)."""
    expr = appendix_lemma._derive()["Gr_bar"]
    syms = sorted(expr.free_symbols, key=str)
    assert [str(x) for x in syms] == ["T", "k_p", "z"]
    return sp.lambdify(syms, expr, "numpy")


@given(kp=kps, dt=dts)
def test_symbolic_and_numeric_agree_at_random_points(kp, dt):
    w = np.array([0.3, 1.7]) / dt
    sym = _gr_bar_lambdified()(dt, kp, np.exp(1j * w * dt))
    num = impulse_invariant(loop_Gr(kp=kp, kd=2.0 * np.sqrt(kp)), dt).freqresp(w)
    # Relative 1e-8: the lambdified form has e^{+x} factors that cancel (roundoff ~1e-13 x).
    np.testing.assert_allclose(num, sym, rtol=1e-8)


def test_vectorized_check_over_arrays():
    rng = np.random.default_rng(0)
    kp = 10 ** rng.uniform(-2, 7, 1000)
    dt = 10 ** rng.uniform(-5, -1, 1000)
    assert np.all(check_gains_vectorized(kp, 2.0 * np.sqrt(kp), dt))
    # Strongly underdamped with large wn*T: the zero leaves the unit circle
    # (zeta = 0.05, wn T = 2: |z0| > 1, worked via the pencil route below).
    kp2, kd2, dt2 = 4.0, 2 * 0.05 * 2.0, 1.0
    assert not check_gains_vectorized(kp2, kd2, dt2)
    zeros = impulse_invariant(loop_Gr(kp=kp2, kd=kd2), dt2).zeros()
    assert np.max(np.abs(zeros)) > 1.0
