"""Lifted (finite-trial) analysis against dense linear algebra and the H-infinity bound."""

import numpy as np
import pytest

from ilc_analysis.systems.discretize import impulse_invariant, zoh
from ilc_analysis.ilc.convergence import convergence, default_law
from ilc_analysis.ilc.filters import robust_filter
from ilc_analysis.ilc.lifted import dense_matrix, lifted_analysis, lifted_operator
from ilc_analysis.systems.pd_loops import PdGains, loop_G, loop_Gr
from ilc_analysis.norms.certified import linf_norm
from ilc_analysis.systems.operators import Advanced, delay

T = 1e-3
G = PdGains(kp=3600.0, kd=120.0)


def _setup(kind="control", zero_phase=False, cutoff=20.0):
    loop = loop_G if kind == "control" else loop_Gr
    law = default_law(kind, impulse_invariant(loop(G), T), order=2, cutoff_hz=cutoff, zero_phase=zero_phase)
    return law, zoh(loop(G), T)


@pytest.mark.parametrize("kind,zero_phase", [("control", False), ("command", False), ("control", True)])
def test_matrix_free_sigma_and_rho_match_dense(kind, zero_phase):
    law, plant = _setup(kind, zero_phase)
    n = 150
    op = lifted_operator(law, plant, n)
    m = dense_matrix(op)
    res = lifted_analysis(law, plant, n)
    # numpy's dense SVD / eig are the independent reference; ARPACK tol 1e-10.
    assert res.sigma_max == pytest.approx(np.linalg.svd(m, compute_uv=False)[0], rel=1e-8)
    assert res.spectral_radius == pytest.approx(np.max(np.abs(np.linalg.eigvals(m))), rel=1e-6, abs=1e-12)
    rng = np.random.default_rng(0)
    x, y = rng.standard_normal(n), rng.standard_normal(n)
    assert y @ op.matvec(x) == pytest.approx(op.rmatvec(y) @ x, rel=1e-12)   # adjoint is exact


def test_causal_lifted_matrix_is_lower_triangular_toeplitz():
    law, plant = _setup("control")
    m = dense_matrix(lifted_operator(law, plant, 80))
    assert np.allclose(np.triu(m, 1), 0.0, atol=1e-15)
    assert np.allclose(np.diag(m), m[0, 0], atol=1e-15)


def test_sigma_max_bounded_by_and_converging_to_hinf():
    law, plant = _setup("control")
    hinf = convergence(law, plant).hinf
    prev = 0.0
    for n in (100, 1000, 8000):
        s = lifted_analysis(law, plant, n).sigma_max
        # Toeplitz truncations of a bounded symbol: sigma_max(T_N) <= ||E||_inf,
        # non-decreasing in N (T_N is a compression of T_{N+1}).
        assert s <= hinf * (1 + 1e-9)
        assert s >= prev * (1 - 1e-9)
        prev = s
    assert prev == pytest.approx(hinf, rel=2e-3)


def test_zero_phase_bound():
    """M = F^T F (I - K P): sigma_max <= ||Q1||_inf^2 ||1 - K P||_inf (submultiplicativity)."""
    law, plant = _setup("control", zero_phase=True)
    s = lifted_analysis(law, plant, 2000).sigma_max
    one = Advanced.of(delay(0, T))
    inner = linf_norm(one.minus(Advanced.of(plant).then(law.k))).value
    q1 = linf_norm(robust_filter(2, 20.0, T).causal).value
    assert s <= q1 ** 2 * inner * (1 + 1e-9)
    assert s < 1.0


def test_printed_law_lifted_radius_shows_divergence():
    law = default_law("control", impulse_invariant(loop_G(G), T), order=2, cutoff_hz=20.0, variant="printed")
    res = lifted_analysis(law, zoh(loop_G(G), T), 1000)
    assert res.sigma_max > 1.9
