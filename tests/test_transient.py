"""How the coupled arm converges: certified ||E^j||_inf against independent evaluations.

References: the dense lifted matrix of E (its Markov parameters, block lower-triangular
Toeplitz) raised to the power j by dense products, and the frequency response of E raised
to the power j pointwise -- neither uses the series realization of E^j whose interval is
certified.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse.linalg import LinearOperator, svds

from ctilc_runtime import load_runtime_config
from ctilc_runtime.experiment.campaign_spec import load_campaign_spec
from ctilc_runtime.experiment.arm_plants import arm_plant_set
from ilc_analysis import analysis as A
from ilc_analysis.ilc.coupled import coupled_condition, coupled_error_operator
from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.prediction.transient import (CoupledTransient, certified_below, coupled_transient,
                                               power_intervals)

N_LIFTED = 400       # 2400 x 2400 dense blocks (46 MB), 0.4 s of trial


@pytest.fixture(scope="module")
def paper():
    cfg = load_runtime_config(None, [])
    ps = arm_plant_set(cfg)
    laws, factors = A._coupled_inputs(cfg)
    return laws, factors, ps


@pytest.fixture(scope="module")
def worst_sample(paper):
    """E at the coupling sample where ||E||_inf is largest (t = 1 s) and its certified powers j = 1..4."""
    laws, factors, ps = paper
    e = coupled_error_operator(laws["control"], factors, ps.couplings[2])
    return e, power_intervals(e, 4)


def _lifted(e, n):
    a, b, c, d = (np.asarray(x) for x in (e.A, e.B, e.C, e.D))
    h, x = np.zeros((n, 6, 6)), b.copy()
    h[0] = d
    for k in range(1, n):
        h[k], x = c @ x, a @ x
    lag = np.arange(n)[:, None] - np.arange(n)[None, :]
    blocks = np.where(lag[:, :, None, None] >= 0, h[np.clip(lag, 0, None)], 0.0)
    return blocks.transpose(0, 2, 1, 3).reshape(6 * n, 6 * n)


def test_power_bounds_bound_the_dense_lifted_powers(worst_sample):
    """sigma_max(T_N(E)^j) <= ||E^j||_inf (causal Toeplitz truncation), and approaches it with N.

    At N = 400 (0.4 s) the lifted powers reach 0.93, 0.85, 0.72, 0.57 of the bounds (E has slow
    modes; 0.98 ... 0.86 at N = 800): the ratio must exceed 0.5 and grow from N = 200 to 400."""
    e, iv = worst_sample
    ratios = {}
    for n in (200, N_LIFTED):
        t = _lifted(e, n)
        for j in range(1, 5):
            def mv(v, j=j):
                for _ in range(j):
                    v = t @ v
                return v

            def rmv(v, j=j):
                for _ in range(j):
                    v = t.T @ v
                return v
            op = LinearOperator(t.shape, matvec=mv, rmatvec=rmv, dtype=float)
            sigma = svds(op, k=1, return_singular_vectors=False, random_state=0)[0]
            # 1e-9: ARPACK converges to ~1e-10 relative, the certified interval is 1e-6 wide
            assert sigma <= iv[j - 1][1] * (1 + 1e-9), (n, j, sigma, iv[j - 1])
            ratios[(n, j)] = sigma / iv[j - 1][1]
    for j in range(1, 5):
        assert ratios[(N_LIFTED, j)] > max(0.5, ratios[(200, j)])


def test_power_bounds_match_the_frequency_response_powers(worst_sample):
    """max over a 20001-point grid of sigma_max(E(e^{jwT})^j) lies in the certified interval (to the grid's
    resolution: measured 1e-6 ... 4e-5 below the upper end at 0.025 Hz spacing; 2e-4 allowed)."""
    e, iv = worst_sample
    w = np.linspace(0.0, np.pi / e.dt, 20001)
    resp = np.moveaxis(e(np.exp(1j * w * e.dt)), -1, 0)
    for j in range(1, 5):
        peak = float(np.max(np.linalg.norm(np.linalg.matrix_power(resp, j), 2, axis=(1, 2))))
        lo, hi = iv[j - 1]
        assert peak <= hi * (1 + 1e-9) and peak >= hi * (1 - 2e-4), (j, peak, lo, hi)
    # the figures of the issue (rebuilt there independently) at this sample: 1.291, 1.038, 0.888, 0.763
    assert [round(x[1], 3) for x in iv] == [1.291, 1.038, 0.888, 0.763]


def test_one_level_test_screens_exactly(worst_sample):
    e, iv = worst_sample
    e2 = e * e
    assert certified_below(e2, iv[1][1] * 1.01) and not certified_below(e2, iv[1][1] * 0.99)


def test_transient_of_the_paper_arm(paper):
    """Worst case over the nine coupling samples: E^2, E^3 peak at t = 3.5 s, not at t = 1 s."""
    laws, factors, ps = paper
    cond = coupled_condition(laws["control"], factors, ps.couplings, ps.coupling_times_s)
    tr = coupled_transient(laws["control"], factors, ps.couplings, times_s=ps.coupling_times_s, condition=cond)
    assert tr.converges and tr.monotone_from_trial == 3 and not tr.monotone
    assert tr.transient[0] == cond.hinf_upper and tr.peak_growth == tr.transient[0]
    # each bound is a sample's certified upper end: E^2 of the sample at 3.5 s (1.0764) > the 1 s sample's 1.0378
    e7 = coupled_error_operator(laws["control"], factors, ps.couplings[7])
    assert tr.transient[1] == pytest.approx(power_intervals(e7, 2)[1][1], rel=1e-12)
    assert tr.worst_time_s[1:] == (3.5, 3.5)
    assert tr.sentence() == "converges; the error can grow by up to 29 % in the first trial; monotone from trial 3"


def test_exact_model_converges_monotonically():
    cfg = load_runtime_config(None, ["mismatch.payload_mass_kg=0", "mismatch.link_mass_scale=1",
                                     "mismatch.link_inertia_scale=1", "mismatch.armature_scale=1"])
    laws, factors = A._coupled_inputs(cfg)
    tr = coupled_transient(laws["command"], factors, [np.eye(6)])
    assert tr.monotone and tr.monotone_from_trial == 1 and tr.peak_growth is None and tr.transient[0] < 1
    assert tr.sentence().startswith("converges monotonically")


def test_spectral_radius_above_one_proves_divergence():
    """Campaign point 0 (3.5 kg payload, 14 % light links): rho(E(e^{jwT})) = 1.54 at 5.5 Hz, so no power is < 1."""
    spec = load_campaign_spec("examples/campaign_paper.toml")
    cfg = spec.load(spec.points()[0])
    ps = arm_plant_set(cfg)
    laws, factors = A._coupled_inputs(cfg)
    tr = coupled_transient(laws["control"], factors, ps.couplings[:1])
    assert not tr.converges and tr.monotone_from_trial is None and "diverges: spectral radius" in tr.reason
    assert len(tr.transient) == 1 and tr.transient[0] > 2.0
    assert tr.sentence().startswith("convergence not certified: diverges")


def test_fail_closed_and_bad_input(paper):
    laws, factors, ps = paper
    bad = coupled_condition(laws["control"], factors, ps.couplings, ps.coupling_times_s)
    bad = type(bad)(**{**bad.__dict__, "reason": "coupled loop not stable at t = 0 s"})
    tr = coupled_transient(laws["control"], factors, ps.couplings, condition=bad)
    assert isinstance(tr, CoupledTransient) and not tr.converges and tr.to_dict()["transient"] == [None]
    with pytest.raises(InvalidParameter, match="max_power"):
        coupled_transient(laws["control"], factors, ps.couplings, max_power=11)
