"""Verdicts with reasons: stability, minimum phase, relative degree, properness."""

import control
import numpy as np
import pytest

from ilc_analysis.systems.discretize import tustin, zoh
from ilc_analysis.systems.pd_loops import PdGains, loop_G, loop_Gr, paper_gains
from ilc_analysis import paper
from ilc_analysis.systems.properties import cluster_centroids, system_properties
from ilc_analysis.systems.lti import from_zpk


def test_continuous_loop_properties_closed_form():
    """G = 1/(s^2+120s+3600): double pole at -60; Gr has one zero at -kp/kd = -30."""
    pg = system_properties(loop_G(kp=3600.0, kd=120.0))
    pr = system_properties(loop_Gr(kp=3600.0, kd=120.0))
    assert pg.relative_degree == 2 and pg.strictly_proper and not pg.biproper
    assert pr.relative_degree == 1
    # Double pole: computed eigenvalues split by ~sqrt(eps)*60 ~ 1e-6.
    np.testing.assert_allclose(pg.poles.real, [-60.0, -60.0], atol=1e-5)
    np.testing.assert_allclose(pr.zeros.real, [-30.0], rtol=1e-12)
    assert pg.stable.holds and pr.minimum_phase.holds


def test_discrete_nonminimum_phase_reason_names_the_zero():
    sys = from_zpk([1.0000003], [0.5, 0.2], 1.0, dt_s=1e-3)
    v = system_properties(sys).minimum_phase
    assert not v.holds
    assert "1.0000003" in v.reason and "outside the unit circle" in v.reason


def test_marginal_pole_on_unit_circle_is_not_stable():
    v = system_properties(from_zpk([], [1.0, 0.5], 1.0, dt_s=0.1)).stable
    assert not v.holds and "marginal" in v.reason


def test_unstable_continuous_pole_reason():
    v = system_properties(control.tf([1.0], [1.0, -2.0])).stable
    assert not v.holds and "right half-plane" in v.reason


def test_tustin_double_zero_at_minus_one_is_marginal_not_outside():
    """Tustin maps both zeros at infinity of G to z = -1 (closed form)."""
    p = system_properties(tustin(loop_G(kp=3600.0, kd=120.0), 1e-3))
    assert not p.minimum_phase.holds and "marginal" in p.minimum_phase.reason
    np.testing.assert_allclose(cluster_centroids(p.zeros), [-1.0], atol=1e-10)


def test_zoh_of_double_integrator_has_sampling_zero_at_minus_one():
    """ZOH of 1/s^2 is T^2 (z+1) / (2 (z-1)^2): zero exactly at -1 (textbook)."""
    p = system_properties(zoh(control.tf([1.0], [1.0, 0.0, 0.0]), 0.01))
    np.testing.assert_allclose(p.zeros, [-1.0], atol=1e-9)
    assert not p.stable.holds


def test_paper_gains_are_critically_damped_with_stated_frequencies():
    for g, wn in zip(paper_gains(), paper.NATURAL_FREQUENCY_RAD_S):
        assert g.is_critically_damped()
        assert g.wn_rad_s == pytest.approx(wn, rel=1e-12)


def test_wn_zeta_constructor_round_trip():
    g = PdGains.from_wn_zeta(40.0, 0.7)
    assert g.kp == pytest.approx(1600.0) and g.kd == pytest.approx(56.0)
    assert g.zeta == pytest.approx(0.7) and not g.is_critically_damped()


def test_to_dict_is_json_ready():
    import json
    d = system_properties(loop_Gr(kp=1.0, kd=2.0)).to_dict()
    json.dumps(d)
    assert d["relative_degree"] == 1 and isinstance(d["zeros"][0], list)


def test_gain_validation_error_paths():
    from ilc_analysis.exceptions import InvalidParameter, InvalidType
    with pytest.raises(InvalidParameter, match=r"kp: expected a finite number > 0, got -3"):
        PdGains(kp=-3.0, kd=1.0)
    with pytest.raises(InvalidParameter, match=r"kd: expected a finite number, got inf"):
        PdGains(kp=1.0, kd=float("inf"))
    with pytest.raises(InvalidType, match=r"kp: expected a real number, got 'x'"):
        PdGains(kp="x", kd=1.0)
    with pytest.raises(InvalidType, match=r"kp: expected a real number, got NoneType"):
        PdGains(kp=None, kd=1.0)
    with pytest.raises(InvalidParameter, match=r"zeta: expected a finite number > 0"):
        PdGains.from_wn_zeta(10.0, 0.0)
